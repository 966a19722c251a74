//! Beyond the paper: the 1 ms controller along a moving trajectory with the payload.

use super::panicked;
use crate::progress::Progress;
use serde_json::json;
use sheave_control::closed_loop::{Rig, TrackingPlan, TrackingResult};
use sheave_control::{DclmConfig, LaserBias, run_tracking};
use sheave_model::Error;
use sheave_model::Robot;
use sheave_sim::Scenario;
use std::fmt::Write as _;
use std::time::Instant;

/// The real-time runs' report.
pub struct Realtime {
    /// The text section.
    pub text: String,
    /// `realtime.json`.
    pub json: serde_json::Value,
    /// Wall-clock time (s).
    pub seconds: f64,
}

/// The 1 ms controller along a moving trajectory with the payload, against plain IK.
pub(super) fn run(
    robot: &Robot,
    sc_pl: &Scenario,
    seed: u64,
    bias: LaserBias,
    progress: Progress,
) -> Result<Realtime, Error> {
    let t0 = Instant::now();
    // A lap of a 0.8 m circle at 0.1 m/s with a +-0.1 m vertical wave (assumed: it
    // stays inside the grid's workspace), after a 25 s lead-in at its first pose.
    let plan = TrackingPlan::circle(0.8, 0.1, 0.1, 25.0, 1e-3)?;
    let cfg = DclmConfig::realtime();
    let run = |dclm: bool| -> Result<TrackingResult, Error> {
        let label = if dclm {
            "real time, DCLM"
        } else {
            "real time, IK"
        };
        let mut rig = Rig::new(robot, sc_pl, seed, cfg, bias).map_err(|e| e.inside(label))?;
        let total = ((plan.lead_in + plan.motion_time()) / cfg.tick) as u64;
        let pb = progress.bar(total, label);
        let r = run_tracking(&mut rig, &plan, dclm, &mut |d, _| pb.set_position(d as u64))
            .map_err(|e| e.inside(label));
        pb.finish_and_clear();
        r
    };
    let (a, b) = std::thread::scope(|s| {
        let h0 = s.spawn(|| run(false));
        let h1 = s.spawn(|| run(true));
        (h0.join(), h1.join())
    });
    let ik = a.map_err(|_| panicked("the real-time IK run"))??;
    let dc = b.map_err(|_| panicked("the real-time DCLM run"))??;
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
