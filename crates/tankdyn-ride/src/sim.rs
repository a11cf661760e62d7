//! Time integration by exact discretisation.
//!
//! With x = [q − q_s, q̇] (deviation from level static equilibrium, so gravity drops out) the
//! model is the linear system ẋ = A x + B_z z(t) + B_v ż(t), A = [[0, I], [−M⁻¹K, −M⁻¹C]],
//! B_z = [0; M⁻¹K_w], B_v = [0; M⁻¹C_w], K_w = [k_i b_i], C_w = [c_i b_i].
//!
//! Over one step [t_k, t_k + h] each wheel's input is represented by the cubic Hermite
//! polynomial through (z_k, ż_k) and (z_{k+1}, ż_{k+1}); the exact solution of the linear
//! ODE for that input is
//!   x_{k+1} = e^{hA} x_k + Σ_j j!·Ψ_{j+1}(h)·F_j,  Ψ_m(h) = ∫_0^h e^{A(h−σ)} σ^{m−1}/(m−1)! dσ,
//! with F_j the coefficient of σ^j in B_z z(σ) + B_v ż(σ). Ψ_1..Ψ_4 come from one matrix
//! exponential of an augmented 30×30 matrix, once per step size. The only approximation is
//! the Hermite representation of the input inside a step: its error is O(h⁴) in the input, so
//! the method converges with order 4 in h and is exact for inputs that are cubic in time.
//!
//! Per step the work is fixed: one 6×6 and one 12×2n matrix–vector product and 2n terrain
//! look-ups, with no allocation.
//!
//! [`RideSim`] is the stepper (it owns model, input and state; one output interval per call;
//! snapshot and restore); [`simulate`] drives one to the end of a run.

use std::ops::ControlFlow;
use std::sync::Arc;

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use tankdyn_core::{Channel, Recorder};

use crate::{RideError, RideModel};

