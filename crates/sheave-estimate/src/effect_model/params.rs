//! The effect parameters the estimator's measurement model takes into account, as one
//! flat vector `theta` with a named layout (`docs/effects.md`, "Parameters").
//!
//! Every parameter is an offset from the robot file: `theta = 0` is the nominal model,
//! so a fit starts at zero and a file of fitted effects reads as corrections. The one
//! re-parametrised quantity is elasticity: `theta` holds the compliance `1/EA` (1/N),
//! the effects file the stiffness `EA` (N).

use nalgebra::Vector3;
use sheave_effects::effects::{
    AhrsBias, AhrsMisalignment, Creep, CreepStart, Elasticity, FrameAnchorError, HomingOffset,
    Latency, LoadCellGain, LoadCellOffset, PlatformAnchorError, PulleyRadiusError, Sag,
    SwivelOffset, TransmissionRatio, YawDrift,
};
use sheave_effects::{ChannelGroup, Effect, Perturbations};
use sheave_model::rpy_from_rotation;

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

/// One block of the flat layout: an effect's parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Block {
    /// `frame_anchor.offsets`, 3 per cable.
    FrameAnchor,
    /// `platform_anchor.offsets`, 3 per cable.
    PlatformAnchor,
    /// `pulley_radius.errors`.
    PulleyRadius,
    /// `transmission_ratio.errors`.
    RatioSensor,
    /// `transmission_ratio.errors`, `in_drive`.
    RatioDrive,
    /// `homing_offset.offsets`.
    HomingSensor,
    /// `homing_offset.offsets`, `in_drive`.
    HomingDrive,
    /// `elasticity` as compliance `1/EA`.
    Compliance,
    /// `sag.weight_per_length`.
    SagWeight,
    /// `creep.compliance`.
    CreepCompliance,
    /// `creep.retardation_time`.
    CreepTime,
    /// `swivel_offset.offsets`.
    SwivelOffset,
    /// `ahrs_misalignment.rpy`, 3.
    AhrsMisalignment,
    /// `ahrs_bias.bias`, 3.
    AhrsBias,
    /// `yaw_drift.rate`, 1.
    YawDrift,
    /// `load_cell_offset.offsets`.
    LoadCellOffset,
    /// `load_cell_gain.errors`.
    LoadCellGain,
    /// `latency.delay`, one per channel group.
    Latency,
}

/// Every block, in layout order.
pub const BLOCKS: [Block; 18] = [
    Block::FrameAnchor,
    Block::PlatformAnchor,
    Block::PulleyRadius,
    Block::RatioSensor,
    Block::RatioDrive,
    Block::HomingSensor,
    Block::HomingDrive,
    Block::Compliance,
    Block::SagWeight,
    Block::CreepCompliance,
    Block::CreepTime,
    Block::SwivelOffset,
    Block::AhrsMisalignment,
    Block::AhrsBias,
    Block::YawDrift,
    Block::LoadCellOffset,
    Block::LoadCellGain,
    Block::Latency,
];

