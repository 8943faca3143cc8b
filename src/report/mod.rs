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

/// The folders of `dir` that pass `keep`, sorted, each with its name. Hidden folders (a run's
/// staging) are left out; so is a folder whose name sts-lab would not have given (letters, digits,
/// `_` and `-` only), with a note in `skipped`, so that no name from the file system reaches a
/// figure's file name or the HTML unchecked.
pub fn named_folders(dir: &Path, keep: impl Fn(&Path) -> bool, skipped: &mut Vec<String>) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for p in sorted_entries(dir, |p| p.is_dir() && keep(p)) {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        if name.starts_with('.') {
            continue;
        }
        if crate::io::safe_name(&name) {
            out.push((name, p));
        } else {
            skipped.push(format!(
                "{}: a folder name sts-lab does not write (expected letters, digits, '_' and '-' only)",
                p.display()
            ));
        }
    }
    out
}

/// The folder of the print versions, under the report's.
pub const PRINT_DIR: &str = "print";
