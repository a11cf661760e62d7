//! `summary.json`: the typed record of a run, with a schema version. Written with status
//! `running` before the first step, and again at the end (`completed`, `failed`,
//! `interrupted`), so a results folder never claims more than happened.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use tankdyn_core::Channel;

use crate::error::{ErrorKind, SimError};

/// Version of the `summary.json` layout; raised when a field changes meaning or is removed.
/// 3: the multibody model's section (bodies, coordinates, contact elements, weight) is
/// `structure`; version 2 wrote it as a second key `model`, after the model kind.
pub const SCHEMA_VERSION: u32 = 3;

/// How a run ended (or that it is still going).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Running,
    Completed,
    Failed,
    Interrupted,
}

impl RunStatus {
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Running => "running",
            RunStatus::Completed => "completed",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
        }
    }
}

/// The status of a run that ended with `error` (none: completed).
pub fn status(error: Option<&SimError>) -> RunStatus {
    match error.map(SimError::kind) {
        None => RunStatus::Completed,
        Some(ErrorKind::Interrupted) => RunStatus::Interrupted,
        Some(_) => RunStatus::Failed,
    }
}

/// The `error_kind` of a summary: `input`, `run`, `io` or `interrupted`.
pub fn error_kind_name(error: &SimError) -> &'static str {
    match error.kind() {
        ErrorKind::Input => "input",
        ErrorKind::Run => "run",
        ErrorKind::Io => "io",
        ErrorKind::Interrupted => "interrupted",
    }
}

/// Running statistics of one channel over the whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelStats {
    pub unit: String,
    pub rms: f64,
    pub peak: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// The scenario as run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScenarioInfo {
    /// Scenario file (`builtin:NAME.toml` for a built-in one).
    pub file: String,
    /// The `--set` overrides, as given.
    pub overrides: Vec<String>,
    /// The validated scenario (after overrides).
    pub spec: serde_json::Value,
    /// Course length [m] and the hull's start position on it [m].
    pub course_length: Option<f64>,
    pub start: Option<f64>,
}

/// The vehicle as run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VehicleInfo {
    pub name: String,
    pub file: String,
    /// The ride model the vehicle reduces to (ride runs).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub ride3: Option<serde_json::Value>,
    /// The vehicle file's `[multibody]` table as run (after `--set`) and the provenance of
    /// its values, keyed `multibody.…` (multibody runs).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub multibody: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub multibody_provenance: Option<serde_json::Value>,
    /// How many of the vehicle's values are FIRM, EST, CALIBRATED, DERIVED and USER (given
    /// by `--set`), and the keys of the CALIBRATED ones with their sources.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub provenance: Option<ProvenanceSummary>,
}

/// The provenance of a vehicle's values in short (`tankdyn vehicle show` lists them all).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProvenanceSummary {
    /// Status name → number of values.
    pub counts: BTreeMap<String, usize>,
    /// Key → source of every CALIBRATED value.
    pub calibrated: BTreeMap<String, String>,
}

impl ProvenanceSummary {
    /// The summary of a vehicle document's provenance.
    pub fn of(doc: &tankdyn_spec::Document) -> Self {
        let counts = tankdyn_core::status_counts(doc.provenance.values());
        Self {
            counts: tankdyn_core::Status::ALL
                .iter()
                .zip(counts)
                .map(|(s, n)| (s.name().to_string(), n))
                .collect(),
            calibrated: doc
                .provenance
                .iter()
                .filter(|(_, p)| p.status == tankdyn_core::Status::Calibrated)
                .map(|(k, p)| (k.clone(), p.source.clone()))
                .collect(),
        }
    }
}

