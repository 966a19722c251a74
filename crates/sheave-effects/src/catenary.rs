//! Irvine's elastic catenary: a cable of unstretched length `L0`, axial stiffness
//! `EA` and weight `w` per unstretched length, hanging in a vertical plane.
//!
//! With the lower end `o` at the origin and the upper end at horizontal span `x` and
//! vertical span `z` (`z` may be negative: then the "upper" end is lower; the formulas
//! hold for either sign), `H` the horizontal and `V` the vertical force the upper
//! support exerts on the cable (pulling it away from the lower end and up), and
//! `W = w L0`:
//!
//! ```text
//! x = H L0/EA + (H/w) (asinh(V/H) - asinh((V - W)/H))
//! z = V L0/EA - W L0/(2 EA) + (1/w) (sqrt(H^2 + V^2) - sqrt(H^2 + (V - W)^2))
//! ```
//!
//! (Irvine, *Cable Structures*, 1981; the issue's formula.) At the lower end the cable
//! pulls its support with `(H, V - W)` along the cable (towards the upper end); at the
//! upper end with `(-H, -V)`.

/// Below this ratio `W / |T|` the catenary is evaluated by its straight-cable limit,
/// which is exact to `O((W/T)^2)`. Assumed: 1e-7 keeps the round-off of the closed
/// form (about `eps T / W`) and the truncation both below 1e-9 relative.
pub const STRAIGHT_LIMIT: f64 = 1e-7;

/// Parameters of one elastic catenary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Catenary {
    /// Unstretched length (m).
    pub length: f64,
    /// Axial stiffness EA (N); `f64::INFINITY` for an inextensible cable.
    pub stiffness: f64,
    /// Weight per unstretched length (N/m), >= 0.
    pub weight: f64,
}

/// Spans and their derivatives at given end forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spans {
    /// Horizontal span (m).
    pub x: f64,
    /// Vertical span (m).
    pub z: f64,
    /// Flexibility matrix `[[dx/dH, dx/dV], [dz/dH, dz/dV]]` (m/N), symmetric.
    pub flexibility: [[f64; 2]; 2],
}

/// Why a catenary could not be solved.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CatenaryError {
    /// Non-physical inputs.
    #[error(
        "invalid catenary input (length {length} m, span ({x}, {z}) m): give a positive length and a positive horizontal span"
    )]
    Invalid {
        /// Unstretched length.
        length: f64,
        /// Horizontal span.
        x: f64,
        /// Vertical span.
        z: f64,
    },
    /// Newton's method did not converge.
    #[error(
        "the elastic catenary did not converge for span ({x:.4}, {z:.4}) m and unstretched length {length:.4} m"
    )]
    NoConvergence {
        /// Unstretched length.
        length: f64,
        /// Horizontal span.
        x: f64,
        /// Vertical span.
        z: f64,
    },
}

impl Catenary {
    /// The spans (and flexibility) produced by end forces `H > 0`, `V`.
    pub fn spans(&self, h: f64, v: f64) -> Spans {
        let l = self.length;
        let c = if self.stiffness.is_finite() {
            l / self.stiffness
        } else {
            0.0
        };
        let w = self.weight;
        let wt = w * l;
        let t_top = h.hypot(v);
        let t_bot = h.hypot(v - wt);
        if wt <= STRAIGHT_LIMIT * t_top.max(t_bot) {
            // Straight elastic cable carrying the mean force (H, V - W/2).
            let vm = v - 0.5 * wt;
            let t = h.hypot(vm);
            let x = h * (c + l / t);
            let z = vm * (c + l / t);
            let a = l / (t * t * t);
            return Spans {
                x,
                z,
                flexibility: [
                    [c + l / t - h * h * a, -h * vm * a],
                    [-h * vm * a, c + l / t - vm * vm * a],
                ],
            };
        }
        let x = h * c + (h / w) * ((v / h).asinh() - ((v - wt) / h).asinh());
        let z = v * c - wt * c / 2.0 + (t_top - t_bot) / w;
        let dxdh =
            c + ((v / h).asinh() - ((v - wt) / h).asinh()) / w - (v / t_top - (v - wt) / t_bot) / w;
        let dxdv = (h / w) * (1.0 / t_top - 1.0 / t_bot);
        let dzdv = c + (v / t_top - (v - wt) / t_bot) / w;
        Spans {
            x,
            z,
            flexibility: [[dxdh, dxdv], [dxdv, dzdv]],
        }
    }

