//! `model = "multibody"` and its `[multibody]` table: defaults, and every rule broken reported
//! with file, line, key and rule.

use tankdyn_spec::builtin::BuiltinResolver;
use tankdyn_spec::{ColumnRef, DriveKind, DriveSource, ModelKind, TrackSide, load_scenario};

fn load(text: &str, sets: &[&str]) -> Result<tankdyn_spec::LoadedScenario, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scenario("mb.toml", text, &BuiltinResolver, &sets).map_err(|e| e.to_string())
}

const BASE: &str =
    "name = \"mb\"\nmodel = \"multibody\"\nduration = 1.0\noutput_rate = 200.0\nspeed = 2.0\n";

#[test]
fn multibody_defaults() {
    let sc = load(BASE, &[]).unwrap();
    assert_eq!(sc.spec.model, ModelKind::Multibody);
    let mb = sc.spec.multibody_spec();
    assert_eq!(mb.settle_time, 1.0);
    assert_eq!(mb.step, 1e-3);
    assert_eq!(mb.tolerance, 1e-6);
    assert_eq!(mb.sides, vec![TrackSide::Left, TrackSide::Right]);
    assert_eq!(mb.drive.kind, DriveKind::SpeedTarget);
    assert!(mb.drive_from_speed());
    assert_eq!(mb.analysis_start(), 1.5);
}

#[test]
fn measured_sprocket_speed_columns_by_name_or_index() {
    let text = format!(
        "{BASE}[multibody]\nsettle_time = 0.5\n[multibody.drive]\ntype = \"sprocket_speed\"\nfile = \"s.csv\"\ntime_column = \"t\"\ncolumn = 2\nunit = \"rpm\"\n"
    );
    let sc = load(&text, &[]).unwrap();
    let d = sc.spec.multibody_spec().drive;
    assert_eq!(d.time_column, ColumnRef::Name("t".into()));
    assert_eq!(d.column, ColumnRef::Index(2));
    assert!((d.unit_factor().unwrap() - std::f64::consts::PI / 30.0).abs() < 1e-15);
    assert!(!sc.spec.multibody_spec().drive_from_speed());
    assert_eq!(sc.spec.multibody_spec().analysis_start(), 0.0);
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_multibody_values_are_located() {
    let text = format!(
        "{BASE}[multibody]\nsettle_time = -1.0\nstep = 0.003\ntolerance = 0.5\nsides = []\n[multibody.drive]\ntype = \"sprocket_torque\"\nunit = \"rpm\"\nkp = -1.0\n"
    );
    let e = load(&text, &[]).unwrap_err();
    for (needle, key, rule) in [
        ("settle_time", "multibody.settle_time", "must be >= 0"),
        ("step =", "multibody.step", "whole multiple of the step"),
        ("tolerance", "multibody.tolerance", "must lie in (0, 0.01]"),
        ("sides", "multibody.sides", "at least one track"),
        ("type =", "multibody.drive.type", "needs a time table"),
        ("unit", "multibody.drive.unit", "a moment [N*m] is needed"),
    ] {
        let want = format!("mb.toml:{}: key `{key}`", line_of(&text, needle));
        assert!(e.contains(&want), "`{want}` missing from:\n{e}");
        assert!(e.contains(rule), "`{rule}` missing from:\n{e}");
    }
    // kp is only checked for the speed target
    assert!(!e.contains("multibody.drive.kp"), "{e}");
}

#[test]
fn unknown_keys_and_values() {
    let e = load(&format!("{BASE}[multibody]\nsettle = 1.0\n"), &[]).unwrap_err();
    assert!(
        e.contains("mb.toml:7: key `multibody.settle` unknown field"),
        "{e}"
    );
    let e = load(&format!("{BASE}[multibody]\nsides = [\"middle\"]\n"), &[]).unwrap_err();
    assert!(
        e.contains("multibody.sides[0]") && e.contains("unknown variant"),
        "{e}"
    );
    let e = load(
        &format!("{BASE}[multibody.drive]\ntype = \"rocket\"\n"),
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("multibody.drive.type") && e.contains("unknown variant"),
        "{e}"
    );
    let e = load(BASE, &["multibody.step=0"]).unwrap_err();
    assert!(
        e.contains("--set multibody.step=0: key `multibody.step`"),
        "{e}"
    );
}

#[test]
fn multibody_table_needs_the_multibody_model() {
    let text = BASE.replace("\"multibody\"", "\"ride3\"") + "[multibody]\nstep = 0.001\n";
    let e = load(&text, &[]).unwrap_err();
    assert!(
        e.contains("key `multibody` is only used with model = \"multibody\""),
        "{e}"
    );
}

#[test]
fn table_and_file_rules() {
    let text = format!(
        "{BASE}[multibody.drive]\ntype = \"sprocket_speed\"\ntable = [[0.0, 1.0], [0.0, 2.0]]\nfile = \"x.csv\"\n"
    );
    let e = load(&text, &[]).unwrap_err();
    assert!(
        e.contains("multibody.drive.table[1][0]") && e.contains("increase strictly"),
        "{e}"
    );
    assert!(e.contains("give `file` or `table`, not both"), "{e}");
    let text = format!("{BASE}[multibody.drive]\ntable = [[0.0, 1.0], [1.0, 2.0]]\n");
    let e = load(&text, &[]).unwrap_err();
    assert!(
        e.contains("key `multibody.drive.table` is only used with"),
        "{e}"
    );
}

#[test]
fn ride_model_options_are_refused_for_multibody() {
    let text = format!(
        "{BASE}[solver]\nsubsteps = 4\n[outputs]\npoints = [\"driver\"]\nwheel_loads = false\n"
    );
    let e = load(&text, &[]).unwrap_err();
    for (needle, key) in [
        ("substeps", "solver.substeps"),
        ("points", "outputs.points"),
        ("wheel_loads", "outputs.wheel_loads"),
    ] {
        let want = format!(
            "mb.toml:{}: key `{key}` is a ride-model option",
            line_of(&text, needle)
        );
        assert!(e.contains(&want), "`{want}` missing from:\n{e}");
    }
}

/// Every shipped scenario file loads and validates (the multibody ones included).
#[test]
fn every_shipped_scenario_file_is_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut multibody = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&p).unwrap();
        let sc = load_scenario(&format!("builtin:{name}"), &text, &BuiltinResolver, &[])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        if sc.spec.model == ModelKind::Multibody {
            multibody += 1;
        }
    }
    assert!(multibody >= 6, "{multibody} multibody scenarios");
}

