//! Criterion: Gauss-Newton on IRMA4U (4 cable lengths, 4 swivel angles, 3 AHRS angles,
//! `models/irma4u-constant.toml`), warm-started 1 cm / 0.5 deg from the truth:
//!
//! - `normal_equations`: one evaluation of every residual and the accumulation of
//!   `J^T W J`, `J^T W r` (a solve with `max_iterations = 0` and criteria 3-4 off);
//! - `one_step`: that, one Cholesky step and the evaluation at the new pose
//!   (`max_iterations = 1`): one GN step is `one_step - normal_equations`;
//! - `solve_*`: full solves with the paper's termination, on noise-free measurements
//!   and on measurements offset by a fixed pattern of +-1 expected error;
//! - the same full solve with Levenberg-Marquardt, and GN on IPAnema 3's 8 lengths.
//!
//! `cargo bench -p sheave-estimate --bench solve`

use criterion::Criterion;
use nalgebra::Vector3;
use sheave_estimate::channel::{EvalContext, ResidualKind};
use sheave_estimate::{
    AnySolver, ChannelSet, Estimator, GaussNewton, LevenbergMarquardt, Termination, Workspace,
};
use sheave_model::{CableState, PoseVector, Robot, wrap_angle};
use std::hint::black_box;

fn file(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// An estimator, and a workspace holding the measurements at `truth` plus `noise[k]`
/// expected errors.
fn setup(
    robot_file: &str,
    model_file: &str,
    solver: AnySolver,
    truth: &PoseVector,
    noise: &[f64],
) -> (Estimator, Workspace) {
    let robot = Robot::load(file(robot_file)).expect("robot file");
    let set = ChannelSet::load(file(model_file), &robot).expect("model file");
    let mut cache: Vec<Option<(CableState, Vector3<f64>)>> = vec![None; robot.cable_count()];
    let mut ctx = EvalContext::new(&robot, truth, &mut cache);
    let mut z = Vec::new();
    let mut e = Vec::new();
    for (k, s) in set.specs.iter().enumerate() {
        let (h, _) = s.channel.predict(&mut ctx).expect("valid pose");
        let (_, ek) = s.error.weight_and_tolerance(None).expect("constant model");
        let zk = h + noise[k % noise.len()] * ek;
        z.push(if s.channel.residual_kind() == ResidualKind::Angle {
            wrap_angle(zk)
        } else {
            zk
        });
        e.push(ek);
    }
    let est = Estimator::with_solver(robot.clone(), set, solver);
    let mut ws = est.workspace();
    for k in 0..z.len() {
        ws.set(k, z[k], 1.0 / (e[k] * e[k]), e[k]);
    }
    (est, ws)
}

/// The truth moved 1 cm along (1, -2, 2)/3 and each angle by 0.5 deg / sqrt(3).
fn start(truth: &PoseVector) -> PoseVector {
    let a = 0.5_f64.to_radians() / 3.0_f64.sqrt();
    truth + PoseVector::new(0.01 / 3.0, -0.02 / 3.0, 0.02 / 3.0, a, -a, a)
}

fn gn(max_iterations: u32, only_iterations: bool) -> AnySolver {
    let mut t = Termination {
        max_iterations,
        ..Termination::default()
    };
    if only_iterations {
        t = Termination {
            max_iterations,
            step_position: None,
            step_orientation: None,
            gradient_position: None,
            gradient_orientation: None,
            residual_tolerance: false,
        };
    }
    AnySolver::GaussNewton(GaussNewton {
        termination: t,
        covariance: false,
    })
}

fn bench(c: &mut Criterion) {
    let (irma, irma_models) = ("robots/irma4u.toml", "models/irma4u-constant.toml");
    let truth = PoseVector::new(0.1, -0.05, 0.62, 0.02, -0.01, 0.1);
    let x0 = start(&truth);
    let pattern = [1.0, -1.0, 0.5, -0.5, 1.0, 0.7, -1.0, -0.3, 0.8, -0.6, 0.4];
    let cases: [(&str, AnySolver, &[f64]); 6] = [
        ("irma4u/gn_normal_equations", gn(0, true), &[0.0]),
        ("irma4u/gn_one_step", gn(1, true), &[0.0]),
        ("irma4u/gn_solve_noise_free", gn(100, false), &[0.0]),
        ("irma4u/gn_solve_noisy", gn(100, false), &pattern),
        (
            "irma4u/lm_solve_noise_free",
            AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()),
            &[0.0],
        ),
        (
            "irma4u/lm_solve_noisy",
            AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()),
            &pattern,
        ),
    ];
    for (name, solver, noise) in cases {
        let (est, mut ws) = setup(irma, irma_models, solver, &truth, noise);
        c.bench_function(name, |b| b.iter(|| est.solve_in(&mut ws, black_box(&x0))));
    }
    let truth = PoseVector::new(0.2, -0.1, 0.3, 0.03, -0.02, 0.05);
    let x0 = start(&truth);
    let (est, mut ws) = setup(
        "robots/ipanema3.toml",
        "models/ipanema3-lengths.toml",
        gn(100, false),
        &truth,
        &[0.0],
    );
    c.bench_function("ipanema3/gn_solve_noise_free", |b| {
        b.iter(|| est.solve_in(&mut ws, black_box(&x0)))
    });
}

// `criterion_main!` spelled out: its generated `pub fn` would trip `missing_docs`.
fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
