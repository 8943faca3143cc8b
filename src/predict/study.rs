//! The study files (`experiments/studies/`): a study names its buttocks, its cases (chair height,
//! tipping weight, muscles, subject) and its `[departures]`; the buttocks a case runs with come from
//! Table 4.1 or from fit-buttocks' choice.

use super::PredictModel;
use crate::contact::fit::Model;
use crate::error::{Error, Location, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The embedded studies (path relative to `experiments/`, text).
pub(crate) const STUDIES: [(&str, &str); 3] = [
    (
        "studies/chapter3.toml",
        include_str!("../../experiments/studies/chapter3.toml"),
    ),
    (
        "studies/chapter4.toml",
        include_str!("../../experiments/studies/chapter4.toml"),
    ),
    (
        "studies/chapter5.toml",
        include_str!("../../experiments/studies/chapter5.toml"),
    ),
];

/// Where a study's buttocks come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ButtocksSource {
    /// The thesis' Table 4.1 parameters of `model` (κ = 1).
    #[serde(rename = "table_4_1")]
    Table41,
    /// `analysis/buttocks/chosen.toml` of fit-buttocks.
    Chosen,
}

/// A study's `[buttocks]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyButtocks {
    pub source: ButtocksSource,
    /// With `table_4_1`: the model; with `chosen`: the Table 4.1 fallback of `--table-4-1`.
    pub model: Model,
    /// The parameters stand in for ones the thesis does not give (the report lists assumed values).
    #[serde(default)]
    pub assumed: bool,
}

/// One `[[case]]` as written: its name, chair, and what it sets differently from its study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    name: String,
    chair_height_m: f64,
    #[serde(default)]
    w_t_n2: Option<f64>,
    #[serde(default)]
    thesis_duration_s: Option<f64>,
    #[serde(default)]
    muscles: Option<bool>,
    #[serde(default)]
    buttocks: Option<StudyButtocks>,
}

/// One case of a study: the study's settings with the case's own on top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    pub name: String,
    /// Seat height above the floor, m.
    pub chair_height_m: f64,
    /// Tipping weight of eq 3.14, N².
    pub w_t_n2: f64,
    /// The thesis' predicted STS duration for the case, s.
    pub thesis_duration_s: f64,
    /// Muscle-driven (Chapter 5).
    pub muscles: bool,
    pub buttocks: StudyButtocks,
    /// Muscle strength scales (muscle name, factor on F_max and F_min); empty: the model's.
    pub strength_scales: Vec<(String, f64)>,
    /// The subject (sex, stature m, mass kg) when not the model's reference female.
    pub subject: Option<(crate::anatomy::Sex, f64, f64)>,
    /// Foot placement: the ankle this far (m) anterior of the sitting hip joint centre, when not
    /// the initial paths' `sitting_hip_x_m` (src/data/predict_model.toml).
    pub foot_ap_m: Option<f64>,
    /// The seat's friction coefficient when not the model's (after the study's departures).
    pub seat_friction: Option<f64>,
}

/// A study file.
#[derive(Debug, Clone, Deserialize)]
pub struct Study {
    pub name: String,
    pub title: String,
    /// Tipping weight of eq 3.14, N².
    pub w_t_n2: f64,
    /// The thesis' predicted STS duration for the study, s.
    pub thesis_duration_s: f64,
    /// `study/case` whose peak active moments the thesis found higher than this study's (section
    /// 4.3.2, Figure 4.15: the Chapter 4 buttocks need lower peak torques than Chapter 3's).
    #[serde(default)]
    pub peaks_lower_than: Option<String>,
    /// `study/case` whose cost_torque the thesis found higher than this study's (section 5.3.1:
    /// the muscle-driven prediction needs less torque than Chapter 4's).
    #[serde(default)]
    pub torque_cost_lower_than: Option<String>,
    /// Muscle-driven (Chapter 5): the ten muscles, force sharing and the cost of eq 5.13.
    #[serde(default)]
    pub muscles: bool,
    pub buttocks: StudyButtocks,
    /// `[[case]]` as written.
    #[serde(rename = "case", default)]
    case_files: Vec<CaseFile>,
    /// The cases, each with the study's settings where it sets none of its own (`w_t_n2`,
    /// `thesis_duration_s`, `muscles`, `[case.buttocks]`).
    #[serde(skip)]
    pub cases: Vec<Case>,
    /// `[departures]` as written (the keys of src/data/departures.toml set in studies).
    #[serde(default, rename = "departures")]
    departures_table: toml::Table,
    /// The alternatives this study runs with: its `[departures]` over its experiment's.
    #[serde(skip)]
    pub departures: crate::departures::Choices,
}

