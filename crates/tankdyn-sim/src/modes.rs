//! Natural frequencies, damping and mode shapes of the hull ride model, as results.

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

