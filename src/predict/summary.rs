//! `summary.toml` of a predicted case: its costs, events and checks, every stage the routine ran,
//! and every parameter of the model it used (docs/data-contract.md). Written and read through
//! these types, so the report draws from exactly what predict wrote.

use super::case::CaseResult;
use super::routine::{RoutineSettings, StageReport};
use super::search::{Optimum, StartRecord};
use super::PredictModel;
use crate::anatomy::Segment;
use crate::check::Check;
use crate::departures::Choices;
use crate::error::{Error, Location, Result};
use crate::predict::study::Buttocks;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One case's summary. Costs in N² m² s, times in s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Whether the routine found a motion with zero cost_error.
    pub feasible: bool,
    /// eq 3.15.
    pub cost_torque: f64,
    /// eq 3.14.
    pub cost_error: f64,
    /// eq 5.13's muscle term (0 without muscles).
    pub cost_muscles: f64,
    /// eq 3.16 (eq 5.13 with muscles).
    pub cost: f64,
    /// The paths' Bézier degree at the end.
    pub degree: usize,
    /// Quiet sitting's HAT inclination, rad (the relaxed one unless `[departures] sitting_hat = "fixed"`).
    pub sitting_hat_rad: f64,
    /// event5 - event0, s, when the events were found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    pub events: Events,
    /// Every departure's alternative, as the case ran (src/data/departures.toml).
    pub departures: BTreeMap<String, String>,
    #[serde(default)]
    pub check: Vec<Check>,
    /// Every distinct local optimum the case's search found, cheapest first (the first is the
    /// reported motion).
    #[serde(default, rename = "optimum")]
    pub optima: Vec<Optimum>,
    /// Every start of the case's portfolio and what became of it, in portfolio order.
    #[serde(default, rename = "start")]
    pub starts: Vec<StartRecord>,
    /// Every stage the routine ran from the reported start, in order.
    #[serde(default)]
    pub history: Vec<StageReport>,
    pub model: ModelParameters,
    pub routine: RoutineSettings,
}

/// The modified Kralj events (eqs 4.12-4.13) of the predicted feet reaction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Events {
    /// event0..event5, s from the window start (rounded to ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times_s: Option<[f64; 6]>,
    /// Why they were not found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_found: Option<String>,
}

/// Every parameter of the model a case used, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelParameters {
    /// The body's mass as the model carries it: two feet, two legs, two thighs and the HAT, kg.
    pub mass_kg: f64,
    pub gravity_m_s2: f64,
    pub chair_height_m: f64,
    /// IT relative to the hip joint centre in the HAT frame (forward normal, along the HAT), m.
    pub it_in_hat_m: [f64; 2],
    pub seat_friction: f64,
    pub seat_friction_velocity_m_s: f64,
    pub dt_s: f64,
    /// The weights of eq 3.14.
    pub weights: Weights,
    /// Per leg.
    pub leg: Segment,
    /// Per leg.
    pub thigh: Segment,
    pub hat: Segment,
    /// Both feet.
    pub foot: FootParameters,
    pub contact: Contact,
}

/// The weights of eq 3.14 (N² on the hip and tip errors in m, m² on the lift and slip errors in N).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    pub w_h_n2: f64,
    pub w_t_n2: f64,
    pub w_l_m2: f64,
    pub w_s_m2: f64,
}

/// Both feet: mass and the sole relative to the ankle joint centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootParameters {
    pub mass_kg: f64,
    pub heel_m: f64,
    pub toe_m: f64,
    pub ankle_height_m: f64,
    pub friction: f64,
}

/// The buttocks as the case used them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// `linear`, `neo_hookean`, `mooney_rivlin` or `ogden`.
    pub model: String,
    /// Where the parameters came from (a chosen.toml, or thesis Table 4.1).
    pub source: String,
    /// κ, the factor on the undeformed thickness.
    pub thickness_factor: f64,
    /// L, m.
    pub undeformed_thickness_m: f64,
    /// The model's parameters by name, in their units (src/data/buttocks_models.toml).
    pub parameters: BTreeMap<String, f64>,
}

