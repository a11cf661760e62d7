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
    /// The shoe-passing excitation of the simulated run the frequencies were checked against
    /// (`None`: not known, see `notes`).
    pub shoe_passing: Option<ShoePassing>,
    /// Natural frequencies that are likely not resonances: on a band edge or on the
    /// shoe-passing frequency (or a harmonic) — [`frequency_warnings`]; omitted when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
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

fn record_stats(
    r: &Rec,
    s: &Spectrum,
    band: (f64, f64),
) -> Result<(RecordStats, tankdyn_signal::stats::Peak)> {
    let st = stats::stats(r.values)
        .map_err(|e| input(format!("{}: column `{}`: {e}", r.path.display(), r.name)))?;
    let pk = find_peak(s, band).map_err(|e| {
        input(format!(
            "{}: column `{}`: natural frequency: {e}",
            r.path.display(),
            r.name
        ))
    })?;
    Ok((
        RecordStats {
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
        },
        pk,
    ))
}

/// The band edge a picked peak lies on, if it does: the peak is the band's first (last) bin
/// and the PSD just outside the band, one bin lower (higher), is at least as high — or there
/// is no bin there. Then the search stopped at the edge on a PSD still rising beyond it, and
/// the "natural frequency" is the edge, not a resonance.
pub fn band_edge(
    s: &Spectrum,
    band: (f64, f64),
    peak: &tankdyn_signal::stats::Peak,
) -> Option<f64> {
    let k = peak.index;
    let inside = |j: usize| s.frequency[j] >= band.0 && s.frequency[j] <= band.1;
    let low_edge = k == 0 || !inside(k - 1);
    let high_edge = k + 1 >= s.frequency.len() || !inside(k + 1);
    let rising = |j: Option<usize>| match j {
        Some(j) if j < s.value.len() => s.value[j] >= s.value[k],
        _ => true,
    };
    if low_edge && rising(k.checked_sub(1)) {
        Some(band.0)
    } else if high_edge && rising(Some(k + 1)) {
        Some(band.1)
    } else {
        None
    }
}

/// The shoe-passing excitation of a run: the track's pitch and the hull's speed over the
/// analysed interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShoePassing {
    /// Shoe pitch (pin to pin) of the vehicle's track [m].
    pub pitch: f64,
    /// Mean, lowest and highest hull speed over the analysed interval [m/s].
    pub speed: f64,
    pub speed_min: f64,
    pub speed_max: f64,
}

impl ShoePassing {
    /// The shoe-passing frequency v̄/p [Hz].
    pub fn frequency(&self) -> f64 {
        self.speed / self.pitch
    }

    /// The harmonic k·v̄/p that `f` lies on, with the tolerance it was held to, if any.
    ///
    /// Rule: `f` is on harmonic k (k = 1, 2, …) when |f − k·v̄/p| ≤ Δf + k·(v_max − v_min)/(2p):
    /// one bin of the spectrum (`df`) plus the spread of the k-th harmonic over the speeds of
    /// the interval. No check when the fundamental is under 2·Δf (the harmonics are not
    /// resolved apart).
    pub fn harmonic(&self, f: f64, df: f64) -> Option<(u32, f64, f64)> {
        let f1 = self.frequency();
        if !(self.pitch > 0.0 && f1.is_finite() && f1 >= 2.0 * df && f.is_finite()) {
            return None;
        }
        let spread = (self.speed_max - self.speed_min).max(0.0) / (2.0 * self.pitch);
        let k = (f / f1).round().max(1.0);
        let tol = df + k * spread;
        ((f - k * f1).abs() <= tol).then_some((k as u32, k * f1, tol))
    }
}

