//! Force sharing (section 5.2.1): the muscle forces behind joint moments Q at one instant.
//!
//! - eq 5.9: min Σ (F_i / PCSA_i)² subject to Jᵀ F = Q and F_min ≤ F ≤ F_max, solved by clarabel
//!   (interior point, its status checked: an infeasible Q is reported, not hidden);
//! - eq 5.12, relaxed: min ‖Jᵀ F − Q‖² + ρ² Σ (F_i / PCSA_i)² subject to the bounds only, a
//!   strictly convex box-constrained QP of ten variables solved by the primal active-set method
//!   below (Nocedal & Wright, Numerical Optimization, 2nd ed., algorithm 16.3 specialised to bounds).
//!   Hand-written because it runs at every time sample of every candidate motion (a few µs here,
//!   against ~0.1 ms for a general-purpose solver's set-up and interior-point iterations).
//!
//! J is the moment-arm matrix (muscle × joint, m) of [`super::MuscleModel::moment_arms_m`]; forces in
//! N, PCSA in cm² (stresses in N/cm², the unit of eq 5.10's specific tension), moments in N m.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

/// The muscles' side of force sharing: moment arms (m, muscle × joint), PCSA (cm²) and the
/// force bounds (N).
#[derive(Debug, Clone, PartialEq)]
pub struct SharingProblem {
    pub moment_arms_m: Vec<[f64; 3]>,
    pub pcsa_cm2: Vec<f64>,
    pub f_min_n: Vec<f64>,
    pub f_max_n: Vec<f64>,
}

/// Relative KKT tolerance of the active-set method (stationarity and multiplier signs, relative to
/// the size of the gradient terms).
pub const ACTIVE_SET_TOLERANCE: f64 = 1e-10;

/// clarabel's gap and feasibility tolerances for eq 5.9.
const CLARABEL_TOLERANCE: f64 = 1e-9;

/// clarabel's settings, quiet, with its gap and feasibility tolerances at `tolerance`.
pub(crate) fn clarabel_settings(tolerance: f64) -> Option<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .build()
        .ok()
}

impl SharingProblem {
    fn n(&self) -> usize {
        self.pcsa_cm2.len()
    }

    /// The muscles' joint moments Jᵀ F (N m) for forces `f_n` (N).
    pub fn moments_nm(&self, f_n: &[f64]) -> [f64; 3] {
        std::array::from_fn(|j| self.moment_arms_m.iter().zip(f_n).map(|(r, f)| r[j] * f).sum())
    }

    /// Σ (F_i / PCSA_i)² of forces `f_n`, (N/cm²)².
    pub fn stress_sq(&self, f_n: &[f64]) -> f64 {
        f_n.iter().zip(&self.pcsa_cm2).map(|(f, a)| (f / a).powi(2)).sum()
    }

    /// Eq 5.9 at joint moments `q_nm` (N m): the forces (N), or `None` when no forces within the
    /// bounds produce `q_nm` (clarabel reports the problem infeasible or fails to solve it).
    ///
    /// ```
    /// use sts_lab::muscles::sharing::SharingProblem;
    /// // one joint, two flexors: F_i ∝ r_i PCSA_i² (Lagrange), here 250 N and 600 N
    /// let p = SharingProblem { moment_arms_m: vec![[0.0, 0.0, 0.05], [0.0, 0.0, 0.03]],
    ///     pcsa_cm2: vec![10.0, 20.0], f_min_n: vec![30.5, 61.0], f_max_n: vec![610.0, 1220.0] };
    /// let f = p.exact(&[0.0, 0.0, 30.5]).unwrap();
    /// assert!((f[0] - 250.0).abs() < 1e-4 && (f[1] - 600.0).abs() < 1e-4);
    /// assert!(p.exact(&[0.0, 0.0, 100.0]).is_none());   // beyond 0.05·610 + 0.03·1220 = 67.1 N m
    /// ```
    pub fn exact(&self, q_nm: &[f64; 3]) -> Option<Vec<f64>> {
        let n = self.n();
        let joints: Vec<usize> = (0..3)
            .filter(|&j| self.moment_arms_m.iter().any(|r| r[j] != 0.0))
            .collect();
        let p = CscMatrix::new(
            n,
            n,
            (0..=n).collect(),
            (0..n).collect(),
            self.pcsa_cm2.iter().map(|a| 2.0 / (a * a)).collect(),
        );
        // rows: Jᵀ F = Q on the joints any muscle crosses, then F ≤ F_max, then −F ≤ −F_min
        let unit = |i: usize, v: f64| (0..n).map(|k| if k == i { v } else { 0.0 }).collect::<Vec<f64>>();
        let mut rows: Vec<Vec<f64>> = joints
            .iter()
            .map(|&j| self.moment_arms_m.iter().map(|r| r[j]).collect())
            .collect();
        rows.extend((0..n).map(|i| unit(i, 1.0)));
        rows.extend((0..n).map(|i| unit(i, -1.0)));
        let a = CscMatrix::from(&rows);
        let mut b: Vec<f64> = joints.iter().map(|&j| q_nm[j]).collect();
        b.extend(&self.f_max_n);
        b.extend(self.f_min_n.iter().map(|f| -f));
        let cones = [ZeroConeT(joints.len()), NonnegativeConeT(2 * n)];
        let settings = clarabel_settings(CLARABEL_TOLERANCE)?;
        let mut solver = DefaultSolver::new(&p, &vec![0.0; n], &a, &b, &cones, settings).ok()?;
        solver.solve();
        matches!(solver.solution.status, SolverStatus::Solved).then(|| solver.solution.x.clone())
    }

