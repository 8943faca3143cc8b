//! End-to-end: `fit-buttocks` on the ingested committed sample (planted Mooney-Rivlin, Table 4.1):
//! the outputs of docs/data-contract.md, the damping bound, optimality against the planted model, the choice,
//! determinism, and a bad cell rejecting only its trial.

mod common;
use common::{assert_same_files, experiment_copy, f, fit, fresh_dir, ingested, rows, sts};
use std::collections::BTreeMap;
use std::path::Path;

fn tmp(name: &str) -> common::Scratch {
    fresh_dir("fit", name)
}

fn toml_file(path: &Path) -> toml::Table {
    std::fs::read_to_string(path).unwrap().parse().unwrap()
}

/// The planted population Mooney-Rivlin with elastogap, written out here independently of the
/// crate (eqs 4.5, 4.7-4.10): force on the body, N.
fn planted_force(mu1: f64, mu2: f64, c: f64, stretch: f64, rate: f64) -> f64 {
    if stretch >= 1.0 {
        return 0.0;
    }
    let fs = mu1 * (stretch - stretch.powi(-2)) + mu2 * (stretch.powi(-3) - 1.0);
    let fd = c * rate;
    let f = if fd < fs {
        2.0 * fs
    } else if fd > -fs {
        0.0
    } else {
        fs + fd
    };
    -f
}

/// `sts-lab fit-buttocks` with the departure `thickness_factor = "fitted_kappa"` (an experiment
/// copy under `dir` sets it): the twin plants the short measured L that κ corrects.
fn fit_kappa(dir: &Path, ingest: &Path, out: &Path) -> std::process::Output {
    let exp = common::experiment_copy(dir, &[]);
    let text = std::fs::read_to_string(&exp).unwrap();
    assert!(text
        .trim_end()
        .ends_with("takes sts-lab's default. This experiment runs every stage with the defaults."));
    std::fs::write(&exp, text + "\nthickness_factor = \"fitted_kappa\"\n").unwrap();
    common::fit_with(ingest, out, &["--experiment", exp.to_str().unwrap()])
}

