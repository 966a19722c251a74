//! `sheave reproduce diagnosis`: the sim-to-real gap diagnosis (`docs/diagnosis.md`)
//! checked on logs whose effect it is never told.
//!
//! Each case simulates a log with sheave's own simulator: a base of white sensor noise
//! (as `models/scenarios/irma4u-noise.toml`, built here in code) and the case's
//! effects appended after the noise effects. The diagnosis sees only the log; the
//! truth is compared with its answer afterwards:
//!
//! - effect right: every true effect is found with its type, cables (and latency
//!   channel group), or it is in a found effect's ambiguity set; and no effect outside
//!   the truth is found with a gain of at least [`CONFIDENT`] (assumed);
//! - parameter right: every nonzero component of each true effect's fitted parameter
//!   lies within 3 of the stated sigma and within 20 % (of the largest true component)
//!   of the truth; only for effects found by their own type;
//! - verdict right: `none` for the noise-only case; `explained` or `partly_explained`
//!   with the effects right; for the effect outside the library `unexplained`, or
//!   `partly_explained` without a wrong confident effect.
//!
//! Magnitudes not from a paper or a shipped scenario are marked "assumed".

use super::shipped;
use serde_json::{Value, json};
use sheave_diagnose::result::{Diagnosis, FoundEffect};
use sheave_diagnose::{Options, diagnose};
use sheave_estimate::Dataset;
use sheave_model::Robot;
use sheave_sim::effects::*;
use sheave_sim::envelope::Envelope;
use sheave_sim::trajectory::Trajectory;
use sheave_sim::{Effect, Scenario, Simulator, Step, TrajectorySource};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Arguments of `sheave reproduce diagnosis`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A small subset (none, transmission_ratio, ahrs_bias, out-of-library) on fewer
    /// samples, for tests.
    #[arg(long)]
    pub quick: bool,
    /// Print one JSON object with the per-case results.
    #[arg(long)]
    pub json: bool,
    /// Replace the marked section of docs/diagnosis.md with the table.
    #[arg(long)]
    pub write_doc: bool,
    /// Random seed of the simulations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// A found effect outside the truth with at least this gain is a wrong confident
/// answer (assumed: half of the held-out excess).
pub const CONFIDENT: f64 = 0.5;
/// Samples of the IRMA4U scan per case (240 s at 0.1 s).
const IRMA4U_SAMPLES: usize = 2400;
/// The same for `--quick`.
const QUICK_SAMPLES: usize = 1200;
/// Documented section markers of docs/diagnosis.md.
const BEGIN: &str = "<!-- reproduce-diagnosis:begin -->";
const END: &str = "<!-- reproduce-diagnosis:end -->";

type Effects = Vec<Box<dyn Effect>>;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Rig {
    Irma4u,
    Ipanema3,
}

/// What the case expects as the answer.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Expect {
    /// Library effects (the case's effects).
    Effects,
    /// Noise only: verdict `none`.
    None,
    /// An effect outside the library.
    Outside,
}

struct Case {
    name: &'static str,
    rig: Rig,
    /// Appended after the noise; the truth the answer is scored against.
    effects: Effects,
    /// Simulate a held-out log with these effects appended as well (not scored).
    holdout_extra: Option<Effects>,
    /// A periodic drum error `l_c += a sin(2 pi l_c / p)` on cable `c` (1-based) added
    /// to the logged lengths after simulation: outside the library.
    drum: Option<(usize, f64, f64)>,
    expect: Expect,
    note: &'static str,
}

fn case(name: &'static str, rig: Rig, effects: Effects, note: &'static str) -> Case {
    Case {
        name,
        rig,
        effects,
        holdout_extra: None,
        drum: None,
        expect: Expect::Effects,
        note,
    }
}

/// `v` at cable `c` (1-based) of `n`, zero elsewhere.
fn one(n: usize, c: usize, v: f64) -> Vec<f64> {
    (0..n).map(|k| if k + 1 == c { v } else { 0.0 }).collect()
}

