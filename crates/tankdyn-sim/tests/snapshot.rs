//! Snapshot → 100 steps → restore → the same 100 steps gives bit-identical outputs (issue 10):
//! the ride model with the armament (stabiliser on, class D course), the hull alone, and the
//! multibody T-72 with its ground-friction anchors.

mod common;

use common::{Ride, bits, steps};

#[test]
fn ride_and_armament_snapshot_100_steps_restore_gives_the_same_100_steps() {
    let sc = Ride::load("t72_stab_class_d_on", &["duration=5"]);
    assert!(sc.arm().run.stabiliser, "the stabiliser is on");
    for with_armament in [false, true] {
        let new = || {
            if with_armament {
                sc.stepper()
            } else {
                sc.hull_alone()
            }
        };
        let mut c = new();
        // 1.5 s in: the hull is moving on the road, the joints have stuck and slipped.
        steps(&mut c, 1500);
        let snap = c.snapshot();
        let at_snapshot = c.sample().to_vec();
        let first = steps(&mut c, 100);
        // On past the snapshot, then back.
        steps(&mut c, 700);
        c.restore(&snap).unwrap();
        assert_eq!(bits(c.sample()), bits(&at_snapshot));
        assert_eq!(c.intervals(), 1500);
        let again = steps(&mut c, 100);
        assert_eq!(bits(&first), bits(&again), "armament: {with_armament}");
        // A fresh run put to the snapshot continues the same way.
        let mut fresh = new();
        fresh.restore(&snap).unwrap();
        assert_eq!(bits(&first), bits(&steps(&mut fresh, 100)));
        // The 100 steps are not trivially equal: the run moves.
        let w = c.sample().len();
        assert_ne!(bits(&first[..w]), bits(&first[99 * w..]));
        if with_armament {
            // The running error statistics came back too: as in a run stepped straight on.
            let mut straight = new();
            steps(&mut straight, 1600);
            let (a, b) = (
                c.armament_summary().unwrap(),
                straight.armament_summary().unwrap(),
            );
            assert_eq!(a.gun_elev_error_mrad.samples, b.gun_elev_error_mrad.samples);
            assert_eq!(
                a.muzzle_elev_error_mrad.rms.to_bits(),
                b.muzzle_elev_error_mrad.rms.to_bits()
            );
            assert_eq!(bits(c.sample()), bits(straight.sample()));
        }
    }
    // A snapshot of the hull alone does not fit the coupled run.
    let alone = sc.hull_alone().snapshot();
    assert!(sc.stepper().restore(&alone).is_err());
}

