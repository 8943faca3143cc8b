//! Experiment campaigns: a sweep file names a base study case and axes of parameters; its cases are
//! the axes' Cartesian product (or the zipped lists), each a full prediction. This module reads the
//! file, plans the cases (`plan`) and builds the results table (`results`); `stages::sweep` runs them.

pub mod plan;
pub mod results;

pub use plan::{plan, PlannedCase};

use crate::departures::registry;
use crate::error::{Error, Location, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The parameters an axis can sweep.
pub const PARAMETERS: [&str; 11] = [
    "chair_height_m",
    "foot_ap_m",
    "seat_friction",
    "subject",
    "buttocks.model",
    "buttocks.<parameter>",
    "stiffness_scale",
    "strength_scale",
    "strength_scale.knee_extensors",
    "strength_scale.<muscle>",
    "departures.<key>",
];

/// The knee extensors among the ten equivalent muscles (Table 5.1): the vasti and rectus femoris.
pub const KNEE_EXTENSORS: [&str; 2] = ["vasti", "rectus_femoris"];

/// The ten equivalent muscles of the Chapter 5 model (src/data/muscles.toml `[groups]`).
pub fn muscle_names() -> Result<Vec<String>> {
    let t: toml::Table = crate::data::MUSCLES_TOML
        .parse()
        .map_err(|e| Error::Bug(format!("muscles.toml: {e}")))?;
    let groups = t
        .get("groups")
        .and_then(toml::Value::as_table)
        .ok_or_else(|| Error::Bug("muscles.toml: no [groups]".into()))?;
    Ok(groups.keys().cloned().collect())
}

/// The muscles a strength axis scales: every one (`strength_scale`), the knee extensors, or one.
pub fn scaled_muscles(parameter: &str) -> Result<Option<Vec<String>>> {
    let names = muscle_names()?;
    Ok(match parameter.strip_prefix("strength_scale") {
        Some("") => Some(names),
        Some(".knee_extensors") => Some(KNEE_EXTENSORS.map(String::from).to_vec()),
        Some(rest) => rest
            .strip_prefix('.')
            .filter(|m| names.iter().any(|n| n == m))
            .map(|m| vec![m.to_string()]),
        None => None,
    })
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination of the axes' values.
    #[default]
    Product,
    /// The i-th values of every axis together (all axes of one length).
    Zip,
}

/// One value of an axis.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Number(f64),
    Text(String),
}

impl Value {
    /// The value as a results-table cell and in a case name.
    pub fn text(&self) -> String {
        match self {
            Value::Number(x) => crate::io::tables::num(*x, 6)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string(),
            Value::Text(s) => s.clone(),
        }
    }
}

/// `[[axis]]` as written: a parameter and its values as a list or as `range = [first, last, step]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    parameter: String,
    #[serde(default)]
    values: Vec<Value>,
    #[serde(default)]
    range: Option<[f64; 3]>,
}

/// One axis: a parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub parameter: String,
    pub values: Vec<Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    #[serde(default)]
    title: String,
    base_study: String,
    #[serde(default)]
    base_case: Option<String>,
    #[serde(default)]
    combine: Combine,
    /// A participants.csv (relative to the sweep file) whose IDs a `subject` axis may name.
    #[serde(default)]
    participants: Option<String>,
    #[serde(rename = "axis")]
    axes: Vec<AxisFile>,
}

/// A sweep, checked: a safe name, a base study (a built-in name or a path, relative to the sweep
/// file), the base case (the study's first when not named) and its axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The sweep file (errors name it).
    pub file: PathBuf,
    pub name: String,
    pub title: String,
    pub base_study: PathBuf,
    pub base_case: Option<String>,
    pub combine: Combine,
    pub axes: Vec<Axis>,
    /// The participants a `subject` axis may name (empty without a participants file).
    pub participants: Vec<crate::io::Participant>,
}

/// The subject axis' built-in values: de Leva's reference subjects (deleva.toml; the male's stature
/// and mass are marked to verify there).
pub const REFERENCE_SUBJECTS: [&str; 2] = ["reference_female", "reference_male"];

