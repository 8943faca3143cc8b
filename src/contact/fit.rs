//! Population identification of the buttocks model (section 4.2.2): one parameter set per candidate
//! model that minimises the summed squared seat-force error over every frame of every accepted
//! trial (eq 4.11), with the damping bounded below.
//!
//! As in argmin, the problem ([`PopulationProblem`]: cost and gradient) is separate from the solver
//! that minimises it (L-BFGS with a More-Thuente line search, [`fit_model`]). The damping bound is a
//! reparameterisation, c = c_min + s θ², so no iterate can violate it.

use super::{KelvinVoigt, Spring};
pub use crate::io::seat_contact::Frame;
use argmin::core::{CostFunction, Executor, Gradient, State, TerminationReason};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The four candidate models of section 4.2.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// eq 4.3: parameters k (N/m), c (N s/m).
    Linear,
    /// eq 4.4: μ (N), c (N s/m).
    NeoHookean,
    /// eq 4.5: μ1, μ2 (N), c (N s/m).
    MooneyRivlin,
    /// eq 4.6, the third-order Ogden spring = eq B.14 with α = (2, −2, α): μ1, μ2, μ3 (N), α (-),
    /// c (N s/m).
    Ogden,
}

impl Model {
    /// All candidates, in the order of Table 4.1.
    pub const ALL: [Model; 4] = [Model::Linear, Model::NeoHookean, Model::MooneyRivlin, Model::Ogden];

    /// The thesis' parameters of the model (Table 4.1), in [`Model::parameter_names`] order.
    pub fn table_4_1(self) -> crate::error::Result<Vec<f64>> {
        Ok(self.in_table(&crate::data::table_4_1()?))
    }

    /// The model's parameters in a table of Table 4.1's form, in [`Model::parameter_names`] order.
    pub fn in_table(self, t: &crate::data::ButtocksTable) -> Vec<f64> {
        match self {
            Model::Linear => vec![t.linear.k_n_per_m, t.linear.c_ns_per_m],
            Model::NeoHookean => vec![t.neo_hookean.mu_n, t.neo_hookean.c_ns_per_m],
            Model::MooneyRivlin => {
                let m = &t.mooney_rivlin;
                vec![m.mu1_n, m.mu2_n, m.c_ns_per_m]
            }
            Model::Ogden => {
                let o = &t.ogden;
                vec![o.mu1_n, o.mu2_n, o.mu3_n, o.alpha, o.c_ns_per_m]
            }
        }
    }

