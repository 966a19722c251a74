//! Effect-aware estimation: the estimator's measurement model augmented by the
//! effects of the shared vocabulary (`sheave-effects`), so that an effect found in a
//! log is added to the estimator by name (`docs/effects.md`).
//!
//! An [`EffectModel`] holds the nominal robot, the effect parameters
//! ([`EffectParams`], a flat vector with a named [`Layout`] for fitting), the homing
//! reference the encoder model needs, and derived data: the robot with its geometry
//! perturbed (frame anchors, platform anchors, pulley radii), the cable laws, the home
//! state. [`EffectModel::prepare`] turns a dataset into per-sample inputs (true
//! tensions, creep states, latency-shifted signals); [`EffectModel::predict_builtin`]
//! gives `h(x; theta)` with its Jacobians in `x` and `theta`.

pub mod changes;
pub mod params;
mod predict;
mod prepare;

pub use params::{Block, EffectParams, FixedSettings, LATENCY_GROUPS, Layout, ParamId};
pub use predict::{CableRow, DenseTheta, NoTheta, RowEffects, ThetaSink};
pub use prepare::{Prepared, shift_column, time_runs};

use crate::channel::{Builtin, EvalContext, EvalError};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use sheave_effects::{CableLaw, Homing, Scenario};
use sheave_model::{
    Error, GeometryOffsets, Location, Pose, PoseFrame, PoseVector, Robot, rotation_rpy,
};

/// Standard gravity (m/s^2), `docs/kinematics.md`.
const G0: f64 = 9.80665;

/// The effect types that change no prediction: they are what error models represent
/// (`docs/effects.md`, "Noise-like effects"), with the error-model type that does.
pub const NOISE_LIKE: [(&str, &str); 6] = [
    (
        "ahrs_noise",
        "constant (std per axis) on ahrs_roll, ahrs_pitch, ahrs_yaw",
    ),
    (
        "load_cell_noise",
        "a tension-dependent model's input noise: widen the length and swivel models (linear or inverse)",
    ),
    (
        "tension_noise",
        "the envelope's own form (constant, linear, inverse or polynomial) on that channel group",
    ),
    (
        "tracker_noise",
        "none: it is ground-truth noise and only raises the accuracy figures' floor",
    ),
    (
        "swivel_friction",
        "inverse (dead band wider at low tension) on swivel_angle",
    ),
    (
        "payload",
        "none: the logged tensions already carry the load; it changes the machine, not a sensor",
    ),
];

/// The homing state the encoder model is referenced to (`docs/effects.md`,
/// "Encoders").
#[derive(Clone, Debug, PartialEq)]
pub struct HomingReference {
    /// True platform pose at homing.
    pub pose: PoseVector,
    /// True tensions at homing (N).
    pub tensions: Vec<f64>,
    /// Encoder readings set at homing (m).
    pub encoder_lengths: Vec<f64>,
    /// Where each came from, for reports: `"file"` or `"nominal"`.
    pub source: &'static str,
}

impl HomingReference {
    /// The reference from an effects file's `[homing]` table where it records the
    /// state (a truth file does); what it lacks comes from the nominal robot: pose
    /// the robot file's `home`, encoder lengths the nominal lengths at the controller
    /// pose, tensions the nominal static tensions at the pose (least squares for
    /// fewer than six cables; Pott's closed form around `tension_target`, default the
    /// middle of the limits, otherwise; assumed).
    pub fn resolve(robot: &Robot, homing: &Homing, file: &str) -> Result<Self, Error> {
        let n = robot.cable_count();
        let check = |v: &Option<Vec<f64>>, key: &str| -> Result<(), Error> {
            match v {
                Some(v) if v.len() != n || v.iter().any(|x| !x.is_finite()) => Err(Error::new(
                    Location::text(file, 0, 0, ""),
                    format!(
                        "`homing.{key}` has {} entries (or a non-finite one) but robot `{}` has {n} cables",
                        v.len(),
                        robot.name()
                    ),
                    "give one finite value per cable, in index order, or leave the key out",
                )),
                _ => Ok(()),
            }
        };
        check(&homing.tensions, "tensions")?;
        check(&homing.encoder_lengths, "encoder_lengths")?;
        let pose = homing
            .pose
            .map(|p| PoseVector::from_column_slice(&p))
            .unwrap_or_else(|| robot.home().to_vector());
        let ctrl = homing
            .controller_pose
            .map(|p| PoseVector::from_column_slice(&p))
            .unwrap_or(pose);
        let geometry = |e: sheave_model::GeometryError| {
            Error::new(
                Location::text(file, 0, 0, ""),
                format!("the homing pose is outside the robot's geometry: {e}"),
                "check `homing.pose` and the robot file's `home`",
            )
        };
        let encoder_lengths = match &homing.encoder_lengths {
            Some(v) => v.clone(),
            None => robot
                .cable_lengths(&Pose::from_vector(&ctrl))
                .map_err(geometry)?,
        };
        let (tensions, source) = match &homing.tensions {
            Some(v) => (v.clone(), "file"),
            None => (
                static_tensions(robot, &pose, homing.tension_target).map_err(geometry)?,
                "nominal",
            ),
        };
        Ok(HomingReference {
            pose,
            tensions,
            encoder_lengths,
            source,
        })
    }
}

