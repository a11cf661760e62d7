//! Running a model: output channels, the [`Recorder`] visitor, the [`Controller`] hook
//! between steps, and [`run`].

use crate::data::{Data, StepStats};
use crate::error::MbdError;
use crate::integrator::{advance, initial_accelerations};
use crate::model::{BodyId, ForceId, JointId, Model};
use crate::spec::JointKind;

pub use tankdyn_core::{Channel, MemoryRecorder, Recorder};

/// Called between steps: reads the state, writes the model's inputs (`Data::inputs`).
pub trait Controller {
    fn update(&mut self, model: &Model, data: &Data, inputs: &mut [f64]);
}

/// Time history of a channel from a [`MemoryRecorder`] (panics on an unknown name: for tests
/// and examples).
pub trait SeriesExt {
    fn series(&self, name: &str) -> Vec<f64>;
}

impl SeriesExt for MemoryRecorder {
    fn series(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .unwrap_or_else(|| panic!("no channel `{name}`"))
    }
}

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    pub t_end: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub samples: usize,
    pub stopped_by_recorder: bool,
    pub wall_seconds: f64,
}

/// The output channels of a model, in sample order:
/// per body `x y z psi theta phi vx vy vz wx wy wz ax ay az` (ψ θ φ: Z-Y-X Euler angles; ω
/// in the world frame; a: CG acceleration, world), per joint the reaction on body j `Fx Fy Fz Tx Ty Tz` (world, at the joint
/// point) plus `angle` (revolute, cylindrical) and `disp` (prismatic, cylindrical), per
/// force element its main quantity, then energies and solver statistics.
pub fn channels(model: &Model) -> Vec<Channel> {
    let mut c = Vec::new();
    let mut push = |n: String, u: &str, d: String| {
        c.push(Channel {
            name: n,
            unit: u.to_string(),
            description: d,
        })
    };
    for b in &model.bodies {
        let n = &b.name;
        for (s, u, d) in [
            ("x", "m", "CG position x, world"),
            ("y", "m", "CG position y, world"),
            ("z", "m", "CG position z, world (Z up)"),
            (
                "psi",
                "rad",
                "yaw ψ, Z-Y-X Euler angles R = Rz(ψ)Ry(θ)Rx(φ)",
            ),
            ("theta", "rad", "pitch θ, Z-Y-X Euler angles"),
            ("phi", "rad", "roll φ, Z-Y-X Euler angles"),
            ("vx", "m/s", "CG velocity x, world"),
            ("vy", "m/s", "CG velocity y, world"),
            ("vz", "m/s", "CG velocity z, world"),
            ("wx", "rad/s", "angular velocity x, world"),
            ("wy", "rad/s", "angular velocity y, world"),
            ("wz", "rad/s", "angular velocity z, world"),
            ("ax", "m/s^2", "CG acceleration x, world"),
            ("ay", "m/s^2", "CG acceleration y, world"),
            ("az", "m/s^2", "CG acceleration z, world"),
        ] {
            push(format!("{n}.{s}"), u, format!("body `{n}`: {d}"));
        }
    }
    for j in &model.joints {
        let n = &j.name;
        for (s, u, d) in [
            ("Fx", "N", "reaction force x on body j, world"),
            ("Fy", "N", "reaction force y on body j, world"),
            ("Fz", "N", "reaction force z on body j, world"),
            (
                "Tx",
                "N*m",
                "reaction torque x on body j about the joint point, world",
            ),
            (
                "Ty",
                "N*m",
                "reaction torque y on body j about the joint point, world",
            ),
            (
                "Tz",
                "N*m",
                "reaction torque z on body j about the joint point, world",
            ),
        ] {
            push(format!("{n}.{s}"), u, format!("joint `{n}`: {d}"));
        }
        if matches!(j.kind, JointKind::Revolute | JointKind::Cylindrical) {
            push(
                format!("{n}.angle"),
                "rad",
                format!(
                    "joint `{n}`: angle of x_j from x_i about z_i, unwrapped, 0 at the initial configuration"
                ),
            );
        }
        if matches!(j.kind, JointKind::Prismatic | JointKind::Cylindrical) {
            push(
                format!("{n}.disp"),
                "m",
                format!("joint `{n}`: displacement of j along z_i"),
            );
        }
    }
    for f in &model.forces {
        let n = &f.name;
        match f.type_name() {
            "spring_damper" => {
                push(format!("{n}.length"), "m", format!("spring `{n}`: length"));
                push(
                    format!("{n}.tension"),
                    "N",
                    format!("spring `{n}`: tension (> 0 pulls the points together)"),
                );
            }
            "torsion_spring" => {
                push(
                    format!("{n}.angle"),
                    "rad",
                    format!("torsion spring `{n}`: relative angle about its axis"),
                );
            }
            "bushing" => {
                for s in ["dx", "dy", "dz"] {
                    push(
                        format!("{n}.{s}"),
                        "m",
                        format!("bushing `{n}`: deflection {s}, bushing frame on body i"),
                    );
                }
            }
            "torque" => push(
                format!("{n}.magnitude"),
                "N*m",
                format!("torque `{n}`: magnitude"),
            ),
            _ => push(
                format!("{n}.magnitude"),
                "N",
                format!("force `{n}`: magnitude"),
            ),
        }
    }
    for (s, u, d) in [
        ("energy.kinetic", "J", "kinetic energy"),
        (
            "energy.potential",
            "J",
            "potential energy: gravity and elastic elements",
        ),
        (
            "energy.dissipated",
            "J",
            "energy dissipated by dampers since t = 0",
        ),
        (
            "energy.total",
            "J",
            "kinetic + potential + dissipated (constant for a passive system without loads)",
        ),
        ("solver.h", "s", "step size of the last step"),
        (
            "solver.iterations",
            "-",
            "Newton iterations of the last step",
        ),
        (
            "solver.factorizations",
            "-",
            "numeric factorisations in the last step",
        ),
        (
            "solver.correction",
            "m|rad",
            "last Newton correction, max norm",
        ),
        (
            "solver.constraint_residual",
            "m|rad",
            "constraint residual max norm at the last iteration",
        ),
    ] {
        push(s.to_string(), u, d.to_string());
    }
    c
}