    /// Eq 5.12's inner problem at joint moments `q_nm` (N m) with weight `rho` (ρ, applied to the
    /// stresses in N/cm²): the forces (N) minimising ‖Jᵀ F − Q‖² + ρ² Σ (F_i / PCSA_i)² within the
    /// bounds, by the active-set method from `start` (clamped to the bounds; a previous sample's
    /// forces make a good start).
    ///
    /// ```
    /// use sts_lab::muscles::sharing::SharingProblem;
    /// let p = SharingProblem { moment_arms_m: vec![[0.0, 0.0, 0.05], [0.0, 0.0, 0.03]],
    ///     pcsa_cm2: vec![10.0, 20.0], f_min_n: vec![30.5, 61.0], f_max_n: vec![610.0, 1220.0] };
    /// // more than the muscles can give: both at F_max, 67.1 N m of the 100 N m asked
    /// let f = p.relaxed(&[0.0, 0.0, 100.0], 1e-3, &[0.0, 0.0]);
    /// assert_eq!(f, vec![610.0, 1220.0]);
    /// ```
    pub fn relaxed(&self, q_nm: &[f64; 3], rho: f64, start: &[f64]) -> Vec<f64> {
        let j = self.arms_matrix();
        let h = self.normal_matrix(rho) * 2.0;
        let g = &j * DVector::from_row_slice(q_nm) * -2.0;
        box_qp(&h, &g, &self.f_min_n, &self.f_max_n, start)
    }

    /// J (m, muscle × joint) as a matrix.
    fn arms_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n(), 3, |i, k| self.moment_arms_m[i][k])
    }

    /// J Jᵀ + ρ² D (D the diagonal of 1/PCSA²): half the Hessian of eq 5.12's inner problem.
    fn normal_matrix(&self, rho: f64) -> DMatrix<f64> {
        let j = self.arms_matrix();
        let d2 = DVector::from_iterator(self.n(), self.pcsa_cm2.iter().map(|a| rho * rho / (a * a)));
        &j * j.transpose() + DMatrix::from_diagonal(&d2)
    }

    /// How eq 5.12's forces `f_n` (from [`SharingProblem::relaxed`] at moments `q_nm` N m with
    /// weight `rho`) change with the moment arms and the moments, at their active set: the forces
    /// on a bound stay there, and the free ones F satisfy J_F m + ρ² D_F F = 0 (m = Jᵀ F − Q the
    /// mismatch, D the diagonal of 1/PCSA²), so along a change (dJ, dQ)
    /// (J_F J_Fᵀ + ρ² D_F) dF_F = J_F dQ − dJ_F m − J_F (dJᵀ F). `None` when that matrix is
    /// numerically singular.
    ///
    /// ```
    /// use sts_lab::muscles::sharing::SharingProblem;
    /// let p = SharingProblem { moment_arms_m: vec![[0.0, 0.0, 0.05], [0.0, 0.0, 0.03]],
    ///     pcsa_cm2: vec![10.0, 20.0], f_min_n: vec![0.0, 0.0], f_max_n: vec![1e4, 1e4] };
    /// // both free, one joint: J Jᵀ + ρ² D has rank one plus ρ² D, and by Sherman-Morrison
    /// // ∂F_i/∂Q = r_i PCSA_i² / (ρ² + Σ r_j² PCSA_j²), worked by hand
    /// let f = p.relaxed(&[0.0, 0.0, 30.0], 1e-3, &[1.0, 1.0]);
    /// let d = p.sensitivity(&f, &[0.0, 0.0, 30.0], 1e-3).unwrap();
    /// let (df, _) = d.change(&[[0.0; 3]; 2], &[0.0, 0.0, 1.0]);
    /// let sum = 1e-6 + 0.05f64.powi(2) * 100.0 + 0.03f64.powi(2) * 400.0;
    /// assert!((df[0] - 0.05 * 100.0 / sum).abs() < 1e-6 && (df[1] - 0.03 * 400.0 / sum).abs() < 1e-6);
    /// ```
    pub fn sensitivity<'a>(&'a self, f_n: &'a [f64], q_nm: &[f64; 3], rho: f64) -> Option<Sensitivity<'a>> {
        let free: Vec<usize> = (0..self.n())
            .filter(|&i| f_n[i] > self.f_min_n[i] && f_n[i] < self.f_max_n[i])
            .collect();
        let a = self.normal_matrix(rho).select_rows(&free).select_columns(&free);
        let moments = self.moments_nm(f_n);
        Some(Sensitivity {
            problem: self,
            forces_n: f_n,
            mismatch_nm: std::array::from_fn(|k| moments[k] - q_nm[k]),
            cholesky: a.cholesky()?,
            free,
        })
    }

    /// The integrand of eq 5.12 for forces    /// The integrand of eq 5.12 for forces `f_n` (N) at joint moments `q_nm` (N m): the squared
    /// moment mismatch (N² m²) and ρ² times the squared stresses.
    pub fn relaxed_terms(&self, f_n: &[f64], q_nm: &[f64; 3], rho: f64) -> (f64, f64) {
        let m = self.moments_nm(f_n);
        let mismatch = (0..3).map(|k| (m[k] - q_nm[k]).powi(2)).sum();
        (mismatch, rho * rho * self.stress_sq(f_n))
    }
}

