//! The modified patellar pulley (section 5.1.2, eqs 5.1-5.8): where the quadriceps' patella cylinder
//! sits for a knee flexion angle. Femoral frame of Brand et al. (Figure 5.3): origin at the knee joint
//! centre, X anterior, Y proximal, m.

use crate::numeric::Real;

/// The two radii of the pulley, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct Pulley {
    /// Effective radius of the femoral condyles, R_f, m.
    pub condyle_radius_m: f64,
    /// Patellar thickness, T_p, m (Appendix C: 1.63 cm).
    pub patella_thickness_m: f64,
}

/// The pulley's stages for one knee angle: Brand's rod (X_B, Y_pre, eqs 5.1 and 5.5) and the centre
/// brought one patellar thickness toward the knee (X, Y, eqs 5.7-5.8), m in the femoral frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulleyPoint<T = f64> {
    pub x_b_m: T,
    pub y_pre_m: T,
    pub x_m: T,
    pub y_m: T,
}

impl Pulley {
    /// The pulley at knee flexion `theta_rad` (rad, flexion positive), for any [`Real`].
    ///
    /// ```
    /// use sts_lab::muscles::Pulley;
    /// let p = Pulley { condyle_radius_m: 0.02, patella_thickness_m: 0.0163 };
    /// let s = p.at(0.0);   // straight knee: the rod in front of the condyles, level with the knee
    /// assert!((s.x_b_m - 0.0363).abs() < 1e-12 && s.y_pre_m.abs() < 1e-12);
    /// assert!((s.x_m - 0.02).abs() < 1e-12);   // one thickness back toward the knee
    /// ```
    pub fn at<T: Real>(&self, theta_rad: T) -> PulleyPoint<T> {
        let (rf, tp) = (self.condyle_radius_m, self.patella_thickness_m);
        let (s, c) = theta_rad.sin_cos();
        let on_condyles = c * (rf + tp) > rf;
        let x_b = if on_condyles { c * (rf + tp) } else { T::from(rf) }; // eq 5.1
        let y_b1 = -s * (rf + tp); // eq 5.3
        let y_pre = if on_condyles {
            y_b1
        } else {
            let y_b2 = y_b1 - (-c * (rf + tp) + rf) / theta_rad.tan(); // eq 5.4
            if y_b2 < y_b1 {
                y_b2 // eq 5.5
            } else {
                y_b1
            }
        };
        let length_pre = (x_b * x_b + y_pre * y_pre).sqrt(); // eq 5.6
        let shrink = (length_pre - tp) / length_pre;
        PulleyPoint {
            x_b_m: x_b,
            y_pre_m: y_pre,
            x_m: x_b * shrink,   // eq 5.7
            y_m: y_pre * shrink, // eq 5.8
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Pulley = Pulley {
        condyle_radius_m: 0.02,
        patella_thickness_m: 0.0163,
    };

    /// Values worked by hand with R_f = 2 cm, T_p = 1.63 cm (R_f + T_p = 3.63 cm; the branch of
    /// eq 5.1 switches where cos θ = 2 / 3.63, θ = 56.57°).
    #[test]
    fn worked_by_hand() {
        // 30°: on the condyles, X_B = 3.63 cos 30° = 3.14367, Y = -3.63 sin 30° = -1.815 (cm);
        // length 3.63, shrunk by (3.63 - 1.63) / 3.63
        let s = P.at(30f64.to_radians());
        assert!((s.x_b_m - 0.0314367).abs() < 1e-7);
        assert!((s.y_pre_m + 0.01815).abs() < 1e-9);
        let k = 2.0 / 3.63;
        assert!((s.x_m - 0.0314367 * k).abs() < 1e-7 && (s.y_m + 0.01815 * k).abs() < 1e-9);
        // 75° (deep flexion, eq 5.5 takes Y_B2): X_B = R_f = 2; Y_B1 = -3.63 sin 75° = -3.50631;
        // Y_B2 = Y_B1 - (2 - 3.63 cos 75°) / tan 75° = -3.50631 - (2 - 0.93951) / 3.73205 = -3.79047
        let s = P.at(75f64.to_radians());
        assert!((s.x_b_m - 0.02).abs() < 1e-12);
        assert!((s.y_pre_m + 0.0379047).abs() < 1e-7, "{}", s.y_pre_m);
        let l = 0.02f64.hypot(0.0379047);
        assert!((s.x_m - 0.02 * (l - 0.0163) / l).abs() < 1e-7);
        // 100°: Y_B2 = -3.57485 + (2 + 0.63034) / 5.67128 = -3.11105 is above Y_B1 = -3.57485, so
        // eq 5.5 keeps Y_B1
        let s = P.at(100f64.to_radians());
        assert!((s.y_pre_m + 0.0357485).abs() < 1e-7, "{}", s.y_pre_m);
    }

    /// The pulley moves continuously through the branch switch of eq 5.1 and the one of eq 5.5 at 90°.
    #[test]
    fn continuous_across_branches() {
        for switch in [(2.0f64 / 3.63).acos(), std::f64::consts::FRAC_PI_2] {
            let (a, b) = (P.at(switch - 1e-9), P.at(switch + 1e-9));
            assert!((a.x_m - b.x_m).abs() < 1e-8 && (a.y_m - b.y_m).abs() < 1e-8);
        }
    }
}
