//! The full-cost stage of the routine as a constrained problem: minimise cost_torque (eq 3.15)
//! subject to zero errors (eqs 3.1-3.4 as signed constraints at every sample), which is eq 3.16's
//! optimum among the motions with zero cost_error (section 3.2.3: "the optimal control points are
//! those that minimize cost with zero associated error").
//!
//! Solver: sequential quadratic programming with a Gauss-Newton Hessian and Levenberg-Marquardt
//! damping. Each step solves a dense QP ([`crate::qp`]) with the constraints linearised at the current motion:
//! minimise ½‖r + J δ‖² + ½ λ δᵀ diag(JᵀJ) δ subject to c + G δ ≤ 0. A trial is accepted when it
//! lowers the ℓ1 merit ½‖r‖² + ρ Σ max(0, c) (ρ above the QP's multipliers, so the merit's minima
//! are feasible); otherwise λ grows. Iterates may cross infeasible motions, as the thesis' weighted
//! errors let fmincon do; the stage returns the cheapest iterate whose constraints hold to
//! [`VIOLATION_TOLERANCE`]. The constraints are those of the routine's tightened model (its
//! margins), so that motion is strictly feasible for the true one. J and G by the chain rule
//! through the path values ([`jacobians`]), in parallel (deterministic).

use super::controls::Controls;
use super::evaluate::{
    grid, objective_terms, runs, sample, sample_with, values_of, PathValue, Run, Sample, MAX_OBJECTIVE,
};
use super::termination::{kkt_residual, Returned, StageOutcome, Termination, ACTIVE_TOLERANCE, KKT_TOLERANCE};
use super::PredictModel;
use crate::numeric::Real;
use crate::qp::{DenseQp, QpStop};
use nalgebra::{Const, U1};
use nalgebra::{DMatrix, DVector};
use num_dual::DualSVec64;
use rayon::prelude::*;

/// Signed constraints per sample: reach, toe, heel, lift, slip forward, slip back.
const CONSTRAINTS: usize = 6;

/// Largest accepted violation of a scaled constraint (reach / foot length, moments / (body weight ·
/// foot length), forces / body weight): inside the routine's margins (0.1 mm of reach is 4e-4 foot
/// lengths; 2 mm of foot is 8e-3 of it times N / body weight; a friction coefficient 0.02 is 0.02
/// times N / body weight), so such a motion normally has cost_error exactly 0 in the true model.
/// Lift has no margin, and N can be small: the routine checks the true cost_error of what this
/// stage returns and polishes a motion that is not exactly feasible.
pub const VIOLATION_TOLERANCE: f64 = 1e-5;

/// Constraints further inside than this (scaled) are left out of a step's QP: a damped step cannot
/// cross them, and a trial that does is rejected by the violation check.
const ACTIVE_BAND: f64 = 0.05;

/// Relative tolerance of a step's QP on its residuals and complementarity gap ([`DenseQp::solve`]).
const QP_TOLERANCE: f64 = 1e-6;

/// Damping bounds and factors (MINPACK-like trust-region control through λ).
const LAMBDA_START: f64 = 1e-3;
const LAMBDA_MAX: f64 = 1e10;
const LAMBDA_MIN: f64 = 1e-12;
/// λ's factor after a rejected trial.
const LAMBDA_GROWTH: f64 = 4.0;

fn add(p: &[f64], d: &[f64]) -> Vec<f64> {
    p.iter().zip(d).map(|(x, y)| x + y).collect()
}

/// A sample's signed constraints, scaled (≤ 0 feasible): eq 3.4 reach over the foot length; the
/// foot's [`crate::body::feasibility::Foot::constraints`] with moments over body weight × foot
/// length and forces over body weight.
fn sample_constraints<T: Real>(model: &PredictModel, s: &Sample<T>) -> [T; CONSTRAINTS] {
    let f = &model.foot;
    let length = f.toe_m + f.heel_m;
    let weight = model.body.mass_kg * model.chain.gravity_m_s2;
    let reach = model.chain.leg.length_m + model.chain.thigh.length_m - model.reach_margin_m;
    let [toe, heel, lift, forward, back] = f.constraints(s.ankle_force_n[0], s.ankle_force_n[1], s.ankle_moment_nm);
    let [x, y] = s.hip_cmd_m;
    [
        ((x * x + y * y).sqrt() - reach) / length,
        toe / (weight * length),
        heel / (weight * length),
        lift / weight,
        forward / weight,
        back / weight,
    ]
}

/// What a stage minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// cost_torque + cost_muscles (eq 3.15; eq 5.13 without its zero cost_error), subject to the
    /// constraints.
    Cost,
    /// The muscles' moment mismatch alone, w_m ∫ ‖Jᵀ F − Q‖² dt (section 5.2.3's second problem),
    /// subject to the constraints.
    Mismatch,
    /// eq 3.16 as printed (eq 5.13 with muscles): cost_torque + cost_muscles + cost_error, without
    /// constraints.
    WeightedSum,
    /// cost_error alone (eq 3.14), without constraints: the feasibility stage's least squares
    /// (its residuals are [`super::evaluate::Evaluation::error_residuals`]).
    Errors,
}

