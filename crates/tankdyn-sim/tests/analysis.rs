//! The run analyses as functions of recorded samples: synthetic records whose answers are
//! known in closed form (a sine's frequency, RMS = amplitude/√2, a constant's mean), so a
//! wrong window, channel or scaling fails.

use std::f64::consts::{PI, SQRT_2};

use tankdyn_core::{Channel, MemoryRecorder, Recorder};
use tankdyn_sim::multibody;

fn record(
    fs: f64,
    duration: f64,
    channels: &[&str],
    f: impl Fn(f64) -> Vec<f64>,
) -> MemoryRecorder {
    let mut m = MemoryRecorder::default();
    let ch: Vec<Channel> = channels.iter().map(|n| Channel::new(n, "", "")).collect();
    m.begin(&ch);
    let n = (duration * fs).round() as usize;
    for i in 0..=n {
        let t = i as f64 / fs;
        let _ = m.record(t, &f(t));
    }
    m
}

#[test]
fn the_multibody_analysis_finds_known_frequencies_levels_and_means() {
    let (fs, weight, radius) = (200.0, 4.0e5, 0.3);
    let names = [
        "hull.height",
        "hull.pitch",
        "hull.speed",
        "above_wheel_1.az",
        "L.wheel1.az",
        "L.sprocket_speed",
        "L.ground_force",
        "R.ground_force",
    ];
    // Before t = 4 s a large transient that the window must exclude.
    let m = record(fs, 84.0, &names, |t| {
        let junk = if t < 4.0 { 1e3 } else { 0.0 };
        vec![
            0.8 + 0.01 * (2.0 * PI * 1.5 * t).sin() + junk,
            0.001 + 0.002 * (2.0 * PI * 1.1 * t).sin() + junk,
            5.0 + junk,
            0.7 * (2.0 * PI * 2.25 * t).sin() + junk,
            0.3 + junk,
            5.0 / 0.3 * 1.02,
            0.5 * weight,
            0.5 * weight,
        ]
    });
    let a = multibody::analyse(&m, 4.0, weight, None, 0.0, Some(4096), radius);
    assert!(a.notes.is_empty(), "{:?}", a.notes);
    let b = a.bounce_psd.as_ref().unwrap();
    let p = a.pitch_psd.as_ref().unwrap();
    let w = a.above_wheel1_psd.as_ref().unwrap();
    assert!((b.resolution - fs / 4096.0).abs() < 1e-12);
    for (peak, f) in [(b, 1.5), (p, 1.1), (w, 2.25)] {
        assert!(
            (peak.frequency - f).abs() < peak.resolution,
            "{} Hz for {f}",
            peak.frequency
        );
    }
    assert!(
        (a.above_wheel1_acc.rms - 0.7 / SQRT_2).abs() < 1e-3,
        "{}",
        a.above_wheel1_acc.rms
    );
    assert!((a.wheel1_acc.mean - 0.3).abs() < 1e-12);
    assert!((a.pitch.mean - 0.001).abs() < 1e-5, "{}", a.pitch.mean);
    assert!(
        (a.pitch.rms - 0.002 / SQRT_2).abs() < 1e-5,
        "{}",
        a.pitch.rms
    );
    assert!((a.speed_mean - 5.0).abs() < 1e-12);
    // The track is laid 2 % faster than the hull moves: slip 1 − 1/1.02.
    assert!((a.slip.unwrap() - (1.0 - 1.0 / 1.02)).abs() < 1e-12);
    assert!((a.ground_force_over_weight - 1.0).abs() < 1e-12);
    assert_eq!((a.from, a.to), (4.0, 84.0));
}

#[test]
fn too_short_a_window_is_a_note_not_a_figure() {
    let m = record(200.0, 1.0, &["hull.height"], |t| vec![t]);
    let a = multibody::analyse(&m, 0.95, 1.0, None, 0.0, None, 0.3);
    assert!(a.bounce_psd.is_none());
    assert!(a.notes[0].contains("too few"), "{:?}", a.notes);
}

#[test]
fn the_ride_analysis_reports_each_vertical_acceleration() {
    let fs = 500.0;
    let m = record(
        fs,
        120.0,
        &["hull.z_acc", "above_wheel_1.az", "hull.pitch"],
        |t| {
            vec![
                0.5 * (2.0 * PI * 1.4 * t).sin(),
                0.9 * (2.0 * PI * 1.9 * t).sin(),
                0.01,
            ]
        },
    );
    let out = std::env::temp_dir().join("tankdyn_sim_analysis_ride");
    let (a, _) = tankdyn_sim::analysis::analyse_ride(&m, fs, &out, false, "", "");
    let names: Vec<&str> = a.iter().map(|x| x.channel.as_str()).collect();
    assert_eq!(names, ["hull.z_acc", "above_wheel_1.az"]);
    for (x, f, amp) in [(&a[0], 1.4, 0.5), (&a[1], 1.9, 0.9)] {
        let p = x.natural_frequency.as_ref().unwrap();
        assert!((p.frequency - f).abs() < 0.02, "{} Hz for {f}", p.frequency);
        let c = x.comfort.as_ref().unwrap();
        assert!((c.rms - amp / SQRT_2).abs() < 1e-3 * amp, "{}", c.rms);
    }
}
