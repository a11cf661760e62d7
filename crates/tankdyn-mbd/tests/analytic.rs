//! Test models with analytic answers.

use tankdyn_mbd::*;

const G: f64 = 9.80665;

/// Complete elliptic integral of the first kind K(k) by the arithmetic–geometric mean.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Times where `y` crosses zero upwards (linear interpolation).
fn up_crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mut out = vec![];
    for k in 1..y.len() {
        if y[k - 1] < 0.0 && y[k] >= 0.0 {
            let s = -y[k - 1] / (y[k] - y[k - 1]);
            out.push(t[k - 1] + s * (t[k] - t[k - 1]));
        }
    }
    out
}

fn pendulum_spec(
    theta0: f64,
    d: f64,
    m: f64,
    i_cg: f64,
    rho: f64,
    h: f64,
    t_end: f64,
) -> MechanismSpec {
    MechanismSpec::new("pendulum")
        .solver(SolverSpec {
            step: h,
            t_end,
            rho_inf: rho,
            tolerance: 1e-10,
            ..Default::default()
        })
        .body(
            BodySpec::new("bob", m, [i_cg; 3])
                .at([d * theta0.sin(), 0.0, -d * theta0.cos()])
                .euler_zyx([0.0, -theta0, 0.0]),
        )
        .joint(JointSpec::revolute(
            "pivot",
            "ground",
            "bob",
            [0.0; 3],
            [0.0, 1.0, 0.0],
        ))
}

#[test]
fn pendulum_period_at_large_amplitude_matches_elliptic_integral() {
    // physical pendulum: I_p = I_cg + m d²; T = 4·sqrt(I_p/(m g d))·K(sin(θ0/2))
    let (theta0, d, m, i_cg) = (2.0f64, 1.0, 2.0, 0.05);
    let ip = i_cg + m * d * d;
    let t_exact = 4.0 * (ip / (m * G * d)).sqrt() * ellip_k((theta0 / 2.0).sin());
    let model = pendulum_spec(theta0, d, m, i_cg, 0.9, 1e-3, 3.2 * t_exact)
        .compile()
        .unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    // the joint angle is zero at the initial configuration: the swing is about +θ0
    let ang: Vec<f64> = rec
        .series("pivot.angle")
        .iter()
        .map(|a| a - theta0)
        .collect();
    let cr = up_crossings(&rec.time, &ang);
    assert!(cr.len() >= 3, "crossings {cr:?}");
    let period = (cr[cr.len() - 1] - cr[0]) / (cr.len() - 1) as f64;
    let rel = (period - t_exact).abs() / t_exact;
    eprintln!("period {period:.6} s, exact {t_exact:.6} s, rel err {rel:.2e}");
    assert!(rel < 2e-4, "period {period} vs {t_exact}");
    // amplitude preserved (ρ∞ = 0.9: numerical damping negligible at ωh ≈ 0.003)
    let amax = ang.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!((amax - theta0).abs() < 1e-3, "amplitude {amax}");
}

#[test]
fn double_pendulum_conserves_energy() {
    // two rods (m = 1 kg, L = 1 m, I = mL²/12) hanging from the ground, released horizontal
    let (m, l) = (1.0, 1.0);
    let i = m * l * l / 12.0;
    let spec = MechanismSpec::new("double pendulum")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 5.0,
            rho_inf: 0.95,
            tolerance: 1e-10,
            output_interval: Some(0.01),
            ..Default::default()
        })
        .body(
            BodySpec::new("rod1", m, [i, i, 1e-4])
                .at([0.5 * l, 0.0, 0.0])
                .euler_zyx([0.0, std::f64::consts::FRAC_PI_2, 0.0]),
        )
        .body(
            BodySpec::new("rod2", m, [i, i, 1e-4])
                .at([1.5 * l, 0.0, 0.0])
                .euler_zyx([0.0, std::f64::consts::FRAC_PI_2, 0.0]),
        )
        .joint(JointSpec::revolute(
            "j1",
            "ground",
            "rod1",
            [0.0; 3],
            [0.0, 1.0, 0.0],
        ))
        .joint(JointSpec::revolute(
            "j2",
            "rod1",
            "rod2",
            [l, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ));
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    let ke = rec.series("energy.kinetic");
    let pe = rec.series("energy.potential");
    let e0 = ke[0] + pe[0];
    let kmax = ke.iter().cloned().fold(0.0, f64::max);
    let drift = ke
        .iter()
        .zip(&pe)
        .map(|(k, p)| (k + p - e0).abs())
        .fold(0.0, f64::max)
        / kmax;
    eprintln!("double pendulum: max |E − E0| / KE_max = {drift:.2e} (KE_max = {kmax:.3} J)");
    // stated bound: 0.5 % of the largest kinetic energy over 5 s at h = 1 ms, ρ∞ = 0.95
    assert!(drift < 5e-3, "energy drift {drift}");
    assert!(kmax > 10.0, "the pendulum must swing");
}

