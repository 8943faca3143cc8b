//! Composite paths (section 3.2.1, Figure 3.3): quiet sitting, motion, quiet standing on a fixed
//! window. The motion component is a Bézier curve whose first two control points hold the sitting
//! value and last two the standing value, so the path is C1 at both joins (dv/dt = 0 there). Its time
//! coordinates come from positive interval shares, each a floor plus a softmax part
//! (d_j = span · (f/n + (1 − f) e^θj / Σ e^θk), f = [`FLOOR_SHARE`]), so they increase strictly for
//! every θ: eq 3.10 holds by construction, never by penalty. The floor keeps an optimiser from
//! collapsing an interval (where the curve's acceleration explodes and its gradient vanishes), and
//! survives degree elevation: eq 3.13 turns intervals of at least f·span/n into intervals of at least
//! f·span/(n + 1), so an elevated path is represented exactly.

use super::bezier::Sampler;
use super::Bezier;
use rayon::prelude::*;

/// Times per parallel chunk of [`Path::values_at`] and [`Path::partials_at`] (each chunk inverts
/// t -> u from its own start: a few Newton steps more per chunk).
const CHUNK: usize = 64;

/// Where a time falls on a path: before the motion component, after it, or inside it (with the
/// chunk's sampler of the motion component).
enum At<'s> {
    Sitting,
    Standing,
    Motion(&'s mut Sampler, f64),
}

/// Largest spread of the interval logits that is honoured (e^−30 ≈ 1e-13).
const LOGIT_RANGE: f64 = 30.0;

/// Share of the motion span divided evenly among the intervals as their floor (a choice of this
/// implementation, not of the thesis: with a tenth, the cubic's intervals last at least 0.13 s and a
/// degree-10 curve's 0.04 s on the 4 s motion span).
pub const FLOOR_SHARE: f64 = 0.1;

/// The time window of a prediction, s: `window_s` in all (5 s), of which the first and last
/// `rest_s` (0.5 s each) are quiet sitting and quiet standing (section 3.2.1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Window {
    pub window_s: f64,
    pub rest_s: f64,
}

impl Window {
    /// Start and end of the motion component, s.
    pub fn motion_span(&self) -> (f64, f64) {
        (self.rest_s, self.window_s - self.rest_s)
    }
}

/// One coordinate's path (hip X or Y in m, or HAT inclination in rad).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Path {
    pub window: Window,
    /// Quiet-sitting value (eq 3.9: the value during the whole sitting component).
    pub sit: f64,
    /// Quiet-standing value.
    pub stand: f64,
    /// θ_j of the motion component's intervals (one per interval, degree many); any real numbers.
    pub time_logits: Vec<f64>,
    /// Values of the motion control points between the two sitting and the two standing ones
    /// (degree − 3 of them; none for the initial cubic).
    pub interior_values: Vec<f64>,
}

impl Path {
    /// The initial path of Figure 3.3: a cubic motion component from `sit` to `stand` whose two
    /// intermediate points sit at times `t1_s` < `t2_s` inside the motion span (s).
    ///
    /// ```
    /// use sts_lab::motion::{Path, Window};
    /// let w = Window { window_s: 5.0, rest_s: 0.5 };
    /// let p = Path::initial(w, 0.10, 0.25, 1.5, 2.5);
    /// assert_eq!(p.value_at(0.2), (0.10, 0.0, 0.0));      // sitting
    /// assert_eq!(p.value_at(4.8), (0.25, 0.0, 0.0));      // standing
    /// assert!((p.motion().points[1][0] - 1.5).abs() < 1e-12);
    /// ```
    pub fn initial(window: Window, sit: f64, stand: f64, t1_s: f64, t2_s: f64) -> Path {
        let (a, b) = window.motion_span();
        Path {
            window,
            sit,
            stand,
            time_logits: logits(&[t1_s - a, t2_s - t1_s, b - t2_s], b - a),
            interior_values: Vec::new(),
        }
    }

