//! The reader of time tables that `psd`, `compare` and `plot` share ([`read_table`]): a
//! header row, a time column (or a sample rate), unit suffixes in headers converted to SI,
//! located errors; and the Welch parameters of the command-line options.

use std::path::{Path, PathBuf};

use tankdyn_signal::resample;
use tankdyn_signal::spectral::{Detrend, Scaling, WelchParams, auto_nperseg};
use tankdyn_signal::window::Window;

use crate::error::{Result, SimError};

/// One column read from a CSV file, in SI units.
#[derive(Debug, Clone)]
pub struct Column {
    /// Header without the unit suffix.
    pub name: String,
    /// SI unit after conversion (or the unit as written when not recognised; empty if none).
    pub unit: String,
    pub values: Vec<f64>,
}

/// Uniformly sampled columns of one file.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    /// Sample times [s], uniform with rate `fs`.
    pub time: Vec<f64>,
    pub fs: f64,
    pub columns: Vec<Column>,
}

/// Where sample times come from.
#[derive(Debug, Clone)]
pub enum TimeSource {
    /// A named column, or `None`: a column called `time` or `t`.
    Column(Option<String>),
    /// A sample rate [Hz], t = k/fs.
    Rate(f64),
}

impl TimeSource {
    pub fn from_args(time_column: &Option<String>, fs: Option<f64>) -> Result<TimeSource> {
        match (time_column, fs) {
            (Some(_), Some(_)) => Err(SimError::input("give either --time-column or --fs, not both")),
            (_, Some(fs)) => {
                if !(fs.is_finite() && fs > 0.0) {
                    return Err(SimError::input(format!(
                        "--fs must be a positive sample rate in Hz (got {fs})"
                    )));
                }
                Ok(TimeSource::Rate(fs))
            }
            (c, None) => Ok(TimeSource::Column(c.clone())),
        }
    }
}

/// Splits a header into name and unit: `az [m/s^2]` and `az (m/s2)` → (`az`, `m/s^2`).
pub fn split_header(h: &str) -> (String, Option<String>) {
    let h = h.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if h.ends_with(close)
            && let Some(i) = h.rfind(open)
        {
            let name = h[..i].trim();
            let unit = h[i + 1..h.len() - 1].trim();
            if !name.is_empty() {
                return (name.to_string(), Some(unit.to_string()));
            }
        }
    }
    (h.to_string(), None)
}

/// Factor to SI and the SI unit for a unit suffix; `None` when not recognised.
pub fn unit_to_si(unit: &str) -> Option<(f64, &'static str)> {
    let u: String = unit.chars().filter(|c| !c.is_whitespace()).collect();
    let deg = std::f64::consts::PI / 180.0;
    Some(match u.as_str() {
        "m/s^2" | "m/s2" | "m/s²" | "ms^-2" | "m·s^-2" => (1.0, "m/s^2"),
        "g" => (tankdyn_core::STANDARD_GRAVITY, "m/s^2"),
        "mm/s^2" | "mm/s2" | "mm/s²" => (1e-3, "m/s^2"),
        "ft/s^2" | "ft/s2" | "ft/s²" => (0.3048, "m/s^2"),
        "m/s" => (1.0, "m/s"),
        "km/h" => (1.0 / 3.6, "m/s"),
        "m" => (1.0, "m"),
        "mm" => (1e-3, "m"),
        "rad" => (1.0, "rad"),
        "deg" | "°" => (deg, "rad"),
        "rad/s" => (1.0, "rad/s"),
        "deg/s" | "°/s" => (deg, "rad/s"),
        "rad/s^2" | "rad/s2" => (1.0, "rad/s^2"),
        "deg/s^2" | "deg/s2" => (deg, "rad/s^2"),
        "s" => (1.0, "s"),
        "ms" => (1e-3, "s"),
        "N" => (1.0, "N"),
        "kN" => (1e3, "N"),
        "Nm" | "N·m" | "N*m" => (1.0, "N·m"),
        "Hz" => (1.0, "Hz"),
        "rpm" => (2.0 * std::f64::consts::PI / 60.0, "rad/s"),
        "" | "-" | "1" => (1.0, ""),
        _ => return None,
    })
}

