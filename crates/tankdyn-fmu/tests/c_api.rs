//! The FMU's C functions called as a master calls them (fmpy checks the same from Python in
//! python/tests/test_fmu.py): the outputs at every communication point equal
//! `Simulation::step`'s bit for bit, variable steps included; a state got and set back
//! repeats the run; every bad call is `fmi2Error` with its reason through the logger.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;

use tankdyn_fmu::ffi::*;
use tankdyn_fmu::model;
use tankdyn_fmu::*;

/// Messages logged (this test binary's logger; the format is always `%s`).
static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Held by each test that reads the log, so that no other test's message comes between.
static SERIAL: Mutex<()> = Mutex::new(());

/// The logger, with the one variadic argument of the `%s` format as a sixth parameter: on the
/// C calling conventions of linux64 (x86-64 System V, AArch64) a pointer passed as the first
/// variadic argument arrives where a sixth pointer parameter is read (stable Rust cannot
/// define a variadic function).
unsafe extern "C" fn logger6(
    _env: *mut c_void,
    _name: fmi2String,
    _status: c_int,
    _category: fmi2String,
    format: fmi2String,
    msg: *const c_char,
) {
    let f = unsafe { CStr::from_ptr(format) }
        .to_string_lossy()
        .into_owned();
    assert_eq!(
        f, "%s",
        "the message is passed as an argument, never as the format"
    );
    let m = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(m);
}

fn last_log() -> String {
    LOG.lock().unwrap().last().cloned().unwrap_or_default()
}

/// The resources folder of an FMU of `scenario` with `sets`, and the GUID of its model.
fn resources(tag: &str, scenario: &str, sets: &[&str]) -> (PathBuf, String) {
    resources_with(tag, scenario, sets, &[])
}

