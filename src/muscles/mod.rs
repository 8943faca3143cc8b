//! The Chapter 5 musculoskeletal model (section 5.1, Appendices C-D): ten equivalent muscles of the
//! lower limb on the three-link body, their paths with via points and wrapping cylinders, the
//! patellar pulley, lengths and moment arms, strength (eq 5.10) and force sharing (eqs 5.9, 5.12).
//! Per leg, like the joint moments of the torque-driven model.

pub mod geometry;
pub mod patella;
pub mod ranges;
pub mod sharing;
pub mod wrapping;

pub use geometry::{Frame, Muscle, MuscleModel, PathPoint, Pose, MUSCLE_ORDER, NEUTRAL};
pub use patella::{Pulley, PulleyPoint};

use crate::body::JointAngles;
use crate::data;
use crate::error::Result;

/// The muscles as the prediction uses them (section 5.2): the model, the bounds and PCSAs of
/// force sharing, and the weights of eq 5.12.
#[derive(Debug, Clone, PartialEq)]
pub struct Musculature {
    pub model: MuscleModel,
    /// PCSA (cm²) and force bounds (N); its moment arms are replaced at each instant.
    pub strength: sharing::SharingProblem,
    /// ρ of eq 5.12, applied to stresses in N/cm² (1e-3: the thesis' "m²" reading in SI units would
    /// let the stress term dominate, against its stated intent that the mismatch term dominates).
    pub rho: f64,
    /// w_m of eq 5.12.
    pub w_m: f64,
}

/// The muscles at one instant: eq 5.12's forces (N) for the active joint moments, the moment
/// mismatch Jᵀ F − Q (N m) and the stresses F / PCSA (N/cm²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleState {
    pub forces_n: [f64; 10],
    pub mismatch_nm: [f64; 3],
    pub stress_n_per_cm2: [f64; 10],
}

#[derive(serde::Deserialize)]
struct Weights {
    w_m: f64,
    rho_m2: f64,
}

#[derive(serde::Deserialize)]
struct Thesis {
    cost_weights: Weights,
}

impl Musculature {
    /// The thesis' muscles (Table 5.1, eqs 5.10, 5.12) on a leg of `leg_m` and a thigh of `thigh_m`
    /// (m).
    ///
    /// ```
    /// use sts_lab::muscles::Musculature;
    /// let m = Musculature::thesis(0.4386, 0.3685).unwrap();
    /// assert_eq!((m.rho, m.w_m), (1e-3, 1e-4));
    /// ```
    pub fn thesis(leg_m: f64, thigh_m: f64) -> Result<Musculature> {
        Self::thesis_as_printed(leg_m, thigh_m, &[])
    }

    /// [`Musculature::thesis`] with the muscles `as_printed` as Table 5.1 prints them
    /// ([`MuscleModel::thesis_as_printed`]).
    pub fn thesis_as_printed(leg_m: f64, thigh_m: f64, as_printed: &[&str]) -> Result<Musculature> {
        let model = MuscleModel::thesis_as_printed(leg_m, thigh_m, as_printed)?;
        let strength = ranges::sharing_problem(&model, Vec::new())?;
        let w: Thesis = data::parse("thesis_tables.toml", data::THESIS_TOML)?;
        Ok(Musculature {
            model,
            strength,
            rho: w.cost_weights.rho_m2,
            w_m: w.cost_weights.w_m,
        })
    }

    /// The force-sharing problem at joint angles `j` (rad).
    pub fn problem(&self, j: JointAngles) -> sharing::SharingProblem {
        self.problem_with(self.model.moment_arms_m(j))
    }

    /// The force-sharing problem at joint angles `j` (rad) with its moment arms' posture rates
    /// (m/rad, [`MuscleModel::moment_arms_with_rates`]).
    pub fn problem_with_arm_rates(&self, j: JointAngles) -> (sharing::SharingProblem, Vec<[[f64; 3]; 3]>) {
        let (arms, rates) = self.model.moment_arms_with_rates(j);
        (self.problem_with(arms), rates)
    }

    fn problem_with(&self, moment_arms_m: Vec<[f64; 3]>) -> sharing::SharingProblem {
        sharing::SharingProblem {
            moment_arms_m,
            ..self.strength.clone()
        }
    }

    /// The muscles' isometric capacity at joint angles `j` (rad): per joint (ankle, knee, hip) the
    /// smallest and largest moment Jᵀ F (N m per leg) with every F within [F_min, F_max] (eq 5.10).
    ///
    /// ```
    /// use sts_lab::muscles::{Musculature, NEUTRAL};
    /// let m = Musculature::thesis(0.4386, 0.3685).unwrap();
    /// let [_, knee, _] = m.capacity_nm(NEUTRAL);
    /// assert!(knee[0] < 0.0 && knee[1] > 0.0);   // extensors and flexors both cross the knee
    /// ```
    pub fn capacity_nm(&self, j: JointAngles) -> [[f64; 2]; 3] {
        let arms = self.model.moment_arms_m(j);
        let s = &self.strength;
        std::array::from_fn(|k| {
            arms.iter().enumerate().fold([0.0, 0.0], |[lo, hi], (i, a)| {
                let (x, y) = (a[k] * s.f_min_n[i], a[k] * s.f_max_n[i]);
                [lo + x.min(y), hi + x.max(y)]
            })
        })
    }

    /// Eq 5.12's muscle state at joint angles `j` (rad) for active joint moments `q_nm` (N m per
    /// leg, ankle/knee/hip), from the lower bounds (a cold start keeps every sample independent).
    pub fn state(&self, j: JointAngles, q_nm: [f64; 3]) -> MuscleState {
        self.state_in(&self.problem(j), q_nm)
    }

    /// [`Musculature::state`] on the force-sharing problem `p` of the joint angles (from
    /// [`Musculature::problem`]), for many moments at one posture.
    pub fn state_in(&self, p: &sharing::SharingProblem, q_nm: [f64; 3]) -> MuscleState {
        let f = p.relaxed(&q_nm, self.rho, &p.f_min_n);
        let m = p.moments_nm(&f);
        MuscleState {
            forces_n: std::array::from_fn(|i| f[i]),
            mismatch_nm: std::array::from_fn(|k| m[k] - q_nm[k]),
            stress_n_per_cm2: std::array::from_fn(|i| f[i] / p.pcsa_cm2[i]),
        }
    }
}
