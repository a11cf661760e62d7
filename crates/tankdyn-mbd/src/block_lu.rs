//! Block sparse LU of the iteration matrix without pivoting across blocks
//! ([`crate::LinearSolver::Block`]).
//!
//! The unknowns come in nodes: a body's 6 increments, or the multipliers of one joint's
//! (consecutive) constraint rows. The elimination order is chosen once per pattern by
//! minimum degree on the node graph (its fill included) with one rule: a joint's multipliers
//! are eliminated only after one of the joint's bodies. The pivot block of such a node is
//! then −B_i·A_i⁻¹·B_iᵀ − ε (plus later contributions): negative definite when the body's
//! block A_i = M + γ'/β'·C + K/β' is positive definite and the joint's Jacobian on the body,
//! B_i, has full row rank — a joint whose multipliers came first would pivot on −ε. Within a
//! node's diagonal block there is no pivoting either (the blocks are definite); a pivot
//! below 10⁻¹⁰ of its block's largest entry, or a non-finite one, makes `factor` fail, and
//! the caller falls back to faer's LU with partial pivoting.
//!
//! Symbolic work (order, fill, block layout, the scatter map from the CSC values and the
//! list of every block update) is done once in [`BlockLu::new`]; a numeric factorisation
//! is a pass over preallocated dense blocks: scatter, then for each node in order the
//! diagonal block's LU, its L column and U row, and the Schur updates of its neighbours.
//! Every node is padded to 6 unknowns (a joint of 5 rows gets a unit pivot on its sixth,
//! coupled to nothing), so that every block is a fixed 6×6 array and the kernels are
//! unrolled loops of known length.
//! On a structure of chains (the track's shoe rings, the running gear hanging from the
//! hull) every node has 2–3 neighbours and the fill is a few blocks per node.

use crate::error::MbdError;
use std::collections::{BTreeSet, HashMap};

/// One block update A_ab −= L_ak·U_kb (block indices into `BlockLu::store`).
#[derive(Debug, Clone, Copy)]
struct Update {
    l: u32,
    u: u32,
    dst: u32,
}

/// A later neighbour i of node k in the filled graph: its L block (rows of i, columns of
/// k) and U block (rows of k, columns of i).
#[derive(Debug, Clone, Copy)]
struct Nbr {
    node: u32,
    l: u32,
    u: u32,
}

#[derive(Debug, Clone)]
pub(crate) struct BlockLu {
    /// Nodes in elimination order: first unknown and size.
    start: Vec<u32>,
    size: Vec<u8>,
    /// Each node's diagonal block in `store`.
    diag: Vec<u32>,
    /// Later neighbours of node k: `nbrs[nbr_at[k]..nbr_at[k + 1]]`.
    nbr_at: Vec<u32>,
    nbrs: Vec<Nbr>,
    /// Updates of node k: `updates[upd_at[k]..upd_at[k + 1]]`.
    upd_at: Vec<u32>,
    updates: Vec<Update>,
    /// Position in the flattened `store` of each CSC value, and of the padding's unit pivots.
    scatter: Vec<u32>,
    pad: Vec<u32>,
    /// The blocks, row-major 6×6 (nodes padded to 6 unknowns).
    store: Vec<[f64; 36]>,
    /// Solve scratch: the right-hand side by node in elimination order, padded.
    work: Vec<[f64; 6]>,
}

/// Largest node: a body's 6 increments; a joint of more rows is split into nodes of 6.
const MAX_NODE: usize = 6;

