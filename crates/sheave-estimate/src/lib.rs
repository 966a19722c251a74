//! # sheave-estimate
//!
//! Measurement channels, error models, least-squares solvers and the pose estimator.
//! The objective, for one sample with measurements `z_i`:
//!
//! `min_zeta f(zeta) = 1/2 sum_i w_i r_i(zeta)^2`, `r_i = h_i(zeta) - z_i` (wrapped for
//! angles), `w_i = 1 / e_i^2`, `e_i = error_model_i(tau_i)`.
//!
//! | term | module |
//! |---|---|
//! | `h_i`, its Jacobian row, `z_i` | [`channel`] |
//! | `e_i` | [`error_model`] |
//! | which channels, with which `e_i` | [`channel_set`] (`models/*.toml`) |
//! | the minimisation | [`solver`] |
//! | samples, warm starts | [`estimator`], [`dataset`] (from `sheave-model`) |
//! | plausibility, covariance diagnostics, run figures | [`quality`] |
//! | checking a channel's analytic row | [`jacobian_check`] |

#![deny(missing_docs)]

pub mod channel;
pub mod channel_set;
pub mod effect_model;
pub mod error_model;
pub mod estimator;
pub mod jacobian_check;
pub mod quality;
pub mod solver;

pub use channel::{Channel, EvalContext, EvalError, ResidualKind};
pub use channel_set::{ChannelSet, ChannelSpec, PLAUSIBLE_ERROR};
pub use effect_model::EffectModel;
pub use error_model::{ErrorModel, ErrorModelError};
pub use estimator::{
    Diagnostics, Estimator, Implausible, InitialGuess, SIGMA_LIMITS, SampleEstimate, Summary,
    Workspace,
};
/// The dataset, defined in `sheave-model` (shared with the simulator), re-exported for
/// the estimator's users.
pub use sheave_model::{Dataset, dataset};
pub use solver::{
    AnySolver, GaussNewton, LevenbergMarquardt, SolveReport, Solver, Status, Termination,
};
