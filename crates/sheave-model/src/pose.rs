//! Platform pose `zeta = [x, y, z, roll, pitch, yaw]` and its rotation
//! `R = Rz(yaw) Ry(pitch) Rx(roll)` (`docs/kinematics.md`, "Pose and rotation").

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A pose as the 6-vector the solvers work on: `[x, y, z, roll, pitch, yaw]` (m, rad).
pub type PoseVector = Vector6<f64>;

/// The names of the pose coordinates in pose-vector order: `x`, `y`, `z` (m) and `roll`,
/// `pitch`, `yaw` (rad), as robot files, datasets and reports spell them.
pub const COORDINATE_NAMES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Why a text is not a pose `x,y,z,roll,pitch,yaw` ([`Pose`]'s [`FromStr`](std::str::FromStr)).
///
/// The messages say what is wrong and how to fix it, without naming where the text
/// came from: callers prefix that (the command line says `--pose`).
#[derive(Clone, Debug, PartialEq)]
pub enum PoseParseError {
    /// Not six comma-separated values.
    Count {
        /// The whole text.
        text: String,
        /// How many values it has.
        count: usize,
    },
    /// A value that is not a finite number.
    NotANumber {
        /// Its position, 1-based.
        position: usize,
        /// The value's text.
        text: String,
    },
    /// A coordinate beyond the plausible range of a robot file
    /// ([`MAX_COORDINATE`](crate::description::limits::MAX_COORDINATE) m,
    /// [`MAX_ANGLE`](crate::description::limits::MAX_ANGLE) rad).
    OutOfRange {
        /// Index in pose-vector order ([`COORDINATE_NAMES`]).
        coordinate: usize,
        /// The value (m or rad).
        value: f64,
    },
}

impl std::fmt::Display for PoseParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PoseParseError::Count { text, count } => write!(
                f,
                "`{text}` has {count} values; give six: x,y,z,roll,pitch,yaw (m, rad)"
            ),
            PoseParseError::NotANumber { position, text } => write!(
                f,
                "value {position} `{text}` is not a finite number; give x,y,z,roll,pitch,yaw in m and rad"
            ),
            PoseParseError::OutOfRange { coordinate, value } => {
                let (max, unit) = coordinate_range(*coordinate);
                write!(
                    f,
                    "{} = {value:e} {unit} is outside the plausible range -{max} to {max} {unit}; give a pose near the robot (docs/robots.md lists the ranges)",
                    COORDINATE_NAMES[*coordinate]
                )
            }
        }
    }
}

impl std::error::Error for PoseParseError {}

/// The plausible magnitude and unit of pose coordinate `k` (pose-vector order).
fn coordinate_range(k: usize) -> (f64, &'static str) {
    use crate::description::limits::{MAX_ANGLE, MAX_COORDINATE};
    if k < 3 {
        (MAX_COORDINATE, "m")
    } else {
        (MAX_ANGLE, "rad")
    }
}

impl std::str::FromStr for Pose {
    type Err = PoseParseError;

    /// Parses `x,y,z,roll,pitch,yaw` (m, rad; spaces around the values allowed). Every
    /// value must be finite and within the plausible range of a robot file.
    ///
    /// ```
    /// use sheave_model::Pose;
    /// let p: Pose = "0.1, -0.2, 1.0, 0, 0, 0.5".parse().unwrap();
    /// assert_eq!(p, Pose::new(0.1, -0.2, 1.0, 0.0, 0.0, 0.5));
    /// assert!("1,2".parse::<Pose>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<&str> = s.split(',').map(str::trim).collect();
        if v.len() != 6 {
            return Err(PoseParseError::Count {
                text: s.to_string(),
                count: v.len(),
            });
        }
        let mut x = [0.0; 6];
        for (k, t) in v.iter().enumerate() {
            x[k] = match t.parse::<f64>() {
                Ok(f) if f.is_finite() => f,
                _ => {
                    return Err(PoseParseError::NotANumber {
                        position: k + 1,
                        text: t.to_string(),
                    });
                }
            };
        }
        for (k, value) in x.iter().enumerate() {
            if value.abs() > coordinate_range(k).0 {
                return Err(PoseParseError::OutOfRange {
                    coordinate: k,
                    value: *value,
                });
            }
        }
        Ok(Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]))
    }
}

