//! Ranks with ties given their average rank (mid-ranks), and the tie term Σ(t³ − t).

/// Mid-ranks of a sample and its tie term.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranks {
    /// Rank of each value in input order, 1-based; tied values share the mean of their ranks.
    pub ranks: Vec<f64>,
    /// Σ over groups of tied values of (t³ − t), t the size of the group (0 without ties).
    pub tie_sum: f64,
}

/// Mid-ranks of `values` (any finite numbers, any units).
///
/// ```
/// use sts_lab::stats::rank_with_ties;
/// let r = rank_with_ties(&[3.0, 1.0, 3.0, 2.0]);
/// assert_eq!(r.ranks, vec![3.5, 1.0, 3.5, 2.0]);
/// assert_eq!(r.tie_sum, 6.0); // one pair: 2³ − 2
/// ```
pub fn rank_with_ties(values: &[f64]) -> Ranks {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut tie_sum = 0.0;
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // positions start..end (0-based) hold ranks start+1..=end: their mean
        let mid = (start + 1 + end) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = mid;
        }
        let t = (end - start) as f64;
        tie_sum += t * t * t - t;
        start = end;
    }
    Ranks { ranks, tie_sum }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_without_ties_are_positions() {
        let r = rank_with_ties(&[0.3, -1.0, 7.0, 2.0]);
        assert_eq!(r.ranks, vec![2.0, 1.0, 4.0, 3.0]);
        assert_eq!(r.tie_sum, 0.0);
    }

    #[test]
    fn a_triple_and_a_pair() {
        // sorted: 1 1 1 2 5 5 -> ranks 2 2 2 4 5.5 5.5; ties 3³-3 + 2³-2 = 24 + 6
        let r = rank_with_ties(&[5.0, 1.0, 2.0, 1.0, 5.0, 1.0]);
        assert_eq!(r.ranks, vec![5.5, 2.0, 4.0, 2.0, 5.5, 2.0]);
        assert_eq!(r.tie_sum, 30.0);
    }
}
