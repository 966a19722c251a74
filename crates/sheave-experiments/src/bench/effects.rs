//! `sheave bench --effects`: the cost of effect-aware estimation per solve, for each
//! supported effect alone and for all of them together, on IRMA4U's 11-channel
//! problem (`docs/effects.md`, "Cost"). Figures are printed, never asserted.

use super::Options;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sheave_estimate::effect_model::{
    EffectParams, FixedSettings, HomingReference, RowEffects, static_tensions,
};
use sheave_estimate::{
    AnySolver, ChannelSet, EffectModel, Estimator, GaussNewton, Termination, Workspace,
};
use sheave_model::{Error, Pose, PoseVector, Robot};
use std::fmt::Write as _;
use std::time::Instant;

/// One timed configuration.
struct Config {
    name: &'static str,
    model: Option<EffectModel>,
}

/// Plausible magnitudes (assumed; the scale of `models/scenarios/irma4u-*.toml`).
fn configs(robot: &Robot) -> Result<Vec<Config>, Error> {
    let n = robot.cable_count();
    let homing = HomingReference::resolve(robot, &Default::default(), "bench")?;
    let make = |f: &dyn Fn(&mut EffectParams, &mut FixedSettings)| {
        let mut p = EffectParams::zero(n);
        let mut s = FixedSettings::default();
        f(&mut p, &mut s);
        EffectModel::new(robot, p, s, homing.clone())
    };
    type Setter = fn(&mut EffectParams, &mut FixedSettings, usize);
    let list: [(&'static str, Setter); 15] = [
        ("nominal effect model", |_, _, _| {}),
        ("elasticity", |p, _, n| p.compliance = vec![1e-5; n]),
        ("elasticity, toe region", |p, s, n| {
            p.compliance = vec![1e-5; n];
            s.toe = Some(vec![(2e-4, 10.0); n]);
        }),
        ("sag (with elasticity)", |p, _, n| {
            p.compliance = vec![1e-5; n];
            p.sag_weight = vec![0.03; n];
        }),
        ("transmission_ratio", |p, _, n| {
            p.ratio_sensor = vec![0.014; n]
        }),
        ("homing_offset", |p, _, n| p.homing_sensor = vec![1e-3; n]),
        ("frame_anchor", |p, _, n| {
            p.frame_anchor = vec![Vector3::new(1e-3, 0.0, -1e-3); n]
        }),
        ("platform_anchor", |p, _, n| {
            p.platform_anchor = vec![Vector3::new(5e-4, 0.0, 0.0); n]
        }),
        ("pulley_radius", |p, _, n| p.pulley_radius = vec![5e-4; n]),
        ("swivel_offset", |p, _, n| p.swivel_offset = vec![3e-3; n]),
        ("ahrs_misalignment", |p, _, _| {
            p.ahrs_misalignment = [3e-3, -2e-3, 1e-2]
        }),
        ("ahrs_bias + yaw_drift", |p, _, _| {
            p.ahrs_bias = [1e-3, -1e-3, 0.0];
            p.yaw_drift = 1e-6;
        }),
        ("load_cell offset, gain (with elasticity)", |p, _, n| {
            p.compliance = vec![1e-5; n];
            p.load_cell_offset = vec![1.0; n];
            p.load_cell_gain = vec![0.01; n];
        }),
        ("creep (with elasticity)", |p, _, n| {
            p.compliance = vec![1e-5; n];
            p.creep_compliance = vec![1e-6; n];
        }),
        ("all of the above", |p, s, n| {
            p.compliance = vec![1e-5; n];
            s.toe = Some(vec![(2e-4, 10.0); n]);
            p.sag_weight = vec![0.03; n];
            p.ratio_sensor = vec![0.014; n];
            p.homing_sensor = vec![1e-3; n];
            p.frame_anchor = vec![Vector3::new(1e-3, 0.0, -1e-3); n];
            p.platform_anchor = vec![Vector3::new(5e-4, 0.0, 0.0); n];
            p.pulley_radius = vec![5e-4; n];
            p.swivel_offset = vec![3e-3; n];
            p.ahrs_misalignment = [3e-3, -2e-3, 1e-2];
            p.ahrs_bias = [1e-3, -1e-3, 0.0];
            p.yaw_drift = 1e-6;
            p.load_cell_offset = vec![1.0; n];
            p.load_cell_gain = vec![0.01; n];
            p.creep_compliance = vec![1e-6; n];
        }),
    ];
    let mut out = vec![Config {
        name: "no effects (plain estimator)",
        model: None,
    }];
    for (name, f) in list {
        out.push(Config {
            name,
            model: Some(make(&|p, s| f(p, s, n))?),
        });
    }
    Ok(out)
}

/// One sample: its inputs to the effect model, measurements, weights, start.
struct Sample {
    row: RowEffects,
    z: Vec<f64>,
    x0: PoseVector,
}

/// The cost of each configuration.
pub struct EffectCosts {
    /// Samples per configuration.
    pub samples: usize,
    /// Rounds over the samples.
    pub rounds: usize,
    /// Per configuration: name, median time per solve (ns), mean iterations.
    pub results: Vec<(&'static str, f64, f64)>,
}

/// Runs the effects benchmark.
pub fn run(args: &Options) -> Result<EffectCosts, Error> {
    let robot_path = super::resolve(&args.robots, "robots", "irma4u.toml", "--robots")?;
    let model_path = super::resolve(&args.models, "models", "irma4u-constant.toml", "--models")?;
    let robot = Robot::load(&robot_path)?;
    let set = ChannelSet::load(&model_path, &robot)?;
    let n_samples = args.samples.clamp(1, 100_000);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let truths: Vec<PoseVector> = (0..n_samples)
        .map(|_| {
            Pose::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(0.5..0.7),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.01..0.01),
            )
            .to_vector()
        })
        .collect();
    let solver = AnySolver::GaussNewton(GaussNewton {
        termination: Termination::to_optimum(),
        ..GaussNewton::default()
    });
    let weights: Vec<f64> = set
        .specs
        .iter()
        .map(|s| {
            s.error
                .weight_and_tolerance(Some(50.0))
                .map(|w| w.0)
                .unwrap_or(1.0)
        })
        .collect();
    let mut results = Vec::new();
    for cfg in configs(&robot)? {
        let fresh = ChannelSet::load(&model_path, &robot)?;
        let mut est = Estimator::with_solver(robot.clone(), fresh, solver);
        let builtins: Vec<_> = set
            .specs
            .iter()
            .map(|s| s.channel.builtin(&robot).expect("built-in channels"))
            .collect();
        let reference = match &cfg.model {
            Some(m) => m.clone(),
            None => EffectModel::nominal(&robot)?,
        };
        let mut samples = Vec::with_capacity(n_samples);
        for (k, x) in truths.iter().enumerate() {
            let mut row = RowEffects::new(robot.cable_count());
            row.t = 100.0 + k as f64;
            let tau = static_tensions(&robot, x, None).map_err(|e| {
                Error::other(
                    format!("bench: effects, sample {}", k + 1),
                    e.to_string(),
                    "check the robot file's home pose",
                )
            })?;
            for (c, t) in row.cables.iter_mut().zip(&tau) {
                c.tension = t.max(1.0);
                c.usable = true;
                c.creep = 1e-5;
            }
            let z: Result<Vec<f64>, _> = builtins
                .iter()
                .map(|b| reference.predict(*b, x, &row, None).map(|v| v.0))
                .collect();
            let Ok(z) = z else { continue };
            let mut x0 = *x;
            x0[0] += 0.01;
            x0[3] += 0.005;
            samples.push(Sample { row, z, x0 });
        }
        if let Some(m) = cfg.model {
            est = est.with_effects(m);
        }
        let mut ws: Workspace = est.workspace();
        let mut times = Vec::new();
        let mut iters = 0u64;
        for _ in 0..args.rounds.clamp(1, 1000) {
            for s in &samples {
                for (k, z) in s.z.iter().enumerate() {
                    ws.set(k, *z, weights[k], 1e-9);
                }
                ws.effects.clone_from(&s.row);
                let t0 = Instant::now();
                let r = est.solve_in(&mut ws, &s.x0);
                times.push(t0.elapsed().as_nanos() as f64);
                iters += r.iterations as u64;
            }
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        results.push((cfg.name, median, iters as f64 / times.len() as f64));
    }
    Ok(EffectCosts {
        samples: n_samples,
        rounds: args.rounds,
        results,
    })
}

impl EffectCosts {
    /// The table as text.
    pub fn text(&self) -> String {
        let base = self.results[0].1;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "effect-aware IRMA4U solves (Gauss-Newton, {} samples x {} rounds, noise-free, 1 cm / 0.3 deg start offset):",
            self.samples, self.rounds
        );
        let _ = writeln!(
            s,
            "{:<42} {:>10} {:>8} {:>9}",
            "configuration", "median ns", "iter", "x plain"
        );
        for (n, m, i) in &self.results {
            let _ = writeln!(s, "{n:<42} {m:>10.0} {i:>8.2} {:>9.2}", m / base);
        }
        s
    }

    /// The table as JSON (`{"effects_bench": [...]}`).
    pub fn json(&self) -> serde_json::Value {
        let base = self.results[0].1;
        let v: Vec<_> = self
            .results
            .iter()
            .map(|(n, m, i)| serde_json::json!({"config": n, "median_ns": m, "iterations": i, "ratio_to_plain": m / base}))
            .collect();
        serde_json::json!({"effects_bench": v})
    }
}
