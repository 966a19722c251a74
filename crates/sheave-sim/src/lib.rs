//! # sheave-sim
//!
//! The physics simulator of sheave: it plays the real machine for the
//! estimator. See `docs/simulator.md` for the models, equations, parameters and limits.
#![deny(missing_docs)]
// Numeric kernels index several parallel per-cable arrays in one loop; index loops are
// clearer there than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod bounded;
pub mod dataset;
pub mod error;
pub mod kinematics;
pub mod pose_statics;
pub mod sanity;
pub mod simulator;
pub mod statics;
pub mod trajectory;

// The effect vocabulary lives in `sheave-effects`, below the simulator and the
// estimator; the simulator re-exports it under its historical paths.
pub use sheave_effects::{catenary, effects, envelope, scenario};

pub use dataset::{HomingTruth, Layout, Sample, Truth};
pub use error::StaticsError;
pub use sanity::{SanityLimits, SanityReport};
pub use scenario::Scenario;
pub use sheave_effects::{ChannelGroup, Effect, Envelope, Perturbations, Signal};
/// The dataset the simulator produces: the one columnar dataset of `sheave-model`.
pub use sheave_model::Dataset;
pub use simulator::{Simulator, TrueState};
pub use statics::{CableLaw, Equilibrium, IgsmSolution, Machine, StaticsOptions};
pub use trajectory::{Step, Trajectory, TrajectorySource};
