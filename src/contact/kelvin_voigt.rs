//! Kelvin-Voigt element with elastogap (eqs 4.8-4.10): spring and damper in parallel, the damper
//! force bounded by the spring force so that the contact never pulls and stays continuous at
//! contact loss.

use super::Spring;
use crate::numeric::Real;
use serde::{Deserialize, Serialize};

/// A buttocks contact: spring law, damping (N s/m) and undeformed tissue thickness L (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KelvinVoigt {
    pub spring: Spring,
    pub c_ns_per_m: f64,
    pub undeformed_thickness_m: f64,
}

impl KelvinVoigt {
    /// Contact force (N, ≤ 0: compressive, the sign of eqs 4.4-4.6) for tissue thickness `l_m` (m)
    /// and its rate `dl_dt_m_s` (m/s). Zero when the gap is open (l ≥ L).
    ///
    /// ```
    /// use sts_lab::contact::{KelvinVoigt, Spring};
    /// let kv = KelvinVoigt { spring: Spring::NeoHookean { mu_n: 53.0 }, c_ns_per_m: 371.0, undeformed_thickness_m: 0.08 };
    /// assert_eq!(kv.force_n(0.09, -1.0), 0.0);        // gap open
    /// assert!(kv.force_n(0.04, 0.0) < 0.0);           // compressed: pushes
    /// ```
    pub fn force_n<T: Real>(&self, l_m: T, dl_dt_m_s: T) -> T {
        self.force_and_gradient(l_m, dl_dt_m_s, None)
    }

    /// ∂F/∂L (N/m): how the contact force at thickness `l_m` (m) and rate `dl_dt_m_s` (m/s) changes
    /// with the undeformed thickness L (0 when the gap is open or the damper has released it).
    pub fn thickness_derivative(&self, l_m: f64, dl_dt_m_s: f64) -> f64 {
        let big_l = self.undeformed_thickness_m;
        let lambda = l_m / big_l;
        if lambda >= 1.0 {
            return 0.0;
        }
        let f_spring = self.spring.force_n(lambda, big_l);
        let (_, spring_factor, _) = elastogap(f_spring, self.c_ns_per_m * dl_dt_m_s);
        spring_factor * self.spring.thickness_derivative(lambda, big_l)
    }

    /// [`KelvinVoigt::force_n`], and when `gradient` is given, its partial derivatives with respect
    /// to the spring parameters (order of [`Spring::force_gradient`]) followed by ∂F/∂c, written into
    /// it (length `spring.parameter_count() + 1`). A spring that does not push in compression
    /// (non-physical parameters) gives no force: the contact never pulls.
    ///
    /// ```
    /// use sts_lab::contact::{KelvinVoigt, Spring};
    /// let kv = KelvinVoigt { spring: Spring::NeoHookean { mu_n: 53.0 }, c_ns_per_m: 371.0, undeformed_thickness_m: 0.08 };
    /// let mut g = [0.0; 2];
    /// let f = kv.force_and_gradient(0.04, -0.01, Some(&mut g));
    /// assert!((f - (53.0 * (0.5 - 4.0) - 3.71)).abs() < 1e-9);
    /// assert_eq!(g, [0.5 - 4.0, -0.01]);                   // ∂F/∂μ, ∂F/∂c
    /// ```
    pub fn force_and_gradient<T: Real>(&self, l_m: T, dl_dt_m_s: T, gradient: Option<&mut [T]>) -> T {
        let lambda = l_m / self.undeformed_thickness_m; // eq 4.7
        let n = self.spring.parameter_count();
        let mut gradient = gradient;
        let f_spring = if lambda < 1.0 {
            let g = gradient.as_deref_mut().map(|g| &mut g[..n]);
            self.spring.force_and_gradient(lambda, self.undeformed_thickness_m, g)
        } else {
            T::zero() // gap open
        };
        let f_d = dl_dt_m_s * self.c_ns_per_m; // eq 4.8, x = ΔL = l - L so dx/dt = dl/dt
                                               // eq 4.9 for F_spring < 0; eq 4.10: (force, factor on ∂F_spring, factor on ∂F_d)
        let (force, spring_factor, damper_factor) = elastogap(f_spring, f_d);
        if let Some(g) = gradient {
            if spring_factor == 0.0 {
                g[..n].fill(T::zero());
            } else {
                g[..n].iter_mut().for_each(|v| *v *= spring_factor); // partials written above (λ < 1)
            }
            g[n] = dl_dt_m_s * damper_factor;
        }
        force
    }
}

