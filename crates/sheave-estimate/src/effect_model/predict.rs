//! The effect-aware predictions `h(x; theta)` of the built-in channels, with their
//! Jacobians in the pose `x` and in the effect parameters `theta`
//! (`docs/effects.md`, "Measurement models"). One implementation serves the real-time
//! solve (`theta` derivatives compiled out through [`NoTheta`]) and the diagnosis
//! ([`DenseTheta`]).

use super::EffectModel;
use super::params::Block;
use crate::channel::{Builtin, EvalContext};
use nalgebra::{Matrix3, Vector3};
use sheave_effects::catenary::sag_length;
use sheave_model::{FrameAnchor, GeometryError, Parts, rpy_from_rotation};

/// Where `d h / d theta` goes.
pub trait ThetaSink {
    /// `false` compiles every parameter derivative away.
    const ON: bool;
    /// Adds `v` to entry `i`.
    fn add(&mut self, i: usize, v: f64);
}

/// No parameter derivatives (the real-time solve).
pub struct NoTheta;

impl ThetaSink for NoTheta {
    const ON: bool = false;
    #[inline(always)]
    fn add(&mut self, _i: usize, _v: f64) {}
}

/// Parameter derivatives accumulated into a dense row of [`super::Layout::len`] entries.
pub struct DenseTheta<'a>(pub &'a mut [f64]);

impl ThetaSink for DenseTheta<'_> {
    const ON: bool = true;
    #[inline]
    fn add(&mut self, i: usize, v: f64) {
        self.0[i] += v;
    }
}

/// What one sample gives the effect model besides the pose, per cable.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CableRow {
    /// True tension (N) from the load cell, corrected for its offset and gain; 0 when
    /// not usable.
    pub tension: f64,
    /// `false` when the reading is missing, non-finite or not positive: tension-driven
    /// corrections are off at this sample (`docs/effects.md`, "Slack and missing
    /// tensions").
    pub usable: bool,
    /// Creep strain since homing (-).
    pub creep: f64,
    /// `d creep / d (J, T, load-cell offset, load-cell gain, tension latency)`.
    pub d_creep: [f64; 5],
    /// `d tension / d (load-cell offset, load-cell gain, tension latency)`.
    pub d_tension: [f64; 3],
}

/// The per-sample inputs of the effect model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RowEffects {
    /// Time since homing (s): the row's `t`.
    pub t: f64,
    /// One entry per cable.
    pub cables: Vec<CableRow>,
}

impl RowEffects {
    /// Inputs for `n` cables at rest at time 0 with no usable tension.
    pub fn new(n: usize) -> Self {
        RowEffects {
            t: 0.0,
            cables: vec![CableRow::default(); n],
        }
    }
}

/// Pulley-plane quantities of one cable at one anchor position, for the chord and
/// radius derivatives (`docs/effects.md`, "Sag").
struct PlaneFrame {
    u: Vector3<f64>,
    k: Vector3<f64>,
    e_sigma: Vector3<f64>,
    s: f64,
    r: f64,
    psi: f64,
    /// `d psi / d a`.
    dpsi_da: Vector3<f64>,
    /// `d psi / d r`.
    dpsi_dr: f64,
    /// `d l / d r` (wrap and straight segment).
    dl_dr: f64,
    /// `d |a - b| / d r`.
    dstraight_dr: f64,
}

fn plane_frame(
    anchor: &FrameAnchor,
    a: &Vector3<f64>,
    st: &sheave_model::CableState,
) -> Option<PlaneFrame> {
    let FrameAnchor::SwivelPulley(p) = anchor else {
        return None;
    };
    let r = p.r;
    let u = (st.center - p.d) / r;
    let rho = a - p.d;
    let s = u.dot(&rho);
    let root = st.straight_length;
    let q = (0.5 * st.tangency_angle).tan();
    let dpsi_dr = -2.0 / ((1.0 + q * q) * root);
    let dstraight_dr = -s / root;
    Some(PlaneFrame {
        u,
        k: p.k,
        e_sigma: p.k.cross(&u),
        s,
        r,
        psi: st.tangency_angle,
        dpsi_da: -(st.length_gradient - st.straight_gradient) / r,
        dpsi_dr,
        dl_dr: st.wrap_angle - r * dpsi_dr + dstraight_dr,
        dstraight_dr,
    })
}

