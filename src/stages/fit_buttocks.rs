//! `sts-lab fit-buttocks`: the four candidate Kelvin-Voigt buttocks models fitted across the
//! population (section 4.2.2), their errors compared (Kruskal-Wallis, multiple comparisons; section
//! 4.2.3), and the choice of the model the prediction engine uses (docs/data-contract.md), written to
//! `analysis/buttocks/`.

use super::progress::Progress;
use super::provenance::{provenance, write_with_provenance};
use crate::contact::bootstrap::{bootstrap, Intervals};
use crate::contact::choice::{choose, monotone_over, Candidate, Choice};
use crate::contact::files::{
    Chosen, Dropped, Fits, KruskalWallisFile, ModelFitFile, Ordered, PairwiseFile, Rule, StartFile, Stats,
};
use crate::contact::fit::{fit_model, predict, sse_n2, Frame, Model, ModelFit};
use crate::data::table_4_1;
use crate::error::{Error, Location, Result};
use crate::experiment::FitButtocksConfig;
use crate::io::seat_contact::{read_seat_contact, ContactTrial, RejectedTrial};
use crate::io::tables::{num, CsvTable};
use crate::io::toml_with_header;
use crate::stats::{dunn, kruskal_wallis, tukey_kramer, Adjustment, KruskalWallis, Pairwise};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options of `sts-lab fit-buttocks`.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The ingest outputs (reads `seat_contact.csv`).
    pub ingest: PathBuf,
    /// Output folder.
    pub out: PathBuf,
    /// Experiment whose `[fit_buttocks]` settings are used; `None`: the embedded default.
    pub experiment: Option<PathBuf>,
    pub quiet: bool,
}

/// The three multiple-comparison methods, in output order.
pub const METHODS: [&str; 3] = ["tukey_kramer", "dunn_bonferroni", "dunn_holm"];

/// What a run found.
#[derive(Debug, Clone)]
pub struct FitSummary {
    pub config: FitButtocksConfig,
    /// The fitted models, in [`Model::ALL`] order.
    pub fits: Vec<ModelFit>,
    /// Each fit's 95 % parameter intervals (bootstrap over participants), in `fits` order.
    pub intervals: Vec<Intervals>,
    pub trials: Vec<ContactTrial>,
    pub rejected: Vec<RejectedTrial>,
    /// Per trial (in `trials` order) and model (ALL order): SSE per frame, N².
    pub trial_errors: Vec<Vec<f64>>,
    /// Per participant (sorted): trials used and the mean over its trials of the SSE per frame, N²,
    /// per model (section 4.2.3: one error per participant-model pair).
    pub participant_errors: Vec<(String, usize, Vec<f64>)>,
    pub kruskal_wallis: KruskalWallis,
    /// Pairwise comparisons per method of [`METHODS`].
    pub pairwise: Vec<Vec<Pairwise>>,
    /// Lowest measured stretch (dimensionless): the range checked and plotted is [this, 1].
    pub stretch_min: f64,
    /// Mean undeformed thickness over the trials, m (for the linear spring's force-stretch curve).
    pub mean_thickness_m: f64,
    /// Whether each model's spring is monotone over the measured range (ALL order).
    pub monotone: Vec<bool>,
    pub choice: Choice,
}

impl FitSummary {
    /// The fit of `model`.
    pub fn fit(&self, model: Model) -> &ModelFit {
        &self.fits[Model::ALL.iter().position(|m| *m == model).unwrap_or(0)]
    }

    /// Mean over participants of the participant errors, per model (N² per frame).
    pub fn mean_errors(&self) -> Vec<f64> {
        mean_errors(&self.participant_errors)
    }
}

/// Mean over participants of `(participant, trials, errors per model)`, per model (N² per frame).
fn mean_errors(participant_errors: &[(String, usize, Vec<f64>)]) -> Vec<f64> {
    let n = participant_errors.len().max(1) as f64;
    (0..Model::ALL.len())
        .map(|m| participant_errors.iter().map(|p| p.2[m]).sum::<f64>() / n)
        .collect()
}

fn stats_error(path: &Path, e: crate::stats::StatsError) -> Error {
    Error::input(Location::file(path), format!("model errors cannot be compared: {e}"))
}

