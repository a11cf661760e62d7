//! Track-like closed chains: a ring of links pinned by revolute joints (redundant closure must
//! not stop the solver — the known double-pin-track failure), and a ring of links joined by
//! stiff bushings lying on the ground through penalty contacts that switch on.

use std::f64::consts::PI;
use std::sync::Arc;
use tankdyn_mbd::*;

/// Regular polygon of n links in the x-z plane, radius r, joints about y at the vertices.
fn ring(n: usize, r: f64, z0: f64) -> (MechanismSpec, Vec<[f64; 3]>) {
    let p: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let th = 2.0 * PI * k as f64 / n as f64 - PI / 2.0;
            [r * th.cos(), 0.0, z0 + r * th.sin()]
        })
        .collect();
    let mut s = MechanismSpec::new("ring");
    let l = 2.0 * r * (PI / n as f64).sin();
    for k in 0..n {
        let (a, b) = (p[k], p[(k + 1) % n]);
        let c = [(a[0] + b[0]) / 2.0, 0.0, (a[2] + b[2]) / 2.0];
        let yaw_pitch = -(b[2] - a[2]).atan2(b[0] - a[0]); // rotation about y aligning x with the link
        s.add_body(
            BodySpec::new(
                format!("shoe{k}"),
                18.0,
                [0.2, 0.04 + 18.0 * l * l / 12.0, 0.25],
            )
            .at(c)
            .euler_zyx([0.0, yaw_pitch, 0.0]),
        );
    }
    (s, p)
}

/// A ring of n links pinned by revolute joints, hung from its middle vertex, run for `t_end`.
fn pinned_ring(n: usize, t_end: f64, linear_solver: LinearSolver) -> MechanismSpec {
    let (mut s, p) = ring(n, 1.0, 0.0);
    s.solver = SolverSpec {
        step: 1e-3,
        t_end,
        rho_inf: 0.8,
        output_interval: Some(0.01),
        linear_solver,
        ..Default::default()
    };
    for k in 0..n {
        let prev = (k + n - 1) % n;
        s.add_joint(JointSpec::revolute(
            format!("pin{k}"),
            format!("shoe{prev}"),
            format!("shoe{k}"),
            p[k],
            [0.0, 1.0, 0.0],
        ));
    }
    // hang the ring from its top vertex
    s.add_joint(JointSpec::revolute(
        "hanger",
        "ground",
        format!("shoe{}", n / 2),
        p[n / 2],
        [0.0, 1.0, 0.0],
    ));
    s
}

#[test]
fn pinned_ring_of_revolute_links_runs_with_redundant_closure() {
    let model = pinned_ring(40, 1.0, LinearSolver::Auto).compile().unwrap();
    eprintln!(
        "ring: {} redundant: {:?}",
        model.redundant.len(),
        model.redundant
    );
    assert_eq!(
        model.redundant.len(),
        3,
        "a planar loop of spatial revolutes has 3 redundant equations"
    );
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    let sum = run(&model, &mut data, &mut rec, None).unwrap();
    let res = rec
        .series("solver.constraint_residual")
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    let ke = rec
        .series("energy.kinetic")
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    eprintln!("ring: {sum:?}, max |Φ| = {res:.1e}, KE_max = {ke:.1} J");
    assert_eq!(sum.rejected_steps, 0);
    assert!(res < 1e-7);
    assert!(ke > 10.0, "the ring must collapse under gravity");
}

