//! S1.7: the Euler angles tankdyn reports (`<body>.psi`, `.theta`, `.phi`, Z-Y-X: yaw about
//! world Z, then pitch about the new Y, then roll about the new X) against rotations built by
//! hand — elementary matrices written out here, not the library's `rot_zyx` — and against
//! free rotations whose angles are known in closed form.

use std::f64::consts::{FRAC_PI_2, PI};
use tankdyn_mbd::math::{M3, V3, euler_zyx};
use tankdyn_mbd::*;

/// Rotation by `a` about world X, Y, Z, written out.
fn rx(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Difference of two angles wrapped to (−π, π].
fn dang(a: f64, b: f64) -> f64 {
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn euler_angles_of_hand_built_rotations() {
    // Single-axis rotations give one angle each.
    for a in [-2.9, -1.0, -0.2, 0.0, 0.4, 1.3, 3.0] {
        let e = euler_zyx(&rz(a));
        assert!(dang(e[0], a).abs() < 1e-14 && e[1].abs() < 1e-14 && e[2].abs() < 1e-14);
        let e = euler_zyx(&rx(a));
        assert!(e[0].abs() < 1e-14 && e[1].abs() < 1e-14 && dang(e[2], a).abs() < 1e-14);
    }
    for a in [-1.5, -0.7, 0.0, 0.3, 1.5] {
        let e = euler_zyx(&ry(a));
        assert!(e[0].abs() < 1e-14 && (e[1] - a).abs() < 1e-12 && e[2].abs() < 1e-14);
    }
    // A grid of intrinsic Z-Y-X sequences (|θ| < π/2: away from the gimbal lock).
    let mut worst = 0.0f64;
    for &psi in &[-3.0, -1.7, -0.4, 0.0, 0.9, 2.2, 3.1] {
        for &theta in &[-1.45, -0.8, -0.1, 0.0, 0.25, 1.0, 1.45] {
            for &phi in &[-2.8, -1.2, 0.0, 0.6, 1.9, 3.05] {
                let r = rz(psi) * ry(theta) * rx(phi);
                let e = euler_zyx(&r);
                let err = dang(e[0], psi)
                    .abs()
                    .max((e[1] - theta).abs())
                    .max(dang(e[2], phi).abs());
                worst = worst.max(err);
                // the library's constructor is the same rotation
                let d = (math::rot_zyx(psi, theta, phi) - r).abs().max();
                assert!(d < 1e-15, "rot_zyx differs by {d}");
            }
        }
    }
    assert!(worst < 1e-12, "largest angle error {worst:e} rad");
    // The rotation's meaning (ISO 8855, MODEL.md §1): the body's x axis (nose) after a pitch
    // θ > 0 points down, after a yaw ψ > 0 to the left; the y axis after a roll φ > 0 up.
    // Build the frames from their axes: columns are the body axes in the world.
    let nose_down = M3::from_columns(&[
        V3::new(0.3f64.cos(), 0.0, -(0.3f64.sin())),
        V3::y(),
        V3::new(0.3f64.sin(), 0.0, 0.3f64.cos()),
    ]);
    let e = euler_zyx(&nose_down);
    assert!((e[1] - 0.3).abs() < 1e-14, "nose down 0.3 rad: {e:?}");
    let nose_left = M3::from_columns(&[
        V3::new(0.2f64.cos(), 0.2f64.sin(), 0.0),
        V3::new(-(0.2f64.sin()), 0.2f64.cos(), 0.0),
        V3::z(),
    ]);
    assert!((euler_zyx(&nose_left)[0] - 0.2).abs() < 1e-14);
    let left_up = M3::from_columns(&[
        V3::x(),
        V3::new(0.0, 0.1f64.cos(), 0.1f64.sin()),
        V3::new(0.0, -(0.1f64.sin()), 0.1f64.cos()),
    ]);
    assert!((euler_zyx(&left_up)[2] - 0.1).abs() < 1e-14);
    // Near the gimbal lock yaw and roll are not separable but θ still is.
    let e = euler_zyx(&(rz(0.4) * ry(FRAC_PI_2 - 1e-9) * rx(0.0)));
    assert!((e[1] - (FRAC_PI_2 - 1e-9)).abs() < 1e-7);
}

/// A free sphere-like body (equal principal inertias, no gravity, no torque) keeps its world
/// angular velocity ω, so R(t) = exp(ω̂ t)·R₀. Returns the reported ψ, θ, φ histories.
fn spin(e0: [f64; 3], w: [f64; 3], t_end: f64) -> (Vec<f64>, [Vec<f64>; 3]) {
    let spec = MechanismSpec::new("spinning body")
        .gravity([0.0; 3])
        .solver(SolverSpec {
            step: 1e-3,
            t_end,
            rho_inf: 0.9,
            tolerance: 1e-12,
            output_interval: Some(0.01),
            ..Default::default()
        })
        .body(
            BodySpec::new("b", 3.0, [0.4, 0.4, 0.4])
                .euler_zyx(e0)
                .angular_velocity(w),
        );
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    let s = |n: &str| rec.series(n);
    (rec.time.clone(), [s("b.psi"), s("b.theta"), s("b.phi")])
}

#[test]
fn reported_euler_angles_of_free_rotations_match_the_closed_form() {
    let (psi0, theta0) = (0.5, -0.3);
    let om = 0.8; // rad/s
    // 1. Spin about world Z from R₀ = Rz(ψ₀)·Ry(θ₀): R = Rz(ψ₀ + ωt)·Ry(θ₀):
    //    ψ = ψ₀ + ωt, θ = θ₀, φ = 0.
    let (t, [psi, theta, phi]) = spin([psi0, theta0, 0.0], [0.0, 0.0, om], 3.0);
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        worst = worst
            .max(dang(psi[k], psi0 + om * t[k]).abs())
            .max((theta[k] - theta0).abs())
            .max(phi[k].abs());
    }
    assert!(worst < 1e-9, "spin about world Z: {worst:e} rad");
    // 2. Spin about the body's own x axis (ω = R₀·x̂·ω): R = R₀·Rx(ωt): ψ = ψ₀, θ = θ₀,
    //    φ = ωt — the intrinsic order Z, then Y, then X.
    let r0 = rz(psi0) * ry(theta0);
    let ax = r0 * V3::x() * om;
    let (t, [psi, theta, phi]) = spin([psi0, theta0, 0.0], [ax.x, ax.y, ax.z], 3.0);
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        worst = worst
            .max(dang(psi[k], psi0).abs())
            .max((theta[k] - theta0).abs())
            .max(dang(phi[k], om * t[k]).abs());
    }
    assert!(worst < 1e-9, "spin about the body x axis: {worst:e} rad");
    // 3. Spin about the once-yawed y axis (ω = Rz(ψ₀)·ŷ·ω) from R₀ = Rz(ψ₀):
    //    R = Rz(ψ₀)·Ry(ωt): θ = ωt (while |θ| < π/2), ψ = ψ₀, φ = 0.
    let ay = rz(psi0) * V3::y() * om;
    let (t, [psi, theta, phi]) = spin([psi0, 0.0, 0.0], [ay.x, ay.y, ay.z], 1.5);
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        worst = worst
            .max(dang(psi[k], psi0).abs())
            .max((theta[k] - om * t[k]).abs())
            .max(phi[k].abs());
    }
    assert!(worst < 1e-9, "spin about the yawed y axis: {worst:e} rad");
}

