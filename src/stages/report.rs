//! `sts-lab report`: the figures regenerated from `analysis/` only (SVG and PNG, captions naming the
//! thesis figure), and `reports/index.html` linking them with the validation tables. A figure whose
//! inputs are missing is skipped with a one-line note. Figures from the cohort say when it is
//! synthetic.
//!
//! Figures so far: the normative event timing (2.4 style); per study with several chairs, peak hip
//! flexion velocity per chair (3.9); per predicted case, the optimal paths with the previous
//! chapter's dashed (3.6 / 4.14 / 5.11), the events against normative STS (3.10 / 4.17 / 5.15),
//! active joint moments with the muscles' capacity (3.5 / 4.15 / 5.12), joint angles against the
//! cohort's band (3.8 / 4.16 / 5.14); per muscle-driven case, normalised muscle forces (5.13), moment
//! arms (5.7) and the patellar pulley (5.4).

use super::validate::{read_curves, Curves};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::tables::CsvInput;
use crate::muscles::{Musculature, MUSCLE_ORDER};
use crate::plot::{png, svg, Band, Chart, Series};
use std::path::{Path, PathBuf};

/// Options of `sts-lab report`.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The analysis folder (ingest/, buttocks/, predict/).
    pub analysis: PathBuf,
    /// Output folder (figures and index.html).
    pub out: PathBuf,
}

/// One figure written: file stem, caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub stem: String,
    pub caption: String,
}

/// What `report` did: the figures, the notes on what it skipped, the index path.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    pub figures: Vec<Figure>,
    pub skipped: Vec<String>,
    pub index: PathBuf,
}

/// The thesis figure numbers (torques, joint angles) of a case: Chapter 5's with muscles, Chapter 4's
/// for the `chapter4` study, else Chapter 3's.
fn thesis_figures(study: &str, case: &Path) -> (&'static str, &'static str) {
    if case.join("muscles.csv").exists() {
        ("5.12", "5.14")
    } else if study == "chapter4" {
        ("4.15", "4.16")
    } else {
        ("3.5", "3.8")
    }
}

/// A figure input that is not there: the file and what was expected.
fn missing(path: &Path, what: &str) -> Error {
    Error::input(crate::error::Location::file(path), format!("expected {what}"))
}

/// Columns of a CSV as numbers.
fn columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let t = CsvInput::read(path, names)?;
    (0..names.len())
        .map(|k| (0..t.len()).map(|r| t.number(r, k)).collect::<Result<Vec<f64>>>())
        .collect()
}

fn write_figure(out: &Path, stem: &str, chart: &Chart) -> Result<()> {
    let s = svg(chart)?;
    write_atomic(&out.join(format!("{stem}.svg")), s.as_bytes())?;
    write_atomic(&out.join(format!("{stem}.png")), &png(&s)?)
}

/// The predicted events of a case's summary.toml (event0..event5, s), if found.
fn events(summary: &Path) -> Option<[f64; 6]> {
    let t: toml::Table = std::fs::read_to_string(summary).ok()?.parse().ok()?;
    let v = t.get("events")?.get("times_s")?.as_array()?;
    let times: Vec<f64> = v.iter().filter_map(|x| x.as_float()).collect();
    times.try_into().ok()
}

/// The segment lengths of a case's summary.toml [model] (leg, thigh, m).
fn segment_lengths(summary: &Path) -> Option<(f64, f64)> {
    let t: toml::Table = std::fs::read_to_string(summary).ok()?.parse().ok()?;
    let m = t.get("model")?;
    Some((
        m.get("leg")?.get("length_m")?.as_float()?,
        m.get("thigh")?.get("length_m")?.as_float()?,
    ))
}

/// Figure 3.5 / 4.15 / 5.12: active moments per leg over time with the muscles' isometric capacity
/// in the direction of each joint's peak (dashed).
fn torques(case: &Path, study: &str, key: &str) -> Result<Chart> {
    let c = columns(
        &case.join("torques.csv"),
        &["t_s", "ankle_active_nm", "knee_active_nm", "hip_active_nm"],
    )?;
    let p = columns(&case.join("paths.csv"), &["ankle_deg", "knee_deg", "hip_deg"])?;
    let summary = case.join("summary.toml");
    let (leg, thigh) =
        segment_lengths(&summary).ok_or_else(|| missing(&summary, "[model.leg] and [model.thigh] length_m"))?;
    let m = Musculature::thesis(leg, thigh)?;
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
    for (j, joint) in ["ankle", "knee", "hip"].iter().enumerate() {
        let active = &c[j + 1];
        series.push(Series {
            label: format!("{joint} active"),
            points: c[0].iter().copied().zip(active.iter().copied()).collect(),
            dashed: false,
        });
        let peak = active
            .iter()
            .copied()
            .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
        let side = usize::from(peak >= 0.0); // the capacity in the direction of the peak
        series.push(Series {
            label: format!("{joint} capacity"),
            points: c[0].iter().zip(&capacity).map(|(t, cap)| (*t, cap[j][side])).collect(),
            dashed: true,
        });
    }
    let (fig, _) = thesis_figures(study, case);
    Ok(Chart {
        title: format!("{key}: active joint moments (thesis Figure {fig})"),
        x_label: "time (s)".into(),
        y_label: "moment per leg (N m)".into(),
        series,
        bands: Vec::new(),
    })
}

