//! The muscle-driven outputs of `sts-lab predict` (Chapter 5): per case `muscles.csv` (Figure 5.13)
//! and the geometry tables (Figures 5.4 and 5.7).

use super::provenance::write_with_provenance;
use crate::error::Result;
use crate::io::tables::{num, CsvTable};
use crate::muscles::ranges::JOINTS;
use crate::muscles::{Musculature, MUSCLE_ORDER};
use crate::predict::muscle_forces::{Geometry, SampleForces};
use crate::predict::Evaluation;
use std::path::Path;

/// `muscles.csv`: per sample whether eq 5.9 has a solution, each muscle's force (N) and F/F_max,
/// and eq 5.12's moment mismatch (N m per leg).
pub fn muscle_table(m: &Musculature, e: &Evaluation, forces: &[SampleForces]) -> CsvTable {
    let mut header = vec!["t_s".to_string(), "eq_5_9_solved".to_string()];
    header.extend(MUSCLE_ORDER.iter().map(|n| format!("{n}_n")));
    header.extend(MUSCLE_ORDER.iter().map(|n| format!("{n}_f_over_f_max")));
    header.extend(JOINTS.iter().map(|j| format!("mismatch_{j}_nm")));
    let mut t = CsvTable::new(&header);
    for (s, (f, solved)) in e.samples.iter().zip(forces) {
        let mut row = vec![num(s.t_s, 3), u8::from(*solved).to_string()];
        row.extend(f.iter().map(|v| num(*v, 3)));
        row.extend(f.iter().zip(&m.strength.f_max_n).map(|(v, fm)| num(v / fm, 5)));
        row.extend(s.muscles.map_or([0.0; 3], |st| st.mismatch_nm).map(|v| num(v, 6)));
        t.push(row);
    }
    t
}

/// Write a [`Geometry`] into `dir` (`moment_arms.csv`, `patella.csv`, `geometry.toml`).
pub fn write_geometry(dir: &Path, g: &Geometry, prov: &str) -> Result<()> {
    write_with_provenance(&dir.join("moment_arms.csv"), g.moment_arms.to_csv()?.as_bytes(), prov)?;
    write_with_provenance(&dir.join("patella.csv"), g.patella.to_csv()?.as_bytes(), prov)?;
    write_with_provenance(&dir.join("geometry.toml"), g.file.to_toml()?.as_bytes(), prov)
}
