//! The sensors: every channel read from the true state, with the sensor effects
//! (offsets, gains, friction, noise streams, AHRS errors, tracker noise) and the
//! sample-and-hold latency of delayed channel groups.

use super::{Simulator, arr6};
use crate::dataset::Sample;
use crate::effects::ChannelGroup;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use sheave_model::{PoseFrame, rpy_from_rotation, wrap_angle};

impl Simulator {
    fn rng(&mut self, stream: u64) -> &mut ChaCha8Rng {
        let k = self
            .rngs
            .iter()
            .position(|(s, _)| *s == stream)
            .expect("stream registered at construction");
        &mut self.rngs[k].1
    }

    /// Reads every sensor at the current time (noise drawn, latency applied), and adds
    /// the true state's sanity to [`Simulator::sanity`].
    pub fn measure(&mut self, segment: i64) -> Sample {
        let n = self.robot.cable_count();
        self.sanity.check(
            self.time,
            &self.eq.tensions,
            &self.tension_limits,
            &self.eq.pose,
            self.cmd_pose.as_ref(),
        );
        let frame = PoseFrame::new(&self.eq.pose);
        let dt = self
            .last_sample_time
            .map_or(0.0, |t| (self.time - t).max(0.0));
        self.last_sample_time = Some(self.time);
        let mut lengths = vec![None; n];
        let mut swivels = vec![None; n];
        let mut tensions = vec![None; n];
        let mut lasers = vec![None; n];
        let taus = self.eq.tensions.clone();
        for k in 0..n {
            let c = &self.machine.robot.cables()[k];
            let nom = &self.robot.cables()[k];
            let st = c.evaluate(&frame).ok().map(|(s, _)| s);
            if nom.sensors.encoder.is_some() {
                let p = &self.pert;
                lengths[k] = Some(
                    self.l_home[k]
                        + (1.0 + p.ratio_sensor[k]) * (self.l_cmd[k] - self.l_home[k])
                        + p.homing_sensor[k],
                );
            }
            if nom.sensors.swivel_encoder.is_some()
                && let Some(sig) = st.and_then(|s| s.swivel_angle)
            {
                let mut reported = sig;
                if let Some(env) = &self.pert.swivel_friction {
                    let half = env[k].eval(taus[k]);
                    let held = self.swivel_hold[k].unwrap_or(sig);
                    let diff = wrap_angle(sig - held);
                    let next = if diff > half {
                        sig - half
                    } else if diff < -half {
                        sig + half
                    } else {
                        held
                    };
                    self.swivel_hold[k] = Some(next);
                    reported = next;
                }
                swivels[k] = Some(wrap_angle(reported + self.pert.swivel_offset[k]));
            }
            if nom.sensors.load_cell.is_some() {
                tensions[k] = Some(
                    (1.0 + self.pert.load_cell_gain[k]) * taus[k] + self.pert.load_cell_offset[k],
                );
            }
            if let (Some(laser), Some(s)) = (&nom.sensors.laser, st) {
                lasers[k] = Some(s.straight_length - laser.offset);
            }
        }
        if let Some((std, s)) = self.pert.load_cell_noise.clone() {
            let r = self.rng(s);
            for k in 0..n {
                let z: f64 = r.sample(StandardNormal);
                if let Some(v) = tensions[k].as_mut() {
                    *v += std[k] * z;
                }
            }
        }
        for (j, tn) in self.pert.tension_noise.clone().into_iter().enumerate() {
            if self.tension_phase.len() <= j {
                self.tension_phase.push(Vec::new());
            }
            for k in 0..n {
                let u: f64 = match tn.correlation_time {
                    None => 2.0 * self.rng(tn.stream).random::<f64>() - 1.0,
                    Some(tc) => {
                        if self.tension_phase[j].len() < n {
                            let r = self.rng(tn.stream);
                            let init: Vec<f64> = (0..n)
                                .map(|_| r.random::<f64>() * std::f64::consts::TAU)
                                .collect();
                            self.tension_phase[j] = init;
                        } else if dt > 0.0 {
                            let z: f64 = self.rng(tn.stream).sample(StandardNormal);
                            self.tension_phase[j][k] += (2.0 * dt / tc).sqrt() * z;
                        }
                        self.tension_phase[j][k].sin()
                    }
                };
                let e = tn.envelopes[k].eval(taus[k]);
                let target = match tn.group {
                    ChannelGroup::Length => &mut lengths[k],
                    ChannelGroup::Swivel => &mut swivels[k],
                    _ => &mut lasers[k],
                };
                if let Some(v) = target.as_mut() {
                    *v += e * u;
                    if tn.group == ChannelGroup::Swivel {
                        *v = wrap_angle(*v);
                    }
                }
            }
        }
        let ahrs = if self.robot.ahrs().is_some() {
            let rs: Matrix3<f64> = frame.rotation * self.pert.ahrs_misalignment;
            let mut a = rpy_from_rotation(&rs) + self.pert.ahrs_bias;
            if let Some((std, s)) = self.pert.ahrs_noise {
                let corr = self.pert.ahrs_noise_correlation;
                let r = self.rng(s);
                let z = Vector3::from_fn(|_, _| r.sample::<f64, _>(StandardNormal));
                let x = match (corr, self.ahrs_state) {
                    (Some(tc), Some(prev)) => {
                        let phi = (-dt / tc).exp();
                        prev * phi + z.component_mul(&std) * (1.0 - phi * phi).sqrt()
                    }
                    _ => z.component_mul(&std),
                };
                if corr.is_some() {
                    self.ahrs_state = Some(x);
                }
                a += x;
            }
            if let Some((rate, walk, s)) = self.pert.yaw_drift {
                if walk > 0.0 && dt > 0.0 {
                    let z: f64 = self.rng(s).sample(StandardNormal);
                    self.yaw_walk += walk * dt.sqrt() * z;
                }
                a[2] += rate * self.time + self.yaw_walk;
            }
            Some([wrap_angle(a[0]), wrap_angle(a[1]), wrap_angle(a[2])])
        } else {
            None
        };
        let truth = if self.robot.tracker().is_some() {
            let mut g = arr6(&self.eq.pose);
            if let Some((ps, rs, s)) = self.pert.tracker_noise {
                let r = self.rng(s);
                for k in 0..6 {
                    let z: f64 = r.sample(StandardNormal);
                    g[k] += if k < 3 { ps } else { rs } * z;
                }
                for a in &mut g[3..] {
                    *a = wrap_angle(*a);
                }
            }
            Some(g)
        } else {
            None
        };
        let sample = Sample {
            t: self.time,
            lengths,
            swivels,
            tensions,
            lasers,
            ahrs,
            truth,
            command: self.cmd_pose.map(|p| arr6(&p)),
            payload: self.payload_mass,
            segment,
        };
        self.apply_latency(sample)
    }

    /// Sample-and-hold latency: a delayed group reports its value from the newest
    /// earlier sample at least `delay` old (the oldest kept if none is old enough).
    fn apply_latency(&mut self, sample: Sample) -> Sample {
        if self.pert.latency.is_empty() {
            return sample;
        }
        self.history.push_back(sample.clone());
        while self.history.len() > 2 && self.history[1].t <= sample.t - self.max_latency {
            self.history.pop_front();
        }
        let mut out = sample;
        for (group, delay) in self.pert.latency.clone() {
            if delay <= 0.0 {
                continue;
            }
            let t_want = out.t - delay;
            let src = self
                .history
                .iter()
                .rev()
                .find(|s| s.t <= t_want + 1e-12)
                .unwrap_or(&self.history[0])
                .clone();
            match group {
                ChannelGroup::Length => out.lengths = src.lengths,
                ChannelGroup::Swivel => out.swivels = src.swivels,
                ChannelGroup::Tension => out.tensions = src.tensions,
                ChannelGroup::Laser => out.lasers = src.lasers,
                ChannelGroup::Ahrs => out.ahrs = src.ahrs,
                ChannelGroup::Truth => out.truth = src.truth,
            }
        }
        out
    }
}
