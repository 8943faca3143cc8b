//! A cohort's trials through the trial pipeline: each trial measured once, finished under every
//! seat-off convention the lab's rule allows, and the cohort kept under the one convention chosen
//! (section 4.1.3; docs/data-contract.md, "Seat-off").

use super::trial::{self, Accepted, Context, TrialInput};
use crate::data::EventStats;
use crate::error::Result;
use crate::events::{choose_seat_off, SeatOff, SeatOffChoice, SeatOffRule};
use rayon::prelude::*;

/// One trial's outcome.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub input: TrialInput,
    pub result: Result<Accepted>,
}

/// A cohort processed under one seat-off convention.
#[derive(Debug, Clone)]
pub struct Cohort {
    /// Every trial, in the order given, accepted or with the reason it was rejected.
    pub outcomes: Vec<Outcome>,
    /// The seat-off convention the cohort was processed with, and why.
    pub seat_off: SeatOffChoice,
}

impl Cohort {
    /// The accepted trials.
    pub fn accepted(&self) -> impl Iterator<Item = &Accepted> {
        self.outcomes.iter().filter_map(|o| o.result.as_ref().ok())
    }
}

/// Runs every trial of `inputs` (in parallel) under `rule`. `started` and `finished` receive each
/// trial's name (`"<participant> <trial>"`) as it starts and ends, for progress.
pub fn process(
    ctx: &Context,
    inputs: Vec<TrialInput>,
    rule: SeatOffRule,
    started: impl Fn(&str) + Sync,
    finished: impl Fn(&str) + Sync,
) -> Cohort {
    let conventions: Vec<SeatOff> = match rule.fixed() {
        Some(c) => vec![c],
        None => SeatOff::ALL.to_vec(),
    };
    let per_trial: Vec<(TrialInput, Vec<Result<Accepted>>)> = inputs
        .into_par_iter()
        .map(|input| {
            let name = format!("{} {}", input.participant_id, input.trial);
            started(&name);
            let results = match trial::measure(ctx, &input) {
                Ok(m) => conventions.iter().map(|&c| trial::finish(ctx, &m, c)).collect(),
                Err(e) => vec![Err(e); conventions.len()],
            };
            finished(&name);
            (input, results)
        })
        .collect();
    let seat_off = seat_off_choice(rule, &per_trial);
    let pick = conventions.iter().position(|&c| c == seat_off.chosen).unwrap_or(0);
    let outcomes = per_trial
        .into_iter()
        .map(|(input, mut results)| Outcome {
            input,
            result: results.swap_remove(pick),
        })
        .collect();
    Cohort { outcomes, seat_off }
}

/// The cohort's seat-off convention: the declared one, or under `auto` the one nearer contact loss
/// over the trials accepted with both.
fn seat_off_choice(rule: SeatOffRule, per_trial: &[(TrialInput, Vec<Result<Accepted>>)]) -> SeatOffChoice {
    let offsets: Vec<[f64; 2]> = per_trial
        .iter()
        .filter_map(|(_, r)| match r.as_slice() {
            [Ok(a), Ok(b)] => Some([a, b].map(|x| x.events.times_s[2] - x.contact_loss_s)),
            _ => None,
        })
        .collect();
    choose_seat_off(rule, &offsets)
}

/// Event times (s) relative to event0 over `accepted` trials: per event mean, SD, max and min;
/// `None` without trials.
///
/// Example: two trials with events at 0, 1, 2, 3, 4, 5 s and 1, 2, 4, 5, 6, 7 s give event2 a mean
/// of 2.5 s, a max of 3 s and a min of 2 s.
pub fn timing_stats<'a>(accepted: impl Iterator<Item = &'a Accepted>) -> Option<EventStats> {
    let rel: Vec<[f64; 6]> = accepted
        .map(|a| a.events.times_s.map(|t| t - a.events.times_s[0]))
        .collect();
    relative_stats(&rel)
}

/// Per column mean, SD, max and min of event times already relative to event0.
fn relative_stats(rel: &[[f64; 6]]) -> Option<EventStats> {
    if rel.is_empty() {
        return None;
    }
    let col = |k: usize| rel.iter().map(move |r| r[k]);
    // rel is not empty: every column has a mean and an SD
    let stats: [(f64, f64); 6] =
        std::array::from_fn(|k| crate::stats::mean_sd(&col(k).collect::<Vec<f64>>()).unwrap_or((0.0, 0.0)));
    Some(EventStats {
        mean: stats.map(|s| s.0),
        sd: stats.map(|s| s.1),
        max: std::array::from_fn(|k| col(k).fold(f64::MIN, f64::max)),
        min: std::array::from_fn(|k| col(k).fold(f64::MAX, f64::min)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_stats_by_hand() {
        let s = relative_stats(&[[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], [0.0, 1.0, 3.0, 4.0, 5.0, 6.0]]).unwrap();
        assert_eq!(s.mean[2], 2.5);
        assert_eq!((s.max[2], s.min[2]), (3.0, 2.0));
        // sample SD of {2, 3}: sqrt(0.5)
        assert!((s.sd[2] - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(s.sd[0], 0.0);
        assert!(relative_stats(&[]).is_none());
    }
}
