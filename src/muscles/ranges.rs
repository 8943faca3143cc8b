//! The muscle model over the natural ranges of motion (Table 2.2, Appendix C): moment-arm and length
//! curves per muscle and joint with the other joints at 0 (as Figure 5.7), the checks the thesis
//! claims of its model (moment arms keep their sign, lengths continuous), the lengths at Appendix C's
//! reference postures beside Arnold et al.'s, and the strengths of eq 5.10.

use super::geometry::{MuscleModel, MUSCLE_ORDER};
use super::sharing::SharingProblem;
use crate::body::JointAngles;
use crate::data;
use crate::error::Result;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Joint names in the order of the moment-arm columns.
pub const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

/// Ranges of motion (Table 2.2), rad, order ankle (dorsiflexion +), knee (flexion +), hip (flexion +).
pub type Ranges = [[f64; 2]; 3];

/// One muscle's moment arm and length over one joint's range (the others at 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub muscle: String,
    /// Index in [`JOINTS`].
    pub joint: usize,
    pub angles_rad: Vec<f64>,
    pub moment_arms_m: Vec<f64>,
    pub lengths_m: Vec<f64>,
}

/// What the thesis claims of one curve (Appendix C, "Summary").
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurveCheck {
    pub muscle: String,
    pub joint: String,
    pub min_moment_arm_m: f64,
    pub max_moment_arm_m: f64,
    /// The moment arm keeps one sign (never 0) over the range.
    pub sign_kept: bool,
    /// Largest length change between neighbouring angles beyond what the moment arms explain, m.
    pub largest_jump_m: f64,
    pub length_continuous: bool,
}

/// A muscle's length at its Appendix C reference posture beside Arnold et al.'s.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LengthCheck {
    pub muscle: String,
    /// Ankle, knee, hip, deg.
    pub posture_deg: [f64; 3],
    pub length_m: f64,
    pub target_m: Option<f64>,
    /// Shortest and longest over the curves of the muscle, m.
    pub range_m: [f64; 2],
}

/// A length change between neighbours larger than this multiple of |r| Δθ (plus [`JUMP_FLOOR_M`]) is
/// a discontinuity: a smooth length changes by |r| Δθ to first order.
const JUMP_FACTOR: f64 = 2.0;
/// Floor of the continuity test, m (far below any real change at a 0.5° step).
const JUMP_FLOOR_M: f64 = 1e-6;

#[derive(Deserialize)]
struct RangeTable {
    hip: [f64; 2],
    knee: [f64; 2],
    ankle: [f64; 2],
}

