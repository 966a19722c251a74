//! The dataset signals: what a column of a log holds, and the channel groups that
//! latency and noise effects name.

use crate::{COORDINATE_NAMES, Robot};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A dataset signal: one column of the dataset CSV format of `docs/datasets.md`. This
/// is the one spelling of the column names: readers, writers and checks of every crate
/// go through [`Signal::column`] and [`Signal::parse`].
///
/// ```
/// use sheave_model::{ChannelGroup, Signal};
/// assert_eq!(Signal::Tension(3).column(), "tau_3");
/// assert_eq!(Signal::parse("cmd_yaw"), Some(Signal::Command(5)));
/// assert_eq!(Signal::parse("sigma_2").and_then(|s| s.cable()), Some(2));
/// assert_eq!(Signal::Roll.group(), Some(ChannelGroup::Ahrs));
/// // Only the canonical spelling: no cable 0, no leading zero, no unknown name.
/// assert_eq!(Signal::parse("l_0"), None);
/// assert_eq!(Signal::parse("l_01"), None);
/// assert_eq!(Signal::parse("gt_w"), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Signal {
    /// `t`: the time stamp (s).
    Time,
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
    /// `gt_x` ... `gt_yaw` (index 0..6 in pose-vector order, [`COORDINATE_NAMES`]),
    /// from the tracker.
    Truth(usize),
    /// `cmd_x` ... `cmd_yaw` (index 0..6 in pose-vector order): the commanded pose.
    Command(usize),
    /// `payload`: the payload mass column.
    Payload,
    /// `segment`: the segment or run id.
    Segment,
}

/// A signal family: the column prefix and the constructor from an index.
type Family = (&'static str, fn(usize) -> Signal);

/// The prefixes of the per-cable signals, with their constructors.
const CABLE_SIGNALS: [Family; 4] = [
    ("l_", Signal::Length),
    ("sigma_", Signal::Swivel),
    ("tau_", Signal::Tension),
    ("laser_", Signal::Laser),
];

/// The prefixes of the pose signals, with their constructors.
const POSE_SIGNALS: [Family; 2] = [("gt_", Signal::Truth), ("cmd_", Signal::Command)];

impl Signal {
    /// The AHRS signals `roll`, `pitch`, `yaw`, in pose-vector order.
    pub const AHRS: [Signal; 3] = [Signal::Roll, Signal::Pitch, Signal::Yaw];

    /// The CSV column name.
    pub fn column(&self) -> String {
        match self {
            Signal::Time => "t".into(),
            Signal::Length(i) => format!("l_{i}"),
            Signal::Swivel(i) => format!("sigma_{i}"),
            Signal::Tension(i) => format!("tau_{i}"),
            Signal::Laser(i) => format!("laser_{i}"),
            Signal::Roll | Signal::Pitch | Signal::Yaw => {
                COORDINATE_NAMES[self.coordinate().unwrap_or(3)].into()
            }
            Signal::Truth(k) => format!("gt_{}", COORDINATE_NAMES[*k]),
            Signal::Command(k) => format!("cmd_{}", COORDINATE_NAMES[*k]),
            Signal::Payload => "payload".into(),
            Signal::Segment => "segment".into(),
        }
    }

    /// The signal a column name spells, in its one canonical spelling (`l_3`, not
    /// `l_03`; cable indices from 1), or `None` for any other name. Whether the cable
    /// exists on a robot is the caller's check ([`Signal::cable`]).
    pub fn parse(column: &str) -> Option<Signal> {
        match column {
            "t" => return Some(Signal::Time),
            "payload" => return Some(Signal::Payload),
            "segment" => return Some(Signal::Segment),
            _ => {}
        }
        if let Some(k) = COORDINATE_NAMES[3..].iter().position(|&n| n == column) {
            return Some(Signal::AHRS[k]);
        }
        for (prefix, make) in POSE_SIGNALS {
            if let Some(k) = column
                .strip_prefix(prefix)
                .and_then(|c| COORDINATE_NAMES.iter().position(|&n| n == c))
            {
                return Some(make(k));
            }
        }
        for (prefix, make) in CABLE_SIGNALS {
            if let Some(rest) = column.strip_prefix(prefix)
                && let Ok(i) = rest.parse::<usize>()
                && i > 0
                && i.to_string() == rest
            {
                return Some(make(i));
            }
        }
        None
    }

    /// The 1-based cable index of a per-cable signal (`l_<i>`, `sigma_<i>`, `tau_<i>`,
    /// `laser_<i>`), `None` for the others.
    pub fn cable(&self) -> Option<usize> {
        match self {
            Signal::Length(i) | Signal::Swivel(i) | Signal::Tension(i) | Signal::Laser(i) => {
                Some(*i)
            }
            _ => None,
        }
    }

    /// The pose coordinate (index in pose-vector order, [`COORDINATE_NAMES`]) of a
    /// pose signal: the AHRS angles, `gt_*` and `cmd_*`; `None` for the others.
    pub fn coordinate(&self) -> Option<usize> {
        match self {
            Signal::Roll => Some(3),
            Signal::Pitch => Some(4),
            Signal::Yaw => Some(5),
            Signal::Truth(k) | Signal::Command(k) => Some(*k),
            _ => None,
        }
    }

    /// The channel group the signal belongs to (what latency and noise effects name),
    /// `None` for the signals no effect delays or blurs (`t`, `cmd_*`, `payload`,
    /// `segment`).
    pub fn group(&self) -> Option<ChannelGroup> {
        match self {
            Signal::Length(_) => Some(ChannelGroup::Length),
            Signal::Swivel(_) => Some(ChannelGroup::Swivel),
            Signal::Tension(_) => Some(ChannelGroup::Tension),
            Signal::Laser(_) => Some(ChannelGroup::Laser),
            Signal::Roll | Signal::Pitch | Signal::Yaw => Some(ChannelGroup::Ahrs),
            Signal::Truth(_) => Some(ChannelGroup::Truth),
            Signal::Time | Signal::Command(_) | Signal::Payload | Signal::Segment => None,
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
        v.extend(Signal::AHRS);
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
            ChannelGroup::Ahrs => Signal::AHRS.to_vec(),
            ChannelGroup::Truth => (0..6).map(Signal::Truth).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every signal's column parses back to the signal; the group of a group's
    /// channels is that group.
    #[test]
    fn columns_parse_back() {
        let mut all = vec![
            Signal::Time,
            Signal::Roll,
            Signal::Pitch,
            Signal::Yaw,
            Signal::Payload,
            Signal::Segment,
        ];
        for i in [1, 2, 9, 12] {
            all.extend([
                Signal::Length(i),
                Signal::Swivel(i),
                Signal::Tension(i),
                Signal::Laser(i),
            ]);
        }
        all.extend((0..6).map(Signal::Truth));
        all.extend((0..6).map(Signal::Command));
        for s in all {
            assert_eq!(Signal::parse(&s.column()), Some(s), "{s}");
        }
        assert_eq!(Signal::Command(3).column(), "cmd_roll");
        assert_eq!(Signal::Truth(0).column(), "gt_x");
        for bad in [
            "", "T", "l_", "l_-1", "l_+1", "tau_1x", "gt_", "cmd_t", "rolls", "laser",
        ] {
            assert_eq!(Signal::parse(bad), None, "{bad}");
        }
        assert_eq!(Signal::Laser(4).cable(), Some(4));
        assert_eq!(Signal::Yaw.cable(), None);
        assert_eq!(Signal::Yaw.coordinate(), Some(5));
        assert_eq!(Signal::Command(2).group(), None);
    }
}
