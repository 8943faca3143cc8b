//! The command line: help, exit codes, one-line errors.

use std::process::Command;

fn sts() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sts-lab"))
}

#[test]
fn help_for_every_subcommand() {
    for sub in [
        "synth",
        "ingest",
        "fit-buttocks",
        "predict",
        "all",
        "bench",
        "departures",
        "validate",
        "sweep",
        "report",
        "export",
    ] {
        let out = sts().args([sub, "--help"]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{sub}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"), "{sub}");
    }
}

#[test]
fn user_errors_exit_1_with_one_line() {
    let out = sts().args(["synth", "--trials", "many", "/tmp/x"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = sts().args(["synth"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("output directory"));
    let out = sts()
        .args(["synth", "/tmp/sts_lab_cli_none", "--participants", "/nonexistent/p.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/p.csv"));
}

#[test]
fn docs_departures_md_is_the_registry() {
    let out = sts().args(["departures", "--markdown"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/departures.md")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        docs,
        "docs/departures.md is stale: regenerate it with `sts-lab departures --markdown > docs/departures.md`"
    );
}

/// docs/performance.md is `sts-lab bench --markdown`'s output: its header and table columns are
/// the generator's (its figures are measurements, so only the form is compared).
#[test]
fn docs_performance_md_is_generated() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/performance.md")).unwrap();
    let c = sts_lab::stages::bench::BenchContext {
        date: String::new(),
        commit: String::new(),
        cores: 0,
        version: String::new(),
    };
    let empty = sts_lab::stages::bench::markdown(&[], &c, "sts-lab bench");
    assert!(
        docs.starts_with("# Performance\n\nMeasured by `sts-lab bench` on 20"),
        "{docs}"
    );
    let header = empty.lines().find(|l| l.starts_with("| what")).unwrap();
    assert!(
        docs.lines().any(|l| l == header),
        "regenerate with `sts-lab bench --markdown > docs/performance.md`"
    );
    assert!(
        docs.lines().filter(|l| l.starts_with("| predict: ")).count() >= 2,
        "{docs}"
    );
}

/// Errors that say what to do next: per command line, the strings its one-line error must hold.
/// Each runs in an empty folder, so nothing of a previous run is found.
#[test]
fn errors_say_what_to_do_next() {
    let empty = std::env::temp_dir().join(format!("sts_lab_cli_next_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&empty);
    std::fs::create_dir_all(&empty).unwrap();
    let bad_lab = empty.join("raw");
    std::fs::create_dir_all(&bad_lab).unwrap();
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample/lab.toml");
    let lab = std::fs::read_to_string(sample).unwrap();
    std::fs::write(
        bad_lab.join("lab.toml"),
        lab.replace("analog_hz = 2048.0", "analog_hz = fast"),
    )
    .unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["fit-buttocks"],
            &["analysis/ingest/seat_contact.csv", "run `sts-lab ingest RAW` first"],
        ),
        (
            &["ingest", "/nonexistent"],
            &["/nonexistent", "expected the lab's export folder (lab.toml"],
        ),
        (&["report"], &["nothing to draw", "run `sts-lab ingest RAW`"]),
        (
            &["validate"],
            &[
                "analysis/predict",
                "<study>/<case>/case.toml",
                "run `sts-lab predict` first",
            ],
        ),
        (
            &["all", "--root", "/nonexistent/x"],
            &["--root", "parent folder does not exist"],
        ),
        (
            &["predict", "--study", "chapter9"],
            &["chapter9", "one of chapter3, chapter4, chapter5"],
        ),
        (&["ingest", "raw"], &["raw/lab.toml:", "[streams] analog_hz:"]),
        (
            &["export", "opensim", "analysis/predict/chapter4/chair_46cm"],
            &[
                "analysis/predict/chapter4/chair_46cm/case.toml",
                "run `sts-lab predict`",
            ],
        ),
    ];
    for (args, parts) in cases {
        let out = sts().args(*args).current_dir(&empty).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        for p in *parts {
            assert!(err.contains(p), "{args:?}: {p:?} not in {err}");
        }
    }
    let left: Vec<_> = std::fs::read_dir(&empty)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["raw"], "a refused command writes nothing");
    let _ = std::fs::remove_dir_all(&empty);
}
