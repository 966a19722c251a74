//! Forward kinematics (FK) of a redundantly constrained robot from its `m > 6` cable
//! lengths.
//!
//! # Least squares
//! Given lengths `l_hat` (m), the FK pose minimises
//! `f(x) = 1/2 sum_i w_i (l_i(x) - l_hat_i)^2`
//! with `l_i` the *pulley* model (`docs/kinematics.md`: wrap on the swivel pulley plus the
//! straight segment, the DCLM paper's ref. \[11\]) or the *standard* model (the DCLM
//! paper's Eq. 1: a straight line from the frame anchor, here the pulley entry point
//! D, to the platform anchor). It is solved by the project's estimator (Gauss-Newton,
//! analytic Jacobians, allocation-free; [`sheave_estimate::Estimator::solve_in`]), warm
//! started from the previous pose; a cold start ([`ForwardKinematics::solve_cold`])
//! begins at the centre of the intersected bounding boxes and uses
//! Levenberg-Marquardt.
//!
//! # Pretensioned springs (the DCLM paper's ref. \[15\])
//! Replace every cable by a pretensioned linear spring of stiffness `k_i` whose
//! length at zero extra force is `l_hat_i`: its potential energy is
//! `U(x) = sum_i k_i/2 (l_i(x) - l_hat_i)^2`, which is `f` with `w_i = k_i`. With equal
//! stiffnesses the spring pose and the unweighted least-squares pose are the *same
//! problem* (identical minimiser). What the spring view adds:
//! - `U` is continuous and grows without bound as the platform leaves the frame
//!   (`l_i(x) -> infinity`), so a minimiser exists for *every* set of lengths, even one
//!   that no pose realises (calibration errors, laser errors: the set points of the
//!   DCLM paper's "first approach" that never reached a stationary state).
//! - Hence `IK(FK(l_hat))` is always a *consistent* set of lengths (one a rigid
//!   platform with inextensible cables can take), which is what the DCLM controller
//!   compares with `l_d`.
//! - A physical choice of weights: `k_i = EA_i / l_hat_i` (a cable of stiffness EA and
//!   length l), see [`spring_stiffness`]; it trusts short (stiff) cables more.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sheave_estimate::channel::CableLength;
use sheave_estimate::error_model::Constant;
use sheave_estimate::{
    AnySolver, Channel, ChannelSet, ChannelSpec, Estimator, EvalContext, EvalError, GaussNewton,
    LevenbergMarquardt, Status, Termination, Workspace,
};
use sheave_model::{Error, PointAnchor, Pose, PoseFrame, PoseVector, Robot, Signal};

/// Which cable-length model the FK and the IK use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthModel {
    /// Straight line from D to the platform anchor (the DCLM paper's Eq. 1).
    Standard,
    /// Swivel pulley: wrap plus straight segment (the paper's ref. \[11\]; `docs/kinematics.md`).
    Pulley,
}

impl LengthModel {
    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            LengthModel::Standard => "standard",
            LengthModel::Pulley => "pulley",
        }
    }
}

/// Standard-model length channel: `|a - d|`, the straight line from the frame anchor
/// (the pulley's entry point D) to the platform anchor `a = p + R a'`, measured by the
/// winch encoder (column `l_<cable>`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StraightLineLength {
    /// Cable index (1-based).
    pub cable: usize,
}

#[typetag::serde(name = "straight_line_length")]
impl Channel for StraightLineLength {
    fn label(&self) -> String {
        format!("l_std_{}", self.cable)
    }
    fn measurement_column(&self) -> String {
        Signal::Length(self.cable).column()
    }
    fn check(&self, robot: &Robot) -> Result<(), Error> {
        sheave_estimate::channel::check_cable(robot, self.cable, "straight_line_length")
    }
    fn predict(&self, ctx: &mut EvalContext<'_>) -> Result<(f64, [f64; 6]), EvalError> {
        // The standard model: the straight line from D, i.e. the point-anchor model.
        let c = &ctx.robot().cables()[self.cable - 1];
        let (a, off) = ctx.frame().point(&c.platform_anchor);
        let st = PointAnchor {
            position: c.anchor.entry_point(),
        }
        .evaluate(&a, c.index)?;
        Ok((st.length, ctx.row(&st.length_gradient, &off)))
    }
}

