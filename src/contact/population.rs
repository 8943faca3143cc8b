//! The buttocks models fitted across a population (section 4.2.2), their errors compared per
//! participant (Kruskal-Wallis and multiple comparisons, section 4.2.3), and the model chosen for the
//! prediction engine: what `sts-lab fit-buttocks` computes, without reading or writing files.

use super::bootstrap::{bootstrap, distinct_resamples, Intervals, MIN_PARTICIPANTS};
use super::choice::{choose, monotone_over, Candidate, Choice};
use super::files::{
    Chosen, Dropped, Fits, KruskalWallisFile, ModelFitFile, Ordered, PairwiseFile, Rule, StartFile, Stats,
};
use super::fit::{fit_model, sse_n2, Frame, Model, ModelFit};
use crate::data::table_4_1;
use crate::error::{Error, Location, Result};
use crate::io::seat_contact::{ContactTrial, RejectedTrial, SeatContact};
use crate::stats::{dunn, kruskal_wallis, tukey_kramer, Adjustment, KruskalWallis, Pairwise};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The three multiple-comparison methods, in output order.
pub const METHODS: [&str; 3] = ["tukey_kramer", "dunn_bonferroni", "dunn_holm"];

/// `[fit_buttocks]`: the population fit (section 4.2.2) and the choice rule (section 4.2.3).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
pub struct FitButtocksConfig {
    #[serde(flatten)]
    pub fit: super::fit::FitSettings,
    #[serde(flatten)]
    pub choice: super::choice::ChoiceSettings,
    #[serde(flatten)]
    pub bootstrap: BootstrapSettings,
}

/// The most bootstrap resamples `[fit_buttocks]` may ask for.
pub const MAX_RESAMPLES: usize = 100_000;

/// The bootstrap of the fitted parameters' 95 % intervals (`[fit_buttocks]`).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
pub struct BootstrapSettings {
    /// Resamples over participants (0: no intervals).
    #[serde(default = "default_resamples")]
    pub bootstrap_resamples: usize,
    /// Seed of resample 0 (resample r uses seed + r).
    #[serde(default = "default_bootstrap_seed")]
    pub bootstrap_seed: u64,
}

fn default_resamples() -> usize {
    200
}

fn default_bootstrap_seed() -> u64 {
    20190417
}

/// What a run found.
#[derive(Debug, Clone)]
pub struct PopulationFit {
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

impl PopulationFit {
    /// The fit of `model`.
    pub fn fit(&self, model: Model) -> &ModelFit {
        &self.fits[Model::ALL.iter().position(|m| *m == model).unwrap_or(0)]
    }

    /// Mean over participants of the participant errors, per model (N² per frame).
    pub fn mean_errors(&self) -> Vec<f64> {
        mean_errors(&self.participant_errors)
    }

