//! `sts-lab predict`: the torque-driven STS prediction (Chapters 3-4) for every case of the studies
//! in `experiments/studies/`, written to `analysis/predict/<study>/<case>/` (docs/data-contract.md) with the
//! plausibility checks of the thesis printed beside its numbers.

use super::progress::Progress;
use super::provenance::{provenance, write_with_provenance};
use crate::contact::fit::Model;
use crate::error::{Error, Location, Result};
use crate::events::{detect, Definition, KraljSignals, Rules};
use crate::io::tables::{num, CsvTable};
use crate::predict::routine::{initial_controls, predict, Controls, Prediction, RoutineSettings};
use crate::predict::{Evaluation, PredictModel};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod record;
pub use record::{CaseRecord, CASE_RECORD};

/// The embedded studies (path relative to `experiments/`, text).
pub(crate) const STUDIES: [(&str, &str); 3] = [
    (
        "studies/chapter3.toml",
        include_str!("../../experiments/studies/chapter3.toml"),
    ),
    (
        "studies/chapter4.toml",
        include_str!("../../experiments/studies/chapter4.toml"),
    ),
    (
        "studies/chapter5.toml",
        include_str!("../../experiments/studies/chapter5.toml"),
    ),
];

/// Where a study's buttocks come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ButtocksSource {
    /// The thesis' Table 4.1 parameters of `model` (κ = 1).
    #[serde(rename = "table_4_1")]
    Table41,
    /// `analysis/buttocks/chosen.toml` of fit-buttocks.
    Chosen,
}

/// A study's `[buttocks]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyButtocks {
    pub source: ButtocksSource,
    /// With `table_4_1`: the model; with `chosen`: the Table 4.1 fallback of `--table-4-1`.
    pub model: Model,
    /// The parameters stand in for ones the thesis does not give (the report lists assumed values).
    #[serde(default)]
    pub assumed: bool,
}

/// One `[[case]]` as written: its name, chair, and what it sets differently from its study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    name: String,
    chair_height_m: f64,
    #[serde(default)]
    w_t_n2: Option<f64>,
    #[serde(default)]
    thesis_duration_s: Option<f64>,
    #[serde(default)]
    muscles: Option<bool>,
    #[serde(default)]
    buttocks: Option<StudyButtocks>,
}

/// One case of a study: the study's settings with the case's own on top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    pub name: String,
    /// Seat height above the floor, m.
    pub chair_height_m: f64,
    /// Tipping weight of eq 3.14, N².
    pub w_t_n2: f64,
    /// The thesis' predicted STS duration for the case, s.
    pub thesis_duration_s: f64,
    /// Muscle-driven (Chapter 5).
    pub muscles: bool,
    pub buttocks: StudyButtocks,
    /// Muscle strength scales (muscle name, factor on F_max and F_min); empty: the model's.
    pub strength_scales: Vec<(String, f64)>,
    /// The subject (sex, stature m, mass kg) when not the model's reference female.
    pub subject: Option<(crate::anatomy::Sex, f64, f64)>,
    /// Foot placement: the ankle this far (m) anterior of the sitting hip joint centre, when not
    /// the initial paths' `sitting_hip_x_m` (src/data/predict_model.toml).
    pub foot_ap_m: Option<f64>,
    /// The seat's friction coefficient when not the model's (after the study's departures).
    pub seat_friction: Option<f64>,
}

/// A study file.
#[derive(Debug, Clone, Deserialize)]
pub struct Study {
    pub name: String,
    pub title: String,
    /// Tipping weight of eq 3.14, N².
    pub w_t_n2: f64,
    /// The thesis' predicted STS duration for the study, s.
    pub thesis_duration_s: f64,
    /// `study/case` whose peak active moments the thesis found higher than this study's (section
    /// 4.3.2, Figure 4.15: the Chapter 4 buttocks need lower peak torques than Chapter 3's).
    #[serde(default)]
    pub peaks_lower_than: Option<String>,
    /// `study/case` whose cost_torque the thesis found higher than this study's (section 5.3.1:
    /// the muscle-driven prediction needs less torque than Chapter 4's).
    #[serde(default)]
    pub torque_cost_lower_than: Option<String>,
    /// Muscle-driven (Chapter 5): the ten muscles, force sharing and the cost of eq 5.13.
    #[serde(default)]
    pub muscles: bool,
    pub buttocks: StudyButtocks,
    /// `[[case]]` as written.
    #[serde(rename = "case", default)]
    case_files: Vec<CaseFile>,
    /// The cases, each with the study's settings where it sets none of its own (`w_t_n2`,
    /// `thesis_duration_s`, `muscles`, `[case.buttocks]`).
    #[serde(skip)]
    pub cases: Vec<Case>,
    /// `[departures]` as written (the keys of src/data/departures.toml set in studies).
    #[serde(default, rename = "departures")]
    departures_table: toml::Table,
    /// The alternatives this study runs with: its `[departures]` over its experiment's.
    #[serde(skip)]
    pub departures: crate::departures::Choices,
}