impl BlockLu {
    /// The symbolic analysis of a structurally symmetric CSC pattern of `n = 6·n_bodies + m`
    /// unknowns; `row_group[r]` names the joint of constraint row r (consecutive rows of one
    /// joint form a node, split into nodes of at most 6). `None` when the structure does not
    /// suit the block LU (an unsymmetric pattern, a multiplier without a body).
    pub fn new(
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        n_bodies: usize,
        row_group: &[u32],
    ) -> Option<Self> {
        let nq = 6 * n_bodies;
        if n != nq + row_group.len() {
            return None;
        }
        // nodes (original numbering): bodies, then runs of rows of one joint
        let mut node_of = vec![0u32; n];
        let mut nstart: Vec<u32> = Vec::new();
        let mut nsize: Vec<u8> = Vec::new();
        let mut is_body: Vec<bool> = Vec::new();
        for b in 0..n_bodies {
            for c in 0..6 {
                node_of[6 * b + c] = b as u32;
            }
            nstart.push(6 * b as u32);
            nsize.push(6);
            is_body.push(true);
        }
        let mut r = 0;
        while r < row_group.len() {
            let mut e = r + 1;
            while e < row_group.len() && row_group[e] == row_group[r] && e - r < MAX_NODE {
                e += 1;
            }
            let id = nstart.len() as u32;
            for k in r..e {
                node_of[nq + k] = id;
            }
            nstart.push((nq + r) as u32);
            nsize.push((e - r) as u8);
            is_body.push(false);
            r = e;
        }
        let nn = nstart.len();
        // node graph
        let mut adj: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); nn];
        for c in 0..n {
            for &rw in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let (a, b) = (node_of[rw], node_of[c]);
                if a != b {
                    adj[a as usize].insert(b);
                    adj[b as usize].insert(a);
                }
            }
        }
        // structural symmetry of the scalar pattern (the scatter map needs both halves)
        let mut ent: std::collections::HashSet<(usize, usize)> = Default::default();
        for c in 0..n {
            for &rw in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                ent.insert((rw, c));
            }
        }
        if ent.iter().any(|&(rw, c)| !ent.contains(&(c, rw))) {
            return None;
        }
        // minimum degree (degree = unknowns of the neighbours) with the multiplier rule
        let mut done = vec![false; nn];
        let mut ready: Vec<bool> = is_body.clone();
        let mut order: Vec<u32> = Vec::with_capacity(nn);
        let mut g = adj.clone();
        for _ in 0..nn {
            let mut best: Option<(usize, usize)> = None;
            for v in 0..nn {
                if done[v] || !ready[v] {
                    continue;
                }
                let deg: usize = g[v].iter().map(|&u| nsize[u as usize] as usize).sum();
                if best.is_none_or(|(bd, _)| deg < bd) {
                    best = Some((deg, v));
                }
            }
            let (_, v) = best?; // a multiplier node without a body: not for this solver
            done[v] = true;
            order.push(v as u32);
            let nb: Vec<u32> = g[v].iter().copied().collect();
            for &a in &nb {
                g[a as usize].remove(&(v as u32));
                if is_body[v] {
                    ready[a as usize] = true;
                }
                for &b in &nb {
                    if a != b {
                        g[a as usize].insert(b);
                    }
                }
            }
            g[v].clear();
        }
        // filled structure: later neighbours of each node at its elimination
        let mut pos = vec![0u32; nn];
        for (k, &v) in order.iter().enumerate() {
            pos[v as usize] = k as u32;
        }
        let mut g = adj;
        let mut later: Vec<Vec<u32>> = vec![Vec::new(); nn]; // by order position
        for (k, &v) in order.iter().enumerate() {
            let mut nb: Vec<u32> = g[v as usize].iter().map(|&u| pos[u as usize]).collect();
            nb.sort_unstable();
            debug_assert!(nb.iter().all(|&p| p as usize > k));
            for &a in &g[v as usize].clone() {
                g[a as usize].remove(&v);
                for &b in &g[v as usize].clone() {
                    if a != b {
                        g[a as usize].insert(b);
                    }
                }
            }
            later[k] = nb;
        }
        // layout: every node padded to 6 unknowns (a joint of fewer rows gets unit pivots on
        // its unused slots, uncoupled), so every block is a row-major 6×6 array: per node its
        // diagonal block, then the L and U blocks of its later neighbours
        let size: Vec<u8> = order.iter().map(|&v| nsize[v as usize]).collect();
        let start: Vec<u32> = order.iter().map(|&v| nstart[v as usize]).collect();
        let mut nblk = 0u32;
        let mut diag = Vec::with_capacity(nn);
        let mut nbr_at = vec![0u32];
        let mut nbrs = Vec::new();
        let mut pair: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for k in 0..nn {
            diag.push(nblk);
            nblk += 1;
            for &i in &later[k] {
                let (l, u) = (nblk, nblk + 1);
                nblk += 2;
                nbrs.push(Nbr { node: i, l, u });
                pair.insert((k as u32, i), (l, u));
            }
            nbr_at.push(nbrs.len() as u32);
        }
        // block (a, b) of the matrix in the layout: diagonal, L (a after b) or U (a before b)
        let block = |a: u32, b: u32| -> Option<u32> {
            use std::cmp::Ordering::*;
            match a.cmp(&b) {
                Equal => Some(diag[a as usize]),
                Greater => pair.get(&(b, a)).map(|p| p.0),
                Less => pair.get(&(a, b)).map(|p| p.1),
            }
        };
        let mut upd_at = vec![0u32];
        let mut updates = Vec::new();
        for k in 0..nn {
            let nb = &nbrs[nbr_at[k] as usize..nbr_at[k + 1] as usize];
            for x in nb {
                for y in nb {
                    let dst = block(x.node, y.node)?;
                    updates.push(Update {
                        l: x.l,
                        u: y.u,
                        dst,
                    });
                }
            }
            upd_at.push(updates.len() as u32);
        }
        // scatter map: CSC entry (row, col) → block · 36 + its place (row-major)
        let mut local = vec![0u32; n];
        let mut npos = vec![0u32; n];
        for (k, (&s, &sz)) in start.iter().zip(&size).enumerate() {
            for c in 0..sz as u32 {
                local[(s + c) as usize] = c;
                npos[(s + c) as usize] = k as u32;
            }
        }
        let mut scatter = Vec::with_capacity(row_idx.len());
        for c in 0..n {
            for &rw in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let blk = block(npos[rw], npos[c])?;
                scatter.push(blk * 36 + local[rw] * 6 + local[c]);
            }
        }
        // unit pivots of the padding
        let mut pad = Vec::new();
        for k in 0..nn {
            for c in size[k] as u32..6 {
                pad.push(diag[k] * 36 + c * 7);
            }
        }
        Some(Self {
            start,
            size,
            diag,
            nbr_at,
            nbrs,
            upd_at,
            updates,
            scatter,
            pad,
            store: vec![[0.0; 36]; nblk as usize],
            work: vec![[0.0; 6]; nn],
        })
    }

    /// Stored blocks (fill included) and Schur updates (for the tests).
    #[cfg(test)]
    pub fn stored(&self) -> (usize, usize) {
        (self.store.len(), self.updates.len())
    }

    /// Numeric factorisation of the matrix with CSC values `vals` (the pattern of `new`).
    pub fn factor(&mut self, vals: &[f64]) -> Result<(), MbdError> {
        let st = &mut self.store;
        st.iter_mut().for_each(|b| *b = [0.0; 36]);
        {
            let flat = st.as_flattened_mut();
            for (&p, &v) in self.scatter.iter().zip(vals) {
                flat[p as usize] = v;
            }
            for &p in &self.pad {
                flat[p as usize] = 1.0;
            }
        }
        for k in 0..self.size.len() {
            let d = self.diag[k] as usize;
            lu6(&mut st[d]).map_err(|piv| {
                MbdError::Linear(format!(
                    "block LU: pivot {piv:.3e} at unknown {} (node of {})",
                    self.start[k], self.size[k]
                ))
            })?;
            let dk = st[d];
            for x in &self.nbrs[self.nbr_at[k] as usize..self.nbr_at[k + 1] as usize] {
                right_upper_solve6(&mut st[x.l as usize], &dk);
                left_unit_lower_solve6(&mut st[x.u as usize], &dk);
            }
            for up in &self.updates[self.upd_at[k] as usize..self.upd_at[k + 1] as usize] {
                // three different blocks: L and U of node k, the target of a later node
                let [dst, l, u] = st
                    .get_disjoint_mut([up.dst as usize, up.l as usize, up.u as usize])
                    .expect("an update's blocks are distinct");
                sub_mul6(dst, l, u);
            }
        }
        Ok(())
    }

    /// Solves in place with the last factorisation.
    pub fn solve(&mut self, x: &mut [f64]) {
        let st = &self.store;
        let nn = self.size.len();
        let w = &mut self.work;
        // the right-hand side in elimination order, padded
        for k in 0..nn {
            let (s0, sz) = (self.start[k] as usize, self.size[k] as usize);
            w[k] = [0.0; 6];
            w[k][..sz].copy_from_slice(&x[s0..s0 + sz]);
        }
        // forward: L·z = b (unit lower diagonal blocks)
        for k in 0..nn {
            let d = &st[self.diag[k] as usize];
            let mut t = w[k];
            for r in 1..6 {
                let mut s = t[r];
                for q in 0..r {
                    s -= d[r * 6 + q] * t[q];
                }
                t[r] = s;
            }
            w[k] = t;
            for nb in &self.nbrs[self.nbr_at[k] as usize..self.nbr_at[k + 1] as usize] {
                sub_matvec6(&mut w[nb.node as usize], &st[nb.l as usize], &t);
            }
        }
        // backward: U·x = z
        for k in (0..nn).rev() {
            let d = &st[self.diag[k] as usize];
            let mut t = w[k];
            for nb in &self.nbrs[self.nbr_at[k] as usize..self.nbr_at[k + 1] as usize] {
                sub_matvec6(&mut t, &st[nb.u as usize], &w[nb.node as usize]);
            }
            for r in (0..6).rev() {
                let mut s = t[r];
                for q in r + 1..6 {
                    s -= d[r * 6 + q] * t[q];
                }
                t[r] = s / d[r * 6 + r];
            }
            w[k] = t;
        }
        for k in 0..nn {
            let (s0, sz) = (self.start[k] as usize, self.size[k] as usize);
            x[s0..s0 + sz].copy_from_slice(&w[k][..sz]);
        }
    }
}

