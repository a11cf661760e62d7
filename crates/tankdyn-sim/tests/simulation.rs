//! The stepping interface of every model kind: snapshot → 100 steps → restore → the same 100
//! steps gives the same outputs bit for bit (ride with the armament; the multibody T-72 with
//! its ground-friction anchors), a run through `Simulation::run` equals the results folder of
//! `ride::execute`, and a caller sets the armament's inputs between steps.

use tankdyn_core::MemoryRecorder;
use tankdyn_sim::progress::{NoProgress, Stop};
use tankdyn_sim::{Simulation, files, prepare};

fn sim(scenario: &str, sets: &[&str]) -> Simulation {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    prepare(&files::scenario(Some(scenario), &sets).unwrap()).unwrap()
}

/// Steps `n` output intervals and returns every sample's values.
fn steps(s: &mut Simulation, n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| {
            s.step().unwrap();
            s.values().to_vec()
        })
        .collect()
}

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

/// A snapshot restores into a simulation prepared from the same scenario (another instance
/// included) and is refused, as bad input, by one prepared with other overrides or from
/// another scenario of the same layout (the same channels and state sizes).
#[test]
fn a_snapshot_restores_only_into_a_simulation_of_the_same_scenario() {
    let mut a = sim("t72_stab_class_d_on", &["duration=3"]);
    a.step_to(0.5).unwrap();
    let snap = a.snapshot();
    let mut same = sim("t72_stab_class_d_on", &["duration=3"]);
    same.restore(&snap).unwrap();
    assert_eq!(same.time(), snap.time());
    for other in [
        sim("t72_stab_class_d_on", &["duration=3", "speed.kmh=30"]),
        sim(
            "t72_stab_class_d_on",
            &["duration=3", "vehicle.hull.mass=40000"],
        ),
        sim("t72_stab_class_d_off", &["duration=3"]),
    ] {
        let mut other = other;
        assert_eq!(other.outputs().len(), a.outputs().len(), "same layout");
        let e = other.restore(&snap).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
        assert!(e.to_string().contains("another scenario"), "{e}");
    }
}

#[test]
fn ride_with_the_armament_restores_bit_for_bit() {
    let mut s = sim("t72_stab_class_d_on", &["duration=3"]);
    assert!(s.outputs().iter().any(|c| c.name == "gun_elev_error_mrad"));
    s.step_to(1.0).unwrap();
    let snap = s.snapshot();
    let first = steps(&mut s, 100);
    // The run moved on: the gun and the hull are not standing still.
    let gun = s
        .outputs()
        .iter()
        .position(|c| c.name == "gun_elevation")
        .unwrap();
    assert_ne!(first[0][gun], first[99][gun]);
    s.restore(&snap).unwrap();
    assert_eq!(s.time(), snap.time());
    let second = steps(&mut s, 100);
    assert_eq!(bits(&first), bits(&second));
    // The stabilisation summary is part of the state: equal after both passes.
    let e1 = s.armament_summary().unwrap().gun_elev_error_mrad.rms;
    s.restore(&snap).unwrap();
    let _ = steps(&mut s, 100);
    assert_eq!(
        e1.to_bits(),
        s.armament_summary()
            .unwrap()
            .gun_elev_error_mrad
            .rms
            .to_bits()
    );
}

#[test]
fn the_multibody_t72_restores_bit_for_bit_friction_anchors_included() {
    let mut s = sim(
        "t72_mb_class_d_20kmh",
        &[
            "duration=1.0",
            "output_rate=1000",
            "multibody.settle_time=0.3",
            "multibody.drive.ramp=0.2",
        ],
    );
    s.step_to(0.3).unwrap();
    // Shoes stand on the ground in static friction: their stick anchors are per-run state.
    let tm = s.multibody().unwrap();
    let anchored = (0..tm.model.contacts.len())
        .filter(|&ci| tm.data.contact_history(ci).iter().any(|v| *v != 0.0))
        .count();
    assert!(anchored > 10, "{anchored} contacts with a stick anchor");
    let snap = s.snapshot();
    let first = steps(&mut s, 100);
    let x = s.outputs().iter().position(|c| c.name == "hull.x").unwrap();
    assert!(first[99][x] != first[0][x], "the vehicle moves");
    s.restore(&snap).unwrap();
    let second = steps(&mut s, 100);
    assert_eq!(bits(&first), bits(&second));
}

