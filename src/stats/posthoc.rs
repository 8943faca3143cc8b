//! Multiple comparison of Kruskal-Wallis mean ranks. The variance of a group's mean rank is the
//! tie-corrected rank variance over its size ([`KruskalWallis::rank_variance`]), as in Dunn (1964)
//! and MATLAB `multcompare` for `kruskalwallis` stats.

use super::studentized_range::{cdf_infinite_df, quantile_infinite_df};
use super::{KruskalWallis, StatsError};
use statrs::distribution::{ContinuousCDF, Normal};

/// One pair of groups under one method.
#[derive(Debug, Clone, PartialEq)]
pub struct Pairwise {
    /// Group indices, a < b.
    pub a: usize,
    pub b: usize,
    /// Mean rank of a minus mean rank of b.
    pub mean_rank_diff: f64,
    /// Simultaneous confidence interval of the difference at the method's level.
    pub lower: f64,
    pub upper: f64,
    /// Adjusted p-value.
    pub p: f64,
}

impl Pairwise {
    /// Whether the pair differs at the level the interval was built for (the interval excludes 0).
    pub fn significant(&self) -> bool {
        self.lower > 0.0 || self.upper < 0.0
    }
}

/// p-value adjustment for Dunn's z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Adjustment {
    /// p × m, m = number of pairs; intervals at α / m.
    Bonferroni,
    /// Holm's step-down: the i-th smallest p times (m − i + 1), made monotone; each interval at its
    /// step's level α / (m − i + 1).
    Holm,
}

fn check_alpha(alpha: f64) -> Result<(), StatsError> {
    if alpha > 0.0 && alpha < 1.0 {
        Ok(())
    } else {
        Err(StatsError::Alpha(alpha))
    }
}

/// (a, b, difference, standard error) for every pair a < b, in MATLAB's order.
fn pairs(kw: &KruskalWallis) -> Vec<(usize, usize, f64, f64)> {
    let v = kw.rank_variance();
    let k = kw.mean_ranks.len();
    let mut out = Vec::with_capacity(k * (k - 1) / 2);
    for a in 0..k {
        for b in a + 1..k {
            let se = (v * (1.0 / kw.n[a] as f64 + 1.0 / kw.n[b] as f64)).sqrt();
            out.push((a, b, kw.mean_ranks[a] - kw.mean_ranks[b], se));
        }
    }
    out
}

/// Tukey-Kramer comparison of mean ranks with the studentized range at infinite degrees of freedom
/// (MATLAB `multcompare(stats)` after `kruskalwallis`): interval diff ± q(1−α; k, ∞)/√2 · se,
/// p = P(Q ≥ √2 |diff| / se).
///
/// ```
/// use sts_lab::stats::{kruskal_wallis, tukey_kramer};
/// let kw = kruskal_wallis(&[vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]).unwrap();
/// let tk = tukey_kramer(&kw, 0.05).unwrap();
/// assert_eq!(tk.len(), 1);
/// assert!(tk[0].mean_rank_diff == -3.0 && tk[0].p < 0.05);
/// ```
pub fn tukey_kramer(kw: &KruskalWallis, alpha: f64) -> Result<Vec<Pairwise>, StatsError> {
    check_alpha(alpha)?;
    let k = kw.mean_ranks.len();
    let half = quantile_infinite_df(1.0 - alpha, k) / 2f64.sqrt();
    Ok(pairs(kw)
        .into_iter()
        .map(|(a, b, d, se)| Pairwise {
            a,
            b,
            mean_rank_diff: d,
            lower: d - half * se,
            upper: d + half * se,
            p: 1.0 - cdf_infinite_df(2f64.sqrt() * d.abs() / se, k),
        })
        .collect())
}

