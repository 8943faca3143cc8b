//! The commands. Each stage reads only files written by earlier stages and owns its progress bars.

pub mod all;
pub mod bench;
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

/// Six event-time cells (s, 5 decimals), empty when there are no events.
pub(crate) fn event_cells(e: Option<&crate::events::TrialEvents>) -> Vec<String> {
    e.map_or_else(
        || vec![String::new(); 6],
        |ev| ev.times_s.iter().map(|t| crate::io::tables::num(*t, 5)).collect(),
    )
}
