//! A Jacobian checker: analytic derivatives against central finite differences.
//!
//! sheave computes every built-in Jacobian analytically (`docs/kinematics.md`); finite
//! differences are only a test oracle. This module is that oracle, public so that a
//! user who writes a channel, an error model or any other differentiable function can
//! check it the way sheave checks its own (`tests/jacobians.rs`,
//! `tests/effect_jacobians.rs`). `sheave_estimate::jacobian_check::check_channel`
//! applies it to a measurement channel.
//!
//! # Step and tolerance
//! A central difference `(f(x + h e_k) - f(x - h e_k)) / 2h` errs by the truncation
//! `h^2/6 |f'''|` plus the rounding `eps |f| / h`. For lengths and angles of order 1-10
//! (m, rad) and curvature scales above 0.1 m, `h = 1e-5` (near `eps^(1/3)`, which
//! balances the two) gives errors of 1e-10 to 1e-9. A component passes when
//! `|J_k - J_fd,k| <= atol + rtol |J|` (`|J|` the Euclidean norm of the analytic
//! row); the defaults `atol = 1e-8`, `rtol = 1e-7` sit some 30 times above that error
//! and 1e5 times below the error of a real mistake (a sign flip or a missing term
//! changes a component by O(|J|)). Functions with other scales choose their own
//! [`Tolerance`].
//!
//! ```
//! use sheave_model::jacobian_check::{Tolerance, central_difference, compare};
//! use sheave_model::PoseVector;
//!
//! // f(x) = x^2 + sin(yaw), with its analytic gradient.
//! let f = |x: &PoseVector| Ok::<f64, ()>(x[0] * x[0] + x[5].sin());
//! let x = PoseVector::new(0.3, 0.0, 0.0, 0.0, 0.0, 0.2);
//! let analytic = [2.0 * x[0], 0.0, 0.0, 0.0, 0.0, x[5].cos()];
//! let tol = Tolerance::default();
//! let fd = central_difference(f, &x, tol.step, false).unwrap();
//! let worst = compare(&analytic, &fd, &tol).unwrap();
//! assert!(worst < 1.0);
//!
//! // A sign error is caught.
//! let wrong = [-2.0 * x[0], 0.0, 0.0, 0.0, 0.0, x[5].cos()];
//! assert_eq!(compare(&wrong, &fd, &tol).unwrap_err().component, 0);
//! ```

use crate::pose::{PoseVector, wrap_angle};

/// Finite-difference step and acceptance tolerance (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Step `h` of the central difference, in the unit of the varied coordinate (m or
    /// rad for a pose).
    pub step: f64,
    /// Absolute tolerance on a component.
    pub atol: f64,
    /// Tolerance relative to the Euclidean norm of the analytic row.
    pub rtol: f64,
}

impl Default for Tolerance {
    /// `step = 1e-5`, `atol = 1e-8`, `rtol = 1e-7`: the values sheave's own tests use
    /// for lengths and angles.
    fn default() -> Self {
        Tolerance {
            step: 1e-5,
            atol: 1e-8,
            rtol: 1e-7,
        }
    }
}

impl Tolerance {
    /// The accepted error for an analytic row `analytic`: `atol + rtol |analytic|`.
    pub fn for_row(&self, analytic: &[f64]) -> f64 {
        let norm = analytic.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.atol + self.rtol * norm
    }
}

/// One component where the analytic derivative and the finite difference disagree.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// Index of the component (0-based; pose order x, y, z, roll, pitch, yaw).
    pub component: usize,
    /// The analytic value.
    pub analytic: f64,
    /// The finite difference.
    pub finite_difference: f64,
    /// `|analytic - finite_difference|` (NaN when either is not finite).
    pub error: f64,
    /// The tolerance it exceeded.
    pub tolerance: f64,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "component {}: analytic {:.12e}, finite difference {:.12e}, |error| {:.3e} > tolerance {:.3e}",
            self.component, self.analytic, self.finite_difference, self.error, self.tolerance
        )
    }
}

