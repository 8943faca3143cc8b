//! Plausibility gates (`src/data/plausibility.toml`): the physical range of every quantity a stage
//! checks before it uses it, with the reason and the source. Stages reject a trial outside a range
//! (naming the quantity, its value, the range and the file) and refuse a configuration outside its
//! range. A lab sets its own range of a per-trial gate in lab.toml `[plausibility]`.

use crate::error::{Error, Result};
use serde::Deserialize;
use std::sync::OnceLock;

/// The gates, embedded.
pub const PLAUSIBILITY_TOML: &str = include_str!("data/plausibility.toml");

/// One gate: a quantity (its name carries the unit), what it is, its range [min, max], why, and the
/// source ("assumed" where the range is a judgement).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gate {
    pub quantity: String,
    pub what: String,
    pub range: [f64; 2],
    pub reason: String,
    pub source: String,
    /// Whether lab.toml `[plausibility]` may set the range (the gates ingest applies per trial).
    #[serde(default)]
    pub set_in_lab: bool,
    /// Where the range in force is defined: the embedded table, or the lab's file.
    #[serde(skip, default = "embedded")]
    pub defined_in: String,
}

fn embedded() -> String {
    "src/data/plausibility.toml".into()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Gates {
    gate: Vec<Gate>,
}

fn parsed() -> &'static Result<Vec<Gate>> {
    static GATES: OnceLock<Result<Vec<Gate>>> = OnceLock::new();
    GATES.get_or_init(|| crate::data::parse::<Gates>("plausibility.toml", PLAUSIBILITY_TOML).map(|g| g.gate))
}

/// Every gate.
pub fn gates() -> Result<&'static [Gate]> {
    parsed().as_deref().map_err(Clone::clone)
}

/// The gate of `quantity`.
///
/// ```
/// let g = sts_lab::plausibility::gate("undeformed_thickness_m").unwrap();
/// assert!(g.check(0.08).is_ok());
/// let e = g.check(538.0).unwrap_err(); // "Units: m" on millimetre data
/// let e = e.to_string();
/// assert!(e.contains("538") && e.contains("[0.02, 0.2]"), "{e}");
/// ```
pub fn gate(quantity: &str) -> Result<&'static Gate> {
    gates()?
        .iter()
        .find(|g| g.quantity == quantity)
        .ok_or_else(|| Error::Bug(format!("plausibility.toml: no gate {quantity}")))
}

/// What [`Gate::check`] says after the value when a value lies outside a gate's range.
const OUTSIDE: &str = " outside the plausible range [";

/// The gate whose check a rejection `reason` reports (the quantity named just before the words of
/// [`Gate::check`]), or `None` when no gate rejected it.
///
/// ```
/// use sts_lab::plausibility::{gate, rejected_by};
/// let e = gate("ankle_dorsiflexion_deg").unwrap().check(99.0).unwrap_err();
/// assert_eq!(rejected_by(&format!("P01_T01_3d.csv at 4.20 s: {e}")), Some("ankle_dorsiflexion_deg"));
/// assert_eq!(rejected_by("event4 not found"), None);
/// ```
pub fn rejected_by(reason: &str) -> Option<&'static str> {
    let before = &reason[..reason.find(OUTSIDE)?];
    let gates = gates().ok()?;
    gates
        .iter()
        .filter_map(|g| before.rfind(&format!("{} = ", g.quantity)).map(|at| (at, g)))
        .filter(|(at, _)| !before[..*at].ends_with(|c: char| c.is_alphanumeric() || c == '_'))
        .max_by_key(|(at, _)| *at)
        .map(|(_, g)| g.quantity.as_str())
}

impl Gate {
    /// `Ok` when `value` lies in the range (a non-finite value never does); otherwise the sentence
    /// that says so: quantity, value, range and what the quantity is.
    pub fn check(&self, value: f64) -> Result<()> {
        let [lo, hi] = self.range;
        if (lo..=hi).contains(&value) {
            return Ok(());
        }
        Err(Error::rejected(format!(
            "{} = {value:.4}{OUTSIDE}{lo}, {hi}] ({}; {})",
            self.quantity, self.what, self.defined_in
        )))
    }

    /// What a user does when this gate rejects normal movement: widen the lab's range of a
    /// per-trial gate in lab.toml, or check the inputs the rejections name.
    ///
    /// ```
    /// let g = sts_lab::plausibility::gate("ankle_dorsiflexion_deg").unwrap();
    /// assert_eq!(g.remedy(), "widen its range in lab.toml: [plausibility] ankle_dorsiflexion_deg = [min, max]");
    /// ```
    pub fn remedy(&self) -> String {
        match self.set_in_lab {
            true => format!(
                "widen its range in lab.toml: [plausibility] {} = [min, max]",
                self.quantity
            ),
            false => "check the inputs it names".to_string(),
        }
    }

    /// This gate with a lab's own range, defined in `file`.
    ///
    /// ```
    /// let g = sts_lab::plausibility::gate("marker_speed_m_s").unwrap();
    /// let fast = g.with_range([0.0, 8.0], "lab.toml [plausibility]");
    /// assert!(g.check(6.0).is_err() && fast.check(6.0).is_ok());
    /// assert!(fast.check(9.0).unwrap_err().to_string().contains("lab.toml [plausibility]"));
    /// ```
    pub fn with_range(&self, range: [f64; 2], file: &str) -> Gate {
        Gate {
            range,
            defined_in: file.to_string(),
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_gate_reads_and_has_an_ordered_range() {
        let g = gates().unwrap();
        assert!(g.len() >= 6);
        for x in g {
            assert!(x.range[0] < x.range[1], "{}", x.quantity);
            assert!(!x.reason.is_empty() && !x.source.is_empty(), "{}", x.quantity);
            let [lo, hi] = x.range;
            assert!(x.check(lo).is_ok() && x.check(hi).is_ok() && x.check(0.5 * (lo + hi)).is_ok());
            assert!(x.check(f64::NAN).is_err() && x.check(f64::INFINITY).is_err());
        }
        assert!(gate("no_such").is_err());
    }
}
