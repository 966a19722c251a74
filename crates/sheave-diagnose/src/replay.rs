//! The simulator replay gap (`docs/diagnosis.md`, "Replay"): the log's commanded
//! poses are played again through sheave's simulator under a scenario (the nominal
//! one, then the effects a diagnosis found), and the simulated machine is compared
//! with the tracker's ground truth and the logged tensions.
//!
//! # How a log is replayed
//! - One [`Simulator`] homes at the log's first time stamp (simulator time 0 is the
//!   `t` of row 0), then every row up to the last requested one is played in file
//!   (= time) order, whatever its segment: the time advances to the row's `t` (creep
//!   integrates meanwhile), then the row's complete `cmd_*` pose is commanded (a row
//!   with an incomplete command holds the previous one; an unchanged command is not
//!   re-solved). The internal state (creep, warm starts, the under-actuated
//!   controller's pose) thus evolves as on the machine, including through rows that
//!   are not compared.
//! - For an under-actuated robot the simulator's controller turns the actuated
//!   coordinates of the command into cable lengths with its nominal inverse
//!   geometrico-static model, as the machine's controller does.
//! - At a requested row with a complete `gt_*` pose the simulator's sensors are read
//!   ([`Simulator::measure`]): the tracker reading (the true pose, delayed if the
//!   scenario has a tracker `latency`) is compared with `gt_*`, and the load-cell
//!   readings (the true tensions through the scenario's load-cell gain and offset,
//!   delayed by a tension latency) with the logged `tau_i`.
//! - The replay is deterministic: noise-like effects are dropped from the scenario
//!   ([`NOISE_EFFECTS`]); they do not move the true machine anyway.
//! - A command the simulator cannot reach is counted and skipped; the replay fails
//!   only when more than half the commands fail.

use serde::Serialize;
use sheave_effects::effects::Elasticity;
use sheave_estimate::Dataset;
use sheave_model::{Error, Location, Pose, PoseVector, Robot, Signal};
use sheave_sim::{Effect, Scenario, Simulator};

/// Effect types dropped before a replay: they only add noise (or hysteresis of the
/// swivel reading) to the sensors, never move the true machine, and would make the
/// replay depend on a random seed.
pub const NOISE_EFFECTS: [&str; 5] = [
    "ahrs_noise",
    "load_cell_noise",
    "tension_noise",
    "tracker_noise",
    "swivel_friction",
];

/// How far the simulated machine is from the log over the compared rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayGap {
    /// Mean position distance `|p_sim - p_gt|` (m).
    pub position: f64,
    /// Mean rotation angle between the simulated and the ground-truth orientation
    /// (rad).
    pub orientation: f64,
    /// RMS of `tau_sim - tau_logged` over every (row, cable) with a logged tension
    /// (N); `None` when the log has no tension.
    pub tension: Option<f64>,
    /// Rows compared.
    pub samples: usize,
    /// Requested rows with ground truth that could not be compared because the
    /// simulator could not reach the command there (or settle after the time step).
    pub failed: usize,
}

/// `true` when the log has the six `cmd_*` columns and at least one row with a
/// complete commanded pose (a free-swing log with locked winches has none).
pub fn has_commands(data: &Dataset) -> bool {
    data.pose_columns(Signal::Command)
        .is_some_and(|c| (0..data.len()).any(|r| c.iter().all(|&k| data.value(r, k).is_finite())))
}

