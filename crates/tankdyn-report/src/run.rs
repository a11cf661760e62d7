//! A run's part of the report: its results folder read back (summary.json, timeseries.csv,
//! poses.bin through tankdyn-sim's readers), its tables, and its series for the plots.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use tankdyn_sim::summary::Summary;
use tankdyn_sim::{Result, SimError};

use crate::html::{Table, esc, jnum, num};

/// One run, read back from its results folder.
pub struct Run {
    pub folder: PathBuf,
    /// The run's name in legends (the folder's name unless given).
    pub label: String,
    pub summary: Summary,
    /// Sample times [s] and rate [Hz] of timeseries.csv (empty when the run wrote none).
    pub time: Vec<f64>,
    pub fs: f64,
    /// Channel name, unit, samples.
    pub columns: Vec<(String, String, Vec<f64>)>,
    pub poses: Option<tankdyn_sim::poses::Poses>,
}

impl Run {
    pub fn column(&self, name: &str) -> Option<&(String, String, Vec<f64>)> {
        self.columns.iter().find(|c| c.0 == name)
    }

    pub fn section(&self, name: &str) -> &Value {
        self.summary.sections.get(name).unwrap_or(&Value::Null)
    }

    /// Scenario name as run.
    pub fn title(&self) -> String {
        let name = self.summary.scenario.spec["name"]
            .as_str()
            .unwrap_or("run")
            .to_string();
        if self.summary.scenario.overrides.is_empty() {
            name
        } else {
            format!(
                "{name} — with {}",
                self.summary.scenario.overrides.join(", ")
            )
        }
    }

    /// Where spectra start [s]: the multibody analysis window's start, else 0.
    pub fn analysis_from(&self) -> f64 {
        self.section("analysis")["from"].as_f64().unwrap_or(0.0)
    }

    /// Samples of `name` from time `from` on, and the rate.
    pub fn window(&self, name: &str, from: f64) -> Option<&[f64]> {
        let c = self.column(name)?;
        let i0 = self.time.iter().position(|t| *t >= from - 1e-9)?;
        Some(&c.2[i0..])
    }

    /// Welch PSD of `name` from `from` on, with the segment length the run's own analysis
    /// uses (ride: `auto_nperseg`; multibody: `default_nperseg`).
    pub fn psd(&self, name: &str, from: f64) -> Option<tankdyn_signal::spectral::Spectrum> {
        let x = self.window(name, from)?;
        if x.len() < 16 || !(self.fs > 0.0) {
            return None;
        }
        let nperseg = if self.summary.model == "multibody" {
            tankdyn_sim::multibody::default_nperseg(x.len())
        } else {
            tankdyn_signal::spectral::auto_nperseg(x.len())
        };
        tankdyn_signal::spectral::welch(
            x,
            self.fs,
            &tankdyn_signal::spectral::WelchParams::with_nperseg(nperseg),
        )
        .ok()
    }

    /// The frequencies to mark on spectra: the ride model's modes, or the multibody run's
    /// bounce and pitch (PSD peaks of the hull rates).
    pub fn mode_marks(&self) -> Vec<(f64, String)> {
        let mut m = Vec::new();
        if let Some(modes) = self.section("modes").as_array() {
            for x in modes {
                if let Some(f) = x["undamped_hz"].as_f64() {
                    m.push((
                        f,
                        format!("{} {:.2} Hz", x["dominant"].as_str().unwrap_or("mode"), f),
                    ));
                }
            }
        }
        let a = self.section("analysis");
        for (key, what) in [("bounce_psd", "bounce"), ("pitch_psd", "pitch")] {
            if let Some(f) = a[key]["frequency"].as_f64() {
                m.push((f, format!("{what} {f:.2} Hz")));
            }
        }
        m
    }
}

