//! A user's files are never at risk: every stage refuses an output folder that is, holds or lies
//! inside one of its inputs, the current folder or the home folder, before any work and with one
//! line; a folder sts-lab did not write is replaced only with `--force`; a path read from a file
//! cannot make a stage write outside its output folder.

mod common;
use common::{copy_tree, files_under, fresh_dir, ingested, ok, sts, Scratch};
use std::path::{Path, PathBuf};

/// `sts-lab args` run in `cwd` exits 1 with one line holding `says`, and leaves `kept` as it was.
fn refused(cwd: &Path, args: &[&str], says: &str, kept: &Path) {
    let before = files_under(kept);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.contains("refused as an output folder") && err.contains(says),
        "{args:?}: {err}"
    );
    assert!(
        files_under(kept) == before,
        "{args:?}: a refused run changed {}",
        kept.display()
    );
}

/// A project folder: the committed sample as `raw/`, its ingest in `analysis/ingest`, fitted
/// buttocks in `analysis/buttocks`, a one-case study and a one-case sweep file.
fn project(name: &str) -> Scratch {
    let dir = fresh_dir("safety", name);
    copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample"),
        &dir.join("raw"),
    );
    let analysis = dir.join("analysis");
    let ingest = ingested(&analysis);
    assert!(common::fit(&ingest, &analysis.join("buttocks")).status.success());
    std::fs::write(dir.join("study.toml"), common::STUDY).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "name = \"one\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46]\n",
    )
    .unwrap();
    dir
}

#[test]
fn no_stage_writes_over_its_inputs_the_current_folder_or_home() {
    let dir = project("inputs");
    let d = dir.as_path();
    let here = d.to_str().unwrap();
    let home = std::env::var("HOME").unwrap_or_else(|_| "/root".into());
    // (arguments, what the refusal names, the folder that must stay as it was)
    let cases: Vec<(Vec<&str>, &str, PathBuf)> = vec![
        (
            vec!["ingest", "raw", "--out", "raw"],
            "it is the input raw",
            d.join("raw"),
        ),
        (
            vec!["ingest", "raw", "--out", "raw/P05"],
            "inside the input raw",
            d.join("raw"),
        ),
        (
            vec!["ingest", "raw", "--out", "."],
            "the current folder",
            d.to_path_buf(),
        ),
        (
            vec!["ingest", "raw", "--out", here],
            "the current folder",
            d.to_path_buf(),
        ),
        (
            vec!["ingest", "raw", "--out", ".."],
            "holds the current folder",
            d.to_path_buf(),
        ),
        (vec!["ingest", "raw", "--out", &home], "home folder", d.to_path_buf()),
        (
            vec!["ingest", "raw/../raw", "--out", "./raw"],
            "it is the input",
            d.join("raw"),
        ),
        (
            vec![
                "fit-buttocks",
                "--ingest",
                "analysis/ingest",
                "--out",
                "analysis/ingest",
            ],
            "it is the input",
            d.join("analysis"),
        ),
        (
            vec!["fit-buttocks", "--ingest", "analysis/ingest", "--out", "analysis"],
            "holds the input",
            d.join("analysis"),
        ),
        (
            vec!["report", "--analysis", "analysis", "--out", "analysis"],
            "it is the input",
            d.join("analysis"),
        ),
        (
            vec!["report", "--analysis", "analysis", "--out", "analysis/reports"],
            "inside the input",
            d.join("analysis"),
        ),
        (
            vec![
                "predict",
                "--study",
                "study.toml",
                "--table-4-1",
                "--buttocks",
                "analysis/buttocks",
                "--out",
                "analysis/buttocks",
            ],
            "it is the input analysis/buttocks",
            d.join("analysis"),
        ),
        (
            vec!["export", "opensim", "--ingest", "--raw", "raw", "--out", "raw"],
            "it is the input raw",
            d.join("raw"),
        ),
        (
            vec!["departures", "--raw", "raw", "--out", "raw/departures"],
            "inside the input raw",
            d.join("raw"),
        ),
        (
            vec![
                "sweep",
                "sweep.toml",
                "--table-4-1",
                "--buttocks",
                "analysis/buttocks",
                "--out",
                "analysis",
            ],
            "holds the input analysis/buttocks",
            d.join("analysis"),
        ),
        (
            vec![
                "sweep",
                "sweep.toml",
                "--table-4-1",
                "--out",
                "analysis/buttocks/x",
                "--buttocks",
                "analysis/buttocks",
            ],
            "inside the input",
            d.join("analysis"),
        ),
        (vec!["synth", "--out", "."], "the current folder", d.to_path_buf()),
        (
            vec!["predict", "--study", "study.toml", "--table-4-1", "--out", "."],
            "the current folder",
            d.to_path_buf(),
        ),
        (
            vec!["predict", "--study", "study.toml", "--table-4-1", "--out", ".."],
            "holds the current folder",
            d.to_path_buf(),
        ),
        (
            vec![
                "predict",
                "--study",
                "study.toml",
                "--table-4-1",
                "--validate",
                "--ingest",
                "analysis/ingest",
                "--out",
                "analysis/ingest",
            ],
            "it is the input analysis/ingest",
            d.join("analysis"),
        ),
        (vec!["bench", "--dir", "raw"], "no .sts-lab-output", d.join("raw")),
    ];
    for (args, says, kept) in &cases {
        refused(d, args, says, kept);
    }
}