#[test]
fn bushing_ring_settles_on_the_ground_through_switching_contacts() {
    let n = 60;
    let (k_b, c_b) = (5e7, 5e4);
    // flat ring in the x-y plane at 0.11 m (contact spheres of 0.1 m under each link centre)
    let r = 2.0;
    let p: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let th = 2.0 * PI * k as f64 / n as f64;
            [r * th.cos(), r * th.sin(), 0.11]
        })
        .collect();
    let mut s = MechanismSpec::new("track ring").solver(SolverSpec {
        step: 1e-3,
        t_end: 0.5,
        rho_inf: 0.8,
        output_interval: Some(0.01),
        ..Default::default()
    });
    let law = PenaltyLaw {
        stiffness: 1e8,
        damping: 2e4,
        exponent: 1.5,
        base_distance: 0.1,
        damping_ramp: 0.0,
    };
    for k in 0..n {
        let (a, b) = (p[k], p[(k + 1) % n]);
        let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, 0.11];
        let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
        s.add_body(
            BodySpec::new(format!("shoe{k}"), 18.0, [0.22, 0.04, 0.25])
                .at(c)
                .euler_zyx([yaw, 0.0, 0.0]),
        );
        s.contacts.push(Arc::new(SpherePlane {
            name: format!("ground{k}"),
            plane_body: GROUND,
            plane_point: [0.0; 3].into(),
            plane_normal: [0.0, 0.0, 1.0].into(),
            sphere_body: BodyId(k as u32),
            centre: [0.0; 3].into(),
            law,
        }));
    }
    for k in 0..n {
        let prev = (k + n - 1) % n;
        s.add_force(ForceSpec::bushing(
            format!("pin{k}"),
            format!("shoe{prev}"),
            format!("shoe{k}"),
            p[k],
            [k_b, k_b, k_b, 1e5, 1e5, 0.0],
            [c_b, c_b, c_b, 50.0, 50.0, 5.0],
        ));
    }
    let model = s.compile().unwrap();
    let mut data = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    let sum = run(&model, &mut data, &mut rec, None).unwrap();
    let z: Vec<f64> = (0..n).map(|k| data.position(BodyId(k as u32)).z).collect();
    let w = 18.0 * tankdyn_core::STANDARD_GRAVITY;
    let zr = 0.1 - (w / law.stiffness).powf(1.0 / law.exponent);
    let dz = z.iter().map(|v| (v - zr).abs()).fold(0.0, f64::max);
    eprintln!("track ring: {sum:?}; max |z − z_rest| = {dz:.1e} m");
    assert!(dz < 1e-5, "rest height error {dz}");
    assert!(sum.newton_iterations as f64 / (sum.steps as f64) < 6.0);
}

/// The engine's block LU (`LinearSolver::Block`: no pivoting across nodes, a joint's
/// multipliers after one of its bodies) against faer's LU with partial pivoting on a
/// constrained closed loop (40 revolute pins, 3 redundant equations removed): the same steps
/// and Newton iterations, and the ring's links at the same place within 10⁻⁹ m after 0.5 s
/// of collapse under gravity (the two LUs differ by round-off only).
#[test]
fn block_lu_moves_the_pinned_ring_as_faer_does() {
    let mut finals = Vec::new();
    for ls in [LinearSolver::Supernodal, LinearSolver::Block] {
        let model = pinned_ring(40, 0.5, ls).compile().unwrap();
        let mut data = Data::new(&model);
        let mut rec = MemoryRecorder::default();
        let sum = run(&model, &mut data, &mut rec, None).unwrap();
        let x: Vec<_> = (0..40).map(|k| data.position(BodyId(k))).collect();
        finals.push((sum.steps, sum.newton_iterations, sum.rejected_steps, x));
    }
    let (a, b) = (&finals[0], &finals[1]);
    assert_eq!((a.0, a.2), (b.0, b.2), "steps and rejected steps");
    assert!(
        (a.1 as i64 - b.1 as i64).abs() <= 2,
        "Newton iterations {} (faer) vs {} (block)",
        a.1,
        b.1
    );
    let dx =
        a.3.iter()
            .zip(&b.3)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
    let moved = a.3.iter().map(|p| p.z.abs()).fold(0.0, f64::max);
    eprintln!(
        "block vs faer: largest position difference {dx:.1e} m (links moved to |z| {moved:.2} m)"
    );
    assert!(moved > 0.1, "the ring must have collapsed");
    assert!(dx < 1e-9, "block LU moved the ring differently: {dx:e} m");
}