/// Eq 5.12's solution at its active set, ready for its directional derivatives
/// ([`SharingProblem::sensitivity`]).
pub struct Sensitivity<'a> {
    problem: &'a SharingProblem,
    forces_n: &'a [f64],
    mismatch_nm: [f64; 3],
    cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    free: Vec<usize>,
}

impl Sensitivity<'_> {
    /// Along a change `d_arms_m` of the moment arms (m, muscle × joint) and `d_q_nm` of the
    /// moments (N m): the change of the forces dF (N) and of the mismatch dJᵀ F + Jᵀ dF − dQ (N m).
    pub fn change(&self, d_arms_m: &[[f64; 3]], d_q_nm: &[f64; 3]) -> (Vec<f64>, [f64; 3]) {
        let p = self.problem;
        let moved: [f64; 3] = std::array::from_fn(|k| d_arms_m.iter().zip(self.forces_n).map(|(d, f)| d[k] * f).sum());
        let rhs = DVector::from_iterator(
            self.free.len(),
            self.free.iter().map(|&i| {
                let r = &p.moment_arms_m[i];
                (0..3)
                    .map(|k| r[k] * (d_q_nm[k] - moved[k]) - d_arms_m[i][k] * self.mismatch_nm[k])
                    .sum::<f64>()
            }),
        );
        let change = self.cholesky.solve(&rhs);
        let mut df = vec![0.0; p.n()];
        for (a, &i) in self.free.iter().enumerate() {
            df[i] = change[a];
        }
        let through_forces = p.moments_nm(&df);
        let mismatch = std::array::from_fn(|k| moved[k] + through_forces[k] - d_q_nm[k]);
        (df, mismatch)
    }
}

/// min ½ xᵀ H x + gᵀ x subject to `lo` ≤ x ≤ `hi`, H symmetric positive definite: primal active
/// set from `start` clamped to the bounds. Each iteration minimises over the free variables with the
/// bound ones fixed (Cholesky); a step that would leave the box stops at the first bound, which
/// joins the bound set; at a stationary point the bound variable whose multiplier has the wrong
/// sign by the most is freed; none: optimal (KKT to [`ACTIVE_SET_TOLERANCE`]). Finite for strictly
/// convex problems (no working set repeats); capped at 10 n iterations as a guard.
pub fn box_qp(h: &DMatrix<f64>, g: &DVector<f64>, lo: &[f64], hi: &[f64], start: &[f64]) -> Vec<f64> {
    let n = g.len();
    let mut x: Vec<f64> = (0..n)
        .map(|i| start.get(i).copied().unwrap_or(lo[i]).clamp(lo[i], hi[i]))
        .collect();
    let mut bound: Vec<bool> = (0..n).map(|i| x[i] == lo[i] || x[i] == hi[i]).collect();
    let scale = g.amax().max(1.0);
    for _ in 0..10 * n.max(1) {
        let free: Vec<usize> = (0..n).filter(|&i| !bound[i]).collect();
        let target = free_minimiser(h, g, &x, &free);
        let step: Vec<f64> = free.iter().zip(&target).map(|(&i, t)| t - x[i]).collect();
        if step
            .iter()
            .all(|s| s.abs() <= ACTIVE_SET_TOLERANCE * (1.0 + x_norm(&x)))
        {
            let grad: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| h[(i, k)] * x[k]).sum::<f64>() + g[i])
                .collect();
            // wrong-signed multipliers: at the lower bound the cost should rise inward (grad ≥ 0), at
            // the upper bound grad ≤ 0
            let worst = (0..n)
                .filter(|&i| bound[i])
                .map(|i| (i, if x[i] <= lo[i] { -grad[i] } else { grad[i] }))
                .filter(|&(_, v)| v > ACTIVE_SET_TOLERANCE * scale)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match worst {
                Some((i, _)) => bound[i] = false,
                None => return x,
            }
            continue;
        }
        // the longest step toward the target within the box
        let mut alpha = 1.0;
        let mut blocking = None;
        for (&i, s) in free.iter().zip(&step) {
            let limit = if *s < 0.0 {
                (lo[i] - x[i]) / s
            } else if *s > 0.0 {
                (hi[i] - x[i]) / s
            } else {
                f64::INFINITY
            };
            if limit < alpha {
                alpha = limit;
                blocking = Some(i);
            }
        }
        for (&i, s) in free.iter().zip(&step) {
            x[i] += alpha * s;
        }
        if let Some(i) = blocking {
            x[i] = if step[free.iter().position(|&k| k == i).unwrap_or(0)] < 0.0 {
                lo[i]
            } else {
                hi[i]
            };
            bound[i] = true;
        }
    }
    x
}

