//! Figures of the predicted cases: optimal paths (3.6 / 4.14 / 5.11), events against normative STS
//! (3.10 / 4.17 / 5.15), active moments with the muscles' capacity (3.5 / 4.15 / 5.12), joint angles
//! against the cohort (3.8 / 4.16 / 5.14), peak hip flexion velocity per chair (3.9), and with
//! muscles the normalised forces (5.13), moment arms (5.7) and the patellar pulley (5.4).

use super::{missing, numbers};
use crate::error::{Error, Location, Result};
use crate::io::tables::CsvInput;
use crate::muscles::{Musculature, MUSCLE_ORDER};
use crate::plot::{Band, Chart, Series};
use crate::predict::record::CaseRecord;
use crate::predict::summary::Summary;
use crate::validation::{self, Curves, Normative, StudyValidation};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The kinds of per-case figure that each chapter of the thesis has.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    Torques,
    Angles,
    Paths,
    Events,
    Snapshots,
}

/// The thesis figure of `kind` for the chapter a case belongs to: Chapter 5 with muscles, Chapter
/// 3 with the linear buttocks, Chapter 4 with a hyperelastic one.
fn figure_number(case: &Case, kind: Kind) -> &'static str {
    let muscles = case.has("muscles.csv");
    let linear = case.summary.model.contact.model == "linear";
    let row = if muscles {
        ["5.12", "5.14", "5.11", "5.15", "5.10"]
    } else if linear {
        ["3.5", "3.8", "3.6", "3.10", "3.7"]
    } else {
        ["4.15", "4.16", "4.14", "4.17", "4.13"]
    };
    row[kind as usize]
}

/// The caption of a per-case figure: the case, `what` it shows, and the thesis figure of `kind`.
fn caption(case: &Case, what: &str, kind: Kind) -> String {
    format!("{}: {what} (thesis Figure {})", case.key(), figure_number(case, kind))
}

/// The CSV files of a case folder that its figures draw on.
/// The tables sampled at the motion's times, as paths.csv is: one row per sample each.
const SAMPLED_TABLES: [&str; 4] = ["reactions.csv", "torques.csv", "muscles.csv", "initial_paths.csv"];

const CASE_TABLES: [&str; 8] = [
    "paths.csv",
    "reactions.csv",
    "torques.csv",
    "muscles.csv",
    "geometry/moment_arms.csv",
    "geometry/patella.csv",
    "initial_paths.csv",
    "initial_controls.csv",
];

/// A predicted case with its files, each read once: study, name, folder, summary.toml, case.toml
/// and the CSV tables its figures draw on (a file that is missing or unreadable keeps its error,
/// and the figures that need it are skipped with it).
#[derive(Debug, Clone)]
pub struct Case {
    pub study: String,
    pub name: String,
    pub dir: PathBuf,
    pub summary: Summary,
    /// case.toml, or why it could not be read.
    pub record: Result<CaseRecord>,
    /// Each of [`CASE_TABLES`] with every column, or why it could not be read.
    tables: BTreeMap<&'static str, Result<CsvInput>>,
    /// The case's files the report names as its inputs: summary.toml and the CSVs of the folder
    /// and of its geometry/.
    pub files: Vec<PathBuf>,
}

impl Case {
    /// Read the case in `dir` of `study`: its summary.toml (an error when unreadable), case.toml
    /// and its tables.
    pub fn read(study: &str, dir: &Path) -> Result<Case> {
        Ok(Case::of(study, dir, Summary::read(&dir.join("summary.toml"))?))
    }

    /// The case in `dir` of `study` whose summary is `summary`: its case.toml and tables read.
    fn of(study: &str, dir: &Path, summary: Summary) -> Case {
        let mut tables: BTreeMap<&'static str, Result<CsvInput>> = CASE_TABLES
            .iter()
            .map(|f| (*f, CsvInput::read(&dir.join(f), &[])))
            .collect();
        let samples = tables["paths.csv"].as_ref().ok().map(CsvInput::len);
        for f in SAMPLED_TABLES {
            let rows = tables[f].as_ref().ok().map(CsvInput::len);
            if let (Some(n), Some(rows)) = (samples, rows.filter(|r| Some(*r) != samples)) {
                let e = Error::input(
                    Location::file(&dir.join(f)),
                    format!("{rows} rows where paths.csv has {n}: expected one row per sample of the motion (a truncated or mixed-up file)"),
                );
                tables.insert(f, Err(e));
            }
        }
        Case {
            study: study.to_string(),
            name: dir
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default(),
            dir: dir.to_path_buf(),
            record: CaseRecord::read(&dir.join(crate::predict::record::CASE_RECORD)),
            summary,
            tables,
            files: std::iter::once(dir.join("summary.toml"))
                .chain(csv_files(dir))
                .chain(csv_files(&dir.join("geometry")))
                .collect(),
        }
    }