/// eqs 4.9-4.10 for spring force `f_spring` and damper force `f_d` (N): (contact force, factor on
/// the spring force, factor on the damper force).
fn elastogap<T: Real>(f_spring: T, f_d: T) -> (T, f64, f64) {
    if f_spring >= 0.0 || f_d > -f_spring {
        (T::zero(), 0.0, 0.0) // open, or released faster than the spring: the damper cancels it
    } else if f_d < f_spring {
        (f_spring * 2.0, 2.0, 0.0) // compressed faster: the damper saturates at F_spring
    } else {
        (f_spring + f_d, 1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kv() -> KelvinVoigt {
        KelvinVoigt {
            spring: Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 34.0,
            },
            c_ns_per_m: 371.0,
            undeformed_thickness_m: 0.08,
        }
    }

    #[test]
    fn elastogap_bounds() {
        let k = kv();
        let fs = k.spring.force_n(0.5, 0.08);
        // fast compression: damper saturates at the spring force -> 2 F_spring
        assert!((k.force_n(0.04, -10.0) - 2.0 * fs).abs() < 1e-9);
        // fast release: damper saturates at -F_spring -> zero, never pulls
        assert_eq!(k.force_n(0.04, 10.0), 0.0);
        // slow: linear damper, 371 * 0.1 = 37.1 N less compression
        assert!((k.force_n(0.04, 0.1) - (fs + 37.1)).abs() < 1e-9);
    }

    /// A hand-built history: compress slowly, hold, compress fast, release slowly, release fast,
    /// leave. Spring at λ = 0.5 (l = 0.04): F_s = 213 (0.5 − 4) + 34 (8 − 1) = −507.5 N.
    #[test]
    fn hand_built_history() {
        let k = kv();
        let fs = -507.5;
        let history = [
            (0.04, -0.2, fs - 74.2), // 371 · −0.2 = −74.2 N: viscous branch
            (0.04, 0.0, fs),         // held: spring alone
            (0.04, -5.0, 2.0 * fs),  // −1855 N < F_s: saturated at 2 F_s
            (0.04, 0.5, fs + 185.5), // slow release: less push
            (0.04, 2.0, 0.0),        // 742 N > −F_s: released, no pull
            (0.09, -1.0, 0.0),       // gap open
        ];
        for (l, v, want) in history {
            let got = k.force_n(l, v);
            assert!((got - want).abs() < 1e-9, "l {l} v {v}: {got} vs {want}");
            assert!(got <= 0.0);
        }
    }

    /// Partials of the contact force against central differences in every regime.
    #[test]
    fn gradient_matches_finite_differences() {
        let base = [213.0, 34.0, 371.0];
        let at = |p: [f64; 3]| KelvinVoigt {
            spring: Spring::MooneyRivlin {
                mu1_n: p[0],
                mu2_n: p[1],
            },
            c_ns_per_m: p[2],
            undeformed_thickness_m: 0.08,
        };
        for (l, v) in [(0.04, -0.2), (0.04, -5.0), (0.04, 2.0), (0.07, 0.01)] {
            let mut g = [0.0; 3];
            at(base).force_and_gradient(l, v, Some(&mut g));
            for i in 0..3 {
                let (mut a, mut b) = (base, base);
                a[i] += 1e-4;
                b[i] -= 1e-4;
                let fd = (at(a).force_n(l, v) - at(b).force_n(l, v)) / 2e-4;
                assert!((fd - g[i]).abs() < 1e-6, "l {l} v {v} p{i}: {fd} vs {}", g[i]);
            }
        }
    }

    /// Parameters that make the spring pull in compression give no force rather than a pull.
    #[test]
    fn a_pulling_spring_gives_no_force() {
        let k = KelvinVoigt {
            spring: Spring::NeoHookean { mu_n: -50.0 },
            c_ns_per_m: 371.0,
            undeformed_thickness_m: 0.08,
        };
        assert_eq!(k.force_n(0.04, -0.1), 0.0);
    }

    #[test]
    fn continuous_at_contact_loss() {
        let k = kv();
        let near = k.force_n(0.08 * (1.0 - 1e-9), 0.3);
        assert!(near.abs() < 1e-5);
        assert_eq!(k.force_n(0.08, 0.3), 0.0);
    }
}