impl Objective {
    /// Whether trial steps must not add violation (the mismatch stage starts feasible and its only
    /// use is a feasible motion: an infeasible iterate whose merit looks lower at a small ρ would
    /// strand it).
    fn stays_feasible(self) -> bool {
        self == Objective::Mismatch
    }

    /// Which of a sample's [`sample_quantities`] the objective sums, and the factor on them: the
    /// mismatch without w_m (∫ ‖Jᵀ F − Q‖² dt, N² m² s), whose tiny weight would leave the stage's
    /// tolerances and damping floors nothing to work with; the weighted sum adds the weighted
    /// errors of eq 3.14.
    fn terms(self, model: &PredictModel) -> (Vec<usize>, f64) {
        let objective = 0..super::evaluate::objective_len(model);
        match (self, &model.muscles) {
            (Objective::Mismatch, Some(m)) => ((3..6).collect(), 1.0 / m.w_m.sqrt()),
            (Objective::WeightedSum, _) => (objective.chain(ERRORS).collect(), 1.0),
            (Objective::Errors, _) => (ERRORS.collect(), 1.0),
            _ => (objective.collect(), 1.0),
        }
    }

    /// Whether eqs 3.1-3.4 are constraints of the stage (not of the weighted sum).
    fn constrained(self) -> bool {
        !matches!(self, Objective::WeightedSum | Objective::Errors)
    }
}

/// A candidate motion on the cost grid: its controls, the grid's times (s), the path values there
/// and their [`Run`]s (quiet sitting and standing each one run, computed once).
#[derive(Clone)]
struct Gridded {
    controls: Controls,
    times: Vec<f64>,
    values: [Vec<PathValue>; 3],
    runs: Vec<Run>,
}

impl Gridded {
    /// The motion of the parameters `p` of `base`.
    fn new(model: &PredictModel, base: &Controls, p: &[f64]) -> Gridded {
        let controls = base.with_params(p, model);
        let (times, weights) = grid(model, base.paths[0].window.window_s);
        let values = controls.paths.each_ref().map(|q| q.values_at(&times));
        let runs = runs(&values, &weights);
        Gridded {
            controls,
            times,
            values,
            runs,
        }
    }

    /// The path values and the time (s) of a run's sample.
    fn at(&self, run: &Run) -> ([PathValue; 3], f64) {
        (values_of(&self.values, run.first), self.times[run.first])
    }
}

/// Objective residuals (√w times the selected quantities of each run's sample, w the run's summed
/// weight) and the scaled constraints of every run (none for the weighted sum), for the parameters
/// `p` of `base` (the stage evaluates through [`Iterate::at`], which keeps the motion too).
#[cfg(test)]
fn residuals_and_constraints(
    model: &PredictModel,
    base: &Controls,
    p: &[f64],
    objective: Objective,
) -> (Vec<f64>, Vec<f64>) {
    residuals_on(model, &Gridded::new(model, base, p), objective)
}

/// [`residuals_and_constraints`] of the motion `g`.
fn residuals_on(model: &PredictModel, g: &Gridded, objective: Objective) -> (Vec<f64>, Vec<f64>) {
    let quantities: Vec<[f64; QUANTITIES]> = g
        .runs
        .par_iter()
        .map(|run| {
            let (v, t) = g.at(run);
            sample_quantities(model, &sample(model, v, t))
        })
        .collect();
    let (terms, factor) = objective.terms(model);
    let mut r = Vec::with_capacity(terms.len() * g.runs.len());
    let mut c = Vec::with_capacity(CONSTRAINTS * g.runs.len());
    for (q, run) in quantities.iter().zip(&g.runs) {
        r.extend(terms.iter().map(|&t| factor * run.weight_s.sqrt() * q[t]));
        if objective.constrained() {
            c.extend_from_slice(&q[CONSTRAINED]);
        }
    }
    (r, c)
}

/// A sample's quantities: its objective terms (the joint moments, with muscles also eq 5.12's;
/// unused slots 0), its scaled constraints, and its errors of eq 3.14 times √W_e.
const QUANTITIES: usize = MAX_OBJECTIVE + CONSTRAINTS + 4;

/// Where the constraints and the weighted errors lie among a sample's quantities.
const CONSTRAINED: std::ops::Range<usize> = MAX_OBJECTIVE..MAX_OBJECTIVE + CONSTRAINTS;
const ERRORS: std::ops::Range<usize> = MAX_OBJECTIVE + CONSTRAINTS..QUANTITIES;

fn sample_quantities<T: Real>(model: &PredictModel, s: &Sample<T>) -> [T; QUANTITIES] {
    let c = sample_constraints(model, s);
    let (t, _) = objective_terms(model, s);
    let w = model.weights;
    let scales = [w.hip, w.tip, w.lift, w.slip];
    let errors: [T; 4] = std::array::from_fn(|e| s.errors[e] * scales[e].sqrt());
    std::array::from_fn(|q| match q {
        _ if q < MAX_OBJECTIVE => t[q],
        _ if CONSTRAINED.contains(&q) => c[q - MAX_OBJECTIVE],
        _ => errors[q - ERRORS.start],
    })
}

