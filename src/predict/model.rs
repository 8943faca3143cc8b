//! The torque-driven prediction model (sections 3.1, 4.3) assembled from data: de Leva's female
//! body, the fixed feet, the passive joints, the chair and the buttocks contact at the ITs.

use crate::anatomy::{scale_body, Body, Sex};
use crate::body::feasibility::Foot;
use crate::body::inverse_dynamics::Chain;
use crate::body::passive::PassiveJoints;
use crate::body::Vec2;
use crate::contact::{KelvinVoigt, Spring};
use crate::data;
use crate::departures::{Choices, Key};
use crate::error::Result;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
struct Subject {
    stature_m: f64,
    mass_kg: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct Buttocks {
    reference_thickness_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct It {
    in_hat_m: Vec2,
}

#[derive(Debug, Clone, Deserialize)]
struct Friction {
    coefficient: f64,
    #[serde(default)]
    velocity_scale_m_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct Quadrature {
    dt_s: f64,
}

/// The initial paths of Figure 3.3 (assumed postures; see src/data/predict_model.toml).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct InitialPaths {
    /// Sitting hip AP position relative to the ankle, m.
    pub sitting_hip_x_m: f64,
    /// Range (rad) searched for the relaxed sitting HAT inclination, the one at which quiet sitting
    /// needs no active hip moment ([`crate::predict::controls::relaxed_sitting_hat_rad`]).
    pub sitting_hat_range_rad: [f64; 2],
    /// A fixed sitting HAT inclination (rad) instead of the relaxed one (`[departures] sitting_hat
    /// = "fixed"`); `None`: the relaxed HAT.
    #[serde(default)]
    pub sitting_hat_fixed_rad: Option<f64>,
    /// Initial share (0-1) of the buttocks' undeformed thickness compressed when sitting.
    pub sitting_compression: f64,
    /// Initial standing hip AP position relative to the ankle, m.
    pub standing_hip_x_m: f64,
    /// Knee flexion when standing, deg (sets the standing hip height).
    pub standing_knee_deg: f64,
    /// Standing HAT inclination, rad.
    pub standing_hat_rad: f64,
    /// Times of the two intermediate control points as shares of the motion span.
    pub intermediate_shares: [f64; 2],
}

#[derive(Debug, Clone, Deserialize)]
struct Table {
    gravity_m_s2: f64,
    subject: Subject,
    buttocks: Buttocks,
    it: It,
    seat_friction: Friction,
    foot_friction: Friction,
    quadrature: Quadrature,
    initial_paths: InitialPaths,
}

#[derive(Debug, Clone, Deserialize)]
struct CostWeights {
    w_h_n2: f64,
    w_l_m2: f64,
    w_s_m2: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct Thesis {
    cost_weights: CostWeights,
}

/// Weights of cost_error (eq 3.14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorWeights {
    /// w_h (N²) on error_h (m).
    pub hip: f64,
    /// w_t (N²) on error_t (m): 1e3 with the Chapter 3 buttocks, 1.3e3 with the Chapter 4 one.
    pub tip: f64,
    /// w_l (m²) on error_l (N).
    pub lift: f64,
    /// w_s (m²) on error_s (N).
    pub slip: f64,
}

/// Which joint moments eq 3.15's integrand squares: per sample the three moments, each `net` or
/// active (net minus passive, eqs 3.5-3.7), of one leg or of the two-leg model (`legs` = 1 or 2:
/// the model's joints carry both legs, so its moments are twice one leg's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effort {
    pub net: bool,
    pub legs: f64,
}

impl Effort {
    /// The effort of the registry's `cost_torque_moments` alternative `name` (`None`: unknown).
    ///
    /// ```
    /// use sts_lab::predict::Effort;
    /// assert_eq!(Effort::named("net_both_legs"), Some(Effort { net: true, legs: 2.0 }));
    /// assert_eq!(Effort::named("active_one_leg"), Some(Effort { net: false, legs: 1.0 }));
    /// ```
    pub fn named(name: &str) -> Option<Effort> {
        let (moments, legs) = name.split_once('_')?;
        let net = match moments {
            "net" => true,
            "active" => false,
            _ => return None,
        };
        let legs = match legs {
            "one_leg" => 1.0,
            "both_legs" => 2.0,
            _ => return None,
        };
        Some(Effort { net, legs })
    }

