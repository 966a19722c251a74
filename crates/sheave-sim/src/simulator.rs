//! The simulator: a true machine (the robot perturbed by a scenario's effects), homed
//! like a real one, driven by a plain inverse-kinematics controller or by commanded
//! lengths, and read through imperfect sensors.
//!
//! # Winch, homing and control
//! At homing the platform is at the home pose under load (without a payload added
//! "after homing"): for an under-actuated robot the true machine's inverse
//! geometrico-static model sets roll and pitch; otherwise the pose is the home pose and
//! the tensions a tension distribution. The true unstretched lengths there are
//! `L0_home = l_true(home) / (1 + eps(tau_home))`, and the encoders are zeroed so that
//! they read the *nominal* lengths of the pose the controller believes is home. After
//! that, for a commanded encoder length `l_cmd` (plain IK control: the nominal model's
//! lengths of the commanded pose):
//!
//! ```text
//! paid out since homing   dL = (1 + e_drive) (l_cmd - l_home) - b_drive
//! unstretched length      L0 = (L0_home + dL) (1 + eps_creep - eps_creep(0))
//! encoder reading         l  = l_home + (1 + e_sensor) (l_cmd - l_home) + b_sensor
//! ```
//!
//! with `e` the transmission-ratio errors and `b` the homing offsets, in the drive or
//! in the sensor (see the effects). The pose at rest comes from
//! [`crate::statics::forward_statics`], warm-started from the previous solution.

use crate::dataset::{Dataset, HomingTruth, Sample};
use crate::effects::{ChannelGroup, Perturbations};
use crate::error::{SimError, StaticsError};
use crate::sanity::{SanityLimits, SanityReport};
use crate::scenario::Scenario;
use crate::statics::{
    CableLaw, Equilibrium, IgsmSolution, Machine, StaticsOptions, forward_statics,
    inverse_geometrico_static, tension_distribution,
};
use crate::trajectory::Step;
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use sheave_model::{
    FrameAnchor, Pose, PoseFrame, PoseVector, Robot, RobotClass, rpy_from_rotation, wrap_angle,
};
use std::collections::VecDeque;

/// The true state of the machine (exact, without sensor errors).
#[derive(Clone, Debug, PartialEq)]
pub struct TrueState {
    /// Time (s).
    pub time: f64,
    /// The static equilibrium (pose, tensions, lengths).
    pub equilibrium: Equilibrium,
    /// Unstretched lengths in effect (creep included) (m).
    pub unstretched_lengths: Vec<f64>,
    /// Creep strain per cable since homing (-).
    pub creep_strain: Vec<f64>,
}

/// A simulated robot.
pub struct Simulator {
    robot: Robot,
    nominal: Machine,
    machine: Machine,
    pert: Perturbations,
    scenario_name: String,
    opts: StaticsOptions,
    homing: HomingTruth,
    l_home: Vec<f64>,
    l0_home: Vec<f64>,
    time: f64,
    l_cmd: Vec<f64>,
    cmd_pose: Option<PoseVector>,
    creep: Vec<f64>,
    creep_ref: Vec<f64>,
    eq: Equilibrium,
    l0_eff: Vec<f64>,
    payload_mass: f64,
    rngs: Vec<(u64, ChaCha8Rng)>,
    swivel_hold: Vec<Option<f64>>,
    yaw_walk: f64,
    /// State of correlated AHRS noise (rad).
    ahrs_state: Option<Vector3<f64>>,
    /// Phases of correlated tension noise, per source and cable (rad).
    tension_phase: Vec<Vec<f64>>,
    last_sample_time: Option<f64>,
    history: VecDeque<Sample>,
    max_latency: f64,
    /// Sanity of every sample measured so far.
    sanity: SanityReport,
    /// `(cable number, tension_min, tension_max)` per cable.
    tension_limits: Vec<(usize, f64, f64)>,
}

/// The most memory a run's steps and dataset may take in memory (bytes): a run that
/// would need more is refused up front with the figure. Assumed: 4 GiB, what a
/// laptop can spare; about 7 million samples of a 4-cable robot.
pub const MEMORY_LIMIT: usize = 4 << 30;

/// The memory one recorded sample of `robot` takes in a run (bytes): its step, its
/// row and the row's four per-cable vectors (an estimate: allocator overhead aside).
pub fn bytes_per_sample(robot: &Robot) -> usize {
    std::mem::size_of::<Step>()
        + std::mem::size_of::<Sample>()
        + 4 * robot.cable_count() * std::mem::size_of::<Option<f64>>()
}

