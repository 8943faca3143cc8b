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
//!
//! Near a solution the normal equations grow ill-conditioned (an active row's z/s without bound),
//! so four safeguards keep it honest: each direction is refined against the unreduced Newton
//! equations; a matrix that fails to factorise is shifted; the centring target never falls below a
//! tenth of the gap the tolerance allows; and a corrector that would raise the gap is replaced by
//! the plain centred step, backtracked. A run whose residuals stop falling ends
//! [`QpStop::Stalled`] rather than spending every iteration.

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
    /// [`MAX_ITERATIONS`] spent.
    Iterations,
    /// The largest scaled residual (of the three in [`DenseQp::solve`]) did not halve in
    /// [`STALL_WINDOW`] iterations: an infeasible problem ends here.
    Stalled,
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

/// Iterations without halving the largest scaled residual before [`QpStop::Stalled`].
pub const STALL_WINDOW: usize = 20;

/// The centring target's floor, as a fraction of the gap the tolerance allows.
const GAP_FLOOR: f64 = 0.1;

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
    /// ‖Ax + s − b‖∞ ≤ tol (1 + ‖b‖∞) and sᵀz ≤ tol (1 + |½ xᵀHx + gᵀx|), or stop where the
    /// largest of these three scaled residuals stops falling ([`QpStop::Stalled`]).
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
        let at = self.a.transpose();
        let (mut s, mut z) = self.start(&at);
        let scale_d = 1.0 + self.gradient.amax();
        let scale_p = 1.0 + self.b.amax();
        let mut stop = QpStop::Iterations;
        let mut iterations = 0;
        // the largest scaled residual to halve, and the iteration that last halved it
        let mut progress = (f64::INFINITY, 0);
        while iterations < MAX_ITERATIONS {
            let (rd, rp) = self.residuals(&x, &s, &z);
            let gap = s.dot(&z);
            let objective = 0.5 * x.dot(&(self.hessian * &x)) + self.gradient.dot(&x);
            if ![rd.amax(), rp.amax(), gap].iter().all(|v| v.is_finite()) {
                stop = QpStop::NotFinite;
                break;
            }
            let residual = (rd.amax() / scale_d)
                .max(rp.amax() / scale_p)
                .max(gap / (1.0 + objective.abs()));
            if residual <= tolerance {
                stop = QpStop::Solved;
                break;
            }
            if residual <= 0.5 * progress.0 {
                progress = (residual, iterations);
            } else if iterations - progress.1 >= STALL_WINDOW {
                stop = QpStop::Stalled;
                break;
            }
            iterations += 1;
            let mu = if m > 0 { gap / m as f64 } else { 0.0 };
            let Some(normal) = self.normal(&at, &s, &z) else {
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
            // the centring target stays above a tenth of the gap the tolerance asks for: pushing the
            // gap below it only inflates z/s and spoils the normal equations' accuracy
            let floor = if m > 0 {
                GAP_FLOOR * tolerance * (1.0 + objective.abs()) / m as f64
            } else {
                0.0
            };
            let (d, alpha) = corrector(&normal, &rd, &rp, &s, &z, &affine, (sigma * mu).max(floor));
            x += alpha * &d.dx;
            s += alpha * &d.ds;
            z += alpha * &d.dz;
        }
        QpSolution { x, z, iterations, stop }
    }

    /// Nocedal & Wright's starting point: the affine step from x = 0, s = z = 1, with every slack
    /// and multiplier then raised to at least 1.
    fn start(&self, at: &DMatrix<f64>) -> (DVector<f64>, DVector<f64>) {
        let (m, n) = self.a.shape();
        let ones = DVector::from_element(m, 1.0);
        let (rd, rp) = self.residuals(&DVector::zeros(n), &ones, &ones);
        match self
            .normal(at, &ones, &ones)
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
    /// factorised, from `at` = Aᵀ; `None` when it is not positive definite.
    fn normal(&self, at: &DMatrix<f64>, s: &DVector<f64>, z: &DVector<f64>) -> Option<Normal<'_>> {
        let d = z.component_div(s);
        let mut atd = at.clone();
        for (mut column, di) in atd.column_iter_mut().zip(d.iter()) {
            column *= *di;
        }
        let mut normal = self.hessian.clone();
        gemm_in_halves(&mut normal, &atd, self.a, 1.0);
        Some(Normal {
            hessian: self.hessian,
            a: self.a,
            s: s.clone(),
            d,
            cholesky: regularised_cholesky(normal)?,
        })
    }
}

