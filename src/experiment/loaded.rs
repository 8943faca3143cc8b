//! Loading an experiment definition with its participants, lab and calibrations, from disk or from
//! the copy embedded in the binary (`experiments/default.toml` and the files it names).

use super::Experiment;
use crate::error::{Error, Result};
use crate::io::{amti, participants, Lab, Participant};
use crate::signal::PlateCalibration;
use std::path::{Path, PathBuf};

/// The embedded default experiment: (path relative to `experiments/`, text).
pub const EMBEDDED: [(&str, &str); 5] = [
    ("default.toml", include_str!("../../experiments/default.toml")),
    ("participants.csv", include_str!("../../experiments/participants.csv")),
    ("lab/lab.toml", include_str!("../../experiments/lab/lab.toml")),
    (
        "lab/calibration/OR6-7-4521.toml",
        include_str!("../../experiments/lab/calibration/OR6-7-4521.toml"),
    ),
    (
        "lab/calibration/OR6-7-4522.toml",
        include_str!("../../experiments/lab/calibration/OR6-7-4522.toml"),
    ),
];

/// An experiment and everything it refers to.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub experiment: Experiment,
    /// Where the experiment came from ("embedded:..." or a path).
    pub source: PathBuf,
    pub participants: Vec<Participant>,
    pub lab: Lab,
    pub lab_path: PathBuf,
    pub seat_calibration: PlateCalibration,
    pub feet_calibration: PlateCalibration,
}

fn read_embedded(rel: &Path) -> Result<String> {
    let key = rel.to_string_lossy().replace('\\', "/");
    EMBEDDED
        .iter()
        .find(|(p, _)| *p == key)
        .map(|(_, t)| t.to_string())
        .ok_or_else(|| Error::Usage(format!("embedded experiment has no file {key}")))
}

/// Load the experiment at `path`, or the embedded default when `None`; `participants` replaces the
/// experiment's participants file.
pub fn load(path: Option<&Path>, participants: Option<&Path>) -> Result<Loaded> {
    let (base, embedded) = match path {
        Some(p) => (p.parent().unwrap_or(Path::new(".")).to_path_buf(), false),
        None => (PathBuf::from("embedded:experiments"), true),
    };
    let read = |rel: &Path| -> Result<(String, PathBuf)> {
        let full = base.join(rel);
        if embedded {
            Ok((read_embedded(rel)?, full))
        } else {
            Ok((crate::io::text::read_text(&full)?, full))
        }
    };
    let (text, source) = match path {
        Some(p) => (crate::io::text::read_text(p)?, p.to_path_buf()),
        None => read(Path::new("default.toml"))?,
    };
    let experiment = Experiment::parse(&text, &source)?;
    let participants = match participants {
        Some(p) => participants::read_participants(p)?,
        None => {
            let (t, p) = read(&experiment.participants)?;
            participants::parse_participants(&t, &p)?
        }
    };
    let (lab_text, lab_path) = read(&experiment.lab)?;
    let lab = Lab::parse(&lab_text, &lab_path)?;
    let lab_dir = experiment.lab.parent().unwrap_or(Path::new("")).to_path_buf();
    let cal = |name: &str| -> Result<PlateCalibration> {
        let def = lab
            .plate(name)
            .ok_or_else(|| Error::Bug(format!("lab lacks the {name} plate")))?;
        let (t, p) = read(&lab_dir.join(&def.calibration))?;
        amti::parse_calibration(&t, &p)
    };
    Ok(Loaded {
        seat_calibration: cal("seat")?,
        feet_calibration: cal("feet")?,
        experiment,
        source,
        participants,
        lab,
        lab_path,
    })
}