/// Refuses, with the figure it would need, a run of `samples` recorded samples (and
/// `steps` steps in all) of `robot` that would not fit in [`MEMORY_LIMIT`].
pub fn check_memory(robot: &Robot, steps: usize, samples: usize) -> Result<(), String> {
    let need = steps as f64 * std::mem::size_of::<Step>() as f64
        + samples as f64 * (bytes_per_sample(robot) - std::mem::size_of::<Step>()) as f64;
    if need > MEMORY_LIMIT as f64 {
        let per = bytes_per_sample(robot);
        return Err(format!(
            "the run would need about {:.1} GB for {samples} samples ({per} B each on robot `{}`); the limit is {:.1} GB, about {} samples",
            need / 1e9,
            robot.name,
            MEMORY_LIMIT as f64 / 1e9,
            MEMORY_LIMIT / per
        ));
    }
    Ok(())
}

fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// Builds the true machine from the robot and the perturbations (payload excluded).
fn true_machine(robot: &Robot, p: &Perturbations, tension_target: Option<f64>) -> Machine {
    let mut r = robot.clone();
    for (k, c) in r.cables.iter_mut().enumerate() {
        c.platform_anchor += p.platform_anchor[k];
        match &mut c.anchor {
            FrameAnchor::SwivelPulley(sp) => {
                sp.d += p.frame_anchor[k];
                sp.r += p.pulley_radius[k];
            }
            FrameAnchor::Point(pa) => pa.position += p.frame_anchor[k],
        }
    }
    let n = r.cable_count();
    let laws = match &p.stiffness {
        None => vec![CableLaw::RIGID; n],
        Some(ea) => (0..n)
            .map(|k| {
                let (ts, tt) = p.toe.as_ref().map_or((0.0, 1.0), |t| t[k]);
                CableLaw {
                    stiffness: ea[k],
                    toe_strain: ts,
                    toe_tension: tt,
                }
            })
            .collect(),
    };
    Machine {
        mass: r.platform.mass,
        center_of_gravity: r.platform.center_of_gravity,
        laws,
        sag_weights: p.sag.clone().unwrap_or_else(|| vec![0.0; n]),
        tension_target,
        robot: r,
    }
}

fn with_payload(m: &Machine, p: &Perturbations) -> Machine {
    let mut m = m.clone();
    if let Some(pl) = &p.payload {
        let total = m.mass + pl.mass;
        m.center_of_gravity =
            (m.center_of_gravity * m.mass + pl.center_of_gravity * pl.mass) / total;
        m.mass = total;
    }
    m
}

fn arr6(v: &PoseVector) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

