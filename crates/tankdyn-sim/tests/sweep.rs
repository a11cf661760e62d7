//! Studies through the library: every model kind, grouped paths, factors, zipped axes, and a
//! failing case recorded as a row while the others complete.

use tankdyn_sim::progress::{NoProgress, Stop};
use tankdyn_sim::sweep::{self, Study};

fn out(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("tankdyn_sim_sweep_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn study(scenario: &str, fixed: &[&str], axes: &[&str]) -> Study {
    Study {
        scenario: Some(scenario.into()),
        fixed: fixed.iter().map(|s| s.to_string()).collect(),
        axes: axes.iter().map(|a| sweep::parse_axis(a).unwrap()).collect(),
        zip: false,
        channels: Vec::new(),
    }
}

fn run(s: &Study, name: &str) -> Vec<sweep::Row> {
    let (cases, loaded) = s.cases().unwrap();
    sweep::run(
        s,
        &cases,
        &loaded,
        &out(name),
        2,
        &mut NoProgress,
        &Stop::new(),
    )
    .unwrap()
}

#[test]
fn a_stabiliser_gain_sweep_changes_the_gun_and_muzzle_errors() {
    let s = study(
        "t72_stab_class_d_on",
        &["duration=8"],
        &["vehicle.armament.stabiliser.elevation.rate_kp=5,15"],
    );
    let rows = run(&s, "gain");
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r.status, "completed", "{:?}", r.error);
    }
    let f = |i: usize, k: &str| {
        *rows[i]
            .figures
            .get(k)
            .unwrap_or_else(|| panic!("no column {k}: {:?}", rows[i].figures.keys()))
    };
    let (g5, g15) = (
        f(0, "gun_elevation_error_mrad_rms"),
        f(1, "gun_elevation_error_mrad_rms"),
    );
    let (m5, m15) = (
        f(0, "muzzle_elevation_error_mrad_rms"),
        f(1, "muzzle_elevation_error_mrad_rms"),
    );
    // A stiffer rate loop holds the gun better: the errors differ and fall with the gain.
    assert!(g15 < 0.95 * g5, "gun elevation error {g5} -> {g15} mrad");
    assert!(m15 < m5, "muzzle elevation error {m5} -> {m15} mrad");
    // The hull is the same in both cases (the gain does not move the hull).
    assert_eq!(f(0, "hull.pitch_rms"), f(1, "hull.pitch_rms"));
}

#[test]
fn grouped_paths_and_factors_vary_every_station_together() {
    let s = study(
        "t72_class_d_20kmh",
        &["duration=4", "armament.enabled=false"],
        &["vehicle.suspension.station[*].damper.rotary=x0.5,x2"],
    );
    let (cases, _) = s.cases().unwrap();
    // Every station of the file that has a damper (the T-72's stations 1, 2 and 6), each
    // scaled from its own value.
    let varied: Vec<&String> = cases[0]
        .sets
        .iter()
        .filter(|a| a.contains("station["))
        .collect();
    assert_eq!(varied.len(), 3, "{:?}", cases[0].sets);
    for (set, i) in varied.into_iter().zip([0, 1, 5]) {
        assert!(
            set.starts_with(&format!("vehicle.suspension.station[{i}].damper.rotary=")),
            "{set}"
        );
    }
    // A path no element has is an error before anything runs.
    let bad = study(
        "t72_class_d_20kmh",
        &[],
        &["vehicle.suspension.station[*].damper.no_such_key=x2"],
    );
    assert!(bad.cases().unwrap_err().is_bad_input());
    let rows = run(&s, "grouped");
    let z = |i: usize| rows[i].figures["hull.z_acc_rms"];
    // Damping changes the ride: the two cases differ.
    assert!((z(0) - z(1)).abs() > 1e-3 * z(0), "{} {}", z(0), z(1));
    // Heavier damping raises the bounce mode's damping ratio.
    assert!(rows[1].figures["bounce_zeta"] > 1.5 * rows[0].figures["bounce_zeta"]);
}

#[test]
fn zipped_axes_advance_together() {
    let mut s = study(
        "t72_class_d_20kmh",
        &["duration=2", "armament.enabled=false"],
        &["speed.kmh=10,20,30", "vehicle.hull.mass=40000,41000,42000"],
    );
    s.zip = true;
    let (cases, _) = s.cases().unwrap();
    assert_eq!(cases.len(), 3);
    assert_eq!(cases[2].values, vec!["30", "42000"]);
    s.zip = false;
    assert_eq!(s.cases().unwrap().0.len(), 9);
    s.zip = true;
    s.axes[1].values.pop();
    assert!(s.cases().unwrap_err().is_bad_input());
}

#[test]
fn a_failing_case_is_a_row_with_its_error_and_the_others_complete() {
    // The multibody T-72 driven by a sprocket torque table: none (the vehicle stands on its
    // tracks), and 10¹⁰ N·m, which breaks the model within milliseconds (thrown track or
    // divergence). An array is one value of the axis.
    let s = study(
        "t72_mb_class_d_20kmh",
        &[
            "duration=0.6",
            "output_rate=100",
            "multibody.settle_time=0.3",
            "multibody.drive.type=\"sprocket_torque\"",
            "multibody.drive.table=[[0.0,0.0],[1.0,0.0]]",
        ],
        &["multibody.drive.table=[[0.0,0.0],[1.0,0.0]],[[0.0,1e10],[1.0,1e10]]"],
    );
    let rows = run(&s, "failing");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].status, "completed", "{:?}", rows[0].error);
    assert!(rows[0].figures.contains_key("above_wheel_1.az_rms"));
    assert!(
        rows[0].figures["speed_mean"].abs() < 0.5,
        "no torque: the vehicle stands"
    );
    assert_eq!(rows[1].status, "failed");
    assert!(rows[1].error.is_some());
    assert!(rows[1].figures.is_empty());
    let csv = sweep::to_csv(&s, &rows);
    assert!(csv.lines().nth(2).unwrap().contains("failed"), "{csv}");
}

#[test]
fn axis_values_split_outside_brackets_and_quotes() {
    let a = sweep::parse_axis("multibody.drive.table=[[0,1],[1,1]], [[0,2],[1,2]]").unwrap();
    assert_eq!(a.values, vec!["[[0,1],[1,1]]", "[[0,2],[1,2]]"]);
    let a = sweep::parse_axis("name=\"a,b\",'c'").unwrap();
    assert_eq!(a.values, vec!["\"a,b\"", "'c'"]);
    let a = sweep::parse_axis("speed.kmh=10:30:3").unwrap();
    assert_eq!(a.values, vec!["10.0", "20.0", "30.0"]);
    assert!(
        sweep::parse_axis("speed.kmh=10,,20")
            .unwrap_err()
            .is_bad_input()
    );
}
