//! C3D trials (markers, analog channels and FORCE_PLATFORM parameters in one binary file), read
//! through the `c3dio` crate. Markers come out as an [`NdiTable`] with `<label> x|y|z` columns, so
//! that the landmark map of lab.toml applies as to an NDI export; a point with a negative residual
//! is missing. Force platforms of type 2 (six load channels) and type 4 (six channels and a 6x6
//! CAL_MATRIX) are supported; their geometry comes from CORNERS and ORIGIN (C3D standard: corner 1
//! in the plate's +x+y quadrant, then −x+y, −x−y, +x−y; ORIGIN the top-surface centre relative
//! to the transducer origin, plate axes; moments in N × the point unit).

use super::ndi::{NdiTable, LENGTH_UNITS};
use crate::error::{Error, Location, Result};
use crate::signal::{Loads, PlateGeometry};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use std::path::Path;

/// One analog channel: its label, its ANALOG:UNITS entry and its samples (scaled, offset removed).
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    pub label: String,
    pub units: String,
    pub samples: Vec<f64>,
}

/// A force platform of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// FORCE_PLATFORM:TYPE (2 or 4).
    pub plate_type: u8,
    /// 0-based indices of its six analog channels (FORCE_PLATFORM:CHANNEL).
    pub channels: [usize; 6],
    /// Type 4: loads per channel unit (N and N × point unit), as the file gives it.
    pub cal_matrix: Option<Matrix6<f64>>,
    /// Top-surface centre and plate axes in the lab, from CORNERS.
    pub geometry: PlateGeometry,
    /// The transducer origin relative to the top-surface centre, plate axes, m (−ORIGIN).
    pub transducer_origin_m: Vector3<f64>,
}

/// A C3D trial.
#[derive(Debug, Clone)]
pub struct C3dTrial {
    pub markers: NdiTable,
    pub analog_hz: f64,
    pub analog: Vec<AnalogChannel>,
    pub platforms: Vec<Platform>,
    /// Metres per point unit (POINT:UNITS).
    pub metres_per_point_unit: f64,
}

impl C3dTrial {
    /// Read a C3D file. A file that is not a readable C3D is an error naming it.
    pub fn read(path: &Path) -> Result<C3dTrial> {
        Self::parse(
            &crate::io::text::read_input(path, crate::io::text::MAX_INPUT_BYTES)?,
            path,
        )
    }

