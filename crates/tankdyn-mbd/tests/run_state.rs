//! Run state where it belongs (issue 10 item 2, issue 11 item 1): contact history in the
//! run's `Data`, snapshots by `Data::clone` (restore by `clone_from`, without allocating),
//! two runs of one shared `Model`, and the run-time state guard.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tankdyn_mbd::math::V3;
use tankdyn_mbd::*;

// ---- a counting allocator: counts the allocations of the thread that set `COUNTING` (the
// other tests of this binary run on other threads at the same time and allocate)
struct Counting;
thread_local! {
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
fn counting() -> bool {
    COUNTING.try_with(|c| c.get()).unwrap_or(false)
}
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { std::alloc::System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { std::alloc::System.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// Elastic stick-slip friction of a point of body b on the ground plane z = 0 (a test element
/// with history, like the track's ground contact): the anchor (x, y) on the ground is the
/// history; the tangential force is −k·(p − anchor), limited to `limit`, and the anchor is
/// dragged along when the spring is beyond the limit (committed after each step).
#[derive(Debug)]
struct StickPoint {
    body: BodyId,
    k: f64,
    limit: f64,
}

impl ContactElement for StickPoint {
    fn name(&self) -> &str {
        "stick"
    }
    fn bodies(&self) -> [BodyId; 2] {
        [GROUND, self.body]
    }
    fn history_len(&self) -> usize {
        2
    }
    fn init_history(&self, h: &mut [f64]) {
        h.fill(0.0);
    }
    fn evaluate(
        &self,
        _t: f64,
        _a: &BodyState,
        b: &BodyState,
        h: &[f64],
        out: &mut Vec<ContactForce>,
    ) {
        let d = V3::new(b.x.x - h[0], b.x.y - h[1], 0.0);
        let mut f = -d * self.k;
        if f.norm() > self.limit {
            f *= self.limit / f.norm();
        }
        for n in [V3::x(), V3::y()] {
            out.push(ContactForce {
                point: b.x,
                force: n * f.dot(&n),
                normal: n,
                stiffness: if f.norm() < self.limit { self.k } else { 0.0 },
                damping: 0.0,
                potential: 0.0,
                dissipation: 0.0,
            });
        }
    }
    fn commit(&self, _t: f64, _a: &BodyState, b: &BodyState, h: &mut [f64]) {
        let d = V3::new(b.x.x - h[0], b.x.y - h[1], 0.0);
        let lim = self.limit / self.k;
        if d.norm() > lim {
            let a = V3::new(b.x.x, b.x.y, 0.0) - d * (lim / d.norm());
            h[0] = a.x;
            h[1] = a.y;
        }
    }
}

/// A 10 kg block on a prismatic-free plane (z held by a sphere contact), shaken along x by a
/// sine force that makes the stick friction slip back and forth: the trajectory depends on
/// the committed anchor.
fn shaken_block() -> Model {
    let mut s = MechanismSpec::new("shaken block")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 1.0,
            ..Default::default()
        })
        .gravity([0.0, 0.0, -9.81])
        .body(BodySpec::new("block", 10.0, [0.1; 3]).at([0.0, 0.0, 0.099]))
        .force(ForceSpec::Force {
            name: "shaker".into(),
            body: "block".into(),
            point: None,
            direction: [1.0, 0.3, 0.0],
            frame: LoadFrame::World,
            magnitude: FunctionSpec::Sine {
                amplitude: 150.0,
                frequency: 3.0,
                phase: 0.0,
                offset: 0.0,
            },
        });
    s.contacts.push(Arc::new(SpherePlane {
        name: "floor".into(),
        plane_body: GROUND,
        plane_point: V3::zeros(),
        plane_normal: V3::z(),
        sphere_body: BodyId(0),
        centre: V3::zeros(),
        law: PenaltyLaw {
            stiffness: 1e6,
            damping: 2e3,
            exponent: 1.0,
            base_distance: 0.1,
            damping_ramp: 0.0,
        },
    }));
    s.contacts.push(Arc::new(StickPoint {
        body: BodyId(0),
        k: 2e4,
        limit: 60.0,
    }));
    s.compile().unwrap()
}

fn step_and_sample(model: &Model, d: &mut Data, n: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for _ in 0..n {
        let st = step(model, d, None).unwrap();
        sample(model, d, &st, &mut buf);
        let mut row = buf.clone();
        row.extend_from_slice(d.contact_history(1));
        out.push(row);
    }
    out
}

fn assert_send_sync<T: Send + Sync>() {}
fn assert_send_clone<T: Send + Clone + 'static>() {}

#[test]
fn model_is_shareable_and_data_is_a_snapshot() {
    assert_send_sync::<Model>();
    assert_send_clone::<Data>();
}

#[test]
fn snapshot_restore_repeats_the_steps_bit_identically_with_the_history() {
    let model = shaken_block();
    let mut d = Data::new(&model);
    assert_eq!(d.contact_history(0).len(), 0);
    assert_eq!(d.contact_history(1), &[0.0, 0.0]);
    step_and_sample(&model, &mut d, 200);
    let snap = d.clone();
    let a = step_and_sample(&model, &mut d, 100);
    // the anchor moved during those steps (the history matters)
    let moved = (d.contact_history(1)[0] - snap.contact_history(1)[0]).abs();
    assert!(moved > 1e-4, "anchor moved by {moved} m");
    // restore into the stepped run (no allocation) and repeat
    COUNTING.with(|c| c.set(true));
    ALLOCS.store(0, Ordering::SeqCst);
    d.clone_from(&snap);
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        ALLOCS.load(Ordering::SeqCst),
        0,
        "Data::clone_from allocated"
    );
    let b = step_and_sample(&model, &mut d, 100);
    assert_eq!(a, b, "restored run differs");
    // a fresh clone (no factorisation of its own yet) repeats them too
    let mut c = snap.clone();
    assert_eq!(step_and_sample(&model, &mut c, 100), a);
    // without the history the same state gives a different trajectory: the test can fail
    let mut e = snap.clone();
    e.contact_history_mut(1).copy_from_slice(&[0.0, 0.0]);
    let diff = step_and_sample(&model, &mut e, 100);
    assert_ne!(diff, a, "the history had no effect");
}

