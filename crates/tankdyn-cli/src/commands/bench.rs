//! `tankdyn bench`: fixed benchmark runs that print wall time and real-time factor, so every
//! figure of `docs/benchmarks.md` can be reproduced (the runs are `tankdyn_sim::bench`).
//! Reference tools are timed side by side by the scripts in `tools/` (they call this command).

use std::path::PathBuf;

use clap::{Args as ClapArgs, Subcommand};
use tankdyn_sim::bench;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// The ride model: 60 s of the T-72 on an ISO class D road at 20 km/h, 1 kHz output.
    Ride(RideArgs),
    /// Ride model plus armament (stabiliser on): 60 s of the T-72 on the class D road at
    /// 20 km/h, and a step-size convergence study of the stabilisation errors.
    Armament(ArmamentArgs),
    /// The full multibody T-72 (2 × 98 shoes) on the class D road at 20 km/h: ms per step and
    /// real-time factor on one core (wall and thread CPU time), solver statistics, and checks
    /// that the physics is sane (settled, on the ground, moving as driven).
    Multibody(MultibodyArgs),
}

#[derive(ClapArgs)]
pub struct MultibodyArgs {
    /// Multibody scenario (default: t72_mb_class_d_20kmh).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Override a scenario or vehicle parameter (PATH=VALUE, repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Simulated time of each timed run after settling [s] (the scenario's drive ramp is
    /// inside it).
    #[arg(long, default_value_t = 4.0)]
    pub duration: f64,
    /// Timed repetitions (medians are reported).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(ClapArgs)]
pub struct ArmamentArgs {
    /// Scenario (default: t72_stab_class_d_on).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Override a scenario or vehicle parameter (PATH=VALUE, repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Timed repetitions (the median is reported).
    #[arg(long, default_value_t = 11)]
    pub repeat: usize,
    /// Simulated time of each run of the convergence study [s] (0: skip the study).
    #[arg(long, default_value_t = 20.0)]
    pub convergence_duration: f64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(ClapArgs)]
pub struct RideArgs {
    /// Scenario (default: the benchmark scenario t72_class_d_20kmh).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Timed repetitions (the median is reported).
    #[arg(long, default_value_t = 21)]
    pub repeat: usize,
    /// Integration steps per output interval.
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Write the model, the two track profiles and tankdyn's solution here (for the SciPy
    /// comparison of tools/bench_ride_scipy.py).
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cmd: &BenchCommand) -> anyhow::Result<()> {
    let (json, (result, text)) = match cmd {
        BenchCommand::Ride(a) => (
            a.json,
            bench::ride(&bench::RideArgs {
                scenario: a.scenario.clone(),
                repeat: a.repeat,
                substeps: a.substeps,
                export: a.export.clone(),
            })?,
        ),
        BenchCommand::Armament(a) => (
            a.json,
            bench::armament(&bench::ArmamentArgs {
                scenario: a.scenario.clone(),
                sets: a.sets.clone(),
                repeat: a.repeat,
                convergence_duration: a.convergence_duration,
            })?,
        ),
        BenchCommand::Multibody(a) => (
            a.json,
            bench::multibody(&bench::MultibodyArgs {
                scenario: a.scenario.clone(),
                sets: a.sets.clone(),
                duration: a.duration,
                repeat: a.repeat,
            })?,
        ),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{text}");
    }
    Ok(())
}