#[test]
fn a_folder_sts_lab_did_not_write_is_replaced_only_with_force() {
    let dir = fresh_dir("safety", "foreign");
    let raw = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("thesis.tex"), "a user's own file\n").unwrap();
    let (r, t) = (raw.to_str().unwrap(), theirs.to_str().unwrap());
    refused(
        &dir,
        &["ingest", r, "--out", t, "--quiet"],
        "no .sts-lab-output",
        &theirs,
    );
    // an empty folder, or one sts-lab wrote, is taken without --force
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    for _ in 0..2 {
        ok(&sts(&["ingest", r, "--out", mine.to_str().unwrap(), "--quiet"]));
        assert!(mine.join(".sts-lab-output").exists());
    }
    ok(&sts(&["--force", "ingest", r, "--out", t, "--quiet"]));
    assert!(!theirs.join("thesis.tex").exists() && theirs.join("events_summary.csv").exists());
}

/// A case folder whose case.toml names its study or case with a path: `validate` and `export
/// opensim` refuse it by name instead of writing where the path points.
#[test]
fn a_path_in_a_case_record_cannot_move_an_output() {
    let dir = fresh_dir("safety", "record");
    std::fs::create_dir_all(&dir).unwrap();
    let (predict, _) = common::predict_with(&dir, common::STUDY, 4, &[], &["--quiet"]);
    let case = predict.join("short/chair_46cm");
    let record = std::fs::read_to_string(case.join("case.toml")).unwrap();
    let elsewhere = dir.join("elsewhere");
    for (from, to) in [
        ("study = \"short\"", format!("study = \"{}\"", elsewhere.display())),
        ("name = \"chair_46cm\"", "name = \"../../escaped\"".to_string()),
    ] {
        assert!(record.contains(from), "{from} not in case.toml");
        std::fs::write(case.join("case.toml"), record.replacen(from, &to, 1)).unwrap();
        for args in [
            vec![
                "validate",
                "--predict",
                predict.to_str().unwrap(),
                "--ingest",
                "/nonexistent",
            ],
            vec!["export", "opensim", case.to_str().unwrap()],
        ] {
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
                .args(&args)
                .current_dir(&dir)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{args:?} with {to}: {err}");
            assert!(
                err.contains("case.toml") && err.contains("expected letters, digits"),
                "{err}"
            );
        }
        assert!(!elsewhere.exists() && !dir.join("escaped").exists() && !dir.join("analysis").exists());
    }
}

