//! `sts-lab bench`: measured speed of the stages on the full default cohort. Figures, never
//! pass/fail.

use super::fit_buttocks::{self, FitOptions};
use super::ingest::{self, IngestOptions};
use super::synth::{self, SynthOptions};
use crate::error::{Error, Result};
use std::path::Path;
use std::time::Instant;

/// One benchmark figure.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    pub name: String,
    pub seconds: f64,
    pub items: usize,
    pub bytes: u64,
}

impl BenchResult {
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

/// Run the benchmarks in `dir` (a scratch directory, removed afterwards): synth writes the default
/// cohort, ingest reads it back, fit-buttocks fits the four models to it.
pub fn run(dir: &Path, quiet: bool) -> Result<Vec<BenchResult>> {
    let raw = dir.join("raw_data");
    let t = Instant::now();
    let s = synth::run(&SynthOptions {
        out: raw.clone(),
        quiet,
        ..Default::default()
    })?;
    let synth_result = BenchResult {
        name: "synth (default cohort)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: s.trials,
        bytes: s.export_bytes,
    };
    let t = Instant::now();
    let out = dir.join("analysis/ingest");
    let i = ingest::run(&IngestOptions {
        raw,
        out: out.clone(),
        config: Default::default(),
        quiet,
    })?;
    let read: u64 = i
        .outcomes
        .iter()
        .flat_map(|o| [&o.input.markers, &o.input.analog])
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let ingest_result = BenchResult {
        name: "ingest (default cohort)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: i.outcomes.len(),
        bytes: read,
    };
    let t = Instant::now();
    let contact = out.join("seat_contact.csv");
    let b = fit_buttocks::run(&FitOptions {
        ingest: out,
        out: dir.join("analysis/buttocks"),
        experiment: None,
        quiet,
    })?;
    let fit_result = BenchResult {
        name: "fit-buttocks (4 models)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: b.fits.first().map_or(0, |f| f.frames),
        bytes: std::fs::metadata(&contact).map_or(0, |m| m.len()),
    };
    std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    Ok(vec![
        synth_result,
        ingest_result,
        fit_result,
        predict_evaluation()?,
        predict_case()?,
    ])
}

/// The prediction figures: one evaluation, one whole case.
pub fn predict() -> Result<Vec<BenchResult>> {
    Ok(vec![predict_evaluation()?, predict_case()?])
}

/// Evaluations timed for the predict figure.
const EVALUATIONS: usize = 200;

/// The case of the embedded Chapter 4 study with its buttocks model's Table 4.1 parameters (the
/// thesis' own L, κ = 1), and its initial paths.
fn chapter_4_case() -> Result<(crate::predict::PredictModel, crate::predict::routine::Controls)> {
    use super::predict::{Buttocks, Study};
    let study = Study::embedded()?
        .into_iter()
        .find(|s| s.name == "chapter4")
        .ok_or_else(|| Error::Bug("embedded studies: expected chapter4".into()))?;
    let chair = study.cases[0].chair_height_m; // Study::parse: at least one case
    let model = Buttocks::table_4_1(study.buttocks.model)?.predict_model(chair, study.w_t_n2)?;
    let initial = crate::predict::routine::initial_controls(&model, crate::data::prediction_window()?);
    Ok((model, initial))
}

/// The initial paths of the Chapter 4 case through the prediction model, timed over
/// [`EVALUATIONS`] evaluations; items are the time samples evaluated.
fn predict_evaluation() -> Result<BenchResult> {
    let (model, initial) = chapter_4_case()?;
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

/// The whole routine (feasibility stage and degree-elevation loop, the default experiment's
/// `[predict]` settings) on the Chapter 4 case, on one core (a one-thread pool: the speed
/// figure); items are the whole-motion evaluations of its stages.
fn predict_case() -> Result<BenchResult> {
    let (model, initial) = chapter_4_case()?;
    let settings = super::experiment::load(None, None)?.experiment.predict.routine;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::Bug(format!("one-thread pool: {e}")))?;
    let t = Instant::now();
    let p = pool.install(|| crate::predict::routine::predict(&model, &initial, &settings));
    let seconds = t.elapsed().as_secs_f64();
    let degree = p.controls.paths[0].degree();
    Ok(BenchResult {
        name: format!(
            "predict: Ch 4 case on one core, degree {degree}, cost {:.0}, feasible {}",
            p.evaluation.cost, p.feasible
        ),
        seconds,
        items: p.history.iter().map(|r| r.evaluations).sum(),
        bytes: 0,
    })
}
