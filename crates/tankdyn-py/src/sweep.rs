//! `tankdyn_sim::sweep` (the work of `tankdyn sweep`) for `tankdyn.sweep`
//! (python/tankdyn/analysis.py): a scenario run over varied parameters, one row of figures
//! per case, every case in the Rust library on its worker threads with the GIL released.

use std::path::PathBuf;
use std::time::Instant;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use tankdyn_sim::progress::NoProgress;
use tankdyn_sim::sweep::{self as lib, Study};

use crate::conv::toml_value;
use crate::errors::sim_error;
use crate::record::stoppable;

/// One `--vary PATH=VALUES` text from a Python value: a string is the command line's own
/// text (`"10,20,30"`, `"0:1:5"`, `"x0.5,x2"`); a list or tuple gives one value per element,
/// a string element as written (TOML text, a bare word, `x<factor>`), any other element as
/// its TOML value (`30`, `1.5e-3`, `true`, `[[0, 0], [1, 0]]`).
fn axis_text(path: &str, values: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = values.cast::<PyString>() {
        return Ok(format!("{path}={}", s.to_str()?));
    }
    let items = values.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "vary[{path:?}]: the values must be a string (\"10,20,30\", \"0:1:5\", \"x0.5,x2\") or a list"
        ))
    })?;
    let mut texts = Vec::new();
    for v in items {
        let v = v?;
        texts.push(match v.cast::<PyString>() {
            Ok(s) => s.to_str()?.to_string(),
            Err(_) => toml_value(path, &v)?.to_string().trim().to_string(),
        });
    }
    Ok(format!("{path}={}", texts.join(",")))
}

/// Runs the sweep (`overrides` as a dict: fixed for every case; GIL released; Ctrl-C stops it) and returns
/// `{"scenario", "axes", "wall_time", "rows": [{"values", "status", "error", "figures",
/// "units"}]}`; multibody cases write their results folders under `out/cases/`, and with
/// `write` the command's `sweep.csv` and `sweep.json` are written into `out`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (scenario, vary, zip, overrides, channels, out, jobs, write))]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: Option<String>,
    vary: &Bound<'py, PyAny>,
    zip: bool,
    overrides: Option<&Bound<'py, PyAny>>,
    channels: Vec<String>,
    out: PathBuf,
    jobs: usize,
    write: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sets = crate::conv::overrides(overrides)?;
    let mut axes = Vec::new();
    for item in vary.cast::<PyDict>()?.iter() {
        let path: String = item.0.extract().map_err(|_| {
            PyTypeError::new_err("vary: the keys must be key paths (strings), e.g. \"speed.kmh\"")
        })?;
        let text = axis_text(&path, &item.1)?;
        axes.push(lib::parse_axis(&text).map_err(|e| sim_error(py, &e, None))?);
    }
    let study = Study {
        scenario,
        fixed: sets,
        axes,
        zip,
        channels,
    };
    let done = stoppable(py, |stop| {
        let (cases, loaded) = study.cases()?;
        std::fs::create_dir_all(&out).map_err(|e| {
            tankdyn_sim::SimError::io(format!("cannot create {}", out.display()), e)
        })?;
        let t0 = Instant::now();
        let rows = lib::run(&study, &cases, &loaded, &out, jobs, &mut NoProgress, stop)?;
        let wall = t0.elapsed().as_secs_f64();
        if write {
            lib::write_tables(&out, &study, &loaded[0], &rows, wall)?;
        }
        Ok::<_, tankdyn_sim::SimError>((rows, loaded[0].doc.file.clone(), wall))
    })?;
    let (rows, file, wall) = done.map_err(|e| sim_error(py, &e, None))?;
    let d = PyDict::new(py);
    d.set_item("scenario", file)?;
    d.set_item(
        "axes",
        study
            .axes
            .iter()
            .map(|a| a.path.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("wall_time", wall)?;
    let list = PyList::empty(py);
    for r in rows {
        let row = PyDict::new(py);
        row.set_item("values", r.values)?;
        row.set_item("status", r.status)?;
        row.set_item("error", r.error)?;
        row.set_item("figures", r.figures)?;
        row.set_item("units", r.units)?;
        list.append(row)?;
    }
    d.set_item("rows", list)?;
    Ok(d)
}
