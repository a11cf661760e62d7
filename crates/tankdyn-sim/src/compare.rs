//! `tankdyn compare`: measured versus simulated channels — peak, RMS and natural frequency
//! with signed errors (seed 001's Table 3), time and PSD overlays, offset by cross-correlation.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use tankdyn_signal::resample::{estimate_delay, interp_linear, uniform_grid};
use tankdyn_signal::spectral::{Spectrum, WelchParams, welch};
use tankdyn_signal::stats::{self, find_peak};

use crate::error::{Result, SimError};
use crate::table::{Column, Table, TimeSource, read_table};

fn input(msg: impl Into<String>) -> SimError {
    SimError::input(msg)
}

/// What to compare and how (the options of `tankdyn compare`).
#[derive(Debug, Clone)]
pub struct Settings {
    /// Measured data: CSV with a header row and a time column (or --fs).
    pub test: PathBuf,
    /// Simulation: a results folder (its timeseries.csv) or a CSV file with a `time` column.
    pub sim: PathBuf,
    /// Channel pairs TESTCOL=SIMCOL (repeatable or several values).
    pub map: Vec<(String, String)>,
    /// Output folder for compare.csv / .md / .json and the plots.
    pub out: PathBuf,
    /// Time column of the measured file; default `time` or `t`.
    pub time_column: Option<String>,
    /// Sample rate of the measured file [Hz] when it has no time column.
    pub fs: Option<f64>,
    /// Band searched for the natural frequency, LOW:HIGH [Hz].
    pub band: (f64, f64),
    /// Welch segment duration [s], the same for both records; default a quarter of the shorter record.
    pub segment: Option<f64>,
    /// Largest time offset searched by cross-correlation [s]; default half the shorter record.
    pub max_offset: Option<f64>,
    /// Do not estimate a time offset (overlay on the files' own time bases).
    pub no_align: bool,
    /// Analyse only from this time on [s], on the measured file's time base (the simulation
    /// window is shifted by the estimated offset).
    pub from: Option<f64>,
    /// Analyse only up to this time [s], on the measured file's time base.
    pub to: Option<f64>,
    /// Plot format: png or svg.
    /// `png` or `svg`.
    pub plot_format: String,
}

/// Statistics of one record.
#[derive(Debug, Clone, Serialize)]
pub struct RecordStats {
    pub column: String,
    pub unit: String,
    pub samples: usize,
    /// Sample rate [Hz] and duration [s].
    pub fs: f64,
    pub duration: f64,
    /// Largest absolute value [unit].
    pub peak: f64,
    /// RMS about zero [unit].
    pub rms: f64,
    pub mean: f64,
    pub std: f64,
    /// PSD peak in the band, interpolated [Hz], and the bin spacing it was found at [Hz].
    pub natural_frequency: f64,
    pub resolution: f64,
    pub nperseg: usize,
    pub segments: usize,
}

/// Signed errors `(sim − test)/test · 100` [%]; `None` when the test value is zero.
#[derive(Debug, Clone, Serialize)]
pub struct Errors {
    pub peak: Option<f64>,
    pub rms: Option<f64>,
    pub natural_frequency: Option<f64>,
}

/// One compared channel pair.
#[derive(Debug, Clone, Serialize)]
pub struct PairReport {
    pub test: RecordStats,
    pub simulation: RecordStats,
    pub error_percent: Errors,
    /// d [s] such that test(t) ≈ sim(t − d); `None` with --no-align.
    pub offset: Option<f64>,
    /// Normalised cross-correlation at that offset [-].
    pub correlation: Option<f64>,
    /// Analysed interval on the test time base [s].
    pub interval: [f64; 2],
    /// Welch segment duration used for both records [s].
    pub segment: f64,
}

/// The whole comparison, as written to compare.json.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub test_file: String,
    pub sim_file: String,
    /// Natural-frequency search band [Hz].
    pub band: [f64; 2],
    /// Requested Welch segment duration [s] (Hann, 50 % overlap, constant detrend, density);
    /// `None`: a quarter of the shorter analysed record, per pair.
    pub segment: Option<f64>,
    pub error_definition: &'static str,
    pub pairs: Vec<PairReport>,
    /// What reading the files noted (a unit not known, sampling resampled); omitted when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// `(sim − test)/test · 100`, signed [%].
pub fn error_percent(test: f64, sim: f64) -> Option<f64> {
    (test != 0.0 && test.is_finite() && sim.is_finite()).then(|| (sim - test) / test * 100.0)
}

