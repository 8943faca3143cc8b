//! `case.toml`: what a case was predicted from (the case, its buttocks and departures) and the
//! controls the routine ended at, in full precision, so that its results can be rebuilt from files
//! alone: `sts-lab validate` evaluates the motion at the recorded controls instead of predicting
//! again.

use super::case::{assess, case_model, CaseResult};
use super::controls::{initial_controls, Controls};
use super::routine::Prediction;
use super::{evaluate, PredictModel};
use crate::departures::Choices;
use crate::error::{Error, Location, Result};
use crate::predict::study::{Buttocks, Case, Study};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The file name of a case's record, in its output folder.
pub const CASE_RECORD: &str = "case.toml";

/// One case's inputs and final controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    /// The study's name (its output folder).
    pub study: String,
    /// The case's position in its study: validation lists the cases in study order.
    pub case_order: usize,
    /// The study's cross-check targets ([`Study::peaks_lower_than`], [`Study::torque_cost_lower_than`]).
    pub peaks_lower_than: Option<String>,
    pub torque_cost_lower_than: Option<String>,
    /// Whether the routine found a motion with zero cost_error.
    pub feasible: bool,
    pub case: Case,
    pub buttocks: Buttocks,
    /// Every departure's alternative, as the case ran.
    pub departures: BTreeMap<String, String>,
    /// The controls the routine ended at.
    pub controls: Controls,
}

impl CaseRecord {
    /// The record of `r`, the result of `study`'s `case` with the buttocks `b`.
    pub fn new(study: &Study, case: &Case, b: &Buttocks, r: &CaseResult) -> CaseRecord {
        CaseRecord {
            study: study.name.clone(),
            case_order: study.cases.iter().position(|c| c.name == case.name).unwrap_or(0),
            peaks_lower_than: study.peaks_lower_than.clone(),
            torque_cost_lower_than: study.torque_cost_lower_than.clone(),
            feasible: r.prediction.feasible,
            case: case.clone(),
            buttocks: b.clone(),
            departures: study.departures.all().clone(),
            controls: r.prediction.controls.clone(),
        }
    }

