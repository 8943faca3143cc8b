//! `sts-lab departures`: the sensitivity study of the departures from the thesis. The default
//! pipeline (ingest, fit-buttocks, predict of every embedded study) runs once, then once per
//! departure with its switch at each other alternative ([`crate::departures::sensitivity::plan`]).
//! A run reuses every stage its switch does not touch: one ingest per seat-off convention, one fit
//! per distinct `seat_contact.csv` and thickness rule, one prediction per distinct case (buttocks and
//! the departures the case uses). Results go to `analysis/departures/`: `results.csv` and
//! `results.parquet` (one row per run), `changes.csv` (every output's change from the default), and
//! `runs/ingest-<convention>/` (each ingest).

use super::ingest::{self, IngestConfig, IngestOptions};
use super::progress::Progress;
use super::provenance::{config, provenance, write_with_provenance};
use crate::contact::fit::Model;
use crate::contact::population::{fit_population, PopulationFit};
use crate::departures::sensitivity::{
    case_identity, case_outcome, changes_csv, plan, results_csv, results_parquet, FitOutcome, Run, RunOutcome,
};
use crate::departures::Choices;
use crate::error::{Error, Location, Result};
use crate::events::SeatOffRule;
use crate::io::seat_contact::read_seat_contact;
use crate::predict::case::{run_case, CaseResult};
use crate::study::{Buttocks, ButtocksSource, Study};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `sts-lab departures` (the study; `--list` and `--markdown` print the registry).
#[derive(Debug, Clone)]
pub struct DeparturesOptions {
    /// The lab's export folder (as for ingest).
    pub raw: PathBuf,
    /// Output folder.
    pub out: PathBuf,
    /// Experiment whose settings and `[departures]` are the default run's; `None`: the embedded one.
    pub experiment: Option<PathBuf>,
    /// Flip only these departures (keys of the registry); empty: every one.
    pub only: Vec<String>,
    pub quiet: bool,
}

/// What the study did.
#[derive(Debug, Clone)]
pub struct DeparturesSummary {
    pub outcomes: Vec<RunOutcome>,
    /// Ingests, fits and case predictions run (each once, shared by the runs that need it).
    pub ingests: usize,
    pub fits: usize,
    pub predictions: usize,
    /// Case predictions the runs asked for (the rest were reused).
    pub cases_asked: usize,
    pub seconds: f64,
}

/// One run's place in the pipeline: its ingest (seat-off convention), fit key and cases.
struct Planned {
    run: Run,
    convention: String,
    /// The thickness rule (the fit's departure).
    thickness: String,
    /// Per case: `study/case`, the study (with the run's departures) and the case's index.
    cases: Vec<(String, Study, usize)>,
}

/// The seat-off convention a run's ingest uses: the run's own when it flips `seat_off_fx`, else the
/// lab's.
fn convention(run: &Run, lab: SeatOffRule) -> String {
    match &run.departure {
        Some((k, a)) if k == "seat_off_fx" => a.clone(),
        _ => lab.key().to_string(),
    }
}

fn planned(runs: Vec<Run>, base: &Choices, lab: SeatOffRule) -> Result<Vec<Planned>> {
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
                thickness: choices.get("thickness_factor").to_string(),
                run,
                cases,
            })
        })
        .collect()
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

