//! Physical sanity of a simulated run: whether the true machine stayed where a real
//! one would be usable. The simulator checks every recorded sample against the
//! robot's tension limits and against the commanded pose, and counts four kinds of
//! trouble (`docs/simulator.md`, "Physical sanity"):
//!
//! - **slack**: a true tension below the cable's `tension_min`;
//! - **overloaded**: a true tension above the cable's `tension_max`;
//! - **off branch**: the platform turned far from the commanded orientation (flipped
//!   onto another equilibrium branch, e.g. upside down);
//! - **drifted**: the platform's position or orientation far from the command.
//!
//! The run itself goes on (a study may want such samples); the report says what
//! happened, with the first sample of each kind, and `sheave simulate` refuses to
//! write such a dataset unless asked to (`--allow-unphysical`).

use nalgebra::Matrix3;
use sheave_model::{PoseFrame, PoseVector};
use std::fmt;

/// The thresholds of the sanity check. All are assumed (not from the papers); see
/// their fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SanityLimits {
    /// A platform whose orientation differs from the command by more than this angle
    /// (rad) is on another branch. Assumed: a quarter turn (pi/2); the effects of the
    /// shipped scenarios tilt the platform by a few degrees at most, a flipped
    /// platform by about pi.
    pub branch_angle: f64,
    /// A platform farther than this from the commanded position (m) has drifted.
    /// Assumed: 0.1 m, six times the largest deviation a shipped scenario produces
    /// (1.6 cm: the 73 kg payload on IPAnema 3 under plain IK).
    pub drift_position: f64,
    /// A platform whose orientation differs from the command by more than this angle
    /// (rad), but less than [`SanityLimits::branch_angle`], has drifted. Assumed:
    /// 0.2 rad (11 degrees), ten times the largest deviation a shipped scenario
    /// produces (0.019 rad: every effect on, along the IRMA4U scan).
    pub drift_angle: f64,
}

impl Default for SanityLimits {
    fn default() -> Self {
        SanityLimits {
            branch_angle: std::f64::consts::FRAC_PI_2,
            drift_position: 0.1,
            drift_angle: 0.2,
        }
    }
}

/// The first sample of one kind of trouble.
#[derive(Clone, Debug, PartialEq)]
pub struct FirstViolation {
    /// Sample index in the dataset (0-based row).
    pub sample: usize,
    /// Its time stamp (s).
    pub time: f64,
    /// What was wrong there, e.g. "cable 3 at 2.1 N < tension_min 5 N".
    pub detail: String,
}

/// How many samples had one kind of trouble, and the first of them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SanityCount {
    /// Samples affected.
    pub count: usize,
    /// The first one.
    pub first: Option<FirstViolation>,
}

impl SanityCount {
    fn record(&mut self, sample: usize, time: f64, detail: impl FnOnce() -> String) {
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(FirstViolation {
                sample,
                time,
                detail: detail(),
            });
        }
    }
}

/// The sanity report of a simulated run: counts of recorded samples that left the
/// physical regime, by kind, with the first sample of each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SanityReport {
    /// Recorded samples checked.
    pub samples: usize,
    /// Samples with a true tension below a cable's `tension_min`.
    pub slack: SanityCount,
    /// Samples with a true tension above a cable's `tension_max`.
    pub overloaded: SanityCount,
    /// Samples whose orientation is more than `branch_angle` from the command.
    pub off_branch: SanityCount,
    /// Samples whose position or orientation drifted beyond the drift limits (and are
    /// not off branch).
    pub drifted: SanityCount,
    /// The thresholds used.
    pub limits: SanityLimits,
}

/// The rotation angle between two orientations (rad, in [0, pi]).
pub fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    (0.5 * (r.trace() - 1.0)).clamp(-1.0, 1.0).acos()
}

impl SanityReport {
    /// An empty report with `limits`.
    pub fn new(limits: SanityLimits) -> SanityReport {
        SanityReport {
            limits,
            ..SanityReport::default()
        }
    }

    /// `true` when no sample had any trouble.
    pub fn is_clean(&self) -> bool {
        self.slack.count == 0
            && self.overloaded.count == 0
            && self.off_branch.count == 0
            && self.drifted.count == 0
    }

