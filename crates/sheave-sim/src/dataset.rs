//! The simulator's rows (a [`Sample`] per recorded step) and their column layout
//! ([`Layout`]), which fill the one columnar [`Dataset`] of `sheave-model` (the CSV
//! format of `docs/datasets.md`); and the truth file (an effects file of
//! `docs/effects.md`: it loads as a scenario and as `estimate --effects`).

use crate::effects::Effect;
use serde::Serialize;
use sheave_model::{Dataset, Robot, Signal};

/// One dataset row: what the sensors reported at time `t`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time stamp (s).
    pub t: f64,
    /// `l_<i>` (m), `None` without an encoder.
    pub lengths: Vec<Option<f64>>,
    /// `sigma_<i>` (rad), `None` without a swivel encoder.
    pub swivels: Vec<Option<f64>>,
    /// `tau_<i>` (N), `None` without a load cell.
    pub tensions: Vec<Option<f64>>,
    /// `laser_<i>` (m), `None` without a laser.
    pub lasers: Vec<Option<f64>>,
    /// AHRS roll, pitch, yaw (rad).
    pub ahrs: Option<[f64; 3]>,
    /// Tracker pose `gt_*` (m, rad).
    pub truth: Option<[f64; 6]>,
    /// Commanded pose `cmd_*` when the controller had one.
    pub command: Option<[f64; 6]>,
    /// Payload mass on the platform (kg).
    pub payload: f64,
    /// Segment or run id.
    pub segment: i64,
}

/// The simulator's column layout: which columns the robot's sensors provide, in file
/// order, and how a [`Sample`] fills them. The one place of the simulator's column
/// order; the rows go into the one columnar [`Dataset`] of `sheave-model`.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    columns: Vec<String>,
    has: Presence,
}

#[derive(Clone, Debug, PartialEq)]
struct Presence {
    l: Vec<bool>,
    sigma: Vec<bool>,
    tau: Vec<bool>,
    laser: Vec<bool>,
    ahrs: bool,
    gt: bool,
}

impl Layout {
    /// The columns `robot`'s sensors provide: `t`, `l_<i>` for encoders, `sigma_<i>`
    /// for swivel encoders on pulleys, `tau_<i>` for load cells, `laser_<i>` for
    /// lasers, `roll pitch yaw` with an AHRS, `gt_*` with a tracker, then `cmd_*`,
    /// `payload`, `segment`.
    pub fn new(robot: &Robot) -> Layout {
        let has = Presence {
            l: robot
                .cables()
                .iter()
                .map(|c| c.sensors.encoder.is_some())
                .collect(),
            sigma: robot
                .cables()
                .iter()
                .map(|c| c.sensors.swivel_encoder.is_some() && c.anchor.radius() > 0.0)
                .collect(),
            tau: robot
                .cables()
                .iter()
                .map(|c| c.sensors.load_cell.is_some())
                .collect(),
            laser: robot
                .cables()
                .iter()
                .map(|c| c.sensors.laser.is_some())
                .collect(),
            ahrs: robot.ahrs().is_some(),
            gt: robot.tracker().is_some(),
        };
        let mut signals = vec![Signal::Time];
        for (signal, flags) in [
            (Signal::Length as fn(usize) -> Signal, &has.l),
            (Signal::Swivel, &has.sigma),
            (Signal::Tension, &has.tau),
            (Signal::Laser, &has.laser),
        ] {
            for (c, &f) in robot.cables().iter().zip(flags.iter()) {
                if f {
                    signals.push(signal(c.index));
                }
            }
        }
        if has.ahrs {
            signals.extend(Signal::AHRS);
        }
        if has.gt {
            signals.extend((0..6).map(Signal::Truth));
        }
        signals.extend((0..6).map(Signal::Command));
        signals.extend([Signal::Payload, Signal::Segment]);
        Layout {
            columns: signals.iter().map(Signal::column).collect(),
            has,
        }
    }

    /// Column names, in file order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// An empty dataset of these columns, `source` naming it in errors.
    pub fn dataset(&self, source: &str) -> Dataset {
        let columns: Vec<&str> = self.columns.iter().map(String::as_str).collect();
        Dataset::from_columns(source, &columns, Vec::new())
            .expect("the layout names `t` and every column once")
    }

    /// The values of one row in column order (`None`: empty cell).
    pub fn values(&self, s: &Sample) -> Vec<Option<f64>> {
        let mut v = vec![Some(s.t)];
        for (vals, flags) in [
            (&s.lengths, &self.has.l),
            (&s.swivels, &self.has.sigma),
            (&s.tensions, &self.has.tau),
            (&s.lasers, &self.has.laser),
        ] {
            for (x, &f) in vals.iter().zip(flags.iter()) {
                if f {
                    v.push(*x);
                }
            }
        }
        if self.has.ahrs {
            v.extend((0..3).map(|k| s.ahrs.map(|a| a[k])));
        }
        if self.has.gt {
            v.extend((0..6).map(|k| s.truth.map(|a| a[k])));
        }
        v.extend((0..6).map(|k| s.command.map(|a| a[k])));
        v.push(Some(s.payload));
        v.push(Some(s.segment as f64));
        v
    }