/// A subject value as (sex, stature m, mass kg): a reference subject or a participant by ID.
pub fn subject(value: &str, participants: &[crate::io::Participant]) -> Result<(crate::anatomy::Sex, f64, f64)> {
    use crate::anatomy::Sex;
    let t: toml::Table = crate::data::DELEVA_TOML
        .parse()
        .map_err(|e| Error::Bug(format!("deleva.toml: {e}")))?;
    let number = |k: &str| {
        t.get(k)
            .and_then(toml::Value::as_float)
            .ok_or_else(|| Error::Bug(format!("deleva.toml: no {k}")))
    };
    match value {
        "reference_female" => Ok((
            Sex::Female,
            number("reference_stature_m")?,
            number("reference_mass_kg")?,
        )),
        "reference_male" => Ok((
            Sex::Male,
            number("reference_stature_male_m")?,
            number("reference_mass_male_kg")?,
        )),
        id => participants
            .iter()
            .find(|p| p.id == id)
            .map(|p| (p.sex, p.height_m, p.mass_kg))
            .ok_or_else(|| {
                Error::Usage(format!(
                    "subject '{id}': expected {} or a participant of the sweep's participants file",
                    REFERENCE_SUBJECTS.join(", ")
                ))
            }),
    }
}

/// The values of `range = [first, last, step]`, `last` included when the steps reach it (to 1e-9).
///
/// ```
/// let v = sts_lab::sweep::range_values([0.38, 0.44, 0.02]).unwrap();
/// assert_eq!(v.len(), 4);
/// assert!((v[3] - 0.44).abs() < 1e-12);
/// ```
pub fn range_values([first, last, step]: [f64; 3]) -> Result<Vec<f64>> {
    let n = (last - first) / step;
    if !(step.is_finite() && step != 0.0 && (-1e-9..=10_000.0).contains(&n)) {
        return Err(Error::rejected(format!(
            "range = [{first}, {last}, {step}]: expected a step that goes from first to last in at most 10 000 steps"
        )));
    }
    let steps = (n + 1e-9).floor() as usize;
    Ok((0..=steps).map(|k| first + k as f64 * step).collect())
}

impl Sweep {
    /// Read a sweep file.
    pub fn read(path: &Path) -> Result<Sweep> {
        let text = crate::io::text::read_text(path)?;
        Sweep::parse(crate::io::text::strip_bom(&text), path)
    }