    /// Parse C3D bytes read from `path` (named in errors). The parser is guarded: whatever the bytes,
    /// the outcome is a trial or an error.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<C3dTrial> {
        let bad = |m: String| Error::input(Location::file(path), m);
        analog_layout_fits(bytes).map_err(|m| bad(format!("not a readable C3D file: {m}")))?;
        let kept = keep_cal_matrix(bytes);
        let c3d = guarded(|| c3dio::C3d::from_bytes(&kept).map_err(|e| e.to_string()))
            .ok_or_else(|| bad("not a readable C3D file: its blocks do not fit together".into()))?
            .map_err(|e| bad(format!("not a readable C3D file: {e}")))?;
        // a C3D string is padded to its dimension, with spaces or NULs
        let units: String = c3d
            .points
            .units
            .iter()
            .collect::<String>()
            .trim_matches(|c: char| c.is_whitespace() || c == '\0')
            .to_string();
        let metres_per_point_unit = LENGTH_UNITS
            .iter()
            .find(|(u, _)| u.eq_ignore_ascii_case(&units))
            .map(|&(_, f)| f)
            .ok_or_else(|| {
                bad(format!(
                    "POINT:UNITS: expected mm, cm or m, found '{}'",
                    crate::io::text::excerpt(&units)
                ))
            })?;
        let markers = markers(&c3d, &units, path)?;
        let analog = analog_channels(&c3d);
        let matrices = cal_matrices(&c3d);
        let fp = &c3d.forces.force_platforms;
        let platforms = fp
            .iter()
            .enumerate()
            .map(|(k, p)| {
                // one matrix per platform, or (as some writers do) one per type-4 platform
                let type4_before = fp[..k]
                    .iter()
                    .filter(|q| q.plate_type == c3dio::ForcePlatformType::Type4)
                    .count();
                let m = matrices.get(if matrices.len() == fp.len() { k } else { type4_before });
                platform(p, m.copied(), k, analog.len(), metres_per_point_unit, path)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(C3dTrial {
            markers,
            analog_hz: f64::from(c3d.analog.rate),
            analog,
            platforms,
            metres_per_point_unit,
        })
    }

    /// The analog channel labelled `label` (trimmed, case-sensitive).
    pub fn channel(&self, label: &str) -> Option<&AnalogChannel> {
        self.analog.iter().find(|c| c.label == label)
    }

    /// Per-sample loads of platform `k` (0-based) in plate axes about the transducer origin (N, N m):
    /// type 2 takes the channels as loads in their ANALOG:UNITS; type 4 multiplies them by CAL_MATRIX
    /// (moments in N × the point unit).
    pub fn platform_loads(&self, k: usize, path: &Path) -> Result<Vec<Loads>> {
        let bad = |m: String| Error::input(Location::file(path), m);
        let p = self.platforms.get(k).ok_or_else(|| {
            bad(format!(
                "FORCE_PLATFORM {}: the file has {} platforms",
                k + 1,
                self.platforms.len()
            ))
        })?;
        let ch: Vec<&AnalogChannel> = p.channels.iter().map(|&i| &self.analog[i]).collect();
        let factors: [f64; 6] = match p.cal_matrix {
            Some(_) => {
                let m = self.metres_per_point_unit;
                [1.0, 1.0, 1.0, m, m, m]
            }
            None => {
                let mut f = [0.0; 6];
                for (i, c) in ch.iter().enumerate() {
                    f[i] = load_unit(&c.units, i >= 3).ok_or_else(|| {
                        bad(format!(
                            "platform {} channel '{}': ANALOG:UNITS '{}', expected {}",
                            k + 1,
                            c.label,
                            c.units,
                            if i < 3 { "N" } else { "Nmm or Nm" }
                        ))
                    })?;
                }
                f
            }
        };
        let n = ch[0].samples.len();
        Ok((0..n)
            .map(|s| {
                let v = Vector6::from_fn(|i, _| ch[i].samples[s]);
                let l = p.cal_matrix.map_or(v, |c| c * v);
                std::array::from_fn(|i| l[i] * factors[i])
            })
            .collect())
    }
}

/// The name FORCE_PLATFORM:CAL_MATRIX is given before c3dio parses the file. c3dio 0.8 loses every
/// calibration matrix (its `get_cal_matrix_vector` appends them after one `None` per platform), so
/// the parameter is renamed in a copy of the bytes; c3dio then leaves it among the parameters.
const CAL_MATRIX_KEPT: &str = "CAL_MATRIZ";

/// `bytes` with FORCE_PLATFORM:CAL_MATRIX renamed [`CAL_MATRIX_KEPT`] in the parameter section
/// (a parameter record starts with its name length, ±10 here, and its group id).
fn keep_cal_matrix(bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let start = 512 * (usize::from(b.first().copied().unwrap_or(1)).max(1) - 1);
    let blocks = usize::from(b.get(start + 2).copied().unwrap_or(0));
    let end = (start + 512 * blocks).min(b.len());
    let name = b"CAL_MATRIX";
    let mut i = start + 2;
    while i + name.len() <= end {
        if &b[i..i + name.len()] == name && (b[i - 2] as i8).unsigned_abs() == 10 {
            b[i..i + name.len()].copy_from_slice(CAL_MATRIX_KEPT.as_bytes());
        }
        i += 1;
    }
    b
}

/// The header's analog layout agrees with ANALOG:USED: its analog samples per frame (word 3) are
/// the channels used times the samples per channel per frame (word 10). The parser sizes its analog
/// table from word 10 and ANALOG:USED before it checks them against word 3, so a header that claims
/// more samples than the file holds would have it allocate gigabytes; such a file is refused first.
fn analog_layout_fits(bytes: &[u8]) -> std::result::Result<(), String> {
    let Some(p) = Parameters::of(bytes) else {
        return Ok(()); // no parameter section: the parser says what is wrong
    };
    let (per_frame, per_channel) = (p.u16_at(4), p.u16_at(18));
    let used = p.int("ANALOG", "USED").unwrap_or(0);
    let (Some(per_frame), Some(per_channel)) = (per_frame, per_channel) else {
        return Err("the header is shorter than 512 bytes".into());
    };
    if per_channel > 0 && used > 0 && usize::from(per_frame) != used * usize::from(per_channel) {
        return Err(format!(
            "the header's {per_frame} analog samples per frame are not ANALOG:USED {used} × {per_channel} samples per channel per frame"
        ));
    }
    Ok(())
}

/// A C3D file's parameter section, read only as far as the analog layout check needs.
struct Parameters<'a> {
    bytes: &'a [u8],
    /// First byte of the parameter section.
    start: usize,
    /// MIPS (processor type 86) stores its words big-endian; Intel and DEC little-endian.
    big_endian: bool,
}