/// Cable lengths of `robot` at pose `x` in `model` (the IK).
pub fn model_lengths(
    robot: &Robot,
    model: LengthModel,
    x: &PoseVector,
    out: &mut [f64],
) -> Result<(), Error> {
    let frame = PoseFrame::new(x);
    for (k, c) in robot.cables().iter().enumerate() {
        let (a, _) = frame.point(&c.platform_anchor);
        out[k] = match model {
            LengthModel::Standard => (a - c.anchor.entry_point()).norm(),
            LengthModel::Pulley => {
                c.anchor
                    .evaluate(&a, c.index)
                    .map_err(|e| {
                        Error::other(
                            format!("IK at pose {:?}", x.as_slice()),
                            e.to_string(),
                            "keep the pose inside the frame, away from the pulleys",
                        )
                    })?
                    .length
            }
        };
    }
    Ok(())
}

/// Spring stiffnesses `k_i = EA_i / l_i` (N/m) of the robot file's cables at lengths
/// `lengths` (the physical weights of the spring formulation).
pub fn spring_stiffness(robot: &Robot, lengths: &[f64]) -> Result<Vec<f64>, Error> {
    robot
        .cables()
        .iter()
        .zip(lengths)
        .map(|(c, &l)| {
            if c.stiffness.is_finite() && c.stiffness > 0.0 && l > 0.0 {
                Ok(c.stiffness / l)
            } else {
                Err(Error::other(
                    format!("spring stiffness of cable {}", c.index),
                    format!("EA = {} N, length {} m", c.stiffness, l),
                    "give the cable a positive `stiffness` (EA, N) in the robot file and a positive length",
                ))
            }
        })
        .collect()
}

/// One FK result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkSolution {
    /// The pose (m, rad).
    pub pose: PoseVector,
    /// Root-mean-square length residual `l(x) - l_hat` at the pose (m).
    pub residual_rms: f64,
    /// Solver iterations.
    pub iterations: u32,
    /// Why the solver stopped.
    pub status: Status,
}

/// Centre of the intersected bounding boxes: cable `i` of length `l_i` keeps the
/// platform anchor within `l_i` of its frame anchor D (the wrap only lengthens the
/// path), so the platform reference point lies in the box `D_i +- (l_i + |a'_i|)`
/// whatever the orientation. Returns the centre of the intersection of these boxes.
pub fn bounding_box_center(robot: &Robot, lengths: &[f64]) -> Result<Vector3<f64>, Error> {
    let mut lo = Vector3::repeat(f64::NEG_INFINITY);
    let mut hi = Vector3::repeat(f64::INFINITY);
    for (c, &l) in robot.cables().iter().zip(lengths) {
        let d = c.anchor.entry_point();
        let reach = l + c.platform_anchor.norm();
        lo = lo.sup(&(d - Vector3::repeat(reach)));
        hi = hi.inf(&(d + Vector3::repeat(reach)));
    }
    if (0..3).any(|k| lo[k] > hi[k]) {
        return Err(Error::other(
            "FK cold start (bounding boxes)",
            format!(
                "the cables' boxes do not intersect (lower corner {:?}, upper {:?} m)",
                lo.as_slice(),
                hi.as_slice()
            ),
            "check that the lengths are in m and belong to this robot",
        ));
    }
    Ok((lo + hi) / 2.0)
}

/// Forward kinematics of one robot in one length model, with its buffers (build once,
/// solve every cycle; solves do not allocate).
#[derive(Debug)]
pub struct ForwardKinematics {
    robot: Robot,
    model: LengthModel,
    warm: Estimator,
    cold: Estimator,
    ws: Workspace,
    weights: Vec<f64>,
    predicted: Vec<f64>,
}

