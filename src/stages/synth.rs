//! `sts-lab synth`: write the digital twin's cohort in the lab's export formats, with the truth.

use super::event_cells;
use super::progress::Progress;
use crate::error::{Error, Result};
use crate::experiment::{self, DefectKind, Loaded};
use crate::io::tables::{num, CsvTable};
use crate::io::{amti, lab::Lab, participants::participants_csv, write_atomic, OutputDir, MISSING_NDI};
use crate::synth::{self, Subject, TrialData, TrialSpec};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `sts-lab synth`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SynthOptions {
    /// Output directory (raw_data/ layout); same as --out.
    #[arg(value_name = "DIR", conflicts_with = "out")]
    pub dir: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Experiment definition (TOML); default: the embedded experiments/default.toml.
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// participants.csv to use instead of the experiment's (Table A.1 columns).
    #[arg(long)]
    pub participants: Option<PathBuf>,
    /// Random seed (default: the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Trials per participant (default: the experiment's 8-10, 147 in all).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Number of defective trials (default: the experiment's proportion, 9 of 147).
    #[arg(long)]
    pub defects: Option<usize>,
    /// Recording length per trial, s (default 10).
    #[arg(long = "duration")]
    pub duration_s: Option<f64>,
    /// Print nothing but errors.
    #[arg(long, global = true)]
    pub quiet: bool,
}

impl SynthOptions {
    /// The output directory: DIR or --out.
    pub fn out_dir(&self) -> Result<&Path> {
        self.out
            .as_deref()
            .or(self.dir.as_deref())
            .ok_or_else(|| Error::Usage("synth: expected an output directory (DIR or --out DIR)".into()))
    }
}

/// What a run wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSummary {
    pub participants: usize,
    pub trials: usize,
    pub defective: usize,
    /// Bytes of export data written (3D + analog CSV).
    pub export_bytes: u64,
}

/// The console summary of a run that wrote into `out`.
pub fn console(s: &SynthSummary, out: &Path) -> String {
    format!(
        "synth: {} participants, {} trials ({} defective), {:.1} MB of exports in {}\n",
        s.participants,
        s.trials,
        s.defective,
        s.export_bytes as f64 / 1e6,
        out.display()
    )
}

