//! Time-domain statistics and spectral peak finding.

use serde::Serialize;

use crate::error::{Result, SignalError, check_finite};
use crate::spectral::{Scaling, Spectrum, WelchParams, auto_nperseg, welch};

/// Running statistics of one signal, updated sample by sample without keeping the history:
/// count, sum and sum of squares (mean and RMS about zero), min and max (peak |x|). The one
/// implementation of RMS/peak/mean in tankdyn: the slice functions below, the results
/// recorder and the run analyses use it.
///
/// Sums are accumulated in sample order, so `of(x)` gives exactly `Σx/n` and `√(Σx²/n)` as a
/// plain loop over `x` does. With no sample, every statistic is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningStats {
    n: u64,
    sum: f64,
    sum_sq: f64,
    min: f64,
    max: f64,
}

impl Default for RunningStats {
    fn default() -> Self {
        Self::new()
    }
}

impl RunningStats {
    pub const fn new() -> Self {
        Self {
            n: 0,
            sum: 0.0,
            sum_sq: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// The statistics of a whole slice.
    pub fn of(x: &[f64]) -> Self {
        let mut s = Self::new();
        for &v in x {
            s.push(v);
        }
        s
    }

    /// The statistics of the samples `x[k]` with `from <= t[k] <= to` [s].
    pub fn of_window(t: &[f64], x: &[f64], from: f64, to: f64) -> Self {
        let mut s = Self::new();
        for (&tk, &v) in t.iter().zip(x) {
            if tk >= from && tk <= to {
                s.push(v);
            }
        }
        s
    }

    /// Adds one sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.n
    }

    fn or_nan(&self, v: f64) -> f64 {
        if self.n == 0 { f64::NAN } else { v }
    }

    /// Arithmetic mean `Σx/n` [unit].
    pub fn mean(&self) -> f64 {
        self.or_nan(self.sum / self.n as f64)
    }

    /// Root mean square about zero `√(Σx²/n)` [unit].
    pub fn rms(&self) -> f64 {
        self.or_nan((self.sum_sq / self.n as f64).sqrt())
    }

    /// Largest absolute value `max |x|` [unit].
    pub fn peak(&self) -> f64 {
        self.or_nan(self.min.abs().max(self.max.abs()))
    }

    pub fn min(&self) -> f64 {
        self.or_nan(self.min)
    }

    pub fn max(&self) -> f64 {
        self.or_nan(self.max)
    }
}

/// Written as `{n, mean, rms, peak, min, max}` (NaN as JSON `null`).
impl Serialize for RunningStats {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut m = s.serialize_struct("RunningStats", 6)?;
        m.serialize_field("n", &self.n)?;
        m.serialize_field("mean", &self.mean())?;
        m.serialize_field("rms", &self.rms())?;
        m.serialize_field("peak", &self.peak())?;
        m.serialize_field("min", &self.min())?;
        m.serialize_field("max", &self.max())?;
        m.end()
    }
}

/// [`RunningStats`] of the samples inside a time window `from <= t <= to` [s], fed sample by
/// sample with their times (the statistics of a run after its settling time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStats {
    pub from: f64,
    pub to: f64,
    pub stats: RunningStats,
}

impl WindowStats {
    /// The window `from ..= to` [s] (`to = f64::INFINITY`: to the end).
    pub fn new(from: f64, to: f64) -> Self {
        Self {
            from,
            to,
            stats: RunningStats::new(),
        }
    }

    /// Adds sample `x` at time `t` [s] if it lies in the window.
    #[inline]
    pub fn push(&mut self, t: f64, x: f64) {
        if t >= self.from && t <= self.to {
            self.stats.push(x);
        }
    }
}

/// Root mean square `√(Σx²/n)` [unit] (about zero, not about the mean); NaN when empty.
pub fn rms(x: &[f64]) -> f64 {
    RunningStats::of(x).rms()
}

/// Largest absolute value `max |x|` [unit]; NaN when empty.
pub fn peak(x: &[f64]) -> f64 {
    RunningStats::of(x).peak()
}

