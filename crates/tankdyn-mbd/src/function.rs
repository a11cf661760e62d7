//! Functions of time for drivers and applied loads: value, first and second derivative and
//! running integral (a speed drive prescribes the integral of the speed function).

use serde::{Deserialize, Serialize};

/// A scalar function of time `f(t)` as written in a mechanism file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FunctionSpec {
    /// `f = c`.
    Constant(f64),
    /// `f = offset + slope·t`.
    Linear { offset: f64, slope: f64 },
    /// `f = offset + amplitude·sin(2π·frequency·t + phase)`; frequency [Hz], phase [rad].
    Sine {
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        offset: f64,
    },
    /// Piecewise-linear table, held constant outside its range; `t` strictly increasing [s].
    Table { t: Vec<f64>, v: Vec<f64> },
    /// A two-column table read from a CSV file (time, value), resolved at load time by the
    /// caller's file resolver. `value_column` counts from 0 (time is column `time_column`).
    Csv {
        file: String,
        #[serde(default)]
        time_column: usize,
        #[serde(default = "one")]
        value_column: usize,
    },
    /// A value set between steps by a controller (see [`crate::Controller`]), by input name.
    Input(String),
}

fn one() -> usize {
    1
}

/// A compiled function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeFunction {
    Constant(f64),
    Linear {
        offset: f64,
        slope: f64,
    },
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
        offset: f64,
    },
    /// Piecewise linear; `cum[k]` = ∫_{t0}^{t_k} f dt for the running integral.
    Table {
        t: Vec<f64>,
        v: Vec<f64>,
        cum: Vec<f64>,
    },
    /// Index into the run's input vector.
    Input(usize),
}

impl TimeFunction {
    pub fn table(t: Vec<f64>, v: Vec<f64>) -> Self {
        let mut cum = vec![0.0; t.len()];
        for k in 1..t.len() {
            cum[k] = cum[k - 1] + 0.5 * (v[k] + v[k - 1]) * (t[k] - t[k - 1]);
        }
        TimeFunction::Table { t, v, cum }
    }

    fn seg(t: &[f64], x: f64) -> usize {
        // index k with t[k] <= x < t[k+1]
        match t.binary_search_by(|p| p.partial_cmp(&x).unwrap_or(std::cmp::Ordering::Less)) {
            Ok(k) => k.min(t.len() - 2),
            Err(k) => k.saturating_sub(1).min(t.len() - 2),
        }
    }

    /// Value at time `t`; `inputs` holds controller-set values.
    pub fn value(&self, time: f64, inputs: &[f64]) -> f64 {
        match self {
            TimeFunction::Constant(c) => *c,
            TimeFunction::Linear { offset, slope } => offset + slope * time,
            TimeFunction::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * (omega * time + phase).sin(),
            TimeFunction::Table { t, v, .. } => {
                if t.len() == 1 || time <= t[0] {
                    return v[0];
                }
                if time >= t[t.len() - 1] {
                    return v[v.len() - 1];
                }
                let k = Self::seg(t, time);
                let s = (time - t[k]) / (t[k + 1] - t[k]);
                v[k] + s * (v[k + 1] - v[k])
            }
            TimeFunction::Input(i) => inputs.get(*i).copied().unwrap_or(0.0),
        }
    }

    /// First time derivative (tables: slope of the segment; inputs: 0).
    pub fn deriv(&self, time: f64) -> f64 {
        match self {
            TimeFunction::Constant(_) | TimeFunction::Input(_) => 0.0,
            TimeFunction::Linear { slope, .. } => *slope,
            TimeFunction::Sine {
                amplitude,
                omega,
                phase,
                ..
            } => amplitude * omega * (omega * time + phase).cos(),
            TimeFunction::Table { t, v, .. } => {
                if t.len() == 1 || time < t[0] || time > t[t.len() - 1] {
                    return 0.0;
                }
                let k = Self::seg(t, time);
                (v[k + 1] - v[k]) / (t[k + 1] - t[k])
            }
        }
    }

