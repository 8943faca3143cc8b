//! `sts-lab all`: the whole chain on the embedded default experiment (so far: synth).

use super::synth::{self, SynthOptions, SynthSummary};
use crate::error::Result;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `sts-lab all`.
#[derive(Debug, Clone)]
pub struct AllOptions {
    /// Project root: raw_data/, analysis/ and reports/ are written under it.
    pub root: PathBuf,
    pub quiet: bool,
}

/// Wall time of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTiming {
    pub stage: &'static str,
    pub seconds: f64,
}

/// Run every stage that exists, in order; returns the synth summary and the per-stage timings.
pub fn run(opts: &AllOptions) -> Result<(SynthSummary, Vec<StageTiming>)> {
    let t = Instant::now();
    let s = synth::run(&SynthOptions {
        out: opts.root.join("raw_data"),
        quiet: opts.quiet,
        ..Default::default()
    })?;
    Ok((
        s,
        vec![StageTiming {
            stage: "synth",
            seconds: t.elapsed().as_secs_f64(),
        }],
    ))
}