    /// The key of the model in the output files (`linear`, `neo_hookean`, `mooney_rivlin`, `ogden`).
    pub fn key(self) -> &'static str {
        match self {
            Model::Linear => "linear",
            Model::NeoHookean => "neo_hookean",
            Model::MooneyRivlin => "mooney_rivlin",
            Model::Ogden => "ogden",
        }
    }

    /// A name for tables.
    pub fn label(self) -> &'static str {
        match self {
            Model::Linear => "linear",
            Model::NeoHookean => "neo-Hookean",
            Model::MooneyRivlin => "Mooney-Rivlin",
            Model::Ogden => "Ogden",
        }
    }

    /// Parameter names in the model's order (the keys of fits.toml); the last is always the damping c.
    pub fn parameter_names(self) -> &'static [&'static str] {
        match self {
            Model::Linear => &["k", "c"],
            Model::NeoHookean => &["mu", "c"],
            Model::MooneyRivlin => &["mu1", "mu2", "c"],
            Model::Ogden => &["mu1", "mu2", "mu3", "alpha", "c"],
        }
    }

    /// Units of the parameters, same order.
    pub fn parameter_units(self) -> &'static [&'static str] {
        match self {
            Model::Linear => &["N/m", "N s/m"],
            Model::NeoHookean => &["N", "N s/m"],
            Model::MooneyRivlin => &["N", "N", "N s/m"],
            Model::Ogden => &["N", "N", "N", "-", "N s/m"],
        }
    }

    /// Number of parameters including c.
    pub fn parameter_count(self) -> usize {
        self.parameter_names().len()
    }

    /// The spring of the parameters `p` (model order; c, the last, is ignored).
    ///
    /// ```
    /// use sts_lab::contact::{fit::Model, Spring};
    /// let s = Model::Ogden.spring(&[213.0, 34.0, 0.0, 3.0, 371.0]);
    /// let mr = Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 34.0 };
    /// assert!((s.force_n(0.5, 0.08) - mr.force_n(0.5, 0.08)).abs() < 1e-12);
    /// ```
    pub fn spring(self, p: &[f64]) -> Spring {
        match self {
            Model::Linear => Spring::Linear { k_n_per_m: p[0] },
            Model::NeoHookean => Spring::NeoHookean { mu_n: p[0] },
            Model::MooneyRivlin => Spring::MooneyRivlin {
                mu1_n: p[0],
                mu2_n: p[1],
            },
            Model::Ogden => Spring::Ogden {
                terms: vec![(p[0], 2.0), (p[1], -2.0), (p[2], p[3])], // eq 4.6 as eq B.14
            },
        }
    }

    /// The Kelvin-Voigt contact of parameters `p` for tissue of undeformed thickness `l0_m` (m).
    pub fn contact(self, p: &[f64], l0_m: f64) -> KelvinVoigt {
        KelvinVoigt {
            spring: self.spring(p),
            c_ns_per_m: p[p.len() - 1],
            undeformed_thickness_m: l0_m,
        }
    }

    /// Indices into the contact gradient (spring partials then ∂/∂c) of the model's parameters.
    fn gradient_map(self) -> &'static [usize] {
        match self {
            Model::Linear | Model::NeoHookean => &[0, 1],
            Model::MooneyRivlin => &[0, 1, 2],
            // spring partials: μ1, α1, μ2, α2, μ3, α3, then c; α1 and α2 are fixed
            Model::Ogden => &[0, 2, 4, 5, 6],
        }
    }

    /// Index of the exponent α among the parameters, when the model has one.
    fn exponent_index(self) -> Option<usize> {
        (self == Model::Ogden).then_some(3)
    }

    /// Model parameters by name (for printing and files).
    pub fn named(self, p: &[f64]) -> Vec<(&'static str, f64)> {
        self.parameter_names().iter().copied().zip(p.iter().copied()).collect()
    }
}

impl Frame {
    /// The prediction of [`Frame::force_n`] by the element `kv` (N, positive up: minus the element
    /// force, which is negative in compression), the element's undeformed thickness being
    /// `kappa` (dimensionless) times the frame's measured L; with `gradient`, its partials in the
    /// contact's order.
    fn predicted_n(&self, kv: &mut KelvinVoigt, kappa: f64, gradient: Option<&mut [f64]>) -> f64 {
        let l0 = self.undeformed_thickness_m;
        kv.undeformed_thickness_m = kappa * l0;
        // + 0.0 - x turns the −0.0 of an open gap into 0.0 for the outputs
        0.0 - kv.force_and_gradient(self.stretch * l0, self.rate_m_s, gradient)
    }
}

/// Model force on the body (N, positive up) for every frame, with the parameters `p` and the
/// thickness factor `kappa` (1: L as measured).
///
/// ```
/// use sts_lab::contact::fit::{predict, Frame, Model};
/// let f = Frame { stretch: 0.55, rate_m_s: 0.0, undeformed_thickness_m: 0.086, force_n: 0.0 };
/// let out = predict(Model::MooneyRivlin, &[213.0, 34.0, 371.0], 1.0, &[f]);
/// assert!((out[0] - 416.62).abs() < 0.01); // Table 4.1 at λ = 0.55
/// ```
pub fn predict(model: Model, p: &[f64], kappa: f64, frames: &[Frame]) -> Vec<f64> {
    let mut kv = model.contact(p, 1.0);
    frames.iter().map(|f| f.predicted_n(&mut kv, kappa, None)).collect()
}

