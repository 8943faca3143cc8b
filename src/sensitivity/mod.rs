//! The sensitivity study of the departures (`sts-lab departures`): the default pipeline once, then
//! once per departure with its switch at each of its other alternatives. This module plans the runs
//! and tabulates what each changes; the stage runs them, reusing every stage a switch does not touch.
//!
//! Tables: `results` has one row per run (the default first) with the fitted buttocks and, per
//! prediction case, its outcome; `changes` has one row per run, case output and change from the
//! default run (long form, for the report's tornado figures and for R or pandas).

pub mod pipeline;

use crate::departures::{registry, Choices};
use crate::error::Result;
use crate::io::tables::{num, CsvTable, ParquetColumn};
use crate::predict::case::CaseResult;
use crate::predict::muscle_forces::{most_loaded, MOMENTS_PRODUCIBLE};

/// One run of the study: every default (`departure` `None`), or one departure at one alternative.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The departure flipped and its alternative.
    pub departure: Option<(String, String)>,
}

impl Run {
    /// `key = alternative`, or `default`.
    pub fn label(&self) -> String {
        match &self.departure {
            Some((k, a)) => format!("{k} = {a}"),
            None => "default".into(),
        }
    }

    /// `base` (an experiment's or a study's choices) with this run's departure flipped.
    pub fn choices(&self, base: &Choices) -> Result<Choices> {
        match &self.departure {
            Some((k, a)) => base.choosing(k, a),
            None => Ok(base.clone()),
        }
    }
}

/// The runs: the default, then per departure (registry order) every alternative other than the
/// one `base` chooses.
///
/// ```
/// use sts_lab::{departures::Choices, sensitivity::plan};
/// let runs = plan(&Choices::default()).unwrap();
/// assert_eq!(runs[0].label(), "default");
/// assert!(runs.iter().any(|r| r.label() == "solver = weighted_sum"));
/// assert!(!runs.iter().any(|r| r.label() == "solver = feasible_sqp")); // the default itself
/// ```
pub fn plan(base: &Choices) -> Result<Vec<Run>> {
    let mut runs = vec![Run { departure: None }];
    for d in registry()? {
        for a in d
            .alternatives
            .iter()
            .filter(|a| Some(a.name.as_str()) != base.named(&d.key))
        {
            runs.push(Run {
                departure: Some((d.key.clone(), a.name.clone())),
            });
        }
    }
    Ok(runs)
}

/// The departures of `choices` a prediction case depends on, as `key=alternative;...`: every
/// departure set in studies, less the muscle ones for a torque-driven case (`muscles` false). Two
/// runs whose case has the same buttocks and the same text predict the same motion.
pub fn case_identity(choices: &Choices, muscles: bool) -> Result<String> {
    let keys: Vec<String> = registry()?
        .iter()
        .filter(|d| d.set_in == "study" && (muscles || d.stage != "predict (muscles)"))
        .map(|d| format!("{}={}", d.key, choices.named(&d.key).unwrap_or_default()))
        .collect();
    Ok(keys.join(";"))
}

/// The fitted buttocks of a run: the chosen model and its parameters (model order, each named with
/// its unit: `mu1_n`, `c_ns_per_m`) with the thickness factor.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOutcome {
    pub model: String,
    pub params: Vec<(String, f64)>,
    pub thickness_factor: f64,
}

