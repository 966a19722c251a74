//! Robot descriptions in TOML (`robots/*.toml`): the file schema, and its validation
//! into a [`Robot`].
//!
//! Unknown keys are rejected. Every error names the file, line and column, the key,
//! what is wrong and how to fix it. The schema, key by key, is documented in
//! `docs/robots.md`; the shipped files in `robots/` are worked examples.
//!
//! ```
//! let text = r#"
//! name = "tiny"
//! home = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
//! actuated = ["x", "y", "z"]
//! [platform]
//! mass = 1.0
//! center_of_gravity = [0.0, 0.0, -0.1]
//! inertia = [0.01, 0.01, 0.01]
//! [[cable]]
//! index = 1
//! platform_anchor = [0.0, 0.0, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [1.0, 0.0, 1.0] }
//! [[cable]]
//! index = 2
//! platform_anchor = [0.0, 0.0, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [-1.0, 1.0, 1.0] }
//! [[cable]]
//! index = 3
//! platform_anchor = [0.0, 0.0, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [-1.0, -1.0, 1.0] }
//! "#;
//! let robot = sheave_model::Robot::from_toml_str(text, "tiny.toml").unwrap();
//! assert_eq!(robot.class(), sheave_model::RobotClass::UnderActuated);
//! ```

use crate::cable::{FrameAnchor, PointAnchor, SwivelPulley};
use crate::pose::Pose;
use crate::robot::*;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// A problem in a description file, with where it is and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct DescriptionError {
    /// The file (as given by the caller).
    pub file: String,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
    /// Dotted key path, e.g. `cable[2].anchor.i`.
    pub key: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.key.is_empty() {
            write!(f, ": `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)?;
        if !self.hint.is_empty() {
            write!(f, "; fix: {}", self.hint)?;
        }
        Ok(())
    }
}

impl std::error::Error for DescriptionError {}

/// Why a text file could not be read: see [`read_text`].
#[derive(Debug)]
pub enum ReadTextError {
    /// The file could not be read (missing, a directory, no permission).
    Io(std::io::Error),
    /// The file is not UTF-8 text: where its first invalid byte is (`offset` from 0,
    /// `line` and `column` 1-based).
    NotUtf8 {
        /// Byte offset of the first invalid byte.
        offset: usize,
        /// Its line.
        line: usize,
        /// Its column (in characters).
        column: usize,
    },
    /// The file is larger than [`MAX_TEXT_BYTES`] (an endless device, a wrong file).
    TooLarge,
}

/// The largest text file a loader reads: 1 GiB (assumed: a log of a few million
/// samples; a larger one, or an endless device such as `/dev/zero`, is refused).
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

impl ReadTextError {
    /// What is wrong, for a file that is a `what` (e.g. "robot file").
    pub fn message(&self, what: &str) -> String {
        match self {
            ReadTextError::Io(e) => format!("cannot read the {what}: {e}"),
            ReadTextError::NotUtf8 { offset, .. } => format!(
                "the {what} is not UTF-8 text (the byte at offset {offset} is not valid UTF-8)"
            ),
            ReadTextError::TooLarge => format!(
                "the {what} is larger than {} MiB, the most sheave reads",
                MAX_TEXT_BYTES >> 20
            ),
        }
    }

    /// How to fix it; `io_hint` is the loader's hint for an I/O error (the path).
    pub fn hint(&self, io_hint: &str) -> String {
        match self {
            ReadTextError::Io(_) => io_hint.to_string(),
            ReadTextError::NotUtf8 { .. } => "save it as UTF-8 text (plain ASCII is fine); a binary, compressed or otherwise encoded file cannot be read".into(),
            ReadTextError::TooLarge => "give the text file itself (not a device), or split it".into(),
        }
    }

    /// (line, column) of the problem, 1-based; (0, 0) when it has no place.
    pub fn location(&self) -> (usize, usize) {
        match self {
            ReadTextError::NotUtf8 { line, column, .. } => (*line, *column),
            _ => (0, 0),
        }
    }
}

