//! `sheave reproduce dclm`: the DCLM paper's experiment on IPAnema 3 (Table 4,
//! Figs. 6-7), and with `--realtime` the 1 ms controller along a moving trajectory.
//!
//! 1. Home the simulated IPAnema 3 (elastic, creeping cables; scenario files) and set
//!    the laser offsets at the home pose.
//! 2. Visit the 25 grid poses in the grid file's order; at each: plain IK, wait,
//!    average 1 s (IK accuracy); DCLM correction on, 25 s, average 1 s; correction off.
//!    Once without payload, once with the 73 kg payload added after homing (the two
//!    runs are independent simulations and run on two threads).
//! 3. Table 4 beside the paper's figures, improvement in percent, heatmaps (SVG).
//!
//! See `docs/reproductions/dclm.md` for the assumptions.

use super::shipped;
use crate::progress;
use serde_json::json;
use sheave_control::closed_loop::{GridPlan, GridPoseResult, Rig, TrackingPlan, TrackingResult};
use sheave_control::{DclmConfig, LaserBias, run_grid, run_tracking};
use sheave_model::Robot;
use sheave_sim::{Scenario, TrajectorySource};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Arguments of `sheave reproduce dclm`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot description.
    #[arg(long, default_value = "robots/ipanema3.toml")]
    pub robot: String,
    /// Scenario of the run without payload (right after homing).
    #[arg(long, default_value = "models/scenarios/ipanema3-ik.toml")]
    pub scenario: String,
    /// Scenario of the run with the payload.
    #[arg(long, default_value = "models/scenarios/ipanema3-ik-payload.toml")]
    pub scenario_payload: String,
    /// Grid trajectory (poses, visiting order, time per pose).
    #[arg(long, default_value = "models/trajectories/ipanema3-grid.toml")]
    pub trajectory: String,
    /// Use only the first N poses of the grid (quicker run).
    #[arg(long)]
    pub poses: Option<usize>,
    /// Settle time with the correction before it is measured (s).
    #[arg(long, default_value_t = 25.0)]
    pub settle: f64,
    /// Correction cycle (s): 1.7 as in the paper, 0.001 for real time.
    #[arg(long, default_value_t = 1.7)]
    pub cycle: f64,
    /// Simulator step while the correction runs (s).
    #[arg(long, default_value_t = 0.05)]
    pub sim_step: f64,
    /// Systematic error of the DL50s: `varying` (half constant, half a sine along the
    /// distance, assumed), `constant` (absorbed by the home offsets) or `none`.
    #[arg(long, default_value = "varying")]
    pub laser_bias: String,
    /// Wavelength of the `varying` laser error (m, assumed).
    #[arg(long, default_value_t = 2.0)]
    pub laser_wavelength: f64,
    /// Random seed (simulator and lasers).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also run the 1 ms controller along a moving trajectory with the payload.
    #[arg(long)]
    pub realtime: bool,
    /// Print JSON (the Table 4 keys) instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write tables, per-pose results, JSON and the heatmaps (SVG) to this folder.
    #[arg(long)]
    pub out: Option<String>,
}

/// The paper's Table 4: position (mm) mean, min, max, std; orientation (deg) mean,
/// min, max, std.
const PAPER: [(&str, [f64; 8]); 4] = [
    ("IK", [3.09, 1.43, 6.57, 1.3314, 0.16, 0.04, 0.31, 0.0661]),
    ("DCLM", [1.19, 0.42, 2.60, 0.6064, 0.06, 0.02, 0.10, 0.0217]),
    (
        "IK, 73 kg",
        [13.51, 8.58, 17.00, 1.8928, 0.21, 0.03, 0.35, 0.0807],
    ),
    (
        "DCLM, 73 kg",
        [1.85, 0.79, 3.77, 0.7601, 0.08, 0.04, 0.13, 0.0250],
    ),
];
/// The paper's improvements (%): position, orientation; without, with payload.
const PAPER_IMPROVEMENT: [[f64; 2]; 2] = [[61.49, 62.5], [86.31, 61.9]];