    /// The moments (N m) eq 3.15 squares, from one leg's `net_nm` and `active_nm`.
    pub fn moments_nm<T: crate::numeric::Real>(self, net_nm: [T; 3], active_nm: [T; 3]) -> [T; 3] {
        let m = if self.net { net_nm } else { active_nm };
        m.map(|v| v * self.legs)
    }
}

/// Everything a candidate motion is evaluated with.
#[derive(Debug, Clone)]
pub struct PredictModel {
    pub body: Body,
    pub chain: Chain,
    /// Both feet together (the loads of the chain are totals).
    pub foot: Foot,
    pub passive: PassiveJoints,
    /// Seat surface above the floor, m.
    pub chair_height_m: f64,
    /// IT relative to the hip joint centre in the HAT frame (forward normal, along the HAT), m.
    pub it_in_hat_m: Vec2,
    /// Both buttocks: the element of the chosen model with its L.
    pub buttocks: KelvinVoigt,
    pub seat_friction: f64,
    pub seat_friction_velocity_m_s: f64,
    pub weights: ErrorWeights,
    /// Time step of the cost quadrature and the outputs, s.
    pub dt_s: f64,
    /// error_h (eq 3.4) counts from this much (m) inside the full reach (0 in the thesis' model; the
    /// feasibility stage asks for a margin).
    pub reach_margin_m: f64,
    /// Postures of the initial paths.
    pub initial_paths: InitialPaths,
    /// The Chapter 5 muscles, when the prediction is muscle-driven.
    pub muscles: Option<crate::muscles::Musculature>,
    /// The moments of eq 3.15.
    pub effort: Effort,
}

impl PredictModel {
    /// Apply the departures `choices` (src/data/departures.toml) that change this model: the
    /// moments of eq 3.15, the sitting HAT rule, the intermediate shares, the seat friction and, with
    /// muscles, the vasti origin, the femoral condyle radius and the units of ρ.
    ///
    /// ```
    /// use sts_lab::{contact::springs::Spring, departures::{Choices, Scope}, predict::PredictModel};
    /// let mut m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
    /// let t: toml::Table = toml::from_str("intermediate_shares = \"thirds\"\nseat_friction = \"frictionless\"").unwrap();
    /// m.apply_departures(&Choices::parse(&t, std::path::Path::new("s.toml"), Scope::Study).unwrap()).unwrap();
    /// assert!((m.initial_paths.intermediate_shares[0] - 1.0 / 3.0).abs() < 1e-12);
    /// assert_eq!(m.seat_friction, 0.0);
    /// assert_eq!(m.initial_paths.sitting_hat_fixed_rad, None); // the relaxed HAT
    /// ```
    pub fn apply_departures(&mut self, choices: &Choices) -> Result<()> {
        if self.muscles.is_some() && choices.is(Key::VastiOrigin, "as_printed")? {
            let (leg, thigh) = (self.chain.leg.length_m, self.chain.thigh.length_m);
            self.muscles = Some(crate::muscles::Musculature::thesis_as_printed(leg, thigh, &["vasti"])?);
        }
        let ip = &mut self.initial_paths;
        if let Some(&[a, b]) = choices.values(Key::IntermediateShares).as_deref() {
            ip.intermediate_shares = [a, b];
        }
        ip.sitting_hat_fixed_rad = choices.values(Key::SittingHat).and_then(|v| v.first().copied());
        if let Some(&[mu]) = choices.values(Key::SeatFriction).as_deref() {
            self.seat_friction = mu;
        }
        if let (Some(m), Some(&[r])) = (self.muscles.as_mut(), choices.values(Key::CondyleRadius).as_deref()) {
            m.model.pulley.condyle_radius_m = r;
        }
        if let (Some(m), Some(&[rho])) = (self.muscles.as_mut(), choices.values(Key::RhoUnits).as_deref()) {
            m.rho = rho;
        }
        let effort = choices.get(Key::CostTorqueMoments);
        self.effort = Effort::named(effort)
            .ok_or_else(|| crate::error::Error::Bug(format!("cost_torque_moments '{effort}' has no effort")))?;
        Ok(())
    }

