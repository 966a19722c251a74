// Shared by the integration tests (included with `#[path]`): synthetic datasets made
// from ground-truth poses by inverse kinematics plus noise.
#![allow(dead_code)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sheave::model::{Pose, Robot};

pub fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// A Lissajous-like path around the home pose, `n` samples.
pub fn path(robot: &Robot, n: usize, amp: [f64; 6]) -> Vec<Pose> {
    let h = robot.home().to_vector();
    (0..n)
        .map(|k| {
            let s = k as f64 / n as f64 * std::f64::consts::TAU;
            let f = [1.0, 2.0, 3.0, 5.0, 7.0, 4.0];
            Pose::from_vector(&nalgebra::Vector6::from_fn(|i, _| {
                h[i] + amp[i] * (f[i] * s).sin()
            }))
        })
        .collect()
}

/// CSV text with `l_i`, `sigma_i`, `tau_i` (constant `tau`), AHRS angles and `gt_*`,
/// each measurement perturbed by Gaussian noise of the given standard deviations.
pub fn csv(
    robot: &Robot,
    poses: &[Pose],
    sd_len: f64,
    sd_sigma: f64,
    sd_ahrs: f64,
    tau: f64,
    seed: u64,
) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nl = Normal::new(0.0, sd_len.max(1e-300)).unwrap();
    let ns = Normal::new(0.0, sd_sigma.max(1e-300)).unwrap();
    let na = Normal::new(0.0, sd_ahrs.max(1e-300)).unwrap();
    let n = robot.cable_count();
    let pulleys = robot
        .cables()
        .iter()
        .all(|c| c.sensors.swivel_encoder.is_some());
    let mut head = vec!["t".to_string()];
    head.extend((1..=n).map(|i| format!("l_{i}")));
    if pulleys {
        head.extend((1..=n).map(|i| format!("sigma_{i}")));
    }
    head.extend((1..=n).map(|i| format!("tau_{i}")));
    head.extend(
        [
            "roll", "pitch", "yaw", "gt_x", "gt_y", "gt_z", "gt_roll", "gt_pitch", "gt_yaw",
        ]
        .map(String::from),
    );
    let mut out = head.join(",") + "\n";
    for (k, p) in poses.iter().enumerate() {
        let st = robot.inverse_kinematics(p).expect("valid path");
        let mut row = vec![format!("{}", k as f64 * 0.01)];
        row.extend(
            st.iter()
                .map(|s| format!("{:.12}", s.length + nl.sample(&mut rng))),
        );
        if pulleys {
            row.extend(
                st.iter()
                    .map(|s| format!("{:.12}", s.swivel_angle.unwrap() + ns.sample(&mut rng))),
            );
        }
        row.extend((0..n).map(|_| format!("{tau}")));
        row.extend(
            p.rpy
                .iter()
                .map(|a| format!("{:.12}", a + na.sample(&mut rng))),
        );
        row.extend(p.to_vector().iter().map(|v| format!("{v:.12}")));
        out += &(row.join(",") + "\n");
    }
    out
}
