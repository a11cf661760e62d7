//! The decisions a plot makes before anything is drawn, as pure functions: axis ranges (with
//! the numerical-zero floor of a channel's unit), the range of a spectrum, tick labels and the
//! clipping of lines to the plotting area. Each is unit-tested here; `lib.rs` only draws what
//! they chose.

/// Floor below which a signal's variation is numerical noise, in SI units of its channel:
/// 1 × 10⁻⁹ (1 nm, 1 nrad, 1 nm/s², 1 nN, …). No quantity tankdyn computes means anything at
/// that size (the gun errors are reported to 10⁻⁴ mrad = 10⁻⁷ rad), while the round-off of a
/// symmetric run (left minus right of equal terms) is 10⁻¹⁶–10⁻¹⁸.
pub const ZERO_FLOOR_SI: f64 = 1e-9;

/// Relative floor: a variation under this fraction of the signal's largest |value| is
/// round-off too (double precision carries 16 digits; a sum of many terms loses a few).
pub const ROUND_OFF: f64 = 1e-12;

/// Decades a spectrum's axes show below its highest value (its peak).
pub const SPECTRUM_DECADES: f64 = 6.0;

/// The numerical-zero floor of a channel in its own unit: [`ZERO_FLOOR_SI`] converted by the
/// unit table (`mrad` → 10⁻⁶ mrad, `mm` → 10⁻⁶ mm, `kN` → 10⁻¹² kN). `None` for a unit the
/// table does not know (then only the relative floor [`ROUND_OFF`] applies).
pub fn zero_floor(unit: &str) -> Option<f64> {
    tankdyn_core::units::to_si(unit).map(|(factor, _)| ZERO_FLOOR_SI / factor)
}

/// A signal drawn flat because its variation is under the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flat {
    /// Middle of the signal's range [unit].
    pub centre: f64,
    /// max − min of the signal [unit].
    pub variation: f64,
    /// The floor it was compared with [unit].
    pub floor: f64,
}

impl Flat {
    /// "numerically zero" when the centre itself is under the floor, else "constant".
    pub fn describe(&self, name: &str, unit: &str) -> String {
        let u = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        if self.centre.abs() <= self.floor {
            format!(
                "{name} is numerically zero: it varies by {}{u}, under the floor {}{u} (not amplified)",
                sci(self.variation),
                sci(self.floor)
            )
        } else {
            format!(
                "{name} is constant at {}{u}: it varies by {}{u}, under the floor {}{u} (not amplified)",
                tick_label(self.centre, self.centre.abs()),
                sci(self.variation),
                sci(self.floor)
            )
        }
    }
}

/// `1.5e-7` style, `0` for zero.
pub(crate) fn sci(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        None => s,
    }
}

/// A linear axis range, and whether the signal was found flat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearRange {
    pub lo: f64,
    pub hi: f64,
    pub flat: Option<Flat>,
}

/// The range of a linear axis over `values` (finite ones only; `None` when there are none).
///
/// Rule: the signal is flat when max − min ≤ max(`floor`, [`ROUND_OFF`] · max|x|), where
/// `floor` is the channel's [`zero_floor`] (or none). A flat signal is drawn as a line at the
/// middle of its range, on an axis of ± max(10 · that floor, 0.1 · |middle|) about it, so
/// noise under the floor never fills the panel; any other signal gets min .. max.
pub fn linear_range(
    values: impl IntoIterator<Item = f64>,
    floor: Option<f64>,
) -> Option<LinearRange> {
    let (mut lo, mut hi, mut big) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
        big = big.max(v.abs());
    }
    if lo > hi {
        return None;
    }
    let f = floor.unwrap_or(0.0).max(ROUND_OFF * big);
    let variation = hi - lo;
    if variation <= f {
        let centre = 0.5 * (lo + hi);
        let mut half = (10.0 * f).max(0.1 * centre.abs());
        if half == 0.0 {
            // an exactly zero signal of a unit the table does not know
            half = 1.0;
        }
        return Some(LinearRange {
            lo: centre - half,
            hi: centre + half,
            flat: Some(Flat {
                centre,
                variation,
                floor: f,
            }),
        });
    }
    Some(LinearRange { lo, hi, flat: None })
}

/// The range of a logarithmic axis over `values` (positive finite ones; `None` when there are
/// none): from max(min, max · 10⁻¹²) to max, widened by 1.25 each way (a decade each way for a
/// single value).
pub fn log_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    lo = lo.max(hi * 1e-12);
    if lo >= hi {
        return Some((lo / 10.0, hi * 10.0));
    }
    Some((lo / 1.25, hi * 1.25))
}

