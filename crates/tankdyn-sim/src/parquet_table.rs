//! A study's table as Parquet (the `parquet` crate's column writers, no Arrow runtime): one
//! row group, uncompressed; columns typed as Arrow reads them — `case`, `point` (and `seed`)
//! int64, each varied parameter double when every value is a plain number (else its text as
//! written, `x0.5` for a factor), `status` and `error` UTF-8 strings, each figure an optional
//! double (null where a case failed or lacks it). The file's key–value metadata carries
//! `tankdyn.units` (column → unit, JSON) and `tankdyn.study` (tankdyn's version, the scenario,
//! the study file, its fingerprint, design and seeds, JSON).

use std::path::Path;
use std::sync::Arc;

use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde_json::json;

use crate::error::{Result, SimError};
use crate::study::{Plan, StudyRow};

/// Writes `rows` of `plan` with the figure columns `figs` to `path`.
pub fn write(
    path: &Path,
    plan: &Plan,
    rows: &[StudyRow],
    figs: &[String],
    units: &std::collections::BTreeMap<String, String>,
) -> Result<()> {
    write_inner(path, plan, rows, figs, units)
        .map_err(|e| SimError::run(format!("cannot write {}: {e}", path.display())))
}

/// One column's data.
enum Col {
    Int(Vec<i64>),
    /// Values and definition levels (1 present, 0 null).
    OptInt(Vec<i64>, Vec<i16>),
    Double(Vec<f64>),
    OptDouble(Vec<f64>, Vec<i16>),
    Text(Vec<ByteArray>),
    OptText(Vec<ByteArray>, Vec<i16>),
}

fn write_inner(
    path: &Path,
    plan: &Plan,
    rows: &[StudyRow],
    figs: &[String],
    units: &std::collections::BTreeMap<String, String>,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    use parquet::basic::{LogicalType, Repetition, Type as Phys};
    let mc = plan.spec.monte_carlo.is_some();
    let mut fields: Vec<(String, Col)> = vec![
        (
            "case".into(),
            Col::Int(rows.iter().map(|r| r.case as i64).collect()),
        ),
        (
            "point".into(),
            Col::Int(rows.iter().map(|r| r.point as i64).collect()),
        ),
    ];
    if mc {
        let (v, d) = optional(rows.iter().map(|r| r.seed));
        fields.push(("seed".into(), Col::OptInt(v, d)));
    }
    for (k, name) in plan.columns.iter().enumerate() {
        let texts: Vec<&str> = rows.iter().map(|r| r.values[k].as_str()).collect();
        let nums: Option<Vec<f64>> = texts.iter().map(|t| t.parse::<f64>().ok()).collect();
        fields.push((
            name.clone(),
            match nums {
                Some(v) => Col::Double(v),
                None => Col::Text(texts.iter().map(|t| ByteArray::from(*t)).collect()),
            },
        ));
    }
    fields.push((
        "status".into(),
        Col::Text(
            rows.iter()
                .map(|r| ByteArray::from(r.status.as_str()))
                .collect(),
        ),
    ));
    let (v, d) = optional(rows.iter().map(|r| r.error.as_deref().map(ByteArray::from)));
    fields.push(("error".into(), Col::OptText(v, d)));
    for f in figs {
        let (v, d) = optional(rows.iter().map(|r| r.figures.get(f).copied()));
        fields.push((f.clone(), Col::OptDouble(v, d)));
    }
    let schema_fields = fields
        .iter()
        .map(|(name, c)| {
            let (phys, rep, text) = match c {
                Col::Int(_) => (Phys::INT64, Repetition::REQUIRED, false),
                Col::OptInt(..) => (Phys::INT64, Repetition::OPTIONAL, false),
                Col::Double(_) => (Phys::DOUBLE, Repetition::REQUIRED, false),
                Col::OptDouble(..) => (Phys::DOUBLE, Repetition::OPTIONAL, false),
                Col::Text(_) => (Phys::BYTE_ARRAY, Repetition::REQUIRED, true),
                Col::OptText(..) => (Phys::BYTE_ARRAY, Repetition::OPTIONAL, true),
            };
            let mut b = Type::primitive_type_builder(name, phys).with_repetition(rep);
            if text {
                b = b.with_logical_type(Some(LogicalType::String));
            }
            b.build().map(Arc::new)
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let schema = Arc::new(
        Type::group_type_builder("tankdyn_study")
            .with_fields(schema_fields)
            .build()?,
    );
    let units: serde_json::Map<String, serde_json::Value> = figs
        .iter()
        .filter_map(|f| {
            units
                .get(f)
                .filter(|u| !u.is_empty())
                .map(|u| (f.clone(), json!(u)))
        })
        .collect();
    let meta = json!({
        "tankdyn_version": env!("CARGO_PKG_VERSION"),
        "scenario": plan.scenario.as_deref().unwrap_or(crate::files::DEFAULT_SCENARIO),
        "study_file": plan.file,
        "fingerprint": plan.fingerprint,
        "design": plan.spec.design,
        "lhs_seed": plan.spec.seed,
        "monte_carlo": plan.spec.monte_carlo,
    });
    let props = Arc::new(
        WriterProperties::builder()
            .set_key_value_metadata(Some(vec![
                KeyValue::new("tankdyn.units".into(), serde_json::to_string(&units)?),
                KeyValue::new("tankdyn.study".into(), serde_json::to_string(&meta)?),
            ]))
            .build(),
    );
    let file = std::fs::File::create(path)?;
    let mut w = SerializedFileWriter::new(file, schema, props)?;
    let mut rg = w.next_row_group()?;
    for (_, c) in &fields {
        let mut col = rg
            .next_column()?
            .ok_or("the schema and the columns differ")?;
        match c {
            Col::Int(v) => {
                col.typed::<Int64Type>().write_batch(v, None, None)?;
            }
            Col::OptInt(v, d) => {
                col.typed::<Int64Type>().write_batch(v, Some(d), None)?;
            }
            Col::Double(v) => {
                col.typed::<DoubleType>().write_batch(v, None, None)?;
            }
            Col::OptDouble(v, d) => {
                col.typed::<DoubleType>().write_batch(v, Some(d), None)?;
            }
            Col::Text(v) => {
                col.typed::<ByteArrayType>().write_batch(v, None, None)?;
            }
            Col::OptText(v, d) => {
                col.typed::<ByteArrayType>().write_batch(v, Some(d), None)?;
            }
        }
        col.close()?;
    }
    rg.close()?;
    w.close()?;
    Ok(())
}

/// The present values and the definition levels of an optional column.
fn optional<T>(it: impl Iterator<Item = Option<T>>) -> (Vec<T>, Vec<i16>) {
    let (mut v, mut d) = (Vec::new(), Vec::new());
    for x in it {
        match x {
            Some(x) => {
                v.push(x);
                d.push(1);
            }
            None => d.push(0),
        }
    }
    (v, d)
}
