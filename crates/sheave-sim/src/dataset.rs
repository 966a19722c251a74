//! Datasets in the CSV format of `docs/datasets.md`, and the truth file (an effects
//! file of `docs/effects.md`: it loads as a scenario and as `estimate --effects`).

use crate::effects::Effect;
use serde::Serialize;
use sheave_model::Robot;
use std::io::Write;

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

/// A dataset: the columns the robot's sensors provide and the rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Rows.
    pub rows: Vec<Sample>,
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

const POSE: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

impl Dataset {
    /// An empty dataset with the columns `robot`'s sensors provide: `t`, `l_<i>` for
    /// encoders, `sigma_<i>` for swivel encoders on pulleys, `tau_<i>` for load cells,
    /// `laser_<i>` for lasers, `roll pitch yaw` with an AHRS, `gt_*` with a tracker,
    /// then `cmd_*`, `payload`, `segment`.
    pub fn new(robot: &Robot) -> Dataset {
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
        let mut columns = vec!["t".to_string()];
        for (prefix, flags) in [
            ("l", &has.l),
            ("sigma", &has.sigma),
            ("tau", &has.tau),
            ("laser", &has.laser),
        ] {
            for (c, &f) in robot.cables().iter().zip(flags.iter()) {
                if f {
                    columns.push(format!("{prefix}_{}", c.index));
                }
            }
        }
        if has.ahrs {
            columns.extend(["roll", "pitch", "yaw"].map(String::from));
        }
        if has.gt {
            columns.extend(POSE.map(|p| format!("gt_{p}")));
        }
        columns.extend(POSE.map(|p| format!("cmd_{p}")));
        columns.push("payload".into());
        columns.push("segment".into());
        Dataset {
            columns,
            rows: Vec::new(),
            has,
        }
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

    /// The first infinite or NaN value, as `(row, column name, value)` with `row` the
    /// 1-based data row (the file's line is `row + 1`, after the header).
    pub fn first_non_finite(&self) -> Option<(usize, &str, f64)> {
        for (r, s) in self.rows.iter().enumerate() {
            for (c, v) in self.values(s).iter().enumerate() {
                if let Some(x) = v
                    && !x.is_finite()
                {
                    return Some((r + 1, &self.columns[c], *x));
                }
            }
        }
        None
    }

    /// Writes the CSV (header row first, `{}` formatting of f64 so values round-trip
    /// exactly and the bytes depend only on the values; empty cells for `None`).
    /// A dataset holding an infinite or NaN value is refused (an `InvalidData` error
    /// naming the row and column) before anything is written: the last defence against
    /// an effect whose magnitude escaped validation.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        if let Some((row, col, v)) = self.first_non_finite() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "row {row} (line {}), column `{col}`: the simulated value {v} is not finite; an effect's magnitude is beyond any machine (docs/effects.md gives the plausible ranges)",
                    row + 1
                ),
            ));
        }
        writeln!(w, "{}", self.columns.join(","))?;
        let mut line = String::with_capacity(512);
        for s in &self.rows {
            line.clear();
            let vals = self.values(s);
            let last = vals.len() - 1;
            for (k, v) in vals.iter().enumerate() {
                use std::fmt::Write as _;
                if k == last {
                    // segment: an integer
                    let _ = write!(line, "{}", s.segment);
                } else if let Some(x) = v {
                    let _ = write!(line, "{x}");
                }
                if k != last {
                    line.push(',');
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }

    /// The column index of `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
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

    #[test]
    fn non_finite_values_are_refused_with_row_and_column() {
        let robot = Robot::load(format!(
            "{}/../../robots/irma4u.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let mut ds = Dataset::new(&robot);
        let n = robot.cable_count();
        let row = |t: f64| Sample {
            t,
            lengths: vec![Some(1.0); n],
            swivels: vec![Some(0.1); n],
            tensions: vec![Some(50.0); n],
            lasers: vec![None; n],
            ahrs: Some([0.0; 3]),
            truth: Some([0.0; 6]),
            command: Some([0.0; 6]),
            payload: 0.0,
            segment: 0,
        };
        ds.rows.push(row(0.0));
        ds.rows.push(row(0.1));
        let mut buf = Vec::new();
        ds.write_csv(&mut buf).unwrap();
        ds.rows[1].tensions[2] = Some(f64::NAN);
        assert_eq!(
            ds.first_non_finite().map(|f| (f.0, f.1.to_string())),
            Some((2, "tau_3".to_string()))
        );
        let mut buf = Vec::new();
        let e = ds.write_csv(&mut buf).unwrap_err().to_string();
        assert!(e.starts_with("row 2 (line 3), column `tau_3`"), "{e}");
        assert!(buf.is_empty(), "nothing written");
    }
}
