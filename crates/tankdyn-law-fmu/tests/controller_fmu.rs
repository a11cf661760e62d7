//! A controller FMU inside tankdyn (`[armament.controller] fmu = "law.fmu"`): this crate's
//! FMU of the built-in law (the armament crate's `SampledLaw`, the vehicle's gains), loaded
//! at run time by tankdyn-sim through tankdyn-fmi, closes the stabiliser's loops on the S0.13
//! run and reproduces the built-in stabiliser's errors; the run equals the same law closed in
//! Rust through the command inputs bit for bit; bad FMUs are bad input naming the file and
//! the key; a failing doStep is a run failure that keeps the samples; a snapshot with the
//! controller's state repeats the run.

use std::path::{Path, PathBuf};

use tankdyn_armament::{AxisMeasured, SampledLaw};
use tankdyn_core::MemoryRecorder;
use tankdyn_law_fmu::{Setup, built_binary, model_description, pack};
use tankdyn_sim::progress::{NoProgress, Stop};
use tankdyn_sim::{SimError, Simulation, files, prepare};

const SCENARIO: &str = "t72_stab_class_d_on";

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tankdyn_law_fmu_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn binary() -> PathBuf {
    built_binary().expect(
        "libtankdyn_law_fmu.so is not next to the test executable: `cargo test` builds it with \
         this crate's library",
    )
}

/// The built-in law with the gains of the scenario's vehicle.
fn builtin_law(sets: &[String]) -> SampledLaw {
    let sc = files::scenario(Some(SCENARIO), sets).unwrap();
    let arm = tankdyn_sim::armament::armament_setup(&sc).unwrap().unwrap();
    SampledLaw::of(&arm.model)
}

/// A scenario file in `d`: the built-in S0.13 scenario with `[armament.controller] fmu =
/// "law.fmu"` (relative to the file), and the FMU `law.fmu` beside it made of `xml`, `bin`
/// and `setup`.
fn scenario_with_fmu(d: &Path, xml: &str, bin: Option<&Path>, setup: &Setup) -> String {
    pack(&d.join("law.fmu"), xml, bin, setup).unwrap();
    let text = files::SCENARIOS
        .iter()
        .find(|(n, _)| *n == SCENARIO)
        .unwrap()
        .1;
    let f = d.join("scenario.toml");
    std::fs::write(
        &f,
        format!("{text}\n[armament.controller]\nfmu = \"law.fmu\"\n"),
    )
    .unwrap();
    f.display().to_string()
}