/// Nominal static tensions at `pose`: `A tau = w` with `A`'s columns the unit cable
/// directions and their moments, `w` the platform's weight wrench; least squares for
/// fewer than seven cables, otherwise Pott's `tau = t_m + A^+ (w - A t_m)` around
/// `target` (default: the middle of each cable's limits). Negative tensions clamp to 0.
pub fn static_tensions(
    robot: &Robot,
    pose: &PoseVector,
    target: Option<f64>,
) -> Result<Vec<f64>, sheave_model::GeometryError> {
    let frame = PoseFrame::new(pose);
    let n = robot.cable_count();
    let mut a = DMatrix::zeros(6, n);
    for (k, c) in robot.cables().iter().enumerate() {
        let (st, off) = c.evaluate(&frame)?;
        let t = st.direction;
        let m = off.cross(&t);
        for j in 0..3 {
            a[(j, k)] = t[j];
            a[(3 + j, k)] = m[j];
        }
    }
    let mg = Vector3::new(0.0, 0.0, -G0 * robot.platform().mass);
    let cg = frame.rotation * robot.platform().center_of_gravity;
    let mom = cg.cross(&mg);
    let w = DVector::from_column_slice(&[mg.x, mg.y, mg.z, mom.x, mom.y, mom.z]);
    let pinv = a
        .clone()
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::zeros(n, 6));
    let tau = if n > 6 {
        let tm = DVector::from_iterator(
            n,
            robot
                .cables()
                .iter()
                .map(|c| target.unwrap_or(0.5 * (c.tension_min + c.tension_max))),
        );
        &tm + &pinv * (&w - &a * &tm)
    } else {
        &pinv * &w
    };
    Ok(tau.iter().map(|t| t.max(0.0)).collect())
}

/// The home state of one cable under the effect model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HomeCable {
    /// Encoder reading set at homing (m).
    pub encoder: f64,
    /// Unstretched length at homing `L0_home = l(home) / (1 + eps(tau_home))` (m).
    pub unstretched: f64,
    /// `1 / (1 + eps(tau_home))`.
    pub factor: f64,
    /// `d L0_home / d compliance`.
    pub d_unstretched_dc: f64,
    /// `dl/da` at home (world).
    pub gradient: Vector3<f64>,
    /// Platform rotation at home.
    pub rotation: Matrix3<f64>,
    /// `dl/dr` at home.
    pub dl_dr: f64,
}

/// A fixed AHRS mounting rotation and its rate axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Misalignment {
    pub rotation: Matrix3<f64>,
    pub rate_axes: Matrix3<f64>,
}

/// The estimator's measurement model with effects (see the module docs).
#[derive(Clone, Debug)]
pub struct EffectModel {
    nominal: Robot,
    robot: Robot,
    params: EffectParams,
    fixed: FixedSettings,
    layout: Layout,
    homing: HomingReference,
    laws: Vec<CableLaw>,
    home: Vec<HomeCable>,
    misalignment: Option<Misalignment>,
    notes: Vec<String>,
}

