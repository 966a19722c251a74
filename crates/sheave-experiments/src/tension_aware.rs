//! The tension-aware paper's experiment on IRMA4U (`sheave reproduce tension-aware`,
//! docs/reproductions/tension-aware.md).
//!
//! 1. Simulate the quasi-static workspace scan (73,891 configurations at 1 cm/s) with
//!    the scenario's low-tension effects.
//! 2. Split by trajectory segment: even segment ids train, odd ids test (whole
//!    segments, so no test sample sits inside a training line).
//! 3. Identify constant, linear and inverse models on the training part (Table 1).
//! 4. Estimate every test configuration with each model (weights 1/e^2, thresholds
//!    T_i = e_i, warm starts) and report Table 2 beside the paper's figures.

use crate::files::{Repo, io_error, write_models};
use crate::progress::Progress;
use serde::Serialize;
use serde_json::json;
use sheave_estimate::{ChannelSet, Estimator, Summary};
use sheave_identify::{ChannelModels, Options, Quantity, error_samples, identify, model_file};
use sheave_model::{Dataset, Error, Robot, Signal};
use sheave_sim::{Scenario, Simulator, TrajectorySource};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What the reproduction runs on; files as the user names them, found through a
/// [`Repo`].
#[derive(Clone, Debug)]
pub struct Inputs {
    /// Robot description (`robots/irma4u.toml`).
    pub robot: String,
    /// Simulator scenario, the effects switched on
    /// (`models/scenarios/irma4u-tension-aware.toml`).
    pub scenario: String,
    /// Trajectory file (`models/trajectories/irma4u-scan.toml`).
    pub trajectory: String,
    /// Use only the first N configurations of the trajectory.
    pub samples: Option<usize>,
    /// Random seed of the simulation.
    pub seed: u64,
}

/// The reproduction's results: Table 1 (the identified models) and Table 2 (the
/// estimation of the test segments with each model).
pub struct Reproduction {
    /// The robot.
    pub robot: Robot,
    /// The identified models, one per channel (Table 1).
    pub models: Vec<ChannelModels>,
    /// The identification options used.
    pub options: Options,
    /// Table 2: per model kind (`constant`, `linear`, `inverse`), its figures.
    pub results: Vec<(&'static str, Row)>,
    /// The simulated dataset (all configurations).
    pub data: Dataset,
    /// Training configurations (even segments).
    pub train: usize,
    /// Test configurations (odd segments).
    pub test: usize,
    /// Wall-clock time of the simulation (s).
    pub sim_seconds: f64,
    /// Wall-clock time of the whole run (s).
    pub all_seconds: f64,
    /// The scenario's `name` and `description`.
    pub scenario: [String; 2],
}

/// The shipped scenario whose noise envelopes are the paper's Table 1.
pub const TABLE1_SCENARIO: &str = "irma4u-tension-aware";

/// Where the identified models come from, as their files say.
const SOURCE: &str = "the simulated training segments";

/// The paper's Table 2, per model: pos mean, pos max (cm), ori mean, ori max (deg),
/// time mean, time max (ms), iter mean, iter max.
const PAPER_TABLE2: [(&str, [f64; 8]); 3] = [
    (
        "constant",
        [0.571, 1.260, 0.431, 0.849, 8.4, 39.8, 3.047, 5.0],
    ),
    (
        "linear",
        [0.616, 1.438, 0.465, 0.907, 3.6, 37.3, 0.824, 5.0],
    ),
    (
        "inverse",
        [0.658, 1.679, 0.496, 0.980, 3.7, 28.3, 0.689, 5.0],
    ),
];

/// The paper's Table 1 as printed (cm, deg): StD, linear a, b, inverse d, c.
const PAPER_TABLE1_LEN: [[f64; 5]; 4] = [
    [0.39, 0.9213, -0.0038, 0.30, 20.68],
    [0.26, 0.7164, -0.0054, 0.04, 17.11],
    [0.10, 0.2090, -0.0002, 0.16, 2.22],
    [0.15, 0.3877, -0.0014, 0.24, 2.68],
];
const PAPER_TABLE1_SWIVEL: [[f64; 5]; 4] = [
    [0.22, 0.6066, -0.0024, 0.2717, 9.2740],
    [0.62, 1.6844, -0.0106, 0.6011, 19.5473],
    [0.28, 0.7017, -0.0026, 0.3102, 10.7300],
    [0.38, 0.8340, -0.0050, 0.3229, 8.6496],
];

/// Table 2 figures of one model, SI units (m, rad, us).
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Mean position error (m).
    pub pos_err_mean: f64,
    /// Max position error (m).
    pub pos_err_max: f64,
    /// Mean orientation error (rad).
    pub ori_err_mean: f64,
    /// Max orientation error (rad).
    pub ori_err_max: f64,
    /// Mean time per solve (us).
    pub time_mean_us: f64,
    /// Max time per solve (us).
    pub time_max_us: f64,
    /// Mean iterations.
    pub iter_mean: f64,
    /// Max iterations.
    pub iter_max: u32,
    /// Fraction of solves that converged.
    pub converged: f64,
}