fn one3(n: usize, c: usize, v: [f64; 3]) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| if k + 1 == c { v } else { [0.0; 3] })
        .collect()
}

fn elastic(n: usize, ea: f64) -> Box<dyn Effect> {
    Box::new(Elasticity {
        stiffness: vec![ea; n],
        toe_strain: None,
        toe_tension: None,
    })
}

/// IRMA4U's noise: the effects of the shipped `models/scenarios/irma4u-noise.toml`
/// (the worked example of docs/effects.md), read from the file.
fn irma4u_noise() -> Result<Effects, String> {
    Scenario::load(shipped("models/scenarios/irma4u-noise.toml"))
        .map(|s| s.effects)
        .map_err(|e| e.to_string())
}

/// IPAnema 3's noise: lengths within +-0.5 mm (assumed), lasers within +-0.25 mm
/// (the SICK DL50's repeatability, robots/ipanema3.toml), load cells 0.5 N (assumed).
fn ipanema3_noise(n: usize) -> Effects {
    vec![
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Length,
            envelopes: vec![Envelope::Constant { value: 5e-4 }; n],
        }),
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Laser,
            envelopes: vec![Envelope::Constant { value: 2.5e-4 }; n],
        }),
        Box::new(LoadCellNoise { std: vec![0.5; n] }),
    ]
}

