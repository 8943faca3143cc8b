//! The sweep on a real Slurm: `scripts/slurm-local.sh` starts a single-node cluster private to the
//! test (its configuration, munge key, spool and logs in the test's temporary folder; slurm-wlm and
//! munge installed if missing; run as root, with STS_LAB_REAL_COMPONENTS=slurm), a 6-case sweep runs
//! as a 3-task job array with a merge job after it, and its table equals the local run's byte for
//! byte. The script stops the daemons it started, whatever the test's outcome.

mod common;
use common::{fresh_dir, ok, sweep, sweep_env};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const SWEEP: &str = "name = \"slurm\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46, 0.48, 0.50, 0.52, 0.54, 0.56]\n";

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-local.sh")
}

/// The cluster, stopped when dropped.
struct Cluster(PathBuf);

impl Cluster {
    fn start(state: &Path) -> Cluster {
        let o = std::process::Command::new("bash")
            .arg(script())
            .arg("start")
            .arg(state)
            .output()
            .unwrap();
        let cluster = Cluster(state.to_path_buf());
        assert!(
            o.status.success(),
            "slurm-local.sh start (needs root): {}",
            String::from_utf8_lossy(&o.stderr)
        );
        cluster
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = std::process::Command::new("bash")
            .arg(script())
            .arg("stop")
            .arg(&self.0)
            .output();
    }
}

#[test]
fn a_sweep_as_a_slurm_job_array_equals_the_local_run() {
    if !common::real_component("slurm") {
        return;
    }
    let dir = fresh_dir("slurm", "array");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("slurm.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let cluster = Cluster::start(&dir.join("cluster"));
    let (local, remote) = (dir.join("local"), dir.join("remote"));
    let conf = dir.join("cluster/slurm.conf");
    let said = ok(&sweep_env(
        &file,
        &remote,
        &["--slurm", "--shards", "3", "--cpus", "1"],
        &[("SLURM_CONF", conf.to_str().unwrap())],
    ));
    assert!(
        said.contains("3 array tasks") && said.contains("submitted job array"),
        "{said}"
    );
    ok(&sweep(&file, &local, &["--quiet"]));
    let start = Instant::now();
    while !remote.join("results.parquet").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(900),
            "the merge job wrote no table within 900 s; logs in {}",
            remote.join("slurm").display()
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    std::thread::sleep(Duration::from_millis(500));
    for table in ["results.csv", "results.parquet"] {
        let read = |d: &Path| std::fs::read(d.join(table)).unwrap();
        assert!(
            read(&local) == read(&remote),
            "{table}: the job array's table differs from the local run's"
        );
    }
    let logs = std::fs::read_dir(remote.join("slurm"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".out"))
        .count();
    assert_eq!(logs, 4, "three array tasks and the merge job each leave a log");
    drop(cluster);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn slurm_scripts_without_submitting() {
    let dir = fresh_dir("slurm", "script");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("slurm.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = dir.join("out");
    let said = ok(&sweep(
        &file,
        &out,
        &[
            "--slurm",
            "--slurm-script-only",
            "--shards",
            "2",
            "--partition",
            "short",
            "--time",
            "00:30:00",
        ],
    ));
    assert!(said.contains("2 array tasks") && !said.contains("submitted"), "{said}");
    let array = std::fs::read_to_string(out.join("slurm/sweep.sbatch")).unwrap();
    for line in [
        "#SBATCH --partition=\"short\"",
        "#SBATCH --time=\"00:30:00\"",
        "--table-4-1",
        "--shard \"$((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT\"",
    ] {
        assert!(array.contains(line), "{line} not in {array}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(merge.trim_end().ends_with("--merge"), "{merge}");
    assert!(!out.join("cases").exists(), "writing the scripts runs no case");
    let _ = std::fs::remove_dir_all(&dir);
}
