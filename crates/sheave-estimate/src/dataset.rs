//! Datasets in the CSV format of `docs/datasets.md`: a header row, then one row per
//! sample; `t` is required and increasing; empty cells are missing values. A cell that
//! is not a finite number is an error naming the file, row and column.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

/// A problem in a dataset file.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetError {
    /// The file.
    pub file: String,
    /// 1-based line in the file (the header is line 1), 0 when not about a line.
    pub line: usize,
    /// 1-based data row (the first row after the header is row 1), when the problem
    /// is about one; differs from `line - 1` after a quoted cell holding a newline.
    pub row: Option<usize>,
    /// The column, when the problem is about one.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl fmt::Display for DatasetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if let Some(r) = self.row {
                write!(f, " (row {r})")?;
            }
        }
        if let Some(c) = &self.column {
            write!(f, ", column `{c}`")?;
        }
        write!(f, ": {}", self.message)?;
        if !self.hint.is_empty() {
            write!(f, "; fix: {}", self.hint)?;
        }
        Ok(())
    }
}

impl std::error::Error for DatasetError {}

/// A dataset held in memory, row-major; a missing (empty) cell is NaN.
#[derive(Clone, Debug)]
pub struct Dataset {
    source: String,
    columns: Vec<String>,
    index: HashMap<String, usize>,
    data: Vec<f64>,
    lines: Vec<usize>,
    /// 1-based data-row number of each row in its file.
    rows: Vec<usize>,
}

/// At most this many characters of a cell are echoed in an error message.
const ECHO_CHARS: usize = 40;

/// A cell as echoed in an error message, on one line (control characters such as a
/// quoted newline escaped): whole when short, else its first [`ECHO_CHARS`]
/// characters and its length.
fn echo(cell: &str) -> String {
    let escape = |c: char| -> String {
        if c.is_control() {
            c.escape_default().collect()
        } else {
            c.to_string()
        }
    };
    if cell.chars().count() <= ECHO_CHARS {
        cell.chars().map(escape).collect()
    } else {
        let head: String = cell.chars().take(ECHO_CHARS).map(escape).collect();
        format!("{head}... ({} bytes)", cell.len())
    }
}

