//! A shipped scenario made ready to run in a test: the ride model, its course and speed, the
//! run options and the armament, built the way `tankdyn run` builds them (the same course
//! length rule, start position, output points and wheel channels), so that a test sees the
//! same numbers as the command line.

#![allow(dead_code)]

use std::sync::Arc;

use tankdyn_armament::{
    ArmamentError, ArmamentModel, ArmamentRunSpec, ArmamentSpec, ArmamentStepper, CHANNELS,
    Geometry, HullChannels,
};
use tankdyn_core::Channel;
use tankdyn_ride::{
    CourseInput, CourseMemory, HullPoint, RideModel, RideParams, RideSim, RideState, SimOptions,
};
use tankdyn_terrain::{Course, ProfileSource, SpeedSchedule};

/// The shipped scenarios that run the ride model (with the T-72's armament unless disabled).
pub const RIDE_SCENARIOS: [&str; 10] = [
    "t72_class_d_20kmh",
    "t72_platform",
    "t72_half_round",
    "t72_sine_roll",
    "t72_stab_class_d_on",
    "t72_stab_class_d_off",
    "t72_stab_class_d_ff",
    "t72_stab_platform",
    "t72_stab_slew",
    "t72_stab_ratio",
];

/// Data files next to the scenario files (none of the ride scenarios reads one today).
struct ScenarioDir;
impl ProfileSource for ScenarioDir {
    fn read_text(&self, path: &str) -> std::io::Result<String> {
        std::fs::read_to_string(scenario_dir().join(path))
    }
}

fn scenario_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

pub struct Scenario {
    pub name: String,
    pub ride: RideParams,
    pub model: Arc<RideModel>,
    pub course: Arc<Course>,
    pub speed: Arc<SpeedSchedule>,
    /// Course position of the sprung CG at t = 0 [m].
    pub start: f64,
    pub opts: SimOptions,
    /// The compiled armament and the scenario's `[armament]` table, when it runs.
    pub armament: Option<(Arc<ArmamentModel>, ArmamentRunSpec)>,
}

impl Scenario {
    /// Loads `scenarios/<name>.toml` with `sets` (`PATH=VALUE`, `vehicle.` for the vehicle).
    pub fn load(name: &str, sets: &[&str]) -> Self {
        let file = scenario_dir().join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&file).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let sc = tankdyn_spec::load_scenario(
            &format!("builtin:{name}.toml"),
            &text,
            &tankdyn_spec::builtin::BuiltinResolver,
            &sets,
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let spec = &sc.spec;
        let vehicle = &sc.vehicle.spec;
        let (ride, _) = vehicle.ride3();
        let (_, cg, _) = vehicle.sprung_body();
        let model = Arc::new(RideModel::new(ride.clone()).unwrap());
        let speed = spec.speed.build(&ScenarioDir).unwrap();
        let start = spec
            .start
            .unwrap_or_else(|| CourseInput::default_start(&ride));
        let needed = start + CourseInput::front_offset(&ride) + speed.distance(spec.duration) + 1.0;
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
        let course = course_spec.build(&ScenarioDir).unwrap();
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
        let run: ArmamentRunSpec = match &spec.armament {
            Some(v) => tankdyn_armament::parse(v).unwrap(),
            None => ArmamentRunSpec::default(),
        };
        let armament = match (&vehicle.armament, geometry(vehicle)) {
            (Some(value), Some(geometry)) if run.enabled => {
                let aspec: ArmamentSpec = tankdyn_armament::parse(value).unwrap();
                let m = ArmamentModel::new(aspec, geometry).unwrap();
                Some((Arc::new(m), run))
            }
            _ => None,
        };
        Self {
            name: name.to_string(),
            ride,
            model,
            course: Arc::new(course),
            speed: Arc::new(speed),
            start,
            opts,
            armament,
        }
    }

    /// The road input of a run from t = 0.
    pub fn input(&self) -> CourseInput {
        CourseInput::new(
            Arc::clone(&self.course),
            Arc::clone(&self.speed),
            &self.ride,
            self.start,
        )
    }
}

