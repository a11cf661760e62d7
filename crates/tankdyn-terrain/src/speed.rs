//! The vehicle's travel along the course: speed v(t) [m/s] and distance s(t) [m], s(0) = 0.

use crate::ProfileSource;
use crate::TerrainError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use tankdyn_core::table::{self, ColumnSpec, TableSpec, UnitRule};
use tankdyn_core::{Checker, Violation};

/// Unit of the speeds in a table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedUnit {
    #[default]
    #[serde(rename = "m/s")]
    MetresPerSecond,
    #[serde(rename = "km/h")]
    KilometresPerHour,
}

impl SpeedUnit {
    /// The unit as written (`m/s`, `km/h`).
    pub fn name(self) -> &'static str {
        match self {
            SpeedUnit::MetresPerSecond => "m/s",
            SpeedUnit::KilometresPerHour => "km/h",
        }
    }

    /// Factor to m/s (from the project's unit table).
    pub fn to_si(self) -> f64 {
        tankdyn_core::units::lookup_for(self.name(), "m/s")
            .map(|u| u.factor)
            .expect("a speed unit of the table")
    }
}

/// Vehicle speed v(t) [m/s] and travelled distance s(t) [m]: constant, or a time table
/// (t_i, v_i) linearly interpolated (s(t) integrated exactly, piecewise quadratic), constant
/// after the last entry (and at v_0 before the first). s(0) = 0.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedSchedule {
    /// Constant speed [m/s].
    Constant(f64),
    /// Linearly interpolated table (build with [`SpeedSchedule::from_table`]).
    Table(SpeedTable),
}

/// Knots of a speed table: times t_i [s] (strictly increasing), speeds v_i [m/s] (≥ 0) and the
/// distance s_i = s(t_i) [m].
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTable {
    t: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
}

impl SpeedTable {
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    pub fn speeds(&self) -> &[f64] {
        &self.v
    }
    /// Distance s(t_i) [m] at each knot.
    pub fn distances(&self) -> &[f64] {
        &self.s
    }

    /// Index i of the segment [t_i, t_{i+1}) containing t (n − 1 after the end, 0 before).
    fn locate(&self, t: f64) -> usize {
        self.t.partition_point(|&x| x <= t).saturating_sub(1)
    }

    /// (s, v, a) at t on segment i (i must be the segment containing t, or 0 when before).
    #[inline]
    fn state_in(&self, i: usize, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if t < self.t[0] {
            let v0 = self.v[0];
            return (v0 * t, v0, 0.0);
        }
        if i + 1 >= n {
            let v = self.v[n - 1];
            return (self.s[n - 1] + v * (t - self.t[n - 1]), v, 0.0);
        }
        let h = self.t[i + 1] - self.t[i];
        let a = (self.v[i + 1] - self.v[i]) / h;
        let tau = t - self.t[i];
        (
            self.s[i] + self.v[i] * tau + 0.5 * a * tau * tau,
            self.v[i] + a * tau,
            a,
        )
    }
}

impl SpeedSchedule {
    /// Constant speed [m/s] (check with [`SpeedSchedule::validate`]).
    pub fn constant(v: f64) -> Self {
        SpeedSchedule::Constant(v)
    }

    /// A table of (t [s], v [m/s]) rows; t strictly increasing, v ≥ 0, at least one row.
    pub fn from_table(rows: &[(f64, f64)]) -> Result<Self, TerrainError> {
        let mut c = Checker::new();
        check_rows(&mut c, "table", rows);
        c.into_result().map_err(TerrainError::Invalid)?;
        let t: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let v: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let mut s = Vec::with_capacity(t.len());
        s.push(v[0] * t[0]);
        for i in 1..t.len() {
            let prev = s[i - 1];
            s.push(prev + 0.5 * (v[i - 1] + v[i]) * (t[i] - t[i - 1]));
        }
        Ok(SpeedSchedule::Table(SpeedTable { t, v, s }))
    }

    /// Rule violations (speeds ≥ 0 and finite; table times strictly increasing).
    pub fn validate(&self) -> Vec<Violation> {
        let mut c = Checker::new();
        match self {
            SpeedSchedule::Constant(v) => c.non_negative("", *v),
            SpeedSchedule::Table(tb) => {
                let rows: Vec<(f64, f64)> =
                    tb.t.iter().copied().zip(tb.v.iter().copied()).collect();
                check_rows(&mut c, "table", &rows);
            }
        }
        c.violations
    }

    /// Travelled distance s(t) [m], s(0) = 0.
    pub fn distance(&self, t: f64) -> f64 {
        self.state(t).0
    }

    /// Speed v(t) [m/s].
    pub fn speed(&self, t: f64) -> f64 {
        self.state(t).1
    }

    /// Acceleration dv/dt [m/s²] (right-sided at the table knots).
    pub fn accel(&self, t: f64) -> f64 {
        self.state(t).2
    }

