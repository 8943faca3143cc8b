//! The experiment definition (`experiments/*.toml`): the digital twin's cohort and lab (`[synth]`),
//! the fit's settings (`[fit_buttocks]`), the routine's (`[predict]`) and the `[departures]` every
//! stage runs with. The stages read it once; fit-buttocks and predict never depend on the twin.
//! [`load`] reads one from disk, or the copy embedded in the binary, with everything it names.

mod loaded;
pub use loaded::{load, Loaded, EMBEDDED};

use crate::contact::population::MAX_RESAMPLES;
use crate::departures::{Choices, Scope};
use crate::error::{Error, Location, Result};
use crate::io::lab::toml_error;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A defect planted in a trial (section 4.1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DefectKind {
    None,
    /// Too much movement while sitting for event0 to be discerned.
    SittingMovement,
    /// Too much movement while standing for quiet standing (event5's reference) to be discerned.
    StandingMovement,
    /// A forward push of the feet against the seat before rising puts the F_X maximum before event0.
    EventsOutOfOrder,
    /// A required landmark occluded for longer than the gap filler may bridge.
    LongGap,
}

impl DefectKind {
    /// The label written in the truth files.
    pub fn label(self) -> &'static str {
        match self {
            DefectKind::None => "none",
            DefectKind::SittingMovement => "sitting_movement",
            DefectKind::StandingMovement => "standing_movement",
            DefectKind::EventsOutOfOrder => "events_out_of_order",
            DefectKind::LongGap => "long_gap",
        }
    }
}

/// A (mean, sd) pair.
pub type MeanSd = [f64; 2];

#[derive(Debug, Clone, Deserialize)]
pub struct ButtocksConfig {
    pub mu1_n: f64,
    pub mu2_n: f64,
    pub c_ns_per_m: f64,
    pub scatter_cv: f64,
    pub undeformed_thickness_female_m: f64,
    pub undeformed_thickness_male_m: f64,
    pub undeformed_thickness_sd_m: f64,
    pub seated_load_fraction_female: f64,
    pub seated_load_fraction_male: f64,
    pub seated_load_fraction_sd: f64,
    pub seated_load_fraction_range: [f64; 2],
}

