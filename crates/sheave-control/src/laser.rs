//! The DCLM laser: the SICK DL50-P2228 distance sensor (the DCLM paper's Table 2) and
//! the first-order low-pass filter LPF1 of its Fig. 3.
//!
//! The simulator already produces the *exact* laser distance of each cable
//! (`laser_<i>` = straight segment `|a - b|` of the true machine minus the robot
//! file's `[cable.laser] offset`; with a `latency` or `tension_noise` effect on the
//! `laser` group it also delays or perturbs it). [`Dl50`] turns that exact distance
//! into what the DL50 reports: a per-sensor bias, white repeatability noise, a new
//! output every 2.5 ms, and sample-and-hold when the 1 ms controller reads it.
//! It does not duplicate the geometry: it is fed the simulator's `laser_<i>` column.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use sheave_model::Error;
use sheave_model::Robot;

/// DL50 accuracy (bias bound) for distances up to [`DL50_NEAR_RANGE`] (m): +-5 mm
/// (DCLM paper, Table 2). The robot file's `laser.accuracy` gives the far-range bound.
pub const DL50_ACCURACY_NEAR: f64 = 5.0e-3;
/// Distance (m) up to which [`DL50_ACCURACY_NEAR`] applies: 4 m (Table 2).
pub const DL50_NEAR_RANGE: f64 = 4.0;
/// Measuring range with reflector foil (m): 200 mm ... 50,000 mm (Table 2).
pub const DL50_RANGE: [f64; 2] = [0.2, 50.0];

/// How the DL50's systematic error depends on the distance `d`; `bound(d)` is the
/// datasheet accuracy (5 mm up to 4 m, the robot file's `laser.accuracy` beyond).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LaserBias {
    /// `bound(d) c_i`, `c_i` uniform in [-1, 1] per sensor: a constant offset (within a
    /// band), entirely absorbed by the home-pose offsets.
    Constant,
    /// `bound(d) (c_i / 2 + sin(2 pi d / wavelength + phi_i) / 2)`, `c_i` uniform in
    /// [-1, 1], `phi_i` uniform: half constant, half a smooth error along the distance
    /// (*assumed*: a linearity error of the time-of-flight electronics; the wavelength
    /// is assumed, 2 m in the reproduction), never beyond the datasheet bound.
    Varying {
        /// Period of the distance-dependent part (m).
        wavelength: f64,
    },
    /// No systematic error.
    None,
}

/// The SICK DL50-P2228 model, one sensor per cable.
///
/// - Repeatability: white Gaussian noise of the robot file's `laser.repeatability`
///   (0.25 mm, 1 sigma, "moving average set to slow") on every output.
/// - Accuracy: a systematic error per sensor within +-`bound(d)` (+-5 mm up to 4 m,
///   the robot file's +-3 mm beyond), see [`LaserBias`]. *Assumed*: the datasheet
///   gives a bound, not a distribution or its dependence on distance. A constant bias
///   is absorbed by the DCLM paper's offsets `l_off1 + l_off2`, which are set at the
///   home pose (see [`crate::DclmController::calibrate_offsets`]); the part that
///   varies with the distance is not, and is what limits the corrected accuracy.
/// - Output period: the robot file's `laser.period` (2.5 ms). A reading at time `t`
///   returns the newest output at or before `t` (sample-and-hold); each output samples
///   the distance handed to [`Dl50::read`] at the first read after its instant.
#[derive(Clone, Debug)]
pub struct Dl50 {
    repeatability: Vec<f64>,
    period: Vec<f64>,
    accuracy_far: Vec<f64>,
    constant: Vec<f64>,
    phase: Vec<f64>,
    bias: LaserBias,
    last_output: Vec<Option<i64>>,
    held: Vec<f64>,
    rng: ChaCha8Rng,
}

