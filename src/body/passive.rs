//! Passive joint moments (section 3.1.1): Riener & Edrich (1999) elastic moments and joint damping,
//! per leg, from the embedded table `src/data/passive_moments.toml`.

use super::JointAngles;
use crate::data;
use crate::error::Result;
use crate::numeric::Real;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
struct Term {
    sign: f64,
    c0: f64,
    hip: f64,
    knee: f64,
    ankle: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct Law {
    constant: f64,
    terms: Vec<Term>,
}

impl Law {
    /// Moment (N m) at hip, knee and ankle-plantarflexion angles in degrees.
    fn at<T: Real>(&self, hip_deg: T, knee_deg: T, plantar_deg: T) -> T {
        self.terms
            .iter()
            .map(|t| (hip_deg * t.hip + t.c0 + knee_deg * t.knee + plantar_deg * t.ankle).exp() * t.sign)
            .sum::<T>()
            + self.constant
    }
}

#[derive(Debug, Clone, Deserialize)]
struct Damping {
    nms_per_rad: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct Table {
    hip: Law,
    knee: Law,
    ankle: Law,
    damping: Damping,
}

/// The passive joint model of one leg.
#[derive(Debug, Clone)]
pub struct PassiveJoints {
    table: Table,
}

/// Per-joint values, N m: ankle (dorsiflexion +), knee (flexion +), hip (flexion +).
pub type JointMoments<T = f64> = [T; 3];

impl PassiveJoints {
    /// Riener & Edrich (1999) with the assumed damping of the embedded table.
    pub fn riener_edrich() -> Result<Self> {
        Ok(PassiveJoints {
            table: data::parse("passive_moments.toml", data::PASSIVE_MOMENTS_TOML)?,
        })
    }

    /// Joint damping, N m s/rad (assumed).
    pub fn damping_nms_per_rad(&self) -> f64 {
        self.table.damping.nms_per_rad
    }

    /// Elastic moments of one leg (N m, each positive in the direction of its joint angle: ankle
    /// dorsiflexion, knee flexion, hip flexion) at the joint angles `j` (rad).
    ///
    /// ```
    /// use sts_lab::body::{passive::PassiveJoints, JointAngles};
    /// let p = PassiveJoints::riener_edrich().unwrap();
    /// let m = p.elastic_nm(JointAngles { ankle: 0.0, knee: 0.0, hip: 0.0 });
    /// assert!((m[2] - 8.582).abs() < 1e-3); // the source's neutral hip moment
    /// ```
    pub fn elastic_nm<T: Real>(&self, j: JointAngles<T>) -> JointMoments<T> {
        let degrees = |v: T| v * (180.0 / std::f64::consts::PI);
        let (h, k, plantar) = (degrees(j.hip), degrees(j.knee), -degrees(j.ankle));
        [
            -self.table.ankle.at(h, k, plantar), // the source's ankle moment is plantarflexion +
            self.table.knee.at(h, k, plantar),
            self.table.hip.at(h, k, plantar),
        ]
    }

    /// Damping moments of one leg (N m) opposing the joint angular velocities `rates` (rad/s, order
    /// ankle, knee, hip).
    pub fn damping_nm<T: Real>(&self, rates: [T; 3]) -> JointMoments<T> {
        rates.map(|w| w * -self.table.damping.nms_per_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spot values of ../shared/reference/passive_joint_moments.toml ([phiH, phiK, phiA] deg ->
    /// [M_hip, M_knee, M_ankle] N m in the source's conventions), against the embedded table.
    #[test]
    fn spot_values() {
        let p = PassiveJoints::riener_edrich().unwrap();
        let spots = [
            ([0.0, 0.0, 0.0], [8.582, 10.418, 6.387]),
            ([90.0, 90.0, 0.0], [0.298, -3.538, -0.114]),
            ([30.0, 30.0, 0.0], [3.642, -0.739, 3.032]),
        ];
        for (a, m) in spots {
            let j = JointAngles {
                hip: f64::to_radians(a[0]),
                knee: f64::to_radians(a[1]),
                ankle: -f64::to_radians(a[2]),
            };
            let got = p.elastic_nm(j);
            assert!((got[2] - m[0]).abs() < 2e-3, "hip {a:?}: {}", got[2]);
            assert!((got[1] - m[1]).abs() < 2e-3, "knee {a:?}: {}", got[1]);
            assert!((-got[0] - m[2]).abs() < 2e-3, "ankle {a:?}: {}", got[0]);
        }
    }

    #[test]
    fn damping_opposes_motion() {
        let p = PassiveJoints::riener_edrich().unwrap();
        assert_eq!(p.damping_nm([1.0, -2.0, 0.0]), [-0.1, 0.2, -0.0]);
    }
}
