//! Error-model files (`models/*.toml`): which channels to fuse and the error model of
//! each, checked against a robot.
//!
//! ```toml
//! robot = "irma4u"          # optional: the robot the file was made for
//! [[channel]]
//! measure = { type = "cable_length", cable = 1 }
//! error = { type = "linear", a = 9.213e-3, b = -3.8e-5, floor = 1e-3 }
//! ```

use crate::channel::{Channel, EvalContext};
use crate::error_model::ErrorModel;
use serde::Deserialize;
use sheave_model::description::{line_column, read_file, toml_error};
use sheave_model::{Error, Location, Robot, Signal};
use std::path::Path;
use toml::Spanned;

/// One fused channel and its error model.
#[derive(Debug)]
pub struct ChannelSpec {
    /// What is measured.
    pub channel: Box<dyn Channel>,
    /// How reliable it is.
    pub error: Box<dyn ErrorModel>,
}

impl ChannelSpec {
    /// A channel with its error model.
    pub fn new(channel: impl Channel + 'static, error: impl ErrorModel + 'static) -> Self {
        ChannelSpec {
            channel: Box::new(channel),
            error: Box::new(error),
        }
    }
}

/// Expected errors outside this range (channel unit, m or rad) are refused at load:
/// below 1 nm or 1 nrad no sensor of a cable robot resolves, above 1 km or 1000 rad
/// a measurement says nothing (assumed; docs/error-models.md, "Plausible errors").
pub const PLAUSIBLE_ERROR: [f64; 2] = [1e-9, 1e3];

impl ChannelSpec {
    /// A copy, made by a serialisation round trip of the channel and the error model
    /// (they are `typetag` boxes); `Err` (unplaced) when a user type's `Serialize`
    /// and `Deserialize` do not round-trip.
    pub fn try_clone(&self) -> Result<ChannelSpec, Error> {
        let fail = |what: &str, e: &dyn std::fmt::Display| {
            Error::unplaced(
                format!(
                    "cannot copy the {what} of channel `{}`: {e}",
                    self.channel.label()
                ),
                "make the type's `Serialize` and `Deserialize` round-trip (serde with typetag)",
            )
        };
        let c = toml::Value::try_from(self.channel.as_ref()).map_err(|e| fail("channel", &e))?;
        let e = toml::Value::try_from(self.error.as_ref()).map_err(|e| fail("error model", &e))?;
        Ok(ChannelSpec {
            channel: c.try_into().map_err(|e| fail("channel", &e))?,
            error: e.try_into().map_err(|e| fail("error model", &e))?,
        })
    }
}

impl Clone for ChannelSpec {
    /// See [`ChannelSpec::try_clone`].
    ///
    /// # Panics
    /// When a user channel's or error model's serde implementations do not
    /// round-trip (the built-in ones do).
    fn clone(&self) -> Self {
        self.try_clone().unwrap_or_else(|e| panic!("{e}"))
    }
}

/// Which part of a channel entry a check refused: what decides where a loader
/// places the error (the entry's `measure` or its `error`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecPart {
    /// The measured channel ([`Channel::check`], a channel listed twice).
    Measure,
    /// The error model ([`ErrorModel::validate`], its range over the cable's
    /// tensions, a model that needs a tension the channel lacks).
    ErrorModel,
}

/// The channels an estimator fuses, checked against a robot.
#[derive(Clone, Debug)]
pub struct ChannelSet {
    /// The channels, in residual order.
    pub specs: Vec<ChannelSpec>,
    /// Where they came from (file name or `"code"`).
    pub source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    #[serde(default)]
    robot: Option<Spanned<String>>,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    channel: Vec<RawSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    measure: Spanned<toml::Value>,
    error: Spanned<toml::Value>,
}

#[derive(serde::Serialize)]
struct ModelFileOut<'a> {
    robot: &'a str,
    #[serde(skip_serializing_if = "str::is_empty")]
    description: &'a str,
    channel: Vec<SpecOut<'a>>,
}

#[derive(serde::Serialize)]
struct SpecOut<'a> {
    measure: &'a dyn Channel,
    error: &'a dyn ErrorModel,
}

