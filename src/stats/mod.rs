//! Rank statistics, general and not tied to buttocks: tie-aware ranks, the Kruskal-Wallis test and
//! multiple comparisons of mean ranks (Tukey-Kramer at infinite degrees of freedom, as MATLAB's
//! `multcompare` after `kruskalwallis`; Dunn's z with Bonferroni or Holm adjustment); and the mean
//! and sample SD and the median the cohort summaries share.

pub mod kruskal_wallis;
pub mod posthoc;
pub mod ranks;
pub mod studentized_range;

pub use kruskal_wallis::{kruskal_wallis, KruskalWallis};
pub use posthoc::{dunn, tukey_kramer, Adjustment, Pairwise};
pub use ranks::{rank_with_ties, Ranks};

/// Mean and sample SD (n − 1 in the denominator; 0 for a single value) of `v`; None when empty.
///
/// ```
/// use sts_lab::stats::mean_sd;
/// assert_eq!(mean_sd(&[1.0, 3.0]), Some((2.0, 2f64.sqrt())));
/// assert_eq!(mean_sd(&[4.0]), Some((4.0, 0.0)));
/// assert_eq!(mean_sd(&[]), None);
/// ```
pub fn mean_sd(v: &[f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((m, var.sqrt()))
}

/// Median of sorted values (the mean of the middle two for an even count); None when empty.
///
/// ```
/// use sts_lab::stats::median_sorted;
/// assert_eq!(median_sorted(&[1.0, 2.0, 7.0]), Some(2.0));
/// assert_eq!(median_sorted(&[1.0, 2.0, 3.0, 7.0]), Some(2.5));
/// assert_eq!(median_sorted(&[]), None);
/// ```
pub fn median_sorted(v: &[f64]) -> Option<f64> {
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// Why a test cannot be computed on the data given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("at least two groups are needed, found {0}")]
    TooFewGroups(usize),
    #[error("group {0} is empty")]
    EmptyGroup(usize),
    #[error("value {value} in group {group} is not a finite number")]
    NotFinite { group: usize, value: f64 },
    #[error("all values are tied: the ranks carry no information")]
    AllTied,
    #[error("significance level {0} is not in (0, 1)")]
    Alpha(f64),
}
