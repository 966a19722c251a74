//! Criterion: the kinematics of every cable with its pose-Jacobian rows at one pose,
//! for IRMA4U (4 swivel pulleys: length and swivel angle) and IPAnema 3 (8 pulleys:
//! length), and the same through the estimator's channel dispatch.
//!
//! `cargo bench -p sheave-estimate --bench kinematics`

use criterion::Criterion;
use nalgebra::Vector3;
use sheave_estimate::ChannelSet;
use sheave_estimate::channel::{Builtin, EvalContext};
use sheave_model::{CableState, PoseFrame, PoseVector, Robot};
use std::hint::black_box;

fn file(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// Every cable's state and its length and swivel-angle Jacobian rows at `x`.
fn all_cables(robot: &Robot, x: &PoseVector) -> f64 {
    let frame = PoseFrame::new(x);
    let mut acc = 0.0;
    for c in robot.cables() {
        let (s, offset) = c.evaluate(&frame).expect("valid pose");
        let l = frame.point_gradient_row(&s.length_gradient, &offset);
        let sw = frame.point_gradient_row(&s.swivel_gradient, &offset);
        acc += s.length + s.swivel_angle.unwrap_or(0.0) + l[3] + sw[5];
    }
    acc
}

fn builtins(robot: &Robot, model: &str) -> Vec<Builtin> {
    let set = ChannelSet::load(file(model), robot).expect("model file");
    set.specs
        .iter()
        .map(|s| s.channel.builtin(robot).expect("built-in channel"))
        .collect()
}

fn bench(c: &mut Criterion) {
    let cases = [
        (
            "irma4u",
            "robots/irma4u.toml",
            "models/irma4u-constant.toml",
            PoseVector::new(0.1, -0.05, 0.62, 0.02, -0.01, 0.1),
        ),
        (
            "ipanema3",
            "robots/ipanema3.toml",
            "models/ipanema3-lengths.toml",
            PoseVector::new(0.2, -0.1, 0.3, 0.03, -0.02, 0.05),
        ),
    ];
    for (name, robot_file, model_file, x) in cases {
        let robot = Robot::load(file(robot_file)).expect("robot file");
        c.bench_function(&format!("{name}/pose_frame"), |b| {
            b.iter(|| PoseFrame::new(black_box(&x)))
        });
        c.bench_function(&format!("{name}/all_cables_with_jacobians"), |b| {
            b.iter(|| all_cables(&robot, black_box(&x)))
        });
        let chans = builtins(&robot, model_file);
        let mut cache: Vec<Option<(CableState, Vector3<f64>)>> = vec![None; robot.cable_count()];
        c.bench_function(&format!("{name}/channels_{}_predict", chans.len()), |b| {
            b.iter(|| {
                let mut ctx = EvalContext::new(&robot, black_box(&x), &mut cache);
                let mut acc = 0.0;
                for ch in &chans {
                    let (h, row) = ch.predict(&mut ctx).expect("valid pose");
                    acc += h + row[0];
                }
                acc
            })
        });
    }
}

// `criterion_main!` spelled out: its generated `pub fn` would trip `missing_docs`.
fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
