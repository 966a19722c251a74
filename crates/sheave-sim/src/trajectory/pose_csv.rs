//! The `csv` trajectory: commanded poses read from a CSV file.

use super::{MAX_CSV_BYTES, Step};
use crate::simulator::{MEMORY_LIMIT, bytes_per_sample, check_memory};
use sheave_model::description::echo_cell;
use sheave_model::{Error, Location};
use sheave_model::{PoseVector, Robot};
use std::path::Path;

pub(super) fn read_csv_poses(
    path: &Path,
    period: Option<f64>,
    limit: Option<usize>,
    robot: &Robot,
) -> Result<Vec<Step>, Error> {
    let file = path.display().to_string();
    // Only a regular file of bounded size: a device (/dev/zero) or a FIFO would feed the
    // reader without end.
    let meta = std::fs::metadata(path).map_err(|e| {
        Error::new(
            Location::text(&file, 0, 0, ""),
            format!("cannot read the pose CSV: {e}"),
            "check the `file` key of the trajectory (relative to the trajectory file)",
        )
    })?;
    if !meta.is_file() {
        return Err(Error::new(
            Location::text(&file, 0, 0, ""),
            "the pose CSV is not a regular file (a device, FIFO or directory)",
            "point the `file` key at a CSV file",
        ));
    }
    if meta.len() > MAX_CSV_BYTES {
        return Err(Error::new(
            Location::text(&file, 0, 0, ""),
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
            Error::new(
                Location::text(&file, 0, 0, ""),
                format!("cannot read the pose CSV: {e}"),
                "check the `file` key of the trajectory",
            )
        })?;
    let headers = rd
        .headers()
        .map_err(|e| {
            Error::new(
                Location::text(&file, 0, 0, ""),
                format!("cannot read the header row: {e}"),
                "give a header row",
            )
        })?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let mut idx = [0usize; 6];
    for (k, n) in sheave_model::COORDINATE_NAMES.iter().enumerate() {
        idx[k] = col(n).ok_or_else(|| {
            Error::new(
                Location::table(&file, 1, None, None),
                format!("the pose CSV has no `{n}` column"),
                "give columns x, y, z, roll, pitch, yaw (m, rad); for an under-actuated robot roll and pitch may be 0",
            )
        })?;
    }
    let tcol = col("t");
    let scol = col("segment");
    if tcol.is_none() && period.is_none_or(|p| !(p > 0.0 && p.is_finite())) {
        return Err(Error::new(
            Location::text(&file, 0, 0, ""),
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
            return Err(Error::new(
                Location::table(&file, row, Some(r + 1), None),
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
            Error::new(
                Location::table(&file, row, None, None),
                format!("unreadable row: {e}"),
                "fix the CSV row",
            )
        })?;
        // The record's own line: differs from `row` after a quoted cell with a newline.
        let line = rec.position().map_or(row, |p| p.line() as usize);
        let num = |c: usize, name: &str| -> Result<f64, Error> {
            let s = rec.get(c).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::new(
                        Location::table(&file, line, Some(r + 1), Some(name.to_string())),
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
            return Err(Error::new(
                Location::table(&file, line, Some(r + 1), Some("t".to_string())),
                format!("time {t} s does not increase"),
                "sort the rows by time",
            ));
        }
        last_t = t;
        let segment = match scol {
            Some(c) => {
                let s = rec.get(c).unwrap_or("");
                s.parse::<i64>().map_err(|_| {
                    Error::new(
                        Location::table(&file, line, Some(r + 1), Some("segment".to_string())),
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
        return Err(Error::new(
            Location::text(&file, 0, 0, ""),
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
    fn a_bad_cell_is_placed_as_in_a_dataset() {
        let robot = Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/irma4u.toml"
        ))
        .unwrap();
        let path = std::env::temp_dir().join(format!("sheave-poses-{}.csv", std::process::id()));
        std::fs::write(
            &path,
            "t,x,y,z,roll,pitch,yaw\n0,0,0,0.5,0,0,0\n0.1,0,oops,0.5,0,0,0\n",
        )
        .unwrap();
        let e = read_csv_poses(&path, None, None, &robot).unwrap_err();
        std::fs::remove_file(&path).unwrap();
        // Line 3 of the file is its data row 2, as a dataset's errors say it.
        assert_eq!(
            e.location,
            Location::table(path.display().to_string(), 3, Some(2), Some("y".into()))
        );
        let text = e.to_string();
        assert!(
            text.contains(":3 (row 2), column `y`: `oops` is not a finite number; fix: "),
            "{text}"
        );
    }
}
