//! Residuals at the ground-truth pose for every logged channel, their noise floors,
//! and their whitened normal equations in the effect parameters
//! (`docs/diagnosis.md`, "Residuals", "Floors").

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use sheave_estimate::channel::Builtin;
use sheave_estimate::effect_model::{Block, DenseTheta, Prepared, RowEffects};
use sheave_estimate::{Dataset, EffectModel, EvalContext};
use sheave_model::{Error, Location, PoseVector, Robot, Signal, wrap_angle};

/// One logged channel the diagnosis checks.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedChannel {
    /// Column name (`l_1`, `sigma_2`, `laser_3`, `roll`, ...).
    pub name: String,
    /// Its built-in prediction.
    pub builtin: Builtin,
    /// The cable (1-based), for cable channels.
    pub cable: Option<usize>,
    /// Residuals are wrapped angles.
    pub angle: bool,
    /// The latency group index (`LATENCY_GROUPS` order).
    pub group: usize,
}

/// The channels of `robot` that `data` logs, and the sensors the robot has but the
/// log lacks (for the report).
pub fn logged_channels(robot: &Robot, data: &Dataset) -> (Vec<LoggedChannel>, Vec<String>) {
    let mut out = Vec::new();
    let mut missing = Vec::new();
    let mut push = |name: String, b: Builtin, cable, angle, group, out: &mut Vec<LoggedChannel>| {
        if data.column(&name).is_some() {
            out.push(LoggedChannel {
                name,
                builtin: b,
                cable,
                angle,
                group,
            });
        } else {
            missing.push(name);
        }
    };
    for c in robot.cables() {
        let i = c.index;
        if c.sensors.encoder.is_some() {
            push(
                Signal::Length(i).column(),
                Builtin::CableLength(i),
                Some(i),
                false,
                0,
                &mut out,
            );
        }
        if c.sensors.swivel_encoder.is_some() {
            push(
                Signal::Swivel(i).column(),
                Builtin::SwivelAngle(i),
                Some(i),
                true,
                1,
                &mut out,
            );
        }
        if let Some(l) = &c.sensors.laser {
            push(
                Signal::Laser(i).column(),
                Builtin::Laser(i, l.offset),
                Some(i),
                false,
                3,
                &mut out,
            );
        }
    }
    if robot.ahrs().is_some() {
        for (k, s) in Signal::AHRS.iter().enumerate() {
            push(s.column(), Builtin::Ahrs(k), None, true, 4, &mut out);
        }
    }
    (out, missing)
}

/// A dataset with the rows the diagnosis uses and its column bookkeeping.
#[derive(Clone, Debug)]
pub struct Source {
    /// The log.
    pub data: Dataset,
    /// Rows with a complete ground-truth pose, in order.
    pub rows: Vec<usize>,
    /// `gt_*` column indices.
    pub gt: [usize; 6],
    /// Measurement column per channel.
    pub columns: Vec<usize>,
    /// Time derivative of each channel's column and of each `gt_*` column, per row
    /// (central differences within a segment; for the latency columns).
    pub slopes: Vec<Vec<f64>>,
    /// The same for the six `gt_*` columns.
    pub gt_slopes: [Vec<f64>; 6],
}

fn column_slope(data: &Dataset, col: usize, angle: bool) -> Vec<f64> {
    sheave_estimate::effect_model::shift_column(data, col, 0.0, angle).1
}

impl Source {
    /// Wraps `data`; fails when it has no complete `gt_*` pose.
    pub fn new(data: Dataset, channels: &[LoggedChannel]) -> Result<Source, Error> {
        let Some(gt) = data.pose_columns(Signal::Truth) else {
            let have: Vec<String> = (0..6)
                .map(Signal::Truth)
                .filter(|&s| data.signal(s).is_some())
                .map(|s| s.column())
                .collect();
            return Err(Error::new(
                Location::table(data.source(), 0, None, None),
                format!(
                    "the log has no complete ground-truth pose (columns gt_x, gt_y, gt_z, gt_roll, gt_pitch, gt_yaw; present: {})",
                    if have.is_empty() {
                        "none".to_string()
                    } else {
                        have.join(", ")
                    }
                ),
                "the diagnosis compares every sensor with its prediction at the tracker's pose, so it needs the tracker columns (docs/datasets.md)",
            ));
        };
        let rows: Vec<usize> = (0..data.len())
            .filter(|&r| gt.iter().all(|&c| data.value(r, c).is_finite()))
            .collect();
        if rows.is_empty() {
            return Err(Error::new(
                Location::table(data.source(), 0, None, None),
                "no row has a complete gt_* pose",
                "log the tracker's pose on at least some rows",
            ));
        }
        let columns: Vec<usize> = channels
            .iter()
            .map(|c| data.column(&c.name).expect("logged channels exist"))
            .collect();
        let slopes = channels
            .iter()
            .zip(&columns)
            .map(|(c, &col)| column_slope(&data, col, c.angle))
            .collect();
        let gt_slopes = std::array::from_fn(|k| column_slope(&data, gt[k], k >= 3));
        Ok(Source {
            data,
            rows,
            gt,
            columns,
            slopes,
            gt_slopes,
        })
    }

