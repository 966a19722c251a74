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

use crate::error::SimError;
use crate::error::StaticsError;
use crate::simulator::{MEMORY_LIMIT, bytes_per_sample, check_memory};
use crate::statics::{Machine, inverse_geometrico_static};
use serde::{Deserialize, Serialize};
use sheave_effects::scenario::toml_location;
use sheave_model::{PoseVector, Robot};
use std::path::{Path, PathBuf};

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

/// A serpentine raster: lines along x at `lines` evenly spaced y values, for each
/// height in `z` and each yaw in `yaw`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Raster {
    /// `[min, max]` of x (m).
    pub x: [f64; 2],
    /// `[min, max]` of y (m).
    pub y: [f64; 2],
    /// Heights (m).
    pub z: Vec<f64>,
    /// Yaw angles (rad).
    #[serde(default = "zero_yaw")]
    pub yaw: Vec<f64>,
    /// Number of lines per layer (>= 2).
    pub lines: usize,
    /// Under-actuated robots: replace `yaw` by the yaw that maximises the smallest
    /// nominal tension (the stiff diagonal mode leaves a window of about +-0.01 rad on
    /// IRMA4U), computed every `balance_step` metres along each line.
    #[serde(default)]
    pub balance_yaw: bool,
    /// Spacing of the balanced-yaw waypoints (m), default 0.05.
    #[serde(default = "default_balance_step")]
    pub balance_step: f64,
    /// With `balance_yaw`: waypoints whose best smallest tension is below this (N)
    /// are dropped, clipping each line to the static workspace (default 15 N).
    #[serde(default = "default_min_tension")]
    pub min_tension: f64,
}

fn default_min_tension() -> f64 {
    15.0
}

fn default_balance_step() -> f64 {
    0.05
}

/// The yaw in `[-0.2, 0.2]` rad maximising the smallest tension of the nominal,
/// inextensible model of an under-actuated robot at (x, y, z) (golden-section search;
/// the tension function is unimodal over the window), and that tension (N).
pub fn balanced_yaw(robot: &Robot, x: f64, y: f64, z: f64) -> (f64, f64) {
    let m = Machine::rigid(robot);
    let f = |yaw: f64| -> f64 {
        match inverse_geometrico_static(
            &m,
            &PoseVector::new(x, y, z, 0.0, 0.0, yaw),
            &robot.actuated,
        ) {
            Ok(sol) => sol.tensions.iter().copied().fold(f64::INFINITY, f64::min),
            Err(StaticsError::OutsideWorkspace { tension, .. }) => tension,
            Err(_) => -1e6 - 1e6 * yaw.abs(),
        }
    };
    // Coarse scan, then golden section around the best coarse point.
    let mut best = (0.0, f(0.0));
    for k in -40..=40 {
        let yaw = 0.005 * k as f64;
        let v = f(yaw);
        if v > best.1 {
            best = (yaw, v);
        }
    }
    let (mut a, mut b) = (best.0 - 0.005, best.0 + 0.005);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..30 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let yaw = 0.5 * (a + b);
    (yaw, f(yaw))
}