/// The Jacobians of the torque residuals and the constraints, one column per parameter
/// (`columns[i]` = (∂r/∂p_i, ∂c/∂p_i)), by the chain rule through the path values: a sample's
/// quantities depend on the parameters only through the nine path values at its time (value,
/// dv/dt, d²v/dt² of hip X, hip Y, HAT), so ∂q/∂p = ∂q/∂(values) · ∂(values)/∂p. Both factors
/// are exact: the first at each run's sample by dual numbers ([`quantity_partials`]), the second
/// through the Bézier values and the time map ([`Controls::param_rates`]). Parallel, fixed order.
fn jacobians(model: &PredictModel, base: &Controls, p: &[f64], objective: Objective) -> Vec<(Vec<f64>, Vec<f64>)> {
    jacobians_on(model, &Gridded::new(model, base, p), p, objective)
}

/// [`jacobians`] at the motion `g` of the parameters `p`.
fn jacobians_on(model: &PredictModel, g: &Gridded, p: &[f64], objective: Objective) -> Vec<(Vec<f64>, Vec<f64>)> {
    let partials: Vec<[[f64; QUANTITIES]; 9]> = g
        .runs
        .par_iter()
        .map(|run| {
            let (v, t) = g.at(run);
            quantity_partials(model, v, t)
        })
        .collect();
    let (terms, factor) = objective.terms(model);
    let times: Vec<f64> = g.runs.iter().map(|run| g.times[run.first]).collect();
    let all_rates = g.controls.param_rates(model, p, &times);
    all_rates
        .par_iter()
        .map(|rates| {
            let mut dr = Vec::with_capacity(terms.len() * times.len());
            let mut dc = Vec::with_capacity(CONSTRAINTS * times.len());
            for (k, (d, run)) in partials.iter().zip(&g.runs).enumerate() {
                let chain = chain_rule(d, rates.iter().map(|(j, rate)| (*j, rate[k])));
                let root = run.weight_s.sqrt();
                dr.extend(terms.iter().map(|&q| factor * root * chain[q]));
                if objective.constrained() {
                    dc.extend_from_slice(&chain[CONSTRAINED]);
                }
            }
            (dr, dc)
        })
        .collect()
}

/// ∂q/∂p_i = Σ_j Σ_c ∂q/∂v_jc · ∂v_jc/∂p_i for every quantity q of a sample, from its partials
/// `d` (column 3 j + c: value, dv/dt, d²v/dt² of path j) and the parameter's `rates` (per path it
/// moves: ∂(value, dv/dt, d²v/dt²)/∂p_i). Each sum runs in the order of a float iterator's `sum`,
/// from its start, over whole rows at a time.
fn chain_rule(d: &[[f64; QUANTITIES]; 9], rates: impl Iterator<Item = (usize, [f64; 3])>) -> [f64; QUANTITIES] {
    let start: f64 = std::iter::empty::<f64>().sum();
    let mut total = [start; QUANTITIES];
    for (j, rate) in rates {
        let mut path = [start; QUANTITIES];
        for (c, r) in rate.iter().enumerate() {
            for (sum, x) in path.iter_mut().zip(&d[3 * j + c]) {
                *sum += x * r;
            }
        }
        for (sum, x) in total.iter_mut().zip(&path) {
            *sum += x;
        }
    }
    total
}

/// A dual number carrying the derivatives with respect to a sample's nine path values.
type Dual9 = DualSVec64<9>;

/// The Jacobian of the `objective`'s residuals at the parameters `p` of `base`, one column per
/// parameter, by the chain rule ([`jacobians`]).
pub fn residual_jacobian(model: &PredictModel, base: &Controls, p: &[f64], objective: Objective) -> Vec<Vec<f64>> {
    jacobians(model, base, p, objective)
        .into_iter()
        .map(|(dr, _)| dr)
        .collect()
}

