//! Effect-aware estimation recovers the accuracy the noise alone allows, for every
//! effect that changes a prediction (`sheave_estimate::EffectModel`).
//!
//! Each case simulates a scan twice with the same seed: under a *base* scenario
//! (sensor noise, plus elastic cables where the simulator or the effect needs them)
//! and under the base plus the effect, appended after the noise effects so that every
//! noise stream draws the same numbers. The effect's run is estimated three ways:
//!
//! - `plain`: the nominal model (no effect model);
//! - `blind`: the base scenario's model, i.e. everything but the effect under test
//!   (the same as `plain` on a noise-only base);
//! - `aware`: the full scenario's model, with the homing state the simulator recorded
//!   (`sheave simulate --truth` writes the same);
//!
//! and the base run with the base scenario's model (`base`). The base noise does not
//! depend on the true tensions (constant envelopes, additive AHRS noise), so it is
//! the same in both runs, and a correct effect model leaves only the effect's small
//! change of the true path and of the measurement geometry between `aware` and
//! `base`. Checked, per case:
//!
//! 1. mean errors: `|aware - base| <= 10 % base + abs`, `abs` = 20 um in position and
//!    0.1 mrad in orientation (`abs` for the nearly error-free laser runs);
//! 2. per sample, the estimate's error (estimate relative to truth, as a pose) of
//!    `aware` lies within `3 % base + abs` of the base run's on average, `abs` =
//!    10 um and 0.05 mrad. The shared noise cancels here, so this is far sharper than
//!    1: the observed deviations are 0 for the pure sensor effects and at most ~20 um
//!    and ~0.07 mrad for the machine effects (drive, geometry), whose true path
//!    differs by millimetres from the base's;
//! 3. `blind` deviates from the base run at least 3 times the tolerance of 2 (in
//!    position or orientation), so that a model ignoring the effect fails 2 by a
//!    factor of 3: effects are sized for this, on a window where the lab's
//!    magnitudes do not show (marked "assumed, enlarged" at each case);
//! 4. no logged tension falls below 10 N (assumed): no cable goes slack, where the
//!    encoder length stops being a function of the pose (`docs/effects.md`, "Slack
//!    and missing tensions").
//!
//! Check 3 takes the place of "plain is clearly worse than base" on the mean errors:
//! with IRMA4U's ~1.1 mm, 7.6 mrad noise floor (from the AHRS noise) a 0.26 mm
//! stretch moves the mean error by only 4 %, while it moves every estimate.
//!
//! Runs: IRMA4U (`robots/irma4u.toml`, channels `models/irma4u-constant.toml`:
//! lengths, swivels, AHRS) on 1000 samples (100 s) of `models/trajectories/
//! irma4u-scan.toml` (0.1 s, 1 cm/s) centred on the sample nearest the home pose;
//! IPAnema 3 (`robots/ipanema3.toml`: eight swivel-pulley cables, redundantly
//! constrained; channels `models/ipanema3-lengths.toml` or `models/ipanema3-
//! lasers.toml`) on 200 samples of a 1 m straight scan through the home pose at
//! 5 cm/s, 0.1 s (assumed, inside the DCLM grid of `models/trajectories/
//! ipanema3-grid.toml`). The IRMA4U window keeps the scan's segment ids (a new
//! one every 5 cm balance point): the latency model resamples across them, along
//! the continuous recording, and holds the end value over the recording's last
//! `delay` (`EffectModel::prepare`). For that hold the figures leave out the last
//! [`TAIL`] samples of every run (all cases alike). Latency delays are whole multiples of the sample period: the
//! simulator's latency is sample-and-hold, the model's a linear resampling, and the
//! two agree there (`docs/effects.md`, "Timing").
//!
//! Noise (the base): IRMA4U lengths uniform within +-0.5 mm and swivel angles within
//! +-2 mrad (constant `tension_noise` envelopes, assumed), AHRS noise 0.30, 0.16,
//! 0.35 deg (the tension-aware paper, Table 1; `models/irma4u-constant.toml`);
//! IPAnema 3 lengths within +-0.5 mm (assumed) and lasers within +-0.25 mm (the
//! SICK DL50's repeatability, `robots/ipanema3.toml`). No load-cell noise: the
//! effect-aware model feeds the logged tensions into the predicted lengths, so on a
//! rigid base (the elasticity case) the noise would reach `aware` and not `base`
//! (2.5 N on EA = 5e4 N over ~2 m is ~0.1 mm per cable), and the comparison would
//! measure that propagation instead of the model. Elastic base: the robot files' EA
//! (IRMA4U 1e5 N, IPAnema 3 8.7e5 N); the load-cell and tension-latency cases use a
//! softer IRMA4U rope, EA = 1e4 N (assumed), as the stretch a tension error causes
//! scales with 1/EA.
//!
//! The estimator is Gauss-Newton without the paper's residual-tolerance stop (as
//! `--no-residual-stop`, `docs/effects.md`, "Worked example"), so that accuracy below
//! the error models' std shows.
//! `cargo test --release -p sheave-cli --test effect_aware -- --nocapture` prints
//! the table (about 5 s in release).

