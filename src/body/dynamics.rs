//! Whole-body Newton-Euler: the ground reaction on the (fixed) feet from the motion of every
//! segment, gravity and the seat force.

use super::Vec2;

/// A rigid segment's state for Newton-Euler: CoM position (m), CoM acceleration (m/s²), inertia about
/// the CoM (kg m²) and angular acceleration about +Z (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassPoint {
    pub mass_kg: f64,
    pub pos: Vec2,
    pub acc: Vec2,
    pub inertia_kgm2: f64,
    pub ang_acc_z: f64,
}

/// Total ground reaction on the feet: force (N) applied at the centre of pressure `cop_x_m` (m) on the
/// floor line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reaction {
    pub force: Vec2,
    pub cop_x_m: f64,
}

/// Ground reaction on the feet (both together) for the body `points`, gravity `g_m_s2`, and a seat
/// force `seat_force` (N, on the body) applied at `seat_point` (m); the floor is the line Y = `floor_y_m`.
///
/// Newton: F_feet = Σ m a + m g ŷ − F_seat. Euler about the origin:
/// r_cop × F_feet + r_seat × F_seat = Σ [r × m (a + g ŷ) + I α].
///
/// ```
/// use sts_lab::body::{ground_reaction, MassPoint};
/// let still = MassPoint { mass_kg: 10.0, pos: [0.1, 1.0], acc: [0.0, 0.0], inertia_kgm2: 0.0, ang_acc_z: 0.0 };
/// let r = ground_reaction(&[still], 9.81, [0.0, 0.0], [0.0, 0.0], 0.0);
/// assert!((r.force[1] - 98.1).abs() < 1e-12 && (r.cop_x_m - 0.1).abs() < 1e-12);
/// ```
pub fn ground_reaction(
    points: &[MassPoint],
    g_m_s2: f64,
    seat_force: Vec2,
    seat_point: Vec2,
    floor_y_m: f64,
) -> Reaction {
    let mut f = [-seat_force[0], -seat_force[1]];
    let mut h = 0.0;
    for p in points {
        let load = [p.mass_kg * p.acc[0], p.mass_kg * (p.acc[1] + g_m_s2)];
        f[0] += load[0];
        f[1] += load[1];
        h += cross(p.pos, load) + p.inertia_kgm2 * p.ang_acc_z;
    }
    let m_cop = h - cross(seat_point, seat_force);
    // r_cop × F = x F_y − floor_y F_x
    let cop_x_m = (m_cop + floor_y_m * f[0]) / f[1];
    Reaction { force: f, cop_x_m }
}

/// z-component of a × b.
pub fn cross<T: crate::numeric::Real>(a: Vec2<T>, b: Vec2<T>) -> T {
    a[0] * b[1] - a[1] * b[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Static lever worked by hand: 60 kg at x = -0.3, seat carries 400 N at x = -0.4.
    /// Feet: 60·9.81 − 400 = 188.6 N; moment: 588.6·(−0.3) = −176.58 = −0.4·400 + x·188.6 → x = −0.08801.
    #[test]
    fn static_sitting_lever() {
        let p = MassPoint {
            mass_kg: 60.0,
            pos: [-0.3, 0.7],
            acc: [0.0, 0.0],
            inertia_kgm2: 1.0,
            ang_acc_z: 0.0,
        };
        let r = ground_reaction(&[p], 9.81, [0.0, 400.0], [-0.4, 0.46], 0.0);
        assert!((r.force[1] - 188.6).abs() < 1e-9);
        assert!((r.cop_x_m - (-176.58 + 160.0) / 188.6).abs() < 1e-12);
    }

    /// A horizontally accelerating point mass needs a friction force and shifts the COP backwards:
    /// 10 kg at height 1 m accelerating 1 m/s² forward: F_x = 10 N, x_cop = (0 − 1·10)/98.1.
    #[test]
    fn accelerating_mass_moves_cop() {
        let p = MassPoint {
            mass_kg: 10.0,
            pos: [0.0, 1.0],
            acc: [1.0, 0.0],
            inertia_kgm2: 0.0,
            ang_acc_z: 0.0,
        };
        let r = ground_reaction(&[p], 9.81, [0.0, 0.0], [0.0, 0.0], 0.0);
        assert!((r.force[0] - 10.0).abs() < 1e-12);
        assert!((r.cop_x_m + 10.0 / 98.1).abs() < 1e-12);
    }
}