/// Road input under the wheels: fills z_i [m] and ż_i [m/s] at time t for every wheel, in the
/// order of `RideParams::wheels`. Called with non-decreasing t.
pub trait WheelInput {
    fn eval(&mut self, t: f64, z: &mut [f64], zdot: &mut [f64]);
    /// Forward speed [m/s] and travelled distance [m] of the hull at t, for the output.
    fn travel(&mut self, _t: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// The step matrices of the exact discretisation for one step size.
#[derive(Debug, Clone)]
pub struct Discretisation {
    /// Step size h [s].
    pub h: f64,
    /// Φ = e^{hA}.
    /// Column c of Φ, rows 0..6, padded to 8 lanes (column-major so the products vectorise).
    pub phi: [[f64; 8]; 6],
    /// Column j (j < n: z_j, j ≥ n: ż_{j−n}) of [G_right; G_left] (12 rows): the first six
    /// rows multiply the input at the end of the step, the last six the input at its start.
    /// Rows 12..15 of column j: the input's share of q̈ (acc_u[j]), so one pass over the
    /// input gives the step and the output accelerations.
    pub g: Vec<[f64; 16]>,
    /// q̈ = Σ_c acc_x[c]·x_c + Σ_j acc_u[j]·u_j (columns, 3 rows padded to 4 lanes).
    pub acc_x: [[f64; 4]; 6],
    pub acc_u: Vec<[f64; 4]>,
}

impl RideModel {
    /// The continuous state matrices A (6×6), B_z and B_v (6×n).
    pub fn state_space(&self) -> (SMatrix<f64, 6, 6>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.wheel_count();
        let minv = self
            .mass_matrix
            .try_inverse()
            .expect("M is positive definite after validation");
        let mut a = SMatrix::<f64, 6, 6>::zeros();
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-minv * self.stiffness_matrix));
        a.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-minv * self.damping_matrix));
        let mut bz = DMatrix::zeros(6, n);
        let mut bv = DMatrix::zeros(6, n);
        for (i, (w, b)) in self.params.wheels.iter().zip(&self.levers).enumerate() {
            let mk = minv * (*b * w.k);
            let mc = minv * (*b * w.c);
            for r in 0..3 {
                bz[(3 + r, i)] = mk[r];
                bv[(3 + r, i)] = mc[r];
            }
        }
        (a, bz, bv)
    }

    /// Builds the step matrices for step size `h` [s].
    pub fn discretise(&self, h: f64) -> Discretisation {
        let n = self.wheel_count();
        let (a, bz, bv) = self.state_space();
        // exp(h·[[A, I, 0, 0, 0], [0, 0, I, 0, 0], [0, 0, 0, I, 0], [0, 0, 0, 0, I], [0; 5]])
        // has the top block row [e^{hA}, Ψ1, Ψ2, Ψ3, Ψ4].
        let mut big = DMatrix::<f64>::zeros(30, 30);
        for r in 0..6 {
            for c in 0..6 {
                big[(r, c)] = a[(r, c)] * h;
            }
        }
        for blk in 0..4 {
            for d in 0..6 {
                big[(6 * blk + d, 6 * (blk + 1) + d)] = h;
            }
        }
        let e = big.exp();
        let psi = |m: usize| e.view((0, 6 * m), (6, 6)).into_owned();
        let fact = [1.0, 1.0, 2.0, 6.0];
        let p: Vec<DMatrix<f64>> = (0..4).map(|j| psi(j + 1) * fact[j]).collect();
        // Forcing Σ σ^j F_j with F0 = Bz a0 + Bv a1, F1 = Bz a1 + 2 Bv a2,
        // F2 = Bz a2 + 3 Bv a3, F3 = Bz a3; collect by Hermite coefficient a_j.
        let q0 = &p[0] * &bz;
        let q1 = &p[0] * &bv + &p[1] * &bz;
        let q2 = &p[1] * &bv * 2.0 + &p[2] * &bz;
        let q3 = &p[2] * &bv * 3.0 + &p[3] * &bz;
        // a0 = z_k, a1 = ż_k, a2 = (−3z_k − 2hż_k + 3z_{k+1} − hż_{k+1})/h²,
        // a3 = (2z_k + hż_k − 2z_{k+1} + hż_{k+1})/h³.
        let (h2, h3) = (h * h, h * h * h);
        let ga = &q0 - &q2 * (3.0 / h2) + &q3 * (2.0 / h3);
        let gb = &q1 - &q2 * (2.0 / h) + &q3 * (1.0 / h2);
        let gc = &q2 * (3.0 / h2) - &q3 * (2.0 / h3);
        let gd = -&q2 * (1.0 / h) + &q3 * (1.0 / h2);
        let mut g = vec![[0.0; 16]; 2 * n];
        for j in 0..n {
            for r in 0..6 {
                g[j][r] = gc[(r, j)];
                g[n + j][r] = gd[(r, j)];
                g[j][6 + r] = ga[(r, j)];
                g[n + j][6 + r] = gb[(r, j)];
            }
        }
        let mut phi = [[0.0; 8]; 6];
        for r in 0..6 {
            for c in 0..6 {
                phi[c][r] = e[(r, c)];
            }
        }
        let mut acc_x = [[0.0; 4]; 6];
        for r in 0..3 {
            for c in 0..6 {
                acc_x[c][r] = a[(3 + r, c)];
            }
        }
        let mut acc_u = vec![[0.0; 4]; 2 * n];
        for j in 0..n {
            for r in 0..3 {
                acc_u[j][r] = bz[(3 + r, j)];
                acc_u[n + j][r] = bv[(3 + r, j)];
                g[j][12 + r] = bz[(3 + r, j)];
                g[n + j][12 + r] = bv[(3 + r, j)];
            }
        }
        Discretisation {
            h,
            phi,
            g,
            acc_x,
            acc_u,
        }
    }
}

/// A named point on the hull whose vertical acceleration is an output channel.
#[derive(Debug, Clone, PartialEq)]
pub struct HullPoint {
    pub name: String,
    /// Forward of the sprung-mass CG [m].
    pub x: f64,
    /// Left of the sprung-mass CG [m].
    pub y: f64,
}

