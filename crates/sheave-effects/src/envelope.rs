//! Tension-dependent error envelopes `e(tau)` (the tension-aware paper, Eqs. 9-10, and
//! the polynomial form its conclusion proposes), in SI units.

use serde::{Deserialize, Serialize};

/// Tension below which the inverse model `c/tau + d` is evaluated at this value (N), so
/// that a near-zero tension gives a large but finite envelope. Assumed: 1 N, a fifth of
/// IRMA4U's load-cell accuracy.
pub const INVERSE_TENSION_FLOOR: f64 = 1.0;

/// An error envelope as a function of cable tension `tau` (N). The unit of `e` is the
/// channel's (m for lengths, rad for angles). Negative values are clamped to 0, so a
/// decreasing linear model that crosses zero at high tension means "no error" there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Envelope {
    /// `e = value`.
    Constant {
        /// The constant bound.
        value: f64,
    },
    /// `e = a + b tau` (the paper's linear-in-tension model, b < 0 usually).
    Linear {
        /// Intercept.
        a: f64,
        /// Slope (per N).
        b: f64,
    },
    /// `e = c / tau + d` (the paper's inverse-tension model).
    Inverse {
        /// Coefficient (unit N).
        c: f64,
        /// Offset.
        d: f64,
    },
    /// `e = sum_k coefficients[k] tau^k`.
    Polynomial {
        /// Coefficients, constant term first.
        coefficients: Vec<f64>,
    },
}

impl Envelope {
    /// Evaluates the envelope at tension `tau` (N), clamped to be non-negative.
    pub fn eval(&self, tau: f64) -> f64 {
        let e = match self {
            Envelope::Constant { value } => *value,
            Envelope::Linear { a, b } => a + b * tau,
            Envelope::Inverse { c, d } => c / tau.max(INVERSE_TENSION_FLOOR) + d,
            Envelope::Polynomial { coefficients } => {
                coefficients.iter().rev().fold(0.0, |acc, &c| acc * tau + c)
            }
        };
        e.max(0.0)
    }

    /// Checks that every coefficient is finite; the error says which.
    pub fn validate(&self) -> Result<(), String> {
        let ok = match self {
            Envelope::Constant { value } => value.is_finite(),
            Envelope::Linear { a, b } => a.is_finite() && b.is_finite(),
            Envelope::Inverse { c, d } => c.is_finite() && d.is_finite(),
            Envelope::Polynomial { coefficients } => {
                !coefficients.is_empty() && coefficients.iter().all(|c| c.is_finite())
            }
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "envelope {self:?} has a non-finite or missing coefficient"
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_evaluate_as_written() {
        assert_eq!(Envelope::Constant { value: 2e-3 }.eval(50.0), 2e-3);
        assert!(
            (Envelope::Linear {
                a: 9.213e-3,
                b: -3.8e-5
            }
            .eval(100.0)
                - 5.413e-3)
                .abs()
                < 1e-15
        );
        assert!(
            (Envelope::Inverse { c: 0.2068, d: 3e-3 }.eval(50.0) - (0.2068 / 50.0 + 3e-3)).abs()
                < 1e-15
        );
        assert_eq!(
            Envelope::Inverse { c: 1.0, d: 0.0 }.eval(0.0),
            1.0 / INVERSE_TENSION_FLOOR
        );
        let p = Envelope::Polynomial {
            coefficients: vec![1.0, 2.0, 3.0],
        };
        assert_eq!(p.eval(2.0), 1.0 + 4.0 + 12.0);
        assert_eq!(Envelope::Linear { a: 1.0, b: -1.0 }.eval(5.0), 0.0);
        assert!(
            Envelope::Polynomial {
                coefficients: vec![]
            }
            .validate()
            .is_err()
        );
    }
}
