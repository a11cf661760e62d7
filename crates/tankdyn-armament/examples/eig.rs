//! Eigenvalues of the linearised stabiliser loop of the built-in T-72 (for tuning):
//! `cargo run --release -p tankdyn-armament --example eig -- [PATH=VALUE ...]` with paths
//! relative to the vehicle (`armament.stabiliser.elevation.rate_kp=10`).

use tankdyn_armament::{ArmamentModel, ArmamentRunSpec, ArmamentSpec, Control};

fn main() {
    let sets: Vec<String> = std::env::args().skip(1).collect();
    let v = tankdyn_spec::load_vehicle(
        "builtin:t72.toml",
        tankdyn_spec::builtin::text("t72").unwrap(),
        &tankdyn_spec::builtin::BuiltinResolver,
        &sets,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let s = &v.spec;
    let spec: ArmamentSpec = tankdyn_armament::parse(s.armament.as_ref().unwrap()).unwrap();
    let geometry = s.armament_geometry().unwrap();
    let m = ArmamentModel::new(spec, geometry).unwrap();
    println!(
        "J_T {:.0} J_SR i2 {:.0} J_G {:.0}",
        m.j_turret, m.j_drive, m.j_gun
    );
    for (name, lt, lg, ff) in [
        ("elevation only", true, false, false),
        ("azimuth only", false, true, false),
        ("both", false, false, false),
        ("both + ff", false, false, true),
    ] {
        let run = ArmamentRunSpec {
            feedforward: Some(ff),
            ..Default::default()
        };
        let mut c = Control::new(&m, &run);
        c.lock_turret = lt;
        c.lock_gun = lg;
        let mut ev = tankdyn_armament::eigenvalues(&m, &c).unwrap();
        ev.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("{name}:");
        for (re, im) in ev
            .iter()
            .filter(|z| {
                (z.0.abs() > 1e-9 || z.1.abs() > 1e-9)
                    && (z.1.abs() < 40.0 || z.1.abs() > 50.0)
                    && (z.1.abs() < 260.0 || z.1.abs() > 280.0)
            })
            .take(14)
        {
            let wn = (re * re + im * im).sqrt();
            println!(
                "  {re:>12.4} {im:>+12.4}i   f_n {:>8.3} Hz  zeta {:>7.3}",
                wn / std::f64::consts::TAU,
                -re / wn
            );
        }
    }
}
