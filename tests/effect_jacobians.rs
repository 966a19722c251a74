//! Property tests of the analytic Jacobians of the effect-aware measurement model
//! (`sheave::estimate::effect_model`, `docs/effects.md`, "Measurement models").
//!
//! For each reference robot (IRMA4U, IPAnema 3, RoboCrane), on random poses and random
//! effect parameters, every built-in channel kind (`Builtin::CableLength`,
//! `Builtin::SwivelAngle` on the swivel-pulley robots IRMA4U and IPAnema 3,
//! `Builtin::Laser`, `Builtin::Ahrs` for roll, pitch and yaw) is checked:
//!
//! - **pose rows** `d h / d x` against central differences in the six pose coordinates,
//!   at a fixed sample (`RowEffects`);
//! - **parameter rows** `d h / d theta`, every entry of the flat vector `theta`
//!   (`Layout` order), against central differences in `theta`. The difference goes
//!   through the real path: `EffectModel::with_theta`, then `EffectModel::prepare` on a
//!   small tension log, then `EffectModel::predict` at the same sample, so the entries
//!   acting through the per-sample inputs (creep compliance and retardation time through
//!   the creep recursion, load-cell offset and gain through the corrected tension, the
//!   tension latency through the resampled tension column) are checked along their
//!   whole chain, and the geometry entries along the rebuilt perturbed robot and home
//!   state;
//! - **structural zeros**: the latencies of the length, swivel, laser, AHRS and truth
//!   groups change measurements, not predictions, so their analytic entries must be
//!   exactly 0; so must every entry of another cable, the AHRS entries of a cable
//!   channel, the per-cable entries of an AHRS channel and the pulley radius of a point
//!   anchor (RoboCrane);
//! - **nominal model**: with every parameter zero (`EffectModel::nominal`) the
//!   effect-aware prediction and pose row equal the plain `Builtin::predict` to 1e-12.
//!
//! # Random cases
//! Poses are drawn uniformly in the boxes of `tests/jacobians.rs` shrunk to 80 %
//! (IRMA4U +-0.24 m, +-0.16 rad around (0, 0, 0.6); IPAnema 3 +-0.8 m, +-0.24 rad
//! around 0; RoboCrane +-0.4 m, +-0.24 rad around (0, 0, 1.5)); that file proves the
//! full boxes keep every cable at least 0.3 m from a swivel axis and every straight
//! segment longer than 0.3 m, which the millimetre geometry errors here do not change.
//! Every parameter block is drawn at a plausible magnitude: frame and platform anchor
//! offsets +-5 mm, pulley radius +-1 mm (pulley cables; point anchors keep 0), ratio
//! errors +-3 %, homing offsets +-2 mm, compliance `1/EA` with `EA` in [5e4, 1e6] N,
//! sag weight in [0.01, 2] N/m (off, weight 0, in a quarter of the cases), creep
//! `J` in [1e-7, 1e-5] 1/N and `T` in [10, 2000] s (steady or relaxed start), swivel
//! offsets +-0.01 rad, AHRS misalignment +-0.02 rad and bias +-0.01 rad, yaw drift
//! +-1e-4 rad/s, load-cell offset +-2 N and gain +-2 %, every latency 2-40 ms of either
//! sign; half of the cases have a toe region (toe strain 1e-4 to 5e-4, toe tension 5 to
//! 20 N). The homing tensions and the six-sample tension log are drawn in a per-robot
//! range (IRMA4U 10-400 N, IPAnema 3 500-3000 N, RoboCrane 100-3000 N); samples are
//! 0.05-30 s apart, so every latency stays strictly between two samples (the resampling
//! is piecewise linear, smooth only there). In a quarter of the cases one cable is slack
//! (-20 N logged) around the evaluated sample, so its tension-driven corrections are
//! off there (`docs/effects.md`, "Slack and missing tensions").
//!
//! Zero is avoided where the model switches a term on by `!= 0` or `> 0` (compliance,
//! sag weight, creep compliance, latency): a central difference across such a switch
//! does not measure a derivative. The one exception is the sag weight of the sag-off
//! cases: there the entry is only checked to be exactly 0 (the straight cable, whose
//! weight derivative `sheave::effects::catenary::sag_length` documents as zero). The
//! behaviour at exactly zero of the other switched terms is tested at the end of the
//! file.
//!
//! Cases: 300 per robot for the parameter rows (each checks every channel against every
//! entry of `theta`, 85 to 157 entries), 1,000 per robot for the pose rows and for
//! the nominal model; `PROPTEST_CASES` raises both.
//!
//! # Steps and tolerances
//! A central difference with step `h` errs by the truncation `h^2/6 |f'''|` plus the
//! noise of `f` divided by `h`. Without sag the noise of a prediction is a few ulps of
//! its value (|h| <= 12 m or rad, ulp 2e-15): `NOISE = 1e-13` (m or rad). With sag the
//! unstretched length comes from Newton on the elastic catenary, stopped at a residual
//! of 1e-13 relative or at its rounding floor `4 eps (1 + T/W)`
//! (`sheave::effects::catenary::sag_length`: the closed form cancels about `T/W` of
//! its digits) on a nearly singular system (a taut span's length barely moves its end
//! forces), so the returned length carries more: up to about 5e-11 m on IPAnema 3's
//! and RoboCrane's long, heavily loaded cables; `NOISE_SAG = 2e-10` m for the length
//! channel of a cable whose sag model is on at the sample (a derivative tolerance of
//! 2e-5 at `h = 1e-5`, still 1e3 times below a missing chain term).
//!
//! - Pose: `h = 1e-5` (m, rad) as in `tests/jacobians.rs`; component `k` passes when
//!   `|J_k - J_fd,k| <= noise / h + RTOL_X |J|` with `|J|` the row's norm and
//!   `RTOL_X = 1e-7` (truncation `<= 3e-10` by the argument of `tests/jacobians.rs`;
//!   the sag span adds curvature on the scale of the span, not below it).
//! - Parameters: each block gets a step well inside the scale on which the prediction
//!   curves (see [`step`]): 1e-5 m for anchor, radius and homing offsets (curvature
//!   scale >= 0.3 m, as for the pose), 1e-5 for the relative ratio and gain errors,
//!   1e-5 rad for swivel offset and AHRS angles, 1e-8 1/N for both compliances
//!   (curvature scale `1/tau >= 3e-4` 1/N, so `(h tau)^2 / 6 < 2e-10`), `1e-5 T` for the
//!   retardation time, `1e-3 w` for the sag weight, 1e-3 N for the load-cell offset
//!   (curvature scale the toe tension >= 5 N), 1e-7 s for the tension latency (the
//!   tension moves by at most `1e-7 s x 6e4 N/s = 6e-3 N`), 1e-7 rad/s for the yaw drift
//!   (linear). Entry `i` passes when `|J_i - J_fd,i| <= noise / h_i + RTOL_THETA g_i`,
//!   `g_i` the norm of the analytic entries of the same block and cable, and
//!   `RTOL_THETA = 1e-6` (every truncation estimate above is below 2e-7 relative).
//!
//! The worst observed `error / tolerance` (300 parameter cases and 1,000 pose cases per
//! robot) was 0.2 for the parameter rows (IPAnema 3, frame anchors through the sag
//! span; 3e-2 IRMA4U, 8e-2 RoboCrane; below 2e-2 for every block the sag does not
//! touch) and 5e-2 for the pose rows. A real mistake (a sign, a missing chain term, a
//! wrong reference) changes an entry by O(|J|), orders of magnitude above these
//! tolerances; the sanity tests show that such mistakes fail, down to a 0.1 % scaling of
//! the compliance entries. The worst ratios per robot and per block are printed
//! (`--nocapture`).
//!
//! # Catenary fallbacks
//! Where `sag_length` finds no catenary the effect-aware length uses the straight
//! cable, and the prediction jumps by the whole sag correction, which no difference
//! quotient straddles. The tests detect that fallback at the evaluated point and at
//! every difference point ([`sag_fallback`], mirroring the inputs of the library's
//! `sag_terms`), skip those comparisons and print how many were skipped (none are
//! expected since the catenary solve stops at its residual's rounding floor; the test
//! `sag_length_converges_on_ordinary_spans` holds that). Two more tests check the
//! derivatives at `theta = 0`, where a fit starts: creep compliance and compliance.
//!
//! Angular predictions (swivel, AHRS) are differenced with the difference wrapped to
//! (-pi, pi].

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sheave::Dataset;
use sheave::estimate::channel::{Builtin, EvalContext};
use sheave::estimate::effect_model::params::BLOCKS;
use sheave::estimate::effect_model::{
    Block, EffectModel, EffectParams, FixedSettings, HomingReference, Layout, RowEffects,
};
use sheave::model::FrameAnchor;
use sheave::model::jacobian_check::{self, Tolerance};
use sheave::prelude::{PoseVector, Robot, wrap_angle};
use std::cell::RefCell;
use std::sync::LazyLock;

