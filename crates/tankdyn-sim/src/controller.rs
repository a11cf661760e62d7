//! A stabiliser control law given as a co-simulation FMU 2.0 (`[armament.controller] fmu =
//! "law.fmu"`, under `armament.control = "external"`; docs/fmu.md).
//!
//! [`load`] opens the FMU once per prepared scenario (unzipped, `modelDescription.xml` read,
//! binary opened: `tankdyn_fmi::Fmu`) and maps its variables by name: every input of the FMU
//! must be one of the measured signals ([`tankdyn_armament::MEASURED`], the armament's output
//! channels of those names), and it must have the outputs `gun_valve_command` and
//! `turret_motor_command` (the armament's command inputs, in their units). Any problem is bad
//! input located at the key `armament.controller.fmu` of the scenario, and so is an FMU that
//! refuses to be instantiated or initialised (tried once here).
//!
//! Each run instantiates it ([`Controller`]), initialised at run time 0, and at every output
//! sample t_k (the armament's coupling instants, the output interval Δt apart — the rate at
//! which any outside controller sets the commands): the measured signals at t_k are set
//! (`fmi2SetReal`), the commands read (`fmi2GetReal`: an FMU with direct feed-through answers
//! from these inputs, one without from its state) and held by the armament over
//! [t_k, t_k + Δt], then the FMU steps `fmi2DoStep(t_k, Δt)`. A refused call is a run failure
//! at t_k (the samples so far are kept). No allocation per sample.

use std::path::Path;
use std::sync::Arc;

use tankdyn_armament::{CHANNELS, ControllerSpec, Input, MEASURED};
use tankdyn_fmi::{Fmu, FmuError, Slave, SlaveState};
use tankdyn_spec::LoadedScenario;

use crate::error::{Result, SimError};

/// The scenario key that names the FMU.
pub const KEY: &str = "armament.controller.fmu";

/// The commands the FMU must output, in the order [elevation, azimuth].
pub const COMMANDS: [Input; 2] = [Input::GunCommand, Input::TurretCommand];

/// A controller FMU opened and mapped for a scenario; shared by the runs prepared from it.
pub struct ControllerFmu {
    /// The FMU file as resolved from the scenario (for messages).
    pub file: String,
    fmu: Arc<Fmu>,
    /// Per FMU input: its value reference and the armament channel (index in [`CHANNELS`])
    /// it reads.
    reads: Vec<(u32, usize)>,
    /// Value references of the two command outputs ([`COMMANDS`]).
    commands: [u32; 2],
}

impl std::fmt::Debug for ControllerFmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControllerFmu")
            .field("file", &self.file)
            .finish()
    }
}

fn channel(name: &str) -> Option<usize> {
    CHANNELS.iter().position(|c| c.0 == name)
}

/// Opens the controller FMU of `spec` (relative to the scenario file) and maps its variables
/// (see the module documentation).
pub fn load(sc: &LoadedScenario, spec: &ControllerSpec) -> Result<ControllerFmu> {
    let path = tankdyn_spec::FsResolver::path(&sc.doc.file, &spec.fmu);
    let file = path.display().to_string();
    let at = |msg: String| SimError::at(&sc.doc, KEY, format!("{file}: {msg}"));
    let fmu = Fmu::open(Path::new(&path)).map_err(|e| at(e.to_string()))?;
    let md = &fmu.description;
    let mut reads = Vec::new();
    for v in md.variables.iter().filter(|v| v.causality == "input") {
        let Some(k) = MEASURED
            .contains(&v.name.as_str())
            .then(|| channel(&v.name))
            .flatten()
        else {
            return Err(at(format!(
                "the FMU's input `{}` is not a signal the stabiliser measures (tankdyn gives \
                 the inputs: {})",
                v.name,
                MEASURED.join(", ")
            )));
        };
        if v.kind != "Real" {
            return Err(at(format!(
                "the FMU's input `{}` is {}, not Real",
                v.name, v.kind
            )));
        }
        reads.push((v.value_reference, k));
    }
    let mut commands = [0; 2];
    for (k, i) in COMMANDS.iter().enumerate() {
        let name = i.name();
        let v = md
            .variable(name)
            .filter(|v| v.causality == "output")
            .ok_or_else(|| {
                at(format!(
                    "the FMU has no output `{name}` (it must output gun_valve_command and \
                     turret_motor_command; its outputs: {})",
                    names(md, "output")
                ))
            })?;
        if v.kind != "Real" {
            return Err(at(format!(
                "the FMU's output `{name}` is {}, not Real",
                v.kind
            )));
        }
        commands[k] = v.value_reference;
    }
    // One trial instance, initialised and freed: an FMU that refuses to be instantiated or
    // initialised (another GUID, resources it cannot read) is refused here, as bad input.
    fmu.instantiate("probe")
        .and_then(|mut s| s.initialize(0.0))
        .map_err(|e| at(e.to_string()))?;
    Ok(ControllerFmu {
        file,
        fmu,
        reads,
        commands,
    })
}

