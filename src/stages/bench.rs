//! `sts-lab bench`: measured speed of the stages on the full default cohort. Figures, never
//! pass/fail.

use super::fit_buttocks::{self, FitOptions};
use super::ingest::{self, IngestOptions};
use super::synth::{self, SynthOptions};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `sts-lab bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchOptions {
    /// Scratch directory (removed afterwards).
    #[arg(long, default_value = "target/sts-lab-bench")]
    pub dir: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Print docs/performance.md (the table with the date, commit and cores).
    #[arg(long, conflicts_with = "json")]
    pub markdown: bool,
    /// Only how the Chapter 4 case's time grows with the samples (251 / 501 / 1001) and the
    /// highest degree (6 / 8 / 10).
    #[arg(long, conflicts_with = "predict_only")]
    pub scaling: bool,
    /// Only the prediction figures (no cohort needed: seconds instead of minutes).
    #[arg(long)]
    pub predict_only: bool,
    /// Only the prediction cases on buttocks fitted to small synthetic cohorts of these seeds
    /// (comma-separated; synth --trials 3, ingest, fit-buttocks each): per seed the median of
    /// 3 runs per case, then min/median/max per case
    #[arg(long, value_delimiter = ',', num_args = 0.., conflicts_with_all = ["predict_only", "scaling"])]
    pub fitted: Option<Vec<u64>>,
    /// Print nothing but the figures (no progress).
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Run `sts-lab bench` as `o` asks; returns the console text: one line per figure, JSON lines, or
/// the Markdown page.
pub fn command(o: &BenchOptions) -> Result<String> {
    let (results, command) = match &o.fitted {
        Some(seeds) => {
            let seeds = if seeds.is_empty() {
                FITTED_SEEDS.to_vec()
            } else {
                seeds.clone()
            };
            (fitted(&o.dir, &seeds, o.quiet)?, "sts-lab bench --fitted")
        }
        None if o.scaling => (scaling()?, "sts-lab bench --scaling"),
        None if o.predict_only => (predict()?, "sts-lab bench --predict-only"),
        None => (run(&o.dir, o.quiet)?, "sts-lab bench"),
    };
    if o.markdown {
        return Ok(markdown(&results, &BenchContext::here(), command));
    }
    Ok(results
        .iter()
        .map(|r| {
            if o.json {
                format!(
                    "{{\"name\":\"{}\",\"seconds\":{:.3},\"items\":{},\"bytes\":{}}}\n",
                    r.name, r.seconds, r.items, r.bytes
                )
            } else {
                format!("{}\n", r.line())
            }
        })
        .collect())
}

/// One benchmark figure.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    pub name: String,
    pub seconds: f64,
    pub items: usize,
    pub bytes: u64,
}

impl BenchResult {
    /// One row of the Markdown table of [`markdown`].
    pub fn markdown_row(&self) -> String {
        let rate = |x: f64| if self.seconds > 0.0 { x / self.seconds } else { f64::NAN };
        let mb = self.bytes as f64 / 1e6;
        let (size, throughput) = match self.bytes {
            0 => ("".to_string(), "".to_string()),
            _ => (format!("{mb:.1}"), format!("{:.1}", rate(mb))),
        };
        format!(
            "| {} | {:.3} | {} | {:.1} | {size} | {throughput} |",
            self.name.replace('|', "/"),
            self.seconds,
            self.items,
            rate(self.items as f64)
        )
    }

    /// One line for the terminal.
    pub fn line(&self) -> String {
        format!(
            "{:<24} {:>8.2} s  {:>5} items  {:>8.1} MB  {:>7.1} MB/s  {:>7.2} items/s",
            self.name,
            self.seconds,
            self.items,
            self.bytes as f64 / 1e6,
            self.bytes as f64 / 1e6 / self.seconds,
            self.items as f64 / self.seconds
        )
    }
}

/// Where and when a benchmark ran, for [`markdown`].
#[derive(Debug, Clone, PartialEq)]
pub struct BenchContext {
    /// UTC date, `YYYY-MM-DD`.
    pub date: String,
    /// The commit of the working folder (`git rev-parse --short HEAD`), or `unknown`.
    pub commit: String,
    pub cores: usize,
    pub version: String,
}

impl BenchContext {
    /// Today (UTC), the working folder's commit and this machine's cores.
    pub fn here() -> BenchContext {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "--short", "HEAD"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_else(|| "unknown".into());
        BenchContext {
            date: utc_date(secs as i64),
            commit,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// The UTC date `YYYY-MM-DD` of `secs` since 1970-01-01 00:00 UTC.
///
/// ```
/// use sts_lab::stages::bench::utc_date;
/// assert_eq!(utc_date(0), "1970-01-01");
/// assert_eq!(utc_date(951_782_400), "2000-02-29");
/// ```
pub fn utc_date(secs: i64) -> String {
    chrono::DateTime::from_timestamp(secs, 0).map_or_else(|| "unknown".into(), |d| d.format("%Y-%m-%d").to_string())
}

