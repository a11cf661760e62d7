//! The time tables that `psd`, `compare` and `plot` read ([`read_table`]): the project's
//! table reader ([`tankdyn_core::table`]: header units converted to SI, located errors, a
//! size budget) with a time column or a sample rate, put on a uniform time base
//! ([`tankdyn_signal::resample::to_uniform`]); and the Welch parameters of the command-line
//! options.

use std::path::{Path, PathBuf};

use tankdyn_core::table::{self, ColumnSpec, DEFAULT_MAX_BYTES, Pick, TableErrorKind, TableSpec};
use tankdyn_signal::resample::{Sampling, to_uniform};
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
    /// What the user should know: a unit not known (values used as written), time stamps
    /// rounded or resampled.
    pub notes: Vec<String>,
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
            (Some(_), Some(_)) => Err(SimError::input(
                "give either --time-column or --fs, not both",
            )),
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

/// Reads the columns `names` and the time base of a CSV file.
///
/// Rules: those of [`tankdyn_core::table`] (header row, `#` comments, `,` `;` or blanks,
/// columns by the header without its unit or the full header, known units converted to SI
/// and an unknown one kept with a note, every value a finite number, time in a time unit and
/// strictly increasing, 2 rows at least, at most 1 GiB). Sampling that is not uniform is
/// handled by [`to_uniform`] (a note says so). Errors name the file, line, column and rule.
pub fn read_table(path: &Path, names: &[String], time: &TimeSource) -> Result<Table> {
    // A FIFO or a device (`/dev/zero`) would block or never end.
    tankdyn_spec::check_regular_file(path, DEFAULT_MAX_BYTES)
        .map_err(|e| SimError::input(e.to_string()))?;
    let file = std::fs::File::open(path)
        .map_err(|e| SimError::input(format!("cannot open {}: {e}", path.display())))?;
    let key = match time {
        TimeSource::Rate(_) => None,
        TimeSource::Column(Some(n)) => Some(ColumnSpec::new(n.as_str()).si("s")),
        TimeSource::Column(None) => {
            Some(ColumnSpec::new(Pick::AnyOf(vec!["time".into(), "t".into()])).si("s"))
        }
    };
    let spec = TableSpec {
        key,
        columns: names.iter().map(|n| ColumnSpec::new(n.as_str())).collect(),
        min_rows: 2,
        max_bytes: DEFAULT_MAX_BYTES,
    };
    let name = path.display().to_string();
    let t = table::read(std::io::BufReader::new(file), &name, &spec).map_err(|e| {
        let time_col =
            matches!(time, TimeSource::Column(None)) && e.column.as_deref() == Some("time` or `t");
        let hint = match e.kind {
            TableErrorKind::MissingColumn if time_col => {
                "; name the time column with --time-column or give the sample rate with --fs"
            }
            TableErrorKind::Ambiguous if time_col => "; choose one with --time-column",
            _ => "",
        };
        SimError::input(format!("{e}{hint}"))
    })?;
    let mut notes = t.notes;
    let (meta, values): (Vec<(String, String)>, Vec<Vec<f64>>) = t
        .columns
        .into_iter()
        .map(|c| ((c.name, c.unit), c.values))
        .unzip();
    let (time, fs, values) = match (time, t.key) {
        (TimeSource::Rate(fs), _) => {
            let n = t.lines.len();
            ((0..n).map(|k| k as f64 / fs).collect(), *fs, values)
        }
        (TimeSource::Column(_), Some(k)) => {
            let u = to_uniform(k.values, values)
                .map_err(|e| SimError::input(format!("{name}: column `{}`: {e}", k.name)))?;
            if u.sampling != Sampling::Uniform {
                notes.push(format!("{name}: {} ({:.6} Hz)", u.sampling, u.fs));
            }
            (u.time, u.fs, u.columns)
        }
        (TimeSource::Column(_), None) => unreachable!("a time column was asked for"),
    };
    Ok(Table {
        path: path.to_path_buf(),
        time,
        fs,
        columns: meta
            .into_iter()
            .zip(values)
            .map(|((name, unit), values)| Column { name, unit, values })
            .collect(),
        notes,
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

    fn file(name: &str, text: &str) -> PathBuf {
        let d = std::env::temp_dir().join("tankdyn_sim_table_test");
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Header units are converted, the time column is found as `time` or `t`, a rate replaces
    /// it, and the errors keep file, line and column (with a hint for the time column).
    #[test]
    fn time_tables_with_units_rates_and_located_errors() {
        let p = file(
            "a.csv",
            "# rig\nt [ms],az [g],x [furlong]\n0,1,5\n10,0,6\n20,-1,7\n",
        );
        let names = vec!["az".to_string(), "x".to_string()];
        let t = read_table(&p, &names, &TimeSource::Column(None)).unwrap();
        assert_eq!(t.time, vec![0.0, 0.01, 0.02]);
        assert!((t.fs - 100.0).abs() < 1e-9);
        assert_eq!(
            (t.columns[0].name.as_str(), t.columns[0].unit.as_str()),
            ("az", "m/s^2")
        );
        assert_eq!(t.columns[0].values[0], tankdyn_core::STANDARD_GRAVITY);
        assert_eq!(t.columns[1].unit, "furlong");
        assert!(t.notes[0].contains("`furlong` not known"), "{:?}", t.notes);
        let r = read_table(&p, &names, &TimeSource::Rate(50.0)).unwrap();
        assert_eq!(r.time, vec![0.0, 0.02, 0.04]);
        let e = read_table(&p, &["ax".into()], &TimeSource::Column(None)).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("a.csv: line 2, column `ax`: missing column (the header has: t, az, x)"),
            "{e}"
        );
        let p = file("b.csv", "s,az\n0,1\n1,2\n");
        let e = read_table(&p, &["az".into()], &TimeSource::Column(None)).unwrap_err();
        assert!(e.is_bad_input());
        assert!(
            e.to_string()
                .contains("--time-column or give the sample rate with --fs"),
            "{e}"
        );
        let p = file("c.csv", "t,az\n0,1\n0,2\n");
        let e = read_table(&p, &["az".into()], &TimeSource::Column(None)).unwrap_err();
        assert!(
            e.to_string()
                .contains("c.csv: line 3, column `t`: must increase strictly"),
            "{e}"
        );
        let p = file("d.csv", "t [m],az\n0,1\n1,2\n");
        let e = read_table(&p, &["az".into()], &TimeSource::Column(None)).unwrap_err();
        assert!(e.to_string().contains("a time [s] is needed"), "{e}");
    }
}