fn sim_csv(p: &Path) -> Result<PathBuf> {
    if p.is_dir() {
        let f = p.join("timeseries.csv");
        if !f.is_file() {
            return Err(input(format!(
                "{}: results folder has no timeseries.csv",
                p.display()
            )));
        }
        Ok(f)
    } else if p.is_file() {
        Ok(p.to_path_buf())
    } else {
        Err(input(format!("{}: no such file or folder", p.display())))
    }
}

/// A (possibly windowed) record of one column.
struct Rec<'a> {
    path: &'a Path,
    fs: f64,
    time: &'a [f64],
    name: &'a str,
    unit: &'a str,
    values: &'a [f64],
}

impl<'a> Rec<'a> {
    /// The samples with `lo <= t + shift <= hi`.
    fn window(t: &'a Table, c: &'a Column, lo: f64, hi: f64, shift: f64) -> Result<Rec<'a>> {
        let i0 = t.time.partition_point(|x| x + shift < lo);
        let i1 = t.time.partition_point(|x| x + shift <= hi);
        if i1 < i0 + 4 {
            return Err(input(format!(
                "{}: column `{}`: fewer than 4 samples in the analysed interval {lo} .. {hi} s{}",
                t.path.display(),
                c.name,
                if shift != 0.0 {
                    format!(" (shifted by the offset {shift:+.4} s)")
                } else {
                    String::new()
                }
            )));
        }
        Ok(Rec {
            path: &t.path,
            fs: t.fs,
            time: &t.time[i0..i1],
            name: &c.name,
            unit: &c.unit,
            values: &c.values[i0..i1],
        })
    }

    fn duration(&self) -> f64 {
        self.time[self.time.len() - 1] - self.time[0]
    }
}

fn spectrum(r: &Rec, segment: f64) -> Result<Spectrum> {
    let n = r.values.len();
    let nperseg = ((segment * r.fs).round() as usize).clamp(2, n);
    welch(r.values, r.fs, &WelchParams::with_nperseg(nperseg))
        .map_err(|e| input(format!("{}: column `{}`: {e}", r.path.display(), r.name)))
}

fn record_stats(r: &Rec, s: &Spectrum, band: (f64, f64)) -> Result<RecordStats> {
    let st = stats::stats(r.values)
        .map_err(|e| input(format!("{}: column `{}`: {e}", r.path.display(), r.name)))?;
    let pk = find_peak(s, band).map_err(|e| {
        input(format!(
            "{}: column `{}`: natural frequency: {e}",
            r.path.display(),
            r.name
        ))
    })?;
    Ok(RecordStats {
        column: r.name.to_string(),
        unit: r.unit.to_string(),
        samples: r.values.len(),
        fs: r.fs,
        duration: r.duration(),
        peak: st.peak,
        rms: st.rms,
        mean: st.mean,
        std: st.std,
        natural_frequency: pk.frequency,
        resolution: pk.resolution,
        nperseg: s.resolved.nperseg,
        segments: s.resolved.segments,
    })
}

fn fmt_err(e: Option<f64>) -> String {
    e.map_or("n/a".into(), |v| format!("{v:+.2} %"))
}

/// The Markdown table of one pair (seed 001, Table 3 layout).
pub fn markdown(p: &PairReport) -> String {
    let u = if p.test.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", p.test.unit)
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "### {} (test) vs {} (simulation)\n",
        p.test.column, p.simulation.column
    );
    let _ = writeln!(
        s,
        "| Quantity | Test | Simulation | Error (sim − test)/test |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|");
    let _ = writeln!(
        s,
        "| Peak | {:.4}{u} | {:.4}{u} | {} |",
        p.test.peak,
        p.simulation.peak,
        fmt_err(p.error_percent.peak)
    );
    let _ = writeln!(
        s,
        "| RMS | {:.4}{u} | {:.4}{u} | {} |",
        p.test.rms,
        p.simulation.rms,
        fmt_err(p.error_percent.rms)
    );
    let _ = writeln!(
        s,
        "| Natural frequency | {:.3} Hz | {:.3} Hz | {} |",
        p.test.natural_frequency,
        p.simulation.natural_frequency,
        fmt_err(p.error_percent.natural_frequency)
    );
    let _ = writeln!(
        s,
        "\nInterval {:.3} .. {:.3} s (test time). Welch segment {:.3} s; frequency resolution: test {:.4} Hz, simulation {:.4} Hz (peak interpolated).{}",
        p.interval[0],
        p.interval[1],
        p.segment,
        p.test.resolution,
        p.simulation.resolution,
        match (p.offset, p.correlation) {
            (Some(d), Some(r)) =>
                format!(" Time offset test vs simulation: {d:+.4} s (correlation {r:.3})."),
            _ => String::new(),
        }
    );
    s
}