/// Run `sts-lab fit-buttocks`: the outputs replace `opts.out` whole when the fit succeeds (a failed
/// or killed run keeps the previous ones; a second run on the same folder is refused while one runs).
pub fn run(opts: &FitOptions) -> Result<FitSummary> {
    let loaded = super::experiment::load(opts.experiment.as_deref(), None)?;
    let contact_path = crate::io::made_by(&opts.ingest.join("seat_contact.csv"), "sts-lab ingest RAW")?;
    let out = crate::io::OutputDir::begin(&opts.out)?;
    let summary = fit(&contact_path, loaded.experiment.fit_buttocks.clone(), opts.quiet)?;
    let mut sources = vec![contact_path];
    sources.extend(opts.experiment.clone());
    write_outputs(out.path(), &summary, &sources)?;
    out.commit()?;
    Ok(summary)
}

/// Fit the four models to `contact_path` (an ingest's `seat_contact.csv`) with `config`, compare
/// them and choose one (sections 4.2.2-4.2.3), without writing.
pub fn fit(contact_path: &Path, config: FitButtocksConfig, quiet: bool) -> Result<FitSummary> {
    let contact = read_seat_contact(contact_path)?;
    if contact.trials.is_empty() {
        return Err(Error::input(
            Location::file(contact_path),
            "expected at least one accepted trial with seat contact (run `sts-lab ingest` first)",
        ));
    }
    let frames: Vec<Frame> = contact.trials.iter().flat_map(|t| t.frames.iter().copied()).collect();
    let progress = Progress::new(Model::ALL.len() as u64, "fit", quiet);
    let fits: Vec<ModelFit> = Model::ALL
        .iter()
        .map(|&m| {
            progress.start(m.label());
            let f = fit_model(m, &frames, &config.fit);
            progress.tick(m.label());
            f
        })
        .collect();
    progress.finish();
    let groups = participant_frames(&contact.trials);
    let b = &config.bootstrap;
    let intervals: Vec<Intervals> = fits
        .iter()
        .map(|f| bootstrap(f, &groups, &config.fit, b.bootstrap_resamples, b.bootstrap_seed))
        .collect();
    let trial_errors: Vec<Vec<f64>> = contact
        .trials
        .iter()
        .map(|t| {
            fits.iter()
                .map(|f| sse_n2(f.model, &f.params, f.thickness_factor, &t.frames) / t.frames.len() as f64)
                .collect()
        })
        .collect();
    let participant_errors = per_participant(&contact.trials, &trial_errors);
    let groups: Vec<Vec<f64>> = (0..Model::ALL.len())
        .map(|m| participant_errors.iter().map(|p| p.2[m]).collect())
        .collect();
    let alpha = config.choice.significance;
    let kw = kruskal_wallis(&groups).map_err(|e| stats_error(contact_path, e))?;
    let pairwise = vec![
        tukey_kramer(&kw, alpha).map_err(|e| stats_error(contact_path, e))?,
        dunn(&kw, Adjustment::Bonferroni, alpha).map_err(|e| stats_error(contact_path, e))?,
        dunn(&kw, Adjustment::Holm, alpha).map_err(|e| stats_error(contact_path, e))?,
    ];
    let stretch_min = frames.iter().map(|f| f.stretch).fold(1.0, f64::min);
    let mean_thickness_m = contact
        .trials
        .iter()
        .map(|t| t.frames[0].undeformed_thickness_m)
        .sum::<f64>()
        / contact.trials.len() as f64;
    let monotone: Vec<bool> = fits
        .iter()
        .map(|f| {
            monotone_over(
                &f.model.spring(&f.params),
                stretch_min,
                mean_thickness_m,
                config.choice.monotone_grid_points,
            )
        })
        .collect();
    let means = mean_errors(&participant_errors);
    let candidates: Vec<Candidate> = fits
        .iter()
        .enumerate()
        .map(|(m, f)| Candidate {
            model: f.model,
            mean_error_n2: means[m],
            monotone: monotone[m],
        })
        .collect();
    if !fits
        .iter()
        .any(|f| f.starts.get(f.best_start).is_some_and(|b| b.converged))
    {
        let why: Vec<String> = fits
            .iter()
            .map(|f| {
                format!(
                    "{}: {}",
                    f.model.key(),
                    f.starts
                        .get(f.best_start)
                        .map_or("no start", |b| b.termination.as_str())
                )
            })
            .collect();
        return Err(Error::input(
            Location::file(contact_path),
            format!("no model converged ({}); the previous outputs are kept", why.join("; ")),
        ));
    }
    let choice = choose(&candidates, &pairwise[0], config.choice.error_ratio_max)
        .ok_or_else(|| Error::Bug("no candidate model".into()))?;
    Ok(FitSummary {
        intervals,
        config,
        fits,
        trials: contact.trials,
        rejected: contact.rejected,
        trial_errors,
        participant_errors,
        kruskal_wallis: kw,
        pairwise,
        stretch_min,
        mean_thickness_m,
        monotone,
        choice,
    })
}

