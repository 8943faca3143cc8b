//! The OpenSim export of a predicted case, checked by OpenSim itself (`scripts/opensim-check.sh`:
//! a venv with the `opensim` package, made on first use): the model's mass and centre of mass
//! equal the prediction's, and OpenSim's InverseDynamicsTool on the exported coordinates and
//! external loads gives torques.csv's net moments.

mod common;
use common::{fresh_dir, ok, sts};
use std::path::Path;

/// `scripts/opensim-check.sh [--trials] EXPORT CASE_OR_RAW`: its status and what it printed.
fn opensim_check(mode: &[&str], export: &Path, other: &Path) -> (bool, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/opensim-check.sh");
    let o = std::process::Command::new("bash")
        .arg(script)
        .args(mode)
        .arg(export)
        .arg(other)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

/// The check passes with exactly `count` verdicts, every one `[PASS]`; the verdicts are printed.
fn assert_all_pass(mode: &[&str], export: &Path, other: &Path, count: usize) {
    let (passed, text) = opensim_check(mode, export, other);
    let verdicts: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("[PASS]") || l.starts_with("[FAIL]"))
        .collect();
    println!("{}", verdicts.join("\n"));
    assert!(
        passed && verdicts.len() == count && verdicts.iter().all(|l| l.starts_with("[PASS]")),
        "{text}"
    );
}

/// `study` (experiments/studies/<study>.toml) predicted on Table 4.1's buttocks into `dir` and its
/// 46 cm case exported: (case folder, export folder).
fn predicted_and_exported(dir: &Path, study: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/studies/{study}.toml"));
    let pred = dir.join("predict");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    ok(&sts(&[
        "--quiet",
        "predict",
        "--study",
        &s(&file),
        "--table-4-1",
        "--out",
        &s(&pred),
    ]));
    let case = pred.join(study).join("chair_46cm");
    let export = dir.join("opensim");
    let printed = ok(&sts(&["export", "opensim", &s(&case), "--out", &s(&export)]));
    assert!(
        printed.contains("model.osim") && printed.contains("external_loads.xml"),
        "{printed}"
    );
    (case, export)
}

/// The first number after `tag` (searching from `from`) in the file at `path`, replaced by
/// `change` of it.
fn edit_number(path: &Path, from: &str, tag: &str, change: impl Fn(f64) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find(from).unwrap();
    let at = start + text[start..].find(tag).unwrap() + tag.len();
    let end = at + text[at..].find([' ', '<']).unwrap();
    let changed = change(text[at..end].parse::<f64>().unwrap());
    std::fs::write(path, format!("{}{changed}{}", &text[..at], &text[end..])).unwrap();
}

#[test]
fn opensim_reproduces_a_chapter_4_prediction() {
    if !common::real_component("opensim") {
        return;
    }
    let dir = fresh_dir("opensim", "chapter4");
    let (case, export) = predicted_and_exported(&dir, "chapter4");
    assert_all_pass(&[], &export, &case, 3);

    // the check sees a wrong model: a kilogram more in the HAT moves the mass, the centre of mass
    // and the moments
    let bad = dir.join("opensim_bad");
    common::copy_tree(&export, &bad);
    edit_number(&bad.join("model.osim"), "<Body name=\"hat\">", "<mass>", |m| {
        format!("{}", m + 1.0)
    });
    let (passed, text) = opensim_check(&[], &bad, &case);
    assert!(!passed && text.matches("[FAIL]").count() == 3, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A Chapter 5 export carries the ten muscles: OpenSim's path lengths equal sts-lab's (the
/// quadriceps at the sitting sample, where their patella cylinder is placed), besides the mass,
/// the centre of mass and the moments.
#[test]
fn opensim_reproduces_the_chapter_5_muscles() {
    if !common::real_component("opensim") {
        return;
    }
    let dir = fresh_dir("opensim", "chapter5");
    let (case, export) = predicted_and_exported(&dir, "chapter5");
    assert_all_pass(&[], &export, &case, 3 + 10);
    // the check sees a wrong path: the hamstrings' origin 1 cm further back
    let bad = dir.join("opensim_bad");
    common::copy_tree(&export, &bad);
    edit_number(
        &bad.join("model.osim"),
        "<PathPoint name=\"hamstrings_point1\">",
        "<location>",
        |x| format!("{}", x - 0.01),
    );
    let (passed, text) = opensim_check(&[], &bad, &case);
    assert!(!passed && text.contains("[FAIL] hamstrings path length"), "{text}");
    assert_eq!(text.matches("[FAIL]").count(), 1, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed sample's trials exported as markers and external loads: OpenSim reads every
/// trial's eight landmarks and both loads, and the loads weigh each participant (participants.csv's
/// mass) when standing and when sitting.
#[test]
fn opensim_reads_the_ingested_trials() {
    if !common::real_component("opensim") {
        return;
    }
    let dir = fresh_dir("opensim", "trials");
    let raw = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let out = dir.join("trials");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let printed = ok(&sts(&[
        "--quiet",
        "export",
        "opensim",
        "--ingest",
        "--raw",
        &s(&raw),
        "--out",
        &s(&out),
    ]));
    assert!(printed.is_empty(), "{printed}");
    assert_all_pass(&["--trials"], &out, &raw, 4);
    // the check sees loads that do not weigh the participant: the feet's vertical force halved
    let t = out.join("P05_T01_external_loads.mot");
    let text = std::fs::read_to_string(&t).unwrap();
    let header = text.lines().position(|l| l.starts_with("time")).unwrap();
    let column = text
        .lines()
        .nth(header)
        .unwrap()
        .split('\t')
        .position(|c| c == "feet_force_vy")
        .unwrap();
    let halved: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k <= header {
                return l.to_string();
            }
            let mut cells: Vec<String> = l.split('\t').map(String::from).collect();
            cells[column] = (cells[column].parse::<f64>().unwrap() / 2.0).to_string();
            cells.join("\t")
        })
        .collect();
    std::fs::write(&t, halved.join("\n") + "\n").unwrap();
    let (passed, text) = opensim_check(&["--trials"], &out, &raw);
    assert!(!passed && text.contains("[FAIL] P05_T01"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