    /// (s [m], v [m/s], a [m/s²]) at t [s].
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        match self {
            SpeedSchedule::Constant(v) => (v * t, *v, 0.0),
            SpeedSchedule::Table(tb) => tb.state_in(tb.locate(t), t),
        }
    }

    /// (s [m], v [m/s], a [m/s²]) at t [s], the table search starting at segment `*hint` and
    /// leaving the segment of t there: O(1) per call at increasing times, for callers that keep
    /// the position themselves (an owning road input); identical to [`SpeedSchedule::state`].
    #[inline]
    pub fn state_from(&self, hint: &mut usize, t: f64) -> (f64, f64, f64) {
        match self {
            SpeedSchedule::Constant(v) => (v * t, *v, 0.0),
            SpeedSchedule::Table(tb) => {
                let n = tb.t.len();
                if *hint >= n || t < tb.t[*hint] {
                    *hint = tb.locate(t);
                } else {
                    while *hint + 1 < n && t >= tb.t[*hint + 1] {
                        *hint += 1;
                    }
                }
                tb.state_in(*hint, t)
            }
        }
    }

    /// A cursor for evaluation at increasing times: O(1) per call, no allocation
    /// (a step back in time is allowed and costs a binary search).
    pub fn cursor(&self) -> SpeedCursor<'_> {
        SpeedCursor {
            schedule: self,
            i: 0,
        }
    }
}

fn check_rows(c: &mut Checker, path: &str, rows: &[(f64, f64)]) {
    if rows.is_empty() {
        c.push(path, "needs at least one [t, v] row");
        return;
    }
    for (i, &(t, v)) in rows.iter().enumerate() {
        let pt = format!("{path}[{i}][0]");
        let pv = format!("{path}[{i}][1]");
        if i == 0 {
            c.non_negative(&pt, t);
        } else if c.finite(&pt, t) && t <= rows[i - 1].0 {
            c.push(
                pt,
                format!(
                    "times must increase strictly (previous {}, here {t})",
                    rows[i - 1].0
                ),
            );
        }
        c.non_negative(&pv, v);
    }
}

/// Evaluates a [`SpeedSchedule`] at increasing times without searching.
#[derive(Debug, Clone)]
pub struct SpeedCursor<'a> {
    schedule: &'a SpeedSchedule,
    i: usize,
}

impl SpeedCursor<'_> {
    /// (s [m], v [m/s], a [m/s²]) at t [s]; identical to [`SpeedSchedule::state`].
    #[inline]
    pub fn state(&mut self, t: f64) -> (f64, f64, f64) {
        self.schedule.state_from(&mut self.i, t)
    }

    /// Travelled distance s(t) [m].
    #[inline]
    pub fn distance(&mut self, t: f64) -> f64 {
        self.state(t).0
    }
}

