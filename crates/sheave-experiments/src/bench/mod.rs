//! sheave's own solver timings (`sheave bench`), the shared harness of the peer
//! comparison (`sheave-bench`, crates/sheave-bench, which adds the
//! `levenberg-marquardt` crate and keeps it out of the `sheave` binary), and the cost
//! of effect-aware estimation (`sheave bench --effects`). docs/estimation.md,
//! "Performance", says what is timed and how; figures are printed, never asserted.
//!
//! The samples: random valid poses around the robot's home pose, measurements by
//! inverse kinematics through the library's own channel predictions, plus Gaussian
//! noise `noise * e_i` (`e_i` the error model's expected error; noise 0 is
//! noise-free), wrapped for angles; starts 1 cm from the true position in a random
//! direction and 0.5 deg from the true rotation about a random axis. The timing: no
//! I/O or allocation inside the timed loop, inputs and results through `black_box`,
//! one untimed warm-up pass, then `rounds` passes over all samples, every solver
//! taking its turn on each sample, each timed batch being [`BATCH`] consecutive
//! solves of one sample; the figure is the median per-solve time over all batches.

use sheave_model::Error;
pub mod effects;
mod own;
pub mod problem;
pub mod timing;

pub use own::{Own, figures_json, header, run as own, stops, table};
pub use problem::{Cache, Lowered, PoseBox, Problem, Sample, load, offset_start};
pub use timing::{
    Figures, Outcome, Runner, counted_evaluations, counted_solves, eval_runner, figures, set_times,
    sheave_runner, sheave_solve, time_all,
};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sheave_estimate::{AnySolver, GaussNewton, LevenbergMarquardt};
use std::path::{Path, PathBuf};

/// Consecutive solves of one sample per timed batch (amortises the clock reads).
pub const BATCH: u32 = 4;
/// Warm-start offsets from the truth: position (m) and rotation angle (rad).
pub const START_OFFSET: (f64, f64) = (0.01, 0.5 * std::f64::consts::PI / 180.0);
/// The tension-aware paper's mean time per solve (ms), for the ratio in the report.
pub const PAPER_MS: f64 = 3.6;
/// Target (docs/estimation.md, "Performance"): median IRMA4U Gauss-Newton solve (ns),
/// on a quiet machine.
pub const TARGET_GN_NS: f64 = 1000.0;
/// Target: one evaluation of IRMA4U's 11 residuals and rows (ns).
pub const TARGET_EVAL_NS: f64 = 250.0;
/// Target: sheave's time per evaluation beyond the shared evaluation (ns).
pub const TARGET_OVERHEAD_NS: f64 = 150.0;
/// The command of the peer comparison, printed by `sheave bench`.
pub const PEER_COMMAND: &str = "cargo run --release -p sheave-bench --";

/// Memory assumed per sample and robot beyond the timing records: the sample, its
/// measurements and one workspace per solver (bytes, assumed from the types' sizes,
/// rounded up).
const BYTES_PER_SAMPLE: f64 = 4096.0;
/// Timed runners of the peer comparison (the most of any benchmark here).
const MAX_RUNNERS: f64 = 9.0;

/// The benchmark's options (the flags of `sheave bench` and `sheave-bench`).
#[derive(Clone, Debug)]
pub struct Options {
    /// Random poses per robot; every solver solves each from the same start.
    pub samples: usize,
    /// Directory holding irma4u.toml and ipanema3.toml (default: ./robots, else the
    /// checkout's robots/).
    pub robots: Option<PathBuf>,
    /// Directory holding irma4u-constant.toml and ipanema3-lengths.toml (default:
    /// ./models, else the checkout's models/).
    pub models: Option<PathBuf>,
    /// Timed passes over all samples, the solvers interleaved.
    pub rounds: usize,
    /// Measurement noise in units of each channel's expected error e_i (0: noise-free).
    pub noise: f64,
    /// Seed of the sample generator.
    pub seed: u64,
}

/// The memory a benchmark of `samples` samples and `rounds` rounds needs (bytes,
/// about): the samples of both robots and every runner's per-batch times.
pub fn memory_needed(samples: usize, rounds: usize) -> f64 {
    let (n, r) = (samples as f64, rounds as f64);
    2.0 * n * BYTES_PER_SAMPLE + MAX_RUNNERS * n * r * 8.0
}

