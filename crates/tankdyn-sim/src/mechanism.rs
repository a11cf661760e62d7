//! Any mechanism file on the multibody engine (`tankdyn mbd run`): load it, run one analysis
//! (dynamics, kinematics, statics, modes) into the same kind of results folder as a scenario.

use std::path::{Path, PathBuf};

use serde_json::json;
use tankdyn_core::Recorder;
use tankdyn_mbd::{Data, MbdError, Model};

use crate::error::{Result, SimError};
use crate::results::{CsvRecorder, write_json};

/// What to do with a mechanism.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Analysis {
    /// Time integration of the equations of motion.
    #[default]
    Dynamics,
    /// Kinematic analysis of a fully driven mechanism.
    Kinematics,
    /// Static equilibrium.
    Statics,
    /// Static equilibrium, then linearisation and natural modes.
    Modes,
}

/// The engine's error located in the mechanism file.
pub(crate) fn mbd_error(file: &Path, e: MbdError) -> SimError {
    if e.is_bad_input() {
        SimError::input(format!("{}: {e}", file.display()))
    } else {
        SimError::from(e).context(file.display())
    }
}

/// Reads and compiles a mechanism file (tables it names are read beside it).
pub fn load(path: &Path) -> Result<Model> {
    let text = tankdyn_spec::read_text_file(path, tankdyn_spec::MAX_FILE_BYTES)
        .map_err(|e| SimError::input(e.describe("mechanism")))?;
    let dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let resolver = move |f: &str| {
        tankdyn_spec::read_text_file(&dir.join(f), tankdyn_spec::MAX_DATA_BYTES)
            .map_err(|e| e.to_string())
    };
    tankdyn_mbd::load_mechanism_with(&text, Some(&resolver)).map_err(|e| mbd_error(path, e))
}

/// What one analysis of a mechanism gave (`summary.json` is written).
pub struct Outcome {
    pub samples: usize,
    pub simulated: f64,
    pub wall: f64,
    /// Natural modes (modes analysis): (frequency [Hz], damping ratio [-]).
    pub modes: Vec<(f64, f64)>,
    pub error: Option<SimError>,
}

/// Runs `analysis` of `model` (read from `file`) into the results folder `out`.
pub fn execute(model: &Model, file: &Path, analysis: Analysis, out: &Path) -> Result<Outcome> {
    let mut csv = CsvRecorder::create(out, false)?;
    let mut data = Data::new(model);
    let t0 = std::time::Instant::now();
    let mut extra = serde_json::Value::Null;
    let mut modes_list = Vec::new();
    let result: Result<serde_json::Value, MbdError> = match analysis {
        Analysis::Dynamics => tankdyn_mbd::run(model, &mut data, &mut csv, None).map(|s| {
            json!({
                "t_end": s.t_end, "steps": s.steps, "rejected_steps": s.rejected_steps,
                "newton_iterations": s.newton_iterations, "factorizations": s.factorizations,
                "samples": s.samples, "stopped_by_recorder": s.stopped_by_recorder,
            })
        }),
        Analysis::Kinematics => {
            let s = &model.solver;
            let samples = (s.t_end / s.h / s.output_every as f64).round() as usize;
            tankdyn_mbd::kinematic_analysis(model, &mut data, s.t_end, samples, &mut csv)
                .map(|_| json!({"t_end": s.t_end, "samples": samples}))
        }
        Analysis::Statics | Analysis::Modes => {
            tankdyn_mbd::static_equilibrium(model, &mut data, 1e-6, 200).and_then(|st| {
                let mut buf = Vec::new();
                csv.begin(&tankdyn_mbd::channels(model));
                tankdyn_mbd::sample(model, &data, &data.last_step.clone(), &mut buf);
                let _ = csv.record(data.time, &buf);
                if analysis == Analysis::Modes {
                    let lin = tankdyn_mbd::linearize(model, &mut data)?;
                    let modes = tankdyn_mbd::modes(&lin)?;
                    modes_list = modes.iter().map(|m| (m.frequency, m.damping_ratio)).collect();
                    extra = json!(modes
                        .iter()
                        .map(|m| json!({"frequency_hz": m.frequency, "damped_hz": m.damped_frequency, "damping_ratio": m.damping_ratio}))
                        .collect::<Vec<_>>());
                }
                Ok(json!({"iterations": st.iterations, "force_residual": st.force_residual}))
            })
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let io = csv.finish();
    let (status, report, error) = match &result {
        Ok(r) => ("completed", r.clone(), serde_json::Value::Null),
        Err(e) => ("failed", serde_json::Value::Null, json!(e.to_string())),
    };
    let stats = serde_json::to_value(csv.statistics())?;
    let simulated = data.time;
    write_json(
        &out.join("summary.json"),
        &json!({
            "tankdyn_version": env!("CARGO_PKG_VERSION"),
            "status": status,
            "error": error,
            "model": {
                "file": file.display().to_string(),
                "name": model.name,
                "bodies": model.n_bodies(),
                "constraint_equations": model.n_constraints(),
                "dof": model.dof(),
                "redundant_constraints": model.redundant.iter()
                    .map(|r| json!({"joint": r.joint, "equation": r.equation})).collect::<Vec<_>>(),
            },
            "analysis": format!("{analysis:?}").to_lowercase(),
            "run": report,
            "modes": extra,
            "samples": csv.samples,
            "simulated_time": simulated,
            "wall_time": wall,
            "real_time_factor": if wall > 0.0 { simulated / wall } else { f64::INFINITY },
            "channels": csv.channels,
            "statistics": stats,
        }),
    )?;
    let error = match (result, io) {
        (Err(e), _) => Some(mbd_error(file, e)),
        (Ok(_), Err(e)) => Some(e),
        _ => None,
    };
    Ok(Outcome {
        samples: csv.samples,
        simulated,
        wall,
        modes: modes_list,
        error,
    })
}
