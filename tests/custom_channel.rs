//! Extension point: a channel defined outside the library. This file is both a test
//! and the example to copy: a laser altimeter on the platform that measures the
//! height of a platform point, registered with `#[typetag::serde]`, loaded from an
//! error-model TOML beside the built-in channels and fused by the estimator.

#[path = "common_data.rs"]
mod common_data;
use common_data::*;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave::estimate::jacobian_check::{Tolerance, check_channel};
use sheave::prelude::*;

/// Height (world z) of a platform point, column `altimeter`.
#[derive(Debug, Serialize, Deserialize)]
struct Altimeter {
    /// Where the altimeter sits on the platform (m, platform frame).
    mount: [f64; 3],
}

#[typetag::serde(name = "altimeter")]
impl Channel for Altimeter {
    fn label(&self) -> String {
        "altimeter".into()
    }
    fn measurement_column(&self) -> String {
        "altimeter".into()
    }
    fn check(&self, _robot: &Robot) -> Result<(), Error> {
        Ok(())
    }
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
        let (a, offset) = ctx.frame().point(&Vector3::from(self.mount));
        Ok((a.z, ctx.row(&Vector3::z(), &offset)))
    }
}

const MODEL: &str = r#"
robot = "irma4u"
[[channel]]
measure = { type = "cable_length", cable = 1 }
error = { type = "constant", std = 0.002 }
[[channel]]
measure = { type = "cable_length", cable = 2 }
error = { type = "constant", std = 0.002 }
[[channel]]
measure = { type = "cable_length", cable = 3 }
error = { type = "constant", std = 0.002 }
[[channel]]
measure = { type = "cable_length", cable = 4 }
error = { type = "constant", std = 0.002 }
[[channel]]
measure = { type = "swivel_angle", cable = 1 }
error = { type = "constant", std = 0.005 }
[[channel]]
measure = { type = "swivel_angle", cable = 3 }
error = { type = "constant", std = 0.005 }
[[channel]]
measure = { type = "altimeter", mount = [0.05, 0.0, 0.0] }
error = { type = "constant", std = 0.0005 }
"#;

#[test]
fn user_channel_loads_from_toml_and_is_fused() {
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let set = ChannelSet::from_toml_str(MODEL, "custom.toml", &robot).unwrap();
    assert_eq!(set.specs[6].channel.label(), "altimeter");
    assert!(
        set.specs[6].channel.builtin(&robot).is_none(),
        "a user channel is dispatched through the trait"
    );

    // A dataset from inverse kinematics, with the altimeter column added.
    let poses = path(&robot, 100, [0.2, 0.2, 0.04, 0.02, 0.02, 0.1]);
    let base = csv(&robot, &poses, 0.0, 0.0, 0.0, 60.0, 3);
    let mut text = String::new();
    for (k, line) in base.lines().enumerate() {
        text += line;
        if k == 0 {
            text += ",altimeter\n";
        } else {
            let p = poses[k - 1];
            text += &format!(
                ",{:.12}\n",
                p.transform_point(&Vector3::new(0.05, 0.0, 0.0)).z
            );
        }
    }
    let data = Dataset::from_csv_str(&text, "with-altimeter.csv").unwrap();
    // Noise-free data: switch off the residual-tolerance stop (T_i = e_i would accept
    // any pose within the error envelope) so the solve runs to the exact pose.
    let termination = Termination {
        residual_tolerance: false,
        ..Termination::default()
    };
    let solver = AnySolver::GaussNewton(GaussNewton {
        termination,
        covariance: false,
    });
    let est = Estimator::with_solver(robot.clone(), set, solver);
    let s = Summary::of(&est.estimate(&data).unwrap());
    assert_eq!(s.converged, 1.0, "{s:?}");
    assert!(s.pos_err_max.unwrap() < 1e-7, "{s:?}");
    assert!(s.ori_err_max.unwrap() < 1e-7, "{s:?}");

    // Its analytic Jacobian agrees with central differences.
    let ch = Altimeter {
        mount: [0.05, 0.02, -0.1],
    };
    let x = Pose::new(0.1, -0.1, 0.6, 0.05, -0.04, 0.3).to_vector();
    let worst = check_channel(&ch, &robot, &x, &Tolerance::default()).unwrap();
    assert!(worst < 1.0, "{worst}");
}

#[test]
fn unknown_channel_type_is_located() {
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let bad = MODEL.replace("\"altimeter\", mount", "\"altimetre\", mount");
    let e = ChannelSet::from_toml_str(&bad, "custom.toml", &robot).unwrap_err();
    assert_eq!(e.location.key(), Some("channel[7].measure"));
    assert_eq!(e.location.line(), Some(22), "{e}");
    assert!(e.message.contains("altimetre"), "{e}");
}
