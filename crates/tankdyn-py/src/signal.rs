//! `tankdyn-signal` for Python: Welch PSD, CSD and coherence (SciPy's conventions), ISO 2631-1
//! ride comfort and frequency weighting. Arguments arrive already normalised by the Python
//! wrappers in `tankdyn/signal.py` (1-D float64 arrays, names as strings); every computation
//! runs with the GIL released.

use numpy::{Complex64, IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tankdyn_signal::{Average, Detrend, Scaling, WelchParams, Window, comfort};

use crate::errors::{ProblemFields, input_error, signal_error};

type Array<'py> = Bound<'py, PyArray1<f64>>;

/// A non-negative sample count from a Python int (`None` stays `None`).
fn count(py: Python<'_>, name: &str, v: Option<i64>, min: i64) -> PyResult<Option<usize>> {
    match v {
        None => Ok(None),
        Some(n) if n >= min => Ok(Some(n as usize)),
        Some(n) => Err(input_error(
            py,
            vec![ProblemFields::argument(
                name,
                format!("must be an integer >= {min} (got {n})"),
            )],
        )),
    }
}

/// The Welch parameters from SciPy-style names.
#[allow(clippy::too_many_arguments)]
fn params(
    py: Python<'_>,
    window: &str,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    detrend: &str,
    scaling: &str,
    average: &str,
) -> PyResult<WelchParams> {
    let bad = |key: &str, rule: String| input_error(py, vec![ProblemFields::argument(key, rule)]);
    let window = Window::parse(window).ok_or_else(|| {
        bad(
            "window",
            format!(
                "must be one of {} (got {window:?}); other SciPy windows, tuples and arrays are not supported",
                Window::ALL.map(|w| format!("'{}'", w.name())).join(", ")
            ),
        )
    })?;
    let detrend = Detrend::parse(detrend).ok_or_else(|| {
        bad(
            "detrend",
            format!("must be 'constant', 'linear' or False (got {detrend:?}); a callable is not supported"),
        )
    })?;
    let scaling = Scaling::parse(scaling).ok_or_else(|| {
        bad(
            "scaling",
            format!("must be 'density' or 'spectrum' (got {scaling:?})"),
        )
    })?;
    let average = match average {
        "mean" => Average::Mean,
        "median" => Average::Median,
        other => {
            return Err(bad(
                "average",
                format!("must be 'mean' or 'median' (got {other:?})"),
            ));
        }
    };
    Ok(WelchParams {
        window,
        nperseg: count(py, "nperseg", nperseg, 1)?,
        noverlap: count(py, "noverlap", noverlap, 0)?,
        nfft: count(py, "nfft", nfft, 1)?,
        detrend,
        scaling,
        average,
    })
}

/// Welch PSD: `(f [Hz], Pxx [unit²/Hz or unit²])`, as `scipy.signal.welch`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn welch<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    detrend: &str,
    scaling: &str,
    average: &str,
) -> PyResult<(Array<'py>, Array<'py>)> {
    let p = params(
        py, window, nperseg, noverlap, nfft, detrend, scaling, average,
    )?;
    // A copy, so that no other Python thread can write the samples while the GIL is released.
    let x = x.as_array().to_vec();
    let s = py
        .detach(|| tankdyn_signal::welch(&x, fs, &p))
        .map_err(|e| signal_error(py, &e, &[("x", &x)]))?;
    Ok((s.frequency.into_pyarray(py), s.value.into_pyarray(py)))
}

/// Cross-spectral density: `(f [Hz], Pxy complex)`, as `scipy.signal.csd`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn csd<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    detrend: &str,
    scaling: &str,
    average: &str,
) -> PyResult<(Array<'py>, Bound<'py, PyArray1<Complex64>>)> {
    let p = params(
        py, window, nperseg, noverlap, nfft, detrend, scaling, average,
    )?;
    let x = x.as_array().to_vec();
    let y = y.as_array().to_vec();
    let s = py
        .detach(|| tankdyn_signal::csd(&x, &y, fs, &p))
        .map_err(|e| signal_error(py, &e, &[("x", &x), ("y", &y)]))?;
    let value: Vec<Complex64> = s.value.iter().map(|c| Complex64::new(c.re, c.im)).collect();
    Ok((s.frequency.into_pyarray(py), value.into_pyarray(py)))
}

/// Magnitude-squared coherence: `(f [Hz], Cxy [-])`, as `scipy.signal.coherence`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn coherence<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    detrend: &str,
) -> PyResult<(Array<'py>, Array<'py>)> {
    let p = params(
        py, window, nperseg, noverlap, nfft, detrend, "density", "mean",
    )?;
    let x = x.as_array().to_vec();
    let y = y.as_array().to_vec();
    let (f, c) = py
        .detach(|| tankdyn_signal::coherence(&x, &y, fs, &p))
        .map_err(|e| signal_error(py, &e, &[("x", &x), ("y", &y)]))?;
    Ok((f.into_pyarray(py), c.into_pyarray(py)))
}

fn weighting(py: Python<'_>, name: &str) -> PyResult<comfort::Weighting> {
    match name.to_ascii_lowercase().as_str() {
        "wk" => Ok(comfort::Weighting::Wk),
        "wd" => Ok(comfort::Weighting::Wd),
        "wf" => Ok(comfort::Weighting::Wf),
        _ => Err(input_error(
            py,
            vec![ProblemFields::argument(
                "weighting",
                format!("must be 'Wk', 'Wd' or 'Wf' (got {name:?})"),
            )],
        )),
    }
}

/// The ISO 2631-1 frequency-weighted acceleration a_w(t) [m/s²] (causal, from rest).
#[pyfunction]
pub fn weighted<'py>(
    py: Python<'py>,
    a: PyReadonlyArray1<'py, f64>,
    fs: f64,
    weighting_name: &str,
) -> PyResult<Array<'py>> {
    let w = weighting(py, weighting_name)?;
    let a = a.as_array().to_vec();
    let aw = py
        .detach(|| comfort::weighted(&a, fs, w))
        .map_err(|e| signal_error(py, &e, &[("a", &a)]))?;
    Ok(aw.into_pyarray(py))
}

/// The ride-comfort figures of a vertical acceleration (`ComfortReport`) as a dict.
#[pyfunction]
pub fn ride_comfort<'py>(
    py: Python<'py>,
    az: PyReadonlyArray1<'py, f64>,
    fs: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let az = az.as_array().to_vec();
    let r = py
        .detach(|| tankdyn_signal::comfort_metrics(&az, fs))
        .map_err(|e| signal_error(py, &e, &[("az", &az)]))?;
    let d = PyDict::new(py);
    d.set_item("fs", r.fs)?;
    d.set_item("duration", r.duration)?;
    d.set_item("rms", r.rms)?;
    d.set_item("peak", r.peak)?;
    d.set_item("weighted_rms_wk", r.weighted_rms_wk)?;
    d.set_item("vdv_wk", r.vdv_wk)?;
    d.set_item("crest_factor_wk", r.crest_factor_wk)?;
    d.set_item("wk_band_limit_omitted", r.wk_band_limit_omitted)?;
    d.set_item("absorbed_power_w", r.absorbed_power_w)?;
    d.set_item(
        "absorbed_power_exceeds_limit",
        r.absorbed_power_exceeds_limit,
    )?;
    d.set_item("shock_peak_g", r.shock_peak_g)?;
    d.set_item("shock_exceeds_limit", r.shock_exceeds_limit)?;
    d.set_item("notes", r.notes)?;
    Ok(d)
}
