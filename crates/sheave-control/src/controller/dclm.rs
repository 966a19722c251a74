//! The DCLM correction controller (Fig. 3, Eq. 2, Eq. 3 of the DCLM paper).

use super::{DclmConfig, FkTiming};
use crate::fk::{ForwardKinematics, LengthModel, model_lengths};
use crate::laser::Lpf1;
use sheave_model::Error;
use sheave_model::{PoseFrame, PoseVector, Robot};
use std::time::Instant;

/// The DCLM correction controller (Fig. 3): lasers -> LPF1 -> Eq. 2 -> FK -> IK ->
/// `delta_l = l_d - l_hat'` -> integrator (Eq. 3) with blending -> `l_d + u`.
#[derive(Debug)]
pub struct DclmController {
    cfg: DclmConfig,
    robot: Robot,
    fk: ForwardKinematics,
    lpf_laser: Lpf1,
    lpf_ref: Lpf1,
    lpf_wrap: Lpf1,
    offsets: Vec<f64>,
    l_d: Vec<f64>,
    wrap: Vec<f64>,
    l_hat: Vec<f64>,
    l_hat_prime: Vec<f64>,
    delta: Vec<f64>,
    u_from: Vec<f64>,
    u_to: Vec<f64>,
    u_now: Vec<f64>,
    command: Vec<f64>,
    blend_start: f64,
    pending: Option<f64>,
    next_snapshot: f64,
    last_tick: Option<f64>,
    enabled: bool,
    x_hat: Option<PoseVector>,
    timing: FkTiming,
}