fn cases(quick: bool) -> Vec<Case> {
    use Rig::*;
    let n = 4;
    let m = 8;
    let mut v = vec![
        Case {
            expect: Expect::None,
            ..case("none", Irma4u, vec![], "base noise only")
        },
        case(
            "transmission_ratio",
            Irma4u,
            vec![Box::new(TransmissionRatio {
                errors: one(n, 2, 0.021),
                in_drive: false,
            })],
            "2.1 % on cable 2 (the Bologna lab's 1.4-2.6 %, models/scenarios/irma4u-transmission-ratio.toml)",
        ),
        case(
            "ahrs_bias",
            Irma4u,
            vec![Box::new(AhrsBias {
                bias: [0.0, 0.01, 0.0],
            })],
            "pitch 0.01 rad (assumed)",
        ),
        Case {
            drum: Some((1, 1e-3, 0.05)),
            expect: Expect::Outside,
            ..case(
                "drum (outside the library)",
                Irma4u,
                vec![],
                "l_1 += 1 mm sin(2 pi l_1 / 0.05 m) added to the log (assumed)",
            )
        },
    ];
    if quick {
        return v;
    }
    v.extend([
        case(
            "homing_offset",
            Irma4u,
            vec![Box::new(HomingOffset {
                offsets: one(n, 1, 2e-3),
                in_drive: false,
            })],
            "2 mm on cable 1 (assumed)",
        ),
        case(
            "frame_anchor",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(FrameAnchorError {
                    offsets: one3(n, 3, [0.0, 3e-3, 0.0]),
                }),
            ],
            "two effects: the robot file's EA 1e5 N (a geometry error needs elastic cables in the simulator) and 3 mm on cable 3 (assumed)",
        ),
        case(
            "platform_anchor",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(PlatformAnchorError {
                    offsets: one3(n, 2, [3e-3, 0.0, 0.0]),
                }),
            ],
            "two effects: EA 1e5 N (robots/irma4u.toml) and 3 mm on cable 2 (assumed)",
        ),
        case(
            "pulley_radius",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(PulleyRadiusError {
                    errors: one(n, 1, 1e-3),
                }),
            ],
            "two effects: EA 1e5 N (robots/irma4u.toml) and 1 mm on cable 1 (assumed)",
        ),
        case(
            "elasticity",
            Irma4u,
            vec![elastic(n, 5e4)],
            "EA 5e4 N, the lower end of robots/irma4u.toml's range",
        ),
        case(
            "swivel_offset",
            Irma4u,
            vec![Box::new(SwivelOffset {
                offsets: one(n, 2, 0.01),
            })],
            "0.01 rad on cable 2 (assumed)",
        ),
        case(
            "ahrs_misalignment",
            Irma4u,
            vec![Box::new(AhrsMisalignment {
                rpy: [0.0, 0.0, 0.02],
            })],
            "0.02 rad yaw (assumed)",
        ),
        case(
            "yaw_drift",
            Irma4u,
            vec![Box::new(YawDrift {
                rate: 1e-4,
                random_walk: 0.0,
            })],
            "1e-4 rad/s (assumed, enlarged: models/scenarios/irma4u-yaw-drift.toml has 1e-6)",
        ),
        case(
            "load_cell_offset (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(LoadCellOffset {
                    offsets: one(n, 1, 10.0),
                }),
            ],
            "two effects: EA 5e4 N and 10 N on cable 1 (assumed, enlarged: the shipped scenario has 1 N); it acts only through the stretch",
        ),
        case(
            "load_cell_gain (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(LoadCellGain {
                    errors: one(n, 3, 0.1),
                }),
            ],
            "two effects: EA 5e4 N and 10 % on cable 3 (assumed, enlarged: the shipped scenario has 1 %)",
        ),
        case(
            "creep (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(Creep {
                    compliance: vec![2e-5; n],
                    retardation_time: vec![1200.0; n],
                    start: CreepStart::Steady,
                }),
            ],
            "two effects: EA 5e4 N and creep 2e-5 1/N, 1200 s (assumed, enlarged: models/scenarios/irma4u-creep.toml has 2e-7 1/N)",
        ),
        case(
            "latency length",
            Irma4u,
            vec![Box::new(Latency {
                channel: ChannelGroup::Length,
                delay: 0.2,
            })],
            "0.2 s, 2 periods (models/scenarios/irma4u-latency.toml)",
        ),
        case(
            "latency truth",
            Irma4u,
            vec![Box::new(Latency {
                channel: ChannelGroup::Truth,
                delay: 0.3,
            })],
            "0.3 s, 3 periods (assumed)",
        ),
        case(
            "transmission_ratio + ahrs_bias",
            Irma4u,
            vec![
                Box::new(TransmissionRatio {
                    errors: one(n, 1, 0.02),
                    in_drive: false,
                }),
                Box::new(AhrsBias {
                    bias: [0.01, 0.0, 0.0],
                }),
            ],
            "2 % on cable 1 and roll 0.01 rad (assumed)",
        ),
        case(
            "frame_anchor + latency truth",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(FrameAnchorError {
                    offsets: one3(n, 2, [3e-3, 0.0, 0.0]),
                }),
                Box::new(Latency {
                    channel: ChannelGroup::Truth,
                    delay: 0.3,
                }),
            ],
            "three effects: EA 1e5 N (robots/irma4u.toml), 3 mm on cable 2 and 0.3 s (assumed)",
        ),
        Case {
            holdout_extra: Some(vec![Box::new(Payload {
                mass: 5.0,
                center_of_gravity: [0.0; 3],
                after_homing: true,
            })]),
            ..case(
                "elasticity, held out under 5 kg",
                Irma4u,
                vec![elastic(n, 5e4)],
                "EA 5e4 N; training without payload, held-out log with 5 kg added after homing (assumed)",
            )
        },
        case(
            "transmission_ratio",
            Ipanema3,
            vec![Box::new(TransmissionRatio {
                errors: one(m, 3, 0.02),
                in_drive: false,
            })],
            "2 % on cable 3 (assumed, the size of IRMA4U's)",
        ),
        case(
            "frame_anchor",
            Ipanema3,
            vec![
                elastic(m, 8.7e5),
                Box::new(FrameAnchorError {
                    offsets: one3(m, 5, [0.0, 0.0, 3e-3]),
                }),
            ],
            "two effects: EA 8.7e5 N (robots/ipanema3.toml) and 3 mm on cable 5 (assumed)",
        ),
        case(
            "elasticity",
            Ipanema3,
            vec![elastic(m, 8.7e5)],
            "EA 8.7e5 N (robots/ipanema3.toml)",
        ),
    ]);
    v
}