/// Columns per half below which [`gemm_in_halves`] runs one product (nalgebra's gemm leaves
/// matrixmultiply's kernel at five columns or fewer).
const HALF_COLUMNS: usize = 6;

/// `out` = `left` · `right` + `beta` `out` by gemm (matrixmultiply's cache-blocked kernel;
/// nalgebra's gemm_tr on the untransposed left factor is dot products, ~3× slower at the QPs'
/// sizes), the two halves of the columns in parallel: each entry is the same sum over the rows of
/// `right` in either half, so the result does not depend on the split or the threads.
pub(crate) fn gemm_in_halves(out: &mut DMatrix<f64>, left: &DMatrix<f64>, right: &DMatrix<f64>, beta: f64) {
    let n = out.ncols();
    let half = n / 2;
    if half < HALF_COLUMNS || n - half < HALF_COLUMNS {
        out.gemm(1.0, left, right, beta);
        return;
    }
    let (mut first, mut second) = out.columns_range_pair_mut(0..half, half..n);
    rayon::join(
        || first.gemm(1.0, left, &right.columns_range(0..half), beta),
        || second.gemm(1.0, left, &right.columns_range(half..n), beta),
    );
}

/// Relative diagonal shifts tried, smallest first, when the normal matrix fails to factorise.
const REGULARISATION: [f64; 3] = [1e-12, 1e-10, 1e-8];

/// The Cholesky factor of `normal`, or of `normal + δ I` with the smallest δ (relative to its largest
/// diagonal entry) in [`REGULARISATION`] that factorises. Near the solution an active row's z/s grows
/// without bound, and H + Aᵀ D A, positive definite in exact arithmetic, can fail to factorise in
/// floating point; the refinement in [`Normal::direction`] corrects the shifted factor's direction.
fn regularised_cholesky(normal: DMatrix<f64>) -> Option<nalgebra::Cholesky<f64, nalgebra::Dyn>> {
    let scale = normal.diagonal().amax();
    std::iter::once(0.0).chain(REGULARISATION).find_map(|relative| {
        let mut shifted = normal.clone();
        shifted.set_diagonal(&normal.diagonal().add_scalar(relative * scale));
        shifted.cholesky()
    })
}

/// The factorised normal equations of one interior-point iterate.
struct Normal<'a> {
    hessian: &'a DMatrix<f64>,
    a: &'a DMatrix<f64>,
    s: DVector<f64>,
    d: DVector<f64>,
    cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

/// Iterative-refinement steps at most per Newton direction.
const REFINEMENTS: usize = 2;

impl Normal<'_> {
    /// The Newton direction for the residuals `rd`, `rp` and the complementarity target `rc`:
    /// H Δx + Aᵀ Δz = −rd, A Δx + Δs = −rp, S Δz + Z Δs = −rc, through the normal equations
    /// (H + Aᵀ D A) Δx = −rd − Aᵀ (D rp − S⁻¹ rc).
    ///
    /// The last two equations hold by construction; the first is refined: its residual
    /// e = −rd − H Δx − Aᵀ Δz, solved again with the same factor, corrects Δx (and Δz = D A δx,
    /// Δs = −A δx) while it shrinks, since with large z/s the factor is accurate only to
    /// cond · ε (S. J. Wright, Primal-Dual Interior-Point Methods, SIAM 1997, chapter 11).
    fn direction(&self, rd: &DVector<f64>, rp: &DVector<f64>, rc: &DVector<f64>) -> Direction {
        let rc_over_s = rc.component_div(&self.s);
        let w = self.d.component_mul(rp) - &rc_over_s;
        let mut rhs = -rd;
        rhs.gemv_tr(-1.0, self.a, &w, 1.0);
        let dx = self.cholesky.solve(&rhs);
        let a_dx = self.a * &dx;
        let dz = self.d.component_mul(&(&a_dx + rp)) - rc_over_s;
        let ds = -rp - a_dx;
        self.refined(Direction { dx, ds, dz }, rd)
    }

    /// `direction` after up to [`REFINEMENTS`] corrections of its stationarity residual.
    fn refined(&self, mut direction: Direction, rd: &DVector<f64>) -> Direction {
        let mut e = self.stationarity(&direction, rd);
        for _ in 0..REFINEMENTS {
            let dx = self.cholesky.solve(&e);
            let a_dx = self.a * &dx;
            let candidate = Direction {
                dx: &direction.dx + &dx,
                ds: &direction.ds - &a_dx,
                dz: &direction.dz + self.d.component_mul(&a_dx),
            };
            let e_candidate = self.stationarity(&candidate, rd);
            if e_candidate.amax() >= e.amax() {
                break;
            }
            (direction, e) = (candidate, e_candidate);
        }
        direction
    }

    /// −rd − H Δx − Aᵀ Δz: zero for the exact Newton direction.
    fn stationarity(&self, direction: &Direction, rd: &DVector<f64>) -> DVector<f64> {
        let mut e = -rd;
        e.gemv(-1.0, self.hessian, &direction.dx, 1.0);
        e.gemv_tr(-1.0, self.a, &direction.dz, 1.0);
        e
    }
}

