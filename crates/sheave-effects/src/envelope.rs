//! Tension-dependent error envelopes `e(tau)` (the tension-aware paper, Eqs. 9-10, and
//! the polynomial form its conclusion proposes), in SI units: a
//! [`TensionLaw`], written in a scenario with the keys of the
//! error models (docs/error-models.md, "Error models"), clamped at 0.

use serde::{Deserialize, Serialize};
use sheave_model::{Error, TensionLaw};

/// Tension below which the inverse law `c/tau + d` is evaluated at this value (N), so
/// that a near-zero tension gives a large but finite envelope. Assumed: 1 N, a fifth of
/// IRMA4U's load-cell accuracy.
pub const INVERSE_TENSION_FLOOR: f64 = 1.0;

/// An error envelope as a function of cable tension `tau` (N). The unit of `e` is the
/// channel's (m for lengths, rad for angles). Negative values are clamped to 0, so a
/// decreasing linear law that crosses zero at high tension means "no error" there.
/// In a file it is the law's table, e.g. `{ type = "linear", a = 9.213e-3, b = -3.8e-5 }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Envelope(pub TensionLaw);

impl From<TensionLaw> for Envelope {
    fn from(law: TensionLaw) -> Self {
        Envelope(law)
    }
}

impl Envelope {
    /// Evaluates the envelope at tension `tau` (N), clamped to be non-negative; the
    /// inverse law is evaluated at [`INVERSE_TENSION_FLOOR`] at least.
    pub fn eval(&self, tau: f64) -> f64 {
        let tau = match self.0 {
            TensionLaw::Inverse { .. } => tau.max(INVERSE_TENSION_FLOOR),
            _ => tau,
        };
        self.0.eval(tau).max(0.0)
    }

    /// Checks that every coefficient is finite (and that a polynomial has one); the
    /// error names the key and is unplaced (the caller knows the effect).
    pub fn validate(&self) -> Result<(), Error> {
        self.0.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(law: TensionLaw) -> Envelope {
        Envelope(law)
    }

    #[test]
    fn forms_evaluate_as_written() {
        assert_eq!(env(TensionLaw::Constant { std: 2e-3 }).eval(50.0), 2e-3);
        assert!(
            (env(TensionLaw::Linear {
                a: 9.213e-3,
                b: -3.8e-5
            })
            .eval(100.0)
                - 5.413e-3)
                .abs()
                < 1e-15
        );
        assert!(
            (env(TensionLaw::Inverse { c: 0.2068, d: 3e-3 }).eval(50.0) - (0.2068 / 50.0 + 3e-3))
                .abs()
                < 1e-15
        );
        assert_eq!(
            env(TensionLaw::Inverse { c: 1.0, d: 0.0 }).eval(0.0),
            1.0 / INVERSE_TENSION_FLOOR
        );
        let p = env(TensionLaw::Polynomial {
            coefficients: vec![1.0, 2.0, 3.0],
        });
        assert_eq!(p.eval(2.0), 1.0 + 4.0 + 12.0);
        assert_eq!(env(TensionLaw::Linear { a: 1.0, b: -1.0 }).eval(5.0), 0.0);
        assert!(
            env(TensionLaw::Polynomial {
                coefficients: vec![]
            })
            .validate()
            .is_err()
        );
    }

    #[test]
    fn a_scenario_spells_an_envelope_as_an_error_model_law() {
        #[derive(Deserialize)]
        struct Holder {
            envelopes: Vec<Envelope>,
        }
        let h: Holder = toml::from_str(
            "envelopes = [{ type = \"constant\", std = 1e-3 }, { type = \"inverse\", c = 0.16, d = 4.7e-3 }]",
        )
        .unwrap();
        assert_eq!(h.envelopes[0], env(TensionLaw::Constant { std: 1e-3 }));
        assert_eq!(
            h.envelopes[1],
            env(TensionLaw::Inverse { c: 0.16, d: 4.7e-3 })
        );
        let old = toml::from_str::<Holder>("envelopes = [{ model = \"constant\", value = 1e-3 }]")
            .err()
            .unwrap()
            .to_string();
        assert!(old.contains("`model` is now `type`"), "{old}");
        let e = env(TensionLaw::Linear {
            a: f64::NAN,
            b: 0.0,
        })
        .validate()
        .unwrap_err();
        assert!(e.message.contains("`a` = NaN"), "{e}");
    }
}