/// Wraps an angle to the half-open interval (-pi, pi].
///
/// ```
/// use sheave_model::wrap_angle;
/// assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// assert!((wrap_angle(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// ```
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor();
    // `w` is in [-pi, pi); move -pi (and rounding spill) to +pi.
    if w <= -PI {
        w + 2.0 * PI
    } else if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

/// Platform pose: position of the platform reference point P in the world frame O
/// and roll-pitch-yaw angles of the platform frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position of P in O (m).
    pub position: Vector3<f64>,
    /// Roll, pitch, yaw (rad); `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            position: Vector3::zeros(),
            rpy: Vector3::zeros(),
        }
    }
}

impl Pose {
    /// A pose from its six components (m, m, m, rad, rad, rad).
    pub fn new(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Self {
        Pose {
            position: Vector3::new(x, y, z),
            rpy: Vector3::new(roll, pitch, yaw),
        }
    }

    /// The pose from the solvers' 6-vector.
    pub fn from_vector(v: &PoseVector) -> Self {
        Pose::new(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    /// The solvers' 6-vector of this pose.
    pub fn to_vector(&self) -> PoseVector {
        Vector6::new(
            self.position.x,
            self.position.y,
            self.position.z,
            self.rpy.x,
            self.rpy.y,
            self.rpy.z,
        )
    }

    /// Rotation matrix `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_rpy(self.rpy.x, self.rpy.y, self.rpy.z)
    }

    /// World coordinates `a = p + R a'` of a platform point `a'`.
    pub fn transform_point(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.rotation() * local
    }

    /// `true` when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(self.rpy.iter())
            .all(|v| v.is_finite())
    }

    /// Position error `|p_a - p_b|` (m).
    pub fn position_error(&self, other: &Pose) -> f64 {
        (self.position - other.position).norm()
    }

    /// Orientation error: the rotation angle of `R_other^T R_self` (rad, in [0, pi]).
    pub fn orientation_error(&self, other: &Pose) -> f64 {
        rotation_angle(&(other.rotation().transpose() * self.rotation()))
    }
}

/// The angle (rad, in [0, pi]) of a rotation matrix.
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    // atan2 of |axis * sin| and cos is accurate near 0 and pi, unlike acos of the trace.
    let c = 0.5 * (r.trace() - 1.0);
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = 0.5 * v.norm();
    s.atan2(c)
}

/// Rotation matrix `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rotation_rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    PoseFrame::new(&Vector6::new(0.0, 0.0, 0.0, roll, pitch, yaw)).rotation
}

/// Roll, pitch, yaw of a rotation matrix (the inverse of [`rotation_rpy`]); pitch in
/// [-pi/2, pi/2].
pub fn rpy_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let pitch = (-r[(2, 0)]).atan2((r[(0, 0)].powi(2) + r[(1, 0)].powi(2)).sqrt());
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    Vector3::new(roll, pitch, yaw)
}

/// The rotation of a pose together with the axes that map roll-pitch-yaw rates to the
/// angular velocity: `omega = w_roll droll + w_pitch dpitch + w_yaw dyaw`.
///
/// For a platform point, `d(R a')/d(angle_k) = w_k x (R a')`, which is how every pose
/// Jacobian in sheave is built (docs/kinematics.md).
#[derive(Clone, Copy, Debug)]
pub struct PoseFrame {
    /// Position of P in O.
    pub position: Vector3<f64>,
    /// `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rotation: Matrix3<f64>,
    /// `[w_roll, w_pitch, w_yaw]` as columns: `R e_x`, `Rz(yaw) e_y`, `e_z`. Their
    /// structural zeros (`w_pitch` has no z component, `w_yaw` is `e_z`) are relied on
    /// by [`PoseFrame::point_gradient_row`]; build frames with [`PoseFrame::new`].
    pub rate_axes: Matrix3<f64>,
}

