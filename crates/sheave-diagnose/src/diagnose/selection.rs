//! Screening: the linear fit of candidate effects on the training normal equations,
//! judged on the held-out ones, greedy selection with ambiguity sets, and the joint
//! nonlinear refit of the selected effects (`docs/diagnosis.md`).

use super::Options;
use crate::candidates::Candidate;
use crate::residuals::{LoggedChannel, Normal, Source, normal};
use crate::result::EffectRef;
use nalgebra::{DMatrix, DVector};
use sheave_estimate::EffectModel;
use sheave_estimate::effect_model::Block;

/// What the screening works on: the candidates, their parameter positions, the
/// training and held-out rows, the channels and their floors.
pub(super) struct Problem<'a> {
    /// The candidates.
    pub cands: &'a [Candidate],
    /// Position of each theta index among `cols` (`usize::MAX`: not a candidate's).
    pub pos: &'a [usize],
    /// The theta indices any candidate moves, sorted.
    pub cols: &'a [usize],
    /// Training rows.
    pub train: &'a Source,
    /// Held-out rows.
    pub hold: &'a Source,
    /// The logged channels.
    pub channels: &'a [LoggedChannel],
    /// Their noise floors.
    pub floors: &'a [f64],
}

/// A selected candidate: its index, its held-out gain (fraction of the excess
/// energy) and the effects it cannot be told apart from.
pub(super) type Selected = (usize, f64, Vec<EffectRef>);

/// One step of the linear screening.
pub(super) struct Fit {
    delta: DVector<f64>,
    gain_h: f64,
    /// The parameter change in theta (sparse over `cols` positions).
    dtheta: DVector<f64>,
}

pub(super) fn directions(cands: &[&Candidate], pos: &[usize]) -> DMatrix<f64> {
    let q: usize = cands.iter().map(|c| c.directions.len()).sum();
    let p = pos.iter().filter(|&&x| x != usize::MAX).count();
    let mut d = DMatrix::zeros(p, q);
    let mut j = 0;
    for c in cands {
        for dir in &c.directions {
            for &(i, w) in dir {
                d[(pos[i], j)] += w;
            }
            j += 1;
        }
    }
    d
}

fn solve_fit(d: &DMatrix<f64>, tr: &Normal, h: &Normal) -> Option<Fit> {
    let a = d.transpose() * &tr.g * d;
    let rhs = -(d.transpose() * &tr.b);
    let delta = a.clone().cholesky().map(|c| c.solve(&rhs)).or_else(|| {
        let scale = a.diagonal().max().max(1e-300);
        (a + DMatrix::identity(d.ncols(), d.ncols()) * (1e-9 * scale))
            .cholesky()
            .map(|c| c.solve(&rhs))
    })?;
    let dtheta = d * &delta;
    let gain_h = -(2.0 * dtheta.dot(&h.b) + (dtheta.transpose() * &h.g * &dtheta)[(0, 0)]);
    Some(Fit {
        delta,
        gain_h,
        dtheta,
    })
}

fn plausible(c: &Candidate, delta: &[f64], base: &[f64]) -> bool {
    delta
        .iter()
        .zip(base)
        .all(|(d, b)| (d + b).abs() <= c.bound && (d + b).is_finite())
        && !(c.block == Block::Compliance && delta.iter().zip(base).any(|(d, b)| d + b < 0.0))
        && !(c.block == Block::CreepCompliance && delta.iter().zip(base).any(|(d, b)| d + b < 0.0))
}

/// The current scalar values of a candidate's directions (their mean entry).
fn scalars(c: &Candidate, theta: &[f64]) -> Vec<f64> {
    c.directions
        .iter()
        .map(|d| {
            d.iter().map(|(i, w)| theta[*i] * w).sum::<f64>()
                / d.iter().map(|(_, w)| w * w).sum::<f64>()
        })
        .collect()
}

