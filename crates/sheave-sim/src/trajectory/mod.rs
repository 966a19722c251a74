//! Trajectories: what the controller is asked to do, as TOML under
//! `models/trajectories/`. Three kinds (`type = ...`):
//!
//! - `scan`: a workspace scan of linear segments at `speed` (m/s), sampled every
//!   `sample_period` (s); the path is either explicit `waypoints` or a serpentine
//!   `[raster]`; it is traversed back and forth until `samples` samples exist.
//! - `grid`: static poses on a grid (`x` and `y` values at height `z`, constant
//!   orientation); at each pose the platform settles for `settle` seconds (time runs,
//!   creep acts) and is then recorded for `record` seconds every `sample_period`.
//! - `csv`: commanded poses read from a CSV file with columns `x, y, z, roll, pitch,
//!   yaw` (SI) and optional `t` and `segment`.
//!
//! Poses are `[x, y, z, roll, pitch, yaw]`; for an under-actuated robot only the
//! actuated coordinates count (the controller finds the others by statics).
//!
//! | file | what |
//! |---|---|
//! | `scan.rs` | the `scan` expansion at constant speed |
//! | `raster.rs` | the `[raster]` of a scan and its balanced yaw |
//! | `grid.rs` | the `grid` poses and their settle and record steps |
//! | `pose_csv.rs` | the `csv` pose file |

use serde::{Deserialize, Serialize};
use sheave_effects::scenario::toml_location;
use sheave_model::Error;
use sheave_model::{PoseVector, Robot};
use std::path::{Path, PathBuf};

mod grid;
mod pose_csv;
mod raster;
mod scan;

use grid::GridFields;
use pose_csv::read_csv_poses;
pub use raster::{Raster, balanced_yaw};
use scan::ScanFields;

/// One step of an expanded trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Time (s).
    pub t: f64,
    /// Commanded pose (only the actuated coordinates matter for an under-actuated robot).
    pub pose: PoseVector,
    /// Segment or run id.
    pub segment: i64,
    /// Whether a dataset row is written at this step.
    pub record: bool,
}

/// A trajectory file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Trajectory {
    /// Quasi-static scan of linear segments.
    Scan {
        /// Description.
        #[serde(default)]
        description: String,
        /// Speed along the path (m/s).
        speed: f64,
        /// Sample period (s).
        sample_period: f64,
        /// Number of samples.
        samples: usize,
        /// Explicit waypoints.
        #[serde(default)]
        waypoints: Vec<[f64; 6]>,
        /// Generated serpentine path (used when `waypoints` is empty).
        #[serde(default)]
        raster: Option<Raster>,
    },
    /// Static grid with settle time.
    Grid {
        /// Description.
        #[serde(default)]
        description: String,
        /// x values (m).
        x: Vec<f64>,
        /// y values (m).
        y: Vec<f64>,
        /// Height (m).
        z: f64,
        /// Roll, pitch, yaw (rad).
        #[serde(default)]
        orientation: [f64; 3],
        /// Settle time per pose (s).
        settle: f64,
        /// Recording time per pose (s).
        record: f64,
        /// Sample period while recording (s).
        sample_period: f64,
        /// Time step while settling (s): how often creep and statics are updated.
        #[serde(default = "default_settle_step")]
        settle_step: f64,
        /// Visit the rows alternately left-right and right-left (default true).
        #[serde(default = "default_true")]
        serpentine: bool,
    },
    /// Poses from a CSV file.
    Csv {
        /// Description.
        #[serde(default)]
        description: String,
        /// The CSV file, relative to the trajectory file.
        file: String,
        /// Sample period when the CSV has no `t` column (s).
        #[serde(default)]
        sample_period: Option<f64>,
    },
}

fn default_settle_step() -> f64 {
    5.0
}
fn default_true() -> bool {
    true
}

/// A loaded trajectory and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectorySource {
    /// The parsed file.
    pub trajectory: Trajectory,
    /// Its path (CSV files are resolved relative to it).
    pub path: PathBuf,
}

impl TrajectorySource {
    /// Reads a trajectory file.
    pub fn load(path: impl AsRef<Path>) -> Result<TrajectorySource, Error> {
        let path = path.as_ref();
        let (text, file) = sheave_model::description::read_file(
            path,
            "trajectory file",
            "shipped trajectories are in models/trajectories/",
        )?;
        let trajectory: Trajectory = toml::from_str(&text).map_err(|e| {
            let msg = e.message().trim().replace('\n', " ");
            let hint = if msg.contains("missing field") {
                "add the key (docs/simulator.md, section 4, lists each trajectory type's keys)"
            } else {
                "correct the trajectory at that place (types: scan, grid, csv; docs/simulator.md)"
            };
            Error::new(toml_location(&file, &text, &e), msg, hint)
        })?;
        Ok(TrajectorySource {
            trajectory,
            path: path.to_path_buf(),
        })
    }

    /// Expands the trajectory into steps for `robot`, at most `limit` recorded ones.
    pub fn steps(&self, robot: &Robot, limit: Option<usize>) -> Result<Vec<Step>, Error> {
        match self.trajectory.fields() {
            Fields::Scan(scan) => self.expand_scan(scan, robot, limit),
            Fields::Grid(grid) => self.expand_grid(grid, robot, limit),
            Fields::Csv {
                file,
                sample_period,
            } => {
                let p = self.path.parent().unwrap_or(Path::new(".")).join(file);
                read_csv_poses(&p, sample_period, limit, robot)
            }
        }
    }
}

/// A trajectory's fields by kind, matched once: each expansion gets the fields of its
/// own kind.
enum Fields<'a> {
    Scan(ScanFields<'a>),
    Grid(GridFields<'a>),
    Csv {
        file: &'a str,
        sample_period: Option<f64>,
    },
}

impl Trajectory {
    /// The fields of this trajectory's kind.
    fn fields(&self) -> Fields<'_> {
        match self {
            Trajectory::Scan {
                speed,
                sample_period,
                samples,
                waypoints,
                raster,
                ..
            } => Fields::Scan(ScanFields {
                speed: *speed,
                sample_period: *sample_period,
                samples: *samples,
                waypoints,
                raster: raster.as_ref(),
            }),
            Trajectory::Grid {
                x,
                y,
                z,
                orientation,
                settle,
                record,
                sample_period,
                settle_step,
                serpentine,
                ..
            } => Fields::Grid(GridFields {
                x,
                y,
                z: *z,
                orientation: *orientation,
                settle: *settle,
                record: *record,
                sample_period: *sample_period,
                settle_step: *settle_step,
                serpentine: *serpentine,
            }),
            Trajectory::Csv {
                file,
                sample_period,
                ..
            } => Fields::Csv {
                file,
                sample_period: *sample_period,
            },
        }
    }
}

/// The most waypoints a `[raster]` may generate. Assumed: a million, far above any
/// workspace scan (the shipped IRMA4U scan has 1,395).
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// The most balanced-yaw points a `[raster]` with `balance_yaw` may ask for: each is a
/// golden-section search of about 110 inverse statics solves. Assumed: 20,000, about
/// 14 times the shipped IRMA4U scan's 1,395 points.
pub const MAX_BALANCE_POINTS: usize = 20_000;

/// The largest pose CSV a `csv` trajectory may name (bytes). Assumed: 1 GiB, about 15
/// million rows of seven numbers.
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// The most steps one expanded trajectory may hold (about 10 GB of steps): a file
/// asking for more is refused rather than exhausting memory.
pub const MAX_STEPS: usize = 100_000_000;