/// Pose finite-difference step (m, rad).
const H_POSE: f64 = 1e-5;
/// Absolute noise of one prediction (m or rad) without sag, see the module docs.
const NOISE: f64 = 1e-13;
/// Absolute noise of a length prediction with sag (m), see the module docs.
const NOISE_SAG: f64 = 2e-10;
/// Tolerance on a pose row relative to its norm.
const RTOL_X: f64 = 1e-7;
/// Tolerance on a parameter entry relative to its group's norm.
const RTOL_THETA: f64 = 1e-6;
/// Laser offset used for every laser channel (m); a constant of the prediction.
const LASER_OFFSET: f64 = 0.3;
/// Samples in a case's tension log.
const SAMPLES: usize = 6;

/// Random cases for the parameter rows (each checks every channel and every entry).
fn theta_cases() -> u32 {
    Config::default().cases.max(300)
}

/// Random cases for the pose rows.
fn pose_cases() -> u32 {
    Config::default().cases.max(1000)
}

fn load(file: &str) -> Robot {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    Robot::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A robot with its pose box and tension range.
struct Subject {
    robot: Robot,
    /// Half-widths of the box around `robot.home`: x, y, z (m), roll, pitch, yaw (rad).
    half: [f64; 6],
    /// Range of logged and homing tensions (N).
    tension: (f64, f64),
}

static IRMA4U: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("irma4u.toml"),
    half: [0.24, 0.24, 0.24, 0.16, 0.16, 0.16],
    tension: (10.0, 400.0),
});
static IPANEMA3: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("ipanema3.toml"),
    half: [0.8, 0.8, 0.8, 0.24, 0.24, 0.24],
    tension: (500.0, 3000.0),
});
static ROBOCRANE: LazyLock<Subject> = LazyLock::new(|| Subject {
    robot: load("robocrane.toml"),
    half: [0.4, 0.4, 0.4, 0.24, 0.24, 0.24],
    tension: (100.0, 3000.0),
});

fn is_pulley(robot: &Robot, k: usize) -> bool {
    matches!(robot.cables()[k].anchor, FrameAnchor::SwivelPulley(_))
}

/// Every built-in channel of the robot.
fn channels(robot: &Robot) -> Vec<Builtin> {
    let mut out = Vec::new();
    for c in 1..=robot.cable_count() {
        out.push(Builtin::CableLength(c));
        if is_pulley(robot, c - 1) {
            out.push(Builtin::SwivelAngle(c));
        }
        out.push(Builtin::Laser(c, LASER_OFFSET));
    }
    out.extend((0..3).map(Builtin::Ahrs));
    out
}

fn is_angle(b: Builtin) -> bool {
    matches!(b, Builtin::SwivelAngle(_) | Builtin::Ahrs(_))
}

/// The cable a channel reads (`None` for the AHRS).
fn cable_of(b: Builtin) -> Option<usize> {
    match b {
        Builtin::CableLength(c) | Builtin::SwivelAngle(c) | Builtin::Laser(c, _) => Some(c),
        Builtin::Ahrs(_) => None,
    }
}

/// Options of a random case.
#[derive(Clone, Copy, Debug)]
struct Options {
    /// Sag on (`false`: weight 0 on every cable).
    sag: bool,
    /// Toe region on.
    toe: bool,
    /// A slack cable around the evaluated sample.
    slack: bool,
}

/// One random case: the model, its tension log, the evaluated sample and the pose.
struct Case {
    model: EffectModel,
    data: Dataset,
    csv: String,
    sample: usize,
    x: PoseVector,
    options: Options,
    slack_cable: Option<usize>,
}

impl std::fmt::Debug for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pose {:?}, sample {}, {:?}, slack cable {:?}\n  theta {:?}\n  toe {:?}, steady creep {}\n  homing tensions {:?}\n  log:\n{}",
            self.x.as_slice(),
            self.sample,
            self.options,
            self.slack_cable,
            self.model.theta(),
            self.model.fixed().toe,
            self.model.fixed().creep_steady,
            self.model.homing().tensions,
            self.csv
        )
    }
}

