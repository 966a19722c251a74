//! Statics of the simulated machine: forward statics (commanded unstretched lengths to
//! the pose at rest), the inverse geometrico-static model of under-actuated robots and
//! the tension distribution of over-constrained ones.
//!
//! # Forward statics
//! The pose `zeta` at rest minimises the potential energy
//! `U(zeta) = m g0 z_G(zeta) + sum_i E_i(l_i(zeta))`, with `E_i` the elastic energy of
//! cable `i` (zero while slack). For the stiff yaw mode of
//! IRMA4U, the solver does not minimise `U` as a stiff penalty but solves its
//! stationarity conditions in the smooth *mixed* form, pose and tensions as unknowns:
//!
//! ```text
//! dU_g/dzeta + sum_i tau_i dl_i/dzeta = 0                  (6 equations)
//! l_i(zeta) - L0_i (1 + eps_i(tau_i)) = 0    for taut cables  (one per cable)
//! tau_i = 0                                  for slack cables
//! ```
//!
//! where `eps_i(tau)` is the cable's strain law ([`CableLaw`]; zero for an inextensible
//! cable, which makes the same equations the rigid model). Newton's method on this
//! system uses the analytic gradients and Hessians of [`crate::kinematics`]; it is
//! damped by step-length limits, a backtracking line search on the scaled residual and
//! a Levenberg term when the linear system is singular. Slack cables are handled by an
//! active set (a taut cable whose tension turns negative goes slack; a slack cable
//! whose geometric length exceeds its unstretched length becomes taut). At the end the
//! equilibrium's stability is checked: the energy Hessian reduced to the motions the
//! inextensible cables allow must be positive definite, else [`StaticsError::Unstable`].
//!
//! Cables with weight (the `sag` effect) are Irvine elastic catenaries in the vertical
//! plane through the straight model's exit point B and the platform anchor A: they
//! enter the equations through their end force on the platform and its stiffness
//! (see `docs/simulator.md` for the limits of this model).
//!
//! One file per solver: `mixed` (Newton on pose and tensions), `primal` (Newton on the
//! energy of elastic straight cables), `rigid` (rigid over-constrained robots),
//! `distribution` ([`tension_distribution`]), `igsm` ([`inverse_geometrico_static`]),
//! `stability`; all share one step-limit and one damping helper.

mod distribution;
mod igsm;
mod mixed;
mod primal;
mod rigid;
mod stability;

use crate::error::StaticsError;
use crate::kinematics::{GRAVITY, RotationDerivatives};
pub use distribution::tension_distribution;
pub use igsm::{IgsmSolution, inverse_geometrico_static};
use nalgebra::{Vector3, Vector6};
pub use sheave_effects::CableLaw;
use sheave_model::{PoseVector, Robot};

/// The simulated machine: the true geometry (a [`Robot`], possibly perturbed by the
/// scenario's effects), the true mass properties (platform plus payload), and the
/// cable laws and weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    /// True geometry and sensors.
    pub robot: Robot,
    /// Mass carried (kg): platform plus payload.
    pub mass: f64,
    /// Centre of gravity of that mass in the platform frame (m).
    pub center_of_gravity: Vector3<f64>,
    /// Strain law per cable.
    pub laws: Vec<CableLaw>,
    /// Weight per unstretched length per cable for sag (N/m); 0 is a straight cable.
    pub sag_weights: Vec<f64>,
    /// Target tension of the tension distribution of over-constrained robots (N);
    /// `None` is the middle of each cable's limits.
    pub tension_target: Option<f64>,
}

impl Machine {
    /// The robot as the simple model sees it: inextensible, massless, straight cables.
    pub fn rigid(robot: &Robot) -> Machine {
        Machine {
            robot: robot.clone(),
            mass: robot.platform().mass,
            center_of_gravity: robot.platform().center_of_gravity,
            laws: vec![CableLaw::RIGID; robot.cable_count()],
            sag_weights: vec![0.0; robot.cable_count()],
            tension_target: None,
        }
    }

    /// The robot with the linear elastic cables of its description (EA from the file).
    pub fn elastic(robot: &Robot) -> Machine {
        let mut m = Machine::rigid(robot);
        m.laws = robot
            .cables()
            .iter()
            .map(|c| CableLaw::linear(c.stiffness))
            .collect();
        m
    }

    /// Number of cables.
    pub fn cable_count(&self) -> usize {
        self.robot.cable_count()
    }

    /// `true` when every cable is inextensible and weightless.
    pub fn is_rigid(&self) -> bool {
        self.laws.iter().all(|l| l.is_rigid()) && self.sag_weights.iter().all(|&w| w == 0.0)
    }

    /// Weight of the carried mass (N).
    pub fn weight(&self) -> f64 {
        self.mass * GRAVITY
    }
}

