//! Spring laws of the buttocks model. Each gives the force (N) of the spring for a stretch λ = l / L
//! (eq 4.7); the force is negative in compression (λ < 1) and zero at λ = 1.

use crate::numeric::Real;
use serde::{Deserialize, Serialize};

/// A spring law. Parameters describe the total seat force of both buttocks (Table 4.1's form).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Spring {
    /// eq 4.3, F = k ΔL with ΔL = (λ - 1) L: stiffness `k_n_per_m` (N/m).
    Linear { k_n_per_m: f64 },
    /// eq 4.4, F = μ (λ - λ⁻²), μ in N.
    NeoHookean { mu_n: f64 },
    /// eq 4.5, F = μ1 (λ - λ⁻²) + μ2 (λ⁻³ - 1), μ in N.
    MooneyRivlin { mu1_n: f64, mu2_n: f64 },
    /// eq B.14, F = Σ μj (λ^(αj-1) - λ^(-αj/2-1)), any number of (μj in N, αj) terms.
    Ogden { terms: Vec<(f64, f64)> },
}

impl Spring {
    /// Spring force (N) at stretch `lambda` (dimensionless, > 0) of tissue of undeformed thickness
    /// `l0_m` (m; only the linear law, which is written in ΔL, uses it).
    ///
    /// ```
    /// use sts_lab::contact::Spring;
    /// let mr = Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 34.0 };   // Table 4.1
    /// assert_eq!(mr.force_n(1.0, 0.08), 0.0);
    /// assert!(mr.force_n(0.55, 0.08) < -400.0);
    /// ```
    pub fn force_n<T: Real>(&self, lambda: T, l0_m: f64) -> T {
        self.force_and_gradient(lambda, l0_m, None)
    }

    /// ∂F/∂L (N/m) at a fixed tissue thickness l = λ L: how the force changes when the undeformed
    /// thickness `l0_m` (m) changes, at stretch `lambda`.
    ///
    /// ```
    /// use sts_lab::contact::Spring;
    /// // linear: F = k (l − L), so ∂F/∂L = −k
    /// assert!((Spring::Linear { k_n_per_m: 12700.0 }.thickness_derivative(0.5, 0.08) + 12700.0).abs() < 1e-9);
    /// ```
    pub fn thickness_derivative(&self, lambda: f64, l0_m: f64) -> f64 {
        // dF/dλ at fixed L, times ∂λ/∂L = −λ/L, plus the explicit L of the linear law
        let ln = lambda.ln();
        let dl = |mu: f64, a: f64| {
            mu * ((a - 1.0) * ((a - 2.0) * ln).exp() + (a / 2.0 + 1.0) * ((-a / 2.0 - 2.0) * ln).exp())
        };
        let (d_dlambda, explicit) = match self {
            Spring::Linear { k_n_per_m } => (k_n_per_m * l0_m, k_n_per_m * (lambda - 1.0)),
            Spring::NeoHookean { mu_n } => (dl(*mu_n, 2.0), 0.0),
            Spring::MooneyRivlin { mu1_n, mu2_n } => (dl(*mu1_n, 2.0) + dl(*mu2_n, -2.0), 0.0),
            Spring::Ogden { terms } => (terms.iter().map(|&(mu, a)| dl(mu, a)).sum(), 0.0),
        };
        -d_dlambda * lambda / l0_m + explicit
    }

    /// Number of parameters of the law: 1 (linear, neo-Hookean), 2 (Mooney-Rivlin), 2 per Ogden term.
    pub fn parameter_count(&self) -> usize {
        match self {
            Spring::Linear { .. } | Spring::NeoHookean { .. } => 1,
            Spring::MooneyRivlin { .. } => 2,
            Spring::Ogden { terms } => 2 * terms.len(),
        }
    }

    /// Partial derivatives of [`Spring::force_n`] with respect to the parameters, in declaration
    /// order (Ogden: ∂/∂μj, ∂/∂αj per term), at stretch `lambda` and thickness `l0_m` (m), into `out`
    /// (length [`Spring::parameter_count`]).
    ///
    /// ```
    /// use sts_lab::contact::Spring;
    /// let mut g = [0.0; 2];
    /// Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 34.0 }.force_gradient(0.5, 0.08, &mut g);
    /// assert_eq!(g, [0.5 - 4.0, 8.0 - 1.0]); // λ − λ⁻², λ⁻³ − 1
    /// ```
    pub fn force_gradient(&self, lambda: f64, l0_m: f64, out: &mut [f64]) {
        self.force_and_gradient(lambda, l0_m, Some(out));
    }

    /// The force (N) and, when `gradient` is given, the partials of [`Spring::force_gradient`], in
    /// one pass (each power of λ is computed once).
    pub fn force_and_gradient<T: Real>(&self, lambda: T, l0_m: f64, gradient: Option<&mut [T]>) -> T {
        match self {
            Spring::Linear { k_n_per_m } => {
                let basis = (lambda - 1.0) * l0_m; // eq 4.3, x = ΔL
                if let Some(g) = gradient {
                    g[0] = basis;
                }
                basis * *k_n_per_m
            }
            Spring::NeoHookean { mu_n } => {
                let basis = lambda - lambda.powi(-2); // eq 4.4
                if let Some(g) = gradient {
                    g[0] = basis;
                }
                basis * *mu_n
            }
            Spring::MooneyRivlin { mu1_n, mu2_n } => {
                let (b1, b2) = (lambda - lambda.powi(-2), lambda.powi(-3) - 1.0); // eq 4.5
                if let Some(g) = gradient {
                    g[0] = b1;
                    g[1] = b2;
                }
                b1 * *mu1_n + b2 * *mu2_n
            }
            Spring::Ogden { terms } => {
                // eq B.14: Σ μj (λ^(αj−1) − λ^(−αj/2−1)), powers as exp(· ln λ) with ln λ once
                let ln = lambda.ln();
                let mut force = T::zero();
                let mut g = gradient;
                for (j, &(mu, alpha)) in terms.iter().enumerate() {
                    let (up, down) = ((ln * (alpha - 1.0)).exp(), (ln * (-alpha / 2.0 - 1.0)).exp());
                    force += (up - down) * mu;
                    if let Some(g) = g.as_deref_mut() {
                        g[2 * j] = up - down;
                        g[2 * j + 1] = ln * mu * (up + down * 0.5);
                    }
                }
                force
            }
        }
    }

