//! Scoring a diagnosis against the truth of its case.

use super::CONFIDENT;
use super::cases::{Case, Expect};
use serde_json::Value;
use sheave_diagnose::result::{Diagnosis, FoundEffect};
use sheave_sim::Effect;
use std::fmt::Write as _;

/// A true effect as the diagnosis names it.
#[derive(Clone, Debug)]
pub(crate) struct TrueEffect {
    pub(crate) kind: String,
    pub(crate) cables: Vec<usize>,
    pub(crate) channel: Option<String>,
    /// The fitted parameter's key and its values (flattened).
    pub(crate) key: &'static str,
    pub(crate) values: Vec<f64>,
}

/// The parameter the diagnosis fits for an effect type.
pub(crate) fn main_key(kind: &str) -> &'static str {
    match kind {
        "transmission_ratio" | "pulley_radius" | "load_cell_gain" => "errors",
        "homing_offset" | "frame_anchor" | "platform_anchor" | "swivel_offset"
        | "load_cell_offset" => "offsets",
        "elasticity" => "stiffness",
        "creep" => "compliance",
        "ahrs_misalignment" => "rpy",
        "ahrs_bias" => "bias",
        "yaw_drift" => "rate",
        "latency" => "delay",
        _ => "",
    }
}

pub(crate) fn flatten(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(x) => out.push(x.as_f64().unwrap_or(f64::NAN)),
        Value::Array(a) => a.iter().for_each(|x| flatten(x, out)),
        _ => {}
    }
}

pub(crate) fn flat(v: Option<&Value>) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(v) = v {
        flatten(v, &mut out);
    }
    out
}

pub(crate) fn truth_of(e: &dyn Effect, n: usize) -> TrueEffect {
    let j = serde_json::to_value(e).unwrap_or(Value::Null);
    let kind = j["type"].as_str().unwrap_or("").to_string();
    let key = main_key(&kind);
    let values = flat(j.get(key));
    let per_cable = matches!(
        kind.as_str(),
        "transmission_ratio"
            | "homing_offset"
            | "frame_anchor"
            | "platform_anchor"
            | "pulley_radius"
            | "swivel_offset"
            | "load_cell_offset"
            | "load_cell_gain"
    );
    let cables = if per_cable && values.len() >= n {
        let w = values.len() / n;
        (0..n)
            .filter(|k| values[k * w..(k + 1) * w].iter().any(|x| *x != 0.0))
            .map(|k| k + 1)
            .collect()
    } else {
        Vec::new()
    };
    TrueEffect {
        kind,
        cables,
        channel: j["channel"].as_str().map(str::to_string),
        key,
        values,
    }
}

/// The score of one case.
#[derive(Clone, Debug)]
pub(crate) struct Scored {
    pub(crate) name: String,
    pub(crate) robot: &'static str,
    pub(crate) note: &'static str,
    pub(crate) truth: Vec<TrueEffect>,
    pub(crate) diagnosis: Diagnosis,
    pub(crate) effect_right: bool,
    pub(crate) parameter_right: Option<bool>,
    pub(crate) verdict_right: bool,
    /// Per true effect: the ambiguity set of the effect it was matched with.
    pub(crate) ambiguity: Vec<String>,
    /// Found effects outside the truth (and not ambiguous with it).
    pub(crate) wrong: Vec<String>,
    pub(crate) seconds: f64,
}

pub(crate) fn same(
    f_kind: &str,
    f_cables: &[usize],
    f_channel: Option<&str>,
    t: &TrueEffect,
) -> bool {
    f_kind == t.kind
        && f_cables == t.cables.as_slice()
        && (t.kind != "latency" || f_channel == t.channel.as_deref())
}

pub(crate) fn label(kind: &str, cables: &[usize], channel: Option<&str>) -> String {
    let mut s = kind.to_string();
    if let Some(c) = channel {
        let _ = write!(s, " {c}");
    }
    if !cables.is_empty() {
        let c: Vec<String> = cables.iter().map(|c| c.to_string()).collect();
        let _ = write!(s, " [{}]", c.join(","));
    }
    s
}

pub(crate) fn params_right(f: &FoundEffect, t: &TrueEffect) -> bool {
    let v = flat(f.parameters.get(t.key));
    let s = flat(f.uncertainty.get(t.key));
    if v.len() != t.values.len() || s.len() != t.values.len() {
        return false;
    }
    let scale = t.values.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    t.values.iter().enumerate().all(|(k, &x)| {
        x == 0.0 || {
            let d = (v[k] - x).abs();
            d <= 3.0 * s[k] && d <= 0.2 * scale
        }
    })
}

pub(crate) fn score(
    c: &Case,
    truth: Vec<TrueEffect>,
    d: Diagnosis,
    seconds: f64,
    robot: &'static str,
) -> Scored {
    let mut all_found = true;
    let mut all_params = true;
    let mut ambiguity = Vec::new();
    for t in &truth {
        if let Some(f) = d
            .effects
            .iter()
            .find(|f| same(&f.kind, &f.cables, f.channel.as_deref(), t))
        {
            all_params &= params_right(f, t);
            ambiguity.push(
                f.ambiguous_with
                    .iter()
                    .map(|a| label(&a.kind, &a.cables, a.channel.as_deref()))
                    .collect::<Vec<_>>()
                    .join("; "),
            );
        } else if let Some(f) = d.effects.iter().find(|f| {
            f.ambiguous_with
                .iter()
                .any(|a| same(&a.kind, &a.cables, a.channel.as_deref(), t))
        }) {
            all_params = false;
            ambiguity.push(format!(
                "in the set of {}",
                label(&f.kind, &f.cables, f.channel.as_deref())
            ));
        } else {
            all_found = false;
            all_params = false;
            ambiguity.push(String::new());
        }
    }
    let mut wrong = Vec::new();
    let mut wrong_confident = false;
    for f in &d.effects {
        let ok = truth.iter().any(|t| {
            same(&f.kind, &f.cables, f.channel.as_deref(), t)
                || f.ambiguous_with
                    .iter()
                    .any(|a| same(&a.kind, &a.cables, a.channel.as_deref(), t))
        });
        if !ok {
            wrong.push(format!(
                "{} (gain {:.0} %)",
                label(&f.kind, &f.cables, f.channel.as_deref()),
                100.0 * f.gain
            ));
            wrong_confident |= f.gain >= CONFIDENT;
        }
    }
    let v = d.verdict.name();
    let (effect_right, parameter_right, verdict_right) = match c.expect {
        Expect::None => (d.effects.is_empty(), None, v == "none"),
        Expect::Outside => (
            !wrong_confident,
            None,
            v == "unexplained" || (v == "partly_explained" && !wrong_confident),
        ),
        Expect::Effects => {
            let e = all_found && !wrong_confident;
            (
                e,
                Some(all_params),
                e && (v == "explained" || v == "partly_explained"),
            )
        }
    };
    Scored {
        name: c.name.to_string(),
        robot,
        note: c.note,
        truth,
        diagnosis: d,
        effect_right,
        parameter_right,
        verdict_right,
        ambiguity,
        wrong,
        seconds,
    }
}
