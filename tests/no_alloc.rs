//! A solve allocates nothing (`docs/estimation.md`, "Real-time design"), with and
//! without effects (`docs/effects.md`).
//!
//! A counting `#[global_allocator]` wraps `std::alloc::System`. It counts allocations,
//! zeroed allocations, reallocations and deallocations in global atomics, but only on a
//! thread whose thread-local flag is armed, and only while it is armed; the measured
//! sections are serialised by a mutex, so the parallel test harness cannot mix counts.
//!
//! Measured: `Workspace::set` of every residual plus `Estimator::solve_in`, per sample,
//! with Gauss-Newton and Levenberg-Marquardt, on
//! - IRMA4U with the 11 channels of `models/irma4u-constant.toml` (4 cable lengths,
//!   4 swivel angles, AHRS roll, pitch, yaw), and
//! - IPAnema 3 with the 8 cable lengths of `models/ipanema3-lengths.toml`,
//!
//! measurements from inverse kinematics at random true poses, each solve started 1 cm
//! (random direction) and 0.5 deg (each angle, random sign) away from the truth. Every
//! solve must converge, iterate at least once and recover the true pose, so the zero
//! count cannot come from a solve that did nothing. The counter itself is shown to
//! count (`the_counter_counts`).

#![allow(unsafe_code)] // a global allocator is an `unsafe impl GlobalAlloc`

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sheave::model::CableState;
use sheave::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

/// Allocations, zeroed allocations and reallocations on armed threads.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
/// Deallocations on armed threads.
static DEALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
/// One measured section at a time.
static SERIAL: Mutex<()> = Mutex::new(());

thread_local! {
    /// Counting is on for this thread. `const` initialisation: reading it never allocates.
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

// SAFETY: every call is forwarded unchanged to `System`; the counters are atomics and
// the flag a const-initialised thread-local, neither of which allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if armed() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if armed() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if armed() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if armed() {
            DEALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with counting armed on this thread; returns its result and the
/// (allocations, deallocations) it made.
fn counted<R>(f: impl FnOnce() -> R) -> (R, usize, usize) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (a0, d0) = (
        ALLOCATIONS.load(Ordering::SeqCst),
        DEALLOCATIONS.load(Ordering::SeqCst),
    );
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    let (a1, d1) = (
        ALLOCATIONS.load(Ordering::SeqCst),
        DEALLOCATIONS.load(Ordering::SeqCst),
    );
    (r, a1 - a0, d1 - d0)
}

