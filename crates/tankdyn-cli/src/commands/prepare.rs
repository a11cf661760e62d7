//! From a loaded scenario to everything a ride-model run needs (model, course, speed, options).

use tankdyn_ride::{CourseInput, HullPoint, RideModel, RideParams, SimOptions};
use tankdyn_spec::LoadedScenario;
use tankdyn_terrain::{Course, SpeedSchedule};

use super::load::ScenarioFiles;
use crate::error::input;

/// A ride-model run, ready to go.
pub struct RideSetup {
    pub ride: RideParams,
    pub model: RideModel,
    pub course: Course,
    pub speed: SpeedSchedule,
    /// Course position of the sprung CG at t = 0 [m].
    pub start: f64,
    pub opts: SimOptions,
}

impl RideSetup {
    pub fn input(&self) -> CourseInput<'_> {
        CourseInput::new(&self.course, &self.speed, &self.ride, self.start)
    }
}

/// Builds the ride model, the course and the speed schedule of a scenario. Every failure is
/// bad input (exit code 2) located in the scenario file.
pub fn ride_setup(sc: &LoadedScenario) -> anyhow::Result<RideSetup> {
    let spec = &sc.spec;
    let vehicle = &sc.vehicle.spec;
    let (ride, _) = vehicle.ride3();
    let (_, cg, _) = vehicle.sprung_body();
    let model = RideModel::new(ride.clone()).map_err(|e| input(e.to_string()))?;
    let files = ScenarioFiles {
        scenario_file: sc.doc.file.clone(),
    };
    let speed = spec
        .speed
        .build(&files)
        .map_err(|e| input(format!("{}: key `speed`: {e}", sc.doc.origin("speed"))))?;
    let start = spec
        .start
        .unwrap_or_else(|| CourseInput::default_start(&ride));
    let needed = start + CourseInput::front_offset(&ride) + speed.distance(spec.duration) + 1.0;
    let course = course_setup(sc, needed)?;
    let opts = SimOptions {
        duration: spec.duration,
        output_dt: 1.0 / spec.output_rate,
        substeps: spec.solver.substeps,
        points: vehicle
            .points
            .iter()
            .filter(|p| {
                spec.outputs
                    .points
                    .as_ref()
                    .is_none_or(|names| names.iter().any(|n| n == &p.name))
            })
            .map(|p| HullPoint {
                name: p.name.clone(),
                x: p.at[0] - cg[0],
                y: p.at[1] - cg[1],
            })
            .collect(),
        wheel_labels: if spec.outputs.wheel_loads {
            vehicle.wheels().into_iter().map(|w| w.label).collect()
        } else {
            Vec::new()
        },
        ..SimOptions::default()
    };
    Ok(RideSetup {
        ride,
        model,
        course,
        speed,
        start,
        opts,
    })
}

/// The scenario's course, made `needed` metres long when `course.length` is not given, and
/// checked to reach that far. Failures are bad input located in the scenario file.
pub fn course_setup(sc: &LoadedScenario, needed: f64) -> anyhow::Result<Course> {
    let spec = &sc.spec;
    let files = ScenarioFiles {
        scenario_file: sc.doc.file.clone(),
    };
    let mut course_spec = spec.course.clone();
    let length_given = sc
        .doc
        .tree
        .get("course")
        .and_then(|c| c.get("length"))
        .is_some();
    if !length_given {
        course_spec.length = needed.max(course_spec.lead_in + 1.0).ceil();
    }
    let course = course_spec.build(&files).map_err(|e| {
        match e.violations().first().map(|v| format!("course.{}", v.path)) {
            Some(p) => input(format!("{}: key `{p}`: {e}", sc.doc.origin(&p))),
            None => input(format!("{}: key `course`: {e}", sc.doc.origin("course"))),
        }
    })?;
    course.check_reach(needed).map_err(|e| {
        input(format!(
            "{}: key `course.length`: {e}",
            sc.doc.origin("course.length")
        ))
    })?;
    Ok(course)
}
