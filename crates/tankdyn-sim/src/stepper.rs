//! The ride model and the armament it carries as one stepper: the one place where the two are
//! coupled (one-way: the hull steps one output interval, then the armament follows it to the
//! same time on the hull's sample).
//!
//! [`RideStepper`] owns everything of a run (the ride model, the road, the armament, their
//! states), so it is `Send + 'static`: a caller steps it, reads the sample, sets the declared
//! inputs between steps, takes [`RideStepper::snapshot`]s and restores them.
//! [`crate::ride::simulate`] is a `RideStepper` driven to the end into a recorder.

use std::ops::ControlFlow;
use std::sync::Arc;

use tankdyn_armament::{ArmamentError, ArmamentStepper, HullChannels, Input, StabilisationSummary};
use tankdyn_core::{Channel, Recorder};
use tankdyn_ride::{CourseInput, CourseMemory, RideError, RideSim, RideState, RunReport};

use crate::armament::ArmamentSetup;
use crate::ride::RideSetup;

/// Why a coupled ride run cannot go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// The ride model: bad options, a non-finite sample, a state beyond its bounds.
    #[error(transparent)]
    Ride(#[from] RideError),
    /// The armament: a non-finite state or hull input, a refused input value.
    #[error("armament: {0}")]
    Armament(#[from] ArmamentError),
    /// `set_input` with a name that is not among [`RideStepper::inputs`].
    #[error("no input `{name}` in this run (inputs: {known})")]
    UnknownInput { name: String, known: String },
    /// `restore` with a snapshot of a run with other channels or no armament.
    #[error("the snapshot is of another run (its channels differ)")]
    ForeignSnapshot,
}

impl StepError {
    /// The time [s] and the quantity (channel or state) named by the error, when it has them.
    pub fn located(&self) -> (Option<f64>, Option<String>) {
        match self {
            StepError::Ride(RideError::NonFinite { time, quantity })
            | StepError::Ride(RideError::OutOfBounds { time, quantity, .. }) => {
                (Some(*time), Some(quantity.clone()))
            }
            StepError::Armament(ArmamentError::NonFinite { time, quantity })
            | StepError::Armament(ArmamentError::HullNotFinite { time, quantity }) => {
                (Some(*time), Some(quantity.to_string()))
            }
            _ => (None, None),
        }
    }
}

impl From<&StepError> for crate::SimError {
    /// A run failure with its time and quantity (an unknown input or a foreign snapshot is the
    /// caller's mistake: bad input).
    fn from(e: &StepError) -> Self {
        match e {
            StepError::UnknownInput { .. }
            | StepError::ForeignSnapshot
            | StepError::Armament(ArmamentError::Input { .. }) => {
                crate::SimError::input(e.to_string())
            }
            _ => {
                let (time, quantity) = e.located();
                crate::SimError::Run(crate::RunFailure {
                    message: e.to_string(),
                    time,
                    element: None,
                    quantity,
                })
            }
        }
    }
}

impl From<StepError> for crate::SimError {
    fn from(e: StepError) -> Self {
        (&e).into()
    }
}

/// The armament riding on the hull: its stepper and where its hull quantities sit in the
/// ride model's sample.
#[derive(Clone)]
struct Carried {
    stepper: ArmamentStepper,
    hull: HullChannels,
}

/// One ride-model run, with the armament when the scenario has one, stepped one output
/// interval at a time. Starts at t = 0 with its first sample computed ([`RideStepper::sample`]).
///
/// The sample is the ride model's channels, then the armament's
/// ([`tankdyn_armament::coupled_channels`]). `Send + 'static`; no allocation per step.
pub struct RideStepper {
    ride: RideSim<CourseInput>,
    arm: Option<Carried>,
    channels: Vec<Channel>,
    /// The sample at the current time.
    sample: Vec<f64>,
    /// Channels of the ride model (the first part of the sample).
    n_ride: usize,
}

/// A snapshot of a [`RideStepper`]: restoring it replays the run from there bit for bit
/// (ride state and road cursor, the armament's state, friction modes, noise generator, held
/// inputs and running error statistics, the current sample).
#[derive(Clone)]
pub struct RideSnapshot {
    ride: RideState<CourseMemory>,
    arm: Option<ArmamentStepper>,
    sample: Vec<f64>,
}

impl RideStepper {
    /// The run of a prepared scenario at t = 0 (the ride model in static equilibrium on the
    /// road, the armament started on that sample). `armament`: the scenario's, or `None` for
    /// the hull alone.
    pub fn new(setup: &RideSetup, armament: Option<&ArmamentSetup>) -> Result<Self, StepError> {
        let ride = RideSim::new(Arc::clone(&setup.model), setup.input(), &setup.opts)?;
        let n_ride = ride.channels().len();
        let (arm, channels) = match armament {
            Some(a) => {
                let hull = HullChannels::find(ride.channels())?;
                let stepper = ArmamentStepper::new(Arc::clone(&a.model), &a.run)?;
                (
                    Some(Carried { stepper, hull }),
                    tankdyn_armament::coupled_channels(ride.channels()),
                )
            }
            None => (None, ride.channels().to_vec()),
        };
        let mut s = Self {
            sample: vec![0.0; channels.len()],
            channels,
            ride,
            arm,
            n_ride,
        };
        let t = s.ride.output(&mut s.sample[..n_ride])?;
        s.follow(t)?;
        Ok(s)
    }

    /// The armament follows the hull sample now in `sample` to time `t`.
    #[inline]
    fn follow(&mut self, t: f64) -> Result<(), StepError> {
        if let Some(c) = &mut self.arm {
            let (hull, out) = self.sample.split_at_mut(self.n_ride);
            c.stepper.advance(t, &c.hull.sample(hull), out)?;
        }
        Ok(())
    }

    /// The output channels, in the order of [`RideStepper::sample`].
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The sample at the current time, one value per channel.
    pub fn sample(&self) -> &[f64] {
        &self.sample
    }

    /// The current time [s]: output intervals taken × output interval.
    pub fn time(&self) -> f64 {
        self.ride.time()
    }

    /// Output intervals taken since t = 0.
    pub fn intervals(&self) -> u64 {
        self.ride.intervals()
    }

    /// Output intervals of the scenario's whole run (its `duration`).
    pub fn run_intervals(&self) -> u64 {
        self.ride.run_intervals()
    }

    /// Output interval [s].
    pub fn output_interval(&self) -> f64 {
        self.ride.options().output_dt
    }

    /// Advances one output interval (hull, then armament); the new sample is in
    /// [`RideStepper::sample`]. Returns the new time [s]. On an error the run cannot go on
    /// (restore a snapshot to continue from before it).
    pub fn step(&mut self) -> Result<f64, StepError> {
        let t = self.ride.step(&mut self.sample[..self.n_ride])?;
        self.follow(t)?;
        Ok(t)
    }

    /// Advances `intervals` output intervals, handing every new sample to `rec` (no `begin`);
    /// stops early when the recorder asks to.
    pub fn run<R: Recorder + ?Sized>(
        &mut self,
        intervals: u64,
        rec: &mut R,
    ) -> Result<ControlFlow<()>, StepError> {
        if self.arm.is_none() {
            // The hull alone: the ride model's own loop, keeping the current sample.
            let mut tee = Tee {
                sample: &mut self.sample,
                inner: rec,
            };
            return Ok(self.ride.run(intervals, &mut tee)?);
        }
        for _ in 0..intervals {
            let t = self.step()?;
            if rec.record(t, &self.sample).is_break() {
                return Ok(ControlFlow::Break(()));
            }
        }
        Ok(ControlFlow::Continue(()))
    }

    /// The inputs a caller may set between steps (the armament's: the gunner's reference
    /// rates and, under `control = "external"`, the drive commands), with units. None for the
    /// hull alone.
    pub fn inputs(&self) -> Vec<Channel> {
        self.arm
            .as_ref()
            .map(|c| c.stepper.inputs())
            .unwrap_or_default()
    }

    /// Sets the input `name` to `value` (held from the current time until set again).
    pub fn set_input(&mut self, name: &str, value: f64) -> Result<(), StepError> {
        if let (Some(i), Some(c)) = (Input::from_name(name), &mut self.arm) {
            return Ok(c.stepper.set_input(i, value)?);
        }
        let known: Vec<String> = self.inputs().into_iter().map(|c| c.name).collect();
        Err(StepError::UnknownInput {
            name: name.to_string(),
            known: if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            },
        })
    }

    /// The value input `name` holds now, if there is such an input.
    pub fn input(&self, name: &str) -> Option<f64> {
        let c = self.arm.as_ref()?;
        Some(c.stepper.sim().input(Input::from_name(name)?))
    }

    /// The run state now (a copy; allocates).
    pub fn snapshot(&self) -> RideSnapshot {
        RideSnapshot {
            ride: self.ride.snapshot(),
            arm: self.arm.as_ref().map(|c| c.stepper.clone()),
            sample: self.sample.clone(),
        }
    }

    /// Puts the run back to `snap`, taken from this run or another prepared from the same
    /// scenario: the next steps give the samples that followed the snapshot, bit for bit.
    pub fn restore(&mut self, snap: &RideSnapshot) -> Result<(), StepError> {
        if snap.sample.len() != self.sample.len() || snap.arm.is_some() != self.arm.is_some() {
            return Err(StepError::ForeignSnapshot);
        }
        self.ride.restore(&snap.ride);
        if let (Some(c), Some(a)) = (&mut self.arm, &snap.arm) {
            c.stepper.clone_from(a);
        }
        self.sample.copy_from_slice(&snap.sample);
        Ok(())
    }

    /// What the ride model did so far (steps, samples, lift-off samples).
    pub fn report(&self) -> RunReport {
        self.ride.report()
    }

    /// The stabilisation summary so far, when the armament runs.
    pub fn armament_summary(&self) -> Option<&StabilisationSummary> {
        self.arm.as_ref().map(|c| c.stepper.summary())
    }

    /// The ride model's stepper.
    pub fn ride(&self) -> &RideSim<CourseInput> {
        &self.ride
    }

    /// The armament's stepper, when it runs.
    pub fn armament(&self) -> Option<&ArmamentStepper> {
        self.arm.as_ref().map(|c| &c.stepper)
    }
}

/// Copies each sample into the stepper's current sample and passes it on.
struct Tee<'a, R: Recorder + ?Sized> {
    sample: &'a mut [f64],
    inner: &'a mut R,
}

impl<R: Recorder + ?Sized> Recorder for Tee<'_, R> {
    fn begin(&mut self, channels: &[Channel]) {
        self.inner.begin(channels);
    }
    #[inline(always)]
    fn record(&mut self, t: f64, values: &[f64]) -> ControlFlow<()> {
        self.sample.copy_from_slice(values);
        self.inner.record(t, values)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_stepper_can_move_to_another_thread() {
        fn send_static<T: Send + 'static>() {}
        send_static::<super::RideStepper>();
        send_static::<super::RideSnapshot>();
    }
}
