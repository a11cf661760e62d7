//! The shipped ride-model scenarios give the same samples as before the ride model and the
//! armament became steppers, and the two ways of running them agree bit for bit:
//!
//! * `tankdyn_sim::ride::simulate` into a recorder (what `tankdyn run` does), and
//! * the `RideStepper` stepped one output interval at a time.
//!
//! The fingerprints (FNV-1a over the bits of the time and of every hull and armament value of
//! every sample, the 53 channels that existed before the gyro channels were appended) were
//! computed on the code before the change (commit 238b0bc, with that version's borrowing
//! constructors and the same scenario set-up) and checked there against `tankdyn run`: the
//! printed RMS errors equal the ones in its `summary.json` to the last digit, and the first 54
//! CSV columns written after the change equal those written before (sha256) for all ten
//! scenarios.

mod common;

use common::{Fnv, RIDE_SCENARIOS, Ride, bits, index};
use tankdyn_core::MemoryRecorder;
use tankdyn_sim::ride::simulate;

/// (scenario, fingerprint of the samples, RMS gun elevation error [mrad] of the summary).
const BEFORE: [(&str, u64, f64); 10] = [
    (
        "t72_class_d_20kmh",
        0xa183b5e8da09a1ee,
        5.533053373799546e-1,
    ),
    ("t72_platform", 0x129c1c9512df1941, 1.1066221327127451e-1),
    ("t72_half_round", 0x7e00815b5552bb48, 6.475952832579787e-1),
    ("t72_sine_roll", 0x70c7630121d86bc4, 2.4540397444663332e-2),
    (
        "t72_stab_class_d_on",
        0x3a570d5f74a0294b,
        5.566862378679529e-1,
    ),
    (
        "t72_stab_class_d_off",
        0xf75c2997daedd4a2,
        7.923005275228458e0,
    ),
    (
        "t72_stab_class_d_ff",
        0xc2e50b3c416c52f3,
        1.1733228378840295e-1,
    ),
    (
        "t72_stab_platform",
        0xb1120e2a00410a53,
        1.1070831138779301e-1,
    ),
    ("t72_stab_slew", 0x26242027bda36020, 5.208476812652318e-1),
    ("t72_stab_ratio", 0x78e2e49c8b7e4939, 4.634343544504364e-1),
];

/// Fingerprint of the stabilisation-ratio points of `t72_stab_ratio` before the change.
const RATIO_BEFORE: u64 = 0x8cb6daebc4871ef7;

#[test]
fn shipped_scenarios_give_the_samples_of_before() {
    assert_eq!(BEFORE.map(|b| b.0), RIDE_SCENARIOS);
    for (name, before, rms_before) in BEFORE {
        let sc = Ride::load(name, &[]);

        // simulate, into memory.
        let mut rec = MemoryRecorder::default();
        let (report, summary) = simulate(&sc.setup, sc.armament.as_ref(), &mut rec);
        let report = report.unwrap();
        assert!(!report.stopped_by_recorder);
        let rms = summary
            .expect("the T-72 runs its armament")
            .gun_elev_error_mrad
            .rms;
        let w = rec.channels.len();

        // The stepper, one interval at a time.
        let mut c = sc.stepper();
        assert_eq!(c.channels(), rec.channels);
        // The hull channels and the armament channels that existed before the gyro channels
        // were added (the width the fingerprints cover).
        let keep = w - 8;
        assert_eq!(keep, 53);
        let mut f = Fnv::default();
        for (k, t) in rec.time.iter().enumerate() {
            if k > 0 {
                let ts = c.step().unwrap();
                assert_eq!(ts.to_bits(), t.to_bits(), "{name}: time of sample {k}");
            }
            let row = &rec.data[k * w..(k + 1) * w];
            assert_eq!(
                bits(row),
                bits(c.sample()),
                "{name}: sample {k} differs between simulate and the stepper"
            );
            f.push(*t);
            for v in &row[..keep] {
                f.push(*v);
            }
        }
        assert_eq!(c.intervals(), c.run_intervals());
        assert_eq!(report.samples, c.report().samples);
        let stepper_summary = c.armament_summary().unwrap();
        assert_eq!(
            stepper_summary.gun_elev_error_mrad.rms.to_bits(),
            rms.to_bits()
        );
        assert_eq!(
            f.0, before,
            "{name}: the samples differ from those before the change"
        );
        assert_eq!(rms, rms_before, "{name}: RMS gun elevation error");

        let (m, run) = (&sc.arm().model, &sc.arm().run);
        if let Some(r) = &run.ratio {
            let pts = tankdyn_armament::stabilisation_ratio(m, run, r).unwrap();
            let mut f = Fnv::default();
            for p in &pts {
                for v in [
                    p.frequency,
                    p.disturbance_mrad,
                    p.error_mrad,
                    p.muzzle_error_mrad,
                    p.ratio,
                ] {
                    f.push(v);
                }
            }
            assert_eq!(f.0, RATIO_BEFORE, "{name}: stabilisation ratio");
        }
    }
}

/// The armament is driven one-way by the hull: the ride channels of the T-72 on the class D
/// road are the same, bit for bit, with and without the armament (what
/// `--set armament.enabled=false` relies on), and the armament really ran.
#[test]
fn the_armament_does_not_change_the_hull() {
    let sc = Ride::load("t72_stab_class_d_on", &["duration=3"]);
    let (mut alone, mut both) = (sc.hull_alone(), sc.stepper());
    let n = alone.channels().len();
    assert_eq!(&both.channels()[..n], alone.channels());
    assert_eq!(both.channels().len(), n + tankdyn_armament::CHANNELS.len());
    let e = index(&both, "gun_elev_error_mrad");
    let mut moved = false;
    for _ in 0..alone.run_intervals() {
        alone.step().unwrap();
        both.step().unwrap();
        assert_eq!(bits(alone.sample()), bits(&both.sample()[..n]));
        moved |= both.sample()[e].abs() > 1e-3;
    }
    assert!(moved, "the armament ran");
    assert!(alone.armament_summary().is_none() && alone.inputs().is_empty());
}