/// What one prediction case gave.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutcome {
    /// Rose: ends standing with zero cost_error and, muscle-driven, eq 5.9 solvable at every
    /// sample (the muscles produce the moments); otherwise why not (the failed checks).
    pub rose: bool,
    pub why_not: String,
    /// eq 3.15 (as the run reads it), eq 3.14, eq 3.16 (eq 5.13), N² m² s.
    pub cost_torque: f64,
    pub cost_error: f64,
    pub cost: f64,
    /// event0..event5, s (`None` when the events were not found).
    pub events_s: Option<[f64; 6]>,
    /// Peak |active moment| per joint (ankle, knee, hip), N m per leg.
    pub peak_active_nm: [f64; 3],
    /// Peak forward inclination of the HAT from the vertical over the window, deg.
    pub peak_trunk_flexion_deg: f64,
    /// Joint-angle RMSE against the run's cohort (ankle, knee, hip), deg.
    pub rmse_deg: Option<[f64; 3]>,
    /// Chapter 5: the three most loaded muscles (mean F/F_max event0-event5), most loaded first.
    pub top_muscles: Vec<String>,
    /// Peak active moment over the muscles' capacity per joint (ankle, knee, hip), dimensionless.
    pub capacity_ratio: [f64; 3],
    /// Why the routine's last stage stopped.
    pub solver_status: String,
    /// Whole-motion evaluations over every stage.
    pub evaluations: usize,
}

/// One run's outcome: the stages it ran itself (not reused), its fit and its cases (`study/case`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    pub run: Run,
    pub reran: String,
    pub fit: Result<FitOutcome>,
    pub cases: Vec<(String, Result<CaseOutcome>)>,
}

/// A cell of a results table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Cell {
    Number(Option<f64>),
    Text(String),
}

const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

/// The named cells of one case's outcome, under the column prefix `p` (`study.case.`).
pub(crate) fn case_cells(p: &str, o: Option<&CaseOutcome>, out: &mut Vec<(String, Cell)>) {
    let n = |name: &str, v: Option<f64>| (format!("{p}{name}"), Cell::Number(v));
    let t = |name: &str, v: String| (format!("{p}{name}"), Cell::Text(v));
    out.push(t("rose", o.map_or(String::new(), |c| c.rose.to_string())));
    out.push(t("why_not", o.map_or("not predicted".into(), |c| c.why_not.clone())));
    out.push(n("cost_torque_n2m2s", o.map(|c| c.cost_torque)));
    out.push(n("cost_error_n2m2s", o.map(|c| c.cost_error)));
    out.push(n("cost_n2m2s", o.map(|c| c.cost)));
    let events = o.and_then(|c| c.events_s);
    out.push(n("duration_s", events.map(|e| e[5] - e[0])));
    for k in 1..6 {
        out.push(n(&format!("interval{k}_s"), events.map(|e| e[k] - e[k - 1])));
    }
    for (j, joint) in JOINTS.iter().enumerate() {
        out.push(n(&format!("peak_{joint}_nm"), o.map(|c| c.peak_active_nm[j])));
    }
    out.push(n("peak_trunk_flexion_deg", o.map(|c| c.peak_trunk_flexion_deg)));
    for (j, joint) in JOINTS.iter().enumerate() {
        out.push(n(&format!("capacity_ratio_{joint}"), o.map(|c| c.capacity_ratio[j])));
    }
    for (j, joint) in JOINTS.iter().enumerate() {
        out.push(n(
            &format!("rmse_{joint}_deg"),
            o.and_then(|c| c.rmse_deg).map(|r| r[j]),
        ));
    }
    out.push(t("top_muscles", o.map_or(String::new(), |c| c.top_muscles.join(" "))));
    out.push(t("solver_status", o.map_or(String::new(), |c| c.solver_status.clone())));
    out.push(t("evaluations", o.map_or(String::new(), |c| c.evaluations.to_string())));
}