/// How to run.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Simulated time [s].
    pub duration: f64,
    /// Output interval [s].
    pub output_dt: f64,
    /// Integration steps per output interval (h = output_dt / substeps).
    pub substeps: usize,
    /// Points whose vertical acceleration is recorded as `<name>_az`.
    pub points: Vec<HullPoint>,
    /// Labels of the wheels for the `wheel_<label>_load` channels; empty = no wheel channels.
    pub wheel_labels: Vec<String>,
    /// Gravity [m/s²] (for the static wheel loads in the load channels).
    pub gravity: f64,
    /// Initial deviation state [z, θ, φ, ż, θ̇, φ̇] from level static equilibrium; `None` starts
    /// in static equilibrium on the terrain under the wheels at t = 0, at rest.
    pub initial_state: Option<[f64; 6]>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            duration: 10.0,
            output_dt: 1e-3,
            substeps: 1,
            points: Vec::new(),
            wheel_labels: Vec::new(),
            gravity: tankdyn_core::STANDARD_GRAVITY,
            initial_state: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunReport {
    pub steps: u64,
    pub samples: u64,
    /// Simulated time reached [s].
    pub end_time: f64,
    /// True when the recorder stopped the run early.
    pub stopped_by_recorder: bool,
    /// Number of output samples at which some wheel load was negative (the linear model then
    /// pulls the hull to the ground: the wheel would in reality lift off).
    pub lift_off_samples: u64,
}

/// Names of the fixed channels, in order, before the points and wheels.
pub const HULL_CHANNELS: [(&str, &str, &str); 11] = [
    (
        "hull.z",
        "m",
        "sprung-mass CG vertical displacement from static equilibrium on level ground, Z up",
    ),
    (
        "hull.pitch",
        "rad",
        "hull pitch about +Y (ISO 8855: positive nose down)",
    ),
    (
        "hull.roll",
        "rad",
        "hull roll about +X (ISO 8855: positive left side up)",
    ),
    ("hull.z_rate", "m/s", "d/dt hull.z"),
    ("hull.pitch_rate", "rad/s", "d/dt hull.pitch"),
    ("hull.roll_rate", "rad/s", "d/dt hull.roll"),
    ("hull.z_acc", "m/s^2", "d²/dt² hull.z"),
    ("hull.pitch_acc", "rad/s^2", "d²/dt² hull.pitch"),
    ("hull.roll_acc", "rad/s^2", "d²/dt² hull.roll"),
    ("hull.speed", "m/s", "forward speed of the hull"),
    (
        "hull.distance",
        "m",
        "distance of the hull CG along the course",
    ),
];

/// The channel list a run with these options records.
pub fn channels(opts: &SimOptions) -> Vec<Channel> {
    let mut ch: Vec<Channel> = HULL_CHANNELS
        .iter()
        .map(|(n, u, d)| Channel::new(n, u, d))
        .collect();
    for p in &opts.points {
        ch.push(Channel::new(
            &format!("{}.az", p.name),
            "m/s^2",
            &format!(
                "vertical acceleration of hull point {} (x = {} m, y = {} m from the CG), Z up",
                p.name, p.x, p.y
            ),
        ));
    }
    for l in &opts.wheel_labels {
        ch.push(Channel::new(
            &format!("wheel_{l}.load"),
            "N",
            &format!(
                "vertical load of road wheel {l} (static + spring + damper), compression positive"
            ),
        ));
    }
    ch
}