    /// Checks one recorded sample: true tensions against `limits` (min, max per
    /// cable, 1-based cable numbers from `index`), the true pose against the commanded
    /// one (when the controller had one).
    pub fn check(
        &mut self,
        time: f64,
        tensions: &[f64],
        limits: &[(usize, f64, f64)],
        pose: &PoseVector,
        command: Option<&PoseVector>,
    ) {
        let k = self.samples;
        self.samples += 1;
        let low = tensions
            .iter()
            .zip(limits)
            .filter(|(t, l)| t.is_nan() || **t < l.1)
            .min_by(|a, b| (a.0 - a.1.1).total_cmp(&(b.0 - b.1.1)));
        if let Some((t, &(c, lo, _))) = low {
            self.slack.record(k, time, || {
                format!("cable {c} at {t:.3} N < tension_min {lo} N")
            });
        }
        let high = tensions
            .iter()
            .zip(limits)
            .filter(|(t, l)| t.is_nan() || **t > l.2)
            .max_by(|a, b| (a.0 - a.1.2).total_cmp(&(b.0 - b.1.2)));
        if let Some((t, &(c, _, hi))) = high {
            self.overloaded.record(k, time, || {
                format!("cable {c} at {t:.1} N > tension_max {hi} N")
            });
        }
        let Some(cmd) = command else {
            return;
        };
        let (ft, fc) = (PoseFrame::new(pose), PoseFrame::new(cmd));
        let angle = rotation_angle(&ft.rotation, &fc.rotation);
        let dist = (ft.position - fc.position).norm();
        let lim = self.limits;
        if angle.is_nan() || angle > lim.branch_angle {
            self.off_branch.record(k, time, || {
                format!(
                    "orientation {angle:.3} rad from the command (roll {:.3}, pitch {:.3}, yaw {:.3} rad; position {dist:.3} m off)",
                    pose[3], pose[4], pose[5]
                )
            });
        } else if dist.is_nan() || dist > lim.drift_position || angle > lim.drift_angle {
            self.drifted.record(k, time, || {
                format!("{dist:.3} m and {angle:.3} rad from the command")
            });
        }
    }

    /// One line: the counts of each kind and the first sample of each kind that
    /// occurred, e.g. `sanity: 539 slack (first: sample 12, t = 1.1 s, cable 3 at
    /// 2.1 N < tension_min 5 N), 0 overloaded, 0 off branch, 0 drifted`.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        for (name, c) in [
            ("slack", &self.slack),
            ("overloaded", &self.overloaded),
            ("off branch", &self.off_branch),
            ("drifted", &self.drifted),
        ] {
            match &c.first {
                Some(f) => parts.push(format!(
                    "{} {name} (first: sample {}, t = {} s, {})",
                    c.count,
                    f.sample + 1,
                    f.time,
                    f.detail
                )),
                None => parts.push(format!("0 {name}")),
            }
        }
        format!("sanity: {}", parts.join(", "))
    }
}

impl fmt::Display for SanityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.summary())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: [(usize, f64, f64); 2] = [(1, 5.0, 500.0), (2, 5.0, 500.0)];

    #[test]
    fn counts_each_kind_and_keeps_the_first() {
        let mut r = SanityReport::new(SanityLimits::default());
        let home = PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0);
        r.check(0.0, &[50.0, 60.0], &LIMITS, &home, Some(&home));
        assert!(r.is_clean());
        // Slack on cable 2, then on cable 1: the first is kept.
        r.check(0.1, &[50.0, 2.0], &LIMITS, &home, Some(&home));
        r.check(0.2, &[1.0, 60.0], &LIMITS, &home, Some(&home));
        assert_eq!(r.slack.count, 2);
        let f = r.slack.first.as_ref().unwrap();
        assert_eq!((f.sample, f.time), (1, 0.1));
        assert!(f.detail.starts_with("cable 2 at 2.000 N"), "{}", f.detail);
        // Overloaded, NaN counts as out of range too.
        r.check(0.3, &[5764.0, f64::NAN], &LIMITS, &home, Some(&home));
        assert_eq!(r.overloaded.count, 1);
        assert_eq!(r.slack.count, 3);
        // Upside down: off branch, not drifted.
        let flipped = PoseVector::new(0.0, 0.0, 0.36, 3.1, 0.0, 0.0);
        r.check(0.4, &[50.0, 60.0], &LIMITS, &flipped, Some(&home));
        assert_eq!((r.off_branch.count, r.drifted.count), (1, 0));
        // 0.15 m away: drifted.
        let away = PoseVector::new(0.15, 0.0, 0.6, 0.0, 0.0, 0.0);
        r.check(0.5, &[50.0, 60.0], &LIMITS, &away, Some(&home));
        assert_eq!(r.drifted.count, 1);
        // No command: tensions only.
        r.check(0.6, &[50.0, 60.0], &LIMITS, &away, None);
        assert_eq!(r.drifted.count, 1);
        assert_eq!(r.samples, 7);
        let line = r.summary();
        assert!(
            line.starts_with("sanity: 3 slack (first: sample 2, t = 0.1 s"),
            "{line}"
        );
        assert!(
            line.contains("1 overloaded") && line.contains("1 off branch"),
            "{line}"
        );
        assert!(!line.contains('\n'));
    }

    #[test]
    fn rotation_angle_is_the_angle_between_orientations() {
        let a = PoseFrame::new(&PoseVector::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.3)).rotation;
        let b = PoseFrame::new(&PoseVector::new(0.0, 0.0, 0.0, 0.0, 0.0, -0.2)).rotation;
        assert!((rotation_angle(&a, &b) - 0.5).abs() < 1e-12);
        assert_eq!(rotation_angle(&a, &a), 0.0);
    }
}
