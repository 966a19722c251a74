//! The file schema of `robots/*.toml`, as read by serde before validation.
//!
//! Fixed-size arrays (`home`, vectors) are read as lists of any length and their
//! length is checked by hand, so that a list with a value too many is refused with its
//! location instead of being cut short (`docs/robots.md`).

use serde::Deserialize;
use toml::Spanned;

/// A located list of numbers that must have a fixed length (checked by hand).
pub(super) type SArr = Spanned<Vec<f64>>;
/// A located number.
pub(super) type SF64 = Spanned<f64>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RobotFile {
    pub name: Spanned<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub platform: PlatformFile,
    #[serde(default)]
    pub actuated: Option<Spanned<Vec<Spanned<String>>>>,
    pub home: SArr,
    #[serde(rename = "cable")]
    pub cables: Spanned<Vec<CableFile>>,
    #[serde(default)]
    pub ahrs: Option<AhrsFile>,
    #[serde(default)]
    pub tracker: Option<TrackerFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlatformFile {
    pub mass: SF64,
    pub center_of_gravity: SArr,
    /// Principal moments about G (diagonal of the inertia tensor).
    pub inertia: SArr,
    /// Products of inertia `[ixy, ixz, iyz]`, zero when absent.
    #[serde(default)]
    pub inertia_products: Option<SArr>,
}

/// The frame anchor table. Read as one struct and checked by hand (rather than as a
/// serde internally tagged enum) because serde buffers tagged enums and loses the
/// spans that errors need.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AnchorFile {
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    pub d: Option<SArr>,
    pub i: Option<SArr>,
    pub j: Option<SArr>,
    pub k: Option<SArr>,
    pub r: Option<SF64>,
    pub position: Option<SArr>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CableFile {
    pub index: Spanned<i64>,
    pub anchor: Spanned<AnchorFile>,
    pub platform_anchor: SArr,
    pub stiffness: SF64,
    pub weight_per_length: SF64,
    pub tension_min: SF64,
    pub tension_max: SF64,
    #[serde(default)]
    pub encoder: Option<EncoderFile>,
    #[serde(default)]
    pub swivel_encoder: Option<Spanned<SwivelEncoderFile>>,
    #[serde(default)]
    pub load_cell: Option<LoadCellFile>,
    #[serde(default)]
    pub laser: Option<LaserFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EncoderFile {
    pub ratio: SF64,
    #[serde(default = "one")]
    pub sign: SF64,
    #[serde(default = "zero")]
    pub zero: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SwivelEncoderFile {
    pub resolution: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LoadCellFile {
    pub accuracy: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LaserFile {
    pub offset: SF64,
    pub repeatability: SF64,
    pub accuracy: SF64,
    pub period: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AhrsFile {
    pub model: String,
    pub accuracy: SArr,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TrackerFile {
    pub model: String,
    pub position_accuracy: SF64,
    pub rotation_accuracy: SF64,
}

fn one() -> SF64 {
    Spanned::new(0..0, 1.0)
}
fn zero() -> SF64 {
    Spanned::new(0..0, 0.0)
}