/// Sum of squared force errors (N², eq 4.11) of parameters `p` and thickness factor `kappa` over
/// `frames`.
pub fn sse_n2(model: Model, p: &[f64], kappa: f64, frames: &[Frame]) -> f64 {
    let mut kv = model.contact(p, 1.0);
    frames
        .iter()
        .map(|f| (f.force_n - f.predicted_n(&mut kv, kappa, None)).powi(2))
        .sum()
}

/// Frames per parallel chunk: partial sums are taken per fixed chunk and added in order, so the
/// cost is the same bit for bit on any number of threads.
const CHUNK: usize = 2048;

/// The population identification problem of one model: eq 4.11 over all frames, in scaled
/// coordinates θ: p_i = s_i θ_i, except c = c_min + s_c θ_c² (the bound of section 4.2.2).
#[derive(Debug, Clone)]
pub struct PopulationProblem<'a> {
    pub model: Model,
    pub frames: &'a [Frame],
    /// Lower bound of the damping, N s/m.
    pub c_min_ns_per_m: f64,
    /// Scale s_i of each parameter (its unit).
    pub scale: Vec<f64>,
    /// Σ F² of the measured force, N²: the cost is SSE / Σ F² (dimensionless, order 1e-2).
    pub norm_n2: f64,
    /// Whether θ ends with the thickness factor κ (element L = κ × measured L), and its upper
    /// bound: κ = 1 + (κ_max − 1) θ²/(1 + θ²) stays in [1, κ_max).
    pub fit_thickness_factor: bool,
    pub thickness_factor_max: f64,
}

impl<'a> PopulationProblem<'a> {
    /// The problem for `model` on `frames`, scaled around the parameters `p0`.
    pub fn new(
        model: Model,
        frames: &'a [Frame],
        c_min_ns_per_m: f64,
        p0: &[f64],
        thickness_factor_max: Option<f64>,
    ) -> Self {
        let n = model.parameter_count();
        let scale = (0..n)
            .map(|i| {
                if i == n - 1 {
                    c_min_ns_per_m.max(1.0)
                } else if Some(i) == model.exponent_index() {
                    1.0
                } else {
                    p0[i].abs().max(1.0)
                }
            })
            .collect();
        let norm_n2 = frames.iter().map(|f| f.force_n * f.force_n).sum::<f64>().max(1.0);
        PopulationProblem {
            model,
            frames,
            c_min_ns_per_m,
            scale,
            norm_n2,
            fit_thickness_factor: thickness_factor_max.is_some(),
            thickness_factor_max: thickness_factor_max.unwrap_or(1.0),
        }
    }

    /// The thickness factor κ of θ (1 when it is not fitted).
    pub fn kappa(&self, theta: &[f64]) -> f64 {
        if self.fit_thickness_factor {
            let t2 = theta[self.scale.len()].powi(2);
            1.0 + (self.thickness_factor_max - 1.0) * t2 / (1.0 + t2)
        } else {
            1.0
        }
    }

    /// Physical parameters of θ.
    pub fn params(&self, theta: &[f64]) -> Vec<f64> {
        let n = self.scale.len();
        theta[..n]
            .iter()
            .zip(&self.scale)
            .enumerate()
            .map(|(i, (t, s))| {
                if i == n - 1 {
                    self.c_min_ns_per_m + s * t * t
                } else {
                    s * t
                }
            })
            .collect()
    }

    /// θ of physical parameters and κ (c below the bound is put on it).
    pub fn theta(&self, p: &[f64], kappa: f64) -> Vec<f64> {
        let n = p.len();
        let mut theta: Vec<f64> = p
            .iter()
            .zip(&self.scale)
            .enumerate()
            .map(|(i, (v, s))| {
                if i == n - 1 {
                    ((v - self.c_min_ns_per_m).max(0.0) / s).sqrt()
                } else {
                    v / s
                }
            })
            .collect();
        if self.fit_thickness_factor {
            // inverse of κ(θ), κ clamped inside [1, κ_max)
            let u = ((kappa - 1.0) / (self.thickness_factor_max - 1.0)).clamp(0.0, 0.999);
            theta.push((u / (1.0 - u)).sqrt());
        }
        theta
    }

