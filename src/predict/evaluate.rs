//! One candidate motion through the model (section 3.2.2): paths -> inverse kinematics -> buttocks
//! and friction forces at the ITs -> inverse dynamics -> passive and active joint moments -> foot
//! feasibility -> the cost terms of eqs 3.14-3.16 (with muscles: eq 5.12's force sharing at every
//! sample and the cost of eq 5.13), integrated by the trapezoidal rule.

use super::PredictModel;
use crate::body::feasibility::FootCheck;
use crate::body::inverse_dynamics::{ChainState, HatForce};
use crate::body::{chain_ik, rotate_forward, Vec2};
use crate::motion::Path;
use crate::muscles::sharing::SharingProblem;
use crate::muscles::MuscleState;
use crate::numeric::Real;
use rayon::prelude::*;

/// The model at one time sample. Joint moments are per leg (N m, ankle dorsiflexion, knee flexion,
/// hip flexion positive: the joint-angle convention of docs/data-contract.md). Its quantities are
/// any [`Real`]: `f64`, or dual numbers that carry their derivatives with respect to the path
/// values (the muscle state is of the values alone).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample<T = f64> {
    pub t_s: f64,
    /// Commanded hip (X, Y) relative to the ankle, m, and HAT inclination, rad.
    pub hip_cmd_m: Vec2<T>,
    pub hat_cmd_rad: T,
    /// Segment angles and derivatives (leg, thigh, HAT).
    pub state: ChainState<T>,
    /// Hip reached (equals the command inside the workspace), m from the ankle.
    pub hip_m: Vec2<T>,
    pub net_nm: [T; 3],
    pub passive_nm: [T; 3],
    pub active_nm: [T; 3],
    /// Buttocks-chair force on the body (friction X, normal Y), N, at the mean IT point `it_m`.
    pub seat_force_n: Vec2<T>,
    pub it_m: Vec2<T>,
    /// The leg's loads on both feet at the ankles (A_X, A_Y N; A_M N m).
    pub ankle_force_n: Vec2<T>,
    pub ankle_moment_nm: T,
    pub feet: FootCheck<T>,
    /// error_h (m), error_t (m), error_l (N), error_s (N): eqs 3.4, 3.1, 3.2, 3.3.
    pub errors: [T; 4],
    /// With muscles: eq 5.12's forces for the active moments of one leg.
    pub muscles: Option<MuscleState>,
}

/// A candidate motion evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub samples: Vec<Sample>,
    /// eq 3.15 on the moments of [`PredictModel::effort`] (by default the active ones of one leg),
    /// N² m² s.
    pub cost_torque: f64,
    /// eq 3.14.
    pub cost_error: f64,
    /// eq 5.12 (0 without muscles).
    pub cost_muscles: f64,
    /// eq 3.16 (eq 5.13 with muscles).
    pub cost: f64,
    /// Residuals whose squares sum to cost_error: √(W_e w) · error_e, per [`Run`] (w its summed
    /// weight) and error.
    pub error_residuals: Vec<f64>,
}

impl Evaluation {
    /// Seat-off: the first sample without seat force (`None` when the seat carries load throughout).
    pub fn seat_off(&self) -> Option<&Sample> {
        self.samples.iter().find(|s| s.seat_force_n[1] == 0.0)
    }
}

/// Trapezoidal weights (s) of `n` + 1 samples `dt_s` apart: ∫ f dt ≈ Σ w_k f_k.
fn trapezoid_weights(n: usize, dt_s: f64) -> impl Iterator<Item = f64> {
    (0..=n).map(move |k| if k == 0 || k == n { 0.5 * dt_s } else { dt_s })
}

/// A path's value with its first and second time derivatives (unit, unit/s, unit/s²).
pub type PathValue<T = f64> = (T, T, T);

/// The model at time `t_s` for the path values `v` (hip X and Y in m, HAT inclination in rad, each
/// with its time derivatives).
pub fn sample(model: &PredictModel, v: [PathValue; 3], t_s: f64) -> Sample {
    sample_with(model, v, t_s, None)
}

/// The chain's inverse kinematics for the path values `v`: segment angles from the positions
/// alone, their rates from the velocities and accelerations too.
pub fn chain_state<T: Real>(model: &PredictModel, v: [PathValue<T>; 3]) -> ChainState<T> {
    let [(x, dx, ddx), (y, dy, ddy), hat] = v;
    let c = &model.chain;
    chain_ik(
        [[x, y], [dx, dy], [ddx, ddy]],
        [hat.0, hat.1, hat.2],
        c.leg.length_m,
        c.thigh.length_m,
    )
    .0
}

