//! Platform pose `zeta = [x, y, z, roll, pitch, yaw]` and its rotation
//! `R = Rz(yaw) Ry(pitch) Rx(roll)` (`docs/kinematics.md`, "Pose and rotation").

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A pose as the 6-vector the solvers work on: `[x, y, z, roll, pitch, yaw]` (m, rad).
pub type PoseVector = Vector6<f64>;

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

impl PoseFrame {
    /// Evaluates the rotation and the rate axes of a pose vector.
    #[inline]
    pub fn new(x: &PoseVector) -> Self {
        let (sr, cr) = x[3].sin_cos();
        let (sp, cp) = x[4].sin_cos();
        let (sy, cy) = x[5].sin_cos();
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
