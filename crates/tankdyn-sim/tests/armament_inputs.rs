//! The armament riding on the ride model, driven from outside between steps of the
//! `RideStepper`: the declared inputs (the gunner's rates, the drive commands under external
//! control) and their snapshot, and the built-in stabiliser's law written outside the model
//! reproducing the built-in errors.

mod common;

use common::{Ride, bits, index, steps};
use tankdyn_armament::{
    ArmamentError, ArmamentRunSpec, ArmamentStepper, ControlMode, Input, spec::SlewSpec,
};
use tankdyn_sim::stepper::{RideStepper, StepError};

#[test]
fn snapshot_covers_the_held_inputs() {
    let sc = Ride::load("t72_stab_class_d_on", &["duration=5"]);
    let mut ext = sc.arm().run.clone();
    ext.control = ControlMode::External;
    let mut c = sc.stepper_with(&ext);
    let set = |c: &mut RideStepper, i: Input, v: f64| c.set_input(i.name(), v).unwrap();
    set(&mut c, Input::GunCommand, 0.02);
    set(&mut c, Input::ReferenceElevationRate, 0.01);
    steps(&mut c, 300);
    let snap = c.snapshot();
    let first = steps(&mut c, 100);
    // Change every input after the snapshot: the restore must bring the held values back.
    set(&mut c, Input::GunCommand, -0.3);
    set(&mut c, Input::TurretCommand, 40.0);
    set(&mut c, Input::ReferenceElevationRate, -0.05);
    set(&mut c, Input::ReferenceAzimuthRate, 0.02);
    steps(&mut c, 50);
    c.restore(&snap).unwrap();
    let held = |i: Input| c.input(i.name()).unwrap();
    assert_eq!(held(Input::GunCommand), 0.02);
    assert_eq!(held(Input::TurretCommand), 0.0);
    assert_eq!(held(Input::ReferenceElevationRate), 0.01);
    assert_eq!(held(Input::ReferenceAzimuthRate), 0.0);
    assert_eq!(bits(&first), bits(&steps(&mut c, 100)));
}

#[test]
fn a_reference_rate_input_equals_the_same_slew_in_the_scenario() {
    // Elevate at 20 mrad/s from 1 s to 2 s and traverse at −30 mrad/s from 1.5 s to 2.5 s,
    // once as slews of the scenario, once as rates set between steps.
    let sc = Ride::load("t72_stab_class_d_on", &["duration=4"]);
    let base = sc.arm().run.clone();
    let mut slewed = base.clone();
    slewed.reference.slew = vec![
        SlewSpec {
            start: 1.0,
            end: 2.0,
            azimuth_rate: 0.0,
            elevation_rate: 0.02,
        },
        SlewSpec {
            start: 1.5,
            end: 2.5,
            azimuth_rate: -0.03,
            elevation_rate: 0.0,
        },
    ];
    let mut a = sc.stepper_with(&slewed);
    let mut b = sc.stepper_with(&base);
    let (re, ra) = (
        index(&a, "reference_elevation"),
        index(&a, "reference_azimuth"),
    );
    let (ee, ea) = (
        index(&a, "gun_elev_error_mrad"),
        index(&a, "gun_azim_error_mrad"),
    );
    let (e_start, a_start) = (a.sample()[re], a.sample()[ra]);
    let mut worst = [0.0f64; 2];
    for k in 1..=4000u32 {
        let t = a.step().unwrap();
        b.step().unwrap();
        // Rates set after the sample at t act from t on, as a slew starting at t does.
        match k {
            1000 => b.set_input("reference_elevation_rate", 0.02).unwrap(),
            1500 => b.set_input("reference_azimuth_rate", -0.03).unwrap(),
            2000 => b.set_input("reference_elevation_rate", 0.0).unwrap(),
            2500 => b.set_input("reference_azimuth_rate", 0.0).unwrap(),
            _ => {}
        }
        let (a, b) = (a.sample(), b.sample());
        // The reference angles at the samples agree to round-off (the held rates add up
        // their angle at every set, a slew from its start).
        assert!(
            (a[re] - b[re]).abs() < 1e-16,
            "elevation reference at {t} s"
        );
        assert!((a[ra] - b[ra]).abs() < 1e-16, "azimuth reference at {t} s");
        worst[0] = worst[0].max((a[ee] - b[ee]).abs());
        worst[1] = worst[1].max((a[ea] - b[ea]).abs());
    }
    // The reference moved by 20 mrad up and 30 mrad right.
    assert!((b.sample()[re] - e_start - 0.02).abs() < 1e-12);
    assert!((b.sample()[ra] - a_start + 0.03).abs() < 1e-12);
    // The errors differ only through the rate at the switching instants themselves (a slew's
    // rate starts just after its start time, a held rate at it): far below the 0.5 mrad RMS.
    assert!(
        worst[0] < 0.05 && worst[1] < 0.05,
        "worst differences {worst:?} mrad"
    );
}

