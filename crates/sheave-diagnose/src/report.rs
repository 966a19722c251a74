//! The diagnosis report (`docs/diagnosis.md`, "Report"): a Markdown summary and SVG
//! figures (gap map, residuals before/after, shrink), written into one directory and
//! readable without sheave.

use crate::result::{Diagnosis, DriverMap, EffectRef, FoundEffect, ResidualSeries};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const W: f64 = 640.0;
const H: f64 = 420.0;
const BEFORE: &str = "#d95f02";
const AFTER: &str = "#1b9e77";
const EMPTY: &str = "#dddddd";
const INK: &str = r#"stroke="black""#;
const GRID: &str = r##"stroke="#e4e4e4""##;
const DASH: &str = r#"stroke="gray" stroke-dasharray="4,3""#;
/// Viridis at five stops: a perceptually uniform sequential scale.
const SCALE: [[f64; 3]; 5] = [
    [68.0, 1.0, 84.0],
    [59.0, 82.0, 139.0],
    [33.0, 145.0, 140.0],
    [94.0, 201.0, 98.0],
    [253.0, 231.0, 37.0],
];

/// Writes the report of `d` into `dir` (created if missing): `gap_map.svg`,
/// `residuals_<channel>.svg` per plotted series (`_2`, ... for repeats), `shrink.svg` and `report.md`, which
/// embeds them. Returns the paths written, in that order. Every file goes through a
/// temporary file in `dir` renamed into place, so a failed write leaves no truncated
/// file; the error is one line naming the path.
pub fn write_report(d: &Diagnosis, dir: &Path, title: &str) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, &e))?;
    let mut written = Vec::new();
    for (name, text) in report_files(d, title) {
        let path = dir.join(name);
        write_atomic(&path, &text)?;
        written.push(path);
    }
    Ok(written)
}

/// The files of the report of `d` as (file name, contents), in the order
/// [`write_report`] writes them: for a caller that writes them itself.
pub fn report_files(d: &Diagnosis, title: &str) -> Vec<(String, String)> {
    let mut files = vec![("gap_map.svg".to_string(), gap_map_svg(d))];
    let safe = |c: char| if c.is_ascii_alphanumeric() { c } else { '_' };
    for s in &d.series {
        let stem: String = s.channel.chars().map(safe).collect();
        let mut name = format!("residuals_{stem}.svg");
        for k in 2.. {
            if !files.iter().any(|f| f.0 == name) {
                break;
            }
            name = format!("residuals_{stem}_{k}.svg"); // a second series of one channel
        }
        files.push((name, residual_svg(s)));
    }
    files.push(("shrink.svg".to_string(), shrink_svg(d)));
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    let md = markdown(d, title, &names);
    files.push(("report.md".to_string(), md));
    files
}

fn io_error(path: &Path, e: &std::io::Error) -> String {
    let p = path.display();
    format!("{p}: cannot write the report: {e}; fix: check the directory is writable")
}

fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let write = |mut f: std::fs::File| f.write_all(text.as_bytes()).and_then(|()| f.sync_all());
    let res = std::fs::File::create(&tmp).and_then(write);
    res.and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, &e)
    })
}

// ---------------------------------------------------------------- numbers and text

/// Residual unit of a channel: lengths (`l_*`, `laser_*`) in m, the rest in rad.
fn unit(channel: &str) -> &'static str {
    let length = channel.starts_with("l_") || channel.starts_with("laser_");
    if length { "m" } else { "rad" }
}

/// Four significant digits, plain where readable, else e-notation; `n/a` if not finite.
fn num(v: f64) -> String {
    fn trim(s: &str) -> &str {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if s.contains('.') { t } else { s }
    }
    let a = v.abs();
    if !v.is_finite() {
        "n/a".into()
    } else if a == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let dec = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{v:.dec$}")).to_string()
    } else {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m))
    }
}

fn pct(v: f64) -> String {
    let p = format!("{:.0} %", 100.0 * v);
    if v.is_finite() { p } else { num(v) }
}

/// XML text escaping.
fn esc(s: &str) -> String {
    let s = s.replace('&', "&amp;").replace('<', "&lt;");
    s.replace('>', "&gt;").replace('"', "&quot;")
}

