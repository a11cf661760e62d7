//! Analyses besides time integration: static equilibrium, linearisation about an operating
//! point with eigen-analysis (frequencies, damping ratios, mode shapes), and kinematic
//! analysis of fully driven mechanisms (with the inverse-dynamics multipliers).

use crate::assembly::{assemble_positions, assemble_velocities};
use crate::data::{
    Data, Tangent, add_bt_lambda, add_constraint_geometric_stiffness, add_mass_and_constraints,
    eval_constraints, eval_forces, v3s,
};
use crate::error::MbdError;
use crate::integrator::{initial_accelerations, regularisation};
use crate::math::{exp_so3, wrap_pi};
use crate::model::{Force, ForceId, Model};
use crate::run::{Recorder, channels, sample};
use crate::sparse::SparseLu;
use nalgebra::DMatrix;

/// Main quantities of a force element: spring [length, tension, 0], torsion [angle, 0, 0],
/// bushing [dx, dy, dz] (bushing frame), applied load [magnitude, 0, 0].
pub fn force_quantities(model: &Model, d: &Data, f: ForceId) -> [f64; 3] {
    let fe = &model.forces[f.0 as usize];
    match &fe.kind {
        Force::Spring {
            mi,
            mj,
            k,
            c,
            l0,
            preload,
            actuator,
            ..
        } => {
            let (a, b) = (&model.markers[*mi as usize], &model.markers[*mj as usize]);
            let (sa, sb) = (d.body_state(a.body), d.body_state(b.body));
            let pa = sa.point(&a.s);
            let pb = sb.point(&b.s);
            let l = (pb - pa).norm();
            let n = (pb - pa) / l.max(1e-12);
            let ld = n.dot(&(sb.velocity_at(&pb) - sa.velocity_at(&pa)));
            let act = actuator
                .as_ref()
                .map(|x| x.value(d.time, &d.inputs))
                .unwrap_or(0.0);
            [l, k * (l - l0) + c * ld + preload + act, 0.0]
        }
        Force::Torsion { .. } => [d.force_angle[f.0 as usize], 0.0, 0.0],
        Force::Bushing { mi, mj, .. } => {
            let (a, b) = (&model.markers[*mi as usize], &model.markers[*mj as usize]);
            let (sa, sb) = (d.body_state(a.body), d.body_state(b.body));
            let dl = (sa.r * a.a).transpose() * (sb.point(&b.s) - sa.point(&a.s));
            [dl.x, dl.y, dl.z]
        }
        Force::Load { f, .. } | Force::Torque { f, .. } => [f.value(d.time, &d.inputs), 0.0, 0.0],
    }
}

/// Result of a static equilibrium analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticResult {
    pub iterations: usize,
    /// Final ‖force residual‖∞ [N, N·m] and ‖Φ‖∞.
    pub force_residual: f64,
    pub constraint_residual: f64,
}