#[test]
fn torque_free_precession_conserves_angular_momentum() {
    // axisymmetric body I1 = I2 = 1, I3 = 2: body-frame ω precesses about z at Ω = (I3 − I1)/I1·ω3
    let (i1, i3) = (1.0, 2.0);
    let w0 = [0.3, 0.0, 2.0];
    let spec = MechanismSpec::new("top")
        .gravity([0.0; 3])
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 10.0,
            rho_inf: 0.9,
            tolerance: 1e-12,
            output_interval: Some(0.05),
            ..Default::default()
        })
        .body(BodySpec::new("top", 3.0, [i1, i1, i3]).angular_velocity(w0));
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let b = model.body_id("top").unwrap();
    let l0 = data.rotation(b)
        * (model.bodies[0].inertia * (data.rotation(b).transpose() * data.angular_velocity(b)));
    let mut max_dl = 0.0f64;
    let omega_p = (i3 - i1) / i1 * w0[2];
    let mut max_dw = 0.0f64;
    let n = 10_000;
    for k in 1..=n {
        step(&model, &mut data, None).unwrap();
        let r = data.rotation(b);
        let wb = r.transpose() * data.angular_velocity(b);
        let l = r * (model.bodies[0].inertia * wb);
        max_dl = max_dl.max((l - l0).norm() / l0.norm());
        let t = k as f64 * 1e-3;
        // analytic body-frame ω: (w cos Ωt, w sin(−Ωt)... ) with ω̇x = −Ω ωy, ω̇y = Ω ωx
        let wx = w0[0] * (omega_p * t).cos();
        let wy = w0[0] * (omega_p * t).sin();
        max_dw = max_dw.max(((wb.x - wx).powi(2) + (wb.y - wy).powi(2)).sqrt());
    }
    eprintln!("precession: max |ΔL|/|L| = {max_dl:.2e}, max body-ω error = {max_dw:.2e} rad/s");
    assert!(max_dl < 1e-6, "angular momentum drift {max_dl}");
    assert!(max_dw < 2e-3 * w0[0] * 10.0, "precession error {max_dw}");
}

#[test]
fn spring_mass_frequencies_from_eigen_analysis() {
    // two masses in series on vertical prismatic joints: ground —k1— m1 —k2— m2
    let (m1, m2, k1, k2) = (2.0, 1.0, 2000.0, 1000.0);
    let spec = MechanismSpec::new("two springs")
        .body(BodySpec::new("m1", m1, [0.1; 3]).at([0.0, 0.0, -1.0]))
        .body(BodySpec::new("m2", m2, [0.1; 3]).at([0.0, 0.0, -2.0]))
        .joint(JointSpec::prismatic(
            "p1",
            "ground",
            "m1",
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0],
        ))
        .joint(JointSpec::prismatic(
            "p2",
            "ground",
            "m2",
            [0.0, 0.0, -2.0],
            [0.0, 0.0, 1.0],
        ))
        .force(ForceSpec::spring(
            "k1",
            "ground",
            "m1",
            [0.0; 3],
            [0.0, 0.0, -1.0],
            k1,
            0.0,
        ))
        .force(ForceSpec::spring(
            "k2",
            "m1",
            "m2",
            [0.0, 0.0, -1.0],
            [0.0, 0.0, -2.0],
            k2,
            0.0,
        ));
    let model = spec.compile().unwrap();
    assert_eq!(model.dof(), 2);
    let mut data = Data::new(&model);
    let st = static_equilibrium(&model, &mut data, 1e-8, 50).unwrap();
    // static sag: m1 carries (m1 + m2)g on k1
    let z1 = data.position(model.body_id("m1").unwrap()).z;
    let sag = -(z1 + 1.0);
    assert!(
        (sag - (m1 + m2) * G / k1).abs() < 1e-9,
        "sag {sag} ({st:?})"
    );
    let lin = linearize(&model, &mut data).unwrap();
    let md = modes(&lin).unwrap();
    // analytic: det(K − ω²M) = 0, K = [[k1+k2, −k2], [−k2, k2]]
    let (a, b, c) = (m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w1 = ((-b - disc) / (2.0 * a)).sqrt();
    let w2 = ((-b + disc) / (2.0 * a)).sqrt();
    let f: Vec<f64> = md.iter().map(|m| m.frequency).collect();
    eprintln!(
        "frequencies {f:?}, exact {} {}",
        w1 / std::f64::consts::TAU,
        w2 / std::f64::consts::TAU
    );
    assert_eq!(md.len(), 2);
    assert!((f[0] - w1 / std::f64::consts::TAU).abs() < 1e-5 * f[0]);
    assert!((f[1] - w2 / std::f64::consts::TAU).abs() < 1e-5 * f[1]);
    assert!(md.iter().all(|m| m.damping_ratio.abs() < 1e-6));
}

