//! The analysis files a report is drawn from, each read once into its type: ingest's normative
//! data and seat contact, fit-buttocks' outputs, every predicted case with its tables, the studies'
//! validations, the departures study and the sweeps. A file that is missing or unreadable keeps its
//! error, and what needs it is skipped with it.

use super::cases::{self, Case, Validations};
use super::cohort::{Contact, FitTables, GateRejections};
use super::{sensitivity, sweeps};
use crate::contact::files::{Chosen, Stats};
use crate::error::Result;
use crate::ingest::normative::NormativeFile;
use crate::validation::Normative;
use std::path::{Path, PathBuf};

/// ingest's and fit-buttocks' files named in the index's provenance, when present.
const COHORT_FILES: [(&str, &str); 7] = [
    ("ingest", "normative.toml"),
    ("ingest", "kinematics.parquet"),
    ("ingest", "seat_contact.csv"),
    ("ingest", "trials.csv"),
    ("buttocks", "simulated_force.csv"),
    ("buttocks", "participant_errors.csv"),
    ("buttocks", "force_stretch.csv"),
];

/// Everything a report is drawn from.
#[derive(Debug)]
pub struct Analysis {
    /// The analysis folder, as given (the index names it).
    pub dir: PathBuf,
    pub normative: Normative,
    /// ingest's normative.toml (its seat-off convention), when readable.
    pub normative_file: Option<NormativeFile>,
    /// The cohort's seat contact binned per participant, or why not.
    pub contact: Result<Contact>,
    /// The trials each plausibility gate rejected (ingest's trials.csv), or why not.
    pub rejections: Result<GateRejections>,
    /// fit-buttocks' tables and fits.toml.
    pub fit: FitTables,
    pub chosen: Result<Chosen>,
    pub stats: Result<Stats>,
    /// The predicted cases, sorted by study and case.
    pub cases: Vec<Case>,
    /// Notes on the case folders that could not be read.
    pub unreadable_cases: Vec<String>,
    pub validations: Validations,
    /// The departures study, when analysis/departures/ holds one, or why it cannot be read; with
    /// the files it was read from.
    pub sensitivity: Option<(Result<sensitivity::Study>, Vec<PathBuf>)>,
    /// Every readable sweep, the files read, and notes on the sweeps that could not be read.
    pub sweeps: Vec<sweeps::SweepResults>,
    pub sweep_files: Vec<PathBuf>,
    pub unreadable_sweeps: Vec<String>,
    /// The files of [`COHORT_FILES`] present.
    cohort_files: Vec<PathBuf>,
}

impl Analysis {
    /// Read the analysis folder `dir` (ingest/, buttocks/, predict/, departures/, sweeps/).
    ///
    /// Errors: the normative data cannot be assembled (`crate::validation::normative`).
    pub fn read(dir: &Path) -> Result<Analysis> {
        let (ingest, buttocks) = (dir.join("ingest"), dir.join("buttocks"));
        let normative = crate::validation::normative(&ingest)?;
        let synthetic = normative.synthetic;
        let mut unreadable_cases = Vec::new();
        let found = cases::cases(&dir.join("predict"), &mut unreadable_cases);
        let departures = dir.join("departures");
        let sensitivity = departures.join("changes.csv").exists().then(|| {
            let mut read = Vec::new();
            (sensitivity::read(&departures, &mut read), read)
        });
        let (mut sweep_files, mut unreadable_sweeps) = (Vec::new(), Vec::new());
        let sweeps = sweeps::read(dir, &mut sweep_files, &mut unreadable_sweeps);
        Ok(Analysis {
            dir: dir.to_path_buf(),
            normative_file: NormativeFile::read(&ingest.join("normative.toml")).ok(),
            contact: Contact::read(&ingest, synthetic),
            rejections: GateRejections::read(&ingest.join("trials.csv")),
            fit: FitTables::read(&buttocks, synthetic),
            chosen: Chosen::read(&buttocks.join("chosen.toml")),
            stats: Stats::read(&buttocks.join("stats.toml")),
            validations: Validations::read(&found),
            cases: found,
            unreadable_cases,
            sensitivity,
            sweeps,
            sweep_files,
            unreadable_sweeps,
            cohort_files: COHORT_FILES
                .iter()
                .map(|(stage, f)| dir.join(stage).join(f))
                .filter(|p| p.exists())
                .collect(),
            normative,
        })
    }

    /// Every file the report's contents come from, in the order the index lists them: ingest's and
    /// fit-buttocks' tables, fits.toml, chosen.toml and stats.toml, each case's summary and CSVs,
    /// the validations, the departures study and the sweeps.
    pub fn inputs(&self) -> Vec<PathBuf> {
        let buttocks = self.dir.join("buttocks");
        let mut inputs = self.cohort_files.clone();
        if self.fit.fits.is_ok() {
            inputs.push(buttocks.join("fits.toml"));
            if self.chosen.is_ok() {
                inputs.push(buttocks.join("chosen.toml"));
            }
        }
        if self.stats.is_ok() {
            inputs.push(buttocks.join("stats.toml"));
        }
        for c in &self.cases {
            inputs.extend(c.files.iter().cloned());
        }
        inputs.extend(self.validations.all().iter().map(|(p, _)| p.clone()));
        if let Some((Ok(_), read)) = &self.sensitivity {
            inputs.extend(read.iter().cloned());
        }
        inputs.extend(self.sweep_files.iter().cloned());
        inputs
    }
}
