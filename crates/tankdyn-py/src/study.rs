//! `tankdyn_sim::study` as the Python class `tankdyn._tankdyn.Study` (wrapped by
//! `tankdyn.Study`, python/tankdyn/study.py): a study file planned, one case run at a time (on
//! whichever process holds the plan: a Dask worker), and the tables written from the rows.
//!
//! A case's row crosses processes as the JSON line of `rows.jsonl` (numbers round-trip to the
//! last bit), so a table written from rows gathered on a cluster equals `tankdyn study run`'s.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use tankdyn_sim::progress::Stop;
use tankdyn_sim::study::{self, Plan, StudyRow};

use crate::errors::sim_error;

/// A planned study file (`tankdyn_sim::study::Plan`).
#[pyclass(frozen, module = "tankdyn._tankdyn")]
pub struct Study {
    plan: Plan,
}

#[pymethods]
impl Study {
    /// Reads and plans the study file at `path` (every case's overrides loaded once).
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let plan = py
            .detach(|| study::load(&path))
            .map_err(|e| sim_error(py, &e, None))?;
        Ok(Self { plan })
    }

    #[getter]
    fn n_cases(&self) -> usize {
        self.plan.cases.len()
    }

    #[getter]
    fn columns(&self) -> Vec<String> {
        self.plan.columns.clone()
    }

    #[getter]
    fn fingerprint(&self) -> String {
        self.plan.fingerprint.clone()
    }

    /// Every case as a JSON object (index, point, seed, values, sets).
    fn cases_json(&self) -> Vec<String> {
        self.plan
            .cases
            .iter()
            .map(|c| serde_json::to_string(c).unwrap_or_default())
            .collect()
    }

    /// Makes `folder` ready for the study's tables (created; an earlier study's files removed
    /// with `force`, else refused; a foreign non-empty folder refused).
    fn prepare_folder(&self, py: Python<'_>, folder: PathBuf, force: bool) -> PyResult<()> {
        py.detach(|| study::prepare_folder(&folder, force))
            .map_err(|e| sim_error(py, &e, None))
    }

    /// Runs case `index` (the GIL released); a multibody case writes its results folder under
    /// `folder/cases/`. Returns the case's row as JSON; a failed case is a row with its error.
    fn run_case(&self, py: Python<'_>, index: usize, folder: PathBuf) -> PyResult<String> {
        if index >= self.plan.cases.len() {
            return Err(PyValueError::new_err(format!(
                "index {index}: the study has {} cases",
                self.plan.cases.len()
            )));
        }
        let row = py.detach(|| study::run_case(&self.plan, index, &folder, &Stop::default()));
        serde_json::to_string(&row).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes study.csv, study.parquet (and study_stats.csv, plots) into `folder` from the
    /// rows (JSON, any order; each case exactly once).
    fn write_tables(&self, py: Python<'_>, rows: Vec<String>, folder: PathBuf) -> PyResult<()> {
        let mut parsed: Vec<StudyRow> = rows
            .iter()
            .map(|r| serde_json::from_str(r))
            .collect::<Result<_, _>>()
            .map_err(|e| PyValueError::new_err(format!("a row that is not a study row: {e}")))?;
        parsed.sort_by_key(|r| r.case);
        let n = self.plan.cases.len();
        if parsed.len() != n || parsed.iter().enumerate().any(|(i, r)| r.case != i) {
            return Err(PyValueError::new_err(format!(
                "rows: need each of the {n} cases exactly once, got {} rows",
                parsed.len()
            )));
        }
        py.detach(|| study::write_results(&self.plan, &folder, &parsed))
            .map_err(|e| sim_error(py, &e, None))
    }

    fn __repr__(&self) -> String {
        format!(
            "Study({:?}, {} cases)",
            self.plan.file,
            self.plan.cases.len()
        )
    }
}
