//! `sts-lab ingest RAW`: a lab's exports to Kralj events, ischial tuberosities and buttocks
//! deformation (docs/data-contract.md), written to `analysis/ingest/`.

use super::event_cells;
use super::progress::Progress;
use super::provenance::{provenance, write_with_provenance};
use crate::data::{table_4_2, EventStats};
use crate::error::{Error, Location, Result};
use crate::events::{SeatOff, SeatOffChoice};
pub use crate::ingest::cohort::Outcome;
use crate::ingest::cohort::{self, Cohort};
use crate::ingest::folder::LabFolder;
pub use crate::ingest::folder::Skipped;
use crate::ingest::normative::NormativeFile;
use crate::ingest::trial;
pub use crate::ingest::{Accepted, Context, IngestPlate, TrialFiles, TrialInput};
use crate::io::tables::{num, parquet_bytes, CsvTable, ParquetColumn};
pub use crate::processing::IngestConfig;
use std::path::{Path, PathBuf};

/// Options of `sts-lab ingest`.
#[derive(Debug, Clone, clap::Args)]
pub struct IngestOptions {
    /// The lab's export folder (lab.toml, participants.csv, calibration/, <P>/<P>_<T>_*.csv).
    pub raw: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "analysis/ingest")]
    pub out: PathBuf,
    #[command(flatten)]
    pub config: IngestConfig,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct IngestSummary {
    pub outcomes: Vec<Outcome>,
    pub bytes: u64,
    /// The seat-off convention the cohort was processed with.
    pub seat_off: SeatOffChoice,
    /// Files in participant folders that are not trials, each with the reason.
    pub skipped: Vec<Skipped>,
}

/// The share of a cohort's trials above which a gate's rejections are reported as a warning: a
/// gate exists to catch a data error (a swapped marker, a unit slip, a dead channel), which is rare;
/// one that rejects many trials is more likely rejecting the movement of the people recorded.
pub const GATE_WARNING_SHARE: f64 = 0.10;

impl IngestSummary {
    pub fn accepted(&self) -> usize {
        self.outcomes.iter().filter(|o| o.result.is_ok()).count()
    }

    /// Per plausibility gate that rejected trials (in src/data/plausibility.toml order), how many.
    pub fn rejected_per_gate(&self) -> Result<Vec<(&'static crate::plausibility::Gate, usize)>> {
        let by: Vec<&str> = self
            .outcomes
            .iter()
            .filter_map(|o| o.result.as_ref().err())
            .filter_map(|e| crate::plausibility::rejected_by(&e.to_string()))
            .collect();
        Ok(crate::plausibility::gates()?
            .iter()
            .map(|g| (g, by.iter().filter(|q| **q == g.quantity).count()))
            .filter(|(_, n)| *n > 0)
            .collect())
    }
}

/// The console lines of the gates that rejected trials: per gate how many, and a warning naming
/// the lab.toml key when one rejected more than [`GATE_WARNING_SHARE`] of the cohort.
fn gate_lines(s: &IngestSummary) -> Result<String> {
    let total = s.outcomes.len();
    let mut out = String::new();
    for (g, n) in s.rejected_per_gate()? {
        out += &format!("  gate {}: {n} of {total} trials rejected\n", g.quantity);
        if n as f64 > GATE_WARNING_SHARE * total as f64 {
            out += &format!(
                "  warning: the {} gate rejected {n} of {total} trials, more than {:.0} %; a gate is meant to catch data errors, not people: if these trials are normal movement, {}\n",
                g.quantity,
                100.0 * GATE_WARNING_SHARE,
                g.remedy()
            );
        }
    }
    Ok(out)
}

