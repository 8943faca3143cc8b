//! `sts-lab report`: the figures regenerated from `analysis/` only (SVG and PNG, captions naming the
//! thesis figure), and `reports/index.html` linking them with the tables. A figure whose inputs are
//! missing is skipped with a one-line note. Figures and tables from the cohort say when it is
//! synthetic. The figures and tables are built by [`crate::report`]; this stage finds the inputs,
//! calls the builders and writes what they return.

use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::plot::layout::{Layout, PRINT, PRINT_DPI, SCREEN};
use crate::plot::{png, png_for_print, svg_in, Chart};
use crate::report::inputs::Analysis;
use crate::report::{cases, cohort, html, missing, results, sweeps, Figure, PRINT_DIR};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options of `sts-lab report`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReportOptions {
    /// The analysis folder (ingest/, buttocks/, predict/).
    #[arg(long, default_value = "analysis")]
    pub analysis: PathBuf,
    /// Output folder (figures and index.html).
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Also write report.html: the index with every figure embedded, one file to mail.
    #[arg(long)]
    pub single_file: bool,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// What `report` did: the figures, the notes on what it skipped, the index path.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    pub figures: Vec<Figure>,
    pub skipped: Vec<String>,
    pub index: PathBuf,
}

/// The console summary: what was skipped and why, the figures and the index.
pub fn console(r: &ReportSummary) -> String {
    let mut said: String = r.skipped.iter().map(|s| format!("report: skipped {s}\n")).collect();
    said += &format!("report: {} figures, {}\n", r.figures.len(), r.index.display());
    said
}

/// Write a figure as `stem`.svg/png for the screen (`draw` in [`SCREEN`]) and in `print/` at each
/// print width (`stem_85mm`.svg/png: sized in mm, the PNG at 300 dpi); returns the screen PNG.
fn write_figure(out: &Path, stem: &str, draw: impl Fn(&Layout) -> Result<String>) -> Result<Vec<u8>> {
    let s = draw(&SCREEN)?;
    write_atomic(&out.join(format!("{stem}.svg")), s.as_bytes())?;
    let screen_png = png(&s)?;
    write_atomic(&out.join(format!("{stem}.png")), &screen_png)?;
    for layout in PRINT {
        let s = draw(&layout)?;
        let name = out.join(PRINT_DIR).join(format!("{stem}_{}", layout.suffix));
        let width = layout.print_width_px().unwrap_or(layout.size_px.0);
        write_atomic(&name.with_extension("png"), &png_for_print(&s, width, PRINT_DPI)?)?;
        write_atomic(&name.with_extension("svg"), layout.sized(&s).as_bytes())?;
    }
    Ok(screen_png)
}

/// The figures written so far (with their screen PNGs) and the notes on those skipped.
struct Collector<'a> {
    out: &'a Path,
    figures: Vec<Figure>,
    pngs: BTreeMap<String, Vec<u8>>,
    skipped: Vec<String>,
}

impl Collector<'_> {
    /// Write `chart` as `stem`.svg/png, or note why it was skipped.
    fn add(&mut self, stem: String, chart: Result<Chart>) -> Result<()> {
        match chart {
            Ok(c) => {
                let png = write_figure(self.out, &stem, |l| svg_in(&c, l))?;
                self.pngs.insert(stem.clone(), png);
                self.figures.push(Figure { stem, caption: c.title });
            }
            Err(e) => self.skipped.push(format!("{stem}: {e}")),
        }
        Ok(())
    }

    /// Write the tornado `t` as `stem`.svg/png.
    fn add_tornado(&mut self, stem: String, t: crate::plot::tornado::Tornado) -> Result<()> {
        let png = write_figure(self.out, &stem, |l| crate::plot::tornado::svg_in(&t, l))?;
        self.pngs.insert(stem.clone(), png);
        self.figures.push(Figure { stem, caption: t.title });
        Ok(())
    }
}

