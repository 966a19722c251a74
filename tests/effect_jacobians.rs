//! Placeholder, written by the effect-Jacobian property tests.
