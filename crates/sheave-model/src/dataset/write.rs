//! Building a dataset row by row (the simulator's recorder) and writing it as CSV.

use super::columns::check_time;
use super::{Dataset, table_error};
use crate::{Error, Signal};
use std::io::Write;

impl Dataset {
    /// Makes room for `rows` more rows.
    pub fn reserve(&mut self, rows: usize) {
        self.data.reserve(rows * self.columns.len());
        self.lines.reserve(rows);
        self.rows.reserve(rows);
    }

    /// Appends a row: one value per column in column order, `None` for a missing
    /// value. The checks are those of [`Dataset::from_columns`]: a value that is not
    /// finite is refused (nothing is appended), as are a missing or decreasing `t` and
    /// a row of the wrong length. The row is numbered as the next line of the CSV file
    /// the dataset makes, so an error names the row and column it would have had.
    pub fn push_row(&mut self, values: &[Option<f64>]) -> Result<(), Error> {
        let n = self.columns.len();
        let r = self.len();
        let err = |column: Option<&str>, message: String, hint: &str| {
            table_error(&self.source, r + 2, Some(r + 1), column, message, hint)
        };
        if values.len() != n {
            return Err(err(
                None,
                format!("{} values for {n} columns", values.len()),
                "give one value per column (None for a missing one)",
            ));
        }
        if let Some(k) = values
            .iter()
            .position(|v| v.is_some_and(|x| !x.is_finite()))
        {
            return Err(err(
                Some(&self.columns[k]),
                format!("the value {} is not finite", values[k].unwrap_or(f64::NAN)),
                "give a finite number in SI units, or None if the value is missing",
            ));
        }
        let t_col = self.signal(Signal::Time).unwrap_or(0);
        let t = values[t_col].unwrap_or(f64::NAN);
        let last = r
            .checked_sub(1)
            .map_or(f64::NEG_INFINITY, |p| self.value(p, t_col));
        check_time(t, last, false).map_err(|(message, hint)| err(Some("t"), message, hint))?;
        self.data
            .extend(values.iter().map(|v| v.unwrap_or(f64::NAN)));
        self.lines.push(r + 2);
        self.rows.push(r + 1);
        Ok(())
    }

    /// Replaces every present value `v` of column `col` by `f(v)` (missing cells stay
    /// missing). A result that is not finite is refused, naming its row, and then no
    /// value is replaced.
    pub fn update_column(
        &mut self,
        col: usize,
        mut f: impl FnMut(f64) -> f64,
    ) -> Result<(), Error> {
        let n = self.columns.len();
        let mut new = Vec::with_capacity(self.len());
        for r in 0..self.len() {
            let v = self.data[r * n + col];
            let x = if v.is_nan() { v } else { f(v) };
            if !v.is_nan() && !x.is_finite() {
                return Err(self.error_at(
                    r,
                    Some(col),
                    format!("the value {x} is not finite"),
                    "keep the transformed values finite",
                ));
            }
            new.push(x);
        }
        for (r, x) in new.into_iter().enumerate() {
            self.data[r * n + col] = x;
        }
        Ok(())
    }

    /// Writes the CSV: the header row, then one line per row, values in `{}`
    /// formatting of f64 (so they round-trip exactly and the bytes depend only on the
    /// values), an empty cell for a missing value, the `segment` column as an integer.
    ///
    /// A dataset never holds a value that is not finite (its constructors refuse one,
    /// [`Dataset::push_row`] before the row is appended), so nothing non-finite can be
    /// written: the refusal happens before anything is written.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        use std::fmt::Write as _;
        writeln!(w, "{}", self.columns.join(","))?;
        let segment = self.signal(Signal::Segment);
        let mut line = String::with_capacity(512);
        for r in 0..self.len() {
            line.clear();
            for (k, &x) in self.row(r).iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                if x.is_nan() {
                    continue;
                }
                // `segment` is an integer id; a non-integer one (read from a file)
                // is written as it was read.
                if Some(k) == segment && x == x.trunc() && x.abs() < 9.0e15 {
                    let _ = write!(line, "{}", x as i64);
                } else {
                    let _ = write!(line, "{x}");
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Location;

    fn built() -> Dataset {
        let mut d =
            Dataset::from_columns("sim", &["t", "l_1", "tau_1", "segment"], Vec::new()).unwrap();
        d.push_row(&[Some(0.0), Some(1.5), None, Some(0.0)])
            .unwrap();
        d.push_row(&[Some(0.1), Some(0.1 + 0.2), Some(40.25), Some(-3.0)])
            .unwrap();
        d
    }

    /// The bytes: `{}` formatting, empty cells for missing values, an integer segment;
    /// and they read back to the very values.
    #[test]
    fn writes_what_the_reader_reads_back() {
        let d = built();
        let mut buf = Vec::new();
        d.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(
            text,
            "t,l_1,tau_1,segment\n0,1.5,,0\n0.1,0.30000000000000004,40.25,-3\n"
        );
        let back = Dataset::from_csv_str(&text, "sim").unwrap();
        for r in 0..d.len() {
            assert_eq!(d.line(r), back.line(r));
            for (a, b) in d.row(r).iter().zip(back.row(r)) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
    }

    /// A value that is not finite is refused with its row and column, and nothing of
    /// the row is kept.
    #[test]
    fn push_row_refuses_non_finite_values_with_row_and_column() {
        let mut d = built();
        let e = d
            .push_row(&[Some(0.2), Some(1.0), Some(f64::NAN), Some(1.0)])
            .unwrap_err();
        assert_eq!(
            e.location,
            Location::table("sim", 4, Some(3), Some("tau_1".into()))
        );
        assert!(
            e.to_string()
                .starts_with("sim:4 (row 3), column `tau_1`: the value NaN is not finite"),
            "{e}"
        );
        assert_eq!(d.len(), 2);
        let e = d
            .push_row(&[Some(0.05), Some(1.0), None, Some(1.0)])
            .unwrap_err();
        assert!(e.message.contains("time goes backwards"), "{e}");
        assert!(d.push_row(&[None, Some(1.0), None, Some(1.0)]).is_err());
        assert!(d.push_row(&[Some(1.0)]).is_err());
        assert_eq!(d.len(), 2);
        // Row 2's result is infinite: refused there, and row 1 keeps its value.
        let e = d
            .update_column(1, |v| if v < 1.0 { v / 0.0 } else { v + 1.0 })
            .unwrap_err();
        assert_eq!(e.location.key(), Some("l_1"));
        assert_eq!(
            d.value(0, 1),
            1.5,
            "nothing is replaced when a value is refused"
        );
        let mut d = built();
        d.update_column(2, |v| 2.0 * v).unwrap();
        assert_eq!(d.value(1, 2), 80.5);
        assert!(d.value(0, 2).is_nan(), "a missing cell stays missing");
    }
}
