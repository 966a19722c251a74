//! The located error of effect and scenario files: what is wrong, where, how to fix it.

use std::fmt;

/// An error in an effects file (a scenario, a truth file, a diagnosis result) or in an
/// effect's parameters: one line with where, what and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct EffectsError {
    /// Where: `file:line:column`, or the file and the effect.
    pub location: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl EffectsError {
    /// Builds an error from its three parts.
    pub fn new(
        location: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        EffectsError {
            location: location.into(),
            message: message.into(),
            hint: hint.into(),
        }
    }
}

impl fmt::Display for EffectsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.message)?;
        if !self.hint.is_empty() {
            write!(f, "; fix: {}", self.hint)?;
        }
        Ok(())
    }
}

impl std::error::Error for EffectsError {}
