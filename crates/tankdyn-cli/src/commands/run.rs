//! `tankdyn run [SCENARIO]`: run a scenario and write a results folder.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args as ClapArgs;
use serde_json::json;
use tankdyn_core::{Channel, Recorder};

use super::load;
use crate::error::input;

/// The armament of a run: the compiled model and the scenario's settings, when the vehicle
/// has an `[armament]` section and the scenario does not disable it.
pub struct ArmamentSetup {
    pub model: tankdyn_armament::ArmamentModel,
    pub run: tankdyn_armament::ArmamentRunSpec,
}

/// Reads, validates and compiles the armament of a loaded scenario; `None` when the vehicle has
/// none or the scenario disables it. Problems are located by file, line and key (exit code 2).
pub fn armament_setup(sc: &tankdyn_spec::LoadedScenario) -> anyhow::Result<Option<ArmamentSetup>> {
    use tankdyn_armament::{ArmamentError, ArmamentModel, ArmamentRunSpec, ArmamentSpec, Geometry};
    let vehicle = &sc.vehicle.spec;
    let vdoc = &sc.vehicle.doc;
    let located = |doc: &tankdyn_spec::Document, path: &str, rule: &str| {
        let key = if path.is_empty() {
            "armament".to_string()
        } else if path.starts_with('[') {
            format!("armament{path}")
        } else {
            format!("armament.{path}")
        };
        doc.problem(&key, rule).to_string()
    };
    let run: ArmamentRunSpec = match &sc.spec.armament {
        Some(v) => {
            tankdyn_armament::parse(v).map_err(|p| input(located(&sc.doc, &p.path, &p.message)))?
        }
        None => ArmamentRunSpec::default(),
    };
    let problems: Vec<String> = run
        .validate()
        .iter()
        .map(|v| located(&sc.doc, &v.path, &v.rule))
        .collect();
    if !problems.is_empty() {
        return Err(input(problems.join("\n")));
    }
    let Some(value) = &vehicle.armament else {
        if sc.spec.armament.is_some() && run.enabled {
            return Err(input(format!(
                "{}: key `armament`: the scenario sets armament options but vehicle `{}` has no [armament] section",
                sc.doc.origin("armament"),
                vehicle.name
            )));
        }
        return Ok(None);
    };
    if !run.enabled {
        return Ok(None);
    }
    let spec: ArmamentSpec =
        tankdyn_armament::parse(value).map_err(|p| input(located(vdoc, &p.path, &p.message)))?;
    let (Some(t), Some(g)) = (&vehicle.turret, &vehicle.gun) else {
        return Err(input(format!(
            "{}: key `armament`: the armament needs the vehicle's [turret] and [gun] bodies",
            vdoc.origin("armament")
        )));
    };
    let (_, cg, _) = vehicle.sprung_body();
    let geometry = Geometry {
        turret_mass: t.mass,
        turret_cg: t.cg,
        turret_izz: t.inertia.zz,
        ring: t.ring,
        gun_mass: g.mass,
        gun_cg: g.cg,
        gun_iyy: g.inertia.yy,
        gun_izz: g.inertia.zz,
        trunnion: g.trunnion,
        barrel_length: g.barrel_length,
        sprung_cg: cg,
    };
    let model = ArmamentModel::new(spec, geometry).map_err(|e| match e {
        ArmamentError::Invalid(v) => input(
            v.iter()
                .map(|x| located(vdoc, &x.path, &x.rule))
                .collect::<Vec<_>>()
                .join("\n"),
        ),
        other => input(other.to_string()),
    })?;
    if run.stabiliser {
        let ctl = tankdyn_armament::Control::new(&model, &run);
        tankdyn_armament::check_stability(&model, &ctl).map_err(|e| {
            input(format!(
                "{}: key `armament.stabiliser`: {e}",
                vdoc.origin("armament.stabiliser")
            ))
        })?;
    }
    Ok(Some(ArmamentSetup { model, run }))
}
use crate::output::{CsvRecorder, write_json};