/// A Markdown table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A JSON parameter value with numbers in `num` format.
fn value(v: &Value) -> String {
    match v {
        Value::Number(n) => num(n.as_f64().unwrap_or(f64::NAN)),
        Value::Array(a) => format!("[{}]", a.iter().map(value).collect::<Vec<_>>().join(", ")),
        Value::String(s) => s.clone(),
        _ => v.to_string(),
    }
}

/// A value with its one-sigma uncertainty, element-wise for arrays of equal length.
fn with_unc(v: &Value, u: Option<&Value>) -> String {
    match (v, u) {
        (Value::Array(a), Some(Value::Array(b))) if a.len() == b.len() => {
            let items: Vec<_> = a.iter().zip(b).map(|(x, y)| with_unc(x, Some(y))).collect();
            format!("[{}]", items.join(", "))
        }
        (_, Some(u)) => format!("{} ± {}", value(v), value(u)),
        (_, None) => value(v),
    }
}

/// `name = value` pairs of a parameter map.
fn pairs(m: &BTreeMap<String, Value>) -> String {
    let items = m.iter().map(|(k, v)| format!("{k} = {}", value(v)));
    items.collect::<Vec<_>>().join("; ")
}

fn effect_name(kind: &str, cables: &[usize]) -> String {
    let c: Vec<_> = cables.iter().map(|c| c.to_string()).collect();
    match c.len() {
        0 => format!("`{kind}` (global)"),
        1 => format!("`{kind}` (cable {})", c[0]),
        _ => format!("`{kind}` (cables {})", c.join(", ")),
    }
}

fn ambiguous(e: &FoundEffect) -> String {
    let name = |a: &EffectRef| effect_name(&a.kind, &a.cables);
    let names: Vec<_> = e.ambiguous_with.iter().map(name).collect();
    names.join(", ")
}

/// The channel's noise floor, if positive and finite.
fn floor_of(d: &Diagnosis, ch: &str) -> Option<f64> {
    let gap = d.gap.channels.get(ch).map(|g| g.floor);
    gap.or(d.floor.get(ch).copied())
        .filter(|f| f.is_finite() && *f > 0.0)
}

/// Excess in bin `b` of map `m` over the channel's floor; `None` for an empty bin.
fn bin_ratio(d: &Diagnosis, m: &DriverMap, ch: &str, b: usize) -> Option<f64> {
    if m.counts.get(b) == Some(&0) {
        return None;
    }
    let v = *m.excess.get(ch)?.get(b)? / floor_of(d, ch)?;
    v.is_finite().then_some(v.max(0.0))
}

// ---------------------------------------------------------------- markdown

