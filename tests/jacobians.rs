//! Property tests of every analytic pose Jacobian in sheave (`docs/kinematics.md`, "How the Jacobians are tested").
//!
//! For each of the three reference robots, on random valid poses, the analytic
//! pose-Jacobian rows are compared with central finite differences:
//!
//! - per cable, through `sheave_model::Cable`: cable length, swivel angle (pulley
//!   robots), straight segment `|a - b|`, wrap angle `beta`;
//! - per built-in channel, through `Channel::predict`: `cable_length`, `swivel_angle`,
//!   `laser_length`, `ahrs_roll`, `ahrs_pitch`, `ahrs_yaw`; each channel's static
//!   `Builtin` lowering and a context shared by every channel must give the same value
//!   and row as a fresh context.
//!
//! Every property test runs 2,000 random poses (at least 1,000 by design);
//! `PROPTEST_CASES` raises it.
//!
//! # Pose boxes
//! Poses are drawn uniformly in a box around each robot's home pose; every box keeps
//! every cable's geometry defined with a wide margin (test `boxes_stay_inside_workspace`
//! proves it: no anchor within `MIN_AXIS_DISTANCE` of a swivel axis, no straight segment
//! shorter than `MIN_STRAIGHT`). "Workspace" here is the kinematic one (the pulley model is
//! defined), not the wrench-feasible one.
//!
//! | robot     | home                  | position   | roll, pitch, yaw |
//! |-----------|-----------------------|------------|------------------|
//! | IRMA4U    | (0, 0, 0.6, 0, 0, 0)  | +-0.3 m    | +-0.2 rad        |
//! | IPAnema 3 | (0, 0, 0, 0, 0, 0)    | +-1.0 m    | +-0.3 rad        |
//! | RoboCrane | (0, 0, 1.5, 0, 0, 0)  | +-0.5 m    | +-0.3 rad        |
//!
//! Pitch stays far from +-pi/2, so roll-pitch-yaw is regular everywhere in the boxes.
//!
//! # Step and tolerance
//! Central differences `(f(x + h e_k) - f(x - h e_k)) / 2h` have a truncation error of
//! `h^2/6 |f'''|` and a rounding error of about `eps |f| / h` (plus the few-ulp error of
//! evaluating `f`). Here `|f| <= 12` (m or rad), and `|f'''|` is bounded by about
//! `|a'| / L^2` with the platform-anchor arm `|a'| <= 1 m` and the smallest relevant
//! distance `L` (distance to the swivel axis, straight segment) above 0.3 m in every box,
//! so `|f'''| <~ 20`. With `h = 1e-5` (m or rad, near `eps^(1/3)`, which balances the two):
//! truncation `<= 1e-10 / 6 * 20 ~ 3e-10`, rounding `<= 2.2e-16 * 12 / 1e-5 ~ 3e-10`.
//! The test accepts component `k` when
//! `|J_k - J_fd,k| <= ATOL + RTOL * |J|` with `ATOL = 1e-8` and `RTOL = 1e-7`
//! (`|J|` the Euclidean norm of the analytic row, about 1 here): some 30 times the
//! expected error, and 1e5-1e7 times below the error of any real mistake (a sign flip, a
//! missing term, a wrong rate axis changes a component by O(|J|) ~ 1e-2 to 1). The
//! worst observed `error / tolerance` is printed (`--nocapture`); it was about 2.5e-3
//! (IPAnema 3, the longest cables) and 5e-4 (IRMA4U, RoboCrane), i.e. errors of 3e-11
//! to 3e-10, as estimated.
//! The sanity tests at the end show that deliberately wrong Jacobians fail.
//!
//! Angular quantities (swivel angle, AHRS angles) are differenced with the difference
//! wrapped to (-pi, pi], so a swivel angle crossing +-pi does not produce a 2 pi jump.

use nalgebra::Vector6;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};
use sheave::model::jacobian_check::{self, Tolerance};
use sheave::model::{Cable, FrameAnchor, GeometryError, rpy_from_rotation};
use sheave::prelude::*;
use std::cell::Cell;
use std::sync::LazyLock;

