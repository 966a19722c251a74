//! The CSV reader: a dataset from a file or from CSV text, every cell checked.

use super::columns::check_time;
use super::{Dataset, table_error};
use crate::description::echo_cell as echo;
use crate::{Error, Location};
use std::path::Path;

impl Dataset {
    /// Reads a dataset file.
    pub fn load(path: impl AsRef<Path>) -> Result<Dataset, Error> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = crate::description::read_text(path).map_err(|e| {
            Error::new(
                Location::table(file.clone(), e.location().0, None, None),
                e.message("dataset"),
                e.hint("check the path"),
            )
        })?;
        Dataset::from_csv_str(&text, &file)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn from_csv_str(text: &str, file: &str) -> Result<Dataset, Error> {
        let err = |line: usize, column: Option<&str>, message: String, hint: &str| {
            table_error(file, line, None, column, message, hint)
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| {
                err(
                    1,
                    None,
                    format!("cannot read the header row: {e}"),
                    "the first line must name the columns, comma-separated",
                )
            })?
            .clone();
        let columns: Vec<String> = headers.iter().map(str::to_string).collect();
        let (index, t_col) = super::columns::index_columns(file, &columns)?;
        let mut data = Vec::new();
        let mut lines = Vec::new();
        let mut last_t = f64::NEG_INFINITY;
        let mut rows = Vec::new();
        for (r, rec) in rdr.records().enumerate() {
            let at_row = |mut e: Error| {
                if let Location::Table { row, .. } = &mut e.location {
                    *row = Some(r + 1);
                }
                e
            };
            let rec = rec.map_err(|e| {
                let pos = e.position().cloned();
                let line = pos.as_ref().map(|p| p.line() as usize).unwrap_or(0);
                // The record the reader could not split: an odd number of quotes from
                // its start on is a quote that never closes (the reader then takes the
                // rest of the file as one cell, and reports a cell count).
                let rest = pos
                    .as_ref()
                    .and_then(|p| text.get(p.byte() as usize..))
                    .unwrap_or("");
                let quotes = rest.bytes().filter(|&b| b == b'"').count();
                at_row(if quotes % 2 == 1 {
                    err(
                        line,
                        None,
                        "a quoted cell starting on this row is never closed (unterminated quote)"
                            .into(),
                        "close the quote with `\"`, or remove it",
                    )
                } else {
                    err(
                        line,
                        None,
                        format!("malformed CSV row: {e}"),
                        "give every row as many cells as the header has columns",
                    )
                })
            })?;
            let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
            let err = |line, column, message, hint| at_row(err(line, column, message, hint));
            for (k, cell) in rec.iter().enumerate() {
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    match cell.parse::<f64>() {
                        Ok(v) if v.is_finite() => v,
                        Ok(_) => {
                            return Err(err(
                                line,
                                Some(&columns[k]),
                                format!("`{}` is not a finite number", echo(cell)),
                                "give a finite number in SI units, or leave the cell empty if the value is missing",
                            ));
                        }
                        Err(_) => {
                            return Err(err(
                                line,
                                Some(&columns[k]),
                                format!("`{}` is not a number", echo(cell)),
                                "give a number in SI units, or leave the cell empty if the value is missing",
                            ));
                        }
                    }
                };
                data.push(v);
            }
            let t = data[data.len() - columns.len() + t_col];
            check_time(t, last_t, true)
                .map_err(|(message, hint)| err(line, Some("t"), message, hint))?;
            last_t = t;
            lines.push(line);
            rows.push(r + 1);
        }
        Ok(Dataset {
            source: file.to_string(),
            columns,
            index,
            data,
            lines,
            rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_locates_errors() {
        let d =
            Dataset::from_csv_str("t,l_1,segment\n0,1.5,0\n0.1,,0\n0.2,1.6,1\n", "d.csv").unwrap();
        assert_eq!(d.len(), 3);
        assert!(d.value(1, 1).is_nan());
        assert_eq!(d.segments(), vec![0..2, 2..3]);
        let e = Dataset::from_csv_str("t,l_1\n0,1.5\n0.1,abc\n", "d.csv").unwrap_err();
        assert_eq!(e.location.line(), Some(3));
        assert_eq!(e.location.key(), Some("l_1"));
        assert!(
            e.to_string()
                .starts_with("d.csv:3 (row 2), column `l_1`: `abc` is not a number"),
            "{e}"
        );
        let e = Dataset::from_csv_str("t,l_1\n0,NaN\n", "d.csv").unwrap_err();
        assert!(e.message.contains("not a finite number"));
        let e = Dataset::from_csv_str("time,l_1\n0,1\n", "d.csv").unwrap_err();
        assert_eq!(e.location.key(), Some("t"));
    }
}
