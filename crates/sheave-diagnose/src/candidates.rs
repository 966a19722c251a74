//! The candidate effects: every effect of the vocabulary on every cable it can touch,
//! as directions in the parameter layout, with their physical plausibility bounds
//! (`docs/diagnosis.md`, "Candidates").

use crate::residuals::LoggedChannel;
use crate::result::EffectRef;
use sheave_estimate::effect_model::{Block, LATENCY_GROUPS, Layout};
use sheave_model::{ChannelGroup, FrameAnchor, Robot, Signal};

/// One candidate: an effect on some cables, as directions `D` in `theta` (each a
/// sparse list of `(layout index, weight)`).
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// The effect and its cables.
    pub effect: EffectRef,
    /// The layout block it moves.
    pub block: Block,
    /// The directions (one per fitted scalar).
    pub directions: Vec<Vec<(usize, f64)>>,
    /// Largest plausible magnitude of each fitted scalar (SI).
    pub bound: f64,
    /// A readable label, e.g. `transmission_ratio on cable 2`.
    pub label: String,
}

impl Candidate {
    /// Every layout index it touches.
    pub fn indices(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self.directions.iter().flatten().map(|d| d.0).collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// Plausibility bounds (assumed, `docs/diagnosis.md`): a ratio error under 10 %,
/// anchor offsets under 5 cm, ...
pub mod bounds {
    /// Frame- and platform-anchor offsets (m).
    pub const ANCHOR: f64 = 0.05;
    /// Pulley radius error (m).
    pub const RADIUS: f64 = 0.02;
    /// Transmission-ratio error (relative).
    pub const RATIO: f64 = 0.10;
    /// Homing offset (m).
    pub const HOMING: f64 = 0.10;
    /// Elastic compliance 1/EA (1/N): EA above 1e3 N.
    pub const COMPLIANCE: f64 = 1e-3;
    /// Creep compliance (1/N).
    pub const CREEP: f64 = 1e-3;
    /// Swivel offset (rad).
    pub const SWIVEL: f64 = 0.2;
    /// AHRS misalignment and bias (rad).
    pub const AHRS: f64 = 0.2;
    /// Yaw drift (rad/s).
    pub const DRIFT: f64 = 1e-2;
    /// Load-cell offset (N).
    pub const LOAD_OFFSET: f64 = 50.0;
    /// Load-cell gain error (relative).
    pub const LOAD_GAIN: f64 = 0.2;
    /// Latency (s).
    pub const LATENCY: f64 = 1.0;
}

/// The candidates that `channels` can reveal on `robot`, and the ones dropped with
/// the reason (a channel the log lacks).
pub fn candidates(
    robot: &Robot,
    channels: &[LoggedChannel],
    tensions: bool,
) -> (Vec<Candidate>, Vec<String>) {
    let lay = Layout::new(robot.cable_count());
    let n = robot.cable_count();
    let has = |group: ChannelGroup| {
        channels
            .iter()
            .any(|c| Signal::parse(&c.name).and_then(|s| s.group()) == Some(group))
    };
    let has_len = has(ChannelGroup::Length);
    let has_sw = has(ChannelGroup::Swivel);
    let has_laser = has(ChannelGroup::Laser);
    let has_ahrs = channels.iter().any(|c| c.group == 4);
    let cable_ch = has_len || has_sw || has_laser;
    let mut out = Vec::new();
    let mut dropped = Vec::new();
    let per =
        |block: Block, k: usize, comps: usize, bound: f64, tag: &str, label: String| Candidate {
            effect: EffectRef {
                kind: tag.to_string(),
                cables: vec![k + 1],
                channel: None,
            },
            block,
            directions: (0..comps)
                .map(|j| vec![(lay.at(block, comps * k + j), 1.0)])
                .collect(),
            bound,
            label,
        };
    let global =
        |block: Block, tag: &str, ds: Vec<Vec<(usize, f64)>>, bound: f64, label: &str| Candidate {
            effect: EffectRef {
                kind: tag.to_string(),
                cables: Vec::new(),
                channel: None,
            },
            block,
            directions: ds,
            bound,
            label: label.to_string(),
        };
    for (k, c) in robot.cables().iter().enumerate() {
        let i = c.index;
        if cable_ch {
            out.push(per(
                Block::FrameAnchor,
                k,
                3,
                bounds::ANCHOR,
                "frame_anchor",
                format!("frame_anchor on cable {i}"),
            ));
            out.push(per(
                Block::PlatformAnchor,
                k,
                3,
                bounds::ANCHOR,
                "platform_anchor",
                format!("platform_anchor on cable {i}"),
            ));
            if matches!(c.anchor, FrameAnchor::SwivelPulley(_)) && (has_len || has_laser) {
                out.push(per(
                    Block::PulleyRadius,
                    k,
                    1,
                    bounds::RADIUS,
                    "pulley_radius",
                    format!("pulley_radius on cable {i}"),
                ));
            }
        }
        if has_len {
            out.push(per(
                Block::RatioSensor,
                k,
                1,
                bounds::RATIO,
                "transmission_ratio",
                format!("transmission_ratio on cable {i}"),
            ));
            out.push(per(
                Block::HomingSensor,
                k,
                1,
                bounds::HOMING,
                "homing_offset",
                format!("homing_offset on cable {i}"),
            ));
            if tensions {
                out.push(per(
                    Block::LoadCellOffset,
                    k,
                    1,
                    bounds::LOAD_OFFSET,
                    "load_cell_offset",
                    format!("load_cell_offset on cable {i}"),
                ));
                out.push(per(
                    Block::LoadCellGain,
                    k,
                    1,
                    bounds::LOAD_GAIN,
                    "load_cell_gain",
                    format!("load_cell_gain on cable {i}"),
                ));
            }
        }
        if has_sw && c.sensors.swivel_encoder.is_some() {
            out.push(per(
                Block::SwivelOffset,
                k,
                1,
                bounds::SWIVEL,
                "swivel_offset",
                format!("swivel_offset on cable {i}"),
            ));
        }
    }
    if !has_len {
        dropped.push(
            "transmission_ratio, homing_offset, elasticity, creep: no l_* column".to_string(),
        );
    }
    if has_len && tensions {
        let all = |b: Block| (0..n).map(|k| (lay.at(b, k), 1.0)).collect::<Vec<_>>();
        out.push(global(
            Block::Compliance,
            "elasticity",
            vec![all(Block::Compliance)],
            bounds::COMPLIANCE,
            "elasticity (one EA for every cable)",
        ));
        out.push(global(
            Block::CreepCompliance,
            "creep",
            vec![all(Block::CreepCompliance)],
            bounds::CREEP,
            "creep (one compliance for every cable, retardation time 1200 s)",
        ));
    } else if has_len {
        dropped.push(
            "elasticity, creep, load_cell_offset, load_cell_gain: no tau_* columns".to_string(),
        );
    }
    if has_ahrs {
        let lay_rng = |b: Block| {
            (0..3)
                .map(|j| vec![(lay.at(b, j), 1.0)])
                .collect::<Vec<_>>()
        };
        out.push(global(
            Block::AhrsMisalignment,
            "ahrs_misalignment",
            lay_rng(Block::AhrsMisalignment),
            bounds::AHRS,
            "ahrs_misalignment",
        ));
        out.push(global(
            Block::AhrsBias,
            "ahrs_bias",
            lay_rng(Block::AhrsBias),
            bounds::AHRS,
            "ahrs_bias",
        ));
        out.push(global(
            Block::YawDrift,
            "yaw_drift",
            vec![vec![(lay.at(Block::YawDrift, 0), 1.0)]],
            bounds::DRIFT,
            "yaw_drift",
        ));
    } else {
        dropped.push(
            "ahrs_misalignment, ahrs_bias, yaw_drift: no roll, pitch, yaw columns".to_string(),
        );
    }
    for (g, group) in LATENCY_GROUPS.iter().enumerate() {
        let present = match g {
            0 => has_len,
            1 => has_sw,
            2 => tensions && has_len,
            3 => has_laser,
            4 => has_ahrs,
            _ => true,
        };
        if present {
            let name = sheave_estimate::effect_model::params::group_name(*group);
            out.push(Candidate {
                effect: EffectRef {
                    kind: "latency".into(),
                    cables: Vec::new(),
                    channel: Some(name.to_string()),
                },
                block: Block::Latency,
                directions: vec![vec![(lay.at(Block::Latency, g), 1.0)]],
                bound: bounds::LATENCY,
                label: format!("latency of the {name} group"),
            });
        }
    }
    (out, dropped)
}
