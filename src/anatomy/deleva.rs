//! de Leva (1996) segment inertia parameters, scaled to a participant's stature and mass, assembled
//! into the three-link sagittal model (feet fixed; leg, thigh per leg; head-arms-trunk).

use crate::data::{self, BODY_ASSUMED_TOML, DELEVA_TOML};
use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;

/// Sex, for the de Leva table and the pelvis type (eq 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sex {
    Female,
    Male,
}

impl Sex {
    /// The word participants.csv uses: `female` or `male`.
    pub fn key(self) -> &'static str {
        match self {
            Sex::Female => "female",
            Sex::Male => "male",
        }
    }
}

impl std::str::FromStr for Sex {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "female" | "f" => Ok(Sex::Female),
            "male" | "m" => Ok(Sex::Male),
            other => Err(Error::rejected(format!("expected 'female' or 'male', found '{other}'"))),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
struct TableSegment {
    length_mm: f64,
    mass_pct: f64,
    com_pct: f64,
    r_transverse_pct: f64,
}

#[derive(Debug, Deserialize)]
struct DeLevaTable {
    reference_stature_m: f64,
    reference_stature_male_m: f64,
    segments: BTreeMap<String, TableSegment>,
    segments_male: BTreeMap<String, TableSegment>,
}

#[derive(Debug, Deserialize)]
struct BodyAssumed {
    ankle_height_per_stature: f64,
    heel_fraction_of_foot: f64,
    foot_com_height_per_ankle_height: f64,
    arms_along_trunk_fraction: f64,
    knee_width_per_stature: f64,
    malleolus_medial_per_stature: f64,
    gt_lateral_per_stature: f64,
}

/// One rigid link of the sagittal model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    /// Mass, kg (per leg for the leg and thigh).
    pub mass_kg: f64,
    /// Joint-to-joint length, m.
    pub length_m: f64,
    /// Centre of mass from the distal joint along the segment, m.
    pub com_m: f64,
    /// Moment of inertia about the CoM for rotation in the sagittal plane, kg m².
    pub inertia_kgm2: f64,
}

/// The foot (fixed to the ground), per foot.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Foot {
    pub mass_kg: f64,
    /// Heel behind the ankle joint centre, m.
    pub heel_m: f64,
    /// Toe tip in front of the ankle joint centre, m.
    pub toe_m: f64,
    /// Ankle joint centre above the floor, m.
    pub ankle_height_m: f64,
    /// Foot CoM relative to the ankle joint centre (anterior, up), m.
    pub com_m: [f64; 2],
}

/// Lateral offsets of the landmarks used in the lab's marker set, m (positive = lateral).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LandmarkOffsets {
    pub knee_half_width_m: f64,
    pub malleolus_medial_m: f64,
    pub gt_lateral_m: f64,
}

/// A participant's three-link body.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Body {
    pub mass_kg: f64,
    pub stature_m: f64,
    pub foot: Foot,
    pub leg: Segment,
    pub thigh: Segment,
    /// Head, arms (crossed on the chest) and trunk, from the mid-hip point.
    pub hat: Segment,
    pub landmarks: LandmarkOffsets,
}

impl Body {
    /// Sum of all segment masses (two feet, two legs, two thighs, HAT), kg.
    pub fn segment_mass_kg(&self) -> f64 {
        2.0 * (self.foot.mass_kg + self.leg.mass_kg + self.thigh.mass_kg) + self.hat.mass_kg
    }
}

fn seg<'a>(table: &'a BTreeMap<String, TableSegment>, name: &str) -> Result<&'a TableSegment> {
    table
        .get(name)
        .ok_or_else(|| Error::Bug(format!("de Leva table lacks segment {name}")))
}

/// A de Leva segment scaled to stature and mass; `com_m` measured from the SECOND endpoint of the
/// table (de Leva gives the CoM from the first, proximal one).
fn scaled(s: &TableSegment, stature_ratio: f64, mass_kg: f64) -> Segment {
    let length_m = s.length_mm / 1000.0 * stature_ratio;
    let mass = s.mass_pct / 100.0 * mass_kg;
    let r = s.r_transverse_pct / 100.0 * length_m;
    Segment {
        mass_kg: mass,
        length_m,
        com_m: length_m * (1.0 - s.com_pct / 100.0),
        inertia_kgm2: mass * r * r,
    }
}

