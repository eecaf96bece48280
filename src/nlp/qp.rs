//! The elastic trust-region subproblem of the Sℓ1QP method and its clarabel assembly.
//!
//! At the iterate x with multipliers λ the subproblem in the step d (free variables only) and
//! the elastic slacks p, n, s ≥ 0 is (Fletcher 1985, "An ℓ1 penalty method for nonlinear
//! constraints"; Nocedal & Wright 2006, §18.5)
//!
//! ```text
//!   min  ∇fᵀd + ½ dᵀHd + ν Σ slacks
//!   s.t. g_i + J_i d + p_i − n_i = c_i                 (equalities)
//!        g_i + J_i d + s_i ≥ cl_i,  g_i + J_i d − s'_i ≤ cu_i   (inequalities)
//!        max(lb − x, −Δ) ≤ d ≤ min(ub − x, Δ)          (bounds and ∞-norm trust region)
//!        ‖a ⊙ (x + d)_S + c‖ ≤ r                        (second-order cones)
//! ```
//!
//! which is always feasible (d = 0 with the slacks equal to the violations). H is the
//! convexified Hessian of the Lagrangian. The sparsity of P and A is fixed when the subproblem
//! is built; later iterations only overwrite values (`DefaultSolver::update_*`), so clarabel's
//! symbolic factorisation is reused.

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::problem::SocConstraint;

/// Where a constraint's rows and slacks are.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ConRows {
    /// Both bounds infinite: ignored.
    Free,
    /// Equality: one zero-cone row, slacks p (+) and n (−).
    Eq { row: usize },
    /// Inequality: optional lower and upper nonnegative-cone rows.
    Ineq {
        lower: Option<usize>,
        upper: Option<usize>,
    },
}

/// Result of one subproblem solve.
pub(crate) struct QpResult {
    /// Step in the free variables.
    pub d: Vec<f64>,
    /// Multipliers per NLP constraint.
    pub lambda: Vec<f64>,
    /// Duals of the SOC rows (in SOC row order, the head rows included).
    pub soc_duals: Vec<f64>,
    /// Duals of the bound/trust-region rows per free variable (> 0 at the upper side).
    pub bound_duals: Vec<f64>,
    /// Clarabel iterations.
    pub iterations: u32,
}

/// Fixed-structure subproblem.
pub(crate) struct Subproblem {
    /// Free variable q → NLP variable.
    pub free: Vec<usize>,
    /// NLP variable → free index.
    #[allow(dead_code)]
    pub free_of: Vec<Option<usize>>,
    nf: usize,
    m_rows: usize,
    pub con_rows: Vec<ConRows>,
    n_eq_rows: usize,
    bound_row0: usize,
    soc_row0: usize,
    socs: Vec<SocConstraint>,
    cones: Vec<SupportedConeT<f64>>,
    // P
    p_pattern: CscMatrix<f64>,
    p_diag_pos: Vec<usize>,
    /// For each Hessian block, for each dense entry, the P position (or none).
    block_pos: Vec<Vec<Option<usize>>>,
    // A
    a_pattern: CscMatrix<f64>,
    a_base: Vec<f64>,
    /// (jacobian entry, A position, sign).
    jac_map: Vec<(usize, usize, f64)>,
    // buffers
    pub p_vals: Vec<f64>,
    a_vals: Vec<f64>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
    settings: DefaultSettings<f64>,
}

/// Builds a CSC pattern from (row, col) pairs; returns the matrix (zero values) and, for each
/// pair, its position in `nzval` (duplicates share a position).
fn csc_pattern(
    nrows: usize,
    ncols: usize,
    entries: &[(usize, usize)],
) -> (CscMatrix<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by_key(|&k| (entries[k].1, entries[k].0));
    let mut colptr = vec![0usize; ncols + 1];
    let mut rowval = Vec::with_capacity(entries.len());
    let mut pos = vec![0usize; entries.len()];
    let mut last: Option<(usize, usize)> = None;
    for &k in &order {
        let (r, c) = entries[k];
        if last != Some((r, c)) {
            rowval.push(r);
            colptr[c + 1] += 1;
            last = Some((r, c));
        }
        pos[k] = rowval.len() - 1;
    }
    for c in 0..ncols {
        colptr[c + 1] += colptr[c];
    }
    let nnz = rowval.len();
    (
        CscMatrix::new(nrows, ncols, colptr, rowval, vec![0.0; nnz]),
        pos,
    )
}

