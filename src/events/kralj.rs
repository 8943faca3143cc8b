//! Event detection on the feet-plate reaction (F_X fore-aft, F_Y vertical, M_Z sagittal moment, at the
//! analog rate) and the knee angle (at the marker rate).
//!
//! Seat-off (event2, eq 2.3, "F_X maximum") is the maximum of a fore-aft force whose sign eq 2.3 does
//! not state: [`SeatOff::Applied`] takes the force the feet apply to the plate (the minimum of the
//! reaction's F_X, when the feet brake the forward motion that the buttocks propelled),
//! [`SeatOff::Reaction`] the ground reaction on the body. A lab declares it in lab.toml `[events]`.
//!
//! Rules: derivatives by central differences; the first and last `edge_s` of the recording
//! are excluded from every search and from the peak-to-peak; body weight and the standing knee angle are
//! means over the last `standing_window_s`. Threshold events are onsets: the condition must be false at
//! the first searched sample, otherwise the event is not discernible (movement before the search
//! started). Quiet standing is required: the knee must stay within the event4 tolerance of its standing
//! value over the whole standing window.

use crate::error::{Error, Result};

/// The two sets of definitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Definition {
    /// Kralj et al. 1990, eqs 2.1-2.6.
    Original,
    /// Thesis eqs 4.12-4.13 (event0 on M_Z only; event5 at F_Y ≥ 99 % body weight).
    Modified,
}

/// Which fore-aft force's maximum is seat-off (event2, eq 2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeatOff {
    /// The maximum of the force the feet apply to the plate (the reaction's minimum).
    Applied,
    /// The maximum of the ground reaction on the body.
    Reaction,
}

impl SeatOff {
    /// Both conventions, in the order they are reported.
    pub const ALL: [SeatOff; 2] = [SeatOff::Applied, SeatOff::Reaction];

    /// The lab.toml name.
    pub fn key(self) -> &'static str {
        match self {
            SeatOff::Applied => "applied",
            SeatOff::Reaction => "reaction",
        }
    }

    /// Index of seat-off in `fx_n` (the reaction's fore-aft force) over `from..=last`.
    fn index(self, fx_n: &[f64], from: usize, last: usize) -> usize {
        argext(fx_n, from, last, self == SeatOff::Reaction)
    }
}

/// Numbers of the event rules; `Default` is eqs 2.1-2.6, 4.12-4.13 with seat-off on the applied force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Excluded at each end of the recording, s.
    pub edge_s: f64,
    /// event0 threshold, fraction of the derivative's peak-to-peak (eq 2.1: 2.5 %).
    pub event0_fraction: f64,
    /// event1 threshold, fraction of dF_Y/dt peak-to-peak (eq 2.2: 10 %).
    pub event1_fraction: f64,
    /// event4: knee within this of its standing value, rad (eq 2.5: 2°).
    pub knee_tolerance_rad: f64,
    /// Quiet standing window at the end of the recording, s.
    pub standing_window_s: f64,
    /// event5 (modified, eq 4.13): F_Y ≥ this fraction of body weight.
    pub event5_fraction: f64,
    /// event5 (original, eq 2.6): |F_Y − BW| ≤ this fraction of body weight.
    pub event5_band: f64,
    /// The sign of eq 2.3's F_X.
    pub seat_off: SeatOff,
    /// Whether event1 may start with event0. In a recording, eq 2.2's condition already holding
    /// where its search starts means movement before the search, and the trial is rejected; a
    /// predicted motion starts every force changing at its first moving sample, so there event1
    /// is the sample after event0 (the F_Y rate already above its threshold).
    pub simultaneous_onsets: bool,
    /// A predicted motion's seat-off: the analog sample at which the model's seat force first
    /// vanishes (exact contact loss). When given, event2 is that sample instead of eq 2.3's maximum
    /// of F_X, which stands in for contact loss in a recording, where the seat force is not
    /// measured.
    pub contact_loss: Option<usize>,
}