/// The sensitivity study's figures and its tables, when `analysis/departures/` holds one; a study
/// that cannot be read is noted as skipped.
fn sensitivity_figures(c: &mut Collector, a: &Analysis) -> Result<Option<String>> {
    match &a.sensitivity {
        None => Ok(None),
        Some((Ok(study), _)) => {
            for (stem, t) in study.figures() {
                c.add_tornado(stem, t)?;
            }
            Ok(Some(study.table() + &study.muscles_table().unwrap_or_default()))
        }
        Some((Err(e), _)) => {
            c.skipped.push(format!("departures figures: {e}"));
            Ok(None)
        }
    }
}

/// The per-case figures of every case, and Figure 3.9 per study with several chairs.
fn case_figures(c: &mut Collector, a: &Analysis) -> Result<()> {
    let found = &a.cases;
    let mut studies: Vec<&str> = found.iter().map(|c| c.study.as_str()).collect();
    studies.dedup();
    for study in studies {
        if found.iter().filter(|x| x.study == study).count() > 1 {
            c.add(
                format!("hip_velocity_{study}"),
                cases::hip_velocity_per_chair(found, study),
            )?;
        }
    }
    for case in found {
        let stem = case.stem();
        c.add(format!("initial_paths_{stem}"), cases::initial_paths(case))?;
        c.add(
            format!("paths_{stem}"),
            cases::optimal_paths(case, cases::previous_case(case, found)),
        )?;
        c.add(format!("events_{stem}"), cases::event_timing(case, &a.normative))?;
        c.add(format!("torques_{stem}"), cases::torques(case))?;
        c.add(format!("snapshots_{stem}"), cases::snapshots(case))?;
        let angle_chart = match &a.normative.cohort_curves {
            Ok(k) => cases::angles(case, k, &a.normative, case.rmse_deg(a.validations.of(case))),
            Err(e) => Err(missing(
                &a.dir.join("ingest").join("kinematics.parquet"),
                &format!("the cohort's joint-angle curves ({e})"),
            )),
        };
        c.add(format!("angles_{stem}"), angle_chart)?;
        if case.has("muscles.csv") {
            c.add(format!("muscle_forces_{stem}"), cases::muscle_forces(case))?;
            for joint in ["ankle", "knee", "hip"] {
                c.add(format!("moment_arms_{joint}_{stem}"), cases::moment_arms(case, joint))?;
            }
            c.add(format!("patella_{stem}"), cases::patella(case))?;
        }
    }
    Ok(())
}

/// The cohort and buttocks-fit figures (Chapter 4) and Appendix B's springs.
fn cohort_figures(c: &mut Collector, a: &Analysis) -> Result<()> {
    let stems = [
        "seat_force_before_contact_loss",
        "deformation_before_contact_loss",
        "it_velocity_before_contact_loss",
    ];
    match &a.contact {
        Ok(contact) => {
            for (k, stem) in stems.iter().enumerate() {
                c.add(stem.to_string(), Ok(cohort::before_contact_loss(contact, k)))?;
            }
            c.add("force_deformation_loops".into(), Ok(cohort::loops(contact, false)))?;
            c.add("force_velocity_loops".into(), Ok(cohort::loops(contact, true)))?;
        }
        Err(e) => c.skipped.push(format!(
            "{}, force_deformation_loops, force_velocity_loops: {e}",
            stems.join(", ")
        )),
    }
    c.add("simulated_force".into(), cohort::simulated_force(&a.fit))?;
    c.add("model_errors".into(), cohort::errors(&a.fit))?;
    c.add("force_stretch".into(), cohort::force_stretch(&a.fit))?;
    c.add("springs_b1".into(), cohort::springs_b1())?;
    for (k, name) in ["neo_hookean", "mooney_rivlin", "ogden"].iter().enumerate() {
        c.add(format!("springs_b2_{name}"), cohort::springs_b2(k))?;
    }
    Ok(())
}