/// y −= A·x for a row-major 6×6 A.
#[inline(always)]
fn sub_matvec6(y: &mut [f64; 6], a: &[f64; 36], x: &[f64; 6]) {
    for r in 0..6 {
        let mut s = 0.0;
        for q in 0..6 {
            s += a[r * 6 + q] * x[q];
        }
        y[r] -= s;
    }
}

/// C −= A·B (row-major 6×6).
#[inline(always)]
fn sub_mul6(c: &mut [f64; 36], a: &[f64; 36], b: &[f64; 36]) {
    for r in 0..6 {
        let mut row = [0.0; 6];
        for q in 0..6 {
            let f = a[r * 6 + q];
            for j in 0..6 {
                row[j] += f * b[q * 6 + j];
            }
        }
        for j in 0..6 {
            c[r * 6 + j] -= row[j];
        }
    }
}

/// A ← A·U⁻¹ with U the upper triangle (diagonal included) of the factored block `lu`.
#[inline(always)]
fn right_upper_solve6(a: &mut [f64; 36], lu: &[f64; 36]) {
    for r in 0..6 {
        for j in 0..6 {
            let mut s = a[r * 6 + j];
            for q in 0..j {
                s -= a[r * 6 + q] * lu[q * 6 + j];
            }
            a[r * 6 + j] = s / lu[j * 6 + j];
        }
    }
}

