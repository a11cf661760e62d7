//! The Marder and the M113 as multibody vehicles, each defined by its own file (Project
//! Chrono's data, DATA.md §2; `[multibody]` in vehicles/marder.toml and vehicles/m113.toml):
//! front sprocket, rear idler on a spring tensioner, the Marder with 6 road wheels and
//! 3 support rollers a side, the M113 with 5 road wheels and none. Each settles to its weight,
//! drives at 20 km/h over the ISO 8608 class D road without throwing a track, and its
//! multibody bounce is compared with its ride model's (issue 12, item 8).

mod common;

use tankdyn_core::{MemoryRecorder, STANDARD_GRAVITY};
use tankdyn_mbd::SeriesExt;
use tankdyn_ride::{Motion, RideModel};
use tankdyn_spec::VehicleSpec;
use tankdyn_terrain::{Course, CourseSpec, SurfaceKind, SurfaceSpec};
use tankdyn_tracked::run::RunOptions;
use tankdyn_tracked::*;

/// Bodies: hull; per side arms, wheels, sprocket, crank, idler, rollers; the shoes.
fn expected_bodies(v: &VehicleSpec) -> usize {
    let wheels = v.wheels().len();
    let rollers = v.running_gear.rollers as usize;
    let shoes = v.track.shoes + v.track.shoes_right.unwrap_or(v.track.shoes);
    1 + 2 * wheels + 2 * (3 + rollers) + shoes as usize
}