    /// Parse sweep text read from `path` (named in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Sweep> {
        let f: SweepFile = toml::from_str(text).map_err(|e| crate::io::lab::toml_error(path, text, &e))?;
        let bad = |m: String| Error::input(Location::file(path), m);
        if !crate::io::safe_name(&f.name) {
            return Err(bad(format!(
                "name '{}': expected letters, digits, '_' and '-' (it names the output folder)",
                f.name
            )));
        }
        let participants = match &f.participants {
            Some(p) => crate::io::participants::read_participants(&path.parent().unwrap_or(Path::new(".")).join(p))?,
            None => Vec::new(),
        };
        let mut axes = Vec::new();
        for a in f.axes {
            let values = match (a.range, a.values.is_empty()) {
                (Some(r), true) => range_values(r)
                    .map_err(|m| bad(format!("axis {}: {m}", a.parameter)))?
                    .into_iter()
                    .map(Value::Number)
                    .collect(),
                (None, false) => a.values,
                _ => {
                    return Err(bad(format!(
                        "axis {}: expected either values = [...] or range = [first, last, step]",
                        a.parameter
                    )))
                }
            };
            check_axis(&a.parameter, &values, &participants).map_err(|m| bad(format!("axis {}: {m}", a.parameter)))?;
            if axes.iter().any(|x: &Axis| x.parameter == a.parameter) {
                return Err(bad(format!("axis {} given twice", a.parameter)));
            }
            axes.push(Axis {
                parameter: a.parameter,
                values,
            });
        }
        if axes.is_empty() {
            return Err(bad("expected at least one [[axis]]".into()));
        }
        if f.combine == Combine::Zip && axes.iter().any(|a| a.values.len() != axes[0].values.len()) {
            return Err(bad(
                "combine = \"zip\": expected every axis to have as many values".into()
            ));
        }
        let base = Path::new(&f.base_study);
        let base_study = match path.parent() {
            Some(dir) if base.extension().is_some() && base.is_relative() => dir.join(base),
            _ => base.to_path_buf(),
        };
        let sweep = Sweep {
            file: path.to_path_buf(),
            name: f.name,
            title: f.title,
            base_study,
            base_case: f.base_case,
            combine: f.combine,
            axes,
            participants,
        };
        if sweep.count() > plan::MAX_CASES {
            return Err(bad(format!(
                "{} cases: expected at most {} (split the campaign into several sweep files)",
                sweep.count(),
                plan::MAX_CASES
            )));
        }
        Ok(sweep)
    }

    /// How many cases [`Sweep::cases`] lists (saturating: a count too large for `usize` is
    /// `usize::MAX`), known without listing them.
    pub fn count(&self) -> usize {
        match self.combine {
            Combine::Zip => self.axes.first().map_or(0, |a| a.values.len()),
            Combine::Product => self.axes.iter().fold(1usize, |n, a| n.saturating_mul(a.values.len())),
        }
    }

    /// The cases: per case the value of every axis, in axis order; the first axis varies slowest.
    ///
    /// ```
    /// let s = sts_lab::sweep::Sweep::parse(
    ///     "name = \"s\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.42, 0.46]\n[[axis]]\nparameter = \"stiffness_scale\"\nvalues = [0.5, 1.0, 2.0]\n",
    ///     std::path::Path::new("s.toml"),
    /// ).unwrap();
    /// let cases = s.cases();
    /// assert_eq!(cases.len(), 6);
    /// assert_eq!(cases[1][1].text(), "1");
    /// ```
    pub fn cases(&self) -> Vec<Vec<Value>> {
        match self.combine {
            Combine::Zip => (0..self.axes[0].values.len())
                .map(|i| self.axes.iter().map(|a| a.values[i].clone()).collect())
                .collect(),
            Combine::Product => self.axes.iter().fold(vec![Vec::new()], |cases, a| {
                cases
                    .iter()
                    .flat_map(|c| {
                        a.values.iter().map(move |v| {
                            let mut next = c.clone();
                            next.push(v.clone());
                            next
                        })
                    })
                    .collect()
            }),
        }
    }
}

impl Sweep {
    /// Per case of [`Sweep::cases`], the cases next to it along each numeric axis: the nearest
    /// lower and higher value of that axis with every other axis' value the same (of a zipped
    /// sweep, whose axes move together, the cases before and after it when every axis is numeric).
    ///
    /// ```
    /// let s = sts_lab::sweep::Sweep::parse(
    ///     "name = \"s\"\nbase_study = \"chapter4\"\n[[axis]]\nparameter = \"subject\"\nvalues = [\"reference_female\", \"reference_male\"]\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46, 0.42, 0.50]\n",
    ///     std::path::Path::new("s.toml"),
    /// ).unwrap();
    /// let n = s.neighbours();
    /// assert_eq!(n[0], vec![1, 2]);      // 46 cm: 42 and 50 cm, same subject
    /// assert_eq!(n[4], vec![3]);         // the male's 42 cm: 46 cm only
    /// ```
    pub fn neighbours(&self) -> Vec<Vec<usize>> {
        let numeric = |a: &Axis| a.values.iter().all(|v| matches!(v, Value::Number(_)));
        let n = self.count();
        if self.combine == Combine::Zip {
            let all = self.axes.iter().all(numeric);
            return (0..n)
                .map(|i| match all {
                    true => [i.checked_sub(1), (i + 1 < n).then_some(i + 1)]
                        .into_iter()
                        .flatten()
                        .collect(),
                    false => Vec::new(),
                })
                .collect();
        }
        let strides: Vec<usize> = (0..self.axes.len())
            .map(|a| self.axes[a + 1..].iter().map(|x| x.values.len()).product())
            .collect();
        (0..n)
            .map(|i| {
                let mut out = Vec::new();
                for (a, axis) in self.axes.iter().enumerate().filter(|(_, a)| numeric(a)) {
                    let here = (i / strides[a]) % axis.values.len();
                    for other in nearest(&axis.values, here) {
                        out.push(i - here * strides[a] + other * strides[a]);
                    }
                }
                out
            })
            .collect()
    }
}

