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

/// The multibody bounce (eigen-analysis about the settled state, sprocket held, as `tankdyn
/// verify` does), the ride model's, and the figures that separate the two.
struct Bounce {
    /// Bounce-dominant mode of the eigen-analysis [Hz] and its sprung share of the mode's
    /// kinetic energy [-].
    multibody: f64,
    sprung_share: f64,
    /// Ride model (`tankdyn-ride`, the same file): bounce-dominant mode [Hz] and Σk [N/m].
    ride: f64,
    ride_k: f64,
    /// Sprung mass (hull, turret, gun) [kg], the ride model's body mass (with the running
    /// gear's and track's equivalents, `VehicleSpec::ride_body`) [kg] and the multibody hull's
    /// condensed vertical stiffness k_zz [N/m].
    mass: f64,
    ride_mass: f64,
    k_zz: f64,
    /// The planar (surge, bounce, pitch) 3-DOF of the hull's condensed stiffness with the
    /// sprung mass and pitch inertia: its bounce-dominant frequency [Hz], and the same with
    /// mass and inertia divided by the sprung share (the running gear and track that move
    /// with the hull in the mode) [Hz].
    planar: f64,
    planar_shared: f64,
}

/// Bounce-dominant natural frequency [Hz] of K·φ = ω²·diag(m, m, J)·φ for the planar
/// coordinates (surge x, bounce z, pitch θ); K is symmetrised (the condensed stiffness
/// carries a small non-symmetric geometric part from the preloads).
fn planar_bounce(k: &[[f64; 6]; 6], m: f64, j: f64) -> f64 {
    let idx = [0, 2, 4];
    let w = [m, m, j];
    // A = W^-1/2 K_s W^-1/2, symmetric
    let a = nalgebra::Matrix3::from_fn(|r, c| {
        0.5 * (k[idx[r]][idx[c]] + k[idx[c]][idx[r]]) / (w[r] * w[c]).sqrt()
    });
    let e = a.symmetric_eigen();
    // the mode whose kinetic energy is mostly bounce: the largest z-component of the
    // mass-normalised eigenvector
    let i = (0..3)
        .max_by(|&p, &q| {
            e.eigenvectors[(1, p)]
                .abs()
                .total_cmp(&e.eigenvectors[(1, q)].abs())
        })
        .unwrap();
    e.eigenvalues[i].max(0.0).sqrt() / std::f64::consts::TAU
}

/// The figures of one vehicle, computed once per test process (the gap test and the agreement
/// test of a vehicle share the settling and the eigen-analysis, ~30 s of CPU each).
fn bounce_figures(name: &str) -> &'static Bounce {
    use std::sync::OnceLock;
    static MARDER: OnceLock<Bounce> = OnceLock::new();
    static M113: OnceLock<Bounce> = OnceLock::new();
    match name {
        "marder" => MARDER.get_or_init(|| compute_bounce_figures(name)),
        "m113" => M113.get_or_init(|| compute_bounce_figures(name)),
        _ => panic!("no cached figures for {name}"),
    }
}

fn compute_bounce_figures(name: &str) -> Bounce {
    let (v, mut tm) = at_rest(name, 2.5);
    let lin = tankdyn_mbd::linearize(&tm.model, &mut tm.data).unwrap();
    let modes = tankdyn_mbd::modes(&lin).unwrap();
    let hull = modes::classify_complex(&tm, &lin, &modes, 0.3, 4.0, 0.5);
    for m in &hull {
        eprintln!(
            "{name}: {:.3} Hz ζ {:.3} {:?}+{:?} shares {:.2?}, sprung share {:.3}",
            m.frequency, m.damping_ratio, m.kind, m.secondary, m.shares, m.sprung_share
        );
    }
    let bounce = hull
        .iter()
        .find(|m| m.kind == HullDof::Bounce)
        .unwrap_or_else(|| panic!("{name}: no bounce mode in 0.3–4 Hz"));
    let (ride, _) = v.ride3();
    let ride_k: f64 = ride.wheels.iter().map(|w| w.k).sum();
    let rm = RideModel::new(ride)
        .unwrap()
        .modes()
        .iter()
        .find(|m| m.dominant == Motion::Bounce)
        .unwrap()
        .undamped_hz;
    let kh = modes::hull_stiffness(&tm, &lin).expect("condensed hull stiffness");
    let (ms, js) = modes::sprung_inertia(&tm);
    let s = bounce.sprung_share;
    let b = Bounce {
        multibody: bounce.frequency,
        sprung_share: s,
        ride: rm,
        ride_k,
        mass: ms,
        ride_mass: v.ride_body().0,
        k_zz: kh[2][2],
        planar: planar_bounce(&kh, ms, js[(1, 1)]),
        planar_shared: planar_bounce(&kh, ms / s, js[(1, 1)] / s),
    };
    let pct = |a: f64, b: f64| 100.0 * (a / b - 1.0);
    let uncoupled = (b.k_zz / b.ride_mass).sqrt() / std::f64::consts::TAU;
    eprintln!(
        "{name}: ride body {:.0} kg = sprung {:.0} kg × {:.3}; the bounce mode's participating mass sprung / share = {:.0} kg (× {:.3})",
        b.ride_mass,
        b.mass,
        b.ride_mass / b.mass,
        b.mass / s,
        1.0 / s
    );
    eprintln!(
        "{name}: bounce multibody {:.3} Hz, ride model {:.3} Hz ({:+.1} %); k_zz {:.3e} N/m vs Σk {:.3e} N/m ({:+.1} %), √(k_zz/m_ride)/2π {uncoupled:.3} Hz ({:+.1} % of the ride model); planar 3-DOF of K_h {:.3} Hz ({:+.1} % of √(k_zz/m)/2π), with the mass / sprung share {:.3} {:.3} Hz ({:+.1} % of the eigen-analysis); K_h x-z {:.3e} N/m, z-θ {:.3e} N/rad, x-θ {:.3e} N/rad, x-x {:.3e} N/m",
        b.multibody,
        b.ride,
        pct(b.multibody, b.ride),
        b.k_zz,
        b.ride_k,
        pct(b.k_zz, b.ride_k),
        pct(uncoupled, b.ride),
        b.planar,
        pct(b.planar, (b.k_zz / b.mass).sqrt() / std::f64::consts::TAU),
        b.sprung_share,
        b.planar_shared,
        pct(b.planar_shared, b.multibody),
        kh[0][2],
        kh[2][4],
        kh[0][4],
        kh[0][0],
    );
    b
}