/// Per Jacobian entry of a free variable and row of its constraint: (Jacobian index, position
/// in A's values, sign).
type JacMap = Vec<(usize, usize, f64)>;

/// For each Hessian block and dense entry, its position in P's values (none for fixed
/// variables and the lower triangle).
type BlockPos = Vec<Vec<Option<usize>>>;

/// The row and column layout of the subproblem: constraint rows (equalities first, in the zero
/// cone, then the inequality rows), one nonnegativity row per elastic slack, two bound rows per
/// free variable, then the SOC rows; the columns are the free variables then the slacks.
struct Layout {
    /// Free variables.
    nf: usize,
    /// Equality rows (zero cone).
    n_eq: usize,
    /// Elastic slacks (two per equality, one per finite inequality bound).
    n_slack: usize,
    /// First slack-nonnegativity row.
    slack_row0: usize,
    /// First bound row.
    bound_row0: usize,
    /// First SOC row.
    soc_row0: usize,
    /// Rows in all.
    m_rows: usize,
    /// Columns in all (free variables and slacks).
    nz: usize,
}

/// The free variables (q → NLP variable) and the free index of each NLP variable.
fn free_variables(fixed: &[bool]) -> (Vec<usize>, Vec<Option<usize>>) {
    let n = fixed.len();
    let mut free = Vec::new();
    let mut free_of = vec![None; n];
    for j in 0..n {
        if !fixed[j] {
            free_of[j] = Some(free.len());
            free.push(j);
        }
    }
    (free, free_of)
}

/// The rows of each constraint and the layout: equalities first (zero cone), then
/// inequality rows, slack rows, bound rows (nonnegative cone), then SOCs.
fn constraint_rows(
    cl: &[f64],
    cu: &[f64],
    nf: usize,
    socs: &[SocConstraint],
) -> (Vec<ConRows>, Layout) {
    let m = cl.len();
    let mut con_rows = vec![ConRows::Free; m];
    let mut n_eq = 0;
    for i in 0..m {
        if cl[i] == cu[i] {
            con_rows[i] = ConRows::Eq { row: n_eq };
            n_eq += 1;
        }
    }
    let mut row = n_eq;
    let mut n_slack = 2 * n_eq;
    for i in 0..m {
        if cl[i] != cu[i] {
            let lower = if cl[i].is_finite() {
                row += 1;
                n_slack += 1;
                Some(row - 1)
            } else {
                None
            };
            let upper = if cu[i].is_finite() {
                row += 1;
                n_slack += 1;
                Some(row - 1)
            } else {
                None
            };
            con_rows[i] = if lower.is_none() && upper.is_none() {
                ConRows::Free
            } else {
                ConRows::Ineq { lower, upper }
            };
        }
    }
    let slack_row0 = row;
    let bound_row0 = slack_row0 + n_slack;
    let soc_row0 = bound_row0 + 2 * nf;
    let soc_rows: usize = socs.iter().map(|s| s.vars.len() + 1).sum();
    let layout = Layout {
        nf,
        n_eq,
        n_slack,
        slack_row0,
        bound_row0,
        soc_row0,
        m_rows: soc_row0 + soc_rows,
        nz: nf + n_slack,
    };
    (con_rows, layout)
}