/// Run `sts-lab ingest`.
pub fn run(opts: &IngestOptions) -> Result<IngestSummary> {
    opts.config
        .check()
        .map_err(|(option, expected)| Error::input(Location::file(Path::new(option)), expected))?;
    let folder = LabFolder::open(&opts.raw, &opts.config)?;
    let out = super::output_dir(&opts.out, &folder.files(&opts.raw), opts.force)?;
    let LabFolder {
        ctx,
        inputs,
        skipped,
        sources: folder_sources,
    } = folder;
    let rule = opts.config.seat_off_fx.unwrap_or(ctx.lab.events.seat_off_fx);
    let progress = Progress::new(inputs.len() as u64, "ingest", opts.quiet);
    let processed = cohort::process(
        &ctx,
        inputs,
        rule,
        |name| progress.start(name),
        |name| progress.tick(name),
    );
    progress.finish();
    let bytes = processed.accepted().map(|a| a.bytes).sum();
    let Cohort { outcomes, seat_off } = processed;
    let summary = IngestSummary {
        outcomes,
        bytes,
        seat_off,
        skipped,
    };
    if summary.accepted() == 0 {
        let first = summary.outcomes.iter().find_map(|o| o.result.as_ref().err());
        let gates: String = summary
            .rejected_per_gate()?
            .iter()
            .map(|(g, n)| {
                format!(
                    "gate {} rejected {n} (if they are normal movement, {}); ",
                    g.quantity,
                    g.remedy()
                )
            })
            .collect();
        return Err(Error::input(
            Location::file(&opts.raw),
            format!(
                "no trial accepted of {} ({gates}{}); the previous outputs are kept",
                summary.outcomes.len(),
                first.map_or("none found".into(), |r| format!("the first rejected: {r}"))
            ),
        ));
    }
    let mut sources: Vec<PathBuf> = folder_sources;
    sources.extend(
        summary
            .outcomes
            .iter()
            .flat_map(|o| o.input.files.paths().into_iter().map(Path::to_path_buf)),
    );
    write_outputs(out.path(), &summary, &sources, &opts.config)?;
    out.commit()?;
    Ok(summary)
}

/// Event times relative to event0 of the accepted trials: per event (mean, sd, max, min).
pub fn timing_stats(s: &IngestSummary) -> Option<EventStats> {
    cohort::timing_stats(s.outcomes.iter().filter_map(|o| o.result.as_ref().ok()))
}

fn write_text(path: &Path, text: &str, provenance: &str) -> Result<()> {
    write_with_provenance(path, text.as_bytes(), provenance)
}

fn write_parquet(path: &Path, columns: Vec<(&str, ParquetColumn)>, provenance: &str) -> Result<()> {
    write_with_provenance(path, &parquet_bytes(columns)?, provenance)
}

