//! Plausible magnitudes of the values in a robot file.
//!
//! A value outside these ranges is refused at load with the range in the message: it
//! is a typing slip (a missing decimal point, a unit mix-up) or a hostile input, and
//! a magnitude like 1e308 would otherwise overflow inside the kinematics and statics
//! (infinite lengths, solvers that never converge). All bounds are *assumed*: each is
//! one to three orders of magnitude beyond the largest cable robots built (frames of a
//! few hundred metres, payloads of a few tonnes) and is listed in `docs/robots.md`.

use std::f64::consts::PI;

/// Largest coordinate of any point in the frame or platform, and of the home position
/// (m): anchors `d` and `position`, `platform_anchor`, `center_of_gravity`, `home`'s
/// x, y, z, `encoder.zero` and `laser.offset`. Assumed.
pub const MAX_COORDINATE: f64 = 1.0e3;

/// Largest pulley radius `r` (m). Assumed: pulleys are centimetres to decimetres.
pub const MAX_PULLEY_RADIUS: f64 = 1.0;

/// Largest magnitude of a home angle (rad): roll, pitch and yaw lie in `[-pi, pi]`.
pub const MAX_ANGLE: f64 = PI;

/// Largest platform mass (kg). Assumed.
pub const MAX_MASS: f64 = 1.0e5;

/// Largest principal moment or product of inertia (kg m^2). Assumed.
pub const MAX_INERTIA: f64 = 1.0e6;

/// Largest axial stiffness EA (N). Assumed: a 50 mm steel rope is about 3e8 N.
pub const MAX_STIFFNESS: f64 = 1.0e10;

/// Largest cable weight per length (N/m). Assumed.
pub const MAX_WEIGHT_PER_LENGTH: f64 = 1.0e3;

/// Largest tension limit and load-cell accuracy (N). Assumed.
pub const MAX_TENSION: f64 = 1.0e7;

/// Largest encoder ratio (m per count). Assumed: one metre of cable per count.
pub const MAX_ENCODER_RATIO: f64 = 1.0;

/// Largest swivel-encoder resolution (rad per count). Assumed.
pub const MAX_SWIVEL_RESOLUTION: f64 = 1.0;

/// Largest length-sensor error (m): `laser.repeatability`, `laser.accuracy`,
/// `tracker.position_accuracy`. Assumed.
pub const MAX_LENGTH_ERROR: f64 = 1.0;

/// Largest angle-sensor error (rad): `ahrs.accuracy`, `tracker.rotation_accuracy`.
pub const MAX_ANGLE_ERROR: f64 = PI;

/// Largest laser output period (s). Assumed.
pub const MAX_PERIOD: f64 = 60.0;