/// What separates the held-sprocket multibody bounce from the ride model's, from the
/// multibody model's own linearisation, each step a figure that could come out otherwise:
/// 1. the suspension is the ride model's: the hull's condensed vertical stiffness k_zz with
///    the ride model's body mass gives √(k_zz/m_ride)/2π within 10 % of the ride model's
///    bounce (Marder +1.6 %, M113 +9.5 %: the held track adds vertical stiffness, k_zz/Σk =
///    1.03 and 1.20);
/// 2. the held sprocket ties the hull to the ground through the track: surge, bounce and pitch
///    couple (k_xz, k_zθ, k_xθ of the condensed stiffness, which the ride model, without surge
///    and without track forces, does not have), and the planar 3-DOF of the condensed
///    stiffness with the sprung mass puts the bounce more than 5 % below √(k_zz/m)/2π
///    (Marder −9.7 %, M113 −12.5 %);
/// 3. the track's top run, the arms and the idlers move with the hull (sprung share of the
///    mode 0.88 and 0.80): the planar 3-DOF with mass and inertia divided by that share is the
///    eigen-analysis's bounce within 5 % (Marder −2.0 %, M113 −2.9 %; the division is uniform,
///    the track's share is not).
///
/// (Before the ride body carried the running gear and track, step 1 compared with the sprung
/// mass alone: +2.1 % and +7.7 %; step 2 was −11.4 % and −12.0 %, step 3 −2.3 % and −3.0 %.)
fn bounce_gap_is_the_held_track_and_its_top_run(name: &str) {
    let b = bounce_figures(name);
    let uncoupled = (b.k_zz / b.ride_mass).sqrt() / std::f64::consts::TAU;
    assert!(
        (uncoupled / b.ride - 1.0).abs() < 0.10,
        "{name}: √(k_zz/m_ride)/2π {uncoupled} Hz vs the ride model's {} Hz",
        b.ride
    );
    // with the same (sprung) mass as the planar 3-DOF
    let uncoupled_sprung = (b.k_zz / b.mass).sqrt() / std::f64::consts::TAU;
    assert!(
        b.planar < 0.95 * uncoupled_sprung,
        "{name}: the coupled planar bounce {} Hz is not below √(k_zz/m)/2π {uncoupled_sprung} Hz",
        b.planar
    );
    assert!(
        (b.planar_shared / b.multibody - 1.0).abs() < 0.05,
        "{name}: planar 3-DOF with the participating mass {} Hz vs the eigen-analysis {} Hz",
        b.planar_shared,
        b.multibody
    );
}

#[test]
fn marder_bounce_gap_is_the_held_track_and_its_top_run() {
    bounce_gap_is_the_held_track_and_its_top_run("marder");
}

#[test]
fn m113_bounce_gap_is_the_held_track_and_its_top_run() {
    bounce_gap_is_the_held_track_and_its_top_run("m113");
}

fn bounce_agrees_with_the_ride_model(name: &str) {
    let b = bounce_figures(name);
    assert!(
        (b.multibody / b.ride - 1.0).abs() < 0.10,
        "{name}: {} Hz vs {} Hz",
        b.multibody,
        b.ride
    );
}

/// Issue 12, item 8: the held-sprocket multibody bounce within 10 % of the ride model's.
/// Measured −8.4 % (2.204 against 2.406 Hz); −13.2 % (2.179 against 2.511 Hz) while the ride
/// model's body was the hull alone, before it carried the running gear and track that move
/// with the hull (`VehicleSpec::ride_body`; docs/tracked.md, "The Marder and the M113").
#[test]
fn marder_multibody_bounce_agrees_with_its_ride_model() {
    bounce_agrees_with_the_ride_model("marder");
}

/// As for the Marder: measured −1.2 % (2.676 against 2.707 Hz); −13.2 % (2.656 against
/// 3.061 Hz) with the hull alone as the ride body.
#[test]
fn m113_multibody_bounce_agrees_with_its_ride_model() {
    bounce_agrees_with_the_ride_model("m113");
}
