//! Building the true machine from the robot and the scenario's perturbations, and
//! the homing procedure (the module documentation of [`super`] gives the model).

use super::{Simulator, arr6, control::controller_pose};
use crate::dataset::HomingTruth;
use crate::effects::Perturbations;
use crate::error::{StaticsError, homing_error};
use crate::sanity::{SanityLimits, SanityReport};
use crate::scenario::Scenario;
use crate::statics::{
    CableLaw, Equilibrium, IgsmSolution, Machine, StaticsOptions, inverse_geometrico_static,
    tension_distribution,
};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sheave_model::{Error, GeometryOffsets, Location, Pose, Robot, RobotClass};
use std::collections::VecDeque;

fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// Builds the true machine from the robot and the perturbations (payload excluded);
/// fails when the perturbed geometry is invalid (a pulley radius not positive, the
/// geometry undefined at home).
fn true_machine(
    robot: &Robot,
    p: &Perturbations,
    tension_target: Option<f64>,
    origin: &str,
) -> Result<Machine, Error> {
    let r = robot
        .with_geometry_offsets(
            &GeometryOffsets {
                platform_anchor: &p.platform_anchor,
                frame_anchor: &p.frame_anchor,
                pulley_radius: &p.pulley_radius,
            },
            "the geometry effects",
        )
        .map_err(|e| e.at(Location::other(origin)))?;
    let n = r.cable_count();
    let laws = match &p.stiffness {
        None => vec![CableLaw::RIGID; n],
        Some(ea) => (0..n)
            .map(|k| {
                let (ts, tt) = p.toe.as_ref().map_or((0.0, 1.0), |t| t[k]);
                CableLaw {
                    stiffness: ea[k],
                    toe_strain: ts,
                    toe_tension: tt,
                }
            })
            .collect(),
    };
    Ok(Machine {
        mass: r.platform().mass,
        center_of_gravity: r.platform().center_of_gravity,
        laws,
        sag_weights: p.sag.clone().unwrap_or_else(|| vec![0.0; n]),
        tension_target,
        robot: r,
    })
}

fn with_payload(m: &Machine, p: &Perturbations) -> Machine {
    let mut m = m.clone();
    if let Some(pl) = &p.payload {
        let total = m.mass + pl.mass;
        m.center_of_gravity =
            (m.center_of_gravity * m.mass + pl.center_of_gravity * pl.mass) / total;
        m.mass = total;
    }
    m
}