fn sym(rng: &mut ChaCha8Rng, a: f64) -> f64 {
    rng.random_range(-a..=a)
}

/// Random nonzero magnitude in `[lo, hi]` of random sign.
fn signed(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let v = rng.random_range(lo..=hi);
    if rng.random_bool(0.5) { v } else { -v }
}

impl Subject {
    fn n(&self) -> usize {
        self.robot.cable_count()
    }

    fn pose_strategy(&self) -> impl Strategy<Value = PoseVector> + use<> {
        let home = self.robot.home().to_vector();
        let half = PoseVector::from_row_slice(&self.half);
        proptest::array::uniform6(-1.0f64..=1.0)
            .prop_map(move |u| home + half.component_mul(&PoseVector::from_row_slice(&u)))
    }

    /// Random parameters at the magnitudes of the module docs.
    fn draw_params(&self, rng: &mut ChaCha8Rng, o: Options) -> (EffectParams, FixedSettings) {
        let n = self.n();
        let mut p = EffectParams::zero(n);
        let v3 = |rng: &mut ChaCha8Rng, a: f64| Vector3::new(sym(rng, a), sym(rng, a), sym(rng, a));
        for k in 0..n {
            p.frame_anchor[k] = v3(rng, 5e-3);
            p.platform_anchor[k] = v3(rng, 5e-3);
            p.pulley_radius[k] = if is_pulley(&self.robot, k) {
                sym(rng, 1e-3)
            } else {
                0.0
            };
            p.ratio_sensor[k] = sym(rng, 0.03);
            p.ratio_drive[k] = sym(rng, 0.03);
            p.homing_sensor[k] = sym(rng, 2e-3);
            p.homing_drive[k] = sym(rng, 2e-3);
            p.compliance[k] = 1.0 / rng.random_range(5e4..=1e6);
            p.sag_weight[k] = if o.sag {
                rng.random_range(0.01..=2.0)
            } else {
                0.0
            };
            p.creep_compliance[k] = rng.random_range(1e-7..=1e-5);
            p.creep_time[k] = rng.random_range(10.0..=2000.0);
            p.swivel_offset[k] = sym(rng, 0.01);
            p.load_cell_offset[k] = sym(rng, 2.0);
            p.load_cell_gain[k] = sym(rng, 0.02);
        }
        p.ahrs_misalignment = [sym(rng, 0.02), sym(rng, 0.02), sym(rng, 0.02)];
        p.ahrs_bias = [sym(rng, 0.01), sym(rng, 0.01), sym(rng, 0.01)];
        p.yaw_drift = sym(rng, 1e-4);
        for d in &mut p.latency {
            *d = signed(rng, 0.002, 0.04);
        }
        let fixed = FixedSettings {
            toe: o.toe.then(|| {
                (0..n)
                    .map(|_| (rng.random_range(1e-4..=5e-4), rng.random_range(5.0..=20.0)))
                    .collect()
            }),
            creep_steady: rng.random_bool(0.5),
            ..FixedSettings::default()
        };
        (p, fixed)
    }

    /// A random case at pose `x` from `seed`.
    fn case(&self, x: PoseVector, seed: u64) -> Case {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let options = Options {
            sag: rng.random_bool(0.75),
            toe: rng.random_bool(0.5),
            slack: rng.random_bool(0.25),
        };
        self.case_with(x, &mut rng, options)
    }

    fn case_with(&self, x: PoseVector, rng: &mut ChaCha8Rng, options: Options) -> Case {
        let n = self.n();
        let (params, fixed) = self.draw_params(rng, options);
        let (lo, hi) = self.tension;
        let mut homing =
            HomingReference::resolve(&self.robot, &sheave::effects::Homing::default(), "test")
                .expect("nominal homing");
        homing.tensions = (0..n).map(|_| rng.random_range(lo..=hi)).collect();
        let model = EffectModel::new(&self.robot, params, fixed, homing).expect("valid model");
        // The tension log: six samples 0.05-30 s apart, the first 0-300 s after homing.
        let sample = rng.random_range(1..SAMPLES - 1);
        let slack_cable = options.slack.then(|| rng.random_range(0..n));
        let mut t = rng.random_range(0.0..=300.0);
        let mut csv = String::from("t");
        for c in 1..=n {
            csv += &format!(",tau_{c}");
        }
        csv += "\n";
        for r in 0..SAMPLES {
            csv += &format!("{t}");
            for k in 0..n {
                // Slack on the evaluated sample and its neighbours, so that the
                // latency-shifted value at the evaluated sample is slack as well.
                let tau = if slack_cable == Some(k) && r.abs_diff(sample) <= 1 {
                    -20.0
                } else {
                    rng.random_range(lo..=hi)
                };
                csv += &format!(",{tau}");
            }
            csv += "\n";
            t += rng.random_range(0.05..=30.0);
        }
        let data = Dataset::from_csv_str(&csv, "test log").expect("valid log");
        Case {
            model,
            data,
            csv,
            sample,
            x,
            options,
            slack_cable,
        }
    }

    /// Runs `check` on `cases` random cases; `Err` on the first failure.
    fn run(
        &self,
        cases: u32,
        check: impl Fn(&Case) -> Result<(), TestCaseError>,
    ) -> Result<(), TestError<(PoseVector, u64)>> {
        let config = Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        };
        TestRunner::new(config).run(&(self.pose_strategy(), any::<u64>()), |(x, seed)| {
            check(&self.case(x, seed))
        })
    }

    /// As [`Subject::run`], panicking on failure and printing the worst error ratios.
    fn check_all(
        &self,
        what: &str,
        cases: u32,
        check: impl Fn(&Case) -> Result<(), TestCaseError>,
    ) {
        reset_worst();
        if let Err(e) = self.run(cases, check) {
            panic!("{} {what}: {e}", self.robot.name());
        }
        print_worst(&format!("{} {what}: {cases} cases", self.robot.name()));
    }
}

thread_local! {
    /// Worst `error / tolerance` per block (pose rows use the last slot), this thread.
    static WORST: RefCell<[f64; BLOCKS.len() + 1]> = const { RefCell::new([0.0; BLOCKS.len() + 1]) };
}

fn reset_worst() {
    WORST.with(|w| *w.borrow_mut() = [0.0; BLOCKS.len() + 1]);
    SKIPPED.with(|c| c.set((0, 0)));
}