/// `sts-lab args` (in `cwd`) within `seconds`, or a failure naming the hang: (exit code, stderr).
fn within(seconds: u64, cwd: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > seconds {
            let _ = child.kill();
            panic!("{args:?} still running after {seconds} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).to_string())
}

fn fifo(path: &Path) {
    let _ = std::fs::remove_file(path);
    let made = std::process::Command::new("mkfifo").arg(path).status().unwrap();
    assert!(made.success(), "mkfifo {}", path.display());
}

/// A FIFO or a device in place of an input file is refused by name at once (a read never blocks
/// or grows without bound); a trial's export that is one is a rejected trial, the others go on.
#[test]
fn special_files_are_refused_by_name() {
    let dir = fresh_dir("safety", "special");
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    for (file, kind, trial) in [
        ("participants.csv", "a FIFO", false),
        ("lab.toml", "a FIFO", false),
        ("P05/P05_T01_3d.csv", "a FIFO", true),
        ("lab.toml", "a character device", false),
    ] {
        let raw = dir.join("raw");
        let _ = std::fs::remove_dir_all(&raw);
        copy_tree(&sample, &raw);
        let target = raw.join(file);
        if kind == "a FIFO" {
            fifo(&target);
        } else {
            std::fs::remove_file(&target).unwrap();
            std::os::unix::fs::symlink("/dev/zero", &target).unwrap();
        }
        let out = dir.join("out");
        let (code, err) = within(60, &dir, &["ingest", "raw", "--out", out.to_str().unwrap(), "--quiet"]);
        if trial {
            assert_eq!(code, Some(0), "{err}");
            let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
            let line = trials.lines().find(|l| l.contains("T01") && l.contains("P05")).unwrap();
            assert!(line.contains("not a regular file"), "{line}");
        } else {
            assert_eq!(code, Some(1), "{file}: {err}");
            assert!(
                err.contains(file) && err.contains(kind) && err.contains("not a regular file"),
                "{err}"
            );
        }
    }
    let study = dir.join("study.toml");
    fifo(&study);
    let (code, err) = within(
        60,
        &dir,
        &["predict", "--study", "study.toml", "--table-4-1", "--out", "p"],
    );
    assert!(
        code == Some(1) && err.contains("study.toml") && err.contains("a FIFO"),
        "{err}"
    );
}

/// Insert `line` (and a line end) into `file` after the line that ends past its middle.
fn plant_line(file: &Path, line: &[u8]) {
    let mut text = std::fs::read(file).unwrap();
    let at = text.len() / 2 + text[text.len() / 2..].iter().position(|&b| b == b'\n').unwrap() + 1;
    text.splice(at..at, line.iter().copied().chain(*b"\n"));
    std::fs::write(file, text).unwrap();
}

/// A line of 2 MB of NULs, or a cell of 2 MB of letters, in an export is a rejected trial whose
/// reason quotes a short excerpt only.
#[test]
fn a_bad_line_is_quoted_short() {
    let dir = fresh_dir("safety", "long");
    let raw = dir.join("raw");
    copy_tree(&Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample"), &raw);
    plant_line(&raw.join("P05/P05_T01_3d.csv"), &vec![0u8; 2 << 20]);
    // a frame in the middle whose second cell is 2 MB of letters (its frame number kept)
    let export = raw.join("P13/P13_T01_3d.csv");
    let text = std::fs::read_to_string(&export).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let middle = lines.len() / 2;
    let mut cells: Vec<String> = lines[middle].split(',').map(String::from).collect();
    cells[1] = "x".repeat(2 << 20);
    lines[middle] = cells.join(",");
    std::fs::write(&export, lines.join("\n") + "\n").unwrap();
    let out = dir.join("out");
    let (code, err) = within(120, &dir, &["ingest", "raw", "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, Some(0), "{err}");
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let longest = trials.lines().map(str::len).max().unwrap();
    assert!(longest < 2000, "a trials.csv line of {longest} bytes");
    assert!(
        trials.contains("characters)"),
        "the reason says how long the bad text was: {trials}"
    );
}

/// A C3D header claiming 65535 analog samples per channel per frame is refused before the parser
/// sizes its tables from it.
#[test]
fn a_c3d_header_that_lies_about_its_size_is_refused() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c3d/P05/P05_T02.c3d");
    let mut bytes = std::fs::read(&fixture).unwrap();
    assert_eq!(bytes[1], 0x50, "a C3D header");
    bytes[18] = 0xFF;
    bytes[19] = 0xFF;
    let start = std::time::Instant::now();
    let e = sts_lab::io::c3d::C3dTrial::parse(&bytes, Path::new("lie.c3d"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("lie.c3d") && e.contains("ANALOG:USED"), "{e}");
    assert!(start.elapsed().as_secs() < 5, "refused after {:?}", start.elapsed());
}

/// Settings that size work have upper bounds: a bootstrap of 10^12 resamples, a degree of 1000 and
/// a sweep of 10^12 cases are errors naming the key; 20 000 cases ask for --yes or a shard.
#[test]
fn settings_that_size_work_are_bounded() {
    let dir = fresh_dir("safety", "bounds");
    std::fs::create_dir_all(&dir).unwrap();
    let default =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/default.toml")).unwrap();
    for (from, to, says) in [
        (
            "bootstrap_resamples = 200",
            "bootstrap_resamples = 1000000000000",
            "bootstrap_resamples",
        ),
        ("max_degree = 10", "max_degree = 1000", "max_degree"),
    ] {
        assert!(default.contains(from), "{from}");
        std::fs::write(dir.join("e.toml"), default.replacen(from, to, 1)).unwrap();
        let (code, err) = within(
            30,
            &dir,
            &["predict", "--experiment", "e.toml", "--table-4-1", "--out", "p"],
        );
        assert!(
            code == Some(1) && err.contains("e.toml") && err.contains(says),
            "{to}: {err}"
        );
    }
    let axis = |parameter: &str, n: usize| {
        let values: Vec<String> = (0..n)
            .map(|k| format!("{:.6}", 0.4 + 0.1 * k as f64 / n as f64))
            .collect();
        format!(
            "[[axis]]\nparameter = \"{parameter}\"\nvalues = [{}]\n",
            values.join(",")
        )
    };
    let four = ["chair_height_m", "foot_ap_m", "seat_friction", "stiffness_scale"];
    for (axes, says) in [
        (four.map(|p| axis(p, 1000)).to_vec(), "expected at most"),
        (
            vec![axis("chair_height_m", 200), axis("stiffness_scale", 100)],
            "pass --yes",
        ),
    ] {
        let file = dir.join("big.toml");
        std::fs::write(
            &file,
            format!("name = \"big\"\nbase_study = \"chapter4\"\n{}", axes.concat()),
        )
        .unwrap();
        let (code, err) = within(60, &dir, &["sweep", "big.toml", "--table-4-1", "--out", "s"]);
        assert!(
            code == Some(1) && err.contains("big.toml") && err.contains(says),
            "{err}"
        );
    }
}

/// Two values that print alike would give two cases one folder: an error before any work.
#[test]
fn sweep_case_names_are_unique() {
    let dir = fresh_dir("safety", "names");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("twins.toml"),
        "name = \"twins\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"stiffness_scale\"\nvalues = [0.3, 0.30000000000000004]\n",
    )
    .unwrap();
    let (code, err) = within(60, &dir, &["sweep", "twins.toml", "--table-4-1", "--out", "s"]);
    assert!(code == Some(1) && err.contains("both named"), "{err}");
    assert!(!dir.join("s").exists(), "nothing written");
}

/// A reader that stops reading ends the command quietly with its own exit code; a full disk under
/// stdout is an error saying so.
#[test]
fn closed_and_full_stdout() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(["departures", "--markdown"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader is gone before anything is written
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sts-lab"))
        .args(["departures", "--list"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("standard output") && err.contains("No space left"),
        "{err}"
    );
}

/// The characters that would break out of a shell word, an `#SBATCH` line or an HTML text or
/// attribute, planted in a name.
const PLANTED: &str = "x\"y'z<b>&amp;\nw";

/// Every value of `--slurm` is validated and quoted: a newline in the partition, the time or the
/// output folder is refused by name; a folder with quotes, `<`, `>` and `&` reaches the task as one
/// word, exactly.
#[test]
fn nothing_is_injected_into_the_slurm_scripts() {
    let dir = fresh_dir("safety", "slurm");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("one.toml");
    std::fs::write(
        &file,
        "name = \"one\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46, 0.5]\n",
    )
    .unwrap();
    let script_only = |out: &Path, more: &[&str]| {
        let mut args = vec!["--slurm", "--slurm-script-only"];
        args.extend(more);
        common::sweep(&file, out, &args)
    };
    let out = dir.join("out");
    for (option, value) in [
        ("--partition", "debug\ntouch /tmp/pwned"),
        ("--time", "1:00\ntouch /tmp/pwned"),
    ] {
        let o = script_only(&out, &[option, value]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(1) && err.contains(option), "{option}: {err}");
    }
    for bad in ["new\nline", "dollar$x", "quote\"d", "apo'strophe"] {
        let o = script_only(&dir.join(bad), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.code() == Some(1) && err.contains("the Slurm folder"),
            "{bad:?}: {err}"
        );
    }
    let newline_buttocks = dir.join("b\nx");
    let o = script_only(&out, &["--buttocks", newline_buttocks.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && err.contains("a command word"), "{err}");
    let odd = dir.join("o<b>&x y");
    let buttocks = dir.join("b'\"<b>&x");
    let b = buttocks.to_str().unwrap();
    ok(&script_only(
        &odd,
        &["--partition", "debug", "--time", "2-00:30:00", "--buttocks", b],
    ));
    let script = std::fs::read_to_string(odd.join("slurm/sweep.sbatch")).unwrap();
    let exec = script.lines().find(|l| l.starts_with("exec ")).unwrap();
    // the shell's own reading of the command line: one word per line
    let words = std::process::Command::new("bash")
        .args(["-c", &exec.replacen("exec ", "printf '%s\\n' ", 1)])
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .output()
        .unwrap();
    let words = String::from_utf8_lossy(&words.stdout);
    let words: Vec<&str> = words.lines().collect();
    let at = words.iter().position(|w| *w == "--out").unwrap();
    assert_eq!(
        words[at + 1],
        std::path::absolute(&odd).unwrap().to_str().unwrap(),
        "{exec}"
    );
    let at = words.iter().position(|w| *w == "--buttocks").unwrap();
    assert_eq!(words[at + 1], b, "{exec}");
    assert!(words.ends_with(&["--quiet", "--shard", "1/2"]), "{words:?}");
    assert!(
        script.contains("#SBATCH --partition=\"debug\"\n#SBATCH --time=\"2-00:30:00\"\n"),
        "{script}"
    );
}

/// A project folder whose analysis/predict/short/ holds one predicted case (chair_46cm): the
/// folder, its analysis/ and that study folder.
fn one_predicted_case(name: &str) -> (Scratch, PathBuf, PathBuf) {
    let dir = project(name);
    let analysis = dir.join("analysis");
    let (predict, _) = common::predict_with(&dir, common::STUDY, 4, &[], &["--quiet"]);
    let study = analysis.join("predict/short");
    copy_tree(&predict.join("short"), &study);
    (dir, analysis, study)
}

/// `sts-lab report` of `analysis` into `dir`/reports, expecting success: its console text and
/// the reports folder.
fn report(dir: &Path, analysis: &Path) -> (String, PathBuf) {
    let reports = dir.join("reports");
    let args = [
        "report",
        "--analysis",
        analysis.to_str().unwrap(),
        "--out",
        reports.to_str().unwrap(),
    ];
    (ok(&sts(&args)), reports)
}

/// Folder names with quotes, `<`, `>`, `&` and newlines under analysis/ never reach the report's
/// HTML as markup: such folders are skipped with a note, itself escaped.
#[test]
fn nothing_is_injected_into_the_report() {
    let (dir, analysis, study) = one_predicted_case("html");
    copy_tree(&study.join("chair_46cm"), &study.join(PLANTED));
    copy_tree(&study, &analysis.join("predict").join(PLANTED));
    ok(&common::sweep(
        &dir.join("sweep.toml"),
        &analysis.join("sweeps/one"),
        &["--quiet"],
    ));
    copy_tree(&analysis.join("sweeps/one"), &analysis.join("sweeps").join(PLANTED));
    let (said, reports) = report(&dir, &analysis);
    let html = std::fs::read_to_string(reports.join("index.html")).unwrap();
    assert!(
        !html.contains("<b>") && !html.contains("y'z") && !html.contains("x\"y"),
        "planted markup in index.html"
    );
    let escaped = "x&quot;y&#39;z&lt;b&gt;&amp;amp;";
    assert_eq!(
        html.matches(escaped).count(),
        3,
        "the three planted folders, skipped and named"
    );
    assert_eq!(
        said.matches("a folder name sts-lab does not write").count(),
        3,
        "{said}"
    );
    assert!(
        html.contains("Sweep one") && html.contains("short/chair_46cm"),
        "the real ones are reported"
    );
}

/// Inputs reached through symbolic links inside the lab's folder, the sweep's base study and a
/// marker that is not a plain file do not let an output replace them; a `..` in --out creates
/// nothing inside an input.
#[test]
fn inputs_behind_links_and_odd_markers_are_kept() {
    let dir = fresh_dir("safety", "links");
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let raw = dir.join("raw");
    copy_tree(&sample, &raw);
    // a participant's folder moved into a marked folder and linked back: the folder holds an input
    let o = dir.join("o");
    std::fs::create_dir_all(&o).unwrap();
    std::fs::write(o.join(sts_lab::io::MARKER), "").unwrap();
    std::fs::rename(raw.join("P13"), o.join("P13")).unwrap();
    std::os::unix::fs::symlink(o.join("P13"), raw.join("P13")).unwrap();
    refused(&dir, &["ingest", "raw", "--out", "o", "--quiet"], "holds the input", &o);
    // the marker as a folder is no marker
    let m = dir.join("m");
    std::fs::create_dir_all(m.join(sts_lab::io::MARKER)).unwrap();
    std::fs::write(m.join("data.txt"), "kept").unwrap();
    refused(
        &dir,
        &["ingest", "raw", "--out", "m", "--quiet"],
        "no .sts-lab-output",
        &m,
    );
    // raw/new/../../x: the output is x beside raw, and nothing appears inside raw
    let before = files_under(&raw);
    let o = sts(&[
        "ingest",
        raw.to_str().unwrap(),
        "--out",
        raw.join("new/../../x").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("x/trials.csv").exists() && !raw.join("new").exists());
    assert!(files_under(&raw) == before);
    // a sweep's base study inside its output folder
    let s = dir.join("s");
    std::fs::create_dir_all(&s).unwrap();
    std::fs::write(s.join("base.toml"), common::STUDY).unwrap();
    std::fs::write(
        dir.join("sw.toml"),
        "name = \"sw\"\nbase_study = \"s/base.toml\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46]\n",
    )
    .unwrap();
    refused(
        &dir,
        &["sweep", "sw.toml", "--table-4-1", "--out", "s"],
        "holds the input",
        &s,
    );
}

/// synth carries a user's files into its folder, so it leaves the folder unmarked: no other stage
/// then replaces it without --force.
#[test]
fn a_folder_synth_shares_with_a_user_stays_unmarked() {
    let dir = fresh_dir("safety", "shared");
    let u = dir.join("u");
    std::fs::create_dir_all(&u).unwrap();
    std::fs::write(u.join("thesis.docx"), "a draft").unwrap();
    ok(&sts(&["synth", u.to_str().unwrap(), "--trials", "1", "--quiet"]));
    assert!(u.join("thesis.docx").exists() && !u.join(sts_lab::io::MARKER).exists());
    // a folder synth alone writes keeps its marker run after run
    let own = dir.join("own");
    for _ in 0..2 {
        ok(&sts(&["synth", own.to_str().unwrap(), "--trials", "1", "--quiet"]));
        assert!(own.join(sts_lab::io::MARKER).exists());
    }
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    refused(
        &dir,
        &["ingest", sample.to_str().unwrap(), "--out", "u", "--quiet"],
        "no .sts-lab-output",
        &u,
    );
}

/// A case record with a chair of NaN or a negative prediction window, and a fit of 10^300 s, are
/// errors naming the key, not a crash or a NaN model.
#[test]
fn non_physical_records_and_settings_are_refused() {
    let dir = fresh_dir("safety", "records");
    std::fs::create_dir_all(&dir).unwrap();
    let (predict, _) = common::predict_with(&dir, common::STUDY, 4, &[], &["--quiet"]);
    let case = predict.join("short/chair_46cm/case.toml");
    let record = std::fs::read_to_string(&case).unwrap();
    for (from, to, says) in [
        ("chair_height_m = 0.46", "chair_height_m = nan", "chair_height_m = NaN"),
        ("window_s = 5.0", "window_s = -5.0", "expected the prediction window"),
    ] {
        assert!(record.contains(from), "{from} not in case.toml");
        std::fs::write(&case, record.replacen(from, to, 1)).unwrap();
        let o = sts(&[
            "validate",
            "--predict",
            predict.to_str().unwrap(),
            "--ingest",
            "/nonexistent",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.code() == Some(1) && err.contains("case.toml") && err.contains(says),
            "{to}: {err}"
        );
    }
    let exp = common::experiment_copy(&dir, &[("max_seconds", "max_seconds = 1e300")]);
    let ingest = ingested(&dir);
    let o = common::fit_with(&ingest, &dir.join("b"), &["--experiment", exp.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && err.contains("max_seconds"), "{err}");
}

/// `--slurm` asks for --yes before it submits more than 10 000 cases, and refuses no tasks or no
/// CPUs instead of quietly taking one.
#[test]
fn slurm_sizes_are_bounded() {
    let dir = fresh_dir("safety", "slurmsize");
    std::fs::create_dir_all(&dir).unwrap();
    let values: Vec<String> = (0..20_001)
        .map(|k| format!("{:.6}", 0.40 + 0.1 * k as f64 / 20_001.0))
        .collect();
    let big = dir.join("big.toml");
    let text = format!(
        "name = \"big\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [{}]\n",
        values.join(",")
    );
    std::fs::write(&big, text).unwrap();
    let out = dir.join("out");
    let o = common::sweep(&big, &out, &["--slurm", "--slurm-script-only"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && err.contains("pass --yes"), "{err}");
    // the merge job runs no case: it needs no --yes
    let o = common::sweep(&big, &out, &["--merge"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("have no results yet"),
        "{err}"
    );
    let small = dir.join("small.toml");
    std::fs::write(
        &small,
        "name = \"small\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46, 0.5]\n",
    )
    .unwrap();
    for (option, says) in [("--shards", "--shards 0"), ("--cpus", "--cpus")] {
        let o = common::sweep(&small, &out, &["--slurm", "--slurm-script-only", option, "0"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(1) && err.contains(says), "{option}: {err}");
    }
}

/// A sweep's rows are compared with `--ingest`'s cohort: another cohort redoes the cases.
#[test]
fn a_sweep_against_another_cohort_runs_again() {
    let dir = fresh_dir("safety", "cohort");
    std::fs::create_dir_all(&dir).unwrap();
    let ingest = ingested(&dir);
    let file = dir.join("one.toml");
    std::fs::write(
        &file,
        "name = \"one\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46]\n",
    )
    .unwrap();
    let out = dir.join("s");
    let run = |cohort: &Path| {
        ok(&sts(&[
            "sweep",
            file.to_str().unwrap(),
            "--table-4-1",
            "--out",
            out.to_str().unwrap(),
            "--ingest",
            cohort.to_str().unwrap(),
        ]))
    };
    let none = dir.join("none");
    assert!(run(&none).contains("chair_height_m-0p46: ran"));
    assert!(run(&none).contains("chair_height_m-0p46: reused"));
    assert!(run(&ingest).contains("chair_height_m-0p46: ran"));
}

/// A tampered summary.toml (a NaN cost, events out of order) is a case the report skips, naming
/// the file and the key; the untouched case is reported.
#[test]
fn a_tampered_summary_is_refused_by_name() {
    let (dir, analysis, study) = one_predicted_case("summary");
    let text = std::fs::read_to_string(study.join("chair_46cm/summary.toml")).unwrap();
    let replaced = |key: &str, value: &str| -> String {
        let lines: Vec<String> = text
            .lines()
            .map(|l| match l.starts_with(key) {
                true => format!("{key}{value}"),
                false => l.to_string(),
            })
            .collect();
        assert_ne!(lines.join("\n"), text.trim_end(), "{key} not in summary.toml");
        lines.join("\n") + "\n"
    };
    for (case, key, value) in [
        ("nan_cost", "cost_torque = ", "nan"),
        ("unordered", "times_s = ", "[3.0, 2.0, 1.0, 4.0, 5.0, 6.0]"),
    ] {
        copy_tree(&study.join("chair_46cm"), &study.join(case));
        std::fs::write(study.join(case).join("summary.toml"), replaced(key, value)).unwrap();
    }
    let (said, reports) = report(&dir, &analysis);
    for (case, key) in [("nan_cost", "cost_torque = NaN"), ("unordered", "times_s")] {
        let line = said
            .lines()
            .find(|l| l.contains(&format!("{case}/summary.toml")))
            .unwrap_or_else(|| panic!("{case} not skipped: {said}"));
        assert!(line.contains("skipped") && line.contains(key), "{line}");
    }
    let html = std::fs::read_to_string(reports.join("index.html")).unwrap();
    assert!(html.contains("short/chair_46cm"));
}
