//! The suite's table (markdown), totals, JSON, and the section of docs/diagnosis.md.

use super::score::{Scored, TrueEffect, flat, label, main_key};
use super::{BEGIN, CONFIDENT, END, IRMA4U_SAMPLES, QUICK_SAMPLES, Suite};
use crate::files::write_atomic;
use serde_json::{Value, json};
use sheave_diagnose::result::FoundEffect;
use sheave_model::Error;
use std::fmt::Write as _;
use std::path::Path;

pub(crate) fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 0.1 {
        format!("{x:.3e}")
    } else {
        // Four significant digits.
        let d = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.d$}")
    }
}

pub(crate) fn truth_text(t: &TrueEffect) -> String {
    let big = t
        .values
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    format!(
        "{} {}",
        label(&t.kind, &t.cables, t.channel.as_deref()),
        fmt_num(big)
    )
}

/// A found effect with its main parameter's largest component and its sigma.
pub(crate) fn found_text(f: &FoundEffect) -> String {
    let key = main_key(&f.kind);
    let v = flat(f.parameters.get(key));
    let s = flat(f.uncertainty.get(key));
    let k = (0..v.len()).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()));
    let val = match k {
        Some(k) => format!(
            "{} ± {}",
            fmt_num(v[k]),
            s.get(k).map_or("?".into(), |x| fmt_num(*x))
        ),
        None => String::new(),
    };
    format!("{} {val}", label(&f.kind, &f.cables, f.channel.as_deref()))
}

pub(crate) fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "**no**" }
}

pub(crate) fn table(rows: &[Scored]) -> (String, [usize; 6]) {
    let mut s = String::new();
    s.push_str("| case | robot | truth | found (main parameter ± 1 sigma) | effect right | parameter right | ambiguity set | verdict | verdict right | held out: explained, pose error mm |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    let mut tot = [0usize; 6];
    for r in rows {
        let truth = if r.truth.is_empty() {
            match r.name.as_str() {
                "none" => "none".to_string(),
                _ => "outside the library".to_string(),
            }
        } else {
            r.truth
                .iter()
                .map(truth_text)
                .collect::<Vec<_>>()
                .join("; ")
        };
        let found = if r.diagnosis.effects.is_empty() {
            "-".to_string()
        } else {
            r.diagnosis
                .effects
                .iter()
                .map(found_text)
                .collect::<Vec<_>>()
                .join("; ")
        };
        let amb = r
            .ambiguity
            .iter()
            .filter(|a| !a.is_empty())
            .cloned()
            .collect::<Vec<_>>()
            .join("; ");
        let sh = &r.diagnosis.shrink;
        let mm = |v: Option<f64>| v.map_or("-".into(), |x| format!("{:.3}", 1e3 * x));
        tot[0] += r.effect_right as usize;
        tot[1] += 1;
        if let Some(p) = r.parameter_right {
            tot[2] += p as usize;
            tot[3] += 1;
        }
        tot[4] += r.verdict_right as usize;
        tot[5] += 1;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} %, {} -> {} |",
            r.name,
            r.robot,
            truth,
            found,
            yes(r.effect_right),
            r.parameter_right.map_or("-", yes),
            if amb.is_empty() { "-".into() } else { amb },
            r.diagnosis.verdict.name(),
            yes(r.verdict_right),
            100.0 * sh.fraction_explained,
            mm(sh.pose_err_mean_before),
            mm(sh.pose_err_mean_after),
        );
    }
    (s, tot)
}

pub(crate) fn totals_text(t: &[usize; 6]) -> String {
    format!(
        "effect right {}/{}, parameter right {}/{}, verdict right {}/{}",
        t[0], t[1], t[2], t[3], t[4], t[5]
    )
}

pub(crate) fn json_of(r: &Scored) -> Value {
    json!({
        "case": r.name,
        "robot": r.robot,
        "note": r.note,
        "truth": r.truth.iter().map(|t| json!({
            "type": t.kind,
            "cables": t.cables,
            "channel": t.channel,
            "parameter": t.key,
            "values": t.values,
        })).collect::<Vec<_>>(),
        "verdict": r.diagnosis.verdict.name(),
        "found": r.diagnosis.effects,
        "effect_right": r.effect_right,
        "parameter_right": r.parameter_right,
        "verdict_right": r.verdict_right,
        "ambiguity": r.ambiguity,
        "wrong_effects": r.wrong,
        "shrink": r.diagnosis.shrink,
        "samples": r.diagnosis.samples,
        "holdout": r.diagnosis.holdout,
        "seconds": r.seconds,
    })
}

