//! Andrews' squeezing mechanism: a published closed-loop multibody benchmark with a
//! published reference solution.
//!
//! **Problem.** Seven rigid bodies in a plane, ten frictionless revolute joints (three closed
//! loops meeting at one point E), one DOF; driven by a constant torque `mom` on the crank,
//! loaded by a linear spring (stiffness `c0`, free length `l0`) from a point of body 3 to a
//! fixed point C; no gravity; at rest at t = 0; integrated over [0, 0.03] s.
//! Origin: Manning; W. Schiehlen (ed.), *Multibody Systems Handbook*, Springer 1990;
//! E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*, Springer, 2nd ed.
//! 1996, Sect. VII.7 (formulation (7.11) in the coordinates β, Θ, γ, Φ, δ, Ω, ε; section and
//! equation as cited by the test-set implementations, the book itself not consulted here).
//!
//! **Source of the data and of the reference solution.** F. Mazzia, C. Magherini,
//! F. Iavernaro, *Test Set for Initial Value Problem Solvers*, Report 43/2006, Dept. of
//! Mathematics, Univ. of Bari, release 2.3 (2006), problem "andrews" (Andrews' squeezing
//! mechanism, index-3 DAE of dimension 27). All geometry, masses, inertias, `c0`, `l0`, `mom`
//! and the initial values below are the test set's (problem file `andrews.f`, routines `F`
//! and `INITIAL`). Its reference solution at t = 0.03 (routine `SOLN`, computed by the
//! test-set authors with PSIDE, rtol = atol = 10⁻¹⁴, on a Cray C90), first seven components:
//!
//! | coordinate | reference at t = 0.03 [rad] |
//! |---|---|
//! | β | 0.1581077119629904e+2 |
//! | Θ | −0.1575637105984298e+2 |
//! | γ | 0.4082224013073101e−1 |
//! | Φ | −0.5347301163226948 |
//! | δ | 0.5244099658805304 |
//! | Ω | 0.5347301163226948 |
//! | ε | 0.1048080741042263e+1 |
//!
//! The test set also publishes the consistent initial values β̈(0) = 14222.4439199541 rad/s²,
//! Θ̈(0) = −10666.8329399656 rad/s² and λ(0) = (98.5668703962, −6.1226883443, 0, 0, 0, 0) N;
//! λ₁,₂, λ₃,₄ and λ₅,₆ are the forces of the E-joint on bodies 3, 4 and 6 (world x, y). These
//! are checked too (they test the engine's consistent initial accelerations and multipliers).
//!
//! **Model in this engine** (builder API, nothing added to the engine). Bodies K1…K7 as rigid
//! 6-DOF bodies in the x-y plane; revolute joints about world z: O (ground–K1), P (K1–K2),
//! B (ground–K3), A5 (ground–K5), F (K5–K4), A7 (ground–K7), G (K7–K6), and the three-way
//! point E as three revolute joints K2–K3, K2–K4, K2–K6. The test set's coordinates are joint
//! angles: β = O, Θ = P, γ = B, δ = A5, Φ = F (K4 relative to K5), ε = A7, Ω = G (K6 relative
//! to K7), each = initial value + the joint's `angle` channel. `mom` is a world-z `torque` on
//! K1; the spring is a `spring_damper` K3–ground with `free_length = l0`, no damping. CGs of
//! K2, K4, K6 lie on their link lines at the test set's distances; for K1, K3, K5, K7 (pivoted
//! on the ground, no gravity) only the CG's distance from the pivot enters the dynamics, so
//! the in-body direction of the offset is a free choice. Out-of-plane inertias are set equal to
//! the in-plane one (they do not act: the motion stays planar). Built from 3-D revolute joints,
//! each of the three planar loops carries 3 redundant equations: the engine must find 9.
//!
//! **Accuracy and tolerance.** The integrator (index-3 Lie-group generalised-α) is second
//! order. Three runs at h = 8, 4, 2 µs: for every angle the error ratio e(2h)/e(h) must show
//! order 2 (log₂ ratio in [1.9, 2.1]); the error at h = 2 µs must be ≤ 10⁻⁵ rad for every
//! angle (the error constant measured here is |e|/h² ≈ 1.08·10⁶ rad/s² for Θ, the largest, so
//! 4.3·10⁻⁶ rad is expected at 2 µs); and the Richardson extrapolation q(h) + (q(h) − q(2h))/3
//! of the two finest runs, which removes the h² term, must agree with the reference within
//! 10⁻⁸ rad. Measured (this engine, release build, ρ∞ = 0.9): largest error (Θ) 6.91·10⁻⁵,
//! 1.73·10⁻⁵, 4.32·10⁻⁶ rad at 8, 4, 2 µs; observed order 2.000 for all seven angles
//! (1.999 for the smallest errors); extrapolated errors ≤ 1.2·10⁻⁹ rad. Initial β̈ within
//! 1.5·10⁻¹⁰ relative, Θ̈ within 4.3·10⁻⁹, E-joint forces within 6·10⁻⁸ N (bounds 10⁻⁷
//! relative and 10⁻⁶ N: the engine's initial solve is one solve with the regularised matrix
//! [M Bᵀ; B −ε], ε = 10⁻¹⁰/m̄, without refinement, which plausibly explains errors of this
//! relative size). Run time ≈ 1–2 s (release).
//!
//! These runs use a fresh iteration matrix at every step (`reuse_jacobian = false`), so that
//! they measure the discrete solution itself. With the engine's previous absolute Newton test
//! (‖δq‖∞ ≤ τ) a step stopped at τ left velocity and acceleration errors ~τ/h and ~τ/h²;
//! with the default modified Newton and τ = 10⁻¹³ this added ≈ 1.6·10⁻⁶ rad to β and Θ at
//! h = 1.25 µs, where the observed order fell to 1. The `scaled` test (relative to the
//! accelerations, independent of h) removes that: the second test below runs the default
//! settings at 8 and 4 µs.