fn resources_with(tag: &str, scenario: &str, sets: &[&str], params: &[&str]) -> (PathBuf, String) {
    let params: Vec<String> = params.iter().map(|s| s.to_string()).collect();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let dir = std::env::temp_dir().join(format!("tankdyn_fmu_test_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sc = tankdyn_sim::files::scenario(Some(scenario), &sets).unwrap();
    model::write_resources(&sc, &sets, &params, &dir).unwrap();
    let l = model::load(&dir).unwrap();
    (dir, l.guid)
}

fn uri(dir: &std::path::Path) -> CString {
    // A space-free temp path: percent-encode nothing but keep the three-slash form.
    CString::new(format!("file://{}", dir.display())).unwrap()
}

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger6`.
        logger: unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    fmi2String,
                    c_int,
                    fmi2String,
                    fmi2String,
                    *const c_char,
                ),
                fmi2CallbackLogger,
            >(logger6)
        },
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

unsafe fn instantiate(
    dir: &std::path::Path,
    guid: &str,
    cb: &fmi2CallbackFunctions,
) -> fmi2Component {
    let (name, guid, loc) = (c"tank", CString::new(guid).unwrap(), uri(dir));
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            loc.as_ptr(),
            cb,
            0,
            0,
        )
    }
}

fn get(c: fmi2Component, vrs: &[u32]) -> Vec<f64> {
    let mut v = vec![0.0; vrs.len()];
    assert_eq!(
        unsafe { fmi2GetReal(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) },
        FMI2_OK
    );
    v
}

#[test]
fn outputs_equal_the_simulation_and_a_state_repeats_them() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (dir, guid) = resources("ride", "t72_stab_class_d_on", &["duration=1"]);
    let cb = callbacks();
    let c = unsafe { instantiate(&dir, &guid, &cb) };
    assert!(!c.is_null(), "{}", last_log());
    // The reference: the same scenario stepped directly.
    let sc =
        tankdyn_sim::files::scenario(Some("t72_stab_class_d_on"), &["duration=1".into()]).unwrap();
    let mut sim = tankdyn_sim::prepare(&sc).unwrap();
    let n_in = 2;
    let outs: Vec<u32> = (n_in..n_in + sim.outputs().len() as u32).collect();
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
    assert_eq!(get(c, &outs), sim.values());
    // Steps of 1, 3 and 5 ms: the outputs at each point are the simulation's there.
    let mut t = 0.0;
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut after = Vec::new();
    for (k, n) in [1usize, 3, 5].iter().cycle().take(60).enumerate() {
        let h = *n as f64 * 1e-3;
        assert_eq!(unsafe { fmi2DoStep(c, t, h, 0) }, FMI2_OK, "{}", last_log());
        for _ in 0..*n {
            sim.step().unwrap();
        }
        t += h;
        let v = get(c, &outs);
        assert_eq!(v, sim.values(), "at {t} s");
        if k == 20 {
            assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, FMI2_OK);
        }
        if k > 20 {
            after.push(v);
        }
    }
    let mut last = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) },
        FMI2_OK
    );
    assert!((last - t).abs() < 1e-12);
    // Back to the state and the same steps: the same outputs, bit for bit.
    assert_eq!(unsafe { fmi2SetFMUstate(c, state) }, FMI2_OK);
    let mut t2 = 0.0;
    for n in [1usize, 3, 5].iter().cycle().take(21) {
        t2 += *n as f64 * 1e-3;
    }
    let mut again = Vec::new();
    for n in [1usize, 3, 5].iter().cycle().skip(21).take(39) {
        let h = *n as f64 * 1e-3;
        assert_eq!(
            unsafe { fmi2DoStep(c, t2, h, 0) },
            FMI2_OK,
            "{}",
            last_log()
        );
        t2 += h;
        again.push(get(c, &outs));
    }
    assert_eq!(after, again);
    unsafe {
        assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
        assert!(state.is_null());
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_calls_are_errors_with_a_logged_reason() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (dir, guid) = resources("bad", "t72_stab_class_d_on", &["duration=0.1"]);
    let cb = callbacks();
    // Wrong GUID, wrong FMU kind, a resource location that is no file URI: no instance.
    let c = unsafe { instantiate(&dir, "{0}", &cb) };
    assert!(c.is_null());
    assert!(last_log().contains("is not this FMU's"), "{}", last_log());
    let g = CString::new(guid.clone()).unwrap();
    let loc = uri(&dir);
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            FMI2_MODEL_EXCHANGE,
            g.as_ptr(),
            loc.as_ptr(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null() && last_log().contains("co-simulation only"));
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            c"http://x".as_ptr(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null() && last_log().contains("not a file: URI"));
    let missing = dir.join("nowhere");
    let c = unsafe { instantiate(&missing, &guid, &cb) };
    assert!(
        c.is_null() && last_log().contains("tankdyn_fmu.toml"),
        "{}",
        last_log()
    );

    let c = unsafe { instantiate(&dir, &guid, &cb) };
    assert!(!c.is_null());
    unsafe {
        // A stop time past the scenario's end.
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 5.0), FMI2_ERROR);
        assert!(
            last_log().contains("past the scenario's end"),
            "{}",
            last_log()
        );
        // Stepping before initialization.
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 0), FMI2_ERROR);
        assert!(last_log().contains("phase"));
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        for (t, h, why) in [
            (0.0, 1.5e-3, "whole number"),
            (0.0, -1e-3, "whole number"),
            (0.0, f64::NAN, "whole number"),
            (0.02, 1e-3, "is not the FMU's time"),
            (0.0, 0.2, "past the scenario's end"),
        ] {
            assert_eq!(fmi2DoStep(c, t, h, 0), FMI2_ERROR, "{t} {h}");
            assert!(last_log().contains(why), "{}", last_log());
        }
        // Values: unknown reference, setting an output, a non-finite input, other types.
        let mut v = [0.0];
        assert_eq!(
            fmi2GetReal(c, [9999].as_ptr(), 1, v.as_mut_ptr()),
            FMI2_ERROR
        );
        assert!(last_log().contains("no variable with value reference 9999"));
        assert_eq!(fmi2SetReal(c, [2].as_ptr(), 1, [1.0].as_ptr()), FMI2_ERROR);
        assert!(last_log().contains("is an output"));
        assert_eq!(
            fmi2SetReal(c, [0].as_ptr(), 1, [f64::INFINITY].as_ptr()),
            FMI2_ERROR
        );
        assert!(last_log().contains("finite"), "{}", last_log());
        assert_eq!(
            fmi2GetReal(c, std::ptr::null(), 1, v.as_mut_ptr()),
            FMI2_ERROR
        );
        let mut i = [0];
        assert_eq!(
            fmi2GetInteger(c, [0].as_ptr(), 1, i.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2GetInteger(c, std::ptr::null(), 0, i.as_mut_ptr()),
            FMI2_OK
        );
        let mut size = 0usize;
        assert_eq!(
            fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), &mut size),
            FMI2_ERROR
        );
        // After the refusals a good step runs; a null component is refused too.
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 0), FMI2_OK, "{}", last_log());
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 0), FMI2_ERROR);
        // Reset: back to the start, time 0.
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 0), FMI2_OK, "{}", last_log());
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_resource_uri_is_decoded() {
    assert_eq!(
        uri_path("file:///a/b%20c/resources").unwrap(),
        PathBuf::from("/a/b c/resources")
    );
    assert_eq!(uri_path("file:/a/b").unwrap(), PathBuf::from("/a/b"));
    assert_eq!(
        uri_path("file://localhost/a/b").unwrap(),
        PathBuf::from("/a/b")
    );
    assert_eq!(
        uri_path("file:///a/100%").unwrap(),
        PathBuf::from("/a/100%")
    );
    assert!(uri_path("C:/x").is_err());
}

#[test]
fn a_parameter_is_set_before_initialization_only_and_checked_by_the_files_rules() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let path = "vehicle.armament.sensors.gun_gyro.bandwidth";
    let (dir, guid) = resources_with("param", "t72_stab_class_d_on", &["duration=0.1"], &[path]);
    let cb = callbacks();
    let l = model::load(&dir).unwrap();
    let vr = l.vars.iter().position(|v| v.name == path).unwrap() as u32;
    assert_eq!(l.vars[vr as usize].causality, model::Causality::Parameter);
    assert_eq!(l.vars[vr as usize].start, Some(40.0));
    unsafe {
        // A negative bandwidth: refused by the files' rules when the scenario is prepared
        // with it.
        let c = instantiate(&dir, &guid, &cb);
        assert!(!c.is_null(), "{}", last_log());
        assert_eq!(get(c, &[vr]), [40.0]);
        assert_eq!(fmi2SetReal(c, [vr].as_ptr(), 1, [-1.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR);
        assert!(last_log().contains(path), "{}", last_log());
        fmi2FreeInstance(c);
        // A good value; after initialization the parameter is fixed.
        let c = instantiate(&dir, &guid, &cb);
        assert_eq!(fmi2SetReal(c, [vr].as_ptr(), 1, [30.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK, "{}", last_log());
        assert_eq!(
            fmi2SetReal(c, [vr].as_ptr(), 1, [25.0].as_ptr()),
            FMI2_ERROR
        );
        assert!(last_log().contains("fixed parameter"), "{}", last_log());
        assert_eq!(get(c, &[vr]), [30.0]);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 0), FMI2_OK, "{}", last_log());
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_gain_set_between_steps_equals_the_run_with_that_gain_changed_then() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (dir, guid) = resources("tune", "t72_stab_class_d_on", &["duration=10"]);
    let l = model::load(&dir).unwrap();
    let tunable: Vec<&model::Variable> = l
        .vars
        .iter()
        .filter(|v| v.causality == model::Causality::Tunable)
        .collect();
    assert_eq!(tunable.len(), 10, "five gains per axis");
    // --param of a gain: refused, it is tunable already.
    let (d2, _) = (
        std::env::temp_dir().join(format!("tankdyn_fmu_test_dup_{}", std::process::id())),
        (),
    );
    let _ = std::fs::remove_dir_all(&d2);
    let sc = tankdyn_sim::files::scenario(Some("t72_stab_class_d_on"), &[]).unwrap();
    let path = "vehicle.armament.stabiliser.elevation.rate_kp";
    model::write_resources(&sc, &[], &[path.to_string()], &d2).unwrap();
    let e = model::load(&d2).err().unwrap();
    assert!(
        e.is_bad_input() && e.to_string().contains("tunable parameter"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d2);

    let vr = l.vars.iter().position(|v| v.name == path).unwrap() as u32;
    assert_eq!(l.vars[vr as usize].start, Some(15.0));
    let outs: Vec<u32> = (0..l.vars.len() as u32)
        .filter(|&i| l.vars[i as usize].causality == model::Causality::Output)
        .collect();
    let err = l
        .vars
        .iter()
        .position(|v| v.name == "gun_elev_error_mrad")
        .unwrap() as u32;
    let cb = callbacks();
    let c = unsafe { instantiate(&dir, &guid, &cb) };
    assert!(!c.is_null(), "{}", last_log());
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 10.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
    // In Rust: the gain changed at 5 s on one run, kept on another.
    let sc =
        tankdyn_sim::files::scenario(Some("t72_stab_class_d_on"), &["duration=10".into()]).unwrap();
    let (mut changed, mut kept) = (
        tankdyn_sim::prepare(&sc).unwrap(),
        tankdyn_sim::prepare(&sc).unwrap(),
    );
    assert_eq!(
        changed
            .parameters()
            .iter()
            .find(|p| p.0 == path)
            .map(|p| p.1),
        Some(15.0)
    );
    let (mut n_diff, mut sq_changed, mut sq_kept) = (0usize, 0.0, 0.0);
    for k in 0..10_000usize {
        if k == 5000 {
            // Refused values leave the gain as it was: a negative gain (the files' rule) and
            // one the stability check rejects.
            for bad in [-1.0, 1.0e4] {
                assert_eq!(
                    unsafe { fmi2SetReal(c, [vr].as_ptr(), 1, [bad].as_ptr()) },
                    FMI2_ERROR,
                    "{bad}"
                );
                assert!(last_log().contains("rate_kp"), "{}", last_log());
                println!("K_p = {bad} refused: {}", last_log());
            }
            assert_eq!(get(c, &[vr]), [15.0]);
            assert_eq!(
                unsafe { fmi2SetReal(c, [vr].as_ptr(), 1, [20.0].as_ptr()) },
                FMI2_OK,
                "{}",
                last_log()
            );
            changed.set_parameter(path, 20.0).unwrap();
        }
        let t = k as f64 * 1e-3;
        assert_eq!(
            unsafe { fmi2DoStep(c, t, 1e-3, 0) },
            FMI2_OK,
            "{}",
            last_log()
        );
        changed.step().unwrap();
        kept.step().unwrap();
        let v = get(c, &outs);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&v), bits(changed.values()), "at {} s", t + 1e-3);
        if k < 5000 {
            assert_eq!(bits(changed.values()), bits(kept.values()), "before 5 s");
        } else {
            n_diff += usize::from(bits(changed.values()) != bits(kept.values()));
            let i = (err - outs[0]) as usize;
            sq_changed += changed.values()[i].powi(2);
            sq_kept += kept.values()[i].powi(2);
        }
    }
    assert_eq!(get(c, &[vr]), [20.0]);
    // The gain acted: every sample after 5 s differs, and the RMS gun error moved.
    assert_eq!(n_diff, 5000);
    let (rms_c, rms_k) = ((sq_changed / 5000.0).sqrt(), (sq_kept / 5000.0).sqrt());
    println!(
        "RMS gun elevation error 5-10 s: K_p 15 -> 20 at 5 s {rms_c:.6} mrad, kept {rms_k:.6} mrad"
    );
    assert!((rms_c / rms_k - 1.0).abs() > 1e-3);
    unsafe {
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_data_files_a_scenario_names_are_packed_or_refused_at_their_key() {
    // A scenario file on a measured road profile in a folder beside it.
    let d = std::env::temp_dir().join(format!("tankdyn_fmu_test_data_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("case").join("data")).unwrap();
    let mut csv = String::from("s,z\n");
    for k in 0..=200 {
        let s = k as f64 * 0.5;
        csv.push_str(&format!("{s},{}\n", 0.02 * (0.7 * s).sin()));
    }
    std::fs::write(d.join("case/data/road.csv"), &csv).unwrap();
    let scenario = |file: &str| {
        format!(
            "name = \"measured\"\nvehicle = \"t72\"\nduration = 2.0\nspeed = 5.0\n[course]\n\
             length = 80.0\nlead_in = 1.0\n[course.surface]\ntype = \"measured\"\nfile = \"{file}\"\n"
        )
    };
    let f = d.join("case/s.toml");
    std::fs::write(&f, scenario("data/road.csv")).unwrap();
    let sc = tankdyn_sim::files::scenario(Some(&f.display().to_string()), &[]).unwrap();
    let res = d.join("resources");
    model::write_resources(&sc, &[], &[], &res).unwrap();
    // Copied beside the scenario as it lay: the FMU's model is the scenario's.
    assert_eq!(
        std::fs::read_to_string(res.join("data/road.csv")).unwrap(),
        csv
    );
    let l = model::load(&res).unwrap();
    let mut plain = tankdyn_sim::prepare(&sc).unwrap();
    let mut packed = l.sim;
    let z = plain
        .outputs()
        .iter()
        .position(|c| c.name == "hull.z")
        .unwrap();
    let mut moved: f64 = 0.0;
    while !plain.finished() {
        plain.step().unwrap();
        packed.step().unwrap();
        assert_eq!(plain.values(), packed.values());
        moved = moved.max(plain.values()[z].abs());
    }
    assert!(moved > 1e-4, "the profile moves the hull ({moved} m)");
    // A missing file and an absolute path: bad input at the key, the file named.
    for (name, expect) in [
        ("data/none.csv", "cannot be packed into the FMU"),
        ("/tmp/road.csv", "an absolute path cannot be packed"),
    ] {
        std::fs::write(&f, scenario(name)).unwrap();
        let sc = tankdyn_sim::files::scenario(Some(&f.display().to_string()), &[]).unwrap();
        let e = model::write_resources(&sc, &[], &[], &d.join("r2")).unwrap_err();
        let msg = e.to_string();
        assert!(e.is_bad_input(), "{msg}");
        assert!(
            msg.contains("course.surface.file") && msg.contains(name) && msg.contains(expect),
            "{msg}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 15 (inputs), issue 17: each sprocket's drive of the multibody model as its own
/// input. A scenario with `[multibody.drive] type = "sprocket_torque", input = true` and a
/// right side of `type = "sprocket_speed"` from its input exports `input.L.sprocket_torque`
/// [N*m] and `input.R.sprocket_speed` [rad/s]; set through `fmi2SetReal` between steps, the
/// FMU's outputs equal a `Simulation` given the same inputs bit for bit, the left sprocket
/// carries the torque set, and the right sprocket turns at the speed set (its angle is the
/// integral of the held speed; its speed within 10⁻³ from 60 steps after a change of the
/// input: a step change rings, 2.97 rad/s after the first step to 1.5, ±1 % after 30).
#[test]
fn each_sprocket_drive_of_the_multibody_model_is_its_own_input() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let src = std::env::temp_dir().join(format!("tankdyn_fmu_sides_{}", std::process::id()));
    std::fs::create_dir_all(&src).unwrap();
    let file = src.join("sides.toml");
    std::fs::write(
        &file,
        "name = \"per-side sprocket inputs\"\nvehicle = \"t72\"\nmodel = \"multibody\"\n\
         duration = 0.4\noutput_rate = 1000.0\nspeed = 1.0\nstart = 10.0\n\
         [multibody]\nsettle_time = 0.3\npin_tensions = false\n\
         [multibody.drive]\ntype = \"sprocket_torque\"\ninput = true\n\
         [multibody.drive.right]\ntype = \"sprocket_speed\"\ninput = true\n",
    )
    .unwrap();
    let path = file.to_str().unwrap();
    let (dir, guid) = resources("sides", path, &[]);
    let sc = tankdyn_sim::files::scenario(Some(path), &[]).unwrap();
    let mut sim = tankdyn_sim::prepare(&sc).unwrap();
    let vars = model::variables(&mut sim).unwrap();
    let vr = |name: &str| {
        vars.iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}")) as u32
    };
    let inputs: Vec<(&str, &str)> = vars
        .iter()
        .filter(|v| v.name.starts_with("input."))
        .map(|v| (v.name.as_str(), v.unit.as_str()))
        .collect();
    assert_eq!(
        inputs,
        [
            ("input.L.sprocket_torque", "N*m"),
            ("input.R.sprocket_speed", "rad/s")
        ]
    );
    let n_in = inputs.len() as u32;
    let outs: Vec<u32> = (n_in..n_in + sim.outputs().len() as u32).collect();
    let (lt, rs) = (vr("L.sprocket_torque"), vr("R.sprocket_speed"));
    let cb = callbacks();
    let c = unsafe { instantiate(&dir, &guid, &cb) };
    assert!(!c.is_null(), "{}", last_log());
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.4), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
    sim.step_to(0.0).unwrap();
    assert_eq!(get(c, &outs), sim.values());
    let set = |c: fmi2Component, name: &str, v: f64| {
        let r = [vr(name)];
        assert_eq!(
            unsafe { fmi2SetReal(c, r.as_ptr(), 1, [v].as_ptr()) },
            FMI2_OK,
            "{}",
            last_log()
        );
    };
    let mut t = 0.0;
    for (k, (torque, speed)) in [(2.0e4, 1.5), (2.0e4, 3.0)].iter().enumerate() {
        set(c, "input.L.sprocket_torque", *torque);
        set(c, "input.R.sprocket_speed", *speed);
        sim.set_input("L.sprocket_torque", *torque).unwrap();
        sim.set_input("R.sprocket_speed", *speed).unwrap();
        for i in 0..100 {
            assert_eq!(
                unsafe { fmi2DoStep(c, t, 1e-3, 0) },
                FMI2_OK,
                "{}",
                last_log()
            );
            sim.step().unwrap();
            t += 1e-3;
            let v = get(c, &outs);
            assert_eq!(v, sim.values(), "at {t} s");
            let o = |vr: u32| v[(vr - n_in) as usize];
            assert_eq!(o(lt), *torque, "left torque at {t} s");
            // a step of the speed is an infinite acceleration: the angle follows it exactly,
            // the integrator's speed rings about it (alternating, −10 % a step) and settles
            if i >= 60 {
                assert!(
                    (o(rs) - speed).abs() < 1e-3 * speed,
                    "right sprocket {} rad/s against {speed} at {t} s (block {k})",
                    o(rs)
                );
            }
        }
    }
    unsafe {
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&src);
}