fn markdown(d: &Diagnosis, title: &str, figures: &[&str]) -> String {
    let mut s = format!("# {title}\n\n**Verdict: {}**\n\n", d.verdict.name());
    let _ = writeln!(s, "- **Where:** {}", summary_where(d));
    let _ = writeln!(s, "- **What:** {}", summary_what(d));
    let _ = writeln!(s, "- **How much:** {}\n", summary_how_much(d));
    s += "## Found effects\n\n";
    if d.effects.is_empty() {
        s += "No effect of the library was found.\n";
    } else {
        s += "| type | cables | parameters | uncertainty (1 sigma) | gain | ambiguous with |\n";
        s += "|---|---|---|---|---|---|\n";
    }
    for e in &d.effects {
        let (k, g, amb) = (&e.kind, pct(e.gain), cell(&ambiguous(e)));
        let (p, u) = (cell(&pairs(&e.parameters)), cell(&pairs(&e.uncertainty)));
        let c: Vec<_> = e.cables.iter().map(|c| c.to_string()).collect();
        let c = if c.is_empty() {
            "global"
        } else {
            &c.join(", ")
        };
        let _ = writeln!(s, "| `{k}` | {c} | {p} | {u} | {g} | {amb} |");
    }

    s += "\n## Noise floors and gap per channel (training data)\n\n";
    s += "| channel | unit | rms | floor | excess | excess / floor |\n|---|---|---|---|---|---|\n";
    for (ch, g) in &d.gap.channels {
        let (u, rms, fl, ex) = (unit(ch), num(g.rms), num(g.floor), num(g.excess));
        let ratio = num(floor_of(d, ch).map_or(f64::NAN, |f| g.excess / f));
        let _ = writeln!(s, "| {ch} | {u} | {rms} | {fl} | {ex} | {ratio} |");
    }
    if let Some([f, m]) = d.gap.wrench.map(|w| w.map(num)) {
        let _ = writeln!(s, "\nStatic-equilibrium residual (RMS): {f} N, {m} N m.");
    }

    let sh = &d.shrink;
    s += "\n## Shrink on held-out data\n\n| channel | before | after | after / before |\n";
    s += "|---|---|---|---|\n";
    let (eb, ea) = (sh.residual_excess_before, sh.residual_excess_after);
    let rows = sh.per_channel.iter();
    let rows = rows.map(|(c, [b, a])| (c.as_str(), format!(" {}", unit(c)), [*b, *a]));
    for (ch, u, [b, a]) in rows.chain([("overall (whitened)", String::new(), [eb, ea])]) {
        let (nb, na, r) = (num(b), num(a), num(a / b));
        let _ = writeln!(s, "| {ch} | {nb}{u} | {na}{u} | {r} |");
    }
    let explained = pct(sh.fraction_explained);
    let _ = writeln!(s, "\n- Fraction of the excess explained: {explained}.");
    let ori = |k: usize| sh.ori_err_mean.map(|o| o[k]);
    let pos = [sh.pose_err_mean_before, sh.pose_err_mean_after];
    let sim = [sh.sim_gap_before, sh.sim_gap_after];
    let errors = [
        ("Mean position error (m)", pos),
        ("Mean orientation error (rad)", [ori(0), ori(1)]),
        ("Simulator replay gap (m)", sim),
    ];
    for (what, [b, a]) in errors {
        if let (Some(b), Some(a)) = (b, a) {
            let _ = writeln!(s, "- {what}: {} before, {} after.", num(b), num(a));
        }
    }

    s += "\n## Remaining structured excess\n\n";
    match &d.unexplained {
        Some(r) if !r.is_empty() => {
            s += "| channel | excess | excess / floor | driver |\n|---|---|---|---|\n";
            for r in r {
                let (c, e, q) = (&r.channel, num(r.excess), num(r.ratio));
                let (u, drv) = (unit(c), cell(r.driver.as_deref().unwrap_or("-")));
                let _ = writeln!(s, "| {c} | {e} {u} | {q} | {drv} |");
            }
        }
        _ => s += "None.\n",
    }
    s += "\n## Dropped candidates\n\n";
    for c in &d.dropped_candidates {
        let _ = writeln!(s, "- {c}");
    }
    if d.dropped_candidates.is_empty() {
        s += "None.\n";
    }
    let ([train, held], how) = (d.samples, &d.holdout);
    s += "\n## Samples and timings\n\n";
    let _ = write!(s, "{train} training and {held} held-out samples ");
    let _ = writeln!(s, "(held out: {how}).\n");
    s += "| stage | wall time (s) |\n|---|---|\n";
    for (stage, t) in &d.timings {
        let _ = writeln!(s, "| {stage} | {} |", num(*t));
    }
    s += "\n## Figures\n\n";
    for f in figures {
        let _ = writeln!(s, "![{}]({f})\n", f.trim_end_matches(".svg"));
    }
    s
}

fn summary_where<'a>(d: &'a Diagnosis) -> String {
    let mut top: Vec<(&str, f64, f64)> = Vec::new();
    for (ch, g) in &d.gap.channels {
        let r = floor_of(d, ch).map_or(f64::NAN, |f| g.excess / f);
        if g.excess > 0.0 && r.is_finite() {
            top.push((ch, g.excess, r));
        }
    }
    top.sort_by(|a, b| b.2.total_cmp(&a.2));
    let Some(&(first, ..)) = top.first() else {
        return "no channel exceeds its noise floor.".into();
    };
    let item = |&(c, e, r): &(&str, f64, f64)| {
        let (e, u, r) = (num(e), unit(c), num(r));
        format!("{c} {e} {u} ({r} × floor)")
    };
    let list: Vec<_> = top.iter().take(3).map(item).collect();
    let mut s = format!("largest excess over the floor in {}", list.join(", "));
    let bins = |m: &'a DriverMap| (0..m.bins.len()).map(move |b| (m, b));
    let bins = d.gap.maps.iter().flat_map(bins);
    let ratios = bins.filter_map(|(m, b)| Some((bin_ratio(d, m, first, b)?, m, b)));
    if let Some((_, m, b)) = ratios.max_by(|x, y| x.0.total_cmp(&y.0)) {
        let _ = write!(s, "; {first} peaks at {} {}", m.driver, m.bins[b]);
    }
    s + "."
}

