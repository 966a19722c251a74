//! Kinematics of one cable: the swivel-pulley model and the point anchor, exactly as
//! `docs/kinematics.md` ("Swivel pulley") defines them.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Why the geometry of a cable is undefined at a pose.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// The platform anchor lies on the swivel axis (`s = 0`): the swivel angle is undefined.
    #[error(
        "cable {cable}: the platform anchor lies on the swivel axis (s = {s:.3e} m), so the swivel angle is undefined"
    )]
    OnSwivelAxis {
        /// Cable index (1-based).
        cable: usize,
        /// Distance of the anchor from the axis (m).
        s: f64,
    },
    /// The platform anchor lies inside the pulley circle: no tangent exists.
    #[error(
        "cable {cable}: the platform anchor lies inside the pulley circle (h^2 + (s - r)^2 - r^2 = {gap:.3e} m^2), so no tangent point exists"
    )]
    InsidePulley {
        /// Cable index (1-based).
        cable: usize,
        /// `h^2 + (s - r)^2 - r^2` (m^2), not positive.
        gap: f64,
    },
    /// Frame and platform anchors coincide: the cable direction is undefined.
    #[error(
        "cable {cable}: the platform anchor coincides with the frame anchor, so the cable direction is undefined"
    )]
    ZeroLength {
        /// Cable index (1-based).
        cable: usize,
    },
    /// A non-finite pose or anchor position reached the kinematics.
    #[error("cable {cable}: a non-finite value reached the cable kinematics")]
    NonFinite {
        /// Cable index (1-based).
        cable: usize,
    },
    /// A cable index the robot does not have (0, or above its cable count) was asked
    /// for, e.g. by a user channel that skipped its `check`.
    #[error("cable {cable} does not exist: the robot's cables are 1 to {count}")]
    NoSuchCable {
        /// The index asked for.
        cable: usize,
        /// The robot's cable count.
        count: usize,
    },
}

/// Below this distance from the swivel axis (m) the swivel angle is treated as undefined.
/// Assumed: 1 um is far below every pulley radius and every sensor's resolution.
pub const AXIS_EPS: f64 = 1e-6;

/// A swivel pulley (`docs/kinematics.md`): entry point `d` on the swivel axis, right-handed
/// orthonormal frame `(i, j, k)` with `k` the swivel axis in the incoming cable's
/// direction of travel and `i` the zero of the swivel angle, radius `r` to the cable's
/// centre line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwivelPulley {
    /// Entry point D (m, world frame).
    pub d: Vector3<f64>,
    /// Zero direction of the swivel angle.
    pub i: Vector3<f64>,
    /// `k x i`.
    pub j: Vector3<f64>,
    /// Swivel axis, along the incoming cable's travel.
    pub k: Vector3<f64>,
    /// Pulley radius (m), positive.
    pub r: f64,
}

/// A fixed frame anchor without a pulley: the cable runs straight from `position`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointAnchor {
    /// The anchor point D (m, world frame).
    pub position: Vector3<f64>,
}

/// Where a cable leaves the frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum FrameAnchor {
    /// A swivel pulley.
    SwivelPulley(SwivelPulley),
    /// A point (the `r = 0` limit of the pulley, with no swivel angle).
    Point(PointAnchor),
}

impl FrameAnchor {
    /// The point D where the cable meets the frame (entry point of a pulley).
    pub fn entry_point(&self) -> Vector3<f64> {
        match self {
            FrameAnchor::SwivelPulley(p) => p.d,
            FrameAnchor::Point(p) => p.position,
        }
    }

    /// Pulley radius, 0 for a point anchor.
    pub fn radius(&self) -> f64 {
        match self {
            FrameAnchor::SwivelPulley(p) => p.r,
            FrameAnchor::Point(_) => 0.0,
        }
    }

    /// Evaluates the cable from this anchor to the world point `a`.
    ///
    /// `cable` is only used to label errors.
    #[inline(always)]
    pub fn evaluate(&self, a: &Vector3<f64>, cable: usize) -> Result<CableState, GeometryError> {
        self.evaluate_parts(a, cable, Parts::ALL)
    }

    /// [`FrameAnchor::evaluate`] computing only `parts` of the optional parts.
    #[inline(always)]
    pub fn evaluate_parts(
        &self,
        a: &Vector3<f64>,
        cable: usize,
        parts: Parts,
    ) -> Result<CableState, GeometryError> {
        match self {
            FrameAnchor::SwivelPulley(p) => p.evaluate_parts(a, cable, parts),
            FrameAnchor::Point(p) => p.evaluate(a, cable),
        }
    }
}

