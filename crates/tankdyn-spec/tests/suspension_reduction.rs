//! S1.4 and MODEL.md §2.3 checked by hand, not by the code under test: the torsion-bar law
//! T_k = π d⁴ G α/(32 L), the reduction of an arm spring to a vertical wheel rate
//! k = k_t/(R cos β)² − F tan β/(R cos β) — against a finite difference of the arm's geometry —
//! and the damper reductions c_r/(R cos β)², T_c = i² c' α̇.

use tankdyn_spec::builtin::{self, BuiltinResolver};
use tankdyn_spec::{
    DamperSpec, SpringSpec, StationSpec, TorsionBarSpec, load_vehicle, station_rates,
};

fn t72() -> tankdyn_spec::LoadedVehicle {
    load_vehicle(
        "builtin:t72.toml",
        builtin::text("t72").unwrap(),
        &BuiltinResolver,
        &[],
    )
    .unwrap()
}

#[test]
fn torsion_bar_rate_is_pi_d4_g_over_32_l() {
    // d = 20 mm, G = 80 GPa, L = 1 m: π·(0.02)⁴·8·10¹⁰/32 = π·1.6·10⁻⁷·8·10¹⁰/32 = 400 π.
    let bar = TorsionBarSpec {
        d: 0.02,
        g: 80.0e9,
        l: 1.0,
    };
    assert!((bar.rate() - 400.0 * std::f64::consts::PI).abs() < 1e-9);
    // Doubling d multiplies the rate by 16, doubling L halves it (the law's exponents).
    let thick = TorsionBarSpec { d: 0.04, ..bar };
    let long = TorsionBarSpec { l: 2.0, ..bar };
    assert!((thick.rate() / bar.rate() - 16.0).abs() < 1e-12);
    assert!((long.rate() / bar.rate() - 0.5).abs() < 1e-12);
    // The T-72 bar of t72_station.toml: d 54 mm, G 79 GPa, L 2.3 m:
    // π·0.054⁴·79·10⁹/(32·2.3) = π·8.503056·10⁻⁶·79·10⁹/73.6 = 28 673.07 N·m/rad.
    let v = t72();
    let b = v.spec.suspension.stations[0].spring.torsion_bar.unwrap();
    assert_eq!((b.d, b.g, b.l), (0.054, 79.0e9, 2.3));
    assert!(
        (b.rate() - 28_673.07).abs() < 0.01,
        "T-72 bar {} N·m/rad",
        b.rate()
    );
}

/// Vertical ground force [N] on the wheel of a trailing arm (pivot fixed, wheel R below and
/// behind it at angle β below horizontal) with a linear torsion spring, as a function of the
/// wheel's upward displacement u [m] from the static position at angle `beta_s`, where the
/// spring holds `f_s`. Pure geometry: sin β(u) = sin β_s − u/R, T = k_t·(β_free − β),
/// F = T/(R cos β).
fn arm_force(kt: f64, r: f64, beta_s: f64, f_s: f64, u: f64) -> f64 {
    let beta_free = beta_s + f_s * r * beta_s.cos() / kt;
    let beta = (beta_s.sin() - u / r).asin();
    kt * (beta_free - beta) / (r * beta.cos())
}