/// Run `sts-lab synth`.
pub fn run(opts: &SynthOptions) -> Result<SynthSummary> {
    let mut loaded = experiment::load(opts.experiment.as_deref(), opts.participants.as_deref())?;
    let cfg = &mut loaded.experiment.synth;
    if let Some(s) = opts.seed {
        cfg.seed = s;
    }
    if let Some(d) = opts.duration_s {
        if !(d > 4.0 && d <= 600.0) {
            return Err(Error::Usage(format!(
                "--duration {d}: expected more than 4 s and at most 600 s"
            )));
        }
        cfg.duration_s = d;
    }
    let cfg = &loaded.experiment.synth;
    let lab = synth::synth_lab(
        &loaded.lab,
        loaded.seat_calibration.clone(),
        loaded.feet_calibration.clone(),
        &loaded.lab_path,
    )?;
    let subjects = synth::draw_subjects(&loaded.participants, cfg)?;
    let specs = synth::plan_cohort(subjects.len(), cfg, opts.trials, opts.defects)?;
    let target = opts.out_dir()?;
    let kept = foreign_entries(target, &loaded, &subjects)?;
    let inputs: Vec<&Path> = [opts.experiment.as_deref(), opts.participants.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    // synth carries every entry it did not write into the new folder (`foreign_entries`), so it
    // replaces only what it wrote, marked or not
    let claim = crate::io::Claim {
        inputs: &inputs,
        replace_unmarked: true,
    };
    let staged = OutputDir::begin(target, &claim)?;
    let out = staged.path();
    carry_over(target, out, &kept)?;
    if !kept.is_empty() {
        // the folder holds what synth did not write: no other stage may replace it whole
        let marker = out.join(crate::io::MARKER);
        std::fs::remove_file(&marker).map_err(|e| Error::io(&marker, e))?;
    }
    write_lab(out, &loaded)?;
    let progress = Progress::new(specs.len() as u64, "synth", opts.quiet);
    let results: Vec<Result<(TrialData, u64)>> = specs
        .par_iter()
        .map(|spec| {
            let name = format!("{} {}", subjects[spec.subject].participant.id, spec.trial_id());
            progress.start(&name);
            let data = synth::synth_trial(&subjects, cfg, &lab, spec)?;
            let bytes = write_trial(out, &subjects[spec.subject], spec, &data)?;
            progress.tick(&name);
            Ok((data, bytes))
        })
        .collect();
    progress.finish();
    let mut truths = Vec::with_capacity(results.len());
    let mut export_bytes = 0;
    for r in results {
        let (d, b) = r?;
        export_bytes += b;
        truths.push(d.truth);
    }
    write_truth_tables(out, &loaded, &subjects, &specs, &truths)?;
    staged.commit()?;
    Ok(SynthSummary {
        participants: subjects.len(),
        trials: specs.len(),
        defective: specs.iter().filter(|s| s.defect != DefectKind::None).count(),
        export_bytes,
    })
}

/// The entries of the output folder that synth did not write (a lab's README, the committed
/// sample): they are carried into the new folder. A folder holding a lab's own exports (a
/// `_truth/population.toml`: the planted population buttocks (N, N s/m) and the cohort's size.
#[derive(serde::Serialize)]
struct Population {
    source: &'static str,
    model: crate::contact::fit::Model,
    mu1_n: f64,
    mu2_n: f64,
    c_ns_per_m: f64,
    /// Coefficient of variation of the participants' scatter about the population values.
    scatter_cv: f64,
    seed: u64,
    trials: usize,
    defective: usize,
}

/// lab.toml without `synthetic = true`, or a participant folder synth would write without its
/// truth) is refused before any work, so that synth never replaces a lab's data.
fn foreign_entries(out: &Path, loaded: &Loaded, subjects: &[Subject]) -> Result<Vec<String>> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(Vec::new());
    };
    let lab_toml = out.join("lab.toml");
    if lab_toml.exists() && !Lab::read(&lab_toml).is_ok_and(|l| l.synthetic) {
        return Err(not_synths(&lab_toml, "a lab.toml without `synthetic = true`"));
    }
    let mut owned: std::collections::BTreeSet<String> = ["lab.toml", "participants.csv", "_truth", crate::io::MARKER]
        .map(String::from)
        .into();
    owned.extend(loaded.lab.plates.iter().filter_map(|p| {
        let first = Path::new(&p.calibration).components().next()?;
        Some(first.as_os_str().to_string_lossy().to_string())
    }));
    let mut kept = Vec::new();
    for e in entries.filter_map(|e| e.ok()) {
        let name = e.file_name().to_string_lossy().to_string();
        if owned.contains(&name) || out.join("_truth").join(&name).is_dir() {
            continue;
        }
        if subjects.iter().any(|s| s.participant.id == name) {
            return Err(not_synths(&e.path(), "a participant folder without synth's truth"));
        }
        kept.push(name);
    }
    kept.sort();
    Ok(kept)
}

fn not_synths(path: &Path, what: &str) -> Error {
    Error::input(
        crate::error::Location::file(path),
        format!("{what}: this looks like a lab's own data, which synth never replaces; expected an empty folder or one that synth wrote"),
    )
}

/// Put `names` of folder `from` into `to`, as hard links where the file system allows (copies
/// elsewhere), so that the old folder stays whole until the new one replaces it.
fn carry_over(from: &Path, to: &Path, names: &[String]) -> Result<()> {
    for name in names {
        link_tree(&from.join(name), &to.join(name))?;
    }
    Ok(())
}

fn link_tree(from: &Path, to: &Path) -> Result<()> {
    if from.is_dir() {
        std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
        for e in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
            let e = e.map_err(|e| Error::io(from, e))?;
            link_tree(&e.path(), &to.join(e.file_name()))?;
        }
        return Ok(());
    }
    std::fs::hard_link(from, to)
        .or_else(|_| std::fs::copy(from, to).map(|_| ()))
        .map_err(|e| Error::io(from, e))
}

