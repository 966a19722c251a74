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
//! (Irvine, *Cable Structures*, 1981.) At the lower end the cable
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

/// The unstretched length of a sagging cable found from its span and one end's
/// tension, with its derivatives: the measurement side of the `sag` effect (an
/// encoder pays out unstretched length; a load cell reads one end's tension).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SagLength {
    /// Unstretched length `L0` of the free span (m).
    pub length: f64,
    /// `dL0/dx` (horizontal span).
    pub d_x: f64,
    /// `dL0/dz` (vertical span, upper end above the lower).
    pub d_z: f64,
    /// `dL0/dT` (the measured end's tension, m/N).
    pub d_tension: f64,
    /// `dL0/dc` (compliance `c = 1/EA`, m N).
    pub d_compliance: f64,
    /// `dL0/dw` (weight per unstretched length, m^2/N).
    pub d_weight: f64,
}

/// Solves Irvine's catenary for the end forces `(H, V)` and the unstretched length
/// `L0` that span `(x, z)` (`x > 0`, `z >= 0` the rise of the upper end) with tension
/// `tension` at the lower end (`at_lower`) or at the upper end, compliance
/// `compliance = 1/EA` (1/N, 0 for inextensible) and weight `weight` per unstretched
/// length (N/m). Newton on the three equations (spans and end tension) from the
/// straight cable; derivatives by the implicit-function theorem. Below
/// [`STRAIGHT_LIMIT`] (`W/T`) the straight elastic cable is used (exact to
/// `O((W/T)^2)`, derivative in `w` zero there).
pub fn sag_length(
    x: f64,
    z: f64,
    tension: f64,
    at_lower: bool,
    compliance: f64,
    weight: f64,
) -> Result<SagLength, CatenaryError> {
    let chord = x.hypot(z);
    if !(x > 0.0 && z >= 0.0 && chord.is_finite() && tension > 0.0 && tension.is_finite()) {
        return Err(CatenaryError::Invalid {
            length: f64::NAN,
            x,
            z,
        });
    }
    let c = compliance;
    let w = weight;
    let straight = || {
        let l = chord / (1.0 + c * tension);
        let f = 1.0 / (1.0 + c * tension);
        SagLength {
            length: l,
            d_x: f * x / chord,
            d_z: f * z / chord,
            d_tension: -l * c * f,
            d_compliance: -l * tension * f,
            d_weight: 0.0,
        }
    };
    if w * chord <= STRAIGHT_LIMIT * tension {
        return Ok(straight());
    }
    // Unknowns (H, V, L); V is the upper end's vertical force, W = w L.
    let mut l = chord / (1.0 + c * tension);
    let mut h = tension * x / chord;
    let mut v = tension * z / chord + if at_lower { w * l } else { 0.0 };
    let eval = |h: f64, v: f64, l: f64| {
        let wt = w * l;
        let tu = h.hypot(v);
        let tl = h.hypot(v - wt);
        let asd = (v / h).asinh() - ((v - wt) / h).asinh();
        let fx = h * l * c + (h / w) * asd;
        let fz = v * l * c - wt * l * c / 2.0 + (tu - tl) / w;
        let ft = if at_lower { tl } else { tu };
        // Jacobian rows d/d(H, V, L) and columns d/d(c, w).
        let jx = [
            l * c + asd / w - (v / tu - (v - wt) / tl) / w,
            (h / w) * (1.0 / tu - 1.0 / tl),
            h * c + h / tl,
        ];
        let jz = [
            (h / tu - h / tl) / w,
            l * c + (v / tu - (v - wt) / tl) / w,
            v * c - wt * c + (v - wt) / tl,
        ];
        let jt = if at_lower {
            [h / tl, (v - wt) / tl, -(v - wt) * w / tl]
        } else {
            [h / tu, v / tu, 0.0]
        };
        let px = [h * l, -(fx - h * l * c) / w + l * h / (w * tl)];
        let pz = [
            v * l - wt * l / 2.0,
            -l * l * c / 2.0 - (tu - tl) / (w * w) + (v - wt) * l / (w * tl),
        ];
        let pt = if at_lower {
            [0.0, -(v - wt) * l / tl]
        } else {
            [0.0, 0.0]
        };
        (
            [fx - x, fz - z, ft - tension],
            nalgebra::Matrix3::new(
                jx[0], jx[1], jx[2], jz[0], jz[1], jz[2], jt[0], jt[1], jt[2],
            ),
            [px, pz, pt],
        )
    };
    // The residual's rounding floor: the closed form cancels about `T / W` digits'
    // worth (asinh and root differences), so stop at `1e-13` or, once the step has
    // stagnated near the floor, there.
    let floor = 4.0 * f64::EPSILON * (1.0 + tension / (w * chord));
    let mut last_step = f64::INFINITY;
    for _ in 0..60 {
        let (f, j, p) = eval(h, v, l);
        let err = (f[0].abs() + f[1].abs()) / chord + f[2].abs() / tension;
        let Some(inv) = j.try_inverse() else {
            break;
        };
        if err <= 1e-13 || err <= floor || (last_step <= 1e-14 && err <= 1e-8) {
            // d(H, V, L)/d(x, z, T) = J^-1 (G = F - (x, z, T)); d/dp = -J^-1 dF/dp.
            let r = inv.row(2);
            let dc = -(r[0] * p[0][0] + r[1] * p[1][0] + r[2] * p[2][0]);
            let dw = -(r[0] * p[0][1] + r[1] * p[1][1] + r[2] * p[2][1]);
            return Ok(SagLength {
                length: l,
                d_x: r[0],
                d_z: r[1],
                d_tension: r[2],
                d_compliance: dc,
                d_weight: dw,
            });
        }
        let step = inv * nalgebra::Vector3::new(f[0], f[1], f[2]);
        last_step = (step[0].abs() + step[1].abs()) / (h.abs() + v.abs()) + step[2].abs() / l;
        // Damped: keep H and L positive.
        let mut a = 1.0;
        while a > 1e-6 && (h - a * step[0] <= 0.0 || l - a * step[2] <= 0.0) {
            a *= 0.5;
        }
        h -= a * step[0];
        v -= a * step[1];
        l -= a * step[2];
        if !(h.is_finite() && v.is_finite() && l.is_finite()) {
            break;
        }
    }
    Err(CatenaryError::NoConvergence { length: l, x, z })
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

    #[test]
    fn sag_length_inverts_the_spans_and_its_derivatives_match_differences() {
        for &(l0, ea, w, h, v, lower) in &[
            (2.0, 1e5, 0.03, 40.0, 30.0, true),
            (1.5, 1e5, 0.5, 20.0, 25.0, false),
            (3.0, 8.7e5, 2.0, 500.0, 300.0, true),
        ] {
            let cat = Catenary {
                length: l0,
                stiffness: ea,
                weight: w,
            };
            let sp = cat.spans(h, v);
            let wt = w * l0;
            let t = if lower { h.hypot(v - wt) } else { h.hypot(v) };
            let c = 1.0 / ea;
            let s = sag_length(sp.x, sp.z, t, lower, c, w).unwrap();
            assert!((s.length - l0).abs() < 1e-10, "{} vs {l0}", s.length);
            let f = |x: f64, z: f64, t: f64, c: f64, w: f64| {
                sag_length(x, z, t, lower, c, w).unwrap().length
            };
            let d = |g: &dyn Fn(f64) -> f64, x: f64, e: f64| (g(x + e) - g(x - e)) / (2.0 * e);
            let checks = [
                (s.d_x, d(&|q| f(q, sp.z, t, c, w), sp.x, 1e-6)),
                (s.d_z, d(&|q| f(sp.x, q, t, c, w), sp.z, 1e-6)),
                (s.d_tension, d(&|q| f(sp.x, sp.z, q, c, w), t, 1e-4)),
                (s.d_compliance, d(&|q| f(sp.x, sp.z, t, q, w), c, c * 1e-3)),
                (s.d_weight, d(&|q| f(sp.x, sp.z, t, c, q), w, w * 1e-4)),
            ];
            for (k, (a, n)) in checks.iter().enumerate() {
                assert!(
                    (a - n).abs() <= 1e-6 * (1.0 + n.abs()),
                    "derivative {k}: {a} vs {n}"
                );
            }
        }
    }

    #[test]
    fn sag_length_converges_where_rounding_limits_the_residual() {
        // An ordinary IRMA4U span whose residual cannot reach 1e-13 (T / W ~ 1e3).
        let s = sag_length(
            1.5622752366506871,
            0.9512312618515453,
            156.886,
            false,
            3.985e-6,
            0.0796,
        );
        assert!(s.is_ok(), "{s:?}");
        let mut fails = 0;
        for k in 0..2000 {
            let f = k as f64 / 2000.0;
            let (x, z, t, w) = (
                0.5 + 2.0 * f,
                0.3 + f,
                50.0 + 3000.0 * f * f,
                0.01 + 0.3 * (1.0 - f),
            );
            if sag_length(x, z, t, k % 2 == 0, 1e-5, w).is_err() {
                fails += 1;
            }
        }
        assert_eq!(fails, 0);
    }
}