fn names(md: &tankdyn_fmi::ModelDescription, causality: &str) -> String {
    let v: Vec<&str> = md
        .variables
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| v.name.as_str())
        .collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

/// Why a controller FMU failed in a run.
#[derive(Debug, Clone, thiserror::Error)]
#[error("controller FMU {file} at t = {time} s: {error}")]
pub struct ControllerError {
    pub file: String,
    pub time: f64,
    pub error: FmuError,
}

/// One run's instance of a [`ControllerFmu`].
pub struct Controller {
    slave: Slave,
    file: String,
    vr_in: Vec<u32>,
    idx_in: Vec<usize>,
    val_in: Vec<f64>,
    vr_out: [u32; 2],
    /// The output interval Δt [s]: the communication step.
    dt: f64,
}

impl Controller {
    /// Instantiates and initialises the FMU at run time 0, stepped every `dt` [s].
    pub fn new(c: &ControllerFmu, dt: f64) -> std::result::Result<Self, ControllerError> {
        let err = |error| ControllerError {
            file: c.file.clone(),
            time: 0.0,
            error,
        };
        let mut slave = c.fmu.instantiate("stabiliser").map_err(err)?;
        slave.initialize(0.0).map_err(err)?;
        Ok(Self {
            slave,
            file: c.file.clone(),
            vr_in: c.reads.iter().map(|r| r.0).collect(),
            idx_in: c.reads.iter().map(|r| r.1).collect(),
            val_in: vec![0.0; c.reads.len()],
            vr_out: c.commands,
            dt,
        })
    }

    /// At sample time `t` [s] with the armament's outputs `armament` (its [`CHANNELS`]): the
    /// commands [elevation, azimuth] to hold until the next sample; the FMU is then stepped to
    /// t + Δt. A non-finite command is refused.
    pub fn sample(
        &mut self,
        t: f64,
        armament: &[f64],
    ) -> std::result::Result<[f64; 2], ControllerError> {
        for (v, &k) in self.val_in.iter_mut().zip(&self.idx_in) {
            *v = armament[k];
        }
        let mut u = [0.0; 2];
        let r = self
            .slave
            .set_real(&self.vr_in, &self.val_in)
            .and_then(|()| self.slave.get_real(&self.vr_out, &mut u))
            .and_then(|()| {
                if let Some(k) = u.iter().position(|x| !x.is_finite()) {
                    return Err(FmuError::Bad(format!(
                        "its output `{}` is {}",
                        COMMANDS[k].name(),
                        u[k]
                    )));
                }
                self.slave.do_step(t, self.dt)
            });
        r.map(|()| u).map_err(|error| self.error(t, error))
    }

    /// The FMU file (for messages).
    pub fn file(&self) -> &str {
        &self.file
    }

    fn error(&self, time: f64, error: FmuError) -> ControllerError {
        ControllerError {
            file: self.file.clone(),
            time,
            error,
        }
    }

    /// The FMU's state now (an error kept in the snapshot when the FMU cannot give it).
    pub fn state(&self) -> std::result::Result<SlaveState, FmuError> {
        self.slave.state()
    }

    /// Puts the FMU back to a state of [`Self::state`].
    pub fn set_state(
        &mut self,
        time: f64,
        s: &std::result::Result<SlaveState, FmuError>,
    ) -> std::result::Result<(), ControllerError> {
        match s {
            Ok(s) => self.slave.set_state(s),
            Err(e) => Err(e.clone()),
        }
        .map_err(|e| self.error(time, e))
    }
}
