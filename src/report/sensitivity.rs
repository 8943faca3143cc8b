//! The sensitivity study of the departures (`analysis/departures/`, written by `sts-lab
//! departures`): per prediction case, tornado figures of the change of cost_torque, duration, the
//! five event intervals, peak active moments and joint-angle RMSE with each departure flipped, one
//! of the fitted parameters, and the section's tables.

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
pub struct Study {
    changes: Vec<Change>,
    /// Runs other than the default (`key = alternative`), in file order.
    runs: Vec<String>,
    /// Per run (results.csv order, the default first): what it reran.
    reran: Vec<(String, String)>,
    /// Cases as `study.case` column prefixes, in file order.
    cases: Vec<String>,
    /// Per (run, case prefix): whether it rose.
    rose: Vec<(String, String, bool)>,
    /// Per (run, case prefix): the most loaded muscles (empty for a torque-driven case).
    top_muscles: Vec<(String, String, String)>,
}

/// The five event intervals (Kralj's phases), as the figures name them.
const INTERVALS: [&str; 5] = [
    "event0-event1",
    "event1-event2",
    "event2-event3",
    "event3-event4",
    "event4-event5",
];

fn label(departure: &str, alternative: &str) -> String {
    if departure == "default" {
        departure.to_string()
    } else {
        format!("{departure} = {alternative}")
    }
}

/// Read `dir`'s changes.csv and results.csv (both recorded in `inputs`).
pub fn read(dir: &Path, inputs: &mut Vec<PathBuf>) -> Result<Study> {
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
    let per_case: Vec<String> = ["rose", "top_muscles"]
        .iter()
        .flat_map(|kind| cases.iter().map(move |c| format!("{c}.{kind}")))
        .collect();
    let mut names = vec!["departure", "alternative", "reran"];
    names.extend(per_case.iter().map(String::as_str));
    let t = CsvInput::read(&path, &names)?;
    let (mut reran, mut rose, mut top_muscles) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..t.len() {
        let run = label(t.text(r, 0), t.text(r, 1));
        reran.push((run.clone(), t.text(r, 2).to_string()));
        for (k, c) in cases.iter().enumerate() {
            rose.push((run.clone(), c.clone(), t.text(r, 3 + k) == "true"));
            let top = t.text(r, 3 + cases.len() + k).to_string();
            top_muscles.push((run.clone(), c.clone(), top));
        }
    }
    inputs.push(path);
    Ok(Study {
        changes,
        runs,
        reran,
        cases,
        rose,
        top_muscles,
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

    /// The figures: (stem, tornado), the fit's first, then five per case.
    pub fn figures(&self) -> Vec<(String, Tornado)> {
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
            let intervals: Vec<(&'static str, String)> = INTERVALS
                .iter()
                .enumerate()
                .map(|(k, name)| (*name, format!("{case}.interval{}_s", k + 1)))
                .collect();
            out.push((
                format!("departures_intervals_{stem}"),
                self.tornado(
                    format!("Departures, {name}: change of the five event intervals with each departure flipped"),
                    "change from the default run (s)",
                    Some(case),
                    &intervals,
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
    pub fn table(&self) -> String {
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

    /// The most loaded muscles per run, for the cases that have them (muscle-driven), or `None`.
    pub fn muscles_table(&self) -> Option<String> {
        let cases: Vec<&String> = self
            .cases
            .iter()
            .filter(|c| self.top_muscles.iter().any(|(_, k, top)| k == *c && !top.is_empty()))
            .collect();
        if cases.is_empty() {
            return None;
        }
        let mut header = vec!["run".to_string()];
        header.extend(
            cases
                .iter()
                .map(|c| format!("{}: most loaded muscles", c.replace('.', "/"))),
        );
        let rows: Vec<Vec<String>> = self
            .reran
            .iter()
            .map(|(run, _)| {
                let mut row = vec![run.clone()];
                for c in &cases {
                    let top = self.top_muscles.iter().find(|(r, k, _)| r == run && k == *c);
                    row.push(top.map_or(String::new(), |(_, _, t)| t.replace(' ', ", ")));
                }
                row
            })
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        Some(html_table(&header, &rows))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A study of one case and one departure, built by hand.
    fn study() -> Study {
        let change = |output: &str, change: f64| Change {
            run: "solver = weighted_sum".into(),
            output: format!("chapter4.chair_46cm.{output}"),
            change,
            relative: None,
        };
        Study {
            changes: vec![change("interval2_s", 0.25), change("interval5_s", -0.5)],
            runs: vec!["solver = weighted_sum".into()],
            reran: vec![
                ("default".into(), "ingest fit predict".into()),
                ("solver = weighted_sum".into(), "predict".into()),
            ],
            cases: vec!["chapter4.chair_46cm".into()],
            rose: vec![("default".into(), "chapter4.chair_46cm".into(), true)],
            top_muscles: vec![],
        }
    }

    /// The interval figure has the five intervals in order, each with the run's change, and marks
    /// a case that did not rise.
    #[test]
    fn the_interval_figure_holds_each_interval_change() {
        let figures = study().figures();
        let (_, t) = figures
            .iter()
            .find(|(stem, _)| stem == "departures_intervals_chapter4_chair_46cm")
            .unwrap();
        let names: Vec<&str> = t.groups.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, INTERVALS);
        assert_eq!(t.groups[1].1, vec![Some(0.25)]);
        assert_eq!(t.groups[4].1, vec![Some(-0.5)]);
        assert_eq!(t.groups[0].1, vec![None]);
        assert_eq!(t.categories, vec!["solver = weighted_sum (did not rise)"]);
    }

    /// No muscle-driven case, no muscles table.
    #[test]
    fn a_torque_driven_study_has_no_muscles_table() {
        assert_eq!(study().muscles_table(), None);
    }
}