/// Which of a [`CableState`]'s optional parts an evaluation computes. The length, the
/// straight length, the wrap and tangency angles and the direction are always
/// computed (every other part needs them); a part left out costs nothing and reads
/// as NaN. A point anchor computes everything, at no cost.
///
/// A solve asks only for what its channels read (a swivel angle's part only for a
/// cable whose swivel angle is a channel): for a swivel pulley the swivel part is an
/// `atan` and a division, the straight gradient a division, the points a dozen
/// multiply-adds (docs/estimation.md, "Real-time design").
///
/// ```
/// use sheave_model::Parts;
/// let p = Parts::SWIVEL.with(Parts::POINTS);
/// assert!(p.contains(Parts::SWIVEL) && !p.contains(Parts::STRAIGHT_GRADIENT));
/// assert!(Parts::ALL.contains(p) && Parts::NONE.with(p) == p);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Parts(u8);

impl Parts {
    /// Only the parts always computed.
    pub const NONE: Parts = Parts(0);
    /// The swivel angle and its gradient.
    pub const SWIVEL: Parts = Parts(1);
    /// The gradient of the straight length `d|a - b|/da`.
    pub const STRAIGHT_GRADIENT: Parts = Parts(2);
    /// The exit point and the pulley centre.
    pub const POINTS: Parts = Parts(4);
    /// Everything.
    pub const ALL: Parts = Parts(7);

    /// The parts of `self` and of `other`.
    pub const fn with(self, other: Parts) -> Parts {
        Parts(self.0 | other.0)
    }

    /// Whether every part of `other` is in `self`.
    pub const fn contains(self, other: Parts) -> bool {
        self.0 & other.0 == other.0
    }
}

impl Default for Parts {
    /// Everything ([`Parts::ALL`]).
    fn default() -> Self {
        Parts::ALL
    }
}

/// Everything the kinematics knows about one cable at one platform-anchor position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableState {
    /// Cable length from D to A, wrapped arc included (m).
    pub length: f64,
    /// Length of the straight segment `|a - b|` (m).
    pub straight_length: f64,
    /// Swivel angle `sigma` (rad, in (-pi, pi]); `None` for a point anchor, `Some(NaN)`
    /// when [`Parts::SWIVEL`] was not evaluated.
    pub swivel_angle: Option<f64>,
    /// Wrap angle `beta = pi - psi` (rad); 0 for a point anchor. May exceed pi.
    pub wrap_angle: f64,
    /// Tangency angle `psi` (rad).
    pub tangency_angle: f64,
    /// Exit point B where the cable leaves the pulley (D for a point anchor); NaN
    /// without [`Parts::POINTS`].
    pub exit_point: Vector3<f64>,
    /// Unit cable direction `t = (a - b) / |a - b|`; the cable pulls the platform
    /// with `-tension * t`.
    pub direction: Vector3<f64>,
    /// Pulley centre C (D for a point anchor); NaN without [`Parts::POINTS`].
    pub center: Vector3<f64>,
    /// `dl/da` (= `direction`).
    pub length_gradient: Vector3<f64>,
    /// `d|a - b|/da`; NaN without [`Parts::STRAIGHT_GRADIENT`].
    pub straight_gradient: Vector3<f64>,
    /// `dsigma/da`; zero for a point anchor, NaN without [`Parts::SWIVEL`].
    pub swivel_gradient: Vector3<f64>,
}

impl CableState {
    /// `dbeta/da`, from `l = r beta + |a - b|`: `(dl/da - d|a-b|/da) / r`; zero for a
    /// point anchor, NaN without [`Parts::STRAIGHT_GRADIENT`].
    pub fn wrap_gradient(&self, r: f64) -> Vector3<f64> {
        if r > 0.0 {
            (self.length_gradient - self.straight_gradient) / r
        } else {
            Vector3::zeros()
        }
    }
}

impl SwivelPulley {
    /// Evaluates the pulley model for the platform anchor at world point `a`.
    #[inline(always)]
    pub fn evaluate(&self, a: &Vector3<f64>, cable: usize) -> Result<CableState, GeometryError> {
        self.evaluate_parts(a, cable, Parts::ALL)
    }

