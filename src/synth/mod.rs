//! The digital twin of the thesis lab (Appendix A, sections 4.1.1-4.1.4): a cohort of participants
//! with planted bodies, pelvises and buttocks, and per trial the motion, the loads from physics, the
//! plate volts and the markers, with the noise-free truth beside them. Pure computation: the
//! `stages::synth` command writes the files.

pub mod cohort;
pub mod dynamics;
pub mod motion;
pub mod plan;
pub mod random;
pub mod trial;

pub use cohort::{draw_subject, Subject};
pub use plan::Layout;
pub use trial::{generate_trial, SynthLab, SynthPlate, TrialData, TrialTruth};

use crate::error::{Error, Result};
use crate::experiment::{DefectKind, SynthConfig};
use crate::io::{lab::REQUIRED_LANDMARKS, Lab, Participant};
use crate::signal::PlateCalibration;
use rand::seq::index::sample;
use std::path::Path;

/// How many redraws a trial may take to come out physically plausible and as its label says.
const MAX_REDRAWS: usize = 200;

/// One trial to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// Index into the subjects.
    pub subject: usize,
    /// 1-based trial number within the participant.
    pub number: usize,
    pub defect: DefectKind,
}

impl TrialSpec {
    /// Trial identifier, e.g. "T03".
    pub fn trial_id(&self) -> String {
        format!("T{:02}", self.number)
    }
}

/// Choose the trials of the cohort: per-participant counts (`trials_per_participant` or the
/// experiment's 8-10 summing to `trials_total`) and which are defective (`defective` or the
/// experiment's proportion).
pub fn plan_cohort(
    n_participants: usize,
    cfg: &SynthConfig,
    trials_per_participant: Option<usize>,
    defective: Option<usize>,
) -> Result<Vec<TrialSpec>> {
    let mut rng = random::stream(cfg.seed, 0, 0);
    let counts: Vec<usize> = match trials_per_participant {
        Some(0) => return Err(Error::Usage("--trials: expected at least 1".into())),
        Some(n) => vec![n; n_participants],
        None => {
            let mut c = vec![cfg.trials_min; n_participants];
            let capacity = n_participants * (cfg.trials_max - cfg.trials_min);
            let extra = cfg
                .trials_total
                .saturating_sub(cfg.trials_min * n_participants)
                .min(capacity);
            for _ in 0..extra {
                let open: Vec<usize> = (0..n_participants).filter(|&i| c[i] < cfg.trials_max).collect();
                c[open[random::uniform_usize(&mut rng, 0, open.len() - 1)]] += 1;
            }
            c
        }
    };
    let mut specs: Vec<TrialSpec> = counts
        .iter()
        .enumerate()
        .flat_map(|(s, &n)| {
            (1..=n).map(move |number| TrialSpec {
                subject: s,
                number,
                defect: DefectKind::None,
            })
        })
        .collect();
    let n = specs.len();
    let n_bad = defective
        .unwrap_or_else(|| (cfg.defective_total as f64 * n as f64 / cfg.trials_total.max(1) as f64).round() as usize);
    if n_bad > n {
        return Err(Error::Usage(format!("--defects {n_bad}: more than the {n} trials")));
    }
    let mut picked: Vec<usize> = sample(&mut rng, n, n_bad).into_vec();
    picked.sort_unstable();
    for (k, i) in picked.into_iter().enumerate() {
        specs[i].defect = cfg.defect_kinds[k % cfg.defect_kinds.len()];
    }
    Ok(specs)
}

/// The lab, with its calibrations, as the twin needs it.
pub fn synth_lab(lab: &Lab, seat: PlateCalibration, feet: PlateCalibration, lab_path: &Path) -> Result<SynthLab> {
    let a = lab.sagittal_to_lab(lab_path)?;
    let plate = |name: &str, cal: PlateCalibration| -> Result<SynthPlate> {
        let def = lab.plate(name).ok_or_else(|| Error::Bug(format!("no {name} plate")))?;
        let file = lab_path.with_file_name(&def.calibration);
        Ok(SynthPlate {
            sensitivity: cal.sensitivity_matrix(&file)?,
            calibration: cal,
            geometry: def.geometry(),
            channels: def.channels.clone(),
        })
    };
    let seat = plate("seat", seat)?;
    let feet = plate("feet", feet)?;
    let sag = |p: nalgebra::Vector3<f64>| -> [f64; 3] { (a.transpose() * p).into() };
    let used: Vec<&String> = seat.channels.iter().chain(feet.channels.iter()).collect();
    let spare = (1..=14)
        .map(|i| format!("Analog_{i}"))
        .filter(|c| !used.contains(&c))
        .take(2)
        .collect();
    Ok(SynthLab {
        layout: Layout {
            feet_centre: sag(feet.geometry.origin_lab_m),
            seat_centre: sag(seat.geometry.origin_lab_m),
            seat_height_m: lab.chair.height_m,
        },
        sagittal_to_lab: a,
        markers_hz: lab.streams.markers_hz,
        analog_hz: lab.streams.analog_hz,
        chair_mass_kg: lab.chair.mass_kg,
        seat,
        feet,
        spare_channels: spare,
        landmark_names: REQUIRED_LANDMARKS
            .iter()
            .map(|l| (l.to_string(), lab.landmarks[*l].clone()))
            .collect(),
    })
}

/// Draw every participant's planted parameters.
pub fn draw_subjects(participants: &[Participant], cfg: &SynthConfig) -> Result<Vec<Subject>> {
    participants
        .iter()
        .enumerate()
        .map(|(i, p)| draw_subject(p, cfg, &mut random::stream(cfg.seed, 1, i as u64)))
        .collect()
}

/// Whether the noise-free truth of a trial is what its label asks for.
fn as_labelled(t: &TrialTruth) -> bool {
    let err = |needle: &str| t.events.as_ref().err().is_some_and(|r| r.to_string().contains(needle));
    match t.defect {
        DefectKind::None | DefectKind::LongGap => t.events.is_ok() && t.events_original.is_ok(),
        DefectKind::SittingMovement => err("event0"),
        DefectKind::StandingMovement => err("standing not quiet"),
        DefectKind::EventsOutOfOrder => err("out of order"),
    }
}

/// Generate one trial, redrawing its plan (from the trial's own stream) until it is physically
/// plausible and its truth matches its label.
pub fn synth_trial(subjects: &[Subject], cfg: &SynthConfig, lab: &SynthLab, spec: &TrialSpec) -> Result<TrialData> {
    let subject = &subjects[spec.subject];
    let mut rng = random::stream(cfg.seed, 2 + spec.subject as u64, spec.number as u64);
    let mut last = String::new();
    for _ in 0..MAX_REDRAWS {
        let drawn = plan::draw_plan(subject, cfg, &lab.layout, spec.defect, &mut rng);
        match drawn.and_then(|(g, p)| generate_trial(subject, cfg, lab, &g, &p, &mut rng)) {
            Ok(d) if as_labelled(&d.truth) => return Ok(d),
            Ok(d) => {
                last = format!(
                    "truth does not match label {}: {:?}",
                    spec.defect.label(),
                    d.truth.events.err()
                )
            }
            Err(Error::Bug(m)) => last = m,
            Err(e) => return Err(e),
        }
    }
    Err(Error::Bug(format!(
        "{} {} ({}): no plausible trial in {MAX_REDRAWS} draws; last: {last}",
        subject.participant.id,
        spec.trial_id(),
        spec.defect.label()
    )))
}
