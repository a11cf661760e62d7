//! Benchmark: the full T-72 (2 × 98 shoes) on an ISO 8608 class D road, driven by a
//! prescribed sprocket speed (ramp, then constant). Prints ms per step, the real-time factor
//! on one core, contacts and solver statistics, and asserts that the physics is sane: the
//! vehicle settles, stays on the ground, and moves as driven.
//!
//! cargo run --release -p tankdyn-tracked --example bench_road -- [--speed 20] [--duration 4]
//!     [--ramp 2] [--class D] [--step 1e-3] [--tol 1e-7] [--vs 0.01] [--flat] [--coupled] [--refactor 0.5]
//!     [--no-broad-phase] [--increment] [--lu block|supernodal|simplicial]

use std::time::Instant;
use tankdyn_core::{MemoryRecorder, STANDARD_GRAVITY};
use tankdyn_mbd::SeriesExt;
use tankdyn_spec::builtin::{self, BuiltinResolver};
use tankdyn_spec::load_vehicle;
use tankdyn_terrain::{CourseSpec, SurfaceKind, SurfaceSpec};
use tankdyn_tracked::run::RunOptions;
use tankdyn_tracked::*;

fn arg<T: std::str::FromStr>(name: &str, default: T) -> T {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let speed_kmh: f64 = arg("--speed", 20.0);
    let duration: f64 = arg("--duration", 4.0);
    let ramp: f64 = arg("--ramp", 2.0);
    let class: String = arg("--class", "D".to_string());
    let flat = std::env::args().any(|a| a == "--flat");
    let v = load_vehicle(
        "builtin:t72.toml",
        builtin::text("t72").unwrap(),
        &BuiltinResolver,
        &[],
    )
    .unwrap()
    .spec;
    let mut params = TrackedParams::default();
    params.step = arg("--step", params.step);
    params.tolerance = arg("--tol", params.tolerance);
    params.slip_velocity = arg("--vs", params.slip_velocity);
    params.refactor_ratio = arg("--refactor", params.refactor_ratio);
    params.broad_phase = !std::env::args().any(|a| a == "--no-broad-phase");
    match arg("--lu", String::new()).as_str() {
        "block" => params.linear_solver = tankdyn_mbd::LinearSolver::Block,
        "supernodal" => params.linear_solver = tankdyn_mbd::LinearSolver::Supernodal,
        "simplicial" => params.linear_solver = tankdyn_mbd::LinearSolver::Simplicial,
        _ => {}
    }
    if std::env::args().any(|a| a == "--increment") {
        params.convergence = tankdyn_mbd::Convergence::Increment;
    }
    if std::env::args().any(|a| a == "--coupled") {
        params.contact_jacobian = tankdyn_mbd::ContactJacobian::Coupled;
    }
    let course_spec = CourseSpec {
        length: 300.0,
        resolution: 0.05,
        lead_in: 15.0,
        surface: if flat {
            SurfaceSpec::default()
        } else {
            SurfaceSpec {
                kind: SurfaceKind::Iso8608,
                class: Some(class.clone()),
                seed: Some(1),
                ..Default::default()
            }
        },
        ..Default::default()
    };
    let course = course_spec
        .build(&std::collections::HashMap::<String, String>::new())
        .expect("course");
    let speed = speed_kmh / 3.6;
    let r_p = params.pitch_radius(v.track.pitch);
    let t_build = Instant::now();
    let mut tm = build(
        &v,
        &course,
        BuildOptions {
            params,
            start_x: 8.0,
            settle_time: 1.0,
            drive: Drive::SprocketSpeed(TimeTable::ramp(speed / r_p, ramp)),
            ..Default::default()
        },
    )
    .expect("build");
    let build_s = t_build.elapsed().as_secs_f64();
    let z_top0 = tm.outputs().hull_z;
    let settle = tm.settle(false).expect("settle");
    let mut rec = MemoryRecorder::default();
    let mut progress = |p: run::Progress| {
        eprintln!(
            "  t = {:.2}/{:.2} s, wall {:.1} s, real-time factor {:.3}",
            p.sim_time, p.duration, p.wall_seconds, p.real_time_factor
        )
    };
    let cpu0 = tankdyn_core::thread_cpu_seconds();
    let rep = tm
        .run(
            duration,
            &mut rec,
            RunOptions {
                progress: Some(&mut progress),
                progress_interval: 10.0,
                ..Default::default()
            },
        )
        .expect("run");
    let cpu = tankdyn_core::thread_cpu_seconds()
        .zip(cpu0)
        .map(|(a, b)| a - b);
    let t = &rec.time;
    let u = rec.series("hull.speed");
    let z = rec.series("hull.height");
    let gl = rec.series("L.ground_force");
    let gr = rec.series("R.ground_force");
    let acc = rec.series("above_wheel_1.az");
    let weight = tm.total_mass * STANDARD_GRAVITY;
    let tail: Vec<usize> = (0..t.len()).filter(|&i| t[i] > ramp + 0.5).collect();
    let mean =
        |x: &[f64], idx: &[usize]| idx.iter().map(|&i| x[i]).sum::<f64>() / idx.len().max(1) as f64;
    let u_mean = mean(&u, &tail);
    let rms_acc =
        (tail.iter().map(|&i| acc[i] * acc[i]).sum::<f64>() / tail.len().max(1) as f64).sqrt();
    let g_min = (0..t.len())
        .map(|i| gl[i] + gr[i])
        .fold(f64::INFINITY, f64::min);
    let g_mean = (0..t.len()).map(|i| gl[i] + gr[i]).sum::<f64>() / t.len() as f64;
    let steps = rep.steps as f64;
    println!(
        "T-72 multibody, class {} road, {speed_kmh} km/h (ramp {ramp} s), {} bodies, {} contact elements, DOF {}",
        if flat { "flat".to_string() } else { class },
        tm.model.n_bodies(),
        tm.model.contacts.len(),
        tm.model.dof()
    );
    println!(
        "build {build_s:.2} s; settle {:.2} s simulated in {:.2} s wall (sink {:.4} m, final |v| {:.1e} m/s)",
        settle.time, settle.wall_seconds, settle.sink, settle.final_speed
    );
    println!(
        "run {duration} s: {:.2} s wall → {:.2} s per simulated s (real-time factor {:.3}), {:.2} ms/step at h = {} s; Newton {:.2}/step, factorisations {:.2}/step, rejected {}; active contact forces {:.0} mean",
        rep.wall_seconds,
        rep.cost_per_second,
        1.0 / rep.cost_per_second,
        1e3 * rep.wall_seconds / steps,
        tm.params.step,
        rep.newton_iterations as f64 / steps,
        rep.factorizations as f64 / steps,
        rep.rejected_steps,
        rep.mean_active_contacts
    );
    if let Some(c) = cpu {
        println!(
            "cpu {c:.2} s → {:.2} s per simulated s (real-time factor {:.3} on one core), {:.3} ms/step",
            c / duration,
            duration / c,
            1e3 * c / steps
        );
    }
    println!(
        "speed {u_mean:.3} m/s (sprocket-implied {speed:.3}); RMS hull acc above wheel 1 {rms_acc:.3} m/s²; ground force mean {:.3}·W, min {:.3}·W; hull z {:.3}..{:.3} m (start {z_top0:.3})",
        g_mean / weight,
        g_min / weight,
        z.iter().cloned().fold(f64::INFINITY, f64::min),
        z.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    );
    // sanity
    assert!(settle.final_speed < 0.05, "did not settle");
    assert!(
        (g_mean / weight - 1.0).abs() < 0.05,
        "ground force mean {}",
        g_mean / weight
    );
    assert!(g_min > 0.3 * weight, "left the ground");
    if duration > ramp + 1.0 {
        assert!(
            (u_mean / speed - 1.0).abs() < 0.1,
            "speed {u_mean} vs {speed}"
        );
    }
    println!("sanity: settled, on the ground, moves as driven — ok");
}