impl ChannelSet {
    /// `true` when a channel of the set reads the dataset column `column` (its
    /// measurement or its error model's auxiliary column): the columns beyond the
    /// [`Signal`]s that a dataset for this set may hold
    /// ([`Dataset::check_columns`](sheave_model::Dataset::check_columns)).
    pub fn reads_column(&self, column: &str) -> bool {
        self.specs.iter().any(|s| {
            s.channel.measurement_column() == column
                || s.channel.aux_column().as_deref() == Some(column)
        })
    }

    /// The set as the text of an error-model file (the format of `models/*.toml`, README "A short tour") for
    /// robot `robot`, serialised (never formatted by hand).
    pub fn to_toml(&self, robot: &str, description: &str) -> Result<String, Error> {
        let f = ModelFileOut {
            robot,
            description,
            channel: self
                .specs
                .iter()
                .map(|s| SpecOut {
                    measure: s.channel.as_ref(),
                    error: s.error.as_ref(),
                })
                .collect(),
        };
        toml::to_string(&f).map_err(|e| {
            Error::unplaced(
                format!("cannot serialise the error models: {e}"),
                "give every channel and error model a serde `Serialize` that TOML can hold",
            )
        })
    }

    /// Checks `specs` against `robot`: each channel and error model, and the error
    /// model over the cable's tension range (docs/error-models.md, "Plausible
    /// errors"). It does not require the channels to determine the pose (a program may
    /// fuse a partial set on purpose): call [`ChannelSet::check_observable`] for that,
    /// as [`ChannelSet::load`] does. An error is placed at the channel (`channel k`
    /// of the list, 1-based).
    pub fn new(specs: Vec<ChannelSpec>, robot: &Robot) -> Result<ChannelSet, Error> {
        let set = ChannelSet {
            specs,
            source: "code".into(),
        };
        for (k, s) in set.specs.iter().enumerate() {
            set.check_one(k, s, robot, true)
                .map_err(|b| b.1.at(Location::other(format!("channel {}", k + 1))))?;
        }
        if set.specs.is_empty() {
            return Err(Error::unplaced(
                "no channels",
                "give at least one channel to fuse",
            ));
        }
        Ok(set)
    }

    /// Checks the `k`-th spec; the error (unplaced) says which part of it failed.
    fn check_one(
        &self,
        k: usize,
        s: &ChannelSpec,
        robot: &Robot,
        floor_given: bool,
    ) -> Result<(), Box<(SpecPart, Error)>> {
        let measure = |e| Box::new((SpecPart::Measure, e));
        let model = |e| Box::new((SpecPart::ErrorModel, e));
        s.channel.check(robot).map_err(measure)?;
        s.error.validate().map_err(model)?;
        let label = s.channel.label();
        if self.specs[..k].iter().any(|o| o.channel.label() == label) {
            return Err(measure(Error::unplaced(
                format!("channel `{label}` is listed twice"),
                "list each channel once",
            )));
        }
        if s.error.needs_aux() && s.channel.aux_column().is_none() {
            return Err(model(Error::unplaced(
                format!("channel `{label}` has no tension signal, but its error model needs one"),
                "use a `constant` model",
            )));
        }
        check_range(s, robot, floor_given).map_err(model)
    }

