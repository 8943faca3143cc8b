//! Drawing a trial's plan: event timing (Table 4.2), sitting and standing postures solved for a
//! physically consistent centre of pressure, sway and defects.

use super::cohort::MIN_SITTING_STRETCH;
use super::dynamics::{mass_points, seat_demand, state_at};
use super::motion::{com_positions, com_x, ramp, Geometry, Plan, Sine, Spline, State};
use super::random::{lognormal, normal, uniform};
use super::Subject;
use crate::body::{along, ground_reaction, rotate_forward, MassPoint, Reaction, SegmentAngles};
use crate::error::{Error, Result};
use crate::experiment::{DefectKind, SynthConfig};
use crate::numeric::bisect;
use rand_chacha::ChaCha8Rng;

/// Where the participant sits in the lab (sagittal coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Feet plate top-surface centre, [X anterior, Y up, Z right].
    pub feet_centre: [f64; 3],
    /// Seat plate top-surface centre.
    pub seat_centre: [f64; 3],
    pub seat_height_m: f64,
}

/// The mass points of the body at `s` with zero accelerations (a static pose).
pub fn static_points(subject: &Subject, g: &Geometry, s: &State) -> [MassPoint; 4] {
    mass_points(&subject.body, com_positions(g, s), [[0.0; 2]; 4], [0.0; 3])
}

fn deg(v: f64) -> f64 {
    v.to_radians()
}

/// Sitting pose for a HAT inclination: the shank at `leg_rad`, the IT on the compressed buttocks.
fn sitting_state(g: &Geometry, it_height: f64, leg_rad: f64, hat: f64, pelvis_ratio: f64) -> Option<State> {
    let pelvis = pelvis_ratio * hat;
    let off = rotate_forward(g.it_from_hjc, pelvis);
    let u = along(leg_rad);
    let knee = [g.ankle[0] + g.leg_m * u[0], g.ankle[1] + g.leg_m * u[1]];
    let hip_y = it_height - off[1];
    let dy = hip_y - knee[1];
    let dx = (g.thigh_m * g.thigh_m - dy * dy).sqrt();
    if dx.is_nan() {
        return None;
    }
    let hip = [knee[0] - dx, hip_y];
    let thigh = (hip[0] - knee[0]).atan2(hip[1] - knee[1]);
    Some(State {
        hip,
        knee,
        seg: SegmentAngles {
            leg: leg_rad,
            thigh,
            hat,
        },
        pelvis_rad: pelvis,
        it: [hip[0] + off[0], hip[1] + off[1]],
    })
}

fn standing_state(g: &Geometry, leg_rad: f64, knee_rad: f64, hat: f64, pelvis_ratio: f64) -> State {
    let pelvis = pelvis_ratio * hat;
    let off = rotate_forward(g.it_from_hjc, pelvis);
    let (u, w) = (along(leg_rad), along(leg_rad - knee_rad));
    let knee = [g.ankle[0] + g.leg_m * u[0], g.ankle[1] + g.leg_m * u[1]];
    let hip = [knee[0] + g.thigh_m * w[0], knee[1] + g.thigh_m * w[1]];
    State {
        hip,
        knee,
        seg: SegmentAngles {
            leg: leg_rad,
            thigh: leg_rad - knee_rad,
            hat,
        },
        pelvis_rad: pelvis,
        it: [hip[0] + off[0], hip[1] + off[1]],
    }
}

fn cop_of(subject: &Subject, g: &Geometry, s: &State, seat_up_n: f64, gravity: f64) -> Reaction {
    ground_reaction(
        &static_points(subject, g, s),
        gravity,
        [0.0, seat_up_n],
        [s.it[0], g.seat_height_m],
        0.0,
    )
}

fn sines(rng: &mut ChaCha8Rng, amp: f64, f: [f64; 2]) -> [Sine; 2] {
    std::array::from_fn(|_| Sine {
        amp: 0.5 * amp,
        freq_hz: uniform(rng, f[0], f[1]),
        phase_rad: uniform(rng, 0.0, std::f64::consts::TAU),
    })
}

