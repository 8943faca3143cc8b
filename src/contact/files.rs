//! The files of `sts-lab fit-buttocks`: `fits.toml` (every model's identified parameters beside
//! Table 4.1), `stats.toml` (Kruskal-Wallis and the pairwise comparisons) and `chosen.toml` (the
//! model the prediction engine uses). Units: k N/m, mu* N, alpha dimensionless, c N s/m; sse N²,
//! rmse_n N; thickness_factor κ = element L / measured L.

use super::fit::Model;
use crate::error::Result;
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

/// Named values in a fixed order (a model's parameters in model order), written as a TOML table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V> Ordered<V> {
    /// The value named `name`.
    pub fn get(&self, name: &str) -> Option<&V> {
        self.0.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }
}

impl<V: Copy> Ordered<V> {
    /// `model`'s parameters `values` (model order) by name.
    pub fn of(model: Model, values: &[V]) -> Self {
        Ordered(
            model
                .parameter_names()
                .iter()
                .zip(values)
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
        )
    }
}

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Entries<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Entries<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table of named values")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Ordered<V>, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    out.push(entry);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(Entries(std::marker::PhantomData))
    }
}

/// `fits.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fits {
    /// Accepted trials, their participants and the frames of eq 4.11's sum.
    pub trials: usize,
    #[serde(default)]
    pub participants: usize,
    pub frames: usize,
    pub damping_min_ns_per_m: f64,
    /// The lowest measured stretch: the range checked and plotted is [stretch_min, 1].
    pub stretch_min: f64,
    pub mean_undeformed_thickness_m: f64,
    /// The bootstrap over participants behind each `ci95`.
    pub bootstrap_resamples: usize,
    pub bootstrap_seed: u64,
    /// What a reader of the intervals must know (too few participants, an estimate outside its
    /// interval); empty when nothing.
    #[serde(default)]
    pub interval_notes: Vec<String>,
    /// Per model key, in [`Model::ALL`] order.
    #[serde(flatten)]
    pub models: Ordered<ModelFitFile>,
}

/// One model's fit in `fits.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFitFile {
    /// The identified parameters (model order).
    #[serde(flatten)]
    pub parameters: Ordered<f64>,
    pub thickness_factor: f64,
    /// Each parameter's and κ's 95 % interval, [low, high].
    pub ci95: Ordered<[f64; 2]>,
    pub sse: f64,
    pub rmse_n: f64,
    pub converged: bool,
    pub iterations: u64,
    pub termination: String,
    /// Table 4.1.
    pub thesis: Ordered<f64>,
    /// Every start when there were several, in the order run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<StartFile>,
}

/// One L-BFGS start in `fits.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartFile {
    pub initial: Ordered<f64>,
    #[serde(rename = "final")]
    pub end: Ordered<f64>,
    pub sse: f64,
    pub iterations: u64,
    pub converged: bool,
    pub termination: String,
}

/// `stats.toml`: errors per participant-model pair (SSE per frame, N², averaged over the
/// participant's trials) compared across models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// The model keys, in group order.
    pub groups: Vec<String>,
    pub participants: usize,
    pub significance: f64,
    pub kruskal_wallis: KruskalWallisFile,
    #[serde(default)]
    pub pairwise: Vec<PairwiseFile>,
}

/// Kruskal-Wallis: tie-corrected H, chi-squared p.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KruskalWallisFile {
    pub h: f64,
    pub df: f64,
    pub p: f64,
    pub mean_ranks: Vec<f64>,
    pub tie_sum: f64,
}

/// One multiple comparison of mean ranks: Tukey-Kramer at df = inf (as MATLAB multcompare), or
/// Dunn's z with Bonferroni or Holm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairwiseFile {
    pub method: String,
    pub a: String,
    pub b: String,
    pub mean_rank_diff: f64,
    pub lower: f64,
    pub upper: f64,
    pub p: f64,
    pub significant: bool,
}

/// `chosen.toml`: the buttocks model the prediction engine uses, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chosen {
    pub model: Model,
    /// The element's undeformed thickness is thickness_factor × the L measured at contact loss.
    pub thickness_factor: f64,
    /// One sentence per step of the rule.
    pub why: Vec<String>,
    pub parameters: Ordered<f64>,
    pub rule: Rule,
    #[serde(default)]
    pub dropped: Vec<Dropped>,
}