    /// Sitting hip heights (m above the ankle) for HAT inclination `hat_rad` between which the ITs
    /// are on the seat: (tissue fully compressed, tissue just touching at its undeformed thickness).
    pub fn sitting_hip_range_m(&self, hat_rad: f64) -> (f64, f64) {
        let r = crate::body::rotate_forward(self.it_in_hat_m, hat_rad);
        let touch = self.chair_height_m + self.buttocks.undeformed_thickness_m - self.foot.ankle_height_m - r[1];
        (touch - self.buttocks.undeformed_thickness_m, touch)
    }

    /// The whole body's centre of mass (m, relative to the ankle) at `s`: the chain and both feet.
    pub fn centre_of_mass_m(&self, s: &crate::body::inverse_dynamics::ChainState) -> Vec2 {
        let (m, c) = self.chain.mass_centre(s);
        let feet_kg = 2.0 * self.body.foot.mass_kg;
        let f = self.body.foot.com_m;
        let total = m + feet_kg;
        [(m * c[0] + feet_kg * f[0]) / total, (m * c[1] + feet_kg * f[1]) / total]
    }

    /// Sitting hip height (m above the ankle) for HAT inclination `hat_rad` with the share
    /// `compression` (0-1) of the undeformed thickness compressed.
    pub fn sitting_hip_m(&self, hat_rad: f64, compression: f64) -> f64 {
        let (low, touch) = self.sitting_hip_range_m(hat_rad);
        touch - compression * (touch - low)
    }

    /// Standing hip height (m above the ankle) with the hip `x_m` (m) anterior of the ankle and the
    /// knee flexed by the initial paths' standing angle: the hip on the circle of that leg length
    /// (law of cosines), so that the standing posture keeps its knee flexion whatever its AP position
    /// (section 3.2.1: the standing hip AP position is free). 0 when `x_m` is beyond that length.
    ///
    /// ```
    /// use sts_lab::contact::Spring;
    /// use sts_lab::predict::PredictModel;
    /// let m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
    /// let full = m.chain.leg.length_m + m.chain.thigh.length_m;
    /// let y = m.standing_hip_m(0.03);
    /// assert!(y < full && (0.03f64.powi(2) + y * y).sqrt() < full); // within reach
    /// ```
    pub fn standing_hip_m(&self, x_m: f64) -> f64 {
        let (l, t) = (self.chain.leg.length_m, self.chain.thigh.length_m);
        let knee = self.initial_paths.standing_knee_deg.to_radians();
        let reach_sq = l * l + t * t + 2.0 * l * t * knee.cos();
        (reach_sq - x_m * x_m).max(0.0).sqrt()
    }

    /// d[`PredictModel::standing_hip_m`]/dx at `x_m` (m): −x / y on the circle, 0 beyond it.
    pub fn standing_hip_rate(&self, x_m: f64) -> f64 {
        let y = self.standing_hip_m(x_m);
        if y > 0.0 {
            -x_m / y
        } else {
            0.0
        }
    }

