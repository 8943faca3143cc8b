//! The registry of departures from the thesis (`src/data/departures.toml`): every place where
//! sts-lab departs from the thesis as printed, or fills a gap it leaves, with the thesis' rule,
//! sts-lab's default, the alternatives, the reason and the source. An experiment or study file
//! chooses alternatives in its `[departures]` table ([`Choices`]); `docs/departures.md` and the
//! report are generated from the registry ([`markdown`]).

use crate::error::{Error, Location, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

/// The registry, embedded.
pub const DEPARTURES_TOML: &str = include_str!("../data/departures.toml");

/// One alternative of a departure.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alternative {
    pub name: String,
    /// What choosing it does.
    pub does: String,
    /// The number (or numbers) it stands for, where it is a value rather than a rule.
    #[serde(default)]
    pub value: Option<toml::Value>,
}

/// One entry of the registry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Departure {
    pub key: String,
    /// The stage it changes.
    pub stage: String,
    /// Where it is set: "experiment", "study", or a lab.toml key.
    pub set_in: String,
    /// The thesis' value or rule, with its equation or section.
    pub thesis: String,
    /// The alternative that is the thesis' own; `None` where the thesis gives none.
    #[serde(default)]
    pub thesis_alternative: Option<String>,
    pub default: String,
    pub alternatives: Vec<Alternative>,
    pub reason: String,
    /// A reference, or "assumed".
    pub source: String,
}

impl Departure {
    /// Whether sts-lab's default differs from the thesis' own choice (or fills a gap).
    pub fn departs(&self) -> bool {
        self.thesis_alternative.as_deref() != Some(self.default.as_str())
    }

    /// The alternatives' names.
    pub fn names(&self) -> Vec<&str> {
        self.alternatives.iter().map(|a| a.name.as_str()).collect()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Registry {
    departure: Vec<Departure>,
}

/// The registry, checked: keys unique, every default and thesis alternative among the alternatives.
///
/// ```
/// let r = sts_lab::departures::registry().unwrap();
/// let kappa = r.iter().find(|d| d.key == "thickness_factor").unwrap();
/// assert_eq!(kappa.default, "eq_4_2");
/// assert!(!kappa.departs()); // the fit is eq 4.2 as printed by default
/// ```
pub fn registry() -> Result<&'static [Departure]> {
    static REGISTRY: OnceLock<Result<Vec<Departure>>> = OnceLock::new();
    REGISTRY.get_or_init(checked).as_deref().map_err(Clone::clone)
}

fn checked() -> Result<Vec<Departure>> {
    let r: Registry = crate::data::parse("departures.toml", DEPARTURES_TOML)?;
    for (i, d) in r.departure.iter().enumerate() {
        let bad = |m: String| Err(Error::Bug(format!("departures.toml {}: {m}", d.key)));
        if r.departure[..i].iter().any(|e| e.key == d.key) {
            return bad("key given twice".into());
        }
        let names = d.names();
        if !names.contains(&d.default.as_str()) {
            return bad(format!("default '{}' is not an alternative", d.default));
        }
        if let Some(t) = &d.thesis_alternative {
            if !names.contains(&t.as_str()) {
                return bad(format!("thesis_alternative '{t}' is not an alternative"));
            }
        }
    }
    Ok(r.departure)
}

/// Where a `[departures]` table is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// An experiment file: any key set in experiments or studies.
    Experiment,
    /// A study file: the keys set in studies.
    Study,
}

/// A departure's key: every key of the registry (departures.toml), and only those (a test holds
/// the two equal), so that code cannot ask for a departure that does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    ThicknessFactor,
    SeatOffFx,
    CostTorqueMoments,
    SittingHat,
    IntermediateShares,
    Solver,
    RhoUnits,
    VastiOrigin,
    CondyleRadius,
    SeatFriction,
}

impl Key {
    /// Every key, in the registry's order.
    pub const ALL: [Key; 10] = [
        Key::ThicknessFactor,
        Key::SeatOffFx,
        Key::CostTorqueMoments,
        Key::SittingHat,
        Key::IntermediateShares,
        Key::Solver,
        Key::RhoUnits,
        Key::VastiOrigin,
        Key::CondyleRadius,
        Key::SeatFriction,
    ];

    /// The key as the registry and the `[departures]` tables write it.
    pub fn name(self) -> &'static str {
        match self {
            Key::ThicknessFactor => "thickness_factor",
            Key::SeatOffFx => "seat_off_fx",
            Key::CostTorqueMoments => "cost_torque_moments",
            Key::SittingHat => "sitting_hat",
            Key::IntermediateShares => "intermediate_shares",
            Key::Solver => "solver",
            Key::RhoUnits => "rho_units",
            Key::VastiOrigin => "vasti_origin",
            Key::CondyleRadius => "condyle_radius",
            Key::SeatFriction => "seat_friction",
        }
    }
}

