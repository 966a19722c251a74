//! Solving and timing: one outcome per solve, the figures of a solver over the
//! samples, the interleaved timing loop, and the untimed `--count` workloads.

use super::BATCH;
use super::problem::{Cache, Problem, Sample};
use sheave_estimate::channel::EvalContext;
use sheave_estimate::{Estimator, Workspace};
use sheave_model::{Pose, PoseVector};
use std::hint::black_box;
use std::time::Instant;

/// What one solve ended with.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// Final pose.
    pub pose: PoseVector,
    /// Steps (sheave) or Jacobian evaluations (peer).
    pub iterations: u32,
    /// Residual evaluations.
    pub evaluations: u32,
    /// The solver reported success.
    pub converged: bool,
    /// Why it stopped.
    pub status: &'static str,
}

/// One sheave solve of sample `i`.
#[inline]
pub fn sheave_solve(est: &Estimator, ws: &mut Workspace, s: &Sample) -> Outcome {
    let r = est.solve_in(ws, black_box(&s.start));
    Outcome {
        pose: r.pose,
        iterations: r.iterations,
        evaluations: r.evaluations,
        converged: r.status.converged(),
        status: r.status.name(),
    }
}

/// Figures of one solver over the samples.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    /// Label.
    pub label: String,
    /// Median, 10th and 90th percentile per-solve time (ns).
    pub median_ns: f64,
    /// See `median_ns`.
    pub p10_ns: f64,
    /// See `median_ns`.
    pub p90_ns: f64,
    /// Mean steps (sheave) or Jacobian evaluations (peer).
    pub iter_mean: f64,
    /// Mean residual evaluations.
    pub evals_mean: f64,
    /// Residual evaluations of each sample's solve, in sample order (empty for the
    /// evaluation runners: one each).
    pub evaluations: Vec<u32>,
    /// Median over the timed solves of each solve's time divided by its residual
    /// evaluations (ns): the time per evaluation of a typical solve. Not the median
    /// solve over the mean evaluations, which mixes a 3-evaluation median with a
    /// mean below 3 (docs/estimation.md, "Performance").
    pub per_eval_ns: f64,
    /// Fraction reported converged.
    pub converged: f64,
    /// Position error against the truth (m): mean, max.
    pub pos_err: (f64, f64),
    /// Orientation error against the truth (rad): mean, max.
    pub ori_err: (f64, f64),
    /// Position distance to the least-squares optimum (m): mean, max.
    pub opt_pos: (f64, f64),
    /// Orientation distance to the optimum (rad): mean, max.
    pub opt_ori: (f64, f64),
    /// How many solves stopped for each reason.
    pub statuses: std::collections::BTreeMap<&'static str, usize>,
}

fn mean_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut s, mut m, mut n) = (0.0, 0.0_f64, 0usize);
    for x in v {
        s += x;
        m = m.max(x);
        n += 1;
    }
    (s / n.max(1) as f64, m)
}

/// Accuracy and effort of `out` (one outcome per sample).
pub fn figures(label: &str, samples: &[Sample], out: &[Outcome]) -> Figures {
    let n = out.len().max(1) as f64;
    let pe =
        |a: &PoseVector, b: &PoseVector| Pose::from_vector(a).position_error(&Pose::from_vector(b));
    let oe = |a: &PoseVector, b: &PoseVector| {
        Pose::from_vector(a).orientation_error(&Pose::from_vector(b))
    };
    let it = || samples.iter().zip(out);
    Figures {
        label: label.to_string(),
        iter_mean: out.iter().map(|o| o.iterations as f64).sum::<f64>() / n,
        evals_mean: out.iter().map(|o| o.evaluations as f64).sum::<f64>() / n,
        evaluations: out.iter().map(|o| o.evaluations).collect(),
        converged: out.iter().filter(|o| o.converged).count() as f64 / n,
        pos_err: mean_max(it().map(|(s, o)| pe(&o.pose, &s.truth))),
        ori_err: mean_max(it().map(|(s, o)| oe(&o.pose, &s.truth))),
        opt_pos: mean_max(it().map(|(s, o)| pe(&o.pose, &s.optimum))),
        opt_ori: mean_max(it().map(|(s, o)| oe(&o.pose, &s.optimum))),
        statuses: out.iter().fold(Default::default(), |mut m, o| {
            *m.entry(o.status).or_insert(0) += 1;
            m
        }),
        ..Figures::default()
    }
}

/// A timed solver: `run(i)` solves sample `i` `BATCH` times and returns the wall time.
pub type Runner<'a> = Box<dyn FnMut(usize) -> u64 + 'a>;

