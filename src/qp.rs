//! Small dense convex quadratic programs,
//!
//! minimise ½ xᵀ H x + gᵀ x subject to A x ≤ b (H symmetric positive definite),
//!
//! by a primal-dual interior point with Mehrotra's predictor-corrector (Nocedal & Wright, Numerical
//! Optimization, 2nd ed., section 16.6, Algorithm 16.4, and its starting point). With slacks
//! s = b − A x ≥ 0 and multipliers z ≥ 0, each iteration solves the Newton system through the
//! normal equations (H + Aᵀ (Z/S) A) Δx = …, one Cholesky factorisation of an n × n matrix and
//! O(m n²) work for m rows and n unknowns: for the prediction's step QPs (n ≤ ~60 parameters,
//! a few hundred rows) far less than a sparse solver's factorisation of the (n + m)² KKT matrix.

use nalgebra::{DMatrix, DVector};

/// A QP: min ½ xᵀ H x + gᵀ x subject to A x ≤ b. `hessian` is n × n, `a` m × n.
#[derive(Debug, Clone, Copy)]
pub struct DenseQp<'a> {
    pub hessian: &'a DMatrix<f64>,
    pub gradient: &'a DVector<f64>,
    pub a: &'a DMatrix<f64>,
    pub b: &'a DVector<f64>,
}

/// Why [`DenseQp::solve`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStop {
    /// Primal and dual residuals and the complementarity gap within the tolerance.
    Solved,
    /// [`MAX_ITERATIONS`] spent (an infeasible problem ends here).
    Iterations,
    /// The normal equations lost positive definiteness (H not positive definite).
    NotPositiveDefinite,
    /// An iterate stopped being finite.
    NotFinite,
}

/// The last iterate: the unknowns `x`, the rows' multipliers `z` (≥ 0) and why it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    pub x: DVector<f64>,
    pub z: DVector<f64>,
    pub iterations: usize,
    pub stop: QpStop,
}

/// Interior-point iterations before [`QpStop::Iterations`] (a solvable step QP takes 10-30).
pub const MAX_ITERATIONS: usize = 200;

/// Fraction of the step to the boundary of s, z ≥ 0 that an iteration takes.
const TO_BOUNDARY: f64 = 0.995;

/// One Newton direction.
struct Direction {
    dx: DVector<f64>,
    ds: DVector<f64>,
    dz: DVector<f64>,
}

