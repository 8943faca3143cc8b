//! The controls of a prediction (section 3.2.1): the three composite Bézier paths, their free
//! parameters for the optimiser, and the initial paths of Figure 3.3 the routine starts from.

use super::{evaluate, PredictModel};
use crate::motion::{Path, Window};
use crate::numeric::bisect;

/// The three paths: hip X, hip Y (m, relative to the ankle) and HAT inclination (rad).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controls {
    pub paths: [Path; 3],
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Smallest compression fraction the sitting-height logit represents (keeps the logit finite).
const FRACTION_FLOOR: f64 = 1e-9;

impl Controls {
    /// The free parameters, in a fixed order: per path its time logits then interior values; then
    /// the sitting hip height as a logit of the tissue compression (section 3.2.1: bounded so that
    /// the ITs stay in contact: 0 < compression < L) and the standing hip AP position (m).
    pub fn params(&self, model: &PredictModel) -> Vec<f64> {
        let mut p: Vec<f64> = self
            .paths
            .iter()
            .flat_map(|q| q.time_logits.iter().chain(&q.interior_values).copied())
            .collect();
        let (low, touch) = model.sitting_hip_range_m(self.paths[2].sit);
        let f = ((touch - self.paths[1].sit) / (touch - low)).clamp(FRACTION_FLOOR, 1.0 - FRACTION_FLOOR);
        p.push((f / (1.0 - f)).ln());
        p.push(self.paths[0].stand);
        p
    }

    /// The controls with the parameters `p` (same layout as [`Controls::params`]).
    pub fn with_params(&self, p: &[f64], model: &PredictModel) -> Controls {
        let mut out = self.clone();
        let mut k = 0;
        for q in out.paths.iter_mut() {
            for v in q.time_logits.iter_mut().chain(q.interior_values.iter_mut()) {
                *v = p[k];
                k += 1;
            }
        }
        out.paths[1].sit = model.sitting_hip_m(out.paths[2].sit, sigmoid(p[k]));
        out.paths[0].stand = p[k + 1];
        out.paths[1].stand = model.standing_hip_m(p[k + 1]);
        out
    }

    /// ∂(path values)/∂p_i at `times_s` (s) for every parameter of [`Controls::params`] (same
    /// order), `p` being these controls' parameters: per parameter the paths it moves (index 0-2),
    /// each with (∂value, ∂dv/dt, ∂d²v/dt²) per time. Exact ([`Path::partials_at`]); the sitting
    /// logit moves the sitting hip height through the sigmoid, the standing AP position moves the
    /// standing hip height along the leg's circle too.
    pub fn param_rates(&self, model: &PredictModel, p: &[f64], times_s: &[f64]) -> Vec<Vec<(usize, Vec<[f64; 3]>)>> {
        let partials = self.paths.each_ref().map(|q| q.partials_at(times_s));
        let column = |j: usize, local: usize, scale: f64| {
            let rates = partials[j].iter().map(|row| row[local].map(|x| x * scale)).collect();
            (j, rates)
        };
        let own = |j: usize| self.paths[j].time_logits.len() + self.paths[j].interior_values.len();
        let mut out: Vec<Vec<(usize, Vec<[f64; 3]>)>> = (0..3)
            .flat_map(|j| (0..own(j)).map(move |local| (j, local)))
            .map(|(j, local)| vec![column(j, local, 1.0)])
            .collect();
        let k = out.len();
        let (low, touch) = model.sitting_hip_range_m(self.paths[2].sit);
        let s = sigmoid(p[k]);
        out.push(vec![column(1, own(1), -(touch - low) * s * (1.0 - s))]);
        out.push(vec![
            column(0, own(0) + 1, 1.0),
            column(1, own(1) + 1, model.standing_hip_rate(p[k + 1])),
        ]);
        out
    }

    /// Every path one degree higher (eq 3.13); the motion is unchanged.
    pub fn elevate(&self) -> Controls {
        Controls {
            paths: self.paths.clone().map(|q| q.elevate()),
        }
    }
}

/// The initial paths of Figure 3.3 on `window`: cubic motion components from the model's sitting to
/// its standing values, both intermediate points of every path at the same shares of the motion
/// span; the sitting hip height compresses the buttocks by the initial share, and the standing hip
/// height is that of the leg with the standing knee flexion.
///
/// ```
/// use sts_lab::contact::Spring;
/// use sts_lab::motion::Window;
/// use sts_lab::predict::{controls::initial_controls, PredictModel};
/// let m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
/// let c = initial_controls(&m, Window { window_s: 5.0, rest_s: 0.5 });
/// let (low, touch) = m.sitting_hip_range_m(c.paths[2].sit);
/// assert!(c.paths[1].sit > low && c.paths[1].sit < touch);     // ITs on the seat
/// assert!(c.paths[1].stand < m.chain.leg.length_m + m.chain.thigh.length_m);
/// ```
pub fn initial_controls(model: &PredictModel, window: Window) -> Controls {
    let ip = &model.initial_paths;
    let [t1, t2] = intermediate_times(model, window);
    let hat = ip
        .sitting_hat_fixed_rad
        .unwrap_or_else(|| relaxed_sitting_hat_rad(model, window));
    Controls {
        paths: [
            Path::initial(window, ip.sitting_hip_x_m, ip.standing_hip_x_m, t1, t2),
            Path::initial(
                window,
                model.sitting_hip_m(hat, ip.sitting_compression),
                model.standing_hip_m(ip.standing_hip_x_m),
                t1,
                t2,
            ),
            Path::initial(window, hat, ip.standing_hat_rad, t1, t2),
        ],
    }
}