/// Arithmetic mean [unit]; NaN when empty.
pub fn mean(x: &[f64]) -> f64 {
    RunningStats::of(x).mean()
}

/// Population standard deviation `√(Σ(x−x̄)²/n)` (numpy's default `ddof=0`) [unit].
pub fn std(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Crest factor `peak / rms` [-].
pub fn crest_factor(x: &[f64]) -> f64 {
    let r = RunningStats::of(x);
    r.peak() / r.rms()
}

/// Percentiles `ps` [%] (each 0 ..= 100) of `x` by linear interpolation between order
/// statistics: with `x` sorted ascending and `h = (n − 1)·p/100`, the value
/// `x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋ + 1] − x[⌊h⌋])` (Hyndman & Fan's definition 7, numpy's default
/// `method="linear"`). Sorts `x` in place (no allocation besides the result). Errors on an
/// empty or non-finite `x` or a percentile outside 0 ..= 100.
pub fn percentiles(x: &mut [f64], ps: &[f64]) -> Result<Vec<f64>> {
    check_finite(x)?;
    if let Some(p) = ps.iter().find(|p| !(0.0..=100.0).contains(*p)) {
        return Err(SignalError::InvalidParameter {
            name: "percentile",
            rule: format!("must be from 0 to 100 [%], not {p}"),
        });
    }
    x.sort_unstable_by(f64::total_cmp);
    let n = x.len();
    Ok(ps
        .iter()
        .map(|p| {
            let h = (n - 1) as f64 * p / 100.0;
            let k = (h.floor() as usize).min(n - 1);
            let next = x[(k + 1).min(n - 1)];
            x[k] + (h - k as f64) * (next - x[k])
        })
        .collect())
}

/// The usual time-domain statistics of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    /// Largest absolute value.
    pub peak: f64,
    pub min: f64,
    pub max: f64,
    pub crest_factor: f64,
}

/// All statistics at once; errors on an empty or non-finite signal.
pub fn stats(x: &[f64]) -> Result<Stats> {
    check_finite(x)?;
    let r = RunningStats::of(x);
    Ok(Stats {
        n: x.len(),
        mean: r.mean(),
        std: std(x),
        rms: r.rms(),
        peak: r.peak(),
        min: r.min(),
        max: r.max(),
        crest_factor: r.peak() / r.rms(),
    })
}

fn check_band(band: (f64, f64)) -> Result<()> {
    let (lo, hi) = band;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(SignalError::InvalidParameter {
            name: "band",
            rule: format!("must be 0 <= low < high, finite [Hz] (got {lo} .. {hi})"),
        });
    }
    Ok(())
}

/// RMS in the band `lo ≤ f ≤ hi` from a density PSD: `√(Σ_{k in band} P_k·Δf)` [unit]
/// (rectangle rule on the Welch grid; over the whole grid this is the variance, Parseval).
pub fn band_rms(s: &Spectrum, band: (f64, f64)) -> Result<f64> {
    check_band(band)?;
    if s.scaling != Scaling::Density {
        return Err(SignalError::InvalidParameter {
            name: "scaling",
            rule: "band RMS needs a density PSD".into(),
        });
    }
    let df = s.resolution();
    let p: f64 = s
        .frequency
        .iter()
        .zip(&s.value)
        .filter(|(f, _)| **f >= band.0 && **f <= band.1)
        .map(|(_, v)| v * df)
        .sum();
    Ok(p.sqrt())
}

/// A spectral peak.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Peak frequency refined by log-parabolic (Gaussian) interpolation through the largest
    /// bin and its two neighbours [Hz].
    pub frequency: f64,
    /// Frequency of the largest bin in the band [Hz].
    pub bin_frequency: f64,
    /// Estimate at the largest bin [unit²/Hz or unit²].
    pub value: f64,
    /// Bin spacing of the spectrum it was found on, `fs/nfft` [Hz].
    pub resolution: f64,
    /// Index of the largest bin.
    pub index: usize,
    /// False when the peak lies at the edge of the grid and could not be interpolated.
    pub refined: bool,
}

