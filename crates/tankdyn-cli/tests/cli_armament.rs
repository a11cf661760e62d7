//! The armament end to end: the class D scenarios with the stabiliser off, on and with
//! feed-forward, the stabilisation ratio, and bad armament input giving exit code 2.

use std::path::Path;
use std::process::Output;

mod common;
use common::{stderr, summary, tankdyn, tmp};

fn run(d: &Path, scenario: &str, out: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "run",
        scenario,
        "--quiet",
        "--out",
        out,
        "--set",
        "duration=20",
        "--set",
        "outputs.plots=false",
    ];
    args.extend_from_slice(extra);
    let o = tankdyn(d, &args);
    assert!(o.status.success(), "{scenario}: {}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("gun elevation"), "{stdout}");
    summary(&d.join(out))
}

fn rms(s: &serde_json::Value, ch: &str) -> f64 {
    s["armament"]["summary"][ch]["rms"].as_f64().unwrap()
}

#[test]
fn class_d_stabiliser_off_on_and_feedforward() {
    let d = tmp("arm", "classd");
    let off = run(&d, "t72_stab_class_d_off", "off", &[]);
    let on = run(&d, "t72_stab_class_d_on", "on", &[]);
    let ff = run(&d, "t72_stab_class_d_ff", "ff", &[]);
    let hull = rms(&on, "hull_pitch_at_gun_mrad");
    let (e_off, e_on, e_ff) = (
        rms(&off, "gun_elev_error_mrad"),
        rms(&on, "gun_elev_error_mrad"),
        rms(&ff, "gun_elev_error_mrad"),
    );
    eprintln!(
        "hull pitch at gun {hull:.3} mrad RMS; gun elevation error off {e_off:.3}, on {e_on:.3}, feed-forward {e_ff:.3} mrad RMS"
    );
    // Off: the gun follows the hull. On: far below the hull's pitch. Feed-forward: better still.
    assert!(e_off > 0.8 * hull && e_off < 1.2 * hull);
    assert!(e_on < 0.15 * hull, "{e_on} vs {hull}");
    assert!(e_ff < 0.5 * e_on, "{e_ff} vs {e_on}");
    // The armament channels are in the CSV.
    let csv = std::fs::read_to_string(d.join("on/timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "gun_elev_error_mrad",
        "muzzle_azim_error_mrad",
        "turret_drive_torque",
        "gun_pressure_a",
    ] {
        assert!(header.contains(c), "{c} missing from {header}");
    }
}

/// Columns of a `timeseries.csv` by header cell (`name [unit]`), each as the text written.
fn csv_columns(path: &Path) -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut cols: Vec<(String, Vec<String>)> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| (h.to_string(), Vec::new()))
        .collect();
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), cols.len(), "row {l}");
        for (c, x) in cols.iter_mut().zip(cells) {
            c.1.push(x.to_string());
        }
    }
    cols
}