/// Multiply-add as the loop uses it: fused where the CPU has FMA, plain elsewhere (a
/// software `mul_add` would be slow).
trait MulAdd {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
    /// Σ_j cols[j]·u_j for 16-row columns.
    #[inline(always)]
    fn gemv16(cols: &[[f64; 16]], u: &[f64]) -> [f64; 16] {
        let mut acc = [0.0; 16];
        for (col, &uj) in cols.iter().zip(u) {
            for r in 0..16 {
                acc[r] = Self::mul_add(col[r], uj, acc[r]);
            }
        }
        acc
    }
}
struct Plain;
impl MulAdd for Plain {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}
#[cfg(target_arch = "x86_64")]
struct Fused;
#[cfg(target_arch = "x86_64")]
impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    /// Four 256-bit accumulators, one broadcast and four fused multiply-adds per column
    /// (the compiler's own vectorisation stays at 128 bits here).
    #[inline(always)]
    fn gemv16(cols: &[[f64; 16]], u: &[f64]) -> [f64; 16] {
        use std::arch::x86_64::*;
        // SAFETY: `Fused` is only used inside `RideSim::drive_avx2` and `input_product`, which
        // run only after AVX2 and FMA were detected; every load and store stays inside a [f64; 16].
        unsafe {
            let mut a0 = _mm256_setzero_pd();
            let mut a1 = _mm256_setzero_pd();
            let mut a2 = _mm256_setzero_pd();
            let mut a3 = _mm256_setzero_pd();
            for (col, &uj) in cols.iter().zip(u) {
                let b = _mm256_set1_pd(uj);
                let p = col.as_ptr();
                a0 = _mm256_fmadd_pd(_mm256_loadu_pd(p), b, a0);
                a1 = _mm256_fmadd_pd(_mm256_loadu_pd(p.add(4)), b, a1);
                a2 = _mm256_fmadd_pd(_mm256_loadu_pd(p.add(8)), b, a2);
                a3 = _mm256_fmadd_pd(_mm256_loadu_pd(p.add(12)), b, a3);
            }
            let mut out = [0.0; 16];
            _mm256_storeu_pd(out.as_mut_ptr(), a0);
            _mm256_storeu_pd(out.as_mut_ptr().add(4), a1);
            _mm256_storeu_pd(out.as_mut_ptr().add(8), a2);
            _mm256_storeu_pd(out.as_mut_ptr().add(12), a3);
            out
        }
    }
}

/// An input that remembers something between calls (a search cursor, its last evaluation) and
/// can hand that memory out and take it back, so that a [`RideSim`] snapshot restores exactly.
pub trait InputMemory {
    type Memory: Clone + std::fmt::Debug + Send + 'static;
    fn memory(&self) -> Self::Memory;
    fn set_memory(&mut self, memory: &Self::Memory);
}

impl<W: WheelInput + ?Sized> WheelInput for &mut W {
    #[inline(always)]
    fn eval(&mut self, t: f64, z: &mut [f64], zdot: &mut [f64]) {
        (**self).eval(t, z, zdot)
    }
    #[inline(always)]
    fn travel(&mut self, t: f64) -> (f64, f64) {
        (**self).travel(t)
    }
}

/// Largest magnitude each state value may reach before a run is stopped as diverged or
/// unphysical (the run-time guard): [hull_z m, hull_pitch rad, hull_roll rad, hull_z_rate m/s,
/// hull_pitch_rate rad/s, hull_roll_rate rad/s]. 10 km of bounce is above any road on Earth;
/// a hull pitched or rolled by more than 1 rad (57°) is off any slope a tracked vehicle can
/// hold and far outside the model's small-angle kinematics; 10³ m/s and 10³ rad/s are beyond
/// any motion of a hull on its suspension.
pub const STATE_BOUNDS: [f64; 6] = [1e4, 1.0, 1.0, 1e3, 1e3, 1e3];

/// The run state of a [`RideSim`] at an output sample: a snapshot. Restoring it puts the run
/// back exactly (the next samples are bit-identical to those after the snapshot was taken).
#[derive(Debug, Clone)]
pub struct RideState<M> {
    /// Deviation state x = [z, θ, φ, ż, θ̇, φ̇] from level static equilibrium [m, rad, m/s, rad/s].
    pub x: [f64; 6],
    /// G·u of the wheel input at the current time (rows 6..12 enter the next step, rows 12..15
    /// are the input's share of q̈).
    acc: [f64; 16],
    counters: Counters,
    /// The road input's memory (speed-table cursor, last evaluation).
    pub input: M,
}