fn write_lab(out: &Path, loaded: &Loaded) -> Result<()> {
    let mut lab = loaded.lab.clone();
    lab.synthetic = true;
    let header = format!(
        "# Written by sts-lab synth from experiment '{}' (seed {}); a lab's own lab.toml has the same form.\n",
        loaded.experiment.name, loaded.experiment.synth.seed
    );
    write_atomic(&out.join("lab.toml"), (header + &lab.to_toml()?).as_bytes())?;
    write_atomic(
        &out.join("participants.csv"),
        participants_csv(&loaded.participants).as_bytes(),
    )?;
    for (name, cal) in [("seat", &loaded.seat_calibration), ("feet", &loaded.feet_calibration)] {
        let def = lab.plate(name).ok_or_else(|| Error::Bug(format!("no {name} plate")))?;
        write_atomic(&out.join(&def.calibration), amti::calibration_toml(cal)?.as_bytes())?;
    }
    Ok(())
}

/// Decimals of the exports: 0.01 mm for markers, 10 µV for analog channels.
const MARKER_DECIMALS: usize = 2;
const ANALOG_DECIMALS: usize = 5;

fn write_trial(out: &Path, s: &Subject, spec: &TrialSpec, d: &TrialData) -> Result<u64> {
    let id = &s.participant.id;
    let stem = format!("{id}_{}", spec.trial_id());
    let ndi: std::collections::HashSet<(usize, usize)> = d.ndi_missing.iter().copied().collect();
    let m = d
        .markers
        .render(MARKER_DECIMALS, |j, k| ndi.contains(&(j, k)).then_some(MISSING_NDI));
    let a = d.analog.render(ANALOG_DECIMALS, |_, _| None);
    write_atomic(&out.join(id).join(format!("{stem}_3d.csv")), m.as_bytes())?;
    write_atomic(&out.join(id).join(format!("{stem}_analog.csv")), a.as_bytes())?;
    write_atomic(
        &out.join("_truth").join(id).join(format!("{stem}_truth.csv")),
        series_csv(&d.truth)?.as_bytes(),
    )?;
    Ok((m.len() + a.len()) as u64)
}

fn series_csv(t: &synth::TrialTruth) -> Result<String> {
    let s = &t.series;
    let mut tab = CsvTable::new(&[
        "t_s",
        "r_it_x_m",
        "r_it_y_m",
        "r_it_z_m",
        "l_it_x_m",
        "l_it_y_m",
        "l_it_z_m",
        "it_height_m",
        "deformation_m",
        "deformation_rate_m_per_s",
        "stretch",
        "seat_force_n",
        "seat_shear_n",
        "feet_fx_n",
        "feet_fy_n",
        "feet_mz_nm",
        "cop_x_from_ankle_m",
        "ankle_deg",
        "knee_deg",
        "hip_deg",
    ]);
    for k in 0..s.t_s.len() {
        let (r, l) = (s.r_it_lab_m[k], s.l_it_lab_m[k]);
        tab.push(vec![
            num(s.t_s[k], 2),
            num(r[0], 6),
            num(r[1], 6),
            num(r[2], 6),
            num(l[0], 6),
            num(l[1], 6),
            num(l[2], 6),
            num(s.it_height_m[k], 6),
            num(s.deformation_m[k], 6),
            num(s.deformation_rate_m_s[k], 6),
            num(s.stretch[k], 6),
            num(s.seat_force_n[k], 4),
            num(s.seat_shear_n[k], 4),
            num(s.feet_fx_n[k], 4),
            num(s.feet_fy_n[k], 4),
            num(s.feet_mz_nm[k], 4),
            num(s.cop_x_from_ankle_m[k], 6),
            num(s.ankle_deg[k], 4),
            num(s.knee_deg[k], 4),
            num(s.hip_deg[k], 4),
        ]);
    }
    tab.to_csv()
}