/// `d l / d r` of a cable state (0 for a point anchor).
pub(crate) fn length_radius_derivative(
    anchor: &FrameAnchor,
    a: &Vector3<f64>,
    st: &sheave_model::CableState,
) -> f64 {
    plane_frame(anchor, a, st).map_or(0.0, |f| f.dl_dr)
}

impl EffectModel {
    /// The cable-state parts (per cable) that [`EffectModel::predict_builtin`] reads
    /// for the built-in channels `channels` when it adds no parameter derivatives (the
    /// estimator's solve, [`NoTheta`]): each channel's own parts
    /// ([`crate::channel::parts_read`]), and every part of a cable with sag (its
    /// chord and pulley plane need the exit point, the centre and the straight
    /// gradient). With parameter derivatives every part is read.
    pub fn parts_read(&self, channels: impl IntoIterator<Item = Builtin>) -> Vec<Parts> {
        let mut parts = crate::channel::parts_read(channels, self.robot.cable_count());
        for (p, w) in parts.iter_mut().zip(&self.params.sag_weight) {
            if *w > 0.0 {
                *p = Parts::ALL;
            }
        }
        parts
    }

    /// Effect-aware prediction and pose-Jacobian row of built-in channel `b`, adding
    /// `d h / d theta` to `theta` (see [`ThetaSink`]). `ctx` must be built on
    /// [`EffectModel::robot`] (the perturbed geometry).
    #[inline]
    pub fn predict_builtin<S: ThetaSink>(
        &self,
        b: Builtin,
        ctx: &mut EvalContext<'_>,
        row: &RowEffects,
        theta: &mut S,
    ) -> Result<(f64, [f64; 6]), GeometryError> {
        match b {
            Builtin::CableLength(c) => self.length(c, ctx, row, theta),
            Builtin::SwivelAngle(c) => {
                let k = c - 1;
                let rot = ctx.frame().rotation;
                let v = ctx.cable(c)?;
                let g = v.state.swivel_gradient;
                let value = v.state.swivel_angle.unwrap_or(0.0) + self.params.swivel_offset[k];
                let rowx = v.row(&g);
                if S::ON {
                    theta.add(self.layout.at(Block::SwivelOffset, k), 1.0);
                    self.geometry_theta(k, &g, &rot, 0.0, theta);
                }
                Ok((value, rowx))
            }
            Builtin::Laser(c, offset) => {
                let k = c - 1;
                let rot = ctx.frame().rotation;
                let position = ctx.frame().position;
                let v = ctx.cable(c)?;
                let st = v.state;
                let g = st.straight_gradient;
                let rowx = v.row(&g);
                if S::ON {
                    let a = position + v.offset;
                    let anchor = &self.robot.cables()[k].anchor;
                    let dr = plane_frame(anchor, &a, st).map_or(0.0, |f| f.dstraight_dr);
                    self.geometry_theta(k, &g, &rot, dr, theta);
                }
                Ok((st.straight_length - offset, rowx))
            }
            Builtin::Ahrs(axis) => Ok(self.ahrs(axis, ctx, row, theta)),
        }
    }

    /// Adds the geometry-parameter derivatives of a scalar with anchor gradient `g`
    /// (world frame) and radius derivative `dr`: `d/dD = -g`, `d/da' = R^T g`.
    #[inline]
    fn geometry_theta<S: ThetaSink>(
        &self,
        k: usize,
        g: &Vector3<f64>,
        rot: &Matrix3<f64>,
        dr: f64,
        theta: &mut S,
    ) {
        let gp = rot.transpose() * g;
        for j in 0..3 {
            theta.add(self.layout.at(Block::FrameAnchor, 3 * k + j), -g[j]);
            theta.add(self.layout.at(Block::PlatformAnchor, 3 * k + j), gp[j]);
        }
        theta.add(self.layout.at(Block::PulleyRadius, k), dr);
    }

