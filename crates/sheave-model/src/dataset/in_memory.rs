//! The in-memory constructor: a dataset from values held in memory, with the checks
//! of the CSV reader.

use super::columns::check_time;
use super::{Dataset, table_error};
use crate::Error;

/// Building a dataset from values held in memory (e.g. a simulated run), without a
/// CSV text round trip.
impl Dataset {
    /// A dataset of the columns `columns` and the row-major values `data`
    /// (`columns.len()` values per row; NaN marks a missing value), `source` naming it
    /// in errors.
    ///
    /// The checks are those of [`Dataset::from_csv_str`]: every column named, once; a
    /// `t` column; every value finite or NaN (missing); every row time-stamped, with
    /// `t` non-decreasing. Row `r` (0-based) is numbered as line `r + 2` of the CSV
    /// file the same values would make (the header is line 1), so errors read the same.
    pub fn from_columns(source: &str, columns: &[&str], data: Vec<f64>) -> Result<Dataset, Error> {
        let err = |line: usize, column: Option<&str>, message: String, hint: &str| {
            // Line `r + 2` holds data row `r + 1`; the header (line 1) has no row.
            let row = line.checked_sub(1).filter(|&r| r > 0);
            table_error(source, line, row, column, message, hint)
        };
        let columns: Vec<String> = columns.iter().map(|c| c.to_string()).collect();
        let (index, t_col) = super::columns::index_columns(source, &columns)?;
        let n = columns.len();
        if !data.len().is_multiple_of(n) {
            return Err(err(
                0,
                None,
                format!(
                    "{} values do not make whole rows of {n} columns",
                    data.len()
                ),
                "give every row one value per column (NaN for a missing one)",
            ));
        }
        let rows = data.len() / n;
        let mut last_t = f64::NEG_INFINITY;
        for r in 0..rows {
            let line = r + 2;
            let row = &data[r * n..(r + 1) * n];
            if let Some(k) = row.iter().position(|v| v.is_infinite()) {
                return Err(err(
                    line,
                    Some(&columns[k]),
                    format!("`{}` is not a finite number", row[k]),
                    "give a finite number in SI units, or NaN if the value is missing",
                ));
            }
            let t = row[t_col];
            check_time(t, last_t, false)
                .map_err(|(message, hint)| err(line, Some("t"), message, hint))?;
            last_t = t;
        }
        Ok(Dataset {
            source: source.to_string(),
            columns,
            index,
            data,
            lines: (2..rows + 2).collect(),
            rows: (1..rows + 1).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_columns_matches_the_csv_reader() {
        let text = "t,l_1,segment\n0,1.5,0\n0.1,,0\n0.2,1.6,1\n";
        let csv = Dataset::from_csv_str(text, "d.csv").unwrap();
        let nan = f64::NAN;
        let d = Dataset::from_columns(
            "d.csv",
            &["t", "l_1", "segment"],
            vec![0.0, 1.5, 0.0, 0.1, nan, 0.0, 0.2, 1.6, 1.0],
        )
        .unwrap();
        assert_eq!(d.columns(), csv.columns());
        assert_eq!(d.len(), csv.len());
        for r in 0..d.len() {
            assert_eq!(d.line(r), csv.line(r));
            for (a, b) in d.row(r).iter().zip(csv.row(r)) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
        assert_eq!(d.segments(), vec![0..2, 2..3]);
        assert_eq!(d.column("l_1"), Some(1));
        assert_eq!(d.source(), "d.csv");
        assert!(
            Dataset::from_columns("e.csv", &["t"], Vec::new())
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn from_columns_refuses_what_the_csv_reader_refuses() {
        let nan = f64::NAN;
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![0.0, 1.0, 0.1, f64::INFINITY])
            .unwrap_err();
        assert_eq!(
            (e.location.line(), e.location.key()),
            (Some(3), Some("l_1"))
        );
        assert!(
            e.to_string()
                .starts_with("d:3 (row 2), column `l_1`: `inf` is not a finite number"),
            "{e}"
        );
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![0.2, 1.0, 0.1, 1.0]).unwrap_err();
        assert_eq!((e.location.line(), e.location.key()), (Some(3), Some("t")));
        assert!(e.message.contains("time goes backwards"), "{e}");
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![nan, 1.0]).unwrap_err();
        assert_eq!((e.location.line(), e.location.key()), (Some(2), Some("t")));
        let e = Dataset::from_columns("d", &["time", "l_1"], vec![0.0, 1.0]).unwrap_err();
        assert_eq!((e.location.line(), e.location.key()), (Some(1), Some("t")));
        let e = Dataset::from_columns("d", &["t", "t"], vec![0.0, 1.0]).unwrap_err();
        assert!(e.message.contains("twice"), "{e}");
        let e = Dataset::from_columns("d", &["t", ""], vec![0.0, 1.0]).unwrap_err();
        assert!(e.message.contains("unnamed"), "{e}");
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![0.0, 1.0, 0.1]).unwrap_err();
        assert!(e.message.contains("whole rows"), "{e}");
    }
}