#[derive(ClapArgs)]
pub struct Args {
    /// A built-in scenario name or a scenario file; default: the T-72 over an ISO class D road
    /// at 20 km/h.
    pub scenario: Option<String>,
    /// Results folder; default `results/<scenario file name>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario (`duration=30`) or vehicle (`vehicle.hull.mass=23000`) parameter:
    /// PATH=VALUE, repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// List the built-in scenarios and exit.
    #[arg(long)]
    pub list: bool,
}

/// Passes samples on and moves a progress bar by simulated time.
struct Progress<'a, R: Recorder> {
    inner: &'a mut R,
    bar: Option<indicatif::ProgressBar>,
    every: usize,
    count: usize,
}

impl<R: Recorder> Recorder for Progress<'_, R> {
    fn begin(&mut self, channels: &[Channel]) {
        self.inner.begin(channels);
    }
    fn record(&mut self, t: f64, values: &[f64]) -> ControlFlow<()> {
        self.count += 1;
        if self.count % self.every == 0 {
            if let Some(b) = &self.bar {
                b.set_position((t * 1000.0) as u64);
            }
        }
        self.inner.record(t, values)
    }
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect::<String>()
        .split('_')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// `results/<scenario file name>`.
pub fn default_out(sc: &tankdyn_spec::LoadedScenario) -> PathBuf {
    let scenario_stem = PathBuf::from(sc.doc.file.trim_start_matches("builtin:"))
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| slug(&sc.spec.name));
    PathBuf::from("results").join(slug(&scenario_stem))
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    if a.list {
        for (name, text) in load::SCENARIOS {
            let first = text
                .lines()
                .find_map(|l| l.strip_prefix("name = "))
                .unwrap_or("")
                .trim_matches('"');
            let mark = if *name == load::DEFAULT_SCENARIO {
                " (default)"
            } else {
                ""
            };
            println!("{name:<22} {first}{mark}");
        }
        return Ok(());
    }
    let sc = load::scenario(a.scenario.as_deref(), &a.sets)?;
    if sc.spec.model == tankdyn_spec::ModelKind::Multibody {
        let out = a.out.clone().unwrap_or_else(|| default_out(&sc));
        return super::multibody::run_command(&sc, &out, a.quiet, &a.sets);
    }
    let armament = armament_setup(&sc)?;
    let spec = &sc.spec;
    let vehicle = &sc.vehicle.spec;
    let (_, static_loads) = vehicle.ride3();
    let setup = super::prepare::ride_setup(&sc)?;
    let (ride, model, opts, start) = (&setup.ride, &setup.model, &setup.opts, setup.start);
    let course_length = setup.course.left.s_end();

    let out = a.out.clone().unwrap_or_else(|| default_out(&sc));
    let mut csv = CsvRecorder::create(&out, true)?;
    let bar = (!a.quiet).then(|| {
        let b = indicatif::ProgressBar::new((spec.duration * 1000.0) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulated {pos:>7}/{len} ms [{bar:40}] {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let samples = (spec.duration * spec.output_rate) as usize + 1;
    let mut progress = Progress {
        inner: &mut csv,
        bar: bar.clone(),
        every: (samples / 200).max(1),
        count: 0,
    };
    let mut road = setup.input();
    let t0 = Instant::now();
    let mut arm_summary = None;
    let result = match &armament {
        None => tankdyn_ride::simulate(model, &mut road, opts, &mut progress),
        Some(arm) => {
            let mut rec =
                tankdyn_armament::ArmamentRecorder::new(&arm.model, &arm.run, &mut progress)
                    .map_err(|e| input(e.to_string()))?;
            let r = tankdyn_ride::simulate(model, &mut road, opts, &mut rec);
            let failure = rec.error.take();
            arm_summary = Some(rec.summary.clone());
            match (r, failure) {
                (Ok(_), Some(e)) => Err(tankdyn_ride::RideError::Options(format!("armament: {e}"))),
                (r, _) => r,
            }
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let ratio = match &armament {
        Some(arm) => match &arm.run.ratio {
            Some(rs) => Some(
                tankdyn_armament::stabilisation_ratio(&arm.model, &arm.run, rs)
                    .map_err(|e| anyhow::anyhow!("stabilisation ratio: {e}"))?,
            ),
            None => None,
        },
        None => None,
    };
    let armament_json = armament.as_ref().map(|arm| {
        let m = &arm.model;
        json!({
            "summary": arm_summary,
            "spec": m.spec,
            "settings": arm.run,
            "derived": {
                "J_T": m.j_turret, "J_SR_i2": m.j_drive, "J_G": m.j_gun,
                "K_ax": m.k_ax, "K_NW": m.k_nw, "T_NW": m.t_nw, "K_ay": m.k_ay, "K_az": m.k_az,
                "l_n": m.l_n, "phi_o": m.phi_o, "barrel_modes": m.modes,
            },
            "stabilisation_ratio": ratio,
        })
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let io = csv.finish();

    let stats = csv.statistics_json();
    let (analysis, plot_notes) = match &csv.keep {
        Some(mem) if mem.time.len() > 16 => {
            analyse(mem, spec.output_rate, &out, spec.outputs.plots)
        }
        _ => (serde_json::Value::Null, Vec::new()),
    };
    let sag = model.static_sag(tankdyn_core::STANDARD_GRAVITY);
    let (status, report, error) = match &result {
        Ok(r) => ("completed", json!(r), serde_json::Value::Null),
        Err(e) => ("failed", serde_json::Value::Null, json!(e.to_string())),
    };
    let simulated = csv.samples.saturating_sub(1) as f64 / spec.output_rate;
    let summary = json!({
        "tankdyn_version": env!("CARGO_PKG_VERSION"),
        "status": status,
        "error": error,
        "scenario": {
            "file": sc.doc.file,
            "overrides": a.sets,
            "spec": spec,
            "course_length": course_length,
            "start": start,
        },
        "vehicle": {"name": vehicle.name, "file": sc.vehicle.doc.file, "ride3": ride},
        "static": {
            "sag": {"z": sag[0], "pitch": sag[1], "roll": sag[2]},
            "wheel_loads": vehicle.wheels().iter().zip(&static_loads)
                .map(|(w, f)| json!({"label": w.label, "load": f})).collect::<Vec<_>>(),
        },
        "modes": super::modes::modes_json(&model),
        "run": report,
        "samples": csv.samples,
        "simulated_time": simulated,
        "wall_time": wall,
        "real_time_factor": if wall > 0.0 { simulated / wall } else { f64::INFINITY },
        "channels": csv.channels,
        "statistics": stats,
        "analysis": analysis,
        "armament": armament_json,
    });
    write_json(&out.join("summary.json"), &summary)?;
    io?;

    println!("{}", spec.name);
    println!(
        "  vehicle {} ({}), model ride3, {:.1} s simulated in {:.3} s wall with results written ({:.0}× real time)",
        vehicle.name,
        sc.vehicle.doc.file,
        simulated,
        wall,
        if wall > 0.0 {
            simulated / wall
        } else {
            f64::INFINITY
        }
    );
    let modes = model.modes();
    println!(
        "  modes: {}",
        modes
            .iter()
            .map(|m| format!(
                "{} {:.3} Hz (ζ {:.2})",
                m.dominant.name(),
                m.undamped_hz,
                m.damping_ratio
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  {:<22} {:>12} {:>12} {:>8}",
        "channel", "RMS", "peak", "unit"
    );
    for (c, s) in csv.channels.iter().zip(&csv.stats) {
        // The hull's motion and the hull points; wheel loads and the armament's channels are in
        // the CSV and summary.json (the armament has its own table below).
        let hull = tankdyn_ride::HULL_CHANNELS
            .iter()
            .any(|h| h.0 == c.name && c.name.starts_with("hull_"));
        let point = opts
            .points
            .iter()
            .any(|p| c.name == format!("{}_az", p.name));
        if !(hull || point) {
            continue;
        }
        println!(
            "  {:<22} {:>12.5e} {:>12.5e} {:>8}",
            c.name,
            s.rms(),
            s.peak(),
            c.unit
        );
    }
    if let Some(obj) = analysis.as_object() {
        for (name, a) in obj {
            let f = a["natural_frequency"]["frequency"].as_f64();
            let df = a["natural_frequency"]["resolution"].as_f64();
            let w = a["comfort"]["weighted_rms_wk"].as_f64();
            let p = a["comfort"]["absorbed_power_w"].as_f64();
            println!(
                "  {name}: PSD peak {} Hz (resolution {} Hz), Wk-weighted RMS {} m/s², absorbed power {} W",
                f.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into()),
                df.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into()),
                w.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into()),
                p.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into()),
            );
        }
    }
    if let Some(s) = &arm_summary {
        print_armament(s, ratio.as_deref());
    }
    for n in &plot_notes {
        println!("  note: {n}");
    }
    if let Ok(r) = &result {
        if r.lift_off_samples > 0 {
            println!(
                "  warning: a wheel load was negative in {} of {} samples (the linear model holds the wheel to the ground; in reality it would lift off)",
                r.lift_off_samples, r.samples
            );
        }
    }
    println!("  results: {}", out.display());
    result
        .map(|_| ())
        .with_context(|| format!("the run stopped; results so far are in {}", out.display()))
}

/// The stabilisation summary lines of `tankdyn run`.
fn print_armament(
    s: &tankdyn_armament::StabilisationSummary,
    ratio: Option<&[tankdyn_armament::RatioPoint]>,
) {
    println!(
        "  armament: stabiliser {}{}, statistics from t = {} s, threshold {} mrad",
        if s.stabiliser { "on" } else { "off" },
        match (s.feedforward_elevation, s.feedforward_azimuth) {
            (true, true) => ", feed-forward elevation + azimuth",
            (true, false) => ", feed-forward elevation",
            (false, true) => ", feed-forward azimuth",
            (false, false) => "",
        },
        s.settle,
        s.threshold_mrad
    );
    println!(
        "  {:<24} {:>10} {:>10} {:>10} {:>9}",
        "error [mrad]", "RMS", "peak", "mean", "within"
    );
    for (n, e) in [
        ("gun elevation", &s.gun_elev_error_mrad),
        ("gun azimuth", &s.gun_azim_error_mrad),
        ("muzzle elevation", &s.muzzle_elev_error_mrad),
        ("muzzle azimuth", &s.muzzle_azim_error_mrad),
        ("hull pitch at gun", &s.hull_pitch_at_gun_mrad),
        ("hull yaw", &s.hull_yaw_mrad),
    ] {
        println!(
            "  {:<24} {:>10.4} {:>10.4} {:>10.4} {:>8.1}%",
            n,
            e.rms,
            e.peak,
            e.mean,
            100.0 * e.within
        );
    }
    println!(
        "  stabilisation ratio (RMS hull pitch / RMS gun elevation error) {:.2}",
        s.elevation_ratio
    );
    if let Some(r) = ratio {
        println!("  stabilisation ratio vs frequency (hull pitch sine):");
        for p in r {
            println!(
                "    {:>7.3} Hz  disturbance {:>8.3} mrad  gun error {:>8.4} mrad  ratio {:>8.2} ({:>6.1} dB)",
                p.frequency, p.disturbance_mrad, p.error_mrad, p.ratio, p.ratio_db
            );
        }
    }
}

/// Spectra, natural frequency and ride-comfort figures of the vertical accelerations, and the
/// report plots. Returns the `analysis` section of `summary.json` and notes on what failed.
fn analyse(
    mem: &tankdyn_core::MemoryRecorder,
    fs: f64,
    out: &std::path::Path,
    plots: bool,
) -> (serde_json::Value, Vec<String>) {
    use tankdyn_plot::Trace;
    let mut notes = Vec::new();
    let mut section = serde_json::Map::new();
    let acc_channels: Vec<&Channel> = mem
        .channels
        .iter()
        .filter(|c| c.name == "hull_z_acc" || c.name.ends_with("_az"))
        .collect();
    let mut spectra = Vec::new();
    for c in &acc_channels {
        let Some(x) = mem.column(&c.name) else {
            continue;
        };
        let peak = tankdyn_signal::natural_frequency(&x, fs, (0.5, 5.0));
        let comfort = tankdyn_signal::comfort_metrics(&x, fs);
        let p = tankdyn_signal::spectral::WelchParams::with_nperseg(
            tankdyn_signal::spectral::auto_nperseg(x.len()),
        );
        if let Ok(sp) = tankdyn_signal::spectral::welch(&x, fs, &p) {
            spectra.push((c.name.clone(), sp));
        }
        section.insert(
            c.name.clone(),
            json!({
                "natural_frequency": peak.as_ref().ok(),
                "natural_frequency_band": [0.5, 5.0],
                "comfort": comfort.as_ref().ok(),
                "errors": [peak.err().map(|e| e.to_string()), comfort.err().map(|e| e.to_string())],
            }),
        );
    }
    if plots {
        let col = |n: &str| mem.column(n).unwrap_or_default();
        let (z, p, r) = (col("hull_z"), col("hull_pitch"), col("hull_roll"));
        let traces = [
            Trace {
                label: "hull_z",
                unit: "m",
                t: &mem.time,
                y: &z,
            },
            Trace {
                label: "hull_pitch",
                unit: "rad",
                t: &mem.time,
                y: &p,
            },
            Trace {
                label: "hull_roll",
                unit: "rad",
                t: &mem.time,
                y: &r,
            },
        ];
        if let Err(e) =
            tankdyn_plot::time_histories(&out.join("hull_motion.png"), "Hull motion", &traces)
        {
            notes.push(format!("hull_motion.png not written: {e}"));
        }
        let accs: Vec<(String, Vec<f64>)> = acc_channels
            .iter()
            .map(|c| (c.name.clone(), col(&c.name)))
            .collect();
        let traces: Vec<Trace> = accs
            .iter()
            .map(|(n, y)| Trace {
                label: n,
                unit: "m/s^2",
                t: &mem.time,
                y,
            })
            .collect();
        if let Err(e) = tankdyn_plot::time_histories(
            &out.join("accelerations.png"),
            "Vertical accelerations",
            &traces,
        ) {
            notes.push(format!("accelerations.png not written: {e}"));
        }
        psd_plot(out, &spectra, &mut notes);
    }
    (serde_json::Value::Object(section), notes)
}

/// `psd_vertical_acceleration.png` of the named spectra (a note instead when it cannot be
/// written; nothing when there are no spectra).
pub(crate) fn psd_plot<S: AsRef<str>>(
    out: &std::path::Path,
    spectra: &[(S, tankdyn_signal::spectral::Spectrum)],
    notes: &mut Vec<String>,
) {
    let series: Vec<tankdyn_plot::Series> = spectra
        .iter()
        .map(|(n, sp)| tankdyn_plot::Series {
            label: n.as_ref(),
            x: &sp.frequency,
            y: &sp.value,
        })
        .collect();
    if series.is_empty() {
        return;
    }
    if let Err(e) = tankdyn_plot::psd(
        &out.join("psd_vertical_acceleration.png"),
        "PSD of the vertical accelerations (Welch)",
        "m/s^2",
        &series,
    ) {
        notes.push(format!("psd_vertical_acceleration.png not written: {e}"));
    }
}