fn zero_yaw() -> Vec<f64> {
    vec![0.0]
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
    pub fn load(path: impl AsRef<Path>) -> Result<TrajectorySource, SimError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = sheave_model::description::read_text(path).map_err(|e| {
            let at = match e.location() {
                (0, _) => file.clone(),
                (l, c) => format!("{file}:{l}:{c}"),
            };
            SimError::new(
                at,
                e.message("trajectory file"),
                e.hint("check the path; shipped trajectories are in models/trajectories/"),
            )
        })?;
        let trajectory: Trajectory = toml::from_str(&text).map_err(|e| {
            let msg = e.message().trim().replace('\n', " ");
            let hint = if msg.contains("missing field") {
                "add the key (docs/simulator.md, section 4, lists each trajectory type's keys)"
            } else {
                "correct the trajectory at that place (types: scan, grid, csv; docs/simulator.md)"
            };
            SimError::new(toml_location(&file, &text, &e), msg, hint)
        })?;
        Ok(TrajectorySource {
            trajectory,
            path: path.to_path_buf(),
        })
    }

    /// The poses of a `grid` trajectory in visiting order (serpentine rows if the file
    /// says so), after checking the grid: non-empty finite `x` and `y`, non-negative
    /// `settle` and `record`, positive `sample_period` and `settle_step`, and an
    /// expansion of at most [`MAX_STEPS`] steps. The one place grid files are checked,
    /// for the simulator's own expansion and for controllers that walk the grid.
    pub fn grid_poses(&self) -> Result<Vec<PoseVector>, SimError> {
        let file = self.path.display().to_string();
        let bad = |what: String, fix: &str| SimError::new(&file, what, fix);
        let Trajectory::Grid {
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
        } = &self.trajectory
        else {
            return Err(bad(
                "this trajectory is not a `grid`".into(),
                "use a `type = \"grid\"` file such as models/trajectories/ipanema3-grid.toml",
            ));
        };
        let finite = x
            .iter()
            .chain(y)
            .chain(orientation)
            .chain([z, settle, record, sample_period, settle_step])
            .all(|v| v.is_finite());
        if !finite
            || x.is_empty()
            || y.is_empty()
            || *sample_period <= 0.0
            || *settle_step <= 0.0
            || *settle < 0.0
            || *record < 0.0
        {
            return Err(bad(
                "a grid needs non-empty finite `x` and `y`, a finite `z` and `orientation`, non-negative `settle`, `record` and positive `sample_period`, `settle_step`".into(),
                "see models/trajectories/ipanema3-grid.toml",
            ));
        }
        let expanded =
            (x.len() * y.len()) as f64 * (settle / settle_step + record / sample_period + 2.0);
        if expanded > MAX_STEPS as f64 {
            return Err(bad(
                format!(
                    "the grid expands to about {expanded:.3e} steps, more than the {MAX_STEPS} a run may hold"
                ),
                "lengthen `settle_step` or `sample_period`, or shorten `settle` or `record`",
            ));
        }
        let mut poses = Vec::with_capacity(x.len() * y.len());
        for (row, &yv) in y.iter().enumerate() {
            let reversed = *serpentine && row % 2 == 1;
            let xs: Box<dyn Iterator<Item = &f64>> = if reversed {
                Box::new(x.iter().rev())
            } else {
                Box::new(x.iter())
            };
            for &xv in xs {
                poses.push(PoseVector::new(
                    xv,
                    yv,
                    *z,
                    orientation[0],
                    orientation[1],
                    orientation[2],
                ));
            }
        }
        Ok(poses)
    }

    /// Expands the trajectory into steps for `robot`, at most `limit` recorded ones.
    pub fn steps(&self, robot: &Robot, limit: Option<usize>) -> Result<Vec<Step>, SimError> {
        let file = self.path.display().to_string();
        let bad = |what: String, fix: &str| SimError::new(&file, what, fix);
        match &self.trajectory {
            Trajectory::Scan {
                speed,
                sample_period,
                samples,
                waypoints,
                raster,
                ..
            } => {
                if !(speed.is_finite()
                    && *speed > 0.0
                    && sample_period.is_finite()
                    && *sample_period > 0.0)
                {
                    return Err(bad(
                        format!(
                            "`speed` ({speed}) and `sample_period` ({sample_period}) must be positive"
                        ),
                        "give m/s and s, e.g. speed = 0.01, sample_period = 0.1",
                    ));
                }
                if *samples == 0 {
                    return Err(bad(
                        "`samples` = 0: the scan would write an empty dataset".into(),
                        "give the number of samples to record, e.g. samples = 1000",
                    ));
                }
                if *samples > MAX_STEPS {
                    return Err(bad(
                        format!(
                            "`samples` = {samples} is more than the {MAX_STEPS} a run may hold in memory"
                        ),
                        "split the scan into several files, or lower `samples`",
                    ));
                }
                let n = limit.map_or(*samples, |l| l.min(*samples));
                check_memory(robot, n, n).map_err(|m| {
                    bad(
                        m,
                        "lower `samples` (or --samples), or split the scan into several files",
                    )
                })?;
                let pts: Vec<PoseVector> = if !waypoints.is_empty() {
                    waypoints
                        .iter()
                        .map(|w| PoseVector::from_row_slice(w))
                        .collect()
                } else if let Some(r) = raster {
                    raster_points(r, robot).map_err(|m| match m.split_once("; ") {
                        Some((what, fix)) => bad(what.to_string(), fix),
                        None => bad(m, "fix the [raster] table"),
                    })?
                } else {
                    return Err(bad(
                        "a scan needs `waypoints` or a `[raster]`".into(),
                        "add one of them",
                    ));
                };
                if pts.len() < 2 || pts.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
                    return Err(bad(
                        "a scan needs at least two finite waypoints".into(),
                        "list [x, y, z, roll, pitch, yaw] waypoints",
                    ));
                }
                let path: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
                let ds = speed * sample_period;
                if !(path > 0.0 && path.is_finite()) {
                    return Err(bad(
                        format!("the scan's path has length {path} m: its waypoints coincide"),
                        "give at least two different waypoints",
                    ));
                }
                if ds.is_nan() || ds > path {
                    return Err(bad(
                        format!(
                            "one sample advances `speed` x `sample_period` = {ds:.3e} m, more than the whole path ({path:.3e} m)"
                        ),
                        "lower `speed` or `sample_period` so that a sample advances less than the path's length",
                    ));
                }
                Ok(scan_steps(&pts, *speed, *sample_period, n))
            }
            Trajectory::Grid {
                settle,
                record,
                sample_period,
                settle_step,
                ..
            } => {
                let poses = self.grid_poses()?;
                let per_pose_settle = (settle / settle_step).ceil() as usize;
                let per_pose_record = ((record / sample_period).round() as usize).max(1);
                let recorded = limit.map_or(poses.len() * per_pose_record, |l| {
                    l.min(poses.len() * per_pose_record)
                });
                check_memory(robot, poses.len() * per_pose_settle + recorded, recorded)
                    .map_err(|m| bad(m, "record fewer samples (--samples), or split the grid"))?;
                let mut steps = Vec::new();
                let mut t = 0.0;
                let mut recorded = 0usize;
                'outer: for (pose_id, pose) in (0i64..).zip(poses) {
                    // Settling steps from t (the pose is commanded at once, so it
                    // settles the full `settle`) strictly before the first recorded
                    // sample at t + settle.
                    let mut k = 0;
                    while (k as f64) * settle_step < *settle - 1e-9 {
                        steps.push(Step {
                            t: t + k as f64 * settle_step,
                            pose,
                            segment: pose_id,
                            record: false,
                        });
                        k += 1;
                    }
                    t += settle;
                    let rec_n = ((record / sample_period).round() as usize).max(1);
                    for k in 0..rec_n {
                        if limit.is_some_and(|l| recorded >= l) {
                            break 'outer;
                        }
                        steps.push(Step {
                            t: t + k as f64 * sample_period,
                            pose,
                            segment: pose_id,
                            record: true,
                        });
                        recorded += 1;
                    }
                    t += record;
                }
                Ok(steps)
            }
            Trajectory::Csv {
                file: csv_file,
                sample_period,
                ..
            } => {
                let p = self.path.parent().unwrap_or(Path::new(".")).join(csv_file);
                read_csv_poses(&p, *sample_period, limit, robot)
            }
        }
    }
}

