//! `tankdyn sweep`: parameter studies (S0.11).

use std::process::Command;

mod common;
use common::tmp;

#[test]
fn sweep_runs_every_combination_and_scales_like_the_physics() {
    let d = tmp("sweep", "grid");
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args([
            "sweep",
            "--quiet",
            "--set",
            "duration=10",
            "--vary",
            "vehicle.hull.mass=20000:26000:3",
            "--vary",
            "course.surface.class=\"C\",\"D\"",
            "--out",
            "s",
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s/sweep.json")).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let csv = std::fs::read_to_string(d.join("s/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.starts_with("vehicle.hull.mass,course.surface.class,"));
    for pair in rows.chunks(2) {
        // Same seed, linear model: class D (Gd 4× class C) doubles every RMS.
        let (c, dd) = (&pair[0], &pair[1]);
        assert_eq!(c["course.surface.class"], "\"C\"");
        for ch in ["hull.z_rms", "hull.pitch_rms", "above_wheel_1.az_rms"] {
            let r = dd[ch].as_f64().unwrap() / c[ch].as_f64().unwrap();
            assert!((r - 2.0).abs() < 1e-9, "{ch}: ratio {r}");
        }
        assert_eq!(c["bounce_hz"], dd["bounce_hz"]);
    }
    // A heavier hull lowers the bounce frequency.
    let f = |i: usize| rows[i]["bounce_hz"].as_f64().unwrap();
    assert!(f(0) > f(2) && f(2) > f(4));
}

#[test]
fn sweep_rejects_bad_values_before_running() {
    let d = tmp("sweep", "bad");
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(["sweep", "--vary", "vehicle.hull.mass=1000,-5"])
        .current_dir(&d)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("hull.mass") && e.contains("must be > 0"), "{e}");
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(["sweep", "--vary", "duration=1:2:0"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
