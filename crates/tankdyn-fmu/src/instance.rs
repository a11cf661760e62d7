//! One FMU instance: the simulation of the FMU's scenario and the FMI 2.0 co-simulation
//! state machine around it, in safe Rust (the C entry points are in `api`). Every refusal is
//! an `Err(message)` that the entry point logs and returns as `fmi2Error`.

use std::path::PathBuf;

use tankdyn_sim::{Simulation, Snapshot};

use crate::model::{Causality, Loaded, Variable};

/// Where the instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
    /// A step failed: only reading values, restoring a state, reset and free are allowed.
    Failed,
}

pub type Fail = String;

/// An instance of the FMU (see the module documentation).
pub struct Instance {
    pub name: String,
    sim: Simulation,
    vars: Vec<Variable>,
    /// The value each input and parameter holds, by value reference (0 for outputs).
    held: Vec<f64>,
    /// Inputs set by the master (re-applied when parameters prepare the scenario again).
    set: Vec<bool>,
    /// The FMU's resources folder (parameters prepare the scenario again from it).
    resources: PathBuf,
    /// The simulation was prepared again with parameters other than the files' values.
    reprepared: bool,
    /// FMU time of simulation time 0 [s] (`fmi2SetupExperiment`'s start time).
    start: f64,
    phase: Phase,
    /// The state after preparing (`fmi2Reset` returns to it).
    initial: Snapshot,
    /// FMU time at the end of the last successful step [s].
    pub last_successful: f64,
}

/// What `fmi2GetFMUstate` hands the master.
pub struct State {
    snap: Snapshot,
    held: Vec<f64>,
    set: Vec<bool>,
    phase: Phase,
    last_successful: f64,
}

