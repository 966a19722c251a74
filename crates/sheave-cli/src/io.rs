//! Output safety of the command line (docs/cli.md, "Outputs"):
//!
//! - standard output: [`outln!`] and [`out!`] are drop-in replacements of `println!`
//!   and `print!` inside a function returning `Result<_, String>`; a failed write
//!   (a full disk, `> /dev/full`) becomes one error line instead of a panic;
//! - output files: [`Outputs`] writes every file through a temporary file in the
//!   same directory renamed into place, refuses a path that is also an input or
//!   given for two outputs, replaces an existing file only with `--force`, and
//!   renames only once every output of the command was written.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// `println!` that returns the error of a failed write to standard output from the
/// enclosing function (which returns `Result<_, String>`) instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        $crate::io::stdout_result(writeln!(::std::io::stdout().lock(), $($arg)*))?
    }};
}

/// `print!` that returns the error of a failed write to standard output from the
/// enclosing function (which returns `Result<_, String>`) instead of panicking.
/// What stays buffered is flushed, and checked, when `main` ends.
#[allow(unused_macros)] // for the commands that print without a newline
macro_rules! out {
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        $crate::io::stdout_result(write!(::std::io::stdout().lock(), $($arg)*))?
    }};
}

#[allow(unused_imports)]
// the macros are used by textual scope; these allow `crate::io::outln!`
pub(crate) use {out, outln};

/// The one error line of a failed write to standard output.
pub fn stdout_result(r: std::io::Result<()>) -> Result<(), String> {
    r.map_err(|e| {
        format!(
            "cannot write to standard output: {e}; fix: free space on the disk it goes to, or redirect it to a writable file"
        )
    })
}

/// Flushes standard output (what [`out!`] left buffered), with the error as one line.
pub fn flush_stdout() -> Result<(), String> {
    stdout_result(std::io::stdout().lock().flush())
}

static FORCE: AtomicBool = AtomicBool::new(false);
static TMP_SERIAL: AtomicUsize = AtomicUsize::new(0);

/// Sets the global `--force` flag (once, in `main`): existing output files may be
/// replaced.
pub fn set_force(force: bool) {
    FORCE.store(force, Ordering::Relaxed);
}

/// Whether `--force` was given.
pub fn force() -> bool {
    FORCE.load(Ordering::Relaxed)
}

/// Writes `text` to `path` through a temporary file in the same directory and a
/// rename, replacing the file if it exists: for a file a command updates in place on
/// purpose (a generated section of a document). Outputs a user names go through
/// [`Outputs`] instead.
pub fn write_atomic(path: &str, text: &str) -> Result<(), String> {
    let mut o = Outputs::with_force(true);
    o.stage(path, text)?;
    o.commit()
}

/// A path as the user gave it and as resolved: symlinks of the existing part
/// followed, `.` and `..` removed, absolute.
#[derive(Debug, Clone)]
struct Resolved {
    given: String,
    path: PathBuf,
    /// (device, inode) of an existing file: catches hard links.
    id: Option<(u64, u64)>,
}