fn root(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The measurement of channel `label` at the true pose, from inverse kinematics.
fn measurement(label: &str, states: &[CableState], truth: &Pose) -> f64 {
    let cable = |prefix: &str| -> Option<usize> {
        label
            .strip_prefix(prefix)
            .and_then(|k| k.parse::<usize>().ok())
    };
    if let Some(k) = cable("l_") {
        states[k - 1].length
    } else if let Some(k) = cable("sigma_") {
        states[k - 1]
            .swivel_angle
            .expect("a swivel channel on a pulley")
    } else {
        match label {
            "roll" => truth.rpy.x,
            "pitch" => truth.rpy.y,
            "yaw" => truth.rpy.z,
            _ => panic!("no measurement for channel `{label}`"),
        }
    }
}

/// Tolerances `T_i` of a run.
#[derive(Clone, Copy, Debug)]
enum Tolerances {
    /// `T_i` far below the noise-free residuals: the solve iterates until the step or
    /// the gradient is negligible, which recovers the pose to ~1e-9.
    Tight,
    /// `T_i = e_i` (the paper): the solve may stop once every residual is within its
    /// expected error.
    Paper,
}

struct Run {
    robot: &'static str,
    model: &'static str,
    channels: usize,
    /// Half-widths of the box of true poses around home: position (m), angles (rad).
    box_position: f64,
    box_angle: f64,
}

const IRMA4U: Run = Run {
    robot: "robots/irma4u.toml",
    model: "models/irma4u-constant.toml",
    channels: 11,
    box_position: 0.1,
    box_angle: 0.1,
};
const IPANEMA3: Run = Run {
    robot: "robots/ipanema3.toml",
    model: "models/ipanema3-lengths.toml",
    channels: 8,
    box_position: 0.3,
    box_angle: 0.1,
};

const SAMPLES: usize = 200;

/// Solves `SAMPLES` samples; asserts zero allocations and deallocations in every
/// sample's `set` + `solve_in`, convergence, at least one iteration, and the recovered
/// pose. Returns the (mean, max) iterations.
fn run(run: &Run, solver: AnySolver, tolerances: Tolerances, seed: u64) -> (f64, u32) {
    let robot = Robot::load(root(run.robot)).unwrap();
    let set = ChannelSet::load(root(run.model), &robot).unwrap();
    assert_eq!(set.specs.len(), run.channels, "{}", run.model);
    let labels: Vec<String> = set.specs.iter().map(|s| s.channel.label()).collect();
    let weights: Vec<(f64, f64)> = set
        .specs
        .iter()
        .map(|s| s.error.weight_and_tolerance(None).unwrap())
        .collect();
    let want_covariance = match solver {
        AnySolver::GaussNewton(s) => s.covariance,
        AnySolver::LevenbergMarquardt(s) => s.covariance,
    };
    let name = match solver {
        AnySolver::GaussNewton(_) => "Gauss-Newton",
        AnySolver::LevenbergMarquardt(_) => "Levenberg-Marquardt",
    };
    let est = Estimator::with_solver(robot.clone(), set, solver);
    let mut ws = est.workspace();
    let home = robot.home().to_vector();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut z = vec![0.0; run.channels];
    let (mut iter_sum, mut iter_max) = (0u64, 0u32);
    for sample in 0..SAMPLES {
        let mut x_true = home;
        for k in 0..3 {
            x_true[k] += rng.random_range(-1.0..=1.0) * run.box_position;
            x_true[k + 3] += rng.random_range(-1.0..=1.0) * run.box_angle;
        }
        let truth = Pose::from_vector(&x_true);
        let states = robot.inverse_kinematics(&truth).unwrap();
        for (zk, label) in z.iter_mut().zip(&labels) {
            *zk = measurement(label, &states, &truth);
        }
        // Start 1 cm away in a random direction and 0.5 deg off in each angle.
        let dir = nalgebra::Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0)).normalize();
        let mut x0 = x_true;
        for k in 0..3 {
            x0[k] += 0.01 * dir[k];
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            x0[k + 3] += sign * 0.5_f64.to_radians();
        }

        let (report, allocs, frees) = counted(|| {
            for (k, &(w, e)) in weights.iter().enumerate() {
                let tol = match tolerances {
                    Tolerances::Tight => 1e-12,
                    Tolerances::Paper => e,
                };
                ws.set(k, z[k], w, tol);
            }
            est.solve_in(&mut ws, &x0)
        });
        let what = format!(
            "{} {name} (covariance {want_covariance}) {tolerances:?}, sample {sample}",
            robot.name()
        );
        assert_eq!(allocs, 0, "{what}: {allocs} heap allocations in one solve");
        assert_eq!(frees, 0, "{what}: {frees} heap deallocations in one solve");

        assert!(
            report.status.converged(),
            "{what}: {}",
            report.full_report()
        );
        assert!(report.iterations >= 1, "{what}: the solve did not iterate");
        if want_covariance {
            assert!(
                report.covariance.is_some() && report.rank == Some(6),
                "{what}: covariance asked for, not delivered"
            );
        }
        let got = Pose::from_vector(&report.pose);
        let (pe, oe) = (got.position_error(&truth), got.orientation_error(&truth));
        let (pmax, omax) = match tolerances {
            // Stopped by the step criterion (|dp| <= 1e-6 m, |d eps| <= 1e-6 rad), so the
            // remaining error is below the last step: ~1e-12 for Gauss-Newton's quadratic
            // convergence, up to ~1e-8 seen for Levenberg-Marquardt's damped steps.
            Tolerances::Tight => (1e-6, 1e-6),
            // Stopped once every residual is within e_i (1 mm to 4 mm, 0.2 deg to 0.6 deg):
            // the pose is closer than the start (1 cm; 0.5 deg on each angle, up to
            // 0.87 deg = 1.5e-2 rad in all), and the residuals at it really are within
            // e_i, checked below from inverse kinematics.
            Tolerances::Paper => (1e-2, 1.5e-2),
        };
        if let Tolerances::Paper = tolerances {
            let states = robot.inverse_kinematics(&got).unwrap();
            for (k, label) in labels.iter().enumerate() {
                let h = measurement(label, &states, &got);
                // Wrapped, as the estimator forms angle residuals (a no-op for lengths,
                // whose residuals are far below pi).
                let r = wrap_angle(h - z[k]).abs();
                let e = weights[k].1;
                if report.status == Status::ResidualsWithinTolerance {
                    assert!(r <= e, "{what}: residual of {label} {r:.3e} > T = {e:.3e}");
                }
            }
        }
        assert!(
            pe < pmax && oe < omax,
            "{what}: position error {pe:.3e} m, orientation error {oe:.3e} rad\n{}",
            report.full_report()
        );
        iter_sum += u64::from(report.iterations);
        iter_max = iter_max.max(report.iterations);
    }
    let mean = iter_sum as f64 / SAMPLES as f64;
    println!(
        "{} {name} (covariance {want_covariance}) {tolerances:?}: {SAMPLES} solves, 0 allocations, iterations mean {mean:.2} max {iter_max}",
        robot.name()
    );
    (mean, iter_max)
}

