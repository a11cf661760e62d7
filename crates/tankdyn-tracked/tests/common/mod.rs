#![allow(dead_code)]
use tankdyn_spec::builtin::{self, BuiltinResolver};
use tankdyn_spec::{VehicleSpec, load_vehicle};

pub fn t72() -> VehicleSpec {
    builtin_vehicle("t72")
}

/// A built-in vehicle (`t72`, `marder`, `m113`).
pub fn builtin_vehicle(name: &str) -> VehicleSpec {
    load_vehicle(
        &format!("builtin:{name}.toml"),
        builtin::text(name).unwrap(),
        &BuiltinResolver,
        &[],
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
    .spec
}