fn write_truth_tables(
    out: &Path,
    loaded: &Loaded,
    subjects: &[Subject],
    specs: &[TrialSpec],
    truths: &[synth::TrialTruth],
) -> Result<()> {
    let dir = out.join("_truth");
    let mut header: Vec<String> = [
        "participant",
        "trial",
        "defect",
        "expect_accepted",
        "expect_reason",
        "bodyweight_n",
    ]
    .map(String::from)
    .to_vec();
    for set in ["", "orig_", "planned_"] {
        header.extend((0..6).map(|k| format!("e{k}_{set}s")));
    }
    header.extend(
        [
            "contact_loss_s",
            "undeformed_thickness_m",
            "thickness_at_contact_loss_m",
            "max_deformation_m",
            "max_deformation_rate_m_per_s",
        ]
        .map(String::from),
    );
    let mut tab = CsvTable::new(&header);
    for (spec, t) in specs.iter().zip(truths) {
        let s = &subjects[spec.subject];
        let mut row = vec![
            s.participant.id.clone(),
            spec.trial_id(),
            t.defect.label().to_string(),
            t.expect_accepted.to_string(),
            t.expect_reason.clone(),
            num(t.bodyweight_n, 3),
        ];
        row.extend(event_cells(t.events.as_ref().ok()));
        row.extend(event_cells(t.events_original.as_ref().ok()));
        row.extend(t.planned_s.iter().map(|v| num(*v, 5)));
        row.extend([
            num(t.contact_loss_s, 5),
            num(s.buttocks.undeformed_thickness_m, 6),
            num(t.thickness_at_contact_loss_m, 6),
            num(t.max_deformation_m, 6),
            num(t.max_deformation_rate_m_s, 5),
        ]);
        tab.push(row);
    }
    write_atomic(&dir.join("trials.csv"), tab.to_csv()?.as_bytes())?;
    write_atomic(&dir.join("participants.csv"), subjects_csv(subjects)?.as_bytes())?;
    let b = &loaded.experiment.synth.buttocks;
    let population = Population {
        source: "thesis Table 4.1",
        model: crate::contact::fit::Model::MooneyRivlin,
        mu1_n: b.mu1_n,
        mu2_n: b.mu2_n,
        c_ns_per_m: b.c_ns_per_m,
        scatter_cv: b.scatter_cv,
        seed: loaded.experiment.synth.seed,
        trials: specs.len(),
        defective: specs.iter().filter(|s| s.defect != DefectKind::None).count(),
    };
    let header = format!(
        "# Population truth planted by sts-lab synth (experiment '{}').\n# Kelvin-Voigt with a Mooney-Rivlin spring and elastogap, total seat force of both buttocks.\n",
        loaded.experiment.name
    );
    write_atomic(
        &dir.join("population.toml"),
        crate::io::toml_with_header(&header, &population)?.as_bytes(),
    )?;
    write_atomic(&dir.join("README.md"), TRUTH_README.as_bytes())
}

fn subjects_csv(subjects: &[Subject]) -> Result<String> {
    let mut tab = CsvTable::new(&[
        "participant",
        "pelvis_type",
        "pelvis_scale_ap",
        "pelvis_scale_ml",
        "r_it_pelvis_x_m",
        "r_it_pelvis_y_m",
        "r_it_pelvis_z_m",
        "mu1_n",
        "mu2_n",
        "c_ns_per_m",
        "undeformed_thickness_m",
        "seated_load_fraction",
        "sitting_stretch",
        "leg_length_m",
        "thigh_length_m",
        "hat_length_m",
        "leg_mass_kg",
        "thigh_mass_kg",
        "hat_mass_kg",
        "foot_mass_kg",
        "ankle_height_m",
    ]);
    for s in subjects {
        let (mu1, mu2) = match s.buttocks.spring {
            crate::contact::Spring::MooneyRivlin { mu1_n, mu2_n } => (mu1_n, mu2_n),
            _ => (f64::NAN, f64::NAN),
        };
        let b = &s.body;
        tab.push(vec![
            s.participant.id.clone(),
            s.pelvis_type.key().to_string(),
            num(s.pelvis_scale[0], 6),
            num(s.pelvis_scale[1], 6),
            num(s.pelvis.r_it[0], 6),
            num(s.pelvis.r_it[1], 6),
            num(s.pelvis.r_it[2], 6),
            num(mu1, 4),
            num(mu2, 4),
            num(s.buttocks.c_ns_per_m, 4),
            num(s.buttocks.undeformed_thickness_m, 6),
            num(s.seated_load_fraction, 5),
            num(s.sitting_stretch, 6),
            num(b.leg.length_m, 5),
            num(b.thigh.length_m, 5),
            num(b.hat.length_m, 5),
            num(b.leg.mass_kg, 4),
            num(b.thigh.mass_kg, 4),
            num(b.hat.mass_kg, 4),
            num(b.foot.mass_kg, 4),
            num(b.foot.ankle_height_m, 5),
        ]);
    }
    tab.to_csv()
}

const TRUTH_README: &str = include_str!("truth_readme.md");