    /// `study/case`, as the captions name it.
    pub fn key(&self) -> String {
        format!("{}/{}", self.study, self.name)
    }

    /// `study_case`, as the file names carry it.
    pub fn stem(&self) -> String {
        format!("{}_{}", self.study, self.name)
    }

    /// The predicted events (event0..event5, s), or an error saying they were not found.
    pub fn events(&self) -> Result<[f64; 6]> {
        self.summary.event_times_s(&self.dir.join("summary.toml"))
    }

    /// The table `file` of the case folder (one of [`CASE_TABLES`]), or why it could not be read.
    pub fn table(&self, file: &str) -> Result<&CsvInput> {
        match self.tables.get(file) {
            Some(t) => t.as_ref().map_err(Clone::clone),
            None => Err(Error::Bug(format!("{file} is not among a case's tables"))),
        }
    }

    /// Whether the case has the table `file` (`muscles.csv`: it is muscle-driven).
    pub fn has(&self, file: &str) -> bool {
        self.tables.get(file).is_some_and(|t| t.is_ok())
    }

    /// The columns `names` of the table `file` as numbers.
    pub fn columns(&self, file: &str, names: &[&str]) -> Result<Vec<Vec<f64>>> {
        numbers(&self.table(file)?.select(names)?)
    }

    /// The joint-angle RMSE (ankle, knee, hip; deg) that the thesis reports for this case's study
    /// and chair against Nuzik et al., where it reports one.
    pub fn thesis_rmse_deg(&self) -> Option<[f64; 3]> {
        let chair_cm = (100.0 * self.summary.model.chair_height_m).round() as u32;
        validation::thesis_rmse(&self.study, chair_cm).ok().flatten()
    }

    /// This case's joint-angle RMSE (ankle, knee, hip; deg) against the cohort, from its study's
    /// validation `v`, where it was computed.
    pub fn rmse_deg(&self, v: Option<&StudyValidation>) -> Option<[f64; 3]> {
        let key = self.key();
        let r = v?.case.iter().find(|k| k.key == key)?.rmse_deg?;
        Some([r.ankle, r.knee, r.hip])
    }
}

/// The CSV files in `dir`, sorted (none when it is not there).
fn csv_files(dir: &Path) -> Vec<PathBuf> {
    super::sorted_entries(dir, |p| p.extension().is_some_and(|x| x == "csv"))
}

/// Each study's validation.toml (beside its cases' folders), read once; absent or unreadable: none.
#[derive(Debug, Default)]
pub struct Validations(Vec<(PathBuf, StudyValidation)>);

impl Validations {
    /// The validations of the studies of `cases`, in order of first appearance.
    pub fn read(cases: &[Case]) -> Validations {
        let mut v: Vec<(PathBuf, StudyValidation)> = Vec::new();
        for case in cases {
            let path = validation_path(case);
            if v.iter().all(|(p, _)| *p != path) {
                if let Ok(read) = StudyValidation::read(&path) {
                    v.push((path, read));
                }
            }
        }
        Validations(v)
    }

    /// The validation of `case`'s study.
    pub fn of(&self, case: &Case) -> Option<&StudyValidation> {
        let path = validation_path(case);
        self.0.iter().find(|(p, _)| *p == path).map(|(_, v)| v)
    }

    /// Every validation read, with its file.
    pub fn all(&self) -> &[(PathBuf, StudyValidation)] {
        &self.0
    }
}

/// The validation.toml of `case`'s study.
fn validation_path(case: &Case) -> PathBuf {
    case.dir.parent().map(|d| d.join("validation.toml")).unwrap_or_default()
}

/// The caption's note of the joint-angle RMSEs: sts-lab's against the cohort drawn, and the thesis'
/// against Nuzik et al. as its reference, each where known.
fn rmse_note(rmse_deg: Option<[f64; 3]>, thesis_deg: Option<[f64; 3]>) -> String {
    let triple = |v: [f64; 3]| format!("{:.1}/{:.1}/{:.1} deg", v[0], v[1], v[2]);
    let mut note = String::new();
    if let Some(r) = rmse_deg {
        note += &format!("; RMSE against it ankle/knee/hip {}", triple(r));
    }
    if let Some(t) = thesis_deg {
        note += &format!("; thesis' RMSE {} vs Nuzik et al.", triple(t));
    }
    note
}