/// ∂(sample quantities)/∂(path values) of the sample at time `t_s` (s) with path values `v`:
/// nine columns (hip X, hip Y, HAT; each value, dv/dt, d²v/dt²). The mechanics (inverse
/// kinematics, contact, inverse dynamics, passive moments, feet) by dual numbers; with muscles,
/// eq 5.12's terms by the chain rule through the joint angles and the active moments: the forces
/// differentiated at their active set ([`crate::muscles::sharing::SharingProblem::sensitivity`])
/// with the moment arms' posture rates
/// ([`crate::muscles::MuscleModel::moment_arms_with_rates`], second-order dual numbers).
fn quantity_partials(model: &PredictModel, v: [PathValue; 3], t_s: f64) -> [[f64; QUANTITIES]; 9] {
    let seeded: [PathValue<Dual9>; 3] = std::array::from_fn(|j| {
        let seed = |c: usize, x: f64| Dual9::from_re(x).derivative(3 * j + c);
        (seed(0, v[j].0), seed(1, v[j].1), seed(2, v[j].2))
    });
    let joints = super::evaluate::chain_state(model, v).joints();
    let (problem, arm_rates) = match &model.muscles {
        Some(m) => {
            let (p, rates) = m.problem_with_arm_rates(joints);
            (Some(p), rates)
        }
        None => (None, Vec::new()),
    };
    let dual = sample_with(model, seeded, t_s, problem.as_ref());
    let q = sample_quantities(model, &dual);
    let rates = |x: &Dual9| x.eps.unwrap_generic(Const::<9>, U1);
    let columns: Vec<_> = q.iter().map(rates).collect();
    let mut out: [[f64; QUANTITIES]; 9] = std::array::from_fn(|c| std::array::from_fn(|k| columns[k][c]));
    if let (Some(m), Some(p), Some(state)) = (&model.muscles, &problem, &dual.muscles) {
        let dual_joints = dual.state.joints();
        let angle_rates = [dual_joints.ankle, dual_joints.knee, dual_joints.hip].map(|a| rates(&a));
        let moment_rates = dual.active_nm.map(|a| rates(&a));
        let q = dual.active_nm.map(|a| a.re);
        let Some(sensitivity) = p.sensitivity(&state.forces_n, &q, m.rho) else {
            return out;
        };
        let root = m.w_m.sqrt();
        for (c, column) in out.iter_mut().enumerate() {
            let d_angles = angle_rates.map(|r| r[c]);
            let d_arms: Vec<[f64; 3]> = (arm_rates.iter())
                .map(|r| r.map(|row| row.iter().zip(&d_angles).map(|(a, b)| a * b).sum()))
                .collect();
            let (df, d_mismatch) = sensitivity.change(&d_arms, &moment_rates.map(|r| r[c]));
            for k in 0..3 {
                column[3 + k] = root * d_mismatch[k];
            }
            for (i, d) in df.iter().enumerate() {
                column[6 + i] = root * m.rho * d / p.pcsa_cm2[i];
            }
        }
    }
    out
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The problem linearised at an iterate, for its step QPs: the Jacobians' columns (∂r/∂p_i,
/// ∂c/∂p_i) and JᵀJ of the residuals.
struct Linearisation {
    columns: Vec<(Vec<f64>, Vec<f64>)>,
    gram: DMatrix<f64>,
}

/// A step QP of a [`Linearisation`]: the damped Hessian, the gradient and the constraints c.
type StepQp<'a> = (&'a DMatrix<f64>, &'a [f64], &'a [f64]);

impl Linearisation {
    fn new(columns: Vec<(Vec<f64>, Vec<f64>)>) -> Linearisation {
        let rows = columns.first().map_or(0, |c| c.0.len());
        let j = DMatrix::from_iterator(rows, columns.len(), columns.iter().flat_map(|c| c.0.iter().copied()));
        let mut gram = DMatrix::zeros(columns.len(), columns.len());
        crate::qp::gemm_in_halves(&mut gram, &j.transpose(), &j, 0.0);
        Linearisation { columns, gram }
    }

    /// JᵀJ with damping λ on its diagonal (relative to each column's own curvature, floored so
    /// that a flat column stays bounded).
    fn damped(&self, lambda: f64) -> DMatrix<f64> {
        let mut hessian = self.gram.clone();
        let scale = hessian.diagonal().max().max(1.0);
        for i in 0..hessian.nrows() {
            hessian[(i, i)] += lambda * hessian[(i, i)].max(1e-9 * scale);
        }
        hessian
    }

    /// Jᵀ r: the gradient of ½‖r‖².
    fn gradient(&self, r: &[f64]) -> Vec<f64> {
        self.columns.iter().map(|(jr, _)| dot(jr, r)).collect()
    }

    /// min ½ δᵀ H δ + gᵀ δ subject to c + G δ ≤ 0 (the rows of c within [`ACTIVE_BAND`] of
    /// active) for `(H, g, c)`, by [`DenseQp`]: the step and its largest multiplier; `None` unless
    /// it is solved.
    fn step(&self, (hessian, gradient, c): StepQp) -> Option<Step> {
        let rows: Vec<usize> = (0..c.len()).filter(|&k| c[k] > -ACTIVE_BAND).collect();
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|&k| -c[k]));
        let a = DMatrix::from_fn(rows.len(), self.columns.len(), |r, j| self.columns[j].1[rows[r]]);
        solve_step(hessian, gradient, &a, &b)
    }

    /// [`Linearisation::step`] of `qp` and, when a thread of the pool is idle, of the QP at
    /// damping λ with the gradient and constraints of `ahead` (λ, g, c) alongside: the QP a
    /// rejected trial asks for next (same linearisation, more damping), ready when it is. An
    /// idle thread takes that QP as rayon's second task; when none does (one thread, or every
    /// thread busy with other cases), it is not solved, so no work is spent on it.
    fn step_alongside(&self, qp: StepQp, ahead: Option<(f64, &[f64], &[f64])>) -> (Option<Step>, Option<Ahead>) {
        let Some((lambda, gradient, c)) = ahead else {
            return (self.step(qp), None);
        };
        rayon::join_context(
            |_| self.step(qp),
            |context| {
                let hessian = context.migrated().then(|| self.damped(lambda))?;
                Some((lambda, self.step((&hessian, gradient, c))))
            },
        )
    }
}