/// Every run's row as named cells, all rows with the same names: the union of the fitted
/// parameters' names and of the cases, in order of first appearance.
fn rows(outcomes: &[RunOutcome]) -> Vec<Vec<(String, Cell)>> {
    let mut params: Vec<String> = Vec::new();
    let mut cases: Vec<String> = Vec::new();
    for o in outcomes {
        for (name, _) in o.fit.iter().flat_map(|f| &f.params) {
            if !params.contains(name) {
                params.push(name.clone());
            }
        }
        for (key, _) in &o.cases {
            if !cases.contains(key) {
                cases.push(key.clone());
            }
        }
    }
    outcomes
        .iter()
        .map(|o| {
            let (key, alternative) = o.run.departure.clone().unwrap_or(("default".into(), String::new()));
            let mut row = vec![
                ("departure".to_string(), Cell::Text(key)),
                ("alternative".to_string(), Cell::Text(alternative)),
                ("reran".to_string(), Cell::Text(o.reran.clone())),
            ];
            let fit = o.fit.as_ref().ok();
            row.push((
                "fit.model".into(),
                Cell::Text(fit.map_or(String::new(), |f| f.model.clone())),
            ));
            row.push((
                "fit.thickness_factor".into(),
                Cell::Number(fit.map(|f| f.thickness_factor)),
            ));
            for name in &params {
                let v = fit.and_then(|f| f.params.iter().find(|(n, _)| n == name).map(|(_, v)| *v));
                row.push((format!("fit.{name}"), Cell::Number(v)));
            }
            for key in &cases {
                let c = o
                    .cases
                    .iter()
                    .find(|(k, _)| k == key)
                    .and_then(|(_, c)| c.as_ref().ok());
                let why = o
                    .cases
                    .iter()
                    .find(|(k, _)| k == key)
                    .and_then(|(_, c)| c.as_ref().err());
                let prefix = format!("{}.", key.replace('/', "."));
                let start = row.len();
                case_cells(&prefix, c, &mut row);
                if let Some(e) = why {
                    row[start + 1].1 = Cell::Text(e.to_string());
                }
            }
            row
        })
        .collect()
}

/// Decimals of the numbers in the tables (costs to 1e-6 N² m² s, times to 1 µs).
const DECIMALS: usize = 6;

/// The results table as CSV: one row per run.
pub fn results_csv(outcomes: &[RunOutcome]) -> Result<String> {
    cells_csv(&rows(outcomes))
}

/// The results table as Parquet (numbers as nullable doubles, the rest as text).
pub fn results_parquet(outcomes: &[RunOutcome]) -> Result<Vec<u8>> {
    cells_parquet(&rows(outcomes))
}

/// Rows of named cells (all rows with the same names) as CSV.
pub(crate) fn cells_csv(rows: &[Vec<(String, Cell)>]) -> Result<String> {
    let header: Vec<&str> = rows
        .first()
        .map_or(Vec::new(), |r| r.iter().map(|(n, _)| n.as_str()).collect());
    let mut t = CsvTable::new(&header);
    for r in rows {
        t.push(
            r.iter()
                .map(|(_, c)| match c {
                    Cell::Number(v) => v.map_or(String::new(), |v| num(v, DECIMALS)),
                    Cell::Text(s) => s.clone(),
                })
                .collect(),
        );
    }
    t.to_csv()
}

/// Rows of named cells as Parquet (numbers as nullable doubles, the rest as text).
pub(crate) fn cells_parquet(rows: &[Vec<(String, Cell)>]) -> Result<Vec<u8>> {
    let names: Vec<String> = rows
        .first()
        .map_or(Vec::new(), |r| r.iter().map(|(n, _)| n.clone()).collect());
    let columns = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let column = match rows[0][k].1 {
                Cell::Number(_) => ParquetColumn::OptF64(
                    rows.iter()
                        .map(|r| match &r[k].1 {
                            Cell::Number(v) => *v,
                            Cell::Text(_) => None,
                        })
                        .collect(),
                ),
                Cell::Text(_) => ParquetColumn::Str(
                    rows.iter()
                        .map(|r| match &r[k].1 {
                            Cell::Text(s) => s.clone(),
                            Cell::Number(_) => String::new(),
                        })
                        .collect(),
                ),
            };
            (name.as_str(), column)
        })
        .collect();
    crate::io::tables::parquet_bytes(columns)
}

