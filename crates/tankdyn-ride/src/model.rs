//! The compiled ride model: the matrices of seed 000's eq. (10), derived from the energies
//! (7)–(9), static equilibrium, modes and frequency response.
//!
//! Generalised coordinates q = [z, θ, φ]: bounce of the sprung-mass CG (up, from static
//! equilibrium on level ground) [m], pitch θ about +Y (ISO 8855: positive nose *down*) [rad],
//! roll φ about +X (positive *left side up*) [rad]. Seed 000: z, φ_H, γ_H.
//!
//! Hull point (x, y) moves vertically by z − x·θ + y·φ (small angles), so wheel i's spring is
//! stretched by δ_i = z − x_i·θ + y_i·φ − z_i, the seed's E_P = ½Σk_i δ_i² with the seed's
//! (x_i, y_i) = our (y_i, x_i). With b_i = [1, −x_i, y_i]ᵀ:
//!   M = diag-block [m; [J_yy, J_xy], [J_xy, J_xx]] (the kinetic energy (7)),
//!   K = Σ k_i b_i b_iᵀ, C = Σ c_i b_i b_iᵀ (from (8), (9)),
//!   M q̈ + C q̇ + K q = Σ b_i (k_i z_i + c_i ż_i)  (the seed's F·w, with no z̈_i term).

use nalgebra::{Cholesky, Complex, Matrix3, Schur, SymmetricEigen, U3, Vector3};
use serde::Serialize;
use tankdyn_core::Violation;

use crate::{RideError, RideParams};

/// Cap on the sweeps of the eigenvalue iterations (3×3 Jacobi, 6×6 Schur). Bounded, finite
/// matrices converge in a few dozen; the cap turns a matrix that never converges into an
/// error instead of a hang.
const EIGEN_ITERATIONS: usize = 10_000;

/// The three generalised coordinates, for reporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    Bounce,
    Pitch,
    Roll,
}

impl Motion {
    pub const ALL: [Motion; 3] = [Motion::Bounce, Motion::Pitch, Motion::Roll];
    pub fn name(self) -> &'static str {
        match self {
            Motion::Bounce => "bounce",
            Motion::Pitch => "pitch",
            Motion::Roll => "roll",
        }
    }
}

/// One natural mode of the hull on its suspension.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Undamped natural frequency f_n = ω_n/2π [Hz] (from K φ = ω² M φ).
    pub undamped_hz: f64,
    /// Damped natural frequency |Im λ|/2π of the matching complex eigenvalue [Hz]; 0 when the
    /// mode is overdamped.
    pub damped_hz: f64,
    /// Damping ratio ζ = −Re λ/|λ| of the matching complex eigenvalue [-].
    pub damping_ratio: f64,
    /// The motion with the largest share of the mode's kinetic energy.
    pub dominant: Motion,
    /// Undamped mode shape [z (m), θ (rad), φ (rad)], mass-normalised (φᵀMφ = 1), sign chosen
    /// so that the dominant coordinate is positive.
    pub shape: [f64; 3],
    /// Share of kinetic energy in bounce, pitch and roll (sums to 1).
    pub energy_share: [f64; 3],
}

/// Where the road input of a frequency response acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadInput {
    /// Every wheel moved by the same z(t): no wheelbase delay.
    AllWheels,
    /// A road travelled at `speed` [m/s]: wheel i sees the profile delayed by (x_front − x_i)/v.
    /// `right_sign` = +1 both tracks in phase, −1 in anti-phase (roll input), 0 left track only.
    Travelling { speed: f64, right_sign: f64 },
}

/// The compiled model. Immutable; share it between runs.
#[derive(Debug, Clone)]
pub struct RideModel {
    pub params: RideParams,
    pub mass_matrix: Matrix3<f64>,
    pub damping_matrix: Matrix3<f64>,
    pub stiffness_matrix: Matrix3<f64>,
    /// Lever vectors b_i = [1, −x_i, y_i].
    pub levers: Vec<Vector3<f64>>,
    /// K = L_K L_Kᵀ (K is positive definite: checked in [`RideModel::new`]).
    k_factor: Cholesky<f64, U3>,
    /// Undamped and damped modes, computed once in [`RideModel::new`].
    modes: Vec<Mode>,
    damped: Vec<(Complex<f64>, [Complex<f64>; 3])>,
}