#[cfg(unix)]
fn file_id(m: &std::fs::Metadata) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    Some((m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn file_id(_: &std::fs::Metadata) -> Option<(u64, u64)> {
    None
}

/// Resolves `p`: the longest existing ancestor is canonicalised (symlinks followed)
/// and the rest appended with `.` and `..` applied lexically. Also returns the
/// existing ancestor.
fn resolve(p: &Path) -> (Resolved, PathBuf) {
    let given = p.display().to_string();
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut base = abs.clone();
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    let canon = loop {
        if let Ok(c) = base.canonicalize() {
            break c;
        }
        match (base.file_name(), base.parent()) {
            (Some(name), Some(parent)) => {
                rest.push(name.to_os_string());
                base = parent.to_path_buf();
            }
            _ => break base.clone(),
        }
    };
    let existing = canon.clone();
    let mut path = canon;
    for part in rest.iter().rev() {
        match Path::new(part).components().next() {
            Some(Component::ParentDir) => {
                path.pop();
            }
            Some(Component::CurDir) | None => {}
            _ => path.push(part),
        }
    }
    let id = std::fs::metadata(&path).ok().and_then(|m| file_id(&m));
    (Resolved { given, path, id }, existing)
}

fn same(a: &Resolved, b: &Resolved) -> bool {
    a.path == b.path || (a.id.is_some() && a.id == b.id)
}

/// A staged output: the temporary file (none for a device, written directly) and
/// the final path.
struct Staged {
    tmp: Option<PathBuf>,
    path: PathBuf,
    given: String,
}

/// The output files of one command (docs/cli.md, "Outputs").
///
/// ```ignore
/// let mut out = Outputs::new();
/// out.input(&a.robot).input(&a.data);
/// out.output(&a.output)?;            // early: before the long work
/// // ... the work ...
/// out.stage(&a.output, text)?;       // writes a temporary file next to it
/// out.commit()?;                     // renames every staged file into place
/// ```
///
/// Dropped without [`Outputs::commit`] (an error on the way), it removes its
/// temporary files: nothing of the command's outputs is left behind.
pub struct Outputs {
    force: bool,
    inputs: Vec<Resolved>,
    outputs: Vec<Resolved>,
    dirs: Vec<PathBuf>,
    staged: Vec<Staged>,
}

impl Default for Outputs {
    fn default() -> Self {
        Self::new()
    }
}

impl Outputs {
    /// Outputs under the global `--force` flag.
    pub fn new() -> Self {
        Self::with_force(force())
    }

    /// Outputs that may (`true`) or may not replace existing files.
    pub fn with_force(force: bool) -> Self {
        Outputs {
            force,
            inputs: Vec::new(),
            outputs: Vec::new(),
            dirs: Vec::new(),
            staged: Vec::new(),
        }
    }

    /// Declares an input file of the command: no output may be written over it.
    pub fn input(&mut self, path: impl AsRef<Path>) -> &mut Self {
        let (r, _) = resolve(path.as_ref());
        self.inputs.push(r);
        self
    }

    /// Declares an output directory: created (with its parents) when a file in it is
    /// staged; files in it are declared with [`Outputs::output`] or at
    /// [`Outputs::stage`]. Fails if the path is an existing file or an input.
    pub fn dir(&mut self, path: impl AsRef<Path>) -> Result<&mut Self, String> {
        let (r, existing) = resolve(path.as_ref());
        if !existing.is_dir() {
            return Err(format!(
                "{}: {} is not a directory; fix: give a directory path for the output folder",
                r.given,
                existing.display()
            ));
        }
        if let Some(i) = self.inputs.iter().find(|i| same(i, &r)) {
            return Err(format!(
                "{}: this is an input of the command ({}); fix: choose another output folder, sheave never writes over its inputs",
                r.given, i.given
            ));
        }
        self.dirs.push(r.path);
        Ok(self)
    }

    /// Declares an output file, checked now (before the command's work): it is not
    /// an input, not another output, not a directory, its directory exists (or is a
    /// declared output directory), and if it exists `--force` was given. A device
    /// (`/dev/null`, `/dev/stdout`) is written directly.
    pub fn output(&mut self, path: impl AsRef<Path>) -> Result<&mut Self, String> {
        let (r, existing) = resolve(path.as_ref());
        let g = &r.given;
        if let Some(i) = self.inputs.iter().find(|i| same(i, &r)) {
            let also = if i.given == *g {
                String::new()
            } else {
                format!(" ({})", i.given)
            };
            return Err(format!(
                "{g}: this file is also an input of the command{also}; fix: choose another output path, sheave never writes over its inputs"
            ));
        }
        if let Some(o) = self.outputs.iter().find(|o| same(o, &r)) {
            let also = if o.given == *g {
                String::new()
            } else {
                format!(" (as {})", o.given)
            };
            return Err(format!(
                "{g}: this path is given for two outputs{also}; fix: give each output its own path"
            ));
        }
        match std::fs::metadata(&r.path) {
            Ok(m) if m.is_dir() => {
                return Err(format!(
                    "{g}: is a directory; fix: give a file path for this output"
                ));
            }
            Ok(m) if m.is_file() && !self.force => {
                return Err(format!(
                    "{g}: the file exists; fix: pass --force to replace it, or choose another path"
                ));
            }
            Ok(_) => {}
            Err(_) => {
                let parent = r.path.parent().unwrap_or(Path::new("/"));
                let in_dir = self.dirs.iter().any(|d| parent.starts_with(d));
                if !(existing.is_dir() && (existing == parent || in_dir)) {
                    let missing = if existing.is_dir() {
                        format!("the directory {} does not exist", parent.display())
                    } else {
                        format!("{} is not a directory", existing.display())
                    };
                    return Err(format!(
                        "{g}: cannot create the file: {missing}; fix: create the directory or choose another path"
                    ));
                }
            }
        }
        self.outputs.push(r);
        Ok(self)
    }

    /// Writes `bytes` for the output `path` (declared now if it was not): into a
    /// temporary file next to it, renamed into place by [`Outputs::commit`].
    pub fn stage(&mut self, path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> Result<(), String> {
        self.stage_with(path, |w| w.write_all(bytes.as_ref()))
    }

    /// Like [`Outputs::stage`], streaming: `write` writes the contents into the
    /// (buffered) temporary file.
    pub fn stage_with(
        &mut self,
        path: impl AsRef<Path>,
        write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
    ) -> Result<(), String> {
        let path = path.as_ref();
        let (r, _) = resolve(path);
        if !self.outputs.iter().any(|o| o.path == r.path) {
            self.output(path)?;
        }
        let given = r.given.clone();
        let fail = |e: std::io::Error| {
            format!(
                "{given}: cannot write the file: {e}; fix: check the disk space and that the directory is writable"
            )
        };
        let device = std::fs::metadata(&r.path).is_ok_and(|m| !m.is_file());
        if device {
            // Devices and pipes are written in place: there is nothing to replace.
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(&r.path)
                .map_err(fail)?;
            let mut w = BufWriter::new(f);
            write(&mut w).and_then(|()| w.flush()).map_err(fail)?;
            self.staged.push(Staged {
                tmp: None,
                path: r.path,
                given: r.given,
            });
            return Ok(());
        }
        let parent = r.path.parent().unwrap_or(Path::new("/"));
        if self.dirs.iter().any(|d| parent.starts_with(d)) {
            std::fs::create_dir_all(parent).map_err(|e| {
                format!(
                    "{}: cannot create the directory: {e}; fix: check that the folder can be created and written",
                    parent.display()
                )
            })?;
        }
        let name = r.path.file_name().unwrap_or_default().to_string_lossy();
        let tmp = parent.join(format!(
            ".{name}.{}.{}.tmp",
            std::process::id(),
            TMP_SERIAL.fetch_add(1, Ordering::Relaxed)
        ));
        let res = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .and_then(|f| {
                let mut w = BufWriter::new(f);
                write(&mut w)?;
                let f = w.into_inner().map_err(|e| e.into_error())?;
                // A full disk may only show when the data reach it.
                f.sync_all()
            });
        if let Err(e) = res {
            let _ = std::fs::remove_file(&tmp);
            return Err(fail(e));
        }
        self.staged.push(Staged {
            tmp: Some(tmp),
            path: r.path,
            given: r.given,
        });
        Ok(())
    }

    /// Renames every staged file into place. Call it once every output was staged.
    pub fn commit(mut self) -> Result<(), String> {
        let staged = std::mem::take(&mut self.staged);
        let mut err = None;
        for s in staged {
            let Some(tmp) = s.tmp else { continue };
            if err.is_some() {
                let _ = std::fs::remove_file(&tmp);
                continue;
            }
            if let Err(e) = std::fs::rename(&tmp, &s.path) {
                let _ = std::fs::remove_file(&tmp);
                err = Some(format!(
                    "{}: cannot replace the file: {e}; fix: check that the directory is writable",
                    s.given
                ));
            }
        }
        err.map_or(Ok(()), Err)
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for s in &self.staged {
            if let Some(tmp) = &s.tmp {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}
