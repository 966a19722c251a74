//! The `csv` trajectory: commanded poses read from a CSV file.

use super::{MAX_CSV_BYTES, Step};
use crate::error::SimError;
use crate::simulator::{MEMORY_LIMIT, bytes_per_sample, check_memory};
use sheave_model::description::echo_cell;
use sheave_model::{PoseVector, Robot};
use std::path::Path;

pub(super) fn read_csv_poses(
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
    let mut idx = [0usize; 6];
    for (k, n) in sheave_model::COORDINATE_NAMES.iter().enumerate() {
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
                        format!("`{}` is not a finite number", echo_cell(s)),
                        "give a finite number in SI units",
                    )
                })
        };
        let mut pose = PoseVector::zeros();
        for k in 0..6 {
            pose[k] = num(idx[k], sheave_model::COORDINATE_NAMES[k])?;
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
                        format!("`{}` is not an integer", echo_cell(s)),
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
