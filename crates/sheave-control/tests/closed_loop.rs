//! End-to-end: the controllers in closed loop with the simulator on IPAnema 3.
#![allow(clippy::needless_range_loop)]

use sheave_control::closed_loop::{GridPlan, Rig, TrackingPlan, run_grid, run_tracking};
use sheave_control::{DclmConfig, LaserBias};
use sheave_model::{PoseVector, Robot};
use sheave_sim::Scenario;

fn root(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn rig(scenario: &str, cfg: DclmConfig, bias: LaserBias) -> Rig {
    let robot = Robot::load(root("robots/ipanema3.toml")).unwrap();
    let sc = Scenario::load(root(scenario)).unwrap();
    Rig::new(&robot, &sc, 1, cfg, bias).unwrap()
}

fn plan() -> GridPlan {
    GridPlan {
        poses: vec![
            PoseVector::new(-1.0, -1.0, 0.0, 0.0, 0.0, 0.0),
            PoseVector::new(0.0, 0.5, 0.0, 0.0, 0.0, 0.0),
            PoseVector::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        ],
        ik_settle: 5.0,
        dclm_settle: 25.0,
        average: 1.0,
        sample_period: 0.1,
        creep_step: 5.0,
        sim_step: 0.05,
    }
}

#[test]
fn dclm_with_a_distance_dependent_laser_error_still_beats_ik_with_the_payload() {
    let bias = LaserBias::Varying { wavelength: 2.0 };
    let mut r = rig(
        "models/scenarios/ipanema3-ik-payload.toml",
        DclmConfig::paper(),
        bias,
    );
    let res = run_grid(&mut r, &plan(), &mut |_, _| {}).unwrap();
    let mean = |f: &dyn Fn(&sheave_control::GridPoseResult) -> f64| {
        res.iter().map(f).sum::<f64>() / res.len() as f64
    };
    let (ik, dc) = (mean(&|p| p.ik.0), mean(&|p| p.dclm.0));
    // The payload's elastic stretch alone is ~9 mm at the first poses (creep adds more
    // later in a full run).
    assert!(ik > 5e-3, "IK {ik} m");
    // The laser error (within +-3 mm) now limits the correction, as in the paper.
    assert!(dc < 0.3 * ik && dc > 1e-4, "DCLM {dc} m vs IK {ik} m");
}

#[test]
fn dclm_beats_ik_with_the_payload_on_a_few_grid_poses() {
    // Constant laser biases: absorbed by the offsets set at home.
    let mut r = rig(
        "models/scenarios/ipanema3-ik-payload.toml",
        DclmConfig::paper(),
        LaserBias::Constant,
    );
    let plan = plan();
    let res = run_grid(&mut r, &plan, &mut |_, _| {}).unwrap();
    for p in &res {
        // Plain IK: the 73 kg stretch the cables by around 1 cm.
        assert!(p.ik.0 > 5e-3, "IK error {} m at {:?}", p.ik.0, p.target);
        // The correction removes most of it.
        assert!(
            p.dclm.0 < 0.2 * p.ik.0,
            "DCLM {} m vs IK {} m",
            p.dclm.0,
            p.ik.0
        );
        assert!(p.dclm.0 < 1e-3, "DCLM {} m", p.dclm.0);
        // And the correction reeled cable in (the stretch was taken out).
        assert!(p.correction_max > 1e-3);
    }
    // The true geometric lengths at the end equal l_d (the correction drives the
    // TRUE length, not the encoder length, to the target).
    let robot = r.sim.robot().clone();
    let x_d = plan.poses[2];
    let l_d = robot
        .cable_lengths(&sheave_model::Pose::from_vector(&x_d))
        .unwrap();
    let st = r.sim.true_state();
    let mut enc_minus_true = 0.0f64;
    for k in 0..8 {
        // Geometric truth within a laser-noise-sized band of l_d ...
        assert!(
            (st.equilibrium.lengths[k] - l_d[k]).abs() < 5e-4,
            "cable {}",
            k + 1
        );
        enc_minus_true = enc_minus_true.max((st.unstretched_lengths[k] - l_d[k]).abs());
    }
    // ... while the unstretched (paid-out) lengths differ from it by the stretch.
    assert!(enc_minus_true > 2e-3, "{enc_minus_true}");
}

#[test]
fn realtime_correction_tracks_a_moving_pose_better_than_ik() {
    let plan = TrackingPlan::circle(0.5, 0.1, 0.1, 5.0, 2e-3).unwrap();
    // A quarter lap keeps the test short.
    let mut short = plan.clone();
    let quarter = short.motion_time() / 4.0;
    short.waypoints.retain(|w| w.0 <= quarter + 1e-9);
    let mut a = rig(
        "models/scenarios/ipanema3-ik-payload.toml",
        DclmConfig::realtime(),
        LaserBias::Constant,
    );
    let ik = run_tracking(&mut a, &short, false, &mut |_, _| {}).unwrap();
    let mut b = rig(
        "models/scenarios/ipanema3-ik-payload.toml",
        DclmConfig::realtime(),
        LaserBias::Constant,
    );
    let dc = run_tracking(&mut b, &short, true, &mut |_, _| {}).unwrap();
    assert!(ik.position[0] > 5e-3, "{:?}", ik.position);
    assert!(
        dc.position[0] < 0.1 * ik.position[0],
        "{:?} vs {:?}",
        dc.position,
        ik.position
    );
    assert!(dc.timing.cycles as f64 > 0.9 * (short.lead_in + quarter) / 1e-3);
    assert_eq!(ik.timing.cycles, 0);
}
