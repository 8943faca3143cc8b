//! The reference pelvis (section 4.1.3): pelvis type by eq 4.1, left landmarks reflected to the right,
//! anisotropic scaling. Frame: origin at the mid-ASIS point, x anterior, y superior, z right (m).

use crate::data::{self, PELVIS_TOML};
use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;

use super::Sex;

/// Reynolds et al.'s three pelvis types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PelvisType {
    Female,
    SmallerMale,
    LargerMale,
}

impl PelvisType {
    /// Key of this type in the reference table.
    pub fn key(self) -> &'static str {
        match self {
            PelvisType::Female => "female",
            PelvisType::SmallerMale => "smaller_male",
            PelvisType::LargerMale => "larger_male",
        }
    }
}

/// Constants of eq 4.1: larger male when stature > (1657 kg - mass) / (883 kg/m).
const EQ_4_1_MASS_KG: f64 = 1657.0;
const EQ_4_1_KG_PER_M: f64 = 883.0;

/// Pelvis type by eq 4.1 from sex, stature (m) and mass (kg).
///
/// ```
/// use sts_lab::anatomy::{pelvis_type, PelvisType, Sex};
/// assert_eq!(pelvis_type(Sex::Male, 1.91, 83.9), PelvisType::LargerMale);
/// ```
pub fn pelvis_type(sex: Sex, stature_m: f64, mass_kg: f64) -> PelvisType {
    match sex {
        Sex::Female => PelvisType::Female,
        Sex::Male if stature_m > (EQ_4_1_MASS_KG - mass_kg) / EQ_4_1_KG_PER_M => PelvisType::LargerMale,
        Sex::Male => PelvisType::SmallerMale,
    }
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct TypeRow {
    L_ASIS: [f64; 3],
    L_PSIS: [f64; 3],
    L_HJC: [f64; 3],
    L_IT: [f64; 3],
}

#[derive(Deserialize)]
struct PelvisTable {
    types: BTreeMap<String, TypeRow>,
}

/// Pelvis landmarks in the pelvis frame (m), both sides.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pelvis {
    pub r_asis: [f64; 3],
    pub l_asis: [f64; 3],
    pub r_psis: [f64; 3],
    pub l_psis: [f64; 3],
    pub r_hjc: [f64; 3],
    pub l_hjc: [f64; 3],
    pub r_it: [f64; 3],
    pub l_it: [f64; 3],
}

fn reflect(p: [f64; 3]) -> [f64; 3] {
    [p[0], p[1], -p[2]]
}

impl Pelvis {
    /// The reference pelvis of a type, its left landmarks reflected across the sagittal plane.
    pub fn reference(t: PelvisType) -> Result<Pelvis> {
        let table: PelvisTable = data::parse("pelvis_reference.toml", PELVIS_TOML)?;
        let row = table
            .types
            .get(t.key())
            .ok_or_else(|| Error::Bug(format!("reference pelvis lacks type {}", t.key())))?;
        Ok(Pelvis {
            r_asis: reflect(row.L_ASIS),
            l_asis: row.L_ASIS,
            r_psis: reflect(row.L_PSIS),
            l_psis: row.L_PSIS,
            r_hjc: reflect(row.L_HJC),
            l_hjc: row.L_HJC,
            r_it: reflect(row.L_IT),
            l_it: row.L_IT,
        })
    }

    /// Apply `f` to every landmark.
    pub fn map(&self, f: impl Fn([f64; 3]) -> [f64; 3]) -> Pelvis {
        Pelvis {
            r_asis: f(self.r_asis),
            l_asis: f(self.l_asis),
            r_psis: f(self.r_psis),
            l_psis: f(self.l_psis),
            r_hjc: f(self.r_hjc),
            l_hjc: f(self.l_hjc),
            r_it: f(self.r_it),
            l_it: f(self.l_it),
        }
    }

    /// Scale anterior-posterior and superior-inferior by `ap`, medio-lateral by `ml` (section 4.1.3).
    pub fn scaled(&self, ap: f64, ml: f64) -> Pelvis {
        self.map(|p| [p[0] * ap, p[1] * ap, p[2] * ml])
    }

    /// Distance from the mid-ASIS to the mid-PSIS point, m (the AP scaling measure).
    pub fn asis_psis_m(&self) -> f64 {
        asis_psis_m(self.r_asis, self.l_asis, self.r_psis, self.l_psis)
    }

    /// Inter-ASIS distance, m (the ML scaling measure).
    pub fn inter_asis_m(&self) -> f64 {
        dist(self.r_asis, self.l_asis)
    }
}

/// Distance from the mid-ASIS to the mid-PSIS point of four spine positions, m.
pub fn asis_psis_m(r_asis: [f64; 3], l_asis: [f64; 3], r_psis: [f64; 3], l_psis: [f64; 3]) -> f64 {
    dist(mid(r_asis, l_asis), mid(r_psis, l_psis))
}

/// Euclidean distance of two points, m.
pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Mid-point of two points.
pub fn mid(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq 4.1 boundary worked by hand: for mass 70 kg the boundary stature is (1657-70)/883 = 1.797282 m.
    #[test]
    fn eq_4_1_boundary() {
        let boundary = (1657.0 - 70.0) / 883.0;
        assert_eq!(pelvis_type(Sex::Male, boundary + 1e-9, 70.0), PelvisType::LargerMale);
        assert_eq!(pelvis_type(Sex::Male, boundary, 70.0), PelvisType::SmallerMale);
        assert_eq!(pelvis_type(Sex::Female, 2.2, 120.0), PelvisType::Female);
        // Table A.1: P02 (1.80 m, 72 kg) boundary 1.795 m -> larger; P10 (1.80 m, 70 kg) -> larger
        assert_eq!(pelvis_type(Sex::Male, 1.80, 72.0), PelvisType::LargerMale);
        assert_eq!(pelvis_type(Sex::Male, 1.79, 80.0), PelvisType::LargerMale);
        assert_eq!(pelvis_type(Sex::Male, 1.70, 70.0), PelvisType::SmallerMale);
    }

    #[test]
    fn reflection_and_scaling() {
        let p = Pelvis::reference(PelvisType::Female).unwrap();
        assert_eq!(p.r_asis, [0.0, 0.0, 0.128]);
        assert_eq!(p.l_it, [-0.106, -0.12, -0.062]);
        assert_eq!(p.r_it, [-0.106, -0.12, 0.062]);
        assert!((p.inter_asis_m() - 0.256).abs() < 1e-12);
        // mid-ASIS (0,0,0) to mid-PSIS (-0.135,0,0)
        assert!((p.asis_psis_m() - 0.135).abs() < 1e-12);
        let s = p.scaled(1.1, 0.9);
        assert!((s.asis_psis_m() - 0.1485).abs() < 1e-12);
        assert!((s.inter_asis_m() - 0.2304).abs() < 1e-12);
        assert!((s.r_it[1] + 0.132).abs() < 1e-12);
    }
}