    /// (cost, ∂cost/∂θ) at θ.
    fn evaluate(&self, theta: &[f64], with_gradient: bool) -> (f64, Vec<f64>) {
        let p = self.params(theta);
        let kappa = self.kappa(theta);
        let n = p.len();
        let with_kappa = with_gradient && self.fit_thickness_factor;
        let map = self.model.gradient_map();
        let width = self.model.spring(&p).parameter_count() + 1;
        let partials: Vec<(f64, Vec<f64>)> = self
            .frames
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut g_contact = vec![0.0; width];
                let mut kv = self.model.contact(&p, 1.0);
                let mut sum = 0.0;
                let mut grad = vec![0.0; n + 1];
                for f in chunk {
                    let pred = f.predicted_n(&mut kv, kappa, with_gradient.then_some(&mut g_contact[..]));
                    let r = f.force_n - pred;
                    sum += r * r;
                    if with_gradient {
                        // ∂r/∂p = −∂pred/∂p = +∂F_element/∂p
                        for (gi, &m) in grad.iter_mut().zip(map) {
                            *gi += 2.0 * r * g_contact[m];
                        }
                    }
                    if with_kappa {
                        // ∂r/∂κ = +∂F_element/∂κ = ∂F/∂L · L_measured (kv holds L = κ L_measured)
                        let d_l = kv.thickness_derivative(f.stretch * f.undeformed_thickness_m, f.rate_m_s);
                        grad[n] += 2.0 * r * d_l * f.undeformed_thickness_m;
                    }
                }
                (sum, grad)
            })
            .collect();
        let mut cost = 0.0;
        let mut grad_p = vec![0.0; n + 1];
        for (s, g) in partials {
            cost += s;
            grad_p.iter_mut().zip(g).for_each(|(a, b)| *a += b);
        }
        // chain rule to θ
        let mut grad_theta: Vec<f64> = (0..n)
            .map(|i| {
                let dp = if i == n - 1 {
                    2.0 * self.scale[i] * theta[i]
                } else {
                    self.scale[i]
                };
                grad_p[i] * dp / self.norm_n2
            })
            .collect();
        if self.fit_thickness_factor {
            let t = theta[n];
            let dk = (self.thickness_factor_max - 1.0) * 2.0 * t / (1.0 + t * t).powi(2);
            grad_theta.push(grad_p[n] * dk / self.norm_n2);
        }
        (cost / self.norm_n2, grad_theta)
    }
}

impl CostFunction for PopulationProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    /// A non-finite cost stops the solver with an error (a line search would chase it forever).
    fn cost(&self, theta: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let c = self.evaluate(theta, false).0;
        finite(c, "cost").map(|_| c)
    }
}

impl Gradient for PopulationProblem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, theta: &Vec<f64>) -> Result<Vec<f64>, argmin::core::Error> {
        let g = self.evaluate(theta, true).1;
        g.iter().try_for_each(|v| finite(*v, "gradient")).map(|_| g)
    }
}

/// `Ok` for a finite `value`; the solver's error naming `what` otherwise.
fn finite(value: f64, what: &str) -> Result<(), argmin::core::Error> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(argmin::core::Error::msg(format!(
            "non-finite {what} ({value}): the data or the parameters leave the model's domain"
        )))
    }
}