/// Finite-difference step (m for positions, rad for angles); see the module docs.
const H: f64 = 1e-5;
/// Absolute tolerance on a Jacobian component.
const ATOL: f64 = 1e-8;
/// Tolerance relative to the norm of the analytic row.
const RTOL: f64 = 1e-7;
/// Smallest distance (m) of a platform anchor from a swivel axis inside the boxes.
const MIN_AXIS_DISTANCE: f64 = 0.3;
/// Shortest straight cable segment (m) inside the boxes.
const MIN_STRAIGHT: f64 = 0.3;

/// Cases per test: 2,000 (at least 1,000 by design), more when `PROPTEST_CASES`
/// asks for more.
fn cases() -> u32 {
    Config::default().cases.max(2000)
}

fn load(file: &str) -> Robot {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    Robot::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A robot with the box of poses its tests sample.
struct Subject {
    robot: Robot,
    /// Half-widths of the box around `robot.home`: x, y, z (m), roll, pitch, yaw (rad).
    half: [f64; 6],
}

static IRMA4U: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("irma4u.toml"),
    half: [0.3, 0.3, 0.3, 0.2, 0.2, 0.2],
});
static IPANEMA3: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("ipanema3.toml"),
    half: [1.0, 1.0, 1.0, 0.3, 0.3, 0.3],
});
static ROBOCRANE: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("robocrane.toml"),
    half: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3],
});

impl Subject {
    fn pose_strategy(&self) -> impl Strategy<Value = PoseVector> + use<> {
        let home = self.robot.home().to_vector();
        let half = Vector6::from_row_slice(&self.half);
        proptest::array::uniform6(-1.0f64..=1.0)
            .prop_map(move |u| home + half.component_mul(&Vector6::from_row_slice(&u)))
    }

    /// Runs `check` on `cases()` random poses of the box; `Err` on the first failure.
    fn run(
        &self,
        check: impl Fn(&PoseVector) -> Result<(), TestCaseError>,
    ) -> Result<(), TestError<PoseVector>> {
        let config = Config {
            cases: cases(),
            // Failures print the shrunk pose; no regression files in the source tree.
            failure_persistence: None,
            ..Config::default()
        };
        TestRunner::new(config).run(&self.pose_strategy(), |x| check(&x))
    }

    /// As [`Subject::run`], panicking on failure and printing the worst error ratio.
    fn check_all(&self, what: &str, check: impl Fn(&PoseVector) -> Result<(), TestCaseError>) {
        WORST.with(|w| w.set(0.0));
        if let Err(e) = self.run(check) {
            panic!("{} {what}: {e}", self.robot.name());
        }
        let worst = WORST.with(|w| w.get());
        println!(
            "{} {what}: {} cases, worst |J - J_fd| / tolerance = {worst:.2e}",
            self.robot.name(),
            cases()
        );
    }
}

thread_local! {
    /// Worst `error / tolerance` seen by [`compare`] on this thread (one test per thread).
    static WORST: Cell<f64> = const { Cell::new(0.0) };
}

/// The oracle: sheave's public checker ([`sheave::model::jacobian_check`]) with the
/// step and tolerances of the module docs.
const TOLERANCE: Tolerance = Tolerance {
    step: H,
    atol: ATOL,
    rtol: RTOL,
};

/// Central differences of `f` at `x`, differences wrapped to (-pi, pi] for angles.
fn central_difference(
    f: impl Fn(&PoseVector) -> Result<f64, String>,
    x: &PoseVector,
    angle: bool,
) -> Result<[f64; 6], String> {
    jacobian_check::central_difference(f, x, H, angle)
}

/// `Ok` when every component of `analytic` matches `fd` within the tolerance.
fn compare(analytic: &[f64; 6], fd: &[f64; 6]) -> Result<(), String> {
    let worst = jacobian_check::compare(analytic, fd, &TOLERANCE)
        .map_err(|m| format!("{m}\n  analytic row {analytic:?}\n  fd row       {fd:?}"))?;
    WORST.with(|w| w.set(w.get().max(worst)));
    Ok(())
}

fn fail(what: String) -> TestCaseError {
    TestCaseError::fail(what)
}