/// The multibody T-72 (2 × 98 shoes) on the class D road at 20 km/h, settled and rolled for
/// 0.5 s into the drive's start, so that the shoes on the ground hold friction stick anchors
/// (per-run contact history in the engine's run state) that move from step to step.
#[test]
fn multibody_t72_snapshot_100_steps_restore_gives_the_same_100_steps() {
    use tankdyn_tracked::{Partner, TrackedModel};
    let sc = tankdyn_sim::files::scenario(Some("t72_mb_class_d_20kmh"), &[]).unwrap();
    let s = tankdyn_sim::multibody::setup(&sc).unwrap();
    let build = || tankdyn_tracked::build(&sc.vehicle.spec, &s.course, s.build.clone()).unwrap();
    let mut tm = build();
    tm.settle(false).unwrap();
    let x0 = tm.data.position(tm.hull).x;
    while tm.data.time < s.build.settle_time + 0.5 {
        tm.step().unwrap();
    }
    let rolled = tm.data.position(tm.hull).x - x0;
    assert!(rolled > 0.02, "the hull rolled {rolled} m");

    // The ground contacts' history: anchors (3 slots per ground point, NaN while none).
    let ground: Vec<usize> = tm
        .contacts
        .iter()
        .enumerate()
        .filter(|(_, c)| c.partner == Partner::Ground)
        .map(|(i, _)| i)
        .collect();
    let history = |tm: &TrackedModel| -> Vec<f64> {
        ground
            .iter()
            .flat_map(|&i| tm.data.contact_history(i).iter().copied())
            .collect()
    };
    let h_snap = history(&tm);
    let anchored = h_snap
        .iter()
        .filter(|v| v.is_finite() && **v != 0.0)
        .count();
    eprintln!(
        "rolled {rolled:.4} m; {anchored} of {} anchor coordinates of {} ground contacts set",
        h_snap.len(),
        ground.len()
    );
    assert!(
        anchored >= 3 * 10,
        "only {anchored} non-zero anchor coordinates: the friction history is trivial"
    );

    // 100 steps: every output channel and every body's position and velocity after each.
    let hundred = |tm: &mut TrackedModel| -> Vec<u64> {
        let mut all = Vec::new();
        let mut out = Vec::new();
        for _ in 0..100 {
            tm.step().unwrap();
            tm.output(&mut out);
            all.extend(out.iter().map(|v| v.to_bits()));
            all.extend(tm.data.x.iter().flat_map(|p| p.iter().map(|v| v.to_bits())));
            all.extend(tm.data.vel.iter().map(|v| v.to_bits()));
        }
        all
    };
    let snap = tm.snapshot();
    let first = hundred(&mut tm);
    let h_after = history(&tm);
    assert_ne!(
        bits(&h_snap),
        bits(&h_after),
        "the anchors moved during the 100 steps"
    );
    // On past the snapshot, then back.
    hundred(&mut tm);
    tm.restore(&snap);
    assert_eq!(bits(&history(&tm)), bits(&h_snap));
    assert_eq!(
        first,
        hundred(&mut tm),
        "the same 100 steps after the restore"
    );
    assert_eq!(bits(&history(&tm)), bits(&h_after));

    // A second model built from the same files, put to the snapshot, continues the same way:
    // nothing of the run stays behind in the (immutable) model.
    let mut other = build();
    other.restore(&snap);
    assert_eq!(first, hundred(&mut other));

    // Without the anchors the steps differ: they are part of the state that matters.
    let mut forgetful = build();
    forgetful.restore(&snap);
    for &i in &ground {
        forgetful.data.contact_history_mut(i).fill(f64::NAN);
    }
    assert_ne!(first, hundred(&mut forgetful));
}

#[test]
fn a_tracked_run_can_move_to_another_thread() {
    fn send_static<T: Send + 'static>() {}
    send_static::<tankdyn_tracked::TrackedModel>();
    send_static::<tankdyn_tracked::TrackedState>();
}

/// A recorder's stop request ends a multibody run there (it used to go on to the end of the
/// duration without recording).
#[test]
fn a_recorder_stop_ends_a_multibody_run() {
    struct StopAfter(usize);
    impl tankdyn_core::Recorder for StopAfter {
        fn begin(&mut self, _: &[tankdyn_core::Channel]) {}
        fn record(&mut self, _t: f64, _v: &[f64]) -> std::ops::ControlFlow<()> {
            self.0 -= 1;
            if self.0 == 0 {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        }
    }
    let sc = tankdyn_sim::files::scenario(Some("t72_mb_class_d_20kmh"), &[]).unwrap();
    let s = tankdyn_sim::multibody::setup(&sc).unwrap();
    let mut tm = tankdyn_tracked::build(&sc.vehicle.spec, &s.course, s.build.clone()).unwrap();
    let opts = tankdyn_tracked::run::RunOptions {
        output_interval: 0.005,
        ..Default::default()
    };
    let r = tm.run(10.0, &mut StopAfter(3), opts).unwrap();
    assert!(r.stopped_by_recorder);
    // Stopped at the third sample, t = 0.01 s, not at 10 s.
    assert!(
        (tm.data.time - 0.01).abs() < 1e-9,
        "stopped at t = {} s",
        tm.data.time
    );
    assert_eq!(r.steps as f64, (0.01 / tm.params.step).round());
}