/// Mehrotra's corrector: the Newton direction to the centring target `sigma_mu` with the
/// second-order term Δs_aff ∘ Δz_aff, and its step α (a fraction [`TO_BOUNDARY`] of the way to
/// s, z ≥ 0, at most 1).
///
/// Mehrotra's heuristic can raise the gap sᵀz and cycle (Salahi, Peng & Terlaky, SIAM J. Optim.
/// 18, 2007). Where the corrected step would raise it, the step is the plain centred direction
/// instead, whose gap falls at the rate −(1 − σ) sᵀz at α = 0 (the third Newton equation), with α
/// halved until the gap falls by a tenth of that rate ([`GAP_DECREASE`]).
fn corrector(
    normal: &Normal<'_>,
    rd: &DVector<f64>,
    rp: &DVector<f64>,
    s: &DVector<f64>,
    z: &DVector<f64>,
    affine: &Direction,
    sigma_mu: f64,
) -> (Direction, f64) {
    let sz = s.component_mul(z);
    let target = DVector::from_element(s.len(), sigma_mu);
    let gap = sz.sum();
    let gap_after = |d: &Direction, alpha: f64| (s + alpha * &d.ds).dot(&(z + alpha * &d.dz));
    let step = |d: &Direction| (TO_BOUNDARY * step_to_boundary(s, &d.ds, z, &d.dz)).min(1.0);
    let corrected = normal.direction(rd, rp, &(&sz + affine.ds.component_mul(&affine.dz) - &target));
    let alpha = step(&corrected);
    if gap_after(&corrected, alpha) <= gap {
        return (corrected, alpha);
    }
    let centred = normal.direction(rd, rp, &(&sz - &target));
    let rate = (gap - sigma_mu * s.len() as f64).max(0.0);
    let mut alpha = step(&centred);
    while alpha > MIN_STEP && gap_after(&centred, alpha) > gap - GAP_DECREASE * alpha * rate {
        alpha *= 0.5;
    }
    (centred, alpha)
}

/// Fraction of the centred direction's first-order gap decrease a safeguarded step must achieve.
const GAP_DECREASE: f64 = 0.1;