/// A Markdown page of `results` measured in `context` by `command` (`sts-lab bench --markdown`
/// writes docs/performance.md).
pub fn markdown(results: &[BenchResult], context: &BenchContext, command: &str) -> String {
    let rows: Vec<String> = results.iter().map(BenchResult::markdown_row).collect();
    format!(
        "# Performance\n\n\
         Measured by `{command}` on {date}, sts-lab {version} at commit {commit}, on {cores} cores.\n\
         Regenerate it with `{command} --markdown`. The figures are\n\
         measurements, never pass/fail; machines are shared, so compare medians of paired runs.\n\n\
         | what | wall time (s) | items | items/s | MB | MB/s |\n\
         |---|---|---|---|---|---|\n\
         {}\n\n\
         Items: trials for synth and ingest, frames for fit-buttocks, samples for the evaluation of a\n\
         motion, whole-motion evaluations over every stage for a prediction case, repetitions for the\n\
         muscle micro-benchmarks. Other\n\
         measurements (the build, `.ci/run`, `all`, `departures`, sweeps, ingest against the twin's\n\
         truth) are in [measurements.md](measurements.md).\n",
        rows.join("\n"),
        date = context.date,
        version = context.version,
        commit = context.commit,
        cores = context.cores,
    )
}

/// Run the benchmarks in `dir` (a scratch directory, removed afterwards): synth writes the default
/// cohort, ingest reads it back, fit-buttocks fits the four models to it; then the figures of
/// [`predict`].
pub fn run(dir: &Path, quiet: bool) -> Result<Vec<BenchResult>> {
    crate::io::atomic::claim_scratch(dir)?;
    let raw = dir.join("raw_data");
    let t = Instant::now();
    let s = synth::run(&SynthOptions {
        out: Some(raw.clone()),
        quiet,
        ..Default::default()
    })?;
    let synth_result = BenchResult {
        name: "synth (default cohort)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: s.trials,
        bytes: s.export_bytes,
    };
    let out = dir.join("analysis/ingest");
    let mut ingest_results = vec![timed_ingest(&raw, &out, "LF CSV", quiet)?];
    for encoding in [Encoding::Crlf, Encoding::Tsv] {
        let copy = dir.join(encoding.name());
        encoded_copy(&raw, &copy, encoding)?;
        ingest_results.push(timed_ingest(
            &copy,
            &dir.join("scratch_ingest"),
            encoding.name(),
            quiet,
        )?);
        std::fs::remove_dir_all(&copy).map_err(|e| Error::io(&copy, e))?;
    }
    let t = Instant::now();
    let contact = out.join("seat_contact.csv");
    let b = fit_buttocks::run(&FitOptions {
        ingest: out,
        out: dir.join("analysis/buttocks"),
        experiment: None,
        force: false,
        quiet,
    })?;
    let fit_result = BenchResult {
        name: "fit-buttocks (4 models)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: b.fits.first().map_or(0, |f| f.frames),
        bytes: std::fs::metadata(&contact).map_or(0, |m| m.len()),
    };
    std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = vec![synth_result];
    out.extend(ingest_results);
    out.push(fit_result);
    out.extend(predict()?);
    Ok(out)
}

/// Repetitions of each ingest measurement (the median is reported, the range in the name).
const INGEST_REPEATS: usize = 3;

/// The encodings labs' tools write, for the ingest benchmark.
#[derive(Debug, Clone, Copy)]
enum Encoding {
    Crlf,
    Tsv,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Encoding::Crlf => "CRLF CSV",
            Encoding::Tsv => "LF TSV",
        }
    }

    fn convert(self, text: &str) -> String {
        match self {
            Encoding::Crlf => text.replace('\n', "\r\n"),
            Encoding::Tsv => text.replace(',', "\t"),
        }
    }
}