impl Block {
    /// The effect's type tag.
    pub fn effect(self) -> &'static str {
        match self {
            Block::FrameAnchor => "frame_anchor",
            Block::PlatformAnchor => "platform_anchor",
            Block::PulleyRadius => "pulley_radius",
            Block::RatioSensor | Block::RatioDrive => "transmission_ratio",
            Block::HomingSensor | Block::HomingDrive => "homing_offset",
            Block::Compliance => "elasticity",
            Block::SagWeight => "sag",
            Block::CreepCompliance | Block::CreepTime => "creep",
            Block::SwivelOffset => "swivel_offset",
            Block::AhrsMisalignment => "ahrs_misalignment",
            Block::AhrsBias => "ahrs_bias",
            Block::YawDrift => "yaw_drift",
            Block::LoadCellOffset => "load_cell_offset",
            Block::LoadCellGain => "load_cell_gain",
            Block::Latency => "latency",
        }
    }

    /// The parameter's key in the effects file.
    pub fn key(self) -> &'static str {
        match self {
            Block::FrameAnchor | Block::PlatformAnchor => "offsets",
            Block::PulleyRadius | Block::RatioSensor | Block::RatioDrive => "errors",
            Block::HomingSensor | Block::HomingDrive => "offsets",
            Block::Compliance => "stiffness",
            Block::SagWeight => "weight_per_length",
            Block::CreepCompliance => "compliance",
            Block::CreepTime => "retardation_time",
            Block::SwivelOffset => "offsets",
            Block::AhrsMisalignment => "rpy",
            Block::AhrsBias => "bias",
            Block::YawDrift => "rate",
            Block::LoadCellOffset => "offsets",
            Block::LoadCellGain => "errors",
            Block::Latency => "delay",
        }
    }

    /// `true` for the in-drive variants of `transmission_ratio` and `homing_offset`.
    pub fn in_drive(self) -> bool {
        matches!(self, Block::RatioDrive | Block::HomingDrive)
    }

    /// Entries per cable (0 for a global block).
    pub fn per_cable(self) -> usize {
        match self {
            Block::FrameAnchor | Block::PlatformAnchor => 3,
            Block::AhrsMisalignment | Block::AhrsBias | Block::YawDrift | Block::Latency => 0,
            _ => 1,
        }
    }

    /// Entries of a global block.
    pub fn global_len(self) -> usize {
        match self {
            Block::AhrsMisalignment | Block::AhrsBias => 3,
            Block::YawDrift => 1,
            Block::Latency => 6,
            _ => 0,
        }
    }

    /// Entries for a robot with `n` cables.
    pub fn len(self, n: usize) -> usize {
        self.per_cable() * n + self.global_len()
    }

    /// The SI unit of the fit coordinate.
    pub fn unit(self) -> &'static str {
        match self {
            Block::FrameAnchor
            | Block::PlatformAnchor
            | Block::PulleyRadius
            | Block::HomingSensor
            | Block::HomingDrive => "m",
            Block::RatioSensor | Block::RatioDrive | Block::LoadCellGain => "1",
            Block::Compliance | Block::CreepCompliance => "1/N",
            Block::SagWeight => "N/m",
            Block::CreepTime | Block::Latency => "s",
            Block::SwivelOffset | Block::AhrsMisalignment | Block::AhrsBias => "rad",
            Block::YawDrift => "rad/s",
            Block::LoadCellOffset => "N",
        }
    }
}

/// One entry of the flat layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamId {
    /// The block.
    pub block: Block,
    /// Cable index (1-based) of a per-cable block.
    pub cable: Option<usize>,
    /// Component (x, y, z of an offset; roll, pitch, yaw; the channel group of a
    /// latency, in [`LATENCY_GROUPS`] order).
    pub component: Option<usize>,
}

impl ParamId {
    /// A readable name, e.g. `frame_anchor.offsets[2].y` or `latency(truth).delay`.
    pub fn name(&self) -> String {
        let b = self.block;
        let mut s = b.effect().to_string();
        if b == Block::Latency {
            let g = LATENCY_GROUPS[self.component.unwrap_or(0)];
            return format!("latency({}).delay", group_name(g));
        }
        if b.in_drive() {
            s += "(in_drive)";
        }
        s += ".";
        s += if b == Block::Compliance {
            "compliance"
        } else {
            b.key()
        };
        if let Some(c) = self.cable {
            s += &format!("[{c}]");
        }
        if let Some(k) = self.component {
            s += match (b.per_cable(), k) {
                (3, 0) => ".x",
                (3, 1) => ".y",
                (3, _) => ".z",
                (_, 0) if b != Block::YawDrift => ".roll",
                (_, 1) => ".pitch",
                (_, 2) => ".yaw",
                _ => "",
            };
        }
        s
    }
}

