//! `sheave bench`: sheave's own solvers timed on the benchmark problems (IRMA4U
//! Gauss-Newton and Levenberg-Marquardt, IPAnema 3 Gauss-Newton, and the shared
//! evaluation of each problem's residuals and rows), without the peer crate.

use super::{
    BATCH, Cache, Figures, Options, PAPER_MS, PEER_COMMAND, Runner, Setup, TARGET_EVAL_NS,
    TARGET_GN_NS, TARGET_OVERHEAD_NS, eval_runner, figures, load_average, set_times, setup,
    sheave_runner, sheave_solve, time_all,
};
use serde_json::json;
use sheave_estimate::{AnySolver, GaussNewton, LevenbergMarquardt};
use sheave_model::Error;
use std::fmt::Write as _;
use std::time::Instant;

/// sheave's own timings.
pub struct Own {
    /// The options it ran with.
    pub options: Options,
    /// The problems and samples.
    pub setup: Setup,
    /// IRMA4U Gauss-Newton, IRMA4U Levenberg-Marquardt, IPAnema 3 Gauss-Newton.
    pub solvers: [Figures; 3],
    /// Median time of one evaluation of IRMA4U's and IPAnema 3's residuals and rows
    /// (ns).
    pub eval_ns: [f64; 2],
    /// Wall-clock time of the timed passes (s).
    pub wall_seconds: f64,
    /// Load average before and after the timed passes.
    pub load: [Option<f64>; 2],
}

/// The first lines of a bench report: the samples and rounds, the starts, and the
/// conditions of the timed passes (`wall_seconds`, the load average before and after).
pub fn header(o: &Options, setup: &Setup, wall_seconds: f64, load: [Option<f64>; 2]) -> String {
    let (irma, ipa) = (&setup.irma, &setup.ipa);
    let shown = |l: Option<f64>| l.map(|v| format!("{v:.2}")).unwrap_or_else(|| "?".into());
    let cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "sheave bench: {} samples per robot, {} rounds x {BATCH} solves of each, noise {} x e_i (seed {})",
        o.samples, o.rounds, o.noise, o.seed
    );
    let _ = writeln!(
        s,
        "starts 1 cm / 0.5 deg from the truth in a random direction; IRMA4U {} channels ({}), IPAnema 3 {} ({})",
        irma.channels.len(),
        irma.model_path.display(),
        ipa.channels.len(),
        ipa.model_path.display()
    );
    let _ = writeln!(
        s,
        "timed {wall_seconds:.1} s; load average {} before, {} after, {cpus} CPUs (timings are noisy under load)\n",
        shown(load[0]),
        shown(load[1])
    );
    s
}

/// The table of a bench report: a header line, then a row per solver.
pub fn table(rows: &[&Figures]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<32} {:>9} {:>8} {:>8} {:>5} {:>5} {:>6} {:>9} {:>9} {:>9}",
        "solver",
        "median ns",
        "p10 ns",
        "p90 ns",
        "iter",
        "evals",
        "conv",
        "pos err m",
        "ori err",
        "to opt m"
    );
    for f in rows {
        let _ = writeln!(
            s,
            "{:<32} {:>9.0} {:>8.0} {:>8.0} {:>5.2} {:>5.2} {:>5.1}% {:>9.2e} {:>9.2e} {:>9.2e}",
            f.label,
            f.median_ns,
            f.p10_ns,
            f.p90_ns,
            f.iter_mean,
            f.evals_mean,
            100.0 * f.converged,
            f.pos_err.0,
            f.ori_err.0,
            f.opt_pos.0
        );
    }
    s
}

/// What stopped each solver's solves, a line per solver, then a blank line.
pub fn stops(rows: &[&Figures]) -> String {
    let mut s = String::new();
    for f in rows {
        let st: Vec<String> = f.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let _ = writeln!(s, "  {} stopped by: {}", f.label.trim(), st.join(", "));
    }
    let _ = writeln!(s);
    s
}

