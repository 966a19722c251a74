//! Per-sample inputs of the effect model from a dataset: latency-shifted signals,
//! true tensions, creep states (`docs/effects.md`, "Timing", "Creep", "Slack and
//! missing tensions").

use super::EffectModel;
use super::params::LATENCY_GROUPS;
use super::predict::{CableRow, RowEffects};
use sheave_effects::ChannelGroup;
use sheave_model::wrap_angle;
use sheave_model::{Dataset, Error, Signal};

/// A column resampled at `t + delay` within each segment.
#[derive(Clone, Debug, PartialEq)]
struct Shifted {
    column: usize,
    values: Vec<f64>,
    /// `d value / d delay` (the signal's slope).
    slopes: Vec<f64>,
    group: usize,
}

/// The effect model's per-sample inputs for one dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    n: usize,
    rows: Vec<CableRow>,
    times: Vec<f64>,
    shifted: Vec<Shifted>,
    /// Samples at which some cable's tension was missing, non-finite or not positive
    /// while a tension-driven effect is on.
    pub unusable_tension_samples: usize,
}

fn is_angle(name: &str) -> bool {
    matches!(
        Signal::parse(name),
        Some(Signal::Swivel(_) | Signal::Roll | Signal::Pitch | Signal::Yaw | Signal::Truth(3..))
    )
}

fn group_columns(data: &Dataset, g: ChannelGroup) -> Vec<usize> {
    data.columns()
        .iter()
        .enumerate()
        .filter(|(_, c)| Signal::parse(c).and_then(|s| s.group()) == Some(g))
        .map(|(k, _)| k)
        .collect()
}

/// Runs of rows whose time stamps do not decrease: one continuous recording each
/// (segment ids split a path, not the clock, so a latency shift crosses them).
pub fn time_runs(data: &Dataset) -> Vec<std::ops::Range<usize>> {
    let n = data.len();
    let Some(tc) = data.signal(Signal::Time) else {
        return std::iter::once(0..n).filter(|r| !r.is_empty()).collect();
    };
    let mut out = Vec::new();
    let mut start = 0;
    for r in 1..n {
        if data.value(r, tc) < data.value(r - 1, tc) {
            out.push(start..r);
            start = r;
        }
    }
    if n > 0 {
        out.push(start..n);
    }
    out
}