/// The axes of a spectrum (log–log) chosen from its content.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumRange {
    /// Frequency axis [Hz]: the lowest positive frequency to `f_hi`.
    pub f_lo: f64,
    pub f_hi: f64,
    /// Value axis: `peak` · 10^−[`SPECTRUM_DECADES`] to 2 · `peak`.
    pub y_lo: f64,
    pub y_hi: f64,
    pub peak: f64,
    /// The highest frequency at which some line is still at or above `y_lo` [Hz].
    pub content_to: f64,
}

/// The range of a spectrum plot of the lines `(f, value)`.
///
/// Rule: the value axis shows [`SPECTRUM_DECADES`] decades below the highest value of all
/// lines (their peak) and up to twice it; the frequency axis runs from the lowest positive
/// frequency to the highest frequency at which any line is still inside those decades,
/// rounded up to 1, 2 or 5 × 10ᵏ Hz (and not past the last frequency of the data). So a
/// 1 kHz record whose content ends at 55 Hz is drawn to 100 Hz, not 500 Hz, and round-off at
/// 10⁻¹² of the peak is not drawn at all. `None` when no line has a positive value at a
/// positive frequency.
pub fn spectrum_range<'a>(
    lines: impl IntoIterator<Item = (&'a [f64], &'a [f64])> + Clone,
) -> Option<SpectrumRange> {
    let usable = |f: f64, v: f64| f.is_finite() && v.is_finite() && f > 0.0 && v > 0.0;
    let (mut f_lo, mut f_max, mut peak) = (f64::INFINITY, 0.0f64, 0.0f64);
    for (f, v) in lines.clone() {
        for (&f, &v) in f.iter().zip(v) {
            if usable(f, v) {
                f_lo = f_lo.min(f);
                f_max = f_max.max(f);
                peak = peak.max(v);
            }
        }
    }
    if peak <= 0.0 {
        return None;
    }
    let y_lo = peak * 10f64.powf(-SPECTRUM_DECADES);
    let mut content_to = f_lo;
    for (f, v) in lines {
        for (&f, &v) in f.iter().zip(v) {
            if usable(f, v) && v >= y_lo {
                content_to = content_to.max(f);
            }
        }
    }
    // (a hair past the last frequency, so its own tick, e.g. 100 Hz, is still drawn)
    let mut f_hi = nice_ceil(content_to).min(f_max * (1.0 + 1e-9));
    if f_hi <= f_lo {
        // a single line of content: a decade about it
        f_hi = f_lo * 10.0;
        f_lo /= 10.0;
    }
    Some(SpectrumRange {
        f_lo,
        f_hi,
        y_lo,
        y_hi: 2.0 * peak,
        peak,
        content_to,
    })
}

/// The smallest 1, 2 or 5 × 10ᵏ at or above `x` (> 0).
pub fn nice_ceil(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return x;
    }
    let e = x.log10().floor();
    let base = 10f64.powf(e);
    for m in [1.0, 2.0, 5.0, 10.0] {
        // a relative tolerance, so 50.000000001 (round-off of 50) stays 50
        if m * base >= x * (1.0 - 1e-12) {
            return m * base;
        }
    }
    10.0 * base
}