impl Simulator {
    /// Builds the simulator for `robot` under `scenario` with random seed `seed`, and
    /// performs the homing procedure.
    pub fn new(robot: &Robot, scenario: &Scenario, seed: u64) -> Result<Simulator, Error> {
        let pert = scenario.perturbations(robot)?;
        if pert.sag.is_some() && pert.stiffness.is_none() {
            return Err(Error::other(
                scenario.origin(),
                "the `sag` effect needs elastic cables: an inextensible heavy cable cannot span its own length",
                "add an `elasticity` effect to the scenario",
            ));
        }
        let mismatch = pert
            .frame_anchor
            .iter()
            .chain(&pert.platform_anchor)
            .any(|v| v.norm() != 0.0)
            || pert
                .pulley_radius
                .iter()
                .chain(&pert.ratio_drive)
                .chain(&pert.homing_drive)
                .any(|&v| v != 0.0)
            || pert.creep.is_some();
        if mismatch && pert.stiffness.is_none() {
            return Err(Error::other(
                scenario.origin(),
                "the machine differs from the model (geometry, drive or creep effects) but its cables are inextensible: the statics would be ill-posed (IRMA4U's stiff yaw mode turns a 2 mm mismatch into ~10 deg of yaw and two slack cables)",
                "add an `elasticity` effect (the robot file's EA values are plausible)",
            ));
        }
        if let Some((g, d)) = pert.latency.iter().find(|l| l.1 < 0.0) {
            return Err(Error::other(
                scenario.origin(),
                format!(
                    "latency of the {g:?} group is negative ({d} s): a simulated sensor cannot report the future"
                ),
                "give the other groups a positive delay instead (only relative timing matters)",
            ));
        }
        let target = scenario.homing.tension_target;
        let mut nominal = Machine::rigid(robot);
        nominal.tension_target = target;
        let base = true_machine(robot, &pert, target, &scenario.origin())?;
        let payload_after = pert.payload.as_ref().is_some_and(|p| p.after_homing);
        let homing_machine = if payload_after {
            base.clone()
        } else {
            with_payload(&base, &pert)
        };
        let loaded = with_payload(&base, &pert);
        let home = robot.home().to_vector();
        let where_ = format!("homing of `{}` at its home pose", robot.name());
        let n = robot.cable_count();
        // The controller's home and its nominal lengths.
        let (ctrl_home, l_home) = controller_pose(&nominal, robot, &home, None)
            .map_err(|e| homing_error(Location::other(&where_), &e))?;
        // True pose and tensions at homing.
        let (true_home, tau_home) = match robot.class() {
            RobotClass::UnderActuated => {
                let IgsmSolution {
                    pose,
                    tensions: tau,
                    ..
                } = inverse_geometrico_static(&homing_machine, &home, robot.actuated())
                    .map_err(|e| homing_error(Location::other(&where_), &e))?;
                (pose, tau)
            }
            _ => {
                let tau = tension_distribution(&homing_machine, &home, target)
                    .map_err(|e| homing_error(Location::other(&where_), &e))?;
                (home, tau)
            }
        };
        let l_true = homing_machine
            .robot
            .cable_lengths(&Pose::from_vector(&true_home))
            .map_err(|e| homing_error(Location::other(&where_), &StaticsError::Geometry(e)))?;
        let l0_home: Vec<f64> = (0..n)
            .map(|k| l_true[k] / (1.0 + homing_machine.laws[k].strain(tau_home[k])))
            .collect();
        let (creep, creep_ref) = match &pert.creep {
            Some((params, true)) => {
                let c: Vec<f64> = (0..n).map(|k| params[k].compliance * tau_home[k]).collect();
                (c.clone(), c)
            }
            _ => (vec![0.0; n], vec![0.0; n]),
        };
        let mut rngs = Vec::new();
        let mut streams: Vec<u64> = Vec::new();
        if let Some((_, s)) = pert.ahrs_noise {
            streams.push(s);
        }
        if let Some((_, _, s)) = pert.yaw_drift {
            streams.push(s);
        }
        if let Some((_, s)) = &pert.load_cell_noise {
            streams.push(*s);
        }
        if let Some((_, _, s)) = pert.tracker_noise {
            streams.push(s);
        }
        streams.extend(pert.tension_noise.iter().map(|t| t.stream));
        for s in streams {
            rngs.push((s, rng_for(seed, s)));
        }
        let max_latency = pert.latency.iter().map(|l| l.1).fold(0.0, f64::max);
        let homing = HomingTruth {
            tension_target: target,
            pose: arr6(&true_home),
            controller_pose: arr6(&ctrl_home),
            tensions: tau_home.clone(),
            unstretched_lengths: l0_home.clone(),
            encoder_lengths: l_home.clone(),
        };
        let eq0 = Equilibrium {
            pose: true_home,
            tensions: tau_home,
            lengths: l_true,
            taut: vec![true; n],
            platform_forces: vec![Vector3::zeros(); n],
            end_forces: vec![(0.0, 0.0); n],
            iterations: 0,
        };
        let mut sim = Simulator {
            robot: robot.clone(),
            nominal,
            machine: loaded,
            payload_mass: pert.payload.as_ref().map_or(0.0, |p| p.mass),
            pert,
            scenario_name: scenario.name.clone(),
            opts: StaticsOptions::default(),
            homing,
            l_cmd: l_home.clone(),
            l_home,
            l0_eff: l0_home.clone(),
            l0_home,
            time: 0.0,
            cmd_pose: Some(ctrl_home),
            creep,
            creep_ref,
            eq: eq0,
            rngs,
            swivel_hold: vec![None; n],
            yaw_walk: 0.0,
            ahrs_state: None,
            tension_phase: Vec::new(),
            last_sample_time: None,
            history: VecDeque::new(),
            max_latency,
            sanity: SanityReport::new(SanityLimits::default()),
            tension_limits: robot
                .cables()
                .iter()
                .map(|c| (c.index, c.tension_min, c.tension_max))
                .collect(),
        };
        sim.solve("the first equilibrium after homing (payload added)")?;
        Ok(sim)
    }
}
