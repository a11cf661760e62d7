//! Any mechanism file on the multibody engine (`tankdyn mbd run`, dynamics), from Python.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyDict;
use tankdyn_mbd::{Data, MbdError};

use crate::errors::{ProblemFields, input_error, simulation_error};
use crate::record::PyRecorder;

fn located(file: &str, line: Option<usize>, key: &str, rule: String) -> ProblemFields {
    ProblemFields {
        file: Some(file.to_string()),
        line,
        key: key.to_string(),
        rule,
        overridden_by: None,
    }
}

/// A mechanism error as `InputError` (bad file, cannot assemble) or `SimulationError` (the
/// run stopped; `partial` holds the samples up to then).
fn mbd_error(py: Python<'_>, file: &str, e: MbdError, partial: Option<Bound<'_, PyDict>>) -> PyErr {
    match &e {
        MbdError::Parse { line, message, .. } => {
            input_error(py, vec![located(file, *line, "", message.clone())])
        }
        MbdError::Invalid { problems } => input_error(
            py,
            problems
                .iter()
                .map(|p| located(file, p.line, &p.path, p.rule.clone()))
                .collect(),
        ),
        MbdError::Assembly { element, line, .. } => {
            input_error(py, vec![located(file, *line, element, e.to_string())])
        }
        MbdError::Diverged(d) => simulation_error(
            py,
            format!("{file}: {e}"),
            d.time,
            &d.element,
            &d.quantity,
            d.value,
            &d.reason,
            partial,
        ),
        _ => simulation_error(
            py,
            format!("{file}: {e}"),
            f64::NAN,
            "",
            "",
            f64::NAN,
            &e.to_string(),
            partial,
        ),
    }
}

/// Runs the dynamics of a mechanism file (docs/mbd.md) and returns its samples; `progress(t,
/// t_end)` is called about every 0.1 s of wall time; Ctrl-C stops the run.
#[pyfunction]
#[pyo3(signature = (path, progress=None))]
pub fn run_mechanism<'py>(
    py: Python<'py>,
    path: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        input_error(
            py,
            vec![located(
                path,
                None,
                "",
                format!("cannot read the mechanism file: {e}"),
            )],
        )
    })?;
    let dir = Path::new(path)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let resolver = move |f: &str| {
        std::fs::read_to_string(dir.join(f)).map_err(|e| format!("{}: {e}", dir.join(f).display()))
    };
    let model = py
        .detach(|| tankdyn_mbd::load_mechanism_with(&text, Some(&resolver)))
        .map_err(|e| mbd_error(py, path, e, None))?;
    let mut rec = PyRecorder::new(progress, model.solver.t_end);
    let result = py.detach(|| {
        let mut data = Data::new(&model);
        tankdyn_mbd::run(&model, &mut data, &mut rec, None)
    });
    if let Some(stop) = rec.stopped.take() {
        return Err(stop);
    }
    match result {
        Ok(_) => rec.into_py(py),
        Err(e) => {
            let partial = rec.into_py(py)?;
            Err(mbd_error(py, path, e, Some(partial)))
        }
    }
}