fn external(extra: &[&str]) -> Vec<String> {
    let mut v = vec!["armament.control=external".to_string()];
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run_all(sim: &mut Simulation) -> MemoryRecorder {
    let mut rec = MemoryRecorder::default();
    sim.run(&mut rec, &mut NoProgress, &Stop::new()).unwrap();
    rec
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_builtin_law_as_a_controller_fmu_reproduces_the_builtin_stabiliser() {
    // The S0.13 run (60 s, class D road, 20 km/h, no feed-forward).
    let d = dir("good");
    let setup = Setup {
        law: builtin_law(&[]),
        fail_at: None,
    };
    let file = scenario_with_fmu(&d, &model_description(), Some(&binary()), &setup);

    let mut builtin = prepare(&files::scenario(Some(SCENARIO), &[]).unwrap()).unwrap();
    run_all(&mut builtin);
    let b = builtin.armament_summary().unwrap().clone();
    assert_eq!(b.control, tankdyn_armament::ControlMode::Builtin);
    assert!(!b.feedforward_elevation);

    let mut with_fmu = prepare(&files::scenario(Some(&file), &external(&[])).unwrap()).unwrap();
    // The commands belong to the FMU: refused from outside.
    let e = with_fmu.set_input("gun_valve_command", 0.1).unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("controller FMU"),
        "{e}"
    );
    let rec = run_all(&mut with_fmu);
    let f = with_fmu.armament_summary().unwrap().clone();
    assert_eq!(f.control, tankdyn_armament::ControlMode::External);
    assert_eq!(f.gun_elev_error_mrad.samples, b.gun_elev_error_mrad.samples);
    let rel_el = f.gun_elev_error_mrad.rms / b.gun_elev_error_mrad.rms - 1.0;
    let rel_az = f.gun_azim_error_mrad.rms / b.gun_azim_error_mrad.rms - 1.0;
    println!(
        "RMS gun elevation error: built-in {:.6} mrad, controller FMU {:.6} mrad ({:+.3} %); \
         azimuth: built-in {:.6} mrad, controller FMU {:.6} mrad ({:+.3} %)",
        b.gun_elev_error_mrad.rms,
        f.gun_elev_error_mrad.rms,
        100.0 * rel_el,
        b.gun_azim_error_mrad.rms,
        f.gun_azim_error_mrad.rms,
        100.0 * rel_az
    );
    assert!(
        rel_el.abs() < 0.01,
        "elevation RMS differs by {:.3} %",
        100.0 * rel_el
    );
    assert!(
        rel_az.abs() < 0.01,
        "azimuth RMS differs by {:.3} %",
        100.0 * rel_az
    );

    // The same law closed in Rust through the command inputs, fed by the same channels at
    // the same instants: the FMU run, bit for bit (the mapping by name is the one intended).
    let mut outside = prepare(&files::scenario(Some(SCENARIO), &external(&[])).unwrap()).unwrap();
    let names: Vec<String> = outside.outputs().iter().map(|c| c.name.clone()).collect();
    let ix = |n: &str| names.iter().position(|x| x == n).unwrap();
    let axis = |v: &[f64], r: &str, rr: &str, a: &str, g: &str| AxisMeasured {
        reference: v[ix(r)],
        reference_rate: v[ix(rr)],
        gyro_angle: v[ix(a)],
        gyro: v[ix(g)],
    };
    let mut law = setup.law;
    let dt = outside.interval();
    let n = names.len();
    let mut k = 0;
    loop {
        let v = outside.values().to_vec();
        assert_eq!(bits(&v), bits(&rec.data[k * n..(k + 1) * n]), "sample {k}");
        if outside.finished() {
            break;
        }
        let el = axis(
            &v,
            "reference_elevation",
            "reference_elevation_rate",
            "gun_gyro_angle",
            "gun_gyro",
        );
        let az = axis(
            &v,
            "reference_azimuth",
            "reference_azimuth_rate",
            "turret_gyro_angle",
            "turret_gyro",
        );
        let u = law.command(&el, &az, dt);
        outside.set_input("gun_valve_command", u[0]).unwrap();
        outside.set_input("turret_motor_command", u[1]).unwrap();
        outside.step().unwrap();
        k += 1;
    }
    assert_eq!(k + 1, rec.time.len());

    // Not two idle runs: without commands the gun error is many times the built-in one.
    let mut idle = prepare(&files::scenario(Some(SCENARIO), &external(&[])).unwrap()).unwrap();
    run_all(&mut idle);
    assert!(
        idle.armament_summary().unwrap().gun_elev_error_mrad.rms > 5.0 * b.gun_elev_error_mrad.rms
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_snapshot_carries_the_controller_fmus_state() {
    let d = dir("snap");
    let setup = Setup {
        law: builtin_law(&[]),
        fail_at: None,
    };
    let file = scenario_with_fmu(&d, &model_description(), Some(&binary()), &setup);
    let mut sim =
        prepare(&files::scenario(Some(&file), &external(&["duration=3"])).unwrap()).unwrap();
    sim.step_to(1.0).unwrap();
    let snap = sim.snapshot();
    let mut first = Vec::new();
    for _ in 0..500 {
        sim.step().unwrap();
        first.push(bits(sim.values()));
    }
    // Run on (the FMU's integrals move on), then back.
    sim.step_to(2.5).unwrap();
    sim.restore(&snap).unwrap();
    for (k, row) in first.iter().enumerate() {
        sim.step().unwrap();
        assert_eq!(&bits(sim.values()), row, "step {k} after the restore");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failing_do_step_is_a_run_failure_that_keeps_the_samples() {
    let d = dir("fail");
    let setup = Setup {
        law: builtin_law(&[]),
        fail_at: Some(0.5),
    };
    let file = scenario_with_fmu(&d, &model_description(), Some(&binary()), &setup);
    let mut sim =
        prepare(&files::scenario(Some(&file), &external(&["duration=2"])).unwrap()).unwrap();
    let mut rec = MemoryRecorder::default();
    let e = sim
        .run(&mut rec, &mut NoProgress, &Stop::new())
        .unwrap_err();
    let SimError::Run(f) = &e else {
        panic!("expected a run failure, got {e:?}");
    };
    assert!(!e.is_bad_input());
    let msg = e.to_string();
    assert!(
        msg.contains("fmi2DoStep returned fmi2Error")
            && msg.contains("this law fails from t = 0.5 s on")
            && msg.contains("law.fmu"),
        "{msg}"
    );
    assert_eq!(f.time, Some(0.5));
    // The samples before the failure are kept: 0 … 0.499 s at 1 kHz.
    assert_eq!(rec.time.len(), 500);
    assert!((rec.time[499] - 0.499).abs() < 1e-9);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_controller_fmus_are_bad_input_naming_the_file_and_the_key() {
    let d = dir("bad");
    let bin = binary();
    let setup = Setup {
        law: builtin_law(&[]),
        fail_at: None,
    };
    let good = model_description();
    let cases: Vec<(&str, String, Option<&Path>, &str)> = vec![
        (
            "FMI 3.0",
            good.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#),
            Some(&bin),
            "it is an FMI 3.0 FMU",
        ),
        (
            "FMI 1.0",
            good.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#),
            Some(&bin),
            "it is an FMI 1.0 FMU",
        ),
        (
            "model exchange only",
            good.replace("<CoSimulation ", "<ModelExchange "),
            Some(&bin),
            "model-exchange FMU only",
        ),
        (
            "a command missing",
            good.replace(r#"name="turret_motor_command""#, r#"name="turret_torque""#),
            Some(&bin),
            "the FMU has no output `turret_motor_command`",
        ),
        (
            "an input tankdyn does not measure",
            good.replace(r#"name="gun_gyro_angle""#, r#"name="gun_elevation""#),
            Some(&bin),
            "the FMU's input `gun_elevation` is not a signal the stabiliser measures",
        ),
        (
            "no binary",
            good.clone(),
            None,
            "has no binary for this platform: binaries/linux64/tankdyn_law.so is missing",
        ),
        (
            "another GUID",
            good.replace(
                tankdyn_law_fmu::GUID,
                "{00000000-0000-0000-0000-000000000000}",
            ),
            Some(&bin),
            "fmi2Instantiate refused to make an instance; the FMU logged: [fmi2Error logStatusError] fmi2Instantiate: GUID",
        ),
    ];
    for (what, xml, b, expect) in cases {
        let file = scenario_with_fmu(&d, &xml, b, &setup);
        let e = prepare(&files::scenario(Some(&file), &external(&[])).unwrap())
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"));
        let msg = e.to_string();
        assert!(e.is_bad_input(), "{what}: {msg}");
        assert!(
            msg.contains(&file) && msg.contains("armament.controller.fmu"),
            "{what}: the scenario file and the key are not named: {msg}"
        );
        assert!(
            msg.contains(&d.join("law.fmu").display().to_string()),
            "{what}: {msg}"
        );
        assert!(msg.contains(expect), "{what}: {msg}");
    }
    // Not a zip; no such file; a controller under the built-in law.
    std::fs::write(d.join("law.fmu"), "not a zip").unwrap();
    let file = d.join("scenario.toml").display().to_string();
    let e = prepare(&files::scenario(Some(&file), &external(&[])).unwrap())
        .err()
        .unwrap();
    assert!(
        e.is_bad_input() && e.to_string().contains("is not an FMU"),
        "{e}"
    );
    std::fs::remove_file(d.join("law.fmu")).unwrap();
    let e = prepare(&files::scenario(Some(&file), &external(&[])).unwrap())
        .err()
        .unwrap();
    assert!(
        e.is_bad_input() && e.to_string().contains("no such file"),
        "{e}"
    );
    // (refused as the scenario is read, at the line of the table)
    let e = files::scenario(Some(&file), &[]).err().unwrap();
    assert!(
        e.is_bad_input()
            && e.to_string().contains(&format!("{file}:"))
            && e.to_string().contains("armament.controller")
            && e.to_string().contains("needs control = \"external\""),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