/// The changes as CSV: per run other than the default, per numeric output where both it and the
/// default have a value: departure, alternative, output, the default's value, the run's, the change
/// and the change relative to |default| (empty when the default is 0).
pub fn changes_csv(outcomes: &[RunOutcome]) -> Result<String> {
    let rows = rows(outcomes);
    let mut t = CsvTable::new(&[
        "departure",
        "alternative",
        "output",
        "default",
        "value",
        "change",
        "relative_change",
    ]);
    let Some((default, others)) = rows.split_first() else {
        return t.to_csv();
    };
    for r in others {
        let text = |k: usize| match &r[k].1 {
            Cell::Text(s) => s.clone(),
            Cell::Number(_) => String::new(),
        };
        for (k, (name, cell)) in r.iter().enumerate() {
            if let (Cell::Number(Some(v)), Cell::Number(Some(d))) = (cell, &default[k].1) {
                let relative = if *d == 0.0 { f64::NAN } else { (v - d) / d.abs() };
                t.push(vec![
                    text(0),
                    text(1),
                    name.clone(),
                    num(*d, DECIMALS),
                    num(*v, DECIMALS),
                    num(v - d, DECIMALS),
                    num(relative, DECIMALS),
                ]);
            }
        }
    }
    t.to_csv()
}