/// The case folders under `predict` (`<study>/<case>/` with a summary.toml), sorted, each read
/// once; a case whose summary cannot be read is a note in `skipped`.
pub fn cases(predict: &Path, skipped: &mut Vec<String>) -> Vec<Case> {
    let mut out = Vec::new();
    for (study_name, study) in super::named_folders(predict, |_| true, skipped) {
        for (_, dir) in super::named_folders(&study, |p| p.join("summary.toml").exists(), skipped) {
            match Case::read(&study_name, &dir) {
                Ok(case) => out.push(case),
                Err(e) => skipped.push(format!("unreadable: {e}")),
            }
        }
    }
    out
}

/// Figure 3.5 / 4.15 / 5.12: active moments per leg over time, each inside the muscles' isometric
/// capacity at the predicted posture, both bounds (the most flexing and the most extending moment
/// eq 5.10 allows, shaded in the joint's colour). The knee's capacity steps where flexion crosses
/// 90°: eq 5.5 switches from Y_B2 to Y_B1 there, so the patella moves on continuously but turns a
/// corner, and the rectus femoris' and vasti's moment arms jump (3.4 to 3.9 cm and 3.6 to 4.0 cm on
/// the reference female).
pub fn torques(case: &Case) -> Result<Chart> {
    let c = case.columns(
        "torques.csv",
        &["t_s", "ankle_active_nm", "knee_active_nm", "hip_active_nm"],
    )?;
    let p = case.columns("paths.csv", &["ankle_deg", "knee_deg", "hip_deg"])?;
    let model = &case.summary.model;
    let m = Musculature::thesis(model.leg.length_m, model.thigh.length_m)?;
    let capacity: Vec<[[f64; 2]; 3]> = (0..c[0].len())
        .map(|k| {
            m.capacity_nm(crate::body::JointAngles {
                ankle: p[0][k].to_radians(),
                knee: p[1][k].to_radians(),
                hip: p[2][k].to_radians(),
            })
        })
        .collect();
    let mut series = Vec::new();
    let mut bands = Vec::new();
    for (j, joint) in ["ankle", "knee", "hip"].iter().enumerate() {
        series.push(Series {
            label: format!("{joint} active"),
            points: c[0].iter().copied().zip(c[j + 1].iter().copied()).collect(),
            dashed: false,
        });
        bands.push(Band {
            label: format!("{joint} capacity"),
            x: c[0].clone(),
            lower: capacity.iter().map(|cap| cap[j][0]).collect(),
            upper: capacity.iter().map(|cap| cap[j][1]).collect(),
        });
    }
    Ok(Chart {
        title: caption(
            case,
            "active joint moments inside the muscles' capacity (the knee's steps at 90° flexion, where eq 5.5 switches branch and the quadriceps' moment arms jump)",
            Kind::Torques,
        ),
        x_label: "time (s)".into(),
        y_label: "moment per leg (N m)".into(),
        series,
        bands,
        ..Chart::default()
    })
}

/// Figure 3.8 / 4.16 / 5.14: joint angles over % STS (event0 0 %, seat-off 47 %, event5 100 %)
/// against the cohort's mean ± SD.
///
/// Its caption gives the joint-angle RMSE `rmse_deg` (ankle, knee, hip; deg, from the study's
/// validation) beside the thesis' for the case, where each is known.
pub fn angles(case: &Case, curves: &Curves, n: &Normative, rmse_deg: Option<[f64; 3]>) -> Result<Chart> {
    let events = case.events().ok();
    let r = case.columns("reactions.csv", &["t_s", "seat_fy_n"])?;
    let seat_off = r[0].iter().zip(&r[1]).find(|(_, f)| **f == 0.0).map(|(t, _)| *t);
    let anchors =
        validation::anchors_s(events.as_ref(), seat_off, crate::data::prediction_window()?).ok_or_else(|| {
            missing(
                &case.dir.join("reactions.csv"),
                "a sample without seat force (seat-off)",
            )
        })?;
    let [t0, _, t5] = anchors;
    let p = case.columns("paths.csv", &["t_s", "ankle_deg", "knee_deg", "hip_deg"])?;
    let pct = |t: f64| validation::percent_at(t, anchors);
    let mut series = Vec::new();
    let mut bands = Vec::new();
    let x: Vec<f64> = (0..=100).map(f64::from).collect();
    for (j, joint) in ["ankle", "knee", "hip"].iter().enumerate() {
        series.push(Series {
            label: format!("{joint} predicted"),
            points: p[0]
                .iter()
                .zip(&p[j + 1])
                .filter(|(t, _)| (t0..=t5).contains(*t))
                .map(|(t, a)| (pct(*t), *a))
                .collect(),
            dashed: false,
        });
        bands.push(Band {
            label: format!("{joint} cohort mean ± SD"),
            x: x.clone(),
            lower: (0..=100).map(|k| curves.mean_deg[j][k] - curves.sd_deg[j][k]).collect(),
            upper: (0..=100).map(|k| curves.mean_deg[j][k] + curves.sd_deg[j][k]).collect(),
        });
    }
    Ok(Chart {
        title: caption(
            case,
            &format!(
                "joint angles vs {}{}{}",
                n.cohort_name(),
                rmse_note(rmse_deg, case.thesis_rmse_deg()),
                if events.is_some() {
                    ""
                } else {
                    "; events not found: from the end of sitting to the start of standing"
                }
            ),
            Kind::Angles,
        ),
        x_label: "STS (%; seat-off at 47 %)".into(),
        y_label: "angle (deg)".into(),
        series,
        bands,
        ..Chart::default()
    })
}