#[derive(Deserialize)]
struct Table51Extras {
    range_of_motion_deg: RangeTable,
    target_lengths_m: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
struct Weights {
    specific_tension_n_per_cm2: f64,
    f_min_fraction_of_f_max: f64,
}

#[derive(Deserialize)]
struct Thesis {
    table_5_1_musculoskeletal_geometry: Table51Extras,
    cost_weights: Weights,
}

#[derive(Deserialize)]
struct Postures {
    reference_postures_deg: BTreeMap<String, toml::Value>,
}

fn thesis() -> Result<Thesis> {
    data::parse("thesis_tables.toml", data::THESIS_TOML)
}

/// Table 2.2's natural ranges of motion, rad.
pub fn natural_ranges() -> Result<Ranges> {
    let r = thesis()?.table_5_1_musculoskeletal_geometry.range_of_motion_deg;
    Ok([r.ankle, r.knee, r.hip].map(|[a, b]| [a.to_radians(), b.to_radians()]))
}

/// Every muscle's curve over every joint it crosses, `step_rad` apart.
pub fn curves(model: &MuscleModel, ranges: &Ranges, step_rad: f64) -> Vec<Curve> {
    let mut out = Vec::new();
    for (k, [lo, hi]) in ranges.iter().enumerate() {
        let n = ((hi - lo) / step_rad).round() as usize;
        let angles: Vec<f64> = (0..=n).map(|i| lo + (hi - lo) * i as f64 / n as f64).collect();
        let at: Vec<(Vec<f64>, Vec<[f64; 3]>)> = angles
            .iter()
            .map(|&a| {
                let mut j = [0.0; 3];
                j[k] = a;
                let joints = JointAngles {
                    ankle: j[0],
                    knee: j[1],
                    hip: j[2],
                };
                (model.lengths_m(joints), model.moment_arms_m(joints))
            })
            .collect();
        for (i, m) in model.muscles.iter().enumerate() {
            if m.spans()[k] {
                out.push(Curve {
                    muscle: m.name.clone(),
                    joint: k,
                    angles_rad: angles.clone(),
                    moment_arms_m: at.iter().map(|(_, r)| r[i][k]).collect(),
                    lengths_m: at.iter().map(|(l, _)| l[i]).collect(),
                });
            }
        }
    }
    out
}

/// The thesis' claims checked on one curve.
pub fn check(c: &Curve) -> CurveCheck {
    let (lo, hi) = c
        .moment_arms_m
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(*r), hi.max(*r))
        });
    let largest_jump_m = (1..c.angles_rad.len())
        .map(|i| {
            let dtheta = c.angles_rad[i] - c.angles_rad[i - 1];
            let explained = JUMP_FACTOR * c.moment_arms_m[i].abs().max(c.moment_arms_m[i - 1].abs()) * dtheta;
            ((c.lengths_m[i] - c.lengths_m[i - 1]).abs() - explained).max(0.0)
        })
        .fold(0.0, f64::max);
    CurveCheck {
        muscle: c.muscle.clone(),
        joint: JOINTS[c.joint].to_string(),
        min_moment_arm_m: lo,
        max_moment_arm_m: hi,
        sign_kept: lo > 0.0 || hi < 0.0,
        largest_jump_m,
        length_continuous: largest_jump_m <= JUMP_FLOOR_M,
    }
}

/// Lengths at the reference postures (src/data/muscles.toml) beside Arnold et al.'s targets, with
/// each muscle's length range over `curves`.
pub fn length_checks(model: &MuscleModel, curves: &[Curve]) -> Result<Vec<LengthCheck>> {
    let targets = thesis()?.table_5_1_musculoskeletal_geometry.target_lengths_m;
    let postures: Postures = data::parse("muscles.toml", data::MUSCLES_TOML)?;
    MUSCLE_ORDER
        .iter()
        .enumerate()
        .map(|(i, &name)| {
            let posture_deg: [f64; 3] = match postures.reference_postures_deg.get(name) {
                Some(v) => v
                    .clone()
                    .try_into()
                    .map_err(|e| crate::Error::Bug(format!("muscles.toml posture of {name}: {e}")))?,
                None => [0.0; 3],
            };
            let [a, k, h] = posture_deg.map(f64::to_radians);
            let length_m = model.lengths_m(JointAngles {
                ankle: a,
                knee: k,
                hip: h,
            })[i];
            let lengths = curves
                .iter()
                .filter(|c| c.muscle == name)
                .flat_map(|c| c.lengths_m.iter().copied());
            let range_m = lengths.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], l| [lo.min(l), hi.max(l)]);
            Ok(LengthCheck {
                muscle: name.to_string(),
                posture_deg,
                length_m,
                target_m: targets.get(name).copied(),
                range_m,
            })
        })
        .collect()
}

