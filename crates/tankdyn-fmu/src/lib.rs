//! # tankdyn-fmu: tankdyn as an FMI 2.0 co-simulation FMU
//!
//! The C functions of the FMI 2.0 standard for co-simulation, written over
//! [`tankdyn_sim::Simulation`] (the one stepping interface of every model kind), and the
//! `modelDescription.xml` that describes them. `tankdyn fmu SCENARIO --out FILE.fmu` packs
//! this library's shared object (`libtankdyn_fmu.so`, built by `cargo build --release
//! --workspace`) as `binaries/linux64/tankdyn.so` with the scenario in `resources/`
//! (docs/fmu.md).
//!
//! - `fmi2Instantiate` reads `resources/tankdyn_fmu.toml` (the scenario file and its
//!   overrides), prepares the simulation and checks the GUID ([`model::guid`]).
//! - Variables ([`model::variables`]): the simulation's inputs that it accepts (value
//!   references first), then every output channel, with the units of `docs/channels.md`.
//! - `fmi2DoStep(t, h)`: `Simulation::step_to(t + h)`; `h` may change from step to step but
//!   is a whole number of the scenario's output interval (the model's step).
//! - `fmi2GetFMUstate` / `fmi2SetFMUstate` / `fmi2FreeFMUstate`: `Simulation::snapshot` and
//!   `restore` (bit-for-bit repeatable).
//! - Every failure goes through the master's logger with `fmi2Error`; every entry point
//!   catches panics.

pub use tankdyn_fmi::ffi;
pub mod bench;
pub mod instance;
pub mod model;

mod api;
pub use api::*;
