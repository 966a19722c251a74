//! Extension point: an error model defined outside the library. This file is both a
//! test and the example to copy: an exponential tension envelope
//! `e = floor + amplitude * exp(-tau / tau0)`, registered with `#[typetag::serde]`,
//! loaded from TOML and used to estimate.

#[path = "common_data.rs"]
mod common_data;
use common_data::*;
use serde::{Deserialize, Serialize};
use sheave::prelude::*;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Exponential {
    floor: f64,
    amplitude: f64,
    tau0: f64,
}

#[typetag::serde(name = "exponential")]
impl ErrorModel for Exponential {
    fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError> {
        let tau = aux.ok_or(ErrorModelError::MissingAux {
            model: "exponential",
        })?;
        Ok(self.floor + self.amplitude * (-tau.max(0.0) / self.tau0).exp())
    }
    fn validate(&self) -> Result<(), Error> {
        if self.floor > 0.0 && self.tau0 > 0.0 && self.amplitude >= 0.0 {
            Ok(())
        } else {
            // Unplaced: the loader places it at the channel's `error` entry.
            Err(Error::unplaced(
                "exponential: need floor > 0, tau0 > 0, amplitude >= 0",
                "give a positive `floor` and `tau0` and a non-negative `amplitude`",
            ))
        }
    }
}

fn model_text() -> String {
    let mut s = String::from("robot = \"irma4u\"\n");
    for c in 1..=4 {
        s += &format!(
            "[[channel]]\nmeasure = {{ type = \"cable_length\", cable = {c} }}\nerror = {{ type = \"exponential\", floor = 0.001, amplitude = 0.01, tau0 = 40.0 }}\n"
        );
        s += &format!(
            "[[channel]]\nmeasure = {{ type = \"swivel_angle\", cable = {c} }}\nerror = {{ type = \"exponential\", floor = 0.0005, amplitude = 0.01, tau0 = 40.0 }}\n"
        );
    }
    for a in ["roll", "pitch", "yaw"] {
        s += &format!(
            "[[channel]]\nmeasure = {{ type = \"ahrs_{a}\" }}\nerror = {{ type = \"constant\", std = 0.005 }}\n"
        );
    }
    s
}

#[test]
fn user_error_model_loads_and_weights_residuals() {
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let set = ChannelSet::from_toml_str(&model_text(), "exp.toml", &robot).unwrap();
    // The weight is 1/e^2 of the user's envelope.
    let (w, t) = set.specs[0].error.weight_and_tolerance(Some(40.0)).unwrap();
    let e = 0.001 + 0.01 * (-1.0f64).exp();
    assert!((t - e).abs() < 1e-15 && (w - 1.0 / (e * e)).abs() < 1e-6 * w);

    let poses = path(&robot, 200, [0.25, 0.25, 0.04, 0.02, 0.02, 0.1]);
    let text = csv(&robot, &poses, 0.001, 0.002, 0.003, 40.0, 11);
    let data = Dataset::from_csv_str(&text, "exp.csv").unwrap();
    let est = Estimator::new(robot, set);
    let s = Summary::of(&est.estimate(&data).unwrap());
    assert_eq!(s.converged, 1.0, "{s:?}");
    assert!(s.pos_err_mean.unwrap() < 0.01, "{s:?}");
}

#[test]
fn invalid_user_parameters_are_reported() {
    let robot = Robot::load(repo("robots/irma4u.toml")).unwrap();
    let bad = model_text().replacen("tau0 = 40.0", "tau0 = -1.0", 1);
    let e = ChannelSet::from_toml_str(&bad, "exp.toml", &robot).unwrap_err();
    assert_eq!(e.location.key(), Some("channel[1]"));
    assert!(e.message.contains("tau0 > 0"), "{e}");
    // The model's check is placed at the entry's `error` (line 4 of the file, after
    // `measure` on line 3), whatever its message says, and keeps the model's hint.
    assert_eq!(e.location.line(), Some(4), "{e}");
    assert_eq!(e.location.column(), Some(9), "{e}");
    assert!(e.hint.contains("positive `floor` and `tau0`"), "{e}");
    assert_eq!(e.to_string().lines().count(), 1, "{e}");
}