/// Figure 5.13: F / F_max of every muscle over time.
pub fn muscle_forces(case: &Case) -> Result<Chart> {
    let names: Vec<String> = MUSCLE_ORDER.iter().map(|n| format!("{n}_f_over_f_max")).collect();
    let mut wanted: Vec<&str> = vec!["t_s"];
    wanted.extend(names.iter().map(String::as_str));
    let c = case.columns("muscles.csv", &wanted)?;
    Ok(Chart {
        title: format!("{}: normalised muscle forces (thesis Figure 5.13)", case.key()),
        x_label: "time (s)".into(),
        y_label: "F / F_max".into(),
        series: MUSCLE_ORDER
            .iter()
            .enumerate()
            .map(|(i, n)| Series {
                label: n.replace('_', " "),
                points: c[0].iter().copied().zip(c[i + 1].iter().copied()).collect(),
                dashed: i >= 7,
            })
            .collect(),
        ..Chart::default()
    })
}

/// Figure 5.7: moment arms (mm) over one joint's range, every muscle crossing it.
pub fn moment_arms(case: &Case, joint: &str) -> Result<Chart> {
    let t = case
        .table("geometry/moment_arms.csv")?
        .select(&["muscle", "joint", "angle_deg", "moment_arm_m"])?;
    let mut series: Vec<Series> = Vec::new();
    for r in 0..t.len() {
        if t.text(r, 1) != joint {
            continue;
        }
        let name = t.text(r, 0).replace('_', " ");
        let point = (t.number(r, 2)?, 1000.0 * t.number(r, 3)?);
        match series.iter_mut().find(|s| s.label == name) {
            Some(s) => s.points.push(point),
            None => series.push(Series {
                label: name,
                points: vec![point],
                dashed: false,
            }),
        }
    }
    Ok(Chart {
        title: format!("Moment arms about the {joint}, other joints at 0 (thesis Figure 5.7)"),
        x_label: format!("{joint} angle (deg; flexion / dorsiflexion +)"),
        y_label: "moment arm (mm; + flexion / dorsiflexion)".into(),
        series,
        ..Chart::default()
    })
}

/// Figure 5.4: the patellar pulley over knee flexion.
pub fn patella(case: &Case) -> Result<Chart> {
    let names = ["knee_deg", "x_b_m", "y_pre_m", "x_m", "y_m"];
    let c = case.columns("geometry/patella.csv", &names)?;
    let labels = ["X_B (eq 5.1)", "Y_pre (eq 5.5)", "X (eq 5.7)", "Y (eq 5.8)"];
    Ok(Chart {
        title: "Patellar pulley location vs knee angle (thesis Figure 5.4)".into(),
        x_label: "knee flexion (deg)".into(),
        y_label: "position from the knee centre (cm; X anterior, Y proximal)".into(),
        series: labels
            .iter()
            .enumerate()
            .map(|(i, l)| Series {
                label: l.to_string(),
                points: c[0].iter().copied().zip(c[i + 1].iter().map(|v| 100.0 * v)).collect(),
                dashed: i < 2,
            })
            .collect(),
        ..Chart::default()
    })
}

/// The case a Chapter's paths are compared with (dashed): Chapter 4 with Chapter 3 at 46 cm, Chapter
/// 5 with Chapter 4 (Figures 4.14, 5.11).
fn previous_chapter(study: &str) -> Option<&'static str> {
    match study {
        "chapter4" => Some("chapter3"),
        "chapter5" => Some("chapter4"),
        _ => None,
    }
}

/// The case of the previous chapter that `case`'s paths are compared with, among `found`.
pub fn previous_case<'a>(case: &Case, found: &'a [Case]) -> Option<&'a Case> {
    let study = previous_chapter(&case.study)?;
    found.iter().find(|c| c.study == study && c.name == case.name)
}

