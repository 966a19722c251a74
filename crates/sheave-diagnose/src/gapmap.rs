//! The gap map: excess over the floor by channel against the drivers (tension band,
//! workspace cell, speed, payload, time, segment), and the static-equilibrium
//! residual with the measured tensions (`docs/diagnosis.md`, "Gap map").

use crate::residuals::{LoggedChannel, Source};
use crate::result::{ChannelGap, DriverMap};
use nalgebra::Vector3;
use sheave_model::{PoseFrame, PoseVector, Robot, Signal};
use std::collections::BTreeMap;

/// Bins of the continuous drivers (quantiles).
const BINS: usize = 5;

/// A driver's value for one channel at one used row.
pub struct Drivers {
    /// Driver names with units.
    pub names: Vec<String>,
    /// `values[d][i * m + c]`: driver `d` at used row `i` for channel `c`.
    pub values: Vec<Vec<f64>>,
}

/// The driver values of every used row (and channel: the tension driver is the
/// channel's own cable tension, or the mean tension for platform channels).
pub fn drivers(src: &Source, channels: &[LoggedChannel]) -> Drivers {
    let d = &src.data;
    let m = channels.len();
    let n = src.rows.len();
    let mut names = Vec::new();
    let mut values = Vec::new();
    let tau_cols: Vec<Option<usize>> = (1..=64).map(|i| d.signal(Signal::Tension(i))).collect();
    if tau_cols.iter().any(|c| c.is_some()) {
        let mut v = vec![f64::NAN; n * m];
        for (i, &r) in src.rows.iter().enumerate() {
            let taus: Vec<f64> = tau_cols
                .iter()
                .flatten()
                .map(|&c| d.value(r, c))
                .filter(|x| x.is_finite())
                .collect();
            let mean = if taus.is_empty() {
                f64::NAN
            } else {
                taus.iter().sum::<f64>() / taus.len() as f64
            };
            for (c, ch) in channels.iter().enumerate() {
                v[i * m + c] = match ch
                    .cable
                    .and_then(|k| tau_cols.get(k - 1).copied().flatten())
                {
                    Some(col) => d.value(r, col),
                    None => mean,
                };
            }
        }
        names.push("tension (N)".to_string());
        values.push(v);
    }
    let per_row = |f: &dyn Fn(usize) -> f64| -> Vec<f64> {
        let mut v = Vec::with_capacity(n * m);
        for &r in &src.rows {
            let x = f(r);
            v.extend(std::iter::repeat_n(x, m));
        }
        v
    };
    for (k, axis) in ["x (m)", "y (m)", "z (m)"].iter().enumerate() {
        names.push(axis.to_string());
        values.push(per_row(&|r| d.value(r, src.gt[k])));
    }
    names.push("speed (m/s)".into());
    values.push(per_row(&|r| {
        (0..3)
            .map(|k| src.gt_slopes[k][r].powi(2))
            .sum::<f64>()
            .sqrt()
    }));
    if let Some(c) = d.signal(Signal::Payload) {
        names.push("payload (kg)".into());
        values.push(per_row(&|r| d.value(r, c)));
    }
    if let Some(c) = d.signal(Signal::Time) {
        names.push("time (s)".into());
        values.push(per_row(&|r| d.value(r, c)));
    }
    if let Some(c) = d.signal(Signal::Segment) {
        names.push(Signal::Segment.column());
        values.push(per_row(&|r| d.value(r, c)));
    }
    Drivers { names, values }
}

/// `sqrt(max(mean(r^2) - floor^2, 0))` of the finite entries.
pub fn excess(r: impl Iterator<Item = f64>, floor: f64) -> (f64, f64, usize) {
    let (mut s, mut n) = (0.0, 0usize);
    for x in r.filter(|x| x.is_finite()) {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        return (0.0, 0.0, 0);
    }
    let ms = s / n as f64;
    (ms.sqrt(), (ms - floor * floor).max(0.0).sqrt(), n)
}

/// Per channel gap figures.
pub fn channel_gaps(
    channels: &[LoggedChannel],
    resid: &[f64],
    floors: &[f64],
) -> BTreeMap<String, ChannelGap> {
    let m = channels.len();
    channels
        .iter()
        .enumerate()
        .map(|(c, ch)| {
            let (rms, ex, _) = excess(resid.iter().skip(c).step_by(m).copied(), floors[c]);
            (
                ch.name.clone(),
                ChannelGap {
                    rms,
                    floor: floors[c],
                    excess: ex,
                },
            )
        })
        .collect()
}

fn bin_edges(v: &[f64]) -> Vec<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    s.dedup();
    if s.is_empty() {
        return Vec::new();
    }
    if s.len() <= 8 {
        // Few distinct values (payload, segment ids of a short log): one bin each.
        return s;
    }
    (0..=BINS).map(|k| s[((s.len() - 1) * k) / BINS]).collect()
}