impl std::error::Error for Mismatch {}

/// Central differences of `f` at `x` along the six pose coordinates with step `h`.
///
/// With `angle`, each difference `f(x + h) - f(x - h)` is wrapped to (-pi, pi], so an
/// angle crossing +-pi does not produce a 2 pi jump. The step actually taken after
/// rounding of `x +- h` is used. The first error of `f` is returned as is.
pub fn central_difference<E>(
    mut f: impl FnMut(&PoseVector) -> Result<f64, E>,
    x: &PoseVector,
    h: f64,
    angle: bool,
) -> Result<[f64; 6], E> {
    let mut row = [0.0; 6];
    for (k, out) in row.iter_mut().enumerate() {
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += h;
        xm[k] -= h;
        let mut df = f(&xp)? - f(&xm)?;
        if angle {
            df = wrap_angle(df);
        }
        *out = df / (xp[k] - xm[k]);
    }
    Ok(row)
}

/// Central difference of a scalar function `f` at `v` with step `h` (wrapped as in
/// [`central_difference`] with `angle`): the derivative in one parameter.
pub fn central_difference_scalar<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    v: f64,
    h: f64,
    angle: bool,
) -> Result<f64, E> {
    let (vp, vm) = (v + h, v - h);
    let mut df = f(vp)? - f(vm)?;
    if angle {
        df = wrap_angle(df);
    }
    Ok(df / (vp - vm))
}

/// Compares an analytic row with its finite differences, component by component.
///
/// Returns the worst `error / tolerance` (below 1 when every component passes), or
/// the first component that fails; a non-finite value on either side fails.
/// `analytic` and `finite_difference` must have the same length (the shorter one
/// bounds the comparison otherwise).
pub fn compare(
    analytic: &[f64],
    finite_difference: &[f64],
    tolerance: &Tolerance,
) -> Result<f64, Mismatch> {
    let tol = tolerance.for_row(analytic);
    let mut worst = 0.0_f64;
    for (k, (&a, &d)) in analytic.iter().zip(finite_difference).enumerate() {
        let error = (a - d).abs();
        if error.is_nan() || error > tol {
            return Err(Mismatch {
                component: k,
                analytic: a,
                finite_difference: d,
                error,
                tolerance: tol,
            });
        }
        worst = worst.max(error / tol);
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_difference_crosses_pi() {
        // yaw near pi: atan2 jumps by 2 pi between x - h and x + h.
        let f = |x: &PoseVector| Ok::<f64, ()>(wrap_angle(x[5]));
        let x = PoseVector::new(0.0, 0.0, 0.0, 0.0, 0.0, std::f64::consts::PI);
        let plain = central_difference(f, &x, 1e-5, false).unwrap();
        let wrapped = central_difference(f, &x, 1e-5, true).unwrap();
        assert!(plain[5].abs() > 1e5, "{plain:?}");
        assert!((wrapped[5] - 1.0).abs() < 1e-8, "{wrapped:?}");
    }

    #[test]
    fn non_finite_values_fail() {
        let tol = Tolerance::default();
        assert_eq!(compare(&[f64::NAN], &[0.0], &tol).unwrap_err().component, 0);
        assert_eq!(
            compare(&[0.0, 1.0], &[0.0, f64::INFINITY], &tol)
                .unwrap_err()
                .component,
            1
        );
    }

    #[test]
    fn scalar_difference_is_second_order() {
        let d = central_difference_scalar(|v| Ok::<f64, ()>(v.exp()), 0.5, 1e-5, false).unwrap();
        assert!((d - 0.5f64.exp()).abs() < 1e-9);
    }

    #[test]
    fn errors_of_f_propagate() {
        let r = central_difference(
            |_| Err::<f64, &str>("undefined"),
            &PoseVector::zeros(),
            1e-5,
            false,
        );
        assert_eq!(r.unwrap_err(), "undefined");
    }
}