/// The simulated log of a case, as the diagnosis reads it.
fn simulate(
    robot: &Robot,
    steps: &[Step],
    effects: Effects,
    seed: u64,
    drum: Option<(usize, f64, f64)>,
    name: &str,
) -> Result<Dataset, String> {
    let sc = Scenario::from_effects(name, effects);
    let mut sim = Simulator::new(robot, &sc, seed).map_err(|e| format!("{name}: {e}"))?;
    let mut ds = sim
        .run(steps, name, &mut |_, _| {})
        .map_err(|e| format!("{name}: {e}"))?;
    if let Some((c, a, p)) = drum {
        for s in &mut ds.rows {
            if let Some(l) = s.lengths.get_mut(c - 1).and_then(|l| l.as_mut()) {
                *l += a * (2.0 * std::f64::consts::PI * *l / p).sin();
            }
        }
    }
    let mut buf = Vec::new();
    ds.write_csv(&mut buf).map_err(|e| format!("{name}: {e}"))?;
    let text = String::from_utf8(buf).map_err(|e| format!("{name}: {e}"))?;
    Dataset::from_csv_str(&text, name).map_err(|e| e.to_string())
}

fn steps(rig: Rig, robot: &Robot, samples: usize) -> Result<Vec<Step>, String> {
    match rig {
        Rig::Irma4u => {
            let path = "models/trajectories/irma4u-scan.toml";
            TrajectorySource::load(shipped(path))
                .and_then(|t| t.steps(robot, Some(samples)))
                .map_err(|e| e.to_string())
        }
        Rig::Ipanema3 => {
            // A closed loop of six straight lines around the home pose at 5 cm/s,
            // inside the DCLM grid's x, y in [-1, 1] m (models/trajectories/
            // ipanema3-grid.toml); path and heights assumed.
            let text = r#"
type = "scan"
speed = 0.05
sample_period = 0.1
samples = 1200
waypoints = [[-0.5, -0.4, -0.1, 0.0, 0.0, 0.0], [0.5, -0.4, 0.0, 0.0, 0.0, 0.0],
  [0.5, 0.4, 0.1, 0.0, 0.0, 0.0], [-0.5, 0.4, 0.0, 0.0, 0.0, 0.0],
  [-0.5, -0.4, 0.1, 0.0, 0.0, 0.0], [0.5, 0.4, -0.1, 0.0, 0.0, 0.0],
  [-0.5, 0.4, -0.1, 0.0, 0.0, 0.0]]
"#;
            let trajectory: Trajectory = toml::from_str(text).map_err(|e| e.to_string())?;
            let src = TrajectorySource {
                trajectory,
                path: PathBuf::from("ipanema3-loop.toml"),
            };
            src.steps(robot, Some(samples / 2))
                .map_err(|e| e.to_string())
        }
    }
}

/// A true effect as the diagnosis names it.
#[derive(Clone, Debug)]
struct TrueEffect {
    kind: String,
    cables: Vec<usize>,
    channel: Option<String>,
    /// The fitted parameter's key and its values (flattened).
    key: &'static str,
    values: Vec<f64>,
}

/// The parameter the diagnosis fits for an effect type.
fn main_key(kind: &str) -> &'static str {
    match kind {
        "transmission_ratio" | "pulley_radius" | "load_cell_gain" => "errors",
        "homing_offset" | "frame_anchor" | "platform_anchor" | "swivel_offset"
        | "load_cell_offset" => "offsets",
        "elasticity" => "stiffness",
        "creep" => "compliance",
        "ahrs_misalignment" => "rpy",
        "ahrs_bias" => "bias",
        "yaw_drift" => "rate",
        "latency" => "delay",
        _ => "",
    }
}

fn flatten(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(x) => out.push(x.as_f64().unwrap_or(f64::NAN)),
        Value::Array(a) => a.iter().for_each(|x| flatten(x, out)),
        _ => {}
    }
}

fn flat(v: Option<&Value>) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(v) = v {
        flatten(v, &mut out);
    }
    out
}