/// The safeguarded step stops halving here.
const MIN_STEP: f64 = 1e-8;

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
    use proptest::test_runner::{RngSeed, TestCaseError};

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

    /// A random feasible QP from `seed` (xorshift): H = LLᵀ + I, rows through a known feasible
    /// point with slacks in [0, 1).
    fn random_problem(n: usize, m: usize, seed: u64) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>) {
        let mut state = seed | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state as f64 / u64::MAX as f64) * 2.0 - 1.0
        };
        let l = DMatrix::from_fn(n, n, |_, _| next());
        let h = &l * l.transpose() + DMatrix::identity(n, n);
        let g = DVector::from_fn(n, |_, _| 3.0 * next());
        let a = DMatrix::from_fn(m, n, |_, _| next());
        let feasible = DVector::from_fn(n, |_, _| next());
        let b = &a * &feasible + DVector::from_fn(m, |_, _| next().abs());
        (h, g, a, b)
    }

    /// Solved to 1e-10, the solution satisfies the KKT conditions (stationarity, primal
    /// feasibility, z ≥ 0, complementarity) and matches clarabel's, an independent solver.
    fn check_random_problem(n: usize, m: usize, seed: u64) -> Result<(), TestCaseError> {
        let (h, g, a, b) = random_problem(n, m, seed);
        check_problem(&h, &g, &a, &b, 1e-10)
    }

    /// Solved to the relative `tolerance`, the KKT conditions hold to ten times it (stationarity
    /// against 1 + ‖g‖∞, feasibility against 1 + ‖b‖∞, z ≥ 0, complementarity against
    /// 1 + |objective|), and the answer matches clarabel's, an independent solver.
    fn check_problem(
        h: &DMatrix<f64>,
        g: &DVector<f64>,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        tolerance: f64,
    ) -> Result<(), TestCaseError> {
        let s = solved(h, g, a, b, tolerance);
        prop_assert_eq!(s.stop, QpStop::Solved);
        let within = |value: f64, scale: f64| value <= 10.0 * tolerance * (1.0 + scale);
        let stationarity = h * &s.x + g + a.transpose() * &s.z;
        prop_assert!(within(stationarity.amax(), g.amax()), "{}", stationarity.amax());
        let slack = b - a * &s.x;
        prop_assert!(within(-slack.min().min(0.0), b.amax()) && s.z.min() >= 0.0);
        let objective = 0.5 * s.x.dot(&(h * &s.x)) + g.dot(&s.x);
        prop_assert!(within(slack.dot(&s.z).abs(), objective.abs()));
        // an x whose objective is within ε of the optimum lies within √(2ε / λmin(H)) of it:
        // clarabel's gap tolerance bounds how far its answer may stray from ours
        if let Some(want) = clarabel_solution(h, g, a, b) {
            let curvature = h.symmetric_eigenvalues().min();
            let bound = (2.0 * (CLARABEL_TOLERANCE + tolerance) * (1.0 + objective.abs()) / curvature).sqrt();
            prop_assert!((&s.x - &want).norm() < bound, "{} vs {}", s.x, want);
        }
        Ok(())
    }

    /// A step QP of a built-in prediction (the fixture's first line says which) on which the
    /// normal matrix fails to factorise near the solution unshifted, and the iterates stall if the
    /// gap is driven to zero: with the shifted, refined factor and the centring floor it is solved
    /// to the prediction's tolerance.
    #[test]
    fn an_ill_conditioned_step_qp_is_solved() {
        let text = include_str!("../tests/fixtures/qp_ill_conditioned_step.csv");
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .filter(|v| !v.is_empty())
                    .map(|v| v.parse().unwrap())
                    .collect()
            })
            .collect();
        let (n, m) = (rows[0][0] as usize, rows[0][1] as usize);
        let h = DMatrix::from_fn(n, n, |i, j| rows[1 + i][j]);
        let g = DVector::from_column_slice(&rows[1 + n]);
        let a = DMatrix::from_fn(m, n, |i, j| rows[2 + n + i][j]);
        let b = DVector::from_column_slice(&rows[2 + n + m]);
        check_problem(&h, &g, &a, &b, 1e-6).unwrap();
    }

    /// Near the solution the normal equations' direction is accurate only to cond · ε: unrefined,
    /// the dual residual stops falling short of 1e-10 and the iterations stall; refined, the
    /// tolerance is reached.
    #[test]
    fn refinement_reaches_a_tight_tolerance() {
        check_random_problem(7, 17, 1585182228397547128).unwrap();
    }

    /// Mehrotra's corrector alone cycles on this problem, the gap rising and falling between
    /// 4e-3 and 1e-2 for all the iterations; the safeguarded step converges.
    #[test]
    fn a_cycling_corrector_is_safeguarded() {
        check_random_problem(7, 18, 10286113742145798034).unwrap();
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 1000,
            rng_seed: RngSeed::Fixed(0x5157_5fab),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]
        #[test]
        fn random_problems_meet_kkt_and_match_clarabel(n in 1usize..8, m in 0usize..20, seed in any::<u64>()) {
            check_random_problem(n, m, seed)?;
        }
    }

    /// clarabel's gap and feasibility tolerances.
    const CLARABEL_TOLERANCE: f64 = 1e-9;

    /// clarabel's x where it reports the problem solved (a near-degenerate random problem can
    /// exhaust its iterations, and then only the KKT checks above judge).
    fn clarabel_solution(
        h: &DMatrix<f64>,
        g: &DVector<f64>,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
        let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> { m.row_iter().map(|r| r.iter().copied().collect()).collect() };
        let upper = DMatrix::from_fn(h.nrows(), h.ncols(), |i, j| if i <= j { h[(i, j)] } else { 0.0 });
        let a_csc = if a.nrows() == 0 {
            CscMatrix::zeros((0, a.ncols()))
        } else {
            CscMatrix::from(&rows(a))
        };
        let settings = crate::muscles::sharing::clarabel_settings(CLARABEL_TOLERANCE).unwrap();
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
        (solver.solution.status == SolverStatus::Solved).then(|| DVector::from_vec(solver.solution.x.clone()))
    }
}