    /// [`SwivelPulley::evaluate`] computing only `parts` of the optional parts (the
    /// others are NaN).
    // Always inlined, so the state is built in the caller's cache slot rather than
    // copied there, and a constant `parts` leaves no test (docs/estimation.md,
    // "Performance").
    #[inline(always)]
    pub fn evaluate_parts(
        &self,
        a: &Vector3<f64>,
        cable: usize,
        parts: Parts,
    ) -> Result<CableState, GeometryError> {
        let rho = a - self.d;
        let ri = self.i.dot(&rho);
        let rj = self.j.dot(&rho);
        let h = self.k.dot(&rho);
        // A plain root: hypot's overflow protection is not needed at robot scales.
        let s = (ri * ri + rj * rj).sqrt();
        // `v * 0` is 0 for a finite `v` and NaN otherwise: one comparison tests both
        // (the same test as `is_finite` on each, in fewer instructions).
        if s * 0.0 + h * 0.0 != 0.0 {
            return Err(GeometryError::NonFinite { cable });
        }
        if s < AXIS_EPS {
            return Err(GeometryError::OnSwivelAxis { cable, s });
        }
        let r = self.r;
        let gap = h * h + (s - r) * (s - r) - r * r;
        if gap <= 0.0 {
            return Err(GeometryError::InsidePulley { cable, gap });
        }
        // sigma = atan2(rj, ri) by its half-angle tangent tan(sigma/2) = rj/(s + ri) =
        // (s - ri)/rj, the form free of cancellation on each side: one atan and one
        // division cost less than atan2, and agree with it to a few ulps.
        let swivel = parts.contains(Parts::SWIVEL);
        let sigma = if swivel {
            let half = if ri >= 0.0 {
                rj / (s + ri)
            } else {
                (s - ri) / rj
            };
            2.0 * half.atan()
        } else {
            f64::NAN
        };
        // With the one above, five divisions in all: 1/s, q, 1/(1 + q^2) and 1/|a - b|,
        // each reused.
        let inv_s = 1.0 / s;
        let (sin_s, cos_s) = (rj * inv_s, ri * inv_s);
        let u = self.i * cos_s + self.j * sin_s;
        // psi = 2 atan(h/s + sqrt((h/s)^2 + 1 - 2r/s)); the root is sqrt(gap)/s, so reuse
        // `gap` (recomputing it rounds differently and can go negative just outside the
        // circle), and for h < 0 use (h + root)/s = (s - 2r)/(root - h), free of the
        // cancellation; both denominators are positive once gap > 0.
        let root = gap.sqrt();
        let q = if h >= 0.0 {
            (h + root) * inv_s
        } else {
            (s - 2.0 * r) / (root - h)
        };
        let psi = 2.0 * q.atan();
        let beta = PI - psi;
        // sin and cos of psi = 2 atan(q) from the half-angle tangent q, without sin_cos.
        let inv_q2 = 1.0 / (1.0 + q * q);
        let (sin_p, cos_p) = (2.0 * q * inv_q2, (1.0 - q * q) * inv_q2);
        let nan = Vector3::repeat(f64::NAN);
        let (center, exit_point) = if parts.contains(Parts::POINTS) {
            let center = self.d + u * r;
            let n = u * cos_p + self.k * sin_p;
            (center, center + n * r)
        } else {
            (nan, nan)
        };
        let direction = u * sin_p - self.k * cos_p;
        let straight = root;
        let straight_gradient = if parts.contains(Parts::STRAIGHT_GRADIENT) {
            (self.k * h + u * (s - r)) * (1.0 / straight)
        } else {
            nan
        };
        let swivel_gradient = if swivel {
            (self.j * cos_s - self.i * sin_s) * inv_s
        } else {
            nan
        };
        Ok(CableState {
            length: r * beta + straight,
            straight_length: straight,
            swivel_angle: Some(super::wrap_angle(sigma)),
            wrap_angle: beta,
            tangency_angle: psi,
            exit_point,
            direction,
            center,
            length_gradient: direction,
            straight_gradient,
            swivel_gradient,
        })
    }
}

