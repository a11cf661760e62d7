//! `tankdyn`: the command line. Thin glue over the library crates: it owns files, formats,
//! progress and exit codes (see `error.rs`); the physics lives in the libraries.

mod commands;
mod error;
mod progress;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "tankdyn",
    version,
    about = "Tracked combat vehicle dynamics: ride, armament stabilisation, multibody, test verification."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (the built-in default when none is given) and write a results folder.
    Run(commands::run::Args),
    /// List or show vehicle descriptions (built-in or from a file).
    #[command(subcommand)]
    Vehicle(commands::vehicle::VehicleCommand),
    /// Natural frequencies, damping ratios and mode shapes of the hull ride model.
    Modes(commands::modes::Args),
    /// Frequency response of the hull ride model from road input to hull motion.
    Frf(commands::frf::Args),
    /// Fixed benchmark runs: wall time and real-time factor.
    #[command(subcommand)]
    Bench(commands::bench::BenchCommand),
    /// The multibody engine: run any mechanism file.
    #[command(subcommand)]
    Mbd(commands::mbd::MbdCommand),
    /// Parameter study: run a scenario over every combination of varied parameters.
    Sweep(commands::sweep::Args),
    /// Design studies from a study file: grid, zip, Latin hypercube, Monte Carlo over road
    /// seeds; shards for job arrays, resume, Parquet tables (docs/studies.md).
    #[command(subcommand)]
    Study(commands::study::StudyCommand),
    /// Welch power spectral density of columns of a CSV file.
    Psd(commands::psd::Args),
    /// Test versus simulation: peak, RMS, natural frequency with errors; overlay plots.
    Compare(commands::compare::Args),
    /// Time-history plots of channels of a results folder or CSV file.
    Plot(commands::plot::Args),
    /// The S1.13 checks of the multibody tracked vehicle (modes in 1–2 Hz, pitch below bounce,
    /// RMS growing with speed, against the 3-DOF model, no thrown track): table + verify.json;
    /// exit code 1 when a check fails or is inconclusive.
    Verify(commands::verify::Args),
    /// The drawbar-pull rig of a scenario: one rigid track on its soil at imposed slips —
    /// sinkage, compaction resistance, thrust, drawbar pull and tractive efficiency against
    /// slip, beside Wong's closed forms (docs/soil.md).
    Drawbar(commands::drawbar::Args),
    /// Export a scenario as an FMI 2.0 co-simulation FMU (docs/fmu.md).
    Fmu(commands::fmu::Args),
    /// One self-contained report.html of runs, studies, verify and compare results:
    /// tables, interactive plots, the multibody vehicle's 3D player (docs/report.md).
    Report(commands::report::Args),
    /// A multibody run's bodies and their motion as an animated glTF 2.0 binary (.glb) for
    /// Blender and any glTF viewer (docs/report.md).
    Gltf(commands::gltf::Args),
}

/// Every option value may be a negative number: `--fmin -1` is a value to refuse with a rule
/// naming `--fmin`, not an unknown flag `-1` (issue 11: the usage error did not name the
/// option).
fn negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers)
}

fn main() {
    use clap::{CommandFactory, FromArgMatches};
    let matches = negative_numbers(Cli::command()).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let result = match &cli.command {
        Command::Run(a) => commands::run::run(a),
        Command::Vehicle(c) => commands::vehicle::run(c),
        Command::Modes(a) => commands::modes::run(a),
        Command::Frf(a) => commands::frf::run(a),
        Command::Bench(c) => commands::bench::run(c),
        Command::Sweep(a) => commands::sweep::run(a),
        Command::Study(c) => commands::study::run(c),
        Command::Mbd(c) => commands::mbd::run(c),
        Command::Psd(a) => commands::psd::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Plot(a) => commands::plot::run(a),
        Command::Verify(a) => commands::verify::run(a),
        Command::Drawbar(a) => commands::drawbar::run(a),
        Command::Fmu(a) => commands::fmu::run(a),
        Command::Report(a) => commands::report::run(a),
        Command::Gltf(a) => commands::gltf::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(error::exit_code(&e));
    }
}