/// Reads the columns `names` and the time base of a CSV file.
///
/// Rules: one header row; `#` starts a comment line; fields are trimmed; columns are matched
/// by the header without its unit suffix (or the full header); recognised units are converted
/// to SI; every value must be a finite number; time must be strictly increasing. Slightly
/// irregular sampling (step varying by more than 0.1 %) is resampled linearly onto a uniform
/// grid at the rate of the median step (a note is printed), unless every time stamp lies within a quarter
/// step of the uniform grid (time printed with few digits), which is treated as uniform.
/// Errors name the file, column and line.
pub fn read_table(
    path: &Path,
    names: &[String],
    time: &TimeSource,
) -> Result<Table> {
    let file = std::fs::File::open(path)
        .map_err(|e| SimError::input(format!("cannot open {}: {e}", path.display())))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(std::io::BufReader::with_capacity(1 << 20, file));
    let headers = rdr
        .headers()
        .map_err(|e| {
            SimError::input(format!(
                "{}: cannot read the header row: {e}",
                path.display()
            ))
        })?
        .clone();
    if headers.is_empty() || headers.iter().all(|h| h.is_empty()) {
        return Err(SimError::input(format!(
            "{}: the file is empty or has no header row",
            path.display()
        )));
    }
    let parsed: Vec<(String, Option<String>)> = headers.iter().map(split_header).collect();
    let list = || headers.iter().collect::<Vec<_>>().join(", ");
    let find = |want: &str| -> Result<usize> {
        let hits: Vec<usize> = (0..headers.len())
            .filter(|&i| headers.get(i) == Some(want) || parsed[i].0 == want)
            .collect();
        match hits.as_slice() {
            [i] => Ok(*i),
            [] => Err(SimError::input(format!(
                "{}: no column `{want}` (columns: {})",
                path.display(),
                list()
            ))),
            _ => Err(SimError::input(format!(
                "{}: column name `{want}` is ambiguous (matches {} columns)",
                path.display(),
                hits.len()
            ))),
        }
    };
    let time_idx = match time {
        TimeSource::Rate(_) => None,
        TimeSource::Column(Some(name)) => Some(find(name)?),
        TimeSource::Column(None) => {
            let hits: Vec<usize> = (0..parsed.len())
                .filter(|&i| matches!(parsed[i].0.to_ascii_lowercase().as_str(), "time" | "t"))
                .collect();
            match hits.as_slice() {
                [i] => Some(*i),
                [] => {
                    return Err(SimError::input(format!(
                        "{}: no time column (`time` or `t`); name one with --time-column or give the sample rate with --fs (columns: {})",
                        path.display(),
                        list()
                    )));
                }
                _ => {
                    return Err(SimError::input(format!(
                        "{}: several columns look like time; choose one with --time-column",
                        path.display()
                    )));
                }
            }
        }
    };
    let idx: Vec<usize> = names
        .iter()
        .map(|n| find(n))
        .collect::<Result<_>>()?;
    let factor_of = |i: usize, what: &str| -> (f64, String) {
        match &parsed[i].1 {
            None => (1.0, String::new()),
            Some(u) => match unit_to_si(u) {
                Some((f, si)) => (f, si.to_string()),
                None => {
                    eprintln!(
                        "note: {}: unit `{u}` of {what} `{}` not recognised; values used as they are",
                        path.display(),
                        parsed[i].0
                    );
                    (1.0, u.clone())
                }
            },
        }
    };
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); idx.len()];
    let mut t: Vec<f64> = Vec::new();
    let t_factor = match time_idx {
        Some(i) => {
            let (f, u) = factor_of(i, "time column");
            if !(u == "s" || u.is_empty()) {
                return Err(SimError::input(format!(
                    "{}: time column `{}` has unit `{u}`; expected s or ms",
                    path.display(),
                    parsed[i].0
                )));
            }
            f
        }
        None => 1.0,
    };
    let mut rec = csv::StringRecord::new();
    let parse = |s: &str, col: usize, line: u64| -> Result<f64> {
        let name = headers.get(col).unwrap_or("?");
        if s.is_empty() {
            return Err(SimError::input(format!(
                "{}: line {line}, column `{name}`: empty value (gaps are not allowed; fill or cut the record)",
                path.display()
            )));
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(SimError::input(format!(
                "{}: line {line}, column `{name}`: value {v} is not finite (NaN gaps are not allowed)",
                path.display()
            ))),
            Err(_) => Err(SimError::input(format!(
                "{}: line {line}, column `{name}`: `{s}` is not a number",
                path.display()
            ))),
        }
    };
    loop {
        match rdr.read_record(&mut rec) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map(|p| p.line()).unwrap_or(0);
                return Err(SimError::input(format!("{}: line {line}: {e}", path.display())));
            }
        }
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        if let Some(ti) = time_idx {
            let v = parse(rec.get(ti).unwrap_or(""), ti, line)? * t_factor;
            if let Some(&prev) = t.last()
                && v <= prev
            {
                return Err(SimError::input(format!(
                    "{}: line {line}, column `{}`: time {v} s is not after the previous row's {prev} s (time must be strictly increasing)",
                    path.display(),
                    headers.get(ti).unwrap_or("?")
                )));
            }
            t.push(v);
        }
        for (c, &i) in idx.iter().enumerate() {
            cols[c].push(parse(rec.get(i).unwrap_or(""), i, line)?);
        }
    }
    let n = cols.first().map_or(t.len(), |c| c.len());
    if n < 2 {
        return Err(SimError::input(format!(
            "{}: needs at least 2 data rows (got {n})",
            path.display()
        )));
    }
    let columns: Vec<Column> = idx
        .iter()
        .zip(cols)
        .map(|(&i, mut v)| {
            let (f, unit) = factor_of(i, "column");
            if f != 1.0 {
                v.iter_mut().for_each(|x| *x *= f);
            }
            Column {
                name: parsed[i].0.clone(),
                unit,
                values: v,
            }
        })
        .collect();
    let (time, fs, columns) = match time {
        TimeSource::Rate(fs) => ((0..n).map(|k| k as f64 / fs).collect(), *fs, columns),
        TimeSource::Column(_) => {
            let tb =
                resample::time_base(&t).map_err(|e| SimError::input(format!("{}: {e}", path.display())))?;
            // Largest distance of a time stamp from the uniform grid, in steps: printed time
            // stamps rounded to a few digits stay within half a step and are treated as uniform.
            let dt = 1.0 / tb.fs;
            let grid_dev = t
                .iter()
                .enumerate()
                .map(|(k, x)| (x - (tb.start + k as f64 * dt)).abs() / dt)
                .fold(0.0, f64::max);
            if tb.jitter > 1e-3 && grid_dev <= 0.25 {
                eprintln!(
                    "note: {}: time stamps deviate from a uniform {:.6} Hz grid by at most {:.3} steps (rounding); treated as uniform",
                    path.display(),
                    tb.fs,
                    grid_dev
                );
            }
            if tb.jitter > 1e-3 && grid_dev > 0.25 {
                // Resample at the median step's rate (robust to gaps and drop-outs).
                let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
                steps.sort_by(f64::total_cmp);
                let fs_med = 1.0 / steps[steps.len() / 2];
                eprintln!(
                    "note: {}: sampling is not uniform (step varies by {:.2} %, time stamps up to {:.2} steps off a uniform grid); resampled linearly at the median step's rate {:.6} Hz",
                    path.display(),
                    tb.jitter * 100.0,
                    grid_dev,
                    fs_med
                );
                let grid = resample::uniform_grid(tb.start, tb.end, fs_med)
                    .map_err(|e| SimError::input(e.to_string()))?;
                let cols = columns
                    .into_iter()
                    .map(|c| {
                        let v = resample::interp_linear(&t, &c.values, &grid)
                            .expect("checked time base");
                        Column { values: v, ..c }
                    })
                    .collect();
                (grid, fs_med, cols)
            } else {
                (t, tb.fs, columns)
            }
        }
    };
    Ok(Table {
        path: path.to_path_buf(),
        time,
        fs,
        columns,
    })
}

