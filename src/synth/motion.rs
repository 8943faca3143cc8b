//! Trial motion of the digital twin: quiet sitting with sway, a momentum-transfer rise whose
//! primitives are timed by planned Kralj events, quiet standing. Every primitive is a C3-smooth
//! transition, so forces (second derivatives) and their rates are continuous.

use crate::anatomy::Body;
use crate::body::{along, leg_ik, rotate_forward, SegmentAngles, Vec2};
use crate::experiment::DefectKind;

/// C3 "septic" smoothstep: 0 for τ ≤ 0, 1 for τ ≥ 1, zero first to third derivatives at both ends.
///
/// ```
/// use sts_lab::synth::motion::smoothstep;
/// assert_eq!(smoothstep(0.0), 0.0);
/// assert_eq!(smoothstep(1.0), 1.0);
/// assert!((smoothstep(0.5) - 0.5).abs() < 1e-15);
/// ```
pub fn smoothstep(tau: f64) -> f64 {
    let x = tau.clamp(0.0, 1.0);
    x.powi(4) * (35.0 - 84.0 * x + 70.0 * x * x - 20.0 * x.powi(3))
}

/// A 0 → 1 transition over `[start, start + dur]` (s).
pub fn ramp(t: f64, w: [f64; 2]) -> f64 {
    smoothstep((t - w[0]) / w[1])
}

/// A smooth bump: 0 → 1 over [centre − half, centre], back to 0 over [centre, centre + half] (s).
pub fn bump(t: f64, centre: f64, half: f64) -> f64 {
    ramp(t, [centre - half, half]) - ramp(t, [centre, half])
}

/// A 0 → 1 transition through [t0, t1] whose speed peaks at `tv`: the first half of the smoothstep
/// stretched over [t0, tv], the second over [tv, t1], scaled to join with equal speed (C2).
pub fn skewed_ramp(t: f64, t0: f64, tv: f64, t1: f64) -> f64 {
    let (a, b) = (tv - t0, t1 - tv);
    let (wa, wb) = (2.0 * a / (a + b), 2.0 * b / (a + b));
    if t <= tv {
        wa * smoothstep(0.5 * (t - t0) / a)
    } else {
        0.5 * wa + wb * (smoothstep(0.5 + 0.5 * (t - tv) / b) - 0.5)
    }
}

/// Weight of the sitting-movement defect: full until `until / 2`, gone at `until` (s).
fn fidget_fade(t: f64, until: f64) -> f64 {
    1.0 - ramp(t, [0.5 * until, 0.5 * until])
}

/// A sinusoid: amplitude, frequency (Hz), phase (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    pub amp: f64,
    pub freq_hz: f64,
    pub phase_rad: f64,
}

impl Sine {
    pub fn at(&self, t: f64) -> f64 {
        self.amp * (std::f64::consts::TAU * self.freq_hz * t + self.phase_rad).sin()
    }
}

/// Where the body is: ankle (absolute sagittal position, m), link lengths (m), the mean IT relative
/// to the right hip joint centre in the pelvis frame (m), seat height (m), and the mass distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    pub ankle: Vec2,
    pub leg_m: f64,
    pub thigh_m: f64,
    pub it_from_hjc: Vec2,
    pub seat_height_m: f64,
    /// Masses (kg) of both feet, both legs, both thighs, the HAT.
    pub mass_kg: [f64; 4],
    /// Foot CoM from the ankle (m); leg, thigh, HAT CoM from their distal joints (m).
    pub foot_com: Vec2,
    pub com_m: [f64; 3],
}

impl Geometry {
    /// The geometry of `body` with its ankle at `ankle`.
    pub fn of(body: &Body, ankle: Vec2, it_from_hjc: Vec2, seat_height_m: f64) -> Geometry {
        Geometry {
            ankle,
            leg_m: body.leg.length_m,
            thigh_m: body.thigh.length_m,
            it_from_hjc,
            seat_height_m,
            mass_kg: [
                2.0 * body.foot.mass_kg,
                2.0 * body.leg.mass_kg,
                2.0 * body.thigh.mass_kg,
                body.hat.mass_kg,
            ],
            foot_com: body.foot.com_m,
            com_m: [body.leg.com_m, body.thigh.com_m, body.hat.com_m],
        }
    }
}

/// The body at one instant (absolute sagittal positions, m; angles rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub hip: Vec2,
    pub knee: Vec2,
    pub seg: SegmentAngles,
    /// Pelvis forward tilt, rad.
    pub pelvis_rad: f64,
    /// Mean IT point.
    pub it: Vec2,
}

