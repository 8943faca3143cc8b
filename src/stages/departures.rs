//! `sts-lab departures`: the sensitivity study of the departures from the thesis. The default
//! pipeline (ingest, fit-buttocks, predict of every embedded study) runs once, then once per
//! departure with its switch at each other alternative ([`crate::sensitivity::plan`]).
//! A run reuses every stage its switch does not touch: one ingest per seat-off convention, one fit
//! per distinct `seat_contact.csv` and thickness rule, one prediction per distinct case (buttocks and
//! the departures the case uses). Results go to `analysis/departures/`: `results.csv` and
//! `results.parquet` (one row per run), `changes.csv` (every output's change from the default), and
//! `runs/ingest-<convention>/` (each ingest).

use super::ingest::{self, IngestConfig, IngestOptions};
use super::progress::Progress;
use super::provenance::{config, provenance, write_with_provenance};
use crate::contact::population::fit_population;
use crate::error::{Error, Location, Result};
use crate::events::SeatOffRule;
use crate::io::seat_contact::read_seat_contact;
use crate::predict::case::{run_case, CaseResult};
use crate::predict::study::{Buttocks, Study};
use crate::sensitivity::pipeline::{self, FitKey};
use crate::sensitivity::{changes_csv, plan, results_csv, results_parquet, RunOutcome};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `sts-lab departures`: the sensitivity study, or with `list` or `markdown` only the
/// registry printed.
#[derive(Debug, Clone, clap::Args)]
pub struct DeparturesOptions {
    /// The lab's export folder the pipeline starts from.
    #[arg(long, default_value = "raw_data")]
    pub raw: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "analysis/departures")]
    pub out: PathBuf,
    /// Experiment whose settings and [departures] the default run uses; default: the embedded experiments/default.toml.
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Flip only this departure (repeatable; default: every one).
    #[arg(long)]
    pub only: Vec<String>,
    /// Only print the registry: key, default, the thesis' alternative, whether the default departs.
    #[arg(long, conflicts_with = "markdown")]
    pub list: bool,
    /// Only print the registry as Markdown (docs/departures.md is this text).
    #[arg(long)]
    pub markdown: bool,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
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
            force: false,
            quiet: true,
        })?;
        if !opts.quiet {
            super::progress::note(&format!("departures: ingest with seat_off_fx = {c}"));
        }
        out.insert(c.clone(), target);
    }
    Ok(out)
}

/// Run the sensitivity study.
pub fn run(opts: &DeparturesOptions) -> Result<DeparturesSummary> {
    let start = Instant::now();
    let loaded = crate::experiment::load(opts.experiment.as_deref(), None)?;
    let lab_path = opts.raw.join("lab.toml");
    if !lab_path.is_file() {
        return Err(Error::input(
            Location::file(&lab_path),
            "expected the lab's export folder (run `sts-lab synth raw_data/` for the digital twin)",
        ));
    }
    let lab = crate::io::lab::Lab::read(&lab_path)?.events.seat_off_fx;
    let base = loaded.experiment.departures.clone();
    let planned = pipeline::planned(pipeline::selected(plan(&base)?, &opts.only)?, &base, lab)?;
    let inputs = [Some(opts.raw.as_path()), opts.experiment.as_deref()];
    let out = super::output_dir(&opts.out, &inputs, opts.force)?;
    let mut conventions: Vec<String> = planned.iter().map(|p| p.convention.clone()).collect();
    conventions.sort();
    conventions.dedup();
    let ingest_dirs = ingests(opts, out.path(), &conventions)?;
    // one fit per (seat_contact.csv bytes, thickness rule), without the bootstrap (the study compares
    // point estimates)
    let mut fits: BTreeMap<FitKey, Result<Buttocks>> = BTreeMap::new();
    let mut fit_of_run = Vec::new();
    for p in &planned {
        let contact = ingest_dirs[&p.convention].join("seat_contact.csv");
        let bytes = crate::io::text::read_input(&contact, crate::io::text::MAX_INPUT_BYTES)?;
        let key = (crate::io::sha256_hex(&bytes), p.thickness.clone());
        if !fits.contains_key(&key) {
            let mut config = loaded.experiment.fit_buttocks.clone();
            config.fit.fit_thickness_factor = p.thickness == "fitted_kappa";
            config.bootstrap.bootstrap_resamples = 0;
            let b = read_seat_contact(&contact)
                .and_then(|c| fit_population(c, &contact, config, |_| {}, |_| {}))
                .and_then(|s| pipeline::chosen(&s));
            fits.insert(key.clone(), b);
        }
        fit_of_run.push(key);
    }
    // the distinct case predictions, each once
    let settings = &loaded.experiment.predict.routine;
    let jobs = pipeline::jobs(&planned, &fit_of_run, &fits);
    let progress = Progress::new(jobs.jobs.len() as u64, "departures", opts.quiet);
    // the muscle-driven cases, the longest, first: the others fill the cores at the end
    let mut order: Vec<(&String, &(Study, usize, Buttocks))> = jobs.jobs.iter().collect();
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
    let outcomes = pipeline::outcomes(&planned, &fit_of_run, &fits, &jobs, &predicted, &normatives);
    let mut sources = vec![lab_path];
    sources.extend(opts.experiment.clone());
    let config = config([
        ("runs", toml::Value::from(outcomes.len() as i64)),
        ("raw", toml::Value::from(opts.raw.display().to_string())),
    ]);
    let prov = provenance("departures", &config, &sources)?;
    write_with_provenance(
        &out.path().join("results.csv"),
        results_csv(&outcomes)?.as_bytes(),
        &prov,
    )?;
    write_with_provenance(&out.path().join("results.parquet"), &results_parquet(&outcomes)?, &prov)?;
    write_with_provenance(
        &out.path().join("changes.csv"),
        changes_csv(&outcomes)?.as_bytes(),
        &prov,
    )?;
    out.commit()?;
    Ok(DeparturesSummary {
        cases_asked: jobs.keys_of_run.iter().map(Vec::len).sum(),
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
