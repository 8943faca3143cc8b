//! The Kruskal-Wallis H test with the correction for ties and its χ² p-value.

use super::{rank_with_ties, StatsError};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The test and what the multiple comparisons need from it.
#[derive(Debug, Clone, PartialEq)]
pub struct KruskalWallis {
    /// Tie-corrected statistic H.
    pub h: f64,
    /// Degrees of freedom, groups − 1.
    pub df: f64,
    /// Upper tail of χ²(df) at H (the large-sample approximation, as MATLAB and R report it).
    pub p: f64,
    /// Mean rank of each group (ranks over the pooled sample, 1-based).
    pub mean_ranks: Vec<f64>,
    /// Size of each group.
    pub n: Vec<usize>,
    /// Σ(t³ − t) over tied groups of the pooled sample.
    pub tie_sum: f64,
}

impl KruskalWallis {
    /// Pooled sample size N.
    pub fn n_total(&self) -> usize {
        self.n.iter().sum()
    }

    /// Variance of one rank with the tie correction: N(N+1)/12 − Σ(t³−t) / (12 (N−1)).
    /// Group mean ranks have this divided by their size (Dunn 1964; MATLAB `multcompare`).
    pub fn rank_variance(&self) -> f64 {
        let n = self.n_total() as f64;
        n * (n + 1.0) / 12.0 - self.tie_sum / (12.0 * (n - 1.0))
    }
}

