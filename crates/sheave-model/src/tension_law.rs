//! The four forms of a function of cable tension `tau` (N): the tension-aware paper's
//! constant and its Eqs. 9 (linear) and 10 (inverse), and the polynomial its
//! conclusion proposes. The simulator's noise envelopes (`sheave_effects::Envelope`)
//! and the estimator's tension-dependent error models (`sheave_estimate::error_model`)
//! are both built on [`TensionLaw`], and both files spell a law with the same keys
//! (docs/error-models.md, "Error models"):
//!
//! | `type` | keys | value at `tau` |
//! | --- | --- | --- |
//! | `constant` | `std` | `std` |
//! | `linear` | `a`, `b` | `a + b tau` |
//! | `inverse` | `c`, `d` | `c / tau + d` |
//! | `polynomial` | `coefficients` | `sum_k coefficients[k] tau^k` |
//!
//! A law is the bare expression. What a consumer does at its edges is the
//! consumer's: an error model floors the value at its `floor` and refuses a slack
//! cable; an envelope clamps it at 0 and evaluates the inverse form at 1 N at least.
//!
//! ```
//! use sheave_model::TensionLaw;
//! let law: TensionLaw = toml::from_str("type = \"linear\"\na = 9.213e-3\nb = -3.8e-5").unwrap();
//! assert!((law.eval(100.0) - 5.413e-3).abs() < 1e-15);
//! // The spelling of the simulator's envelopes before they shared these keys is
//! // refused with the key to write instead.
//! let old = toml::from_str::<TensionLaw>("model = \"linear\"\na = 1.0\nb = 0.0");
//! assert!(old.unwrap_err().to_string().contains("write `type = \"linear\"`"));
//! ```

use crate::error::Error;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A function of cable tension in one of the four forms. `C` holds the polynomial's
/// coefficients: `Vec<f64>` in files, `&[f64]` for a law borrowed from a value that
/// keeps its coefficients elsewhere ([`TensionLaw::borrowed`]), so that evaluating it
/// allocates nothing.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum TensionLaw<C = Vec<f64>> {
    /// `std`: the same value at every tension.
    Constant {
        /// The value, in the consumer's unit (m or rad).
        std: f64,
    },
    /// `a + b tau`, the tension-aware paper's Eq. 9 (`b < 0` usually: the error falls
    /// as the cable tightens).
    Linear {
        /// Intercept (m or rad).
        a: f64,
        /// Slope (m or rad per N).
        b: f64,
    },
    /// `c / tau + d`, the tension-aware paper's Eq. 10.
    Inverse {
        /// Coefficient of `1 / tau` (m N or rad N).
        c: f64,
        /// Offset (m or rad).
        d: f64,
    },
    /// `sum_k coefficients[k] tau^k`, constant term first.
    Polynomial {
        /// Coefficients, constant term first (m or rad per N^k).
        coefficients: C,
    },
}

/// The keys of a law in a file, by form.
const FORMS: [(&str, &[&str]); 4] = [
    ("constant", &["std"]),
    ("linear", &["a", "b"]),
    ("inverse", &["c", "d"]),
    ("polynomial", &["coefficients"]),
];

/// Every key a law's table may hold.
const KEYS: &[&str] = &["type", "std", "a", "b", "c", "d", "coefficients"];

impl TensionLaw {
    /// The same law with its coefficients borrowed.
    pub fn borrowed(&self) -> TensionLaw<&[f64]> {
        match self {
            TensionLaw::Constant { std } => TensionLaw::Constant { std: *std },
            TensionLaw::Linear { a, b } => TensionLaw::Linear { a: *a, b: *b },
            TensionLaw::Inverse { c, d } => TensionLaw::Inverse { c: *c, d: *d },
            TensionLaw::Polynomial { coefficients } => TensionLaw::Polynomial {
                coefficients: coefficients.as_slice(),
            },
        }
    }
}