impl Suite {
    /// The table (markdown), the totals and any wrong effects as text (what `sheave
    /// reproduce diagnosis` prints).
    pub fn text(&self) -> String {
        let (tab, tot) = table(&self.rows);
        let mut s = tab;
        let _ = writeln!(s, "\n{}", totals_text(&tot));
        for r in &self.rows {
            if !r.wrong.is_empty() {
                let _ = writeln!(
                    s,
                    "{} ({}): also found {}",
                    r.name,
                    r.robot,
                    r.wrong.join(", ")
                );
            }
        }
        let _ = writeln!(
            s,
            "({} cases, {:.1} s, of which {:.1} s for the trajectories)",
            self.rows.len(),
            self.seconds,
            self.paths_seconds
        );
        s
    }

    /// One JSON object with the per-case results and the totals.
    pub fn json(&self) -> Value {
        let (_, tot) = table(&self.rows);
        json!({
            "cases": self.rows.iter().map(json_of).collect::<Vec<_>>(),
            "totals": {
                "effect_right": [tot[0], tot[1]],
                "parameter_right": [tot[2], tot[3]],
                "verdict_right": [tot[4], tot[5]],
            },
            "seconds": self.seconds,
        })
    }

    /// The section of docs/diagnosis.md between its markers.
    pub fn doc_section(&self) -> String {
        let a = &self.inputs;
        let rows = &self.rows;
        let seconds = self.seconds;
        let (tab, tot) = table(rows);
        let totals = totals_text(&tot);
        let cmd = format!(
            "sheave reproduce diagnosis{}{}",
            if a.quick { " --quick" } else { "" },
            if a.seed != 1 {
                format!(" --seed {}", a.seed)
            } else {
                String::new()
            }
        );
        let mut sec = String::new();
        let _ = writeln!(
            sec,
            "Written by `{cmd} --write-doc` ({} cases, {seconds:.1} s in all). Each log is simulated by sheave's simulator (base noise as `models/scenarios/irma4u-noise.toml`, the case's effects appended after it; IRMA4U: {} samples of `models/trajectories/irma4u-scan.toml`; IPAnema 3: {} samples of a loop of straight lines around home with lengths and lasers) and diagnosed blind, then scored against the truth. Effect right: every true effect found with its type and cables, or in a found effect's ambiguity set, and no other effect found with a gain of {:.0} % or more. Parameter right: every nonzero true component within 3 sigma and 20 % of the truth. Verdict right: `none` without an effect, `explained` or `partly_explained` with the right effects, `unexplained` (or `partly_explained` without a wrong confident effect) outside the library.\n",
            rows.len(),
            if a.quick {
                QUICK_SAMPLES
            } else {
                IRMA4U_SAMPLES
            },
            if a.quick {
                QUICK_SAMPLES / 2
            } else {
                IRMA4U_SAMPLES / 2
            },
            100.0 * CONFIDENT,
        );
        sec.push_str(&tab);
        let _ = writeln!(sec, "\nTotals: {totals}.\n");
        for r in rows {
            let _ = writeln!(sec, "- {} ({}): {}", r.name, r.robot, r.note);
        }
        sec
    }

    /// Replaces the marked section of the markdown file `path` (docs/diagnosis.md)
    /// with [`Suite::doc_section`].
    pub fn write_doc(&self, path: &Path) -> Result<(), Error> {
        let section = self.doc_section();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error::other(
                path.display().to_string(),
                format!("cannot read: {e}"),
                "check the path",
            )
        })?;
        let (Some(a), Some(b)) = (text.find(BEGIN), text.find(END)) else {
            return Err(Error::other(
                path.display().to_string(),
                format!("the markers `{BEGIN}` and `{END}` are missing"),
                "put them back around the section",
            ));
        };
        if b < a {
            return Err(Error::other(
                path.display().to_string(),
                format!("`{END}` comes before `{BEGIN}`"),
                "reorder the markers",
            ));
        }
        let new = format!("{}{BEGIN}\n{section}{}", &text[..a], &text[b..]);
        write_atomic(path, new.as_bytes())
    }
}
