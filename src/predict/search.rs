//! Global search per case: the routine of Figure 3.4 is a local method, so one start answers with
//! the local optimum its path happens to reach. A case therefore runs a deterministic portfolio of
//! starts: section 3.2's cubic, the cubic with its two intermediate points at other shares of the
//! motion span, time-scaled starts whose rise lasts a given span, and (in a sweep) the optima of the
//! neighbouring cases. Every start runs the feasibility stage; the cheapest feasible ones go on to
//! the degree loop, and the case reports the cheapest motion found, ties broken by the order of the
//! starts, with every distinct local optimum beside it.

use super::controls::{initial_controls, Controls};
use super::routine::{descend, feasible_start, muscles_solvable, Prediction, RoutineSettings};
use super::termination::Termination;
use super::PredictModel;
use crate::motion::{Path, Window, FLOOR_SHARE};
use crate::numeric::bisect;
use rayon::prelude::*;

/// `[predict.search]`: the portfolio of starts of every case; a key left out takes the default.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchSettings {
    /// Further cubic starts: section 3.2's cubic with its two intermediate points at these shares
    /// (0-1, increasing) of the motion span.
    pub shares: Vec<[f64; 2]>,
    /// Time-scaled starts: from the cubic's sitting to its standing values over about this span
    /// (s, 10 % to 90 % of the change), centred where the cubic's change is half done.
    pub rise_spans_s: Vec<f64>,
    /// At most this many feasible starts, the cheapest after the feasibility stage (ties in the
    /// order of the starts), go on to the degree loop.
    pub keep: usize,
    /// In a sweep, at most this many passes in which every case is also started from the optima
    /// of its neighbours along each numeric axis (0: none); the passes stop when no case improves.
    pub continuation_passes: usize,
}

/// Most continuation passes a sweep may ask for.
pub const MAX_PASSES: usize = 20;

impl Default for SearchSettings {
    /// The portfolio of the embedded experiments/default.toml.
    fn default() -> Self {
        SearchSettings {
            shares: vec![[0.6, 0.9]],
            rise_spans_s: vec![1.5],
            keep: 3,
            continuation_passes: 4,
        }
    }
}

/// Most starts a portfolio may have (each runs a feasibility stage).
pub const MAX_STARTS: usize = 64;

impl SearchSettings {
    /// Every setting in its valid range, or the name of the first that is not.
    ///
    /// ```
    /// use sts_lab::predict::search::SearchSettings;
    /// let mut s = SearchSettings::default();
    /// assert_eq!(s.check(), Ok(()));
    /// s.shares.push([0.8, 0.2]);
    /// assert_eq!(s.check(), Err("search.shares"));
    /// ```
    pub fn check(&self) -> std::result::Result<(), &'static str> {
        let ok = |c: bool, name| if c { Ok(()) } else { Err(name) };
        let share = |f: f64| f > 0.0 && f < 1.0;
        ok(
            self.shares.iter().all(|[a, b]| share(*a) && share(*b) && a < b),
            "search.shares",
        )?;
        // a rise longer than the 4 s motion span cannot be placed in it
        ok(
            self.rise_spans_s.iter().all(|d| *d > 0.0 && *d <= 4.0),
            "search.rise_spans_s",
        )?;
        ok(
            1 + self.shares.len() + self.rise_spans_s.len() <= MAX_STARTS,
            "search.shares",
        )?;
        ok(self.keep >= 1, "search.keep")?;
        ok(self.continuation_passes <= MAX_PASSES, "search.continuation_passes")
    }
}

/// Where a start comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// Section 3.2's cubic (Figure 3.3) with the model's intermediate shares.
    Thesis,
    /// The cubic with its intermediate points at other shares of the motion span.
    Shares([f64; 2]),
    /// A time-scaled start: the requested rise span and the one it has, s.
    RiseSpan { requested_s: f64, actual_s: f64 },
    /// The optimum of another case (a neighbour in a sweep), by name.
    Neighbour(String),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Thesis => f.write_str("thesis cubic"),
            Origin::Shares([a, b]) => write!(f, "cubic at shares {a}/{b}"),
            Origin::RiseSpan { requested_s, actual_s } => {
                write!(f, "rise over {requested_s} s (degree 5, {actual_s:.2} s)")
            }
            Origin::Neighbour(name) => write!(f, "optimum of {name}"),
        }
    }
}