impl Instance {
    pub fn new(name: &str, l: Loaded) -> Self {
        let Loaded {
            sim,
            vars,
            resources,
            ..
        } = l;
        Self {
            name: name.to_string(),
            initial: sim.snapshot(),
            held: vars.iter().map(|v| v.start.unwrap_or_default()).collect(),
            set: vec![false; vars.len()],
            resources,
            reprepared: false,
            sim,
            vars,
            start: 0.0,
            phase: Phase::Instantiated,
            last_successful: 0.0,
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Marks the instance failed (a step or a panic left its state unknown).
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    /// `fmi2SetupExperiment`: the FMU time of the run's start, and a stop time within the
    /// scenario's duration.
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<(), Fail> {
        if self.phase != Phase::Instantiated {
            return Err(format!("fmi2SetupExperiment in phase {:?}", self.phase));
        }
        if !start.is_finite() {
            return Err(format!("start time {start} is not finite"));
        }
        if let Some(stop) = stop {
            let d = self.sim.duration();
            if stop - start > d + 0.5 * self.sim.interval() {
                return Err(format!(
                    "stop time {stop} s is past the scenario's end at {} s (its duration is \
                     {d} s): export the FMU with `--set duration=...`",
                    start + d
                ));
            }
        }
        self.start = start;
        self.last_successful = start;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<(), Fail> {
        if self.phase != Phase::Instantiated {
            return Err(format!(
                "fmi2EnterInitializationMode in phase {:?}",
                self.phase
            ));
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// Leaves initialization: the model is brought to its starting state (the multibody
    /// vehicle settles on its tracks).
    pub fn exit_initialization(&mut self) -> Result<(), Fail> {
        if self.phase != Phase::Initialization {
            return Err(format!(
                "fmi2ExitInitializationMode in phase {:?}",
                self.phase
            ));
        }
        self.prepare_with_parameters()?;
        self.sim.settle().map_err(|e| format!("settling: {e}"))?;
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// Parameters set to other values than the files' prepare the scenario again with them
    /// as overrides (the inputs set so far are set again on it).
    fn prepare_with_parameters(&mut self) -> Result<(), Fail> {
        let sets: Vec<String> = self
            .vars
            .iter()
            .zip(&self.held)
            .filter(|(v, h)| {
                v.causality == Causality::Parameter
                    && v.start.map(f64::to_bits) != Some(h.to_bits())
            })
            .map(|(v, h)| format!("{}={h:?}", v.channel))
            .collect();
        if sets.is_empty() {
            return Ok(());
        }
        let l = crate::model::load_with(&self.resources, &sets)
            .map_err(|e| format!("preparing the scenario with {}: {e}", sets.join(", ")))?;
        let same = l.vars.len() == self.vars.len()
            && l.vars
                .iter()
                .zip(&self.vars)
                .all(|(a, b)| a.name == b.name && a.causality == b.causality);
        if !same {
            return Err(format!(
                "with {} the scenario has other variables than this FMU's: set these paths \
                 with `tankdyn fmu --set` instead",
                sets.join(", ")
            ));
        }
        self.sim = l.sim;
        self.reprepared = true;
        for (vr, v) in self.vars.iter().enumerate() {
            if self.set[vr] {
                let r = match v.causality {
                    Causality::Input => self.sim.set_input(&v.channel, self.held[vr]),
                    Causality::Tunable => self.sim.set_parameter(&v.channel, self.held[vr]),
                    _ => Ok(()),
                };
                r.map_err(|e| format!("`{}`: {e}", v.name))?;
            }
        }
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), Fail> {
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after `fmi2Instantiate`.
    pub fn reset(&mut self) -> Result<(), Fail> {
        if self.reprepared {
            self.sim = crate::model::load(&self.resources)
                .map_err(|e| e.to_string())?
                .sim;
            self.reprepared = false;
        }
        self.sim.restore(&self.initial).map_err(|e| e.to_string())?;
        for (h, v) in self.held.iter_mut().zip(&self.vars) {
            *h = v.start.unwrap_or_default();
        }
        self.set.iter_mut().for_each(|s| *s = false);
        self.start = 0.0;
        self.last_successful = 0.0;
        self.phase = Phase::Instantiated;
        Ok(())
    }

    fn var(&self, vr: u32) -> Result<&Variable, Fail> {
        self.vars.get(vr as usize).ok_or_else(|| {
            format!(
                "no variable with value reference {vr} (this FMU has 0..{})",
                self.vars.len()
            )
        })
    }

    /// `fmi2GetReal`: an input's held value, an output's value now.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), Fail> {
        let values = self.sim.values();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = self.var(*vr)?;
            *o = match v.causality {
                Causality::Input | Causality::Parameter | Causality::Tunable => {
                    self.held[*vr as usize]
                }
                Causality::Output => values[v.index],
            };
        }
        Ok(())
    }

    /// `fmi2SetReal`: inputs and tunable parameters (held from now until set again), fixed
    /// parameters before `fmi2ExitInitializationMode`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Fail> {
        if matches!(self.phase, Phase::Terminated | Phase::Failed) {
            return Err(format!("fmi2SetReal in phase {:?}", self.phase));
        }
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(*vr)?;
            match v.causality {
                Causality::Output => {
                    return Err(format!(
                        "`{}` (value reference {vr}) is an output: only inputs and parameters \
                         are set",
                        v.name
                    ));
                }
                Causality::Parameter => {
                    if !matches!(self.phase, Phase::Instantiated | Phase::Initialization) {
                        return Err(format!(
                            "`{}` is a fixed parameter: it is set before \
                             fmi2ExitInitializationMode",
                            v.name
                        ));
                    }
                    if !x.is_finite() {
                        return Err(format!("`{}`: must be a finite number (got {x})", v.name));
                    }
                    self.held[*vr as usize] = *x;
                    continue;
                }
                Causality::Input | Causality::Tunable => {}
            }
            let (channel, name, causality) = (v.channel.clone(), v.name.clone(), v.causality);
            if causality == Causality::Tunable {
                // Applied to the run as it is (before initialization too: a fixed parameter
                // that prepares the scenario again re-applies it).
                self.sim
                    .set_parameter(&channel, *x)
                    .map_err(|e| e.to_string())?;
            } else {
                self.sim
                    .set_input(&channel, *x)
                    .map_err(|e| format!("`{name}`: {e}"))?;
            }
            self.held[*vr as usize] = *x;
            self.set[*vr as usize] = true;
        }
        Ok(())
    }

    /// FMU time now [s].
    pub fn time(&self) -> f64 {
        self.start + self.sim.time()
    }

    /// `fmi2DoStep`: from the current communication point `t` (the instance's time) by `h`,
    /// a whole number of the model's output intervals (`Simulation::step_to`). A step past the
    /// scenario's end is refused before anything is stepped.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Fail> {
        if self.phase != Phase::Stepping {
            return Err(format!("fmi2DoStep in phase {:?}", self.phase));
        }
        let dt = self.sim.interval();
        let now = self.time();
        if !t.is_finite() || (t - now).abs() > 1e-3 * dt {
            return Err(format!(
                "communication point {t} s is not the FMU's time {now} s"
            ));
        }
        let n = (h / dt).round();
        if !(h > 0.0) || n < 1.0 || (h - n * dt).abs() > 1e-6 * dt {
            return Err(format!(
                "communication step {h} s is not a positive whole number of the model's output \
                 interval {dt} s"
            ));
        }
        let target = self.sim.time() + n * dt;
        if target > self.sim.duration() + 0.5 * dt {
            return Err(format!(
                "a step to {} s goes past the scenario's end at {} s (its duration): export \
                 the FMU with `--set duration=...`",
                t + h,
                self.start + self.sim.duration()
            ));
        }
        if let Err(e) = self.sim.step_to(target) {
            self.phase = Phase::Failed;
            return Err(format!("step from {t} s: {e}"));
        }
        self.last_successful = self.time();
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn state(&self) -> State {
        State {
            snap: self.sim.snapshot(),
            held: self.held.clone(),
            set: self.set.clone(),
            phase: self.phase,
            last_successful: self.last_successful,
        }
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&mut self, s: &State) -> Result<(), Fail> {
        self.sim.restore(&s.snap).map_err(|e| e.to_string())?;
        self.held.clone_from(&s.held);
        self.set.clone_from(&s.set);
        self.phase = s.phase;
        self.last_successful = s.last_successful;
        Ok(())
    }
}
