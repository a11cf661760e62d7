//! `tankdyn psd`: Welch power spectral densities of columns of a CSV file (the reader and
//! the parameters are `tankdyn_sim::table`).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args as ClapArgs;
use tankdyn_signal::spectral::{Scaling, welch};

use crate::error::input;
use tankdyn_sim::table::{TimeSource, read_table, welch_params};

#[derive(ClapArgs, Debug, Clone)]
pub struct Args {
    /// CSV file with a header row (e.g. a results folder's timeseries.csv or a measurement).
    pub file: PathBuf,
    /// Column(s) to analyse, by header name without unit suffix (repeatable or several values).
    #[arg(long = "column", value_name = "NAME", required = true, num_args = 1..)]
    pub columns: Vec<String>,
    /// Name of the time column [s]; default: a column named `time` or `t` (unit suffix allowed).
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Sample rate [Hz] when the file has no time column (row k is at t = k/fs).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Segment length [samples]; default: the largest power of two <= n/4 (7 to 14 averages).
    #[arg(long, value_name = "N")]
    pub nperseg: Option<usize>,
    /// Overlap of consecutive segments as a fraction of nperseg, 0 <= F < 1 (noverlap = floor(F·nperseg)).
    #[arg(long, value_name = "F", default_value_t = 0.5)]
    pub overlap: f64,
    /// FFT length >= nperseg (zero padding); default nperseg.
    #[arg(long, value_name = "N")]
    pub nfft: Option<usize>,
    /// Window: hann, hamming, blackman, boxcar.
    #[arg(long, default_value = "hann")]
    pub window: String,
    /// Detrend each segment: none, constant, linear.
    #[arg(long, default_value = "constant")]
    pub detrend: String,
    /// density [unit²/Hz] or spectrum [unit²].
    #[arg(long, default_value = "density")]
    pub scaling: String,
    /// Output CSV (`frequency` then one column per input column); stdout when neither --out nor --plot is given.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Log–log plot of the spectra (.png or .svg).
    #[arg(long, value_name = "FILE.png|svg")]
    pub plot: Option<PathBuf>,
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let ts = TimeSource::from_args(&a.time_column, a.fs)?;
    let table = read_table(&a.file, &a.columns, &ts)?;
    for n in &table.notes {
        eprintln!("note: {n}");
    }
    let n = table.time.len();
    let p = welch_params(
        n, a.nperseg, a.overlap, a.nfft, &a.window, &a.detrend, &a.scaling,
    )?;
    let mut spectra = Vec::new();
    for c in &table.columns {
        let s = welch(&c.values, table.fs, &p)
            .map_err(|e| input(format!("{}: column `{}`: {e}", a.file.display(), c.name)))?;
        spectra.push(s);
    }
    let r = spectra[0].resolved;
    eprintln!(
        "{}: {n} samples at {:.6} Hz; {} window, nperseg {}, noverlap {}, nfft {}, {} segments, Δf = {:.6} Hz, {} scaling",
        a.file.display(),
        table.fs,
        p.window,
        r.nperseg,
        r.noverlap,
        r.nfft,
        r.segments,
        spectra[0].resolution(),
        p.scaling.name()
    );
    let write_csv = |w: &mut dyn Write| -> std::io::Result<()> {
        let mut line = String::from("frequency");
        for c in &table.columns {
            line.push(',');
            line.push_str(&c.name);
        }
        writeln!(w, "{line}")?;
        for k in 0..spectra[0].frequency.len() {
            write!(w, "{}", spectra[0].frequency[k])?;
            for s in &spectra {
                write!(w, ",{:e}", s.value[k])?;
            }
            writeln!(w)?;
        }
        Ok(())
    };
    if let Some(out) = &a.out {
        let f = std::fs::File::create(out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        let mut w = std::io::BufWriter::new(f);
        write_csv(&mut w)
            .and_then(|_| w.flush())
            .with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    } else if a.plot.is_none() {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        write_csv(&mut w)
            .and_then(|_| w.flush())
            .context("writing to stdout")?;
    }
    if let Some(plot) = &a.plot {
        tankdyn_plot::Format::from_path(plot).map_err(|e| input(e.to_string()))?;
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
        let units: Vec<&str> = table.columns.iter().map(|c| c.unit.as_str()).collect();
        let unit = if units.iter().all(|u| *u == units[0]) {
            units[0]
        } else {
            "unit"
        };
        let title = format!(
            "Welch PSD of {} (Δf = {:.4} Hz, {} segments)",
            a.file
                .file_name()
                .map(|f| f.to_string_lossy().to_string())
                .unwrap_or_default(),
            spectra[0].resolution(),
            r.segments
        );
        match p.scaling {
            Scaling::Density => tankdyn_plot::psd(plot, &title, unit, &series),
            Scaling::Spectrum => tankdyn_plot::save(
                plot,
                &tankdyn_plot::Figure {
                    title,
                    panels: vec![tankdyn_plot::Panel {
                        title: String::new(),
                        x_label: "frequency [Hz]".into(),
                        y_label: if unit.is_empty() {
                            "power spectrum [-]".into()
                        } else {
                            format!("power spectrum [({unit})²]")
                        },
                        log_x: true,
                        log_y: true,
                        series,
                        spectrum: true,
                        ..Default::default()
                    }],
                    size: Some((1200, 650)),
                },
            ),
        }
        .with_context(|| format!("plotting {}", plot.display()))?;
        eprintln!("wrote {}", plot.display());
    }
    Ok(())
}
