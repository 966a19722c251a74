//! `sheave check ROBOT [--json] [--pose ...] [--effects E [--time T]]`.
//!
//! Loads and validates the robot file, then reports at the pose the cable geometry and
//! the statics: the tensions holding the platform's weight, the stiffness's weakest
//! direction and the closest pair of cables, with a warning for each problem found
//! (`docs/robots.md`, "What `sheave check` reports").

use nalgebra::{Matrix6, SymmetricEigen};
use serde_json::json;
use sheave_estimate::EffectModel;
use sheave_estimate::channel::Builtin;
use sheave_estimate::effect_model::{RowEffects, static_tensions};
use sheave_model::description::limits::{MAX_ANGLE, MAX_COORDINATE};
use sheave_model::{CABLE_CLEARANCE, CablePair, FrameAnchor, Pose, PoseVector, Robot, RobotClass};
use sheave_sim::kinematics::{RotationDerivatives, eval_cable, gravity_terms};
use sheave_sim::statics::{Machine, inverse_geometrico_static, tension_distribution};

/// Arguments of `sheave check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Robot description (TOML), e.g. robots/irma4u.toml.
    pub robot: String,
    /// Pose at which to evaluate the cables, `x,y,z,roll,pitch,yaw` in m and rad
    /// (default: the robot's home pose).
    #[arg(long, allow_hyphen_values = true)]
    pub pose: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Effects file (TOML, docs/effects.md): show what its effects change in every
    /// sensor reading at the pose (tensions: the nominal static tensions there).
    #[arg(long)]
    pub effects: Option<String>,
    /// Time since homing (s) for time-driven effects (yaw drift) with `--effects`.
    #[arg(long, default_value_t = 0.0)]
    pub time: f64,
}

/// One reading with and without the effects.
struct Change {
    signal: String,
    nominal: f64,
    effect: f64,
}

/// What an effects file changes at a pose, and its notes.
struct EffectChanges {
    readings: Vec<Change>,
    notes: Vec<String>,
}

/// What the effects of `path` change in every built-in reading at `pose`.
fn effect_changes(
    robot: &Robot,
    path: &str,
    pose: &Pose,
    time: f64,
) -> Result<EffectChanges, String> {
    let model = EffectModel::load(robot, path).map_err(|e| e.to_string())?;
    let nominal = EffectModel::nominal(robot).map_err(|e| e.to_string())?;
    let x = pose.to_vector();
    let taus = static_tensions(robot, &x, None).map_err(|e| format!("{path}: at the pose: {e}"))?;
    let mut row = RowEffects::new(robot.cable_count());
    row.t = time;
    for (c, t) in row.cables.iter_mut().zip(&taus) {
        c.tension = *t;
        c.usable = *t > 0.0;
    }
    let mut list = Vec::new();
    for c in &robot.cables {
        if c.sensors.encoder.is_some() {
            list.push((format!("l_{}", c.index), Builtin::CableLength(c.index)));
        }
        if c.sensors.swivel_encoder.is_some() {
            list.push((format!("sigma_{}", c.index), Builtin::SwivelAngle(c.index)));
        }
        if let Some(l) = &c.sensors.laser {
            list.push((
                format!("laser_{}", c.index),
                Builtin::Laser(c.index, l.offset),
            ));
        }
    }
    if robot.ahrs.is_some() {
        for (k, n) in ["roll", "pitch", "yaw"].iter().enumerate() {
            list.push((n.to_string(), Builtin::Ahrs(k)));
        }
    }
    let mut out = Vec::new();
    for (name, b) in list {
        let at = |m: &EffectModel| {
            m.predict(b, &x, &row, None).map(|v| v.0).map_err(|e| {
                format!("{path}: `{name}` at the pose: {e}; choose a pose inside the workspace")
            })
        };
        out.push(Change {
            signal: name.clone(),
            nominal: at(&nominal)?,
            effect: at(&model)?,
        });
    }
    Ok(EffectChanges {
        readings: out,
        notes: model.notes().to_vec(),
    })
}

/// Parses `x,y,z,roll,pitch,yaw`.
pub fn parse_pose(s: &str) -> Result<Pose, String> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    if v.len() != 6 {
        return Err(format!(
            "--pose `{s}` has {} values; give six: x,y,z,roll,pitch,yaw (m, rad)",
            v.len()
        ));
    }
    let mut x = [0.0; 6];
    for (k, t) in v.iter().enumerate() {
        x[k] = match t.parse::<f64>() {
            Ok(f) if f.is_finite() => f,
            _ => {
                return Err(format!(
                    "--pose value {} `{t}` is not a finite number; give x,y,z,roll,pitch,yaw in m and rad",
                    k + 1
                ));
            }
        };
    }
    for (k, name) in ["x", "y", "z", "roll", "pitch", "yaw"].iter().enumerate() {
        let (max, unit) = if k < 3 {
            (MAX_COORDINATE, "m")
        } else {
            (MAX_ANGLE, "rad")
        };
        if x[k].abs() > max {
            return Err(format!(
                "--pose {name} = {:e} {unit} is outside the plausible range -{max} to {max} {unit}; give a pose near the robot (docs/robots.md lists the ranges)",
                x[k]
            ));
        }
    }
    Ok(Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]))
}