    /// What a reader of the 95 % intervals must know: that they rest on too few participants
    /// (fewer than [`MIN_PARTICIPANTS`]), and every point estimate that lies outside its interval,
    /// with why that can happen. Empty when neither holds or there are no intervals.
    pub fn interval_notes(&self) -> Vec<String> {
        let n = self.participant_errors.len();
        if self.config.bootstrap.bootstrap_resamples == 0 {
            return vec!["no 95 % intervals: bootstrap_resamples = 0".into()];
        }
        let mut notes = Vec::new();
        if n < MIN_PARTICIPANTS {
            let k = distinct_resamples(n);
            notes.push(format!(
                "unreliable intervals: the bootstrap resamples {n} participant{}, fewer than {MIN_PARTICIPANTS}; only {k} distinct resample{} exist{}, so each 2.5 % tail rests on a few refits",
                plural(n as u128),
                plural(k),
                if k == 1 { "s" } else { "" }
            ));
        }
        for (f, iv) in self.fits.iter().zip(&self.intervals) {
            notes.extend(outside_notes(f.model, &f.params, f.thickness_factor, iv));
        }
        notes
    }
}

/// "s" unless `n` is 1.
fn plural(n: u128) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// Relative distance within which an estimate counts as at an end of its interval (6 significant
/// digits: well above a refit's convergence error, below any difference the fit can resolve).
const AT_END: f64 = 1e-6;

/// A note per estimate of `model` (its `params` and κ `kappa`) that lies outside its interval in
/// `iv` or at one of its ends, with why that can happen; a parameter held fixed (an interval of
/// one value equal to it) needs none.
fn outside_notes(model: Model, params: &[f64], kappa: f64, iv: &Intervals) -> Vec<String> {
    let names = model.parameter_names();
    let values = params.iter().zip(&iv.params).zip(names.iter().copied());
    let kappa = std::iter::once(((&kappa, &iv.thickness_factor), "thickness_factor"));
    let near = |a: f64, b: f64| (a - b).abs() <= AT_END * a.abs().max(b.abs());
    values
        .chain(kappa)
        .filter_map(|((&v, &[lo, hi]), name)| {
            let head = format!("{} {name} = {v:.6} ", model.key());
            let interval = format!("[{lo:.6}, {hi:.6}]");
            if near(lo, hi) && near(v, lo) {
                None
            } else if near(v, lo) || near(v, hi) {
                Some(format!("{head}lies at an end of its interval {interval}: no resample's refit moved it past that side, so the interval is one-sided"))
            } else if !(lo < v && v < hi) {
                Some(format!("{head}lies outside its interval {interval}: the resamples' refits lie away from the whole cohort's optimum, because their distribution is skewed (a percentile interval need not hold the estimate) or because a refit, started at that optimum, stops at the solver's tolerance elsewhere"))
            } else {
                None
            }
        })
        .collect()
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

/// Fit the four models to `contact` (read from `contact_path`, which errors name) with `config`,
/// compare them and choose one (sections 4.2.2-4.2.3). `started` and `finished` are told of each
/// model's fit (the slow part) as it begins and ends.
///
/// Errors: no accepted trial, no model converged, or errors that cannot be compared.
pub fn fit_population(
    contact: SeatContact,
    contact_path: &Path,
    config: FitButtocksConfig,
    mut started: impl FnMut(Model),
    mut finished: impl FnMut(Model),
) -> Result<PopulationFit> {
    if contact.trials.is_empty() {
        return Err(Error::input(
            Location::file(contact_path),
            "expected at least one accepted trial with seat contact (run `sts-lab ingest` first)",
        ));
    }
    let frames: Vec<Frame> = contact.trials.iter().flat_map(|t| t.frames.iter().copied()).collect();
    let fits: Vec<ModelFit> = Model::ALL
        .iter()
        .map(|&m| {
            started(m);
            let f = fit_model(m, &frames, &config.fit);
            finished(m);
            f
        })
        .collect();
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
    Ok(PopulationFit {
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

impl PopulationFit {
    /// `fits.toml`: every model's fit beside Table 4.1.
    pub fn fits_file(&self) -> Result<Fits> {
        let thesis = table_4_1()?;
        let models = self
            .fits
            .iter()
            .zip(&self.intervals)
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
                    thesis: Ordered::of(f.model, &f.model.in_table(&thesis)),
                    starts,
                };
                (f.model.key().to_string(), entry)
            })
            .collect();
        Ok(Fits {
            trials: self.trials.len(),
            participants: self.participant_errors.len(),
            interval_notes: self.interval_notes(),
            frames: self.fits.first().map_or(0, |f| f.frames),
            damping_min_ns_per_m: self.config.fit.damping_min_ns_per_m,
            stretch_min: self.stretch_min,
            mean_undeformed_thickness_m: self.mean_thickness_m,
            bootstrap_resamples: self.config.bootstrap.bootstrap_resamples,
            bootstrap_seed: self.config.bootstrap.bootstrap_seed,
            models: Ordered(models),
        })
    }

    /// `stats.toml`: Kruskal-Wallis and every pairwise comparison.
    pub fn stats_file(&self) -> Stats {
        let kw = &self.kruskal_wallis;
        let key = |i: usize| Model::ALL[i].key().to_string();
        let pairwise = METHODS
            .iter()
            .zip(&self.pairwise)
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
            participants: self.participant_errors.len(),
            significance: self.config.choice.significance,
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

    /// `chosen.toml`: the model the prediction engine uses, and why.
    pub fn chosen_file(&self) -> Chosen {
        let f = self.fit(self.choice.model);
        let c = &self.config.choice;
        Chosen {
            model: f.model,
            thickness_factor: f.thickness_factor,
            why: self.choice.why.clone(),
            parameters: Ordered::of(f.model, &f.params),
            rule: Rule {
                significance: c.significance,
                error_ratio_max: c.error_ratio_max,
                stretch_range: [self.stretch_min, 1.0],
            },
            dropped: self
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
}

/// A trial whose error under the chosen model exceeds this multiple of the median trial's is an
/// outlier (listed, not removed: the fit keeps it).
pub const OUTLIER_MULTIPLE: f64 = 5.0;

/// The outliers under the chosen model: (trial index, SSE per frame in N², multiple of the median).
pub fn outliers(s: &PopulationFit) -> Vec<(usize, f64, f64)> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// An estimate beyond its interval (μ2 = 40 N against [10, 35] N) or at one of its ends is
    /// named with its value and interval; one inside, or a parameter held fixed, is not.
    #[test]
    fn an_estimate_outside_its_interval_is_named() {
        let iv = Intervals {
            resamples: 200,
            params: vec![[200.0, 213.0], [10.0, 35.0], [371.0, 400.0]],
            thickness_factor: [1.0, 1.0],
        };
        let notes = outside_notes(Model::MooneyRivlin, &[210.0, 40.0, 380.0], 1.0, &iv);
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].starts_with("mooney_rivlin mu2 = 40.000000 lies outside its interval [10.000000, 35.000000]"),
            "{}",
            notes[0]
        );
        // inside, or held fixed (κ = 1 in [1, 1]): nothing to say
        assert!(outside_notes(Model::MooneyRivlin, &[210.0, 20.0, 380.0], 1.0, &iv).is_empty());
        // at an end to rounding: one-sided
        let edge = outside_notes(Model::MooneyRivlin, &[213.0 * (1.0 + 1e-9), 20.0, 380.0], 1.0, &iv);
        assert!(
            edge.len() == 1 && edge[0].contains("mu1") && edge[0].contains("at an end"),
            "{edge:?}"
        );
    }
}