/// The largest bin of `s` with `lo ≤ f ≤ hi`, refined by interpolation.
pub fn find_peak(s: &Spectrum, band: (f64, f64)) -> Result<Peak> {
    check_band(band)?;
    let df = s.resolution();
    let mut best: Option<usize> = None;
    for (k, (f, v)) in s.frequency.iter().zip(&s.value).enumerate() {
        if *f >= band.0 && *f <= band.1 && best.is_none_or(|b| *v > s.value[b]) {
            best = Some(k);
        }
    }
    let Some(k) = best else {
        return Err(SignalError::InvalidParameter {
            name: "band",
            rule: format!(
                "contains no frequency bin (grid 0 .. {} Hz, step {df} Hz)",
                s.frequency.last().copied().unwrap_or(0.0)
            ),
        });
    };
    let mut frequency = s.frequency[k];
    let mut refined = false;
    if k > 0 && k + 1 < s.value.len() {
        let (a, b, c) = (s.value[k - 1], s.value[k], s.value[k + 1]);
        let delta = if a > 0.0 && b > 0.0 && c > 0.0 {
            let (la, lb, lc) = (a.ln(), b.ln(), c.ln());
            let den = la - 2.0 * lb + lc;
            if den < 0.0 {
                0.5 * (la - lc) / den
            } else {
                0.0
            }
        } else {
            let den = a - 2.0 * b + c;
            if den < 0.0 { 0.5 * (a - c) / den } else { 0.0 }
        };
        frequency = (k as f64 + delta.clamp(-0.5, 0.5)) * df;
        refined = true;
    }
    Ok(Peak {
        frequency,
        bin_frequency: s.frequency[k],
        value: s.value[k],
        resolution: df,
        index: k,
        refined,
    })
}

/// Dominant (natural) frequency of `x` sampled at `fs` [Hz] within `band` [Hz]: the peak of a
/// Welch PSD (Hann, 50 % overlap, constant detrend, `nperseg` = [`auto_nperseg`]).
pub fn natural_frequency(x: &[f64], fs: f64, band: (f64, f64)) -> Result<Peak> {
    let p = WelchParams::with_nperseg(auto_nperseg(x.len()));
    natural_frequency_with(x, fs, band, &p)
}