/// The warnings about the natural frequency `f` of `record` picked in `band` from `s`: on a
/// band edge ([`band_edge`]) or on a shoe-passing harmonic ([`ShoePassing::harmonic`]).
pub fn frequency_warnings(
    record: &str,
    s: &Spectrum,
    band: (f64, f64),
    peak: &tankdyn_signal::stats::Peak,
    shoe: Option<&ShoePassing>,
) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(edge) = band_edge(s, band, peak) {
        w.push(format!(
            "{record}: the natural frequency {:.3} Hz lies on the band edge {edge} Hz (the PSD still rises beyond it): not a resonance inside {}–{} Hz; widen --band",
            peak.frequency, band.0, band.1
        ));
    }
    if let Some(sp) = shoe
        && let Some((k, fk, tol)) = sp.harmonic(peak.frequency, peak.resolution)
    {
        w.push(format!(
            "{record}: the natural frequency {:.3} Hz lies on the shoe-passing frequency{} {fk:.3} Hz (±{tol:.3} Hz; speed {:.3} m/s / track pitch {} m): the track's excitation, not a resonance; narrow --band",
            peak.frequency,
            if k == 1 {
                String::new()
            } else {
                format!("'s harmonic {k}")
            },
            sp.speed,
            sp.pitch
        ));
    }
    w
}

