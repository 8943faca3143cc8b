//! A lab's export folder opened for ingest: lab.toml, participants.csv, both plates' calibrations,
//! and every trial of the participant folders by the naming contract (docs/data-contract.md), each
//! file that follows none listed with why.

use super::{Context, IngestPlate, TrialFiles, TrialInput};
use crate::error::{Error, Location, Result};
use crate::io::{amti, participants, Lab};
use crate::processing::IngestConfig;
use crate::signal::PlateCalibration;
use std::path::{Path, PathBuf};

/// Standard gravity used to remove the chair's weight, m/s² (assumed, as in the twin).
const GRAVITY_M_S2: f64 = 9.81;

/// A file in a participant folder that follows no naming contract: its path relative to the
/// export folder, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    pub file: PathBuf,
    pub reason: String,
}

/// An opened export folder: the context every trial is read in, the trials, the files that are
/// none, and the folder's own files the outputs derive from (lab.toml, participants.csv, the
/// calibrations).
pub struct LabFolder {
    pub ctx: Context,
    pub inputs: Vec<TrialInput>,
    pub skipped: Vec<Skipped>,
    pub sources: Vec<PathBuf>,
}

impl LabFolder {
    /// The folder `raw` and every file a stage reads from it (its own files and each trial's), for
    /// the output folder to stay clear of: a file reached through a symbolic link counts where the
    /// link points.
    pub fn files<'a>(&'a self, raw: &'a Path) -> Vec<Option<&'a Path>> {
        let trials = self.inputs.iter().flat_map(|i| i.files.paths());
        std::iter::once(raw)
            .chain(self.sources.iter().map(PathBuf::as_path))
            .chain(trials)
            .map(Some)
            .collect()
    }

    /// Open the export folder `raw` for ingest with `config`.
    pub fn open(raw: &Path, config: &IngestConfig) -> Result<LabFolder> {
        if !raw.is_dir() {
            return Err(Error::input(
                Location::file(raw),
                "expected the lab's export folder (lab.toml, participants.csv, calibration/, <P>/ trial folders)",
            ));
        }
        let lab_path = raw.join("lab.toml");
        let lab = Lab::read(&lab_path)?;
        let people = participants::read_participants(&raw.join("participants.csv"))?;
        let sagittal_to_lab = lab.sagittal_to_lab(&lab_path)?;
        let (seat, seat_cal) = plate(&lab, raw, "seat")?;
        let (feet, feet_cal) = plate(&lab, raw, "feet")?;
        let (inputs, skipped) = discover(raw, &people)?;
        let ctx = Context {
            lab,
            sagittal_to_lab,
            seat,
            feet,
            gravity_m_s2: GRAVITY_M_S2,
            config: config.clone(),
        };
        let sources = vec![lab_path, raw.join("participants.csv"), seat_cal, feet_cal];
        Ok(LabFolder {
            ctx,
            inputs,
            skipped,
            sources,
        })
    }
}

fn plate(lab: &Lab, raw: &Path, name: &str) -> Result<(IngestPlate, PathBuf)> {
    let def = lab
        .plate(name)
        .ok_or_else(|| Error::Bug(format!("lab.toml lacks the {name} plate")))?;
    let path = raw.join(&def.calibration);
    let calibration: PlateCalibration = amti::read_calibration(&path)?;
    Ok((
        IngestPlate {
            c: calibration.calibration_matrix(&path)?,
            calibration,
            geometry: def.geometry(),
            channels: def.channels.clone(),
            c3d_platform: def.c3d_platform,
        },
        path,
    ))
}

/// The naming contract of a participant folder `<P>`.
const EXPECTED_NAMES: &str = "<P>_<T>_3d.csv with <P>_<T>_analog.csv, or <P>_<T>.c3d";

/// What a file of participant folder `pid` is: (trial, kind) by the naming contract. The suffix is
/// matched in any letter case (`_3D.CSV`, `.C3D`: Windows tools write either).
fn trial_file<'a>(pid: &str, name: &'a str) -> Option<(&'a str, &'static str)> {
    let rest = name.strip_prefix(pid)?.strip_prefix('_')?;
    let lower = rest.to_ascii_lowercase();
    [("_3d.csv", "3d"), ("_analog.csv", "analog"), (".c3d", "c3d")]
        .iter()
        .find(|(suffix, _)| lower.ends_with(suffix))
        .map(|(suffix, kind)| (&rest[..rest.len() - suffix.len()], *kind))
        .filter(|(t, _)| !t.is_empty())
}

