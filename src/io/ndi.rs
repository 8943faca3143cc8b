//! NDI First Principles exports: the Optotrak 3D marker export and the ODAU analog export share one
//! form: `Number of frames: N`, `Frequency: F`, `Units: U`, an empty line, then `Frame,<columns>,`
//! and one row per frame (a trailing delimiter is normal). A missing value is an empty cell, `nan`,
//! or any number below -1e25 (NDI writes -3.697314E28).

use super::text;
use crate::error::{Error, Location, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The value NDI writes for a missing (occluded) coordinate.
pub const MISSING_NDI: &str = "-3.697314E28";
/// Numbers below this are missing values.
const MISSING_BELOW: f64 = -1e25;

/// Marker coordinates' units and their factors to metres.
pub const LENGTH_UNITS: [(&str, f64); 3] = [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)];
/// Analog channels' units and their factors to volts.
pub const VOLTAGE_UNITS: [(&str, f64); 2] = [("V", 1.0), ("mV", 1e-3)];

/// Lines (from 1) of a parsed export's `Frequency:`, `Units:` and column-header lines; 0 when the
/// table was not parsed from a text (then errors name the file alone).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HeaderLines {
    pub frequency: usize,
    pub units: usize,
    pub columns: usize,
}

impl HeaderLines {
    /// `file:line` for a line of this header, or `file` when the line is not known.
    pub fn at(line: usize, file: &Path) -> String {
        match line {
            0 => file.display().to_string(),
            l => format!("{}:{l}", file.display()),
        }
    }
}

/// The header of an export, up to and including its column-header line.
struct Header {
    frames: usize,
    frequency_hz: f64,
    units: String,
    units_line: usize,
    frequency_line: usize,
    columns: Vec<String>,
    columns_line: usize,
    delimiter: u8,
    /// Byte offset of the first data row.
    body_offset: usize,
}

/// The header keys, lower case, as they are named in errors.
const KEYS: [(&str, &str); 3] = [
    ("number of frames", "Number of frames"),
    ("frequency", "Frequency"),
    ("units", "Units"),
];

impl Header {
    fn parse(text: &str, file: &Path) -> Result<Header> {
        let mut values: [Option<(String, usize, usize)>; 3] = [None, None, None];
        for line in text::lines(text) {
            let content = line.content;
            if content.trim().is_empty() {
                continue;
            }
            let delimiter = text::delimiter(content);
            let first = content.split(delimiter as char).next().unwrap_or("");
            if first.trim().eq_ignore_ascii_case("frame") {
                return Self::finish(values, content, line, delimiter, file);
            }
            let Some((key, value)) = content.split_once(':') else {
                return Err(Error::input(
                    Location::at(file, line.number, 1),
                    format!(
                        "expected a header line 'Key: value' or the 'Frame' column header, found '{}'",
                        text::excerpt(content)
                    ),
                ));
            };
            let key_lower = key.trim().to_ascii_lowercase();
            if let Some(k) = KEYS.iter().position(|(lower, _)| *lower == key_lower) {
                if let Some((_, first_line, _)) = &values[k] {
                    return Err(Error::input(
                        Location::at(file, line.number, 1),
                        format!("'{}' given twice (first on line {first_line})", KEYS[k].1),
                    ));
                }
                let column = key.chars().count() + 2 + (value.len() - value.trim_start().len());
                values[k] = Some((value.trim().to_string(), line.number, column));
            }
        }
        Err(Error::input(
            Location::file(file),
            "empty or truncated header: expected 'Number of frames: N', 'Frequency: F', 'Units: U' and the 'Frame' column header",
        ))
    }

