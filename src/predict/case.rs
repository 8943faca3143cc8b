//! One predicted case: its model from the study, the routine's prediction, and what is derived from
//! it (the modified Kralj events of the predicted feet reaction, the plausibility checks of section
//! 3.4 and, muscle-driven, the muscle forces and geometry), plus the cross-study checks of sections
//! 4.3.2 and 5.3.1.

use super::controls::{initial_controls, Controls};
use super::routine::{Prediction, RoutineSettings};
use super::search::{
    distinct_optima, search, search_portfolio, Optimum, Origin, Search, StartOutcome, StartPoint, StartRecord,
};
use super::termination::Termination;
use super::{Evaluation, PredictModel};
use crate::check::Check;
use crate::error::{Error, Result};
use crate::events::{detect, Definition, KraljSignals, Rules};
use crate::predict::study::{Buttocks, Case, Study};
use std::time::Instant;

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
    pub events: Result<[f64; 6]>,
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
    pub muscles: Option<(Vec<super::muscle_forces::SampleForces>, super::muscle_forces::Geometry)>,
    /// The search's distinct local optima (cheapest first) and every start's outcome; empty when
    /// the case was rebuilt from its record.
    pub optima: Vec<Optimum>,
    pub starts: Vec<StartRecord>,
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
fn duration_s(events: &Result<[f64; 6]>) -> Option<f64> {
    events.as_ref().ok().map(|e| e[5] - e[0])
}

/// The feet reaction of a sample: ground on both feet (F_X, F_Y in N, M_Z about the ankle in N m,
/// COP in m anterior of the ankle). Static foot: M_Z = r_N N + h F_f (Figure 3.2).
pub fn feet_reaction(m: &PredictModel, s: &crate::predict::Sample) -> [f64; 4] {
    let f = &s.feet;
    let mz = if f.r_n_m.is_finite() {
        f.r_n_m * f.normal_n + m.foot.ankle_height_m * f.friction_n
    } else {
        m.foot.com_x_m * m.foot.weight_n - s.ankle_moment_nm
    };
    [f.friction_n, f.normal_n, mz, f.r_n_m]
}