/// Settings of the population fit (`[fit_buttocks]` of the experiment).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Lower bound of the damping coefficient, N s/m (section 4.2.2: 371 N s/m, refs [72], [134]).
    pub damping_min_ns_per_m: f64,
    /// Starting exponents α of the third-order Ogden model, one L-BFGS run each.
    pub ogden_alpha_starts: Vec<f64>,
    /// L-BFGS iteration cap per start.
    pub max_iterations: u64,
    /// Wall-clock budget per start, s (checked between iterations; a start that runs out reports
    /// the timeout and is not converged).
    #[serde(default = "default_max_seconds")]
    pub max_seconds: f64,
    /// L-BFGS stops when the relative cost changes by less than this between iterations.
    pub cost_tolerance: f64,
    /// ... or when the gradient norm of the relative cost falls below this.
    pub gradient_tolerance: f64,
    /// L-BFGS memory (pairs kept).
    pub memory: usize,
    /// Fit one population factor κ on the measured L as well (element L = κ × L at contact loss).
    /// `false` is the thesis exactly (eq 4.2 L), the default; the experiment's `[departures]
    /// thickness_factor = "fitted_kappa"` sets it.
    #[serde(skip)]
    pub fit_thickness_factor: bool,
    /// Upper bound of κ (dimensionless; the lower bound is 1: the contact cannot outlast the
    /// element's undeformed thickness).
    pub thickness_factor_max: f64,
}

fn default_max_seconds() -> f64 {
    300.0
}

impl FitSettings {
    fn thickness_factor_max(&self) -> Option<f64> {
        self.fit_thickness_factor.then_some(self.thickness_factor_max)
    }
}

/// One L-BFGS run.
#[derive(Debug, Clone, PartialEq)]
pub struct StartReport {
    /// Starting parameters (model order, physical units).
    pub initial: Vec<f64>,
    /// Parameters at the end of the run.
    pub params: Vec<f64>,
    /// SSE at the end, N².
    pub sse_n2: f64,
    pub iterations: u64,
    /// argmin's termination reason.
    pub termination: String,
    /// Whether the solver met its tolerance (not the iteration cap or a failed line search).
    pub converged: bool,
    /// The thickness factor κ at the end (1 when not fitted), dimensionless.
    pub thickness_factor: f64,
}

/// A fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFit {
    pub model: Model,
    /// Parameters of the best start (model order, physical units).
    pub params: Vec<f64>,
    /// Σ over all frames of the squared error, N² (eq 4.11).
    pub sse_n2: f64,
    /// √(SSE / frames), N.
    pub rmse_n: f64,
    pub frames: usize,
    /// Every start, in the order run.
    pub starts: Vec<StartReport>,
    /// Index of the kept start in `starts`.
    pub best_start: usize,
    /// Thickness factor κ of the best start (element L = κ × measured L; 1 when not fitted).
    pub thickness_factor: f64,
}

/// Linear least squares of the parameters that enter the unclamped element linearly (all but α,
/// which is held at `alpha`), with c put on its bound when it would fall below. The start of L-BFGS.
fn linear_start(model: Model, frames: &[Frame], alpha: f64, c_min: f64) -> Vec<f64> {
    let n = model.parameter_count();
    let linear: Vec<usize> = (0..n).filter(|&i| Some(i) != model.exponent_index()).collect();
    let mut unit = vec![1.0; n];
    if let Some(a) = model.exponent_index() {
        unit[a] = alpha;
    }
    let map = model.gradient_map();
    let width = model.spring(&unit).parameter_count() + 1;
    let contact: Vec<&Frame> = frames.iter().filter(|f| f.stretch < 1.0).collect();
    // columns: ∂F_element/∂p_j for the linear parameters (exactly the basis functions), target −F_body
    let mut g = vec![0.0; width];
    let rows: Vec<(Vec<f64>, f64)> = contact
        .iter()
        .map(|f| {
            let kv = model.contact(&unit, f.undeformed_thickness_m);
            kv.spring
                .force_gradient(f.stretch, f.undeformed_thickness_m, &mut g[..width - 1]);
            g[width - 1] = f.rate_m_s;
            (linear.iter().map(|&j| g[map[j]]).collect(), -f.force_n)
        })
        .collect();
    // least squares of the columns `cols` with c held at `c_fixed` (0: c is among the columns)
    let solve = |cols: &[usize], c_fixed: f64| -> Vec<f64> {
        let a = DMatrix::from_fn(rows.len(), cols.len(), |r, c| rows[r].0[cols[c]]);
        let y = DVector::from_iterator(rows.len(), rows.iter().map(|(x, t)| t - c_fixed * x[x.len() - 1]));
        a.svd(true, true)
            .solve(&y, 1e-12)
            .map(|v| v.iter().copied().collect())
            .unwrap_or_else(|_| vec![0.0; cols.len()])
    };
    let all: Vec<usize> = (0..linear.len()).collect();
    let mut sol = solve(&all, 0.0);
    if sol[sol.len() - 1] < c_min {
        let springs: Vec<usize> = (0..linear.len() - 1).collect();
        sol = solve(&springs, c_min);
        sol.push(c_min);
    }
    let mut p = unit;
    for (k, &j) in linear.iter().enumerate() {
        p[j] = sol[k];
    }
    p
}

