use std::time::Instant;
use tankdyn_spec::builtin::{self, BuiltinResolver};
use tankdyn_spec::load_vehicle;
use tankdyn_tracked::*;

fn main() {
    let v = load_vehicle(
        "builtin:t72.toml",
        builtin::text("t72").unwrap(),
        &BuiltinResolver,
        &[],
    )
    .unwrap()
    .spec;
    let course = tankdyn_terrain::Course::flat(100.0).unwrap();
    let args: Vec<String> = std::env::args().collect();
    let rig = args.iter().any(|a| a == "rig");
    let one = args.iter().any(|a| a == "one");
    let t = Instant::now();
    let mut opt = BuildOptions {
        rig,
        settle_time: args
            .iter()
            .find_map(|a| a.strip_prefix("t=").map(|x| x.parse().unwrap()))
            .unwrap_or(0.5),
        ..Default::default()
    };
    if one {
        opt.sides = vec![Side::Left];
    }
    let mut tm = build(&v, &course, opt).unwrap();
    println!(
        "built in {:.2} s: {} bodies, {} contacts, dof {}, redundant {}, mass {:.0} kg (spec {:.0})",
        t.elapsed().as_secs_f64(),
        tm.model.n_bodies(),
        tm.model.contacts.len(),
        tm.model.dof(),
        tm.model.redundant.len(),
        tm.total_mass,
        v.total_mass()
    );
    for s in &tm.sides {
        println!(
            "{:?}: idler offset {:.3} m, path {:.3} m, expected tension {:.0} N, span pins {:?}",
            s.side, s.idler_offset, s.path.length, s.expected_tension, s.idler_span_pins
        );
    }
    let o = tm.outputs();
    println!("t=0 outputs: {:?}", o.wheel_loads);
    let r = tm.settle(args.iter().any(|a| a == "polish"));
    println!("settle: {r:?}");
    if args.iter().any(|a| a == "history") {
        // span tensions and the crank balance every 0.25 s after settling
        let [pa, pb] = tm.sides[0].idler_span_pins;
        let dt: f64 = args
            .iter()
            .find_map(|a| a.strip_prefix("dt=").map(|x| x.parse().unwrap()))
            .unwrap_or(0.25);
        let n = (4.0 / dt).round() as usize;
        for _ in 0..n {
            let mut rec = tankdyn_core::MemoryRecorder::default();
            tm.run(dt, &mut rec, tankdyn_tracked::run::RunOptions::default())
                .unwrap();
            let t = tm.tensions(0);
            if args.iter().any(|a| a == "pins") {
                let line: Vec<String> = t.iter().map(|x| format!("{:.1}", x / 1e3)).collect();
                let zs: Vec<String> = tm.sides[0]
                    .shoes
                    .iter()
                    .map(|&b| format!("{:.0}", 1e3 * (tm.data.position(b).z - tm.origin.z)))
                    .collect();
                println!(
                    "pins [kN]: {}\nshoe z [mm]: {}",
                    line.join(" "),
                    zs.join(" ")
                );
            }
            let f = tm.model.force_id("L_tensioner").unwrap();
            let a = tankdyn_mbd::force_quantities(&tm.model, &tm.data, f);
            println!(
                "t {:.2} s: span {:.0} / {:.0} N, crank balance {:.0} N, crank angle {:.6} rad, rate {:.2e} rad/s",
                tm.data.time,
                t[pa],
                t[pb],
                tm.tension_from_crank_balance(0),
                a[0],
                a[1]
            );
        }
    }
    if let (Some(el), Some(turret), Some(gun)) = (
        tm.elevation,
        tm.model.body_id("turret"),
        tm.model.body_id("gun"),
    ) {
        let rel = tm.data.rotation(turret).transpose() * tm.data.rotation(gun);
        println!(
            "gun sink {:.5e} rad (static {:.5e} rad), gun rate rel. {:.2e} rad/s",
            rel[(0, 2)].atan2(rel[(0, 0)]),
            el.static_deflection(),
            (tm.data.angular_velocity(gun) - tm.data.angular_velocity(turret)).norm()
        );
    }
    let o = tm.outputs();
    println!(
        "wheel loads {:?}\nground {:?} weight {:.0}\nidler {:?} sprocket {:?} rollers {:?}",
        o.wheel_loads,
        o.ground_force,
        tm.total_mass * 9.80665,
        o.idler_load,
        o.sprocket_load,
        o.roller_loads
    );
    let k = 0;
    let tn = &o.tension[k];
    println!(
        "tension: span pins {:?} -> {:.0} {:.0}; min {:.0} max {:.0}",
        tm.sides[k].idler_span_pins,
        tn[tm.sides[k].idler_span_pins[0]],
        tn[tm.sides[k].idler_span_pins[1]],
        tn.iter().cloned().fold(f64::INFINITY, f64::min),
        tn.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    );
    println!(
        "hull z {:.4} pitch {:.5} x {:.5} speed {:.2e}",
        o.hull_z, o.pitch, o.hull_x, o.speed
    );
    if let Some(f) = tm.model.force_id("L_tensioner") {
        let a = tankdyn_mbd::force_quantities(&tm.model, &tm.data, f)[0];
        println!(
            "tensioner angle {a:.5} rad, crank balance tension {:.0} N",
            tm.tension_from_tensioner(0, a)
        );
    }
    println!("totals {:?}", tm.data.totals);
    let sm = &tm.sides[0];
    {
        use tankdyn_mbd::math::V3;
        let cf = tm.contact_forces();
        let ic = tm.data.position(sm.idler);
        let cc = tm.data.position(sm.crank);
        let pivot = cc - (ic - cc);
        let mut fsum = V3::zeros();
        for (info, f) in &cf {
            if info.side == Side::Left && info.partner == Partner::Idler {
                fsum -= *f;
            }
        }
        let r = ic - pivot;
        let m_track = r.z * fsum.x - r.x * fsum.z;
        let f = tm.model.force_id("L_tensioner").unwrap();
        let a = tankdyn_mbd::force_quantities(&tm.model, &tm.data, f)[0];
        let [t0, kt, _] = sm.tensioner;
        println!(
            "idler force {fsum:?}; track moment {m_track:.0}, spring {:.0}, crank balance T {:.0}",
            t0 - kt * a,
            tm.tension_from_crank_balance(0)
        );
        let [pi, po] = sm.idler_span_pins;
        let u = tm.data.rotation(sm.shoes[po]) * V3::x() - tm.data.rotation(sm.shoes[pi]) * V3::x();
        println!(
            "crank euler theta {:.5}, force angle {a:.5}",
            tm.data.euler_zyx(sm.crank)[1]
        );
        println!(
            "|F|/|u| = {:.0}; F dir {:?}, u {:?}",
            fsum.norm() / u.norm(),
            fsum.normalize(),
            u.normalize()
        );
    }
    let c = tm.data.position(sm.sprocket);
    for (k, &sh) in sm.shoes.iter().enumerate() {
        let p = tm
            .data
            .point(sh, &tankdyn_mbd::math::V3::new(0.5 * tm.pitch, 0.0, 0.0));
        let d = p - c;
        let r = d.x.hypot(d.z);
        if (r - sm.pitch_radius).abs() < 0.1 {
            println!(
                "shoe {k}: r {r:.4} (rp {:.4}) ang {:.2} deg",
                sm.pitch_radius,
                d.z.atan2(d.x).to_degrees()
            );
        }
        if k < 3 {
            let p0 = tm.model.bodies[sh.idx()].x0;
            println!("shoe {k} x0 {p0:?} now {:?}", tm.data.position(sh));
        }
    }
}