/// Statistics of one row of Table 4, in mm and deg (the paper's units; SI figures are
/// in the per-pose files).
#[derive(Clone, Copy, Debug)]
struct Stats {
    pos: [f64; 4],
    ori: [f64; 4],
}

/// Mean, min, max, sample standard deviation (n - 1; the paper does not say which).
fn stats4(v: &[f64]) -> [f64; 4] {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let var = if v.len() > 1 {
        v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    [mean, min, max, var.sqrt()]
}

fn stats(res: &[GridPoseResult], dclm: bool) -> Stats {
    let pick = |r: &GridPoseResult| if dclm { r.dclm } else { r.ik };
    let p: Vec<f64> = res.iter().map(|r| pick(r).0 * 1e3).collect();
    let o: Vec<f64> = res.iter().map(|r| pick(r).1.to_degrees()).collect();
    Stats {
        pos: stats4(&p),
        ori: stats4(&o),
    }
}

fn improvement(ik: f64, dclm: f64) -> f64 {
    100.0 * (ik - dclm) / ik
}

struct RunOut {
    results: Vec<GridPoseResult>,
    seconds: f64,
    cycles: u64,
    fk_mean_us: f64,
    fk_max_us: f64,
    cold_starts: u64,
}

fn grid_run(
    robot: &Robot,
    scenario: &Scenario,
    plan: &GridPlan,
    cfg: DclmConfig,
    seed: u64,
    bias: LaserBias,
    label: &str,
) -> Result<RunOut, String> {
    let t0 = Instant::now();
    let mut rig =
        Rig::new(robot, scenario, seed, cfg, bias).map_err(|e| format!("{label}: {e}"))?;
    let pb = progress::bar(plan.poses.len() as u64, label);
    let results = run_grid(&mut rig, plan, &mut |d, _| pb.set_position(d as u64))
        .map_err(|e| format!("{label}: {e}"))?;
    pb.finish_and_clear();
    let t = rig.ctrl.timing();
    Ok(RunOut {
        results,
        seconds: t0.elapsed().as_secs_f64(),
        cycles: t.cycles,
        fk_mean_us: t.mean_us(),
        fk_max_us: t.max_us(),
        cold_starts: t.cold_starts,
    })
}

/// Runs the subcommand.
pub fn run(a: &Args) -> Result<(), String> {
    let t_all = Instant::now();
    let robot = Robot::load(shipped(&a.robot)).map_err(|e| e.to_string())?;
    let sc = Scenario::load(shipped(&a.scenario)).map_err(|e| e.to_string())?;
    let sc_pl = Scenario::load(shipped(&a.scenario_payload)).map_err(|e| e.to_string())?;
    let traj = TrajectorySource::load(shipped(&a.trajectory)).map_err(|e| e.to_string())?;
    let mut plan =
        GridPlan::from_trajectory(&traj, a.settle, a.sim_step).map_err(|e| e.to_string())?;
    if let Some(n) = a.poses {
        if n == 0 {
            return Err("--poses 0: give at least one pose".into());
        }
        plan.poses.truncate(n);
    }
    let bias = match a.laser_bias.as_str() {
        "varying" => LaserBias::Varying {
            wavelength: a.laser_wavelength,
        },
        "constant" => LaserBias::Constant,
        "none" => LaserBias::None,
        other => {
            return Err(format!(
                "--laser-bias `{other}`: unknown model; use `varying`, `constant` or `none`"
            ));
        }
    };
    if !(a.laser_wavelength.is_finite() && a.laser_wavelength > 0.0) {
        return Err(format!(
            "--laser-wavelength {}: give a positive length in m",
            a.laser_wavelength
        ));
    }
    let mut cfg = DclmConfig::paper();
    cfg.cycle = a.cycle;
    cfg.latency = a.cycle;
    cfg.validate()
        .map_err(|e| format!("--cycle {}: {e}", a.cycle))?;
    if !(a.sim_step.is_finite() && a.sim_step >= cfg.tick) {
        return Err(format!(
            "--sim-step {}: the simulator step must be at least the controller tick {} s; give it in s",
            a.sim_step, cfg.tick
        ));
    }

    let (r0, r1) = std::thread::scope(|s| {
        let h0 = s.spawn(|| grid_run(&robot, &sc, &plan, cfg, a.seed, bias, "grid, no payload"));
        let h1 = s.spawn(|| grid_run(&robot, &sc_pl, &plan, cfg, a.seed, bias, "grid, 73 kg"));
        (h0.join(), h1.join())
    });
    let r0 = r0.map_err(|_| "the run without payload panicked".to_string())??;
    let r1 = r1.map_err(|_| "the run with payload panicked".to_string())??;

    let rows = [
        stats(&r0.results, false),
        stats(&r0.results, true),
        stats(&r1.results, false),
        stats(&r1.results, true),
    ];
    let imp = [
        [
            improvement(rows[0].pos[0], rows[1].pos[0]),
            improvement(rows[0].ori[0], rows[1].ori[0]),
        ],
        [
            improvement(rows[2].pos[0], rows[3].pos[0]),
            improvement(rows[2].ori[0], rows[3].ori[0]),
        ],
    ];
    if imp.iter().flatten().any(|v| !v.is_finite()) {
        return Err(format!(
            "the plain-IK error is zero in scenario `{}` or `{}`, so no improvement can be computed; fix: run with scenarios whose machine differs from the controller's model (elasticity, creep, payload)",
            a.scenario, a.scenario_payload
        ));
    }
    let rt = if a.realtime {
        Some(realtime(&robot, &sc_pl, a.seed, bias)?)
    } else {
        None
    };
    let mut text = report(a, &plan, &sc, &sc_pl, &rows, &imp, &r0, &r1);
    if let Some(rt) = &rt {
        text.push_str(&rt.text);
    }
    let _ = writeln!(
        text,
        "\nwall clock: grid runs {:.1} s and {:.1} s (two threads){}, total {:.1} s",
        r0.seconds,
        r1.seconds,
        rt.as_ref()
            .map(|r| format!(", real-time runs {:.1} s", r.seconds))
            .unwrap_or_default(),
        t_all.elapsed().as_secs_f64()
    );
    let js = json_report(&rows, &imp);
    if let Some(dir) = &a.out {
        let dir = Path::new(dir);
        let io = |p: &Path, e: std::io::Error| {
            format!(
                "{}: cannot write: {e}; check the folder is writable",
                p.display()
            )
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let mut files: Vec<(String, String)> = vec![
            ("tables.txt".into(), text.clone()),
            (
                "results.json".into(),
                serde_json::to_string_pretty(&js).expect("json"),
            ),
            ("poses.csv".into(), poses_csv(&r0.results, &r1.results)),
            (
                "fig6-position.svg".into(),
                heatmaps(&r0.results, &r1.results, true),
            ),
            (
                "fig7-orientation.svg".into(),
                heatmaps(&r0.results, &r1.results, false),
            ),
        ];
        if let Some(rt) = &rt {
            files.push((
                "realtime.json".into(),
                serde_json::to_string_pretty(&rt.json).expect("json"),
            ));
        }
        for (name, body) in files {
            let p = dir.join(name);
            std::fs::write(&p, body).map_err(|e| io(&p, e))?;
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&js).expect("json"));
    } else {
        print!("{text}");
    }
    Ok(())
}

fn json_row(s: &Stats) -> serde_json::Value {
    json!({
        "pos_mean_mm": s.pos[0], "pos_min_mm": s.pos[1], "pos_max_mm": s.pos[2], "pos_std_mm": s.pos[3],
        "ori_mean_deg": s.ori[0], "ori_min_deg": s.ori[1], "ori_max_deg": s.ori[2], "ori_std_deg": s.ori[3],
    })
}

fn json_report(rows: &[Stats; 4], imp: &[[f64; 2]; 2]) -> serde_json::Value {
    json!({
        "ik": json_row(&rows[0]),
        "dclm": json_row(&rows[1]),
        "ik_payload": json_row(&rows[2]),
        "dclm_payload": json_row(&rows[3]),
        "improvement_pos": imp[0][0],
        "improvement_pos_payload": imp[1][0],
    })
}

#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn report(
    a: &Args,
    plan: &GridPlan,
    sc: &Scenario,
    sc_pl: &Scenario,
    rows: &[Stats; 4],
    imp: &[[f64; 2]; 2],
    r0: &RunOut,
    r1: &RunOut,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "DCLM paper, IPAnema 3: {} grid poses (z = 0, constant orientation), per pose {:.0} s IK settle + {:.0} s average, then {:.0} s DCLM settle + {:.0} s average ({:.1} min simulated per run)",
        plan.poses.len(),
        plan.ik_settle,
        plan.average,
        plan.dclm_settle,
        plan.average,
        plan.duration() / 60.0
    );
    let _ = writeln!(
        s,
        "scenarios `{}` and `{}` (seed {}); controller K_I = 0.4, cycle {} s, blend 1 s, LPF1 0.05 s (assumed), pulley-model FK/IK; DL50 systematic error `{}` (wavelength {} m, assumed), offsets set at home; simulator step {} s with the correction, {} s creep steps",
        sc.name,
        sc_pl.name,
        a.seed,
        a.cycle,
        a.laser_bias,
        a.laser_wavelength,
        plan.sim_step,
        plan.creep_step
    );
    let _ = writeln!(
        s,
        "\nTable 4: position error [mm] and orientation error [deg], ours | paper"
    );
    let _ = writeln!(
        s,
        "{:<13} {:>15} {:>15} {:>15} {:>17} | {:>13} {:>13} {:>13} {:>15}",
        "",
        "pos mean",
        "pos min",
        "pos max",
        "pos std",
        "ori mean",
        "ori min",
        "ori max",
        "ori std"
    );
    for (k, (name, p)) in PAPER.iter().enumerate() {
        let r = &rows[k];
        let _ = write!(s, "{name:<13}");
        for j in 0..4 {
            let w = if j == 3 { 17 } else { 15 };
            let _ = write!(s, " {:>w$}", format!("{:.2} | {:.2}", r.pos[j], p[j]));
        }
        let _ = write!(s, " |");
        for j in 0..4 {
            let w = if j == 3 { 15 } else { 13 };
            let _ = write!(s, " {:>w$}", format!("{:.3} | {:.2}", r.ori[j], p[4 + j]));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "\nimprovement of the mean (ours | paper): position {:.2} % | {:.2} % without payload, {:.2} % | {:.2} % with 73 kg; orientation {:.1} % | {:.1} % and {:.1} % | {:.1} %",
        imp[0][0],
        PAPER_IMPROVEMENT[0][0],
        imp[1][0],
        PAPER_IMPROVEMENT[1][0],
        imp[0][1],
        PAPER_IMPROVEMENT[0][1],
        imp[1][1],
        PAPER_IMPROVEMENT[1][1]
    );
    for (name, r) in [("no payload", r0), ("73 kg", r1)] {
        let _ = writeln!(
            s,
            "FK ({name}): {} correction cycles, {:.1} us mean, {:.1} us max (FK + IK per cycle), {} cold starts",
            r.cycles, r.fk_mean_us, r.fk_max_us, r.cold_starts
        );
    }
    for (name, r) in [("no payload", r0), ("73 kg", r1)] {
        let t = r
            .results
            .iter()
            .map(|p| p.tension_min)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            s,
            "lowest cable tension at a measurement ({name}): {t:.0} N"
        );
    }
    // Creep: the IK error's drift over the run with payload.
    if let (Some(f), Some(l)) = (r1.results.first(), r1.results.last()) {
        let _ = writeln!(
            s,
            "IK error with 73 kg: {:.2} mm at the first pose (t = {:.0} s), {:.2} mm at the last (t = {:.0} s)",
            f.ik.0 * 1e3,
            f.times.0,
            l.ik.0 * 1e3,
            l.times.0
        );
    }
    s
}

