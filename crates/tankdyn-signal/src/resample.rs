//! Time bases: checking, linear resampling onto a uniform grid, and the time offset between
//! two records by cross-correlation with sub-sample refinement.

use realfft::RealFftPlanner;
use serde::Serialize;

use crate::error::{Result, SignalError, check_finite, check_fs};

/// What a time vector looks like.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeBase {
    pub start: f64,
    pub end: f64,
    /// Mean sample rate `(n−1)/(end−start)` [Hz].
    pub fs: f64,
    /// Largest deviation of a step from the mean step, relative to the mean step [-].
    pub jitter: f64,
}

/// Checks that `t` [s] is finite and strictly increasing and describes it.
pub fn time_base(t: &[f64]) -> Result<TimeBase> {
    check_finite(t)?;
    if t.len() < 2 {
        return Err(SignalError::TooShort {
            what: "a time base",
            needed: 2,
            got: t.len(),
        });
    }
    for i in 1..t.len() {
        if t[i] <= t[i - 1] {
            return Err(SignalError::NonMonotonicTime {
                index: i,
                previous: t[i - 1],
                value: t[i],
            });
        }
    }
    let n = t.len();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let jitter = t
        .windows(2)
        .map(|w| ((w[1] - w[0]) - dt).abs() / dt)
        .fold(0.0, f64::max);
    Ok(TimeBase {
        start: t[0],
        end: t[n - 1],
        fs: 1.0 / dt,
        jitter,
    })
}

/// Linear interpolation of `(t, x)` at the times `tq` [s]; `tq` outside `[t0, tn]` takes the
/// end values. `t` must be strictly increasing and `tq` non-decreasing.
pub fn interp_linear(t: &[f64], x: &[f64], tq: &[f64]) -> Result<Vec<f64>> {
    if t.len() != x.len() {
        return Err(SignalError::LengthMismatch {
            a: t.len(),
            b: x.len(),
        });
    }
    time_base(t)?;
    check_finite(x)?;
    let n = t.len();
    let mut j = 0usize;
    let mut out = Vec::with_capacity(tq.len());
    for &q in tq {
        if q <= t[0] {
            out.push(x[0]);
            continue;
        }
        if q >= t[n - 1] {
            out.push(x[n - 1]);
            continue;
        }
        if t[j] > q {
            j = 0;
        }
        while t[j + 1] < q {
            j += 1;
        }
        let u = (q - t[j]) / (t[j + 1] - t[j]);
        out.push(x[j] + u * (x[j + 1] - x[j]));
    }
    Ok(out)
}

/// The uniform grid `start + k/fs` [s] covering `[start, end]`.
pub fn uniform_grid(start: f64, end: f64, fs: f64) -> Result<Vec<f64>> {
    check_fs(fs)?;
    if !(start.is_finite() && end.is_finite() && end > start) {
        return Err(SignalError::InvalidParameter {
            name: "interval",
            rule: format!("must be finite with end > start (got {start} .. {end})"),
        });
    }
    let n = ((end - start) * fs + 1e-9).floor() as usize + 1;
    Ok((0..n).map(|k| start + k as f64 / fs).collect())
}

/// `(t, x)` resampled onto the uniform grid at `fs` [Hz] over its own span (linear
/// interpolation; low-pass first when reducing the rate, see [`crate::filter`]).
pub fn resample_uniform(t: &[f64], x: &[f64], fs: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let tb = time_base(t)?;
    let grid = uniform_grid(tb.start, tb.end, fs)?;
    let y = interp_linear(t, x, &grid)?;
    Ok((grid, y))
}

/// How [`to_uniform`] put a record on a uniform time base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Sampling {
    /// Steps equal within 0.1 % of the mean step: used as they are.
    Uniform,
    /// Steps vary by more, but every time stamp lies within a quarter step of the uniform
    /// grid (time printed with few digits): used as they are, at the mean rate.
    Rounded {
        /// Largest step deviation relative to the mean step [-].
        jitter: f64,
        /// Largest distance of a time stamp from the uniform grid [steps].
        grid_deviation: f64,
    },
    /// Irregular: resampled linearly at the rate of the median step (robust to gaps and
    /// drop-outs).
    Resampled { jitter: f64, grid_deviation: f64 },
}

impl std::fmt::Display for Sampling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sampling::Uniform => f.write_str("uniform"),
            Sampling::Rounded { grid_deviation, .. } => write!(
                f,
                "time stamps deviate from a uniform grid by at most {grid_deviation:.3} steps (rounding); treated as uniform"
            ),
            Sampling::Resampled {
                jitter,
                grid_deviation,
            } => write!(
                f,
                "sampling is not uniform (step varies by {:.2} %, time stamps up to {grid_deviation:.2} steps off a uniform grid); resampled linearly at the median step's rate",
                jitter * 100.0
            ),
        }
    }
}

