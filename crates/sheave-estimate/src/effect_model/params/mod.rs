//! The effect parameters the estimator's measurement model takes into account, as one
//! flat vector `theta` with a named layout (`docs/effects.md`, "Parameters").
//!
//! Every parameter is an offset from the robot file: `theta = 0` is the nominal model,
//! so a fit starts at zero and a file of fitted effects reads as corrections. The one
//! re-parametrised quantity is elasticity: `theta` holds the compliance `1/EA` (1/N),
//! the effects file the stiffness `EA` (N).

mod convert;
mod layout;

pub use layout::{BLOCKS, Block, Layout, ParamId, group_name};

use nalgebra::Vector3;
use sheave_effects::ChannelGroup;

/// The channel groups in the order of [`EffectParams::latency`].
pub const LATENCY_GROUPS: [ChannelGroup; 6] = [
    ChannelGroup::Length,
    ChannelGroup::Swivel,
    ChannelGroup::Tension,
    ChannelGroup::Laser,
    ChannelGroup::Ahrs,
    ChannelGroup::Truth,
];

/// Retardation time used while no creep is modelled (s): it has no effect while the
/// compliance is zero. Assumed: the IPAnema 3 calibration's 1200 s.
pub const DEFAULT_RETARDATION_TIME: f64 = 1200.0;

/// The parameters of every prediction-changing effect, for a robot with `n` cables
/// (per-cable vectors in cable index order). Zero everywhere is the nominal model.
#[derive(Clone, Debug, PartialEq)]
pub struct EffectParams {
    /// `frame_anchor.offsets`: D position errors (m, world frame).
    pub frame_anchor: Vec<Vector3<f64>>,
    /// `platform_anchor.offsets`: a' errors (m, platform frame).
    pub platform_anchor: Vec<Vector3<f64>>,
    /// `pulley_radius.errors` (m).
    pub pulley_radius: Vec<f64>,
    /// `transmission_ratio.errors` of the reading (relative).
    pub ratio_sensor: Vec<f64>,
    /// `transmission_ratio.errors` with `in_drive = true` (relative).
    pub ratio_drive: Vec<f64>,
    /// `homing_offset.offsets` of the reading (m).
    pub homing_sensor: Vec<f64>,
    /// `homing_offset.offsets` with `in_drive = true` (m).
    pub homing_drive: Vec<f64>,
    /// Elastic compliance `1/EA` (1/N) of `elasticity.stiffness`; 0: inextensible.
    pub compliance: Vec<f64>,
    /// `sag.weight_per_length` (N/m).
    pub sag_weight: Vec<f64>,
    /// `creep.compliance` J (1/N).
    pub creep_compliance: Vec<f64>,
    /// `creep.retardation_time` T (s).
    pub creep_time: Vec<f64>,
    /// `swivel_offset.offsets` (rad).
    pub swivel_offset: Vec<f64>,
    /// `ahrs_misalignment.rpy` (rad).
    pub ahrs_misalignment: [f64; 3],
    /// `ahrs_bias.bias` (rad).
    pub ahrs_bias: [f64; 3],
    /// `yaw_drift.rate` (rad/s).
    pub yaw_drift: f64,
    /// `load_cell_offset.offsets` (N).
    pub load_cell_offset: Vec<f64>,
    /// `load_cell_gain.errors` (relative).
    pub load_cell_gain: Vec<f64>,
    /// `latency.delay` per group of [`LATENCY_GROUPS`] (s, either sign).
    pub latency: [f64; 6],
}

/// Settings of the effects that are not fitted (shapes rather than magnitudes).
#[derive(Clone, Debug, PartialEq)]
pub struct FixedSettings {
    /// Toe region `(toe_strain, toe_tension)` per cable, when `elasticity` gives one.
    pub toe: Option<Vec<(f64, f64)>>,
    /// Creep starts in steady state at the homing tensions (`start = "steady"`).
    pub creep_steady: bool,
    /// Whether an `elasticity` effect was given (so it is written back).
    pub elasticity: bool,
    /// Whether a `creep` effect was given.
    pub creep: bool,
    /// Whether a `sag` effect was given.
    pub sag: bool,
}