/// The accepted trials' rows of one kind, flattened with their participant and trial columns.
fn flatten<'a, R: 'a>(
    s: &'a IngestSummary,
    rows: impl Fn(&'a Accepted) -> &'a [R],
) -> (Vec<String>, Vec<String>, Vec<&'a R>) {
    let (mut p, mut t, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for o in &s.outcomes {
        if let Ok(a) = &o.result {
            for row in rows(a) {
                p.push(o.input.participant_id.clone());
                t.push(o.input.trial.clone());
                r.push(row);
            }
        }
    }
    (p, t, r)
}

/// A value column of a per-frame series: name, decimals in the CSV, accessor.
type Field<R> = (&'static str, usize, fn(&R) -> f64);

/// seat_contact.* after participant and trial, named as `seat_contact::COLUMNS` (the reader's list).
const CONTACT_FIELDS: [Field<trial::ContactRow>; 7] = [
    (SC[2], 3, |x| x.t_s),
    (SC[3], 5, |x| x.t_rel_contact_loss_s),
    (SC[4], 3, |x| x.seat_force_n),
    (SC[5], 6, |x| x.it_height_m),
    (SC[6], 6, |x| x.deformation_m),
    (SC[7], 6, |x| x.deformation_rate_m_per_s),
    (SC[8], 6, |x| x.stretch),
];
const SC: [&str; 9] = crate::io::seat_contact::COLUMNS;

/// kinematics.* after participant and trial.
const KINEMATICS_FIELDS: [Field<trial::KinematicsRow>; 5] = [
    ("t_s", 3, |x| x.t_s),
    ("pct_sts", 3, |x| x.pct_sts),
    ("ankle_deg", 4, |x| x.ankle_deg),
    ("knee_deg", 4, |x| x.knee_deg),
    ("hip_deg", 4, |x| x.hip_deg),
];

/// One series of the accepted trials as Parquet columns.
fn parquet_columns<'a, R: 'a>(
    s: &'a IngestSummary,
    rows: impl Fn(&'a Accepted) -> &'a [R],
    fields: &[Field<R>],
) -> Vec<(&'static str, ParquetColumn)> {
    let (p, t, r) = flatten(s, rows);
    let mut out = vec![("participant", ParquetColumn::Str(p)), ("trial", ParquetColumn::Str(t))];
    out.extend(
        fields
            .iter()
            .map(|&(name, _, f)| (name, ParquetColumn::F64(r.iter().map(|x| f(x)).collect()))),
    );
    out
}

/// The same series as CSV text.
fn series_csv<'a, R: 'a>(
    s: &'a IngestSummary,
    rows: impl Fn(&'a Accepted) -> &'a [R],
    fields: &[Field<R>],
) -> Result<String> {
    let mut header = vec!["participant", "trial"];
    header.extend(fields.iter().map(|f| f.0));
    let mut table = CsvTable::new(&header);
    let (p, t, r) = flatten(s, rows);
    for ((p, t), x) in p.into_iter().zip(t).zip(r) {
        let mut row = vec![p, t];
        row.extend(fields.iter().map(|&(_, d, f)| num(f(x), d)));
        table.push(row);
    }
    table.to_csv()
}

fn write_outputs(out: &Path, s: &IngestSummary, sources: &[PathBuf], config: &IngestConfig) -> Result<()> {
    let provenance = provenance("ingest", config, sources)?;
    let mut header: Vec<String> = [
        "participant",
        "sex",
        "trial",
        "accepted",
        "reject_reason",
        "reject_gate",
        "bodyweight_n",
    ]
    .map(String::from)
    .to_vec();
    header.extend((0..6).map(|k| format!("e{k}_s")));
    header.extend((0..6).map(|k| format!("e{k}_orig_s")));
    header.extend(["contact_loss_s", "undeformed_thickness_m", "max_deformation_m"].map(String::from));
    let mut trials = CsvTable::new(&header);
    for o in &s.outcomes {
        let (p, t) = (o.input.participant_id.clone(), o.input.trial.clone());
        let sex = o
            .input
            .participant
            .as_ref()
            .map(|x| x.sex.key().to_string())
            .unwrap_or_default();
        let mut row = vec![p.clone(), sex, t.clone()];
        match &o.result {
            Ok(a) => {
                row.extend([
                    String::from("true"),
                    String::new(),
                    String::new(),
                    num(a.events.bodyweight_n, 3),
                ]);
                row.extend(event_cells(Some(&a.events)));
                row.extend(event_cells(a.events_original.as_ref()));
                row.extend([
                    num(a.contact_loss_s, 5),
                    num(a.undeformed_thickness_m, 6),
                    num(a.max_deformation_m, 6),
                ]);
            }
            Err(reason) => {
                let reason = reason.to_string();
                let gate = crate::plausibility::rejected_by(&reason)
                    .unwrap_or_default()
                    .to_string();
                row.extend([String::from("false"), reason, gate, String::new()]);
                row.extend(vec![String::new(); 15]);
            }
        }
        trials.push(row);
    }
    write_text(&out.join("trials.csv"), &trials.to_csv()?, &provenance)?;
    let mut skipped = CsvTable::new(&["file", "reason"]);
    for k in &s.skipped {
        skipped.push(vec![k.file.display().to_string(), k.reason.clone()]);
    }
    write_text(&out.join("skipped.csv"), &skipped.to_csv()?, &provenance)?;
    fn contact(a: &Accepted) -> &[trial::ContactRow] {
        &a.contact
    }
    fn kinematics(a: &Accepted) -> &[trial::KinematicsRow] {
        &a.kinematics
    }
    write_text(
        &out.join("seat_contact.csv"),
        &series_csv(s, contact, &CONTACT_FIELDS)?,
        &provenance,
    )?;
    write_text(
        &out.join("kinematics.csv"),
        &series_csv(s, kinematics, &KINEMATICS_FIELDS)?,
        &provenance,
    )?;
    write_parquet(
        &out.join("seat_contact.parquet"),
        parquet_columns(s, contact, &CONTACT_FIELDS),
        &provenance,
    )?;
    write_parquet(
        &out.join("kinematics.parquet"),
        parquet_columns(s, kinematics, &KINEMATICS_FIELDS),
        &provenance,
    )?;
    let stats = timing_stats(s);
    write_text(
        &out.join("events_summary.csv"),
        &events_summary_csv(stats.as_ref())?,
        &provenance,
    )?;
    write_text(
        &out.join("normative.toml"),
        &NormativeFile::new(stats.as_ref(), s.accepted(), &s.seat_off).to_toml()?,
        &provenance,
    )
}

const PHASES: [(&str, usize, usize); 5] = [
    ("initiation", 0, 1),
    ("seat_unloading", 1, 2),
    ("ascending", 2, 4),
    ("stabilisation", 4, 5),
    ("duration", 0, 5),
];

fn events_summary_csv(stats: Option<&EventStats>) -> Result<String> {
    let mut t = CsvTable::new(&["quantity", "mean_s", "sd_s", "max_s", "min_s"]);
    if let Some(st) = stats {
        for (k, name) in crate::events::EVENT_NAMES.iter().enumerate() {
            t.push(vec![
                name.to_string(),
                num(st.mean[k], 4),
                num(st.sd[k], 4),
                num(st.max[k], 4),
                num(st.min[k], 4),
            ]);
        }
        for (name, a, b) in PHASES {
            t.push(vec![
                name.to_string(),
                num(st.mean[b] - st.mean[a], 4),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    t.to_csv()
}

/// The console line of the seat-off convention.
pub fn seat_off_line(c: &SeatOffChoice) -> String {
    let medians: Vec<String> = SeatOff::ALL
        .iter()
        .zip(c.median_abs_s)
        .filter_map(|(conv, m)| m.map(|m| format!("{:.3} s {}", m, conv.key())))
        .collect();
    let over = if medians.is_empty() {
        String::from("no trial accepted with both conventions")
    } else {
        format!(
            "median |event2 - contact loss| {} over {} trials",
            medians.join(", "),
            c.trials
        )
    };
    format!(
        "seat-off (event2, eq 2.3): {} (seat_off_fx = \"{}\"); {over}\n",
        c.chosen.key(),
        c.rule.key()
    )
}

/// The printed summary: trials accepted/rejected with reasons, and the Table 4.2-form timing beside
/// the thesis' two rows.
pub fn report(s: &IngestSummary) -> Result<String> {
    let mut out = format!(
        "ingest: {} trials, {} accepted, {} rejected\n",
        s.outcomes.len(),
        s.accepted(),
        s.outcomes.len() - s.accepted()
    );
    for o in &s.outcomes {
        if let Err(r) = &o.result {
            out += &format!("  rejected {} {}: {r}\n", o.input.participant_id, o.input.trial);
        }
    }
    out += &gate_lines(s)?;
    for skip in &s.skipped {
        out += &format!("  skipped {}: {}\n", skip.file.display(), skip.reason);
    }
    out += &seat_off_line(&s.seat_off);
    let t = table_4_2()?;
    let row = |name: &str, st: &EventStats| {
        format!(
            "{name:<14}{}\n",
            (1..6)
                .map(|k| format!("{:>7.2} ({:.2})", st.mean[k], st.sd[k]))
                .collect::<String>()
        )
    };
    out += &format!(
        "{:<14}{}\n",
        "event (s)",
        (1..6).map(|k| format!("{:>14}", format!("e{k}"))).collect::<String>()
    );
    if let Some(st) = timing_stats(s) {
        out += &row("this cohort", &st);
    }
    out += &row("thesis", &t.thesis_experiment);
    out += &row("Kralj 1990", &t.kralj_1990);
    Ok(out)
}