fn x_norm(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The minimiser over the `free` variables with the others fixed at `x`: H_FF x_F = −(g_F + H_FB x_B).
fn free_minimiser(h: &DMatrix<f64>, g: &DVector<f64>, x: &[f64], free: &[usize]) -> Vec<f64> {
    if free.is_empty() {
        return Vec::new();
    }
    let n = x.len();
    let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| h[(free[a], free[b])]);
    let rhs = DVector::from_iterator(
        free.len(),
        free.iter().map(|&i| {
            -(g[i]
                + (0..n)
                    .filter(|k| !free.contains(k))
                    .map(|k| h[(i, k)] * x[k])
                    .sum::<f64>())
        }),
    );
    match hff.clone().cholesky() {
        Some(c) => c.solve(&rhs).iter().copied().collect(),
        // positive definite by construction (ρ > 0); a numerically singular block keeps x
        None => free.iter().map(|&i| x[i]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_muscles(r2: f64) -> SharingProblem {
        SharingProblem {
            moment_arms_m: vec![[0.0, 0.0, 0.05], [0.0, 0.0, r2]],
            pcsa_cm2: vec![10.0, 20.0],
            f_min_n: vec![30.5, 61.0],
            f_max_n: vec![610.0, 1220.0],
        }
    }

    /// One joint, a flexor (5 cm) and an extensor (−4 cm): unconstrained, F_i ∝ r_i PCSA_i² would
    /// pull the extensor negative, so it sits at F_min = 61 N and the flexor gives the rest:
    /// F1 = (10 + 0.04 · 61) / 0.05 = 248.8 N.
    #[test]
    fn agonist_antagonist_by_hand() {
        let p = two_muscles(-0.04);
        let f = p.exact(&[0.0, 0.0, 10.0]).expect("feasible");
        assert!((f[0] - 248.8).abs() < 1e-4 && (f[1] - 61.0).abs() < 1e-4, "{f:?}");
        // the relaxed problem with a small ρ lands on the same forces (its ρ² term moves them by
        // ~ρ² / r²)
        let g = p.relaxed(&[0.0, 0.0, 10.0], 1e-3, &[0.0, 0.0]);
        assert!((g[0] - 248.8).abs() < 1e-2 && g[1] == 61.0, "{g:?}");
    }

    /// The KKT conditions of the box QP on random strictly convex problems: zero gradient on the
    /// free variables, the right sign on the bound ones, within the bounds.
    #[test]
    fn box_qp_meets_kkt() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..200 {
            let n = 6;
            let a = DMatrix::from_fn(n, n, |_, _| next());
            let h = &a * a.transpose() + DMatrix::identity(n, n) * 0.1;
            let g = DVector::from_fn(n, |_, _| 4.0 * next());
            let (lo, hi) = (vec![-0.5; n], vec![0.7; n]);
            let x = box_qp(&h, &g, &lo, &hi, &[]);
            let grad = &h * DVector::from_row_slice(&x) + &g;
            for i in 0..n {
                assert!(x[i] >= lo[i] && x[i] <= hi[i]);
                if x[i] > lo[i] && x[i] < hi[i] {
                    assert!(grad[i].abs() < 1e-8, "free {i}: {}", grad[i]);
                } else if x[i] == lo[i] {
                    assert!(grad[i] > -1e-8);
                } else {
                    assert!(grad[i] < 1e-8);
                }
            }
        }
    }
}
