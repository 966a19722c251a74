//! The serpentine `[raster]` of a scan and its balanced yaw (for under-actuated
//! robots): the waypoints a raster generates.

use super::{MAX_BALANCE_POINTS, MAX_WAYPOINTS};
use crate::error::StaticsError;
use crate::statics::{Machine, inverse_geometrico_static};
use serde::{Deserialize, Serialize};
use sheave_model::{PoseVector, Robot};

/// A serpentine raster: lines along x at `lines` evenly spaced y values, for each
/// height in `z` and each yaw in `yaw`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Raster {
    /// `[min, max]` of x (m).
    pub x: [f64; 2],
    /// `[min, max]` of y (m).
    pub y: [f64; 2],
    /// Heights (m).
    pub z: Vec<f64>,
    /// Yaw angles (rad).
    #[serde(default = "zero_yaw")]
    pub yaw: Vec<f64>,
    /// Number of lines per layer (>= 2).
    pub lines: usize,
    /// Under-actuated robots: replace `yaw` by the yaw that maximises the smallest
    /// nominal tension (the stiff diagonal mode leaves a window of about +-0.01 rad on
    /// IRMA4U), computed every `balance_step` metres along each line.
    #[serde(default)]
    pub balance_yaw: bool,
    /// Spacing of the balanced-yaw waypoints (m), default 0.05.
    #[serde(default = "default_balance_step")]
    pub balance_step: f64,
    /// With `balance_yaw`: waypoints whose best smallest tension is below this (N)
    /// are dropped, clipping each line to the static workspace (default 15 N).
    #[serde(default = "default_min_tension")]
    pub min_tension: f64,
}

fn default_min_tension() -> f64 {
    15.0
}

fn default_balance_step() -> f64 {
    0.05
}

/// The yaw in `[-0.2, 0.2]` rad maximising the smallest tension of the nominal,
/// inextensible model of an under-actuated robot at (x, y, z) (golden-section search;
/// the tension function is unimodal over the window), and that tension (N).
pub fn balanced_yaw(robot: &Robot, x: f64, y: f64, z: f64) -> (f64, f64) {
    let m = Machine::rigid(robot);
    let f = |yaw: f64| -> f64 {
        match inverse_geometrico_static(
            &m,
            &PoseVector::new(x, y, z, 0.0, 0.0, yaw),
            robot.actuated(),
        ) {
            Ok(sol) => sol.tensions.iter().copied().fold(f64::INFINITY, f64::min),
            Err(StaticsError::OutsideWorkspace { tension, .. }) => tension,
            Err(_) => -1e6 - 1e6 * yaw.abs(),
        }
    };
    // Coarse scan, then golden section around the best coarse point.
    let mut best = (0.0, f(0.0));
    for k in -40..=40 {
        let yaw = 0.005 * k as f64;
        let v = f(yaw);
        if v > best.1 {
            best = (yaw, v);
        }
    }
    let (mut a, mut b) = (best.0 - 0.005, best.0 + 0.005);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..30 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let yaw = 0.5 * (a + b);
    (yaw, f(yaw))
}

fn zero_yaw() -> Vec<f64> {
    vec![0.0]
}

pub(super) fn raster_points(r: &Raster, robot: &Robot) -> Result<Vec<PoseVector>, String> {
    if r.lines < 2 || r.z.is_empty() || r.yaw.is_empty() {
        return Err("`lines` must be >= 2 and `z`, `yaw` non-empty".into());
    }
    let vals: Vec<f64> =
        r.x.iter()
            .chain(&r.y)
            .chain(&r.z)
            .chain(&r.yaw)
            .copied()
            .collect();
    if vals.iter().any(|v| !v.is_finite()) {
        return Err("raster bounds must be finite".into());
    }
    // A raster beyond the robot's plausible region is a wrong number or unit, and its
    // statics (the balanced yaw) would only fail slowly, point by point.
    let [lo, hi] = robot.plausible_region();
    let ranges: [(&str, &[f64]); 3] = [("x", &r.x), ("y", &r.y), ("z", &r.z)];
    for (k, (name, range)) in ranges.into_iter().enumerate() {
        if let Some(v) = range.iter().find(|v| **v < lo[k] || **v > hi[k]) {
            return Err(format!(
                "raster `{name}` = {v} m lies outside the robot's plausible region ({name} within {:.3} .. {:.3} m: the frame anchors' box grown by its size); give coordinates of the robot's workspace in metres",
                lo[k], hi[k]
            ));
        }
    }
    // Bound the work and memory before expanding (the counts in f64: `lines` may be
    // near usize::MAX).
    let lines = r.lines as f64 * r.z.len() as f64 * r.yaw.len() as f64;
    if r.balance_yaw {
        if !(r.balance_step > 0.0 && r.balance_step.is_finite() && r.min_tension.is_finite()) {
            return Err(
                "`balance_step` must be a positive length (m) and `min_tension` a finite tension (N)"
                    .into(),
            );
        }
        let per_line = ((r.x[1] - r.x[0]).abs() / r.balance_step).ceil().max(1.0) + 1.0;
        let points = lines * per_line;
        if points > MAX_BALANCE_POINTS as f64 {
            return Err(format!(
                "the raster asks for {points:.3e} balanced-yaw points ({lines} lines of {per_line} points, each point a golden-section search of about 110 statics solves), more than the limit of {MAX_BALANCE_POINTS}; lengthen `balance_step` to at least {:.3e} m or use fewer `lines`",
                (r.x[1] - r.x[0]).abs() / (MAX_BALANCE_POINTS as f64 / lines - 1.0).max(1.0)
            ));
        }
    } else if 2.0 * lines > MAX_WAYPOINTS as f64 {
        return Err(format!(
            "the raster has {lines:.3e} lines ({:.3e} waypoints), more than the limit of {MAX_WAYPOINTS} waypoints; use fewer `lines`, heights or yaws",
            2.0 * lines
        ));
    }
    let mut pts = Vec::new();
    let mut forward = true;
    for &yaw in &r.yaw {
        for (layer, &z) in r.z.iter().enumerate() {
            for k in 0..r.lines {
                let f = k as f64 / (r.lines - 1) as f64;
                // Alternate layers run the lines in opposite y order: a continuous path.
                let f = if layer % 2 == 1 { 1.0 - f } else { f };
                let yv = r.y[0] + f * (r.y[1] - r.y[0]);
                let (a, b) = if forward {
                    (r.x[0], r.x[1])
                } else {
                    (r.x[1], r.x[0])
                };
                if r.balance_yaw {
                    let nseg = ((b - a).abs() / r.balance_step).ceil().max(1.0) as usize;
                    for s in 0..=nseg {
                        let xv = a + (b - a) * s as f64 / nseg as f64;
                        let (by, tmin) = balanced_yaw(robot, xv, yv, z);
                        if tmin >= r.min_tension {
                            pts.push(PoseVector::new(xv, yv, z, 0.0, 0.0, by));
                        }
                    }
                } else {
                    pts.push(PoseVector::new(a, yv, z, 0.0, 0.0, yaw));
                    pts.push(PoseVector::new(b, yv, z, 0.0, 0.0, yaw));
                }
                forward = !forward;
            }
        }
    }
    Ok(pts)
}
