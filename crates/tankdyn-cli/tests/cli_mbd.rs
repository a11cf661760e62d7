//! `tankdyn mbd run`: a mechanism file into a results folder; bad input exits with code 2.

use std::path::Path;
use std::process::Command;

mod common;
use common::tmp;

#[test]
fn pendulum_writes_results_folder() {
    let d = tmp("mbd", "pendulum");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/mbd/pendulum.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(["mbd", "run", model.to_str().unwrap(), "--out", "res"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("res/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["status"], "completed");
    assert_eq!(s["model"]["dof"], 1);
    let samples = s["samples"].as_u64().unwrap() as usize;
    let csv = std::fs::read_to_string(d.join("res/timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), samples + 1);
    assert!(csv.lines().next().unwrap().starts_with("time [s],"));
}

#[test]
fn bad_mechanism_exits_2() {
    let d = tmp("mbd", "bad");
    std::fs::write(
        d.join("bad.toml"),
        "name = \"x\"\n[[body]]\nname = \"a\"\nmass = -1.0\n",
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(["mbd", "run", "bad.toml"])
        .current_dir(&d)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("bad.toml") && !e.contains("panicked"), "{e}");
    let o = Command::new(env!("CARGO_BIN_EXE_tankdyn"))
        .args(["mbd", "run", "missing.toml"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