/// The report's date (UTC, YYYY-MM-DD): `source_date_epoch` (s since 1970, the reproducible-builds
/// `SOURCE_DATE_EPOCH` convention) when given, else today; a day's reruns are byte-identical.
fn report_date(source_date_epoch: Option<&str>) -> Result<String> {
    let seconds = match source_date_epoch {
        Some(s) => s.trim().parse::<i64>().map_err(|_| {
            Error::input(
                crate::error::Location::file(Path::new("SOURCE_DATE_EPOCH")),
                format!("expected whole seconds since 1970-01-01, found '{s}'"),
            )
        })?,
        None => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs() as i64),
    };
    chrono::DateTime::from_timestamp(seconds, 0)
        .map(|d| d.date_naive().to_string())
        .ok_or_else(|| Error::Bug(format!("date of {seconds} s out of range")))
}

/// Run `sts-lab report`.
pub fn run(opts: &ReportOptions) -> Result<ReportSummary> {
    let stages = ["ingest", "buttocks", "predict", "departures", "sweeps"];
    if !stages.iter().any(|s| opts.analysis.join(s).is_dir()) {
        return Err(Error::input(
            crate::error::Location::file(&opts.analysis),
            "nothing to draw: expected the outputs of ingest, fit-buttocks, predict, departures or sweep here; run `sts-lab ingest RAW` (then fit-buttocks and predict) first, or pass --analysis",
        ));
    }
    let out = super::output_dir(&opts.out, &[Some(&opts.analysis)], opts.force)?;
    let a = Analysis::read(&opts.analysis)?;
    let mut c = Collector {
        out: out.path(),
        figures: Vec::new(),
        pngs: BTreeMap::new(),
        skipped: a.unreadable_cases.clone(),
    };
    if a.cases.is_empty() {
        c.skipped.push(format!(
            "prediction figures: no case under {}",
            opts.analysis.join("predict").display()
        ));
    }
    c.add("normative_timing".into(), Ok(cases::normative_timing(&a.normative)))?;
    cohort_figures(&mut c, &a)?;
    case_figures(&mut c, &a)?;
    let sensitivity = sensitivity_figures(&mut c, &a)?;
    c.skipped.extend(a.unreadable_sweeps.iter().cloned());
    for s in &a.sweeps {
        for (stem, chart) in s.figures() {
            c.add(stem, Ok(chart))?;
        }
    }
    let date = report_date(std::env::var("SOURCE_DATE_EPOCH").ok().as_deref())?;
    let inputs: Vec<(PathBuf, String)> = a
        .inputs()
        .into_iter()
        .map(|p| {
            let sha = crate::io::sha256_file(&p);
            (p, sha)
        })
        .collect();
    let index = html::Index {
        figures: &c.figures,
        skipped: &c.skipped,
        analysis: &a,
        date: date.clone(),
        sensitivity,
        sweeps: a.sweeps.iter().map(sweeps::SweepResults::html).collect(),
        inputs: &inputs,
        embed: None,
    };
    write_atomic(&out.path().join("index.html"), html::index_html(&index).as_bytes())?;
    if opts.single_file {
        let single = html::index_html(&html::Index {
            embed: Some(&c.pngs),
            ..index
        });
        write_atomic(&out.path().join("report.html"), single.as_bytes())?;
    }
    write_atomic(
        &out.path().join("results.md"),
        results::results_md(&a, &date).as_bytes(),
    )?;
    let (figures, skipped) = (c.figures, c.skipped);
    out.commit()?;
    Ok(ReportSummary {
        figures,
        skipped,
        index: opts.out.join("index.html"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SOURCE_DATE_EPOCH worked by hand: 0 s is 1970-01-01; 20435 days (55 years with 14 leap days
    /// to 2025-01-01 = 20089 days, plus 346) is 2025-12-13; a non-number is a user error.
    #[test]
    fn report_date_from_source_date_epoch() {
        assert_eq!(report_date(Some("0")).unwrap(), "1970-01-01");
        assert_eq!(
            report_date(Some(&(20435 * 86400 + 3600).to_string())).unwrap(),
            "2025-12-13"
        );
        assert!(report_date(Some("yesterday"))
            .unwrap_err()
            .to_string()
            .contains("SOURCE_DATE_EPOCH"));
        assert_eq!(report_date(None).unwrap().len(), 10);
    }
}