impl DenseQp<'_> {
    /// Solve to the relative `tolerance`: ‖Hx + g + Aᵀz‖∞ ≤ tol (1 + ‖g‖∞),
    /// ‖Ax + s − b‖∞ ≤ tol (1 + ‖b‖∞) and sᵀz ≤ tol (1 + |½ xᵀHx + gᵀx|).
    ///
    /// ```
    /// use nalgebra::{dmatrix, dvector};
    /// use sts_lab::qp::{DenseQp, QpStop};
    /// // min ½ (x² + y²) − x − y subject to x + y ≤ 1: x = y = ½, multiplier ½
    /// let (h, g) = (dmatrix![1.0, 0.0; 0.0, 1.0], dvector![-1.0, -1.0]);
    /// let (a, b) = (dmatrix![1.0, 1.0], dvector![1.0]);
    /// let s = DenseQp { hessian: &h, gradient: &g, a: &a, b: &b }.solve(1e-10);
    /// assert_eq!(s.stop, QpStop::Solved);
    /// assert!((s.x[0] - 0.5).abs() < 1e-8 && (s.z[0] - 0.5).abs() < 1e-8);
    /// ```
    pub fn solve(&self, tolerance: f64) -> QpSolution {
        let (m, n) = self.a.shape();
        let mut x = DVector::zeros(n);
        let (mut s, mut z) = self.start();
        let scale_d = 1.0 + self.gradient.amax();
        let scale_p = 1.0 + self.b.amax();
        let mut stop = QpStop::Iterations;
        let mut iterations = 0;
        while iterations < MAX_ITERATIONS {
            let (rd, rp) = self.residuals(&x, &s, &z);
            let gap = s.dot(&z);
            let objective = 0.5 * x.dot(&(self.hessian * &x)) + self.gradient.dot(&x);
            if ![rd.amax(), rp.amax(), gap].iter().all(|v| v.is_finite()) {
                stop = QpStop::NotFinite;
                break;
            }
            if rd.amax() <= tolerance * scale_d
                && rp.amax() <= tolerance * scale_p
                && gap <= tolerance * (1.0 + objective.abs())
            {
                stop = QpStop::Solved;
                break;
            }
            iterations += 1;
            let mu = if m > 0 { gap / m as f64 } else { 0.0 };
            let Some(normal) = self.normal(&s, &z) else {
                stop = QpStop::NotPositiveDefinite;
                break;
            };
            // predictor: the affine-scaling direction
            let affine = normal.direction(&rd, &rp, &s.component_mul(&z));
            let alpha = step_to_boundary(&s, &affine.ds, &z, &affine.dz);
            let mu_affine = if m > 0 {
                (&s + alpha * &affine.ds).dot(&(&z + alpha * &affine.dz)) / m as f64
            } else {
                0.0
            };
            let sigma = if mu > 0.0 { (mu_affine / mu).powi(3) } else { 0.0 };
            // corrector: centring σμ and the second-order term Δs_aff Δz_aff
            let rc = s.component_mul(&z) + affine.ds.component_mul(&affine.dz) - DVector::from_element(m, sigma * mu);
            let d = normal.direction(&rd, &rp, &rc);
            let alpha = (TO_BOUNDARY * step_to_boundary(&s, &d.ds, &z, &d.dz)).min(1.0);
            x += alpha * &d.dx;
            s += alpha * &d.ds;
            z += alpha * &d.dz;
        }
        QpSolution { x, z, iterations, stop }
    }

    /// Nocedal & Wright's starting point: the affine step from x = 0, s = z = 1, with every slack
    /// and multiplier then raised to at least 1.
    fn start(&self) -> (DVector<f64>, DVector<f64>) {
        let (m, n) = self.a.shape();
        let ones = DVector::from_element(m, 1.0);
        let (rd, rp) = self.residuals(&DVector::zeros(n), &ones, &ones);
        match self
            .normal(&ones, &ones)
            .map(|normal| normal.direction(&rd, &rp, &ones))
        {
            Some(d) => (
                (&ones + d.ds).map(|v| v.abs().max(1.0)),
                (&ones + d.dz).map(|v| v.abs().max(1.0)),
            ),
            None => (ones.clone(), ones),
        }
    }

    /// Dual residual H x + g + Aᵀ z and primal residual A x + s − b.
    fn residuals(&self, x: &DVector<f64>, s: &DVector<f64>, z: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let mut rd = self.hessian * x + self.gradient;
        rd.gemv_tr(1.0, self.a, z, 1.0);
        let rp = self.a * x + s - self.b;
        (rd, rp)
    }

    /// The normal-equations matrix H + Aᵀ D A at the slacks `s` and multipliers `z` (D = Z S⁻¹),
    /// factorised; `None` when it is not positive definite.
    fn normal(&self, s: &DVector<f64>, z: &DVector<f64>) -> Option<Normal<'_>> {
        let d = z.component_div(s);
        let mut da = self.a.clone();
        for (mut row, di) in da.row_iter_mut().zip(d.iter()) {
            row *= *di;
        }
        let mut normal = self.hessian.clone();
        // (D A)ᵀ A by gemm on the transposed copy: nalgebra's gemm_tr is dot products, its gemm
        // the cache-blocked matrixmultiply kernel (~3× faster at these sizes)
        normal.gemm(1.0, &da.transpose(), self.a, 1.0);
        Some(Normal {
            a: self.a,
            s: s.clone(),
            d,
            cholesky: normal.cholesky()?,
        })
    }
}

/// The factorised normal equations of one interior-point iterate.
struct Normal<'a> {
    a: &'a DMatrix<f64>,
    s: DVector<f64>,
    d: DVector<f64>,
    cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

impl Normal<'_> {
    /// The Newton direction for the residuals `rd`, `rp` and the complementarity target `rc`:
    /// H Δx + Aᵀ Δz = −rd, A Δx + Δs = −rp, S Δz + Z Δs = −rc, through the normal equations
    /// (H + Aᵀ D A) Δx = −rd − Aᵀ (D rp − S⁻¹ rc).
    fn direction(&self, rd: &DVector<f64>, rp: &DVector<f64>, rc: &DVector<f64>) -> Direction {
        let rc_over_s = rc.component_div(&self.s);
        let w = self.d.component_mul(rp) - &rc_over_s;
        let mut rhs = -rd;
        rhs.gemv_tr(-1.0, self.a, &w, 1.0);
        let dx = self.cholesky.solve(&rhs);
        let a_dx = self.a * &dx;
        let dz = self.d.component_mul(&(&a_dx + rp)) - rc_over_s;
        let ds = -rp - a_dx;
        Direction { dx, ds, dz }
    }
}