impl Study {
    /// Parse a study file (errors name `path` and the line).
    pub fn parse(text: &str, path: &Path) -> Result<Study> {
        let mut s: Study = toml::from_str(text).map_err(|e| crate::io::lab::toml_error(path, text, &e))?;
        s.departures = crate::departures::Choices::parse(&s.departures_table, path, crate::departures::Scope::Study)?;
        let bad = |m: String| Err(Error::input(Location::file(path), m));
        s.cases = s
            .case_files
            .iter()
            .map(|c| Case {
                name: c.name.clone(),
                chair_height_m: c.chair_height_m,
                w_t_n2: c.w_t_n2.unwrap_or(s.w_t_n2),
                thesis_duration_s: c.thesis_duration_s.unwrap_or(s.thesis_duration_s),
                muscles: c.muscles.unwrap_or(s.muscles),
                buttocks: c.buttocks.clone().unwrap_or_else(|| s.buttocks.clone()),
                strength_scales: Vec::new(),
                subject: None,
                foot_ap_m: None,
                seat_friction: None,
            })
            .collect();
        if s.cases.is_empty() {
            return bad("expected at least one [[case]]".into());
        }
        for name in std::iter::once(&s.name).chain(s.cases.iter().map(|c| &c.name)) {
            if !crate::io::safe_name(name) {
                return bad(format!(
                    "name '{name}': expected letters, digits, '_' and '-' only (it names an output folder)"
                ));
            }
        }
        for (k, c) in s.cases.iter().enumerate() {
            if s.cases[..k].iter().any(|d| d.name == c.name) {
                return bad(format!(
                    "case '{}' given twice (case names name the output folders)",
                    c.name
                ));
            }
        }
        if let Some(c) = s.cases.iter().find(|c| !(0.2..1.0).contains(&c.chair_height_m)) {
            return bad(format!(
                "case {}: chair_height_m expected between 0.2 and 1.0 m",
                c.name
            ));
        }
        if let Some(c) = s.cases.iter().find(|c| !(c.w_t_n2 > 0.0 && c.w_t_n2.is_finite())) {
            return bad(format!("case {}: w_t_n2 expected a positive number (N^2)", c.name));
        }
        Ok(s)
    }

    /// The study file at `path`, or the built-in study of that name (`chapter4`); neither is an
    /// error listing the built-in studies.
    pub fn load(path: &Path) -> Result<Study> {
        if path.exists() {
            return Study::parse(&crate::io::text::read_text(path)?, path);
        }
        let name = path.to_string_lossy();
        let mut embedded = Study::embedded()?;
        let names: Vec<String> = embedded.iter().map(|s| s.name.clone()).collect();
        let Some(k) = names.iter().position(|n| *n == name) else {
            return Err(Error::input(
                Location::file(path),
                format!(
                    "no such study file or built-in study: expected a study file (e.g. experiments/studies/thesis_exact.toml) or one of {}",
                    names.join(", ")
                ),
            ));
        };
        Ok(embedded.swap_remove(k))
    }

    /// The embedded studies, in name order.
    pub fn embedded() -> Result<Vec<Study>> {
        STUDIES
            .iter()
            .map(|(p, t)| Study::parse(t, &Path::new("embedded:experiments").join(p)))
            .collect()
    }