fn truth_of(e: &dyn Effect, n: usize) -> TrueEffect {
    let j = serde_json::to_value(e).unwrap_or(Value::Null);
    let kind = j["type"].as_str().unwrap_or("").to_string();
    let key = main_key(&kind);
    let values = flat(j.get(key));
    let per_cable = matches!(
        kind.as_str(),
        "transmission_ratio"
            | "homing_offset"
            | "frame_anchor"
            | "platform_anchor"
            | "pulley_radius"
            | "swivel_offset"
            | "load_cell_offset"
            | "load_cell_gain"
    );
    let cables = if per_cable && values.len() >= n {
        let w = values.len() / n;
        (0..n)
            .filter(|k| values[k * w..(k + 1) * w].iter().any(|x| *x != 0.0))
            .map(|k| k + 1)
            .collect()
    } else {
        Vec::new()
    };
    TrueEffect {
        kind,
        cables,
        channel: j["channel"].as_str().map(str::to_string),
        key,
        values,
    }
}

/// The score of one case.
#[derive(Clone, Debug)]
struct Scored {
    name: String,
    robot: &'static str,
    note: &'static str,
    truth: Vec<TrueEffect>,
    diagnosis: Diagnosis,
    effect_right: bool,
    parameter_right: Option<bool>,
    verdict_right: bool,
    /// Per true effect: the ambiguity set of the effect it was matched with.
    ambiguity: Vec<String>,
    /// Found effects outside the truth (and not ambiguous with it).
    wrong: Vec<String>,
    seconds: f64,
}

fn same(f_kind: &str, f_cables: &[usize], f_channel: Option<&str>, t: &TrueEffect) -> bool {
    f_kind == t.kind
        && f_cables == t.cables.as_slice()
        && (t.kind != "latency" || f_channel == t.channel.as_deref())
}

fn label(kind: &str, cables: &[usize], channel: Option<&str>) -> String {
    let mut s = kind.to_string();
    if let Some(c) = channel {
        let _ = write!(s, " {c}");
    }
    if !cables.is_empty() {
        let c: Vec<String> = cables.iter().map(|c| c.to_string()).collect();
        let _ = write!(s, " [{}]", c.join(","));
    }
    s
}

fn params_right(f: &FoundEffect, t: &TrueEffect) -> bool {
    let v = flat(f.parameters.get(t.key));
    let s = flat(f.uncertainty.get(t.key));
    if v.len() != t.values.len() || s.len() != t.values.len() {
        return false;
    }
    let scale = t.values.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    t.values.iter().enumerate().all(|(k, &x)| {
        x == 0.0 || {
            let d = (v[k] - x).abs();
            d <= 3.0 * s[k] && d <= 0.2 * scale
        }
    })
}

fn score(
    c: &Case,
    truth: Vec<TrueEffect>,
    d: Diagnosis,
    seconds: f64,
    robot: &'static str,
) -> Scored {
    let mut all_found = true;
    let mut all_params = true;
    let mut ambiguity = Vec::new();
    for t in &truth {
        if let Some(f) = d
            .effects
            .iter()
            .find(|f| same(&f.kind, &f.cables, f.channel.as_deref(), t))
        {
            all_params &= params_right(f, t);
            ambiguity.push(
                f.ambiguous_with
                    .iter()
                    .map(|a| label(&a.kind, &a.cables, a.channel.as_deref()))
                    .collect::<Vec<_>>()
                    .join("; "),
            );
        } else if let Some(f) = d.effects.iter().find(|f| {
            f.ambiguous_with
                .iter()
                .any(|a| same(&a.kind, &a.cables, a.channel.as_deref(), t))
        }) {
            all_params = false;
            ambiguity.push(format!(
                "in the set of {}",
                label(&f.kind, &f.cables, f.channel.as_deref())
            ));
        } else {
            all_found = false;
            all_params = false;
            ambiguity.push(String::new());
        }
    }
    let mut wrong = Vec::new();
    let mut wrong_confident = false;
    for f in &d.effects {
        let ok = truth.iter().any(|t| {
            same(&f.kind, &f.cables, f.channel.as_deref(), t)
                || f.ambiguous_with
                    .iter()
                    .any(|a| same(&a.kind, &a.cables, a.channel.as_deref(), t))
        });
        if !ok {
            wrong.push(format!(
                "{} (gain {:.0} %)",
                label(&f.kind, &f.cables, f.channel.as_deref()),
                100.0 * f.gain
            ));
            wrong_confident |= f.gain >= CONFIDENT;
        }
    }
    let v = d.verdict.name();
    let (effect_right, parameter_right, verdict_right) = match c.expect {
        Expect::None => (d.effects.is_empty(), None, v == "none"),
        Expect::Outside => (
            !wrong_confident,
            None,
            v == "unexplained" || (v == "partly_explained" && !wrong_confident),
        ),
        Expect::Effects => {
            let e = all_found && !wrong_confident;
            (
                e,
                Some(all_params),
                e && (v == "explained" || v == "partly_explained"),
            )
        }
    };
    Scored {
        name: c.name.to_string(),
        robot,
        note: c.note,
        truth,
        diagnosis: d,
        effect_right,
        parameter_right,
        verdict_right,
        ambiguity,
        wrong,
        seconds,
    }
}