impl Default for Rules {
    fn default() -> Self {
        Rules {
            edge_s: 0.25,
            event0_fraction: 0.025,
            event1_fraction: 0.10,
            knee_tolerance_rad: 2f64.to_radians(),
            standing_window_s: 1.0,
            event5_fraction: 0.99,
            event5_band: 0.01,
            seat_off: SeatOff::Applied,
            simultaneous_onsets: false,
            contact_loss: None,
        }
    }
}

/// Signals the events are found on.
#[derive(Debug, Clone, Copy)]
pub struct KraljSignals<'a> {
    /// Analog rate, Hz.
    pub analog_hz: f64,
    /// Feet reaction, fore-aft force (N), vertical force (N), sagittal moment (N m), analog rate.
    pub fx_n: &'a [f64],
    pub fy_n: &'a [f64],
    pub mz_nm: &'a [f64],
    /// Marker rate, Hz.
    pub marker_hz: f64,
    /// Knee flexion, rad, marker rate.
    pub knee_rad: &'a [f64],
}

impl<'a> KraljSignals<'a> {
    /// The signals of a feet reaction `feet` (F_X and F_Y in N, M_Z in N m) at `analog_hz` (Hz) and
    /// a knee flexion `knee_rad` (rad) at `marker_hz` (Hz).
    ///
    /// ```
    /// let (f, k) = (vec![0.0; 4], vec![0.0; 2]);
    /// let s = sts_lab::events::KraljSignals::new(1000.0, [&f, &f, &f], 100.0, &k);
    /// assert_eq!((s.fy_n.len(), s.knee_rad.len()), (4, 2));
    /// ```
    pub fn new(analog_hz: f64, feet: [&'a [f64]; 3], marker_hz: f64, knee_rad: &'a [f64]) -> Self {
        let [fx_n, fy_n, mz_nm] = feet;
        KraljSignals {
            analog_hz,
            fx_n,
            fy_n,
            mz_nm,
            marker_hz,
            knee_rad,
        }
    }
}

/// Event times (s from the start of the recording) and the body weight (N) they used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialEvents {
    pub times_s: [f64; 6],
    pub bodyweight_n: f64,
}

/// Central-difference derivative (one-sided at the ends), per second.
pub fn derivative(x: &[f64], rate_hz: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| match i {
            _ if n < 2 => 0.0,
            0 => (x[1] - x[0]) * rate_hz,
            _ if i == n - 1 => (x[n - 1] - x[n - 2]) * rate_hz,
            _ => (x[i + 1] - x[i - 1]) * 0.5 * rate_hz,
        })
        .collect()
}