/// Times every runner: one warm-up pass, then `rounds` passes over the samples; for each
/// sample every runner takes its turn (the order rotated per sample and round), so a
/// burst of background load falls on all runners alike. Returns per-solve times (ns) of
/// every batch, per runner.
pub fn time_all(runners: &mut [Runner<'_>], n: usize, rounds: usize) -> Vec<Vec<f64>> {
    for r in runners.iter_mut() {
        for i in 0..n {
            black_box(r(i));
        }
    }
    let k = runners.len();
    let mut times = vec![Vec::with_capacity(n * rounds); k];
    for round in 0..rounds {
        for i in 0..n {
            for q in 0..k {
                let idx = (q + i + round) % k;
                let ns = runners[idx](i);
                times[idx].push(ns as f64 / BATCH as f64);
            }
        }
    }
    times
}

/// The value at fraction `p` of the sorted `t` (nearest rank), NaN when empty.
fn quantile(t: &[f64], p: f64) -> f64 {
    t.get(((t.len() as f64 - 1.0) * p).round() as usize)
        .copied()
        .unwrap_or(f64::NAN)
}

/// Fills the time fields of `f` from per-solve times, in the order [`time_all`]
/// returns them (every sample in turn, round after round).
pub fn set_times(f: &mut Figures, t: &mut [f64]) {
    let mut per_eval: Vec<f64> = if f.evaluations.is_empty() {
        t.to_vec()
    } else {
        let n = f.evaluations.len();
        t.iter()
            .enumerate()
            .map(|(k, &ns)| ns / f64::from(f.evaluations[k % n].max(1)))
            .collect()
    };
    per_eval.sort_by(f64::total_cmp);
    f.per_eval_ns = quantile(&per_eval, 0.5);
    t.sort_by(f64::total_cmp);
    f.median_ns = quantile(t, 0.5);
    f.p10_ns = quantile(t, 0.1);
    f.p90_ns = quantile(t, 0.9);
}

/// `rounds` untimed passes of `est` over `samples` (the `--count` workload); returns
/// the solves and residual evaluations done. Not inlined, so callgrind can isolate it.
#[inline(never)]
pub fn counted_solves(
    est: &Estimator,
    ws: &mut [Workspace],
    samples: &[Sample],
    rounds: usize,
) -> (u64, u64) {
    let (mut solves, mut evals) = (0, 0);
    for _ in 0..rounds {
        for (ws, s) in ws.iter_mut().zip(samples) {
            let r = black_box(est.solve_in(ws, black_box(&s.start)));
            solves += 1;
            evals += r.evaluations as u64;
        }
    }
    (solves, evals)
}

/// One evaluation of every residual and Jacobian row of `p` at `x`, with the parts the
/// estimator evaluates: the shared evaluation that [`eval_runner`] times and
/// [`counted_evaluations`] counts. The results reach `black_box`, so none is skipped.
#[inline(always)]
fn evaluate_all(p: &Problem, cache: &mut [Cache], x: &PoseVector) {
    let mut ctx = EvalContext::with_parts(&p.robot, black_box(x), cache, &p.parts);
    let mut acc = 0.0;
    for c in &p.channels {
        if let Ok((h, row)) = c.builtin.predict(&mut ctx) {
            acc += h + row[0] + row[5];
        }
    }
    black_box(acc);
}

/// `rounds` passes of one evaluation of every residual and Jacobian row of `p` at each
/// sample's start (the `--count eval` workload, the body of [`eval_runner`]).
#[inline(never)]
pub fn counted_evaluations(p: &Problem, cache: &mut [Cache], rounds: usize) -> (u64, u64) {
    let mut evals = 0;
    for _ in 0..rounds {
        for s in &p.samples {
            evaluate_all(p, cache, &s.start);
            evals += 1;
        }
    }
    (0, evals)
}

/// A timed sheave solver over `samples`, one workspace per sample.
pub fn sheave_runner<'a>(
    est: &'a Estimator,
    ws: &'a mut [Workspace],
    samples: &'a [Sample],
) -> Runner<'a> {
    Box::new(move |i| {
        let (ws, s) = (&mut ws[i], &samples[i]);
        let t = Instant::now();
        for _ in 0..BATCH {
            black_box(est.solve_in(ws, black_box(&s.start)));
        }
        t.elapsed().as_nanos() as u64
    })
}

/// A timed evaluation of every residual and Jacobian row of `p` at each sample's start
/// (the work both sheave and the peer do once per evaluation).
pub fn eval_runner<'a>(p: &'a Problem, cache: &'a mut [Cache]) -> Runner<'a> {
    Box::new(move |i| {
        let s = &p.samples[i];
        let t = Instant::now();
        for _ in 0..BATCH {
            evaluate_all(p, cache, &s.start);
        }
        t.elapsed().as_nanos() as u64
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_per_evaluation_divides_each_solve_by_its_own_evaluations() {
        // Two samples making 3 and 2 evaluations, two rounds: the per-evaluation times
        // are 100, 50, 110, 55 ns; the median solve over the mean evaluations (300 /
        // 2.5 = 120 ns) would overstate it.
        let mut f = Figures {
            evaluations: vec![3, 2],
            ..Figures::default()
        };
        let mut t = [300.0, 100.0, 330.0, 110.0];
        set_times(&mut f, &mut t);
        assert_eq!(f.median_ns, 300.0);
        assert_eq!(f.per_eval_ns, 100.0);
        assert_eq!((f.p10_ns, f.p90_ns), (100.0, 330.0));
        // An evaluation runner (no outcomes) makes one evaluation per run.
        let mut e = Figures::default();
        set_times(&mut e, &mut [7.0, 5.0, 6.0]);
        assert_eq!((e.median_ns, e.per_eval_ns), (6.0, 6.0));
    }
}
