//! The optimisation routine (section 3.2.3, Figure 3.4): a feasibility stage that drives cost_error
//! to zero, then minimisation of the full cost, degree elevation of every path (the motion is
//! unchanged), warm start, repeat until the cost settles. As in argmin, the problem ([`StsProblem`]:
//! cost and gradient over the control-point parameters) is separate from the solver (L-BFGS).
//!
//! Gradients are central finite differences with a fixed step, evaluated in parallel in a fixed
//! order (deterministic). The free parameters are, per path, the interval logits of the motion
//! component's time coordinates and its interior values, plus the sitting hip height and the
//! standing hip AP position (section 3.2.1).
//!
//! Status: the routine runs, but it is not yet validated end to end. From the best trial initial
//! paths so far the feasibility stage stalls at cost_error 0.156: it squeezes the first interval of
//! the motion component so the hip leaves the seat within 0.04 s (feet normal force twice body
//! weight at t = 0.51 s), where the interval logits saturate and the gradient vanishes. Bounded or
//! better-scaled time parameters and normative initial postures are the next step.

use super::{evaluate, Evaluation, PredictModel};
use crate::motion::Path;
use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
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
        let (low, touch) = model.sitting_hip_range_m(out.paths[2].sit);
        out.paths[1].sit = touch - (touch - low) * sigmoid(p[k]);
        out.paths[0].stand = p[k + 1];
        out
    }

    /// Every path one degree higher (eq 3.13); the motion is unchanged.
    pub fn elevate(&self) -> Controls {
        Controls {
            paths: self.paths.clone().map(|q| q.elevate()),
        }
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

/// The prediction problem at one degree: the model, the controls whose layout the parameters
/// follow, the stage, and the finite-difference step.
pub struct StsProblem<'a> {
    pub model: &'a PredictModel,
    pub base: Controls,
    pub stage: Stage,
    pub step: f64,
}

impl StsProblem<'_> {
    fn value(&self, p: &[f64]) -> f64 {
        let e = evaluate(self.model, &self.base.with_params(p, self.model).paths);
        match self.stage {
            Stage::Feasibility => e.cost_error,
            Stage::Full => e.cost,
        }
    }
}

impl CostFunction for StsProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.value(p))
    }
}

impl Gradient for StsProblem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Vec<f64>) -> Result<Vec<f64>, argmin::core::Error> {
        Ok((0..p.len())
            .into_par_iter()
            .map(|i| {
                let (mut a, mut b) = (p.clone(), p.clone());
                a[i] += self.step;
                b[i] -= self.step;
                (self.value(&a) - self.value(&b)) / (2.0 * self.step)
            })
            .collect())
    }
}

/// Settings of the routine.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoutineSettings {
    /// Central-difference step on the parameters (logits and m / rad).
    pub fd_step: f64,
    /// L-BFGS iteration cap per stage.
    pub max_iterations: u64,
    /// Highest motion-component degree (the initial cubic is 3).
    pub max_degree: usize,
    /// The loop stops when successive degrees' costs differ by less than this fraction.
    pub relative_cost_tolerance: f64,
    /// L-BFGS memory.
    pub memory: usize,
    /// Restarts of a stage with a fresh L-BFGS memory while its cost still falls.
    pub restarts: usize,
}