impl Summary {
    /// The summary of case `r`, predicted on model `m` with buttocks `b`, `settings` and the
    /// departures `departures`.
    pub fn new(
        m: &PredictModel,
        b: &Buttocks,
        r: &CaseResult,
        settings: &RoutineSettings,
        departures: &Choices,
    ) -> Summary {
        let p = &r.prediction;
        let e = &p.evaluation;
        let events = match &r.events {
            Ok(ev) => Events {
                times_s: Some(ev.map(|t| (t * 1e3).round() / 1e3)),
                not_found: None,
            },
            Err(reason) => Events {
                times_s: None,
                not_found: Some(reason.to_string()),
            },
        };
        Summary {
            feasible: p.feasible,
            cost_torque: e.cost_torque,
            cost_error: e.cost_error,
            cost_muscles: e.cost_muscles,
            cost: e.cost,
            degree: p.controls.paths[0].degree(),
            sitting_hat_rad: p.controls.paths[2].sit,
            duration_s: r.duration_s(),
            events,
            departures: departures.all().clone(),
            check: r.checks.clone(),
            optima: r.optima.clone(),
            starts: r.starts.clone(),
            history: p.history.clone(),
            model: ModelParameters::new(m, b),
            routine: settings.clone(),
        }
    }

    /// The file's text: a header naming the case, then the tables.
    pub fn to_toml(&self, study: &str, case: &str) -> Result<String> {
        crate::io::toml_with_header(
            &format!("# sts-lab predict: {study} / {case} (units: N^2 m^2 s for costs, s for times)\n"),
            self,
        )
    }

    /// Read `summary.toml` at `path`. A cost that is not a finite number of at least 0 (each is a
    /// sum of squares, eqs 3.14-3.16 and 5.13), a HAT angle, duration or model mass that is not a
    /// finite number, or event times that are not six finite times in order, is an error at `path`
    /// naming the key.
    pub fn read(path: &Path) -> Result<Summary> {
        let s: Summary = crate::io::read_toml(path)?;
        s.check_numbers()
            .map_err(|what| Error::input(Location::file(path), what))?;
        Ok(s)
    }

    fn check_numbers(&self) -> std::result::Result<(), String> {
        let costs = [
            ("cost_torque", self.cost_torque),
            ("cost_error", self.cost_error),
            ("cost_muscles", self.cost_muscles),
            ("cost", self.cost),
        ];
        if let Some((k, v)) = costs.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!(
                "{k} = {v}: expected a finite cost of at least 0 (a sum of squares)"
            ));
        }
        if !self.sitting_hat_rad.is_finite() {
            return Err(format!(
                "sitting_hat_rad = {}: expected a finite angle",
                self.sitting_hat_rad
            ));
        }
        if let Some(d) = self.duration_s.filter(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(format!("duration_s = {d}: expected a finite duration of at least 0 s"));
        }
        if let Some(t) = self.events.times_s {
            if !(t.iter().all(|v| v.is_finite()) && t.windows(2).all(|w| w[0] <= w[1])) {
                return Err(format!(
                    "[events] times_s = {t:?}: expected six finite times in order (event0 to event5)"
                ));
            }
        }
        let m = self.model.mass_kg;
        if !(m.is_finite() && m > 0.0) {
            return Err(format!("[model] mass_kg = {m}: expected a positive mass"));
        }
        Ok(())
    }

    /// The predicted events (event0..event5, s), or an error saying why there are none.
    pub fn event_times_s(&self, path: &Path) -> Result<[f64; 6]> {
        self.events.times_s.ok_or_else(|| {
            Error::input(
                Location::file(path),
                format!(
                    "[events] has no times_s: the predicted Kralj events were not found ({})",
                    self.events.not_found.as_deref().unwrap_or("no reason given")
                ),
            )
        })
    }
}

impl ModelParameters {
    fn new(m: &PredictModel, b: &Buttocks) -> ModelParameters {
        let f = &m.foot;
        ModelParameters {
            mass_kg: m.body.segment_mass_kg(),
            gravity_m_s2: m.chain.gravity_m_s2,
            chair_height_m: m.chair_height_m,
            it_in_hat_m: [m.it_in_hat_m[0], m.it_in_hat_m[1]],
            seat_friction: m.seat_friction,
            seat_friction_velocity_m_s: m.seat_friction_velocity_m_s,
            dt_s: m.dt_s,
            weights: Weights {
                w_h_n2: m.weights.hip,
                w_t_n2: m.weights.tip,
                w_l_m2: m.weights.lift,
                w_s_m2: m.weights.slip,
            },
            leg: m.chain.leg,
            thigh: m.chain.thigh,
            hat: m.chain.hat,
            foot: FootParameters {
                mass_kg: m.body.foot.mass_kg,
                heel_m: f.heel_m,
                toe_m: f.toe_m,
                ankle_height_m: f.ankle_height_m,
                friction: f.friction,
            },
            contact: Contact {
                model: b.model.key().into(),
                source: b.source.clone(),
                thickness_factor: b.thickness_factor,
                undeformed_thickness_m: m.buttocks.undeformed_thickness_m,
                parameters: b
                    .model
                    .named(&b.params)
                    .into_iter()
                    .map(|(k, v)| (k.into(), v))
                    .collect(),
            },
        }
    }
}