/// Reads the results folder `folder` (bad input when it is not one); its samples from
/// `samples` when given (the run's own, in memory: a report then does not read
/// timeseries.csv back), else from timeseries.csv.
pub fn load(
    folder: &Path,
    label: Option<&str>,
    samples: Option<&tankdyn_core::MemoryRecorder>,
) -> Result<Run> {
    let sp = folder.join("summary.json");
    let text = std::fs::read_to_string(&sp)
        .map_err(|e| SimError::input(format!("cannot read {}: {e}", sp.display())))?;
    let bad = |e: serde_json::Error| {
        SimError::input(format!(
            "{}: not the summary.json of a tankdyn run: {e}",
            sp.display()
        ))
    };
    // A multibody run's summary.json of schema 2 writes the key `model` twice: the model
    // kind, then the section (bodies, DOF, …) that schema 3 calls `structure`; a JSON parser
    // keeps the last. The section is kept as `structure` and the kind restored (as Python's
    // read_summary does).
    let mut v: Value = serde_json::from_str(&text).map_err(bad)?;
    if let Some(section) = v.get("model").filter(|m| m.is_object()).cloned() {
        v["structure"] = section;
        v["model"] = json!("multibody");
    }
    let summary: Summary = serde_json::from_value(v).map_err(bad)?;
    let csv = folder.join("timeseries.csv");
    let (time, fs, columns) = if let Some(m) = samples.filter(|m| m.time.len() >= 2) {
        let n = m.time.len();
        let fs = (n - 1) as f64 / (m.time[n - 1] - m.time[0]);
        let cols = m
            .channels
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let k = m.channels.len();
                (
                    c.name.clone(),
                    c.unit.clone(),
                    (0..n).map(|i| m.data[i * k + j]).collect(),
                )
            })
            .collect();
        (m.time.clone(), fs, cols)
    } else if csv.is_file() && summary.samples >= 2 {
        // as the run keeps them in memory: without the track pins' tensions
        let names: Vec<String> = summary
            .channels
            .iter()
            .map(|c| c.name.clone())
            .filter(|n| !tankdyn_sim::multibody::is_pin_tension(n))
            .collect();
        let t = tankdyn_sim::table::read_table(
            &csv,
            &names,
            &tankdyn_sim::table::TimeSource::Column(None),
        )?;
        let cols = t
            .columns
            .into_iter()
            .map(|c| (c.name, c.unit, c.values))
            .collect();
        (t.time, t.fs, cols)
    } else {
        (Vec::new(), 0.0, Vec::new())
    };
    let pp = folder.join(tankdyn_sim::poses::FILE);
    let poses = if pp.is_file() {
        Some(tankdyn_sim::poses::read(&pp)?)
    } else {
        None
    };
    let label = crate::folder_label(folder, label);
    Ok(Run {
        folder: folder.to_path_buf(),
        label,
        summary,
        time,
        fs,
        columns,
        poses,
    })
}

/// Key–value rows of a JSON object, nested objects flattened to `a.b` (arrays of numbers
/// written as lists; other arrays left out).
fn flat(prefix: &str, v: &Value, rows: &mut Vec<(String, String)>, depth: usize) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                if depth < 3 {
                    flat(&key, x, rows, depth + 1);
                }
            }
        }
        Value::Array(a) if a.iter().all(Value::is_number) && a.len() <= 8 => rows.push((
            prefix.to_string(),
            a.iter().map(jnum).collect::<Vec<_>>().join(", "),
        )),
        Value::Number(_) => rows.push((prefix.to_string(), jnum(v))),
        Value::String(s) => rows.push((prefix.to_string(), s.clone())),
        Value::Bool(b) => rows.push((prefix.to_string(), b.to_string())),
        _ => {}
    }
}

fn kv_table(v: &Value) -> Option<String> {
    let mut rows = Vec::new();
    flat("", v, &mut rows, 0);
    if rows.is_empty() {
        return None;
    }
    let mut t = Table::new(&["", ""]);
    for (k, x) in rows {
        t.row(&[k, x]);
    }
    Some(t.html())
}