/// The physical sanity of the robot at one pose (`docs/robots.md`, "What `sheave
/// check` reports"): tensions holding the platform's weight, the stiffness's weakest
/// direction and the closest pair of cables.
struct Sanity {
    /// Under-actuated robots: the equilibrium pose for the actuated coordinates.
    equilibrium: Option<PoseVector>,
    /// Tensions holding the platform's weight (N), when found.
    tensions: Option<Vec<f64>>,
    /// Smallest and largest stiffness eigenvalues and the weakest coordinate.
    stiffness: Option<Stiffness>,
    /// Every pair of cables, closest first.
    pairs: Vec<CablePair>,
    /// Problems found, one sentence each.
    warnings: Vec<String>,
}

/// The stiffness matrix's extreme eigenvalues (pose coordinates, m and rad).
struct Stiffness {
    smallest: f64,
    largest: f64,
    /// The coordinate with the largest share of the smallest eigenvalue's eigenvector.
    weakest: usize,
}

const COORD: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Unit of a stiffness eigenvalue whose eigenvector is dominated by coordinate `k`.
fn stiffness_unit(k: usize) -> &'static str {
    if k < 3 { "N/m" } else { "N m/rad" }
}

/// Below this fraction of the largest eigenvalue, the stiffness counts as near zero
/// in the weakest direction. Assumed: the shipped robots' ratios are 2.7e-4 (IRMA4U's
/// gravity-held pitch) to 0.17, and a platform whose anchors are 10 um apart has 3.5e-8
/// in yaw. The eigenvalues mix N/m and N m/rad, so the ratio is a screen, not a law.
const STIFFNESS_RATIO: f64 = 1e-6;

/// Stiffness `K = d2U/dzeta2` of the platform at `x` with tensions `tau`: gravity's
/// Hessian, each cable's geometric term `tau_i d2l_i/dzeta2` and its elastic term
/// `(EA_i / l_i) dl_i/dzeta dl_i/dzeta^T` (`docs/kinematics.md`, "Stiffness").
fn stiffness(robot: &Robot, x: &PoseVector, tau: &[f64]) -> Option<Stiffness> {
    let rd = RotationDerivatives::new(x);
    let (_, _, gh) = gravity_terms(&rd, robot.platform.mass, &robot.platform.center_of_gravity);
    let mut k: Matrix6<f64> = gh;
    for (c, t) in robot.cables.iter().zip(tau) {
        let e = eval_cable(c, &rd).ok()?;
        k += e.hessian * *t + e.gradient * e.gradient.transpose() * (c.stiffness / e.state.length);
    }
    let k = (k + k.transpose()) * 0.5;
    if !k.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eig = SymmetricEigen::new(k);
    let (mut lo, mut hi) = (0, 0);
    for i in 1..6 {
        if eig.eigenvalues[i] < eig.eigenvalues[lo] {
            lo = i;
        }
        if eig.eigenvalues[i] > eig.eigenvalues[hi] {
            hi = i;
        }
    }
    let v = eig.eigenvectors.column(lo);
    let weakest = (0..6).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))?;
    Some(Stiffness {
        smallest: eig.eigenvalues[lo],
        largest: eig.eigenvalues[hi],
        weakest,
    })
}

