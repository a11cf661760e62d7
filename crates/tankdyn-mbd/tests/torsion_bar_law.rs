//! S1.4 on the multibody side with hand values, not values taken from the code under test:
//! the torsion bar T_k = π d⁴ G α/(32 L) and the damper T_c = i² c' α̇ of a suspension arm
//! give the arm's small oscillation about its static angle the frequency and damping ratio
//! computed here by hand.

use tankdyn_mbd::*;

const G: f64 = 9.80665;

#[test]
fn torsion_bar_and_shock_give_the_hand_computed_arm_oscillation() {
    // d 30 mm, G 79 GPa, L 1 m: k = π·(0.03)⁴·79·10⁹/32 = π·8.1·10⁻⁷·79·10⁹/32 = π·1999.69 = 6 282.20 N·m/rad
    let bar = TorsionBar {
        diameter: 0.03,
        shear_modulus: 79e9,
        length: 1.0,
    };
    let k = 6_282.20;
    assert!((bar.stiffness() - k).abs() < 0.01, "{}", bar.stiffness());
    // shock: i = 2, c' = 50 N·m·s/rad → c = i²·c' = 200 N·m·s/rad
    let c = 200.0;
    // arm 80 kg, CG 0.4 m from the pivot, I_yy about the CG 2 kg·m², horizontal when unloaded
    let (m, l, iyy) = (80.0, 0.4, 2.0);
    let spec = MechanismSpec::new("arm")
        .solver(SolverSpec {
            step: 5e-4,
            t_end: 1.5,
            rho_inf: 0.95,
            tolerance: 1e-10,
            output_interval: Some(5e-4),
            ..Default::default()
        })
        .body(BodySpec::new("arm", m, [0.5, iyy, iyy]).at([l, 0.0, 0.0]))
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
    let mut rec = MemoryRecorder::default();
    run(&model, &mut data, &mut rec, None).unwrap();
    // statics by hand: k·α = m g l cos α (Newton on the scalar equation)
    let mut a_s = 0.0f64;
    for _ in 0..30 {
        a_s -= (k * a_s - m * G * l * a_s.cos()) / (k + m * G * l * a_s.sin());
    }
    // linearised about α_s: J_p α̈ + c α̇ + (k + m g l sin α_s) α = 0, J_p = I_yy + m l²
    let jp = iyy + m * l * l;
    let kk = k + m * G * l * a_s.sin();
    let wn = (kk / jp).sqrt();
    let zeta = c / (2.0 * jp * wn);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    // released from α = 0: α(t) − α_s = −α_s·e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t)
    let ang = rec.series("pivot.angle");
    // the joint angle is measured from the initial (horizontal) pose; positive as the arm
    // sinks under gravity — take the sign from the settled value
    let sign = ang[ang.len() - 1].signum();
    let mut worst = 0.0f64;
    for (t, a) in rec.time.iter().zip(&ang) {
        let e = (-zeta * wn * t).exp();
        let want = a_s - a_s * e * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        worst = worst.max((sign * a - want).abs());
    }
    eprintln!(
        "static angle {a_s:.5} rad (settled {:.5}); f_d {:.4} Hz, ζ {zeta:.4}; largest deviation from the damped solution {worst:.2e} rad",
        sign * ang[ang.len() - 1],
        wd / std::f64::consts::TAU
    );
    // nonlinearity: cos α over the swing changes the gravity stiffness by ~m g l α_s², 10⁻⁴
    // of k; measured deviation 3.3·10⁻⁵ rad = 0.07 % of α_s: 0.2 % is the tolerance (a 10 %
    // error in k or c moves the response by several % of α_s)
    assert!(worst < 2e-3 * a_s, "{worst} rad vs α_s {a_s}");
    // without the shock (or with a wrong i² c') the decay would differ by far more
    assert!(zeta > 0.3, "ζ {zeta}");
}
