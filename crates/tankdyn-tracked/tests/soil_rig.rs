//! Issue 17, "What it must show", line 1: a rigid, uniformly loaded track on soil, driven at
//! imposed slips on the drawbar-pull rig (`tankdyn_tracked::drawbar`, the multibody engine
//! with the shoes' soil force), against Wong's closed forms (`tankdyn_terrain::soil::wong`):
//! sinkage within 2 %, compaction resistance within 5 %, drawbar pull within 5 %. Soils from
//! the shipped table (`soils/soils.toml`).

use tankdyn_terrain::soil::wong;
use tankdyn_tracked::drawbar::DrawbarRig;

fn check(name: &str, slips: &[f64]) {
    let table = tankdyn_spec::builtin_soils();
    let soil = table.soil(name).unwrap();
    let mut failures = Vec::new();
    eprintln!("{name}: slip, sinkage (sim / Wong) [mm], R_c [N], DP [kN], tractive efficiency");
    for &i in slips {
        let rig = DrawbarRig::t72_track(soil, i);
        let r = rig.run().unwrap();
        let (b, l, w) = (rig.width, rig.length, rig.load);
        let z0 = wong::sinkage(&soil, b, w / (b * l));
        let rc = wong::compaction_resistance(&soil, b, z0);
        let dp = wong::drawbar_pull(&soil, b, l, w, i);
        eprintln!(
            "  {i:.2}  {:.3} / {:.3}  {:.0} / {:.0}  {:.2} / {:.2}  {:.3}",
            1e3 * r.sinkage,
            1e3 * z0,
            r.compaction_resistance,
            rc,
            1e-3 * r.drawbar_pull,
            1e-3 * dp,
            r.tractive_efficiency
        );
        // the rig is steady: the soil carries the load, the drawbar the net traction
        assert!((r.vertical_load - w).abs() < 1e-3 * w, "{r:?}");
        assert!(
            (r.drawbar_pull - r.net_traction).abs() < 1e-3 * r.drawbar_pull.abs().max(rc),
            "{r:?}"
        );
        for (what, sim, cf, tol) in [
            ("sinkage", r.sinkage, z0, 0.02),
            ("compaction resistance", r.compaction_resistance, rc, 0.05),
            ("drawbar pull", r.drawbar_pull, dp, 0.05),
        ] {
            let err = (sim - cf) / cf;
            if err.abs() > tol {
                failures.push(format!(
                    "{name} at slip {i}: {what} {sim:.6e} vs Wong's {cf:.6e} ({:+.2} %, limit {} %)",
                    100.0 * err,
                    100.0 * tol
                ));
            }
        }
        // tractive efficiency DP·v/(F·v_t) = DP·(1 − i)/F with the measured thrust
        let te = r.drawbar_pull * (1.0 - i) / r.thrust;
        assert!((r.tractive_efficiency - te).abs() < 1e-3, "{r:?}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rigid_track_on_dry_sand_matches_wongs_closed_forms() {
    check("dry_sand", &[0.05, 0.1, 0.2, 0.4, 0.8]);
}

#[test]
fn rigid_track_on_lete_sand_matches_wongs_closed_forms() {
    check("lete_sand", &[0.1, 0.5]);
}

#[test]
fn rigid_track_on_clayey_soil_matches_wongs_closed_forms() {
    check("clayey_soil_38", &[0.2]);
}