/// The largest α in [0, 1] with s + α Δs ≥ 0 and z + α Δz ≥ 0.
fn step_to_boundary(s: &DVector<f64>, ds: &DVector<f64>, z: &DVector<f64>, dz: &DVector<f64>) -> f64 {
    s.iter()
        .zip(ds.iter())
        .chain(z.iter().zip(dz.iter()))
        .filter(|(_, d)| **d < 0.0)
        .fold(1.0f64, |alpha, (v, d)| alpha.min(-v / d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{dmatrix, dvector};
    use proptest::prelude::*;

    fn solved(h: &DMatrix<f64>, g: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>, tolerance: f64) -> QpSolution {
        DenseQp {
            hessian: h,
            gradient: g,
            a,
            b,
        }
        .solve(tolerance)
    }

    /// min ½|x|² − (1, 1)·x subject to x1 + x2 ≤ c, by hand (KKT): for c < 2 the constraint binds,
    /// x_i = c/2 with multiplier z = 1 − c/2; for c ≥ 2 the free optimum (1, 1) holds with z = 0.
    #[test]
    fn one_row_by_hand() {
        let (h, g, a) = (dmatrix![1.0, 0.0; 0.0, 1.0], dvector![-1.0, -1.0], dmatrix![1.0, 1.0]);
        for (c, x, z) in [(-0.02, -0.01, 1.01), (1.0, 0.5, 0.5), (5.0, 1.0, 0.0)] {
            let s = solved(&h, &g, &a, &dvector![c], 1e-10);
            assert_eq!(s.stop, QpStop::Solved);
            assert!(s.x.iter().all(|v| (v - x).abs() < 1e-8), "{c}: {:?}", s.x);
            assert!((s.z[0] - z).abs() < 1e-8, "{c}: {}", s.z[0]);
        }
    }

    /// No rows: the Newton step of the unconstrained quadratic, x = −H⁻¹ g.
    #[test]
    fn no_rows_is_the_newton_step() {
        let (h, g) = (dmatrix![4.0, 1.0; 1.0, 3.0], dvector![1.0, 2.0]);
        let s = solved(&h, &g, &DMatrix::zeros(0, 2), &DVector::zeros(0), 1e-12);
        assert_eq!(s.stop, QpStop::Solved);
        // by Cramer's rule: det 11, x = −(3·1 − 1·2, 4·2 − 1·1)/11
        assert!((s.x[0] + 1.0 / 11.0).abs() < 1e-12 && (s.x[1] + 7.0 / 11.0).abs() < 1e-12);
    }

    /// x ≤ 0 and −x ≤ −1 cannot both hold: the iterations run out, never "solved".
    #[test]
    fn infeasible_rows_are_not_solved() {
        let (h, g) = (dmatrix![1.0], dvector![0.0]);
        let s = solved(&h, &g, &dmatrix![1.0; -1.0], &dvector![0.0, -1.0], 1e-8);
        assert_ne!(s.stop, QpStop::Solved);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Random feasible QPs (H = LLᵀ + I, rows through a known feasible point): the solution
        /// satisfies the KKT conditions (stationarity, primal feasibility, z ≥ 0, complementarity)
        /// and matches clarabel's, an independent solver.
        #[test]
        fn random_problems_meet_kkt_and_match_clarabel(
            n in 1usize..8, m in 0usize..20, seed in any::<u64>()
        ) {
            let mut state = seed | 1;
            let mut next = || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state as f64 / u64::MAX as f64) * 2.0 - 1.0 };
            let l = DMatrix::from_fn(n, n, |_, _| next());
            let h = &l * l.transpose() + DMatrix::identity(n, n);
            let g = DVector::from_fn(n, |_, _| 3.0 * next());
            let a = DMatrix::from_fn(m, n, |_, _| next());
            let feasible = DVector::from_fn(n, |_, _| next());
            let b = &a * &feasible + DVector::from_fn(m, |_, _| next().abs());
            let s = solved(&h, &g, &a, &b, 1e-10);
            prop_assert_eq!(s.stop, QpStop::Solved);
            let stationarity = &h * &s.x + &g + a.transpose() * &s.z;
            prop_assert!(stationarity.amax() < 1e-7, "{}", stationarity.amax());
            let slack = &b - &a * &s.x;
            prop_assert!(slack.min() > -1e-7 && s.z.min() >= 0.0);
            prop_assert!(slack.dot(&s.z).abs() < 1e-7);
            let want = clarabel_solution(&h, &g, &a, &b);
            prop_assert!((&s.x - &want).amax() < 1e-5, "{} vs {}", s.x, want);
        }
    }

    fn clarabel_solution(h: &DMatrix<f64>, g: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};
        let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> { m.row_iter().map(|r| r.iter().copied().collect()).collect() };
        let upper = DMatrix::from_fn(h.nrows(), h.ncols(), |i, j| if i <= j { h[(i, j)] } else { 0.0 });
        let a_csc = if a.nrows() == 0 {
            CscMatrix::zeros((0, a.ncols()))
        } else {
            CscMatrix::from(&rows(a))
        };
        let settings = DefaultSettingsBuilder::default().verbose(false).build().unwrap();
        let mut solver = DefaultSolver::new(
            &CscMatrix::from(&rows(&upper)),
            g.as_slice(),
            &a_csc,
            b.as_slice(),
            &[NonnegativeConeT(b.len())],
            settings,
        )
        .unwrap();
        solver.solve();
        DVector::from_vec(solver.solution.x.clone())
    }
}
