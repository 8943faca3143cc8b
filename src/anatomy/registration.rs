//! Least-squares rigid registration (Kabsch / Arun et al. 1987, by SVD): the rotation R and translation
//! t that carry reference points p onto measured points q, minimising Σ |R p + t − q|².

use nalgebra::{Matrix3, Vector3};

/// A proper rigid transform: q = R p + t (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Rigid {
    /// Apply to a point.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
}

/// Why a registration failed.
#[derive(Debug, Clone, PartialEq)]
pub enum RegistrationError {
    /// Fewer than three point pairs, or the counts differ.
    TooFewPoints(usize),
    /// The reference or measured points are (nearly) collinear: the rotation about their line is
    /// undetermined. Holds the ratio of the second to the first singular value.
    Degenerate(f64),
}

/// Points whose second singular value is below this fraction of the first are collinear.
const COLLINEAR_RATIO: f64 = 1e-9;

/// Register `reference` onto `measured` (same order, at least three non-collinear pairs).
///
/// ```
/// use nalgebra::Vector3;
/// use sts_lab::anatomy::registration::register;
/// let p = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0)];
/// let q: Vec<_> = p.iter().map(|v| v + Vector3::new(1.0, 2.0, 3.0)).collect();
/// let r = register(&p, &q).unwrap();
/// assert!((r.translation - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
/// ```
pub fn register(reference: &[Vector3<f64>], measured: &[Vector3<f64>]) -> Result<Rigid, RegistrationError> {
    let n = reference.len();
    if n < 3 || measured.len() != n {
        return Err(RegistrationError::TooFewPoints(n.min(measured.len())));
    }
    let centroid = |v: &[Vector3<f64>]| v.iter().sum::<Vector3<f64>>() / n as f64;
    let (cp, cq) = (centroid(reference), centroid(measured));
    for set in [reference, measured] {
        let c = centroid(set);
        let spread = set
            .iter()
            .fold(Matrix3::zeros(), |m, v| m + (v - c) * (v - c).transpose());
        let sv = spread.singular_values();
        let mut s: Vec<f64> = sv.iter().copied().collect();
        s.sort_by(|a, b| b.total_cmp(a));
        let ratio = if s[0] > 0.0 { s[1] / s[0] } else { 0.0 };
        if ratio < COLLINEAR_RATIO {
            return Err(RegistrationError::Degenerate(ratio));
        }
    }
    let h = reference
        .iter()
        .zip(measured)
        .fold(Matrix3::zeros(), |m, (p, q)| m + (p - cp) * (q - cq).transpose());
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u.expect("u requested"), svd.v_t.expect("v_t requested"));
    let v = vt.transpose();
    // a reflection is turned into the nearest proper rotation
    let d = (v * u.transpose()).determinant().signum();
    let rotation = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    Ok(Rigid {
        rotation,
        translation: cq - rotation * cp,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// A known rotation (35° about a skew axis) and translation are recovered to 1e-12 from four
    /// pelvis-like landmarks.
    #[test]
    fn recovers_known_transform() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        let r = Rotation3::from_axis_angle(&axis, 35f64.to_radians()).into_inner();
        let t = Vector3::new(0.41, -0.12, 0.93);
        let p = [
            Vector3::new(0.0, 0.0, 0.128),
            Vector3::new(0.0, 0.0, -0.128),
            Vector3::new(-0.135, 0.0, 0.047),
            Vector3::new(-0.135, 0.0, -0.047),
        ];
        let q: Vec<Vector3<f64>> = p.iter().map(|v| r * v + t).collect();
        let g = register(&p, &q).unwrap();
        assert!((g.rotation - r).abs().max() < 1e-12);
        assert!((g.translation - t).norm() < 1e-12);
        assert!((g.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_sets_are_errors() {
        let line = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
        ];
        assert!(matches!(register(&line, &line), Err(RegistrationError::Degenerate(_))));
        assert!(matches!(
            register(&line[..2], &line[..2]),
            Err(RegistrationError::TooFewPoints(2))
        ));
    }
}