/// The Welch parameters of the command-line options, for a signal of `n` samples.
pub fn welch_params(
    n: usize,
    nperseg: Option<usize>,
    overlap: f64,
    nfft: Option<usize>,
    window: &str,
    detrend: &str,
    scaling: &str,
) -> Result<WelchParams> {
    let window = Window::parse(window).ok_or_else(|| {
        SimError::input(format!(
            "unknown --window `{window}` (use hann, hamming, blackman or boxcar)"
        ))
    })?;
    let detrend = Detrend::parse(detrend).ok_or_else(|| {
        SimError::input(format!(
            "unknown --detrend `{detrend}` (use none, constant or linear)"
        ))
    })?;
    let scaling = Scaling::parse(scaling).ok_or_else(|| {
        SimError::input(format!(
            "unknown --scaling `{scaling}` (use density or spectrum)"
        ))
    })?;
    if !(overlap.is_finite() && (0.0..1.0).contains(&overlap)) {
        return Err(SimError::input(format!(
            "--overlap must satisfy 0 <= F < 1 (got {overlap})"
        )));
    }
    let nperseg = nperseg.unwrap_or_else(|| auto_nperseg(n));
    if nperseg < 2 {
        return Err(SimError::input(format!(
            "--nperseg must be at least 2 (got {nperseg})"
        )));
    }
    let nperseg = nperseg.min(n);
    let noverlap = ((overlap * nperseg as f64).floor() as usize).min(nperseg - 1);
    if let Some(nf) = nfft
        && nf < nperseg
    {
        return Err(SimError::input(format!(
            "--nfft must be >= nperseg = {nperseg} (got {nf})"
        )));
    }
    Ok(WelchParams {
        window,
        nperseg: Some(nperseg),
        noverlap: Some(noverlap),
        nfft,
        detrend,
        scaling,
        ..WelchParams::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_and_units() {
        assert_eq!(
            split_header("az [m/s^2]"),
            ("az".into(), Some("m/s^2".into()))
        );
        assert_eq!(
            split_header(" az (m/s2) "),
            ("az".into(), Some("m/s2".into()))
        );
        assert_eq!(split_header("t_s"), ("t_s".into(), None));
        assert_eq!(split_header("[x]"), ("[x]".into(), None));
        assert_eq!(unit_to_si("g").unwrap().1, "m/s^2");
        assert_eq!(unit_to_si("m/s2").unwrap(), (1.0, "m/s^2"));
        assert!(unit_to_si("furlong").is_none());
    }
}