#[derive(Debug, Clone, Deserialize)]
pub struct PelvisConfig {
    pub nominal_height_female_m: f64,
    pub nominal_height_smaller_male_m: f64,
    pub nominal_height_larger_male_m: f64,
    pub scale_sd: f64,
    pub it_sd_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct TimingConfig {
    pub interval_mean_s: [f64; 5],
    pub interval_sd_s: [f64; 5],
    pub interval_min_s: [f64; 5],
    pub interval_max_s: [f64; 5],
    pub onset_s: [f64; 2],
    pub standing_tail_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct PostureConfig {
    pub shank_sitting_deg: MeanSd,
    pub hat_peak_flexion_deg: MeanSd,
    pub knee_standing_deg: MeanSd,
    pub hat_standing_deg: MeanSd,
    pub pelvis_tilt_ratio: f64,
    pub cop_sitting_from_ankle_m: MeanSd,
    pub cop_standing_from_ankle_m: MeanSd,
    pub feet_from_plate_centre_m: MeanSd,
    pub it_bump_m: MeanSd,
}

#[derive(Debug, Clone, Deserialize)]
pub struct SwayConfig {
    pub sitting_hat_deg: f64,
    pub standing_hip_m: f64,
    pub frequency_hz: [f64; 2],
    pub breathing_it_m: f64,
    pub defect_sitting_hat_deg: f64,
    pub defect_sitting_until_s: f64,
    pub defect_sitting_cop_m: f64,
    pub defect_standing_bob_m: f64,
    pub defect_frequency_hz: [f64; 2],
    pub defect_push_n: f64,
    pub defect_push_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct MarkerConfig {
    pub thigh: Vec<[f64; 3]>,
    pub leg: Vec<[f64; 3]>,
    pub foot: Vec<[f64; 3]>,
    pub sacrum: Vec<[f64; 3]>,
    pub chair: Vec<[f64; 3]>,
    pub chair_com: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
pub struct ShapeConfig {
    pub initiation_flexion_share: f64,
    pub initiation_min_s: f64,
    pub hat_peak_after_e2_s: f64,
    pub hat_flexion_start_before_e2_s: f64,
    pub hat_top_speed_before_e2_s: f64,
    pub hat_extension_end_after_e5_s: f64,
    pub com_forward_end_after_e4_s: f64,
    pub transfer_share: f64,
    pub transfer_start_before_e2_s: f64,
    pub transfer_top_speed_after_e2_s: f64,
    pub ascent_start_before_e2_s: f64,
    pub ascent_end_after_e4_s: f64,
    pub ascent_top_speed_after_e3_s: f64,
    pub handover_s: f64,
    pub support_knot_s: f64,
    pub cop_margin_m: f64,
    pub cop_back_m: f64,
    pub cop_back_half_s: f64,
    pub feet_min_load_fraction: f64,
    pub seat_hold_blend_s: f64,
    pub seat_shear_ratio: f64,
    pub cop_at_seat_off_toe_fraction: f64,
    pub bump_before_e2_s: f64,
    pub bump_half_width_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct NoiseConfig {
    pub marker_sd_m: f64,
    pub amplifier_sd_v: f64,
    pub amplifier_offset_sd_v: f64,
    pub occlusions_per_trial: [usize; 2],
    pub occlusion_s: [f64; 2],
    pub long_gap_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct SynthConfig {
    pub seed: u64,
    pub duration_s: f64,
    pub gravity_m_s2: f64,
    pub trials_min: usize,
    pub trials_max: usize,
    pub trials_total: usize,
    pub defective_total: usize,
    pub defect_kinds: Vec<DefectKind>,
    pub buttocks: ButtocksConfig,
    pub pelvis: PelvisConfig,
    pub timing: TimingConfig,
    pub posture: PostureConfig,
    pub sway: SwayConfig,
    pub markers: MarkerConfig,
    pub noise: NoiseConfig,
    pub shape: ShapeConfig,
}

/// An experiment file.
#[derive(Debug, Clone, Deserialize)]
pub struct Experiment {
    pub name: String,
    /// participants.csv, relative to the experiment file.
    pub participants: PathBuf,
    /// lab.toml, relative to the experiment file.
    pub lab: PathBuf,
    pub synth: SynthConfig,
    pub fit_buttocks: crate::contact::population::FitButtocksConfig,
    pub predict: PredictConfig,
    /// `[departures]` as written (keys of src/data/departures.toml).
    #[serde(default, rename = "departures")]
    departures_table: toml::Table,
    /// The alternatives chosen in `[departures]` (defaults elsewhere).
    #[serde(skip)]
    pub departures: crate::departures::Choices,
}

/// `[predict]`: the optimisation routine of the prediction (section 3.2.3).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
pub struct PredictConfig {
    #[serde(flatten)]
    pub routine: crate::predict::routine::RoutineSettings,
}

impl Experiment {
    /// Parse experiment text (errors name `path` and the line).
    pub fn parse(text: &str, path: &Path) -> Result<Experiment> {
        let mut e: Experiment = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
        e.departures = Choices::parse(&e.departures_table, path, Scope::Experiment)?;
        e.fit_buttocks.fit.fit_thickness_factor = e
            .departures
            .is(crate::departures::Key::ThicknessFactor, "fitted_kappa")?;
        let s = &e.synth;
        let bad = |m: &str| Err(Error::input(Location::file(path), m.to_string()));
        if s.trials_min == 0 || s.trials_min > s.trials_max || s.trials_max > 1000 {
            return bad("[synth] trials_min/trials_max: expected 1 <= min <= max <= 1000");
        }
        if s.trials_total > 100_000 || s.defective_total > s.trials_total {
            return bad("[synth] trials_total/defective_total: expected defective <= total <= 100000");
        }
        if !(s.duration_s > 4.0 && s.duration_s <= 600.0) {
            return bad("[synth] duration_s: expected more than 4 s (sitting, rising and 1 s of quiet standing) and at most 600 s");
        }
        if s.defect_kinds.is_empty() && s.defective_total > 0 {
            return bad("[synth] defect_kinds: expected at least one kind when defective_total > 0");
        }
        let (f, c) = (&e.fit_buttocks.fit, &e.fit_buttocks.choice);
        if f.ogden_alpha_starts.is_empty() {
            return bad("[fit_buttocks] ogden_alpha_starts: expected at least one starting exponent");
        }
        if f.damping_min_ns_per_m.is_nan() || f.damping_min_ns_per_m < 0.0 {
            return bad("[fit_buttocks] damping_min_ns_per_m: expected a non-negative number (N s/m)");
        }
        if !(f.max_seconds > 0.0 && f.max_seconds <= 1e6 && (1..=10_000_000).contains(&f.max_iterations)) {
            return bad(
                "[fit_buttocks] max_seconds and max_iterations: expected positive numbers (at most 10^6 s and 10^7 iterations)",
            );
        }
        if !(c.error_ratio_max >= 1.0 && c.error_ratio_max.is_finite()) {
            return bad("[fit_buttocks] error_ratio_max: expected a finite ratio of at least 1 (the lowest error's own model has ratio 1)");
        }
        if f.ogden_alpha_starts.len() > 100 || f.memory > 1000 || c.monotone_grid_points > 100_000 {
            return bad("[fit_buttocks] ogden_alpha_starts, memory, monotone_grid_points: expected at most 100, 1000 and 100000");
        }
        // 10^4 resamples give percentile intervals to well within their Monte Carlo error (Efron &
        // Tibshirani 1993, ch. 13 and 19, ask for 1000 or more); 10^5 bounds the work
        if e.fit_buttocks.bootstrap.bootstrap_resamples > MAX_RESAMPLES {
            return bad(&format!(
                "[fit_buttocks] bootstrap_resamples: expected at most {MAX_RESAMPLES}"
            ));
        }
        if f.thickness_factor_max.is_nan() || f.thickness_factor_max <= 1.0 {
            return bad("[fit_buttocks] thickness_factor_max: expected a number above 1");
        }
        if !(c.significance > 0.0 && c.significance < 1.0) || c.monotone_grid_points < 2 || f.memory == 0 {
            return bad("[fit_buttocks] significance in (0, 1), monotone_grid_points >= 2 and memory >= 1 expected");
        }
        if let Err(key) = e.predict.routine.check() {
            return bad(&format!("[predict] {key}: out of range (see experiments/default.toml)"));
        }
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFAULT: &str = include_str!("../../experiments/default.toml");

    /// A bad value in a section read into several structs is named at its own line, column and
    /// key, the line found by hand in the text.
    #[test]
    fn bad_values_are_named_at_their_key() {
        for (key, bad, table) in [
            ("max_degree", "\"ten\"", "[predict]"),
            ("significance", "true", "[fit_buttocks]"),
        ] {
            let (k, line) = DEFAULT
                .lines()
                .enumerate()
                .find(|(_, l)| l.starts_with(&format!("{key} =")))
                .unwrap();
            let value = line.split('=').nth(1).unwrap().split('#').next().unwrap().trim();
            let text = DEFAULT.replace(line, &line.replacen(value, bad, 1));
            let e = Experiment::parse(&text, Path::new("e.toml")).unwrap_err().to_string();
            let column = line.find(value).unwrap() + 1;
            assert!(
                e.starts_with(&format!("e.toml:{}:{column}: {table} {key}: invalid type", k + 1)),
                "{e}"
            );
        }
    }
}
