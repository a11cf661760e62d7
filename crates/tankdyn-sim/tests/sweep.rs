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
    sweep::run(s, &cases, &loaded, &out(name), 2, &mut NoProgress, &Stop::new()).unwrap()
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
    assert_eq!(f(0, "hull_pitch_rms"), f(1, "hull_pitch_rms"));
}

#[test]
fn grouped_paths_and_factors_vary_every_station_together() {
    let s = study(
        "t72_class_d_20kmh",
        &["duration=4", "armament.enabled=false"],
        &["vehicle.suspension.station[*].damper.rotary=x0.5,x2"],
    );
    let (cases, _) = s.cases().unwrap();
    // Every station of the file, scaled from its own value.
    assert!(cases[0].sets.len() >= 6, "{:?}", cases[0].sets);
    assert!(cases[0].sets.iter().all(|a| a.contains("station[")), "{:?}", cases[0].sets);
    let rows = run(&s, "grouped");
    let z = |i: usize| rows[i].figures["hull_z_acc_rms"];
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
    // The multibody T-72 with a 10 ms step: the shoe contacts are far too stiff for it and
    // the run fails, while the 1 ms step runs.
    let s = study(
        "t72_mb_class_d_20kmh",
        &[
            "duration=0.6",
            "output_rate=100",
            "multibody.settle_time=0.3",
            "multibody.drive.ramp=0.2",
        ],
        &["multibody.step=0.001,0.01"],
    );
    let rows = run(&s, "failing");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].status, "completed", "{:?}", rows[0].error);
    assert!(rows[0].figures.contains_key("acc.above_wheel1_rms"));
    assert!(rows[0].figures["speed_mean"].is_finite());
    assert_eq!(rows[1].status, "failed");
    assert!(rows[1].error.is_some());
    assert!(rows[1].figures.is_empty());
    let csv = sweep::to_csv(&s, &rows);
    assert!(csv.lines().nth(2).unwrap().contains("failed"), "{csv}");
}
