//! Segment geometry in the sagittal plane, and the inverse kinematics of the prediction (hip path
//! and HAT angle to segment angles with their time derivatives).

use super::inverse_dynamics::ChainState;
use crate::numeric::{constant, Real};

/// A sagittal-plane vector (X anterior, Y up), m; its components any [`Real`] (f64 by default).
pub type Vec2<T = f64> = [T; 2];

/// Unit vector along a segment at angle `phi_rad` from vertical (forward +).
///
/// ```
/// let u = sts_lab::body::along(std::f64::consts::FRAC_PI_2);   // pointing anterior
/// assert!((u[0] - 1.0).abs() < 1e-15 && u[1].abs() < 1e-15);
/// ```
pub fn along<T: Real>(phi_rad: T) -> Vec2<T> {
    [phi_rad.sin(), phi_rad.cos()]
}

/// The chain's points at segment angles `phi_rad` (leg, thigh, HAT; rad from vertical, the
/// proximal end anterior positive) with segment lengths `lengths_m` (m): the ankle (the origin),
/// knee, hip and the HAT's end, m.
///
/// ```
/// // worked by hand: leg vertical, thigh horizontal backwards (φ = −90°), HAT vertical, unit lengths
/// let p = sts_lab::body::kinematics::chain_points([1.0, 1.0, 1.0], [0.0, -std::f64::consts::FRAC_PI_2, 0.0]);
/// for (a, b) in p.iter().zip([[0.0, 0.0], [0.0, 1.0], [-1.0, 1.0], [-1.0, 2.0]]) {
///     assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15, "{p:?}");
/// }
/// ```
pub fn chain_points(lengths_m: [f64; 3], phi_rad: [f64; 3]) -> [Vec2; 4] {
    let mut p = [[0.0; 2]; 4];
    for k in 0..3 {
        let u = along(phi_rad[k]);
        p[k + 1] = [p[k][0] + lengths_m[k] * u[0], p[k][1] + lengths_m[k] * u[1]];
    }
    p
}

/// Rotate `v` forward (the sense of a positive segment angle) by `theta_rad`: up turns anterior.
pub fn rotate_forward<T: Real>(v: Vec2, theta_rad: T) -> Vec2<T> {
    let (s, c) = theta_rad.sin_cos();
    [c * v[0] + s * v[1], c * v[1] - s * v[0]]
}

/// Angle (rad) from vertical of the vector from `distal` to `proximal`, positive when the proximal
/// end is anterior (the segment-angle convention of docs/data-contract.md).
pub fn segment_angle(distal: Vec2, proximal: Vec2) -> f64 {
    (proximal[0] - distal[0]).atan2(proximal[1] - distal[1])
}

/// Knee flexion (rad) from the sagittal projection of the greater trochanter, the femoral epicondyle
/// midpoint and the medial malleolus: φ_leg − φ_thigh.
///
/// ```
/// use sts_lab::body::knee_from_landmarks;
/// // leg vertical, thigh horizontal backwards: 90 degrees
/// let k = knee_from_landmarks([-0.4, 0.5], [0.0, 0.5], [0.0, 0.08]);
/// assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
/// ```
pub fn knee_from_landmarks(gt: Vec2, knee: Vec2, mm: Vec2) -> f64 {
    segment_angle(mm, knee) - segment_angle(knee, gt)
}

/// Segment angles of leg, thigh and HAT, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentAngles<T = f64> {
    pub leg: T,
    pub thigh: T,
    pub hat: T,
}

/// Joint angles, rad: ankle dorsiflexion (foot flat), knee flexion, hip flexion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles<T = f64> {
    pub ankle: T,
    pub knee: T,
    pub hip: T,
}

impl<T: Real> JointAngles<T> {
    /// The angles' values (rad), without the derivatives they may carry.
    pub fn re(&self) -> JointAngles {
        JointAngles {
            ankle: self.ankle.re(),
            knee: self.knee.re(),
            hip: self.hip.re(),
        }
    }
}

impl<T: Real> SegmentAngles<T> {
    /// Joint angles: ankle = φ_leg, knee = φ_leg − φ_thigh, hip = φ_hat − φ_thigh.
    pub fn joints(&self) -> JointAngles<T> {
        JointAngles {
            ankle: self.leg,
            knee: self.leg - self.thigh,
            hip: self.hat - self.thigh,
        }
    }
}