use tankdyn_mbd::*;

// ---------------------------------------------------------------- problem data (test set)
/// Masses m1…m7 [kg].
const MASS: [f64; 7] = [
    0.04325, 0.00365, 0.02373, 0.00706, 0.07050, 0.00706, 0.05498,
];
/// Moments of inertia about the CGs, i1…i7 [kg·m²].
const INERTIA: [f64; 7] = [
    2.194e-6, 4.410e-7, 5.255e-6, 5.667e-7, 1.169e-5, 5.667e-7, 1.912e-5,
];
// fixed points A, B, C [m]
const XA: f64 = -0.06934;
const YA: f64 = -0.00227;
const XB: f64 = -0.03635;
const YB: f64 = 0.03273;
const XC: f64 = 0.014;
const YC: f64 = 0.072;
// link dimensions [m]
const D: f64 = 28e-3;
const DA: f64 = 115e-4;
const E: f64 = 2e-2;
const EA: f64 = 1421e-5;
const RR: f64 = 7e-3;
const RA: f64 = 92e-5;
const SS: f64 = 35e-3;
const SA: f64 = 1874e-5;
const SB: f64 = 1043e-5;
const SC: f64 = 18e-3;
const SD: f64 = 2e-2;
const TA: f64 = 2308e-5;
const TB: f64 = 916e-5;
const U: f64 = 4e-2;
const UA: f64 = 1228e-5;
const UB: f64 = 449e-5;
const ZF: f64 = 2e-2;
const ZT: f64 = 4e-2;
const FA: f64 = 1421e-5;
/// Driving torque on the crank [N·m].
const MOM: f64 = 0.033;
/// Spring stiffness [N/m] and free length [m].
const C0: f64 = 4530.0;
const L0: f64 = 0.07785;

