//! Issue 16, item 5, end to end: `tankdyn plot` overlays several runs with a legend, `frf`
//! writes a Bode plot beside its CSV, `compare` warns about a natural frequency on a band edge
//! or on the shoe-passing frequency, and `run` writes the armament's errors. (The plot
//! decisions themselves — ranges, floors, ticks, clipping — are unit-tested in tankdyn-plot.)

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tankdyn"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tankdyn-cli-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// `timeseries.csv` with a `time` column at `fs` and the given `name [unit]` columns.
fn write_csv(path: &Path, header: &str, cols: &[&[f64]], fs: f64) {
    let mut s = format!("time [s],{header}\n");
    for k in 0..cols[0].len() {
        let _ = write!(s, "{}", k as f64 / fs);
        for c in cols {
            let _ = write!(s, ",{:e}", c[k]);
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// The text of every `<text>` element of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = t.split_once('>')?.1;
            Some(body.split_once("</text>")?.0.trim().to_string())
        })
        .collect()
}

#[test]
fn plot_overlays_several_runs_with_a_legend() {
    let d = tmpdir("overlay");
    let fs = 100.0;
    for (name, gain) in [("soft", 1.0), ("stiff", 0.5)] {
        let run = d.join(name);
        std::fs::create_dir_all(&run).unwrap();
        let t: Vec<f64> = (0..2000).map(|k| k as f64 / fs).collect();
        let pitch: Vec<f64> = t.iter().map(|t| gain * 0.01 * (6.0 * t).sin()).collect();
        let z: Vec<f64> = t.iter().map(|t| gain * 0.02 * (9.0 * t).cos()).collect();
        write_csv(
            &run.join("timeseries.csv"),
            "hull.pitch [rad],hull.z [m]",
            &[&pitch, &z],
            fs,
        );
    }
    let o = run(
        &d,
        &[
            "plot",
            "soft",
            "stiff",
            "--label",
            "soft springs",
            "--label",
            "stiff springs",
            "--out",
            "th.svg",
            "--psd",
            "psd.svg",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let th = svg_texts(&std::fs::read_to_string(d.join("th.svg")).unwrap());
    // one panel per channel, one legend entry per run in each
    assert_eq!(
        th.iter().filter(|t| *t == "soft springs").count(),
        2,
        "{th:?}"
    );
    assert_eq!(th.iter().filter(|t| *t == "stiff springs").count(), 2);
    assert!(th.iter().any(|t| t == "hull.pitch [rad]") && th.iter().any(|t| t == "hull.z [m]"));
    assert!(th.iter().any(|t| t == "soft springs vs stiff springs"));
    let psd = svg_texts(&std::fs::read_to_string(d.join("psd.svg")).unwrap());
    assert_eq!(
        psd.iter().filter(|t| *t == "stiff springs").count(),
        2,
        "{psd:?}"
    );
    assert!(psd.iter().any(|t| t == "PSD [(rad)²/Hz]") && psd.iter().any(|t| t == "PSD [(m)²/Hz]"));
    // one label per run, or none
    let o = run(&d, &["plot", "soft", "stiff", "--label", "only one"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("one label per run"));
    // one unit per panel
    let t: Vec<f64> = (0..200).map(|k| k as f64).collect();
    std::fs::create_dir_all(d.join("mrad")).unwrap();
    write_csv(
        &d.join("mrad/timeseries.csv"),
        "hull.pitch [deg],hull.z [m]",
        &[&t, &t],
        fs,
    );
    let o = run(&d, &["plot", "soft", "mrad", "--out", "x.svg"]);
    // degrees are converted to rad by the table reader, so this one is fine
    assert!(o.status.success(), "{}", stderr(&o));
    write_csv(
        &d.join("mrad/timeseries.csv"),
        "hull.pitch [m],hull.z [m]",
        &[&t, &t],
        fs,
    );
    let o = run(&d, &["plot", "soft", "mrad", "--out", "x.svg"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("one panel holds one unit"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn frf_writes_a_bode_plot_beside_its_csv() {
    let d = tmpdir("frf");
    let o = run(&d, &["frf", "--points", "80", "--out", "frf.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(d.join("frf_bode.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    // anti-phase tracks: no bounce and no pitch, which the plot says instead of drawing noise
    let o = run(
        &d,
        &[
            "frf",
            "--points",
            "80",
            "--speed",
            "5",
            "--tracks",
            "anti-phase",
            "--out",
            "roll.csv",
            "--plot",
            "roll.svg",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!d.join("roll_bode.png").exists());
    let texts = svg_texts(&std::fs::read_to_string(d.join("roll.svg")).unwrap());
    assert!(texts.iter().any(|t| t == "phase [deg]"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "|H| [rad/m]") && texts.iter().any(|t| t == "hull.roll"));
    assert!(
        texts
            .iter()
            .any(|t| t.contains("hull.z is numerically zero")),
        "{texts:?}\n{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("note: hull.z is numerically zero"));
    let o = run(
        &d,
        &["frf", "--points", "20", "--out", "quiet.csv", "--no-plot"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("quiet.csv").is_file() && !d.join("quiet_bode.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// A record at 200 Hz for 40 s: `x(t)`, plus a little noise so every PSD bin is positive.
fn record(x: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut s = 12345u64;
    (0..8000)
        .map(|k| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let n = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            x(k as f64 / 200.0) + 0.01 * n
        })
        .collect()
}

#[test]
fn compare_warns_when_the_natural_frequency_is_a_band_edge_or_shoe_passing() {
    let d = tmpdir("compare");
    use std::f64::consts::TAU;
    // a PSD that falls with frequency (a random walk, 1/f²): its largest bin in 0.5-10 Hz is
    // the 0.5 Hz edge, and the bin below it, 0.25 Hz, is higher still
    let steps = record(|_| 0.0);
    let mut x = 0.0;
    let falling: Vec<f64> = steps
        .iter()
        .map(|n| {
            x = 0.999 * x + n;
            x
        })
        .collect();
    write_csv(&d.join("test.csv"), "az [m/s^2]", &[&falling], 200.0);
    let o = run(
        &d,
        &[
            "compare",
            "--test",
            "test.csv",
            "--sim",
            "test.csv",
            "--map",
            "az=az",
            "--no-align",
            "--segment",
            "4",
            "--out",
            "edge",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: test `az`: the natural frequency"),
        "{e}"
    );
    assert!(e.contains("band edge 0.5 Hz"), "{e}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("edge/compare.json")).unwrap())
            .unwrap();
    let w = json["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 2, "test and simulation: {w:?}");
    assert!(
        std::fs::read_to_string(d.join("edge/compare.md"))
            .unwrap()
            .contains("**Warning:**")
    );
    // a CSV simulation has no vehicle: the shoe-passing check is not made, and it says so
    assert!(json["shoe_passing"].is_null());
    assert!(e.contains("shoe-passing frequency not checked"), "{e}");

    // the multibody T-72 on the platform at 1 m/s: 0.137 m shoes pass at 7.30 Hz, and a
    // record dominated by them peaks there
    let sim = d.join("mb");
    std::fs::create_dir_all(&sim).unwrap();
    std::fs::write(
        sim.join("summary.json"),
        r#"{"scenario": {"file": "builtin:t72_mb_platform.toml", "overrides": []}}"#,
    )
    .unwrap();
    let shoes = record(|t| (7.3 * TAU * t).sin() + 0.2 * (1.5 * TAU * t).sin());
    let speed = vec![1.0; shoes.len()];
    write_csv(
        &sim.join("timeseries.csv"),
        "hull.speed [m/s],above_wheel_1.az [m/s^2]",
        &[&speed, &shoes],
        200.0,
    );
    let mode = record(|t| (1.5 * TAU * t).sin() + 0.2 * (7.3 * TAU * t).sin());
    write_csv(&d.join("measured.csv"), "az [m/s^2]", &[&mode], 200.0);
    let o = run(
        &d,
        &[
            "compare",
            "--test",
            "measured.csv",
            "--sim",
            "mb",
            "--map",
            "az=above_wheel_1.az",
            "--no-align",
            "--out",
            "shoe",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("shoe/compare.json")).unwrap())
            .unwrap();
    assert_eq!(json["shoe_passing"]["pitch"], 0.137, "{json}");
    let w: Vec<&str> = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // the simulation's 7.3 Hz is flagged, the test's 1.5 Hz resonance is not
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("simulation `above_wheel_1.az`"), "{w:?}");
    assert!(w[0].contains("shoe-passing frequency 7.299 Hz"), "{w:?}");
    assert!(e.contains("warning: simulation `above_wheel_1.az`"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_stabilised_run_plots_its_gun_errors() {
    let d = tmpdir("armament");
    let o = run(
        &d,
        &[
            "run",
            "t72_stab_class_d_on",
            "--quiet",
            "--out",
            "r",
            "--set",
            "duration=3",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(d.join("r/armament.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    // five panels (four errors and the hull pitch at the gun): 300 + 5 · 250 px
    assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 1550);
    // the hull alone: no armament plot
    let o = run(
        &d,
        &[
            "run",
            "t72_class_d_20kmh",
            "--quiet",
            "--out",
            "h",
            "--set",
            "duration=2",
            "--set",
            "armament.enabled=false",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("h/hull_motion.png").is_file() && !d.join("h/armament.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}