/// The trunk's main flexion accelerates for at least this long (s) when the planned seat-off comes
/// soon after the onset (a choice of this implementation: shorter is a jolt the COP cannot follow).
const HAT_MIN_ACCELERATION_S: f64 = 0.2;

/// Draw the geometry and motion plan of one trial.
pub fn draw_plan(
    subject: &Subject,
    cfg: &SynthConfig,
    layout: &Layout,
    defect: DefectKind,
    rng: &mut ChaCha8Rng,
) -> Result<(Geometry, Plan)> {
    let (b, po, sh, tm, sw) = (&subject.body, &cfg.posture, &cfg.shape, &cfg.timing, &cfg.sway);
    let p = &subject.pelvis;
    let it_xy = [
        0.5 * (p.r_it[0] + p.l_it[0]) - p.r_hjc[0],
        0.5 * (p.r_it[1] + p.l_it[1]) - p.r_hjc[1],
    ];
    let ankle_x = layout.feet_centre[0] + normal(rng, po.feet_from_plate_centre_m[0], po.feet_from_plate_centre_m[1]);
    let g = Geometry::of(b, [ankle_x, b.foot.ankle_height_m], it_xy, layout.seat_height_m);
    let weight = subject.weight_n(cfg.gravity_m_s2);
    let kv = &subject.buttocks;
    let it_sit = layout.seat_height_m + subject.sitting_stretch * kv.undeformed_thickness_m;
    let seat_up = subject.seated_load_fraction * weight;
    let leg_sit = deg(normal(rng, po.shank_sitting_deg[0], po.shank_sitting_deg[1]));
    let cop_sit = g.ankle[0] + normal(rng, po.cop_sitting_from_ankle_m[0], po.cop_sitting_from_ankle_m[1]);
    let ratio = po.pelvis_tilt_ratio;
    let sit_err = |hat: f64| {
        sitting_state(&g, it_sit, leg_sit, hat, ratio).map_or(f64::NAN, |s| {
            cop_of(subject, &g, &s, seat_up, cfg.gravity_m_s2).cop_x_m - cop_sit
        })
    };
    let hat_sit = bisect(sit_err, deg(-40.0), deg(40.0)).ok_or_else(|| {
        Error::Bug(format!(
            "{}: no sitting posture puts the COP at {cop_sit:.3} m",
            subject.participant.id
        ))
    })?;
    let sit = sitting_state(&g, it_sit, leg_sit, hat_sit, ratio).ok_or_else(|| Error::Bug("sitting pose".into()))?;

    let knee_st = deg(normal(rng, po.knee_standing_deg[0], po.knee_standing_deg[1]).max(0.5));
    let hat_st = deg(normal(rng, po.hat_standing_deg[0], po.hat_standing_deg[1]));
    let cop_st = g.ankle[0] + normal(rng, po.cop_standing_from_ankle_m[0], po.cop_standing_from_ankle_m[1]);
    let st_err = |leg: f64| {
        cop_of(
            subject,
            &g,
            &standing_state(&g, leg, knee_st, hat_st, ratio),
            0.0,
            cfg.gravity_m_s2,
        )
        .cop_x_m
            - cop_st
    };
    let leg_st = bisect(st_err, deg(-20.0), deg(30.0)).ok_or_else(|| {
        Error::Bug(format!(
            "{}: no standing posture puts the COP at {cop_st:.3} m",
            subject.participant.id
        ))
    })?;
    let stand = standing_state(&g, leg_st, knee_st, hat_st, ratio);

    // timing (Table 4.2 intervals)
    let d: [f64; 5] = std::array::from_fn(|k| {
        lognormal(rng, tm.interval_mean_s[k], tm.interval_sd_s[k]).clamp(tm.interval_min_s[k], tm.interval_max_s[k])
    });
    let total: f64 = d.iter().sum();
    let latest = cfg.duration_s - tm.standing_tail_s - total - sh.hat_extension_end_after_e5_s;
    let earliest = match defect {
        DefectKind::EventsOutOfOrder => sw.defect_push_s + 0.6,
        _ => tm.onset_s[0],
    };
    let onset = uniform(rng, earliest.max(tm.onset_s[0]), tm.onset_s[1].max(earliest)).min(latest);
    if onset < 0.8 {
        return Err(Error::Usage(format!(
            "duration {} s is too short for a {total:.2} s rise",
            cfg.duration_s
        )));
    }
    let mut t = [onset; 6];
    for k in 0..5 {
        t[k + 1] = t[k] + d[k];
    }
    let hat_peak = deg(normal(rng, po.hat_peak_flexion_deg[0], po.hat_peak_flexion_deg[1]));
    let fr = sw.frequency_hz;
    let peak = t[2] + sh.hat_peak_after_e2_s;

    let mut plan = Plan {
        defect,
        planned_s: t,
        hat_sit_rad: hat_sit,
        hat_peak_rad: hat_peak,
        hat_stand_rad: hat_st,
        initiation_share: sh.initiation_flexion_share,
        hat_init: [t[0], (t[1] - t[0]).max(sh.initiation_min_s)],
        hat_flex: {
            let start = (t[2] - sh.hat_flexion_start_before_e2_s).max(t[0]);
            [
                start,
                (t[2] - sh.hat_top_speed_before_e2_s).max(start + HAT_MIN_ACCELERATION_S),
                peak,
            ]
        },
        hat_ext: [peak, t[5] + sh.hat_extension_end_after_e5_s - peak],
        pelvis_ratio: ratio,
        hip_x_sit_m: sit.hip[0] - g.ankle[0],
        com_stand_m: com_x(&g, &stand),
        com_forward: [t[0], t[2], t[4] + sh.com_forward_end_after_e4_s],
        transfer_share: sh.transfer_share,
        transfer: [
            (t[2] - sh.transfer_start_before_e2_s).max(t[0]),
            t[2] + sh.transfer_top_speed_after_e2_s,
            t[4] + sh.com_forward_end_after_e4_s,
        ],
        it_support: Spline::constant(-1.0, cfg.duration_s + 1.0, sh.support_knot_s, it_sit),
        reach_start_m: (sit.hip[0] - g.ankle[0]).hypot(sit.hip[1] - g.ankle[1]),
        reach_stand_m: (stand.hip[0] - g.ankle[0]).hypot(stand.hip[1] - g.ankle[1]),
        ascent: [
            t[2] - sh.ascent_start_before_e2_s,
            t[3] + sh.ascent_top_speed_after_e3_s,
            t[4] + sh.ascent_end_after_e4_s,
        ],
        handover: [t[2] - sh.ascent_start_before_e2_s, sh.handover_s],
        cop_sit_m: cop_sit,
        cop_stand_m: g.ankle[0] + sh.cop_at_seat_off_toe_fraction * b.foot.toe_m,
        cop_shift: [t[1], t[2] - t[1]],
        cop_back: [t[0] + sh.cop_back_half_s, sh.cop_back_half_s, sh.cop_back_m],
        bump: [
            t[2] - sh.bump_before_e2_s,
            sh.bump_half_width_s,
            normal(rng, po.it_bump_m[0], po.it_bump_m[1]).max(0.0),
        ],
        sway_hat: sines(rng, deg(sw.sitting_hat_deg), fr),
        sway_hip: sines(rng, sw.standing_hip_m, fr),
        breathing: Sine {
            amp: sw.breathing_it_m,
            freq_hz: uniform(rng, fr[0], fr[1]),
            phase_rad: uniform(rng, 0.0, std::f64::consts::TAU),
        },
        seat_shear_ratio: sh.seat_shear_ratio,
        push: None,
        sitting_rock: None,
        standing_bob: None,
    };
    let df = sw.defect_frequency_hz;
    match defect {
        DefectKind::SittingMovement => {
            // rocking from the start of the recording, at full speed when the event search begins
            let mut r = sines(rng, deg(sw.defect_sitting_hat_deg), df);
            for s in &mut r {
                s.phase_rad = -std::f64::consts::TAU * s.freq_hz * 0.25;
            }
            let f = r[0].freq_hz;
            let cop = Sine {
                amp: sw.defect_sitting_cop_m,
                freq_hz: f,
                phase_rad: -std::f64::consts::TAU * f * 0.25,
            };
            plan.sitting_rock = Some((r, cop, sw.defect_sitting_until_s));
        }
        DefectKind::StandingMovement => {
            let s = Sine {
                amp: sw.defect_standing_bob_m,
                freq_hz: uniform(rng, df[0], df[1]),
                phase_rad: 0.0,
            };
            plan.standing_bob = Some((s, t[5] + 0.3));
        }
        DefectKind::EventsOutOfOrder => {
            // the push ends a little before the initiation (the recording starts at least this early)
            let half = 0.5 * sw.defect_push_s;
            plan.push = Some([(t[0] - half - 0.3).max(half + 0.3), half, sw.defect_push_n]);
        }
        DefectKind::None | DefectKind::LongGap => {}
    }
    fit_support(subject, cfg, &g, &mut plan)?;
    Ok((g, plan))
}