    /// A study of the one `case` (a case rebuilt from its record): the case's own settings, the
    /// `departures` it ran with and the study's cross-check targets.
    pub fn of_case(
        name: &str,
        case: Case,
        departures: crate::departures::Choices,
        peaks_lower_than: Option<String>,
        torque_cost_lower_than: Option<String>,
    ) -> Study {
        Study {
            name: name.into(),
            title: String::new(),
            w_t_n2: case.w_t_n2,
            thesis_duration_s: case.thesis_duration_s,
            peaks_lower_than,
            torque_cost_lower_than,
            muscles: case.muscles,
            buttocks: case.buttocks.clone(),
            case_files: Vec::new(),
            cases: vec![case],
            departures_table: toml::Table::new(),
            departures,
        }
    }
}

/// The buttocks a case uses: model, parameters (model order), thickness factor κ, and whence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Buttocks {
    pub model: Model,
    pub params: Vec<f64>,
    pub thickness_factor: f64,
    pub source: String,
}

impl Buttocks {
    /// The thesis' Table 4.1 parameters of `model`, with its own L (κ = 1).
    pub fn table_4_1(model: Model) -> Result<Buttocks> {
        Ok(Buttocks {
            model,
            params: model.table_4_1()?,
            thickness_factor: 1.0,
            source: "thesis Table 4.1".into(),
        })
    }

    /// These buttocks when every parameter is a number and physical: the model's count of
    /// parameters, a damping c ≥ 0, a positive initial stiffness (k, μ, μ1 + μ2; eqs 4.4-4.7) and
    /// a thickness factor κ > 0; otherwise an error at `path` naming the parameter.
    ///
    /// ```
    /// use sts_lab::contact::fit::Model;
    /// let b = sts_lab::predict::study::Buttocks::table_4_1(Model::MooneyRivlin).unwrap();
    /// let p = std::path::Path::new("chosen.toml");
    /// assert!(b.clone().checked(p).is_ok());
    /// let nan = sts_lab::predict::study::Buttocks { params: vec![f64::NAN, 1.0, 1.0], ..b };
    /// assert!(nan.checked(p).unwrap_err().to_string().contains("mu1"));
    /// ```
    pub fn checked(self, path: &Path) -> Result<Buttocks> {
        let names = self.model.parameter_names();
        let bad = |what: String| Err(Error::input(Location::file(path), what));
        if self.params.len() != names.len() {
            return bad(format!(
                "{} parameters for {}: expected {} ({})",
                self.params.len(),
                self.model.key(),
                names.len(),
                names.join(", ")
            ));
        }
        if let Some((k, v)) = names.iter().zip(&self.params).find(|(_, v)| !v.is_finite()) {
            return bad(format!("parameter {k} = {v}: expected a finite number"));
        }
        let c = self.params[names.len() - 1];
        let initial = match self.model {
            Model::Linear => Some(("k", self.params[0])),
            Model::NeoHookean => Some(("mu", self.params[0])),
            Model::MooneyRivlin => Some(("mu1 + mu2", self.params[0] + self.params[1])),
            Model::Ogden => None,
        };
        if c < 0.0 {
            return bad(format!("parameter c = {c} N s/m: expected a damping of at least 0"));
        }
        if let Some((what, v)) = initial.filter(|(_, v)| *v <= 0.0) {
            return bad(format!(
                "{what} = {v}: expected a positive stiffness (a softening or unstable tissue is not physical)"
            ));
        }
        if !(self.thickness_factor.is_finite() && self.thickness_factor > 0.0) {
            return bad(format!(
                "thickness_factor = {}: expected a positive number",
                self.thickness_factor
            ));
        }
        Ok(self)
    }