/// A copy of cohort `from` (without `_truth`) whose CSV files are in `encoding`.
fn encoded_copy(from: &Path, to: &Path, encoding: Encoding) -> Result<()> {
    std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
    for e in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
        let p = e.map_err(|e| Error::io(from, e))?.path();
        let dest = to.join(p.file_name().unwrap_or_default());
        if p.is_dir() {
            if !p.ends_with("_truth") {
                encoded_copy(&p, &dest, encoding)?;
            }
        } else if p.extension().is_some_and(|x| x == "csv") {
            let text = crate::io::text::read_text(&p)?;
            std::fs::write(&dest, encoding.convert(&text)).map_err(|e| Error::io(&dest, e))?;
        } else {
            std::fs::copy(&p, &dest).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}

/// Ingest of `raw` into `out`, [`INGEST_REPEATS`] times: the median, the range in the name.
fn timed_ingest(raw: &Path, out: &Path, what: &str, quiet: bool) -> Result<BenchResult> {
    let mut seconds = Vec::with_capacity(INGEST_REPEATS);
    let mut last = None;
    for _ in 0..INGEST_REPEATS {
        let t = Instant::now();
        last = Some(ingest::run(&IngestOptions {
            raw: raw.to_path_buf(),
            out: out.to_path_buf(),
            config: Default::default(),
            force: false,
            quiet,
        })?);
        seconds.push(t.elapsed().as_secs_f64());
    }
    seconds.sort_by(f64::total_cmp);
    let i = last.ok_or_else(|| Error::Bug("no ingest run".into()))?;
    let read: u64 = i
        .outcomes
        .iter()
        .flat_map(|o| o.input.files.paths())
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    Ok(BenchResult {
        name: format!(
            "ingest {what} (median of {INGEST_REPEATS}, {:.2}-{:.2} s)",
            seconds[0],
            seconds[INGEST_REPEATS - 1]
        ),
        seconds: crate::stats::median_sorted(&seconds).unwrap_or(0.0),
        items: i.outcomes.len(),
        bytes: read,
    })
}

/// The prediction figures: one evaluation, the Chapter 4 case on one core and on the whole
/// machine, the muscle-driven Chapter 5 case and the three Chapter 3 cases together on the whole
/// machine.
pub fn predict() -> Result<Vec<BenchResult>> {
    let mut out = vec![predict_evaluation()?];
    out.extend(muscles()?);
    out.push(predict_case("chapter4", Some(1))?);
    out.push(predict_case("chapter4", None)?);
    out.push(predict_case("chapter5", None)?);
    out.push(chapter_3()?);
    Ok(out)
}

/// The three Chapter 3 cases (Table 4.1's buttocks, 42 / 46 / 51 cm) in parallel on every core, as
/// `sts-lab predict` runs a study's cases; items are the whole-motion evaluations.
fn chapter_3() -> Result<BenchResult> {
    use rayon::prelude::*;
    let study = embedded_study("chapter3")?;
    let t = Instant::now();
    let runs: Vec<(f64, usize)> = study
        .cases
        .par_iter()
        .map(|case| {
            let (model, settings, initial) = problem(
                &study,
                case,
                &crate::predict::study::Buttocks::table_4_1(case.buttocks.model)?,
            )?;
            let p = crate::predict::routine::predict(&model, &initial, &settings);
            Ok((p.evaluation.cost, p.history.iter().map(|r| r.evaluations).sum()))
        })
        .collect::<Result<_>>()?;
    let costs: Vec<String> = runs.iter().map(|(c, _)| format!("{c:.0}")).collect();
    Ok(BenchResult {
        name: format!(
            "predict: chapter3's {} cases in parallel, costs {}",
            runs.len(),
            costs.join(" / ")
        ),
        seconds: t.elapsed().as_secs_f64(),
        items: runs.iter().map(|(_, e)| e).sum(),
        bytes: 0,
    })
}

/// Repetitions of the muscle micro-benchmarks (eq 5.9 by clarabel is ~100 times slower).
const MUSCLE_REPEATS: usize = 20_000;
const CLARABEL_REPEATS: usize = 500;
/// Timing only: a mid-rise posture (ankle, knee, hip flexion, deg) and active moments per leg
/// (N m: plantarflexor, knee and hip extensor) that the muscles can produce there.
const MID_RISE_DEG: [f64; 3] = [12.0, 70.0, 80.0];
const MID_RISE_Q_NM: [f64; 3] = [-15.0, -45.0, -35.0];

/// The Chapter 5 muscle model's per-sample work, timed: the moment arms of every muscle at one
/// posture (path lengths with wrapping, central differences), eq 5.12 (the active-set box QP, from
/// the lower bounds as the prediction runs it) and eq 5.9 (clarabel). Items are the repetitions.
fn muscles() -> Result<Vec<BenchResult>> {
    let (model, _, _) = study_case("chapter5")?;
    let m = model
        .muscles
        .ok_or_else(|| Error::Bug("the chapter5 study has no muscles".into()))?;
    let j = crate::body::JointAngles {
        ankle: MID_RISE_DEG[0].to_radians(),
        knee: MID_RISE_DEG[1].to_radians(),
        hip: MID_RISE_DEG[2].to_radians(),
    };
    let timed = |name: &str, n: usize, f: &dyn Fn()| {
        let t = Instant::now();
        (0..n).for_each(|_| f());
        BenchResult {
            name: name.into(),
            seconds: t.elapsed().as_secs_f64(),
            items: n,
            bytes: 0,
        }
    };
    let p = m.problem(j);
    if p.exact(&MID_RISE_Q_NM).is_none() {
        return Err(Error::Bug(
            "bench: eq 5.9 has no solution at the mid-rise posture".into(),
        ));
    }
    Ok(vec![
        timed("muscles: moment arms", MUSCLE_REPEATS, &|| {
            std::hint::black_box(m.model.moment_arms_m(std::hint::black_box(j)));
        }),
        timed("muscles: eq 5.12 (box QP)", MUSCLE_REPEATS, &|| {
            std::hint::black_box(p.relaxed(std::hint::black_box(&MID_RISE_Q_NM), m.rho, &p.f_min_n));
        }),
        timed("muscles: eq 5.9 (clarabel)", CLARABEL_REPEATS, &|| {
            std::hint::black_box(p.exact(std::hint::black_box(&MID_RISE_Q_NM)));
        }),
    ])
}

/// Evaluations timed for the predict figure.
const EVALUATIONS: usize = 200;

/// The problem of the first case of the embedded study `name` on its buttocks model's Table 4.1
/// parameters, as `sts-lab predict --table-4-1` builds it ([`problem`]).
fn study_case(name: &str) -> Result<Problem> {
    let study = embedded_study(name)?;
    let case = &study.cases[0]; // Study::parse: at least one case
    problem(
        &study,
        case,
        &crate::predict::study::Buttocks::table_4_1(case.buttocks.model)?,
    )
}

/// The embedded study `name` as `sts-lab predict` reads it: the default experiment's departures
/// overlaid on the study's own.
fn embedded_study(name: &str) -> Result<crate::predict::study::Study> {
    let mut study = (crate::predict::study::Study::embedded()?.into_iter())
        .find(|s| s.name == name)
        .ok_or_else(|| Error::Bug(format!("embedded studies: expected {name}")))?;
    study.departures = crate::experiment::load(None, None)?
        .experiment
        .departures
        .overlaid(&study.departures);
    Ok(study)
}

/// A case's prediction problem: its model, the routine settings and the initial controls.
type Problem = (
    crate::predict::PredictModel,
    crate::predict::routine::RoutineSettings,
    crate::predict::controls::Controls,
);

/// The problem of `case` of `study` on the buttocks `b` with the default experiment's `[predict]`
/// settings, built by the function `sts-lab predict` builds its cases with.
fn problem(
    study: &crate::predict::study::Study,
    case: &crate::predict::study::Case,
    b: &crate::predict::study::Buttocks,
) -> Result<Problem> {
    let settings = crate::experiment::load(None, None)?.experiment.predict.routine;
    crate::predict::case::case_problem(study, case, b, &settings)
}

/// The initial paths of the Chapter 4 case through the prediction model, timed over
/// [`EVALUATIONS`] evaluations; items are the time samples evaluated.
fn predict_evaluation() -> Result<BenchResult> {
    let (model, _, initial) = study_case("chapter4")?;
    let t = Instant::now();
    let mut samples = 0;
    for _ in 0..EVALUATIONS {
        samples += crate::predict::evaluate(&model, &initial.paths).samples.len();
    }
    Ok(BenchResult {
        name: "predict: evaluate a motion".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: samples,
        bytes: 0,
    })
}

/// The case of study `name` as `sts-lab predict` searches it (every start of the default
/// experiment's `[predict.search]` portfolio through the feasibility stage and the degree loop), in
/// a pool of `threads` (one core, or `None`: every core); items are the whole-motion evaluations of
/// every start's stages.
fn predict_case(name: &str, threads: Option<usize>) -> Result<BenchResult> {
    let (model, settings, initial) = study_case(name)?;
    timed_prediction(name, (&model, &initial, &settings), threads)
}

/// One search of `label`'s case (the portfolio of `settings` on the window of the initial
/// controls), timed in a pool of `threads` (`None`: every core).
fn timed_prediction(
    label: &str,
    (model, initial, settings): (
        &crate::predict::PredictModel,
        &crate::predict::controls::Controls,
        &crate::predict::routine::RoutineSettings,
    ),
    threads: Option<usize>,
) -> Result<BenchResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Bug(format!("thread pool: {e}")))?;
    let window = initial.paths[0].window;
    let t = Instant::now();
    let found = pool.install(|| crate::predict::search::search_portfolio(model, window, settings, Vec::new()));
    let seconds = t.elapsed().as_secs_f64();
    let p = found.starts[found.reported()]
        .prediction
        .as_ref()
        .ok_or_else(|| Error::Bug("the reported start has no prediction".into()))?;
    let degree = p.controls.paths[0].degree();
    let evaluations: usize = found
        .starts
        .iter()
        .filter_map(|s| s.prediction.as_ref())
        .flat_map(|p| p.history.iter().map(|r| r.evaluations))
        .sum();
    let cores = threads.map_or(format!("{} cores", pool.current_num_threads()), |n| {
        format!("{n} core(s)")
    });
    Ok(BenchResult {
        name: format!(
            "predict: {label} case with its {} starts on {cores}, degree {degree}, cost {:.0}, feasible {}",
            found.starts.len(),
            p.evaluation.cost,
            p.feasible
        ),
        seconds,
        items: evaluations,
        bytes: 0,
    })
}