/// Position in time and the run statistics.
#[derive(Debug, Clone, Copy, Default)]
struct Counters {
    /// Output intervals taken: the current time is k·output_dt.
    k: u64,
    /// Integration steps taken: the last input evaluation was at steps·h.
    steps: u64,
    samples: u64,
    end_time: f64,
    lift_off_samples: u64,
}

/// What does not change during a run.
struct Fixed {
    model: Arc<RideModel>,
    opts: SimOptions,
    disc: Discretisation,
    chans: Vec<Channel>,
    static_loads: Vec<f64>,
}

/// One ride-model run as a stepper: owns the model, the road input and the state, and advances
/// one output interval (`substeps` integration steps) per call. Starts in static equilibrium on
/// the terrain under the wheels at t = 0 (or at `SimOptions::initial_state`), at rest. The
/// stepper does not stop at `SimOptions::duration` (that is [`simulate`]'s business); beyond
/// the course the profiles continue as [`tankdyn_terrain::Profile::eval`] defines.
///
/// `RideSim<CourseInput>` is `Send + 'static`. No allocation after [`RideSim::new`] except in
/// [`RideSim::snapshot`] when the input's memory allocates (a course input's does not).
pub struct RideSim<I: WheelInput = crate::CourseInput> {
    input: I,
    /// Wheel input [z_0..z_n, ż_0..ż_n] at the last evaluation (the current time).
    u: Vec<f64>,
    values: Vec<f64>,
    fixed: Fixed,
    x: [f64; 6],
    acc: [f64; 16],
    counters: Counters,
    /// AVX2 and FMA are available: the fused kernel runs.
    fused: bool,
}

impl<I: WheelInput> RideSim<I> {
    /// Validates the options, discretises the model for h = output_dt / substeps and puts the
    /// hull in its initial state at t = 0.
    pub fn new(model: Arc<RideModel>, mut input: I, opts: &SimOptions) -> Result<Self, RideError> {
        if !(opts.output_dt > 0.0 && opts.output_dt.is_finite()) {
            return Err(RideError::Options(format!(
                "output interval must be > 0 (got {})",
                opts.output_dt
            )));
        }
        if !(opts.duration >= 0.0 && opts.duration.is_finite()) {
            return Err(RideError::Options(format!(
                "duration must be >= 0 (got {})",
                opts.duration
            )));
        }
        if opts.substeps == 0 {
            return Err(RideError::Options("substeps must be >= 1".into()));
        }
        let n = model.wheel_count();
        if !opts.wheel_labels.is_empty() && opts.wheel_labels.len() != n {
            return Err(RideError::Options(format!(
                "{} wheel labels for {n} wheels",
                opts.wheel_labels.len()
            )));
        }
        let h = opts.output_dt / opts.substeps as f64;
        let disc = model.discretise(h);
        let chans = channels(opts);
        let mut u = vec![0.0; 2 * n];
        {
            let (z, zd) = u.split_at_mut(n);
            input.eval(0.0, z, zd);
        }
        // Static equilibrium on the local terrain: K q = K_w z(0).
        let mut f0 = Vector3::zeros();
        for (i, (w, b)) in model.params.wheels.iter().zip(&model.levers).enumerate() {
            f0 += *b * (w.k * u[i]);
        }
        let q0 = model
            .stiffness_matrix
            .cholesky()
            .expect("K is positive definite")
            .solve(&f0);
        let x = opts
            .initial_state
            .unwrap_or([q0[0], q0[1], q0[2], 0.0, 0.0, 0.0]);
        let static_loads = model.static_wheel_loads(opts.gravity);
        #[cfg(target_arch = "x86_64")]
        let fused = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let fused = false;
        let mut sim = Self {
            input,
            u,
            values: vec![0.0; chans.len()],
            fixed: Fixed {
                model,
                opts: opts.clone(),
                disc,
                chans,
                static_loads,
            },
            x,
            acc: [0.0; 16],
            counters: Counters::default(),
            fused,
        };
        sim.acc = sim.input_product();
        Ok(sim)
    }

    /// The output channels, in the order of every sample.
    pub fn channels(&self) -> &[Channel] {
        &self.fixed.chans
    }

