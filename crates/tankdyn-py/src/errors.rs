//! Library errors as the Python exceptions of `tankdyn.errors`, by kind.
//!
//! The exception classes are written in Python (`python/tankdyn/errors.py`: attributes,
//! docstrings, `__repr__`) and instantiated from here; this module only gathers the fields from
//! the library's structured errors.

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};
use tankdyn_signal::SignalError;
use tankdyn_sim::SimError;

/// One located problem, as `tankdyn.errors.Problem` receives it.
pub struct ProblemFields {
    /// File the key was written in (`builtin:t72.toml` for an embedded file).
    pub file: Option<String>,
    /// 1-based line in `file`.
    pub line: Option<usize>,
    /// Dotted key path (`hull.mass`), or the argument's name for a function argument.
    pub key: String,
    /// The rule broken.
    pub rule: String,
    /// The override (`PATH=VALUE`) that wrote the key, when it came from `overrides`.
    pub overridden_by: Option<String>,
}

impl ProblemFields {
    /// A problem with a function argument (no file).
    pub fn argument(key: &str, rule: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            key: key.to_string(),
            rule: rule.into(),
            overridden_by: None,
        }
    }

    /// From a spec problem. `tankdyn_spec::Problem::origin` is text today (`file:line`, or
    /// `--set PATH=VALUE` for an override), so this is the one place it is taken apart.
    pub fn from_spec(p: &tankdyn_spec::Problem) -> Self {
        let (file, line, overridden_by) = match p.origin.strip_prefix("--set ") {
            Some(assignment) => (None, None, Some(assignment.to_string())),
            // A message that carries its own location (a CSV file's line and column, a
            // command option): no file to name apart from it.
            None if p.origin.is_empty() => (None, None, None),
            None => match p.origin.rsplit_once(':') {
                Some((f, l)) if l.parse::<usize>().is_ok() => {
                    (Some(f.to_string()), l.parse().ok(), None)
                }
                _ => (Some(p.origin.clone()), None, None),
            },
        };
        Self {
            file,
            line,
            key: p.key.clone(),
            rule: p.rule.clone(),
            overridden_by,
        }
    }

    fn message(&self) -> String {
        let at = match (&self.file, self.line, &self.overridden_by) {
            (_, _, Some(a)) => format!("override `{a}`: "),
            (Some(f), Some(l), _) => format!("{f}:{l}: "),
            (Some(f), None, _) => format!("{f}: "),
            (None, _, None) => String::new(),
        };
        if self.key.is_empty() {
            format!("{at}{}", self.rule)
        } else {
            format!("{at}`{}` {}", self.key, self.rule)
        }
    }
}

static ERRORS: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

fn errors_module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    ERRORS
        .get_or_try_init(py, || py.import("tankdyn.errors").map(Bound::unbind))
        .map(|m| m.bind(py))
}

/// `tankdyn.errors.InputError` carrying every problem (its `file`, `line`, `key` and `rule`
/// are those of the first one).
pub fn input_error(py: Python<'_>, problems: Vec<ProblemFields>) -> PyErr {
    let message = problems
        .iter()
        .map(ProblemFields::message)
        .collect::<Vec<_>>()
        .join("\n");
    let build = || -> PyResult<PyErr> {
        let m = errors_module(py)?;
        let problem = m.getattr("Problem")?;
        let list = PyList::empty(py);
        for p in &problems {
            list.append(problem.call1((
                p.file.clone(),
                p.line,
                p.key.clone(),
                p.rule.clone(),
                p.overridden_by.clone(),
            ))?)?;
        }
        let e = m.getattr("InputError")?.call1((message.clone(), list))?;
        Ok(PyErr::from_value(e))
    };
    build().unwrap_or_else(|e| {
        // Only when the Python half of the package is missing (the extension imported alone).
        PyValueError::new_err(format!(
            "{message} (and tankdyn.errors could not be used: {e})"
        ))
    })
}

/// `tankdyn.errors.SimulationError`: the run stopped at `failure.time` [s] because
/// `failure.quantity` of `failure.element` went bad (NaN, "" when unknown); `partial` holds
/// the samples up to the last good step (turned into `Results` by the Python wrapper).
fn simulation_error(
    py: Python<'_>,
    failure: &tankdyn_sim::RunFailure,
    partial: Option<Bound<'_, PyDict>>,
) -> PyErr {
    let message = failure.message.clone();
    let build = || -> PyResult<PyErr> {
        let kw = PyDict::new(py);
        kw.set_item("time", failure.time.unwrap_or(f64::NAN))?;
        kw.set_item("element", failure.element.as_deref().unwrap_or(""))?;
        kw.set_item("quantity", failure.quantity.as_deref().unwrap_or(""))?;
        kw.set_item("reason", &failure.message)?;
        kw.set_item("results", partial)?;
        let e = errors_module(py)?
            .getattr("SimulationError")?
            .call((message.clone(),), Some(&kw))?;
        Ok(PyErr::from_value(e))
    };
    build().unwrap_or_else(|e| {
        PyRuntimeError::new_err(format!(
            "{message} (and tankdyn.errors could not be used: {e})"
        ))
    })
}

/// An error of the application layer as the Python exception of its kind
/// ([`tankdyn_sim::ErrorKind`]): bad input → `InputError` (file, line, key, rule of every
/// problem); a failed run → `SimulationError` (time, element, quantity; `partial` holds the
/// samples up to the failure); reading or writing a file → `OSError`; a stop request →
/// `KeyboardInterrupt`.
pub fn sim_error(py: Python<'_>, e: &SimError, partial: Option<Bound<'_, PyDict>>) -> PyErr {
    match e {
        SimError::Input(i) => input_error(
            py,
            i.problems.iter().map(ProblemFields::from_spec).collect(),
        ),
        SimError::Run(f) => simulation_error(py, f, partial),
        SimError::Interrupted { .. } => PyKeyboardInterrupt::new_err(e.to_string()),
        SimError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A signal-analysis error as `InputError`; `signals` names the arrays in argument order
/// (`["x"]` or `["x", "y"]`), to say which one a sample-level problem is in.
pub fn signal_error(py: Python<'_>, e: &SignalError, signals: &[(&str, &[f64])]) -> PyErr {
    let first = signals.first().map_or("x", |s| s.0);
    let p = match e {
        SignalError::InvalidParameter { name, rule } => ProblemFields::argument(name, rule.clone()),
        SignalError::SampleRateTooLow { .. } => ProblemFields::argument("fs", e.to_string()),
        SignalError::NonFinite { index, .. } => {
            // The library checks the signals in argument order and does not say which one.
            let key = signals
                .iter()
                .find(|(_, s)| s.get(*index).is_some_and(|v| !v.is_finite()))
                .map_or(first, |s| s.0);
            ProblemFields::argument(key, e.to_string())
        }
        SignalError::Empty => {
            let key = signals
                .iter()
                .find(|s| s.1.is_empty())
                .map_or(first, |s| s.0);
            ProblemFields::argument(key, "is empty: at least one sample is needed")
        }
        SignalError::LengthMismatch { .. } => ProblemFields::argument(
            &signals.iter().map(|s| s.0).collect::<Vec<_>>().join(", "),
            e.to_string(),
        ),
        _ => ProblemFields::argument(first, e.to_string()),
    };
    input_error(py, vec![p])
}
