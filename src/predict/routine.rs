//! The optimisation routine (section 3.2.3, Figure 3.4): a feasibility stage that drives cost_error
//! to zero, then minimisation of the full cost among motions with zero cost_error, degree elevation
//! of every path (the motion is unchanged), warm start, repeat until the cost settles. As in argmin,
//! each problem (residuals or constraints, and their Jacobians, over the control-point parameters)
//! is separate from its solver.
//!
//! The free parameters are, per path, the interval logits of the motion component's time
//! coordinates and its interior values, plus the sitting hip height and the standing hip AP
//! position (section 3.2.1).
//!
//! Feasibility stage: eq 3.14 is an integral of squares, so with the trapezoidal weights it is a
//! nonlinear least-squares problem ([`StsProblem`]), solved by Levenberg-Marquardt
//! (levenberg-marquardt crate, MINPACK's algorithm), Jacobian by central differences in parallel.
//!
//! Full stage ([`super::constrained`]): at a motion with zero cost_error, eq 3.16 equals
//! cost_torque, so the stage minimises cost_torque subject to eqs 3.1-3.4 as signed constraints
//! (damped Gauss-Newton steps, each a QP). This replaces the thesis' weighted errors inside one
//! cost: with the thesis' weights every optimum of eq 3.16 traded torque for errors (cost_error
//! 20-30 on the Chapter 4 case), and an exterior-penalty ramp with polishing wasted most of the
//! time and landed higher.
//!
//! Other departures, each because the plain scheme stalled: when the cubic cannot reach zero
//! cost_error, the feasibility stage elevates and tries again; both stages work on a model with
//! small margins inside the foot, the reach and the friction, so that their solutions' errors are
//! exactly zero in the true model; quiet sitting takes the relaxed HAT inclination
//! ([`super::controls::relaxed_sitting_hat_rad`]). Every motion the routine keeps has cost_error exactly 0 and its
//! cost is the thesis' eq 3.16.

use super::constrained::Objective;
use super::controls::Controls;
use super::termination::{kkt_residual, Returned, StageOutcome, Termination, KKT_TOLERANCE};
use super::{evaluate, Evaluation, PredictModel};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use rayon::prelude::*;

/// Which cost a stage minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// cost_error alone (eq 3.14).
    Feasibility,
    /// When the feasibility stage's least squares stall: the constrained stage on cost (eq 3.16)
    /// under eqs 3.1-3.4, until its first motion with zero cost_error.
    #[serde(rename = "feasibility_constrained")]
    FeasibilityConstrained,
    /// With muscles (section 5.2.3's second problem): cost_error and the muscles' moment mismatch,
    /// until eq 5.9 has a solution at every sample.
    Muscles,
    /// cost (eq 3.16, eq 5.13 with muscles) among motions with zero cost_error.
    Full,
}

/// The feasibility stage at one degree as nonlinear least squares: with the trapezoidal weights
/// cost_error (eq 3.14) is exactly Σ r² over the error residuals of [`Evaluation`]. Holds the
/// model, the controls whose layout the parameters follow and the current parameters.
pub struct StsProblem<'a> {
    pub model: &'a PredictModel,
    pub base: Controls,
    params: DVector<f64>,
    /// Jacobians computed so far.
    jacobians: std::sync::atomic::AtomicUsize,
}

impl<'a> StsProblem<'a> {
    /// The problem starting from `controls`.
    pub fn new(model: &'a PredictModel, controls: &Controls) -> Self {
        StsProblem {
            model,
            base: controls.clone(),
            params: DVector::from_vec(controls.params(model)),
            jacobians: std::sync::atomic::AtomicUsize::new(0),
        }
    }

    fn residuals_at(&self, p: &[f64]) -> Vec<f64> {
        evaluate(self.model, &self.base.with_params(p, self.model).paths).error_residuals
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for StsProblem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.params.clone_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.params.clone()
    }

