//! Issue 11's reproducers at the command line, each as it was reported: panics, hangs,
//! missing budgets, silent nonsense, unlocated errors and results folders that lied. Each
//! must now end at once with exit 2 and a message that names where the problem was written
//! (file and line, or the `--set`) and the key. (Andrews' mechanism and the 172° pendulum are
//! in tankdyn-mbd's tests; the interrupts in cli_interrupt.rs.)

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_bad_input, stderr, tmp};

/// Runs `tankdyn args` in `dir`; fails the test when it has not ended after `secs` (a hang).
fn within(secs: u64, dir: &Path, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("tankdyn starts");
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            panic!("tankdyn {} hangs (no end after {secs} s)", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn repo_file(rel: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(rel),
    )
    .unwrap()
}

/// The shipped vehicle files copied into `dir` (includes resolve beside them).
fn t72_files(dir: &Path) {
    let vehicles = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicles");
    for e in std::fs::read_dir(vehicles).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// `modes --set 'suspension.station[0].x=1e154'` exited 101 at an `expect` (k·x² overflowed);
/// x = 1e20 m printed modes.
#[test]
fn a_wheel_station_far_away_is_refused_not_a_panic() {
    let d = tmp("issue11", "station");
    for x in ["1e154", "1e20"] {
        let set = format!("suspension.station[0].x={x}");
        let o = within(30, &d, &["modes", "--set", &set]);
        assert_bad_input(
            &o,
            &[
                &format!("--set {set}"),
                "key `suspension.station[0].x`",
                "±50 m",
            ],
        );
    }
}

/// `tankdyn run --set vehicle.armament.sensors.hull_yaw_gyro.bandwidth=1e308` (also
/// `rate_ki`, `angle_gain`, the gyro bias, the trunnion position) ran for ever in the
/// stabiliser's stability check.
#[test]
fn huge_stabiliser_settings_are_refused_not_a_hang() {
    let d = tmp("issue11", "stabiliser");
    for (set, key) in [
        (
            "vehicle.armament.sensors.hull_yaw_gyro.bandwidth=1e308",
            "armament.sensors.hull_yaw_gyro.bandwidth",
        ),
        (
            "vehicle.armament.stabiliser.elevation.rate_ki=1e308",
            "armament.stabiliser.elevation.rate_ki",
        ),
        (
            "vehicle.armament.stabiliser.azimuth.angle_gain=1e308",
            "armament.stabiliser.azimuth.angle_gain",
        ),
        (
            "vehicle.armament.sensors.gun_gyro.bias=1e308",
            "armament.sensors.gun_gyro.bias",
        ),
        ("vehicle.gun.trunnion=[1e200, 0, 1.72]", "gun.trunnion[0]"),
    ] {
        let o = within(30, &d, &["run", "--quiet", "--out", "o", "--set", set]);
        // the message quotes the override as written, `vehicle.` included
        assert_bad_input(&o, &[&format!("--set {set}"), &format!("key `{key}`")]);
        assert!(!d.join("o").exists(), "{set}: a results folder was made");
    }
}

/// `include = ["sub/../v.toml", "sub/../v.toml"]` grew exponentially; with one alias it ended
/// only at "File name too long" after an 8 KB message that never said "cycle".
#[test]
fn include_cycles_through_path_aliases_end_at_once_and_name_the_cycle() {
    let d = tmp("issue11", "cycle");
    t72_files(&d);
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let t72 = repo_file("vehicles/t72.toml");
    for (name, include) in [
        ("v.toml", r#"["sub/../v.toml", "sub/../v.toml"]"#),
        ("w.toml", r#""sub/../w.toml""#),
    ] {
        std::fs::write(d.join(name), format!("include = {include}\n{t72}")).unwrap();
        let o = within(10, &d, &["vehicle", "show", name]);
        assert_bad_input(
            &o,
            &[
                &format!("{name}:1: key `include`"),
                "a cycle",
                &format!("{name} → sub/../{name}"),
            ],
        );
        assert!(stderr(&o).len() < 1000, "{}", stderr(&o));
    }
}

/// `include = "/dev/zero"` or a FIFO never ended.
#[test]
fn includes_of_a_device_or_a_fifo_are_refused_before_reading() {
    let d = tmp("issue11", "device");
    t72_files(&d);
    let made = Command::new("mkfifo")
        .arg(d.join("fifo.toml"))
        .status()
        .unwrap();
    assert!(made.success());
    let t72 = repo_file("vehicles/t72.toml");
    for target in ["/dev/zero", "fifo.toml"] {
        std::fs::write(d.join("v.toml"), format!("include = \"{target}\"\n{t72}")).unwrap();
        let o = within(10, &d, &["vehicle", "show", "v.toml"]);
        assert_bad_input(
            &o,
            &[
                "v.toml:1: key `include`",
                &format!("cannot read `{target}`"),
                "not a regular file",
            ],
        );
    }
    // the same for a scenario's data file and a table given to psd
    let o = within(
        10,
        &d,
        &["psd", "fifo.toml", "--column", "x", "--fs", "100"],
    );
    assert_bad_input(&o, &["fifo.toml", "not a regular file"]);
}

/// No budgets: `sweep --vary duration=1:2:1000000000` aborted allocating 24 GB; `frf
/// --points` had no cap; a mechanism with `t_end = 1e9` or `step = 1e-12`, a multibody
/// `step = 1e-12`, and `speed = 0, duration = 1e6` (≈ 200 GB of CSV) were accepted.
#[test]
fn runs_beyond_the_budgets_are_refused_before_they_start() {
    let d = tmp("issue11", "budgets");
    let o = within(
        30,
        &d,
        &[
            "sweep",
            "t72_class_d_20kmh",
            "--quiet",
            "--out",
            "s",
            "--vary",
            "duration=1:2:1000000000",
        ],
    );
    assert_bad_input(&o, &["--vary duration=1:2:1000000000", "from 1 to 100000"]);
    let o = within(30, &d, &["frf", "--points", "1000000000000"]);
    assert_bad_input(&o, &["--points", "[2, 100000]"]);
    let pendulum = repo_file("examples/mbd/pendulum.toml");
    for (from, to, key) in [
        ("t_end = 5.0 ", "t_end = 1e9 ", "solver.t_end"),
        ("step = 1e-3 ", "step = 1e-12 ", "solver.step"),
    ] {
        assert!(pendulum.contains(from));
        std::fs::write(d.join("p.toml"), pendulum.replace(from, to)).unwrap();
        let o = within(30, &d, &["mbd", "run", "p.toml", "--out", "m"]);
        assert_bad_input(&o, &["p.toml:", &format!("key `{key}`"), "budget"]);
    }
    let o = within(
        30,
        &d,
        &[
            "run",
            "t72_mb_class_d_20kmh",
            "--quiet",
            "--out",
            "mb",
            "--set",
            "multibody.step=1e-12",
        ],
    );
    assert_bad_input(&o, &["--set multibody.step=1e-12", "key `multibody.step`"]);
    let o = within(
        30,
        &d,
        &[
            "run",
            "--quiet",
            "--out",
            "r",
            "--set",
            "speed=0",
            "--set",
            "duration=1e6",
        ],
    );
    assert_bad_input(&o, &["samples", "shorten the run"]);
    assert!(stderr(&o).contains("duration") || stderr(&o).contains("output_rate"));
}

/// Silent nonsense: a hull point at 1e200 m completed with exit 0; an empty mechanism file
/// ran; 4-element position arrays lost their last element; a total mass of inf kg was
/// printed; `preload = inf` was diagnosed as "a body without mass".
#[test]
fn nonsense_values_are_refused_with_their_key() {
    let d = tmp("issue11", "nonsense");
    let o = within(
        30,
        &d,
        &[
            "vehicle",
            "show",
            "t72",
            "--set",
            "point[0].at=[1e200, 0, 0]",
        ],
    );
    assert_bad_input(
        &o,
        &[
            "--set point[0].at=[1e200, 0, 0]",
            "key `point[0].at",
            "±50 m",
        ],
    );
    std::fs::write(d.join("empty.toml"), "").unwrap();
    let o = within(30, &d, &["mbd", "run", "empty.toml", "--out", "e"]);
    assert_bad_input(&o, &["empty.toml:1: key `body`", "at least one [[body]]"]);
    let o = within(
        30,
        &d,
        &[
            "vehicle",
            "show",
            "t72",
            "--set",
            "hull.cg=[1.0, 0, 1.0, 4.0]",
        ],
    );
    assert_bad_input(&o, &["key `hull.cg`", "has 4 elements"]);
    let pendulum = repo_file("examples/mbd/pendulum.toml");
    let at = "position = { value = [0.909297, 0.0, 0.416147]";
    assert!(pendulum.contains(at));
    std::fs::write(
        d.join("p4.toml"),
        pendulum.replace(at, "position = { value = [0.909297, 0.0, 0.416147, 7.0]"),
    )
    .unwrap();
    let o = within(30, &d, &["mbd", "run", "p4.toml", "--out", "m"]);
    assert_bad_input(
        &o,
        &["p4.toml:15: key `body[0].position`", "has 4 elements"],
    );
    let o = within(
        30,
        &d,
        &["vehicle", "show", "t72", "--set", "hull.mass=inf"],
    );
    assert_bad_input(&o, &["--set hull.mass=inf", "key `hull.mass`", "finite"]);
    let spring = "[[force]]\ntype = \"spring_damper\"\nname = \"s\"\nbody_i = \"ground\"\n\
                  body_j = \"bob\"\npoint_i = [0.0, 0.0, 0.0]\npoint_j = [0.909297, 0.0, 0.416147]\n\
                  stiffness = 1.0\npreload = inf\n";
    std::fs::write(d.join("pre.toml"), format!("{pendulum}\n{spring}")).unwrap();
    let o = within(30, &d, &["mbd", "run", "pre.toml", "--out", "m"]);
    assert_bad_input(&o, &["pre.toml:", "key `force[0].preload`", "finite"]);
    assert!(!stderr(&o).contains("without mass"), "{}", stderr(&o));
}

/// Unlocated errors: the mechanism loader gave a line but no key, and inside `[[force]]` the
/// table's line; TOML "duplicate key" and integer overflow named no key; non-UTF-8 files got
/// no line; a bad cell in a mechanism's CSV table named neither the CSV nor its line;
/// `speed = 1e308` blamed `course.length`.
#[test]
fn every_error_names_file_line_and_key() {
    let d = tmp("issue11", "located");
    t72_files(&d);
    let pendulum = repo_file("examples/mbd/pendulum.toml");
    // a wrong value inside [[force]]: the value's own line, not the table's
    let spring = "[[force]]\ntype = \"spring_damper\"\nname = \"s\"\nbody_i = \"ground\"\n\
                  body_j = \"bob\"\npoint_i = [0.0, 0.0, 0.0]\npoint_j = [0.909297, 0.0, 0.416147]\n\
                  stiffness = \"stiff\"\n";
    let text = format!("{pendulum}\n{spring}");
    let line = text
        .lines()
        .position(|l| l.starts_with("stiffness"))
        .unwrap()
        + 1;
    std::fs::write(d.join("f.toml"), &text).unwrap();
    let o = within(30, &d, &["mbd", "run", "f.toml", "--out", "m"]);
    assert_bad_input(&o, &[&format!("f.toml:{line}: key `force[0].stiffness`")]);
    // duplicate key and integer overflow
    let t72 = repo_file("vehicles/t72.toml");
    std::fs::write(d.join("dup.toml"), format!("{t72}[hull]\nmass = 1\n")).unwrap();
    let o = within(30, &d, &["vehicle", "show", "dup.toml"]);
    let n = t72.lines().count() + 1;
    assert_bad_input(&o, &[&format!("dup.toml:{n}: key `hull`"), "duplicate key"]);
    // the hull's mass, the first `mass` after `[hull]`, written as an integer that overflows
    let hull = t72.find("\n[hull]\n").unwrap();
    let at = hull + t72[hull..].find("\nmass = { value = ").unwrap() + 1;
    let line = t72[..at].lines().count() + 1;
    let value_at = at + "mass = { value = ".len();
    let value_end = value_at + t72[value_at..].find(',').unwrap();
    let big = format!(
        "{}99999999999999999999{}",
        &t72[..value_at],
        &t72[value_end..]
    );
    std::fs::write(d.join("big.toml"), big).unwrap();
    let o = within(30, &d, &["vehicle", "show", "big.toml"]);
    assert_bad_input(
        &o,
        &[&format!("big.toml:{line}: key `hull.mass`"), "overflow"],
    );
    // not UTF-8: the line of the first bad byte
    let mut bytes = t72.clone().into_bytes();
    let at = t72.find("[gun]").unwrap();
    bytes.splice(at..at, [b'#', 0xff, b'\n']);
    std::fs::write(d.join("bin.toml"), bytes).unwrap();
    let line = t72[..at].lines().count() + 1;
    let o = within(30, &d, &["vehicle", "show", "bin.toml"]);
    assert_bad_input(&o, &[&format!("bin.toml:{line}: byte 0xff"), "not UTF-8"]);
    // a bad cell in a mechanism's CSV table: the table and its line, under the key naming it
    std::fs::write(
        d.join("arm.toml"),
        repo_file("examples/mbd/suspension_arm.toml"),
    )
    .unwrap();
    let csv = repo_file("examples/mbd/sprocket_speed.csv");
    let mut rows: Vec<String> = csv.lines().map(String::from).collect();
    let k = rows
        .iter()
        .position(|r| r.starts_with(|c: char| c.is_ascii_digit()))
        .unwrap()
        + 1;
    let mut cells: Vec<&str> = rows[k].split(',').collect();
    cells[1] = "abc";
    rows[k] = cells.join(",");
    std::fs::write(d.join("sprocket_speed.csv"), rows.join("\n") + "\n").unwrap();
    let o = within(30, &d, &["mbd", "run", "arm.toml", "--out", "a"]);
    assert_bad_input(
        &o,
        &[
            "arm.toml:",
            ".function.file`",
            &format!("sprocket_speed.csv: line {}", k + 1),
            "`abc` is not a number",
        ],
    );
    // a key that a --set makes up is blamed on that --set, not on line 1 of the file
    let o = within(30, &d, &["vehicle", "show", "t72", "--set", "bogus.key=1"]);
    assert_bad_input(&o, &["--set bogus.key=1: key `bogus` unknown field"]);
    // a derived rule names the key the user wrote
    let o = within(
        30,
        &d,
        &["run", "--quiet", "--out", "r", "--set", "speed=1e308"],
    );
    assert_bad_input(&o, &["--set speed=1e308", "key `speed`"]);
    assert!(!stderr(&o).contains("course.length"), "{}", stderr(&o));
}

/// Results folders: a run into an earlier run's folder left that run's summary and plots
/// beside the new CSV; `--out` overwrote a user's own files without a word; `--out` at a file
/// exited 1 instead of 2.
#[test]
fn results_folders_never_mix_runs_or_overwrite_the_users_files() {
    let d = tmp("issue11", "folders");
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["run", "--quiet", "--out", out, "--set", "duration=2"];
        args.extend(extra);
        within(60, &d, &args)
    };
    let o = run("r", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plots: Vec<String> = std::fs::read_dir(d.join("r"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect();
    assert!(!plots.is_empty(), "the first run writes plots");
    // the second run into the same folder writes no plots: none of the first run's may stay
    let o = run("r", &["--set", "outputs.plots=false"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for p in &plots {
        assert!(
            !d.join("r").join(p).exists(),
            "stale {p} of the earlier run"
        );
    }
    let s = common::summary(&d.join("r"));
    assert_eq!(s["status"], "completed");
    assert_eq!(s["scenario"]["overrides"][1], "outputs.plots=false");
    // a folder of the user's own is not written into without --force
    std::fs::create_dir_all(d.join("own")).unwrap();
    std::fs::write(d.join("own/keep.txt"), "mine").unwrap();
    let o = run("own", &[]);
    assert_bad_input(&o, &["own", "not a tankdyn results folder", "--force"]);
    assert_eq!(
        std::fs::read_to_string(d.join("own/keep.txt")).unwrap(),
        "mine"
    );
    assert!(!d.join("own/summary.json").exists());
    // --out at a file is bad input, and the file is untouched
    std::fs::write(d.join("notes.txt"), "my notes").unwrap();
    let o = run("notes.txt", &[]);
    assert_bad_input(&o, &["notes.txt", "is a file"]);
    assert_eq!(
        std::fs::read_to_string(d.join("notes.txt")).unwrap(),
        "my notes"
    );
}

/// A kinematic analysis of a mechanism that is not fully driven is a usage error (exit 2,
/// naming the option), found by the fuzz test (it was a failed run, exit 1).
#[test]
fn kinematics_of_an_undriven_mechanism_is_a_usage_error() {
    let d = tmp("issue11", "kinematics");
    std::fs::write(d.join("p.toml"), repo_file("examples/mbd/pendulum.toml")).unwrap();
    let o = within(
        30,
        &d,
        &[
            "mbd",
            "run",
            "p.toml",
            "--out",
            "k",
            "--analysis",
            "kinematics",
        ],
    );
    assert_bad_input(
        &o,
        &["--analysis kinematics", "p.toml has 1 degrees of freedom"],
    );
}

/// Usage errors name the option: `frf --fmin -1` was "unexpected argument '-1'".
#[test]
fn negative_option_values_are_values_not_flags() {
    let d = tmp("issue11", "negative");
    let o = within(30, &d, &["frf", "--fmin", "-1"]);
    assert_bad_input(&o, &["--fmin", "got -1"]);
    let o = within(30, &d, &["frf", "--points", "-1"]);
    assert_bad_input(&o, &["--points"]);
}