/// As [`natural_frequency`] with explicit Welch parameters.
pub fn natural_frequency_with(
    x: &[f64],
    fs: f64,
    band: (f64, f64),
    p: &WelchParams,
) -> Result<Peak> {
    let s = welch(x, fs, p)?;
    find_peak(&s, band)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_linearly_between_order_statistics() {
        // Sorted: 1 1 3 4 5; h = 4·p/100. Hand values (numpy.percentile gives the same):
        // p0 → 1, p10 (h 0.4) → 1, p30 (h 1.2) → 1 + 0.2·2 = 1.4, p50 (h 2) → 3,
        // p95 (h 3.8) → 4 + 0.8·1 = 4.8, p100 → 5.
        let mut x = [3.0, 1.0, 4.0, 1.0, 5.0];
        let p = percentiles(&mut x, &[0.0, 10.0, 30.0, 50.0, 95.0, 100.0]).unwrap();
        let want = [1.0, 1.0, 1.4, 3.0, 4.8, 5.0];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(
            percentiles(&mut [2.5], &[0.0, 50.0, 100.0]).unwrap(),
            [2.5; 3]
        );
        for bad in [120.0, -1.0, f64::NAN] {
            assert!(percentiles(&mut [1.0, 2.0], &[bad]).is_err(), "{bad}");
        }
        assert!(percentiles(&mut [], &[50.0]).is_err());
        assert!(percentiles(&mut [1.0, f64::NAN], &[50.0]).is_err());
    }

    /// The running statistics equal the two-pass definitions bit for bit (sums in sample
    /// order), over a window too; empty ones are NaN.
    #[test]
    fn running_statistics_match_their_definitions() {
        let x: Vec<f64> = (0..1000)
            .map(|k| (0.37 * k as f64).sin() * 3.0 + 0.2 * (k % 7) as f64 - 0.5)
            .collect();
        let r = RunningStats::of(&x);
        let n = x.len() as f64;
        let mut sum = 0.0;
        let mut sq = 0.0;
        for v in &x {
            sum += v;
            sq += v * v;
        }
        assert_eq!(r.count(), 1000);
        assert_eq!(r.mean(), sum / n);
        assert_eq!(r.rms(), (sq / n).sqrt());
        assert_eq!(r.peak(), x.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        assert_eq!(r.min(), x.iter().copied().fold(f64::INFINITY, f64::min));
        assert_eq!(r.max(), x.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        // a window: samples at t = k/100 s with 2 <= t <= 5
        let t: Vec<f64> = (0..1000).map(|k| k as f64 / 100.0).collect();
        let w = RunningStats::of_window(&t, &x, 2.0, 5.0);
        assert_eq!(w, RunningStats::of(&x[200..=500]));
        let mut ws = WindowStats::new(2.0, 5.0);
        for (tk, v) in t.iter().zip(&x) {
            ws.push(*tk, *v);
        }
        assert_eq!(ws.stats, w);
        // a negative peak and a constant signal
        let r = RunningStats::of(&[1.0, -4.0, 2.0]);
        assert_eq!((r.peak(), r.min(), r.max()), (4.0, -4.0, 2.0));
        assert_eq!(RunningStats::of(&[2.5; 9]).rms(), 2.5);
        let e = RunningStats::new();
        assert!(e.mean().is_nan() && e.rms().is_nan() && e.peak().is_nan() && e.min().is_nan());
        assert!(rms(&[]).is_nan() && peak(&[]).is_nan() && mean(&[]).is_nan());
        let j = serde_json::to_value(RunningStats::of(&[3.0, -4.0])).unwrap();
        assert_eq!(j["n"], 2);
        assert_eq!(j["peak"], 4.0);
        assert_eq!(j["rms"], (12.5f64).sqrt());
        assert!(serde_json::to_value(e).unwrap()["mean"].is_null());
    }

    #[test]
    fn statistics_of_a_known_vector() {
        let x = [1.0, -3.0, 2.0, 0.0];
        let s = stats(&x).unwrap();
        assert_eq!(s.peak, 3.0);
        assert!((s.rms - (14.0f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.mean, 0.0);
        assert!((s.std - s.rms).abs() < 1e-15);
        assert!((s.crest_factor - 3.0 / 3.5f64.sqrt()).abs() < 1e-15);
        assert_eq!((s.min, s.max), (-3.0, 2.0));
        assert!(stats(&[]).is_err());
        assert!(stats(&[1.0, f64::INFINITY]).is_err());
    }

    #[test]
    fn sinusoid_peak_frequency_and_band_rms() {
        let fs = 100.0;
        let f0 = 1.537; // not on a bin
        let a = 0.8;
        let n = 60_000;
        let x: Vec<f64> = (0..n)
            .map(|i| a * (2.0 * std::f64::consts::PI * f0 * i as f64 / fs).sin())
            .collect();
        let p = natural_frequency(&x, fs, (0.5, 5.0)).unwrap();
        assert!(p.refined);
        assert!((p.frequency - f0).abs() < 0.1 * p.resolution, "{p:?}");
        assert!((p.bin_frequency - f0).abs() <= 0.5 * p.resolution + 1e-12);
        // Band RMS around the line recovers A/√2 (Hann leakage stays within a few bins).
        let s = welch(&x, fs, &WelchParams::with_nperseg(auto_nperseg(n))).unwrap();
        let r = band_rms(&s, (1.0, 2.0)).unwrap();
        assert!((r / (a / 2f64.sqrt()) - 1.0).abs() < 0.01, "{r}");
        assert!(find_peak(&s, (60.0, 70.0)).is_err());
        assert!(find_peak(&s, (3.0, 2.0)).is_err());
    }
}