/// The frames of each participant (participants in first-seen order).
fn participant_frames(trials: &[ContactTrial]) -> Vec<Vec<Frame>> {
    let mut ids: Vec<&str> = Vec::new();
    let mut out: Vec<Vec<Frame>> = Vec::new();
    for t in trials {
        match ids.iter().position(|p| *p == t.participant) {
            Some(i) => out[i].extend(t.frames.iter().copied()),
            None => {
                ids.push(&t.participant);
                out.push(t.frames.clone());
            }
        }
    }
    out
}

fn per_participant(trials: &[ContactTrial], errors: &[Vec<f64>]) -> Vec<(String, usize, Vec<f64>)> {
    let mut by: BTreeMap<&str, Vec<&Vec<f64>>> = BTreeMap::new();
    for (t, e) in trials.iter().zip(errors) {
        by.entry(&t.participant).or_default().push(e);
    }
    by.into_iter()
        .map(|(p, es)| {
            let n = es.len();
            let mean = (0..Model::ALL.len())
                .map(|m| es.iter().map(|e| e[m]).sum::<f64>() / n as f64)
                .collect();
            (p.to_string(), n, mean)
        })
        .collect()
}

/// `fits.toml` of `s`: every model's fit beside Table 4.1.
fn fits_file(s: &FitSummary) -> Result<Fits> {
    let thesis = table_4_1()?;
    let models = s
        .fits
        .iter()
        .zip(&s.intervals)
        .map(|(f, iv)| {
            let best = &f.starts[f.best_start];
            let mut ci95 = Ordered::of(f.model, &iv.params);
            ci95.0.push(("thickness_factor".into(), iv.thickness_factor));
            let starts = if f.starts.len() > 1 {
                f.starts
                    .iter()
                    .map(|st| StartFile {
                        initial: Ordered::of(f.model, &st.initial),
                        end: Ordered::of(f.model, &st.params),
                        sse: st.sse_n2,
                        iterations: st.iterations,
                        converged: st.converged,
                        termination: st.termination.clone(),
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let entry = ModelFitFile {
                parameters: Ordered::of(f.model, &f.params),
                thickness_factor: f.thickness_factor,
                ci95,
                sse: f.sse_n2,
                rmse_n: f.rmse_n,
                converged: best.converged,
                iterations: best.iterations,
                termination: best.termination.clone(),
                thesis: Ordered::of(f.model, &thesis.params(f.model)),
                starts,
            };
            (f.model.key().to_string(), entry)
        })
        .collect();
    Ok(Fits {
        trials: s.trials.len(),
        frames: s.fits.first().map_or(0, |f| f.frames),
        damping_min_ns_per_m: s.config.fit.damping_min_ns_per_m,
        stretch_min: s.stretch_min,
        mean_undeformed_thickness_m: s.mean_thickness_m,
        bootstrap_resamples: s.config.bootstrap.bootstrap_resamples,
        bootstrap_seed: s.config.bootstrap.bootstrap_seed,
        models: Ordered(models),
    })
}

/// `stats.toml` of `s`: Kruskal-Wallis and every pairwise comparison.
fn stats_file(s: &FitSummary) -> Stats {
    let kw = &s.kruskal_wallis;
    let key = |i: usize| Model::ALL[i].key().to_string();
    let pairwise = METHODS
        .iter()
        .zip(&s.pairwise)
        .flat_map(|(method, pairs)| {
            pairs.iter().map(move |p| PairwiseFile {
                method: method.to_string(),
                a: key(p.a),
                b: key(p.b),
                mean_rank_diff: p.mean_rank_diff,
                lower: p.lower,
                upper: p.upper,
                p: p.p,
                significant: p.significant(),
            })
        })
        .collect();
    Stats {
        groups: Model::ALL.iter().map(|m| m.key().to_string()).collect(),
        participants: s.participant_errors.len(),
        significance: s.config.choice.significance,
        kruskal_wallis: KruskalWallisFile {
            h: kw.h,
            df: kw.df,
            p: kw.p,
            mean_ranks: kw.mean_ranks.clone(),
            tie_sum: kw.tie_sum,
        },
        pairwise,
    }
}

/// `chosen.toml` of `s`: the model the prediction engine uses, and why.
fn chosen_file(s: &FitSummary) -> Chosen {
    let f = s.fit(s.choice.model);
    let c = &s.config.choice;
    Chosen {
        model: f.model,
        thickness_factor: f.thickness_factor,
        why: s.choice.why.clone(),
        parameters: Ordered::of(f.model, &f.params),
        rule: Rule {
            significance: c.significance,
            error_ratio_max: c.error_ratio_max,
            stretch_range: [s.stretch_min, 1.0],
        },
        dropped: s
            .choice
            .dropped
            .iter()
            .map(|(model, reason)| Dropped {
                model: *model,
                reason: reason.clone(),
            })
            .collect(),
    }
}

/// The header of fits.toml.
const FITS_HEADER: &str =
    "# Population-identified buttocks parameters (eq 4.11 summed over every frame of every accepted\n\
# trial); total seat force of both buttocks. Units: k N/m, mu* N, alpha dimensionless, c N s/m;\n\
# sse N², rmse_n N; thickness_factor: element L / measured L. `thesis` is Table 4.1; ci95: each\n\
# parameter's 95 % interval, bootstrap over participants. force_stretch.csv holds the springs alone\n\
# (N, negative in compression) over [stretch_min, 1], the linear one at mean_undeformed_thickness_m.\n";

/// The header of stats.toml.
const STATS_HEADER: &str =
    "# Errors per participant-model pair (SSE per frame, N², averaged over the participant's trials)\n\
# compared across models: Kruskal-Wallis (tie-corrected H, chi-squared p) and multiple comparison\n\
# of mean ranks (Tukey-Kramer at df = inf as MATLAB multcompare; Dunn z with Bonferroni and Holm).\n";

/// The header of chosen.toml.
const CHOSEN_HEADER: &str =
    "# The buttocks model the prediction engine uses (docs/data-contract.md rule). Units: k N/m, mu* N,\n\
# alpha -, c N s/m. The element's undeformed thickness is thickness_factor x the L measured at\n\
# contact loss.\n";

fn errors_csv(s: &FitSummary) -> String {
    let mut table = CsvTable::new(&["participant", "trial", "model", "sse_per_frame"]);
    for (tr, errs) in s.trials.iter().zip(&s.trial_errors) {
        for (m, e) in Model::ALL.iter().zip(errs) {
            table.push(vec![
                tr.participant.clone(),
                tr.trial.clone(),
                m.key().into(),
                num(*e, 4),
            ]);
        }
    }
    table.to_csv()
}

fn participant_errors_csv(s: &FitSummary) -> String {
    let mut table = CsvTable::new(&["participant", "model", "trials", "sse_per_frame"]);
    for (p, n, errs) in &s.participant_errors {
        for (m, e) in Model::ALL.iter().zip(errs) {
            table.push(vec![p.clone(), m.key().into(), n.to_string(), num(*e, 4)]);
        }
    }
    table.to_csv()
}

fn simulated_force_csv(s: &FitSummary) -> String {
    let mut header: Vec<String> = [
        "participant",
        "trial",
        "t_s",
        "t_rel_contact_loss_s",
        "stretch",
        "deformation_rate_m_per_s",
        "measured_force_n",
    ]
    .map(String::from)
    .to_vec();
    header.extend(Model::ALL.iter().map(|m| format!("{}_force_n", m.key())));
    let mut table = CsvTable::new(&header);
    for tr in &s.trials {
        let sims: Vec<Vec<f64>> = s
            .fits
            .iter()
            .map(|f| predict(f.model, &f.params, f.thickness_factor, &tr.frames))
            .collect();
        for (i, fr) in tr.frames.iter().enumerate() {
            let mut row = vec![
                tr.participant.clone(),
                tr.trial.clone(),
                num(tr.t_s[i], 3),
                num(tr.t_rel_contact_loss_s[i], 5),
                num(fr.stretch, 6),
                num(fr.rate_m_s, 6),
                num(fr.force_n, 3),
            ];
            row.extend(sims.iter().map(|sim| num(sim[i], 3)));
            table.push(row);
        }
    }
    table.to_csv()
}

/// Points of the force-stretch curves over the measured range.
const CURVE_POINTS: usize = 201;

fn force_stretch_csv(s: &FitSummary) -> String {
    let mut header = vec!["stretch".to_string()];
    header.extend(Model::ALL.iter().map(|m| format!("{}_spring_n", m.key())));
    let mut table = CsvTable::new(&header);
    let springs: Vec<_> = s.fits.iter().map(|f| f.model.spring(&f.params)).collect();
    for i in 0..CURVE_POINTS {
        let lambda = s.stretch_min + (1.0 - s.stretch_min) * i as f64 / (CURVE_POINTS - 1) as f64;
        let mut row = vec![num(lambda, 6)];
        row.extend(springs.iter().map(|sp| num(sp.force_n(lambda, s.mean_thickness_m), 3)));
        table.push(row);
    }
    table.to_csv()
}

fn write_outputs(out: &Path, s: &FitSummary, sources: &[PathBuf]) -> Result<()> {
    let prov = provenance("fit-buttocks", &s.config, sources)?;
    let files: [(&str, String); 9] = [
        ("fits.toml", toml_with_header(FITS_HEADER, &fits_file(s)?)?),
        ("stats.toml", toml_with_header(STATS_HEADER, &stats_file(s))?),
        ("chosen.toml", toml_with_header(CHOSEN_HEADER, &chosen_file(s))?),
        ("errors.csv", errors_csv(s)),
        ("participant_errors.csv", participant_errors_csv(s)),
        ("simulated_force.csv", simulated_force_csv(s)),
        ("force_stretch.csv", force_stretch_csv(s)),
        ("rejected.csv", rejected_csv(&s.rejected)),
        ("outliers.csv", outliers_csv(s)),
    ];
    for (name, text) in files {
        write_with_provenance(&out.join(name), text.as_bytes(), &prov)?;
    }
    Ok(())
}

/// A trial whose error under the chosen model exceeds this multiple of the median trial's is an
/// outlier (listed, not removed: the fit keeps it).
pub const OUTLIER_MULTIPLE: f64 = 5.0;

/// The outliers under the chosen model: (trial index, SSE per frame in N², multiple of the median).
pub fn outliers(s: &FitSummary) -> Vec<(usize, f64, f64)> {
    let Some(m) = Model::ALL.iter().position(|&m| m == s.choice.model) else {
        return Vec::new();
    };
    let mut errors: Vec<f64> = s.trial_errors.iter().map(|e| e[m]).collect();
    errors.sort_by(f64::total_cmp);
    let Some(median) = crate::stats::median_sorted(&errors) else {
        return Vec::new();
    };
    s.trial_errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e[m] > OUTLIER_MULTIPLE * median)
        .map(|(t, e)| (t, e[m], e[m] / median))
        .collect()
}

fn outliers_csv(s: &FitSummary) -> String {
    let mut table = CsvTable::new(&["participant", "trial", "model", "sse_per_frame_n2", "times_median"]);
    for (t, e, k) in outliers(s) {
        let trial = &s.trials[t];
        table.push(vec![
            trial.participant.clone(),
            trial.trial.clone(),
            s.choice.model.key().to_string(),
            num(e, 3),
            num(k, 2),
        ]);
    }
    table.to_csv()
}

fn rejected_csv(rejected: &[RejectedTrial]) -> String {
    let mut table = CsvTable::new(&["participant", "trial", "reason"]);
    for r in rejected {
        table.push(vec![r.participant.clone(), r.trial.clone(), r.reason.clone()]);
    }
    table.to_csv()
}

/// The printed summary: a Table 4.1-form table beside the thesis' values, the Kruskal-Wallis result,
/// the pairwise table and the choice.
pub fn report(s: &FitSummary) -> Result<String> {
    let thesis = table_4_1()?;
    let participants = s.participant_errors.len();
    let mut out = format!(
        "fit-buttocks: {} trials of {participants} participants, {} frames; {} trials rejected\n",
        s.trials.len(),
        s.fits.first().map_or(0, |f| f.frames),
        s.rejected.len()
    );
    for r in &s.rejected {
        out += &format!("  rejected {} {}: {}\n", r.participant, r.trial, r.reason);
    }
    for (t, e, k) in outliers(s) {
        let trial = &s.trials[t];
        out += &format!(
            "  outlier {} {}: error {e:.1} N² per frame, {k:.1} x the median trial's (kept in the fit)\n",
            trial.participant, trial.trial
        );
    }
    out += &format!(
        "{:<14}{:<10}{:>14}{:>24}{:>14}  {:<6}{:>10}  {}\n",
        "model", "parameter", "identified", "95 % interval", "Table 4.1", "unit", "RMSE (N)", "convergence"
    );
    for (f, iv) in s.fits.iter().zip(&s.intervals) {
        let best = &f.starts[f.best_start];
        let th = thesis.params(f.model);
        for (i, (name, v)) in f.model.named(&f.params).into_iter().enumerate() {
            let (label, rmse, conv) = if i == 0 {
                (
                    f.model.label().to_string(),
                    format!("{:.2}", f.rmse_n),
                    format!(
                        "{} ({}, {} it, {}/{} starts converged)",
                        if best.converged { "yes" } else { "no" },
                        best.termination,
                        best.iterations,
                        f.starts.iter().filter(|x| x.converged).count(),
                        f.starts.len()
                    ),
                )
            } else {
                (String::new(), String::new(), String::new())
            };
            let [lo, hi] = iv.params[i];
            out += &format!(
                "{label:<14}{name:<10}{v:>14.2}{:>24}{:>14.2}  {:<6}{rmse:>10}  {conv}\n",
                format!("[{lo:.2}, {hi:.2}]"),
                th[i],
                f.model.parameter_units()[i]
            );
        }
    }
    out += &format!(
        "thickness factor κ (element L / L measured at contact loss): {}\n",
        s.fits
            .iter()
            .map(|f| format!("{} {:.4}", f.model.label(), f.thickness_factor))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let kw = &s.kruskal_wallis;
    out += &format!(
        "Kruskal-Wallis over {participants} participants x {} models: H = {:.3}, df = {}, p = {:.3e}\n",
        Model::ALL.len(),
        kw.h,
        kw.df,
        kw.p
    );
    let means = s.mean_errors();
    for (m, (mr, e)) in Model::ALL.iter().zip(kw.mean_ranks.iter().zip(&means)) {
        out += &format!(
            "  {:<14} mean rank {mr:>6.2}   mean error {e:>10.1} N² per frame\n",
            m.label()
        );
    }
    out += &format!(
        "{:<30}{:>10}{:>22}{:>10}{:>12}{:>12}\n",
        "pair", "diff", "Tukey-Kramer interval", "p(TK)", "p(Bonf.)", "p(Holm)"
    );
    for (k, tk) in s.pairwise[0].iter().enumerate() {
        let pair = format!("{} - {}", Model::ALL[tk.a].label(), Model::ALL[tk.b].label());
        out += &format!(
            "{pair:<30}{:>10.2}{:>22}{:>10.4}{:>12.4}{:>12.4}\n",
            tk.mean_rank_diff,
            format!("[{:.2}, {:.2}]", tk.lower, tk.upper),
            tk.p,
            s.pairwise[1][k].p,
            s.pairwise[2][k].p
        );
    }
    out += &format!("chosen: {}\n", s.choice.model.label());
    for w in &s.choice.why {
        out += &format!("  {w}\n");
    }
    for (m, r) in &s.choice.dropped {
        out += &format!("  dropped {}: {r}\n", m.label());
    }
    Ok(out)
}