/// The armament is driven one-way by the hull: `--set armament.enabled=false` drops the
/// armament and leaves every ride channel of the default run (T-72, class D, 20 km/h; 4 s, on
/// the road for most of them) the same bit for bit, through the whole command
/// (`timeseries.csv` and the summary's statistics).
#[test]
fn armament_can_be_disabled_and_the_ride_run_is_unchanged() {
    let d = tmp("arm", "disabled");
    let go = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            "--quiet",
            "--out",
            out,
            "--set",
            "duration=4",
            "--set",
            "outputs.plots=false",
        ];
        args.extend_from_slice(extra);
        let o = tankdyn(&d, &args);
        assert!(o.status.success(), "{out}: {}", stderr(&o));
        (
            summary(&d.join(out)),
            csv_columns(&d.join(out).join("timeseries.csv")),
        )
    };
    let (s_on, with) = go("with", &[]);
    let (s_off, without) = go("without", &["--set", "armament.enabled=false"]);
    assert!(s_off["armament"].is_null());
    assert!(
        !s_on["armament"].is_null(),
        "the default run has the armament"
    );
    assert!(!without.iter().any(|(h, _)| h.starts_with("gun_")));
    // the run with the armament has the armament's channels, and it moved the gun
    let e = with
        .iter()
        .find(|(h, _)| h.starts_with("gun_elev_error_mrad"))
        .expect("gun elevation error in the run with the armament");
    assert!(
        e.1.iter().any(|x| x.parse::<f64>().unwrap().abs() > 1e-3),
        "the armament ran"
    );
    // every column of the ride run, in the same place and with the same text (the CSV writes
    // f64 in its shortest round-trip form: equal text is equal bits)
    assert!(without.len() > 10 && with.len() > without.len());
    // the hull rides on the road for most of the run (after the lead-in)
    let z = &without
        .iter()
        .find(|(h, _)| h.starts_with("hull.z "))
        .unwrap()
        .1;
    let moving = z
        .iter()
        .filter(|x| x.parse::<f64>().unwrap() != 0.0)
        .count();
    assert!(
        moving > 2000,
        "hull.z moves in {moving} of {} samples",
        z.len()
    );
    for (k, (h, col)) in without.iter().enumerate() {
        assert_eq!(&with[k].0, h, "column {k}");
        assert_eq!(col.len(), 4001, "{h}: 4 s at 1 kHz");
        for (i, (a, b)) in col.iter().zip(&with[k].1).enumerate() {
            let (x, y) = (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap());
            assert!(
                x.to_bits() == y.to_bits() && a == b,
                "{h} row {i}: {a} without, {b} with the armament"
            );
        }
        if h.starts_with("time") {
            continue;
        }
        let name = h.split(" [").next().unwrap();
        assert!(
            s_off["statistics"][name]["rms"].is_number(),
            "{name} in the summary"
        );
        assert_eq!(
            s_off["statistics"][name], s_on["statistics"][name],
            "summary statistics of {name}"
        );
    }
}

