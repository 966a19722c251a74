//! Tests of the statics solvers.
use super::*;

fn robot(name: &str) -> Robot {
    Robot::load(format!(
        "{}/../../robots/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn assert_balanced(m: &Machine, eq: &Equilibrium, tol: f64) {
    let w = net_wrench(m, eq);
    assert!(
        w.fixed_rows::<3>(0).norm() < tol * m.weight()
            && w.fixed_rows::<3>(3).norm() < tol * m.weight(),
        "net wrench {w:?}"
    );
    assert!(
        eq.tensions.iter().all(|&t| t >= 0.0),
        "tensions {:?}",
        eq.tensions
    );
}

#[test]
fn strain_law_inverts() {
    let law = CableLaw {
        stiffness: 1e5,
        toe_strain: 2e-3,
        toe_tension: 30.0,
    };
    for &t in &[0.0, 1.0, 25.0, 100.0, 1000.0] {
        let e = law.strain(t);
        assert!((law.tension(e) - t).abs() < 1e-8 * (1.0 + t));
    }
    assert_eq!(CableLaw::linear(1e5).tension(1e-3), 100.0);
}

#[test]
fn irma4u_igsm_balances_and_elastic_limit_matches_rigid() {
    let r = robot("irma4u");
    let rigid = Machine::rigid(&r);
    let target = PoseVector::new(0.1, -0.05, 0.6, 0.0, 0.0, 0.003);
    let IgsmSolution {
        pose,
        tensions: tau,
        lengths,
    } = inverse_geometrico_static(&rigid, &target, r.actuated()).unwrap();
    assert!((pose[0] - 0.1).abs() < 1e-15 && (pose[5] - 0.003).abs() < 1e-15);
    assert!(tau.iter().all(|&t| t > 10.0), "{tau:?}");
    // Forward statics of the rigid machine with those lengths returns the IGSM pose.
    let eq = forward_statics(
        &rigid,
        &lengths,
        &r.home().to_vector(),
        None,
        &StaticsOptions::default(),
    )
    .unwrap();
    assert!(
        (eq.pose - pose).norm() < 1e-8,
        "{:?} vs {:?}",
        eq.pose,
        pose
    );
    assert_balanced(&rigid, &eq, 1e-8);
    // Elastic machines with growing EA, lengths stretched-back: converge to the rigid model.
    let mut last = f64::INFINITY;
    for &ea in &[1e4, 1e6, 1e8, 1e10] {
        let mut m = Machine::rigid(&r);
        m.laws = vec![CableLaw::linear(ea); 4];
        let eq = forward_statics(&m, &lengths, &pose, None, &StaticsOptions::default()).unwrap();
        // Tolerance 1e-7 of the weight: with EA = 1e10 N the tensions' round-off
        // (EA/L * 4 eps l) is about 1e-6 N.
        assert_balanced(&m, &eq, 1e-7);
        let d = (eq.pose - pose).norm();
        assert!(d < last, "EA {ea}: {d} not below {last}");
        last = d;
    }
    assert!(last < 1e-6, "EA = 1e10 still {last} from rigid");
}

#[test]
fn ipanema3_elastic_statics_reproduces_tension_distribution() {
    let r = robot("ipanema3");
    let m = Machine::elastic(&r);
    let pose = PoseVector::new(0.3, -0.2, 0.1, 0.0, 0.0, 0.0);
    let tau = tension_distribution(&m, &pose, Some(800.0)).unwrap();
    for (c, t) in r.cables().iter().zip(&tau) {
        assert!(*t >= c.tension_min - 1e-9 && *t <= c.tension_max + 1e-9);
    }
    let lengths = r
        .cable_lengths(&sheave_model::Pose::from_vector(&pose))
        .unwrap();
    let l0: Vec<f64> = (0..8)
        .map(|i| lengths[i] / (1.0 + m.laws[i].strain(tau[i])))
        .collect();
    let eq = forward_statics(
        &m,
        &l0,
        &r.home().to_vector(),
        None,
        &StaticsOptions::default(),
    )
    .unwrap();
    assert!((eq.pose - pose).norm() < 1e-9, "{:?}", eq.pose - pose);
    for i in 0..8 {
        assert!(
            (eq.tensions[i] - tau[i]).abs() < 1e-5,
            "{} vs {}",
            eq.tensions[i],
            tau[i]
        );
    }
    assert_balanced(&m, &eq, 1e-8);
}

#[test]
fn slack_cable_is_detected_and_carries_nothing() {
    let r = robot("irma4u");
    let m = Machine::elastic(&r);
    let IgsmSolution { pose, lengths, .. } = inverse_geometrico_static(
        &Machine::rigid(&r),
        &PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0),
        r.actuated(),
    )
    .unwrap();
    let mut l0 = lengths.clone();
    l0[0] += 0.05; // pay out 5 cm more on cable 1: it goes slack
    let eq = forward_statics(&m, &l0, &pose, None, &StaticsOptions::default()).unwrap();
    assert!(!eq.taut[0] && eq.tensions[0] == 0.0);
    assert!(eq.lengths[0] < l0[0]);
    assert_balanced(&m, &eq, 1e-8);
}

#[test]
fn impossible_command_is_refused() {
    let r = robot("irma4u");
    let m = Machine::elastic(&r);
    // 0.2 m cables cannot reach a platform 1 m below the pulleys without pulling it
    // into them.
    let e = forward_statics(
        &m,
        &[0.2; 4],
        &r.home().to_vector(),
        None,
        &StaticsOptions::default(),
    );
    // Refused for its physics (no stable equilibrium, outside the workspace, or a
    // cable stretched beyond its law), not as invalid input: it is well formed.
    assert!(
        matches!(
            e,
            Err(StaticsError::NoEquilibrium { .. }
                | StaticsError::Unstable { .. }
                | StaticsError::OutsideWorkspace { .. }
                | StaticsError::Overstretched { .. }
                | StaticsError::Geometry(_))
        ),
        "{e:?}"
    );
    let e = forward_statics(
        &m,
        &[1.0, f64::NAN, 1.0, 1.0],
        &r.home().to_vector(),
        None,
        &StaticsOptions::default(),
    );
    assert!(matches!(e, Err(StaticsError::Invalid(_))));
}

#[test]
fn robocrane_rigid_matches_unique_tensions() {
    let r = robot("robocrane");
    let m = Machine::rigid(&r);
    let pose = r.home().to_vector();
    let tau = tension_distribution(&m, &pose, None).unwrap();
    let l0 = r.cable_lengths(r.home()).unwrap();
    let eq = forward_statics(
        &m,
        &l0,
        &(pose + PoseVector::new(0.01, 0.0, 0.01, 0.0, 0.0, 0.0)),
        None,
        &StaticsOptions::default(),
    )
    .unwrap();
    assert!((eq.pose - pose).norm() < 1e-9);
    for i in 0..6 {
        assert!((eq.tensions[i] - tau[i]).abs() < 1e-6 * m.weight());
    }
    assert_balanced(&m, &eq, 1e-8);
}

#[test]
fn sagging_cables_balance_and_approach_straight_as_weight_vanishes() {
    let r = robot("irma4u");
    let IgsmSolution { pose, lengths, .. } = inverse_geometrico_static(
        &Machine::rigid(&r),
        &PoseVector::new(0.1, 0.05, 0.6, 0.0, 0.0, 0.0),
        r.actuated(),
    )
    .unwrap();
    let straight = Machine::elastic(&r);
    let l0: Vec<f64> = lengths.iter().map(|l| l * (1.0 - 4e-4)).collect();
    let eq0 = forward_statics(&straight, &l0, &pose, None, &StaticsOptions::default()).unwrap();
    let mut last = f64::INFINITY;
    for &w in &[3.0, 0.3, 0.03, 1e-6] {
        let mut m = Machine::elastic(&r);
        m.sag_weights = vec![w; 4];
        let eq = forward_statics(&m, &l0, &eq0.pose, None, &StaticsOptions::default()).unwrap();
        assert_balanced(&m, &eq, 1e-7);
        let d = (eq.pose - eq0.pose).norm();
        assert!(d < last, "w {w}: {d}");
        last = d;
    }
    assert!(last < 1e-6, "{last}");
}
