//! The physical sanity of a robot at one pose (`docs/robots.md`, "What `sheave check`
//! reports"): the tensions holding the platform's weight (or, for an under-actuated
//! robot, the static equilibrium of its actuated coordinates), the stiffness's weakest
//! direction and the pairs of cables that come close, with a typed warning for each
//! problem found.
//!
//! ```
//! use sheave_model::Robot;
//! use sheave_sim::pose_statics::PoseStatics;
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ipanema3.toml");
//! let robot = Robot::load(path).unwrap();
//! // No fallback tensions are needed where a feasible distribution exists.
//! let s = PoseStatics::at(&robot, robot.home(), |_| Ok(vec![0.0; 8])).unwrap();
//! assert!(s.tensions.is_some());
//! assert!(s.stiffness.unwrap().smallest > 0.0);
//! assert!(s.warnings.is_empty());
//! ```

use crate::error::StaticsError;
use crate::kinematics::{RotationDerivatives, eval_cable, gravity_terms};
use crate::statics::{Machine, inverse_geometrico_static, tension_distribution};
use nalgebra::{Matrix6, SymmetricEigen};
use sheave_model::{
    CABLE_CLEARANCE, CablePair, Coordinate, GeometryError, Pose, PoseVector, Robot, RobotClass,
};

/// Below this fraction of the largest eigenvalue, the stiffness counts as near zero
/// in the weakest direction. Assumed: the shipped robots' ratios are 2.7e-4 (IRMA4U's
/// gravity-held pitch) to 0.17, and a platform whose anchors are 10 um apart has 3.5e-8
/// in yaw. The eigenvalues mix N/m and N m/rad, so the ratio is a screen, not a law.
pub const STIFFNESS_RATIO: f64 = 1e-6;

/// The stiffness matrix's extreme eigenvalues (pose coordinates, m and rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stiffness {
    /// The smallest eigenvalue (N/m or N m/rad, see [`Stiffness::unit`]).
    pub smallest: f64,
    /// The largest eigenvalue.
    pub largest: f64,
    /// The coordinate with the largest share of the smallest eigenvalue's eigenvector.
    pub weakest: Coordinate,
}

impl Stiffness {
    /// Stiffness `K = d2U/dzeta2` of the platform of `robot` at `x` with tensions `tau`
    /// (N, one per cable): gravity's Hessian, each cable's geometric term
    /// `tau_i d2l_i/dzeta2` and its elastic term `(EA_i / l_i) dl_i/dzeta dl_i/dzeta^T`
    /// (`docs/kinematics.md`, "Stiffness"). `None` when a cable's geometry fails at `x`
    /// or the matrix is not finite.
    pub fn at(robot: &Robot, x: &PoseVector, tau: &[f64]) -> Option<Stiffness> {
        let rd = RotationDerivatives::new(x);
        let (_, _, gh) = gravity_terms(
            &rd,
            robot.platform().mass,
            &robot.platform().center_of_gravity,
        );
        let mut k: Matrix6<f64> = gh;
        for (c, t) in robot.cables().iter().zip(tau) {
            let e = eval_cable(c, &rd).ok()?;
            k += e.hessian * *t
                + e.gradient * e.gradient.transpose() * (c.stiffness / e.state.length);
        }
        let k = (k + k.transpose()) * 0.5;
        if !k.iter().all(|v| v.is_finite()) {
            return None;
        }
        // Bounded like every decomposition of the statics (`bounded.rs`).
        let eig = SymmetricEigen::try_new(
            k,
            f64::EPSILON,
            crate::bounded::MAX_DECOMPOSITION_ITERATIONS,
        )?;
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
            weakest: Coordinate::ALL[weakest],
        })
    }

    /// Unit of an eigenvalue whose eigenvector is dominated by [`Stiffness::weakest`].
    pub fn unit(&self) -> &'static str {
        if self.weakest.index() < 3 {
            "N/m"
        } else {
            "N m/rad"
        }
    }
}

/// One problem found at the pose; its `Display` is one sentence.
#[derive(Clone, Debug, PartialEq)]
pub enum StaticsWarning {
    /// Under-actuated robot: no static equilibrium for the actuated coordinates.
    NoEquilibrium(StaticsError),
    /// No tension distribution within the cable limits holds the platform's weight.
    CannotHold(StaticsError),
    /// The equilibrium's tension of a cable is outside its limits.
    TensionOutsideLimits {
        /// Cable index (1-based).
        cable: usize,
        /// The tension needed (N).
        tension: f64,
        /// The cable's lower limit (N).
        min: f64,
        /// The cable's upper limit (N).
        max: f64,
    },
    /// The smallest stiffness eigenvalue is at most [`STIFFNESS_RATIO`] of the largest.
    Weak(Stiffness),
    /// The stiffness matrix is not finite.
    StiffnessNotFinite,
    /// Two cables interfere ([`CablePair::interferes`] with [`CABLE_CLEARANCE`]).
    Interference(CablePair),
}

