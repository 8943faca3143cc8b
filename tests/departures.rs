//! End-to-end: `sts-lab departures` on the committed sample (degrees 3-4 to keep the test short):
//! one row per run, the stages a switch does not touch reused (their outputs exactly unchanged),
//! the changes against the default, the report's figures and table, and bad `--only` keys.

mod common;
use common::{experiment_copy, f, fresh_dir, rows, sts};
use std::path::Path;

fn sample() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("raw_data/sample")
        .display()
        .to_string()
}

/// Flipping ρ's units reruns the Chapter 5 case alone: every torque-driven case is the default's own
/// prediction (change exactly 0), the muscle-driven one changes; the report draws the study.
#[test]
fn a_muscle_departure_reruns_only_the_muscle_driven_case() {
    let dir = fresh_dir("departures", "rho");
    std::fs::create_dir_all(&dir).unwrap();
    let exp = experiment_copy(&dir, &[("max_degree", "max_degree = 4")]);
    let out = dir.join("analysis/departures");
    let o = sts(&[
        "departures",
        "--raw",
        &sample(),
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--only",
        "rho_units",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("6 case predictions for 10 asked (4 reused)"),
        "{stdout}"
    );
    let results = rows(&out.join("results.csv"));
    assert_eq!(results.len(), 2);
    assert_eq!(
        (results[0]["departure"].as_str(), results[1]["alternative"].as_str()),
        ("default", "si")
    );
    assert_eq!(results[1]["reran"], "predict (1 of 5 cases)");
    assert!(results[0]["reran"].starts_with("ingest, fit-buttocks, predict (5 of 5 cases)"));
    assert!(!results[0]["chapter5.chair_46cm.top_muscles"].is_empty());
    assert!(f(&results[0], "fit.c_ns_per_m") > 0.0);
    for k in 1..=5 {
        assert!(f(&results[0], &format!("chapter4.chair_46cm.interval{k}_s")) >= 0.0);
    }
    let changes = rows(&out.join("changes.csv"));
    let change = |output: &str| {
        let r = changes
            .iter()
            .find(|r| r["output"] == output)
            .unwrap_or_else(|| panic!("{output}"));
        f(r, "change")
    };
    for case in [
        "chapter3.chair_42cm",
        "chapter3.chair_46cm",
        "chapter3.chair_51cm",
        "chapter4.chair_46cm",
    ] {
        assert_eq!(change(&format!("{case}.cost_torque_n2m2s")), 0.0, "{case}");
        assert_eq!(change(&format!("{case}.peak_knee_nm")), 0.0, "{case}");
    }
    assert_ne!(change("chapter5.chair_46cm.cost_n2m2s"), 0.0);
    assert_eq!(change("fit.thickness_factor"), 0.0);
    assert!(out.join("results.parquet").exists());
    assert!(out.join("runs/ingest-auto/seat_contact.csv").exists());

    let reports = dir.join("reports");
    let o = sts(&[
        "report",
        "--analysis",
        dir.join("analysis").to_str().unwrap(),
        "--out",
        reports.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in [
        "departures_fit",
        "departures_cost_chapter5_chair_46cm",
        "departures_duration_chapter4_chair_46cm",
        "departures_intervals_chapter4_chair_46cm",
        "departures_peaks_chapter3_chair_42cm",
        "departures_rmse_chapter5_chair_46cm",
    ] {
        assert!(reports.join(format!("{stem}.png")).exists(), "{stem}");
    }
    let index = std::fs::read_to_string(reports.join("index.html")).unwrap();
    assert!(index.contains("What each departure changes") && index.contains("rho_units = si"));
    assert!(index.contains("chapter5/chair_46cm: most loaded muscles"));
}

#[test]
fn an_unknown_departure_is_named() {
    let dir = fresh_dir("departures", "unknown");
    let o = sts(&[
        "departures",
        "--raw",
        &sample(),
        "--out",
        dir.to_str().unwrap(),
        "--only",
        "kappa",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("'kappa' is not a departure") && err.contains("thickness_factor"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written");
}

/// ρ weighs the muscle stresses (eq 5.12) and nothing else: a torque-driven case predicted from
/// scratch with either unit is the same motion to the byte, which is why the study may reuse it.
#[test]
fn rho_does_not_reach_a_torque_driven_case() {
    let text = include_str!("../experiments/studies/chapter4.toml");
    let si = format!("{text}\n[departures]\nrho_units = \"si\"\n");
    let (a, b) = (fresh_dir("departures", "rho_a"), fresh_dir("departures", "rho_b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let (out_a, _) = common::predict_with(&a, text, 4, &["--quiet"], &["--table-4-1"]);
    let (out_b, _) = common::predict_with(&b, &si, 4, &["--quiet"], &["--table-4-1"]);
    let record = std::fs::read_to_string(out_b.join("chapter4/chair_46cm/case.toml")).unwrap();
    assert!(record.contains("rho_units = \"si\""), "{record}");
    common::assert_same_files(
        &out_a.join("chapter4/chair_46cm"),
        &out_b.join("chapter4/chair_46cm"),
        &["paths.csv", "torques.csv"],
    );
}