impl RideModel {
    /// Validates the parameters and builds M, C, K.
    pub fn new(params: RideParams) -> Result<Self, RideError> {
        let v = params.validate();
        if !v.is_empty() {
            return Err(RideError::Invalid(v));
        }
        let i = params.inertia;
        let m = Matrix3::new(
            params.mass,
            0.0,
            0.0,
            0.0,
            i.pitch,
            i.product,
            0.0,
            i.product,
            i.roll,
        );
        let mut c = Matrix3::zeros();
        let mut k = Matrix3::zeros();
        let mut levers = Vec::with_capacity(params.wheels.len());
        for w in &params.wheels {
            let b = Vector3::new(1.0, -w.x, w.y);
            k += w.k * b * b.transpose();
            c += w.c * b * b.transpose();
            levers.push(b);
        }
        let bad = |path: &str, rule: &str| RideError::Invalid(vec![Violation::new(path, rule)]);
        if !(m.iter().chain(c.iter()).chain(k.iter())).all(|x| x.is_finite()) {
            return Err(bad(
                "wheels",
                "with the mass and inertia give non-finite mass, damping or stiffness matrices",
            ));
        }
        let Some(k_factor) = k.cholesky() else {
            return Err(bad(
                "wheels",
                "give a stiffness matrix that is not positive definite (bounce, pitch and roll not all restrained)",
            ));
        };
        let Some(m_factor) = m.cholesky() else {
            return Err(bad(
                "inertia",
                "gives a mass matrix that is not positive definite",
            ));
        };
        let Some(l_inv) = m_factor.l().try_inverse() else {
            return Err(bad("inertia", "gives a singular mass matrix"));
        };
        if m.try_inverse().is_none() {
            return Err(bad("inertia", "gives a singular mass matrix"));
        }
        let mut model = Self {
            params,
            mass_matrix: m,
            damping_matrix: c,
            stiffness_matrix: k,
            levers,
            k_factor,
            modes: Vec::new(),
            damped: Vec::new(),
        };
        model.damped = model.compute_damped().ok_or_else(|| {
            bad(
                "wheels",
                "give a state matrix whose eigenvalues do not converge",
            )
        })?;
        model.modes = model.compute_modes(&l_inv).ok_or_else(|| {
            bad(
                "wheels",
                "give mass and stiffness matrices whose modes do not converge",
            )
        })?;
        Ok(model)
    }

    pub fn wheel_count(&self) -> usize {
        self.params.wheels.len()
    }

    /// Static equilibrium on level ground under gravity `g` [m/s²]: the displacement of the
    /// sprung-mass CG from the unloaded-spring position (negative = sag) and the pitch and roll,
    /// q_s = −K⁻¹·[m·g, 0, 0].
    pub fn static_sag(&self, g: f64) -> Vector3<f64> {
        let f = Vector3::new(-self.params.mass * g, 0.0, 0.0);
        self.k_factor.solve(&f)
    }

    /// Static wheel loads [N] (compression positive) on level ground: −k_i·b_iᵀ q_s. They sum
    /// to m·g.
    pub fn static_wheel_loads(&self, g: f64) -> Vec<f64> {
        let q = self.static_sag(g);
        self.params
            .wheels
            .iter()
            .zip(&self.levers)
            .map(|(w, b)| -w.k * b.dot(&q))
            .collect()
    }

    /// Undamped and damped modes, sorted by undamped frequency.
    pub fn modes(&self) -> Vec<Mode> {
        self.modes.clone()
    }

    /// The modes from `linv` = L⁻¹ of M = L Lᵀ; `None` when the eigenvalue iteration does not
    /// converge within its cap.
    fn compute_modes(&self, linv: &Matrix3<f64>) -> Option<Vec<Mode>> {
        let m = self.mass_matrix;
        let k = self.stiffness_matrix;
        // M = L Lᵀ;  L⁻¹ K L⁻ᵀ ψ = ω² ψ;  φ = L⁻ᵀ ψ.
        let linv = *linv;
        let a = linv * k * linv.transpose();
        let a = (a + a.transpose()) * 0.5;
        let eig = SymmetricEigen::try_new(a, f64::EPSILON, EIGEN_ITERATIONS)?;
        let damped = &self.damped;
        let mut modes: Vec<Mode> = (0..3)
            .map(|j| {
                let omega2 = eig.eigenvalues[j].max(0.0);
                let phi = linv.transpose() * eig.eigenvectors.column(j);
                let ke = [
                    m[(0, 0)] * phi[0] * phi[0],
                    m[(1, 1)] * phi[1] * phi[1],
                    m[(2, 2)] * phi[2] * phi[2],
                ];
                let total: f64 = ke.iter().sum();
                let share = ke.map(|e| e / total);
                let dom = (0..3)
                    .max_by(|&a, &b| share[a].total_cmp(&share[b]))
                    .unwrap_or(0);
                let sign = phi[dom].signum();
                let omega_n = omega2.sqrt();
                // The damped eigenvalue whose eigenvector is closest to this mode shape.
                let (lam, _) = damped
                    .iter()
                    .map(|(lam, v)| {
                        let num: Complex<f64> =
                            (0..3).map(|r| v[r] * m.row(r).dot(&phi.transpose())).sum();
                        (*lam, num.norm())
                    })
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((Complex::new(-omega_n, 0.0), 0.0));
                Mode {
                    undamped_hz: omega_n / (2.0 * std::f64::consts::PI),
                    damped_hz: lam.im.abs() / (2.0 * std::f64::consts::PI),
                    damping_ratio: if lam.norm() > 0.0 {
                        -lam.re / lam.norm()
                    } else {
                        0.0
                    },
                    dominant: Motion::ALL[dom],
                    shape: [phi[0] * sign, phi[1] * sign, phi[2] * sign],
                    energy_share: share,
                }
            })
            .collect();
        modes.sort_by(|a, b| a.undamped_hz.total_cmp(&b.undamped_hz));
        Some(modes)
    }

