//! The one progress bar of the experiments and the `sheave` tool: drawn on stderr when
//! stderr is a terminal, nothing otherwise (so piped or captured output is the result
//! alone).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Whether the experiments draw progress bars.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Progress {
    /// No bars (a library caller's default).
    #[default]
    Hidden,
    /// Bars on stderr, when stderr is a terminal.
    Terminal,
}

impl Progress {
    /// A bar of `len` steps labelled `what` (hidden for [`Progress::Hidden`]).
    pub fn bar(self, len: u64, what: &str) -> ProgressBar {
        match self {
            Progress::Hidden => ProgressBar::hidden(),
            Progress::Terminal => bar(len, what),
        }
    }
}

/// A bar of `len` steps labelled `what`, hidden unless stderr is a terminal.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
            .expect("static template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}
