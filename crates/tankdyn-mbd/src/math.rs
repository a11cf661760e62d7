//! Small rotation helpers on SO(3): skew matrices, exponential map, Euler angles.

use nalgebra::{Matrix3, Vector3};

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

/// Skew-symmetric matrix `â` with `â b = a × b`.
#[inline]
pub fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Exponential map of SO(3): rotation matrix of the rotation vector `w` [rad].
#[inline]
pub fn exp_so3(w: &V3) -> M3 {
    let th2 = w.norm_squared();
    let th = th2.sqrt();
    let (a, b) = if th < 1e-4 {
        (1.0 - th2 / 6.0, 0.5 - th2 / 24.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / th2)
    };
    let k = skew(w);
    M3::identity() + k * a + k * k * b
}

/// Logarithm of SO(3): rotation vector [rad] of a rotation matrix.
pub fn log_so3(r: &M3) -> V3 {
    let tr = r.trace();
    let c = ((tr - 1.0) * 0.5).clamp(-1.0, 1.0);
    let th = c.acos();
    let v = V3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    if th < 1e-6 {
        return v * 0.5;
    }
    if std::f64::consts::PI - th < 1e-6 {
        // axis from the symmetric part
        let b = (r + r.transpose()) * 0.5 - M3::identity() * c;
        let mut best = 0;
        for i in 1..3 {
            if b[(i, i)] > b[(best, best)] {
                best = i;
            }
        }
        let mut axis = b.column(best).into_owned();
        let n = axis.norm();
        if n > 0.0 {
            axis /= n;
        }
        if axis.dot(&v) < 0.0 {
            axis = -axis;
        }
        return axis * th;
    }
    v * (th / (2.0 * th.sin()))
}

/// Rotation matrix from Z-Y-X Euler angles: `R = Rz(ψ)·Ry(θ)·Rx(φ)` [rad].
pub fn rot_zyx(psi: f64, theta: f64, phi: f64) -> M3 {
    let (s1, c1) = psi.sin_cos();
    let (s2, c2) = theta.sin_cos();
    let (s3, c3) = phi.sin_cos();
    M3::new(
        c1 * c2,
        c1 * s2 * s3 - s1 * c3,
        c1 * s2 * c3 + s1 * s3,
        s1 * c2,
        s1 * s2 * s3 + c1 * c3,
        s1 * s2 * c3 - c1 * s3,
        -s2,
        c2 * s3,
        c2 * c3,
    )
}

/// Z-Y-X Euler angles `[ψ, θ, φ]` (yaw, pitch, roll) [rad] of a rotation matrix.
pub fn euler_zyx(r: &M3) -> [f64; 3] {
    let theta = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let psi = r[(1, 0)].atan2(r[(0, 0)]);
    let phi = r[(2, 1)].atan2(r[(2, 2)]);
    [psi, theta, phi]
}

/// Z-Y-X Euler angles `[ψ, θ, φ]` with their first and second time derivatives, from a body's
/// rotation `r` (body → world), its angular velocity `w` and angular acceleration `wd`, both
/// in **body** axes (the engine's `Data::vel`/`Data::acc` layout) [rad, rad/s, rad/s²].
///
/// With R = Rz(ψ)·Ry(θ)·Rx(φ) the body-axis angular velocity is ω = E·[φ̇, θ̇, ψ̇]:
/// ω_x = φ̇ − ψ̇ sin θ, ω_y = θ̇ cos φ + ψ̇ cos θ sin φ, ω_z = −θ̇ sin φ + ψ̇ cos θ cos φ, so
/// θ̇ = ω_y cos φ − ω_z sin φ, ψ̇ = (ω_y sin φ + ω_z cos φ)/cos θ, φ̇ = ω_x + ψ̇ sin θ.
/// Differentiating ω = E·ė gives ω̇ = E·ë + c(e, ė) with
/// c_x = −ψ̇ θ̇ cos θ,
/// c_y = −θ̇ φ̇ sin φ − ψ̇ θ̇ sin θ sin φ + ψ̇ φ̇ cos θ cos φ,
/// c_z = −θ̇ φ̇ cos φ − ψ̇ θ̇ sin θ cos φ − ψ̇ φ̇ cos θ sin φ,
/// so ë is the same inverse of E applied to ω̇ − c. Singular at θ = ±π/2 (gimbal lock).
/// Returns `[angles, rates, accelerations]`, each `[ψ, θ, φ]`.
pub fn euler_zyx_derivatives(r: &M3, w: &V3, wd: &V3) -> [[f64; 3]; 3] {
    let e = euler_zyx(r);
    let [_, th, ph] = e;
    let (st, ct) = th.sin_cos();
    let (sp, cp) = ph.sin_cos();
    // [φ̇, θ̇, ψ̇] = E⁻¹·v
    let inv = |v: &V3| {
        let psi_d = (v.y * sp + v.z * cp) / ct;
        [v.x + psi_d * st, v.y * cp - v.z * sp, psi_d]
    };
    let [phd, thd, psd] = inv(w);
    let c = V3::new(
        -psd * thd * ct,
        -thd * phd * sp - psd * thd * st * sp + psd * phd * ct * cp,
        -thd * phd * cp - psd * thd * st * cp - psd * phd * ct * sp,
    );
    let [phdd, thdd, psdd] = inv(&(wd - c));
    [e, [psd, thd, phd], [psdd, thdd, phdd]]
}

/// Re-orthonormalises a rotation matrix (polar decomposition by one Newton step).
pub fn orthonormalize(r: &mut M3) {
    let rt_inv = r.transpose().try_inverse().unwrap_or_else(M3::identity);
    *r = (*r + rt_inv) * 0.5;
}

/// A right-handed frame whose z axis is `z` (normalised) and whose x axis is `x_hint`
/// projected on the plane normal to z (or a default perpendicular if `x_hint` is None or
/// parallel to z). Columns: x, y, z.
pub fn frame_from_z(z: &V3, x_hint: Option<&V3>) -> M3 {
    let z = z.normalize();
    let mut x = match x_hint {
        Some(h) => h - z * z.dot(h),
        None => V3::zeros(),
    };
    if x.norm() < 1e-9 {
        let trial = if z.x.abs() < 0.9 { V3::x() } else { V3::y() };
        x = trial - z * z.dot(&trial);
    }
    let x = x.normalize();
    let y = z.cross(&x);
    M3::from_columns(&[x, y, z])
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut b = a % tau;
    if b > std::f64::consts::PI {
        b -= tau;
    } else if b <= -std::f64::consts::PI {
        b += tau;
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn exp_log_round_trip_and_euler() {
        let w = V3::new(0.3, -1.1, 2.0);
        let r = exp_so3(&w);
        assert!((r.transpose() * r - M3::identity()).norm() < 1e-12);
        assert!((log_so3(&r) - w).norm() < 1e-10);
        let r2 = rot_zyx(0.4, -0.3, 1.2);
        let e = euler_zyx(&r2);
        assert!(
            (e[0] - 0.4).abs() < 1e-12 && (e[1] + 0.3).abs() < 1e-12 && (e[2] - 1.2).abs() < 1e-12
        );
    }
}