#[test]
fn commands_are_refused_under_the_builtin_law_and_must_be_finite() {
    let sc = Ride::load("t72_stab_class_d_on", &["duration=1"]);
    let (m, run) = (sc.arm().model.clone(), sc.arm().run.clone());
    let mut s = ArmamentStepper::new(m.clone(), &run).unwrap();
    match s.set_input(Input::GunCommand, 0.1) {
        Err(e @ ArmamentError::Input { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("gun_valve_command") && msg.contains("external"),
                "{msg}"
            );
        }
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(s.set_input(Input::ReferenceAzimuthRate, 0.01).is_ok());
    assert!(matches!(
        s.set_input(Input::ReferenceElevationRate, f64::NAN),
        Err(ArmamentError::Input { .. })
    ));
    // External control needs the stabiliser's drives powered.
    let bad = ArmamentRunSpec {
        stabiliser: false,
        control: ControlMode::External,
        ..run.clone()
    };
    match ArmamentStepper::new(m.clone(), &bad) {
        Err(ArmamentError::Invalid(v)) => assert!(v.iter().any(|x| x.path == "control")),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("external control with the stabiliser off was accepted"),
    }
    // The switch is read from the scenario table, and a misspelt value names the key.
    let ok: ArmamentRunSpec =
        tankdyn_armament::parse(&serde_json::json!({ "control": "external" })).unwrap();
    assert_eq!(ok.control, ControlMode::External);
    let e = tankdyn_armament::parse::<ArmamentRunSpec>(&serde_json::json!({ "control": "extern" }))
        .unwrap_err();
    assert_eq!(e.path, "control");
    // The declared inputs, with units (the T-72's elevation drive is hydraulic: a spool).
    let decl = s.inputs();
    let names: Vec<&str> = decl.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "reference_elevation_rate",
            "reference_azimuth_rate",
            "gun_valve_command",
            "turret_motor_command"
        ]
    );
    let units: Vec<&str> = decl.iter().map(|c| c.unit.as_str()).collect();
    assert_eq!(units, ["rad/s", "rad/s", "-", "N*m"]);
    for i in Input::ALL {
        assert_eq!(Input::from_name(i.name()), Some(i));
    }
    // Through the coupled run: the same inputs, a refused command, an unknown name; the hull
    // alone has none.
    let mut c = sc.stepper();
    assert_eq!(c.inputs(), decl);
    assert!(matches!(
        c.set_input("gun_valve_command", 0.1),
        Err(StepError::Armament(ArmamentError::Input { .. }))
    ));
    match c.set_input("gun_rate", 0.1) {
        Err(e @ StepError::UnknownInput { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("`gun_rate`") && msg.contains("reference_elevation_rate"),
                "{msg}"
            );
        }
        other => panic!("expected an unknown-input error, got {other:?}"),
    }
    assert!(matches!(
        sc.hull_alone().set_input("reference_elevation_rate", 0.0),
        Err(StepError::UnknownInput { .. })
    ));
}

/// One axis of the built-in stabiliser (S0.7) written outside the model, fed only by output
/// channels and acting only through the command input: angle loop ω_d = sat(K_a·(ref −
/// ∫gyro) + ref_rate, rate_limit), PI rate loop u = sat(K_p·(ω_d − gyro) + I, u_lim), the
/// integral held while the command saturates in the direction of the error (anti-windup),
/// integrated by forward Euler at the sample rate; the command is held over the interval.
struct Pi {
    angle_gain: f64,
    kp: f64,
    ki: f64,
    rate_limit: f64,
    u_lim: f64,
    integral: f64,
}

impl Pi {
    fn command(
        &mut self,
        reference: f64,
        reference_rate: f64,
        angle: f64,
        rate: f64,
        dt: f64,
    ) -> f64 {
        let wd = (self.angle_gain * (reference - angle) + reference_rate)
            .clamp(-self.rate_limit, self.rate_limit);
        let ew = wd - rate;
        let raw = self.kp * ew + self.integral;
        let u = raw.clamp(-self.u_lim, self.u_lim);
        if !((raw > self.u_lim && ew > 0.0) || (raw < -self.u_lim && ew < 0.0)) {
            self.integral += self.ki * ew * dt;
        }
        u
    }
}