/// Seeds of the synthetic cohorts [`fitted`] fits the buttocks on by default (not the default
/// experiment's own seed).
pub const FITTED_SEEDS: [u64; 10] = [3, 5, 7, 11, 13, 17, 19, 23, 29, 31];

/// Trials per participant of each fitted cohort (a small cohort: minutes for ten seeds).
const FITTED_TRIALS: usize = 3;

/// Runs of each case on each fitted buttocks; a seed's figure is their median (the machines are
/// shared: one run can be a quarter slower than the next).
const FITTED_REPEATS: usize = 3;

/// The prediction on buttocks a lab's own data would give: for each of `seeds`, synth writes a
/// cohort ([`FITTED_TRIALS`] trials per participant) in `dir`, ingest reads it and fit-buttocks
/// fits it; then the Chapter 4 and Chapter 5 cases run on the chosen fit (every core; Chapter 3's
/// studies use Table 4.1's buttocks, as the thesis does), [`FITTED_REPEATS`] times each. One
/// figure per seed and case (the median of its runs, with their range), then min/median/max per
/// case over the seeds. `dir` is removed afterwards.
pub fn fitted(dir: &Path, seeds: &[u64], quiet: bool) -> Result<Vec<BenchResult>> {
    let mut out = Vec::new();
    let mut per_case: Vec<(String, Vec<f64>)> = Vec::new();
    crate::io::atomic::claim_scratch(dir)?;
    for &seed in seeds {
        let buttocks = fitted_cohort(&dir.join(format!("seed_{seed}")), seed, quiet)?;
        for name in ["chapter4", "chapter5"] {
            let study = embedded_study(name)?;
            let case = &study.cases[0]; // Study::parse: at least one case
            let b = crate::predict::study::buttocks(&case.buttocks, &buttocks, false)?;
            let (model, settings, initial) = problem(&study, case, &b)?;
            let r = repeated_prediction(name, (&model, &initial, &settings))?;
            let (seconds, label) = (r.seconds, format!("{name} case"));
            out.push(BenchResult {
                name: format!("fitted seed {seed} ({}): {}", b.model.key(), r.name),
                ..r
            });
            match per_case.iter_mut().find(|(l, _)| *l == label) {
                Some((_, v)) => v.push(seconds),
                None => per_case.push((label, vec![seconds])),
            }
        }
    }
    std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    for (label, mut seconds) in per_case {
        seconds.sort_by(f64::total_cmp);
        let (min, max) = (seconds[0], seconds[seconds.len() - 1]);
        out.push(BenchResult {
            name: format!(
                "fitted buttocks, {} seeds: {label}, min {min:.2} s, max {max:.2} s (max/min {:.1}), median",
                seconds.len(),
                max / min
            ),
            seconds: crate::stats::median_sorted(&seconds).unwrap_or(0.0),
            items: seconds.len(),
            bytes: 0,
        });
    }
    Ok(out)
}

