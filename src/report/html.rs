//! `reports/index.html`: self-contained (no network), every figure with its caption, and the tables:
//! buttocks parameters beside Table 4.1, Kruskal-Wallis and pairwise comparisons, event timing beside
//! Table 4.2, the predicted cases and their validation, every assumed value with its reason, and
//! provenance (inputs with their SHA-256, version, date).

use super::cases::{Case, Validations};
use super::cohort::GateRejections;
use super::inputs::Analysis;
use super::Figure;
use crate::check::Check;
use crate::contact::files::{Fits, Stats};
use crate::contact::fit::Model;
use crate::data::EventStats;
use crate::ingest::normative::NormativeFile;
use crate::plot::layout::PRINT;
use crate::validation::file::JointsDeg;
use crate::validation::Normative;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What the index is built from.
pub struct Index<'a> {
    pub figures: &'a [Figure],
    pub skipped: &'a [String],
    pub analysis: &'a Analysis,
    /// The report's date (UTC, YYYY-MM-DD).
    pub date: String,
    /// The sensitivity study's tables, when there is one.
    pub sensitivity: Option<String>,
    /// The sweeps' tables (empty without sweeps).
    pub sweeps: String,
    /// Every input ([`Analysis::inputs`]) with its SHA-256.
    pub inputs: &'a [(PathBuf, String)],
    /// Each figure's screen PNG by stem, to embed as data URIs (one self-contained file, without
    /// links to the figure files or results.md); `None`: link the files.
    pub embed: Option<&'a BTreeMap<String, Vec<u8>>>,
}

/// `s` escaped for HTML text and for a quoted attribute value (`&`, `<`, `>`, `"` and `'`).
///
/// ```
/// assert_eq!(sts_lab::report::html::escape("a\"><b onclick='x'>&"), "a&quot;&gt;&lt;b onclick=&#39;x&#39;&gt;&amp;");
/// ```
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// An HTML table: header cells and rows of cells (text, escaped here).
pub fn table<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>]) -> String {
    let cells = |tag: &str, r: &mut dyn Iterator<Item = &str>| -> String {
        r.map(|c| format!("<{tag}>{}</{tag}>", escape(c))).collect()
    };
    let mut h = format!("<table>\n<tr>{}</tr>\n", cells("th", &mut header.iter().copied()));
    for r in rows {
        h += &format!("<tr>{}</tr>\n", cells("td", &mut r.iter().map(|c| c.as_ref())));
    }
    h + "</table>\n"
}

/// `x` to 4 significant digits (scientific below 1e-3 and from 1e6).
pub fn significant(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = if a == 0.0 {
            0
        } else {
            (3 - a.log10().floor() as i32).max(0) as usize
        };
        format!("{x:.digits$}")
    }
}

/// The columns of [`buttocks_rows`].
pub const BUTTOCKS_HEADER: [&str; 5] = [
    "model",
    "parameter",
    "identified",
    "95 % interval (bootstrap over participants)",
    "Table 4.1",
];

/// Table 4.1 beside the identified parameters of every model (fits.toml), with κ, the RMSE and
/// whether the fit converged ([`BUTTOCKS_HEADER`]).
pub fn buttocks_rows(fits: &Fits) -> Vec<Vec<String>> {
    let number = |x: Option<&f64>| x.map_or("—".into(), |x| significant(*x));
    let interval = |x: Option<&[f64; 2]>| {
        x.map_or("—".into(), |[lo, hi]| {
            format!("[{}, {}]", significant(*lo), significant(*hi))
        })
    };
    let mut rows = Vec::new();
    for m in Model::ALL {
        let f = fits.model(m);
        for (name, unit) in m.parameter_names().iter().zip(m.parameter_units()) {
            rows.push(vec![
                m.label().to_string(),
                format!("{name} ({unit})"),
                number(f.and_then(|f| f.parameters.get(name))),
                interval(f.and_then(|f| f.ci95.get(name))),
                number(f.and_then(|f| f.thesis.get(name))),
            ]);
        }
        let row = |label: &str, value: String, ci: String| vec![m.label().into(), label.into(), value, ci, "".into()];
        rows.push(row(
            "κ (-)",
            number(f.map(|f| &f.thickness_factor)),
            interval(f.and_then(|f| f.ci95.get("thickness_factor"))),
        ));
        rows.push(row("RMSE (N)", number(f.map(|f| &f.rmse_n)), "—".into()));
        rows.push(row(
            "converged",
            f.map_or("—".into(), |f| f.converged.to_string()),
            "—".into(),
        ));
    }
    rows
}