/// At or below this `|x|` (`pi/4`), [`sin_cos`] evaluates its own polynomials.
const SMALL_ANGLE: f64 = std::f64::consts::FRAC_PI_4;

/// `S(z) = (sin x - x) / x^3` and `C(z) = (cos x - 1 + z/2) / z^2`, `z = x^2 <=
/// (pi/4)^2`: coefficients of `z^0` to `z^5` (the Taylor series' `-1/3!, 1/5!, ...` and
/// `1/4!, -1/6!, ...`, adjusted for the interval), fitted by weighted least squares
/// iterated to the minimax relative error (Lawson's algorithm, 150-bit precision):
/// `1.1e-17` for the sine, `1.1e-18` for the cosine.
const SIN: [f64; 6] = [
    -0.166_666_666_666_666_3,
    0.008_333_333_333_322_118,
    -0.000_198_412_698_295_890_97,
    2.755_731_362_125_504_2e-6,
    -2.505_074_774_488_676_2e-8,
    1.589_622_922_382_360_7e-10,
];
const COS: [f64; 6] = [
    0.041_666_666_666_666_595,
    -0.001_388_888_888_887_305_6,
    2.480_158_728_885_084e-5,
    -2.755_731_417_907_392e-7,
    2.087_570_081_452_03e-9,
    -1.135_853_521_688_412_9e-11,
];

/// `(sin x, cos x)`: for a platform's angles, `|x| <= pi/4`, two inlined polynomials
/// in `x^2` by Estrin's scheme (three products deep), faithfully rounded (at most 0.79
/// ulp from the exact value on 100 000 angles against a 160-bit reference) and within
/// 1 ulp of the C library's; beyond, the C library's `sin_cos`. The rotation of every evaluation starts with
/// three of them, so their chain heads the evaluation's (docs/estimation.md,
/// "Real-time design").
#[inline(always)]
fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > SMALL_ANGLE {
        return x.sin_cos();
    }
    let z = x * x;
    let (z2, z4) = (z * z, (z * z) * (z * z));
    let estrin = |c: &[f64; 6]| (c[0] + c[1] * z) + (c[2] + c[3] * z) * z2 + (c[4] + c[5] * z) * z4;
    // The sign of x keeps sin(-0) = -0.
    let sin = (x + x * z * estrin(&SIN)).copysign(x);
    // 1 - z/2 rounds by up to half an ulp of the result; its rounding error
    // ((1 - w) - z/2, exact) is added back with the polynomial's term, which keeps
    // the cosine within 1 ulp of the exact value (as fdlibm's kernel cosine does).
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z2 * estrin(&COS));
    (sin, cos)
}