/// One start of a portfolio.
#[derive(Debug, Clone)]
pub struct StartPoint {
    pub origin: Origin,
    pub controls: Controls,
}

/// The portfolio of `settings` for `model` on `window`: the thesis cubic first, then the cubics at
/// other shares, then the time-scaled starts, then `extra` (a sweep's neighbours), in that order.
pub fn portfolio(
    model: &PredictModel,
    window: Window,
    settings: &SearchSettings,
    extra: Vec<StartPoint>,
) -> Vec<StartPoint> {
    let thesis = initial_controls(model, window);
    let mut out = vec![StartPoint {
        origin: Origin::Thesis,
        controls: thesis.clone(),
    }];
    for shares in &settings.shares {
        let mut m = model.clone();
        m.initial_paths.intermediate_shares = *shares;
        out.push(StartPoint {
            origin: Origin::Shares(*shares),
            controls: initial_controls(&m, window),
        });
    }
    for &d in &settings.rise_spans_s {
        let (controls, actual_s) = rise_over(&thesis, d);
        out.push(StartPoint {
            origin: Origin::RiseSpan {
                requested_s: d,
                actual_s,
            },
            controls,
        });
    }
    out.extend(extra);
    out
}

/// The time-scaled start of the cubic `thesis`: each path a degree-5 motion component from its
/// sitting to its standing value (control values sit, sit, sit, stand, stand, stand) whose two
/// middle control points sit `w` either side of the cubic's half-way time c, with their outer
/// neighbours a further 1.5 floor intervals out; `w` bisected so that 10 % to 90 % of the change
/// takes `span_s` (s), or the nearest span the motion span allows. The controls and that span.
fn rise_over(thesis: &Controls, span_s: f64) -> (Controls, f64) {
    let window = thesis.paths[0].window;
    let (a, b) = window.motion_span();
    let c = thesis.paths[0].motion().eval(0.5)[0];
    let gap = 1.5 * FLOOR_SHARE * (b - a) / 5.0;
    let times = |w: f64| [c - w - gap, c - w, c + w, c + w + gap];
    let unit = |w: f64| Path::through(window, 0.0, 1.0, &times(w), &[0.0, 1.0]);
    let (lo, hi) = (0.5 * gap, (c - a).min(b - c) - 2.0 * gap);
    let w = bisect(|w| rise_span_s(&unit(w)) - span_s, lo, hi).unwrap_or(if span_s < rise_span_s(&unit(lo)) {
        lo
    } else {
        hi
    });
    let path = |p: &Path| Path::through(window, p.sit, p.stand, &times(w), &[p.sit, p.stand]);
    let controls = Controls {
        paths: thesis.paths.each_ref().map(path),
    };
    (controls, rise_span_s(&unit(w)))
}

/// Time (s) from 10 % to 90 % of the change of a path from 0 to 1 that rises monotonically.
fn rise_span_s(unit: &Path) -> f64 {
    let (a, b) = unit.window.motion_span();
    let at = |share: f64| bisect(|t| unit.value_at(t).0 - share, a, b).unwrap_or(a);
    at(0.9) - at(0.1)
}

/// What became of one start.
#[derive(Debug, Clone)]
pub struct StartOutcome {
    pub origin: Origin,
    /// The start's controls.
    pub controls: Controls,
    /// Whether the feasibility stage found a motion with zero cost_error from it.
    pub feasible: bool,
    /// Its cost after the feasibility stage (eq 3.16, eq 5.13 with muscles), N² m² s.
    pub feasible_cost: f64,
    /// Its prediction: after the degree loop when it went on to it, the feasibility stage's last
    /// motion when it was not feasible; `None` when it was feasible but not among the `keep`
    /// cheapest.
    pub prediction: Option<Prediction>,
}

