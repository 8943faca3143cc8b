//! `sts-lab predict`: the torque-driven STS prediction (Chapters 3-4) for every case of the studies
//! in `experiments/studies/`, written to `analysis/predict/<study>/<case>/` (docs/data-contract.md) with the
//! plausibility checks of the thesis printed beside its numbers.

use super::progress::Progress;
use super::provenance::{config, provenance, write_with_provenance};
use crate::error::{Error, Location, Result};
use crate::io::tables::{num, CsvTable};
use crate::predict::case::{cross_checks, feet_reaction, run_case, CaseResult};
use crate::predict::controls::Controls;
use crate::predict::record::{CaseRecord, CASE_RECORD};
use crate::predict::routine::RoutineSettings;
use crate::predict::study::{buttocks, Buttocks, Case, Study};
use crate::predict::summary::Summary;
use crate::predict::{Evaluation, PredictModel};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `sts-lab predict`.
#[derive(Debug, Clone, clap::Args)]
pub struct PredictOptions {
    /// Study files (default: the embedded experiments/studies/chapter3.toml, chapter4.toml and chapter5.toml).
    #[arg(long = "study")]
    pub studies: Vec<PathBuf>,
    /// The fit-buttocks outputs to read (chosen.toml).
    #[arg(long, default_value = "analysis/buttocks")]
    pub buttocks: PathBuf,
    /// Output folder (one folder per study and case).
    #[arg(long, default_value = "analysis/predict")]
    pub out: PathBuf,
    /// Experiment whose [predict] settings to use; default: the embedded experiments/default.toml.
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Use the thesis' Table 4.1 buttocks when analysis/buttocks/chosen.toml is missing.
    #[arg(long)]
    pub table_4_1: bool,
    /// Also validate every case against normative STS (Table 4.2 and the ingested cohort) and
    /// write validation.toml per study.
    #[arg(long)]
    pub validate: bool,
    /// The ingest outputs the validation compares with (normative.toml, kinematics.parquet): with
    /// --validate, an input the output folder must stay clear of too.
    #[arg(long, default_value = "analysis/ingest")]
    pub ingest: PathBuf,
    /// Replace an output folder that sts-lab did not write.
    #[arg(long, global = true)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

/// Run `sts-lab predict` and, with `validate`, the validation of its cases; returns the console
/// text (the cases, then the validation table and count).
pub fn command(opts: &PredictOptions) -> Result<String> {
    let r = run(opts)?;
    let mut said = report(&r);
    if opts.validate {
        let table = super::validate::run(&r, &opts.ingest, &opts.out)?;
        said += &table.text;
        said += &format!("predict: {}\n", super::validate::count_all(&r, &table));
    }
    Ok(said)
}

/// Run `sts-lab predict`: every case of every study, in parallel, outputs per case.
pub fn run(opts: &PredictOptions) -> Result<Vec<CaseResult>> {
    let loaded = crate::experiment::load(opts.experiment.as_deref(), None)?;
    let settings = loaded.experiment.predict.routine.clone();
    let mut studies = if opts.studies.is_empty() {
        Study::embedded()?
    } else {
        opts.studies
            .iter()
            .map(|p| Study::load(p))
            .collect::<Result<Vec<_>>>()?
    };
    for s in &mut studies {
        s.departures = loaded.experiment.departures.overlaid(&s.departures);
    }
    for (k, s) in studies.iter().enumerate() {
        if studies[..k].iter().any(|t| t.name == s.name) {
            return Err(Error::input(
                Location::file(
                    opts.studies
                        .get(k)
                        .map_or(Path::new("embedded studies"), PathBuf::as_path),
                ),
                format!(
                    "study name '{}' given twice (study names name the output folders)",
                    s.name
                ),
            ));
        }
    }
    let jobs: Vec<(&Study, &Case, Buttocks)> = studies
        .iter()
        .flat_map(|s| s.cases.iter().map(move |c| (s, c)))
        .map(|(s, c)| buttocks(&c.buttocks, &opts.buttocks, opts.table_4_1).map(|b| (s, c, b)))
        .collect::<Result<Vec<_>>>()?;
    // each study's folder is replaced whole when all its cases are written
    let mut inputs: Vec<Option<&Path>> = opts.studies.iter().map(|p| Some(p.as_path())).collect();
    inputs.extend([
        Some(opts.buttocks.as_path()),
        opts.experiment.as_deref(),
        opts.validate.then_some(opts.ingest.as_path()),
    ]);
    // the study folders go into `out`, which is not replaced but must not be an input, the
    // current folder or home either
    let clear: Vec<&Path> = inputs.iter().flatten().copied().collect();
    crate::io::Claim {
        inputs: &clear,
        replace_unmarked: true,
    }
    .check(&opts.out)?;
    let dirs = studies
        .iter()
        .map(|s| super::output_dir(&opts.out.join(&s.name), &inputs, opts.force))
        .collect::<Result<Vec<_>>>()?;
    let staging = |s: &Study| {
        let k = studies.iter().position(|t| t.name == s.name).unwrap_or(0);
        dirs[k].path().to_path_buf()
    };
    let progress = Progress::new(jobs.len() as u64, "predict", opts.quiet);
    let results: Vec<CaseResult> = jobs
        .par_iter()
        .map(|(s, c, b)| {
            let name = format!("{}/{}", s.name, c.name);
            progress.start(&name);
            let r = run_case(s, c, b, &settings)?;
            write_case(&staging(s).join(&r.case), s, b, &r, &settings, &loaded.source)?;
            progress.tick(&name);
            Ok(r)
        })
        .collect::<Result<Vec<_>>>()?;
    progress.finish();
    for d in dirs {
        d.commit()?;
    }
    Ok(results)
}

/// paths.csv, torques.csv, reactions.csv, summary.toml and case.toml of one case into the folder `dir`, each
/// with provenance.
pub(crate) fn write_case(
    dir: &Path,
    study: &Study,
    b: &Buttocks,
    r: &CaseResult,
    settings: &RoutineSettings,
    experiment: &Path,
) -> Result<()> {
    let model = &r.model;
    let config = config([
        ("study", study.name.clone().into()),
        ("case", r.case.clone().into()),
        ("buttocks", b.source.clone().into()),
        ("experiment", experiment.display().to_string().into()),
    ]);
    let mut sources = vec![experiment.to_path_buf()];
    if Path::new(&b.source).exists() {
        sources.push(PathBuf::from(&b.source));
    }
    let prov = provenance("predict", &config, &sources)?;
    let e = &r.prediction.evaluation;
    write_with_provenance(
        &dir.join("paths.csv"),
        paths_table(model, e).to_csv()?.as_bytes(),
        &prov,
    )?;
    write_with_provenance(&dir.join("torques.csv"), torques_table(e).to_csv()?.as_bytes(), &prov)?;
    let times: Vec<f64> = e.samples.iter().map(|s| s.t_s).collect();
    let (samples, controls) = initial_tables(&r.initial, &times);
    write_with_provenance(&dir.join("initial_paths.csv"), samples.to_csv()?.as_bytes(), &prov)?;
    write_with_provenance(&dir.join("initial_controls.csv"), controls.to_csv()?.as_bytes(), &prov)?;
    write_with_provenance(
        &dir.join("reactions.csv"),
        reactions_table(model, e).to_csv()?.as_bytes(),
        &prov,
    )?;
    if let (Some(m), Some((forces, geometry))) = (&model.muscles, &r.muscles) {
        let table = super::predict_muscles::muscle_table(m, e, forces);
        write_with_provenance(&dir.join("muscles.csv"), table.to_csv()?.as_bytes(), &prov)?;
        super::predict_muscles::write_geometry(&dir.join("geometry"), geometry, &prov)?;
    }
    write_with_provenance(
        &dir.join("summary.toml"),
        Summary::new(model, b, r, settings, &study.departures)
            .to_toml(&r.study, &r.case)?
            .as_bytes(),
        &prov,
    )?;
    let case = study
        .cases
        .iter()
        .find(|c| c.name == r.case)
        .ok_or_else(|| Error::Bug(format!("write_case: {} is not a case of {}", r.case, study.name)))?;
    let record = CaseRecord::new(study, case, b, r).to_toml()?;
    write_with_provenance(&dir.join(CASE_RECORD), record.as_bytes(), &prov)
}

/// The names of the three paths, in [`Controls::paths`] order, with their units.
const PATH_NAMES: [&str; 3] = ["hip_x_m", "hip_y_m", "hat_rad"];

/// The initial paths of Figure 3.3: sampled at `times` (s), and their control points per component
/// (sitting: 2, motion: the cubic's 4, standing: 2; time s, value m or rad).
fn initial_tables(c: &Controls, times: &[f64]) -> (CsvTable, CsvTable) {
    let mut header = vec!["t_s"];
    header.extend(PATH_NAMES);
    let mut samples = CsvTable::new(&header);
    let values: Vec<Vec<(f64, f64, f64)>> = c.paths.iter().map(|p| p.values_at(times)).collect();
    for (k, t) in times.iter().enumerate() {
        let mut row = vec![num(*t, 3)];
        row.extend(values.iter().map(|v| num(v[k].0, 6)));
        samples.push(row);
    }
    let mut controls = CsvTable::new(&["path", "component", "t_s", "value"]);
    for (name, p) in PATH_NAMES.iter().zip(&c.paths) {
        let (a, b) = p.window.motion_span();
        let mut push = |component: &str, t: f64, v: f64| {
            controls.push(vec![name.to_string(), component.into(), num(t, 6), num(v, 6)]);
        };
        push("sitting", 0.0, p.sit);
        push("sitting", a, p.sit);
        for [t, v] in p.motion().points {
            push("motion", t, v);
        }
        push("standing", b, p.stand);
        push("standing", p.window.window_s, p.stand);
    }
    (samples, controls)
}

fn paths_table(m: &PredictModel, e: &Evaluation) -> CsvTable {
    let mut t = CsvTable::new(&[
        "t_s",
        "hip_x_m",
        "hip_y_m",
        "hip_cmd_x_m",
        "hip_cmd_y_m",
        "hat_cmd_rad",
        "phi_leg_rad",
        "phi_thigh_rad",
        "phi_hat_rad",
        "dphi_leg_rad_s",
        "dphi_thigh_rad_s",
        "dphi_hat_rad_s",
        "ddphi_leg_rad_s2",
        "ddphi_thigh_rad_s2",
        "ddphi_hat_rad_s2",
        "ankle_deg",
        "knee_deg",
        "hip_deg",
        "com_x_m",
        "com_y_m",
    ]);
    for s in &e.samples {
        let st = &s.state;
        let j = st.joints();
        let joints = [j.ankle, j.knee, j.hip];
        let mut row = vec![num(s.t_s, 3)];
        row.extend([s.hip_m[0], s.hip_m[1], s.hip_cmd_m[0], s.hip_cmd_m[1], s.hat_cmd_rad].map(|v| num(v, 6)));
        row.extend(st.phi.iter().chain(&st.dphi).chain(&st.ddphi).map(|v| num(*v, 6)));
        row.extend(joints.map(|v| num(v.to_degrees(), 4)));
        row.extend(m.centre_of_mass_m(st).map(|v| num(v, 6)));
        t.push(row);
    }
    t
}

fn torques_table(e: &Evaluation) -> CsvTable {
    let mut header = vec!["t_s".to_string()];
    for j in ["ankle", "knee", "hip"] {
        for k in ["net", "passive", "active"] {
            header.push(format!("{j}_{k}_nm"));
        }
    }
    let mut t = CsvTable::new(&header);
    for s in &e.samples {
        let mut row = vec![num(s.t_s, 3)];
        for j in 0..3 {
            row.extend([s.net_nm[j], s.passive_nm[j], s.active_nm[j]].map(|v| num(v, 4)));
        }
        t.push(row);
    }
    t
}

fn reactions_table(m: &PredictModel, e: &Evaluation) -> CsvTable {
    let mut t = CsvTable::new(&[
        "t_s",
        "seat_fx_n",
        "seat_fy_n",
        "it_x_m",
        "it_y_m",
        "feet_fx_n",
        "feet_fy_n",
        "feet_mz_nm",
        "cop_x_m",
    ]);
    for s in &e.samples {
        let feet = feet_reaction(m, s);
        let mut row = vec![num(s.t_s, 3)];
        row.extend([s.seat_force_n[0], s.seat_force_n[1], s.it_m[0], s.it_m[1]].map(|v| num(v, 5)));
        row.extend(feet[..3].iter().map(|v| num(*v, 4)));
        row.push(if feet[3].is_finite() {
            num(feet[3], 5)
        } else {
            String::new()
        });
        t.push(row);
    }
    t
}

/// The terminal summary: per case the cost terms, duration beside the thesis, peak active moments
/// per leg, solve time, and every check.
pub fn report(results: &[CaseResult]) -> String {
    let mut out = String::from(
        "predict: study/case            cost_torque  cost_error  degree  duration (thesis)  peak |active| ankle/knee/hip N m per leg  solve\n",
    );
    for r in results {
        let e = &r.prediction.evaluation;
        let peak = r.peak_active_nm();
        let duration = r.duration_s().map_or("-".into(), |d| format!("{d:.2} s"));
        out += &format!(
            "  {:<28} {:>11.1} {:>11.2e} {:>7} {:>9} ({:.2} s) {:>12.0} {:>5.0} {:>5.0} {:>16.1} s\n",
            r.key(),
            e.cost_torque,
            e.cost_error,
            r.prediction.controls.paths[0].degree(),
            duration,
            r.thesis_duration_s,
            peak[0],
            peak[1],
            peak[2],
            r.solve_time_s
        );
        out += &search_line(r);
        r.checks.iter().for_each(|c| out += &c.line());
        if let Some((_, g)) = &r.muscles {
            out += &format!("      {}\n", g.lengths_line);
        }
    }
    let cross = cross_checks(results);
    if !cross.is_empty() {
        out += "  across cases:\n";
        cross.iter().for_each(|c| out += &c.line());
    }
    out
}

/// The case's search in one line: its starts, its distinct optima and where the reported one
/// came from, with the next cheapest beside it.
fn search_line(r: &CaseResult) -> String {
    if r.starts.is_empty() {
        return String::new(); // rebuilt from its record
    }
    let feasible = r.starts.iter().filter(|s| s.feasible).count();
    let optima = match r.optima.len() {
        1 => "1 distinct optimum".to_string(),
        n => format!("{n} distinct optima"),
    };
    let mut line = format!(
        "      search: {} starts ({feasible} feasible), {optima}",
        r.starts.len()
    );
    if let Some(best) = r.optima.first() {
        line += &format!("; best from {}", best.start);
    }
    if let Some(next) = r.optima.get(1) {
        let d = next.duration_s.map_or("no duration".into(), |d| format!("{d:.2} s"));
        line += &format!("; next {:.1} ({d}, from {})", next.cost, next.start);
    }
    line + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Figure 3.3's tables of Path::initial paths worked by hand: the sampled values hold the
    /// sitting and standing values outside the motion span, and the control points are 2 sitting,
    /// the cubic's 4 (times 0.5, t1, t2, 4.5 s) and 2 standing per path.
    #[test]
    fn initial_tables_hold_the_components_control_points() {
        use crate::motion::{Path, Window};
        let w = Window {
            window_s: 5.0,
            rest_s: 0.5,
        };
        let path = |sit, stand| Path::initial(w, sit, stand, 1.5, 2.5);
        let c = Controls {
            paths: [path(-0.3, 0.0), path(0.5, 0.8), path(0.1, 0.03)],
        };
        let (samples, controls) = initial_tables(&c, &[0.0, 0.25, 4.75, 5.0]);
        assert_eq!(samples.header, ["t_s", "hip_x_m", "hip_y_m", "hat_rad"]);
        assert_eq!(samples.rows[1][1..], ["-0.300000", "0.500000", "0.100000"]);
        assert_eq!(samples.rows[3][1..], ["0.000000", "0.800000", "0.030000"]);
        assert_eq!(controls.rows.len(), 3 * 8);
        let hat: Vec<(&str, &str, &str)> = controls
            .rows
            .iter()
            .filter(|r| r[0] == "hat_rad")
            .map(|r| (r[1].as_str(), r[2].as_str(), r[3].as_str()))
            .collect();
        assert_eq!(hat[0], ("sitting", "0.000000", "0.100000"));
        assert_eq!(hat[1], ("sitting", "0.500000", "0.100000"));
        let motion: Vec<f64> = hat[2..6].iter().map(|r| r.1.parse().unwrap()).collect();
        assert!(
            motion
                .iter()
                .zip([0.5, 1.5, 2.5, 4.5])
                .all(|(a, b)| (a - b).abs() < 1e-6),
            "{motion:?}"
        );
        assert_eq!((hat[3].2, hat[4].2), ("0.100000", "0.030000"));
        assert_eq!(hat[7], ("standing", "5.000000", "0.030000"));
    }
}
