//! `sts-lab validate` and `predict --validate`: every predicted case against normative STS (the
//! `validation` module), written as `validation.toml` per study; never fails on a failed check.
//! `sts-lab validate` works from the files `predict` wrote alone (each case rebuilt from its
//! `case.toml`).

use super::provenance::{config, provenance, write_with_provenance};
use crate::check::{count_line, Check};
use crate::error::{Error, Location, Result};
use crate::predict::case::{cross_checks, CaseResult};
use crate::predict::record::{CaseRecord, CASE_RECORD};
use crate::validation::{chair_checks, chair_series, normative, thesis_rmse, validate_case, StudyValidation};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `sts-lab validate`.
#[derive(Debug, Clone, clap::Args)]
pub struct ValidateOptions {
    /// The predict outputs (<study>/<case>/case.toml).
    #[arg(long, default_value = "analysis/predict")]
    pub predict: PathBuf,
    /// The ingest outputs the validation compares with (normative.toml, kinematics.parquet).
    #[arg(long, default_value = "analysis/ingest")]
    pub ingest: PathBuf,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Run `sts-lab validate`: every case under `predict` rebuilt from its files and validated, each
/// study's validation.toml written; returns the console table and count.
pub fn replay(o: &ValidateOptions) -> Result<String> {
    let results = replayed(&o.predict)?;
    let table = run(&results, &o.ingest, &o.predict)?;
    Ok(format!("{}validate: {}\n", table.text, count_all(&results, &table)))
}

/// Validate every case of `results` against the normative data in `ingest_dir`, write
/// `out/<study>/validation.toml`, and return the printed table.
pub fn run(results: &[CaseResult], ingest_dir: &Path, out: &Path) -> Result<Validated> {
    let n = normative(ingest_dir)?;
    let window = crate::data::prediction_window()?;
    let mut studies: Vec<&str> = results.iter().map(|r| r.study.as_str()).collect();
    studies.dedup();
    let mut checks = Vec::new();
    let mut text = format!(
        "validate: events (event1-event5 from event0) within 1 SD / within range of each source; joint angles against the ingested cohort{}\n",
        if n.synthetic { " (SYNTHETIC cohort from sts-lab synth)" } else { "" }
    );
    for note in [n.cohort_events.as_ref().err(), n.cohort_curves.as_ref().err()]
        .into_iter()
        .flatten()
    {
        text += &format!("  note: {note}\n");
    }
    for study in studies {
        let cases: Vec<&CaseResult> = results.iter().filter(|r| r.study == study).collect();
        let validations = cases
            .iter()
            .map(|r| validate_case(r, &n, window))
            .collect::<Result<Vec<_>>>()?;
        let chairs: Vec<Check> = chair_series(&cases).iter().flat_map(|c| chair_checks(c)).collect();
        for (r, v) in cases.iter().zip(&validations) {
            text += &format!("  {}\n", v.key);
            match &v.events {
                Ok(list) => {
                    for e in list {
                        let count = |b: &[bool; 5]| b.iter().filter(|x| **x).count();
                        text += &format!(
                            "      events vs {:<18} within 1 SD {}/5, within range {}/5\n",
                            e.source,
                            count(&e.within_sd),
                            count(&e.within_range)
                        );
                    }
                }
                Err(e) => text += &format!("      events not found: {e}\n"),
            }
            let thesis = thesis_rmse(&r.study, (100.0 * r.chair_height_m).round() as u32)?;
            match (&v.rmse_deg, thesis) {
                (Ok(x), Some(t)) => text += &format!("      joint-angle RMSE ankle/knee/hip {:.1}/{:.1}/{:.1} deg (thesis vs Nuzik: {:.1}/{:.1}/{:.1})\n", x[0], x[1], x[2], t[0], t[1], t[2]),
                (Ok(x), None) => text += &format!("      joint-angle RMSE ankle/knee/hip {:.1}/{:.1}/{:.1} deg\n", x[0], x[1], x[2]),
                (Err(e), _) => text += &format!("      joint angles not compared: {e}\n"),
            }
            v.checks.iter().for_each(|c| text += &c.line());
        }
        if !chairs.is_empty() {
            text += &format!("  {study}, across chairs:\n");
            chairs.iter().for_each(|c| text += &c.line());
        }
        let sources: Vec<PathBuf> = ["normative.toml", "kinematics.parquet"]
            .iter()
            .map(|f| ingest_dir.join(f))
            .filter(|p| p.exists())
            .collect();
        let config = config([("study", study.into())]);
        let prov = provenance("validate", &config, &sources)?;
        write_with_provenance(
            &out.join(study).join("validation.toml"),
            StudyValidation::new(&validations, &chairs, &n)
                .to_toml(study)?
                .as_bytes(),
            &prov,
        )?;
        checks.extend(validations.into_iter().flat_map(|v| v.checks));
        checks.extend(chairs);
    }
    Ok(Validated { text, checks })
}

/// Every case predicted into `predict_dir` (`<study>/<case>/case.toml`), rebuilt from its record:
/// studies by name, each study's cases in study order.
pub fn replayed(predict_dir: &Path) -> Result<Vec<CaseResult>> {
    let missing = |what: &str| {
        Error::input(
            Location::file(predict_dir),
            format!("{what}; expected <study>/<case>/{CASE_RECORD} as `sts-lab predict` writes them (run `sts-lab predict` first)"),
        )
    };
    let mut records = Vec::new();
    for study in sorted_dirs(predict_dir).map_err(|e| missing(&e.to_string()))? {
        for case in sorted_dirs(&study).map_err(|e| missing(&e.to_string()))? {
            let path = case.join(CASE_RECORD);
            records.push((CaseRecord::read(&path)?, path));
        }
    }
    if records.is_empty() {
        return Err(missing("no predicted cases"));
    }
    records.sort_by(|a, b| (&a.0.study, a.0.case_order).cmp(&(&b.0.study, b.0.case_order)));
    records.par_iter().map(|(r, path)| r.replay(path)).collect()
}

/// The sub-folders of `dir`, by name.
fn sorted_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    Ok(dirs)
}

/// What a validation printed, and its checks (each case's, then each study's across chairs).
#[derive(Debug, Clone)]
pub struct Validated {
    pub text: String,
    pub checks: Vec<Check>,
}

/// The one-line count of every check of `results`' predictions (each case's and those across
/// cases) and of their validation `v`.
pub fn count_all(results: &[CaseResult], v: &Validated) -> String {
    let mut checks: Vec<Check> = results.iter().flat_map(|r| r.checks.iter().cloned()).collect();
    checks.extend(cross_checks(results));
    checks.extend(v.checks.iter().cloned());
    count_line(&checks)
}
