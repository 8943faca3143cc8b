//! The seat-off convention of a cohort: eq 2.3 names "the F_X maximum" without its sign. A lab
//! declares the sign, or lets the cohort decide: the sign whose maximum lies nearer the seat plate's
//! contact loss, where the seat actually lets go.

use super::SeatOff;
use serde::{Deserialize, Serialize};

/// lab.toml `[events] seat_off_fx`: which fore-aft force's maximum is seat-off (eq 2.3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeatOffRule {
    /// The maximum of the force the feet apply to the plate.
    Applied,
    /// The maximum of the ground reaction on the body.
    Reaction,
    /// Decided once per cohort: the sign whose maximum lies nearer the seat plate's contact loss
    /// (median |event2 − contact loss| over the trials accepted with either sign).
    #[default]
    Auto,
}

impl SeatOffRule {
    /// The rule of the lab.toml name `name` (`None`: not a rule).
    ///
    /// ```
    /// use sts_lab::events::SeatOffRule;
    /// assert_eq!(SeatOffRule::named("reaction"), Some(SeatOffRule::Reaction));
    /// assert_eq!(SeatOffRule::named("Reaction"), None);
    /// ```
    pub fn named(name: &str) -> Option<SeatOffRule> {
        [SeatOffRule::Applied, SeatOffRule::Reaction, SeatOffRule::Auto]
            .into_iter()
            .find(|r| r.key() == name)
    }

    /// The lab.toml name.
    pub fn key(self) -> &'static str {
        self.fixed().map_or("auto", SeatOff::key)
    }

    /// The convention it names, `None` for `auto`.
    pub fn fixed(self) -> Option<SeatOff> {
        match self {
            SeatOffRule::Applied => Some(SeatOff::Applied),
            SeatOffRule::Reaction => Some(SeatOff::Reaction),
            SeatOffRule::Auto => None,
        }
    }
}

/// The convention a cohort was processed with, and what decided it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeatOffChoice {
    pub rule: SeatOffRule,
    pub chosen: SeatOff,
    /// Median |event2 − contact loss| (s) per convention, in [`SeatOff::ALL`] order, over the trials
    /// accepted with both; `None` when no trial was.
    pub median_abs_s: [Option<f64>; 2],
    /// Trials the medians are over.
    pub trials: usize,
}

/// Choose the convention by `rule`. `offsets_s` holds, per trial accepted with both conventions,
/// event2 − contact loss (s) with each, in [`SeatOff::ALL`] order. `auto` without such a trial
/// takes `applied`.
///
/// ```
/// use sts_lab::events::{choose_seat_off, SeatOff, SeatOffRule};
/// let c = choose_seat_off(SeatOffRule::Auto, &[[0.6, -0.01], [0.5, 0.03], [0.7, 0.0]]);
/// assert_eq!(c.chosen, SeatOff::Reaction);
/// assert_eq!(c.median_abs_s, [Some(0.6), Some(0.01)]);
/// assert_eq!(choose_seat_off(SeatOffRule::Applied, &[[0.6, 0.0]]).chosen, SeatOff::Applied);
/// ```
pub fn choose_seat_off(rule: SeatOffRule, offsets_s: &[[f64; 2]]) -> SeatOffChoice {
    let median_abs_s: [Option<f64>; 2] = std::array::from_fn(|k| {
        let mut v: Vec<f64> = offsets_s.iter().map(|o| o[k].abs()).collect();
        v.sort_by(f64::total_cmp);
        crate::stats::median_sorted(&v)
    });
    let chosen = rule.fixed().unwrap_or(match median_abs_s {
        [Some(a), Some(r)] if r < a => SeatOff::Reaction,
        _ => SeatOff::Applied,
    });
    SeatOffChoice {
        rule,
        chosen,
        median_abs_s,
        trials: offsets_s.len(),
    }
}