/// Table 4.1 beside the identified parameters, per model (fits.toml), and the chosen model.
fn buttocks_section(a: &Analysis) -> String {
    let fits = match &a.fit.fits {
        Ok(fits) => fits,
        Err(e) => {
            return format!(
                "<p>No buttocks fits: {} (<code>sts-lab fit-buttocks</code> writes them).</p>\n",
                escape(&e.to_string())
            )
        }
    };
    let synthetic = a.normative.synthetic;
    let mut h = format!(
        "<h3>Identified parameters beside Table 4.1{}</h3>\n",
        if synthetic { " (SYNTHETIC cohort)" } else { "" }
    );
    h += &format!(
        "<p>Fitted on {} of {} ({} frames); 95 % intervals from {} bootstrap resamples over participants.</p>\n",
        counted(fits.trials, "trial"),
        counted(fits.participants, "participant"),
        fits.frames,
        fits.bootstrap_resamples
    );
    h += &table(&BUTTOCKS_HEADER, &buttocks_rows(fits));
    if !fits.interval_notes.is_empty() {
        let items: String = fits
            .interval_notes
            .iter()
            .map(|n| format!("<li><strong>{}</strong></li>\n", escape(n)))
            .collect();
        h += &format!("<ul>\n{items}</ul>\n");
    }
    if let Ok(chosen) = &a.chosen {
        h += &format!(
            "<p>Chosen: <strong>{}</strong>.</p>\n<ul>\n",
            escape(chosen.model.key())
        );
        for w in &chosen.why {
            h += &format!("<li>{}</li>\n", escape(w));
        }
        h += "</ul>\n";
    }
    h
}

/// Kruskal-Wallis and the pairwise comparisons (stats.toml).
fn statistics_section(stats: Option<&Stats>) -> String {
    let Some(stats) = stats else {
        return String::new();
    };
    let kw = &stats.kruskal_wallis;
    let ranks: Vec<String> = kw.mean_ranks.iter().map(|r| significant(*r)).collect();
    let mut h = "<h3>Kruskal-Wallis (section 4.2.3)</h3>\n".to_string();
    h += &table(
        &["H", "df", "p", "mean ranks (linear, neo-Hookean, Mooney-Rivlin, Ogden)"],
        &[vec![
            significant(kw.h),
            significant(kw.df),
            significant(kw.p),
            ranks.join(", "),
        ]],
    );
    let rows: Vec<Vec<String>> = stats
        .pairwise
        .iter()
        .map(|p| {
            let mut row = vec![p.method.clone(), p.a.clone(), p.b.clone()];
            row.extend([p.mean_rank_diff, p.lower, p.upper, p.p].map(significant));
            row.push(p.significant.to_string());
            row
        })
        .collect();
    h += "<h3>Pairwise comparisons</h3>\n";
    h + &table(
        &[
            "method",
            "a",
            "b",
            "mean rank difference",
            "lower",
            "upper",
            "p",
            "significant",
        ],
        &rows,
    )
}

/// mean ± SD [min, max] of event `k` (s from event0).
fn event_cell(s: &EventStats, k: usize) -> String {
    format!("{:.2} ± {:.2} [{:.2}, {:.2}]", s.mean[k], s.sd[k], s.min[k], s.max[k])
}

/// The cohort's event timing beside Table 4.2's two rows: header and rows (event1..event5).
pub fn events_rows(n: &Normative) -> (Vec<&str>, Vec<Vec<String>>) {
    let mut header = vec!["event", "Kralj et al. 1990", "thesis experiment (Table 4.2)"];
    let cohort = match &n.cohort_events {
        Ok(c) => {
            header.push(n.cohort_name());
            Some(c)
        }
        Err(_) => None,
    };
    let rows: Vec<Vec<String>> = (1..6)
        .map(|k| {
            let mut r = vec![
                format!("event{k}"),
                event_cell(&n.kralj_1990, k),
                event_cell(&n.thesis_experiment, k),
            ];
            r.extend(cohort.map(|c| event_cell(c, k)));
            r
        })
        .collect();
    (header, rows)
}

