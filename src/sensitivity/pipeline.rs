//! How the sensitivity study's runs share the pipeline: each run's ingest (seat-off convention), fit
//! (thickness rule) and prediction cases, the distinct case predictions keyed by what they depend
//! on, and what each run had to redo. `sts-lab departures` runs what this module plans.

use super::{case_identity, case_outcome, FitOutcome, Run, RunOutcome};
use crate::contact::population::PopulationFit;
use crate::departures::{registry, Choices, Key};
use crate::error::{Error, Location, Result};
use crate::events::SeatOffRule;
use crate::predict::case::CaseResult;
use crate::predict::study::{Buttocks, ButtocksSource, Study};
use crate::validation::Normative;
use std::collections::BTreeMap;
use std::path::Path;

/// One run's place in the pipeline: its ingest (seat-off convention), fit key and cases.
pub struct Planned {
    pub run: Run,
    /// The seat-off convention of the run's ingest (a [`SeatOffRule`] key).
    pub convention: String,
    /// The thickness rule (the fit's departure).
    pub thickness: String,
    /// Per case: `study/case`, the study (with the run's departures) and the case's index.
    pub cases: Vec<(String, Study, usize)>,
}

/// A fit's identity: the SHA-256 of its `seat_contact.csv` and the thickness rule.
pub type FitKey = (String, String);

/// The distinct case predictions by key (see [`job_key`]), and per run the key of each of its
/// cases (in [`Planned::cases`] order).
pub struct Jobs {
    pub jobs: BTreeMap<String, (Study, usize, Buttocks)>,
    pub keys_of_run: Vec<Vec<Result<String>>>,
}

/// The default run and the runs that flip a departure of `only` (every run when it is empty); a key
/// that is not a departure is an error.
pub fn selected(runs: Vec<Run>, only: &[String]) -> Result<Vec<Run>> {
    let known = registry()?;
    if let Some(k) = only.iter().find(|k| !known.iter().any(|d| &d.key == *k)) {
        let keys: Vec<&str> = known.iter().map(|d| d.key.as_str()).collect();
        return Err(Error::input(
            Location::file(Path::new("--only")),
            format!("'{k}' is not a departure (known: {})", keys.join(", ")),
        ));
    }
    Ok(runs
        .into_iter()
        .filter(|r| match &r.departure {
            Some((k, _)) => only.is_empty() || only.contains(k),
            None => true,
        })
        .collect())
}

/// The seat-off convention a run's ingest uses: the run's own when it flips `seat_off_fx`, else the
/// lab's.
fn convention(run: &Run, lab: SeatOffRule) -> String {
    match &run.departure {
        Some((k, a)) if k == "seat_off_fx" => a.clone(),
        _ => lab.key().to_string(),
    }
}

/// Every run with its convention, thickness rule and the embedded studies' cases under the run's
/// departures (over `base`, the experiment's choices, and each study's own).
pub fn planned(runs: Vec<Run>, base: &Choices, lab: SeatOffRule) -> Result<Vec<Planned>> {
    let studies = Study::embedded()?;
    runs.into_iter()
        .map(|run| {
            let choices = run.choices(base)?;
            let cases = studies
                .iter()
                .map(|s| {
                    let mut s = s.clone();
                    s.departures = run.choices(&base.overlaid(&s.departures))?;
                    Ok((0..s.cases.len())
                        .map(|k| (format!("{}/{}", s.name, s.cases[k].name), s.clone(), k))
                        .collect::<Vec<_>>())
                })
                .collect::<Result<Vec<_>>>()?
                .into_iter()
                .flatten()
                .collect();
            Ok(Planned {
                convention: convention(&run, lab),
                thickness: choices.get(Key::ThicknessFactor).to_string(),
                run,
                cases,
            })
        })
        .collect()
}

/// The buttocks fit-buttocks chooses from `fit`.
pub fn chosen(fit: &PopulationFit) -> Result<Buttocks> {
    let model = fit.choice.model;
    let f = fit
        .fits
        .iter()
        .find(|f| f.model == model)
        .ok_or_else(|| Error::rejected(format!("no fit of the chosen model {}", model.key())))?;
    Ok(Buttocks {
        model,
        params: f.params.clone(),
        thickness_factor: f.thickness_factor,
        source: "fit-buttocks".into(),
    })
}

/// The distinct case predictions of every run, `fits[fit_of_run[i]]` being run i's fitted buttocks.
pub fn jobs(planned: &[Planned], fit_of_run: &[FitKey], fits: &BTreeMap<FitKey, Result<Buttocks>>) -> Jobs {
    let mut jobs = BTreeMap::new();
    let keys_of_run = planned
        .iter()
        .zip(fit_of_run)
        .map(|(p, fit)| {
            p.cases
                .iter()
                .map(|(_, study, k)| {
                    let b = case_buttocks(study, *k, &fits[fit])?;
                    let key = job_key(study, *k, &b)?;
                    jobs.entry(key.clone()).or_insert_with(|| (study.clone(), *k, b));
                    Ok(key)
                })
                .collect()
        })
        .collect();
    Jobs { jobs, keys_of_run }
}

