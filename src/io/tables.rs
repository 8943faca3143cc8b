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

    /// CSV text (RFC 4180 quoting where needed).
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record(&self.header);
        for r in &self.rows {
            let _ = w.write_record(r);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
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
    Str(Vec<String>),
}

/// Parquet bytes (polars, zstd) of named columns of equal length.
pub fn parquet_bytes(columns: Vec<(&str, ParquetColumn)>) -> crate::Result<Vec<u8>> {
    use polars::prelude::{Column, DataFrame, ParquetWriter};
    let cols: Vec<Column> = columns
        .into_iter()
        .map(|(name, c)| match c {
            ParquetColumn::F64(v) => Column::new(name.into(), v),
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