/// Selects up to `opts.max_effects` candidates greedily, refitting `model` (and the
/// normal equations `tr`, `ho`) after each; `e0` is the held-out excess energy of
/// the nominal model.
pub(super) fn screen(
    p: &Problem,
    opts: &Options,
    e0: f64,
    model: &mut EffectModel,
    tr: &mut Normal,
    ho: &mut Normal,
    progress: &dyn Fn(&str),
) -> Result<Vec<Selected>, sheave_model::Error> {
    let mut selected: Vec<Selected> = Vec::new();
    while selected.len() < opts.max_effects {
        let sel: Vec<&Candidate> = selected.iter().map(|s| &p.cands[s.0]).collect();
        let theta = model.theta();
        let base_fit = if sel.is_empty() {
            None
        } else {
            solve_fit(&directions(&sel, p.pos), tr, ho)
        };
        let base_gain = base_fit.as_ref().map_or(0.0, |f| f.gain_h);
        let mut scored: Vec<(usize, Fit)> = Vec::new();
        for (k, c) in p.cands.iter().enumerate() {
            if selected.iter().any(|s| s.0 == k) {
                continue;
            }
            let mut all = sel.clone();
            all.push(c);
            let Some(f) = solve_fit(&directions(&all, p.pos), tr, ho) else {
                continue;
            };
            let q0 = f.delta.len() - c.directions.len();
            let dc: Vec<f64> = f.delta.iter().skip(q0).copied().collect();
            if !plausible(c, &dc, &scalars(c, &theta)) {
                continue;
            }
            scored.push((
                k,
                Fit {
                    gain_h: f.gain_h - base_gain,
                    ..f
                },
            ));
        }
        scored.sort_by(|a, b| b.1.gain_h.total_cmp(&a.1.gain_h));
        let Some((best, bf)) = scored.first() else {
            break;
        };
        let q = p.cands[*best].directions.len() as f64;
        // The gain is judged against the excess that remains (a second, smaller
        // effect after a dominant one), never below the chi-square margin.
        let remaining = ho.excess_energy().max(0.0);
        if bf.gain_h < (opts.min_gain * remaining).max(opts.min_gain_per_parameter * q) {
            break;
        }
        // Ambiguity: others with a near gain whose residual pattern is close.
        let pattern = |f: &Fit| f.dtheta.clone();
        let pb = pattern(bf);
        let norm_b = (pb.transpose() * &tr.g * &pb)[(0, 0)].max(1e-300);
        let mut amb = Vec::new();
        for (k, f) in scored.iter().skip(1) {
            if f.gain_h < (1.0 - opts.ambiguity) * bf.gain_h {
                break;
            }
            let dv = pattern(f) - &pb;
            let dist = (dv.transpose() * &tr.g * &dv)[(0, 0)];
            if dist <= opts.ambiguity * opts.ambiguity * norm_b {
                amb.push(p.cands[*k].effect.clone());
            }
        }
        selected.push((*best, bf.gain_h / e0.max(1e-300), amb));
        // Joint nonlinear refit of every selected effect (Gauss-Newton on theta).
        progress(&format!("refitting {}", p.cands[*best].label));
        let sel: Vec<&Candidate> = selected.iter().map(|s| &p.cands[s.0]).collect();
        let d = directions(&sel, p.pos);
        for _ in 0..opts.refit_iterations {
            let Some(f) = solve_fit(&d, tr, ho) else {
                break;
            };
            let mut theta = model.theta();
            for (k, &c) in p.cols.iter().enumerate() {
                theta[c] += f.dtheta[k];
            }
            let Ok(next) = model.with_theta(&theta) else {
                break;
            };
            *model = next;
            *tr = normal(model, p.train, p.channels, p.floors, p.cols)?;
            let step = f.delta.amax();
            if step == 0.0 {
                break;
            }
            let small = f
                .delta
                .iter()
                .zip(
                    sel.iter()
                        .flat_map(|c| std::iter::repeat_n(c.bound, c.directions.len())),
                )
                .all(|(d, b)| d.abs() <= 1e-6 * b);
            if small {
                break;
            }
        }
        *ho = normal(model, p.hold, p.channels, p.floors, p.cols)?;
    }
    Ok(selected)
}
