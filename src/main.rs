//! The `sts-lab` command line: parse arguments, run one stage, map errors to exit codes
//! (0 success, 1 user error, 2 bug).

use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;
use sts_lab::stages::progress::note;
use sts_lab::stages::{all, bench, departures, export, fit_buttocks, ingest, predict, report, sweep, synth, validate};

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
    Synth(synth::SynthOptions),
    /// Lab exports to Kralj events, ischial tuberosities and buttocks deformation (analysis/ingest/).
    Ingest(ingest::IngestOptions),
    /// Fit the four buttocks models across the population, compare their errors, choose one
    /// (analysis/buttocks/).
    FitButtocks(fit_buttocks::FitOptions),
    /// Predict sit-to-stand for every case of the studies (analysis/predict/<study>/<case>/).
    Predict(predict::PredictOptions),
    /// Validate the predictions in analysis/predict/ against normative STS from files alone (each
    /// case rebuilt from its case.toml); writes the same validation.toml as `predict --validate`.
    Validate(validate::ValidateOptions),
    /// Write results in other tools' formats.
    Export {
        #[command(subcommand)]
        target: ExportTarget,
    },
    /// Regenerate the figures (SVG and PNG) and reports/index.html from analysis/ only.
    Report(report::ReportOptions),
    /// The departures from the thesis: run the sensitivity study (the default pipeline, then once
    /// per departure at each other alternative; analysis/departures/), or print the registry.
    Departures(departures::DeparturesOptions),
    /// Run a campaign: every case of a sweep file (axes over a base study case), resumable, with one results table (analysis/sweeps/<name>/)
    Sweep(sweep::SweepOptions),
    /// Run the whole chain on the embedded default experiment: synth, ingest, fit-buttocks, predict --validate, report.
    All(all::AllOptions),
    /// Measure the stages on the full default cohort (figures, not pass/fail).
    Bench(bench::BenchOptions),
}

#[derive(Subcommand)]
enum ExportTarget {
    /// A predicted case for OpenSim: model.osim, coordinates.mot, the external loads and an
    /// InverseDynamicsTool setup (muscle_forces.sto with muscles).
    /// With --ingest: every trial of the lab's export folder as markers (.trc) and external loads.
    Opensim(export::OpensimOptions),
}

/// Run the command; what it says on the console is returned, to be written once it is done.
fn run(cli: Cli) -> sts_lab::Result<String> {
    let unless_quiet = |text: String| if cli.quiet { String::new() } else { text };
    Ok(match cli.command {
        Command::Synth(o) => unless_quiet(synth::console(&synth::run(&o)?, o.out_dir()?)),
        Command::Ingest(o) => unless_quiet(ingest::report(&ingest::run(&o)?)?),
        Command::FitButtocks(o) => unless_quiet(fit_buttocks::report(&fit_buttocks::run(&o)?)?),
        Command::Predict(o) => unless_quiet(predict::command(&o)?),
        Command::Validate(o) => unless_quiet(validate::replay(&o)?),
        Command::Export {
            target: ExportTarget::Opensim(o),
        } => unless_quiet(export::run(&o)?),
        Command::Report(o) => unless_quiet(report::console(&report::run(&o)?)),
        Command::Departures(o) if o.markdown => sts_lab::departures::markdown()?,
        Command::Departures(o) if o.list => sts_lab::departures::summary()?,
        Command::Departures(o) => unless_quiet(departures::report(&departures::run(&o)?)),
        Command::Sweep(o) if o.slurm.submit => sweep::submitted(&sweep::slurm(&o)?),
        Command::Sweep(o) if o.dry_run => sweep::report(&sweep::run(&o)?, true),
        Command::Sweep(o) => unless_quiet(sweep::report(&sweep::run(&o)?, false)),
        Command::All(o) => all::console(&all::run(&o)?, &o)?,
        Command::Bench(o) => bench::command(&o)?,
    })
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

#[cfg(test)]
mod tests {
    #[test]
    fn the_command_line_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
