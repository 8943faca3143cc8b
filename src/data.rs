//! Reference tables embedded in the binary, each with its source in the file itself
//! (`src/data/*.toml`). The project builds and runs without any file outside the repository.

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;

/// de Leva (1996) Table 4 segment parameters (female and male), with the transcription notes.
pub const DELEVA_TOML: &str = include_str!("data/deleva.toml");
/// Reference pelvis landmarks per pelvis type (assumed generic approximation, see the file).
pub const PELVIS_TOML: &str = include_str!("data/pelvis_reference.toml");
/// Numbers transcribed from the thesis (Tables A.1, 4.1, 4.2 and others).
pub const THESIS_TOML: &str = include_str!("data/thesis_tables.toml");
/// Body dimensions de Leva does not give (assumed, Winter 2009 proportions).
pub const BODY_ASSUMED_TOML: &str = include_str!("data/body_assumed.toml");

/// Parse one embedded table. A failure here is a bug (the tables ship with the binary).
pub fn parse<T: DeserializeOwned>(name: &str, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| Error::Bug(format!("embedded table {name}: {e}")))
}

/// Table 4.2 of the thesis: event times relative to event0 (s), two studies.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct EventTimingTable {
    pub kralj_1990: EventStats,
    pub thesis_experiment: EventStats,
}

/// Mean, SD, max and min of event0..event5 (s from event0).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct EventStats {
    pub mean: [f64; 6],
    pub sd: [f64; 6],
    pub max: [f64; 6],
    pub min: [f64; 6],
}

#[derive(serde::Deserialize)]
struct ThesisTables {
    table_4_2_event_timings_s: EventTimingTable,
}

/// Table 4.2 (thesis) as data.
pub fn table_4_2() -> Result<EventTimingTable> {
    Ok(parse::<ThesisTables>("thesis_tables.toml", THESIS_TOML)?.table_4_2_event_timings_s)
}