#[test]
fn run_equals_the_results_folder_of_execute() {
    let sc = files::scenario(Some("t72_stab_class_d_on"), &["duration=2".into()]).unwrap();
    let out = std::env::temp_dir().join("tankdyn_sim_simulation_run");
    let _ = std::fs::remove_dir_all(&out);
    let o = tankdyn_sim::ride::execute(&sc, &out, &mut NoProgress, &Stop::new(), &[]).unwrap();
    assert!(o.error.is_none());
    let mut s = prepare(&sc).unwrap();
    let mut rec = MemoryRecorder::default();
    s.run(&mut rec, &mut NoProgress, &Stop::new()).unwrap();
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), s.outputs().len() + 1);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), rec.time.len());
    for (j, c) in s.outputs().iter().enumerate() {
        let col = rec.column(&c.name).unwrap();
        for (i, r) in rows.iter().enumerate() {
            // The CSV prints the shortest text that reads back as the same f64.
            assert_eq!(
                r[j + 1].to_bits(),
                col[i].to_bits(),
                "{} at row {i}",
                c.name
            );
        }
    }
}

#[test]
fn inputs_are_declared_and_set_between_steps() {
    // The built-in stabiliser: the gunner's reference rates are inputs, the drive commands
    // are refused (they belong to an outside controller).
    let mut s = sim("t72_stab_class_d_on", &["duration=1"]);
    let names: Vec<&str> = s.inputs().iter().map(|c| c.name.as_str()).collect();
    assert!(names.contains(&"reference_elevation_rate"), "{names:?}");
    assert!(
        s.set_input("gun_valve_command", 0.1)
            .unwrap_err()
            .is_bad_input()
    );
    assert!(
        s.set_input("no_such_input", 1.0)
            .unwrap_err()
            .is_bad_input()
    );
    // A gunner's elevation rate of 10 mrad/s raises the gun by about 5 mrad in 0.5 s.
    let snap = s.snapshot();
    s.step_to(0.5).unwrap();
    let held = s.value("gun_elevation").unwrap();
    s.restore(&snap).unwrap();
    s.set_input("reference_elevation_rate", 0.01).unwrap();
    s.step_to(0.5).unwrap();
    let raised = s.value("gun_elevation").unwrap() - held;
    assert!((raised - 0.005).abs() < 0.002, "raised by {raised} rad");
    // Under external control a constant spool command moves the gun away from where an
    // idle command leaves it.
    let mut s = sim(
        "t72_stab_class_d_on",
        &["duration=1", "armament.control=\"external\""],
    );
    let snap = s.snapshot();
    s.step_to(0.3).unwrap();
    let idle = s.value("gun_elevation").unwrap();
    s.restore(&snap).unwrap();
    s.set_input("gun_valve_command", 0.05).unwrap();
    s.step_to(0.3).unwrap();
    let driven = s.value("gun_elevation").unwrap();
    assert!(driven - idle > 1e-3, "{idle} -> {driven}");
}

#[test]
fn a_stop_request_ends_a_run_with_its_samples() {
    let mut s = sim("t72_class_d_20kmh", &["duration=5"]);
    let stop = Stop::new();
    stop.request();
    let mut rec = MemoryRecorder::default();
    let e = s.run(&mut rec, &mut NoProgress, &stop).unwrap_err();
    assert_eq!(e.kind(), tankdyn_sim::ErrorKind::Interrupted);
    assert!(!rec.time.is_empty() && rec.time.len() < 10);
}

#[test]
fn a_mechanism_file_is_a_simulation_with_the_samples_of_mbd_run() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/mbd/pendulum.toml");
    let out = std::env::temp_dir().join("tankdyn_sim_simulation_mechanism");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let model = tankdyn_sim::mechanism::load(&file).unwrap();
    let o = tankdyn_sim::mechanism::execute(
        &model,
        &file,
        tankdyn_sim::mechanism::Analysis::Dynamics,
        &out,
        &Stop::new(),
    )
    .unwrap();
    assert!(o.error.is_none());
    let mut s = tankdyn_sim::prepare_mechanism(&file).unwrap();
    assert_eq!(s.kind(), "mechanism");
    let mut rec = MemoryRecorder::default();
    s.run(&mut rec, &mut NoProgress, &Stop::new()).unwrap();
    assert!(s.finished());
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), rec.time.len());
    for (j, c) in s.outputs().iter().enumerate() {
        let col = rec.column(&c.name).unwrap();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(
                r[j + 1].to_bits(),
                col[i].to_bits(),
                "{} at row {i}",
                c.name
            );
        }
    }
    // Snapshot → 100 steps → restore → the same 100 steps.
    let mut s = tankdyn_sim::prepare_mechanism(&file).unwrap();
    s.step_to(1.0).unwrap();
    let snap = s.snapshot();
    let first = steps(&mut s, 100);
    s.restore(&snap).unwrap();
    assert_eq!(bits(&first), bits(&steps(&mut s, 100)));
}