/// One solver's figures as JSON (the keys of the bench's `--json` output).
pub fn figures_json(f: &Figures) -> serde_json::Value {
    json!({
        "median_ns": f.median_ns, "p10_ns": f.p10_ns, "p90_ns": f.p90_ns,
        "iter_mean": f.iter_mean, "evals_mean": f.evals_mean, "converged": f.converged,
        "pos_err_mean": f.pos_err.0, "pos_err_max": f.pos_err.1,
        "ori_err_mean": f.ori_err.0, "ori_err_max": f.ori_err.1,
        "opt_pos_mean": f.opt_pos.0, "opt_pos_max": f.opt_pos.1,
        "opt_ori_mean": f.opt_ori.0, "opt_ori_max": f.opt_ori.1,
        "statuses": f.statuses,
    })
}

/// Times sheave's solvers as the peer comparison does, without the peer.
pub fn run(opts: &Options) -> Result<Own, Error> {
    let setup = setup(opts)?;
    let (irma, ipa) = (&setup.irma, &setup.ipa);
    let n = opts.samples;
    let gn = irma.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let lm = irma.estimator(AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()))?;
    let ipa_gn = ipa.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let mut ws_gn = irma.workspaces(&gn);
    let mut ws_lm = irma.workspaces(&lm);
    let mut ws_ipa = ipa.workspaces(&ipa_gn);
    let solve_all = |est, ws: &mut [_], p: &super::Problem| -> Vec<_> {
        (0..n)
            .map(|i| sheave_solve(est, &mut ws[i], &p.samples[i]))
            .collect()
    };
    let out_gn = solve_all(&gn, &mut ws_gn, irma);
    let out_lm = solve_all(&lm, &mut ws_lm, irma);
    let out_ipa = solve_all(&ipa_gn, &mut ws_ipa, ipa);
    let mut solvers = [
        figures("irma4u  sheave GN", &irma.samples, &out_gn),
        figures("irma4u  sheave LM", &irma.samples, &out_lm),
        figures("ipanema3 sheave GN", &ipa.samples, &out_ipa),
    ];
    let mut cache: Vec<Cache> = vec![None; irma.robot.cable_count()];
    let mut cache_ipa: Vec<Cache> = vec![None; ipa.robot.cable_count()];
    let mut runners: Vec<Runner<'_>> = vec![
        sheave_runner(&gn, &mut ws_gn, &irma.samples),
        sheave_runner(&lm, &mut ws_lm, &irma.samples),
        sheave_runner(&ipa_gn, &mut ws_ipa, &ipa.samples),
        eval_runner(irma, &mut cache),
        eval_runner(ipa, &mut cache_ipa),
    ];
    let load_before = load_average();
    let wall = Instant::now();
    let mut times = time_all(&mut runners, n, opts.rounds);
    let wall_seconds = wall.elapsed().as_secs_f64();
    drop(runners);
    let load_after = load_average();
    for (f, t) in solvers.iter_mut().zip(times.iter_mut()) {
        set_times(f, t);
    }
    let mut eval_ns = [0.0; 2];
    for (k, t) in times[3..].iter_mut().enumerate() {
        let mut f = Figures::default();
        set_times(&mut f, t);
        eval_ns[k] = f.median_ns;
    }
    Ok(Own {
        options: opts.clone(),
        setup,
        solvers,
        eval_ns,
        wall_seconds,
        load: [load_before, load_after],
    })
}

impl Own {
    /// Time per evaluation beyond the shared evaluation (ns), per solver.
    fn overhead(&self) -> [f64; 3] {
        let [gn, lm, ipa] = &self.solvers;
        [
            gn.per_eval_ns - self.eval_ns[0],
            lm.per_eval_ns - self.eval_ns[0],
            ipa.per_eval_ns - self.eval_ns[1],
        ]
    }