/// Figure 3.6 / 4.14 / 5.11: the optimal paths (hip X and Y relative to the ankle, m; HAT
/// inclination, rad) over the window, with the `previous` chapter's case of the same name dashed.
pub fn optimal_paths(case: &Case, previous: Option<&Case>) -> Result<Chart> {
    let names = ["t_s", "hip_cmd_x_m", "hip_cmd_y_m", "hat_cmd_rad"];
    let labels = ["hip X (m)", "hip Y (m)", "HAT inclination (rad)"];
    let mut series = Vec::new();
    let mut add = |c: &[Vec<f64>], tag: &str, dashed: bool| {
        for (k, l) in labels.iter().enumerate() {
            series.push(Series {
                label: format!("{l}{tag}"),
                points: c[0].iter().copied().zip(c[k + 1].iter().copied()).collect(),
                dashed,
            });
        }
    };
    add(&case.columns("paths.csv", &names)?, "", false);
    let previous = previous.and_then(|p| Some((p.study.as_str(), p.columns("paths.csv", &names).ok()?)));
    if let Some((p, c)) = &previous {
        add(c, &format!(", {p}"), true);
    }
    Ok(Chart {
        title: caption(case, "optimal paths", Kind::Paths),
        x_label: "time (s)".into(),
        y_label: "hip position (m) / HAT inclination (rad)".into(),
        series,
        ..Chart::default()
    })
}

/// The caption's note when the sources include a synthetic cohort.
fn sources_note(n: &Normative) -> &'static str {
    super::cohort::cohort_note(n.synthetic && n.cohort_events.is_ok())
}

/// Mean ± SD bands over event0..event5 of each source.
fn sd_bands(sources: &[(&str, &crate::data::EventStats)]) -> Vec<Band> {
    sources
        .iter()
        .map(|(name, s)| Band {
            label: format!("{name} ± SD"),
            x: (0..6).map(f64::from).collect(),
            lower: (0..6).map(|k| s.mean[k] - s.sd[k]).collect(),
            upper: (0..6).map(|k| s.mean[k] + s.sd[k]).collect(),
        })
        .collect()
}

/// Each source's mean over event0..event5 as a line.
fn mean_lines(sources: &[(&str, &crate::data::EventStats)], dashed: bool) -> Vec<Series> {
    sources
        .iter()
        .map(|(name, s)| Series {
            label: format!("{name} mean"),
            points: (0..6).map(|k| (k as f64, s.mean[k])).collect(),
            dashed,
        })
        .collect()
}

/// Figure 3.10 / 4.17 / 5.15: the predicted events (s from event0) beside the normative sources'
/// mean ± SD (Table 4.2 and the cohort).
pub fn event_timing(case: &Case, n: &Normative) -> Result<Chart> {
    let ev = case.events()?;
    let sources = n.sources();
    // the means first, in their bands' colours; the prediction after them
    let mut series = mean_lines(&sources, true);
    series.push(Series {
        label: "predicted".into(),
        points: (0..6).map(|k| (k as f64, ev[k] - ev[0])).collect(),
        dashed: false,
    });
    // the thesis' own predicted duration of the case, a reference mark at event5
    let dots = case
        .record
        .as_ref()
        .map(|r| Series {
            label: format!("thesis' predicted duration ({:.2} s)", r.case.thesis_duration_s),
            points: vec![(5.0, r.case.thesis_duration_s)],
            dashed: false,
        })
        .into_iter()
        .collect();
    Ok(Chart {
        title: format!(
            "{}{}",
            caption(case, "Kralj events vs normative STS", Kind::Events),
            sources_note(n)
        ),
        x_label: "event (0-5)".into(),
        y_label: "time from event0 (s)".into(),
        series,
        bands: sd_bands(&sources),
        dots,
        x_integer: true,
        ..Chart::default()
    })
}

/// Figure 2.4-style: the normative event timing of the sources (mean ± SD, s from event0).
pub fn normative_timing(n: &Normative) -> Chart {
    let sources = n.sources();
    Chart {
        title: format!(
            "Normative Kralj event timing (thesis Figure 2.4 style, Table 4.2){}",
            sources_note(n)
        ),
        x_label: "event (0-5)".into(),
        y_label: "time from event0 (s)".into(),
        series: mean_lines(&sources, false),
        bands: sd_bands(&sources),
        x_integer: true,
        ..Chart::default()
    }
}

