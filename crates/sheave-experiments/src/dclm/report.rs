//! Table 4 as text and JSON, and the per-pose file.

use super::{PAPER, PAPER_IMPROVEMENT, Reproduction, Stats};
use serde_json::json;
use sheave_control::closed_loop::GridPoseResult;
use std::fmt::Write as _;

fn json_row(s: &Stats) -> serde_json::Value {
    json!({
        "pos_mean_mm": s.pos[0], "pos_min_mm": s.pos[1], "pos_max_mm": s.pos[2], "pos_std_mm": s.pos[3],
        "ori_mean_deg": s.ori[0], "ori_min_deg": s.ori[1], "ori_max_deg": s.ori[2], "ori_std_deg": s.ori[3],
    })
}

pub(super) fn json_report(rows: &[Stats; 4], imp: &[[f64; 2]; 2]) -> serde_json::Value {
    json!({
        "ik": json_row(&rows[0]),
        "dclm": json_row(&rows[1]),
        "ik_payload": json_row(&rows[2]),
        "dclm_payload": json_row(&rows[3]),
        "improvement_pos": imp[0][0],
        "improvement_pos_payload": imp[1][0],
    })
}

/// Table 4 and the run's figures as text (without the real-time part and the wall
/// clock).
#[allow(clippy::needless_range_loop)]
pub(super) fn report(rep: &Reproduction) -> String {
    let (a, plan) = (&rep.inputs, &rep.plan);
    let (rows, imp, r0, r1) = (&rep.rows, &rep.improvement, &rep.plain, &rep.payload);
    let [sc_name, sc_pl_name] = &rep.scenario_names;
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
        sc_name,
        sc_pl_name,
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

pub(super) fn poses_csv(r0: &[GridPoseResult], r1: &[GridPoseResult]) -> String {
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