/// The constant part of A and its pattern (slack, bound and SOC entries, and one entry per
/// Jacobian entry of a free variable and row of its constraint): returns A's pattern, its
/// constant values and, per Jacobian entry, (Jacobian index, A position, sign).
fn a_structure(
    lay: &Layout,
    con_rows: &[ConRows],
    free_of: &[Option<usize>],
    jac_structure: &[(usize, usize)],
    socs: &[SocConstraint],
) -> (CscMatrix<f64>, Vec<f64>, JacMap) {
    let nf = lay.nf;
    let mut entries: Vec<(usize, usize)> = Vec::new();
    let mut base: Vec<f64> = Vec::new();
    let mut jac_src: Vec<(usize, usize, f64)> = Vec::new(); // (entry idx, jac k, sign)
                                                            // per-constraint rows with sign for jacobian entries
    let mut rows_of: Vec<Vec<(usize, f64)>> = vec![Vec::new(); con_rows.len()];
    let mut slack = nf;
    for (i, cr) in con_rows.iter().enumerate() {
        match *cr {
            ConRows::Free => {}
            ConRows::Eq { row } => {
                rows_of[i].push((row, 1.0));
                entries.push((row, slack));
                base.push(1.0);
                entries.push((row, slack + 1));
                base.push(-1.0);
                slack += 2;
            }
            ConRows::Ineq { lower, upper } => {
                if let Some(r) = lower {
                    rows_of[i].push((r, -1.0));
                    entries.push((r, slack));
                    base.push(-1.0);
                    slack += 1;
                }
                if let Some(r) = upper {
                    rows_of[i].push((r, 1.0));
                    entries.push((r, slack));
                    base.push(-1.0);
                    slack += 1;
                }
            }
        }
    }
    debug_assert_eq!(slack, lay.nz);
    for s in 0..lay.n_slack {
        entries.push((lay.slack_row0 + s, nf + s));
        base.push(-1.0);
    }
    for q in 0..nf {
        entries.push((lay.bound_row0 + 2 * q, q));
        base.push(1.0);
        entries.push((lay.bound_row0 + 2 * q + 1, q));
        base.push(-1.0);
    }
    let mut r = lay.soc_row0;
    for s in socs {
        r += 1; // head row: constant
        for (l, &v) in s.vars.iter().enumerate() {
            if let Some(q) = free_of[v] {
                entries.push((r, q));
                base.push(-s.factor[l]);
            }
            r += 1;
        }
    }
    for (k, &(ri, cj)) in jac_structure.iter().enumerate() {
        if let Some(q) = free_of[cj] {
            for &(row, sign) in &rows_of[ri] {
                jac_src.push((entries.len(), k, sign));
                entries.push((row, q));
                base.push(0.0);
            }
        }
    }
    let (a_pattern, pos) = csc_pattern(lay.m_rows, lay.nz, &entries);
    let mut a_base = vec![0.0; a_pattern.nzval.len()];
    for (e, &p) in pos.iter().enumerate() {
        a_base[p] += base[e];
    }
    let jac_map = jac_src.iter().map(|&(e, k, s)| (k, pos[e], s)).collect();
    (a_pattern, a_base, jac_map)
}

/// P's pattern (upper triangle): the diagonal of the free variables plus the entries of the
/// Hessian blocks. Returns the pattern, the positions of the diagonal and, for each block and
/// dense entry, its position (none for fixed variables and the lower triangle).
fn p_structure(
    nf: usize,
    nz: usize,
    free_of: &[Option<usize>],
    hess_blocks: &[Vec<usize>],
) -> (CscMatrix<f64>, Vec<usize>, BlockPos) {
    let mut pent: Vec<(usize, usize)> = (0..nf).map(|q| (q, q)).collect();
    let mut block_src: Vec<Vec<Option<usize>>> = Vec::with_capacity(hess_blocks.len());
    for vars in hess_blocks {
        let k = vars.len();
        let mut src = vec![None; k * k];
        for a in 0..k {
            for bb in 0..k {
                if let (Some(qa), Some(qb)) = (free_of[vars[a]], free_of[vars[bb]]) {
                    if qa <= qb {
                        src[a * k + bb] = Some(pent.len());
                        pent.push((qa, qb));
                    }
                }
            }
        }
        block_src.push(src);
    }
    let (p_pattern, ppos) = csc_pattern(nz, nz, &pent);
    let p_diag_pos = ppos[..nf].to_vec();
    let block_pos = block_src
        .into_iter()
        .map(|src| src.into_iter().map(|o| o.map(|e| ppos[e])).collect())
        .collect();
    (p_pattern, p_diag_pos, block_pos)
}

/// The cones of the rows: zero (equalities), nonnegative (inequality, slack and bound rows),
/// one second-order cone per SOC.
fn cones(lay: &Layout, socs: &[SocConstraint]) -> Vec<SupportedConeT<f64>> {
    let mut cones = Vec::new();
    if lay.n_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(lay.n_eq));
    }
    if lay.soc_row0 > lay.n_eq {
        cones.push(SupportedConeT::NonnegativeConeT(lay.soc_row0 - lay.n_eq));
    }
    for s in socs {
        cones.push(SupportedConeT::SecondOrderConeT(s.vars.len() + 1));
    }
    cones
}