impl EffectModel {
    /// The model of an effects file (scenario, truth file or diagnosis result) for
    /// `robot`. Noise-like effects change no prediction: each is listed in
    /// [`EffectModel::notes`] with the error-model type that represents it.
    pub fn from_scenario(robot: &Robot, sc: &Scenario) -> Result<Self, Error> {
        let p = sc.perturbations(robot)?;
        let (params, fixed) = EffectParams::from_perturbations(&p);
        let file = sc
            .locations
            .first()
            .and_then(|l| l.file())
            .unwrap_or(&sc.name)
            .to_string();
        let homing = HomingReference::resolve(robot, &sc.homing, &file)?;
        let mut m = EffectModel::new(robot, params, fixed, homing)?;
        for e in &sc.effects {
            let tag = e.typetag_name();
            if let Some((_, model)) = NOISE_LIKE.iter().find(|(t, _)| *t == tag) {
                m.notes.push(format!(
                    "effect `{tag}` changes no prediction; its error model: {model}"
                ));
            }
            if tag == "yaw_drift" {
                m.notes.push(
                    "effect `yaw_drift`: the rate is modelled; its random walk is noise (an error model's)".into(),
                );
            }
        }
        Ok(m)
    }

    /// Loads an effects file for `robot`.
    pub fn load(robot: &Robot, path: impl AsRef<std::path::Path>) -> Result<Self, Error> {
        EffectModel::from_scenario(robot, &Scenario::load(path)?)
    }

    /// The model with parameters `params` (fit coordinates), settings `fixed` and the
    /// homing reference `homing`. Fails when the perturbed geometry is invalid (a
    /// pulley radius not positive) or undefined at the homing pose.
    pub fn new(
        robot: &Robot,
        params: EffectParams,
        fixed: FixedSettings,
        homing: HomingReference,
    ) -> Result<Self, Error> {
        let n = robot.cable_count();
        let bad = |what: String, fix: &str| Error::other("effect model", what, fix);
        if params.cables() != n || homing.tensions.len() != n || homing.encoder_lengths.len() != n {
            return Err(bad(
                format!(
                    "parameters for {} cables, robot `{}` has {n}",
                    params.cables(),
                    robot.name()
                ),
                "build the parameters for this robot",
            ));
        }
        if let Some(i) = params.to_vec().iter().position(|v| !v.is_finite()) {
            return Err(bad(
                format!("parameter {} is not finite", Layout::new(n).id(i).name()),
                "give finite values",
            ));
        }
        let perturbed = robot
            .with_geometry_offsets(
                &GeometryOffsets {
                    platform_anchor: &params.platform_anchor,
                    frame_anchor: &params.frame_anchor,
                    pulley_radius: &params.pulley_radius,
                },
                "the effect parameters",
            )
            .map_err(|e| e.at(Location::other("effect model")))?;
        for (k, c) in perturbed.cables().iter().enumerate() {
            if params.creep_time[k] <= 0.0 {
                return Err(bad(
                    format!(
                        "the creep retardation time of cable {} is {} s",
                        c.index, params.creep_time[k]
                    ),
                    "give a positive time",
                ));
            }
        }
        let laws: Vec<CableLaw> = (0..n)
            .map(|k| {
                let (ts, tt) = fixed.toe.as_ref().map_or((0.0, 1.0), |t| t[k]);
                CableLaw {
                    stiffness: if params.compliance[k] > 0.0 {
                        1.0 / params.compliance[k]
                    } else {
                        f64::INFINITY
                    },
                    toe_strain: ts,
                    toe_tension: tt,
                }
            })
            .collect();
        let frame = PoseFrame::new(&homing.pose);
        let mut home = Vec::with_capacity(n);
        for (k, c) in perturbed.cables().iter().enumerate() {
            let (st, off) = c.evaluate(&frame).map_err(|e| {
                bad(
                    format!("the homing pose is outside the perturbed geometry: {e}"),
                    "check the homing pose and the geometry effects' magnitudes",
                )
            })?;
            let a = frame.position + off;
            let tau = homing.tensions[k].max(0.0);
            let factor = 1.0 / (1.0 + laws[k].strain(tau));
            home.push(HomeCable {
                encoder: homing.encoder_lengths[k],
                unstretched: st.length * factor,
                factor,
                d_unstretched_dc: -st.length * factor * factor * tau,
                gradient: st.length_gradient,
                rotation: frame.rotation,
                dl_dr: predict::length_radius_derivative(&c.anchor, &a, &st),
            });
        }
        let misalignment = if params.ahrs_misalignment.iter().any(|v| *v != 0.0) {
            let [r, p, y] = params.ahrs_misalignment;
            Some(Misalignment {
                rotation: rotation_rpy(r, p, y),
                rate_axes: predict::rate_axes(&Vector3::new(r, p, y)),
            })
        } else {
            None
        };
        Ok(EffectModel {
            nominal: robot.clone(),
            robot: perturbed,
            layout: Layout::new(n),
            params,
            fixed,
            homing,
            laws,
            home,
            misalignment,
            notes: Vec::new(),
        })
    }

