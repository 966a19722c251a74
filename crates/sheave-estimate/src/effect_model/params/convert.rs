//! Conversions between the effect parameters and the effects they describe: from the
//! simulator's aggregate of effects ([`Perturbations`]) and back to `[[effect]]` values.

use super::{EffectParams, FixedSettings, LATENCY_GROUPS};
use nalgebra::Vector3;
use sheave_effects::effects::{
    AhrsBias, AhrsMisalignment, Creep, CreepStart, Elasticity, FrameAnchorError, HomingOffset,
    Latency, LoadCellGain, LoadCellOffset, PlatformAnchorError, PulleyRadiusError, Sag,
    SwivelOffset, TransmissionRatio, YawDrift,
};
use sheave_effects::{Effect, Perturbations};
use sheave_model::rpy_from_rotation;

impl EffectParams {
    /// The parameters and fixed settings of an aggregate of effects (as the simulator
    /// folds them: repeated additive effects add up).
    pub fn from_perturbations(p: &Perturbations) -> (EffectParams, FixedSettings) {
        let n = p.pulley_radius.len();
        let mut t = EffectParams::zero(n);
        let mut f = FixedSettings::default();
        t.frame_anchor.clone_from(&p.frame_anchor);
        t.platform_anchor.clone_from(&p.platform_anchor);
        t.pulley_radius.clone_from(&p.pulley_radius);
        t.ratio_sensor.clone_from(&p.ratio_sensor);
        t.ratio_drive.clone_from(&p.ratio_drive);
        t.homing_sensor.clone_from(&p.homing_sensor);
        t.homing_drive.clone_from(&p.homing_drive);
        if let Some(ea) = &p.stiffness {
            t.compliance = ea.iter().map(|e| 1.0 / e).collect();
            f.elasticity = true;
            f.toe.clone_from(&p.toe);
        }
        if let Some(w) = &p.sag {
            t.sag_weight.clone_from(w);
            f.sag = true;
        }
        if let Some((params, steady)) = &p.creep {
            t.creep_compliance = params.iter().map(|c| c.compliance).collect();
            t.creep_time = params.iter().map(|c| c.retardation_time).collect();
            f.creep_steady = *steady;
            f.creep = true;
        }
        t.swivel_offset.clone_from(&p.swivel_offset);
        let m = rpy_from_rotation(&p.ahrs_misalignment);
        t.ahrs_misalignment = [m.x, m.y, m.z];
        t.ahrs_bias = [p.ahrs_bias.x, p.ahrs_bias.y, p.ahrs_bias.z];
        t.yaw_drift = p.yaw_drift.map_or(0.0, |d| d.0);
        t.load_cell_offset.clone_from(&p.load_cell_offset);
        t.load_cell_gain.clone_from(&p.load_cell_gain);
        for (g, d) in &p.latency {
            let k = LATENCY_GROUPS
                .iter()
                .position(|x| x == g)
                .expect("every group");
            t.latency[k] += d;
        }
        (t, f)
    }

    /// The effects these parameters describe, as `[[effect]]` values that the
    /// simulator and the estimator load: one effect per block with a nonzero entry
    /// (elasticity, sag and creep whenever `fixed` says they were given or a
    /// parameter is nonzero).
    pub fn to_effects(&self, fixed: &FixedSettings) -> Vec<Box<dyn Effect>> {
        let mut out: Vec<Box<dyn Effect>> = Vec::new();
        let nz = |v: &[f64]| v.iter().any(|x| *x != 0.0);
        let nz3 = |v: &[Vector3<f64>]| v.iter().any(|x| x.norm() != 0.0);
        let arr3 = |v: &[Vector3<f64>]| v.iter().map(|x| [x.x, x.y, x.z]).collect::<Vec<_>>();
        if fixed.elasticity || nz(&self.compliance) {
            let (toe_strain, toe_tension) = match &fixed.toe {
                Some(t) => (
                    Some(t.iter().map(|x| x.0).collect()),
                    Some(t.iter().map(|x| x.1).collect()),
                ),
                None => (None, None),
            };
            out.push(Box::new(Elasticity {
                stiffness: self
                    .compliance
                    .iter()
                    .map(|c| if *c > 0.0 { 1.0 / c } else { f64::MAX })
                    .collect(),
                toe_strain,
                toe_tension,
            }));
        }
        if fixed.sag || nz(&self.sag_weight) {
            out.push(Box::new(Sag {
                weight_per_length: self.sag_weight.clone(),
            }));
        }
        for (v, in_drive) in [(&self.ratio_sensor, false), (&self.ratio_drive, true)] {
            if nz(v) {
                out.push(Box::new(TransmissionRatio {
                    errors: v.clone(),
                    in_drive,
                }));
            }
        }
        for (v, in_drive) in [(&self.homing_sensor, false), (&self.homing_drive, true)] {
            if nz(v) {
                out.push(Box::new(HomingOffset {
                    offsets: v.clone(),
                    in_drive,
                }));
            }
        }
        if nz3(&self.frame_anchor) {
            out.push(Box::new(FrameAnchorError {
                offsets: arr3(&self.frame_anchor),
            }));
        }
        if nz3(&self.platform_anchor) {
            out.push(Box::new(PlatformAnchorError {
                offsets: arr3(&self.platform_anchor),
            }));
        }
        if nz(&self.pulley_radius) {
            out.push(Box::new(PulleyRadiusError {
                errors: self.pulley_radius.clone(),
            }));
        }
        if nz(&self.swivel_offset) {
            out.push(Box::new(SwivelOffset {
                offsets: self.swivel_offset.clone(),
            }));
        }
        if nz(&self.ahrs_misalignment) {
            out.push(Box::new(AhrsMisalignment {
                rpy: self.ahrs_misalignment,
            }));
        }
        if nz(&self.ahrs_bias) {
            out.push(Box::new(AhrsBias {
                bias: self.ahrs_bias,
            }));
        }
        if self.yaw_drift != 0.0 {
            out.push(Box::new(YawDrift {
                rate: self.yaw_drift,
                random_walk: 0.0,
            }));
        }
        if nz(&self.load_cell_offset) {
            out.push(Box::new(LoadCellOffset {
                offsets: self.load_cell_offset.clone(),
            }));
        }
        if nz(&self.load_cell_gain) {
            out.push(Box::new(LoadCellGain {
                errors: self.load_cell_gain.clone(),
            }));
        }
        if fixed.creep || nz(&self.creep_compliance) {
            out.push(Box::new(Creep {
                compliance: self.creep_compliance.clone(),
                retardation_time: self.creep_time.clone(),
                start: if fixed.creep_steady {
                    CreepStart::Steady
                } else {
                    CreepStart::Relaxed
                },
            }));
        }
        for (k, d) in self.latency.iter().enumerate() {
            if *d != 0.0 {
                out.push(Box::new(Latency {
                    channel: LATENCY_GROUPS[k],
                    delay: *d,
                }));
            }
        }
        out
    }
}
