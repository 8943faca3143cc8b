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