    fn length<S: ThetaSink>(
        &self,
        c: usize,
        ctx: &mut EvalContext<'_>,
        row: &RowEffects,
        theta: &mut S,
    ) -> Result<(f64, [f64; 6]), GeometryError> {
        let k = c - 1;
        let p = &self.params;
        let rot = ctx.frame().rotation;
        let position = ctx.frame().position;
        let cable = &self.robot.cables()[k];
        let v = ctx.cable(c)?;
        // Read in place (the cable state is shared with the other channels).
        let st = v.state;
        let a = position + v.offset;
        let cr = &row.cables[k];
        let tau = if cr.usable { cr.tension } else { 0.0 };
        let law = &self.laws[k];
        let eps = law.strain(tau);
        let deps_dtau = law.compliance(tau);
        let f = 1.0 / (1.0 + eps);
        let plane = if S::ON || p.sag_weight[k] > 0.0 {
            plane_frame(&cable.anchor, &a, st)
        } else {
            None
        };
        // Unstretched length L0 and its derivatives (gradient in a; tension,
        // compliance, weight, radius).
        let mut sagged = None;
        if p.sag_weight[k] > 0.0 && cr.usable {
            sagged = sag_terms(
                st,
                plane.as_ref(),
                &a,
                tau,
                p.compliance[k],
                p.sag_weight[k],
            );
        }
        let (l0, g_a, dl0_dtau, dl0_dc, dl0_dw, dl0_dr) = match sagged {
            Some(sg) => {
                let arc = st.length - st.straight_length;
                let dr_arc = plane
                    .as_ref()
                    .map_or(0.0, |pf| st.wrap_angle - pf.r * pf.dpsi_dr);
                (
                    arc * f + sg.length,
                    (st.length_gradient - st.straight_gradient) * f + sg.grad_a,
                    -arc * f * f * deps_dtau + sg.d_tension,
                    -arc * f * f * tau + sg.d_compliance,
                    sg.d_weight,
                    dr_arc * f + sg.d_radius,
                )
            }
            None => {
                let dl_dr = plane.as_ref().map_or(0.0, |pf| pf.dl_dr);
                (
                    st.length * f,
                    st.length_gradient * f,
                    -st.length * f * f * deps_dtau,
                    -st.length * f * f * tau,
                    0.0,
                    dl_dr * f,
                )
            }
        };
        let cf = 1.0 / (1.0 + cr.creep);
        let base = l0 * cf;
        let h = &self.home[k];
        let s_ratio = (1.0 + p.ratio_sensor[k]) / (1.0 + p.ratio_drive[k]);
        let q = base - h.unstretched + p.homing_drive[k];
        let value = h.encoder + s_ratio * q + p.homing_sensor[k];
        let grad = g_a * (s_ratio * cf);
        let rowx = v.row(&grad);
        if S::ON {
            let lay = &self.layout;
            let e_d = 1.0 + p.ratio_drive[k];
            theta.add(lay.at(Block::RatioSensor, k), q / e_d);
            theta.add(lay.at(Block::RatioDrive, k), -s_ratio * q / e_d);
            theta.add(lay.at(Block::HomingDrive, k), s_ratio);
            theta.add(lay.at(Block::HomingSensor, k), 1.0);
            theta.add(
                lay.at(Block::Compliance, k),
                s_ratio * (cf * dl0_dc - h.d_unstretched_dc),
            );
            theta.add(lay.at(Block::SagWeight, k), s_ratio * cf * dl0_dw);
            let dbase_dcreep = -l0 * cf * cf;
            theta.add(
                lay.at(Block::CreepCompliance, k),
                s_ratio * dbase_dcreep * cr.d_creep[0],
            );
            theta.add(
                lay.at(Block::CreepTime, k),
                s_ratio * dbase_dcreep * cr.d_creep[1],
            );
            let via = |j: usize| {
                s_ratio * (cf * dl0_dtau * cr.d_tension[j] + dbase_dcreep * cr.d_creep[2 + j])
            };
            theta.add(lay.at(Block::LoadCellOffset, k), via(0));
            theta.add(lay.at(Block::LoadCellGain, k), via(1));
            theta.add(lay.at(Block::Latency, 2), via(2));
            // Geometry: the reading moves with the anchors as -g / R^T g, and the homing
            // reference L0_home with the home state's gradient.
            let gh = h.gradient * (s_ratio * h.factor);
            let gph = h.rotation.transpose() * gh;
            let gpa = rot.transpose() * grad;
            for j in 0..3 {
                theta.add(lay.at(Block::FrameAnchor, 3 * k + j), -grad[j] + gh[j]);
                theta.add(lay.at(Block::PlatformAnchor, 3 * k + j), gpa[j] - gph[j]);
            }
            theta.add(
                lay.at(Block::PulleyRadius, k),
                s_ratio * (cf * dl0_dr - h.factor * h.dl_dr),
            );
        }
        Ok((value, rowx))
    }