    /// Second time derivative (tables and inputs: 0).
    pub fn deriv2(&self, time: f64) -> f64 {
        match self {
            TimeFunction::Sine {
                amplitude,
                omega,
                phase,
                ..
            } => -amplitude * omega * omega * (omega * time + phase).sin(),
            _ => 0.0,
        }
    }

    /// ∫_0^t f dτ (tables: from their first abscissa; before it the first value is held).
    pub fn integral(&self, time: f64, inputs: &[f64]) -> f64 {
        match self {
            TimeFunction::Constant(c) => c * time,
            TimeFunction::Linear { offset, slope } => offset * time + 0.5 * slope * time * time,
            TimeFunction::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => offset * time - amplitude / omega * ((omega * time + phase).cos() - phase.cos()),
            TimeFunction::Table { t, v, cum } => {
                let t0 = t[0].min(0.0);
                let pre = if t[0] > 0.0 { v[0] * t[0] } else { 0.0 };
                let _ = t0;
                if time <= t[0] {
                    return v[0] * time;
                }
                if time >= t[t.len() - 1] {
                    return pre + cum[cum.len() - 1] + v[v.len() - 1] * (time - t[t.len() - 1]);
                }
                let k = Self::seg(t, time);
                let fv = self.value(time, inputs);
                pre + cum[k] + 0.5 * (v[k] + fv) * (time - t[k])
            }
            TimeFunction::Input(i) => inputs.get(*i).copied().unwrap_or(0.0) * time,
        }
    }
}

/// A time table (t [s], value) from CSV text with the project's table reader
/// ([`tankdyn_core::table`]): columns by 0-based index, an optional header row (a unit of the
/// time column converted to s; a unit of the value column converted to SI), `#` comments,
/// times strictly increasing, one row at least. `file` names the text in messages.
pub fn parse_csv_table(
    text: &str,
    file: &str,
    time_column: usize,
    value_column: usize,
) -> Result<(Vec<f64>, Vec<f64>), tankdyn_core::table::TableError> {
    use tankdyn_core::table::{ColumnSpec, Pick, TableSpec, parse};
    let spec = TableSpec {
        min_rows: 1,
        ..TableSpec::time_table(
            Pick::Index(time_column),
            vec![ColumnSpec::new(Pick::Index(value_column))],
        )
    };
    let t = parse(text, file, &spec)?;
    let v = t
        .columns
        .into_iter()
        .next()
        .map(|c| c.values)
        .unwrap_or_default();
    Ok((t.key.map(|k| k.values).unwrap_or_default(), v))
}

#[cfg(test)]
mod tests {
    use super::*;
    /// A CSV function file: header units converted, errors located in the file.
    #[test]
    fn csv_tables_read_with_units_and_located_errors() {
        let (t, v) =
            parse_csv_table("# drive\nt [ms],x,f [kN]\n0,9,1\n500,9,2\n", "f.csv", 0, 2).unwrap();
        assert_eq!(t, vec![0.0, 0.5]);
        assert_eq!(v, vec![1e3, 2e3]);
        let e = parse_csv_table("t,f\n0,1\n1,x\n", "f.csv", 0, 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.csv: line 3, column `f`: `x` is not a number"
        );
        let e = parse_csv_table("0 1\n0 2\n", "f.csv", 0, 1).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("f.csv: line 2, column `#0`: must increase strictly"),
            "{e}"
        );
    }

    #[test]
    fn table_value_and_integral() {
        let f = TimeFunction::table(vec![0.0, 1.0, 2.0], vec![0.0, 2.0, 2.0]);
        assert!((f.value(0.5, &[]) - 1.0).abs() < 1e-14);
        assert!((f.integral(1.0, &[]) - 1.0).abs() < 1e-14);
        assert!((f.integral(1.5, &[]) - 2.0).abs() < 1e-14);
        assert!((f.integral(3.0, &[]) - 5.0).abs() < 1e-14);
        let s = TimeFunction::Sine {
            amplitude: 2.0,
            omega: 3.0,
            phase: 0.2,
            offset: 1.0,
        };
        let h = 1e-6;
        let num = (s.integral(0.7 + h, &[]) - s.integral(0.7 - h, &[])) / (2.0 * h);
        assert!((num - s.value(0.7, &[])).abs() < 1e-7);
    }
}
