//! The benchmark problems: a robot, its channels lowered to the static dispatch the
//! estimator uses, and random samples with their least-squares optimum.

use super::START_OFFSET;
use nalgebra::{Rotation3, Unit, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal, UnitSphere};
use sheave_estimate::channel::{Builtin, EvalContext, ResidualKind, parts_read};
use sheave_estimate::{AnySolver, ChannelSet, Estimator, GaussNewton, Termination, Workspace};
use sheave_model::{
    CableState, Error, Parts, PoseVector, Robot, rotation_rpy, rpy_from_rotation, wrap_angle,
};
use std::path::{Path, PathBuf};

/// The per-cable state an evaluation context caches.
pub type Cache = Option<(CableState, Vector3<f64>)>;

/// One fused channel lowered to the library's static dispatch, with its constant
/// expected error.
#[derive(Clone, Copy, Debug)]
pub struct Lowered {
    /// The built-in channel.
    pub builtin: Builtin,
    /// Linear or wrapped-angle residual.
    pub kind: ResidualKind,
    /// Expected error `e_i` (weight `1/e_i^2`, tolerance `e_i`).
    pub e: f64,
}

/// Half-widths of the box of random poses around home (m, m, m, rad, rad, rad).
#[derive(Clone, Copy, Debug)]
pub struct PoseBox(pub [f64; 6]);

/// One benchmark sample.
#[derive(Clone, Debug)]
pub struct Sample {
    /// True pose.
    pub truth: PoseVector,
    /// Warm start, `START_OFFSET` from the truth.
    pub start: PoseVector,
    /// Measurements in residual order.
    pub z: Vec<f64>,
    /// The least-squares optimum (tight Gauss-Newton from the start).
    pub optimum: PoseVector,
}

/// A robot, its channels and samples.
pub struct Problem {
    /// Short name (`irma4u`, `ipanema3`).
    pub name: &'static str,
    /// The robot.
    pub robot: Robot,
    /// Error-model file.
    pub model_path: PathBuf,
    /// Channels in residual order.
    pub channels: Vec<Lowered>,
    /// `sqrt(w_i) = 1/e_i`.
    pub sqrt_w: Vec<f64>,
    /// The cable-state parts the channels read ([`parts_read`]), as the estimator
    /// evaluates them.
    pub parts: Vec<Parts>,
    /// The samples.
    pub samples: Vec<Sample>,
}

/// Reads the robot and error-model files and lowers the channels.
pub fn load(name: &'static str, robot_path: &Path, model_path: &Path) -> Result<Problem, Error> {
    let robot = Robot::load(robot_path).map_err(|e| e.inside("bench"))?;
    let set = load_set(model_path, &robot)?;
    let mut channels = Vec::with_capacity(set.specs.len());
    for s in &set.specs {
        let label = s.channel.label();
        let at = || format!("bench: {}: channel `{label}`", model_path.display());
        let builtin = s.channel.builtin(&robot).ok_or_else(|| {
            Error::other(
                at(),
                "not a built-in channel: the benchmark times the built-in channels only",
                "use a shipped model file",
            )
        })?;
        let (w, e) = s.error.weight_and_tolerance(None).map_err(|err| {
            Error::other(
                at(),
                err.to_string(),
                "the benchmark uses constant error models (models/irma4u-constant.toml, models/ipanema3-lengths.toml)",
            )
        })?;
        if !(w > 0.0 && w.is_finite()) {
            return Err(Error::other(
                at(),
                format!("weight {w}"),
                "give a finite positive expected error",
            ));
        }
        channels.push(Lowered {
            builtin,
            kind: s.channel.residual_kind(),
            e,
        });
    }
    let sqrt_w = channels.iter().map(|c| 1.0 / c.e).collect();
    let parts = parts_read(channels.iter().map(|c| c.builtin), robot.cable_count());
    Ok(Problem {
        name,
        robot,
        model_path: model_path.to_path_buf(),
        channels,
        sqrt_w,
        parts,
        samples: Vec::new(),
    })
}

fn load_set(model_path: &Path, robot: &Robot) -> Result<ChannelSet, Error> {
    ChannelSet::load(model_path, robot).map_err(|e| e.inside("bench"))
}

impl Problem {
    /// An estimator with `solver` over this problem's channels (reads the model file).
    pub fn estimator(&self, solver: AnySolver) -> Result<Estimator, Error> {
        let set = load_set(&self.model_path, &self.robot)?;
        Ok(Estimator::with_solver(self.robot.clone(), set, solver))
    }