/// Columns on one uniform time base.
#[derive(Debug, Clone, PartialEq)]
pub struct UniformRecord {
    /// Sample times [s], `start + k/fs` (or the original stamps when they were uniform).
    pub time: Vec<f64>,
    /// Sample rate [Hz].
    pub fs: f64,
    pub columns: Vec<Vec<f64>>,
    pub sampling: Sampling,
}

/// Puts columns sampled at the times `t` [s] (finite, strictly increasing, 2 at least) on a
/// uniform time base: steps within 0.1 % of the mean are kept; time stamps within a quarter
/// step of the uniform grid are kept (rounded printing); anything else is resampled linearly
/// onto the grid at the median step's rate.
pub fn to_uniform(t: Vec<f64>, columns: Vec<Vec<f64>>) -> Result<UniformRecord> {
    let tb = time_base(&t)?;
    for c in &columns {
        if c.len() != t.len() {
            return Err(SignalError::LengthMismatch {
                a: t.len(),
                b: c.len(),
            });
        }
    }
    let dt = 1.0 / tb.fs;
    let grid_deviation = t
        .iter()
        .enumerate()
        .map(|(k, x)| (x - (tb.start + k as f64 * dt)).abs() / dt)
        .fold(0.0, f64::max);
    if tb.jitter <= 1e-3 {
        return Ok(UniformRecord {
            time: t,
            fs: tb.fs,
            columns,
            sampling: Sampling::Uniform,
        });
    }
    if grid_deviation <= 0.25 {
        return Ok(UniformRecord {
            time: t,
            fs: tb.fs,
            columns,
            sampling: Sampling::Rounded {
                jitter: tb.jitter,
                grid_deviation,
            },
        });
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let fs = 1.0 / steps[steps.len() / 2];
    let grid = uniform_grid(tb.start, tb.end, fs)?;
    let columns = columns
        .iter()
        .map(|c| interp_linear(&t, c, &grid))
        .collect::<Result<_>>()?;
    Ok(UniformRecord {
        time: grid,
        fs,
        columns,
        sampling: Sampling::Resampled {
            jitter: tb.jitter,
            grid_deviation,
        },
    })
}

/// Time offset between two uniformly sampled records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Delay {
    /// `d` [s] such that `delayed(t) ≈ reference(t − d)` (positive: `delayed` lags).
    pub seconds: f64,
    /// The same in samples, refined (fractional).
    pub samples: f64,
    /// Normalised cross-correlation at the integer peak [-] (1 for identical shapes).
    pub correlation: f64,
}

