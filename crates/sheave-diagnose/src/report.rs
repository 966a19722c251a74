//! The diagnosis report (`docs/diagnosis.md`, "Report"): a Markdown summary and SVG
//! figures (gap map, residuals before/after, shrink), written into one directory and
//! readable without sheave.

mod figures;
mod markdown;

use crate::result::{Diagnosis, DriverMap};
use figures::{gap_map_svg, residual_svg, shrink_svg};
use markdown::markdown;
use sheave_model::{Error, Location};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes the report of `d` into `dir` (created if missing): `gap_map.svg`,
/// `residuals_<channel>.svg` per plotted series (`_2`, ... for repeats), `shrink.svg` and `report.md`, which
/// embeds them. Returns the paths written, in that order. Every file goes through a
/// temporary file in `dir` renamed into place, so a failed write leaves no truncated
/// file; the error is one line naming the path.
pub fn write_report(d: &Diagnosis, dir: &Path, title: &str) -> Result<Vec<PathBuf>, Error> {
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

fn io_error(path: &Path, e: &std::io::Error) -> Error {
    Error::new(
        Location::other(path.display().to_string()),
        format!("cannot write the report: {e}"),
        "check the directory is writable",
    )
}

fn write_atomic(path: &Path, text: &str) -> Result<(), Error> {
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
    let length = matches!(
        sheave_model::Signal::parse(channel),
        Some(sheave_model::Signal::Length(_) | sheave_model::Signal::Laser(_))
    );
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

#[cfg(test)]
mod tests {
    use super::figures::{colour, ticks};
    use super::*;
    use crate::result::{ChannelGap, Gap, Remaining, Shrink, Verdict};
    use crate::result::{EffectRef, FoundEffect, ResidualSeries};
    use serde_json::Value;
    use serde_json::json;
    use std::collections::BTreeMap;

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
        let err = write_report(&diagnosis(), &file.join("sub"), "x")
            .unwrap_err()
            .to_string();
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
