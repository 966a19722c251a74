//! `sheave check ROBOT [--json] [--pose ...] [--effects E [--time T]]`.
//!
//! Loads and validates the robot file, then reports at the pose the cable geometry and
//! the statics: the tensions holding the platform's weight, the stiffness's weakest
//! direction and the closest pair of cables, with a warning for each problem found
//! (`docs/robots.md`, "What `sheave check` reports").

use serde_json::json;
use sheave_estimate::EffectModel;
use sheave_estimate::effect_model::changes::{ChangesError, EffectChanges};
use sheave_estimate::effect_model::static_tensions;
use sheave_model::pose::COORDINATE_NAMES;
use sheave_model::{CABLE_CLEARANCE, FrameAnchor, Pose, Robot};
use sheave_sim::pose_statics::{PoseStatics, format_distance};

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

/// What the effects of `path` change in every built-in reading at `pose`.
fn effect_changes(
    robot: &Robot,
    path: &str,
    pose: &Pose,
    time: f64,
) -> Result<EffectChanges, String> {
    let model = EffectModel::load(robot, path).map_err(|e| e.to_string())?;
    EffectChanges::at(robot, &model, pose, time).map_err(|e| match e {
        ChangesError::Nominal(e) => e.to_string(),
        e => format!("{path}: {e}"),
    })
}

/// Runs the subcommand.
pub fn run(a: &CheckArgs) -> Result<(), String> {
    let robot = Robot::load(&a.robot).map_err(|e| e.to_string())?;
    let pose = match &a.pose {
        Some(s) => s.parse::<Pose>().map_err(|e| format!("--pose {e}"))?,
        None => *robot.home(),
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
    // Without a feasible distribution, the stiffness uses the least-squares tensions
    // clamped at zero (an estimate, said so in docs/robots.md).
    let sanity =
        PoseStatics::at(&robot, &pose, |x| static_tensions(&robot, x, None)).map_err(|e| {
            format!(
                "{}: at the pose: {e}; choose a pose inside the workspace",
                a.robot
            )
        })?;
    if a.json {
        let cables: Vec<_> = robot
            .cables()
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
                    "readings": ch.iter().map(|c| json!({"signal": c.signal.column(), "nominal": c.nominal, "with_effects": c.effect, "change": c.change()})).collect::<Vec<_>>(),
                    "notes": notes,
                })
            }
            None => serde_json::Value::Null,
        };
        let out = json!({
            "effects": effects,
            "file": a.robot,
            "name": robot.name(),
            "class": robot.class().to_string(),
            "cables": robot.cable_count(),
            "mass": robot.platform().mass,
            "actuated": robot.actuated().iter().map(|c| c.name()).collect::<Vec<_>>(),
            "pose": pose.to_vector().as_slice(),
            "cable": cables,
            "statics": statics_json(&sanity),
            "warnings": sanity.warnings.iter().map(ToString::to_string).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&out).expect("json"));
        return Ok(());
    }
    match sanity.warnings.len() {
        0 => outln!("{}: {} is valid", a.robot, robot.name()),
        k => outln!(
            "{}: {} is a valid file, with {k} warning{} at this pose (below)",
            a.robot,
            robot.name(),
            if k == 1 { "" } else { "s" }
        ),
    }
    outln!(
        "class: {} ({} cables, 6 DoF)",
        robot.class(),
        robot.cable_count()
    );
    outln!("platform mass: {} kg", robot.platform().mass);
    outln!(
        "actuated coordinates: {}",
        robot
            .actuated()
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
    for (c, s) in robot.cables().iter().zip(&states) {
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
                c.signal.column(),
                c.nominal,
                c.effect,
                c.change()
            );
        }
        for n in notes {
            outln!("note: {n}");
        }
    }
    Ok(())
}

/// The statics section of the text report.
fn print_statics(robot: &Robot, s: &PoseStatics) -> Result<(), String> {
    outln!("statics at this pose:");
    if let Some(xe) = &s.equilibrium {
        let free: Vec<String> = (0..6)
            .filter(|k| !robot.actuated().iter().any(|c| c.index() == *k))
            .map(|k| format!("{} = {:.5} rad", COORDINATE_NAMES[k], xe[k]))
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
            k.weakest.name(),
            k.unit(),
            k.largest
        );
    }
    if let Some(p) = s.closest_pair() {
        outln!(
            "  closest cables: {} and {}, {} m apart (interference below {CABLE_CLEARANCE} m)",
            p.first,
            p.second,
            format_distance(p.distance)
        );
    }
    for w in &s.warnings {
        outln!("warning: {w}");
    }
    Ok(())
}

/// The statics section of the JSON report.
fn statics_json(s: &PoseStatics) -> serde_json::Value {
    json!({
        "equilibrium_pose": s.equilibrium.map(|x| x.as_slice().to_vec()),
        "tensions": s.tensions,
        "stiffness": s.stiffness.as_ref().map(|k| json!({
            "smallest_eigenvalue": k.smallest,
            "largest_eigenvalue": k.largest,
            "weakest_direction": k.weakest.name(),
        })),
        "closest_cables": s.closest_pair().map(|p| json!({
            "cables": [p.first, p.second],
            "distance": p.distance,
        })),
        "clearance": CABLE_CLEARANCE,
    })
}
