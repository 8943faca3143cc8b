//! `reports/results.md`: the thesis' tables beside sts-lab's, in Markdown, from the analysis files
//! alone. `docs/results.md` is this file for the default experiment (`sts-lab all`).

use super::cases::Case;
use super::html::{buttocks_rows, events_rows, BUTTOCKS_HEADER};
use super::inputs::Analysis;
use crate::validation::StudyValidation;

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
/// RMSE (from its study's validation) beside the thesis' where it reports one.
fn prediction_row(c: &Case, validation: Option<&StudyValidation>) -> Vec<String> {
    let thesis_s = c
        .record
        .as_ref()
        .map_or("—".into(), |r| format!("{:.2}", r.case.thesis_duration_s));
    vec![
        c.key(),
        super::html::significant(c.summary.cost_torque),
        c.summary.duration_s.map_or("—".into(), |d| format!("{d:.2}")),
        thesis_s,
        c.rmse_deg(validation).map_or("—".into(), triple),
        c.thesis_rmse_deg().map_or("—".into(), triple),
    ]
}

/// `results.md` of the analysis `a` on `date`.
pub fn results_md(a: &Analysis, date: &str) -> String {
    let mut md = format!(
        "# Results beside the thesis\n\nsts-lab {} — generated from `{}` by `sts-lab report` on {date}.{}\n",
        env!("CARGO_PKG_VERSION"),
        a.dir.display(),
        if a.normative.synthetic {
            " The cohort is SYNTHETIC (written by `sts-lab synth`): what derives from it is not measured data."
        } else {
            ""
        }
    );
    md += "\n## Buttocks beside Table 4.1\n\n";
    match &a.fit.fits {
        Ok(fits) => md += &md_table(&BUTTOCKS_HEADER, &buttocks_rows(fits)),
        Err(_) => md += "No buttocks fits (run `sts-lab fit-buttocks`).\n",
    }
    if let Ok(chosen) = &a.chosen {
        md += &format!("\nChosen: **{}**.\n", chosen.model.key());
    }
    md += "\n## Event timing beside Table 4.2\n\ns from event0: mean ± SD [min, max].\n\n";
    let (header, rows) = events_rows(&a.normative);
    md += &md_table(&header, &rows);
    md += "\n## Predictions beside the thesis\n\n";
    if a.cases.is_empty() {
        md += "No predictions (run `sts-lab predict --validate`).\n";
    } else {
        let rows: Vec<Vec<String>> = a.cases.iter().map(|c| prediction_row(c, a.validations.of(c))).collect();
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
