//! `lab.toml`: the lab set-up, and the lab-to-sagittal axis map.

use crate::error::{Error, Location, Result};
use crate::events::SeatOffRule;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The required landmarks (virtual markers digitised in First Principles).
pub const REQUIRED_LANDMARKS: [&str; 8] = ["R_GT", "R_LFE", "R_MFE", "R_MM", "R_ASIS", "L_ASIS", "R_PSIS", "L_PSIS"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Streams {
    pub markers_hz: f64,
    pub analog_hz: f64,
}

/// Lab axis (with sign, e.g. "-y") that points in each sagittal direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axes {
    pub anterior: String,
    pub vertical: String,
    pub lateral: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chair {
    /// Seat surface above the floor, m.
    pub height_m: f64,
    /// Chair mass, kg (its weight is removed from the seat plate's vertical force).
    pub mass_kg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateDef {
    /// "seat" or "feet".
    pub name: String,
    pub serial: String,
    /// Calibration file, relative to lab.toml.
    pub calibration: String,
    /// Analog channels of the outputs Fx' Fy' Fz' Mx' My' Mz'.
    pub channels: [String; 6],
    /// Top-surface centre in the lab frame, m.
    pub origin_lab_m: [f64; 3],
    /// R[i][j] = lab component i of plate axis j.
    pub rotation_plate_to_lab: [[f64; 3]; 3],
    /// "action": outputs are the loads applied to the plate.
    pub reports: String,
    /// In C3D trials, the FORCE_PLATFORM (1-based) whose loads this plate is; without it, the
    /// C3D analog channels labelled as `channels` go through the calibration file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c3d_platform: Option<usize>,
}

/// lab.toml `[events]`: the conventions the Kralj events leave to the lab.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabEvents {
    #[serde(default)]
    pub seat_off_fx: SeatOffRule,
}

/// lab.toml `[units]`: the units the lab's exports declare (NDI `Units:`, C3D POINT:UNITS). A file
/// declaring another unit is rejected; without an entry any known unit is read.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabUnits {
    /// Marker coordinates: mm, cm or m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<String>,
    /// Analog channels of the NDI exports: V or mV.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analog: Option<String>,
}

