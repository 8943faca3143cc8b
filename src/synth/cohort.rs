//! The planted participants: bodies (de Leva), pelvises (reference pelvis of the eq 4.1 type, scaled,
//! with individual variation) and buttocks (Kelvin-Voigt, Mooney-Rivlin, scattered around the
//! population truth of Table 4.1).

use super::random::{lognormal, normal};
use crate::anatomy::{pelvis_type, scale_body, Body, Pelvis, PelvisType, Sex};
use crate::contact::{KelvinVoigt, Spring};
use crate::error::{Error, Result};
use crate::experiment::SynthConfig;
use crate::io::Participant;
use rand_chacha::ChaCha8Rng;

/// Lowest stretch the twin asks of the buttocks (sitting and the seated support): 70 % compression,
/// beyond the -27 % to -54 % Linder-Ganz et al. report (section 4.1.4) and above the stretch where a
/// Mooney-Rivlin spring stops stiffening.
pub const MIN_SITTING_STRETCH: f64 = 0.3;

/// A participant with everything the twin plants.
#[derive(Debug, Clone)]
pub struct Subject {
    pub participant: Participant,
    pub body: Body,
    pub pelvis_type: PelvisType,
    /// Scale of the reference pelvis: [anterior-posterior and superior-inferior, medio-lateral].
    pub pelvis_scale: [f64; 2],
    /// The participant's pelvis (pelvis frame, m).
    pub pelvis: Pelvis,
    pub buttocks: KelvinVoigt,
    /// Fraction of body weight on the buttocks when sitting still.
    pub seated_load_fraction: f64,
    /// Stretch λ of the buttocks when sitting still.
    pub sitting_stretch: f64,
}

impl Subject {
    /// Body weight, N.
    pub fn weight_n(&self, g: f64) -> f64 {
        self.body.mass_kg * g
    }
}

/// Draw the planted parameters of one participant.
pub fn draw_subject(p: &Participant, cfg: &SynthConfig, rng: &mut ChaCha8Rng) -> Result<Subject> {
    let body = scale_body(p.sex, p.height_m, p.mass_kg)?;
    let pc = &cfg.pelvis;
    let ptype = pelvis_type(p.sex, p.height_m, p.mass_kg);
    let nominal = match ptype {
        PelvisType::Female => pc.nominal_height_female_m,
        PelvisType::SmallerMale => pc.nominal_height_smaller_male_m,
        PelvisType::LargerMale => pc.nominal_height_larger_male_m,
    };
    let k = p.height_m / nominal;
    let scale = [
        k * (1.0 + normal(rng, 0.0, pc.scale_sd)),
        k * (1.0 + normal(rng, 0.0, pc.scale_sd)),
    ];
    let mut pelvis = Pelvis::reference(ptype)?.scaled(scale[0], scale[1]);
    // the IT deviates a little from the scaled reference, symmetrically
    let dev = [
        normal(rng, 0.0, pc.it_sd_m),
        normal(rng, 0.0, pc.it_sd_m),
        normal(rng, 0.0, pc.it_sd_m),
    ];
    pelvis.r_it = [
        pelvis.r_it[0] + dev[0],
        pelvis.r_it[1] + dev[1],
        pelvis.r_it[2] + dev[2],
    ];
    pelvis.l_it = [
        pelvis.l_it[0] + dev[0],
        pelvis.l_it[1] + dev[1],
        pelvis.l_it[2] - dev[2],
    ];

    let b = &cfg.buttocks;
    let (l_mean, frac_mean) = match p.sex {
        Sex::Female => (b.undeformed_thickness_female_m, b.seated_load_fraction_female),
        Sex::Male => (b.undeformed_thickness_male_m, b.seated_load_fraction_male),
    };
    // one stiffness scale per participant: the same tissue law, stiffer or softer (assumed)
    let stiffness = lognormal(rng, 1.0, b.scatter_cv);
    let spring = Spring::MooneyRivlin {
        mu1_n: stiffness * b.mu1_n,
        mu2_n: stiffness * b.mu2_n,
    };
    let buttocks = KelvinVoigt {
        spring,
        c_ns_per_m: lognormal(rng, b.c_ns_per_m, b.scatter_cv * b.c_ns_per_m),
        undeformed_thickness_m: normal(rng, l_mean, b.undeformed_thickness_sd_m).max(0.5 * l_mean),
    };
    let [lo, hi] = b.seated_load_fraction_range;
    let frac = normal(rng, frac_mean, b.seated_load_fraction_sd).clamp(lo, hi);
    let weight = body.mass_kg * cfg.gravity_m_s2;
    let sitting_stretch = buttocks
        .spring
        .stretch_for_force(-frac * weight, MIN_SITTING_STRETCH, buttocks.undeformed_thickness_m)
        .ok_or_else(|| Error::Bug(format!("{}: buttocks cannot carry {:.0} N", p.id, frac * weight)))?;
    Ok(Subject {
        participant: p.clone(),
        body,
        pelvis_type: ptype,
        pelvis_scale: scale,
        pelvis,
        buttocks,
        seated_load_fraction: frac,
        sitting_stretch,
    })
}