/// The static tables of a run (its section of the page).
pub fn tables(r: &Run, id: &str) -> String {
    let s = &r.summary;
    let mut h = format!(
        "<section class=\"td-run\" id=\"{id}\"><h2>{}</h2>",
        esc(&format!("{} ({})", r.title(), r.label))
    );
    let mut t = Table::new(&["", ""]);
    t.row(&["results folder".into(), r.folder.display().to_string()]);
    t.row(&["scenario file".into(), s.scenario.file.clone()]);
    if !s.scenario.overrides.is_empty() {
        t.row(&["overrides (--set)".into(), s.scenario.overrides.join(", ")]);
    }
    t.row(&["model".into(), s.model.clone()]);
    t.row(&[
        "status".into(),
        match &s.error {
            Some(e) => format!("{} — {e}", s.status.name()),
            None => s.status.name().to_string(),
        },
    ]);
    t.row(&[
        "simulated / wall time".into(),
        format!(
            "{} s / {} s{}",
            num(s.simulated_time),
            num(s.wall_time),
            s.real_time_factor
                .map(|f| format!(" ({}× real time)", num(f)))
                .unwrap_or_default()
        ),
    ]);
    t.row(&[
        "samples".into(),
        format!("{} ({} Hz)", s.samples, num(r.fs)),
    ]);
    t.row(&["tankdyn".into(), s.tankdyn_version.clone()]);
    h.push_str("<h3>Scenario</h3>");
    h.push_str(&t.html());

    h.push_str("<h3>Vehicle</h3>");
    let mut v = Table::new(&["", ""]);
    v.row(&["vehicle".into(), s.vehicle.name.clone()]);
    v.row(&["file".into(), s.vehicle.file.clone()]);
    match &s.vehicle.provenance {
        Some(p) => {
            v.row(&[
                "provenance of its values".into(),
                tankdyn_core::Status::ALL
                    .iter()
                    .map(|st| (st.name(), p.counts.get(st.name()).copied().unwrap_or(0)))
                    .filter(|(k, n)| *n > 0 || ["FIRM", "EST", "CALIBRATED"].contains(k))
                    .map(|(k, n)| format!("{n} {k}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            ]);
            for (key, src) in &p.calibrated {
                v.row(&[format!("CALIBRATED {key}"), src.clone()]);
            }
        }
        None => {
            v.row(&[
                "provenance".into(),
                "not recorded (a summary.json of an earlier tankdyn)".into(),
            ]);
        }
    }
    h.push_str(&v.html());

    // modes
    if let Some(modes) = r.section("modes").as_array() {
        let mut m = Table::new(&[
            "mode",
            "undamped [Hz]",
            "damped [Hz]",
            "damping ratio",
            "bounce / pitch / roll energy",
        ]);
        for x in modes {
            let e = &x["energy_share"];
            m.row(&[
                x["dominant"].as_str().unwrap_or("").to_string(),
                jnum(&x["undamped_hz"]),
                jnum(&x["damped_hz"]),
                jnum(&x["damping_ratio"]),
                format!(
                    "{} / {} / {}",
                    jnum(&e["bounce"]),
                    jnum(&e["pitch"]),
                    jnum(&e["roll"])
                ),
            ]);
        }
        h.push_str("<h3>Modes of the ride model</h3>");
        h.push_str(&m.html());
    }
    let a = r.section("analysis");
    if s.model == "multibody" {
        let mut m = Table::new(&["", "frequency [Hz]", "resolution [Hz]", "segments"]);
        for (key, what) in [
            ("bounce_psd", "bounce (hull z rate PSD peak)"),
            ("pitch_psd", "pitch (pitch rate PSD peak)"),
            ("above_wheel1_psd", "above_wheel_1.az PSD peak"),
        ] {
            let p = &a[key];
            if p.is_object() {
                m.row(&[
                    what.into(),
                    jnum(&p["frequency"]),
                    jnum(&p["resolution"]),
                    jnum(&p["segments"]),
                ]);
            }
        }
        if !m.is_empty() {
            h.push_str("<h3>Hull modes from the run's spectra</h3>");
            h.push_str(&m.html());
        }
    }

    // statistics
    let mut st = Table::new(&["channel", "unit", "RMS", "peak", "mean", "min", "max"]);
    for (name, c) in &s.statistics {
        st.row(&[
            name.clone(),
            c.unit.clone(),
            num(c.rms),
            num(c.peak),
            num(c.mean),
            num(c.min),
            num(c.max),
        ]);
    }
    if !st.is_empty() {
        h.push_str(&format!(
            "<details><summary><h3>Statistics of every channel ({})</h3></summary>{}</details>",
            s.statistics.len(),
            st.html()
        ));
    }

    // comfort and natural frequency of the vertical accelerations (ride)
    if s.model != "multibody" {
        if let Some(o) = a.as_object() {
            let mut c = Table::new(&[
                "channel",
                "PSD peak [Hz]",
                "resolution [Hz]",
                "Wk-weighted RMS [m/s²]",
                "absorbed power [W]",
                "VDV [m/s^1.75]",
                "crest factor",
            ]);
            for (ch, x) in o {
                let f = &x["natural_frequency"];
                let k = &x["comfort"];
                c.row(&[
                    ch.clone(),
                    jnum(&f["frequency"]),
                    jnum(&f["resolution"]),
                    jnum(&k["weighted_rms_wk"]),
                    jnum(&k["absorbed_power_w"]),
                    jnum(&k["vdv_wk"]),
                    jnum(&k["crest_factor_wk"]),
                ]);
            }
            if !c.is_empty() {
                h.push_str("<h3>Vertical accelerations: natural frequency and ride comfort (ISO 2631-1)</h3>");
                h.push_str(&c.html());
            }
        }
    } else if let Some(t) = kv_table(a) {
        h.push_str("<h3>Analysis</h3>");
        h.push_str(&t);
    }

    // armament
    let arm = r.section("armament");
    if let Some(sm) = arm["summary"].as_object() {
        let mut e = Table::new(&["error [mrad]", "RMS", "peak", "mean", "within threshold"]);
        for (key, what) in [
            ("gun_elev_error_mrad", "gun elevation"),
            ("gun_azim_error_mrad", "gun azimuth"),
            ("muzzle_elev_error_mrad", "muzzle elevation"),
            ("muzzle_azim_error_mrad", "muzzle azimuth"),
            ("hull_pitch_at_gun_mrad", "hull pitch at gun"),
            ("hull_yaw_mrad", "hull yaw"),
        ] {
            if let Some(x) = sm.get(key) {
                e.row(&[
                    what.into(),
                    jnum(&x["rms"]),
                    jnum(&x["peak"]),
                    jnum(&x["mean"]),
                    x["within"]
                        .as_f64()
                        .map(|w| format!("{:.1} %", 100.0 * w))
                        .unwrap_or_default(),
                ]);
            }
        }
        h.push_str(&format!(
            "<h3>Armament</h3><p>stabiliser {}, statistics from t = {} s, threshold {} mrad; stabilisation ratio (RMS hull pitch / RMS gun elevation error) {}</p>",
            if sm.get("stabiliser").and_then(Value::as_bool) == Some(true) {
                "on"
            } else {
                "off"
            },
            jnum(&sm["settle"]),
            jnum(&sm["threshold_mrad"]),
            jnum(&sm["elevation_ratio"]),
        ));
        h.push_str(&e.html());
        if let Some(pts) = arm["stabilisation_ratio"].as_array() {
            let mut q = Table::new(&[
                "frequency [Hz]",
                "disturbance [mrad]",
                "gun error [mrad]",
                "ratio",
                "ratio [dB]",
            ]);
            for p in pts {
                q.row(&[
                    jnum(&p["frequency"]),
                    jnum(&p["disturbance_mrad"]),
                    jnum(&p["error_mrad"]),
                    jnum(&p["ratio"]),
                    jnum(&p["ratio_db"]),
                ]);
            }
            h.push_str("<h4>Stabilisation ratio against frequency (hull pitch sine)</h4>");
            h.push_str(&q.html());
        }
    }
    // the multibody model and solver
    if s.model == "multibody" {
        let mut rows = json!({});
        for k in ["structure", "drive", "settle", "run"] {
            rows[k] = r.section(k).clone();
        }
        if let Some(t) = kv_table(&rows) {
            h.push_str(&format!(
                "<details><summary><h3>Multibody model, drive, settling and solver</h3></summary>{t}</details>"
            ));
        }
    }
    let mut notes: Vec<String> = r
        .section("notes")
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(Value::as_str)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    let pins = s
        .channels
        .iter()
        .filter(|c| tankdyn_sim::multibody::is_pin_tension(&c.name))
        .count();
    if pins > 0 {
        notes.push(format!(
            "the {pins} track-pin tension channels are in timeseries.csv and the statistics table, not in the plots (`tankdyn plot`)"
        ));
    }
    if !notes.is_empty() {
        h.push_str("<h3>Notes</h3><ul>");
        for n in &notes {
            h.push_str(&format!("<li>{}</li>", esc(n)));
        }
        h.push_str("</ul>");
    }
    h.push_str("</section>");
    h
}
