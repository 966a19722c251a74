//! SVG plots of the error samples, bin peaks and fitted envelopes of one channel, in
//! the manner of the tension-aware paper's Figs. 2-3. Axes in SI units.

use crate::identify::ChannelModels;
use sheave_plot::Prec::{self, Fixed};
use sheave_plot::Svg;

/// Numbers printed in the shortest form.
const S: Prec = Prec::Shortest;

const W: f64 = 640.0;
const H: f64 = 420.0;
const L: f64 = 80.0;
const R: f64 = 20.0;
const T: f64 = 40.0;
const B: f64 = 60.0;

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut v = Vec::new();
    let mut t = (lo / step).ceil() * step;
    while t <= hi + 1e-12 * span {
        v.push(t);
        t += step;
    }
    v
}

/// A fitted curve: name, colour, fit, and its envelope as a function of tension.
type Curve<'a> = (
    &'a str,
    &'a str,
    Option<&'a crate::fit::Fit>,
    fn(&[f64], f64) -> f64,
);

/// The plot of one cable channel; `None` for channels without tension.
pub fn plot(m: &ChannelModels) -> Option<String> {
    let bins = m.bins.as_ref()?;
    let s = &m.samples;
    let tmin = s
        .tau
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
        .min(0.0_f64.max(bins.tau[0] - 1.0));
    let tmax = s.tau.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let emax = s
        .signed
        .iter()
        .map(|e| e.abs())
        .fold(0.0, f64::max)
        .max(1e-12)
        * 1.1;
    let x = |t: f64| L + (t - tmin) / (tmax - tmin).max(1e-12) * (W - L - R);
    let y = |e: f64| H - B - e.clamp(0.0, emax) / emax * (H - T - B);
    let unit = s.quantity.unit();
    let mut svg = Svg::compact();
    svg.root(W, H, true)
        .attr("font-family", "sans-serif")
        .attr("font-size", "12")
        .open();
    svg.el("rect")
        .num("width", W, S)
        .num("height", H, S)
        .attr("fill", "white")
        .end();
    svg.text_at(W / 2.0, 24.0, "middle", S)
        .attr("font-size", "14")
        .text(&format!("{}: error vs tension", s.label));
    // Samples, thinned deterministically to at most 4000 points.
    let stride = (s.tau.len() / 4000).max(1);
    for k in (0..s.tau.len()).step_by(stride) {
        svg.circle([x(s.tau[k]), y(s.signed[k].abs())], 1.0, Fixed(1))
            .attr("fill", "#4477cc")
            .attr("fill-opacity", "0.35")
            .end();
    }
    for (t, p) in bins.tau.iter().zip(&bins.peak) {
        svg.circle([x(*t), y(*p)], 2.5, Fixed(1))
            .attr("fill", "#cc2222")
            .end();
    }
    let curves: [Curve<'_>; 3] = [
        ("linear", "#000000", m.linear.as_ref(), |c, t| {
            c[0] + c[1] * t
        }),
        ("inverse", "#228822", m.inverse.as_ref(), |c, t| {
            c[0] / t + c[1]
        }),
        ("polynomial", "#aa6600", m.polynomial.as_ref(), |c, t| {
            c.iter().rev().fold(0.0, |a, k| a * t + k)
        }),
    ];
    for (i, (name, col, fit, f)) in curves.iter().enumerate() {
        let Some(fit) = fit else { continue };
        let lo = tmin.max(bins.tau[0] * 0.5).max(1e-3);
        let pts: Vec<[f64; 2]> = (0..=200)
            .map(|k| {
                let t = lo + (tmax - lo) * k as f64 / 200.0;
                let e = f(&fit.coefficients, t).max(m.floor);
                [x(t), y(e)]
            })
            .collect();
        let e = svg
            .path(&pts, Fixed(1))
            .attr("fill", "none")
            .attr("stroke", col)
            .attr("stroke-width", "1.5");
        if i == 0 {
            e.end();
        } else {
            e.attr("stroke-dasharray", "6,3").end();
        }
        svg.el("text")
            .num("x", W - R - 150.0, S)
            .num("y", T + 16.0 * (i as f64 + 2.0), S)
            .attr("fill", col)
            .text(&format!("{name} (R^2 {:.2})", fit.r2));
    }
    svg.el("text")
        .num("x", W - R - 150.0, S)
        .num("y", T + 16.0, S)
        .attr("fill", "#cc2222")
        .text(&format!("peak per {} N bin", bins.width));
    // Axes.
    svg.line([L, H - B], [W - R, H - B], S)
        .attr("stroke", "black")
        .end();
    svg.line([L, T], [L, H - B], S)
        .attr("stroke", "black")
        .end();
    for t in ticks(tmin, tmax) {
        svg.el("line")
            .num("x1", x(t), Fixed(1))
            .num("y1", H - B, S)
            .num("x2", x(t), Fixed(1))
            .num("y2", H - B + 5.0, S)
            .attr("stroke", "black")
            .end();
        svg.el("text")
            .num("x", x(t), Fixed(1))
            .num("y", H - B + 18.0, S)
            .attr("text-anchor", "middle")
            .text(&format!("{t}"));
    }
    for e in ticks(0.0, emax) {
        svg.el("line")
            .num("x1", L - 5.0, S)
            .num("y1", y(e), Fixed(1))
            .num("x2", L, S)
            .num("y2", y(e), Fixed(1))
            .attr("stroke", "black")
            .end();
        svg.el("text")
            .num("x", L - 8.0, S)
            .num("y", y(e) + 4.0, Fixed(1))
            .attr("text-anchor", "end")
            .text(&format!("{e:.2e}"));
    }
    svg.text_at((L + W - R) / 2.0, H - 18.0, "middle", S)
        .text(&format!("cable tension tau_{} (N)", s.cable.unwrap_or(0)));
    let mid = (T + H - B) / 2.0;
    svg.text_at(18.0, mid, "middle", S)
        .rotate(-90.0, [18.0, mid], S)
        .text(&format!("|{} error| ({unit})", s.label));
    Some(svg.finish())
}