    /// The report as text, ending with the command of the peer comparison.
    pub fn text(&self) -> String {
        let (irma, ipa) = (&self.setup.irma, &self.setup.ipa);
        let rows: Vec<&Figures> = self.solvers.iter().collect();
        let mut s = header(&self.options, &self.setup, self.wall_seconds, self.load);
        s += &table(&rows);
        let _ = writeln!(
            s,
            "(pos/ori err: mean against the truth; to opt: mean distance to the least-squares optimum;\n \
             iter: steps; evals: residual evaluations)"
        );
        s += &stops(&rows);
        let met = |ok: bool| if ok { "met" } else { "MISSED" };
        let [over_gn, over_lm, over_ipa] = self.overhead();
        let _ = writeln!(
            s,
            "one evaluation of the {} residuals and Jacobian rows: {:.0} ns (target <= {TARGET_EVAL_NS:.0} ns: {});\n  \
             per evaluation beyond it: sheave GN {over_gn:.0} ns, sheave LM {over_lm:.0} ns (target <= {TARGET_OVERHEAD_NS:.0} ns: {})",
            irma.channels.len(),
            self.eval_ns[0],
            met(self.eval_ns[0] <= TARGET_EVAL_NS),
            met(over_gn.max(over_lm) <= TARGET_OVERHEAD_NS),
        );
        let _ = writeln!(
            s,
            "IPAnema 3: one evaluation of its {} residuals and rows: {:.0} ns, per evaluation beyond it: sheave GN {over_ipa:.0} ns",
            ipa.channels.len(),
            self.eval_ns[1],
        );
        let gn = &self.solvers[0];
        let _ = writeln!(
            s,
            "IRMA4U GN median {:.0} ns (target <= {TARGET_GN_NS:.0} ns on a quiet machine: {}); the paper's 3.6 ms per solve is {:.0}x that",
            gn.median_ns,
            met(gn.median_ns <= TARGET_GN_NS),
            PAPER_MS * 1e6 / gn.median_ns
        );
        let _ = writeln!(
            s,
            "\nthe comparison with the levenberg-marquardt crate on the same residuals (kept out of this binary): {PEER_COMMAND} [--samples N --rounds N --noise X --seed N --json]"
        );
        s
    }

    /// The report as one JSON object (keys as the peer comparison's, for sheave's
    /// solvers).
    pub fn json(&self) -> serde_json::Value {
        let [gn, lm, ipa] = &self.solvers;
        let [over_gn, over_lm, over_ipa] = self.overhead();
        let o = &self.options;
        json!({
            "irma4u_gn_ns": gn.median_ns,
            "irma4u_lm_ns": lm.median_ns,
            "ipanema3_gn_ns": ipa.median_ns,
            "irma4u_eval_ns": self.eval_ns[0],
            "ipanema3_eval_ns": self.eval_ns[1],
            "irma4u_gn_overhead_ns_per_eval": over_gn,
            "irma4u_lm_overhead_ns_per_eval": over_lm,
            "ipanema3_gn_overhead_ns_per_eval": over_ipa,
            "speedup_gn_vs_paper": PAPER_MS * 1e6 / gn.median_ns,
            "irma4u_gn_iter_mean": gn.iter_mean,
            "irma4u_lm_iter_mean": lm.iter_mean,
            "ipanema3_gn_iter_mean": ipa.iter_mean,
            "irma4u_gn_pos_err_mean": gn.pos_err.0,
            "irma4u_lm_pos_err_mean": lm.pos_err.0,
            "ipanema3_gn_pos_err_mean": ipa.pos_err.0,
            "setup": {
                "samples": o.samples, "rounds": o.rounds, "batch": BATCH, "noise": o.noise,
                "seed": o.seed, "timed_wall_s": self.wall_seconds,
                "load_avg_before": self.load[0], "load_avg_after": self.load[1],
            },
            "peer_comparison": PEER_COMMAND,
        })
    }
}