fn note_worst(slot: usize, ratio: f64) {
    WORST.with(|w| {
        let mut w = w.borrow_mut();
        w[slot] = w[slot].max(ratio);
    });
}

fn print_worst(what: &str) {
    let w = WORST.with(|w| *w.borrow());
    let all = w.iter().copied().fold(0.0, f64::max);
    let (skipped, made) = SKIPPED.with(|c| c.get());
    println!(
        "{what}, worst |J - J_fd| / tolerance = {all:.2e}; {skipped} of {made} comparisons skipped (catenary did not converge)"
    );
    if w[..BLOCKS.len()].iter().any(|v| *v > 0.0) {
        let per: Vec<String> = BLOCKS
            .iter()
            .zip(w.iter())
            .map(|(b, v)| format!("{b:?} {v:.1e}"))
            .collect();
        println!("  per block: {}", per.join(", "));
    }
}

fn fail(what: String) -> TestCaseError {
    TestCaseError::fail(what)
}

/// Difference of two predictions, wrapped for angles.
fn diff(b: Builtin, plus: f64, minus: f64) -> f64 {
    if is_angle(b) {
        wrap_angle(plus - minus)
    } else {
        plus - minus
    }
}

/// `true` when the sag model of cable `k` (0-based) is wanted at `x` with sample `row`
/// (weight above 0, usable tension, chord not vertical) but the elastic catenary
/// `sheave::effects::catenary::sag_length` does not converge, so that the prediction
/// silently falls back to the straight cable (`effect_model/predict.rs`, `sag_terms`):
/// a jump of the whole sag correction, which no difference quotient can straddle. The
/// test mirrors `sag_terms`'s inputs to detect it, skips the affected comparisons and
/// counts them (see `sag_length_converges_on_ordinary_spans`).
fn sag_fallback(model: &EffectModel, x: &PoseVector, row: &RowEffects, k: usize) -> bool {
    let p = model.params();
    let cr = &row.cables[k];
    if !(p.sag_weight[k] > 0.0 && cr.usable) {
        return false;
    }
    let frame = sheave::model::PoseFrame::new(x);
    let Ok((st, off)) = model.robot().cables()[k].evaluate(&frame) else {
        return false;
    };
    let d = frame.position + off - st.exit_point;
    let xh = d.x.hypot(d.y);
    xh >= 1e-6
        && sheave::effects::catenary::sag_length(
            xh,
            d.z.abs(),
            cr.tension,
            d.z >= 0.0,
            p.compliance[k],
            p.sag_weight[k],
        )
        .is_err()
}

thread_local! {
    /// Comparisons skipped for a catenary fallback, and comparisons made, this thread.
    static SKIPPED: std::cell::Cell<(u64, u64)> = const { std::cell::Cell::new((0, 0)) };
}

fn count(skipped: bool) {
    SKIPPED.with(|c| {
        let (s, a) = c.get();
        c.set((s + u64::from(skipped), a + 1));
    });
}

// ---- Pose rows ----

/// Analytic and central-difference pose rows of channel `b` of `model` at `x`.
fn pose_rows(
    model: &EffectModel,
    b: Builtin,
    x: &PoseVector,
    row: &RowEffects,
) -> Result<([f64; 6], [f64; 6]), String> {
    let (v, analytic) = model.predict(b, x, row, None).map_err(|e| e.to_string())?;
    if !(v.is_finite() && analytic.iter().all(|a| a.is_finite())) {
        return Err(format!("non-finite prediction {v} / row {analytic:?}"));
    }
    let fd = jacobian_check::central_difference(
        |y| {
            model
                .predict(b, y, row, None)
                .map(|(v, _)| v)
                .map_err(|e| e.to_string())
        },
        x,
        H_POSE,
        is_angle(b),
    )?;
    Ok((analytic, fd))
}

/// `Ok` when every component of the pose row matches within the tolerance.
fn compare_pose(analytic: &[f64; 6], fd: &[f64; 6], noise: f64) -> Result<f64, String> {
    let tolerance = Tolerance {
        step: H_POSE,
        atol: noise / H_POSE,
        rtol: RTOL_X,
    };
    jacobian_check::compare(analytic, fd, &tolerance)
        .map_err(|m| format!("pose {m}\n  analytic {analytic:?}\n  fd       {fd:?}"))
}

/// Checks the pose row of every channel of a case (with its own sample inputs).
fn check_pose(case: &Case) -> Result<(), TestCaseError> {
    let model = &case.model;
    let prepared = model.prepare(&case.data).map_err(|e| fail(e.to_string()))?;
    let row = prepared.row(case.sample);
    let n = model.robot().cable_count();
    // Cables whose sag model falls back at x or at a difference point.
    let fallback: Vec<bool> = (0..n)
        .map(|k| {
            sag_fallback(model, &case.x, &row, k)
                || (0..12).any(|j| {
                    let mut y = case.x;
                    y[j / 2] += if j % 2 == 0 { H_POSE } else { -H_POSE };
                    sag_fallback(model, &y, &row, k)
                })
        })
        .collect();
    for b in channels(model.nominal_robot()) {
        if let Builtin::CableLength(c) = b {
            count(fallback[c - 1]);
            if fallback[c - 1] {
                continue;
            }
        }
        let (analytic, fd) =
            pose_rows(model, b, &case.x, &row).map_err(|m| fail(format!("{b:?}: {m}")))?;
        let worst = compare_pose(&analytic, &fd, noise_of(model, b, &row))
            .map_err(|m| fail(format!("{b:?}: {m}\n{case:?}")))?;
        note_worst(BLOCKS.len(), worst);
    }
    Ok(())
}

// ---- Parameter rows ----

/// Finite-difference step of entry `i` at value `v` (see the module docs).
fn step(layout: &Layout, i: usize, v: f64) -> f64 {
    match layout.id(i).block {
        Block::FrameAnchor
        | Block::PlatformAnchor
        | Block::PulleyRadius
        | Block::HomingSensor
        | Block::HomingDrive => 1e-5,
        Block::RatioSensor | Block::RatioDrive | Block::LoadCellGain => 1e-5,
        Block::Compliance | Block::CreepCompliance => 1e-8,
        Block::SagWeight => 1e-3 * v,
        Block::CreepTime => 1e-5 * v,
        Block::SwivelOffset | Block::AhrsMisalignment | Block::AhrsBias => 1e-5,
        Block::YawDrift | Block::Latency => 1e-7,
        Block::LoadCellOffset => 1e-3,
    }
}

