//! Independent reference implementations (SciPy, Exudyn, …) for the comparison tests.
//!
//! A comparison test asks [`python_with`] for a Python interpreter that can import the
//! reference's modules. When one is missing:
//!
//! * with `CI=true` (or `1`) or `TANKDYN_REQUIRE_REFERENCES=1` in the environment the test
//!   **fails**, naming the missing reference and how to install it — CI cannot be green
//!   without the comparisons having run (`.ci/run` sets both);
//! * otherwise the test passes as *skipped* and says so on the terminal's standard error (not
//!   through the test harness's captured output, so `cargo test` shows it without
//!   `--nocapture`).
//!
//! The interpreter is `python3`, or the one named by `TANKDYN_PYTHON`.

use std::io::Write;
use std::process::Command;

/// Environment variable that makes a missing reference a test failure (besides `CI=true`).
pub const REQUIRE_ENV: &str = "TANKDYN_REQUIRE_REFERENCES";
/// Environment variable naming the Python interpreter (default `python3`).
pub const PYTHON_ENV: &str = "TANKDYN_PYTHON";

/// True when a missing reference must fail the test: `CI` or `TANKDYN_REQUIRE_REFERENCES`
/// set to `true`, `1` or `yes` (any case).
pub fn references_required() -> bool {
    let on = |k: &str| {
        std::env::var(k)
            .map(|v| matches!(v.trim().to_ascii_lowercase().as_str(), "1" | "true" | "yes"))
            .unwrap_or(false)
    };
    on("CI") || on(REQUIRE_ENV)
}

/// The Python interpreter the comparison tests run.
pub fn python() -> String {
    std::env::var(PYTHON_ENV)
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| "python3".to_string())
}

/// The interpreter when it imports every module of `modules`; otherwise the missing reference
/// is reported for `test` by [`missing`] (a panic in CI, a visible skip locally) and `None`
/// is returned.
pub fn python_with(modules: &[&str], test: &str) -> Option<String> {
    let py = python();
    let probe = |code: &str| {
        Command::new(&py)
            .args(["-c", code])
            .output()
            .map(|o| o.status.success())
    };
    match probe(&format!("import {}", modules.join(", "))) {
        Ok(true) => Some(py),
        Ok(false) => {
            let absent: Vec<&str> = modules
                .iter()
                .copied()
                .filter(|m| !matches!(probe(&format!("import {m}")), Ok(true)))
                .collect();
            missing(
                test,
                &format!(
                    "Python module(s) {} not importable by `{py}`",
                    if absent.is_empty() {
                        modules.join(", ")
                    } else {
                        absent.join(", ")
                    }
                ),
            );
            None
        }
        Err(e) => {
            missing(test, &format!("no Python interpreter `{py}` ({e})"));
            None
        }
    }
}

/// Reports that the reference `what` of `test` is missing: panics (fails the test) when
/// [`references_required`], otherwise writes a `SKIPPED` line straight to standard error.
pub fn missing(test: &str, what: &str) {
    let msg = format!(
        "reference missing for {test}: {what}; install it with \
         `python3 -m pip install numpy scipy exudyn` (or name an interpreter in {PYTHON_ENV})"
    );
    if references_required() {
        panic!(
            "{msg}. A missing reference fails the test when CI=true or {REQUIRE_ENV}=1 \
             (set here)."
        );
    }
    // The harness captures print!/eprint!; a direct write to the stderr handle is shown.
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {msg} (without CI=true / {REQUIRE_ENV}=1 this is a skip, not a failure)"
    );
}