impl DclmController {
    /// The controller of `robot` (every cable needs a `[cable.laser]`; the offsets
    /// start at the robot file's `laser.offset`, see
    /// [`DclmController::calibrate_offsets`]).
    pub fn new(robot: &Robot, cfg: DclmConfig) -> Result<DclmController, Error> {
        cfg.validate()?;
        let n = robot.cable_count();
        let mut offsets = Vec::with_capacity(n);
        for c in robot.cables() {
            match &c.sensors.laser {
                Some(l) => offsets.push(l.offset),
                None => {
                    return Err(Error::other(
                        format!("robot `{}`, cable {}", robot.name(), c.index),
                        "the DCLM controller needs a laser on every cable",
                        "add a [cable.laser] table to every cable of the robot file",
                    ));
                }
            }
        }
        let lpf = || Lpf1::new(n, cfg.lpf_time_constant);
        Ok(DclmController {
            cfg,
            robot: robot.clone(),
            fk: ForwardKinematics::new(robot, cfg.model)?,
            lpf_laser: lpf()?,
            lpf_ref: lpf()?,
            lpf_wrap: lpf()?,
            offsets,
            l_d: vec![0.0; n],
            wrap: vec![0.0; n],
            l_hat: vec![0.0; n],
            l_hat_prime: vec![0.0; n],
            delta: vec![0.0; n],
            u_from: vec![0.0; n],
            u_to: vec![0.0; n],
            u_now: vec![0.0; n],
            command: vec![0.0; n],
            blend_start: 0.0,
            pending: None,
            next_snapshot: 0.0,
            last_tick: None,
            enabled: false,
            x_hat: None,
            timing: FkTiming::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DclmConfig {
        &self.cfg
    }

    /// Sets the laser offsets `l_off1 + l_off2` at the home pose, as the paper does:
    /// with the platform at `home` and the lasers (averaged) reading `laser`, the
    /// offset makes Eq. 2 return the model's lengths there. This also absorbs each
    /// DL50's constant bias.
    pub fn calibrate_offsets(&mut self, home: &PoseVector, laser: &[f64]) -> Result<(), Error> {
        let n = self.offsets.len();
        if laser.len() != n || laser.iter().any(|v| !v.is_finite()) {
            return Err(Error::other(
                "DCLM offset calibration at the home pose",
                format!("{} laser readings (need {n} finite ones)", laser.len()),
                "average every laser at the home pose and pass one reading per cable",
            ));
        }
        self.reference(home)?;
        for k in 0..n {
            // l(home) = wrap(home) + offset + laser  =>  offset = l - wrap - laser.
            self.offsets[k] = self.l_d[k] - self.wrap[k] - laser[k];
        }
        Ok(())
    }

    /// The laser offsets in use (m).
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// Switches the correction on at time `t`: the first snapshot is taken at the next
    /// tick; the LPFs restart from the next readings.
    pub fn enable(&mut self, t: f64) {
        self.enabled = true;
        self.next_snapshot = t;
        self.pending = None;
        self.lpf_laser = Lpf1::new(self.offsets.len(), self.cfg.lpf_time_constant)
            .expect("validated time constant");
        self.lpf_ref = self.lpf_laser.clone();
        self.lpf_wrap = self.lpf_laser.clone();
        self.last_tick = None;
    }

    /// Switches the correction off and clears the integrator (`u = 0`): the command
    /// is the plain IK again.
    pub fn disable(&mut self) {
        self.enabled = false;
        self.pending = None;
        for v in self
            .u_from
            .iter_mut()
            .chain(self.u_to.iter_mut())
            .chain(self.u_now.iter_mut())
        {
            *v = 0.0;
        }
    }

    /// `true` while the correction runs.
    pub fn is_enabled(&self) -> bool {
        self.enabled
    }

    /// The correction `u` applied at the last tick (m).
    pub fn correction(&self) -> &[f64] {
        &self.u_now
    }

    /// The latest FK pose `x_hat[k]`.
    pub fn estimate(&self) -> Option<PoseVector> {
        self.x_hat
    }

    /// The last control deviation `delta_l[k]` (m).
    pub fn deviation(&self) -> &[f64] {
        &self.delta
    }

    /// The last Eq. 2 lengths `l_hat` (m).
    pub fn laser_lengths(&self) -> &[f64] {
        &self.l_hat
    }

    /// FK timing so far.
    pub fn timing(&self) -> FkTiming {
        self.timing
    }

    /// `l_d` and `beta_d r` at `x_d` into the buffers.
    fn reference(&mut self, x_d: &PoseVector) -> Result<(), Error> {
        match self.cfg.model {
            LengthModel::Pulley => {
                let frame = PoseFrame::new(x_d);
                for (k, c) in self.robot.cables().iter().enumerate() {
                    let (st, _) = c.evaluate(&frame).map_err(|e| {
                        Error::other(
                            format!("IK at the desired pose {:?}", x_d.as_slice()),
                            e.to_string(),
                            "keep the desired pose inside the frame, away from the pulleys",
                        )
                    })?;
                    self.l_d[k] = st.length;
                    self.wrap[k] = st.wrap_angle * c.anchor.radius();
                }
            }
            LengthModel::Standard => {
                model_lengths(&self.robot, LengthModel::Standard, x_d, &mut self.l_d)?;
                self.wrap.iter_mut().for_each(|w| *w = 0.0);
            }
        }
        Ok(())
    }

    /// One controller tick at time `t` (s) with desired pose `x_d` and the laser
    /// readings `laser` (m, sample-and-hold output of the DL50s). Returns the
    /// commanded encoder lengths `l_d + u(t)` (m).
    pub fn tick(&mut self, t: f64, x_d: &PoseVector, laser: &[f64]) -> Result<&[f64], Error> {
        let n = self.offsets.len();
        if laser.len() != n {
            return Err(Error::other(
                format!("DCLM tick at t = {t} s"),
                format!("{} laser readings for {n} cables", laser.len()),
                "pass one reading per cable",
            ));
        }
        if let Some(k) = laser.iter().position(|v| !v.is_finite()) {
            return Err(Error::other(
                format!("DCLM tick at t = {t} s, laser of cable {}", k + 1),
                format!("reading {} is not finite", laser[k]),
                "check the sensor (a missing reading cannot be corrected)",
            ));
        }
        let dt = self.last_tick.map_or(0.0, |p| t - p);
        if dt < 0.0 || !t.is_finite() {
            return Err(Error::other(
                format!("DCLM tick at t = {t} s"),
                format!(
                    "time goes backwards or is not finite (last tick {:?} s)",
                    self.last_tick
                ),
                "tick with increasing times",
            ));
        }
        self.last_tick = Some(t);
        self.reference(x_d)?;
        let laser_s = self.lpf_laser.update(laser, dt);
        let eps = 1e-9;
        if self.enabled {
            // 1. A correction whose processing finished: blend it in (Eq. 3).
            if let Some(ready) = self.pending
                && t >= ready - eps
            {
                // Where the running blend has got to at t, then the new target.
                let s = ((t - self.blend_start) / self.cfg.blend).clamp(0.0, 1.0);
                for k in 0..n {
                    self.u_from[k] += s * (self.u_to[k] - self.u_from[k]);
                    self.u_to[k] += self.cfg.gain * self.delta[k];
                }
                self.blend_start = t;
                self.pending = None;
            }
            // 2. A new snapshot: Eq. 2, FK, IK, deviation.
            if t >= self.next_snapshot - eps && self.pending.is_none() {
                // Borrowed, not copied: a 1 ms cycle allocates nothing.
                if self.cfg.filter_reference {
                    self.lpf_ref.update(&self.l_d, dt);
                    self.lpf_wrap.update(&self.wrap, dt);
                }
                let (lref, wrap): (&[f64], &[f64]) = if self.cfg.filter_reference {
                    (self.lpf_ref.output(), self.lpf_wrap.output())
                } else {
                    (&self.l_d, &self.wrap)
                };
                for k in 0..n {
                    self.l_hat[k] = wrap[k] + self.offsets[k] + laser_s[k];
                }
                let t0 = Instant::now();
                let x0 = self.x_hat.unwrap_or(*x_d);
                let sol = match self.fk.solve(&self.l_hat, &x0) {
                    Ok(s) => s,
                    Err(_) => {
                        self.timing.cold_starts += 1;
                        self.fk.solve_cold(&self.l_hat).map_err(|e| {
                            e.inside(format_args!(
                                "DCLM cycle {} at t = {t} s",
                                self.timing.cycles + 1
                            ))
                        })?
                    }
                };
                self.fk.lengths(&sol.pose, &mut self.l_hat_prime)?;
                let ns = t0.elapsed().as_nanos() as u64;
                self.timing.cycles += 1;
                self.timing.total_ns += ns;
                self.timing.max_ns = self.timing.max_ns.max(ns);
                self.timing.iterations += u64::from(sol.iterations);
                self.x_hat = Some(sol.pose);
                for k in 0..n {
                    self.delta[k] = lref[k] - self.l_hat_prime[k];
                }
                self.pending = Some(t + self.cfg.latency);
                self.next_snapshot += self.cfg.cycle;
                if self.next_snapshot < t {
                    self.next_snapshot = t + self.cfg.cycle;
                }
            } else if self.cfg.filter_reference {
                self.lpf_ref.update(&self.l_d, dt);
                self.lpf_wrap.update(&self.wrap, dt);
            }
            let s = ((t - self.blend_start) / self.cfg.blend).clamp(0.0, 1.0);
            for k in 0..n {
                self.u_now[k] = self.u_from[k] + s * (self.u_to[k] - self.u_from[k]);
            }
        }
        for k in 0..n {
            self.command[k] = self.l_d[k] + self.u_now[k];
        }
        Ok(&self.command)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::StandardController;

    fn robot() -> Robot {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/ipanema3.toml"
        ))
        .unwrap()
    }

    /// A toy plant: every true geometric length is the command plus a constant
    /// stretch. The lasers read true straight lengths minus the offset.
    fn laser_of(robot: &Robot, x: &PoseVector, stretch: f64) -> Vec<f64> {
        let frame = PoseFrame::new(x);
        robot
            .cables()
            .iter()
            .map(|c| {
                c.evaluate(&frame).unwrap().0.straight_length + stretch
                    - c.sensors.laser.as_ref().unwrap().offset
            })
            .collect()
    }

    #[test]
    fn a_new_correction_is_blended_in_linearly_over_one_second() {
        let r = robot();
        let mut c = DclmController::new(&r, DclmConfig::paper()).unwrap();
        let x = PoseVector::zeros();
        // The lasers see every cable 2 mm longer than commanded (a stretched machine
        // that does not respond to the command: open loop, one correction).
        let laser = laser_of(&r, &x, 2e-3);
        c.enable(0.0);
        let mut u = Vec::new();
        for k in 0..=3000 {
            let t = k as f64 * 1e-3;
            c.tick(t, &x, &laser).unwrap();
            u.push(c.correction()[0]);
        }
        // Nothing before the FK's 1.7 s processing time.
        assert_eq!(u[1699], 0.0);
        // The deviation is consistent (a uniform 2 mm on every cable is a pose
        // change), so u ramps to K_I * delta, linearly over 1 s.
        let full = u[2700];
        let d = c.deviation()[0];
        assert!((full - 0.4 * d).abs() < 1e-12 && d < -2e-4, "{full} {d}");
        assert!((u[2200] - 0.5 * full).abs() < 1e-3 * full.abs());
        assert!((u[1950] - 0.25 * full).abs() < 1e-3 * full.abs());
        // Monotone ramp.
        assert!(u[1700..2700].windows(2).all(|w| w[1] <= w[0] + 1e-15));
    }

    #[test]
    fn the_integrator_converges_on_a_static_pose_and_the_sign_drives_the_true_length_to_l_d() {
        // A plant whose geometric lengths are the command plus a pose-consistent
        // stretch: the platform sits at x_true, the winches pay out l_d + u, and
        // the true pose moves by the FK of the correction. Here: lengths =
        // command + s(x), s fixed (2 mm uniform): the correction must reach -2 mm.
        let r = robot();
        let x_d = PoseVector::new(0.3, -0.2, 0.0, 0.0, 0.0, 0.0);
        let mut c = DclmController::new(&r, DclmConfig::paper()).unwrap();
        let mut fk = ForwardKinematics::new(&r, LengthModel::Pulley).unwrap();
        c.enable(0.0);
        let mut cmd = vec![0.0; 8];
        StandardController::new(&r, LengthModel::Pulley)
            .command(&x_d, &mut cmd)
            .unwrap();
        // The stretch the machine adds: what a 5 mm sag of the platform needs
        // (a pose-consistent stretch, so the correction must undo it exactly).
        let mut l_d = vec![0.0; 8];
        model_lengths(&r, LengthModel::Pulley, &x_d, &mut l_d).unwrap();
        let mut sag = x_d;
        sag[2] -= 5e-3;
        let mut l_sag = vec![0.0; 8];
        model_lengths(&r, LengthModel::Pulley, &sag, &mut l_sag).unwrap();
        let stretch: Vec<f64> = (0..8).map(|k| l_sag[k] - l_d[k]).collect();
        let mut x_true = x_d;
        let mut first = None;
        for k in 0..=40_000 {
            let t = k as f64 * 1e-3;
            if k % 50 == 0 {
                let l_true: Vec<f64> = (0..8).map(|i| cmd[i] + stretch[i]).collect();
                x_true = fk.solve(&l_true, &x_true).unwrap().pose;
                first.get_or_insert((x_true - x_d).fixed_rows::<3>(0).norm());
            }
            let laser = laser_of(&r, &x_true, 0.0);
            cmd = c.tick(t, &x_d, &laser).unwrap().to_vec();
        }
        // Open loop the platform sits 5 mm low; the loop removes it.
        assert!((first.unwrap() - 5e-3).abs() < 1e-6);
        let e = (x_true - x_d).fixed_rows::<3>(0).norm();
        assert!(e < 1e-6, "position error {e} m");
        // The true geometric lengths (those of the true pose) reach l_d ...
        let mut l_true = vec![0.0; 8];
        model_lengths(&r, LengthModel::Pulley, &x_true, &mut l_true).unwrap();
        for k in 0..8 {
            assert!(
                (l_true[k] - l_d[k]).abs() < 1e-6,
                "cable {}: {}",
                k + 1,
                l_true[k] - l_d[k]
            );
        }
        // ... because u reels in exactly the stretch (sign: u = -stretch).
        for k in 0..8 {
            assert!(
                (c.correction()[k] + stretch[k]).abs() < 1e-6,
                "{:?} {stretch:?}",
                c.correction()
            );
        }
    }

    #[test]
    fn bad_inputs_are_refused_with_a_location() {
        let r = robot();
        let mut cfg = DclmConfig::paper();
        cfg.latency = 2.0;
        assert!(DclmController::new(&r, cfg).is_err());
        cfg = DclmConfig::paper();
        cfg.gain = -1.0;
        assert!(
            DclmController::new(&r, cfg)
                .unwrap_err()
                .message
                .contains("gain")
        );
        let mut c = DclmController::new(&r, DclmConfig::realtime()).unwrap();
        let x = PoseVector::zeros();
        let mut l = laser_of(&r, &x, 0.0);
        l[4] = f64::NAN;
        let e = c.tick(0.0, &x, &l).unwrap_err();
        assert!(e.location.to_string().contains("cable 5"), "{e}");
        assert!(c.tick(0.0, &x, &l[..3]).is_err());
        assert!(c.calibrate_offsets(&x, &[0.0; 2]).is_err());
    }

    #[test]
    fn offsets_calibrated_at_home_absorb_a_constant_laser_bias() {
        let r = robot();
        let mut c = DclmController::new(&r, DclmConfig::realtime()).unwrap();
        let home = r.home().to_vector();
        let bias = 2.7e-3;
        let laser = laser_of(&r, &home, bias);
        c.calibrate_offsets(&home, &laser).unwrap();
        for (k, cab) in r.cables().iter().enumerate() {
            let o = cab.sensors.laser.as_ref().unwrap().offset;
            assert!((c.offsets()[k] - (o - bias)).abs() < 1e-12);
        }
        // Away from home the biased lasers give the true lengths through Eq. 2.
        let x = PoseVector::new(0.8, 0.5, 0.0, 0.0, 0.0, 0.0);
        c.enable(0.0);
        c.tick(0.0, &x, &laser_of(&r, &x, bias)).unwrap();
        let mut l = vec![0.0; 8];
        model_lengths(&r, LengthModel::Pulley, &x, &mut l).unwrap();
        for k in 0..8 {
            assert!((c.laser_lengths()[k] - l[k]).abs() < 1e-9);
        }
        assert!(c.deviation().iter().all(|d| d.abs() < 1e-9));
    }
}