/// Checks the tensions, stiffness and cable clearances at `pose`.
fn sanity(robot: &Robot, pose: &Pose) -> Result<Sanity, String> {
    let mut warnings = Vec::new();
    let x = pose.to_vector();
    let mut equilibrium = None;
    let machine = Machine::elastic(robot);
    let tensions = if robot.class() == RobotClass::UnderActuated {
        match inverse_geometrico_static(&Machine::rigid(robot), &x, &robot.actuated) {
            Ok(solution) => {
                equilibrium = Some(solution.pose);
                Some(solution.tensions)
            }
            Err(e) => {
                warnings.push(format!(
                    "no static equilibrium for the actuated coordinates of this pose: {e}"
                ));
                None
            }
        }
    } else {
        match tension_distribution(&machine, &x, None) {
            Ok(tau) => Some(tau),
            Err(e) => {
                warnings.push(format!(
                    "the cables cannot hold the platform's weight at this pose: {e}"
                ));
                None
            }
        }
    };
    if let Some(tau) = &tensions {
        for (c, t) in robot.cables.iter().zip(tau) {
            if *t < c.tension_min - 1e-9 || *t > c.tension_max + 1e-9 {
                warnings.push(format!(
                    "cable {} needs {t:.3} N to hold the platform, outside its limits {}..{} N",
                    c.index, c.tension_min, c.tension_max
                ));
            }
        }
    }
    let at = equilibrium.unwrap_or(x);
    // Without a feasible distribution, the stiffness uses the least-squares tensions
    // clamped at zero (an estimate, said so in docs/robots.md).
    let tau_k = match &tensions {
        Some(t) => t.clone(),
        None => static_tensions(robot, &at, None)
            .map_err(|e| format!("at the pose: {e}; choose a pose inside the workspace"))?,
    };
    let stiffness = stiffness(robot, &at, &tau_k);
    match &stiffness {
        Some(s) if s.smallest <= STIFFNESS_RATIO * s.largest.abs() => {
            let what = if s.smallest < -STIFFNESS_RATIO * s.largest.abs() {
                "negative"
            } else {
                "near zero"
            };
            warnings.push(format!(
                "the stiffness is {what} in the direction of {} (smallest eigenvalue {:.3e} {}, {:.1e} of the largest): the platform is barely held or unstable there, the robot is (nearly) singular at this pose; spread the platform anchors or change the pose",
                COORD[s.weakest],
                s.smallest,
                stiffness_unit(s.weakest),
                s.smallest / s.largest.abs()
            ));
        }
        Some(_) => {}
        None => warnings.push("the stiffness matrix is not finite at this pose".into()),
    }
    let pairs = robot
        .cable_pairs(&Pose::from_vector(&at))
        .map_err(|e| format!("at the pose: {e}; choose a pose inside the workspace"))?;
    for p in &pairs {
        if p.interferes(CABLE_CLEARANCE) {
            let how = if p.shared_end {
                "run along one line from their shared anchor".to_string()
            } else if p.distance < 1e-6 {
                "intersect".to_string()
            } else {
                format!(
                    "come within {} m of each other (clearance {CABLE_CLEARANCE} m)",
                    metres(p.distance)
                )
            };
            warnings.push(format!(
                "cables {} and {} {how} at this pose: they interfere",
                p.first, p.second
            ));
        }
    }
    Ok(Sanity {
        equilibrium,
        tensions,
        stiffness,
        pairs,
        warnings,
    })
}

/// Runs the subcommand.
pub fn run(a: &CheckArgs) -> Result<(), String> {
    let robot = Robot::load(&a.robot).map_err(|e| e.to_string())?;
    let pose = match &a.pose {
        Some(s) => parse_pose(s)?,
        None => robot.home,
    };
    let states = robot.inverse_kinematics(&pose).map_err(|e| {
        format!(
            "{}: at pose {:?}: {e}; choose a pose inside the workspace",
            a.robot,
            pose.to_vector().as_slice()
        )
    })?;
    let finite = states.iter().all(|s| {
        s.length.is_finite()
            && s.straight_length.is_finite()
            && s.wrap_angle.is_finite()
            && s.swivel_angle.is_none_or(f64::is_finite)
    });
    if !finite {
        return Err(format!(
            "{}: at pose {:?}: the cable geometry is not finite; choose a pose inside the workspace",
            a.robot,
            pose.to_vector().as_slice()
        ));
    }
    let sanity = sanity(&robot, &pose).map_err(|e| format!("{}: {e}", a.robot))?;
    if a.json {
        let cables: Vec<_> = robot
            .cables
            .iter()
            .zip(&states)
            .map(|(c, s)| {
                json!({
                    "index": c.index,
                    "anchor": match c.anchor { FrameAnchor::SwivelPulley(_) => "swivel_pulley", FrameAnchor::Point(_) => "point" },
                    "length": s.length,
                    "straight_length": s.straight_length,
                    "swivel_angle": s.swivel_angle,
                    "wrap_angle": s.wrap_angle,
                    "exit_point": s.exit_point.as_slice(),
                    "direction": s.direction.as_slice(),
                })
            })
            .collect();
        let effects = match &a.effects {
            Some(path) => {
                let EffectChanges {
                    readings: ch,
                    notes,
                } = effect_changes(&robot, path, &pose, a.time)?;
                json!({
                    "file": path,
                    "readings": ch.iter().map(|c| json!({"signal": c.signal, "nominal": c.nominal, "with_effects": c.effect, "change": c.effect - c.nominal})).collect::<Vec<_>>(),
                    "notes": notes,
                })
            }
            None => serde_json::Value::Null,
        };
        let out = json!({
            "effects": effects,
            "file": a.robot,
            "name": robot.name,
            "class": robot.class().to_string(),
            "cables": robot.cable_count(),
            "mass": robot.platform.mass,
            "actuated": robot.actuated.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "pose": pose.to_vector().as_slice(),
            "cable": cables,
            "statics": statics_json(&sanity),
            "warnings": sanity.warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out).expect("json"));
        return Ok(());
    }
    match sanity.warnings.len() {
        0 => outln!("{}: {} is valid", a.robot, robot.name),
        k => outln!(
            "{}: {} is a valid file, with {k} warning{} at this pose (below)",
            a.robot,
            robot.name,
            if k == 1 { "" } else { "s" }
        ),
    }
    outln!(
        "class: {} ({} cables, 6 DoF)",
        robot.class(),
        robot.cable_count()
    );
    outln!("platform mass: {} kg", robot.platform.mass);
    outln!(
        "actuated coordinates: {}",
        robot
            .actuated
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let p = pose.to_vector();
    outln!(
        "at pose [x y z roll pitch yaw] = [{:.4} {:.4} {:.4} {:.4} {:.4} {:.4}] (m, rad):",
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5]
    );
    outln!(
        "{:>5}  {:>14}  {:>10}  {:>11}  {:>10}",
        "cable",
        "anchor",
        "length m",
        "swivel rad",
        "wrap rad"
    );
    for (c, s) in robot.cables.iter().zip(&states) {
        let kind = match c.anchor {
            FrameAnchor::SwivelPulley(_) => "swivel_pulley",
            FrameAnchor::Point(_) => "point",
        };
        let sw = s
            .swivel_angle
            .map(|v| format!("{v:.5}"))
            .unwrap_or_else(|| "-".into());
        outln!(
            "{:>5}  {:>14}  {:>10.5}  {:>11}  {:>10.5}",
            c.index,
            kind,
            s.length,
            sw,
            s.wrap_angle
        );
    }
    print_statics(&robot, &sanity)?;
    if let Some(path) = &a.effects {
        let EffectChanges {
            readings: ch,
            notes,
        } = effect_changes(&robot, path, &pose, a.time)?;
        outln!(
            "effects of {path} at this pose (nominal static tensions, t = {} s):",
            a.time
        );
        outln!(
            "{:>9}  {:>14}  {:>14}  {:>12}",
            "reading",
            "nominal",
            "with effects",
            "change"
        );
        for c in &ch {
            outln!(
                "{:>9}  {:>14.7}  {:>14.7}  {:>12.3e}",
                c.signal,
                c.nominal,
                c.effect,
                c.effect - c.nominal
            );
        }
        for n in notes {
            outln!("note: {n}");
        }
    }
    Ok(())
}