    /// A motion the model cannot evaluate (a non-finite residual, e.g. the buttocks compressed to
    /// nothing) gets residuals of [`UNEVALUABLE`] each, so that Levenberg-Marquardt rejects the step
    /// and shrinks its trust region (with `None` it would stop and keep the failed trial point).
    fn residuals(&self) -> Option<DVector<f64>> {
        let mut r = self.residuals_at(self.params.as_slice());
        if r.iter().any(|v| !v.is_finite()) {
            r.iter_mut().for_each(|v| *v = UNEVALUABLE);
        }
        Some(DVector::from_vec(r))
    }

    /// The chain rule through the path values, exact ([`super::constrained::residual_jacobian`]).
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobians.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = self.params.as_slice();
        let columns = super::constrained::residual_jacobian(self.model, &self.base, p, Objective::Errors);
        let m = columns.first().map_or(0, Vec::len);
        let data: Vec<f64> = columns.concat();
        data.iter()
            .all(|v| v.is_finite())
            .then(|| DMatrix::from_vec(m, p.len(), data))
    }
}

/// How the full stage minimises eq 3.16 at each degree (the registry's `solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// cost_torque subject to eqs 3.1-3.4 as constraints, on the model with margins
    /// ([`super::constrained::Objective::Cost`]).
    #[default]
    FeasibleSqp,
    /// eq 3.16's weighted sum as printed, on the true model
    /// ([`super::constrained::Objective::WeightedSum`]).
    WeightedSum,
}

impl Solver {
    /// The solver of the registry's `solver` alternative `name`.
    ///
    /// ```
    /// use sts_lab::predict::routine::Solver;
    /// assert_eq!(Solver::named("weighted_sum"), Some(Solver::WeightedSum));
    /// assert_eq!(Solver::named("fmincon"), None);
    /// ```
    pub fn named(name: &str) -> Option<Solver> {
        match name {
            "feasible_sqp" => Some(Solver::FeasibleSqp),
            "weighted_sum" => Some(Solver::WeightedSum),
            _ => None,
        }
    }
}

/// Settings of the routine.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoutineSettings {
    /// Whole-motion evaluations allowed per stage (Jacobians not counted).
    pub max_evaluations: usize,
    /// Highest motion-component degree (the initial cubic is 3).
    pub max_degree: usize,
    /// The loop stops when successive degrees' costs differ by less than this fraction ...
    pub relative_cost_tolerance: f64,
    /// ... this many degrees in a row.
    pub settle_degrees: usize,
    /// Levenberg-Marquardt's relative tolerance on the cost and the gradient (MINPACK's ftol = gtol);
    /// the full stage stops when three accepted steps in a row each gain less than this (relative).
    pub tolerance: f64,
    /// ... and on the step (MINPACK's xtol; small, because floored time logits make |x| large).
    pub step_tolerance: f64,
    /// The feasibility stage asks for the centre of pressure this far (m) inside toe and heel ...
    pub feasibility_margin_m: f64,
    /// ... and for friction within a coefficient this much lower than the true one ...
    pub feasibility_friction_margin: f64,
    /// ... and for the hip this far (m) inside full reach (less than the standing posture's own
    /// distance from full reach, 0.5 mm with the knee flexed 4°, or standing could never be exact) ...
    pub feasibility_reach_margin_m: f64,
    /// ... and, with muscles, for forces this share of F_max inside their bounds, so that a motion
    /// whose mismatch vanishes there has a solution of eq 5.9 in the true model.
    pub feasibility_muscle_margin: f64,
    /// The full stage's solver (a departure: set in a study's `[departures]`, not here).
    #[serde(skip)]
    pub solver: Solver,
    /// The portfolio of starts of every case (`[predict.search]`).
    #[serde(default)]
    pub search: super::search::SearchSettings,
}

/// The highest Bézier degree a routine may raise its paths to: each degree adds a control point
/// per path, and beyond 20 the Bernstein basis is ill-conditioned in double precision.
pub const MAX_DEGREE: usize = 20;

