//! Control and time: commanded poses (plain inverse-kinematics control) and lengths,
//! creep over time, the settling statics, and the run loop over a trajectory.

use super::{Simulator, check_memory};
use crate::dataset::Layout;
use crate::error::{StaticsError, statics_error};
use crate::statics::{IgsmSolution, Machine, forward_statics, inverse_geometrico_static};
use crate::trajectory::Step;
use sheave_model::{Dataset, Error, Location, Pose, PoseVector, Robot, RobotClass};

impl Simulator {
    /// Plain inverse-kinematics control: commands the nominal model's cable lengths
    /// of `target` (for an under-actuated robot, of the pose its nominal
    /// inverse geometrico-static model gives for the actuated coordinates of
    /// `target`), then lets the machine settle. Returns the full commanded pose.
    pub fn command_pose(&mut self, target: &PoseVector) -> Result<PoseVector, Error> {
        let where_ = format!(
            "commanded pose {:?} at t = {} s",
            target.as_slice(),
            self.time
        );
        let (pose, lengths) =
            controller_pose(&self.nominal, &self.robot, target, self.cmd_pose.as_ref())
                .map_err(|e| statics_error(Location::other(&where_), &e))?;
        self.l_cmd = lengths;
        self.cmd_pose = Some(pose);
        self.solve(&where_)?;
        Ok(pose)
    }

    /// Commands encoder lengths directly (m, one per cable), e.g. from a correction
    /// controller, then lets the machine settle. The commanded pose becomes unknown
    /// (empty `cmd_*` cells) unless `pose` names it.
    pub fn command_lengths(
        &mut self,
        lengths: &[f64],
        pose: Option<PoseVector>,
    ) -> Result<(), Error> {
        let n = self.robot.cable_count();
        if lengths.len() != n {
            return Err(Error::other(
                format!("commanded lengths at t = {} s", self.time),
                format!("{} lengths given for {n} cables", lengths.len()),
                "give one length per cable, in index order",
            ));
        }
        if let Some(k) = lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::other(
                format!("commanded length of cable {} at t = {} s", k + 1, self.time),
                format!("{} is not a positive finite length", lengths[k]),
                "give lengths in m",
            ));
        }
        self.l_cmd = lengths.to_vec();
        self.cmd_pose = pose;
        self.solve(&format!("commanded lengths at t = {} s", self.time))
    }

    /// Advances time by `dt` seconds under the current command: creep integrates over
    /// the interval with the tensions held (exact exponential update of the
    /// Kelvin-Voigt element), then the machine settles again.
    pub fn advance(&mut self, dt: f64) -> Result<(), Error> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(Error::other(
                format!("advance at t = {} s", self.time),
                format!("time step {dt} s"),
                "give a finite, non-negative step",
            ));
        }
        self.time += dt;
        if let Some((params, _)) = &self.pert.creep {
            let mut changed = false;
            for k in 0..self.creep.len() {
                let target = params[k].compliance * self.eq.tensions[k];
                let next =
                    target + (self.creep[k] - target) * (-dt / params[k].retardation_time).exp();
                changed |= next != self.creep[k];
                self.creep[k] = next;
            }
            if changed {
                self.solve(&format!("creep update at t = {} s", self.time))?;
            }
        }
        Ok(())
    }

    pub(super) fn solve(&mut self, where_: &str) -> Result<(), Error> {
        let n = self.robot.cable_count();
        let p = &self.pert;
        let l0: Vec<f64> = (0..n)
            .map(|k| {
                let dl =
                    (1.0 + p.ratio_drive[k]) * (self.l_cmd[k] - self.l_home[k]) - p.homing_drive[k];
                (self.l0_home[k] + dl) * (1.0 + self.creep[k] - self.creep_ref[k])
            })
            .collect();
        let guess = self.eq.pose;
        let eq = forward_statics(&self.machine, &l0, &guess, Some(&self.eq), &self.opts)
            .map_err(|e| statics_error(Location::other(where_), &e))?;
        self.eq = eq;
        self.l0_eff = l0;
        Ok(())
    }

    /// Runs an expanded trajectory under plain inverse-kinematics control and returns
    /// the dataset of its recorded steps (`label` its source in error messages).
    /// `progress(done, total)` is called now and then. Errors name the step; a
    /// simulated value that is not finite stops the run with its dataset row and
    /// column. A run whose dataset would not fit in
    /// [`MEMORY_LIMIT`](super::MEMORY_LIMIT) is refused before it starts; the physical sanity of the
    /// recorded samples is in [`Simulator::sanity`] afterwards.
    pub fn run(
        &mut self,
        steps: &[Step],
        label: &str,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Dataset, Error> {
        let layout = Layout::new(&self.robot);
        let mut ds = layout.dataset(label);
        let recorded = steps.iter().filter(|s| s.record).count();
        check_memory(&self.robot, steps.len(), recorded).map_err(|m| {
            Error::other(
                label,
                m,
                "simulate fewer samples (--samples, or the trajectory's `samples`), or split the run",
            )
        })?;
        ds.reserve(recorded);
        let total = steps.len();
        for (k, s) in steps.iter().enumerate() {
            let at = |e: Error| e.inside(format_args!("{label}: step {} (t = {} s)", k + 1, s.t));
            if s.t < self.time {
                return Err(Error::other(
                    format!("{label}: step {}", k + 1),
                    format!(
                        "time {} s is before the simulator's time {} s",
                        s.t, self.time
                    ),
                    "give increasing times",
                ));
            }
            self.advance(s.t - self.time).map_err(at)?;
            self.command_pose(&s.pose).map_err(at)?;
            if s.record {
                let sample = self.measure(s.segment);
                layout.push(&mut ds, &sample)?;
            }
            if k % 1024 == 0 || k + 1 == total {
                progress(k + 1, total);
            }
        }
        Ok(ds)
    }
}

/// The controller's view: the full commanded pose and the nominal cable lengths for
/// `target` (under-actuated: nominal IGSM from the actuated coordinates, warm-started
/// from `previous`).
pub(super) fn controller_pose(
    nominal: &Machine,
    robot: &Robot,
    target: &PoseVector,
    previous: Option<&PoseVector>,
) -> Result<(PoseVector, Vec<f64>), StaticsError> {
    if robot.class() == RobotClass::UnderActuated {
        let mut guess = *target;
        if let Some(p) = previous {
            for k in 0..6 {
                if !robot.actuated().iter().any(|c| c.index() == k) {
                    guess[k] = p[k];
                }
            }
        }
        let IgsmSolution { pose, lengths, .. } =
            inverse_geometrico_static(nominal, &guess, robot.actuated())?;
        Ok((pose, lengths))
    } else {
        let lengths = robot.cable_lengths(&Pose::from_vector(target))?;
        Ok((*target, lengths))
    }
}
