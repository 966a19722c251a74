//! The aggregate of a scenario's effects: every parameter folded into one value that
//! the simulator runs on and the estimator's effect model reads.

use crate::envelope::Envelope;
use nalgebra::{Matrix3, Vector3};
use sheave_model::signal::ChannelGroup;

/// Kelvin-Voigt creep of one cable: the creep strain `eps_c` obeys
/// `d eps_c/dt = (J tau - eps_c) / T`, so under a held tension it approaches `J tau`
/// with time constant `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CreepParams {
    /// Creep compliance `J` (1/N): steady creep strain per newton.
    pub compliance: f64,
    /// Retardation time `T` (s).
    pub retardation_time: f64,
}

/// Payload added to the platform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadParams {
    /// Mass (kg).
    pub mass: f64,
    /// Its centre of gravity in the platform frame (m).
    pub center_of_gravity: Vector3<f64>,
    /// Added after homing (the DCLM experiment) rather than before.
    pub after_homing: bool,
}

/// A tension-dependent noise source.
#[derive(Clone, Debug, PartialEq)]
pub struct TensionNoiseParams {
    /// Which channel group it perturbs (length, swivel or laser).
    pub group: ChannelGroup,
    /// Envelope per cable.
    pub envelopes: Vec<Envelope>,
    /// Random stream id (the effect's position in the scenario).
    pub stream: u64,
    /// Correlation time (s); `None`: independent draws each sample.
    pub correlation_time: Option<f64>,
}

/// The aggregate of all effects of a scenario: what the simulator runs on. Every field
/// defaults to "no effect".
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbations {
    /// Linear stiffness EA per cable (N), `None`: inextensible cables.
    pub stiffness: Option<Vec<f64>>,
    /// Toe-region strain and tension per cable (see [`crate::CableLaw`]).
    pub toe: Option<Vec<(f64, f64)>>,
    /// Weight per length for sag (N/m), `None`: straight cables.
    pub sag: Option<Vec<f64>>,
    /// Transmission-ratio error seen by the length reading only (relative).
    pub ratio_sensor: Vec<f64>,
    /// Transmission-ratio error inside the drive (relative).
    pub ratio_drive: Vec<f64>,
    /// Homing offset of the length reading only (m).
    pub homing_sensor: Vec<f64>,
    /// Homing offset inside the drive (m).
    pub homing_drive: Vec<f64>,
    /// Frame-anchor position error per cable (m).
    pub frame_anchor: Vec<Vector3<f64>>,
    /// Platform-anchor position error per cable (m, platform frame).
    pub platform_anchor: Vec<Vector3<f64>>,
    /// Pulley radius error per cable (m).
    pub pulley_radius: Vec<f64>,
    /// Swivel-encoder offset per cable (rad).
    pub swivel_offset: Vec<f64>,
    /// Swivel dead band (backlash/friction) half-width per cable, vs tension.
    pub swivel_friction: Option<Vec<Envelope>>,
    /// AHRS mounting rotation (sensor frame in the platform frame).
    pub ahrs_misalignment: Matrix3<f64>,
    /// AHRS bias (rad).
    pub ahrs_bias: Vector3<f64>,
    /// AHRS white-noise standard deviations (rad) and the random stream.
    pub ahrs_noise: Option<(Vector3<f64>, u64)>,
    /// Correlation time of the AHRS noise (s); `None`: white.
    pub ahrs_noise_correlation: Option<f64>,
    /// Yaw drift rate (rad/s), random-walk intensity (rad/sqrt(s)) and stream.
    pub yaw_drift: Option<(f64, f64, u64)>,
    /// Load-cell offset per cable (N).
    pub load_cell_offset: Vec<f64>,
    /// Load-cell gain error per cable (relative).
    pub load_cell_gain: Vec<f64>,
    /// Load-cell noise standard deviation per cable (N) and stream.
    pub load_cell_noise: Option<(Vec<f64>, u64)>,
    /// Tracker noise: position and rotation standard deviations (m, rad), stream.
    pub tracker_noise: Option<(f64, f64, u64)>,
    /// Creep per cable and whether it starts in steady state at the homing tensions.
    pub creep: Option<(Vec<CreepParams>, bool)>,
    /// Latency per channel group (s).
    pub latency: Vec<(ChannelGroup, f64)>,
    /// Tension-dependent noises.
    pub tension_noise: Vec<TensionNoiseParams>,
    /// Payload.
    pub payload: Option<PayloadParams>,
}

impl Perturbations {
    /// No effect at all, for a robot with `n` cables.
    pub fn none(n: usize) -> Self {
        Perturbations {
            stiffness: None,
            toe: None,
            sag: None,
            ratio_sensor: vec![0.0; n],
            ratio_drive: vec![0.0; n],
            homing_sensor: vec![0.0; n],
            homing_drive: vec![0.0; n],
            frame_anchor: vec![Vector3::zeros(); n],
            platform_anchor: vec![Vector3::zeros(); n],
            pulley_radius: vec![0.0; n],
            swivel_offset: vec![0.0; n],
            swivel_friction: None,
            ahrs_misalignment: Matrix3::identity(),
            ahrs_bias: Vector3::zeros(),
            ahrs_noise: None,
            ahrs_noise_correlation: None,
            yaw_drift: None,
            load_cell_offset: vec![0.0; n],
            load_cell_gain: vec![0.0; n],
            load_cell_noise: None,
            tracker_noise: None,
            creep: None,
            latency: Vec::new(),
            tension_noise: Vec::new(),
            payload: None,
        }
    }
}
