//! The report's figures and tables, built from the analysis files: the per-case figures of
//! Chapters 3-5 and Figure 3.9 (`cases`), the cohort and buttocks-fit figures of Chapter 4 and
//! Appendix B's springs (`cohort`), the departures' tornado figures (`sensitivity`), a sweep's design
//! charts (`sweeps`), `index.html` (`html`) and `results.md` (`results`). Each figure is a
//! [`crate::plot::Chart`] whose caption names the thesis figure; `sts-lab report` writes them.

pub mod cases;
pub mod cohort;
pub mod html;
pub mod inputs;
pub mod results;
pub mod sensitivity;
pub mod sweeps;

use crate::error::{Error, Result};
use crate::io::tables::CsvInput;
use std::path::{Path, PathBuf};

/// One figure written: file stem, caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub stem: String,
    pub caption: String,
}

/// A figure input that is not there: the file and what was expected.
pub fn missing(path: &Path, what: &str) -> Error {
    Error::input(crate::error::Location::file(path), format!("expected {what}"))
}

/// Every requested column of `t` as numbers.
pub fn numbers(t: &CsvInput) -> Result<Vec<Vec<f64>>> {
    (0..t.width())
        .map(|k| (0..t.len()).map(|r| t.number(r, k)).collect::<Result<Vec<f64>>>())
        .collect()
}

/// The entries of `dir` that pass `keep`, sorted (none when `dir` cannot be read).
pub fn sorted_entries(dir: &Path, keep: impl Fn(&Path) -> bool) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| keep(p)).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The folder of the print versions, under the report's.
pub const PRINT_DIR: &str = "print";