/// The trajectories of both robots, computed once (the IRMA4U scan's yaw balancing
/// takes seconds).
struct Paths {
    irma4u: Vec<Step>,
    ipanema3: Vec<Step>,
}

fn robot_of(rig: Rig) -> Result<(Robot, &'static str), String> {
    let (file, name) = match rig {
        Rig::Irma4u => ("robots/irma4u.toml", "IRMA4U"),
        Rig::Ipanema3 => ("robots/ipanema3.toml", "IPAnema 3"),
    };
    Ok((Robot::load(shipped(file)).map_err(|e| e.to_string())?, name))
}

fn paths(quick: bool) -> Result<Paths, String> {
    let samples = if quick { QUICK_SAMPLES } else { IRMA4U_SAMPLES };
    Ok(Paths {
        irma4u: steps(Rig::Irma4u, &robot_of(Rig::Irma4u)?.0, samples)?,
        ipanema3: steps(Rig::Ipanema3, &robot_of(Rig::Ipanema3)?.0, samples)?,
    })
}

fn run_case(c: &Case, paths: &Paths, seed: u64) -> Result<Scored, String> {
    let t0 = Instant::now();
    let (robot, robot_name) = robot_of(c.rig)?;
    let n = robot.cable_count();
    let st = match c.rig {
        Rig::Irma4u => &paths.irma4u,
        Rig::Ipanema3 => &paths.ipanema3,
    };
    let noise = |n| match c.rig {
        Rig::Irma4u => irma4u_noise(),
        Rig::Ipanema3 => Ok(ipanema3_noise(n)),
    };
    let with = |extra: &[Box<dyn Effect>]| -> Result<Effects, String> {
        let mut e = noise(n)?;
        // Each effect round-trips through its file form to be cloned.
        for x in c.effects.iter().chain(extra) {
            let v = serde_json::to_value(x.as_ref()).expect("effect to json");
            e.push(serde_json::from_value(v).expect("effect from json"));
        }
        Ok(e)
    };
    let train = simulate(&robot, st, with(&[])?, seed, c.drum, c.name)?;
    let holdout = match &c.holdout_extra {
        Some(x) => Some(simulate(
            &robot,
            st,
            with(x)?,
            seed + 1000,
            c.drum,
            &format!("{} (held out)", c.name),
        )?),
        None => None,
    };
    let out = diagnose(&robot, train, holdout, &Options::default(), &|_| {})
        .map_err(|e| format!("{}: {e}", c.name))?;
    let truth = c.effects.iter().map(|e| truth_of(e.as_ref(), n)).collect();
    Ok(score(
        c,
        truth,
        out.diagnosis,
        t0.elapsed().as_secs_f64(),
        robot_name,
    ))
}