    fn finish(
        values: [Option<(String, usize, usize)>; 3],
        content: &str,
        line: text::Line,
        delimiter: u8,
        file: &Path,
    ) -> Result<Header> {
        let [frames, frequency, units] = values;
        let missing = |k: usize| {
            Error::input(
                Location::at(file, line.number, 1),
                format!("expected a '{}: ...' header line before the column header", KEYS[k].1),
            )
        };
        let (frames_text, fl, fc) = frames.ok_or_else(|| missing(0))?;
        let (freq_text, ql, qc) = frequency.ok_or_else(|| missing(1))?;
        let (units, units_line, _) = units.ok_or_else(|| missing(2))?;
        let frames: usize = frames_text.parse().map_err(|_| {
            Error::input(
                Location::at(file, fl, fc),
                format!(
                    "number of frames: expected an integer, found '{}'",
                    text::excerpt(&frames_text)
                ),
            )
        })?;
        let frequency_hz: f64 = freq_text
            .parse()
            .ok()
            .filter(|f: &f64| f.is_finite() && *f > 0.0)
            .ok_or_else(|| {
                Error::input(
                    Location::at(file, ql, qc),
                    format!(
                        "frequency: expected a positive number, found '{}'",
                        text::excerpt(&freq_text)
                    ),
                )
            })?;
        let mut columns: Vec<String> = content
            .split(delimiter as char)
            .skip(1)
            .map(|c| c.trim().to_string())
            .collect();
        while columns.last().is_some_and(String::is_empty) {
            columns.pop();
        }
        for (j, c) in columns.iter().enumerate() {
            if let Some(i) = columns[..j].iter().position(|d| d == c) {
                return Err(Error::input(
                    Location::at(file, line.number, j + 2),
                    format!("column '{c}' appears twice (columns {} and {})", i + 2, j + 2),
                ));
            }
        }
        Ok(Header {
            frames,
            frequency_hz,
            units,
            units_line,
            frequency_line: ql,
            columns,
            columns_line: line.number,
            delimiter,
            body_offset: line.end_offset,
        })
    }
}

/// A data row holds the frame number and one value per column, then at most empty cells (the
/// trailing delimiter); anything else shifts the columns and is an error.
fn check_row_length(rec: &csv::ByteRecord, columns: usize, file: &Path, line: impl Fn() -> usize) -> Result<()> {
    let values = rec.len().saturating_sub(1);
    let extra = rec.iter().skip(columns + 1).any(|c| !c.trim_ascii().is_empty());
    if values < columns || extra {
        let found = rec.iter().rposition(|c| !c.trim_ascii().is_empty()).unwrap_or(0);
        return Err(Error::input(
            Location::at(file, line(), values.min(columns) + 2),
            format!("expected {columns} values after the frame number, found {found}"),
        ));
    }
    Ok(())
}

/// One export: rate, units, column names (without `Frame`) and the data, column-major (NaN = missing).
#[derive(Debug, Clone, PartialEq)]
pub struct NdiTable {
    pub frequency_hz: f64,
    pub units: String,
    /// Where the header's parts are in the file (for errors).
    pub lines: HeaderLines,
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

    /// Parse an export in any encoding a lab produces (LF, CRLF or mixed line endings; comma- or
    /// tab-separated, detected from the column-header line; with or without a byte-order mark;
    /// header keys in any letter case, in any order, unknown keys ignored). Errors name the file,
    /// the line and column, and what was expected.
    pub fn parse(text: &str, file: &Path) -> Result<NdiTable> {
        let text = text::strip_bom(text);
        let header = Header::parse(text, file)?;
        let body = &text[header.body_offset..];
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(header.delimiter)
            .from_reader(body.as_bytes());
        let columns = header.columns;
        // the header's frame count is a claim: capacity follows the bytes that are there
        let capacity = header.frames.min(text.len() / (2 * columns.len() + 2) + 1);
        let mut data = vec![Vec::with_capacity(capacity); columns.len()];
        let mut rec = csv::ByteRecord::new();
        // lines are counted only for an error: the normal path keeps the byte offset alone
        let line = |byte: usize| text::LineCounter::new(body, header.columns_line + 1).line_at(byte);
        let mut byte = 0;
        let mut previous = None;
        while rdr.read_byte_record(&mut rec).map_err(|e| {
            let at = e.position().map_or(byte, |p| p.byte() as usize);
            csv_error(file, line(at), e)
        })? {
            byte = rec.position().map_or(byte, |p| p.byte() as usize);
            if rec.iter().all(|c| c.trim_ascii().is_empty()) {
                continue;
            }
            check_row_length(&rec, columns.len(), file, || line(byte))?;
            previous = Some(
                next_frame(&rec[0], previous)
                    .map_err(|m| Error::input(Location::at(file, line(byte), 1), format!("Frame: {m}")))?,
            );
            for (j, col) in data.iter_mut().enumerate() {
                col.push(parse_cell(&rec[j + 1]).ok_or_else(|| {
                    Error::input(
                        Location::at(file, line(byte), j + 2),
                        format!(
                            "column '{}': expected a number, found '{}'",
                            columns[j],
                            text::excerpt(&String::from_utf8_lossy(&rec[j + 1]))
                        ),
                    )
                })?);
            }
        }
        let got = data.first().map_or(0, Vec::len);
        if got != header.frames {
            return Err(Error::input(
                Location::at(file, line(byte), 1),
                format!("truncated: header says {} frames, found {got}", header.frames),
            ));
        }
        Ok(NdiTable {
            frequency_hz: header.frequency_hz,
            units: header.units,
            lines: HeaderLines {
                frequency: header.frequency_line,
                units: header.units_line,
                columns: header.columns_line,
            },
            columns,
            data,
        })
    }