/// [`sample`] for path values of any [`Real`], with eq 5.12 on the force-sharing `problem` when
/// given (it must be the one at this sample's joint angles).
pub fn sample_with<T: Real>(
    model: &PredictModel,
    v: [PathValue<T>; 3],
    t_s: f64,
    problem: Option<&SharingProblem>,
) -> Sample<T> {
    let [(x, _, _), (y, _, _), hat] = v;
    let c = &model.chain;
    let state = chain_state(model, v);
    let error_h = crate::body::feasibility::error_h(x, y, c.leg.length_m, c.thigh.length_m - model.reach_margin_m);
    let kin = c.kinematics(&state);
    // the ITs ride on the HAT: position and velocity
    let r = rotate_forward(model.it_in_hat_m, state.phi[2]);
    let it = [kin.hip[0] + r[0], kin.hip[1] + r[1]];
    let w = state.dphi[2]; // d/dt of rotate_forward(r0, φ) = φ' (r_y, −r_x)
    let it_vel = [kin.hip_vel[0] + w * r[1], kin.hip_vel[1] - w * r[0]];
    // tissue thickness above the seat (the ankle is foot.ankle_height_m above the floor)
    let l = it[1] + model.foot.ankle_height_m - model.chair_height_m;
    let normal = -model.buttocks.force_n(l, it_vel[1]);
    let friction = normal * -model.seat_friction * (it_vel[0] / model.seat_friction_velocity_m_s).tanh();
    let seat = [friction, normal];
    let loads = c.inverse_dynamics_of(
        &state,
        &kin,
        &[HatForce {
            force_n: seat,
            point_m: it,
        }],
    );
    let elastic = model.passive.elastic_nm(state.joints());
    let damping = model.passive.damping_nm(state.joint_rates());
    let net = [loads.ankle_nm / 2.0, loads.knee_nm / 2.0, loads.hip_nm / 2.0];
    let passive: [T; 3] = std::array::from_fn(|i| elastic[i] + damping[i]);
    let active = std::array::from_fn(|i| net[i] - passive[i]);
    let feet = model
        .foot
        .check(loads.ankle_force_n[0], loads.ankle_force_n[1], loads.ankle_moment_nm);
    Sample {
        t_s,
        hip_cmd_m: [x, y],
        hat_cmd_rad: hat.0,
        state,
        hip_m: kin.hip,
        net_nm: net,
        passive_nm: passive,
        active_nm: active,
        seat_force_n: seat,
        it_m: it,
        ankle_force_n: loads.ankle_force_n,
        ankle_moment_nm: loads.ankle_moment_nm,
        errors: [error_h, feet.error_t, feet.error_l, feet.error_s],
        feet,
        muscles: model.muscles.as_ref().map(|m| {
            let active = active.map(|q| q.re());
            match problem {
                Some(p) => m.state_in(p, active),
                None => m.state(state.joints().re(), active),
            }
        }),
    }
}

/// Most objective terms of one sample: three joint moments, then with muscles three moment
/// mismatches and ten stresses.
pub const MAX_OBJECTIVE: usize = 16;

/// A sample's objective terms before the quadrature weight, whose squares are the integrands of
/// eq 3.15 (the moments of [`PredictModel::effort`], N m) and, with muscles, eq 5.12 (√w_m (Jᵀ F − Q), N m, and √w_m ρ F/PCSA),
/// with how many there are (3 or 16).
/// The muscle terms are of the values alone (constants of a dual-numbered sample).
pub fn objective_terms<T: Real>(model: &PredictModel, s: &Sample<T>) -> ([T; MAX_OBJECTIVE], usize) {
    let n = objective_len(model);
    let mut t = [T::zero(); MAX_OBJECTIVE];
    t[..3].copy_from_slice(&model.effort.moments_nm(s.net_nm, s.active_nm));
    if let (Some(m), Some(state)) = (&model.muscles, &s.muscles) {
        t[3..n].copy_from_slice(&muscle_terms(m, state).map(T::from));
    }
    (t, n)
}

/// eq 5.12's terms of a muscle state before the quadrature weight: √w_m (Jᵀ F − Q) (N m), then
/// √w_m ρ F/PCSA (N/cm²).
fn muscle_terms(m: &crate::muscles::Musculature, state: &MuscleState) -> [f64; MAX_OBJECTIVE - 3] {
    let root = m.w_m.sqrt();
    std::array::from_fn(|i| match i {
        _ if i < 3 => root * state.mismatch_nm[i],
        _ => root * m.rho * state.stress_n_per_cm2[i - 3],
    })
}

/// How many objective terms a sample of `model` has: 3 torque-driven, 16 with muscles.
pub fn objective_len(model: &PredictModel) -> usize {
    if model.muscles.is_some() {
        MAX_OBJECTIVE
    } else {
        3
    }
}

