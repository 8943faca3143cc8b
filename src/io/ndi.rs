//! NDI First Principles exports: the Optotrak 3D marker export and the ODAU analog export share one
//! form: `Number of frames: N`, `Frequency: F`, `Units: U`, an empty line, then `Frame,<columns>,`
//! and one row per frame (a trailing delimiter is normal). A missing value is an empty cell, `nan`,
//! or any number below -1e25 (NDI writes -3.697314E28).

use crate::error::{Error, Location, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The value NDI writes for a missing (occluded) coordinate.
pub const MISSING_NDI: &str = "-3.697314E28";
/// Numbers below this are missing values.
const MISSING_BELOW: f64 = -1e25;

/// One export: rate, units, column names (without `Frame`) and the data, column-major (NaN = missing).
#[derive(Debug, Clone, PartialEq)]
pub struct NdiTable {
    pub frequency_hz: f64,
    pub units: String,
    pub columns: Vec<String>,
    pub data: Vec<Vec<f64>>,
}

impl NdiTable {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// Index of a column by exact name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Render as export text with `decimals` per value. `missing(column, frame)` gives the text to write
    /// in place of a value (an occlusion code), or `None` to write the value (NaN as an empty cell).
    pub fn render(&self, decimals: usize, missing: impl Fn(usize, usize) -> Option<&'static str>) -> String {
        let n = self.frames();
        let mut s = String::with_capacity(n * (self.columns.len() * (decimals + 6) + 8) + 256);
        let _ = write!(
            s,
            "Number of frames: {n}\nFrequency: {}\nUnits: {}\n\nFrame,",
            self.frequency_hz, self.units
        );
        for c in &self.columns {
            s.push_str(c);
            s.push(',');
        }
        s.push('\n');
        for k in 0..n {
            let _ = write!(s, "{},", k + 1);
            for (j, col) in self.data.iter().enumerate() {
                match missing(j, k) {
                    Some(text) => s.push_str(text),
                    None if col[k].is_nan() => {}
                    None => {
                        let _ = write!(s, "{:.*}", decimals, col[k]);
                    }
                }
                s.push(',');
            }
            s.push('\n');
        }
        s
    }

    /// Parse an export. Errors name the file, the line and column, and what was expected.
    pub fn parse(text: &str, file: &Path) -> Result<NdiTable> {
        let mut lines = text.lines().enumerate();
        let mut header = |key: &str| -> Result<String> {
            let (i, line) = lines.next().ok_or_else(|| {
                Error::input(
                    Location::file(file),
                    format!("empty or truncated header: expected '{key}: ...'"),
                )
            })?;
            let (k, v) = line.split_once(':').ok_or_else(|| {
                Error::input(
                    Location::at(file, i + 1, 1),
                    format!("expected '{key}: <value>', found '{line}'"),
                )
            })?;
            if k.trim() != key {
                return Err(Error::input(
                    Location::at(file, i + 1, 1),
                    format!("expected '{key}: <value>', found '{line}'"),
                ));
            }
            Ok(v.trim().to_string())
        };
        let frames_text = header("Number of frames")?;
        let freq_text = header("Frequency")?;
        let units = header("Units")?;
        let frames: usize = frames_text.parse().map_err(|_| {
            Error::input(
                Location::at(file, 1, 19),
                format!("number of frames: expected an integer, found '{frames_text}'"),
            )
        })?;
        let frequency_hz: f64 = freq_text
            .parse()
            .ok()
            .filter(|f: &f64| f.is_finite() && *f > 0.0)
            .ok_or_else(|| {
                Error::input(
                    Location::at(file, 2, 12),
                    format!("frequency: expected a positive number, found '{freq_text}'"),
                )
            })?;
        let body_start = text.lines().take(3).map(|l| l.len() + 1).sum::<usize>();
        let body = &text[body_start.min(text.len())..];
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(body.as_bytes());
        let mut rec = csv::ByteRecord::new();
        let mut line_no = 3;
        let at_line =
            |rec: &csv::ByteRecord, fallback: usize| rec.position().map_or(fallback, |p| p.line() as usize + 3);
        // skip empty lines, then the column header
        let columns = loop {
            if !rdr
                .read_byte_record(&mut rec)
                .map_err(|e| csv_error(file, line_no + 1, e))?
            {
                return Err(Error::input(
                    Location::at(file, line_no + 1, 1),
                    "truncated: expected the 'Frame,...' column header",
                ));
            }
            line_no = at_line(&rec, line_no + 1);
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            if rec.get(0).map(|c| c.trim_ascii()) != Some(b"Frame".as_slice()) {
                return Err(Error::input(
                    Location::at(file, line_no, 1),
                    "expected the column header to start with 'Frame'",
                ));
            }
            let mut cols: Vec<String> = rec
                .iter()
                .skip(1)
                .map(|c| String::from_utf8_lossy(c).trim().to_string())
                .collect();
            while cols.last().is_some_and(String::is_empty) {
                cols.pop();
            }
            break cols;
        };
        let mut data = vec![Vec::with_capacity(frames); columns.len()];
        while rdr
            .read_byte_record(&mut rec)
            .map_err(|e| csv_error(file, line_no + 1, e))?
        {
            line_no = at_line(&rec, line_no + 1);
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            if rec.len() < columns.len() + 1 {
                return Err(Error::input(
                    Location::at(file, line_no, rec.len() + 1),
                    format!(
                        "expected {} values after the frame number, found {}",
                        columns.len(),
                        rec.len().saturating_sub(1)
                    ),
                ));
            }
            for (j, col) in data.iter_mut().enumerate() {
                col.push(parse_cell(&rec[j + 1]).ok_or_else(|| {
                    Error::input(
                        Location::at(file, line_no, j + 2),
                        format!(
                            "column '{}': expected a number, found '{}'",
                            columns[j],
                            String::from_utf8_lossy(&rec[j + 1])
                        ),
                    )
                })?);
            }
        }
        let got = data.first().map_or(0, Vec::len);
        if got != frames {
            return Err(Error::input(
                Location::at(file, line_no, 1),
                format!("truncated: header says {frames} frames, found {got}"),
            ));
        }
        Ok(NdiTable {
            frequency_hz,
            units,
            columns,
            data,
        })
    }

    /// Read and parse an export file.
    pub fn read(path: &Path) -> Result<NdiTable> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, path)
    }
}

