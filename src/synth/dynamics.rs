//! Newton-Euler on the planned motion: segment accelerations by central differences of the
//! analytic plan, the buttocks force of the planted Kelvin-Voigt model, seat shear, feet reaction.

use super::motion::{com_positions, Geometry, Plan, State};
use super::Subject;
use crate::anatomy::Body;
use crate::body::{cross, ground_reaction, MassPoint, Reaction, Vec2};
use crate::error::{Error, Result};
use crate::numeric::bisect;

/// Step for the central differences of the analytic motion, s.
const DIFF_STEP_S: f64 = 1e-4;

/// Kinetics at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Kinetics {
    /// Seat force on the body (shear, vertical), N.
    pub seat_n: Vec2,
    /// Mean IT point, m.
    pub it: Vec2,
    /// Tissue thickness l and its rate, m and m/s.
    pub l_m: f64,
    pub dl_m_s: f64,
    pub feet: Reaction,
}

/// The plan's state at `t`, or a bug if the hip leaves the workspace.
pub fn state_at(plan: &Plan, g: &Geometry, t: f64) -> Result<State> {
    plan.state(g, t)
        .ok_or_else(|| Error::Bug(format!("hip outside the legs' workspace at t = {t:.3} s")))
}

/// States at t − h, t, t + h and the mass points with their accelerations.
fn points(subject: &Subject, plan: &Plan, g: &Geometry, t: f64) -> Result<([State; 3], [MassPoint; 4])> {
    let h = DIFF_STEP_S;
    let s = [
        state_at(plan, g, t - h)?,
        state_at(plan, g, t)?,
        state_at(plan, g, t + h)?,
    ];
    let b = &subject.body;
    let c = s.map(|x| com_positions(g, &x));
    let acc = |k: usize| {
        [
            (c[2][k][0] - 2.0 * c[1][k][0] + c[0][k][0]) / (h * h),
            (c[2][k][1] - 2.0 * c[1][k][1] + c[0][k][1]) / (h * h),
        ]
    };
    let alpha = |f: fn(&State) -> f64| -(f(&s[2]) - 2.0 * f(&s[1]) + f(&s[0])) / (h * h); // ω_z = −dφ/dt
    let alphas = [alpha(|x| x.seg.leg), alpha(|x| x.seg.thigh), alpha(|x| x.seg.hat)];
    let p = mass_points(b, c[1], [[0.0; 2], acc(1), acc(2), acc(3)], alphas);
    Ok((s, p))
}

/// The body's mass points (both feet, both legs, both thighs, HAT) at CoM positions `com` (m) with
/// accelerations `acc` (m/s²) and angular accelerations about +Z of leg, thigh, HAT (rad/s²).
pub fn mass_points(b: &Body, com: [Vec2; 4], acc: [Vec2; 4], alpha_z: [f64; 3]) -> [MassPoint; 4] {
    let masses = [
        2.0 * b.foot.mass_kg,
        2.0 * b.leg.mass_kg,
        2.0 * b.thigh.mass_kg,
        b.hat.mass_kg,
    ];
    let inertias = [
        0.0,
        2.0 * b.leg.inertia_kgm2,
        2.0 * b.thigh.inertia_kgm2,
        b.hat.inertia_kgm2,
    ];
    let alphas = [0.0, alpha_z[0], alpha_z[1], alpha_z[2]];
    std::array::from_fn(|k| MassPoint {
        mass_kg: masses[k],
        pos: com[k],
        acc: acc[k],
        inertia_kgm2: inertias[k],
        ang_acc_z: alphas[k],
    })
}

/// Total force the body needs (Σ m (a + g ŷ)), N, and its moment about the origin, N m.
fn needs(p: &[MassPoint; 4], gravity: f64) -> (Vec2, f64) {
    p.iter().fold(([0.0; 2], 0.0), |(f, h), q| {
        let load = [q.mass_kg * q.acc[0], q.mass_kg * (q.acc[1] + gravity)];
        (
            [f[0] + load[0], f[1] + load[1]],
            h + cross(q.pos, load) + q.inertia_kgm2 * q.ang_acc_z,
        )
    })
}

/// Seat shear (N) for a vertical seat force `seat_up` (N): the seat carries the horizontal force the
/// body needs, `total_x` (N), up to `ratio` × its vertical force, smoothly saturated
/// (s tanh(F_x / s), s = ratio F_s; assumed): the buttocks give the forward push while seated and the
/// feet take the horizontal force as the seat unloads.
fn shear(total_x: f64, seat_up: f64, ratio: f64) -> f64 {
    let s = ratio * seat_up;
    if s > 0.0 {
        s * (total_x / s).tanh()
    } else {
        0.0
    }
}