/// The shoe-passing excitation of the simulated run in `sim` (a results folder): the track
/// pitch of its vehicle (the scenario of its `summary.json`, reloaded with the run's
/// overrides) and the hull speed `hull.speed` of its `timeseries.csv` from `lo` to `hi`
/// (simulation time). `Err`: why it is not known (a CSV file without a folder, no summary,
/// no `hull.speed`).
fn shoe_passing_of(
    sim: &Path,
    sim_csv: &Path,
    lo: f64,
    hi: f64,
) -> std::result::Result<ShoePassing, String> {
    let dir = if sim.is_dir() {
        sim.to_path_buf()
    } else {
        return Err("the simulation is a CSV file, not a results folder with summary.json".into());
    };
    let sc = crate::results::scenario_of_folder(&dir)?;
    let pitch = sc.vehicle.spec.track.pitch;
    let t = read_table(
        sim_csv,
        &["hull.speed".to_string()],
        &TimeSource::Column(None),
    )
    .map_err(|e| e.to_string())?;
    let v: Vec<f64> = t
        .time
        .iter()
        .zip(&t.columns[0].values)
        .filter(|(t, _)| **t >= lo && **t <= hi)
        .map(|(_, v)| *v)
        .collect();
    if v.is_empty() {
        return Err("no hull.speed sample in the analysed interval".into());
    }
    let st = stats::stats(&v).map_err(|e| e.to_string())?;
    Ok(ShoePassing {
        pitch,
        speed: st.mean,
        speed_min: v.iter().copied().fold(f64::INFINITY, f64::min),
        speed_max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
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
    let mut warnings: Vec<String> = Vec::new();
    let mut shoe: Option<std::result::Result<ShoePassing, String>> = None;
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
        let (rt, pt) = record_stats(&wt, &st, band)?;
        let (rs, ps) = record_stats(&ws, &ss, band)?;
        // the simulated run's shoe passing, over its analysed interval (its own time base)
        let shoe = shoe.get_or_insert_with(|| {
            shoe_passing_of(&a.sim, &sim_path, ws.time[0], ws.time[ws.time.len() - 1])
                .map_err(|e| format!("shoe-passing frequency not checked: {e}"))
        });
        let pair_warnings: Vec<String> = [
            (format!("test `{}`", tc.name), &st, &pt),
            (format!("simulation `{}`", sc.name), &ss, &ps),
        ]
        .iter()
        .flat_map(|(who, s, p)| frequency_warnings(who, s, band, p, shoe.as_ref().ok()))
        .collect();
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
        let mut table = markdown(&rep);
        for w in &pair_warnings {
            let _ = writeln!(table, "\n**Warning:** {w}");
        }
        warnings.extend(pair_warnings);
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
        shoe_passing: shoe.as_ref().and_then(|s| s.as_ref().ok()).copied(),
        warnings,
        notes: test
            .notes
            .iter()
            .chain(&sim.notes)
            .cloned()
            .chain(shoe.and_then(|s| s.err()))
            .collect(),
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

/// Seed 001's Table 3 as a file (`tankdyn compare --table`): the test's figures of one
/// channel — peak, RMS and natural frequency — with their provenance, and optionally another
/// model's figures of the same test (the seed's RecurDyn model). `examples/measured/seed001_table3.toml`.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestTable {
    pub name: String,
    /// The simulation channel the figures are of.
    pub channel: String,
    pub unit: String,
    pub test: TableFigures,
    #[serde(default)]
    pub reference_model: Option<TableFigures>,
}

/// Peak [unit], RMS [unit] and natural frequency [Hz] of one record.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFigures {
    #[serde(default)]
    pub name: Option<String>,
    pub peak: f64,
    pub rms: f64,
    pub natural_frequency: f64,
}

/// What `tankdyn compare --table` compares: the table, the simulation (results folder or CSV)
/// and its column (default: the table's channel), the analysis settings of [`Settings`].
#[derive(Debug, Clone)]
pub struct TableSettings {
    pub table: PathBuf,
    pub sim: PathBuf,
    pub sim_column: Option<String>,
    pub out: PathBuf,
    pub band: (f64, f64),
    /// Welch segment [s]; default a quarter of the analysed record.
    pub segment: Option<f64>,
    pub from: Option<f64>,
    pub to: Option<f64>,
}

/// The simulation's figures against the table's, as written to compare.json.
#[derive(Debug, Clone, Serialize)]
pub struct TableReport {
    pub table_file: String,
    pub sim_file: String,
    pub table: TestTable,
    /// Provenance of each test figure, as the table states it (`test.peak` → status, source).
    pub provenance: std::collections::BTreeMap<String, tankdyn_core::Provenance>,
    pub simulation: RecordStats,
    /// (simulation − test)/test · 100 [%].
    pub error_percent: Errors,
    /// The table's other model against the test, computed the same way.
    pub reference_model_error_percent: Option<Errors>,
    pub band: [f64; 2],
    pub segment: f64,
    pub interval: [f64; 2],
    pub error_definition: &'static str,
    /// The simulated natural frequency on a band edge or the shoe-passing frequency
    /// ([`frequency_warnings`]), as `compare --test` warns; omitted when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Reads a test table: every figure finite and positive, every test figure with a status and
/// a source (value/status/source form).
pub fn read_test_table(
    path: &Path,
) -> Result<(
    TestTable,
    std::collections::BTreeMap<String, tankdyn_core::Provenance>,
)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SimError::io(format!("cannot read {}", path.display()), e))?;
    let doc = tankdyn_spec::Document::load(
        &path.display().to_string(),
        &text,
        &tankdyn_spec::FsResolver,
    )
    .map_err(|e| input(e.to_string()))?;
    let table: TestTable = doc.parse().map_err(|e| input(e.to_string()))?;
    let mut problems = Vec::new();
    for (set, f) in std::iter::once(("test", &table.test))
        .chain(table.reference_model.iter().map(|r| ("reference_model", r)))
    {
        for (k, v) in [
            ("peak", f.peak),
            ("rms", f.rms),
            ("natural_frequency", f.natural_frequency),
        ] {
            let key = format!("{set}.{k}");
            if !(v.is_finite() && v > 0.0) {
                problems.push(format!(
                    "{}: key `{key}` must be a positive number (got {v})",
                    doc.origin(&key)
                ));
            }
            if set == "test" && !doc.provenance.contains_key(&key) {
                problems.push(format!(
                    "{}: key `{key}` needs its provenance: {{ value = …, status = \"FIRM\", source = \"…\" }}",
                    doc.origin(&key)
                ));
            }
        }
    }
    if !problems.is_empty() {
        return Err(input(problems.join("\n")));
    }
    let prov = doc
        .provenance
        .iter()
        .filter(|(k, _)| k.starts_with("test.") || k.starts_with("reference_model."))
        .map(|(k, p)| (k.clone(), p.clone()))
        .collect();
    Ok((table, prov))
}