fn row(s: &Summary) -> Row {
    Row {
        pos_err_mean: s.pos_err_mean.unwrap_or(f64::NAN),
        pos_err_max: s.pos_err_max.unwrap_or(f64::NAN),
        ori_err_mean: s.ori_err_mean.unwrap_or(f64::NAN),
        ori_err_max: s.ori_err_max.unwrap_or(f64::NAN),
        time_mean_us: s.time_mean_us,
        time_max_us: s.time_max_us,
        iter_mean: s.iter_mean,
        iter_max: s.iter_max,
        converged: s.converged,
    }
}

/// Runs the reproduction: simulate, split by segment parity, identify on the even
/// segments, estimate the odd ones with each model.
pub fn run(a: &Inputs, repo: &Repo, progress: Progress) -> Result<Reproduction, Error> {
    let t_all = Instant::now();
    let robot = Robot::load(repo.file(&a.robot)?)?;
    let scenario = Scenario::load(repo.file(&a.scenario)?)?;
    let traj = TrajectorySource::load(repo.file(&a.trajectory)?)?;
    let steps = traj.steps(&robot, a.samples)?;
    let mut sim = Simulator::new(&robot, &scenario, a.seed)?;
    let pb = progress.bar(steps.len() as u64, "simulating");
    let t_sim = Instant::now();
    let data = sim.run(&steps, &a.trajectory, &mut |done, _| {
        pb.set_position(done as u64)
    })?;
    pb.finish_and_clear();
    let sim_seconds = t_sim.elapsed().as_secs_f64();

    // Split by segment parity.
    let seg = data
        .signal(Signal::Segment)
        .expect("the simulator writes `segment`");
    let parity = |p: i64| -> Vec<usize> {
        (0..data.len())
            .filter(|&r| (data.value(r, seg) as i64).rem_euclid(2) == p)
            .collect()
    };
    let train_ds = data.select(&parity(0), "simulated-train.csv");
    let test_ds = data.select(&parity(1), "simulated-test.csv");
    if train_ds.len() < 100 || test_ds.is_empty() {
        return Err(Error::other(
            a.trajectory.clone(),
            format!(
                "{} training and {} test configurations after the segment split",
                train_ds.len(),
                test_ds.len()
            ),
            "simulate more samples (--samples)",
        ));
    }

    // Identification on the training part.
    let opt = Options::default();
    let rows: Vec<usize> = (0..train_ds.len()).collect();
    let models = identify(error_samples(&robot, &train_ds, &rows)?, &opt);

    // Estimation of the test part with each model.
    let mut results = Vec::new();
    for kind in ["constant", "linear", "inverse"] {
        let text = model_file(&robot, &models, kind, &opt, SOURCE)?;
        let set = ChannelSet::from_toml_str(&text, &format!("{kind}.toml"), &robot)?;
        let est = Estimator::new(robot.clone(), set);
        let pb = progress.bar(test_ds.len() as u64, &format!("estimating ({kind})"));
        let r = est.estimate_with_progress(&test_ds, &|k| pb.inc(k))?;
        pb.finish_and_clear();
        results.push((kind, row(&Summary::of(&r))));
    }
    Ok(Reproduction {
        robot,
        models,
        options: opt,
        results,
        train: train_ds.len(),
        test: test_ds.len(),
        data,
        sim_seconds,
        all_seconds: t_all.elapsed().as_secs_f64(),
        scenario: [scenario.name.clone(), scenario.description.clone()],
    })
}

