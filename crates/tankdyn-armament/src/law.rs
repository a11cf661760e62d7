//! The stabiliser's control law (S0.7), one axis at a time: the angle loop and the PI rate
//! loop with anti-windup. The built-in stabiliser evaluates these functions inside the
//! equations of motion (continuous: the integral is a state of the RK4 integration); the
//! sampled form [`SampledLaw`] runs the same functions between output intervals, with the
//! integral advanced by forward Euler over the sample interval — the law a controller outside
//! the model (a master loop, a controller FMU) closes through the command inputs
//! `gun_valve_command` and `turret_motor_command`, fed only by the measured signals.
//!
//! Units: angles [rad], rates [rad/s]; the command is the axis drive's (elevation: servo-valve
//! spool fraction [-] of a hydraulic drive, N·m of a torque drive; azimuth: motor torque at the
//! motor shaft [N·m]).

use serde::{Deserialize, Serialize};

use crate::model::ArmamentModel;
use crate::spec::{GunDriveKind, LoopSpec};

/// The angle loop: rate demand ω_d = sat(K_a·(reference − estimate) + reference_rate,
/// rate_limit) [rad/s], from the reference angle and rate in space and the ∫gyro estimate.
#[inline(always)]
pub fn rate_demand(
    angle_gain: f64,
    reference: f64,
    estimate: f64,
    reference_rate: f64,
    rate_limit: f64,
) -> f64 {
    let e = reference - estimate;
    (angle_gain * e + reference_rate).clamp(-rate_limit, rate_limit)
}

/// The PI rate loop on the rate error `ew` = ω_d − gyro [rad/s]: command
/// u = sat(K_p·ew + I + ff, limit) and the integral's rate dI/dt = K_i·ew, held at 0 while the
/// unlimited command exceeds the limit in the direction of the error (anti-windup).
#[inline(always)]
pub fn rate_loop(kp: f64, ki: f64, ew: f64, integral: f64, ff: f64, limit: f64) -> (f64, f64) {
    let raw = kp * ew + integral + ff;
    let u = raw.clamp(-limit, limit);
    let di = if (raw > limit && ew > 0.0) || (raw < -limit && ew < 0.0) {
        0.0
    } else {
        ki * ew
    };
    (u, di)
}

/// One axis of the law with its gains and the drive's command limit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisLaw {
    /// K_a [1/s].
    pub angle_gain: f64,
    /// K_p [command per rad/s].
    pub rate_kp: f64,
    /// K_i [command per rad].
    pub rate_ki: f64,
    /// Limit of the rate demand [rad/s].
    pub rate_limit: f64,
    /// Limit of the command (spool ±1, or the drive's torque limit [N·m]).
    pub command_limit: f64,
}

impl AxisLaw {
    pub fn new(l: &LoopSpec, command_limit: f64) -> Self {
        Self {
            angle_gain: l.angle_gain,
            rate_kp: l.rate_kp,
            rate_ki: l.rate_ki,
            rate_limit: l.rate_limit,
            command_limit,
        }
    }
}

/// What one axis of the law reads at a sample: the reference angle [rad] and rate [rad/s] in
/// space, the ∫gyro angle estimate [rad] and the rate gyro's reading [rad/s].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AxisMeasured {
    pub reference: f64,
    pub reference_rate: f64,
    pub gyro_angle: f64,
    pub gyro: f64,
}

/// The law of both axes sampled at interval `dt`: at each sample the command from the
/// measured signals and the integral so far, then the integral advanced by
/// dI/dt·dt (forward Euler); the command is held until the next sample. Without the
/// feed-forward (S0.11), which needs the valve's elevation-dependent flow gain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampledLaw {
    pub elevation: AxisLaw,
    pub azimuth: AxisLaw,
    /// The rate-loop integrals [elevation, azimuth] (command units).
    #[serde(default)]
    pub integral: [f64; 2],
}

impl SampledLaw {
    /// The built-in stabiliser's gains and command limits of `model`, integrals at 0.
    pub fn of(model: &ArmamentModel) -> Self {
        let sp = &model.spec;
        let el_limit = match sp.gun.drive.kind {
            GunDriveKind::Hydraulic => 1.0,
            GunDriveKind::Torque => sp.gun.drive.torque.as_ref().map_or(0.0, |t| t.limit),
        };
        Self {
            elevation: AxisLaw::new(&sp.stabiliser.elevation, el_limit),
            azimuth: AxisLaw::new(&sp.stabiliser.azimuth, sp.turret.drive.torque_limit),
            integral: [0.0; 2],
        }
    }

    /// The commands [elevation, azimuth] at this sample; advances the integrals by `dt` [s].
    pub fn command(&mut self, el: &AxisMeasured, az: &AxisMeasured, dt: f64) -> [f64; 2] {
        let mut u = [0.0; 2];
        for (k, (law, m)) in [(&self.elevation, el), (&self.azimuth, az)]
            .into_iter()
            .enumerate()
        {
            let wd = rate_demand(
                law.angle_gain,
                m.reference,
                m.gyro_angle,
                m.reference_rate,
                law.rate_limit,
            );
            let (c, di) = rate_loop(
                law.rate_kp,
                law.rate_ki,
                wd - m.gyro,
                self.integral[k],
                0.0,
                law.command_limit,
            );
            u[k] = c;
            self.integral[k] += di * dt;
        }
        u
    }
}
