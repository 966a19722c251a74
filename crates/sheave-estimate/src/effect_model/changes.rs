//! What an effect model changes in every built-in sensor reading at one pose: the
//! reading predicted by the nominal model beside the one predicted with the effects
//! (`docs/effects.md`; `sheave check --effects`).
//!
//! ```
//! use sheave_estimate::EffectModel;
//! use sheave_estimate::effect_model::changes::EffectChanges;
//! use sheave_model::Robot;
//! let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
//! let robot = Robot::load(format!("{dir}/robots/irma4u.toml")).unwrap();
//! let model = EffectModel::load(&robot, format!("{dir}/models/scenarios/irma4u-homing-offset.toml")).unwrap();
//! let ch = EffectChanges::at(&robot, &model, robot.home(), 0.0).unwrap();
//! assert!(ch.readings.iter().any(|r| r.change() != 0.0));
//! ```

use super::{EffectModel, RowEffects, static_tensions};
use crate::channel::{Builtin, EvalError};
use sheave_effects::{EffectsError, Signal};
use sheave_model::{GeometryError, Pose, Robot};

/// One reading with and without the effects.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The reading (its dataset column is [`Signal::column`]).
    pub signal: Signal,
    /// Predicted by the nominal model (m or rad).
    pub nominal: f64,
    /// Predicted with the effects.
    pub effect: f64,
}

impl Change {
    /// `effect - nominal`.
    pub fn change(&self) -> f64 {
        self.effect - self.nominal
    }
}

/// What an effect model changes at a pose, and its notes.
#[derive(Clone, Debug, PartialEq)]
pub struct EffectChanges {
    /// Every built-in reading of the robot: per cable (in file order) its encoder
    /// length, swivel angle and laser distance where fitted, then roll, pitch and yaw
    /// when the robot has an AHRS.
    pub readings: Vec<Change>,
    /// The model's notes ([`EffectModel::notes`]).
    pub notes: Vec<String>,
}

/// Why the changes could not be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChangesError {
    /// The nominal model could not be built for the robot.
    #[error("{0}")]
    Nominal(#[from] EffectsError),
    /// The nominal static tensions fail at the pose.
    #[error("at the pose: {0}")]
    Tensions(GeometryError),
    /// A reading's prediction fails at the pose.
    #[error("`{}` at the pose: {error}; choose a pose inside the workspace", signal.column())]
    Reading {
        /// The reading.
        signal: Signal,
        /// What failed.
        error: EvalError,
    },
}

impl EffectChanges {
    /// Every built-in reading of `robot` at `pose` predicted by the nominal model and
    /// by `model`, at `time` s since homing (for time-driven effects such as yaw drift).
    ///
    /// The tensions the predictions see are the nominal static tensions at the pose
    /// ([`static_tensions`]); a cable with zero tension there is marked unusable.
    pub fn at(
        robot: &Robot,
        model: &EffectModel,
        pose: &Pose,
        time: f64,
    ) -> Result<EffectChanges, ChangesError> {
        let nominal = EffectModel::nominal(robot)?;
        let x = pose.to_vector();
        let taus = static_tensions(robot, &x, None).map_err(ChangesError::Tensions)?;
        let mut row = RowEffects::new(robot.cable_count());
        row.t = time;
        for (c, t) in row.cables.iter_mut().zip(&taus) {
            c.tension = *t;
            c.usable = *t > 0.0;
        }
        let mut list = Vec::new();
        for c in robot.cables() {
            if c.sensors.encoder.is_some() {
                list.push((Signal::Length(c.index), Builtin::CableLength(c.index)));
            }
            if c.sensors.swivel_encoder.is_some() {
                list.push((Signal::Swivel(c.index), Builtin::SwivelAngle(c.index)));
            }
            if let Some(l) = &c.sensors.laser {
                list.push((Signal::Laser(c.index), Builtin::Laser(c.index, l.offset)));
            }
        }
        if robot.ahrs().is_some() {
            for (k, s) in [Signal::Roll, Signal::Pitch, Signal::Yaw]
                .into_iter()
                .enumerate()
            {
                list.push((s, Builtin::Ahrs(k)));
            }
        }
        let mut readings = Vec::with_capacity(list.len());
        for (signal, b) in list {
            let at = |m: &EffectModel| {
                m.predict(b, &x, &row, None)
                    .map(|v| v.0)
                    .map_err(|error| ChangesError::Reading { signal, error })
            };
            readings.push(Change {
                nominal: at(&nominal)?,
                effect: at(model)?,
                signal,
            });
        }
        Ok(EffectChanges {
            readings,
            notes: model.notes().to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> &'static str {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    }

    #[test]
    fn nominal_model_changes_nothing_and_lists_every_reading() {
        let robot = Robot::load(format!("{}/robots/irma4u.toml", dir())).unwrap();
        let model = EffectModel::nominal(&robot).unwrap();
        let ch = EffectChanges::at(&robot, &model, robot.home(), 0.0).unwrap();
        let n = robot.cable_count();
        let expect = robot
            .cables()
            .iter()
            .map(|c| {
                usize::from(c.sensors.encoder.is_some())
                    + usize::from(c.sensors.swivel_encoder.is_some())
                    + usize::from(c.sensors.laser.is_some())
            })
            .sum::<usize>()
            + if robot.ahrs().is_some() { 3 } else { 0 };
        assert!(n > 0);
        assert_eq!(ch.readings.len(), expect);
        assert_eq!(
            ch.readings[0].signal,
            Signal::Length(robot.cables()[0].index)
        );
        for r in &ch.readings {
            assert_eq!(r.change(), 0.0, "{:?}", r.signal);
            assert!(r.nominal.is_finite());
        }
    }

    #[test]
    fn yaw_drift_changes_yaw_with_time() {
        let robot = Robot::load(format!("{}/robots/irma4u.toml", dir())).unwrap();
        let model = EffectModel::load(
            &robot,
            format!("{}/models/scenarios/irma4u-yaw-drift.toml", dir()),
        )
        .unwrap();
        let yaw = |t: f64| {
            EffectChanges::at(&robot, &model, robot.home(), t)
                .unwrap()
                .readings
                .into_iter()
                .find(|r| r.signal == Signal::Yaw)
                .unwrap()
                .change()
        };
        assert_eq!(yaw(0.0), 0.0);
        assert!(yaw(30.0).abs() > 0.0);
    }

    #[test]
    fn reading_error_names_the_reading() {
        let e = ChangesError::Reading {
            signal: Signal::Swivel(3),
            error: EvalError::Geometry(GeometryError::OnSwivelAxis { cable: 3, s: 0.0 }),
        };
        assert!(e.to_string().starts_with("`sigma_3` at the pose: "), "{e}");
    }
}