/// Estimates the lag of `delayed` behind `reference`, both sampled at `fs` [Hz], by the
/// peak of their cross-correlation (means removed; computed with an FFT), searched within
/// `±max_lag` [s], refined by a parabola through the peak and its neighbours.
pub fn estimate_delay(reference: &[f64], delayed: &[f64], fs: f64, max_lag: f64) -> Result<Delay> {
    check_fs(fs)?;
    check_finite(reference)?;
    check_finite(delayed)?;
    if reference.len() < 3 || delayed.len() < 3 {
        return Err(SignalError::TooShort {
            what: "delay estimation",
            needed: 3,
            got: reference.len().min(delayed.len()),
        });
    }
    if !(max_lag.is_finite() && max_lag >= 0.0) {
        return Err(SignalError::InvalidParameter {
            name: "max_lag",
            rule: format!("must be a finite number >= 0 s (got {max_lag})"),
        });
    }
    let (na, nb) = (reference.len(), delayed.len());
    let ma = reference.iter().sum::<f64>() / na as f64;
    let mb = delayed.iter().sum::<f64>() / nb as f64;
    let mut l = 1usize;
    while l < na + nb {
        l *= 2;
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(l);
    let inv = planner.plan_fft_inverse(l);
    let mut a = fwd.make_input_vec();
    let mut b = fwd.make_input_vec();
    for (d, s) in a.iter_mut().zip(reference) {
        *d = s - ma;
    }
    for (d, s) in b.iter_mut().zip(delayed) {
        *d = s - mb;
    }
    let mut fa = fwd.make_output_vec();
    let mut fb = fwd.make_output_vec();
    fwd.process(&mut a, &mut fa).expect("sizes from plan");
    fwd.process(&mut b, &mut fb).expect("sizes from plan");
    for (x, y) in fa.iter_mut().zip(&fb) {
        *x = x.conj() * y;
    }
    // Imaginary parts of DC and Nyquist must be zero for the inverse real FFT.
    fa[0].im = 0.0;
    let last = fa.len() - 1;
    fa[last].im = 0.0;
    let mut r = inv.make_output_vec();
    inv.process(&mut fa, &mut r).expect("sizes from plan");
    // r[k] = Σ a[n]·b[n+k]·l for lag k ≥ 0; negative lags at l + k.
    let max_k = ((max_lag * fs).floor() as isize)
        .min(nb as isize - 1)
        .min(na as isize - 1);
    let at = |k: isize| -> f64 {
        if k >= 0 {
            r[k as usize]
        } else {
            r[(l as isize + k) as usize]
        }
    };
    let mut best = 0isize;
    for k in -max_k..=max_k {
        if at(k) > at(best) {
            best = k;
        }
    }
    let mut frac = 0.0;
    if best > -max_k && best < max_k {
        let (y0, y1, y2) = (at(best - 1), at(best), at(best + 1));
        let den = y0 - 2.0 * y1 + y2;
        if den < 0.0 {
            frac = (0.5 * (y0 - y2) / den).clamp(-0.5, 0.5);
        }
    }
    let ea: f64 = reference.iter().map(|v| (v - ma).powi(2)).sum();
    let eb: f64 = delayed.iter().map(|v| (v - mb).powi(2)).sum();
    let correlation = at(best) / l as f64 / (ea * eb).sqrt().max(f64::MIN_POSITIVE);
    let samples = best as f64 + frac;
    Ok(Delay {
        seconds: samples / fs,
        samples,
        correlation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform stamps are kept; rounded ones too, at the mean rate; a record with a drop-out
    /// is resampled at the median step, and a linear signal stays exact.
    #[test]
    fn records_are_put_on_a_uniform_time_base() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let r = to_uniform(t.clone(), vec![t.clone()]).unwrap();
        assert_eq!(r.sampling, Sampling::Uniform);
        assert_eq!(r.time, t);
        assert!((r.fs - 100.0).abs() < 1e-9);
        // printed with 3 digits from a 300 Hz clock: stamps within half a millisecond
        let t: Vec<f64> = (0..300)
            .map(|k| (k as f64 / 300.0 * 1000.0).round() / 1000.0)
            .collect();
        let r = to_uniform(t.clone(), vec![vec![1.0; 300]]).unwrap();
        assert!(
            matches!(r.sampling, Sampling::Rounded { .. }),
            "{:?}",
            r.sampling
        );
        assert_eq!(r.time, t);
        // 100 Hz with 10 samples missing in the middle
        let t: Vec<f64> = (0..200)
            .filter(|k| !(90..100).contains(k))
            .map(|k| k as f64 * 0.01)
            .collect();
        let x: Vec<f64> = t.iter().map(|t| 3.0 * t - 1.0).collect();
        let r = to_uniform(t, vec![x]).unwrap();
        assert!(
            matches!(r.sampling, Sampling::Resampled { .. }),
            "{:?}",
            r.sampling
        );
        assert!((r.fs - 100.0).abs() < 1e-6, "{}", r.fs);
        assert_eq!(r.time.len(), 200);
        for (tk, xk) in r.time.iter().zip(&r.columns[0]) {
            assert!((xk - (3.0 * tk - 1.0)).abs() < 1e-12);
        }
        assert!(r.sampling.to_string().contains("resampled linearly"));
        assert!(to_uniform(vec![0.0, 1.0], vec![vec![1.0]]).is_err());
        assert!(to_uniform(vec![0.0, 0.0], vec![]).is_err());
    }

    fn bump(t: f64) -> f64 {
        // Smooth, aperiodic test signal.
        (-(t - 3.0).powi(2)).exp() * (7.0 * t).sin() + 0.5 * (1.3 * t).sin()
    }

    #[test]
    fn recovers_a_fractional_delay() {
        let fs = 100.0;
        for d in [0.0, 0.237, -0.512, 1.004] {
            let a: Vec<f64> = (0..1000).map(|i| bump(i as f64 / fs)).collect();
            let b: Vec<f64> = (0..1000).map(|i| bump(i as f64 / fs - d)).collect();
            let e = estimate_delay(&a, &b, fs, 2.0).unwrap();
            // The records are not periodic: edge content differs, so allow 0.3 samples.
            assert!((e.seconds - d).abs() < 0.3 / fs, "{d}: {e:?}");
            assert!(e.correlation > 0.8);
        }
    }

    #[test]
    fn interpolation_and_time_checks() {
        let t = [0.0, 1.0, 2.0];
        let x = [0.0, 10.0, 0.0];
        let y = interp_linear(&t, &x, &[-1.0, 0.5, 1.5, 3.0]).unwrap();
        assert_eq!(y, vec![0.0, 5.0, 5.0, 0.0]);
        assert!(matches!(
            time_base(&[0.0, 1.0, 1.0]),
            Err(SignalError::NonMonotonicTime { index: 2, .. })
        ));
        let tb = time_base(&[0.0, 0.01, 0.02, 0.03]).unwrap();
        assert!((tb.fs - 100.0).abs() < 1e-9);
        let (g, v) = resample_uniform(&t, &x, 4.0).unwrap();
        assert_eq!(g.len(), 9);
        assert!((v[2] - 5.0).abs() < 1e-12);
    }
}