    /// A starting guess of `(H, V)` for spans `(x, z)`: the straight elastic cable when
    /// the chord is longer than the cable, otherwise Peyrot and Goulois' inextensible
    /// estimate.
    pub fn guess(&self, x: f64, z: f64) -> (f64, f64) {
        let chord = x.hypot(z);
        let w = self.weight;
        let wt = w * self.length;
        if chord > self.length && self.stiffness.is_finite() {
            let t = self.stiffness * (chord - self.length) / self.length + 0.5 * wt;
            return (t * x / chord, t * z / chord + 0.5 * wt);
        }
        let r = (self.length * self.length - z * z) / (x * x);
        let lambda = if r > 1.0 {
            (3.0 * (r - 1.0)).sqrt().max(1e-3)
        } else {
            0.2
        };
        let h = (w * x / (2.0 * lambda)).max(1e-9);
        let v = 0.5 * w * (z / lambda.tanh() + self.length);
        (h, v)
    }

    /// Solves for the end forces `(H, V)` that produce spans `(x, z)`, starting from
    /// `start` (or [`Catenary::guess`]). Returns `(H, V, spans at the solution)`.
    pub fn solve(
        &self,
        x: f64,
        z: f64,
        start: Option<(f64, f64)>,
    ) -> Result<(f64, f64, Spans), CatenaryError> {
        if !(self.length > 0.0 && x > 0.0 && x.is_finite() && z.is_finite() && self.weight >= 0.0) {
            return Err(CatenaryError::Invalid {
                length: self.length,
                x,
                z,
            });
        }
        let (mut h, mut v) = start
            .filter(|s| s.0 > 0.0 && s.0.is_finite() && s.1.is_finite())
            .unwrap_or_else(|| self.guess(x, z));
        let scale = x.hypot(z);
        let mut sp = self.spans(h, v);
        for _ in 0..100 {
            let (ex, ez) = (sp.x - x, sp.z - z);
            let err = ex.hypot(ez);
            if err <= 1e-12 * scale {
                return Ok((h, v, sp));
            }
            let [[a, b], [c, d]] = sp.flexibility;
            let det = a * d - b * c;
            if !(det.is_finite() && det.abs() > 0.0) {
                break;
            }
            let dh = -(d * ex - b * ez) / det;
            let dv = -(-c * ex + a * ez) / det;
            // Damped step: keep H positive and make the span error decrease.
            let mut step = 1.0;
            loop {
                let hn = h + step * dh;
                if hn > 0.0 {
                    let spn = self.spans(hn, v + step * dv);
                    let errn = (spn.x - x).hypot(spn.z - z);
                    if errn < err || step < 1e-6 {
                        h = hn;
                        v += step * dv;
                        sp = spn;
                        break;
                    }
                }
                step *= 0.5;
                if step < 1e-12 {
                    return Err(CatenaryError::NoConvergence {
                        length: self.length,
                        x,
                        z,
                    });
                }
            }
        }
        let err = (sp.x - x).hypot(sp.z - z);
        if err <= 1e-9 * scale {
            Ok((h, v, sp))
        } else {
            Err(CatenaryError::NoConvergence {
                length: self.length,
                x,
                z,
            })
        }
    }
}