    /// A motion component of degree `times_s.len() + 1` from `sit` to `stand` whose inner control
    /// points sit at the increasing `times_s` (s, inside the motion span, each interval at least its
    /// floor: [`FLOOR_SHARE`]) with the values `interior_values` between the two sitting and the two
    /// standing points (degree − 3 of them).
    ///
    /// ```
    /// use sts_lab::motion::{Path, Window};
    /// let w = Window { window_s: 5.0, rest_s: 0.5 };
    /// let p = Path::through(w, 0.1, 0.3, &[1.0, 2.0, 3.0, 4.0], &[0.1, 0.3]);
    /// assert_eq!(p.degree(), 5);
    /// let t = p.times();
    /// assert!((t[2] - 2.0).abs() < 1e-12 && (t[3] - 3.0).abs() < 1e-12);
    /// ```
    pub fn through(window: Window, sit: f64, stand: f64, times_s: &[f64], interior_values: &[f64]) -> Path {
        let (a, b) = window.motion_span();
        let ends: Vec<f64> = std::iter::once(a).chain(times_s.iter().copied()).chain([b]).collect();
        let d: Vec<f64> = ends.windows(2).map(|w| w[1] - w[0]).collect();
        Path {
            window,
            sit,
            stand,
            time_logits: logits(&d, b - a),
            interior_values: interior_values.to_vec(),
        }
    }

    /// Degree of the motion component.
    pub fn degree(&self) -> usize {
        self.time_logits.len()
    }

    /// Time coordinates of the motion component, s (strictly increasing for any θ).
    pub fn times(&self) -> Vec<f64> {
        let (a, b) = self.window.motion_span();
        let (_, w) = self.interval_weights();
        let total: f64 = w.iter().sum();
        let floor = FLOOR_SHARE / w.len() as f64;
        let mut acc = 0.0;
        let mut out = vec![a];
        for wj in &w[..w.len() - 1] {
            acc += floor + (1.0 - FLOOR_SHARE) * wj / total;
            out.push(a + (b - a) * acc);
        }
        out.push(b);
        out
    }

    /// The largest logit θ_top and each interval's softmax weight relative to it,
    /// w_j = e^max(θ_j − θ_top, −R): no overflow, and no interval underflows to zero in f64 (the
    /// shortest is about 1e-13 of the span).
    fn interval_weights(&self) -> (f64, Vec<f64>) {
        let top = self.time_logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w = self
            .time_logits
            .iter()
            .map(|t| (t - top).max(-LOGIT_RANGE).exp())
            .collect();
        (top, w)
    }

    /// The motion component as a Bézier curve of (time s, value).
    pub fn motion(&self) -> Bezier {
        let t = self.times();
        let n = self.degree();
        let value = |i: usize| match i {
            0 | 1 => self.sit,
            i if i + 1 >= n => self.stand,
            i => self.interior_values[i - 2],
        };
        Bezier::new((0..=n).map(|i| [t[i], value(i)]).collect())
    }

    /// Value, dv/dt and d²v/dt² at `t_s` (s); constant before and after the motion component.
    pub fn value_at(&self, t_s: f64) -> (f64, f64, f64) {
        self.values_at(&[t_s])[0]
    }

    /// [`Path::value_at`] at each of `times_s` (s); fastest when the times increase.
    ///
    /// ```
    /// use sts_lab::motion::{Path, Window};
    /// let p = Path::initial(Window { window_s: 5.0, rest_s: 0.5 }, 0.1, 0.3, 1.2, 2.0);
    /// let v = p.values_at(&[0.0, 2.5, 5.0]);
    /// assert_eq!((v[0].0, v[2].0), (0.1, 0.3));
    /// assert_eq!(v[1], p.value_at(2.5));
    /// ```
    pub fn values_at(&self, times_s: &[f64]) -> Vec<(f64, f64, f64)> {
        self.sampled(times_s, |at| match at {
            At::Sitting => (self.sit, 0.0, 0.0),
            At::Standing => (self.stand, 0.0, 0.0),
            At::Motion(sampler, t) => sampler.value_at(t),
        })
    }