    /// The ground-truth pose of `row` as the model sees it (tracker latency applied).
    pub fn truth(&self, prepared: &Prepared, row: usize) -> PoseVector {
        PoseVector::from_fn(|k, _| prepared.value(&self.data, row, self.gt[k]))
    }
}

/// Residuals `h(gt; theta) - z` of every channel at every used row (NaN where a cell
/// is empty or the geometry undefined), row-major over `source.rows`.
pub fn residuals(
    model: &EffectModel,
    src: &Source,
    channels: &[LoggedChannel],
) -> Result<Vec<f64>, Error> {
    let prepared = model.prepare(&src.data)?;
    let m = channels.len();
    let out: Vec<Vec<f64>> = src
        .rows
        .par_chunks(512)
        .map(|chunk| {
            let mut cache = vec![None; model.robot().cable_count()];
            let mut row = RowEffects::new(model.robot().cable_count());
            let mut v = Vec::with_capacity(chunk.len() * m);
            for &r in chunk {
                prepared.fill(r, &mut row);
                let x = src.truth(&prepared, r);
                let mut ctx = EvalContext::new(model.robot(), &x, &mut cache);
                for (c, &col) in channels.iter().zip(&src.columns) {
                    let z = prepared.value(&src.data, r, col);
                    let res = match model.predict_builtin(
                        c.builtin,
                        &mut ctx,
                        &row,
                        &mut sheave_estimate::effect_model::NoTheta,
                    ) {
                        Ok((h, _)) if z.is_finite() => {
                            if c.angle {
                                wrap_angle(h - z)
                            } else {
                                h - z
                            }
                        }
                        _ => f64::NAN,
                    };
                    v.push(res);
                }
            }
            v
        })
        .collect();
    Ok(out.concat())
}

/// Noise floor of each channel: the white part of its residual, from the spread of
/// successive differences within a segment, `1.4826 MAD(diff) / sqrt(2)` (robust to
/// outliers, blind to anything that varies slowly along the path: effects, but also
/// strongly correlated noise; `docs/diagnosis.md`, "Floors"). With fewer than 20
/// differences the robot file's sensor spec is used (the prior), else a floor of
/// 1e-9.
pub fn floors(
    src: &Source,
    channels: &[LoggedChannel],
    resid: &[f64],
    prior: &[Option<f64>],
) -> Vec<f64> {
    let m = channels.len();
    let seg_col = src.data.signal(Signal::Segment);
    (0..m)
        .map(|c| {
            let mut d = Vec::new();
            for w in 1..src.rows.len() {
                // Neighbouring used rows (a tracker slower than the sensors leaves
                // gaps between them; an effect still barely changes over one).
                let (r0, r1) = (src.rows[w - 1], src.rows[w]);
                if let Some(s) = seg_col
                    && src.data.value(r0, s) != src.data.value(r1, s)
                {
                    continue;
                }
                let (a, b) = (resid[(w - 1) * m + c], resid[w * m + c]);
                if a.is_finite() && b.is_finite() {
                    let x = b - a;
                    d.push(if channels[c].angle { wrap_angle(x) } else { x });
                }
            }
            if d.len() < 20 {
                return prior[c].unwrap_or(1e-9).max(1e-9);
            }
            let med = median(&mut d.clone());
            let mut dev: Vec<f64> = d.iter().map(|x| (x - med).abs()).collect();
            (1.4826 * median(&mut dev) / std::f64::consts::SQRT_2).max(1e-9)
        })
        .collect()
}