    /// Checks that the channels determine all six pose coordinates: the rank of their
    /// Jacobian at the robot's home pose (rows and columns scaled to unit length) must
    /// be 6. An error names the least determined coordinate. Skipped when a channel
    /// cannot be evaluated at home (the estimator reports that per sample).
    pub fn check_observable(&self, robot: &Robot) -> Result<(), Error> {
        let mut cache = vec![None; robot.cable_count()];
        let x = robot.home().to_vector();
        let mut ctx = EvalContext::new(robot, &x, &mut cache);
        let mut rows = Vec::with_capacity(self.specs.len());
        for s in &self.specs {
            match s.channel.predict(&mut ctx) {
                Ok((_, row)) => rows.push(nalgebra::Vector6::from_row_slice(&row)),
                Err(_) => return Ok(()),
            }
        }
        let unit = |v: nalgebra::Vector6<f64>| {
            let n = v.norm();
            if n > 0.0 && n.is_finite() {
                v / n
            } else {
                v * 0.0
            }
        };
        let mut j = nalgebra::DMatrix::<f64>::zeros(rows.len(), 6);
        for (r, v) in rows.into_iter().enumerate() {
            j.set_row(r, &unit(v).transpose());
        }
        for c in 0..6 {
            let n = j.column(c).norm();
            if n > 0.0 {
                j.column_mut(c).scale_mut(1.0 / n);
            }
        }
        let h = j.transpose() * &j;
        let h = nalgebra::Matrix6::from_fn(|a, b| h[(a, b)]);
        let eig = h.symmetric_eigen();
        let max = eig.eigenvalues.max().max(0.0);
        let rank = eig.eigenvalues.iter().filter(|&&e| e > 1e-9 * max).count();
        if rank == 6 {
            return Ok(());
        }
        let (imin, _) = eig.eigenvalues.argmin();
        let v = eig.eigenvectors.column(imin);
        let weakest = (0..6).fold(0, |m, k| if v[k].abs() > v[m].abs() { k } else { m });
        Err(Error::unplaced(
            format!(
                "the {} channel{} determine{} only {rank} of the pose's 6 coordinates at the home pose (least determined: {}), so every solve would be rank-deficient",
                self.specs.len(),
                if self.specs.len() == 1 { "" } else { "s" },
                if self.specs.len() == 1 { "s" } else { "" },
                sheave_model::COORDINATE_NAMES[weakest]
            ),
            "add channels (cable lengths, swivel angles, AHRS angles) until the pose is determined (docs/error-models.md, \"Enough channels\")",
        ))
    }

    /// Reads an error-model file and checks it against `robot`, including that its
    /// channels determine the pose ([`ChannelSet::check_observable`]).
    pub fn load(path: impl AsRef<Path>, robot: &Robot) -> Result<ChannelSet, Error> {
        let (text, file) = read_file(
            path.as_ref(),
            "error-model file",
            "the shipped models are in models/",
        )?;
        ChannelSet::from_toml_str(&text, &file, robot)
    }

    /// Parses an error-model file; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str, robot: &Robot) -> Result<ChannelSet, Error> {
        let raw: ModelFile = toml::from_str(text).map_err(|e| {
            let mut d = toml_error(text, file, &e);
            d.hint = d.hint.replace("docs/robots.md", "docs/error-models.md");
            d
        })?;
        let at = |span: std::ops::Range<usize>, key: String, message: String, hint: &str| {
            let (line, column) = line_column(text, span.start);
            Error::new(
                sheave_model::Location::text(file, line, column, key),
                message,
                hint,
            )
        };
        if let Some(r) = &raw.robot
            && r.get_ref() != robot.name()
        {
            return Err(at(
                r.span(),
                "robot".into(),
                format!(
                    "the file is for robot `{}`, but the robot given is `{}`",
                    r.get_ref(),
                    robot.name()
                ),
                "pass the matching robot file, or change `robot`",
            ));
        }
        let mut set = ChannelSet {
            specs: Vec::new(),
            source: file.to_string(),
        };
        for (k, spec) in raw.channel.into_iter().enumerate() {
            let key = format!("channel[{}]", k + 1);
            let channel: Box<dyn Channel> = spec.measure.get_ref().clone().try_into().map_err(|e: toml::de::Error| {
                at(spec.measure.span(), format!("{key}.measure"), e.message().trim().to_string(), "use a known channel `type` (cable_length, swivel_angle, laser_length, ahrs_roll, ahrs_pitch, ahrs_yaw, or one your program registers) with its fields; docs/error-models.md lists them")
            })?;
            let error: Box<dyn ErrorModel> = spec.error.get_ref().clone().try_into().map_err(|e: toml::de::Error| {
                at(spec.error.span(), format!("{key}.error"), e.message().trim().to_string(), "use a known error-model `type` (constant, linear, inverse, polynomial, or one your program registers) with its fields; docs/error-models.md lists them")
            })?;
            let floor_given = spec.error.get_ref().get("floor").is_some();
            let s = ChannelSpec { channel, error };
            set.specs.push(s);
            let last = set.specs.len() - 1;
            if let Err(b) = set.check_one(last, &set.specs[last], robot, floor_given) {
                let (part, e) = *b;
                let span = match part {
                    SpecPart::Measure => spec.measure.span(),
                    SpecPart::ErrorModel => spec.error.span(),
                };
                let hint = if e.hint.is_empty() {
                    "correct this channel entry (docs/error-models.md)"
                } else {
                    &e.hint
                };
                return Err(at(span, key, e.message.clone(), hint));
            }
        }
        if set.specs.is_empty() {
            return Err(at(
                0..0,
                "channel".into(),
                "no channels".into(),
                "add [[channel]] entries (docs/error-models.md)",
            ));
        }
        set.check_observable(robot)
            .map_err(|e| e.at(Location::text(file, 1, 1, "channel")))?;
        Ok(set)
    }
}