/// Times (s) of the initial paths' two intermediate control points on `window`.
fn intermediate_times(model: &PredictModel, window: Window) -> [f64; 2] {
    let (a, b) = window.motion_span();
    model.initial_paths.intermediate_shares.map(|f| a + f * (b - a))
}

/// The relaxed sitting HAT inclination (rad): the one at which quiet sitting needs no active hip
/// moment, the hip at the initial paths' sitting AP position with the buttocks compressed by their
/// initial share, bisected on [`InitialPaths::sitting_hat_range_rad`](super::model::InitialPaths)
/// (the end nearer balance when the moment keeps its sign there). The thesis takes the sitting
/// posture from Nuzik et al. [58], not in this project's sources; a HAT that needs an active hip
/// moment makes every optimum recline at once, so event0 falls on the end of quiet sitting.
///
/// ```
/// use sts_lab::contact::Spring;
/// use sts_lab::motion::Window;
/// use sts_lab::predict::{evaluate::evaluate, controls::{initial_controls, relaxed_sitting_hat_rad}, PredictModel};
/// let m = PredictModel::thesis(0.46, Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
/// let w = Window { window_s: 5.0, rest_s: 0.5 };
/// let hat = relaxed_sitting_hat_rad(&m, w);
/// let c = initial_controls(&m, w);
/// assert_eq!(c.paths[2].sit, hat);
/// // quiet sitting in the initial paths needs no active hip moment (per leg, N m)
/// assert!(evaluate(&m, &c.paths).samples[0].active_nm[2].abs() < 1e-9);
/// ```
pub fn relaxed_sitting_hat_rad(model: &PredictModel, window: Window) -> f64 {
    let ip = &model.initial_paths;
    let [t1, t2] = intermediate_times(model, window);
    let still = |v: f64| Path::initial(window, v, v, t1, t2);
    let hip_active = |hat: f64| {
        let hip_y = model.sitting_hip_m(hat, ip.sitting_compression);
        let paths = [still(ip.sitting_hip_x_m), still(hip_y), still(hat)];
        evaluate(model, &paths).samples[0].active_nm[2]
    };
    let [lo, hi] = ip.sitting_hat_range_rad;
    bisect(hip_active, lo, hi).unwrap_or(if hip_active(lo).abs() < hip_active(hi).abs() {
        lo
    } else {
        hi
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> PredictModel {
        PredictModel::thesis(
            0.46,
            crate::contact::Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 34.0,
            },
            371.0,
            1.0,
            1.3e3,
        )
        .unwrap()
    }

    /// Cubic paths from a sitting posture (ITs half way into the tissue) to a standing one.
    fn controls(model: &PredictModel) -> Controls {
        let (low, touch) = model.sitting_hip_range_m(0.10);
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        Controls {
            paths: [
                Path::initial(w, -0.36, 0.03, 1.5, 2.0),
                Path::initial(w, 0.5 * (low + touch), 0.80, 1.5, 2.2),
                Path::initial(w, 0.10, 0.05, 1.2, 2.0),
            ],
        }
    }

    /// Every parameter's exact path rates against fourth-order central differences of the paths
    /// the parameter moves, the sitting logit and the standing AP position included.
    #[test]
    fn param_rates_match_finite_differences() {
        let model = model();
        let c = controls(&model).elevate().elevate();
        let mut p = c.params(&model);
        p.iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v += 0.05 * (i as f64).sin());
        let c = c.with_params(&p, &model);
        let times: Vec<f64> = (0..=50).map(|k| 0.1 * k as f64 + 0.002).collect();
        let rates = c.param_rates(&model, &p, &times);
        assert_eq!(rates.len(), p.len());
        let h = 1e-4;
        for (i, moved) in rates.iter().enumerate() {
            let at = |d: f64| {
                let mut q = p.clone();
                q[i] += d;
                let paths = c.with_params(&q, &model).paths;
                paths.map(|path| path.values_at(&times))
            };
            let (p2, p1, m1, m2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
            for j in 0..3 {
                let exact = moved.iter().find(|(owner, _)| *owner == j).map(|(_, r)| r);
                for k in 0..times.len() {
                    let f = |v: &[Vec<(f64, f64, f64)>; 3], c: usize| [v[j][k].0, v[j][k].1, v[j][k].2][c];
                    for comp in 0..3 {
                        let fd = (-f(&p2, comp) + 8.0 * f(&p1, comp) - 8.0 * f(&m1, comp) + f(&m2, comp)) / (12.0 * h);
                        let e = exact.map_or(0.0, |r| r[k][comp]);
                        assert!(
                            (fd - e).abs() < 1e-6 * e.abs().max(1.0),
                            "param {i} path {j} t {} comp {comp}: {fd} vs {e}",
                            times[k]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn params_round_trip_and_elevation_keep_the_motion() {
        let model = model();
        let c = controls(&model);
        let (low, _) = model.sitting_hip_range_m(0.10);
        let p = c.params(&model);
        assert_eq!(p.len(), 3 * 3 + 2);
        let back = c.with_params(&p, &model);
        assert!((back.paths[1].sit - c.paths[1].sit).abs() < 1e-12);
        // any logit keeps the ITs in contact: the sitting hip between the two heights
        let mut far = p.clone();
        far[9] = 40.0;
        assert!(c.with_params(&far, &model).paths[1].sit >= low);
        let e = c.elevate();
        assert_eq!(e.params(&model).len(), 3 * (4 + 1) + 2);
        for k in 0..=50 {
            let t = 0.1 * k as f64;
            for i in 0..3 {
                assert!((e.paths[i].value_at(t).0 - c.paths[i].value_at(t).0).abs() < 1e-12);
            }
        }
    }
}