impl std::fmt::Display for StaticsWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StaticsWarning::NoEquilibrium(e) => write!(
                f,
                "no static equilibrium for the actuated coordinates of this pose: {e}"
            ),
            StaticsWarning::CannotHold(e) => write!(
                f,
                "the cables cannot hold the platform's weight at this pose: {e}"
            ),
            StaticsWarning::TensionOutsideLimits {
                cable,
                tension,
                min,
                max,
            } => write!(
                f,
                "cable {cable} needs {tension:.3} N to hold the platform, outside its limits {min}..{max} N"
            ),
            StaticsWarning::Weak(s) => {
                let what = if s.smallest < -STIFFNESS_RATIO * s.largest.abs() {
                    "negative"
                } else {
                    "near zero"
                };
                write!(
                    f,
                    "the stiffness is {what} in the direction of {} (smallest eigenvalue {:.3e} {}, {:.1e} of the largest): the platform is barely held or unstable there, the robot is (nearly) singular at this pose; spread the platform anchors or change the pose",
                    s.weakest.name(),
                    s.smallest,
                    s.unit(),
                    s.smallest / s.largest.abs()
                )
            }
            StaticsWarning::StiffnessNotFinite => {
                write!(f, "the stiffness matrix is not finite at this pose")
            }
            StaticsWarning::Interference(p) => {
                let how = if p.shared_end {
                    "run along one line from their shared anchor".to_string()
                } else if p.distance < 1e-6 {
                    "intersect".to_string()
                } else {
                    format!(
                        "come within {} m of each other (clearance {CABLE_CLEARANCE} m)",
                        format_distance(p.distance)
                    )
                };
                write!(
                    f,
                    "cables {} and {} {how} at this pose: they interfere",
                    p.first, p.second
                )
            }
        }
    }
}

/// A distance (m) for people: four decimals, or two significant digits below 0.1 mm.
///
/// ```
/// use sheave_sim::pose_statics::format_distance;
/// assert_eq!(format_distance(0.24871), "0.2487");
/// assert_eq!(format_distance(3.2e-6), "3.2e-6");
/// ```
pub fn format_distance(d: f64) -> String {
    if d >= 1e-4 || d == 0.0 {
        format!("{d:.4}")
    } else {
        format!("{d:.1e}")
    }
}

/// The statics of a robot at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseStatics {
    /// Under-actuated robots: the equilibrium pose for the actuated coordinates.
    pub equilibrium: Option<PoseVector>,
    /// Tensions holding the platform's weight (N, one per cable), when found.
    pub tensions: Option<Vec<f64>>,
    /// The stiffness's extreme eigenvalues at the equilibrium (or the pose).
    pub stiffness: Option<Stiffness>,
    /// Every pair of cables at the equilibrium (or the pose), closest first.
    pub pairs: Vec<CablePair>,
    /// Problems found, in the order tensions, stiffness, interference.
    pub warnings: Vec<StaticsWarning>,
}

impl PoseStatics {
    /// Evaluates the statics of `robot` at `pose`.
    ///
    /// A fully or over-constrained robot gets the tension distribution of the elastic
    /// machine ([`tension_distribution`]); an under-actuated one the static equilibrium
    /// of its actuated coordinates on the rigid machine ([`inverse_geometrico_static`]),
    /// and the stiffness and cable pairs are then evaluated at that equilibrium.
    /// Without feasible tensions, the stiffness uses `fallback(x)`'s tensions, an
    /// estimate (the CLI passes `sheave_estimate::effect_model::static_tensions`, the
    /// least-squares tensions clamped at zero; `docs/robots.md` says so).
    ///
    /// Errors: the cable geometry (or the fallback) fails at the pose.
    pub fn at<F>(robot: &Robot, pose: &Pose, fallback: F) -> Result<PoseStatics, GeometryError>
    where
        F: FnOnce(&PoseVector) -> Result<Vec<f64>, GeometryError>,
    {
        let mut warnings = Vec::new();
        let x = pose.to_vector();
        let mut equilibrium = None;
        let tensions = if robot.class() == RobotClass::UnderActuated {
            match inverse_geometrico_static(&Machine::rigid(robot), &x, robot.actuated()) {
                Ok(solution) => {
                    equilibrium = Some(solution.pose);
                    Some(solution.tensions)
                }
                Err(e) => {
                    warnings.push(StaticsWarning::NoEquilibrium(e));
                    None
                }
            }
        } else {
            match tension_distribution(&Machine::elastic(robot), &x, None) {
                Ok(tau) => Some(tau),
                Err(e) => {
                    warnings.push(StaticsWarning::CannotHold(e));
                    None
                }
            }
        };
        if let Some(tau) = &tensions {
            for (c, t) in robot.cables().iter().zip(tau) {
                if *t < c.tension_min - 1e-9 || *t > c.tension_max + 1e-9 {
                    warnings.push(StaticsWarning::TensionOutsideLimits {
                        cable: c.index,
                        tension: *t,
                        min: c.tension_min,
                        max: c.tension_max,
                    });
                }
            }
        }
        let at = equilibrium.unwrap_or(x);
        let tau_k = match &tensions {
            Some(t) => t.clone(),
            None => fallback(&at)?,
        };
        let stiffness = Stiffness::at(robot, &at, &tau_k);
        match &stiffness {
            Some(s) if s.smallest <= STIFFNESS_RATIO * s.largest.abs() => {
                warnings.push(StaticsWarning::Weak(*s));
            }
            Some(_) => {}
            None => warnings.push(StaticsWarning::StiffnessNotFinite),
        }
        let pairs = robot.cable_pairs(&Pose::from_vector(&at))?;
        for p in &pairs {
            if p.interferes(CABLE_CLEARANCE) {
                warnings.push(StaticsWarning::Interference(*p));
            }
        }
        Ok(PoseStatics {
            equilibrium,
            tensions,
            stiffness,
            pairs,
            warnings,
        })
    }