/// The cost quadrature of a `window_s` (s) window at the model's time step: sample times (s) and
/// their trapezoidal weights (s).
pub fn grid(model: &PredictModel, window_s: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (window_s / model.dt_s).round() as usize;
    let times = (0..=n).map(|k| window_s * k as f64 / n as f64).collect();
    (times, trapezoid_weights(n, window_s / n as f64).collect())
}

/// A run of consecutive grid samples with equal path values (quiet sitting or standing; a single
/// sample while the body moves): one sample stands for all of them, with their summed weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Index of the run's first sample.
    pub first: usize,
    /// How many samples it holds.
    pub len: usize,
    /// Their summed trapezoidal weight, s.
    pub weight_s: f64,
}

/// Whether sample `k` has the path values of sample `k` − 1.
fn repeats(values: &[Vec<PathValue>; 3], k: usize) -> bool {
    k > 0 && values.iter().all(|v| v[k] == v[k - 1])
}

/// The runs of the path `values` (per path, at each sample) with the samples' `weights_s` (s).
///
/// ```
/// use sts_lab::predict::evaluate::runs;
/// let still = vec![(1.0, 0.0, 0.0); 3];
/// let moving = vec![(1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.5, 1.0, 0.0)];
/// let r = runs(&[still.clone(), still, moving], &[0.5, 1.0, 0.5]);
/// assert_eq!((r.len(), r[0].len, r[0].weight_s, r[1].first), (2, 2, 1.5, 2));
/// ```
pub fn runs(values: &[Vec<PathValue>; 3], weights_s: &[f64]) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    for (k, &w) in weights_s.iter().enumerate() {
        match out.last_mut() {
            Some(run) if repeats(values, k) => {
                run.len += 1;
                run.weight_s += w;
            }
            _ => out.push(Run {
                first: k,
                len: 1,
                weight_s: w,
            }),
        }
    }
    out
}

/// The path values of sample `k`.
pub fn values_of(values: &[Vec<PathValue>; 3], k: usize) -> [PathValue; 3] {
    values.each_ref().map(|v| v[k])
}

/// The samples of the paths at `times` (s, ascending). Consecutive samples with the same path
/// values (quiet sitting and standing) are computed once.
pub fn samples_at(model: &PredictModel, paths: &[Path; 3], times: &[f64]) -> Vec<Sample> {
    let values = paths.each_ref().map(|p| p.values_at(times));
    let runs = runs(&values, &vec![0.0; times.len()]);
    samples_of(model, &values, times, &runs)
}

/// The samples at `times` (s) of the path `values` there: each of the `runs` computed once (in
/// parallel, in a fixed order), its sample repeated at the run's other times.
fn samples_of(model: &PredictModel, values: &[Vec<PathValue>; 3], times: &[f64], runs: &[Run]) -> Vec<Sample> {
    let computed: Vec<Sample> = runs
        .par_iter()
        .map(|run| sample(model, values_of(values, run.first), times[run.first]))
        .collect();
    let mut samples = Vec::with_capacity(times.len());
    for (run, s) in runs.iter().zip(computed) {
        let last = run.first + run.len - 1;
        samples.extend((run.first..last).map(|k| Sample {
            t_s: times[k],
            ..s.clone()
        }));
        samples.push(Sample { t_s: times[last], ..s });
    }
    samples
}