/// The memory available to the process (bytes): `MemAvailable` of /proc/meminfo on
/// Linux, else 4 GiB (assumed).
fn memory_available() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(4.0 * 1024.0 * 1024.0 * 1024.0, |kib| kib * 1024.0)
}

impl Options {
    /// Refuses zero samples or rounds, a negative or non-finite noise, and sizes whose
    /// samples and timing records do not fit in the available memory (with the figure
    /// they would need).
    pub fn validate(&self) -> Result<(), Error> {
        if self.samples == 0 || self.rounds == 0 {
            return Err(Error::other(
                "bench",
                "--samples and --rounds must be at least 1",
                "give whole numbers of 1 or more",
            ));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(Error::other(
                "bench",
                format!("--noise {} is not a finite number >= 0", self.noise),
                "give the noise in units of each channel's expected error, e.g. 1",
            ));
        }
        let need = memory_needed(self.samples, self.rounds);
        let have = memory_available();
        if need > have {
            return Err(Error::other(
                "bench",
                format!(
                    "--samples {} with --rounds {} needs about {} of memory for the samples and timings, more than the {} available",
                    self.samples,
                    self.rounds,
                    bytes(need),
                    bytes(have)
                ),
                format!(
                    "give fewer samples or rounds (the default is 1000 x 30, about {})",
                    bytes(memory_needed(1000, 30))
                ),
            ));
        }
        Ok(())
    }
}

/// A count option (`--samples`, `--rounds`): a whole number, also written in
/// scientific notation (`1e6`), so that a size that does not fit is refused by
/// [`Options::validate`] with the memory it would need rather than by the parser.
pub fn parse_count(s: &str) -> Result<usize, Error> {
    if let Ok(n) = s.parse::<usize>() {
        return Ok(n);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < usize::MAX as f64 => {
            Ok(v as usize)
        }
        _ => Err(Error::unplaced(
            format!("`{s}` is not a whole number of at most {}", usize::MAX),
            "give e.g. 1000 or 1e3",
        )),
    }
}

/// `b` bytes for people (MB, GB, TB, ...).
fn bytes(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    if k + 1 == units.len() && v >= 1000.0 {
        return format!("{b:.1e} B");
    }
    format!("{v:.1} {}", units[k])
}

/// The two benchmark problems with their samples drawn.
pub struct Setup {
    /// IRMA4U: 4 cable lengths, 4 swivel angles, 3 AHRS angles.
    pub irma: Problem,
    /// IPAnema 3: 8 cable lengths.
    pub ipa: Problem,
}

/// Loads both problems and draws `opts.samples` samples of each (IRMA4U first, from
/// one generator seeded with `opts.seed`).
pub fn setup(opts: &Options) -> Result<Setup, Error> {
    opts.validate()?;
    let robots = |f| resolve(&opts.robots, "robots", f, "--robots");
    let models = |f| resolve(&opts.models, "models", f, "--models");
    let mut irma = load(
        "irma4u",
        &robots("irma4u.toml")?,
        &models("irma4u-constant.toml")?,
    )?;
    let mut ipa = load(
        "ipanema3",
        &robots("ipanema3.toml")?,
        &models("ipanema3-lengths.toml")?,
    )?;
    let deg = std::f64::consts::PI / 180.0;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    irma.draw(
        opts.samples,
        PoseBox([0.25, 0.25, 0.05, 3.0 * deg, 3.0 * deg, 10.0 * deg]),
        opts.noise,
        &mut rng,
    )?;
    ipa.draw(
        opts.samples,
        PoseBox([0.5, 0.5, 0.5, 5.0 * deg, 5.0 * deg, 5.0 * deg]),
        opts.noise,
        &mut rng,
    )?;
    Ok(Setup { irma, ipa })
}

