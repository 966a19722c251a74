//! The SVG figures of the diagnosis report (`docs/diagnosis.md`, "Report"): the gap
//! map, the residuals before/after against their driver, and the shrink bars, written
//! through `sheave-plot`.

use super::{bin_ratio, floor_of, num, unit};
use crate::result::{Diagnosis, DriverMap, ResidualSeries};
use sheave_plot::{Prec, SVG_NS, Svg, finite};
use std::fmt::Write as _;

const W: f64 = 640.0;
const H: f64 = 420.0;
const BEFORE: &str = "#d95f02";
const AFTER: &str = "#1b9e77";
const EMPTY: &str = "#dddddd";
/// Line styles as attribute name/value pairs.
type Style = &'static [(&'static str, &'static str)];
const INK: Style = &[("stroke", "black")];
const GRID: Style = &[("stroke", "#e4e4e4")];
const DASH: Style = &[("stroke", "gray"), ("stroke-dasharray", "4,3")];
/// Coordinates with one decimal, sizes of the root in the shortest form.
const P: Prec = Prec::Fixed(1);
const S: Prec = Prec::Shortest;
/// Viridis at five stops: a perceptually uniform sequential scale.
const SCALE: [[f64; 3]; 5] = [
    [68.0, 1.0, 84.0],
    [59.0, 82.0, 139.0],
    [33.0, 145.0, 140.0],
    [94.0, 201.0, 98.0],
    [253.0, 231.0, 37.0],
];

// ---------------------------------------------------------------- SVG helpers

/// An SVG 1.1 document of `w` x `h` px (rounded up) with a white background and
/// `title` on top.
fn document(w: f64, h: f64, title: &str) -> Svg {
    let (w, h) = (w.ceil(), h.ceil());
    let mut svg = Svg::new();
    svg.xml_declaration();
    let view_box = format!("0 0 {} {}", sheave_plot::num(w, S), sheave_plot::num(h, S));
    svg.el("svg")
        .attr("xmlns", SVG_NS)
        .attr("version", "1.1")
        .num("width", w, S)
        .num("height", h, S)
        .attr("viewBox", &view_box)
        .attr("font-family", "sans-serif")
        .attr("font-size", "12")
        .open();
    svg.rect(0.0, 0.0, w, h, P).attr("fill", "white").end();
    svg.text_at(w / 2.0, 24.0, "middle", P)
        .attr("font-size", "14")
        .text(title);
    svg
}

/// Text `s` at `(x, y)` rotated by `rot` degrees about it.
fn text(svg: &mut Svg, x: f64, y: f64, anchor: &str, rot: i32, s: &str) {
    let e = svg.text_at(x, y, anchor, P);
    let e = match rot {
        0 => e,
        _ => e.rotate(f64::from(rot), [x, y], P),
    };
    e.text(s);
}

fn rect(svg: &mut Svg, x: f64, y: f64, w: f64, h: f64, fill: &str) {
    svg.rect(x, y, w, h, P).attr("fill", fill).end();
}

fn line(svg: &mut Svg, x1: f64, y1: f64, x2: f64, y2: f64, style: Style) {
    let mut e = svg.path(&[[x1, y1], [x2, y2]], P).attr("fill", "none");
    for (name, value) in style {
        e = e.attr(name, value);
    }
    e.end();
}

fn circle(svg: &mut Svg, x: f64, y: f64, fill: &str) {
    svg.circle([x, y], 2.0, P)
        .attr("fill", fill)
        .attr("fill-opacity", "0.6")
        .end();
}

/// Round tick values covering `[lo, hi]`.
pub(super) fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return Vec::new();
    }
    let mag = 10f64.powf((span / 5.0).log10().floor());
    let steps = [1.0, 2.0, 5.0].map(|m| m * mag);
    let step = steps.into_iter().find(|s| span / s <= 6.0);
    let step = step.unwrap_or(10.0 * mag);
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    (k0..=k1).map(|k| k as f64 * step).collect()
}