fn csv_error(file: &Path, line: usize, e: csv::Error) -> Error {
    Error::input(Location::at(file, line, 1), format!("unreadable CSV: {e}"))
}

/// A cell: a number, or NaN for a missing value; `None` when it is not a number.
fn parse_cell(cell: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(cell).ok()?.trim();
    if s.is_empty() || s.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    let v: f64 = s.parse().ok()?;
    Some(if v < MISSING_BELOW { f64::NAN } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_trailing_delimiter_and_missing_values() {
        let text = "Number of frames: 3\nFrequency: 100\nUnits: mm\n\nFrame,A x,A y,\n1,1.5,2,\n2,,nan,\n3,-3.697314E28,4.25,\n";
        let t = NdiTable::parse(text, Path::new("t.csv")).unwrap();
        assert_eq!(t.columns, vec!["A x", "A y"]);
        assert_eq!(t.frequency_hz, 100.0);
        assert_eq!(t.data[0][0], 1.5);
        assert!(t.data[0][1].is_nan() && t.data[1][1].is_nan() && t.data[0][2].is_nan());
        assert_eq!(t.data[1][2], 4.25);
    }

    #[test]
    fn errors_name_line_and_column() {
        let text = "Number of frames: 2\nFrequency: 100\nUnits: mm\n\nFrame,A x,A y,\n1,1.5,2,\n2,1.0,abc,\n";
        let e = NdiTable::parse(text, Path::new("t.csv")).unwrap_err().to_string();
        assert!(
            e.starts_with("t.csv:7:3:") && e.contains("A y") && e.contains("abc"),
            "{e}"
        );
        let text = "Number of frames: 3\nFrequency: 100\nUnits: mm\n\nFrame,A x,\n1,1.5,\n";
        let e = NdiTable::parse(text, Path::new("t.csv")).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("3 frames"), "{e}");
        let e = NdiTable::parse("", Path::new("t.csv")).unwrap_err().to_string();
        assert!(e.contains("Number of frames"), "{e}");
        let e = NdiTable::parse("Frames 2\n", Path::new("t.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:1:1"), "{e}");
    }

    #[test]
    fn render_parse_round_trip() {
        let t = NdiTable {
            frequency_hz: 2048.0,
            units: "V".into(),
            columns: vec!["Analog_1".into(), "Analog_2".into()],
            data: vec![vec![0.12345, -1.5], vec![f64::NAN, 2.0]],
        };
        let text = t.render(5, |j, k| (j == 1 && k == 1).then_some(MISSING_NDI));
        let back = NdiTable::parse(&text, Path::new("r.csv")).unwrap();
        assert_eq!(back.data[0], vec![0.12345, -1.5]);
        assert!(back.data[1][0].is_nan() && back.data[1][1].is_nan());
    }
}
