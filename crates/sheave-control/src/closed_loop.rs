//! The controllers in closed loop with the simulator.
//!
//! A [`Rig`] is a homed simulated robot with its DL50 lasers and a DCLM controller
//! whose laser offsets were set at the home pose (the paper: "the offsets are set in
//! the home pose"). On it:
//! - [`run_grid`]: the DCLM paper's experiment. At each static pose: command
//!   `IK(x_d)`, wait, average the tracker for 1 s (the IK accuracy); enable the
//!   correction, wait 25 s, average 1 s (the DCLM accuracy); disable (u = 0) and go on.
//! - [`run_tracking`]: a moving trajectory with the 1 ms controller (beyond the paper).
//!
//! # Time stepping
//! The controller and the lasers tick every `tick` (1 ms). The simulator is
//! quasi-static (an equilibrium re-solve per update, the winch position loops
//! assumed to follow the command): it is updated every `sim_step` while the
//! correction runs (the command is held in between), and every `creep_step` while
//! only creep changes the machine (IK phase: nothing else moves; the Kelvin-Voigt
//! update over a step is exact for tensions held, and the 600 s retardation time of
//! the scenarios makes 5 s steps change the tensions by well under 1 %).

use crate::controller::{DclmConfig, DclmController, FkTiming, StandardController};
use crate::fk::LengthModel;
use crate::laser::{Dl50, LaserBias};
use sheave_model::Error;
use sheave_model::{Pose, PoseFrame, PoseVector, Robot};
use sheave_sim::{Sample, Scenario, Simulator, Trajectory, TrajectorySource};

/// A homed simulated robot, its lasers and its DCLM controller.
pub struct Rig {
    /// The simulator (the true machine).
    pub sim: Simulator,
    /// One DL50 per cable.
    pub lasers: Dl50,
    /// The correction controller (offsets calibrated at home).
    pub ctrl: DclmController,
    /// The plain IK controller.
    pub ik: StandardController,
    reading: Vec<f64>,
    dist: Vec<f64>,
}

/// The exact laser distances of a simulator sample (`laser_<i>`).
pub fn laser_distances(s: &Sample, out: &mut [f64]) -> Result<(), Error> {
    for (k, v) in s.lasers.iter().enumerate() {
        out[k] = v.ok_or_else(|| {
            Error::other(
                format!("simulated sample at t = {} s, cable {}", s.t, k + 1),
                "the laser reading is missing",
                "give every cable a [cable.laser] table in the robot file",
            )
        })?;
    }
    Ok(())
}

fn average_pose(poses: &[[f64; 6]]) -> PoseVector {
    let n = poses.len().max(1) as f64;
    PoseVector::from_fn(|k, _| poses.iter().map(|p| p[k]).sum::<f64>() / n)
}

/// Position (m) and orientation (rad) error of `x` against the target `x_d`.
pub fn pose_errors(x: &PoseVector, x_d: &PoseVector) -> (f64, f64) {
    let (a, b) = (Pose::from_vector(x), Pose::from_vector(x_d));
    (a.position_error(&b), a.orientation_error(&b))
}