/// A distance for people: four decimals, or two significant digits below 0.1 mm.
fn metres(d: f64) -> String {
    if d >= 1e-4 || d == 0.0 {
        format!("{d:.4}")
    } else {
        format!("{d:.1e}")
    }
}

/// The statics section of the text report.
fn print_statics(robot: &Robot, s: &Sanity) -> Result<(), String> {
    outln!("statics at this pose:");
    if let Some(xe) = &s.equilibrium {
        let free: Vec<String> = (0..6)
            .filter(|k| !robot.actuated.iter().any(|c| c.index() == *k))
            .map(|k| format!("{} = {:.5} rad", COORD[k], xe[k]))
            .collect();
        outln!(
            "  static equilibrium for the actuated coordinates: {}",
            free.join(", ")
        );
    }
    match &s.tensions {
        Some(t) => outln!(
            "  tensions holding the platform (N): {}",
            t.iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        None => outln!("  tensions holding the platform: none found (see the warnings)"),
    }
    if let Some(k) = &s.stiffness {
        outln!(
            "  stiffness: smallest eigenvalue {:.4e} (weakest direction: {}, {}), largest {:.4e}",
            k.smallest,
            COORD[k.weakest],
            stiffness_unit(k.weakest),
            k.largest
        );
    }
    if let Some(p) = s.pairs.iter().find(|p| !p.shared_end) {
        outln!(
            "  closest cables: {} and {}, {} m apart (interference below {CABLE_CLEARANCE} m)",
            p.first,
            p.second,
            metres(p.distance)
        );
    }
    for w in &s.warnings {
        outln!("warning: {w}");
    }
    Ok(())
}

/// The statics section of the JSON report.
fn statics_json(s: &Sanity) -> serde_json::Value {
    json!({
        "equilibrium_pose": s.equilibrium.map(|x| x.as_slice().to_vec()),
        "tensions": s.tensions,
        "stiffness": s.stiffness.as_ref().map(|k| json!({
            "smallest_eigenvalue": k.smallest,
            "largest_eigenvalue": k.largest,
            "weakest_direction": COORD[k.weakest],
        })),
        "closest_cables": s.pairs.iter().find(|p| !p.shared_end).map(|p| json!({
            "cables": [p.first, p.second],
            "distance": p.distance,
        })),
        "clearance": CABLE_CLEARANCE,
    })
}