/// Leg and thigh angles (rad) that put the hip at `hip` relative to the ankle (m), knee anterior;
/// `None` outside the workspace (|hip| > leg + thigh or too close).
///
/// ```
/// use sts_lab::body::leg_ik;
/// let (leg, thigh) = leg_ik([0.0, 0.8], 0.4, 0.4).unwrap();   // straight
/// assert!(leg.abs() < 1e-6 && thigh.abs() < 1e-6);
/// ```
pub fn leg_ik<T: Real>(hip: Vec2<T>, leg_m: f64, thigh_m: f64) -> Option<(T, T)> {
    let r2 = hip[0] * hip[0] + hip[1] * hip[1];
    let r = r2.sqrt();
    if r > leg_m + thigh_m || r < (leg_m - thigh_m).abs() || r == 0.0 {
        return None;
    }
    let psi = hip[0].atan2(hip[1]);
    let cos_beta = (r2 + (leg_m * leg_m - thigh_m * thigh_m)) / (r * (2.0 * leg_m));
    // on the workspace's edge (|cos β| = 1 to rounding) the knee is straight: β = 0 or π, flat
    let beta = if cos_beta >= 1.0 {
        T::zero()
    } else if cos_beta <= -1.0 {
        constant(std::f64::consts::PI)
    } else {
        cos_beta.acos()
    };
    let leg = psi + beta;
    let knee = leg_along(leg, leg_m);
    let thigh = (hip[0] - knee[0]).atan2(hip[1] - knee[1]);
    Some((leg, thigh))
}

/// Knee angles below this (rad) count as straight: the two-link Jacobian is singular there.
const STRAIGHT_KNEE_RAD: f64 = 1e-6;

/// Segment angles with their first and second time derivatives for the hip at `hip` = [position m,
/// velocity m/s, acceleration m/s²] relative to the ankle and the HAT inclination `hat` = [rad,
/// rad/s, rad/s²]; knee anterior (no hyperextension). Beyond reach (or with the knee straight) leg
/// and thigh point straight at the hip; the excess distance (m, eq 3.4) is returned with the state.
///
/// ```
/// use sts_lab::body::chain_ik;
/// let (s, err) = chain_ik([[0.0, 1.0], [0.0; 2], [0.0; 2]], [0.0; 3], 0.4, 0.4);
/// assert!((err - 0.2).abs() < 1e-12 && s.phi[0] == 0.0 && s.phi[1] == 0.0);
/// ```
pub fn chain_ik<T: Real>(hip: [Vec2<T>; 3], hat: [T; 3], leg_m: f64, thigh_m: f64) -> (ChainState<T>, T) {
    let [p, v, a] = hip;
    let error_h = super::feasibility::error_h(p[0], p[1], leg_m, thigh_m);
    let bent = leg_ik(p, leg_m, thigh_m).filter(|&(l, t)| l - t > STRAIGHT_KNEE_RAD);
    let (phi, dphi, ddphi) = match bent {
        Some((leg, thigh)) => {
            // J φ' = H', J φ'' = H'' + L_l u(φ_l) φ_l'² + L_t u(φ_t) φ_t'² with J = [L_l u'(φ_l), L_t u'(φ_t)]
            let c1 = [leg.cos() * leg_m, -leg.sin() * leg_m];
            let c2 = [thigh.cos() * thigh_m, -thigh.sin() * thigh_m];
            let solve = |b: Vec2<T>| {
                let det = c1[0] * c2[1] - c2[0] * c1[1];
                [(b[0] * c2[1] - c2[0] * b[1]) / det, (c1[0] * b[1] - b[0] * c1[1]) / det]
            };
            let w = solve(v);
            let ul = along(leg);
            let ut = along(thigh);
            let rhs = [
                a[0] + ul[0] * w[0] * w[0] * leg_m + ut[0] * w[1] * w[1] * thigh_m,
                a[1] + ul[1] * w[0] * w[0] * leg_m + ut[1] * w[1] * w[1] * thigh_m,
            ];
            let al = solve(rhs);
            ([leg, thigh], w, al)
        }
        None => {
            // straight toward the hip: ψ = atan2(X, Y), ψ' = (Y X' − X Y')/r², ψ'' by the quotient rule
            let r2 = p[0] * p[0] + p[1] * p[1];
            let psi = p[0].atan2(p[1]);
            let num = p[1] * v[0] - p[0] * v[1];
            let dnum = p[1] * a[0] - p[0] * a[1];
            let dr2 = (p[0] * v[0] + p[1] * v[1]) * 2.0;
            let dpsi = num / r2;
            let ddpsi = (dnum * r2 - num * dr2) / (r2 * r2);
            ([psi, psi], [dpsi, dpsi], [ddpsi, ddpsi])
        }
    };
    (
        ChainState {
            phi: [phi[0], phi[1], hat[0]],
            dphi: [dphi[0], dphi[1], hat[1]],
            ddphi: [ddphi[0], ddphi[1], hat[2]],
        },
        error_h,
    )
}

