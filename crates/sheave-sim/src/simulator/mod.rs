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
//!
//! | file | what |
//! |---|---|
//! | `homing.rs` | the true machine and the homing procedure ([`Simulator::new`]) |
//! | `control.rs` | commands, creep over time, the settling statics, the run loop |
//! | `sensors.rs` | the sensor readings and their latency ([`Simulator::measure`]) |
//! | `memory.rs` | the memory budget of a run ([`MEMORY_LIMIT`]) |

use crate::dataset::{HomingTruth, Sample};
use crate::effects::Perturbations;
use crate::sanity::{SanityLimits, SanityReport};
use crate::statics::{Equilibrium, Machine, StaticsOptions};
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use sheave_model::{Pose, PoseVector, Robot};
use std::collections::VecDeque;

mod control;
mod homing;
mod memory;
mod sensors;

pub use memory::{MEMORY_LIMIT, bytes_per_sample, check_memory};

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

fn arr6(v: &PoseVector) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

impl Simulator {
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
}