impl Dataset {
    /// Reads a dataset file.
    pub fn load(path: impl AsRef<Path>) -> Result<Dataset, DatasetError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = sheave_model::description::read_text(path).map_err(|e| DatasetError {
            file: file.clone(),
            line: e.location().0,
            column: None,
            row: None,
            message: e.message("dataset"),
            hint: e.hint("check the path"),
        })?;
        Dataset::from_csv_str(&text, &file)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn from_csv_str(text: &str, file: &str) -> Result<Dataset, DatasetError> {
        let err = |line: usize, column: Option<&str>, message: String, hint: &str| DatasetError {
            file: file.to_string(),
            line,
            row: None,
            column: column.map(str::to_string),
            message,
            hint: hint.to_string(),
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
        let mut index = HashMap::new();
        for (k, c) in columns.iter().enumerate() {
            if c.is_empty() {
                return Err(err(
                    1,
                    None,
                    format!("header column {} is empty", k + 1),
                    "name every column",
                ));
            }
            if index.insert(c.clone(), k).is_some() {
                return Err(err(
                    1,
                    Some(c),
                    "the column appears twice in the header".into(),
                    "keep one column of each name",
                ));
            }
        }
        let Some(&t_col) = index.get("t") else {
            return Err(err(
                1,
                Some("t"),
                "the required time column is missing".into(),
                "add a `t` column of time stamps in seconds",
            ));
        };
        let mut data = Vec::new();
        let mut lines = Vec::new();
        let mut last_t = f64::NEG_INFINITY;
        let mut rows = Vec::new();
        for (r, rec) in rdr.records().enumerate() {
            let at_row = |e: DatasetError| DatasetError {
                row: Some(r + 1),
                ..e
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
            if t.is_nan() {
                return Err(err(
                    line,
                    Some("t"),
                    "the time stamp is empty".into(),
                    "give every row a time stamp",
                ));
            }
            if t < last_t {
                return Err(err(
                    line,
                    Some("t"),
                    format!("time goes backwards ({t} s after {last_t} s)"),
                    "sort the rows by time, or split runs with a `segment` column and increasing t within the file",
                ));
            }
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

    /// Where the data came from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Column names in file order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// Row `row` (0-based) as a slice in column order; NaN marks an empty cell.
    pub fn row(&self, row: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[row * n..(row + 1) * n]
    }

    /// Value at (row, column index); NaN when empty.
    pub fn value(&self, row: usize, col: usize) -> f64 {
        self.data[row * self.columns.len() + col]
    }

    /// File line of row `row` (0-based), for error messages.
    pub fn line(&self, row: usize) -> usize {
        self.lines[row]
    }

    /// An error about (row, column), located in the file.
    pub fn error_at(
        &self,
        row: usize,
        col: Option<usize>,
        message: String,
        hint: &str,
    ) -> DatasetError {
        DatasetError {
            file: self.source.clone(),
            line: self.lines.get(row).copied().unwrap_or(0),
            row: self.rows.get(row).copied(),
            column: col.map(|c| self.columns[c].clone()),
            message,
            hint: hint.to_string(),
        }
    }

    /// An error about a missing column.
    pub fn missing_column(&self, name: &str, needed_by: &str) -> DatasetError {
        DatasetError {
            file: self.source.clone(),
            line: 1,
            row: None,
            column: Some(name.to_string()),
            message: format!("the column is missing, and {needed_by} needs it"),
            hint: format!(
                "add a `{name}` column (docs/datasets.md lists the dataset columns), or remove what needs it"
            ),
        }
    }

    /// A dataset of the rows `rows` (in the order given), with their file lines kept
    /// for error messages; `source` names it.
    pub fn select(&self, rows: &[usize], source: &str) -> Dataset {
        let n = self.columns.len();
        let mut data = Vec::with_capacity(rows.len() * n);
        let mut lines = Vec::with_capacity(rows.len());
        let mut numbers = Vec::with_capacity(rows.len());
        for &r in rows {
            data.extend_from_slice(self.row(r));
            lines.push(self.lines[r]);
            numbers.push(self.rows[r]);
        }
        Dataset {
            source: source.to_string(),
            columns: self.columns.clone(),
            index: self.index.clone(),
            data,
            lines,
            rows: numbers,
        }
    }

    /// Checks that every column is one the dataset format knows for `robot`
    /// (docs/datasets.md): `t`, `segment`, `payload`, `l_<i>`, `sigma_<i>`, `tau_<i>`,
    /// `laser_<i>` for a cable `i` of the robot, `roll`, `pitch`, `yaw`, `gt_*` and
    /// `cmd_*` pose columns, or a column a channel of `set` reads. Anything else (a
    /// typo, `l_5` on a 4-cable robot) is an error naming the column: it would
    /// otherwise be ignored without a word.
    pub fn check_columns(
        &self,
        robot: &sheave_model::Robot,
        set: &crate::ChannelSet,
    ) -> Result<(), DatasetError> {
        const POSE: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
        let known = |c: &str| -> bool {
            if matches!(c, "t" | "segment" | "payload" | "roll" | "pitch" | "yaw") {
                return true;
            }
            for prefix in ["gt_", "cmd_"] {
                if c.strip_prefix(prefix).is_some_and(|p| POSE.contains(&p)) {
                    return true;
                }
            }
            for prefix in ["l_", "sigma_", "tau_", "laser_"] {
                if let Some(i) = c.strip_prefix(prefix)
                    && let Ok(i) = i.parse::<usize>()
                    && robot.cable(i).is_some()
                    && i.to_string() == c[prefix.len()..]
                {
                    return true;
                }
            }
            set.specs.iter().any(|s| {
                s.channel.measurement_column() == c || s.channel.aux_column().as_deref() == Some(c)
            })
        };
        match self.columns.iter().find(|c| !known(c)) {
            None => Ok(()),
            Some(c) => Err(DatasetError {
                file: self.source.clone(),
                line: 1,
                row: None,
                column: Some(c.clone()),
                message: format!(
                    "the column is not a dataset column for robot `{}` (cables 1 to {})",
                    robot.name,
                    robot.cable_count()
                ),
                hint: "rename or remove the column; docs/datasets.md lists the columns".into(),
            }),
        }
    }

    /// The six columns `<prefix>x ... <prefix>yaw` (e.g. `gt_`), if all present.
    pub fn pose_columns(&self, prefix: &str) -> Option<[usize; 6]> {
        let names = ["x", "y", "z", "roll", "pitch", "yaw"];
        let mut out = [0; 6];
        for (k, n) in names.iter().enumerate() {
            out[k] = self.column(&format!("{prefix}{n}"))?;
        }
        Some(out)
    }

    /// Contiguous runs of rows with the same `segment` id (one run when there is no
    /// `segment` column), as row ranges.
    pub fn segments(&self) -> Vec<std::ops::Range<usize>> {
        let Some(c) = self.column("segment") else {
            let whole = 0..self.len();
            return if self.is_empty() {
                Vec::new()
            } else {
                std::iter::once(whole).collect()
            };
        };
        let mut out = Vec::new();
        let mut start = 0;
        for r in 1..self.len() {
            let (a, b) = (self.value(r - 1, c), self.value(r, c));
            if !(a == b || (a.is_nan() && b.is_nan())) {
                out.push(start..r);
                start = r;
            }
        }
        if !self.is_empty() {
            out.push(start..self.len());
        }
        out
    }
}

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
    pub fn from_columns(
        source: &str,
        columns: &[&str],
        data: Vec<f64>,
    ) -> Result<Dataset, DatasetError> {
        let err = |line: usize, column: Option<&str>, message: String, hint: &str| DatasetError {
            file: source.to_string(),
            line,
            // Line `r + 2` holds data row `r + 1`; the header (line 1) has no row.
            row: line.checked_sub(1).filter(|&r| r > 0),
            column: column.map(str::to_string),
            message,
            hint: hint.to_string(),
        };
        let columns: Vec<String> = columns.iter().map(|c| c.to_string()).collect();
        let mut index = HashMap::new();
        for (k, c) in columns.iter().enumerate() {
            if c.is_empty() {
                return Err(err(
                    1,
                    None,
                    format!("column {} is unnamed", k + 1),
                    "name every column",
                ));
            }
            if index.insert(c.clone(), k).is_some() {
                return Err(err(
                    1,
                    Some(c),
                    "the column appears twice".into(),
                    "keep one column of each name",
                ));
            }
        }
        let Some(&t_col) = index.get("t") else {
            return Err(err(
                1,
                Some("t"),
                "the required time column is missing".into(),
                "add a `t` column of time stamps in seconds",
            ));
        };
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
            if t.is_nan() {
                return Err(err(
                    line,
                    Some("t"),
                    "the time stamp is missing".into(),
                    "give every row a time stamp",
                ));
            }
            if t < last_t {
                return Err(err(
                    line,
                    Some("t"),
                    format!("time goes backwards ({t} s after {last_t} s)"),
                    "sort the rows by time, or split runs with a `segment` column and increasing t within the dataset",
                ));
            }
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
    fn reads_and_locates_errors() {
        let d =
            Dataset::from_csv_str("t,l_1,segment\n0,1.5,0\n0.1,,0\n0.2,1.6,1\n", "d.csv").unwrap();
        assert_eq!(d.len(), 3);
        assert!(d.value(1, 1).is_nan());
        assert_eq!(d.segments(), vec![0..2, 2..3]);
        let e = Dataset::from_csv_str("t,l_1\n0,1.5\n0.1,abc\n", "d.csv").unwrap_err();
        assert_eq!(e.line, 3);
        assert_eq!(e.column.as_deref(), Some("l_1"));
        assert!(
            e.to_string()
                .starts_with("d.csv:3 (row 2), column `l_1`: `abc` is not a number"),
            "{e}"
        );
        let e = Dataset::from_csv_str("t,l_1\n0,NaN\n", "d.csv").unwrap_err();
        assert!(e.message.contains("not a finite number"));
        let e = Dataset::from_csv_str("time,l_1\n0,1\n", "d.csv").unwrap_err();
        assert_eq!(e.column.as_deref(), Some("t"));
    }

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
        assert_eq!((e.line, e.column.as_deref()), (3, Some("l_1")));
        assert!(
            e.to_string()
                .starts_with("d:3 (row 2), column `l_1`: `inf` is not a finite number"),
            "{e}"
        );
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![0.2, 1.0, 0.1, 1.0]).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (3, Some("t")));
        assert!(e.message.contains("time goes backwards"), "{e}");
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![nan, 1.0]).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (2, Some("t")));
        let e = Dataset::from_columns("d", &["time", "l_1"], vec![0.0, 1.0]).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (1, Some("t")));
        let e = Dataset::from_columns("d", &["t", "t"], vec![0.0, 1.0]).unwrap_err();
        assert!(e.message.contains("twice"), "{e}");
        let e = Dataset::from_columns("d", &["t", ""], vec![0.0, 1.0]).unwrap_err();
        assert!(e.message.contains("unnamed"), "{e}");
        let e = Dataset::from_columns("d", &["t", "l_1"], vec![0.0, 1.0, 0.1]).unwrap_err();
        assert!(e.message.contains("whole rows"), "{e}");
    }
}