#[test]
fn the_builtin_law_written_outside_reproduces_the_builtin_errors() {
    // The S0.13 run (60 s, class D, 20 km/h, stabiliser on, no feed-forward), once with the
    // built-in stabiliser and once with it switched off and the same law, with the same gains,
    // closed between the steps through the inputs.
    let sc = Ride::load("t72_stab_class_d_on", &[]);
    let (m, run) = (sc.arm().model.clone(), sc.arm().run.clone());
    assert!(!m.spec.stabiliser.elevation.feedforward && run.feedforward != Some(true));
    let mut builtin = sc.stepper();
    let n = builtin.run_intervals() as usize;
    steps(&mut builtin, n);
    let b = builtin.armament_summary().unwrap().clone();

    let mut ext_run = run.clone();
    ext_run.control = ControlMode::External;
    let mut c = sc.stepper_with(&ext_run);
    let (el, az) = (&m.spec.stabiliser.elevation, &m.spec.stabiliser.azimuth);
    let mut pi_el = Pi {
        angle_gain: el.angle_gain,
        kp: el.rate_kp,
        ki: el.rate_ki,
        rate_limit: el.rate_limit,
        u_lim: 1.0,
        integral: 0.0,
    };
    let mut pi_az = Pi {
        angle_gain: az.angle_gain,
        kp: az.rate_kp,
        ki: az.rate_ki,
        rate_limit: az.rate_limit,
        u_lim: m.spec.turret.drive.torque_limit,
        integral: 0.0,
    };
    let ch = |name: &str| index(&c, name);
    let (r_el, rr_el, a_el, g_el) = (
        ch("reference_elevation"),
        ch("reference_elevation_rate"),
        ch("gun_gyro_angle"),
        ch("gun_gyro"),
    );
    let (r_az, rr_az, a_az, g_az) = (
        ch("reference_azimuth"),
        ch("reference_azimuth_rate"),
        ch("turret_gyro_angle"),
        ch("turret_gyro"),
    );
    let dt = c.output_interval();
    for _ in 0..=n {
        let s = c.sample();
        let u_el = pi_el.command(s[r_el], s[rr_el], s[a_el], s[g_el], dt);
        let u_az = pi_az.command(s[r_az], s[rr_az], s[a_az], s[g_az], dt);
        c.set_input(Input::GunCommand.name(), u_el).unwrap();
        c.set_input(Input::TurretCommand.name(), u_az).unwrap();
        if c.intervals() as usize == n {
            break;
        }
        c.step().unwrap();
    }
    let e = c.armament_summary().unwrap().clone();
    assert_eq!(e.control, ControlMode::External);
    assert_eq!(e.gun_elev_error_mrad.samples, b.gun_elev_error_mrad.samples);
    let rel_el = e.gun_elev_error_mrad.rms / b.gun_elev_error_mrad.rms - 1.0;
    let rel_az = e.gun_azim_error_mrad.rms / b.gun_azim_error_mrad.rms - 1.0;
    println!(
        "RMS gun elevation error: built-in {:.6} mrad, outside law {:.6} mrad ({:+.3} %); \
         azimuth: built-in {:.6} mrad, outside {:.6} mrad ({:+.3} %)",
        b.gun_elev_error_mrad.rms,
        e.gun_elev_error_mrad.rms,
        100.0 * rel_el,
        b.gun_azim_error_mrad.rms,
        e.gun_azim_error_mrad.rms,
        100.0 * rel_az
    );
    // Issue 13's requirement is 10 %; the law sampled at 1 kHz does much better.
    assert!(
        rel_el.abs() < 0.02,
        "elevation RMS differs by {:.2} %",
        100.0 * rel_el
    );
    assert!(
        rel_az.abs() < 0.02,
        "azimuth RMS differs by {:.2} %",
        100.0 * rel_az
    );
    // Without any control the gun error is an order of magnitude larger (the test would pass
    // trivially if the commands did nothing).
    let mut idle = sc.stepper_with(&ext_run);
    for _ in 0..n {
        idle.step().unwrap();
    }
    let i = idle.armament_summary().unwrap();
    assert!(i.gun_elev_error_mrad.rms > 5.0 * b.gun_elev_error_mrad.rms);
}

#[test]
fn a_hull_motion_that_is_not_finite_is_named() {
    let sc = Ride::load("t72_stab_class_d_on", &["duration=1"]);
    let (m, run) = (sc.arm().model.clone(), sc.arm().run.clone());
    let mut s = ArmamentStepper::new(m, &run).unwrap();
    let mut out = vec![0.0; tankdyn_armament::CHANNELS.len()];
    let calm = tankdyn_armament::HullSample::default();
    s.advance(0.0, &calm, &mut out).unwrap();
    s.advance(1e-3, &calm, &mut out).unwrap();
    // An infinite vertical acceleration of the hull (a diverged hull model).
    let wild = tankdyn_armament::HullSample {
        z_acc: f64::INFINITY,
        ..calm
    };
    match s.advance(2e-3, &wild, &mut out) {
        Err(e @ ArmamentError::HullNotFinite { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("t = 0.002 s") && msg.contains("`z_acc`"),
                "{msg}"
            );
        }
        other => panic!("expected a refusal of the hull motion, got {other:?}"),
    }
}