/// A case's search: every start's outcome and the index of the one whose prediction is reported.
#[derive(Debug, Clone)]
pub struct Search {
    pub starts: Vec<StartOutcome>,
    /// Index into `starts` of the cheapest prediction (ties: the earlier start); `None` when no
    /// start was feasible.
    pub best: Option<usize>,
    /// Per start, whether its prediction's eq 5.9 has a solution at every sample (true without
    /// muscles; false without a prediction).
    pub solvable: Vec<bool>,
}

/// Run the portfolio `starts` on `model`: the feasibility stage from every start, then the degree
/// loop from the `keep` cheapest feasible ones; the best is the cheapest feasible prediction, with
/// muscles the cheapest whose eq 5.9 has a solution at every sample when any has. Starts run in parallel; each is deterministic, so
/// the search does not depend on the thread count.
pub fn search(model: &PredictModel, starts: Vec<StartPoint>, s: &RoutineSettings, keep: usize) -> Search {
    let feasible: Vec<_> = starts
        .par_iter()
        .map(|p| feasible_start(model, &p.controls, s))
        .collect();
    let mut order: Vec<usize> = (0..feasible.len()).filter(|&k| feasible[k].feasible).collect();
    order.sort_by(|&i, &j| {
        feasible[i]
            .evaluation
            .cost
            .total_cmp(&feasible[j].evaluation.cost)
            .then(i.cmp(&j))
    });
    order.truncate(keep);
    let costs: Vec<(bool, f64)> = feasible.iter().map(|f| (f.feasible, f.evaluation.cost)).collect();
    let mut predictions: Vec<Option<Prediction>> = feasible
        .into_par_iter()
        .enumerate()
        .map(|(k, f)| (order.contains(&k) || !f.feasible).then(|| descend(model, f, s)))
        .collect();
    // with muscles, a motion whose eq 5.9 has a solution at every sample comes before any other
    let solvable: Vec<bool> = predictions
        .iter()
        .map(|p| p.as_ref().is_some_and(|p| muscles_solvable(model, &p.evaluation)))
        .collect();
    let refs: Vec<Option<&Prediction>> = predictions.iter().map(Option::as_ref).collect();
    let best = ranked(&refs, &solvable).first().copied();
    let starts = starts
        .into_iter()
        .zip(costs)
        .zip(predictions.iter_mut())
        .map(|((p, (feasible, feasible_cost)), pred)| StartOutcome {
            origin: p.origin,
            controls: p.controls,
            feasible,
            feasible_cost,
            prediction: pred.take(),
        })
        .collect();
    Search { starts, best, solvable }
}

impl Search {
    /// The index of the start whose prediction the case reports: the cheapest feasible one, or the
    /// thesis cubic (the first start) when none is feasible.
    pub fn reported(&self) -> usize {
        self.best.unwrap_or(0)
    }
}

/// The portfolio of `s.search` for `model` on `window`, with `extra` starts, searched:
/// [`portfolio`] then [`search`].
pub fn search_portfolio(model: &PredictModel, window: Window, s: &RoutineSettings, extra: Vec<StartPoint>) -> Search {
    search(model, portfolio(model, window, &s.search, extra), s, s.search.keep)
}

fn cost_of(p: Option<&Prediction>) -> f64 {
    p.as_ref().map_or(f64::INFINITY, |p| p.evaluation.cost)
}

/// The indices of the feasible `predictions`, best first: those whose eq 5.9 has a solution at
/// every sample (`solvable`) before the others, then by cost, ties in start order.
fn ranked(predictions: &[Option<&Prediction>], solvable: &[bool]) -> Vec<usize> {
    let mut found: Vec<usize> = (0..predictions.len())
        .filter(|&k| predictions[k].as_ref().is_some_and(|p| p.feasible))
        .collect();
    let cost = |k: usize| cost_of(predictions[k]);
    found.sort_by(|&i, &j| {
        solvable[j]
            .cmp(&solvable[i])
            .then(cost(i).total_cmp(&cost(j)))
            .then(i.cmp(&j))
    });
    found
}