#[test]
fn damped_oscillator_damping_ratio_from_eigen_analysis() {
    let (m, k, c) = (10.0, 4.0e4, 120.0);
    let spec = MechanismSpec::new("damped")
        .gravity([0.0; 3])
        .body(BodySpec::new("m", m, [0.1; 3]).at([0.0, 0.0, -1.0]))
        .joint(JointSpec::prismatic(
            "p",
            "ground",
            "m",
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0],
        ))
        .force(ForceSpec::spring(
            "k",
            "ground",
            "m",
            [0.0; 3],
            [0.0, 0.0, -1.0],
            k,
            c,
        ));
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let md = modes(&linearize(&model, &mut data).unwrap()).unwrap();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    assert_eq!(md.len(), 1);
    assert!((md[0].frequency - wn / std::f64::consts::TAU).abs() < 1e-6 * md[0].frequency);
    assert!(
        (md[0].damping_ratio - zeta).abs() < 1e-6,
        "{} vs {zeta}",
        md[0].damping_ratio
    );
    // mode shape: vertical translation of the mass
    assert!((md[0].shape[2].abs() - 1.0).abs() < 1e-9);
}

#[test]
fn suspended_arm_with_torsion_bar_static_deflection() {
    // arm (m, CG at distance L from the pivot, horizontal when unloaded) on a revolute joint
    // about world y with a torsion bar k = π d⁴ G/(32 ℓ) (S1.4): k·α = m·g·L·cos α
    let (m, lcg) = (80.0, 0.4);
    let bar = TorsionBar {
        diameter: 0.012,
        shear_modulus: 79e9,
        length: 1.0,
    };
    let k = bar.stiffness();
    let spec = MechanismSpec::new("arm")
        .body(BodySpec::new("arm", m, [0.5, 2.0, 2.0]).at([lcg, 0.0, 0.0]))
        .joint(JointSpec::revolute(
            "pivot",
            "ground",
            "arm",
            [0.0; 3],
            [0.0, 1.0, 0.0],
        ))
        .force(ForceSpec::TorsionSpring {
            name: "bar".into(),
            body_i: "ground".into(),
            body_j: "arm".into(),
            at: [0.0; 3],
            axis: [0.0, 1.0, 0.0],
            x_axis: None,
            stiffness: None,
            damping: None,
            torsion_bar: Some(bar),
            shock: Some(ShockAbsorber {
                ratio: 2.0,
                coefficient: 50.0,
            }),
            angle0: 0.0,
            preload: 0.0,
        });
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    static_equilibrium(&model, &mut data, 1e-7, 100).unwrap();
    // scalar Newton on k α − m g L cos α = 0
    let mut a = 0.0f64;
    for _ in 0..50 {
        let f = k * a - m * G * lcg * a.cos();
        let df = k + m * G * lcg * a.sin();
        a -= f / df;
    }
    let got = data.joint_angle(model.joint_id("pivot").unwrap());
    eprintln!("torsion bar k = {k:.1} N·m/rad, α = {got:.6} rad (exact {a:.6})");
    assert!(a > 0.3, "large deflection case");
    assert!((got - a).abs() < 1e-7, "angle {got} vs {a}");
    // pivot reaction carries the weight
    let (f, _) = data.joint_reaction(&model, model.joint_id("pivot").unwrap());
    assert!((f.z - m * G).abs() < 1e-6 * m * G, "reaction {f}");
}

