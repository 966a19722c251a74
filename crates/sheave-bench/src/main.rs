//! `sheave-bench [--json] [--samples N] [--robots DIR] [--models DIR]` (`cargo run
//! --release -p sheave-bench --`): the peer comparison, kept out of the `sheave`
//! binary so that it does not link the peer crate. It times, in one
//! process and on the same samples, sheave's Gauss-Newton and Levenberg-Marquardt on the
//! IRMA4U problem (4 cable lengths, 4 swivel angles, 3 AHRS angles), Gauss-Newton on
//! IPAnema 3's 8 cable lengths, and the `levenberg-marquardt` crate (0.15) on the
//! identical weighted residuals `sqrt(w_i) r_i` and Jacobian rows `sqrt(w_i) J_i` of
//! both problems. `--count WORKLOAD` replaces the timing by untimed passes for an
//! instruction count under callgrind (docs/estimation.md, "Performance").
//!
//! Fairness (what is equal for every solver):
//! - the samples: random valid poses around the robot's home pose, measurements by
//!   inverse kinematics through the library's own channel predictions, plus Gaussian
//!   noise `noise * e_i` (default `e_i`, the error model's expected error; `--noise 0`
//!   is noise-free), wrapped for angles;
//! - the starts: 1 cm from the true position in a random direction and 0.5 deg from
//!   the true rotation about a random axis;
//! - the residuals and Jacobian: the peer's adapter evaluates the same built-in
//!   channels (`Builtin::predict` through `EvalContext`, the static dispatch the
//!   estimator uses), so its cost `|sqrt(W) r|^2 / 2` equals sheave's (checked at every
//!   start and reported);
//! - the accuracy: the peer's `ftol = xtol` (`gtol = 0`) is the loosest of a ladder
//!   (1e-1 .. 1e-14) at which its mean distance to the least-squares optimum (a tight
//!   reference solve), in position and in orientation, is within a factor `PEER_SLACK`
//!   (2) of the sheave solver it is compared with (floor 1 nm / 1 nrad): one tolerance
//!   matched to sheave LM (`peer_lm_ns`, `speedup_vs_peer`), one to sheave GN (the GN
//!   ratio), so the peer does no more work than that accuracy needs; every solver's
//!   error against the truth and against the optimum is reported;
//! - the timing: no I/O or allocation of ours inside the timed loop, inputs and results
//!   through `black_box`, one untimed warm-up pass, then `--rounds` passes over all
//!   samples, every solver taking its turn on each sample (so background load hits all
//!   alike), each timed batch being 4 consecutive solves of one sample; the figure is
//!   the median per-solve time over all batches.
//!
//! The peer runs with fixed-size nalgebra matrices (`U11 x U6`, its fastest
//! configuration); the dynamic-size (`Dyn`) variant is timed too.

mod peer;

use clap::Parser;
use nalgebra34::Dyn;
use peer::{Calibration, PeerProblem, calibrate, peer_config, peer_runner};
use serde_json::json;
use sheave_estimate::{AnySolver, GaussNewton, LevenbergMarquardt};
use sheave_experiments::bench::{
    self, BATCH, Cache, Figures, Options, Outcome, PAPER_MS, Runner, START_OFFSET, Setup,
    TARGET_EVAL_NS, TARGET_GN_NS, TARGET_OVERHEAD_NS, eval_runner, figures, load_average,
    set_times, sheave_runner, sheave_solve, time_all,
};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Target: peer time over sheave time at matched accuracy (LM, GN, IPAnema 3 GN).
pub const TARGET_SPEEDUP: f64 = 3.0;
/// "Comparable accuracy": the peer's mean distance to the optimum may exceed the sheave
/// solver's by this factor (both are far below the noise-level error against the truth).
pub const PEER_SLACK: f64 = 2.0;
/// The peer's `ftol = xtol` ladder, loosest first.
pub const PEER_TOLERANCES: [f64; 14] = [
    1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14,
];