/// The muscles' strengths: F_max = Γ PCSA (eq 5.10, Γ = 61 N/cm² after Arnold et al.) and
/// F_min = 5 % F_max (section 5.2.1), N, with the moment arms `moment_arms_m` (m, muscle × joint)
/// of one instant.
///
/// ```
/// use sts_lab::muscles::{ranges::sharing_problem, MuscleModel, NEUTRAL};
/// let m = MuscleModel::thesis(0.4386, 0.3685).unwrap();
/// let p = sharing_problem(&m, m.moment_arms_m(NEUTRAL)).unwrap();
/// // vasti: 23.7 + 16.8 + 37.0 cm² (Arnold et al.) x 61 N/cm²
/// assert!((p.f_max_n[2] - 77.5 * 61.0).abs() < 1e-9 && (p.f_min_n[2] - 0.05 * 77.5 * 61.0).abs() < 1e-9);
/// ```
pub fn sharing_problem(model: &MuscleModel, moment_arms_m: Vec<[f64; 3]>) -> Result<SharingProblem> {
    let w = thesis()?.cost_weights;
    let pcsa_cm2: Vec<f64> = model.muscles.iter().map(|m| m.pcsa_cm2).collect();
    let f_max_n: Vec<f64> = pcsa_cm2.iter().map(|a| w.specific_tension_n_per_cm2 * a).collect();
    Ok(SharingProblem {
        moment_arms_m,
        f_min_n: f_max_n.iter().map(|f| w.f_min_fraction_of_f_max * f).collect(),
        f_max_n,
        pcsa_cm2,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscles::NEUTRAL;
    use nalgebra::Vector3;

    fn model() -> MuscleModel {
        // de Leva's reference female (the prediction model's subject): leg 43.86 cm, thigh 36.85 cm
        MuscleModel::thesis(0.4386, 0.3685).unwrap()
    }

    /// A straight one-joint muscle's moment arm is the distance from the joint axis (lab Z) to its
    /// line of action: soleus about the ankle from the posed points, by the cross product.
    #[test]
    fn straight_muscle_moment_arm_is_the_perpendicular_distance() {
        let m = model();
        let soleus = &m.muscles[7];
        for deg in [-40.0, -10.0, 0.0, 15.0] {
            let j = JointAngles {
                ankle: f64::to_radians(deg),
                ..NEUTRAL
            };
            let pose = m.pose(j);
            let points: Vec<Vector3<f64>> = soleus
                .path
                .iter()
                .map(|p| match p {
                    crate::muscles::PathPoint::Point { frame, p_m } => pose.point(*frame, *p_m),
                    _ => unreachable!("soleus is two points"),
                })
                .collect();
            let u = (points[0] - points[1]).normalize();
            let distance = (points[1].cross(&u)).z.abs(); // the ankle is the origin
            let r = m.moment_arms_m(j)[7][0];
            assert!((r.abs() - distance).abs() < 1e-8, "{deg}: {r} vs {distance}");
            assert!(r < 0.0, "soleus plantarflexes"); // positive = dorsiflexion
        }
    }

    /// The thesis' claims over Table 2.2's ranges at a 0.5° step: every moment arm keeps its sign,
    /// every length is continuous; the anatomy's signs (flexors +, extensors −, dorsiflexors +).
    #[test]
    fn moment_arms_keep_their_sign_over_the_ranges() {
        let m = model();
        let cs = curves(&m, &natural_ranges().unwrap(), 0.5f64.to_radians());
        assert_eq!(cs.len(), 13); // 10 muscles, 3 of them (rectus femoris, hamstrings, gastrocnemius) across two joints
        let expected_sign = |muscle: &str, joint: usize| match (muscle, joint) {
            ("iliopsoas" | "rectus_femoris", 2) | ("hamstrings" | "gastrocnemius", 1) | ("tibialis_anterior", 0) => 1.0,
            _ => -1.0,
        };
        for c in &cs {
            let k = check(c);
            assert!(k.length_continuous, "{k:?}");
            assert!(k.sign_kept, "{k:?}");
            assert_eq!(k.min_moment_arm_m.signum(), expected_sign(&c.muscle, c.joint), "{k:?}");
        }
    }

    /// A planted discontinuity is caught: the continuity check can fail.
    #[test]
    fn a_length_jump_is_caught() {
        let c = Curve {
            muscle: "test".into(),
            joint: 1,
            angles_rad: vec![0.0, 0.01, 0.02],
            moment_arms_m: vec![0.04; 3],
            lengths_m: vec![0.3, 0.3004, 0.31],
        };
        let k = check(&c);
        assert!(!k.length_continuous && (k.largest_jump_m - (0.0096 - 0.0008)).abs() < 1e-12);
    }
}
