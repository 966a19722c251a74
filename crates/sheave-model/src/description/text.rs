//! Reading a text file for a loader: bounded in size, UTF-8 checked with the place of
//! the first invalid byte.

use super::line_column;
use std::path::Path;

/// Why a text file could not be read: see [`read_text`].
#[derive(Debug)]
pub enum ReadTextError {
    /// The file could not be read (missing, a directory, no permission).
    Io(std::io::Error),
    /// The file is not UTF-8 text: where its first invalid byte is (`offset` from 0,
    /// `line` and `column` 1-based).
    NotUtf8 {
        /// Byte offset of the first invalid byte.
        offset: usize,
        /// Its line.
        line: usize,
        /// Its column (in characters).
        column: usize,
    },
    /// The file is larger than [`MAX_TEXT_BYTES`] (an endless device, a wrong file).
    TooLarge,
}

/// The largest text file a loader reads: 1 GiB (assumed: a log of a few million
/// samples; a larger one, or an endless device such as `/dev/zero`, is refused).
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

impl ReadTextError {
    /// What is wrong, for a file that is a `what` (e.g. "robot file").
    pub fn message(&self, what: &str) -> String {
        match self {
            ReadTextError::Io(e) => format!("cannot read the {what}: {e}"),
            ReadTextError::NotUtf8 { offset, .. } => format!(
                "the {what} is not UTF-8 text (the byte at offset {offset} is not valid UTF-8)"
            ),
            ReadTextError::TooLarge => format!(
                "the {what} is larger than {} MiB, the most sheave reads",
                MAX_TEXT_BYTES >> 20
            ),
        }
    }

    /// How to fix it; `io_hint` is the loader's hint for an I/O error (the path).
    pub fn hint(&self, io_hint: &str) -> String {
        match self {
            ReadTextError::Io(_) => io_hint.to_string(),
            ReadTextError::NotUtf8 { .. } => "save it as UTF-8 text (plain ASCII is fine); a binary, compressed or otherwise encoded file cannot be read".into(),
            ReadTextError::TooLarge => "give the text file itself (not a device), or split it".into(),
        }
    }

    /// (line, column) of the problem, 1-based; (0, 0) when it has no place.
    pub fn location(&self) -> (usize, usize) {
        match self {
            ReadTextError::NotUtf8 { line, column, .. } => (*line, *column),
            _ => (0, 0),
        }
    }
}

/// Reads a text file for a loader: at most [`MAX_TEXT_BYTES`], UTF-8 (where its
/// first invalid byte is otherwise).
pub fn read_text(path: &Path) -> Result<String, ReadTextError> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_TEXT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(ReadTextError::Io)?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(ReadTextError::TooLarge);
    }
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(&e.as_bytes()[..offset]).unwrap_or_default();
        let (line, column) = line_column(before, offset);
        ReadTextError::NotUtf8 {
            offset,
            line,
            column,
        }
    })
}

/// At most this many characters of a file's text are echoed in an error message.
pub const ECHO_CHARS: usize = 40;

/// A cell or value as an error message echoes it, on one line (control characters
/// such as a quoted newline escaped): whole when short, else its first
/// [`ECHO_CHARS`] characters and its length in bytes.
///
/// ```
/// use sheave_model::description::echo_cell;
/// assert_eq!(echo_cell("1.5"), "1.5");
/// assert_eq!(echo_cell("2\n3"), "2\\n3");
/// assert_eq!(echo_cell(&"9".repeat(5000)), format!("{}... (5000 bytes)", "9".repeat(40)));
/// ```
pub fn echo_cell(cell: &str) -> String {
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
