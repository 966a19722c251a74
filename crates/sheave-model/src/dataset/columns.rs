//! The dataset's column vocabulary: the check that every column is one the format
//! knows, and the pose column groups.

use super::{Dataset, table_error};
use crate::{Error, Robot, Signal};
use std::collections::HashMap;

impl Dataset {
    /// Checks that every column is one the dataset format knows for `robot`
    /// (docs/datasets.md): a [`Signal`] (`t`, `segment`, `payload`, `l_<i>`,
    /// `sigma_<i>`, `tau_<i>`, `laser_<i>` for a cable `i` of the robot, `roll`,
    /// `pitch`, `yaw`, the `gt_*` and `cmd_*` pose columns), or a column for which
    /// `reads` is true (the columns the estimator's channels read). Anything else (a
    /// typo, `l_5` on a 4-cable robot) is an error naming the column: it would
    /// otherwise be ignored without a word.
    pub fn check_columns(&self, robot: &Robot, reads: &dyn Fn(&str) -> bool) -> Result<(), Error> {
        let known = |c: &str| -> bool {
            match Signal::parse(c) {
                Some(s) => s.cable().is_none_or(|i| robot.cable(i).is_some()),
                None => false,
            }
        };
        match self.columns.iter().find(|c| !known(c) && !reads(c)) {
            None => Ok(()),
            Some(c) => Err(table_error(
                &self.source,
                1,
                None,
                Some(c),
                format!(
                    "the column is not a dataset column for robot `{}` (cables 1 to {})",
                    robot.name(),
                    robot.cable_count()
                ),
                "rename or remove the column; docs/datasets.md lists the columns",
            )),
        }
    }

    /// The six columns of a pose signal in pose-vector order, if all present:
    /// `pose_columns(Signal::Truth)` for `gt_x ... gt_yaw`, `pose_columns(Signal::Command)`
    /// for `cmd_x ... cmd_yaw`.
    pub fn pose_columns(&self, signal: fn(usize) -> Signal) -> Option<[usize; 6]> {
        let mut out = [0; 6];
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.signal(signal(k))?;
        }
        Some(out)
    }
}

/// The column index of a header (for a CSV file, or columns given in memory) and the
/// position of `t`: every column named, no name twice, `t` present. Errors are on
/// line 1 of `file`.
pub(super) fn index_columns(
    file: &str,
    columns: &[String],
) -> Result<(HashMap<String, usize>, usize), Error> {
    let err = |column: Option<&str>, message: String, hint: &str| {
        table_error(file, 1, None, column, message, hint)
    };
    let mut index = HashMap::new();
    for (k, c) in columns.iter().enumerate() {
        if c.is_empty() {
            return Err(err(
                None,
                format!("column {} of the header is unnamed", k + 1),
                "name every column",
            ));
        }
        if index.insert(c.clone(), k).is_some() {
            return Err(err(
                Some(c),
                "the column appears twice in the header".into(),
                "keep one column of each name",
            ));
        }
    }
    let time = Signal::Time.column();
    let Some(&t_col) = index.get(&time) else {
        return Err(err(
            Some(&time),
            "the required time column is missing".into(),
            "add a `t` column of time stamps in seconds",
        ));
    };
    Ok((index, t_col))
}

/// The rule for time stamps, shared by every way rows enter a dataset: present, and not
/// before the previous row's (`last`; minus infinity for the first row). `in_file`
/// words the error for a CSV file (a missing stamp is an empty cell) rather than rows
/// in memory. The error is the message and its fix, for the caller to place at its
/// row's `t` cell.
pub(super) fn check_time(t: f64, last: f64, in_file: bool) -> Result<(), (String, &'static str)> {
    if t.is_nan() {
        let how = if in_file { "empty" } else { "missing" };
        return Err((
            format!("the time stamp is {how}"),
            "give every row a time stamp",
        ));
    }
    if t < last {
        return Err((
            format!("time goes backwards ({t} s after {last} s)"),
            if in_file {
                "sort the rows by time, or split runs with a `segment` column and increasing t within the file"
            } else {
                "sort the rows by time, or split runs with a `segment` column and increasing t within the dataset"
            },
        ));
    }
    Ok(())
}
