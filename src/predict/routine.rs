//! The optimisation routine (section 3.2.3, Figure 3.4): a feasibility stage that drives cost_error
//! to zero, then minimisation of the full cost, degree elevation of every path (the motion is
//! unchanged), warm start, repeat until the cost settles. As in argmin, the problem ([`StsProblem`]:
//! residuals and Jacobian over the control-point parameters) is separate from the solver.
//!
//! Solver: eqs 3.14-3.16 are integrals of squares, so with the trapezoidal weights each stage is a
//! nonlinear least-squares problem, solved by Levenberg-Marquardt (levenberg-marquardt crate,
//! MINPACK's algorithm). The Jacobian is central finite differences with a fixed step, columns
//! evaluated in parallel in a fixed order (deterministic). The free parameters are, per path, the
//! interval logits of the motion component's time coordinates and its interior values, plus the
//! sitting hip height and the standing hip AP position (section 3.2.1).
//!
//! Departures from the thesis, each because the plain scheme stalled (measured on the Chapter 4
//! case): (1) when the cubic cannot reach zero cost_error, the feasibility stage elevates and tries
//! again; (2) an optimum of eq 3.16 that still has errors is re-solved with the error weights grown
//! by [`RoutineSettings::penalty_factor`] per level (exterior penalty) and polished by the
//! feasibility stage; (3) the feasibility stage asks for small margins inside the foot and the
//! reach so that its solution's errors are exactly zero.
//! Every motion the routine keeps has cost_error exactly 0 and its cost is the thesis' eq 3.16.

use super::{evaluate, Evaluation, PredictModel};
use crate::motion::{Path, Window};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use rayon::prelude::*;

/// The three paths: hip X, hip Y (m, relative to the ankle) and HAT inclination (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    pub paths: [Path; 3],
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Smallest compression fraction the sitting-height logit represents (keeps the logit finite).
const FRACTION_FLOOR: f64 = 1e-9;

impl Controls {
    /// The free parameters, in a fixed order: per path its time logits then interior values; then
    /// the sitting hip height as a logit of the tissue compression (section 3.2.1: bounded so that
    /// the ITs stay in contact: 0 < compression < L) and the standing hip AP position (m).
    pub fn params(&self, model: &PredictModel) -> Vec<f64> {
        let mut p: Vec<f64> = self
            .paths
            .iter()
            .flat_map(|q| q.time_logits.iter().chain(&q.interior_values).copied())
            .collect();
        let (low, touch) = model.sitting_hip_range_m(self.paths[2].sit);
        let f = ((touch - self.paths[1].sit) / (touch - low)).clamp(FRACTION_FLOOR, 1.0 - FRACTION_FLOOR);
        p.push((f / (1.0 - f)).ln());
        p.push(self.paths[0].stand);
        p
    }

    /// The controls with the parameters `p` (same layout as [`Controls::params`]).
    pub fn with_params(&self, p: &[f64], model: &PredictModel) -> Controls {
        let mut out = self.clone();
        let mut k = 0;
        for q in out.paths.iter_mut() {
            for v in q.time_logits.iter_mut().chain(q.interior_values.iter_mut()) {
                *v = p[k];
                k += 1;
            }
        }
        out.paths[1].sit = model.sitting_hip_m(out.paths[2].sit, sigmoid(p[k]));
        out.paths[0].stand = p[k + 1];
        out.paths[1].stand = model.standing_hip_m(p[k + 1]);
        out
    }

    /// Every path one degree higher (eq 3.13); the motion is unchanged.
    pub fn elevate(&self) -> Controls {
        Controls {
            paths: self.paths.clone().map(|q| q.elevate()),
        }
    }
}

