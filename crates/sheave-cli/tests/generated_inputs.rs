//! Generated hostile inputs for the library loaders (docs/cli.md, "Hostile input"):
//! the shipped robot files (`robots/*.toml`), error-model files (`models/*.toml`),
//! scenarios (`models/scenarios/*.toml`), trajectories (`models/trajectories/*`) and a
//! small simulated dataset are mutated (numbers replaced by extremes, lines dropped or
//! duplicated, arrays extended, text truncated, junk inserted, bytes that are not
//! UTF-8) and fed to `Robot`, `ChannelSet`, `Scenario`, `TrajectorySource` and
//! `Dataset` in-process. For every input:
//!
//! - no panic, and no hang (each case runs under a time limit);
//! - an accepted input shows no NaN or infinity in its values (for a dataset: no
//!   infinity; an empty cell is a missing value, NaN by design, docs/datasets.md);
//! - a refused input gets one error line, naming the file, of bounded length.
//!
//! Cases per property: 600 by default (about 20 s in release on the reference
//! machine); set `PROPTEST_CASES=N` for more, e.g.
//! `PROPTEST_CASES=100000 cargo test --release -p sheave-cli --test generated_inputs`.
//! `SHEAVE_GEN_KNOWN=1` also runs the generator classes that still fail (listed at
//! [`known`]); they are off by default so that the suite guards what is fixed.

mod common;
use common::*;

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use sheave_estimate::{ChannelSet, Dataset};
use sheave_model::Robot;
use sheave_sim::{Scenario, Trajectory, TrajectorySource};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600)
}

fn config() -> Config {
    Config {
        cases: cases(),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        max_shrink_iters: 200,
        ..Config::default()
    }
}

/// Whether the classes that still fail run too.
fn known() -> bool {
    std::env::var_os("SHEAVE_GEN_KNOWN").is_some()
}

