//! Assembly: consistent initial positions (Gauss–Newton, minimum mass-weighted correction) and
//! velocities (mass-weighted projection), and the detection of redundant constraints.

use crate::data::{
    Data, add_mass_and_constraints, constraint_time_derivative, eval_constraints, v3s,
};
use crate::error::MbdError;
use crate::integrator::regularisation;
use crate::math::exp_so3;
use crate::model::{Model, RedundantConstraint};
use crate::sparse::{Pattern, SparseLu};

fn phi_max(d: &Data) -> (usize, f64) {
    let mut w = (0, 0.0f64);
    for (r, v) in d.phi.iter().enumerate() {
        if !v.is_finite() {
            return (r, f64::INFINITY);
        }
        if v.abs() > w.1 {
            w = (r, v.abs());
        }
    }
    w
}

/// Moves the bodies of `d` onto Φ(q, t) = 0 with the smallest mass-weighted correction.
pub(crate) fn assemble_positions(
    model: &Model,
    d: &mut Data,
    t: f64,
    tol: f64,
    max_iter: usize,
) -> Result<usize, MbdError> {
    // reuse the run's LU (symbolic analysis) if there is one; the factorisation is then no
    // longer an iteration matrix
    let mut lu = match d.lu.take() {
        Some(l) => l,
        None => SparseLu::new(&model.pattern, model.solver.linear_solver)?,
    };
    let r = assemble_positions_with(model, d, &mut lu, t, tol, max_iter);
    d.lu = Some(lu);
    d.lu_h = 0.0;
    r
}

fn assemble_positions_with(
    model: &Model,
    d: &mut Data,
    lu: &mut SparseLu,
    t: f64,
    tol: f64,
    max_iter: usize,
) -> Result<usize, MbdError> {
    let nq = 6 * model.bodies.len();
    let m = model.rows.len();
    if m == 0 {
        return Ok(0);
    }

    let eps = regularisation(model);
    let mut rhs = vec![0.0; nq + m];
    eval_constraints(model, d, t);
    let mut cur = phi_max(d);
    for it in 0..max_iter {
        if cur.1 <= tol {
            d.joint_angle.copy_from_slice(&d.joint_angle_tmp.clone());
            return Ok(it);
        }
        let mut vals = vec![0.0; model.pattern.nnz()];
        add_mass_and_constraints(model, d, &mut vals, 1.0 / model.mass_scale, eps);
        lu.factor(&model.pattern, &vals)?;
        rhs[..nq].iter_mut().for_each(|v| *v = 0.0);
        for r in 0..m {
            rhs[nq + r] = -d.phi[r];
        }
        lu.solve(&mut rhs);
        let (x0, r0) = (d.x.clone(), d.r.clone());
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            for b in 0..model.bodies.len() {
                let k = 6 * b;
                d.x[b] = x0[b] + v3s(&rhs[k..k + 3]) * step;
                d.r[b] = r0[b] * exp_so3(&(v3s(&rhs[k + 3..k + 6]) * step));
            }
            eval_constraints(model, d, t);
            let new = phi_max(d);
            if new.1 < cur.1 || new.1 <= tol {
                cur = new;
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            d.x = x0;
            d.r = r0;
            eval_constraints(model, d, t);
            break;
        }
        d.joint_angle.copy_from_slice(&d.joint_angle_tmp.clone());
    }
    let w = phi_max(d);
    if w.1 <= tol {
        return Ok(max_iter);
    }
    Err(MbdError::Assembly {
        element: model.row_name(w.0),
        residual: w.1,
        iterations: max_iter,
        line: None,
    })
}

/// Projects the velocities of `d` onto B·v + Φ_t = 0 (mass-weighted least change).
pub(crate) fn assemble_velocities(model: &Model, d: &mut Data, t: f64) -> Result<(), MbdError> {
    let nq = 6 * model.bodies.len();
    let m = model.rows.len();
    if m == 0 {
        return Ok(());
    }
    eval_constraints(model, d, t);
    let mut lu = match d.lu.take() {
        Some(l) => l,
        None => SparseLu::new(&model.pattern, model.solver.linear_solver)?,
    };
    d.lu_h = 0.0;
    let mut vals = vec![0.0; model.pattern.nnz()];
    add_mass_and_constraints(
        model,
        d,
        &mut vals,
        1.0 / model.mass_scale,
        regularisation(model),
    );
    let f = lu.factor(&model.pattern, &vals);
    if let Err(e) = f {
        d.lu = Some(lu);
        return Err(e);
    }
    // solve for the correction: W·δv + Bᵀμ = 0, B·δv = −(B·v + Φ_t)
    let mut bv = vec![0.0; m];
    crate::data::b_times(model, d, &d.vel.clone(), &mut bv);
    let mut pt = vec![0.0; m];
    constraint_time_derivative(model, d, t, &mut pt);
    let mut rhs = vec![0.0; nq + m];
    for r in 0..m {
        rhs[nq + r] = -(bv[r] + pt[r]);
    }
    lu.solve(&mut rhs);
    d.lu = Some(lu);
    for i in 0..nq {
        d.vel[i] += rhs[i];
    }
    Ok(())
}

