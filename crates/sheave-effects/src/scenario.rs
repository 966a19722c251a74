//! The effects file: a TOML file listing effects in `[[effect]]` tables. The same
//! format serves three tools (`docs/effects.md`):
//! - a *scenario* (`models/scenarios/`): the effects the simulator plays;
//! - a *truth file* (`sheave simulate --truth`): the scenario's effects plus the
//!   provenance of the run (`robot`, `trajectory`, `seed`, `samples`) and the state at
//!   homing (`[homing]` `pose`, `tensions`, ...);
//! - an *effects file* for the estimator (`sheave estimate --effects`), and the
//!   effects a diagnosis found.
//!
//! Each loads in the others: the simulator ignores the recorded homing state (it homes
//! its own machine), the estimator ignores the provenance.
//!
//! ```toml
//! name = "irma4u-ratio"
//! description = "winch 1 transmission ratio 1.4 % off"
//! [homing]                  # optional
//! tension_target = 800.0    # N, over-constrained robots only
//! [[effect]]
//! type = "transmission_ratio"
//! errors = [0.014, 0.0, 0.0, 0.0]
//! ```
//!
//! The nominal scenario has no `[[effect]]` at all: inextensible, weightless cables and
//! perfect sensors.

use crate::effects::{ApplyContext, Effect, Perturbations};
use serde::{Deserialize, Serialize};
use sheave_model::description::line_column;
use sheave_model::{Error, Location, Robot};
use std::path::Path;

/// Where a TOML error is (`file:line:column`): its span when the parser gives one,
/// else the line of the key an "unknown field" message names when the file has it,
/// else the file alone (never a made-up `0:0`).
pub fn toml_location(file: &str, text: &str, e: &toml::de::Error) -> Location {
    if let Some(s) = e.span() {
        let (line, col) = line_column(text, s.start);
        return Location::text(file, line, col, "");
    }
    let msg = e.message();
    if let Some(rest) = msg.split("unknown field `").nth(1)
        && let Some(key) = rest.split('`').next()
    {
        for (k, l) in text.lines().enumerate() {
            let t = l.trim_start();
            if t.strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='))
            {
                return Location::text(file, k + 1, l.len() - t.len() + 1, "");
            }
        }
    }
    Location::text(file, 0, 0, "")
}

/// Homing: options for the simulator, and the state at homing where it is known (a
/// truth file records it; the estimator's effect model uses it as its reference).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Homing {
    /// Target tension of the tension distribution applied at homing on an
    /// over-constrained robot (N); default: the middle of each cable's limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_target: Option<f64>,
    /// The true platform pose at homing `[x, y, z, roll, pitch, yaw]` (m, rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<[f64; 6]>,
    /// The pose the controller believed at homing (m, rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_pose: Option<[f64; 6]>,
    /// True cable tensions at homing, one per cable (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tensions: Option<Vec<f64>>,
    /// Unstretched cable lengths at homing, one per cable (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unstretched_lengths: Option<Vec<f64>>,
    /// The encoder readings set at homing, one per cable (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoder_lengths: Option<Vec<f64>>,
}

/// An effects file (scenario, truth file, effects for the estimator): a named list of
/// effects, homing options and state, and the provenance of a simulated run.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (`scenario` is accepted for it).
    #[serde(alias = "scenario")]
    pub name: String,
    /// What it is for.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Provenance: the robot the file was written for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Provenance: the trajectory file of a simulated run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<String>,
    /// Provenance: the random seed of a simulated run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Provenance: the number of samples a simulated run wrote.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Homing options and state.
    #[serde(default, skip_serializing_if = "Homing::is_default")]
    pub homing: Homing,
    /// The effects, in file order.
    #[serde(default, rename = "effect")]
    pub effects: Vec<Box<dyn Effect>>,
    /// Where each effect is, for error messages (`file:line:column` of its
    /// `[[effect]]` table, or its place in words for a scenario built in code).
    #[serde(skip)]
    pub locations: Vec<Location>,
    /// The file the scenario was read from (empty for one built in code), for error
    /// messages about the scenario as a whole.
    #[serde(skip)]
    pub source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(alias = "scenario")]
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    robot: Option<String>,
    #[serde(default)]
    trajectory: Option<String>,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    samples: Option<usize>,
    #[serde(default)]
    homing: Homing,
    #[serde(default, rename = "effect")]
    effects: Vec<toml::Spanned<Box<dyn Effect>>>,
}