/// The default fit is eq 4.2 as printed: every model's κ is exactly 1.
#[test]
fn the_default_fit_takes_l_as_measured() {
    let dir = tmp("eq42");
    let ingest = ingested(&dir);
    let out = dir.join("buttocks");
    let o = fit(&ingest, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fits = toml_file(&out.join("fits.toml"));
    for k in ["linear", "neo_hookean", "mooney_rivlin", "ogden"] {
        assert_eq!(fits[k]["thickness_factor"].as_float(), Some(1.0), "{k}");
        // every parameter has its bootstrap interval (200 resamples over participants)
        let ci = fits[k]["ci95"].as_table().unwrap();
        let model = sts_lab::contact::fit::Model::ALL
            .into_iter()
            .find(|m| m.key() == k)
            .unwrap();
        for name in model.parameter_names() {
            let b: Vec<f64> = ci[*name]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect();
            assert!(b.len() == 2 && b[0].is_finite() && b[0] <= b[1], "{k} {name}: {b:?}");
        }
    }
    assert_eq!(
        toml_file(&out.join("chosen.toml"))["thickness_factor"].as_float(),
        Some(1.0)
    );
    // without resamples there are no intervals, and fits.toml says so
    let exp = common::experiment_copy(&dir, &[("bootstrap_resamples", "bootstrap_resamples = 0")]);
    let none = dir.join("no_intervals");
    assert!(
        common::fit_with(&ingest, &none, &["--experiment", exp.to_str().unwrap()])
            .status
            .success()
    );
    let notes = toml_file(&none.join("fits.toml"))["interval_notes"].clone();
    assert_eq!(
        notes.as_array().unwrap()[0].as_str(),
        Some("no 95 % intervals: bootstrap_resamples = 0")
    );
}

#[test]
fn sample_fit_outputs_bound_optimality_choice_and_determinism() {
    let dir = tmp("sample");
    let ingest = ingested(&dir);
    let out = dir.join("buttocks");
    let o = fit_kappa(&dir, &ingest, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let loud = dir.join("loud");
    let said = common::ok(&sts(&[
        "fit-buttocks",
        "--ingest",
        ingest.to_str().unwrap(),
        "--out",
        loud.to_str().unwrap(),
    ]));
    assert!(
        said.contains("\n  warning: unreliable intervals: the bootstrap resamples 2 participants"),
        "{said}"
    );

    let fits = toml_file(&out.join("fits.toml"));
    // two participants: the intervals are flagged, with the 3 distinct resamples (C(3, 2)) named
    assert_eq!(fits["participants"].as_integer(), Some(2));
    let first = fits["interval_notes"][0].as_str().unwrap();
    assert!(
        first.starts_with("unreliable intervals: the bootstrap resamples 2 participants, fewer than 5; only 3 distinct resamples exist"),
        "{first}"
    );
    let keys = ["linear", "neo_hookean", "mooney_rivlin", "ogden"];
    for k in keys {
        let m = fits[k].as_table().unwrap();
        let c = m["c"].as_float().unwrap();
        assert!(c >= 371.0, "{k}: c = {c} below the bound of section 4.2.2");
        assert!(m["rmse_n"].as_float().unwrap() > 0.0);
    }
    assert!(fits["ogden"]["starts"].as_array().unwrap().len() > 1);

    // optimality: the fitted Mooney-Rivlin is no worse than the planted population model (Table
    // 4.1: 213 N, 34 N, 371 N s/m) on the same measured kinematics (acceptance: within 5 %).
    let contact = rows(&ingest.join("seat_contact.csv"));
    let planted_sse: f64 = contact
        .iter()
        .map(|r| {
            let l = f(r, "it_height_m");
            let stretch = l / (l - f(r, "deformation_m"));
            let pred = planted_force(213.0, 34.0, 371.0, stretch, f(r, "deformation_rate_m_per_s"));
            (f(r, "seat_force_n") - pred).powi(2)
        })
        .sum();
    let planted_rmse = (planted_sse / contact.len() as f64).sqrt();
    let mr_rmse = fits["mooney_rivlin"]["rmse_n"].as_float().unwrap();
    assert!(
        mr_rmse <= 1.05 * planted_rmse,
        "fitted {mr_rmse} N vs planted {planted_rmse} N"
    );

    // errors: one row per trial and model; participant means of those rows
    let errors = rows(&out.join("errors.csv"));
    let trials: std::collections::BTreeSet<(String, String)> = contact
        .iter()
        .map(|r| (r["participant"].clone(), r["trial"].clone()))
        .collect();
    assert_eq!(errors.len(), 4 * trials.len());
    let per_participant = rows(&out.join("participant_errors.csv"));
    for p in &per_participant {
        let mine: Vec<f64> = errors
            .iter()
            .filter(|e| e["participant"] == p["participant"] && e["model"] == p["model"])
            .map(|e| f(e, "sse_per_frame"))
            .collect();
        let mean = mine.iter().sum::<f64>() / mine.len() as f64;
        assert!((mean - f(p, "sse_per_frame")).abs() < 1e-3 * mean.max(1.0) + 1e-3);
    }

    // the planted model is chosen, with its parameters
    let chosen = toml_file(&out.join("chosen.toml"));
    assert_eq!(chosen["model"].as_str(), Some("mooney_rivlin"));
    assert!(chosen["parameters"]["mu1"].as_float().is_some());
    assert!(!chosen["why"].as_array().unwrap().is_empty());
    let kappa = chosen["thickness_factor"].as_float().unwrap();
    assert!((1.0..1.25).contains(&kappa), "{kappa}");
    // the prediction engine reads the choice as written (Chapter 4 study: buttocks = chosen)
    let ch4 = sts_lab::predict::study::Study::embedded()
        .unwrap()
        .into_iter()
        .find(|s| s.name == "chapter4")
        .unwrap();
    let b = sts_lab::predict::study::buttocks(&ch4.buttocks, &out, false).unwrap();
    assert_eq!(b.model, sts_lab::contact::fit::Model::MooneyRivlin);
    assert_eq!(b.thickness_factor, kappa);
    assert_eq!(b.params[0], chosen["parameters"]["mu1"].as_float().unwrap());

    let stats = toml_file(&out.join("stats.toml"));
    assert_eq!(stats["kruskal_wallis"]["df"].as_float(), Some(3.0));
    assert_eq!(stats["pairwise"].as_array().unwrap().len(), 3 * 6);

    // figure inputs: simulated force per frame, spring curves over [stretch_min, 1]
    assert_eq!(rows(&out.join("simulated_force.csv")).len(), contact.len());
    let curve = rows(&out.join("force_stretch.csv"));
    assert_eq!(f(curve.last().unwrap(), "stretch"), 1.0);
    assert!(f(&curve[0], "mooney_rivlin_spring_n") < 0.0);
    assert!(out.join("chosen.toml.provenance.toml").exists());

    // determinism: a second run writes the same bytes
    let again = dir.join("again");
    assert!(fit_kappa(&dir, &ingest, &again).status.success());
    assert_same_files(
        &out,
        &again,
        &[
            "fits.toml",
            "stats.toml",
            "chosen.toml",
            "errors.csv",
            "simulated_force.csv",
        ],
    );
}

#[test]
fn bad_cell_rejects_only_its_trial() {
    let dir = tmp("bad");
    let ingest = ingested(&dir);
    let path = ingest.join("seat_contact.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // the first P13 row: its seat force (5th column) made unreadable
    let k = lines.iter().position(|l| l.starts_with("P13,")).unwrap();
    let mut cells: Vec<String> = lines[k].split(',').map(String::from).collect();
    let trial = cells[1].clone();
    cells[4] = "n/a".into();
    let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    edited[k] = cells.join(",");
    std::fs::write(&path, edited.join("\n") + "\n").unwrap();

    let out = dir.join("buttocks");
    let o = fit(&ingest, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rejected = rows(&out.join("rejected.csv"));
    assert_eq!(rejected.len(), 1);
    assert_eq!(
        (rejected[0]["participant"].as_str(), rejected[0]["trial"].as_str()),
        ("P13", trial.as_str())
    );
    let reason = &rejected[0]["reason"];
    assert!(
        reason.contains(&format!("seat_contact.csv:{}:5", k + 1)) && reason.contains("seat_force_n"),
        "{reason}"
    );
    let errors = rows(&out.join("errors.csv"));
    assert!(errors
        .iter()
        .all(|e| !(e["participant"] == "P13" && e["trial"] == trial)));
    assert!(errors.iter().any(|e| e["participant"] == "P05"));
}

#[test]
fn missing_ingest_is_a_user_error_naming_the_file() {
    let dir = tmp("missing");
    let o = fit(&dir.join("nowhere"), &dir.join("out"));
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("seat_contact.csv") && err.lines().count() == 1, "{err}");
}

/// Acceptance point 3 on a synthetic cohort of all 15 participants (one trial each, no defects):
/// the planted population Mooney-Rivlin (`_truth/population.toml`) is recovered within 10 %, and the
/// fitted force RMSE is within 5 % of the planted model's own RMSE against the measured force
/// (planted parameters, each participant's planted undeformed thickness, measured l and dl/dt).
#[test]
fn cohort_recovers_the_planted_mooney_rivlin() {
    let dir = tmp("cohort");
    let raw = dir.join("raw");
    let run = |args: &[&str]| {
        let o = sts(args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[
        "synth",
        raw.to_str().unwrap(),
        "--trials",
        "1",
        "--defects",
        "0",
        "--quiet",
    ]);
    let ingest = dir.join("ingest");
    run(&[
        "ingest",
        raw.to_str().unwrap(),
        "--out",
        ingest.to_str().unwrap(),
        "--quiet",
    ]);
    let out = dir.join("buttocks");
    assert!(fit_kappa(&dir, &ingest, &out).status.success());

    let truth = toml_file(&raw.join("_truth/population.toml"));
    let planted = |k: &str| {
        truth[k]
            .as_float()
            .or_else(|| truth[k].as_integer().map(|i| i as f64))
            .unwrap()
    };
    let (mu1, mu2, c) = (planted("mu1_n"), planted("mu2_n"), planted("c_ns_per_m"));
    let fits = toml_file(&out.join("fits.toml"));
    let mr = fits["mooney_rivlin"].as_table().unwrap();
    for (key, want) in [("mu1", mu1), ("mu2", mu2), ("c", c)] {
        let got = mr[key].as_float().unwrap();
        assert!((got - want).abs() <= 0.10 * want, "{key}: fitted {got}, planted {want}");
    }
    // eq 4.2 as printed on the twin: the L measured at contact loss is short of the planted one,
    // so the springs come out stiffer than planted
    let eq42 = dir.join("buttocks_eq42");
    assert!(fit(&ingest, &eq42).status.success());
    let mu1_eq42 = toml_file(&eq42.join("fits.toml"))["mooney_rivlin"]["mu1"]
        .as_float()
        .unwrap();
    assert!(mu1_eq42 > 1.1 * mu1, "eq 4.2 mu1 {mu1_eq42} N, planted {mu1} N");

    let thickness: BTreeMap<String, f64> = rows(&raw.join("_truth/participants.csv"))
        .iter()
        .map(|r| (r["participant"].clone(), f(r, "undeformed_thickness_m")))
        .collect();
    let contact = rows(&ingest.join("seat_contact.csv"));
    let sse: f64 = contact
        .iter()
        .map(|r| {
            let stretch = f(r, "it_height_m") / thickness[&r["participant"]];
            let pred = planted_force(mu1, mu2, c, stretch, f(r, "deformation_rate_m_per_s"));
            (f(r, "seat_force_n") - pred).powi(2)
        })
        .sum();
    let planted_rmse = (sse / contact.len() as f64).sqrt();
    let fitted = mr["rmse_n"].as_float().unwrap();
    assert!(
        fitted <= 1.05 * planted_rmse,
        "fitted {fitted} N, planted {planted_rmse} N"
    );
    let chosen = toml_file(&out.join("chosen.toml"));
    assert_eq!(chosen["model"].as_str(), Some("mooney_rivlin"));
    // the default cohort's participants (one trial each) are enough for the intervals
    assert!(
        fits["participants"].as_integer().unwrap() >= 5,
        "{:?}",
        fits["participants"]
    );
    let notes = fits["interval_notes"].as_array().unwrap();
    assert!(
        !notes.iter().any(|n| n.as_str().unwrap().contains("unreliable")),
        "{notes:?}"
    );
}

/// A bad `[fit_buttocks]` setting in a user's experiment is a one-line user error naming the file
/// and the key, before any fitting.
#[test]
fn bad_settings_are_a_user_error() {
    let dir = tmp("settings");
    let file = experiment_copy(&dir, &[("ogden_alpha_starts", "ogden_alpha_starts = []")]);
    let ingest = ingested(&dir);
    let o = sts(&[
        "fit-buttocks",
        "--ingest",
        ingest.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--experiment",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("default.toml") && err.contains("ogden_alpha_starts"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