fn run_start(model: Model, frames: &[Frame], initial: Vec<f64>, s: &FitSettings) -> StartReport {
    let problem = PopulationProblem::new(
        model,
        frames,
        s.damping_min_ns_per_m,
        &initial,
        s.thickness_factor_max(),
    );
    // κ = 1 (θ_κ = 0) is a stationary point as well: start inside
    let mut theta0 = problem.theta(&initial, 1.0 + 0.25 * (s.thickness_factor_max - 1.0));
    // θ_c = 0 is a stationary point of the reparameterisation: start just inside the bound
    let c_index = initial.len() - 1;
    theta0[c_index] = theta0[c_index].max(0.1);
    let start_params = problem.params(&theta0);
    let start_kappa = problem.kappa(&theta0);
    let failed = |why: String| StartReport {
        initial: start_params.clone(),
        params: start_params.clone(),
        sse_n2: sse_n2(model, &start_params, start_kappa, frames),
        iterations: 0,
        termination: why,
        converged: false,
        thickness_factor: start_kappa,
    };
    let solver = match MoreThuenteLineSearch::new()
        .with_c(1e-4, 0.9)
        .and_then(|ls| LBFGS::new(ls, s.memory).with_tolerance_cost(s.cost_tolerance))
        .and_then(|l| l.with_tolerance_grad(s.gradient_tolerance))
    {
        Ok(solver) => solver,
        Err(e) => return failed(format!("solver settings: {e}")),
    };
    let result = Executor::new(problem.clone(), solver)
        .configure(|st| st.param(theta0.clone()).max_iters(s.max_iterations))
        .timeout(std::time::Duration::from_secs_f64(s.max_seconds.max(0.0)))
        .run();
    match result {
        Ok(res) => {
            let st = res.state();
            let theta = st.get_best_param().cloned().unwrap_or(theta0);
            let params = problem.params(&theta);
            let kappa = problem.kappa(&theta);
            let reason = st.get_termination_reason();
            StartReport {
                initial: start_params,
                sse_n2: sse_n2(model, &params, kappa, frames),
                thickness_factor: kappa,
                params,
                iterations: st.get_iter(),
                termination: reason.map_or_else(|| "not terminated".into(), |r| r.text().to_string()),
                converged: matches!(reason, Some(TerminationReason::SolverConverged)),
            }
        }
        Err(e) => failed(format!("solver error: {e}")),
    }
}

