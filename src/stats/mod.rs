//! Rank statistics, general and not tied to buttocks: tie-aware ranks, the Kruskal-Wallis test and
//! multiple comparisons of mean ranks (Tukey-Kramer at infinite degrees of freedom, as MATLAB's
//! `multcompare` after `kruskalwallis`; Dunn's z with Bonferroni or Holm adjustment).

pub mod kruskal_wallis;
pub mod posthoc;
pub mod ranks;
pub mod studentized_range;

pub use kruskal_wallis::{kruskal_wallis, KruskalWallis};
pub use posthoc::{dunn, tukey_kramer, Adjustment, Pairwise};
pub use ranks::{rank_with_ties, Ranks};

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