/// The speed entry of a scenario file: `speed = 5.56` (m/s), `speed = { kmh = 20 }`,
/// `speed = { table = [[0, 0], [5, 5.56]] }` (rows [t s, v], `unit = "m/s"` or `"km/h"`), or
/// `speed = { file = "speed.csv" }` (columns `t` and `v`, units from the headers such as
/// `t [s]`, `v [km/h]`, else `unit`).
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedSpec {
    /// [m/s]
    Constant(f64),
    /// [km/h]
    Kmh(f64),
    Table {
        table: Vec<[f64; 2]>,
        unit: SpeedUnit,
    },
    File {
        file: String,
        unit: SpeedUnit,
    },
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedMap {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    table: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kmh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    unit: Option<SpeedUnit>,
}

impl<'de> Deserialize<'de> for SpeedSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SpeedSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a speed in m/s, or a table: { kmh = .. }, { table = [[t, v], ..] } \
                     or { file = \"..\" }",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<SpeedSpec, E> {
                Ok(SpeedSpec::Constant(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<SpeedSpec, E> {
                Ok(SpeedSpec::Constant(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<SpeedSpec, E> {
                Ok(SpeedSpec::Constant(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<SpeedSpec, A::Error> {
                use serde::de::Error;
                let m = SpeedMap::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                let unit = m.unit.unwrap_or_default();
                match (m.table, m.file, m.kmh) {
                    (Some(table), None, None) => Ok(SpeedSpec::Table { table, unit }),
                    (None, Some(file), None) => Ok(SpeedSpec::File { file, unit }),
                    (None, None, Some(k)) if m.unit.is_none() => Ok(SpeedSpec::Kmh(k)),
                    (None, None, Some(_)) => Err(A::Error::custom("`unit` is not used with `kmh`")),
                    _ => Err(A::Error::custom(
                        "give exactly one of `table`, `file` or `kmh`",
                    )),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for SpeedSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SpeedSpec::Constant(v) => s.serialize_f64(*v),
            SpeedSpec::Kmh(k) => SpeedMap {
                kmh: Some(*k),
                ..Default::default()
            }
            .serialize(s),
            SpeedSpec::Table { table, unit } => SpeedMap {
                table: Some(table.clone()),
                unit: Some(*unit),
                ..Default::default()
            }
            .serialize(s),
            SpeedSpec::File { file, unit } => SpeedMap {
                file: Some(file.clone()),
                unit: Some(*unit),
                ..Default::default()
            }
            .serialize(s),
        }
    }
}

/// `SpeedSchedule` reads the self-contained forms of [`SpeedSpec`] (a number, `{ kmh }`,
/// `{ table, unit }`); a `{ file }` needs the caller's files: deserialize a [`SpeedSpec`] and
/// call [`SpeedSpec::build`]. Table rules are checked while reading.
impl<'de> Deserialize<'de> for SpeedSchedule {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match SpeedSpec::deserialize(d)? {
            SpeedSpec::File { file, .. } => Err(D::Error::custom(format!(
                "speed file `{file}`: read it through SpeedSpec::build (the caller supplies files)"
            ))),
            SpeedSpec::Constant(v) => Ok(SpeedSchedule::Constant(v)),
            SpeedSpec::Kmh(v) => Ok(SpeedSchedule::Constant(v / 3.6)),
            SpeedSpec::Table { table, unit } => {
                let f = unit.to_si();
                let rows: Vec<(f64, f64)> = table.iter().map(|r| (r[0], r[1] * f)).collect();
                SpeedSchedule::from_table(&rows).map_err(D::Error::custom)
            }
        }
    }
}

/// A constant writes as a number [m/s], a table as `{ table = [[t, v], ..] }` in m/s.
impl Serialize for SpeedSchedule {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SpeedSchedule::Constant(v) => s.serialize_f64(*v),
            SpeedSchedule::Table(tb) => SpeedSpec::Table {
                table: tb.t.iter().zip(&tb.v).map(|(&t, &v)| [t, v]).collect(),
                unit: SpeedUnit::MetresPerSecond,
            }
            .serialize(s),
        }
    }
}

impl SpeedSpec {
    /// All rule violations, paths relative to the speed entry (`""` for a number,
    /// `table[i][1]` for a table cell).
    pub fn validate(&self) -> Vec<Violation> {
        let mut c = Checker::new();
        match self {
            SpeedSpec::Constant(v) => c.non_negative("", *v),
            SpeedSpec::Kmh(v) => c.non_negative("kmh", *v),
            SpeedSpec::Table { table, .. } => {
                let rows: Vec<(f64, f64)> = table.iter().map(|r| (r[0], r[1])).collect();
                check_rows(&mut c, "table", &rows);
            }
            SpeedSpec::File { file, .. } => {
                if file.trim().is_empty() {
                    c.push("file", "must name a CSV file");
                }
            }
        }
        c.violations
    }

    /// The schedule; a file is read through `source` (columns `t`, `v`).
    pub fn build(&self, source: &dyn ProfileSource) -> Result<SpeedSchedule, TerrainError> {
        let v = self.validate();
        if !v.is_empty() {
            return Err(TerrainError::Invalid(v));
        }
        match self {
            SpeedSpec::Constant(v) => Ok(SpeedSchedule::Constant(*v)),
            SpeedSpec::Kmh(v) => Ok(SpeedSchedule::Constant(v / 3.6)),
            SpeedSpec::Table { table, unit } => {
                let f = unit.to_si();
                let rows: Vec<(f64, f64)> = table.iter().map(|r| (r[0], r[1] * f)).collect();
                SpeedSchedule::from_table(&rows)
            }
            SpeedSpec::File { file, unit } => {
                let text = source.read_text(file).map_err(|e| TerrainError::Io {
                    path: file.clone(),
                    source: e,
                })?;
                speed_table_from_csv(&text, file, *unit)
            }
        }
    }
}

/// A speed table from CSV text with columns `t` and `v` (units from the headers, else
/// `unit` for v and seconds for t; one row at least). `file` names the text in error messages.
pub fn speed_table_from_csv(
    text: &str,
    file: &str,
    unit: SpeedUnit,
) -> Result<SpeedSchedule, TerrainError> {
    let spec = TableSpec {
        min_rows: 1,
        ..TableSpec::time_table(
            "t",
            vec![
                ColumnSpec::new("v")
                    .si("m/s")
                    .unit(UnitRule::HeaderOr(unit.name().into())),
            ],
        )
    };
    let t = table::parse(text, file, &spec)?;
    let v = &t.columns[0].values;
    if let Some(i) = v.iter().position(|&v| v < 0.0) {
        return Err(t
            .error_at(i, "v", format!("speed must be >= 0 (got {})", v[i]))
            .into());
    }
    let rows: Vec<(f64, f64)> = t
        .key_values()
        .iter()
        .copied()
        .zip(v.iter().copied())
        .collect();
    SpeedSchedule::from_table(&rows)
}