    fn ahrs<S: ThetaSink>(
        &self,
        axis: usize,
        ctx: &mut EvalContext<'_>,
        row: &RowEffects,
        theta: &mut S,
    ) -> (f64, [f64; 6]) {
        let p = &self.params;
        let x = *ctx.pose();
        let mut rowx = [0.0; 6];
        let mut value;
        match &self.misalignment {
            None => {
                value = x[3 + axis];
                rowx[3 + axis] = 1.0;
                if S::ON {
                    // At R_m = I: d out / d rpy_m = E(x)^-1 R (the misalignment's
                    // signature where a fit starts).
                    let frame = ctx.frame();
                    let e_inv = frame.rate_axes.try_inverse().unwrap_or_else(Matrix3::zeros);
                    let mm = e_inv * frame.rotation;
                    for j in 0..3 {
                        theta.add(self.layout.at(Block::AhrsMisalignment, j), mm[(axis, j)]);
                    }
                }
            }
            Some(m) => {
                let frame = ctx.frame();
                let out = rpy_from_rotation(&(frame.rotation * m.rotation));
                value = out[axis];
                let eo = rate_axes(&out);
                // Singular only at pitch = +-pi/2, where roll-pitch-yaw is undefined.
                let eo_inv = eo.try_inverse().unwrap_or_else(Matrix3::zeros);
                let mx = eo_inv * frame.rate_axes;
                for j in 0..3 {
                    rowx[3 + j] = mx[(axis, j)];
                }
                if S::ON {
                    let mm = eo_inv * frame.rotation * m.rate_axes;
                    for j in 0..3 {
                        theta.add(self.layout.at(Block::AhrsMisalignment, j), mm[(axis, j)]);
                    }
                }
            }
        }
        value += p.ahrs_bias[axis];
        if axis == 2 {
            value += p.yaw_drift * row.t;
        }
        if S::ON {
            theta.add(self.layout.at(Block::AhrsBias, axis), 1.0);
            if axis == 2 {
                theta.add(self.layout.at(Block::YawDrift, 0), row.t);
            }
        }
        (value, rowx)
    }
}

