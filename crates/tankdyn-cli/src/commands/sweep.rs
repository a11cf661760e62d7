//! `tankdyn sweep`: parameter studies (seed 000's concluding list, S0.11) over every model
//! kind — the work is `tankdyn_sim::sweep`; this parses arguments, draws the bar, writes
//! `sweep.csv` / `sweep.json` and prints the table.

use std::path::PathBuf;

use clap::Args as ClapArgs;
use tankdyn_sim::sweep::{self, Study};

#[derive(ClapArgs)]
pub struct Args {
    /// A built-in scenario name or a scenario file; default: the class D road at 20 km/h.
    pub scenario: Option<String>,
    /// A varied parameter: `PATH=v1,v2,...` (TOML values), `PATH=start:stop:count` (evenly
    /// spaced) or `PATH=x0.5,x2` (factors of the files' value). `[*]` in PATH varies every
    /// element of an array together (`vehicle.suspension.station[*].damper.rotary=x0.5,x2`).
    /// Repeatable: every combination is run (or, with --zip, the values advance together).
    /// Vehicle keys take the prefix `vehicle.` as with --set.
    #[arg(long = "vary", value_name = "PATH=VALUES", required = true)]
    pub vary: Vec<String>,
    /// The --vary axes advance together (all of one length) instead of their product.
    #[arg(long)]
    pub zip: bool,
    /// A fixed override for every case: PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Channels whose RMS and peak are tabulated; default: hull.z, hull.pitch, hull.roll,
    /// hull.z_acc and every hull point's `.az` (ride); above_wheel_1.az, hull.pitch
    /// (multibody). Names: docs/channels.md.
    #[arg(long, value_delimiter = ',')]
    pub channels: Vec<String>,
    /// Results folder for sweep.csv and sweep.json; default `results/sweep_<scenario>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let study = Study {
        scenario: a.scenario.clone(),
        fixed: a.sets.clone(),
        axes: a
            .vary
            .iter()
            .map(|v| sweep::parse_axis(v))
            .collect::<Result<_, _>>()?,
        zip: a.zip,
        channels: a.channels.clone(),
    };
    if a.jobs == Some(0) {
        return Err(crate::error::input("--jobs: must be >= 1"));
    }
    let (cases, loaded) = study.cases()?;
    let first = &loaded[0];
    let stem = PathBuf::from(first.doc.file.trim_start_matches("builtin:"))
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scenario".into());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("sweep_{stem}")));
    std::fs::create_dir_all(&out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let mut bar = crate::progress::cases_bar(a.quiet, cases.len());
    let stop = crate::progress::stop_on_signals();
    let t0 = std::time::Instant::now();
    let rows = sweep::run(
        &study,
        &cases,
        &loaded,
        &out,
        a.jobs.unwrap_or(0),
        bar.as_mut(),
        &stop,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    sweep::write_tables(&out, &study, first, &rows, wall)?;
    let failed = rows.iter().filter(|r| r.status != "completed").count();
    println!(
        "sweep of {} over {} cases in {:.2} s{}",
        first.spec.name,
        rows.len(),
        wall,
        if failed > 0 {
            format!(", {failed} failed")
        } else {
            String::new()
        }
    );
    let figures: Vec<&String> = rows
        .iter()
        .find(|r| !r.figures.is_empty())
        .map(|r| {
            r.figures
                .keys()
                .filter(|c| {
                    c.ends_with("_hz")
                        || c.ends_with(".az_rms")
                        || *c == "hull.pitch_rms"
                        || *c == "gun_elevation_error_mrad_rms"
                        || *c == "muzzle_elevation_error_mrad_rms"
                        || *c == "above_wheel_1.az_rms"
                })
                .collect()
        })
        .unwrap_or_default();
    let mut head: Vec<String> = study.axes.iter().map(|x| x.path.clone()).collect();
    head.extend(figures.iter().map(|c| c.to_string()));
    let widths: Vec<usize> = head.iter().map(|c| c.len().max(12) + 2).collect();
    println!(
        "  {}",
        head.iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<String>()
    );
    for r in &rows {
        let mut cells: Vec<String> = r.values.clone();
        if let Some(e) = &r.error {
            println!("  {}  {}: {e}", cells.join(" "), r.status.to_uppercase());
            continue;
        }
        cells.extend(figures.iter().map(|c| {
            r.figures
                .get(*c)
                .map(|v| format!("{v:.6}"))
                .unwrap_or_else(|| "-".into())
        }));
        println!(
            "  {}",
            cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect::<String>()
        );
    }
    println!("  results: {}", out.display());
    Ok(())
}