/// The armament's geometry from a vehicle description: its `[turret]` and `[gun]` bodies and
/// its sprung-mass CG (as `tankdyn run` takes it); `None` without a turret or a gun.
pub fn geometry(v: &tankdyn_spec::VehicleSpec) -> Option<Geometry> {
    let (t, g) = (v.turret.as_ref()?, v.gun.as_ref()?);
    Some(Geometry {
        turret_mass: t.mass,
        turret_cg: t.cg,
        turret_izz: t.inertia.zz,
        ring: t.ring,
        gun_mass: g.mass,
        gun_cg: g.cg,
        gun_iyy: g.inertia.yy,
        gun_izz: g.inertia.zz,
        trunnion: g.trunnion,
        barrel_length: g.barrel_length,
        sprung_cg: v.sprung_body().1,
    })
}

/// FNV-1a over the bits of every value: a fingerprint of a run's output.
#[derive(Debug, Clone, Copy)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn push(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// The ride model and the armament stepped together one output interval at a time, the way
/// an application drives them: ride step, then the armament follows to the same time.
pub struct Coupled {
    pub ride: RideSim,
    pub arm: Option<ArmamentStepper>,
    hull: HullChannels,
    pub channels: Vec<Channel>,
    /// The current sample: hull channels, then the armament's.
    pub sample: Vec<f64>,
    n_ride: usize,
}

/// A snapshot of a [`Coupled`] run.
#[derive(Clone)]
pub struct CoupledState {
    ride: RideState<CourseMemory>,
    arm: Option<ArmamentStepper>,
    sample: Vec<f64>,
}

#[derive(Debug)]
pub enum CoupledError {
    Ride(tankdyn_ride::RideError),
    Armament(ArmamentError),
}

impl Coupled {
    /// Starts at t = 0 with `run` as the armament's settings (the scenario's when `None`); the
    /// first sample is in `sample`.
    pub fn new(sc: &Scenario, run: Option<&ArmamentRunSpec>) -> Self {
        let ride = RideSim::new(Arc::clone(&sc.model), sc.input(), &sc.opts).unwrap();
        let hull = HullChannels::find(ride.channels()).unwrap();
        let arm = sc
            .armament
            .as_ref()
            .map(|(m, r)| ArmamentStepper::new(Arc::clone(m), run.unwrap_or(r)).unwrap());
        let n_ride = ride.channels().len();
        let channels = match arm {
            Some(_) => tankdyn_armament::coupled_channels(ride.channels()),
            None => ride.channels().to_vec(),
        };
        let mut c = Self {
            sample: vec![0.0; channels.len()],
            channels,
            ride,
            arm,
            hull,
            n_ride,
        };
        let t = c.ride.output(&mut c.sample[..n_ride]).unwrap();
        c.follow(t).unwrap();
        c
    }

    fn follow(&mut self, t: f64) -> Result<(), CoupledError> {
        if let Some(arm) = &mut self.arm {
            let (hull_part, arm_part) = self.sample.split_at_mut(self.n_ride);
            let h = self.hull.sample(hull_part);
            arm.advance(t, &h, arm_part)
                .map_err(CoupledError::Armament)?;
        }
        Ok(())
    }

    /// One output interval; the new sample is in `sample`.
    pub fn step(&mut self) -> Result<f64, CoupledError> {
        let t = self
            .ride
            .step(&mut self.sample[..self.n_ride])
            .map_err(CoupledError::Ride)?;
        self.follow(t)?;
        Ok(t)
    }

    pub fn snapshot(&self) -> CoupledState {
        CoupledState {
            ride: self.ride.snapshot(),
            arm: self.arm.clone(),
            sample: self.sample.clone(),
        }
    }

    pub fn restore(&mut self, s: &CoupledState) {
        self.ride.restore(&s.ride);
        self.arm.clone_from(&s.arm);
        self.sample.copy_from_slice(&s.sample);
    }

    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> usize {
        self.channels
            .iter()
            .position(|c| c.name == name)
            .unwrap_or_else(|| panic!("no channel {name}"))
    }

    /// The hull channels and the armament channels that existed before the gyro channels were
    /// added (the width the fingerprints cover).
    pub fn original_width(&self) -> usize {
        self.n_ride
            + if self.arm.is_some() {
                CHANNELS.len() - 8
            } else {
                0
            }
    }
}
