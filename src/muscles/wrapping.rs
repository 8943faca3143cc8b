//! A muscle path over a frictionless cylinder of infinite length (Appendix D): the shortest path
//! from the point before the cylinder to the point after it, tangent line + helical arc + tangent
//! line, or the straight line when the path does not touch the cylinder.
//!
//! Looking down the axis, the arrival and departure points are where the tangents from the two
//! attachment points touch the circle (eqs D.4-D.8: x = r²/base, y = ±√(r² − x²) in each point's own
//! frame); the arc angle θ between them is measured in the sense of the wrap with `atan2`, which avoids
//! the small-angle trouble eqs D.9-D.10 work around; the path wraps when θ > 0 (the departure point
//! lies beyond the arrival point in the sense of the wrap, the thesis' x_b < x_a), otherwise it is
//! straight. The muscle stays on the side of its sense: when the straight line would pass the
//! other side of the axis, the path wraps the long way round. Unrolled, the cylinder's surface is a plane, so the axial coordinates of the contact
//! points follow by similar triangles (eqs D.11-D.12) and the length is √(L_2D² + Δz²).

use crate::numeric::{norm, Real};
use nalgebra::Vector3;

/// A cylinder: a point on its axis, the axis direction (any length), m, and the radius, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder<T: Real = f64> {
    pub centre_m: Vector3<T>,
    pub axis: Vector3<T>,
    pub radius_m: f64,
}

/// The path between two points around a cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wrap<T: Real = f64> {
    /// No contact: the straight line, its length, m.
    Straight { length_m: T },
    /// Contact: arrival and departure points (m) and the whole length P -> arrival -> arc ->
    /// departure -> S, m.
    Arc {
        arrival_m: Vector3<T>,
        departure_m: Vector3<T>,
        arc_rad: T,
        length_m: T,
    },
}

impl<T: Real> Wrap<T> {
    /// Length of the path, m.
    pub fn length_m(&self) -> T {
        match self {
            Wrap::Straight { length_m } | Wrap::Arc { length_m, .. } => *length_m,
        }
    }
}