/// Dunn's test: z = diff / se, two-sided normal p, adjusted by `adjustment`.
///
/// ```
/// use sts_lab::stats::{dunn, kruskal_wallis, Adjustment};
/// let kw = kruskal_wallis(&[vec![1.0, 2.0], vec![3.0, 4.0], vec![5.0, 6.0]]).unwrap();
/// let d = dunn(&kw, Adjustment::Bonferroni, 0.05).unwrap();
/// assert_eq!(d.len(), 3);
/// assert!(d.iter().all(|p| p.p <= 1.0));
/// ```
pub fn dunn(kw: &KruskalWallis, adjustment: Adjustment, alpha: f64) -> Result<Vec<Pairwise>, StatsError> {
    check_alpha(alpha)?;
    let normal = Normal::standard();
    let raw: Vec<(usize, usize, f64, f64, f64)> = pairs(kw)
        .into_iter()
        .map(|(a, b, d, se)| (a, b, d, se, 2.0 * normal.sf(d.abs() / se)))
        .collect();
    let m = raw.len();
    // multiplier and interval level of each pair
    let mut factor = vec![m as f64; m];
    let mut adjusted: Vec<f64> = raw.iter().map(|r| (m as f64 * r.4).min(1.0)).collect();
    if adjustment == Adjustment::Holm {
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&i, &j| raw[i].4.total_cmp(&raw[j].4));
        let mut running: f64 = 0.0;
        for (step, &i) in order.iter().enumerate() {
            factor[i] = (m - step) as f64;
            running = running.max((factor[i] * raw[i].4).min(1.0));
            adjusted[i] = running;
        }
    }
    Ok(raw
        .iter()
        .zip(adjusted)
        .zip(factor)
        .map(|((&(a, b, d, se, _), p), f)| {
            let half = normal.inverse_cdf(1.0 - alpha / (2.0 * f)) * se;
            Pairwise {
                a,
                b,
                mean_rank_diff: d,
                lower: d - half,
                upper: d + half,
                p,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::kruskal_wallis;

    /// Three separated groups whose values are their ranks: mean ranks 3, 8, 13, N = 15, rank
    /// variance 15·16/12 = 20, se = √(20 · 2/5) = √8 = 2.828427 for every pair;
    /// z = −5/√8 = −1.767767 (A-B, B-C) and −10/√8 = −3.535534 (A-C).
    /// Two-sided normal p (scipy.stats.norm.sf · 2): 0.0770999 and 0.000406952.
    fn separated() -> KruskalWallis {
        kruskal_wallis(&[
            vec![1.0, 2.0, 3.0, 4.0, 5.0],
            vec![6.0, 7.0, 8.0, 9.0, 10.0],
            vec![11.0, 12.0, 13.0, 14.0, 15.0],
        ])
        .unwrap()
    }

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() < tol, "{a} vs {b}");
    }

    #[test]
    fn dunn_bonferroni_by_hand() {
        let d = dunn(&separated(), Adjustment::Bonferroni, 0.05).unwrap();
        let ab = &d[0];
        assert_eq!((ab.a, ab.b), (0, 1));
        close(ab.mean_rank_diff, -5.0, 1e-12);
        close(ab.p, 3.0 * 0.077_099_87, 1e-7);
        close(d[1].p, 3.0 * 0.000_406_952, 1e-8);
        // interval half-width z(1 − 0.05/6) · √8 = 2.393980 · 2.828427 = 6.771197
        close(ab.upper - ab.mean_rank_diff, 6.771_197, 1e-5);
        assert!(!ab.significant() && d[1].significant());
    }

    /// Holm: sorted raw p are A-C, A-B, B-C; A-C × 3 = 0.00122086; A-B × 2 = 0.1541997; B-C × 1 =
    /// 0.0771, raised to the running maximum 0.1541997.
    #[test]
    fn holm_steps_down_and_stays_monotone() {
        let d = dunn(&separated(), Adjustment::Holm, 0.05).unwrap();
        close(d[1].p, 0.001_220_856, 1e-8);
        close(d[0].p, 0.154_199_74, 1e-7);
        close(d[2].p, 0.154_199_74, 1e-7);
        // A-C interval at 0.05/3: z(1 − 0.05/6) · √8
        close(d[1].upper - d[1].mean_rank_diff, 6.771_197, 1e-5);
    }

    /// Tukey-Kramer: p = P(Q₃ ≥ √2 |z|) (scipy.stats.studentized_range.sf(√2·|z|, 3, inf)):
    /// 0.180509 for |z| = 1.767767 and 0.00118399 for 3.535534; half-width q(0.95; 3, ∞)/√2 · √8 =
    /// 3.314493 · 2 = 6.628986.
    #[test]
    fn tukey_kramer_against_studentized_range() {
        let t = tukey_kramer(&separated(), 0.05).unwrap();
        close(t[0].p, 0.180_508_94, 1e-6);
        close(t[1].p, 0.001_183_99, 1e-7);
        close(t[1].upper - t[1].mean_rank_diff, 6.628_986, 1e-5);
        assert!(t[1].significant() && !t[0].significant());
    }

    /// R's mucociliary data (no significant pairs): Dunn raw p for x-y, by hand z = −1.8/√7.875 =
    /// −0.641427, p = 0.521245; Bonferroni caps at 1.
    #[test]
    fn mucociliary_pairs() {
        let kw = kruskal_wallis(&[
            vec![2.9, 3.0, 2.5, 2.6, 3.2],
            vec![3.8, 2.7, 4.0, 2.4],
            vec![2.8, 3.4, 3.7, 2.2, 2.0],
        ])
        .unwrap();
        let d = dunn(&kw, Adjustment::Bonferroni, 0.05).unwrap();
        assert!(d.iter().all(|p| p.p == 1.0));
        let t = tukey_kramer(&kw, 0.05).unwrap();
        close(t[0].p, 0.797_210_72, 1e-6);
        close(t[2].p, 0.668_552_71, 1e-6);
    }

    #[test]
    fn bad_alpha() {
        assert_eq!(tukey_kramer(&separated(), 1.5), Err(StatsError::Alpha(1.5)));
    }
}
