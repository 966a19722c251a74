//! The one located error of sheave: what is wrong, where, and how to fix it.
//!
//! Every crate reports bad input with this type, so every error prints the same way,
//! on one line: `WHERE: WHAT; fix: HOW` (`docs/cli.md`, "Errors"). The typed errors of
//! the computations (`GeometryError`, a statics failure, an evaluation error) say
//! *what* went wrong; the layer that knows the file, row or sample wraps them into an
//! [`Error`] with its [`Location`] and a hint.
//!
//! ```
//! use sheave_model::{Error, Location};
//! let e = Error::new(
//!     Location::text("robots/tiny.toml", 12, 5, "cable[2].stiffness"),
//!     "must be positive, got -1",
//!     "give a positive value in N",
//! );
//! assert_eq!(
//!     e.to_string(),
//!     "robots/tiny.toml:12:5: `cable[2].stiffness`: must be positive, got -1; fix: give a positive value in N"
//! );
//! // A check that does not know where its input came from leaves the place to its caller.
//! let unplaced = Error::unplaced("cable 9 does not exist", "use an index of the robot's cables");
//! let placed = unplaced.at(Location::other("models/my.toml, channel 3"));
//! assert!(placed.to_string().starts_with("models/my.toml, channel 3: cable 9"));
//! ```

use std::fmt::{self, Write as _};

/// Where a problem is.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Location {
    /// Not yet placed: the caller that knows the file or sample adds it with
    /// [`Error::at`].
    #[default]
    Unplaced,
    /// A place in a text file (TOML): the file, 1-based line and character column (0
    /// when unknown), and the dotted key path (`cable[2].anchor.i`) when known.
    Text {
        /// The file, as the caller named it.
        file: String,
        /// 1-based line, 0 when unknown.
        line: usize,
        /// 1-based character column, 0 when unknown.
        column: usize,
        /// Dotted key path, empty when unknown.
        key: String,
    },
    /// A cell of a table (a dataset CSV): the file, its 1-based line (the header is
    /// line 1; 0 when not about a line), the 1-based data row and the column's name.
    Table {
        /// The file.
        file: String,
        /// 1-based line in the file, 0 when not about a line.
        line: usize,
        /// 1-based data row (the first row after the header is row 1), when about
        /// one; differs from `line - 1` after a quoted cell holding a newline.
        row: Option<usize>,
        /// The column's name, when about one.
        column: Option<String>,
    },
    /// Any other place, said in words: a trajectory sample, a cable at a time, an
    /// effect of a file, a command-line option.
    Other(String),
}

impl Location {
    /// A place in a text file; `line`, `column` 0 and `key` empty when unknown.
    pub fn text(
        file: impl Into<String>,
        line: usize,
        column: usize,
        key: impl Into<String>,
    ) -> Self {
        Location::Text {
            file: file.into(),
            line,
            column,
            key: key.into(),
        }
    }

    /// A cell, row or column of a table file.
    pub fn table(
        file: impl Into<String>,
        line: usize,
        row: Option<usize>,
        column: Option<String>,
    ) -> Self {
        Location::Table {
            file: file.into(),
            line,
            row,
            column,
        }
    }

    /// A place said in words.
    pub fn other(place: impl Into<String>) -> Self {
        Location::Other(place.into())
    }

    /// The file, when the place is in one.
    pub fn file(&self) -> Option<&str> {
        match self {
            Location::Text { file, .. } | Location::Table { file, .. } => Some(file),
            Location::Unplaced | Location::Other(_) => None,
        }
    }

    /// The 1-based character column, when known.
    pub fn column(&self) -> Option<usize> {
        match self {
            Location::Text { column, .. } if *column > 0 => Some(*column),
            _ => None,
        }
    }

    /// The key path of a text file's place, or the column name of a table's, when
    /// known.
    pub fn key(&self) -> Option<&str> {
        match self {
            Location::Text { key, .. } if !key.is_empty() => Some(key),
            Location::Table {
                column: Some(c), ..
            } => Some(c),
            _ => None,
        }
    }

    /// The 1-based line in the file, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            Location::Text { line, .. } | Location::Table { line, .. } if *line > 0 => Some(*line),
            _ => None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Unplaced => Ok(()),
            Location::Text {
                file,
                line,
                column,
                key,
            } => {
                f.write_str(file)?;
                if *line > 0 {
                    write!(f, ":{line}:{column}")?;
                }
                if !key.is_empty() {
                    write!(f, ": `{key}`")?;
                }
                Ok(())
            }
            Location::Table {
                file,
                line,
                row,
                column,
            } => {
                f.write_str(file)?;
                if *line > 0 {
                    write!(f, ":{line}")?;
                    if let Some(r) = row {
                        write!(f, " (row {r})")?;
                    }
                }
                if let Some(c) = column {
                    write!(f, ", column `{c}`")?;
                }
                Ok(())
            }
            Location::Other(s) => f.write_str(s),
        }
    }
}