/// Initial angles β, Θ, γ, Φ, δ, Ω, ε [rad] (test set `INITIAL`); all velocities 0.
const Q0: [f64; 7] = [
    -0.0617138900142764496358948458001,
    0.0,
    0.455279819163070380255912382449,
    0.222668390165885884674473185609,
    0.487364979543842550225598953530,
    -0.222668390165885884674473185609,
    1.23054744454982119249735015568,
];
/// Consistent initial β̈, Θ̈ [rad/s²] and E-joint force on body 3 [N] (test set `INITIAL`).
const BETA_DD0: f64 = 14222.4439199541138705911625887;
const THETA_DD0: f64 = -10666.8329399655854029433719415;
const LAMBDA0: [f64; 2] = [
    98.5668703962410896057654982170,
    -6.12268834425566265503114393122,
];

/// Reference angles at t = 0.03 s [rad] (test set `SOLN`, components 1–7).
const Q_REF: [f64; 7] = [
    0.1581077119629904e+2,
    -0.1575637105984298e+2,
    0.4082224013073101e-1,
    -0.5347301163226948e+0,
    0.5244099658805304e+0,
    0.5347301163226948e+0,
    0.1048080741042263e+1,
];

/// Reference angle rates at t = 0.03 s [rad/s] (test set `SOLN`, components 8–14).
const V_REF: [f64; 7] = [
    0.1139920302151208e+4,
    -0.1424379294994111e+4,
    0.1103291221937134e+2,
    0.1929337464421385e+2,
    0.5735699284790808e+0,
    -0.1929337464421385e+2,
    0.3231791658026955e+0,
];

const T_END: f64 = 0.03;
const NAMES: [&str; 7] = ["beta", "Theta", "gamma", "Phi", "delta", "Omega", "epsilon"];
/// The joint whose angle is each coordinate (minus its initial value).
const JOINTS: [&str; 7] = ["O", "P", "B", "F", "A5", "G", "A7"];
/// Bodies i and j of each of these joints.
const JOINT_BODIES: [(&str, &str); 7] = [
    ("ground", "K1"),
    ("K1", "K2"),
    ("ground", "K3"),
    ("K5", "K4"),
    ("ground", "K5"),
    ("K7", "K6"),
    ("ground", "K7"),
];

fn p3((x, y): (f64, f64)) -> [f64; 3] {
    [x, y, 0.0]
}