/// World angular-velocity axes of roll-pitch-yaw rates at `rpy` (`omega = E rpy_dot`).
pub(crate) fn rate_axes(rpy: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// The sagging free span's contribution to the unstretched length.
struct SagTerms {
    length: f64,
    grad_a: Vector3<f64>,
    d_tension: f64,
    d_compliance: f64,
    d_weight: f64,
    d_radius: f64,
}

/// Unstretched length of the free span from the exit point B to A as an elastic
/// catenary in the vertical plane through them, with the load cell's (frame-end)
/// tension `tau`, as the simulator models it (`docs/simulator.md`, "Sag"). `None`
/// for a (near-)vertical chord or when no catenary fits: the straight model is used.
fn sag_terms(
    st: &sheave_model::CableState,
    plane: Option<&PlaneFrame>,
    a: &Vector3<f64>,
    tau: f64,
    compliance: f64,
    weight: f64,
) -> Option<SagTerms> {
    let d = a - st.exit_point;
    let xh = d.x.hypot(d.y);
    if xh < 1e-6 {
        return None;
    }
    let a_upper = d.z >= 0.0;
    let sz = if a_upper { 1.0 } else { -1.0 };
    let sol = sag_length(xh, d.z.abs(), tau, a_upper, compliance, weight).ok()?;
    // d(chord)/da and d(chord)/dr: the chord is `alpha u + gamma k` in the pulley
    // plane (`docs/effects.md`, "Sag").
    let (dd_da, dd_dr) = match plane {
        None => (Matrix3::identity(), Vector3::zeros()),
        Some(pf) => {
            let (sp, cp) = pf.psi.sin_cos();
            let alpha = pf.s - pf.r - pf.r * cp;
            let dalpha = Vector3::from(pf.u) + pf.dpsi_da * (pf.r * sp);
            let dgamma = Vector3::from(pf.k) - pf.dpsi_da * (pf.r * cp);
            let m = pf.u * dalpha.transpose()
                + pf.k * dgamma.transpose()
                + pf.e_sigma * pf.e_sigma.transpose() * (alpha / pf.s);
            let n = pf.u * cp + pf.k * sp;
            let dn_dpsi = -pf.u * sp + pf.k * cp;
            (m, -pf.u - n - dn_dpsi * (pf.r * pf.dpsi_dr))
        }
    };
    let hx = Vector3::new(d.x / xh, d.y / xh, 0.0);
    let dx_da = dd_da.transpose() * hx;
    let dz_da = dd_da.transpose() * Vector3::new(0.0, 0.0, sz);
    Some(SagTerms {
        length: sol.length,
        grad_a: dx_da * sol.d_x + dz_da * sol.d_z,
        d_tension: sol.d_tension,
        d_compliance: sol.d_compliance,
        d_weight: sol.d_weight,
        d_radius: sol.d_x * hx.dot(&dd_dr) + sol.d_z * sz * dd_dr.z,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sheave_model::{PoseVector, Robot};

    /// Without parameter derivatives, every built-in channel's effect-aware prediction
    /// is bit for bit the same with only the parts `parts_read` asks for as with every
    /// part: with sag (whose cables need all of them) and without.
    #[test]
    fn the_effect_model_reads_only_the_parts_it_declares() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        let robot = Robot::load(format!("{root}/robots/irma4u.toml")).unwrap();
        let n = robot.cable_count();
        let mut channels = vec![Builtin::Ahrs(0), Builtin::Ahrs(1), Builtin::Ahrs(2)];
        for c in 1..=n {
            channels.extend([
                Builtin::CableLength(c),
                Builtin::SwivelAngle(c),
                Builtin::Laser(c, 0.01),
            ]);
        }
        let mut row = RowEffects::new(n);
        for (k, c) in row.cables.iter_mut().enumerate() {
            c.tension = 40.0 + 10.0 * k as f64;
            c.usable = true;
        }
        for scenario in ["irma4u-all-effects", "irma4u-elasticity", "irma4u-sag"] {
            let path = format!("{root}/models/scenarios/{scenario}.toml");
            let model = EffectModel::load(&robot, path).unwrap();
            let sag = model.params.sag_weight.iter().any(|w| *w > 0.0);
            assert_eq!(sag, scenario != "irma4u-elasticity", "{scenario}");
            let x =
                robot.home().to_vector() + PoseVector::new(0.03, -0.02, 0.01, 0.02, -0.01, 0.05);
            for b in &channels {
                let parts = model.parts_read([*b]);
                let (mut full_cache, mut lean_cache) = (vec![None; n], vec![None; n]);
                let mut full = EvalContext::new(model.robot(), &x, &mut full_cache);
                let mut lean = EvalContext::with_parts(model.robot(), &x, &mut lean_cache, &parts);
                let (hf, rf) = model
                    .predict_builtin(*b, &mut full, &row, &mut NoTheta)
                    .unwrap();
                let (hl, rl) = model
                    .predict_builtin(*b, &mut lean, &row, &mut NoTheta)
                    .unwrap();
                assert_eq!(hf.to_bits(), hl.to_bits(), "{scenario} {b:?}");
                assert_eq!(
                    rf.map(f64::to_bits),
                    rl.map(f64::to_bits),
                    "{scenario} {b:?}"
                );
            }
        }
    }
}