impl Study {
    /// Parse a study file (errors name `path` and the line).
    pub fn parse(text: &str, path: &Path) -> Result<Study> {
        let mut s: Study = toml::from_str(text).map_err(|e| crate::io::lab::toml_error(path, text, &e))?;
        s.departures = crate::departures::Choices::parse(&s.departures_table, path, crate::departures::Scope::Study)?;
        let bad = |m: String| Err(Error::input(Location::file(path), m));
        s.cases = s
            .case_files
            .iter()
            .map(|c| Case {
                name: c.name.clone(),
                chair_height_m: c.chair_height_m,
                w_t_n2: c.w_t_n2.unwrap_or(s.w_t_n2),
                thesis_duration_s: c.thesis_duration_s.unwrap_or(s.thesis_duration_s),
                muscles: c.muscles.unwrap_or(s.muscles),
                buttocks: c.buttocks.clone().unwrap_or_else(|| s.buttocks.clone()),
                strength_scales: Vec::new(),
                subject: None,
                foot_ap_m: None,
                seat_friction: None,
            })
            .collect();
        if s.cases.is_empty() {
            return bad("expected at least one [[case]]".into());
        }
        for name in std::iter::once(&s.name).chain(s.cases.iter().map(|c| &c.name)) {
            if !crate::io::safe_name(name) {
                return bad(format!(
                    "name '{name}': expected letters, digits, '_' and '-' only (it names an output folder)"
                ));
            }
        }
        for (k, c) in s.cases.iter().enumerate() {
            if s.cases[..k].iter().any(|d| d.name == c.name) {
                return bad(format!(
                    "case '{}' given twice (case names name the output folders)",
                    c.name
                ));
            }
        }
        if let Some(c) = s.cases.iter().find(|c| !(0.2..1.0).contains(&c.chair_height_m)) {
            return bad(format!(
                "case {}: chair_height_m expected between 0.2 and 1.0 m",
                c.name
            ));
        }
        if let Some(c) = s.cases.iter().find(|c| !(c.w_t_n2 > 0.0 && c.w_t_n2.is_finite())) {
            return bad(format!("case {}: w_t_n2 expected a positive number (N^2)", c.name));
        }
        Ok(s)
    }

    /// The study file at `path`, or the built-in study of that name (`chapter4`); neither is an
    /// error listing the built-in studies.
    pub fn load(path: &Path) -> Result<Study> {
        if path.exists() {
            return Study::parse(&crate::io::text::read_text(path)?, path);
        }
        let name = path.to_string_lossy();
        let mut embedded = Study::embedded()?;
        let names: Vec<String> = embedded.iter().map(|s| s.name.clone()).collect();
        let Some(k) = names.iter().position(|n| *n == name) else {
            return Err(Error::input(
                Location::file(path),
                format!(
                    "no such study file or built-in study: expected a study file (e.g. experiments/studies/thesis_exact.toml) or one of {}",
                    names.join(", ")
                ),
            ));
        };
        Ok(embedded.swap_remove(k))
    }

    /// The embedded studies, in name order.
    pub fn embedded() -> Result<Vec<Study>> {
        STUDIES
            .iter()
            .map(|(p, t)| Study::parse(t, &Path::new("embedded:experiments").join(p)))
            .collect()
    }
}

/// Options of `sts-lab predict`.
#[derive(Debug, Clone)]
pub struct PredictOptions {
    /// Study files; empty: the embedded studies.
    pub studies: Vec<PathBuf>,
    /// fit-buttocks outputs (reads `chosen.toml`).
    pub buttocks: PathBuf,
    /// Output folder (one folder per study and case).
    pub out: PathBuf,
    /// Experiment whose `[predict]` settings are used; `None`: the embedded default.
    pub experiment: Option<PathBuf>,
    /// Use Table 4.1 when `chosen.toml` is missing.
    pub table_4_1: bool,
    pub quiet: bool,
}

/// The buttocks a case uses: model, parameters (model order), thickness factor κ, and whence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Buttocks {
    pub model: Model,
    pub params: Vec<f64>,
    pub thickness_factor: f64,
    pub source: String,
}

impl Buttocks {
    /// The thesis' Table 4.1 parameters of `model`, with its own L (κ = 1).
    pub fn table_4_1(model: Model) -> Result<Buttocks> {
        Ok(Buttocks {
            model,
            params: crate::data::table_4_1()?.params(model),
            thickness_factor: 1.0,
            source: "thesis Table 4.1".into(),
        })
    }

    /// The thesis' prediction model on a chair of `chair_height_m` (m) with these buttocks and the
    /// tipping weight `w_t_n2` (N²).
    pub fn predict_model(&self, chair_height_m: f64, w_t_n2: f64) -> Result<PredictModel> {
        let c = self.params[self.params.len() - 1]; // the damping is the last parameter of every model
        PredictModel::thesis(
            chair_height_m,
            self.model.spring(&self.params),
            c,
            self.thickness_factor,
            w_t_n2,
        )
    }
}

#[derive(Deserialize)]
struct ChosenFile {
    model: Model,
    parameters: std::collections::BTreeMap<String, f64>,
    thickness_factor: f64,
}

/// The buttocks `wanted` (a study's or a case's): Table 4.1's, or fit-buttocks' choice in `dir`
/// (Table 4.1's of the wanted model when `table_4_1` and the file is missing).
pub fn buttocks(wanted: &StudyButtocks, dir: &Path, table_4_1: bool) -> Result<Buttocks> {
    let path = dir.join("chosen.toml");
    match wanted.source {
        ButtocksSource::Table41 => Buttocks::table_4_1(wanted.model),
        ButtocksSource::Chosen if table_4_1 && !path.exists() => Buttocks::table_4_1(wanted.model),
        ButtocksSource::Chosen => {
            let text = std::fs::read_to_string(&path).map_err(|e| {
                Error::input(
                    Location::file(&path),
                    format!("cannot read ({e}): run `sts-lab fit-buttocks` first, or pass --table-4-1"),
                )
            })?;
            let c: ChosenFile = toml::from_str(&text).map_err(|e| crate::io::lab::toml_error(&path, &text, &e))?;
            let params = c
                .model
                .parameter_names()
                .iter()
                .map(|k| {
                    c.parameters.get(*k).copied().ok_or_else(|| {
                        Error::input(Location::file(&path), format!("[parameters] {k}: expected a number"))
                    })
                })
                .collect::<Result<Vec<f64>>>()?;
            Ok(Buttocks {
                model: c.model,
                params,
                thickness_factor: c.thickness_factor,
                source: path.display().to_string(),
            })
        }
    }
}

