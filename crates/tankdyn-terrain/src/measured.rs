//! Measured profiles read from CSV text with the project's table reader
//! ([`tankdyn_core::table`]): a header line, `#` comments, units in the headers (`s [m]`,
//! `z_left [mm]`) converted to SI; only the columns used must be numeric; errors name the
//! file, line, column and rule.
//!
//! Node slopes of measured data: the shape-preserving piecewise cubic Hermite (PCHIP) of
//! Fritsch & Butland as used by `scipy.interpolate.PchipInterpolator` — interior slopes are the
//! weighted harmonic mean of the neighbouring secants (0 where they differ in sign or one is 0),
//! end slopes the one-sided three-point formula limited to keep the shape. The profile grid
//! then takes value and exact derivative of that PCHIP at every node, so when the data spacing
//! equals the grid spacing the grid Hermite *is* the PCHIP.

use tankdyn_core::table::{self, ColumnSpec, DEFAULT_MAX_BYTES, TableSpec};

use crate::TerrainError;

/// Which CSV columns hold distance and elevations. Unset names mean the defaults:
/// `s`, then `z_left` and `z_right` if both exist, else `z` for both tracks.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnNames {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_left: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_right: Option<String>,
}

/// A measured profile in SI: distance s [m] (strictly increasing) and elevations [m].
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredData {
    pub s: Vec<f64>,
    pub left: Vec<f64>,
    pub right: Vec<f64>,
}

/// Parses a measured profile (the format of [`tankdyn_core::table`]: lengths in the
/// headers' units, m without one; `s` strictly increasing, 2 rows at least). `file` is only
/// used in error messages.
pub fn parse_csv(text: &str, file: &str, cols: &ColumnNames) -> Result<MeasuredData, TerrainError> {
    let headers = table::read_header(text.as_bytes(), file, DEFAULT_MAX_BYTES)?;
    let has = |n: &str| headers.iter().any(|(h, _)| h == n);
    let s_name = cols.s.clone().unwrap_or_else(|| "s".into());
    let two = match (&cols.z, &cols.z_left, &cols.z_right) {
        (Some(z), _, _) => Err(z.clone()),
        (None, Some(l), Some(r)) => Ok((l.clone(), r.clone())),
        (None, Some(l), None) => Ok((l.clone(), "z_right".into())),
        (None, None, Some(r)) => Ok(("z_left".into(), r.clone())),
        (None, None, None) => {
            if has("z_left") || has("z_right") || !has("z") {
                Ok(("z_left".into(), "z_right".into()))
            } else {
                Err("z".into())
            }
        }
    };
    let length = |name: &str| ColumnSpec::new(name).si("m");
    let z_cols = match &two {
        Ok((l, r)) => vec![length(l), length(r)],
        Err(z) => vec![length(z)],
    };
    let t = table::parse(text, file, &TableSpec::keyed(length(&s_name), z_cols))?;
    let s = t.key.map(|k| k.values).unwrap_or_default();
    let mut c = t.columns.into_iter().map(|c| c.values);
    let left = c.next().unwrap_or_default();
    let right = c.next().unwrap_or_else(|| left.clone());
    Ok(MeasuredData { s, left, right })
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// PCHIP node slopes (Fritsch–Butland, scipy's `PchipInterpolator` rule) for strictly
/// increasing `x`. Needs at least 2 points.
pub fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return vec![0.0; n];
    }
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![d[0], d[0]];
    }
    let mut m = vec![0.0; n];
    for k in 1..n - 1 {
        if sgn(d[k - 1]) * sgn(d[k]) > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
        }
    }
    let edge = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let e = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if sgn(e) != sgn(d0) {
            0.0
        } else if sgn(d0) != sgn(d1) && e.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            e
        }
    };
    m[0] = edge(h[0], h[1], d[0], d[1]);
    m[n - 1] = edge(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    m
}

/// Values and exact derivatives of the Hermite through (x, y, m) at the grid
/// s_j = s0 + j·ds (j < n), with the data's x shifted by `offset` [m]. Outside the data: the
/// end value with slope 0. `x` must increase strictly (as [`parse_csv`] guarantees); empty data
/// gives flat ground.
pub fn resample(
    x: &[f64],
    y: &[f64],
    m: &[f64],
    offset: f64,
    s0: f64,
    ds: f64,
    n: usize,
) -> (Vec<f64>, Vec<f64>) {
    let len = x.len().min(y.len()).min(m.len());
    if len == 0 {
        return (vec![0.0; n], vec![0.0; n]);
    }
    let mut zo = Vec::with_capacity(n);
    let mut mo = Vec::with_capacity(n);
    let last = len - 1;
    let mut i = 0usize;
    for j in 0..n {
        let s = s0 + j as f64 * ds - offset;
        if s <= x[0] {
            // exactly on the first point keeps its slope
            zo.push(y[0]);
            mo.push(if s == x[0] { m[0] } else { 0.0 });
            continue;
        }
        if s >= x[last] {
            zo.push(y[last]);
            mo.push(if s == x[last] { m[last] } else { 0.0 });
            continue;
        }
        while x[i + 1] < s {
            i += 1;
        }
        let h = x[i + 1] - x[i];
        let t = (s - x[i]) / h;
        let (y0, y1, m0, m1) = (y[i], y[i + 1], m[i] * h, m[i + 1] * h);
        let t2 = t * t;
        let t3 = t2 * t;
        let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * y1
            + (t3 - t2) * m1;
        let dv = (6.0 * t2 - 6.0 * t) * y0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * y1
            + (3.0 * t2 - 2.0 * t) * m1;
        zo.push(v);
        mo.push(dv / h);
    }
    (zo, mo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pchip_keeps_monotone_data_monotone_and_linear_data_exact() {
        let x = [0.0, 1.0, 2.5, 3.0];
        let y = [0.0, 2.0, 5.0, 6.0];
        let m = pchip_slopes(&x, &y);
        for v in &m {
            assert!((v - 2.0).abs() < 1e-12);
        }
        let y = [0.0, 1.0, 1.0, 0.0];
        let m = pchip_slopes(&x, &y);
        assert_eq!(m[1], 0.0);
        assert_eq!(m[2], 0.0);
    }

    #[test]
    fn resampling_linear_data_is_exact() {
        let x = [0.0, 1.0, 3.0];
        let y = [1.0, 2.0, 4.0];
        let m = pchip_slopes(&x, &y);
        let (z, d) = resample(&x, &y, &m, 10.0, 0.0, 0.25, 70);
        for j in 0..70 {
            let s = j as f64 * 0.25 - 10.0;
            let want = if s < 0.0 {
                1.0
            } else if s > 3.0 {
                4.0
            } else {
                1.0 + s
            };
            assert!((z[j] - want).abs() < 1e-12, "{j}");
            if s > 0.0 && s < 3.0 {
                assert!((d[j] - 1.0).abs() < 1e-12);
            }
        }
    }
}