mod common;
use common::*;

use nalgebra::{Matrix3, Vector3};
use sheave_estimate::{ChannelSet, EffectModel, Estimator, GaussNewton, Summary, Termination};
use sheave_model::{Pose, PoseVector, Robot, TensionLaw, rotation_angle};
use sheave_sim::effects::*;
use sheave_sim::envelope::Envelope;
use sheave_sim::scenario::Homing;
use sheave_sim::trajectory::{Trajectory, TrajectorySource};
use sheave_sim::{Effect, Scenario, Simulator, Step};
use std::path::PathBuf;

/// Samples left out at the end of every run (the latency model's held end values:
/// the largest delay here is 2 s = 20 samples).
const TAIL: usize = 25;
/// Samples per IRMA4U run.
const IRMA4U_SAMPLES: usize = 1000;
/// Seed of every simulation.
const SEED: u64 = 11;
/// Relative and absolute tolerances of check 1 (mean errors).
const REL: f64 = 0.10;
const ABS_POS: f64 = 2e-5;
const ABS_ORI: f64 = 1e-4;
/// Per-sample deviation allowed with the effect modelled (check 2): `DEV_REL` of the
/// base run's mean error plus `DEV_POS` or `DEV_ORI`.
const DEV_REL: f64 = 0.03;
const DEV_POS: f64 = 1e-5;
const DEV_ORI: f64 = 5e-5;
/// Ignoring the effect must deviate at least this many times the tolerance of
/// check 2 (check 3).
const WORSE: f64 = 3.0;
/// Smallest logged tension accepted (N, assumed: well clear of slack).
const MIN_TENSION: f64 = 10.0;

type Effects = Vec<Box<dyn Effect>>;

/// Which base a case is simulated on.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Base {
    /// Noise only, rigid cables.
    Noise,
    /// Noise and the robot file's elasticity.
    Elastic,
    /// Noise and a soft IRMA4U rope (EA = 1e4 N, assumed).
    Soft,
}

struct Rig {
    name: &'static str,
    robot: Robot,
    steps: Vec<Step>,
    noise: fn(usize) -> Effects,
    stiffness: f64,
}

fn irma4u_noise(n: usize) -> Effects {
    vec![
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Length,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 5e-4 }); n],
        }),
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Swivel,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 2e-3 }); n],
        }),
        Box::new(AhrsNoise {
            correlation_time: None,
            std: [5.23599e-3, 2.79253e-3, 6.10865e-3],
        }),
    ]
}

fn ipanema3_noise(n: usize) -> Effects {
    vec![
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Length,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 5e-4 }); n],
        }),
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Laser,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 2.5e-4 }); n],
        }),
    ]
}

fn base_effects(rig: &Rig, base: Base) -> Effects {
    let n = rig.robot.cable_count();
    let mut e = (rig.noise)(n);
    let ea = match base {
        Base::Noise => return e,
        Base::Elastic => rig.stiffness,
        Base::Soft => 1e4,
    };
    e.push(Box::new(Elasticity {
        stiffness: vec![ea; n],
        toe_strain: None,
        toe_tension: None,
    }));
    e
}