/// The finite range of `v` padded by 5 %, widened when flat, `[0, 1]` when empty.
fn range(v: impl Iterator<Item = f64>) -> [f64; 2] {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        (lo, hi) = (lo.min(x), hi.max(x));
    }
    if lo > hi {
        return [0.0, 1.0];
    }
    let flat = 0.5 * lo.abs().max(1e-12);
    let pad = if hi > lo { 0.05 * (hi - lo) } else { flat };
    [lo - pad, hi + pad]
}

/// Colour of `t` in `[0, 1]` on the sequential scale.
pub(super) fn colour(t: f64) -> String {
    let t = finite(t).clamp(0.0, 1.0) * (SCALE.len() - 1) as f64;
    let i = (t.floor() as usize).min(SCALE.len() - 2);
    let (a, b, f) = (SCALE[i], SCALE[i + 1], t - i as f64);
    let c = [0, 1, 2].map(|k| (a[k] + f * (b[k] - a[k])).round());
    format!("rgb({},{},{})", c[0], c[1], c[2])
}

/// A plot area: data ranges `x`, `y` mapped onto the pixel box `[l, r] x [t, b]`.
struct Frame {
    x: [f64; 2],
    y: [f64; 2],
    l: f64,
    r: f64,
    t: f64,
    b: f64,
}

impl Frame {
    /// A frame with the standard left and top margins.
    fn new(x: [f64; 2], y: [f64; 2], r: f64, b: f64) -> Frame {
        let (l, t) = (84.0, 50.0);
        Frame { x, y, l, r, t, b }
    }
    fn px(&self, v: f64) -> f64 {
        self.l + (v - self.x[0]) / (self.x[1] - self.x[0]) * (self.r - self.l)
    }
    fn py(&self, v: f64) -> f64 {
        self.b - (v - self.y[0]) / (self.y[1] - self.y[0]) * (self.b - self.t)
    }
    /// Axis lines, y ticks with grid lines, x ticks and title if `xlabel`, y title.
    fn axes(&self, svg: &mut Svg, xlabel: Option<&str>, ylabel: &str) {
        let (l, r, t, b) = (self.l, self.r, self.t, self.b);
        for v in ticks(self.y[0], self.y[1]) {
            let y = self.py(v);
            line(svg, l, y, r, y, GRID);
            line(svg, l - 5.0, y, l, y, INK);
            text(svg, l - 8.0, y + 4.0, "end", 0, &num(v));
        }
        if let Some(label) = xlabel {
            for v in ticks(self.x[0], self.x[1]) {
                let x = self.px(v);
                line(svg, x, b, x, b + 5.0, INK);
                text(svg, x, b + 18.0, "middle", 0, &num(v));
            }
            text(svg, (l + r) / 2.0, b + 40.0, "middle", 0, label);
        }
        line(svg, l, t, l, b, INK);
        line(svg, l, b, r, b, INK);
        text(svg, 16.0, (t + b) / 2.0, "middle", -90, ylabel);
    }
}

/// The before/after legend in one row above the frame, ending at its right edge.
fn legend(svg: &mut Svg, f: &Frame) {
    let labels = ["before (nominal model)", "after (found effects)"];
    for (i, (col, label)) in [BEFORE, AFTER].into_iter().zip(labels).enumerate() {
        let x = f.r - 330.0 + 170.0 * i as f64;
        rect(svg, x, f.t - 18.0, 10.0, 10.0, col);
        text(svg, x + 15.0, f.t - 9.0, "start", 0, label);
    }
}

// ---------------------------------------------------------------- figures

