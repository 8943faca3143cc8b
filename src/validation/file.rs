//! `validation.toml`: one study's validation as written by `sts-lab validate` (and `predict
//! --validate`), and read by the report.

use super::{CaseValidation, EventComparison, Normative};
use crate::check::Check;
use crate::error::Result;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One study's validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyValidation {
    /// Whether the cohort compared with came from `sts-lab synth`.
    pub synthetic_cohort: bool,
    #[serde(default)]
    pub case: Vec<ValidatedCase>,
    /// Section 3.5's findings across the study's chairs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub chair_check: Vec<Check>,
}

/// One case's validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidatedCase {
    /// `study/case`.
    pub key: String,
    /// Joint-angle RMSE against the cohort's mean curves, deg (2 decimals).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rmse_deg: Option<JointsDeg>,
    /// Why no RMSE was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rmse_not_computed: Option<String>,
    /// Why the predicted events were not found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events_not_found: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventAgreement>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub check: Vec<Check>,
}

/// A value per joint, deg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointsDeg {
    pub ankle: f64,
    pub knee: f64,
    pub hip: f64,
}

/// One source's agreement with the predicted event1..event5 (relative to event0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventAgreement {
    pub source: String,
    pub within_sd: [bool; 5],
    pub within_range: [bool; 5],
    pub within_sd_count: usize,
    pub within_range_count: usize,
}

impl From<&EventComparison> for EventAgreement {
    fn from(e: &EventComparison) -> Self {
        let count = |b: &[bool; 5]| b.iter().filter(|x| **x).count();
        EventAgreement {
            source: e.source.clone(),
            within_sd: e.within_sd,
            within_range: e.within_range,
            within_sd_count: count(&e.within_sd),
            within_range_count: count(&e.within_range),
        }
    }
}

impl From<&CaseValidation> for ValidatedCase {
    fn from(c: &CaseValidation) -> Self {
        let round2 = |x: f64| (x * 100.0).round() / 100.0;
        ValidatedCase {
            key: c.key.clone(),
            rmse_deg: c.rmse_deg.as_ref().ok().map(|r| JointsDeg {
                ankle: round2(r[0]),
                knee: round2(r[1]),
                hip: round2(r[2]),
            }),
            rmse_not_computed: c.rmse_deg.as_ref().err().map(ToString::to_string),
            events_not_found: c.events.as_ref().err().map(ToString::to_string),
            events: c.events.iter().flatten().map(EventAgreement::from).collect(),
            check: c.checks.clone(),
        }
    }
}

impl StudyValidation {
    /// The validation of `cases` and the study's `chairs` checks against `n`.
    pub fn new(cases: &[CaseValidation], chairs: &[Check], n: &Normative) -> StudyValidation {
        StudyValidation {
            synthetic_cohort: n.synthetic,
            case: cases.iter().map(ValidatedCase::from).collect(),
            chair_check: chairs.to_vec(),
        }
    }

    /// The file's text: a header naming `study` and the cohort, then the tables.
    pub fn to_toml(&self, study: &str) -> Result<String> {
        let synthetic = if self.synthetic_cohort {
            " (normative cohort: SYNTHETIC, from sts-lab synth)"
        } else {
            ""
        };
        crate::io::toml_with_header(
            &format!("# sts-lab validate (or predict --validate): {study}{synthetic}\n"),
            self,
        )
    }

    /// Read `validation.toml` at `path`.
    pub fn read(path: &Path) -> Result<StudyValidation> {
        crate::io::read_toml(path)
    }
}