/// Figure 3.9: peak hip flexion angular velocity (deg/s) per chair height (cm) of the cases of
/// `study` (their summary's `[model] chair_height_m`), each case a marker. The thesis prints the
/// figure without its values; its text gives the trend, which the caption quotes.
pub fn hip_velocity_per_chair(found: &[Case], study: &str) -> Result<Chart> {
    let mut points = Vec::new();
    for case in found.iter().filter(|c| c.study == study) {
        let chair = case.summary.model.chair_height_m;
        let c = case.columns("paths.csv", &["dphi_thigh_rad_s", "dphi_hat_rad_s"])?;
        let peak = c[0]
            .iter()
            .zip(&c[1])
            .map(|(t, h)| (h - t).to_degrees())
            .fold(f64::NEG_INFINITY, f64::max);
        points.push((100.0 * chair, peak));
    }
    if points.len() < 2 {
        return Err(missing(Path::new(study), "cases at two chair heights or more"));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Chart {
        title: format!(
            "{study}: peak hip flexion velocity per chair (thesis Figure 3.9, which prints no values; \
             its text: lower at 51 cm than at 42 and 46 cm)"
        ),
        x_label: "chair height (cm)".into(),
        y_label: "peak hip flexion velocity (deg/s)".into(),
        dots: vec![Series {
            label: String::new(),
            points: points.clone(),
            dashed: false,
        }],
        series: vec![Series {
            label: "predicted".into(),
            points,
            dashed: false,
        }],
        ..Chart::default()
    })
}

/// Snapshots drawn per stick figure (Figures 3.7 / 4.13 / 5.10: "evenly spaced snapshots").
const SNAPSHOTS: usize = 6;
/// Drawing only: horizontal distance between consecutive snapshots, m.
const SNAPSHOT_SPACING_M: f64 = 0.9;
/// Drawing only: the seat drawn from this far behind to this far in front of the sitting IT, m
/// (the model's chair is a horizontal surface without edges).
const SEAT_DRAWN_M: (f64, f64) = (0.2, 0.25);
/// Points on the drawn outline of the buttocks and the head.
const OUTLINE_POINTS: usize = 24;
/// Drawing only: the head's radius, m, a circle inside the HAT's end.
const HEAD_RADIUS_M: f64 = 0.1;
/// Drawing only: the times sit this far below the floor, m.
const TIME_BELOW_FLOOR_M: f64 = 0.04;

/// The buttocks around the IT (m): a circle of the undeformed thickness `l0_m`, its lower half
/// flattened to the seat at `seat_y_m` when compressed.
fn buttocks_outline(it: (f64, f64), l0_m: f64, seat_y_m: f64) -> Vec<(f64, f64)> {
    let below = (it.1 - seat_y_m).clamp(0.0, l0_m);
    (0..=OUTLINE_POINTS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / OUTLINE_POINTS as f64;
            let r_y = if a.sin() < 0.0 { below } else { l0_m };
            (it.0 + l0_m * a.cos(), it.1 + r_y * a.sin())
        })
        .collect()
}

