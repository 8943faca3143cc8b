//! A sweep's continuation: once every case has finished, each case is also started from the
//! optima of its neighbours along each numeric axis ([`Sweep::neighbours`]), and a case whose
//! motion one of them makes cheaper (or feasible) is rewritten. Passes repeat until none improves
//! or `[predict.search] continuation_passes` is reached. Each pass reads every case as the last
//! pass left it and writes only after all have run, so the result depends neither on the order of
//! the cases nor on the threads, nor on how pass 0 was sharded.
//!
//! `continuation.toml` in the sweep's folder records the passes and the fingerprint (the cases'
//! manifests) they ended at: a run that finds the cases as a finished continuation left them
//! makes no pass.

use super::sweep::{small_file, write_one, Writing, MANIFEST};
use crate::error::{Error, Result};
use crate::predict::case::{case_model, continue_case, Neighbour};
use crate::predict::record::{CaseRecord, CASE_RECORD};
use crate::predict::search::merged_optima;
use crate::predict::summary::Summary;
use crate::predict::PredictModel;
use crate::sweep::{PlannedCase, Sweep};
use rayon::prelude::*;
use std::path::Path;

/// The file in a sweep's folder that records its continuation.
pub const CONTINUATION: &str = "continuation.toml";

/// What `continuation.toml` holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    /// SHA-256 of the cases' manifests, in plan order, after the last pass.
    fingerprint: String,
    /// Per pass, the cases it improved (the last pass improved none unless the bound stopped it).
    passes: Vec<Vec<String>>,
}

/// A finished case as the last pass left it: its model, its record and its summary.
struct State {
    model: PredictModel,
    record: CaseRecord,
    summary: Summary,
}

/// What a continuation did: per pass made, the cases it improved; and per case rewritten, whether
/// it rises as it was last written.
#[derive(Debug, Clone, Default)]
pub(super) struct Continued {
    pub passes: Vec<Vec<String>>,
    pub rises: Vec<(String, Result<()>)>,
}

/// Run the continuation passes of `sweep` over its finished `cases` in `out`/cases, writing each
/// improved case as `writing` says (no pass when the cases are as a finished continuation left
/// them, or the passes are 0).
pub(super) fn continue_sweep(
    sweep: &Sweep,
    cases: &[PlannedCase],
    out: &Path,
    writing: &Writing,
    quiet: bool,
) -> Result<Continued> {
    let passes = writing.settings.search.continuation_passes;
    let cases_dir = out.join("cases");
    if passes == 0 || recorded(out).as_ref() == Some(&fingerprint(&cases_dir, cases)?) {
        return Ok(Continued::default());
    }
    let neighbours = sweep.neighbours();
    let mut made = Vec::new();
    let mut rises: Vec<(String, Result<()>)> = Vec::new();
    for pass in 1..=passes {
        let started = std::time::Instant::now();
        let states = cases
            .par_iter()
            .map(|c| state(&cases_dir.join(&c.name), c))
            .collect::<Result<Vec<State>>>()?;
        let better = cases
            .par_iter()
            .enumerate()
            .map(|(i, c)| improved(c, &states[i], &neighbours[i], (cases, &states), writing))
            .collect::<Result<Vec<_>>>()?;
        let mut names = Vec::new();
        for ((c, s), r) in cases.iter().zip(&states).zip(better) {
            if let Some(mut r) = r {
                let tolerance = writing.settings.relative_cost_tolerance;
                r.optima = merged_optima(s.summary.optima.clone(), r.optima, tolerance);
                r.starts = s.summary.starts.iter().cloned().chain(r.starts).collect();
                let rose = write_one(sweep, c, &cases_dir.join(&c.name), (Ok(r), started), writing, false)?;
                names.push(c.name.clone());
                rises.push((c.name.clone(), rose));
            }
        }
        if !quiet {
            eprintln!("sweep: continuation pass {pass}: {} cases improved", names.len());
        }
        let done = names.is_empty();
        made.push(names);
        if done {
            break;
        }
    }
    let record = Record {
        fingerprint: fingerprint(&cases_dir, cases)?,
        passes: made.clone(),
    };
    let text = toml::to_string(&record).map_err(|e| Error::Bug(format!("{CONTINUATION}: {e}")))?;
    crate::io::write_atomic(&out.join(CONTINUATION), text.as_bytes())?;
    // a case rewritten in several passes counts as last written
    let last = |k: usize| !rises[k + 1..].iter().any(|(n, _)| *n == rises[k].0);
    let rises = (0..rises.len())
        .filter(|&k| last(k))
        .map(|k| rises[k].clone())
        .collect();
    Ok(Continued { passes: made, rises })
}

/// Case `c` (state `s`) started from its `neighbours` (indices into `all`, the cases and their
/// states) whose motions are feasible: its new result when that is cheaper or newly feasible.
fn improved(
    c: &PlannedCase,
    s: &State,
    neighbours: &[usize],
    (cases, states): (&[PlannedCase], &[State]),
    writing: &Writing,
) -> Result<Option<crate::predict::case::CaseResult>> {
    let from: Vec<Neighbour> = neighbours
        .iter()
        .filter(|&&j| states[j].record.feasible)
        .map(|&j| Neighbour {
            name: &cases[j].name,
            model: &states[j].model,
            controls: &states[j].record.controls,
        })
        .collect();
    if from.is_empty() {
        return Ok(None);
    }
    let previous = s.summary.feasible.then_some(s.summary.cost);
    continue_case(
        (&c.study, &c.study.cases[0], &c.buttocks),
        writing.settings,
        &from,
        previous,
    )
}

/// The finished case `c` in `dir`: its model, its `case.toml` and its `summary.toml`.
fn state(dir: &Path, c: &PlannedCase) -> Result<State> {
    Ok(State {
        model: case_model(&c.study, &c.study.cases[0], &c.buttocks)?,
        record: CaseRecord::read(&dir.join(CASE_RECORD))?,
        summary: Summary::read(&dir.join("summary.toml"))?,
    })
}

/// SHA-256 of the manifests of `cases` in `cases_dir`, in plan order.
fn fingerprint(cases_dir: &Path, cases: &[PlannedCase]) -> Result<String> {
    let mut text = String::new();
    for c in cases {
        text += &small_file(&cases_dir.join(&c.name).join(MANIFEST))?;
    }
    Ok(crate::io::sha256_hex(text.as_bytes()))
}

/// The fingerprint a finished continuation recorded in `out`, if it did and the file reads.
fn recorded(out: &Path) -> Option<String> {
    let path = out.join(CONTINUATION);
    let text = small_file(&path).ok()?;
    toml::from_str::<Record>(&text).ok().map(|r| r.fingerprint)
}
