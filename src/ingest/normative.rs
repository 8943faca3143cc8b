//! `normative.toml`: the ingested cohort's event timing (s from event0), the normative timing
//! predictions are validated against, and the seat-off convention the events used.

use crate::data::EventStats;
use crate::error::Result;
use crate::events::{SeatOff, SeatOffChoice};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NormativeFile {
    /// The event names, event0..event5.
    pub events: Vec<String>,
    /// Accepted trials.
    pub trials: usize,
    /// Mean, SD, max and min of event0..event5 over the accepted trials (s, 4 decimals); absent
    /// when no trial was accepted.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub timing_s: Option<EventStats>,
    pub seat_off: SeatOffFile,
}

/// Seat-off (event2, eq 2.3): the lab's rule, the convention chosen and, per convention, the
/// median |event2 − contact loss| over the trials accepted with both.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeatOffFile {
    pub rule: String,
    pub chosen: String,
    pub trials: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub median_abs_event2_minus_contact_loss_s_applied: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub median_abs_event2_minus_contact_loss_s_reaction: Option<f64>,
}

/// `x` to 4 decimals, as the file holds it.
fn round4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

impl NormativeFile {
    /// The file of `trials` accepted trials with event timing `stats` and seat-off choice `c`.
    pub fn new(stats: Option<&EventStats>, trials: usize, c: &SeatOffChoice) -> NormativeFile {
        let r4 = |v: &[f64; 6]| v.map(round4);
        let median = |conv: SeatOff| {
            let k = SeatOff::ALL.iter().position(|s| *s == conv)?;
            c.median_abs_s[k].map(round4)
        };
        NormativeFile {
            events: crate::events::EVENT_NAMES.iter().map(|s| s.to_string()).collect(),
            trials,
            timing_s: stats.map(|s| EventStats {
                mean: r4(&s.mean),
                sd: r4(&s.sd),
                max: r4(&s.max),
                min: r4(&s.min),
            }),
            seat_off: SeatOffFile {
                rule: c.rule.key().into(),
                chosen: c.chosen.key().into(),
                trials: c.trials,
                median_abs_event2_minus_contact_loss_s_applied: median(SeatOff::Applied),
                median_abs_event2_minus_contact_loss_s_reaction: median(SeatOff::Reaction),
            },
        }
    }

    /// The file's text, after a header line.
    pub fn to_toml(&self) -> Result<String> {
        crate::io::toml_with_header(
            "# Event timing of the ingested cohort (s from event0), the normative timing predict compares with.\n",
            self,
        )
    }

    /// Read `normative.toml` at `path`.
    pub fn read(path: &Path) -> Result<NormativeFile> {
        crate::io::read_toml(path)
    }
}
