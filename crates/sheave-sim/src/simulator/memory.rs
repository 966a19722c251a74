//! The memory budget of a run: what a recorded sample costs and the limit a run is
//! checked against before it starts.

use crate::dataset::Sample;
use crate::trajectory::Step;
use sheave_model::Robot;

/// The most memory a run's steps and dataset may take in memory (bytes): a run that
/// would need more is refused up front with the figure. Assumed: 4 GiB, what a
/// laptop can spare; about 7 million samples of a 4-cable robot.
pub const MEMORY_LIMIT: usize = 4 << 30;

/// The memory one recorded sample of `robot` takes in a run (bytes): its step, its
/// row and the row's four per-cable vectors (an estimate: allocator overhead aside).
pub fn bytes_per_sample(robot: &Robot) -> usize {
    std::mem::size_of::<Step>()
        + std::mem::size_of::<Sample>()
        + 4 * robot.cable_count() * std::mem::size_of::<Option<f64>>()
}

/// Refuses, with the figure it would need, a run of `samples` recorded samples (and
/// `steps` steps in all) of `robot` that would not fit in [`MEMORY_LIMIT`].
pub fn check_memory(robot: &Robot, steps: usize, samples: usize) -> Result<(), String> {
    let need = steps as f64 * std::mem::size_of::<Step>() as f64
        + samples as f64 * (bytes_per_sample(robot) - std::mem::size_of::<Step>()) as f64;
    if need > MEMORY_LIMIT as f64 {
        let per = bytes_per_sample(robot);
        return Err(format!(
            "the run would need about {:.1} GB for {samples} samples ({per} B each on robot `{}`); the limit is {:.1} GB, about {} samples",
            need / 1e9,
            robot.name(),
            MEMORY_LIMIT as f64 / 1e9,
            MEMORY_LIMIT / per
        ));
    }
    Ok(())
}