/// Fit `model` to `frames` (all accepted trials pooled, eq 4.11): a linear least-squares start, then
/// L-BFGS; the Ogden model from every α of `settings.ogden_alpha_starts`, the best kept.
///
/// ```
/// use sts_lab::contact::fit::{fit_model, predict, FitSettings, Frame, Model};
/// // frames made by a known neo-Hookean element, no noise: the fit returns it
/// let frames: Vec<Frame> = (0..200).map(|i| {
///     let t = i as f64 / 200.0;
///     let stretch = 0.5 + 0.45 * t;
///     let rate_m_s = 0.02 * (1.0 + t);
///     Frame { stretch, rate_m_s, undeformed_thickness_m: 0.08, force_n: 0.0 }
/// }).collect();
/// let truth = [60.0, 500.0];
/// let forces = predict(Model::NeoHookean, &truth, 1.0, &frames);
/// let frames: Vec<Frame> = frames.iter().zip(forces).map(|(f, force_n)| Frame { force_n, ..*f }).collect();
/// let s = FitSettings { damping_min_ns_per_m: 371.0, ogden_alpha_starts: vec![], max_iterations: 200, max_seconds: 60.0,
///     cost_tolerance: 1e-16, gradient_tolerance: 1e-12, memory: 7, fit_thickness_factor: false,
///     thickness_factor_max: 1.25 };
/// let fit = fit_model(Model::NeoHookean, &frames, &s);
/// assert!((fit.params[0] - 60.0).abs() < 1e-4 && (fit.params[1] - 500.0).abs() < 1e-2);
/// ```
pub fn fit_model(model: Model, frames: &[Frame], settings: &FitSettings) -> ModelFit {
    let c_min = settings.damping_min_ns_per_m;
    let alphas: Vec<f64> = match model.exponent_index() {
        Some(_) => settings.ogden_alpha_starts.clone(),
        None => vec![0.0],
    };
    let starts: Vec<StartReport> = alphas
        .par_iter()
        .map(|&a| run_start(model, frames, linear_start(model, frames, a, c_min), settings))
        .collect();
    best_of(model, frames, starts)
}

/// One L-BFGS run of `model` on `frames` from the parameters `start` (model order, physical units):
/// a refit near a known optimum, as the bootstrap runs it.
pub fn refit(model: Model, frames: &[Frame], start: &[f64], settings: &FitSettings) -> ModelFit {
    best_of(model, frames, vec![run_start(model, frames, start.to_vec(), settings)])
}