/// The mechanism at the test set's initial configuration, with the given solver settings.
fn squeezer(solver: SolverSpec) -> MechanismSpec {
    let [be, th, ga, ph, de, om, ep] = Q0;
    let (cb, sb) = (be.cos(), be.sin());
    let (cbt, sbt) = ((be + th).cos(), (be + th).sin());
    let (cpd, spd) = ((ph + de).cos(), (ph + de).sin());
    let (coe, soe) = ((om + ep).cos(), (om + ep).sin());
    // joint points
    let p = (RR * cb, RR * sb); // crank K1 – link K2
    let e_pt = (p.0 - D * cbt, p.1 - D * sbt); // E, reached through K1, K2
    let f = (XA + ZT * de.cos(), YA + ZT * de.sin()); // K5 – K4
    let g = (XA + U * ep.sin(), YA - U * ep.cos()); // K7 – K6
    // spring attachment D on K3
    let d_pt = (
        XB + SD * ga.cos() + SC * ga.sin(),
        YB + SD * ga.sin() - SC * ga.cos(),
    );
    // E reached through K3, through K5–K4 and through K7–K6: the initial values close the loops
    let e3 = (XB + SS * ga.sin(), YB - SS * ga.cos());
    let e4 = (f.0 + E * spd, f.1 - E * cpd);
    let e6 = (g.0 + ZF * coe, g.1 + ZF * soe);
    for (k, q) in [e3, e4, e6].into_iter().enumerate() {
        let gap = (q.0 - e_pt.0).hypot(q.1 - e_pt.1);
        assert!(gap < 1e-15, "loop {k} open by {gap:e} m at t = 0");
    }
    // CG positions
    let cg = [
        (RA * cb, RA * sb),
        (p.0 - DA * cbt, p.1 - DA * sbt),
        (
            XB + SA * ga.sin() + SB * ga.cos(),
            YB - SA * ga.cos() + SB * ga.sin(),
        ),
        (f.0 + (E - EA) * spd, f.1 - (E - EA) * cpd),
        (
            XA + TA * de.cos() - TB * de.sin(),
            YA + TA * de.sin() + TB * de.cos(),
        ),
        (g.0 + (ZF - FA) * coe, g.1 + (ZF - FA) * soe),
        (
            XA + UA * ep.sin() + UB * ep.cos(),
            YA - UA * ep.cos() + UB * ep.sin(),
        ),
    ];
    let z = [0.0, 0.0, 1.0];
    let mut s = MechanismSpec::new("Andrews' squeezing mechanism")
        .gravity([0.0; 3])
        .solver(solver);
    for k in 0..7 {
        s.add_body(BodySpec::new(format!("K{}", k + 1), MASS[k], [INERTIA[k]; 3]).at(p3(cg[k])));
    }
    let rev =
        |n: &str, bi: &str, bj: &str, at: (f64, f64)| JointSpec::revolute(n, bi, bj, p3(at), z);
    s.add_joint(rev("O", "ground", "K1", (0.0, 0.0)));
    s.add_joint(rev("P", "K1", "K2", p));
    s.add_joint(rev("B", "ground", "K3", (XB, YB)));
    s.add_joint(rev("A5", "ground", "K5", (XA, YA)));
    s.add_joint(rev("F", "K5", "K4", f));
    s.add_joint(rev("A7", "ground", "K7", (XA, YA)));
    s.add_joint(rev("G", "K7", "K6", g));
    s.add_joint(rev("E3", "K2", "K3", e_pt));
    s.add_joint(rev("E4", "K2", "K4", e_pt));
    s.add_joint(rev("E6", "K2", "K6", e_pt));
    s.add_force(ForceSpec::Torque {
        name: "mom".into(),
        body: "K1".into(),
        direction: z,
        frame: LoadFrame::World,
        magnitude: FunctionSpec::Constant(MOM),
    });
    s.add_force(ForceSpec::SpringDamper {
        name: "spring".into(),
        body_i: "K3".into(),
        body_j: "ground".into(),
        point_i: p3(d_pt),
        point_j: [XC, YC, 0.0],
        stiffness: C0,
        damping: 0.0,
        free_length: Some(L0),
        preload: 0.0,
        table: None,
        actuator: None,
    });
    s
}

struct Solution {
    /// β, Θ, γ, Φ, δ, Ω, ε at t = 0.03 [rad].
    q: [f64; 7],
    /// their rates at t = 0.03 [rad/s].
    v: [f64; 7],
    /// β̈(0) from the crank's CG acceleration [rad/s²].
    beta_dd0: f64,
    /// Θ̈(0) from the link K2's CG acceleration [rad/s²].
    theta_dd0: f64,
    /// Forces of the E-joints on K3, K4, K6 at t = 0, world x, y [N].
    lambda0: [f64; 6],
    summary: RunSummary,
}

/// A fresh matrix at every step (quadratic Newton): the discrete solution itself
/// (integration error only); ρ∞ = 0.9.
fn tight(h: f64) -> SolverSpec {
    SolverSpec {
        rho_inf: 0.9,
        reuse_jacobian: false,
        ..default_at(h)
    }
}

