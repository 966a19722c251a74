//! The papers' experiments run on sheave's simulator, as library code: each returns a
//! typed result that renders its tables as text (and JSON, SVG or markdown) and
//! writes its output files; none prints. The `sheave reproduce` and `sheave bench`
//! commands are thin fronts over these (docs/architecture.md).
//!
//! - [`tension_aware`]: "Tension-aware error models" on IRMA4U: simulate the
//!   workspace scan, split by segment, identify the error models (Table 1), estimate
//!   the test segments with each (Table 2); docs/reproductions/tension-aware.md.
//! - [`dclm`]: the DCLM paper on IPAnema 3: the grid with and without payload
//!   (Table 4), its heatmaps (Figs. 6-7), and a 1 ms controller;
//!   docs/reproductions/dclm.md.
//! - [`diagnosis`]: the sim-to-real gap diagnosis scored on simulated logs whose
//!   effects it is never told; docs/diagnosis.md.
//! - [`bench`](mod@bench): sheave's own solver timings and the cost of effect-aware estimation,
//!   and the harness the peer comparison (crates/sheave-bench) builds on.
//!
//! Progress is drawn only on stderr and only when asked ([`progress::Progress`]).

pub mod bench;
pub mod dclm;
pub mod diagnosis;
pub mod files;
pub mod progress;
pub mod tension_aware;

pub use files::Repo;
pub use progress::Progress;