/// Heatmap of excess / floor: rows = channels, one block of columns per driver map.
pub(super) fn gap_map_svg(d: &Diagnosis) -> String {
    let maps = &d.gap.maps;
    let mut chans: Vec<&String> = d.gap.channels.keys().collect();
    chans.extend(maps.iter().flat_map(|m| m.excess.keys()));
    chans.sort();
    chans.dedup();
    // grid[map][channel][bin]
    let ratios = |m: &DriverMap, c: &str| -> Vec<Option<f64>> {
        (0..m.bins.len()).map(|b| bin_ratio(d, m, c, b)).collect()
    };
    let rows = |m: &DriverMap| -> Vec<_> { chans.iter().map(|c| ratios(m, c)).collect() };
    let grid: Vec<Vec<_>> = maps.iter().map(rows).collect();
    let all = grid.iter().flatten().flatten().flatten();
    let vmax = all.fold(1.0, |a: f64, v| a.max(*v));
    let ncols = maps.iter().map(|m| m.bins.len()).sum::<usize>() as f64;
    let nrows = chans.len().max(1) as f64;
    let cw = (440.0 / ncols.max(1.0)).clamp(14.0, 48.0);
    let rh = (300.0 / nrows).clamp(14.0, 36.0);
    let chars = |s: &String| s.chars().count() as f64;
    let left = 16.0 + 7.0 * chans.iter().map(|c| chars(c)).fold(4.0, f64::max);
    let longest = maps.iter().flat_map(|m| &m.bins).map(chars);
    let longest = longest.fold(0.0, f64::max) * 6.5;
    let (anchor, rot, label_h) = match longest > cw {
        true => ("end", -60, longest * 0.87 + 14.0),
        false => ("middle", 0, 20.0),
    };
    let (top, gap, grid_h) = (64.0, 12.0, nrows * rh);
    let grid_w = ncols * cw + gap * maps.len().saturating_sub(1) as f64;
    let bar_x = left + grid_w + 28.0;
    let bar_h = grid_h.max(120.0);
    let w = (bar_x + 90.0).max(W);
    let h = (top + grid_h.max(bar_h) + label_h + 50.0).max(300.0);
    let mut doc = document(w, h, "Gap map: excess over the noise floor by driver bin");
    let svg = &mut doc;
    for (i, c) in chans.iter().enumerate() {
        let y = top + (i as f64 + 0.5) * rh + 4.0;
        text(svg, left - 6.0, y, "end", 0, c);
    }
    let mut x = left;
    for (m, rows) in maps.iter().zip(&grid) {
        let block = m.bins.len() as f64 * cw;
        text(svg, x + block / 2.0, top - 10.0, "middle", 0, &m.driver);
        for (b, label) in m.bins.iter().enumerate() {
            let cx = x + b as f64 * cw;
            for (i, row) in rows.iter().enumerate() {
                let fill = row[b].map_or(EMPTY.to_string(), |v| colour(v / vmax));
                rect(svg, cx, top + i as f64 * rh, cw - 1.0, rh - 1.0, &fill);
            }
            text(svg, cx + cw / 2.0, top + grid_h + 14.0, anchor, rot, label);
        }
        x += block + gap;
    }
    let note = match maps.is_empty() {
        true => "no driver maps",
        false => "driver bin (grey: no samples)",
    };
    let y = top + grid_h + label_h + 30.0;
    text(svg, left + grid_w / 2.0, y, "middle", 0, note);
    // Colour bar: 40 bands from 0 (bottom) to vmax (top).
    let n = 40;
    for k in 0..n {
        let (t, dh) = (k as f64 / n as f64, bar_h / n as f64);
        let fill = colour(t + 0.5 / n as f64);
        rect(
            svg,
            bar_x,
            top + bar_h * (1.0 - t) - dh,
            14.0,
            dh + 0.5,
            &fill,
        );
    }
    for v in ticks(0.0, vmax) {
        let y = top + bar_h * (1.0 - v / vmax);
        line(svg, bar_x + 14.0, y, bar_x + 18.0, y, INK);
        text(svg, bar_x + 21.0, y + 4.0, "start", 0, &num(v));
    }
    let label = "excess in the bin / channel floor";
    text(svg, bar_x + 70.0, top + bar_h / 2.0, "middle", -90, label);
    doc.finish()
}

