//! Kelvin-Voigt element with elastogap (eqs 4.8-4.10): spring and damper in parallel, the damper
//! force bounded by the spring force so that the contact never pulls and stays continuous at
//! contact loss.

use super::Spring;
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
    pub fn force_n(&self, l_m: f64, dl_dt_m_s: f64) -> f64 {
        let lambda = l_m / self.undeformed_thickness_m; // eq 4.7
        if lambda >= 1.0 {
            return 0.0;
        }
        let f_spring = self.spring.force_n(lambda, self.undeformed_thickness_m);
        let f_d = self.c_ns_per_m * dl_dt_m_s; // eq 4.8, x = ΔL = l - L so dx/dt = dl/dt
                                               // eq 4.9 (f_spring < 0): clamp the damper to [f_spring, -f_spring]
        let f_damper = f_d.clamp(f_spring, -f_spring);
        f_spring + f_damper // eq 4.10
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

    #[test]
    fn continuous_at_contact_loss() {
        let k = kv();
        let near = k.force_n(0.08 * (1.0 - 1e-9), 0.3);
        assert!(near.abs() < 1e-5);
        assert_eq!(k.force_n(0.08, 0.3), 0.0);
    }
}
