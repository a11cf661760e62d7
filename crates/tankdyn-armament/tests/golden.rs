//! The shipped ride-model scenarios give the same samples as before the ride model and the
//! armament became steppers, and the two ways of running them agree bit for bit:
//!
//! * `simulate` with the `ArmamentRecorder` (what `tankdyn run` does), and
//! * `RideSim` stepped one output interval at a time with an `ArmamentStepper` following it.
//!
//! The fingerprints (FNV-1a over the bits of the time and of every hull and armament value of
//! every sample, the 53 channels that existed before the gyro channels were appended) were
//! computed with this test's setup on the code before the change (commit 238b0bc, the same
//! test with the borrowing constructors of that version) and checked there against
//! `tankdyn run`: the printed RMS errors equal the ones in its `summary.json` to the last
//! digit, and the first 54 CSV columns written after the change equal those written before
//! (sha256) for all ten scenarios.

mod common;

use common::{Coupled, Fnv, RIDE_SCENARIOS, Scenario};
use tankdyn_core::MemoryRecorder;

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
fn shipped_scenarios_give_the_samples_of_before_both_ways() {
    assert_eq!(BEFORE.map(|b| b.0), RIDE_SCENARIOS);
    for (name, before, rms_before) in BEFORE {
        let sc = Scenario::load(name, &[]);
        let (m, run) = sc.armament.clone().expect("the T-72 runs its armament");

        // simulate + ArmamentRecorder.
        let mut rec = MemoryRecorder::default();
        let mut wrap = tankdyn_armament::ArmamentRecorder::new(m.clone(), &run, &mut rec).unwrap();
        let report =
            tankdyn_ride::simulate(&sc.model, &mut sc.input(), &sc.opts, &mut wrap).unwrap();
        assert!(wrap.error.is_none());
        assert!(!report.stopped_by_recorder);
        let rms = wrap.summary().gun_elev_error_mrad.rms;
        let w = rec.channels.len();

        // The steppers, one interval at a time.
        let mut c = Coupled::new(&sc, None);
        assert_eq!(c.channels, rec.channels);
        let keep = c.original_width();
        assert_eq!(keep, 53);
        let mut f = Fnv::default();
        for (k, t) in rec.time.iter().enumerate() {
            if k > 0 {
                let ts = c.step().unwrap();
                assert_eq!(ts.to_bits(), t.to_bits(), "{name}: time of sample {k}");
            }
            let row = &rec.data[k * w..(k + 1) * w];
            assert!(
                row.iter()
                    .zip(&c.sample)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{name}: sample {k} differs between the recorder and the steppers"
            );
            f.push(*t);
            for v in &row[..keep] {
                f.push(*v);
            }
        }
        let stepper_summary = c.arm.as_ref().unwrap().summary();
        assert_eq!(
            stepper_summary.gun_elev_error_mrad.rms.to_bits(),
            rms.to_bits()
        );
        assert_eq!(
            f.0, before,
            "{name}: the samples differ from those before the change"
        );
        assert_eq!(rms, rms_before, "{name}: RMS gun elevation error");

        if let Some(r) = &run.ratio {
            let pts = tankdyn_armament::stabilisation_ratio(&m, &run, r).unwrap();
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