impl PointAnchor {
    /// Evaluates the straight cable from the anchor to world point `a`.
    #[inline]
    pub fn evaluate(&self, a: &Vector3<f64>, cable: usize) -> Result<CableState, GeometryError> {
        let v = a - self.position;
        let l = v.norm();
        if !l.is_finite() {
            return Err(GeometryError::NonFinite { cable });
        }
        if l < AXIS_EPS {
            return Err(GeometryError::ZeroLength { cable });
        }
        let t = v / l;
        Ok(CableState {
            length: l,
            straight_length: l,
            swivel_angle: None,
            wrap_angle: 0.0,
            tangency_angle: PI,
            exit_point: self.position,
            direction: t,
            center: self.position,
            length_gradient: t,
            straight_gradient: t,
            swivel_gradient: Vector3::zeros(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn oracle_pulley() -> SwivelPulley {
        SwivelPulley {
            d: Vector3::zeros(),
            i: Vector3::x(),
            j: Vector3::y(),
            k: Vector3::z(),
            r: 0.03,
        }
    }

    #[test]
    fn wrap_beyond_pi_oracle() {
        // A wrap beyond pi (`docs/kinematics.md`, "Swivel pulley"): beta = 3.3419 rad,
        // l = 0.298247 m (published truncated to 6 decimals; exact 0.2982478).
        let st = oracle_pulley()
            .evaluate(&Vector3::new(0.02, 0.0, -0.2), 1)
            .unwrap();
        assert!(
            (st.wrap_angle - 3.3419).abs() < 5e-5,
            "beta = {}",
            st.wrap_angle
        );
        assert!((st.length - 0.298247).abs() < 1e-6, "l = {}", st.length);
        assert_eq!(st.swivel_angle, Some(0.0));
    }

    #[test]
    fn exit_point_and_direction_are_consistent() {
        let p = oracle_pulley();
        let a = Vector3::new(0.5, 0.3, -0.7);
        let st = p.evaluate(&a, 1).unwrap();
        let ab = a - st.exit_point;
        assert!((ab.norm() - st.straight_length).abs() < 1e-12);
        assert!((ab.normalize() - st.direction).norm() < 1e-12);
        // B is on the pulley circle and the cable is tangent there.
        assert!(((st.exit_point - st.center).norm() - p.r).abs() < 1e-12);
        assert!((st.exit_point - st.center).dot(&st.direction).abs() < 1e-12);
    }

    #[test]
    fn swivel_angle_agrees_with_atan2_all_round() {
        let p = oracle_pulley();
        for k in 0..=720 {
            let t = -std::f64::consts::PI + k as f64 * std::f64::consts::PI / 360.0;
            for rad in [0.05, 0.7, 3.0] {
                let a = Vector3::new(rad * t.cos(), rad * t.sin(), -0.4);
                let st = p.evaluate(&a, 1).unwrap();
                let want = super::super::wrap_angle(a.y.atan2(a.x));
                let got = st.swivel_angle.unwrap();
                assert!(
                    super::super::wrap_angle(got - want).abs() < 1e-14,
                    "t = {t}: {got} vs {want}"
                );
                assert!(got > -PI && got <= PI);
            }
        }
        // Exactly on the negative i axis, either sign of zero: pi.
        for y in [0.0, -0.0] {
            let st = p.evaluate(&Vector3::new(-0.5, y, -0.4), 1).unwrap();
            assert_eq!(st.swivel_angle, Some(PI));
        }
    }

    #[test]
    fn undefined_geometry_is_reported() {
        let p = oracle_pulley();
        assert!(matches!(
            p.evaluate(&Vector3::new(0.0, 0.0, 0.5), 3),
            Err(GeometryError::OnSwivelAxis { cable: 3, .. })
        ));
        assert!(matches!(
            p.evaluate(&Vector3::new(0.03, 0.0, 0.01), 2),
            Err(GeometryError::InsidePulley { cable: 2, .. })
        ));
        assert!(matches!(
            p.evaluate(&Vector3::new(f64::NAN, 0.0, 0.01), 2),
            Err(GeometryError::NonFinite { .. })
        ));
    }

    #[test]
    fn every_non_finite_coordinate_is_reported() {
        // The finiteness test is one comparison of `s * 0 + h * 0` with 0: an
        // infinity or NaN in any coordinate, of either sign, reaches `s` or `h`.
        let p = oracle_pulley();
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for k in 0..3 {
                let mut a = Vector3::new(0.5, 0.3, -0.7);
                a[k] = bad;
                assert!(
                    matches!(
                        p.evaluate(&a, 4),
                        Err(GeometryError::NonFinite { cable: 4 })
                    ),
                    "{a:?}"
                );
            }
        }
        // Large finite coordinates are not mistaken for non-finite ones.
        assert!(p.evaluate(&Vector3::new(1e150, -1e150, 1e150), 1).is_ok());
    }
}