impl<'a> Parameters<'a> {
    fn of(bytes: &'a [u8]) -> Option<Parameters<'a>> {
        let start = 512 * (usize::from(*bytes.first()?).max(1) - 1);
        let processor = *bytes.get(start + 3)?;
        Some(Parameters {
            bytes,
            start,
            big_endian: processor == 86,
        })
    }

    fn u16_at(&self, at: usize) -> Option<u16> {
        let b = [*self.bytes.get(at)?, *self.bytes.get(at + 1)?];
        Some(if self.big_endian {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        })
    }

    /// The first value of the integer parameter `group:name` (at most 10 000 records are read).
    fn int(&self, group: &str, name: &str) -> Option<usize> {
        let mut at = self.start + 4;
        let mut group_id = None;
        let mut candidates = Vec::new();
        for _ in 0..10_000 {
            let len = usize::from((*self.bytes.get(at)? as i8).unsigned_abs());
            let id = *self.bytes.get(at + 1)? as i8;
            let number = id.unsigned_abs();
            let Some(label) = self.bytes.get(at + 2..at + 2 + len).filter(|_| len > 0) else {
                break;
            };
            let next = at + 2 + len;
            if id < 0 && label.eq_ignore_ascii_case(group.as_bytes()) {
                group_id = Some(number);
            } else if id > 0 && label.eq_ignore_ascii_case(name.as_bytes()) {
                candidates.push((number, next + 2));
            }
            match self.u16_at(next).map(usize::from) {
                Some(offset) if offset > 0 => at = next + offset,
                _ => break,
            }
        }
        let g = group_id?;
        let (_, data) = candidates.into_iter().find(|(id, _)| *id == g)?;
        self.first_int(data)
    }

    /// The first value of the parameter whose type byte is at `at`: its type, dimensions, data.
    fn first_int(&self, at: usize) -> Option<usize> {
        let kind = *self.bytes.get(at)? as i8;
        let dims = usize::from(*self.bytes.get(at + 1)?);
        let data = at + 2 + dims;
        match kind {
            1 => self.bytes.get(data).map(|b| usize::from(*b)),
            2 => self.u16_at(data).map(usize::from),
            _ => None,
        }
    }
}

/// The 6x6 calibration matrices of FORCE_PLATFORM:CAL_MATRIX (Fortran order: loads row r, channel
/// column c at r + 6 c), in file order.
fn cal_matrices(c3d: &c3dio::C3d) -> Vec<Matrix6<f64>> {
    let Some(p) = c3d.parameters.get("FORCE_PLATFORM", CAL_MATRIX_KEPT) else {
        return Vec::new();
    };
    let c3dio::ParameterData::Float(data) = &p.data else {
        return Vec::new();
    };
    data.chunks_exact(36)
        .map(|m| Matrix6::from_fn(|r, c| f64::from(m[r + 6 * c])))
        .collect()
}

/// Run the C3D parser, turning a panic inside it into `None` (and keeping its message off stderr).
fn guarded<T>(f: impl FnOnce() -> T) -> Option<T> {
    thread_local!(static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) });
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(|q| q.get()) {
                previous(info)
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).ok();
    QUIET.with(|q| q.set(false));
    out
}

/// Factor of a load channel's unit to N or N m.
fn load_unit(units: &str, moment: bool) -> Option<f64> {
    let u: String = units.chars().filter(|c| !matches!(c, ' ' | '.' | '*' | '·')).collect();
    match (moment, u.as_str()) {
        (false, "N") => Some(1.0),
        (true, "Nmm") => Some(1e-3),
        (true, "Nm") => Some(1.0),
        _ => None,
    }
}

