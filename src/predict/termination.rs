//! Why a stage of the routine stopped, and what it knows about the point it returns: its
//! first-order optimality (the KKT residual), its largest constraint violation and its counts.

use serde::{Deserialize, Serialize};

/// A stage is converged when its KKT residual is at most this (relative, see
/// [`StageOutcome::kkt_residual`]).
pub const KKT_TOLERANCE: f64 = 1e-3;

/// Why a stage stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// First-order optimal: the KKT residual at the returned point is at most [`KKT_TOLERANCE`].
    Converged,
    /// The least-squares residuals are exactly zero (cost_error 0: the feasibility stage's optimum).
    ResidualsZero,
    /// Successive steps gained less than the tolerance, but the KKT residual is above its
    /// tolerance: the stage settled without first-order optimality.
    Settled,
    /// No step improved: the damping reached its bound (the trust region shrank to nothing).
    Stalled,
    /// The evaluation budget ran out.
    Evaluations,
    /// The stage's goal holds at its last iterate, before its optimum (the muscles stage: eq 5.9
    /// has a solution at every sample of a feasible motion).
    GoalReached,
    /// The solver could not go on (a QP without a solution, a point that cannot be evaluated).
    Failed,
}

impl Termination {
    /// The name as the outputs write it.
    ///
    /// ```
    /// use sts_lab::predict::termination::Termination;
    /// assert_eq!(Termination::ResidualsZero.name(), "residuals_zero");
    /// ```
    pub fn name(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::ResidualsZero => "residuals_zero",
            Termination::Settled => "settled",
            Termination::Stalled => "stalled",
            Termination::Evaluations => "evaluations",
            Termination::GoalReached => "goal_reached",
            Termination::Failed => "failed",
        }
    }

    /// Whether the stage's point is first-order optimal.
    pub fn converged(self) -> bool {
        matches!(self, Termination::Converged | Termination::ResidualsZero)
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which iterate a stage returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Returned {
    /// Its last iterate.
    Last,
    /// The cheapest iterate whose constraints held, which is not the last one.
    BestFeasible,
    /// Its start: no iterate held the constraints.
    Start,
}

/// What a stage reports of its run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StageOutcome {
    pub termination: Termination,
    pub returned: Returned,
    /// First-order optimality at the returned point: ‖∇f + Gᵀz‖∞ / max(1, f), with f the stage's
    /// objective (½ Σ r²), G the gradients of the constraints active there (within
    /// [`ACTIVE_TOLERANCE`]) and z ≥ 0 the multipliers that minimise the norm; the projected
    /// gradient of an unconstrained stage.
    pub kkt_residual: f64,
    /// Largest scaled constraint violation at the returned point (0 when every constraint holds).
    pub max_violation: f64,
    /// Iterations (trial steps), Jacobians and QPs.
    pub iterations: usize,
    pub jacobians: usize,
    pub qps: usize,
}

/// A constraint within this (scaled) of zero counts as active in the KKT residual.
pub const ACTIVE_TOLERANCE: f64 = 1e-4;

/// The KKT residual of [`StageOutcome::kkt_residual`] from the objective's gradient `gradient`, its
/// value `f`, and the active constraints' gradients `active` (one row per constraint, one entry per
/// parameter); `None` when the multipliers' least-squares problem cannot be solved.
///
/// ```
/// use sts_lab::predict::termination::kkt_residual;
/// // ∇f = (1, −1) against one active constraint with ∇c = (−1, 0): z = 1 cancels the first
/// // component, the second remains
/// let r = kkt_residual(&[1.0, -1.0], 0.5, &[vec![-1.0, 0.0]]).unwrap();
/// assert!((r - 1.0).abs() < 1e-6);
/// // a gradient pointing into the constraint is not cancelled by z ≥ 0
/// let r = kkt_residual(&[-1.0, 0.0], 0.5, &[vec![-1.0, 0.0]]).unwrap();
/// assert!((r - 1.0).abs() < 1e-6);
/// ```
pub fn kkt_residual(gradient: &[f64], f: f64, active: &[Vec<f64>]) -> Option<f64> {
    let z = if active.is_empty() {
        Vec::new()
    } else {
        nonnegative_multipliers(gradient, active)?
    };
    let lagrangian = gradient
        .iter()
        .enumerate()
        .map(|(i, g)| g + active.iter().zip(&z).map(|(row, z)| row[i] * z).sum::<f64>());
    let norm = lagrangian.fold(0.0f64, |m, v| m.max(v.abs()));
    Some(norm / f.max(1.0))
}

/// argmin over z ≥ 0 of ‖g + Gᵀz‖² (a QP in z by clarabel: ½ zᵀ G Gᵀ z + (G g)ᵀ z, −z ≤ 0).
fn nonnegative_multipliers(g: &[f64], rows: &[Vec<f64>]) -> Option<Vec<f64>> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
    let m = rows.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let p: Vec<Vec<f64>> = rows.iter().map(|a| rows.iter().map(|b| dot(a, b)).collect()).collect();
    let q: Vec<f64> = rows.iter().map(|a| dot(a, g)).collect();
    let minus_identity: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| if i == j { -1.0 } else { 0.0 }).collect())
        .collect();
    let settings = DefaultSettingsBuilder::default().verbose(false).build().ok()?;
    let mut solver = DefaultSolver::new(
        &CscMatrix::from(&p),
        &q,
        &CscMatrix::from(&minus_identity),
        &vec![0.0; m],
        &[NonnegativeConeT(m)],
        settings,
    )
    .ok()?;
    solver.solve();
    matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    )
    .then(|| solver.solution.x.iter().map(|z| z.max(0.0)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: f = ½ (x − 2)² subject to x − 1 ≤ 0. At x = 1 (the optimum) ∇f = −1 and ∇c
    /// = 1, so z = 1 makes ∇f + z ∇c = 0; at x = 0.5 (feasible, not optimal, the constraint
    /// inactive) the projected gradient is |∇f| = 1.5 over f = 1.125.
    #[test]
    fn kkt_residual_by_hand() {
        assert!(kkt_residual(&[-1.0], 0.5, &[vec![1.0]]).unwrap() < 1e-6);
        let r = kkt_residual(&[-1.5], 1.125, &[]).unwrap();
        assert!((r - 1.5 / 1.125).abs() < 1e-12);
        assert!(Termination::ResidualsZero.converged() && !Termination::Settled.converged());
    }
}