/// The seated IT height: at every knot up to the lift, the tissue thickness whose static buttocks
/// force is what the moment balance leaves the seat with the feet centre of pressure on its target
/// path until event1, and from then the sitting load held as far as the foot allows. The balance is
/// taken with the ITs at their sitting height (the support's own small vertical motion is left out,
/// which keeps the solution explicit); the lift then starts from the seated reach.
fn fit_support(subject: &Subject, cfg: &SynthConfig, g: &Geometry, plan: &mut Plan) -> Result<()> {
    let kv = &subject.buttocks;
    let l0 = kv.undeformed_thickness_m;
    let weight = subject.weight_n(cfg.gravity_m_s2);
    let t_lift = plan.ascent[0];
    let sh = &cfg.shape;
    let foot = &subject.body.foot;
    let (heel, toe) = (
        g.ankle[0] - foot.heel_m + sh.cop_margin_m,
        g.ankle[0] + foot.toe_m - sh.cop_margin_m,
    );
    let knots: Vec<f64> = plan.it_support.knots().collect();
    let mut c = Vec::with_capacity(knots.len());
    let sitting_load = seat_demand(subject, plan, g, 0.0, cfg.gravity_m_s2)?.seat_force_n(plan.cop_sit_m);
    let hold = [plan.planned_s[1], sh.seat_hold_blend_s];
    for &t in &knots {
        let tc = t.clamp(0.0, t_lift);
        let d = seat_demand(subject, plan, g, tc, cfg.gravity_m_s2)?;
        // the target COP until event1, then the sitting load held; where that is not feasible, the
        // nearest force that keeps the COP on the foot (with a margin) and leaves the feet a minimum load
        let w = ramp(tc, hold);
        let (a, b) = (d.seat_force_n(heel), d.seat_force_n(toe));
        let f = ((1.0 - w) * d.seat_force_n(plan.cop_target(tc)) + w * sitting_load)
            .clamp(a.min(b), a.max(b))
            .clamp(0.0, d.total_y_n - sh.feet_min_load_fraction * weight);
        let l = if f <= 0.0 {
            l0
        } else {
            kv.spring
                .stretch_for_force(-f, MIN_SITTING_STRETCH, l0)
                .map_or(l0 * MIN_SITTING_STRETCH, |s| s * l0)
        };
        c.push(g.seat_height_m + l);
    }
    plan.it_support.c = c;
    let s0 = state_at(plan, g, t_lift)?;
    plan.reach_start_m = (s0.hip[0] - g.ankle[0]).hypot(s0.hip[1] - g.ankle[1]);
    Ok(())
}
