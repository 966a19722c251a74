//! Checks a measurement channel's analytic pose-Jacobian row against central finite
//! differences of its prediction, with the oracle of
//! [`sheave_model::jacobian_check`] (step and tolerance explained there).
//!
//! A user who writes a [`Channel`] runs [`check_channel`] on poses of the workspace in
//! a test; sheave runs the same check on every built-in channel
//! (`tests/jacobians.rs`).
//!
//! ```
//! use sheave_estimate::channel::CableLength;
//! use sheave_estimate::jacobian_check::check_channel;
//! use sheave_model::jacobian_check::Tolerance;
//! use sheave_model::{Pose, Robot};
//!
//! let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/irma4u.toml");
//! let robot = Robot::load(dir).unwrap();
//! let x = Pose::new(0.1, -0.1, 0.6, 0.05, -0.04, 0.3).to_vector();
//! let worst = check_channel(&CableLength { cable: 2 }, &robot, &x, &Tolerance::default())
//!     .unwrap();
//! assert!(worst < 1.0);
//! ```

pub use sheave_model::jacobian_check::{Mismatch, Tolerance};

use crate::channel::{Channel, EvalContext, EvalError, ResidualKind};
use sheave_model::jacobian_check::{central_difference, compare};
use sheave_model::{PoseVector, Robot};

/// Why a channel failed its Jacobian check.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChannelCheckError {
    /// The prediction failed at the pose or at a pose one step away.
    #[error("channel `{channel}`: prediction failed: {source}")]
    Eval {
        /// Channel label.
        channel: String,
        /// The failure.
        source: EvalError,
    },
    /// The prediction or its row is not finite.
    #[error("channel `{channel}`: non-finite prediction {value} or row {row:?}")]
    NonFinite {
        /// Channel label.
        channel: String,
        /// Predicted value.
        value: f64,
        /// Analytic row.
        row: [f64; 6],
    },
    /// A component disagrees with the finite difference.
    #[error(
        "channel `{channel}`: {}\n  analytic row {:?}\n  fd row       {:?}",
        rows.mismatch,
        rows.analytic,
        rows.finite_difference
    )]
    Mismatch {
        /// Channel label.
        channel: String,
        /// The rows and the failing component.
        rows: Box<RowMismatch>,
    },
}

/// The rows compared when a channel fails its check.
#[derive(Clone, Debug, PartialEq)]
pub struct RowMismatch {
    /// The failing component.
    pub mismatch: Mismatch,
    /// The analytic row.
    pub analytic: [f64; 6],
    /// The finite-difference row.
    pub finite_difference: [f64; 6],
}

/// Compares `channel`'s analytic row at pose `x` of `robot` with central differences
/// of its prediction (wrapped to (-pi, pi] for [`ResidualKind::Angle`] channels).
///
/// Returns the worst `error / tolerance` (below 1: pass). Each evaluation uses a
/// fresh context, so a channel that caches state across calls is checked as the
/// estimator uses it.
pub fn check_channel(
    channel: &dyn Channel,
    robot: &Robot,
    x: &PoseVector,
    tolerance: &Tolerance,
) -> Result<f64, ChannelCheckError> {
    let mut cache = vec![None; robot.cable_count()];
    let eval_err = |source| ChannelCheckError::Eval {
        channel: channel.label(),
        source,
    };
    let (value, analytic) = channel
        .predict(&mut EvalContext::new(robot, x, &mut cache))
        .map_err(eval_err)?;
    if !(value.is_finite() && analytic.iter().all(|a| a.is_finite())) {
        return Err(ChannelCheckError::NonFinite {
            channel: channel.label(),
            value,
            row: analytic,
        });
    }
    let angle = channel.residual_kind() == ResidualKind::Angle;
    let fd = central_difference(
        |xk| {
            channel
                .predict(&mut EvalContext::new(robot, xk, &mut cache))
                .map(|(v, _)| v)
        },
        x,
        tolerance.step,
        angle,
    )
    .map_err(eval_err)?;
    compare(&analytic, &fd, tolerance).map_err(|mismatch| ChannelCheckError::Mismatch {
        channel: channel.label(),
        rows: Box::new(RowMismatch {
            mismatch,
            analytic,
            finite_difference: fd,
        }),
    })
}