/// A tick label on an axis spanning `span` (hi − lo, in the axis unit): a tick within
/// 10⁻⁹ · span of zero is `0` (ticks are accumulated in floating point, so the one at zero
/// arrives as ±1.7 × 10⁻¹⁸ on a ±0.07 axis); otherwise plain decimals with as many digits as
/// the span needs (step ≈ span/10) for 10⁻³ ≤ |v| < 10⁵, else `1.5e-7` style.
pub fn tick_label(v: f64, span: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (span.is_finite() && span > 0.0 && a <= 1e-9 * span) {
        return "0".into();
    }
    if (1e-3..1e5).contains(&a) {
        let step = if span.is_finite() && span > 0.0 {
            span / 10.0
        } else {
            a
        };
        let decimals = (-(step.log10().floor()) + 1.0).clamp(0.0, 12.0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".into() } else { s }
    } else {
        sci(v)
    }
}

/// Parts of the line through `pts` inside the rectangle `x` × `y` (ranges in data units;
/// `log_x`/`log_y`: clipped in the logarithm, where the drawn segments are straight). A
/// segment that leaves the rectangle ends at its edge, and the line resumes where it comes
/// back (Liang–Barsky). Points that a log axis cannot show (≤ 0) or that are not finite
/// break the line.
pub fn clip_polyline(
    pts: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    log_x: bool,
    log_y: bool,
) -> Vec<Vec<(f64, f64)>> {
    let fwd = |v: f64, log: bool| if log { v.ln() } else { v };
    let back = |v: f64, log: bool| if log { v.exp() } else { v };
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let (x0, x1) = (fwd(x.0, log_x), fwd(x.1, log_x));
    let (y0, y1) = (fwd(y.0, log_y), fwd(y.1, log_y));
    let inside = |p: (f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    let mut prev: Option<(f64, f64)> = None;
    for &(px, py) in pts {
        if !(ok(px, log_x) && ok(py, log_y)) {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        }
        let p = (fwd(px, log_x), fwd(py, log_y));
        match prev {
            None => {
                if inside(p) {
                    cur.push((px, py));
                }
            }
            Some(q) => match clip_segment(q, p, (x0, x1), (y0, y1)) {
                None => flush(&mut cur, &mut out),
                Some((a, b)) => {
                    if cur.is_empty() || a != q {
                        flush(&mut cur, &mut out);
                        cur.push((back(a.0, log_x), back(a.1, log_y)));
                    }
                    let end = if b == p {
                        (px, py)
                    } else {
                        (back(b.0, log_x), back(b.1, log_y))
                    };
                    cur.push(end);
                    if b != p {
                        flush(&mut cur, &mut out);
                    }
                }
            },
        }
        prev = Some(p);
    }
    flush(&mut cur, &mut out);
    out
}

/// The part of the segment `a`–`b` inside `x` × `y` (Liang–Barsky), or `None`.
pub fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tick_at_zero_is_zero_not_round_off() {
        // plotters accumulates -0.02 + 0.02 and gets 1.73e-18 (issue 16); the label is 0
        assert_eq!(tick_label(1.734723475976807e-18, 0.09), "0");
        assert_eq!(tick_label(-3.4e-18, 0.14), "0");
        // but a small value on a small axis is kept
        assert_eq!(tick_label(2e-9, 1e-8), "2e-9");
        assert_eq!(tick_label(0.1, 1.0), "0.1");
        assert_eq!(tick_label(100.0, 1000.0), "100");
        assert_eq!(tick_label(1e-7, 1e-6), "1e-7");
        assert_eq!(tick_label(2.5e-9, 1e-8), "2.5e-9");
        assert_eq!(tick_label(-0.25, 1.0), "-0.25");
        assert_eq!(tick_label(0.0, 1.0), "0");
        // as many digits as the span needs: ticks 0.0001 apart near 0.953 differ
        assert_eq!(tick_label(0.9531, 0.001), "0.9531");
        assert_eq!(tick_label(0.9532, 0.001), "0.9532");
        assert_eq!(tick_label(0.95, 0.1), "0.95");
    }

    #[test]
    fn the_floor_follows_the_unit_table() {
        assert_eq!(zero_floor("rad"), Some(1e-9));
        assert!((zero_floor("mrad").unwrap() - 1e-6).abs() < 1e-18);
        assert!((zero_floor("mm").unwrap() - 1e-6).abs() < 1e-18);
        assert!((zero_floor("kN").unwrap() - 1e-12).abs() < 1e-24);
        assert_eq!(zero_floor("m/s^2"), Some(1e-9));
        assert_eq!(zero_floor("furlong"), None);
    }

    #[test]
    fn round_off_on_a_symmetric_course_is_not_amplified() {
        // hull.roll of a run over a course that is the same under both tracks: ±1e-18 rad
        let roll: Vec<f64> = (0..1000).map(|i| 1e-18 * (i as f64 * 0.37).sin()).collect();
        let r = linear_range(roll.iter().copied(), zero_floor("rad")).unwrap();
        let flat = r.flat.expect("flat");
        assert!(flat.variation < 2.1e-18 && flat.floor == 1e-9);
        // the axis is ten floors either side, so the noise fills 1e-9 of it
        assert!(
            (r.hi - 1e-8).abs() < 1e-20 && (r.lo + 1e-8).abs() < 1e-20,
            "{r:?}"
        );
        assert!(
            flat.describe("hull.roll", "rad")
                .contains("numerically zero")
        );
        // a real roll signal is drawn min..max
        let real: Vec<f64> = roll.iter().map(|v| v * 1e12).collect();
        let r = linear_range(real.iter().copied(), zero_floor("rad")).unwrap();
        assert!(r.flat.is_none() && r.hi <= 1e-6 && r.hi > 0.9e-6);
        // a constant of 0.95 m with round-off is constant, drawn ±0.095 m about it
        let h = [0.95, 0.95 + 1e-16, 0.95 - 2e-16];
        let r = linear_range(h, zero_floor("m")).unwrap();
        assert!(r.flat.is_some() && (r.hi - r.lo - 0.19).abs() < 1e-9);
        assert!(
            r.flat
                .unwrap()
                .describe("hull.height", "m")
                .contains("constant at 0.95")
        );
        // an unknown unit keeps only the relative floor
        let r = linear_range([1.0, 1.0 + 1e-9], zero_floor("furlong")).unwrap();
        assert!(r.flat.is_none());
        assert!(linear_range([f64::NAN], None).is_none());
        let r = linear_range([0.0, 0.0], None).unwrap();
        assert_eq!((r.lo, r.hi), (-1.0, 1.0));
    }

    #[test]
    fn a_spectrum_ends_where_its_content_does() {
        // 1 kHz record: content to 55 Hz, then round-off at 1e-12 of the peak to 500 Hz
        let f: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.5).collect();
        let v: Vec<f64> = f
            .iter()
            .map(|&f| {
                if f <= 55.0 {
                    0.1 / (1.0 + (f - 1.5).powi(2))
                } else {
                    1e-13
                }
            })
            .collect();
        let r = spectrum_range([(&f[..], &v[..])]).unwrap();
        assert_eq!(r.f_lo, 0.5);
        assert_eq!(r.content_to, 55.0);
        assert_eq!(r.f_hi, 100.0);
        assert!((r.peak - 0.1).abs() < 1e-12 && (r.y_lo - 1e-7).abs() < 1e-19);
        // a line whose content reaches the end of the data is drawn to its end
        let w: Vec<f64> = f.iter().map(|_| 1.0).collect();
        let r = spectrum_range([(&f[..], &v[..]), (&f[..], &w[..])]).unwrap();
        assert!((r.f_hi - 500.0).abs() < 1e-6, "{}", r.f_hi);
        assert!(spectrum_range([(&f[..1], &v[..1])]).is_none());
        assert_eq!(nice_ceil(55.0), 100.0);
        assert_eq!(nice_ceil(50.0), 50.0);
        assert_eq!(nice_ceil(0.13), 0.2);
        assert_eq!(nice_ceil(7.0), 10.0);
        assert_eq!(nice_ceil(1.2), 2.0);
    }

    #[test]
    fn lines_are_clipped_to_the_plotting_area() {
        let pts = [(0.0, 0.0), (2.0, 2.0), (4.0, 0.0), (5.0, 0.5)];
        let parts = clip_polyline(&pts, (0.0, 5.0), (0.0, 1.0), false, false);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[0], vec![(0.0, 0.0), (1.0, 1.0)]);
        assert_eq!(parts[1], vec![(3.0, 1.0), (4.0, 0.0), (5.0, 0.5)]);
        for p in parts.iter().flatten() {
            assert!(p.0 >= 0.0 && p.0 <= 5.0 && p.1 >= 0.0 && p.1 <= 1.0);
        }
        // a segment wholly outside is dropped; a non-finite point breaks the line
        let parts = clip_polyline(
            &[
                (0.0, 5.0),
                (1.0, 6.0),
                (2.0, 0.5),
                (3.0, f64::NAN),
                (4.0, 0.5),
                (5.0, 0.5),
            ],
            (0.0, 5.0),
            (0.0, 1.0),
            false,
            false,
        );
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[1], vec![(4.0, 0.5), (5.0, 0.5)]);
        // on log axes the cut is made where the drawn (straight in log) segment crosses
        let parts = clip_polyline(
            &[(1.0, 1e-3), (100.0, 1e-9)],
            (1.0, 100.0),
            (1e-6, 1.0),
            true,
            true,
        );
        assert_eq!(parts.len(), 1);
        let end = parts[0][1];
        assert!(
            (end.0 - 10.0).abs() < 1e-9 && (end.1 - 1e-6).abs() < 1e-15,
            "{end:?}"
        );
        // zero on a log axis breaks the line
        let parts = clip_polyline(
            &[(1.0, 1.0), (2.0, 0.0), (3.0, 1.0)],
            (1.0, 3.0),
            (0.1, 10.0),
            false,
            true,
        );
        assert_eq!(parts, vec![vec![(1.0, 1.0)], vec![(3.0, 1.0)]]);
    }
}