    /// The thesis' prediction model on a chair of `chair_height_m` (m) with these buttocks and the
    /// tipping weight `w_t_n2` (N²).
    pub fn predict_model(&self, chair_height_m: f64, w_t_n2: f64) -> Result<PredictModel> {
        let c = self.params[self.params.len() - 1]; // the damping is the last parameter of every model
        PredictModel::thesis(
            chair_height_m,
            self.model.spring(&self.params),
            c,
            self.thickness_factor,
            w_t_n2,
        )
    }
}

/// The buttocks `wanted` (a study's or a case's): Table 4.1's, or fit-buttocks' choice in `dir`
/// (Table 4.1's of the wanted model when `table_4_1` and the file is missing).
pub fn buttocks(wanted: &StudyButtocks, dir: &Path, table_4_1: bool) -> Result<Buttocks> {
    let path = dir.join("chosen.toml");
    match wanted.source {
        ButtocksSource::Table41 => Buttocks::table_4_1(wanted.model),
        ButtocksSource::Chosen if table_4_1 && !path.exists() => Buttocks::table_4_1(wanted.model),
        ButtocksSource::Chosen => {
            let text = crate::io::text::read_input(&path, crate::io::text::MAX_SETTINGS_BYTES)
                .and_then(|b| crate::io::text::decode(b, &path))
                .map_err(|e| match e {
                    Error::Io { source, .. } => Error::input(
                        Location::file(&path),
                        format!("cannot read ({source}): run `sts-lab fit-buttocks` first, or pass --table-4-1"),
                    ),
                    e => e,
                })?;
            let c: crate::contact::files::Chosen =
                toml::from_str(&text).map_err(|e| crate::io::lab::toml_error(&path, &text, &e))?;
            let params = c
                .model
                .parameter_names()
                .iter()
                .map(|k| {
                    c.parameters.get(k).copied().ok_or_else(|| {
                        Error::input(Location::file(&path), format!("[parameters] {k}: expected a number"))
                    })
                })
                .collect::<Result<Vec<f64>>>()?;
            Buttocks {
                model: c.model,
                params,
                thickness_factor: c.thickness_factor,
                source: path.display().to_string(),
            }
            .checked(&path)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded studies carry the thesis' chairs (section 3.4, thesis_tables.toml) and read
    /// their buttocks from Table 4.1 or the choice as the thesis did (Chapter 3 linear, Chapter 4
    /// Mooney-Rivlin).
    #[test]
    fn embedded_studies_follow_the_thesis() {
        let studies = Study::embedded().unwrap();
        let ch3 = studies.iter().find(|s| s.name == "chapter3").unwrap();
        let heights: Vec<f64> = ch3.cases.iter().map(|c| c.chair_height_m).collect();
        assert_eq!(heights, crate::data::chair_heights_m().unwrap());
        assert_eq!(
            (ch3.buttocks.source.clone(), ch3.buttocks.model),
            (ButtocksSource::Table41, Model::Linear)
        );
        let ch4 = studies.iter().find(|s| s.name == "chapter4").unwrap();
        assert_eq!(
            (ch4.buttocks.source.clone(), ch4.buttocks.model),
            (ButtocksSource::Chosen, Model::MooneyRivlin)
        );
        let b = Buttocks::table_4_1(Model::Linear).unwrap();
        assert_eq!((b.params.clone(), b.thickness_factor), (vec![12700.0, 371.0], 1.0));
        assert_eq!(ch4.peaks_lower_than.as_deref(), Some("chapter3/chair_46cm"));
        // Chapter 5: the Chapter 4 model with muscles (section 5.3), compared with it (5.3.1)
        let ch5 = studies.iter().find(|s| s.name == "chapter5").unwrap();
        assert!(ch5.muscles && !ch4.muscles);
        assert_eq!((ch5.w_t_n2, ch5.thesis_duration_s), (1300.0, 2.0));
        assert_eq!(ch5.torque_cost_lower_than.as_deref(), Some("chapter4/chair_46cm"));
    }
}
