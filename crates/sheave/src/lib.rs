#![doc = include_str!("../../../README.md")]
#![deny(missing_docs)]

pub use sheave_effects as effects;
pub use sheave_estimate as estimate;
pub use sheave_model as model;

pub use sheave_estimate::EffectModel;
pub use sheave_estimate::{
    Channel, ChannelSet, ChannelSpec, Dataset, ErrorModel, Estimator, GaussNewton,
    LevenbergMarquardt, SolveReport, Solver, Status, Summary,
};
pub use sheave_model::{Pose, Robot, RobotClass};

/// The two imports a user needs: `use sheave::prelude::*;`.
pub mod prelude {
    pub use sheave_effects::{Effect, Scenario};
    pub use sheave_estimate::channel::{
        AhrsPitch, AhrsRoll, AhrsYaw, CableLength, Channel, EvalContext, EvalError, LaserLength,
        ResidualKind, SwivelAngle,
    };
    pub use sheave_estimate::effect_model::{EffectParams, Layout, RowEffects};
    pub use sheave_estimate::error_model::{
        Constant, ErrorModel, ErrorModelError, Inverse, Linear, Polynomial,
    };
    pub use sheave_estimate::{
        AnySolver, ChannelSet, ChannelSpec, Dataset, EffectModel, Estimator, GaussNewton,
        InitialGuess, LevenbergMarquardt, SolveReport, Solver, Status, Summary, Termination,
    };
    pub use sheave_model::{Pose, PoseVector, Robot, RobotClass, wrap_angle};
}