/// What one case predicted.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub study: String,
    pub case: String,
    pub chair_height_m: f64,
    /// The model the case was predicted with.
    pub model: PredictModel,
    pub prediction: Prediction,
    /// Modified Kralj events (eqs 4.12-4.13) from the predicted feet reaction, s from the window start.
    pub events: std::result::Result<[f64; 6], String>,
    pub solve_time_s: f64,
    pub checks: Vec<Check>,
    /// The initial paths the routine started from (Figure 3.3).
    pub initial: Controls,
    /// The thesis' predicted duration for the study, s.
    pub thesis_duration_s: f64,
    /// The study's [`Study::peaks_lower_than`] and [`Study::torque_cost_lower_than`].
    pub peaks_lower_than: Option<String>,
    pub torque_cost_lower_than: Option<String>,
    /// With muscles: the forces at every sample (eq 5.9's where solvable, flag) and the geometry.
    pub muscles: Option<(
        Vec<super::predict_muscles::SampleForces>,
        super::predict_muscles::Geometry,
    )>,
}

impl CaseResult {
    /// `study/case`.
    pub fn key(&self) -> String {
        format!("{}/{}", self.study, self.case)
    }

    /// Peak |active moment| over the window per joint (ankle, knee, hip), N m per leg.
    pub fn peak_active_nm(&self) -> [f64; 3] {
        let e = &self.prediction.evaluation;
        std::array::from_fn(|j| e.samples.iter().map(|s| s.active_nm[j].abs()).fold(0.0, f64::max))
    }

    /// event0 to event5, s.
    pub fn duration_s(&self) -> Option<f64> {
        duration_s(&self.events)
    }
}

/// event0 to event5 of found events, s.
fn duration_s(events: &std::result::Result<[f64; 6], String>) -> Option<f64> {
    events.as_ref().ok().map(|e| e[5] - e[0])
}

/// One plausibility check (section 3.4 / acceptance 9).
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub name: String,
    pub pass: bool,
    pub detail: String,
}

impl Check {
    /// The check as a line of the terminal summary.
    pub fn line(&self) -> String {
        format!(
            "      [{}] {}: {}\n",
            if self.pass { "PASS" } else { "FAIL" },
            self.name,
            self.detail
        )
    }
}

/// The feet reaction of a sample: ground on both feet (F_X, F_Y in N, M_Z about the ankle in N m,
/// COP in m anterior of the ankle). Static foot: M_Z = r_N N + h F_f (Figure 3.2).
fn feet_reaction(m: &PredictModel, s: &crate::predict::Sample) -> [f64; 4] {
    let f = &s.feet;
    let mz = if f.r_n_m.is_finite() {
        f.r_n_m * f.normal_n + m.foot.ankle_height_m * f.friction_n
    } else {
        m.foot.com_x_m * m.foot.weight_n - s.ankle_moment_nm
    };
    [f.friction_n, f.normal_n, mz, f.r_n_m]
}

/// The modified Kralj events of a prediction: the feet reaction and knee angle at the model's
/// step, the event rules of docs/data-contract.md with the edges and the standing window shortened to the 0.5 s quiet
/// components of the prediction window.
fn predicted_events(m: &PredictModel, e: &Evaluation, rest_s: f64) -> std::result::Result<[f64; 6], String> {
    let feet: Vec<[f64; 4]> = e.samples.iter().map(|s| feet_reaction(m, s)).collect();
    let col = |i: usize| feet.iter().map(|r| r[i]).collect::<Vec<f64>>();
    let knee: Vec<f64> = e.samples.iter().map(|s| s.state.joints().knee).collect();
    let rate = 1.0 / m.dt_s;
    let (fx, fy, mz) = (col(0), col(1), col(2));
    let signals = KraljSignals {
        analog_hz: rate,
        fx_n: &fx,
        fy_n: &fy,
        mz_nm: &mz,
        marker_hz: rate,
        knee_rad: &knee,
    };
    let rules = Rules {
        edge_s: rest_s / 2.0,
        standing_window_s: rest_s,
        ..Rules::default()
    };
    detect(&signals, &rules, Definition::Modified).map(|ev| ev.times_s)
}

/// The duration check's detail for found `events` (s): the duration beside the thesis' `thesis_s`,
/// and whether event0 or event5 fell on a join of the composite paths (within `dt_s` of the end of
/// quiet sitting or the start of quiet standing of `window`): there the C1 joins of eq 3.9 step the
/// accelerations, so a motion that starts or stops at once trips the rate thresholds at the join.
fn duration_detail(events: &[f64; 6], thesis_s: f64, window: crate::motion::Window, dt_s: f64) -> String {
    let (start, end) = window.motion_span();
    let mut d = format!("{:.2} s (thesis {thesis_s:.2} s)", events[5] - events[0]);
    let at = |t: f64, join: f64| (t - join).abs() <= dt_s;
    if at(events[0], start) {
        d += &format!("; event0 at the end of quiet sitting ({start:.2} s): the motion starts at once");
    }
    if at(events[5], end) {
        d += &format!("; event5 at the start of quiet standing ({end:.2} s): the motion stops at once");
    }
    d
}

