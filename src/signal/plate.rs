//! AMTI force platforms: bridge volts <-> loads (docs/data-contract.md), loads about the transducer origin, the
//! plate-to-lab rotation and the centre of pressure.

use crate::error::{Error, Location, Result};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the 6x6 matrix of a calibration file is to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MatrixKind {
    /// Loads per output: F = C (uV/V); rows Fx Fy Fz Mx My Mz, columns the outputs.
    Calibration,
    /// Outputs per load: (uV/V) = S F; rows the outputs, columns Fx Fy Fz Mx My Mz.
    Sensitivity,
}

/// A platform's calibration file (`calibration/<serial>.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateCalibration {
    pub serial: String,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
    pub matrix_kind: MatrixKind,
    /// Exactly six rows of six numbers (a longer row or a seventh row is an error, not ignored).
    #[serde(deserialize_with = "six_by_six")]
    pub matrix: [[f64; 6]; 6],
    /// Amplifier gain per output (V/V), exactly six.
    #[serde(deserialize_with = "six")]
    pub gains: [f64; 6],
    /// Bridge excitation, V.
    pub excitation_v: f64,
    /// x0, y0, z0 as printed on the AMTI certificate (m; z0 < 0).
    pub origin_m: [f64; 3],
}

/// Exactly `N` numbers.
fn exactly<const N: usize, E: serde::de::Error>(v: Vec<f64>, what: &str) -> std::result::Result<[f64; N], E> {
    let n = v.len();
    v.try_into()
        .map_err(|_| E::custom(format!("{what}: expected {N} numbers, found {n}")))
}

fn six<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<[f64; 6], D::Error> {
    exactly(Vec::<f64>::deserialize(d)?, "gains")
}

fn six_by_six<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<[[f64; 6]; 6], D::Error> {
    let rows = Vec::<Vec<f64>>::deserialize(d)?;
    let n = rows.len();
    let rows: Vec<[f64; 6]> = rows
        .into_iter()
        .enumerate()
        .map(|(i, r)| exactly(r, &format!("matrix row {}", i + 1)))
        .collect::<std::result::Result<_, D::Error>>()?;
    rows.try_into()
        .map_err(|_| serde::de::Error::custom(format!("matrix: expected 6 rows, found {n}")))
}

/// Six loads in plate axes: Fx, Fy, Fz (N), Mx, My, Mz (N m) about the transducer origin.
pub type Loads = [f64; 6];