    /// The record as TOML (every number in its shortest exact form).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Bug(format!("{CASE_RECORD}: {e}")))
    }

    /// Read a record; errors name the file and the line.
    pub fn read(path: &Path) -> Result<CaseRecord> {
        let bytes = crate::io::text::read_input(path, crate::io::text::MAX_SETTINGS_BYTES).map_err(|e| match e {
            Error::Io { source, .. } => Error::input(
                Location::file(path),
                format!("{source}; run `sts-lab predict` to write the case's {CASE_RECORD}"),
            ),
            e => e,
        })?;
        let text = crate::io::text::decode(bytes, path)?;
        let mut r: CaseRecord = toml::from_str(&text).map_err(|e| Error::input(Location::file(path), e.to_string()))?;
        // a sweep case's name keeps its axis' dotted parameter (`strength_scale.knee_extensors-0p5`)
        let folder = |n: &str| !n.starts_with('.') && crate::io::safe_name(&n.replace('.', "_"));
        for (what, name) in [("study", &r.study), ("case name", &r.case.name)] {
            if !folder(name) {
                return Err(Error::input(
                    Location::file(path),
                    format!("{what} '{name}': expected letters, digits, '_', '-' and '.' only, not first (it names an output folder)"),
                ));
            }
        }
        r.buttocks = r.buttocks.checked(path)?;
        r.check_numbers(path)?;
        Ok(r)
    }

    /// Every number of the case and its controls is one `predict` could have written: the chair,
    /// feet and friction within their plausibility gates, a positive tipping weight and duration,
    /// finite strengths, and controls over the prediction window with finite values; otherwise an
    /// error at `path` naming the key.
    fn check_numbers(&self, path: &Path) -> Result<()> {
        let bad = |m: String| Err(Error::input(Location::file(path), m));
        let c = &self.case;
        let gated = [
            ("chair_height_m", Some(c.chair_height_m)),
            ("foot_ap_m", c.foot_ap_m),
            ("seat_friction", c.seat_friction),
        ];
        for (quantity, v) in gated.into_iter().filter_map(|(q, v)| v.map(|v| (q, v))) {
            if let Err(m) = crate::plausibility::gate(quantity)?.check(v) {
                return bad(format!("[case] {m}"));
            }
        }
        for (key, v) in [("w_t_n2", c.w_t_n2), ("thesis_duration_s", c.thesis_duration_s)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("[case] {key} = {v}: expected a number of at least 0"));
            }
        }
        if let Some((name, v)) = c.strength_scales.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            return bad(format!(
                "[case] strength scale {name} = {v}: expected a number of at least 0"
            ));
        }
        let window = crate::data::prediction_window()?;
        for (k, p) in self.controls.paths.iter().enumerate() {
            if p.window != window {
                return bad(format!(
                    "[controls] path {}: window {} s with {} s at rest: expected the prediction window ({} s, {} s)",
                    k + 1,
                    p.window.window_s,
                    p.window.rest_s,
                    window.window_s,
                    window.rest_s
                ));
            }
            let values = [p.sit, p.stand]
                .into_iter()
                .chain(p.time_logits.iter().chain(&p.interior_values).copied());
            if let Some(v) = values.into_iter().find(|v| !v.is_finite()) {
                return bad(format!("[controls] path {}: {v}: expected finite values", k + 1));
            }
        }
        Ok(())
    }

    /// The case's results rebuilt from the record: its model from the inputs, the motion evaluated
    /// at the recorded controls, then the events, checks and muscle forces as `predict` derives
    /// them. The routine's history and solve time are not recorded (empty and NaN). `path` names
    /// the record in errors.
    pub fn replay(&self, path: &Path) -> Result<CaseResult> {
        let (study, model) = self.study_and_model(path)?;
        let initial = initial_controls(&model, crate::data::prediction_window()?);
        let prediction = Prediction {
            evaluation: evaluate(&model, &self.controls.paths),
            controls: self.controls.clone(),
            history: Vec::new(),
            feasible: self.feasible,
        };
        assess(&study, &self.case, model, initial, prediction, f64::NAN)
    }

    /// The model the case was predicted with, rebuilt from its inputs; `path` names the record in
    /// errors.
    pub fn model(&self, path: &Path) -> Result<PredictModel> {
        self.study_and_model(path).map(|(_, m)| m)
    }

    /// The case's one-case study and its model.
    fn study_and_model(&self, path: &Path) -> Result<(Study, PredictModel)> {
        let departures = self.departures.iter().try_fold(Choices::default(), |c, (k, v)| {
            c.choosing(k, v).map_err(|_| {
                Error::input(
                    Location::file(path),
                    format!("departures: no alternative {k} = \"{v}\""),
                )
            })
        })?;
        let study = Study::of_case(
            &self.study,
            self.case.clone(),
            departures,
            self.peaks_lower_than.clone(),
            self.torque_cost_lower_than.clone(),
        );
        let model = case_model(&study, &self.case, &self.buttocks)?;
        Ok((study, model))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::fit::Model;

    /// Every number comes back bit for bit, the awkward ones included.
    #[test]
    fn a_record_round_trips_exactly() {
        let study = Study::embedded().unwrap().remove(1);
        let case = study.cases[0].clone();
        let b = Buttocks::table_4_1(Model::MooneyRivlin).unwrap();
        let model = case_model(&study, &case, &b).unwrap();
        let mut controls = initial_controls(&model, crate::data::prediction_window().unwrap());
        let awkward = [
            0.1 + 0.2,
            1.0 / 3.0,
            -0.0,
            1e-300,
            f64::MIN_POSITIVE / 3.0,
            -123456.789e-5,
        ];
        controls.paths[1].time_logits = awkward.to_vec();
        controls.paths[2].interior_values = awkward.iter().map(|x| -x * std::f64::consts::PI).collect();
        let record = CaseRecord {
            study: study.name.clone(),
            case_order: 0,
            peaks_lower_than: None,
            torque_cost_lower_than: Some("chapter3/chair_46cm".into()),
            feasible: true,
            case,
            buttocks: b,
            departures: study.departures.all().clone(),
            controls,
        };
        let back: CaseRecord = toml::from_str(&record.to_toml().unwrap()).unwrap();
        let bits = |r: &CaseRecord| -> Vec<u64> {
            r.controls
                .paths
                .iter()
                .flat_map(|p| {
                    [p.sit, p.stand]
                        .into_iter()
                        .chain(p.time_logits.clone())
                        .chain(p.interior_values.clone())
                })
                .chain(r.buttocks.params.clone())
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&back), bits(&record));
        assert_eq!(back, record);
    }
}
