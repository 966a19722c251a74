//! The dataset's column vocabulary: the check that every column is one the format
//! knows, and the pose column groups.

use super::{Dataset, DatasetError};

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
        const POSE: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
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
                    robot.name,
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