fn to_matrix(m: &[[f64; 6]; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}

impl PlateCalibration {
    /// The calibration matrix C (loads per uV/V); a singular sensitivity matrix is an error
    /// naming `file`.
    pub fn calibration_matrix(&self, file: &Path) -> Result<Matrix6<f64>> {
        self.matrix_as(MatrixKind::Calibration, file)
    }

    /// The sensitivity matrix S = C⁻¹ (uV/V per load).
    pub fn sensitivity_matrix(&self, file: &Path) -> Result<Matrix6<f64>> {
        self.matrix_as(MatrixKind::Sensitivity, file)
    }

    fn matrix_as(&self, kind: MatrixKind, file: &Path) -> Result<Matrix6<f64>> {
        let m = to_matrix(&self.matrix);
        if kind == self.matrix_kind {
            return Ok(m);
        }
        invertible(&m).then(|| m.try_inverse()).flatten().ok_or_else(|| {
            Error::input(
                Location::file(file),
                format!("{:?} matrix is singular", self.matrix_kind).to_lowercase(),
            )
        })
    }

    /// Check the numbers a file must have (positive gains and excitation, z0 < 0).
    pub fn validate(&self, file: &Path) -> Result<()> {
        let bad = |m: &str| Err(Error::input(Location::file(file), m.to_string()));
        if self.gains.iter().any(|g| !(g.is_finite() && *g > 0.0)) {
            return bad("gains: expected six positive numbers");
        }
        if !(self.excitation_v.is_finite() && self.excitation_v > 0.0) {
            return bad("excitation_v: expected a positive number of volts");
        }
        if self.origin_m[2].is_nan() || self.origin_m[2] >= 0.0 {
            return bad("origin_m: expected z0 < 0 as printed on the AMTI certificate");
        }
        if self.matrix.iter().flatten().any(|v| !v.is_finite()) {
            return bad("matrix: expected finite numbers");
        }
        if let Some(i) = (0..6).find(|&i| self.matrix[i][i] <= 0.0) {
            return bad(&format!(
                "matrix: row {} has the diagonal entry {}, expected a positive one (each output responds positively to its own load)",
                i + 1,
                self.matrix[i][i]
            ));
        }
        let singular = to_matrix(&self.matrix).singular_values();
        let condition = singular.max() / singular.min();
        crate::plausibility::gate("calibration_condition_number")?
            .check(condition)
            .or_else(|m| bad(&format!("matrix: {m}")))?;
        Ok(())
    }

    /// Volts per uV/V of each output: gain · excitation · 1e-6.
    fn volts_per_uvv(&self, i: usize) -> f64 {
        self.gains[i] * self.excitation_v * 1e-6
    }

    /// Loads (plate axes, about the transducer origin) from the six output volts: uV/V = V / gain /
    /// excitation · 1e6, then F = C (uV/V).
    ///
    /// ```
    /// use sts_lab::signal::{MatrixKind, PlateCalibration};
    /// let mut m = [[0.0; 6]; 6];
    /// for i in 0..6 { m[i][i] = 2.0; }
    /// let cal = PlateCalibration { serial: "X".into(), assumed: false, matrix_kind: MatrixKind::Calibration, matrix: m,
    ///     gains: [1000.0; 6], excitation_v: 10.0, origin_m: [0.0, 0.0, -0.04] };
    /// let c = cal.calibration_matrix(std::path::Path::new("x.toml")).unwrap();
    /// // 0.5 V / 1000 / 10 V * 1e6 = 50 uV/V -> 100 N
    /// assert!((cal.volts_to_loads(&c, [0.5; 6])[2] - 100.0).abs() < 1e-9);
    /// ```
    pub fn volts_to_loads(&self, c: &Matrix6<f64>, volts: [f64; 6]) -> Loads {
        let uvv = Vector6::from_fn(|i, _| volts[i] / self.volts_per_uvv(i));
        (c * uvv).into()
    }

    /// Output volts (noise-free) for the loads, through the sensitivity matrix `s`.
    pub fn loads_to_volts(&self, s: &Matrix6<f64>, loads: Loads) -> [f64; 6] {
        let uvv = s * Vector6::from(loads);
        std::array::from_fn(|i| uvv[i] * self.volts_per_uvv(i))
    }

    /// Transducer origin relative to the top-surface centre, plate axes (m): (x0, y0, −z0).
    pub fn transducer_origin_m(&self) -> Vector3<f64> {
        Vector3::new(self.origin_m[0], self.origin_m[1], -self.origin_m[2])
    }

    /// Centre of pressure in plate axes (m) from loads about the transducer origin (AMTI):
    /// COPx = (−My + Fx z0)/Fz + x0, COPy = (Mx + Fy z0)/Fz + y0; `None` when |Fz| < `min_fz_n`.
    pub fn cop_m(&self, l: &Loads, min_fz_n: f64) -> Option<[f64; 2]> {
        let [x0, y0, z0] = self.origin_m;
        (l[2].abs() >= min_fz_n).then(|| [(-l[4] + l[0] * z0) / l[2] + x0, (l[3] + l[1] * z0) / l[2] + y0])
    }
}

/// Whether a 6x6 matrix is safely invertible (condition estimate from the singular values).
fn invertible(m: &Matrix6<f64>) -> bool {
    let sv = m.singular_values();
    let (lo, hi) = (sv.min(), sv.max());
    hi > 0.0 && lo / hi > 1e-12
}

/// Where a plate sits in the lab: top-surface centre (m) and rotation (v_lab = R v_plate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateGeometry {
    pub origin_lab_m: Vector3<f64>,
    pub rotation_plate_to_lab: Matrix3<f64>,
}

impl PlateGeometry {
    /// Loads (plate axes, about the transducer origin `o`, m) of point forces applied to the plate,
    /// each `(point_lab_m, force_lab_n)` in the lab frame.
    pub fn loads_of(&self, o: &Vector3<f64>, forces: &[(Vector3<f64>, Vector3<f64>)]) -> Loads {
        let rt = self.rotation_plate_to_lab.transpose();
        let mut out = [0.0; 6];
        for (p, f) in forces {
            let fp = rt * f;
            let r = rt * (p - self.origin_lab_m) - o;
            let m = r.cross(&fp);
            for k in 0..3 {
                out[k] += fp[k];
                out[k + 3] += m[k];
            }
        }
        out
    }
}