/// Runs the cases on the available cores (at most the number of cases).
fn run_all(count: usize, quick: bool, seed: u64, paths: &Paths) -> Vec<Result<Scored, String>> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Result<Scored, String>>>> =
        Mutex::new((0..count).map(|_| None).collect());
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(count)
        .max(1);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                // Each worker builds its own cases (effects are not shared across
                // threads).
                let cases = cases(quick);
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= count {
                        break;
                    }
                    let r = run_case(&cases[k], paths, seed);
                    out.lock().expect("results")[k] = Some(r);
                }
            });
        }
    });
    out.into_inner()
        .expect("results")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".into())))
        .collect()
}

fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 0.1 {
        format!("{x:.3e}")
    } else {
        // Four significant digits.
        let d = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.d$}")
    }
}

fn truth_text(t: &TrueEffect) -> String {
    let big = t
        .values
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    format!(
        "{} {}",
        label(&t.kind, &t.cables, t.channel.as_deref()),
        fmt_num(big)
    )
}

/// A found effect with its main parameter's largest component and its sigma.
fn found_text(f: &FoundEffect) -> String {
    let key = main_key(&f.kind);
    let v = flat(f.parameters.get(key));
    let s = flat(f.uncertainty.get(key));
    let k = (0..v.len()).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()));
    let val = match k {
        Some(k) => format!(
            "{} ± {}",
            fmt_num(v[k]),
            s.get(k).map_or("?".into(), |x| fmt_num(*x))
        ),
        None => String::new(),
    };
    format!("{} {val}", label(&f.kind, &f.cables, f.channel.as_deref()))
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "**no**" }
}

fn table(rows: &[Scored]) -> (String, [usize; 6]) {
    let mut s = String::new();
    s.push_str("| case | robot | truth | found (main parameter ± 1 sigma) | effect right | parameter right | ambiguity set | verdict | verdict right | held out: explained, pose error mm |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    let mut tot = [0usize; 6];
    for r in rows {
        let truth = if r.truth.is_empty() {
            match r.name.as_str() {
                "none" => "none".to_string(),
                _ => "outside the library".to_string(),
            }
        } else {
            r.truth
                .iter()
                .map(truth_text)
                .collect::<Vec<_>>()
                .join("; ")
        };
        let found = if r.diagnosis.effects.is_empty() {
            "-".to_string()
        } else {
            r.diagnosis
                .effects
                .iter()
                .map(found_text)
                .collect::<Vec<_>>()
                .join("; ")
        };
        let amb = r
            .ambiguity
            .iter()
            .filter(|a| !a.is_empty())
            .cloned()
            .collect::<Vec<_>>()
            .join("; ");
        let sh = &r.diagnosis.shrink;
        let mm = |v: Option<f64>| v.map_or("-".into(), |x| format!("{:.3}", 1e3 * x));
        tot[0] += r.effect_right as usize;
        tot[1] += 1;
        if let Some(p) = r.parameter_right {
            tot[2] += p as usize;
            tot[3] += 1;
        }
        tot[4] += r.verdict_right as usize;
        tot[5] += 1;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} %, {} -> {} |",
            r.name,
            r.robot,
            truth,
            found,
            yes(r.effect_right),
            r.parameter_right.map_or("-", yes),
            if amb.is_empty() { "-".into() } else { amb },
            r.diagnosis.verdict.name(),
            yes(r.verdict_right),
            100.0 * sh.fraction_explained,
            mm(sh.pose_err_mean_before),
            mm(sh.pose_err_mean_after),
        );
    }
    (s, tot)
}

fn totals_text(t: &[usize; 6]) -> String {
    format!(
        "effect right {}/{}, parameter right {}/{}, verdict right {}/{}",
        t[0], t[1], t[2], t[3], t[4], t[5]
    )
}

fn json_of(r: &Scored) -> Value {
    json!({
        "case": r.name,
        "robot": r.robot,
        "note": r.note,
        "truth": r.truth.iter().map(|t| json!({
            "type": t.kind,
            "cables": t.cables,
            "channel": t.channel,
            "parameter": t.key,
            "values": t.values,
        })).collect::<Vec<_>>(),
        "verdict": r.diagnosis.verdict.name(),
        "found": r.diagnosis.effects,
        "effect_right": r.effect_right,
        "parameter_right": r.parameter_right,
        "verdict_right": r.verdict_right,
        "ambiguity": r.ambiguity,
        "wrong_effects": r.wrong,
        "shrink": r.diagnosis.shrink,
        "samples": r.diagnosis.samples,
        "holdout": r.diagnosis.holdout,
        "seconds": r.seconds,
    })
}

