//! `tankdyn frf`: frequency response of the hull ride model to road input.

use std::io::Write;

use anyhow::Context;
use clap::{Args as ClapArgs, ValueEnum};
use tankdyn_ride::{RideModel, RoadInput};
use tankdyn_spec::builtin;

use crate::error::input;
use tankdyn_sim::files as load;

#[derive(Clone, Copy, Debug, ValueEnum, Default, PartialEq)]
pub enum Tracks {
    /// Both tracks the same profile (bounce and pitch).
    #[default]
    InPhase,
    /// Right track the negative of the left (roll).
    AntiPhase,
    /// Left track only.
    Left,
}

#[derive(ClapArgs)]
pub struct Args {
    /// Built-in name (t72, marder, m113) or a vehicle file.
    #[arg(long, default_value = builtin::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Travel speed [m/s]: the road reaches each wheel with its wheelbase delay. Without it,
    /// all wheels move together (no delay).
    #[arg(long)]
    pub speed: Option<f64>,
    #[arg(long, value_enum, default_value_t)]
    pub tracks: Tracks,
    /// Lowest frequency [Hz].
    #[arg(long, default_value_t = 0.1)]
    pub fmin: f64,
    /// Highest frequency [Hz].
    #[arg(long, default_value_t = 20.0)]
    pub fmax: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 400)]
    pub points: usize,
    /// Write the CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Override a vehicle parameter: PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

/// Most frequencies of one response (issue 11: `--points` had no cap, and a huge count ran
/// until memory ran out): each is a complex solve of the ride model and a CSV row, and 10⁵
/// log-spaced points between 0.01 Hz and 100 Hz are 0.0001 decades apart, far finer than any
/// resonance of a vehicle.
const MAX_POINTS: usize = 100_000;

pub fn run(a: &Args) -> anyhow::Result<()> {
    if !(a.fmin > 0.0 && a.fmax > a.fmin && a.fmax.is_finite()) {
        return Err(input(format!(
            "--fmin/--fmax: need 0 < fmin < fmax (got {} and {})",
            a.fmin, a.fmax
        )));
    }
    if !(2..=MAX_POINTS).contains(&a.points) {
        return Err(input(format!(
            "--points: must lie in [2, {MAX_POINTS}] (got {})",
            a.points
        )));
    }
    let input_kind = match a.speed {
        Some(v) if !(v > 0.0 && v.is_finite()) => {
            return Err(input(format!("--speed: must be > 0 m/s (got {v})")));
        }
        Some(speed) => RoadInput::Travelling {
            speed,
            right_sign: match a.tracks {
                Tracks::InPhase => 1.0,
                Tracks::AntiPhase => -1.0,
                Tracks::Left => 0.0,
            },
        },
        None => {
            if a.tracks != Tracks::InPhase {
                return Err(input("--tracks needs --speed (a travelled road)"));
            }
            RoadInput::AllWheels
        }
    };
    let v = load::vehicle(&a.vehicle, &a.sets)?;
    let (ride, _) = v.spec.ride3();
    let model = RideModel::new(ride)?;
    let response = tankdyn_sim::modes::FrequencyResponse::new(&model, &v.spec);
    let mut points = Vec::new();
    let mut text =
        String::from("frequency,z_mag,z_phase,pitch_mag,pitch_phase,roll_mag,roll_phase");
    for p in &v.spec.points {
        text.push_str(&format!(",{0}.az_mag,{0}.az_phase", p.name));
    }
    text.push('\n');
    let r = (a.fmax / a.fmin).ln();
    for i in 0..a.points {
        let f = a.fmin * (r * i as f64 / (a.points - 1) as f64).exp();
        let h = response.at(f, input_kind, &mut points);
        text.push_str(&format!("{f}"));
        for c in h.iter().chain(&points) {
            text.push_str(&format!(",{:e},{:e}", c.norm(), c.arg()));
        }
        text.push('\n');
    }
    match &a.out {
        Some(p) => {
            std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?
        }
        None => std::io::stdout().write_all(text.as_bytes())?,
    }
    if a.out.is_some() {
        eprintln!(
            "frequency response of {} per unit road amplitude: magnitudes in m/m, rad/m, (m/s²)/m; phases in rad",
            v.spec.name
        );
    }
    Ok(())
}