#[test]
fn two_runs_of_one_shared_model_do_not_interfere() {
    let model = Arc::new(shaken_block());
    let mut one = Data::new(&model);
    let mut two = Data::new(&model);
    // two different starting states: run two for 50 steps first
    step_and_sample(&model, &mut two, 50);
    let mut sep_one = Data::new(&model);
    let mut sep_two = two.clone();
    let (mut a1, mut a2) = (Vec::new(), Vec::new());
    for _ in 0..30 {
        a1.extend(step_and_sample(&model, &mut one, 5));
        a2.extend(step_and_sample(&model, &mut two, 5));
    }
    assert_eq!(a1, step_and_sample(&model, &mut sep_one, 150));
    assert_eq!(a2, step_and_sample(&model, &mut sep_two, 150));
    // and from another thread, on the same Arc
    let m2 = model.clone();
    let mut t = Data::new(&model);
    let h = std::thread::spawn(move || step_and_sample(&m2, &mut t, 150));
    assert_eq!(h.join().unwrap(), a1);
}

#[test]
fn state_guard_stops_a_run_naming_the_body_and_quantity() {
    // a 1 kg body pushed by 1.5·10⁷ N: 1.5·10³ m/s after the first step of 0.1 ms, beyond the
    // 10³ m/s bound
    let spec = MechanismSpec::new("rocket")
        .solver(SolverSpec {
            step: 1e-4,
            t_end: 1.0,
            ..Default::default()
        })
        .gravity([0.0; 3])
        .body(BodySpec::new("ballast", 5.0, [0.1; 3]))
        .body(BodySpec::new("rocket", 1.0, [0.1; 3]).at([1.0, 0.0, 0.0]))
        .force(ForceSpec::Force {
            name: "thrust".into(),
            body: "rocket".into(),
            point: None,
            direction: [1.0, 0.0, 0.0],
            frame: LoadFrame::World,
            magnitude: FunctionSpec::Constant(1.5e7),
        });
    let model = spec.compile().unwrap();
    let mut d = Data::new(&model);
    let mut rec = MemoryRecorder::default();
    let e = run(&model, &mut d, &mut rec, None).unwrap_err();
    eprintln!("{e}");
    assert!(!e.is_bad_input());
    let MbdError::Diverged(div) = &e else {
        panic!("{e}")
    };
    assert_eq!(div.element, "rocket");
    assert_eq!(div.quantity, "speed");
    assert!((div.value - 1.5e3).abs() < 1e-6 * 1.5e3, "{div:?}");
    // v = F/m·t: the bound is passed in the first step
    assert!((div.time - 1e-4).abs() < 1e-9, "{div:?}");
    assert!(e.to_string().contains("rocket"), "{e}");
    // the bounds belong to the run: raised, the same run goes on
    let mut d = Data::new(&model);
    d.bounds.speed = 1e12;
    for _ in 0..10 {
        step(&model, &mut d, None).unwrap();
    }
    // a non-finite value is caught whatever the bounds
    d.bounds = StateBounds {
        position: f64::INFINITY,
        speed: f64::INFINITY,
        angular_speed: f64::INFINITY,
    };
    assert!(d.check_state(&model).is_ok());
    d.vel[3] = f64::NAN; // ballast's ω_x
    let e = d.check_state(&model).unwrap_err();
    let MbdError::Diverged(div) = &e else {
        panic!("{e}")
    };
    assert_eq!(
        (div.element.as_str(), div.quantity.as_str()),
        ("ballast", "angular speed"),
        "{e}"
    );
    assert!(e.to_string().contains("non-finite"), "{e}");
}

