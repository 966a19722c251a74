//! The files an identification writes: the four error-model files and the plots.

use crate::identify::{ChannelModels, KINDS, Options, model_file};
use crate::svg;
use sheave_model::{Error, Robot};
use std::path::PathBuf;

/// The files of one identification, as `(path relative to the output folder, text)`:
/// `constant.toml`, `linear.toml`, `inverse.toml`, `polynomial.toml` (in [`KINDS`]
/// order) and, with `plots`, `plots/<label>.svg` for every channel with a fit.
/// `source` names the data in the files' header. Writing them is the caller's: the
/// command line stages them as one all-or-nothing set of outputs.
pub fn model_files(
    robot: &Robot,
    models: &[ChannelModels],
    opt: &Options,
    source: &str,
    plots: bool,
) -> Result<Vec<(PathBuf, String)>, Error> {
    let mut files = Vec::with_capacity(KINDS.len() + models.len());
    for kind in KINDS {
        files.push((
            PathBuf::from(format!("{kind}.toml")),
            model_file(robot, models, kind, opt, source)?,
        ));
    }
    if plots {
        for m in models {
            if let Some(svg) = svg::plot(m) {
                files.push((
                    PathBuf::from("plots").join(format!("{}.svg", m.samples.label)),
                    svg,
                ));
            }
        }
    }
    Ok(files)
}