impl Default for FixedSettings {
    fn default() -> Self {
        FixedSettings {
            toe: None,
            creep_steady: true,
            elasticity: false,
            creep: false,
            sag: false,
        }
    }
}

impl EffectParams {
    /// The nominal model (no effect) for `n` cables.
    pub fn zero(n: usize) -> Self {
        EffectParams {
            frame_anchor: vec![Vector3::zeros(); n],
            platform_anchor: vec![Vector3::zeros(); n],
            pulley_radius: vec![0.0; n],
            ratio_sensor: vec![0.0; n],
            ratio_drive: vec![0.0; n],
            homing_sensor: vec![0.0; n],
            homing_drive: vec![0.0; n],
            compliance: vec![0.0; n],
            sag_weight: vec![0.0; n],
            creep_compliance: vec![0.0; n],
            creep_time: vec![DEFAULT_RETARDATION_TIME; n],
            swivel_offset: vec![0.0; n],
            ahrs_misalignment: [0.0; 3],
            ahrs_bias: [0.0; 3],
            yaw_drift: 0.0,
            load_cell_offset: vec![0.0; n],
            load_cell_gain: vec![0.0; n],
            latency: [0.0; 6],
        }
    }

    /// Number of cables.
    pub fn cables(&self) -> usize {
        self.pulley_radius.len()
    }

    /// The flat vector in [`Layout`] order.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Layout::new(self.cables()).len());
        let flat3 = |v: &mut Vec<f64>, a: &[Vector3<f64>]| {
            for x in a {
                v.extend_from_slice(x.as_slice());
            }
        };
        flat3(&mut v, &self.frame_anchor);
        flat3(&mut v, &self.platform_anchor);
        for a in [
            &self.pulley_radius,
            &self.ratio_sensor,
            &self.ratio_drive,
            &self.homing_sensor,
            &self.homing_drive,
            &self.compliance,
            &self.sag_weight,
            &self.creep_compliance,
            &self.creep_time,
            &self.swivel_offset,
        ] {
            v.extend_from_slice(a);
        }
        v.extend_from_slice(&self.ahrs_misalignment);
        v.extend_from_slice(&self.ahrs_bias);
        v.push(self.yaw_drift);
        v.extend_from_slice(&self.load_cell_offset);
        v.extend_from_slice(&self.load_cell_gain);
        v.extend_from_slice(&self.latency);
        v
    }

    /// Sets every parameter from a flat vector in [`Layout`] order.
    ///
    /// # Panics
    /// If `v` does not have [`Layout::len`] entries (a programming error).
    pub fn set_vec(&mut self, v: &[f64]) {
        let n = self.cables();
        let lay = Layout::new(n);
        assert_eq!(v.len(), lay.len(), "theta has the layout's length");
        let get3 = |b: Block| -> Vec<Vector3<f64>> {
            let r = lay.range(b);
            v[r].chunks(3)
                .map(|c| Vector3::new(c[0], c[1], c[2]))
                .collect()
        };
        self.frame_anchor = get3(Block::FrameAnchor);
        self.platform_anchor = get3(Block::PlatformAnchor);
        let get = |b: Block| v[lay.range(b)].to_vec();
        self.pulley_radius = get(Block::PulleyRadius);
        self.ratio_sensor = get(Block::RatioSensor);
        self.ratio_drive = get(Block::RatioDrive);
        self.homing_sensor = get(Block::HomingSensor);
        self.homing_drive = get(Block::HomingDrive);
        self.compliance = get(Block::Compliance);
        self.sag_weight = get(Block::SagWeight);
        self.creep_compliance = get(Block::CreepCompliance);
        self.creep_time = get(Block::CreepTime);
        self.swivel_offset = get(Block::SwivelOffset);
        let a = get(Block::AhrsMisalignment);
        self.ahrs_misalignment = [a[0], a[1], a[2]];
        let b = get(Block::AhrsBias);
        self.ahrs_bias = [b[0], b[1], b[2]];
        self.yaw_drift = v[lay.at(Block::YawDrift, 0)];
        self.load_cell_offset = get(Block::LoadCellOffset);
        self.load_cell_gain = get(Block::LoadCellGain);
        let l = get(Block::Latency);
        self.latency.copy_from_slice(&l);
    }
}