/// The name of a channel group as effects files spell it.
pub fn group_name(g: ChannelGroup) -> &'static str {
    match g {
        ChannelGroup::Length => "length",
        ChannelGroup::Swivel => "swivel",
        ChannelGroup::Tension => "tension",
        ChannelGroup::Laser => "laser",
        ChannelGroup::Ahrs => "ahrs",
        ChannelGroup::Truth => "truth",
    }
}

/// Start of every block in the flat vector, for `n` cables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    starts: [usize; 18],
    len: usize,
    n: usize,
}

impl Layout {
    /// The layout for a robot with `n` cables.
    pub fn new(n: usize) -> Layout {
        let mut starts = [0; 18];
        let mut at = 0;
        for (k, b) in BLOCKS.iter().enumerate() {
            starts[k] = at;
            at += b.len(n);
        }
        Layout { starts, len: at, n }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` when there is no parameter (never for a robot with cables).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Index of entry `k` of block `b` (for a per-cable block, `k` runs over cables
    /// times entries per cable).
    #[inline]
    pub fn at(&self, b: Block, k: usize) -> usize {
        self.starts[b as usize] + k
    }

    /// Index range of block `b`.
    pub fn range(&self, b: Block) -> std::ops::Range<usize> {
        let s = self.starts[b as usize];
        s..s + b.len(self.n)
    }

    /// What entry `i` is.
    pub fn id(&self, i: usize) -> ParamId {
        let k = BLOCKS
            .iter()
            .rposition(|b| self.starts[*b as usize] <= i && b.len(self.n) > 0)
            .expect("index inside the layout");
        let b = BLOCKS[k];
        let off = i - self.starts[k];
        match b.per_cable() {
            0 => ParamId {
                block: b,
                cable: None,
                component: Some(off),
            },
            3 => ParamId {
                block: b,
                cable: Some(off / 3 + 1),
                component: Some(off % 3),
            },
            _ => ParamId {
                block: b,
                cable: Some(off + 1),
                component: None,
            },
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

    /// The parameters and fixed settings of an aggregate of effects (as the simulator
    /// folds them: repeated additive effects add up).
    pub fn from_perturbations(p: &Perturbations) -> (EffectParams, FixedSettings) {
        let n = p.pulley_radius.len();
        let mut t = EffectParams::zero(n);
        let mut f = FixedSettings::default();
        t.frame_anchor.clone_from(&p.frame_anchor);
        t.platform_anchor.clone_from(&p.platform_anchor);
        t.pulley_radius.clone_from(&p.pulley_radius);
        t.ratio_sensor.clone_from(&p.ratio_sensor);
        t.ratio_drive.clone_from(&p.ratio_drive);
        t.homing_sensor.clone_from(&p.homing_sensor);
        t.homing_drive.clone_from(&p.homing_drive);
        if let Some(ea) = &p.stiffness {
            t.compliance = ea.iter().map(|e| 1.0 / e).collect();
            f.elasticity = true;
            f.toe.clone_from(&p.toe);
        }
        if let Some(w) = &p.sag {
            t.sag_weight.clone_from(w);
            f.sag = true;
        }
        if let Some((params, steady)) = &p.creep {
            t.creep_compliance = params.iter().map(|c| c.compliance).collect();
            t.creep_time = params.iter().map(|c| c.retardation_time).collect();
            f.creep_steady = *steady;
            f.creep = true;
        }
        t.swivel_offset.clone_from(&p.swivel_offset);
        let m = rpy_from_rotation(&p.ahrs_misalignment);
        t.ahrs_misalignment = [m.x, m.y, m.z];
        t.ahrs_bias = [p.ahrs_bias.x, p.ahrs_bias.y, p.ahrs_bias.z];
        t.yaw_drift = p.yaw_drift.map_or(0.0, |d| d.0);
        t.load_cell_offset.clone_from(&p.load_cell_offset);
        t.load_cell_gain.clone_from(&p.load_cell_gain);
        for (g, d) in &p.latency {
            let k = LATENCY_GROUPS
                .iter()
                .position(|x| x == g)
                .expect("every group");
            t.latency[k] += d;
        }
        (t, f)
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

    /// The effects these parameters describe, as `[[effect]]` values that the
    /// simulator and the estimator load: one effect per block with a nonzero entry
    /// (elasticity, sag and creep whenever `fixed` says they were given or a
    /// parameter is nonzero).
    pub fn to_effects(&self, fixed: &FixedSettings) -> Vec<Box<dyn Effect>> {
        let mut out: Vec<Box<dyn Effect>> = Vec::new();
        let nz = |v: &[f64]| v.iter().any(|x| *x != 0.0);
        let nz3 = |v: &[Vector3<f64>]| v.iter().any(|x| x.norm() != 0.0);
        let arr3 = |v: &[Vector3<f64>]| v.iter().map(|x| [x.x, x.y, x.z]).collect::<Vec<_>>();
        if fixed.elasticity || nz(&self.compliance) {
            let (toe_strain, toe_tension) = match &fixed.toe {
                Some(t) => (
                    Some(t.iter().map(|x| x.0).collect()),
                    Some(t.iter().map(|x| x.1).collect()),
                ),
                None => (None, None),
            };
            out.push(Box::new(Elasticity {
                stiffness: self
                    .compliance
                    .iter()
                    .map(|c| if *c > 0.0 { 1.0 / c } else { f64::MAX })
                    .collect(),
                toe_strain,
                toe_tension,
            }));
        }
        if fixed.sag || nz(&self.sag_weight) {
            out.push(Box::new(Sag {
                weight_per_length: self.sag_weight.clone(),
            }));
        }
        for (v, in_drive) in [(&self.ratio_sensor, false), (&self.ratio_drive, true)] {
            if nz(v) {
                out.push(Box::new(TransmissionRatio {
                    errors: v.clone(),
                    in_drive,
                }));
            }
        }
        for (v, in_drive) in [(&self.homing_sensor, false), (&self.homing_drive, true)] {
            if nz(v) {
                out.push(Box::new(HomingOffset {
                    offsets: v.clone(),
                    in_drive,
                }));
            }
        }
        if nz3(&self.frame_anchor) {
            out.push(Box::new(FrameAnchorError {
                offsets: arr3(&self.frame_anchor),
            }));
        }
        if nz3(&self.platform_anchor) {
            out.push(Box::new(PlatformAnchorError {
                offsets: arr3(&self.platform_anchor),
            }));
        }
        if nz(&self.pulley_radius) {
            out.push(Box::new(PulleyRadiusError {
                errors: self.pulley_radius.clone(),
            }));
        }
        if nz(&self.swivel_offset) {
            out.push(Box::new(SwivelOffset {
                offsets: self.swivel_offset.clone(),
            }));
        }
        if nz(&self.ahrs_misalignment) {
            out.push(Box::new(AhrsMisalignment {
                rpy: self.ahrs_misalignment,
            }));
        }
        if nz(&self.ahrs_bias) {
            out.push(Box::new(AhrsBias {
                bias: self.ahrs_bias,
            }));
        }
        if self.yaw_drift != 0.0 {
            out.push(Box::new(YawDrift {
                rate: self.yaw_drift,
                random_walk: 0.0,
            }));
        }
        if nz(&self.load_cell_offset) {
            out.push(Box::new(LoadCellOffset {
                offsets: self.load_cell_offset.clone(),
            }));
        }
        if nz(&self.load_cell_gain) {
            out.push(Box::new(LoadCellGain {
                errors: self.load_cell_gain.clone(),
            }));
        }
        if fixed.creep || nz(&self.creep_compliance) {
            out.push(Box::new(Creep {
                compliance: self.creep_compliance.clone(),
                retardation_time: self.creep_time.clone(),
                start: if fixed.creep_steady {
                    CreepStart::Steady
                } else {
                    CreepStart::Relaxed
                },
            }));
        }
        for (k, d) in self.latency.iter().enumerate() {
            if *d != 0.0 {
                out.push(Box::new(Latency {
                    channel: LATENCY_GROUPS[k],
                    delay: *d,
                }));
            }
        }
        out
    }
}