/// `true` when entry `i` cannot change channel `b` by construction: another cable's
/// entry, the AHRS entries of a cable channel, the per-cable entries of an AHRS
/// channel, a latency other than the tension one, the pulley radius of a point anchor.
fn structural_zero(model: &EffectModel, b: Builtin, i: usize) -> bool {
    let id = model.layout().id(i);
    let ahrs_block = matches!(
        id.block,
        Block::AhrsMisalignment | Block::AhrsBias | Block::YawDrift
    );
    if id.block == Block::Latency {
        // Only the tension latency reaches a prediction (through the tensions).
        return id.component != Some(2) || !matches!(b, Builtin::CableLength(_));
    }
    match (cable_of(b), id.cable) {
        (Some(c), Some(e)) => {
            e != c || (id.block == Block::PulleyRadius && !is_pulley(model.nominal_robot(), c - 1))
        }
        (Some(_), None) => ahrs_block,
        (None, Some(_)) => true,
        (None, None) => !ahrs_block,
    }
}

/// Blocks a channel kind depends on at all (the others must be exact zeros).
fn channel_uses(b: Builtin, block: Block) -> bool {
    use Block::*;
    match b {
        Builtin::CableLength(_) => {
            !matches!(block, SwivelOffset | AhrsMisalignment | AhrsBias | YawDrift)
        }
        Builtin::SwivelAngle(_) => matches!(
            block,
            FrameAnchor | PlatformAnchor | PulleyRadius | SwivelOffset
        ),
        Builtin::Laser(..) => matches!(block, FrameAnchor | PlatformAnchor | PulleyRadius),
        Builtin::Ahrs(axis) => match block {
            AhrsMisalignment | AhrsBias => true,
            YawDrift => axis == 2,
            _ => false,
        },
    }
}

/// A tampering of the analytic parameter row, for the sanity tests.
type Tamper<'a> = &'a dyn Fn(&Layout, Builtin, &mut [f64]);

/// Checks `d h / d theta` of every channel of a case against central differences
/// through `with_theta`, `prepare` and `predict`; `tamper` alters the analytic rows.
fn check_theta_with(case: &Case, tamper: Option<Tamper<'_>>) -> Result<(), TestCaseError> {
    let model = &case.model;
    let layout = *model.layout();
    let theta = model.theta();
    let chans = channels(model.nominal_robot());
    let prepared = model.prepare(&case.data).map_err(|e| fail(e.to_string()))?;
    let row = prepared.row(case.sample);
    if let Some(k) = case.slack_cable {
        prop_assert!(
            !row.cables[k].usable,
            "the slack cable is usable: {:?}",
            row.cables[k]
        );
    }
    // Analytic rows; the prediction with and without `dtheta` must agree bitwise.
    let mut analytic = Vec::with_capacity(chans.len());
    let mut values = Vec::with_capacity(chans.len());
    for &b in &chans {
        let mut d = vec![f64::NAN; layout.len()];
        let with = model
            .predict(b, &case.x, &row, Some(&mut d))
            .map_err(|e| fail(format!("{b:?}: {e}")))?;
        let without = model
            .predict(b, &case.x, &row, None)
            .map_err(|e| fail(format!("{b:?}: {e}")))?;
        prop_assert_eq!(with, without, "{:?}: dtheta changes the prediction", b);
        prop_assert!(
            d.iter().all(|v| v.is_finite()),
            "{:?}: non-finite dtheta {:?}",
            b,
            d
        );
        if let Some(t) = tamper {
            t(&layout, b, &mut d);
        }
        analytic.push(d);
        values.push(with.0);
    }
    // Central differences, one entry at a time, through the whole chain.
    let n = model.robot().cable_count();
    let base_fallback: Vec<bool> = (0..n)
        .map(|k| sag_fallback(model, &case.x, &row, k))
        .collect();
    let mut fd = vec![vec![0.0; layout.len()]; chans.len()];
    let mut unchanged = vec![vec![true; layout.len()]; chans.len()];
    let mut skip = vec![vec![false; layout.len()]; chans.len()];
    for i in 0..layout.len() {
        let h = step(&layout, i, theta[i]);
        if h == 0.0 {
            // Sag off (weight 0): no central difference across the switch; the entry
            // is checked to be exactly 0 in `compare_theta`.
            continue;
        }
        let eval = |v: f64| -> Result<(Vec<f64>, Vec<bool>), TestCaseError> {
            let mut t2 = theta.clone();
            t2[i] = v;
            let m = model
                .with_theta(&t2)
                .map_err(|e| fail(format!("{}: {e}", layout.id(i).name())))?;
            let p = m.prepare(&case.data).map_err(|e| fail(e.to_string()))?;
            let r = p.row(case.sample);
            let values = chans
                .iter()
                .map(|&b| {
                    m.predict(b, &case.x, &r, None)
                        .map(|p| p.0)
                        .map_err(|e| fail(format!("{b:?} at {}: {e}", layout.id(i).name())))
                })
                .collect::<Result<Vec<f64>, _>>()?;
            let fallback = (0..n).map(|k| sag_fallback(&m, &case.x, &r, k)).collect();
            Ok((values, fallback))
        };
        let (tp, tm) = (theta[i] + h, theta[i] - h);
        let ((plus, fp), (minus, fm)) = (eval(tp)?, eval(tm)?);
        for (c, &b) in chans.iter().enumerate() {
            fd[c][i] = diff(b, plus[c], minus[c]) / (tp - tm);
            unchanged[c][i] = plus[c] == values[c] && minus[c] == values[c];
            if let Builtin::CableLength(j) = b {
                skip[c][i] = base_fallback[j - 1] || fp[j - 1] || fm[j - 1];
            }
        }
    }
    for (c, &b) in chans.iter().enumerate() {
        let differences = Differences {
            fd: &fd[c],
            unchanged: &unchanged[c],
            skip: &skip[c],
        };
        compare_theta(
            model,
            b,
            &analytic[c],
            &differences,
            &theta,
            noise_of(model, b, &row),
        )
        .map_err(|m| fail(format!("{b:?}: {m}\n{case:?}")))?;
    }
    Ok(())
}

fn check_theta(case: &Case) -> Result<(), TestCaseError> {
    check_theta_with(case, None)
}