/// Centred cardinal quintic B-spline (support |x| < 3), C4.
fn bspline5(x: f64) -> f64 {
    let a = x.abs();
    let p = |y: f64| if y > 0.0 { y.powi(5) } else { 0.0 };
    (p(3.0 - a) - 6.0 * p(2.0 - a) + 15.0 * p(1.0 - a)) / 120.0
}

/// A uniform quintic B-spline: value at `t0 + j dt` is shaped by coefficient `c[j]`; constant beyond
/// the ends. Built as Schoenberg's quasi-interpolant (coefficients = samples), which reproduces
/// constants and straight lines exactly and smooths the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    pub t0: f64,
    pub dt: f64,
    pub c: Vec<f64>,
}

impl Spline {
    /// A constant spline over [t0, t1].
    pub fn constant(t0: f64, t1: f64, dt: f64, v: f64) -> Spline {
        let n = ((t1 - t0) / dt).ceil() as usize + 1;
        Spline { t0, dt, c: vec![v; n] }
    }

    /// Knot times.
    pub fn knots(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.c.len()).map(|j| self.t0 + j as f64 * self.dt)
    }

    pub fn at(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.dt;
        let j0 = x.floor() as i64;
        let last = self.c.len() as i64 - 1;
        ((j0 - 2)..=(j0 + 3))
            .map(|j| self.c[j.clamp(0, last) as usize] * bspline5(x - j as f64))
            .sum()
    }
}

/// A trial's motion plan. Times are absolute (s from the start of the recording).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub defect: DefectKind,
    /// Planned event0..event5, s.
    pub planned_s: [f64; 6],
    pub hat_sit_rad: f64,
    pub hat_peak_rad: f64,
    pub hat_stand_rad: f64,
    /// Share of the flexion done in the initiation phase.
    pub initiation_share: f64,
    /// [start, duration] windows, s.
    pub hat_init: [f64; 2],
    /// Main flexion [start, top speed, peak], s.
    pub hat_flex: [f64; 3],
    pub hat_ext: [f64; 2],
    pub pelvis_ratio: f64,
    /// Hip joint centre relative to the ankle when sitting, anterior, m.
    pub hip_x_sit_m: f64,
    /// Whole-body CoM (absolute X, m) when standing, and the times [start, top speed, end] over which
    /// the CoM moves from where sitting kinematics put it to there; the hip follows.
    pub com_stand_m: f64,
    pub com_forward: [f64; 3],
    /// Share of that CoM travel done instead by the momentum transfer, and its [start, top speed,
    /// end] times, s (a shorter ramp around seat-off).
    pub transfer_share: f64,
    pub transfer: [f64; 3],
    /// Seated IT height above the floor (the buttocks carry what the moment balance leaves), m.
    pub it_support: Spline,
    /// Leg lift: the ankle-to-hip distance grows from `reach_start_m` (the seated reach when the lift
    /// starts) to `reach_stand_m` over `ascent` (knee extension, fastest at its top-speed time), m.
    pub reach_start_m: f64,
    pub reach_stand_m: f64,
    /// [start, top speed, end], s.
    pub ascent: [f64; 3],
    /// Window over which the hip height passes from the seated support to the leg lift (starts with
    /// the ascent).
    pub handover: [f64; 2],
    /// Feet centre of pressure targeted while seated: sitting, standing values (absolute X, m) and the
    /// window of the shift.
    pub cop_sit_m: f64,
    pub cop_stand_m: f64,
    pub cop_shift: [f64; 2],
    /// Initiation: the COP first moves back and returns (Kralj's initiation) [centre s, half s, m].
    pub cop_back: [f64; 3],
    /// IT bump: centre (s), half width (s), depth (m).
    pub bump: [f64; 3],
    pub sway_hat: [Sine; 2],
    pub sway_hip: [Sine; 2],
    pub breathing: Sine,
    /// The seat carries the horizontal force the body needs up to this share of its vertical force
    /// (friction utilisation, smoothly saturated); the feet carry the rest.
    pub seat_shear_ratio: f64,
    /// Defect: the feet push the floor forward against the seat (a force pair: the floor's reaction
    /// on the feet −P, the seat's shear on the body +P) [centre s, half duration s, peak force N].
    pub push: Option<[f64; 3]>,
    /// Defect: HAT rocking and feet-pressure shifting (the targeted COP) at the start of the
    /// recording, faded out by the given time (s).
    pub sitting_rock: Option<([Sine; 2], Sine, f64)>,
    /// Defect: hip bobbing while standing, from this time.
    pub standing_bob: Option<(Sine, f64)>,
}

