//! Error models: the expected error `e > 0` of a measurement as a function of an
//! auxiliary signal (the cable tension `tau`). The estimator weighs the residual by
//! `1 / e^2` and uses `T = e` as its termination tolerance.
//!
//! Built in: [`Constant`], [`Linear`] (`a + b tau`), [`Inverse`] (`c / tau + d`) and
//! [`Polynomial`], the four forms of [`TensionLaw`] (shared with the simulator's noise
//! envelopes, with the same keys in files) with a `floor`. A user adds a model by implementing [`ErrorModel`] with
//! `#[typetag::serde]` in their own crate (see `tests/custom_error_model.rs`).

use serde::{Deserialize, Serialize};
use sheave_model::{Error, TensionLaw};
use std::fmt::Debug;

/// Why an error model cannot give an expected error for a sample.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ErrorModelError {
    /// The model needs the auxiliary signal (tension) but the channel has none.
    #[error("the `{model}` error model needs a tension, but this channel has no tension signal")]
    MissingAux {
        /// Model type name.
        model: &'static str,
    },
    /// The tension is zero or negative where the model is undefined (slack cable).
    #[error(
        "slack cable: tension {tau} N <= 0, where the `{model}` error model c/tau + d is undefined"
    )]
    SlackCable {
        /// Model type name.
        model: &'static str,
        /// The tension (N).
        tau: f64,
    },
    /// The model evaluated to a non-positive or non-finite error.
    #[error(
        "the `{model}` error model gives e = {e} at tau = {tau} N; e must be positive and finite"
    )]
    NotPositive {
        /// Model type name.
        model: &'static str,
        /// The evaluated error.
        e: f64,
        /// The tension (N).
        tau: f64,
    },
}

/// An expected-error model `e(aux)`.
#[typetag::serde(tag = "type")]
pub trait ErrorModel: Send + Sync + Debug {
    /// Expected error `e > 0` in the channel's unit (m or rad) given the auxiliary
    /// signal. May be `+inf` (the measurement carries no information), never NaN.
    fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError>;

    /// Whether the model reads the auxiliary signal.
    fn needs_aux(&self) -> bool {
        true
    }

    /// Checks the parameters. The error says what is wrong and how to fix it,
    /// unplaced ([`Error::unplaced`]): the loader of an error-model file places it at
    /// the channel's `error` entry.
    fn validate(&self) -> Result<(), Error> {
        Ok(())
    }

    /// The smallest tension in `[lo, hi]` (N) at which the model's own expression,
    /// before its `floor`, is zero or negative, if there is one: there the floor alone
    /// gives `e` (docs/error-models.md, "Floors"). The default says none.
    fn non_positive_in(&self, lo: f64, hi: f64) -> Option<f64> {
        let _ = (lo, hi);
        None
    }

    /// Residual weight `1 / e^2` (vanishes, never NaN or inf, as `e -> inf`) and
    /// termination tolerance `T = e`.
    fn weight_and_tolerance(&self, aux: Option<f64>) -> Result<(f64, f64), ErrorModelError> {
        let e = self.expected_error(aux)?;
        if e.is_nan() || e <= 0.0 {
            return Err(ErrorModelError::NotPositive {
                model: "custom",
                e,
                tau: aux.unwrap_or(f64::NAN),
            });
        }
        let w = if e.is_finite() { 1.0 / (e * e) } else { 0.0 };
        Ok((w, e))
    }
}

fn tension(aux: Option<f64>, model: &'static str) -> Result<f64, ErrorModelError> {
    aux.ok_or(ErrorModelError::MissingAux { model })
}

/// A law's value at the sample's tension, floored: `max(law(tau), floor)` (a NaN
/// expression gives the floor).
fn floored(law: &TensionLaw<&[f64]>, aux: Option<f64>, floor: f64) -> Result<f64, ErrorModelError> {
    let tau = tension(aux, law.name())?;
    Ok(law.eval(tau).max(floor))
}

/// The checks every tension-dependent model shares: finite coefficients
/// ([`TensionLaw::validate`]) and a positive floor.
fn validate_floored(law: &TensionLaw<&[f64]>, floor: f64) -> Result<(), Error> {
    law.validate()?;
    if floor.is_finite() && floor > 0.0 {
        Ok(())
    } else {
        Err(Error::unplaced(
            format!(
                "`{}` parameter `floor` = {floor} must be positive (the smallest error the model may give, e.g. the sensor resolution)",
                law.name()
            ),
            FIX,
        ))
    }
}