    /// The factor from this export's `Units:` to SI, among `allowed` (unit, factor) pairs, or an
    /// error naming the file and the header line.
    ///
    /// ```
    /// use sts_lab::io::ndi::{NdiTable, LENGTH_UNITS};
    /// let t = NdiTable::parse("Number of frames: 1\nFrequency: 100\nUnits: cm\n\nFrame,A x,\n1,2.5,\n",
    ///                         std::path::Path::new("a.csv")).unwrap();
    /// assert_eq!(t.si_factor(std::path::Path::new("a.csv"), &LENGTH_UNITS).unwrap(), 0.01);
    /// ```
    pub fn si_factor(&self, file: &Path, allowed: &[(&str, f64)]) -> Result<f64> {
        allowed
            .iter()
            .find(|(u, _)| u.eq_ignore_ascii_case(self.units.trim()))
            .map(|&(_, f)| f)
            .ok_or_else(|| {
                let names: Vec<&str> = allowed.iter().map(|(u, _)| *u).collect();
                let at = match self.lines.units {
                    0 => Location::file(file),
                    line => Location::at(file, line, 1),
                };
                Error::input(
                    at,
                    format!(
                        "Units: expected one of {}, found '{}'",
                        names.join(", "),
                        text::excerpt(&self.units)
                    ),
                )
            })
    }

    /// Read and parse an export file.
    pub fn read(path: &Path) -> Result<NdiTable> {
        Self::parse(&text::read_text(path)?, path)
    }
}

/// The frame number in `cell`, which must follow `previous` by one: frames missing from the middle
/// of an export would shift every later time.
fn next_frame(cell: &[u8], previous: Option<u64>) -> std::result::Result<u64, String> {
    let text = String::from_utf8_lossy(cell);
    let frame: u64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a frame number, found '{}'", text::excerpt(&text)))?;
    match previous {
        Some(p) if p.checked_add(1) != Some(frame) => Err(format!(
            "frame {frame} follows frame {p}: expected consecutive frames (frames missing or out of order)"
        )),
        _ => Ok(frame),
    }
}

fn csv_error(file: &Path, line: usize, e: csv::Error) -> Error {
    Error::input(Location::at(file, line, 1), format!("unreadable CSV: {e}"))
}

/// A cell: a number, or NaN for a missing value; `None` when it is not a number.
fn parse_cell(cell: &[u8]) -> Option<f64> {
    let cell = cell.trim_ascii();
    if cell.is_empty() || cell.eq_ignore_ascii_case(b"nan") {
        return Some(f64::NAN);
    }
    let v: f64 = std::str::from_utf8(cell).ok()?.parse().ok()?;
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
            lines: HeaderLines::default(),
            columns: vec!["Analog_1".into(), "Analog_2".into()],
            data: vec![vec![0.12345, -1.5], vec![f64::NAN, 2.0]],
        };
        let text = t.render(5, |j, k| (j == 1 && k == 1).then_some(MISSING_NDI));
        let back = NdiTable::parse(&text, Path::new("r.csv")).unwrap();
        assert_eq!(back.data[0], vec![0.12345, -1.5]);
        assert!(back.data[1][0].is_nan() && back.data[1][1].is_nan());
    }
}
