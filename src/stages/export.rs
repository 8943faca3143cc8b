//! `sts-lab export opensim CASE_DIR [--out DIR]`: a predicted case as OpenSim files
//! (`sts_lab::opensim`; docs/opensim.md), each with its provenance.

use super::progress::Progress;
use super::provenance::{config, provenance, write_with_provenance};
use crate::error::Result;
use crate::ingest::folder::LabFolder;
use crate::opensim::trials::trial_files;
use crate::opensim::{export_case, Exported};
use crate::predict::record::CASE_RECORD;
use crate::processing::IngestConfig;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `sts-lab export opensim`.
#[derive(Debug, Clone, clap::Args)]
pub struct OpensimOptions {
    /// The case folder (analysis/predict/<study>/<case>/, holding case.toml).
    #[arg(required_unless_present = "ingest")]
    pub case: Option<PathBuf>,
    /// Export the lab's trials instead of a case: the landmarks as markers, the plates'
    /// reactions as external loads (default folder analysis/opensim/trials/).
    #[arg(long, conflicts_with = "case")]
    pub ingest: bool,
    /// With --ingest: the lab's export folder.
    #[arg(long, default_value = "raw_data", requires = "ingest")]
    pub raw: PathBuf,
    /// Output folder; default: analysis/opensim/<study>/<case>/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Run `sts-lab export opensim`: the case, or with `ingest` the lab's trials; returns the console
/// summary.
pub fn run(o: &OpensimOptions) -> Result<String> {
    match &o.case {
        Some(case) if !o.ingest => {
            let (dir, e) = opensim(case, o.out.as_deref(), o.force)?;
            Ok(report(&dir, &e))
        }
        _ => {
            let (dir, e) = opensim_trials(&o.raw, o.out.as_deref(), o.force, o.quiet)?;
            Ok(trials_report(&dir, &e))
        }
    }
}

/// Export the case predicted into `case_dir` into `out` (default:
/// `analysis/opensim/<study>/<case>/`), replaced whole (one sts-lab did not write only when
/// `force`); returns the folder and what was written.
pub fn opensim(case_dir: &Path, out: Option<&Path>, force: bool) -> Result<(PathBuf, Exported)> {
    let exported = export_case(case_dir)?;
    let out = out.map_or_else(
        || Path::new("analysis/opensim").join(&exported.study).join(&exported.case),
        Path::to_path_buf,
    );
    let config = config([("case", case_dir.display().to_string().into())]);
    let prov = provenance("export", &config, &[case_dir.join(CASE_RECORD)])?;
    let dir = super::output_dir(&out, &[Some(case_dir)], force)?;
    for (name, text) in &exported.files {
        write_with_provenance(&dir.path().join(name), text.as_bytes(), &prov)?;
    }
    dir.commit()?;
    Ok((out, exported))
}

/// The ingested trials exported: how many, and the trials that could not be read, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialsExported {
    pub written: usize,
    pub rejected: Vec<(String, String)>,
}

/// Export every trial of the lab's export folder `raw` as OpenSim markers and external loads into
/// `out` (default `analysis/opensim/trials/`), replaced whole (one sts-lab did not write only when
/// `force`); a trial that cannot be read is listed with why and the others go on. Progress as
/// [`Progress`], silent when `quiet`.
pub fn opensim_trials(raw: &Path, out: Option<&Path>, force: bool, quiet: bool) -> Result<(PathBuf, TrialsExported)> {
    let folder = LabFolder::open(raw, &IngestConfig::default())?;
    let out = out.map_or_else(|| PathBuf::from("analysis/opensim/trials"), Path::to_path_buf);
    let config = config([("raw", raw.display().to_string().into())]);
    let prov = provenance("export", &config, &folder.sources)?;
    let dir = super::output_dir(&out, &folder.files(raw), force)?;
    let progress = Progress::new(folder.inputs.len() as u64, "export", quiet);
    let results: Vec<(String, Result<()>)> = folder
        .inputs
        .par_iter()
        .map(|input| {
            let name = format!("{} {}", input.participant_id, input.trial);
            progress.start(&name);
            let written = trial_files(&folder.ctx, input).and_then(|files| {
                files
                    .iter()
                    .try_for_each(|(file, text)| write_with_provenance(&dir.path().join(file), text.as_bytes(), &prov))
            });
            progress.tick(&name);
            (name, written)
        })
        .collect();
    progress.finish();
    dir.commit()?;
    let rejected: Vec<(String, String)> = results
        .iter()
        .filter_map(|(n, r)| r.as_ref().err().map(|e| (n.clone(), e.to_string())))
        .collect();
    Ok((
        out,
        TrialsExported {
            written: results.len() - rejected.len(),
            rejected,
        },
    ))
}

/// The console summary of [`opensim_trials`].
pub fn trials_report(out: &Path, e: &TrialsExported) -> String {
    let mut s = format!(
        "export: {} trials for OpenSim in {} (<P>_<T>.trc, <P>_<T>_external_loads.mot/.xml)\n",
        e.written,
        out.display()
    );
    for (name, why) in &e.rejected {
        s += &format!("  not exported: {name}: {why}\n");
    }
    s
}

/// The console summary: the folder, the files, and what OpenSim cannot represent.
pub fn report(out: &Path, e: &Exported) -> String {
    let names: Vec<&str> = e.files.iter().map(|(n, _)| n.as_str()).collect();
    let mut s = format!(
        "export: {}/{} for OpenSim in {}: {}\n",
        e.study,
        e.case,
        out.display(),
        names.join(", ")
    );
    for n in &e.notes {
        s += &format!("  note: {n}\n");
    }
    s
}