/// A ← L⁻¹·A with L the unit lower triangle of the factored block `lu`.
#[inline(always)]
fn left_unit_lower_solve6(a: &mut [f64; 36], lu: &[f64; 36]) {
    for rr in 1..6 {
        for q in 0..rr {
            let f = lu[rr * 6 + q];
            for c in 0..6 {
                a[rr * 6 + c] -= f * a[q * 6 + c];
            }
        }
    }
}

/// Doolittle LU of a row-major 6×6 block in place (unit lower L below the diagonal, U on and
/// above it), no pivoting. Err(pivot) for a pivot below 10⁻¹⁰ of the block's largest entry
/// or a non-finite one.
#[inline]
fn lu6(a: &mut [f64; 36]) -> Result<(), f64> {
    let n = 6;
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..n {
        let p = a[k * n + k];
        if !(p.abs() > 1e-10 * scale) || !p.is_finite() {
            return Err(p);
        }
        for i in k + 1..n {
            let f = a[i * n + k] / p;
            a[i * n + k] = f;
            for j in k + 1..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random structurally symmetric saddle-point matrix of `nb` bodies on a ring (6×6
    /// SPD-ish blocks) and a 3-row joint between bodies 0 and 1; the block LU's solution
    /// against a dense Gaussian elimination with partial pivoting.
    #[test]
    fn block_lu_solves_a_ring_with_a_joint_like_dense_elimination() {
        let nb = 7;
        let m = 3;
        let n = 6 * nb + m;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut a = vec![0.0; n * n];
        for b in 0..nb {
            let c = (b + 1) % nb;
            for i in 0..6 {
                a[(6 * b + i) * n + 6 * b + i] += 10.0;
                for j in 0..6 {
                    let v = rnd();
                    a[(6 * b + i) * n + 6 * c + j] += v;
                    a[(6 * c + j) * n + 6 * b + i] += v + 0.1 * rnd();
                    a[(6 * b + i) * n + 6 * b + j] += 0.2 * rnd();
                }
            }
        }
        for r in 0..m {
            for side in [0usize, 1] {
                for c in 0..6 {
                    let v = rnd();
                    a[(6 * nb + r) * n + 6 * side + c] = v;
                    a[(6 * side + c) * n + 6 * nb + r] = v;
                }
            }
            a[(6 * nb + r) * n + 6 * nb + r] = -1e-10;
        }
        // CSC of the nonzeros
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        let mut vals = Vec::new();
        for c in 0..n {
            for r in 0..n {
                if a[r * n + c] != 0.0 || a[c * n + r] != 0.0 {
                    row_idx.push(r);
                    vals.push(a[r * n + c]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let mut lu = BlockLu::new(n, &col_ptr, &row_idx, nb, &[0; 3]).expect("structure");
        lu.factor(&vals).expect("factor");
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        lu.solve(&mut x);
        // residual of the block solution
        let res = (0..n)
            .map(|i| ((0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - b[i]).abs())
            .fold(0.0f64, f64::max);
        assert!(res < 1e-10, "residual {res:e}");
        // the multiplier node comes after a body
        let (stored, updates) = lu.stored();
        assert!(36 * stored >= vals.len() && updates > 0);
    }

    #[test]
    fn a_zero_pivot_is_refused() {
        // 1 body with a singular block
        let n = 6;
        let col_ptr: Vec<usize> = (0..=n).map(|c| c * n).collect();
        let row_idx: Vec<usize> = (0..n).flat_map(|_| 0..n).collect();
        let vals = vec![1.0; n * n];
        let mut lu = BlockLu::new(n, &col_ptr, &row_idx, 1, &[]).unwrap();
        assert!(lu.factor(&vals).is_err());
    }
}
