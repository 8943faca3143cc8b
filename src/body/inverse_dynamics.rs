//! Inverse dynamics of the three-link chain (section 3.1): Newton-Euler from the HAT down to the
//! fixed foot, with external forces on the HAT (the buttocks and friction at the ITs).
//!
//! Frame X anterior, Y up, moments about +Z (from X toward Y); a segment angle φ is measured from
//! vertical, positive forward, so the segment's angular velocity about +Z is −dφ/dt. The two legs move
//! in parallel: the chain carries both legs' mass and inertia, and its joint moments are totals
//! (halve them for one leg). Joint moments are reported in the joint-angle convention of docs/data-contract.md:
//! the moment on the distal segment, positive in the direction of the joint angle, so that
//! Σ moment × d(angle)/dt is the power the joints put in.

use super::{along, cross, JointAngles, SegmentAngles, Vec2};
use crate::anatomy::Segment;
use crate::numeric::{constant, Real};

/// The chain: leg and thigh of ONE leg (doubled inside), the HAT, and gravity (m/s², downward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    pub leg: Segment,
    pub thigh: Segment,
    pub hat: Segment,
    pub gravity_m_s2: f64,
}

/// Segment angles (rad) of leg, thigh, HAT and their first and second time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainState<T = f64> {
    pub phi: [T; 3],
    pub dphi: [T; 3],
    pub ddphi: [T; 3],
}

impl<T: Real> ChainState<T> {
    /// Joint angles (rad) of the segment angles ([`SegmentAngles::joints`]).
    pub fn joints(&self) -> JointAngles<T> {
        SegmentAngles {
            leg: self.phi[0],
            thigh: self.phi[1],
            hat: self.phi[2],
        }
        .joints()
    }

    /// Joint angular velocities (rad/s): ankle, knee, hip, same convention as [`ChainState::joints`].
    pub fn joint_rates(&self) -> [T; 3] {
        let d = self.dphi;
        [d[0], d[0] - d[1], d[2] - d[1]]
    }
}

/// A force (N) on the HAT at a point given relative to the ankle (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HatForce<T = f64> {
    pub force_n: Vec2<T>,
    pub point_m: Vec2<T>,
}

/// Net joint moments (N m, both legs together, joint-angle convention) and the loads of the leg on
/// the foot at the ankle (force N, moment N m about +Z): the A_X, A_Y, A_M of Figure 3.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLoads<T = f64> {
    pub ankle_nm: T,
    pub knee_nm: T,
    pub hip_nm: T,
    pub ankle_force_n: Vec2<T>,
    pub ankle_moment_nm: T,
}

/// A segment's unit vector at angle φ ([`along`]: (sin φ, cos φ)) and its derivative in φ
/// ((cos φ, −sin φ)), from one sine and one cosine.
#[derive(Clone, Copy)]
struct Axis<T> {
    along: Vec2<T>,
    du: Vec2<T>,
}

impl<T: Real> Axis<T> {
    fn at(phi: T) -> Axis<T> {
        let along = along(phi);
        Axis {
            along,
            du: [along[1], -along[0]],
        }
    }
}