/// sheave's pose solvers against the levenberg-marquardt crate, on identical residuals.
#[derive(Parser, Debug)]
#[command(name = "sheave-bench", version, about, long_about = None)]
struct Args {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Random poses per robot; every solver solves each from the same start.
    #[arg(long, default_value_t = 1000, value_parser = bench::parse_count)]
    samples: usize,
    /// Directory holding irma4u.toml and ipanema3.toml (default: ./robots, else the
    /// checkout's robots/).
    #[arg(long)]
    robots: Option<PathBuf>,
    /// Directory holding irma4u-constant.toml and ipanema3-lengths.toml (default:
    /// ./models, else the checkout's models/).
    #[arg(long)]
    models: Option<PathBuf>,
    /// Timed passes over all samples, the solvers interleaved.
    #[arg(long, default_value_t = 30, value_parser = bench::parse_count)]
    rounds: usize,
    /// Measurement noise in units of each channel's expected error e_i (0: noise-free).
    #[arg(long, default_value_t = 1.0)]
    noise: f64,
    /// Seed of the sample generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Instead of timing, run `--rounds` untimed passes of one workload over the
    /// samples, for an instruction count under callgrind (docs/estimation.md,
    /// "Performance"): `gn`, `lm` (IRMA4U), `ipanema3` (GN), `eval` (one evaluation
    /// of IRMA4U's residuals and rows per sample), `none` (the setup alone).
    #[arg(long, value_name = "WORKLOAD")]
    count: Option<String>,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Runs the comparison and prints it.
fn run(args: &Args) -> Result<(), String> {
    let opts = Options {
        samples: args.samples,
        robots: args.robots.clone(),
        models: args.models.clone(),
        rounds: args.rounds,
        noise: args.noise,
        seed: args.seed,
    };
    if let Some(what) = &args.count {
        println!("{}", bench::count(&opts, what)?);
        return Ok(());
    }
    let Setup { irma, ipa } = bench::setup(&opts)?;
    let n = args.samples;

    let gn = irma.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let lm = irma.estimator(AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()))?;
    let ipa_gn = ipa.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let mut ws_gn = irma.workspaces(&gn);
    let mut ws_lm = irma.workspaces(&lm);
    let mut ws_ipa = ipa.workspaces(&ipa_gn);
    let m = irma.channels.len();
    let mut cache: Vec<Cache> = vec![None; irma.robot.cable_count()];

