//! `sts-lab export opensim CASE_DIR [--out DIR]`: a predicted case as OpenSim files
//! (`sts_lab::opensim`; docs/opensim.md), each with its provenance.

use super::provenance::{provenance, write_with_provenance};
use crate::error::Result;
use crate::opensim::{export_case, Exported};
use crate::predict::record::CASE_RECORD;
use std::path::{Path, PathBuf};

/// Export the case predicted into `case_dir` into `out` (default:
/// `analysis/opensim/<study>/<case>/`), replaced whole; returns the folder and what was written.
pub fn opensim(case_dir: &Path, out: Option<&Path>) -> Result<(PathBuf, Exported)> {
    let exported = export_case(case_dir)?;
    let out = out.map_or_else(
        || Path::new("analysis/opensim").join(&exported.study).join(&exported.case),
        Path::to_path_buf,
    );
    let config: toml::Table = [("case".to_string(), toml::Value::from(case_dir.display().to_string()))]
        .into_iter()
        .collect();
    let prov = provenance("export", &config, &[case_dir.join(CASE_RECORD)])?;
    let dir = crate::io::OutputDir::begin(&out)?;
    for (name, text) in &exported.files {
        write_with_provenance(&dir.path().join(name), text.as_bytes(), &prov)?;
    }
    dir.commit()?;
    Ok((out, exported))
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