impl RoutineSettings {
    /// These settings with the solver the departures `choices` name.
    pub fn with_departures(&self, choices: &crate::departures::Choices) -> crate::error::Result<RoutineSettings> {
        let name = choices.get(crate::departures::Key::Solver);
        let solver =
            Solver::named(name).ok_or_else(|| crate::error::Error::Bug(format!("solver '{name}' is not a solver")))?;
        Ok(RoutineSettings { solver, ..self.clone() })
    }

    /// Every setting in its valid range, or the name of the first that is not.
    ///
    /// ```
    /// let mut s = sts_lab::experiment::load(None, None).unwrap().experiment.predict.routine;
    /// assert_eq!(s.check(), Ok(()));
    /// s.max_degree = 1000;
    /// assert_eq!(s.check(), Err("max_degree"));
    /// ```
    pub fn check(&self) -> std::result::Result<(), &'static str> {
        let ok = |c: bool, name| if c { Ok(()) } else { Err(name) };
        // upper bounds: work a run can finish (the thesis' routine stops at degree 8 within a few
        // thousand evaluations)
        ok((1..=1_000_000).contains(&self.max_evaluations), "max_evaluations")?;
        ok((3..=MAX_DEGREE).contains(&self.max_degree), "max_degree")?;
        ok(self.relative_cost_tolerance >= 0.0, "relative_cost_tolerance")?;
        ok(self.settle_degrees >= 1, "settle_degrees")?;
        ok(self.tolerance > 0.0 && self.tolerance.is_finite(), "tolerance")?;
        ok(
            self.step_tolerance > 0.0 && self.step_tolerance.is_finite(),
            "step_tolerance",
        )?;
        ok((0.0..0.05).contains(&self.feasibility_margin_m), "feasibility_margin_m")?;
        ok(
            (0.0..0.01).contains(&self.feasibility_reach_margin_m),
            "feasibility_reach_margin_m",
        )?;
        ok(
            (0.0..0.5).contains(&self.feasibility_friction_margin),
            "feasibility_friction_margin",
        )?;
        ok(
            (0.0..0.02).contains(&self.feasibility_muscle_margin),
            "feasibility_muscle_margin",
        )?;
        self.search.check()
    }
}

/// One stage run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageReport {
    pub degree: usize,
    pub stage: Stage,
    /// Whole-motion evaluations (the feasibility stage's Jacobian columns and the full stage's
    /// chain-rule Jacobians not counted).
    pub evaluations: usize,
    /// Why the stage stopped, its KKT residual and constraint violation at the point it returned,
    /// and its counts.
    #[serde(flatten)]
    pub outcome: StageOutcome,
    pub cost_torque: f64,
    pub cost_error: f64,
    /// eq 5.12 (0 without muscles).
    pub cost_muscles: f64,
}

/// The routine's result: the optimal controls, their evaluation, and every stage run.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub controls: Controls,
    pub evaluation: Evaluation,
    pub history: Vec<StageReport>,
    /// Whether a motion with zero cost_error was found.
    pub feasible: bool,
}

/// The model both stages work on: the true one with a foot [`RoutineSettings::feasibility_margin_m`]
/// shorter (at toe and heel), a hip reach [`RoutineSettings::feasibility_reach_margin_m`] shorter
/// and a friction coefficient [`RoutineSettings::feasibility_friction_margin`] lower (with muscles,
/// force bounds [`RoutineSettings::feasibility_muscle_margin`] × F_max narrower), so that a
/// converged point lies strictly inside the feasible set of the true model (its errors are exactly
/// zero there, not merely small).
fn tight_model(model: &PredictModel, s: &RoutineSettings) -> PredictModel {
    let mut m = model.clone();
    m.foot.toe_m -= s.feasibility_margin_m;
    m.foot.heel_m -= s.feasibility_margin_m;
    m.reach_margin_m = s.feasibility_reach_margin_m;
    m.foot.friction -= s.feasibility_friction_margin;
    if let Some(mus) = &mut m.muscles {
        let st = &mut mus.strength;
        for (lo, hi) in st.f_min_n.iter_mut().zip(st.f_max_n.iter_mut()) {
            let band = s.feasibility_muscle_margin * *hi;
            (*lo, *hi) = (*lo + band, *hi - band);
        }
    }
    m
}

