//! Measures the calibrated magnitudes of `docs/simulator.md`, section 7 ("Calibration"),
//! and times the IRMA4U scan.
//!
//! Run from the workspace root: `cargo run --release -p sheave-sim --example calibrate`.
//! Prints: IRMA4U scan tension and length ranges and wall time (all effects on);
//! IPAnema 3 mean/min/max position error under plain IK control after homing, without
//! and with the 73 kg payload.

use sheave_model::Robot;
use sheave_sim::{Scenario, Simulator, TrajectorySource};
use std::time::Instant;

fn irma4u() -> Result<(), String> {
    let robot = Robot::load("robots/irma4u.toml").map_err(|e| e.to_string())?;
    let traj = TrajectorySource::load("models/trajectories/irma4u-scan.toml")
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let steps = traj.steps(&robot, None).map_err(|e| e.to_string())?;
    let t_expand = t0.elapsed();
    for name in ["irma4u-tension-aware", "irma4u-all-effects"] {
        let scenario =
            Scenario::load(format!("models/scenarios/{name}.toml")).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        let mut sim = Simulator::new(&robot, &scenario, 1).map_err(|e| e.to_string())?;
        let data = sim
            .run(&steps, "irma4u-scan", &mut |_, _| {})
            .map_err(|e| e.to_string())?;
        let layout = sheave_sim::Layout::new(&robot);
        let rows: Vec<_> = (0..data.len()).map(|k| layout.sample(&data, k)).collect();
        let t_run = t1.elapsed();
        let mut tmin = f64::INFINITY;
        let mut tmax = 0.0f64;
        let mut lmin = f64::INFINITY;
        let mut lmax = 0.0f64;
        for r in &rows {
            for v in r.tensions.iter().flatten() {
                tmin = tmin.min(*v);
                tmax = tmax.max(*v);
            }
            for v in r.lengths.iter().flatten() {
                lmin = lmin.min(*v);
                lmax = lmax.max(*v);
            }
        }
        let mut csv = Vec::new();
        let t2 = Instant::now();
        data.write_csv(&mut csv).map_err(|e| e.to_string())?;
        println!(
            "irma4u scan, scenario {name}: {} samples, load-cell tensions {tmin:.1}..{tmax:.1} N, encoder lengths {lmin:.3}..{lmax:.3} m; trajectory expansion {:.2} s, simulation {:.2} s, CSV {:.2} s ({} MB)",
            rows.len(),
            t_expand.as_secs_f64(),
            t_run.as_secs_f64(),
            t2.elapsed().as_secs_f64(),
            csv.len() / 1_000_000
        );
    }
    Ok(())
}

fn ipanema3() -> Result<(), String> {
    let robot = Robot::load("robots/ipanema3.toml").map_err(|e| e.to_string())?;
    let traj = TrajectorySource::load("models/trajectories/ipanema3-grid.toml")
        .map_err(|e| e.to_string())?;
    let steps = traj.steps(&robot, None).map_err(|e| e.to_string())?;
    for name in ["ipanema3-ik", "ipanema3-ik-payload"] {
        let scenario =
            Scenario::load(format!("models/scenarios/{name}.toml")).map_err(|e| e.to_string())?;
        let mut sim = Simulator::new(&robot, &scenario, 1).map_err(|e| e.to_string())?;
        let data = sim
            .run(&steps, "ipanema3-grid", &mut |_, _| {})
            .map_err(|e| e.to_string())?;
        let layout = sheave_sim::Layout::new(&robot);
        let rows: Vec<_> = (0..data.len()).map(|k| layout.sample(&data, k)).collect();
        // Per pose: error of the 1 s average of the tracker position against the command.
        let mut errs = Vec::new();
        let mut k = 0;
        while k < rows.len() {
            let seg = rows[k].segment;
            let mut acc = [0.0; 3];
            let mut cnt = 0.0;
            let cmd = rows[k].command.expect("commanded pose");
            while k < rows.len() && rows[k].segment == seg {
                let g = rows[k].truth.expect("tracker");
                for a in 0..3 {
                    acc[a] += g[a];
                }
                cnt += 1.0;
                k += 1;
            }
            let e: f64 = (0..3)
                .map(|a| (acc[a] / cnt - cmd[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            errs.push(e);
        }
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        let min = errs.iter().copied().fold(f64::INFINITY, f64::min);
        let max = errs.iter().copied().fold(0.0, f64::max);
        println!(
            "ipanema3 grid, scenario {name}: {} poses, position error mean {:.2} mm, min {:.2} mm, max {:.2} mm (DCLM paper: 3.09/1.43/6.57 mm without, 13.51/8.58/17.00 mm with 73 kg)",
            errs.len(),
            mean * 1e3,
            min * 1e3,
            max * 1e3
        );
    }
    Ok(())
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let r = match which.as_str() {
        "irma4u" => irma4u(),
        "ipanema3" => ipanema3(),
        _ => irma4u().and_then(|_| ipanema3()),
    };
    if let Err(e) = r {
        eprintln!("{e}");
        std::process::exit(2);
    }
}