/// Why `name` in participant folder `pid` is not a trial file.
fn not_a_trial_file(pid: &str, name: &str) -> String {
    let other_case = name
        .split_once('_')
        .filter(|(p, _)| p.eq_ignore_ascii_case(pid) && *p != pid)
        .map(|(p, _)| p);
    match other_case {
        Some(p) => {
            format!("named for participant {p} but in folder '{pid}' (folder and file names must match in letter case)")
        }
        None => format!("not a trial file (expected {EXPECTED_NAMES})"),
    }
}

/// The files of one participant folder: its trials, and every file that is not one, with why.
fn discover_folder(
    dir: &Path,
    pid: &str,
    people: &[participants::Participant],
) -> Result<(Vec<TrialInput>, Vec<Skipped>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    let mut by_trial: std::collections::BTreeMap<String, Vec<(&'static str, PathBuf)>> = Default::default();
    let mut skipped = Vec::new();
    for f in files {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        match trial_file(pid, &name) {
            Some((trial, kind)) => {
                let parts = by_trial.entry(trial.to_string()).or_default();
                if let Some((_, first)) = parts.iter().find(|(k, _)| *k == kind) {
                    return Err(Error::input(
                        Location::file(&f),
                        format!(
                            "trial {pid} {trial} has a second {kind} file beside {}",
                            first.display()
                        ),
                    ));
                }
                parts.push((kind, f));
            }
            None => skipped.push(Skipped {
                reason: not_a_trial_file(pid, &name),
                file: f,
            }),
        }
    }
    let mut out = Vec::new();
    for (trial, parts) in by_trial {
        let get = |k: &str| parts.iter().find(|(kind, _)| *kind == k).map(|(_, p)| p.clone());
        let files = match (get("3d"), get("analog"), get("c3d")) {
            (Some(markers), Some(analog), None) => TrialFiles::Ndi { markers, analog },
            (None, None, Some(c3d)) => TrialFiles::C3d(c3d),
            (_, _, Some(c3d)) => {
                return Err(Error::input(
                    Location::file(&c3d),
                    format!("trial {pid} {trial} is given twice: as this C3D file and as an NDI export"),
                ))
            }
            (Some(p), None, None) | (None, Some(p), None) => {
                skipped.push(Skipped {
                    file: p,
                    reason: format!(
                        "its pair is missing (expected {pid}_{trial}_3d.csv with {pid}_{trial}_analog.csv)"
                    ),
                });
                continue;
            }
            (None, None, None) => continue,
        };
        out.push(TrialInput {
            participant: people.iter().find(|p| p.id == pid).cloned(),
            participant_id: pid.to_string(),
            trial,
            files,
        });
    }
    Ok((out, skipped))
}

/// The trials under `raw` (each `<P>/` folder: NDI pairs or C3D files), sorted, and the files
/// that look like exports but follow no naming contract.
fn discover(raw: &Path, people: &[participants::Participant]) -> Result<(Vec<TrialInput>, Vec<Skipped>)> {
    let entries = std::fs::read_dir(raw).map_err(|e| Error::io(raw, e))?;
    let mut dirs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(['_', '.']))
        })
        .filter(|p| p.file_name().is_some_and(|n| n != "calibration"))
        .collect();
    dirs.sort();
    let (mut out, mut skipped) = (Vec::new(), Vec::new());
    for dir in dirs {
        let pid = dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let (trials, skip) = discover_folder(&dir, &pid, people)?;
        out.extend(trials);
        skipped.extend(skip.into_iter().map(|s| Skipped {
            file: s.file.strip_prefix(raw).map_or(s.file.clone(), Path::to_path_buf),
            reason: s.reason,
        }));
    }
    if out.is_empty() {
        return Err(Error::input(
            Location::file(raw),
            format!("no trials found: expected <P>/ folders with {EXPECTED_NAMES}"),
        ));
    }
    Ok((out, skipped))
}

#[cfg(test)]
mod tests {
    use super::trial_file;

    #[test]
    fn trial_files_by_the_naming_contract() {
        assert_eq!(trial_file("P01", "P01_T02_3d.csv"), Some(("T02", "3d")));
        assert_eq!(trial_file("P01", "P01_T02_3D.CSV"), Some(("T02", "3d")));
        assert_eq!(trial_file("P01", "P01_T02_Analog.csv"), Some(("T02", "analog")));
        assert_eq!(trial_file("P01", "P01_T2.C3D"), Some(("T2", "c3d")));
        assert_eq!(trial_file("P01", "T02_3d.csv"), None);
        assert_eq!(trial_file("P01", "P01__3d.csv"), None);
        assert_eq!(trial_file("P01", "P01_T02.txt"), None);
    }
}
