//! Writing the experiments' output files, and finding the repository's shipped files
//! (robots, models, trajectories, docs) the experiments read.

use sheave_identify::{ChannelModels, KINDS, Options, model_file, svg};
use sheave_model::Robot;
use std::path::{Path, PathBuf};

/// The error line of a failed write.
pub fn io_error(p: &Path, e: std::io::Error) -> String {
    format!(
        "{}: cannot write: {e}; check the folder is writable",
        p.display()
    )
}

/// Writes `body` to `path` through a temporary file in the same directory and a
/// rename, so a failed write leaves no truncated file.
pub fn write_atomic(path: &Path, body: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension(format!(
        "{}.tmp{}",
        path.extension().and_then(|e| e.to_str()).unwrap_or(""),
        std::process::id()
    ));
    std::fs::write(&tmp, body)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!(
                "{}: cannot write the file: {e}; fix: check the directory exists and is writable",
                path.display()
            )
        })
}

/// Writes the four model files (`constant.toml`, ... as `sheave fit-errors` writes
/// them) into `dir`, and with `plots` one SVG per identified channel into `dir/plots`.
pub fn write_models(
    robot: &Robot,
    models: &[ChannelModels],
    opt: &Options,
    source: &str,
    dir: &Path,
    plots: bool,
) -> Result<(), String> {
    let io = |p: &Path, e: std::io::Error| {
        format!(
            "{}: cannot write: {e}; check that the folder can be created and written",
            p.display()
        )
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    for kind in KINDS {
        let p = dir.join(format!("{kind}.toml"));
        std::fs::write(&p, model_file(robot, models, kind, opt, source)).map_err(|e| io(&p, e))?;
    }
    if plots {
        let pd = dir.join("plots");
        std::fs::create_dir_all(&pd).map_err(|e| io(&pd, e))?;
        for m in models {
            if let Some(svg) = svg::plot(m) {
                let p = pd.join(format!("{}.svg", m.samples.label));
                std::fs::write(&p, svg).map_err(|e| io(&p, e))?;
            }
        }
    }
    Ok(())
}

/// Where the shipped files are: a path is taken as given when it exists (relative to
/// the current directory), else relative to the repository root.
#[derive(Clone, Debug)]
pub struct Repo {
    /// The repository root (the folder holding `robots/` and `models/`).
    pub root: PathBuf,
}

impl Repo {
    /// A repository rooted at `root`.
    pub fn at(root: impl Into<PathBuf>) -> Repo {
        Repo { root: root.into() }
    }

    /// `path` as given if it exists, else under the root if it exists there, else as
    /// given (so the error names the path the user wrote).
    pub fn file(&self, path: &str) -> PathBuf {
        let p = Path::new(path);
        if p.exists() {
            return p.to_path_buf();
        }
        let alt = self.root.join(path);
        if alt.exists() { alt } else { p.to_path_buf() }
    }
}