    /// `f` at each of `times_s` (s), in order: in parallel over fixed chunks of [`CHUNK`] times,
    /// each with its own sampler (so the result does not depend on the number of threads).
    fn sampled<T: Send>(&self, times_s: &[f64], f: impl Fn(At) -> T + Sync) -> Vec<T> {
        let (a, b) = self.window.motion_span();
        let motion = self.motion();
        times_s
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut sampler = motion.sampler();
                chunk
                    .iter()
                    .map(|&t| match t {
                        _ if t <= a => f(At::Sitting),
                        _ if t >= b => f(At::Standing),
                        _ => f(At::Motion(&mut sampler, t)),
                    })
                    .collect::<Vec<T>>()
            })
            .collect()
    }

    /// The parameters, in the order of [`Path::partials_at`]: time logits, interior values, sit, stand.
    pub fn parameter_count(&self) -> usize {
        self.time_logits.len() + self.interior_values.len() + 2
    }

    /// ∂(value, dv/dt, d²v/dt²)/∂(parameter) at each of `times_s` (s): per time, one triple per
    /// parameter in the order time logits θ_j, interior values, sit, stand. Exact: the control
    /// partials of [`crate::motion::bezier::Sampler::partials_at`] through the softmax of the
    /// interval shares.
    ///
    /// ```
    /// use sts_lab::motion::{Path, Window};
    /// let p = Path::initial(Window { window_s: 5.0, rest_s: 0.5 }, 0.1, 0.3, 1.2, 2.0);
    /// let d = p.partials_at(&[0.2, 4.8]);
    /// assert_eq!(d[0][p.parameter_count() - 2], [1.0, 0.0, 0.0]); // sitting: the value is sit
    /// assert_eq!(d[1][p.parameter_count() - 1], [1.0, 0.0, 0.0]); // standing: the value is stand
    /// ```
    pub fn partials_at(&self, times_s: &[f64]) -> Vec<Vec<[f64; 3]>> {
        let (n, interior) = (self.degree(), self.interior_values.len());
        let (sit, stand) = (n + interior, n + interior + 1);
        let time_rates = self.time_rates();
        self.sampled(times_s, |at| {
            let mut out = vec![[0.0; 3]; self.parameter_count()];
            match at {
                At::Sitting => out[sit][0] = 1.0,
                At::Standing => out[stand][0] = 1.0,
                At::Motion(sampler, t) => {
                    let c = sampler.partials_at(t);
                    for (i, value) in c.value.iter().enumerate() {
                        let owner = match i {
                            0 | 1 => sit,
                            i if i + 1 >= n => stand,
                            i => n + i - 2,
                        };
                        (0..3).for_each(|k| out[owner][k] += value[k]);
                    }
                    for (i, rates) in time_rates.iter().enumerate() {
                        for (m, r) in rates.iter().enumerate() {
                            (0..3).for_each(|k| out[m][k] += c.time[i][k] * r);
                        }
                    }
                }
            }
            out
        })
    }

    /// ∂t_i/∂θ_m of the control times of [`Path::times`] (s): row i per control point, column m per
    /// logit. t_i = a + span Σ_(j<i) (f/n + (1 − f) s_j) with s_j = w_j / W, w_j = e^max(θ_j − θ_top, −R).
    fn time_rates(&self) -> Vec<Vec<f64>> {
        let (a, b) = self.window.motion_span();
        let n = self.degree();
        let (top, w) = self.interval_weights();
        let argmax = self.time_logits.iter().position(|&t| t == top).unwrap_or(0);
        let total: f64 = w.iter().sum();
        // ∂w_j/∂θ_m = w_j (δ_jm − δ_m,top) where θ_j is honoured, else 0
        let dw = |j: usize, m: usize| {
            let honoured = self.time_logits[j] - top > -LOGIT_RANGE;
            let delta = |x: bool| if x { 1.0 } else { 0.0 };
            if honoured {
                w[j] * (delta(j == m) - delta(m == argmax))
            } else {
                0.0
            }
        };
        let dtotal: Vec<f64> = (0..n).map(|m| (0..n).map(|k| dw(k, m)).sum()).collect();
        let ds = |j: usize, m: usize| (dw(j, m) - w[j] / total * dtotal[m]) / total;
        let scale = (b - a) * (1.0 - FLOOR_SHARE);
        // t_0 and t_n are the span's ends; each time between adds its interval's share
        let mut rates: Vec<Vec<f64>> = vec![vec![0.0; n]];
        for i in 1..n {
            let row = rates[i - 1]
                .iter()
                .enumerate()
                .map(|(m, r)| r + scale * ds(i - 1, m))
                .collect();
            rates.push(row);
        }
        rates.push(vec![0.0; n]);
        rates
    }

    /// The same path with the motion component one degree higher (eq 3.13); the curve is unchanged.
    ///
    /// ```
    /// use sts_lab::motion::{Path, Window};
    /// let p = Path::initial(Window { window_s: 5.0, rest_s: 0.5 }, 0.1, 0.3, 1.2, 2.0);
    /// let e = p.elevate();
    /// assert_eq!((e.degree(), e.interior_values.len()), (4, 1));
    /// assert!((e.value_at(1.7).0 - p.value_at(1.7).0).abs() < 1e-12);
    /// ```
    pub fn elevate(&self) -> Path {
        let up = self.motion().elevate();
        let n = up.degree();
        Path {
            window: self.window,
            sit: self.sit,
            stand: self.stand,
            time_logits: logits(
                &up.points.windows(2).map(|w| w[1][0] - w[0][0]).collect::<Vec<_>>(),
                self.window.motion_span().1 - self.window.motion_span().0,
            ),
            interior_values: (2..n - 1).map(|i| up.points[i][1]).collect(),
        }
    }
}