    /// The current time k·output_dt [s].
    pub fn time(&self) -> f64 {
        self.counters.k as f64 * self.fixed.opts.output_dt
    }

    /// Output intervals taken since t = 0.
    pub fn intervals(&self) -> u64 {
        self.counters.k
    }

    /// Output intervals of the whole run, ⌊duration / output_dt⌋ (the last sample is at or
    /// just before `SimOptions::duration`).
    pub fn run_intervals(&self) -> u64 {
        let o = &self.fixed.opts;
        (o.duration / o.output_dt + 1e-9).floor() as u64
    }

    pub fn options(&self) -> &SimOptions {
        &self.fixed.opts
    }

    pub fn model(&self) -> &Arc<RideModel> {
        &self.fixed.model
    }

    /// The road input (e.g. to read its position).
    pub fn input(&self) -> &I {
        &self.input
    }

    /// The deviation state [z, θ, φ, ż, θ̇, φ̇] at the current time.
    pub fn state(&self) -> &[f64; 6] {
        &self.x
    }

    /// Writes the sample at the current time into `out` (one value per channel) and returns
    /// the time. Counts as a recorded sample in [`RideSim::report`].
    pub fn output(&mut self, out: &mut [f64]) -> Result<f64, RideError> {
        let mut sink = Sink::new(out, self.fixed.chans.len())?;
        let _ = self.drive(true, 0, &mut sink)?;
        Ok(sink.t)
    }

    /// Advances one output interval and writes the sample at the new time into `out` (one value
    /// per channel); returns the new time [s]. A sample that is not finite, or a state beyond
    /// [`STATE_BOUNDS`], stops with an error naming the quantity (the state is then the
    /// offending one).
    pub fn step(&mut self, out: &mut [f64]) -> Result<f64, RideError> {
        let mut sink = Sink::new(out, self.fixed.chans.len())?;
        let _ = self.drive(false, 1, &mut sink)?;
        Ok(sink.t)
    }

    /// Advances `intervals` output intervals, handing every new sample to `rec` (no `begin`);
    /// stops early when the recorder asks to.
    pub fn run<R: Recorder + ?Sized>(
        &mut self,
        intervals: u64,
        rec: &mut R,
    ) -> Result<ControlFlow<()>, RideError> {
        self.drive(false, intervals, rec)
    }

    /// What the run did so far (`stopped_by_recorder` is the caller's to set).
    pub fn report(&self) -> RunReport {
        let c = &self.counters;
        RunReport {
            steps: c.steps,
            samples: c.samples,
            end_time: c.end_time,
            stopped_by_recorder: false,
            lift_off_samples: c.lift_off_samples,
        }
    }