impl Rig {
    /// Homes `robot` under `scenario` (seed `seed` for the simulator and the lasers,
    /// `bias` the DL50s' systematic error)
    /// and calibrates the laser offsets at the home pose: the lasers are read for 1 s
    /// with the platform at home in the homing state (without a payload added after
    /// homing), averaged, and handed to [`DclmController::calibrate_offsets`].
    pub fn new(
        robot: &Robot,
        scenario: &Scenario,
        seed: u64,
        cfg: DclmConfig,
        bias: LaserBias,
    ) -> Result<Rig, Error> {
        let sim = Simulator::new(robot, scenario, seed)?;
        let mut lasers = Dl50::new(robot, seed, bias)?;
        let mut ctrl = DclmController::new(robot, cfg)?;
        let n = robot.cable_count();
        // Exact distances at the homing state: the true machine at the true home pose,
        // read as the simulator reads its lasers (straight segment minus the nominal
        // offset).
        let h = sim.homing();
        let frame = PoseFrame::new(&PoseVector::from_row_slice(&h.pose));
        let mut dist = vec![0.0; n];
        for k in 0..n {
            let c = &sim.machine().robot.cables()[k];
            let st = c.evaluate(&frame).map_err(|e| {
                Error::other(
                    "laser calibration at the home pose",
                    e.to_string(),
                    "check the robot's home pose",
                )
            })?;
            let off = robot.cables()[k]
                .sensors
                .laser
                .as_ref()
                .map_or(0.0, |l| l.offset);
            dist[k] = st.0.straight_length - off;
        }
        let mut sum = vec![0.0; n];
        let mut out = vec![0.0; n];
        let samples = 1000;
        for s in 0..samples {
            lasers.read(-1.0 + s as f64 * 1e-3, &dist, &mut out)?;
            for k in 0..n {
                sum[k] += out[k];
            }
        }
        lasers.reset();
        let avg: Vec<f64> = sum.iter().map(|v| v / samples as f64).collect();
        ctrl.calibrate_offsets(&PoseVector::from_row_slice(&h.controller_pose), &avg)?;
        Ok(Rig {
            sim,
            lasers,
            ik: StandardController::new(robot, cfg.model),
            ctrl,
            reading: vec![0.0; n],
            dist,
        })
    }

    /// Runs the correction for `duration` s at the desired pose given by `x_d(t)`,
    /// ticking the controller and lasers every `tick` and the simulator every
    /// `sim_step` s. `on_update(t, x_d, sim, sample)` is called after each simulator
    /// update with the sensors' reading at that time.
    fn run_controlled(
        &mut self,
        duration: f64,
        sim_step: f64,
        dclm: bool,
        x_d: &dyn Fn(f64) -> PoseVector,
        on_update: &mut dyn FnMut(f64, &PoseVector, &Simulator, &Sample),
    ) -> Result<(), Error> {
        let tick = self.ctrl.config().tick;
        let steps = (duration / tick).round() as usize;
        let every = ((sim_step / tick).round() as usize).max(1);
        let t0 = self.sim.time();
        let m = self.sim.measure(0);
        laser_distances(&m, &mut self.dist)?;
        let mut cmd = vec![0.0; self.dist.len()];
        for s in 1..=steps {
            let t = t0 + s as f64 * tick;
            let xd = x_d(t);
            if dclm {
                self.lasers.read(t, &self.dist, &mut self.reading)?;
                cmd.copy_from_slice(self.ctrl.tick(t, &xd, &self.reading)?);
            } else if s % every == 0 {
                self.ik.command(&xd, &mut cmd)?;
            }
            if s % every == 0 {
                self.sim.advance(t - self.sim.time())?;
                self.sim.command_lengths(&cmd, Some(xd))?;
                let m = self.sim.measure(0);
                laser_distances(&m, &mut self.dist)?;
                on_update(t, &xd, &self.sim, &m);
            }
        }
        Ok(())
    }
}

/// The static-grid experiment of the DCLM paper, Sec. 4.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPlan {
    /// The poses in visiting order.
    pub poses: Vec<PoseVector>,
    /// Waiting time with the plain IK before its accuracy is measured (s).
    pub ik_settle: f64,
    /// Waiting time with the correction before its accuracy is measured (s) (paper: 25).
    pub dclm_settle: f64,
    /// Averaging time of each measurement (s) (paper: 1).
    pub average: f64,
    /// Tracker sample period while averaging under plain IK (s).
    pub sample_period: f64,
    /// Simulator step while only creep acts (s).
    pub creep_step: f64,
    /// Simulator step while the correction runs (s).
    pub sim_step: f64,
}