/// The plausibility checks of acceptance 9 on one case.
fn checks(
    p: &Prediction,
    events: &std::result::Result<[f64; 6], String>,
    thesis_s: f64,
    window: crate::motion::Window,
    dt_s: f64,
) -> Vec<Check> {
    let e = &p.evaluation;
    let last = e.samples.last();
    let standing = last.is_some_and(|s| s.seat_force_n == [0.0, 0.0]);
    let seat_off = e.seat_off();
    let check = |name: &str, pass: bool, detail: String| Check {
        name: name.into(),
        pass,
        detail,
    };
    let duration = duration_s(events);
    vec![
        check(
            "ends standing with zero cost_error",
            p.feasible && e.cost_error == 0.0 && standing,
            match last {
                Some(s) => format!(
                    "cost_error {:.3e}, seat force at {:.2} s: X {:.1} N, Y {:.1} N",
                    e.cost_error, s.t_s, s.seat_force_n[0], s.seat_force_n[1]
                ),
                None => "no samples".into(),
            },
        ),
        check(
            "seat-off happens",
            seat_off.is_some(),
            seat_off.map_or("the seat carries load throughout".into(), |s| {
                format!("seat force zero from {:.2} s", s.t_s)
            }),
        ),
        check(
            "duration event0-event5 within 0.8-3.5 s",
            duration.is_some_and(|d| (0.8..=3.5).contains(&d)),
            match events {
                Ok(e) => duration_detail(e, thesis_s, window, dt_s),
                Err(r) => format!("events not found: {r}"),
            },
        ),
    ]
}

/// The model of one case of `study` with the buttocks `b`: the subject, the muscles and their
/// strengths, the study's departures, then the case's foot placement and seat friction.
pub fn case_model(study: &Study, case: &Case, b: &Buttocks) -> Result<PredictModel> {
    let mut model = b.predict_model(case.chair_height_m, case.w_t_n2)?;
    if let Some((sex, stature_m, mass_kg)) = case.subject {
        model = model.with_subject(sex, stature_m, mass_kg)?;
    }
    if case.muscles {
        model = model.with_muscles()?;
    }
    scale_strengths(&mut model, &case.strength_scales)?;
    model.apply_departures(&study.departures)?;
    if let Some(x) = case.foot_ap_m {
        model.initial_paths.sitting_hip_x_m = -x; // the paths' hip x is relative to the ankle
    }
    if let Some(mu) = case.seat_friction {
        model.seat_friction = mu;
    }
    Ok(model)
}

/// Predict one case of `study` with the buttocks `b` and the routine `settings` (the study's
/// departures applied), with its events, checks and, with muscles, forces and geometry.
pub fn run_case(study: &Study, case: &Case, b: &Buttocks, settings: &RoutineSettings) -> Result<CaseResult> {
    let model = case_model(study, case, b)?;
    let settings = &settings.with_departures(&study.departures)?;
    let window = crate::data::prediction_window()?;
    let initial = initial_controls(&model, window);
    let t = Instant::now();
    let prediction = predict(&model, &initial, settings);
    let solve_time_s = t.elapsed().as_secs_f64();
    assess(study, case, model, initial, prediction, solve_time_s)
}

/// A case's result from its model, initial paths and prediction: the predicted events, the checks and, with
/// muscles, the forces and geometry.
fn assess(
    study: &Study,
    case: &Case,
    model: PredictModel,
    initial: Controls,
    prediction: Prediction,
    solve_time_s: f64,
) -> Result<CaseResult> {
    let window = crate::data::prediction_window()?;
    let events = predicted_events(&model, &prediction.evaluation, window.rest_s);
    let mut checks = checks(&prediction, &events, case.thesis_duration_s, window, model.dt_s);
    let muscles = match &model.muscles {
        Some(m) => {
            let e = &prediction.evaluation;
            let forces = super::predict_muscles::forces(m, e);
            let span = events.as_ref().map_or((0.0, window.window_s), |ev| (ev[0], ev[5]));
            checks.extend(super::predict_muscles::muscle_checks(m, e, &forces, span));
            let geometry = super::predict_muscles::geometry(m)?;
            checks.extend(geometry.checks.iter().cloned());
            Some((forces, geometry))
        }
        None => None,
    };
    Ok(CaseResult {
        study: study.name.clone(),
        case: case.name.clone(),
        chair_height_m: case.chair_height_m,
        model,
        prediction,
        events,
        solve_time_s,
        checks,
        initial,
        thesis_duration_s: case.thesis_duration_s,
        peaks_lower_than: study.peaks_lower_than.clone(),
        torque_cost_lower_than: study.torque_cost_lower_than.clone(),
        muscles,
    })
}

/// Scale the F_max and F_min of the named muscles (a weaker or stronger subject).
fn scale_strengths(model: &mut PredictModel, scales: &[(String, f64)]) -> Result<()> {
    if scales.is_empty() {
        return Ok(());
    }
    let m = model
        .muscles
        .as_mut()
        .ok_or_else(|| Error::Usage("a strength scale needs a muscle-driven case (Chapter 5)".into()))?;
    for (name, factor) in scales {
        let i = m
            .model
            .muscles
            .iter()
            .position(|x| &x.name == name)
            .ok_or_else(|| Error::Bug(format!("strength scale of an unknown muscle {name}")))?;
        m.strength.f_max_n[i] *= factor;
        m.strength.f_min_n[i] *= factor;
    }
    Ok(())
}

/// The check of section 4.3.2: every peak active moment of `mine` (N m, ankle/knee/hip) below the
/// corresponding one of `theirs`.
fn peaks_check(key: &str, mine: [f64; 3], other: &str, theirs: [f64; 3]) -> Check {
    Check {
        name: format!("{key}: peak active moments below {other}'s (thesis section 4.3.2)"),
        pass: mine.iter().zip(&theirs).all(|(a, b)| a < b),
        detail: format!(
            "ankle/knee/hip {:.0}/{:.0}/{:.0} vs {:.0}/{:.0}/{:.0} N m per leg",
            mine[0], mine[1], mine[2], theirs[0], theirs[1], theirs[2]
        ),
    }
}

/// The check of section 5.3.1: `mine` cost_torque (N² m² s) below `theirs`.
fn torque_cost_check(key: &str, mine: f64, other: &str, theirs: f64) -> Check {
    Check {
        name: format!("{key}: cost_torque below {other}'s (thesis section 5.3.1)"),
        pass: mine < theirs,
        detail: format!("{mine:.1} vs {theirs:.1} N^2 m^2 s"),
    }
}