/// [`FITTED_REPEATS`] timed predictions of one case on every core: the median time, named with
/// the runs' range (the motion and its cost are the same each time).
fn repeated_prediction(
    label: &str,
    case: (
        &crate::predict::PredictModel,
        &crate::predict::controls::Controls,
        &crate::predict::routine::RoutineSettings,
    ),
) -> Result<BenchResult> {
    let runs = (0..FITTED_REPEATS)
        .map(|_| timed_prediction(label, case, None))
        .collect::<Result<Vec<_>>>()?;
    let mut seconds: Vec<f64> = runs.iter().map(|r| r.seconds).collect();
    seconds.sort_by(f64::total_cmp);
    let median = crate::stats::median_sorted(&seconds).unwrap_or(0.0);
    let (fastest, slowest) = (seconds[0], seconds[seconds.len() - 1]);
    let first = runs.into_iter().next().ok_or_else(|| Error::Bug("no run".into()))?;
    Ok(BenchResult {
        name: format!(
            "{} (median of {FITTED_REPEATS} runs, {fastest:.2}-{slowest:.2} s)",
            first.name
        ),
        seconds: median,
        ..first
    })
}

/// synth (seed `seed`, [`FITTED_TRIALS`] trials), ingest and fit-buttocks in `dir`: the folder
/// holding fit-buttocks' `chosen.toml`.
fn fitted_cohort(dir: &Path, seed: u64, quiet: bool) -> Result<std::path::PathBuf> {
    let raw = dir.join("raw_data");
    synth::run(&SynthOptions {
        out: Some(raw.clone()),
        seed: Some(seed),
        trials: Some(FITTED_TRIALS),
        quiet,
        ..Default::default()
    })?;
    let ingested = dir.join("analysis/ingest");
    ingest::run(&IngestOptions {
        raw,
        out: ingested.clone(),
        config: Default::default(),
        force: false,
        quiet,
    })?;
    let buttocks = dir.join("analysis/buttocks");
    fit_buttocks::run(&FitOptions {
        ingest: ingested,
        out: buttocks.clone(),
        experiment: None,
        force: false,
        quiet,
    })?;
    Ok(buttocks)
}

