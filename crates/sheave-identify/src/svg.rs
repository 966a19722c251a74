//! SVG plots of the error samples, bin peaks and fitted envelopes of one channel, in
//! the manner of the tension-aware paper's Figs. 2-3. Axes in SI units.

use crate::identify::ChannelModels;
use std::fmt::Write;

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
    let mut out = String::new();
    let _ = write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = write!(
        out,
        r#"<rect width="{W}" height="{H}" fill="white"/><text x="{}" y="24" text-anchor="middle" font-size="14">{}: error vs tension</text>"#,
        W / 2.0,
        s.label
    );
    // Samples, thinned deterministically to at most 4000 points.
    let stride = (s.tau.len() / 4000).max(1);
    for k in (0..s.tau.len()).step_by(stride) {
        let _ = write!(
            out,
            r##"<circle cx="{:.1}" cy="{:.1}" r="1" fill="#4477cc" fill-opacity="0.35"/>"##,
            x(s.tau[k]),
            y(s.signed[k].abs())
        );
    }
    for (t, p) in bins.tau.iter().zip(&bins.peak) {
        let _ = write!(
            out,
            r##"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="#cc2222"/>"##,
            x(*t),
            y(*p)
        );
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
        let mut d = String::new();
        let lo = tmin.max(bins.tau[0] * 0.5).max(1e-3);
        for k in 0..=200 {
            let t = lo + (tmax - lo) * k as f64 / 200.0;
            let e = f(&fit.coefficients, t).max(m.floor);
            let _ = write!(
                d,
                "{}{:.1},{:.1}",
                if k == 0 { "M" } else { " L" },
                x(t),
                y(e)
            );
        }
        let dash = if i == 0 {
            ""
        } else {
            r#" stroke-dasharray="6,3""#
        };
        let _ = write!(
            out,
            r#"<path d="{d}" fill="none" stroke="{col}" stroke-width="1.5"{dash}/>"#
        );
        let _ = write!(
            out,
            r#"<text x="{}" y="{}" fill="{col}">{name} (R^2 {:.2})</text>"#,
            W - R - 150.0,
            T + 16.0 * (i as f64 + 2.0),
            fit.r2
        );
    }
    let _ = write!(
        out,
        r##"<text x="{}" y="{}" fill="#cc2222">peak per {} N bin</text>"##,
        W - R - 150.0,
        T + 16.0,
        bins.width
    );
    // Axes.
    let _ = write!(
        out,
        r#"<line x1="{L}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{L}" y1="{T}" x2="{L}" y2="{}" stroke="black"/>"#,
        H - B,
        W - R,
        H - B,
        H - B
    );
    for t in ticks(tmin, tmax) {
        let _ = write!(
            out,
            r#"<line x1="{0:.1}" y1="{1}" x2="{0:.1}" y2="{2}" stroke="black"/><text x="{0:.1}" y="{3}" text-anchor="middle">{4}</text>"#,
            x(t),
            H - B,
            H - B + 5.0,
            H - B + 18.0,
            t
        );
    }
    for e in ticks(0.0, emax) {
        let _ = write!(
            out,
            r#"<line x1="{0}" y1="{1:.1}" x2="{2}" y2="{1:.1}" stroke="black"/><text x="{3}" y="{4:.1}" text-anchor="end">{5:.2e}</text>"#,
            L - 5.0,
            y(e),
            L,
            L - 8.0,
            y(e) + 4.0,
            e
        );
    }
    let _ = write!(
        out,
        r#"<text x="{}" y="{}" text-anchor="middle">cable tension tau_{} (N)</text>"#,
        (L + W - R) / 2.0,
        H - 18.0,
        s.cable.unwrap_or(0)
    );
    let _ = write!(
        out,
        r#"<text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">|{} error| ({unit})</text>"#,
        (T + H - B) / 2.0,
        (T + H - B) / 2.0,
        s.label
    );
    out += "</svg>\n";
    Some(out)
}