/// Every cable of the robot evaluates at `x` and at every `x +- H e_k`.
fn defined_around(robot: &Robot, x: &PoseVector) -> bool {
    let ok = |x: &PoseVector| {
        let f = sheave::model::PoseFrame::new(x);
        robot.cables().iter().all(|c| c.evaluate(&f).is_ok())
    };
    ok(x)
        && (0..6).all(|k| {
            let (mut xp, mut xm) = (*x, *x);
            xp[k] += H;
            xm[k] -= H;
            ok(&xp) && ok(&xm)
        })
}

/// A per-cable kinematic quantity with its analytic pose-Jacobian row.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Quantity {
    Length,
    Swivel,
    Straight,
    Wrap,
}

impl Quantity {
    /// Value and row; `None` where the quantity does not exist (swivel of a point anchor).
    fn eval(self, cable: &Cable, x: &PoseVector) -> Result<Option<(f64, [f64; 6])>, GeometryError> {
        match self {
            Quantity::Length => cable.length_and_jacobian(x).map(Some),
            Quantity::Swivel => cable.swivel_and_jacobian(x),
            Quantity::Straight => cable.straight_and_jacobian(x).map(Some),
            Quantity::Wrap => cable.wrap_and_jacobian(x).map(Some),
        }
    }

    fn is_angle(self) -> bool {
        self == Quantity::Swivel
    }
}

/// Checks one cable quantity of every cable at `x` with the analytic row `row_of`.
fn check_quantity_with(
    robot: &Robot,
    q: Quantity,
    x: &PoseVector,
    row_of: &dyn Fn(&Cable, &PoseVector) -> Option<[f64; 6]>,
) -> Result<(), TestCaseError> {
    prop_assume!(defined_around(robot, x));
    for cable in robot.cables() {
        let is_pulley = matches!(cable.anchor, FrameAnchor::SwivelPulley(_));
        let value = q
            .eval(cable, x)
            .map_err(|e| fail(format!("{q:?}, cable {}: {e}", cable.index)))?;
        let Some((v, _)) = value else {
            // Only a point anchor lacks a swivel angle.
            prop_assert!(
                q == Quantity::Swivel && !is_pulley,
                "{q:?} of cable {} missing",
                cable.index
            );
            continue;
        };
        prop_assert!(v.is_finite(), "{q:?} of cable {} = {v}", cable.index);
        if q == Quantity::Swivel {
            prop_assert!(is_pulley, "a point anchor reports a swivel angle");
            prop_assert!(
                v > -std::f64::consts::PI && v <= std::f64::consts::PI,
                "swivel angle {v} not in (-pi, pi]"
            );
        }
        let analytic = row_of(cable, x).expect("value exists, so the row does");
        let fd = central_difference(
            |y| {
                q.eval(cable, y)
                    .map_err(|e| e.to_string())
                    .map(|s| s.expect("exists at x, exists nearby").0)
            },
            x,
            q.is_angle(),
        )
        .map_err(fail)?;
        compare(&analytic, &fd)
            .map_err(|m| fail(format!("{q:?} of cable {}: {m}", cable.index)))?;
    }
    Ok(())
}

fn check_quantity(robot: &Robot, q: Quantity, x: &PoseVector) -> Result<(), TestCaseError> {
    check_quantity_with(robot, q, x, &|c, y| {
        q.eval(c, y).ok().flatten().map(|(_, r)| r)
    })
}

/// The built-in channels of one kind for a robot.
fn channels_of(robot: &Robot, kind: &str) -> Vec<Box<dyn Channel>> {
    let cables = 1..=robot.cable_count();
    let pulleys = cables
        .clone()
        .filter(|&c| matches!(robot.cables()[c - 1].anchor, FrameAnchor::SwivelPulley(_)));
    match kind {
        "cable_length" => cables
            .map(|cable| Box::new(CableLength { cable }) as Box<dyn Channel>)
            .collect(),
        "swivel_angle" => pulleys
            .map(|cable| Box::new(SwivelAngle { cable }) as Box<dyn Channel>)
            .collect(),
        "laser_length" => cables
            .map(|cable| {
                // The robot file's offset where a laser is fitted (IPAnema 3), else an explicit one.
                let fitted = robot.cables()[cable - 1].sensors.laser.is_some();
                let offset = if fitted { None } else { Some(0.25) };
                Box::new(LaserLength { cable, offset }) as Box<dyn Channel>
            })
            .collect(),
        "ahrs_roll" => vec![Box::new(AhrsRoll {})],
        "ahrs_pitch" => vec![Box::new(AhrsPitch {})],
        "ahrs_yaw" => vec![Box::new(AhrsYaw {})],
        _ => unreachable!("{kind}"),
    }
}

