//! The c3d.org sample files (the set the c3dio repository's tests hold): every one reads without a
//! panic or is refused with an error naming it, and ingests, or is rejected with a reason naming
//! it, in a lab folder of the C3D fixture's lab (the samples are gait, sports and hardware tests,
//! not sit-to-stand: none has the eight landmarks). The files small enough to commit are in
//! tests/fixtures/c3d_org/ (README.md there names their source); `STS_LAB_C3D_SAMPLES=DIR` runs
//! the same checks over every C3D file under DIR (`scripts/c3d-samples.sh DIR` fetches the set).

mod common;
use common::{fresh_dir, ingest_run};
use std::path::{Path, PathBuf};
use std::time::Instant;
use sts_lab::io::c3d::C3dTrial;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.c3d` file (any case) under `dir`, sorted.
fn c3d_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            c3d_files(&path, out);
        } else if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")) {
            out.push(path);
        }
    }
    out.sort();
}

/// The samples to check: `STS_LAB_C3D_SAMPLES`'s folder, or the committed ones.
fn samples() -> Vec<PathBuf> {
    let dir = std::env::var_os("STS_LAB_C3D_SAMPLES")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("tests/fixtures/c3d_org"));
    let mut files = Vec::new();
    c3d_files(&dir, &mut files);
    files
}

/// A lab folder of the C3D fixture's lab holding `sample` as its one trial, P05 T02.
fn lab_with(sample: &Path, name: &str) -> (common::Scratch, PathBuf) {
    let raw = fresh_dir("c3d_samples", name);
    std::fs::create_dir_all(raw.join("calibration")).unwrap();
    std::fs::create_dir_all(raw.join("P05")).unwrap();
    let lab = std::fs::read_to_string(root().join("tests/fixtures/c3d/lab.toml")).unwrap();
    std::fs::write(raw.join("lab.toml"), lab).unwrap();
    let data = root().join("raw_data/sample");
    std::fs::copy(data.join("participants.csv"), raw.join("participants.csv")).unwrap();
    for cal in ["OR6-7-4521.toml", "OR6-7-4522.toml"] {
        std::fs::copy(data.join("calibration").join(cal), raw.join("calibration").join(cal)).unwrap();
    }
    let trial = raw.join("P05/P05_T02.c3d");
    std::fs::copy(sample, &trial).unwrap();
    (raw, trial)
}

#[test]
fn every_sample_reads_and_ingests_or_is_refused_with_a_reason() {
    let files = samples();
    assert!(files.len() >= 10, "expected the c3d.org samples, found {}", files.len());
    for (k, f) in files.iter().enumerate() {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let t = Instant::now();
        let read =
            std::panic::catch_unwind(|| C3dTrial::read(f)).unwrap_or_else(|_| panic!("{name}: the reader panicked"));
        let said = match &read {
            Ok(c) => format!(
                "read: {} analog channels at {} Hz, {} platforms",
                c.analog.len(),
                c.analog_hz,
                c.platforms.len()
            ),
            Err(e) => {
                assert!(
                    e.to_string().contains(&name),
                    "{name}: the error names another file: {e}"
                );
                format!("refused: {e}")
            }
        };
        let (raw, trial) = lab_with(f, &format!("lab_{k}"));
        let out = fresh_dir("c3d_samples", &format!("out_{k}"));
        let ingested =
            std::panic::catch_unwind(|| ingest_run(&raw, &out)).unwrap_or_else(|_| panic!("{name}: ingest panicked"));
        let why = match ingested {
            Ok(s) => {
                let o = &s.outcomes[0];
                o.result.as_ref().err().map(|e| e.to_string()).unwrap_or_default()
            }
            Err(e) => e.to_string(),
        };
        let trial_name = trial.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            why.is_empty() || why.contains(&trial_name),
            "{name}: a rejection that does not name the trial's file: {why}"
        );
        eprintln!(
            "{name}: {said}; ingest: {} ({:.2} s)",
            if why.is_empty() { "accepted" } else { &why },
            t.elapsed().as_secs_f64()
        );
    }
}