impl Plan {
    /// HAT inclination, rad.
    pub fn hat(&self, t: f64) -> f64 {
        let flex = self.hat_peak_rad - self.hat_sit_rad;
        let mut v = self.hat_sit_rad
            + flex
                * (self.initiation_share * ramp(t, self.hat_init)
                    + (1.0 - self.initiation_share)
                        * skewed_ramp(t, self.hat_flex[0], self.hat_flex[1], self.hat_flex[2]))
            - (self.hat_peak_rad - self.hat_stand_rad) * ramp(t, self.hat_ext)
            + self.sway_hat.iter().map(|s| s.at(t)).sum::<f64>();
        if let Some((r, _, until)) = &self.sitting_rock {
            v += fidget_fade(t, *until) * r.iter().map(|s| s.at(t)).sum::<f64>();
        }
        v
    }

    /// Feet-against-seat push of the out-of-order defect at `t`, N (0 when absent).
    pub fn push_n(&self, t: f64) -> f64 {
        self.push.map_or(0.0, |[centre, half, f]| f * bump(t, centre, half))
    }

    /// Feet centre of pressure targeted while seated (absolute X), m.
    pub fn cop_target(&self, t: f64) -> f64 {
        let fidget = self
            .sitting_rock
            .as_ref()
            .map_or(0.0, |(_, c, until)| fidget_fade(t, *until) * c.at(t));
        // the COP moves with the HAT: the initiation share during initiation, the rest until seat-off
        let s =
            self.initiation_share * ramp(t, self.hat_init) + (1.0 - self.initiation_share) * ramp(t, self.cop_shift);
        let [centre, half, back] = self.cop_back;
        self.cop_sit_m + (self.cop_stand_m - self.cop_sit_m) * s - back * bump(t, centre, half) + fidget
    }

    /// Progress of the leg lift, 0 → 1.
    fn lift(&self, t: f64) -> f64 {
        let [t0, tv, t1] = self.ascent;
        skewed_ramp(t, t0, tv, t1)
    }

    /// Ankle-to-hip distance of the leg lift, m.
    pub fn reach(&self, t: f64) -> f64 {
        let mut r = self.reach_start_m + (self.reach_stand_m - self.reach_start_m) * self.lift(t);
        if let Some((s, from)) = &self.standing_bob {
            r -= ramp(t, [*from, 0.5]) * 0.5 * (s.amp - s.at(t - from + 0.25 / s.freq_hz));
        }
        r
    }

    /// Mean IT height above the floor while the buttocks support the body, m.
    pub fn seated_it(&self, t: f64) -> f64 {
        self.it_support.at(t) - self.bump[2] * bump(t, self.bump[0], self.bump[1])
            + self.breathing.at(t) * (1.0 - self.lift(t))
    }

    /// The body at `t` (s) with the hip `hip_x` anterior of the ankle (m); `None` outside the legs'
    /// workspace.
    fn state_with_hip(&self, g: &Geometry, t: f64, hip_x: f64) -> Option<State> {
        let hat = self.hat(t);
        let pelvis = self.pelvis_ratio * hat;
        let off = rotate_forward(g.it_from_hjc, pelvis);
        let w = ramp(t, self.handover);
        let lifted = g.ankle[1] + (self.reach(t).powi(2) - hip_x * hip_x).sqrt();
        let hip = [
            g.ankle[0] + hip_x,
            (1.0 - w) * (self.seated_it(t) - off[1]) + w * lifted,
        ];
        let (leg, thigh) = leg_ik([hip_x, hip[1] - g.ankle[1]], g.leg_m, g.thigh_m)?;
        let u = along(leg);
        Some(State {
            hip,
            knee: [g.ankle[0] + g.leg_m * u[0], g.ankle[1] + g.leg_m * u[1]],
            seg: SegmentAngles { leg, thigh, hat },
            pelvis_rad: pelvis,
            it: [hip[0] + off[0], hip[1] + off[1]],
        })
    }

    /// Whole-body CoM target (absolute X, m) at `t`, given the CoM `sitting_com` that the sitting hip
    /// position would give.
    fn com_target(&self, t: f64, sitting_com: f64) -> f64 {
        let [t0, tv, t1] = self.com_forward;
        let [a0, av, a1] = self.transfer;
        let r =
            (1.0 - self.transfer_share) * skewed_ramp(t, t0, tv, t1) + self.transfer_share * skewed_ramp(t, a0, av, a1);
        let sway = ramp(t, [self.planned_s[5], 0.5]) * self.sway_hip.iter().map(|s| s.at(t)).sum::<f64>();
        sitting_com * (1.0 - r) + self.com_stand_m * r + sway
    }