/// One case's outcome from its prediction, validated against `normative` (the joint-angle RMSE
/// against the cohort's curves when ingested). It rose when it ends standing with zero cost_error
/// and, muscle-driven, the muscles produce the moments at every sample.
pub fn case_outcome(r: &CaseResult, normative: &crate::validation::Normative) -> Result<CaseOutcome> {
    let window = crate::data::prediction_window()?;
    let v = crate::validation::validate_case(r, normative, window)?;
    let e = &r.prediction.evaluation;
    // rose: ends standing with zero cost_error and, muscle-driven, the muscles produce the moments
    let failed: Vec<String> = r
        .checks
        .iter()
        .enumerate()
        .filter(|(k, c)| *k == 0 || c.name == MOMENTS_PRODUCIBLE)
        .filter(|(_, c)| !c.pass)
        .map(|(_, c)| format!("{}: {}", c.name, c.detail))
        .collect();
    let top_muscles = match (&r.model.muscles, &r.muscles) {
        (Some(m), Some((forces, _))) => {
            let span = r.events.as_ref().map_or((0.0, window.window_s), |ev| (ev[0], ev[5]));
            most_loaded(m, e, forces, span).into_iter().map(String::from).collect()
        }
        _ => Vec::new(),
    };
    Ok(CaseOutcome {
        rose: failed.is_empty(),
        why_not: failed.join("; "),
        cost_torque: e.cost_torque,
        cost_error: e.cost_error,
        cost: e.cost,
        events_s: r.events.as_ref().ok().copied(),
        peak_active_nm: r.peak_active_nm(),
        peak_trunk_flexion_deg: e
            .samples
            .iter()
            .map(|s| s.state.phi[2].to_degrees())
            .fold(f64::NEG_INFINITY, f64::max),
        rmse_deg: v.rmse_deg.ok(),
        top_muscles,
        capacity_ratio: v.capacity_ratio,
        solver_status: r
            .prediction
            .history
            .last()
            .map_or(String::new(), |h| h.outcome.termination.to_string()),
        evaluations: r.prediction.history.iter().map(|h| h.evaluations).sum(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(cost: f64, duration: f64) -> CaseOutcome {
        CaseOutcome {
            rose: true,
            why_not: String::new(),
            cost_torque: cost,
            cost_error: 0.0,
            cost,
            events_s: Some([0.5, 0.7, 1.0, 1.2, 1.5, 0.5 + duration]),
            peak_active_nm: [10.0, 70.0, 40.0],
            peak_trunk_flexion_deg: 35.0,
            rmse_deg: Some([3.0, 5.0, 7.0]),
            top_muscles: vec![],
            capacity_ratio: [0.2, 0.6, 0.4],
            solver_status: "settled".into(),
            evaluations: 900,
        }
    }

    fn outcome(run: Run, cost: f64, duration: f64) -> RunOutcome {
        RunOutcome {
            run,
            reran: "predict".into(),
            fit: Ok(FitOutcome {
                model: "mooney_rivlin".into(),
                params: vec![("mu1_n".into(), 213.0), ("mu2_n".into(), 34.0)],
                thickness_factor: 1.0,
            }),
            cases: vec![("chapter4/chair_46cm".into(), Ok(case(cost, duration)))],
        }
    }

    /// Every departure's every other alternative is one run; the default first.
    #[test]
    fn the_plan_flips_one_departure_at_a_time() {
        let r = registry().unwrap();
        let others: usize = r.iter().map(|d| d.alternatives.len() - 1).sum();
        let runs = plan(&Choices::default()).unwrap();
        assert_eq!(runs.len(), 1 + others);
        for run in &runs[1..] {
            let (k, a) = run.departure.clone().unwrap();
            let c = run.choices(&Choices::default()).unwrap();
            assert_eq!(c.named(&k), Some(a.as_str()));
            // every other key at its default
            for d in r.iter().filter(|d| d.key != k) {
                assert_eq!(c.named(&d.key), Some(d.default.as_str()));
            }
        }
    }

    /// A torque-driven case does not depend on the muscle departures; a muscle-driven one does.
    #[test]
    fn case_identity_leaves_out_what_a_case_does_not_use() {
        let base = Choices::default();
        let rho = base.choosing("rho_units", "si").unwrap();
        assert_eq!(
            case_identity(&base, false).unwrap(),
            case_identity(&rho, false).unwrap()
        );
        assert_ne!(case_identity(&base, true).unwrap(), case_identity(&rho, true).unwrap());
        let shares = base.choosing("intermediate_shares", "thirds").unwrap();
        assert_ne!(
            case_identity(&base, false).unwrap(),
            case_identity(&shares, false).unwrap()
        );
        // the fit's and ingest's departures act through the buttocks and the cohort, not here
        let kappa = base.choosing("thickness_factor", "fitted_kappa").unwrap();
        assert_eq!(
            case_identity(&base, true).unwrap(),
            case_identity(&kappa, true).unwrap()
        );
    }

    /// Changes worked by hand: cost 1900 → 2090 is +190, +10 %; duration 1.30 → 1.17 s is −0.13 s,
    /// −10 %; the unchanged fit gives changes of 0.
    #[test]
    fn changes_against_the_default_by_hand() {
        let flipped = Run {
            departure: Some(("seat_friction".into(), "mu040".into())),
        };
        let outcomes = [
            outcome(Run { departure: None }, 1900.0, 1.30),
            outcome(flipped, 2090.0, 1.17),
        ];
        let csv = changes_csv(&outcomes).unwrap();
        let line = |output: &str| {
            csv.lines()
                .find(|l| l.split(',').nth(2) == Some(output))
                .unwrap_or_else(|| panic!("{output} in {csv}"))
                .to_string()
        };
        assert_eq!(
            line("chapter4.chair_46cm.cost_torque_n2m2s"),
            "seat_friction,mu040,chapter4.chair_46cm.cost_torque_n2m2s,1900.000000,2090.000000,190.000000,0.100000"
        );
        assert_eq!(
            line("chapter4.chair_46cm.duration_s"),
            "seat_friction,mu040,chapter4.chair_46cm.duration_s,1.300000,1.170000,-0.130000,-0.100000"
        );
        assert!(line("fit.mu1_n").ends_with(",0.000000,0.000000"));
        let results = results_csv(&outcomes).unwrap();
        let header = results.lines().next().unwrap();
        assert!(header.starts_with(
            "departure,alternative,reran,fit.model,fit.thickness_factor,fit.mu1_n,fit.mu2_n,chapter4.chair_46cm.rose"
        ));
        assert_eq!(results.lines().count(), 3);
    }

    /// A case that failed is a row with its reason and empty numbers; the table keeps every column.
    #[test]
    fn a_failed_case_keeps_its_reason() {
        let mut bad = outcome(Run { departure: None }, 1.0, 1.0);
        bad.cases[0].1 = Err(crate::Error::rejected("no feasible motion"));
        let csv = results_csv(&[outcome(Run { departure: None }, 1.0, 1.0), bad]).unwrap();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows[1].split(',').count(), rows[2].split(',').count());
        assert!(rows[2].contains(",no feasible motion,"), "{}", rows[2]);
    }
}