fn csv_rows(p: &PairReport, out: &mut String) {
    let rows = [
        (
            "peak",
            p.test.unit.as_str(),
            p.test.peak,
            p.simulation.peak,
            p.error_percent.peak,
        ),
        (
            "rms",
            p.test.unit.as_str(),
            p.test.rms,
            p.simulation.rms,
            p.error_percent.rms,
        ),
        (
            "natural_frequency",
            "Hz",
            p.test.natural_frequency,
            p.simulation.natural_frequency,
            p.error_percent.natural_frequency,
        ),
    ];
    for (q, u, t, s, e) in rows {
        let _ = writeln!(
            out,
            "{},{},{q},{u},{t:e},{s:e},{}",
            p.test.column,
            p.simulation.column,
            e.map_or(String::new(), |v| format!("{v:e}"))
        );
    }
}

/// Compares every mapped pair, writes compare.md, compare.csv, compare.json and the plots
/// into `a.out`, and returns the report with each pair's Markdown table.
pub fn run(a: &Settings) -> Result<(Report, Vec<String>)> {
    let band = a.band;
    let pairs = a.map.clone();
    let ext = match a.plot_format.to_ascii_lowercase().as_str() {
        "png" => "png",
        "svg" => "svg",
        other => {
            return Err(input(format!(
                "--plot-format must be png or svg (got `{other}`)"
            )));
        }
    };
    if let Some(s) = a.segment
        && !(s.is_finite() && s > 0.0)
    {
        return Err(input(format!(
            "--segment must be a positive duration in s (got {s})"
        )));
    }
    if let Some(s) = a.max_offset
        && !(s.is_finite() && s >= 0.0)
    {
        return Err(input(format!(
            "--max-offset must be a duration >= 0 s (got {s})"
        )));
    }
    let test_cols: Vec<String> = pairs.iter().map(|p| p.0.clone()).collect();
    let sim_cols: Vec<String> = pairs.iter().map(|p| p.1.clone()).collect();
    let ts = TimeSource::from_args(&a.time_column, a.fs)?;
    let test = read_table(&a.test, &test_cols, &ts)?;
    let sim_path = sim_csv(&a.sim)?;
    let sim = read_table(&sim_path, &sim_cols, &TimeSource::Column(None))?;
    let dur_t = test.time[test.time.len() - 1] - test.time[0];
    let dur_s = sim.time[sim.time.len() - 1] - sim.time[0];
    let shorter = dur_t.min(dur_s);
    let lo = a.from.unwrap_or(f64::NEG_INFINITY);
    let hi = a.to.unwrap_or(f64::INFINITY);
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return Err(input(format!(
            "--from must be before --to (got {lo} .. {hi})"
        )));
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| SimError::io(format!("cannot create {}", a.out.display()), e))?;
    let mut tables = Vec::new();

    let mut reports = Vec::new();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Test versus simulation\n\nTest: `{}`  \nSimulation: `{}`  \nError = (simulation − test)/test · 100 %, signed. Natural frequency: peak of the Welch PSD (Hann, 50 % overlap, constant detrend) in {}–{} Hz, log-parabolic interpolation.\n",
        a.test.display(),
        sim_path.display(),
        band.0,
        band.1
    );
    let mut csv =
        String::from("test_column,sim_column,quantity,unit,test,simulation,error_percent\n");
    for (tc, sc) in test.columns.iter().zip(&sim.columns) {
        if !tc.unit.is_empty() && !sc.unit.is_empty() && tc.unit != sc.unit {
            return Err(input(format!(
                "--map {}={}: units differ: test `{}` is {}, simulation `{}` is {} (convert one, or name the unit in the header)",
                tc.name, sc.name, tc.name, tc.unit, sc.name, sc.unit
            )));
        }
        // Offset: both records on a common uniform grid at the lower rate.
        let (offset, correlation) = if a.no_align {
            (None, None)
        } else {
            let fs_c = test.fs.min(sim.fs);
            let gt = uniform_grid(test.time[0], *test.time.last().unwrap(), fs_c)
                .map_err(|e| input(e.to_string()))?;
            let gs = uniform_grid(sim.time[0], *sim.time.last().unwrap(), fs_c)
                .map_err(|e| input(e.to_string()))?;
            let xt =
                interp_linear(&test.time, &tc.values, &gt).map_err(|e| input(e.to_string()))?;
            let xs = interp_linear(&sim.time, &sc.values, &gs).map_err(|e| input(e.to_string()))?;
            let max_lag = a.max_offset.unwrap_or(shorter / 2.0);
            let d = estimate_delay(&xs, &xt, fs_c, max_lag)
                .map_err(|e| input(format!("offset of `{}` vs `{}`: {e}", tc.name, sc.name)))?;
            // Grids start at each file's first time: add the difference of the starts.
            (Some(d.seconds + (gt[0] - gs[0])), Some(d.correlation))
        };
        // Statistics over the analysed interval (test time base; simulation shifted).
        let wt = Rec::window(&test, tc, lo, hi, 0.0)?;
        let ws = Rec::window(&sim, sc, lo, hi, offset.unwrap_or(0.0))?;
        let segment = a.segment.unwrap_or(wt.duration().min(ws.duration()) / 4.0);
        let st = spectrum(&wt, segment)?;
        let ss = spectrum(&ws, segment)?;
        let rt = record_stats(&wt, &st, band)?;
        let rs = record_stats(&ws, &ss, band)?;
        let interval = [wt.time[0], wt.time[wt.time.len() - 1]];
        let rep = PairReport {
            error_percent: Errors {
                peak: error_percent(rt.peak, rs.peak),
                rms: error_percent(rt.rms, rs.rms),
                natural_frequency: error_percent(rt.natural_frequency, rs.natural_frequency),
            },
            test: rt,
            simulation: rs,
            offset,
            correlation,
            interval,
            segment,
        };
        let table = markdown(&rep);
        md.push_str(&table);
        tables.push(table);
        md.push('\n');
        csv_rows(&rep, &mut csv);

        // Plots.
        let stem = if tc.name == sc.name {
            tc.name.clone()
        } else {
            format!("{}_vs_{}", tc.name, sc.name)
        };
        let stem: String = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let shifted: Vec<f64> = sim.time.iter().map(|t| t + offset.unwrap_or(0.0)).collect();
        let sim_label = match offset {
            Some(d) => format!("simulation ({}, shifted {d:+.3} s)", sc.name),
            None => format!("simulation ({})", sc.name),
        };
        let test_label = format!("test ({})", tc.name);
        let time_plot = a.out.join(format!("{stem}_time.{ext}"));
        tankdyn_plot::overlay_time(
            &time_plot,
            &format!("{}: test vs simulation", tc.name),
            &tc.name,
            &tc.unit,
            &[
                tankdyn_plot::Series {
                    label: &test_label,
                    x: &test.time,
                    y: &tc.values,
                },
                tankdyn_plot::Series {
                    label: &sim_label,
                    x: &shifted,
                    y: &sc.values,
                },
            ],
        )
        .map_err(|e| SimError::run(format!("plotting {}: {e}", time_plot.display())))?;
        let psd_plot = a.out.join(format!("{stem}_psd.{ext}"));
        tankdyn_plot::psd(
            &psd_plot,
            &format!(
                "{}: Welch PSD (natural frequency {:.3} Hz test, {:.3} Hz simulation)",
                tc.name, rep.test.natural_frequency, rep.simulation.natural_frequency
            ),
            &tc.unit,
            &[
                tankdyn_plot::Series {
                    label: &test_label,
                    x: &st.frequency[1..],
                    y: &st.value[1..],
                },
                tankdyn_plot::Series {
                    label: &format!("simulation ({})", sc.name),
                    x: &ss.frequency[1..],
                    y: &ss.value[1..],
                },
            ],
        )
        .map_err(|e| SimError::run(format!("plotting {}: {e}", psd_plot.display())))?;
        reports.push(rep);
    }
    let report = Report {
        test_file: a.test.display().to_string(),
        sim_file: sim_path.display().to_string(),
        band: [band.0, band.1],
        segment: a.segment,
        error_definition: "(simulation - test) / test * 100, signed, percent",
        pairs: reports,
        notes: test.notes.iter().chain(&sim.notes).cloned().collect(),
    };
    let w = |name: &str, text: &str| -> Result<()> {
        let p = a.out.join(name);
        std::fs::write(&p, text)
            .map_err(|e| SimError::io(format!("cannot write {}", p.display()), e))
    };
    w("compare.md", &md)?;
    w("compare.csv", &csv)?;
    crate::results::write_json(&a.out.join("compare.json"), &report)?;
    Ok((report, tables))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_001_table_3_errors_computed_not_copied() {
        // Seed 001, Table 3: the paper prints 5 %, 1 %, 1.3 %; the values give:
        let peak = error_percent(3.7042, 3.892).unwrap();
        let rms = error_percent(0.6395, 0.6959).unwrap();
        let nf = error_percent(1.51, 1.54).unwrap();
        assert!((peak - 5.0699).abs() < 1e-3, "{peak}");
        assert!((rms - 8.8194).abs() < 1e-3, "{rms}");
        assert!((nf - 1.9868).abs() < 1e-3, "{nf}");
        assert_eq!(error_percent(0.0, 1.0), None);
    }
}