/// The initial paths of Figure 3.3 on `window`: cubic motion components from the model's sitting to
/// its standing values, both intermediate points of every path at the same shares of the motion
/// span; the sitting hip height compresses the buttocks by the initial share, and the standing hip
/// height is that of the leg with the standing knee flexion.
///
/// ```
/// use sts_lab::contact::Spring;
/// use sts_lab::motion::Window;
/// use sts_lab::predict::{routine::initial_controls, PredictModel};
/// let m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
/// let c = initial_controls(&m, Window { window_s: 5.0, rest_s: 0.5 });
/// let (low, touch) = m.sitting_hip_range_m(c.paths[2].sit);
/// assert!(c.paths[1].sit > low && c.paths[1].sit < touch);     // ITs on the seat
/// assert!(c.paths[1].stand < m.chain.leg.length_m + m.chain.thigh.length_m);
/// ```
pub fn initial_controls(model: &PredictModel, window: Window) -> Controls {
    let ip = &model.initial_paths;
    let (a, b) = window.motion_span();
    let [t1, t2] = ip.intermediate_shares.map(|f| a + f * (b - a));
    Controls {
        paths: [
            Path::initial(window, ip.sitting_hip_x_m, ip.standing_hip_x_m, t1, t2),
            Path::initial(
                window,
                model.sitting_hip_m(ip.sitting_hat_rad, ip.sitting_compression),
                model.standing_hip_m(ip.standing_hip_x_m),
                t1,
                t2,
            ),
            Path::initial(window, ip.sitting_hat_rad, ip.standing_hat_rad, t1, t2),
        ],
    }
}

/// Which cost a stage minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// cost_error alone (eq 3.14).
    Feasibility,
    /// cost (eq 3.16).
    Full,
}

impl Stage {
    /// The stage's name in the output files.
    pub fn key(self) -> &'static str {
        match self {
            Stage::Feasibility => "feasibility",
            Stage::Full => "full",
        }
    }
}

/// The prediction problem at one degree as nonlinear least squares: eqs 3.14-3.16 are integrals of
/// squares, so with the trapezoidal weights the stage's cost is exactly Σ r² over the residuals of
/// [`Evaluation`] (errors alone, or torques and errors). Holds the model, the controls whose layout
/// the parameters follow, the stage, the central-difference step and the current parameters.
pub struct StsProblem<'a> {
    pub model: &'a PredictModel,
    pub base: Controls,
    pub stage: Stage,
    /// Multiplier of the error residuals in the full cost (1: eq 3.16 itself).
    pub penalty: f64,
    pub step: f64,
    params: DVector<f64>,
}

impl<'a> StsProblem<'a> {
    /// The problem of `stage` starting from `controls`.
    pub fn new(model: &'a PredictModel, controls: &Controls, stage: Stage, penalty: f64, step: f64) -> Self {
        StsProblem {
            model,
            base: controls.clone(),
            stage,
            penalty,
            step,
            params: DVector::from_vec(controls.params(model)),
        }
    }

    fn residuals_at(&self, p: &[f64]) -> Vec<f64> {
        let e = evaluate(self.model, &self.base.with_params(p, self.model).paths);
        match self.stage {
            Stage::Feasibility => e.error_residuals,
            Stage::Full => {
                let root = self.penalty.sqrt();
                let errors = e.error_residuals.iter().map(|r| root * r);
                e.torque_residuals.iter().copied().chain(errors).collect()
            }
        }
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

    /// Central differences, one column per parameter, evaluated in parallel in a fixed order.
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let p = self.params.as_slice();
        let columns: Vec<Vec<f64>> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let (mut a, mut b) = (p.to_vec(), p.to_vec());
                a[i] += self.step;
                b[i] -= self.step;
                let (ra, rb) = (self.residuals_at(&a), self.residuals_at(&b));
                ra.iter().zip(&rb).map(|(x, y)| (x - y) / (2.0 * self.step)).collect()
            })
            .collect();
        let m = columns.first().map_or(0, Vec::len);
        let data: Vec<f64> = columns.concat();
        data.iter()
            .all(|v| v.is_finite())
            .then(|| DMatrix::from_vec(m, p.len(), data))
    }
}