/// A step and its largest multiplier.
type Step = (Vec<f64>, f64);

/// A step solved ahead, with the damping it was solved at.
type Ahead = (f64, Option<Step>);

/// min ½ δᵀ H δ + gᵀ δ subject to G δ ≤ b by [`DenseQp`]: the step and its largest multiplier;
/// `None` unless it is solved.
fn solve_step(hessian: &DMatrix<f64>, gradient: &[f64], a: &DMatrix<f64>, b: &DVector<f64>) -> Option<Step> {
    let gradient = DVector::from_column_slice(gradient);
    let qp = DenseQp {
        hessian,
        gradient: &gradient,
        a,
        b,
    };
    let solution = qp.solve(QP_TOLERANCE);
    (solution.stop == QpStop::Solved).then(|| (solution.x.as_slice().to_vec(), solution.z.max().max(0.0)))
}

/// Accepted steps in a row that must each gain less than the tolerance before the stage stops (one
/// small gain is often a step cut short by a large λ, not convergence).
const SETTLE_STEPS: usize = 3;

/// The merit's ρ is kept at least this multiple of the QP's largest multiplier (exactness needs
/// ρ > multipliers; the margin keeps it there as they change between steps).
const MERIT_MARGIN: f64 = 2.0;

/// What the constrained stage did.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedReport {
    /// Whole-motion evaluations of trial steps (the Jacobians, by the chain rule, not counted).
    pub evaluations: usize,
    /// Why it stopped, and what it knows of the point it returns.
    pub outcome: StageOutcome,
}

/// The iterate the stage keeps: its parameters, its motion on the grid (for the Jacobians at it),
/// objective residuals and constraints.
#[derive(Clone)]
struct Iterate {
    p: Vec<f64>,
    g: Gridded,
    r: Vec<f64>,
    c: Vec<f64>,
}

impl Iterate {
    /// The parameters `p` of `base` evaluated for the `objective`.
    fn at(model: &PredictModel, base: &Controls, p: Vec<f64>, objective: Objective) -> Iterate {
        let g = Gridded::new(model, base, &p);
        let (r, c) = residuals_on(model, &g, objective);
        Iterate { p, g, r, c }
    }

    /// The Jacobians at this iterate, linearised.
    fn linearised(&self, model: &PredictModel, objective: Objective) -> Linearisation {
        Linearisation::new(jacobians_on(model, &self.g, &self.p, objective))
    }
}

fn cost_of(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>()
}

fn worst(c: &[f64]) -> f64 {
    c.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
}

/// Whether the constraints `c` hold to [`VIOLATION_TOLERANCE`].
fn feasible(c: &[f64]) -> bool {
    worst(c) <= VIOLATION_TOLERANCE
}

/// ℓ1 merit ½‖r‖² + ρ Σ max(0, c): exact for ρ above the multipliers, so its minima are feasible,
/// while the iterates may cross infeasible motions (as the thesis' weighted errors let fmincon do).
fn merit(r: &[f64], c: &[f64], rho: f64) -> f64 {
    0.5 * cost_of(r) + rho * c.iter().map(|v| v.max(0.0)).sum::<f64>()
}

/// Whether a trial with constraints `trial` breaks the `objective`'s rule that steps add no
/// violation beyond [`VIOLATION_TOLERANCE`] to the current constraints `now`.
fn adds_violation(objective: Objective, now: &[f64], trial: &[f64]) -> bool {
    objective.stays_feasible() && worst(trial) > worst(now).max(VIOLATION_TOLERANCE)
}

/// How the stage's loop ended, before the KKT check of the returned point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    SmallGains,
    Stalled,
    Evaluations,
    Goal,
}

/// What a stage is for, when that is less than its optimum: it stops at the first feasible
/// iterate whose residuals are all at most `residual_below` (a cheap sign that it may hold) and
/// for whose motion `holds` is true.
pub struct Goal<'a> {
    pub residual_below: f64,
    pub holds: &'a (dyn Fn(&Controls) -> bool + Sync),
}

impl Goal<'_> {
    fn reached(&self, model: &PredictModel, base: &Controls, it: &Iterate) -> bool {
        feasible(&it.c)
            && it.r.iter().all(|v| v.abs() <= self.residual_below)
            && (self.holds)(&base.with_params(&it.p, model))
    }
}