/// Indices of the nearest lower and the nearest higher number of `values` than the `k`-th (either
/// may be missing), lower first.
fn nearest(values: &[Value], k: usize) -> Vec<usize> {
    let x = |i: usize| match values[i] {
        Value::Number(x) => x,
        Value::Text(_) => f64::NAN,
    };
    let below = (0..values.len())
        .filter(|&i| x(i) < x(k))
        .max_by(|&i, &j| x(i).total_cmp(&x(j)));
    let above = (0..values.len())
        .filter(|&i| x(i) > x(k))
        .min_by(|&i, &j| x(i).total_cmp(&x(j)));
    below.into_iter().chain(above).collect()
}

/// A case's name from its values: `chair_height_m-0p46_stiffness_scale-2` (a safe folder name).
///
/// ```
/// use sts_lab::sweep::{case_name, Value};
/// let n = case_name(&["chair_height_m".into(), "departures.solver".into()], &[Value::Number(0.46), Value::Text("weighted_sum".into())]);
/// assert_eq!(n, "chair_height_m-0p46_solver-weighted_sum");
/// ```
pub fn case_name(parameters: &[String], values: &[Value]) -> String {
    parameters
        .iter()
        .zip(values)
        .map(|(p, v)| {
            let p = p.strip_prefix("departures.").unwrap_or(p);
            let v: String = v
                .text()
                .chars()
                .map(|c| match c {
                    '.' => 'p',
                    '-' => 'm',
                    c if c.is_ascii_alphanumeric() || c == '_' => c,
                    _ => '_',
                })
                .collect();
            format!("{p}-{v}")
        })
        .collect::<Vec<_>>()
        .join("_")
}

/// The buttocks model of a `buttocks.model` value (`linear`, `neo_hookean`, `mooney_rivlin`,
/// `ogden`).
///
/// ```
/// use sts_lab::contact::fit::Model;
/// assert_eq!(sts_lab::sweep::buttocks_model("ogden"), Ok(Model::Ogden));
/// assert!(sts_lab::sweep::buttocks_model("foam").is_err());
/// ```
pub fn buttocks_model(key: &str) -> Result<crate::contact::fit::Model> {
    use crate::contact::fit::Model;
    Model::ALL.into_iter().find(|m| m.key() == key).ok_or_else(|| {
        let keys: Vec<&str> = Model::ALL.iter().map(|m| m.key()).collect();
        Error::rejected(format!(
            "'{key}': expected a buttocks model, one of {}",
            keys.join(", ")
        ))
    })
}