/// The checks that compare cases with each other ([`Study::peaks_lower_than`],
/// [`Study::torque_cost_lower_than`]); a comparison whose other case was not predicted in this run
/// is left out.
pub fn cross_checks(results: &[CaseResult]) -> Vec<Check> {
    fn find<'a>(results: &'a [CaseResult], other: &'a Option<String>) -> Option<(&'a str, &'a CaseResult)> {
        let o = other.as_deref()?;
        results.iter().find(|r| r.key() == o).map(|r| (o, r))
    }
    let mut out = Vec::new();
    for r in results {
        if let Some((o, theirs)) = find(results, &r.peaks_lower_than) {
            out.push(peaks_check(&r.key(), r.peak_active_nm(), o, theirs.peak_active_nm()));
        }
        if let Some((o, theirs)) = find(results, &r.torque_cost_lower_than) {
            let cost = |c: &CaseResult| c.prediction.evaluation.cost_torque;
            out.push(torque_cost_check(&r.key(), cost(r), o, cost(theirs)));
        }
    }
    out
}

/// Run `sts-lab predict`: every case of every study, in parallel, outputs per case.
pub fn run(opts: &PredictOptions) -> Result<Vec<CaseResult>> {
    let loaded = super::experiment::load(opts.experiment.as_deref(), None)?;
    let settings = loaded.experiment.predict.routine.clone();
    let mut studies = if opts.studies.is_empty() {
        Study::embedded()?
    } else {
        opts.studies
            .iter()
            .map(|p| Study::load(p))
            .collect::<Result<Vec<_>>>()?
    };
    for s in &mut studies {
        s.departures = loaded.experiment.departures.overlaid(&s.departures);
    }
    for (k, s) in studies.iter().enumerate() {
        if studies[..k].iter().any(|t| t.name == s.name) {
            return Err(Error::input(
                Location::file(
                    opts.studies
                        .get(k)
                        .map_or(Path::new("embedded studies"), PathBuf::as_path),
                ),
                format!(
                    "study name '{}' given twice (study names name the output folders)",
                    s.name
                ),
            ));
        }
    }
    let jobs: Vec<(&Study, &Case, Buttocks)> = studies
        .iter()
        .flat_map(|s| s.cases.iter().map(move |c| (s, c)))
        .map(|(s, c)| buttocks(&c.buttocks, &opts.buttocks, opts.table_4_1).map(|b| (s, c, b)))
        .collect::<Result<Vec<_>>>()?;
    // each study's folder is replaced whole when all its cases are written
    let dirs = studies
        .iter()
        .map(|s| crate::io::OutputDir::begin(&opts.out.join(&s.name)))
        .collect::<Result<Vec<_>>>()?;
    let staging = |s: &Study| {
        let k = studies.iter().position(|t| t.name == s.name).unwrap_or(0);
        dirs[k].path().to_path_buf()
    };
    let progress = Progress::new(jobs.len() as u64, "predict", opts.quiet);
    let results: Vec<CaseResult> = jobs
        .par_iter()
        .map(|(s, c, b)| {
            let name = format!("{}/{}", s.name, c.name);
            progress.start(&name);
            let r = run_case(s, c, b, &settings)?;
            write_case(&staging(s).join(&r.case), s, b, &r, &settings, &loaded.source)?;
            progress.tick(&name);
            Ok(r)
        })
        .collect::<Result<Vec<_>>>()?;
    progress.finish();
    for d in dirs {
        d.commit()?;
    }
    Ok(results)
}

/// paths.csv, torques.csv, reactions.csv, summary.toml and case.toml of one case into the folder `dir`, each
/// with provenance.
pub(crate) fn write_case(
    dir: &Path,
    study: &Study,
    b: &Buttocks,
    r: &CaseResult,
    settings: &RoutineSettings,
    experiment: &Path,
) -> Result<()> {
    let model = &r.model;
    let config = format!(
        "study = {:?}\ncase = {:?}\nbuttocks = {:?}\nexperiment = {:?}\n",
        study.name,
        r.case,
        b.source,
        experiment.display().to_string()
    );
    let mut sources = vec![experiment.to_path_buf()];
    if Path::new(&b.source).exists() {
        sources.push(PathBuf::from(&b.source));
    }
    let prov = provenance("predict", &config, &sources);
    let e = &r.prediction.evaluation;
    write_with_provenance(&dir.join("paths.csv"), paths_table(e).to_csv().as_bytes(), &prov)?;
    write_with_provenance(&dir.join("torques.csv"), torques_table(e).to_csv().as_bytes(), &prov)?;
    let times: Vec<f64> = e.samples.iter().map(|s| s.t_s).collect();
    let (samples, controls) = initial_tables(&r.initial, &times);
    write_with_provenance(&dir.join("initial_paths.csv"), samples.to_csv().as_bytes(), &prov)?;
    write_with_provenance(&dir.join("initial_controls.csv"), controls.to_csv().as_bytes(), &prov)?;
    write_with_provenance(
        &dir.join("reactions.csv"),
        reactions_table(model, e).to_csv().as_bytes(),
        &prov,
    )?;
    if let (Some(m), Some((forces, geometry))) = (&model.muscles, &r.muscles) {
        let table = super::predict_muscles::muscle_table(m, e, forces);
        write_with_provenance(&dir.join("muscles.csv"), table.to_csv().as_bytes(), &prov)?;
        super::predict_muscles::write_geometry(&dir.join("geometry"), geometry, &prov)?;
    }
    write_with_provenance(
        &dir.join("summary.toml"),
        summary_toml(model, b, r, settings, &study.departures).as_bytes(),
        &prov,
    )?;
    let case = study
        .cases
        .iter()
        .find(|c| c.name == r.case)
        .ok_or_else(|| Error::Bug(format!("write_case: {} is not a case of {}", r.case, study.name)))?;
    let record = CaseRecord::new(study, case, b, r).to_toml()?;
    write_with_provenance(&dir.join(CASE_RECORD), record.as_bytes(), &prov)
}

