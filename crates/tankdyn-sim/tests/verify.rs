//! The S1.13 verdicts as a pure function of figures (`verify::evaluate`), tested in the
//! library: figures in, checks out, no process, no run.

use serde_json::json;
use tankdyn_sim::verify::{Figures, Status, evaluate};

fn figures(pitch_hz: f64, pitch_kind: &str, rms: [f64; 3], resolution: f64) -> Figures {
    let run = |v: f64, rms: f64| {
        json!({
            "speed_kmh": v, "completed": true, "rms_above_wheel1": rms,
            "bounce_psd": {"frequency": 1.45, "resolution": resolution, "segments": 1},
            "pitch_psd": {"frequency": 1.12, "resolution": resolution, "segments": 1},
        })
    };
    serde_json::from_value(json!({
        "vehicle": "T-72",
        "eigen": {
            "settle_time": 2.0, "coordinates": 1217, "wall_seconds": 1.0,
            "hull_modes": [
                {"frequency": pitch_hz, "damping_ratio": 0.2, "kind": pitch_kind,
                 "bounce": 0.01, "pitch": 0.18, "roll": 0.0, "surge": 0.26},
                {"frequency": 1.378, "damping_ratio": 0.26, "kind": "bounce",
                 "bounce": 0.4, "pitch": 0.02, "roll": 0.0, "surge": 0.01},
            ],
        },
        "ride": {"bounce": 1.510, "pitch": 1.059},
        "runs": [run(10.0, rms[0]), run(20.0, rms[1]), run(30.0, rms[2])],
    }))
    .unwrap()
}

fn status(f: &Figures, id: &str) -> Status {
    evaluate(f, 0.15, 0.25)
        .into_iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("check {id} missing"))
        .status
}

#[test]
fn a_model_in_the_band_with_pitch_below_bounce_passes_every_check() {
    let f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.1);
    let checks = evaluate(&f, 0.15, 0.25);
    let bad: Vec<_> = checks
        .iter()
        .filter(|c| !matches!(c.status, Status::Pass | Status::Skipped))
        .collect();
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(checks.iter().any(|c| c.status == Status::Pass));
}

#[test]
fn a_surge_pitch_mode_below_1_hz_fails_the_band_and_the_ride_model_checks() {
    let f = figures(0.668, "surge+pitch", [0.3, 0.9, 1.4], 0.1);
    assert_eq!(status(&f, "a.modes.pitch"), Status::Fail);
    assert_eq!(status(&f, "c.ride.pitch"), Status::Fail);
    assert_eq!(status(&f, "a.modes.bounce"), Status::Pass);
    assert_eq!(status(&f, "a.modes.order"), Status::Pass);
    // 1.378 against 1.510 Hz: −8.7 %, inside the 15 % tolerance.
    assert_eq!(status(&f, "c.ride.bounce"), Status::Pass);
    // The same figures with a tolerance below 8.7 % fail it: the check uses its argument.
    let c = evaluate(&f, 0.05, 0.25);
    let bounce = c.iter().find(|c| c.id == "c.ride.bounce").unwrap();
    assert_eq!(bounce.status, Status::Fail, "{}", bounce.measured);
}

#[test]
fn rms_that_does_not_grow_with_speed_fails() {
    let f = figures(1.10, "pitch", [0.3, 0.9, 0.8], 0.1);
    assert_eq!(status(&f, "b.rms_grows"), Status::Fail);
    let f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.1);
    assert_eq!(status(&f, "b.rms_grows"), Status::Pass);
}

#[test]
fn a_spectrum_coarser_than_the_limit_is_inconclusive_not_a_pass() {
    let f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.5);
    assert_eq!(status(&f, "a.psd.bounce@20kmh"), Status::Inconclusive);
    // At a finer resolution the same peak passes.
    let f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.1);
    assert_eq!(status(&f, "a.psd.bounce@20kmh"), Status::Pass);
}

#[test]
fn a_thrown_track_fails_check_d() {
    let mut f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.1);
    assert_eq!(status(&f, "d.no_thrown_track"), Status::Pass);
    f.runs[2].completed = false;
    f.runs[2].thrown_track = true;
    f.runs[2].error = Some("thrown track at t = 4.000 s: Left shoe 36".into());
    assert_eq!(status(&f, "d.no_thrown_track"), Status::Fail);
}

#[test]
fn the_engine_driven_analysis_is_judged_on_its_own_ids() {
    let f = figures(1.10, "pitch", [0.3, 0.9, 1.4], 0.1);
    assert_eq!(status(&f, "a.driven.pitch"), Status::Skipped);
    let mut f = figures(0.722, "pitch", [0.3, 0.9, 1.4], 0.1);
    let mut driven = f.eigen.clone().unwrap();
    driven.hull_modes[0].frequency = 0.977;
    driven.hull_modes[1].frequency = 1.431;
    f.eigen_driven = Some(driven);
    assert_eq!(
        status(&f, "a.driven.pitch"),
        Status::Fail,
        "0.977 Hz is below the band"
    );
    assert_eq!(status(&f, "a.driven.order"), Status::Pass);
    assert_eq!(status(&f, "a.driven.bounce"), Status::Pass);
    f.eigen_driven.as_mut().unwrap().hull_modes[0].frequency = 1.05;
    assert_eq!(status(&f, "a.driven.pitch"), Status::Pass);
    assert_eq!(
        status(&f, "a.modes.pitch"),
        Status::Fail,
        "the held case is judged apart"
    );
}
