//! The foundation commands end to end: the default run, modes, vehicle show, frf, and every
//! kind of bad input giving a located message and exit code 2.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{assert_bad_input, stderr, tankdyn, tmp};

const T72: &str = include_str!("../../../vehicles/t72.toml");

/// A copy of the built-in T-72 files in `dir`, with `edit` applied to t72.toml.
fn t72_copy(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    // Every file the T-72 description includes (t72_*.toml).
    let vehicles = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicles");
    for e in std::fs::read_dir(&vehicles).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        if name.starts_with("t72_") && name.ends_with(".toml") {
            std::fs::copy(vehicles.join(&name), dir.join(&name)).unwrap();
        }
    }
    let p = dir.join("t72.toml");
    std::fs::write(&p, edit(T72)).unwrap();
    p
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

#[test]
fn default_run_writes_results() {
    let d = tmp("cli", "default");
    let o = tankdyn(
        &d,
        &["run", "--quiet", "--set", "duration=5", "--out", "res"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("hull.z") && stdout.contains("above_wheel_1.az"));
    let csv = std::fs::read_to_string(d.join("res/timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "time",
        "hull.z",
        "hull.pitch",
        "hull.roll",
        "hull.z_rate",
        "hull.pitch_acc",
        "above_wheel_1.az",
        "wheel_L1.load",
    ] {
        assert!(
            header.split(',').any(|h| h.split(" [").next() == Some(c)),
            "column {c}"
        );
    }
    // Units in the header, from the channel list (the same as in summary.json).
    for c in [
        "time [s]",
        "hull.z [m]",
        "hull.pitch [rad]",
        "hull.z_acc [m/s^2]",
        "wheel_L1.load [N]",
    ] {
        assert!(header.split(',').any(|h| h == c), "{c} in {header}");
    }
    assert_eq!(csv.lines().count(), 1 + 5001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("res/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "completed");
    assert!(summary["statistics"]["hull.z"]["rms"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["scenario"]["overrides"][0], "duration=5");
    assert!(summary["tankdyn_version"].is_string());
    // The analysis of the vertical accelerations and the report plots.
    let a = &summary["analysis"]["above_wheel_1.az"];
    let f = a["natural_frequency"]["frequency"].as_f64().unwrap();
    assert!((0.5..=5.0).contains(&f), "PSD peak {f}");
    assert!(a["natural_frequency"]["resolution"].as_f64().unwrap() > 0.0);
    let wk = a["comfort"]["weighted_rms_wk"].as_f64().unwrap();
    let rms = summary["statistics"]["above_wheel_1.az"]["rms"]
        .as_f64()
        .unwrap();
    assert!(
        wk > 0.0 && wk < 1.5 * rms,
        "Wk-weighted RMS {wk} vs RMS {rms}"
    );
    for p in [
        "hull_motion.png",
        "accelerations.png",
        "psd_vertical_acceleration.png",
    ] {
        let bytes = std::fs::read(d.join("res").join(p)).unwrap();
        assert!(
            bytes.starts_with(&[0x89, b'P', b'N', b'G']),
            "{p} is not a PNG"
        );
    }
}

#[test]
fn longer_class_d_run_finds_the_hull_resonance() {
    // 60 s at 20 km/h: the hull's vertical acceleration peaks in 1–2 Hz (seed 001: 1.51 Hz
    // measured; the bounce mode of the calibrated data set is 1.51 Hz, pitch 1.06 Hz).
    let d = tmp("cli", "resonance");
    let o = tankdyn(
        &d,
        &[
            "run",
            "--quiet",
            "--out",
            "res",
            "--set",
            "outputs.plots=false",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("res/summary.json")).unwrap())
            .unwrap();
    let f = summary["analysis"]["hull.z_acc"]["natural_frequency"]["frequency"]
        .as_f64()
        .unwrap();
    assert!((1.0..=2.0).contains(&f), "hull.z_acc PSD peak {f} Hz");
}

#[test]
fn set_changes_the_vehicle() {
    let d = tmp("cli", "set");
    let base = tankdyn(&d, &["modes", "--format", "json"]);
    let heavy = tankdyn(
        &d,
        &["modes", "--format", "json", "--set", "hull.mass=40000"],
    );
    assert!(base.status.success() && heavy.status.success());
    let f = |o: &Output| -> f64 {
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["modes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["dominant"] == "bounce")
            .unwrap()["undamped_hz"]
            .as_f64()
            .unwrap()
    };
    assert!((f(&base) - 1.51).abs() < 0.01);
    assert!(f(&heavy) < f(&base) - 0.1);
}

#[test]
fn vehicle_show_json_has_ride3() {
    let d = tmp("cli", "show");
    let o = tankdyn(&d, &["vehicle", "show", "t72", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["ride3"];
    assert!(r["mass"].as_f64().unwrap() > 30000.0);
    for k in ["roll", "pitch", "product"] {
        assert!(r["inertia"][k].is_number(), "{k}");
    }
    let w = r["wheels"].as_array().unwrap();
    assert_eq!(w.len(), 12);
    for k in ["x", "y", "k", "c"] {
        assert!(w[0][k].is_number());
    }
    // Dampers on stations 1, 2, 6 only.
    let damped = w.iter().filter(|x| x["c"].as_f64().unwrap() > 0.0).count();
    assert_eq!(damped, 6);
    assert!(v["provenance"]["hull.mass"]["status"] == "DERIVED");
}

/// The text view lists the vehicle file's multibody parameters with their provenance: a value
/// set on the command line as USER with its assignment, a plain number in a user's file as
/// having none.
#[test]
fn vehicle_show_lists_the_multibody_parameters_with_provenance() {
    let d = tmp("cli", "show_mb");
    let out_of = |args: &[&str]| {
        let o = tankdyn(&d, args);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let line = |out: &str, key: &str| {
        out.lines()
            .find(|l| l.trim_start().starts_with(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("{key} missing:\n{out}"))
            .to_string()
    };
    let out = out_of(&[
        "vehicle",
        "show",
        "t72",
        "--set",
        "multibody.rollers.radius=0.13",
    ]);
    assert!(out.contains("multibody parameters"), "{out}");
    assert!(out.contains("1 USER"), "{out}");
    assert!(
        line(&out, "multibody.bushing.stiffness")
            .contains("50000000.0  EST  inside the 10⁷–10⁸ N/m"),
        "{out}"
    );
    assert!(
        line(&out, "multibody.sprocket.teeth").contains("14  EST"),
        "{out}"
    );
    assert!(
        line(&out, "multibody.rollers.radius")
            .contains("0.13  USER  --set multibody.rollers.radius=0.13"),
        "{out}"
    );
    std::fs::write(
        d.join("user.toml"),
        "include = \"builtin:t72\"\n\n[multibody.rollers]\nradius = 0.13\n",
    )
    .unwrap();
    let user = d.join("user.toml");
    let out = out_of(&["vehicle", "show", user.to_str().unwrap()]);
    assert!(
        line(&out, "multibody.rollers.radius").contains("0.13  (no provenance)"),
        "{out}"
    );
}

#[test]
fn frf_writes_csv() {
    let d = tmp("cli", "frf");
    let o = tankdyn(
        &d,
        &["frf", "--speed", "5", "--points", "50", "--out", "h.csv"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::read_to_string(d.join("h.csv")).unwrap();
    assert_eq!(t.lines().count(), 51);
    assert!(t.starts_with("frequency,z_mag,z_phase,pitch_mag"));
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let d = tmp("cli", "unknown");
    let p = t72_copy(&d, |t| t.replace("[hull]\n", "[hull]\nmasss = 3\n"));
    let text = std::fs::read_to_string(&p).unwrap();
    let line = line_of(&text, "masss = 3");
    let o = tankdyn(&d, &["vehicle", "show", p.to_str().unwrap()]);
    assert_bad_input(
        &o,
        &[
            &format!("t72.toml:{line}"),
            "key `hull.masss` unknown field",
        ],
    );
    let o = tankdyn(&d, &["run", "--set", "foo=1"]);
    assert_bad_input(&o, &["--set foo=1", "key `foo` unknown field"]);
}

#[test]
fn wrong_type_is_reported() {
    let d = tmp("cli", "type");
    let p = t72_copy(&d, |t| {
        t.replace(
            "barrel_length = { value = 6.0,",
            "barrel_length = { value = \"six\",",
        )
    });
    let text = std::fs::read_to_string(&p).unwrap();
    let line = line_of(&text, "barrel_length");
    let o = tankdyn(&d, &["modes", "--vehicle", p.to_str().unwrap()]);
    assert_bad_input(
        &o,
        &[
            &format!("t72.toml:{line}"),
            "gun.barrel_length",
            "wrong type",
        ],
    );
}

#[test]
fn negative_or_zero_mass_is_reported() {
    let d = tmp("cli", "mass");
    let o = tankdyn(&d, &["modes", "--set", "hull.mass=-5"]);
    assert_bad_input(&o, &["--set hull.mass=-5", "hull.mass", "must be > 0"]);
    let p = t72_copy(&d, |t| {
        t.replace("mass = { value = 22832.0,", "mass = { value = 0.0,")
    });
    let text = std::fs::read_to_string(&p).unwrap();
    let line = line_of(&text, "mass = { value = 0.0,");
    let o = tankdyn(&d, &["modes", "--vehicle", p.to_str().unwrap()]);
    assert_bad_input(
        &o,
        &[&format!("t72.toml:{line}"), "hull.mass", "must be > 0"],
    );
}

#[test]
fn non_positive_definite_inertia_is_reported() {
    let d = tmp("cli", "inertia");
    let o = tankdyn(&d, &["modes", "--set", "hull.inertia.xy=80000"]);
    assert_bad_input(&o, &["hull.inertia", "positive definite"]);
    let o = tankdyn(&d, &["modes", "--set", "turret.inertia.zz=90000"]);
    assert_bad_input(&o, &["turret.inertia", "I1 + I2"]);
}

#[test]
fn wheel_with_no_stiffness_is_reported() {
    let d = tmp("cli", "spring");
    // The included station file: its line and name must be reported.
    let p = t72_copy(&d, |t| t.to_string());
    let st = d.join("t72_station.toml");
    let text = std::fs::read_to_string(&st).unwrap();
    std::fs::write(&st, text.replace("[spring.torsion_bar]", "[spring_none]")).unwrap();
    let o = tankdyn(&d, &["modes", "--vehicle", p.to_str().unwrap()]);
    assert_bad_input(&o, &["t72_station.toml", "spring_none", "unknown field"]);
    let o = tankdyn(
        &d,
        &[
            "modes",
            "--set",
            "suspension.station[2].spring.torsion_bar.d=0",
        ],
    );
    assert_bad_input(
        &o,
        &["suspension.station[2].spring.torsion_bar.d", "must be > 0"],
    );
    let o = tankdyn(&d, &["modes", "--set", "suspension.station[0].spring={}"]);
    assert_bad_input(&o, &["suspension.station[0].spring", "no stiffness"]);
}

#[test]
fn empty_course_is_reported() {
    let d = tmp("cli", "course");
    std::fs::write(
        d.join("s.toml"),
        "name = \"x\"\nduration = 5.0\nspeed = 5.0\n[course]\nlength = 0.0\n",
    )
    .unwrap();
    let o = tankdyn(&d, &["run", "s.toml", "--quiet"]);
    assert_bad_input(&o, &["s.toml:5", "course.length", "must be > 0"]);
    // A course shorter than the run.
    std::fs::write(
        d.join("s2.toml"),
        "name = \"x\"\nduration = 50.0\nspeed = 5.0\n[course]\nlength = 30.0\nlead_in = 5.0\n",
    )
    .unwrap();
    let o = tankdyn(&d, &["run", "s2.toml", "--quiet"]);
    assert_bad_input(&o, &["course.length", "course ends"]);
}

#[test]
fn unreadable_or_bad_csv_is_reported() {
    let d = tmp("cli", "csv");
    std::fs::write(
        d.join("s.toml"),
        "name = \"x\"\nduration = 2.0\nspeed = 5.0\n[course]\nlength = 60.0\n[course.surface]\ntype = \"measured\"\nfile = \"road.csv\"\n",
    )
    .unwrap();
    let o = tankdyn(&d, &["run", "s.toml", "--quiet"]);
    assert_bad_input(&o, &["road.csv"]);
    std::fs::write(d.join("road.csv"), "s,z\n0,0\n1,0.01\n2,abc\n3,0\n").unwrap();
    let o = tankdyn(&d, &["run", "s.toml", "--quiet"]);
    assert_bad_input(&o, &["road.csv", "line 4"]);
}

#[test]
fn unknown_scenario_and_bad_set_are_reported() {
    let d = tmp("cli", "misc");
    let o = tankdyn(&d, &["run", "no_such.toml"]);
    assert_bad_input(&o, &["no_such.toml", "t72_class_d_20kmh"]);
    let o = tankdyn(&d, &["run", "--set", "duration"]);
    assert_bad_input(&o, &["PATH=VALUE"]);
    let o = tankdyn(&d, &["run", "--set", "duration=-1"]);
    assert_bad_input(&o, &["--set duration=-1", "must be > 0"]);
    let o = tankdyn(&d, &["vehicle", "show", "tiger"]);
    assert_bad_input(&o, &["tiger", "t72"]);
}

#[test]
fn platform_pitch_history_has_climb_top_descent_shape() {
    // Seed 001 (S1.11, Fig. 5): climbing 5–12 s, on the platform 12–16 s, descending 16–22 s.
    // ISO 8855 pitch is positive nose down, so the climb is a negative pitch excursion.
    let d = tmp("cli", "platform");
    let o = tankdyn(
        &d,
        &[
            "run",
            "t72_platform",
            "--quiet",
            "--out",
            "res",
            "--set",
            "outputs.plots=false",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("res/timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap())
        .collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (it, ip, iz) = (col("time"), col("hull.pitch"), col("hull.z"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let window = |a: f64, b: f64| rows.iter().filter(move |r| r[it] >= a && r[it] <= b);
    let min_climb = window(5.0, 12.0)
        .map(|r| r[ip])
        .fold(f64::INFINITY, f64::min);
    let max_descent = window(16.0, 23.0)
        .map(|r| r[ip])
        .fold(f64::NEG_INFINITY, f64::max);
    let top_pitch = window(13.0, 15.0).map(|r| r[ip].abs()).fold(0.0, f64::max);
    let top_z: Vec<f64> = window(13.0, 15.0).map(|r| r[iz]).collect();
    let start_pitch = window(0.0, 4.0).map(|r| r[ip].abs()).fold(0.0, f64::max);
    // 0.3 m over the 3.95 m wheelbase: up to ≈ 0.076 rad nose up, then nose down.
    assert!(min_climb < -0.05, "climb pitch {min_climb}");
    assert!(max_descent > 0.05, "descent pitch {max_descent}");
    assert!(top_pitch < 0.01, "pitch on the platform {top_pitch}");
    assert!(
        top_z.iter().all(|z| (z - 0.3).abs() < 0.02),
        "hull height on the platform"
    );
    assert!(start_pitch < 1e-9, "level before the platform");
}
