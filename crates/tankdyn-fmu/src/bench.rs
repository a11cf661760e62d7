//! The cost of the FMU's `fmi2DoStep` against a plain [`Simulation::step_to`] of the same
//! scenario, side by side in one process (`tankdyn bench fmu FILE.fmu`, docs/benchmarks.md):
//! the FMU is opened as a master opens it (`tankdyn_fmi::Fmu`: unzipped, its binary loaded),
//! the plain simulation is prepared from the same `resources/`. Each mode steps the same
//! number of output intervals from run time 0; only the stepping loop is timed.

use std::path::Path;
use std::time::Instant;

use tankdyn_fmi::Fmu;
use tankdyn_sim::{Result, SimError};

/// Which loops to run (all by default; one alone for instruction counts under callgrind).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// `Simulation::step_to(t_k)` per interval.
    Plain,
    /// `fmi2DoStep(t_k, Δt)` through the FMU's binary.
    DoStep,
    /// `fmi2DoStep` and `fmi2GetReal` of every output, as a master that records them.
    DoStepGet,
}

impl Mode {
    pub const ALL: [Mode; 3] = [Mode::Plain, Mode::DoStep, Mode::DoStepGet];

    pub fn name(self) -> &'static str {
        match self {
            Mode::Plain => "plain step_to",
            Mode::DoStep => "fmi2DoStep",
            Mode::DoStepGet => "fmi2DoStep + fmi2GetReal(all outputs)",
        }
    }
}

/// Wall time per step of one mode [s]: the median and the minimum over the repetitions.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub mode: Mode,
    pub median: f64,
    pub min: f64,
}

/// Steps `steps` output intervals `repeat` times in each of `modes`.
pub fn do_step_cost(
    fmu_file: &Path,
    steps: usize,
    repeat: usize,
    modes: &[Mode],
) -> Result<(f64, Vec<Timing>)> {
    let fmu =
        Fmu::open(fmu_file).map_err(|e| SimError::input(format!("{}: {e}", fmu_file.display())))?;
    let resources = fmu.dir.join("resources");
    let probe = crate::model::load(&resources)?;
    let dt = probe.sim.interval();
    if steps as f64 * dt > probe.sim.duration() + 0.5 * dt {
        return Err(SimError::input(format!(
            "--steps {steps}: {} s is past the FMU's duration of {} s",
            steps as f64 * dt,
            probe.sim.duration()
        )));
    }
    let outs: Vec<u32> = probe
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == crate::model::Causality::Output)
        .map(|(i, _)| i as u32)
        .collect();
    let mut buf = vec![0.0; outs.len()];
    let call = |e: tankdyn_fmi::FmuError| SimError::run(e.to_string());
    let mut out = Vec::new();
    for &mode in modes {
        let mut per_step = Vec::with_capacity(repeat);
        for _ in 0..repeat.max(1) {
            let wall = match mode {
                Mode::Plain => {
                    let mut sim = crate::model::load(&resources)?.sim;
                    sim.settle()?;
                    let t = Instant::now();
                    for k in 1..=steps {
                        sim.step_to(k as f64 * dt)?;
                    }
                    t.elapsed().as_secs_f64()
                }
                Mode::DoStep | Mode::DoStepGet => {
                    let mut s = fmu.instantiate("bench").map_err(call)?;
                    s.initialize(0.0).map_err(call)?;
                    let get = mode == Mode::DoStepGet;
                    let t = Instant::now();
                    for k in 0..steps {
                        s.do_step(k as f64 * dt, dt).map_err(call)?;
                        if get {
                            s.get_real(&outs, &mut buf).map_err(call)?;
                        }
                    }
                    t.elapsed().as_secs_f64()
                }
            };
            per_step.push(wall / steps.max(1) as f64);
        }
        per_step.sort_by(f64::total_cmp);
        out.push(Timing {
            mode,
            median: per_step[per_step.len() / 2],
            min: per_step[0],
        });
    }
    Ok((dt, out))
}