/// A contact that counts its commits into slot `me` of a shared history group (and keeps
/// the group's slot 0 as the largest time committed by any member).
#[derive(Debug)]
struct GroupMember {
    me: usize,
}

impl ContactElement for GroupMember {
    fn name(&self) -> &str {
        "member"
    }
    fn bodies(&self) -> [BodyId; 2] {
        [GROUND, BodyId(0)]
    }
    fn history_len(&self) -> usize {
        3
    }
    fn history_group(&self) -> Option<u64> {
        Some(7)
    }
    fn init_history(&self, h: &mut [f64]) {
        h.fill(0.0);
        h[2] = -1.0;
    }
    fn evaluate(
        &self,
        _t: f64,
        _a: &BodyState,
        _b: &BodyState,
        h: &[f64],
        _o: &mut Vec<ContactForce>,
    ) {
        assert_eq!(h.len(), 3);
    }
    fn commit(&self, t: f64, _a: &BodyState, _b: &BodyState, h: &mut [f64]) {
        h[self.me] += 1.0;
        h[2] = h[2].max(t);
    }
}

#[test]
fn members_of_a_history_group_share_one_slice_and_snapshots_copy_it() {
    let mut s = MechanismSpec::new("group")
        .solver(SolverSpec {
            step: 1e-3,
            t_end: 1.0,
            ..Default::default()
        })
        .body(BodySpec::new("block", 1.0, [0.1; 3]));
    s.contacts.push(Arc::new(GroupMember { me: 0 }));
    s.contacts.push(Arc::new(GroupMember { me: 1 }));
    let model = s.compile().unwrap();
    let mut d = Data::new(&model);
    assert_eq!(d.contact_history(0), &[0.0, 0.0, -1.0], "initialised once");
    for _ in 0..5 {
        step(&model, &mut d, None).unwrap();
    }
    // both members wrote into the same three slots
    assert_eq!(d.contact_history(0), d.contact_history(1));
    assert_eq!(&d.contact_history(0)[..2], &[5.0, 5.0]);
    assert!((d.contact_history(0)[2] - 5e-3).abs() < 1e-12);
    let snap = d.clone();
    step(&model, &mut d, None).unwrap();
    assert_eq!(&d.contact_history(1)[..2], &[6.0, 6.0]);
    d.clone_from(&snap);
    assert_eq!(&d.contact_history(1)[..2], &[5.0, 5.0]);
}