/// Finds the static equilibrium near the current positions of `d` (velocities set to zero):
/// −Q(q) + Bᵀλ = 0, Φ(q, t) = 0, by Newton with the tangent stiffness (a small mass-
/// proportional term regularises free directions). `d.lambda` holds the reactions after.
pub fn static_equilibrium(
    model: &Model,
    d: &mut Data,
    tol_force: f64,
    max_iter: usize,
) -> Result<StaticResult, MbdError> {
    let nq = 6 * model.bodies.len();
    let m = model.rows.len();
    d.vel.iter_mut().for_each(|v| *v = 0.0);
    d.acc.iter_mut().for_each(|v| *v = 0.0);
    let mut lu = SparseLu::new(&model.pattern, model.solver.linear_solver)?;
    let t = d.time;
    let mut rhs = vec![0.0; nq + m];
    let mut vals = vec![0.0; model.pattern.nnz()];
    let tol_pos = model.solver.tol.max(1e-10);
    for it in 0..max_iter {
        eval_constraints(model, d, t);
        vals.iter_mut().for_each(|v| *v = 0.0);
        eval_forces(
            model,
            d,
            t,
            Some(Tangent {
                vals: &mut vals,
                kscale: 1.0,
                cscale: 0.0,
            }),
        );
        // residual
        let mut r = vec![0.0; nq];
        for i in 0..nq {
            r[i] = -d.qf[i];
        }
        add_bt_lambda(model, d, &d.lambda.clone(), &mut r, 1.0);
        let fres = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let cres = d.phi.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if !fres.is_finite() {
            return Err(MbdError::Analysis {
                analysis: "static equilibrium",
                message: format!("non-finite residual at iteration {it}"),
            });
        }
        if fres <= tol_force && cres <= tol_pos {
            d.joint_angle.copy_from_slice(&d.joint_angle_tmp.clone());
            d.force_angle.copy_from_slice(&d.force_angle_tmp.clone());
            return Ok(StaticResult {
                iterations: it,
                force_residual: fres,
                constraint_residual: cres,
            });
        }
        // regularising mass term: tiny relative to the stiffness scale
        let kdiag = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let reg = 1e-9 * kdiag.max(1.0) / model.mass_scale;
        add_mass_and_constraints(model, d, &mut vals, reg, regularisation(model));
        add_constraint_geometric_stiffness(model, d, &mut vals, 1.0);
        lu.factor(&model.pattern, &vals)?;
        for i in 0..nq {
            rhs[i] = -r[i];
        }
        for k in 0..m {
            rhs[nq + k] = -d.phi[k];
        }
        lu.solve(&mut rhs);
        // limit the step (rotation ≤ 0.3 rad)
        let mut scale = 1.0f64;
        for b in 0..model.bodies.len() {
            let th = v3s(&rhs[6 * b + 3..6 * b + 6]).norm();
            if th > 0.3 {
                scale = scale.min(0.3 / th);
            }
        }
        for b in 0..model.bodies.len() {
            let k = 6 * b;
            d.x[b] += v3s(&rhs[k..k + 3]) * scale;
            d.r[b] *= exp_so3(&(v3s(&rhs[k + 3..k + 6]) * scale));
        }
        for k in 0..m {
            d.lambda[k] += scale * rhs[nq + k];
        }
        d.joint_angle.copy_from_slice(&d.joint_angle_tmp.clone());
        d.force_angle.copy_from_slice(&d.force_angle_tmp.clone());
    }
    Err(MbdError::Analysis {
        analysis: "static equilibrium",
        message: format!("no convergence in {max_iter} iterations"),
    })
}

/// Linearised equations about the state of `d` in independent coordinates z (δq = N·z):
/// M·z̈ + C·ż + K·z = 0, with N spanning the null space of B.
#[derive(Debug, Clone)]
pub struct Linearization {
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// Basis N (6·bodies × dof): columns map independent coordinates to body increments
    /// [δx world; δθ body].
    pub basis: DMatrix<f64>,
}

fn residual_static(model: &Model, d: &mut Data, lam: &[f64], out: &mut [f64]) {
    let t = d.time;
    eval_constraints(model, d, t);
    eval_forces(model, d, t, None);
    for i in 0..out.len() {
        out[i] = -d.qf[i];
    }
    add_bt_lambda(model, d, lam, out, 1.0);
}

