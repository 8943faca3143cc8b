//! The design charts of every sweep (`analysis/sweeps/<name>/results.csv`, written by `sts-lab
//! sweep`): each output against each numeric axis (one line per value of a second axis), the
//! feasibility map, the boundary of a chair-height or strength sweep, and the results table.

use super::html::{escape, table as html_table};
use crate::error::Result;
use crate::io::tables::CsvInput;
use crate::plot::{Chart, Series};
use std::path::{Path, PathBuf};

/// The outputs charted against the axes: (column, label with unit).
const OUTPUTS: [(&str, &str); 9] = [
    ("cost_torque_n2m2s", "cost_torque (N² m² s)"),
    ("duration_s", "duration event0-event5 (s)"),
    ("peak_ankle_nm", "peak active ankle moment (N m)"),
    ("peak_knee_nm", "peak active knee moment (N m)"),
    ("peak_hip_nm", "peak active hip moment (N m)"),
    ("peak_trunk_flexion_deg", "peak trunk flexion (deg)"),
    ("capacity_ratio_ankle", "peak ankle moment / muscles' capacity"),
    ("capacity_ratio_knee", "peak knee moment / muscles' capacity"),
    ("capacity_ratio_hip", "peak hip moment / muscles' capacity"),
];

/// One sweep's results as the report uses them.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResults {
    pub name: String,
    /// The axis columns (those before `case`).
    pub axes: Vec<String>,
    /// Every column's name, and per case every cell, as written.
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl SweepResults {
    fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    fn numbers(&self, row: usize, column: &str) -> Option<f64> {
        self.column(column).and_then(|k| self.rows[row][k].parse().ok())
    }

    fn rose(&self, row: usize) -> bool {
        self.column("rose").is_some_and(|k| self.rows[row][k] == "true")
    }

    /// The axes whose every value is a number.
    fn numeric_axes(&self) -> Vec<&str> {
        self.axes
            .iter()
            .filter(|a| (0..self.rows.len()).all(|r| self.numbers(r, a).is_some()))
            .map(String::as_str)
            .collect()
    }

    /// The distinct values of `axis`, in order of first appearance.
    fn values(&self, axis: &str) -> Vec<String> {
        let k = self.column(axis).unwrap_or(0);
        let mut v: Vec<String> = Vec::new();
        for r in &self.rows {
            if !v.contains(&r[k]) {
                v.push(r[k].clone());
            }
        }
        v
    }

    /// `output` against `axis` over the cases that rose, one line per value of `by` (or one line).
    fn chart(&self, output: (&str, &str), axis: &str, by: Option<&str>) -> Chart {
        let groups: Vec<Option<String>> = match by {
            Some(b) => self.values(b).into_iter().map(Some).collect(),
            None => vec![None],
        };
        let series = groups
            .iter()
            .map(|g| {
                let points = (0..self.rows.len())
                    .filter(|&r| self.rose(r))
                    .filter(|&r| match (g, by) {
                        (Some(v), Some(b)) => self.column(b).is_some_and(|k| &self.rows[r][k] == v),
                        _ => true,
                    })
                    .filter_map(|r| Some((self.numbers(r, axis)?, self.numbers(r, output.0)?)))
                    .collect();
                Series {
                    label: match (g, by) {
                        (Some(v), Some(b)) => format!("{b} = {}", trimmed(v)),
                        _ => output.1.to_string(),
                    },
                    points,
                    dashed: false,
                }
            })
            .collect();
        Chart {
            title: format!(
                "Sweep {}: {} against {axis} (cases that rose; the feasibility map shows the others)",
                self.name, output.1
            ),
            x_label: axis.to_string(),
            y_label: output.1.to_string(),
            series,
            ..Chart::default()
        }
    }

    /// Which cases rose over the first two numeric axes (one axis: rose at 1, not at 0).
    fn feasibility(&self, axes: &[&str]) -> Chart {
        let point = |r: usize| -> Option<(f64, f64)> {
            let x = self.numbers(r, axes[0])?;
            let y = match axes.get(1) {
                Some(b) => self.numbers(r, b)?,
                None => f64::from(u8::from(self.rose(r))),
            };
            Some((x, y))
        };
        let dots = [(true, "rose"), (false, "did not rise")]
            .iter()
            .map(|(rose, label)| Series {
                label: label.to_string(),
                points: (0..self.rows.len())
                    .filter(|&r| self.rose(r) == *rose)
                    .filter_map(point)
                    .collect(),
                dashed: false,
            })
            .collect();
        Chart {
            title: format!(
                "Sweep {}: feasibility, which cases rose (ended standing with zero cost_error)",
                self.name
            ),
            x_label: axes[0].to_string(),
            y_label: axes.get(1).map_or("rose (1) or not (0)".to_string(), |b| b.to_string()),
            dots,
            ..Chart::default()
        }
    }

    /// The figures: (stem, chart), the feasibility map first, then each output against each
    /// numeric axis.
    pub fn figures(&self) -> Vec<(String, Chart)> {
        let axes = self.numeric_axes();
        if axes.is_empty() || self.rows.is_empty() {
            return Vec::new();
        }
        let mut out = vec![(format!("sweep_{}_feasibility", self.name), self.feasibility(&axes))];
        for axis in &axes {
            let by = self.axes.iter().map(String::as_str).find(|a| a != axis);
            for output in OUTPUTS {
                let stem = format!("sweep_{}_{}_vs_{axis}", self.name, output.0);
                out.push((stem, self.chart(output, axis, by)));
            }
        }
        out
    }

    /// The boundary of a chair-height or strength sweep: per value of the other axis, the lowest
    /// chair (or strength) the subject rose from, and those it did not rise from.
    fn boundary(&self) -> Option<String> {
        let (axis, what, shown): (&str, &str, fn(f64) -> String) = self.axes.iter().find_map(|a| {
            if a == "chair_height_m" {
                Some((
                    a.as_str(),
                    "chair",
                    (|x| format!("{:.0} cm", 100.0 * x)) as fn(f64) -> String,
                ))
            } else if a.starts_with("strength_scale") {
                Some((
                    a.as_str(),
                    "strength",
                    (|x| format!("{:.0} %", 100.0 * x)) as fn(f64) -> String,
                ))
            } else {
                None
            }
        })?;
        let by = self.axes.iter().find(|a| *a != axis);
        let groups: Vec<Option<String>> = match by {
            Some(b) => self.values(b).into_iter().map(Some).collect(),
            None => vec![None],
        };
        let rows: Vec<Vec<String>> = groups
            .iter()
            .map(|g| {
                let mine: Vec<usize> = (0..self.rows.len())
                    .filter(|&r| match (g, by) {
                        (Some(v), Some(b)) => self.column(b).is_some_and(|k| &self.rows[r][k] == v),
                        _ => true,
                    })
                    .collect();
                let value = |r: &usize| self.numbers(*r, axis).unwrap_or(f64::NAN);
                let lowest = mine
                    .iter()
                    .filter(|r| self.rose(**r))
                    .map(value)
                    .fold(f64::INFINITY, f64::min);
                let failed: Vec<String> = mine
                    .iter()
                    .filter(|r| !self.rose(**r))
                    .map(|r| shown(value(r)))
                    .collect();
                vec![
                    g.as_deref().map_or("all cases".to_string(), trimmed),
                    if lowest.is_finite() {
                        shown(lowest)
                    } else {
                        "none".into()
                    },
                    if failed.is_empty() {
                        "—".into()
                    } else {
                        failed.join(", ")
                    },
                ]
            })
            .collect();
        let first = by.map_or("cases".to_string(), |b| b.clone());
        let (lowest, not) = (format!("lowest {what} risen from"), format!("{what} not risen from"));
        Some(html_table(&[first.as_str(), lowest.as_str(), not.as_str()], &rows))
    }

    /// The section's HTML: the boundary (chair sweeps) and the results table.
    pub fn html(&self) -> String {
        let mut h = format!("<h3>Sweep {}</h3>\n", escape(&self.name));
        if let Some(b) = self.boundary() {
            h += &b;
        }
        let keep: Vec<usize> = self
            .columns
            .iter()
            .enumerate()
            .filter(|(k, c)| {
                *k < self.axes.len()
                    || ["case", "rose", "why_not", "cost_torque_n2m2s", "duration_s"].contains(&c.as_str())
                    || c.starts_with("peak_")
                    || c.starts_with("capacity_ratio_")
                    || *c == "solver_status"
            })
            .map(|(k, _)| k)
            .collect();
        let header: Vec<&str> = keep.iter().map(|k| self.columns[*k].as_str()).collect();
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| keep.iter().map(|k| trimmed(&r[*k])).collect())
            .collect();
        h += &html_table(&header, &rows);
        h += &format!(
            "<p>All columns: <code>analysis/sweeps/{}/results.csv</code> and <code>results.parquet</code>.</p>\n",
            escape(&self.name)
        );
        h
    }
}

