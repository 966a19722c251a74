//! Recovery: data made with a known tension-dependent noise envelope are fitted back to
//! coefficients close to the truth.
//!
//! Noise is uniform in [-e(tau), e(tau)]. With n samples in a bin, the bin's peak |error|
//! falls short of the envelope by e/(n + 1) on average (the expected maximum of n
//! uniform draws), and it is located at the peak sample's own tension, so the fit is
//! biased low by about 1/(n + 1) and scatters by about as much. With 60,000 samples
//! over 160 one-newton bins (n ~ 375), that is ~0.3 %: a 3 % tolerance on each
//! coefficient is tight enough to catch a wrong model or unit, loose enough for the
//! sampling scatter.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sheave_estimate::Dataset;
use sheave_identify::{Options, Quantity, error_samples, identify};
use sheave_model::{Pose, Robot};

fn robot() -> Robot {
    Robot::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/irma4u.toml"
    ))
    .unwrap()
}

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn fits_recover_the_true_envelopes() {
    let robot = robot();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let n = 60_000;
    let lin = |tau: f64| 0.006 - 2.5e-5 * tau; // m
    let inv = |tau: f64| 0.15 / tau + 0.004; // rad
    let mut text = String::from(
        "t,l_1,l_2,l_3,l_4,sigma_1,sigma_2,sigma_3,sigma_4,tau_1,tau_2,tau_3,tau_4,roll,pitch,yaw,gt_x,gt_y,gt_z,gt_roll,gt_pitch,gt_yaw\n",
    );
    for k in 0..n {
        let p = Pose::new(
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(0.55..0.65),
            rng.random_range(-0.03..0.03),
            rng.random_range(-0.03..0.03),
            rng.random_range(-0.2..0.2),
        );
        let st = robot.inverse_kinematics(&p).unwrap();
        let tau: Vec<f64> = (0..4).map(|_| rng.random_range(20.0..180.0)).collect();
        let mut row = vec![format!("{}", k as f64 * 0.01)];
        for c in 0..4 {
            row.push(format!(
                "{:.12}",
                st[c].length + lin(tau[c]) * rng.random_range(-1.0..=1.0)
            ));
        }
        for c in 0..4 {
            row.push(format!(
                "{:.12}",
                st[c].swivel_angle.unwrap() + inv(tau[c]) * rng.random_range(-1.0..=1.0)
            ));
        }
        row.extend(tau.iter().map(|t| format!("{t:.6}")));
        // AHRS with constant offsets only: zero spread.
        row.extend(
            [0.001, -0.002, 0.003]
                .iter()
                .zip(p.rpy.iter())
                .map(|(o, a)| format!("{:.12}", a + o)),
        );
        row.extend(p.to_vector().iter().map(|v| format!("{v:.12}")));
        text += &(row.join(",") + "\n");
    }
    let data = Dataset::from_csv_str(&text, "recovery.csv").unwrap();
    let rows: Vec<usize> = (0..data.len()).collect();
    let models = identify(
        error_samples(&robot, &data, &rows).unwrap(),
        &Options::default(),
    );
    assert_eq!(models.len(), 11);
    for m in &models {
        match m.samples.quantity {
            Quantity::CableLength => {
                let f = m.linear.as_ref().unwrap();
                assert!(
                    close(f.coefficients[0], 0.006, 0.03)
                        && close(f.coefficients[1], -2.5e-5, 0.03),
                    "{}: {:?}",
                    m.samples.label,
                    f
                );
                assert!(f.r2 > 0.99, "{f:?}");
                // The wrong model fits worse.
                assert!(m.inverse.as_ref().unwrap().rmse > f.rmse);
            }
            Quantity::SwivelAngle => {
                let f = m.inverse.as_ref().unwrap();
                assert!(
                    close(f.coefficients[0], 0.15, 0.03) && close(f.coefficients[1], 0.004, 0.03),
                    "{}: {:?}",
                    m.samples.label,
                    f
                );
                assert!(m.linear.as_ref().unwrap().rmse > f.rmse);
                // A uniform error of half-width e has standard deviation e / sqrt(3).
                assert!(m.std > 0.0);
            }
            Quantity::Ahrs(_) => assert!(m.std < 1e-12, "constant AHRS offsets have zero spread"),
            Quantity::Laser | Quantity::User => panic!("no laser or user column in this dataset"),
        }
    }
}

#[test]
fn missing_ground_truth_is_an_error() {
    let data = Dataset::from_csv_str("t,l_1,tau_1\n0,1.8,50\n", "nogt.csv").unwrap();
    let e = error_samples(&robot(), &data, &[0]).unwrap_err();
    assert!(e.to_string().contains("gt_x"), "{e}");
}

#[test]
fn laser_channels_are_identified_through_the_estimator_channel() {
    // IPAnema 3's lasers: readings = straight segment - offset + a known error; the
    // samples must return exactly that error, with the tension alongside.
    let robot = Robot::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/ipanema3.toml"
    ))
    .unwrap();
    let n = robot.cable_count();
    let mut head = String::from("t");
    for i in 1..=n {
        head += &format!(",laser_{i},tau_{i}");
    }
    head += ",gt_x,gt_y,gt_z,gt_roll,gt_pitch,gt_yaw\n";
    let mut text = head;
    let mut want = vec![Vec::new(); n];
    for k in 0..40 {
        let s = k as f64;
        let x = sheave_model::PoseVector::from_column_slice(&[
            0.2 * (0.1 * s).sin(),
            0.1 * (0.13 * s).cos(),
            0.05 * (0.07 * s).sin(),
            0.01 * (0.2 * s).sin(),
            0.0,
            0.02 * (0.05 * s).cos(),
        ]);
        text += &format!("{}", 0.01 * s);
        for (i, c) in robot.cables().iter().enumerate() {
            let (straight, _) = c.straight_and_jacobian(&x).unwrap();
            let offset = c.sensors.laser.as_ref().unwrap().offset;
            let e = 1e-4 * ((1.3 * s + i as f64).sin());
            want[i].push(e);
            text += &format!(",{},{}", straight - offset + e, 50.0 + s);
        }
        text += &format!(",{},{},{},{},{},{}\n", x[0], x[1], x[2], x[3], x[4], x[5]);
    }
    let data = Dataset::from_csv_str(&text, "lasers.csv").unwrap();
    let rows: Vec<usize> = (0..data.len()).collect();
    let samples = error_samples(&robot, &data, &rows).unwrap();
    assert_eq!(samples.len(), n);
    for (i, s) in samples.iter().enumerate() {
        assert_eq!(s.quantity, Quantity::Laser);
        assert_eq!(s.label, format!("laser_{}", i + 1));
        assert_eq!(s.tau.len(), 40);
        for (got, e) in s.signed.iter().zip(&want[i]) {
            assert!((got - e).abs() < 1e-9, "{}: {got} vs {e}", s.label);
        }
    }
}