/// The fix of an error-model parameter that is out of its range.
const FIX: &str = "correct this channel entry (docs/error-models.md)";

/// Default floor of the tension-dependent models: 1e-6 in the channel's unit. The
/// shipped model files set it to the sensor resolution instead.
fn default_floor() -> f64 {
    1e-6
}

/// A constant standard deviation: `e = std` (the [`TensionLaw::Constant`] form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constant {
    /// Standard deviation (channel unit).
    pub std: f64,
}

impl Constant {
    /// The model's law.
    pub fn law(&self) -> TensionLaw<&'static [f64]> {
        TensionLaw::Constant { std: self.std }
    }
}

#[typetag::serde(name = "constant")]
impl ErrorModel for Constant {
    fn expected_error(&self, _aux: Option<f64>) -> Result<f64, ErrorModelError> {
        Ok(self.law().eval(0.0))
    }
    fn needs_aux(&self) -> bool {
        false
    }
    fn validate(&self) -> Result<(), Error> {
        if self.std.is_finite() && self.std > 0.0 {
            Ok(())
        } else {
            Err(Error::unplaced(
                format!(
                    "`constant` parameter `std` = {} must be positive and finite",
                    self.std
                ),
                "give the sensor's standard deviation in SI units (m or rad)",
            ))
        }
    }
}

/// Linear in tension: `e = max(a + b tau, floor)` (the [`TensionLaw::Linear`] form),
/// with `b < 0` for an error that falls as the cable tightens (the tension-aware
/// paper's Eq. 9). The floor keeps `e` positive where the line crosses zero at high
/// tension (several of the paper's Table 1 lines do inside the tension range).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linear {
    /// Intercept (channel unit).
    pub a: f64,
    /// Slope (channel unit per N), normally negative.
    pub b: f64,
    /// Smallest error given (channel unit).
    #[serde(default = "default_floor")]
    pub floor: f64,
}

impl Linear {
    /// The model's law, before its floor.
    pub fn law(&self) -> TensionLaw<&'static [f64]> {
        TensionLaw::Linear {
            a: self.a,
            b: self.b,
        }
    }
}

#[typetag::serde(name = "linear")]
impl ErrorModel for Linear {
    fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError> {
        floored(&self.law(), aux, self.floor)
    }
    fn non_positive_in(&self, lo: f64, hi: f64) -> Option<f64> {
        self.law().non_positive_in(lo, hi)
    }
    fn validate(&self) -> Result<(), Error> {
        validate_floored(&self.law(), self.floor)
    }
}

/// Inverse in tension: `e = max(c / tau + d, floor)` (the [`TensionLaw::Inverse`]
/// form, the tension-aware paper's Eq. 10). As `tau -> 0+` the weight `1/e^2`
/// vanishes smoothly; `tau <= 0` is a slack cable and an error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inverse {
    /// Coefficient of `1/tau` (channel unit times N), not negative.
    pub c: f64,
    /// Offset (channel unit).
    pub d: f64,
    /// Smallest error given (channel unit).
    #[serde(default = "default_floor")]
    pub floor: f64,
}

impl Inverse {
    /// The model's law, before its floor.
    pub fn law(&self) -> TensionLaw<&'static [f64]> {
        TensionLaw::Inverse {
            c: self.c,
            d: self.d,
        }
    }
}

#[typetag::serde(name = "inverse")]
impl ErrorModel for Inverse {
    fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError> {
        let tau = tension(aux, "inverse")?;
        if tau.is_nan() || tau <= 0.0 {
            return Err(ErrorModelError::SlackCable {
                model: "inverse",
                tau,
            });
        }
        // c / tau may overflow to +inf for a tiny tau: that is a zero weight, not NaN.
        floored(&self.law(), Some(tau), self.floor)
    }
    fn non_positive_in(&self, lo: f64, hi: f64) -> Option<f64> {
        self.law().non_positive_in(lo, hi)
    }
    fn validate(&self) -> Result<(), Error> {
        self.law().validate()?;
        if self.c < 0.0 {
            return Err(Error::unplaced(
                format!(
                    "`inverse` parameter `c` = {} must not be negative (the error must grow as tension falls)",
                    self.c
                ),
                FIX,
            ));
        }
        validate_floored(&self.law(), self.floor)
    }
}

