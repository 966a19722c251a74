//! Second-order kinematics the statics solvers need: first and second derivatives of
//! the rotation `R = Rz(yaw) Ry(pitch) Rx(roll)` with respect to the roll-pitch-yaw
//! angles, the pose gradient and pose Hessian of each cable length, and the gravity
//! potential with its gradient and Hessian.
//!
//! Pose coordinates are `zeta = [x, y, z, roll, pitch, yaw]` (`docs/datasets.md`, "Conventions"). All
//! derivatives are analytic; `tests` checks them against finite differences.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use sheave_model::{Cable, CableState, FrameAnchor, GeometryError, PoseVector};

/// Standard gravity (m/s^2), `docs/kinematics.md`: `g = [0, 0, -9.80665]`.
pub const GRAVITY: f64 = 9.80665;

/// A pose with its rotation and the rotation's first and second angle derivatives.
#[derive(Clone, Copy, Debug)]
pub struct RotationDerivatives {
    /// Position of P in O (m).
    pub position: Vector3<f64>,
    /// `R`.
    pub r: Matrix3<f64>,
    /// `dR/d(roll)`, `dR/d(pitch)`, `dR/d(yaw)`.
    pub d1: [Matrix3<f64>; 3],
    /// `d2R/d(angle_j)d(angle_k)` (symmetric in j, k).
    pub d2: [[Matrix3<f64>; 3]; 3],
}