impl<C: AsRef<[f64]>> TensionLaw<C> {
    /// The form's name in files: `constant`, `linear`, `inverse` or `polynomial`.
    pub fn name(&self) -> &'static str {
        match self {
            TensionLaw::Constant { .. } => "constant",
            TensionLaw::Linear { .. } => "linear",
            TensionLaw::Inverse { .. } => "inverse",
            TensionLaw::Polynomial { .. } => "polynomial",
        }
    }

    /// Whether the value depends on the tension (every form but `constant`).
    pub fn reads_tension(&self) -> bool {
        !matches!(self, TensionLaw::Constant { .. })
    }

    /// The law's expression at tension `tau` (N), as written: not floored, not
    /// clamped (`c / 0` is infinite, a NaN coefficient gives NaN). The polynomial is
    /// evaluated by Horner's rule.
    pub fn eval(&self, tau: f64) -> f64 {
        match self {
            TensionLaw::Constant { std } => *std,
            TensionLaw::Linear { a, b } => a + b * tau,
            TensionLaw::Inverse { c, d } => c / tau + d,
            TensionLaw::Polynomial { coefficients } => coefficients
                .as_ref()
                .iter()
                .rev()
                .fold(0.0, |acc, c| acc * tau + c),
        }
    }

    /// Checks that every coefficient is finite and that a polynomial has one at
    /// least; the error names the key and is unplaced (its caller knows the file).
    pub fn validate(&self) -> Result<(), Error> {
        let name = self.name();
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::unplaced(
                    format!("`{name}` parameter `{key}` = {v} is not finite"),
                    "give a finite number in SI units",
                ))
            }
        };
        match self {
            TensionLaw::Constant { std } => finite("std", *std),
            TensionLaw::Linear { a, b } => finite("a", *a).and(finite("b", *b)),
            TensionLaw::Inverse { c, d } => finite("c", *c).and(finite("d", *d)),
            TensionLaw::Polynomial { coefficients } => {
                let coefficients = coefficients.as_ref();
                if coefficients.is_empty() {
                    return Err(Error::unplaced(
                        "`polynomial` needs at least one coefficient",
                        "give `coefficients`, constant term first",
                    ));
                }
                coefficients
                    .iter()
                    .enumerate()
                    .try_for_each(|(k, c)| finite(&format!("coefficients[{k}]"), *c))
            }
        }
    }

    /// The smallest tension in `[lo, hi]` (N) at which the expression is zero or
    /// negative, if there is one (docs/error-models.md, "Floors"). The inverse form
    /// is read with `c >= 0` (it falls as `tau` grows); the polynomial is sampled at
    /// 257 points (assumed fine enough for the low degrees fitted).
    pub fn non_positive_in(&self, lo: f64, hi: f64) -> Option<f64> {
        match self {
            TensionLaw::Constant { .. } => None,
            // A line is not positive on an end of the interval, or nowhere.
            TensionLaw::Linear { a, b } => {
                if a + b * lo <= 0.0 {
                    Some(lo)
                } else if a + b * hi <= 0.0 {
                    Some(-a / b)
                } else {
                    None
                }
            }
            // With c >= 0, c / tau + d falls as tau grows: its smallest value is at hi.
            TensionLaw::Inverse { c, d } => {
                if hi > 0.0 && c / hi + d <= 0.0 {
                    let lo = lo.max(f64::MIN_POSITIVE);
                    Some(if c / lo + d <= 0.0 { lo } else { -c / d })
                } else {
                    None
                }
            }
            TensionLaw::Polynomial { .. } => (0..=256)
                .map(|k| lo + (hi - lo) * k as f64 / 256.0)
                .find(|&tau| self.eval(tau) <= 0.0),
        }
    }
}

impl<'de> Deserialize<'de> for TensionLaw {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(LawVisitor)
    }
}

/// Reads a law's table key by key, so that a key of another form, a missing one, or
/// the envelopes' former spelling (`model`, `value`) is refused with what to write.
struct LawVisitor;