/// Minimise cost_torque from `start` (whose constraints in `model` should hold) subject to the
/// constraints, until [`SETTLE_STEPS`] accepted steps in a row gain less than `tolerance`
/// (relative), λ exceeds its bound, or `max_evaluations` trials are spent. Returns the cheapest
/// iterate whose constraints hold to [`VIOLATION_TOLERANCE`] (labelled
/// [`Returned::BestFeasible`] when it is not the last), with its KKT residual; or, with a `goal`,
/// the first iterate that reaches it. `model` is the tightened model.
pub fn minimise(
    model: &PredictModel,
    start: &Controls,
    (tolerance, max_evaluations): (f64, usize),
    objective: Objective,
    goal: Option<&Goal>,
) -> (Controls, ConstrainedReport) {
    let mut now = Iterate::at(model, start, start.params(model), objective);
    let start_point = now.clone();
    let mut lambda = LAMBDA_START;
    let (mut evaluations, mut iterations, mut jacobian_count, mut qps) = (1, 0, 1, 0);
    let mut linear = now.linearised(model, objective);
    let mut small_gains = 0;
    let mut rho = 0.0f64;
    let mut best: Option<Iterate> = None;
    // the step a rejection asks for next, solved alongside the last one
    let mut ahead: Option<Ahead> = None;
    let mut stop = Stop::Evaluations;
    while evaluations < max_evaluations {
        iterations += 1;
        let hessian = linear.damped(lambda);
        let gradient = linear.gradient(&now.r);
        // a rejection's next QP, (λ, g, c): solved alongside whenever a QP runs without one ready
        let next = (lambda * LAMBDA_GROWTH, gradient.as_slice(), now.c.as_slice());
        let solved = match ahead.take() {
            Some((damping, step)) if damping == lambda => step,
            _ => {
                let (step, later) = linear.step_alongside((&hessian, &gradient, &now.c), Some(next));
                ahead = later;
                step
            }
        };
        qps += 1;
        if let Some((_, dual)) = &solved {
            rho = rho.max(MERIT_MARGIN * dual);
        }
        let current = merit(&now.r, &now.c, rho);
        let mut trial = solved.map(|(d, _)| Iterate::at(model, start, add(&now.p, &d), objective));
        evaluations += 1;
        // second-order correction: a step that does not lower the merit because of the constraints'
        // curvature is projected back with the same linearisation (one more QP and evaluation)
        if let Some(t) = &trial {
            if (merit(&t.r, &t.c, rho) >= current || adds_violation(objective, &now.c, &t.c))
                && worst(&t.c) > VIOLATION_TOLERANCE
            {
                let zero = vec![0.0; now.p.len()];
                let (step, later) = linear.step_alongside((&hessian, &zero, &t.c), ahead.is_none().then_some(next));
                ahead = ahead.or(later);
                let corrected = step.map(|(d, _)| add(&t.p, &d));
                trial = corrected.map(|q| Iterate::at(model, start, q, objective));
                qps += 1;
                evaluations += 1;
            }
        }
        let accepted = match trial {
            Some(t) if merit(&t.r, &t.c, rho) < current && !adds_violation(objective, &now.c, &t.c) => {
                let gain = (current - merit(&t.r, &t.c, rho)) / current;
                if feasible(&now.c) && best.as_ref().is_none_or(|b| cost_of(&now.r) < cost_of(&b.r)) {
                    best = Some(now);
                }
                now = t;
                Some(gain)
            }
            _ => None,
        };
        match accepted {
            Some(gain) => {
                lambda = (lambda / 3.0).max(LAMBDA_MIN);
                ahead = None;
                small_gains = if gain < tolerance { small_gains + 1 } else { 0 };
                linear = now.linearised(model, objective);
                jacobian_count += 1;
                if small_gains >= SETTLE_STEPS {
                    stop = Stop::SmallGains;
                    break;
                }
                if goal.is_some_and(|g| g.reached(model, start, &now)) {
                    stop = Stop::Goal;
                    break;
                }
            }
            None => {
                lambda *= LAMBDA_GROWTH;
                if lambda > LAMBDA_MAX {
                    stop = Stop::Stalled;
                    break;
                }
            }
        }
    }
    // the last iterate when it reached the goal or unless an earlier feasible one is cheaper; the
    // start when none is feasible
    let cheaper = |a: &Iterate, b: &Option<Iterate>| b.as_ref().is_none_or(|b| cost_of(&a.r) <= cost_of(&b.r));
    let (kept, returned) = if stop == Stop::Goal || (feasible(&now.c) && cheaper(&now, &best)) {
        (now, Returned::Last)
    } else {
        let (b, returned) = best.map_or((start_point, Returned::Start), |b| (b, Returned::BestFeasible));
        linear = b.linearised(model, objective);
        jacobian_count += 1;
        (b, returned)
    };
    let kkt = kkt_at(&kept, &linear);
    let violation = worst(&kept.c).max(0.0);
    let termination = match stop {
        Stop::Goal => Termination::GoalReached,
        _ if kkt <= KKT_TOLERANCE && violation <= VIOLATION_TOLERANCE => Termination::Converged,
        Stop::SmallGains => Termination::Settled,
        Stop::Stalled => Termination::Stalled,
        Stop::Evaluations => Termination::Evaluations,
    };
    let outcome = StageOutcome {
        termination,
        returned,
        kkt_residual: kkt,
        max_violation: violation,
        iterations,
        jacobians: jacobian_count,
        qps,
    };
    (
        start.with_params(&kept.p, model),
        ConstrainedReport { evaluations, outcome },
    )
}