    /// Row `row` of `ds` (a dataset of this layout) as a [`Sample`]: the inverse of
    /// [`Layout::values`] (a missing cell, and a sensor the robot lacks, is `None`).
    pub fn sample(&self, ds: &Dataset, row: usize) -> Sample {
        let mut vals = ds.row(row).iter().map(|&x| (!x.is_nan()).then_some(x));
        let mut next = || vals.next().flatten();
        let t = next().unwrap_or(f64::NAN);
        let mut per_cable = |flags: &[bool]| -> Vec<Option<f64>> {
            flags
                .iter()
                .map(|&f| if f { next() } else { None })
                .collect()
        };
        let lengths = per_cable(&self.has.l);
        let swivels = per_cable(&self.has.sigma);
        let tensions = per_cable(&self.has.tau);
        let lasers = per_cable(&self.has.laser);
        let mut pose = |k: usize| -> Option<Vec<f64>> {
            let v: Vec<Option<f64>> = (0..k).map(|_| next()).collect();
            v.into_iter().collect()
        };
        let ahrs = if self.has.ahrs {
            pose(3).map(|v| [v[0], v[1], v[2]])
        } else {
            None
        };
        let as6 = |v: Vec<f64>| [v[0], v[1], v[2], v[3], v[4], v[5]];
        let truth = if self.has.gt { pose(6).map(as6) } else { None };
        let command = pose(6).map(as6);
        let payload = next().unwrap_or(f64::NAN);
        let segment = next().map_or(0, |x| x as i64);
        Sample {
            t,
            lengths,
            swivels,
            tensions,
            lasers,
            ahrs,
            truth,
            command,
            payload,
            segment,
        }
    }

    /// Appends `s` to `ds` (a dataset of this layout, [`Layout::dataset`]). A value
    /// that is not finite is refused, naming the row and column, and nothing is
    /// appended: the last defence against an effect whose magnitude escaped
    /// validation. (The layout gives every row its time stamp and one value per column,
    /// and the simulator's clock never goes back, so that is the refusal there is.)
    pub fn push(&self, ds: &mut Dataset, s: &Sample) -> Result<(), sheave_model::Error> {
        ds.push_row(&self.values(s)).map_err(|e| {
            e.with_hint(
                "an effect's magnitude is beyond any machine; keep the scenario's effect magnitudes within the plausible ranges of docs/effects.md",
            )
        })
    }
}

/// Homing as the simulator performed it (part of the truth file).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HomingTruth {
    /// The scenario's homing tension target (N), when it set one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tension_target: Option<f64>,
    /// True pose at homing.
    pub pose: [f64; 6],
    /// Pose the controller believes it homed at.
    pub controller_pose: [f64; 6],
    /// True tensions at homing (N).
    pub tensions: Vec<f64>,
    /// True unstretched lengths at homing (m).
    pub unstretched_lengths: Vec<f64>,
    /// Encoder readings set at homing (m): the nominal lengths at the controller pose.
    pub encoder_lengths: Vec<f64>,
}

/// The truth file: everything the dataset hides.
#[derive(Debug, Serialize)]
pub struct Truth<'a> {
    /// Robot name.
    pub robot: String,
    /// Scenario name (the effects file's `name`).
    #[serde(rename = "name")]
    pub scenario: String,
    /// Trajectory file.
    pub trajectory: String,
    /// Seed.
    pub seed: u64,
    /// Rows written.
    pub samples: usize,
    /// Homing.
    pub homing: HomingTruth,
    /// Every effect with its parameters.
    pub effect: &'a [Box<dyn Effect>],
}

impl Truth<'_> {
    /// The truth as TOML text.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("cannot serialise the truth file: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes the simulator writes: the columns of the robot's sensors in their
    /// order, `{}` formatting, empty cells for missing values, an integer segment; and
    /// a value that is not finite refused with its row and column, nothing appended.
    #[test]
    fn rows_fill_the_dataset_and_non_finite_values_are_refused() {
        let robot = Robot::load(format!(
            "{}/../../robots/irma4u.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let layout = Layout::new(&robot);
        let mut ds = layout.dataset("scan");
        let n = robot.cable_count();
        let row = |t: f64| Sample {
            t,
            lengths: vec![Some(1.0); n],
            swivels: vec![Some(0.1); n],
            tensions: vec![Some(50.0); n],
            lasers: vec![None; n],
            ahrs: Some([0.0; 3]),
            truth: Some([0.0; 6]),
            command: None,
            payload: 0.5,
            segment: 3,
        };
        layout.push(&mut ds, &row(0.0)).unwrap();
        layout.push(&mut ds, &row(0.1)).unwrap();
        let mut buf = Vec::new();
        ds.write_csv(&mut buf).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            "t,l_1,l_2,l_3,l_4,sigma_1,sigma_2,sigma_3,sigma_4,tau_1,tau_2,tau_3,tau_4,roll,pitch,yaw,\
             gt_x,gt_y,gt_z,gt_roll,gt_pitch,gt_yaw,cmd_x,cmd_y,cmd_z,cmd_roll,cmd_pitch,cmd_yaw,payload,segment\n\
             0,1,1,1,1,0.1,0.1,0.1,0.1,50,50,50,50,0,0,0,0,0,0,0,0,0,,,,,,,0.5,3\n\
             0.1,1,1,1,1,0.1,0.1,0.1,0.1,50,50,50,50,0,0,0,0,0,0,0,0,0,,,,,,,0.5,3\n"
        );
        assert_eq!(layout.sample(&ds, 1), row(0.1));
        let mut bad = row(0.2);
        bad.tensions[2] = Some(f64::NAN);
        let e = layout.push(&mut ds, &bad).unwrap_err().to_string();
        assert!(
            e.starts_with("scan:4 (row 3), column `tau_3`: the value NaN is not finite"),
            "{e}"
        );
        assert!(e.contains("docs/effects.md"), "{e}");
        assert_eq!(ds.len(), 2, "nothing appended");
    }
}
