//! `tankdyn_sim::compare` (the work of `tankdyn compare`) for `tankdyn.compare`
//! (python/tankdyn/analysis.py): measured against simulated channels, with the report as
//! plain Python values and the files of the command written into `out`.

use std::path::PathBuf;

use pyo3::prelude::*;
use tankdyn_sim::compare::{self as lib, Settings};

use crate::conv::to_py;
use crate::errors::sim_error;

/// Compares every `(test column, simulation column)` pair of `map`, writes compare.md,
/// compare.csv, compare.json and the plots into `out` (GIL released) and returns
/// `(report, markdown tables)`: the report as compare.json holds it. The arguments are those
/// of `tankdyn compare`, checked by the Python wrapper first (`band`, `map`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (test, sim, map, out, time_column, fs, band, segment, max_offset, no_align,
                    start, stop, plot_format))]
pub fn compare<'py>(
    py: Python<'py>,
    test: PathBuf,
    sim: PathBuf,
    map: Vec<(String, String)>,
    out: PathBuf,
    time_column: Option<String>,
    fs: Option<f64>,
    band: (f64, f64),
    segment: Option<f64>,
    max_offset: Option<f64>,
    no_align: bool,
    start: Option<f64>,
    stop: Option<f64>,
    plot_format: String,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let settings = Settings {
        test,
        sim,
        map,
        out,
        time_column,
        fs,
        band,
        segment,
        max_offset,
        no_align,
        from: start,
        to: stop,
        plot_format,
    };
    let (report, tables) = py
        .detach(|| lib::run(&settings))
        .map_err(|e| sim_error(py, &e, None))?;
    Ok((to_py(py, &report)?, tables))
}
