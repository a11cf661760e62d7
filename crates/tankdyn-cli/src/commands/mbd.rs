//! `tankdyn mbd run MODEL.toml`: any mechanism on the multibody engine, into the same kind of
//! results folder as `tankdyn run` (the work is `tankdyn_sim::mechanism`).

use std::path::PathBuf;

use clap::{Args as ClapArgs, Subcommand, ValueEnum};
use tankdyn_sim::mechanism;

#[derive(Subcommand)]
pub enum MbdCommand {
    /// Run a mechanism file (docs/mbd.md) and write a results folder.
    Run(RunArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum, Default, PartialEq)]
pub enum Analysis {
    /// Time integration of the equations of motion.
    #[default]
    Dynamics,
    /// Kinematic analysis of a fully driven mechanism.
    Kinematics,
    /// Static equilibrium.
    Statics,
    /// Static equilibrium, then linearisation and natural modes.
    Modes,
}

#[derive(ClapArgs)]
pub struct RunArgs {
    /// The mechanism file (TOML).
    pub model: PathBuf,
    /// Results folder; default `results/<model file name>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into `--out` even when it is a folder that is not a tankdyn results folder.
    #[arg(long)]
    pub force: bool,
    #[arg(long, value_enum, default_value_t)]
    pub analysis: Analysis,
}

pub fn run(cmd: &MbdCommand) -> anyhow::Result<()> {
    match cmd {
        MbdCommand::Run(a) => run_model(a),
    }
}

fn run_model(a: &RunArgs) -> anyhow::Result<()> {
    let model = mechanism::load(&a.model)?;
    for r in &model.redundant {
        eprintln!(
            "note: redundant constraint detected and removed: joint `{}` equation {}",
            r.joint, r.equation
        );
    }
    let stem = a
        .model
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "mechanism".into());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(stem));
    tankdyn_sim::results::prepare_folder(&out, a.force)?;
    let analysis = match a.analysis {
        Analysis::Dynamics => mechanism::Analysis::Dynamics,
        Analysis::Kinematics => mechanism::Analysis::Kinematics,
        Analysis::Statics => mechanism::Analysis::Statics,
        Analysis::Modes => mechanism::Analysis::Modes,
    };
    let stop = crate::progress::stop_on_signals();
    let o = mechanism::execute(&model, &a.model, analysis, &out, &stop)?;
    println!(
        "{}: {} bodies, {} constraint equations, {} DOF; {} samples, {:.3} s simulated in {:.3} s wall",
        model.name,
        model.n_bodies(),
        model.n_constraints(),
        model.dof(),
        o.samples,
        o.simulated,
        o.wall
    );
    for (k, (f, z)) in o.modes.iter().enumerate().take(12) {
        println!("  mode {k}: {f:.4} Hz, damping ratio {z:.4}");
    }
    println!("  results: {}", out.display());
    match o.error {
        None => Ok(()),
        Some(e) => {
            Err(anyhow::Error::new(e).context(format!("results so far are in {}", out.display())))
        }
    }
}