fn add<T: Real>(a: Vec2<T>, b: Vec2<T>) -> Vec2<T> {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub<T: Real>(a: Vec2<T>, b: Vec2<T>) -> Vec2<T> {
    [a[0] - b[0], a[1] - b[1]]
}
fn scale<T: Real + std::ops::Mul<K, Output = T>, K: Real>(a: Vec2<T>, k: K) -> Vec2<T> {
    [a[0] * k, a[1] * k]
}

/// Acceleration (m/s²) of a point `r` m along a segment on `axis` at (φ', φ'') relative to its
/// distal end.
fn point_acc<T: Real>(r: f64, axis: Axis<T>, dphi: T, ddphi: T) -> Vec2<T> {
    add(scale(axis.du, ddphi * r), scale(axis.along, -(dphi * dphi * r)))
}

/// Positions (m, from the ankle) of knee, hip and the three CoMs; and the CoM accelerations (m/s²).
pub struct ChainKinematics<T = f64> {
    pub knee: Vec2<T>,
    pub hip: Vec2<T>,
    /// Hip velocity, m/s.
    pub hip_vel: Vec2<T>,
    pub com: [Vec2<T>; 3],
    pub com_acc: [Vec2<T>; 3],
    pub com_vel: [Vec2<T>; 3],
}

impl Chain {
    /// Segments as the chain carries them: (mass kg, length m, CoM from distal m, inertia kg m²),
    /// legs doubled.
    fn links(&self) -> [(f64, f64, f64, f64); 3] {
        let both = |s: &Segment| (2.0 * s.mass_kg, s.length_m, s.com_m, 2.0 * s.inertia_kgm2);
        let h = &self.hat;
        [
            both(&self.leg),
            both(&self.thigh),
            (h.mass_kg, h.length_m, h.com_m, h.inertia_kgm2),
        ]
    }

    /// Positions, velocities and accelerations of the chain at `s`.
    pub fn kinematics<T: Real>(&self, s: &ChainState<T>) -> ChainKinematics<T> {
        let l = self.links();
        let (dp, ddp) = (s.dphi, s.ddphi);
        let a = s.phi.map(Axis::at);
        let zero = [T::zero(); 2];
        let knee = scale(a[0].along, l[0].1);
        let hip = add(knee, scale(a[1].along, l[1].1));
        let bases = [zero, knee, hip];
        let base_vel = [
            zero,
            scale(a[0].du, dp[0] * l[0].1),
            add(scale(a[0].du, dp[0] * l[0].1), scale(a[1].du, dp[1] * l[1].1)),
        ];
        let knee_acc = point_acc(l[0].1, a[0], dp[0], ddp[0]);
        let hip_acc = add(knee_acc, point_acc(l[1].1, a[1], dp[1], ddp[1]));
        let base_acc = [zero, knee_acc, hip_acc];
        let com = std::array::from_fn(|i| add(bases[i], scale(a[i].along, l[i].2)));
        let com_vel = std::array::from_fn(|i| add(base_vel[i], scale(a[i].du, dp[i] * l[i].2)));
        let com_acc = std::array::from_fn(|i| add(base_acc[i], point_acc(l[i].2, a[i], dp[i], ddp[i])));
        ChainKinematics {
            knee,
            hip,
            hip_vel: base_vel[2],
            com,
            com_acc,
            com_vel,
        }
    }

    /// The chain's mass (kg, both legs) and its centre of mass (m, relative to the ankle) at `s`.
    ///
    /// ```
    /// use sts_lab::anatomy::Segment;
    /// use sts_lab::body::inverse_dynamics::{Chain, ChainState};
    /// let seg = |m: f64| Segment { mass_kg: m, length_m: 0.5, com_m: 0.25, inertia_kgm2: 0.01 };
    /// let chain = Chain { leg: seg(1.0), thigh: seg(2.0), hat: seg(4.0), gravity_m_s2: 9.81 };
    /// let upright = ChainState { phi: [0.0; 3], dphi: [0.0; 3], ddphi: [0.0; 3] };
    /// // worked by hand: CoMs at 0.25, 0.75, 1.25 m with 2, 4 and 4 kg: (0.5 + 3 + 5) / 10
    /// let (m, c) = chain.mass_centre(&upright);
    /// assert!((m - 10.0).abs() < 1e-12 && c[0].abs() < 1e-12 && (c[1] - 0.85).abs() < 1e-12);
    /// ```
    pub fn mass_centre(&self, s: &ChainState) -> (f64, Vec2) {
        let l = self.links();
        let k = self.kinematics(s);
        let mass: f64 = l.iter().map(|x| x.0).sum();
        let moment = (0..3).fold([0.0, 0.0], |acc, i| add(acc, scale(k.com[i], l[i].0)));
        (mass, scale(moment, 1.0 / mass))
    }

    /// Newton-Euler from the HAT down: joint moments and the ankle loads on the foot for the motion
    /// `s` with the external forces `on_hat`.
    ///
    /// ```
    /// use sts_lab::anatomy::Segment;
    /// use sts_lab::body::inverse_dynamics::{Chain, ChainState};
    /// let seg = |m: f64| Segment { mass_kg: m, length_m: 0.4, com_m: 0.2, inertia_kgm2: 0.01 };
    /// let chain = Chain { leg: seg(3.0), thigh: seg(8.0), hat: seg(40.0), gravity_m_s2: 9.81 };
    /// let still = ChainState { phi: [0.0; 3], dphi: [0.0; 3], ddphi: [0.0; 3] };
    /// let j = chain.inverse_dynamics(&still, &[]);
    /// // upright and still: no moments; the leg presses the foot with the weight above the ankles
    /// assert!(j.hip_nm.abs() < 1e-12 && j.knee_nm.abs() < 1e-12 && j.ankle_nm.abs() < 1e-12);
    /// assert!((j.ankle_force_n[1] + (2.0 * 3.0 + 2.0 * 8.0 + 40.0) * 9.81).abs() < 1e-9);
    /// ```
    pub fn inverse_dynamics<T: Real>(&self, s: &ChainState<T>, on_hat: &[HatForce<T>]) -> JointLoads<T> {
        self.inverse_dynamics_of(s, &self.kinematics(s), on_hat)
    }

    /// [`Chain::inverse_dynamics`] with the chain's kinematics `k` at `s` ([`Chain::kinematics`])
    /// already at hand.
    pub fn inverse_dynamics_of<T: Real>(
        &self,
        s: &ChainState<T>,
        k: &ChainKinematics<T>,
        on_hat: &[HatForce<T>],
    ) -> JointLoads<T> {
        let l = self.links();
        let g = [T::zero(), constant(-self.gravity_m_s2)];
        let joints = [[T::zero(); 2], k.knee, k.hip]; // distal joint of each segment
                                                      // HAT: F_hip (from thigh) = m a − m g − Σ F_ext; M_hip about +Z from the moment balance at its CoM
        let m_h = l[2].0;
        let ext_force = on_hat.iter().fold([T::zero(); 2], |acc, f| add(acc, f.force_n));
        let f_hip = sub(sub(scale(k.com_acc[2], m_h), scale(g, m_h)), ext_force);
        let ext_moment: T = on_hat.iter().map(|f| cross(sub(f.point_m, k.com[2]), f.force_n)).sum();
        let alpha = |i: usize| -s.ddphi[i];
        let m_hip = alpha(2) * l[2].3 - cross(sub(k.hip, k.com[2]), f_hip) - ext_moment;
        // thigh: F_knee (from leg) = m a − m g + F_hip; moments from both joints
        let m_t = l[1].0;
        let f_knee = add(sub(scale(k.com_acc[1], m_t), scale(g, m_t)), f_hip);
        let m_knee =
            alpha(1) * l[1].3 - cross(sub(joints[1], k.com[1]), f_knee) + cross(sub(k.hip, k.com[1]), f_hip) + m_hip;
        // leg: F_ankle (from foot) = m a − m g + F_knee
        let m_l = l[0].0;
        let f_ankle = add(sub(scale(k.com_acc[0], m_l), scale(g, m_l)), f_knee);
        let m_ankle = alpha(0) * l[0].3 - cross(sub(joints[0], k.com[0]), f_ankle)
            + cross(sub(k.knee, k.com[0]), f_knee)
            + m_knee;
        JointLoads {
            // joint angle = ±(φ_proximal − φ_distal): hip +, knee −, ankle + (foot flat)
            hip_nm: -m_hip,
            knee_nm: m_knee,
            ankle_nm: -m_ankle,
            ankle_force_n: scale(f_ankle, -1.0),
            ankle_moment_nm: -m_ankle,
        }
    }

    /// Kinetic plus potential energy of the chain (J), potential from the ankle height.
    pub fn energy_j(&self, s: &ChainState) -> f64 {
        let l = self.links();
        let k = self.kinematics(s);
        (0..3)
            .map(|i| {
                let v = k.com_vel[i];
                0.5 * l[i].0 * (v[0] * v[0] + v[1] * v[1])
                    + 0.5 * l[i].3 * s.dphi[i] * s.dphi[i]
                    + l[i].0 * self.gravity_m_s2 * k.com[i][1]
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(mass_kg: f64, length_m: f64, com_m: f64, inertia_kgm2: f64) -> Segment {
        Segment {
            mass_kg,
            length_m,
            com_m,
            inertia_kgm2,
        }
    }

    fn chain() -> Chain {
        Chain {
            leg: seg(2.8, 0.43, 0.25, 0.04),
            thigh: seg(8.5, 0.37, 0.22, 0.11),
            hat: seg(35.0, 0.80, 0.32, 1.6),
            gravity_m_s2: 9.81,
        }
    }

    fn still(phi: [f64; 3]) -> ChainState {
        ChainState {
            phi,
            dphi: [0.0; 3],
            ddphi: [0.0; 3],
        }
    }

    /// Legs vertical, HAT horizontal forward (hip flexed 90°), still. By hand: the HAT weight
    /// 35·9.81 = 343.35 N acts 0.32 m in front of hip, knee and ankle; the leg and thigh CoMs are on
    /// the vertical. Hip: an extensor moment −343.35·0.32 = −109.872 N m. Knee: the weight in front
    /// of a straight knee pushes it toward hyperextension, so a flexor moment +109.872 N m. Ankle:
    /// the body would fall forward (dorsiflexion), so a plantarflexor moment −109.872 N m.
    #[test]
    fn static_trunk_forward_by_hand() {
        let j = chain().inverse_dynamics(&still([0.0, 0.0, std::f64::consts::FRAC_PI_2]), &[]);
        assert!((j.hip_nm + 109.872).abs() < 1e-9, "{}", j.hip_nm);
        assert!((j.knee_nm - 109.872).abs() < 1e-9, "{}", j.knee_nm);
        assert!((j.ankle_nm + 109.872).abs() < 1e-9, "{}", j.ankle_nm);
        let w = (2.0 * 2.8 + 2.0 * 8.5 + 35.0) * 9.81;
        assert!((j.ankle_force_n[1] + w).abs() < 1e-9 && j.ankle_force_n[0].abs() < 1e-9);
    }

    /// Seated-like, still, with a seat force: the whole HAT weight carried by an upward force under
    /// the hip leaves the hip moment to the HAT CoM offset only. HAT vertical: its CoM is above the
    /// hip, the seat force acts at the hip itself -> no hip moment; the thigh and leg carry only
    /// their own weight: the ankle force is the legs' weight.
    #[test]
    fn seat_force_carries_the_hat() {
        let c = chain();
        let s = still([0.2, -1.2, 0.0]);
        let hip = c.kinematics(&s).hip;
        let seat = HatForce {
            force_n: [0.0, 35.0 * 9.81],
            point_m: hip,
        };
        let j = c.inverse_dynamics(&s, &[seat]);
        assert!(j.hip_nm.abs() < 1e-9, "{}", j.hip_nm);
        let legs = (2.0 * 2.8 + 2.0 * 8.5) * 9.81;
        assert!((j.ankle_force_n[1] + legs).abs() < 1e-9);
    }

    /// A single pendulum: only the leg, swinging about the ankle with everything above massless.
    /// Closed form: τ = I_A φ'' − m g r sin φ in the flexion sense, I_A = I + m r² (both legs doubled).
    #[test]
    fn single_pendulum_closed_form() {
        let c = Chain {
            leg: seg(3.0, 0.45, 0.2, 0.05),
            thigh: seg(0.0, 0.4, 0.2, 0.0),
            hat: seg(0.0, 0.8, 0.3, 0.0),
            gravity_m_s2: 9.81,
        };
        let (m, r, i) = (6.0, 0.2, 0.10);
        for (phi, dphi, ddphi) in [(0.3, 1.2, -2.0), (-0.5, -0.4, 3.0)] {
            let s = ChainState {
                phi: [phi, phi, phi],
                dphi: [dphi, dphi, dphi],
                ddphi: [ddphi, ddphi, ddphi],
            };
            let j = c.inverse_dynamics(&s, &[]);
            let want = (i + m * r * r) * ddphi - m * 9.81 * r * f64::sin(phi);
            assert!((j.ankle_nm - want).abs() < 1e-9, "{} vs {want}", j.ankle_nm);
        }
    }

    /// Power balance on a random smooth motion with a moving force on the HAT: the joints' power
    /// Σ τ θ' plus the external force's power equals dE/dt (central difference of the energy).
    #[test]
    fn power_balance() {
        let c = chain();
        let at = |t: f64| ChainState {
            phi: [
                0.3 * (1.1 * t).sin(),
                -1.0 + 0.5 * (0.7 * t).cos(),
                0.4 * (1.9 * t + 0.3).sin(),
            ],
            dphi: [
                0.33 * (1.1 * t).cos(),
                -0.35 * (0.7 * t).sin(),
                0.76 * (1.9 * t + 0.3).cos(),
            ],
            ddphi: [
                -0.363 * (1.1 * t).sin(),
                -0.245 * (0.7 * t).cos(),
                -1.444 * (1.9 * t + 0.3).sin(),
            ],
        };
        for t in [0.1, 0.7, 1.3, 2.9] {
            let s = at(t);
            let k = c.kinematics(&s);
            // a force fixed to the HAT 0.1 m along it from the hip
            let r = 0.1;
            let point = add(k.hip, scale(along(s.phi[2]), r));
            let hip_vel = add(
                scale(Axis::at(s.phi[0]).du, c.leg.length_m * s.dphi[0]),
                scale(Axis::at(s.phi[1]).du, c.thigh.length_m * s.dphi[1]),
            );
            let v_point = add(hip_vel, scale(Axis::at(s.phi[2]).du, r * s.dphi[2]));
            let f = HatForce {
                force_n: [40.0 * t.cos(), 300.0 + 20.0 * t],
                point_m: point,
            };
            let j = c.inverse_dynamics(&s, &[f]);
            let (ank, kne, hip) = (s.dphi[0], s.dphi[0] - s.dphi[1], s.dphi[2] - s.dphi[1]);
            let power = j.ankle_nm * ank
                + j.knee_nm * kne
                + j.hip_nm * hip
                + f.force_n[0] * v_point[0]
                + f.force_n[1] * v_point[1];
            let h = 1e-5;
            let de = (c.energy_j(&at(t + h)) - c.energy_j(&at(t - h))) / (2.0 * h);
            assert!((power - de).abs() < 1e-5 * de.abs().max(1.0), "t {t}: {power} vs {de}");
        }
    }
}