fn peak_to_peak(x: &[f64]) -> f64 {
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    hi - lo
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Search window [first, last] (inclusive sample indices) for a signal of `n` samples at `rate`.
fn window(n: usize, rate: f64, edge_s: f64) -> Option<(usize, usize)> {
    let e = (edge_s * rate).ceil() as usize;
    (n > 2 * e + 2).then(|| (e, n - 1 - e))
}

/// First index in `from..=last` where `cond` holds; an onset: `Err` if it already holds at `from`.
fn onset(from: usize, last: usize, cond: impl Fn(usize) -> bool, what: &str) -> Result<usize> {
    if from > last {
        return Err(Error::rejected(format!("{what}: nothing left to search")));
    }
    if cond(from) {
        return Err(Error::rejected(format!(
            "{what} not discernible: condition already met when the search starts"
        )));
    }
    (from..=last)
        .find(|&i| cond(i))
        .ok_or_else(|| Error::rejected(format!("{what} not found")))
}

fn argext(x: &[f64], from: usize, last: usize, max: bool) -> usize {
    let mut best = from;
    for i in from..=last {
        if (max && x[i] > x[best]) || (!max && x[i] < x[best]) {
            best = i;
        }
    }
    best
}

/// Detect event0..event5 by `def`; `Err(reason)` when a trial is not accepted (an event missing or
/// not discernible, events out of order, standing not quiet).
///
/// ```
/// use sts_lab::events::{detect, Definition, KraljSignals, Rules};
/// let s = KraljSignals { analog_hz: 100.0, fx_n: &[0.0; 10], fy_n: &[0.0; 10], mz_nm: &[0.0; 10],
///                        marker_hz: 100.0, knee_rad: &[0.0; 10] };
/// assert!(detect(&s, &Rules::default(), Definition::Modified).is_err());   // too short
/// ```
pub fn detect(s: &KraljSignals, rules: &Rules, def: Definition) -> Result<TrialEvents> {
    let n = s.fy_n.len();
    if s.fx_n.len() != n || s.mz_nm.len() != n {
        return Err(Error::rejected("feet force channels differ in length"));
    }
    let (first, last) = window(n, s.analog_hz, rules.edge_s)
        .ok_or_else(|| Error::rejected("recording too short for the event search"))?;
    let (kfirst, klast) = window(s.knee_rad.len(), s.marker_hz, rules.edge_s)
        .ok_or_else(|| Error::rejected("knee angle too short for the event search"))?;
    let t = |i: usize| i as f64 / s.analog_hz;
    let dfx = derivative(s.fx_n, s.analog_hz);
    let dfy = derivative(s.fy_n, s.analog_hz);
    let dmz = derivative(s.mz_nm, s.analog_hz);
    let pp = |d: &[f64]| peak_to_peak(&d[first..=last]);
    let (pp_fx, pp_fy, pp_mz) = (pp(&dfx), pp(&dfy), pp(&dmz));
    let stand_n = ((rules.standing_window_s * s.analog_hz).round() as usize).clamp(1, n);
    let bodyweight_n = mean(&s.fy_n[n - stand_n..]);
    let knee_stand_n = ((rules.standing_window_s * s.marker_hz).round() as usize).clamp(1, s.knee_rad.len());
    let knee_window = &s.knee_rad[s.knee_rad.len() - knee_stand_n..];
    let knee_standing = mean(knee_window);
    let knee_spread = knee_window
        .iter()
        .map(|k| (k - knee_standing).abs())
        .fold(0.0, f64::max);
    if knee_spread > rules.knee_tolerance_rad {
        return Err(Error::rejected(format!(
            "standing not quiet: knee angle varies by {:.1} deg (> {:.1} deg) in the last {:.1} s",
            knee_spread.to_degrees(),
            rules.knee_tolerance_rad.to_degrees(),
            rules.standing_window_s
        )));
    }
    // eq 4.12 (and the M_Z half of eq 2.1)
    let e0_mz = onset(
        first,
        last,
        |i| dmz[i].abs() >= rules.event0_fraction * pp_mz,
        "event0 (dMz/dt)",
    );
    let e0 = match def {
        Definition::Modified => e0_mz?,
        Definition::Original => {
            let e0_fx = onset(
                first,
                last,
                |i| dfx[i].abs() >= rules.event0_fraction * pp_fx,
                "event0 (dFx/dt)",
            );
            match (e0_mz, e0_fx) {
                (Ok(a), Ok(b)) => a.min(b),
                (Err(e), _) | (_, Err(e)) => return Err(e),
            }
        }
    };
    let e1_holds = |i: usize| dfy[i].abs() >= rules.event1_fraction * pp_fy; // eq 2.2
    let e1 = match rules.simultaneous_onsets && e0 < last && e1_holds(e0 + 1) {
        true => e0 + 1,
        false => onset(e0 + 1, last, e1_holds, "event1")?,
    };
    let (e2, seat_off) = match rules.contact_loss {
        Some(k) => (k, "contact loss".to_string()),
        None => (
            rules.seat_off.index(s.fx_n, first, last),
            format!("max F_X {}", rules.seat_off.key()),
        ), // eq 2.3
    };
    if e2 <= e1 {
        return Err(Error::rejected(format!(
            "events out of order: seat-off (event2, {seat_off}) at {:.3} s is not after event1 at {:.3} s",
            t(e2),
            t(e1)
        )));
    }
    if e2 >= last {
        return Err(Error::rejected("event3 not found: seat-off at the end of the search"));
    }
    let e3 = argext(&dfy, e2 + 1, last, false); // eq 2.4
    let t3 = t(e3);
    let k_from = ((t3 * s.marker_hz).floor() as usize + 1).max(kfirst);
    let e4 = (k_from..=klast)
        .find(|&k| (s.knee_rad[k] - knee_standing).abs() <= rules.knee_tolerance_rad) // eq 2.5
        .ok_or_else(|| {
            Error::rejected("event4 not found: the knee never comes within tolerance of its standing angle")
        })?;
    let t4 = e4 as f64 / s.marker_hz;
    let i_from = ((t4 * s.analog_hz).floor() as usize + 1).max(e3 + 1);
    let e5_cond = |i: usize| match def {
        Definition::Modified => s.fy_n[i] >= rules.event5_fraction * bodyweight_n, // eq 4.13
        Definition::Original => (s.fy_n[i] - bodyweight_n).abs() <= rules.event5_band * bodyweight_n, // eq 2.6
    };
    let e5 = (i_from..=last)
        .find(|&i| e5_cond(i))
        .ok_or_else(|| Error::rejected("event5 not found: F_Y never reaches body weight"))?;
    Ok(TrialEvents {
        times_s: [t(e0), t(e1), t(e2), t3, t4, t(e5)],
        bodyweight_n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytic trial at 1000 Hz, 10 s. M_Z is a cubic ramp starting at 2 s: its derivative 3a(t-2)²
    /// crosses 2.5 % of its peak-to-peak where (t-2)² = 0.025 (T²) → closed form below.
    fn synthetic(knee_end: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let hz = 1000.0;
        let n = 10_000;
        let mut fx = vec![0.0; n];
        let mut fy = vec![500.0; n];
        let mut mz = vec![0.0; n];
        for i in 0..n {
            let t = i as f64 / hz;
            // M_Z: smooth bump 2..4 s: (t-2)^3 rising to peak derivative then held linear...
            mz[i] = if t < 2.0 {
                0.0
            } else if t < 3.0 {
                (t - 2.0).powi(3)
            } else {
                1.0 + 3.0 * (t - 3.0) - 1.5 * (t - 3.0).powi(2)
            };
            if t >= 4.0 {
                mz[i] = 2.5;
            }
            // F_Y: rises linearly 3..4 s (slope 100 N/s), then falls along a half cosine 5..5.5 s
            // (100 - 37.5 (1 - cos 2π(t-5)): steepest, -75π N/s, at 5.25 s) and stays at 525 N
            fy[i] = 500.0
                + if t < 3.0 {
                    0.0
                } else if t < 4.0 {
                    100.0 * (t - 3.0)
                } else if t < 5.0 {
                    100.0
                } else if t < 5.5 {
                    100.0 - 37.5 * (1.0 - (std::f64::consts::TAU * (t - 5.0)).cos())
                } else {
                    25.0
                };
            // F_X of the reaction: a braking triangle, deepest at 4.5 s (the feet push the plate forward most)
            fx[i] = -(50.0 - 50.0 * (t - 4.5).abs()).max(0.0);
        }
        let knee: Vec<f64> = (0..1000)
            .map(|k| {
                let t = k as f64 / 100.0;
                let deg = if t < 5.0 {
                    90.0
                } else if t < 6.0 {
                    90.0 - 85.0 * (t - 5.0)
                } else {
                    knee_end
                };
                f64::to_radians(deg)
            })
            .collect();
        (fx, fy, mz, knee)
    }

    /// The analytic trial's signals: analog at 1000 Hz, knee at 100 Hz.
    fn signals<'a>(fx: &'a [f64], fy: &'a [f64], mz: &'a [f64], knee: &'a [f64]) -> KraljSignals<'a> {
        KraljSignals::new(1000.0, [fx, fy, mz], 100.0, knee)
    }

    #[test]
    fn analytic_events() {
        let (fx, fy, mz, knee) = synthetic(5.0);
        let s = signals(&fx, &fy, &mz, &knee);
        let e = detect(&s, &Rules::default(), Definition::Modified).unwrap();
        // dMz/dt: 3 (t-2)^2 on [2,3], max 3 at t = 3; min 0 -> p-p = 3 (central difference at the
        // kink t = 3 is exact enough); threshold 0.075 -> (t-2)^2 = 0.025 -> t = 2.158114
        let t0 = 2.0 + 0.025f64.sqrt();
        assert!((e.times_s[0] - t0).abs() <= 1.5e-3, "{:?}", e.times_s);
        // dFy/dt p-p = 100 + 75π = 335.6; 10 % = 33.6 -> first sample at slope 100: t = 3.000 (+1 sample)
        assert!((e.times_s[1] - 3.0).abs() <= 1.5e-3);
        assert!((e.times_s[2] - 4.5).abs() <= 1e-9);
        // min dFy/dt after 4.5 s: the steepest point of the half cosine, 5.25 s
        assert!((e.times_s[3] - 5.25).abs() <= 1.5e-3, "{}", e.times_s[3]);
        // knee 90 - 85 (t-5): within 2 deg of 5 deg when 85 (t - 5) >= 83 -> t = 5.976..., first frame 5.98
        assert!((e.times_s[4] - 5.98).abs() < 1e-9, "{}", e.times_s[4]);
        // BW = 525 N (flat from 5.5 s); 99 % = 519.75 N is met from 5.5 s on, so event5 is the first
        // analog sample after event4 (5.98 s)
        assert!((e.times_s[5] - 5.98).abs() < 2e-3, "{}", e.times_s[5]);
        assert!((e.bodyweight_n - 525.0).abs() < 1e-9);
    }

    #[test]
    fn seat_off_follows_the_declared_sign() {
        // the reaction's F_X: the braking triangle deepest at 4.5 s, plus a forward push peaking at 3.5 s
        let (mut fx, fy, mz, knee) = synthetic(5.0);
        for (i, v) in fx.iter_mut().enumerate() {
            *v += (30.0 - 60.0 * (i as f64 / 1000.0 - 3.5).abs()).max(0.0);
        }
        let s = signals(&fx, &fy, &mz, &knee);
        let applied = detect(&s, &Rules::default(), Definition::Modified).unwrap();
        assert!((applied.times_s[2] - 4.5).abs() <= 1e-9);
        let rules = Rules {
            seat_off: SeatOff::Reaction,
            ..Rules::default()
        };
        let reaction = detect(&s, &rules, Definition::Modified).unwrap();
        assert!((reaction.times_s[2] - 3.5).abs() <= 1e-9, "{:?}", reaction.times_s);
    }

    /// A rigid-body rise whose propulsion comes from the seat (Hirschfeld et al. 1999): a 70 kg body,
    /// the buttocks push it forward with friction-limited force μ W_seat while seated, and the
    /// feet arrest it like a damper (reaction −b v). The seat unloads linearly from 2.9 s to 3.5 s.
    /// Newton: m v' = μ W_seat − b v, so the forward speed, and with it the feet's braking b v,
    /// peaks within the unloading, where the seat's push falls below b v. The applied convention's
    /// seat-off is that braking peak; the reaction's maximum is elsewhere.
    #[test]
    fn seat_off_on_the_applied_force_is_the_braking_peak_of_a_seat_propelled_rise() {
        let (hz, m, g, mu, b) = (1000.0, 70.0, 9.81, 0.3, 300.0);
        let n = 8000;
        let t = |i: usize| i as f64 / hz;
        // seat load: 60 % of the weight while seated, linear to 0 over the unloading
        let seat_share = |t: f64| 0.6 * ((3.5 - t) / 0.6).clamp(0.0, 1.0);
        let (mut v, mut fx, mut fy, mut mz) = (0.0, vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let w_seat = seat_share(t(i)) * m * g;
            let push = if t(i) >= 2.5 { mu * w_seat } else { 0.0 };
            v += (push - b * v) / m / hz;
            fx[i] = -b * v; // the reaction on the body: braking
                            // vertical: the feet take what the seat gives up, with a 60 N hump after seat-off
            let hump = if (3.5..4.1).contains(&t(i)) {
                60.0 * (std::f64::consts::PI * (t(i) - 3.5) / 0.6).sin()
            } else {
                0.0
            };
            fy[i] = (1.0 - seat_share(t(i))) * m * g + hump;
            // the trunk leans from 2.5 s: the moment about the plate rises smoothly
            mz[i] = 40.0 * ((t(i) - 2.5) / 1.5).clamp(0.0, 1.0).powi(2);
        }
        let knee: Vec<f64> = (0..800)
            .map(|k| {
                let t = k as f64 / 100.0;
                f64::to_radians(90.0 - 85.0 * ((t - 3.5) / 1.0).clamp(0.0, 1.0))
            })
            .collect();
        let peak = (0..n).max_by(|&i, &j| (-fx[i]).total_cmp(&-fx[j])).unwrap();
        assert!((2.9..=3.5).contains(&t(peak)), "braking peak at {} s", t(peak));
        let s = KraljSignals::new(hz, [&fx, &fy, &mz], 100.0, &knee);
        let e = detect(&s, &Rules::default(), Definition::Modified).unwrap();
        assert!((e.times_s[2] - t(peak)).abs() <= 1.0 / hz, "{:?}", e.times_s);
        assert!(
            (2.9..=3.5).contains(&e.times_s[2]),
            "seat-off {} s outside the unloading",
            e.times_s[2]
        );
        let reaction = Rules {
            seat_off: SeatOff::Reaction,
            ..Rules::default()
        };
        match detect(&s, &reaction, Definition::Modified) {
            Ok(r) => assert!(!(2.9..=3.5).contains(&r.times_s[2]), "{:?}", r.times_s),
            Err(reason) => {
                let reason = reason.to_string();
                assert!(reason.contains("out of order") || reason.contains("event3"), "{reason}")
            }
        }
    }

    /// The analytic trial with a slower braking triangle (1.5 to 7.5 s, deepest at 4.5 s) and F_Y
    /// overshooting body weight by up to 20 N over 5.5 to 6.3 s: the two definitions part where
    /// eqs 2.1 and 2.6 differ from eqs 4.12 and 4.13.
    #[test]
    fn the_original_definitions_differ_where_eqs_2_1_and_2_6_do() {
        let (mut fx, mut fy, mz, knee) = synthetic(5.0);
        for i in 0..fx.len() {
            let t = i as f64 / 1000.0;
            fx[i] = -(50.0 - 50.0 / 3.0 * (t - 4.5).abs()).max(0.0);
            if (5.5..6.3).contains(&t) {
                fy[i] += 20.0 * (std::f64::consts::PI * (t - 5.5) / 0.8).sin();
            }
        }
        let s = signals(&fx, &fy, &mz, &knee);
        let original = detect(&s, &Rules::default(), Definition::Original).unwrap().times_s;
        let modified = detect(&s, &Rules::default(), Definition::Modified).unwrap().times_s;
        // eq 2.1: |dFx/dt| = 50/3 N/s from 1.5 s (2.5 % of its p-p of 33.3 is 0.83), before the
        // M_Z onset at 2.158 s that eq 4.12 alone keeps
        assert!((original[0] - 1.5).abs() <= 1.5e-3, "{original:?}");
        assert!((modified[0] - (2.0 + 0.025f64.sqrt())).abs() <= 1.5e-3, "{modified:?}");
        // eq 4.13: F_Y >= 99 % of 525 N already at event4 (5.98 s): the next analog sample
        assert!((modified[5] - 5.981).abs() < 1.5e-3, "{modified:?}");
        // eq 2.6: |F_Y - 525| <= 5.25 N once 20 sin(pi (t - 5.5) / 0.8) <= 5.25 on the way down:
        // t = 5.5 + 0.8 (pi - asin 0.2625) / pi = 6.2324 s
        assert!((original[5] - 6.2324).abs() < 1.5e-3, "{original:?}");
        assert_eq!(original[1..5], modified[1..5]);
    }

    /// F_Y rising at 100 N/s from 2.0 s, before M_Z's onset at 2.158 s: in a recording event1 is
    /// not discernible; with simultaneous onsets (a predicted motion) it is the next sample.
    #[test]
    fn event1_may_start_with_event0_in_a_predicted_motion() {
        let (fx, mut fy, mz, knee) = synthetic(5.0);
        for (i, f) in fy.iter_mut().enumerate() {
            let t = i as f64 / 1000.0;
            if (2.0..4.0).contains(&t) {
                *f = 500.0 + 50.0 * (t - 2.0);
            }
        }
        let s = signals(&fx, &fy, &mz, &knee);
        let recorded = detect(&s, &Rules::default(), Definition::Modified)
            .unwrap_err()
            .to_string();
        assert!(recorded.contains("event1 not discernible"), "{recorded}");
        let rules = Rules {
            simultaneous_onsets: true,
            ..Rules::default()
        };
        let e = detect(&s, &rules, Definition::Modified).unwrap().times_s;
        let t0 = 2.0 + 0.025f64.sqrt();
        assert!(
            (e[0] - t0).abs() <= 1.5e-3 && (e[1] - (e[0] + 1e-3)).abs() < 1e-9,
            "{e:?}"
        );
        assert!((e[2] - 4.5).abs() <= 1e-9, "{e:?}");
    }

    /// A predicted motion's contact loss is its seat-off: event2 at 4.8 s instead of F_X's maximum
    /// at 4.5 s, event3 still F_Y's steepest fall after it (5.25 s, worked in [`synthetic`]); a
    /// contact loss before event1 is out of order and says it was the contact loss.
    #[test]
    fn a_predicted_motion_leaves_the_seat_at_its_contact_loss() {
        let (fx, fy, mz, knee) = synthetic(5.0);
        let s = signals(&fx, &fy, &mz, &knee);
        let at = |k: usize| Rules {
            contact_loss: Some(k),
            ..Rules::default()
        };
        let plain = detect(&s, &Rules::default(), Definition::Modified).unwrap().times_s;
        let e = detect(&s, &at(4800), Definition::Modified).unwrap().times_s;
        assert!(
            (plain[2] - 4.5).abs() < 1e-9 && (e[2] - 4.8).abs() < 1e-9,
            "{plain:?} {e:?}"
        );
        assert!((e[3] - 5.25).abs() <= 1e-3, "{e:?}");
        assert_eq!((e[0], e[1], e[4], e[5]), (plain[0], plain[1], plain[4], plain[5]));
        let early = detect(&s, &at(2100), Definition::Modified).unwrap_err().to_string();
        assert!(early.contains("seat-off (event2, contact loss) at 2.100 s"), "{early}");
    }

    #[test]
    fn rejections_name_the_reason() {
        let (fx, fy, mut mz, knee) = synthetic(5.0);
        for (i, v) in mz.iter_mut().enumerate() {
            *v += 0.5 * ((i as f64 / 1000.0 - 0.25) * 6.0).sin(); // movement while sitting, fastest at 0.25 s
        }
        let s = signals(&fx, &fy, &mz, &knee);
        let r = detect(&s, &Rules::default(), Definition::Modified)
            .unwrap_err()
            .to_string();
        assert!(r.contains("event0") && r.contains("not discernible"), "{r}");

        let (mut fx, fy, mz, knee) = synthetic(5.0);
        fx[2600] = -80.0; // the feet push the plate forward before event1: max F_X out of order
        let s = signals(&fx, &fy, &mz, &knee);
        let r = detect(&s, &Rules::default(), Definition::Modified)
            .unwrap_err()
            .to_string();
        assert!(r.contains("out of order"), "{r}");

        let (fx, fy, mz, mut knee) = synthetic(5.0);
        let n = knee.len();
        knee[n - 50] = 10f64.to_radians();
        let s = signals(&fx, &fy, &mz, &knee);
        let r = detect(&s, &Rules::default(), Definition::Modified)
            .unwrap_err()
            .to_string();
        assert!(r.contains("standing not quiet"), "{r}");
    }
}