impl PlateGeometry {
    /// The reaction on the subject in the sagittal frame — [F_X (N), F_Y (N), M_Z (N m) about the
    /// top-surface centre] — from action loads about the transducer origin `o` (plate axes, m), with
    /// `sagittal_to_lab` the lab components of the sagittal axes (v_lab = A v_sagittal).
    pub fn sagittal_reaction(&self, loads: &Loads, o: &Vector3<f64>, sagittal_to_lab: &Matrix3<f64>) -> [f64; 3] {
        let f = Vector3::new(loads[0], loads[1], loads[2]);
        let m_centre = Vector3::new(loads[3], loads[4], loads[5]) + o.cross(&f);
        let to_sag = sagittal_to_lab.transpose() * self.rotation_plate_to_lab;
        let (fr, mr) = (-(to_sag * f), -(to_sag * m_centre));
        [fr[0], fr[1], mr[2]]
    }

    /// Sagittal X (anterior, m) of a centre of pressure given in plate axes.
    pub fn cop_sagittal_x(&self, cop_plate: [f64; 2], sagittal_to_lab: &Matrix3<f64>) -> f64 {
        let lab = self.origin_lab_m + self.rotation_plate_to_lab * Vector3::new(cop_plate[0], cop_plate[1], 0.0);
        (sagittal_to_lab.transpose() * lab)[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(kind: MatrixKind, m: [[f64; 6]; 6]) -> PlateCalibration {
        PlateCalibration {
            serial: "T".into(),
            assumed: false,
            matrix_kind: kind,
            matrix: m,
            gains: [4000.0; 6],
            excitation_v: 10.0,
            origin_m: [0.001, -0.002, -0.04],
        }
    }

    /// Hand-computed round trip: a diagonal sensitivity of 0.5 uV/V per N; 100 N on Fz gives
    /// 50 uV/V = 50e-6 · 10 V · 4000 = 2.0 V; back through C = S⁻¹ gives 100 N.
    #[test]
    fn volts_loads_round_trip_by_hand() {
        let mut s = [[0.0; 6]; 6];
        for (i, row) in s.iter_mut().enumerate() {
            row[i] = 0.5;
        }
        s[0][1] = 0.01; // a little cross-talk
        let c = cal(MatrixKind::Sensitivity, s);
        let p = Path::new("t.toml");
        let v = c.loads_to_volts(&c.sensitivity_matrix(p).unwrap(), [0.0, 0.0, 100.0, 0.0, 0.0, 0.0]);
        assert!((v[2] - 2.0).abs() < 1e-12);
        assert!(v[0].abs() < 1e-12);
        let v2 = c.loads_to_volts(&c.sensitivity_matrix(p).unwrap(), [0.0, 100.0, 0.0, 0.0, 0.0, 0.0]);
        // output 0 sees 0.01 uV/V per N of Fy: 1 uV/V = 0.04 V
        assert!((v2[0] - 0.04).abs() < 1e-12);
        let l = c.volts_to_loads(&c.calibration_matrix(p).unwrap(), v2);
        assert!((l[1] - 100.0).abs() < 1e-9 && l[0].abs() < 1e-9);
    }

    #[test]
    fn singular_sensitivity_is_an_error() {
        let mut s = [[0.0; 6]; 6];
        for (i, row) in s.iter_mut().enumerate().take(5) {
            row[i] = 1.0;
        }
        let c = cal(MatrixKind::Sensitivity, s);
        let e = c.calibration_matrix(Path::new("bad.toml")).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("singular"), "{e}");
    }

    /// Worked by hand on the default lab's feet plate (plate y = lab −y = anterior, plate z down): a
    /// 700 N downward push 0.1 m anterior of the top-surface centre. About the transducer origin
    /// o = (0.0004, −0.0006, 0.0414): M = (p − o) × F = (70.42, 0.28, 0) N m. The reaction on the subject
    /// is F_X = 0, F_Y = +700 N, M_Z = 0.1 · 700 = 70 N m, and the COP is 0.1 m anterior of the centre.
    #[test]
    fn static_load_on_the_feet_plate() {
        let lab = crate::io::Lab::parse(include_str!("../../experiments/lab/lab.toml"), Path::new("lab.toml")).unwrap();
        let a = lab.sagittal_to_lab(Path::new("lab.toml")).unwrap();
        let g = lab.plate("feet").unwrap().geometry();
        let loads = [0.0, 0.0, 700.0, 70.42, 0.28, 0.0];
        let o = Vector3::new(0.0004, -0.0006, 0.0414);
        let r = g.sagittal_reaction(&loads, &o, &a);
        assert!(
            r[0].abs() < 1e-12 && (r[1] - 700.0).abs() < 1e-12 && (r[2] - 70.0).abs() < 1e-9,
            "{r:?}"
        );
        let mut cal = cal(MatrixKind::Calibration, [[0.0; 6]; 6]);
        cal.origin_m = [0.0004, -0.0006, -0.0414];
        let cop = cal.cop_m(&loads, 20.0).unwrap();
        let centre_x = (a.transpose() * g.origin_lab_m)[0];
        assert!((g.cop_sagittal_x(cop, &a) - (centre_x + 0.1)).abs() < 1e-12);
    }

    /// Worked by hand on the default lab's seat plate (plate x = lab +y = posterior, plate y = lab +x,
    /// plate z down): a 400 N downward push 0.05 m anterior of the centre, i.e. at plate (−0.05, 0, 0).
    /// About o = (0.0002, 0.0009, 0.0409): M = (p − o) × F = (−0.36, 20.08, 0) N m. Reaction on the
    /// subject: F_X = 0, F_Y = 400 N, M_Z = 0.05 · 400 = 20 N m; COP 0.05 m anterior of the centre.
    #[test]
    fn static_load_on_the_seat_plate() {
        let lab = crate::io::Lab::parse(include_str!("../../experiments/lab/lab.toml"), Path::new("lab.toml")).unwrap();
        let a = lab.sagittal_to_lab(Path::new("lab.toml")).unwrap();
        let g = lab.plate("seat").unwrap().geometry();
        let loads = [0.0, 0.0, 400.0, -0.36, 20.08, 0.0];
        let r = g.sagittal_reaction(&loads, &Vector3::new(0.0002, 0.0009, 0.0409), &a);
        assert!(
            r[0].abs() < 1e-12 && (r[1] - 400.0).abs() < 1e-12 && (r[2] - 20.0).abs() < 1e-9,
            "{r:?}"
        );
        let mut cal = cal(MatrixKind::Calibration, [[0.0; 6]; 6]);
        cal.origin_m = [0.0002, 0.0009, -0.0409];
        let cop = cal.cop_m(&loads, 20.0).unwrap();
        let centre_x = (a.transpose() * g.origin_lab_m)[0];
        assert!((g.cop_sagittal_x(cop, &a) - (centre_x + 0.05)).abs() < 1e-12);
    }

    /// A 500 N vertical push at plate point (0.1, -0.05, 0): the AMTI COP formulas return the point.
    #[test]
    fn cop_of_a_point_load() {
        let c = cal(MatrixKind::Calibration, [[0.0; 6]; 6]);
        let g = PlateGeometry {
            origin_lab_m: Vector3::zeros(),
            rotation_plate_to_lab: Matrix3::identity(),
        };
        let l = g.loads_of(
            &c.transducer_origin_m(),
            &[(Vector3::new(0.1, -0.05, 0.0), Vector3::new(20.0, 0.0, 500.0))],
        );
        // by hand: r = p - o = (0.099, -0.048, -0.04); M = r x F
        assert!((l[3] - (-0.048 * 500.0)).abs() < 1e-12);
        assert!((l[4] - (-0.04 * 20.0 - 0.099 * 500.0)).abs() < 1e-12);
        assert!((l[5] - (0.048 * 20.0)).abs() < 1e-12);
        let cop = c.cop_m(&l, 10.0).unwrap();
        assert!((cop[0] - 0.1).abs() < 1e-12 && (cop[1] + 0.05).abs() < 1e-12);
        assert!(c.cop_m(&[0.0; 6], 10.0).is_none());
    }
}
