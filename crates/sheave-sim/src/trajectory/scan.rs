//! The `scan` trajectory: a polyline (explicit waypoints or a raster) sampled at
//! constant speed, back and forth until the number of samples exists.

use super::{MAX_STEPS, Raster, Step, TrajectorySource, raster::raster_points};
use crate::simulator::check_memory;
use sheave_model::{Error, Location};
use sheave_model::{PoseVector, Robot};

/// The fields of a `scan` trajectory, as `Trajectory::fields` matched them.
pub(super) struct ScanFields<'a> {
    /// Speed along the path (m/s).
    pub speed: f64,
    /// Sample period (s).
    pub sample_period: f64,
    /// Number of samples.
    pub samples: usize,
    /// Explicit waypoints.
    pub waypoints: &'a [[f64; 6]],
    /// Generated serpentine path (used when `waypoints` is empty).
    pub raster: Option<&'a Raster>,
}

impl TrajectorySource {
    /// Expands a `scan` trajectory into steps for `robot`, at most `limit` recorded ones.
    pub(super) fn expand_scan(
        &self,
        scan: ScanFields<'_>,
        robot: &Robot,
        limit: Option<usize>,
    ) -> Result<Vec<Step>, Error> {
        let file = self.path.display().to_string();
        let bad = |what: String, fix: &str| Error::new(Location::text(&file, 0, 0, ""), what, fix);
        let ScanFields {
            speed,
            sample_period,
            samples,
            waypoints,
            raster,
        } = scan;
        if !(speed.is_finite() && speed > 0.0 && sample_period.is_finite() && sample_period > 0.0) {
            return Err(bad(
                format!("`speed` ({speed}) and `sample_period` ({sample_period}) must be positive"),
                "give m/s and s, e.g. speed = 0.01, sample_period = 0.1",
            ));
        }
        if samples == 0 {
            return Err(bad(
                "`samples` = 0: the scan would write an empty dataset".into(),
                "give the number of samples to record, e.g. samples = 1000",
            ));
        }
        if samples > MAX_STEPS {
            return Err(bad(
                format!(
                    "`samples` = {samples} is more than the {MAX_STEPS} a run may hold in memory"
                ),
                "split the scan into several files, or lower `samples`",
            ));
        }
        let n = limit.map_or(samples, |l| l.min(samples));
        check_memory(robot, n, n).map_err(|m| {
            bad(
                m,
                "lower `samples` (or --samples), or split the scan into several files",
            )
        })?;
        let pts: Vec<PoseVector> = if !waypoints.is_empty() {
            waypoints
                .iter()
                .map(|w| PoseVector::from_row_slice(w))
                .collect()
        } else if let Some(r) = raster {
            raster_points(r, robot).map_err(|m| match m.split_once("; ") {
                Some((what, fix)) => bad(what.to_string(), fix),
                None => bad(m, "fix the [raster] table"),
            })?
        } else {
            return Err(bad(
                "a scan needs `waypoints` or a `[raster]`".into(),
                "add one of them",
            ));
        };
        if pts.len() < 2 || pts.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(bad(
                "a scan needs at least two finite waypoints".into(),
                "list [x, y, z, roll, pitch, yaw] waypoints",
            ));
        }
        let path: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let ds = speed * sample_period;
        if !(path > 0.0 && path.is_finite()) {
            return Err(bad(
                format!("the scan's path has length {path} m: its waypoints coincide"),
                "give at least two different waypoints",
            ));
        }
        if ds.is_nan() || ds > path {
            return Err(bad(
                format!(
                    "one sample advances `speed` x `sample_period` = {ds:.3e} m, more than the whole path ({path:.3e} m)"
                ),
                "lower `speed` or `sample_period` so that a sample advances less than the path's length",
            ));
        }
        Ok(scan_steps(&pts, speed, sample_period, n))
    }
}

/// Samples a polyline at constant speed, ping-ponging until `n` samples exist. Each
/// linear segment (and each traversal direction) gets its own id. Every inner
/// iteration writes a step, and a pass over the path that writes none ends the
/// expansion (the caller refuses a path shorter than one step), so the work is
/// bounded by `n` steps.
fn scan_steps(pts: &[PoseVector], speed: f64, period: f64, n: usize) -> Vec<Step> {
    let ds = speed * period;
    let mut steps = Vec::with_capacity(n);
    let mut order: Vec<PoseVector> = pts.to_vec();
    let mut seg_base = 0i64;
    let mut carry = 0.0; // distance already travelled into the current segment
    'outer: loop {
        let before = steps.len();
        for s in 0..order.len() - 1 {
            let (a, b) = (order[s], order[s + 1]);
            // Path length: translation, with rotations counted at 1 m per rad (assumed).
            let len = (b - a).norm();
            let mut d = carry;
            while d < len || (len == 0.0 && d == 0.0) {
                if steps.len() >= n {
                    break 'outer;
                }
                let f = if len > 0.0 { d / len } else { 0.0 };
                steps.push(Step {
                    t: steps.len() as f64 * period,
                    pose: a + (b - a) * f,
                    segment: seg_base + s as i64,
                    record: true,
                });
                d += ds;
                if len == 0.0 {
                    break;
                }
            }
            carry = d - len;
        }
        seg_base += order.len() as i64 - 1;
        order.reverse();
        if steps.len() >= n || steps.len() == before {
            break;
        }
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_runs_at_speed_and_counts_samples() {
        let pts = vec![
            PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0),
            PoseVector::new(0.1, 0.0, 0.6, 0.0, 0.0, 0.0),
        ];
        let s = scan_steps(&pts, 0.01, 0.1, 250);
        assert_eq!(s.len(), 250);
        // 1 mm per sample along x, then back.
        assert!((s[1].pose[0] - 0.001).abs() < 1e-12);
        assert!((s[100].pose[0] - 0.1).abs() < 1e-9 && s[100].segment == 1);
        assert!((s[150].pose[0] - 0.05).abs() < 1e-9);
        assert!((s[249].t - 24.9).abs() < 1e-12);
    }

    #[test]
    fn scan_expansion_ends_on_degenerate_paths() {
        // Coinciding waypoints and a step longer than the path: the expansion ends
        // (the loader refuses both before; this is the expansion's own bound).
        let p = PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0);
        assert!(scan_steps(&[p, p], 0.01, 0.1, 10).len() <= 10);
        let q = PoseVector::new(0.01, 0.0, 0.6, 0.0, 0.0, 0.0);
        assert!(scan_steps(&[p, q], 1e300, 0.1, 10).len() <= 10);
    }
}
