//! Plain CSV tables for outputs (truth, analysis): a header and rows of already formatted cells.

/// A CSV table under construction.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvTable {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// A table with these column names.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        CsvTable {
            header: header.iter().map(|h| h.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row (must have one cell per column).
    pub fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    /// CSV text (RFC 4180 quoting where needed). A row whose cell count differs from the
    /// header's is an error (a bug in the table's maker), never a row silently left out.
    ///
    /// ```
    /// let mut t = sts_lab::io::tables::CsvTable::new(&["a", "b"]);
    /// t.rows.push(vec!["1".into(), "x,y".into()]);
    /// assert_eq!(t.to_csv().unwrap(), "a,b\n1,\"x,y\"\n");
    /// t.rows.push(vec!["2".into()]);
    /// assert!(t.to_csv().is_err());
    /// ```
    pub fn to_csv(&self) -> crate::Result<String> {
        let bug = |e: &dyn std::fmt::Display| crate::Error::Bug(format!("CSV table: {e}"));
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).map_err(|e| bug(&e))?;
        for r in &self.rows {
            w.write_record(r).map_err(|e| bug(&e))?;
        }
        let bytes = w.into_inner().map_err(|e| bug(&e))?;
        String::from_utf8(bytes).map_err(|e| bug(&e))
    }
}

/// A number with `d` decimals; NaN as an empty cell.
pub fn num(v: f64, d: usize) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v:.d$}")
    }
}

/// A column for a Parquet table.
#[derive(Debug, Clone, PartialEq)]
pub enum ParquetColumn {
    F64(Vec<f64>),
    /// Doubles with missing values (nulls).
    OptF64(Vec<Option<f64>>),
    Str(Vec<String>),
}

/// Parquet bytes (polars, zstd) of named columns of equal length.
pub fn parquet_bytes(columns: Vec<(&str, ParquetColumn)>) -> crate::Result<Vec<u8>> {
    use polars::prelude::{Column, DataFrame, ParquetWriter};
    let cols: Vec<Column> = columns
        .into_iter()
        .map(|(name, c)| match c {
            ParquetColumn::F64(v) => Column::new(name.into(), v),
            ParquetColumn::OptF64(v) => Column::new(name.into(), v),
            ParquetColumn::Str(v) => Column::new(name.into(), v),
        })
        .collect();
    let bug = |e: polars::prelude::PolarsError| crate::Error::Bug(format!("parquet: {e}"));
    let mut df = DataFrame::new_infer_height(cols).map_err(bug)?;
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf).finish(&mut df).map_err(bug)?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parquet_round_trip() {
        use polars::prelude::{ParquetReader, SerReader};
        let bytes = parquet_bytes(vec![
            ("participant", ParquetColumn::Str(vec!["P01".into(), "P02".into()])),
            ("t_s", ParquetColumn::F64(vec![0.01, 0.02])),
        ])
        .unwrap();
        let df = ParquetReader::new(std::io::Cursor::new(bytes)).finish().unwrap();
        assert_eq!(df.shape(), (2, 2));
        let t = df.column("t_s").unwrap().f64().unwrap();
        assert_eq!(t.get(1), Some(0.02));
        assert_eq!(df.column("participant").unwrap().str().unwrap().get(0), Some("P01"));
    }
}

/// The position in `header` of each column of `required`, or an error at the header of `path`
/// naming a column that is missing or appears twice.
fn positions(header: &csv::StringRecord, required: &[&str], path: &std::path::Path) -> crate::Result<Vec<usize>> {
    use crate::error::{Error, Location};
    required
        .iter()
        .map(|c| {
            let mut at = header.iter().enumerate().filter(|(_, h)| h == c).map(|(i, _)| i);
            match (at.next(), at.next()) {
                (Some(i), None) => Ok(i),
                (Some(i), Some(j)) => Err(Error::input(
                    Location::at(path, 1, j + 1),
                    format!("column '{c}' appears twice (columns {} and {})", i + 1, j + 1),
                )),
                (None, _) => Err(Error::input(
                    Location::at(path, 1, 1),
                    format!("expected a column '{c}' in the header"),
                )),
            }
        })
        .collect()
}