/// The fit that keeps the start of lowest SSE.
fn best_of(model: Model, frames: &[Frame], starts: Vec<StartReport>) -> ModelFit {
    let best_start = (0..starts.len())
        .min_by(|&i, &j| starts[i].sse_n2.total_cmp(&starts[j].sse_n2))
        .unwrap_or(0);
    let (params, sse, kappa) = starts.get(best_start).map_or((vec![], f64::NAN, 1.0), |s| {
        (s.params.clone(), s.sse_n2, s.thickness_factor)
    });
    ModelFit {
        model,
        params,
        sse_n2: sse,
        rmse_n: (sse / frames.len().max(1) as f64).sqrt(),
        frames: frames.len(),
        starts,
        best_start,
        thickness_factor: kappa,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> FitSettings {
        FitSettings {
            damping_min_ns_per_m: 371.0,
            ogden_alpha_starts: vec![-3.0, -0.7, 1.0, 4.0],
            max_iterations: 500,
            max_seconds: 60.0,
            cost_tolerance: 1e-16,
            gradient_tolerance: 1e-12,
            memory: 7,
            fit_thickness_factor: false,
            thickness_factor_max: 1.25,
        }
    }

    /// A loading-unloading history: λ from 1 down to 0.45 and back, with its rate.
    fn history(model: Model, p: &[f64]) -> Vec<Frame> {
        let l0 = 0.08;
        let frames: Vec<Frame> = (0..400)
            .map(|i| {
                let t = i as f64 / 400.0 * std::f64::consts::TAU;
                let stretch = 0.725 + 0.275 * t.cos();
                let rate_m_s = -0.275 * t.sin() * l0 * 2.0; // d/dt of λ L at 2 rad/s
                Frame {
                    stretch,
                    rate_m_s,
                    undeformed_thickness_m: l0,
                    force_n: 0.0,
                }
            })
            .collect();
        let f = predict(model, p, 1.0, &frames);
        frames
            .iter()
            .zip(f)
            .map(|(fr, force_n)| Frame { force_n, ..*fr })
            .collect()
    }

    #[test]
    fn recovers_planted_mooney_rivlin_with_damping_above_the_bound() {
        let truth = [213.0, 34.0, 900.0];
        let frames = history(Model::MooneyRivlin, &truth);
        let fit = fit_model(Model::MooneyRivlin, &frames, &settings());
        for (got, want) in fit.params.iter().zip(truth) {
            assert!((got - want).abs() < 1e-4 * want, "{:?}", fit.params);
        }
        assert!(fit.rmse_n < 1e-3);
    }

    /// True damping below the bound: the fit sits on the bound, never under it.
    #[test]
    fn damping_bound_holds() {
        let frames = history(Model::MooneyRivlin, &[213.0, 34.0, 100.0]);
        let fit = fit_model(Model::MooneyRivlin, &frames, &settings());
        let c = fit.params[2];
        assert!((371.0..371.5).contains(&c), "c = {c}");
        for s in &fit.starts {
            assert!(s.params[2] >= 371.0);
        }
    }

    /// L measured 8 % short of the element's (as at contact loss with the elastogap): the fitted κ
    /// puts it back and the planted parameters come out.
    #[test]
    fn thickness_factor_recovers_a_short_measured_l() {
        let truth = [213.0, 34.0, 500.0];
        let frames: Vec<Frame> = history(Model::MooneyRivlin, &truth)
            .into_iter()
            .map(|f| Frame {
                stretch: f.stretch / 0.92,                               // l over the short L
                undeformed_thickness_m: 0.92 * f.undeformed_thickness_m, // measured L
                ..f
            })
            .collect();
        let s = FitSettings {
            fit_thickness_factor: true,
            ..settings()
        };
        let fit = fit_model(Model::MooneyRivlin, &frames, &s);
        assert!(
            (fit.thickness_factor - 1.0 / 0.92).abs() < 1e-4,
            "κ {}",
            fit.thickness_factor
        );
        for (got, want) in fit.params.iter().zip(truth) {
            assert!((got - want).abs() < 1e-3 * want, "{:?}", fit.params);
        }
    }

    /// Data whose element L is the measured L (κ = 1): fitting κ as well returns κ = 1 within 2 %
    /// and the planted parameters within 5 %, so κ and μ are separately identifiable here.
    #[test]
    fn thickness_factor_on_data_with_kappa_one() {
        let truth = [180.0, 45.0, 500.0];
        let frames = history(Model::MooneyRivlin, &truth);
        let s = FitSettings {
            fit_thickness_factor: true,
            ..settings()
        };
        let fit = fit_model(Model::MooneyRivlin, &frames, &s);
        assert!((fit.thickness_factor - 1.0).abs() < 0.02, "κ {}", fit.thickness_factor);
        for (got, want) in fit.params.iter().zip(truth) {
            assert!((got - want).abs() < 0.05 * want, "{:?}", fit.params);
        }
    }

    #[test]
    fn ogden_starts_keep_the_best() {
        let truth = [2090.0, 94.0, 7650.0, -0.7, 815.0]; // Table 4.1
        let frames = history(Model::Ogden, &truth);
        let fit = fit_model(Model::Ogden, &frames, &settings());
        assert_eq!(fit.starts.len(), 4);
        let best = fit.starts.iter().map(|s| s.sse_n2).fold(f64::INFINITY, f64::min);
        assert_eq!(fit.sse_n2, best);
        assert!(fit.rmse_n < 0.5, "rmse {} N, {:?}", fit.rmse_n, fit.params);
    }

    /// The analytic gradient of the scaled cost against central differences.
    #[test]
    fn problem_gradient_matches_finite_differences() {
        let p = [2090.0, 94.0, 7650.0, -0.7, 815.0];
        let frames = history(Model::Ogden, &[2000.0, 100.0, 7000.0, -0.8, 700.0]);
        let prob = PopulationProblem::new(Model::Ogden, &frames, 371.0, &p, Some(1.25));
        let theta = prob.theta(&p, 1.05);
        let (_, g) = prob.evaluate(&theta, true);
        for i in 0..theta.len() {
            let h = 1e-6;
            let (mut a, mut b) = (theta.clone(), theta.clone());
            a[i] += h;
            b[i] -= h;
            let fd = (prob.evaluate(&a, false).0 - prob.evaluate(&b, false).0) / (2.0 * h);
            assert!((fd - g[i]).abs() < 1e-5 * fd.abs().max(1e-6), "θ{i}: {fd} vs {}", g[i]);
        }
    }
}
