//! The sensitivity study of the departures (`analysis/departures/`, written by `sts-lab
//! departures`): per prediction case, tornado figures of the change of cost_torque, duration, peak
//! active moments and joint-angle RMSE with each departure flipped, one of the fitted parameters,
//! and the section's table.

use super::html::table as html_table;
use crate::error::Result;
use crate::io::tables::CsvInput;
use crate::plot::tornado::Tornado;
use std::path::{Path, PathBuf};

/// One row of `changes.csv`.
#[derive(Debug, Clone, PartialEq)]
struct Change {
    run: String,
    output: String,
    change: f64,
    relative: Option<f64>,
}

/// The study's tables as the report uses them.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Study {
    changes: Vec<Change>,
    /// Runs other than the default (`key = alternative`), in file order.
    runs: Vec<String>,
    /// Per run (results.csv order, the default first): what it reran.
    reran: Vec<(String, String)>,
    /// Cases as `study.case` column prefixes, in file order.
    cases: Vec<String>,
    /// Per (run, case prefix): whether it rose.
    rose: Vec<(String, String, bool)>,
}

fn label(departure: &str, alternative: &str) -> String {
    if departure == "default" {
        departure.to_string()
    } else {
        format!("{departure} = {alternative}")
    }
}

/// Read `dir`'s changes.csv and results.csv (both recorded in `inputs`).
pub(super) fn read(dir: &Path, inputs: &mut Vec<PathBuf>) -> Result<Study> {
    let path = dir.join("changes.csv");
    let t = CsvInput::read(
        &path,
        &["departure", "alternative", "output", "change", "relative_change"],
    )?;
    let mut changes = Vec::with_capacity(t.len());
    let (mut runs, mut cases) = (Vec::<String>::new(), Vec::<String>::new());
    for r in 0..t.len() {
        let run = label(t.text(r, 0), t.text(r, 1));
        let output = t.text(r, 2).to_string();
        if !runs.contains(&run) {
            runs.push(run.clone());
        }
        if let Some((prefix, _)) = output.rsplit_once('.').filter(|_| !output.starts_with("fit.")) {
            if !cases.iter().any(|c| c == prefix) {
                cases.push(prefix.to_string());
            }
        }
        let relative = t.text(r, 4).parse::<f64>().ok();
        changes.push(Change {
            run,
            output,
            change: t.number(r, 3)?,
            relative,
        });
    }
    inputs.push(path);
    let path = dir.join("results.csv");
    let rose_columns: Vec<String> = cases.iter().map(|c| format!("{c}.rose")).collect();
    let mut names = vec!["departure", "alternative", "reran"];
    names.extend(rose_columns.iter().map(String::as_str));
    let t = CsvInput::read(&path, &names)?;
    let mut reran = Vec::new();
    let mut rose = Vec::new();
    for r in 0..t.len() {
        let run = label(t.text(r, 0), t.text(r, 1));
        reran.push((run.clone(), t.text(r, 2).to_string()));
        for (k, c) in cases.iter().enumerate() {
            rose.push((run.clone(), c.clone(), t.text(r, 3 + k) == "true"));
        }
    }
    inputs.push(path);
    Ok(Study {
        changes,
        runs,
        reran,
        cases,
        rose,
    })
}

impl Study {
    fn rose(&self, run: &str, case: &str) -> bool {
        self.rose.iter().any(|(r, c, ok)| r == run && c == case && *ok)
    }

    /// A run's change of `output`: relative (%) or absolute.
    fn change(&self, run: &str, output: &str, relative: bool) -> Option<f64> {
        let c = self.changes.iter().find(|c| c.run == run && c.output == output)?;
        if relative {
            c.relative.map(|r| 100.0 * r)
        } else {
            Some(c.change)
        }
    }

    /// The categories of a case's figure: every run, marked where the case did not rise.
    fn categories(&self, case: Option<&str>) -> Vec<String> {
        self.runs
            .iter()
            .map(|r| match case {
                Some(c) if !self.rose(r, c) => format!("{r} (did not rise)"),
                _ => r.clone(),
            })
            .collect()
    }

