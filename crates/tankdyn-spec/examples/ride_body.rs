//! The ride body of a built-in vehicle (hull, turret, gun and the running gear's and track's
//! equivalent masses, `VehicleSpec::ride_shares`), its ride model's modes, and for `--fit HZ`
//! the road-arm length that puts the bounce mode at HZ (bisection, every station's arm).
//!
//! cargo run --release -p tankdyn-spec --example ride_body -- [--vehicle t72] [--fit 1.51]

use tankdyn_spec::builtin::{self, BuiltinResolver};
use tankdyn_spec::{VehicleSpec, load_vehicle};

fn bounce(v: &VehicleSpec) -> f64 {
    let (p, _) = v.ride3();
    tankdyn_ride::RideModel::new(p)
        .unwrap()
        .modes()
        .iter()
        .find(|m| m.dominant == tankdyn_ride::Motion::Bounce)
        .unwrap()
        .undamped_hz
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let arg = |k: &str| {
        a.iter()
            .position(|x| x == k)
            .and_then(|i| a.get(i + 1))
            .cloned()
    };
    let name = arg("--vehicle").unwrap_or_else(|| "t72".into());
    let mut v = load_vehicle(
        &format!("builtin:{name}.toml"),
        builtin::text(&name).unwrap(),
        &BuiltinResolver,
        &[],
    )
    .unwrap()
    .spec;
    let (m0, cg0, j0) = v.sprung_body();
    let (m, cg, j) = v.ride_body();
    println!(
        "sprung body (hull, turret, gun): {m0:.1} kg, CG {cg0:.7?} m, J_yy {:.0} J_xx {:.0} kg·m²",
        j0[1][1], j0[0][0]
    );
    let mut by: std::collections::BTreeMap<String, (f64, f64)> = Default::default();
    for s in v.ride_shares() {
        let key = s.part[2..]
            .split(" L")
            .next()
            .unwrap()
            .split(" R")
            .next()
            .unwrap()
            .trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ')
            .to_string();
        let e = by.entry(key).or_default();
        e.0 += s.mass;
        e.1 += s.mass * s.fraction;
    }
    for (k, (mass, eq)) in &by {
        println!(
            "  {k:32} mass {mass:8.1} kg  equivalent {eq:8.1} kg ({:.1} % of the sprung mass)",
            100.0 * eq / m0
        );
    }
    println!(
        "ride body: {m:.1} kg (+{:.1} %), CG {cg:.7?} m, J_yy {:.0} J_xx {:.0} kg·m²",
        100.0 * (m / m0 - 1.0),
        j[1][1],
        j[0][0]
    );
    let (p, loads) = v.ride3();
    let rm = tankdyn_ride::RideModel::new(p.clone()).unwrap();
    for md in rm.modes() {
        println!(
            "  ride model {:?} {:.4} Hz (ζ {:.3})",
            md.dominant, md.undamped_hz, md.damping_ratio
        );
    }
    println!(
        "  Σk {:.4e} N/m, loads {:.0?} N",
        p.wheels.iter().map(|w| w.k).sum::<f64>(),
        loads
    );
    if let Some(f) = arg("--fit").map(|s| s.parse::<f64>().unwrap()) {
        let set = |v: &mut VehicleSpec, r: f64| {
            for st in &mut v.suspension.stations {
                if let Some(a) = &mut st.arm {
                    a.length = r;
                }
            }
        };
        let (mut lo, mut hi) = (0.15, 0.6);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            set(&mut v, mid);
            if bounce(&v) > f { lo = mid } else { hi = mid }
        }
        set(&mut v, 0.5 * (lo + hi));
        println!(
            "arm length for a {f} Hz bounce: {:.5} m (bounce {:.5} Hz)",
            0.5 * (lo + hi),
            bounce(&v)
        );
        let rm = tankdyn_ride::RideModel::new(v.ride3().0).unwrap();
        for md in rm.modes() {
            println!(
                "  ride model {:?} {:.4} Hz (ζ {:.3})",
                md.dominant, md.undamped_hz, md.damping_ratio
            );
        }
    }
}