/// Evaluate the paths over their window at the model's time step. Each [`Run`] of samples is
/// computed once and contributes one residual row per term, weighted by the run's summed weight.
pub fn evaluate(model: &PredictModel, paths: &[Path; 3]) -> Evaluation {
    let (times, weights) = grid(model, paths[0].window.window_s);
    let values = paths.each_ref().map(|p| p.values_at(&times));
    let runs = runs(&values, &weights);
    let samples = samples_of(model, &values, &times, &runs);
    let w = model.weights;
    let scales = [w.hip, w.tip, w.lift, w.slip].map(f64::sqrt);
    let mut error_residuals = Vec::new();
    let (mut cost_torque, mut cost_muscles) = (0.0, 0.0);
    for run in &runs {
        let s = &samples[run.first];
        let (wk, root) = (run.weight_s, run.weight_s.sqrt());
        let (terms, n) = objective_terms(model, s);
        cost_torque += wk * terms[..3].iter().map(|m| m * m).sum::<f64>(); // eq 3.15, trapezoidal rule
        cost_muscles += wk * terms[3..n].iter().map(|m| m * m).sum::<f64>(); // eq 5.12
        error_residuals.extend(s.errors.iter().zip(&scales).map(|(e, w)| root * w * e));
    }
    let cost_error = error_residuals.iter().map(|v| v * v).sum::<f64>(); // eq 3.14, trapezoidal rule
    Evaluation {
        samples,
        cost_torque,
        cost_error,
        cost_muscles,
        cost: cost_torque + cost_muscles + cost_error, // eq 3.16 / 5.13
        error_residuals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Spring;
    use crate::motion::Window;

    fn model() -> PredictModel {
        PredictModel::thesis(
            0.46,
            Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 34.0,
            },
            371.0,
            1.0,
            1.3e3,
        )
        .unwrap()
    }

    /// Evaluate a motionless upright body with the hip `above_reach_m` above full reach.
    fn upright(m: &PredictModel, above_reach_m: f64) -> Evaluation {
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let constant = |v: f64| Path::initial(w, v, v, 1.5, 2.5);
        let reach = m.chain.leg.length_m + m.chain.thigh.length_m;
        evaluate(m, &[constant(0.0), constant(reach + above_reach_m), constant(0.0)])
    }

    /// Standing still, straight and upright (the hip exactly at reach above the ankle, HAT vertical):
    /// every CoM is above the ankle, so the net moments vanish and the active moments cancel the
    /// passive ones at zero joint angles, Riener & Edrich's neutral values (reference spot values):
    /// ankle −6.387 (plantarflexion 6.387 in the source's sense), knee 10.418, hip 8.582 N m. No seat
    /// contact, no errors; cost_torque = 5 s · (6.387² + 10.418² + 8.582²) = 1114.9 N² m² s.
    #[test]
    fn standing_still_costs_the_passive_moments() {
        let e = upright(&model(), 0.0);
        assert_eq!(e.samples.len(), 501);
        let s = &e.samples[250];
        assert!(s.net_nm.iter().all(|v| v.abs() < 1e-9), "{:?}", s.net_nm);
        assert_eq!(s.seat_force_n, [0.0, 0.0]);
        assert!((s.active_nm[0] - 6.387).abs() < 2e-3 && (s.active_nm[1] + 10.418).abs() < 2e-3);
        assert!(e.cost_error < 1e-20, "{}", e.cost_error); // error_h of rounding only
        let want = 5.0 * (6.387f64.powi(2) + 10.418f64.powi(2) + 8.582f64.powi(2));
        assert!((e.cost_torque - want).abs() < 0.05 * 5.0, "{} vs {want}", e.cost_torque);
    }

    /// Standing still with muscles: the muscles can hold the passive moments (eq 5.9 solvable, by
    /// clarabel), eq 5.12's forces reproduce them to the ρ-sized mismatch, and cost_muscles is
    /// w_m · 5 s · ρ² Σ (F/PCSA)² of eq 5.9's forces (the mismatch term vanishing); eq 5.13 adds it.
    #[test]
    fn standing_still_with_muscles_costs_their_stresses() {
        let m = model().with_muscles().unwrap();
        let e = upright(&m, 0.0);
        let s = &e.samples[250];
        let mus = m.muscles.as_ref().unwrap();
        let exact = mus.problem(s.state.joints()).exact(&s.active_nm).expect("solvable");
        let state = s.muscles.unwrap();
        assert!(
            state.mismatch_nm.iter().all(|v| v.abs() < 1e-3),
            "{:?}",
            state.mismatch_nm
        );
        let p = mus.problem(s.state.joints());
        let want = mus.w_m * 5.0 * mus.rho.powi(2) * p.stress_sq(&exact);
        assert!(
            (e.cost_muscles - want).abs() < 0.01 * want,
            "{} vs {want}",
            e.cost_muscles
        );
        // every force within its bounds, the 5 % floor included
        for (f, (lo, hi)) in state.forces_n.iter().zip(p.f_min_n.iter().zip(&p.f_max_n)) {
            assert!(f >= lo && f <= hi);
        }
    }

    /// A hip commanded beyond reach costs w_h ∫ error_h² dt: 0.1 m too high for 5 s with w_h = 1 N²
    /// gives 0.05 N² m² s from the workspace term.
    #[test]
    fn beyond_reach_costs_the_workspace_error() {
        let e = upright(&model(), 0.1);
        assert!((e.samples[10].errors[0] - 0.1).abs() < 1e-12);
        assert!((e.cost_error - 0.05).abs() < 1e-9, "{}", e.cost_error);
    }

    #[test]
    fn trapezoid_is_exact_for_lines() {
        // ∫0^1 (2t + 1) dt = 2 on 11 samples
        let v = (0..=10).map(|k| 2.0 * k as f64 / 10.0 + 1.0);
        let integral: f64 = trapezoid_weights(10, 0.1).zip(v).map(|(w, f)| w * f).sum();
        assert!((integral - 2.0).abs() < 1e-12);
    }
}