fn predict(robot: &Robot, ch: &dyn Channel, x: &PoseVector) -> Result<(f64, [f64; 6]), EvalError> {
    let mut cache = vec![None; robot.cable_count()];
    let mut ctx = EvalContext::new(robot, x, &mut cache);
    ch.predict(&mut ctx)
}

/// Checks every channel of `kind` at `x` through `Channel::predict`.
fn check_channels(robot: &Robot, kind: &str, x: &PoseVector) -> Result<(), TestCaseError> {
    prop_assume!(defined_around(robot, x));
    let channels = channels_of(robot, kind);
    prop_assert!(!channels.is_empty());
    // One context shared by every channel, evaluated in order, as a solve does.
    let mut shared_cache = vec![None; robot.cable_count()];
    let mut shared = EvalContext::new(robot, x, &mut shared_cache);
    let all = channels_of(robot, "cable_length");
    for ch in &channels {
        let label = ch.label();
        // `Channel::check` (is the sensor fitted?) is not the subject: RoboCrane has no
        // AHRS and IPAnema 3 no swivel encoders, but the predictions exist and are tested.
        let (h, analytic) =
            predict(robot, ch.as_ref(), x).map_err(|e| fail(format!("{label}: {e}")))?;
        prop_assert!(
            h.is_finite() && analytic.iter().all(|v| v.is_finite()),
            "{label}: non-finite"
        );
        let angle = ch.residual_kind() == ResidualKind::Angle;
        let fd = central_difference(
            |y| {
                predict(robot, ch.as_ref(), y)
                    .map(|p| p.0)
                    .map_err(|e| e.to_string())
            },
            x,
            angle,
        )
        .map_err(fail)?;
        compare(&analytic, &fd).map_err(|m| fail(format!("{label}: {m}")))?;

        // The static lowering used inside solves gives bit-identical results.
        let b = ch
            .builtin(robot)
            .ok_or_else(|| fail(format!("{label}: no builtin lowering")))?;
        let mut cache = vec![None; robot.cable_count()];
        let mut ctx = EvalContext::new(robot, x, &mut cache);
        let lowered = b
            .predict(&mut ctx)
            .map_err(|e| fail(format!("{label}: {e}")))?;
        prop_assert_eq!(
            lowered,
            (h, analytic),
            "{}: builtin lowering differs",
            &label
        );

        // The cable-state cache shared between channels changes nothing: touch every
        // cable first (through the length channels), then predict this channel.
        for other in &all {
            other
                .predict(&mut shared)
                .map_err(|e| fail(e.to_string()))?;
        }
        let cached = ch
            .predict(&mut shared)
            .map_err(|e| fail(format!("{label}: {e}")))?;
        prop_assert_eq!(
            cached,
            (h, analytic),
            "{}: cached evaluation differs",
            &label
        );

        // AHRS channels predict the roll-pitch-yaw of R (`docs/kinematics.md`).
        if kind.starts_with("ahrs_") {
            let rpy = rpy_from_rotation(&Pose::from_vector(x).rotation());
            let axis = ["ahrs_roll", "ahrs_pitch", "ahrs_yaw"]
                .iter()
                .position(|k| *k == kind)
                .unwrap();
            let d = wrap_angle(h - rpy[axis]).abs();
            prop_assert!(
                d < 1e-12,
                "{}: predicts {} but R has {}",
                &label,
                h,
                rpy[axis]
            );
        }
    }
    Ok(())
}