/// A problem with sheave's input: what is wrong, where, and how to fix it. Printed on
/// one line as `WHERE: WHAT; fix: HOW` (without `WHERE: ` while unplaced, without
/// `; fix: HOW` when there is no hint).
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    /// Where the problem is.
    pub location: Location,
    /// What is wrong.
    pub message: String,
    /// How to fix it; empty when nothing better than the message can be said.
    pub hint: String,
}

impl Error {
    /// An error at `location`.
    pub fn new(location: Location, message: impl Into<String>, hint: impl Into<String>) -> Self {
        Error {
            location,
            message: message.into(),
            hint: hint.into(),
        }
    }

    /// An error whose place the caller adds with [`Error::at`]: what a check of a
    /// value, a channel or an effect returns when it does not know the file.
    pub fn unplaced(message: impl Into<String>, hint: impl Into<String>) -> Self {
        Error::new(Location::Unplaced, message, hint)
    }

    /// An error at a place said in words.
    pub fn other(
        place: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        Error::new(Location::other(place), message, hint)
    }

    /// The same error at `location`.
    pub fn at(self, location: Location) -> Self {
        Error { location, ..self }
    }

    /// The same error, its place inside `outer` (a run, a step, a grid pose): the
    /// location becomes `OUTER: WHERE`, or `OUTER` while unplaced. Message and hint
    /// are kept.
    pub fn inside(self, outer: impl fmt::Display) -> Self {
        let location = match &self.location {
            Location::Unplaced => Location::other(outer.to_string()),
            inner => Location::other(format!("{outer}: {inner}")),
        };
        Error { location, ..self }
    }

    /// The same error with `hint` as its fix.
    pub fn with_hint(self, hint: impl Into<String>) -> Self {
        Error {
            hint: hint.into(),
            ..self
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.location != Location::Unplaced {
            write!(f, "{}: ", self.location)?;
        }
        write_one_line(f, &self.message)?;
        if !self.hint.is_empty() {
            f.write_str("; fix: ")?;
            write_one_line(f, &self.hint)?;
        }
        Ok(())
    }
}

/// Writes `text` with its control characters escaped (`\r`, `\n`, `\u{1b}`, ...), so
/// that an error stays one line whatever input it echoes: a parser's message may quote
/// a key or value that holds them.
fn write_one_line(f: &mut fmt::Formatter<'_>, text: &str) -> fmt::Result {
    if !text.chars().any(char::is_control) {
        return f.write_str(text);
    }
    for c in text.chars() {
        if c.is_control() {
            write!(f, "{}", c.escape_default())?;
        } else {
            f.write_char(c)?;
        }
    }
    Ok(())
}

impl std::error::Error for Error {}

/// The one-line text of the error, for a program whose errors are lines of text (the
/// `sheave` binary prints it and exits with code 2).
impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_echoing_control_characters_stays_one_line() {
        // A parser's message quoting a value with a carriage return, as toml's "unknown
        // variant" does.
        let e = Error::new(
            Location::text("s.toml", 7, 8, ""),
            "unknown variant `elas\rticity`\n",
            "use one of\tthese",
        );
        let line = e.to_string();
        assert_eq!(
            line,
            "s.toml:7:8: unknown variant `elas\\rticity`\\n; fix: use one of\\tthese"
        );
        assert!(!line.chars().any(char::is_control));
    }

    #[test]
    fn every_location_prints_before_the_message() {
        let t = Error::new(Location::text("a.toml", 0, 0, ""), "m", "h");
        assert_eq!(t.to_string(), "a.toml: m; fix: h");
        let t = Error::new(
            Location::table("d.csv", 3, Some(2), Some("l_1".into())),
            "m",
            "",
        );
        assert_eq!(t.to_string(), "d.csv:3 (row 2), column `l_1`: m");
        let t = Error::new(
            Location::table("d.csv", 0, None, Some("t".into())),
            "m",
            "h",
        );
        assert_eq!(t.to_string(), "d.csv, column `t`: m; fix: h");
        assert_eq!(Error::unplaced("m", "h").to_string(), "m; fix: h");
        assert_eq!(
            Error::other("sample 3", "m", "h").to_string(),
            "sample 3: m; fix: h"
        );
    }

    #[test]
    fn placing_keeps_the_message_and_hint() {
        let e = Error::unplaced("m", "h").at(Location::text("f", 2, 3, "k"));
        assert_eq!(e.to_string(), "f:2:3: `k`: m; fix: h");
        assert_eq!(e.location.file(), Some("f"));
        assert_eq!(e.location.line(), Some(2));
        assert_eq!(Location::other("x").line(), None);
        let nested = Error::other("cable 2", "m", "h").inside("run, step 4");
        assert_eq!(nested.to_string(), "run, step 4: cable 2: m; fix: h");
        let nested = Error::unplaced("m", "h").inside("run");
        assert_eq!(nested.to_string(), "run: m; fix: h");
    }
}
