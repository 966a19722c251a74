//! The found effects: the covariance of the selected scalars from the final training
//! normal equations, and each effect's parameters and standard deviations in the
//! effects file's keys (`docs/diagnosis.md`).

use super::selection::{Problem, Selected, directions};
use crate::candidates::Candidate;
use crate::residuals::Normal;
use crate::result::FoundEffect;
use sheave_estimate::EffectModel;
use sheave_estimate::effect_model::{Block, EffectParams, Layout};
use std::collections::BTreeMap;

/// The selected effects of `model` with their uncertainties (from the training
/// normal equations `tr`), `n` the cable count.
pub(super) fn found_effects(
    p: &Problem,
    selected: &[Selected],
    model: &EffectModel,
    tr: &Normal,
    n: usize,
) -> Vec<FoundEffect> {
    let theta = model.theta();
    let mut std = vec![0.0; model.layout().len()];
    if !selected.is_empty() {
        let sel: Vec<&Candidate> = selected.iter().map(|s| &p.cands[s.0]).collect();
        let d = directions(&sel, p.pos);
        let a = d.transpose() * &tr.g * &d;
        let q = d.ncols();
        let dof = tr.n.saturating_sub(q).max(1) as f64;
        let sigma2 = (tr.s / dof).max(1.0);
        if let Some(inv) = a.clone().try_inverse() {
            let cov = &d * inv * d.transpose() * sigma2;
            for (k, &c) in p.cols.iter().enumerate() {
                std[c] = cov[(k, k)].max(0.0).sqrt();
            }
        }
    }
    selected
        .iter()
        .map(|(k, gain, amb)| {
            let c = &p.cands[*k];
            let (parameters, uncertainty) = effect_json(c, n, &theta, &std, model.fixed());
            FoundEffect {
                kind: c.effect.kind.clone(),
                cables: c.effect.cables.clone(),
                channel: c.effect.channel.clone(),
                parameters,
                uncertainty,
                gain: gain.clamp(0.0, 1.0),
                ambiguous_with: amb.clone(),
            }
        })
        .collect()
}

/// The effects file's parameters of candidate `c` at `theta` and their standard
/// deviations `std` (same layout), as JSON maps with the file's keys.
fn effect_json(
    c: &Candidate,
    n: usize,
    theta: &[f64],
    std: &[f64],
    fixed: &sheave_estimate::effect_model::FixedSettings,
) -> (
    BTreeMap<String, serde_json::Value>,
    BTreeMap<String, serde_json::Value>,
) {
    let lay = Layout::new(n);
    let idx = c.indices();
    let only = |v: &[f64]| {
        let mut t = EffectParams::zero(n).to_vec();
        for &i in &idx {
            t[i] = v[i];
        }
        let mut p = EffectParams::zero(n);
        p.set_vec(&t);
        p
    };
    let to_map = |p: &EffectParams| -> BTreeMap<String, serde_json::Value> {
        let fx = sheave_estimate::effect_model::FixedSettings {
            creep_steady: fixed.creep_steady,
            ..Default::default()
        };
        let effects = p.to_effects(&fx);
        let e = effects
            .into_iter()
            .find(|e| e.typetag_name() == c.effect.kind);
        let mut m = BTreeMap::new();
        if let Some(e) = e
            && let Ok(serde_json::Value::Object(o)) = serde_json::to_value(&e)
        {
            for (k, v) in o {
                if k != "type" {
                    m.insert(k, v);
                }
            }
        }
        m
    };
    let params = to_map(&only(theta));
    let mut unc = BTreeMap::new();
    if c.block == Block::Compliance {
        let cc = theta[idx[0]];
        let s = std[idx[0]];
        unc.insert(
            "stiffness".into(),
            serde_json::json!(vec![if cc > 0.0 { s / (cc * cc) } else { f64::MAX }; n]),
        );
    } else {
        let mut t = vec![0.0; lay.len()];
        for &i in &idx {
            t[i] = std[i].max(1e-300);
        }
        let mut u = to_map(&only(&t));
        u.remove("in_drive");
        u.remove("start");
        u.remove("random_walk");
        u.remove("channel");
        if c.block == Block::CreepCompliance {
            u.remove("retardation_time");
        }
        unc = u;
    }
    (params, unc)
}
