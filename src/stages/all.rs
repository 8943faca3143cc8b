//! `sts-lab all`: the whole chain on the embedded default experiment (so far: synth, ingest,
//! fit-buttocks, predict --validate, report).

use super::fit_buttocks::{self, FitOptions};
use super::ingest::{self, IngestOptions, IngestSummary};
use super::predict::{self, PredictOptions};
use super::synth::{self, SynthOptions, SynthSummary};
use crate::contact::population::PopulationFit;
use crate::error::Result;
use crate::predict::case::CaseResult;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `sts-lab all`.
#[derive(Debug, Clone, clap::Args)]
pub struct AllOptions {
    /// Project root holding raw_data/, analysis/, reports/ (written under it).
    #[arg(long, default_value = ".")]
    pub root: PathBuf,
    /// Print the wall time of each stage.
    #[arg(long)]
    pub timings: bool,
    /// Replace output folders that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Wall time of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTiming {
    pub stage: &'static str,
    pub seconds: f64,
}

/// What `all` did.
#[derive(Debug, Clone)]
pub struct AllSummary {
    pub synth: SynthSummary,
    pub ingest: IngestSummary,
    pub buttocks: PopulationFit,
    pub predictions: Vec<CaseResult>,
    /// The validation (`predict --validate`): its printed table and checks.
    pub validation: super::validate::Validated,
    pub report: super::report::ReportSummary,
    pub timings: Vec<StageTiming>,
}

/// Run every stage in order: synth, ingest, fit-buttocks, predict --validate, report. The root's
/// parent must exist (a mistyped `--root` is an error, not a new folder tree). The stages run with
/// the root as the working folder, so every path the outputs record is relative to the root and
/// the same run in two folders writes byte-identical files.
pub fn run(opts: &AllOptions) -> Result<AllSummary> {
    let parent = opts.root.parent().filter(|p| !p.as_os_str().is_empty());
    if parent.is_some_and(|p| !p.is_dir()) {
        return Err(crate::Error::input(
            crate::error::Location::file(&opts.root),
            "--root: its parent folder does not exist; expected an existing folder or a new one inside an existing folder",
        ));
    }
    std::fs::create_dir_all(&opts.root).map_err(|e| crate::Error::io(&opts.root, e))?;
    let here = std::env::current_dir().map_err(|e| crate::Error::io(Path::new("."), e))?;
    std::env::set_current_dir(&opts.root).map_err(|e| crate::Error::io(&opts.root, e))?;
    let summary = run_in_root(opts.force, opts.quiet);
    std::env::set_current_dir(&here).map_err(|e| crate::Error::io(&here, e))?;
    let mut summary = summary?;
    summary.report.index = opts.root.join(&summary.report.index);
    Ok(summary)
}

/// The console text of a run: every stage's summary (none when `quiet`) and, with `timings`, the
/// wall time of each stage.
pub fn console(s: &AllSummary, opts: &AllOptions) -> Result<String> {
    let mut said = String::new();
    if !opts.quiet {
        said += &format!(
            "all: synth {} trials ({} defective)\n",
            s.synth.trials, s.synth.defective
        );
        said += &super::ingest::report(&s.ingest)?;
        said += &super::fit_buttocks::report(&s.buttocks)?;
        said += &predict::report(&s.predictions);
        said += &s.validation.text;
        said += &format!(
            "all: report with {} figures ({} skipped): {}\n",
            s.report.figures.len(),
            s.report.skipped.len(),
            s.report.index.display()
        );
        said += &format!("all: {}\n", super::validate::count_all(&s.predictions, &s.validation));
    }
    if opts.timings {
        for st in &s.timings {
            said += &format!("timing {:<12} {:>8.2} s\n", st.stage, st.seconds);
        }
    }
    Ok(said)
}

/// The chain in the working folder.
fn run_in_root(force: bool, quiet: bool) -> Result<AllSummary> {
    let root = Path::new("");
    let opts = AllOptions {
        root: root.to_path_buf(),
        timings: false,
        force,
        quiet,
    };
    let raw = opts.root.join("raw_data");
    let t = Instant::now();
    let s = synth::run(&SynthOptions {
        out: Some(raw.clone()),
        quiet: opts.quiet,
        ..Default::default()
    })?;
    let t_synth = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let out = opts.root.join("analysis/ingest");
    let i = ingest::run(&IngestOptions {
        raw,
        out: out.clone(),
        config: Default::default(),
        force,
        quiet: opts.quiet,
    })?;
    let t_ingest = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let buttocks = opts.root.join("analysis/buttocks");
    let b = fit_buttocks::run(&FitOptions {
        ingest: out.clone(),
        out: buttocks.clone(),
        experiment: None,
        force,
        quiet: opts.quiet,
    })?;
    let t_fit = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let predict_out = opts.root.join("analysis/predict");
    let predictions = predict::run(&PredictOptions {
        studies: Vec::new(),
        buttocks,
        out: predict_out.clone(),
        experiment: None,
        table_4_1: false,
        force,
        validate: true,
        ingest: out.clone(),
        quiet: opts.quiet,
    })?;
    let t_predict = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let validation = super::validate::run(&predictions, &out, &predict_out)?;
    let t_validate = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let report = super::report::run(&super::report::ReportOptions {
        single_file: false,
        analysis: opts.root.join("analysis"),
        out: opts.root.join("reports"),
        force,
        quiet: opts.quiet,
    })?;
    let timings = vec![
        StageTiming {
            stage: "synth",
            seconds: t_synth,
        },
        StageTiming {
            stage: "ingest",
            seconds: t_ingest,
        },
        StageTiming {
            stage: "fit-buttocks",
            seconds: t_fit,
        },
        StageTiming {
            stage: "predict",
            seconds: t_predict,
        },
        StageTiming {
            stage: "validate",
            seconds: t_validate,
        },
        StageTiming {
            stage: "report",
            seconds: t.elapsed().as_secs_f64(),
        },
    ];
    Ok(AllSummary {
        synth: s,
        ingest: i,
        buttocks: b,
        predictions,
        validation,
        report,
        timings,
    })
}
