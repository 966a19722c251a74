//! # sheave-effects
//!
//! The effect vocabulary of sheave: the unmodelled effects that make a real cable
//! robot differ from the estimator's simple model (elastic, sagging, creeping cables,
//! calibration errors, sensor errors, latency, noise), named by one `type` tag each,
//! with SI parameters, parsed from `[[effect]]` tables and validated against a robot.
//!
//! It sits below both users of the vocabulary (`docs/architecture.md`):
//! - the simulator (`sheave-sim`) applies an effect's *physics* to the true machine;
//! - the estimator (`sheave-estimate`) adds an effect's *measurement model* to its
//!   predictions (`docs/effects.md`), so an effect found in a log is added to the
//!   estimator by name.
//!
//! A scenario, a truth file written by `sheave simulate --truth` and an effects file
//! for `sheave estimate --effects` are one format ([`scenario::Scenario`]).
//!
//! | module | what |
//! |---|---|
//! | [`Signal`], [`ChannelGroup`] | dataset signals and channel groups (defined in `sheave-model`) |
//! | [`effects`] | the [`Effect`] trait and every built-in effect |
//! | [`perturbations`] | the aggregate of a scenario's parameters |
//! | [`envelope`] | tension-dependent envelopes of noise effects |
//! | [`cable_law`] | the strain law of a cable (elasticity, toe region) |
//! | [`catenary`] | Irvine's elastic catenary (sag) |
//! | [`scenario`] | the effects file: `[[effect]]` tables, `[homing]`, provenance |
//!
//! Bad input is reported with the one located error of sheave,
//! [`sheave_model::Error`]: an effect's check returns it unplaced, and the scenario
//! places it at the effect's `[[effect]]` table.

#![deny(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod cable_law;
pub mod catenary;
pub mod effects;
pub mod envelope;
pub mod perturbations;
pub mod scenario;

pub use cable_law::CableLaw;
pub use effects::{ApplyContext, Effect, TAGS};
pub use envelope::Envelope;
pub use perturbations::Perturbations;
pub use scenario::{Homing, Scenario};
pub use sheave_model::signal::{ChannelGroup, Signal};
