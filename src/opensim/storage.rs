//! OpenSim Storage files (`.mot`, `.sto`): a header (name, version, rows, columns, whether angles
//! are in degrees), `endheader`, then a tab-separated table whose first column is `time`.

/// A table in OpenSim's Storage format.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    /// The first line of the file.
    pub name: String,
    /// Column labels after `time`.
    pub columns: Vec<String>,
    /// Per row the time (s) and one value per column.
    pub rows: Vec<(f64, Vec<f64>)>,
    /// Whether rotational values are in degrees.
    pub in_degrees: bool,
}

impl Storage {
    /// The file's text; every number in its shortest exact form.
    ///
    /// ```
    /// use sts_lab::opensim::storage::Storage;
    /// let s = Storage { name: "coordinates".into(), columns: vec!["knee_angle".into()],
    ///                   rows: vec![(0.0, vec![90.0]), (0.01, vec![89.5])], in_degrees: true };
    /// assert_eq!(s.to_text(), "coordinates\nversion=1\nnRows=2\nnColumns=2\ninDegrees=yes\nendheader\n\
    ///                          time\tknee_angle\n0\t90\n0.01\t89.5\n");
    /// ```
    pub fn to_text(&self) -> String {
        let mut out = format!(
            "{}\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader\ntime",
            self.name,
            self.rows.len(),
            self.columns.len() + 1,
            if self.in_degrees { "yes" } else { "no" }
        );
        for c in &self.columns {
            out += "\t";
            out += c;
        }
        out += "\n";
        for (t, values) in &self.rows {
            out += &t.to_string();
            for v in values {
                out += "\t";
                out += &(v + 0.0).to_string(); // + 0.0: no "-0"
            }
            out += "\n";
        }
        out
    }
}