/// Reads a text file for a loader: at most [`MAX_TEXT_BYTES`], UTF-8 (where its
/// first invalid byte is otherwise).
pub fn read_text(path: &Path) -> Result<String, ReadTextError> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_TEXT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(ReadTextError::Io)?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(ReadTextError::TooLarge);
    }
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(&e.as_bytes()[..offset]).unwrap_or_default();
        let (line, column) = line_column(before, offset);
        ReadTextError::NotUtf8 {
            offset,
            line,
            column,
        }
    })
}

/// Reads a text file for a loader; the error names the file, what it was (`what`, e.g.
/// "robot file") and where the shipped ones are (`shipped`). Returns the text and the
/// file name as errors should show it.
pub fn read_file(
    path: &Path,
    what: &str,
    shipped: &str,
) -> Result<(String, String), DescriptionError> {
    let file = path.display().to_string();
    match read_text(path) {
        Ok(text) => Ok((text, file)),
        Err(e) => {
            let (line, column) = e.location();
            Err(DescriptionError {
                file,
                line,
                column,
                key: String::new(),
                message: e.message(what),
                hint: e.hint(&format!("check the path; {shipped}")),
            })
        }
    }
}

/// Where a byte span starts, as (line, column), both 1-based.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// Turns a `toml` deserialisation error into a [`DescriptionError`] with a location.
pub fn toml_error(text: &str, file: &str, err: &toml::de::Error) -> DescriptionError {
    let (line, column) = err
        .span()
        .map(|s| line_column(text, s.start))
        .unwrap_or((0, 0));
    let msg = err.message().trim().to_string();
    let hint = if msg.contains("unknown field") {
        "remove or rename the key; the accepted keys are listed in the message and in docs/robots.md"
    } else if msg.contains("missing field") {
        "add the key; docs/robots.md lists the required keys of each table"
    } else if msg.contains("unknown variant") {
        "use one of the listed `type` names"
    } else {
        "correct the TOML at that place"
    };
    DescriptionError {
        file: file.to_string(),
        line,
        column,
        key: String::new(),
        message: msg,
        hint: hint.to_string(),
    }
}

type SVec3 = Spanned<[f64; 3]>;
type SF64 = Spanned<f64>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: Spanned<String>,
    #[serde(default)]
    description: Option<String>,
    platform: PlatformFile,
    #[serde(default)]
    actuated: Option<Spanned<Vec<Spanned<String>>>>,
    home: Spanned<[f64; 6]>,
    #[serde(rename = "cable")]
    cables: Spanned<Vec<CableFile>>,
    #[serde(default)]
    ahrs: Option<AhrsFile>,
    #[serde(default)]
    tracker: Option<TrackerFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlatformFile {
    mass: SF64,
    center_of_gravity: SVec3,
    /// Principal moments about G (diagonal of the inertia tensor).
    inertia: SVec3,
    /// Products of inertia `[ixy, ixz, iyz]`, zero when absent.
    #[serde(default)]
    inertia_products: Option<SVec3>,
}