impl GridPlan {
    /// The plan of a `grid` trajectory file: its poses in its visiting order
    /// (serpentine rows if the file says so), its `settle + record` time per pose split
    /// into IK settle, IK average, `dclm_settle` and the DCLM average (`record` s each),
    /// its `settle_step` as creep step; `sim_step` while the correction runs.
    pub fn from_trajectory(
        src: &TrajectorySource,
        dclm_settle: f64,
        sim_step: f64,
    ) -> Result<GridPlan, Error> {
        let Trajectory::Grid {
            settle,
            record,
            sample_period,
            settle_step,
            ..
        } = &src.trajectory
        else {
            return Err(Error::other(
                src.path.display().to_string(),
                "the DCLM experiment needs a `grid` trajectory",
                "use models/trajectories/ipanema3-grid.toml or another `type = \"grid\"` file",
            ));
        };
        // The grid's own checks and visiting order, shared with the simulator.
        let poses = src.grid_poses()?;
        if !(dclm_settle.is_finite() && dclm_settle >= 0.0) {
            return Err(Error::other(
                "--settle",
                format!("the correction's settle time {dclm_settle} s is not a time"),
                "give a non-negative time in s (the paper: 25)",
            ));
        }
        let ik_settle = settle - dclm_settle - record;
        let ok = ik_settle >= 0.0 && sim_step > 0.0 && *record > 0.0;
        if !ok {
            return Err(Error::other(
                src.path.display().to_string(),
                format!(
                    "settle {settle} s per pose cannot hold {dclm_settle} s of correction plus the {record} s IK measurement (or the steps are not positive)"
                ),
                "lengthen `settle` in the grid file or shorten the correction's settle time",
            ));
        }
        Ok(GridPlan {
            poses,
            ik_settle,
            dclm_settle,
            average: *record,
            sample_period: *sample_period,
            creep_step: *settle_step,
            sim_step,
        })
    }

    /// Simulated time of the whole run (s).
    pub fn duration(&self) -> f64 {
        self.poses.len() as f64 * (self.ik_settle + self.dclm_settle + 2.0 * self.average)
    }
}

/// The result at one grid pose.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPoseResult {
    /// Desired pose.
    pub target: PoseVector,
    /// Plain IK: position error (m) and orientation error (rad) of the 1 s average.
    pub ik: (f64, f64),
    /// DCLM controller: position (m) and orientation (rad) error of the 1 s average.
    pub dclm: (f64, f64),
    /// Simulated time at the end of the IK and the DCLM measurement (s).
    pub times: (f64, f64),
    /// Largest correction |u_i| at the end (m).
    pub correction_max: f64,
    /// Largest deviation |delta_l_i| at the last correction cycle (m).
    pub deviation_max: f64,
    /// Lowest true cable tension at the two measurements (N).
    pub tension_min: f64,
}