/// Polynomial in tension: `e = max(sum_k coefficients[k] tau^k, floor)` (the
/// [`TensionLaw::Polynomial`] form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polynomial {
    /// Coefficients, constant term first (channel unit per N^k).
    pub coefficients: Vec<f64>,
    /// Smallest error given (channel unit).
    #[serde(default = "default_floor")]
    pub floor: f64,
}

impl Polynomial {
    /// The model's law, before its floor (borrowing the coefficients).
    pub fn law(&self) -> TensionLaw<&[f64]> {
        TensionLaw::Polynomial {
            coefficients: &self.coefficients,
        }
    }
}

#[typetag::serde(name = "polynomial")]
impl ErrorModel for Polynomial {
    fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError> {
        floored(&self.law(), aux, self.floor)
    }
    fn non_positive_in(&self, lo: f64, hi: f64) -> Option<f64> {
        self.law().non_positive_in(lo, hi)
    }
    fn validate(&self) -> Result<(), Error> {
        validate_floored(&self.law(), self.floor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_weight_vanishes_at_zero_tension() {
        let m = Inverse {
            c: 0.2068,
            d: 0.003,
            floor: 1e-6,
        };
        for tau in [1.0, 1e-3, 1e-100, 1e-300, 5e-324] {
            let (w, t) = m.weight_and_tolerance(Some(tau)).unwrap();
            assert!(
                w.is_finite() && w >= 0.0 && !t.is_nan(),
                "tau = {tau}: w = {w}, T = {t}"
            );
        }
        let (w, _) = m.weight_and_tolerance(Some(5e-324)).unwrap();
        assert_eq!(w, 0.0);
        assert!(matches!(
            m.expected_error(Some(0.0)),
            Err(ErrorModelError::SlackCable { .. })
        ));
        assert!(matches!(
            m.expected_error(Some(-3.0)),
            Err(ErrorModelError::SlackCable { .. })
        ));
    }

    #[test]
    fn linear_is_floored() {
        let m = Linear {
            a: 0.007164,
            b: -5.4e-5,
            floor: 1e-3,
        };
        assert!((m.expected_error(Some(10.0)).unwrap() - (0.007164 - 5.4e-4)).abs() < 1e-15);
        assert_eq!(m.expected_error(Some(190.0)).unwrap(), 1e-3);
        assert!(m.expected_error(None).is_err());
    }

    #[test]
    fn zero_crossings_inside_a_tension_range_are_found() {
        let lin = Linear {
            a: 9.213e-3,
            b: -3.8e-4,
            floor: 1e-6,
        };
        let t = lin.non_positive_in(5.0, 500.0).unwrap();
        assert!((t - 9.213e-3 / 3.8e-4).abs() < 1e-9, "{t}");
        assert_eq!(lin.non_positive_in(5.0, 20.0), None);
        let inv = Inverse {
            c: 0.2,
            d: -0.01,
            floor: 1e-6,
        };
        assert!((inv.non_positive_in(5.0, 500.0).unwrap() - 20.0).abs() < 1e-9);
        let ok = Inverse {
            c: 0.2,
            d: 0.003,
            floor: 1e-6,
        };
        assert_eq!(ok.non_positive_in(5.0, 500.0), None);
        let poly = Polynomial {
            coefficients: vec![1.0, -0.01],
            floor: 1e-6,
        };
        let t = poly.non_positive_in(0.0, 256.0).unwrap();
        assert_eq!(t, 100.0);
        assert_eq!(Constant { std: 1.0 }.non_positive_in(0.0, 1.0), None);
    }

    #[test]
    fn polynomial_horner() {
        let m = Polynomial {
            coefficients: vec![1.0, -0.01, 1e-4],
            floor: 1e-6,
        };
        let tau = 30.0;
        let e = m.expected_error(Some(tau)).unwrap();
        assert!((e - (1.0 - 0.3 + 0.09)).abs() < 1e-12);
    }

    #[test]
    fn typetag_round_trip() {
        let m: Box<dyn ErrorModel> =
            toml::from_str("type = \"inverse\"\nc = 0.2\nd = 0.003").unwrap();
        assert!((m.expected_error(Some(2.0)).unwrap() - 0.103).abs() < 1e-12);
        let bad: Result<Box<dyn ErrorModel>, _> = toml::from_str("type = \"quadratic\"\nc = 0.2");
        assert!(bad.is_err());
    }
}