/// The noise level of channel `b`'s prediction at sample `row` (see the module docs).
fn noise_of(model: &EffectModel, b: Builtin, row: &RowEffects) -> f64 {
    match b {
        Builtin::CableLength(c)
            if model.params().sag_weight[c - 1] > 0.0 && row.cables[c - 1].usable =>
        {
            NOISE_SAG
        }
        _ => NOISE,
    }
}

/// One channel's central differences in every entry of `theta`.
struct Differences<'a> {
    /// The difference quotients.
    fd: &'a [f64],
    /// Both evaluations bitwise equal to the unperturbed prediction.
    unchanged: &'a [bool],
    /// A catenary fallback met: not compared.
    skip: &'a [bool],
}

/// Compares one channel's parameter row; records the worst ratio per block.
fn compare_theta(
    model: &EffectModel,
    b: Builtin,
    analytic: &[f64],
    d: &Differences<'_>,
    theta: &[f64],
    noise: f64,
) -> Result<(), String> {
    let Differences {
        fd,
        unchanged,
        skip,
    } = *d;
    let layout = model.layout();
    let group = |i: usize| {
        let id = layout.id(i);
        (id.block, id.cable)
    };
    let mut worst = [0.0_f64; BLOCKS.len()];
    for i in 0..layout.len() {
        let id = layout.id(i);
        let name = id.name();
        if structural_zero(model, b, i) || !channel_uses(b, id.block) {
            if analytic[i] != 0.0 || !unchanged[i] {
                return Err(format!(
                    "{name}: must not act on this channel, but analytic {:e}, prediction changed {}",
                    analytic[i], !unchanged[i]
                ));
            }
            continue;
        }
        let h = step(layout, i, theta[i]);
        if h == 0.0 {
            // Sag weight 0: the straight cable, whose weight derivative is 0
            // (`sheave::effects::catenary::sag_length` documents it).
            if analytic[i] != 0.0 {
                return Err(format!("{name}: weight 0 but analytic {:e}", analytic[i]));
            }
            continue;
        }
        count(skip[i]);
        if skip[i] {
            continue;
        }
        let g = (0..layout.len())
            .filter(|&j| group(j) == group(i))
            .map(|j| analytic[j] * analytic[j])
            .sum::<f64>()
            .sqrt();
        let tol = noise / h + RTOL_THETA * g;
        let err = (analytic[i] - fd[i]).abs();
        if err.is_nan() || err > tol {
            return Err(format!(
                "{name} (step {h:e}): analytic {:.12e}, finite difference {:.12e}, |error| {err:.3e} > tolerance {tol:.3e}",
                analytic[i], fd[i]
            ));
        }
        let slot = BLOCKS.iter().position(|x| *x == id.block).expect("a block");
        worst[slot] = worst[slot].max(err / tol);
    }
    for (slot, w) in worst.iter().enumerate() {
        note_worst(slot, *w);
    }
    Ok(())
}

// ---- Nominal model ----

/// With every parameter zero the effect-aware prediction is the plain one.
fn check_nominal(
    robot: &Robot,
    model: &EffectModel,
    x: &PoseVector,
    row: &RowEffects,
) -> Result<(), TestCaseError> {
    for b in channels(robot) {
        let (v, r) = model
            .predict(b, x, row, None)
            .map_err(|e| fail(format!("{b:?}: {e}")))?;
        let mut cache = vec![None; robot.cable_count()];
        let mut ctx = EvalContext::new(robot, x, &mut cache);
        let (v0, r0) = b
            .predict(&mut ctx)
            .map_err(|e| fail(format!("{b:?}: {e}")))?;
        prop_assert!(
            diff(b, v, v0).abs() <= 1e-12,
            "{:?}: effect-aware {} vs plain {}",
            b,
            v,
            v0
        );
        for k in 0..6 {
            prop_assert!(
                (r[k] - r0[k]).abs() <= 1e-12,
                "{:?}: pose row {:?} vs plain {:?}",
                b,
                r,
                r0
            );
        }
    }
    Ok(())
}

/// The suites of one robot.
macro_rules! robot_suite {
    ($m:ident, $subject:expr) => {
        mod $m {
            use super::*;

            fn subject() -> &'static Subject {
                &$subject
            }

            #[test]
            fn pose_rows() {
                subject().check_all("pose rows", pose_cases(), check_pose);
            }

            #[test]
            fn parameter_rows() {
                subject().check_all("parameter rows", theta_cases(), check_theta);
            }

            #[test]
            fn nominal_equals_plain() {
                let s = subject();
                let model = EffectModel::nominal(&s.robot).expect("nominal model");
                assert!(model.is_nominal() && !model.uses_tensions());
                let n = s.n();
                let (lo, hi) = s.tension;
                let config = Config {
                    cases: pose_cases(),
                    failure_persistence: None,
                    ..Config::default()
                };
                let strategy = (
                    s.pose_strategy(),
                    0.0..1000.0f64,
                    proptest::collection::vec(lo..hi, n),
                );
                TestRunner::new(config)
                    .run(&strategy, |(x, t, tensions)| {
                        // Tensions in the sample change nothing in the nominal model.
                        let mut row = RowEffects::new(n);
                        row.t = t;
                        for (c, tau) in row.cables.iter_mut().zip(tensions) {
                            c.tension = tau;
                            c.usable = true;
                        }
                        check_nominal(&s.robot, &model, &x, &row)?;
                        check_nominal(&s.robot, &model, &x, &RowEffects::new(n))
                    })
                    .unwrap_or_else(|e| panic!("{}: {e}", s.robot.name()));
                println!(
                    "{}: nominal equals plain on {} poses",
                    s.robot.name(),
                    pose_cases()
                );
            }
        }
    };
}

robot_suite!(irma4u, IRMA4U);
robot_suite!(ipanema3, IPANEMA3);
robot_suite!(robocrane, ROBOCRANE);

// ---- The checks can fail: deliberately wrong Jacobians are caught. ----

