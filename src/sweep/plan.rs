//! A sweep's cases: the base case with each combination of axis values applied, and each case's
//! identity (a hash of every input of its prediction).

use super::{case_name, Axis, Sweep, Value};
use crate::error::{Error, Location, Result};
use crate::predict::routine::RoutineSettings;
use crate::predict::study::{Buttocks, Case, Study};
use crate::sensitivity::case_identity;

/// One planned case: its name, axis values, the study and buttocks it runs with, and its identity
/// (a hash of every input of its prediction).
#[derive(Debug, Clone)]
pub struct PlannedCase {
    pub name: String,
    pub values: Vec<Value>,
    pub identity: String,
    pub(crate) study: Study,
    pub(crate) buttocks: Buttocks,
}

/// The base case with one case's axis values applied.
fn applied(sweep: &Sweep, base: &Study, k: usize, b: &Buttocks, values: &[Value]) -> Result<(Study, Buttocks)> {
    let mut study = base.clone();
    let mut case: Case = base.cases[k].clone();
    let mut b = b.clone();
    // the model first: the other buttocks axes act on its parameters, whatever the axis order
    let mut ordered: Vec<(&Axis, &Value)> = sweep.axes.iter().zip(values).collect();
    ordered.sort_by_key(|(a, _)| a.parameter != "buttocks.model");
    for (axis, v) in ordered {
        match (axis.parameter.as_str(), v) {
            ("buttocks.model", v) => {
                let model = super::buttocks_model(&v.text())
                    .map_err(|e| Error::input(Location::file(&sweep.file), e.to_string()))?;
                b = Buttocks::table_4_1(model)?; // Table 4.1's parameters with the thesis' own L
            }
            (p, Value::Number(x)) if p.starts_with("buttocks.") => {
                let name = &p["buttocks.".len()..];
                let names = b.model.parameter_names();
                let k = names.iter().position(|n| *n == name).ok_or_else(|| {
                    Error::input(
                        Location::file(&sweep.file),
                        format!(
                            "axis {p}: the {} buttocks have the parameters {}",
                            b.model.label(),
                            names.join(", ")
                        ),
                    )
                })?;
                b.params[k] = *x;
                b.source = format!("{} with {name} = {}", b.source, v.text());
            }
            ("chair_height_m", Value::Number(x)) => case.chair_height_m = *x,
            ("foot_ap_m", Value::Number(x)) => case.foot_ap_m = Some(*x),
            ("seat_friction", Value::Number(x)) => case.seat_friction = Some(*x),
            ("subject", v) => case.subject = Some(super::subject(&v.text(), &sweep.participants)?),
            ("stiffness_scale", Value::Number(x)) => {
                // every spring parameter; the damping c (the last) stays
                let n = b.params.len().saturating_sub(1);
                b.params[..n].iter_mut().for_each(|p| *p *= x);
                b.source = format!("{} x stiffness {}", b.source, v.text());
            }
            (p, Value::Number(x)) if p.starts_with("strength_scale") => {
                if !case.muscles {
                    return Err(Error::input(
                        Location::file(&sweep.base_study),
                        format!("axis {p}: expected a muscle-driven base case (muscles = true, Chapter 5)"),
                    ));
                }
                for m in super::scaled_muscles(p)?.unwrap_or_default() {
                    case.strength_scales.push((m, *x));
                }
            }
            (p, v) => {
                let key = p.strip_prefix("departures.").unwrap_or(p);
                study.departures = study.departures.choosing(key, &v.text())?;
            }
        }
    }
    let parameters: Vec<String> = sweep.axes.iter().map(|a| a.parameter.clone()).collect();
    case.name = case_name(&parameters, values);
    study.name = sweep.name.clone();
    study.cases = vec![case];
    Ok((study, b))
}

/// Every case of the sweep, in plan order.
pub fn plan(sweep: &Sweep, base: &Study, b: &Buttocks, settings: &RoutineSettings) -> Result<Vec<PlannedCase>> {
    let k = match &sweep.base_case {
        None => 0,
        Some(name) => base.cases.iter().position(|c| &c.name == name).ok_or_else(|| {
            Error::input(
                Location::file(&sweep.base_study),
                format!("base_case '{name}': no such case in study {}", base.name),
            )
        })?,
    };
    let planned = sweep
        .cases()
        .into_iter()
        .map(|values| {
            let (study, buttocks) = applied(sweep, base, k, b, &values)?;
            let c = &study.cases[0];
            let bits: Vec<String> = buttocks
                .params
                .iter()
                .map(|p| format!("{:016x}", p.to_bits()))
                .collect();
            let text = format!(
                "{c:?}|{}|{}|{:016x}|{}|{settings:?}|{}|{}",
                buttocks.model.key(),
                bits.join(","),
                buttocks.thickness_factor.to_bits(),
                case_identity(&study.departures, c.muscles)?,
                env!("CARGO_PKG_VERSION"),
                crate::SOURCE_SHA256,
            );
            Ok(PlannedCase {
                name: c.name.clone(),
                values,
                identity: crate::io::sha256_hex(text.as_bytes()),
                study,
                buttocks,
            })
        })
        .collect::<Result<Vec<PlannedCase>>>()?;
    let mut names: Vec<(&str, usize)> = planned.iter().enumerate().map(|(k, c)| (c.name.as_str(), k)).collect();
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(Error::input(
            Location::file(&sweep.file),
            format!(
                "cases {} and {} are both named '{}' (their values print alike): expected values that differ in their printed form",
                w[0].1 + 1,
                w[1].1 + 1,
                w[0].0
            ),
        ));
    }
    Ok(planned)
}