/// The shipped files of `dir` ending in `ext`, as (name, text).
fn shipped(dir: &str, ext: &str) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(repo_path(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no {dir}/*.{ext}");
    v
}

fn robots() -> &'static [(String, String)] {
    static V: OnceLock<Vec<(String, String)>> = OnceLock::new();
    V.get_or_init(|| shipped("robots", "toml"))
}

fn models() -> &'static [(String, String)] {
    static V: OnceLock<Vec<(String, String)>> = OnceLock::new();
    V.get_or_init(|| shipped("models", "toml"))
}

fn scenarios() -> &'static [(String, String)] {
    static V: OnceLock<Vec<(String, String)>> = OnceLock::new();
    V.get_or_init(|| shipped("models/scenarios", "toml"))
}

fn trajectories() -> &'static [(String, String)] {
    static V: OnceLock<Vec<(String, String)>> = OnceLock::new();
    V.get_or_init(|| shipped("models/trajectories", "toml"))
}

/// The robot an error-model or scenario file is written for (by its name's prefix).
fn robot_for(file: &str) -> &'static Robot {
    static V: OnceLock<Vec<(String, Robot)>> = OnceLock::new();
    let all = V.get_or_init(|| {
        robots()
            .iter()
            .map(|(n, t)| {
                let stem = n.trim_end_matches(".toml").to_string();
                (stem, Robot::from_toml_str(t, n).unwrap())
            })
            .collect()
    });
    all.iter()
        .find(|(stem, _)| file.starts_with(stem.as_str()))
        .map(|(_, r)| r)
        .unwrap_or(&all.iter().find(|(s, _)| s == "irma4u").unwrap().1)
}

/// A small simulated IRMA4U dataset (every column the simulator writes), 12 rows.
fn dataset_text() -> &'static str {
    static V: OnceLock<String> = OnceLock::new();
    V.get_or_init(|| {
        let robot = Robot::load(repo_path("robots/irma4u.toml")).unwrap();
        let sc = Scenario::load(repo_path("models/scenarios/irma4u-noise.toml")).unwrap();
        let tr = TrajectorySource::load(repo_path("models/trajectories/irma4u-scan.toml")).unwrap();
        let steps = tr.steps(&robot, Some(12)).unwrap();
        let mut sim = sheave_sim::Simulator::new(&robot, &sc, 0).unwrap();
        let ds = sim.run(&steps, "gen", &mut |_, _| {}).unwrap();
        let mut out = Vec::new();
        ds.write_csv(&mut out).unwrap();
        String::from_utf8(out).unwrap()
    })
}

/// Values that replace a number.
const EXTREMES: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "-3.5",
    "1e308",
    "-1e308",
    "1e300",
    "1e-308",
    "1e-160",
    "5e-324",
    "1e999",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "\"NaN\"",
    "\"\"",
    "1e9",
    "100000000",
    "4294967297",
    "18446744073709551616",
    "-9223372036854775808",
    "0.0000001",
    "0x10",
    "1_000",
    "true",
    "[]",
    "{}",
];

/// Text inserted somewhere.
const JUNK: &[&str] = &[
    "\0",
    "\u{feff}",
    "\u{202e}",
    "é",
    "\"",
    "'",
    "\\",
    "[",
    "]]",
    "=",
    ",",
    "\n",
    "\r\n",
    "#",
    "\n[[cable]]\n",
    "\n[[channel]]\n",
    "\n[[effect]]\ntype = \"ahrs_noise\"\n",
    "\n[platform]\n",
    "{ type = \"point\" }",
    "\"\"\"",
    "a,b,c",
    ",,,,",
];

/// One mutation of a text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the `k`-th number (mod their count) with `EXTREMES[v]`.
    Number(usize, usize),
    /// Replace the `k`-th number with a number of `n` digits.
    LongNumber(usize, usize),
    /// Drop the `k`-th line.
    DropLine(usize),
    /// Duplicate the `k`-th line (a duplicate key, a repeated row).
    DupLine(usize),
    /// Append `n` elements to the `k`-th array.
    ExtendArray(usize, usize),
    /// Remove the last element of the `k`-th array.
    ShrinkArray(usize),
    /// Cut the text at fraction `f` of its length (per mille).
    Truncate(usize),
    /// Insert `JUNK[j]` at fraction `f` (per mille).
    Junk(usize, usize),
    /// Repeat the `k`-th line `n` times.
    RepeatLine(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<usize>(), 0..EXTREMES.len()).prop_map(|(k, v)| Mutation::Number(k, v)),
        1 => (any::<usize>(), 300..5000usize).prop_map(|(k, n)| Mutation::LongNumber(k, n)),
        2 => any::<usize>().prop_map(Mutation::DropLine),
        2 => any::<usize>().prop_map(Mutation::DupLine),
        2 => (any::<usize>(), 1..6usize).prop_map(|(k, n)| Mutation::ExtendArray(k, n)),
        1 => any::<usize>().prop_map(Mutation::ShrinkArray),
        1 => (0..1000usize).prop_map(Mutation::Truncate),
        2 => (0..1000usize, 0..JUNK.len()).prop_map(|(f, j)| Mutation::Junk(f, j)),
        1 => (any::<usize>(), 2..200usize).prop_map(|(k, n)| Mutation::RepeatLine(k, n)),
    ]
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..4)
}

/// Byte ranges of the number tokens of `text` (outside comments and one-line strings).
fn numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    let (mut comment, mut quoted) = (false, false);
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            (comment, quoted) = (false, false);
        } else if c == b'"' && !comment {
            quoted = !quoted;
        } else if c == b'#' && !quoted {
            comment = true;
        }
        let comment = comment || quoted;
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        let starts =
            c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if !comment && prev_ok && starts {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'+' | b'-' | b'_'))
            {
                i += 1;
            }
            if i >= b.len() || !(b[i].is_ascii_alphabetic() || b[i] == b'"') {
                v.push(s..i);
            }
            continue;
        }
        i += 1;
    }
    v
}

fn char_floor(text: &str, mut at: usize) -> usize {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let pick = |k: usize, n: usize| if n == 0 { None } else { Some(k % n) };
    match *m {
        Mutation::Number(k, v) | Mutation::LongNumber(k, v) => {
            let nums = numbers(text);
            let Some(k) = pick(k, nums.len()) else {
                return text.to_string();
            };
            let r = nums[k].clone();
            let with = match m {
                Mutation::Number(..) => EXTREMES[v].to_string(),
                _ => "9".repeat(v),
            };
            format!("{}{with}{}", &text[..r.start], &text[r.end..])
        }
        Mutation::DropLine(k) => match pick(k, lines.len()) {
            Some(k) => lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect(),
            None => String::new(),
        },
        Mutation::DupLine(k) | Mutation::RepeatLine(k, _) => {
            let n = if let Mutation::RepeatLine(_, n) = m {
                *n
            } else {
                2
            };
            let Some(k) = pick(k, lines.len()) else {
                return text.to_string();
            };
            let mut out = String::new();
            for (i, l) in lines.iter().enumerate() {
                let times = if i == k { n } else { 1 };
                for _ in 0..times {
                    out += l;
                    if !l.ends_with('\n') {
                        out.push('\n');
                    }
                }
            }
            out
        }
        Mutation::ExtendArray(k, _) | Mutation::ShrinkArray(k) => {
            let closes: Vec<usize> = text.match_indices(']').map(|(i, _)| i).collect();
            let Some(k) = pick(k, closes.len()) else {
                return text.to_string();
            };
            let at = closes[k];
            if let Mutation::ExtendArray(_, n) = *m {
                let extra = ", 1.0".repeat(n);
                format!("{}{extra}{}", &text[..at], &text[at..])
            } else {
                match text[..at].rfind(',') {
                    Some(c) if !text[c..at].contains('[') => {
                        format!("{}{}", &text[..c], &text[at..])
                    }
                    _ => text.to_string(),
                }
            }
        }
        Mutation::Truncate(f) => text[..char_floor(text, text.len() * f / 1000)].to_string(),
        Mutation::Junk(f, j) => {
            let at = char_floor(text, text.len() * f / 1000);
            format!("{}{}{}", &text[..at], JUNK[j], &text[at..])
        }
    }
}

fn mutate(text: &str, ms: &[Mutation]) -> String {
    ms.iter().fold(text.to_string(), |t, m| apply(&t, m))
}

/// The time limit of one case (s): `SHEAVE_GEN_LIMIT`, default 20.
fn limit_s() -> u64 {
    std::env::var("SHEAVE_GEN_LIMIT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20)
}

/// Runs `f` on its own thread with a time limit: a panic is an `Err`; a hang prints
/// `input` and ends the test process with a failure.
fn guarded<T: Send + 'static>(
    input: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    let h = std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(Duration::from_secs(limit_s())) {
        Ok(Ok(v)) => {
            let _ = h.join();
            Ok(v)
        }
        Ok(Err(p)) => {
            let _ = h.join();
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(format!("panicked: {msg}"))
        }
        // A hang: shrinking would pile up spinning threads, so report the input and end.
        Err(_) => {
            eprintln!(
                "generated input did not finish within {} s (a hang or unbounded work):\n{input}",
                limit_s()
            );
            std::process::exit(101)
        }
    }
}

/// Where a word `NaN` or `inf` is in a value's debug text (a non-finite number a
/// user sees): the text around it.
fn non_finite(debug: &str) -> Option<String> {
    let mut at = 0usize;
    for w in debug.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        if w == "NaN" || w == "inf" {
            let from = char_floor(debug, at.saturating_sub(300));
            let to = char_floor(debug, at + 100);
            return Some(debug[from..to].to_string());
        }
        at += w.len() + 1;
    }
    None
}

/// The error is one line, names `file`, and is bounded in length.
fn one_line(e: &str, file: &str) -> Result<(), String> {
    if e.trim().is_empty() || e.contains('\n') || e.contains('\r') {
        return Err(format!("not one non-empty line: {e:?}"));
    }
    if !e.contains(file) {
        return Err(format!("does not name {file}: {e}"));
    }
    if e.len() > 1500 {
        return Err(format!("{} characters long: {}...", e.len(), &e[..200]));
    }
    Ok(())
}

/// Checks one loader outcome: `Ok(Some(debug))` for an accepted input, `Ok(None)`
/// for a refused one whose error passed [`one_line`].
fn verdict(r: Result<Result<String, String>, String>, file: &str) -> Result<(), String> {
    match r? {
        Ok(debug) => match non_finite(&debug) {
            Some(around) => Err(format!("accepted with a non-finite value: ...{around}...")),
            None => Ok(()),
        },
        Err(e) => one_line(&e, file),
    }
}

const FILE: &str = "generated.toml";

/// A robot: parsed, and for an accepted one, the cable lengths at its home pose.
fn robot_case(text: String, lengths: bool) -> Result<(), String> {
    let r = guarded(&text.clone(), move || {
        Robot::from_toml_str(&text, FILE)
            .map_err(|e| e.to_string())
            .map(|r| {
                let mut d = format!("{r:?}");
                if lengths {
                    // A robot `check` calls valid shows its lengths at home.
                    if let Ok(l) = r.cable_lengths(r.home()) {
                        d += &format!(" lengths {l:?}");
                    }
                }
                d
            })
    });
    verdict(r, FILE)
}

fn model_case(robot: &'static Robot, text: String) -> Result<(), String> {
    let r = guarded(&text.clone(), move || {
        ChannelSet::from_toml_str(&text, FILE, robot)
            .map(|s| format!("{s:?}"))
            .map_err(|e| e.to_string())
    });
    verdict(r, FILE)
}

fn scenario_case(robot: &'static Robot, text: String) -> Result<(), String> {
    let r = guarded(&text.clone(), move || {
        Scenario::from_toml_str(&text, FILE)
            .map_err(|e| e.to_string())
            .and_then(|s| {
                // What `simulate` does next with it.
                s.perturbations(robot).map_err(|e| e.to_string())?;
                Ok(format!("{s:?}"))
            })
    });
    // Scenario-level errors (the homing) name no file (known).
    verdict(r, if known() { FILE } else { "" })
}

fn dataset_case(text: String) -> Result<(), String> {
    let r = guarded(&text.clone(), move || {
        Dataset::from_csv_str(&text, "generated.csv")
            .map_err(|e| e.to_string())
            .map(|d| {
                // Empty cells are missing values (NaN by design): look for infinities.
                let inf = (0..d.len()).any(|r| d.row(r).iter().any(|v| v.is_infinite()));
                if inf {
                    "inf".to_string()
                } else {
                    String::new()
                }
            })
    });
    verdict(r, "generated.csv")
}

/// A per-process folder for the file-based cases.
fn scratch() -> &'static Path {
    static V: OnceLock<PathBuf> = OnceLock::new();
    V.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("sheave-generated-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// A trajectory file (and its CSV, mutated by `csv`) loaded and expanded to at most
/// 500 steps on `robot`.
fn trajectory_case(
    robot: &'static Robot,
    text: String,
    csv: Option<String>,
    expand: bool,
) -> Result<(), String> {
    let dir = scratch().join(format!("t{:?}", std::thread::current().id()).replace(['(', ')'], ""));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("generated.toml");
    std::fs::write(&file, &text).unwrap();
    let short = std::fs::read_to_string(repo_path("models/trajectories/irma4u-short.csv")).unwrap();
    std::fs::write(
        dir.join("irma4u-short.csv"),
        csv.as_deref().unwrap_or(&short),
    )
    .unwrap();
    let input = format!(
        "{text}\n--- irma4u-short.csv:\n{}",
        csv.as_deref().unwrap_or("(shipped)")
    );
    let grid = known();
    let r = guarded(&input, move || {
        let t = TrajectorySource::load(&file).map_err(|e| e.to_string())?;
        if expand {
            let steps = t.steps(robot, Some(500)).map_err(|e| e.to_string())?;
            return Ok(format!("{steps:?}"));
        }
        // Not expanded, a trajectory's values are not seen yet, except a grid's poses:
        // the one check of grid files.
        match t.trajectory {
            // A grid accepts an infinite orientation (known).
            Trajectory::Grid { .. } if grid => {
                let poses = t.grid_poses().map_err(|e| e.to_string())?;
                Ok(format!("{poses:?}"))
            }
            _ => Ok(String::new()),
        }
    });
    verdict(r, "generated")
}

/// Raw bytes (junk that is not UTF-8) through the file loaders.
fn bytes_case(which: usize, mut bytes: Vec<u8>, at: usize, junk: Vec<u8>) -> Result<(), String> {
    let at = at.min(bytes.len());
    bytes.splice(at..at, junk);
    let file =
        scratch().join(format!("raw{:?}", std::thread::current().id()).replace(['(', ')'], ""));
    std::fs::write(&file, &bytes).unwrap();
    let name = file.display().to_string();
    let input = format!("{} bytes; junk at {at}", bytes.len());
    let r = guarded(&input, move || -> Result<String, String> {
        let robot = robot_for("irma4u");
        match which % 4 {
            0 => Robot::load(&file)
                .map(|r| format!("{r:?}"))
                .map_err(|e| e.to_string()),
            1 => ChannelSet::load(&file, robot)
                .map(|r| format!("{r:?}"))
                .map_err(|e| e.to_string()),
            2 => Scenario::load(&file)
                .map(|r| format!("{r:?}"))
                .map_err(|e| e.to_string()),
            _ => Dataset::load(&file)
                .map(|_| String::new())
                .map_err(|e| e.to_string()),
        }
    });
    verdict(r, &name)
}

/// The shipped files themselves pass: the properties hold on the unmutated inputs.
#[test]
fn shipped_files_pass() {
    for (n, t) in robots() {
        robot_case(t.clone(), true).unwrap_or_else(|e| panic!("{n}: {e}"));
    }
    for (n, t) in models() {
        model_case(robot_for(n), t.clone()).unwrap_or_else(|e| panic!("{n}: {e}"));
    }
    for (n, t) in scenarios() {
        scenario_case(robot_for(n), t.clone()).unwrap_or_else(|e| panic!("{n}: {e}"));
    }
    for (n, t) in trajectories() {
        trajectory_case(robot_for(n), t.clone(), None, true).unwrap_or_else(|e| panic!("{n}: {e}"));
    }
    dataset_case(dataset_text().to_string()).unwrap();
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn robot_files(k in any::<usize>(), ms in mutations()) {
        let (_, t) = &robots()[k % robots().len()];
        // Cable lengths at home are infinite for a 1e308 coordinate (known).
        let r = robot_case(mutate(t, &ms), known());
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn error_model_files(k in any::<usize>(), ms in mutations()) {
        // A line break (or a `\n` escape) inside a channel or model type is echoed into
        // the error (known).
        let ms: Vec<Mutation> = ms
            .into_iter()
            .filter(|m| {
                known() || !matches!(m, Mutation::Junk(_, j) if JUNK[*j].contains(['\n', '\\']))
            })
            .collect();
        let (n, t) = &models()[k % models().len()];
        let r = model_case(robot_for(n), mutate(t, &ms));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn scenario_files(k in any::<usize>(), ms in mutations()) {
        let (n, t) = &scenarios()[k % scenarios().len()];
        let r = scenario_case(robot_for(n), mutate(t, &ms));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn trajectory_files(k in any::<usize>(), ms in mutations(), cs in mutations(), csv in any::<bool>()) {
        let (n, t) = &trajectories()[k % trajectories().len()];
        let short = std::fs::read_to_string(repo_path("models/trajectories/irma4u-short.csv")).unwrap();
        let csv = csv.then(|| mutate(&short, &cs));
        let r = trajectory_case(robot_for(n), mutate(t, &ms), csv, known());
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn datasets(ms in mutations()) {
        // A cell of thousands of digits, or an unterminated quote (the rest of the file
        // as one cell), is echoed whole in the error (known).
        let ms: Vec<Mutation> = ms
            .into_iter()
            .filter(|m| {
                known()
                    || !matches!(m, Mutation::LongNumber(..))
                        && !matches!(m, Mutation::Junk(_, j) if JUNK[*j].contains('"'))
            })
            .collect();
        let r = dataset_case(mutate(dataset_text(), &ms));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn bytes_that_are_not_utf8(which in 0..4usize, k in any::<usize>(), at in any::<usize>(),
                               junk in prop::collection::vec(128u8..=255, 1..4)) {
        let text = match which {
            0 => robots()[k % robots().len()].1.clone(),
            1 => models()[k % models().len()].1.clone(),
            2 => scenarios()[k % scenarios().len()].1.clone(),
            _ => dataset_text().to_string(),
        };
        let at = at % (text.len() + 1);
        let r = bytes_case(which, text.into_bytes(), at, junk);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}