/// The distinct local optima of a search, cheapest first (with muscles, those whose eq 5.9 has a
/// solution at every sample first): predictions whose costs differ by less
/// than `relative_tolerance` (the routine's own [`RoutineSettings::relative_cost_tolerance`]) of
/// the cheaper are one optimum, named by the first start (in cost order) that reached it. Each as
/// the index into `starts` of that start and the indices of every start that reached it.
pub fn distinct_optima(search: &Search, relative_tolerance: f64) -> Vec<(usize, Vec<usize>)> {
    let predictions: Vec<Option<&Prediction>> = search.starts.iter().map(|s| s.prediction.as_ref()).collect();
    let cost = |k: usize| cost_of(predictions[k]);
    let solvable = |k: usize| search.solvable[k];
    let mut out: Vec<(usize, Vec<usize>)> = Vec::new();
    for k in ranked(&predictions, &search.solvable) {
        match out.last_mut() {
            Some((first, members))
                if solvable(k) == solvable(*first)
                    && cost(k) - cost(*first) <= relative_tolerance * cost(*first).abs() =>
            {
                members.push(k)
            }
            _ => out.push((k, vec![k])),
        }
    }
    out
}

/// One distinct local optimum of a case's search, as `summary.toml` lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimum {
    /// eq 3.16 (eq 5.13 with muscles), N² m² s.
    pub cost: f64,
    /// eq 3.15, N² m² s.
    pub cost_torque: f64,
    /// event0 to event5 of its predicted events, s (absent when they were not found).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Why its last stage stopped.
    pub termination: Termination,
    /// That stage's KKT residual (relative, see the stage's outcome).
    pub kkt_residual: f64,
    /// The first start (cheapest, then in portfolio order) that reached it.
    pub start: String,
    /// How many starts reached it.
    pub starts: usize,
    /// With muscles: whether eq 5.9 has a solution at every sample of it (written only when not).
    #[serde(default = "yes", skip_serializing_if = "Clone::clone")]
    pub muscle_feasible: bool,
}

fn yes() -> bool {
    true
}

/// The optima of `a` and `b` as one list, cheapest first (muscle-feasible ones first): entries whose costs differ by less than
/// `relative_tolerance` of the cheaper are one optimum (the cheaper entry, its start counts summed).
pub fn merged_optima(a: Vec<Optimum>, b: Vec<Optimum>, relative_tolerance: f64) -> Vec<Optimum> {
    let mut all: Vec<Optimum> = a.into_iter().chain(b).collect();
    all.sort_by(|x, y| {
        y.muscle_feasible
            .cmp(&x.muscle_feasible)
            .then(x.cost.total_cmp(&y.cost))
    });
    let mut out: Vec<Optimum> = Vec::new();
    for o in all {
        match out.last_mut() {
            Some(first)
                if o.muscle_feasible == first.muscle_feasible
                    && o.cost - first.cost <= relative_tolerance * first.cost.abs() =>
            {
                first.starts += o.starts
            }
            _ => out.push(o),
        }
    }
    out
}

/// What became of one start, as `summary.toml` lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRecord {
    pub start: String,
    /// Whether the feasibility stage reached zero cost_error from it.
    pub feasible: bool,
    /// The cost after the feasibility stage, N² m² s (when feasible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feasible_cost: Option<f64>,
    /// The cost after the degree loop, N² m² s (when it went on to it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
    /// Its cost_error (eq 3.14) then, N² m² s: zero unless the solver trades errors for torque
    /// (`[departures] solver = "weighted_sum"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_error: Option<f64>,
    /// Why the last stage it ran stopped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub termination: Option<Termination>,
}

