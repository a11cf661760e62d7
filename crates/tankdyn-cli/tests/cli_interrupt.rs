//! Issue 11: a run stopped by Ctrl-C (SIGINT) or SIGTERM keeps its results. The `tankdyn`
//! process is sent the signal while it runs; it must exit 130 and leave a `timeseries.csv`
//! whose every row is complete (as many numbers as header columns, time increasing) and a
//! `summary.json` that says `interrupted` and counts exactly the rows on disk.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{summary, tmp};

/// Starts `tankdyn args` in `dir`, its output into files there (a pipe nobody reads could
/// fill and stall it).
fn spawn(dir: &Path, args: &[&str]) -> Child {
    let file = |n: &str| std::fs::File::create(dir.join(n)).unwrap();
    Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::from(file("stdout.txt")))
        .stderr(Stdio::from(file("stderr.txt")))
        .spawn()
        .expect("tankdyn starts")
}

/// Waits up to `secs` for `ready`; false when the time ran out or the process ended first.
fn wait_until(child: &mut Child, secs: f64, ready: impl Fn() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if ready() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Sends `signal` (`INT`, `TERM`) to the process.
fn send(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{signal} failed");
}

/// Waits up to `secs` for the process to end; its exit code (`None`: killed by a signal).
fn exit_code(child: &mut Child, secs: f64) -> Option<i32> {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code();
        }
        if t0.elapsed().as_secs_f64() > secs {
            let _ = child.kill();
            panic!("the process did not end within {secs} s of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn status_is(out: &Path, want: &str) -> bool {
    std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|s| s["status"] == want)
}

fn csv_bytes(out: &Path) -> u64 {
    std::fs::metadata(out.join("timeseries.csv")).map_or(0, |m| m.len())
}

/// Checks the folder an interrupted run left: `timeseries.csv` with complete rows, time
/// increasing, as many rows as `summary.json` counts, and the summary `interrupted` at the
/// last row's time. Returns the number of rows.
fn check_interrupted(out: &Path, stderr: &str) -> usize {
    let s = summary(out);
    assert_eq!(s["status"], "interrupted", "summary: {s:#}");
    assert_eq!(s["error_kind"], "interrupted", "summary: {s:#}");
    assert!(
        stderr.contains("interrupted"),
        "stderr does not say so:\n{stderr}"
    );
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(text.ends_with('\n'), "the last row is cut short");
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let columns = r.headers().unwrap().len();
    assert_eq!(
        columns,
        s["channels"].as_array().unwrap().len() + 1,
        "header columns: time and the summary's channels"
    );
    let mut rows = 0;
    let mut last = f64::NEG_INFINITY;
    for rec in r.records() {
        let rec = rec.expect("a readable row");
        assert_eq!(rec.len(), columns, "row {rows} is incomplete");
        let v: Vec<f64> = rec
            .iter()
            .map(|c| c.parse().expect("every cell a number"))
            .collect();
        assert!(v[0] > last, "time does not increase at row {rows}");
        last = v[0];
        rows += 1;
    }
    assert_eq!(s["samples"], rows, "summary.json counts the rows on disk");
    eprintln!(
        "{}: {rows} rows of {columns} columns, the last at t = {last} s",
        out.display()
    );
    let simulated = s["simulated_time"].as_f64().unwrap();
    assert!(
        simulated > 0.0 && simulated <= last + 1e-9,
        "simulated_time {simulated} s, last row at {last} s"
    );
    let e = s["error"].as_str().unwrap();
    assert!(e.contains("interrupted at t ="), "{e}");
    rows
}

/// The ride run of the default scenario, made long (600 s simulated), stopped by Ctrl-C
/// once more than the first 1 MiB of its time series is on disk (several thousand rows,
/// the write buffer flushed at least once, so the signal surely comes mid-run).
#[test]
fn ctrl_c_stops_a_ride_run_with_its_samples_and_an_interrupted_summary() {
    let dir = tmp("interrupt", "ride");
    let mut child = spawn(
        &dir,
        &[
            "run",
            "t72_class_d_20kmh",
            "--quiet",
            "--out",
            "r",
            "--set",
            "duration=600",
        ],
    );
    let out = dir.join("r");
    let started = wait_until(&mut child, 120.0, || {
        status_is(&out, "running") && csv_bytes(&out) > 0
    });
    assert!(
        started,
        "the run did not get under way (or ended before the signal): {}",
        std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
    );
    send(&child, "INT");
    let code = exit_code(&mut child, 60.0);
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    assert_eq!(code, Some(130), "exit code; stderr:\n{stderr}");
    let rows = check_interrupted(&out, &stderr);
    let s = summary(&out);
    assert!(
        rows > 1000 && (s["simulated_time"].as_f64().unwrap()) < 600.0,
        "{rows} rows, {} s simulated",
        s["simulated_time"]
    );
}

/// The multibody T-72 stopped by SIGTERM during its run (after settling, once its first
/// samples are on disk).
#[test]
fn sigterm_stops_a_multibody_run_with_its_samples_and_an_interrupted_summary() {
    let dir = tmp("interrupt", "multibody");
    let mut child = spawn(
        &dir,
        &[
            "run",
            "t72_mb_class_d_20kmh",
            "--quiet",
            "--out",
            "m",
            "--set",
            "duration=600",
        ],
    );
    let out = dir.join("m");
    let started = wait_until(&mut child, 300.0, || {
        status_is(&out, "running") && csv_bytes(&out) > 0
    });
    assert!(
        started,
        "the run did not get under way (or ended before the signal): {}",
        std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
    );
    send(&child, "TERM");
    let code = exit_code(&mut child, 120.0);
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    assert_eq!(code, Some(130), "exit code; stderr:\n{stderr}");
    let rows = check_interrupted(&out, &stderr);
    assert!(rows > 0, "{rows} rows");
}

/// The multibody T-72 stopped by Ctrl-C while it settles (the settle time made 100 s, the
/// largest allowed, several minutes of wall time): the run ends within seconds, exit 130,
/// with an `interrupted` summary and no samples (before the fix the settling phase did not
/// look at the stop request and ran its 100 s to the end).
#[test]
fn ctrl_c_stops_a_multibody_run_while_it_settles() {
    let dir = tmp("interrupt", "settling");
    let mut child = spawn(
        &dir,
        &[
            "run",
            "t72_mb_class_d_20kmh",
            "--quiet",
            "--out",
            "m",
            "--set",
            "multibody.settle_time=100",
        ],
    );
    let out = dir.join("m");
    let started = wait_until(&mut child, 300.0, || status_is(&out, "running"));
    assert!(
        started,
        "the run did not get under way: {}",
        std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
    );
    // well into the settling (the build is done when the summary says running)
    std::thread::sleep(Duration::from_secs(2));
    send(&child, "INT");
    let t0 = Instant::now();
    let code = exit_code(&mut child, 60.0);
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    assert_eq!(code, Some(130), "exit code; stderr:\n{stderr}");
    eprintln!("ended {:.2} s after the signal", t0.elapsed().as_secs_f64());
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted", "summary: {s:#}");
    assert_eq!(s["error_kind"], "interrupted", "summary: {s:#}");
    assert_eq!(s["samples"], 0, "summary: {s:#}");
    assert!(
        stderr.contains("interrupted"),
        "stderr does not say so:\n{stderr}"
    );
}

/// A mechanism run (`tankdyn mbd run`, the pendulum example made long: 5000 s at 1 kHz
/// output) stopped by Ctrl-C once its time series is being written.
#[test]
fn ctrl_c_stops_a_mechanism_run_with_its_samples_and_an_interrupted_summary() {
    let dir = tmp("interrupt", "mechanism");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/mbd/pendulum.toml"),
    )
    .unwrap();
    let text = text
        .replace("t_end = 5.0 ", "t_end = 5000.0 ")
        .replace("output_interval = 0.01 ", "output_interval = 0.001 ");
    assert!(text.contains("t_end = 5000.0") && text.contains("output_interval = 0.001"));
    std::fs::write(dir.join("pendulum.toml"), text).unwrap();
    let mut child = spawn(&dir, &["mbd", "run", "pendulum.toml", "--out", "p"]);
    let out = dir.join("p");
    let started = wait_until(&mut child, 120.0, || {
        status_is(&out, "running") && csv_bytes(&out) > 0
    });
    assert!(
        started,
        "the run did not get under way (or ended before the signal): {}",
        std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
    );
    send(&child, "INT");
    let code = exit_code(&mut child, 60.0);
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    assert_eq!(code, Some(130), "exit code; stderr:\n{stderr}");
    let rows = check_interrupted(&out, &stderr);
    assert!(rows > 100, "{rows} rows");
}