impl LabUnits {
    /// `Ok` when the lab declares no unit of this `kind` or declares `found` (any letter case);
    /// otherwise the sentence that says so.
    pub fn check(&self, kind: &str, found: &str) -> Result<()> {
        let declared = match kind {
            "markers" => &self.markers,
            _ => &self.analog,
        };
        match declared {
            Some(d) if !d.eq_ignore_ascii_case(found.trim()) => Err(Error::rejected(format!(
                "the file declares units '{}', but lab.toml [units] declares {kind} in {d}",
                found.trim()
            ))),
            _ => Ok(()),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lab {
    #[serde(default)]
    pub synthetic: bool,
    #[serde(default)]
    pub events: LabEvents,
    pub streams: Streams,
    pub axes: Axes,
    pub chair: Chair,
    /// landmark -> marker name in the 3D export.
    pub landmarks: BTreeMap<String, String>,
    pub plates: Vec<PlateDef>,
    #[serde(default)]
    pub units: LabUnits,
    /// The lab's own ranges of per-trial plausibility gates (quantity -> [min, max]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub plausibility: BTreeMap<String, [f64; 2]>,
}

fn axis_vector(text: &str) -> Option<Vector3<f64>> {
    let t = text.trim();
    let (sign, axis) = match t.as_bytes() {
        [b'+', a] => (1.0, *a),
        [b'-', a] => (-1.0, *a),
        [a] => (1.0, *a),
        _ => return None,
    };
    let mut v = Vector3::zeros();
    v[match axis.to_ascii_lowercase() {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return None,
    }] = sign;
    Some(v)
}

fn matrix3(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

impl Lab {
    /// Read and check a lab.toml.
    pub fn read(path: &Path) -> Result<Lab> {
        let text = super::text::read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parse and check lab.toml text; errors name the file (and the line where TOML gives one).
    pub fn parse(text: &str, path: &Path) -> Result<Lab> {
        let text = super::text::strip_bom(text);
        let lab: Lab = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
        lab.validate(path)?;
        Ok(lab)
    }

    fn validate(&self, path: &Path) -> Result<()> {
        let bad = |m: String| Err(Error::input(Location::file(path), m));
        if !(self.streams.markers_hz > 0.0 && self.streams.analog_hz > 0.0) {
            return bad("[streams]: expected positive rates in Hz".into());
        }
        self.sagittal_to_lab(path)?;
        crate::plausibility::gate("chair_height_m")?
            .check(self.chair.height_m)
            .or_else(|m| bad(format!("[chair] height_m: {m}")))?;
        if !(self.chair.mass_kg.is_finite() && self.chair.mass_kg >= 0.0) {
            return bad(format!(
                "[chair] mass_kg = {}: expected a mass of at least 0 kg",
                self.chair.mass_kg
            ));
        }
        self.validate_units_and_gates(path)?;
        for l in REQUIRED_LANDMARKS {
            if !self.landmarks.contains_key(l) {
                return bad(format!("[landmarks]: expected an entry for the required landmark {l}"));
            }
        }
        let mut by_marker: BTreeMap<&str, &str> = BTreeMap::new();
        for (landmark, marker) in &self.landmarks {
            if let Some(first) = by_marker.insert(marker, landmark) {
                return bad(format!(
                    "[landmarks]: {first} and {landmark} are both mapped to the marker '{marker}': expected one marker per landmark"
                ));
            }
        }
        for name in ["seat", "feet"] {
            if self.plate(name).is_none() {
                return bad(format!("[[plates]]: expected a plate named '{name}'"));
            }
        }
        let mut channels: BTreeMap<&str, &str> = BTreeMap::new();
        for p in &self.plates {
            for c in &p.channels {
                if let Some(first) = channels.insert(c, &p.name) {
                    let by = if first == p.name {
                        format!("twice by {first}")
                    } else {
                        format!("by both {first} and {}", p.name)
                    };
                    return bad(format!(
                        "[[plates]] analog channel '{c}' read {by}: expected one channel per load"
                    ));
                }
            }
            let numbers = p.origin_lab_m.iter().chain(p.rotation_plate_to_lab.iter().flatten());
            if numbers.into_iter().any(|v| !v.is_finite()) {
                return bad(format!(
                    "[[plates]] {}: origin_lab_m and rotation_plate_to_lab: expected finite numbers",
                    p.name
                ));
            }
            if !super::inner_path(&p.calibration) {
                return bad(format!(
                    "[[plates]] {} calibration = {:?}: expected a path inside the lab's folder (relative, without '..')",
                    p.name,
                    super::text::excerpt(&p.calibration)
                ));
            }
            let r = matrix3(&p.rotation_plate_to_lab);
            if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-9 || (r.determinant() - 1.0).abs() > 1e-9 {
                return bad(format!(
                    "plate '{}': rotation_plate_to_lab is not a proper rotation",
                    p.name
                ));
            }
            if p.c3d_platform == Some(0) {
                return bad(format!("plate '{}': c3d_platform counts from 1", p.name));
            }
            if p.reports != "action" {
                return bad(format!(
                    "plate '{}': reports = '{}', expected \"action\"",
                    p.name, p.reports
                ));
            }
        }
        Ok(())
    }

    fn validate_units_and_gates(&self, path: &Path) -> Result<()> {
        let bad = |m: String| Err(Error::input(Location::file(path), m));
        let units = [
            ("markers", &self.units.markers, &super::ndi::LENGTH_UNITS[..]),
            ("analog", &self.units.analog, &super::ndi::VOLTAGE_UNITS[..]),
        ];
        for (kind, declared, known) in units {
            if let Some(u) = declared.as_deref().filter(|u| !known.iter().any(|(k, _)| k == u)) {
                let names: Vec<&str> = known.iter().map(|(k, _)| *k).collect();
                return bad(format!(
                    "[units] {kind} = \"{u}\": expected one of {}",
                    names.join(", ")
                ));
            }
        }
        for (quantity, [lo, hi]) in &self.plausibility {
            let settable = crate::plausibility::gates()?.iter().filter(|g| g.set_in_lab);
            if !settable.clone().any(|g| &g.quantity == quantity) {
                let names: Vec<&str> = settable.map(|g| g.quantity.as_str()).collect();
                return bad(format!(
                    "[plausibility] {quantity}: expected one of the per-trial gates {}",
                    names.join(", ")
                ));
            }
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(format!(
                    "[plausibility] {quantity} = [{lo}, {hi}]: expected finite [min, max] with min < max"
                ));
            }
        }
        Ok(())
    }

    /// The plausibility gate of `quantity`, with the lab's own range where lab.toml sets one.
    pub fn gate(&self, quantity: &str) -> Result<crate::plausibility::Gate> {
        let g = crate::plausibility::gate(quantity)?;
        Ok(match self.plausibility.get(quantity) {
            Some(range) => g.with_range(*range, "lab.toml [plausibility]"),
            None => g.clone(),
        })
    }

    /// The plate named `name`.
    pub fn plate(&self, name: &str) -> Option<&PlateDef> {
        self.plates.iter().find(|p| p.name == name)
    }

    /// Matrix whose columns are the lab components of the sagittal X (anterior), Y (up), Z (right):
    /// v_lab = A v_sagittal. The axes must be distinct and right-handed (anterior × vertical = right).
    pub fn sagittal_to_lab(&self, path: &Path) -> Result<Matrix3<f64>> {
        let parse = |name: &str, t: &str| {
            axis_vector(t).ok_or_else(|| {
                Error::input(
                    Location::file(path),
                    format!("[axes] {name} = '{t}': expected one of +x -x +y -y +z -z"),
                )
            })
        };
        let a = parse("anterior", &self.axes.anterior)?;
        let v = parse("vertical", &self.axes.vertical)?;
        let l = parse("lateral", &self.axes.lateral)?;
        if (a.cross(&v) - l).norm() > 1e-12 {
            return Err(Error::input(
                Location::file(path),
                "[axes]: expected anterior x vertical = lateral (right-handed, lateral to the right)".to_string(),
            ));
        }
        Ok(Matrix3::from_columns(&[a, v, l]))
    }

    /// Serialise as TOML text.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Bug(format!("lab.toml serialisation: {e}")))
    }
}

impl PlateDef {
    /// Plate geometry for the load computations.
    pub fn geometry(&self) -> crate::signal::PlateGeometry {
        crate::signal::PlateGeometry {
            origin_lab_m: Vector3::from(self.origin_lab_m),
            rotation_plate_to_lab: matrix3(&self.rotation_plate_to_lab),
        }
    }
}

/// A TOML error at the line, column and key of the offending value. TOML reports a span; where it
/// covers a whole table (tables read into several structs report the table, not the value), the
/// value the message quotes is looked up inside that table.
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let at = e.span().map(|s| match toml_key_at(text, s.start) {
        Some(_) => s.start,
        None => quoted_value_in(text, table_body(text, s.clone()), e.message()).unwrap_or(s.start),
    });
    let (line, col) = at.map_or((0, 0), |at| {
        let before = &text[..at.min(text.len())];
        (
            before.matches('\n').count() + 1,
            before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1,
        )
    });
    let key = at
        .and_then(|at| toml_key_at(text, at))
        .map_or(String::new(), |k| format!("{k}: "));
    Error::input(Location::at(path, line, col), format!("{key}{}", e.message()))
}

/// `span` of TOML `text` widened, when it starts on a table's header, to the table's body (up to
/// the next header).
fn table_body(text: &str, span: std::ops::Range<usize>) -> std::ops::Range<usize> {
    let start = span.start.min(text.len());
    if !text.is_char_boundary(start) {
        return span;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    if !text[line_start..].trim_start().starts_with('[') {
        return span;
    }
    let body = text[start..].find('\n').map_or(text.len(), |i| start + i + 1);
    let end = text[body..].find("\n[").map_or(text.len(), |i| body + i + 1);
    start..end.max(span.end.min(text.len()))
}

/// The byte offset, inside `span` of TOML `text`, of the one `key = value` whose value is the one
/// serde's `message` quotes (`invalid type: string "ten", expected usize`); `None` when the message
/// quotes none or no single line holds it.
///
/// ```
/// let text = "[predict]\nmax_degree = \"ten\"  # highest\nsettle = 2\n";
/// let e = "invalid type: string \"ten\", expected usize";
/// let at = sts_lab::io::lab::quoted_value_in(text, 0..text.len(), e).unwrap();
/// assert_eq!(&text[at..at + 5], "\"ten\"");
/// ```
pub fn quoted_value_in(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<usize> {
    let quoted = message
        .strip_prefix("invalid type: ")
        .or(message.strip_prefix("invalid value: "))?;
    let literal = match quoted.split_once(' ')? {
        ("string", rest) => rest.rsplit_once(", expected")?.0,
        (_, rest) => rest.split('`').nth(1)?,
    };
    let span = span.start.min(text.len())..span.end.min(text.len());
    if span.start > span.end || !text.is_char_boundary(span.start) || !text.is_char_boundary(span.end) {
        return None;
    }
    let mut offset = span.start;
    let mut hits = Vec::new();
    for line in text[span].split_inclusive('\n') {
        if let Some((key, value)) = line.split_once('=') {
            if value.split(" #").next().unwrap_or("").trim() == literal {
                hits.push(offset + key.len() + 1 + value.len() - value.trim_start().len());
            }
        }
        offset += line.len();
    }
    (hits.len() == 1).then(|| hits[0])
}

/// The key (with its `[table]`) whose value starts on the line of byte `at` of TOML `text`, e.g.
/// `[streams] analog_hz`; `None` when that line holds no `key =`.
///
/// ```
/// let text = "[streams]\nmarkers_hz = 100.0\nanalog_hz = fast\n";
/// let at = text.find("fast").unwrap();
/// assert_eq!(sts_lab::io::lab::toml_key_at(text, at).as_deref(), Some("[streams] analog_hz"));
/// ```
pub fn toml_key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let key = line.split_once('=')?.0.trim();
    if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
        return None;
    }
    let table = text[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| {
            let close = if l.starts_with("[[") { "]]" } else { "]" };
            l.find(close).map_or(l, |i| &l[..i + close.len()]).to_string()
        });
    Some(table.map_or(key.to_string(), |t| format!("{t} {key}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAB: &str = include_str!("../../experiments/lab/lab.toml");

    #[test]
    fn default_lab_axis_map() {
        let lab = Lab::parse(LAB, Path::new("lab.toml")).unwrap();
        let a = lab.sagittal_to_lab(Path::new("lab.toml")).unwrap();
        // anterior = -y, vertical = +z, right = -x
        assert_eq!(a * Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, -1.0, 0.0));
        assert_eq!(a * Vector3::new(0.0, 0.0, 1.0), Vector3::new(-1.0, 0.0, 0.0));
    }

    #[test]
    fn bad_axes_and_missing_keys_are_errors() {
        let e = Lab::parse(
            &LAB.replace("lateral = \"-x\"", "lateral = \"+x\""),
            Path::new("lab.toml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("right-handed"), "{e}");
        let e = Lab::parse(&LAB.replace("analog_hz = 2048.0", ""), Path::new("lab.toml")).unwrap_err();
        assert!(e.to_string().contains("analog_hz"), "{e}");
        let e = Lab::parse(&LAB.replace("R_MM = \"R_MM\"", ""), Path::new("lab.toml")).unwrap_err();
        assert!(e.to_string().contains("R_MM"), "{e}");
    }
}