/// Scatter of one channel's residual before and after against its driver.
pub(super) fn residual_svg(s: &ResidualSeries) -> String {
    let finite = |r: &[f64]| -> Vec<(f64, f64)> {
        let pairs = s.x.iter().copied().zip(r.iter().copied());
        let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        pairs.filter(ok).collect()
    };
    let (before, after) = (finite(&s.before), finite(&s.after));
    let all = || before.iter().chain(&after);
    let y = range(all().map(|p| p.1).chain([0.0]));
    let f = Frame::new(range(all().map(|p| p.0)), y, W - 20.0, H - 60.0);
    let (ch, drv) = (&s.channel, &s.driver);
    let title = format!("{ch}: residual before and after the fit vs {drv}");
    let mut doc = document(W, H, &title);
    let svg = &mut doc;
    let ylabel = format!("residual of {} ({})", s.channel, unit(&s.channel));
    f.axes(svg, Some(&s.driver), &ylabel);
    line(svg, f.l, f.py(0.0), f.r, f.py(0.0), DASH);
    for (pts, col) in [(&before, BEFORE), (&after, AFTER)] {
        for (x, y) in pts.iter().step_by((pts.len() / 3000).max(1)) {
            circle(svg, f.px(*x), f.py(*y), col);
        }
    }
    legend(svg, &f);
    doc.finish()
}

/// Grouped bars of held-out excess before/after per channel and overall, each
/// normalised by its noise floor so that m and rad share one axis.
pub(super) fn shrink_svg(d: &Diagnosis) -> String {
    let sh = &d.shrink;
    let (mut groups, mut skipped) = (Vec::new(), Vec::new());
    for (c, [b, a]) in &sh.per_channel {
        match floor_of(d, c) {
            Some(f) => groups.push((c.as_str(), [b / f, a / f])),
            None => skipped.push(c.as_str()),
        }
    }
    let n_ch = groups.len() as f64;
    let overall = [sh.residual_excess_before, sh.residual_excess_after];
    groups.push(("overall", overall));
    let n = groups.len() as f64;
    let w = W.max(104.0 + 30.0 * n);
    let gw = (w - 104.0) / n;
    let longest = groups.iter().map(|g| g.0.chars().count() as f64);
    let longest = longest.fold(0.0, f64::max) * 6.5;
    let (anchor, rot, b) = match longest > gw {
        true => ("end", -60, (H - 40.0 - longest * 0.87).max(H / 2.0)),
        false => ("middle", 0, H - 56.0),
    };
    let ymax = range(groups.iter().flat_map(|g| g.1).chain([0.0]))[1];
    let f = Frame::new([0.0, 1.0], [0.0, ymax], w - 20.0, b);
    let mut doc = document(w, H, "Shrink: held-out excess before and after the fit");
    let svg = &mut doc;
    f.axes(svg, None, "held-out excess / noise floor");
    let bw = (gw * 0.35).min(40.0);
    for (i, (name, vals)) in groups.iter().enumerate() {
        let cx = f.l + (i as f64 + 0.5) * gw;
        for (k, (v, col)) in vals.iter().zip([BEFORE, AFTER]).enumerate() {
            let y = f.py(finite(*v).max(0.0));
            rect(svg, cx + (k as f64 - 1.0) * bw, y, bw - 1.0, f.b - y, col);
        }
        text(svg, cx, f.b + 16.0, anchor, rot, name);
    }
    let sep = f.l + n_ch * gw;
    line(svg, sep, f.t, sep, f.b, DASH);
    let mut note = "overall: whitened residual excess".to_string();
    if !skipped.is_empty() {
        let _ = write!(note, "; not shown (no floor): {}", skipped.join(", "));
    }
    text(svg, (f.l + f.r) / 2.0, H - 12.0, "middle", 0, &note);
    legend(svg, &f);
    doc.finish()
}