/// The scaling runs: (time samples over the window, highest degree).
const SCALING: [(usize, usize); 5] = [(251, 10), (501, 10), (1001, 10), (501, 8), (501, 12)];

/// How the Chapter 4 case (Table 4.1's buttocks, every core) grows with the number of time
/// samples (the model's step: the window over samples − 1) and with the highest degree of the
/// routine, for the runs of [`SCALING`].
pub fn scaling() -> Result<Vec<BenchResult>> {
    let (model, settings, initial) = study_case("chapter4")?;
    let window_s = initial.paths[0].window.window_s;
    SCALING
        .iter()
        .map(|&(samples, max_degree)| {
            let m = crate::predict::PredictModel {
                dt_s: window_s / (samples - 1) as f64,
                ..model.clone()
            };
            let s = crate::predict::routine::RoutineSettings {
                max_degree,
                ..settings.clone()
            };
            let initial = crate::predict::controls::initial_controls(&m, initial.paths[0].window);
            let label = format!("chapter4 ({samples} samples, max degree {max_degree})");
            timed_prediction(&label, (&m, &initial, &s), None)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row by hand: 10 MB in 2 s is 5 MB/s, 40 items in 2 s 20 items/s; no bytes, no MB cells.
    #[test]
    fn markdown_rows_by_hand() {
        let r = |bytes| BenchResult {
            name: "a | b".into(),
            seconds: 2.0,
            items: 40,
            bytes,
        };
        assert_eq!(
            r(10_000_000).markdown_row(),
            "| a / b | 2.000 | 40 | 20.0 | 10.0 | 5.0 |"
        );
        assert_eq!(r(0).markdown_row(), "| a / b | 2.000 | 40 | 20.0 |  |  |");
        let c = BenchContext {
            date: "2026-12-17".into(),
            commit: "abc1234".into(),
            cores: 2,
            version: "0.1.0".into(),
        };
        let md = markdown(&[r(0)], &c, "sts-lab bench");
        assert!(
            md.contains("on 2026-12-17, sts-lab 0.1.0 at commit abc1234, on 2 cores"),
            "{md}"
        );
        assert!(
            md.contains("| what | wall time (s) |") && md.contains("| a / b | 2.000 |"),
            "{md}"
        );
    }
}