fn summary_what(d: &Diagnosis) -> String {
    if d.effects.is_empty() {
        return "no effect of the library found.".into();
    }
    let effect = |e: &FoundEffect| {
        let p = |(k, v): (&String, &Value)| format!("{k} = {}", with_unc(v, e.uncertainty.get(k)));
        let p: Vec<_> = e.parameters.iter().map(p).collect();
        let name = effect_name(&e.kind, &e.cables);
        let mut s = format!("{name}: {} (gain {}", p.join(", "), pct(e.gain));
        if !e.ambiguous_with.is_empty() {
            let _ = write!(s, "; not distinguishable from {}", ambiguous(e));
        }
        s + ")"
    };
    d.effects.iter().map(effect).collect::<Vec<_>>().join("; ") + "."
}

fn summary_how_much(d: &Diagnosis) -> String {
    let sh = &d.shrink;
    let b = num(sh.residual_excess_before);
    let (a, f) = (num(sh.residual_excess_after), pct(sh.fraction_explained));
    let mut s = format!("{f} of the held-out excess explained (whitened excess {b} → {a})");
    if let (Some(b), Some(a)) = (sh.pose_err_mean_before, sh.pose_err_mean_after) {
        let _ = write!(s, "; mean position error {} m → {} m", num(b), num(a));
    }
    if let Some([b, a]) = sh.ori_err_mean.map(|o| o.map(num)) {
        let _ = write!(s, "; mean orientation error {b} rad → {a} rad");
    }
    s + "."
}

// ---------------------------------------------------------------- SVG helpers

/// A coordinate safe to print: finite and bounded (NaN becomes 0).
fn fin(v: f64) -> f64 {
    if v.is_nan() { 0.0 } else { v.clamp(-1e5, 1e5) }
}

/// An SVG 1.1 document under construction; every coordinate goes through `fin`.
struct Svg(String);

