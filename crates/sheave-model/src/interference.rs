//! Cable-cable interference at a pose: the minimum distance between the straight
//! segments of every pair of cables (`docs/kinematics.md`, "Cable interference").
//!
//! Each cable is the straight segment from its exit point B (the pulley's tangent
//! point, or a point anchor's position) to its platform anchor A. The arc wrapped on a
//! pulley is left out: it lies within the pulley's radius of the entry point, where
//! cables of different pulleys do not meet. Two cables that share an end point (the
//! same frame anchor, as the RoboCrane's pairs do, or the same platform anchor) meet
//! there by design; such a pair interferes only when the segments overlap along a
//! line.

use crate::cable::GeometryError;
use crate::description::SAME_POINT;
use crate::pose::{Pose, PoseFrame};
use crate::robot::Robot;
use nalgebra::Vector3;

/// The clearance below which two cables count as interfering (m). Assumed: two cable
/// radii of a thick (10 mm) rope; thinner cables may come closer, and a user who knows
/// the diameter can compare [`CablePair::distance`] directly.
pub const CABLE_CLEARANCE: f64 = 0.01;

/// Angle below which two segments from a shared end point run along one line (rad).
/// Assumed.
pub const COLLINEAR_ANGLE: f64 = 1e-6;

/// The straight part of one cable at a pose (m, world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableSegment {
    /// Exit point B: the pulley's tangent point, or a point anchor's position.
    pub exit: Vector3<f64>,
    /// Platform anchor A.
    pub anchor: Vector3<f64>,
}

/// Two cables' closest approach at a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CablePair {
    /// The lower cable index (1-based).
    pub first: usize,
    /// The higher cable index (1-based).
    pub second: usize,
    /// Minimum distance between the two straight segments (m).
    pub distance: f64,
    /// The segments share an end point (a common frame or platform anchor).
    pub shared_end: bool,
    /// Angle between the two segments at their shared end (rad); `None` without one.
    pub angle_at_shared_end: Option<f64>,
}

impl CablePair {
    /// Whether the pair interferes: closer than `clearance` without sharing an end, or
    /// overlapping along a line from a shared end.
    pub fn interferes(&self, clearance: f64) -> bool {
        match self.angle_at_shared_end {
            Some(a) => a < COLLINEAR_ANGLE,
            None => self.distance < clearance,
        }
    }
}

/// Minimum distance between segments `p0-p1` and `q0-q1` (Ericson, "Real-Time
/// Collision Detection", section 5.1.9). Degenerate (zero-length) segments are
/// handled as points.
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let eps = 1e-300;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-15 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

impl Robot {
    /// The straight segment B-A of every cable at `pose`, in index order.
    pub fn cable_segments(&self, pose: &Pose) -> Result<Vec<CableSegment>, GeometryError> {
        let frame = PoseFrame::new(&pose.to_vector());
        self.cables
            .iter()
            .map(|c| {
                let (a, _) = frame.point(&c.platform_anchor);
                c.anchor.evaluate(&a, c.index).map(|s| CableSegment {
                    exit: s.exit_point,
                    anchor: a,
                })
            })
            .collect()
    }

    /// Every pair of cables with its closest approach at `pose`, closest first.
    pub fn cable_pairs(&self, pose: &Pose) -> Result<Vec<CablePair>, GeometryError> {
        let seg = self.cable_segments(pose)?;
        let mut out = Vec::new();
        for (i, s1) in seg.iter().enumerate() {
            for (j, s2) in seg.iter().enumerate().skip(i + 1) {
                let (b1, a1, b2, a2) = (&s1.exit, &s1.anchor, &s2.exit, &s2.anchor);
                let distance = segment_distance(b1, a1, b2, a2);
                // A shared end: the two other ends seen from it.
                let shared = [(b1, a1, b2, a2), (a1, b1, a2, b2)]
                    .into_iter()
                    .find(|(p, _, q, _)| (*p - *q).norm() < SAME_POINT)
                    .map(|(p, u, _, v)| {
                        let (du, dv) = (u - p, v - p);
                        du.angle(&dv)
                    });
                out.push(CablePair {
                    first: i + 1,
                    second: j + 1,
                    distance,
                    shared_end: shared.is_some(),
                    angle_at_shared_end: shared,
                });
            }
        }
        out.sort_by(|x, y| x.distance.total_cmp(&y.distance));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn distance_oracles() {
        // Crossing segments.
        let d = segment_distance(
            &v(-1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(0.0, -1.0, 0.0),
            &v(0.0, 1.0, 0.0),
        );
        assert!(d < 1e-15, "{d}");
        // Skew lines 0.3 apart.
        let d = segment_distance(
            &v(-1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(0.0, -1.0, 0.3),
            &v(0.0, 1.0, 0.3),
        );
        assert!((d - 0.3).abs() < 1e-12, "{d}");
        // Parallel, offset along the line: end to end.
        let d = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(2.0, 0.0, 0.0),
            &v(3.0, 0.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-12, "{d}");
        // Closest points beyond the ends of one segment.
        let d = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(2.0, -1.0, 0.0),
            &v(2.0, 1.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-12, "{d}");
    }
}