#[test]
fn arm_spring_reduces_to_the_vertical_wheel_rate_of_its_geometry() {
    let v = t72();
    let st = v.spec.suspension.stations[0].clone();
    let arm = st.arm.unwrap();
    let kt = st.spring.torsion_bar.unwrap().rate();
    // Hand values (R = 0.3169 m CALIBRATED, β = 0.35 rad, k_t = 28 673.07 N·m/rad):
    // R cos β = 0.3169·0.939373 = 0.297687 m, k_t/(R cos β)² = 28 673.07/0.0886177 =
    // 323 559 N/m; at F = 30 kN the lever's change under load takes
    // F tan β/(R cos β) = 30 000·0.365028/0.297687 = 36 786 N/m off: k = 286 773 N/m.
    // (R = 0.335 m before the ride body: 289 540 and 254 741 N/m.)
    let (k0, _) = station_rates(&st, 0.0);
    let (k30, _) = station_rates(&st, 30_000.0);
    assert!((k0 - 323_559.3).abs() < 1.0, "unloaded wheel rate {k0}");
    assert!((k30 - 286_772.8).abs() < 1.0, "wheel rate at 30 kN {k30}");
    // The same from the geometry: a central difference of F(u), for several loads and angles
    // (β < 0: the wheel above the pivot's horizontal — the geometric term changes sign).
    for beta in [0.35, 0.6, -0.2] {
        for f_s in [0.0, 20_000.0, 40_000.0] {
            let mut s = st.clone();
            s.arm = Some(tankdyn_spec::ArmSpec { angle: beta, ..arm });
            let (k, _) = station_rates(&s, f_s);
            let du = 1e-5;
            let k_fd = (arm_force(kt, arm.length, beta, f_s, du)
                - arm_force(kt, arm.length, beta, f_s, -du))
                / (2.0 * du);
            assert!((arm_force(kt, arm.length, beta, f_s, 0.0) - f_s).abs() < 1e-6 * (1.0 + f_s));
            assert!(
                (k - k_fd).abs() < 1e-6 * k_fd,
                "β {beta}, F {f_s}: station_rates {k} vs geometry {k_fd} N/m"
            );
        }
    }
    // The T-72's ride model carries these rates at its own static loads.
    let (ride, loads) = v.spec.ride3();
    for (w, f) in ride.wheels.iter().zip(&loads) {
        let k_hand =
            kt / (0.3169f64 * 0.35f64.cos()).powi(2) - f * 0.35f64.tan() / (0.3169 * 0.35f64.cos());
        assert!((w.k - k_hand).abs() < 1e-6 * k_hand, "{} vs {k_hand}", w.k);
    }
}

#[test]
fn dampers_reduce_to_the_wheel_by_the_lever_squared() {
    let v = t72();
    let st = v.spec.suspension.stations[0].clone();
    // The T-72's rotary vane damper 3000 N·m·s/rad: F = T/(R cos β), α̇ = u̇/(R cos β), so
    // c = 3000/0.297687² = 33 853.3 N·s/m (30 293.9 N·s/m with the former R = 0.335 m).
    let (_, c) = station_rates(&st, 25_000.0);
    assert!(
        (c - 33_853.29).abs() < 0.01,
        "rotary damper at the wheel {c}"
    );
    // S1.4's T_c = i² c' α̇ with c' = 1.2·10⁵ N·s/m, i = 0.25 m/rad: c_r = 7500 N·m·s/rad,
    // at the wheel 7500/0.297687² = 84 633.2 N·s/m; plus a rotary damping of the spring
    // element of 500 N·m·s/rad: 500/0.0886177 = 5 642.2 N·s/m.
    let s = StationSpec {
        damper: Some(DamperSpec {
            c_prime: Some(1.2e5),
            ratio: Some(0.25),
            ..Default::default()
        }),
        spring: SpringSpec {
            rotary_damping: Some(500.0),
            ..st.spring
        },
        ..st.clone()
    };
    let (_, c) = station_rates(&s, 25_000.0);
    assert!(
        (c - (84_633.23 + 5_642.22)).abs() < 0.05,
        "S1.4 damper + spring damping at the wheel {c}"
    );
    // A damper given at the wheel is taken as is; a station without one has none.
    let s = StationSpec {
        damper: Some(DamperSpec {
            wheel_rate: Some(12_345.0),
            ..Default::default()
        }),
        ..st.clone()
    };
    assert_eq!(station_rates(&s, 25_000.0).1, 12_345.0);
    let s = StationSpec { damper: None, ..st };
    assert_eq!(station_rates(&s, 25_000.0).1, 0.0);
}