/// The model of the feasibility stages: [`tight_model`] without muscles (cost_error, eq 3.14, does
/// not depend on them; the motion found is evaluated and logged with them).
fn feasibility_model(model: &PredictModel, s: &RoutineSettings) -> PredictModel {
    PredictModel {
        muscles: None,
        ..tight_model(model, s)
    }
}

/// Residual given to every entry of a motion that cannot be evaluated: far above any real residual,
/// small enough that the squared norm of a few thousand stays finite.
const UNEVALUABLE: f64 = 1e100;

/// A stage's result: the controls, their evaluation in the true model and what the stage said of
/// them.
struct Found {
    controls: Controls,
    evaluation: Evaluation,
    outcome: StageOutcome,
}

impl Found {
    /// Whether the motion's cost_error is exactly zero in the true model.
    fn feasible(&self) -> bool {
        self.evaluation.cost_error == 0.0
    }
}

/// A stage's result evaluated in the true `model` and appended to `history`.
fn logged(
    model: &PredictModel,
    (stage, found): (Stage, Controls),
    (evaluations, outcome): (usize, StageOutcome),
    history: &mut Vec<StageReport>,
) -> Found {
    let e = evaluate(model, &found.paths);
    history.push(StageReport {
        degree: found.paths[0].degree(),
        stage,
        evaluations,
        outcome,
        cost_torque: e.cost_torque,
        cost_error: e.cost_error,
        cost_muscles: e.cost_muscles,
    });
    Found {
        controls: found,
        evaluation: e,
        outcome,
    }
}