/// The names of the three paths, in [`Controls::paths`] order, with their units.
const PATH_NAMES: [&str; 3] = ["hip_x_m", "hip_y_m", "hat_rad"];

/// The initial paths of Figure 3.3: sampled at `times` (s), and their control points per component
/// (sitting: 2, motion: the cubic's 4, standing: 2; time s, value m or rad).
fn initial_tables(c: &Controls, times: &[f64]) -> (CsvTable, CsvTable) {
    let mut header = vec!["t_s"];
    header.extend(PATH_NAMES);
    let mut samples = CsvTable::new(&header);
    let values: Vec<Vec<(f64, f64, f64)>> = c.paths.iter().map(|p| p.values_at(times)).collect();
    for (k, t) in times.iter().enumerate() {
        let mut row = vec![num(*t, 3)];
        row.extend(values.iter().map(|v| num(v[k].0, 6)));
        samples.push(row);
    }
    let mut controls = CsvTable::new(&["path", "component", "t_s", "value"]);
    for (name, p) in PATH_NAMES.iter().zip(&c.paths) {
        let (a, b) = p.window.motion_span();
        let mut push = |component: &str, t: f64, v: f64| {
            controls.push(vec![name.to_string(), component.into(), num(t, 6), num(v, 6)]);
        };
        push("sitting", 0.0, p.sit);
        push("sitting", a, p.sit);
        for [t, v] in p.motion().points {
            push("motion", t, v);
        }
        push("standing", b, p.stand);
        push("standing", p.window.window_s, p.stand);
    }
    (samples, controls)
}

fn paths_table(e: &Evaluation) -> CsvTable {
    let mut t = CsvTable::new(&[
        "t_s",
        "hip_x_m",
        "hip_y_m",
        "hip_cmd_x_m",
        "hip_cmd_y_m",
        "hat_cmd_rad",
        "phi_leg_rad",
        "phi_thigh_rad",
        "phi_hat_rad",
        "dphi_leg_rad_s",
        "dphi_thigh_rad_s",
        "dphi_hat_rad_s",
        "ddphi_leg_rad_s2",
        "ddphi_thigh_rad_s2",
        "ddphi_hat_rad_s2",
        "ankle_deg",
        "knee_deg",
        "hip_deg",
    ]);
    for s in &e.samples {
        let st = &s.state;
        let j = st.joints();
        let joints = [j.ankle, j.knee, j.hip];
        let mut row = vec![num(s.t_s, 3)];
        row.extend([s.hip_m[0], s.hip_m[1], s.hip_cmd_m[0], s.hip_cmd_m[1], s.hat_cmd_rad].map(|v| num(v, 6)));
        row.extend(st.phi.iter().chain(&st.dphi).chain(&st.ddphi).map(|v| num(*v, 6)));
        row.extend(joints.map(|v| num(v.to_degrees(), 4)));
        t.push(row);
    }
    t
}

fn torques_table(e: &Evaluation) -> CsvTable {
    let mut header = vec!["t_s".to_string()];
    for j in ["ankle", "knee", "hip"] {
        for k in ["net", "passive", "active"] {
            header.push(format!("{j}_{k}_nm"));
        }
    }
    let mut t = CsvTable::new(&header);
    for s in &e.samples {
        let mut row = vec![num(s.t_s, 3)];
        for j in 0..3 {
            row.extend([s.net_nm[j], s.passive_nm[j], s.active_nm[j]].map(|v| num(v, 4)));
        }
        t.push(row);
    }
    t
}

fn reactions_table(m: &PredictModel, e: &Evaluation) -> CsvTable {
    let mut t = CsvTable::new(&[
        "t_s",
        "seat_fx_n",
        "seat_fy_n",
        "it_x_m",
        "it_y_m",
        "feet_fx_n",
        "feet_fy_n",
        "feet_mz_nm",
        "cop_x_m",
    ]);
    for s in &e.samples {
        let feet = feet_reaction(m, s);
        let mut row = vec![num(s.t_s, 3)];
        row.extend([s.seat_force_n[0], s.seat_force_n[1], s.it_m[0], s.it_m[1]].map(|v| num(v, 5)));
        row.extend(feet[..3].iter().map(|v| num(*v, 4)));
        row.push(if feet[3].is_finite() {
            num(feet[3], 5)
        } else {
            String::new()
        });
        t.push(row);
    }
    t
}

/// The `[departures]` table of a summary: every key of the registry with the alternative used.
fn departures_toml(d: &crate::departures::Choices) -> String {
    let mut s = String::from("\n[departures]\n# the alternatives of src/data/departures.toml this case ran with\n");
    for (k, v) in d.all() {
        s += &format!("{k} = {v:?}\n");
    }
    s
}

