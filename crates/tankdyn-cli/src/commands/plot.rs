//! `tankdyn plot`: time-history plots of channels of a results folder (or any CSV file).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args as ClapArgs;

use crate::error::input;
use tankdyn_sim::table::{TimeSource, read_table};

#[derive(ClapArgs, Debug, Clone)]
pub struct Args {
    /// Results folder (its timeseries.csv) or a CSV file with a time column.
    pub results: PathBuf,
    /// Channels to plot, one panel each (repeatable or several values); default: all.
    #[arg(long = "channels", value_name = "NAME", num_args = 1..)]
    pub channels: Vec<String>,
    /// Output file (.png or .svg); default RESULTS/timehistory.png (or next to the CSV).
    #[arg(long, value_name = "FILE.png|svg")]
    pub out: Option<PathBuf>,
    /// Also write a log–log Welch PSD plot of the same channels to this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|svg")]
    pub psd: Option<PathBuf>,
    /// Time column; default `time` or `t`.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Sample rate [Hz] when the file has no time column.
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Plot title; default the folder or file name.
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

pub fn run(a: &Args) -> anyhow::Result<()> {
    let (csv, dir) = if a.results.is_dir() {
        let f = a.results.join("timeseries.csv");
        if !f.is_file() {
            return Err(input(format!(
                "{}: results folder has no timeseries.csv",
                a.results.display()
            )));
        }
        (f, a.results.clone())
    } else if a.results.is_file() {
        (
            a.results.clone(),
            a.results
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
        )
    } else {
        return Err(input(format!(
            "{}: no such file or folder",
            a.results.display()
        )));
    };
    let ts = TimeSource::from_args(&a.time_column, a.fs)?;
    let channels = if a.channels.is_empty() {
        // All columns except the time column.
        let f = std::fs::File::open(&csv)
            .map_err(|e| input(format!("cannot open {}: {e}", csv.display())))?;
        let h = tankdyn_core::table::read_header(
            std::io::BufReader::new(f),
            &csv.display().to_string(),
            tankdyn_core::table::DEFAULT_MAX_BYTES,
        )
        .map_err(|e| input(e.to_string()))?;
        let time_name = a.time_column.clone();
        h.into_iter()
            .map(|(name, _unit)| name)
            .filter(|n| match &time_name {
                Some(t) => n != t,
                None => a.fs.is_some() || !matches!(n.to_ascii_lowercase().as_str(), "time" | "t"),
            })
            .collect()
    } else {
        a.channels.clone()
    };
    if channels.is_empty() {
        return Err(input(format!("{}: no channels to plot", csv.display())));
    }
    let table = read_table(&csv, &channels, &ts)?;
    for n in &table.notes {
        eprintln!("note: {n}");
    }
    let units = summary_units(&dir);
    let unit_of = |c: &tankdyn_sim::table::Column| -> String {
        if !c.unit.is_empty() {
            return c.unit.clone();
        }
        units
            .iter()
            .find(|(n, _)| *n == c.name)
            .map(|(_, u)| u.clone())
            .unwrap_or_default()
    };
    let unit_list: Vec<String> = table.columns.iter().map(unit_of).collect();
    let traces: Vec<tankdyn_plot::Trace> = table
        .columns
        .iter()
        .zip(&unit_list)
        .map(|(c, u)| tankdyn_plot::Trace {
            label: &c.name,
            unit: u,
            t: &table.time,
            y: &c.values,
        })
        .collect();
    let title = a.title.clone().unwrap_or_else(|| {
        a.results
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default()
    });
    let out = a.out.clone().unwrap_or_else(|| dir.join("timehistory.png"));
    tankdyn_plot::Format::from_path(&out).map_err(|e| input(e.to_string()))?;
    tankdyn_plot::time_histories(&out, &title, &traces)
        .with_context(|| format!("plotting {}", out.display()))?;
    eprintln!("wrote {}", out.display());
    if let Some(psd_out) = &a.psd {
        tankdyn_plot::Format::from_path(psd_out).map_err(|e| input(e.to_string()))?;
        let n = table.time.len();
        let p =
            tankdyn_signal::WelchParams::with_nperseg(tankdyn_signal::spectral::auto_nperseg(n));
        let spectra: Vec<tankdyn_signal::Spectrum> = table
            .columns
            .iter()
            .map(|c| {
                tankdyn_signal::welch(&c.values, table.fs, &p)
                    .map_err(|e| input(format!("{}: column `{}`: {e}", csv.display(), c.name)))
            })
            .collect::<anyhow::Result<_>>()?;
        let series: Vec<tankdyn_plot::Series> = table
            .columns
            .iter()
            .zip(&spectra)
            .map(|(c, s)| tankdyn_plot::Series {
                label: &c.name,
                x: &s.frequency[1..],
                y: &s.value[1..],
            })
            .collect();
        let unit = if unit_list.iter().all(|u| *u == unit_list[0]) {
            unit_list[0].as_str()
        } else {
            "unit"
        };
        tankdyn_plot::psd(psd_out, &format!("{title}: Welch PSD"), unit, &series)
            .with_context(|| format!("plotting {}", psd_out.display()))?;
        eprintln!("wrote {}", psd_out.display());
    }
    Ok(())
}