impl Reproduction {
    /// The tables as text (what `sheave reproduce tension-aware` prints).
    pub fn text(&self) -> String {
        let mut s = text_report(
            &self.models,
            &self.results,
            self.data.len(),
            self.train,
            self.test,
            self.sim_seconds,
            self.all_seconds,
        );
        // The provenance of Table 1, after the timing line.
        let at = s.find("\n\n").map_or(s.len(), |k| k + 1);
        s.insert_str(at, &self.provenance());
        s.push_str(&self.headline());
        s
    }

    /// What the simulated noise is, and so what Table 1 can show.
    fn provenance(&self) -> String {
        let [name, description] = &self.scenario;
        if name == TABLE1_SCENARIO {
            format!(
                "noise: scenario `{name}` injects the paper's Table 1 envelopes (lengths linear, swivels inverse), so the identified Table 1 is a round trip of what was injected, not independent evidence for the paper's figures; Table 2 is the comparison\n"
            )
        } else {
            format!("noise: scenario `{name}` ({description})\n")
        }
    }

    /// The paper's headline: the relative reduction of the mean time per solve (and of
    /// the mean iterations) of the tension-aware models against the standard deviation.
    fn headline(&self) -> String {
        let by = |f: fn(&Row) -> f64, k: usize| -> Vec<String> {
            let base = self.results.first().map_or(f64::NAN, |(_, r)| f(r));
            self.results
                .iter()
                .enumerate()
                .skip(1)
                .map(|(j, (kind, r))| {
                    let paper = PAPER_TABLE2[j].1[k];
                    format!(
                        "{kind} {:+.1} % [paper {:+.1} %]",
                        100.0 * (f(r) - base) / base,
                        100.0 * (paper - PAPER_TABLE2[0].1[k]) / PAPER_TABLE2[0].1[k]
                    )
                })
                .collect()
        };
        format!(
            "against the standard deviation: mean time per solve {}; mean iterations {}\n",
            by(|r| r.time_mean_us, 4).join(", "),
            by(|r| r.iter_mean, 6).join(", ")
        )
    }

    /// Table 2 as JSON, one object per model kind.
    pub fn json(&self) -> serde_json::Value {
        json_report(&self.results)
    }

    /// Writes the fitted `models/*.toml` and `models/plots/*.svg`, `tables.txt`,
    /// `results.json` and the simulated dataset `simulated.csv` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        write_models(
            &self.robot,
            &self.models,
            &self.options,
            SOURCE,
            &dir.join("models"),
            true,
        )?;
        let p = dir.join("tables.txt");
        std::fs::write(&p, self.text()).map_err(|e| io_error(&p, e))?;
        let p = dir.join("results.json");
        std::fs::write(&p, self.json().to_string()).map_err(|e| io_error(&p, e))?;
        let p = dir.join("simulated.csv");
        let mut f =
            std::io::BufWriter::new(std::fs::File::create(&p).map_err(|e| io_error(&p, e))?);
        self.data.write_csv(&mut f).map_err(|e| io_error(&p, e))?;
        use std::io::Write as _;
        f.flush().map_err(|e| io_error(&p, e))
    }
}

fn json_report(results: &[(&str, Row)]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (k, r) in results {
        m.insert(k.to_string(), json!(r));
    }
    serde_json::Value::Object(m)
}

