//! `sheave check ROBOT [--json] [--pose ...] [--effects E [--time T]]`.

use serde_json::json;
use sheave_estimate::EffectModel;
use sheave_estimate::channel::Builtin;
use sheave_estimate::effect_model::{RowEffects, static_tensions};
use sheave_model::{FrameAnchor, Pose, Robot};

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

/// What the effects of `path` change in every built-in reading at `pose`.
fn effect_changes(
    robot: &Robot,
    path: &str,
    pose: &Pose,
    time: f64,
) -> Result<(Vec<Change>, Vec<String>), String> {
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
    Ok((out, model.notes().to_vec()))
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
    Ok(Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]))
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
                let (ch, notes) = effect_changes(&robot, path, &pose, a.time)?;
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
        });
        println!("{}", serde_json::to_string_pretty(&out).expect("json"));
        return Ok(());
    }
    println!("{}: {} is valid", a.robot, robot.name);
    println!(
        "class: {} ({} cables, 6 DoF)",
        robot.class(),
        robot.cable_count()
    );
    println!("platform mass: {} kg", robot.platform.mass);
    println!(
        "actuated coordinates: {}",
        robot
            .actuated
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let p = pose.to_vector();
    println!(
        "at pose [x y z roll pitch yaw] = [{:.4} {:.4} {:.4} {:.4} {:.4} {:.4}] (m, rad):",
        p[0], p[1], p[2], p[3], p[4], p[5]
    );
    println!(
        "{:>5}  {:>14}  {:>10}  {:>11}  {:>10}",
        "cable", "anchor", "length m", "swivel rad", "wrap rad"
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
        println!(
            "{:>5}  {:>14}  {:>10.5}  {:>11}  {:>10.5}",
            c.index, kind, s.length, sw, s.wrap_angle
        );
    }
    if let Some(path) = &a.effects {
        let (ch, notes) = effect_changes(&robot, path, &pose, a.time)?;
        println!(
            "effects of {path} at this pose (nominal static tensions, t = {} s):",
            a.time
        );
        println!(
            "{:>9}  {:>14}  {:>14}  {:>12}",
            "reading", "nominal", "with effects", "change"
        );
        for c in &ch {
            println!(
                "{:>9}  {:>14.7}  {:>14.7}  {:>12.3e}",
                c.signal,
                c.nominal,
                c.effect,
                c.effect - c.nominal
            );
        }
        for n in notes {
            println!("note: {n}");
        }
    }
    Ok(())
}