impl Simulator {
    /// Builds the simulator for `robot` under `scenario` with random seed `seed`, and
    /// performs the homing procedure.
    pub fn new(robot: &Robot, scenario: &Scenario, seed: u64) -> Result<Simulator, SimError> {
        let pert = scenario.perturbations(robot)?;
        if pert.sag.is_some() && pert.stiffness.is_none() {
            return Err(SimError::new(
                scenario.origin(),
                "the `sag` effect needs elastic cables: an inextensible heavy cable cannot span its own length",
                "add an `elasticity` effect to the scenario",
            ));
        }
        let mismatch = pert
            .frame_anchor
            .iter()
            .chain(&pert.platform_anchor)
            .any(|v| v.norm() != 0.0)
            || pert
                .pulley_radius
                .iter()
                .chain(&pert.ratio_drive)
                .chain(&pert.homing_drive)
                .any(|&v| v != 0.0)
            || pert.creep.is_some();
        if mismatch && pert.stiffness.is_none() {
            return Err(SimError::new(
                scenario.origin(),
                "the machine differs from the model (geometry, drive or creep effects) but its cables are inextensible: the statics would be ill-posed (IRMA4U's stiff yaw mode turns a 2 mm mismatch into ~10 deg of yaw and two slack cables)",
                "add an `elasticity` effect (the robot file's EA values are plausible)",
            ));
        }
        if let Some((g, d)) = pert.latency.iter().find(|l| l.1 < 0.0) {
            return Err(SimError::new(
                scenario.origin(),
                format!(
                    "latency of the {g:?} group is negative ({d} s): a simulated sensor cannot report the future"
                ),
                "give the other groups a positive delay instead (only relative timing matters)",
            ));
        }
        let target = scenario.homing.tension_target;
        let mut nominal = Machine::rigid(robot);
        nominal.tension_target = target;
        let base = true_machine(robot, &pert, target);
        let payload_after = pert.payload.as_ref().is_some_and(|p| p.after_homing);
        let homing_machine = if payload_after {
            base.clone()
        } else {
            with_payload(&base, &pert)
        };
        let loaded = with_payload(&base, &pert);
        let home = robot.home.to_vector();
        let where_ = format!("homing of `{}` at its home pose", robot.name);
        let n = robot.cable_count();
        // The controller's home and its nominal lengths.
        let (ctrl_home, l_home) = controller_pose(&nominal, robot, &home, None)
            .map_err(|e| SimError::homing(&where_, &e))?;
        // True pose and tensions at homing.
        let (true_home, tau_home) = match robot.class() {
            RobotClass::UnderActuated => {
                let IgsmSolution {
                    pose,
                    tensions: tau,
                    ..
                } = inverse_geometrico_static(&homing_machine, &home, &robot.actuated)
                    .map_err(|e| SimError::homing(&where_, &e))?;
                (pose, tau)
            }
            _ => {
                let tau = tension_distribution(&homing_machine, &home, target)
                    .map_err(|e| SimError::homing(&where_, &e))?;
                (home, tau)
            }
        };
        let l_true = homing_machine
            .robot
            .cable_lengths(&Pose::from_vector(&true_home))
            .map_err(|e| SimError::homing(&where_, &StaticsError::Geometry(e)))?;
        let l0_home: Vec<f64> = (0..n)
            .map(|k| l_true[k] / (1.0 + homing_machine.laws[k].strain(tau_home[k])))
            .collect();
        let (creep, creep_ref) = match &pert.creep {
            Some((params, true)) => {
                let c: Vec<f64> = (0..n).map(|k| params[k].compliance * tau_home[k]).collect();
                (c.clone(), c)
            }
            _ => (vec![0.0; n], vec![0.0; n]),
        };
        let mut rngs = Vec::new();
        let mut streams: Vec<u64> = Vec::new();
        if let Some((_, s)) = pert.ahrs_noise {
            streams.push(s);
        }
        if let Some((_, _, s)) = pert.yaw_drift {
            streams.push(s);
        }
        if let Some((_, s)) = &pert.load_cell_noise {
            streams.push(*s);
        }
        if let Some((_, _, s)) = pert.tracker_noise {
            streams.push(s);
        }
        streams.extend(pert.tension_noise.iter().map(|t| t.stream));
        for s in streams {
            rngs.push((s, rng_for(seed, s)));
        }
        let max_latency = pert.latency.iter().map(|l| l.1).fold(0.0, f64::max);
        let homing = HomingTruth {
            tension_target: target,
            pose: arr6(&true_home),
            controller_pose: arr6(&ctrl_home),
            tensions: tau_home.clone(),
            unstretched_lengths: l0_home.clone(),
            encoder_lengths: l_home.clone(),
        };
        let eq0 = Equilibrium {
            pose: true_home,
            tensions: tau_home,
            lengths: l_true,
            taut: vec![true; n],
            platform_forces: vec![Vector3::zeros(); n],
            end_forces: vec![(0.0, 0.0); n],
            iterations: 0,
        };
        let mut sim = Simulator {
            robot: robot.clone(),
            nominal,
            machine: loaded,
            payload_mass: pert.payload.as_ref().map_or(0.0, |p| p.mass),
            pert,
            scenario_name: scenario.name.clone(),
            opts: StaticsOptions::default(),
            homing,
            l_cmd: l_home.clone(),
            l_home,
            l0_eff: l0_home.clone(),
            l0_home,
            time: 0.0,
            cmd_pose: Some(ctrl_home),
            creep,
            creep_ref,
            eq: eq0,
            rngs,
            swivel_hold: vec![None; n],
            yaw_walk: 0.0,
            ahrs_state: None,
            tension_phase: Vec::new(),
            last_sample_time: None,
            history: VecDeque::new(),
            max_latency,
            sanity: SanityReport::new(SanityLimits::default()),
            tension_limits: robot
                .cables
                .iter()
                .map(|c| (c.index, c.tension_min, c.tension_max))
                .collect(),
        };
        sim.solve("the first equilibrium after homing (payload added)")?;
        Ok(sim)
    }

