//! The Markdown summary of the diagnosis report (`docs/diagnosis.md`, "Report").

use super::{bin_ratio, floor_of, num, unit};
use crate::result::{Diagnosis, DriverMap, EffectRef, FoundEffect};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;

fn pct(v: f64) -> String {
    let p = format!("{:.0} %", 100.0 * v);
    if v.is_finite() { p } else { num(v) }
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

// ---------------------------------------------------------------- markdown

pub(super) fn markdown(d: &Diagnosis, title: &str, figures: &[&str]) -> String {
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
