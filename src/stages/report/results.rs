//! `reports/results.md`: the thesis' tables beside sts-lab's, in Markdown, from the analysis files
//! alone. `docs/results.md` is this file for the default experiment (`sts-lab all`).

use super::cases::Case;
use super::html::{buttocks_rows, events_rows, BUTTOCKS_HEADER};
use crate::contact::files::{Chosen, Fits};
use crate::validation::Normative;
use crate::validation::StudyValidation;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The columns of the predictions table.
const PREDICTIONS_HEADER: [&str; 6] = [
    "case",
    "cost_torque (N² m² s)",
    "duration (s)",
    "thesis duration (s)",
    "joint-angle RMSE ankle/knee/hip (deg)",
    "thesis RMSE vs Nuzik et al. (deg)",
];

/// A Markdown table (`|` in cells escaped).
fn md_table<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>]) -> String {
    let line = |cells: Vec<&str>| {
        format!(
            "| {} |\n",
            cells
                .iter()
                .map(|c| c.replace('|', "\\|"))
                .collect::<Vec<_>>()
                .join(" | ")
        )
    };
    let mut t = line(header.to_vec());
    t += &line(vec!["---"; header.len()]);
    for r in rows {
        t += &line(r.iter().map(AsRef::as_ref).collect());
    }
    t
}

/// Three numbers as `a/b/c` to one decimal.
fn triple(v: [f64; 3]) -> String {
    format!("{:.1}/{:.1}/{:.1}", v[0], v[1], v[2])
}

/// A case's row: its cost_torque and duration beside the thesis' duration, and its joint-angle
/// RMSE (from its study's validation.toml) beside the thesis' where it reports one.
fn prediction_row(c: &Case, validation: Option<&StudyValidation>) -> Vec<String> {
    let record = crate::predict::record::CaseRecord::read(&c.dir.join(crate::predict::record::CASE_RECORD)).ok();
    let thesis_s = record
        .as_ref()
        .map_or("—".into(), |r| format!("{:.2}", r.case.thesis_duration_s));
    let thesis_rmse = record
        .as_ref()
        .and_then(|r| crate::validation::thesis_rmse(&c.study, (100.0 * r.case.chair_height_m).round() as u32).ok()?)
        .map_or("—".into(), triple);
    let rmse = validation
        .and_then(|v| v.case.iter().find(|k| k.key == c.key())?.rmse_deg)
        .map_or("—".into(), |r| triple([r.ankle, r.knee, r.hip]));
    vec![
        c.key(),
        super::html::significant(c.summary.cost_torque),
        c.summary.duration_s.map_or("—".into(), |d| format!("{d:.2}")),
        thesis_s,
        rmse,
        thesis_rmse,
    ]
}

/// `results.md` of the analysis in `analysis` (its cases `cases`, its normative data `n`) on `date`.
pub(super) fn results_md(analysis: &Path, cases: &[Case], n: &Normative, date: &str) -> String {
    let mut md = format!(
        "# Results beside the thesis\n\nsts-lab {} — generated from `{}` by `sts-lab report` on {date}.{}\n",
        env!("CARGO_PKG_VERSION"),
        analysis.display(),
        if n.synthetic {
            " The cohort is SYNTHETIC (written by `sts-lab synth`): what derives from it is not measured data."
        } else {
            ""
        }
    );
    md += "\n## Buttocks beside Table 4.1\n\n";
    match Fits::read(&analysis.join("buttocks/fits.toml")) {
        Ok(fits) => md += &md_table(&BUTTOCKS_HEADER, &buttocks_rows(&fits)),
        Err(_) => md += "No buttocks fits (run `sts-lab fit-buttocks`).\n",
    }
    if let Ok(chosen) = Chosen::read(&analysis.join("buttocks/chosen.toml")) {
        md += &format!("\nChosen: **{}**.\n", chosen.model.key());
    }
    md += "\n## Event timing beside Table 4.2\n\ns from event0: mean ± SD [min, max].\n\n";
    let (header, rows) = events_rows(n);
    md += &md_table(&header, &rows);
    md += "\n## Predictions beside the thesis\n\n";
    if cases.is_empty() {
        md += "No predictions (run `sts-lab predict --validate`).\n";
    } else {
        // each study's validation.toml, read once
        let mut validations: BTreeMap<PathBuf, Option<StudyValidation>> = BTreeMap::new();
        let rows: Vec<Vec<String>> = cases
            .iter()
            .map(|c| {
                let path = c.dir.parent().map(|d| d.join("validation.toml")).unwrap_or_default();
                let v = validations
                    .entry(path)
                    .or_insert_with_key(|p| StudyValidation::read(p).ok());
                prediction_row(c, v.as_ref())
            })
            .collect();
        md += &md_table(&PREDICTIONS_HEADER, &rows);
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: header, the separator, a row with a `|` escaped.
    #[test]
    fn markdown_tables_escape_bars() {
        let t = md_table(&["a", "b"], &[vec!["1", "x|y"]]);
        assert_eq!(t, "| a | b |\n| --- | --- |\n| 1 | x\\|y |\n");
    }
}