/// Per-side drives (issue 17): `[multibody.drive.left]`/`.right` inherit what they do not
/// give; the single-drive keys still mean both sides the same.
#[test]
fn per_side_drives_inherit_the_drive_table() {
    let text = format!(
        "{BASE}[multibody.drive]\ntype = \"sprocket_speed\"\nbrake_slip_rate = 0.002\n\
         [multibody.drive.left]\ntable = [[0.0, 0.0], [1.0, 2.0]]\n\
         [multibody.drive.right]\ntype = \"free\"\nbrake = 5.0e4\n"
    );
    let sc = load(&text, &[]).unwrap();
    let d = sc.spec.multibody_spec().drive;
    assert!(d.per_side());
    let (l, r) = (d.side(false), d.side(true));
    assert_eq!(l.kind, DriveKind::SprocketSpeed);
    assert_eq!(l.source, DriveSource::Table(&[[0.0, 0.0], [1.0, 2.0]]));
    assert_eq!(l.key, "multibody.drive.left");
    assert!(!l.braked());
    assert_eq!(r.kind, DriveKind::Free);
    assert_eq!(r.brake, Some(5.0e4));
    assert_eq!(r.brake_slip_rate, 0.002);
    // without side tables both sides are the drive table
    let sc = load(
        &format!("{BASE}[multibody.drive]\ntype = \"sprocket_torque\"\ninput = true\n"),
        &[],
    )
    .unwrap();
    let d = sc.spec.multibody_spec().drive;
    assert!(!d.per_side());
    assert_eq!(d.side(true).source, DriveSource::Input);
    assert_eq!(d.side(true).key, "multibody.drive");
}

#[test]
fn bad_per_side_drives_are_located() {
    let text = format!(
        "{BASE}[multibody.drive]\ntype = \"sprocket_speed\"\nbrake = 1.0e4\n\
         [multibody.drive.left]\ntype = \"sprocket_torque\"\nunit = \"rpm\"\n\
         [multibody.drive.right]\ntable = [[0.0, 1.0], [2.0, 1.0e6]]\ninput = true\nbrake_slip_rate = 0.0\n"
    );
    let e = load(&text, &[]).unwrap_err();
    for (needle, key, rule) in [
        ("brake = 1.0e4", "multibody.drive.brake", "does nothing"),
        (
            "type = \"sprocket_torque\"",
            "multibody.drive.left.type",
            "needs a time table",
        ),
        (
            "unit = \"rpm\"",
            "multibody.drive.left.unit",
            "a moment [N*m] is needed",
        ),
        (
            "input = true",
            "multibody.drive.right.input",
            "give no `file` or `table`",
        ),
        (
            "table = [[0.0, 1.0], [2.0",
            "multibody.drive.right.table[1][1]",
            "the bound for",
        ),
        (
            "brake_slip_rate",
            "multibody.drive.right.brake_slip_rate",
            "must lie in (0, 1]",
        ),
    ] {
        let want = format!("mb.toml:{}: key `{key}`", line_of(&text, needle));
        assert!(e.contains(&want), "`{want}` missing from:\n{e}");
        assert!(e.contains(rule), "`{rule}` missing from:\n{e}");
    }
    // a side of its own under the speed target's single PI driver
    let text = format!(
        "{BASE}[multibody.drive]\ntype = \"speed_target\"\n[multibody.drive.left]\ntype = \"free\"\n"
    );
    let e = load(&text, &[]).unwrap_err();
    let want = format!(
        "mb.toml:{}: key `multibody.drive.left.type`",
        line_of(&text, "type = \"free\"")
    );
    assert!(e.contains(&want) && e.contains("PI driver"), "{e}");
    // an unknown key in a side table
    let e = load(
        &format!("{BASE}[multibody.drive.right]\nbrakes = 1.0\n"),
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("key `multibody.drive.right.brakes` unknown field"),
        "{e}"
    );
}
