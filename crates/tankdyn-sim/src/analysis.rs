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
/// report plots. Returns the analyses and notes on what failed.
pub fn analyse_ride(
    mem: &tankdyn_core::MemoryRecorder,
    fs: f64,
    out: &std::path::Path,
    plots: bool,
) -> (Vec<AccelerationAnalysis>, Vec<String>) {
    use tankdyn_plot::Trace;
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
        let col = |n: &str| mem.column(n).unwrap_or_default();
        let (z, p, r) = (col("hull.z"), col("hull.pitch"), col("hull.roll"));
        let traces = [
            Trace {
                label: "hull.z",
                unit: "m",
                t: &mem.time,
                y: &z,
            },
            Trace {
                label: "hull.pitch",
                unit: "rad",
                t: &mem.time,
                y: &p,
            },
            Trace {
                label: "hull.roll",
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
    (section, notes)
}

/// `psd_vertical_acceleration.png` of the named spectra (a note instead when it cannot be
/// written; nothing when there are no spectra).
pub fn psd_plot<S: AsRef<str>>(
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