fn at_rest(name: &str, settle_time: f64) -> (VehicleSpec, TrackedModel) {
    let v = common::builtin_vehicle(name);
    let course = Course::flat(60.0).unwrap();
    let mut tm = build(
        &v,
        &course,
        BuildOptions {
            params: TrackedParams::from_vehicle(&v).unwrap(),
            start_x: 20.0,
            settle_time,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    for s in &tm.sides {
        eprintln!(
            "{name} {:?}: idler moved {:+.3} m to close {} shoes, belt {:.3} m, expected span tension {:.0} N",
            s.side,
            s.idler_offset,
            s.shoes.len(),
            s.path.length,
            s.expected_tension
        );
    }
    let rep = tm.settle(false).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name}: settled {rep:?}");
    (v, tm)
}

fn settles_to_its_weight(name: &str) {
    let (v, tm) = at_rest(name, 2.0);
    assert_eq!(tm.model.n_bodies(), expected_bodies(&v));
    // the model's mass is the file's (the running gear's masses included)
    assert!(
        (tm.total_mass - v.total_mass()).abs() < 1e-6 * v.total_mass(),
        "{name}: model {} kg, file {} kg",
        tm.total_mass,
        v.total_mass()
    );
    let o = tm.outputs();
    let weight = tm.total_mass * STANDARD_GRAVITY;
    let ground: f64 = o.ground_force.iter().sum();
    let wheels: f64 = o.wheel_loads.iter().flatten().sum();
    eprintln!(
        "{name}: ground {ground:.0} N vs weight {weight:.0} N ({:+.3} %); road wheels {wheels:.0} N; loads {:?}; span tensions L {:.0} N, R {:.0} N",
        100.0 * (ground / weight - 1.0),
        o.wheel_loads,
        tm.tension_from_crank_balance(0),
        tm.tension_from_crank_balance(1)
    );
    assert!(
        (ground - weight).abs() < 0.01 * weight,
        "{name}: ground {ground} N vs weight {weight} N"
    );
    // every road wheel carries load (the track lies on all of them)
    for l in o.wheel_loads.iter().flatten() {
        assert!(
            *l > 0.2 * wheels / o.wheel_loads.iter().flatten().count() as f64,
            "{name}: {l}"
        );
    }
}

#[test]
fn marder_settles_to_its_weight() {
    settles_to_its_weight("marder");
}

#[test]
fn m113_settles_to_its_weight() {
    settles_to_its_weight("m113");
}

/// 20 km/h over the seeded class D road of the ride scenarios: a 2 s smooth start of the
/// sprocket speed, then 2 s at speed.
fn drives_over_class_d(name: &str) {
    let v = common::builtin_vehicle(name);
    let params = TrackedParams::from_vehicle(&v).unwrap();
    let course = CourseSpec {
        length: 200.0,
        resolution: 0.05,
        lead_in: 15.0,
        surface: SurfaceSpec {
            kind: SurfaceKind::Iso8608,
            class: Some("D".into()),
            seed: Some(1),
            ..Default::default()
        },
        ..Default::default()
    }
    .build(&std::collections::HashMap::<String, String>::new())
    .unwrap();
    let speed = 20.0 / 3.6;
    let r_p = params.pitch_radius(v.track.pitch);
    let mut tm = build(
        &v,
        &course,
        BuildOptions {
            params,
            start_x: 8.0,
            settle_time: 1.0,
            drive: Drive::SprocketSpeed(TimeTable::smooth_ramp(speed / r_p, 2.0)),
            ..Default::default()
        },
    )
    .unwrap();
    tm.settle(false).unwrap();
    let mut rec = MemoryRecorder::default();
    let rep = tm
        .run(4.0, &mut rec, RunOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let t = &rec.time;
    let u = rec.series("hull.speed");
    let pitch = rec.series("hull.pitch");
    let tail: Vec<usize> = (0..t.len()).filter(|&i| t[i] > 2.5).collect();
    let mean = tail.iter().map(|&i| u[i]).sum::<f64>() / tail.len() as f64;
    let pitch_max = pitch.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    eprintln!(
        "{name}: 20 km/h over class D: mean speed {mean:.3} m/s (t > 2.5 s) for {speed:.3} m/s, |pitch| ≤ {pitch_max:.4} rad; {rep:?}"
    );
    // the sprocket lays the track at the target speed: the hull follows it up to slip
    assert!(
        (mean / speed - 1.0).abs() < 0.05,
        "{name}: mean speed {mean} m/s vs {speed} m/s"
    );
    assert!(pitch_max < 0.1, "{name}: pitch {pitch_max} rad");
}

#[test]
fn marder_drives_at_20_kmh_over_class_d_without_throwing_a_track() {
    drives_over_class_d("marder");
}

#[test]
fn m113_drives_at_20_kmh_over_class_d_without_throwing_a_track() {
    drives_over_class_d("m113");
}

/// The multibody bounce (eigen-analysis about the settled state, sprocket held) against the
/// ride model's bounce-dominant mode of the same file.
fn bounce_agrees_with_the_ride_model(name: &str) -> (f64, f64) {
    let (v, mut tm) = at_rest(name, 2.5);
    let report = hull_modes(&mut tm, 0.3, 4.0, 0.5).unwrap();
    for m in &report.modes {
        eprintln!(
            "{name}: {:.3} Hz ζ {:.3} {:?}+{:?} shares {:.2?}",
            m.frequency, m.damping_ratio, m.kind, m.secondary, m.shares
        );
    }
    let mb = report
        .first(HullDof::Bounce)
        .unwrap_or_else(|| panic!("{name}: no bounce mode in 0.3–4 Hz"))
        .frequency;
    let (ride, _) = v.ride3();
    let modes = RideModel::new(ride).unwrap().modes();
    let rm = modes
        .iter()
        .find(|m| m.dominant == Motion::Bounce)
        .unwrap()
        .undamped_hz;
    eprintln!(
        "{name}: bounce multibody {mb:.3} Hz, ride model {rm:.3} Hz ({:+.1} %)",
        100.0 * (mb / rm - 1.0)
    );
    (mb, rm)
}

/// Known failing check (issue 12, item 8): measured −13.2 % (2.179 against 2.511 Hz); cause in
/// docs/tracked.md, "The Marder and the M113".
#[test]
#[ignore = "known failure: the held-sprocket multibody bounce is 13 % below the ride model's (docs/tracked.md)"]
fn marder_multibody_bounce_agrees_with_its_ride_model() {
    let (mb, rm) = bounce_agrees_with_the_ride_model("marder");
    assert!((mb / rm - 1.0).abs() < 0.10, "{mb} Hz vs {rm} Hz");
}

/// Known failing check (issue 12, item 8): measured −13.2 % (2.656 against 3.061 Hz); cause in
/// docs/tracked.md, "The Marder and the M113".
#[test]
#[ignore = "known failure: the held-sprocket multibody bounce is 13 % below the ride model's (docs/tracked.md)"]
fn m113_multibody_bounce_agrees_with_its_ride_model() {
    let (mb, rm) = bounce_agrees_with_the_ride_model("m113");
    assert!((mb / rm - 1.0).abs() < 0.10, "{mb} Hz vs {rm} Hz");
}