fn irma4u() -> Rig {
    let robot = Robot::load(repo_path("robots/irma4u.toml")).unwrap();
    let src = TrajectorySource::load(repo_path("models/trajectories/irma4u-scan.toml")).unwrap();
    // A window of the scan around the point nearest the home pose (the middle line
    // of the lowest layer), re-timed to start at 0: well inside the workspace, where
    // every cable stays taut under the effects below (the scan's first line, at
    // y = -0.75 m, leaves cable 3 near 25 N and a drive-side ratio error slackens it).
    let all = src.steps(&robot, Some(12_000)).unwrap();
    let home = robot.home().to_vector();
    let mid = (0..all.len())
        .min_by(|&a, &b| {
            let d = |k: usize| (all[k].pose.fixed_rows::<3>(0) - home.fixed_rows::<3>(0)).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let start = mid - IRMA4U_SAMPLES / 2;
    let t0 = all[start].t;
    let steps = all[start..start + IRMA4U_SAMPLES]
        .iter()
        .map(|s| Step { t: s.t - t0, ..*s })
        .collect();
    Rig {
        name: "irma4u",
        robot,
        steps,
        noise: irma4u_noise,
        stiffness: 1e5,
    }
}

fn ipanema3() -> Rig {
    let robot = Robot::load(repo_path("robots/ipanema3.toml")).unwrap();
    // A straight scan through the home pose (assumed), inside the DCLM grid's
    // x, y in [-1, 1] m at z = 0 (models/trajectories/ipanema3-grid.toml).
    let text = r#"
type = "scan"
speed = 0.05
sample_period = 0.1
samples = 200
waypoints = [[-0.5, -0.25, -0.1, 0.0, 0.0, 0.0], [0.5, 0.25, 0.1, 0.0, 0.0, 0.0]]
"#;
    let trajectory: Trajectory = toml::from_str(text).unwrap();
    let src = TrajectorySource {
        trajectory,
        path: PathBuf::from("ipanema3-short-scan.toml"),
    };
    let steps = src.steps(&robot, Some(200)).unwrap();
    Rig {
        name: "ipanema3",
        robot,
        steps,
        noise: ipanema3_noise,
        stiffness: 8.7e5,
    }
}

/// A simulated run as the estimator reads it, and the scenario with the recorded
/// homing state (the truth file's content).
fn simulate(rig: &Rig, effects: Effects, label: &str) -> (sheave_estimate::Dataset, Scenario) {
    let mut sc = Scenario::from_effects(label, effects);
    let mut sim = Simulator::new(&rig.robot, &sc, SEED)
        .unwrap_or_else(|e| panic!("{}/{label}: {e}", rig.name));
    let ds = sim
        .run(&rig.steps, label, &mut |_, _| {})
        .unwrap_or_else(|e| panic!("{}/{label}: {e}", rig.name));
    let h = sim.homing();
    sc.homing = Homing {
        tension_target: h.tension_target,
        pose: Some(h.pose),
        controller_pose: Some(h.controller_pose),
        tensions: Some(h.tensions.clone()),
        unstretched_lengths: Some(h.unstretched_lengths.clone()),
        encoder_lengths: Some(h.encoder_lengths.clone()),
    };
    (ds, sc)
}

/// One estimation of a run: mean errors and, per sample, the estimate's error as a
/// pose (estimate relative to ground truth), both without the last [`TAIL`] samples.
struct Run {
    pos: f64,
    ori: f64,
    /// Position error vectors `p_est - p_gt` (m).
    dp: Vec<Vector3<f64>>,
    /// Rotation errors `R_gt^T R_est`.
    dr: Vec<Matrix3<f64>>,
}

impl Run {
    fn means(&self) -> (f64, f64) {
        (self.pos, self.ori)
    }

    /// Mean per-sample distance of this run's errors from `other`'s (m, rad): how far
    /// the estimates moved relative to the truth, with the shared noise cancelled.
    fn deviation(&self, other: &Run) -> (f64, f64) {
        let n = self.dp.len() as f64;
        let p = self
            .dp
            .iter()
            .zip(&other.dp)
            .map(|(a, b)| (a - b).norm())
            .sum::<f64>()
            / n;
        let o = self
            .dr
            .iter()
            .zip(&other.dr)
            .map(|(a, b)| rotation_angle(&(b.transpose() * a)))
            .sum::<f64>()
            / n;
        (p, o)
    }
}

fn estimate(
    rig: &Rig,
    channels: &str,
    data: &sheave_estimate::Dataset,
    model: Option<EffectModel>,
) -> Run {
    let set = ChannelSet::load(repo_path(channels), &rig.robot).unwrap();
    let solver = GaussNewton {
        termination: Termination {
            residual_tolerance: false,
            ..Default::default()
        },
        ..Default::default()
    };
    // The ground truth as the estimator's figures use it (resampled under a truth
    // latency the model knows of).
    let prepared = model.as_ref().map(|m| m.prepare(data).unwrap());
    let mut est = Estimator::with_solver(rig.robot.clone(), set, solver);
    if let Some(m) = model {
        est = est.with_effects(m);
    }
    let res = est.estimate(data).unwrap();
    let keep = &res[..res.len() - TAIL];
    let s = Summary::of(keep);
    assert_eq!(s.converged, 1.0, "{}: {:?}", rig.name, s.failures);
    let gt = data.pose_columns(sheave_model::Signal::Truth).unwrap();
    let (mut dp, mut dr) = (Vec::new(), Vec::new());
    for (row, e) in keep.iter().enumerate() {
        let g = PoseVector::from_fn(|k, _| match &prepared {
            Some(p) => p.value(data, row, gt[k]),
            None => data.value(row, gt[k]),
        });
        let (x, g) = (Pose::from_vector(&e.report.pose), Pose::from_vector(&g));
        dp.push(x.position - g.position);
        dr.push(g.rotation().transpose() * x.rotation());
    }
    Run {
        pos: s.pos_err_mean.unwrap(),
        ori: s.ori_err_mean.unwrap(),
        dp,
        dr,
    }
}

/// The smallest logged tension of a run (N), to show no cable went slack.
fn min_tension(rig: &Rig, data: &sheave_estimate::Dataset) -> f64 {
    let mut m = f64::INFINITY;
    for c in rig.robot.cables() {
        if let Some(col) = data.column(&format!("tau_{}", c.index)) {
            for r in 0..data.len() {
                m = m.min(data.value(r, col));
            }
        }
    }
    m
}

struct Case {
    label: &'static str,
    base: Base,
    channels: &'static str,
    effect: Box<dyn Fn(usize) -> Effects>,
}

fn case(
    label: &'static str,
    base: Base,
    channels: &'static str,
    effect: impl Fn(usize) -> Effects + 'static,
) -> Case {
    Case {
        label,
        base,
        channels,
        effect: Box::new(effect),
    }
}

/// `[a, b, c, d]` cycled over `n` cables.
fn per_cable(v: &[f64], n: usize) -> Vec<f64> {
    (0..n).map(|k| v[k % v.len()]).collect()
}

/// Anchor offsets of size `size` (m) in the four directions +x, -y, +z, (-x + y)/sqrt 2,
/// cycled over `n` cables.
fn anchor_offsets(size: f64, n: usize) -> Vec<[f64; 3]> {
    let d = size / 2f64.sqrt();
    let v = [
        [size, 0.0, 0.0],
        [0.0, -size, 0.0],
        [0.0, 0.0, size],
        [-d, d, 0.0],
    ];
    (0..n).map(|k| v[k % 4]).collect()
}

fn latency(channel: ChannelGroup, delay: f64) -> Effects {
    vec![Box::new(Latency { channel, delay })]
}

fn irma4u_cases() -> Vec<Case> {
    const CH: &str = "models/irma4u-constant.toml";
    vec![
        // The toe region of models/scenarios/irma4u-elasticity.toml; EA 5e4 N, the lower
        // end of robots/irma4u.toml's stated range (its 1e5 N moves the estimates by
        // less than check 3 needs on this window).
        case("elasticity", Base::Noise, CH, |n| {
            vec![Box::new(Elasticity {
                stiffness: vec![5e4; n],
                toe_strain: Some(vec![2e-4; n]),
                toe_tension: Some(vec![10.0; n]),
            })]
        }),
        // Weight assumed, enlarged (a heavy rope): the robot file's 0.03 N/m changes the
        // lengths by ~0.1 um here.
        case("sag", Base::Elastic, CH, |n| {
            vec![Box::new(Sag {
                weight_per_length: vec![2.0; n],
            })]
        }),
        // models/scenarios/irma4u-transmission-ratio.toml (the Bologna lab's 1.4-2.6 %).
        case("transmission_ratio", Base::Noise, CH, |_| {
            vec![Box::new(TransmissionRatio {
                errors: vec![0.014, -0.02, 0.026, 0.0],
                in_drive: false,
            })]
        }),
        // A fifth of those in the drive (assumed): IRMA4U's stiff yaw mode turns the
        // full ones into a slack cable 3 over this window, half of them into 6 N.
        case("transmission_ratio (drive)", Base::Elastic, CH, |_| {
            vec![Box::new(TransmissionRatio {
                errors: vec![0.003, -0.004, 0.005, 0.0],
                in_drive: true,
            })]
        }),
        // models/scenarios/irma4u-homing-offset.toml, x2 (assumed, enlarged).
        case("homing_offset", Base::Noise, CH, |_| {
            vec![Box::new(HomingOffset {
                offsets: vec![2e-3, -1e-3, 0.0, 4e-4],
                in_drive: false,
            })]
        }),
        // models/scenarios/irma4u-homing-offset.toml as they are: in the drive, twice
        // these bring a tension down to ~7 N.
        case("homing_offset (drive)", Base::Elastic, CH, |_| {
            vec![Box::new(HomingOffset {
                offsets: vec![1e-3, -5e-4, 0.0, 2e-4],
                in_drive: true,
            })]
        }),
        // 2 mm (assumed).
        case("frame_anchor", Base::Elastic, CH, |n| {
            vec![Box::new(FrameAnchorError {
                offsets: anchor_offsets(2e-3, n),
            })]
        }),
        // models/scenarios/irma4u-platform-anchor.toml, x4 (assumed, enlarged).
        case("platform_anchor", Base::Elastic, CH, |n| {
            vec![Box::new(PlatformAnchorError {
                offsets: anchor_offsets(2e-3, n),
            })]
        }),
        // models/scenarios/irma4u-pulley-radius.toml, x4 (assumed, enlarged).
        case("pulley_radius", Base::Elastic, CH, |_| {
            vec![Box::new(PulleyRadiusError {
                errors: vec![2e-3, 2e-3, -2e-3, 0.0],
            })]
        }),
        // models/scenarios/irma4u-swivel-offset.toml, x5 (assumed, enlarged).
        case("swivel_offset", Base::Noise, CH, |_| {
            vec![Box::new(SwivelOffset {
                offsets: vec![1.75e-2, 0.0, -8.7e-3, 0.0],
            })]
        }),
        // models/scenarios/irma4u-ahrs-misalignment.toml.
        case("ahrs_misalignment", Base::Noise, CH, |_| {
            vec![Box::new(AhrsMisalignment {
                rpy: [3e-3, -2e-3, 1e-2],
            })]
        }),
        // models/scenarios/irma4u-ahrs-bias.toml, x5 (assumed, enlarged).
        case("ahrs_bias", Base::Noise, CH, |_| {
            vec![Box::new(AhrsBias {
                bias: [5e-3, -5e-3, 5e-3],
            })]
        }),
        // Rate assumed, enlarged (models/scenarios/irma4u-yaw-drift.toml: 1e-6 rad/s).
        case("yaw_drift", Base::Noise, CH, |_| {
            vec![Box::new(YawDrift {
                rate: 1e-3,
                random_walk: 0.0,
            })]
        }),
        // Offsets assumed, enlarged (models/scenarios/irma4u-load-cell-offset.toml: 1 N).
        case("load_cell_offset", Base::Soft, CH, |_| {
            vec![Box::new(LoadCellOffset {
                offsets: vec![5.0, -5.0, 4.0, 0.0],
            })]
        }),
        // Gains assumed, enlarged (models/scenarios/irma4u-load-cell-gain.toml: 1 %).
        case("load_cell_gain", Base::Soft, CH, |_| {
            vec![Box::new(LoadCellGain {
                errors: vec![0.1, 0.0, -0.1, 0.05],
            })]
        }),
        // Assumed, enlarged (models/scenarios/irma4u-creep.toml: 2e-7 1/N, 600 s).
        case("creep", Base::Elastic, CH, |n| {
            vec![Box::new(Creep {
                compliance: vec![5e-6; n],
                retardation_time: vec![10.0; n],
                start: CreepStart::Relaxed,
            })]
        }),
        // 2 s (assumed, 20 samples): at 1 cm/s the tensions change too little in
        // models/scenarios/irma4u-latency.toml's 0.2 s for check 3.
        case("latency tension", Base::Soft, CH, |_| {
            latency(ChannelGroup::Tension, 2.0)
        }),
        // models/scenarios/irma4u-latency.toml's 0.2 s, 2 samples.
        case("latency length", Base::Noise, CH, |_| {
            latency(ChannelGroup::Length, 0.2)
        }),
        case("latency truth", Base::Noise, CH, |_| {
            latency(ChannelGroup::Truth, 0.2)
        }),
    ]
}

fn ipanema3_cases() -> Vec<Case> {
    const L: &str = "models/ipanema3-lengths.toml";
    const Z: &str = "models/ipanema3-lasers.toml";
    let fa = |size: f64| {
        move |n: usize| -> Effects {
            vec![Box::new(FrameAnchorError {
                offsets: anchor_offsets(size, n),
            })]
        }
    };
    let pa = |size: f64| {
        move |n: usize| -> Effects {
            vec![Box::new(PlatformAnchorError {
                offsets: anchor_offsets(size, n),
            })]
        }
    };
    vec![
        // The robot file's EA.
        case("elasticity", Base::Noise, L, |n| {
            vec![Box::new(Elasticity {
                stiffness: vec![8.7e5; n],
                toe_strain: None,
                toe_tension: None,
            })]
        }),
        // 1 cm (assumed, enlarged): the encoders are zeroed at home, so an anchor error
        // shows only through its change along the path.
        case("frame_anchor", Base::Elastic, L, fa(1e-2)),
        case("platform_anchor", Base::Elastic, L, pa(1e-2)),
        // Assumed, the size of IRMA4U's.
        case("transmission_ratio", Base::Noise, L, |n| {
            vec![Box::new(TransmissionRatio {
                errors: per_cable(&[0.014, -0.02, 0.026, 0.0], n),
                in_drive: false,
            })]
        }),
        case("homing_offset", Base::Noise, L, |n| {
            vec![Box::new(HomingOffset {
                offsets: per_cable(&[2e-3, -1e-3, 0.0, 4e-4], n),
                in_drive: false,
            })]
        }),
        // models/scenarios/ipanema3-ik.toml's compliance, retardation time assumed
        // short (10 s instead of 1200 s) so that it shows within 20 s.
        case("creep", Base::Elastic, L, |n| {
            vec![Box::new(Creep {
                compliance: vec![1e-6; n],
                retardation_time: vec![10.0; n],
                start: CreepStart::Relaxed,
            })]
        }),
        // 2 mm (assumed): lasers see the absolute straight length.
        case("frame_anchor (lasers)", Base::Elastic, Z, fa(2e-3)),
        case("platform_anchor (lasers)", Base::Elastic, Z, pa(2e-3)),
        // 0.2 s (assumed): 1 cm of path at 5 cm/s.
        case("latency laser", Base::Elastic, Z, |_| {
            latency(ChannelGroup::Laser, 0.2)
        }),
    ]
}

struct Row {
    robot: &'static str,
    label: &'static str,
    plain: (f64, f64),
    blind: (f64, f64),
    aware: (f64, f64),
    base: (f64, f64),
    /// Per-sample deviation from the base run's errors, ignoring the effect.
    blind_dev: (f64, f64),
    /// The same with the effect modelled.
    aware_dev: (f64, f64),
    min_tension: f64,
}

fn run(rig: &Rig, cases: &[Case]) -> Vec<Row> {
    // One base run per (base, channel set).
    let mut bases: Vec<(Base, &str, Run)> = Vec::new();
    let mut rows = Vec::new();
    let n = rig.robot.cable_count();
    for c in cases {
        if !bases.iter().any(|b| b.0 == c.base && b.1 == c.channels) {
            let (data, sc) = simulate(rig, base_effects(rig, c.base), "base");
            let m = EffectModel::from_scenario(&rig.robot, &sc).unwrap();
            bases.push((
                c.base,
                c.channels,
                estimate(rig, c.channels, &data, Some(m)),
            ));
        }
        let base = &bases
            .iter()
            .find(|b| b.0 == c.base && b.1 == c.channels)
            .unwrap()
            .2;
        let mut fx = base_effects(rig, c.base);
        fx.extend((c.effect)(n));
        let (data, sc) = simulate(rig, fx, c.label);
        let aware_model = EffectModel::from_scenario(&rig.robot, &sc)
            .unwrap_or_else(|e| panic!("{}/{}: {e}", rig.name, c.label));
        // The base's effects with this run's homing state.
        let mut blind_sc = Scenario::from_effects("blind", base_effects(rig, c.base));
        blind_sc.homing = sc.homing.clone();
        let blind_model = EffectModel::from_scenario(&rig.robot, &blind_sc).unwrap();
        let plain = estimate(rig, c.channels, &data, None);
        let blind = estimate(rig, c.channels, &data, Some(blind_model));
        let aware = estimate(rig, c.channels, &data, Some(aware_model));
        rows.push(Row {
            robot: rig.name,
            label: c.label,
            plain: plain.means(),
            blind: blind.means(),
            aware: aware.means(),
            base: base.means(),
            blind_dev: blind.deviation(base),
            aware_dev: aware.deviation(base),
            min_tension: min_tension(rig, &data),
        });
    }
    rows
}

fn print(rows: &[Row]) {
    println!(
        "\nMean errors (pos mm, ori mrad) over each run; dev = mean per-sample distance of the errors from the base run's"
    );
    println!(
        "| robot | effect | plain pos | plain ori | blind pos | blind ori | aware pos | aware ori | base pos | base ori | blind dev pos | blind dev ori | aware dev pos | aware dev ori | min tau [N] |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let f = |v: (f64, f64)| format!("{:.4} | {:.4}", 1e3 * v.0, 1e3 * v.1);
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            r.robot,
            r.label,
            f(r.plain),
            f(r.blind),
            f(r.aware),
            f(r.base),
            f(r.blind_dev),
            f(r.aware_dev),
            r.min_tension,
        );
    }
}

fn check(rows: &[Row]) -> Vec<String> {
    let mut bad = Vec::new();
    for r in rows {
        let what = format!("{} {}", r.robot, r.label);
        if (r.aware.0 - r.base.0).abs() > REL * r.base.0 + ABS_POS {
            bad.push(format!(
                "{what}: aware mean position error {:.3e} m vs base {:.3e} m",
                r.aware.0, r.base.0
            ));
        }
        if (r.aware.1 - r.base.1).abs() > REL * r.base.1 + ABS_ORI {
            bad.push(format!(
                "{what}: aware mean orientation error {:.3e} rad vs base {:.3e} rad",
                r.aware.1, r.base.1
            ));
        }
        let dev_pos = DEV_REL * r.base.0 + DEV_POS;
        let dev_ori = DEV_REL * r.base.1 + DEV_ORI;
        if r.aware_dev.0 > dev_pos || r.aware_dev.1 > dev_ori {
            bad.push(format!(
                "{what}: aware estimates deviate from the base run's by {:.3e} m, {:.3e} rad",
                r.aware_dev.0, r.aware_dev.1
            ));
        }
        if r.blind_dev.0 < WORSE * dev_pos && r.blind_dev.1 < WORSE * dev_ori {
            bad.push(format!(
                "{what}: the effect is too small to test: ignoring it moves the estimates by only {:.3e} m, {:.3e} rad",
                r.blind_dev.0, r.blind_dev.1
            ));
        }
        if r.min_tension < MIN_TENSION {
            bad.push(format!(
                "{what}: a logged tension fell to {:.1} N: a cable may have gone slack",
                r.min_tension
            ));
        }
    }
    bad
}

#[test]
fn effect_aware_estimation_matches_the_noise_floor() {
    let t0 = std::time::Instant::now();
    let mut rows = run(&irma4u(), &irma4u_cases());
    rows.extend(run(&ipanema3(), &ipanema3_cases()));
    print(&rows);
    println!("\n({:.1} s)", t0.elapsed().as_secs_f64());
    let bad = check(&rows);
    assert!(bad.is_empty(), "\n{}", bad.join("\n"));
}