fn markers(c3d: &c3dio::C3d, units: &str, path: &Path) -> Result<NdiTable> {
    let grid = &c3d.points.points;
    let (frames, points) = (grid.rows(), grid.cols());
    // c3dio reads as many frames as the data holds; the header's count is what was written
    let header_frames = usize::from(c3d.points.last_frame).saturating_sub(usize::from(c3d.points.first_frame)) + 1;
    if frames < header_frames {
        return Err(Error::input(
            Location::file(path),
            format!("truncated C3D: the header gives {header_frames} frames, the data holds {frames}"),
        ));
    }
    let labels: Vec<String> = (0..points)
        .map(|j| {
            c3d.points
                .labels
                .get(j)
                .map_or(format!("POINT{}", j + 1), |l| l.trim().to_string())
        })
        .collect();
    let mut columns = Vec::with_capacity(3 * points);
    let mut data = vec![Vec::with_capacity(frames); 3 * points];
    for (j, label) in labels.iter().enumerate() {
        for axis in ["x", "y", "z"] {
            columns.push(format!("{label} {axis}"));
        }
        for k in 0..frames {
            let p = &grid[(k, j)];
            for a in 0..3 {
                data[3 * j + a].push(if p.residual < 0.0 {
                    f64::NAN
                } else {
                    f64::from(p.point[a])
                });
            }
        }
    }
    let rate = f64::from(c3d.points.frame_rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::input(
            Location::file(path),
            format!("POINT:RATE: expected a positive rate, found {rate}"),
        ));
    }
    Ok(NdiTable {
        frequency_hz: rate,
        units: units.to_string(),
        lines: Default::default(),
        columns,
        data,
    })
}

fn analog_channels(c3d: &c3dio::C3d) -> Vec<AnalogChannel> {
    let a = &c3d.analog;
    (0..a.analog.cols())
        .map(|j| AnalogChannel {
            label: a
                .labels
                .get(j)
                .map_or(format!("ANALOG{}", j + 1), |l| l.trim().to_string()),
            units: a.units.get(j).map_or(String::new(), |u| u.trim().to_string()),
            samples: a.analog.iter_col(j).copied().collect(),
        })
        .collect()
}

fn platform(
    p: &c3dio::ForcePlatform,
    cal: Option<Matrix6<f64>>,
    k: usize,
    channels: usize,
    metres: f64,
    path: &Path,
) -> Result<Platform> {
    let bad = |m: String| Error::input(Location::file(path), format!("FORCE_PLATFORM {}: {m}", k + 1));
    let plate_type = match p.plate_type {
        c3dio::ForcePlatformType::Type2 => 2,
        c3dio::ForcePlatformType::Type4 => 4,
        ref t => return Err(bad(format!("type {t:?} is not supported (expected 2 or 4)"))),
    };
    let mut idx = [0usize; 6];
    for (i, &c) in p.channels.iter().take(6).enumerate() {
        idx[i] = usize::from(c)
            .checked_sub(1)
            .filter(|&c| c < channels)
            .ok_or_else(|| bad(format!("CHANNEL {c}: expected 1..={channels}")))?;
    }
    let cal_matrix = match plate_type {
        4 => Some(cal.ok_or_else(|| bad("type 4 without CAL_MATRIX".into()))?),
        _ => None,
    };
    let corners: Vec<Vector3<f64>> = (0..4)
        .map(|i| Vector3::from_fn(|a, _| f64::from(p.corners[i][a]) * metres))
        .collect();
    let geometry = corners_geometry(&corners).ok_or_else(|| bad("CORNERS do not span a plate".into()))?;
    Ok(Platform {
        plate_type,
        channels: idx,
        cal_matrix,
        geometry,
        transducer_origin_m: -Vector3::from_fn(|a, _| f64::from(p.origin[a]) * metres),
    })
}

/// Plate geometry from its four corners (lab frame, m) in C3D order.
///
/// ```
/// use nalgebra::Vector3;
/// let c = [[0.2, 0.3, 0.0], [-0.2, 0.3, 0.0], [-0.2, -0.3, 0.0], [0.2, -0.3, 0.0]].map(Vector3::from);
/// let g = sts_lab::io::c3d::corners_geometry(&c).unwrap();
/// assert_eq!(g.origin_lab_m, Vector3::zeros());
/// assert!((g.rotation_plate_to_lab.column(2) - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
/// ```
pub fn corners_geometry(c: &[Vector3<f64>]) -> Option<PlateGeometry> {
    let [c1, c2, c3, c4] = [c.first()?, c.get(1)?, c.get(2)?, c.get(3)?];
    let centre = (c1 + c2 + c3 + c4) / 4.0;
    let x = ((c1 + c4) - (c2 + c3)).try_normalize(1e-9)?;
    let y_raw = (c1 + c2) - (c3 + c4);
    let y = (y_raw - x * x.dot(&y_raw)).try_normalize(1e-9)?;
    let z = x.cross(&y);
    centre.iter().all(|v| v.is_finite()).then_some(PlateGeometry {
        origin_lab_m: centre,
        rotation_plate_to_lab: Matrix3::from_columns(&[x, y, z]),
    })
}
