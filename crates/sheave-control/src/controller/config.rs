//! The DCLM controller's parameters and its FK timing figures.

use crate::fk::LengthModel;
use serde::{Deserialize, Serialize};
use sheave_model::Error;

/// Parameters of the DCLM correction controller. All SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DclmConfig {
    /// Integrator gain `K_I` per correction cycle (-) (paper: 0.4, heuristic).
    pub gain: f64,
    /// Correction cycle period (s) (paper: 1.7 s).
    pub cycle: f64,
    /// Delay from snapshot to correction available (s), at most `cycle` (paper: the
    /// FK's 1.7 s processing time).
    pub latency: f64,
    /// Blending time of each new correction (s) (paper: 1 s).
    pub blend: f64,
    /// Controller tick (s): LPF1 and Eq. 2 are evaluated this often (paper: 1 ms).
    pub tick: f64,
    /// LPF1 time constant (s) (not published; 0.05 s assumed, see [`Lpf1`](crate::laser::Lpf1)).
    pub lpf_time_constant: f64,
    /// Kinematic model of FK and IK (paper: pulley).
    pub model: LengthModel,
    /// Pass `l_d` and `beta_d r` through the same LPF1 as the lasers before comparing
    /// (not in the paper, whose poses are static: there it changes nothing at rest).
    /// For a moving reference it removes the filter's lag from `delta_l`.
    pub filter_reference: bool,
}

impl DclmConfig {
    /// The paper's controller: K_I = 0.4 every 1.7 s, corrections available 1.7 s
    /// after their snapshot and blended over 1 s; 1 ms ticks; pulley model.
    pub fn paper() -> DclmConfig {
        DclmConfig {
            gain: 0.4,
            cycle: 1.7,
            latency: 1.7,
            blend: 1.0,
            tick: 1e-3,
            lpf_time_constant: 0.05,
            model: LengthModel::Pulley,
            filter_reference: false,
        }
    }

    /// The real-time controller sheave's microsecond FK allows: a correction every
    /// 1 ms, available one tick later, applied at once (the 1 s blend smoothed the
    /// paper's 1.7 s steps; with 1 ms steps the integrator is smooth by itself).
    /// `K_I = 0.01` per 1 ms is an integral rate of 10 1/s (*assumed*: the paper's
    /// rate is 0.4 / 1.7 s = 0.24 1/s; 10 1/s keeps a phase margin above 60 deg with
    /// the 0.05 s LPF1 and the 1 ms delay, and follows a 0.1 m/s motion's stretch).
    pub fn realtime() -> DclmConfig {
        DclmConfig {
            gain: 0.01,
            cycle: 1e-3,
            latency: 1e-3,
            blend: 1e-3,
            tick: 1e-3,
            lpf_time_constant: 0.05,
            model: LengthModel::Pulley,
            filter_reference: true,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = |v: f64, name: &str, hint: &str| -> Result<(), Error> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::other(
                    "DCLM controller configuration",
                    format!("`{name}` = {v} must be positive and finite"),
                    hint.to_string(),
                ))
            }
        };
        pos(self.gain, "gain", "the paper uses K_I = 0.4")?;
        pos(
            self.cycle,
            "cycle",
            "give the cycle in s (1.7 in the paper, 1e-3 real-time)",
        )?;
        pos(
            self.latency,
            "latency",
            "give the latency in s (at most the cycle)",
        )?;
        pos(
            self.blend,
            "blend",
            "give the blending time in s (1 in the paper)",
        )?;
        pos(self.tick, "tick", "give the tick in s (1e-3)")?;
        pos(
            self.lpf_time_constant,
            "lpf_time_constant",
            "give LPF1's time constant in s",
        )?;
        if self.latency > self.cycle * (1.0 + 1e-9) || self.tick > self.cycle * (1.0 + 1e-9) {
            return Err(Error::other(
                "DCLM controller configuration",
                format!(
                    "latency {} s and tick {} s must not exceed the cycle {} s",
                    self.latency, self.tick, self.cycle
                ),
                "one correction is in flight at a time: shorten the latency or lengthen the cycle",
            ));
        }
        if self.gain >= 2.0 {
            return Err(Error::other(
                "DCLM controller configuration",
                format!("gain K_I = {} makes the integrator unstable", self.gain),
                "use 0 < K_I < 1 (the paper: 0.4)",
            ));
        }
        Ok(())
    }
}

/// FK timing figures of the controller (wall clock, FK + IK per correction cycle).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FkTiming {
    /// Correction cycles run.
    pub cycles: u64,
    /// Cycles whose warm start failed and that needed the cold start.
    pub cold_starts: u64,
    /// Total time (ns).
    pub total_ns: u64,
    /// Longest cycle (ns).
    pub max_ns: u64,
    /// Total FK iterations.
    pub iterations: u64,
}

impl FkTiming {
    /// Mean time per cycle (us).
    pub fn mean_us(&self) -> f64 {
        if self.cycles == 0 {
            0.0
        } else {
            self.total_ns as f64 / self.cycles as f64 / 1e3
        }
    }
    /// Longest cycle (us).
    pub fn max_us(&self) -> f64 {
        self.max_ns as f64 / 1e3
    }
}
