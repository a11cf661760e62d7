//! The shipped example `examples/mbd/pendulum.toml` (a physical pendulum released 2 rad from
//! the vertical) must swing with the exact large-amplitude period
//! T = 4·√(I_p/(m g d))·K(sin(θ₀/2)), I_p = I_cg + m d², and keep its amplitude — with the
//! file's own solver settings (h = 1 ms, ρ∞ = 0.9, default tolerance, 10 ms output), not
//! just reach `t_end`.

use tankdyn_mbd::*;

/// K(k) = ∫₀^{π/2} dφ/√(1 − k² sin²φ) by the trapezoidal rule: the integrand is smooth and
/// π-periodic, so the rule converges geometrically (an evaluation independent of the
/// arithmetic–geometric mean used in `analytic.rs`).
fn complete_elliptic_k(k: f64) -> f64 {
    let n = 2000;
    let h = std::f64::consts::FRAC_PI_2 / n as f64;
    let f = |p: f64| 1.0 / (1.0 - (k * p.sin()).powi(2)).sqrt();
    h * (0.5 * (f(0.0) + f(std::f64::consts::FRAC_PI_2))
        + (1..n).map(|i| f(i as f64 * h)).sum::<f64>())
}

#[test]
fn pendulum_example_swings_with_the_elliptic_integral_period() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/mbd/pendulum.toml");
    // the file's numbers carry provenance: read by tankdyn-spec's Document, as `tankdyn mbd run`
    let text = std::fs::read_to_string(&path).unwrap();
    let doc =
        tankdyn_spec::Document::load("pendulum.toml", &text, &tankdyn_spec::FsResolver).unwrap();
    let spec: MechanismSpec = doc.parse().unwrap();
    // The physics from the file itself: the bob, the pivot, gravity.
    let bob = &spec.bodies[0];
    let pivot = spec.joints[0].at.unwrap();
    let g = -spec.gravity[2];
    assert_eq!(spec.gravity[0], 0.0);
    let r = [bob.position[0] - pivot[0], bob.position[2] - pivot[2]];
    let d = r[0].hypot(r[1]);
    let theta0 = r[0].atan2(-r[1]); // from the downward vertical
    let (m, i_cg) = (bob.mass, bob.inertia[1]);
    let ip = i_cg + m * d * d;
    let k = (theta0 / 2.0).sin();
    let t_exact = 4.0 * (ip / (m * g * d)).sqrt() * complete_elliptic_k(k);
    // 2 rad: the period is 1.39× the small-angle one, so a wrong (linear) period fails.
    let t_small = std::f64::consts::TAU * (ip / (m * g * d)).sqrt();
    eprintln!(
        "file: m {m} kg, d {d:.6} m, θ0 {theta0:.6} rad; exact period {t_exact:.6} s (small-angle {t_small:.4} s)"
    );
    assert!((d - 1.0).abs() < 1e-6 && (theta0 - 2.0).abs() < 1e-6);
    assert!(t_exact / t_small > 1.3);
    let model = spec.compile().unwrap();
    assert!(
        model.solver.t_end > 1.5 * t_exact,
        "the file runs for less than 1.5 periods"
    );
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    // the angle from the downward vertical, from the bob's position (pivot at the origin)
    let (x, z) = (rec.series("bob.x"), rec.series("bob.z"));
    let th: Vec<f64> = x
        .iter()
        .zip(&z)
        .map(|(x, z)| (x - pivot[0]).atan2(-(z - pivot[2])))
        .collect();
    // passes through the vertical, both ways: half a period apart (interpolated linearly —
    // the angle's curvature vanishes there)
    let t = &rec.time;
    let cross: Vec<f64> = (1..th.len())
        .filter(|&i| (th[i - 1] < 0.0) != (th[i] < 0.0))
        .map(|i| t[i - 1] - th[i - 1] * (t[i] - t[i - 1]) / (th[i] - th[i - 1]))
        .collect();
    assert!(cross.len() >= 3, "crossings {cross:?}");
    let period = 2.0 * (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
    // the first crossing is a quarter period after the release
    let quarter = cross[0];
    let rel = (period - t_exact).abs() / t_exact;
    let rel_q = (4.0 * quarter - t_exact).abs() / t_exact;
    let amp = th.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    eprintln!(
        "period {period:.6} s (rel. error {rel:.2e}), 4 × first quarter {:.6} s ({rel_q:.2e}), amplitude {amp:.6} rad",
        4.0 * quarter
    );
    // Generalised-α at ωh ≈ 0.003 has a period error of order (ωh)² ≈ 10⁻⁵; the 10 ms output
    // and the default Newton tolerance add less (measured: see the line above).
    assert!(rel < 2e-4, "period {period} s vs exact {t_exact} s");
    assert!(
        rel_q < 2e-4,
        "quarter period {quarter} s vs {}",
        t_exact / 4.0
    );
    // ρ∞ = 0.9 damps nothing measurable at this ωh: the swing returns to ±θ0
    assert!((amp - theta0).abs() < 1e-3, "amplitude {amp} vs {theta0}");
}