/// Runs the grid experiment on `rig`; `progress(done, total)` after each pose.
pub fn run_grid(
    rig: &mut Rig,
    plan: &GridPlan,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<GridPoseResult>, Error> {
    let n = rig.dist.len();
    let mut out = Vec::with_capacity(plan.poses.len());
    let mut l_d = vec![0.0; n];
    for (p, x_d) in plan.poses.iter().enumerate() {
        let at = |e: Error| e.inside(format_args!("grid pose {} {:?}", p + 1, x_d.as_slice()));
        // Plain IK.
        rig.ctrl.disable();
        rig.ik.command(x_d, &mut l_d).map_err(at)?;
        rig.sim.command_lengths(&l_d, Some(*x_d)).map_err(at)?;
        let mut left = plan.ik_settle;
        while left > 1e-9 {
            let dt = left.min(plan.creep_step);
            rig.sim.advance(dt).map_err(at)?;
            left -= dt;
        }
        let k = ((plan.average / plan.sample_period).round() as usize).max(1);
        let mut truth = Vec::with_capacity(k);
        for _ in 0..k {
            rig.sim.advance(plan.average / k as f64).map_err(at)?;
            truth.push(track(&mut rig.sim, p).map_err(at)?);
        }
        let ik = pose_errors(&average_pose(&truth), x_d);
        let t_ik = rig.sim.time();
        let lowest = |sim: &Simulator| {
            sim.true_state()
                .equilibrium
                .tensions
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
        };
        let tension_ik = lowest(&rig.sim);
        // DCLM correction.
        rig.ctrl.enable(rig.sim.time());
        let window = rig.sim.time() + plan.dclm_settle;
        let mut poses: Vec<[f64; 6]> = Vec::new();
        let xd = *x_d;
        rig.run_controlled(
            plan.dclm_settle + plan.average,
            plan.sim_step,
            true,
            &|_| xd,
            &mut |t, _, _, m| {
                if t > window + 1e-9
                    && let Some(g) = m.truth
                {
                    poses.push(g);
                }
            },
        )
        .map_err(at)?;
        if poses.is_empty() {
            poses.push(track(&mut rig.sim, p).map_err(at)?);
        }
        let dclm = pose_errors(&average_pose(&poses), x_d);
        out.push(GridPoseResult {
            target: *x_d,
            ik,
            dclm,
            times: (t_ik, rig.sim.time()),
            correction_max: rig
                .ctrl
                .correction()
                .iter()
                .fold(0.0, |a, v| a.max(v.abs())),
            deviation_max: rig.ctrl.deviation().iter().fold(0.0, |a, v| a.max(v.abs())),
            tension_min: tension_ik.min(lowest(&rig.sim)),
        });
        progress(p + 1, plan.poses.len());
    }
    rig.ctrl.disable();
    Ok(out)
}

fn track(sim: &mut Simulator, segment: usize) -> Result<[f64; 6], Error> {
    let m = sim.measure(segment as i64);
    m.truth.ok_or_else(|| {
        Error::other(
            format!("simulated sample at t = {} s", m.t),
            "the robot has no tracker, so the accuracy cannot be measured",
            "add a [tracker] table to the robot file",
        )
    })
}

/// A moving trajectory for the real-time controller: piecewise-linear poses in time,
/// preceded by a lead-in at the first pose (the correction converges there).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingPlan {
    /// `(t, pose)` from `t = 0`, increasing times (s, m, rad).
    pub waypoints: Vec<(f64, PoseVector)>,
    /// Time at the first pose before the motion starts (s).
    pub lead_in: f64,
    /// Simulator step (s).
    pub sim_step: f64,
}

impl TrackingPlan {
    /// One lap of a circle of radius `radius` (m) about the z axis in the plane z = 0,
    /// with a vertical wave `z = z_amplitude sin(2 theta)` (m), at constant
    /// orientation, the angle advancing at `speed / radius` (m/s), waypoints every 0.1 s.
    pub fn circle(
        radius: f64,
        z_amplitude: f64,
        speed: f64,
        lead_in: f64,
        sim_step: f64,
    ) -> Result<TrackingPlan, Error> {
        if !(radius > 0.0
            && speed > 0.0
            && z_amplitude.is_finite()
            && lead_in >= 0.0
            && sim_step > 0.0)
        {
            return Err(Error::other(
                "tracking trajectory",
                format!(
                    "radius {radius} m, speed {speed} m/s, lead-in {lead_in} s, step {sim_step} s"
                ),
                "give a positive radius, speed and step and a non-negative lead-in",
            ));
        }
        let period = 2.0 * std::f64::consts::PI * radius / speed;
        let n = (period / 0.1).ceil() as usize;
        let waypoints = (0..=n)
            .map(|k| {
                let t = period * k as f64 / n as f64;
                let th = 2.0 * std::f64::consts::PI * t / period;
                (
                    t,
                    PoseVector::new(
                        radius * th.cos(),
                        radius * th.sin(),
                        z_amplitude * (2.0 * th).sin(),
                        0.0,
                        0.0,
                        0.0,
                    ),
                )
            })
            .collect();
        Ok(TrackingPlan {
            waypoints,
            lead_in,
            sim_step,
        })
    }

