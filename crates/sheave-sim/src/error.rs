//! Errors of the simulator. [`StaticsError`] says *what* went wrong in the statics;
//! the simulator reports it as the one located error of sheave,
//! [`sheave_model::Error`] (what, where: file:line:column, trajectory sample, cable;
//! and how to fix it, on one line), with a hint chosen by [`statics_error`] or
//! [`homing_error`].

use sheave_model::{Error, GeometryError, Location};

/// Why a statics problem has no acceptable solution.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticsError {
    /// The cable geometry is undefined at a pose the solver reached.
    #[error("{0}")]
    Geometry(#[from] GeometryError),
    /// Newton's method did not reach an equilibrium.
    #[error(
        "no static equilibrium found after {iterations} iterations (force residual {force_residual:.3e} N, length residual {length_residual:.3e} m, {taut} taut cables): the commanded cable lengths leave the platform unsupported or outside the workspace"
    )]
    NoEquilibrium {
        /// Iterations spent.
        iterations: usize,
        /// Largest generalised-force residual (N or N m).
        force_residual: f64,
        /// Largest cable-length residual (m).
        length_residual: f64,
        /// Number of taut cables at the last iterate.
        taut: usize,
    },
    /// An equilibrium exists but is not stable (the reduced stiffness is not positive definite).
    #[error(
        "the equilibrium found is unstable (reduced stiffness not positive definite, smallest pivot {pivot:.3e}): the commanded cable lengths have no stable equilibrium near the starting pose"
    )]
    Unstable {
        /// Smallest diagonal pivot met in the failed factorisation.
        pivot: f64,
    },
    /// Equilibrium would need a cable to push.
    #[error(
        "cable {cable} would need a tension of {tension:.3} N (limits {min:.3}..{max:.3} N): the pose is outside the static workspace"
    )]
    OutsideWorkspace {
        /// Cable index (1-based).
        cable: usize,
        /// The tension it would need (N).
        tension: f64,
        /// Lower limit (N).
        min: f64,
        /// Upper limit (N).
        max: f64,
    },
    /// No tension distribution within the limits exists.
    #[error(
        "no tension distribution within the cable limits exists at this pose (best attempt violates cable {cable} by {violation:.3} N)"
    )]
    NoTensionDistribution {
        /// The cable that could not be kept within its limits.
        cable: usize,
        /// By how much (N).
        violation: f64,
    },
    /// Rigid cables of an over-constrained robot were given lengths no pose satisfies.
    #[error(
        "the commanded lengths of the inextensible cables are inconsistent (no pose fits them: largest misfit {misfit:.3e} m on cable {cable}); simulate a mismatched over-constrained robot with an `elasticity` effect"
    )]
    InconsistentRigidLengths {
        /// Largest length misfit (m).
        misfit: f64,
        /// Cable with that misfit.
        cable: usize,
    },
    /// The equilibrium needs a cable strain no rope survives.
    #[error(
        "cable {cable} would be stretched by {strain_percent:.2} % (tension {tension:.1} N) at equilibrium: the commanded length is far too short for the geometry"
    )]
    Overstretched {
        /// Cable index (1-based).
        cable: usize,
        /// Strain in percent.
        strain_percent: f64,
        /// Tension (N).
        tension: f64,
    },
    /// The elastic catenary of a sagging cable has no solution at the trial pose.
    #[error("cable {cable}: no elastic catenary fits the span: {message}")]
    Catenary {
        /// Cable index (1-based).
        cable: usize,
        /// What the catenary solver reported.
        message: String,
    },
    /// A bad value reached the solver.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// A matrix of the statics holds an infinite or NaN entry: some magnitude of the
    /// robot (mass, anchors, radii, home pose) is beyond double precision.
    #[error("{what} holds an infinite or NaN entry")]
    NonFinite {
        /// Which matrix.
        what: String,
    },
    /// A matrix decomposition did not converge within its iteration cap.
    #[error("{what}: the decomposition did not converge in {iterations} iterations")]
    NotConverged {
        /// Which matrix.
        what: String,
        /// The cap that was reached.
        iterations: usize,
    },
}

/// The hint for a geometry or magnitude failure: where the robot's numbers are
/// themselves implausible (a mass, radius or coordinate beyond any machine), moving
/// the poses cannot help, so the hint names the robot file.
const MAGNITUDE_HINT: &str = "check the robot file's magnitudes: mass in kg, anchors, pulley radii and home in m, all of a real machine's size (docs/robots.md)";

/// A statics failure at `location`, with the default hint for it.
pub fn statics_error(location: Location, e: &StaticsError) -> Error {
    Error::new(location, e.to_string(), statics_hint(e))
}

fn statics_hint(e: &StaticsError) -> &'static str {
    match e {
        StaticsError::Geometry(GeometryError::NonFinite { .. }) => MAGNITUDE_HINT,
        StaticsError::Geometry(_) => {
            "keep the commanded poses inside the frame, away from the pulleys"
        }
        StaticsError::NonFinite { .. } | StaticsError::NotConverged { .. } => MAGNITUDE_HINT,
        StaticsError::NoEquilibrium { .. } | StaticsError::Unstable { .. } => {
            "keep the commanded pose inside the static workspace (every tension above a few newtons) or shorten the trajectory step"
        }
        StaticsError::OutsideWorkspace { .. } => {
            "move the commanded pose towards the workspace centre, or reduce the commanded yaw"
        }
        StaticsError::NoTensionDistribution { .. } => {
            "move the pose inward or widen the robot's tension limits"
        }
        StaticsError::InconsistentRigidLengths { .. } => {
            "add an `elasticity` effect to the scenario (the robot file's EA values are plausible)"
        }
        StaticsError::Overstretched { .. } => {
            "command longer cables (check the homing and the transmission-ratio parameters)"
        }
        StaticsError::Catenary { .. } => {
            "shorten the commanded length of that cable or move the command inside the workspace"
        }
        StaticsError::Invalid(_) => "give finite values in SI units",
    }
}

/// A statics failure of the homing at the robot's `home` pose, at `location`: moving
/// a commanded pose cannot help there, so the hint names the robot file's `home` (or
/// its magnitudes, when they are beyond double precision).
pub fn homing_error(location: Location, e: &StaticsError) -> Error {
    let hint = match e {
        StaticsError::Geometry(GeometryError::NonFinite { .. })
        | StaticsError::NonFinite { .. }
        | StaticsError::NotConverged { .. } => statics_hint(e),
        StaticsError::Geometry(_)
        | StaticsError::NoEquilibrium { .. }
        | StaticsError::Unstable { .. }
        | StaticsError::OutsideWorkspace { .. }
        | StaticsError::NoTensionDistribution { .. } => {
            "the platform is homed at the robot file's `home`: choose a `home` inside the static workspace (every cable taut within its limits), or check the robot's mass and tension limits"
        }
        _ => statics_hint(e),
    };
    Error::new(location, e.to_string(), hint)
}
