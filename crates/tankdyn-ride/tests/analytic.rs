//! The ride model against analytic answers.

use std::f64::consts::PI;

use nalgebra::Complex;
use tankdyn_core::{MemoryRecorder, STANDARD_GRAVITY};
use tankdyn_ride::*;

mod common;
use common::lopsided;

/// Four identical stations at (±a, ±b): bounce, pitch and roll decouple.
fn symmetric(m: f64, k: f64, c: f64) -> RideParams {
    let (a, b) = (1.5, 1.2);
    RideParams {
        mass: m,
        inertia: RideInertia {
            roll: 8000.0,
            pitch: 20000.0,
            product: 0.0,
        },
        wheels: [(a, b), (a, -b), (-a, b), (-a, -b)]
            .iter()
            .map(|&(x, y)| RideWheel { x, y, k, c })
            .collect(),
    }
}

struct NoInput;
impl WheelInput for NoInput {
    fn eval(&mut self, _t: f64, z: &mut [f64], zd: &mut [f64]) {
        z.fill(0.0);
        zd.fill(0.0);
    }
}

/// All wheels follow the same function of time.
struct Common<F: FnMut(f64) -> (f64, f64)>(F);
impl<F: FnMut(f64) -> (f64, f64)> WheelInput for Common<F> {
    fn eval(&mut self, t: f64, z: &mut [f64], zd: &mut [f64]) {
        let (a, b) = (self.0)(t);
        z.fill(a);
        zd.fill(b);
    }
}

fn run(model: &RideModel, input: &mut dyn WheelInput, opts: &SimOptions) -> MemoryRecorder {
    let mut rec = MemoryRecorder::default();
    simulate(model, input, opts, &mut rec).unwrap();
    rec
}

#[test]
fn matrices_are_symmetric_and_positive_definite() {
    let m = RideModel::new(lopsided()).unwrap();
    for mat in [m.mass_matrix, m.damping_matrix, m.stiffness_matrix] {
        assert!((mat - mat.transpose()).norm() <= 1e-12 * mat.norm());
    }
    assert!(m.mass_matrix.cholesky().is_some());
    assert!(m.stiffness_matrix.cholesky().is_some());
    let ev = m.damping_matrix.symmetric_eigenvalues();
    assert!(ev.iter().all(|&e| e >= -1e-9 * m.damping_matrix.norm()));
    // Off-diagonal terms exist when the layout is unsymmetric (coupling), and the mass matrix
    // carries the product of inertia.
    assert!(m.stiffness_matrix[(0, 1)].abs() > 0.0);
    assert_eq!(m.mass_matrix[(1, 2)], 4_000.0);
}

#[test]
fn matrices_match_the_energies() {
    // ½ q̇ᵀMq̇ must equal seed 000's (7), ½ qᵀKq its (8) with z_i = 0, at random states.
    let p = lopsided();
    let m = RideModel::new(p.clone()).unwrap();
    let q = nalgebra::Vector3::new(0.013, -0.021, 0.017);
    let qd = nalgebra::Vector3::new(-0.2, 0.11, 0.3);
    let ek = 0.5
        * (p.mass * qd[0] * qd[0]
            + p.inertia.pitch * qd[1] * qd[1]
            + p.inertia.roll * qd[2] * qd[2]
            + 2.0 * p.inertia.product * qd[1] * qd[2]);
    let ep: f64 = p
        .wheels
        .iter()
        .map(|w| 0.5 * w.k * (q[0] - w.x * q[1] + w.y * q[2]).powi(2))
        .sum();
    let er: f64 = p
        .wheels
        .iter()
        .map(|w| 0.5 * w.c * (qd[0] - w.x * qd[1] + w.y * qd[2]).powi(2))
        .sum();
    assert!((0.5 * qd.dot(&(m.mass_matrix * qd)) - ek).abs() < 1e-9 * ek);
    assert!((0.5 * q.dot(&(m.stiffness_matrix * q)) - ep).abs() < 1e-9 * ep);
    assert!((0.5 * qd.dot(&(m.damping_matrix * qd)) - er).abs() < 1e-9 * er);
}