/// Settings of the routine.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoutineSettings {
    /// Central-difference step on the parameters (logits and m / rad).
    pub fd_step: f64,
    /// Residual evaluations allowed per stage (the Jacobian's columns not counted).
    pub max_evaluations: usize,
    /// Highest motion-component degree (the initial cubic is 3).
    pub max_degree: usize,
    /// The loop stops when successive degrees' costs differ by less than this fraction ...
    pub relative_cost_tolerance: f64,
    /// ... this many degrees in a row.
    pub settle_degrees: usize,
    /// Levenberg-Marquardt's relative tolerance on the cost and the gradient (MINPACK's ftol = gtol).
    pub tolerance: f64,
    /// ... and on the step (MINPACK's xtol; small, because floored time logits make |x| large).
    pub step_tolerance: f64,
    /// The feasibility stage asks for the centre of pressure this far (m) inside toe and heel ...
    pub feasibility_margin_m: f64,
    /// ... and for friction within a coefficient this much lower than the true one ...
    pub feasibility_friction_margin: f64,
    /// ... and for the hip this far (m) inside full reach (less than the standing posture's own
    /// distance from full reach, 0.5 mm with the knee flexed 4°, or standing could never be exact).
    pub feasibility_reach_margin_m: f64,
    /// Growth of the error terms' weight when an optimum of the full cost has errors (> 1) ...
    pub penalty_factor: f64,
    /// ... up to this multiple of the thesis' weights.
    pub max_penalty: f64,
}

impl RoutineSettings {
    /// Every setting in its valid range, or the name of the first that is not.
    pub fn check(&self) -> std::result::Result<(), &'static str> {
        let ok = |c: bool, name| if c { Ok(()) } else { Err(name) };
        ok(self.fd_step > 0.0 && self.fd_step.is_finite(), "fd_step")?;
        ok(self.max_evaluations > 0, "max_evaluations")?;
        ok(self.max_degree >= 3, "max_degree")?;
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
            self.penalty_factor > 1.0 && self.penalty_factor.is_finite(),
            "penalty_factor",
        )?;
        ok(self.max_penalty >= 1.0 && self.max_penalty.is_finite(), "max_penalty")
    }
}

