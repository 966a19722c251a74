//! The strain law of one cable, shared by the simulator's statics and the estimator's
//! effect-aware length model (`docs/simulator.md`, section "Cables").

/// Strain law of one cable: `eps(tau) = tau/EA + toe_strain (1 - exp(-tau/toe_tension))`.
///
/// The first term is linear elasticity; the second, optional, is the *toe region* of
/// fibre ropes (fibres straightening at low load: softer at low tension). With
/// `stiffness = inf` and `toe_strain = 0` the cable is inextensible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableLaw {
    /// EA (N); `f64::INFINITY` for an inextensible cable.
    pub stiffness: f64,
    /// Extra strain of the toe region (-), 0 for a linear cable.
    pub toe_strain: f64,
    /// Tension over which the toe region settles (N), > 0 when `toe_strain > 0`.
    pub toe_tension: f64,
}

impl CableLaw {
    /// An inextensible cable.
    pub const RIGID: CableLaw = CableLaw {
        stiffness: f64::INFINITY,
        toe_strain: 0.0,
        toe_tension: 1.0,
    };

    /// A linear elastic cable of axial stiffness `ea` (N).
    pub fn linear(ea: f64) -> Self {
        CableLaw {
            stiffness: ea,
            toe_strain: 0.0,
            toe_tension: 1.0,
        }
    }

    /// `true` for an inextensible cable.
    pub fn is_rigid(&self) -> bool {
        !self.stiffness.is_finite() && self.toe_strain == 0.0
    }

    /// Strain at tension `tau >= 0`.
    pub fn strain(&self, tau: f64) -> f64 {
        let lin = if self.stiffness.is_finite() {
            tau / self.stiffness
        } else {
            0.0
        };
        if self.toe_strain > 0.0 {
            lin + self.toe_strain * (1.0 - (-tau / self.toe_tension).exp())
        } else {
            lin
        }
    }

    /// `d eps / d tau` (1/N).
    pub fn compliance(&self, tau: f64) -> f64 {
        let lin = if self.stiffness.is_finite() {
            1.0 / self.stiffness
        } else {
            0.0
        };
        if self.toe_strain > 0.0 {
            lin + self.toe_strain / self.toe_tension * (-tau / self.toe_tension).exp()
        } else {
            lin
        }
    }

    /// Elastic energy per unit unstretched length at tension `tau` (J/m):
    /// `int_0^eps tau deps = tau eps - int_0^tau eps(t) dt`.
    pub fn energy_density(&self, tau: f64) -> f64 {
        let lin = if self.stiffness.is_finite() {
            tau * tau / (2.0 * self.stiffness)
        } else {
            0.0
        };
        let toe = if self.toe_strain > 0.0 {
            self.toe_strain * (tau - self.toe_tension * (1.0 - (-tau / self.toe_tension).exp()))
        } else {
            0.0
        };
        tau * self.strain(tau) - lin - toe
    }

    /// The tension at strain `eps` (0 for `eps <= 0`); the inverse of [`CableLaw::strain`].
    /// Infinite for an inextensible cable stretched by any positive strain.
    pub fn tension(&self, eps: f64) -> f64 {
        if eps <= 0.0 {
            return 0.0;
        }
        if self.is_rigid() {
            return f64::INFINITY;
        }
        if self.toe_strain == 0.0 {
            return eps * self.stiffness;
        }
        // Monotone increasing strain law: Newton from the stiff-branch estimate.
        let mut t = if self.stiffness.is_finite() {
            ((eps - self.toe_strain) * self.stiffness).max(0.0)
        } else {
            0.0
        };
        for _ in 0..60 {
            let f = self.strain(t) - eps;
            let d = self.compliance(t);
            let next = (t - f / d).max(0.5 * t);
            if (next - t).abs() <= 1e-13 * (1.0 + t) {
                return next;
            }
            t = next;
        }
        t
    }
}
