//! The fixed foot's feasibility (section 3.1.2, Figure 3.2) and the workspace of the hip: would the
//! foot, were it free, tip (eq 3.1), lift (eq 3.2) or slip (eq 3.3); is the commanded hip beyond
//! reach (eq 3.4).
//!
//! Foot free body, sagittal frame (X anterior, Y up, moments about +Z, positive from X toward Y),
//! origin at the ankle joint: the leg loads the foot at the ankle with (A_X, A_Y) and A_M; the foot's
//! weight W acts at `com_x_m`; the ground acts at the sole, `ankle_height_m` below the ankle, with the
//! normal force N at r_N and the friction F_f. Static equilibrium:
//! F_f = −A_X, N = W − A_Y, and about the ankle A_M + r_N N − com_x W + h F_f = 0.

use crate::numeric::{constant, positive_part, Real};

/// The foot and its contact with the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// Weight of the foot (both feet when the loads are totals), N.
    pub weight_n: f64,
    /// Foot CoM anterior of the ankle, m.
    pub com_x_m: f64,
    /// Sole below the ankle joint, m.
    pub ankle_height_m: f64,
    /// Toe tip anterior of the ankle, m (d_toe).
    pub toe_m: f64,
    /// Heel posterior of the ankle, m (d_heel, positive).
    pub heel_m: f64,
    /// Coefficient of static friction foot-ground (dimensionless).
    pub friction: f64,
}

/// The ground reaction that holds the foot still, and the three errors of eqs 3.1-3.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootCheck<T = f64> {
    /// Normal force, N (negative: the ground would have to pull).
    pub normal_n: T,
    /// Friction force, N (anterior positive).
    pub friction_n: T,
    /// Centre of pressure anterior of the ankle, m (NaN when N = 0).
    pub r_n_m: T,
    /// eq 3.1, m.
    pub error_t: T,
    /// eq 3.2, N.
    pub error_l: T,
    /// eq 3.3, N.
    pub error_s: T,
}

impl Foot {
    /// The ground's reaction that holds the foot still under the ankle loads (as [`Foot::check`]):
    /// friction F_f = −A_X (N), normal N = W − A_Y (N), and the moment of N about the ankle, r_N N
    /// = com_x W − A_M − h F_f (N m), from the static equilibrium of the module doc.
    fn ground<T: Real>(&self, a_x_n: T, a_y_n: T, a_m_nm: T) -> (T, T, T) {
        let friction_n = -a_x_n;
        let normal_n = constant::<T>(self.weight_n) - a_y_n;
        let moment = constant::<T>(self.com_x_m * self.weight_n) - a_m_nm - friction_n * self.ankle_height_m;
        (friction_n, normal_n, moment)
    }

    /// Check the foot under ankle loads `a_x_n`, `a_y_n` (N) and `a_m_nm` (N m) exerted by the leg.
    ///
    /// ```
    /// use sts_lab::body::feasibility::Foot;
    /// let foot = Foot { weight_n: 20.0, com_x_m: 0.05, ankle_height_m: 0.07, toe_m: 0.18, heel_m: 0.06, friction: 0.6 };
    /// // standing still, 500 N straight down through the ankle: COP between foot CoM and ankle
    /// let c = foot.check(0.0, -500.0, 0.0);
    /// assert!((c.normal_n - 520.0).abs() < 1e-12 && c.error_t == 0.0 && c.error_l == 0.0 && c.error_s == 0.0);
    /// ```
    pub fn check<T: Real>(&self, a_x_n: T, a_y_n: T, a_m_nm: T) -> FootCheck<T> {
        let (friction_n, normal_n, moment) = self.ground(a_x_n, a_y_n, a_m_nm);
        let r_n_m = if normal_n != 0.0 {
            moment / normal_n
        } else {
            constant(f64::NAN)
        };
        let error_t = if normal_n <= 0.0 {
            T::zero() // no contact to tip about: the lift error covers it
        } else if r_n_m > self.toe_m {
            r_n_m - self.toe_m // eq 3.1, tipping over the toe
        } else if r_n_m < -self.heel_m {
            r_n_m + self.heel_m // eq 3.1, tipping over the heel
        } else {
            T::zero()
        };
        let error_l = positive_part(-normal_n); // eq 3.2
        let limit = positive_part(normal_n) * self.friction;
        let error_s = positive_part(friction_n.abs() - limit); // eq 3.3
        FootCheck {
            normal_n,
            friction_n,
            r_n_m,
            error_t,
            error_l,
            error_s,
        }
    }
}