/// Figure 3.7 / 4.13 / 5.10: evenly spaced snapshots of the predicted motion from event0 to event5
/// (the whole window when the events were not found), side by side: segments, buttocks, feet,
/// chair and floor, to scale (m, relative to the first snapshot's ankle).
pub fn snapshots(case: &Case) -> Result<Chart> {
    let p = case.columns("paths.csv", &["t_s", "phi_leg_rad", "phi_thigh_rad", "phi_hat_rad"])?;
    let it = case.columns("reactions.csv", &["it_x_m", "it_y_m"])?;
    let model = &case.summary.model;
    let lengths = [model.leg.length_m, model.thigh.length_m, model.hat.length_m];
    let (heel, toe, ankle_y) = (model.foot.heel_m, model.foot.toe_m, model.foot.ankle_height_m);
    let seat_y = model.chair_height_m - ankle_y;
    let l0 = model.contact.undeformed_thickness_m;
    let (t0, t1) = case.events().map_or((p[0][0], p[0][p[0].len() - 1]), |e| (e[0], e[5]));
    let times: Vec<f64> = (0..SNAPSHOTS)
        .map(|k| t0 + (t1 - t0) * k as f64 / (SNAPSHOTS - 1) as f64)
        .collect();
    let line = |label: &str, points: Vec<(f64, f64)>| Series {
        label: label.into(),
        points,
        dashed: false,
    };
    let floor_x = (it[0][0] - SEAT_DRAWN_M.0).min(-heel);
    let mut series = vec![line(
        "floor",
        vec![
            (floor_x, -ankle_y),
            (toe + SNAPSHOT_SPACING_M * (SNAPSHOTS - 1) as f64, -ankle_y),
        ],
    )];
    let mut notes = Vec::new();
    for (k, t) in times.iter().enumerate() {
        // the sample nearest t
        let r = (0..p[0].len())
            .min_by(|a, b| (p[0][*a] - t).abs().total_cmp(&(p[0][*b] - t).abs()))
            .unwrap_or(0);
        let dx = SNAPSHOT_SPACING_M * k as f64;
        let shift = |v: Vec<(f64, f64)>| v.into_iter().map(|(x, y)| (x + dx, y)).collect::<Vec<_>>();
        let seat = (it[0][0] - SEAT_DRAWN_M.0, it[0][0] + SEAT_DRAWN_M.1);
        series.push(line(
            "chair",
            shift(vec![
                (seat.0, -ankle_y),
                (seat.0, seat_y),
                (seat.1, seat_y),
                (seat.1, -ankle_y),
            ]),
        ));
        series.push(line(
            "buttocks",
            shift(buttocks_outline((it[0][r], it[1][r]), l0, seat_y)),
        ));
        series.push(line(
            "foot",
            shift(vec![(-heel, -ankle_y), (toe, -ankle_y), (0.0, 0.0), (-heel, -ankle_y)]),
        ));
        let phi = [p[1][r], p[2][r], p[3][r]];
        let body = crate::body::kinematics::chain_points(lengths, phi);
        series.push(line(
            "leg, thigh, HAT",
            shift(body.iter().map(|q| (q[0], q[1])).collect()),
        ));
        let down = crate::body::along(phi[2]).map(|u| -HEAD_RADIUS_M * u);
        let centre = (body[3][0] + down[0], body[3][1] + down[1]);
        let head = (0..=OUTLINE_POINTS).map(|k| {
            let a = std::f64::consts::TAU * k as f64 / OUTLINE_POINTS as f64;
            (centre.0 + HEAD_RADIUS_M * a.cos(), centre.1 + HEAD_RADIUS_M * a.sin())
        });
        series.push(line("leg, thigh, HAT", shift(head.collect())));
        notes.push(((dx, -ankle_y - TIME_BELOW_FLOOR_M), format!("{t:.2} s")));
    }
    let at: Vec<String> = times.iter().map(|t| format!("{t:.2}")).collect();
    Ok(Chart {
        title: caption(case, &format!("snapshots at {} s", at.join(", ")), Kind::Snapshots),
        x_label: "anterior position (m; snapshots 0.9 m apart)".into(),
        y_label: "height above the ankle (m)".into(),
        series,
        notes,
        equal_aspect: true,
        ..Chart::default()
    })
}