/// One stage run.
#[derive(Debug, Clone, PartialEq)]
pub struct StageReport {
    pub degree: usize,
    pub stage: Stage,
    /// Multiplier of the error terms in the full cost (1: the thesis' cost).
    pub penalty: f64,
    pub evaluations: usize,
    pub termination: String,
    pub cost_torque: f64,
    pub cost_error: f64,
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

/// The model a stage's residuals use: the true one for the thesis' cost (penalty 1); otherwise a
/// foot [`RoutineSettings::feasibility_margin_m`] shorter (at toe and heel), a hip reach
/// [`RoutineSettings::feasibility_reach_margin_m`] shorter and a friction coefficient
/// [`RoutineSettings::feasibility_friction_margin`] lower, so that Levenberg-Marquardt's
/// converged point lies strictly inside the feasible set of the true model (its errors are exactly
/// zero there, not merely small).
fn stage_model(model: &PredictModel, stage: Stage, penalty: f64, s: &RoutineSettings) -> PredictModel {
    let mut m = model.clone();
    if stage == Stage::Feasibility || penalty > 1.0 {
        m.foot.toe_m -= s.feasibility_margin_m;
        m.foot.heel_m -= s.feasibility_margin_m;
        m.reach_margin_m = s.feasibility_reach_margin_m;
        m.foot.friction -= s.feasibility_friction_margin;
    }
    m
}

/// Residual given to every entry of a motion that cannot be evaluated: far above any real residual,
/// small enough that the squared norm of a few thousand stays finite.
const UNEVALUABLE: f64 = 1e100;

/// One stage: Levenberg-Marquardt (MINPACK's lmder with diagonal scaling) from `controls`, the
/// error terms multiplied by `penalty` in the full cost.
fn run_stage(
    model: &PredictModel,
    controls: &Controls,
    stage: Stage,
    penalty: f64,
    s: &RoutineSettings,
) -> (Controls, StageReport) {
    let tight = stage_model(model, stage, penalty, s);
    let problem = StsProblem::new(&tight, controls, stage, penalty, s.fd_step);
    let n = problem.params.len();
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(s.tolerance)
        .with_gtol(s.tolerance)
        .with_xtol(s.step_tolerance)
        .with_patience((s.max_evaluations / (n + 1)).max(1))
        .minimize(problem);
    let out = controls.with_params(problem.params.as_slice(), model);
    let e = evaluate(model, &out.paths);
    (
        out,
        StageReport {
            degree: controls.paths[0].degree(),
            stage,
            penalty,
            evaluations: report.number_of_evaluations,
            termination: format!("{:?}", report.termination),
            cost_torque: e.cost_torque,
            cost_error: e.cost_error,
        },
    )
}

/// [`run_stage`] with its report appended to `history`: the controls found, whether their cost_error
/// is exactly zero, and their cost_torque.
fn run_logged(
    model: &PredictModel,
    controls: &Controls,
    (stage, penalty): (Stage, f64),
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> (Controls, bool, f64) {
    let (found, rep) = run_stage(model, controls, stage, penalty, s);
    let out = (found, rep.cost_error == 0.0, rep.cost_torque);
    history.push(rep);
    out
}

/// The feasibility stage (section 3.2.3): cost_error to zero from `initial`; a degree that cannot
/// reach zero is elevated (the values of its new points become free) and tried again, up to the
/// highest degree. The first motion with zero cost_error, if any.
fn feasibility(
    model: &PredictModel,
    initial: &Controls,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Option<Controls> {
    let mut controls = initial.clone();
    loop {
        let (found, feasible, _) = run_logged(model, &controls, (Stage::Feasibility, 1.0), s, history);
        if feasible {
            return Some(found);
        }
        if found.paths[0].degree() >= s.max_degree {
            return None;
        }
        controls = found.elevate();
    }
}

/// The least cost (eq 3.16) with zero cost_error at one degree, from the feasible `start`. The
/// thesis' cost first; while its optimum has errors, the same again from `start` with the error
/// terms weighted [`RoutineSettings::penalty_factor`] times more (an exterior penalty: the
/// optimum's errors shrink as the weight grows), up to [`RoutineSettings::max_penalty`]. An
/// optimum with errors is polished by the feasibility stage (the tightened foot's margins absorb
/// what is left) and kept when that brings its errors to zero at a cost below `start`'s. `None` when
/// no level gave such a motion.
fn optimise_degree(
    model: &PredictModel,
    start: &Controls,
    s: &RoutineSettings,
    history: &mut Vec<StageReport>,
) -> Option<Controls> {
    let start_cost = evaluate(model, &start.paths).cost;
    let mut penalty = 1.0;
    loop {
        let (found, feasible, _) = run_logged(model, start, (Stage::Full, penalty), s, history);
        if feasible {
            return Some(found);
        }
        let (polished, feasible, cost) = run_logged(model, &found, (Stage::Feasibility, 1.0), s, history);
        if feasible && cost < start_cost {
            return Some(polished);
        }
        if penalty >= s.max_penalty {
            return None;
        }
        penalty = (penalty * s.penalty_factor).min(s.max_penalty);
    }
}

/// Predict: the feasibility stage, then the degree-elevation loop on the full cost (Figure 3.4)
/// until successive degrees' costs differ by less than the tolerance. Every motion the loop keeps has
/// zero cost_error; `feasible` is false (and the controls are the feasibility stage's best) when no
/// such motion was found.
pub fn predict(model: &PredictModel, initial: &Controls, s: &RoutineSettings) -> Prediction {
    let mut history = Vec::new();
    let Some(mut controls) = feasibility(model, initial, s, &mut history) else {
        return Prediction {
            evaluation: evaluate(model, &initial.paths),
            controls: initial.clone(),
            history,
            feasible: false,
        };
    };
    let mut best = evaluate(model, &controls.paths);
    let mut flat = 0;
    loop {
        let before = best.cost;
        if let Some(found) = optimise_degree(model, &controls, s, &mut history) {
            let e = evaluate(model, &found.paths);
            if e.cost < best.cost {
                best = e;
                controls = found;
            }
        }
        // converged when successive degrees gain less than the tolerance `settle_degrees` times in
        // a row (one flat degree may be a stalled solve rather than convergence)
        let gain = before - best.cost;
        flat = if gain <= s.relative_cost_tolerance * best.cost.abs() {
            flat + 1
        } else {
            0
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

    #[test]
    fn params_round_trip_and_elevation_keep_the_motion() {
        let model = PredictModel::thesis(
            0.46,
            crate::contact::Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 34.0,
            },
            371.0,
            1.0,
            1.3e3,
        )
        .unwrap();
        let (low, touch) = model.sitting_hip_range_m(0.10);
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let c = Controls {
            paths: [
                Path::initial(w, -0.36, 0.03, 1.5, 2.0),
                Path::initial(w, 0.5 * (low + touch), 0.80, 1.5, 2.2),
                Path::initial(w, 0.10, 0.05, 1.2, 2.0),
            ],
        };
        let p = c.params(&model);
        assert_eq!(p.len(), 3 * 3 + 2);
        let back = c.with_params(&p, &model);
        assert!((back.paths[1].sit - c.paths[1].sit).abs() < 1e-12);
        // any logit keeps the ITs in contact: the sitting hip between the two heights
        let mut far = p.clone();
        far[9] = 40.0;
        assert!(c.with_params(&far, &model).paths[1].sit >= low);
        let e = c.elevate();
        assert_eq!(e.params(&model).len(), 3 * (4 + 1) + 2);
        for k in 0..=50 {
            let t = 0.1 * k as f64;
            for i in 0..3 {
                assert!((e.paths[i].value_at(t).0 - c.paths[i].value_at(t).0).abs() < 1e-12);
            }
        }
    }

    fn settings(max_degree: usize) -> RoutineSettings {
        RoutineSettings {
            fd_step: 1e-6,
            max_evaluations: 3000,
            max_degree,
            relative_cost_tolerance: 1e-3,
            settle_degrees: 2,
            tolerance: 1e-4,
            step_tolerance: 1e-10,
            feasibility_margin_m: 0.002,
            feasibility_friction_margin: 0.02,
            feasibility_reach_margin_m: 1e-4,
            penalty_factor: 100.0,
            max_penalty: 1e6,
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

    /// The feasibility stage's foot is the true one shortened by the margin at both ends, with the
    /// friction coefficient lowered by its margin; the full cost's (penalty 1) is the true one.
    #[test]
    fn the_feasibility_stage_asks_for_margins() {
        let m = chapter_4_model();
        let s = settings(5);
        let tight = stage_model(&m, Stage::Feasibility, 1.0, &s);
        assert!((m.foot.toe_m - tight.foot.toe_m - 0.002).abs() < 1e-15);
        assert!((m.foot.heel_m - tight.foot.heel_m - 0.002).abs() < 1e-15);
        assert!((m.foot.friction - tight.foot.friction - 0.02).abs() < 1e-15);
        assert_eq!((m.reach_margin_m, tight.reach_margin_m), (0.0, 1e-4));
        assert_eq!(stage_model(&m, Stage::Full, 1.0, &s).foot, m.foot);
        assert_eq!(stage_model(&m, Stage::Full, 10.0, &s).foot, tight.foot);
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
        let tight = stage_model(&m, Stage::Feasibility, 1.0, &settings(5));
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
        assert_eq!(bad(|s| s.fd_step = 0.0), Err("fd_step"));
        assert_eq!(bad(|s| s.max_degree = 2), Err("max_degree"));
        assert_eq!(bad(|s| s.tolerance = f64::NAN), Err("tolerance"));
        assert_eq!(bad(|s| s.penalty_factor = 1.0), Err("penalty_factor"));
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
    }
}
