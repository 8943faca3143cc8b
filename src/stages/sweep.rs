//! `sts-lab sweep FILE`: every case of a sweep predicted (or reused when its inputs are unchanged),
//! its full outputs in `cases/<case>/`, and one results table over all cases.

use super::predict;
use super::progress::Progress;
use crate::error::{Error, Location, Result};
use crate::io::write_atomic;
use crate::predict::case::run_case;
use crate::predict::routine::RoutineSettings;
use crate::predict::study::{self, Study};
use crate::sensitivity::{case_outcome, cells_csv, cells_parquet};
use crate::sweep::results::{self, parsed_rows, row, row_rose, TIMING_COLUMNS};
use crate::sweep::{plan, PlannedCase, SlurmJob, Sweep};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `sts-lab sweep`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SweepOptions {
    /// The sweep file (see experiments/sweeps/).
    pub file: PathBuf,
    /// Output folder; default: analysis/sweeps/<name>/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// fit-buttocks outputs (the base study's chosen buttocks).
    #[arg(long, default_value = "analysis/buttocks")]
    pub buttocks: PathBuf,
    /// Use Table 4.1's buttocks when the buttocks folder holds no chosen.toml.
    #[arg(long)]
    pub table_4_1: bool,
    /// ingest outputs (the joint-angle RMSE against the cohort, when present).
    #[arg(long, default_value = "analysis/ingest")]
    pub ingest: PathBuf,
    /// Experiment whose [predict] settings and [departures] are used; default: the embedded experiments/default.toml.
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Redo every case, even those finished with the same inputs (and replace an output folder
    /// that sts-lab did not write).
    #[arg(long, global = true)]
    pub force: bool,
    /// List the cases (identity and name); run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Run only the K-th of N slices (cases K, K+N, ...), e.g. 2/4; `--merge` then writes the table.
    #[arg(long, value_parser = crate::sweep::plan::shard)]
    pub shard: Option<(usize, usize)>,
    /// Only combine the finished cases into results.csv and results.parquet.
    #[arg(long, conflicts_with = "shard")]
    pub merge: bool,
    /// Run a sweep of more than 10 000 cases whole (without it such a sweep asks for this or a --shard).
    #[arg(long)]
    pub yes: bool,
    #[command(flatten)]
    pub slurm: SlurmOptions,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// What a sweep run did.
#[derive(Debug, Clone)]
pub struct SweepSummary {
    pub name: String,
    pub out: PathBuf,
    pub cases: Vec<PlannedCase>,
    /// Per case this run handled: name, `ran` / `reused`, and rose or why not.
    pub handled: Vec<(String, &'static str, Result<()>)>,
    /// The results table, when every case has its row.
    pub table: Option<PathBuf>,
    pub missing: Vec<String>,
    /// The continuation passes this run made (none when the cases were as a finished
    /// continuation left them): per pass the cases it improved.
    pub continued: Vec<Vec<String>>,
    /// Wall time of this run, s.
    pub wall_time_s: f64,
}

/// The file a finished case leaves last: its results row (header and one line) with its identity.
const ROW: &str = "row.csv";
const IDENTITY: &str = "identity.txt";
/// A case's wall time and solve time as measured when it ran (`results::TIMING_COLUMNS`).
const TIMING: &str = "timing.csv";
/// Every file of a finished case with its SHA-256, written last: a case whose files no longer
/// match it was changed after it ran, and runs again.
pub(super) const MANIFEST: &str = "manifest.txt";

/// What a case's folder holds for the planned case.
enum Found {
    /// The case finished with the same identity and its files are as it left them: its row.
    Finished(String),
    /// The case finished with the same identity, but its files changed since.
    Changed,
    /// No finished case of this identity.
    Missing,
}

fn finished(dir: &Path, c: &PlannedCase) -> Found {
    let Ok(identity) = small_file(&dir.join(IDENTITY)) else {
        return Found::Missing;
    };
    if identity.trim() != c.identity {
        return Found::Missing;
    }
    let manifest = small_file(&dir.join(MANIFEST)).ok();
    match (manifest, manifest_of(dir).ok(), small_file(&dir.join(ROW))) {
        (Some(kept), Some(now), Ok(row)) if kept == now => Found::Finished(row),
        _ => Found::Changed,
    }
}

/// A case's own small text file (identity, row, manifest, timing): a regular file of at most
/// [`crate::io::text::MAX_SETTINGS_BYTES`].
pub(super) fn small_file(path: &Path) -> Result<String> {
    let bytes = crate::io::text::read_input(path, crate::io::text::MAX_SETTINGS_BYTES)?;
    crate::io::text::decode(bytes, path)
}

/// Every file under `dir` but the manifest, by relative path, with its SHA-256: `sha  path` lines.
fn manifest_of(dir: &Path) -> Result<String> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).map_err(|e| Error::io(&d, e))? {
            let p = e.map_err(|e| Error::io(&d, e))?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p != dir.join(MANIFEST) {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut text = String::new();
    for p in files {
        let bytes = crate::io::text::read_input(&p, crate::io::text::MAX_INPUT_BYTES)?;
        let name = p.strip_prefix(dir).unwrap_or(&p).to_string_lossy().to_string();
        text += &format!("{}  {name}\n", crate::io::sha256_hex(&bytes));
    }
    Ok(text)
}

/// Predict one case into `dir` (replaced whole): its outputs, then its identity and row.
fn run_one(sweep: &Sweep, c: &PlannedCase, dir: &Path, writing: &Writing, force: bool) -> Result<Result<()>> {
    let started = std::time::Instant::now();
    let result = run_case(&c.study, &c.study.cases[0], &c.buttocks, writing.settings);
    write_one(sweep, c, dir, (result, started), writing, force)
}

/// What writing a case needs besides its result: the routine settings it ran with, the cohort its
/// row compares with and the experiment file its provenance names.
pub(super) struct Writing<'a> {
    pub settings: &'a RoutineSettings,
    pub normative: &'a crate::validation::Normative,
    pub experiment: &'a Path,
}

/// Write the case `c`'s `result` (timed from `started`) into `dir` (replaced whole): its outputs,
/// then its identity, row, timing and manifest; whether it rose.
pub(super) fn write_one(
    sweep: &Sweep,
    c: &PlannedCase,
    dir: &Path,
    (result, started): (Result<crate::predict::case::CaseResult>, std::time::Instant),
    w: &Writing,
    force: bool,
) -> Result<Result<()>> {
    // the sweep's folder was claimed clear of its inputs ([`claim`]); a case folder is replaced
    // when it holds the marker, as every output folder
    let out = crate::io::OutputDir::begin(
        dir,
        &crate::io::Claim {
            inputs: &[],
            replace_unmarked: force,
        },
    )?;
    let outcome = match &result {
        Ok(r) => {
            predict::write_case(out.path(), &c.study, &c.buttocks, r, w.settings, w.experiment)?;
            case_outcome(r, w.normative)
        }
        Err(e) => Err(e.clone()),
    };
    let rose = match &outcome {
        Ok(o) if o.rose => Ok(()),
        Ok(o) => Err(Error::rejected(o.why_not.clone())),
        Err(e) => Err(e.clone()),
    };
    write_atomic(&out.path().join(IDENTITY), format!("{}\n", c.identity).as_bytes())?;
    write_atomic(&out.path().join(ROW), cells_csv(&[row(sweep, c, &outcome)])?.as_bytes())?;
    let solve_s = result.as_ref().map_or(f64::NAN, |r| r.solve_time_s);
    let timing = format!(
        "{TIMING_COLUMNS}\n{:.3},{:.3}\n",
        started.elapsed().as_secs_f64(),
        solve_s
    );
    write_atomic(&out.path().join(TIMING), timing.as_bytes())?;
    write_atomic(&out.path().join(MANIFEST), manifest_of(out.path())?.as_bytes())?;
    out.commit()?;
    Ok(rose)
}

/// The results table and the timings table from every case's row and timing, in plan order; the
/// names of the cases that have no row yet (or whose folder changed since it ran) when any has not.
fn table(cases_dir: &Path, cases: &[PlannedCase]) -> std::result::Result<(String, String), Vec<String>> {
    let mut rows = Vec::new();
    let mut timings = Vec::new();
    let mut missing = Vec::new();
    for c in cases {
        let dir = cases_dir.join(&c.name);
        match finished(&dir, c) {
            Found::Finished(text) => {
                rows.push(text);
                timings.push((c.name.clone(), timing_cells(&dir)));
            }
            _ => missing.push(c.name.clone()),
        }
    }
    if !missing.is_empty() {
        return Err(missing);
    }
    Ok((results::table(&rows), results::timings(&timings)))
}

/// A finished case's `wall_time_s,solve_time_s` cells (empty when it kept none).
fn timing_cells(dir: &Path) -> String {
    small_file(&dir.join(TIMING))
        .ok()
        .and_then(|t| t.lines().nth(1).map(String::from))
        .unwrap_or_else(|| ",".into())
}

/// Run `sts-lab sweep`.
pub fn run(opts: &SweepOptions) -> Result<SweepSummary> {
    let started = std::time::Instant::now();
    let sweep = Sweep::read(&opts.file)?;
    let runs_all = !(opts.yes || opts.dry_run || opts.merge || opts.shard.is_some());
    if sweep.count() > crate::sweep::plan::CONFIRM_CASES && runs_all {
        return Err(Error::Usage(format!(
            "{}: {} cases, more than {} that run without asking: pass --yes to run them all, or --shard K/N to run a slice",
            opts.file.display(),
            sweep.count(),
            crate::sweep::plan::CONFIRM_CASES
        )));
    }
    let loaded = crate::experiment::load(opts.experiment.as_deref(), None)?;
    let settings = loaded.experiment.predict.routine.clone();
    let mut base = Study::load(&sweep.base_study)?;
    base.departures = loaded.experiment.departures.overlaid(&base.departures);
    let b = study::buttocks(&base.cases[0].buttocks, &opts.buttocks, opts.table_4_1)?;
    let mut cases = plan(&sweep, &base, &b, &settings)?;
    with_cohort(&mut cases, &opts.ingest);
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| Path::new("analysis/sweeps").join(&sweep.name));
    let cases_dir = out.join("cases");
    let mut summary = SweepSummary {
        name: sweep.name.clone(),
        out: out.clone(),
        cases,
        handled: Vec::new(),
        table: None,
        missing: Vec::new(),
        continued: Vec::new(),
        wall_time_s: 0.0,
    };
    if opts.dry_run {
        return Ok(summary);
    }
    claim(opts, &sweep, &out)?;
    let normative = crate::validation::normative(&opts.ingest)?;
    let writing = Writing {
        settings: &settings,
        normative: &normative,
        experiment: &loaded.source,
    };
    if !opts.merge {
        let (k, n) = opts.shard.unwrap_or((1, 1));
        let mine = crate::sweep::plan::slice(&summary.cases, k, n);
        let progress = Progress::new(mine.len() as u64, "sweep", opts.quiet);
        summary.handled = mine
            .par_iter()
            .map(|c| {
                progress.start(&c.name);
                let dir = cases_dir.join(&c.name);
                let r = match finished(&dir, c) {
                    Found::Finished(text) if !opts.force => {
                        row_rose(&text, &dir.join(ROW)).map(|rose| (c.name.clone(), "reused", rose))
                    }
                    found => {
                        let how = match found {
                            Found::Changed => "ran again (its folder had changed since it ran)",
                            _ => "ran",
                        };
                        run_one(&sweep, c, &dir, &writing, opts.force).map(|rose| (c.name.clone(), how, rose))
                    }
                };
                progress.finished(&c.name, !matches!(r, Ok((_, _, Ok(())))));
                r
            })
            .collect::<Result<Vec<_>>>()?;
        progress.finish();
        summary.wall_time_s = started.elapsed().as_secs_f64();
        if opts.shard.is_some() {
            return Ok(summary);
        }
    }
    if table(&cases_dir, &summary.cases).is_ok() {
        let continued = super::continuation::continue_sweep(&sweep, &summary.cases, &out, &writing, opts.quiet)?;
        for (name, rose) in continued.rises {
            match summary.handled.iter_mut().find(|h| h.0 == name) {
                Some(h) => (h.1, h.2) = ("continued", rose),
                None => summary.handled.push((name, "continued", rose)),
            }
        }
        summary.continued = continued.passes;
        summary.wall_time_s = started.elapsed().as_secs_f64();
    }
    match table(&cases_dir, &summary.cases) {
        Ok((csv, timings)) => {
            write_atomic(&out.join("results.csv"), csv.as_bytes())?;
            let rows = parsed_rows(&csv, &sweep, &out.join("results.csv"))?;
            write_atomic(&out.join("results.parquet"), &cells_parquet(&rows)?)?;
            write_atomic(&out.join("timings.csv"), timings.as_bytes())?;
            summary.table = Some(out.join("results.csv"));
        }
        Err(missing) if opts.merge => {
            return Err(Error::input(
                Location::file(&cases_dir),
                format!(
                    "--merge: {} of {} cases have no results yet (first: {}); run the missing shards first",
                    missing.len(),
                    summary.cases.len(),
                    missing[0]
                ),
            ))
        }
        Err(missing) => summary.missing = missing,
    }
    Ok(summary)
}

/// Fold the cohort the rows are compared with (`ingest`'s normative.toml and kinematics.parquet,
/// where present, by SHA-256) into every case's identity: a sweep against another cohort redoes its
/// cases instead of keeping rows compared with the old one.
fn with_cohort(cases: &mut [PlannedCase], ingest: &Path) {
    let cohort: Vec<String> = ["normative.toml", "kinematics.parquet"]
        .iter()
        .map(|f| ingest.join(f))
        .filter(|p| p.is_file())
        .map(|p| crate::io::sha256_file(&p))
        .collect();
    for c in cases {
        c.identity = crate::io::sha256_hex(format!("{}|cohort {}", c.identity, cohort.join(",")).as_bytes());
    }
}

/// Claim the sweep's folder `out` (refused as [`crate::io::Claim::check`] says, clear of the
/// sweep's inputs) and mark it as sts-lab's. The folder is not replaced whole: cases are added to
/// it and the table rewritten.
fn claim(opts: &SweepOptions, sweep: &Sweep, out: &Path) -> Result<()> {
    let inputs: Vec<&Path> = [
        Some(opts.file.as_path()),
        Some(sweep.base_study.as_path()),
        Some(opts.buttocks.as_path()),
        Some(opts.ingest.as_path()),
        opts.experiment.as_deref(),
    ]
    .into_iter()
    .flatten()
    .collect();
    crate::io::Claim {
        inputs: &inputs,
        replace_unmarked: opts.force,
    }
    .check(out)?;
    crate::io::atomic::mark(out)
}

/// The console summary: per case handled whether it rose, then the counts.
pub fn report(s: &SweepSummary, dry_run: bool) -> String {
    let mut out = String::new();
    if dry_run {
        out += &format!("sweep {}: {} cases\n", s.name, s.cases.len());
        for c in &s.cases {
            out += &format!("  {} {}\n", &c.identity[..12], c.name);
        }
        return out;
    }
    let rose = s.handled.iter().filter(|h| h.2.is_ok()).count();
    for (name, how, r) in &s.handled {
        match r {
            Ok(()) => out += &format!("  {name}: {how}, rose\n"),
            Err(why) => out += &format!("  {name}: {how}, did not rise: {why}\n"),
        }
    }
    let reused = s.handled.iter().filter(|h| h.1 == "reused").count();
    out += &format!(
        "sweep {}: {} of {} cases handled ({} reused) in {:.1} s, {} rose, {} did not{}\n",
        s.name,
        s.handled.len(),
        s.cases.len(),
        reused,
        s.wall_time_s,
        rose,
        s.handled.len() - rose,
        why_not_counts(&s.handled)
    );
    for (k, improved) in s.continued.iter().enumerate() {
        out += &format!(
            "sweep {}: continuation pass {}: {} cases improved from their neighbours' optima{}\n",
            s.name,
            k + 1,
            improved.len(),
            match improved.is_empty() {
                true => String::new(),
                false => format!(" ({})", improved.join(", ")),
            }
        );
    }
    match (&s.table, s.missing.first()) {
        (Some(t), _) => out += &format!("sweep {}: results {}\n", s.name, t.display()),
        (None, Some(m)) => {
            out += &format!(
                "sweep {}: {} cases still to run (first {m}); no table yet\n",
                s.name,
                s.missing.len()
            )
        }
        (None, None) => out += &format!("sweep {}: shard done; `--merge` writes the table\n", s.name),
    }
    out
}

/// The reasons cases did not rise, each with its count: ` (2: no seat-off; 1: ...)`, or nothing.
fn why_not_counts(handled: &[(String, &'static str, Result<()>)]) -> String {
    let mut counts: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
    for why in handled.iter().filter_map(|h| h.2.as_ref().err()) {
        *counts.entry(why.to_string()).or_default() += 1;
    }
    if counts.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = counts.iter().map(|(why, n)| format!("{n}: {why}")).collect();
    format!(" ({})", parts.join("; "))
}

/// `sts-lab sweep --slurm`: the job array's shape and where it runs.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SlurmOptions {
    /// Submit the sweep as a Slurm job array (one task per shard) and a merge job that waits for it.
    #[arg(long = "slurm", conflicts_with_all = ["shard", "merge", "dry_run"])]
    pub submit: bool,
    /// With --slurm: write the sbatch scripts into <out>/slurm/ without submitting them.
    #[arg(long = "slurm-script-only", requires = "submit")]
    pub script_only: bool,
    /// With --slurm: the number of array tasks (default: one per case).
    #[arg(long, requires = "submit")]
    pub shards: Option<usize>,
    /// With --slurm: the partition.
    #[arg(long, requires = "submit")]
    pub partition: Option<String>,
    /// With --slurm: each task's time limit (Slurm's format, e.g. 01:00:00).
    #[arg(long, requires = "submit")]
    pub time: Option<String>,
    /// With --slurm: CPUs per task.
    #[arg(long, requires = "submit", default_value_t = 1)]
    pub cpus: usize,
}

/// The scripts written and, when submitted, the array's and the merge job's ids.
#[derive(Debug, Clone)]
pub struct Submitted {
    pub array_script: PathBuf,
    pub merge_script: PathBuf,
    pub shards: usize,
    pub jobs: Option<(String, String)>,
}

fn absolute(p: &Path) -> Result<String> {
    std::path::absolute(p)
        .map(|a| a.to_string_lossy().to_string())
        .map_err(|e| Error::io(p, e))
}

/// Run `sbatch --parsable` with `args`; the job id it prints.
fn sbatch(args: &[&str]) -> Result<String> {
    let o = std::process::Command::new("sbatch").args(args).output().map_err(|e| {
        Error::Usage(format!(
            "sbatch: cannot run it ({e}): expected Slurm's sbatch on the PATH, or use --slurm-script-only"
        ))
    })?;
    if !o.status.success() {
        return Err(Error::Usage(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    let out = String::from_utf8_lossy(&o.stdout);
    Ok(out.trim().split(';').next().unwrap_or("").to_string())
}

/// Write the sweep's Slurm scripts into `<out>/slurm/` and, unless `script_only`, submit the array
/// (one task per shard) and the merge job that waits for it (`--dependency=afterok`).
pub fn slurm(opts: &SweepOptions) -> Result<Submitted> {
    let s = &opts.slurm;
    let planned = run(&SweepOptions {
        dry_run: true,
        ..opts.clone()
    })?;
    let n = planned.cases.len();
    if n > crate::sweep::plan::CONFIRM_CASES && !opts.yes {
        return Err(Error::Usage(format!(
            "{}: {n} cases, more than {} that are submitted without asking: pass --yes",
            opts.file.display(),
            crate::sweep::plan::CONFIRM_CASES
        )));
    }
    if s.shards == Some(0) {
        return Err(Error::Usage("--shards 0: expected at least one array task".into()));
    }
    let shards = s.shards.unwrap_or(n).min(n.max(1));
    let exe = std::env::current_exe().map_err(|e| Error::io(Path::new("sts-lab"), e))?;
    let mut command = vec![
        absolute(&exe)?,
        "sweep".into(),
        absolute(&opts.file)?,
        "--out".into(),
        absolute(&planned.out)?,
        "--buttocks".into(),
        absolute(&opts.buttocks)?,
        "--ingest".into(),
        absolute(&opts.ingest)?,
    ];
    if opts.table_4_1 {
        command.push("--table-4-1".into());
    }
    if let Some(e) = &opts.experiment {
        command.extend(["--experiment".into(), absolute(e)?]);
    }
    if opts.force {
        command.push("--force".into());
    }
    if opts.yes {
        command.push("--yes".into());
    }
    claim(opts, &Sweep::read(&opts.file)?, &planned.out)?;
    let slurm_dir = planned.out.join("slurm");
    let job = SlurmJob {
        command,
        workdir: std::env::current_dir().map_err(|e| Error::io(Path::new("."), e))?,
        slurm_dir: PathBuf::from(absolute(&slurm_dir)?),
        name: planned.name.clone(),
        shards,
        partition: s.partition.clone(),
        time: s.time.clone(),
        cpus: s.cpus,
    }
    .checked()?;
    let (array_script, merge_script) = (slurm_dir.join("sweep.sbatch"), slurm_dir.join("merge.sbatch"));
    write_atomic(&array_script, job.array_script().as_bytes())?;
    write_atomic(&merge_script, job.merge_script().as_bytes())?;
    let jobs = if s.script_only {
        None
    } else {
        let array = sbatch(&[
            "--parsable",
            &format!("--array=0-{}", shards - 1),
            &absolute(&array_script)?,
        ])?;
        let merge = sbatch(&[
            "--parsable",
            &format!("--dependency=afterok:{array}"),
            &absolute(&merge_script)?,
        ])?;
        Some((array, merge))
    };
    Ok(Submitted {
        array_script,
        merge_script,
        shards,
        jobs,
    })
}

/// The console lines of `--slurm`: the scripts and the submitted jobs.
pub fn submitted(s: &Submitted) -> String {
    let mut out = format!(
        "sweep: {} array tasks: {}\nsweep: merge: {}\n",
        s.shards,
        s.array_script.display(),
        s.merge_script.display()
    );
    if let Some((array, merge)) = &s.jobs {
        out += &format!("sweep: submitted job array {array} and merge job {merge} (after the array succeeds)\n");
    }
    out
}
