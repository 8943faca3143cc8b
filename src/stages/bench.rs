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
    Ok(vec![synth_result, ingest_result, fit_result])
}
