//! Parameter uncertainty of the population fit: a seeded bootstrap over participants. Each
//! resample draws as many participants as there are, with replacement, refits the model on their
//! frames from the full data's optimum, and the 2.5th and 97.5th percentiles of each parameter over
//! the resamples bound its 95 % interval.

use super::fit::{refit, FitSettings, Frame, ModelFit};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

/// The fewest participants whose bootstrap intervals are reported as reliable. With n participants
/// a resample is one of only C(2n - 1, n) multisets ([`distinct_resamples`]: 35 for 4, 126 for 5),
/// the likeliest drawn many times over, so below 5 each 2.5 % tail rests on a handful of distinct
/// refits and the interval says more about which participant was left out than about the
/// population.
pub const MIN_PARTICIPANTS: usize = 5;

/// How many distinct resamples (multisets of n draws from n participants) exist: C(2n - 1, n).
///
/// ```
/// use sts_lab::contact::bootstrap::distinct_resamples;
/// assert_eq!((distinct_resamples(1), distinct_resamples(4), distinct_resamples(5)), (1, 35, 126));
/// ```
pub fn distinct_resamples(n: usize) -> u128 {
    // C(2n - 1, n) = prod_{k=1..n} (n - 1 + k) / k, exact at every step
    (1..=n as u128).fold(1, |c, k| c * (n as u128 - 1 + k) / k)
}

/// 95 % intervals of one model's fitted parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Intervals {
    pub resamples: usize,
    /// [low, high] per parameter, model order, physical units.
    pub params: Vec<[f64; 2]>,
    /// [low, high] of the thickness factor κ.
    pub thickness_factor: [f64; 2],
}

/// Bootstrap `fit` over the participants `groups` (each participant's frames): `resamples`
/// resamples, resample `r` drawn from a ChaCha8 stream seeded with `seed + r`, so the intervals are
/// the same on every run and in any thread order.
///
/// ```
/// use sts_lab::contact::{bootstrap::bootstrap, fit::{fit_model, predict, Frame, Model, FitSettings}};
/// let s = FitSettings { damping_min_ns_per_m: 371.0, ogden_alpha_starts: vec![], max_iterations: 200, max_seconds: 60.0,
///     cost_tolerance: 1e-14, gradient_tolerance: 1e-12, memory: 7, fit_thickness_factor: false,
///     thickness_factor_max: 1.25 };
/// // three participants whose springs differ: 50, 60 and 70 kN/m
/// let groups: Vec<Vec<Frame>> = [50e3, 60e3, 70e3].iter().map(|&k| {
///     let mut f: Vec<Frame> = (0..50).map(|i| Frame { stretch: 0.5 + 0.01 * i as f64, rate_m_s: 0.0,
///         undeformed_thickness_m: 0.08, force_n: 0.0 }).collect();
///     let force = predict(Model::Linear, &[k, 500.0], 1.0, &f);
///     f.iter_mut().zip(force).for_each(|(x, y)| x.force_n = y);
///     f
/// }).collect();
/// let all: Vec<Frame> = groups.concat();
/// let fit = fit_model(Model::Linear, &all, &s);
/// let ci = bootstrap(&fit, &groups, &s, 50, 7);
/// let [lo, hi] = ci.params[0];
/// assert!(lo < fit.params[0] && fit.params[0] < hi && lo >= 49e3 && hi <= 71e3);
/// assert_eq!(ci, bootstrap(&fit, &groups, &s, 50, 7));
/// ```
pub fn bootstrap(
    fit: &ModelFit,
    groups: &[Vec<Frame>],
    settings: &FitSettings,
    resamples: usize,
    seed: u64,
) -> Intervals {
    let n = groups.len();
    let fits: Vec<(Vec<f64>, f64)> = (0..resamples)
        .into_par_iter()
        .map(|r| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(r as u64));
            let frames: Vec<Frame> = (0..n)
                .flat_map(|_| groups[rng.random_range(0..n)].iter().copied())
                .collect();
            let f = refit(fit.model, &frames, &fit.params, settings);
            (f.params, f.thickness_factor)
        })
        .collect();
    let interval = |values: Vec<f64>| -> [f64; 2] {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        [percentile(&v, 0.025), percentile(&v, 0.975)]
    };
    Intervals {
        resamples,
        params: (0..fit.params.len())
            .map(|i| interval(fits.iter().map(|f| f.0[i]).collect()))
            .collect(),
        thickness_factor: interval(fits.iter().map(|f| f.1).collect()),
    }
}

/// The `p` quantile of sorted values, linear between order statistics (Hyndman & Fan type 7, the
/// default of R and numpy); NaN when empty.
///
/// ```
/// use sts_lab::contact::bootstrap::percentile;
/// assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.25), 2.0);
/// assert_eq!(percentile(&[1.0, 2.0], 0.975), 1.975);
/// ```
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}