fn raster_points(r: &Raster, robot: &Robot) -> Result<Vec<PoseVector>, String> {
    if r.lines < 2 || r.z.is_empty() || r.yaw.is_empty() {
        return Err("`lines` must be >= 2 and `z`, `yaw` non-empty".into());
    }
    let vals: Vec<f64> =
        r.x.iter()
            .chain(&r.y)
            .chain(&r.z)
            .chain(&r.yaw)
            .copied()
            .collect();
    if vals.iter().any(|v| !v.is_finite()) {
        return Err("raster bounds must be finite".into());
    }
    // Bound the work and memory before expanding (the counts in f64: `lines` may be
    // near usize::MAX).
    let lines = r.lines as f64 * r.z.len() as f64 * r.yaw.len() as f64;
    if r.balance_yaw {
        if !(r.balance_step > 0.0 && r.balance_step.is_finite() && r.min_tension.is_finite()) {
            return Err(
                "`balance_step` must be a positive length (m) and `min_tension` a finite tension (N)"
                    .into(),
            );
        }
        let per_line = ((r.x[1] - r.x[0]).abs() / r.balance_step).ceil().max(1.0) + 1.0;
        let points = lines * per_line;
        if points > MAX_BALANCE_POINTS as f64 {
            return Err(format!(
                "the raster asks for {points:.3e} balanced-yaw points ({lines} lines of {per_line} points, each point a golden-section search of about 110 statics solves), more than the limit of {MAX_BALANCE_POINTS}; lengthen `balance_step` to at least {:.3e} m or use fewer `lines`",
                (r.x[1] - r.x[0]).abs() / (MAX_BALANCE_POINTS as f64 / lines - 1.0).max(1.0)
            ));
        }
    } else if 2.0 * lines > MAX_WAYPOINTS as f64 {
        return Err(format!(
            "the raster has {lines:.3e} lines ({:.3e} waypoints), more than the limit of {MAX_WAYPOINTS} waypoints; use fewer `lines`, heights or yaws",
            2.0 * lines
        ));
    }
    let mut pts = Vec::new();
    let mut forward = true;
    for &yaw in &r.yaw {
        for (layer, &z) in r.z.iter().enumerate() {
            for k in 0..r.lines {
                let f = k as f64 / (r.lines - 1) as f64;
                // Alternate layers run the lines in opposite y order: a continuous path.
                let f = if layer % 2 == 1 { 1.0 - f } else { f };
                let yv = r.y[0] + f * (r.y[1] - r.y[0]);
                let (a, b) = if forward {
                    (r.x[0], r.x[1])
                } else {
                    (r.x[1], r.x[0])
                };
                if r.balance_yaw {
                    let nseg = ((b - a).abs() / r.balance_step).ceil().max(1.0) as usize;
                    for s in 0..=nseg {
                        let xv = a + (b - a) * s as f64 / nseg as f64;
                        let (by, tmin) = balanced_yaw(robot, xv, yv, z);
                        if tmin >= r.min_tension {
                            pts.push(PoseVector::new(xv, yv, z, 0.0, 0.0, by));
                        }
                    }
                } else {
                    pts.push(PoseVector::new(a, yv, z, 0.0, 0.0, yaw));
                    pts.push(PoseVector::new(b, yv, z, 0.0, 0.0, yaw));
                }
                forward = !forward;
            }
        }
    }
    Ok(pts)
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

/// Samples a polyline at constant speed, ping-ponging until `n` samples exist. Each
/// linear segment (and each traversal direction) gets its own id. Every inner
/// iteration writes a step, and a pass over the path that writes none ends the
/// expansion (the caller refuses a path shorter than one step), so the work is
/// bounded by `n` steps.
fn scan_steps(pts: &[PoseVector], speed: f64, period: f64, n: usize) -> Vec<Step> {
    let ds = speed * period;
    let mut steps = Vec::with_capacity(n);
    let mut order: Vec<PoseVector> = pts.to_vec();
    let mut seg_base = 0i64;
    let mut carry = 0.0; // distance already travelled into the current segment
    'outer: loop {
        let before = steps.len();
        for s in 0..order.len() - 1 {
            let (a, b) = (order[s], order[s + 1]);
            // Path length: translation, with rotations counted at 1 m per rad (assumed).
            let len = (b - a).norm();
            let mut d = carry;
            while d < len || (len == 0.0 && d == 0.0) {
                if steps.len() >= n {
                    break 'outer;
                }
                let f = if len > 0.0 { d / len } else { 0.0 };
                steps.push(Step {
                    t: steps.len() as f64 * period,
                    pose: a + (b - a) * f,
                    segment: seg_base + s as i64,
                    record: true,
                });
                d += ds;
                if len == 0.0 {
                    break;
                }
            }
            carry = d - len;
        }
        seg_base += order.len() as i64 - 1;
        order.reverse();
        if steps.len() >= n || steps.len() == before {
            break;
        }
    }
    steps
}

