//! The `grid` trajectory: static poses on a grid, each settled and then recorded.

use super::{Fields, MAX_STEPS, Step, TrajectorySource};
use crate::simulator::check_memory;
use sheave_model::{Error, Location};
use sheave_model::{PoseVector, Robot};

/// The fields of a `grid` trajectory, as `Trajectory::fields` matched them.
pub(super) struct GridFields<'a> {
    /// x values (m).
    pub x: &'a [f64],
    /// y values (m).
    pub y: &'a [f64],
    /// Height (m).
    pub z: f64,
    /// Roll, pitch, yaw (rad).
    pub orientation: [f64; 3],
    /// Settle time per pose (s).
    pub settle: f64,
    /// Recording time per pose (s).
    pub record: f64,
    /// Sample period while recording (s).
    pub sample_period: f64,
    /// Time step while settling (s).
    pub settle_step: f64,
    /// Visit the rows alternately left-right and right-left.
    pub serpentine: bool,
}

impl GridFields<'_> {
    /// The poses in visiting order, after checking the grid (see
    /// [`TrajectorySource::grid_poses`]); `file` names the trajectory in errors.
    fn poses(&self, file: &str) -> Result<Vec<PoseVector>, Error> {
        let bad = |what: String, fix: &str| Error::new(Location::text(file, 0, 0, ""), what, fix);
        let GridFields {
            x,
            y,
            z,
            orientation,
            settle,
            record,
            sample_period,
            settle_step,
            serpentine,
        } = *self;
        let finite = x
            .iter()
            .chain(y)
            .chain(&orientation)
            .chain(&[z, settle, record, sample_period, settle_step])
            .all(|v| v.is_finite());
        if !finite
            || x.is_empty()
            || y.is_empty()
            || sample_period <= 0.0
            || settle_step <= 0.0
            || settle < 0.0
            || record < 0.0
        {
            return Err(bad(
                "a grid needs non-empty finite `x` and `y`, a finite `z` and `orientation`, non-negative `settle`, `record` and positive `sample_period`, `settle_step`".into(),
                "see models/trajectories/ipanema3-grid.toml",
            ));
        }
        let expanded =
            (x.len() * y.len()) as f64 * (settle / settle_step + record / sample_period + 2.0);
        if expanded > MAX_STEPS as f64 {
            return Err(bad(
                format!(
                    "the grid expands to about {expanded:.3e} steps, more than the {MAX_STEPS} a run may hold"
                ),
                "lengthen `settle_step` or `sample_period`, or shorten `settle` or `record`",
            ));
        }
        let mut poses = Vec::with_capacity(x.len() * y.len());
        for (row, &yv) in y.iter().enumerate() {
            let reversed = serpentine && row % 2 == 1;
            let xs: Box<dyn Iterator<Item = &f64>> = if reversed {
                Box::new(x.iter().rev())
            } else {
                Box::new(x.iter())
            };
            for &xv in xs {
                poses.push(PoseVector::new(
                    xv,
                    yv,
                    z,
                    orientation[0],
                    orientation[1],
                    orientation[2],
                ));
            }
        }
        Ok(poses)
    }
}

impl TrajectorySource {
    /// The poses of a `grid` trajectory in visiting order (serpentine rows if the file
    /// says so), after checking the grid: non-empty finite `x` and `y`, non-negative
    /// `settle` and `record`, positive `sample_period` and `settle_step`, and an
    /// expansion of at most [`MAX_STEPS`] steps. The one place grid files are checked,
    /// for the simulator's own expansion and for controllers that walk the grid.
    pub fn grid_poses(&self) -> Result<Vec<PoseVector>, Error> {
        let file = self.path.display().to_string();
        match self.trajectory.fields() {
            Fields::Grid(grid) => grid.poses(&file),
            _ => Err(Error::new(
                Location::text(&file, 0, 0, ""),
                "this trajectory is not a `grid`",
                "use a `type = \"grid\"` file such as models/trajectories/ipanema3-grid.toml",
            )),
        }
    }

    /// Expands a `grid` trajectory into steps for `robot`, at most `limit` recorded ones.
    pub(super) fn expand_grid(
        &self,
        grid: GridFields<'_>,
        robot: &Robot,
        limit: Option<usize>,
    ) -> Result<Vec<Step>, Error> {
        let file = self.path.display().to_string();
        let bad = |what: String, fix: &str| Error::new(Location::text(&file, 0, 0, ""), what, fix);
        let poses = grid.poses(&file)?;
        let GridFields {
            settle,
            record,
            sample_period,
            settle_step,
            ..
        } = grid;
        let per_pose_settle = (settle / settle_step).ceil() as usize;
        let per_pose_record = ((record / sample_period).round() as usize).max(1);
        let recorded = limit.map_or(poses.len() * per_pose_record, |l| {
            l.min(poses.len() * per_pose_record)
        });
        check_memory(robot, poses.len() * per_pose_settle + recorded, recorded)
            .map_err(|m| bad(m, "record fewer samples (--samples), or split the grid"))?;
        let mut steps = Vec::new();
        let mut t = 0.0;
        let mut recorded = 0usize;
        'outer: for (pose_id, pose) in (0i64..).zip(poses) {
            // Settling steps from t (the pose is commanded at once, so it
            // settles the full `settle`) strictly before the first recorded
            // sample at t + settle.
            let mut k = 0;
            while (k as f64) * settle_step < settle - 1e-9 {
                steps.push(Step {
                    t: t + k as f64 * settle_step,
                    pose,
                    segment: pose_id,
                    record: false,
                });
                k += 1;
            }
            t += settle;
            for k in 0..per_pose_record {
                if limit.is_some_and(|l| recorded >= l) {
                    break 'outer;
                }
                steps.push(Step {
                    t: t + k as f64 * sample_period,
                    pose,
                    segment: pose_id,
                    record: true,
                });
                recorded += 1;
            }
            t += record;
        }
        Ok(steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Trajectory;
    use std::path::PathBuf;

    #[test]
    fn grid_has_settle_and_record_steps() {
        let src = TrajectorySource {
            trajectory: Trajectory::Grid {
                description: String::new(),
                x: vec![-1.0, 0.0, 1.0],
                y: vec![0.0, 1.0],
                z: 0.0,
                orientation: [0.0; 3],
                settle: 10.0,
                record: 1.0,
                sample_period: 0.5,
                settle_step: 5.0,
                serpentine: true,
            },
            path: PathBuf::from("g.toml"),
        };
        let robot = Robot::load(format!(
            "{}/../../robots/ipanema3.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let s = src.steps(&robot, None).unwrap();
        let rec: Vec<&Step> = s.iter().filter(|s| s.record).collect();
        assert_eq!(rec.len(), 12);
        // Two settling steps per pose: the command at t and t + 5 s, so each pose
        // settles the full 10 s.
        assert_eq!(s.len(), 12 + 12);
        // Serpentine: the second row starts at x = 1.
        assert_eq!(rec[6].pose[0], 1.0);
        assert!((rec[1].t - 10.5).abs() < 1e-12);
        assert!(s.windows(2).all(|w| w[1].t > w[0].t));
    }
}