#[test]
fn slider_crank_kinematics_match_closed_form_and_redundancy_is_reported() {
    // planar slider-crank built from 3-D joints: crank r, rod l, slider on x. The planar loop
    // makes 3 constraint equations redundant; they are reported by name and removed.
    let (r, l, w) = (0.1, 0.35, 2.0 * std::f64::consts::PI);
    let th0: f64 = 0.0;
    let xs = r * th0.cos() + (l * l - (r * th0.sin()).powi(2)).sqrt();
    let spec = MechanismSpec::new("slider-crank")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 1.0,
            ..Default::default()
        })
        .body(BodySpec::new("crank", 1.0, [0.01, 0.01, 0.01]).at([r / 2.0, 0.0, 0.0]))
        .body(BodySpec::new("rod", 2.0, [0.02, 0.02, 0.02]).at([(r + xs) / 2.0, 0.0, 0.0]))
        .body(BodySpec::new("slider", 3.0, [0.01, 0.01, 0.01]).at([xs, 0.0, 0.0]))
        .joint(
            JointSpec::revolute("crank_pin", "ground", "crank", [0.0; 3], [0.0, 0.0, 1.0])
                .drive(DriveQuantity::AngularSpeed, FunctionSpec::Constant(w)),
        )
        .joint(JointSpec::revolute(
            "crank_rod",
            "crank",
            "rod",
            [r, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ))
        .joint(JointSpec::revolute(
            "rod_slider",
            "rod",
            "slider",
            [xs, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ))
        .joint(JointSpec::prismatic(
            "guide",
            "ground",
            "slider",
            [xs, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        ));
    let model = spec.compile().unwrap();
    eprintln!("redundant: {:?}", model.redundant);
    assert_eq!(model.redundant.len(), 3);
    assert_eq!(model.dof(), 0);
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    kinematic_analysis(&model, &mut data, 1.0, 100, &mut rec).unwrap();
    let (x, vx, ax) = (
        rec.series("slider.x"),
        rec.series("slider.vx"),
        rec.series("slider.ax"),
    );
    let mut err = [0.0f64; 3];
    for (k, t) in rec.time.iter().enumerate() {
        let th = w * t;
        let s = (l * l - (r * th.sin()).powi(2)).sqrt();
        let xe = r * th.cos() + s;
        // derivatives of x(θ), θ = ωt
        let dx = -r * th.sin() - r * r * th.sin() * th.cos() / s;
        let d2x = -r * th.cos()
            - r * r * (th.cos().powi(2) - th.sin().powi(2)) / s
            - r.powi(4) * (th.sin() * th.cos()).powi(2) / s.powi(3);
        err[0] = err[0].max((x[k] - xe).abs());
        err[1] = err[1].max((vx[k] - dx * w).abs());
        err[2] = err[2].max((ax[k] - d2x * w * w).abs());
    }
    eprintln!(
        "slider-crank errors: x {:.1e} m, v {:.1e} m/s, a {:.1e} m/s²",
        err[0], err[1], err[2]
    );
    assert!(err[0] < 1e-10 && err[1] < 1e-8 && err[2] < 1e-4, "{err:?}");
}

#[test]
fn universal_joint_cardan_relation() {
    // input shaft along x driven at ω, output shaft at angle β in the x-y plane, Cardan joint
    // at the origin: tan φ2 = cos β · tan φ1 (yoke of the input normal to the shafts' plane)
    let beta: f64 = 0.5;
    let w = 3.0;
    let d = [beta.cos(), beta.sin(), 0.0];
    let spec = MechanismSpec::new("cardan")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 1.0,
            ..Default::default()
        })
        .body(BodySpec::new("input", 1.0, [0.01, 0.02, 0.02]).at([-0.3, 0.0, 0.0]))
        .body(
            BodySpec::new("output", 1.0, [0.01, 0.02, 0.02])
                .at([0.3 * d[0], 0.3 * d[1], 0.0])
                .euler_zyx([beta, 0.0, 0.0]),
        )
        .joint(
            JointSpec::revolute(
                "in_bearing",
                "ground",
                "input",
                [-0.3, 0.0, 0.0],
                [1.0, 0.0, 0.0],
            )
            .drive(DriveQuantity::AngularSpeed, FunctionSpec::Constant(w)),
        )
        .joint(JointSpec::revolute(
            "out_bearing",
            "ground",
            "output",
            [0.3 * d[0], 0.3 * d[1], 0.0],
            d,
        ))
        .joint(
            JointSpec::new(
                "cross",
                JointKind::Universal,
                "input",
                "output",
                [0.0; 3],
                [0.0, 0.0, 1.0],
            )
            .axis_j([-beta.sin(), beta.cos(), 0.0]),
        );
    let model = spec.compile().unwrap();
    assert_eq!(model.redundant.len(), 3, "{:?}", model.redundant);
    assert_eq!(model.dof(), 0);
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    kinematic_analysis(&model, &mut data, 1.0, 200, &mut rec).unwrap();
    let (a1, a2) = (
        rec.series("in_bearing.angle"),
        rec.series("out_bearing.angle"),
    );
    let mut err = 0.0f64;
    for k in 0..a1.len() {
        assert!((a1[k] - w * rec.time[k]).abs() < 1e-9);
        // compare on the circle: sin/cos form of the relation
        let lhs = a2[k].sin() * a1[k].cos();
        let rhs = beta.cos() * a1[k].sin() * a2[k].cos();
        err = err.max((lhs - rhs).abs());
        // both shafts turn by the same number of half-turns
        assert!((a2[k] - a1[k]).abs() < 0.5, "{} vs {}", a2[k], a1[k]);
    }
    eprintln!("Cardan relation error {err:.1e}");
    assert!(err < 1e-9);
}