    /// The nominal model (every parameter zero) with the nominal homing reference.
    pub fn nominal(robot: &Robot) -> Result<Self, Error> {
        let homing = HomingReference::resolve(robot, &Homing::default(), "nominal")?;
        EffectModel::new(
            robot,
            EffectParams::zero(robot.cable_count()),
            FixedSettings::default(),
            homing,
        )
    }

    /// The same model with other parameters (fit coordinates, [`Layout`] order).
    pub fn with_theta(&self, theta: &[f64]) -> Result<Self, Error> {
        let mut p = self.params.clone();
        p.set_vec(theta);
        let mut m = EffectModel::new(&self.nominal, p, self.fixed.clone(), self.homing.clone())?;
        m.notes.clone_from(&self.notes);
        Ok(m)
    }

    /// The nominal robot.
    pub fn nominal_robot(&self) -> &Robot {
        &self.nominal
    }

    /// The robot with the geometry effects applied: build [`EvalContext`]s on it.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The parameters.
    pub fn params(&self) -> &EffectParams {
        &self.params
    }

    /// The settings that are not fitted.
    pub fn fixed(&self) -> &FixedSettings {
        &self.fixed
    }

    /// The flat parameter vector.
    pub fn theta(&self) -> Vec<f64> {
        self.params.to_vec()
    }

    /// The layout of the flat parameter vector.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The homing reference.
    pub fn homing(&self) -> &HomingReference {
        &self.homing
    }

    /// Notes on effects that change no prediction.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// `true` when some prediction depends on the logged tensions (elasticity, sag
    /// or creep is on).
    pub fn uses_tensions(&self) -> bool {
        let p = &self.params;
        p.compliance.iter().any(|c| *c != 0.0)
            || p.sag_weight.iter().any(|c| *c != 0.0)
            || p.creep_compliance.iter().any(|c| *c != 0.0)
            || self.fixed.toe.is_some()
    }

    /// `true` when no parameter changes any prediction.
    pub fn is_nominal(&self) -> bool {
        self.params == EffectParams::zero(self.nominal.cable_count())
    }

    /// The effects as `[[effect]]` values (for writing a file both the simulator and
    /// the estimator load).
    pub fn to_effects(&self) -> Vec<Box<dyn sheave_effects::Effect>> {
        self.params.to_effects(&self.fixed)
    }

    /// Effect-aware prediction of a built-in channel at pose `x`, with its pose row
    /// and, when `dtheta` is given ([`Layout::len`] entries, overwritten), its
    /// parameter row. Allocates a cable cache: for the batch problems of the
    /// diagnosis, not for the real-time solve.
    pub fn predict(
        &self,
        b: Builtin,
        x: &PoseVector,
        row: &RowEffects,
        dtheta: Option<&mut [f64]>,
    ) -> Result<(f64, [f64; 6]), EvalError> {
        let mut cache = vec![None; self.robot.cable_count()];
        let mut ctx = EvalContext::new(&self.robot, x, &mut cache);
        match dtheta {
            None => Ok(self.predict_builtin(b, &mut ctx, row, &mut NoTheta)?),
            Some(d) => {
                d.iter_mut().for_each(|v| *v = 0.0);
                Ok(self.predict_builtin(b, &mut ctx, row, &mut DenseTheta(d))?)
            }
        }
    }
}
