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
    /// Write the CSV here instead of standard output (and the Bode plot beside it,
    /// `NAME_bode.png`, unless --plot or --no-plot says otherwise).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Bode plot (magnitude and phase against log frequency) to this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|svg", conflicts_with = "no_plot")]
    pub plot: Option<std::path::PathBuf>,
    /// No Bode plot beside the CSV.
    #[arg(long)]
    pub no_plot: bool,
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
    let plot = match (&a.plot, &a.out, a.no_plot) {
        (_, _, true) => None,
        (Some(p), _, _) => Some(p.clone()),
        (None, Some(csv), _) => Some(bode_path(csv)),
        (None, None, _) => None,
    };
    if let Some(p) = &plot {
        tankdyn_plot::Format::from_path(p).map_err(|e| input(e.to_string()))?;
    }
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
    let mut freqs = Vec::with_capacity(a.points);
    // |H| and arg H of each column (z, pitch, roll, the points' az), for the plot
    let mut mags: Vec<Vec<f64>> = Vec::new();
    let mut phases: Vec<Vec<f64>> = Vec::new();
    for i in 0..a.points {
        let f = a.fmin * (r * i as f64 / (a.points - 1) as f64).exp();
        let h = response.at(f, input_kind, &mut points);
        text.push_str(&format!("{f}"));
        freqs.push(f);
        for (j, c) in h.iter().chain(&points).enumerate() {
            text.push_str(&format!(",{:e},{:e}", c.norm(), c.arg()));
            if mags.len() <= j {
                mags.push(Vec::with_capacity(a.points));
                phases.push(Vec::with_capacity(a.points));
            }
            mags[j].push(c.norm());
            phases[j].push(c.arg());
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
    if let Some(p) = plot {
        let names: Vec<String> = ["hull.z", "hull.pitch", "hull.roll"]
            .into_iter()
            .map(String::from)
            .chain(v.spec.points.iter().map(|p| format!("{}.az", p.name)))
            .collect();
        let unwrapped: Vec<Vec<f64>> = phases
            .iter()
            .map(|ph| tankdyn_signal::spectral::unwrap_phase(ph))
            .collect();
        let resp = |j: usize| tankdyn_plot::Response {
            label: &names[j],
            frequency: &freqs,
            magnitude: &mags[j],
            phase: &unwrapped[j],
        };
        // |H| per metre of road: the floor of the output's unit (1e-9 m, rad, m/s² per m)
        let group = |quantity, unit, out_unit, js: Vec<usize>| tankdyn_plot::ResponseGroup {
            quantity,
            unit,
            floor: tankdyn_plot::zero_floor(out_unit),
            responses: js.into_iter().map(resp).collect(),
        };
        let groups = [
            group("bounce", "m/m", "m", vec![0]),
            group("pitch and roll", "rad/m", "rad", vec![1, 2]),
            group(
                "vertical accelerations of the hull points",
                "(m/s^2)/m",
                "m/s^2",
                (3..names.len()).collect(),
            ),
        ];
        let title = format!(
            "Frequency response of the {} ride model to road input — {}",
            v.spec.name,
            match input_kind {
                RoadInput::AllWheels => "all wheels together".to_string(),
                RoadInput::Travelling { speed, .. } => format!(
                    "travelled at {speed} m/s, {}",
                    match a.tracks {
                        Tracks::InPhase => "tracks in phase",
                        Tracks::AntiPhase => "tracks in anti-phase",
                        Tracks::Left => "left track only",
                    }
                ),
            }
        );
        let notes = tankdyn_plot::bode(&p, &title, &groups)
            .with_context(|| format!("plotting {}", p.display()))?;
        for n in notes {
            eprintln!("note: {n}");
        }
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// `DIR/NAME_bode.png` beside `DIR/NAME.csv`.
fn bode_path(csv: &std::path::Path) -> std::path::PathBuf {
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "frf".into());
    csv.with_file_name(format!("{stem}_bode.png"))
}
