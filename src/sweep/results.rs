//! A sweep's results table: one row per case (its axis values, its name and what its prediction
//! gave), the cases' rows joined in plan order, their timings in a table of their own, and the
//! table read back as typed cells for the Parquet copy.

use super::{PlannedCase, Sweep, Value};
use crate::error::{Error, Result};
use crate::io::tables::CsvInput;
use crate::sensitivity::{case_cells, CaseOutcome, Cell};
use std::path::Path;

/// A case's timings: its wall time (the whole case, outputs included) and the routine's solve time,
/// s, as measured when it ran. They depend on the machine and its load, so they are kept apart from
/// the results (`timings.csv`, joined on `case`): the results are the same whatever machine, order
/// or sharding ran the cases.
pub const TIMING_COLUMNS: &str = "wall_time_s,solve_time_s";

/// The results row of a case: its axis values, its name, and what its prediction gave.
pub(crate) fn row(sweep: &Sweep, c: &PlannedCase, outcome: &Result<CaseOutcome>) -> Vec<(String, Cell)> {
    let mut cells: Vec<(String, Cell)> = sweep
        .axes
        .iter()
        .zip(&c.values)
        .map(|(a, v)| {
            let cell = match v {
                Value::Number(x) => Cell::Number(Some(*x)),
                Value::Text(s) => Cell::Text(s.clone()),
            };
            (a.parameter.clone(), cell)
        })
        .collect();
    cells.push(("case".into(), Cell::Text(c.name.clone())));
    let start = cells.len();
    case_cells("", outcome.as_ref().ok(), &mut cells);
    if let Err(e) = outcome {
        cells[start + 1].1 = Cell::Text(e.to_string());
    }
    cells
}

/// The results table (CSV text) from each case's row file (header and one line), in the order
/// given.
///
/// ```
/// let t = sts_lab::sweep::results::table(&["a,b\n1,2\n".into(), "a,b\n3,4\n".into()]);
/// assert_eq!(t, "a,b\n1,2\n3,4\n");
/// ```
pub fn table(rows: &[String]) -> String {
    let mut header = None;
    let mut lines = Vec::new();
    for text in rows {
        let mut l = text.lines();
        header = header.or(l.next());
        lines.extend(l);
    }
    format!("{}\n{}\n", header.unwrap_or_default(), lines.join("\n"))
}

/// The timings table (`timings.csv`): per case its name and timing cells
/// (`wall_time_s,solve_time_s`), in the order given.
///
/// ```
/// let t = sts_lab::sweep::results::timings(&[("a".into(), "3.5,1.0".into())]);
/// assert_eq!(t, "case,wall_time_s,solve_time_s\na,3.5,1.0\n");
/// ```
pub fn timings(cases: &[(String, String)]) -> String {
    let rows: String = cases.iter().map(|(name, cells)| format!("{name},{cells}\n")).collect();
    format!("case,{TIMING_COLUMNS}\n{rows}")
}

/// The results CSV back as named cells (numbers where the column is numeric) for the Parquet copy.
pub(crate) fn parsed_rows(csv: &str, sweep: &Sweep, path: &Path) -> Result<Vec<Vec<(String, Cell)>>> {
    let header: Vec<&str> = csv.lines().next().unwrap_or("").split(',').collect();
    let t = CsvInput::parse(csv, path, &header)?;
    let text_columns: Vec<&str> = ["case", "rose", "why_not", "top_muscles", "solver_status"]
        .into_iter()
        .chain(
            sweep
                .axes
                .iter()
                .filter(|a| matches!(a.values.first(), Some(Value::Text(_))))
                .map(|a| a.parameter.as_str()),
        )
        .collect();
    Ok((0..t.len())
        .map(|r| {
            header
                .iter()
                .enumerate()
                .map(|(k, name)| {
                    let v = t.text(r, k);
                    let cell = if text_columns.contains(name) {
                        Cell::Text(v.to_string())
                    } else {
                        Cell::Number(v.parse().ok())
                    };
                    (name.to_string(), cell)
                })
                .collect()
        })
        .collect())
}

/// Whether a finished case's row says it rose, or why not.
pub fn row_rose(text: &str, path: &Path) -> Result<Result<()>> {
    let t = CsvInput::parse(text, path, &["rose", "why_not"])?;
    Ok(match t.text(0, 0) {
        "true" => Ok(()),
        _ => Err(Error::rejected(t.text(0, 1))),
    })
}