/// Which way round the axis a path travels from its proximal to its distal point: +1
/// counter-clockwise looking down the axis (from its tip), −1 clockwise.
pub fn sense(p: Vector3<f64>, s: Vector3<f64>, c: &Cylinder) -> f64 {
    let z = c.axis.normalize();
    let cross = (p - c.centre_m).cross(&(s - c.centre_m));
    if z.dot(&cross) >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// The path from `p` to `s` (m, any common frame) around `c`, travelling round the axis in `sense`
/// (+1 or −1, see [`sense`]). A point inside the cylinder cannot wrap: straight line. For any
/// [`Real`]: with dual numbers the length carries its derivatives (the branch, straight or wrapped,
/// is the one of the values).
///
/// ```
/// use nalgebra::Vector3;
/// use sts_lab::muscles::wrapping::{wrap, Cylinder};
/// let c = Cylinder { centre_m: Vector3::zeros(), axis: Vector3::z(), radius_m: 0.01 };
/// // far from the cylinder on the same side: straight
/// let w = wrap(Vector3::new(0.05, 0.02, 0.0), Vector3::new(-0.05, 0.02, 0.0), &c, 1.0);
/// assert!((w.length_m() - 0.1).abs() < 1e-12);
/// ```
pub fn wrap<T: Real>(p: Vector3<T>, s: Vector3<T>, c: &Cylinder<T>, sense: f64) -> Wrap<T> {
    let straight = Wrap::Straight {
        length_m: norm(&(s - p)),
    };
    let r = c.radius_m;
    let z = c.axis / norm(&c.axis); // eq D.1
    let (rel_p, rel_s) = (p - c.centre_m, s - c.centre_m);
    let (z_p, z_d) = (z.dot(&rel_p), z.dot(&rel_s));
    let (p2, s2) = (rel_p - z * z_p, rel_s - z * z_d);
    let (base_a, base_b) = (norm(&p2), norm(&s2));
    if base_a <= r || base_b <= r {
        return straight;
    }
    // the proximal point's frame: x toward the point, y = z × x (eqs D.2-D.3 up to the sign the
    // sense takes care of)
    let e1 = p2 / base_a;
    let e2 = z.cross(&e1);
    let beta = s2.dot(&e2).atan2(s2.dot(&e1));
    let (a0, b0) = ((T::from(r) / base_a).acos(), (T::from(r) / base_b).acos()); // eqs D.7: cos = x / r = r / base
                                                                                 // the angle from P round to S in the sense of the wrap, 0-2π: beyond π the straight line passes
                                                                                 // the wrong side, and the path wraps the long way round to stay on its side
    let turned = beta * sense;
    let travel = turned - (turned.re() / std::f64::consts::TAU).floor() * std::f64::consts::TAU;
    let arc = travel - a0 - b0;
    if arc <= 0.0 {
        return straight;
    }
    let (alpha_a, alpha_b) = (a0 * sense, (a0 + arc) * sense);
    let tangent = |base: T| (base * base - r * r).sqrt(); // eq D.5
    let (t_a, t_b) = (tangent(base_a), tangent(base_b));
    let l2 = t_a + arc * r + t_b;
    let z_a = z_p + (z_d - z_p) * t_a / l2; // eq D.11
    let z_b = z_p + (z_d - z_p) * (t_a + arc * r) / l2; // eq D.12
    let on_circle = |angle: T, axial: T| {
        let (sin, cos) = angle.sin_cos();
        c.centre_m + (e1 * cos + e2 * sin) * T::from(r) + z * axial
    };
    let dz = z_d - z_p;
    Wrap::Arc {
        arrival_m: on_circle(alpha_a, z_a),
        departure_m: on_circle(alpha_b, z_b),
        arc_rad: arc,
        length_m: (l2 * l2 + dz * dz).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Cylinder {
        Cylinder {
            centre_m: Vector3::zeros(),
            axis: Vector3::z(),
            radius_m: 1.0,
        }
    }

    fn at_angle(deg: f64, radius: f64, z: f64) -> Vector3<f64> {
        let a = deg.to_radians();
        Vector3::new(radius * a.cos(), radius * a.sin(), z)
    }

    /// The chord between points 2 from the axis at 0° and 90° passes √2 from the axis: no contact.
    #[test]
    fn no_contact_is_straight() {
        let (p, s) = (at_angle(0.0, 2.0, 0.0), at_angle(90.0, 2.0, 0.0));
        let Wrap::Straight { length_m } = wrap(p, s, &unit(), 1.0) else {
            panic!("should not wrap")
        };
        assert!((length_m - 8f64.sqrt()).abs() < 1e-12);
    }

    /// Planar, worked by hand: points 2 from the axis at 0° and 150°, radius 1. Each tangent makes
    /// acos(1/2) = 60° at the axis and has length √3, so the arc is 150° − 2·60° = 30°:
    /// length 2√3 + π/6. With the distal point 1 higher, √((2√3 + π/6)² + 1).
    #[test]
    fn planar_case_by_hand() {
        let (p, s) = (at_angle(0.0, 2.0, 0.0), at_angle(150.0, 2.0, 0.0));
        let expected = 2.0 * 3f64.sqrt() + std::f64::consts::PI / 6.0;
        let Wrap::Arc {
            arrival_m,
            departure_m,
            arc_rad,
            length_m,
        } = wrap(p, s, &unit(), 1.0)
        else {
            panic!("should wrap")
        };
        assert!((length_m - expected).abs() < 1e-12);
        assert!((arc_rad - 30f64.to_radians()).abs() < 1e-12);
        assert!((arrival_m - at_angle(60.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((departure_m - at_angle(90.0, 1.0, 0.0)).norm() < 1e-12);
        // tangency: the free segments are perpendicular to the radius at contact
        assert!((arrival_m - p).dot(&arrival_m).abs() < 1e-12);
        let lifted = wrap(p, at_angle(150.0, 2.0, 1.0), &unit(), 1.0);
        assert!((lifted.length_m() - expected.hypot(1.0)).abs() < 1e-12);
        // the other sense keeps the path on the other side: the long way round, 210° − 120° = 90°
        let long = wrap(p, s, &unit(), -1.0);
        assert!((long.length_m() - (2.0 * 3f64.sqrt() + std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        assert_eq!(sense(p, s, &unit()), 1.0);
    }

    /// Length and its derivative continuous as the distal point moves through the onset of
    /// wrapping (at 120° the chord is tangent): left and right difference quotients agree.
    #[test]
    fn continuous_at_onset() {
        let length = |deg: f64| wrap(at_angle(0.0, 2.0, 0.0), at_angle(deg, 2.0, 0.3), &unit(), 1.0).length_m();
        let h = 1e-4;
        let (below, at, above) = (length(120.0 - h), length(120.0), length(120.0 + h));
        assert!((below - at).abs() < 1e-5 && (above - at).abs() < 1e-5);
        let (left, right) = ((at - below) / h, (above - at) / h);
        assert!(left.is_finite() && (left - right).abs() < 1e-3 * left.abs().max(1.0));
        assert!(matches!(
            wrap(at_angle(0.0, 2.0, 0.0), at_angle(121.0, 2.0, 0.3), &unit(), 1.0),
            Wrap::Arc { .. }
        ));
    }
}
