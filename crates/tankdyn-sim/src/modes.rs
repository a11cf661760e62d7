//! Natural frequencies, damping and mode shapes of the hull ride model, and its frequency
//! response to road input, as results.

use serde_json::json;
use tankdyn_ride::RideModel;

/// The modes as the JSON of `tankdyn modes --format json`.
pub fn modes_json(model: &RideModel) -> serde_json::Value {
    json!(model
        .modes()
        .iter()
        .map(|m| json!({
            "undamped_hz": m.undamped_hz,
            "damped_hz": m.damped_hz,
            "damping_ratio": m.damping_ratio,
            "dominant": m.dominant,
            "shape": {"z": m.shape[0], "pitch": m.shape[1], "roll": m.shape[2]},
            "energy_share": {"bounce": m.energy_share[0], "pitch": m.energy_share[1], "roll": m.energy_share[2]},
        }))
        .collect::<Vec<_>>())
}

/// The hull ride model's response to a unit road amplitude (`tankdyn frf`, `tankdyn.frf`) of
/// a vehicle: the hull's and that of every hull point of the vehicle.
pub struct FrequencyResponse<'a> {
    model: &'a RideModel,
    vehicle: &'a tankdyn_spec::VehicleSpec,
    /// Sprung-mass CG [m], vehicle frame.
    cg: [f64; 3],
}

impl<'a> FrequencyResponse<'a> {
    pub fn new(model: &'a RideModel, vehicle: &'a tankdyn_spec::VehicleSpec) -> Self {
        let (_, cg, _) = vehicle.ride_body();
        Self { model, vehicle, cg }
    }

    /// At `f` [Hz]: returns [bounce z [m/m], pitch θ [rad/m], roll φ [rad/m]]
    /// ([`RideModel::frequency_response`]); `points` gets the vertical acceleration
    /// [(m/s²)/m] of every hull point, in the order of `vehicle.points` (cleared first): a
    /// point at (x, y) from the sprung-mass CG moves by z − x·θ + y·φ (MODEL.md §2.1), its
    /// acceleration is −ω² times that (ω = 2πf).
    pub fn at(
        &self,
        f: f64,
        input: tankdyn_ride::RoadInput,
        points: &mut Vec<nalgebra::Complex<f64>>,
    ) -> [nalgebra::Complex<f64>; 3] {
        let h = self.model.frequency_response(f, input);
        let w2 = (2.0 * std::f64::consts::PI * f).powi(2);
        points.clear();
        points.extend(self.vehicle.points.iter().map(|p| {
            let (x, y) = (p.at[0] - self.cg[0], p.at[1] - self.cg[1]);
            (h[0] - h[1] * x + h[2] * y) * (-w2)
        }));
        [h[0], h[1], h[2]]
    }
}
