//! `sts-lab bench`: measured speed of the stages on the full default cohort (later issues add their
//! stages). Figures, never pass/fail.

use super::synth::{self, SynthOptions};
use crate::error::{Error, Result};
use std::path::PathBuf;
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

/// Run the benchmarks in `dir` (a scratch directory, removed afterwards).
pub fn run(dir: &std::path::Path, quiet: bool) -> Result<Vec<BenchResult>> {
    let out: PathBuf = dir.join("raw_data");
    let t = Instant::now();
    let s = synth::run(&SynthOptions {
        out: out.clone(),
        quiet,
        ..Default::default()
    })?;
    let synth_result = BenchResult {
        name: "synth (default cohort)".into(),
        seconds: t.elapsed().as_secs_f64(),
        items: s.trials,
        bytes: s.export_bytes,
    };
    std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    Ok(vec![synth_result])
}