fn leg_along<T: Real>(phi: T, len: f64) -> Vec2<T> {
    let u = along(phi);
    [u[0] * len, u[1] * len]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth hip path inside the workspace: the IK's angle derivatives against central
    /// differences of its angles, and the chain rebuilt from the angles puts the hip where asked.
    #[test]
    fn chain_ik_derivatives_match_finite_differences() {
        let hip = |t: f64| -> [Vec2; 3] {
            [
                [0.05 + 0.1 * t.sin(), 0.55 + 0.15 * (0.8 * t).cos()],
                [0.1 * t.cos(), -0.12 * (0.8 * t).sin()],
                [-0.1 * t.sin(), -0.096 * (0.8 * t).cos()],
            ]
        };
        let (leg, thigh) = (0.43, 0.37);
        let phi = |t: f64| chain_ik(hip(t), [0.0; 3], leg, thigh).0.phi;
        let h = 1e-5;
        for t in [0.2, 1.0, 2.5] {
            let (s, err) = chain_ik(hip(t), [0.1, 0.2, 0.3], leg, thigh);
            assert_eq!(err, 0.0);
            let knee = along(s.phi[0]).map(|c| c * leg);
            let ut = along(s.phi[1]);
            let rebuilt = [knee[0] + thigh * ut[0], knee[1] + thigh * ut[1]];
            assert!((rebuilt[0] - hip(t)[0][0]).abs() < 1e-12 && (rebuilt[1] - hip(t)[0][1]).abs() < 1e-12);
            for i in 0..2 {
                let fd1 = (phi(t + h)[i] - phi(t - h)[i]) / (2.0 * h);
                let fd2 = (phi(t + h)[i] - 2.0 * phi(t)[i] + phi(t - h)[i]) / (h * h);
                assert!((fd1 - s.dphi[i]).abs() < 1e-7, "t {t} φ{i}': {fd1} vs {}", s.dphi[i]);
                assert!((fd2 - s.ddphi[i]).abs() < 1e-3, "t {t} φ{i}'': {fd2} vs {}", s.ddphi[i]);
            }
            assert_eq!((s.phi[2], s.dphi[2], s.ddphi[2]), (0.1, 0.2, 0.3));
        }
    }

    /// Hand-built right angle: leg 0.4 m vertical, thigh 0.3 m horizontal backwards -> hip at (-0.3, 0.4).
    /// Beyond reach: leg and thigh straight toward the hip; ψ' and ψ'' against central differences.
    #[test]
    fn chain_ik_beyond_reach_is_straight() {
        let hip = |t: f64| -> [Vec2; 3] { [[0.3 + 0.2 * t, 0.9 - 0.05 * t * t], [0.2, -0.1 * t], [0.0, -0.1]] };
        let psi = |t: f64| chain_ik(hip(t), [0.0; 3], 0.43, 0.37).0.phi[0];
        let (h, t) = (1e-5, 0.7);
        let (s, err) = chain_ik(hip(t), [0.0; 3], 0.43, 0.37);
        let p = hip(t)[0];
        assert!((err - (p[0].hypot(p[1]) - 0.8)).abs() < 1e-12);
        assert_eq!(s.phi[0], s.phi[1]);
        let fd1 = (psi(t + h) - psi(t - h)) / (2.0 * h);
        let fd2 = (psi(t + h) - 2.0 * psi(t) + psi(t - h)) / (h * h);
        assert!((fd1 - s.dphi[0]).abs() < 1e-7 && (fd2 - s.ddphi[0]).abs() < 1e-3);
    }

    #[test]
    fn ik_right_angle_knee() {
        let (leg, thigh) = leg_ik([-0.3, 0.4], 0.4, 0.3).unwrap();
        assert!(leg.abs() < 1e-12, "{leg}");
        assert!((thigh + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let j = SegmentAngles { leg, thigh, hat: 0.0 }.joints();
        assert!((j.knee - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((j.hip - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(leg_ik([0.0, 0.71], 0.4, 0.3).is_none());
    }

    #[test]
    fn rotate_forward_turns_up_anterior() {
        let v = rotate_forward([0.0, 1.0], 0.3);
        assert!((v[0] - 0.3f64.sin()).abs() < 1e-15 && (v[1] - 0.3f64.cos()).abs() < 1e-15);
        let u = along(0.3);
        assert!((v[0] - u[0]).abs() < 1e-15);
    }
}