/// The KKT residual ([`StageOutcome::kkt_residual`]) of `it`, linearised in `linear`: the
/// objective ½‖r‖² and the constraints within [`ACTIVE_TOLERANCE`] of active; NaN when the
/// multipliers cannot be found.
fn kkt_at(it: &Iterate, linear: &Linearisation) -> f64 {
    let (gradient, columns) = (linear.gradient(&it.r), &linear.columns);
    let active: Vec<Vec<f64>> = (0..it.c.len())
        .filter(|&k| it.c[k] > -ACTIVE_TOLERANCE)
        .map(|k| columns.iter().map(|col| col.1[k]).collect())
        .collect();
    kkt_residual(&gradient, 0.5 * cost_of(&it.r), &active).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Window;
    use crate::predict::controls::initial_controls;

    /// min ½|δ|² − (1, 1)·δ subject to c + δ1 + δ2 ≤ 0, by hand (KKT): unconstrained optimum (1, 1);
    /// with c = −0.02 the constraint binds, δ = (0.01, 0.01) with multiplier z = 1 − δ_i = 0.99;
    /// with c = −1 it lies outside the active
    /// band and is left out, so the step (1, 1) crosses it (the trial's violation check is what
    /// catches such a step).
    #[test]
    fn qp_step_by_hand() {
        let linear = Linearisation::new(vec![(vec![1.0, 0.0], vec![1.0]), (vec![0.0, 1.0], vec![1.0])]);
        let hessian = linear.damped(0.0);
        assert_eq!(hessian, DMatrix::identity(2, 2));
        let gradient = [-1.0, -1.0];
        let (binding, dual) = linear.step((&hessian, &gradient, &[-0.02])).unwrap();
        assert!(binding.iter().all(|d| (d - 0.01).abs() < 1e-6), "{binding:?}");
        assert!((dual - 0.99).abs() < 1e-6, "{dual}"); // stationarity: δ_i − 1 + z = 0
        let (free, _) = linear.step((&hessian, &gradient, &[-1.0])).unwrap();
        assert!(free.iter().all(|d| (d - 1.0).abs() < 1e-6), "{free:?}");
    }

    /// The 46 cm case's model with the buttocks of Table 4.1's Mooney-Rivlin (μ1 213 N, μ2 33.3 N).
    fn case_model() -> PredictModel {
        let spring = crate::contact::Spring::MooneyRivlin {
            mu1_n: 213.0,
            mu2_n: 33.3,
        };
        PredictModel::thesis(0.46, spring, 371.0, 1.089, 1.3e3).unwrap()
    }

    /// The chain-rule Jacobians against central differences of the whole evaluation (every sample
    /// through the model again) on a degree-5 motion with seat contact, rise and standing.
    #[test]
    fn chain_rule_jacobians_match_whole_differences() {
        let m = case_model();
        chain_rule_matches(&m, Objective::Cost);
        chain_rule_matches(&m, Objective::WeightedSum);
        chain_rule_matches(&m, Objective::Errors);
        // with muscles the objective adds eq 5.12's mismatch and stress terms, through the same
        // nine path values; the second stage's objective is the mismatch alone
        let with_muscles = m.with_muscles().unwrap();
        assert_eq!(super::super::evaluate::objective_len(&with_muscles), MAX_OBJECTIVE);
        chain_rule_matches(&with_muscles, Objective::Cost);
        chain_rule_matches(&with_muscles, Objective::Mismatch);
    }

    /// The weighted sum's residuals square-sum to eq 3.16's cost as [`evaluate`] integrates it (its
    /// three terms summed separately there), on a motion with errors; they hold no constraints.
    #[test]
    fn weighted_sum_residuals_are_eq_3_16() {
        let m = PredictModel::thesis(
            0.46,
            crate::contact::Spring::Linear { k_n_per_m: 3.0e4 },
            371.0,
            1.0,
            1.0e3,
        )
        .unwrap();
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let c = initial_controls(&m, w);
        let mut p = c.params(&m);
        *p.last_mut().unwrap() = 0.25; // standing far ahead of the ankle: the feet tip and slip
        let e = super::super::evaluate(&m, &c.with_params(&p, &m).paths);
        assert!(e.cost_error > 1.0, "{}", e.cost_error);
        let (r, constraints) = residuals_and_constraints(&m, &c, &p, Objective::WeightedSum);
        let sum: f64 = r.iter().map(|v| v * v).sum();
        assert!((sum - e.cost).abs() < 1e-9 * e.cost, "{sum} vs {}", e.cost);
        assert!(constraints.is_empty());
    }

    /// Path values drawn uniformly at random (a fixed stream): the hip from 5 cm behind to 25 cm in
    /// front of the ankle and 45-85 cm above it (seated on the chair to standing, some beyond
    /// reach), the HAT from −0.2 to 0.8 rad; rates ±0.6 unit/s, accelerations ±3 unit/s².
    fn random_values(draws: usize) -> Vec<[PathValue; 3]> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = |lo: f64, hi: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..draws)
            .map(|_| {
                let mut value = |lo: f64, hi: f64| (uniform(lo, hi), uniform(-0.6, 0.6), uniform(-3.0, 3.0));
                [value(-0.05, 0.25), value(0.45, 0.85), value(-0.2, 0.8)]
            })
            .collect()
    }

    /// Every exact partial of a sample's quantities (moments, constraints, weighted errors; with
    /// muscles also eq 5.12's mismatch and stresses) against fourth-order central differences
    /// (step 1e-4, truncation ~h⁴, rounding ~1e-12 here) at 40 random path values, to 1e-6
    /// relative (floor 1: the quantities are N m, N and m scaled to order one). Draws whose stencil crosses a kink (contact onset, the
    /// elastogap's branches, a foot error's zero) are told apart by the second-order difference
    /// disagreeing with the fourth-order one, and skipped; most draws must count.
    #[test]
    fn sample_partials_match_fourth_order_differences() {
        let m = case_model();
        assert!(partials_counted(&m) >= 30);
        // with muscles the quantities add eq 5.12's mismatch and stresses: the moment arms and
        // their posture rates, the forces at their active set (whose changes are kinks too)
        assert!(partials_counted(&m.with_muscles().unwrap()) >= 30);
    }

    /// How many of 40 random path values away from kinks have every partial of their sample
    /// within 1e-6 relative of the fourth-order differences (it panics at the first that is not).
    fn partials_counted(m: &PredictModel) -> usize {
        let h = 1e-4;
        let mut counted = 0;
        for v in random_values(40) {
            let exact = quantity_partials(m, v, 1.0);
            let at = |column: usize, d: f64| {
                let mut v = v;
                let value = &mut v[column / 3];
                *[&mut value.0, &mut value.1, &mut value.2][column % 3] += d;
                sample_quantities(m, &sample(m, v, 1.0))
            };
            let mut smooth = true;
            let mut checks = Vec::new();
            for (column, got) in exact.iter().enumerate() {
                let [a, b, c, d] = [-2.0, -1.0, 1.0, 2.0].map(|k| at(column, k * h));
                for q in 0..QUANTITIES {
                    let fourth = (a[q] - 8.0 * b[q] + 8.0 * c[q] - d[q]) / (12.0 * h);
                    let second = (c[q] - b[q]) / (2.0 * h);
                    let size = fourth.abs().max(1.0);
                    smooth &= (fourth - second).abs() < 1e-3 * size;
                    checks.push((column, q, got[q], fourth, size));
                }
            }
            if !smooth {
                continue;
            }
            counted += 1;
            for (column, q, got, want, size) in checks {
                assert!(
                    (got - want).abs() <= 1e-6 * size,
                    "{v:?} column {column} quantity {q}: {got} vs {want}"
                );
            }
        }
        counted
    }

    /// The stage gives the same bits in a pool of one thread (no QP solved ahead) as in a pool of
    /// two (the idle thread solving each rejection's next QP alongside), over 60 trials from the elevated initial
    /// motion of the 46 cm case, rejected trials among them.
    #[test]
    fn solving_ahead_leaves_the_result_unchanged() {
        let m = case_model();
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let start = initial_controls(&m, w).elevate();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| minimise(&m, &start, (1e-4, 60), Objective::Cost, None))
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two);
        let outcome = one.1.outcome;
        assert!(outcome.iterations + 1 > outcome.jacobians, "{outcome:?}"); // some trial rejected
    }

    fn chain_rule_matches(m: &PredictModel, objective: Objective) {
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let mut c = initial_controls(m, w).elevate().elevate();
        for (i, q) in c.paths.iter_mut().enumerate() {
            q.interior_values = vec![q.sit + 0.02 * (i as f64 + 1.0), q.stand - 0.01 * i as f64];
            q.time_logits[1] += 0.3;
        }
        let mut p = c.params(m);
        *p.last_mut().unwrap() = 0.04; // standing hip AP off the ankle: it moves the hip height too
        let h = 1e-6;
        let chain = jacobians(m, &c, &p, objective);
        for (i, (dr, dc)) in chain.iter().enumerate() {
            let at = |d: f64| {
                let mut q = p.clone();
                q[i] += d;
                residuals_and_constraints(m, &c, &q, objective)
            };
            let ((ra, ca), (rb, cb)) = (at(h), at(-h));
            for (got, a, b) in [(dr, &ra, &rb), (dc, &ca, &cb)] {
                let want: Vec<f64> = a.iter().zip(b.iter()).map(|(x, y)| (x - y) / (2.0 * h)).collect();
                let size = want.iter().fold(1e-3f64, |acc, v| acc.max(v.abs()));
                for (row, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!((g - w).abs() < 1e-4 * size, "param {i} row {row}: {g} vs {w}");
                }
            }
        }
    }
}
