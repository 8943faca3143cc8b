//! End-to-end: `sts-lab predict` on a one-case study (Table 4.1 Mooney-Rivlin buttocks, 46 cm chair,
//! degrees 3-5 to keep the test short): the outputs of DESIGN §6, a feasible motion, the quiet
//! phases against body weight, determinism, and bad input as one-line user errors.

mod common;
use common::{assert_same_files, experiment_copy, f, fresh_dir, rows, sts};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = fresh_dir("predict", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const STUDY: &str = r#"
name = "short"
title = "one case"
w_t_n2 = 1300.0
thesis_duration_s = 1.55
[buttocks]
source = "table_4_1"
model = "mooney_rivlin"
[[case]]
name = "chair_46cm"
chair_height_m = 0.46
"#;

/// Run the short study into `dir`/out; the case folder.
fn predict(dir: &Path) -> PathBuf {
    let study = dir.join("study.toml");
    std::fs::write(&study, STUDY).unwrap();
    let exp = experiment_copy(dir, &[("max_degree", "max_degree = 5")]);
    let out = dir.join("out");
    let o = sts(&[
        "--quiet",
        "predict",
        "--study",
        study.to_str().unwrap(),
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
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
    // knee flexion = φ_leg − φ_thigh (DESIGN §6), in degrees
    let r = &paths[100];
    let knee = (f(r, "phi_leg_rad") - f(r, "phi_thigh_rad")).to_degrees();
    assert!((knee - f(r, "knee_deg")).abs() < 1e-3);
    let torques = rows(&case.join("torques.csv"));
    let t = &torques[250];
    assert!((f(t, "knee_net_nm") - f(t, "knee_passive_nm") - f(t, "knee_active_nm")).abs() < 1e-3);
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
    // determinism: a second run writes the same motion
    let again = predict(&tmp("again"));
    assert_same_files(&case, &again, &["paths.csv", "torques.csv", "reactions.csv"]);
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
