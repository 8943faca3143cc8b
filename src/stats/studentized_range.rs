//! The studentized range distribution at infinite degrees of freedom: the range of k independent
//! standard normal variables. Hand-written because statrs has no studentized range; at df = ∞ it is
//! one smooth integral.

use statrs::distribution::{Continuous, ContinuousCDF, Normal};

/// Half-width of the integration interval in standard deviations: φ(12) ≈ 6e-32, beyond f64 use.
const Z_LIMIT: f64 = 12.0;
/// Composite Simpson panels over the interval; the integrand is smooth (error ~ h⁴ < 1e-12).
const PANELS: usize = 4000;

fn standard_normal() -> Normal {
    Normal::standard()
}

/// P(Q ≤ q) for the range Q of `k` ≥ 2 independent standard normals:
/// k ∫ φ(z) [Φ(z) − Φ(z − q)]^(k−1) dz.
///
/// ```
/// use sts_lab::stats::studentized_range::cdf_infinite_df;
/// // k = 2: Q = |Z1 − Z2| ~ √2 |N(0,1)|, so P(Q ≤ q) = 2 Φ(q/√2) − 1
/// assert!((cdf_infinite_df(3.0, 2) - 0.966105146).abs() < 1e-8);
/// ```
pub fn cdf_infinite_df(q: f64, k: usize) -> f64 {
    if q <= 0.0 || k < 2 {
        return 0.0;
    }
    let n = standard_normal();
    let integrand = |z: f64| n.pdf(z) * (n.cdf(z) - n.cdf(z - q)).powi(k as i32 - 1);
    let (a, b) = (-Z_LIMIT, Z_LIMIT + q);
    let h = (b - a) / PANELS as f64;
    let inner: f64 = (1..PANELS)
        .map(|i| {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            w * integrand(a + h * i as f64)
        })
        .sum();
    let simpson = h / 3.0 * (integrand(a) + inner + integrand(b));
    (k as f64 * simpson).clamp(0.0, 1.0)
}

/// The quantile q with P(Q ≤ q) = `prob` for `k` groups at infinite degrees of freedom, by
/// bisection to 1e-10.
///
/// ```
/// use sts_lab::stats::studentized_range::quantile_infinite_df;
/// assert!((quantile_infinite_df(0.95, 3) - 3.314).abs() < 5e-4); // tables of q(0.05; 3, ∞)
/// ```
pub fn quantile_infinite_df(prob: f64, k: usize) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while cdf_infinite_df(hi, k) < prob {
        hi *= 2.0;
    }
    while hi - lo > 1e-10 {
        let mid = 0.5 * (lo + hi);
        if cdf_infinite_df(mid, k) < prob {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_groups_closed_form() {
        let n = standard_normal();
        for q in [0.5, 1.0, 2.772, 4.0] {
            let exact = 2.0 * n.cdf(q / 2f64.sqrt()) - 1.0;
            assert!((cdf_infinite_df(q, 2) - exact).abs() < 1e-10, "q {q}");
        }
    }

    /// Published upper 5 % and 1 % points of the studentized range for df = ∞ (e.g. Harter 1960;
    /// the last row of every Tukey table), three decimals.
    #[test]
    fn table_quantiles() {
        let table = [
            (0.95, 2, 2.772),
            (0.95, 3, 3.314),
            (0.95, 4, 3.633),
            (0.95, 5, 3.858),
            (0.99, 3, 4.120),
            (0.99, 4, 4.403),
        ];
        for (p, k, q) in table {
            let got = quantile_infinite_df(p, k);
            assert!((got - q).abs() < 6e-4, "q({p}; {k}, inf) = {got}, table {q}");
        }
    }

    /// scipy.stats.studentized_range.cdf(3.0, 4, inf) = 0.8537285189523403.
    #[test]
    fn four_groups_against_scipy() {
        assert!((cdf_infinite_df(3.0, 4) - 0.853_728_518_952).abs() < 1e-9);
    }
}