/// The kinematic and channel suites of one robot.
macro_rules! robot_suite {
    ($m:ident, $subject:expr, pulleys: $pulleys:expr) => {
        mod $m {
            use super::*;

            fn subject() -> &'static Subject {
                &$subject
            }

            fn quantity(q: Quantity) {
                let s = subject();
                s.check_all(&format!("{q:?}"), |x| check_quantity(&s.robot, q, x));
            }

            fn channel(kind: &str) {
                let s = subject();
                s.check_all(kind, |x| check_channels(&s.robot, kind, x));
            }

            #[test]
            fn cable_length_rows() {
                quantity(Quantity::Length);
            }

            #[test]
            fn swivel_angle_rows() {
                quantity(Quantity::Swivel);
            }

            #[test]
            fn straight_segment_rows() {
                quantity(Quantity::Straight);
            }

            #[test]
            fn wrap_angle_rows() {
                quantity(Quantity::Wrap);
            }

            #[test]
            fn channel_cable_length() {
                channel("cable_length");
            }

            #[test]
            fn channel_swivel_angle() {
                if $pulleys {
                    channel("swivel_angle");
                } else {
                    // A point-anchor robot has no swivel angles: the channel is refused.
                    let s = subject();
                    for c in 1..=s.robot.cable_count() {
                        assert!(SwivelAngle { cable: c }.check(&s.robot).is_err());
                    }
                }
            }

            #[test]
            fn channel_laser_length() {
                channel("laser_length");
            }

            #[test]
            fn channel_ahrs_roll() {
                channel("ahrs_roll");
            }

            #[test]
            fn channel_ahrs_pitch() {
                channel("ahrs_pitch");
            }

            #[test]
            fn channel_ahrs_yaw() {
                channel("ahrs_yaw");
            }
        }
    };
}

robot_suite!(irma4u, IRMA4U, pulleys: true);
robot_suite!(ipanema3, IPANEMA3, pulleys: true);
robot_suite!(robocrane, ROBOCRANE, pulleys: false);

/// The boxes are inside the kinematic workspace, with the margins the tolerance
/// argument assumes: corners and 20,000 random poses per robot.
#[test]
fn boxes_stay_inside_workspace() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for s in [&*IRMA4U, &*IPANEMA3, &*ROBOCRANE] {
        let home = s.robot.home().to_vector();
        let mut poses: Vec<PoseVector> = (0..64)
            .map(|m| {
                PoseVector::from_fn(|k, _| {
                    home[k] + if m >> k & 1 == 1 { 1.0 } else { -1.0 } * s.half[k]
                })
            })
            .collect();
        poses.extend((0..20_000).map(|_| {
            PoseVector::from_fn(|k, _| home[k] + rng.random_range(-1.0..=1.0) * s.half[k])
        }));
        let (mut min_axis, mut min_straight) = (f64::INFINITY, f64::INFINITY);
        for x in &poses {
            let frame = sheave::model::PoseFrame::new(x);
            for c in s.robot.cables() {
                let (st, _) = c
                    .evaluate(&frame)
                    .unwrap_or_else(|e| panic!("{}: {e} at {x:?}", s.robot.name()));
                min_straight = min_straight.min(st.straight_length);
                if let FrameAnchor::SwivelPulley(p) = &c.anchor {
                    let rho = frame.point(&c.platform_anchor).0 - p.d;
                    min_axis = min_axis.min((rho - p.k * p.k.dot(&rho)).norm());
                }
            }
        }
        println!(
            "{}: min axis distance {min_axis:.3} m, min straight {min_straight:.3} m",
            s.robot.name()
        );
        assert!(
            min_axis >= MIN_AXIS_DISTANCE,
            "{}: {min_axis}",
            s.robot.name()
        );
        assert!(
            min_straight >= MIN_STRAIGHT,
            "{}: {min_straight}",
            s.robot.name()
        );
    }
}

// ---- The tests can fail: deliberately wrong Jacobians are caught. ----