/// One feasibility stage: Levenberg-Marquardt (MINPACK's lmder with diagonal scaling) on
/// cost_error from `controls`, logged.
fn run_feasibility(
    model: &PredictModel,
    controls: &Controls,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Found {
    let tight = feasibility_model(model, s);
    let problem = StsProblem::new(&tight, controls);
    let n = problem.params.len();
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(s.tolerance)
        .with_gtol(s.tolerance)
        .with_xtol(s.step_tolerance)
        .with_patience((s.max_evaluations / (n + 1)).max(1))
        .minimize(problem);
    let outcome = lm_outcome(&problem, &report);
    let found = controls.with_params(problem.params.as_slice(), model);
    logged(
        model,
        (Stage::Feasibility, found),
        (report.number_of_evaluations, outcome),
        history,
    )
}

/// What Levenberg-Marquardt's `report` says of the point `problem` holds: zero residuals, or its
/// projected gradient ‖Jᵀr‖∞ / max(1, ½‖r‖²) (the stage has no constraints) against
/// [`KKT_TOLERANCE`]; one more Jacobian when the residuals are not zero.
fn lm_outcome(problem: &StsProblem, report: &levenberg_marquardt::MinimizationReport<f64>) -> StageOutcome {
    use levenberg_marquardt::TerminationReason as T;
    let r = problem.residuals().unwrap_or_default();
    let zero = r.iter().all(|v| *v == 0.0);
    let kkt = if zero {
        0.0
    } else {
        problem.jacobian().map_or(f64::NAN, |j| {
            let g = j.transpose() * &r;
            kkt_residual(g.as_slice(), 0.5 * r.norm_squared(), &[]).unwrap_or(f64::NAN)
        })
    };
    let termination = match report.termination {
        _ if zero => Termination::ResidualsZero,
        _ if kkt <= KKT_TOLERANCE => Termination::Converged,
        T::Converged { .. } | T::Orthogonal => Termination::Settled,
        T::LostPatience => Termination::Evaluations,
        T::NoImprovementPossible(_) => Termination::Stalled,
        _ => Termination::Failed,
    };
    StageOutcome {
        termination,
        returned: Returned::Last,
        kkt_residual: kkt,
        max_violation: 0.0,
        iterations: report.number_of_evaluations,
        jacobians: problem.jacobians.load(std::sync::atomic::Ordering::Relaxed),
        qps: 0,
    }
}

/// The feasibility stage (section 3.2.3): cost_error to zero from `initial` (by least squares, then
/// by the constrained stage where they stall, [`STALLED_KKT`]); a degree that cannot reach zero
/// is elevated (the values of its new points become free) and tried again, up to the highest
/// degree. The first motion with zero cost_error, if any.
fn feasibility(
    model: &PredictModel,
    initial: &Controls,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Option<Found> {
    let mut controls = initial.clone();
    loop {
        let least_squares = run_feasibility(model, &controls, s, history);
        let kkt = least_squares.outcome.kkt_residual;
        let found = if !least_squares.feasible() && (kkt.is_nan() || kkt > STALLED_KKT) {
            constrained_feasibility(model, &least_squares.controls, s, history)
        } else {
            least_squares
        };
        if found.feasible() {
            return Some(found);
        }
        if found.controls.paths[0].degree() >= s.max_degree {
            return None;
        }
        controls = found.controls.elevate();
    }
}

/// Levenberg-Marquardt has stalled, not found a local minimum of cost_error, when its KKT residual
/// (projected gradient relative to the cost) stays above this: the minima it settles at on the
/// built-in cases' cubics have 0.004-0.07, its stalls at the errors' kinks 0.7-15 (measured on the
/// chair-height sweep). Only a stall is handed to [`constrained_feasibility`].
const STALLED_KKT: f64 = 0.25;

/// Levenberg-Marquardt stalls where cost_error's max(0, ·) kinks (every trial step rejected at a
/// KKT residual far from zero): the constrained stage linearises the constraints themselves, and
/// stops at its first iterate with zero cost_error in the true model.
fn constrained_feasibility(
    model: &PredictModel,
    start: &Controls,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Found {
    let tight = feasibility_model(model, s);
    let numerics = (s.tolerance, s.max_evaluations);
    let no_errors = |c: &Controls| evaluate(model, &c.paths).cost_error == 0.0;
    let goal = super::constrained::Goal {
        residual_below: f64::INFINITY,
        holds: &no_errors,
    };
    let (found, rep) = super::constrained::minimise(&tight, start, numerics, Objective::Cost, Some(&goal));
    let run = (rep.evaluations, rep.outcome);
    logged(model, (Stage::FeasibilityConstrained, found), run, history)
}

/// Section 5.2.3's second problem, with muscles: from the feasible `start`, a motion that also has a
/// solution of eq 5.9 at every sample: the constrained stage minimising the muscles' moment
/// mismatch of eq 5.12 (w_m ∫ ‖Jᵀ F − Q‖² dt) subject to zero errors. `start` itself when it
/// already has one, when there are no muscles, or when the stage finds none (the degree loop goes on
/// from the feasible motion; the outputs say at which samples eq 5.9 has no solution); with whether
/// the motion returned has a solution of eq 5.9 at every sample (true without muscles).
fn muscle_feasible(
    model: &PredictModel,
    start: Found,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> (Found, bool) {
    if model.muscles.is_none() || muscles_solvable(model, &start.evaluation) {
        return (start, true);
    }
    let tight = tight_model(model, s);
    let numerics = (s.tolerance, s.max_evaluations);
    let solvable = |c: &Controls| {
        let e = evaluate(model, &c.paths);
        e.cost_error == 0.0 && muscles_solvable(model, &e)
    };
    let goal = super::constrained::Goal {
        residual_below: MISMATCH_BELOW,
        holds: &solvable,
    };
    let (found, rep) =
        super::constrained::minimise(&tight, &start.controls, numerics, Objective::Mismatch, Some(&goal));
    let reached = rep.outcome.termination == Termination::GoalReached; // `solvable` holds already
    let run = (rep.evaluations, rep.outcome);
    let found = logged(model, (Stage::Muscles, found), run, history);
    if found.feasible() && (reached || muscles_solvable(model, &found.evaluation)) {
        (found, true)
    } else {
        (start, false)
    }
}

/// The muscles stage checks eq 5.9 only when no residual √w (Jᵀ F − Q) is above this (N m √s):
/// with eq 5.9 solvable, eq 5.12's mismatch is of order ρ² F/(PCSA² r) ~ 1e-4 N m, and one sample
/// of 10 ms weighs √0.01 = 0.1; a mismatch above 0.1 N m rules eq 5.9 out without solving it.
const MISMATCH_BELOW: f64 = 0.01;

/// Whether eq 5.9 has a solution at every sample of `e` (true without muscles).
pub fn muscles_solvable(model: &PredictModel, e: &Evaluation) -> bool {
    let Some(m) = &model.muscles else {
        return true;
    };
    e.samples
        .par_iter()
        .enumerate()
        .filter(|(k, s)| *k == 0 || e.samples[k - 1].state != s.state)
        .all(|(_, s)| m.problem(s.state.joints()).exact(&s.active_nm).is_some())
}

/// The least cost (eq 3.16) at one degree from the feasible `start`. With [`Solver::FeasibleSqp`]
/// the constrained full stage on the tightened model: the motion it returns violates the tightened
/// constraints by far less than the margins, so it has zero cost_error in the true model; one
/// that has not is polished by the feasibility stage and kept only if that makes it feasible at a
/// cost below `start_cost` (`start`'s own cost, N² m² s; `None` when neither gave such a motion).
/// With [`Solver::WeightedSum`] eq 3.16 itself on the true model, whatever cost_error its optimum
/// keeps.
fn optimise_degree(
    model: &PredictModel,
    (start, start_cost): (&Controls, f64),
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Option<Found> {
    let numerics = (s.tolerance, s.max_evaluations);
    if s.solver == Solver::WeightedSum {
        let (found, rep) = super::constrained::minimise(model, start, numerics, Objective::WeightedSum, None);
        let run = (rep.evaluations, rep.outcome);
        return Some(logged(model, (Stage::Full, found), run, history));
    }
    let tight = tight_model(model, s);
    let (found, rep) = super::constrained::minimise(&tight, start, numerics, Objective::Cost, None);
    let run = (rep.evaluations, rep.outcome);
    let found = logged(model, (Stage::Full, found), run, history);
    if found.feasible() {
        return Some(found);
    }
    let polished = run_feasibility(model, &found.controls, s, history);
    (polished.feasible() && polished.evaluation.cost < start_cost).then_some(polished)
}

/// Predict: the feasibility stage, then the degree-elevation loop on the full cost (Figure 3.4)
/// until successive degrees' costs differ by less than the tolerance. Every motion the loop keeps has
/// zero cost_error; `feasible` is false (and the controls are the feasibility stage's best) when no
/// such motion was found.
pub fn predict(model: &PredictModel, initial: &Controls, s: &RoutineSettings) -> Prediction {
    let start = feasible_start(model, initial, s);
    descend(model, start, s)
}

/// The feasibility stage from `initial` (with muscles, then section 5.2.3's second problem): the
/// first motion with zero cost_error, or `initial` when none was found, with the stages' history.
pub struct Start {
    pub controls: Controls,
    pub evaluation: Evaluation,
    pub history: Vec<StageReport>,
    /// Whether the motion has zero cost_error.
    pub feasible: bool,
}

/// The feasibility stage of [`predict`] from `initial`.
pub fn feasible_start(model: &PredictModel, initial: &Controls, s: &RoutineSettings) -> Start {
    let mut history = Vec::new();
    match feasibility(model, initial, s, &mut history).map(|f| muscle_feasible(model, f, s, &mut history).0) {
        Some(f) => Start {
            controls: f.controls,
            evaluation: f.evaluation,
            history,
            feasible: true,
        },
        None => Start {
            evaluation: evaluate(model, &initial.paths),
            controls: initial.clone(),
            history,
            feasible: false,
        },
    }
}

/// The degree-elevation loop of [`predict`] from a feasible `start` (an infeasible one is returned
/// as it is).
pub fn descend(model: &PredictModel, start: Start, s: &RoutineSettings) -> Prediction {
    let Start {
        mut controls,
        evaluation: mut best,
        mut history,
        feasible,
    } = start;
    if !feasible {
        return Prediction {
            evaluation: best,
            controls,
            history,
            feasible,
        };
    }
    // with muscles, a motion whose eq 5.9 has a solution at every sample is only ever replaced by
    // another such motion (section 5.2.3: the prediction stays biomechanically feasible): a
    // degree's motion without one goes through the muscles stage first
    let solvable = muscles_solvable(model, &best);
    let mut flat = 0;
    loop {
        let before = best.cost;
        let solved = optimise_degree(model, (&controls, best.cost), s, &mut history).map(|f| match solvable {
            true => muscle_feasible(model, f, s, &mut history),
            false => (f, false),
        });
        let found_one = solved.is_some();
        let keeps = |(f, ok): &(Found, bool)| f.evaluation.cost < best.cost && (!solvable || *ok);
        if let Some((found, _)) = solved.filter(keeps) {
            (controls, best) = (found.controls, found.evaluation);
        }
        // converged when successive degrees gain less than the tolerance `settle_degrees` times in
        // a row (one flat degree may be a stalled solve rather than convergence); a degree whose
        // stage found no feasible motion is neither flat nor a gain
        let gain = before - best.cost;
        flat = match found_one {
            false => flat,
            true if gain <= s.relative_cost_tolerance * best.cost.abs() => flat + 1,
            true => 0,
        };
        if flat >= s.settle_degrees || controls.paths[0].degree() >= s.max_degree {
            break;
        }
        controls = controls.elevate();
    }
    Prediction {
        evaluation: best,
        controls,
        history,
        feasible: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Window;
    use crate::predict::controls::initial_controls;

    fn settings(max_degree: usize) -> RoutineSettings {
        RoutineSettings {
            max_evaluations: 3000,
            max_degree,
            relative_cost_tolerance: 1e-3,
            settle_degrees: 2,
            tolerance: 1e-4,
            step_tolerance: 1e-10,
            feasibility_margin_m: 0.002,
            feasibility_friction_margin: 0.02,
            feasibility_reach_margin_m: 1e-4,
            feasibility_muscle_margin: 1e-3,
            solver: Solver::default(),
            search: Default::default(),
        }
    }

    fn chapter_4_model() -> PredictModel {
        let spring = crate::contact::Spring::MooneyRivlin {
            mu1_n: 213.0,
            mu2_n: 33.3,
        };
        PredictModel::thesis(0.46, spring, 371.0, 1.089, 1.3e3).unwrap()
    }

    fn window() -> Window {
        Window {
            window_s: 5.0,
            rest_s: 0.5,
        }
    }

    /// The stages' foot is the true one shortened by the margin at both ends, with the friction
    /// coefficient lowered by its margin and the reach shortened by its own.
    #[test]
    fn the_stages_ask_for_margins() {
        let m = chapter_4_model();
        let s = settings(5);
        let tight = tight_model(&m, &s);
        assert!((m.foot.toe_m - tight.foot.toe_m - 0.002).abs() < 1e-15);
        assert!((m.foot.heel_m - tight.foot.heel_m - 0.002).abs() < 1e-15);
        assert!((m.foot.friction - tight.foot.friction - 0.02).abs() < 1e-15);
        assert_eq!((m.reach_margin_m, tight.reach_margin_m), (0.0, 1e-4));
    }

    /// Standing keeps the standing knee flexion (4°) wherever the optimiser puts the hip AP: the
    /// hip-ankle distance is the law-of-cosines leg length, and that posture is inside the reach of
    /// the feasibility stage's model (its reach margin is smaller than standing's own distance from
    /// full reach), so that stage can bring error_h to exactly zero.
    #[test]
    fn standing_keeps_its_knee_and_is_reachable_with_margins() {
        let m = chapter_4_model();
        let c = initial_controls(&m, window());
        let mut p = c.params(&m);
        *p.last_mut().unwrap() = 0.05;
        let moved = c.with_params(&p, &m);
        let (x, y) = (moved.paths[0].stand, moved.paths[1].stand);
        let (l, t) = (m.chain.leg.length_m, m.chain.thigh.length_m);
        let want = l * l + t * t + 2.0 * l * t * 4f64.to_radians().cos();
        assert_eq!(x, 0.05);
        assert!((x * x + y * y - want).abs() < 1e-12);
        let tight = tight_model(&m, &settings(5));
        let e = evaluate(&tight, &moved.paths);
        assert_eq!(e.samples.last().unwrap().errors[0], 0.0);
    }

    #[test]
    fn settings_out_of_range_are_named() {
        assert_eq!(settings(5).check(), Ok(()));
        let bad = |f: fn(&mut RoutineSettings)| {
            let mut s = settings(5);
            f(&mut s);
            s.check()
        };
        assert_eq!(bad(|s| s.max_degree = 2), Err("max_degree"));
        assert_eq!(bad(|s| s.tolerance = f64::NAN), Err("tolerance"));
        assert_eq!(bad(|s| s.feasibility_margin_m = 0.1), Err("feasibility_margin_m"));
    }

    /// From the initial paths of Figure 3.3 (which tip the foot: cost_error > 0), the routine finds
    /// motions with cost_error exactly zero, each kept degree cheaper than the last; the prediction
    /// leaves the seat (no seat force in quiet standing) and ends where its standing values say.
    #[test]
    fn the_routine_finds_a_feasible_cheaper_motion() {
        let m = chapter_4_model();
        let initial = initial_controls(&m, window());
        assert!(evaluate(&m, &initial.paths).cost_error > 1.0);
        let p = predict(&m, &initial, &settings(6));
        assert!(p.feasible);
        assert_eq!(p.evaluation.cost_error, 0.0);
        let first = p.history.iter().find(|r| r.cost_error == 0.0).unwrap();
        assert_eq!(first.stage, Stage::Feasibility);
        assert!(
            p.evaluation.cost < 0.8 * first.cost_torque,
            "{} vs {}",
            p.evaluation.cost,
            first.cost_torque
        );
        let last = p.evaluation.samples.last().unwrap();
        assert_eq!(last.seat_force_n, [0.0, 0.0]);
        assert!((last.hip_m[1] - p.controls.paths[1].stand).abs() < 1e-12);
        // the history reports the degrees in order
        assert!(p.history.windows(2).all(|w| w[0].degree <= w[1].degree));
        // "converged" is first-order optimality of the returned point, nothing else; every stage
        // counts its work
        for r in &p.history {
            let o = &r.outcome;
            let stationary = o.kkt_residual <= KKT_TOLERANCE;
            let feasible = o.max_violation <= super::super::constrained::VIOLATION_TOLERANCE;
            assert_eq!(o.termination.converged(), stationary && feasible, "{r:?}");
            assert!(o.iterations >= 1 && o.jacobians >= 1, "{r:?}");
            let constrained = matches!(r.stage, Stage::Full | Stage::FeasibilityConstrained);
            assert_eq!(o.qps > 0, constrained, "{r:?}");
        }
    }
}