/// The load-time sanity of one channel's error model over its cable's tension range
/// `[tension_min, tension_max]` of the robot file (docs/error-models.md):
/// - every expected error lies in [`PLAUSIBLE_ERROR`];
/// - a model whose own expression reaches zero inside the range must give its
///   `floor` explicitly (`floor_given`): otherwise the default floor of 1e-6 would
///   weigh those samples by 1e12.
fn check_range(s: &ChannelSpec, robot: &Robot, floor_given: bool) -> Result<(), Error> {
    let [min_e, max_e] = PLAUSIBLE_ERROR;
    let label = s.channel.label();
    let implausible = |e: f64, at: &str| {
        Error::unplaced(
            format!(
                "channel `{label}`: the error model gives e = {e:e}{at}, outside the plausible range {min_e:e} to {max_e:e} (m or rad)"
            ),
            "give the sensor's expected error in SI units",
        )
    };
    let eval = |e: crate::error_model::ErrorModelError| {
        Error::unplaced(
            e.to_string(),
            "correct this channel entry (docs/error-models.md)",
        )
    };
    if !s.error.needs_aux() {
        let e = s.error.expected_error(None).map_err(eval)?;
        if !(min_e..=max_e).contains(&e) {
            return Err(implausible(e, ""));
        }
        return Ok(());
    }
    let Some(cable) = s.channel.aux_column().and_then(|a| {
        robot
            .cables()
            .iter()
            .find(|c| Signal::Tension(c.index).column() == a)
    }) else {
        return Ok(());
    };
    let (lo, hi) = (cable.tension_min.max(0.0), cable.tension_max);
    if !(hi.is_finite() && hi > lo) {
        return Ok(());
    }
    // Where the tension is positive: the taut end, the middle, the slack end.
    let lo_pos = if lo > 0.0 { lo } else { 1e-3 * hi };
    for tau in [hi, 0.5 * (lo_pos + hi), lo_pos] {
        let e = s.error.expected_error(Some(tau)).map_err(eval)?;
        // Towards a slack cable e may grow without bound (the weight vanishes): only
        // the taut end bounds it from above.
        if e < min_e || (tau == hi && e > max_e) || e.is_nan() {
            return Err(implausible(e, &format!(" at tau = {tau} N")));
        }
    }
    if !floor_given && let Some(t0) = s.error.non_positive_in(lo, hi) {
        return Err(Error::unplaced(
            format!(
                "channel `{label}`: the error model reaches zero at tau = {t0:.4} N, inside cable {}'s tension range {lo} to {hi} N, where only the default floor of 1e-6 would be left (weights of 1e12)",
                cable.index
            ),
            "set `floor` to the smallest error the sensor has (e.g. its resolution), or fit a model that stays positive",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn irma() -> Robot {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/irma4u.toml"
        ))
        .unwrap()
    }

    #[test]
    fn a_channel_set_clones_by_round_trip() {
        let robot = irma();
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/irma4u-inverse.toml"
        );
        let set = ChannelSet::load(path, &robot).unwrap();
        let copy = set.clone();
        assert_eq!(copy.specs.len(), set.specs.len());
        assert_eq!(copy.source, set.source);
        assert_eq!(
            copy.to_toml("irma4u", "").unwrap(),
            set.to_toml("irma4u", "").unwrap()
        );
        for (a, b) in set.specs.iter().zip(&copy.specs) {
            assert_eq!(a.channel.label(), b.channel.label());
            for tau in [3.0, 60.0, 190.0] {
                assert_eq!(
                    a.error.expected_error(Some(tau)).unwrap(),
                    b.error.expected_error(Some(tau)).unwrap()
                );
            }
        }
    }
}
