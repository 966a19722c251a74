//! The located error of a dataset (file, line, row, column, what is wrong, how to
//! fix it).

use std::fmt;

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

/// A cell as echoed in an error message: the one rule of
/// [`sheave_model::description::echo_cell`].
pub(super) use sheave_model::description::echo_cell as echo;
