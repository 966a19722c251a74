#![doc = include_str!("../../../README.md")]
//!
//! # The facade
//!
//! This crate is the way in: one dependency, `sheave`, gives the whole library.
//!
//! | path | what | crate |
//! |---|---|---|
//! | [`prelude`] | the imports an application needs: `use sheave::prelude::*;` | |
//! | [`model`] | robot files, validation, kinematics, cable interference | `sheave-model` |
//! | [`estimate`] | channels, error models, solvers, datasets, the estimator | `sheave-estimate` |
//! | [`effects`] | the vocabulary of unmodelled effects and effects files | `sheave-effects` |
//! | [`nalgebra`], [`serde`], [`typetag`] | the versions sheave is built with | |
//!
//! The most used items are also at the top level ([`Robot`], [`Estimator`],
//! [`SampleEstimate`], [`PoseVector`], ...).
//!
//! **Reading these docs.** Build them with `cargo doc --workspace --no-deps --open` in
//! the repository, or `cargo doc --open` in a crate that depends on sheave. The
//! facade's re-exports link to the pages of the crate that defines each item, where the
//! signatures show sheave's own type names ([`PoseVector`] rather than the nalgebra
//! matrix type behind it; rustdoc spells aliases out when it copies an item into
//! another crate's pages, so the facade links instead of copying).
//!
//! **Extension points and their dependencies.** A user channel or error model is
//! registered with `#[typetag::serde]` and derives serde's traits
//! (`tests/custom_channel.rs` and `tests/custom_error_model.rs` are worked examples).
//! Both macros are available through this crate: `use sheave::typetag;` makes
//! `#[typetag::serde]` resolve, and serde's derives take `#[serde(crate =
//! "sheave::serde")]`; or add `serde = { version = "1", features = ["derive"] }` and
//! `typetag = "0.2"` to your `Cargo.toml` (the versions sheave uses; Cargo unifies
//! them). Vectors and matrices are nalgebra 0.35's, re-exported as [`nalgebra`].
//!
//! ```
//! use sheave::prelude::*;
//! use sheave::{serde, typetag};
//!
//! /// A constant error, 1 mm plus 1 % of the tension in kN.
//! #[derive(Debug, serde::Serialize, serde::Deserialize)]
//! #[serde(crate = "sheave::serde")]
//! struct Millimetre;
//!
//! #[typetag::serde(name = "millimetre")]
//! impl ErrorModel for Millimetre {
//!     fn expected_error(&self, aux: Option<f64>) -> Result<f64, ErrorModelError> {
//!         Ok(1e-3 + 1e-5 * aux.unwrap_or(0.0).max(0.0))
//!     }
//! }
//! assert_eq!(Millimetre.expected_error(None).unwrap(), 1e-3);
//! let x: sheave::nalgebra::Vector3<f64> = sheave::nalgebra::Vector3::z();
//! assert_eq!(x.norm(), 1.0);
//!
//! // The types the estimator's and the model's signatures name, all reachable here.
//! fn _names(
//!     _: sheave::SampleEstimate,
//!     _: sheave::Workspace,
//!     _: sheave::Builtin,
//!     _: sheave::PoseFrame,
//!     _: sheave::PoseVector,
//!     _: sheave::CableState,
//!     _: sheave::GeometryError,
//! ) {
//! }
//! ```

#![deny(missing_docs)]

/// Robot descriptions (`robots/*.toml`, `docs/robots.md`), their validation into a
/// [`Robot`], and the kinematics of the cables
/// (`docs/kinematics.md`): poses and rotations ([`Pose`],
/// [`PoseVector`], [`PoseFrame`]),
/// the swivel pulley and point anchor
/// ([`CableState`],
/// [`GeometryError`]), and the closest approach of the
/// cables at a pose ([`interference`](sheave_model::interference)).
///
/// Everything of the crate `sheave-model`, re-exported; its own pages list every
/// item.
pub mod model {
    #[doc(no_inline)]
    pub use sheave_model::*;
}

/// Pose estimation (`docs/estimation.md`): measurement channels
/// ([`Channel`], the built-in ones as
/// [`Builtin`]), error models
/// ([`ErrorModel`]), the error-model files
/// ([`ChannelSet`]), datasets
/// ([`Dataset`], defined in `sheave-model` and shared with the simulator,
/// `docs/datasets.md`), the solvers and the estimator
/// ([`Estimator`], one
/// [`SampleEstimate`] per sample, a reusable
/// [`Workspace`] for allocation-free solves), and the
/// effect-aware measurement model ([`EffectModel`]).
///
/// Everything of the crate `sheave-estimate`, re-exported; its own pages list every
/// item.
pub mod estimate {
    #[doc(no_inline)]
    pub use sheave_estimate::*;
}

/// The vocabulary of unmodelled effects (`docs/effects.md`): the
/// [`Effect`](sheave_effects::Effect) trait and every built-in effect, effects files
/// and scenarios ([`Scenario`](sheave_effects::Scenario)), tension envelopes, cable
/// laws and the elastic catenary.
///
/// Everything of the crate `sheave-effects`, re-exported; its own pages list every
/// item.
pub mod effects {
    #[doc(no_inline)]
    pub use sheave_effects::*;
}

#[doc(no_inline)]
pub use nalgebra;
#[doc(no_inline)]
pub use serde;
#[doc(no_inline)]
pub use typetag;

#[doc(no_inline)]
pub use sheave_estimate::EffectModel;
#[doc(no_inline)]
pub use sheave_estimate::channel::Builtin;
#[doc(no_inline)]
pub use sheave_estimate::{
    Channel, ChannelSet, ChannelSpec, Dataset, ErrorModel, Estimator, GaussNewton,
    LevenbergMarquardt, SampleEstimate, SolveReport, Solver, Status, Summary, Workspace,
};
#[doc(no_inline)]
pub use sheave_model::{
    CableState, Error, GeometryError, Location, Pose, PoseFrame, PoseVector, Robot, RobotClass,
};

/// The imports a user needs: `use sheave::prelude::*;`.
pub mod prelude {
    #[doc(no_inline)]
    pub use sheave_effects::{Effect, Scenario};
    #[doc(no_inline)]
    pub use sheave_estimate::channel::{
        AhrsPitch, AhrsRoll, AhrsYaw, CableLength, Channel, EvalContext, EvalError, LaserLength,
        ResidualKind, SwivelAngle,
    };
    #[doc(no_inline)]
    pub use sheave_estimate::effect_model::{EffectParams, Layout, RowEffects};
    #[doc(no_inline)]
    pub use sheave_estimate::error_model::{
        Constant, ErrorModel, ErrorModelError, Inverse, Linear, Polynomial,
    };
    #[doc(no_inline)]
    pub use sheave_estimate::{
        AnySolver, ChannelSet, ChannelSpec, Dataset, EffectModel, Estimator, GaussNewton,
        InitialGuess, LevenbergMarquardt, SampleEstimate, SolveReport, Solver, Status, Summary,
        Termination,
    };
    #[doc(no_inline)]
    pub use sheave_model::{
        Error, Location, Pose, PoseVector, Robot, RobotClass, TensionLaw, wrap_angle,
    };
}
