//! Helpers shared by the end-to-end tests.
#![allow(dead_code)] // each test binary uses its own subset

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A test's scratch directory: removed when it goes out of scope, unless the test is panicking
/// (then it stays for a look at what the failing run wrote).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh (removed, not created) scratch directory for test binary `binary`, case `name`.
pub fn fresh_dir(binary: &str, name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("sts_lab_{binary}_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    Scratch(d)
}

/// Run the sts-lab binary with `args`.
pub fn sts(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(args)
        .output()
        .expect("sts-lab runs")
}

/// Run the sts-lab binary with `args` and the environment variables `env`.
pub fn sts_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("sts-lab runs")
}

/// Ingest the committed sample into `dir`/ingest.
pub fn ingested(dir: &Path) -> PathBuf {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let out = dir.join("ingest");
    let o = sts(&[
        "ingest",
        sample.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// `sts-lab fit-buttocks` on the ingest outputs `ingest`, written to `out`.
pub fn fit(ingest: &Path, out: &Path) -> std::process::Output {
    fit_with(ingest, out, &[])
}

/// `sts-lab fit-buttocks` on `ingest` into `out`, with the further arguments `more`.
pub fn fit_with(ingest: &Path, out: &Path, more: &[&str]) -> std::process::Output {
    let mut args = vec![
        "fit-buttocks",
        "--ingest",
        ingest.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend(more);
    sts(&args)
}

/// `sts_lab::stages::ingest::run` on `raw` into `out` with the default processing, quietly.
pub fn ingest_run(raw: &Path, out: &Path) -> sts_lab::Result<sts_lab::stages::ingest::IngestSummary> {
    sts_lab::stages::ingest::run(&sts_lab::stages::ingest::IngestOptions {
        raw: raw.to_path_buf(),
        out: out.to_path_buf(),
        config: Default::default(),
        force: false,
        quiet: true,
    })
}

/// Files `names` are byte-identical under `a` and `b` (determinism: two runs of a stage).
pub fn assert_same_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        assert_eq!(
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
            "{name} differs between runs"
        );
    }
}

/// A copy of the folder `from` (and everything in it) at `to`.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_tree(&p, &target);
        } else {
            std::fs::copy(&p, target).unwrap();
        }
    }
}

/// Every row of a CSV file as column name -> cell.
pub fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| h.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect())
        .collect()
}

/// A cell as a number (panics with the column and cell).
pub fn f(r: &BTreeMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k}: '{}'", r[k]))
}

/// A copy of the project's default experiment (with its participants, lab and calibrations) under
/// `dir`/experiments, each line of default.toml starting with a key of `replace` swapped for the
/// given line; the path of the copied default.toml.
pub fn experiment_copy(dir: &Path, replace: &[(&str, &str)]) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let exp = dir.join("experiments");
    for rel in [
        "default.toml",
        "participants.csv",
        "lab/lab.toml",
        "lab/calibration/OR6-7-4521.toml",
        "lab/calibration/OR6-7-4522.toml",
    ] {
        std::fs::create_dir_all(exp.join(rel).parent().unwrap()).unwrap();
        std::fs::copy(src.join(rel), exp.join(rel)).unwrap();
    }
    let file = exp.join("default.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let edited: Vec<&str> = text
        .lines()
        .map(|l| replace.iter().find(|(k, _)| l.starts_with(k)).map_or(l, |(_, v)| v))
        .collect();
    std::fs::write(&file, edited.join("\n")).unwrap();
    file
}

/// A one-case study (Table 4.1 Mooney-Rivlin buttocks, 46 cm chair) named "short".
pub const STUDY: &str = r#"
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

/// `sts-lab <leading> predict --study ... --experiment ... --out dir/out <trailing>` on
/// `study_text` with degrees up to `max_degree`, expecting success: the output folder and stdout.
pub fn predict_with(
    dir: &Path,
    study_text: &str,
    max_degree: usize,
    leading: &[&str],
    trailing: &[&str],
) -> (PathBuf, String) {
    let study = dir.join("study.toml");
    std::fs::write(&study, study_text).unwrap();
    let degree = format!("max_degree = {max_degree}");
    let exp = experiment_copy(dir, &[("max_degree", degree.as_str())]);
    let out = dir.join("out");
    let mut args: Vec<&str> = leading.to_vec();
    let (study, exp, out_s) = (study.to_str().unwrap(), exp.to_str().unwrap(), out.to_str().unwrap());
    args.extend(["predict", "--study", study, "--experiment", exp, "--out", out_s]);
    args.extend(trailing);
    let o = sts(&args);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    (out.clone(), String::from_utf8_lossy(&o.stdout).to_string())
}

/// The output of a run that must succeed, as text (stderr shown when it fails).
pub fn ok(o: &std::process::Output) -> String {
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// `sts-lab sweep FILE --out OUT` on Table 4.1's buttocks without a cohort, with `more` options.
pub fn sweep(file: &Path, out: &Path, more: &[&str]) -> std::process::Output {
    sweep_env(file, out, more, &[])
}

/// [`sweep`] with the environment variables `env`.
pub fn sweep_env(file: &Path, out: &Path, more: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut args = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--table-4-1",
        "--ingest",
        "/nonexistent",
    ];
    args.extend(more);
    sts_env(&args, env)
}

/// The environment variable that enables the tests of real components (`slurm`, `chromium`,
/// `opensim`, comma-separated, or `all`). They install Debian or pip packages and start daemons
/// (each into a temporary folder or `target/`), so a plain `cargo test` leaves them out.
pub const REAL_COMPONENTS: &str = "STS_LAB_REAL_COMPONENTS";

/// Whether the tests of the real component `name` run; when they do not, a line says that they
/// were skipped and how to enable them.
pub fn real_component(name: &str) -> bool {
    let enabled = std::env::var(REAL_COMPONENTS).unwrap_or_default();
    let on = enabled.split(',').any(|c| c.trim() == name || c.trim() == "all");
    if !on {
        eprintln!("skipped: the {name} test needs {REAL_COMPONENTS}={name} (or =all, as .ci/run sets; as root)");
    }
    on
}

/// The files under `dir` (recursively), relative path → bytes.
pub fn files_under(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().to_string_lossy().to_string();
                out.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