/// The frame anchor table. Read as one struct and checked by hand (rather than as a
/// serde internally tagged enum) because serde buffers tagged enums and loses the
/// spans that errors need.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AnchorFile {
    #[serde(rename = "type")]
    kind: Spanned<String>,
    d: Option<SVec3>,
    i: Option<SVec3>,
    j: Option<SVec3>,
    k: Option<SVec3>,
    r: Option<SF64>,
    position: Option<SVec3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CableFile {
    index: Spanned<i64>,
    anchor: Spanned<AnchorFile>,
    platform_anchor: SVec3,
    stiffness: SF64,
    weight_per_length: SF64,
    tension_min: SF64,
    tension_max: SF64,
    #[serde(default)]
    encoder: Option<EncoderFile>,
    #[serde(default)]
    swivel_encoder: Option<Spanned<SwivelEncoderFile>>,
    #[serde(default)]
    load_cell: Option<LoadCellFile>,
    #[serde(default)]
    laser: Option<LaserFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EncoderFile {
    ratio: SF64,
    #[serde(default = "one")]
    sign: SF64,
    #[serde(default = "zero")]
    zero: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SwivelEncoderFile {
    resolution: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LoadCellFile {
    accuracy: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LaserFile {
    offset: SF64,
    repeatability: SF64,
    accuracy: SF64,
    period: SF64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AhrsFile {
    model: String,
    accuracy: SVec3,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackerFile {
    model: String,
    position_accuracy: SF64,
    rotation_accuracy: SF64,
}

fn one() -> SF64 {
    Spanned::new(0..0, 1.0)
}
fn zero() -> SF64 {
    Spanned::new(0..0, 0.0)
}

/// Tolerance on the orthonormality of swivel frames. Assumed: files carry at least
/// six significant digits.
pub const FRAME_TOLERANCE: f64 = 1e-6;

struct Checker<'a> {
    text: &'a str,
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, span: Range<usize>, key: &str, message: String, hint: &str) -> DescriptionError {
        let (line, column) = if span.is_empty() && span.start == 0 {
            (0, 0)
        } else {
            line_column(self.text, span.start)
        };
        DescriptionError {
            file: self.file.to_string(),
            line,
            column,
            key: key.to_string(),
            message,
            hint: hint.to_string(),
        }
    }

    fn finite(&self, v: &SF64, key: &str) -> Result<f64, DescriptionError> {
        if v.get_ref().is_finite() {
            Ok(*v.get_ref())
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("{} is not a finite number", v.get_ref()),
                "give a finite value in SI units",
            ))
        }
    }

    fn positive(&self, v: &SF64, key: &str, unit: &str) -> Result<f64, DescriptionError> {
        let x = self.finite(v, key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("must be positive, got {x}"),
                &format!("give a positive value in {unit}"),
            ))
        }
    }

    fn non_negative(&self, v: &SF64, key: &str, unit: &str) -> Result<f64, DescriptionError> {
        let x = self.finite(v, key)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("must not be negative, got {x}"),
                &format!("give a value >= 0 in {unit}"),
            ))
        }
    }

    fn vec3(&self, v: &SVec3, key: &str) -> Result<Vector3<f64>, DescriptionError> {
        let a = v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vector3::new(a[0], a[1], a[2]))
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("{a:?} has a non-finite component"),
                "give three finite numbers in SI units",
            ))
        }
    }
}

impl Robot {
    /// Reads and validates a robot description file.
    pub fn load(path: impl AsRef<Path>) -> Result<Robot, DescriptionError> {
        let (text, file) = read_file(
            path.as_ref(),
            "robot file",
            "the shipped robots are in robots/",
        )?;
        Robot::from_toml_str(&text, &file)
    }

    /// Parses and validates a robot description; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Robot, DescriptionError> {
        let raw: RobotFile = toml::from_str(text).map_err(|e| toml_error(text, file, &e))?;
        validate(raw, &Checker { text, file })
    }
}

