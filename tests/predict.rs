//! End-to-end: `sts-lab predict` on a one-case study (Table 4.1 Mooney-Rivlin buttocks, 46 cm chair,
//! degrees 3-5 to keep the test short): the outputs of docs/data-contract.md, a feasible motion, the quiet
//! phases against body weight, determinism, and bad input as one-line user errors.

mod common;
use common::{assert_same_files, f, fresh_dir, predict_with, rows, sts, STUDY};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> common::Scratch {
    let d = fresh_dir("predict", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the short study into `dir`/out; the case folder.
fn predict(dir: &Path) -> PathBuf {
    run_study(dir, STUDY, 5)
}

/// Run `study_text` (a study named "short" with a case "chair_46cm") quietly with degrees up to
/// `max_degree` into `dir`/out; the case folder.
fn run_study(dir: &Path, study_text: &str, max_degree: usize) -> PathBuf {
    let (out, _) = predict_with(dir, study_text, max_degree, &["--quiet"], &[]);
    out.join("short/chair_46cm")
}

#[test]
fn a_case_writes_design_outputs_of_a_feasible_motion() {
    let dir = tmp("case");
    let case = predict(&dir);
    for name in ["paths.csv", "torques.csv", "reactions.csv", "summary.toml"] {
        assert!(case.join(name).exists(), "{name}");
        assert!(
            case.join(format!("{name}.provenance.toml")).exists(),
            "{name} provenance"
        );
    }
    let paths = rows(&case.join("paths.csv"));
    assert_eq!(paths.len(), 501); // 0 to 5 s inclusive at 10 ms
    assert_eq!((f(&paths[0], "t_s"), f(&paths[500], "t_s")), (0.0, 5.0));
    for k in [
        "hip_cmd_x_m",
        "phi_hat_rad",
        "ddphi_leg_rad_s2",
        "ankle_deg",
        "knee_deg",
        "hip_deg",
    ] {
        assert!(paths[0].contains_key(k), "{k}");
    }
    // knee flexion = φ_leg − φ_thigh in degrees
    let r = &paths[100];
    let knee = (f(r, "phi_leg_rad") - f(r, "phi_thigh_rad")).to_degrees();
    assert!((knee - f(r, "knee_deg")).abs() < 1e-3);
    // quiet phases: the supports carry the whole body, de Leva's reference female 61.9 kg x 9.81 m/s²
    let weight = 61.9 * 9.81;
    let reactions = rows(&case.join("reactions.csv"));
    let sit = &reactions[20];
    assert!(
        (f(sit, "seat_fy_n") + f(sit, "feet_fy_n") - weight).abs() < 0.5,
        "{sit:?}"
    );
    let stand = &reactions[490];
    assert_eq!(f(stand, "seat_fy_n"), 0.0);
    assert!((f(stand, "feet_fy_n") - weight).abs() < 0.5, "{stand:?}");
    let summary: toml::Table = std::fs::read_to_string(case.join("summary.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(summary["feasible"].as_bool(), Some(true));
    assert_eq!(summary["cost_error"].as_float(), Some(0.0));
    assert!(summary["history"].as_array().is_some_and(|h| h.len() >= 2));
    assert!((summary["model"]["hat"]["mass_kg"].as_float().unwrap() - 0.0).abs() > 1.0);
    // determinism: a second run writes byte-identical files (the solve time is printed, not written)
    let again_dir = tmp("again");
    let again = predict(&again_dir);
    assert_same_files(
        &case,
        &again,
        &[
            "paths.csv",
            "torques.csv",
            "reactions.csv",
            "initial_paths.csv",
            "initial_controls.csv",
            "summary.toml",
        ],
    );
}

/// The muscle-driven case (Chapter 5 model, degrees 3-4): muscles.csv within the force bounds,
/// and where eq 5.9 was solved the forces reproduce the active joint moments of torques.csv through
/// the moment arms of the muscle model at the joint angles of paths.csv (Jᵀ F = Q, per leg); the
/// geometry tables of Figures 5.4 and 5.7 beside it.
#[test]
fn the_full_chapter_4_case_lists_its_optima_and_reports_the_cheapest() {
    // the whole degree loop (3-8) on the Table 4.1 Mooney-Rivlin case from the default portfolio:
    // every start is listed in portfolio order, the reported motion is the cheapest optimum, and
    // among the optima is a rise of a plausible duration (0.8-3.5 s by the Kralj events of the
    // predicted feet reaction)
    let dir = tmp("full");
    let case = run_study(&dir, STUDY, 8);
    let summary: toml::Table = std::fs::read_to_string(case.join("summary.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let starts: Vec<&str> = summary["start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["start"].as_str().unwrap())
        .collect();
    assert_eq!(starts[..2], ["thesis cubic", "cubic at shares 0.6/0.9"]);
    assert!(
        starts[2].starts_with("rise over 1.5 s (degree 5, 1.50 s)"),
        "{starts:?}"
    );
    let optima = summary["optimum"].as_array().unwrap();
    let cost = |t: &toml::Value| t["cost"].as_float().unwrap();
    assert_eq!(cost(&optima[0]), summary["cost"].as_float().unwrap());
    assert!(optima.windows(2).all(|w| cost(&w[0]) < cost(&w[1])), "{optima:?}");
    let durations: Vec<f64> = optima.iter().filter_map(|o| o.get("duration_s")?.as_float()).collect();
    assert!(durations.iter().any(|d| (0.8..=3.5).contains(d)), "{durations:?}");
    // quiet sitting reclined a little: the relaxed HAT of the reference female
    let hat = summary["sitting_hat_rad"].as_float().unwrap();
    assert!((-0.3..0.0).contains(&hat), "sitting HAT {hat} rad");
}

#[test]
fn a_muscle_driven_case_shares_its_torques_among_the_muscles() {
    use sts_lab::body::JointAngles;
    use sts_lab::muscles::{Musculature, MUSCLE_ORDER};
    let study = STUDY.replace("w_t_n2 = 1300.0", "w_t_n2 = 1300.0\nmuscles = true");
    let dir = tmp("muscles");
    let none = dir.join("no_ingest");
    let (out, _) = predict_with(
        &dir,
        &study,
        4,
        &["--quiet"],
        &["--validate", "--ingest", none.to_str().unwrap()],
    );
    validate_replays(&out, &none);
    let case = out.join("short/chair_46cm");
    let muscles = rows(&case.join("muscles.csv"));
    let (paths, torques) = (rows(&case.join("paths.csv")), rows(&case.join("torques.csv")));
    assert_eq!(muscles.len(), 501);
    // de Leva's reference female: leg 43.86 cm, thigh 36.85 cm (summary [model])
    let summary: toml::Table = std::fs::read_to_string(case.join("summary.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let leg = summary["model"]["leg"]["length_m"].as_float().unwrap();
    let thigh = summary["model"]["thigh"]["length_m"].as_float().unwrap();
    assert!(summary["cost_muscles"].as_float().unwrap() > 0.0);
    let m = Musculature::thesis(leg, thigh).unwrap();
    let mut solved = 0;
    for k in (0..501).step_by(25) {
        let (mu, p, t) = (&muscles[k], &paths[k], &torques[k]);
        let forces: Vec<f64> = MUSCLE_ORDER.iter().map(|n| f(mu, &format!("{n}_n"))).collect();
        for (i, n) in MUSCLE_ORDER.iter().enumerate() {
            let (lo, hi) = (m.strength.f_min_n[i], m.strength.f_max_n[i]);
            assert!(forces[i] >= lo - 1e-2 && forces[i] <= hi + 1e-2, "{n} {}", forces[i]);
            assert!((f(mu, &format!("{n}_f_over_f_max")) - forces[i] / hi).abs() < 1e-4);
        }
        if f(mu, "eq_5_9_solved") == 1.0 {
            solved += 1;
            let j = JointAngles {
                ankle: f(p, "ankle_deg").to_radians(),
                knee: f(p, "knee_deg").to_radians(),
                hip: f(p, "hip_deg").to_radians(),
            };
            let moments = m.problem(j).moments_nm(&forces);
            for (q, joint) in ["ankle", "knee", "hip"].iter().enumerate() {
                let active = f(t, &format!("{joint}_active_nm"));
                assert!(
                    (moments[q] - active).abs() < 0.02,
                    "t {k}: {joint} {} vs {active}",
                    moments[q]
                );
            }
        }
    }
    assert!(solved > 0);
    let arms = rows(&case.join("geometry/moment_arms.csv"));
    assert!(arms.iter().any(|r| r["muscle"] == "vasti" && r["joint"] == "knee"));
    assert!(case.join("geometry/patella.csv").exists() && case.join("geometry/geometry.toml").exists());
}

/// `predict --validate` without the cohort's outputs: still exit 0; validation.toml compares the
/// events with Table 4.2's sources (when found), says why the joint angles were not compared, and
/// checks the peak moments against the muscles' capacity; not marked synthetic.
#[test]
fn validate_reports_without_a_cohort() {
    let dir = tmp("validate");
    let none = dir.join("no_ingest");
    let (out, stdout) = predict_with(&dir, STUDY, 4, &[], &["--validate", "--ingest", none.to_str().unwrap()]);
    assert!(stdout.contains("validate:") && stdout.contains("note:"), "{stdout}");
    // the last line counts every check printed above it
    let (pass, fail) = (stdout.matches("[PASS]").count(), stdout.matches("[FAIL]").count());
    let last = stdout.trim_end().lines().last().unwrap_or("");
    assert!(
        last.starts_with(&format!("predict: checks: {pass} passed, {fail} failed")),
        "{last}"
    );
    let replayed = validate_replays(&out, &none);
    let replayed_last = replayed.trim_end().lines().last().unwrap_or("");
    assert_eq!(replayed_last.strip_prefix("validate: "), last.strip_prefix("predict: "));
    let v: toml::Table = std::fs::read_to_string(out.join("short/validation.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(v["synthetic_cohort"].as_bool(), Some(false));
    let case = &v["case"].as_array().unwrap()[0];
    assert!(case["rmse_not_computed"]
        .as_str()
        .unwrap()
        .contains("kinematics.parquet"));
    assert_eq!(case["check"].as_array().unwrap().len(), 3); // ankle, knee, hip capacity
    if let Some(events) = case.get("events").and_then(|e| e.as_array()) {
        assert_eq!(events.len(), 2); // Kralj et al. 1990 and the thesis experiment
    } else {
        assert!(case["events_not_found"].is_str());
    }
}

/// `sts-lab validate` on a copy of the predictions in `out` without their validation files, with
/// the ingest outputs `ingest`: it writes every file `predict --validate` wrote, byte for byte. Its
/// stdout.
fn validate_replays(out: &Path, ingest: &Path) -> String {
    let copy = out.with_file_name("replayed");
    let mut validation = Vec::new();
    for study in std::fs::read_dir(out).unwrap() {
        let study = study.unwrap().path();
        for f in std::fs::read_dir(&study).unwrap() {
            let f = f.unwrap().path();
            let to = copy.join(study.file_name().unwrap()).join(f.file_name().unwrap());
            if f.is_dir() {
                common::copy_tree(&f, &to);
            } else if !f.ends_with(sts_lab::io::MARKER) {
                validation.push(f.strip_prefix(out).unwrap().to_path_buf());
            }
        }
    }
    assert!(
        validation.len() == 2,
        "validation.toml and its provenance: {validation:?}"
    );
    let o = sts(&[
        "validate",
        "--predict",
        copy.to_str().unwrap(),
        "--ingest",
        ingest.to_str().unwrap(),
    ]);
    let stdout = common::ok(&o);
    for v in validation {
        assert!(
            std::fs::read(out.join(&v)).unwrap() == std::fs::read(copy.join(&v)).unwrap(),
            "{v:?} differs"
        );
    }
    stdout
}

/// Run `sts-lab predict` with `args`, expecting a user error (exit 1); its stderr.
fn predict_fails(args: &[&str]) -> String {
    let o = sts(&[&["predict"], args].concat());
    assert_eq!(o.status.code(), Some(1));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bad_studies_are_one_line_user_errors() {
    let dir = tmp("bad");
    let study = dir.join("empty.toml");
    std::fs::write(
        &study,
        STUDY.replace("[[case]]\nname = \"chair_46cm\"\nchair_height_m = 0.46\n", ""),
    )
    .unwrap();
    let out = dir.join("o");
    let err = predict_fails(&["--study", study.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(err.contains("empty.toml") && err.contains("[[case]]"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // the Chapter 4 study needs fit-buttocks' choice unless told to use Table 4.1
    let ch4 = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/studies/chapter4.toml");
    let none = dir.join("none");
    let err = predict_fails(&[
        "--study",
        ch4.to_str().unwrap(),
        "--buttocks",
        none.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("chosen.toml") && err.contains("--table-4-1"), "{err}");
}

/// A study's `[departures]` reach the model: the intermediate control points sit at 1/3 and 2/3
/// of the motion span, the sitting HAT is the fixed 0.10 rad, and summary.toml records both. An
/// unknown departure is a one-line error naming the study file and the key.
#[test]
fn study_departures_change_the_case_and_are_recorded() {
    let dir = tmp("departures");
    let text = format!("{STUDY}\n[departures]\nintermediate_shares = \"thirds\"\nsitting_hat = \"fixed\"\n");
    // the thesis cubic alone, so that the initial controls are its own
    let study = dir.join("study.toml");
    std::fs::write(&study, text).unwrap();
    let only_cubic = [
        ("max_degree", "max_degree = 3"),
        ("shares", "shares = []"),
        ("rise_spans_s", "rise_spans_s = []"),
    ];
    let exp = common::experiment_copy(&dir, &only_cubic);
    let o = dir.join("out");
    common::ok(&sts(&[
        "--quiet",
        "predict",
        "--study",
        study.to_str().unwrap(),
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        o.to_str().unwrap(),
    ]));
    let out = o.join("short/chair_46cm");
    let summary: toml::Table = std::fs::read_to_string(out.join("summary.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let d = summary["departures"].as_table().unwrap();
    assert_eq!(d["intermediate_shares"].as_str(), Some("thirds"));
    assert_eq!(d["sitting_hat"].as_str(), Some("fixed"));
    assert_eq!(d["seat_friction"].as_str(), Some("mu025"));
    assert_eq!(summary["sitting_hat_rad"].as_float(), Some(0.10));
    // the initial controls' intermediate times: 1/3 and 2/3 of the motion span [0.5, 4.5] s
    let controls = rows(&out.join("initial_controls.csv"));
    let times: std::collections::BTreeSet<String> = controls.iter().map(|r| r["t_s"].clone()).collect();
    for t in [0.5 + 4.0 / 3.0, 0.5 + 8.0 / 3.0] {
        assert!(
            times.iter().any(|x| (x.parse::<f64>().unwrap() - t).abs() < 1e-3),
            "{t} not in {times:?}"
        );
    }
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, format!("{STUDY}\n[departures]\nkappa = \"on\"\n")).unwrap();
    let err = predict_fails(&[
        "--study",
        bad.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert!(
        err.contains("bad.toml") && err.contains("kappa") && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// On the high chairs the predicted feet reaction starts changing at once (event1's rate above its
/// threshold on the sample after event0): the events are still found, event1 right after event0,
/// and the case has its duration (Chapter 3's 51 cm chair, and 56 cm with Table 4.1's
/// Mooney-Rivlin).
#[test]
fn the_high_chairs_have_their_events() {
    let study = r#"
name = "high"
title = "high chairs"
w_t_n2 = 1000.0
thesis_duration_s = 1.24
[buttocks]
source = "table_4_1"
model = "linear"
[[case]]
name = "chair_51cm"
chair_height_m = 0.51
"#;
    let mooney = STUDY.replace("chair_46cm", "chair_56cm").replace("0.46", "0.56");
    for (name, text, case) in [
        ("c51", study.to_string(), "high/chair_51cm"),
        ("c56", mooney, "short/chair_56cm"),
    ] {
        let dir = tmp(name);
        let (out, _) = predict_with(&dir, &text, 8, &["--quiet"], &[]);
        let summary: toml::Table = std::fs::read_to_string(out.join(case).join("summary.toml"))
            .unwrap()
            .parse()
            .unwrap();
        let times: Vec<f64> = summary["events"]["times_s"]
            .as_array()
            .unwrap_or_else(|| panic!("{case}: {:?}", summary["events"]))
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert!(times[1] > times[0] && times[1] - times[0] <= 0.011, "{case}: {times:?}");
        let duration = summary["duration_s"].as_float().unwrap();
        assert!(
            (duration - (times[5] - times[0])).abs() < 2e-3 && duration > 0.0,
            "{case}: {duration} s"
        );
    }
}