#[test]
fn static_sag_and_loads() {
    let (m, k) = (20_000.0, 2.0e5);
    let model = RideModel::new(symmetric(m, k, 1e4)).unwrap();
    let q = model.static_sag(STANDARD_GRAVITY);
    let expected = -m * STANDARD_GRAVITY / (4.0 * k);
    assert!((q[0] - expected).abs() < 1e-12 * expected.abs());
    assert!(q[1].abs() < 1e-15 && q[2].abs() < 1e-15);
    // Unsymmetric: loads sum to the weight and balance the moments about the CG.
    let p = lopsided();
    let model = RideModel::new(p.clone()).unwrap();
    let loads = model.static_wheel_loads(STANDARD_GRAVITY);
    let w = p.mass * STANDARD_GRAVITY;
    let sum: f64 = loads.iter().sum();
    let mx: f64 = loads.iter().zip(&p.wheels).map(|(f, wh)| f * wh.x).sum();
    let my: f64 = loads.iter().zip(&p.wheels).map(|(f, wh)| f * wh.y).sum();
    assert!((sum - w).abs() < 1e-9 * w);
    assert!(mx.abs() < 1e-9 * w && my.abs() < 1e-9 * w);
}

#[test]
fn free_vibration_matches_the_damped_oscillator() {
    let (m, k, c) = (20_000.0, 2.0e5, 1.2e4);
    let model = RideModel::new(symmetric(m, k, c)).unwrap();
    let (kt, ct) = (4.0 * k, 4.0 * c);
    let wn = (kt / m).sqrt();
    let zeta = ct / (2.0 * (kt * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let (z0, v0) = (0.05, -0.3);
    let opts = SimOptions {
        duration: 5.0,
        output_dt: 2e-3,
        initial_state: Some([z0, 0.0, 0.0, v0, 0.0, 0.0]),
        ..SimOptions::default()
    };
    let rec = run(&model, &mut NoInput, &opts);
    let z = rec.column("hull.z").unwrap();
    let zdd = rec.column("hull.z_acc").unwrap();
    let mut max_err: f64 = 0.0;
    for (i, &t) in rec.time.iter().enumerate() {
        let e = (-zeta * wn * t).exp();
        let exact = e * (z0 * (wd * t).cos() + (v0 + zeta * wn * z0) / wd * (wd * t).sin());
        max_err = max_err.max((z[i] - exact).abs());
        // The recorded acceleration satisfies the equation of motion.
        let zd = rec.column("hull.z_rate").unwrap()[i];
        assert!((m * zdd[i] + ct * zd + kt * z[i]).abs() < 1e-8 * kt * z0);
    }
    assert!(max_err < 1e-12, "max error {max_err}");
}

#[test]
fn exact_for_cubic_input() {
    // m z̈ + c ż + k z = k t³ + 3c t² has the particular solution z = t³ − 6mt/k + 6cm/k².
    let (m, k, c) = (20_000.0, 2.0e5, 1.2e4);
    let model = RideModel::new(symmetric(m, k, c)).unwrap();
    let (kt, ct) = (4.0 * k, 4.0 * c);
    let zp = |t: f64| t.powi(3) - 6.0 * m * t / kt + 6.0 * ct * m / (kt * kt);
    let opts = SimOptions {
        duration: 2.0,
        output_dt: 0.05,
        initial_state: Some([zp(0.0), 0.0, 0.0, -6.0 * m / kt, 0.0, 0.0]),
        ..SimOptions::default()
    };
    let rec = run(
        &model,
        &mut Common(|t: f64| (t.powi(3), 3.0 * t * t)),
        &opts,
    );
    let z = rec.column("hull.z").unwrap();
    for (i, &t) in rec.time.iter().enumerate() {
        assert!(
            (z[i] - zp(t)).abs() < 1e-11 * (1.0 + zp(t).abs()),
            "t {t}: {} vs {}",
            z[i],
            zp(t)
        );
    }
}

/// A sine road travelled at constant speed, each wheel with its wheelbase delay.
struct SineRoad {
    xs: Vec<(f64, f64)>,
    amp: f64,
    wavelength: f64,
    speed: f64,
    right_sign: f64,
}
impl WheelInput for SineRoad {
    fn eval(&mut self, t: f64, z: &mut [f64], zd: &mut [f64]) {
        let kx = 2.0 * PI / self.wavelength;
        for (i, &(x, y)) in self.xs.iter().enumerate() {
            let side = if y >= 0.0 { 1.0 } else { self.right_sign };
            let s = self.speed * t + x;
            z[i] = side * self.amp * (kx * s).sin();
            zd[i] = side * self.amp * kx * self.speed * (kx * s).cos();
        }
    }
}

#[test]
fn sine_road_steady_state_matches_frequency_response() {
    let p = lopsided();
    let model = RideModel::new(p.clone()).unwrap();
    let x_front = p.wheels.iter().map(|w| w.x).fold(f64::MIN, f64::max);
    for &(speed, wavelength, right_sign) in &[(5.0, 4.0, 1.0), (8.0, 6.5, -1.0), (3.0, 2.2, 0.0)] {
        let f = speed / wavelength;
        let amp = 0.02;
        let mut road = SineRoad {
            xs: p.wheels.iter().map(|w| (w.x, w.y)).collect(),
            amp,
            wavelength,
            speed,
            right_sign,
        };
        let opts = SimOptions {
            duration: 40.0,
            output_dt: 1e-3,
            ..SimOptions::default()
        };
        let rec = run(&model, &mut road, &opts);
        let h = model.frequency_response(f, RoadInput::Travelling { speed, right_sign });
        // The front wheel's input is amp·sin(ω t + k x_front): reference phase.
        let ph0 = 2.0 * PI * x_front / wavelength;
        for (j, name) in ["hull.z", "hull.pitch", "hull.roll"].iter().enumerate() {
            let y = rec.column(name).unwrap();
            let mut max_err: f64 = 0.0;
            let mut scale: f64 = 0.0;
            for (i, &t) in rec.time.iter().enumerate() {
                if t < 25.0 {
                    continue; // transient decays with ζ ≥ 0.1 well within 25 s
                }
                let w = 2.0 * PI * f;
                let exact = amp * (h[j] * Complex::from_polar(1.0, w * t + ph0 - PI / 2.0)).re;
                max_err = max_err.max((y[i] - exact).abs());
                scale = scale.max(exact.abs());
            }
            assert!(
                max_err < 1e-6 * scale.max(1e-12),
                "{name} at {speed} m/s, λ {wavelength}: error {max_err} vs amplitude {scale}"
            );
        }
    }
}

#[test]
fn energy_never_grows_with_dampers() {
    let model = RideModel::new(lopsided()).unwrap();
    let opts = SimOptions {
        duration: 8.0,
        output_dt: 1e-3,
        initial_state: Some([0.04, 0.01, -0.02, 0.1, -0.05, 0.2]),
        ..SimOptions::default()
    };
    let rec = run(&model, &mut NoInput, &opts);
    let cols: Vec<Vec<f64>> = [
        "hull.z",
        "hull.pitch",
        "hull.roll",
        "hull.z_rate",
        "hull.pitch_rate",
        "hull.roll_rate",
    ]
    .iter()
    .map(|n| rec.column(n).unwrap())
    .collect();
    let mut prev = f64::INFINITY;
    for i in 0..rec.time.len() {
        let q = nalgebra::Vector3::new(cols[0][i], cols[1][i], cols[2][i]);
        let qd = nalgebra::Vector3::new(cols[3][i], cols[4][i], cols[5][i]);
        let e =
            0.5 * qd.dot(&(model.mass_matrix * qd)) + 0.5 * q.dot(&(model.stiffness_matrix * q));
        assert!(
            e <= prev * (1.0 + 1e-12),
            "energy grew at sample {i}: {e} > {prev}"
        );
        prev = e;
    }
    assert!(prev < 1e-3 * 0.5 * 0.04f64.powi(2) * model.stiffness_matrix[(0, 0)]);
}

#[test]
fn converges_with_order_four_for_smooth_input() {
    let p = lopsided();
    let model = RideModel::new(p.clone()).unwrap();
    let make = || SineRoad {
        xs: p.wheels.iter().map(|w| (w.x, w.y)).collect(),
        amp: 0.02,
        wavelength: 0.5,
        speed: 10.0,
        right_sign: -0.5,
    };
    let final_z = |sub: usize| {
        let opts = SimOptions {
            duration: 2.0,
            output_dt: 0.02,
            substeps: sub,
            ..SimOptions::default()
        };
        let rec = run(&model, &mut make(), &opts);
        rec.column("hull.pitch").unwrap()
    };
    let reference = final_z(64);
    let e1: f64 = final_z(2)
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let e2: f64 = final_z(4)
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let order = (e1 / e2).log2();
    assert!(
        order > 3.7 && order < 4.5,
        "observed order {order} ({e1} → {e2})"
    );
}

#[test]
fn modes_decouple_for_symmetric_vehicle() {
    let (m, k, c) = (20_000.0, 2.0e5, 1.2e4);
    let p = symmetric(m, k, c);
    let model = RideModel::new(p.clone()).unwrap();
    let modes = model.modes();
    let f = |w2: f64| w2.sqrt() / (2.0 * PI);
    let expect = [
        (
            Motion::Bounce,
            f(4.0 * k / m),
            4.0 * c / (2.0 * (4.0 * k * m).sqrt()),
        ),
        (
            Motion::Pitch,
            f(4.0 * k * 1.5 * 1.5 / p.inertia.pitch),
            4.0 * c * 2.25 / (2.0 * (4.0 * k * 2.25 * p.inertia.pitch).sqrt()),
        ),
        (
            Motion::Roll,
            f(4.0 * k * 1.44 / p.inertia.roll),
            4.0 * c * 1.44 / (2.0 * (4.0 * k * 1.44 * p.inertia.roll).sqrt()),
        ),
    ];
    for (dom, fn_, zeta) in expect {
        let mode = modes.iter().find(|x| x.dominant == dom).unwrap();
        assert!((mode.undamped_hz - fn_).abs() < 1e-9 * fn_);
        assert!((mode.damping_ratio - zeta).abs() < 1e-9, "{dom:?}");
        let fd = fn_ * (1.0 - zeta * zeta).sqrt();
        assert!((mode.damped_hz - fd).abs() < 1e-9 * fn_);
        assert!(mode.energy_share[Motion::ALL.iter().position(|&x| x == dom).unwrap()] > 0.999);
    }
    assert!(
        modes
            .windows(2)
            .all(|w| w[0].undamped_hz <= w[1].undamped_hz)
    );
}

#[test]
fn invalid_parameters_are_reported_all_at_once() {
    let mut p = lopsided();
    p.mass = -1.0;
    p.inertia.product = 1e6;
    p.wheels[3].k = 0.0;
    p.wheels[4].c = -5.0;
    let v = p.validate();
    let paths: Vec<&str> = v.iter().map(|x| x.path.as_str()).collect();
    assert!(paths.contains(&"mass"));
    assert!(paths.contains(&"inertia"));
    assert!(paths.contains(&"wheels[3].k"));
    assert!(paths.contains(&"wheels[4].c"));
    assert!(RideModel::new(p).is_err());
    // Wheels on one line cannot hold roll.
    let mut p = lopsided();
    for w in &mut p.wheels {
        w.y = 0.0;
    }
    assert!(p.validate().iter().any(|v| v.path == "wheels"));
}

/// A road that turns into NaN at 0.5 s: the run stops with the time and channel, and the
/// samples before it reached the recorder.
struct BrokenRoad;
impl WheelInput for BrokenRoad {
    fn eval(&mut self, t: f64, z: &mut [f64], zd: &mut [f64]) {
        let v = if t > 0.5 { f64::NAN } else { 0.01 * t };
        z.fill(v);
        zd.fill(0.01);
    }
}

#[test]
fn divergence_is_diagnosed_and_results_kept() {
    let model = RideModel::new(lopsided()).unwrap();
    let opts = SimOptions {
        duration: 2.0,
        output_dt: 1e-3,
        ..SimOptions::default()
    };
    let mut rec = MemoryRecorder::default();
    let err = simulate(&model, &mut BrokenRoad, &opts, &mut rec).unwrap_err();
    match err {
        RideError::NonFinite { time, quantity } => {
            assert!((time - 0.501).abs() < 1e-9, "time {time}");
            assert_eq!(quantity, "hull.z");
        }
        e => panic!("unexpected error {e}"),
    }
    assert_eq!(rec.time.len(), 501);
    assert!(rec.data.iter().all(|v| v.is_finite()));
}

/// Issue 11: `tankdyn modes --set 'suspension.station[0].x=1e154'` panicked at an `expect`
/// (k·x² overflowed to inf and K lost its Cholesky factor). A wheel beyond the position bound
/// is now refused with the rule; at the bounds themselves everything stays finite.
#[test]
fn wheel_at_1e154_is_an_error_not_a_panic() {
    let mut p = lopsided();
    p.wheels[0].x = 1e154;
    let e = RideModel::new(p).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("wheels[0].x") && e.contains("±50 m"), "{e}");
    let mut p = lopsided();
    p.wheels[0].k = 1e300;
    let e = RideModel::new(p).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("wheels[0].k") && e.contains("at most 1e10"),
        "{e}"
    );
    // The extreme corner of the bounds: 50 m lever, 1e10 N/m, 1e6 kg.
    let mut p = lopsided();
    p.mass = 1e6;
    p.wheels[0].x = 50.0;
    p.wheels[0].k = 1e10;
    let m = RideModel::new(p).unwrap();
    assert!(m.static_sag(STANDARD_GRAVITY).iter().all(|x| x.is_finite()));
    assert!(m.modes().iter().all(|x| x.undamped_hz.is_finite()));
}