fn gn() -> AnySolver {
    AnySolver::GaussNewton(GaussNewton::default())
}

fn lm() -> AnySolver {
    AnySolver::LevenbergMarquardt(LevenbergMarquardt::default())
}

#[test]
fn the_counter_counts() {
    let (v, allocs, frees) = counted(|| std::hint::black_box(Vec::<u64>::with_capacity(16)));
    assert_eq!((allocs, frees), (1, 0));
    let ((), allocs, frees) = counted(move || drop(std::hint::black_box(v)));
    assert_eq!((allocs, frees), (0, 1));
    // Not armed: not counted.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let w = std::hint::black_box(vec![0u8; 32]);
    drop(w);
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), before);
    drop(_serial);
    // Building a workspace does allocate, and is seen.
    let robot = Robot::load(root(IRMA4U.robot)).unwrap();
    let set = ChannelSet::load(root(IRMA4U.model), &robot).unwrap();
    let est = Estimator::new(robot, set);
    let (_ws, allocs, _) = counted(|| est.workspace());
    assert!(allocs >= 4, "workspace: {allocs} allocations");
}

#[test]
fn irma4u_gauss_newton_allocates_nothing() {
    run(&IRMA4U, gn(), Tolerances::Tight, 1);
    run(&IRMA4U, gn(), Tolerances::Paper, 2);
}

#[test]
fn irma4u_levenberg_marquardt_allocates_nothing() {
    run(&IRMA4U, lm(), Tolerances::Tight, 3);
    run(&IRMA4U, lm(), Tolerances::Paper, 4);
}

#[test]
fn ipanema3_gauss_newton_allocates_nothing() {
    run(&IPANEMA3, gn(), Tolerances::Tight, 5);
    run(&IPANEMA3, gn(), Tolerances::Paper, 6);
}

#[test]
fn ipanema3_levenberg_marquardt_allocates_nothing() {
    run(&IPANEMA3, lm(), Tolerances::Tight, 7);
    run(&IPANEMA3, lm(), Tolerances::Paper, 8);
}