/// Linearises about the current state of `d` (positions, velocities, multipliers: use after
/// [`static_equilibrium`] or at any operating point). Finite differences (central) of the
/// generalised forces in the rotation-increment coordinates; constraint reactions held.
pub fn linearize(model: &Model, d: &mut Data) -> Result<Linearization, MbdError> {
    let nb = model.bodies.len();
    let nq = 6 * nb;
    let m = model.rows.len();
    let lam = d.lambda.clone();
    let (x0, r0, v0) = (d.x.clone(), d.r.clone(), d.vel.clone());
    let (ja, fa) = (d.joint_angle.clone(), d.force_angle.clone());
    let mut kf = DMatrix::zeros(nq, nq);
    let mut cf = DMatrix::zeros(nq, nq);
    let mut rp = vec![0.0; nq];
    let mut rm = vec![0.0; nq];
    for col in 0..nq {
        let b = col / 6;
        let c = col % 6;
        let eps = 1e-6 * if c < 3 { 1.0 + x0[b].amax() } else { 1.0 };
        for (sgn, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
            let mut dq = nalgebra::Vector3::zeros();
            dq[c % 3] = sgn * eps;
            if c < 3 {
                d.x[b] = x0[b] + dq;
            } else {
                d.r[b] = r0[b] * exp_so3(&dq);
            }
            residual_static(model, d, &lam, out);
            d.x[b] = x0[b];
            d.r[b] = r0[b];
        }
        for i in 0..nq {
            kf[(i, col)] = (rp[i] - rm[i]) / (2.0 * eps);
        }
        let epsv = 1e-6 * (1.0 + v0[col].abs());
        for (sgn, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
            d.vel[col] = v0[col] + sgn * epsv;
            residual_static(model, d, &lam, out);
            d.vel[col] = v0[col];
        }
        for i in 0..nq {
            cf[(i, col)] = (rp[i] - rm[i]) / (2.0 * epsv);
        }
    }
    d.joint_angle.copy_from_slice(&ja);
    d.force_angle.copy_from_slice(&fa);
    let mut mf = DMatrix::zeros(nq, nq);
    for (b, body) in model.bodies.iter().enumerate() {
        for i in 0..3 {
            mf[(6 * b + i, 6 * b + i)] = body.mass;
            for j in 0..3 {
                mf[(6 * b + 3 + i, 6 * b + 3 + j)] = body.inertia[(i, j)];
            }
        }
    }
    eval_constraints(model, d, d.time);
    // null space of B by coordinate partitioning (Gauss–Jordan with full pivoting)
    let mut bm = DMatrix::zeros(m, nq);
    for r in 0..m {
        let jt = &model.joints[model.rows[r].joint as usize];
        for (side, b) in [jt.bi, jt.bj].into_iter().enumerate() {
            if b.is_ground() {
                continue;
            }
            for c in 0..6 {
                bm[(r, 6 * b.idx() + c)] += d.jac[r][6 * side + c];
            }
        }
    }
    let basis = null_space(&bm);
    let nt = basis.transpose();
    Ok(Linearization {
        m: &nt * &mf * &basis,
        c: &nt * &cf * &basis,
        k: &nt * &kf * &basis,
        basis,
    })
}

/// Null-space basis of a (possibly rank-deficient) m×n matrix: [−B_d⁻¹·B_i; I] permuted.
fn null_space(b: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, n) = (b.nrows(), b.ncols());
    let mut a = b.clone();
    let mut pivcols = Vec::new();
    let mut row = 0;
    let scale = a.amax().max(1e-300);
    let mut is_piv = vec![false; n];
    for _ in 0..m.min(n) {
        // full pivot over the remaining rows and non-pivot columns
        let mut best = (0, 0, 0.0f64);
        for i in row..m {
            for j in 0..n {
                if !is_piv[j] && a[(i, j)].abs() > best.2 {
                    best = (i, j, a[(i, j)].abs());
                }
            }
        }
        if best.2 <= 1e-9 * scale {
            break;
        }
        a.swap_rows(row, best.0);
        let pc = best.1;
        let pv = a[(row, pc)];
        for j in 0..n {
            a[(row, j)] /= pv;
        }
        for i in 0..m {
            if i != row {
                let f = a[(i, pc)];
                if f != 0.0 {
                    for j in 0..n {
                        a[(i, j)] -= f * a[(row, j)];
                    }
                }
            }
        }
        is_piv[pc] = true;
        pivcols.push(pc);
        row += 1;
    }
    let free: Vec<usize> = (0..n).filter(|j| !is_piv[*j]).collect();
    let mut nmat = DMatrix::zeros(n, free.len());
    for (k, &fc) in free.iter().enumerate() {
        nmat[(fc, k)] = 1.0;
        for (r, &pc) in pivcols.iter().enumerate() {
            nmat[(pc, k)] = -a[(r, fc)];
        }
    }
    nmat
}

/// One mode of the linearised system.
#[derive(Debug, Clone)]
pub struct Mode {
    /// Eigenvalue s = σ + iω_d [1/s].
    pub re: f64,
    pub im: f64,
    /// Undamped natural frequency |s|/2π [Hz].
    pub frequency: f64,
    /// Damped frequency ω_d/2π [Hz].
    pub damped_frequency: f64,
    /// Damping ratio −σ/|s| [-].
    pub damping_ratio: f64,
    /// Shape in body increments [δx world; δθ body] per body (real part, max-abs = 1).
    pub shape: Vec<f64>,
}