/// A CSV file read for named columns (any order, extra columns ignored); cells are fetched with
/// their line and column so that a bad cell is reported where it is.
#[derive(Debug, Clone)]
pub struct CsvInput {
    pub path: std::path::PathBuf,
    header: csv::StringRecord,
    names: Vec<String>,
    /// Position of each requested column in the file.
    columns: Vec<usize>,
    /// The data rows, shared by every [`CsvInput::select`]ion of the table.
    records: std::sync::Arc<Vec<csv::StringRecord>>,
    /// Line of each record in the file.
    lines: std::sync::Arc<Vec<usize>>,
}

impl CsvInput {
    /// Read `path`, requiring every column of `required` in its header.
    pub fn read(path: &std::path::Path, required: &[&str]) -> crate::Result<CsvInput> {
        Self::parse(&super::text::read_text(path)?, path, required)
    }

    /// Parse CSV `text` read from `path` (named in errors), requiring the columns `required`. The
    /// text may start with a byte-order mark, end its lines in LF or CRLF, and be comma- or
    /// tab-separated (detected from the header line).
    pub fn parse(text: &str, path: &std::path::Path, required: &[&str]) -> crate::Result<CsvInput> {
        use crate::error::{Error, Location};
        let text = super::text::strip_bom(text);
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .delimiter(super::text::delimiter(super::text::first_line(text)))
            .from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| Error::input(Location::at(path, 1, 1), format!("unreadable header: {e}")))?
            .clone();
        let columns = positions(&headers, required, path)?;
        let mut counter = super::text::LineCounter::new(text, 1);
        let mut line_of = |p: Option<&csv::Position>| p.map_or(0, |p| counter.line_at(p.byte() as usize));
        let mut records = Vec::new();
        let mut lines = Vec::new();
        for r in rdr.records() {
            let r = r.map_err(|e| {
                let line = line_of(e.position());
                Error::input(Location::at(path, line, 1), e.to_string())
            })?;
            lines.push(line_of(r.position()));
            records.push(r);
        }
        Ok(CsvInput {
            path: path.to_path_buf(),
            header: headers,
            names: required.iter().map(|s| s.to_string()).collect(),
            columns,
            records: std::sync::Arc::new(records),
            lines: std::sync::Arc::new(lines),
        })
    }

    /// The same table read for the columns `required` instead (a table read once, for `required:
    /// &[]`, serves every later selection without reading the file again).
    ///
    /// ```
    /// use sts_lab::io::tables::CsvInput;
    /// let t = CsvInput::parse("a,b\n1,2\n", std::path::Path::new("t.csv"), &[]).unwrap();
    /// assert_eq!(t.select(&["b"]).unwrap().number(0, 0).unwrap(), 2.0);
    /// assert!(t.select(&["c"]).unwrap_err().to_string().contains("t.csv:1:1: expected a column 'c'"));
    /// ```
    pub fn select(&self, required: &[&str]) -> crate::Result<CsvInput> {
        Ok(CsvInput {
            names: required.iter().map(|s| s.to_string()).collect(),
            columns: positions(&self.header, required, &self.path)?,
            ..self.clone()
        })
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Number of requested columns.
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The text of requested column `k` in data row `row`.
    pub fn text(&self, row: usize, k: usize) -> &str {
        self.records[row].get(self.columns[k]).unwrap_or("")
    }

    /// Requested column `k` of data row `row` as a finite number, or an error naming the file, line,
    /// column and what was found.
    pub fn number(&self, row: usize, k: usize) -> crate::Result<f64> {
        let cell = self.text(row, k);
        cell.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
            self.error(
                row,
                k,
                &format!(
                    "{}: expected a number, found '{}'",
                    self.names[k],
                    super::text::excerpt(cell)
                ),
            )
        })
    }

    /// An input error at requested column `k` of data row `row` (file:line:column: message).
    pub fn error(&self, row: usize, k: usize, message: &str) -> crate::Error {
        let line = self.lines[row];
        crate::error::Error::input(
            crate::error::Location::at(&self.path, line, self.columns[k] + 1),
            message.to_string(),
        )
    }
}