impl StartOutcome {
    /// Its record for `summary.toml`.
    pub fn record(&self) -> StartRecord {
        let p = self.prediction.as_ref();
        StartRecord {
            start: self.origin.to_string(),
            feasible: self.feasible,
            feasible_cost: self.feasible.then_some(self.feasible_cost),
            cost: p.filter(|p| p.feasible).map(|p| p.evaluation.cost),
            cost_error: p.filter(|p| p.feasible).map(|p| p.evaluation.cost_error),
            termination: p.and_then(|p| p.history.last()).map(|r| r.outcome.termination),
        }
    }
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

    fn thesis() -> Controls {
        let m = PredictModel::thesis(
            0.46,
            crate::contact::Spring::MooneyRivlin {
                mu1_n: 213.0,
                mu2_n: 33.3,
            },
            371.0,
            1.089,
            1.3e3,
        )
        .unwrap();
        initial_controls(&m, window())
    }

    /// A time-scaled start keeps every path's sitting and standing values and rises over the span
    /// it reports, measured on the start itself: 10 % and 90 % of the hip height's change, found by
    /// scanning its values every millisecond (not by the bisection that placed the points). A span
    /// the curve can make is the one asked for; 1 s is shorter and 3 s longer than any it can make
    /// on the 4 s motion span, so those starts take the shortest and the longest.
    #[test]
    fn a_time_scaled_start_rises_over_its_span() {
        let c = thesis();
        let mut ends = Vec::new();
        for span in [1.0, 1.5, 2.0, 3.0] {
            let (r, actual) = rise_over(&c, span);
            for (p, q) in r.paths.iter().zip(&c.paths) {
                assert_eq!((p.sit, p.stand, p.degree()), (q.sit, q.stand, 5));
            }
            let y = &r.paths[1];
            let share = |t: f64| (y.value_at(t).0 - y.sit) / (y.stand - y.sit);
            let first = |f: f64| (0..5000).map(|k| k as f64 * 1e-3).find(|&t| share(t) >= f).unwrap();
            let scanned = first(0.9) - first(0.1);
            assert!((scanned - actual).abs() < 2e-3, "{span}: {scanned} vs {actual}");
            if span == 1.0 || span == 3.0 {
                ends.push(actual);
            } else {
                assert!((actual - span).abs() < 1e-6, "{span}: {actual}");
            }
        }
        assert!(
            ends[0] > 1.0 && ends[0] < 1.5 && ends[1] > 2.0 && ends[1] < 3.0,
            "{ends:?}"
        );
        assert_eq!((rise_over(&c, 0.5).1, rise_over(&c, 4.0).1), (ends[0], ends[1]));
    }

    /// A user's experiment without `[predict.search]` gets the embedded default's portfolio.
    #[test]
    fn the_default_portfolio_is_the_default_experiments() {
        let embedded = crate::experiment::load(None, None)
            .unwrap()
            .experiment
            .predict
            .routine
            .search;
        assert_eq!(embedded, SearchSettings::default());
    }

    /// Optima within the relative tolerance are one; the cheapest is first, ties in start order.
    #[test]
    fn optima_within_the_tolerance_are_one() {
        let c = thesis();
        let p = |cost: f64| {
            let mut e = crate::predict::evaluate(
                &PredictModel::thesis(0.46, crate::contact::Spring::Linear { k_n_per_m: 3e4 }, 371.0, 1.0, 1e3)
                    .unwrap(),
                &c.paths,
            );
            e.cost = cost;
            Some(Prediction {
                controls: c.clone(),
                evaluation: e,
                history: Vec::new(),
                feasible: true,
            })
        };
        let outcome = |prediction| StartOutcome {
            origin: Origin::Thesis,
            controls: c.clone(),
            feasible: true,
            feasible_cost: 0.0,
            prediction,
        };
        let search = Search {
            starts: vec![
                outcome(p(1000.5)),
                outcome(p(1000.0)),
                outcome(None),
                outcome(p(1500.0)),
                outcome(p(1000.0)),
            ],
            best: Some(1),
            solvable: vec![true; 5],
        };
        assert_eq!(distinct_optima(&search, 1e-3), vec![(1, vec![1, 4, 0]), (3, vec![3])]);
    }
}