    /// The sample and the first `intervals` of the loop, with the kernel the CPU supports.
    fn drive<R: Recorder + ?Sized>(
        &mut self,
        first: bool,
        intervals: u64,
        rec: &mut R,
    ) -> Result<ControlFlow<()>, RideError> {
        #[cfg(target_arch = "x86_64")]
        if self.fused {
            // SAFETY: `fused` is set only when the CPU has AVX2 and FMA.
            return unsafe { self.drive_avx2(first, intervals, rec) };
        }
        self.kernel::<Plain, R>(first, intervals, rec)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn drive_avx2<R: Recorder + ?Sized>(
        &mut self,
        first: bool,
        intervals: u64,
        rec: &mut R,
    ) -> Result<ControlFlow<()>, RideError> {
        self.kernel::<Fused, R>(first, intervals, rec)
    }

    /// G·u for the current input, with the kernel the CPU supports.
    fn input_product(&self) -> [f64; 16] {
        #[cfg(target_arch = "x86_64")]
        if self.fused {
            #[target_feature(enable = "avx2,fma")]
            unsafe fn fused(g: &[[f64; 16]], u: &[f64]) -> [f64; 16] {
                Fused::gemv16(g, u)
            }
            // SAFETY: `fused` is set only when the CPU has AVX2 and FMA.
            return unsafe { fused(&self.fixed.disc.g, &self.u) };
        }
        Plain::gemv16(&self.fixed.disc.g, &self.u)
    }

    /// The time loop; compiled twice (baseline and AVX2+FMA) from this one source.
    #[inline(always)]
    fn kernel<M: MulAdd, R: Recorder + ?Sized>(
        &mut self,
        first: bool,
        intervals: u64,
        rec: &mut R,
    ) -> Result<ControlFlow<()>, RideError> {
        let Self {
            input,
            u,
            values,
            fixed,
            x: x_state,
            acc: acc_state,
            counters,
            ..
        } = self;
        let n = fixed.model.wheel_count();
        let disc = &fixed.disc;
        let h = disc.h;
        let substeps = fixed.opts.substeps;
        let mut x = *x_state;
        // Rows 6..12: the step's start-input contribution, used by the next step; rows 12..15:
        // the input's share of q̈ at this sample.
        let mut acc = *acc_state;
        let mut step = counters.steps;
        let mut flow = ControlFlow::Continue(());
        let mut result = Ok(());
        if first {
            match emit::<M, _, _>(fixed, counters, values, &x, &acc, input, rec, u) {
                Ok(f) => flow = f,
                Err(e) => result = Err(e),
            }
        }
        let mut left = if flow.is_break() || result.is_err() {
            0
        } else {
            intervals
        };
        while left > 0 {
            left -= 1;
            for _ in 0..substeps {
                step += 1;
                let t = step as f64 * h;
                {
                    let (z, zd) = u.split_at_mut(n);
                    input.eval(t, z, zd);
                }
                let next = M::gemv16(&disc.g, u);
                let mut xn = [0.0; 8];
                for r in 0..6 {
                    xn[r] = acc[6 + r] + next[r];
                }
                for (col, &xc) in disc.phi.iter().zip(x.iter()) {
                    for r in 0..8 {
                        xn[r] = M::mul_add(col[r], xc, xn[r]);
                    }
                }
                x = [xn[0], xn[1], xn[2], xn[3], xn[4], xn[5]];
                acc = next;
            }
            counters.k += 1;
            counters.steps = step;
            match emit::<M, _, _>(fixed, counters, values, &x, &acc, input, rec, u) {
                Ok(f) => {
                    if f.is_break() {
                        flow = f;
                        break;
                    }
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        *x_state = x;
        *acc_state = acc;
        result.map(|_| flow)
    }
}

impl<I: WheelInput + InputMemory> RideSim<I> {
    /// The run state now (a copy: restoring it later replays the same samples bit for bit).
    pub fn snapshot(&self) -> RideState<I::Memory> {
        RideState {
            x: self.x,
            acc: self.acc,
            counters: self.counters,
            input: self.input.memory(),
        }
    }

    /// Puts the run back to `state` (taken from this run or one with the same model, input and
    /// options). The wheel input at the restored time is evaluated again (a pure function of
    /// the time and the input's memory), so that the next output is that of the snapshot.
    pub fn restore(&mut self, state: &RideState<I::Memory>) {
        self.x = state.x;
        self.acc = state.acc;
        self.counters = state.counters;
        self.input.set_memory(&state.input);
        let n = self.fixed.model.wheel_count();
        let t = self.counters.steps as f64 * self.fixed.disc.h;
        let (z, zd) = self.u.split_at_mut(n);
        self.input.eval(t, z, zd);
        self.input.set_memory(&state.input);
    }
}

/// A recorder that copies one sample into a caller's buffer.
struct Sink<'a> {
    out: &'a mut [f64],
    t: f64,
}

impl<'a> Sink<'a> {
    fn new(out: &'a mut [f64], width: usize) -> Result<Self, RideError> {
        if out.len() != width {
            return Err(RideError::Options(format!(
                "the sample buffer holds {} values for {width} channels",
                out.len()
            )));
        }
        Ok(Self { out, t: f64::NAN })
    }
}

impl Recorder for Sink<'_> {
    fn begin(&mut self, _channels: &[Channel]) {}
    #[inline(always)]
    fn record(&mut self, t: f64, values: &[f64]) -> ControlFlow<()> {
        self.out.copy_from_slice(values);
        self.t = t;
        ControlFlow::Continue(())
    }
}

/// Runs the model from static equilibrium on the terrain at t = 0 (at rest relative to it) for
/// `opts.duration`, streaming every output sample to `rec`: a [`RideSim`] driven to the end.
pub fn simulate<I: WheelInput + ?Sized, R: Recorder + ?Sized>(
    model: &RideModel,
    input: &mut I,
    opts: &SimOptions,
    rec: &mut R,
) -> Result<RunReport, RideError> {
    let mut sim = RideSim::new(Arc::new(model.clone()), input, opts)?;
    let n_out = sim.run_intervals();
    rec.begin(sim.channels());
    let flow = sim.drive(true, n_out, rec)?;
    let mut report = sim.report();
    report.stopped_by_recorder = flow.is_break();
    Ok(report)
}

/// Computes the output channels of the current sample and hands them to the recorder.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn emit<M: MulAdd, I: WheelInput + ?Sized, R: Recorder + ?Sized>(
    fixed: &Fixed,
    counters: &mut Counters,
    values: &mut [f64],
    x: &[f64; 6],
    g_u: &[f64; 16],
    input: &mut I,
    rec: &mut R,
    u: &[f64],
) -> Result<ControlFlow<()>, RideError> {
    let opts = &fixed.opts;
    let disc = &fixed.disc;
    let model = &*fixed.model;
    let n = model.wheel_count();
    let t = counters.k as f64 * opts.output_dt;
    let mut acc4 = [g_u[12], g_u[13], g_u[14], g_u[15]];
    for (col, &xc) in disc.acc_x.iter().zip(x.iter()) {
        for r in 0..4 {
            acc4[r] = M::mul_add(col[r], xc, acc4[r]);
        }
    }
    let acc = [acc4[0], acc4[1], acc4[2]];
    let (v, s) = input.travel(t);
    values[..6].copy_from_slice(x);
    values[6..9].copy_from_slice(&acc);
    values[9] = v;
    values[10] = s;
    let mut idx = 11;
    for p in &opts.points {
        values[idx] = acc[0] - p.x * acc[1] + p.y * acc[2];
        idx += 1;
    }
    if !opts.wheel_labels.is_empty() {
        let mut lifted = false;
        for (i, (w, b)) in model.params.wheels.iter().zip(&model.levers).enumerate() {
            let d = b[0] * x[0] + b[1] * x[1] + b[2] * x[2] - u[i];
            let dv = b[0] * x[3] + b[1] * x[4] + b[2] * x[5] - u[n + i];
            let load = fixed.static_loads[i] - w.k * d - w.c * dv;
            lifted |= load < 0.0;
            values[idx] = load;
            idx += 1;
        }
        if lifted {
            counters.lift_off_samples += 1;
        }
    }
    // One test for the whole sample: a NaN or infinity anywhere makes the sum non-finite; and
    // the state against its bounds.
    let mut over = false;
    for (xi, b) in x.iter().zip(STATE_BOUNDS) {
        over |= xi.abs() > b;
    }
    if over || !values.iter().sum::<f64>().is_finite() {
        return Err(diagnose(t, values, &fixed.chans));
    }
    counters.samples += 1;
    counters.end_time = t;
    Ok(rec.record(t, values))
}

/// The first non-finite channel of a sample, else the first state value beyond its bound.
#[cold]
#[inline(never)]
fn diagnose(t: f64, values: &[f64], chans: &[Channel]) -> RideError {
    if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
        return RideError::NonFinite {
            time: t,
            quantity: chans[bad].name.clone(),
        };
    }
    let i = (0..6)
        .find(|&i| values[i].abs() > STATE_BOUNDS[i])
        .unwrap_or(0);
    RideError::OutOfBounds {
        time: t,
        quantity: chans[i].name.clone(),
        value: values[i],
        bound: STATE_BOUNDS[i],
        unit: chans[i].unit.clone(),
    }
}