impl<'de> Visitor<'de> for LawVisitor {
    type Value = TensionLaw;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "a tension law: a table with `type` = \"constant\" (`std`), \"linear\" (`a`, `b`), \"inverse\" (`c`, `d`) or \"polynomial\" (`coefficients`)",
        )
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TensionLaw, A::Error> {
        let mut form: Option<String> = None;
        // std, a, b, c, d
        let mut numbers: [Option<f64>; 5] = [None; 5];
        let mut coefficients: Option<Vec<f64>> = None;
        let mut seen: Vec<String> = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "type" => form = Some(map.next_value()?),
                "std" | "a" | "b" | "c" | "d" => {
                    let k = ["std", "a", "b", "c", "d"]
                        .iter()
                        .position(|n| *n == key)
                        .unwrap_or(0);
                    numbers[k] = Some(map.next_value()?);
                }
                "coefficients" => coefficients = Some(map.next_value()?),
                "model" => {
                    let name: String = map.next_value()?;
                    return Err(de::Error::custom(format!(
                        "the key `model` is now `type`: write `type = \"{name}\"` (tension laws use the keys of docs/error-models.md, \"Error models\")"
                    )));
                }
                "value" => {
                    return Err(de::Error::custom(
                        "the key `value` is now `std`: write `{ type = \"constant\", std = ... }` (tension laws use the keys of docs/error-models.md, \"Error models\")",
                    ));
                }
                other => return Err(de::Error::unknown_field(other, KEYS)),
            }
            seen.push(key);
        }
        let form = form.ok_or_else(|| de::Error::missing_field("type"))?;
        let Some((name, keys)) = FORMS.iter().find(|(n, _)| *n == form) else {
            return Err(de::Error::unknown_variant(
                &form,
                &["constant", "linear", "inverse", "polynomial"],
            ));
        };
        if let Some(stray) = seen
            .iter()
            .find(|k| *k != "type" && !keys.contains(&k.as_str()))
        {
            return Err(de::Error::custom(format!(
                "`{stray}` is not a key of a `{name}` law; its keys are {}",
                keys.iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let [std, a, b, c, d] = numbers;
        let need =
            |v: Option<f64>, key: &'static str| v.ok_or_else(|| de::Error::missing_field(key));
        Ok(match *name {
            "constant" => TensionLaw::Constant {
                std: need(std, "std")?,
            },
            "linear" => TensionLaw::Linear {
                a: need(a, "a")?,
                b: need(b, "b")?,
            },
            "inverse" => TensionLaw::Inverse {
                c: need(c, "c")?,
                d: need(d, "d")?,
            },
            _ => TensionLaw::Polynomial {
                coefficients: coefficients
                    .ok_or_else(|| de::Error::missing_field("coefficients"))?,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(text: &str) -> Result<TensionLaw, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn forms_evaluate_as_written() {
        assert_eq!(
            TensionLaw::<Vec<f64>>::Constant { std: 2e-3 }.eval(50.0),
            2e-3
        );
        let lin = TensionLaw::<Vec<f64>>::Linear {
            a: 9.213e-3,
            b: -3.8e-5,
        };
        assert!((lin.eval(100.0) - 5.413e-3).abs() < 1e-15);
        let inv = TensionLaw::<Vec<f64>>::Inverse { c: 0.2068, d: 3e-3 };
        assert_eq!(inv.eval(50.0), 0.2068 / 50.0 + 3e-3);
        assert_eq!(inv.eval(0.0), f64::INFINITY);
        let p = TensionLaw::Polynomial {
            coefficients: vec![1.0, 2.0, 3.0],
        };
        assert_eq!(p.eval(2.0), 1.0 + 4.0 + 12.0);
        assert_eq!(p.borrowed().eval(2.0), p.eval(2.0));
    }

    #[test]
    fn files_spell_every_form_with_the_error_model_keys() {
        assert_eq!(
            law("type = \"constant\"\nstd = 1"),
            Ok(TensionLaw::Constant { std: 1.0 })
        );
        assert_eq!(
            law("type = \"inverse\"\nc = 0.2\nd = 0.003"),
            Ok(TensionLaw::Inverse { c: 0.2, d: 0.003 })
        );
        assert_eq!(
            law("type = \"polynomial\"\ncoefficients = [1.0, -0.01]"),
            Ok(TensionLaw::Polynomial {
                coefficients: vec![1.0, -0.01]
            })
        );
        let l = TensionLaw::Linear { a: 1.0, b: -0.5 };
        assert_eq!(law(&toml::to_string(&l).unwrap()), Ok(l));
    }

    #[test]
    fn old_keys_and_stray_keys_say_what_to_write() {
        let e = law("model = \"inverse\"\nc = 0.2\nd = 0.003").unwrap_err();
        assert!(
            e.contains("`model` is now `type`: write `type = \"inverse\"`"),
            "{e}"
        );
        let e = law("type = \"constant\"\nvalue = 1e-3").unwrap_err();
        assert!(e.contains("`value` is now `std`"), "{e}");
        let e = law("type = \"linear\"\na = 1.0\nc = 2.0").unwrap_err();
        assert!(
            e.contains("`c` is not a key of a `linear` law; its keys are `a`, `b`"),
            "{e}"
        );
        let e = law("type = \"linear\"\na = 1.0").unwrap_err();
        assert!(e.contains("missing field `b`"), "{e}");
        let e = law("a = 1.0\nb = 2.0").unwrap_err();
        assert!(e.contains("missing field `type`"), "{e}");
        let e = law("type = \"quadratic\"\na = 1.0").unwrap_err();
        assert!(e.contains("quadratic"), "{e}");
        let e = law("type = \"linear\"\na = 1.0\nb = 2.0\nslope = 3").unwrap_err();
        assert!(e.contains("unknown field `slope`"), "{e}");
    }

    #[test]
    fn validation_names_the_key() {
        let e = TensionLaw::<Vec<f64>>::Linear {
            a: f64::NAN,
            b: 0.0,
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "`linear` parameter `a` = NaN is not finite; fix: give a finite number in SI units"
        );
        let e = TensionLaw::Polynomial {
            coefficients: vec![1.0, f64::INFINITY],
        }
        .validate()
        .unwrap_err();
        assert!(e.message.contains("`coefficients[1]` = inf"), "{e}");
        assert!(
            TensionLaw::Polynomial {
                coefficients: vec![]
            }
            .validate()
            .is_err()
        );
        assert!(
            TensionLaw::<Vec<f64>>::Inverse { c: -1.0, d: 0.0 }
                .validate()
                .is_ok()
        );
    }

    #[test]
    fn zero_crossings_inside_a_tension_range_are_found() {
        let lin = TensionLaw::<Vec<f64>>::Linear {
            a: 9.213e-3,
            b: -3.8e-4,
        };
        let t = lin.non_positive_in(5.0, 500.0).unwrap();
        assert!((t - 9.213e-3 / 3.8e-4).abs() < 1e-9, "{t}");
        assert_eq!(lin.non_positive_in(5.0, 20.0), None);
        let inv = TensionLaw::<Vec<f64>>::Inverse { c: 0.2, d: -0.01 };
        assert!((inv.non_positive_in(5.0, 500.0).unwrap() - 20.0).abs() < 1e-9);
        let ok = TensionLaw::<Vec<f64>>::Inverse { c: 0.2, d: 0.003 };
        assert_eq!(ok.non_positive_in(5.0, 500.0), None);
        let poly = TensionLaw::Polynomial {
            coefficients: vec![1.0, -0.01],
        };
        assert_eq!(poly.non_positive_in(0.0, 256.0), Some(100.0));
        assert_eq!(
            TensionLaw::<Vec<f64>>::Constant { std: -1.0 }.non_positive_in(0.0, 1.0),
            None
        );
    }
}