/// The Euler angles' rates and accelerations from a body's angular velocity and acceleration
/// (`math::euler_zyx_derivatives`, which the multibody hull's `hull.pitch_rate` … channels
/// use), against a rotation R(t) = Rz(ψ(t))·Ry(θ(t))·Rx(φ(t)) built from the hand matrices
/// with angles known in closed form: ω and ω̇ in body axes come from R(t) alone, by central
/// differences of skew(ω) = Rᵀ·Ṙ (no use of the E matrix under test), large angles included.
#[test]
fn euler_rates_and_accelerations_from_body_rates_match_the_closed_form() {
    use tankdyn_mbd::math::euler_zyx_derivatives;
    // ψ, θ, φ and their derivatives: a + b·sin(ω t + c)
    let law = [
        (0.3, 0.9, 1.7, 0.2),
        (-0.2, 0.6, 2.3, 1.0),
        (0.1, 1.1, 3.1, -0.4),
    ];
    let ang = |t: f64, d: u32| -> [f64; 3] {
        law.map(|(a, b, w, c): (f64, f64, f64, f64)| {
            let x = w * t + c;
            match d {
                0 => a + b * x.sin(),
                1 => b * w * x.cos(),
                _ => -b * w * w * x.sin(),
            }
        })
    };
    let rot = |t: f64| {
        let e = ang(t, 0);
        rz(e[0]) * ry(e[1]) * rx(e[2])
    };
    let omega = |t: f64| {
        let h = 1e-5;
        let s = rot(t).transpose() * (rot(t + h) - rot(t - h)) / (2.0 * h);
        V3::new(
            s[(2, 1)] - s[(1, 2)],
            s[(0, 2)] - s[(2, 0)],
            s[(1, 0)] - s[(0, 1)],
        ) * 0.5
    };
    let mut worst = [0.0f64; 3];
    for k in 0..40 {
        let t = 0.137 * k as f64;
        let h = 1e-3;
        let wd = (omega(t + h) - omega(t - h)) / (2.0 * h);
        let [e, ed, edd] = euler_zyx_derivatives(&rot(t), &omega(t), &wd);
        let (e0, e1, e2) = (ang(t, 0), ang(t, 1), ang(t, 2));
        for i in 0..3 {
            worst[0] = worst[0].max(dang(e[i], e0[i]).abs());
            worst[1] = worst[1].max((ed[i] - e1[i]).abs());
            worst[2] = worst[2].max((edd[i] - e2[i]).abs());
        }
    }
    // rates of order 2 rad/s, accelerations of order 6 rad/s²
    assert!(worst[0] < 1e-12, "angles off by {:e} rad", worst[0]);
    assert!(worst[1] < 1e-7, "rates off by {:e} rad/s", worst[1]);
    assert!(
        worst[2] < 1e-4,
        "accelerations off by {:e} rad/s²",
        worst[2]
    );
}
