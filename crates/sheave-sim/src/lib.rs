//! # sheave-sim
//!
//! The physics simulator of sheave (issue 3): it plays the real machine for the
//! estimator. See `docs/simulator.md` for the models, equations, parameters and limits.
#![deny(missing_docs)]
// Numeric kernels index several parallel per-cable arrays in one loop; index loops are
// clearer there than zipped iterators, and solver return tuples are local plumbing.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod catenary;
pub mod dataset;
pub mod effects;
pub mod envelope;
pub mod error;
pub mod kinematics;
pub mod scenario;
pub mod simulator;
pub mod statics;
pub mod trajectory;

pub use dataset::{Dataset, HomingTruth, Sample, Truth};
pub use effects::{Channel, ChannelGroup, Effect, Perturbations};
pub use envelope::Envelope;
pub use error::{SimError, StaticsError};
pub use scenario::Scenario;
pub use simulator::{Simulator, TrueState};
pub use statics::{CableLaw, Equilibrium, Machine, StaticsOptions};
pub use trajectory::{Step, Trajectory, TrajectorySource};
