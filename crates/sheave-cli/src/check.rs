//! `sheave check ROBOT [--json] [--pose ...]`.

use serde_json::json;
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
        let out = json!({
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
    Ok(())
}