/// A number's text without trailing zeros (`0.460000` → `0.46`); other text unchanged.
fn trimmed(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if v.contains('.') => format!("{x}"),
        _ => v.to_string(),
    }
}

/// Every sweep under `analysis/sweeps/` with a results table, by name (the files read go to
/// `inputs`); a table that cannot be read is skipped with its reason.
pub fn read(analysis: &Path, inputs: &mut Vec<PathBuf>, skipped: &mut Vec<String>) -> Vec<SweepResults> {
    let dirs = super::named_folders(&analysis.join("sweeps"), |p| p.join("results.csv").is_file(), skipped);
    let mut out = Vec::new();
    for (name, dir) in dirs {
        let path = dir.join("results.csv");
        match read_one(&path) {
            Ok(mut s) => {
                s.name = name;
                inputs.push(path);
                out.push(s);
            }
            Err(e) => skipped.push(format!("sweep figures: {e}")),
        }
    }
    out
}

fn read_one(path: &Path) -> Result<SweepResults> {
    let text = crate::io::text::read_text(path)?;
    let columns: Vec<String> = text.lines().next().unwrap_or("").split(',').map(String::from).collect();
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let t = CsvInput::parse(&text, path, &names)?;
    let axes = columns.iter().take_while(|c| *c != "case").cloned().collect();
    let rows = (0..t.len())
        .map(|r| (0..columns.len()).map(|k| t.text(r, k).to_string()).collect())
        .collect();
    Ok(SweepResults {
        name: String::new(),
        axes,
        columns,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four cases by hand: chairs 42 and 46 cm by two stiffness scales; the 42 cm case of the stiff
    /// cushion did not rise.
    fn results() -> SweepResults {
        let row = |chair: &str, scale: &str, rose: &str, cost: &str| {
            vec![
                chair.into(),
                scale.into(),
                "c".into(),
                rose.into(),
                String::new(),
                cost.into(),
            ]
        };
        SweepResults {
            name: "s".into(),
            axes: vec!["chair_height_m".into(), "stiffness_scale".into()],
            columns: [
                "chair_height_m",
                "stiffness_scale",
                "case",
                "rose",
                "why_not",
                "cost_torque_n2m2s",
            ]
            .map(String::from)
            .to_vec(),
            rows: vec![
                row("0.420000", "1.000000", "true", "2100"),
                row("0.420000", "2.000000", "false", "9e4"),
                row("0.460000", "1.000000", "true", "1900"),
                row("0.460000", "2.000000", "true", "1950"),
            ],
        }
    }

    #[test]
    fn charts_leave_out_the_cases_that_did_not_rise() {
        let figures = results().figures();
        let (_, cost) = figures
            .iter()
            .find(|(s, _)| s == "sweep_s_cost_torque_n2m2s_vs_chair_height_m")
            .unwrap();
        assert_eq!(cost.series.len(), 2);
        assert_eq!(cost.series[0].label, "stiffness_scale = 1");
        assert_eq!(cost.series[0].points, vec![(0.42, 2100.0), (0.46, 1900.0)]);
        assert_eq!(cost.series[1].points, vec![(0.46, 1950.0)]);
        let (_, map) = &figures[0];
        assert_eq!(map.dots[1].points, vec![(0.42, 2.0)]);
    }

    /// A strength sweep's boundary: the lowest strength risen from, in per cent.
    #[test]
    fn the_boundary_of_a_strength_sweep_is_the_lowest_strength_risen_from() {
        let row = |scale: &str, rose: &str| vec![scale.to_string(), "c".into(), rose.into(), String::new()];
        let r = SweepResults {
            name: "w".into(),
            axes: vec!["strength_scale.knee_extensors".into()],
            columns: ["strength_scale.knee_extensors", "case", "rose", "why_not"]
                .map(String::from)
                .to_vec(),
            rows: vec![
                row("1.000000", "true"),
                row("0.500000", "true"),
                row("0.400000", "false"),
            ],
        };
        let html = r.boundary().unwrap();
        assert!(html.contains("lowest strength risen from"), "{html}");
        assert!(html.contains("<td>all cases</td><td>50 %</td><td>40 %</td>"), "{html}");
    }

    #[test]
    fn the_boundary_is_the_lowest_chair_risen_from() {
        let html = results().boundary().unwrap();
        assert!(html.contains("<td>2</td><td>46 cm</td><td>42 cm</td>"), "{html}");
        assert!(html.contains("<td>1</td><td>42 cm</td><td>—</td>"), "{html}");
    }
}