    /// Duration of the motion (s), lead-in excluded.
    pub fn motion_time(&self) -> f64 {
        self.waypoints.last().map_or(0.0, |w| w.0)
    }

    /// The desired pose `t` s after the motion starts (held before and after).
    pub fn pose_at(&self, t: f64) -> PoseVector {
        let w = &self.waypoints;
        if w.is_empty() {
            return PoseVector::zeros();
        }
        if t <= w[0].0 {
            return w[0].1;
        }
        let k = w.partition_point(|p| p.0 <= t);
        if k >= w.len() {
            return w[w.len() - 1].1;
        }
        let (t0, a) = w[k - 1];
        let (t1, b) = w[k];
        let s = (t - t0) / (t1 - t0);
        a + (b - a) * s
    }
}

/// Tracking figures of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingResult {
    /// Samples (one per simulator update during the motion).
    pub samples: usize,
    /// Position error (m): mean, root mean square, max.
    pub position: [f64; 3],
    /// Orientation error (rad): mean, root mean square, max.
    pub orientation: [f64; 3],
    /// Position error at the end of the lead-in (m).
    pub lead_in_error: f64,
    /// FK timing of the correction cycles (zero without correction).
    pub timing: FkTiming,
    /// Simulated time of the run (s).
    pub simulated: f64,
}

/// Runs `plan` on `rig` with the correction (`dclm`) or the plain IK; the error is
/// that of the exact true pose against the desired pose at every simulator update
/// of the motion. `progress(done, total)` now and then (in ticks).
pub fn run_tracking(
    rig: &mut Rig,
    plan: &TrackingPlan,
    dclm: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<TrackingResult, Error> {
    let start = rig.sim.time();
    let t_move = start + plan.lead_in;
    let x_d = |t: f64| plan.pose_at(t - t_move);
    rig.ctrl.disable();
    if dclm {
        rig.ctrl.enable(start);
    }
    let before = rig.ctrl.timing();
    let total = plan.lead_in + plan.motion_time();
    let mut pos = Vec::new();
    let mut ori = Vec::new();
    let mut lead_in_error = f64::NAN;
    let tick = rig.ctrl.config().tick;
    let every = (((total / tick) as usize) / 100).max(1);
    let mut count = 0usize;
    let ticks_per_update = ((plan.sim_step / tick).round() as usize).max(1);
    rig.run_controlled(total, plan.sim_step, dclm, &x_d, &mut |t, xd, sim, _| {
        let (p, o) = pose_errors(&sim.true_pose().to_vector(), xd);
        if t <= t_move + 1e-9 {
            lead_in_error = p;
        } else {
            pos.push(p);
            ori.push(o);
        }
        count += ticks_per_update;
        if count % every < ticks_per_update {
            progress(count, (total / tick) as usize);
        }
    })?;
    rig.ctrl.disable();
    let stats = |v: &[f64]| -> [f64; 3] {
        let n = v.len().max(1) as f64;
        [
            v.iter().sum::<f64>() / n,
            (v.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            v.iter().cloned().fold(0.0, f64::max),
        ]
    };
    let after = rig.ctrl.timing();
    let timing = FkTiming {
        cycles: after.cycles - before.cycles,
        cold_starts: after.cold_starts - before.cold_starts,
        total_ns: after.total_ns - before.total_ns,
        max_ns: after.max_ns,
        iterations: after.iterations - before.iterations,
    };
    Ok(TrackingResult {
        samples: pos.len(),
        position: stats(&pos),
        orientation: stats(&ori),
        lead_in_error,
        timing,
        simulated: rig.sim.time() - start,
    })
}

/// The FK model of a rig's controller (for reports).
pub fn rig_model(rig: &Rig) -> LengthModel {
    rig.ctrl.config().model
}
