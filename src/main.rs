//! The `sts-lab` command line: parse arguments, run one stage, map errors to exit codes
//! (0 success, 1 user error, 2 bug).

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use sts_lab::stages::progress::note;
use sts_lab::stages::{all, bench, departures, export, fit_buttocks, ingest, predict, report, synth, validate};

#[derive(Parser)]
#[command(
    name = "sts-lab",
    version,
    about = "Predictive simulation of healthy sit-to-stand: lab twin, ingest, buttocks fits, prediction"
)]
struct Cli {
    /// Print nothing but errors (no progress bars, no summaries).
    #[arg(long, global = true)]
    quiet: bool,
    /// Replace an output folder that sts-lab did not write (one without its .sts-lab-output
    /// file); for `sweep`, also redo every case, even those finished with the same inputs.
    #[arg(long, global = true)]
    force: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write a synthetic cohort (the lab's digital twin) in the lab's export formats, with ground truth.
    Synth {
        /// Output directory (raw_data/ layout); same as --out.
        dir: Option<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Experiment definition (TOML); default: the embedded experiments/default.toml.
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// Random seed (default: the experiment's).
        #[arg(long)]
        seed: Option<u64>,
        /// participants.csv to use instead of the experiment's (Table A.1 columns).
        #[arg(long)]
        participants: Option<PathBuf>,
        /// Trials per participant (default: the experiment's 8-10, 147 in all).
        #[arg(long)]
        trials: Option<usize>,
        /// Number of defective trials (default: the experiment's proportion, 9 of 147).
        #[arg(long)]
        defects: Option<usize>,
        /// Recording length per trial, s (default 10).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Lab exports to Kralj events, ischial tuberosities and buttocks deformation (analysis/ingest/).
    Ingest {
        /// The lab's export folder (lab.toml, participants.csv, calibration/, <P>/<P>_<T>_*.csv).
        raw: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "analysis/ingest")]
        out: PathBuf,
        /// Butterworth cutoff, Hz.
        #[arg(long, default_value_t = 6.0)]
        cutoff_hz: f64,
        /// Apply Winter's correction of the cutoff for the dual pass.
        #[arg(long)]
        winter: bool,
        /// Longest marker gap that is filled, s.
        #[arg(long, default_value_t = 0.5)]
        max_gap_s: f64,
    },
    /// Fit the four buttocks models across the population, compare their errors, choose one
    /// (analysis/buttocks/).
    FitButtocks {
        /// The ingest outputs to read (seat_contact.csv).
        #[arg(long, default_value = "analysis/ingest")]
        ingest: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "analysis/buttocks")]
        out: PathBuf,
        /// Experiment whose [fit_buttocks] settings to use; default: the embedded experiments/default.toml.
        #[arg(long)]
        experiment: Option<PathBuf>,
    },
    /// Predict sit-to-stand for every case of the studies (analysis/predict/<study>/<case>/).
    Predict {
        /// Study files (default: the embedded experiments/studies/chapter3.toml, chapter4.toml and chapter5.toml).
        #[arg(long = "study")]
        studies: Vec<PathBuf>,
        /// The fit-buttocks outputs to read (chosen.toml).
        #[arg(long, default_value = "analysis/buttocks")]
        buttocks: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "analysis/predict")]
        out: PathBuf,
        /// Experiment whose [predict] settings to use; default: the embedded experiments/default.toml.
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// Use the thesis' Table 4.1 buttocks when analysis/buttocks/chosen.toml is missing.
        #[arg(long)]
        table_4_1: bool,
        /// Also validate every case against normative STS (Table 4.2 and the ingested cohort) and
        /// write validation.toml per study.
        #[arg(long)]
        validate: bool,
        /// The ingest outputs the validation compares with (normative.toml, kinematics.parquet).
        #[arg(long, default_value = "analysis/ingest")]
        ingest: PathBuf,
    },
    /// Validate the predictions in analysis/predict/ against normative STS from files alone (each
    /// case rebuilt from its case.toml); writes the same validation.toml as `predict --validate`.
    Validate {
        /// The predict outputs (<study>/<case>/case.toml).
        #[arg(long, default_value = "analysis/predict")]
        predict: PathBuf,
        /// The ingest outputs the validation compares with (normative.toml, kinematics.parquet).
        #[arg(long, default_value = "analysis/ingest")]
        ingest: PathBuf,
    },
    /// Write results in other tools' formats.
    Export {
        #[command(subcommand)]
        target: ExportTarget,
    },
    /// Regenerate the figures (SVG and PNG) and reports/index.html from analysis/ only.
    Report {
        /// The analysis folder (ingest/, buttocks/, predict/).
        #[arg(long, default_value = "analysis")]
        analysis: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Also write report.html: the index with every figure embedded, one file to mail.
        #[arg(long)]
        single_file: bool,
    },
    /// The departures from the thesis: run the sensitivity study (the default pipeline, then once
    /// per departure at each other alternative; analysis/departures/), or print the registry.
    Departures {
        /// The lab's export folder the pipeline starts from.
        #[arg(long, default_value = "raw_data")]
        raw: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "analysis/departures")]
        out: PathBuf,
        /// Experiment whose settings and [departures] the default run uses; default: the embedded experiments/default.toml.
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// Flip only this departure (repeatable; default: every one).
        #[arg(long)]
        only: Vec<String>,
        /// Only print the registry: key, default, the thesis' alternative, whether the default departs.
        #[arg(long, conflicts_with = "markdown")]
        list: bool,
        /// Only print the registry as Markdown (docs/departures.md is this text).
        #[arg(long)]
        markdown: bool,
    },
    /// Run a campaign: every case of a sweep file (axes over a base study case), resumable, with one results table (analysis/sweeps/<name>/)
    Sweep {
        /// The sweep file (see experiments/sweeps/).
        file: PathBuf,
        /// Output folder; default: analysis/sweeps/<name>/.
        #[arg(long)]
        out: Option<PathBuf>,
        /// fit-buttocks outputs (the base study's chosen buttocks).
        #[arg(long, default_value = "analysis/buttocks")]
        buttocks: PathBuf,
        /// Use Table 4.1's buttocks when the buttocks folder holds no chosen.toml.
        #[arg(long)]
        table_4_1: bool,
        /// ingest outputs (the joint-angle RMSE against the cohort, when present).
        #[arg(long, default_value = "analysis/ingest")]
        ingest: PathBuf,
        /// Experiment whose [predict] settings and [departures] are used; default: the embedded experiments/default.toml.
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// List the cases (identity and name); run nothing.
        #[arg(long)]
        dry_run: bool,
        /// Run only the K-th of N slices (cases K, K+N, ...), e.g. 2/4; `--merge` then writes the table.
        #[arg(long, value_parser = sts_lab::sweep::plan::shard)]
        shard: Option<(usize, usize)>,
        /// Only combine the finished cases into results.csv and results.parquet.
        #[arg(long, conflicts_with = "shard")]
        merge: bool,
        /// Run a sweep of more than 10 000 cases whole (without it such a sweep asks for this or a --shard).
        #[arg(long)]
        yes: bool,
        /// Submit the sweep as a Slurm job array (one task per shard) and a merge job that waits for it.
        #[arg(long, conflicts_with_all = ["shard", "merge", "dry_run"])]
        slurm: bool,
        /// With --slurm: write the sbatch scripts into <out>/slurm/ without submitting them.
        #[arg(long, requires = "slurm")]
        slurm_script_only: bool,
        /// With --slurm: the number of array tasks (default: one per case).
        #[arg(long, requires = "slurm")]
        shards: Option<usize>,
        /// With --slurm: the partition.
        #[arg(long, requires = "slurm")]
        partition: Option<String>,
        /// With --slurm: each task's time limit (Slurm's format, e.g. 01:00:00).
        #[arg(long, requires = "slurm")]
        time: Option<String>,
        /// With --slurm: CPUs per task.
        #[arg(long, requires = "slurm", default_value_t = 1)]
        cpus: usize,
    },
    /// Run the whole chain on the embedded default experiment: synth, ingest, fit-buttocks, predict --validate, report.
    All {
        /// Project root holding raw_data/, analysis/, reports/.
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// Print the wall time of each stage.
        #[arg(long)]
        timings: bool,
    },
    /// Measure the stages on the full default cohort (figures, not pass/fail).
    Bench {
        /// Scratch directory (removed afterwards).
        #[arg(long, default_value = "target/sts-lab-bench")]
        dir: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Print docs/performance.md (the table with the date, commit and cores).
        #[arg(long, conflicts_with = "json")]
        markdown: bool,
        /// Only how the Chapter 4 case's time grows with the samples (251 / 501 / 1001) and the
        /// highest degree (6 / 8 / 10).
        #[arg(long, conflicts_with = "predict_only")]
        scaling: bool,
        /// Only the prediction figures (no cohort needed: seconds instead of minutes).
        #[arg(long)]
        predict_only: bool,
        /// Only the prediction cases on buttocks fitted to small synthetic cohorts of these seeds
        /// (comma-separated; synth --trials 3, ingest, fit-buttocks each): per seed the median of
        /// 3 runs per case, then min/median/max per case
        #[arg(long, value_delimiter = ',', num_args = 0.., conflicts_with_all = ["predict_only", "scaling"])]
        fitted: Option<Vec<u64>>,
    },
}