    // Untimed pass: accuracy and effort of sheave's solvers.
    let out_gn: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&gn, &mut ws_gn[i], &irma.samples[i]))
        .collect();
    let out_lm: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&lm, &mut ws_lm[i], &irma.samples[i]))
        .collect();
    let out_ipa: Vec<Outcome> = (0..n)
        .map(|i| sheave_solve(&ipa_gn, &mut ws_ipa[i], &ipa.samples[i]))
        .collect();
    let mut f_gn = figures("irma4u  sheave GN", &irma.samples, &out_gn);
    let mut f_lm = figures("irma4u  sheave LM", &irma.samples, &out_lm);
    let mut f_ipa = figures("ipanema3 sheave GN", &ipa.samples, &out_ipa);

    // Identical residuals: the peer's cost at every start against sheave's.
    let mut resid_rel = 0.0_f64;
    for (i, s) in irma.samples.iter().enumerate() {
        let p = PeerProblem::new(&irma, &s.z, &mut cache, Dyn(m), &s.start);
        let c0 = gn.solve_in(&mut ws_gn[i], &s.start).initial_cost;
        resid_rel = resid_rel.max((p.cost() - c0).abs() / c0.abs().max(f64::MIN_POSITIVE));
    }

    // The peer's tolerances: for each sheave solver, the loosest at which the peer is as
    // close to the optimum (so it never does more work than that accuracy needs).
    let peer_lm = calibrate(&irma, &f_lm, &mut cache);
    let peer_gn = calibrate(&irma, &f_gn, &mut cache);
    let static_sizes = m == 11;
    let sizes = if static_sizes { "U11 x U6" } else { "Dyn x U6" };
    let mut f_peer = figures(
        &format!("irma4u  peer LM ({sizes}) ~LM"),
        &irma.samples,
        &peer_lm.outcomes,
    );
    let mut f_peer_gn = figures(
        &format!("irma4u  peer LM ({sizes}) ~GN"),
        &irma.samples,
        &peer_gn.outcomes,
    );
    let mut f_peer_dyn = figures(
        "irma4u  peer LM (Dyn x U6) ~LM",
        &irma.samples,
        &peer_lm.outcomes,
    );
    let (cfg_lm, cfg_gn) = (peer_config(peer_lm.tol), peer_config(peer_gn.tol));
    // IPAnema 3 likewise: the peer matched to sheave GN on its 8 cable lengths.
    let mut cache_ipa: Vec<Cache> = vec![None; ipa.robot.cable_count()];
    let peer_ipa = calibrate(&ipa, &f_ipa, &mut cache_ipa);
    let m_ipa = ipa.channels.len();
    let sizes_ipa = if m_ipa == 8 { "U8 x U6" } else { "Dyn x U6" };
    let mut f_peer_ipa = figures(
        &format!("ipanema3 peer LM ({sizes_ipa}) ~GN"),
        &ipa.samples,
        &peer_ipa.outcomes,
    );
    let cfg_ipa = peer_config(peer_ipa.tol);

    // Timed passes.
    let mut cache_gn = cache.clone();
    let mut cache_dyn = cache.clone();
    let mut cache_eval = cache.clone();
    let mut cache_ipa_eval = cache_ipa.clone();
    let (irma_r, ipa_r) = (&irma, &ipa);
    let mut runners: Vec<Runner<'_>> = vec![
        sheave_runner(&gn, &mut ws_gn, &irma_r.samples),
        sheave_runner(&lm, &mut ws_lm, &irma_r.samples),
        sheave_runner(&ipa_gn, &mut ws_ipa, &ipa_r.samples),
        peer_runner(cfg_lm, irma_r, &mut cache, static_sizes),
        peer_runner(cfg_gn, irma_r, &mut cache_gn, static_sizes),
        peer_runner(cfg_lm, irma_r, &mut cache_dyn, false),
        eval_runner(irma_r, &mut cache_eval),
        peer_runner(cfg_ipa, ipa_r, &mut cache_ipa, true),
        eval_runner(ipa_r, &mut cache_ipa_eval),
    ];
    let load_before = load_average();
    let wall = Instant::now();
    let mut times = time_all(&mut runners, n, args.rounds);
    let wall_s = wall.elapsed().as_secs_f64();
    drop(runners);
    let load_after = load_average();
    let all = [
        &mut f_gn,
        &mut f_lm,
        &mut f_ipa,
        &mut f_peer,
        &mut f_peer_gn,
        &mut f_peer_dyn,
    ];
    for (f, t) in all.into_iter().zip(times.iter_mut()) {
        set_times(f, t);
    }
    let mut f_eval = Figures::default();
    set_times(&mut f_eval, &mut times[6]);
    let eval_ns = f_eval.median_ns;
    set_times(&mut f_peer_ipa, &mut times[7]);
    let mut f_eval_ipa = Figures::default();
    set_times(&mut f_eval_ipa, &mut times[8]);
    let eval_ipa_ns = f_eval_ipa.median_ns;
    let speedup_ipa = f_peer_ipa.median_ns / f_ipa.median_ns;

    let speedup = f_peer.median_ns / f_lm.median_ns;
    let speedup_gn = f_peer_gn.median_ns / f_gn.median_ns;
    let gn_met = f_gn.median_ns <= TARGET_GN_NS;
    let speed_met = speedup >= TARGET_SPEEDUP;
    let cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);

    if args.json {
        let acc = bench::figures_json;
        let cal = |c: &Calibration| {
            json!({
                "ftol": c.tol, "xtol": c.tol, "gtol": 0.0, "goal_met": c.met,
                "slack": PEER_SLACK, "goal_opt_pos_mean": c.goal.0, "goal_opt_ori_mean": c.goal.1, "ladder": c.ladder,
            })
        };
        let mut v = json!({
            "irma4u_gn_ns": f_gn.median_ns,
            "irma4u_lm_ns": f_lm.median_ns,
            "ipanema3_gn_ns": f_ipa.median_ns,
            "peer_lm_ns": f_peer.median_ns,
            "peer_lm_gn_matched_ns": f_peer_gn.median_ns,
            "peer_lm_dyn_ns": f_peer_dyn.median_ns,
            "irma4u_eval_ns": eval_ns,
            "ipanema3_eval_ns": eval_ipa_ns,
            "peer_ipanema3_gn_matched_ns": f_peer_ipa.median_ns,
            "speedup_ipanema3_gn_vs_peer": speedup_ipa,
            "irma4u_gn_overhead_ns_per_eval": f_gn.per_eval_ns - eval_ns,
            "irma4u_lm_overhead_ns_per_eval": f_lm.per_eval_ns - eval_ns,
            "ipanema3_gn_overhead_ns_per_eval": f_ipa.per_eval_ns - eval_ipa_ns,
            "speedup_vs_peer": speedup,
            "speedup_gn_vs_peer": speedup_gn,
            "speedup_gn_vs_paper": PAPER_MS * 1e6 / f_gn.median_ns,
            "irma4u_gn_iter_mean": f_gn.iter_mean,
            "irma4u_lm_iter_mean": f_lm.iter_mean,
            "ipanema3_gn_iter_mean": f_ipa.iter_mean,
            "irma4u_gn_evals_mean": f_gn.evals_mean,
            "irma4u_lm_evals_mean": f_lm.evals_mean,
            "peer_lm_evals_mean": f_peer.evals_mean,
            "peer_lm_gn_matched_evals_mean": f_peer_gn.evals_mean,
            "irma4u_gn_pos_err_mean": f_gn.pos_err.0,
            "irma4u_lm_pos_err_mean": f_lm.pos_err.0,
            "ipanema3_gn_pos_err_mean": f_ipa.pos_err.0,
            "peer_lm_pos_err_mean": f_peer.pos_err.0,
            "irma4u_gn_opt_pos_mean": f_gn.opt_pos.0,
            "irma4u_lm_opt_pos_mean": f_lm.opt_pos.0,
            "peer_lm_opt_pos_mean": f_peer.opt_pos.0,
        });
        v["targets"] = json!({
            "irma4u_gn_ns_max": TARGET_GN_NS, "speedup_vs_peer_min": TARGET_SPEEDUP,
            "irma4u_eval_ns_max": TARGET_EVAL_NS, "overhead_ns_per_eval_max": TARGET_OVERHEAD_NS,
            "gn_met": gn_met, "speedup_met": speed_met,
        });
        v["solvers"] = json!({
            "irma4u_gn": acc(&f_gn), "irma4u_lm": acc(&f_lm), "ipanema3_gn": acc(&f_ipa),
            "peer_lm": acc(&f_peer), "peer_lm_gn_matched": acc(&f_peer_gn),
            "peer_lm_dyn": acc(&f_peer_dyn), "peer_ipanema3_gn_matched": acc(&f_peer_ipa),
        });
        v["peer"] = json!({
            "crate": "levenberg-marquardt 0.15", "sizes": sizes,
            "matched_to_lm": cal(&peer_lm), "matched_to_gn": cal(&peer_gn),
            "ipanema3_sizes": sizes_ipa, "ipanema3_matched_to_gn": cal(&peer_ipa),
        });
        v["residual_cost_max_rel_diff"] = json!(resid_rel);
        v["setup"] = json!({
            "samples": n, "rounds": args.rounds, "batch": BATCH, "noise": args.noise,
            "seed": args.seed, "start_offset_m": START_OFFSET.0,
            "start_offset_rad": START_OFFSET.1, "irma4u_channels": m,
            "ipanema3_channels": ipa.channels.len(), "timed_wall_s": wall_s,
            "load_avg_before": load_before, "load_avg_after": load_after, "cpus": cpus,
            "paper_ms": PAPER_MS,
        });
        let text = serde_json::to_string_pretty(&v).map_err(|e| format!("bench: JSON: {e}"))?;
        println!("{text}");
        return Ok(());
    }

    let setup = Setup { irma, ipa };
    let rows = [
        &f_gn,
        &f_lm,
        &f_ipa,
        &f_peer,
        &f_peer_gn,
        &f_peer_dyn,
        &f_peer_ipa,
    ];
    print!(
        "{}{}",
        bench::header(&opts, &setup, wall_s, [load_before, load_after]),
        bench::table(&rows)
    );
    println!(
        "(pos/ori err: mean against the truth; to opt: mean distance to the least-squares optimum;\n \
         iter: steps for sheave, Jacobian evaluations for the peer; evals: residual evaluations;\n \
         ~LM / ~GN: the peer's tolerance matched to sheave LM's / GN's accuracy)"
    );
    print!(
        "{}",
        bench::stops(&[&f_gn, &f_lm, &f_ipa, &f_peer, &f_peer_gn, &f_peer_ipa])
    );
    println!(
        "speedup vs peer (peer LM ~LM / sheave LM): {speedup:.2}x (target >= {TARGET_SPEEDUP}x: {})",
        if speed_met { "met" } else { "MISSED" }
    );
    let met = |ok: bool| if ok { "met" } else { "MISSED" };
    println!(
        "GN ratio (peer LM ~GN / sheave GN): {speedup_gn:.2}x (target >= {TARGET_SPEEDUP}x: {})",
        met(speedup_gn >= TARGET_SPEEDUP)
    );
    println!(
        "IPAnema 3 GN ratio (peer LM ~GN / sheave GN): {speedup_ipa:.2}x (target >= {TARGET_SPEEDUP}x: {}); one evaluation of its {m_ipa} residuals and rows: {eval_ipa_ns:.0} ns, per evaluation beyond it: sheave GN {:.0} ns, peer {:.0} ns",
        met(speedup_ipa >= TARGET_SPEEDUP),
        f_ipa.per_eval_ns - eval_ipa_ns,
        f_peer_ipa.per_eval_ns - eval_ipa_ns
    );
    let (over_gn, over_lm) = (f_gn.per_eval_ns - eval_ns, f_lm.per_eval_ns - eval_ns);
    println!(
        "one evaluation of the 11 residuals and Jacobian rows (shared by sheave and the peer): {eval_ns:.0} ns (target <= {TARGET_EVAL_NS:.0} ns: {});\n  \
         per evaluation beyond it: sheave GN {over_gn:.0} ns, sheave LM {over_lm:.0} ns (target <= {TARGET_OVERHEAD_NS:.0} ns: {}), peer {:.0} ns",
        met(eval_ns <= TARGET_EVAL_NS),
        met(over_gn.max(over_lm) <= TARGET_OVERHEAD_NS),
        f_peer.per_eval_ns - eval_ns
    );
    println!(
        "IRMA4U GN median {:.0} ns (target <= {TARGET_GN_NS:.0} ns on a quiet machine: {}); the paper's 3.6 ms per solve is {:.0}x that",
        f_gn.median_ns,
        if gn_met { "met" } else { "MISSED" },
        PAPER_MS * 1e6 / f_gn.median_ns
    );
    for (what, c) in [
        ("~LM", &peer_lm),
        ("~GN", &peer_gn),
        ("IPAnema 3 ~GN", &peer_ipa),
    ] {
        println!(
            "peer {what}: ftol = xtol = {:e}, gtol = 0: the loosest of 1e-1..1e-14 with mean distance to the optimum <= {PEER_SLACK} x ({:.1e} m, {:.1e} rad){}",
            c.tol,
            c.goal.0,
            c.goal.1,
            if c.met {
                ""
            } else {
                " -- NOT reached even at the tightest"
            }
        );
    }
    println!(
        "residuals: the peer's cost equals sheave's at every start to {resid_rel:.1e} (relative)"
    );
    Ok(())
}
