//! `Estimator` recovers the poses of datasets made from ground-truth poses by inverse
//! kinematics plus noise, on each reference robot and with both solvers.

#[path = "common_data.rs"]
mod common_data;
use common_data::*;
use sheave::prelude::*;

fn run(
    robot: &str,
    models: &str,
    solver: AnySolver,
    sd: (f64, f64, f64),
    amp: [f64; 6],
) -> Summary {
    let robot = Robot::load(repo(robot)).unwrap();
    let set = ChannelSet::load(repo(models), &robot).unwrap();
    let poses = path(&robot, 400, amp);
    let text = csv(&robot, &poses, sd.0, sd.1, sd.2, 80.0, 7);
    let data = Dataset::from_csv_str(&text, "synthetic.csv").unwrap();
    let est = Estimator::with_solver(robot, set, solver);
    Summary::of(&est.estimate(&data).unwrap())
}

const IRMA_AMP: [f64; 6] = [0.3, 0.3, 0.05, 0.02, 0.02, 0.1];

#[test]
fn irma4u_noise_free_is_exact() {
    // Without the residual-tolerance stop (T_i = e_i accepts any pose inside the
    // error envelope, millimetres here), both solvers run to the exact pose.
    let termination = Termination {
        residual_tolerance: false,
        ..Termination::default()
    };
    for solver in [
        AnySolver::GaussNewton(GaussNewton {
            termination,
            covariance: false,
        }),
        AnySolver::LevenbergMarquardt(LevenbergMarquardt {
            termination,
            ..Default::default()
        }),
    ] {
        let s = run(
            "robots/irma4u.toml",
            "models/irma4u-constant.toml",
            solver,
            (0.0, 0.0, 0.0),
            IRMA_AMP,
        );
        assert_eq!(s.converged, 1.0, "{solver:?}: {s:?}");
        assert!(s.pos_err_max.unwrap() < 1e-7, "{solver:?}: {s:?}");
        assert!(s.ori_err_max.unwrap() < 1e-7, "{solver:?}: {s:?}");
    }
}

#[test]
fn irma4u_with_paper_noise() {
    // Noise at the paper's constant StDs (about 2 mm, 0.4 deg, 0.3 deg).
    let s = run(
        "robots/irma4u.toml",
        "models/irma4u-constant.toml",
        AnySolver::GaussNewton(GaussNewton::default()),
        (0.002, 0.4f64.to_radians(), 0.3f64.to_radians()),
        IRMA_AMP,
    );
    assert_eq!(s.converged, 1.0, "{s:?}");
    // Sensor-fusion accuracy of the order of the paper's (0.6 cm, 0.4 deg mean).
    assert!(s.pos_err_mean.unwrap() < 0.01, "{s:?}");
    assert!(s.ori_err_mean.unwrap() < 0.01, "{s:?}");
    assert!(s.iter_mean > 0.0 && s.iter_max <= 100);
}

#[test]
fn ipanema3_and_robocrane_lengths_only() {
    let s = run(
        "robots/ipanema3.toml",
        "models/ipanema3-lengths.toml",
        AnySolver::GaussNewton(GaussNewton::default()),
        (1e-4, 0.0, 0.0),
        [0.5, 0.5, 0.3, 0.02, 0.02, 0.05],
    );
    assert_eq!(s.converged, 1.0, "{s:?}");
    assert!(s.pos_err_mean.unwrap() < 2e-3, "{s:?}");
    let s = run(
        "robots/robocrane.toml",
        "models/robocrane-lengths.toml",
        AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()),
        (1e-4, 0.0, 0.0),
        [0.3, 0.3, 0.2, 0.05, 0.05, 0.1],
    );
    assert_eq!(s.converged, 1.0, "{s:?}");
    assert!(s.pos_err_mean.unwrap() < 2e-3, "{s:?}");
}