/// Scale de Leva's table (female or male) to a participant.
///
/// Lengths scale with stature / reference stature, masses are the table's fractions of body mass,
/// radii of gyration the table's fractions of the scaled length (`r_transverse`, rotation about the
/// medio-lateral axis). The HAT joins head, trunk (CERV-MIDH) and both arms; the arm mass is the
/// table's closure (100 % minus all other segments) placed on the trunk line (crossed arms, assumed).
///
/// ```
/// use sts_lab::anatomy::{scale_body, Sex};
/// let b = scale_body(Sex::Female, 1.735, 61.9).unwrap();   // de Leva's female reference subject
/// assert!((b.thigh.length_m - 0.3685).abs() < 1e-12);
/// ```
pub fn scale_body(sex: Sex, stature_m: f64, mass_kg: f64) -> Result<Body> {
    if !((0.5..2.5).contains(&stature_m) && (10.0..300.0).contains(&mass_kg)) {
        return Err(Error::Usage(format!(
            "stature {stature_m} m and mass {mass_kg} kg: expected 0.5-2.5 m and 10-300 kg"
        )));
    }
    let t: DeLevaTable = data::parse("deleva.toml", DELEVA_TOML)?;
    let a: BodyAssumed = data::parse("body_assumed.toml", BODY_ASSUMED_TOML)?;
    let (table, ref_stature) = match sex {
        Sex::Female => (&t.segments, t.reference_stature_m),
        Sex::Male => (&t.segments_male, t.reference_stature_male_m),
    };
    let k = stature_m / ref_stature;
    let foot_t = seg(table, "foot")?;
    let thigh = scaled(seg(table, "thigh")?, k, mass_kg);
    let leg = scaled(seg(table, "shank")?, k, mass_kg);
    let head = scaled(seg(table, "head_vert_cerv")?, k, mass_kg);
    let trunk = scaled(seg(table, "trunk_cerv_midh")?, k, mass_kg);
    let foot_len = foot_t.length_mm / 1000.0 * k;
    let foot_mass = foot_t.mass_pct / 100.0 * mass_kg;
    let ankle_h = a.ankle_height_per_stature * stature_m;
    let heel = a.heel_fraction_of_foot * foot_len;
    let foot = Foot {
        mass_kg: foot_mass,
        heel_m: heel,
        toe_m: foot_len - heel,
        ankle_height_m: ankle_h,
        com_m: [
            foot_t.com_pct / 100.0 * foot_len - heel,
            (a.foot_com_height_per_ankle_height - 1.0) * ankle_h,
        ],
    };
    let arms_mass = mass_kg - 2.0 * (foot_mass + leg.mass_kg + thigh.mass_kg) - head.mass_kg - trunk.mass_kg;
    // HAT points along the trunk line from the mid-hip (MIDH) point: trunk CoM, arms, head CoM.
    let parts = [
        (trunk.mass_kg, trunk.com_m, trunk.inertia_kgm2),
        (arms_mass, a.arms_along_trunk_fraction * trunk.length_m, 0.0),
        (head.mass_kg, trunk.length_m + head.com_m, head.inertia_kgm2),
    ];
    let hat_mass: f64 = parts.iter().map(|p| p.0).sum();
    let hat_com = parts.iter().map(|p| p.0 * p.1).sum::<f64>() / hat_mass;
    let hat_inertia = parts.iter().map(|&(m, d, i)| i + m * (d - hat_com).powi(2)).sum();
    let hat = Segment {
        mass_kg: hat_mass,
        length_m: trunk.length_m + head.length_m,
        com_m: hat_com,
        inertia_kgm2: hat_inertia,
    };
    let landmarks = LandmarkOffsets {
        knee_half_width_m: 0.5 * a.knee_width_per_stature * stature_m,
        malleolus_medial_m: a.malleolus_medial_per_stature * stature_m,
        gt_lateral_m: a.gt_lateral_per_stature * stature_m,
    };
    Ok(Body {
        mass_kg,
        stature_m,
        foot,
        leg,
        thigh,
        hat,
        landmarks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At de Leva's reference subject (female: 1.735 m, 61.9 kg) the scaled segments are the table's
    /// own numbers, worked by hand from Table 4.
    #[test]
    fn reference_subject_reproduces_table() {
        let b = scale_body(Sex::Female, 1.735, 61.9).unwrap();
        assert!((b.thigh.length_m - 0.3685).abs() < 1e-12);
        assert!((b.thigh.mass_kg - 0.1478 * 61.9).abs() < 1e-12);
        // thigh CoM 36.12 % from the hip => 63.88 % of 0.3685 m from the knee
        assert!((b.thigh.com_m - 0.6388 * 0.3685).abs() < 1e-12);
        // inertia = m (r L)^2 with r = 36.4 %
        assert!((b.thigh.inertia_kgm2 - 0.1478 * 61.9 * (0.364 * 0.3685f64).powi(2)).abs() < 1e-12);
        assert!((b.leg.length_m - 0.4386).abs() < 1e-12);
        assert!((b.leg.com_m - (1.0 - 0.4352) * 0.4386).abs() < 1e-12);
        // HAT = head + trunk + arms
        assert!((b.hat.length_m - (0.6148 + 0.2437)).abs() < 1e-12);
        // arms = closure of the table: 100 - 6.68 - 42.57 - 2 (14.78 + 4.81 + 1.29) = 8.99 %
        let arms = b.hat.mass_kg - (0.0668 + 0.4257) * 61.9;
        assert!((arms - 0.0899 * 61.9).abs() < 1e-9);
    }

    #[test]
    fn scaling_is_linear_in_stature_and_mass() {
        let a = scale_body(Sex::Male, 1.741, 73.0).unwrap();
        let b = scale_body(Sex::Male, 2.0 * 0.8705, 146.0).unwrap();
        assert!((a.thigh.length_m - 0.4222).abs() < 1e-12);
        assert!((b.thigh.length_m - 0.4222).abs() < 1e-12);
        assert!((b.thigh.mass_kg - 2.0 * a.thigh.mass_kg).abs() < 1e-12);
        let c = scale_body(Sex::Male, 1.741 * 1.1, 73.0).unwrap();
        assert!((c.hat.length_m - 1.1 * a.hat.length_m).abs() < 1e-12);
        assert!((c.hat.inertia_kgm2 - 1.21 * a.hat.inertia_kgm2).abs() < 1e-9);
    }

    #[test]
    fn implausible_body_is_an_error() {
        assert!(scale_body(Sex::Female, 17.0, 60.0).is_err());
        assert!(scale_body(Sex::Female, 1.7, f64::NAN).is_err());
    }
}