/// The alternatives a run chose: per key, the name set in a `[departures]` table; keys not set
/// take their default.
#[derive(Debug, Clone, PartialEq)]
pub struct Choices {
    /// Every key's alternative.
    chosen: BTreeMap<String, String>,
    /// The keys a `[departures]` table set.
    set: BTreeMap<String, String>,
}

impl Default for Choices {
    /// Every default (the registry is embedded and checked by the tests).
    fn default() -> Self {
        Choices {
            chosen: registry()
                .unwrap_or_default()
                .iter()
                .map(|d| (d.key.clone(), d.default.clone()))
                .collect(),
            set: BTreeMap::new(),
        }
    }
}

impl Choices {
    /// The choices of a `[departures]` table read from `file`. An unknown key, a key set in the
    /// wrong kind of file or an unknown alternative is an error naming the file and the key.
    ///
    /// ```
    /// use sts_lab::departures::{Choices, Scope};
    /// let t: toml::Table = toml::from_str("intermediate_shares = \"thirds\"").unwrap();
    /// let c = Choices::parse(&t, std::path::Path::new("s.toml"), Scope::Study).unwrap();
    /// assert_eq!(c.get(sts_lab::departures::Key::IntermediateShares), "thirds");
    /// assert_eq!(c.get(sts_lab::departures::Key::SittingHat), "relaxed");
    /// let t: toml::Table = toml::from_str("kappa = \"on\"").unwrap();
    /// let e = Choices::parse(&t, std::path::Path::new("s.toml"), Scope::Study).unwrap_err();
    /// assert!(e.to_string().contains("s.toml") && e.to_string().contains("kappa"));
    /// ```
    pub fn parse(table: &toml::Table, file: &Path, scope: Scope) -> Result<Choices> {
        let registry = registry()?;
        let mut set = BTreeMap::new();
        for (key, value) in table {
            let bad = |m: String| Err(Error::input(Location::file(file), format!("[departures] {key}: {m}")));
            let Some(d) = registry.iter().find(|d| d.key == *key) else {
                let known: Vec<&str> = registry.iter().map(|d| d.key.as_str()).collect();
                return bad(format!("not a departure (known: {})", known.join(", ")));
            };
            let allowed = match scope {
                Scope::Experiment => d.set_in == "experiment" || d.set_in == "study",
                Scope::Study => d.set_in == "study",
            };
            if !allowed {
                return bad(format!("set in {}, not here", d.set_in));
            }
            let Some(name) = value.as_str() else {
                return bad(format!("expected one of \"{}\"", d.names().join("\", \"")));
            };
            if !d.names().contains(&name) {
                return bad(format!("'{name}': expected one of \"{}\"", d.names().join("\", \"")));
            }
            set.insert(key.clone(), name.to_string());
        }
        Ok(Choices::default().with(&set))
    }

    fn with(mut self, set: &BTreeMap<String, String>) -> Choices {
        for (k, v) in set {
            self.chosen.insert(k.clone(), v.clone());
            self.set.insert(k.clone(), v.clone());
        }
        self
    }

    /// The alternative chosen for `key` (its default when not set).
    ///
    /// ```
    /// use sts_lab::departures::{Choices, Key};
    /// assert_eq!(Choices::default().get(Key::Solver), "feasible_sqp");
    /// ```
    pub fn get(&self, key: Key) -> &str {
        self.named(key.name()).unwrap_or_default()
    }

    /// Whether `key`'s chosen alternative is `alternative`, which must be one of the registry's
    /// alternatives of `key` (a misspelt one is an error, never a silent "no").
    ///
    /// ```
    /// use sts_lab::departures::{Choices, Key};
    /// assert_eq!(Choices::default().is(Key::VastiOrigin, "as_printed"), Ok(false));
    /// assert!(Choices::default().is(Key::VastiOrigin, "as_pirnted").is_err());
    /// ```
    pub fn is(&self, key: Key, alternative: &str) -> Result<bool> {
        let known = registry()?
            .iter()
            .any(|d| d.key == key.name() && d.names().contains(&alternative));
        if !known {
            return Err(Error::Bug(format!(
                "departures: {} has no alternative '{alternative}'",
                key.name()
            )));
        }
        Ok(self.get(key) == alternative)
    }

    /// The alternative chosen for the registry key `key`, or `None` for a key the registry lacks.
    pub fn named(&self, key: &str) -> Option<&str> {
        self.chosen.get(key).map(String::as_str)
    }

