//! End-to-end runs of the CLI on the shipped files: simulate -> fit-errors ->
//! estimate with the fitted models, and a short `reproduce tension-aware --json`.

mod common;
use common::*;

use std::path::Path;

#[test]
fn simulate_fit_and_estimate() {
    let d = tmpdir("fit");
    let data = d.join("scan.csv").display().to_string();
    let truth = d.join("truth.toml").display().to_string();
    simulate_irma4u_scan(&data, 6000, 5, Some(&truth));
    let text = std::fs::read_to_string(&data).unwrap();
    assert_eq!(text.lines().count(), 6001, "header + 6000 samples");
    assert!(
        std::fs::read_to_string(&truth)
            .unwrap()
            .contains("tension_noise")
    );

    let fitted = d.join("fitted").display().to_string();
    let out = ok(&[
        "fit-errors",
        "--robot",
        &repo("robots/irma4u.toml"),
        "--data",
        &data,
        "-o",
        &fitted,
        "--plots",
    ]);
    assert!(
        out.contains("Cable-length error models [cm]") && out.contains("fit quality"),
        "{out}"
    );
    for f in [
        "constant.toml",
        "linear.toml",
        "inverse.toml",
        "polynomial.toml",
        "plots/l_1.svg",
        "plots/sigma_4.svg",
    ] {
        assert!(Path::new(&fitted).join(f).exists(), "{f} written");
    }
    // The fitted files are ready to use.
    for kind in ["constant", "linear", "inverse", "polynomial"] {
        let model = Path::new(&fitted)
            .join(format!("{kind}.toml"))
            .display()
            .to_string();
        let json = ok(&[
            "estimate",
            "--robot",
            &repo("robots/irma4u.toml"),
            "--errors",
            &model,
            "--data",
            &data,
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["samples"], 6000);
        assert_eq!(v["converged"], 1.0, "{kind}: {json}");
        assert!(v["pos_err_mean"].as_f64().unwrap() < 0.01, "{kind}: {json}");
        for key in [
            "pos_err_max",
            "ori_err_mean",
            "ori_err_max",
            "iter_mean",
            "iter_max",
            "time_mean_us",
            "time_max_us",
        ] {
            assert!(v[key].is_number(), "{key} in {json}");
        }
    }
}

#[test]
fn reproduce_tension_aware_shows_the_paper_pattern() {
    let json = ok(&["reproduce", "tension-aware", "--samples", "12000", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let get = |m: &str, k: &str| {
        v[m][k]
            .as_f64()
            .unwrap_or_else(|| panic!("{m}.{k} in {json}"))
    };
    for m in ["constant", "linear", "inverse"] {
        for k in [
            "pos_err_mean",
            "pos_err_max",
            "ori_err_mean",
            "ori_err_max",
            "time_mean_us",
            "time_max_us",
            "iter_mean",
            "iter_max",
        ] {
            assert!(get(m, k).is_finite(), "{m}.{k}");
        }
    }
    // Comparable accuracy, far fewer iterations with the tension-aware models.
    for m in ["linear", "inverse"] {
        assert!(
            get(m, "pos_err_mean") < 1.25 * get("constant", "pos_err_mean"),
            "{json}"
        );
        assert!(
            get(m, "iter_mean") < 0.6 * get("constant", "iter_mean"),
            "{json}"
        );
    }
    assert!(get("constant", "iter_mean") > 1.5, "{json}");
}

#[test]
fn reproduce_dclm_json_has_the_documented_keys() {
    let json = ok(&["reproduce", "dclm", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for run in ["ik", "dclm", "ik_payload", "dclm_payload"] {
        for k in [
            "pos_mean_mm",
            "pos_min_mm",
            "pos_max_mm",
            "pos_std_mm",
            "ori_mean_deg",
            "ori_min_deg",
            "ori_max_deg",
            "ori_std_deg",
        ] {
            assert!(
                v[run][k].as_f64().is_some_and(f64::is_finite),
                "{run}.{k} in {json}"
            );
        }
    }
    // The correction removes most of the payload's stretch and creep.
    assert!(
        v["dclm_payload"]["pos_mean_mm"].as_f64().unwrap()
            < 0.3 * v["ik_payload"]["pos_mean_mm"].as_f64().unwrap(),
        "{json}"
    );
    assert!(
        v["improvement_pos"].is_number() && v["improvement_pos_payload"].as_f64().unwrap() > 50.0,
        "{json}"
    );
}