impl Svg {
    fn new(w: f64, h: f64, title: &str) -> Svg {
        let (w, h) = (w.ceil(), h.ceil());
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s += r#"<svg xmlns="http://www.w3.org/2000/svg" version="1.1""#;
        let _ = write!(s, r#" width="{w}" height="{h}" viewBox="0 0 {w} {h}""#);
        s += " font-family=\"sans-serif\" font-size=\"12\">\n";
        let mut svg = Svg(s);
        svg.rect(0.0, 0.0, w, h, "white");
        svg.text_with(w / 2.0, 24.0, "middle", 0, r#" font-size="14""#, title);
        svg
    }
    fn text(&mut self, x: f64, y: f64, anchor: &str, rot: i32, s: &str) {
        self.text_with(x, y, anchor, rot, "", s);
    }
    /// Text `s` at `(x, y)` rotated by `rot` degrees about it, with extra `attrs`.
    fn text_with(&mut self, x: f64, y: f64, anchor: &str, rot: i32, attrs: &str, s: &str) {
        let (x, y, s) = (fin(x), fin(y), esc(s));
        let rot = match rot {
            0 => String::new(),
            _ => format!(r#" transform="rotate({rot} {x:.1} {y:.1})""#),
        };
        let pos = format!(r#"x="{x:.1}" y="{y:.1}" text-anchor="{anchor}""#);
        let _ = writeln!(self.0, "<text {pos}{rot}{attrs}>{s}</text>");
    }
    fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str) {
        let (x, y, w, h) = (fin(x), fin(y), fin(w).max(0.0), fin(h).max(0.0));
        let r = format!(r#"x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}""#);
        let _ = writeln!(self.0, r#"<rect {r} fill="{fill}"/>"#);
    }
    fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, style: &str) {
        let (x1, y1, x2, y2) = (fin(x1), fin(y1), fin(x2), fin(y2));
        let d = format!("M{x1:.1},{y1:.1} L{x2:.1},{y2:.1}");
        let _ = writeln!(self.0, r#"<path d="{d}" fill="none" {style}/>"#);
    }
    fn circle(&mut self, x: f64, y: f64, fill: &str) {
        let (x, y) = (fin(x), fin(y));
        let c = format!(r#"cx="{x:.1}" cy="{y:.1}" r="2""#);
        let _ = writeln!(self.0, r#"<circle {c} fill="{fill}" fill-opacity="0.6"/>"#);
    }
    fn finish(self) -> String {
        self.0 + "</svg>\n"
    }
}

/// Round tick values covering `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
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
fn colour(t: f64) -> String {
    let t = fin(t).clamp(0.0, 1.0) * (SCALE.len() - 1) as f64;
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
            svg.line(l, y, r, y, GRID);
            svg.line(l - 5.0, y, l, y, INK);
            svg.text(l - 8.0, y + 4.0, "end", 0, &num(v));
        }
        if let Some(label) = xlabel {
            for v in ticks(self.x[0], self.x[1]) {
                let x = self.px(v);
                svg.line(x, b, x, b + 5.0, INK);
                svg.text(x, b + 18.0, "middle", 0, &num(v));
            }
            svg.text((l + r) / 2.0, b + 40.0, "middle", 0, label);
        }
        svg.line(l, t, l, b, INK);
        svg.line(l, b, r, b, INK);
        svg.text(16.0, (t + b) / 2.0, "middle", -90, ylabel);
    }
}

/// The before/after legend in one row above the frame, ending at its right edge.
fn legend(svg: &mut Svg, f: &Frame) {
    let labels = ["before (nominal model)", "after (found effects)"];
    for (i, (col, label)) in [BEFORE, AFTER].into_iter().zip(labels).enumerate() {
        let x = f.r - 330.0 + 170.0 * i as f64;
        svg.rect(x, f.t - 18.0, 10.0, 10.0, col);
        svg.text(x + 15.0, f.t - 9.0, "start", 0, label);
    }
}

// ---------------------------------------------------------------- figures

/// Heatmap of excess / floor: rows = channels, one block of columns per driver map.
fn gap_map_svg(d: &Diagnosis) -> String {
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
    let mut svg = Svg::new(w, h, "Gap map: excess over the noise floor by driver bin");
    for (i, c) in chans.iter().enumerate() {
        let y = top + (i as f64 + 0.5) * rh + 4.0;
        svg.text(left - 6.0, y, "end", 0, c);
    }
    let mut x = left;
    for (m, rows) in maps.iter().zip(&grid) {
        let block = m.bins.len() as f64 * cw;
        svg.text(x + block / 2.0, top - 10.0, "middle", 0, &m.driver);
        for (b, label) in m.bins.iter().enumerate() {
            let cx = x + b as f64 * cw;
            for (i, row) in rows.iter().enumerate() {
                let fill = row[b].map_or(EMPTY.to_string(), |v| colour(v / vmax));
                svg.rect(cx, top + i as f64 * rh, cw - 1.0, rh - 1.0, &fill);
            }
            svg.text(cx + cw / 2.0, top + grid_h + 14.0, anchor, rot, label);
        }
        x += block + gap;
    }
    let note = match maps.is_empty() {
        true => "no driver maps",
        false => "driver bin (grey: no samples)",
    };
    let y = top + grid_h + label_h + 30.0;
    svg.text(left + grid_w / 2.0, y, "middle", 0, note);
    // Colour bar: 40 bands from 0 (bottom) to vmax (top).
    let n = 40;
    for k in 0..n {
        let (t, dh) = (k as f64 / n as f64, bar_h / n as f64);
        let fill = colour(t + 0.5 / n as f64);
        svg.rect(bar_x, top + bar_h * (1.0 - t) - dh, 14.0, dh + 0.5, &fill);
    }
    for v in ticks(0.0, vmax) {
        let y = top + bar_h * (1.0 - v / vmax);
        svg.line(bar_x + 14.0, y, bar_x + 18.0, y, INK);
        svg.text(bar_x + 21.0, y + 4.0, "start", 0, &num(v));
    }
    let label = "excess in the bin / channel floor";
    svg.text(bar_x + 70.0, top + bar_h / 2.0, "middle", -90, label);
    svg.finish()
}

/// Scatter of one channel's residual before and after against its driver.
fn residual_svg(s: &ResidualSeries) -> String {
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
    let mut svg = Svg::new(W, H, &title);
    let ylabel = format!("residual of {} ({})", s.channel, unit(&s.channel));
    f.axes(&mut svg, Some(&s.driver), &ylabel);
    svg.line(f.l, f.py(0.0), f.r, f.py(0.0), DASH);
    for (pts, col) in [(&before, BEFORE), (&after, AFTER)] {
        for (x, y) in pts.iter().step_by((pts.len() / 3000).max(1)) {
            svg.circle(f.px(*x), f.py(*y), col);
        }
    }
    legend(&mut svg, &f);
    svg.finish()
}

/// Grouped bars of held-out excess before/after per channel and overall, each
/// normalised by its noise floor so that m and rad share one axis.
fn shrink_svg(d: &Diagnosis) -> String {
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
    let mut svg = Svg::new(w, H, "Shrink: held-out excess before and after the fit");
    f.axes(&mut svg, None, "held-out excess / noise floor");
    let bw = (gw * 0.35).min(40.0);
    for (i, (name, vals)) in groups.iter().enumerate() {
        let cx = f.l + (i as f64 + 0.5) * gw;
        for (k, (v, col)) in vals.iter().zip([BEFORE, AFTER]).enumerate() {
            let y = f.py(fin(*v).max(0.0));
            svg.rect(cx + (k as f64 - 1.0) * bw, y, bw - 1.0, f.b - y, col);
        }
        svg.text(cx, f.b + 16.0, anchor, rot, name);
    }
    let sep = f.l + n_ch * gw;
    svg.line(sep, f.t, sep, f.b, DASH);
    let mut note = "overall: whitened residual excess".to_string();
    if !skipped.is_empty() {
        let _ = write!(note, "; not shown (no floor): {}", skipped.join(", "));
    }
    svg.text((f.l + f.r) / 2.0, H - 12.0, "middle", 0, &note);
    legend(&mut svg, &f);
    svg.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::result::{ChannelGap, Gap, Remaining, Shrink, Verdict};
    use serde_json::json;

    const CHANNELS: [&str; 3] = ["l_1", "l_2", "imu_roll"];
    const FLOORS: [f64; 3] = [1e-4, 2e-4, 1e-3];

    /// Per channel `(name, f(floor))`.
    fn per_channel<T>(f: impl Fn(f64) -> T) -> BTreeMap<String, T> {
        let pairs = CHANNELS.iter().zip(FLOORS);
        pairs.map(|(c, fl)| (c.to_string(), f(fl))).collect()
    }

    /// Excess rising with the bin, bin 1 empty.
    fn map(driver: &str, bins: &[&str], scale: f64) -> DriverMap {
        let n = bins.len();
        DriverMap {
            driver: driver.into(),
            bins: bins.iter().map(|b| b.to_string()).collect(),
            excess: per_channel(|f| (0..n).map(|k| scale * f * k as f64).collect()),
            counts: (0..n).map(|k| if k == 1 { 0 } else { 10 }).collect(),
            pose_error: None,
        }
    }

    fn diagnosis() -> Diagnosis {
        let k = |v: Value| BTreeMap::from([("k".to_string(), v)]);
        let effect = FoundEffect {
            kind: "cable_stretch".into(),
            cables: vec![1, 2],
            channel: None,
            parameters: k(json!([1.5e-4, 2.0e-4])),
            uncertainty: k(json!([3e-6, 4e-6])),
            gain: 0.8,
            ambiguous_with: vec![EffectRef {
                kind: "length_offset".into(),
                cables: vec![2],
                channel: None,
            }],
        };
        let tension = ["0-50 N", "50-100 N", "100-150 N", "150-200 N"];
        let z = ["0.1", "0.2", "0.3"];
        let remaining = Remaining {
            channel: "imu_roll".into(),
            excess: 5e-4,
            driver: Some("speed".into()),
            ratio: 0.5,
        };
        Diagnosis {
            verdict: Verdict::PartlyExplained,
            effects: vec![effect],
            floor: per_channel(|f| f),
            gap: Gap {
                channels: per_channel(|f| ChannelGap {
                    rms: 3.0 * f,
                    floor: f,
                    excess: 2.8 * f,
                }),
                maps: vec![map("tension", &tension, 1.0), map("z", &z, 2.0)],
                wrench: Some([1.2, 0.3]),
            },
            shrink: Shrink {
                residual_excess_before: 2.9,
                residual_excess_after: 0.9,
                fraction_explained: 0.9,
                per_channel: per_channel(|f| [2.8 * f, 0.5 * f]),
                pose_err_mean_before: Some(4e-3),
                pose_err_mean_after: Some(1e-3),
                ..Shrink::default()
            },
            unexplained: Some(vec![remaining]),
            dropped_candidates: vec!["pulley_radius: no pulley channel".into()],
            samples: [800, 200],
            holdout: "last 20 % of each segment".into(),
            timings: BTreeMap::from([("fit".to_string(), 1.25), ("gap".to_string(), 0.1)]),
            series: vec![ResidualSeries {
                channel: "l_1".into(),
                driver: "tension (N)".into(),
                x: vec![10.0, 50.0, f64::NAN, 120.0, 180.0],
                before: vec![1e-4, 3e-4, 2e-4, f64::INFINITY, 9e-4],
                after: vec![1e-5, -2e-5, 0.0, 3e-5, f64::NAN],
            }],
        }
    }

    /// A complete SVG text without `NaN` or `inf`.
    fn clean_svg(t: &str) -> bool {
        let whole = t.starts_with("<?xml") && t.ends_with("</svg>\n");
        whole && !t.contains("NaN") && !t.contains("inf")
    }

    /// Writes `d` into a fresh temporary directory; returns the paths and the texts.
    fn write(d: &Diagnosis, tag: &str) -> (PathBuf, Vec<(PathBuf, String)>) {
        let dir = std::env::temp_dir().join(format!("sheave-report-{tag}-{}", std::process::id()));
        let paths = write_report(d, &dir, "Synthetic diagnosis").unwrap();
        let read = |p: PathBuf| (p.clone(), std::fs::read_to_string(p).unwrap());
        (dir, paths.into_iter().map(read).collect())
    }

    #[test]
    fn report_writes_all_files_without_non_finite_numbers() {
        let mut d = diagnosis();
        d.series.push(d.series[0].clone());
        let (dir, files) = write(&d, "full");
        let names: Vec<_> = files.iter().map(|f| f.0.file_name().unwrap()).collect();
        let svgs = [
            "gap_map.svg",
            "residuals_l_1.svg",
            "residuals_l_1_2.svg",
            "shrink.svg",
        ];
        assert_eq!(names, [&svgs[..], &["report.md"]].concat());
        assert!(files[..4].iter().all(|(_, t)| clean_svg(t)));
        let md = &files[4].1;
        let needles = [
            "partly_explained",
            "cable_stretch",
            "length_offset",
            "l_2",
            "imu_roll",
        ];
        assert!(needles.iter().all(|n| md.contains(n)), "{md}");
        assert!(md.contains("1.5e-4 ± 3e-6") && md.contains("![gap_map](gap_map.svg)"));
        // Only the finite pairs of the series are plotted: 3 before, 3 after.
        assert_eq!(files[1].1.matches("<circle").count(), 6);
        let left = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name());
        assert!(
            left.map(|n| n.into_string().unwrap())
                .all(|n| !n.ends_with(".tmp"))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn report_of_an_empty_diagnosis_is_still_well_formed() {
        let mut d = diagnosis();
        (d.verdict, d.effects, d.unexplained, d.series) = (Verdict::None, vec![], None, vec![]);
        (d.gap, d.shrink) = (Gap::default(), Shrink::default());
        let (dir, files) = write(&d, "empty");
        assert_eq!(files.len(), 3);
        assert!(files[..2].iter().all(|(_, t)| clean_svg(t)));
        assert!(files[2].1.contains("No effect of the library was found."));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn report_error_is_one_line_naming_the_path() {
        let file = std::env::temp_dir().join(format!("sheave-report-file-{}", std::process::id()));
        std::fs::write(&file, "not a directory").unwrap();
        let err = write_report(&diagnosis(), &file.join("sub"), "x").unwrap_err();
        std::fs::remove_file(&file).unwrap();
        let fix = "; fix: check the directory is writable";
        let one_line = !err.contains('\n') && err.ends_with(fix);
        assert!(
            one_line && err.contains("sub: cannot write the report: "),
            "{err}"
        );
    }

    #[test]
    fn report_numbers_ticks_and_colours() {
        let n: Vec<_> = [0.00123456, 1.5e-4, 42.0, f64::NAN].map(num).into();
        assert_eq!(n, ["0.001235", "1.5e-4", "42", "n/a"]);
        assert_eq!(ticks(0.0, 1.0).len(), 6);
        assert!(ticks(1.0, 1.0).is_empty() && ticks(0.0, f64::INFINITY).is_empty());
        assert_eq!(colour(0.0), "rgb(68,1,84)");
        assert_eq!(colour(f64::NAN), colour(0.0));
    }
}
