//! Description files for the Python package: the embedded built-in scenarios and a resolver
//! that reads includes and vehicle files from disk.
//!
//! The list of built-in scenarios is a twin of `tankdyn_sim::files::SCENARIOS` until the
//! package is built on `tankdyn-sim`; files are read by `tankdyn-spec`'s safe reader.

use std::path::Path;

use tankdyn_spec::builtin;

/// Built-in scenarios: (name, file text).
pub const SCENARIOS: &[(&str, &str)] = &[
    (
        "t72_class_d_20kmh",
        include_str!("../../../scenarios/t72_class_d_20kmh.toml"),
    ),
    (
        "t72_platform",
        include_str!("../../../scenarios/t72_platform.toml"),
    ),
    (
        "t72_half_round",
        include_str!("../../../scenarios/t72_half_round.toml"),
    ),
    (
        "t72_sine_roll",
        include_str!("../../../scenarios/t72_sine_roll.toml"),
    ),
    (
        "t72_stab_class_d_on",
        include_str!("../../../scenarios/t72_stab_class_d_on.toml"),
    ),
    (
        "t72_stab_class_d_off",
        include_str!("../../../scenarios/t72_stab_class_d_off.toml"),
    ),
    (
        "t72_stab_class_d_ff",
        include_str!("../../../scenarios/t72_stab_class_d_ff.toml"),
    ),
    (
        "t72_stab_platform",
        include_str!("../../../scenarios/t72_stab_platform.toml"),
    ),
    (
        "t72_stab_slew",
        include_str!("../../../scenarios/t72_stab_slew.toml"),
    ),
    (
        "t72_stab_ratio",
        include_str!("../../../scenarios/t72_stab_ratio.toml"),
    ),
    (
        "t72_mb_class_d_10kmh",
        include_str!("../../../scenarios/t72_mb_class_d_10kmh.toml"),
    ),
    (
        "t72_mb_class_d_20kmh",
        include_str!("../../../scenarios/t72_mb_class_d_20kmh.toml"),
    ),
    (
        "t72_mb_class_d_30kmh",
        include_str!("../../../scenarios/t72_mb_class_d_30kmh.toml"),
    ),
    (
        "t72_mb_platform",
        include_str!("../../../scenarios/t72_mb_platform.toml"),
    ),
    (
        "t72_mb_half_round",
        include_str!("../../../scenarios/t72_mb_half_round.toml"),
    ),
    (
        "t72_mb_sprocket_speed",
        include_str!("../../../scenarios/t72_mb_sprocket_speed.toml"),
    ),
];

/// The scenario run when none is named.
pub const DEFAULT_SCENARIO: &str = "t72_class_d_20kmh";

/// Includes and vehicle files on disk: the project's one resolver (regular files of bounded
/// size only, cycles named; `builtin:` names resolved by the loader).
pub use tankdyn_spec::FsResolver;

/// (display name, text) of a built-in file, else of the file at path `name`.
fn source(
    name: &str,
    builtin: Option<(&str, &str)>,
    what: &str,
    builtins: &[&str],
) -> Result<(String, String), String> {
    if let Some((n, t)) = builtin {
        return Ok((format!("builtin:{n}.toml"), t.to_string()));
    }
    tankdyn_spec::read_text_file(Path::new(name), tankdyn_spec::MAX_FILE_BYTES)
        .map(|t| (name.to_string(), t))
        .map_err(|e| {
            format!(
                "cannot read the {what} file ({e}); built-in {what}s are: {}",
                builtins.join(", ")
            )
        })
}

/// (display name, text) of a built-in vehicle or a vehicle file.
pub fn vehicle_source(name: &str) -> Result<(String, String), String> {
    let stem = name.strip_suffix(".toml").unwrap_or(name);
    let builtin = (!name.ends_with(".toml"))
        .then(|| builtin::text(name).map(|t| (stem, t)))
        .flatten();
    source(name, builtin, "vehicle", builtin::VEHICLES)
}

/// (display name, text) of a built-in scenario or a scenario file.
pub fn scenario_source(name: &str) -> Result<(String, String), String> {
    let builtin = SCENARIOS.iter().find(|(n, _)| *n == name).copied();
    let names: Vec<&str> = SCENARIOS.iter().map(|s| s.0).collect();
    source(name, builtin, "scenario", &names)
}
