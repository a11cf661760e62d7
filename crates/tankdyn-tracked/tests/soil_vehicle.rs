//! Issue 17: the full multibody T-72 standing and driving on soft soil (dry sand of the
//! shipped table, Wong via DATA.md §6): sinkage and motion resistance reported beside Wong's
//! uniform-pressure closed forms for one track.

mod common;

use tankdyn_core::MemoryRecorder;
use tankdyn_mbd::SeriesExt;
use tankdyn_terrain::soil::wong;
use tankdyn_terrain::{Course, SoilMap};
use tankdyn_tracked::run::RunOptions;
use tankdyn_tracked::{BuildOptions, Drive, TimeTable, TrackedParams, build};

fn mean_tail(rec: &MemoryRecorder, name: &str, t_from: f64) -> f64 {
    let c = rec.series(name);
    let idx: Vec<usize> = (0..rec.time.len())
        .filter(|&i| rec.time[i] >= t_from)
        .collect();
    idx.iter().map(|&i| c[i]).sum::<f64>() / idx.len() as f64
}

#[test]
fn t72_stands_and_drives_on_dry_sand() {
    let v = common::t72();
    let table = tankdyn_spec::builtin_soils();
    let soil = table.soil("dry_sand").unwrap();
    let mut course = Course::flat(80.0).unwrap();
    course.soil = SoilMap::uniform("dry_sand", soil);
    let speed = 2.0;
    let teeth = TrackedParams::default().sprocket_teeth as f64;
    let r_p = v.track.pitch / (2.0 * (std::f64::consts::PI / teeth).sin());
    let t0 = std::time::Instant::now();
    let mut tm = build(
        &v,
        &course,
        BuildOptions {
            start_x: 10.0,
            settle_time: 3.0,
            drive: Drive::SprocketSpeed(TimeTable::smooth_ramp(speed / r_p, 0.8)),
            ..Default::default()
        },
    )
    .unwrap();
    tm.settle(false).unwrap();
    let rest = tm.outputs();
    let weight = tm.total_mass * tankdyn_core::STANDARD_GRAVITY;
    let mut rec = MemoryRecorder::default();
    let rep = tm.run(3.0, &mut rec, RunOptions::default()).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    // Wong's uniform-pressure track: b 0.58 m, the contact length of the file's wheel base
    let b = v.track.width;
    let l = 4.28;
    let z0 = wong::sinkage(&soil, b, 0.5 * weight / (b * l));
    let rc = wong::compaction_resistance(&soil, b, z0);
    let m = &rest.mobility;
    eprintln!(
        "at rest: sinkage L {:.1} (max {:.1}) R {:.1} (max {:.1}) mm; soil carries {:.1} of {:.1} kN; Wong uniform z0 {:.1} mm",
        1e3 * m[0].sinkage,
        1e3 * m[0].max_sinkage,
        1e3 * m[1].sinkage,
        1e3 * m[1].max_sinkage,
        1e-3 * rest.ground_force.iter().sum::<f64>(),
        1e-3 * weight,
        1e3 * z0
    );
    let tail = 2.0;
    for p in ["L", "R"] {
        eprintln!(
            "driving at {speed} m/s (t > {tail} s): {p} sinkage {:.1} mm (max {:.1}), motion resistance {:.2} kN (Wong R_c {:.2} kN), thrust {:.2} kN, slip {:.4}",
            1e3 * mean_tail(&rec, &format!("{p}.sinkage"), tail),
            1e3 * mean_tail(&rec, &format!("{p}.max_sinkage"), tail),
            1e-3 * mean_tail(&rec, &format!("{p}.motion_resistance"), tail),
            1e-3 * rc,
            1e-3 * mean_tail(&rec, &format!("{p}.thrust"), tail),
            mean_tail(&rec, &format!("{p}.slip"), tail),
        );
    }
    eprintln!(
        "hull speed {:.3} m/s, drawbar pull {:.2} kN, {rep:?}, wall {wall:.1} s",
        mean_tail(&rec, "hull.speed", tail),
        1e-3 * mean_tail(&rec, "mobility.drawbar_pull", tail),
    );
    // the soil carries the vehicle at rest
    let carried = rest.ground_force.iter().sum::<f64>();
    assert!(
        (carried - weight).abs() < 0.01 * weight,
        "{carried} vs {weight}"
    );
}
