//! The flat layout of the effect parameters: its blocks ([`Block`], in [`BLOCKS`]
//! order), the start of each block for a robot's cable count ([`Layout`]), and what
//! an entry is ([`ParamId`]).

use super::LATENCY_GROUPS;
use sheave_effects::ChannelGroup;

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
