//! `tankdyn plot`: time-history plots of channels of one or more results folders (or CSV
//! files), several runs overlaid with a legend.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args as ClapArgs;

use crate::error::input;
use tankdyn_sim::table::{Table, TimeSource, read_table};

#[derive(ClapArgs, Debug, Clone)]
pub struct Args {
    /// Results folders (their timeseries.csv) or CSV files with a time column; several are
    /// overlaid, one line per run in each channel's panel.
    #[arg(required = true, num_args = 1..)]
    pub results: Vec<PathBuf>,
    /// Legend label of each run, in the order of RESULTS (repeatable); default the folder or
    /// file names.
    #[arg(long = "label", value_name = "LABEL")]
    pub labels: Vec<String>,
    /// Channels to plot, one panel each (repeatable or several values); default: all (with
    /// several runs, those every run has).
    #[arg(long = "channels", value_name = "NAME", num_args = 1..)]
    pub channels: Vec<String>,
    /// Output file (.png or .svg); default RESULTS/timehistory.png (the first run's folder,
    /// or next to its CSV).
    #[arg(long, value_name = "FILE.png|svg")]
    pub out: Option<PathBuf>,
    /// Also write log–log Welch PSD plots of the same channels to this file (.png or .svg),
    /// one panel per channel.
    #[arg(long, value_name = "FILE.png|svg")]
    pub psd: Option<PathBuf>,
    /// Time column; default `time` or `t`.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Sample rate [Hz] when the file has no time column.
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Plot title; default what the run is (vehicle, road, speed from its summary.json), or
    /// the folder or file name.
    #[arg(long)]
    pub title: Option<String>,
}