/// Resamples column `col` at `t + delay` (the value the sensor reports `delay` later,
/// i.e. what was true at `t`), linearly between the finite samples of the row's
/// continuous recording ([`time_runs`]), holding the end values outside them (slope 0
/// there). Angles interpolate along the short arc. At a sample time the slope is the
/// central difference of its neighbours (with `delay = 0`: the column's time
/// derivative, free of the sample's own noise).
pub fn shift_column(data: &Dataset, col: usize, delay: f64, angle: bool) -> (Vec<f64>, Vec<f64>) {
    let t_col = data.signal(Signal::Time);
    let n = data.len();
    let mut values = vec![f64::NAN; n];
    let mut slopes = vec![0.0; n];
    for seg in time_runs(data) {
        let pts: Vec<(f64, f64)> = seg
            .clone()
            .filter_map(|r| {
                let v = data.value(r, col);
                let t = t_col.map_or(r as f64, |c| data.value(r, c));
                (v.is_finite() && t.is_finite()).then_some((t, v))
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        let mut j = 0;
        for r in seg {
            let t = t_col.map_or(r as f64, |c| data.value(r, c)) + delay;
            while j + 1 < pts.len() && pts[j + 1].0 <= t {
                j += 1;
            }
            let on_sample = (t - pts[j].0).abs() <= 1e-12 * (1.0 + t.abs());
            let (v, s) = if on_sample && j > 0 && j + 1 < pts.len() {
                // On a sample: the central slope, which is uncorrelated with that
                // sample's own noise (a one-sided slope shares it with the residual
                // and would let a latency "fit" the noise).
                let (t0, v0) = pts[j - 1];
                let (t1, v1) = pts[j + 1];
                let dv = if angle { wrap_angle(v1 - v0) } else { v1 - v0 };
                (pts[j].1, if t1 > t0 { dv / (t1 - t0) } else { 0.0 })
            } else if t <= pts[0].0 || pts.len() == 1 {
                (pts[0].1, 0.0)
            } else if j + 1 >= pts.len() {
                (pts[pts.len() - 1].1, 0.0)
            } else {
                let (t0, v0) = pts[j];
                let (t1, v1) = pts[j + 1];
                let dv = if angle { wrap_angle(v1 - v0) } else { v1 - v0 };
                let dt = t1 - t0;
                if dt > 0.0 {
                    let s = dv / dt;
                    (v0 + s * (t - t0), s)
                } else {
                    (v1, 0.0)
                }
            };
            values[r] = if angle { wrap_angle(v) } else { v };
            slopes[r] = s;
        }
    }
    (values, slopes)
}

impl EffectModel {
    /// The per-sample inputs for `data`. A tension column that a tension-driven effect
    /// needs must exist (a missing one is an error naming it); a missing, non-finite
    /// or non-positive cell makes that sample's corrections for that cable follow the
    /// slack rule of `docs/effects.md` and is counted.
    pub fn prepare(&self, data: &Dataset) -> Result<Prepared, Error> {
        let n = self.robot.cable_count();
        let p = &self.params;
        let mut shifted = Vec::new();
        for (g, group) in LATENCY_GROUPS.iter().enumerate() {
            let d = p.latency[g];
            if d == 0.0 {
                continue;
            }
            for col in group_columns(data, *group) {
                let (values, slopes) = shift_column(data, col, d, is_angle(&data.columns()[col]));
                shifted.push(Shifted {
                    column: col,
                    values,
                    slopes,
                    group: g,
                });
            }
        }
        // Tensions are read whenever logged (their parameter derivatives are needed at
        // zero too, where a fit starts); a missing column is an error only when an
        // effect that is on needs it.
        let uses = self.uses_tensions();
        let mut tau_cols = vec![None; n];
        for (k, c) in self.robot.cables().iter().enumerate() {
            let name = Signal::Tension(c.index).column();
            tau_cols[k] = data.column(&name);
            if uses && tau_cols[k].is_none() {
                return Err(data.missing_column(
                    &name,
                    "the effect model (elasticity, sag or creep is driven by the logged tensions)",
                ));
            }
        }
        // The tension columns' slopes, for the tension-latency derivative at any delay.
        let tau_slopes: Vec<Option<Vec<f64>>> = tau_cols
            .iter()
            .map(|c| c.map(|col| shift_column(data, col, 0.0, false).1))
            .collect();
        let t_col = data.signal(Signal::Time);
        let times: Vec<f64> = (0..data.len())
            .map(|r| t_col.map_or(0.0, |c| data.value(r, c)))
            .collect();
        let mut rows = vec![CableRow::default(); data.len() * n];
        let mut unusable = 0;
        // Creep state per cable: raw strain and its derivatives, reference at homing.
        let steady = self.fixed.creep_steady;
        let tau_h: Vec<f64> = self.homing.tensions.iter().map(|t| t.max(0.0)).collect();
        let start = |k: usize| -> (f64, [f64; 5]) {
            if steady {
                (
                    p.creep_compliance[k] * tau_h[k],
                    [tau_h[k], 0.0, 0.0, 0.0, 0.0],
                )
            } else {
                (0.0, [0.0; 5])
            }
        };
        let mut state: Vec<(f64, [f64; 5])> = (0..n).map(start).collect();
        let reference: Vec<(f64, [f64; 5])> = (0..n).map(start).collect();
        let mut t_prev = 0.0;
        for r in 0..data.len() {
            let t = times[r];
            let mut dt = t - t_prev;
            if r > 0 && dt < 0.0 {
                // A new run in the same file: the machine was homed again.
                state = (0..n).map(start).collect();
                dt = t.max(0.0);
            }
            let dt = dt.max(0.0);
            t_prev = t;
            let mut any_bad = false;
            for k in 0..n {
                let cr = &mut rows[r * n + k];
                if let Some(col) = tau_cols[k] {
                    let sh = shifted.iter().find(|s| s.column == col);
                    let (m, slope) = match sh {
                        Some(s) => (s.values[r], s.slopes[r]),
                        None => (
                            data.value(r, col),
                            tau_slopes[k].as_ref().map_or(0.0, |v| v[r]),
                        ),
                    };
                    let g1 = 1.0 + p.load_cell_gain[k];
                    let tau = (m - p.load_cell_offset[k]) / g1;
                    if m.is_finite() && tau > 0.0 {
                        cr.tension = tau;
                        cr.usable = true;
                        cr.d_tension = [-1.0 / g1, -tau / g1, slope / g1];
                    } else {
                        any_bad = true;
                    }
                }
                // Kelvin-Voigt: over (t_prev, t] the tension of this sample is held
                // (zero-order hold of the newer sample; assumed).
                // Run for every cable with a tension: the creep strain is linear in J,
                // so its J-derivative (the filtered tension history) is needed at J = 0.
                let jk = p.creep_compliance[k];
                if tau_cols[k].is_some() {
                    let tk = p.creep_time[k];
                    let a = (-dt / tk).exp();
                    let (c, d) = state[k];
                    let tau = cr.tension;
                    let target = jk * tau;
                    let mut nd = [0.0; 5];
                    nd[0] = tau * (1.0 - a) + a * d[0];
                    nd[1] = a * d[1] + (c - target) * a * dt / (tk * tk);
                    for j in 0..3 {
                        nd[2 + j] = jk * (1.0 - a) * cr.d_tension[j] + a * d[2 + j];
                    }
                    let nc = target + (c - target) * a;
                    state[k] = (nc, nd);
                    cr.creep = nc - reference[k].0;
                    let mut dc = [0.0; 5];
                    for j in 0..5 {
                        dc[j] = nd[j] - reference[k].1[j];
                    }
                    cr.d_creep = dc;
                }
            }
            if uses && any_bad {
                unusable += 1;
            }
        }
        Ok(Prepared {
            n,
            rows,
            times,
            shifted,
            unusable_tension_samples: unusable,
        })
    }
}

impl Prepared {
    /// Fills `out` with sample `row`'s inputs (allocation-free).
    #[inline]
    pub fn fill(&self, row: usize, out: &mut RowEffects) {
        out.t = self.times[row];
        out.cables
            .copy_from_slice(&self.rows[row * self.n..(row + 1) * self.n]);
    }

    /// The sample's inputs as a new value.
    pub fn row(&self, row: usize) -> RowEffects {
        let mut r = RowEffects::new(self.n);
        self.fill(row, &mut r);
        r
    }

    /// Value of dataset column `col` at `row` as the effect model sees it: resampled
    /// when its group has a latency, else the logged cell.
    #[inline]
    pub fn value(&self, data: &Dataset, row: usize, col: usize) -> f64 {
        match self.shifted.iter().find(|s| s.column == col) {
            Some(s) => s.values[row],
            None => data.value(row, col),
        }
    }

    /// As [`Prepared::value`], with `d value / d delay` and the latency block entry
    /// (index into [`LATENCY_GROUPS`]) it belongs to, when the column is shifted.
    pub fn value_and_slope(
        &self,
        data: &Dataset,
        row: usize,
        col: usize,
    ) -> (f64, Option<(usize, f64)>) {
        match self.shifted.iter().find(|s| s.column == col) {
            Some(s) => (s.values[row], Some((s.group, s.slopes[row]))),
            None => (data.value(row, col), None),
        }
    }
}
