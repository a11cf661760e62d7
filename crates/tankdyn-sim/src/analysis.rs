//! Analyses of a run's samples: spectra, natural frequencies and ISO 2631-1 comfort figures
//! of the vertical accelerations, and the report plots.

use serde_json::json;
use tankdyn_core::Channel;

/// Frequency band searched for a natural frequency in an acceleration spectrum [Hz].
pub const NATURAL_FREQUENCY_BAND: (f64, f64) = (0.5, 5.0);

/// The natural frequency and ISO 2631-1 comfort figures of one vertical acceleration.
#[derive(Debug, Clone)]
pub struct AccelerationAnalysis {
    pub channel: String,
    pub natural_frequency: Result<tankdyn_signal::Peak, String>,
    pub comfort: Result<tankdyn_signal::ComfortReport, String>,
}

impl AccelerationAnalysis {
    /// The entry of the `analysis` section of `summary.json`.
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "natural_frequency": self.natural_frequency.as_ref().ok(),
            "natural_frequency_band": [NATURAL_FREQUENCY_BAND.0, NATURAL_FREQUENCY_BAND.1],
            "comfort": self.comfort.as_ref().ok(),
            "errors": [self.natural_frequency.as_ref().err(), self.comfort.as_ref().err()],
        })
    }
}

/// Spectra, natural frequency and ride-comfort figures of the vertical accelerations, and the
/// report plots (`caption`: what the run is, [`crate::results::caption`], in every title;
/// `armament`: [`crate::results::armament_caption`]).
/// Returns the analyses and notes on what failed.
pub fn analyse_ride(
    mem: &tankdyn_core::MemoryRecorder,
    fs: f64,
    out: &std::path::Path,
    plots: bool,
    caption: &str,
    armament: &str,
) -> (Vec<AccelerationAnalysis>, Vec<String>) {
    let mut notes = Vec::new();
    let mut section = Vec::new();
    let acc_channels: Vec<&Channel> = mem
        .channels
        .iter()
        .filter(|c| c.name == "hull.z_acc" || c.name.ends_with(".az"))
        .collect();
    let mut spectra = Vec::new();
    for c in &acc_channels {
        let Some(x) = mem.column(&c.name) else {
            continue;
        };
        let peak = tankdyn_signal::natural_frequency(&x, fs, NATURAL_FREQUENCY_BAND);
        let comfort = tankdyn_signal::comfort_metrics(&x, fs);
        let p = tankdyn_signal::spectral::WelchParams::with_nperseg(
            tankdyn_signal::spectral::auto_nperseg(x.len()),
        );
        if let Ok(sp) = tankdyn_signal::spectral::welch(&x, fs, &p) {
            spectra.push((c.name.clone(), sp));
        }
        section.push(AccelerationAnalysis {
            channel: c.name.clone(),
            natural_frequency: peak.map_err(|e| e.to_string()),
            comfort: comfort.map_err(|e| e.to_string()),
        });
    }
    if plots {
        let acc: Vec<&str> = acc_channels.iter().map(|c| c.name.as_str()).collect();
        time_plot(
            mem,
            &["hull.z", "hull.pitch", "hull.roll"],
            &out.join("hull_motion.png"),
            &format!("Hull motion — {caption}"),
            &mut notes,
        );
        time_plot(
            mem,
            &acc,
            &out.join("accelerations.png"),
            &format!("Vertical accelerations — {caption}"),
            &mut notes,
        );
        psd_plot(out, &spectra, caption, &mut notes);
        armament_plot(mem, out, caption, armament, &mut notes);
    }
    (section, notes)
}

/// A time-history figure of the channels `names` of `mem` that it has (one panel each, with
/// the unit `mem` gives; none of them: no file); a note when it cannot be written.
pub fn time_plot(
    mem: &tankdyn_core::MemoryRecorder,
    names: &[&str],
    path: &std::path::Path,
    title: &str,
    notes: &mut Vec<String>,
) {
    let cols: Vec<(&Channel, Vec<f64>)> = names
        .iter()
        .filter_map(|n| {
            let c = mem.channels.iter().find(|c| c.name == *n)?;
            Some((c, mem.column(n)?))
        })
        .collect();
    if cols.is_empty() {
        return;
    }
    let traces: Vec<tankdyn_plot::Trace> = cols
        .iter()
        .map(|(c, y)| tankdyn_plot::Trace {
            label: &c.name,
            unit: &c.unit,
            t: &mem.time,
            y,
        })
        .collect();
    if let Err(e) = tankdyn_plot::time_histories(path, title, &traces) {
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        notes.push(format!("{name} not written: {e}"));
    }
}

/// The armament's errors (gun and muzzle, elevation and azimuth) and the hull pitch at the
/// gun they reject, in mrad, as `armament.png` — when the run carries the armament
/// (`setting`: [`crate::results::armament_caption`]).
pub fn armament_plot(
    mem: &tankdyn_core::MemoryRecorder,
    out: &std::path::Path,
    caption: &str,
    setting: &str,
    notes: &mut Vec<String>,
) {
    if mem.index("gun_elev_error_mrad").is_none() {
        return;
    }
    time_plot(
        mem,
        &[
            "gun_elev_error_mrad",
            "gun_azim_error_mrad",
            "muzzle_elev_error_mrad",
            "muzzle_azim_error_mrad",
            "hull_pitch_at_gun_mrad",
        ],
        &out.join("armament.png"),
        &format!("Armament errors ({setting}) — {caption}"),
        notes,
    );
}

/// `psd_vertical_acceleration.png` of the named spectra (a note instead when it cannot be
/// written; nothing when there are no spectra).
pub fn psd_plot<S: AsRef<str>>(
    out: &std::path::Path,
    spectra: &[(S, tankdyn_signal::spectral::Spectrum)],
    caption: &str,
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
        &format!("PSD of the vertical accelerations (Welch) — {caption}"),
        "m/s^2",
        &series,
    ) {
        notes.push(format!("psd_vertical_acceleration.png not written: {e}"));
    }
}