/// The FK's stopping rule: steps below 1e-9 m and 1e-9 rad (*assumed*: far below the
/// laser's repeatability, a few iterations more than the paper's 1e-6 cost nothing
/// here), no gradient or residual-tolerance test (the lengths of a redundant robot
/// are inconsistent, so the residuals never vanish), at most 50 iterations.
pub fn fk_termination() -> Termination {
    Termination {
        max_iterations: 50,
        step_position: Some(1e-9),
        step_orientation: Some(1e-9),
        gradient_position: None,
        gradient_orientation: None,
        residual_tolerance: false,
    }
}

impl ForwardKinematics {
    /// FK of `robot` in `model` with equal weights (the unweighted least squares, the
    /// same as equal pretensioned springs).
    pub fn new(robot: &Robot, model: LengthModel) -> Result<ForwardKinematics, Error> {
        let n = robot.cable_count();
        if n < 6 {
            return Err(Error::other(
                format!("FK of robot `{}`", robot.name()),
                format!("{n} cables cannot fix the 6 pose coordinates"),
                "use a robot with at least 6 cables, or estimate with more channels (sheave estimate)",
            ));
        }
        let specs = |_: ()| -> Vec<ChannelSpec> {
            (1..=n)
                .map(|i| match model {
                    LengthModel::Standard => {
                        ChannelSpec::new(StraightLineLength { cable: i }, Constant { std: 1.0 })
                    }
                    LengthModel::Pulley => {
                        ChannelSpec::new(CableLength { cable: i }, Constant { std: 1.0 })
                    }
                })
                .collect()
        };
        let set = |s| {
            ChannelSet::new(s, robot).map_err(|e| {
                e.inside(format_args!("FK channels of robot `{}`", robot.name()))
                    .with_hint(
                        "give every cable a winch encoder ([cable.encoder]) in the robot file",
                    )
            })
        };
        let t = fk_termination();
        let warm = Estimator::with_solver(
            robot.clone(),
            set(specs(()))?,
            AnySolver::GaussNewton(GaussNewton {
                termination: t,
                covariance: false,
            }),
        );
        let cold = Estimator::with_solver(
            robot.clone(),
            set(specs(()))?,
            AnySolver::LevenbergMarquardt(LevenbergMarquardt {
                termination: Termination {
                    max_iterations: 200,
                    ..t
                },
                ..LevenbergMarquardt::default()
            }),
        );
        let ws = warm.workspace();
        Ok(ForwardKinematics {
            robot: robot.clone(),
            model,
            warm,
            cold,
            ws,
            weights: vec![1.0; n],
            predicted: vec![0.0; n],
        })
    }

    /// The length model.
    pub fn model(&self) -> LengthModel {
        self.model
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Sets the weights `w_i` (the spring stiffnesses `k_i`; positive and finite).
    pub fn set_weights(&mut self, w: &[f64]) -> Result<(), Error> {
        if w.len() != self.weights.len() {
            return Err(Error::other(
                "FK weights",
                format!("{} weights for {} cables", w.len(), self.weights.len()),
                "give one weight per cable",
            ));
        }
        if let Some(k) = w.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(Error::other(
                format!("FK weight of cable {}", k + 1),
                format!("{} is not positive and finite", w[k]),
                "give positive weights (spring stiffnesses in N/m)",
            ));
        }
        self.weights.copy_from_slice(w);
        Ok(())
    }