fn poses_csv(r0: &[GridPoseResult], r1: &[GridPoseResult]) -> String {
    let mut s = String::from(
        "payload,order,x,y,z,t_ik,ik_pos_err,ik_ori_err,t_dclm,dclm_pos_err,dclm_ori_err,correction_max\n",
    );
    for (pl, res) in [(0, r0), (1, r1)] {
        for (k, r) in res.iter().enumerate() {
            let _ = writeln!(
                s,
                "{pl},{},{},{},{},{},{},{},{},{},{},{}",
                k + 1,
                r.target[0],
                r.target[1],
                r.target[2],
                r.times.0,
                r.ik.0,
                r.ik.1,
                r.times.1,
                r.dclm.0,
                r.dclm.1,
                r.correction_max
            );
        }
    }
    s
}

// ---------------------------------------------------------------- heatmaps (SVG)

/// Viridis, sampled at 9 points (matplotlib's table), linearly interpolated.
fn colour(v: f64) -> String {
    const C: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let x = v.clamp(0.0, 1.0) * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let c: Vec<u8> = (0..3)
        .map(|k| (C[i][k] + f * (C[i + 1][k] - C[i][k])).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The values on the grid: sorted unique x and y, and the value at each (x, y).
fn grid_values(
    res: &[GridPoseResult],
    f: &dyn Fn(&GridPoseResult) -> f64,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let mut xs: Vec<f64> = res.iter().map(|r| r.target[0]).collect();
    let mut ys: Vec<f64> = res.iter().map(|r| r.target[1]).collect();
    let uniq = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    };
    uniq(&mut xs);
    uniq(&mut ys);
    let mut g = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for r in res {
        let i = xs
            .iter()
            .position(|x| (x - r.target[0]).abs() < 1e-9)
            .expect("x");
        let j = ys
            .iter()
            .position(|y| (y - r.target[1]).abs() < 1e-9)
            .expect("y");
        g[j][i] = f(r);
    }
    (xs, ys, g)
}

/// Bilinear interpolation of the grid at (x, y); NaN where a corner is missing.
fn bilinear(xs: &[f64], ys: &[f64], g: &[Vec<f64>], x: f64, y: f64) -> f64 {
    let cell = |v: &[f64], p: f64| -> (usize, f64) {
        if v.len() == 1 {
            return (0, 0.0);
        }
        let k = v.partition_point(|a| *a <= p).clamp(1, v.len() - 1) - 1;
        (k, ((p - v[k]) / (v[k + 1] - v[k])).clamp(0.0, 1.0))
    };
    let (i, fx) = cell(xs, x);
    let (j, fy) = cell(ys, y);
    let i1 = (i + 1).min(xs.len() - 1);
    let j1 = (j + 1).min(ys.len() - 1);
    let a = g[j][i] * (1.0 - fx) + g[j][i1] * fx;
    let b = g[j1][i] * (1.0 - fx) + g[j1][i1] * fx;
    a * (1.0 - fy) + b * fy
}

/// Figs. 6-7: rows without / with payload, columns IK / DCLM, one colour bar per row.
fn heatmaps(r0: &[GridPoseResult], r1: &[GridPoseResult], position: bool) -> String {
    let (unit, scale, what) = if position {
        ("mm", 1e3, "position error")
    } else {
        ("deg", 180.0 / std::f64::consts::PI, "orientation error")
    };
    let panel = 260.0;
    let (mx, my) = (70.0, 50.0);
    let gap = 60.0;
    let bar_w = 18.0;
    let width = mx + 2.0 * panel + gap + 110.0;
    let height = my + 2.0 * (panel + 70.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="15" text-anchor="middle">IPAnema 3 {what} [{unit}], x-y plane (z = 0 m): IK (left) vs DCLM (right), simulated</text>"#,
        width / 2.0
    );
    for (row, (res, label)) in [(r0, "without payload"), (r1, "73 kg payload")]
        .iter()
        .enumerate()
    {
        if res.is_empty() {
            continue;
        }
        let f_ik = |r: &GridPoseResult| if position { r.ik.0 } else { r.ik.1 } * scale;
        let f_dc = |r: &GridPoseResult| if position { r.dclm.0 } else { r.dclm.1 } * scale;
        let vmax = res
            .iter()
            .flat_map(|r| [f_ik(r), f_dc(r)])
            .fold(0.0, f64::max)
            .max(1e-12);
        let y0 = my + row as f64 * (panel + 70.0);
        for (col, (f, name)) in [
            (&f_ik as &dyn Fn(&GridPoseResult) -> f64, "IK"),
            (&f_dc, "DCLM"),
        ]
        .iter()
        .enumerate()
        {
            let x0 = mx + col as f64 * (panel + gap);
            let (xs, ys, g) = grid_values(res, *f);
            let (xa, xb) = (xs[0], xs[xs.len() - 1]);
            let (ya, yb) = (ys[0], ys[ys.len() - 1]);
            let sx = |x: f64| {
                if xb > xa {
                    x0 + (x - xa) / (xb - xa) * panel
                } else {
                    x0 + panel / 2.0
                }
            };
            let sy = |y: f64| {
                if yb > ya {
                    y0 + panel - (y - ya) / (yb - ya) * panel
                } else {
                    y0 + panel / 2.0
                }
            };
            let cells = 30;
            let c = panel / cells as f64;
            for j in 0..cells {
                for i in 0..cells {
                    let x = xa + (i as f64 + 0.5) / cells as f64 * (xb - xa);
                    let y = yb - (j as f64 + 0.5) / cells as f64 * (yb - ya);
                    let v = bilinear(&xs, &ys, &g, x, y);
                    if v.is_finite() {
                        let _ = writeln!(
                            s,
                            r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/>"#,
                            x0 + i as f64 * c,
                            y0 + j as f64 * c,
                            c + 0.3,
                            c + 0.3,
                            colour(v / vmax)
                        );
                    }
                }
            }
            for r in res.iter() {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="black"><title>({}, {}) m: {:.3} {unit}</title></circle>"#,
                    sx(r.target[0]),
                    sy(r.target[1]),
                    r.target[0],
                    r.target[1],
                    f(r)
                );
            }
            let _ = writeln!(
                s,
                r#"<rect x="{x0}" y="{y0}" width="{panel}" height="{panel}" fill="none" stroke="black"/>"#
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">{name}, {label}</text>"#,
                x0 + panel / 2.0,
                y0 - 6.0
            );
            for x in &xs {
                let _ = writeln!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="10">{x}</text>"#,
                    sx(*x),
                    y0 + panel + 14.0
                );
            }
            for y in &ys {
                let _ = writeln!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" text-anchor="end" font-size="10">{y}</text>"#,
                    x0 - 4.0,
                    sy(*y) + 4.0
                );
            }
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">x [m]</text>"#,
                x0 + panel / 2.0,
                y0 + panel + 30.0
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle" transform="rotate(-90 {} {})">y [m]</text>"#,
                x0 - 30.0,
                y0 + panel / 2.0,
                x0 - 30.0,
                y0 + panel / 2.0
            );
        }
        // Colour bar of the row.
        let bx = mx + 2.0 * panel + gap + 20.0;
        let steps = 64;
        for k in 0..steps {
            let v = 1.0 - (k as f64 + 0.5) / steps as f64;
            let _ = writeln!(
                s,
                r#"<rect x="{bx}" y="{:.2}" width="{bar_w}" height="{:.2}" fill="{}"/>"#,
                y0 + k as f64 * panel / steps as f64,
                panel / steps as f64 + 0.3,
                colour(v)
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{bx}" y="{y0}" width="{bar_w}" height="{panel}" fill="none" stroke="black"/>"#
        );
        for k in 0..=4 {
            let v = vmax * k as f64 / 4.0;
            let y = y0 + panel - panel * k as f64 / 4.0;
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{:.1}" font-size="10">{:.3}</text>"#,
                bx + bar_w + 4.0,
                y + 4.0,
                v
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="11">[{unit}]</text>"#,
            bx,
            y0 - 6.0
        );
    }
    s.push_str("</svg>\n");
    s
}