/// Joints whose removal keeps their two bodies connected (they lie on a closed loop).
fn loop_joints(model: &Model) -> Vec<bool> {
    let nb = model.bodies.len();
    let node = |b: crate::model::BodyId| if b.is_ground() { nb } else { b.idx() };
    let nj = model.joints.len();
    let mut out = vec![false; nj];
    let mut parent = vec![0usize; nb + 1];
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for e in 0..nj {
        for (i, v) in parent.iter_mut().enumerate() {
            *v = i;
        }
        for (f, jt) in model.joints.iter().enumerate() {
            if f == e {
                continue;
            }
            let (a, b) = (
                find(&mut parent, node(jt.bi)),
                find(&mut parent, node(jt.bj)),
            );
            if a != b {
                parent[a] = b;
            }
        }
        let jt = &model.joints[e];
        out[e] = find(&mut parent, node(jt.bi)) == find(&mut parent, node(jt.bj));
    }
    out
}

/// Rows (indices) found linearly dependent on earlier rows, at the current configuration.
/// Only rows of joints on closed loops are examined (tree joints cannot be redundant).
pub(crate) fn redundant_rows(model: &Model, d: &Data, rel_tol: f64) -> Vec<usize> {
    let in_loop = loop_joints(model);
    let rows: Vec<usize> = (0..model.rows.len())
        .filter(|&r| in_loop[model.rows[r].joint as usize])
        .collect();
    if rows.is_empty() {
        return vec![];
    }
    // compact column numbering of the bodies touched
    let mut col_of = vec![usize::MAX; model.bodies.len()];
    let mut nc = 0;
    for &r in &rows {
        let jt = &model.joints[model.rows[r].joint as usize];
        for b in [jt.bi, jt.bj] {
            if !b.is_ground() && col_of[b.idx()] == usize::MAX {
                col_of[b.idx()] = nc;
                nc += 6;
            }
        }
    }
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut out = Vec::new();
    for &r in &rows {
        let jt = &model.joints[model.rows[r].joint as usize];
        let mut v = vec![0.0; nc];
        for (side, b) in [jt.bi, jt.bj].into_iter().enumerate() {
            if b.is_ground() {
                continue;
            }
            for c in 0..6 {
                v[col_of[b.idx()] + c] += d.jac[r][6 * side + c];
            }
        }
        let n0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n0 == 0.0 {
            out.push(r);
            continue;
        }
        for _pass in 0..2 {
            for q in &basis {
                let dot: f64 = q.iter().zip(&v).map(|(a, b)| a * b).sum();
                for (vi, qi) in v.iter_mut().zip(q) {
                    *vi -= dot * qi;
                }
            }
        }
        let n1 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n1 <= rel_tol * n0 {
            out.push(r);
        } else {
            v.iter_mut().for_each(|x| *x /= n1);
            basis.push(v);
        }
    }
    out
}

/// Compile-time assembly: positions, redundancy removal, velocities; writes the consistent
/// initial state back into the model's bodies.
pub(crate) fn assemble_model(model: &mut Model) -> Result<(), MbdError> {
    let mut d = Data::new(model);
    let tol = 1e-10 * (1.0 + max_extent(model));
    assemble_positions(model, &mut d, 0.0, tol, 60)?;
    eval_constraints(model, &mut d, 0.0);
    let red = redundant_rows(model, &d, 1e-7);
    if !red.is_empty() {
        let mut keep = vec![true; model.rows.len()];
        for &r in &red {
            keep[r] = false;
            model.redundant.push(RedundantConstraint {
                joint: model.joints[model.rows[r].joint as usize].name.clone(),
                equation: model.rows[r].label.to_string(),
            });
        }
        let mut new_index = vec![u32::MAX; model.rows.len()];
        let old = std::mem::take(&mut model.rows);
        for (r, row) in old.into_iter().enumerate() {
            if keep[r] {
                new_index[r] = model.rows.len() as u32;
                model.rows.push(row);
            }
        }
        for jt in model.joints.iter_mut() {
            jt.rows = jt
                .rows
                .iter()
                .filter_map(|&r| {
                    let n = new_index[r as usize];
                    (n != u32::MAX).then_some(n)
                })
                .collect();
        }
        model.pattern = Pattern::build(model);
        let mut d2 = Data::new(model);
        d2.x.copy_from_slice(&d.x);
        d2.r.copy_from_slice(&d.r);
        d = d2;
    }
    assemble_velocities(model, &mut d, 0.0)?;
    for (b, body) in model.bodies.iter_mut().enumerate() {
        body.x0 = d.x[b];
        body.r0 = d.r[b];
        body.v0 = v3s(&d.vel[6 * b..6 * b + 3]);
        body.w0 = v3s(&d.vel[6 * b + 3..6 * b + 6]);
    }
    Ok(())
}

fn max_extent(model: &Model) -> f64 {
    model.bodies.iter().map(|b| b.x0.amax()).fold(0.0, f64::max)
}