/// Figure 3.3: the initial paths (hip X and Y relative to the ankle, m; HAT inclination, rad) the
/// routine started from, with their sitting, motion and standing control points.
pub fn initial_paths(case: &Case) -> Result<Chart> {
    let names = ["hip_x_m", "hip_y_m", "hat_rad"];
    let labels = ["hip X (m)", "hip Y (m)", "HAT inclination (rad)"];
    let mut wanted = vec!["t_s"];
    wanted.extend(names);
    let c = case.columns("initial_paths.csv", &wanted)?;
    let controls = case.table("initial_controls.csv")?.select(&["path", "t_s", "value"])?;
    let mut dots = Vec::new();
    for (name, label) in names.iter().zip(labels) {
        let mut points = Vec::new();
        for r in (0..controls.len()).filter(|r| controls.text(*r, 0) == *name) {
            points.push((controls.number(r, 1)?, controls.number(r, 2)?));
        }
        dots.push(Series {
            label: format!("{label}: control points"),
            points,
            dashed: false,
        });
    }
    Ok(Chart {
        title: format!(
            "{}: initial paths with sitting, motion and standing components (thesis Figure 3.3)",
            case.key()
        ),
        x_label: "time (s)".into(),
        y_label: "hip position (m) / HAT inclination (rad)".into(),
        series: labels
            .iter()
            .enumerate()
            .map(|(k, l)| Series {
                label: l.to_string(),
                points: c[0].iter().copied().zip(c[k + 1].iter().copied()).collect(),
                dashed: false,
            })
            .collect(),
        dots,
        ..Chart::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A case whose events were not found is drawn from the end of sitting (0.5 s, 0 %) through
    /// seat-off (the first sample without seat force, 2.0 s, 47 %) to the start of standing (4.5 s,
    /// 100 %), as validate compares it: 3.25 s is half-way from seat-off, 47 + 53 / 2 = 73.5 %.
    /// A summary whose events were not found (every model number 0).
    fn summary_without_events() -> Summary {
        use crate::predict::summary::{Contact, Events, FootParameters, ModelParameters, Weights};
        let text = include_str!("../../experiments/default.toml");
        let routine = crate::experiment::Experiment::parse(text, std::path::Path::new("default.toml"))
            .unwrap()
            .predict
            .routine;
        let segment = crate::anatomy::Segment {
            mass_kg: 0.0,
            length_m: 0.0,
            com_m: 0.0,
            inertia_kgm2: 0.0,
        };
        Summary {
            feasible: false,
            cost_torque: 0.0,
            cost_error: 0.0,
            cost_muscles: 0.0,
            cost: 0.0,
            degree: 3,
            sitting_hat_rad: 0.0,
            duration_s: None,
            events: Events {
                times_s: None,
                not_found: Some("out of order".into()),
            },
            departures: Default::default(),
            check: vec![],
            optima: vec![],
            starts: vec![],
            history: vec![],
            model: ModelParameters {
                mass_kg: 0.0,
                gravity_m_s2: 9.81,
                chair_height_m: 0.0,
                it_in_hat_m: [0.0; 2],
                seat_friction: 0.0,
                seat_friction_velocity_m_s: 0.0,
                dt_s: 0.0,
                weights: Weights {
                    w_h_n2: 0.0,
                    w_t_n2: 0.0,
                    w_l_m2: 0.0,
                    w_s_m2: 0.0,
                },
                leg: segment,
                thigh: segment,
                hat: segment,
                foot: FootParameters {
                    mass_kg: 0.0,
                    heel_m: 0.0,
                    toe_m: 0.0,
                    ankle_height_m: 0.0,
                    friction: 0.0,
                },
                contact: Contact {
                    model: "linear".into(),
                    source: String::new(),
                    thickness_factor: 1.0,
                    undeformed_thickness_m: 0.0,
                    parameters: Default::default(),
                },
            },
            routine,
        }
    }

    #[test]
    fn angles_without_events_use_the_rests_and_seat_off_and_quote_both_rmses() {
        let dir = std::env::temp_dir().join(format!("sts_report_angles_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let times: Vec<f64> = (0..=20).map(|k| 0.25 * k as f64).collect();
        let mut reactions = String::from("t_s,seat_fy_n\n");
        let mut paths = String::from("t_s,ankle_deg,knee_deg,hip_deg\n");
        for t in &times {
            reactions += &format!("{t},{}\n", if *t < 2.0 { 300.0 } else { 0.0 });
            paths += &format!("{t},10,20,30\n");
        }
        std::fs::write(dir.join("reactions.csv"), reactions).unwrap();
        std::fs::write(dir.join("paths.csv"), paths).unwrap();
        let case = Case::of(
            "chapter4",
            &dir,
            Summary {
                model: crate::predict::summary::ModelParameters {
                    chair_height_m: 0.46,
                    ..summary_without_events().model
                },
                ..summary_without_events()
            },
        );
        let t = crate::data::table_4_2().unwrap();
        let n = Normative {
            kralj_1990: t.kralj_1990,
            thesis_experiment: t.thesis_experiment,
            cohort_events: Err(crate::Error::rejected("none")),
            cohort_curves: Err(crate::Error::rejected("none")),
            synthetic: true,
        };
        let flat = || std::array::from_fn(|_| vec![0.0; 101]);
        let curves = Curves {
            mean_deg: flat(),
            sd_deg: flat(),
            trials: 1,
        };
        let c = angles(&case, &curves, &n, Some([1.04, 2.26, 3.0])).unwrap();
        let x: Vec<f64> = c.series[0].points.iter().map(|p| p.0).collect();
        assert_eq!((x[0], x[6], x.last().copied()), (0.0, 47.0, Some(100.0)));
        assert!((x[11] - 73.5).abs() < 1e-12, "{x:?}");
        assert!(c.title.contains("events not found"), "{}", c.title);
        // the thesis' Chapter 4 RMSE at 46 cm (hip, knee, ankle 8.9, 8.0, 4.8 deg) beside ours
        assert!(
            c.title.contains(
                "; RMSE against it ankle/knee/hip 1.0/2.3/3.0 deg; thesis' RMSE 4.8/8.0/8.9 deg vs Nuzik et al."
            ),
            "{}",
            c.title
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The buttocks outline: 10 cm tissue whose IT is 4 cm above the seat reaches down to the seat
    /// exactly, up to 10 cm above the IT, and 10 cm to either side; off the seat it is a circle.
    #[test]
    fn buttocks_outline_is_flattened_on_the_seat() {
        let o = buttocks_outline((0.2, 0.44), 0.10, 0.40);
        let (lo, hi) = o
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        assert!((lo - 0.40).abs() < 1e-12 && (hi - 0.54).abs() < 1e-12, "{lo} {hi}");
        let xs = o
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        assert!((xs.0 - 0.1).abs() < 1e-12 && (xs.1 - 0.3).abs() < 1e-12);
        let free = buttocks_outline((0.0, 1.0), 0.10, 0.40);
        assert!(free
            .iter()
            .all(|p| ((p.0.powi(2) + (p.1 - 1.0).powi(2)).sqrt() - 0.10).abs() < 1e-12));
    }
}
