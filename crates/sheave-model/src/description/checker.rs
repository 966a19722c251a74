//! Located checks of single values: finiteness, sign, fixed array length and the
//! plausible ranges of [`super::limits`].

use super::schema::{SArr, SF64};
use super::{Error, Location, line_column};
use nalgebra::Vector3;
use std::ops::Range;

/// Turns problems at a span of the file into [`Error`]s.
pub(super) struct Checker<'a> {
    pub text: &'a str,
    pub file: &'a str,
}

/// Prints a magnitude readably: plain for ordinary values, exponent form otherwise
/// (a 309-digit 1e308 helps nobody).
pub(super) fn show(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Checker<'_> {
    pub fn err(&self, span: Range<usize>, key: &str, message: String, hint: &str) -> Error {
        let (line, column) = if span.is_empty() && span.start == 0 {
            (0, 0)
        } else {
            line_column(self.text, span.start)
        };
        Error::new(Location::text(self.file, line, column, key), message, hint)
    }

    pub fn finite(&self, v: &SF64, key: &str) -> Result<f64, Error> {
        if v.get_ref().is_finite() {
            Ok(*v.get_ref())
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("{} is not a finite number", v.get_ref()),
                "give a finite value in SI units",
            ))
        }
    }

    pub fn positive(&self, v: &SF64, key: &str, unit: &str) -> Result<f64, Error> {
        let x = self.finite(v, key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("must be positive, got {x}"),
                &format!("give a positive value in {unit}"),
            ))
        }
    }

    pub fn non_negative(&self, v: &SF64, key: &str, unit: &str) -> Result<f64, Error> {
        let x = self.finite(v, key)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("must not be negative, got {x}"),
                &format!("give a value >= 0 in {unit}"),
            ))
        }
    }

    /// `x` (already finite) must satisfy `|x| <= max`; `what` names it in the message
    /// (`"x = "` for an array component, empty for a scalar key).
    pub fn at_most(
        &self,
        span: Range<usize>,
        key: &str,
        what: &str,
        x: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, Error> {
        if x.abs() <= max {
            Ok(x)
        } else {
            Err(self.err(
                span,
                key,
                format!(
                    "{what}{} {unit} is outside the plausible range -{} to {} {unit}",
                    show(x),
                    show(max),
                    show(max)
                ),
                "give a physically plausible value in SI units; docs/robots.md lists the accepted range of every key",
            ))
        }
    }

    /// A positive scalar no larger than `max`.
    pub fn positive_at_most(
        &self,
        v: &SF64,
        key: &str,
        unit_hint: &str,
        max: f64,
        unit: &str,
    ) -> Result<f64, Error> {
        let x = self.positive(v, key, unit_hint)?;
        self.at_most(v.span(), key, "", x, max, unit)
    }

    /// A non-negative scalar no larger than `max`.
    pub fn non_negative_at_most(
        &self,
        v: &SF64,
        key: &str,
        unit_hint: &str,
        max: f64,
        unit: &str,
    ) -> Result<f64, Error> {
        let x = self.non_negative(v, key, unit_hint)?;
        self.at_most(v.span(), key, "", x, max, unit)
    }

    /// A finite scalar of magnitude at most `max`.
    pub fn finite_at_most(&self, v: &SF64, key: &str, max: f64, unit: &str) -> Result<f64, Error> {
        let x = self.finite(v, key)?;
        self.at_most(v.span(), key, "", x, max, unit)
    }

    /// Exactly `N` values; `names` lists them for the hint (e.g. `[x, y, z] in m`).
    pub fn exact<const N: usize>(
        &self,
        v: &SArr,
        key: &str,
        names: &str,
    ) -> Result<[f64; N], Error> {
        let a = v.get_ref();
        if a.len() != N {
            return Err(self.err(
                v.span(),
                key,
                format!("has {} values, expected {N}", a.len()),
                &format!("give exactly {N} values: {names}"),
            ));
        }
        let mut out = [0.0; N];
        out.copy_from_slice(a);
        Ok(out)
    }

    /// Three finite numbers.
    pub fn vec3(&self, v: &SArr, key: &str) -> Result<Vector3<f64>, Error> {
        let a: [f64; 3] = self.exact(v, key, "three numbers in SI units")?;
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vector3::new(a[0], a[1], a[2]))
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("{a:?} has a non-finite component"),
                "give three finite numbers in SI units",
            ))
        }
    }

    /// Three finite numbers, each of magnitude at most `max`; `names` are the
    /// components' names (`["x", "y", "z"]`).
    pub fn vec3_at_most(
        &self,
        v: &SArr,
        key: &str,
        names: [&str; 3],
        max: f64,
        unit: &str,
    ) -> Result<Vector3<f64>, Error> {
        let x = self.vec3(v, key)?;
        for (c, n) in x.iter().zip(names) {
            self.at_most(v.span(), key, &format!("{n} = "), *c, max, unit)?;
        }
        Ok(x)
    }

    /// A point (m), each coordinate within [`super::limits::MAX_COORDINATE`].
    pub fn point(&self, v: &SArr, key: &str) -> Result<Vector3<f64>, Error> {
        self.vec3_at_most(v, key, ["x", "y", "z"], super::limits::MAX_COORDINATE, "m")
    }
}