    fn tornado(
        &self,
        title: String,
        x_label: &str,
        case: Option<&str>,
        outputs: &[(&str, String)],
        relative: bool,
    ) -> Tornado {
        Tornado {
            title,
            x_label: x_label.into(),
            categories: self.categories(case),
            groups: outputs
                .iter()
                .map(|(name, output)| {
                    let values = self.runs.iter().map(|r| self.change(r, output, relative)).collect();
                    (name.to_string(), values)
                })
                .collect(),
        }
    }

    /// The figures: (stem, tornado), the fit's first, then four per case.
    pub(super) fn figures(&self) -> Vec<(String, Tornado)> {
        let mut params: Vec<&str> = Vec::new();
        for c in &self.changes {
            if let Some(p) = c.output.strip_prefix("fit.") {
                if !params.contains(&p) && p != "thickness_factor" {
                    params.push(p);
                }
            }
        }
        let fit: Vec<(&str, String)> = params.iter().map(|p| (*p, format!("fit.{p}"))).collect();
        let mut out = vec![(
            "departures_fit".to_string(),
            self.tornado(
                "Departures: change of the fitted buttocks parameters with each departure flipped (the chosen model's; eq 4.2 fit, fit-buttocks' choice)".into(),
                "change from the default run (%)",
                None,
                &fit,
                true,
            ),
        )];
        let joints = ["ankle", "knee", "hip"];
        for case in &self.cases {
            let stem = case.replace('.', "_");
            let name = case.replace('.', "/");
            let one = |kind: &'static str| vec![(kind, format!("{case}.{kind}"))];
            let per_joint = |kind: &str| -> Vec<(&'static str, String)> {
                joints
                    .iter()
                    .map(|j| {
                        (
                            *j,
                            format!("{case}.{kind}_{j}_{}", if kind == "peak" { "nm" } else { "deg" }),
                        )
                    })
                    .collect()
            };
            out.push((
                format!("departures_cost_{stem}"),
                self.tornado(
                    format!("Departures, {name}: change of cost_torque (eq 3.15) with each departure flipped"),
                    "change from the default run (%)",
                    Some(case),
                    &one("cost_torque_n2m2s"),
                    true,
                ),
            ));
            out.push((
                format!("departures_duration_{stem}"),
                self.tornado(
                    format!("Departures, {name}: change of the duration event0-event5 with each departure flipped"),
                    "change from the default run (s)",
                    Some(case),
                    &one("duration_s"),
                    false,
                ),
            ));
            out.push((
                format!("departures_peaks_{stem}"),
                self.tornado(
                    format!(
                        "Departures, {name}: change of the peak active moments per joint with each departure flipped"
                    ),
                    "change from the default run (%)",
                    Some(case),
                    &per_joint("peak"),
                    true,
                ),
            ));
            out.push((
                format!("departures_rmse_{stem}"),
                self.tornado(format!("Departures, {name}: change of the joint-angle RMSE against the cohort with each departure flipped"), "change from the default run (deg)", Some(case), &per_joint("rmse"), false),
            ));
        }
        out
    }

    /// The section's table: per run what it reran, and per case the change of cost_torque (%) and
    /// duration (s), or that it did not rise.
    pub(super) fn table(&self) -> String {
        let mut header = vec!["run".to_string(), "reran".to_string()];
        header.extend(self.cases.iter().map(|c| c.replace('.', "/")));
        let rows: Vec<Vec<String>> = self
            .reran
            .iter()
            .map(|(run, reran)| {
                let mut row = vec![run.clone(), reran.clone()];
                for c in &self.cases {
                    let cost = self.change(run, &format!("{c}.cost_torque_n2m2s"), true);
                    let duration = self.change(run, &format!("{c}.duration_s"), false);
                    let mut cell = match (run.as_str(), cost, duration) {
                        ("default", _, _) => String::from("—"),
                        (_, Some(x), Some(d)) => format!("{x:+.1} %, {d:+.2} s"),
                        (_, Some(x), None) => format!("{x:+.1} %, no events"),
                        _ => String::from("not predicted"),
                    };
                    if !self.rose(run, c) {
                        cell += " (did not rise)";
                    }
                    row.push(cell);
                }
                row
            })
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        html_table(&header, &rows)
    }
}
