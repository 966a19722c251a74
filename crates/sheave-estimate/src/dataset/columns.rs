//! The dataset's column vocabulary: the check that every column is one the format
//! knows, and the pose column groups.

use super::{Dataset, DatasetError};
use std::collections::HashMap;

impl Dataset {
    /// Checks that every column is one the dataset format knows for `robot`
    /// (docs/datasets.md): `t`, `segment`, `payload`, `l_<i>`, `sigma_<i>`, `tau_<i>`,
    /// `laser_<i>` for a cable `i` of the robot, `roll`, `pitch`, `yaw`, `gt_*` and
    /// `cmd_*` pose columns, or a column a channel of `set` reads. Anything else (a
    /// typo, `l_5` on a 4-cable robot) is an error naming the column: it would
    /// otherwise be ignored without a word.
    pub fn check_columns(
        &self,
        robot: &sheave_model::Robot,
        set: &crate::ChannelSet,
    ) -> Result<(), DatasetError> {
        const POSE: [&str; 6] = sheave_model::COORDINATE_NAMES;
        let known = |c: &str| -> bool {
            if matches!(c, "t" | "segment" | "payload" | "roll" | "pitch" | "yaw") {
                return true;
            }
            for prefix in ["gt_", "cmd_"] {
                if c.strip_prefix(prefix).is_some_and(|p| POSE.contains(&p)) {
                    return true;
                }
            }
            for prefix in ["l_", "sigma_", "tau_", "laser_"] {
                if let Some(i) = c.strip_prefix(prefix)
                    && let Ok(i) = i.parse::<usize>()
                    && robot.cable(i).is_some()
                    && i.to_string() == c[prefix.len()..]
                {
                    return true;
                }
            }
            set.specs.iter().any(|s| {
                s.channel.measurement_column() == c || s.channel.aux_column().as_deref() == Some(c)
            })
        };
        match self.columns.iter().find(|c| !known(c)) {
            None => Ok(()),
            Some(c) => Err(DatasetError {
                file: self.source.clone(),
                line: 1,
                row: None,
                column: Some(c.clone()),
                message: format!(
                    "the column is not a dataset column for robot `{}` (cables 1 to {})",
                    robot.name(),
                    robot.cable_count()
                ),
                hint: "rename or remove the column; docs/datasets.md lists the columns".into(),
            }),
        }
    }

    /// The six columns `<prefix>x ... <prefix>yaw` (e.g. `gt_`), if all present.
    pub fn pose_columns(&self, prefix: &str) -> Option<[usize; 6]> {
        let names = ["x", "y", "z", "roll", "pitch", "yaw"];
        let mut out = [0; 6];
        for (k, n) in names.iter().enumerate() {
            out[k] = self.column(&format!("{prefix}{n}"))?;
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
) -> Result<(HashMap<String, usize>, usize), DatasetError> {
    let err = |column: Option<&str>, message: String, hint: &str| DatasetError {
        file: file.to_string(),
        line: 1,
        row: None,
        column: column.map(str::to_string),
        message,
        hint: hint.to_string(),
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
    let Some(&t_col) = index.get("t") else {
        return Err(err(
            Some("t"),
            "the required time column is missing".into(),
            "add a `t` column of time stamps in seconds",
        ));
    };
    Ok((index, t_col))
}