/// The buttocks fit-buttocks chooses from `summary`.
fn chosen(summary: &PopulationFit) -> Result<Buttocks> {
    let model: Model = summary.choice.model;
    let f = summary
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

/// Run every ingest the runs need (one per convention) into `dir/runs/ingest-<convention>/`.
fn ingests(opts: &DeparturesOptions, dir: &Path, conventions: &[String]) -> Result<BTreeMap<String, PathBuf>> {
    let mut out = BTreeMap::new();
    for c in conventions {
        let rule = SeatOffRule::named(c).ok_or_else(|| Error::Bug(format!("seat-off convention {c}")))?;
        let target = dir.join("runs").join(format!("ingest-{c}"));
        ingest::run(&IngestOptions {
            raw: opts.raw.clone(),
            out: target.clone(),
            config: IngestConfig {
                seat_off_fx: Some(rule),
                ..Default::default()
            },
            quiet: true,
        })?;
        if !opts.quiet {
            println!("departures: ingest with seat_off_fx = {c}");
        }
        out.insert(c.clone(), target);
    }
    Ok(out)
}

/// The default run and the runs that flip a departure of `only` (every run when it is empty); a key
/// that is not a departure is an error.
fn selected(runs: Vec<Run>, only: &[String]) -> Result<Vec<Run>> {
    let known = crate::departures::registry()?;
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

/// Run the sensitivity study.
pub fn run(opts: &DeparturesOptions) -> Result<DeparturesSummary> {
    let start = Instant::now();
    let loaded = super::experiment::load(opts.experiment.as_deref(), None)?;
    let lab_path = opts.raw.join("lab.toml");
    if !lab_path.is_file() {
        return Err(Error::input(
            Location::file(&lab_path),
            "expected the lab's export folder (run `sts-lab synth raw_data/` for the digital twin)",
        ));
    }
    let lab = crate::io::lab::Lab::read(&lab_path)?.events.seat_off_fx;
    let base = loaded.experiment.departures.clone();
    let planned = planned(selected(plan(&base)?, &opts.only)?, &base, lab)?;
    let out = crate::io::OutputDir::begin(&opts.out)?;
    let mut conventions: Vec<String> = planned.iter().map(|p| p.convention.clone()).collect();
    conventions.sort();
    conventions.dedup();
    let ingest_dirs = ingests(opts, out.path(), &conventions)?;
    // one fit per (seat_contact.csv bytes, thickness rule), without the bootstrap (the study compares
    // point estimates)
    let mut fits: BTreeMap<(String, String), Result<Buttocks>> = BTreeMap::new();
    let mut fit_of_run = Vec::new();
    for p in &planned {
        let contact = ingest_dirs[&p.convention].join("seat_contact.csv");
        let bytes = std::fs::read(&contact).map_err(|e| Error::io(&contact, e))?;
        let key = (crate::io::sha256_hex(&bytes), p.thickness.clone());
        if !fits.contains_key(&key) {
            let mut config = loaded.experiment.fit_buttocks.clone();
            config.fit.fit_thickness_factor = p.thickness == "fitted_kappa";
            config.bootstrap.bootstrap_resamples = 0;
            let b = read_seat_contact(&contact)
                .and_then(|c| fit_population(c, &contact, config, |_| {}, |_| {}))
                .and_then(|s| chosen(&s));
            fits.insert(key.clone(), b);
        }
        fit_of_run.push(key);
    }
    // the distinct case predictions, each once
    let settings = &loaded.experiment.predict.routine;
    let mut jobs: BTreeMap<String, (Study, usize, Buttocks)> = BTreeMap::new();
    let mut keys_of_run: Vec<Vec<Result<String>>> = Vec::new();
    for (p, fit) in planned.iter().zip(&fit_of_run) {
        let keys = p
            .cases
            .iter()
            .map(|(_, study, k)| {
                let b = case_buttocks(study, *k, &fits[fit])?;
                let key = job_key(study, *k, &b)?;
                jobs.entry(key.clone()).or_insert_with(|| (study.clone(), *k, b));
                Ok(key)
            })
            .collect();
        keys_of_run.push(keys);
    }
    let progress = Progress::new(jobs.len() as u64, "departures", opts.quiet);
    // the muscle-driven cases, the longest, first: the others fill the cores at the end
    let mut order: Vec<(&String, &(Study, usize, Buttocks))> = jobs.iter().collect();
    order.sort_by_key(|(_, (study, k, _))| !study.cases[*k].muscles);
    let predicted: BTreeMap<String, Result<CaseResult>> = order
        .into_par_iter()
        .map(|(key, (study, k, b))| {
            let case = &study.cases[*k];
            let flipped: Vec<String> = study
                .departures
                .explicit()
                .iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            let with = if flipped.is_empty() {
                "defaults".to_string()
            } else {
                flipped.join(", ")
            };
            let name = format!("{}/{} ({with})", study.name, case.name);
            progress.start(&name);
            let r = run_case(study, case, b, settings);
            progress.tick(&name);
            (key.clone(), r)
        })
        .collect();
    progress.finish();
    let mut normatives = BTreeMap::new();
    for (c, dir) in &ingest_dirs {
        normatives.insert(c.clone(), crate::validation::normative(dir)?);
    }
    let mut seen_ingest = Vec::new();
    let mut seen_fit = Vec::new();
    let mut seen_job = Vec::new();
    let mut outcomes = Vec::new();
    for ((p, fit), keys) in planned.iter().zip(&fit_of_run).zip(&keys_of_run) {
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
    let mut sources = vec![lab_path];
    sources.extend(opts.experiment.clone());
    let config = config([
        ("runs", toml::Value::from(outcomes.len() as i64)),
        ("raw", toml::Value::from(opts.raw.display().to_string())),
    ]);
    let prov = provenance("departures", &config, &sources)?;
    write_with_provenance(
        &out.path().join("results.csv"),
        results_csv(&outcomes).as_bytes(),
        &prov,
    )?;
    write_with_provenance(&out.path().join("results.parquet"), &results_parquet(&outcomes)?, &prov)?;
    write_with_provenance(
        &out.path().join("changes.csv"),
        changes_csv(&outcomes).as_bytes(),
        &prov,
    )?;
    out.commit()?;
    Ok(DeparturesSummary {
        cases_asked: keys_of_run.iter().map(Vec::len).sum(),
        outcomes,
        ingests: ingest_dirs.len(),
        fits: fits.len(),
        predictions: predicted.len(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The printed summary: what ran, and per run its fit and every case's cost_torque and duration.
pub fn report(s: &DeparturesSummary) -> String {
    let mut out = format!(
        "departures: {} runs; {} ingests, {} fits, {} case predictions for {} asked ({} reused) in {:.0} s\n",
        s.outcomes.len(),
        s.ingests,
        s.fits,
        s.predictions,
        s.cases_asked,
        s.cases_asked - s.predictions,
        s.seconds
    );
    for o in &s.outcomes {
        let fit = match &o.fit {
            Ok(f) => format!(
                "{} {}",
                f.model,
                f.params.first().map_or(String::new(), |(n, v)| format!("{n} {v:.1}"))
            ),
            Err(e) => format!("fit failed: {e}"),
        };
        out += &format!("  {:<40} {:<28} reran: {}\n", o.run.label(), fit, o.reran);
        for (key, c) in &o.cases {
            out += &match c {
                Ok(c) => format!(
                    "      {:<34} cost_torque {:>9.1}  duration {:>6}  {}\n",
                    key,
                    c.cost_torque,
                    c.events_s.map_or("-".into(), |e| format!("{:.2} s", e[5] - e[0])),
                    if c.rose { "rose" } else { "did not rise" }
                ),
                Err(e) => format!("      {key:<34} failed: {e}\n"),
            };
        }
    }
    out
}
