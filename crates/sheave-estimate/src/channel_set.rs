//! Error-model files (`models/*.toml`): which channels to fuse and the error model of
//! each, checked against a robot.
//!
//! ```toml
//! robot = "irma4u"          # optional: the robot the file was made for
//! [[channel]]
//! measure = { type = "cable_length", cable = 1 }
//! error = { type = "linear", a = 9.213e-3, b = -3.8e-5, floor = 1e-3 }
//! ```

use crate::channel::Channel;
use crate::error_model::ErrorModel;
use serde::Deserialize;
use sheave_model::Robot;
use sheave_model::description::{DescriptionError, line_column, read_file, toml_error};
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

/// The channels an estimator fuses, checked against a robot.
#[derive(Debug)]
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
    /// The set as the text of an error-model file (the format of `models/*.toml`, README "A short tour") for
    /// robot `robot`, serialised (never formatted by hand).
    pub fn to_toml(&self, robot: &str, description: &str) -> Result<String, String> {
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
        toml::to_string(&f).map_err(|e| format!("cannot serialise the error models: {e}"))
    }

    /// Checks `specs` against `robot`.
    pub fn new(specs: Vec<ChannelSpec>, robot: &Robot) -> Result<ChannelSet, String> {
        let set = ChannelSet {
            specs,
            source: "code".into(),
        };
        for (k, s) in set.specs.iter().enumerate() {
            set.check_one(k, s, robot)?;
        }
        if set.specs.is_empty() {
            return Err("no channels: give at least one channel to fuse".into());
        }
        Ok(set)
    }

    fn check_one(&self, k: usize, s: &ChannelSpec, robot: &Robot) -> Result<(), String> {
        s.channel.check(robot)?;
        s.error.validate()?;
        let label = s.channel.label();
        if self.specs[..k].iter().any(|o| o.channel.label() == label) {
            return Err(format!(
                "channel `{label}` is listed twice; list each channel once"
            ));
        }
        if s.error.needs_aux() && s.channel.aux_column().is_none() {
            return Err(format!(
                "channel `{label}` has no tension signal, but its error model needs one; use a `constant` model"
            ));
        }
        Ok(())
    }

    /// Reads an error-model file and checks it against `robot`.
    pub fn load(path: impl AsRef<Path>, robot: &Robot) -> Result<ChannelSet, DescriptionError> {
        let (text, file) = read_file(
            path.as_ref(),
            "error-model file",
            "the shipped models are in models/",
        )?;
        ChannelSet::from_toml_str(&text, &file, robot)
    }

    /// Parses an error-model file; `file` names it in errors.
    pub fn from_toml_str(
        text: &str,
        file: &str,
        robot: &Robot,
    ) -> Result<ChannelSet, DescriptionError> {
        let raw: ModelFile = toml::from_str(text).map_err(|e| toml_error(text, file, &e))?;
        let at = |span: std::ops::Range<usize>, key: String, message: String, hint: &str| {
            let (line, column) = line_column(text, span.start);
            DescriptionError {
                file: file.to_string(),
                line,
                column,
                key,
                message,
                hint: hint.to_string(),
            }
        };
        if let Some(r) = &raw.robot
            && r.get_ref() != &robot.name
        {
            return Err(at(
                r.span(),
                "robot".into(),
                format!(
                    "the file is for robot `{}`, but the robot given is `{}`",
                    r.get_ref(),
                    robot.name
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
                at(spec.measure.span(), format!("{key}.measure"), e.message().trim().to_string(), "use a known channel `type` (cable_length, swivel_angle, laser_length, ahrs_roll, ahrs_pitch, ahrs_yaw, or one your program registers) with its fields")
            })?;
            let error: Box<dyn ErrorModel> = spec.error.get_ref().clone().try_into().map_err(|e: toml::de::Error| {
                at(spec.error.span(), format!("{key}.error"), e.message().trim().to_string(), "use a known error-model `type` (constant, linear, inverse, polynomial, or one your program registers) with its fields")
            })?;
            let s = ChannelSpec { channel, error };
            set.specs.push(s);
            let last = set.specs.len() - 1;
            if let Err(m) = set.check_one(last, &set.specs[last], robot) {
                let span = if m.contains("error model") || m.starts_with('`') {
                    spec.error.span()
                } else {
                    spec.measure.span()
                };
                return Err(at(span, key, m, "correct this channel entry"));
            }
        }
        if set.specs.is_empty() {
            return Err(at(
                0..0,
                "channel".into(),
                "no channels".into(),
                "add [[channel]] entries",
            ));
        }
        Ok(set)
    }
}