    /// These choices with `key` set to the alternative `name` (the sensitivity study's runs; any
    /// scope). An unknown key or alternative is a bug of the caller.
    ///
    /// ```
    /// let c = sts_lab::departures::Choices::default().choosing("seat_off_fx", "reaction").unwrap();
    /// assert_eq!(c.get(sts_lab::departures::Key::SeatOffFx), "reaction");
    /// assert!(sts_lab::departures::Choices::default().choosing("seat_off_fx", "sideways").is_err());
    /// ```
    pub fn choosing(&self, key: &str, name: &str) -> Result<Choices> {
        let known = registry()?.iter().any(|d| d.key == key && d.names().contains(&name));
        if !known {
            return Err(Error::Bug(format!("departures: no alternative {key} = {name}")));
        }
        let set = BTreeMap::from([(key.to_string(), name.to_string())]);
        Ok(self.clone().with(&set))
    }

    /// These choices with `other`'s explicit ones on top (a study's over its experiment's).
    pub fn overlaid(&self, other: &Choices) -> Choices {
        self.clone().with(&other.set)
    }

    /// The value of the alternative chosen for `key` (see [`Alternative::value`]).
    ///
    /// ```
    /// use sts_lab::departures::{Choices, Key};
    /// let c = Choices::default();
    /// assert_eq!(c.values(Key::IntermediateShares), Some(vec![0.5, 0.8]));
    /// assert_eq!(c.values(Key::SittingHat), None); // a rule, not a value
    /// ```
    pub fn values(&self, key: Key) -> Option<Vec<f64>> {
        let r = registry().ok()?;
        let d = r.iter().find(|d| d.key == key.name())?;
        let a = d.alternatives.iter().find(|a| a.name == self.get(key))?;
        let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        match a.value.as_ref()? {
            toml::Value::Array(v) => v.iter().map(number).collect(),
            v => number(v).map(|x| vec![x]),
        }
    }

    /// Every key with the alternative chosen.
    pub fn all(&self) -> &BTreeMap<String, String> {
        &self.chosen
    }

    /// The keys set explicitly, with their alternatives.
    pub fn explicit(&self) -> &BTreeMap<String, String> {
        &self.set
    }
}

/// The registry as a Markdown document (`docs/departures.md` is this text).
pub fn markdown() -> Result<String> {
    let mut s = String::from(
        "# Departures from the thesis\n\n\
         Generated from `src/data/departures.toml` by `sts-lab departures --markdown`: every place where\n\
         sts-lab departs from the thesis as printed, or fills a gap the thesis leaves. An experiment or\n\
         study file chooses an alternative in its `[departures]` table, for example\n\n\
         ```toml\n[departures]\nintermediate_shares = \"thirds\"\n```\n\n\
         `experiments/studies/thesis_exact.toml` sets every entry that has a thesis alternative to it.\n\n\
         ## What each one changes\n\n\
         `sts-lab departures` runs the default pipeline (ingest of `raw_data/`, fit-buttocks, predict of\n\
         the Chapter 3, 4 and 5 studies) once, then once per departure with its switch at each other\n\
         alternative, reusing every stage a switch does not touch (one ingest per seat-off convention, one\n\
         fit per distinct input and thickness rule, one prediction per distinct case). `--only KEY`\n\
         flips one departure (repeatable); `--list` prints the table below in short. It writes\n\
         `analysis/departures/`:\n\n\
         - `results.csv` and `results.parquet`: one row per run (`departure`, `alternative`, `reran`), the\n\
           fitted model and parameters (`fit.*`), and per case `<study>.<case>.*`: `rose` and `why_not`,\n\
           `cost_torque_n2m2s`, `cost_error_n2m2s`, `cost_n2m2s`, `duration_s`, `interval1_s` to\n\
           `interval5_s`, `peak_<joint>_nm`, `peak_trunk_flexion_deg` (the HAT's largest forward inclination),\n\
           `capacity_ratio_<joint>` (peak active moment over the muscles'\n\
           capacity), `rmse_<joint>_deg` against the run's cohort, for Chapter 5 `top_muscles`, then\n\
           `solver_status` and `evaluations` (`rose` as in [sweeps](sweeps.md));\n\
         - `changes.csv`: per run and numeric output the default's value, the run's, the change and the\n\
           relative change;\n\
         - `runs/ingest-<convention>/`: each ingest.\n\n\
         `sts-lab report` then draws a tornado figure per case and output and a table of the changes.\n\n\
         ## The registry\n\n\
         | key | stage | thesis | default | alternatives | set in | reason | source |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for d in registry()? {
        let alternatives: Vec<String> = d
            .alternatives
            .iter()
            .map(|a| {
                let thesis = if d.thesis_alternative.as_deref() == Some(&a.name) {
                    " (thesis)"
                } else {
                    ""
                };
                format!("`{}`{thesis}: {}", a.name, a.does)
            })
            .collect();
        let default = if d.departs() {
            format!("`{}`", d.default)
        } else {
            format!("`{}` (as the thesis)", d.default)
        };
        s += &format!(
            "| `{}` | {} | {} | {default} | {} | {} | {} | {} |\n",
            d.key,
            d.stage,
            d.thesis,
            alternatives.join("<br>"),
            d.set_in,
            d.reason,
            d.source
        );
    }
    Ok(s)
}