/// Fills `out` (resized to the channel count) with the current values.
pub fn sample(model: &Model, d: &Data, stats: &StepStats, out: &mut Vec<f64>) {
    out.clear();
    for b in 0..model.bodies.len() {
        let id = BodyId(b as u32);
        let x = d.position(id);
        let e = d.euler_zyx(id);
        let v = d.velocity(id);
        let w = d.angular_velocity(id);
        let a = &d.acc[6 * b..6 * b + 3];
        out.extend_from_slice(&[
            x.x, x.y, x.z, e[0], e[1], e[2], v.x, v.y, v.z, w.x, w.y, w.z, a[0], a[1], a[2],
        ]);
    }
    for (j, jt) in model.joints.iter().enumerate() {
        let (f, t) = d.joint_reaction(model, JointId(j as u32));
        out.extend_from_slice(&[f.x, f.y, f.z, t.x, t.y, t.z]);
        if matches!(jt.kind, JointKind::Revolute | JointKind::Cylindrical) {
            out.push(d.joint_angle[j]);
        }
        if matches!(jt.kind, JointKind::Prismatic | JointKind::Cylindrical) {
            out.push(d.joint_displacement(model, JointId(j as u32)));
        }
    }
    for (fi, f) in model.forces.iter().enumerate() {
        let q = crate::analysis::force_quantities(model, d, ForceId(fi as u32));
        match f.type_name() {
            "spring_damper" => out.extend_from_slice(&q[..2]),
            "torsion_spring" => out.push(q[0]),
            "bushing" => out.extend_from_slice(&q[..3]),
            _ => out.push(q[0]),
        }
    }
    let e = d.energy(model);
    out.extend_from_slice(&[
        e.kinetic,
        e.potential,
        e.dissipated,
        e.kinetic + e.potential + e.dissipated,
    ]);
    out.extend_from_slice(&[
        stats.h,
        stats.iterations as f64,
        stats.factorizations as f64,
        stats.correction,
        stats.constraint_residual,
    ]);
}

