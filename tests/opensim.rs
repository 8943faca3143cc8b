//! The OpenSim export of a predicted case, checked by OpenSim itself (`scripts/opensim-check.sh`:
//! a venv with the `opensim` package, made on first use): the model's mass and centre of mass
//! equal the prediction's, and OpenSim's InverseDynamicsTool on the exported coordinates and
//! external loads gives torques.csv's net moments.

mod common;
use common::{fresh_dir, ok, sts};
use std::path::Path;

/// `scripts/opensim-check.sh EXPORT CASE`: its status and what it printed.
fn opensim_check(export: &Path, case: &Path) -> (bool, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/opensim-check.sh");
    let o = std::process::Command::new("bash")
        .arg(script)
        .arg(export)
        .arg(case)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

#[test]
fn opensim_reproduces_a_chapter_4_prediction() {
    let dir = fresh_dir("opensim", "chapter4");
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/studies/chapter4.toml");
    let pred = dir.join("predict");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    ok(&sts(&[
        "--quiet",
        "predict",
        "--study",
        &s(&study),
        "--table-4-1",
        "--out",
        &s(&pred),
    ]));
    let case = pred.join("chapter4/chair_46cm");
    let export = dir.join("opensim");
    let printed = ok(&sts(&["export", "opensim", &s(&case), "--out", &s(&export)]));
    assert!(
        printed.contains("model.osim") && printed.contains("external_loads.xml"),
        "{printed}"
    );
    let (passed, text) = opensim_check(&export, &case);
    let verdicts: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("[PASS]") || l.starts_with("[FAIL]"))
        .collect();
    println!("{}", verdicts.join("\n"));
    assert!(
        passed && verdicts.len() == 3 && verdicts.iter().all(|l| l.starts_with("[PASS]")),
        "{text}"
    );

    // the check sees a wrong model: a kilogram more in the HAT moves the mass, the centre of mass
    // and the moments
    let bad = dir.join("opensim_bad");
    common::copy_tree(&export, &bad);
    let osim = std::fs::read_to_string(bad.join("model.osim")).unwrap();
    let hat = osim.find("<Body name=\"hat\">").unwrap();
    let at = hat + osim[hat..].find("<mass>").unwrap() + "<mass>".len();
    let end = at + osim[at..].find('<').unwrap();
    let heavier = format!("{}", osim[at..end].parse::<f64>().unwrap() + 1.0);
    std::fs::write(
        bad.join("model.osim"),
        format!("{}{heavier}{}", &osim[..at], &osim[end..]),
    )
    .unwrap();
    let (passed, text) = opensim_check(&bad, &case);
    assert!(!passed && text.matches("[FAIL]").count() == 3, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
