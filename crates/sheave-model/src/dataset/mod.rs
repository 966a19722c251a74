//! Datasets in the CSV format of `docs/datasets.md`: a header row, then one row per
//! sample; `t` is required and increasing; empty cells are missing values. A cell that
//! is not a finite number is an error naming the file, row and column
//! ([`Location::Table`]).
//!
//! One columnar type, [`Dataset`], for every crate: the simulator builds one row by row
//! ([`Dataset::push_row`]) and writes it ([`Dataset::write_csv`]); the estimator, the
//! identification and the diagnosis read one from a file ([`Dataset::load`]) or take
//! the simulator's as it is, without a CSV text round trip.

mod columns;
mod in_memory;
mod read;
mod write;

use crate::{Error, Location, Signal};
use std::collections::HashMap;

/// A dataset held in memory, row-major; a missing (empty) cell is NaN. Every other
/// value is finite: the reader, [`Dataset::from_columns`] and [`Dataset::push_row`]
/// refuse anything else, so a dataset never holds an infinite value or a NaN that is
/// not a missing cell.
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

impl Dataset {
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

    /// Index of the column of `signal`.
    pub fn signal(&self, signal: Signal) -> Option<usize> {
        self.column(&signal.column())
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
    pub fn error_at(&self, row: usize, col: Option<usize>, message: String, hint: &str) -> Error {
        Error::new(
            Location::table(
                self.source.clone(),
                self.lines.get(row).copied().unwrap_or(0),
                self.rows.get(row).copied(),
                col.map(|c| self.columns[c].clone()),
            ),
            message,
            hint,
        )
    }

    /// An error about a missing column.
    pub fn missing_column(&self, name: &str, needed_by: &str) -> Error {
        Error::new(
            Location::table(self.source.clone(), 1, None, Some(name.to_string())),
            format!("the column is missing, and {needed_by} needs it"),
            format!(
                "add a `{name}` column (docs/datasets.md lists the dataset columns), or remove what needs it"
            ),
        )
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

    /// Contiguous runs of rows with the same `segment` id (one run when there is no
    /// `segment` column), as row ranges.
    pub fn segments(&self) -> Vec<std::ops::Range<usize>> {
        let Some(c) = self.signal(Signal::Segment) else {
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

/// An error at a place of the table `file` (line 0: not about a line).
fn table_error(
    file: &str,
    line: usize,
    row: Option<usize>,
    column: Option<&str>,
    message: String,
    hint: &str,
) -> Error {
    Error::new(
        Location::table(file, line, row, column.map(str::to_string)),
        message,
        hint,
    )
}