/// An axis' parameter and values, checked: a known parameter, numbers in range, departures known.
fn check_axis(parameter: &str, values: &[Value], participants: &[crate::io::Participant]) -> Result<()> {
    let numbers = || -> Result<Vec<f64>> {
        values
            .iter()
            .map(|v| match v {
                Value::Number(x) if x.is_finite() => Ok(*x),
                _ => Err(Error::rejected(format!("expected numbers, found {}", v.text()))),
            })
            .collect()
    };
    match parameter {
        "buttocks.model" => values.iter().try_for_each(|v| buttocks_model(&v.text()).map(|_| ())),
        p if p.starts_with("buttocks.") => {
            let name = &p["buttocks.".len()..];
            // every model's parameter names, once each, sorted
            let known: std::collections::BTreeSet<&str> = crate::contact::fit::Model::ALL
                .iter()
                .flat_map(|m| m.parameter_names().iter().copied())
                .collect();
            if !known.contains(name) {
                let listed: Vec<String> = known.iter().map(|k| format!("buttocks.{k}")).collect();
                return Err(Error::rejected(format!(
                    "unknown buttocks parameter: expected buttocks.model or one of {}",
                    listed.join(", ")
                )));
            }
            numbers().map(|_| ())
        }
        "subject" => values
            .iter()
            .try_for_each(|v| subject(&v.text(), participants).map(|_| ())),
        "chair_height_m" | "foot_ap_m" | "seat_friction" => {
            let gate = crate::plausibility::gate(parameter)?;
            numbers()?.into_iter().try_for_each(|x| gate.check(x))
        }
        p if p == "stiffness_scale" || p.starts_with("strength_scale") => {
            if p != "stiffness_scale" && scaled_muscles(p)?.is_none() {
                let names = muscle_names()?;
                return Err(Error::rejected(format!(
                    "unknown muscle group: expected strength_scale, strength_scale.knee_extensors or strength_scale.<muscle> with one of {}",
                    names.join(", ")
                )));
            }
            match numbers()?.into_iter().find(|x| !(*x > 0.0 && *x <= 100.0)) {
                Some(x) => Err(Error::rejected(format!("{x}: expected a scale in (0, 100]"))),
                None => Ok(()),
            }
        }
        p => {
            let key = p.strip_prefix("departures.").ok_or_else(|| {
                Error::rejected(format!("unknown parameter: expected one of {}", PARAMETERS.join(", ")))
            })?;
            let d = registry()?
                .iter()
                .find(|d| d.key == key && d.set_in == "study")
                .ok_or_else(|| {
                    Error::rejected(format!(
                        "'{key}' is no departure a prediction sets (see `sts-lab departures --list`)"
                    ))
                })?;
            let names = d.names();
            match values.iter().find(|v| !names.contains(&v.text().as_str())) {
                Some(v) => Err(Error::rejected(format!(
                    "'{}': expected one of {}",
                    v.text(),
                    names.join(", ")
                ))),
                None => Ok(()),
            }
        }
    }
}

/// A sweep's Slurm job array: `shards` array tasks, each running its slice, then a merge job.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmJob {
    /// The `sts-lab sweep ...` command line every task shares (absolute paths), without `--shard`.
    pub command: Vec<String>,
    /// The folder the tasks run in.
    pub workdir: PathBuf,
    /// Where the scripts and the tasks' logs go.
    pub slurm_dir: PathBuf,
    pub name: String,
    pub shards: usize,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus: usize,
}