/// A Table 2 line: label, the figure of a row, the column of the paper's table.
type Line = (&'static str, fn(&Row) -> f64, usize);

fn text_report(
    models: &[ChannelModels],
    results: &[(&str, Row)],
    n: usize,
    n_train: usize,
    n_test: usize,
    sim_s: f64,
    all_s: f64,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Tension-aware error models on IRMA4U (simulated): {n} configurations, {n_train} train (even segments), {n_test} test (odd segments)"
    );
    let _ = writeln!(s, "simulation {sim_s:.1} s, whole run {all_s:.1} s\n");
    let _ = writeln!(
        s,
        "Table 1 (identified on the training segments; paper's figures in brackets)"
    );
    for (q, paper, scale, unit) in [
        (Quantity::CableLength, &PAPER_TABLE1_LEN, 100.0, "cm"),
        (
            Quantity::SwivelAngle,
            &PAPER_TABLE1_SWIVEL,
            180.0 / std::f64::consts::PI,
            "deg",
        ),
    ] {
        let _ = writeln!(
            s,
            "{} [{unit}]",
            if q == Quantity::CableLength {
                "cable length"
            } else {
                "swivel angle"
            }
        );
        let _ = writeln!(
            s,
            "{:<6}{:>17}  {:<44}{:<40}",
            "cable", "StD", "linear a + b tau", "inverse d + c/tau"
        );
        for m in models.iter().filter(|m| m.samples.quantity == q) {
            let c = m.samples.cable.unwrap_or(1);
            let p = paper[c - 1];
            let (lin, inv) = (m.linear_text(scale), m.inverse_text(scale));
            let _ = writeln!(
                s,
                "{:<6}{:>8.3} [{:>6.2}]  {:<44}{:<40}",
                c,
                m.std * scale,
                p[0],
                format!("{lin} [{} - {} tau]", p[1], -p[2]),
                format!("{inv} [{} + {}/tau]", p[3], p[4]),
            );
        }
    }
    let ahrs: Vec<String> = models
        .iter()
        .filter(|m| matches!(m.samples.quantity, Quantity::Ahrs(_)))
        .map(|m| format!("{} {:.3} deg", m.samples.label, m.std.to_degrees()))
        .collect();
    let _ = writeln!(
        s,
        "AHRS StDs: {} [paper 0.30, 0.16, 0.35 deg]\n",
        ahrs.join(", ")
    );
    let _ = writeln!(s, "Table 2 (test segments; paper's figures in brackets)");
    let _ = writeln!(
        s,
        "{:<26}{:>22}{:>22}{:>22}",
        "", "standard deviation", "linear model", "inverse model"
    );
    let lines: [Line; 8] = [
        ("avg. position error [cm]", |r| r.pos_err_mean * 100.0, 0),
        ("max. position error [cm]", |r| r.pos_err_max * 100.0, 1),
        (
            "avg. orientation err [deg]",
            |r| r.ori_err_mean.to_degrees(),
            2,
        ),
        (
            "max. orientation err [deg]",
            |r| r.ori_err_max.to_degrees(),
            3,
        ),
        ("avg. time [ms]", |r| r.time_mean_us / 1e3, 4),
        ("max. time [ms]", |r| r.time_max_us / 1e3, 5),
        ("avg. iterations", |r| r.iter_mean, 6),
        ("max. iterations", |r| r.iter_max as f64, 7),
    ];
    for (name, f, k) in lines {
        let _ = write!(s, "{name:<26}");
        for (j, (_, r)) in results.iter().enumerate() {
            let v = f(r);
            let cell = if (4..=5).contains(&k) {
                format!("{v:.4} [{}]", PAPER_TABLE2[j].1[k])
            } else {
                format!("{v:.3} [{}]", PAPER_TABLE2[j].1[k])
            };
            let _ = write!(s, "{cell:>22}");
        }
        let _ = writeln!(s);
    }
    let conv: Vec<String> = results
        .iter()
        .map(|(k, r)| format!("{k} {:.2} %", 100.0 * r.converged))
        .collect();
    let _ = writeln!(s, "converged: {}", conv.join(", "));
    s
}
