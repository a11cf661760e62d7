//! `tankdyn sweep`: parameter studies (seed 000's concluding list, S0.11) — one scenario run
//! over every combination of the varied parameters, in parallel, with one row of figures per
//! case.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;
use clap::Args as ClapArgs;
use rayon::prelude::*;
use serde_json::json;
use tankdyn_core::MemoryRecorder;
use tankdyn_ride::Motion;

use super::load;
use super::prepare::ride_setup;
use crate::error::input;
use crate::output::write_json;

#[derive(ClapArgs)]
pub struct Args {
    /// A built-in scenario name or a scenario file; default: the class D road at 20 km/h.
    pub scenario: Option<String>,
    /// A varied parameter: `PATH=v1,v2,...` (TOML values) or `PATH=start:stop:count`
    /// (evenly spaced). Repeatable: every combination is run. Vehicle keys take the prefix
    /// `vehicle.` as with --set.
    #[arg(long = "vary", value_name = "PATH=VALUES", required = true)]
    pub vary: Vec<String>,
    /// A fixed override for every case: PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Channels whose RMS and peak are tabulated; default: hull_z, hull_pitch, hull_roll,
    /// hull_z_acc and every hull point's `_az`.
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

/// The values of one `--vary`.
fn parse_vary(text: &str) -> anyhow::Result<(String, Vec<String>)> {
    let (path, values) = text
        .split_once('=')
        .ok_or_else(|| input(format!("--vary {text}: must be written PATH=VALUES")))?;
    let path = path.trim().to_string();
    let values = values.trim();
    if path.is_empty() || values.is_empty() {
        return Err(input(format!("--vary {text}: must be written PATH=VALUES")));
    }
    let parts: Vec<&str> = values.split(':').collect();
    if parts.len() == 3 {
        let num = |s: &str, what: &str| -> anyhow::Result<f64> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    input(format!(
                        "--vary {text}: {what} `{s}` is not a finite number"
                    ))
                })
        };
        let (a, b) = (num(parts[0], "start")?, num(parts[1], "stop")?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                input(format!(
                    "--vary {text}: count `{}` must be a whole number >= 1",
                    parts[2]
                ))
            })?;
        let vals = (0..n)
            .map(|i| {
                let v = if n == 1 {
                    a
                } else {
                    a + (b - a) * i as f64 / (n - 1) as f64
                };
                format!("{v:?}")
            })
            .collect();
        return Ok((path, vals));
    }
    Ok((
        path,
        values.split(',').map(|v| v.trim().to_string()).collect(),
    ))
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let mut axes = Vec::new();
    for v in &a.vary {
        axes.push(parse_vary(v)?);
    }
    let total: usize = axes.iter().map(|(_, v)| v.len()).product();
    if total > 100_000 {
        return Err(input(format!(
            "--vary: {total} combinations are more than 100000; vary fewer values"
        )));
    }
    // Every case's assignments, in row-major order of the --vary options.
    let mut cases: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (path, values) in &axes {
        cases = cases
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((path.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    // Load and validate every case before running any: a bad value stops the sweep at once.
    let mut loaded = Vec::with_capacity(cases.len());
    for case in &cases {
        let mut sets = a.sets.clone();
        sets.extend(case.iter().map(|(p, v)| format!("{p}={v}")));
        let sc = load::scenario(a.scenario.as_deref(), &sets).with_context(|| {
            format!(
                "sweep case {}",
                case.iter()
                    .map(|(p, v)| format!("{p}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        })?;
        if sc.spec.model == tankdyn_spec::ModelKind::Multibody {
            return Err(crate::error::input(format!(
                "{}: key `model`: `tankdyn sweep` runs the ride model only (model = \"ride3\"); run multibody cases one by one with `tankdyn run`",
                sc.doc.origin("model")
            )));
        }
        loaded.push(sc);
    }
    let first = &loaded[0];
    let channels: Vec<String> = if a.channels.is_empty() {
        let mut c: Vec<String> = ["hull_z", "hull_pitch", "hull_roll", "hull_z_acc"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        c.extend(
            first
                .vehicle
                .spec
                .points
                .iter()
                .map(|p| format!("{}_az", p.name)),
        );
        c
    } else {
        a.channels.clone()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let bar = (!a.quiet).then(|| {
        let b = indicatif::ProgressBar::new(cases.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} case {pos}/{len} [{bar:40}] {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let done = AtomicUsize::new(0);
    let t0 = std::time::Instant::now();
    let rows: Vec<anyhow::Result<serde_json::Value>> = pool.install(|| {
        loaded
            .par_iter()
            .zip(cases.par_iter())
            .map(|(sc, case)| {
                let setup = ride_setup(sc)?;
                let mut rec = MemoryRecorder::default();
                let mut road = setup.input();
                tankdyn_ride::simulate(&setup.model, &mut road, &setup.opts, &mut rec)?;
                let modes = setup.model.modes();
                let mode = |m: Motion| modes.iter().find(|x| x.dominant == m);
                let mut row = serde_json::Map::new();
                for (p, v) in case {
                    row.insert(p.clone(), json!(v));
                }
                for m in Motion::ALL {
                    if let Some(x) = mode(m) {
                        row.insert(format!("{}_hz", m.name()), json!(x.undamped_hz));
                        row.insert(format!("{}_zeta", m.name()), json!(x.damping_ratio));
                    }
                }
                for ch in &channels {
                    let col = rec.column(ch).ok_or_else(|| {
                        input(format!(
                            "--channels: no channel `{ch}` (channels: {})",
                            rec.channels
                                .iter()
                                .map(|c| c.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })?;
                    row.insert(format!("{ch}_rms"), json!(tankdyn_signal::stats::rms(&col)));
                    row.insert(
                        format!("{ch}_peak"),
                        json!(tankdyn_signal::stats::peak(&col)),
                    );
                }
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(b) = &bar {
                    b.set_position(n as u64);
                }
                Ok(serde_json::Value::Object(row))
            })
            .collect()
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let rows: Vec<serde_json::Value> = rows.into_iter().collect::<anyhow::Result<_>>()?;
    let wall = t0.elapsed().as_secs_f64();

    let stem = PathBuf::from(first.doc.file.trim_start_matches("builtin:"))
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scenario".into());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("sweep_{stem}")));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let columns: Vec<String> = rows[0]
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    // serde_json keeps keys sorted; put the varied parameters first.
    let varied: Vec<String> = axes.iter().map(|(p, _)| p.clone()).collect();
    let mut order: Vec<String> = varied.clone();
    order.extend(columns.into_iter().filter(|c| !varied.contains(c)));
    let mut csv = order.join(",") + "\n";
    for r in &rows {
        let line: Vec<String> = order
            .iter()
            .map(|c| match &r[c] {
                serde_json::Value::String(s) => s.clone(),
                v => v.to_string(),
            })
            .collect();
        csv.push_str(&line.join(","));
        csv.push('\n');
    }
    std::fs::write(out.join("sweep.csv"), &csv)
        .with_context(|| format!("cannot write {}", out.join("sweep.csv").display()))?;
    write_json(
        &out.join("sweep.json"),
        &json!({
            "tankdyn_version": env!("CARGO_PKG_VERSION"),
            "scenario": first.doc.file,
            "fixed": a.sets,
            "varied": axes.iter().map(|(p, v)| json!({"path": p, "values": v})).collect::<Vec<_>>(),
            "cases": rows.len(),
            "wall_time": wall,
            "rows": rows,
        }),
    )?;
    println!(
        "sweep of {} over {} cases in {:.2} s ({} threads)",
        first.spec.name,
        rows.len(),
        wall,
        pool.current_num_threads()
    );
    let shown: Vec<&String> = order
        .iter()
        .filter(|c| {
            varied.contains(c)
                || c.ends_with("_hz")
                || c.ends_with("_az_rms")
                || *c == "hull_pitch_rms"
        })
        .collect();
    let widths: Vec<usize> = shown.iter().map(|c| c.len().max(12) + 2).collect();
    println!(
        "  {}",
        shown
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<String>()
    );
    for r in &rows {
        let cells: String = shown
            .iter()
            .zip(&widths)
            .map(|(c, w)| match &r[c.as_str()] {
                serde_json::Value::Number(n) => {
                    format!("{:>w$.6}", n.as_f64().unwrap_or(f64::NAN))
                }
                serde_json::Value::String(s) => format!("{s:>w$}"),
                v => format!("{v:>w$}"),
            })
            .collect();
        println!("  {cells}");
    }
    println!("  results: {}", out.display());
    Ok(())
}