fn validate(raw: RobotFile, ck: &Checker<'_>) -> Result<Robot, DescriptionError> {
    let name = raw.name.get_ref().trim().to_string();
    if name.is_empty() {
        return Err(ck.err(
            raw.name.span(),
            "name",
            "the robot name is empty".into(),
            "give the robot a name",
        ));
    }

    // Platform.
    let p = &raw.platform;
    let mass = ck.positive(&p.mass, "platform.mass", "kg")?;
    let cog = ck.vec3(&p.center_of_gravity, "platform.center_of_gravity")?;
    let diag = ck.vec3(&p.inertia, "platform.inertia")?;
    if diag.iter().any(|&x| x <= 0.0) {
        return Err(ck.err(
            p.inertia.span(),
            "platform.inertia",
            format!(
                "principal moments must be positive, got {:?}",
                diag.as_slice()
            ),
            "give [ixx, iyy, izz] in kg m^2, each > 0",
        ));
    }
    let prod = match &p.inertia_products {
        Some(v) => ck.vec3(v, "platform.inertia_products")?,
        None => Vector3::zeros(),
    };
    let inertia = Matrix3::new(
        diag.x, prod.x, prod.y, prod.x, diag.y, prod.z, prod.y, prod.z, diag.z,
    );
    if inertia.symmetric_eigenvalues().iter().any(|&e| e <= 0.0) {
        let span = p
            .inertia_products
            .as_ref()
            .map(|s| s.span())
            .unwrap_or(p.inertia.span());
        return Err(ck.err(
            span,
            "platform.inertia_products",
            "the inertia tensor is not positive definite".into(),
            "check the products of inertia",
        ));
    }

    // Cables: indices 1..n without gaps or repeats.
    let cables_span = raw.cables.span();
    let mut cables_raw = raw.cables.into_inner();
    if cables_raw.is_empty() {
        return Err(ck.err(
            cables_span,
            "cable",
            "the robot has no cables".into(),
            "add [[cable]] tables",
        ));
    }
    let n = cables_raw.len();
    for c in &cables_raw {
        let ix = *c.index.get_ref();
        if ix < 1 || ix as usize > n {
            return Err(ck.err(
                c.index.span(),
                "cable.index",
                format!("index {ix} is outside 1..={n}"),
                &format!("number the {n} cables 1 to {n} without gaps"),
            ));
        }
    }
    cables_raw.sort_by_key(|c| *c.index.get_ref());
    for w in cables_raw.windows(2) {
        if w[0].index.get_ref() == w[1].index.get_ref() {
            return Err(ck.err(
                w[1].index.span(),
                "cable.index",
                format!("cable index {} is used twice", w[1].index.get_ref()),
                &format!("number the {n} cables 1 to {n}, each once"),
            ));
        }
    }

    let mut cables = Vec::with_capacity(n);
    let index_spans: Vec<Range<usize>> = cables_raw.iter().map(|c| c.index.span()).collect();
    for c in cables_raw {
        let ix = *c.index.get_ref() as usize;
        let key = |k: &str| format!("cable[{ix}].{k}");
        let a = c.anchor.into_inner();
        let need = |v: &Option<SVec3>, nm: &str| -> Result<SVec3, DescriptionError> {
            v.clone().ok_or_else(|| {
                ck.err(
                    a.kind.span(),
                    &key("anchor"),
                    format!("a {} anchor needs `{nm}`", a.kind.get_ref()),
                    &format!("add `{nm}` to the anchor table"),
                )
            })
        };
        let anchor = match a.kind.get_ref().as_str() {
            "point" => {
                for (v, nm) in [(&a.d, "d"), (&a.i, "i"), (&a.j, "j"), (&a.k, "k")] {
                    if let Some(v) = v {
                        return Err(ck.err(
                            v.span(),
                            &key(&format!("anchor.{nm}")),
                            format!("`{nm}` belongs to a swivel_pulley, not a point anchor"),
                            "remove it, or set type = \"swivel_pulley\"",
                        ));
                    }
                }
                if let Some(r) = &a.r {
                    return Err(ck.err(
                        r.span(),
                        &key("anchor.r"),
                        "a point anchor has no radius".into(),
                        "remove r, or set type = \"swivel_pulley\"",
                    ));
                }
                FrameAnchor::Point(PointAnchor {
                    position: ck.vec3(&need(&a.position, "position")?, &key("anchor.position"))?,
                })
            }
            "swivel_pulley" => {
                if let Some(v) = &a.position {
                    return Err(ck.err(
                        v.span(),
                        &key("anchor.position"),
                        "a swivel_pulley is placed by `d`, not `position`".into(),
                        "rename position to d",
                    ));
                }
                let (d, i, j, k) = (
                    need(&a.d, "d")?,
                    need(&a.i, "i")?,
                    need(&a.j, "j")?,
                    need(&a.k, "k")?,
                );
                let r = a.r.clone().ok_or_else(|| {
                    ck.err(
                        a.kind.span(),
                        &key("anchor"),
                        "a swivel_pulley anchor needs `r`".into(),
                        "add the pulley radius r (m)",
                    )
                })?;
                let dv = ck.vec3(&d, &key("anchor.d"))?;
                let iv = ck.vec3(&i, &key("anchor.i"))?;
                let jv = ck.vec3(&j, &key("anchor.j"))?;
                let kv = ck.vec3(&k, &key("anchor.k"))?;
                let rv = ck.positive(
                    &r,
                    &key("anchor.r"),
                    "m (the pulley radius to the cable's centre line)",
                )?;
                for (v, s, nm) in [(&iv, &i, "i"), (&jv, &j, "j"), (&kv, &k, "k")] {
                    if (v.norm() - 1.0).abs() > FRAME_TOLERANCE {
                        return Err(ck.err(
                            s.span(),
                            &key(&format!("anchor.{nm}")),
                            format!(
                                "the swivel frame is not orthonormal: |{nm}| = {:.9}",
                                v.norm()
                            ),
                            "give unit vectors i, j, k, mutually orthogonal, with i x j = k",
                        ));
                    }
                }
                for (x, y, s, nm) in [
                    (&iv, &jv, &j, "i.j"),
                    (&iv, &kv, &k, "i.k"),
                    (&jv, &kv, &k, "j.k"),
                ] {
                    if x.dot(y).abs() > FRAME_TOLERANCE {
                        return Err(ck.err(
                            s.span(),
                            &key("anchor"),
                            format!(
                                "the swivel frame is not orthonormal: {nm} = {:.3e}",
                                x.dot(y)
                            ),
                            "give unit vectors i, j, k, mutually orthogonal, with i x j = k",
                        ));
                    }
                }
                if iv.cross(&jv).dot(&kv) < 0.0 {
                    return Err(ck.err(
                        k.span(),
                        &key("anchor.k"),
                        "the swivel frame is left-handed (i x j = -k)".into(),
                        "flip k (or swap i and j) so that i x j = k",
                    ));
                }
                FrameAnchor::SwivelPulley(SwivelPulley {
                    d: dv,
                    i: iv,
                    j: jv,
                    k: kv,
                    r: rv,
                })
            }
            other => {
                return Err(ck.err(
                    a.kind.span(),
                    &key("anchor.type"),
                    format!("unknown anchor type `{other}`"),
                    "use type = \"swivel_pulley\" or type = \"point\"",
                ));
            }
        };
        let platform_anchor = ck.vec3(&c.platform_anchor, &key("platform_anchor"))?;
        let stiffness = ck.positive(&c.stiffness, &key("stiffness"), "N (axial stiffness EA)")?;
        let weight_per_length =
            ck.non_negative(&c.weight_per_length, &key("weight_per_length"), "N/m")?;
        let tension_min = ck.non_negative(&c.tension_min, &key("tension_min"), "N")?;
        let tension_max = ck.positive(&c.tension_max, &key("tension_max"), "N")?;
        if tension_max <= tension_min {
            return Err(ck.err(
                c.tension_max.span(),
                &key("tension_max"),
                format!("tension_max = {tension_max} N is not above tension_min = {tension_min} N"),
                "give tension_min < tension_max",
            ));
        }
        let mut sensors = CableSensors::default();
        if let Some(e) = &c.encoder {
            let ratio = ck.positive(&e.ratio, &key("encoder.ratio"), "m per count")?;
            let sign = ck.finite(&e.sign, &key("encoder.sign"))?;
            if sign != 1.0 && sign != -1.0 {
                return Err(ck.err(
                    e.sign.span(),
                    &key("encoder.sign"),
                    format!("sign must be 1 or -1, got {sign}"),
                    "give 1 if counts grow as the cable pays out, else -1",
                ));
            }
            let zero = ck.finite(&e.zero, &key("encoder.zero"))?;
            sensors.encoder = Some(Encoder { ratio, sign, zero });
        }
        if let Some(s) = &c.swivel_encoder {
            if matches!(anchor, FrameAnchor::Point(_)) {
                return Err(ck.err(
                    s.span(),
                    &key("swivel_encoder"),
                    "a point anchor has no swivel axis to measure".into(),
                    "remove swivel_encoder or make the anchor a swivel_pulley",
                ));
            }
            let resolution = ck.positive(
                &s.get_ref().resolution,
                &key("swivel_encoder.resolution"),
                "rad",
            )?;
            sensors.swivel_encoder = Some(SwivelEncoder { resolution });
        }
        if let Some(l) = &c.load_cell {
            sensors.load_cell = Some(LoadCell {
                accuracy: ck.non_negative(&l.accuracy, &key("load_cell.accuracy"), "N")?,
            });
        }
        if let Some(l) = &c.laser {
            sensors.laser = Some(Laser {
                offset: ck.finite(&l.offset, &key("laser.offset"))?,
                repeatability: ck.non_negative(
                    &l.repeatability,
                    &key("laser.repeatability"),
                    "m",
                )?,
                accuracy: ck.non_negative(&l.accuracy, &key("laser.accuracy"), "m")?,
                period: ck.positive(&l.period, &key("laser.period"), "s")?,
            });
        }
        cables.push(Cable {
            index: ix,
            anchor,
            platform_anchor,
            stiffness,
            weight_per_length,
            tension_min,
            tension_max,
            sensors,
        });
    }

    // Two cables between the same pair of points are one cable described twice (a
    // copy-paste slip): they would make the length Jacobian rank-deficient.
    for (b, cb) in cables.iter().enumerate() {
        for ca in &cables[..b] {
            let same = (ca.anchor.entry_point() - cb.anchor.entry_point()).norm() < 1e-9
                && (ca.platform_anchor - cb.platform_anchor).norm() < 1e-9;
            if same {
                let span = index_spans[b].clone();
                return Err(ck.err(
                    span,
                    &format!("cable[{}]", cb.index),
                    format!(
                        "cable {} runs between the same frame and platform anchors as cable {}",
                        cb.index, ca.index
                    ),
                    "give each cable its own frame or platform anchor, or remove the duplicate",
                ));
            }
        }
    }

    // Actuated coordinates: all six unless under-actuated, where one per cable.
    let expected = n.min(6);
    let actuated = match &raw.actuated {
        None if n >= 6 => Coordinate::ALL.to_vec(),
        None => {
            return Err(ck.err(
                0..0,
                "actuated",
                format!(
                    "an under-actuated robot ({n} cables) must list its {n} actuated coordinates"
                ),
                &format!("add e.g. actuated = [\"x\", \"y\", \"z\", \"yaw\"] with {n} names"),
            ));
        }
        Some(list) => {
            let mut out: Vec<Coordinate> = Vec::new();
            for s in list.get_ref() {
                let c = Coordinate::parse(s.get_ref()).ok_or_else(|| {
                    ck.err(
                        s.span(),
                        "actuated",
                        format!("`{}` is not a pose coordinate", s.get_ref()),
                        "use x, y, z, roll, pitch or yaw",
                    )
                })?;
                if out.contains(&c) {
                    return Err(ck.err(
                        s.span(),
                        "actuated",
                        format!("`{}` is listed twice", s.get_ref()),
                        "list each coordinate once",
                    ));
                }
                out.push(c);
            }
            if out.len() != expected {
                return Err(ck.err(
                    list.span(),
                    "actuated",
                    format!(
                        "{} actuated coordinates for {n} cables; expected {expected}",
                        out.len()
                    ),
                    &format!("list {expected} coordinates (one per cable, at most six)"),
                ));
            }
            out
        }
    };

    let h = raw.home.get_ref();
    if h.iter().any(|x| !x.is_finite()) {
        return Err(ck.err(
            raw.home.span(),
            "home",
            "the home pose has a non-finite component".into(),
            "give [x, y, z, roll, pitch, yaw] in m and rad",
        ));
    }
    let home = Pose::new(h[0], h[1], h[2], h[3], h[4], h[5]);

    let ahrs = match &raw.ahrs {
        Some(a) => Some(Ahrs {
            model: a.model.clone(),
            accuracy: ck.vec3(&a.accuracy, "ahrs.accuracy")?,
        }),
        None => None,
    };
    let tracker = match &raw.tracker {
        Some(t) => Some(Tracker {
            model: t.model.clone(),
            position_accuracy: ck.non_negative(
                &t.position_accuracy,
                "tracker.position_accuracy",
                "m",
            )?,
            rotation_accuracy: ck.non_negative(
                &t.rotation_accuracy,
                "tracker.rotation_accuracy",
                "rad",
            )?,
        }),
        None => None,
    };
    let _ = raw.description;

    let robot = Robot {
        name,
        platform: Platform {
            mass,
            center_of_gravity: cog,
            inertia,
        },
        actuated,
        cables,
        ahrs,
        tracker,
        home,
    };
    // The home pose must be a pose where every cable's geometry is defined.
    if let Err(e) = robot.inverse_kinematics(&robot.home) {
        return Err(ck.err(
            raw.home.span(),
            "home",
            format!("the geometry is undefined at the home pose: {e}"),
            "choose a home pose inside the workspace",
        ));
    }
    Ok(robot)
}