/// The cohort's event timing beside Table 4.2's two rows.
fn events_section(n: &Normative) -> String {
    let (header, rows) = events_rows(n);
    let mut h = "<h3>Event timing beside Table 4.2 (s from event0: mean ± SD [min, max])</h3>\n".to_string();
    h += &table(&header, &rows);
    if let Err(e) = &n.cohort_events {
        h += &format!("<p>No cohort events: {}</p>\n", escape(&e.to_string()));
    }
    h
}

/// `n` and `what`, plural unless `n` is 1 ("1 trial", "3 trials").
fn counted(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

/// The trials each plausibility gate rejected, with the share of the cohort (trials.csv).
fn rejections_section(r: std::result::Result<&GateRejections, &crate::Error>) -> String {
    let mut h = "<h3>Trials rejected by the plausibility gates</h3>\n".to_string();
    match r {
        Err(e) => h + &format!("<p>Not available: {}</p>\n", escape(&e.to_string())),
        Ok(r) if r.per_gate.is_empty() => h + &format!("<p>No gate rejected any of the {} trials.</p>\n", r.trials),
        Ok(r) => {
            h += "<p>A gate catches a data error (a swapped marker, a unit slip, a dead channel); one that rejects many trials may be rejecting normal movement: a lab sets its own range in lab.toml <code>[plausibility]</code> (src/data/plausibility.toml gives each range with its source).</p>\n";
            let rows: Vec<Vec<String>> = r
                .per_gate
                .iter()
                .map(|(g, n)| {
                    let share = 100.0 * *n as f64 / r.trials.max(1) as f64;
                    vec![g.clone(), n.to_string(), format!("{share:.0} % of {}", r.trials)]
                })
                .collect();
            h + &table(&["gate", "trials rejected", "share"], &rows)
        }
    }
}

/// The seat-off convention ingest used (normative.toml `[seat_off]`): one paragraph, or nothing
/// without the file.
fn seat_off_section(normative: Option<&NormativeFile>) -> String {
    let Some(n) = normative else {
        return String::new();
    };
    let so = &n.seat_off;
    let medians: Vec<String> = [
        ("applied", so.median_abs_event2_minus_contact_loss_s_applied),
        ("reaction", so.median_abs_event2_minus_contact_loss_s_reaction),
    ]
    .iter()
    .filter_map(|(c, m)| m.map(|m| format!("{m:.3} s with <code>{c}</code>")))
    .collect();
    format!(
        "<p>Seat-off (event2, eq 2.3, the maximum of F_X): <code>{}</code> (lab.toml <code>[events] seat_off_fx = \"{}\"</code>); median |event2 − contact loss| {} over {} trials accepted with both conventions.</p>\n",
        escape(&so.chosen),
        escape(&so.rule),
        if medians.is_empty() { String::from("not measured") } else { medians.join(", ") },
        so.trials
    )
}

/// The registry of departures (src/data/departures.toml): the thesis' rule, sts-lab's default and
/// the alternatives of each.
fn departures_section() -> String {
    let Ok(r) = crate::departures::registry() else {
        return String::new();
    };
    let rows: Vec<Vec<String>> = r
        .iter()
        .map(|d| {
            let alternatives: Vec<String> = d
                .alternatives
                .iter()
                .map(|a| format!("{}: {}", a.name, a.does))
                .collect();
            vec![
                d.key.clone(),
                d.thesis.clone(),
                format!("{}{}", d.default, if d.departs() { "" } else { " (as the thesis)" }),
                alternatives.join("; "),
                d.reason.clone(),
                d.source.clone(),
            ]
        })
        .collect();
    table(&["key", "thesis", "default", "alternatives", "reason", "source"], &rows)
}

/// Per predicted case: costs, duration, and every plausibility check.
fn cases_section(cases: &[Case]) -> String {
    let mut rows = Vec::new();
    let mut checks = Vec::new();
    for c in cases {
        let s = &c.summary;
        rows.push(vec![
            c.key(),
            significant(s.cost),
            significant(s.cost_torque),
            significant(s.cost_error),
            significant(s.cost_muscles),
            s.duration_s.map_or("—".into(), significant),
            s.degree.to_string(),
        ]);
        checks.extend(s.check.iter().map(|k| check_row(&c.key(), k)));
    }
    let mut h = table(
        &[
            "case",
            "cost (N² m² s)",
            "cost_torque",
            "cost_error",
            "cost_muscles",
            "duration (s)",
            "degree",
        ],
        &rows,
    );
    h += "<h3>Plausibility checks</h3>\n";
    h + &table(&["case", "result", "check", "detail"], &checks)
}

/// Each study's validation.toml as tables: joint-angle RMSE, events within SD / range per source,
/// strength checks, and section 3.5's chair checks.
fn validation_section(validations: &Validations) -> String {
    let mut h = String::new();
    for (path, v) in validations.all() {
        let dir = path.parent().unwrap_or(Path::new(""));
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let (mut rmse, mut events, mut checks) = (Vec::new(), Vec::new(), Vec::new());
        for c in &v.case {
            let joint = |f: fn(&JointsDeg) -> f64| c.rmse_deg.as_ref().map_or("—".into(), |r| significant(f(r)));
            rmse.push(vec![
                c.key.clone(),
                joint(|r| r.ankle),
                joint(|r| r.knee),
                joint(|r| r.hip),
                c.rmse_not_computed.clone().unwrap_or_else(|| "—".into()),
            ]);
            for e in &c.events {
                events.push(vec![
                    c.key.clone(),
                    e.source.clone(),
                    format!("{}/5", e.within_sd_count),
                    format!("{}/5", e.within_range_count),
                ]);
            }
            if let Some(why) = &c.events_not_found {
                events.push(vec![c.key.clone(), "—".into(), "not found".into(), why.clone()]);
            }
            checks.extend(c.check.iter().map(|k| check_row(&c.key, k)));
        }
        checks.extend(v.chair_check.iter().map(|k| check_row(&name, k)));
        h += &format!(
            "<h3>{}</h3>\n<h4>Joint angles vs the cohort (RMSE, deg)</h4>\n",
            escape(&name)
        );
        h += &table(&["case", "ankle", "knee", "hip", "not computed"], &rmse);
        h += "<h4>Events (event1-event5) within 1 SD / within the range</h4>\n";
        h += &table(&["case", "source", "within SD", "within range"], &events);
        h += "<h4>Checks</h4>\n";
        h += &table(&["case", "result", "check", "detail"], &checks);
    }
    if h.is_empty() {
        h = "<p>No validation (run <code>sts-lab predict --validate</code>).</p>\n".into();
    }
    h
}

/// A check (summary.toml, validation.toml) as a row: key, PASS/FAIL, name, detail.
fn check_row(key: &str, k: &Check) -> Vec<String> {
    vec![
        key.to_string(),
        if k.pass { "PASS" } else { "FAIL" }.into(),
        k.name.clone(),
        k.detail.clone(),
    ]
}

/// The figures in groups, in order of first appearance: per predicted case (`study/case: ...`),
/// per study (`study: ...`), else per thesis chapter or appendix of the figure the caption names
/// (`thesis Figure 4.11`), else "Other figures".
fn figure_groups<'a>(ix: &Index<'a>) -> Vec<(String, Vec<&'a Figure>)> {
    let group = |caption: &str| -> String {
        if let Some(c) = ix
            .analysis
            .cases
            .iter()
            .find(|c| caption.starts_with(&format!("{}: ", c.key())))
        {
            return format!("Case {}", c.key());
        }
        if let Some(c) = ix
            .analysis
            .cases
            .iter()
            .find(|c| caption.starts_with(&format!("{}: ", c.study)))
        {
            return format!("Study {}", c.study);
        }
        let chapter = caption
            .split_once("Figure ")
            .and_then(|(_, rest)| rest.split(['.', ' ']).next())
            .filter(|c| !c.is_empty() && c.chars().all(|x| x.is_ascii_alphanumeric()));
        match chapter {
            Some(c) if c.chars().all(|x| x.is_ascii_digit()) => format!("Chapter {c}"),
            Some(c) => format!("Appendix {c}"),
            None => "Other figures".into(),
        }
    };
    let mut groups: Vec<(String, Vec<&Figure>)> = Vec::new();
    for f in ix.figures {
        let g = group(&f.caption);
        match groups.iter_mut().find(|(name, _)| *name == g) {
            Some((_, list)) => list.push(f),
            None => groups.push((g, vec![f])),
        }
    }
    groups
}

