//! Controllers: the standard IK controller and the DCLM correction controller of the
//! DCLM paper (Fig. 3, Eq. 2, Eq. 3).
//!
//! # What "length" means on each side
//! - `l_d = IK(x_d)`: *geometric* lengths D to A of the nominal model at the desired
//!   pose (the controller's model; pulley model as in the paper).
//! - The command sent to the winches is an *encoder* length (unstretched cable paid
//!   out, referred to the homing): `l_cmd = l_d + u`. Under load the true geometric
//!   length is `L0 (1 + eps(tau))`, longer than the paid-out length, so `l_d` alone
//!   leaves the platform off target (the plain IK error).
//! - `l_hat` (Eq. 2) is a *geometric* length measured by the laser:
//!   `l_hat = beta_d r + (l_off1 + l_off2) + l_laser,smooth`. `l_hat' = IK(FK(l_hat))`
//!   is the consistent geometric length set closest to it.
//! - `delta_l = l_d - l_hat'`, `u[k] = u[k-1] + K_I delta_l[k]`: if a cable is
//!   stretched (true geometric length longer than `l_d`), `delta_l < 0` and `u`
//!   reels it in. The fixed point is `l_hat' = l_d`, i.e. the *true geometric* length
//!   equals `l_d`, whatever the stretch and creep (tested in
//!   `tests/closed_loop.rs`).
//!
//! # Timing
//! The controller is ticked every `tick` (1 ms, as in the paper's TwinCAT part: LPF1
//! and Eq. 2 each millisecond). Every `cycle` it takes a snapshot of the filtered
//! lengths and runs FK + IK; the correction becomes available `latency` later (the
//! paper: 1.7 s, the processing time of its Python FK), and is then blended in
//! linearly over `blend` (paper: "smoothly ... within 1 second"; linear is *assumed*).
//!
//! The pieces: [`DclmConfig`] and [`FkTiming`] (`config.rs`), [`DclmController`]
//! (`dclm.rs`), and the [`StandardController`] here.

mod config;
mod dclm;

pub use config::{DclmConfig, FkTiming};
pub use dclm::DclmController;

use crate::fk::{LengthModel, model_lengths};
use sheave_model::Error;
use sheave_model::{PoseVector, Robot};

/// The standard controller (the grey area of Fig. 3): `l_d = IK(x_d)`, no feedback.
#[derive(Clone, Debug)]
pub struct StandardController {
    robot: Robot,
    model: LengthModel,
}

impl StandardController {
    /// The IK controller of `robot` in `model`.
    pub fn new(robot: &Robot, model: LengthModel) -> StandardController {
        StandardController {
            robot: robot.clone(),
            model,
        }
    }

    /// Commanded lengths for the desired pose `x_d` (written to `out`, m).
    pub fn command(&self, x_d: &PoseVector, out: &mut [f64]) -> Result<(), Error> {
        model_lengths(&self.robot, self.model, x_d, out)
    }
}
