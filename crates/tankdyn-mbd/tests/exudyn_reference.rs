//! The multibody engine against an independent implementation, Exudyn: 10-link revolute and
//! bushing chains released under gravity (`examples/bench_chain.rs`, built the same way in
//! `tools/mbd/bench_exudyn.py`) must give the same tip history within 1 mm over 1 s.
//!
//! Runs `tools/mbd/test_exudyn_compare.py` (Python `unittest`) on the `bench_chain` example
//! built with this test's profile. Without Exudyn: a failure under `CI=true` /
//! `TANKDYN_REQUIRE_REFERENCES=1`, a visible skip otherwise (`tankdyn_core::reference`).

use std::path::PathBuf;
use std::process::Command;

use tankdyn_core::reference;

#[test]
fn ten_link_chains_match_exudyn() {
    const TEST: &str = "tankdyn-mbd ten_link_chains_match_exudyn (Exudyn)";
    let Some(python) = reference::python_with(&["numpy", "exudyn"], TEST) else {
        return;
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    // The example, in the profile and target directory of this test binary
    // (target/<profile>/deps/<test> → target/<profile>/examples/bench_chain). Cargo has
    // released its build lock when tests run, so building it here is safe. `--workspace`
    // resolves features as `cargo test --workspace` does (the README's and CI's command),
    // which has built the example already: then this is a no-op. (Run alone with
    // `-p tankdyn-mbd`, the first call may build the dependencies once more.)
    let release = !cfg!(debug_assertions);
    let exe_dir = std::env::current_exe().unwrap();
    let profile_dir = exe_dir.parent().unwrap().parent().unwrap();
    let target_dir = profile_dir.parent().unwrap();
    let mut build = Command::new(env!("CARGO"));
    build
        .current_dir(&root)
        .args(["build", "-q", "--workspace", "--example", "bench_chain"])
        .env("CARGO_TARGET_DIR", target_dir);
    if release {
        build.arg("--release");
    }
    let st = build.status().expect("cargo runs");
    assert!(st.success(), "building the bench_chain example failed");
    let exe = profile_dir.join("examples").join("bench_chain");
    assert!(exe.exists(), "{} not built", exe.display());

    let out = Command::new(&python)
        .current_dir(root.join("tools/mbd"))
        .args(["-m", "unittest", "-v", "test_exudyn_compare"])
        .env("TANKDYN_BENCH_CHAIN", &exe)
        .output()
        .expect("python runs");
    let (so, se) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    eprintln!("{so}{se}");
    assert!(
        out.status.success(),
        "the Exudyn comparison failed:\n{so}{se}"
    );
    // unittest reports on stderr: both chains compared, none skipped ("OK (skipped=2)")
    assert!(
        se.contains("Ran 2 tests") && se.lines().any(|l| l.trim() == "OK"),
        "both chain comparisons must run and pass:\n{se}"
    );
    // the measured differences, printed by the script: each below 1 mm
    let diffs: Vec<f64> = so
        .lines()
        .filter_map(|l| l.split("max tip difference ").nth(1))
        .filter_map(|r| r.trim_end_matches(" m").trim().parse().ok())
        .collect();
    assert_eq!(diffs.len(), 2, "two differences printed:\n{so}");
    assert!(diffs.iter().all(|&d| d < 1e-3), "{diffs:?}");
}