/// One stage run.
#[derive(Debug, Clone, PartialEq)]
pub struct StageReport {
    pub degree: usize,
    pub stage: Stage,
    pub iterations: u64,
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

fn run_once(model: &PredictModel, controls: &Controls, stage: Stage, s: &RoutineSettings) -> (Controls, StageReport) {
    let problem = StsProblem {
        model,
        base: controls.clone(),
        stage,
        step: s.fd_step,
    };
    let p0 = controls.params(model);
    let solver = MoreThuenteLineSearch::new()
        .with_c(1e-4, 0.9)
        .and_then(|ls| LBFGS::new(ls, s.memory).with_tolerance_cost(1e-12));
    let degree = controls.paths[0].degree();
    let (params, iterations, termination) = match solver {
        Ok(solver) => {
            let target = if stage == Stage::Feasibility {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            match Executor::new(problem, solver)
                .configure(|st| st.param(p0.clone()).max_iters(s.max_iterations).target_cost(target))
                .run()
            {
                Ok(res) => {
                    let st = res.state();
                    (
                        st.get_best_param().cloned().unwrap_or(p0),
                        st.get_iter(),
                        st.get_termination_reason()
                            .map_or_else(|| "not terminated".into(), |r| r.text().to_string()),
                    )
                }
                Err(e) => (p0, 0, format!("solver error: {e}")),
            }
        }
        Err(e) => (p0, 0, format!("solver settings: {e}")),
    };
    let out = controls.with_params(&params, model);
    let e = evaluate(model, &out.paths);
    (
        out,
        StageReport {
            degree,
            stage,
            iterations,
            termination,
            cost_torque: e.cost_torque,
            cost_error: e.cost_error,
        },
    )
}

/// One stage: L-BFGS, restarted with a fresh memory from where it stopped while that still lowers
/// the stage's cost (up to `s.restarts` times; a failed line search often only means a stale
/// curvature pair at a kink of the error terms).
fn run_stage(model: &PredictModel, controls: &Controls, stage: Stage, s: &RoutineSettings) -> (Controls, StageReport) {
    let value = |r: &StageReport| match stage {
        Stage::Feasibility => r.cost_error,
        Stage::Full => r.cost_torque + r.cost_error,
    };
    let (mut out, mut rep) = run_once(model, controls, stage, s);
    for _ in 0..s.restarts {
        if stage == Stage::Feasibility && rep.cost_error == 0.0 {
            break;
        }
        let (next, next_rep) = run_once(model, &out, stage, s);
        if value(&next_rep) >= value(&rep) {
            break;
        }
        let iterations = rep.iterations + next_rep.iterations;
        out = next;
        rep = StageReport { iterations, ..next_rep };
    }
    (out, rep)
}

/// Predict: feasibility stage, then the degree-elevation loop on the full cost (Figure 3.4). A degree
/// whose optimum has non-zero cost_error is made feasible again before it counts; the motion
/// returned has zero cost_error whenever `feasible` is true.
pub fn predict(model: &PredictModel, initial: &Controls, s: &RoutineSettings) -> Prediction {
    let mut history = Vec::new();
    let (mut controls, rep) = run_stage(model, initial, Stage::Feasibility, s);
    let mut best: Option<(Controls, f64)> = (rep.cost_error == 0.0).then(|| (controls.clone(), rep.cost_torque));
    history.push(rep);
    while best.is_some() {
        let (full, rep) = run_stage(model, &controls, Stage::Full, s);
        let mut candidate = full;
        let mut err = rep.cost_error;
        history.push(rep);
        if err > 0.0 {
            let (fixed, rep) = run_stage(model, &candidate, Stage::Feasibility, s);
            err = rep.cost_error;
            history.push(rep);
            candidate = fixed;
        }
        if err > 0.0 {
            break; // keep the last feasible degree
        }
        let cost = history.last().map_or(f64::INFINITY, |r| r.cost_torque + r.cost_error);
        let previous = best.as_ref().map_or(f64::INFINITY, |b| b.1);
        if cost <= previous {
            best = Some((candidate.clone(), cost));
        }
        let settled = (previous - cost).abs() <= s.relative_cost_tolerance * cost.abs();
        if settled || candidate.paths[0].degree() >= s.max_degree {
            break;
        }
        controls = candidate.elevate();
    }
    let feasible = best.is_some();
    let controls = best.map_or(controls, |b| b.0);
    Prediction {
        evaluation: evaluate(model, &controls.paths),
        controls,
        history,
        feasible,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Window;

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
}
