//! Robot descriptions in TOML (`robots/*.toml`): the file schema, and its validation
//! into a [`Robot`].
//!
//! Unknown keys are rejected, and so are lists with more or fewer values than their
//! key takes and magnitudes outside the plausible ranges of [`limits`]. Every error names the file, line and column, the key,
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
//! platform_anchor = [0.1, 0.0, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [1.0, 0.0, 1.0] }
//! [[cable]]
//! index = 2
//! platform_anchor = [-0.05, 0.087, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [-1.0, 1.0, 1.0] }
//! [[cable]]
//! index = 3
//! platform_anchor = [-0.05, -0.087, 0.0]
//! stiffness = 1e5
//! weight_per_length = 0.01
//! tension_min = 0.0
//! tension_max = 100.0
//! anchor = { type = "point", position = [-1.0, -1.0, 1.0] }
//! "#;
//! let robot = sheave_model::Robot::from_toml_str(text, "tiny.toml").unwrap();
//! assert_eq!(robot.class(), sheave_model::RobotClass::UnderActuated);
//! ```

mod actuated;
mod anchor;
mod cables;
mod checker;
mod instruments;
pub mod limits;
mod platform;
mod schema;
mod text;

pub use cables::SAME_POINT;
pub(crate) use cables::{
    coincide_message, duplicate_cables, duplicate_message, platform_anchors_coincide,
};
pub use text::{ECHO_CHARS, MAX_TEXT_BYTES, ReadTextError, echo_cell, read_text};

use crate::error::{Error, Location};
use crate::robot::Robot;
use checker::Checker;
use schema::RobotFile;
use std::path::Path;

/// Reads a text file for a loader; the error names the file, what it was (`what`, e.g.
/// "robot file") and where the shipped ones are (`shipped`). Returns the text and the
/// file name as errors should show it.
pub fn read_file(path: &Path, what: &str, shipped: &str) -> Result<(String, String), Error> {
    let file = path.display().to_string();
    match read_text(path) {
        Ok(text) => Ok((text, file)),
        Err(e) => {
            let (line, column) = e.location();
            Err(Error::new(
                Location::text(file, line, column, ""),
                e.message(what),
                e.hint(&format!("check the path; {shipped}")),
            ))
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

/// Turns a `toml` deserialisation error into a [`Error`] with a location.
pub fn toml_error(text: &str, file: &str, err: &toml::de::Error) -> Error {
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
    Error::new(Location::text(file, line, column, ""), msg, hint)
}

/// Tolerance on the orthonormality of swivel frames. Assumed: files carry at least
/// six significant digits.
pub const FRAME_TOLERANCE: f64 = 1e-6;

impl Robot {
    /// Reads and validates a robot description file.
    pub fn load(path: impl AsRef<Path>) -> Result<Robot, Error> {
        let (text, file) = read_file(
            path.as_ref(),
            "robot file",
            "the shipped robots are in robots/",
        )?;
        Robot::from_toml_str(&text, &file)
    }

    /// Parses and validates a robot description; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Robot, Error> {
        let raw: RobotFile = toml::from_str(text).map_err(|e| toml_error(text, file, &e))?;
        validate(raw, &Checker { text, file })
    }
}

fn validate(raw: RobotFile, ck: &Checker<'_>) -> Result<Robot, Error> {
    let name = raw.name.get_ref().trim().to_string();
    if name.is_empty() {
        return Err(ck.err(
            raw.name.span(),
            "name",
            "the robot name is empty".into(),
            "give the robot a name",
        ));
    }
    let platform = platform::platform(&raw.platform, ck)?;
    let home_span = raw.home.span();
    let checked = cables::cables(raw.cables, ck)?;
    let actuated = actuated::actuated(&raw.actuated, checked.cables.len(), ck)?;
    let home = actuated::home(&raw.home, ck)?;
    let ahrs = raw
        .ahrs
        .as_ref()
        .map(|a| instruments::ahrs(a, ck))
        .transpose()?;
    let tracker = raw
        .tracker
        .as_ref()
        .map(|t| instruments::tracker(t, ck))
        .transpose()?;
    let _ = raw.description;

    let robot = Robot {
        name,
        platform,
        actuated,
        cables: checked.cables,
        ahrs,
        tracker,
        home,
    };
    // The home pose must be a pose where every cable's geometry is defined.
    if let Err(e) = robot.inverse_kinematics(&robot.home) {
        return Err(ck.err(
            home_span,
            "home",
            format!("the geometry is undefined at the home pose: {e}"),
            "choose a home pose inside the workspace",
        ));
    }
    Ok(robot)
}