impl ScenarioInfo {
    /// The scenario `sc` as run with the overrides `sets`; the course length [m] and the
    /// hull's start on it [m] when the model built a course.
    pub fn of(
        sc: &tankdyn_spec::LoadedScenario,
        sets: &[String],
        course_length: Option<f64>,
        start: Option<f64>,
    ) -> Self {
        Self {
            file: sc.doc.file.clone(),
            overrides: sets.to_vec(),
            spec: serde_json::to_value(&sc.spec).unwrap_or_default(),
            course_length,
            start,
        }
    }
}

impl VehicleInfo {
    /// The vehicle of `sc` as the ride model runs it (`ride`: the ride model it reduces to).
    pub fn ride(sc: &tankdyn_spec::LoadedScenario, ride: &tankdyn_ride::RideParams) -> Self {
        Self {
            name: sc.vehicle.spec.name.clone(),
            file: sc.vehicle.doc.file.clone(),
            ride3: serde_json::to_value(ride).ok(),
            multibody: None,
            multibody_provenance: None,
            provenance: Some(ProvenanceSummary::of(&sc.vehicle.doc)),
        }
    }

    /// The vehicle of `sc` as the multibody model runs it: its `[multibody]` table and the
    /// provenance of those values.
    pub fn multibody(sc: &tankdyn_spec::LoadedScenario) -> Self {
        let vehicle = &sc.vehicle;
        Self {
            name: vehicle.spec.name.clone(),
            file: vehicle.doc.file.clone(),
            ride3: None,
            multibody: serde_json::to_value(&vehicle.spec.multibody).ok(),
            multibody_provenance: serde_json::to_value(
                vehicle
                    .doc
                    .provenance
                    .iter()
                    .filter(|(k, _)| k.starts_with("multibody."))
                    .collect::<BTreeMap<_, _>>(),
            )
            .ok(),
            provenance: Some(ProvenanceSummary::of(&vehicle.doc)),
        }
    }
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    pub schema_version: u32,
    pub tankdyn_version: String,
    pub status: RunStatus,
    /// The failure, when the run did not complete, and its kind (`input`, `run`, `io`,
    /// `interrupted`).
    pub error: Option<String>,
    pub error_kind: Option<String>,
    /// `ride3` or `multibody`.
    pub model: String,
    pub scenario: ScenarioInfo,
    pub vehicle: VehicleInfo,
    /// Output samples written, simulated time [s], wall time [s] and their ratio.
    pub samples: usize,
    pub simulated_time: f64,
    pub wall_time: f64,
    pub real_time_factor: Option<f64>,
    /// The channels of `timeseries.csv`, in column order after `time`.
    pub channels: Vec<Channel>,
    pub statistics: BTreeMap<String, ChannelStats>,
    /// The model's own sections (ride: static, modes, run, analysis, armament; multibody:
    /// structure, drive, settle, run, analysis, notes).
    #[serde(flatten)]
    pub sections: serde_json::Map<String, serde_json::Value>,
}

impl Summary {
    /// The summary of a run that is about to start.
    pub fn running(model: &str, scenario: ScenarioInfo, vehicle: VehicleInfo) -> Self {
        Self {
            schema_version: SCHEMA_VERSION,
            tankdyn_version: env!("CARGO_PKG_VERSION").to_string(),
            status: RunStatus::Running,
            error: None,
            error_kind: None,
            model: model.to_string(),
            scenario,
            vehicle,
            samples: 0,
            simulated_time: 0.0,
            wall_time: 0.0,
            real_time_factor: None,
            channels: Vec::new(),
            statistics: BTreeMap::new(),
            sections: serde_json::Map::new(),
        }
    }

    /// Records how the run ended.
    pub fn ended(&mut self, error: Option<&SimError>) {
        self.status = status(error);
        self.error = error.map(|e| e.to_string());
        self.error_kind = error.map(|e| error_kind_name(e).to_string());
    }

    /// Sets a model section.
    pub fn section(&mut self, name: &str, value: impl Serialize) {
        self.sections.insert(
            name.to_string(),
            serde_json::to_value(value).unwrap_or(serde_json::Value::Null),
        );
    }
}