/// The choice rule's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    pub significance: f64,
    pub error_ratio_max: f64,
    pub stretch_range: [f64; 2],
}

/// A candidate the rule dropped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dropped {
    pub model: Model,
    pub reason: String,
}

impl Fits {
    /// Read `fits.toml` at `path`; a parameter, κ or SSE that is not a finite number, a damping c
    /// or an SSE below 0 or a κ not above 0 (what no fit can return: c is bounded below, section
    /// 4.2.2) is an error naming the model and the key.
    pub fn read(path: &Path) -> Result<Fits> {
        let fits: Fits = crate::io::read_toml(path)?;
        for (model, m) in &fits.models.0 {
            let bad = |what: String| {
                Err(crate::Error::input(
                    crate::error::Location::file(path),
                    format!("[{model}] {what}"),
                ))
            };
            let values = m.parameters.0.iter().map(|(k, v)| (k.as_str(), *v));
            let more = [("thickness_factor", m.thickness_factor), ("sse", m.sse)];
            if let Some((k, v)) = values.clone().chain(more).find(|(_, v)| !v.is_finite()) {
                return bad(format!("{k} = {v}: expected a finite number"));
            }
            if let Some((k, v)) = values.chain(more).find(|&(k, v)| matches!(k, "c" | "sse") && v < 0.0) {
                return bad(format!("{k} = {v}: expected at least 0"));
            }
            if m.thickness_factor <= 0.0 {
                return bad(format!(
                    "thickness_factor = {}: expected a positive number",
                    m.thickness_factor
                ));
            }
        }
        Ok(fits)
    }
    /// The fit of `model`.
    pub fn model(&self, model: Model) -> Option<&ModelFitFile> {
        self.models.get(model.key())
    }
}

impl Stats {
    /// Read `stats.toml` at `path`.
    pub fn read(path: &Path) -> Result<Stats> {
        crate::io::read_toml(path)
    }
}

impl Chosen {
    /// Read `chosen.toml` at `path`.
    pub fn read(path: &Path) -> Result<Chosen> {
        crate::io::read_toml(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Written by hand: an ordered table keeps its order through TOML, both ways, and a fits
    /// file's models come out in the order given, not sorted.
    #[test]
    fn ordered_tables_keep_their_order() {
        let f = ModelFitFile {
            parameters: Ordered(vec![("k".into(), 1.0)]),
            thickness_factor: 1.0,
            ci95: Ordered(vec![("k".into(), [0.5, 2.0])]),
            sse: 3.0,
            rmse_n: f64::NAN,
            converged: true,
            iterations: 4,
            termination: "x".into(),
            thesis: Ordered(vec![("k".into(), 2.0)]),
            starts: vec![],
        };
        let fits = Fits {
            trials: 1,
            participants: 1,
            frames: 2,
            damping_min_ns_per_m: 0.0,
            stretch_min: 0.5,
            mean_undeformed_thickness_m: 0.1,
            bootstrap_resamples: 10,
            bootstrap_seed: 1,
            interval_notes: vec!["a note".into()],
            models: Ordered(vec![("linear".into(), f.clone()), ("ogden".into(), f)]),
        };
        let text = toml::to_string(&fits).unwrap();
        assert!(text.contains("[linear]\nk = 1.0\nthickness_factor = 1.0\n"), "{text}");
        assert!(text.find("[linear]") < text.find("[ogden]"), "{text}");
        let back: Fits = toml::from_str(&text).unwrap();
        assert_eq!(back.models.0.len(), 2);
        assert_eq!(back.interval_notes, ["a note"]);
        let o = Ordered(vec![("mu".to_string(), 1.5), ("alpha".to_string(), 2.0)]);
        #[derive(Serialize, Deserialize)]
        struct T {
            p: Ordered<f64>,
        }
        let text = toml::to_string(&T { p: o.clone() }).unwrap();
        assert_eq!(text, "[p]\nmu = 1.5\nalpha = 2.0\n");
        assert_eq!(toml::from_str::<T>(&text).unwrap().p.get("alpha"), Some(&2.0));
    }
}