    /// One filled workspace per sample for `est`.
    pub fn workspaces(&self, est: &Estimator) -> Vec<Workspace> {
        self.samples
            .iter()
            .map(|s| {
                let mut ws = est.workspace();
                for (k, c) in self.channels.iter().enumerate() {
                    ws.set(k, s.z[k], 1.0 / (c.e * c.e), c.e);
                }
                ws
            })
            .collect()
    }

    /// Predictions of every channel at `x`, `None` where the geometry is undefined.
    pub fn predict(&self, x: &PoseVector, cache: &mut [Cache], out: &mut [f64]) -> Option<()> {
        let mut ctx = EvalContext::with_parts(&self.robot, x, cache, &self.parts);
        for (k, c) in self.channels.iter().enumerate() {
            out[k] = c.builtin.predict(&mut ctx).ok()?.0;
        }
        Some(())
    }

    /// Draws `n` samples: truth uniform in `bx` around home, measurements with noise
    /// `noise * e_i`, the start `START_OFFSET` away, the optimum by a tight solve.
    pub fn draw(
        &mut self,
        n: usize,
        bx: PoseBox,
        noise: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), Error> {
        let tight = self.estimator(AnySolver::GaussNewton(GaussNewton {
            termination: Termination {
                max_iterations: 100,
                step_position: Some(1e-12),
                step_orientation: Some(1e-12),
                gradient_position: None,
                gradient_orientation: None,
                residual_tolerance: false,
            },
            covariance: false,
        }))?;
        let mut ws = tight.workspace();
        let m = self.channels.len();
        let mut cache = vec![None; self.robot.cable_count()];
        let mut h = vec![0.0; m];
        let home = self.robot.home().to_vector();
        let mut samples = Vec::with_capacity(n);
        let mut attempts = 0usize;
        while samples.len() < n {
            attempts += 1;
            if attempts > 100 * n + 1000 {
                return Err(Error::other(
                    format!("bench: {}", self.name),
                    "fewer than 1 in 100 random poses around home have a defined geometry",
                    "check the robot file's home pose",
                ));
            }
            let truth =
                PoseVector::from_fn(|k, _| home[k] + rng.random_range(-1.0..=1.0) * bx.0[k]);
            if self.predict(&truth, &mut cache, &mut h).is_none() {
                continue;
            }
            let start = offset_start(&truth, rng);
            if self.predict(&start, &mut cache, &mut h.clone()).is_none() {
                continue;
            }
            let z: Vec<f64> = self
                .channels
                .iter()
                .zip(&h)
                .map(|(c, &v)| {
                    let g: f64 = StandardNormal.sample(rng);
                    let zi = v + noise * c.e * g;
                    if c.kind == ResidualKind::Angle {
                        wrap_angle(zi)
                    } else {
                        zi
                    }
                })
                .collect();
            for (k, c) in self.channels.iter().enumerate() {
                ws.set(k, z[k], 1.0 / (c.e * c.e), c.e);
            }
            let rep = tight.solve_in(&mut ws, &start);
            let small = rep.step_position <= 1e-9 && rep.step_orientation <= 1e-9;
            let near = (rep.pose - truth).fixed_rows::<3>(0).norm() < 0.1;
            if !(small && near && rep.pose.iter().all(|v| v.is_finite())) {
                continue;
            }
            samples.push(Sample {
                truth,
                start,
                z,
                optimum: rep.pose,
            });
        }
        self.samples = samples;
        Ok(())
    }
}

/// The truth moved `START_OFFSET.0` in a random direction and rotated by
/// `START_OFFSET.1` about a random axis.
pub fn offset_start(truth: &PoseVector, rng: &mut ChaCha8Rng) -> PoseVector {
    let d: [f64; 3] = UnitSphere.sample(rng);
    let a: [f64; 3] = UnitSphere.sample(rng);
    let r = rotation_rpy(truth[3], truth[4], truth[5])
        * Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(a)), START_OFFSET.1)
            .into_inner();
    let rpy = rpy_from_rotation(&r);
    let mut x = *truth;
    for k in 0..3 {
        x[k] += START_OFFSET.0 * d[k];
        // Keep the start on the truth's branch of each angle.
        x[3 + k] = truth[3 + k] + wrap_angle(rpy[k] - truth[3 + k]);
    }
    x
}
