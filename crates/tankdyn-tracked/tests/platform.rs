//! The vehicle-platform test of seed 001 (S1.11) on the full multibody T-72: climb, on top,
//! descend at 1 m/s, with the hull pitch history of the seed's Fig. 5 (nose up while
//! climbing, level on top, nose down while descending, level after).
//!
//! The expectations are geometric, not earlier output: the platform is 0.3 m high (EST, as
//! in `examples/platform.rs` and the built-in platform scenario), so with the whole vehicle
//! on top the hull is 0.3 m higher and level again; the nose-up extreme must occur while a
//! road wheel is on the up-ramp (hull origin between the ramp foot − half the wheelbase and
//! the ramp top + half the wheelbase), and the nose-down extreme while one is on the
//! down-ramp; their size is of the order of the platform height over the track's ground
//! length, atan(h / wheelbase) = 4.3°, amplified by the suspension's dynamics (bounded here
//! at 0.5–2.5× that).

mod common;

use tankdyn_core::MemoryRecorder;
use tankdyn_mbd::SeriesExt;
use tankdyn_terrain::{CourseSpec, FeatureKind, FeatureSpec};
use tankdyn_tracked::run::RunOptions;
use tankdyn_tracked::*;

#[test]
fn platform_pitch_history_climbs_levels_and_descends() {
    let v = common::t72();
    let half_base = v
        .suspension
        .stations
        .iter()
        .map(|s| s.x.abs())
        .fold(0.0, f64::max);
    let (height, ramp_up, top, ramp_down) = (0.3, 2.7, 8.3, 1.7);
    let start_x = 10.0;
    let ramp_at = start_x + half_base + 5.0; // front wheel 5 m before the ramp
    let spec = CourseSpec {
        length: 80.0,
        resolution: 0.02,
        lead_in: 5.0,
        features: vec![FeatureSpec {
            kind: FeatureKind::Platform,
            at: Some(ramp_at),
            track: Default::default(),
            height: Some(height),
            radius: None,
            length: None,
            ramp_up: Some(ramp_up),
            top: Some(top),
            ramp_down: Some(ramp_down),
            blend: Some(0.2),
            transition: None,
        }],
        ..Default::default()
    };
    let course = spec
        .build(&std::collections::HashMap::<String, String>::new())
        .unwrap();
    let params = TrackedParams::default();
    let r_p = params.pitch_radius(v.track.pitch);
    let mut tm = build(
        &v,
        &course,
        BuildOptions {
            params,
            start_x,
            settle_time: 1.0,
            drive: Drive::SprocketSpeed(TimeTable::smooth_ramp(1.0 / r_p, 1.0)),
            ..Default::default()
        },
    )
    .unwrap();
    tm.settle(false).unwrap();
    let mut rec = MemoryRecorder::default();
    tm.run(
        24.0,
        &mut rec,
        RunOptions {
            output_interval: 0.01,
            ..Default::default()
        },
    )
    .unwrap();
    let t = &rec.time;
    let pitch = rec.series("hull.pitch");
    let x = rec.series("hull.x");
    let z = rec.series("hull.z");
    let (p0, z0) = (pitch[0], z[0]);
    let deg = |i: usize| (pitch[i] - p0).to_degrees();
    // the vehicle drives over the whole platform
    let x_end = *x.last().unwrap();
    let top_end = ramp_at + ramp_up + top;
    let down_end = top_end + ramp_down;
    assert!(
        x_end - half_base > down_end + 0.5,
        "rear wheel must be past the platform: hull x {x_end:.2} m"
    );
    // extremes and where they happen
    let (i_up, i_down) = (0..t.len()).fold((0, 0), |(a, b), i| {
        (
            if deg(i) < deg(a) { i } else { a },
            if deg(i) > deg(b) { i } else { b },
        )
    });
    let geometric = (height / (2.0 * half_base)).atan().to_degrees();
    let (up, down) = (-deg(i_up), deg(i_down));
    println!(
        "nose up {up:.2}° at t = {:.2} s (hull x {:.2} m), nose down {down:.2}° at t = {:.2} s (x {:.2} m); atan(h/wheelbase) = {geometric:.2}°",
        t[i_up], x[i_up], t[i_down], x[i_down]
    );
    assert!(
        (0.5 * geometric..2.5 * geometric).contains(&up),
        "nose-up extreme {up:.2}° vs atan(h/wheelbase) = {geometric:.2}°"
    );
    assert!(
        (0.5 * geometric..2.5 * geometric).contains(&down),
        "nose-down extreme {down:.2}° vs {geometric:.2}°"
    );
    assert!(
        x[i_up] > ramp_at - half_base && x[i_up] < ramp_at + ramp_up + half_base,
        "nose-up extreme at hull x {:.2} m: no wheel on the up-ramp [{:.2}, {:.2}]",
        x[i_up],
        ramp_at - half_base,
        ramp_at + ramp_up + half_base
    );
    assert!(
        x[i_down] > top_end - half_base && x[i_down] < down_end + half_base,
        "nose-down extreme at hull x {:.2} m: no wheel on the down-ramp",
        x[i_down]
    );
    // on top: all wheels on the platform for a while → level and 0.3 m higher
    let on_top: Vec<usize> = (0..t.len())
        .filter(|&i| {
            x[i] - half_base > ramp_at + ramp_up + 1.0 && x[i] + half_base < top_end - 0.5
        })
        .collect();
    assert!(on_top.len() > 100, "the vehicle must spend > 1 s fully on top");
    for &i in &on_top {
        assert!(deg(i).abs() < 0.5, "on top at t = {:.2} s: pitch {:.2}°", t[i], deg(i));
    }
    let lift = on_top.iter().map(|&i| z[i] - z0).sum::<f64>() / on_top.len() as f64;
    println!("on top: {} samples, hull {lift:.3} m higher", on_top.len());
    assert!(
        (lift - height).abs() < 0.03,
        "on top the hull is {lift:.3} m higher, platform {height} m"
    );
    // after: level and back at the start height
    let after: Vec<usize> = (0..t.len()).filter(|&i| x[i] - half_base > down_end + 0.5).collect();
    for &i in &after {
        assert!(deg(i).abs() < 0.5, "after the platform at t = {:.2} s: pitch {:.2}°", t[i], deg(i));
        assert!((z[i] - z0).abs() < 0.03, "after the platform: hull z {:.3} m", z[i] - z0);
    }
    // order of the phases (Fig. 5): nose up first, then nose down
    assert!(t[i_up] < t[i_down]);
}