fn read_csv_poses(
    path: &Path,
    period: Option<f64>,
    limit: Option<usize>,
    robot: &Robot,
) -> Result<Vec<Step>, SimError> {
    let file = path.display().to_string();
    // Only a regular file of bounded size: a device (/dev/zero) or a FIFO would feed the
    // reader without end.
    let meta = std::fs::metadata(path).map_err(|e| {
        SimError::new(
            &file,
            format!("cannot read the pose CSV: {e}"),
            "check the `file` key of the trajectory (relative to the trajectory file)",
        )
    })?;
    if !meta.is_file() {
        return Err(SimError::new(
            &file,
            "the pose CSV is not a regular file (a device, FIFO or directory)",
            "point the `file` key at a CSV file",
        ));
    }
    if meta.len() > MAX_CSV_BYTES {
        return Err(SimError::new(
            &file,
            format!(
                "the pose CSV has {} bytes, more than the limit of {MAX_CSV_BYTES}",
                meta.len()
            ),
            "split the trajectory into several files",
        ));
    }
    let max_rows = MEMORY_LIMIT / bytes_per_sample(robot);
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| {
            SimError::new(
                &file,
                format!("cannot read the pose CSV: {e}"),
                "check the `file` key of the trajectory",
            )
        })?;
    let headers = rd
        .headers()
        .map_err(|e| {
            SimError::new(
                &file,
                format!("cannot read the header row: {e}"),
                "give a header row",
            )
        })?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let names = ["x", "y", "z", "roll", "pitch", "yaw"];
    let mut idx = [0usize; 6];
    for (k, n) in names.iter().enumerate() {
        idx[k] = col(n).ok_or_else(|| {
            SimError::new(
                format!("{file}:1"),
                format!("the pose CSV has no `{n}` column"),
                "give columns x, y, z, roll, pitch, yaw (m, rad); for an under-actuated robot roll and pitch may be 0",
            )
        })?;
    }
    let tcol = col("t");
    let scol = col("segment");
    if tcol.is_none() && period.is_none_or(|p| !(p > 0.0 && p.is_finite())) {
        return Err(SimError::new(
            &file,
            "the pose CSV has no `t` column and the trajectory no positive `sample_period`",
            "add one of them",
        ));
    }
    let mut steps = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (r, rec) in rd.records().enumerate() {
        let row = r + 2;
        if limit.is_some_and(|l| steps.len() >= l) {
            break;
        }
        if steps.len() >= max_rows {
            return Err(SimError::new(
                format!("{file}: row {row}"),
                check_memory(robot, row, row).err().unwrap_or_else(|| {
                    format!(
                        "more than {max_rows} rows would not fit in the memory limit of {:.1} GB",
                        MEMORY_LIMIT as f64 / 1e9
                    )
                }),
                "split the trajectory into several files, or pass --samples",
            ));
        }
        let rec = rec.map_err(|e| {
            SimError::new(
                format!("{file}:{row}"),
                format!("unreadable row: {e}"),
                "fix the CSV row",
            )
        })?;
        let num = |c: usize, name: &str| -> Result<f64, SimError> {
            let s = rec.get(c).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    SimError::new(
                        format!("{file}: row {row}, column `{name}`"),
                        format!("`{s}` is not a finite number"),
                        "give a finite number in SI units",
                    )
                })
        };
        let mut pose = PoseVector::zeros();
        for k in 0..6 {
            pose[k] = num(idx[k], names[k])?;
        }
        let t = match tcol {
            Some(c) => num(c, "t")?,
            None => steps.len() as f64 * period.unwrap_or(1.0),
        };
        if t <= last_t {
            return Err(SimError::new(
                format!("{file}: row {row}, column `t`"),
                format!("time {t} s does not increase"),
                "sort the rows by time",
            ));
        }
        last_t = t;
        let segment = match scol {
            Some(c) => {
                let s = rec.get(c).unwrap_or("");
                s.parse::<i64>().map_err(|_| {
                    SimError::new(
                        format!("{file}: row {row}, column `segment`"),
                        format!("`{s}` is not an integer"),
                        "give an integer segment id",
                    )
                })?
            }
            None => 0,
        };
        steps.push(Step {
            t,
            pose,
            segment,
            record: true,
        });
    }
    if steps.is_empty() {
        return Err(SimError::new(
            &file,
            "the pose CSV has a header but no pose row: the run would write an empty dataset",
            "add rows of x, y, z, roll, pitch, yaw (m, rad) below the header",
        ));
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_runs_at_speed_and_counts_samples() {
        let pts = vec![
            PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0),
            PoseVector::new(0.1, 0.0, 0.6, 0.0, 0.0, 0.0),
        ];
        let s = scan_steps(&pts, 0.01, 0.1, 250);
        assert_eq!(s.len(), 250);
        // 1 mm per sample along x, then back.
        assert!((s[1].pose[0] - 0.001).abs() < 1e-12);
        assert!((s[100].pose[0] - 0.1).abs() < 1e-9 && s[100].segment == 1);
        assert!((s[150].pose[0] - 0.05).abs() < 1e-9);
        assert!((s[249].t - 24.9).abs() < 1e-12);
    }

    #[test]
    fn scan_expansion_ends_on_degenerate_paths() {
        // Coinciding waypoints and a step longer than the path: the expansion ends
        // (the loader refuses both before; this is the expansion's own bound).
        let p = PoseVector::new(0.0, 0.0, 0.6, 0.0, 0.0, 0.0);
        assert!(scan_steps(&[p, p], 0.01, 0.1, 10).len() <= 10);
        let q = PoseVector::new(0.01, 0.0, 0.6, 0.0, 0.0, 0.0);
        assert!(scan_steps(&[p, q], 1e300, 0.1, 10).len() <= 10);
    }

    #[test]
    fn grid_has_settle_and_record_steps() {
        let src = TrajectorySource {
            trajectory: Trajectory::Grid {
                description: String::new(),
                x: vec![-1.0, 0.0, 1.0],
                y: vec![0.0, 1.0],
                z: 0.0,
                orientation: [0.0; 3],
                settle: 10.0,
                record: 1.0,
                sample_period: 0.5,
                settle_step: 5.0,
                serpentine: true,
            },
            path: PathBuf::from("g.toml"),
        };
        let robot = Robot::load(format!(
            "{}/../../robots/ipanema3.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let s = src.steps(&robot, None).unwrap();
        let rec: Vec<&Step> = s.iter().filter(|s| s.record).collect();
        assert_eq!(rec.len(), 12);
        // Two settling steps per pose: the command at t and t + 5 s, so each pose
        // settles the full 10 s.
        assert_eq!(s.len(), 12 + 12);
        // Serpentine: the second row starts at x = 1.
        assert_eq!(rec[6].pose[0], 1.0);
        assert!((rec[1].t - 10.5).abs() < 1e-12);
        assert!(s.windows(2).all(|w| w[1].t > w[0].t));
    }
}