    /// The eigenvalues λ of (λ²M + λC + K)v = 0 with Im λ ≥ 0 (one per oscillatory mode,
    /// both of an overdamped pair), each with its (unit) eigenvector.
    pub fn damped_eigenvalues(&self) -> Vec<(Complex<f64>, [Complex<f64>; 3])> {
        self.damped.clone()
    }

    /// [`RideModel::damped_eigenvalues`]; `None` when the Schur iteration does not converge
    /// within its cap.
    fn compute_damped(&self) -> Option<Vec<(Complex<f64>, [Complex<f64>; 3])>> {
        let (a, _, _) = self.state_space();
        let eig = Schur::try_new(a, f64::EPSILON, EIGEN_ITERATIONS)?.complex_eigenvalues();
        let mut out = Vec::new();
        for lam in eig.iter() {
            if lam.im < -1e-12 {
                continue;
            }
            // Null vector of D(λ) = λ²M + λC + K: the (bilinear) cross product of two rows.
            let d = self.dynamic_matrix(*lam);
            let rows = [d.row(0), d.row(1), d.row(2)];
            let mut best = [Complex::new(0.0, 0.0); 3];
            let mut best_norm = -1.0;
            for (p, q) in [(0, 1), (0, 2), (1, 2)] {
                let r = rows[p];
                let s = rows[q];
                let v = [
                    r[1] * s[2] - r[2] * s[1],
                    r[2] * s[0] - r[0] * s[2],
                    r[0] * s[1] - r[1] * s[0],
                ];
                let n = v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
                if n > best_norm {
                    best_norm = n;
                    best = v;
                }
            }
            let n = best_norm.max(f64::MIN_POSITIVE);
            out.push((*lam, best.map(|x| x / n)));
        }
        Some(out)
    }

    /// D(s) = s²M + sC + K.
    pub fn dynamic_matrix(&self, s: Complex<f64>) -> Matrix3<Complex<f64>> {
        let cm = self.mass_matrix.map(|x| Complex::new(x, 0.0));
        let cc = self.damping_matrix.map(|x| Complex::new(x, 0.0));
        let ck = self.stiffness_matrix.map(|x| Complex::new(x, 0.0));
        cm * (s * s) + cc * s + ck
    }

    /// Complex response Q(jω) of [z, θ, φ] to a unit road amplitude at frequency `f` [Hz],
    /// solved directly from (K − ω²M + jωC) Q = Σ b_i (k_i + jω c_i) e^{−jω τ_i} s_i.
    pub fn frequency_response(&self, f: f64, input: RoadInput) -> Vector3<Complex<f64>> {
        let w = 2.0 * std::f64::consts::PI * f;
        let jw = Complex::new(0.0, w);
        let x_front = self
            .params
            .wheels
            .iter()
            .map(|w| w.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut rhs = Vector3::<Complex<f64>>::zeros();
        for (wh, b) in self.params.wheels.iter().zip(&self.levers) {
            let phase = match input {
                RoadInput::AllWheels => Complex::new(1.0, 0.0),
                RoadInput::Travelling { speed, right_sign } => {
                    let delay = (x_front - wh.x) / speed;
                    let side = if wh.y >= 0.0 { 1.0 } else { right_sign };
                    Complex::from_polar(side, -w * delay)
                }
            };
            let gain = (Complex::new(wh.k, 0.0) + jw * wh.c) * phase;
            rhs += b.map(|x| Complex::new(x, 0.0)) * gain;
        }
        let d = self.dynamic_matrix(jw);
        d.lu().solve(&rhs).unwrap_or_else(Vector3::zeros)
    }
}