    /// The nominal robot (the controller's model).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The true machine (geometry, mass with payload, cable laws).
    pub fn machine(&self) -> &Machine {
        &self.machine
    }

    /// The aggregated effect parameters.
    pub fn perturbations(&self) -> &Perturbations {
        &self.pert
    }

    /// Homing results.
    pub fn homing(&self) -> &HomingTruth {
        &self.homing
    }

    /// Scenario name.
    pub fn scenario_name(&self) -> &str {
        &self.scenario_name
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The exact true state.
    pub fn true_state(&self) -> TrueState {
        TrueState {
            time: self.time,
            equilibrium: self.eq.clone(),
            unstretched_lengths: self.l0_eff.clone(),
            creep_strain: (0..self.creep.len())
                .map(|k| self.creep[k] - self.creep_ref[k])
                .collect(),
        }
    }

    /// The true pose (exact).
    pub fn true_pose(&self) -> Pose {
        Pose::from_vector(&self.eq.pose)
    }

    /// The commanded encoder lengths (m).
    pub fn commanded_lengths(&self) -> &[f64] {
        &self.l_cmd
    }

    /// The physical sanity of every sample measured since construction
    /// ([`Simulator::measure`], [`Simulator::run`]): true tensions against the robot's
    /// limits, the true pose against the command.
    pub fn sanity(&self) -> &SanityReport {
        &self.sanity
    }

    /// Replaces the sanity thresholds (the counts so far are kept).
    pub fn set_sanity_limits(&mut self, limits: SanityLimits) {
        self.sanity.limits = limits;
    }

    /// Replaces the statics options (tolerances, iteration limits).
    pub fn set_statics_options(&mut self, opts: StaticsOptions) {
        self.opts = opts;
    }

    /// Plain inverse-kinematics control: commands the nominal model's cable lengths
    /// of `target` (for an under-actuated robot, of the pose its nominal
    /// inverse geometrico-static model gives for the actuated coordinates of
    /// `target`), then lets the machine settle. Returns the full commanded pose.
    pub fn command_pose(&mut self, target: &PoseVector) -> Result<PoseVector, SimError> {
        let where_ = format!(
            "commanded pose {:?} at t = {} s",
            target.as_slice(),
            self.time
        );
        let (pose, lengths) =
            controller_pose(&self.nominal, &self.robot, target, self.cmd_pose.as_ref())
                .map_err(|e| SimError::statics(&where_, &e))?;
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
    ) -> Result<(), SimError> {
        let n = self.robot.cable_count();
        if lengths.len() != n {
            return Err(SimError::new(
                format!("commanded lengths at t = {} s", self.time),
                format!("{} lengths given for {n} cables", lengths.len()),
                "give one length per cable, in index order",
            ));
        }
        if let Some(k) = lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(SimError::new(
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
    pub fn advance(&mut self, dt: f64) -> Result<(), SimError> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(SimError::new(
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

    fn solve(&mut self, where_: &str) -> Result<(), SimError> {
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
            .map_err(|e| SimError::statics(where_, &e))?;
        self.eq = eq;
        self.l0_eff = l0;
        Ok(())
    }

    fn rng(&mut self, stream: u64) -> &mut ChaCha8Rng {
        let k = self
            .rngs
            .iter()
            .position(|(s, _)| *s == stream)
            .expect("stream registered at construction");
        &mut self.rngs[k].1
    }

    /// Reads every sensor at the current time (noise drawn, latency applied), and adds
    /// the true state's sanity to [`Simulator::sanity`].
    pub fn measure(&mut self, segment: i64) -> Sample {
        let n = self.robot.cable_count();
        self.sanity.check(
            self.time,
            &self.eq.tensions,
            &self.tension_limits,
            &self.eq.pose,
            self.cmd_pose.as_ref(),
        );
        let frame = PoseFrame::new(&self.eq.pose);
        let dt = self
            .last_sample_time
            .map_or(0.0, |t| (self.time - t).max(0.0));
        self.last_sample_time = Some(self.time);
        let mut lengths = vec![None; n];
        let mut swivels = vec![None; n];
        let mut tensions = vec![None; n];
        let mut lasers = vec![None; n];
        let taus = self.eq.tensions.clone();
        for k in 0..n {
            let c = &self.machine.robot.cables[k];
            let nom = &self.robot.cables[k];
            let st = c.evaluate(&frame).ok().map(|(s, _)| s);
            if nom.sensors.encoder.is_some() {
                let p = &self.pert;
                lengths[k] = Some(
                    self.l_home[k]
                        + (1.0 + p.ratio_sensor[k]) * (self.l_cmd[k] - self.l_home[k])
                        + p.homing_sensor[k],
                );
            }
            if nom.sensors.swivel_encoder.is_some()
                && let Some(sig) = st.and_then(|s| s.swivel_angle)
            {
                let mut reported = sig;
                if let Some(env) = &self.pert.swivel_friction {
                    let half = env[k].eval(taus[k]);
                    let held = self.swivel_hold[k].unwrap_or(sig);
                    let diff = wrap_angle(sig - held);
                    let next = if diff > half {
                        sig - half
                    } else if diff < -half {
                        sig + half
                    } else {
                        held
                    };
                    self.swivel_hold[k] = Some(next);
                    reported = next;
                }
                swivels[k] = Some(wrap_angle(reported + self.pert.swivel_offset[k]));
            }
            if nom.sensors.load_cell.is_some() {
                tensions[k] = Some(
                    (1.0 + self.pert.load_cell_gain[k]) * taus[k] + self.pert.load_cell_offset[k],
                );
            }
            if let (Some(laser), Some(s)) = (&nom.sensors.laser, st) {
                lasers[k] = Some(s.straight_length - laser.offset);
            }
        }
        if let Some((std, s)) = self.pert.load_cell_noise.clone() {
            let r = self.rng(s);
            for k in 0..n {
                let z: f64 = r.sample(StandardNormal);
                if let Some(v) = tensions[k].as_mut() {
                    *v += std[k] * z;
                }
            }
        }
        for (j, tn) in self.pert.tension_noise.clone().into_iter().enumerate() {
            if self.tension_phase.len() <= j {
                self.tension_phase.push(Vec::new());
            }
            for k in 0..n {
                let u: f64 = match tn.correlation_time {
                    None => 2.0 * self.rng(tn.stream).random::<f64>() - 1.0,
                    Some(tc) => {
                        if self.tension_phase[j].len() < n {
                            let r = self.rng(tn.stream);
                            let init: Vec<f64> = (0..n)
                                .map(|_| r.random::<f64>() * std::f64::consts::TAU)
                                .collect();
                            self.tension_phase[j] = init;
                        } else if dt > 0.0 {
                            let z: f64 = self.rng(tn.stream).sample(StandardNormal);
                            self.tension_phase[j][k] += (2.0 * dt / tc).sqrt() * z;
                        }
                        self.tension_phase[j][k].sin()
                    }
                };
                let e = tn.envelopes[k].eval(taus[k]);
                let target = match tn.group {
                    ChannelGroup::Length => &mut lengths[k],
                    ChannelGroup::Swivel => &mut swivels[k],
                    _ => &mut lasers[k],
                };
                if let Some(v) = target.as_mut() {
                    *v += e * u;
                    if tn.group == ChannelGroup::Swivel {
                        *v = wrap_angle(*v);
                    }
                }
            }
        }
        let ahrs = if self.robot.ahrs.is_some() {
            let rs: Matrix3<f64> = frame.rotation * self.pert.ahrs_misalignment;
            let mut a = rpy_from_rotation(&rs) + self.pert.ahrs_bias;
            if let Some((std, s)) = self.pert.ahrs_noise {
                let corr = self.pert.ahrs_noise_correlation;
                let r = self.rng(s);
                let z = Vector3::from_fn(|_, _| r.sample::<f64, _>(StandardNormal));
                let x = match (corr, self.ahrs_state) {
                    (Some(tc), Some(prev)) => {
                        let phi = (-dt / tc).exp();
                        prev * phi + z.component_mul(&std) * (1.0 - phi * phi).sqrt()
                    }
                    _ => z.component_mul(&std),
                };
                if corr.is_some() {
                    self.ahrs_state = Some(x);
                }
                a += x;
            }
            if let Some((rate, walk, s)) = self.pert.yaw_drift {
                if walk > 0.0 && dt > 0.0 {
                    let z: f64 = self.rng(s).sample(StandardNormal);
                    self.yaw_walk += walk * dt.sqrt() * z;
                }
                a[2] += rate * self.time + self.yaw_walk;
            }
            Some([wrap_angle(a[0]), wrap_angle(a[1]), wrap_angle(a[2])])
        } else {
            None
        };
        let truth = if self.robot.tracker.is_some() {
            let mut g = arr6(&self.eq.pose);
            if let Some((ps, rs, s)) = self.pert.tracker_noise {
                let r = self.rng(s);
                for k in 0..6 {
                    let z: f64 = r.sample(StandardNormal);
                    g[k] += if k < 3 { ps } else { rs } * z;
                }
                for a in &mut g[3..] {
                    *a = wrap_angle(*a);
                }
            }
            Some(g)
        } else {
            None
        };
        let sample = Sample {
            t: self.time,
            lengths,
            swivels,
            tensions,
            lasers,
            ahrs,
            truth,
            command: self.cmd_pose.map(|p| arr6(&p)),
            payload: self.payload_mass,
            segment,
        };
        self.apply_latency(sample)
    }

    /// Sample-and-hold latency: a delayed group reports its value from the newest
    /// earlier sample at least `delay` old (the oldest kept if none is old enough).
    fn apply_latency(&mut self, sample: Sample) -> Sample {
        if self.pert.latency.is_empty() {
            return sample;
        }
        self.history.push_back(sample.clone());
        while self.history.len() > 2 && self.history[1].t <= sample.t - self.max_latency {
            self.history.pop_front();
        }
        let mut out = sample;
        for (group, delay) in self.pert.latency.clone() {
            if delay <= 0.0 {
                continue;
            }
            let t_want = out.t - delay;
            let src = self
                .history
                .iter()
                .rev()
                .find(|s| s.t <= t_want + 1e-12)
                .unwrap_or(&self.history[0])
                .clone();
            match group {
                ChannelGroup::Length => out.lengths = src.lengths,
                ChannelGroup::Swivel => out.swivels = src.swivels,
                ChannelGroup::Tension => out.tensions = src.tensions,
                ChannelGroup::Laser => out.lasers = src.lasers,
                ChannelGroup::Ahrs => out.ahrs = src.ahrs,
                ChannelGroup::Truth => out.truth = src.truth,
            }
        }
        out
    }

    /// Runs an expanded trajectory under plain inverse-kinematics control and returns
    /// the dataset of its recorded steps. `progress(done, total)` is called now and
    /// then. Errors name the step. A run whose dataset would not fit in
    /// [`MEMORY_LIMIT`] is refused before it starts; the physical sanity of the
    /// recorded samples is in [`Simulator::sanity`] afterwards.
    pub fn run(
        &mut self,
        steps: &[Step],
        label: &str,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Dataset, SimError> {
        let mut ds = Dataset::new(&self.robot);
        let recorded = steps.iter().filter(|s| s.record).count();
        check_memory(&self.robot, steps.len(), recorded).map_err(|m| {
            SimError::new(
                label,
                m,
                "simulate fewer samples (--samples, or the trajectory's `samples`), or split the run",
            )
        })?;
        ds.rows.reserve(recorded);
        let total = steps.len();
        for (k, s) in steps.iter().enumerate() {
            let at = |e: SimError| {
                SimError::new(
                    format!("{label}: step {} (t = {} s): {}", k + 1, s.t, e.location),
                    e.message,
                    e.hint,
                )
            };
            if s.t < self.time {
                return Err(SimError::new(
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
                ds.rows.push(self.measure(s.segment));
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
fn controller_pose(
    nominal: &Machine,
    robot: &Robot,
    target: &PoseVector,
    previous: Option<&PoseVector>,
) -> Result<(PoseVector, Vec<f64>), StaticsError> {
    if robot.class() == RobotClass::UnderActuated {
        let mut guess = *target;
        if let Some(p) = previous {
            for k in 0..6 {
                if !robot.actuated.iter().any(|c| c.index() == k) {
                    guess[k] = p[k];
                }
            }
        }
        let IgsmSolution { pose, lengths, .. } =
            inverse_geometrico_static(nominal, &guess, &robot.actuated)?;
        Ok((pose, lengths))
    } else {
        let lengths = robot.cable_lengths(&Pose::from_vector(target))?;
        Ok((*target, lengths))
    }
}