/// The scenario actually replayed: `scenario` without its [`NOISE_EFFECTS`], with its
/// homing options, and with an `elasticity` effect added when the simulator needs one.
///
/// The simulator refuses a machine that differs from the model (geometry, drive or
/// creep effects) or has sagging cables while its cables are inextensible. When the
/// effects need elastic cables and have none, an `elasticity` effect with the robot
/// file's `stiffness` (EA) per cable is ASSUMED; the second value returned says so.
pub fn replay_scenario(robot: &Robot, scenario: &Scenario) -> Result<(Scenario, bool), Error> {
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    let mut locations = Vec::new();
    for (k, e) in scenario.effects.iter().enumerate() {
        if NOISE_EFFECTS.contains(&e.typetag_name()) {
            continue;
        }
        // `Box<dyn Effect>` has no `Clone`; typetag round-trips it through serde.
        let copy: Box<dyn Effect> = serde_json::to_value(e)
            .and_then(serde_json::from_value)
            .map_err(|err| {
                Error::other(
                    format!("replay of scenario `{}`", scenario.name),
                    format!("cannot copy effect `{}`: {err}", e.typetag_name()),
                    "",
                )
            })?;
        effects.push(copy);
        locations.push(scenario.locations.get(k).cloned().unwrap_or_else(|| {
            Location::other(format!("scenario `{}`, effect {}", scenario.name, k + 1))
        }));
    }
    let mut out = Scenario::from_effects(&scenario.name, effects);
    out.description = scenario.description.clone();
    out.homing = scenario.homing.clone();
    out.locations = locations;
    let p = out
        .perturbations(robot)
        .map_err(|e| e.inside(format_args!("replay of scenario `{}`", scenario.name)))?;
    // The conditions under which `Simulator::new` asks for elastic cables.
    let needs_elastic = p.sag.is_some()
        || p.creep.is_some()
        || p.frame_anchor
            .iter()
            .chain(&p.platform_anchor)
            .any(|v| v.norm() != 0.0)
        || p.pulley_radius
            .iter()
            .chain(&p.ratio_drive)
            .chain(&p.homing_drive)
            .any(|&v| v != 0.0);
    let added = needs_elastic && p.stiffness.is_none();
    if added {
        out.effects.push(Box::new(Elasticity {
            stiffness: robot.cables().iter().map(|c| c.stiffness).collect(),
            toe_strain: None,
            toe_tension: None,
        }));
        out.locations.push(Location::other(format!(
            "scenario `{}`: elasticity from the robot file (assumed for the replay)",
            scenario.name
        )));
    }
    Ok((out, added))
}

/// The replay gap of `data` under `scenario` over the row indices `rows` (increasing,
/// e.g. the held-out rows); `Ok(None)` when the log has no commands
/// ([`has_commands`]). See the module documentation for how the log is replayed; the
/// scenario is first made deterministic and simulable by [`replay_scenario`].
pub fn replay_gap(
    robot: &Robot,
    scenario: &Scenario,
    data: &Dataset,
    rows: &[usize],
) -> Result<Option<ReplayGap>, Error> {
    replay_gap_with_progress(robot, scenario, data, rows, &|_| {})
}