/// One line per departure: key, default, the thesis' alternative, whether the default departs.
pub fn summary() -> Result<String> {
    let mut s = format!(
        "{:<22} {:<18} {:<16} {}\n",
        "key", "default", "thesis", "default departs"
    );
    for d in registry()? {
        s += &format!(
            "{:<22} {:<18} {:<16} {}\n",
            d.key,
            d.default,
            d.thesis_alternative.as_deref().unwrap_or("(none)"),
            if d.departs() { "yes" } else { "no" },
        );
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The typed keys are the registry's keys, in its order: neither can name a departure the other
    /// lacks.
    #[test]
    fn the_keys_are_the_registrys() {
        let registry: Vec<String> = registry().unwrap().iter().map(|d| d.key.clone()).collect();
        let keys: Vec<&str> = Key::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(keys, registry);
    }

    #[test]
    fn the_registry_reads_and_defaults_match_the_model_data() {
        let r = registry().unwrap();
        assert!(r.len() >= 10);
        let c = Choices::default();
        // the defaults' values are the ones the embedded model data holds
        let model: toml::Table = toml::from_str(crate::data::PREDICT_MODEL_TOML).unwrap();
        let shares = model["initial_paths"]["intermediate_shares"].as_array().unwrap();
        let shares: Vec<f64> = shares.iter().map(|v| v.as_float().unwrap()).collect();
        assert_eq!(c.values(Key::IntermediateShares), Some(shares));
        let mu = model["seat_friction"]["coefficient"].as_float().unwrap();
        assert_eq!(c.values(Key::SeatFriction), Some(vec![mu]));
        assert_eq!(c.values(Key::CondyleRadius), Some(vec![0.020]));
    }

    /// experiments/studies/thesis_exact.toml sets every selectable study departure that has a thesis
    /// alternative to it, and nothing else.
    #[test]
    fn thesis_exact_sets_the_thesis_alternatives() {
        let text = include_str!("../../experiments/studies/thesis_exact.toml");
        let study = crate::predict::study::Study::parse(text, Path::new("thesis_exact.toml")).unwrap();
        for d in registry().unwrap().iter().filter(|d| d.set_in == "study") {
            let want = d.thesis_alternative.as_deref().unwrap_or(&d.default);
            assert_eq!(study.departures.named(&d.key), Some(want), "{}", d.key);
        }
    }

    #[test]
    fn bad_departures_name_file_and_key() {
        let parse = |text: &str, scope| {
            let t: toml::Table = toml::from_str(text).unwrap();
            Choices::parse(&t, Path::new("x.toml"), scope).map_err(|e| e.to_string())
        };
        let e = parse("no_such_key = \"a\"", Scope::Experiment).unwrap_err();
        assert!(
            e.starts_with("x.toml") && e.contains("no_such_key") && e.contains("not a departure"),
            "{e}"
        );
        let e = parse("thickness_factor = \"fitted_kappa\"", Scope::Study).unwrap_err();
        assert!(e.contains("thickness_factor") && e.contains("set in experiment"), "{e}");
        let e = parse("seat_off_fx = \"reaction\"", Scope::Experiment).unwrap_err();
        assert!(e.contains("lab.toml"), "{e}");
        let e = parse("sitting_hat = \"upright\"", Scope::Study).unwrap_err();
        assert!(e.contains("'upright'") && e.contains("relaxed"), "{e}");
        let e = parse("sitting_hat = 1", Scope::Study).unwrap_err();
        assert!(e.contains("expected one of"), "{e}");
        let c = parse(
            "thickness_factor = \"fitted_kappa\"\nsitting_hat = \"fixed\"",
            Scope::Experiment,
        )
        .unwrap();
        assert_eq!(
            (
                c.get(crate::departures::Key::ThicknessFactor),
                c.get(crate::departures::Key::SittingHat)
            ),
            ("fitted_kappa", "fixed")
        );
        assert_eq!(c.values(Key::SittingHat), Some(vec![0.10]));
        let study = parse("sitting_hat = \"relaxed\"", Scope::Study).unwrap();
        let merged = c.overlaid(&study);
        assert_eq!(
            (
                merged.get(crate::departures::Key::ThicknessFactor),
                merged.get(crate::departures::Key::SittingHat)
            ),
            ("fitted_kappa", "relaxed")
        );
    }
}
