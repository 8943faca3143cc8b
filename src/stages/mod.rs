//! The commands. Each stage reads only files written by earlier stages and owns its progress bars.

pub mod all;
pub mod bench;
mod continuation;
pub mod departures;
pub mod export;
pub mod fit_buttocks;
pub mod ingest;
pub mod predict;
pub mod predict_muscles;
pub mod progress;
mod provenance;
pub mod report;
pub mod sweep;
pub mod synth;
pub mod validate;

/// `out` taken as a stage's output folder ([`crate::io::OutputDir::begin`]): clear of `inputs` (an
/// option that names no input is `None`), replacing a folder sts-lab did not write only when
/// `force`.
pub(crate) fn output_dir(
    out: &std::path::Path,
    inputs: &[Option<&std::path::Path>],
    force: bool,
) -> crate::Result<crate::io::OutputDir> {
    let inputs: Vec<&std::path::Path> = inputs.iter().flatten().copied().collect();
    let claim = crate::io::Claim {
        inputs: &inputs,
        replace_unmarked: force,
    };
    crate::io::OutputDir::begin(out, &claim)
}

/// Six event-time cells (s, 5 decimals), empty when there are no events.
pub(crate) fn event_cells(e: Option<&crate::events::TrialEvents>) -> Vec<String> {
    e.map_or_else(
        || vec![String::new(); 6],
        |ev| ev.times_s.iter().map(|t| crate::io::tables::num(*t, 5)).collect(),
    )
}