/// Kruskal-Wallis test of `groups` (each a sample of finite values, any units).
///
/// H = [12 / (N(N+1)) Σ R_i²/n_i − 3(N+1)] / [1 − Σ(t³−t)/(N³−N)], p = P(χ²_{k−1} ≥ H).
///
/// ```
/// use sts_lab::stats::kruskal_wallis;
/// // R's kruskal.test documentation (Hollander & Wolfe, mucociliary efficiency)
/// let kw = kruskal_wallis(&[
///     vec![2.9, 3.0, 2.5, 2.6, 3.2],
///     vec![3.8, 2.7, 4.0, 2.4],
///     vec![2.8, 3.4, 3.7, 2.2, 2.0],
/// ]).unwrap();
/// assert!((kw.h - 0.77143).abs() < 1e-5);
/// assert!((kw.p - 0.68).abs() < 0.005);
/// ```
pub fn kruskal_wallis(groups: &[Vec<f64>]) -> Result<KruskalWallis, StatsError> {
    if groups.len() < 2 {
        return Err(StatsError::TooFewGroups(groups.len()));
    }
    for (g, values) in groups.iter().enumerate() {
        if values.is_empty() {
            return Err(StatsError::EmptyGroup(g));
        }
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            return Err(StatsError::NotFinite { group: g, value });
        }
    }
    let pooled: Vec<f64> = groups.iter().flatten().copied().collect();
    let ranks = rank_with_ties(&pooled);
    let big_n = pooled.len() as f64;
    let correction = 1.0 - ranks.tie_sum / (big_n.powi(3) - big_n);
    if correction <= 0.0 {
        return Err(StatsError::AllTied);
    }
    let mut offset = 0;
    let mut mean_ranks = Vec::with_capacity(groups.len());
    let mut between = 0.0;
    for values in groups {
        let r_sum: f64 = ranks.ranks[offset..offset + values.len()].iter().sum();
        offset += values.len();
        between += r_sum * r_sum / values.len() as f64;
        mean_ranks.push(r_sum / values.len() as f64);
    }
    let h = (12.0 / (big_n * (big_n + 1.0)) * between - 3.0 * (big_n + 1.0)) / correction;
    let df = (groups.len() - 1) as f64;
    let chi2 = ChiSquared::new(df).map_err(|_| StatsError::TooFewGroups(groups.len()))?;
    Ok(KruskalWallis {
        h,
        df,
        p: chi2.sf(h.max(0.0)),
        mean_ranks,
        n: groups.iter().map(Vec::len).collect(),
        tie_sum: ranks.tie_sum,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R, `kruskal.test(list(x, y, z))` of its documentation: "Kruskal-Wallis chi-squared = 0.77143,
    /// df = 2, p-value = 0.68". By hand: pooled ranks give R = 36, 36, 33 for n = 5, 4, 5, so
    /// H = 12/(14·15) (36²/5 + 36²/4 + 33²/5) − 3·15 = 0.0571429 · 801 − 45 = 0.771429;
    /// p = exp(−H/2) for df = 2 = 0.679965.
    #[test]
    fn hollander_wolfe_mucociliary() {
        let kw = kruskal_wallis(&[
            vec![2.9, 3.0, 2.5, 2.6, 3.2],
            vec![3.8, 2.7, 4.0, 2.4],
            vec![2.8, 3.4, 3.7, 2.2, 2.0],
        ])
        .unwrap();
        assert!((kw.h - 0.771_428_571).abs() < 1e-8, "{}", kw.h);
        assert_eq!(kw.df, 2.0);
        assert!((kw.p - (-kw.h / 2.0_f64).exp()).abs() < 1e-12);
        assert!((kw.p - 0.679_965).abs() < 1e-6);
        assert_eq!(kw.mean_ranks, vec![7.2, 9.0, 6.6]);
        assert_eq!(kw.tie_sum, 0.0);
    }

    /// Ties, worked by hand. Groups A = {1, 2, 2}, B = {2, 3, 4}, C = {4, 5, 6, 6}; N = 10.
    /// Sorted: 1 | 2 2 2 | 3 | 4 4 | 5 | 6 6 -> ranks 1 | 3 3 3 | 5 | 6.5 6.5 | 8 | 9.5 9.5.
    /// R_A = 1 + 3 + 3 = 7, R_B = 3 + 5 + 6.5 = 14.5, R_C = 6.5 + 8 + 9.5 + 9.5 = 33.5.
    /// Σ R²/n = 49/3 + 210.25/3 + 1122.25/4 = 16.3333 + 70.0833 + 280.5625 = 366.9792.
    /// H0 = 12/110 · 366.9792 − 33 = 7.034091. Ties: (27 − 3) + (8 − 2) + (8 − 2) = 36;
    /// correction 1 − 36/990 = 0.963636; H = 7.299528. scipy.stats.kruskal gives 7.299528, p 0.026000.
    #[test]
    fn ties_are_corrected() {
        let kw = kruskal_wallis(&[vec![1.0, 2.0, 2.0], vec![2.0, 3.0, 4.0], vec![4.0, 5.0, 6.0, 6.0]]).unwrap();
        assert_eq!(kw.tie_sum, 36.0);
        assert!((kw.h - 7.299_528).abs() < 1e-6, "{}", kw.h);
        assert!((kw.p - (-kw.h / 2.0_f64).exp()).abs() < 1e-12);
    }

    /// Two singletons: ranks 1 and 2, H = 12/6 (1 + 4) − 9 = 1 exactly; p = P(χ²₁ ≥ 1) = 0.317311.
    #[test]
    fn smallest_possible_sample() {
        let kw = kruskal_wallis(&[vec![0.5], vec![1.5]]).unwrap();
        assert!((kw.h - 1.0).abs() < 1e-12);
        assert!((kw.p - 0.317_310_5).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert_eq!(kruskal_wallis(&[vec![1.0]]), Err(StatsError::TooFewGroups(1)));
        assert_eq!(kruskal_wallis(&[vec![1.0], vec![]]), Err(StatsError::EmptyGroup(1)));
        assert_eq!(kruskal_wallis(&[vec![2.0, 2.0], vec![2.0]]), Err(StatsError::AllTied));
        assert!(matches!(
            kruskal_wallis(&[vec![f64::NAN], vec![1.0]]),
            Err(StatsError::NotFinite { group: 0, .. })
        ));
    }
}
