//! Snapshot → 100 steps → restore → the same 100 steps gives bit-identical outputs (issue 10):
//! the ride model with the armament (stabiliser on, class D course) and the hull alone.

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