/// The Markdown table of a table comparison (seed 001, Table 3 layout, with the other model).
pub fn table_markdown(r: &TableReport) -> String {
    let u = format!(" {}", r.table.unit);
    let t = &r.table.test;
    let s = &r.simulation;
    let mut m = String::new();
    let _ = writeln!(m, "### {} — `{}`\n", r.table.name, s.column);
    let other = r.table.reference_model.as_ref();
    let oname = other
        .and_then(|o| o.name.clone())
        .unwrap_or_else(|| "reference model".into());
    if let (Some(o), Some(oe)) = (other, &r.reference_model_error_percent) {
        let _ = writeln!(m, "| Quantity | Test | tankdyn | Error | {oname} | Error |");
        let _ = writeln!(m, "|---|---:|---:|---:|---:|---:|");
        for (q, tv, sv, e, ov, oe, unit) in [
            (
                "Peak",
                t.peak,
                s.peak,
                r.error_percent.peak,
                o.peak,
                oe.peak,
                u.as_str(),
            ),
            (
                "RMS",
                t.rms,
                s.rms,
                r.error_percent.rms,
                o.rms,
                oe.rms,
                u.as_str(),
            ),
            (
                "Natural frequency",
                t.natural_frequency,
                s.natural_frequency,
                r.error_percent.natural_frequency,
                o.natural_frequency,
                oe.natural_frequency,
                " Hz",
            ),
        ] {
            let _ = writeln!(
                m,
                "| {q} | {tv:.4}{unit} | {sv:.4}{unit} | {} | {ov:.4}{unit} | {} |",
                fmt_err(e),
                fmt_err(oe)
            );
        }
    } else {
        let _ = writeln!(m, "| Quantity | Test | tankdyn | Error |");
        let _ = writeln!(m, "|---|---:|---:|---:|");
        for (q, tv, sv, e, unit) in [
            ("Peak", t.peak, s.peak, r.error_percent.peak, u.as_str()),
            ("RMS", t.rms, s.rms, r.error_percent.rms, u.as_str()),
            (
                "Natural frequency",
                t.natural_frequency,
                s.natural_frequency,
                r.error_percent.natural_frequency,
                " Hz",
            ),
        ] {
            let _ = writeln!(
                m,
                "| {q} | {tv:.4}{unit} | {sv:.4}{unit} | {} |",
                fmt_err(e)
            );
        }
    }
    let _ = writeln!(
        m,
        "\nError = (model − test)/test · 100 %, computed (the table's own error column is not read). Simulation interval {:.3} .. {:.3} s, Welch segment {:.3} s (Hann, 50 % overlap), resolution {:.4} Hz, natural frequency = PSD peak in {}–{} Hz.",
        r.interval[0], r.interval[1], r.segment, s.resolution, r.band[0], r.band[1]
    );
    for w in &r.warnings {
        let _ = writeln!(m, "\n**Warning:** {w}");
    }
    m
}