/// The most cases one sweep file may hold; a larger campaign is several sweeps (each its own
/// table). A sweep of more than [`CONFIRM_CASES`] cases runs only with `--yes` or `--shard`.
pub const MAX_CASES: usize = 10_000_000;

/// Sweeps of more cases than this ask for `--yes` (or a `--shard`) before they run.
pub const CONFIRM_CASES: usize = 10_000;

/// Parse `K/N` (1 ≤ K ≤ N).
///
/// ```
/// assert_eq!(sts_lab::sweep::plan::shard("2/3"), Ok((2, 3)));
/// assert!(sts_lab::sweep::plan::shard("4/3").is_err());
/// ```
pub fn shard(text: &str) -> Result<(usize, usize)> {
    let bad = || Error::Usage(format!("--shard {text}: expected K/N with 1 <= K <= N"));
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The cases of the `k`-th (1-based) of `n` fixed, balanced slices: cases k, k + n, k + 2n, ...
///
/// ```
/// assert_eq!(sts_lab::sweep::plan::slice(&[1, 2, 3, 4, 5], 2, 2), vec![&2, &4]);
/// ```
pub fn slice<T>(cases: &[T], k: usize, n: usize) -> Vec<&T> {
    cases.iter().skip(k.saturating_sub(1)).step_by(n.max(1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::fit::Model;
    use std::path::Path;

    fn settings() -> RoutineSettings {
        crate::experiment::load(None, None).unwrap().experiment.predict.routine
    }

    fn sweep(axes: &str) -> Sweep {
        let text = format!("name = \"s\"\nbase_study = \"chapter3\"\nbase_case = \"chair_46cm\"\n{axes}");
        Sweep::parse(&text, Path::new("s.toml")).unwrap()
    }

    /// The cases of `s` over the built-in study `study` with Table 4.1's buttocks of `model`.
    fn planned(s: &Sweep, study: &str, model: Model) -> Result<Vec<PlannedCase>> {
        let base = Study::embedded()?.into_iter().find(|x| x.name == study).unwrap();
        plan(s, &base, &Buttocks::table_4_1(model)?, &settings())
    }

    /// The stiffness scale multiplies every spring parameter and leaves the damping: Table 4.1's
    /// linear k = 12 700 N/m and c = 371 N s/m, by hand.
    #[test]
    fn stiffness_scales_the_springs_not_the_damping() {
        let s = sweep("[[axis]]\nparameter = \"stiffness_scale\"\nvalues = [0.5, 2.0]\n");
        let cases = planned(&s, "chapter3", Model::Linear).unwrap();
        assert_eq!(cases[0].buttocks.params, vec![6350.0, 371.0]);
        assert_eq!(cases[1].buttocks.params, vec![25_400.0, 371.0]);
        assert_eq!(cases[1].study.cases[0].chair_height_m, 0.46);
        assert_ne!(cases[0].identity, cases[1].identity);
    }

    /// A knee-extensor axis scales the vasti and rectus femoris of a muscle-driven case, and is an
    /// error on a torque-driven one.
    #[test]
    fn strength_axes_need_muscles() {
        let axis = "[[axis]]\nparameter = \"strength_scale.knee_extensors\"\nvalues = [0.5]\n";
        let text = format!("name = \"w\"\nbase_study = \"chapter5\"\n{axis}");
        let s = Sweep::parse(&text, Path::new("w.toml")).unwrap();
        let cases = planned(&s, "chapter5", Model::MooneyRivlin).unwrap();
        let scales = &cases[0].study.cases[0].strength_scales;
        assert_eq!(
            scales,
            &vec![("vasti".to_string(), 0.5), ("rectus_femoris".to_string(), 0.5)]
        );
        let e = planned(&s, "chapter4", Model::MooneyRivlin).unwrap_err().to_string();
        assert!(e.contains("expected a muscle-driven base case"), "{e}");
    }

    /// A subject axis: de Leva's reference male (deleva.toml: 1.741 m, 73.0 kg), and a participant
    /// of the sweep's participants file by ID.
    #[test]
    fn subject_axes_name_references_and_participants() {
        let dir = std::env::temp_dir().join(format!("sts_lab_sweep_subject_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("people.csv"),
            "participant,sex,age_years,mass_kg,hip_to_floor_m,height_m,training_status\nP07,male,25,80.5,0.95,1.82,active\n",
        )
        .unwrap();
        let text = "name = \"s\"\nbase_study = \"chapter3\"\nparticipants = \"people.csv\"\n[[axis]]\nparameter = \"subject\"\nvalues = [\"reference_male\", \"P07\"]\n";
        let s = Sweep::parse(text, &dir.join("s.toml")).unwrap();
        let cases = planned(&s, "chapter3", Model::Linear).unwrap();
        use crate::anatomy::Sex;
        assert_eq!(cases[0].study.cases[0].subject, Some((Sex::Male, 1.741, 73.0)));
        assert_eq!(cases[1].study.cases[0].subject, Some((Sex::Male, 1.82, 80.5)));
        let bad = text.replace("\"P07\"", "\"P99\"");
        let e = Sweep::parse(&bad, &dir.join("s.toml")).unwrap_err().to_string();
        assert!(
            e.contains("subject 'P99'") && e.contains("reference_female, reference_male"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A model axis takes Table 4.1's parameters of each model, a parameter axis then sets one of
    /// them, whatever the axis order; a parameter the model lacks is an error naming the sweep file.
    #[test]
    fn buttocks_axes_choose_the_model_then_its_parameters() {
        let s = sweep("[[axis]]\nparameter = \"buttocks.mu1\"\nvalues = [300.0]\n[[axis]]\nparameter = \"buttocks.model\"\nvalues = [\"mooney_rivlin\", \"ogden\"]\n");
        let cases = planned(&s, "chapter3", Model::Linear).unwrap();
        let t = crate::data::table_4_1().unwrap();
        assert_eq!(cases[0].buttocks.model, Model::MooneyRivlin);
        assert_eq!(
            cases[0].buttocks.params,
            vec![300.0, t.mooney_rivlin.mu2_n, t.mooney_rivlin.c_ns_per_m]
        );
        assert_eq!(cases[1].buttocks.model, Model::Ogden);
        assert_eq!(cases[1].buttocks.params[0], 300.0);
        assert_eq!(cases[1].buttocks.params[3], t.ogden.alpha);
        let bad = sweep("[[axis]]\nparameter = \"buttocks.k\"\nvalues = [1.0e4]\n[[axis]]\nparameter = \"buttocks.model\"\nvalues = [\"ogden\"]\n");
        let e = planned(&bad, "chapter3", Model::Linear).unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("the Ogden buttocks have the parameters mu1, mu2, mu3, alpha, c"),
            "{e}"
        );
    }

    /// A departure axis sets the case's alternative; the identity follows it.
    #[test]
    fn a_departure_axis_sets_the_alternative() {
        let s = sweep("[[axis]]\nparameter = \"departures.seat_friction\"\nvalues = [\"mu025\", \"frictionless\"]\n");
        let cases = planned(&s, "chapter3", Model::Linear).unwrap();
        assert_eq!(
            cases[1].study.departures.get(crate::departures::Key::SeatFriction),
            "frictionless"
        );
        assert_eq!(cases[1].name, "seat_friction-frictionless");
        assert_ne!(cases[0].identity, cases[1].identity);
    }

    /// Foot placement and seat friction axes reach the case's model: the ankle 0.25 m ahead of
    /// the sitting hip is a sitting hip x of -0.25 m; the friction replaces the model's 0.25; a
    /// departure `frictionless` stays where no axis sets it.
    #[test]
    fn foot_and_friction_axes_set_the_model() {
        let s = sweep("[[axis]]\nparameter = \"foot_ap_m\"\nvalues = [0.25]\n[[axis]]\nparameter = \"seat_friction\"\nvalues = [0.3]\n");
        let cases = planned(&s, "chapter3", Model::Linear).unwrap();
        let c = &cases[0];
        let m = crate::predict::case::case_model(&c.study, &c.study.cases[0], &c.buttocks).unwrap();
        assert_eq!(m.initial_paths.sitting_hip_x_m, -0.25);
        assert_eq!(m.seat_friction, 0.3);
        assert_eq!(c.name, "foot_ap_m-0p25_seat_friction-0p3");
        let base = planned(
            &sweep("[[axis]]\nparameter = \"departures.seat_friction\"\nvalues = [\"frictionless\"]\n"),
            "chapter3",
            Model::Linear,
        )
        .unwrap();
        let b = &base[0];
        let m = crate::predict::case::case_model(&b.study, &b.study.cases[0], &b.buttocks).unwrap();
        assert_eq!((m.seat_friction, m.initial_paths.sitting_hip_x_m), (0.0, -0.30));
    }
}
