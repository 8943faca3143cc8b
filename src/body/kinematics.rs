//! Segment geometry in the sagittal plane.

/// A sagittal-plane vector (X anterior, Y up), m.
pub type Vec2 = [f64; 2];

/// Unit vector along a segment at angle `phi_rad` from vertical (forward +).
///
/// ```
/// let u = sts_lab::body::along(std::f64::consts::FRAC_PI_2);   // pointing anterior
/// assert!((u[0] - 1.0).abs() < 1e-15 && u[1].abs() < 1e-15);
/// ```
pub fn along(phi_rad: f64) -> Vec2 {
    [phi_rad.sin(), phi_rad.cos()]
}

/// Rotate `v` forward (the sense of a positive segment angle) by `theta_rad`: up turns anterior.
pub fn rotate_forward(v: Vec2, theta_rad: f64) -> Vec2 {
    let (s, c) = theta_rad.sin_cos();
    [v[0] * c + v[1] * s, -v[0] * s + v[1] * c]
}

/// Angle (rad) from vertical of the vector from `distal` to `proximal`, positive when the proximal
/// end is anterior (the segment-angle convention of DESIGN §6).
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
pub struct SegmentAngles {
    pub leg: f64,
    pub thigh: f64,
    pub hat: f64,
}

/// Joint angles, rad: ankle dorsiflexion (foot flat), knee flexion, hip flexion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles {
    pub ankle: f64,
    pub knee: f64,
    pub hip: f64,
}

impl SegmentAngles {
    /// Joint angles (DESIGN §6): ankle = φ_leg, knee = φ_leg − φ_thigh, hip = φ_hat − φ_thigh.
    pub fn joints(&self) -> JointAngles {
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
pub fn leg_ik(hip: Vec2, leg_m: f64, thigh_m: f64) -> Option<(f64, f64)> {
    let r2 = hip[0] * hip[0] + hip[1] * hip[1];
    let r = r2.sqrt();
    if r > leg_m + thigh_m || r < (leg_m - thigh_m).abs() || r == 0.0 {
        return None;
    }
    let psi = hip[0].atan2(hip[1]);
    let cos_beta = ((leg_m * leg_m + r2 - thigh_m * thigh_m) / (2.0 * leg_m * r)).clamp(-1.0, 1.0);
    let leg = psi + cos_beta.acos();
    let knee = leg_along(leg, leg_m);
    let thigh = (hip[0] - knee[0]).atan2(hip[1] - knee[1]);
    Some((leg, thigh))
}

fn leg_along(phi: f64, len: f64) -> Vec2 {
    let u = along(phi);
    [len * u[0], len * u[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-built right angle: leg 0.4 m vertical, thigh 0.3 m horizontal backwards -> hip at (-0.3, 0.4).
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