/// Units of channels from a results folder's summary.json, when it lists them as
/// `"channels": [{"name": ..., "unit": ...}, ...]`.
fn summary_units(dir: &Path) -> Vec<(String, String)> {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return Vec::new();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Vec::new();
    };
    v.get("channels")
        .and_then(|c| c.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|c| {
                    Some((
                        c.get("name")?.as_str()?.to_string(),
                        c.get("unit")?.as_str()?.to_string(),
                    ))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// One run to plot: its CSV, the folder that holds it and its legend label.
struct Run {
    csv: PathBuf,
    dir: PathBuf,
    label: String,
    /// Vehicle, road and speed, when the folder's summary.json names its scenario.
    caption: Option<String>,
}

fn locate(results: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    if results.is_dir() {
        let f = results.join("timeseries.csv");
        if !f.is_file() {
            return Err(input(format!(
                "{}: results folder has no timeseries.csv",
                results.display()
            )));
        }
        Ok((f, results.to_path_buf()))
    } else if results.is_file() {
        Ok((
            results.to_path_buf(),
            results.parent().map(Path::to_path_buf).unwrap_or_default(),
        ))
    } else {
        Err(input(format!(
            "{}: no such file or folder",
            results.display()
        )))
    }
}

/// The channel names of a CSV file's header, without the time column.
fn header_channels(csv: &Path, a: &Args) -> anyhow::Result<Vec<String>> {
    let f = std::fs::File::open(csv)
        .map_err(|e| input(format!("cannot open {}: {e}", csv.display())))?;
    let h = tankdyn_core::table::read_header(
        std::io::BufReader::new(f),
        &csv.display().to_string(),
        tankdyn_core::table::DEFAULT_MAX_BYTES,
    )
    .map_err(|e| input(e.to_string()))?;
    Ok(h.into_iter()
        .map(|(name, _unit)| name)
        .filter(|n| match &a.time_column {
            Some(t) => n != t,
            None => a.fs.is_some() || !matches!(n.to_ascii_lowercase().as_str(), "time" | "t"),
        })
        .collect())
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    if !a.labels.is_empty() && a.labels.len() != a.results.len() {
        return Err(input(format!(
            "--label: give one label per run ({} runs, {} labels)",
            a.results.len(),
            a.labels.len()
        )));
    }
    let mut runs = Vec::new();
    for (i, r) in a.results.iter().enumerate() {
        let (csv, dir) = locate(r)?;
        let label = match a.labels.get(i) {
            Some(l) => l.clone(),
            None => r
                .file_name()
                .map(|f| f.to_string_lossy().to_string())
                .unwrap_or_else(|| r.display().to_string()),
        };
        let caption = r
            .is_dir()
            .then(|| tankdyn_sim::results::scenario_of_folder(&dir).ok())
            .flatten()
            .map(|sc| tankdyn_sim::results::caption(&sc));
        runs.push(Run {
            csv,
            dir,
            label,
            caption,
        });
    }
    let ts = TimeSource::from_args(&a.time_column, a.fs)?;
    let channels = if a.channels.is_empty() {
        let mut common = header_channels(&runs[0].csv, a)?;
        for r in &runs[1..] {
            let these = header_channels(&r.csv, a)?;
            common.retain(|c| these.contains(c));
        }
        common
    } else {
        a.channels.clone()
    };
    if channels.is_empty() {
        return Err(input(format!(
            "{}: no channels to plot{}",
            runs[0].csv.display(),
            if runs.len() > 1 {
                " (none that every run has)"
            } else {
                ""
            }
        )));
    }
    let mut tables: Vec<Table> = Vec::new();
    let mut units: Vec<Vec<String>> = Vec::new();
    for r in &runs {
        let table = read_table(&r.csv, &channels, &ts)?;
        for n in &table.notes {
            eprintln!("note: {n}");
        }
        let from_summary = summary_units(&r.dir);
        units.push(
            table
                .columns
                .iter()
                .map(|c| {
                    if !c.unit.is_empty() {
                        return c.unit.clone();
                    }
                    from_summary
                        .iter()
                        .find(|(n, _)| *n == c.name)
                        .map(|(_, u)| u.clone())
                        .unwrap_or_default()
                })
                .collect(),
        );
        tables.push(table);
    }
    // one quantity per panel: every run's channel in the same unit
    for (j, c) in channels.iter().enumerate() {
        for (r, u) in runs.iter().zip(&units).skip(1) {
            if !u[j].is_empty() && !units[0][j].is_empty() && u[j] != units[0][j] {
                return Err(input(format!(
                    "channel `{c}`: {} has it in {}, {} in {} (one panel holds one unit)",
                    runs[0].label, units[0][j], r.label, u[j]
                )));
            }
        }
    }
    let unit_of = |j: usize| -> &str {
        units
            .iter()
            .map(|u| u[j].as_str())
            .find(|u| !u.is_empty())
            .unwrap_or("")
    };
    let several = runs.len() > 1;
    // legend entries: the channel for one run, the run's label (and what it is) for several
    let legend: Vec<String> = runs
        .iter()
        .map(|r| match &r.caption {
            Some(c) if several => format!("{} — {c}", r.label),
            _ => r.label.clone(),
        })
        .collect();
    let title = a.title.clone().unwrap_or_else(|| {
        if several {
            runs.iter()
                .map(|r| r.label.as_str())
                .collect::<Vec<_>>()
                .join(" vs ")
        } else {
            runs[0]
                .caption
                .clone()
                .unwrap_or_else(|| runs[0].label.clone())
        }
    });
    let overlays: Vec<tankdyn_plot::Overlay> = channels
        .iter()
        .enumerate()
        .map(|(j, c)| tankdyn_plot::Overlay {
            quantity: c,
            unit: unit_of(j),
            series: tables
                .iter()
                .zip(&legend)
                .map(|(t, l)| tankdyn_plot::Series {
                    label: if several { l } else { c },
                    x: &t.time,
                    y: &t.columns[j].values,
                })
                .collect(),
        })
        .collect();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| runs[0].dir.join("timehistory.png"));
    tankdyn_plot::Format::from_path(&out).map_err(|e| input(e.to_string()))?;
    tankdyn_plot::time_overlays(&out, &title, &overlays)
        .with_context(|| format!("plotting {}", out.display()))?;
    eprintln!("wrote {}", out.display());
    if let Some(psd_out) = &a.psd {
        tankdyn_plot::Format::from_path(psd_out).map_err(|e| input(e.to_string()))?;
        // spectra[run][channel]
        let mut spectra: Vec<Vec<tankdyn_signal::Spectrum>> = Vec::new();
        for (r, t) in runs.iter().zip(&tables) {
            let p = tankdyn_signal::WelchParams::with_nperseg(
                tankdyn_signal::spectral::auto_nperseg(t.time.len()),
            );
            spectra.push(
                t.columns
                    .iter()
                    .map(|c| {
                        tankdyn_signal::welch(&c.values, t.fs, &p).map_err(|e| {
                            input(format!("{}: column `{}`: {e}", r.csv.display(), c.name))
                        })
                    })
                    .collect::<anyhow::Result<_>>()?,
            );
        }
        let overlays: Vec<tankdyn_plot::Overlay> = channels
            .iter()
            .enumerate()
            .map(|(j, c)| tankdyn_plot::Overlay {
                quantity: c,
                unit: unit_of(j),
                series: spectra
                    .iter()
                    .zip(&legend)
                    .map(|(s, l)| tankdyn_plot::Series {
                        label: if several { l } else { c },
                        x: &s[j].frequency[1..],
                        y: &s[j].value[1..],
                    })
                    .collect(),
            })
            .collect();
        tankdyn_plot::psd_overlays(psd_out, &format!("{title}: Welch PSD"), &overlays)
            .with_context(|| format!("plotting {}", psd_out.display()))?;
        eprintln!("wrote {}", psd_out.display());
    }
    Ok(())
}