/// Median (sorts `v`); 0 for an empty slice.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Whitened normal equations over a subset `cols` of the parameter layout:
/// `G = J^T J`, `b = J^T r`, `s = r^T r` over `n` residuals, `r_i / floor_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Normal {
    /// `J^T J`.
    pub g: DMatrix<f64>,
    /// `J^T r`.
    pub b: DVector<f64>,
    /// `r^T r`.
    pub s: f64,
    /// Residuals counted.
    pub n: usize,
    /// Per channel `r^T r` and count.
    pub per_channel: Vec<(f64, usize)>,
}

impl Normal {
    fn zero(p: usize, m: usize) -> Normal {
        Normal {
            g: DMatrix::zeros(p, p),
            b: DVector::zeros(p),
            s: 0.0,
            n: 0,
            per_channel: vec![(0.0, 0); m],
        }
    }

    fn add(mut self, o: Normal) -> Normal {
        self.g += o.g;
        self.b += o.b;
        self.s += o.s;
        self.n += o.n;
        for (a, b) in self.per_channel.iter_mut().zip(o.per_channel) {
            a.0 += b.0;
            a.1 += b.1;
        }
        self
    }

    /// Whitened excess energy over the floor: `s - n` (>= 0 only with excess).
    pub fn excess_energy(&self) -> f64 {
        self.s - self.n as f64
    }
}

/// The whitened normal equations of `src` at the model's parameters, over the layout
/// entries `cols` (their position in `cols` is their index in `G`). Latency entries
/// take the data's slopes: a sensor group's residual moves by `-dz/dt`, the truth
/// group's by the pose row times `d gt/dt`.
pub fn normal(
    model: &EffectModel,
    src: &Source,
    channels: &[LoggedChannel],
    floors: &[f64],
    cols: &[usize],
) -> Result<Normal, Error> {
    let prepared = model.prepare(&src.data)?;
    let lay = *model.layout();
    let p = cols.len();
    let m = channels.len();
    let mut pos = vec![usize::MAX; lay.len()];
    for (k, &c) in cols.iter().enumerate() {
        pos[c] = k;
    }
    let lat = lay.range(Block::Latency).start;
    let total = src
        .rows
        .par_chunks(1024)
        .map(|chunk| {
            let mut acc = Normal::zero(p, m);
            let mut cache = vec![None; model.robot().cable_count()];
            let mut row = RowEffects::new(model.robot().cable_count());
            let mut dth = vec![0.0; lay.len()];
            let mut nz: Vec<(usize, f64)> = Vec::with_capacity(32);
            for &r in chunk {
                prepared.fill(r, &mut row);
                let x = src.truth(&prepared, r);
                let mut ctx = EvalContext::new(model.robot(), &x, &mut cache);
                for (ci, (c, &col)) in channels.iter().zip(&src.columns).enumerate() {
                    let z = prepared.value(&src.data, r, col);
                    if !z.is_finite() {
                        continue;
                    }
                    dth.iter_mut().for_each(|v| *v = 0.0);
                    let Ok((h, rowx)) =
                        model.predict_builtin(c.builtin, &mut ctx, &row, &mut DenseTheta(&mut dth))
                    else {
                        continue;
                    };
                    let res = if c.angle { wrap_angle(h - z) } else { h - z };
                    let w = 1.0 / floors[ci];
                    let rw = res * w;
                    dth[lat + c.group] -= src.slopes[ci][r];
                    let mut gdot = 0.0;
                    for k in 0..6 {
                        gdot += rowx[k] * src.gt_slopes[k][r];
                    }
                    dth[lat + 5] += gdot;
                    nz.clear();
                    for (k, &v) in dth.iter().enumerate() {
                        if v != 0.0 && pos[k] != usize::MAX {
                            nz.push((pos[k], v * w));
                        }
                    }
                    for &(a, va) in &nz {
                        acc.b[a] += va * rw;
                        for &(b, vb) in &nz {
                            acc.g[(a, b)] += va * vb;
                        }
                    }
                    acc.s += rw * rw;
                    acc.n += 1;
                    acc.per_channel[ci].0 += rw * rw;
                    acc.per_channel[ci].1 += 1;
                }
            }
            acc
        })
        .reduce(|| Normal::zero(p, m), Normal::add);
    Ok(total)
}