/// PNG bytes as a `data:` URI.
fn png_data_uri(bytes: &[u8]) -> String {
    use base64::Engine;
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// Links to a figure's print versions: per width its 300 dpi PNG and its SVG.
fn print_links(stem: &str) -> String {
    PRINT
        .iter()
        .map(|l| {
            let f = format!("{}/{stem}_{}", super::PRINT_DIR, l.suffix);
            format!(
                "{} mm <a href=\"{f}.png\">PNG</a> <a href=\"{f}.svg\">SVG</a>",
                l.width_mm.unwrap_or(0.0)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The figures in their `groups` ([`figure_groups`]), each under its own heading; their PNGs
/// embedded from `embed` (by stem) when given.
fn figures_section(embed: Option<&BTreeMap<String, Vec<u8>>>, groups: &[(String, Vec<&Figure>)]) -> String {
    let mut h = String::new();
    for (k, (group, figures)) in groups.iter().enumerate() {
        h += &format!("<h3 id=\"figures-{}\">{}</h3>\n", k + 1, escape(group));
        for f in figures {
            let caption = escape(&f.caption);
            h += &match embed {
                None => format!(
                    "<figure><img src=\"{0}.png\" alt=\"{1}\"><figcaption>{1} (<a href=\"{0}.svg\">SVG</a>, <a href=\"{0}.png\">PNG</a>; print: {2})</figcaption></figure>\n",
                    f.stem,
                    caption,
                    print_links(&f.stem)
                ),
                Some(pngs) => format!(
                    "<figure><img src=\"{}\" alt=\"{caption}\"><figcaption>{caption}</figcaption></figure>\n",
                    png_data_uri(pngs.get(&f.stem).map_or(&[][..], Vec::as_slice))
                ),
            };
        }
    }
    h
}

/// Every assumed value of the embedded tables and experiment: the file, its table, the line.
fn assumed_section() -> String {
    let mut files: Vec<(&str, &str)> = crate::data::TABLES.to_vec();
    let experiments = crate::experiment::EMBEDDED
        .iter()
        .chain(&crate::predict::study::STUDIES)
        .filter(|(name, _)| name.ends_with(".toml") && !name.contains("calibration"));
    // the experiment files are named as in the repository
    let named: Vec<(String, &str)> = experiments.map(|(n, t)| (format!("experiments/{n}"), *t)).collect();
    files.extend(named.iter().map(|(n, t)| (n.as_str(), *t)));
    let rows: Vec<Vec<String>> = crate::data::assumed_values(&files)
        .into_iter()
        .map(|a| vec![a.file, a.table, a.entry, a.reason])
        .collect();
    let h = "<p>Values marked assumed in the tables and the experiment sts-lab embeds, with their reasons:</p>\n"
        .to_string();
    h + &table(&["file", "table", "entry", "reason"], &rows)
}

/// The inputs read, each with its SHA-256.
fn provenance_section(inputs: &[(PathBuf, String)]) -> String {
    let rows: Vec<Vec<String>> = inputs
        .iter()
        .map(|(p, sha)| vec![p.display().to_string(), sha.clone()])
        .collect();
    table(&["input", "SHA-256"], &rows)
}

/// `index.html`.
pub fn index_html(ix: &Index) -> String {
    let a = ix.analysis;
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sts-lab report</title>\n<style>body{font-family:sans-serif;max-width:1000px;margin:auto} figure{margin:1em 0} img{max-width:100%} table{border-collapse:collapse;margin:.5em 0;font-size:90%} td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}</style></head><body>\n<h1>sts-lab report</h1>\n");
    h += &format!(
        "<p>sts-lab {} — regenerated from <code>{}</code> by <code>sts-lab report</code> on {}.</p>\n",
        env!("CARGO_PKG_VERSION"),
        escape(&a.dir.display().to_string()),
        ix.date
    );
    if a.normative.synthetic {
        h += "<p><strong>The cohort is SYNTHETIC</strong> (written by <code>sts-lab synth</code>): figures and tables derived from it are not measured data.</p>\n";
    }
    if ix.embed.is_none() {
        h += "<p>The thesis' tables beside these results, in Markdown: <a href=\"results.md\">results.md</a>.</p>\n";
    }
    let groups = figure_groups(ix);
    let mut sections: Vec<(&str, &str, String)> = vec![("figures", "Figures", figures_section(ix.embed, &groups))];
    if !ix.skipped.is_empty() {
        let items: String = ix.skipped.iter().map(|s| format!("<li>{}</li>\n", escape(s))).collect();
        sections.push(("skipped", "Skipped", format!("<ul>\n{items}</ul>\n")));
    }
    let b = buttocks_section(a) + &statistics_section(a.stats.as_ref().ok());
    sections.push(("buttocks", "Buttocks (Chapter 4)", b));
    let events = events_section(&a.normative)
        + &seat_off_section(a.normative_file.as_ref())
        + &rejections_section(a.rejections.as_ref());
    sections.push(("events", "Normative event timing", events));
    sections.push(("predictions", "Predictions", cases_section(&a.cases)));
    sections.push(("validation", "Validation", validation_section(&a.validations)));
    let mut d = departures_section();
    d += "<h3>What each departure changes</h3>\n";
    match &ix.sensitivity {
        Some(table) => {
            d += "<p>From <code>sts-lab departures</code> (analysis/departures/): the default pipeline, then once per departure with its switch at each other alternative. Per case the change of cost_torque (eq 3.15, as the run reads it) and of the duration event0-event5; the figures <em>Departures, ...</em> above show the five event intervals, the peak moments, the RMSEs and the fit; for a muscle-driven case the second table names its most loaded muscles (mean F/F<sub>max</sub> event0-event5) per run. <code>results.csv</code> holds every output, <code>changes.csv</code> every change.</p>\n";
            d += table;
        }
        None => d += "<p>Not run: <code>sts-lab departures</code> writes analysis/departures/.</p>\n",
    }
    sections.push(("departures", "Departures from the thesis", d));
    if !ix.sweeps.is_empty() {
        let sw = "<p>From <code>sts-lab sweep</code> (analysis/sweeps/): per sweep the lowest chair or strength risen from (chair-height and strength sweeps) and the results; the figures <em>Sweep ...</em> above chart each output against each axis and which cases rose.</p>\n".to_string() + &ix.sweeps;
        sections.push(("sweeps", "Sweeps", sw));
    }
    sections.push(("assumed", "Assumed values", assumed_section()));
    sections.push(("provenance", "Provenance", provenance_section(ix.inputs)));
    h += "<nav>\n<h2>Contents</h2>\n<ul>\n";
    for (id, title, _) in &sections {
        h += &format!("<li><a href=\"#{id}\">{title}</a>");
        if *id == "figures" {
            h += &format!(
                "\n<ul>\n{}</ul>\n",
                groups
                    .iter()
                    .enumerate()
                    .map(|(k, (g, _))| format!("<li><a href=\"#figures-{}\">{}</a></li>\n", k + 1, escape(g)))
                    .collect::<String>()
            );
        }
        h += "</li>\n";
    }
    h += "</ul>\n</nav>\n";
    for (id, title, body) in sections {
        h += &format!("<h2 id=\"{id}\">{title}</h2>\n{body}");
    }
    h += "</body></html>\n";
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gate's rejections as a row with the share worked by hand: 3 of 10 trials, 30 %.
    #[test]
    fn the_gates_rejections_are_tabled_with_their_share() {
        let r = GateRejections {
            trials: 10,
            per_gate: vec![("ankle_dorsiflexion_deg".into(), 3)],
        };
        let h = rejections_section(Ok(&r));
        assert!(
            h.contains("<tr><td>ankle_dorsiflexion_deg</td><td>3</td><td>30 % of 10</td></tr>"),
            "{h}"
        );
        let none = GateRejections { per_gate: vec![], ..r };
        assert!(rejections_section(Ok(&none)).contains("No gate rejected any of the 10 trials."));
    }

    /// Four significant digits, by hand.
    #[test]
    fn significant_digits() {
        assert_eq!(significant(213.02908), "213.0");
        assert_eq!(significant(0.0123456), "0.01235");
        assert_eq!(significant(15915.137), "15915");
        assert_eq!(significant(1.0107e-7), "1.011e-7");
        assert_eq!(significant(0.0), "0");
    }

    /// Cells are escaped; the header and each row become one table row.
    #[test]
    fn tables_escape_their_cells() {
        let t = table(&["a<b"], &[vec!["x & y"]]);
        assert_eq!(
            t,
            "<table>\n<tr><th>a&lt;b</th></tr>\n<tr><td>x &amp; y</td></tr>\n</table>\n"
        );
    }
}