fn summary_toml(
    m: &PredictModel,
    b: &Buttocks,
    r: &CaseResult,
    settings: &RoutineSettings,
    departures: &crate::departures::Choices,
) -> String {
    let p = &r.prediction;
    let e = &p.evaluation;
    let mut out = format!(
        "# sts-lab predict: {} / {} (units: N^2 m^2 s for costs, s for times)\nfeasible = {}\ncost_torque = {:?}\ncost_error = {:?}\ncost_muscles = {:?}\ncost = {:?}\ndegree = {}\n# quiet sitting: the HAT inclination (the relaxed one, no active hip moment at the initial compression, unless [departures] sitting_hat = \"fixed\"), rad\nsitting_hat_rad = {:?}\n",
        r.study,
        r.case,
        p.feasible,
        e.cost_torque,
        e.cost_error,
        e.cost_muscles,
        e.cost,
        p.controls.paths[0].degree(),
        p.controls.paths[2].sit
    );
    match &r.events {
        Ok(ev) => {
            out += &format!(
                "duration_s = {}\n\n[events]\n# modified Kralj events (eqs 4.12-4.13) from the predicted feet reaction, s from the window start\ntimes_s = [{}]\n",
                ev[5] - ev[0],
                ev.map(|t| num(t, 3)).join(", ")
            );
        }
        Err(reason) => out += &format!("\n[events]\nnot_found = {reason:?}\n"),
    }
    out += &departures_toml(departures);
    for c in &r.checks {
        out += &format!(
            "\n[[check]]\nname = {:?}\npass = {}\ndetail = {:?}\n",
            c.name, c.pass, c.detail
        );
    }
    for h in &p.history {
        out += &format!(
            "\n[[history]]\ndegree = {}\nstage = \"{}\"\nevaluations = {}\ntermination = {:?}\ncost_torque = {:?}\ncost_error = {:?}\ncost_muscles = {:?}\n",
            h.degree,
            h.stage.key(),
            h.evaluations,
            h.termination,
            h.cost_torque,
            h.cost_error,
            h.cost_muscles
        );
    }
    out += &model_toml(m, b);
    out += &format!(
        "\n[routine]\n{}",
        toml::to_string(settings).unwrap_or_else(|e| format!("# unserialisable: {e}\n"))
    );
    out
}

/// `[model]`: every parameter the case used (docs/data-contract.md).
fn model_toml(m: &PredictModel, b: &Buttocks) -> String {
    let seg = |name: &str, s: &crate::anatomy::Segment| {
        format!(
            "\n[model.{name}]\nmass_kg = {}\nlength_m = {}\ncom_m = {}\ninertia_kgm2 = {}\n",
            s.mass_kg, s.length_m, s.com_m, s.inertia_kgm2
        )
    };
    let f = &m.foot;
    let params: Vec<String> = b
        .model
        .named(&b.params)
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect();
    format!(
        "\n[model]\ngravity_m_s2 = {}\nchair_height_m = {}\nit_in_hat_m = [{}, {}]\nseat_friction = {}\nseat_friction_velocity_m_s = {}\nweights = {{ w_h_n2 = {}, w_t_n2 = {}, w_l_m2 = {}, w_s_m2 = {} }}\ndt_s = {}\n{}{}{}\n[model.foot]\nmass_kg = {}\nheel_m = {}\ntoe_m = {}\nankle_height_m = {}\nfriction = {}\n\n[model.contact]\nmodel = \"{}\"\nsource = {:?}\nthickness_factor = {}\nundeformed_thickness_m = {}\n{}\n",
        m.chain.gravity_m_s2,
        m.chair_height_m,
        m.it_in_hat_m[0],
        m.it_in_hat_m[1],
        m.seat_friction,
        m.seat_friction_velocity_m_s,
        m.weights.hip,
        m.weights.tip,
        m.weights.lift,
        m.weights.slip,
        m.dt_s,
        seg("leg", &m.chain.leg),
        seg("thigh", &m.chain.thigh),
        seg("hat", &m.chain.hat),
        m.body.foot.mass_kg,
        f.heel_m,
        f.toe_m,
        f.ankle_height_m,
        f.friction,
        b.model.key(),
        b.source,
        b.thickness_factor,
        m.buttocks.undeformed_thickness_m,
        params.join("\n")
    )
}