/// Flipping the sign of any single parameter entry above 1e-6 of the channel row's
/// largest entry, and of any pose component above 1e-4, is rejected (one case per
/// robot at its home pose, sag and toe on, every catenary converged).
#[test]
fn comparison_rejects_sign_flips() {
    let mut caught = 0;
    for (s, seed) in [(&*IRMA4U, 1), (&*IPANEMA3, 2), (&*ROBOCRANE, 3)] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let options = Options {
            sag: true,
            toe: true,
            slack: false,
        };
        // A case where every catenary converges, so that no comparison is skipped.
        let case = loop {
            let c = s.case_with(s.robot.home().to_vector(), &mut rng, options);
            let row = c.model.prepare(&c.data).unwrap().row(c.sample);
            if (0..s.n()).all(|k| !sag_fallback(&c.model, &c.x, &row, k)) {
                break c;
            }
        };
        SKIPPED.with(|c| c.set((0, 0)));
        check_theta(&case).expect("the correct rows pass");
        let (skipped, _) = SKIPPED.with(|c| c.get());
        assert_eq!(skipped, 0, "{}: comparisons skipped", s.robot.name());
        let model = &case.model;
        let layout = *model.layout();
        let prepared = model.prepare(&case.data).unwrap();
        let row = prepared.row(case.sample);
        for b in channels(&s.robot) {
            let mut d = vec![0.0; layout.len()];
            model.predict(b, &case.x, &row, Some(&mut d)).unwrap();
            for i in 0..layout.len() {
                if d[i].abs() > 1e-6 * d.iter().map(|v| v.abs()).fold(0.0, f64::max) {
                    let flip = move |_: &Layout, c: Builtin, d: &mut [f64]| {
                        if c == b {
                            d[i] = -d[i];
                        }
                    };
                    assert!(
                        check_theta_with(&case, Some(&flip)).is_err(),
                        "{} {b:?}: sign flip of {} not caught",
                        s.robot.name(),
                        layout.id(i).name()
                    );
                    caught += 1;
                }
            }
            let (analytic, fd) = pose_rows(model, b, &case.x, &row).unwrap();
            let noise = noise_of(model, b, &row);
            compare_pose(&analytic, &fd, noise).unwrap();
            for k in 0..6 {
                if analytic[k].abs() > 1e-4 {
                    let mut wrong = analytic;
                    wrong[k] = -wrong[k];
                    assert!(compare_pose(&wrong, &fd, noise).is_err(), "{b:?} pose {k}");
                    caught += 1;
                }
            }
        }
    }
    println!("{caught} sign flips caught");
    assert!(caught > 500, "only {caught} flips tried");
}

/// A full property run fails with plausible wrong parameter rows: the chain through the
/// sample inputs dropped (creep, load-cell and tension-latency entries zero, as if
/// `d_creep` and `d_tension` were ignored), and, separately, the compliance entries
/// scaled by 0.999 (an error far smaller than any missing term, e.g. the homing
/// reference's share `-d L0_home / d c`).
#[test]
fn property_run_fails_with_wrong_parameter_rows() {
    let s = &*IRMA4U;
    let no_chain = |lay: &Layout, _: Builtin, d: &mut [f64]| {
        for b in [
            Block::CreepCompliance,
            Block::CreepTime,
            Block::LoadCellOffset,
            Block::LoadCellGain,
        ] {
            for i in lay.range(b) {
                d[i] = 0.0;
            }
        }
        d[lay.at(Block::Latency, 2)] = 0.0;
    };
    let r = s.run(20, |c| check_theta_with(c, Some(&no_chain)));
    assert!(
        matches!(r, Err(TestError::Fail(..))),
        "dropped chain not caught: {r:?}"
    );

    let scaled = |lay: &Layout, _: Builtin, d: &mut [f64]| {
        for i in lay.range(Block::Compliance) {
            d[i] *= 0.999;
        }
    };
    let r = s.run(20, |c| check_theta_with(c, Some(&scaled)));
    assert!(
        matches!(r, Err(TestError::Fail(..))),
        "0.1 % error not caught: {r:?}"
    );

    assert!(
        s.run(20, check_theta).is_ok(),
        "the correct rows pass the same harness"
    );
}

// ---- Defects of the library, kept as failing checks. ----

/// The elastic catenary converges on an ordinary IRMA4U span (chord 1.83 m, tension
/// 157 N, weight 0.08 N/m, `EA` 2.5e5 N): a point of a random pose-row case. It does
/// not: `sag_length` stops only at a residual of 1e-13 relative, below the rounding
/// floor of its own residual (about `eps T / (w chord)`, here 1e-13), so Newton
/// stagnates and reports `NoConvergence` after 60 iterations; `sag_terms` then falls
/// back to the straight cable and the prediction jumps by the whole sag correction
/// (6.3e-4 m here, between poses 2e-6 m apart). Over random spans the failure rate is
/// about 0 for `T / (w chord) < 1e2`, 0.05 % in [1e2, 1e3), 50 % in [1e3, 1e4) and
/// 95-100 % above (up to the straight limit 1e7), i.e. most IPAnema 3 spans. The
/// property tests above skip (and count) the comparisons that meet a fallback.
#[test]

fn sag_length_converges_on_ordinary_spans() {
    use sheave::effects::catenary::sag_length;
    let (x, z, tau, c) = (
        1.5622752366506871,
        0.9512312618515453,
        156.88602075360637,
        3.984679890935205e-6,
    );
    let near = sag_length(x, z + 2e-6, tau, false, c, 0.07955259643349862);
    let here = sag_length(x, z, tau, false, c, 0.07955259643349862);
    assert!(near.is_ok(), "{near:?}");
    assert!(
        here.is_ok(),
        "a span 2e-6 m away converges, this one not: {here:?}"
    );

    // The effect-aware prediction along z is continuous.
    let s = &*IRMA4U;
    let x0 = PoseVector::from_row_slice(&[
        0.0,
        -0.14188379748708246,
        0.6,
        0.0,
        0.0,
        -0.012165134266881768,
    ]);
    let case = s.case(x0, 17365340577433123947);
    let row = case.model.prepare(&case.data).unwrap().row(case.sample);
    let mut prev = None;
    for j in 0..=10 {
        let mut y = x0;
        y[2] += f64::from(j) * 2e-6;
        let v = case
            .model
            .predict(Builtin::CableLength(3), &y, &row, None)
            .unwrap()
            .0;
        if let Some(p) = prev {
            let step: f64 = v - p;
            assert!(
                step.abs() < 1e-5,
                "l_3 jumps by {step:e} m at z + {} m",
                f64::from(j) * 2e-6
            );
        }
        prev = Some(v);
    }
}

/// `d h / d (creep compliance)` at compliance 0 (the start of a fit, `theta = 0` being
/// the nominal model) equals the central difference. It does not: `prepare` runs the
/// creep recursion only `if jk != 0.0`, so `d_creep` stays 0 although the creep strain
/// is linear in `J` (its derivative is the filtered tension history minus the homing
/// reference, nonzero). IRMA4U, cable 1: analytic 0, central difference -9.59 m N.
#[test]

