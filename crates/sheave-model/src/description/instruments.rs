//! The platform's instruments: `[ahrs]` and `[tracker]`.

use super::Error;
use super::checker::Checker;
use super::limits::{MAX_ANGLE_ERROR, MAX_LENGTH_ERROR};
use super::schema::{AhrsFile, TrackerFile};
use crate::robot::{Ahrs, Tracker};

/// The AHRS: three accuracies (roll, pitch, yaw), each in `[0, MAX_ANGLE_ERROR]` rad.
pub(super) fn ahrs(a: &AhrsFile, ck: &Checker<'_>) -> Result<Ahrs, Error> {
    let accuracy = ck.vec3(&a.accuracy, "ahrs.accuracy")?;
    for (v, name) in accuracy.iter().zip(["roll", "pitch", "yaw"]) {
        if *v < 0.0 {
            return Err(ck.err(
                a.accuracy.span(),
                "ahrs.accuracy",
                format!("the {name} accuracy must not be negative, got {v}"),
                "give [roll, pitch, yaw] accuracies in rad, each >= 0",
            ));
        }
    }
    ck.vec3_at_most(
        &a.accuracy,
        "ahrs.accuracy",
        ["roll", "pitch", "yaw"],
        MAX_ANGLE_ERROR,
        "rad",
    )?;
    Ok(Ahrs {
        model: a.model.clone(),
        accuracy,
    })
}

/// The ground-truth tracker's accuracies.
pub(super) fn tracker(t: &TrackerFile, ck: &Checker<'_>) -> Result<Tracker, Error> {
    Ok(Tracker {
        model: t.model.clone(),
        position_accuracy: ck.non_negative_at_most(
            &t.position_accuracy,
            "tracker.position_accuracy",
            "m",
            MAX_LENGTH_ERROR,
            "m",
        )?,
        rotation_accuracy: ck.non_negative_at_most(
            &t.rotation_accuracy,
            "tracker.rotation_accuracy",
            "rad",
            MAX_ANGLE_ERROR,
            "rad",
        )?,
    })
}