/// [`replay_gap`], calling `progress(done)` now and then with the number of log rows
/// played so far (the replay plays `rows.last() + 1` rows in all).
pub fn replay_gap_with_progress(
    robot: &Robot,
    scenario: &Scenario,
    data: &Dataset,
    rows: &[usize],
    progress: &dyn Fn(usize),
) -> Result<Option<ReplayGap>, Error> {
    if !has_commands(data) {
        return Ok(None);
    }
    let src = data.source();
    let cmd_cols = data
        .pose_columns(Signal::Command)
        .expect("checked by has_commands");
    let Some(gt_cols) = data.pose_columns(Signal::Truth) else {
        return Err(Error::new(
            Location::table(src, 0, None, None),
            "the replay needs the tracker's ground truth (`gt_x` ... `gt_yaw`) and the log has no complete set of these columns",
            "log the tracker's pose, or diagnose without the replay",
        ));
    };
    let Some(&last) = rows.last() else {
        return Err(Error::new(
            Location::table(src, 0, None, None),
            "replay asked for no row",
            "ask for at least one row of the log",
        ));
    };
    if last >= data.len() {
        return Err(Error::new(
            Location::table(src, 0, None, None),
            format!("replay row {last} is past the log's {} rows", data.len()),
            "ask for rows of the log",
        ));
    }
    if let Some(w) = rows.windows(2).find(|w| w[1] <= w[0]) {
        return Err(Error::new(
            Location::table(src, 0, None, None),
            format!(
                "replay rows must be strictly increasing ({} after {})",
                w[1], w[0]
            ),
            "sort the rows and drop repeated ones",
        ));
    }
    let n = robot.cable_count();
    let tau_cols: Vec<Option<usize>> = (1..=n).map(|k| data.signal(Signal::Tension(k))).collect();
    let t_col = data.signal(Signal::Time).expect("a dataset always has `t`");

    let (scen, _) = replay_scenario(robot, scenario)?;
    let mut sim = Simulator::new(robot, &scen, 0)
        .map_err(|e| e.inside(format_args!("replay of scenario `{}`", scen.name)))?;
    // Sensor latency needs the simulator's sensor history at every row.
    let read_every_row = !sim.perturbations().latency.is_empty();
    let t0 = data.value(0, t_col);

    let mut next = 0; // index into `rows`
    let mut last_cmd: Option<PoseVector> = None;
    let mut commanded = 0usize;
    let mut failures = 0usize;
    let mut first_error: Option<(usize, Error)> = None;
    let (mut sum_p, mut sum_o, mut sum_t2, mut n_t) = (0.0, 0.0, 0.0, 0usize);
    let (mut samples, mut failed) = (0usize, 0usize);
    for r in 0..=last {
        let mut ok = true;
        let dt = (data.value(r, t_col) - t0) - sim.time();
        let mut step = |res: Result<(), Error>, ok: &mut bool| {
            if let Err(e) = res {
                *ok = false;
                if first_error.is_none() {
                    first_error = Some((r, e));
                }
            }
        };
        if dt > 0.0 {
            step(sim.advance(dt), &mut ok);
        }
        let c = cmd_cols.map(|k| data.value(r, k));
        if c.iter().all(|v| v.is_finite()) {
            let cmd = PoseVector::from_row_slice(&c);
            commanded += 1;
            if last_cmd != Some(cmd) {
                step(sim.command_pose(&cmd).map(|_| ()), &mut ok);
                last_cmd = Some(cmd);
            }
        }
        if !ok {
            failures += 1;
            // Re-command at the next row even if its command is the same.
            last_cmd = None;
        }
        let requested = rows[next] == r;
        if requested {
            next += 1;
        }
        let g = gt_cols.map(|k| data.value(r, k));
        let compare = requested && g.iter().all(|v| v.is_finite());
        if compare && !ok {
            failed += 1;
        }
        if (compare && ok) || read_every_row {
            let s = sim.measure(0);
            if compare && ok {
                let sim_pose = match s.truth {
                    Some(p) => Pose::from_vector(&PoseVector::from_row_slice(&p)),
                    None => sim.true_pose(),
                };
                let gt = Pose::from_vector(&PoseVector::from_row_slice(&g));
                sum_p += sim_pose.position_error(&gt);
                sum_o += sim_pose.orientation_error(&gt);
                let true_tau = &sim.true_state().equilibrium.tensions;
                for k in 0..n {
                    let Some(col) = tau_cols[k] else { continue };
                    let logged = data.value(r, col);
                    if !logged.is_finite() {
                        continue;
                    }
                    // Without a load cell on the robot the simulator reads none: the
                    // true tension stands for it.
                    let sim_tau = s.tensions[k].unwrap_or(true_tau[k]);
                    sum_t2 += (sim_tau - logged).powi(2);
                    n_t += 1;
                }
                samples += 1;
            }
        }
        if r % 1024 == 0 || r == last {
            progress(r + 1);
        }
    }
    if let Some((r, e)) = &first_error
        && 2 * failures > commanded.max(1)
    {
        return Err(Error::new(
            Location::table(src, data.line(*r), Some(r + 1), None),
            format!(
                "the replay under scenario `{}` failed at {failures} of {commanded} commands; the first failure: {}: {}",
                scen.name, e.location, e.message
            ),
            e.hint.clone(),
        ));
    }
    if samples == 0 {
        return Err(Error::new(
            Location::table(src, 0, None, None),
            format!(
                "none of the {} requested rows could be compared (ground truth missing or command unreachable)",
                rows.len()
            ),
            "keep the commanded poses inside the robot's workspace and log the ground truth",
        ));
    }
    Ok(Some(ReplayGap {
        position: sum_p / samples as f64,
        orientation: sum_o / samples as f64,
        tension: (n_t > 0).then(|| (sum_t2 / n_t as f64).sqrt()),
        samples,
        failed,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sheave_effects::effects::{FrameAnchorError, LoadCellNoise, TrackerNoise};
    use sheave_sim::TrajectorySource;
    use std::time::Instant;

    fn repo(p: &str) -> String {
        format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
    }

    fn irma() -> Robot {
        Robot::load(repo("robots/irma4u.toml")).unwrap()
    }

    fn elastic_anchor(r: &Robot) -> Vec<Box<dyn Effect>> {
        let n = r.cable_count();
        let mut offsets = vec![[0.0; 3]; n];
        offsets[0] = [2.0e-3, 0.0, 0.0];
        vec![
            Box::new(Elasticity {
                stiffness: vec![1.0e5; n],
                toe_strain: None,
                toe_tension: None,
            }),
            Box::new(FrameAnchorError { offsets }),
        ]
    }

    /// The first `samples` rows of the IRMA4U scan simulated under `effects`, as the
    /// estimator reads them.
    fn scan_log(r: &Robot, effects: Vec<Box<dyn Effect>>, samples: usize) -> Dataset {
        let traj = TrajectorySource::load(repo("models/trajectories/irma4u-scan.toml")).unwrap();
        let steps = traj.steps(r, Some(samples)).unwrap();
        let s = Scenario::from_effects("truth", effects);
        let mut sim = Simulator::new(r, &s, 3).unwrap();
        sim.run(&steps, "scan.csv", &mut |_, _| {}).unwrap()
    }

    #[test]
    fn replay_separates_nominal_from_true_scenario() {
        let r = irma();
        let data = scan_log(&r, elastic_anchor(&r), 2000);
        assert!(has_commands(&data));
        // Every third row from row 1000 on, as a held-out set would be.
        let rows: Vec<usize> = (1000..data.len()).step_by(3).collect();

        let start = Instant::now();
        let nominal = replay_gap(&r, &Scenario::nominal(), &data, &rows)
            .unwrap()
            .unwrap();
        let t_nominal = start.elapsed();
        let start = Instant::now();
        let truth = Scenario::from_effects("found", elastic_anchor(&r));
        let found = replay_gap(&r, &truth, &data, &rows).unwrap().unwrap();
        let t_found = start.elapsed();
        eprintln!(
            "replay of {} rows: nominal {t_nominal:?} {nominal:?}; found {t_found:?} {found:?}",
            rows.last().unwrap() + 1
        );
        assert_eq!((nominal.samples, nominal.failed), (rows.len(), 0));
        assert_eq!((found.samples, found.failed), (rows.len(), 0));
        // Same simulator, same commands, noise-free log: the true scenario replays it.
        assert!(found.position < 1e-7, "{found:?}");
        assert!(found.orientation < 1e-6, "{found:?}");
        assert!(found.tension.unwrap() < 1e-4, "{found:?}");
        assert!(nominal.position > 1e-4, "{nominal:?}");
        assert!(nominal.position > 100.0 * found.position.max(1e-9));
        assert!(nominal.tension.unwrap() > 1.0, "{nominal:?}");

        // Noise effects are dropped: the same gap with them in the scenario.
        let mut noisy = elastic_anchor(&r);
        noisy.push(Box::new(LoadCellNoise {
            std: vec![0.5; r.cable_count()],
        }));
        noisy.push(Box::new(TrackerNoise {
            position_std: 1e-4,
            rotation_std: 1e-3,
        }));
        let noisy = Scenario::from_effects("noisy", noisy);
        assert_eq!(
            replay_gap(&r, &noisy, &data, &rows).unwrap().unwrap(),
            found
        );

        // Progress reports the rows played, ending with all of them.
        let seen = std::cell::Cell::new(0);
        replay_gap_with_progress(&r, &truth, &data, &rows[..10], &|k| seen.set(k)).unwrap();
        assert_eq!(seen.get(), rows[9] + 1);
    }

    #[test]
    fn geometry_effects_without_elasticity_get_the_robot_stiffness() {
        let r = irma();
        let anchor_only: Vec<Box<dyn Effect>> = elastic_anchor(&r).split_off(1);
        let s = Scenario::from_effects("anchor", anchor_only);
        let (replayed, added) = replay_scenario(&r, &s).unwrap();
        assert!(added);
        assert_eq!(replayed.effects.len(), 2);
        assert_eq!(replayed.effects[1].typetag_name(), "elasticity");
        let (_, added) = replay_scenario(&r, &Scenario::nominal()).unwrap();
        assert!(!added);
        // The robot file's EA is 1e5 N, as in the log's truth: the same gap.
        let data = scan_log(&r, elastic_anchor(&r), 300);
        let rows: Vec<usize> = (0..data.len()).collect();
        let gap = replay_gap(&r, &s, &data, &rows).unwrap().unwrap();
        assert!(gap.position < 1e-7, "{gap:?}");
    }

    #[test]
    fn a_log_without_commands_has_no_replay() {
        let r = irma();
        let gt = "gt_x,gt_y,gt_z,gt_roll,gt_pitch,gt_yaw";
        let no_columns = format!("t,{gt}\n0,0,0,0.6,0,0,0\n0.1,0,0,0.6,0,0,0\n");
        let d = Dataset::from_csv_str(&no_columns, "a.csv").unwrap();
        assert!(!has_commands(&d));
        assert_eq!(
            replay_gap(&r, &Scenario::nominal(), &d, &[0, 1]).unwrap(),
            None
        );
        let cmd = "cmd_x,cmd_y,cmd_z,cmd_roll,cmd_pitch,cmd_yaw";
        let empty = format!("t,{cmd},{gt}\n0,,,,,,,0,0,0.6,0,0,0\n0.1,,,,,,,0,0,0.6,0,0,0\n");
        let d = Dataset::from_csv_str(&empty, "b.csv").unwrap();
        assert!(!has_commands(&d));
        assert_eq!(
            replay_gap(&r, &Scenario::nominal(), &d, &[0, 1]).unwrap(),
            None
        );
    }

    /// Timing on the full 73,891-row scan (`cargo test --release -p sheave-diagnose
    /// full_scan -- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn full_scan_replay_timing() {
        let r = irma();
        let start = Instant::now();
        let data = scan_log(&r, elastic_anchor(&r), 73_891);
        let t_sim = start.elapsed();
        let rows: Vec<usize> = (0..data.len()).step_by(5).collect();
        let start = Instant::now();
        let gap = replay_gap(&r, &Scenario::nominal(), &data, &rows)
            .unwrap()
            .unwrap();
        eprintln!(
            "{} rows: simulated in {t_sim:?}, nominal replay in {:?}: {gap:?}",
            data.len(),
            start.elapsed()
        );
        let start = Instant::now();
        let truth = Scenario::from_effects("found", elastic_anchor(&r));
        let gap = replay_gap(&r, &truth, &data, &rows).unwrap().unwrap();
        eprintln!("true-scenario replay in {:?}: {gap:?}", start.elapsed());
        assert_eq!(gap.position, 0.0);
    }
}
