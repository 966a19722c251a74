//! # sheave-identify
//!
//! Learns how the error of each cable-length and swivel-angle reading grows as the
//! cable's tension falls (the tension-aware paper's Section 4):
//!
//! 1. error samples at the ground-truth pose, `e = |z - h(zeta_gt)|` (Eq. 11),
//!    paired with the cable's tension ([`identify::error_samples`]);
//! 2. fixed-width tension bins keeping each bin's peak error, a conservative
//!    envelope ([`fit::bin_peaks`]);
//! 3. density-aware weighted least squares of the peaks, weights from a Gaussian
//!    kernel density estimate of the tensions with Silverman's bandwidth
//!    ([`fit::kde_weights`]), for the `linear` (b <= 0 enforced), `inverse` (c >= 0)
//!    and `polynomial` models, and the `constant` baseline (the errors' standard
//!    deviation) ([`identify::identify`]);
//! 4. ready-to-use error-model files ([`identify::model_file`], all of them with the
//!    plots: [`files::model_files`]), the paper's Table 1
//!    ([`identify::table1`]) and SVG plots ([`svg::plot`]).

#![deny(missing_docs)]

pub mod files;
pub mod fit;
pub mod identify;
pub mod svg;

pub use files::model_files;
pub use identify::{
    ChannelModels, ErrorSamples, KINDS, Options, Quantity, channel_error_samples, check_finite,
    dataset_channels, error_samples, identify, model_file, table1,
};