    fn load(&mut self, lengths: &[f64]) -> Result<(), Error> {
        let n = self.weights.len();
        if lengths.len() != n {
            return Err(Error::other(
                "FK input",
                format!("{} lengths for {n} cables", lengths.len()),
                "give one length per cable, in index order",
            ));
        }
        if let Some(k) = lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::other(
                format!("FK input, cable {}", k + 1),
                format!("length {} is not a positive finite length", lengths[k]),
                "give lengths in m",
            ));
        }
        for k in 0..n {
            self.ws.set(k, lengths[k], self.weights[k], 0.0);
        }
        Ok(())
    }

    fn finish(
        &mut self,
        lengths: &[f64],
        r: sheave_estimate::SolveReport,
        from: &str,
    ) -> Result<FkSolution, Error> {
        if !r.status.converged() {
            return Err(Error::other(
                format!("FK ({} model) from {from}", self.model.name()),
                format!(
                    "the solver stopped with `{}` after {} iterations",
                    r.status.name(),
                    r.iterations
                ),
                "start closer (warm start from the previous pose) or check that the lengths belong to this robot",
            ));
        }
        model_lengths(&self.robot, self.model, &r.pose, &mut self.predicted)?;
        let n = lengths.len() as f64;
        let rms = (self
            .predicted
            .iter()
            .zip(lengths)
            .map(|(p, l)| (p - l).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        Ok(FkSolution {
            pose: r.pose,
            residual_rms: rms,
            iterations: r.iterations,
            status: r.status,
        })
    }

    /// Warm-started FK: Gauss-Newton from `x0` (the previous pose). Allocation-free.
    pub fn solve(&mut self, lengths: &[f64], x0: &PoseVector) -> Result<FkSolution, Error> {
        self.load(lengths)?;
        let r = self.warm.solve_in(&mut self.ws, x0);
        self.finish(lengths, r, "the previous pose")
    }

    /// Cold-started FK: Levenberg-Marquardt from the centre of the intersected
    /// bounding boxes ([`bounding_box_center`]) at the robot's home orientation.
    pub fn solve_cold(&mut self, lengths: &[f64]) -> Result<FkSolution, Error> {
        self.load(lengths)?;
        let c = bounding_box_center(&self.robot, lengths)?;
        let h = self.robot.home().to_vector();
        let x0 = PoseVector::new(c[0], c[1], c[2], h[3], h[4], h[5]);
        let r = self.cold.solve_in(&mut self.ws, &x0);
        self.finish(lengths, r, "the bounding-box centre")
    }

    /// IK in this FK's model: the lengths at pose `x`.
    pub fn lengths(&self, x: &PoseVector, out: &mut [f64]) -> Result<(), Error> {
        model_lengths(&self.robot, self.model, x, out)
    }

    /// Potential energy `sum_i w_i/2 (l_i(x) - l_hat_i)^2` of the springs at pose `x`
    /// (J when the weights are stiffnesses in N/m).
    pub fn energy(&self, x: &PoseVector, lengths: &[f64]) -> Result<f64, Error> {
        let mut l = vec![0.0; lengths.len()];
        model_lengths(&self.robot, self.model, x, &mut l)?;
        Ok(l.iter()
            .zip(lengths)
            .zip(&self.weights)
            .map(|((a, b), w)| 0.5 * w * (a - b).powi(2))
            .sum())
    }
}

/// Pose vector to [`Pose`] (convenience for error figures).
pub fn pose(x: &PoseVector) -> Pose {
    Pose::from_vector(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn robot() -> Robot {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/ipanema3.toml"
        ))
        .unwrap()
    }

    fn lengths(r: &Robot, m: LengthModel, x: &PoseVector) -> Vec<f64> {
        let mut l = vec![0.0; r.cable_count()];
        model_lengths(r, m, x, &mut l).unwrap();
        l
    }

    #[test]
    fn cold_start_recovers_poses_far_from_home_in_both_models() {
        let r = robot();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for model in [LengthModel::Pulley, LengthModel::Standard] {
            let mut fk = ForwardKinematics::new(&r, model).unwrap();
            for _ in 0..20 {
                let x = PoseVector::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-0.5..1.0),
                    rng.random_range(-0.15..0.15),
                    rng.random_range(-0.15..0.15),
                    rng.random_range(-0.3..0.3),
                );
                let l = lengths(&r, model, &x);
                let s = fk.solve_cold(&l).unwrap();
                let e = (s.pose - x).norm();
                assert!(e < 1e-7, "{model:?}: {e} at {x:?}");
                assert!(s.residual_rms < 1e-9);
            }
        }
    }

    #[test]
    fn bounding_box_centre_is_a_usable_start_and_errors_are_located() {
        let r = robot();
        let x = PoseVector::new(1.5, -1.0, 0.5, 0.0, 0.0, 0.2);
        let l = lengths(&r, LengthModel::Pulley, &x);
        let c = bounding_box_center(&r, &l).unwrap();
        // The box contains the truth.
        assert!((c - Vector3::new(1.5, -1.0, 0.5)).norm() < 6.0, "{c}");
        let mut fk = ForwardKinematics::new(&r, LengthModel::Pulley).unwrap();
        let mut bad = l.clone();
        bad[2] = -1.0;
        let e = fk.solve(&bad, &PoseVector::zeros()).unwrap_err();
        assert!(e.location.to_string().contains("cable 3"), "{e}");
        assert!(fk.solve(&l[..5], &PoseVector::zeros()).is_err());
        // Lengths of millimetres: the boxes do not intersect.
        assert!(bounding_box_center(&r, &[1e-3; 8]).is_err());
    }

    #[test]
    fn models_differ_and_a_mismatched_model_gives_a_biased_pose() {
        let r = robot();
        let x = PoseVector::new(0.5, 0.5, 0.0, 0.0, 0.0, 0.0);
        let lp = lengths(&r, LengthModel::Pulley, &x);
        let ls = lengths(&r, LengthModel::Standard, &x);
        // The pulley wraps: its lengths exceed the straight lines.
        let diff: Vec<f64> = lp.iter().zip(&ls).map(|(p, s)| p - s).collect();
        // The wrap on the 57 mm pulleys adds 4-7 cm here.
        assert!(diff.iter().all(|d| *d > 0.01 && *d < 0.1), "{diff:?}");
        let mut fk = ForwardKinematics::new(&r, LengthModel::Standard).unwrap();
        let s = fk.solve(&lp, &x).unwrap();
        assert!((s.pose - x).norm() > 1e-3);
    }

    #[test]
    fn springs_with_equal_stiffness_are_the_least_squares_and_give_consistent_lengths() {
        let r = robot();
        let x = PoseVector::new(-0.7, 0.4, 0.1, 0.01, -0.02, 0.03);
        let mut l = lengths(&r, LengthModel::Pulley, &x);
        // Inconsistent lengths: 3 mm errors no pose realises.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for v in l.iter_mut() {
            *v += rng.random_range(-3e-3..3e-3);
        }
        let mut ls = ForwardKinematics::new(&r, LengthModel::Pulley).unwrap();
        let a = ls.solve(&l, &x).unwrap();
        assert!(a.residual_rms > 5e-4, "the lengths are inconsistent");
        // Equal springs of any stiffness: the same minimiser.
        let mut sp = ForwardKinematics::new(&r, LengthModel::Pulley).unwrap();
        sp.set_weights(&[5e4; 8]).unwrap();
        let b = sp.solve(&l, &x).unwrap();
        assert!((a.pose - b.pose).norm() < 1e-9);
        // It is a minimum of the spring energy: every nearby pose stores more.
        let u0 = sp.energy(&b.pose, &l).unwrap();
        for k in 0..6 {
            for s in [-1e-4, 1e-4] {
                let mut y = b.pose;
                y[k] += s;
                assert!(sp.energy(&y, &l).unwrap() > u0);
            }
        }
        // IK of the result is consistent: FK of it has zero residual and returns it.
        let lc = lengths(&r, LengthModel::Pulley, &b.pose);
        let c = sp.solve(&lc, &x).unwrap();
        assert!(c.residual_rms < 1e-9 && (c.pose - b.pose).norm() < 1e-8);
        // Physical stiffnesses EA/l weight the cables differently: another minimiser.
        let k = spring_stiffness(&r, &l).unwrap();
        let spread =
            k.iter().cloned().fold(0.0, f64::max) / k.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread > 1.05, "{spread}");
        sp.set_weights(&k).unwrap();
        let d = sp.solve(&l, &x).unwrap();
        assert!((d.pose - b.pose).norm() > 1e-7);
        assert!(sp.set_weights(&[0.0; 8]).is_err());
    }
}
