//! Faults around the stages' outputs (synth, ingest, fit-buttocks, predict, report): a run killed at any moment leaves the complete outputs of one
//! run (never a mix, never half files) and the next run completes and cleans up; a second run on
//! the same folder is refused while the first holds it; an unwritable output folder is an error
//! before any work.

mod common;
use common::{files_under as outputs, fresh_dir, sts};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn ingest_args<'a>(raw: &'a str, out: &'a str, cutoff: &'a str) -> Vec<&'a str> {
    vec!["ingest", raw, "--out", out, "--quiet", "--cutoff-hz", cutoff]
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            copy_dir(&p, &to.join(p.file_name().unwrap()));
        } else {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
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

/// Start the run `args` (whose outputs go to `target`) and kill it (SIGKILL) once `moment` says so
/// of its staging folder (`.target.staging-PID`: whether it exists, and whether it existed
/// before), polled every millisecond; whether the run was still running when killed.
fn kill_at(args: &[&str], target: &Path, moment: fn(bool, bool) -> bool) -> bool {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(args)
        .spawn()
        .unwrap();
    let name = target.file_name().unwrap().to_string_lossy().to_string();
    let staging = target.with_file_name(format!(".{name}.staging-{}", child.id()));
    let mut seen = false;
    let start = std::time::Instant::now();
    let landed = loop {
        let exists = staging.exists();
        if moment(exists, seen) {
            break child.try_wait().unwrap().is_none() && child.kill().is_ok();
        }
        seen |= exists;
        if child.try_wait().unwrap().is_some() || start.elapsed() > Duration::from_secs(300) {
            break false;
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let _ = child.kill();
    child.wait().unwrap();
    landed
}

/// Kill the run `args` (whose outputs go to `target`, first holding `old_dir`'s) while it writes its
/// staging folder, then just after it put the staging folder in place (retried until a kill lands
/// on a running process), then after each of `delays_ms`: a kill before the commit leaves the old
/// outputs, one after it the new (`new_dir`), any other exactly one of the two; then a full run
/// completes and leaves nothing of the killed ones.
fn killed_runs_leave_one_runs_outputs(args: &[&str], target: &Path, old_dir: &Path, new_dir: &Path, delays_ms: &[u64]) {
    let (old, new) = (outputs(old_dir), outputs(new_dir));
    copy_dir(old_dir, target);
    assert!(
        kill_at(args, target, |exists, _| exists),
        "{args:?}: no kill landed before the commit"
    );
    assert!(
        outputs(target) == old,
        "{args:?} killed before its commit: not the old outputs"
    );
    let after = (0..10).any(|_| {
        copy_dir(old_dir, target);
        kill_at(args, target, |exists, seen| seen && !exists)
    });
    assert!(after, "{args:?}: no kill landed after the commit in 10 runs");
    assert!(
        outputs(target) == new,
        "{args:?} killed after its commit: not the new outputs"
    );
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
    }
    let o = sts(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(outputs(target), new);
    assert_eq!(leftovers(target), Vec::<String>::new());
}

/// A folder holding what a lab keeps beside synth's cohort (a README, a sample), then synth's
/// cohort of `seed` written into it.
fn synth_into(dir: &Path, seed: &str) -> Vec<String> {
    std::fs::create_dir_all(dir.join("sample")).unwrap();
    std::fs::write(dir.join("README.md"), "the lab's own notes\n").unwrap();
    std::fs::write(dir.join("sample").join("kept.csv"), "a,b\n1,2\n").unwrap();
    let d = dir.to_str().unwrap();
    ["synth", "--out", d, "--trials", "1", "--seed", seed, "--quiet"]
        .map(String::from)
        .to_vec()
}

/// synth killed at any moment: its folder holds the previous cohort or the new one, complete, and
/// what the lab keeps beside the cohort stays.
#[test]
fn a_killed_synth_leaves_one_runs_complete_cohort() {
    let dir = fresh_dir("faults", "killsynth");
    let (old_dir, new_dir, target) = (dir.join("old"), dir.join("new"), dir.join("raw"));
    for (d, seed) in [(&old_dir, "3"), (&new_dir, "4")] {
        let args = synth_into(d, seed);
        let o = sts(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let new = outputs(&new_dir);
    assert_ne!(outputs(&old_dir)["_truth/trials.csv"], new["_truth/trials.csv"]);
    assert_eq!(new["README.md"], b"the lab's own notes\n");
    assert!(new.contains_key("sample/kept.csv") && new.contains_key("lab.toml"));
    let args = synth_into(&target, "4");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    killed_runs_leave_one_runs_outputs(&args, &target, &old_dir, &new_dir, &[50, 300, 700, 1200, 2000]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// synth refuses a folder holding a lab's own exports, before writing anything.
#[test]
fn synth_never_replaces_a_labs_own_data() {
    let dir = fresh_dir("faults", "synthlab");
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let lab = dir.join("lab");
    copy_dir(&sample, &lab);
    let toml = std::fs::read_to_string(lab.join("lab.toml")).unwrap();
    std::fs::write(
        lab.join("lab.toml"),
        toml.replace("synthetic = true", "synthetic = false"),
    )
    .unwrap();
    let before = outputs(&lab);
    let o = sts(&["synth", "--out", lab.to_str().unwrap(), "--trials", "1", "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("lab.toml") && err.contains("never replaces"), "{err}");
    assert_eq!(outputs(&lab), before, "a refused synth leaves the folder as it was");
    assert_eq!(leftovers(&lab), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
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

/// A one-case torque-driven study of Table 4.1 linear buttocks from a chair of `chair_m`.
fn one_case_study(chair_m: f64) -> String {
    format!(
        "name = \"kill\"\ntitle = \"t\"\nw_t_n2 = 1300.0\nthesis_duration_s = 1.55\n[buttocks]\nsource = \"table_4_1\"\nmodel = \"linear\"\n[[case]]\nname = \"chair\"\nchair_height_m = {chair_m}\n"
    )
}

/// predict killed at any moment: the study folder holds the previous prediction or the new one.
#[test]
fn a_killed_prediction_leaves_one_runs_complete_outputs() {
    let dir = fresh_dir("faults", "killpredict");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |chair_m: f64, out: &Path| {
        let study = dir.join(format!("study_{chair_m}.toml"));
        std::fs::write(&study, one_case_study(chair_m)).unwrap();
        let (s, o) = (study.to_str().unwrap().to_string(), out.to_str().unwrap().to_string());
        ["predict", "--study", &s, "--out", &o, "--table-4-1", "--quiet"].map(String::from)
    };
    let (old_dir, new_dir, target) = (dir.join("old"), dir.join("new"), dir.join("out"));
    for (chair_m, out) in [(0.46, &old_dir), (0.50, &new_dir)] {
        let args = run(chair_m, out);
        let o = sts(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let args = run(0.50, &target);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let study = |d: &Path| d.join("kill");
    killed_runs_leave_one_runs_outputs(
        &args,
        &study(&target),
        &study(&old_dir),
        &study(&new_dir),
        &[200, 2000, 6000],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// report killed at any moment: the report folder holds the previous report or the new one.
#[test]
fn a_killed_report_leaves_one_runs_complete_outputs() {
    let dir = fresh_dir("faults", "killreport");
    std::fs::create_dir_all(&dir).unwrap();
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let (s, old_a, new_a) = (sample.to_str().unwrap(), dir.join("a"), dir.join("b"));
    for (analysis, cutoff) in [(&old_a, "6"), (&new_a, "4")] {
        let out = analysis.join("ingest");
        let o = sts(&ingest_args(s, out.to_str().unwrap(), cutoff));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let report = |analysis: &Path, out: &Path| {
        let (a, o) = (
            analysis.to_str().unwrap().to_string(),
            out.to_str().unwrap().to_string(),
        );
        ["report", "--analysis", &a, "--out", &o, "--quiet"].map(String::from)
    };
    let (old_dir, new_dir, target) = (dir.join("old"), dir.join("new"), dir.join("reports"));
    for (analysis, out) in [(&old_a, &old_dir), (&new_a, &new_dir)] {
        let args = report(analysis, out);
        let o = sts(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_ne!(outputs(&old_dir)["index.html"], outputs(&new_dir)["index.html"]);
    let args = report(&new_a, &target);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    killed_runs_leave_one_runs_outputs(&args, &target, &old_dir, &new_dir, &[10, 50, 120, 250, 400]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_run_on_the_same_folder_is_refused() {
    let dir = fresh_dir("faults", "lock");
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let target = dir.join("ingest");
    std::fs::create_dir_all(&dir).unwrap();
    // a lock held by a running process (this test) of this host
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    let host = host.trim();
    let lock = dir.join(".ingest.lock");
    std::fs::write(&lock, format!("{host} {}", std::process::id())).unwrap();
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
    // on a folder shared between a cluster's nodes, another node's lock cannot be known dead
    std::fs::write(&lock, format!("node-b {pid}")).unwrap();
    let o = sts(&ingest_args(sample.to_str().unwrap(), target.to_str().unwrap(), "6"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("in use") && err.contains("on node-b"),
        "{err}"
    );
    std::fs::write(&lock, format!("{host} {pid}")).unwrap();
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
