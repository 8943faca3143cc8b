//! `sts-lab fit-buttocks`: the four candidate Kelvin-Voigt buttocks models fitted across the
//! population (section 4.2.2), their errors compared (Kruskal-Wallis, multiple comparisons; section
//! 4.2.3), and the choice of the model the prediction engine uses (docs/data-contract.md), written to
//! `analysis/buttocks/`.

use super::progress::Progress;
use super::provenance::{provenance, write_with_provenance};
use crate::contact::fit::{predict, Model};
use crate::contact::population::{fit_population, outliers, PopulationFit};
use crate::data::table_4_1;
use crate::error::Result;
use crate::io::seat_contact::{read_seat_contact, RejectedTrial};
use crate::io::tables::{num, CsvTable};
use crate::io::toml_with_header;
use std::path::{Path, PathBuf};

/// Options of `sts-lab fit-buttocks`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitOptions {
    /// The ingest outputs to read (seat_contact.csv).
    #[arg(long, default_value = "analysis/ingest")]
    pub ingest: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "analysis/buttocks")]
    pub out: PathBuf,
    /// Experiment whose [fit_buttocks] settings to use; default: the embedded experiments/default.toml.
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Run `sts-lab fit-buttocks`: the outputs replace `opts.out` whole when the fit succeeds (a failed
/// or killed run keeps the previous ones; a second run on the same folder is refused while one runs).
pub fn run(opts: &FitOptions) -> Result<PopulationFit> {
    let loaded = crate::experiment::load(opts.experiment.as_deref(), None)?;
    let contact_path = crate::io::made_by(&opts.ingest.join("seat_contact.csv"), "sts-lab ingest RAW")?;
    let inputs = [Some(opts.ingest.as_path()), opts.experiment.as_deref()];
    let out = super::output_dir(&opts.out, &inputs, opts.force)?;
    let contact = read_seat_contact(&contact_path)?;
    let progress = Progress::new(Model::ALL.len() as u64, "fit", opts.quiet);
    let summary = fit_population(
        contact,
        &contact_path,
        loaded.experiment.fit_buttocks.clone(),
        |m| progress.start(m.label()),
        |m| progress.tick(m.label()),
    )?;
    progress.finish();
    let mut sources = vec![contact_path];
    sources.extend(opts.experiment.clone());
    write_outputs(out.path(), &summary, &sources)?;
    out.commit()?;
    Ok(summary)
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

fn errors_csv(s: &PopulationFit) -> Result<String> {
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

fn participant_errors_csv(s: &PopulationFit) -> Result<String> {
    let mut table = CsvTable::new(&["participant", "model", "trials", "sse_per_frame"]);
    for (p, n, errs) in &s.participant_errors {
        for (m, e) in Model::ALL.iter().zip(errs) {
            table.push(vec![p.clone(), m.key().into(), n.to_string(), num(*e, 4)]);
        }
    }
    table.to_csv()
}

fn simulated_force_csv(s: &PopulationFit) -> Result<String> {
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

fn force_stretch_csv(s: &PopulationFit) -> Result<String> {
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

fn write_outputs(out: &Path, s: &PopulationFit, sources: &[PathBuf]) -> Result<()> {
    let prov = provenance("fit-buttocks", &s.config, sources)?;
    let files: [(&str, String); 9] = [
        ("fits.toml", toml_with_header(FITS_HEADER, &s.fits_file()?)?),
        ("stats.toml", toml_with_header(STATS_HEADER, &s.stats_file())?),
        ("chosen.toml", toml_with_header(CHOSEN_HEADER, &s.chosen_file())?),
        ("errors.csv", errors_csv(s)?),
        ("participant_errors.csv", participant_errors_csv(s)?),
        ("simulated_force.csv", simulated_force_csv(s)?),
        ("force_stretch.csv", force_stretch_csv(s)?),
        ("rejected.csv", rejected_csv(&s.rejected)?),
        ("outliers.csv", outliers_csv(s)?),
    ];
    for (name, text) in files {
        write_with_provenance(&out.join(name), text.as_bytes(), &prov)?;
    }
    Ok(())
}

fn outliers_csv(s: &PopulationFit) -> Result<String> {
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

fn rejected_csv(rejected: &[RejectedTrial]) -> Result<String> {
    let mut table = CsvTable::new(&["participant", "trial", "reason"]);
    for r in rejected {
        table.push(vec![r.participant.clone(), r.trial.clone(), r.reason.clone()]);
    }
    table.to_csv()
}

/// The printed summary: a Table 4.1-form table beside the thesis' values, the Kruskal-Wallis result,
/// the pairwise table and the choice.
pub fn report(s: &PopulationFit) -> Result<String> {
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
    for note in s.interval_notes() {
        out += &format!("  warning: {note}\n");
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
        let th = f.model.in_table(&thesis);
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