#[test]
fn conical_pendulum_on_a_spherical_joint() {
    // steady conical motion: Ω² = g/(L cos α) for a point-like bob on a massless-rod model
    let (l, alpha) = (1.0f64, 0.6f64);
    let om = (G / (l * alpha.cos())).sqrt();
    let (r, z) = (l * alpha.sin(), -l * alpha.cos());
    let spec = MechanismSpec::new("conical")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 4.0,
            rho_inf: 0.9,
            tolerance: 1e-10,
            ..Default::default()
        })
        .body(
            BodySpec::new("bob", 1.0, [1e-6; 3])
                .at([r, 0.0, z])
                .velocity([0.0, om * r, 0.0])
                .angular_velocity([0.0, 0.0, om]),
        )
        .joint(JointSpec::spherical("ball", "ground", "bob", [0.0; 3]));
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    let zs = rec.series("bob.z");
    let dz = zs.iter().map(|v| (v - z).abs()).fold(0.0, f64::max);
    eprintln!("conical pendulum: max |Δz| = {dz:.2e} m");
    assert!(dz < 1e-4, "height drift {dz}");
}

#[test]
fn local_error_step_control_refines_a_coarse_step() {
    // the large-amplitude pendulum with a far too coarse nominal step (50 ms): the error
    // control shrinks the steps and recovers the elliptic-integral period
    let (theta0, d, m, i_cg) = (2.0f64, 1.0, 2.0, 0.05);
    let ip = i_cg + m * d * d;
    let t_exact = 4.0 * (ip / (m * G * d)).sqrt() * ellip_k((theta0 / 2.0).sin());
    let period = |err: Option<f64>| {
        let mut spec = pendulum_spec(theta0, d, m, i_cg, 0.9, 0.05, 3.2 * t_exact);
        spec.solver.error_tolerance = err;
        spec.solver.output_interval = Some(0.05);
        let model = spec.compile().unwrap();
        let mut data = Data::new(&model);
        let mut rec = MemoryRecorder::default();
        let s = run(&model, &mut data, &mut rec, None).unwrap();
        let ang: Vec<f64> = rec
            .series("pivot.angle")
            .iter()
            .map(|a| a - theta0)
            .collect();
        let cr = up_crossings(&rec.time, &ang);
        ((cr[cr.len() - 1] - cr[0]) / (cr.len() - 1) as f64, s.steps)
    };
    let (p0, n0) = period(None);
    let (p1, n1) = period(Some(1e-6));
    let (e0, e1) = (
        (p0 - t_exact).abs() / t_exact,
        (p1 - t_exact).abs() / t_exact,
    );
    eprintln!("coarse: rel err {e0:.1e} in {n0} steps; error-controlled: {e1:.1e} in {n1} steps");
    assert!(n1 > n0);
    assert!(e1 < 0.1 * e0 && e1 < 2e-3, "{e1} vs {e0}");
}