/// The maps by driver, and per channel the driver that explains most of its
/// residual's variance (for the report and the "unexplained" entries).
pub fn maps(
    drv: &Drivers,
    channels: &[LoggedChannel],
    resid: &[f64],
    floors: &[f64],
    pose_err: Option<&[f64]>,
) -> (Vec<DriverMap>, Vec<Option<(usize, f64)>>) {
    let m = channels.len();
    let mut out = Vec::new();
    let mut best: Vec<Option<(usize, f64)>> = vec![None; m];
    for (d, name) in drv.names.iter().enumerate() {
        let vals = &drv.values[d];
        // Edges from the first channel's values (every channel shares them except
        // the tension driver, whose per-cable values are binned on the pooled edges).
        let edges = bin_edges(vals);
        if edges.len() < 2 {
            continue;
        }
        let discrete = edges.len() <= 8
            && !name.starts_with("tension")
            && name != "x (m)"
            && name != "y (m)"
            && name != "z (m)";
        let nb = if discrete {
            edges.len()
        } else {
            edges.len() - 1
        };
        let bin_of = |x: f64| -> Option<usize> {
            if !x.is_finite() {
                return None;
            }
            if discrete {
                return edges.iter().position(|e| *e == x);
            }
            let k = edges.partition_point(|e| *e <= x);
            Some(k.saturating_sub(1).min(nb - 1))
        };
        let labels: Vec<String> = (0..nb)
            .map(|k| {
                if discrete {
                    format!("{}", edges[k])
                } else {
                    format!("{:.3}..{:.3}", edges[k], edges[k + 1])
                }
            })
            .collect();
        let mut counts = vec![0usize; nb];
        let mut ex_map = BTreeMap::new();
        for (c, ch) in channels.iter().enumerate() {
            let mut s = vec![0.0; nb];
            let mut sum = vec![0.0; nb];
            let mut cnt = vec![0usize; nb];
            let rows = resid.len() / m;
            for i in 0..rows {
                let r = resid[i * m + c];
                if !r.is_finite() {
                    continue;
                }
                if let Some(b) = bin_of(vals[i * m + c]) {
                    s[b] += r * r;
                    sum[b] += r;
                    cnt[b] += 1;
                }
            }
            let ex: Vec<f64> = (0..nb)
                .map(|b| {
                    if cnt[b] == 0 {
                        0.0
                    } else {
                        (s[b] / cnt[b] as f64 - floors[c] * floors[c])
                            .max(0.0)
                            .sqrt()
                    }
                })
                .collect();
            // Variance of the bin means: how much of the residual follows this driver.
            let total: usize = cnt.iter().sum();
            if total > 0 {
                let mean = sum.iter().sum::<f64>() / total as f64;
                let between: f64 = (0..nb)
                    .filter(|&b| cnt[b] > 0)
                    .map(|b| cnt[b] as f64 * (sum[b] / cnt[b] as f64 - mean).powi(2))
                    .sum::<f64>()
                    / total as f64;
                let var = s.iter().sum::<f64>() / total as f64 - mean * mean;
                let share = if var > 0.0 { between / var } else { 0.0 };
                if best[c].is_none_or(|(_, v)| share > v) {
                    best[c] = Some((d, share));
                }
            }
            if c == 0 {
                counts = cnt;
            }
            ex_map.insert(ch.name.clone(), ex);
        }
        // The plain estimator's position error by the same bins, the row's driver being
        // the mean over its channels (the mean tension for the tension driver).
        let pose_error = pose_err.map(|pe| {
            let mut s = vec![0.0; nb];
            let mut k = vec![0usize; nb];
            for (i, e) in pe.iter().enumerate() {
                let vals_i: Vec<f64> = (0..m)
                    .map(|c| vals[i * m + c])
                    .filter(|v| v.is_finite())
                    .collect();
                if vals_i.is_empty() || !e.is_finite() {
                    continue;
                }
                let x = vals_i.iter().sum::<f64>() / vals_i.len() as f64;
                let b = if discrete {
                    edges.iter().position(|v| *v == x)
                } else {
                    Some(
                        edges
                            .partition_point(|v| *v <= x)
                            .saturating_sub(1)
                            .min(nb - 1),
                    )
                };
                if let Some(b) = b {
                    s[b] += e;
                    k[b] += 1;
                }
            }
            (0..nb)
                .map(|b| if k[b] > 0 { s[b] / k[b] as f64 } else { 0.0 })
                .collect()
        });
        out.push(DriverMap {
            driver: name.clone(),
            bins: labels,
            excess: ex_map,
            counts,
            pose_error,
        });
    }
    (out, best)
}

/// RMS net force (N) and moment (N m) on the platform at the ground-truth pose with
/// the measured tensions and the platform's weight (payload column added), or `None`
/// without every `tau_*` column.
pub fn wrench_residual(robot: &Robot, src: &Source) -> Option<[f64; 2]> {
    let d = &src.data;
    let cols: Option<Vec<usize>> = robot
        .cables()
        .iter()
        .map(|c| d.signal(Signal::Tension(c.index)))
        .collect();
    let cols = cols?;
    let pay = d.signal(Signal::Payload);
    let (mut sf, mut sm, mut n) = (0.0, 0.0, 0usize);
    for &r in &src.rows {
        let x = PoseVector::from_fn(|k, _| d.value(r, src.gt[k]));
        let frame = PoseFrame::new(&x);
        let mass = robot.platform().mass + pay.map_or(0.0, |c| d.value(r, c)).max(0.0);
        let mut f = Vector3::new(0.0, 0.0, -9.80665 * mass);
        let mut mo = (frame.rotation * robot.platform().center_of_gravity).cross(&f);
        let mut ok = true;
        for (c, &col) in robot.cables().iter().zip(&cols) {
            let tau = d.value(r, col);
            let Ok((st, off)) = c.evaluate(&frame) else {
                ok = false;
                break;
            };
            if !tau.is_finite() {
                ok = false;
                break;
            }
            let fc = -st.direction * tau;
            f += fc;
            mo += off.cross(&fc);
        }
        if ok {
            sf += f.norm_squared();
            sm += mo.norm_squared();
            n += 1;
        }
    }
    (n > 0).then(|| [(sf / n as f64).sqrt(), (sm / n as f64).sqrt()])
}