impl Foot {
    /// The conditions of eqs 3.1-3.3 as signed constraint values, each ≤ 0 exactly when the foot
    /// holds still under the ankle loads (`a_x_n`, `a_y_n` N, `a_m_nm` N m, as [`Foot::check`]):
    /// toe and heel in moment form, (r_N − d_toe) N and (−d_heel − r_N) N (N m; with N ≥ 0 these
    /// are eq 3.1 without its division by N, smooth where N → 0); lift −N (N); slip F_f − μN and
    /// −F_f − μN (N).
    ///
    /// ```
    /// use sts_lab::body::feasibility::Foot;
    /// let foot = Foot { weight_n: 20.0, com_x_m: 0.05, ankle_height_m: 0.07, toe_m: 0.18, heel_m: 0.06, friction: 0.6 };
    /// let c = foot.constraints(0.0, -500.0, 0.0); // N = 520 N, r_N N = 1 N m
    /// assert!((c[0] - (1.0 - 0.18 * 520.0)).abs() < 1e-12);
    /// assert!(c.iter().all(|v| *v <= 0.0));
    /// ```
    pub fn constraints<T: Real>(&self, a_x_n: T, a_y_n: T, a_m_nm: T) -> [T; 5] {
        let (friction_n, normal_n, moment) = self.ground(a_x_n, a_y_n, a_m_nm);
        let limit = normal_n * self.friction;
        [
            moment - normal_n * self.toe_m,
            -(normal_n * self.heel_m) - moment,
            -normal_n,
            friction_n - limit,
            -friction_n - limit,
        ]
    }
}

/// eq 3.4: how far (m) the hip at (`x_m`, `y_m`) from the ankle lies beyond the reach of the leg and
/// thigh (`leg_m` + `thigh_m`); 0 inside the workspace.
///
/// ```
/// use sts_lab::body::feasibility::error_h;
/// assert_eq!(error_h(0.3, 0.4, 0.3, 0.3), 0.0);
/// assert!((error_h(0.6, 0.8, 0.4, 0.4) - 0.2).abs() < 1e-12);
/// ```
pub fn error_h<T: Real>(x_m: T, y_m: T, leg_m: f64, thigh_m: f64) -> T {
    positive_part((x_m * x_m + y_m * y_m).sqrt() - (leg_m + thigh_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn foot() -> Foot {
        Foot {
            weight_n: 20.0,
            com_x_m: 0.05,
            ankle_height_m: 0.07,
            toe_m: 0.18,
            heel_m: 0.06,
            friction: 0.6,
        }
    }

    /// The leg pushes down 500 N with a 200 N m moment rotating the foot toe-down (negative about
    /// +Z): N = 520 N, r_N = (0.05·20 + 200)/520 = 0.386538 m > 0.18 m, error_t = 0.206538 m.
    #[test]
    fn tip_at_toe() {
        let c = foot().check(0.0, -500.0, -200.0);
        assert!((c.r_n_m - 201.0 / 520.0).abs() < 1e-12);
        assert!((c.error_t - (201.0 / 520.0 - 0.18)).abs() < 1e-12);
        assert_eq!((c.error_l, c.error_s), (0.0, 0.0));
    }

    /// +60 N m (toe up): r_N = (1 − 60)/520 = −0.113462 m < −0.06 m, error_t = −0.053462 m.
    #[test]
    fn tip_at_heel() {
        let c = foot().check(0.0, -500.0, 60.0);
        assert!((c.error_t - (-59.0 / 520.0 + 0.06)).abs() < 1e-12);
    }

    /// The leg pulls up 50 N: N = 20 − 50 = −30 N, error_l = 30 N; friction limit 0 so any A_X slips.
    #[test]
    fn lift() {
        let c = foot().check(5.0, 50.0, 0.0);
        assert_eq!(c.normal_n, -30.0);
        assert_eq!(c.error_l, 30.0);
        assert_eq!(c.error_t, 0.0);
        assert_eq!(c.error_s, 5.0);
    }

    /// 400 N forward shear with 520 N normal: limit 0.6·520 = 312 N, error_s = 88 N; its moment
    /// h F_f = 0.07·(−400) moves the COP: r_N = (1 + 28)/520 = 0.055769 m, inside the foot.
    #[test]
    fn slip() {
        let c = foot().check(400.0, -500.0, 0.0);
        assert_eq!(c.friction_n, -400.0);
        assert!((c.error_s - 88.0).abs() < 1e-12);
        assert!((c.r_n_m - 29.0 / 520.0).abs() < 1e-12);
        assert_eq!((c.error_t, c.error_l), (0.0, 0.0));
    }

    /// The signed constraints agree with the errors of eqs 3.1-3.3 case by case: all ≤ 0 exactly
    /// when no error; tip at toe by hand: r_N N = 201 N m, 201 − 0.18·520 = 107.4 N m.
    #[test]
    fn constraints_agree_with_the_errors() {
        let f = foot();
        let c = f.constraints(0.0, -500.0, -200.0);
        assert!((c[0] - 107.4).abs() < 1e-9 && (c[1] + 0.06 * 520.0 + 201.0).abs() < 1e-9);
        for (ax, ay, am) in [
            (0.0, -500.0, -200.0),
            (0.0, -500.0, 60.0),
            (5.0, 50.0, 0.0),
            (400.0, -500.0, 0.0),
            (100.0, -500.0, -20.0),
            (-250.0, -500.0, 10.0),
        ] {
            let e = f.check(ax, ay, am);
            let none = e.error_t == 0.0 && e.error_l == 0.0 && e.error_s == 0.0;
            let inside = f.constraints(ax, ay, am).iter().all(|v| *v <= 0.0);
            assert_eq!(none, inside, "loads {ax} {ay} {am}");
        }
    }

    #[test]
    fn none() {
        let c = foot().check(100.0, -500.0, -20.0);
        assert_eq!((c.error_t, c.error_l, c.error_s), (0.0, 0.0, 0.0));
    }
}