/// The logits θ_j of intervals `d_s` (s) that fill a motion span of `span_s` (s): the inverse of the
/// shares of [`Path::times`] (up to a common constant); an interval at its floor gets the lowest
/// logit honoured.
fn logits(d_s: &[f64], span_s: f64) -> Vec<f64> {
    let floor = FLOOR_SHARE / d_s.len() as f64;
    d_s.iter()
        .map(|d| (d / span_s - floor).max(0.0).ln().max(-LOGIT_RANGE))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window() -> Window {
        Window {
            window_s: 5.0,
            rest_s: 0.5,
        }
    }

    #[test]
    fn times_increase_strictly_for_any_logits() {
        let mut p = Path::initial(window(), 0.0, 1.0, 1.0, 2.0);
        for logits in [
            vec![-30.0, 0.0, 30.0],
            vec![5.0, 5.0, 5.0],
            vec![700.0, -700.0, 0.0],
            vec![-1e300, 1e300, -1e300],
        ] {
            p.time_logits = logits;
            let t = p.times();
            assert!(p.motion().times_increase(), "{t:?}");
            assert_eq!((t[0], t[3]), (0.5, 4.5));
        }
    }

    /// Each interval keeps at least its floor, FLOOR_SHARE · span / n, whatever the logits.
    #[test]
    fn intervals_keep_their_floor() {
        let mut p = Path::initial(window(), 0.0, 1.0, 1.0, 2.0).elevate();
        p.time_logits = vec![-50.0, 20.0, -3.0, 40.0];
        let floor = FLOOR_SHARE * 4.0 / 4.0;
        let t = p.times();
        assert!(t.windows(2).all(|w| w[1] - w[0] >= floor - 1e-12), "{t:?}");
        assert!((t[1] - t[0] - floor).abs() < 1e-12 && (t[4] - t[3] - (floor + 0.9 * 4.0)).abs() < 1e-7);
        // the initial cubic puts its intermediate points where asked
        let q = Path::initial(window(), 0.0, 1.0, 1.7, 3.1);
        assert!((q.times()[1] - 1.7).abs() < 1e-12 && (q.times()[2] - 3.1).abs() < 1e-12);
    }

    #[test]
    fn elevation_leaves_the_whole_path_unchanged() {
        let mut p = Path::initial(window(), 0.12, 0.31, 1.1, 2.4);
        for _ in 0..4 {
            p = p.elevate();
        }
        p.interior_values
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v += 0.05 * (i as f64).sin());
        let e = p.elevate().elevate();
        for i in 0..1000 {
            let t = 5.0 * i as f64 / 999.0;
            let (a, b) = (p.value_at(t), e.value_at(t));
            assert!((a.0 - b.0).abs() < 1e-12, "t {t}");
        }
    }

    /// C1 at the joins: the value and dv/dt of the motion component tend to the rest values at 0.5 s
    /// and 4.5 s.
    #[test]
    fn c1_at_the_joins() {
        let mut p = Path::initial(window(), 0.12, 0.31, 1.1, 2.4).elevate().elevate();
        p.interior_values = vec![0.5, -0.2];
        for (t, v) in [(0.5 + 1e-7, 0.12), (4.5 - 1e-7, 0.31)] {
            let (value, dv, _) = p.value_at(t);
            assert!((value - v).abs() < 1e-6, "value {value} at {t}");
            assert!(dv.abs() < 1e-3, "dv/dt {dv} at {t}");
        }
    }

    /// Every parameter's partials against fourth-order central differences of the path moved by
    /// that parameter alone, at times inside and outside the motion component.
    #[test]
    fn partials_match_finite_differences() {
        let mut p = Path::initial(window(), 0.12, 0.31, 1.1, 2.4)
            .elevate()
            .elevate()
            .elevate();
        p.interior_values = vec![0.5, -0.2, 0.35];
        p.time_logits = vec![-0.4, 0.3, 1.1, -0.8, 0.2, 0.0];
        let times: Vec<f64> = (0..=60).map(|k| 5.0 * k as f64 / 60.0 + 0.003).collect();
        let exact = p.partials_at(&times);
        let h = 1e-4;
        for m in 0..p.parameter_count() {
            let at = |d: f64| {
                let mut q = p.clone();
                let (n, i) = (q.time_logits.len(), q.interior_values.len());
                match m {
                    _ if m < n => q.time_logits[m] += d,
                    _ if m < n + i => q.interior_values[m - n] += d,
                    _ if m == n + i => q.sit += d,
                    _ => q.stand += d,
                }
                q.values_at(&times)
            };
            let (p2, p1, m1, m2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
            for (k, e) in exact.iter().enumerate() {
                let f = |v: &[(f64, f64, f64)], c: usize| [v[k].0, v[k].1, v[k].2][c];
                for (c, want) in e[m].iter().enumerate() {
                    let fd = (-f(&p2, c) + 8.0 * f(&p1, c) - 8.0 * f(&m1, c) + f(&m2, c)) / (12.0 * h);
                    let scale = want.abs().max(1.0);
                    assert!(
                        (fd - want).abs() < 1e-6 * scale,
                        "t {} parameter {m} k {c}: {fd} vs {want}",
                        times[k]
                    );
                }
            }
        }
    }

    /// Sampling in parallel chunks gives the same values and partials, to the bit, in a pool of one
    /// thread and of three, and each time's value is the curve's own there (its own sampler started
    /// afresh, de Casteljau's point at the inverted u) across every chunk boundary.
    #[test]
    fn chunked_sampling_is_independent_of_the_threads() {
        let mut p = Path::initial(window(), 0.12, 0.31, 1.1, 2.4).elevate().elevate();
        p.interior_values = vec![0.5, -0.2];
        p.time_logits = vec![-0.4, 0.3, 1.1, -0.8, 0.2];
        let times: Vec<f64> = (0..=500).map(|k| 0.01 * k as f64).collect();
        let in_pool = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| (p.values_at(&times), p.partials_at(&times)))
        };
        let (one, three) = (in_pool(1), in_pool(3));
        assert_eq!(one, three);
        let motion = p.motion();
        let (a, b) = p.window.motion_span();
        for (k, &t) in times.iter().enumerate().filter(|(_, t)| **t > a && **t < b) {
            let alone = motion.value_at(t);
            let v = one.0[k];
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1.0);
            assert!(
                close(v.0, alone.0) && close(v.1, alone.1) && close(v.2, alone.2),
                "t {t}: {v:?} vs {alone:?}"
            );
            let point = motion.eval(motion.u_at(t));
            assert!((point[0] - t).abs() < 1e-12 && (point[1] - v.0).abs() < 1e-12, "t {t}");
        }
    }
}