impl Dl50 {
    /// One DL50 per cable of `robot` (every cable needs a `[cable.laser]` table),
    /// biases and noise from random seed `seed`.
    pub fn new(robot: &Robot, seed: u64, bias: LaserBias) -> Result<Dl50, Error> {
        if let LaserBias::Varying { wavelength } = bias
            && !(wavelength.is_finite() && wavelength > 0.0)
        {
            return Err(Error::other(
                "DL50 bias model",
                format!("wavelength {wavelength} m is not a positive length"),
                "give the wavelength of the distance-dependent error in m (2 in the reproduction)",
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Stream 0x1a5e7 ("laser"): independent of the simulator's streams.
        rng.set_stream(0x1a5e7);
        let n = robot.cable_count();
        let mut rep = Vec::with_capacity(n);
        let mut period = Vec::with_capacity(n);
        let mut far = Vec::with_capacity(n);
        let mut constant = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        for c in robot.cables() {
            let Some(l) = &c.sensors.laser else {
                return Err(Error::other(
                    format!("robot `{}`, cable {}", robot.name(), c.index),
                    "the cable has no laser distance sensor",
                    "add a [cable.laser] table (offset, repeatability, accuracy, period) to every cable of the robot file",
                ));
            };
            // The robot file fixed the period (positive), the repeatability and the
            // accuracy (not negative) at load (docs/robots.md, plausible ranges).
            rep.push(l.repeatability);
            period.push(l.period);
            far.push(l.accuracy);
            constant.push(2.0 * rng.random::<f64>() - 1.0);
            phase.push(std::f64::consts::TAU * rng.random::<f64>());
        }
        Ok(Dl50 {
            repeatability: rep,
            period,
            accuracy_far: far,
            constant,
            phase,
            bias,
            last_output: vec![None; n],
            held: vec![0.0; n],
            rng,
        })
    }

    /// A sensor without bias (for tests and for isolating the noise).
    pub fn without_bias(mut self) -> Dl50 {
        self.bias = LaserBias::None;
        self
    }

    /// A sensor without repeatability noise.
    pub fn without_noise(mut self) -> Dl50 {
        self.repeatability.iter_mut().for_each(|b| *b = 0.0);
        self
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.held.len()
    }

    /// `true` without sensors.
    pub fn is_empty(&self) -> bool {
        self.held.is_empty()
    }

    /// The systematic error (m) of sensor `k` (0-based) at distance `distance` (m).
    pub fn bias(&self, k: usize, distance: f64) -> f64 {
        let bound = if distance <= DL50_NEAR_RANGE {
            DL50_ACCURACY_NEAR
        } else {
            self.accuracy_far[k]
        };
        match self.bias {
            LaserBias::None => 0.0,
            LaserBias::Constant => bound * self.constant[k],
            LaserBias::Varying { wavelength } => {
                let w = (std::f64::consts::TAU * distance / wavelength + self.phase[k]).sin();
                bound * 0.5 * (self.constant[k] + w)
            }
        }
    }

    /// Forgets the held outputs (the next read produces fresh ones).
    pub fn reset(&mut self) {
        self.last_output.iter_mut().for_each(|o| *o = None);
    }

    /// Reads every sensor at time `t` (s) given the exact distances (m, the
    /// simulator's `laser_<i>`), writing the reported distances to `out`.
    pub fn read(&mut self, t: f64, distance: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let n = self.len();
        if distance.len() != n || out.len() != n {
            return Err(Error::other(
                format!("laser read at t = {t} s"),
                format!(
                    "{} distances and {} outputs given for {n} sensors",
                    distance.len(),
                    out.len()
                ),
                "pass one distance and one output slot per cable",
            ));
        }
        if !t.is_finite() {
            return Err(Error::other(
                "laser read",
                format!("time {t} s is not finite"),
                "pass the simulator's time",
            ));
        }
        for k in 0..n {
            let d = distance[k];
            if !(DL50_RANGE[0]..=DL50_RANGE[1]).contains(&d) {
                return Err(Error::other(
                    format!("laser of cable {} at t = {t} s", k + 1),
                    format!(
                        "distance {d} m is outside the DL50's range {} ... {} m",
                        DL50_RANGE[0], DL50_RANGE[1]
                    ),
                    "keep the platform inside the workspace, or check the robot file's laser offset",
                ));
            }
            // Index of the newest output instant at or before t (1e-9 s slack against
            // round-off of t accumulated from 1 ms steps).
            let idx = ((t + 1e-9) / self.period[k]).floor() as i64;
            if self.last_output[k] != Some(idx) {
                let z: f64 = self.rng.sample(StandardNormal);
                self.held[k] = d + self.bias(k, d) + self.repeatability[k] * z;
                self.last_output[k] = Some(idx);
            }
            out[k] = self.held[k];
        }
        Ok(())
    }
}

/// First-order low-pass filter LPF1 of the DCLM paper's Fig. 3, one channel per cable:
/// `dy/dt = (x - y) / T`, discretised exactly for an input held over the step
/// (`y += (1 - exp(-dt/T)) (x - y)`). The first input initialises the state.
///
/// The paper does not give the time constant `T`; the reproduction uses 0.05 s
/// (*assumed*: it averages about 20 DL50 outputs, cutting the 0.25 mm repeatability to
/// about 0.04 mm, and lags a 0.1 m/s motion by 5 mm, which the real-time controller
/// compensates by filtering its reference the same way).
#[derive(Clone, Debug)]
pub struct Lpf1 {
    time_constant: f64,
    state: Vec<f64>,
    started: bool,
}

impl Lpf1 {
    /// A filter of `channels` channels with time constant `time_constant` (s, > 0).
    pub fn new(channels: usize, time_constant: f64) -> Result<Lpf1, Error> {
        if !(time_constant.is_finite() && time_constant > 0.0) {
            return Err(Error::other(
                "LPF1",
                format!("time constant {time_constant} s is not a positive time"),
                "give the time constant in s (0.05 in the reproduction)",
            ));
        }
        Ok(Lpf1 {
            time_constant,
            state: vec![0.0; channels],
            started: false,
        })
    }

    /// The time constant (s).
    pub fn time_constant(&self) -> f64 {
        self.time_constant
    }

    /// Filters one sample `x` (one value per channel) held over the step `dt` (s).
    pub fn update(&mut self, x: &[f64], dt: f64) -> &[f64] {
        if !self.started || x.len() != self.state.len() {
            self.state.clear();
            self.state.extend_from_slice(x);
            self.started = true;
            return &self.state;
        }
        let a = 1.0 - (-dt.max(0.0) / self.time_constant).exp();
        for (y, &v) in self.state.iter_mut().zip(x) {
            *y += a * (v - *y);
        }
        &self.state
    }

    /// Sets the state to `x` (no transient).
    pub fn reset_to(&mut self, x: &[f64]) {
        self.state.clear();
        self.state.extend_from_slice(x);
        self.started = true;
    }

    /// The filtered values.
    pub fn output(&self) -> &[f64] {
        &self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/ipanema3.toml"
        ))
        .unwrap()
    }

    #[test]
    fn dl50_holds_outputs_for_the_period_and_has_the_published_noise() {
        let r = robot();
        let mut s = Dl50::new(&r, 7, LaserBias::Constant)
            .unwrap()
            .without_bias();
        let d = vec![8.0; 8];
        let mut out = vec![0.0; 8];
        // Reads at 1 ms: a new output only every 2.5 ms.
        let mut changes = 0;
        let mut prev = [f64::NAN; 8];
        let mut samples = Vec::new();
        for k in 0..10_000 {
            let t = k as f64 * 1e-3;
            s.read(t, &d, &mut out).unwrap();
            if out[0] != prev[0] {
                changes += 1;
                samples.push(out[0] - 8.0);
            }
            prev.copy_from_slice(&out);
        }
        // 10 s / 2.5 ms = 4000 outputs.
        assert!((3999..=4001).contains(&changes), "{changes}");
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let std = (samples.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(mean.abs() < 3.0 * 2.5e-4 / n.sqrt() + 1e-12, "{mean}");
        assert!((std - 2.5e-4).abs() < 0.05 * 2.5e-4, "{std}");
    }

    #[test]
    fn dl50_bias_stays_in_the_datasheet_band_and_varies_only_if_asked() {
        let r = robot();
        let mut any_far = 0.0f64;
        for seed in 0..20 {
            for model in [LaserBias::Constant, LaserBias::Varying { wavelength: 2.0 }] {
                let s = Dl50::new(&r, seed, model).unwrap();
                for k in 0..8 {
                    for d in [0.5, 3.0, 3.9] {
                        assert!(s.bias(k, d).abs() <= 5e-3);
                    }
                    for d in [4.1, 8.0, 9.3, 12.0] {
                        assert!(s.bias(k, d).abs() <= 3e-3);
                        any_far = any_far.max(s.bias(k, d).abs());
                    }
                    let change = (s.bias(k, 8.0) - s.bias(k, 8.5)).abs();
                    if model == LaserBias::Constant {
                        assert_eq!(change, 0.0);
                    }
                }
            }
        }
        // Biases really are drawn (not all zero) and fill the band.
        assert!(any_far > 2.5e-3, "{any_far}");
        // The varying error changes by millimetres over half a wavelength.
        let s = Dl50::new(&r, 3, LaserBias::Varying { wavelength: 2.0 }).unwrap();
        let spread = (0..8)
            .map(|k| (s.bias(k, 8.0) - s.bias(k, 9.0)).abs())
            .fold(0.0, f64::max);
        assert!(spread > 1e-3, "{spread}");
        assert!(Dl50::new(&r, 3, LaserBias::Varying { wavelength: 0.0 }).is_err());
        assert_eq!(Dl50::new(&r, 3, LaserBias::None).unwrap().bias(0, 8.0), 0.0);
    }

    #[test]
    fn dl50_refuses_out_of_range_distances() {
        let r = robot();
        let mut s = Dl50::new(&r, 1, LaserBias::Constant).unwrap();
        let mut out = vec![0.0; 8];
        let mut d = vec![8.0; 8];
        d[3] = 0.1;
        let e = s.read(0.0, &d, &mut out).unwrap_err();
        assert!(e.location.to_string().contains("cable 4"), "{e}");
        assert!(s.read(0.0, &[1.0; 3], &mut out).is_err());
    }

    #[test]
    fn lpf1_step_response_is_first_order() {
        let mut f = Lpf1::new(1, 0.05).unwrap();
        f.update(&[0.0], 1e-3);
        let mut y = 0.0;
        for _ in 0..50 {
            y = f.update(&[1.0], 1e-3)[0];
        }
        // After one time constant: 1 - 1/e.
        assert!((y - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{y}");
        assert!(Lpf1::new(1, 0.0).is_err());
        assert!(Lpf1::new(1, f64::NAN).is_err());
    }
}