/// The fitted buttocks a study of `source` uses: the fit's choice, or Table 4.1's.
fn case_buttocks(study: &Study, k: usize, fit: &Result<Buttocks>) -> Result<Buttocks> {
    let wanted = &study.cases[k].buttocks;
    match wanted.source {
        ButtocksSource::Table41 => Buttocks::table_4_1(wanted.model),
        ButtocksSource::Chosen => fit.clone(),
    }
}

/// A case prediction's identity: the case, its buttocks (bits of every number) and the departures
/// it uses.
fn job_key(study: &Study, k: usize, b: &Buttocks) -> Result<String> {
    let c = &study.cases[k];
    let bits: Vec<String> = b.params.iter().map(|p| format!("{:016x}", p.to_bits())).collect();
    Ok(format!(
        "{}/{}|{}|{}|{:016x}|{}",
        study.name,
        c.name,
        b.model.key(),
        bits.join(","),
        b.thickness_factor.to_bits(),
        case_identity(&study.departures, c.muscles)?
    ))
}

/// What the runs found: per run (in `planned` order) what it reran first (an ingest, fit or case
/// prediction no earlier run shares), its fitted buttocks and each case's outcome against the
/// normative data of its convention.
pub fn outcomes(
    planned: &[Planned],
    fit_of_run: &[FitKey],
    fits: &BTreeMap<FitKey, Result<Buttocks>>,
    jobs: &Jobs,
    predicted: &BTreeMap<String, Result<CaseResult>>,
    normatives: &BTreeMap<String, Normative>,
) -> Vec<RunOutcome> {
    let mut seen_ingest = Vec::new();
    let mut seen_fit = Vec::new();
    let mut seen_job = Vec::new();
    let mut outcomes = Vec::new();
    for ((p, fit), keys) in planned.iter().zip(fit_of_run).zip(&jobs.keys_of_run) {
        let mut reran = Vec::new();
        if !seen_ingest.contains(&p.convention) {
            seen_ingest.push(p.convention.clone());
            reran.push("ingest".to_string());
        }
        if !seen_fit.contains(fit) {
            seen_fit.push(fit.clone());
            reran.push("fit-buttocks".to_string());
        }
        let fresh = keys
            .iter()
            .filter_map(|k| k.as_ref().ok())
            .filter(|k| !seen_job.contains(*k))
            .cloned()
            .collect::<Vec<_>>();
        if !fresh.is_empty() {
            reran.push(format!("predict ({} of {} cases)", fresh.len(), keys.len()));
        }
        seen_job.extend(fresh);
        let cases = p
            .cases
            .iter()
            .zip(keys)
            .map(|((name, _, _), key)| {
                let outcome = key.clone().and_then(|k| match &predicted[&k] {
                    Ok(r) => case_outcome(r, &normatives[&p.convention]),
                    Err(e) => Err(e.clone()),
                });
                (name.clone(), outcome)
            })
            .collect();
        outcomes.push(RunOutcome {
            run: p.run.clone(),
            reran: reran.join(", "),
            fit: fit_outcome(&fits[fit]),
            cases,
        });
    }
    outcomes
}

/// The run's fitted buttocks as the results table holds them.
fn fit_outcome(b: &Result<Buttocks>) -> Result<FitOutcome> {
    let b = b.as_ref().map_err(Clone::clone)?;
    Ok(FitOutcome {
        model: b.model.key().to_string(),
        params: b
            .model
            .parameter_names()
            .iter()
            .zip(b.model.parameter_units())
            .zip(&b.params)
            .map(|((n, u), v)| (with_unit(n, u), *v))
            .collect(),
        thickness_factor: b.thickness_factor,
    })
}

/// A parameter's column name with its unit (`mu1` in N: `mu1_n`; `c` in N s/m: `c_ns_per_m`).
fn with_unit(name: &str, unit: &str) -> String {
    match unit {
        "-" => name.to_string(),
        u => format!("{name}_{}", u.to_lowercase().replace(' ', "").replace('/', "_per_")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_carry_their_units() {
        assert_eq!(with_unit("mu1", "N"), "mu1_n");
        assert_eq!(with_unit("c", "N s/m"), "c_ns_per_m");
        assert_eq!(with_unit("alpha1", "-"), "alpha1");
    }

    #[test]
    fn an_unknown_departure_is_named_with_the_known_ones() {
        let e = selected(vec![], &["no_such_key".into()]).unwrap_err().to_string();
        assert!(
            e.contains("'no_such_key' is not a departure") && e.contains("thickness_factor"),
            "{e}"
        );
    }

    #[test]
    fn runs_of_only_one_departure_keep_the_default() {
        let runs = super::super::plan(&Choices::default()).unwrap();
        let kept = selected(runs, &["thickness_factor".into()]).unwrap();
        assert!(kept[0].departure.is_none());
        assert!(kept[1..]
            .iter()
            .all(|r| r.departure.as_ref().is_some_and(|(k, _)| k == "thickness_factor")));
        assert!(kept.len() >= 2);
    }
}