    /// The thesis' model on a chair of `chair_height_m` (m) with the buttocks `spring` and damping
    /// `c_ns_per_m` (N s/m), whose undeformed thickness is `thickness_factor` × the 8.6 cm female
    /// reference (κ of fit-buttocks; 1 for the thesis' own L), and tipping weight `w_t` (N²).
    ///
    /// ```
    /// use sts_lab::contact::Spring;
    /// use sts_lab::predict::PredictModel;
    /// let m = PredictModel::thesis(0.46, Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 34.0 }, 371.0, 1.0, 1.3e3).unwrap();
    /// assert!((m.buttocks.undeformed_thickness_m - 0.086).abs() < 1e-12);
    /// assert!((m.body.stature_m - 1.735).abs() < 1e-12);
    /// ```
    pub fn thesis(
        chair_height_m: f64,
        spring: Spring,
        c_ns_per_m: f64,
        thickness_factor: f64,
        w_t: f64,
    ) -> Result<PredictModel> {
        let t: Table = data::parse("predict_model.toml", data::PREDICT_MODEL_TOML)?;
        let th: Thesis = data::parse("thesis_tables.toml", data::THESIS_TOML)?;
        let body = scale_body(Sex::Female, t.subject.stature_m, t.subject.mass_kg)?;
        let (chain, foot) = chain_and_foot(&body, t.gravity_m_s2, t.foot_friction.coefficient);
        Ok(PredictModel {
            chain,
            foot,
            passive: PassiveJoints::riener_edrich()?,
            chair_height_m,
            it_in_hat_m: t.it.in_hat_m,
            buttocks: KelvinVoigt {
                spring,
                c_ns_per_m,
                undeformed_thickness_m: thickness_factor * t.buttocks.reference_thickness_m,
            },
            seat_friction: t.seat_friction.coefficient,
            seat_friction_velocity_m_s: t.seat_friction.velocity_scale_m_s,
            weights: ErrorWeights {
                hip: th.cost_weights.w_h_n2,
                tip: w_t,
                lift: th.cost_weights.w_l_m2,
                slip: th.cost_weights.w_s_m2,
            },
            dt_s: t.quadrature.dt_s,
            reach_margin_m: 0.0,
            initial_paths: t.initial_paths,
            body,
            muscles: None,
            effort: Effort::named(Choices::default().get(Key::CostTorqueMoments))
                .unwrap_or(Effort { net: false, legs: 1.0 }),
        })
    }

    /// This model for another subject: de Leva's segments of `sex` scaled to `stature_m` and
    /// `mass_kg` (before [`PredictModel::with_muscles`], which fits the muscles to the segments).
    ///
    /// ```
    /// use sts_lab::anatomy::Sex;
    /// use sts_lab::contact::Spring;
    /// use sts_lab::predict::PredictModel;
    /// let m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 12_700.0 }, 371.0, 1.0, 1.3e3).unwrap();
    /// let tall = m.with_subject(Sex::Male, 1.85, 80.0).unwrap();
    /// assert!((tall.body.stature_m - 1.85).abs() < 1e-12 && tall.chain.thigh.length_m > 0.4);
    /// ```
    pub fn with_subject(mut self, sex: Sex, stature_m: f64, mass_kg: f64) -> Result<PredictModel> {
        let body = scale_body(sex, stature_m, mass_kg)?;
        (self.chain, self.foot) = chain_and_foot(&body, self.chain.gravity_m_s2, self.foot.friction);
        self.body = body;
        Ok(self)
    }

    /// This model with the Chapter 5 muscles (Table 5.1 on its leg and thigh).
    pub fn with_muscles(mut self) -> Result<PredictModel> {
        let m = crate::muscles::Musculature::thesis(self.chain.leg.length_m, self.chain.thigh.length_m)?;
        self.muscles = Some(m);
        Ok(self)
    }
}

/// The three-link chain and the feet of `body` (both feet's weight, the foot's geometry).
fn chain_and_foot(body: &Body, gravity_m_s2: f64, friction: f64) -> (Chain, Foot) {
    let chain = Chain {
        leg: body.leg,
        thigh: body.thigh,
        hat: body.hat,
        gravity_m_s2,
    };
    let foot = Foot {
        weight_n: 2.0 * body.foot.mass_kg * gravity_m_s2,
        com_x_m: body.foot.com_m[0],
        ankle_height_m: body.foot.ankle_height_m,
        toe_m: body.foot.toe_m,
        heel_m: body.foot.heel_m,
        friction,
    };
    (chain, foot)
}