fn solve(solver: SolverSpec) -> Solution {
    let model = squeezer(solver).compile().unwrap();
    assert_eq!(
        model.redundant.len(),
        9,
        "three planar loops of 3-D revolute joints: 3 redundant equations each, got {:?}",
        model.redundant
    );
    assert_eq!(model.dof(), 1);
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    let summary = run(&model, &mut data, &mut rec, None).unwrap();
    let t_last = *rec.time.last().unwrap();
    assert!((t_last - T_END).abs() < 1e-12, "last sample at {t_last}");
    let last = |n: &str| *rec.series(n).last().unwrap();
    let first = |n: &str| rec.series(n)[0];
    let q = std::array::from_fn(|k| Q0[k] + last(&format!("{}.angle", JOINTS[k])));
    // joint rates: ω_z of body j minus ω_z of body i (world z = every joint axis)
    let wz = |b: &str| {
        if b == "ground" {
            0.0
        } else {
            last(&format!("{b}.wz"))
        }
    };
    let v = std::array::from_fn(|k| {
        let (bi, bj) = JOINT_BODIES[k];
        wz(bj) - wz(bi)
    });
    // at rest, the crank's CG acceleration is purely tangential: ra·β̈ along (−sin β, cos β)
    let (ax, ay) = (first("K1.ax"), first("K1.ay"));
    let beta_dd0 = (-ax * Q0[0].sin() + ay * Q0[0].cos()) / RA;
    // at rest, K2's CG acceleration is ẑ × (β̈·P + (β̈ + Θ̈)·(CG2 − P)), P the crank pin
    let perp = |(x, y): (f64, f64)| (-y, x);
    let pin = (RR * Q0[0].cos(), RR * Q0[0].sin());
    let r = (first("K2.x") - pin.0, first("K2.y") - pin.1);
    let (zp, zr) = (perp(pin), perp(r));
    let a2 = (
        first("K2.ax") - beta_dd0 * zp.0,
        first("K2.ay") - beta_dd0 * zp.1,
    );
    let theta_dd0 = (a2.0 * zr.0 + a2.1 * zr.1) / (r.0 * r.0 + r.1 * r.1) - beta_dd0;
    let lambda0 = std::array::from_fn(|k| {
        first(&format!(
            "{}.{}",
            ["E3", "E4", "E6"][k / 2],
            ["Fx", "Fy"][k % 2]
        ))
    });
    Solution {
        q,
        v,
        beta_dd0,
        theta_dd0,
        lambda0,
        summary,
    }
}

#[test]
fn andrews_squeezing_mechanism_matches_the_test_set_reference() {
    let steps = [8e-6, 4e-6, 2e-6];
    let sols: Vec<Solution> = steps.iter().map(|&h| solve(tight(h))).collect();

    // consistent initial values (h-independent)
    let s0 = &sols[0];
    let rel = (s0.beta_dd0 - BETA_DD0).abs() / BETA_DD0;
    let rel_th = (s0.theta_dd0 - THETA_DD0).abs() / THETA_DD0.abs();
    eprintln!(
        "t = 0: beta'' = {:.10} (ref {BETA_DD0:.10}, rel {rel:.1e}), Theta'' = {:.10} \
         (ref {THETA_DD0:.10}, rel {rel_th:.1e}); E-joint forces {:?}",
        s0.beta_dd0, s0.theta_dd0, s0.lambda0
    );
    assert!(rel < 1e-7, "initial beta'' {}", s0.beta_dd0);
    assert!(rel_th < 1e-7, "initial Theta'' {}", s0.theta_dd0);
    for k in 0..6 {
        let want = if k < 2 { LAMBDA0[k] } else { 0.0 };
        assert!(
            (s0.lambda0[k] - want).abs() < 1e-6,
            "initial lambda[{k}] = {} (ref {want})",
            s0.lambda0[k]
        );
    }

    // errors at t = 0.03
    let err: Vec<[f64; 7]> = sols
        .iter()
        .map(|s| std::array::from_fn(|k| s.q[k] - Q_REF[k]))
        .collect();
    for (s, h) in sols.iter().zip(&steps) {
        eprintln!(
            "h = {h:.0e} s: {} steps, {} Newton iterations, {:.2} s",
            s.summary.steps, s.summary.newton_iterations, s.summary.wall_seconds
        );
        assert_eq!(s.summary.rejected_steps, 0);
    }
    eprintln!(
        "{:>8} {:>22} {:>11} {:>11} {:>11} {:>7} {:>7} {:>11}",
        "angle", "reference [rad]", "err 8us", "err 4us", "err 2us", "p1", "p2", "err extrap"
    );
    let n = steps.len();
    for k in 0..7 {
        let p1 = (err[0][k] / err[1][k]).abs().log2();
        let p2 = (err[1][k] / err[2][k]).abs().log2();
        let extrap = sols[n - 1].q[k] + (sols[n - 1].q[k] - sols[n - 2].q[k]) / 3.0 - Q_REF[k];
        eprintln!(
            "{:>8} {:>22.16e} {:>11.3e} {:>11.3e} {:>11.3e} {p1:>7.3} {p2:>7.3} {extrap:>11.3e}",
            NAMES[k], Q_REF[k], err[0][k], err[1][k], err[2][k]
        );
        assert!(
            (1.9..=2.1).contains(&p1) && (1.9..=2.1).contains(&p2),
            "{}: observed orders {p1:.3}, {p2:.3} (second order expected)",
            NAMES[k]
        );
        assert!(
            err[n - 1][k].abs() <= 1e-5,
            "{}: error {:.3e} rad at h = {:e} s",
            NAMES[k],
            err[n - 1][k],
            steps[n - 1]
        );
        assert!(
            extrap.abs() <= 1e-8,
            "{}: extrapolated error {extrap:.3e} rad",
            NAMES[k]
        );
    }
}

