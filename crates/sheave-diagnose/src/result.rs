//! What a diagnosis answers: the JSON contract of `sheave diagnose --json`
//! (`docs/diagnosis.md`, "Output").

use serde::Serialize;
use std::collections::BTreeMap;

/// The overall answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The log matches the model to its noise floor.
    None,
    /// The found effects remove the structured excess (to the floor).
    Explained,
    /// The found effects remove part of it; structured excess remains.
    PartlyExplained,
    /// Structured excess that no effect of the library explains.
    Unexplained,
}

impl Verdict {
    /// The JSON spelling.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::None => "none",
            Verdict::Explained => "explained",
            Verdict::PartlyExplained => "partly_explained",
            Verdict::Unexplained => "unexplained",
        }
    }
}

/// An effect named by type and cables (1-based, empty for a global effect).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffectRef {
    /// The effect's type tag.
    #[serde(rename = "type")]
    pub kind: String,
    /// Cables it acts on (1-based); empty for a global effect.
    pub cables: Vec<usize>,
    /// The channel group of a `latency` (`length`, ..., `truth`), else absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel: Option<String>,
}

/// One effect the diagnosis found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FoundEffect {
    /// The effect's type tag (the simulator's).
    #[serde(rename = "type")]
    pub kind: String,
    /// Cables it acts on (1-based); empty for a global effect.
    pub cables: Vec<usize>,
    /// The channel group of a `latency`, else absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel: Option<String>,
    /// Parameters with the effects file's names and layout (per-cable arrays in
    /// cable order), SI.
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// One standard deviation of every fitted parameter, same layout.
    pub uncertainty: BTreeMap<String, serde_json::Value>,
    /// Fraction of the held-out excess this effect removes (when added alone to the
    /// effects before it).
    pub gain: f64,
    /// Effects this log cannot tell apart from this one.
    pub ambiguous_with: Vec<EffectRef>,
}

/// Residual figures of one channel (m or rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ChannelGap {
    /// RMS residual at the ground-truth pose.
    pub rms: f64,
    /// Noise floor.
    pub floor: f64,
    /// Excess over the floor `sqrt(max(rms^2 - floor^2, 0))`.
    pub excess: f64,
}

/// Excess over the floor by channel, binned by one driver.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DriverMap {
    /// The driver: `tension`, `x`, `y`, `z`, `speed`, `payload`, `time`, `segment`.
    pub driver: String,
    /// Bin labels (the bin's range in the driver's unit).
    pub bins: Vec<String>,
    /// Per channel, the excess in each bin (NaN-free: empty bins are 0 with count 0).
    pub excess: BTreeMap<String, Vec<f64>>,
    /// Samples per bin.
    pub counts: Vec<usize>,
    /// Mean position error of the plain estimator per bin (m), where it was run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pose_error: Option<Vec<f64>>,
}

/// Where the gap lies.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Gap {
    /// Per channel.
    pub channels: BTreeMap<String, ChannelGap>,
    /// The maps by driver.
    pub maps: Vec<DriverMap>,
    /// Static-equilibrium residual with the measured tensions, where they are logged:
    /// RMS net force (N) and net moment (N m) on the platform.
    pub wrench: Option<[f64; 2]>,
}

/// How far the gap shrinks on held-out data.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Shrink {
    /// Whitened residual excess over the floors before (nominal model), held out:
    /// `sqrt(max(mean((r/floor)^2) - 1, 0))`.
    pub residual_excess_before: f64,
    /// The same with the found effects.
    pub residual_excess_after: f64,
    /// `1 - (after/before)^2`, 0 when there was no excess.
    pub fraction_explained: f64,
    /// Per channel `[before, after]` excess (m or rad), held out.
    pub per_channel: BTreeMap<String, [f64; 2]>,
    /// Mean position error of plain estimation on the held-out data (m).
    pub pose_err_mean_before: Option<f64>,
    /// Mean position error of effect-aware estimation with the found effects (m).
    pub pose_err_mean_after: Option<f64>,
    /// Mean orientation errors (rad), before and after.
    pub ori_err_mean: Option<[f64; 2]>,
    /// Simulator replay gap with the nominal robot (mean tracker position distance,
    /// m); null without `cmd_*`.
    pub sim_gap_before: Option<f64>,
    /// The same with the found effects.
    pub sim_gap_after: Option<f64>,
}

/// Where structured excess remains after the fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Remaining {
    /// The channel.
    pub channel: String,
    /// Its remaining excess (m or rad) on the held-out data.
    pub excess: f64,
    /// The driver against which it varies most, and that variation's share of it.
    pub driver: Option<String>,
    /// Its whitened excess `excess / floor`.
    pub ratio: f64,
}

/// Data behind the report's before/after plots: for a channel, its residual against
/// its strongest driver on the held-out rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResidualSeries {
    /// The channel.
    pub channel: String,
    /// The driver's name and unit.
    pub driver: String,
    /// Driver values.
    pub x: Vec<f64>,
    /// Residual before (nominal model).
    pub before: Vec<f64>,
    /// Residual after (with the found effects).
    pub after: Vec<f64>,
}

/// The whole answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    /// `none`, `explained`, `partly_explained` or `unexplained`.
    pub verdict: Verdict,
    /// Found effects, best first.
    pub effects: Vec<FoundEffect>,
    /// Noise floor per channel (m or rad).
    pub floor: BTreeMap<String, f64>,
    /// Where the gap lies (training data).
    pub gap: Gap,
    /// How far it shrinks (held-out data).
    pub shrink: Shrink,
    /// Where structured excess remains, or null.
    pub unexplained: Option<Vec<Remaining>>,
    /// Candidates not tried, with the reason (a missing channel).
    pub dropped_candidates: Vec<String>,
    /// Samples used: `[training, held out]`.
    pub samples: [usize; 2],
    /// How the held-out part was chosen.
    pub holdout: String,
    /// Wall time per stage (s).
    pub timings: BTreeMap<String, f64>,
    /// Plot data for the report (not part of the JSON).
    #[serde(skip)]
    pub series: Vec<ResidualSeries>,
}
