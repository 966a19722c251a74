//! The simulator's dataset as the estimator's dataset.

use sheave_estimate::{Dataset, DatasetError};

/// The simulated dataset `ds` as the estimator reads it, `name` naming it in errors.
///
/// The values are copied (an empty cell, `None`, becomes NaN); the estimator's
/// checks are those of reading the CSV file the simulator would write, and a value
/// that is not finite is refused, as that file's reader would refuse it.
pub fn to_estimate(ds: &sheave_sim::Dataset, name: &str) -> Result<Dataset, String> {
    let mut data = Vec::with_capacity(ds.rows.len() * ds.columns.len());
    for (r, s) in ds.rows.iter().enumerate() {
        for (k, v) in ds.values(s).into_iter().enumerate() {
            match v {
                Some(x) if !x.is_finite() => {
                    return Err(DatasetError {
                        file: name.to_string(),
                        line: r + 2,
                        row: Some(r + 1),
                        column: Some(ds.columns[k].clone()),
                        message: format!("`{x}` is not a finite number"),
                        hint: "the simulator wrote a value that is not finite; check the scenario's parameters".into(),
                    }
                    .to_string());
                }
                Some(x) => data.push(x),
                None => data.push(f64::NAN),
            }
        }
    }
    let columns: Vec<&str> = ds.columns.iter().map(String::as_str).collect();
    Dataset::from_columns(name, &columns, data).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The copy holds the very values (bit for bit) that the CSV text round trip gave.
    #[test]
    fn matches_the_csv_round_trip() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        let robot = sheave_model::Robot::load(format!("{root}/robots/irma4u.toml")).unwrap();
        let traj = sheave_sim::TrajectorySource::load(format!(
            "{root}/models/trajectories/irma4u-scan.toml"
        ))
        .unwrap();
        let steps = traj.steps(&robot, Some(300)).unwrap();
        let scenario =
            sheave_sim::Scenario::load(format!("{root}/models/scenarios/irma4u-all-effects.toml"))
                .unwrap();
        let mut sim = sheave_sim::Simulator::new(&robot, &scenario, 5).unwrap();
        let mut ds = sim.run(&steps, "scan", &mut |_, _| {}).unwrap();
        // A missing cell on a row, as a dropped reading leaves it.
        ds.rows[7].lengths[0] = None;
        let copy = to_estimate(&ds, "scan.csv").unwrap();
        let mut buf = Vec::new();
        ds.write_csv(&mut buf).unwrap();
        let parsed = Dataset::from_csv_str(std::str::from_utf8(&buf).unwrap(), "scan.csv").unwrap();
        assert_eq!(copy.columns(), parsed.columns());
        assert_eq!(copy.len(), parsed.len());
        assert!(copy.len() > 100);
        for r in 0..copy.len() {
            assert_eq!(copy.line(r), parsed.line(r));
            for (a, b) in copy.row(r).iter().zip(parsed.row(r)) {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{a} {b}"
                );
            }
        }
        let l1 = copy.column("l_1").unwrap();
        assert!(copy.value(7, l1).is_nan() && parsed.value(7, l1).is_nan());
    }
}
