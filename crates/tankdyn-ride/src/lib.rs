//! The hull ride model of seed 000 (S0.8, S0.9): the sprung hull in bounce, pitch and roll on
//! linear road-wheel springs and dampers whose lower ends (the "earth plates") follow the
//! terrain under each wheel.
//!
//! * [`RideParams`] — what a vehicle reduces to (mass, inertia with the product term, wheels).
//! * [`RideModel`] — the compiled matrices M, C, K (derived from the energies (7)–(9)), static
//!   equilibrium, [`Mode`]s and frequency response.
//! * [`RideSim`] — the exact-discretisation time integration as a stepper that owns its model,
//!   road input ([`CourseInput`]) and state: one output interval per call, [`RideState`]
//!   snapshots, a run-time guard on the state ([`STATE_BOUNDS`]).
//! * [`simulate`] — a whole run driven by a [`WheelInput`], streamed to a recorder.

mod course;
mod model;
mod params;
mod sim;

pub use course::{CourseInput, CourseMemory};
pub use model::{Mode, Motion, RideModel, RoadInput};
pub use params::{RideInertia, RideParams, RideWheel};
pub use sim::{
    Discretisation, HULL_CHANNELS, HullPoint, InputMemory, RideSim, RideState, RunReport,
    STATE_BOUNDS, SimOptions, WheelInput, channels, simulate,
};

use tankdyn_core::Violation;

/// Errors of the ride model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RideError {
    #[error("invalid ride-model parameters: {}", join(.0))]
    Invalid(Vec<Violation>),
    #[error("invalid run options: {0}")]
    Options(String),
    #[error("the solution became non-finite at t = {time} s in channel `{quantity}`")]
    NonFinite { time: f64, quantity: String },
    #[error(
        "the hull state left its bound at t = {time} s: `{quantity}` = {value:e} {unit}, beyond ±{bound:e} {unit} (the run diverged or its input is unphysical)"
    )]
    OutOfBounds {
        time: f64,
        quantity: String,
        value: f64,
        bound: f64,
        unit: String,
    },
}

fn join(v: &[Violation]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}