/// Runs from the current state of `data` to `model.solver.t_end`, delivering a sample at the
/// start and every `output_interval`. The controller is called before every step. On
/// divergence the recorder has all samples up to the last good one, and the
/// error (with time, element, quantity) is returned.
pub fn run(
    model: &Model,
    data: &mut Data,
    recorder: &mut dyn Recorder,
    mut controller: Option<&mut dyn Controller>,
) -> Result<RunSummary, MbdError> {
    let start = std::time::Instant::now();
    let ch = channels(model);
    recorder.begin(&ch);
    let mut buf = Vec::with_capacity(ch.len());
    let mut summary = RunSummary::default();
    let finish = |rec: &mut dyn Recorder, s: &mut RunSummary, d: &Data| {
        s.t_end = d.time;
        s.steps = d.totals.steps;
        s.rejected_steps = d.totals.rejected;
        s.newton_iterations = d.totals.iterations;
        s.factorizations = d.totals.factorizations;
        s.wall_seconds = start.elapsed().as_secs_f64();
        let _ = rec;
    };
    if let Some(c) = controller.as_deref_mut() {
        let mut inputs = data.inputs.clone();
        c.update(model, data, &mut inputs);
        data.inputs.copy_from_slice(&inputs);
    }
    if let Err(e) = initialize(model, data) {
        finish(recorder, &mut summary, data);
        return Err(e);
    }
    sample(model, data, &data.last_step.clone(), &mut buf);
    summary.samples += 1;
    if recorder.record(data.time, &buf).is_break() {
        summary.stopped_by_recorder = true;
        finish(recorder, &mut summary, data);
        return Ok(summary);
    }
    let h = model.solver.h;
    let n_steps = ((model.solver.t_end - data.time) / h - 1e-9)
        .ceil()
        .max(0.0) as usize;
    let mut inputs = data.inputs.clone();
    for k in 1..=n_steps {
        if let Some(c) = controller.as_deref_mut() {
            inputs.copy_from_slice(&data.inputs);
            c.update(model, data, &mut inputs);
            data.inputs.copy_from_slice(&inputs);
        }
        let hk = (model.solver.t_end - data.time).min(h);
        match step(model, data, Some(hk)) {
            Ok(st) => {
                if k % model.solver.output_every == 0 || k == n_steps {
                    sample(model, data, &st, &mut buf);
                    summary.samples += 1;
                    if recorder.record(data.time, &buf).is_break() {
                        summary.stopped_by_recorder = true;
                        break;
                    }
                }
            }
            Err(e) => {
                finish(recorder, &mut summary, data);
                return Err(e);
            }
        }
    }
    finish(recorder, &mut summary, data);
    Ok(summary)
}

/// Steps `data` by one nominal step `model.solver.h` (or `h` if given): for callers that run
/// their own loop (split step: read sensors, set `data.inputs`, step). After the step the
/// state guard ([`Data::check_state`]) runs and the contact elements commit their history.
/// Consistent initial accelerations and multipliers (what [`run`] does before its first
/// sample, so that a caller stepping with [`step`] samples the same t = 0); nothing when the
/// state is initialised already.
pub fn initialize(model: &Model, data: &mut Data) -> Result<(), MbdError> {
    if !data.initialized {
        initial_accelerations(model, data)?;
    }
    Ok(())
}

pub fn step(model: &Model, data: &mut Data, h: Option<f64>) -> Result<StepStats, MbdError> {
    data.refresh_factorization(model)?;
    let st = advance(model, data, h.unwrap_or(model.solver.h))?;
    data.check_state(model)?;
    data.commit_history(model);
    Ok(st)
}