fn creep_compliance_derivative_at_zero() {
    let s = &*IRMA4U;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let options = Options {
        sag: false,
        toe: false,
        slack: false,
    };
    let case = s.case_with(s.robot.home().to_vector(), &mut rng, options);
    let lay = *case.model.layout();
    let mut theta = case.model.theta();
    for i in lay.range(Block::CreepCompliance) {
        theta[i] = 0.0;
    }
    let model = case.model.with_theta(&theta).unwrap();
    let row = model.prepare(&case.data).unwrap().row(case.sample);
    for c in 1..=s.n() {
        let b = Builtin::CableLength(c);
        let mut d = vec![0.0; lay.len()];
        model.predict(b, &case.x, &row, Some(&mut d)).unwrap();
        let i = lay.at(Block::CreepCompliance, c - 1);
        let f = |v: f64| {
            let mut t = theta.clone();
            t[i] = v;
            let m = model.with_theta(&t).unwrap();
            let r = m.prepare(&case.data).unwrap().row(case.sample);
            m.predict(b, &case.x, &r, None).unwrap().0
        };
        let h = 1e-8;
        let fd = (f(h) - f(-h)) / (2.0 * h);
        assert!(
            (d[i] - fd).abs() <= 1e-6 * fd.abs() + NOISE / h,
            "{}: analytic {:e}, central difference {fd:e}",
            lay.id(i).name(),
            d[i]
        );
    }
}

/// At `theta = 0` (the nominal model, where a fit starts) `d h / d (compliance)` of a
/// length equals the one-sided difference towards positive compliance (negative
/// compliance means inextensible in `EffectModel::new`, so only that side exists). It
/// does not: with no tension-driven effect on, `prepare` does not read the tension
/// columns, so every sample's tension is 0 (not usable) and the entry is
/// `L_home tau_home` alone, the `-l tau` term of the sample missing.
#[test]

fn compliance_derivative_at_nominal() {
    let s = &*IRMA4U;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let options = Options {
        sag: false,
        toe: false,
        slack: false,
    };
    let case = s.case_with(s.robot.home().to_vector(), &mut rng, options);
    let lay = *case.model.layout();
    let theta = vec![0.0; lay.len()];
    let mut t0 = theta.clone();
    for i in lay.range(Block::CreepTime) {
        t0[i] = 1200.0;
    }
    let model = case.model.with_theta(&t0).unwrap();
    assert!(model.is_nominal());
    let row = model.prepare(&case.data).unwrap().row(case.sample);
    for c in 1..=s.n() {
        let b = Builtin::CableLength(c);
        let mut d = vec![0.0; lay.len()];
        model.predict(b, &case.x, &row, Some(&mut d)).unwrap();
        let i = lay.at(Block::Compliance, c - 1);
        let f = |v: f64| {
            let mut t = t0.clone();
            t[i] = v;
            let m = model.with_theta(&t).unwrap();
            let r = m.prepare(&case.data).unwrap().row(case.sample);
            m.predict(b, &case.x, &r, None).unwrap().0
        };
        // Forward differences at two steps, extrapolated (Richardson) to the limit.
        let h = 1e-8;
        let (f0, f1, f2) = (f(0.0), f(h), f(2.0 * h));
        let fd = 2.0 * (f1 - f0) / h - (f2 - f0) / (2.0 * h);
        assert!(
            (d[i] - fd).abs() <= 1e-4 * fd.abs() + 1e-3,
            "{}: analytic {:e}, one-sided difference {fd:e}",
            lay.id(i).name(),
            d[i]
        );
    }
}

/// At `theta = 0` (where a fit starts) every entry that changes a prediction by a
/// first-order amount has its derivative: central differences at the nominal model
/// for the geometry, encoder, sensor and AHRS blocks on every channel kind (the
/// tension-driven blocks have their own one-sided tests above; sag is second order
/// at zero weight and latency acts on the measurements).
#[test]
fn every_first_order_derivative_exists_at_nominal() {
    for s in [&*IRMA4U, &*IPANEMA3, &*ROBOCRANE] {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let options = Options {
            sag: false,
            toe: false,
            slack: false,
        };
        let x = s.robot.home().to_vector() + PoseVector::new(0.05, -0.03, 0.02, 0.03, -0.02, 0.04);
        let case = s.case_with(x, &mut rng, options);
        let lay = *case.model.layout();
        let mut t0 = vec![0.0; lay.len()];
        for i in lay.range(Block::CreepTime) {
            t0[i] = 1200.0;
        }
        let model = case.model.with_theta(&t0).unwrap();
        let row = model.prepare(&case.data).unwrap().row(case.sample);
        let blocks = [
            Block::FrameAnchor,
            Block::PlatformAnchor,
            Block::PulleyRadius,
            Block::RatioSensor,
            Block::HomingSensor,
            Block::SwivelOffset,
            Block::AhrsMisalignment,
            Block::AhrsBias,
            Block::YawDrift,
        ];
        let mut channels: Vec<Builtin> = (1..=s.n()).map(Builtin::CableLength).collect();
        channels.extend((0..3).map(Builtin::Ahrs));
        for b in channels {
            let mut d = vec![0.0; lay.len()];
            model.predict(b, &case.x, &row, Some(&mut d)).unwrap();
            for blk in blocks {
                for i in lay.range(blk) {
                    if blk == Block::PulleyRadius
                        && !matches!(
                            s.robot.cables()[lay.id(i).cable.unwrap() - 1].anchor,
                            sheave::model::FrameAnchor::SwivelPulley(_)
                        )
                    {
                        continue;
                    }
                    let h = 1e-6;
                    let f = |v: f64| {
                        let mut t = t0.clone();
                        t[i] = v;
                        let m = model.with_theta(&t).unwrap();
                        let r = m.prepare(&case.data).unwrap().row(case.sample);
                        m.predict(b, &case.x, &r, None).unwrap().0
                    };
                    let fd = {
                        let diff = f(h) - f(-h);
                        let diff = if matches!(b, Builtin::Ahrs(_)) {
                            sheave::model::wrap_angle(diff)
                        } else {
                            diff
                        };
                        diff / (2.0 * h)
                    };
                    assert!(
                        (d[i] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                        "{:?} {}: analytic {:e}, difference {fd:e} at theta = 0",
                        b,
                        lay.id(i).name(),
                        d[i]
                    );
                }
            }
        }
    }
}
