//! Plain and effect-aware pose estimation for the diagnosis's pose-error figures,
//! with constant error models at the noise floors.

use crate::residuals::LoggedChannel;
use sheave_estimate::channel::{
    AhrsPitch, AhrsRoll, AhrsYaw, Builtin, CableLength, LaserLength, SwivelAngle,
};
use sheave_estimate::error_model::Constant;
use sheave_estimate::{
    AnySolver, ChannelSet, ChannelSpec, Dataset, EffectModel, Estimator, GaussNewton,
    SampleEstimate, Summary, Termination,
};
use sheave_model::{Error, Robot, Signal};
use std::collections::BTreeMap;

pub(super) fn specs(channels: &[LoggedChannel], floors: &[f64]) -> Vec<ChannelSpec> {
    channels
        .iter()
        .zip(floors)
        .map(|(c, &f)| {
            let e = Constant { std: f.max(1e-9) };
            match c.builtin {
                Builtin::CableLength(i) => ChannelSpec::new(CableLength { cable: i }, e),
                Builtin::SwivelAngle(i) => ChannelSpec::new(SwivelAngle { cable: i }, e),
                Builtin::Laser(i, _) => ChannelSpec::new(
                    LaserLength {
                        cable: i,
                        offset: None,
                    },
                    e,
                ),
                Builtin::Ahrs(0) => ChannelSpec::new(AhrsRoll {}, e),
                Builtin::Ahrs(1) => ChannelSpec::new(AhrsPitch {}, e),
                Builtin::Ahrs(_) => ChannelSpec::new(AhrsYaw {}, e),
            }
        })
        .collect()
}

/// Constant error models at the diagnosis's floors, one per channel of `floors`
/// (what the noise-like effects come out as; `sheave fit-errors` fits
/// tension-dependent envelopes to the same log).
pub fn floor_models(robot: &Robot, floors: &BTreeMap<String, f64>) -> Result<ChannelSet, Error> {
    let (channels, _) = {
        let mut v = Vec::new();
        for c in robot.cables() {
            let i = c.index;
            for (name, b) in [
                (Signal::Length(i).column(), Builtin::CableLength(i)),
                (Signal::Swivel(i).column(), Builtin::SwivelAngle(i)),
                (Signal::Laser(i).column(), Builtin::Laser(i, 0.0)),
            ] {
                if floors.contains_key(&name) {
                    v.push((name, b));
                }
            }
        }
        for (k, s) in Signal::AHRS.iter().enumerate() {
            if floors.contains_key(&s.column()) {
                v.push((s.column(), Builtin::Ahrs(k)));
            }
        }
        (v, ())
    };
    let logged: Vec<LoggedChannel> = channels
        .iter()
        .map(|(name, b)| LoggedChannel {
            name: name.clone(),
            builtin: *b,
            cable: None,
            angle: false,
            group: 0,
        })
        .collect();
    let fl: Vec<f64> = channels.iter().map(|(n, _)| floors[n]).collect();
    ChannelSet::new(specs(&logged, &fl), robot)
}

/// Estimates `data` to the least-squares optimum (`Termination::to_optimum`) with the
/// error models of `errors` (else `set_specs`), with the effect model `model` if any.
fn estimates(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    model: Option<&EffectModel>,
    data: &Dataset,
) -> Option<Vec<SampleEstimate>> {
    let set = match errors {
        Some(p) => ChannelSet::load(p, robot).ok()?,
        None => ChannelSet::new(set_specs, robot).ok()?,
    };
    let solver = AnySolver::GaussNewton(GaussNewton {
        termination: Termination::to_optimum(),
        ..GaussNewton::default()
    });
    let mut est = Estimator::with_solver(robot.clone(), set, solver);
    if let Some(m) = model {
        est = est.with_effects(m.clone());
    }
    est.estimate(data).ok()
}

/// Per-row position errors of plain estimation of `data` (m; NaN where a solve failed).
pub(super) fn pose_errors(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    data: &Dataset,
) -> Option<Vec<f64>> {
    let r = estimates(robot, set_specs, errors, None, data)?;
    Some(
        r.iter()
            .map(|e| e.position_error.unwrap_or(f64::NAN))
            .collect(),
    )
}

/// Mean position and orientation errors of estimating `data` (with `model` if any).
pub(super) fn pose_error(
    robot: &Robot,
    set_specs: Vec<ChannelSpec>,
    errors: Option<&str>,
    model: Option<&EffectModel>,
    data: &Dataset,
) -> Option<(f64, f64)> {
    let s = Summary::of(&estimates(robot, set_specs, errors, model, data)?);
    Some((s.pos_err_mean?, s.ori_err_mean?))
}