/// S0.13's figures are those of the written error channels: the summary's RMS, mean, peak and
/// share within the threshold of every error channel equal the same statistics computed here
/// from `timeseries.csv` over the samples at t ≥ `settle`, and the stabilisation ratio is the
/// ratio of the two RMS values (a channel mixed up, a wrong window or threshold fails).
#[test]
fn armament_summary_is_the_statistics_of_the_written_error_channels() {
    let d = tmp("arm", "stats");
    let o = tankdyn(
        &d,
        &[
            "run",
            "t72_stab_class_d_on",
            "--quiet",
            "--out",
            "res",
            "--set",
            "duration=4",
            "--set",
            "outputs.plots=false",
            "--set",
            "armament.error_threshold_mrad=0.5",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&d.join("res"));
    let a = &s["armament"]["summary"];
    let (settle, th) = (
        a["settle"].as_f64().unwrap(),
        a["threshold_mrad"].as_f64().unwrap(),
    );
    assert_eq!(th, 0.5);
    let cols = csv_columns(&d.join("res/timeseries.csv"));
    let col = |name: &str| -> Vec<f64> {
        cols.iter()
            .find(|(h, _)| h.split(" [").next() == Some(name))
            .unwrap_or_else(|| panic!("no column {name}"))
            .1
            .iter()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let t = col("time");
    // serde_json's float parser may be 1 ulp off the written value; the sums differ from the
    // stepper's running sums in rounding only
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-300);
    let mut separates = false;
    for ch in [
        "gun_elev_error_mrad",
        "gun_azim_error_mrad",
        "muzzle_elev_error_mrad",
        "muzzle_azim_error_mrad",
        "hull_pitch_at_gun_mrad",
    ] {
        let x: Vec<f64> = col(ch)
            .into_iter()
            .zip(&t)
            .filter(|(_, t)| **t >= settle)
            .map(|(x, _)| x)
            .collect();
        let n = x.len() as f64;
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        let mean = x.iter().sum::<f64>() / n;
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let within = x.iter().filter(|v| v.abs() <= th).count() as f64 / n;
        let st = &a[ch];
        eprintln!(
            "{ch}: {} samples, RMS {rms:.4}, mean {mean:.4}, peak {peak:.4}, within {within:.3}",
            x.len()
        );
        assert_eq!(
            st["samples"].as_u64().unwrap(),
            x.len() as u64,
            "{ch} samples"
        );
        assert!(
            close(st["rms"].as_f64().unwrap(), rms),
            "{ch} RMS {} vs {rms}",
            st["rms"]
        );
        assert!(
            close(st["mean"].as_f64().unwrap(), mean),
            "{ch} mean {} vs {mean}",
            st["mean"]
        );
        assert!(
            close(st["peak"].as_f64().unwrap(), peak),
            "{ch} peak {} vs {peak}",
            st["peak"]
        );
        assert!(
            close(st["within"].as_f64().unwrap(), within),
            "{ch} within {} vs {within}",
            st["within"]
        );
        assert!(rms > 0.0, "{ch}");
        separates |= within > 0.0 && within < 1.0;
    }
    assert!(separates, "the threshold splits some channel's samples");
    let ratio = a["hull_pitch_at_gun_mrad"]["rms"].as_f64().unwrap()
        / a["gun_elev_error_mrad"]["rms"].as_f64().unwrap();
    assert!(close(a["elevation_ratio"].as_f64().unwrap(), ratio));
}

#[test]
fn stabilisation_ratio_versus_frequency() {
    let d = tmp("arm", "ratio");
    let s = run(
        &d,
        "t72_stab_ratio",
        "ratio",
        &[
            "--set",
            "duration=2",
            "--set",
            "armament.ratio.frequencies=[1.0, 4.0]",
        ],
    );
    let r = s["armament"]["stabilisation_ratio"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    for p in r {
        let ratio = p["ratio"].as_f64().unwrap();
        let dist = p["disturbance_mrad"].as_f64().unwrap();
        assert!((dist - 10.0).abs() < 0.1, "hull pitch amplitude {dist}");
        // Far above 1 at the hull's pitch frequencies, still above 1 at 4 Hz.
        let f = p["frequency"].as_f64().unwrap();
        assert!(ratio > if f < 2.0 { 5.0 } else { 1.0 }, "{p}");
    }
}

fn assert_bad(o: &Output, fragments: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr:\n{e}");
    assert!(!e.contains("panicked"), "panic: {e}");
    for f in fragments {
        assert!(e.contains(f), "`{f}` missing from:\n{e}");
    }
}

#[test]
fn bad_armament_input_exits_with_code_2() {
    let d = tmp("arm", "bad");
    let go = |set: &str| {
        tankdyn(
            &d,
            &[
                "run",
                "t72_stab_class_d_on",
                "--quiet",
                "--out",
                "res",
                "--set",
                "duration=1",
                "--set",
                set,
            ],
        )
    };
    assert_bad(
        &go("vehicle.armament.turret.yaw_inertia=-24000"),
        &["armament.turret.yaw_inertia", "must be > 0"],
    );
    assert_bad(
        &go("vehicle.armament.gun.inertia=-1"),
        &["armament.gun.inertia", "must be > 0"],
    );
    assert_bad(
        &go("vehicle.armament.turret.drive.ratio=0"),
        &["armament.turret.drive.ratio", "must be > 0"],
    );
    assert_bad(
        &go("vehicle.armament.stabiliser.elevation.rate_kp=500"),
        &["unstable", "armament.stabiliser"],
    );
    assert_bad(
        &go("armament.stabilizer=true"),
        &["armament.stabilizer", "unknown field"],
    );
    assert_bad(
        &go("vehicle.armament.turret.race.coulomb=5000"),
        &["armament.turret.race.static", "t72_armament.toml"],
    );
}
