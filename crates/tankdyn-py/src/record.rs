//! Samples of a run collected for Python while the GIL is released: a [`Recorder`] that keeps
//! everything in memory and, at most every [`CHECK_EVERY`], takes the GIL back to call the
//! user's progress callback and to notice Ctrl-C (`KeyboardInterrupt`); either stops the run
//! cleanly through the recorder's stop request.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tankdyn_core::{Channel, MemoryRecorder, Recorder};
use tankdyn_sim::progress::Stop;

/// Wall time between two looks at Python from inside a run.
pub const CHECK_EVERY: Duration = Duration::from_millis(100);

pub struct PyRecorder {
    pub mem: MemoryRecorder,
    /// `progress(t, t_end)` [s], called from the run's thread with the GIL held.
    progress: Option<Py<PyAny>>,
    t_end: f64,
    last: Instant,
    /// Why the run was stopped from Python (KeyboardInterrupt, or the callback's exception).
    pub stopped: Option<PyErr>,
}

impl PyRecorder {
    pub fn new(progress: Option<Py<PyAny>>, t_end: f64) -> Self {
        Self {
            mem: MemoryRecorder::default(),
            progress,
            t_end,
            last: Instant::now(),
            stopped: None,
        }
    }

    fn look_at_python(&mut self, t: f64) -> ControlFlow<()> {
        let progress = &self.progress;
        let t_end = self.t_end;
        let r = Python::attach(|py| {
            py.check_signals()?;
            if let Some(cb) = progress {
                cb.call1(py, (t, t_end))?;
            }
            Ok::<(), PyErr>(())
        });
        match r {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.stopped = Some(e);
                ControlFlow::Break(())
            }
        }
    }

    /// The samples as `{"time": (n,), "data": (n, channels), "channels": [(name, unit,
    /// description)]}` for `tankdyn.results.Results`.
    pub fn into_py(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let m = self.mem;
        let n = m.time.len();
        let width = m.channels.len();
        let d = PyDict::new(py);
        d.set_item("time", m.time.into_pyarray(py))?;
        d.set_item("data", m.data.into_pyarray(py).reshape([n, width])?)?;
        let ch = PyList::empty(py);
        for c in &m.channels {
            ch.append((&c.name, &c.unit, &c.description))?;
        }
        d.set_item("channels", ch)?;
        Ok(d)
    }
}

impl Recorder for PyRecorder {
    fn begin(&mut self, channels: &[Channel]) {
        self.mem.begin(channels);
    }

    fn record(&mut self, t: f64, values: &[f64]) -> ControlFlow<()> {
        self.mem.record(t, values)?;
        if self.last.elapsed() >= CHECK_EVERY {
            self.last = Instant::now();
            return self.look_at_python(t);
        }
        ControlFlow::Continue(())
    }
}

/// Runs `work` on a worker thread with the GIL released, looking at Python every
/// [`CHECK_EVERY`] of wall time: Ctrl-C (`KeyboardInterrupt`) sets the [`Stop`] that `work`
/// was given, waits for it to return and is raised. For the calls that run many cases
/// (`sweep`, `verify`) and check a stop flag instead of a recorder.
pub fn stoppable<T: Send>(py: Python<'_>, work: impl FnOnce(&Stop) -> T + Send) -> PyResult<T> {
    use std::sync::mpsc::{RecvTimeoutError, channel};
    let stop = Stop::new();
    std::thread::scope(|s| {
        let (tx, rx) = channel();
        let worker_stop = stop.clone();
        let h = s.spawn(move || {
            // A send fails only when the caller has gone (a panic below): nothing to tell.
            let _ = tx.send(work(&worker_stop));
        });
        let mut rx = rx;
        loop {
            // The receiver is not `Sync`: it goes into the GIL-free closure and back.
            let (r, back) = py.detach(move || (rx.recv_timeout(CHECK_EVERY), rx));
            rx = back;
            match r {
                Ok(v) => return Ok(v),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        stop.request();
                        let _ = py.detach(|| h.join());
                        return Err(e);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let why = match py.detach(|| h.join()) {
                        Err(p) => p
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_default(),
                        Ok(()) => String::new(),
                    };
                    return Err(PyRuntimeError::new_err(format!(
                        "tankdyn: the worker thread stopped without a result (a bug; please report it): {why}"
                    )));
                }
            }
        }
    })
}
