//! The dataset signals: what a column of a log holds, and the channel groups that
//! latency and noise effects name.

use crate::Robot;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A dataset signal: one column (or, for `gt_*`, one coordinate) of the dataset CSV
/// format of `docs/datasets.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Signal {
    /// `l_<i>`: cable length from the winch encoder (1-based cable index).
    Length(usize),
    /// `sigma_<i>`: swivel angle.
    Swivel(usize),
    /// `tau_<i>`: load-cell tension.
    Tension(usize),
    /// `laser_<i>`: laser distance.
    Laser(usize),
    /// `roll`, from the AHRS.
    Roll,
    /// `pitch`, from the AHRS.
    Pitch,
    /// `yaw`, from the AHRS.
    Yaw,
    /// `gt_x` ... `gt_yaw` (index 0..6 in pose-vector order), from the tracker.
    Truth(usize),
    /// `payload`: the payload mass column.
    Payload,
}

impl Signal {
    /// The CSV column name.
    pub fn column(&self) -> String {
        const GT: [&str; 6] = ["gt_x", "gt_y", "gt_z", "gt_roll", "gt_pitch", "gt_yaw"];
        match self {
            Signal::Length(i) => format!("l_{i}"),
            Signal::Swivel(i) => format!("sigma_{i}"),
            Signal::Tension(i) => format!("tau_{i}"),
            Signal::Laser(i) => format!("laser_{i}"),
            Signal::Roll => "roll".into(),
            Signal::Pitch => "pitch".into(),
            Signal::Yaw => "yaw".into(),
            Signal::Truth(k) => GT[*k].into(),
            Signal::Payload => "payload".into(),
        }
    }

    /// Every channel that depends on the machine's true pose or tensions: what a
    /// physical effect (one that changes the machine rather than a sensor) perturbs.
    /// The encoder lengths are not among them: under position control they follow the
    /// command whatever the machine does.
    pub fn physical(robot: &Robot) -> Vec<Signal> {
        let mut v = Vec::new();
        for c in robot.cables() {
            v.push(Signal::Swivel(c.index));
            v.push(Signal::Tension(c.index));
            v.push(Signal::Laser(c.index));
        }
        v.extend([Signal::Roll, Signal::Pitch, Signal::Yaw]);
        v.extend((0..6).map(Signal::Truth));
        v
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.column())
    }
}

/// A group of channels, as latency and noise effects name them in files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChannelGroup {
    /// Winch-encoder lengths `l_<i>`.
    Length,
    /// Swivel angles `sigma_<i>`.
    Swivel,
    /// Load-cell tensions `tau_<i>`.
    Tension,
    /// Laser distances `laser_<i>`.
    Laser,
    /// AHRS roll, pitch, yaw.
    Ahrs,
    /// Tracker ground truth `gt_*`.
    Truth,
}

impl ChannelGroup {
    /// The channels of this group on `robot`.
    pub fn channels(&self, robot: &Robot) -> Vec<Signal> {
        let idx = robot.cables().iter().map(|c| c.index);
        match self {
            ChannelGroup::Length => idx.map(Signal::Length).collect(),
            ChannelGroup::Swivel => idx.map(Signal::Swivel).collect(),
            ChannelGroup::Tension => idx.map(Signal::Tension).collect(),
            ChannelGroup::Laser => idx.map(Signal::Laser).collect(),
            ChannelGroup::Ahrs => vec![Signal::Roll, Signal::Pitch, Signal::Yaw],
            ChannelGroup::Truth => (0..6).map(Signal::Truth).collect(),
        }
    }
}