    /// The body at time `t` (s): the hip is where it puts the whole-body CoM on its target (Newton on
    /// the hip's anterior position); `None` if the hip leaves the legs' workspace.
    pub fn state(&self, g: &Geometry, t: f64) -> Option<State> {
        let sit = self.state_with_hip(g, t, self.hip_x_sit_m)?;
        let sitting_com = com_x(g, &sit);
        let target = self.com_target(t, sitting_com);
        if target == sitting_com {
            return Some(sit);
        }
        let mut x = self.hip_x_sit_m + (target - sitting_com);
        for _ in 0..HIP_NEWTON_STEPS {
            let f = com_x(g, &self.state_with_hip(g, t, x)?) - target;
            let df = (com_x(g, &self.state_with_hip(g, t, x + HIP_NEWTON_DX_M)?) - target - f) / HIP_NEWTON_DX_M;
            let dx = f / df;
            x -= dx;
            if dx.abs() < 1e-13 {
                break;
            }
        }
        self.state_with_hip(g, t, x)
    }
}

/// Newton iterations and step for the hip position that puts the CoM on target.
const HIP_NEWTON_STEPS: usize = 12;
const HIP_NEWTON_DX_M: f64 = 1e-6;

/// Whole-body CoM, anterior (absolute X, m).
pub fn com_x(g: &Geometry, s: &State) -> f64 {
    let c = com_positions(g, s);
    let m: f64 = g.mass_kg.iter().sum();
    c.iter().zip(g.mass_kg.iter()).map(|(p, m)| p[0] * m).sum::<f64>() / m
}

/// Segment CoM positions (absolute, m): feet, legs, thighs, HAT.
pub fn com_positions(g: &Geometry, s: &State) -> [Vec2; 4] {
    let at = |from: Vec2, phi: f64, d: f64| {
        let u = along(phi);
        [from[0] + d * u[0], from[1] + d * u[1]]
    };
    [
        [g.ankle[0] + g.foot_com[0], g.ankle[1] + g.foot_com[1]],
        at(g.ankle, s.seg.leg, g.com_m[0]),
        at(s.knee, s.seg.thigh, g.com_m[1]),
        at(s.hip, s.seg.hat, g.com_m[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_is_c3() {
        let h = 1e-4;
        for &x in &[0.0, 1.0] {
            // first derivative ~ 0 at the ends (35 x^4 leading term)
            let d = (smoothstep(x + h) - smoothstep(x - h)) / (2.0 * h);
            assert!(d.abs() < 1e-9, "{d}");
        }
        // monotone
        let mut prev = 0.0;
        for i in 0..=1000 {
            let v = smoothstep(i as f64 / 1000.0);
            assert!(v >= prev);
            prev = v;
        }
        assert!((bump(1.0, 1.0, 0.2) - 1.0).abs() < 1e-15 && bump(1.3, 1.0, 0.2) == 0.0);
        // skewed ramp: ends at 0 and 1, continuous speed at the join, fastest there
        assert_eq!(skewed_ramp(0.0, 0.0, 1.0, 4.0), 0.0);
        assert!((skewed_ramp(4.0, 0.0, 1.0, 4.0) - 1.0).abs() < 1e-15);
        let v = |t: f64| (skewed_ramp(t + h, 0.0, 1.0, 4.0) - skewed_ramp(t - h, 0.0, 1.0, 4.0)) / (2.0 * h);
        assert!((v(1.0 - 1e-3) - v(1.0 + 1e-3)).abs() < 1e-3 && v(1.0) > v(0.5) && v(1.0) > v(2.0));
    }

    /// The cardinal quintic B-spline sums to one (partition of unity) and reproduces lines.
    #[test]
    fn spline_reproduces_lines() {
        let sp = Spline {
            t0: 0.0,
            dt: 0.1,
            c: (0..50).map(|j| 2.0 + 0.3 * j as f64 * 0.1).collect(),
        };
        for k in 0..300 {
            let t = 0.5 + k as f64 * 0.01;
            assert!((sp.at(t) - (2.0 + 0.3 * t)).abs() < 1e-12, "{t}");
        }
        assert!((Spline::constant(0.0, 1.0, 0.1, 4.0).at(0.37) - 4.0).abs() < 1e-12);
    }
}