/// Compares a simulation with a test table; writes compare.md, compare.csv and compare.json
/// into `a.out` and returns the report and its Markdown table.
pub fn run_table(a: &TableSettings) -> Result<(TableReport, String)> {
    if let Some(s) = a.segment
        && !(s.is_finite() && s > 0.0)
    {
        return Err(input(format!(
            "--segment must be a positive duration in s (got {s})"
        )));
    }
    let (table, provenance) = read_test_table(&a.table)?;
    let column = a
        .sim_column
        .clone()
        .unwrap_or_else(|| table.channel.clone());
    let sim_path = sim_csv(&a.sim)?;
    let sim = read_table(
        &sim_path,
        std::slice::from_ref(&column),
        &TimeSource::Column(None),
    )?;
    let lo = a.from.unwrap_or(f64::NEG_INFINITY);
    let hi = a.to.unwrap_or(f64::INFINITY);
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return Err(input(format!(
            "--from must be before --to (got {lo} .. {hi})"
        )));
    }
    let sc = &sim.columns[0];
    if !sc.unit.is_empty() && sc.unit != table.unit {
        return Err(input(format!(
            "{}: column `{}` is in {}, the table's figures in {}",
            sim_path.display(),
            sc.name,
            sc.unit,
            table.unit
        )));
    }
    let ws = Rec::window(&sim, sc, lo, hi, 0.0)?;
    let segment = a.segment.unwrap_or(ws.duration() / 4.0);
    let ss = spectrum(&ws, segment)?;
    let (rs, ps) = record_stats(&ws, &ss, a.band)?;
    let shoe = shoe_passing_of(&a.sim, &sim_path, ws.time[0], ws.time[ws.time.len() - 1]).ok();
    let warnings = frequency_warnings(
        &format!("simulation `{}`", sc.name),
        &ss,
        a.band,
        &ps,
        shoe.as_ref(),
    );
    let errors = |f: &TableFigures, m: (f64, f64, f64)| Errors {
        peak: error_percent(f.peak, m.0),
        rms: error_percent(f.rms, m.1),
        natural_frequency: error_percent(f.natural_frequency, m.2),
    };
    let t = &table.test;
    let report = TableReport {
        table_file: a.table.display().to_string(),
        sim_file: sim_path.display().to_string(),
        error_percent: errors(t, (rs.peak, rs.rms, rs.natural_frequency)),
        reference_model_error_percent: table
            .reference_model
            .as_ref()
            .map(|o| errors(t, (o.peak, o.rms, o.natural_frequency))),
        interval: [ws.time[0], ws.time[ws.time.len() - 1]],
        simulation: rs,
        provenance,
        band: [a.band.0, a.band.1],
        segment,
        error_definition: "(model - test) / test * 100, signed, percent",
        table: table.clone(),
        warnings,
    };
    std::fs::create_dir_all(&a.out)
        .map_err(|e| SimError::io(format!("cannot create {}", a.out.display()), e))?;
    let md = table_markdown(&report);
    let mut csv = String::from("model,quantity,unit,test,value,error_percent\n");
    let mut row = |model: &str, q: &str, u: &str, tv: f64, v: f64, e: Option<f64>| {
        let _ = writeln!(
            csv,
            "{model},{q},{u},{tv:e},{v:e},{}",
            e.map_or(String::new(), |x| format!("{x:e}"))
        );
    };
    let s = &report.simulation;
    let e = &report.error_percent;
    row("tankdyn", "peak", &table.unit, t.peak, s.peak, e.peak);
    row("tankdyn", "rms", &table.unit, t.rms, s.rms, e.rms);
    row(
        "tankdyn",
        "natural_frequency",
        "Hz",
        t.natural_frequency,
        s.natural_frequency,
        e.natural_frequency,
    );
    if let (Some(o), Some(oe)) = (
        &table.reference_model,
        &report.reference_model_error_percent,
    ) {
        let n = o
            .name
            .clone()
            .unwrap_or_else(|| "reference_model".into())
            .replace(',', ";");
        row(&n, "peak", &table.unit, t.peak, o.peak, oe.peak);
        row(&n, "rms", &table.unit, t.rms, o.rms, oe.rms);
        row(
            &n,
            "natural_frequency",
            "Hz",
            t.natural_frequency,
            o.natural_frequency,
            oe.natural_frequency,
        );
    }
    let w = |name: &str, text: &str| -> Result<()> {
        let p = a.out.join(name);
        std::fs::write(&p, text)
            .map_err(|e| SimError::io(format!("cannot write {}", p.display()), e))
    };
    w("compare.md", &md)?;
    w("compare.csv", &csv)?;
    crate::results::write_json(&a.out.join("compare.json"), &report)?;
    Ok((report, md))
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

    /// A PSD on a 0.125 Hz grid to 20 Hz with `value(f)`.
    fn spectrum(value: impl Fn(f64) -> f64) -> Spectrum {
        let frequency: Vec<f64> = (0..=160).map(|k| k as f64 * 0.125).collect();
        Spectrum {
            value: frequency.iter().map(|&f| value(f)).collect(),
            frequency,
            fs: 40.0,
            scaling: tankdyn_signal::spectral::Scaling::Density,
            resolved: tankdyn_signal::spectral::Resolved {
                nperseg: 320,
                noverlap: 160,
                nfft: 320,
                segments: 7,
            },
        }
    }

    #[test]
    fn a_peak_on_the_band_edge_is_flagged_and_a_resonance_is_not() {
        let band = (0.5, 10.0);
        // a PSD falling with frequency: the largest bin in the band is its first, 0.5 Hz
        let falling = spectrum(|f| 1.0 / (0.01 + f * f));
        let pk = find_peak(&falling, band).unwrap();
        assert_eq!(pk.bin_frequency, 0.5);
        assert_eq!(band_edge(&falling, band, &pk), Some(0.5));
        let w = frequency_warnings("test `az`", &falling, band, &pk, None);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("band edge 0.5 Hz"), "{w:?}");
        // rising to the top of the band: the high edge
        let rising = spectrum(|f| f * f);
        let pk = find_peak(&rising, band).unwrap();
        assert_eq!(band_edge(&rising, band, &pk), Some(10.0));
        // a resonance at 1.5 Hz: no warning
        let mode =
            spectrum(|f| 1.0 / ((1.0 - (f / 1.5).powi(2)).powi(2) + (0.5 * f / 1.5).powi(2)));
        let pk = find_peak(&mode, band).unwrap();
        assert!((pk.frequency - 1.5).abs() < 0.2, "{}", pk.frequency);
        assert_eq!(band_edge(&mode, band, &pk), None);
        assert!(frequency_warnings("x", &mode, band, &pk, None).is_empty());
        // a peak in the first bin that is a true maximum (the bin below is lower) is kept
        let at_edge = spectrum(|f| 1.0 / (1e-3 + (f - 0.5).powi(2)));
        let pk = find_peak(&at_edge, band).unwrap();
        assert_eq!(pk.bin_frequency, 0.5);
        assert_eq!(band_edge(&at_edge, band, &pk), None);
    }

    #[test]
    fn a_peak_on_the_shoe_passing_frequency_is_flagged() {
        // the multibody T-72 on the platform at 1 m/s: 0.137 m pitch, 7.30 Hz
        let sp = ShoePassing {
            pitch: 0.137,
            speed: 1.0,
            speed_min: 0.98,
            speed_max: 1.02,
        };
        let f1 = 1.0 / 0.137;
        let df = 0.125;
        let (k, fk, tol) = sp.harmonic(7.2, df).unwrap();
        assert_eq!(k, 1);
        assert!((fk - f1).abs() < 1e-12);
        assert!((tol - (0.125 + 0.04 / 0.274)).abs() < 1e-12, "{tol}");
        assert_eq!(sp.harmonic(2.0 * f1 + 0.2, df).map(|h| h.0), Some(2));
        assert_eq!(sp.harmonic(1.51, df), None);
        assert_eq!(sp.harmonic(f1 + 0.3, df), None);
        // at a walking pace the harmonics are closer than two bins: no check
        let slow = ShoePassing {
            speed: 0.03,
            speed_min: 0.03,
            speed_max: 0.03,
            ..sp
        };
        assert_eq!(slow.harmonic(0.219, df), None);
        let shoe_peak = spectrum(|f| 1.0 / (1e-2 + (f - 7.25).powi(2)));
        let pk = find_peak(&shoe_peak, (0.5, 10.0)).unwrap();
        let w = frequency_warnings("simulation `az`", &shoe_peak, (0.5, 10.0), &pk, Some(&sp));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("shoe-passing frequency 7.299 Hz"), "{w:?}");
    }
}