/// Figure 3.8 / 4.16 / 5.14: joint angles over % STS (event0 0 %, seat-off 47 %, event5 100 %)
/// against the cohort's mean ± SD.
fn angles(case: &Path, study: &str, key: &str, curves: &Curves, synthetic: bool) -> Result<Chart> {
    let summary = case.join("summary.toml");
    let ev = events(&summary)
        .ok_or_else(|| missing(&summary, "[events] times_s (the predicted Kralj events were not found)"))?;
    let p = columns(&case.join("paths.csv"), &["t_s", "ankle_deg", "knee_deg", "hip_deg"])?;
    let pct = |t: f64| {
        if t <= ev[2] {
            47.0 * (t - ev[0]) / (ev[2] - ev[0])
        } else {
            47.0 + 53.0 * (t - ev[2]) / (ev[5] - ev[2])
        }
    };
    let mut series = Vec::new();
    let mut bands = Vec::new();
    let x: Vec<f64> = (0..=100).map(f64::from).collect();
    for (j, joint) in ["ankle", "knee", "hip"].iter().enumerate() {
        series.push(Series {
            label: format!("{joint} predicted"),
            points: p[0]
                .iter()
                .zip(&p[j + 1])
                .filter(|(t, _)| (ev[0]..=ev[5]).contains(*t))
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
    let (_, fig) = thesis_figures(study, case);
    let cohort = if synthetic {
        "SYNTHETIC cohort (sts-lab synth)"
    } else {
        "ingested cohort"
    };
    Ok(Chart {
        title: format!("{key}: joint angles vs {cohort} (thesis Figure {fig})"),
        x_label: "STS (%; seat-off at 47 %)".into(),
        y_label: "angle (deg)".into(),
        series,
        bands,
    })
}

/// Figure 5.13: F / F_max of every muscle over time.
fn muscle_forces(case: &Path, key: &str) -> Result<Chart> {
    let names: Vec<String> = MUSCLE_ORDER.iter().map(|n| format!("{n}_f_over_f_max")).collect();
    let mut wanted: Vec<&str> = vec!["t_s"];
    wanted.extend(names.iter().map(String::as_str));
    let c = columns(&case.join("muscles.csv"), &wanted)?;
    Ok(Chart {
        title: format!("{key}: normalised muscle forces (thesis Figure 5.13)"),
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
        bands: Vec::new(),
    })
}

/// Figure 5.7: moment arms (mm) over one joint's range, every muscle crossing it.
fn moment_arms(case: &Path, joint: &str) -> Result<Chart> {
    let t = CsvInput::read(
        &case.join("geometry/moment_arms.csv"),
        &["muscle", "joint", "angle_deg", "moment_arm_m"],
    )?;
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
        bands: Vec::new(),
    })
}

/// Figure 5.4: the patellar pulley over knee flexion.
fn patella(case: &Path) -> Result<Chart> {
    let names = ["knee_deg", "x_b_m", "y_pre_m", "x_m", "y_m"];
    let c = columns(&case.join("geometry/patella.csv"), &names)?;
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
        bands: Vec::new(),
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

/// Figure 3.6 / 4.14 / 5.11: the optimal paths (hip X and Y relative to the ankle, m; HAT
/// inclination, rad) over the window, with the previous chapter's case of the same name dashed.
fn optimal_paths(case: &Path, study: &str, key: &str) -> Result<Chart> {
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
    add(&columns(&case.join("paths.csv"), &names)?, "", false);
    let previous = previous_chapter(study).and_then(|p| {
        let other = case.parent()?.parent()?.join(p).join(case.file_name()?);
        columns(&other.join("paths.csv"), &names).ok().map(|c| (p, c))
    });
    if let Some((p, c)) = &previous {
        add(c, &format!(", {p}"), true);
    }
    let fig = match study {
        "chapter4" => "4.14",
        "chapter5" => "5.11",
        _ => "3.6",
    };
    Ok(Chart {
        title: format!("{key}: optimal paths (thesis Figure {fig})"),
        x_label: "time (s)".into(),
        y_label: "hip position (m) / HAT inclination (rad)".into(),
        series,
        bands: Vec::new(),
    })
}

/// The normative event sources (Table 4.2's two and the cohort when ingested), named.
fn event_sources(n: &super::validate::Normative) -> Vec<(&'static str, &crate::data::EventStats)> {
    let mut sources = vec![
        ("Kralj et al. 1990", &n.kralj_1990),
        ("thesis experiment", &n.thesis_experiment),
    ];
    if let Ok(c) = &n.cohort_events {
        sources.push((
            if n.synthetic {
                "SYNTHETIC cohort (sts-lab synth)"
            } else {
                "ingested cohort"
            },
            c,
        ));
    }
    sources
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
fn event_timing(case: &Path, study: &str, key: &str, n: &super::validate::Normative) -> Result<Chart> {
    let summary = case.join("summary.toml");
    let ev = events(&summary)
        .ok_or_else(|| missing(&summary, "[events] times_s (the predicted Kralj events were not found)"))?;
    let sources = event_sources(n);
    let fig = match study {
        "chapter4" => "4.17",
        "chapter5" => "5.15",
        _ => "3.10",
    };
    let mut series = vec![Series {
        label: "predicted".into(),
        points: (0..6).map(|k| (k as f64, ev[k] - ev[0])).collect(),
        dashed: false,
    }];
    series.extend(mean_lines(&sources, true));
    Ok(Chart {
        title: format!("{key}: Kralj events vs normative STS (thesis Figure {fig})"),
        x_label: "event (0-5)".into(),
        y_label: "time from event0 (s)".into(),
        series,
        bands: sd_bands(&sources),
    })
}

/// Figure 2.4-style: the normative event timing of the sources (mean ± SD, s from event0).
fn normative_timing(n: &super::validate::Normative) -> Chart {
    let sources = event_sources(n);
    Chart {
        title: "Normative Kralj event timing (thesis Figure 2.4 style, Table 4.2)".into(),
        x_label: "event (0-5)".into(),
        y_label: "time from event0 (s)".into(),
        series: mean_lines(&sources, false),
        bands: sd_bands(&sources),
    }
}

/// Figure 3.9: peak hip flexion angular velocity (deg/s) per chair height (cm) of the cases of
/// `study` (their summary's `[model] chair_height_m`).
fn hip_velocity_per_chair(found: &[(String, String, PathBuf)], study: &str) -> Result<Chart> {
    let mut points = Vec::new();
    for (_, _, dir) in found.iter().filter(|(s, _, _)| s == study) {
        let summary = dir.join("summary.toml");
        let t: toml::Table = std::fs::read_to_string(&summary)
            .ok()
            .and_then(|x| x.parse().ok())
            .ok_or_else(|| missing(&summary, "a readable summary"))?;
        let chair = t
            .get("model")
            .and_then(|m| m.get("chair_height_m"))
            .and_then(|v| v.as_float())
            .ok_or_else(|| missing(&summary, "[model] chair_height_m"))?;
        let c = columns(&dir.join("paths.csv"), &["dphi_thigh_rad_s", "dphi_hat_rad_s"])?;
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
        title: format!("{study}: peak hip flexion velocity per chair (thesis Figure 3.9)"),
        x_label: "chair height (cm)".into(),
        y_label: "peak hip flexion velocity (deg/s)".into(),
        series: vec![Series {
            label: "predicted".into(),
            points,
            dashed: false,
        }],
        bands: Vec::new(),
    })
}

/// The case folders under `predict` (`<study>/<case>/` with a summary.toml), sorted.
fn cases(predict: &Path) -> Vec<(String, String, PathBuf)> {
    let mut out = Vec::new();
    let dirs = |p: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(p)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|p| p.is_dir())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    for study in dirs(predict) {
        for case in dirs(&study) {
            if case.join("summary.toml").exists() {
                let name = |p: &Path| {
                    p.file_name()
                        .map(|n| n.to_string_lossy().to_string())
                        .unwrap_or_default()
                };
                out.push((name(&study), name(&case), case));
            }
        }
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Run `sts-lab report`.
pub fn run(opts: &ReportOptions) -> Result<ReportSummary> {
    let mut figures = Vec::new();
    let mut skipped = Vec::new();
    let ingest = opts.analysis.join("ingest");
    let curves = read_curves(&ingest.join("kinematics.parquet"));
    let normative = super::validate::normative(&ingest)?;
    let synthetic = normative.synthetic;
    let predict = opts.analysis.join("predict");
    let found = cases(&predict);
    if found.is_empty() {
        skipped.push(format!("prediction figures: no case under {}", predict.display()));
    }
    let add =
        |stem: String, chart: Result<Chart>, figures: &mut Vec<Figure>, skipped: &mut Vec<String>| -> Result<()> {
            match chart {
                Ok(c) => {
                    write_figure(&opts.out, &stem, &c)?;
                    figures.push(Figure { stem, caption: c.title });
                }
                Err(e) => skipped.push(format!("{stem}: {e}")),
            }
            Ok(())
        };
    add(
        "normative_timing".into(),
        Ok(normative_timing(&normative)),
        &mut figures,
        &mut skipped,
    )?;
    let mut studies: Vec<&str> = found.iter().map(|(s, _, _)| s.as_str()).collect();
    studies.dedup();
    for study in studies
        .iter()
        .filter(|s| found.iter().filter(|(x, _, _)| x == *s).count() > 1)
    {
        add(
            format!("hip_velocity_{study}"),
            hip_velocity_per_chair(&found, study),
            &mut figures,
            &mut skipped,
        )?;
    }
    for (study, case, dir) in &found {
        let key = format!("{study}/{case}");
        let stem = format!("{study}_{case}");
        add(
            format!("paths_{stem}"),
            optimal_paths(dir, study, &key),
            &mut figures,
            &mut skipped,
        )?;
        add(
            format!("events_{stem}"),
            event_timing(dir, study, &key, &normative),
            &mut figures,
            &mut skipped,
        )?;
        add(
            format!("torques_{stem}"),
            torques(dir, study, &key),
            &mut figures,
            &mut skipped,
        )?;
        let angle_chart = match &curves {
            Ok(c) => angles(dir, study, &key, c, synthetic),
            Err(e) => Err(missing(
                &ingest.join("kinematics.parquet"),
                &format!("the cohort's joint-angle curves ({e})"),
            )),
        };
        add(format!("angles_{stem}"), angle_chart, &mut figures, &mut skipped)?;
        if dir.join("muscles.csv").exists() {
            add(
                format!("muscle_forces_{stem}"),
                muscle_forces(dir, &key),
                &mut figures,
                &mut skipped,
            )?;
            for joint in ["ankle", "knee", "hip"] {
                add(
                    format!("moment_arms_{joint}_{stem}"),
                    moment_arms(dir, joint),
                    &mut figures,
                    &mut skipped,
                )?;
            }
            add(format!("patella_{stem}"), patella(dir), &mut figures, &mut skipped)?;
        }
    }
    let index = opts.out.join("index.html");
    write_atomic(&index, index_html(&figures, &skipped, &found, synthetic).as_bytes())?;
    Ok(ReportSummary {
        figures,
        skipped,
        index,
    })
}

/// `index.html`: self-contained (no network), every figure with its caption and both formats, each
/// study's validation.toml, and the notes on skipped figures.
fn index_html(figures: &[Figure], skipped: &[String], cases: &[(String, String, PathBuf)], synthetic: bool) -> String {
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sts-lab report</title>\n<style>body{font-family:sans-serif;max-width:960px;margin:auto} figure{margin:1em 0} img{max-width:100%} pre{background:#f4f4f4;padding:.5em;overflow:auto}</style></head><body>\n<h1>sts-lab report</h1>\n");
    h += &format!(
        "<p>sts-lab {} — regenerated from analysis/ by <code>sts-lab report</code>.</p>\n",
        env!("CARGO_PKG_VERSION")
    );
    if synthetic {
        h += "<p><strong>The cohort is SYNTHETIC</strong> (written by <code>sts-lab synth</code>): figures and tables derived from it are not measured data.</p>\n";
    }
    h += "<h2>Figures</h2>\n";
    for f in figures {
        h += &format!(
            "<figure><img src=\"{0}.png\" alt=\"{1}\"><figcaption>{1} (<a href=\"{0}.svg\">SVG</a>, <a href=\"{0}.png\">PNG</a>)</figcaption></figure>\n",
            f.stem,
            escape(&f.caption)
        );
    }
    if !skipped.is_empty() {
        h += "<h2>Skipped</h2>\n<ul>\n";
        for s in skipped {
            h += &format!("<li>{}</li>\n", escape(s));
        }
        h += "</ul>\n";
    }
    h += "<h2>Validation</h2>\n";
    let mut studies: Vec<(&str, PathBuf)> = Vec::new();
    for (study, _, dir) in cases {
        if let (Some(parent), false) = (dir.parent(), studies.iter().any(|(s, _)| s == study)) {
            studies.push((study, parent.to_path_buf()));
        }
    }
    for (study, dir) in studies {
        if let Ok(text) = std::fs::read_to_string(dir.join("validation.toml")) {
            h += &format!("<h3>{}</h3>\n<pre>{}</pre>\n", escape(study), escape(&text));
        }
    }
    h += "</body></html>\n";
    h
}