    /// Stretch (dimensionless) at which the spring force equals `force_n` (< 0), by bisection on
    /// (`lo`, 1); `None` when the force is not reached on that interval.
    pub fn stretch_for_force(&self, force_n: f64, lo: f64, l0_m: f64) -> Option<f64> {
        let f = |l: f64| self.force_n(l, l0_m) - force_n;
        let (mut a, mut b) = (lo, 1.0);
        if f(a) * f(b) > 0.0 {
            return None;
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if f(a) * f(m) <= 0.0 {
                b = m;
            } else {
                a = m;
            }
        }
        Some(0.5 * (a + b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four springs with the Table 4.1 parameters (Ogden as eq B.14 with α = (2, −2, −0.7)).
    fn table_4_1() -> [Spring; 4] {
        [
            Spring::Linear { k_n_per_m: 12700.0 },
            Spring::NeoHookean { mu_n: 53.0 },
            Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 34.0,
            },
            Spring::Ogden {
                terms: vec![(2090.0, 2.0), (94.0, -2.0), (7650.0, -0.7)],
            },
        ]
    }

    #[test]
    fn zero_at_unit_stretch() {
        let springs = table_4_1();
        for s in springs {
            assert!(s.force_n(1.0, 0.08).abs() < 1e-12);
        }
    }

    /// Table 4.1 Mooney-Rivlin at λ = 0.55, by hand:
    /// 213 (0.55 - 1/0.3025) + 34 (1/0.166375 - 1) = 213 (-2.755785) + 34 (5.010518) = -586.982 + 170.358
    /// = -416.62 N
    #[test]
    fn table_4_1_mooney_rivlin_at_055() {
        let f = Spring::MooneyRivlin {
            mu1_n: 213.0,
            mu2_n: 34.0,
        }
        .force_n(0.55, 0.08);
        assert!((f + 416.62).abs() < 0.01, "{f}");
    }

    #[test]
    fn ogden_reduces_to_neo_hookean_and_mooney_rivlin() {
        let nh = Spring::NeoHookean { mu_n: 53.0 };
        let o1 = Spring::Ogden {
            terms: vec![(53.0, 2.0)],
        };
        let mr = Spring::MooneyRivlin {
            mu1_n: 213.0,
            mu2_n: 34.0,
        };
        let o2 = Spring::Ogden {
            terms: vec![(213.0, 2.0), (34.0, -2.0)],
        };
        for i in 0..=80 {
            let l = 0.2 + 0.01 * i as f64;
            assert!((nh.force_n(l, 0.08) - o1.force_n(l, 0.08)).abs() <= 1e-12 * nh.force_n(l, 0.08).abs().max(1.0));
            assert!((mr.force_n(l, 0.08) - o2.force_n(l, 0.08)).abs() <= 1e-12 * mr.force_n(l, 0.08).abs().max(1.0));
        }
    }

    /// The analytic partials against central differences of force_n (step 1e-6 relative).
    #[test]
    fn gradient_matches_finite_differences() {
        let ogden = |p: &[f64]| Spring::Ogden {
            terms: vec![(p[0], p[1]), (p[2], p[3])],
        };
        let p = [2090.0, 2.0, 7650.0, -0.7];
        let mut g = [0.0; 4];
        for lambda in [0.3, 0.55, 0.9] {
            ogden(&p).force_gradient(lambda, 0.08, &mut g);
            for i in 0..4 {
                let h = 1e-6 * p[i].abs();
                let (mut a, mut b) = (p, p);
                a[i] += h;
                b[i] -= h;
                let fd = (ogden(&a).force_n(lambda, 0.08) - ogden(&b).force_n(lambda, 0.08)) / (2.0 * h);
                assert!(
                    (fd - g[i]).abs() < 1e-6 * fd.abs().max(1.0),
                    "λ {lambda} p{i}: {fd} vs {}",
                    g[i]
                );
            }
        }
        let mut g1 = [0.0];
        Spring::Linear { k_n_per_m: 12700.0 }.force_gradient(0.5, 0.08, &mut g1);
        assert_eq!(g1, [-0.04]);
    }

    /// ∂F/∂L against a central difference in L at fixed l, for every law.
    #[test]
    fn thickness_derivative_matches_finite_differences() {
        let springs = table_4_1();
        let (l, big_l, h) = (0.04, 0.08, 1e-7);
        for s in springs {
            let f = |big: f64| s.force_n(l / big, big);
            let fd = (f(big_l + h) - f(big_l - h)) / (2.0 * h);
            let an = s.thickness_derivative(l / big_l, big_l);
            assert!((fd - an).abs() < 1e-5 * fd.abs().max(1.0), "{s:?}: {fd} vs {an}");
        }
    }

    #[test]
    fn stretch_for_force_inverts() {
        let mr = Spring::MooneyRivlin {
            mu1_n: 213.0,
            mu2_n: 34.0,
        };
        let l = mr.stretch_for_force(-416.6246, 0.3, 0.08).unwrap();
        assert!((l - 0.55).abs() < 1e-6);
        assert!(mr.stretch_for_force(10.0, 0.3, 0.08).is_none());
    }
}