/// Kinetics at `t` with the planted buttocks.
pub fn kinetics(subject: &Subject, plan: &Plan, g: &Geometry, t: f64, gravity: f64) -> Result<Kinetics> {
    let (s, p) = points(subject, plan, g, t)?;
    let l = s[1].it[1] - g.seat_height_m;
    let dl = (s[2].it[1] - s[0].it[1]) / (2.0 * DIFF_STEP_S);
    let seat_up = -subject.buttocks.force_n(l, dl);
    let (total, _) = needs(&p, gravity);
    let seat = [
        shear(total[0], seat_up, plan.seat_shear_ratio) + plan.push_n(t),
        seat_up,
    ];
    let feet = ground_reaction(&p, gravity, seat, [s[1].it[0], g.seat_height_m], 0.0);
    Ok(Kinetics {
        seat_n: seat,
        it: s[1].it,
        l_m: l,
        dl_m_s: dl,
        feet,
    })
}

/// What the moment balance asks of the seat at one instant.
#[derive(Debug, Clone, Copy)]
pub struct SeatDemand {
    /// Total vertical force the body needs, N.
    pub total_y_n: f64,
    h: f64,
    total_x: f64,
    xs: f64,
    ys: f64,
    push: f64,
    ratio: f64,
}

impl SeatDemand {
    /// Vertical seat force (N) that puts the feet centre of pressure at `cop_x_m`, with the seat
    /// shear F_sx = [`shear`] + P (P: the defect's push, the seat's answer to the feet pushing the floor
    /// forward): the root of c (F_y − F_s) = H − x_s F_s + y_s F_sx (moment balance about the origin,
    /// floor at Y = 0). F_s = (H − c F_y + y_s F_sx) / (x_s − c) with |F_sx| ≤ |F_x| + |P| brackets
    /// the root, and the balance is monotone in F_s there (|y_s ∂F_sx/∂F_s| ≤ y_s ratio ≪ |x_s − c|).
    pub fn seat_force_n(&self, cop_x_m: f64) -> f64 {
        let c = cop_x_m;
        let solve = |fsx: f64| (self.h - c * self.total_y_n + self.ys * fsx) / (self.xs - c);
        let balance = |fs: f64| {
            let fsx = shear(self.total_x, fs, self.ratio) + self.push;
            c * (self.total_y_n - fs) - self.h + self.xs * fs - self.ys * fsx
        };
        let reach = self.total_x.abs() + self.push.abs() + 1.0; // + 1 N: a root on the bound is inside
        let (a, b) = (solve(-reach), solve(reach));
        bisect(balance, a.min(b), a.max(b)).unwrap_or(0.5 * (a + b))
    }
}

/// The seat demand of the plan at `t`.
pub fn seat_demand(subject: &Subject, plan: &Plan, g: &Geometry, t: f64, gravity: f64) -> Result<SeatDemand> {
    let (s, p) = points(subject, plan, g, t)?;
    let (total, h) = needs(&p, gravity);
    Ok(SeatDemand {
        total_y_n: total[1],
        h,
        total_x: total[0],
        xs: s[1].it[0],
        ys: g.seat_height_m,
        push: plan.push_n(t),
        ratio: plan.seat_shear_ratio,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_is_carried_by_the_seat_until_it_unloads() {
        // s = 0.3 · 500 N = 150 N: 150 tanh(60 / 150) = 150 · 0.379949 = 56.99 N of the 60 N
        assert!((shear(60.0, 500.0, 0.3) - 150.0 * 0.4f64.tanh()).abs() < 1e-12);
        assert!((shear(60.0, 500.0, 0.3) - 56.992).abs() < 1e-3);
        // saturates at ratio × F_s; nothing without seat load
        assert!((shear(1e4, 100.0, 0.3) - 30.0).abs() < 1e-9);
        assert_eq!(shear(60.0, 0.0, 0.3), 0.0);
        assert_eq!(shear(60.0, -5.0, 0.3), 0.0);
    }

    fn demand(total_x: f64, push: f64) -> SeatDemand {
        SeatDemand {
            total_y_n: 700.0,
            h: -150.0,
            total_x,
            xs: -0.45,
            ys: 0.46,
            push,
            ratio: 0.3,
        }
    }

    #[test]
    fn seat_force_puts_the_cop_where_asked() {
        // no horizontal force: shear = P, F_s = (H − c F_y + y_s P) / (x_s − c), worked by hand:
        // c = 0.05, P = 20: (−150 − 35 + 9.2) / (−0.5) = 351.6 N
        let f = demand(0.0, 20.0).seat_force_n(0.05);
        assert!((f - 351.6).abs() < 1e-9, "{f}");
        // with 60 N forward: the root satisfies the moment balance with the tanh shear
        let (d, c) = (demand(60.0, 0.0), 0.12);
        let fs = d.seat_force_n(c);
        let fsx = shear(60.0, fs, 0.3);
        let residual = c * (d.total_y_n - fs) - (d.h - d.xs * fs + d.ys * fsx);
        assert!(residual.abs() < 1e-9, "{fs} N: residual {residual} N m");
        // the forward shear at seat height asks the seat for less than a frictionless seat would
        assert!(fs < (d.h - c * d.total_y_n) / (d.xs - c));
    }
}