/// Flipping the sign of any single component of size above 1e-4 of any analytic row
/// (cable quantities and channels, every cable, three robots, at home and at a corner
/// of the box) is rejected by the comparison.
#[test]
fn comparison_rejects_sign_flips() {
    let mut caught = 0;
    for s in [&*IRMA4U, &*IPANEMA3, &*ROBOCRANE] {
        let home = s.robot.home().to_vector();
        let corner = home + Vector6::from_row_slice(&s.half) * 0.9;
        for x in [home, corner] {
            let mut rows: Vec<(String, [f64; 6], [f64; 6])> = Vec::new();
            for c in s.robot.cables() {
                for q in [
                    Quantity::Length,
                    Quantity::Swivel,
                    Quantity::Straight,
                    Quantity::Wrap,
                ] {
                    if let Some((_, row)) = q.eval(c, &x).unwrap() {
                        let fd = central_difference(
                            |y| Ok(q.eval(c, y).unwrap().unwrap().0),
                            &x,
                            q.is_angle(),
                        )
                        .unwrap();
                        rows.push((format!("{q:?} {}", c.index), row, fd));
                    }
                }
            }
            for kind in [
                "cable_length",
                "swivel_angle",
                "laser_length",
                "ahrs_roll",
                "ahrs_pitch",
                "ahrs_yaw",
            ] {
                for ch in channels_of(&s.robot, kind) {
                    let (_, row) = predict(&s.robot, ch.as_ref(), &x).unwrap();
                    let angle = ch.residual_kind() == ResidualKind::Angle;
                    let fd = central_difference(
                        |y| Ok(predict(&s.robot, ch.as_ref(), y).unwrap().0),
                        &x,
                        angle,
                    )
                    .unwrap();
                    rows.push((ch.label(), row, fd));
                }
            }
            for (name, row, fd) in rows {
                compare(&row, &fd).unwrap_or_else(|m| {
                    panic!("{} {name}: the correct row fails: {m}", s.robot.name())
                });
                for k in 0..6 {
                    if row[k].abs() > 1e-4 {
                        let mut wrong = row;
                        wrong[k] = -wrong[k];
                        assert!(
                            compare(&wrong, &fd).is_err(),
                            "{} {name}: sign flip of component {k} not caught",
                            s.robot.name()
                        );
                        caught += 1;
                    }
                }
            }
        }
    }
    assert!(caught > 300, "only {caught} flips tried");
}

/// A full property run with a plausible wrong Jacobian fails: the rotational part
/// built with the identity instead of the roll-pitch-yaw rate axes (a small-angle
/// shortcut), and, separately, the swivel row with its rotational part sign-flipped.
#[test]
fn property_run_fails_with_wrong_jacobians() {
    let s = &*IRMA4U;
    let small_angle = |c: &Cable, x: &PoseVector| -> Option<[f64; 6]> {
        let frame = sheave::model::PoseFrame::new(x);
        let (st, off) = c.evaluate(&frame).ok()?;
        let og = off.cross(&st.length_gradient);
        let g = st.length_gradient;
        Some([g.x, g.y, g.z, og.x, og.y, og.z])
    };
    let result = s.run(|x| check_quantity_with(&s.robot, Quantity::Length, x, &small_angle));
    assert!(
        matches!(result, Err(TestError::Fail(..))),
        "small-angle rate axes not caught: {result:?}"
    );

    let flipped = |c: &Cable, x: &PoseVector| -> Option<[f64; 6]> {
        let (_, mut row) = c.swivel_and_jacobian(x).ok()??;
        row[3..].iter_mut().for_each(|v| *v = -*v);
        Some(row)
    };
    let result = s.run(|x| check_quantity_with(&s.robot, Quantity::Swivel, x, &flipped));
    assert!(
        matches!(result, Err(TestError::Fail(..))),
        "sign flip not caught: {result:?}"
    );

    // And the correct rows pass the very same harness.
    assert!(
        s.run(|x| check_quantity(&s.robot, Quantity::Length, x))
            .is_ok()
    );
}

/// Angle differences are wrapped: a swivel angle jumping from pi to -pi between the two
/// evaluation points still differences to its true rate.
#[test]
fn angle_differences_are_wrapped() {
    use std::f64::consts::PI;
    let x = PoseVector::zeros();
    let f = |y: &PoseVector| Ok(wrap_angle(PI - 0.5 * H + 2.0 * y[0]));
    let d = central_difference(f, &x, true).unwrap();
    assert!((d[0] - 2.0).abs() < 1e-6, "{d:?}");
    let plain = central_difference(f, &x, false).unwrap();
    assert!(
        plain[0].abs() > 1e4,
        "the jump is there without wrapping: {plain:?}"
    );
}
