//! Vehicles shared by the ride-model tests.

use tankdyn_ride::{RideInertia, RideParams, RideWheel};

/// A deliberately unsymmetric vehicle: uneven stations, dampers on some, product of inertia.
pub fn lopsided() -> RideParams {
    let xs = [2.1, 1.3, 0.4, -0.5, -1.3, -2.2];
    let mut wheels = Vec::new();
    for (side, y) in [(0, 1.4), (1, -1.35)] {
        for (i, &x) in xs.iter().enumerate() {
            let c = if i == 0 || i == 1 || i == 5 {
                2.5e4
            } else {
                0.0
            };
            let k = 2.4e5 * (1.0 + 0.05 * i as f64) * if side == 0 { 1.0 } else { 1.03 };
            wheels.push(RideWheel {
                x: x + 0.05 * side as f64,
                y,
                k,
                c,
            });
        }
    }
    RideParams {
        mass: 34_000.0,
        inertia: RideInertia {
            roll: 30_000.0,
            pitch: 100_000.0,
            product: 4_000.0,
        },
        wheels,
    }
}
