//! Errors of the controllers: what is wrong, where, and how to fix it, on one line.

use sheave_sim::SimError;
use std::fmt;

/// A controller, sensor or closed-loop failure.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlError {
    /// Where (cable, time, pose, cycle).
    pub location: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl ControlError {
    /// Builds an error from its three parts.
    pub fn new(
        location: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        ControlError {
            location: location.into(),
            message: message.into(),
            hint: hint.into(),
        }
    }
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {} ({})", self.location, self.message, self.hint)
    }
}

impl std::error::Error for ControlError {}

impl From<SimError> for ControlError {
    fn from(e: SimError) -> Self {
        ControlError::new(e.location, e.message, e.hint)
    }
}