impl Homing {
    /// `true` when nothing is set (the field is then left out of a written file).
    pub fn is_default(&self) -> bool {
        *self == Homing::default()
    }
}

impl Scenario {
    /// The nominal scenario: no effect.
    pub fn nominal() -> Scenario {
        Scenario {
            name: "nominal".into(),
            description: "no effect and no noise".into(),
            robot: None,
            trajectory: None,
            seed: None,
            samples: None,
            homing: Homing::default(),
            effects: Vec::new(),
            locations: Vec::new(),
            source: String::new(),
        }
    }

    /// A scenario from effects built in code (their locations are "effect k").
    pub fn from_effects(name: &str, effects: Vec<Box<dyn Effect>>) -> Scenario {
        let locations = (0..effects.len())
            .map(|k| Location::other(format!("scenario `{name}`, effect {}", k + 1)))
            .collect();
        Scenario {
            name: name.into(),
            description: String::new(),
            robot: None,
            trajectory: None,
            seed: None,
            samples: None,
            homing: Homing::default(),
            effects,
            locations,
            source: String::new(),
        }
    }

    /// Reads a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, Error> {
        let (text, file) = sheave_model::description::read_file(
            path.as_ref(),
            "scenario file",
            "shipped scenarios are in models/scenarios/ of the repository",
        )?;
        Scenario::from_toml_str(&text, &file)
    }

    /// Parses a scenario; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, Error> {
        let raw: ScenarioFile = toml::from_str(text).map_err(|e| {
            let location = toml_location(file, text, &e);
            let msg = e.message().trim().replace('\n', " ");
            let hint = if msg.contains("unknown variant")
                || msg.contains("unknown") && msg.contains("type")
            {
                format!(
                    "use one of the effect types: {}",
                    crate::effects::TAGS.join(", ")
                )
            } else if msg.contains("missing field") {
                "add the key; docs/effects.md lists each effect's parameters".to_string()
            } else {
                "correct the TOML at that place (docs/effects.md documents the format)".to_string()
            };
            Error::new(location, msg, hint)
        })?;
        let mut effects = Vec::with_capacity(raw.effects.len());
        let mut locations = Vec::with_capacity(raw.effects.len());
        for s in raw.effects {
            let (line, col) = line_column(text, s.span().start);
            locations.push(Location::text(file, line, col, ""));
            effects.push(s.into_inner());
        }
        Ok(Scenario {
            name: raw.name,
            description: raw.description,
            robot: raw.robot,
            trajectory: raw.trajectory,
            seed: raw.seed,
            samples: raw.samples,
            homing: raw.homing,
            effects,
            locations,
            source: file.to_string(),
        })
    }

    /// Where the scenario as a whole is, for error messages: its file (with the
    /// scenario's name), or `scenario `name`` for one built in code.
    pub fn origin(&self) -> String {
        if self.source.is_empty() {
            format!("scenario `{}`", self.name)
        } else {
            format!("{} (scenario `{}`)", self.source, self.name)
        }
    }

    /// Where the `k`-th effect (0-based) is: its `[[effect]]` table, or `effect k+1`.
    pub fn effect_location(&self, k: usize) -> Location {
        self.locations
            .get(k)
            .cloned()
            .unwrap_or_else(|| Location::other(format!("effect {}", k + 1)))
    }

    /// Validates every effect against `robot` and folds them into [`Perturbations`].
    pub fn perturbations(&self, robot: &Robot) -> Result<Perturbations, Error> {
        let mut p = Perturbations::none(robot.cable_count());
        // Effects whose parameters replace, rather than add to, an earlier instance: a
        // second one would silently win while the truth file listed both.
        const SINGLE: [&str; 8] = [
            "elasticity",
            "sag",
            "swivel_friction",
            "ahrs_noise",
            "yaw_drift",
            "load_cell_noise",
            "tracker_noise",
            "creep",
        ];
        for (k, e) in self.effects.iter().enumerate() {
            let tag = e.typetag_name();
            if SINGLE.contains(&tag) && self.effects[..k].iter().any(|o| o.typetag_name() == tag) {
                return Err(Error::new(
                    self.effect_location(k),
                    format!("effect `{tag}` appears twice in the scenario"),
                    "merge the two into one [[effect]] (per-cable parameters are lists)",
                ));
            }
        }
        for (k, e) in self.effects.iter().enumerate() {
            let ctx = ApplyContext {
                robot,
                stream: k as u64 + 1,
            };
            e.apply(&ctx, &mut p).map_err(|err| {
                let hint = if err.hint.is_empty() {
                    crate::effects::PARAMS_HINT.to_string()
                } else {
                    err.hint
                };
                Error::new(
                    self.effect_location(k),
                    format!("effect `{}`: {}", e.typetag_name(), err.message),
                    hint,
                )
            })?;
        }
        if let Some(t) = self.homing.tension_target
            && !(t.is_finite() && t > 0.0)
        {
            return Err(Error::other(
                self.origin(),
                format!("homing.tension_target = {t} is not a positive tension"),
                "give a tension in N inside the cables' limits",
            ));
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn irma() -> Robot {
        Robot::load(format!(
            "{}/../../robots/irma4u.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    }

    #[test]
    fn parses_effects_and_locates_errors() {
        let text = "name = \"t\"\n[[effect]]\ntype = \"transmission_ratio\"\nerrors = [0.014, 0.0, 0.0, 0.0]\n[[effect]]\ntype = \"ahrs_bias\"\nbias = [0.0, 0.01, 0.0]\n";
        let s = Scenario::from_toml_str(text, "t.toml").unwrap();
        assert_eq!(s.effects.len(), 2);
        assert_eq!(s.effects[0].typetag_name(), "transmission_ratio");
        let p = s.perturbations(&irma()).unwrap();
        assert_eq!(p.ratio_sensor, vec![0.014, 0.0, 0.0, 0.0]);
        assert_eq!(p.ahrs_bias.y, 0.01);

        let bad =
            "name = \"t\"\n[[effect]]\ntype = \"transmission_ratio\"\nerrors = [0.014, 0.0]\n";
        let e = Scenario::from_toml_str(bad, "b.toml")
            .unwrap()
            .perturbations(&irma())
            .unwrap_err();
        let line = e.to_string();
        assert!(
            line.starts_with("b.toml:2:1: effect `transmission_ratio`: `errors` has 2 entries"),
            "{line}"
        );
        assert!(line.contains("fix:") && !line.contains('\n'));

        let unknown = "name = \"t\"\n[[effect]]\ntype = \"magic\"\n";
        let e = Scenario::from_toml_str(unknown, "u.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("u.toml:"), "{e}");
        assert!(e.contains("elasticity") && e.contains("payload"), "{e}");
    }

    #[test]
    fn an_effects_error_is_placed_at_its_table_with_its_own_fix() {
        // A message holding "; " inside parentheses stays whole: the effect returns
        // what and fix apart, nothing splits a string.
        let text = "name = \"t\"\n\n[[effect]]\ntype = \"load_cell_offset\"\noffsets = [1e9, 0.0, 0.0, 0.0]\n";
        let e = Scenario::from_toml_str(text, "o.toml")
            .unwrap()
            .perturbations(&irma())
            .unwrap_err();
        assert_eq!(e.location, Location::text("o.toml", 3, 1, ""));
        assert!(
            e.message
                .starts_with("effect `load_cell_offset`: `offsets[0]` = 1e9 N")
                && e.message.ends_with("leaves no information on the tension)"),
            "{e}"
        );
        assert_eq!(e.hint, "give a value within it");
    }
}