impl RotationDerivatives {
    /// Evaluates the rotation derivatives at pose `x`.
    pub fn new(x: &PoseVector) -> Self {
        let (sr, cr) = x[3].sin_cos();
        let (sp, cp) = x[4].sin_cos();
        let (sy, cy) = x[5].sin_cos();
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let rx1 = Matrix3::new(0.0, 0.0, 0.0, 0.0, -sr, -cr, 0.0, cr, -sr);
        let rx2 = Matrix3::new(0.0, 0.0, 0.0, 0.0, -cr, sr, 0.0, -sr, -cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let ry1 = Matrix3::new(-sp, 0.0, cp, 0.0, 0.0, 0.0, -cp, 0.0, -sp);
        let ry2 = Matrix3::new(-cp, 0.0, -sp, 0.0, 0.0, 0.0, sp, 0.0, -cp);
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        let rz1 = Matrix3::new(-sy, -cy, 0.0, cy, -sy, 0.0, 0.0, 0.0, 0.0);
        let rz2 = Matrix3::new(-cy, sy, 0.0, -sy, -cy, 0.0, 0.0, 0.0, 0.0);
        let zy = rz * ry;
        let r = zy * rx;
        let d1 = [zy * rx1, rz * ry1 * rx, rz1 * ry * rx];
        let d00 = zy * rx2;
        let d11 = rz * ry2 * rx;
        let d22 = rz2 * ry * rx;
        let d01 = rz * ry1 * rx1;
        let d02 = rz1 * ry * rx1;
        let d12 = rz1 * ry1 * rx;
        RotationDerivatives {
            position: Vector3::new(x[0], x[1], x[2]),
            r,
            d1,
            d2: [[d00, d01, d02], [d01, d11, d12], [d02, d12, d22]],
        }
    }

    /// The 3x6 Jacobian `da/dzeta` of the world point `a = p + R a'`.
    pub fn point_jacobian(&self, local: &Vector3<f64>) -> nalgebra::Matrix3x6<f64> {
        let mut j = nalgebra::Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        for k in 0..3 {
            j.set_column(3 + k, &(self.d1[k] * local));
        }
        j
    }
}

/// One cable evaluated to second order at a pose.
#[derive(Clone, Copy, Debug)]
pub struct CableEval {
    /// The first-order kinematics (`docs/kinematics.md`).
    pub state: CableState,
    /// World position of the platform anchor A.
    pub anchor: Vector3<f64>,
    /// `dl/dzeta`.
    pub gradient: Vector6<f64>,
    /// `d2l/dzeta2`.
    pub hessian: Matrix6<f64>,
    /// `da/dzeta` (3x6).
    pub point_jacobian: nalgebra::Matrix3x6<f64>,
}

/// `dt/da` for the cable direction `t` at platform point `a` (symmetric 3x3).
///
/// Pulley: `t = sin(psi) u - cos(psi) k`; moving A along `w = k x u` swivels the
/// pulley by `dsigma = w.da / s`, turning `u` into `w` (term `sin(psi)/s w w^T`);
/// moving A along the exit normal `n` turns the tangent about the exit point by
/// `dpsi = n.da / |a - b|` (term `n n^T / |a - b|`). Point anchor: `(I - t t^T)/l`.
pub fn direction_derivative(
    anchor: &FrameAnchor,
    st: &CableState,
    a: &Vector3<f64>,
) -> Matrix3<f64> {
    match anchor {
        FrameAnchor::SwivelPulley(p) => {
            let u = (st.center - p.d) / p.r;
            let s = u.dot(&(a - p.d));
            let w = p.k.cross(&u);
            let n = (st.exit_point - st.center) / p.r;
            let (sp, _) = st.tangency_angle.sin_cos();
            w * w.transpose() * (sp / s) + n * n.transpose() / st.straight_length
        }
        FrameAnchor::Point(_) => {
            let t = st.direction;
            (Matrix3::identity() - t * t.transpose()) / st.length
        }
    }
}

/// Evaluates cable `cable` at the pose whose rotation derivatives are `rd`, with the
/// pose gradient and Hessian of its length.
pub fn eval_cable(cable: &Cable, rd: &RotationDerivatives) -> Result<CableEval, GeometryError> {
    let local = cable.platform_anchor;
    let a = rd.position + rd.r * local;
    let st = cable.anchor.evaluate(&a, cable.index)?;
    let ja = rd.point_jacobian(&local);
    let t = st.direction;
    let gradient = ja.transpose() * t;
    let dt = direction_derivative(&cable.anchor, &st, &a);
    let mut hessian = ja.transpose() * dt * ja;
    for j in 0..3 {
        for k in 0..3 {
            hessian[(3 + j, 3 + k)] += t.dot(&(rd.d2[j][k] * local));
        }
    }
    Ok(CableEval {
        state: st,
        anchor: a,
        gradient,
        hessian,
        point_jacobian: ja,
    })
}

/// Gravity potential `U = m g0 z_G` of a mass `mass` (kg) whose centre of gravity is
/// `cog` in the platform frame, with its pose gradient and Hessian.
pub fn gravity_terms(
    rd: &RotationDerivatives,
    mass: f64,
    cog: &Vector3<f64>,
) -> (f64, Vector6<f64>, Matrix6<f64>) {
    let mg = mass * GRAVITY;
    let u = mg * (rd.position.z + (rd.r * cog).z);
    let mut g = Vector6::zeros();
    g[2] = mg;
    for k in 0..3 {
        g[3 + k] = mg * (rd.d1[k] * cog).z;
    }
    let mut h = Matrix6::zeros();
    for j in 0..3 {
        for k in 0..3 {
            h[(3 + j, 3 + k)] = mg * (rd.d2[j][k] * cog).z;
        }
    }
    (u, g, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sheave_model::jacobian_check::{Tolerance, central_difference, compare};
    use sheave_model::{PoseFrame, Robot};

    fn robots() -> Vec<Robot> {
        ["irma4u", "ipanema3", "robocrane"]
            .iter()
            .map(|n| {
                Robot::load(format!(
                    "{}/../../robots/{n}.toml",
                    env!("CARGO_MANIFEST_DIR")
                ))
                .unwrap()
            })
            .collect()
    }

    #[test]
    fn rotation_derivatives_match_pose_frame_and_differences() {
        let x = PoseVector::new(0.1, -0.2, 0.5, 0.3, -0.4, 1.1);
        let rd = RotationDerivatives::new(&x);
        let f = PoseFrame::new(&x);
        assert!((rd.r - f.rotation).norm() < 1e-14);
        let a = Vector3::new(0.2, -0.1, 0.3);
        let ja = rd.point_jacobian(&a);
        for k in 0..3 {
            let via_axes = f.rate_axes.column(k).cross(&(f.rotation * a));
            assert!((ja.column(3 + k) - via_axes).norm() < 1e-13);
        }
        let h = 1e-6;
        for j in 0..3 {
            let mut xp = x;
            xp[3 + j] += h;
            let mut xm = x;
            xm[3 + j] -= h;
            let (p, m) = (RotationDerivatives::new(&xp), RotationDerivatives::new(&xm));
            for k in 0..3 {
                let fd = (p.d1[k] - m.d1[k]) / (2.0 * h);
                assert!((fd - rd.d2[j][k]).norm() < 1e-8, "d2[{j}][{k}]");
            }
        }
    }

    /// Central differences with step 1e-6; gradients to 1e-7 (plus 1e-8 of the
    /// gradient's norm: gravity's is ~130 N), Hessian rows to 1e-5 (absolute and
    /// relative to the row).
    const GRADIENT: Tolerance = Tolerance {
        step: 1e-6,
        atol: 1e-7,
        rtol: 1e-8,
    };
    const HESSIAN: Tolerance = Tolerance {
        step: 1e-6,
        atol: 1e-5,
        rtol: 1e-5,
    };

    /// Checks `value`'s gradient `grad` and Hessian `hess` at `x` by central differences.
    fn check_second_order(
        what: &str,
        x: &PoseVector,
        value: impl Fn(&PoseVector) -> (f64, Vector6<f64>),
        grad: &Vector6<f64>,
        hess: &Matrix6<f64>,
    ) {
        let fd =
            central_difference(|y| Ok::<f64, ()>(value(y).0), x, GRADIENT.step, false).unwrap();
        compare(grad.as_slice(), &fd, &GRADIENT).unwrap_or_else(|m| panic!("{what} gradient {m}"));
        for j in 0..6 {
            let fd = central_difference(|y| Ok::<f64, ()>(value(y).1[j]), x, HESSIAN.step, false)
                .unwrap();
            let row: Vec<f64> = hess.row(j).iter().copied().collect();
            compare(&row, &fd, &HESSIAN).unwrap_or_else(|m| panic!("{what} Hessian row {j} {m}"));
        }
    }

    #[test]
    fn cable_gradient_and_hessian_match_finite_differences() {
        for robot in robots() {
            let x =
                robot.home().to_vector() + PoseVector::new(0.05, -0.03, 0.02, 0.04, -0.03, 0.05);
            let rd = RotationDerivatives::new(&x);
            for c in robot.cables() {
                let e = eval_cable(c, &rd).unwrap();
                let value = |y: &PoseVector| {
                    let ey = eval_cable(c, &RotationDerivatives::new(y)).unwrap();
                    (ey.state.length, ey.gradient)
                };
                let what = format!("{} cable {}", robot.name(), c.index);
                check_second_order(&what, &x, value, &e.gradient, &e.hessian);
            }
        }
    }

    #[test]
    fn gravity_gradient_and_hessian_match_finite_differences() {
        let cog = Vector3::new(0.01, -0.02, 0.173);
        let x = PoseVector::new(0.1, 0.2, 0.6, 0.2, -0.1, 0.7);
        let (_, g, hm) = gravity_terms(&RotationDerivatives::new(&x), 13.0, &cog);
        let value = |y: &PoseVector| {
            let (u, gy, _) = gravity_terms(&RotationDerivatives::new(y), 13.0, &cog);
            (u, gy)
        };
        check_second_order("gravity", &x, value, &g, &hm);
    }
}
