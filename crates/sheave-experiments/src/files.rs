//! Writing the experiments' output files, and finding the repository's shipped files
//! (robots, models, trajectories, docs) the experiments read.

use sheave_identify::{ChannelModels, Options, model_files};
use sheave_model::Error;
use sheave_model::Robot;
use std::path::{Path, PathBuf};

/// The error of a failed write to `p`.
pub fn io_error(p: &Path, e: std::io::Error) -> Error {
    Error::other(
        p.display().to_string(),
        format!("cannot write: {e}"),
        "check the folder is writable",
    )
}

/// Writes `body` to `path` through a temporary file in the same directory and a
/// rename, so a failed write leaves no truncated file.
pub fn write_atomic(path: &Path, body: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension(format!(
        "{}.tmp{}",
        path.extension().and_then(|e| e.to_str()).unwrap_or(""),
        std::process::id()
    ));
    std::fs::write(&tmp, body)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::other(
                path.display().to_string(),
                format!("cannot write the file: {e}"),
                "check the directory exists and is writable",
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
) -> Result<(), Error> {
    for (name, text) in model_files(robot, models, opt, source, plots)? {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| io_error(parent, e))?;
        }
        std::fs::write(&p, text).map_err(|e| io_error(&p, e))?;
    }
    Ok(())
}

/// What marks a folder as a sheave checkout: the shipped robots and models.
pub const MARKERS: [&str; 2] = ["robots/irma4u.toml", "models/scenarios"];

/// Where the shipped files are (robots, models, trajectories, docs): a path is taken
/// as given when it exists (relative to the current directory), else relative to the
/// checkout's root, found in the current directory or a folder above it, or given
/// explicitly (`sheave reproduce --repo DIR`).
#[derive(Clone, Debug, Default)]
pub struct Repo {
    /// The checkout's root, when one was found.
    pub root: Option<PathBuf>,
}

/// Whether `dir` holds every marker of a checkout.
fn is_checkout(dir: &Path) -> bool {
    MARKERS.iter().all(|m| dir.join(m).exists())
}

impl Repo {
    /// A checkout rooted at `root` (not checked).
    pub fn at(root: impl Into<PathBuf>) -> Repo {
        Repo {
            root: Some(root.into()),
        }
    }

    /// The checkout at `explicit` (an error if it holds no shipped files), else the
    /// current directory or the nearest folder above it that is one, else none (then
    /// only paths that exist as given can be read).
    pub fn discover(explicit: Option<&Path>) -> Result<Repo, Error> {
        if let Some(dir) = explicit {
            if !is_checkout(dir) {
                return Err(Error::other(
                    format!("--repo {}", dir.display()),
                    format!("not a sheave checkout (it lacks {})", MARKERS.join(" or ")),
                    "give the folder holding robots/ and models/",
                ));
            }
            return Ok(Repo::at(dir));
        }
        let here = std::env::current_dir().ok();
        let root = here.as_deref().and_then(|h| {
            h.ancestors()
                .find(|d| is_checkout(d))
                .map(Path::to_path_buf)
        });
        Ok(Repo { root })
    }

    /// `path` as given if it exists, else under the root if it exists there; an error
    /// saying how to fix it otherwise.
    pub fn file(&self, path: &str) -> Result<PathBuf, Error> {
        let p = Path::new(path);
        if p.exists() {
            return Ok(p.to_path_buf());
        }
        match &self.root {
            Some(root) => {
                let alt = root.join(path);
                if alt.exists() {
                    Ok(alt)
                } else {
                    Err(Error::other(
                        path,
                        format!("no such file here or in the checkout {}", root.display()),
                        "check the path",
                    ))
                }
            }
            None => Err(Error::other(
                path,
                format!(
                    "no such file, and neither the current directory nor a folder above it is a sheave checkout (with {})",
                    MARKERS.join(" and ")
                ),
                "run from the checkout, pass --repo DIR (the checkout), or give the file's path",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_explicit_folder_without_shipped_files_is_refused_with_the_fix() {
        let dir = std::env::temp_dir().join(format!("sheave-repo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = Repo::discover(Some(&dir)).unwrap_err();
        assert!(
            e.message.contains("not a sheave checkout")
                && e.to_string().contains("; fix: give the folder"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_file_without_a_checkout_names_the_file_and_the_fix() {
        let e = Repo::default().file("robots/none.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("robots/none.toml: ") && e.hint.contains("--repo"),
            "{e}"
        );
    }

    #[test]
    fn the_checkout_above_the_crate_is_found() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let r = Repo::at(&root);
        assert!(r.file("robots/irma4u.toml").unwrap().is_file());
    }
}
