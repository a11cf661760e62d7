//! The hull ride model (`tankdyn-ride`) of a vehicle: natural modes and frequency response to
//! road input.

use numpy::{Complex64, IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tankdyn_ride::{RideModel, RoadInput};

use crate::conv::to_py;
use crate::errors::{ProblemFields, input_error};
use crate::spec::Vehicle;

/// The compiled ride model of a (validated) vehicle.
fn model(py: Python<'_>, v: &Vehicle) -> PyResult<RideModel> {
    let (ride, _) = v.loaded.spec.ride3();
    RideModel::new(ride).map_err(|e| {
        input_error(
            py,
            vec![ProblemFields {
                file: Some(v.loaded.doc.file.clone()),
                line: None,
                key: String::new(),
                rule: e.to_string(),
                overridden_by: None,
            }],
        )
    })
}

/// Undamped and damped modes of the hull on its suspension, sorted by undamped frequency:
/// a list of dicts with the fields of `tankdyn_ride::Mode` (`shape` = [z m, pitch rad,
/// roll rad], mass-normalised; `energy_share` = [bounce, pitch, roll]).
#[pyfunction]
pub fn modes<'py>(py: Python<'py>, vehicle: &Vehicle) -> PyResult<Bound<'py, PyAny>> {
    let m = model(py, vehicle)?;
    to_py(py, &m.modes())
}

/// Frequency response of bounce [m/m], pitch [rad/m], roll [rad/m] and the vertical
/// acceleration of every hull point [(m/s²)/m] to a unit road amplitude at each frequency
/// [Hz]. `speed` [m/s]: a road travelled at that speed (wheelbase delay), with `tracks`
/// `in-phase`, `anti-phase` or `left`; `None`: every wheel moved together.
#[pyfunction]
pub fn frf<'py>(
    py: Python<'py>,
    vehicle: &Vehicle,
    frequency: PyReadonlyArray1<'py, f64>,
    speed: Option<f64>,
    tracks: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let bad = |key: &str, rule: String| input_error(py, vec![ProblemFields::argument(key, rule)]);
    let input = match speed {
        Some(v) if !(v > 0.0 && v.is_finite()) => {
            return Err(bad(
                "speed",
                format!("must be > 0 m/s and finite (got {v})"),
            ));
        }
        Some(speed) => RoadInput::Travelling {
            speed,
            right_sign: match tracks {
                "in-phase" => 1.0,
                "anti-phase" => -1.0,
                "left" => 0.0,
                other => {
                    return Err(bad(
                        "tracks",
                        format!("must be 'in-phase', 'anti-phase' or 'left' (got {other:?})"),
                    ));
                }
            },
        },
        None if tracks != "in-phase" => {
            return Err(bad(
                "tracks",
                "needs a speed (a travelled road); without one every wheel moves together".into(),
            ));
        }
        None => RoadInput::AllWheels,
    };
    let f = frequency.as_array().to_vec();
    if let Some(bad_f) = f.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(bad(
            "frequency",
            format!("every frequency must be > 0 Hz and finite (got {bad_f})"),
        ));
    }
    let m = model(py, vehicle)?;
    let spec = &vehicle.loaded.spec;
    let (hull, points) = py.detach(|| {
        let response = tankdyn_sim::modes::FrequencyResponse::new(&m, spec);
        let mut hull = vec![Vec::with_capacity(f.len()); 3];
        let mut points = vec![Vec::with_capacity(f.len()); spec.points.len()];
        let mut az = Vec::new();
        for &fi in &f {
            let h = response.at(fi, input, &mut az);
            for (out, c) in hull.iter_mut().zip(h.iter()) {
                out.push(Complex64::new(c.re, c.im));
            }
            for (out, c) in points.iter_mut().zip(&az) {
                out.push(Complex64::new(c.re, c.im));
            }
        }
        (hull, points)
    });
    let d = PyDict::new(py);
    d.set_item("frequency", f.into_pyarray(py))?;
    for (name, h) in ["bounce", "pitch", "roll"].iter().zip(hull) {
        d.set_item(*name, h.into_pyarray(py))?;
    }
    let pd = PyDict::new(py);
    for (p, az) in spec.points.iter().zip(points) {
        pd.set_item(&p.name, az.into_pyarray(py))?;
    }
    d.set_item("points", pd)?;
    Ok(d)
}