/// The terminal summary: per case the cost terms, duration beside the thesis, peak active moments
/// per leg, solve time, and every check.
pub fn report(results: &[CaseResult]) -> String {
    let mut out = String::from(
        "predict: study/case            cost_torque  cost_error  degree  duration (thesis)  peak |active| ankle/knee/hip N m per leg  solve\n",
    );
    for r in results {
        let e = &r.prediction.evaluation;
        let peak = r.peak_active_nm();
        let duration = r.duration_s().map_or("-".into(), |d| format!("{d:.2} s"));
        out += &format!(
            "  {:<28} {:>11.1} {:>11.2e} {:>7} {:>9} ({:.2} s) {:>12.0} {:>5.0} {:>5.0} {:>16.1} s\n",
            r.key(),
            e.cost_torque,
            e.cost_error,
            r.prediction.controls.paths[0].degree(),
            duration,
            r.thesis_duration_s,
            peak[0],
            peak[1],
            peak[2],
            r.solve_time_s
        );
        r.checks.iter().for_each(|c| out += &c.line());
        if let Some((_, g)) = &r.muscles {
            out += &format!("      {}\n", g.lengths_line);
        }
    }
    let cross = cross_checks(results);
    if !cross.is_empty() {
        out += "  across cases:\n";
        cross.iter().for_each(|c| out += &c.line());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Half-strength vasti: their F_max and F_min halve (61 N/cm² × PCSA, by the model's own
    /// numbers before), every other muscle keeps its own; a torque-driven model refuses a scale.
    #[test]
    fn strength_scales_act_on_the_named_muscles() {
        let b = Buttocks::table_4_1(Model::MooneyRivlin).unwrap();
        let mut model = b.predict_model(0.46, 1300.0).unwrap().with_muscles().unwrap();
        let before = model.muscles.as_ref().unwrap().strength.clone();
        scale_strengths(&mut model, &[("vasti".into(), 0.5)]).unwrap();
        let m = model.muscles.as_ref().unwrap();
        let v = m.model.muscles.iter().position(|x| x.name == "vasti").unwrap();
        for i in 0..before.f_max_n.len() {
            let f = if i == v { 0.5 } else { 1.0 };
            assert_eq!(m.strength.f_max_n[i], f * before.f_max_n[i]);
            assert_eq!(m.strength.f_min_n[i], f * before.f_min_n[i]);
        }
        let mut torque = b.predict_model(0.46, 1300.0).unwrap();
        assert!(scale_strengths(&mut torque, &[("vasti".into(), 0.5)]).is_err());
    }

    /// Events worked by hand on the 5 s window with 0.5 s rests and a 10 ms step: 0.50 → 4.50 s is
    /// 4.00 s, both on a join; 1.20 → 2.44 s is 1.24 s, on neither.
    #[test]
    fn duration_detail_names_events_on_the_joins() {
        let w = crate::motion::Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let joins = duration_detail(&[0.50, 1.0, 2.0, 3.0, 4.0, 4.50], 1.24, w, 0.01);
        assert!(joins.starts_with("4.00 s (thesis 1.24 s); event0 at the end of quiet sitting (0.50 s)"));
        assert!(
            joins.contains("event5 at the start of quiet standing (4.50 s)"),
            "{joins}"
        );
        let inside = duration_detail(&[1.20, 1.5, 1.8, 2.0, 2.3, 2.44], 1.24, w, 0.01);
        assert_eq!(inside, "1.24 s (thesis 1.24 s)");
    }

    /// The embedded studies carry the thesis' chairs (section 3.4, thesis_tables.toml) and read
    /// their buttocks from Table 4.1 or the choice as the thesis did (Chapter 3 linear, Chapter 4
    /// Mooney-Rivlin).
    #[test]
    fn embedded_studies_follow_the_thesis() {
        let studies = Study::embedded().unwrap();
        let ch3 = studies.iter().find(|s| s.name == "chapter3").unwrap();
        let heights: Vec<f64> = ch3.cases.iter().map(|c| c.chair_height_m).collect();
        assert_eq!(heights, crate::data::chair_heights_m().unwrap());
        assert_eq!(
            (ch3.buttocks.source.clone(), ch3.buttocks.model),
            (ButtocksSource::Table41, Model::Linear)
        );
        let ch4 = studies.iter().find(|s| s.name == "chapter4").unwrap();
        assert_eq!(
            (ch4.buttocks.source.clone(), ch4.buttocks.model),
            (ButtocksSource::Chosen, Model::MooneyRivlin)
        );
        let b = Buttocks::table_4_1(Model::Linear).unwrap();
        assert_eq!((b.params.clone(), b.thickness_factor), (vec![12700.0, 371.0], 1.0));
        assert_eq!(ch4.peaks_lower_than.as_deref(), Some("chapter3/chair_46cm"));
        // Chapter 5: the Chapter 4 model with muscles (section 5.3), compared with it (5.3.1)
        let ch5 = studies.iter().find(|s| s.name == "chapter5").unwrap();
        assert!(ch5.muscles && !ch4.muscles);
        assert_eq!((ch5.w_t_n2, ch5.thesis_duration_s), (1300.0, 2.0));
        assert_eq!(ch5.torque_cost_lower_than.as_deref(), Some("chapter4/chair_46cm"));
    }

    /// Lower cost_torque passes, equal or higher fails.
    #[test]
    fn torque_cost_check_needs_a_lower_cost() {
        assert!(torque_cost_check("b", 10.0, "a", 11.0).pass);
        assert!(!torque_cost_check("b", 11.0, "a", 11.0).pass);
    }

    /// Lower means every joint lower: one higher peak fails the check.
    #[test]
    fn peaks_check_needs_every_joint_lower() {
        let c = peaks_check("b", [10.0, 60.0, 40.0], "a", [12.0, 65.0, 45.0]);
        assert!(c.pass, "{}", c.detail);
        assert_eq!(c.detail, "ankle/knee/hip 10/60/40 vs 12/65/45 N m per leg");
        assert!(!peaks_check("b", [10.0, 70.0, 40.0], "a", [12.0, 65.0, 45.0]).pass);
    }

    /// Figure 3.3's tables of Path::initial paths worked by hand: the sampled values hold the
    /// sitting and standing values outside the motion span, and the control points are 2 sitting,
    /// the cubic's 4 (times 0.5, t1, t2, 4.5 s) and 2 standing per path.
    #[test]
    fn initial_tables_hold_the_components_control_points() {
        use crate::motion::{Path, Window};
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let path = |sit, stand| Path::initial(w, sit, stand, 1.5, 2.5);
        let c = Controls {
            paths: [path(-0.3, 0.0), path(0.5, 0.8), path(0.1, 0.03)],
        };
        let (samples, controls) = initial_tables(&c, &[0.0, 0.25, 4.75, 5.0]);
        assert_eq!(samples.header, ["t_s", "hip_x_m", "hip_y_m", "hat_rad"]);
        assert_eq!(samples.rows[1][1..], ["-0.300000", "0.500000", "0.100000"]);
        assert_eq!(samples.rows[3][1..], ["0.000000", "0.800000", "0.030000"]);
        assert_eq!(controls.rows.len(), 3 * 8);
        let hat: Vec<(&str, &str, &str)> = controls
            .rows
            .iter()
            .filter(|r| r[0] == "hat_rad")
            .map(|r| (r[1].as_str(), r[2].as_str(), r[3].as_str()))
            .collect();
        assert_eq!(hat[0], ("sitting", "0.000000", "0.100000"));
        assert_eq!(hat[1], ("sitting", "0.500000", "0.100000"));
        let motion: Vec<f64> = hat[2..6].iter().map(|r| r.1.parse().unwrap()).collect();
        assert!(
            motion
                .iter()
                .zip([0.5, 1.5, 2.5, 4.5])
                .all(|(a, b)| (a - b).abs() < 1e-6),
            "{motion:?}"
        );
        assert_eq!((hat[3].2, hat[4].2), ("0.100000", "0.030000"));
        assert_eq!(hat[7], ("standing", "5.000000", "0.030000"));
    }
}