/// The modified Kralj events of a prediction: the feet reaction and knee angle at the model's
/// step, the event rules of docs/data-contract.md with the edges and the standing window shortened
/// to the 0.5 s quiet components of the prediction window, and seat-off (event2) at the model's
/// exact contact loss, the first sample without seat force ([`Evaluation::seat_off`]).
fn predicted_events(m: &PredictModel, e: &Evaluation, rest_s: f64) -> Result<[f64; 6]> {
    let feet: Vec<[f64; 4]> = e.samples.iter().map(|s| feet_reaction(m, s)).collect();
    let col = |i: usize| feet.iter().map(|r| r[i]).collect::<Vec<f64>>();
    let knee: Vec<f64> = e.samples.iter().map(|s| s.state.joints().knee).collect();
    let rate = 1.0 / m.dt_s;
    let (fx, fy, mz) = (col(0), col(1), col(2));
    let signals = KraljSignals::new(rate, [&fx, &fy, &mz], rate, &knee);
    let rules = Rules {
        edge_s: rest_s / 2.0,
        standing_window_s: rest_s,
        simultaneous_onsets: true,
        contact_loss: e.samples.iter().position(|s| s.seat_force_n[1] == 0.0),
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

/// The plausibility checks of section 3.4 on one case: it ends standing with zero cost_error,
/// seat-off happens, and the duration is plausible.
fn checks(
    p: &Prediction,
    events: &Result<[f64; 6]>,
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

/// The prediction problem of one case of `study` on the buttocks `b`: its model ([`case_model`]),
/// the routine `settings` with the solver the study's departures name, and the initial controls
/// (section 3.2's cubic paths).
pub fn case_problem(
    study: &Study,
    case: &Case,
    b: &Buttocks,
    settings: &RoutineSettings,
) -> Result<(PredictModel, RoutineSettings, Controls)> {
    let model = case_model(study, case, b)?;
    let settings = settings.with_departures(&study.departures)?;
    let initial = initial_controls(&model, crate::data::prediction_window()?);
    Ok((model, settings, initial))
}

/// Predict one case of `study` with the buttocks `b` and the routine `settings` (the study's
/// departures applied) by its portfolio of starts ([`super::search`]), with its events, checks
/// and, with muscles, forces and geometry.
pub fn run_case(study: &Study, case: &Case, b: &Buttocks, settings: &RoutineSettings) -> Result<CaseResult> {
    run_case_from(study, case, b, settings, Vec::new())
}

/// [`run_case`] with the `extra` starts after the portfolio's own (a sweep's neighbours' optima).
pub fn run_case_from(
    study: &Study,
    case: &Case,
    b: &Buttocks,
    settings: &RoutineSettings,
    extra: Vec<StartPoint>,
) -> Result<CaseResult> {
    let (model, settings, _) = case_problem(study, case, b, settings)?;
    let window = crate::data::prediction_window()?;
    let t = Instant::now();
    let found = search_portfolio(&model, window, &settings, extra);
    let solve_time_s = t.elapsed().as_secs_f64();
    searched((study, case), model, found, &settings, solve_time_s)
}

/// Another case's optimum to start from: its name, its model and its controls.
pub struct Neighbour<'a> {
    pub name: &'a str,
    pub model: &'a PredictModel,
    pub controls: &'a Controls,
}

/// Continue a case of `study` (buttocks `b`, routine `settings`) from the optima of `neighbours`
/// (a sweep's continuation): each neighbour's controls carried over with the same parameters (the
/// sitting hip keeps its share of the tissue compressed on this case's chair), every one searched
/// to the end. The case's result when the cheapest feasible motion found costs less than
/// `previous_cost` (N² m² s) by more than the routine's relative tolerance, or when the case had no
/// feasible motion (`None`); its optima and starts are those of these starts alone.
pub fn continue_case(
    (study, case, b): (&Study, &Case, &Buttocks),
    settings: &RoutineSettings,
    neighbours: &[Neighbour],
    previous_cost: Option<f64>,
) -> Result<Option<CaseResult>> {
    let (model, settings, _) = case_problem(study, case, b, settings)?;
    let starts: Vec<StartPoint> = neighbours
        .iter()
        .map(|n| StartPoint {
            origin: Origin::Neighbour(n.name.to_string()),
            controls: n.controls.with_params(&n.controls.params(n.model), &model),
        })
        .collect();
    let t = Instant::now();
    let keep = starts.len();
    let found = search(&model, starts, &settings, keep);
    let solve_time_s = t.elapsed().as_secs_f64();
    let Some(k) = found.best else {
        return Ok(None);
    };
    let cost = found.starts[k]
        .prediction
        .as_ref()
        .map_or(f64::INFINITY, |p| p.evaluation.cost);
    let better = previous_cost.is_none_or(|c| c - cost > settings.relative_cost_tolerance * c.abs());
    if !better {
        return Ok(None);
    }
    searched((study, case), model, found, &settings, solve_time_s).map(Some)
}

/// A case's result from its search `found` on `model` with the routine `settings`: the reported
/// start's prediction assessed, with the distinct optima (one within the routine's relative
/// tolerance) and every start's record.
fn searched(
    (study, case): (&Study, &Case),
    model: PredictModel,
    mut found: Search,
    settings: &RoutineSettings,
    solve_time_s: f64,
) -> Result<CaseResult> {
    let rest_s = crate::data::prediction_window()?.rest_s;
    let relative_tolerance = settings.relative_cost_tolerance;
    let optima = distinct_optima(&found, relative_tolerance)
        .into_iter()
        .map(|(k, members)| optimum(&model, (&found.starts[k], found.solvable[k]), members.len(), rest_s))
        .collect();
    let starts = found.starts.iter().map(|s| s.record()).collect();
    let k = found.reported();
    let reported = &mut found.starts[k];
    let prediction = reported
        .prediction
        .take()
        .ok_or_else(|| Error::Bug("the reported start has no prediction".into()))?;
    let initial = reported.controls.clone();
    let mut r = assess(study, case, model, initial, prediction, solve_time_s)?;
    (r.optima, r.starts) = (optima, starts);
    Ok(r)
}

/// The summary entry of the optimum `s` reached (by `starts` starts in all; `solvable`: eq 5.9
/// has a solution at every sample of it).
fn optimum(model: &PredictModel, (s, solvable): (&StartOutcome, bool), starts: usize, rest_s: f64) -> Optimum {
    let p = s.prediction.as_ref();
    let e = p.map(|p| &p.evaluation);
    let last = p.and_then(|p| p.history.last());
    Optimum {
        cost: e.map_or(f64::NAN, |e| e.cost),
        cost_torque: e.map_or(f64::NAN, |e| e.cost_torque),
        duration_s: e.and_then(|e| duration_s(&predicted_events(model, e, rest_s))),
        termination: last.map_or(Termination::Failed, |r| r.outcome.termination),
        kkt_residual: last.map_or(f64::NAN, |r| r.outcome.kkt_residual),
        start: s.origin.to_string(),
        starts,
        muscle_feasible: solvable,
    }
}

/// A case's result from its model, initial paths and prediction: the predicted events, the checks and, with
/// muscles, the forces and geometry.
pub(crate) fn assess(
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
            let forces = super::muscle_forces::forces(m, e);
            let span = events.as_ref().map_or((0.0, window.window_s), |ev| (ev[0], ev[5]));
            checks.extend(super::muscle_forces::muscle_checks(m, e, &forces, span));
            let geometry = super::muscle_forces::geometry(m)?;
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
        optima: Vec::new(),
        starts: Vec::new(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::fit::Model;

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
}