/// One run of the physical pendulum of `pendulum_period_*` released at `theta0` with the
/// default solver settings (only `step`, `t_end`, `reuse_jacobian` set): its period from the
/// upward zero crossings of θ − θ0 (the bottom of the swing), the final joint angle, the
/// largest |E − E0| and E(end) − E0 [J], and the Newton iterations.
fn default_pendulum(theta0: f64, h: f64, t_end: f64, reuse: bool) -> (f64, f64, f64, f64, usize) {
    let (d, m, i_cg) = (1.0, 2.0, 0.05);
    let mut spec = pendulum_spec(theta0, d, m, i_cg, 0.8, h, t_end);
    spec.solver = SolverSpec {
        step: h,
        t_end,
        reuse_jacobian: reuse,
        ..Default::default()
    };
    let model = spec.compile().unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    let s = run(&model, &mut data, &mut rec, None).unwrap();
    let ang: Vec<f64> = rec
        .series("pivot.angle")
        .iter()
        .map(|a| a - theta0)
        .collect();
    let cr = up_crossings(&rec.time, &ang);
    assert!(cr.len() >= 3, "crossings {cr:?}");
    let period = (cr[cr.len() - 1] - cr[0]) / (cr.len() - 1) as f64;
    let e = rec.series("energy.total");
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    (
        period,
        *rec.series("pivot.angle").last().unwrap(),
        drift,
        e[e.len() - 1] - e[0],
        s.newton_iterations,
    )
}

#[test]
fn pendulum_at_172_degrees_with_default_settings_keeps_the_integration_accuracy() {
    // Released 8° from the top, the motion lies near the separatrix: the period,
    // 4·√(I_p/(m g d))·K(sin(θ0/2)) with K by the AGM, is ≈ 200× more sensitive to the energy
    // than a small swing, so a systematic Newton error shows at once (with the previous
    // absolute default test the period came out 2.5·10⁻⁴ long, 120× the integration error).
    let theta0 = 172f64.to_radians();
    let (d, m, i_cg) = (1.0, 2.0, 0.05);
    let ip = i_cg + m * d * d;
    let t_exact = 4.0 * (ip / (m * G * d)).sqrt() * ellip_k((theta0 / 2.0).sin());
    let t_end = 16.0; // three periods and a bit (16 000 steps of 1 ms)
    let (p1, a1, drift1, de1, it1) = default_pendulum(theta0, 1e-3, t_end, true);
    let (p2, a2, _, _, _) = default_pendulum(theta0, 5e-4, t_end, true);
    // the discrete solution itself: a fresh matrix at every step converges quadratically
    let (pf, af, _, _, itf) = default_pendulum(theta0, 1e-3, t_end, false);
    // step halving (second order): error of the 1 ms run ≈ (T(h) − T(h/2))·4/3
    let rich = (p1 - p2) * 4.0 / 3.0;
    let err = p1 - t_exact;
    let rich_angle = (a1 - a2) * 4.0 / 3.0;
    eprintln!(
        "172° pendulum, exact period {t_exact:.9} s: 1 ms {p1:.9} (error {:.3e}, step-halving \
         estimate {:.3e}), 0.5 ms {p2:.9}, fresh matrix every step {pf:.9}; final angle: \
         default − fresh {:.2e} rad, step-halving estimate of its integration error {:.2e} rad; \
         max |E − E0| {drift1:.2e} J, E(end) − E0 {de1:.2e} J; Newton iterations {it1} \
         (fresh matrix: {itf})",
        err / t_exact,
        rich / t_exact,
        a1 - af,
        rich_angle
    );
    // the period error is the integration error: reference and step-halving agree within 15 %
    assert!(
        (err - rich).abs() <= 0.15 * rich.abs(),
        "period error {err:.3e} s vs step-halving estimate {rich:.3e} s"
    );
    // the Newton error of the default (reused matrix) is below 10 % of the integration error,
    // in the period and in the final angle after three periods
    assert!(
        (p1 - pf).abs() <= 0.1 * rich.abs(),
        "period: default {p1} vs fresh-matrix {pf}, integration error {rich:.2e}"
    );
    assert!(
        (a1 - af).abs() <= 0.1 * rich_angle.abs(),
        "final angle: default {a1} vs fresh-matrix {af}, integration error {rich_angle:.2e}"
    );
    // energy: the discrete motion's oscillation about E0 (O(h²)), no loss: |E − E0| < 10⁻⁴·|E0|
    // (|E0| = m g d cos 8° = 19.4 J)
    let e0 = m * G * d * (std::f64::consts::PI - theta0).cos();
    assert!(drift1 < 1e-4 * e0, "energy drift {drift1} J of {e0} J");
    assert!(de1.abs() < 5e-5 * e0, "energy change over the run {de1} J");
}