fn write_doc(section: &str) -> Result<(), String> {
    let path = shipped("docs/diagnosis.md");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let (Some(a), Some(b)) = (text.find(BEGIN), text.find(END)) else {
        return Err(format!(
            "{}: the markers `{BEGIN}` and `{END}` are missing; fix: put them back around the section",
            path.display()
        ));
    };
    if b < a {
        return Err(format!(
            "{}: `{END}` comes before `{BEGIN}`; fix: reorder the markers",
            path.display()
        ));
    }
    let new = format!("{}{BEGIN}\n{section}{}", &text[..a], &text[b..]);
    crate::write_atomic(&path.display().to_string(), &new)
}

/// Runs the suite.
pub fn run(a: &Args) -> Result<(), String> {
    let t0 = Instant::now();
    let paths = paths(a.quick)?;
    let t_paths = t0.elapsed().as_secs_f64();
    let results = run_all(cases(a.quick).len(), a.quick, a.seed, &paths);
    let mut rows = Vec::new();
    for r in results {
        rows.push(r?);
    }
    let seconds = t0.elapsed().as_secs_f64();
    let (tab, tot) = table(&rows);
    let totals = totals_text(&tot);
    if a.write_doc {
        let cmd = format!(
            "sheave reproduce diagnosis{}{}",
            if a.quick { " --quick" } else { "" },
            if a.seed != 1 {
                format!(" --seed {}", a.seed)
            } else {
                String::new()
            }
        );
        let mut sec = String::new();
        let _ = writeln!(
            sec,
            "Written by `{cmd} --write-doc` ({} cases, {seconds:.1} s in all). Each log is simulated by sheave's simulator (base noise as `models/scenarios/irma4u-noise.toml`, the case's effects appended after it; IRMA4U: {} samples of `models/trajectories/irma4u-scan.toml`; IPAnema 3: {} samples of a loop of straight lines around home with lengths and lasers) and diagnosed blind, then scored against the truth. Effect right: every true effect found with its type and cables, or in a found effect's ambiguity set, and no other effect found with a gain of {:.0} % or more. Parameter right: every nonzero true component within 3 sigma and 20 % of the truth. Verdict right: `none` without an effect, `explained` or `partly_explained` with the right effects, `unexplained` (or `partly_explained` without a wrong confident effect) outside the library.\n",
            rows.len(),
            if a.quick {
                QUICK_SAMPLES
            } else {
                IRMA4U_SAMPLES
            },
            if a.quick {
                QUICK_SAMPLES / 2
            } else {
                IRMA4U_SAMPLES / 2
            },
            100.0 * CONFIDENT,
        );
        sec.push_str(&tab);
        let _ = writeln!(sec, "\nTotals: {totals}.\n");
        for r in &rows {
            let _ = writeln!(sec, "- {} ({}): {}", r.name, r.robot, r.note);
        }
        write_doc(&sec)?;
    }
    if a.json {
        let v = json!({
            "cases": rows.iter().map(json_of).collect::<Vec<_>>(),
            "totals": {
                "effect_right": [tot[0], tot[1]],
                "parameter_right": [tot[2], tot[3]],
                "verdict_right": [tot[4], tot[5]],
            },
            "seconds": seconds,
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
    } else {
        print!("{tab}");
        println!("\n{totals}");
        for r in &rows {
            if !r.wrong.is_empty() {
                println!(
                    "{} ({}): also found {}",
                    r.name,
                    r.robot,
                    r.wrong.join(", ")
                );
            }
        }
        println!(
            "({} cases, {seconds:.1} s, of which {t_paths:.1} s for the trajectories)",
            rows.len()
        );
    }
    Ok(())
}
