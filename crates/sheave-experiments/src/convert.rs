//! The simulator's dataset as the estimator's dataset.

use sheave_estimate::Dataset;

/// The simulated dataset `ds` as the estimator reads it, `name` naming it in errors.
///
/// The estimator's dataset has no public constructor from columns, so the conversion
/// goes through the CSV text the simulator writes (every value printed in Rust's
/// shortest round-trip form, so no digit is lost); a column constructor on
/// `sheave_estimate::Dataset` would make it a copy.
pub fn to_estimate(ds: &sheave_sim::Dataset, name: &str) -> Result<Dataset, String> {
    let mut buf = Vec::new();
    ds.write_csv(&mut buf).map_err(|e| format!("{name}: {e}"))?;
    let text = String::from_utf8(buf).map_err(|e| format!("{name}: {e}"))?;
    Dataset::from_csv_str(&text, name).map_err(|e| e.to_string())
}