impl PoseFrame {
    /// Evaluates the rotation and the rate axes of a pose vector.
    #[inline]
    pub fn new(x: &PoseVector) -> Self {
        let (sr, cr) = sin_cos(x[3]);
        let (sp, cp) = sin_cos(x[4]);
        let (sy, cy) = sin_cos(x[5]);
        let rotation = Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        let rate_axes = Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0);
        PoseFrame {
            position: Vector3::new(x[0], x[1], x[2]),
            rotation,
            rate_axes,
        }
    }

    /// World position `a = p + R a'` of a platform point and the offset `R a'`.
    #[inline]
    pub fn point(&self, local: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let offset = self.rotation * local;
        (self.position + offset, offset)
    }

    /// Pose-Jacobian row of a scalar `f(a)` with gradient `g = df/da` at the platform
    /// point whose rotated offset is `offset = R a'`: `[g, (w_k x offset) . g]`.
    #[inline]
    pub fn point_gradient_row(&self, g: &Vector3<f64>, offset: &Vector3<f64>) -> [f64; 6] {
        // (w x o) . g = w . (o x g); w_pitch has no z component and w_yaw is e_z.
        let og = offset.cross(g);
        let w = &self.rate_axes;
        [
            g.x,
            g.y,
            g.z,
            w[(0, 0)] * og.x + w[(1, 0)] * og.y + w[(2, 0)] * og.z,
            w[(0, 1)] * og.x + w[(1, 1)] * og.y,
            og.z,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inlined_sine_and_cosine_are_within_one_ulp_of_the_c_library() {
        // Distance in units in the last place of two finite doubles of one sign.
        let ulps = |a: f64, b: f64| -> u64 {
            if a == b {
                return 0;
            }
            assert_eq!(a.signum(), b.signum(), "{a} vs {b}");
            (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
        };
        let mut worst = (0, 0);
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            worst = (worst.0.max(ulps(s, ws)), worst.1.max(ulps(c, wc)));
        };
        // Evenly over the polynomials' interval and over 300 decades towards zero,
        // both signs, the borders and a few angles beyond them (the C library's).
        let n = 1_000_000;
        for k in 0..=n {
            let x = SMALL_ANGLE * k as f64 / n as f64;
            check(x);
            check(-x);
            check(SMALL_ANGLE * 10f64.powf(-300.0 * k as f64 / n as f64));
        }
        for k in -20_i64..=20 {
            check(f64::from_bits((SMALL_ANGLE.to_bits() as i64 + k) as u64));
        }
        for x in [1.0, -2.0, 3.0, 1e3] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0_f64).to_bits());
        assert!(
            worst.0 <= 1 && worst.1 <= 1,
            "worst (sin, cos) {worst:?} ulp"
        );
    }

    #[test]
    fn parses_a_pose_and_names_each_problem() {
        let p: Pose = " 1, 2,3 ,0.1,-0.2,0.3".parse().unwrap();
        assert_eq!(p, Pose::new(1.0, 2.0, 3.0, 0.1, -0.2, 0.3));
        assert_eq!(
            "1,2".parse::<Pose>(),
            Err(PoseParseError::Count {
                text: "1,2".into(),
                count: 2
            })
        );
        assert_eq!(
            "1,2,nan,0,0,0".parse::<Pose>(),
            Err(PoseParseError::NotANumber {
                position: 3,
                text: "nan".into()
            })
        );
        assert_eq!(
            "0,0,0,0,4,0".parse::<Pose>(),
            Err(PoseParseError::OutOfRange {
                coordinate: 4,
                value: 4.0
            })
        );
        let e = "0,0,0,0,4,0".parse::<Pose>().unwrap_err().to_string();
        assert!(e.starts_with("pitch = 4e0 rad is outside"), "{e}");
        // 1 km is plausible, 1.001 km is not.
        assert!("1000,0,0,0,0,0".parse::<Pose>().is_ok());
        assert!("1001,0,0,0,0,0".parse::<Pose>().is_err());
    }

    #[test]
    fn coordinate_names_follow_the_pose_vector() {
        use crate::Coordinate;
        for c in Coordinate::ALL {
            assert_eq!(c.name(), COORDINATE_NAMES[c.index()]);
        }
        assert_eq!(COORDINATE_NAMES[5], "yaw");
    }

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-12);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
        for k in -20..20 {
            let a = 0.3 + k as f64 * 2.0 * PI;
            assert!((wrap_angle(a) - 0.3).abs() < 1e-9);
        }
    }

    #[test]
    fn rpy_round_trip() {
        let r = rotation_rpy(0.1, -0.4, 2.5);
        let e = rpy_from_rotation(&r);
        assert!((e - Vector3::new(0.1, -0.4, 2.5)).norm() < 1e-12);
        let f = PoseFrame::new(&Pose::new(0., 0., 0., 0.1, -0.4, 2.5).to_vector());
        assert!((f.rotation - r).norm() < 1e-15);
    }

    #[test]
    fn rotation_is_z_y_x() {
        let r = rotation_rpy(0.2, 0.3, 0.4);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.4);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.2);
        assert!((r - (rz * ry * rx).into_inner()).norm() < 1e-14);
    }

    #[test]
    fn orientation_error_is_angle() {
        let a = Pose::new(0., 0., 0., 0., 0., 0.3);
        let b = Pose::new(0., 0., 0., 0., 0., -0.2);
        assert!((a.orientation_error(&b) - 0.5).abs() < 1e-12);
        assert!(a.orientation_error(&a).abs() < 1e-12);
    }
}