/// The covariance `(J^T W J)^-1` and its rank, on request, are fixed-size too.
#[test]
fn covariance_on_request_allocates_nothing() {
    let solver = AnySolver::GaussNewton(GaussNewton {
        covariance: true,
        ..GaussNewton::default()
    });
    run(&IRMA4U, solver, Tolerances::Tight, 9);
    let solver = AnySolver::LevenbergMarquardt(LevenbergMarquardt {
        covariance: true,
        ..LevenbergMarquardt::default()
    });
    run(&IPANEMA3, solver, Tolerances::Tight, 10);
}

/// Effect-aware solves allocate nothing either, with every prediction-changing effect
/// on (sag's catenary solve included): IRMA4U, Gauss-Newton and Levenberg-Marquardt,
/// measurements predicted by the same effect model at random true poses.
#[test]
fn effect_aware_solves_allocate_nothing() {
    use sheave::estimate::channel::Builtin;
    use sheave::estimate::effect_model::{FixedSettings, HomingReference};
    use sheave::model::PoseVector;
    let robot = Robot::load(root("robots/irma4u.toml")).unwrap();
    let n = robot.cable_count();
    let mut p = EffectParams::zero(n);
    p.compliance = vec![1e-5; n];
    p.sag_weight = vec![0.03; n];
    p.ratio_sensor = vec![0.014; n];
    p.homing_sensor = vec![1e-3; n];
    p.frame_anchor = vec![nalgebra::Vector3::new(1e-3, 0.0, -1e-3); n];
    p.platform_anchor = vec![nalgebra::Vector3::new(5e-4, 0.0, 0.0); n];
    p.pulley_radius = vec![5e-4; n];
    p.swivel_offset = vec![3e-3; n];
    p.ahrs_misalignment = [3e-3, -2e-3, 1e-2];
    p.ahrs_bias = [1e-3, -1e-3, 0.0];
    p.yaw_drift = 1e-6;
    p.load_cell_offset = vec![1.0; n];
    p.load_cell_gain = vec![0.01; n];
    p.creep_compliance = vec![1e-6; n];
    let fixed = FixedSettings {
        toe: Some(vec![(2e-4, 10.0); n]),
        ..FixedSettings::default()
    };
    let homing =
        HomingReference::resolve(&robot, &sheave::effects::Homing::default(), "test").unwrap();
    let model = EffectModel::new(&robot, p, fixed, homing).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for solver in [gn(), lm()] {
        let set = ChannelSet::load(root("models/irma4u-constant.toml"), &robot).unwrap();
        let builtins: Vec<Builtin> = set
            .specs
            .iter()
            .map(|s| s.channel.builtin(&robot).unwrap())
            .collect();
        let est = Estimator::with_solver(robot.clone(), set, solver).with_effects(model.clone());
        let mut ws = est.workspace();
        let mut solved = 0;
        for k in 0..200 {
            let truth = Pose::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(0.5..0.7),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.01..0.01),
            )
            .to_vector();
            ws.effects.t = 10.0 + k as f64;
            for c in ws.effects.cables.iter_mut() {
                c.tension = 40.0 + rng.random_range(0.0..30.0);
                c.usable = true;
                c.creep = 1e-5;
            }
            let z: Vec<f64> = builtins
                .iter()
                .map(|b| model.predict(*b, &truth, &ws.effects, None).unwrap().0)
                .collect();
            let mut x0: PoseVector = truth;
            x0[0] += 0.01;
            x0[5] += 0.005;
            let (report, allocs, frees) = counted(|| {
                for (i, zi) in z.iter().enumerate() {
                    ws.set(i, *zi, 1e6, 1e-12);
                }
                est.solve_in(&mut ws, &x0)
            });
            assert_eq!((allocs, frees), (0, 0), "sample {k}: {allocs} allocations");
            assert!(report.status.converged() && report.iterations > 0);
            assert!(
                Pose::from_vector(&report.pose).position_error(&Pose::from_vector(&truth)) < 1e-6
            );
            solved += 1;
        }
        assert_eq!(solved, 200);
    }
}