/// The default settings, only the step, the end time and the output interval set.
fn default_at(h: f64) -> SolverSpec {
    SolverSpec {
        step: h,
        t_end: T_END,
        output_interval: Some(1e-3),
        ..Default::default()
    }
}

#[test]
fn andrews_at_4_microseconds_with_default_settings_reaches_the_integration_accuracy() {
    // Default settings (ρ∞ = 0.8, the `scaled` Newton test, reused matrix) at h = 8 and 4 µs.
    // With the previous absolute test (‖δq‖∞ ≤ 10⁻⁸) the 4 µs run was off by 1.1·10⁻⁴
    // (relative, largest angle) and 1.3·10⁻² in the rates: 30× the integration error.
    let s8 = solve(default_at(8e-6));
    let s4 = solve(default_at(4e-6));
    // the discrete solution at 4 µs: a matrix factorised at every step (quadratic Newton)
    let sf = solve(SolverSpec {
        reuse_jacobian: false,
        ..default_at(4e-6)
    });
    eprintln!(
        "{:>8} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "", "q err 4us", "step-halv.", "q reuse-fresh", "v err 4us", "step-halv.", "v reuse-fresh"
    );
    for k in 0..7 {
        // second order: error at h ≈ (x(2h) − x(h))/3
        let (eq, rq) = (s4.q[k] - Q_REF[k], (s8.q[k] - s4.q[k]) / 3.0);
        let (ev, rv) = (s4.v[k] - V_REF[k], (s8.v[k] - s4.v[k]) / 3.0);
        let (dq, dv) = (s4.q[k] - sf.q[k], s4.v[k] - sf.v[k]);
        eprintln!(
            "{:>8} {eq:>11.3e} {rq:>11.3e} {dq:>11.3e} {ev:>11.3e} {rv:>11.3e} {dv:>11.3e}",
            NAMES[k]
        );
        // the error against the published reference is the integration error (step-halving
        // estimate within 5 %, or 10⁻⁸ rad and 10⁻⁵ rad/s for the smallest errors)
        assert!(
            (eq - rq).abs() <= 0.05 * rq.abs() + 1e-8,
            "{}: error {eq:.3e} rad vs step-halving {rq:.3e} rad",
            NAMES[k]
        );
        assert!(
            (ev - rv).abs() <= 0.05 * rv.abs() + 1e-5,
            "{}: rate error {ev:.3e} rad/s vs step-halving {rv:.3e} rad/s",
            NAMES[k]
        );
        // and the reused matrix changes the result by less than 1 % of that error
        assert!(
            dq.abs() <= 0.01 * rq.abs() + 1e-9,
            "{}: reuse changes q by {dq:.2e}",
            NAMES[k]
        );
        assert!(
            dv.abs() <= 0.01 * rv.abs() + 1e-6,
            "{}: reuse changes v by {dv:.2e}",
            NAMES[k]
        );
    }
    eprintln!(
        "Newton iterations at 4 µs: {} (reused matrix, {} factorisations), {} (fresh matrix)",
        s4.summary.newton_iterations, s4.summary.factorizations, sf.summary.newton_iterations
    );
}