    /// The closest pair of cables that do not share an end, if any.
    pub fn closest_pair(&self) -> Option<&CablePair> {
        self.pairs.iter().find(|p| !p.shared_end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(name: &str) -> Robot {
        Robot::load(format!(
            "{}/../../robots/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    }

    fn no_fallback(_: &PoseVector) -> Result<Vec<f64>, GeometryError> {
        panic!("the fallback is only for infeasible poses")
    }

    #[test]
    fn home_tensions_hold_the_weight_within_limits() {
        let r = robot("ipanema3");
        let s = PoseStatics::at(&r, r.home(), no_fallback).unwrap();
        let tau = s.tensions.as_ref().unwrap();
        assert_eq!(tau.len(), r.cable_count());
        for (c, t) in r.cables().iter().zip(tau) {
            assert!(*t >= c.tension_min - 1e-9 && *t <= c.tension_max + 1e-9);
        }
        let k = s.stiffness.unwrap();
        assert!(k.smallest > 0.0 && k.smallest <= k.largest);
        assert!(s.equilibrium.is_none());
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        assert!(!s.closest_pair().unwrap().shared_end);
    }

    #[test]
    fn under_actuated_robot_gets_an_equilibrium() {
        let r = robot("irma4u");
        assert_eq!(r.class(), RobotClass::UnderActuated);
        let s = PoseStatics::at(&r, r.home(), no_fallback).unwrap();
        let xe = s.equilibrium.unwrap();
        let x = r.home().to_vector();
        for c in r.actuated() {
            assert!((xe[c.index()] - x[c.index()]).abs() < 1e-9);
        }
        assert!(s.tensions.is_some());
    }

    #[test]
    fn infeasible_pose_warns_and_uses_the_fallback_tensions() {
        let r = robot("ipanema3");
        let mut used = false;
        let s = PoseStatics::at(&r, &Pose::new(5.0, 5.0, 5.0, 0.0, 0.0, 0.0), |_| {
            used = true;
            Ok(vec![100.0; 8])
        })
        .unwrap();
        assert!(used);
        assert!(s.tensions.is_none());
        assert!(s.stiffness.is_some());
        assert!(matches!(s.warnings[0], StaticsWarning::CannotHold(_)));
        assert!(
            s.warnings[0]
                .to_string()
                .starts_with("the cables cannot hold the platform's weight at this pose: ")
        );
    }

    #[test]
    fn stiffness_adds_the_elastic_term() {
        let r = robot("irma4u");
        let x = r.home().to_vector();
        let tau = vec![50.0; r.cable_count()];
        let k = Stiffness::at(&r, &x, &tau).unwrap();
        let path = format!("{}/../../robots/irma4u.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("stiffness = 1.0e5"));
        let text = text.replace("stiffness = 1.0e5", "stiffness = 1.0e6");
        let stiffer = Robot::from_toml_str(&text, "stiffer.toml").unwrap();
        let k10 = Stiffness::at(&stiffer, &x, &tau).unwrap();
        assert!(k10.largest > k.largest);
    }

    #[test]
    fn weak_stiffness_warning_names_the_direction_and_unit() {
        let s = Stiffness {
            smallest: -1.0,
            largest: 1e4,
            weakest: Coordinate::Yaw,
        };
        assert_eq!(s.unit(), "N m/rad");
        let w = StaticsWarning::Weak(s).to_string();
        assert!(w.starts_with("the stiffness is negative in the direction of yaw (smallest eigenvalue -1.000e0 N m/rad, -1.0e-4 of the largest)"), "{w}");
    }
}