/// Clarabel's settings: quiet, no presolve, explicit zeros kept (the pattern is fixed), the
/// given iteration limit, gap and feasibility tolerance and iterative refinement.
fn clarabel_settings(
    qp_max_iterations: u32,
    qp_tolerance: f64,
    qp_iterative_refinement: bool,
) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(qp_max_iterations)
        .tol_gap_abs(qp_tolerance)
        .tol_gap_rel(qp_tolerance)
        .tol_feas(qp_tolerance)
        .iterative_refinement_enable(qp_iterative_refinement)
        .build()
        .unwrap_or_default()
}

impl Subproblem {
    /// Builds the structure. `fixed[j]` marks variables removed from the subproblem.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        fixed: &[bool],
        cl: &[f64],
        cu: &[f64],
        jac_structure: &[(usize, usize)],
        hess_blocks: &[Vec<usize>],
        socs: &[SocConstraint],
        qp_max_iterations: u32,
        qp_tolerance: f64,
        qp_iterative_refinement: bool,
    ) -> Self {
        let (free, free_of) = free_variables(fixed);
        let nf = free.len();
        let (con_rows, lay) = constraint_rows(cl, cu, nf, socs);
        let (a_pattern, a_base, jac_map) =
            a_structure(&lay, &con_rows, &free_of, jac_structure, socs);
        let (p_pattern, p_diag_pos, block_pos) = p_structure(nf, lay.nz, &free_of, hess_blocks);
        let cones = cones(&lay, socs);
        let settings = clarabel_settings(qp_max_iterations, qp_tolerance, qp_iterative_refinement);

        let p_nnz = p_pattern.nzval.len();
        let a_nnz = a_pattern.nzval.len();
        Self {
            free,
            free_of,
            nf,
            m_rows: lay.m_rows,
            con_rows,
            n_eq_rows: lay.n_eq,
            bound_row0: lay.bound_row0,
            soc_row0: lay.soc_row0,
            socs: socs.to_vec(),
            cones,
            p_pattern,
            p_diag_pos,
            block_pos,
            a_pattern,
            a_base,
            jac_map,
            p_vals: vec![0.0; p_nnz],
            a_vals: vec![0.0; a_nnz],
            q: vec![0.0; lay.nz],
            b: vec![0.0; lay.m_rows],
            solver: None,
            settings,
        }
    }

    /// Number of free variables.
    pub fn num_free(&self) -> usize {
        self.nf
    }

    /// Sets P from the (already convexified) dense Hessian blocks plus `reg` on the diagonal.
    pub fn set_hessian(&mut self, blocks: &[Vec<f64>], reg: f64) {
        self.p_vals.iter_mut().for_each(|v| *v = 0.0);
        for &p in &self.p_diag_pos {
            self.p_vals[p] += reg;
        }
        for (blk, pos) in blocks.iter().zip(self.block_pos.iter()) {
            for (v, p) in blk.iter().zip(pos.iter()) {
                if let Some(p) = p {
                    self.p_vals[*p] += v;
                }
            }
        }
    }

    /// ½ dᵀPd for a step in the free variables (P upper triangular, slacks excluded).
    pub fn quad_form(&self, d: &[f64]) -> f64 {
        let p = &self.p_pattern;
        let mut s = 0.0;
        for c in 0..self.nf {
            for k in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[k];
                let v = self.p_vals[k] * d[r] * d[c];
                s += if r == c { 0.5 * v } else { v };
            }
        }
        s
    }

    /// Sets A from the Jacobian values.
    pub fn set_jacobian(&mut self, jac: &[f64]) {
        self.a_vals.copy_from_slice(&self.a_base);
        for &(k, p, s) in &self.jac_map {
            self.a_vals[p] += s * jac[k];
        }
    }

    /// Sets q from the gradient (free components) and the penalty ν.
    pub fn set_gradient(&mut self, grad: &[f64], nu: f64) {
        for (q, &j) in self.free.iter().enumerate() {
            self.q[q] = grad[j];
        }
        for v in &mut self.q[self.nf..] {
            *v = nu;
        }
    }

    /// Sets the penalty only.
    pub fn set_penalty(&mut self, nu: f64) {
        for v in &mut self.q[self.nf..] {
            *v = nu;
        }
    }

    /// Sets b from constraint values `gc` (the constant term of the linearisation), the
    /// bounds, the point and the trust radius.
    #[allow(clippy::too_many_arguments)]
    pub fn set_rhs(
        &mut self,
        gc: &[f64],
        cl: &[f64],
        cu: &[f64],
        x: &[f64],
        lb: &[f64],
        ub: &[f64],
        radius: f64,
    ) {
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for (i, cr) in self.con_rows.iter().enumerate() {
            match *cr {
                ConRows::Free => {}
                ConRows::Eq { row } => self.b[row] = cl[i] - gc[i],
                ConRows::Ineq { lower, upper } => {
                    if let Some(r) = lower {
                        self.b[r] = gc[i] - cl[i];
                    }
                    if let Some(r) = upper {
                        self.b[r] = cu[i] - gc[i];
                    }
                }
            }
        }
        for (q, &j) in self.free.iter().enumerate() {
            self.b[self.bound_row0 + 2 * q] = (ub[j] - x[j]).max(0.0).min(radius);
            self.b[self.bound_row0 + 2 * q + 1] = (x[j] - lb[j]).max(0.0).min(radius);
        }
        let mut r = self.soc_row0;
        for s in &self.socs {
            self.b[r] = s.radius;
            r += 1;
            for (l, &v) in s.vars.iter().enumerate() {
                self.b[r] = s.factor[l] * x[v] + s.offset[l];
                r += 1;
            }
        }
    }

    /// Solves the subproblem with the current data. Returns `None` when clarabel fails.
    pub fn solve(&mut self, m: usize) -> Option<QpResult> {
        let mut rebuild = self.solver.is_none();
        if let Some(s) = self.solver.as_mut() {
            let ok = s.update_P(&self.p_vals).is_ok()
                && s.update_A(&self.a_vals).is_ok()
                && s.update_q(&self.q).is_ok()
                && s.update_b(&self.b).is_ok();
            rebuild = !ok;
        }
        if rebuild {
            let mut p = self.p_pattern.clone();
            p.nzval.copy_from_slice(&self.p_vals);
            let mut a = self.a_pattern.clone();
            a.nzval.copy_from_slice(&self.a_vals);
            let s =
                DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, self.settings.clone())
                    .ok()?;
            self.solver = Some(s);
        }
        let solver = self.solver.as_mut()?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            _ => {
                // a failed solve may leave the workspace in a bad state: rebuild next time
                self.solver = None;
                return None;
            }
        }
        if sol.x.iter().any(|v| !v.is_finite()) || sol.z.iter().any(|v| !v.is_finite()) {
            self.solver = None;
            return None;
        }
        let d = sol.x[..self.nf].to_vec();
        let mut lambda = vec![0.0; m];
        for (i, cr) in self.con_rows.iter().enumerate() {
            lambda[i] = match *cr {
                ConRows::Free => 0.0,
                ConRows::Eq { row } => sol.z[row],
                ConRows::Ineq { lower, upper } => {
                    upper.map_or(0.0, |r| sol.z[r]) - lower.map_or(0.0, |r| sol.z[r])
                }
            };
        }
        let soc_duals = sol.z[self.soc_row0..self.m_rows].to_vec();
        let bound_duals = (0..self.nf)
            .map(|q| sol.z[self.bound_row0 + 2 * q] - sol.z[self.bound_row0 + 2 * q + 1])
            .collect();
        debug_assert!(self.n_eq_rows <= self.m_rows);
        Some(QpResult {
            d,
            lambda,
            soc_duals,
            bound_duals,
            iterations: sol.iterations,
        })
    }

    /// Adds the SOC dual contribution Aᵀy (per NLP variable) to `out`.
    pub fn add_soc_gradient(&self, soc_duals: &[f64], out: &mut [f64]) {
        let mut r = 0;
        for s in &self.socs {
            r += 1;
            for (l, &v) in s.vars.iter().enumerate() {
                out[v] -= s.factor[l] * soc_duals[r];
                r += 1;
            }
        }
    }
}