// ---------------------------------------------------------------- real time

struct Realtime {
    text: String,
    json: serde_json::Value,
    seconds: f64,
}

/// The 1 ms controller along a moving trajectory with the payload, against plain IK.
fn realtime(
    robot: &Robot,
    sc_pl: &Scenario,
    seed: u64,
    bias: LaserBias,
) -> Result<Realtime, String> {
    let t0 = Instant::now();
    // A lap of a 0.8 m circle at 0.1 m/s with a +-0.1 m vertical wave (assumed: it
    // stays inside the grid's workspace), after a 25 s lead-in at its first pose.
    let plan = TrackingPlan::circle(0.8, 0.1, 0.1, 25.0, 1e-3).map_err(|e| e.to_string())?;
    let cfg = DclmConfig::realtime();
    let run = |dclm: bool| -> Result<TrackingResult, String> {
        let label = if dclm {
            "real time, DCLM"
        } else {
            "real time, IK"
        };
        let mut rig =
            Rig::new(robot, sc_pl, seed, cfg, bias).map_err(|e| format!("{label}: {e}"))?;
        let total = ((plan.lead_in + plan.motion_time()) / cfg.tick) as u64;
        let pb = progress::bar(total, label);
        let r = run_tracking(&mut rig, &plan, dclm, &mut |d, _| pb.set_position(d as u64))
            .map_err(|e| format!("{label}: {e}"));
        pb.finish_and_clear();
        r
    };
    let (a, b) = std::thread::scope(|s| {
        let h0 = s.spawn(|| run(false));
        let h1 = s.spawn(|| run(true));
        (h0.join(), h1.join())
    });
    let ik = a.map_err(|_| "the real-time IK run panicked".to_string())??;
    let dc = b.map_err(|_| "the real-time DCLM run panicked".to_string())??;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nReal time (beyond the paper): 73 kg payload, 1 ms controller (K_I = {} per cycle = {:.0} 1/s, corrections applied one tick after their snapshot, reference through LPF1), circle r = 0.8 m at 0.1 m/s with z = 0.1 sin(2 theta) m, {:.1} s of motion after a {:.0} s lead-in, simulator step 1 ms",
        cfg.gain,
        cfg.gain / cfg.cycle,
        plan.motion_time(),
        plan.lead_in
    );
    let _ = writeln!(
        s,
        "{:<6} {:>11} {:>11} {:>11} {:>12} {:>12} {:>12}",
        "", "pos mean", "pos rms", "pos max", "ori mean", "ori rms", "ori max"
    );
    for (name, r) in [("IK", &ik), ("DCLM", &dc)] {
        let _ = writeln!(
            s,
            "{name:<6} {:>8.3} mm {:>8.3} mm {:>8.3} mm {:>8.4} deg {:>8.4} deg {:>8.4} deg",
            r.position[0] * 1e3,
            r.position[1] * 1e3,
            r.position[2] * 1e3,
            r.orientation[0].to_degrees(),
            r.orientation[1].to_degrees(),
            r.orientation[2].to_degrees()
        );
    }
    let _ = writeln!(
        s,
        "FK per 1 ms cycle (FK + IK, wall clock): {:.2} us mean, {:.1} us max over {} cycles ({:.2} iterations per cycle, {} cold starts); position error at the end of the lead-in: IK {:.3} mm, DCLM {:.3} mm",
        dc.timing.mean_us(),
        dc.timing.max_us(),
        dc.timing.cycles,
        dc.timing.iterations as f64 / dc.timing.cycles.max(1) as f64,
        dc.timing.cold_starts,
        ik.lead_in_error * 1e3,
        dc.lead_in_error * 1e3
    );
    let row = |r: &TrackingResult| {
        json!({
            "pos_mean_m": r.position[0], "pos_rms_m": r.position[1], "pos_max_m": r.position[2],
            "ori_mean_rad": r.orientation[0], "ori_rms_rad": r.orientation[1], "ori_max_rad": r.orientation[2],
            "samples": r.samples,
        })
    };
    let json = json!({
        "ik": row(&ik),
        "dclm": row(&dc),
        "fk_time_mean_us": dc.timing.mean_us(),
        "fk_time_max_us": dc.timing.max_us(),
        "fk_cycles": dc.timing.cycles,
    });
    Ok(Realtime {
        text: s,
        json,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