#[derive(Subcommand)]
enum ExportTarget {
    /// A predicted case for OpenSim: model.osim, coordinates.mot, the external loads and an
    /// InverseDynamicsTool setup (muscle_forces.sto with muscles).
    /// With --ingest: every trial of the lab's export folder as markers (.trc) and external loads.
    Opensim {
        /// The case folder (analysis/predict/<study>/<case>/, holding case.toml).
        #[arg(required_unless_present = "ingest")]
        case: Option<PathBuf>,
        /// Export the lab's trials instead of a case: the landmarks as markers, the plates'
        /// reactions as external loads (default folder analysis/opensim/trials/).
        #[arg(long, conflicts_with = "case")]
        ingest: bool,
        /// With --ingest: the lab's export folder.
        #[arg(long, default_value = "raw_data", requires = "ingest")]
        raw: PathBuf,
        /// Output folder; default: analysis/opensim/<study>/<case>/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Run the command; what it says on the console is returned, to be written once it is done.
fn run(cli: Cli) -> sts_lab::Result<String> {
    let mut said = String::new();
    let (quiet, force) = (cli.quiet, cli.force);
    match cli.command {
        Command::Synth {
            dir,
            out,
            experiment,
            seed,
            participants,
            trials,
            defects,
            duration,
        } => {
            let out = out.or(dir).ok_or_else(|| {
                sts_lab::Error::Usage("synth: expected an output directory (DIR or --out DIR)".into())
            })?;
            let opts = synth::SynthOptions {
                out: out.clone(),
                experiment,
                participants,
                seed,
                trials,
                defects,
                duration_s: duration,
                quiet,
            };
            let s = synth::run(&opts)?;
            if !quiet {
                said += &format!(
                    "synth: {} participants, {} trials ({} defective), {:.1} MB of exports in {}\n",
                    s.participants,
                    s.trials,
                    s.defective,
                    s.export_bytes as f64 / 1e6,
                    out.display()
                );
            }
        }
        Command::Ingest {
            raw,
            out,
            cutoff_hz,
            winter,
            max_gap_s,
        } => {
            let config = ingest::IngestConfig {
                cutoff_hz,
                winter_correction: winter,
                max_gap_s,
                ..Default::default()
            };
            let s = ingest::run(&ingest::IngestOptions {
                raw,
                out,
                config,
                force,
                quiet,
            })?;
            if !quiet {
                said += &ingest::report(&s)?;
            }
        }
        Command::FitButtocks {
            ingest,
            out,
            experiment,
        } => {
            let s = fit_buttocks::run(&fit_buttocks::FitOptions {
                ingest,
                out,
                experiment,
                force,
                quiet,
            })?;
            if !quiet {
                said += &fit_buttocks::report(&s)?;
            }
        }
        Command::Predict {
            studies,
            buttocks,
            out,
            experiment,
            table_4_1,
            validate,
            ingest: ingest_dir,
        } => {
            let r = predict::run(&predict::PredictOptions {
                studies,
                buttocks,
                out: out.clone(),
                experiment,
                table_4_1,
                force,
                validate_ingest: validate.then(|| ingest_dir.clone()),
                quiet,
            })?;
            let table = if validate {
                Some(validate::run(&r, &ingest_dir, &out)?)
            } else {
                None
            };
            if !quiet {
                said += &predict::report(&r);
                if let Some(t) = &table {
                    said += &t.text;
                    said += &format!("predict: {}\n", validate::count_all(&r, t));
                }
            }
        }
        Command::Validate { predict, ingest } => {
            let results = validate::replayed(&predict)?;
            let table = validate::run(&results, &ingest, &predict)?;
            if !quiet {
                said += &table.text;
                said += &format!("validate: {}\n", validate::count_all(&results, &table));
            }
        }
        Command::Export {
            target: ExportTarget::Opensim { case, ingest, raw, out },
        } => match case {
            Some(case) if !ingest => {
                let (dir, e) = export::opensim(&case, out.as_deref(), force)?;
                if !quiet {
                    said += &export::report(&dir, &e);
                }
            }
            _ => {
                let (dir, e) = export::opensim_trials(&raw, out.as_deref(), force, quiet)?;
                if !quiet {
                    said += &export::trials_report(&dir, &e);
                }
            }
        },
        Command::Report {
            analysis,
            out,
            single_file,
        } => {
            let r = report::run(&report::ReportOptions {
                analysis,
                out,
                single_file,
                force,
            })?;
            if !quiet {
                for s in &r.skipped {
                    said += &format!("report: skipped {s}\n");
                }
                said += &format!("report: {} figures, {}\n", r.figures.len(), r.index.display());
            }
        }
        Command::Departures {
            raw,
            out,
            experiment,
            only,
            list,
            markdown,
        } => {
            if markdown {
                said += &sts_lab::departures::markdown()?;
            } else if list {
                said += &sts_lab::departures::summary()?;
            } else {
                let s = departures::run(&departures::DeparturesOptions {
                    raw,
                    out,
                    experiment,
                    only,
                    force,
                    quiet,
                })?;
                if !quiet {
                    said += &departures::report(&s);
                }
            }
        }
        Command::Sweep {
            file,
            out,
            buttocks,
            table_4_1,
            ingest,
            experiment,
            dry_run,
            shard,
            merge,
            yes,
            slurm,
            slurm_script_only,
            shards,
            partition,
            time,
            cpus,
        } => {
            use sts_lab::stages::sweep;
            let opts = sweep::SweepOptions {
                file,
                out,
                buttocks,
                table_4_1,
                ingest,
                experiment,
                force,
                dry_run,
                shard,
                merge,
                yes,
                quiet,
            };
            if slurm {
                let s = sweep::slurm(
                    &opts,
                    &sweep::SlurmOptions {
                        shards,
                        partition,
                        time,
                        cpus,
                        script_only: slurm_script_only,
                    },
                )?;
                said += &sweep::submitted(&s);
            } else {
                let s = sweep::run(&opts)?;
                if !quiet || dry_run {
                    said += &sweep::report(&s, dry_run);
                }
            }
        }
        Command::All { root, timings } => {
            let s = all::run(&all::AllOptions { root, force, quiet })?;
            if !quiet {
                said += &format!(
                    "all: synth {} trials ({} defective)\n",
                    s.synth.trials, s.synth.defective
                );
                said += &ingest::report(&s.ingest)?;
                said += &fit_buttocks::report(&s.buttocks)?;
                said += &predict::report(&s.predictions);
                said += &s.validation.text;
                said += &format!(
                    "all: report with {} figures ({} skipped): {}\n",
                    s.report.figures.len(),
                    s.report.skipped.len(),
                    s.report.index.display()
                );
                said += &format!("all: {}\n", validate::count_all(&s.predictions, &s.validation));
            }
            if timings {
                for st in s.timings {
                    said += &format!("timing {:<12} {:>8.2} s\n", st.stage, st.seconds);
                }
            }
        }
        Command::Bench {
            dir,
            json,
            markdown,
            predict_only,
            scaling,
            fitted,
        } => {
            let (results, command) = if let Some(seeds) = fitted {
                let seeds = if seeds.is_empty() {
                    bench::FITTED_SEEDS.to_vec()
                } else {
                    seeds
                };
                (bench::fitted(&dir, &seeds, quiet)?, "sts-lab bench --fitted")
            } else if scaling {
                (bench::scaling()?, "sts-lab bench --scaling")
            } else if predict_only {
                (bench::predict()?, "sts-lab bench --predict-only")
            } else {
                (bench::run(&dir, quiet)?, "sts-lab bench")
            };
            if markdown {
                said += &bench::markdown(&results, &bench::BenchContext::here(), command);
                return Ok(said);
            }
            for r in results {
                if json {
                    said += &format!(
                        "{{\"name\":\"{}\",\"seconds\":{:.3},\"items\":{},\"bytes\":{}}}\n",
                        r.name, r.seconds, r.items, r.bytes
                    );
                } else {
                    said += &format!("{}\n", r.line());
                }
            }
        }
    }
    Ok(said)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 1 } else { 0 }; // --help / --version are not errors
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(text)) => emit(&text),
        Ok(Err(e)) => {
            note(&format!("sts-lab: {e}"));
            ExitCode::from(e.exit_code() as u8)
        }
        Err(_) => {
            note("sts-lab: internal error (a bug): please report it with the command line");
            ExitCode::from(2)
        }
    }
}

/// Write the command's console text to stdout. A reader that stopped reading (a closed pipe, as
/// `| head -1` leaves) ends the command quietly with its own exit code; any other failure (a full
/// disk) is an error saying so.
fn emit(text: &str) -> ExitCode {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            note(&format!("sts-lab: cannot write to the standard output: {e}"));
            ExitCode::from(1)
        }
        _ => ExitCode::SUCCESS,
    }
}
