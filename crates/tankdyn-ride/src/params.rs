//! The parameters of the seed-000 hull ride model (S0.8, S0.9), as the vehicle reduces to.

use serde::{Deserialize, Serialize};
use tankdyn_core::{Checker, Violation, bounds};

/// Hull inertia for the ride model, about the sprung-mass CG, in the hull frame
/// (ISO 8855: X forward, Y left, Z up) [kg·m²].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideInertia {
    /// J_xx, roll inertia (seed 000: I_Y_K, about its longitudinal axis y) [kg·m²].
    pub roll: f64,
    /// J_yy, pitch inertia (seed 000: I_X_K, about its lateral axis x) [kg·m²].
    pub pitch: f64,
    /// J_xy, the roll–pitch element of the inertia *tensor* (= −∫x·y dm) [kg·m²].
    /// Seed 000's "moment of deviation" I_YX = ∫x·y dm = −J_xy.
    pub product: f64,
}

/// One road-wheel station of the ride model: a vertical spring and damper between the hull
/// and the "earth plate" under the wheel (seed 000, S0.9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideWheel {
    /// Forward position of the wheel's ground contact relative to the sprung-mass CG [m]
    /// (seed 000: y_i).
    pub x: f64,
    /// Leftward position relative to the sprung-mass CG [m] (seed 000: x_i). y ≥ 0 runs on the
    /// left track's profile, y < 0 on the right one.
    pub y: f64,
    /// Vertical wheel rate k_i at the wheel, linearised about static equilibrium [N/m].
    pub k: f64,
    /// Vertical damping c_i at the wheel [N·s/m]; 0 for a station without a damper.
    pub c: f64,
}

/// The effective seed-000 model: mass, inertia and wheel stations (the `ride3` section of
/// `tankdyn vehicle show --format json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideParams {
    /// Sprung mass m (hull with turret and gun) [kg].
    pub mass: f64,
    pub inertia: RideInertia,
    pub wheels: Vec<RideWheel>,
}

impl RideParams {
    /// All broken rules at once; paths relative to this struct. Every number is checked
    /// against the bound of its kind ([`tankdyn_core::bounds`]), so that the matrices built
    /// from them (k·x², m) stay finite.
    pub fn validate(&self) -> Vec<Violation> {
        use bounds::{DAMPING, INERTIA, MASS, POSITION, STIFFNESS};
        let mut c = Checker::new();
        MASS.positive(&mut c, "mass", self.mass);
        INERTIA.positive(&mut c, "inertia.roll", self.inertia.roll);
        INERTIA.positive(&mut c, "inertia.pitch", self.inertia.pitch);
        INERTIA.signed(&mut c, "inertia.product", self.inertia.product);
        let i = &self.inertia;
        if i.roll > 0.0 && i.pitch > 0.0 && i.roll * i.pitch - i.product * i.product <= 0.0 {
            c.push(
                "inertia",
                format!(
                    "must be positive definite: roll·pitch − product² = {} ≤ 0",
                    i.roll * i.pitch - i.product * i.product
                ),
            );
        }
        if self.wheels.is_empty() {
            c.push("wheels", "needs at least one road wheel");
        }
        for (n, w) in self.wheels.iter().enumerate() {
            let p = format!("wheels[{n}]");
            POSITION.signed(&mut c, &format!("{p}.x"), w.x);
            POSITION.signed(&mut c, &format!("{p}.y"), w.y);
            STIFFNESS.positive(&mut c, &format!("{p}.k"), w.k);
            DAMPING.non_negative(&mut c, &format!("{p}.c"), w.c);
        }
        if c.is_ok() {
            // Bounce, pitch and roll must all be restrained: the wheel lever vectors
            // [1, −x, y] must span R³.
            let mut k = [[0.0f64; 3]; 3];
            for w in &self.wheels {
                let b = [1.0, -w.x, w.y];
                for r in 0..3 {
                    for s in 0..3 {
                        k[r][s] += w.k * b[r] * b[s];
                    }
                }
            }
            let det = k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1])
                - k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0])
                + k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0]);
            let scale = k[0][0] * k[1][1] * k[2][2];
            if det <= 1e-12 * scale.abs() {
                c.push(
                    "wheels",
                    "do not restrain bounce, pitch and roll: wheels must not all lie on one line",
                );
            }
        }
        c.violations
    }
}