/// Eigen-analysis of a linearisation: modes sorted by natural frequency (one per conjugate
/// pair; real eigenvalues listed as modes with zero damped frequency).
pub fn modes(lin: &Linearization) -> Result<Vec<Mode>, MbdError> {
    let n = lin.m.nrows();
    if n == 0 {
        return Ok(vec![]);
    }
    let minv = lin
        .m
        .clone()
        .cholesky()
        .ok_or_else(|| MbdError::Analysis {
            analysis: "eigen-analysis",
            message: "reduced mass matrix is not positive definite".into(),
        })?
        .inverse();
    let mk = &minv * &lin.k;
    let mc = &minv * &lin.c;
    let a = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == i + n { 1.0 } else { 0.0 }
        } else if j < n {
            -mk[(i - n, j)]
        } else {
            -mc[(i - n, j - n)]
        }
    });
    let eig = a.eigen().map_err(|e| MbdError::Analysis {
        analysis: "eigen-analysis",
        message: format!("{e:?}"),
    })?;
    let s = eig.S();
    let u = eig.U();
    let mut out = Vec::new();
    for k in 0..2 * n {
        let ev = s[k];
        if ev.im < -1e-9 * (1.0 + ev.re.abs()) {
            continue;
        }
        let wn = (ev.re * ev.re + ev.im * ev.im).sqrt();
        // shape: position part mapped to body coordinates
        let mut z = vec![0.0; n];
        for i in 0..n {
            z[i] = u[(i, k)].re;
        }
        let mut shape = vec![0.0; lin.basis.nrows()];
        for r in 0..lin.basis.nrows() {
            shape[r] = (0..n).map(|i| lin.basis[(r, i)] * z[i]).sum();
        }
        let mx = shape
            .iter()
            .fold(0.0f64, |a, v| if v.abs() > a.abs() { *v } else { a });
        if mx != 0.0 {
            shape.iter_mut().for_each(|v| *v /= mx);
        }
        out.push(Mode {
            re: ev.re,
            im: ev.im.max(0.0),
            frequency: wn / std::f64::consts::TAU,
            damped_frequency: ev.im.max(0.0) / std::f64::consts::TAU,
            damping_ratio: if wn > 0.0 { -ev.re / wn } else { 0.0 },
            shape,
        });
    }
    out.sort_by(|a, b| {
        a.frequency
            .partial_cmp(&b.frequency)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(out)
}

/// Kinematic analysis of a fully driven mechanism (DOF = 0): positions from Φ(q, t) = 0,
/// velocities from B·v = −Φ_t, accelerations from B·v̇ = η at `n + 1` equally spaced times in
/// [0, t_end]; the multipliers are the inverse-dynamics reactions. Samples go to `recorder`
/// with the same channels as a dynamic run.
pub fn kinematic_analysis(
    model: &Model,
    d: &mut Data,
    t_end: f64,
    n: usize,
    recorder: &mut dyn Recorder,
) -> Result<(), MbdError> {
    if model.dof() != 0 {
        return Err(MbdError::Analysis {
            analysis: "kinematic analysis",
            message: format!(
                "the mechanism has {} degrees of freedom; drive every one (DOF must be 0)",
                model.dof()
            ),
        });
    }
    let ch = channels(model);
    recorder.begin(&ch);
    let mut buf = Vec::new();
    for k in 0..=n {
        let t = t_end * k as f64 / n.max(1) as f64;
        d.time = t;
        // predictor: first-order extrapolation with the current velocities
        if k > 0 {
            let dt = t_end / n as f64;
            for b in 0..model.bodies.len() {
                let i = 6 * b;
                d.x[b] += v3s(&d.vel[i..i + 3]) * dt;
                d.r[b] *= exp_so3(&(v3s(&d.vel[i + 3..i + 6]) * dt));
            }
        }
        assemble_positions(model, d, t, 1e-12, 50)?;
        assemble_velocities(model, d, t)?;
        d.initialized = false;
        initial_accelerations(model, d)?;
        let st = crate::data::StepStats::default();
        sample(model, d, &st, &mut buf);
        if recorder.record(t, &buf).is_break() {
            break;
        }
    }
    let _ = wrap_pi(0.0);
    Ok(())
}
