//! Faults around ingest's outputs: a run killed at any moment leaves the complete outputs of one
//! run (never a mix, never half files) and the next run completes and cleans up; a second run on
//! the same folder is refused while the first holds it; an unwritable output folder is an error
//! before any work.

mod common;
use common::{fresh_dir, sts};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The output files of an ingest run, name → bytes.
fn outputs(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn ingest_args<'a>(raw: &'a str, out: &'a str, cutoff: &'a str) -> Vec<&'a str> {
    vec!["ingest", raw, "--out", out, "--quiet", "--cutoff-hz", cutoff]
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
}

/// Entries beside `target` that a run leaves only while it runs (staging, lock, set-aside).
fn leftovers(target: &Path) -> Vec<String> {
    let name = target.file_name().unwrap().to_string_lossy().to_string();
    std::fs::read_dir(target.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|f| f.starts_with(&format!(".{name}.")))
        .collect()
}

/// Kill the run `args` (whose outputs go to `target`) after each of `delays_ms`, with `target` first
/// holding `old_dir`'s outputs: each time `target` holds exactly the old or the new (`new_dir`)
/// outputs; then a full run completes and leaves nothing of the killed ones.
fn killed_runs_leave_one_runs_outputs(args: &[&str], target: &Path, old_dir: &Path, new_dir: &Path, delays_ms: &[u64]) {
    let (old, new) = (outputs(old_dir), outputs(new_dir));
    let mut seen_new = false;
    for &delay_ms in delays_ms {
        copy_dir(old_dir, target);
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
            .args(args)
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL
        child.wait().unwrap();
        let got = outputs(target);
        assert!(
            got == old || got == new,
            "{args:?} killed after {delay_ms} ms: a mix of two runs' outputs"
        );
        seen_new |= got == new;
    }
    let o = sts(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(outputs(target), new);
    assert_eq!(leftovers(target), Vec::<String>::new());
    eprintln!("{args:?}: a kill found the new outputs in place at least once: {seen_new}");
}

#[test]
fn a_killed_ingest_leaves_one_runs_complete_outputs() {
    let dir = fresh_dir("faults", "kill");
    let raw = dir.join("raw");
    let o = sts(&["synth", "--trials", "2", "--quiet", "--out", raw.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (old_dir, new_dir, target) = (dir.join("old"), dir.join("new"), dir.join("out").join("ingest"));
    let r = raw.to_str().unwrap();
    for (d, cutoff) in [(&old_dir, "6"), (&new_dir, "5")] {
        let o = sts(&ingest_args(r, d.to_str().unwrap(), cutoff));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_ne!(outputs(&old_dir)["trials.csv"], outputs(&new_dir)["trials.csv"]);
    let args = ingest_args(r, target.to_str().unwrap(), "5");
    killed_runs_leave_one_runs_outputs(
        &args,
        &target,
        &old_dir,
        &new_dir,
        &[20, 80, 160, 240, 320, 400, 500, 650, 800, 1000],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// fit-buttocks killed at any moment: the previous fit or the new one, complete.
#[test]
fn a_killed_fit_leaves_one_runs_complete_outputs() {
    let dir = fresh_dir("faults", "killfit");
    std::fs::create_dir_all(&dir).unwrap();
    let ingest = common::ingested(&dir);
    let exp = common::experiment_copy(&dir, &[("bootstrap_seed", "bootstrap_seed = 7")]);
    let (old_dir, new_dir, target) = (dir.join("old"), dir.join("new"), dir.join("out").join("buttocks"));
    let o = common::fit(&ingest, &old_dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = exp.to_str().unwrap();
    let o = common::fit_with(&ingest, &new_dir, &["--experiment", e]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(outputs(&old_dir)["fits.toml"], outputs(&new_dir)["fits.toml"]);
    let (i, t) = (ingest.to_str().unwrap(), target.to_str().unwrap());
    let args = ["fit-buttocks", "--ingest", i, "--out", t, "--experiment", e, "--quiet"];
    killed_runs_leave_one_runs_outputs(&args, &target, &old_dir, &new_dir, &[30, 120, 300, 600, 1000, 1500]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_run_on_the_same_folder_is_refused() {
    let dir = fresh_dir("faults", "lock");
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let target = dir.join("ingest");
    std::fs::create_dir_all(&dir).unwrap();
    // a lock held by a running process (this test)
    let lock = dir.join(".ingest.lock");
    std::fs::write(&lock, std::process::id().to_string()).unwrap();
    let o = sts(&ingest_args(sample.to_str().unwrap(), target.to_str().unwrap(), "6"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("in use") && err.contains(".ingest.lock") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!target.exists(), "a refused run writes nothing");
    // a lock left by a process that has ended is taken over
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    std::fs::write(&lock, pid.to_string()).unwrap();
    let o = sts(&ingest_args(sample.to_str().unwrap(), target.to_str().unwrap(), "6"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(target.join("trials.csv").exists() && !lock.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_output_folder_is_an_error_before_any_work() {
    let dir = fresh_dir("faults", "unwritable");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    for out in [file.join("ingest"), file.clone()] {
        let o = sts(&["ingest", sample.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("a_file") && err.contains("folder"), "{err}");
        assert!(
            String::from_utf8_lossy(&o.stdout).is_empty(),
            "no work before the error"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