/// The `--count WORKLOAD` mode: `rounds` untimed passes of one workload over the
/// samples, for an instruction count under callgrind (docs/estimation.md,
/// "Performance"): `gn`, `lm` (IRMA4U), `ipanema3` (GN), `eval` (one evaluation of
/// IRMA4U's residuals and rows per sample), `none` (the setup alone). Returns the
/// line to print.
pub fn count(opts: &Options, what: &str) -> Result<String, Error> {
    let Setup { irma, ipa } = setup(opts)?;
    let gn = irma.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let lm = irma.estimator(AnySolver::LevenbergMarquardt(LevenbergMarquardt::default()))?;
    let ipa_gn = ipa.estimator(AnySolver::GaussNewton(GaussNewton::default()))?;
    let mut ws_gn = irma.workspaces(&gn);
    let mut ws_lm = irma.workspaces(&lm);
    let mut ws_ipa = ipa.workspaces(&ipa_gn);
    let mut cache: Vec<Cache> = vec![None; irma.robot.cable_count()];
    let (solves, evals) = match what {
        "gn" => counted_solves(&gn, &mut ws_gn, &irma.samples, opts.rounds),
        "lm" => counted_solves(&lm, &mut ws_lm, &irma.samples, opts.rounds),
        "ipanema3" => counted_solves(&ipa_gn, &mut ws_ipa, &ipa.samples, opts.rounds),
        "eval" => counted_evaluations(&irma, &mut cache, opts.rounds),
        "none" => (0, 0),
        other => {
            return Err(Error::other(
                "bench",
                format!("--count {other} is not a workload"),
                "give gn, lm, ipanema3, eval or none",
            ));
        }
    };
    Ok(format!(
        "counted workload `{what}`: {solves} solves, {evals} evaluations; divide callgrind's inclusive counts of counted_solves / counted_evaluations by these"
    ))
}

/// The file `file` in `dir` (the `flag` option), or by default in `./default`, else
/// in `default/` of the sheave checkout at or above the current directory.
pub fn resolve(
    dir: &Option<PathBuf>,
    default: &str,
    file: &str,
    flag: &str,
) -> Result<PathBuf, Error> {
    match dir {
        Some(d) => {
            let p = d.join(file);
            if p.is_file() {
                Ok(p)
            } else {
                Err(Error::other(
                    "bench",
                    format!(
                        "{} does not exist: {flag} {} must hold {file}",
                        p.display(),
                        d.display()
                    ),
                    format!("pass the checkout's {default}/ directory"),
                ))
            }
        }
        None => {
            let here = Path::new(default).join(file);
            if here.is_file() {
                return Ok(here);
            }
            let root = crate::files::Repo::discover(None)?.root;
            let there = root.as_ref().map(|r| r.join(default).join(file));
            match there {
                Some(p) if p.is_file() => Ok(p.canonicalize().unwrap_or(p)),
                _ => Err(Error::other(
                    "bench",
                    format!(
                        "{file} is neither in ./{default} nor in a sheave checkout at or above the current directory{}",
                        root.map(|r| format!(" ({} has none)", r.join(default).display()))
                            .unwrap_or_default()
                    ),
                    format!("run from the checkout or pass {flag} DIR"),
                )),
            }
        }
    }
}

/// The 1-minute load average (Linux), to print beside timings.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(samples: usize, rounds: usize) -> Options {
        Options {
            samples,
            robots: None,
            models: None,
            rounds,
            noise: 1.0,
            seed: 1,
        }
    }

    #[test]
    fn the_default_size_fits_and_a_huge_one_is_refused_with_its_figure() {
        assert!(opts(1000, 30).validate().is_ok());
        let e = opts(usize::MAX, 30).validate().unwrap_err();
        assert!(
            e.message.contains("needs about") && !e.hint.is_empty(),
            "{e}"
        );
        assert!(opts(0, 30).validate().is_err());
    }

    #[test]
    fn counts_read_in_scientific_notation() {
        assert_eq!(parse_count("1000"), Ok(1000));
        assert_eq!(parse_count("1e12"), Ok(1_000_000_000_000));
        assert!(parse_count("1.5").is_err() && parse_count("-1").is_err());
        assert!(parse_count("1e300").is_err() && parse_count("x").is_err());
    }

    #[test]
    fn bytes_read_for_people() {
        assert_eq!(bytes(10.4e6), "10.4 MB");
        assert_eq!(bytes(8.4e15), "8.4 PB");
        assert_eq!(bytes(2.0e30), "2.0e30 B");
    }
}
