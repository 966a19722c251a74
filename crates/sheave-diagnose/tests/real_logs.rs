//! The diagnosis on a log that behaves like a lab's (`docs/diagnosis.md`, "Real
//! logs"): the tracker runs at a fifth of the sensors' rate, it is 37 ms late against
//! them (sub-sample: a third of a 0.1 s period), some load cells read 0 N or below,
//! and there are no `cmd_*` columns (a free-swing log). The diagnosis must find the
//! sub-sample latency of the tracker group, and effect-aware estimation with what it
//! found must correct it.

use sheave_diagnose::{Options, Verdict, diagnose};
use sheave_estimate::{
    AnySolver, ChannelSet, Dataset, Estimator, GaussNewton, Summary, Termination,
};
use sheave_model::Robot;
use sheave_sim::{Scenario, Simulator, TrajectorySource};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

/// Linear interpolation of `v` (sampled at `t`) at `tq`, held at the ends.
fn interp(t: &[f64], v: &[f64], tq: f64) -> f64 {
    let k = t.partition_point(|x| *x <= tq);
    if k == 0 {
        return v[0];
    }
    if k >= t.len() {
        return v[t.len() - 1];
    }
    let f = (tq - t[k - 1]) / (t[k] - t[k - 1]);
    v[k - 1] + f * (v[k] - v[k - 1])
}

fn lab_like_log(delay: f64) -> String {
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let sc = Scenario::load(repo("models/scenarios/irma4u-noise.toml")).unwrap();
    let traj = TrajectorySource::load(repo("models/trajectories/irma4u-scan.toml")).unwrap();
    let steps = traj.steps(&robot, Some(3000)).unwrap();
    let mut sim = Simulator::new(&robot, &sc, 3).unwrap();
    let ds = sim.run(&steps, "scan", &mut |_, _| {}).unwrap();
    let mut bytes = Vec::new();
    ds.write_csv(&mut bytes).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let header = rows.remove(0);
    let col = |n: &str| header.iter().position(|c| c == n).unwrap();
    let t: Vec<f64> = rows.iter().map(|r| r[col("t")].parse().unwrap()).collect();
    // The tracker is late: it reports at t what was true at t - delay.
    for g in ["gt_x", "gt_y", "gt_z", "gt_roll", "gt_pitch", "gt_yaw"] {
        let c = col(g);
        let v: Vec<f64> = rows.iter().map(|r| r[c].parse().unwrap()).collect();
        for (k, r) in rows.iter_mut().enumerate() {
            r[c] = format!("{}", interp(&t, &v, t[k] - delay));
        }
    }
    let keep: Vec<usize> = (0..header.len())
        .filter(|&k| !header[k].starts_with("cmd_"))
        .collect();
    let mut out = keep
        .iter()
        .map(|&k| header[k].as_str())
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for (k, r) in rows.iter_mut().enumerate() {
        // The tracker at a fifth of the sensors' rate.
        if k % 5 != 0 {
            for g in ["gt_x", "gt_y", "gt_z", "gt_roll", "gt_pitch", "gt_yaw"] {
                r[col(g)].clear();
            }
        }
        // Load cells reading 0 N or below now and then.
        if k % 53 == 7 {
            r[col("tau_2")] = "-0.59".into();
        }
        if k % 61 == 3 {
            r[col("tau_4")] = "0".into();
        }
        out += &keep
            .iter()
            .map(|&c| r[c].as_str())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
    }
    out
}

#[test]
fn finds_a_late_tracker_on_a_lab_like_log_and_estimation_corrects_it() {
    let delay = 0.037;
    let text = lab_like_log(delay);
    let data = Dataset::from_csv_str(&text, "lab-like.csv").unwrap();
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let out = diagnose(&robot, data.clone(), None, &Options::default(), &|_| {}).unwrap();
    let d = &out.diagnosis;
    assert!(
        matches!(d.verdict, Verdict::Explained | Verdict::PartlyExplained),
        "{:?}",
        d.verdict
    );
    let e = &d.effects[0];
    assert_eq!(e.kind, "latency", "{:?}", d.effects);
    assert_eq!(e.channel.as_deref(), Some("truth"));
    let found = e.parameters["delay"].as_f64().unwrap();
    let sigma = e.uncertainty["delay"].as_f64().unwrap();
    assert!(
        (found - delay).abs() < 0.2 * delay,
        "delay {found} +- {sigma}"
    );
    assert!(d.shrink.sim_gap_before.is_none(), "no cmd_*: no replay");
    // Effect-aware estimation with the found effects corrects the timing.
    let set = || ChannelSet::load(repo("models/irma4u-constant.toml"), &robot).unwrap();
    let solver = AnySolver::GaussNewton(GaussNewton {
        termination: Termination::to_optimum(),
        ..GaussNewton::default()
    });
    let plain = Estimator::with_solver(robot.clone(), set(), solver);
    let aware =
        Estimator::with_solver(robot.clone(), set(), solver).with_effects(out.model.clone());
    let p = Summary::of(&plain.estimate(&data).unwrap());
    let a = Summary::of(&aware.estimate(&data).unwrap());
    let (p, a) = (p.pos_err_mean.unwrap(), a.pos_err_mean.unwrap());
    // The floor: the same log with a tracker on time (same seed, same noise). The
    // AHRS noise sets it near 1 mm, so the 0.37 mm of lag adds only in quadrature;
    // the effect-aware error must close most of the gap to the floor.
    let on_time = Dataset::from_csv_str(&lab_like_log(0.0), "on-time.csv").unwrap();
    let f = Summary::of(&plain.estimate(&on_time).unwrap())
        .pos_err_mean
        .unwrap();
    assert!(p > f, "the lag costs accuracy: {p} vs {f}");
    assert!(
        (a - f).abs() < 0.3 * (p - f),
        "effect-aware {a} m, plain {p} m, on-time floor {f} m"
    );
}