/// A static equilibrium of the machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Pose at rest.
    pub pose: PoseVector,
    /// Cable tension at the frame end (N), 0 when slack.
    pub tensions: Vec<f64>,
    /// Geometric cable length D to A of the straight model at the pose (m).
    pub lengths: Vec<f64>,
    /// Whether each cable is taut.
    pub taut: Vec<bool>,
    /// Force each cable exerts on the platform at its anchor A (N, world frame).
    pub platform_forces: Vec<Vector3<f64>>,
    /// Catenary end forces `(H, V)` for sagging cables (N), zero for straight ones.
    pub end_forces: Vec<(f64, f64)>,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Tolerances and limits of the statics solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticsOptions {
    /// Largest number of Newton iterations.
    pub max_iterations: usize,
    /// Force tolerance relative to the carried weight (-): assumed 1e-9, far below any
    /// load cell's resolution.
    pub force_tolerance: f64,
    /// Cable-length tolerance (m): assumed 1e-10 m, far below encoder resolution.
    pub length_tolerance: f64,
    /// Largest translation per Newton step (m), assumed 0.05 m.
    pub max_translation_step: f64,
    /// Largest rotation per Newton step (rad), assumed 0.1 rad.
    pub max_rotation_step: f64,
}

impl Default for StaticsOptions {
    fn default() -> Self {
        StaticsOptions {
            max_iterations: 100,
            force_tolerance: 1e-9,
            length_tolerance: 1e-10,
            max_translation_step: 0.05,
            max_rotation_step: 0.1,
        }
    }
}

/// Net wrench on the platform (force, then moment about P; N and N m, world frame):
/// gravity plus the cable forces of `eq`. Zero at an equilibrium.
pub fn net_wrench(m: &Machine, eq: &Equilibrium) -> Vector6<f64> {
    let rd = RotationDerivatives::new(&eq.pose);
    let g = Vector3::new(0.0, 0.0, -m.weight());
    let mut f = g;
    let mut mo = (rd.r * m.center_of_gravity).cross(&g);
    for (c, fc) in m.robot.cables().iter().zip(&eq.platform_forces) {
        let o = rd.r * c.platform_anchor;
        f += fc;
        mo += o.cross(fc);
    }
    Vector6::new(f.x, f.y, f.z, mo.x, mo.y, mo.z)
}

fn check_lengths(m: &Machine, l0: &[f64]) -> Result<(), StaticsError> {
    if l0.len() != m.cable_count() {
        return Err(StaticsError::Invalid(format!(
            "{} unstretched lengths given for a robot with {} cables",
            l0.len(),
            m.cable_count()
        )));
    }
    for (i, &l) in l0.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(StaticsError::Invalid(format!(
                "unstretched length of cable {} is {l} m, not a positive finite number",
                i + 1
            )));
        }
    }
    Ok(())
}

/// The step scale of a Newton step whose translation and rotation parts have the norms
/// `translation` (m) and `rotation` (rad): 1, or less so that neither exceeds the
/// options' step limits (assumed 0.05 m and 0.1 rad; `docs/simulator.md`).
fn step_limit(translation: f64, rotation: f64, opts: &StaticsOptions) -> f64 {
    let mut scale: f64 = 1.0;
    if translation > opts.max_translation_step {
        scale = scale.min(opts.max_translation_step / translation);
    }
    if rotation > opts.max_rotation_step {
        scale = scale.min(opts.max_rotation_step / rotation);
    }
    scale
}

/// The next Levenberg damping after a failed step: `start` the first time, tenfold
/// after; `None` once it would exceed `limit` (or is not a positive finite number,
/// so that a NaN or infinite scale ends a damping loop too).
fn raise(mu: f64, start: f64, limit: f64) -> Option<f64> {
    let mu = if mu == 0.0 { start } else { mu * 10.0 };
    (mu > 0.0 && mu <= limit && mu.is_finite()).then_some(mu)
}

/// Largest cable strain an equilibrium may need (-). Assumed: 5 %, beyond the
/// breaking strain of steel (~2 %) and of UHMWPE fibre ropes (~3.5 %).
pub const MAX_STRAIN: f64 = 0.05;

/// Solves the forward statics: the stable pose at rest for unstretched lengths `l0`,
/// starting from `guess` (and, for a warm start, the previous equilibrium `warm`).
///
/// Fails with a [`StaticsError`] when Newton's method finds no equilibrium, when the
/// equilibrium is unstable, when the cable geometry breaks down on the way, or when
/// the equilibrium would need a strain above [`MAX_STRAIN`].
pub fn forward_statics(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    warm: Option<&Equilibrium>,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    let eq = forward_statics_unchecked(m, l0, guess, warm, opts)?;
    for (i, c) in m.robot.cables().iter().enumerate() {
        let strain = m.laws[i].strain(eq.tensions[i]);
        if strain > MAX_STRAIN {
            return Err(StaticsError::Overstretched {
                cable: c.index,
                strain_percent: 100.0 * strain,
                tension: eq.tensions[i],
            });
        }
    }
    Ok(eq)
}

/// Checks the inputs and dispatches to the solver for the machine's cables.
fn forward_statics_unchecked(
    m: &Machine,
    l0: &[f64],
    guess: &PoseVector,
    warm: Option<&Equilibrium>,
    opts: &StaticsOptions,
) -> Result<Equilibrium, StaticsError> {
    check_lengths(m, l0)?;
    if !guess.iter().all(|v| v.is_finite()) {
        return Err(StaticsError::Invalid(
            "the starting pose is not finite".into(),
        ));
    }
    let n = m.cable_count();
    if m.is_rigid() && n > 6 {
        return rigid::solve(m, l0, guess, opts);
    }
    if m.sag_weights.iter().all(|&w| w == 0.0) && m.laws.iter().all(|l| !l.is_rigid()) {
        return primal::solve(m, l0, guess, opts);
    }
    mixed::solve(m, l0, guess, warm, opts)
}

#[cfg(test)]
mod tests;
