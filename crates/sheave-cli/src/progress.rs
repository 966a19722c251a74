//! The progress bar of `sheave` (drawn on stderr when it is a terminal): the one of
//! `sheave_experiments`.

pub use sheave_experiments::progress::bar;