/// A shell word, quoted when it needs to be.
fn quoted(word: &str) -> String {
    if !word.is_empty() && word.chars().all(|c| c.is_ascii_alphanumeric() || "/._-=:+".contains(c)) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// The most CPUs per task `--slurm` asks for (the largest nodes of today's clusters have a few
/// hundred cores).
pub const MAX_CPUS: usize = 1024;

/// Whether `t` is a time limit in one of Slurm's forms: `minutes`, `minutes:seconds`,
/// `hours:minutes:seconds`, `days-hours`, `days-hours:minutes`, `days-hours:minutes:seconds`, or
/// `UNLIMITED` / `INFINITE`.
fn slurm_time(t: &str) -> bool {
    if ["UNLIMITED", "INFINITE"].contains(&t.to_ascii_uppercase().as_str()) {
        return true;
    }
    let number = |s: &str| !s.is_empty() && s.len() <= 6 && s.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = t.split_once('-').map_or((None, t), |(d, r)| (Some(d), r));
    let parts: Vec<&str> = rest.split(':').collect();
    days.is_none_or(number) && parts.len() <= 3 && parts.iter().all(|p| number(p))
}

/// Whether `word` can stand in an `#SBATCH` line, double-quoted: no control characters, quotes,
/// backslashes, `$`, backticks or `%` (Slurm's file-name patterns).
fn sbatch_word(word: &str) -> bool {
    !word.is_empty() && word.len() <= 4096 && word.chars().all(|c| !c.is_control() && !"\"'\\$`%".contains(c))
}

impl SlurmJob {
    /// This job when every value its scripts carry is one Slurm and the shell read as meant: the
    /// partition (letters, digits, `_`, `-`, `.`, `,`), the time limit ([`slurm_time`]), and the
    /// folders and command words (printable, no quotes or `$` in the `#SBATCH` lines; the command
    /// is shell-quoted, but a control character in it is refused too). An error names the value.
    ///
    /// ```
    /// let job = sts_lab::sweep::SlurmJob {
    ///     command: vec!["/opt/sts-lab".into()], workdir: "/d".into(), slurm_dir: "/d/out/slurm".into(),
    ///     name: "s".into(), shards: 1, partition: Some("debug\necho pwned".into()), time: None, cpus: 1,
    /// };
    /// assert!(job.checked().unwrap_err().to_string().contains("--partition"));
    /// ```
    pub fn checked(self) -> crate::Result<SlurmJob> {
        let bad = |what: &str, value: &str, expected: &str| {
            Err(Error::Usage(format!(
                "{what} {:?}: expected {expected}",
                value.chars().take(60).collect::<String>()
            )))
        };
        let partition = |p: &&str| p.is_empty() || !p.chars().all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c));
        if let Some(p) = self.partition.as_deref().filter(partition) {
            return bad(
                "--partition",
                p,
                "a partition name (letters, digits, '_', '-', '.', ',')",
            );
        }
        if !(1..=MAX_CPUS).contains(&self.cpus) {
            return bad(
                "--cpus",
                &self.cpus.to_string(),
                &format!("1 to {MAX_CPUS} CPUs per task"),
            );
        }
        if let Some(t) = self.time.as_deref().filter(|t| !slurm_time(t)) {
            return bad("--time", t, "a Slurm time limit such as 30, 01:00:00 or 2-00:00:00");
        }
        let slurm_dir = self.slurm_dir.to_string_lossy();
        if !sbatch_word(&slurm_dir) {
            return bad(
                "the Slurm folder",
                &slurm_dir,
                "a path without control characters, quotes, '\\', '$', '`' or '%' (it stands in #SBATCH lines)",
            );
        }
        let workdir = self.workdir.to_string_lossy();
        if workdir.chars().any(char::is_control) {
            return bad("the working folder", &workdir, "no control characters (newlines, tabs)");
        }
        if let Some(w) = self.command.iter().find(|w| w.chars().any(char::is_control)) {
            return bad("a command word", w, "no control characters (newlines, tabs)");
        }
        Ok(self)
    }

    fn header(&self, job: &str) -> String {
        let mut h = format!(
            "#!/bin/bash\n#SBATCH --job-name=\"{job}\"\n#SBATCH --output=\"{}/{job}-%A_%a.out\"\n#SBATCH --cpus-per-task={}\n",
            self.slurm_dir.display(),
            self.cpus
        );
        if let Some(p) = &self.partition {
            h += &format!("#SBATCH --partition=\"{p}\"\n");
        }
        if let Some(t) = &self.time {
            h += &format!("#SBATCH --time=\"{t}\"\n");
        }
        h += &format!(
            "set -euo pipefail\ncd {}\nexport RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-1}}\n",
            quoted(&self.workdir.to_string_lossy())
        );
        h
    }

    fn command_line(&self) -> String {
        self.command.iter().map(|w| quoted(w)).collect::<Vec<_>>().join(" ")
    }

    /// The array task script: shard `SLURM_ARRAY_TASK_ID + 1` of `SLURM_ARRAY_TASK_COUNT`.
    ///
    /// ```
    /// let job = sts_lab::sweep::SlurmJob {
    ///     command: vec!["/opt/sts-lab".into(), "sweep".into(), "/d/s.toml".into()],
    ///     workdir: "/d".into(), slurm_dir: "/d/out/slurm".into(), name: "s".into(),
    ///     shards: 3, partition: Some("debug".into()), time: None, cpus: 2,
    /// };
    /// let s = job.array_script();
    /// assert!(s.contains("#SBATCH --partition=\"debug\"") && s.contains("#SBATCH --cpus-per-task=2"));
    /// assert!(s.contains("--shard \"$((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT\""));
    /// ```
    pub fn array_script(&self) -> String {
        format!(
            "{}exec {} --quiet --shard \"$((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT\"\n",
            self.header(&format!("sts-sweep-{}", self.name)),
            self.command_line()
        )
    }

    /// The merge job's script.
    pub fn merge_script(&self) -> String {
        format!(
            "{}exec {} --merge\n",
            self.header(&format!("sts-sweep-{}-merge", self.name)),
            self.command_line()
        )
    }
}