/// Integrates the elastic cable's equilibrium equations from the lower end along the
/// unstretched arc coordinate `s` with classical Runge-Kutta (`steps` steps), for end
/// forces `(H, V)` at the upper end. Returns the position `(x, z)` of the upper end.
///
/// The equations: the tension vector at `s` is `(H, V - W + w s)`; with tension
/// magnitude `T`, `dx/ds = (H/T)(1 + T/EA)` and `dz/ds = ((V - W + w s)/T)(1 + T/EA)`.
/// This is the independent check of the closed form.
pub fn integrate(cat: &Catenary, h: f64, v: f64, steps: usize) -> (f64, f64) {
    let l = cat.length;
    let w = cat.weight;
    let c = if cat.stiffness.is_finite() {
        1.0 / cat.stiffness
    } else {
        0.0
    };
    let f = |s: f64| {
        let vs = v - w * l + w * s;
        let t = h.hypot(vs);
        let k = 1.0 / t + c;
        (h * k, vs * k)
    };
    let ds = l / steps as f64;
    let (mut x, mut z) = (0.0, 0.0);
    for i in 0..steps {
        let s = i as f64 * ds;
        let k1 = f(s);
        let k2 = f(s + 0.5 * ds);
        let k4 = f(s + ds);
        // dx/ds does not depend on (x, z), so RK4 reduces to Simpson's rule.
        x += ds / 6.0 * (k1.0 + 4.0 * k2.0 + k4.0);
        z += ds / 6.0 * (k1.1 + 4.0 * k2.1 + k4.1);
    }
    (x, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_matches_numerical_integration() {
        for &(l, ea, w, h, v) in &[
            (2.0, 1e5, 0.03, 40.0, 60.0),
            (9.0, 6e5, 0.23, 800.0, 300.0),
            (5.0, 1e4, 2.0, 3.0, 4.0), // heavy, slack: large sag
            (5.0, f64::INFINITY, 2.0, 3.0, -2.0),
        ] {
            let cat = Catenary {
                length: l,
                stiffness: ea,
                weight: w,
            };
            let sp = cat.spans(h, v);
            let (xi, zi) = integrate(&cat, h, v, 20_000);
            assert!((sp.x - xi).abs() < 1e-9 * l, "x {} vs {}", sp.x, xi);
            assert!((sp.z - zi).abs() < 1e-9 * l, "z {} vs {}", sp.z, zi);
        }
    }

    #[test]
    fn flexibility_matches_finite_differences() {
        let cat = Catenary {
            length: 3.0,
            stiffness: 1e5,
            weight: 0.5,
        };
        let (h, v) = (20.0, 15.0);
        let sp = cat.spans(h, v);
        let e = 1e-5;
        let (p, m) = (cat.spans(h + e, v), cat.spans(h - e, v));
        assert!(((p.x - m.x) / (2.0 * e) - sp.flexibility[0][0]).abs() < 1e-8);
        assert!(((p.z - m.z) / (2.0 * e) - sp.flexibility[1][0]).abs() < 1e-8);
        let (p, m) = (cat.spans(h, v + e), cat.spans(h, v - e));
        assert!(((p.x - m.x) / (2.0 * e) - sp.flexibility[0][1]).abs() < 1e-8);
        assert!(((p.z - m.z) / (2.0 * e) - sp.flexibility[1][1]).abs() < 1e-8);
    }

    #[test]
    fn solve_inverts_spans_and_sag_vanishes_with_weight() {
        let (x, z): (f64, f64) = (1.2, 1.5);
        let chord = x.hypot(z);
        let mut last_sag = f64::INFINITY;
        for &w in &[1.0, 0.1, 0.01, 1e-4, 1e-8, 0.0] {
            let cat = Catenary {
                length: chord * (1.0 - 1e-3),
                stiffness: 1e5,
                weight: w,
            };
            let (h, v, sp) = cat.solve(x, z, None).unwrap();
            assert!((sp.x - x).abs() < 1e-10 && (sp.z - z).abs() < 1e-10);
            // Deviation of the upper-end force direction from the chord: the sag angle.
            let sag = (v / h - z / x).abs();
            assert!(sag <= last_sag + 1e-12, "sag must shrink with w");
            last_sag = sag;
            if w == 0.0 {
                assert!(sag < 1e-12);
                // Straight elastic cable: T = EA (chord - L0)/L0.
                let t = h.hypot(v);
                assert!((t - 1e5 * 1e-3 / (1.0 - 1e-3)).abs() < 1e-6, "T = {t}");
            }
        }
        assert!(last_sag < 1e-9);
    }
}
