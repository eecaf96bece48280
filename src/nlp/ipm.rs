//! A primal-dual interior-point method with a filter line search for the sparse [`Nlp`]
//! (Wächter & Biegler 2006, "On the implementation of an interior-point filter line-search
//! algorithm for large-scale nonlinear programming", Math. Prog. 106, 25–57; the section
//! numbers below refer to that paper).
//!
//! **Problem form.** Inequality rows get a slack, g_i(x) − s_i = 0 with cl_i ≤ s_i ≤ cu_i;
//! equality rows (cl_i = cu_i) are kept as g_i(x) − cl_i = 0; rows with both bounds infinite
//! are ignored; fixed variables (lb_j = ub_j) are removed. With v = (x, s) the barrier problem
//! (§2.1) is
//!
//! ```text
//!   min φ_μ(v) = f(x) − μ Σ ln(v_j − l_j) − μ Σ ln(u_j − v_j) + κ_d μ Σ (one-sided distances)
//!   s.t. c(v) = 0,
//! ```
//!
//! solved approximately for a decreasing sequence of μ (monotone Fiacco–McCormick update
//! (7): μ ← max(tol/10, min(κ_μ μ, μ^θ_μ)) once E_μ ≤ κ_ε μ, §2.1).
//!
//! **Step (§2.1, (11)–(13)).** The primal-dual Newton system, with the slack steps
//! eliminated, is the symmetric quasi-definite-like system
//!
//! ```text
//!   [ W + Σ_x + δ_w I        J_xᵀ        ] [dx]      [ ∇_x φ_μ + J_xᵀ λ            ]
//!   [ J_x          −diag(q) − δ_c I      ] [dλ]  = − [ c + q ∘ (∇_s φ_μ − λ_I)    ]
//! ```
//!
//! with W = Σ of the problem's Hessian blocks (used exactly, no convexification),
//! Σ = Z_l/(v−l) + Z_u/(u−v), q_i = 1/(Σ_s,i + δ_w) on inequality rows and 0 on equality rows;
//! then ds = q ∘ (dλ_I − ∇_s φ_μ + λ_I), dz_l = μ/(v−l) − z_l − Σ_l dv and
//! dz_u = μ/(u−v) − z_u + Σ_u dv.
//!
//! The matrix is equilibrated (symmetric Ruiz scaling, a congruence that keeps the inertia) and
//! factorised by clarabel's QDLDL: static AMD ordering computed once per solve (optionally with
//! every constraint row that AMD would pivot before all of its variables deferred to just after
//! its first variable, so that no row pivot is the bare −δ_c:
//! [`IpmSettings::defer_constraint_pivots`]), numeric refactorisation per iteration, dynamic
//! regularisation disabled so that the inertia count is honest. After the degenerate-Hessian
//! heuristic of IPOPT (below) and one equilibration per Newton iteration, the recovery problems
//! need about 1.5 factorisations per iteration. Because the
//! pivot order is static (no Bunch–Kaufman pivoting as in MA27/MA57), a floor
//! `constraint_regularisation` is added to δ_c on every constraint row (slack rows whose slack
//! sits at a bound behave like equality rows); iterative refinement against the matrix without
//! that floor removes most of its effect. The floor trades pivot stability against the accuracy
//! of the Newton step: measured on the DRL recovery problem, 1e-9 gives wrong inertia counts
//! (δ_w escalating to 1e2–1e5 on a Hessian whose most negative eigenvalue is ≈ −2), 1e-6 works.
//!
//! **Inertia correction (§3.1, Algorithm IC).** Too many negative pivots raise δ_w (first 1e-4,
//! then ×100; or from a third of the last value, then ×8; after 3 consecutive iterations whose
//! δ_w = 0 trial had the wrong inertia, that trial is skipped: IPOPT's degenerate-Hessian
//! rule); too few negative pivots (rank-deficient constraints) or a zero pivot raise δ_c
//! (1e-8 μ^¼, then ×10 up to 1e-2), until the matrix has exactly n_x positive and m negative
//! pivots. A solve whose refined residual
//! stays above 1e-3 (relative) is retried with a larger δ_w.
//!
//! **Line search (§2.2–2.4).** Fraction-to-boundary rule τ = max(0.99, 1 − μ) (15) for the
//! primal and (separately) the bound-multiplier step; backtracking filter line search on
//! (θ, φ_μ), θ = ‖c‖₁, with the switching condition (19), the Armijo condition (20), the
//! sufficient-decrease conditions (18), the filter augmentation (22) and α_min (23); up to
//! `max_soc` second-order corrections (§2.4) on the first trial step. λ takes the primal step,
//! the bound multipliers their own, followed by the safeguard (16) with κ_Σ = 1e10. Trial points
//! whose evaluation fails (or is non-finite) halve the step. Bounds are relaxed by
//! `bound_relax_factor` (IPOPT's default 1e-8), and a distance to a bound that falls to the
//! rounding level moves that bound by ε^¾ (IPOPT's slack move).
//!
//! **Restoration (simplified §3.3).** When the line search fails, Levenberg–Marquardt steps on
//! ½‖c(v)‖₂² with the damping D = ρ I + μ/(v−l)² + μ/(u−v)² (min ½‖c + J d‖² + ½ dᵀDd,
//! the same sparse factorisation) and the fraction-to-boundary rule reduce the violation until
//! the point is acceptable to the filter and θ ≤ 0.9 θ at the start of the restoration. When
//! the violation stalls (less than 1 % decrease over 25 restoration iterations while the
//! violation is stationary within the bounds, ρ exploding, or the restoration iteration limit)
//! the solve ends `Infeasible` if the stationarity measure max_j |(J_cᵀc)_j| min(1, room_j) /
//! ‖c‖₂ is ≤ 0.05, otherwise `NumericalFailure`.
//!
//! **Initial point (§3.6).** x is pushed inside its bounds by min(κ₁ max(1, |l|), κ₂ (u − l))
//! with κ₁ = `bound_push`, κ₂ = `bound_frac`; s = g(x) pushed the same way; z = `bound_mult_init`;
//! λ from the least-squares estimate (36) (set to 0 when ‖λ‖∞ > 1e3).
//!
//! **Termination (§2.1, (5)).** `Optimal` when the scaled optimality error
//! E₀ = max(‖∇L‖∞/s_d, ‖c‖∞, ‖(V−L)z_l‖∞/s_c, ‖(U−V)z_u‖∞/s_c) ≤ `tol` (s_d, s_c with
//! s_max = 100, (6)) and the unscaled violation ‖viol(g(x))‖∞ ≤ `tol_feasibility` at the
//! returned point. Also `Optimal`, at the acceptable level (IPOPT's options `acceptable_tol`
//! and `acceptable_iter`, with their defaults 1e-6 and 15), when
//! E₀ ≤ `acceptable_tol` with the same unscaled violation at the start of
//! `acceptable_iterations` consecutive iterations: a tolerance below the round-off floor of
//! the stationarity residual (the recovery problems' Hessian is a forward difference of exact
//! Jacobians, which stalls E₀ between 1e-8 and 1e-6 on some of them) then ends at a point as good as the
//! reachable one instead of at the iteration limit; the message says so and gives E₀.
//!
//! **Result.** The same [`NlpSolution`] as the SQP: λ with L = f + λᵀg (λ_i > 0 at an active
//! upper bound), z = z_u − z_l on free variables (0 on fixed ones), `kkt_residual` =
//! ‖∇f + Jᵀλ + z‖∞ over the free variables, `complementarity` = max |z_j|·dist_j and |λ_i|·dist_i
//! (distance of x_j, g_i to the bound on the multiplier's side), `constraint_violation` =
//! ‖viol(g(x))‖∞. `penalty` holds the final barrier parameter μ. Statistics: `iterations` are
//! IPM plus restoration iterations, `qp_solves` the numeric KKT factorisations, `qp_iterations`
//! the linear solves (with refinement), `elastic_subproblems` the restoration iterations,
//! `penalty_resolves` the inertia corrections (factorisations with δ_w > 0), `time_qp_s` the
//! linear-algebra time.
//!
//! Second-order cone constraints are not supported ([`NlpError::Unsupported`]).

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

use super::problem::{HessianBlockShape, Nlp};
use super::solution::{NlpSolution, SolveStats, Status};
use super::{NlpError, Result};

/// Settings of [`IpmSolver`]. All tolerances apply to the scaled problem.
#[derive(Debug, Clone, PartialEq)]
pub struct IpmSettings {
    /// Maximum number of iterations (IPM plus restoration). Default 500.
    pub max_iterations: usize,
    /// Tolerance on the scaled optimality error E₀ (IPOPT's `tol`). Default 1e-6.
    pub tol: f64,
    /// Maximum unscaled constraint violation ‖viol(g(x))‖∞ at a solution. Default 1e-6.
    pub tol_feasibility: f64,
    /// The acceptable level of E₀ (IPOPT's `acceptable_tol`; module docs, "Termination"); it
    /// matters only when it is above `tol`. Default 1e-6.
    pub acceptable_tol: f64,
    /// Consecutive iterations at the acceptable level that end the solve (IPOPT's
    /// `acceptable_iter`); 0 disables the test. Default 15.
    pub acceptable_iterations: usize,
    /// Initial barrier parameter μ₀. Default 0.1.
    pub mu_init: f64,
    /// Absolute bound push κ₁ of the starting point. Default 1e-2.
    pub bound_push: f64,
    /// Relative bound push κ₂ (fraction of the bound interval). Default 1e-2.
    pub bound_frac: f64,
    /// Initial bound multipliers. Default 1.
    pub bound_mult_init: f64,
    /// Start the bound multipliers on the central path, z_j = μ₀ / (distance of v_j to its
    /// bound) (at most 1e3), instead of `bound_mult_init`: for a warm start with a small μ₀,
    /// every bound's complementarity then equals μ₀ from the first iteration, so the iterates
    /// need not first shrink z by orders of magnitude. Default false.
    pub bound_mult_central: bool,
    /// Start from these multipliers (of an NLP with the same layout; ignored when the lengths
    /// differ) instead of the least-squares estimate of λ: a primal-dual warm start. The
    /// bound multipliers of variables and slacks are the given ones where a bound is active,
    /// raised to the central value μ₀/distance where that is larger. Default none.
    pub warm_multipliers: Option<super::WarmMultipliers>,
    /// Maximum number of second-order corrections per iteration. Default 4.
    pub max_soc: usize,
    /// Floor of the constraint regularisation δ_c on equality rows (removed again by iterative
    /// refinement). Default 1e-6.
    pub constraint_regularisation: f64,
    /// Relative relaxation of all finite bounds of x and of the inequality rows, ε max(1, |b|),
    /// which gives problems whose constraints force a variable onto its bound (no strict
    /// interior) an interior; the returned x is projected back onto the original bounds.
    /// Default 1e-8 (IPOPT's `bound_relax_factor`).
    pub bound_relax_factor: f64,
    /// Maximum iterations of one restoration phase. Default 100.
    pub max_restoration_iterations: usize,
    /// Defer every constraint row that the AMD ordering pivots before all of its variables to
    /// just after its first variable (so that no pivot is the bare −δ_c). Default false: the
    /// plain AMD order. Measured on the recovery problems (DRL nominal, KKT dimension 3201,
    /// 61 459 entries): the deferral fills L to 100 284 entries, plain AMD to 62 244; on the
    /// quick study plain AMD solved RTLS in 49.9 s instead of 102.5 s, and DRL in 270 s
    /// instead of 345 s, every sample feasible with both.
    pub defer_constraint_pivots: bool,
    /// Print one line per iteration to stderr. Default false.
    pub verbose: bool,
    /// Wall-clock deadline: a solve still running at this instant stops with
    /// [`Status::IterationLimit`] and the message "time budget reached". Default none.
    pub deadline: Option<Instant>,
    /// Iterations shared with other solves ([`super::IterationBudget`]): every iteration and
    /// restoration iteration draws one, and an empty budget stops the solve with
    /// [`Status::IterationLimit`] and [`super::ITERATION_BUDGET_REACHED`]. Default none.
    pub iteration_budget: Option<super::IterationBudget>,
}

impl Default for IpmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            tol: 1e-6,
            tol_feasibility: 1e-6,
            acceptable_tol: 1e-6,
            acceptable_iterations: 15,
            mu_init: 0.1,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            bound_mult_init: 1.0,
            bound_mult_central: false,
            warm_multipliers: None,
            max_soc: 4,
            constraint_regularisation: 1e-6,
            bound_relax_factor: 1e-8,
            max_restoration_iterations: 100,
            defer_constraint_pivots: false,
            verbose: false,
            deadline: None,
            iteration_budget: None,
        }
    }
}

/// Interior-point filter line-search solver (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct IpmSolver {
    /// Settings.
    pub settings: IpmSettings,
}

// Algorithm constants (Wächter & Biegler 2006, §2–3, their recommended values).
const KAPPA_EPS: f64 = 10.0;
const KAPPA_MU: f64 = 0.2;
const THETA_MU: f64 = 1.5;
const TAU_MIN: f64 = 0.99;
const KAPPA_SIGMA: f64 = 1e10;
const S_MAX: f64 = 100.0;
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA_SW: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;
const GAMMA_ALPHA: f64 = 0.05;
const KAPPA_SOC: f64 = 0.99;
const KAPPA_D: f64 = 1e-5;
const KAPPA_RESTO: f64 = 0.9;
const DW_INIT: f64 = 1e-4;
const DW_MIN: f64 = 1e-20;
const DW_MAX: f64 = 1e40;
const DC_BAR: f64 = 1e-8;
/// Iterations with a wrong-inertia δ_w = 0 trial after which that trial is skipped (IPOPT's
/// `degen_iters_max`).
const DEGEN_ITERS: usize = 3;
/// A given bound multiplier above this marks its bound active in
/// [`IpmSettings::warm_multipliers`].
const WARM_MULT_FLOOR: f64 = 1e-10;
/// Largest initial bound multiplier of [`IpmSettings::bound_mult_central`].
const Z_CENTRAL_MAX: f64 = 1e3;
const NONE: usize = usize::MAX;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    Eq,
    Ineq(usize),
    Free,
}

/// Problem data fixed for a solve.
struct Data {
    n: usize,
    m: usize,
    lb: Vec<f64>,
    ub: Vec<f64>,
    cl: Vec<f64>,
    cu: Vec<f64>,
    jac: Vec<(usize, usize)>,
    shapes: Vec<HessianBlockShape>,
    /// Free variables (not fixed) and their positions (NONE if fixed).
    free: Vec<usize>,
    pos: Vec<usize>,
    rows: Vec<Row>,
    /// Row of each slack.
    slack_row: Vec<usize>,
    nx: usize,
    nv: usize,
    /// Bounds of v = (x_free, s).
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Data {
    fn has_lo(&self, j: usize) -> bool {
        self.lo[j] > f64::NEG_INFINITY
    }
    fn has_hi(&self, j: usize) -> bool {
        self.hi[j] < f64::INFINITY
    }
}

/// Outcome of a numeric factorisation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Factor {
    /// Factorised; number of positive pivots.
    Done(usize),
    /// Zero or non-finite pivot.
    Singular,
}

/// The reduced KKT matrix (upper triangle, CSC) and its factorisation.
struct Kkt {
    dim: usize,
    nx: usize,
    csc: CscMatrix<f64>,
    all: Vec<usize>,
    diag: Vec<usize>,
    jac_slot: Vec<usize>,
    hess_slot: Vec<Vec<usize>>,
    base: Vec<f64>,
    scale: Vec<f64>,
    scaled: Vec<f64>,
    fact: QDLDLFactorisation<f64>,
}

impl Kkt {
    fn new(d: &Data, defer: bool, verbose: bool) -> std::result::Result<Self, String> {
        let nx = d.nx;
        let dim = nx + d.m;
        let mut entries: Vec<(usize, usize)> = (0..dim).map(|i| (i, i)).collect();
        for &(r, c) in &d.jac {
            if d.pos[c] != NONE && d.rows[r] != Row::Free {
                entries.push((d.pos[c], nx + r));
            }
        }
        for s in &d.shapes {
            for &a in &s.vars {
                for &b in &s.vars {
                    let (pa, pb) = (d.pos[a], d.pos[b]);
                    if pa != NONE && pb != NONE && pa < pb {
                        entries.push((pa, pb));
                    }
                }
            }
        }
        // sort by column, then row
        entries.sort_unstable_by_key(|&(r, c)| (c, r));
        entries.dedup();
        let mut colptr = vec![0usize; dim + 1];
        let mut rowval = Vec::with_capacity(entries.len());
        for &(r, c) in &entries {
            colptr[c + 1] += 1;
            rowval.push(r);
        }
        for c in 0..dim {
            colptr[c + 1] += colptr[c];
        }
        let nnz = rowval.len();
        let slot = |r: usize, c: usize| -> usize {
            let (a, b) = (colptr[c], colptr[c + 1]);
            a + rowval[a..b].binary_search(&r).expect("KKT pattern entry")
        };
        let diag: Vec<usize> = (0..dim).map(|i| slot(i, i)).collect();
        let jac_slot: Vec<usize> = d
            .jac
            .iter()
            .map(|&(r, c)| {
                if d.pos[c] != NONE && d.rows[r] != Row::Free {
                    slot(d.pos[c], nx + r)
                } else {
                    NONE
                }
            })
            .collect();
        let hess_slot: Vec<Vec<usize>> = d
            .shapes
            .iter()
            .map(|s| {
                let mut out = Vec::with_capacity(s.vars.len().pow(2));
                for &a in &s.vars {
                    for &b in &s.vars {
                        let (pa, pb) = (d.pos[a], d.pos[b]);
                        out.push(if pa != NONE && pb != NONE && pa <= pb {
                            slot(pa, pb)
                        } else {
                            NONE
                        });
                    }
                }
                out
            })
            .collect();
        let mut nzval = vec![0.0; nnz];
        for &k in &diag {
            nzval[k] = 1.0;
        }
        let csc = CscMatrix::new(dim, dim, colptr, rowval, nzval);
        let opts = QDLDLSettings {
            logical: true,
            regularize_enable: false,
            ..QDLDLSettings::default()
        };
        let amd = QDLDLFactorisation::new(&csc, Some(opts.clone()))
            .map_err(|e| format!("KKT symbolic factorisation failed: {e}"))?;
        // Static pivoting: a constraint row pivoted before any of its variables has the pivot
        // −δ_c, whose tiny size amplifies rounding errors; with `defer` such rows are deferred
        // to just after their first variable in the AMD order.
        let mut row_vars: Vec<Vec<usize>> = vec![Vec::new(); dim - nx];
        let mut var_rows: Vec<Vec<usize>> = vec![Vec::new(); nx];
        for c in nx..dim {
            for k in csc.colptr[c]..csc.colptr[c + 1] {
                let r = csc.rowval[k];
                if r < nx {
                    row_vars[c - nx].push(r);
                    var_rows[r].push(c);
                }
            }
        }
        let mut emitted = vec![false; dim];
        let mut deferred = vec![false; dim];
        let mut perm = Vec::with_capacity(dim);
        for &k in &amd.perm {
            if k < nx {
                emitted[k] = true;
                perm.push(k);
                for &r in &var_rows[k] {
                    if deferred[r] && !emitted[r] {
                        emitted[r] = true;
                        perm.push(r);
                    }
                }
            } else if row_vars[k - nx].is_empty() || row_vars[k - nx].iter().any(|&v| emitted[v]) {
                emitted[k] = true;
                perm.push(k);
            } else {
                deferred[k] = true;
            }
        }
        let opts = QDLDLSettings {
            perm: Some(if defer { perm } else { amd.perm.clone() }),
            ..opts
        };
        let fact = QDLDLFactorisation::new(&csc, Some(opts))
            .map_err(|e| format!("KKT symbolic factorisation failed: {e}"))?;
        if verbose {
            eprintln!(
                "KKT dim {dim}, nnz(K) {}, nnz(L) {} (plain AMD {})",
                csc.nnz(),
                fact.nnzL(),
                amd.nnzL()
            );
        }
        Ok(Self {
            dim,
            nx,
            csc,
            all: (0..nnz).collect(),
            diag,
            jac_slot,
            hess_slot,
            base: vec![0.0; nnz],
            scale: vec![1.0; dim],
            scaled: vec![0.0; nnz],
            fact,
        })
    }

    /// Sets the Hessian (or none) and Jacobian part of the matrix.
    fn set_base(&mut self, blocks: Option<&[Vec<f64>]>, jac: &[f64]) {
        self.base.iter_mut().for_each(|v| *v = 0.0);
        if let Some(blocks) = blocks {
            for (b, slots) in blocks.iter().zip(&self.hess_slot) {
                for (v, &k) in b.iter().zip(slots) {
                    if k != NONE {
                        self.base[k] += v;
                    }
                }
            }
        }
        for (v, &k) in jac.iter().zip(&self.jac_slot) {
            if k != NONE {
                self.base[k] += v;
            }
        }
    }

    /// Numeric factorisation of base + diag(xdiag, rowdiag), symmetrically equilibrated
    /// (three Ruiz sweeps, S K S with S = diag(1/√max_j |K_ij|); the congruence keeps the
    /// inertia) so that the static pivot order stays stable with barrier terms of 1e15.
    fn factor(&mut self, xdiag: &[f64], rowdiag: &[f64], reuse_scale: bool) -> Factor {
        self.csc.nzval.copy_from_slice(&self.base);
        for i in 0..self.nx {
            self.csc.nzval[self.diag[i]] += xdiag[i];
        }
        for (r, v) in rowdiag.iter().enumerate() {
            self.csc.nzval[self.diag[self.nx + r]] += v;
        }
        if self.csc.nzval.iter().any(|v| !v.is_finite()) {
            return Factor::Singular;
        }
        let a = &self.csc;
        let sweeps = if reuse_scale { 0 } else { 3 };
        if !reuse_scale {
            self.scale.iter_mut().for_each(|v| *v = 1.0);
        }
        let mut rmax = vec![0.0f64; self.dim];
        for _ in 0..sweeps {
            rmax.iter_mut().for_each(|v| *v = 0.0);
            for c in 0..self.dim {
                for k in a.colptr[c]..a.colptr[c + 1] {
                    let r = a.rowval[k];
                    let v = (a.nzval[k] * self.scale[r] * self.scale[c]).abs();
                    rmax[r] = rmax[r].max(v);
                    rmax[c] = rmax[c].max(v);
                }
            }
            for i in 0..self.dim {
                if rmax[i] > 0.0 {
                    self.scale[i] /= rmax[i].sqrt();
                }
            }
        }
        for c in 0..self.dim {
            for k in a.colptr[c]..a.colptr[c + 1] {
                let r = a.rowval[k];
                self.scaled[k] = a.nzval[k] * self.scale[r] * self.scale[c];
            }
        }
        self.fact.update_values(&self.all, &self.scaled);
        if self.fact.refactor().is_err() {
            return Factor::Singular;
        }
        if self
            .fact
            .D
            .iter()
            .any(|v| !v.is_finite() || v.abs() < 1e-30)
        {
            return Factor::Singular;
        }
        Factor::Done(self.fact.positive_inertia())
    }

    /// x = K⁻¹ b with the (scaled) factorisation.
    fn raw_solve(&mut self, b: &mut [f64]) {
        for i in 0..self.dim {
            b[i] *= self.scale[i];
        }
        self.fact.solve(b);
        for i in 0..self.dim {
            b[i] *= self.scale[i];
        }
    }

    /// y = K x (+ corr ∘ x), K symmetric stored as its upper triangle.
    fn mul(&self, x: &[f64], corr: &[f64], y: &mut [f64]) {
        for i in 0..self.dim {
            y[i] = corr[i] * x[i];
        }
        let a = &self.csc;
        for c in 0..self.dim {
            for k in a.colptr[c]..a.colptr[c + 1] {
                let r = a.rowval[k];
                let v = a.nzval[k];
                y[r] += v * x[c];
                if r != c {
                    y[c] += v * x[r];
                }
            }
        }
    }

    /// Solves (K + diag(corr)) x = b with the factorisation of K and iterative refinement.
    /// Returns the most accurate iterate and its residual ‖b − (K + corr) x‖∞ / max(‖b‖∞, 1e-5)
    /// (absolute for tiny right-hand sides).
    fn solve(&mut self, b: &[f64], corr: &[f64]) -> (Vec<f64>, f64) {
        let mut x = b.to_vec();
        self.raw_solve(&mut x);
        let bn = b.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let mut r = vec![0.0; self.dim];
        let mut kx = vec![0.0; self.dim];
        let mut best = f64::INFINITY;
        let mut best_x = x.clone();
        for _ in 0..10 {
            self.mul(&x, corr, &mut kx);
            let mut rn: f64 = 0.0;
            for i in 0..self.dim {
                r[i] = b[i] - kx[i];
                rn = rn.max(r[i].abs());
            }
            if !rn.is_finite() || rn > 0.5 * best {
                break;
            }
            best = rn;
            best_x.copy_from_slice(&x);
            if rn <= 1e-14 * bn {
                break;
            }
            self.raw_solve(&mut r);
            for i in 0..self.dim {
                x[i] += r[i];
            }
        }
        (best_x, best / bn.max(1e-5))
    }
}

/// A Newton (or restoration) direction.
struct Dir {
    dv: Vec<f64>,
    dl: Vec<f64>,
}

/// Outcome of the restoration phase.
enum Resto {
    Success,
    Infeasible(String),
    Stop(Status, String),
}

/// Filter line-search test data of the current iterate.
struct LsRef {
    theta: f64,
    phi: f64,
    gd: f64,
    theta_min: f64,
    theta_max: f64,
    /// Fraction-to-the-boundary parameter τ (15) of the iteration.
    tau: f64,
}

/// Accepted trial point.
struct Trial {
    v: Vec<f64>,
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
}

/// A step accepted by the line search: the trial point, the direction it was taken along (the
/// Newton or a second-order-correction direction), its step size α and whether it is an
/// f-type (Armijo) step.
struct Step {
    trial: Trial,
    dir: Dir,
    alpha: f64,
    ftype: bool,
}

/// The Newton system of an iteration (§2.1, (11)–(13)): Σ, the regularisation floor of the
/// constraint rows, ∇φ_μ, the dual residual ∇φ_μ + J_cᵀλ and the constraint residual c.
struct NewtonRhs {
    sig: Vec<f64>,
    corr: Vec<f64>,
    gphi: Vec<f64>,
    rv: Vec<f64>,
    c: Vec<f64>,
}

/// A Newton step: the regularisations δ_w, δ_c of its factorisation, the slack-row weights q
/// and the direction.
struct Newton {
    dw: f64,
    dc: f64,
    q: Vec<f64>,
    dir: Dir,
}

/// State of the restoration phase: the Levenberg–Marquardt weight ρ, the constraint residual
/// c at the current point, θ = ‖c‖₁ where the phase started and the fraction-to-the-boundary
/// parameter τ.
struct RestoState {
    rho: f64,
    c: Vec<f64>,
    theta0: f64,
    tau: f64,
}

/// An accepted restoration trial point with its derivatives, its constraint residual, the step
/// size and the ratio of the actual to the predicted reduction of ‖c‖₂².
struct RestoTrial {
    trial: Trial,
    grad: Vec<f64>,
    jac: Vec<f64>,
    c: Vec<f64>,
    alpha: f64,
    ratio: f64,
}

struct Solver<'a, P: Nlp + ?Sized> {
    nlp: &'a mut P,
    st: &'a IpmSettings,
    d: Data,
    kkt: Kkt,
    stats: SolveStats,
    t_eval: f64,
    t_lin: f64,
    t_hess: f64,
    t_factor: f64,
    t_start: Instant,
    // iterate
    v: Vec<f64>,
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
    grad: Vec<f64>,
    jac: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    blocks: Vec<Vec<f64>>,
    mu: f64,
    filter: Vec<(f64, f64)>,
    dw_last: f64,
    /// Consecutive iterations whose δ_w = 0 factorisation had the wrong inertia.
    wrong_inertia_iters: usize,
    last_residual: f64,
    theta_max: f64,
    theta_min: f64,
    /// Consecutive iterations that started at the acceptable level.
    acceptable_run: usize,
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn is_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// ∞-norm of the violation of cl ≤ g ≤ cu.
fn violation(g: &[f64], cl: &[f64], cu: &[f64]) -> f64 {
    let mut mx: f64 = 0.0;
    for i in 0..g.len() {
        mx = mx.max((cl[i] - g[i]).max(0.0) + (g[i] - cu[i]).max(0.0));
    }
    mx
}

impl<P: Nlp + ?Sized> Solver<'_, P> {
    fn deadline_passed(&self) -> bool {
        self.st.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Draws one iteration from the shared budget; false when it is empty.
    fn budget_taken(&self) -> bool {
        self.st.iteration_budget.as_ref().is_none_or(|b| b.take())
    }

    fn x_of(&self, v: &[f64]) -> Vec<f64> {
        let mut x = self.x.clone();
        for (q, &j) in self.d.free.iter().enumerate() {
            x[j] = v[q];
        }
        x
    }

    /// f and g at x; None on failure or non-finite values.
    fn eval_fg(&mut self, x: &[f64]) -> Option<(f64, Vec<f64>)> {
        let te = Instant::now();
        let mut g = vec![0.0; self.d.m];
        let f = self.nlp.objective(x);
        let c = self.nlp.constraints(x, &mut g);
        self.t_eval += te.elapsed().as_secs_f64();
        match (f, c) {
            (Ok(f), Ok(())) if f.is_finite() && is_finite(&g) => Some((f, g)),
            _ => None,
        }
    }

    /// ∇f and J at x; None on failure or non-finite values.
    fn eval_derivs(&mut self, x: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        let te = Instant::now();
        let mut grad = vec![0.0; self.d.n];
        let mut jac = vec![0.0; self.d.jac.len()];
        let ok = self.nlp.gradient(x, &mut grad).is_ok()
            && self.nlp.jacobian(x, &mut jac).is_ok()
            && is_finite(&grad)
            && is_finite(&jac);
        self.t_eval += te.elapsed().as_secs_f64();
        ok.then_some((grad, jac))
    }

    /// Hessian of the Lagrangian at the current iterate; false on failure.
    fn eval_hessian(&mut self) -> bool {
        let te = Instant::now();
        let mut nb = self.blocks.clone();
        let ok = self.nlp.hessian(&self.x, 1.0, &self.lam, &mut nb).is_ok()
            && nb.iter().all(|b| is_finite(b));
        if ok {
            self.blocks = nb;
        }
        let dt = te.elapsed().as_secs_f64();
        self.t_eval += dt;
        self.t_hess += dt;
        ok
    }

    /// Constraint residual c(v) for constraint values g.
    fn cvec(&self, v: &[f64], g: &[f64]) -> Vec<f64> {
        let nx = self.d.nx;
        self.d
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| match *r {
                Row::Eq => g[i] - self.d.cl[i],
                Row::Ineq(k) => g[i] - v[nx + k],
                Row::Free => 0.0,
            })
            .collect()
    }

    /// Barrier function φ_μ(v) with objective value f.
    fn barrier(&self, v: &[f64], f: f64) -> f64 {
        let mu = self.mu;
        let mut phi = f;
        for j in 0..self.d.nv {
            let (hl, hu) = (self.d.has_lo(j), self.d.has_hi(j));
            if hl {
                let dl = v[j] - self.d.lo[j];
                phi -= mu * dl.ln();
                if !hu {
                    phi += KAPPA_D * mu * dl;
                }
            }
            if hu {
                let du = self.d.hi[j] - v[j];
                phi -= mu * du.ln();
                if !hl {
                    phi += KAPPA_D * mu * du;
                }
            }
        }
        phi
    }

    /// ∇φ_μ at the current iterate (length nv).
    fn barrier_grad(&self) -> Vec<f64> {
        let mu = self.mu;
        let mut out = vec![0.0; self.d.nv];
        for (q, &j) in self.d.free.iter().enumerate() {
            out[q] = self.grad[j];
        }
        for j in 0..self.d.nv {
            let (hl, hu) = (self.d.has_lo(j), self.d.has_hi(j));
            if hl {
                out[j] -= mu / (self.v[j] - self.d.lo[j]);
                if !hu {
                    out[j] += KAPPA_D * mu;
                }
            }
            if hu {
                out[j] += mu / (self.d.hi[j] - self.v[j]);
                if !hl {
                    out[j] -= KAPPA_D * mu;
                }
            }
        }
        out
    }

    /// J_cᵀ λ over v (J_c of c(v); −λ on the slacks).
    fn jct(&self, lam: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.d.nv];
        for (k, &(r, c)) in self.d.jac.iter().enumerate() {
            let p = self.d.pos[c];
            if p != NONE && self.d.rows[r] != Row::Free {
                out[p] += self.jac[k] * lam[r];
            }
        }
        for (k, &r) in self.d.slack_row.iter().enumerate() {
            out[self.d.nx + k] -= lam[r];
        }
        out
    }

    /// Σ = z_l/(v − l) + z_u/(u − v).
    fn sigma(&self) -> Vec<f64> {
        (0..self.d.nv)
            .map(|j| {
                let mut s = 0.0;
                if self.d.has_lo(j) {
                    s += self.zl[j] / (self.v[j] - self.d.lo[j]);
                }
                if self.d.has_hi(j) {
                    s += self.zu[j] / (self.d.hi[j] - self.v[j]);
                }
                s
            })
            .collect()
    }

    /// Scaled optimality error E_μ (and its unscaled dual infeasibility).
    fn opt_error(&self, mu: f64) -> (f64, f64) {
        let nv = self.d.nv;
        let mut r = self.jct(&self.lam);
        for (q, &j) in self.d.free.iter().enumerate() {
            r[q] += self.grad[j];
        }
        let mut zsum = 0.0;
        let mut nz = 0usize;
        let mut compl: f64 = 0.0;
        for j in 0..nv {
            r[j] += self.zu[j] - self.zl[j];
            if self.d.has_lo(j) {
                zsum += self.zl[j];
                nz += 1;
                compl = compl.max(((self.v[j] - self.d.lo[j]) * self.zl[j] - mu).abs());
            }
            if self.d.has_hi(j) {
                zsum += self.zu[j];
                nz += 1;
                compl = compl.max(((self.d.hi[j] - self.v[j]) * self.zu[j] - mu).abs());
            }
        }
        let lsum: f64 = self.lam.iter().map(|v| v.abs()).sum();
        let nm = (nz + self.d.m).max(1) as f64;
        let sd = ((lsum + zsum) / nm).max(S_MAX) / S_MAX;
        let sc = (zsum / (nz.max(1) as f64)).max(S_MAX) / S_MAX;
        let dual = inf_norm(&r);
        let c = self.cvec(&self.v, &self.g);
        let e = (dual / sd).max(inf_norm(&c)).max(compl / sc);
        (e, dual)
    }

    /// Factorises the Newton matrix with inertia correction; returns (δ_w, δ_c).
    fn factor_newton(&mut self, sig: &[f64], dw_min: f64) -> Option<(f64, f64)> {
        let tl = Instant::now();
        let (nx, m) = (self.d.nx, self.d.m);
        self.kkt.set_base(Some(&self.blocks), &self.jac);
        let floor = self.st.constraint_regularisation;
        let mut xdiag = vec![0.0; nx];
        let mut rowdiag = vec![0.0; m];
        let t_factor = &mut self.t_factor;
        let mut attempt = |kkt: &mut Kkt, dw: f64, dc: f64, reuse: bool, stats: &mut SolveStats| {
            for i in 0..nx {
                xdiag[i] = sig[i] + dw;
            }
            for (i, r) in self.d.rows.iter().enumerate() {
                rowdiag[i] = match *r {
                    Row::Eq => -(dc + floor),
                    Row::Ineq(k) => -(1.0 / (sig[nx + k] + dw) + dc + floor),
                    Row::Free => -1.0,
                };
            }
            stats.qp_solves += 1;
            if dw > 0.0 {
                stats.penalty_resolves += 1;
            }
            let tf = Instant::now();
            let f = kkt.factor(&xdiag, &rowdiag, reuse);
            *t_factor += tf.elapsed().as_secs_f64();
            f
        };
        // Algorithm IC: too many negative pivots → raise δ_w; too few (rank-deficient
        // constraints) or a zero pivot → raise δ_c
        let dc_sing = DC_BAR * self.mu.powf(0.25);
        let dw_start = if self.dw_last == 0.0 {
            DW_INIT
        } else {
            (self.dw_last / 3.0).max(DW_MIN)
        }
        .max(dw_min);
        // IPOPT's degenerate-Hessian heuristic: after DEGEN_ITERS consecutive iterations whose
        // δ_w = 0 trial had the wrong inertia, that trial is skipped (one factorisation less
        // per iteration on the recovery problems, whose Lagrangian Hessian is indefinite at
        // nearly every iterate)
        let skip_zero = self.wrong_inertia_iters >= DEGEN_ITERS && self.dw_last > 0.0;
        let mut dw = if skip_zero { dw_start } else { dw_min };
        let mut first_wrong = false;
        let mut tries = 0usize;
        let mut dc = 0.0;
        let mut result = None;
        for _ in 0..80 {
            let f = attempt(&mut self.kkt, dw, dc, tries > 0, &mut self.stats);
            tries += 1;
            match f {
                Factor::Done(p) if p == nx => {
                    if dw > 0.0 {
                        self.dw_last = dw;
                    }
                    result = Some((dw, dc));
                    break;
                }
                Factor::Done(p) if p > nx && dc < 1e-2 => {
                    dc = if dc == 0.0 { dc_sing } else { 10.0 * dc };
                }
                Factor::Singular if dc == 0.0 => dc = dc_sing,
                _ => {
                    if tries == 1 && !skip_zero {
                        first_wrong = true;
                    }
                    dw = if dw == 0.0 {
                        dw_start
                    } else {
                        dw * if self.dw_last == 0.0 { 100.0 } else { 8.0 }
                    };
                    if dw > DW_MAX {
                        break;
                    }
                }
            }
        }
        if !skip_zero {
            self.wrong_inertia_iters = if first_wrong {
                self.wrong_inertia_iters + 1
            } else {
                0
            };
        }
        self.t_lin += tl.elapsed().as_secs_f64();
        result
    }

    /// Solves the reduced system for right-hand sides rv (length nv) and c (length m), with
    /// q = 1/H_s on the slacks and corr the refinement correction on the rows.
    fn solve_reduced(&mut self, rv: &[f64], c: &[f64], q: &[f64], corr_rows: &[f64]) -> Dir {
        let tl = Instant::now();
        let (nx, m) = (self.d.nx, self.d.m);
        let mut b = vec![0.0; nx + m];
        for i in 0..nx {
            b[i] = -rv[i];
        }
        for (i, r) in self.d.rows.iter().enumerate() {
            b[nx + i] = match *r {
                Row::Eq => -c[i],
                Row::Ineq(k) => -c[i] - q[k] * rv[nx + k],
                Row::Free => 0.0,
            };
        }
        let mut corr = vec![0.0; nx + m];
        corr[nx..].copy_from_slice(corr_rows);
        let (sol, resid) = self.kkt.solve(&b, &corr);
        self.last_residual = resid;
        self.stats.qp_iterations += 1;
        let mut dv = vec![0.0; self.d.nv];
        dv[..nx].copy_from_slice(&sol[..nx]);
        let dl = sol[nx..].to_vec();
        for (k, &r) in self.d.slack_row.iter().enumerate() {
            dv[nx + k] = q[k] * (dl[r] - rv[nx + k]);
        }
        self.t_lin += tl.elapsed().as_secs_f64();
        Dir { dv, dl }
    }

    /// Bound-multiplier steps for a primal step dv.
    fn dz(&self, dv: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let nv = self.d.nv;
        let mut dzl = vec![0.0; nv];
        let mut dzu = vec![0.0; nv];
        for j in 0..nv {
            if self.d.has_lo(j) {
                let dl = self.v[j] - self.d.lo[j];
                dzl[j] = self.mu / dl - self.zl[j] - self.zl[j] / dl * dv[j];
            }
            if self.d.has_hi(j) {
                let du = self.d.hi[j] - self.v[j];
                dzu[j] = self.mu / du - self.zu[j] + self.zu[j] / du * dv[j];
            }
        }
        (dzl, dzu)
    }

    /// Largest α ≤ 1 with v + α dv keeping a fraction τ of the distance to the bounds.
    fn max_step(&self, v: &[f64], dv: &[f64], tau: f64) -> f64 {
        let mut a: f64 = 1.0;
        for j in 0..self.d.nv {
            if dv[j] < 0.0 && self.d.has_lo(j) {
                a = a.min(-tau * (v[j] - self.d.lo[j]) / dv[j]);
            }
            if dv[j] > 0.0 && self.d.has_hi(j) {
                a = a.min(tau * (self.d.hi[j] - v[j]) / dv[j]);
            }
        }
        a
    }

    /// What component `j` of v = (x_free, s) is, for the verbose log.
    fn describe_v(&self, j: usize) -> String {
        if j < self.d.nx {
            self.nlp.describe_variable(self.d.free[j])
        } else {
            format!(
                "slack of {}",
                self.nlp
                    .describe_constraint(self.d.slack_row[j - self.d.nx])
            )
        }
    }

    /// The component of v that limits the fraction-to-boundary step of dv (None: α = 1).
    fn blocking(&self, v: &[f64], dv: &[f64], tau: f64) -> Option<usize> {
        let mut a: f64 = 1.0;
        let mut at = None;
        for j in 0..self.d.nv {
            let aj = if dv[j] < 0.0 && self.d.has_lo(j) {
                -tau * (v[j] - self.d.lo[j]) / dv[j]
            } else if dv[j] > 0.0 && self.d.has_hi(j) {
                tau * (self.d.hi[j] - v[j]) / dv[j]
            } else {
                continue;
            };
            if aj < a {
                a = aj;
                at = Some(j);
            }
        }
        at
    }

    /// The bound-multiplier safeguard (16).
    fn safeguard_z(&mut self) {
        // slack move (IPOPT §3.5 of the implementation paper): a distance to a bound at the
        // level of rounding errors moves the bound slightly so that the barrier stays finite
        let em = f64::EPSILON.powf(0.75);
        for j in 0..self.d.nv {
            if self.d.has_lo(j) {
                let tol = em * self.d.lo[j].abs().max(1.0);
                if self.v[j] - self.d.lo[j] < tol {
                    self.d.lo[j] = self.v[j] - tol;
                }
            }
            if self.d.has_hi(j) {
                let tol = em * self.d.hi[j].abs().max(1.0);
                if self.d.hi[j] - self.v[j] < tol {
                    self.d.hi[j] = self.v[j] + tol;
                }
            }
        }
        for j in 0..self.d.nv {
            if self.d.has_lo(j) {
                let dl = self.v[j] - self.d.lo[j];
                let b = self.mu / dl;
                self.zl[j] = self.zl[j].min(KAPPA_SIGMA * b).max(b / KAPPA_SIGMA);
            }
            if self.d.has_hi(j) {
                let du = self.d.hi[j] - self.v[j];
                let b = self.mu / du;
                self.zu[j] = self.zu[j].min(KAPPA_SIGMA * b).max(b / KAPPA_SIGMA);
            }
        }
    }

    /// The given multipliers as the starting duals ([`IpmSettings::warm_multipliers`]): λ as
    /// given (0 on free rows), and each bound multiplier the larger of the given one and the
    /// central value already set; a slack's bound multipliers from its row's λ
    /// (z_u − z_l = λ at a stationary point).
    fn warm_duals(&mut self, w: &super::WarmMultipliers) {
        let nx = self.d.nx;
        for (i, r) in self.d.rows.iter().enumerate() {
            self.lam[i] = if *r == Row::Free {
                0.0
            } else {
                w.constraints[i]
            };
        }
        let mut given = vec![0.0; self.d.nv];
        for (q, &j) in self.d.free.iter().enumerate() {
            given[q] = w.bounds[j];
        }
        for (k, &r) in self.d.slack_row.iter().enumerate() {
            given[nx + k] = self.lam[r];
        }
        // an active bound (a multiplier of its side) keeps the given multiplier; the
        // others keep the starting value already set
        let floor = WARM_MULT_FLOOR;
        for (j, &g) in given.iter().enumerate() {
            if self.d.has_lo(j) && -g > floor && g.is_finite() {
                self.zl[j] = -g;
            }
            if self.d.has_hi(j) && g > floor && g.is_finite() {
                self.zu[j] = g;
            }
        }
    }

    /// Least-squares constraint multipliers (36); 0 when large or on failure.
    fn ls_multipliers(&mut self) {
        let (nx, m) = (self.d.nx, self.d.m);
        if m == 0 {
            return;
        }
        let tl = Instant::now();
        self.kkt.set_base(None, &self.jac);
        let xdiag = vec![1.0; nx];
        let floor = self.st.constraint_regularisation;
        let rowdiag: Vec<f64> = self
            .d
            .rows
            .iter()
            .map(|r| match r {
                Row::Eq => -floor,
                Row::Ineq(_) => -1.0,
                Row::Free => -1.0,
            })
            .collect();
        self.stats.qp_solves += 1;
        let tf = Instant::now();
        let ok = matches!(self.kkt.factor(&xdiag, &rowdiag, false), Factor::Done(_));
        self.t_factor += tf.elapsed().as_secs_f64();
        self.t_lin += tl.elapsed().as_secs_f64();
        if !ok {
            self.lam.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        let mut rv = vec![0.0; self.d.nv];
        for (q, &j) in self.d.free.iter().enumerate() {
            rv[q] = self.grad[j];
        }
        for j in 0..self.d.nv {
            rv[j] += self.zu[j] - self.zl[j];
        }
        let q = vec![1.0; self.d.slack_row.len()];
        let c = vec![0.0; m];
        let corr: Vec<f64> = self
            .d
            .rows
            .iter()
            .map(|r| if *r == Row::Eq { floor } else { 0.0 })
            .collect();
        let dir = self.solve_reduced(&rv, &c, &q, &corr);
        if inf_norm(&dir.dl) <= 1e3 && is_finite(&dir.dl) {
            self.lam = dir.dl;
        } else {
            self.lam.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    fn acceptable_to_filter(&self, theta: f64, phi: f64) -> bool {
        !self.filter.iter().any(|&(tf, pf)| theta >= tf && phi >= pf)
    }

    fn augment_filter(&mut self, theta: f64, phi: f64) {
        let (t, p) = ((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        self.filter.retain(|&(tf, pf)| !(tf >= t && pf >= p));
        self.filter.push((t, p));
    }

    /// Filter acceptance of a trial point (θ_t, φ_t) for step size α (§2.3). Returns
    /// Some(true) for an f-type (Armijo) step, Some(false) for an h-type step, None to reject.
    fn accept(&self, r: &LsRef, theta_t: f64, phi_t: f64, alpha: f64) -> Option<bool> {
        if theta_t > r.theta_max || !self.acceptable_to_filter(theta_t, phi_t) {
            return None;
        }
        let slack = 10.0 * f64::EPSILON * r.phi.abs();
        let switching =
            r.gd < 0.0 && alpha * (-r.gd).powf(S_PHI) > DELTA_SW * r.theta.powf(S_THETA);
        if r.theta <= r.theta_min && switching {
            (phi_t - r.phi - slack <= ETA_PHI * alpha * r.gd).then_some(true)
        } else {
            (theta_t <= (1.0 - GAMMA_THETA) * r.theta
                || phi_t - slack <= r.phi - GAMMA_PHI * r.theta)
                .then_some(false)
        }
    }

    fn alpha_min(&self, r: &LsRef) -> f64 {
        let a = if r.gd < 0.0 {
            let t1 = GAMMA_PHI * r.theta / (-r.gd);
            if r.theta <= r.theta_min {
                GAMMA_THETA
                    .min(t1)
                    .min(DELTA_SW * r.theta.powf(S_THETA) / (-r.gd).powf(S_PHI))
            } else {
                GAMMA_THETA.min(t1)
            }
        } else {
            GAMMA_THETA
        };
        (GAMMA_ALPHA * a).max(1e-16)
    }

    /// First-order stationarity of ½‖c‖₂² within the bounds, relative to ‖c‖₂: the largest
    /// |∂_j|·min(1, room to move v_j downhill) over the variables, divided by ‖c‖₂ (0 at a
    /// stationary point of the violation, O(‖J‖) elsewhere).
    fn violation_stationarity(&self, c: &[f64]) -> f64 {
        let g = self.jct(c);
        let mut worst: f64 = 0.0;
        for j in 0..self.d.nv {
            let room = if g[j] > 0.0 {
                self.v[j] - self.d.lo[j]
            } else {
                self.d.hi[j] - self.v[j]
            };
            worst = worst.max(g[j].abs() * room.min(1.0));
        }
        let cn = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        worst / cn.max(1e-300)
    }

    /// Infeasible when the violation is stationary, otherwise a numerical failure.
    fn restoration_failed(&self, c: &[f64], why: &str) -> Resto {
        let st = self.violation_stationarity(c);
        if st <= 5e-2 {
            Resto::Infeasible(format!(
                "{why}: the constraint violation is locally minimal (stationarity {st:.1e}): locally infeasible"
            ))
        } else {
            Resto::Stop(
                Status::NumericalFailure,
                format!("{why}; the violation is not stationary (stationarity {st:.1e})"),
            )
        }
    }

    /// The restoration phase ([`Self::restore_steps`]), timed.
    fn restore(&mut self, iter: &mut usize) -> Resto {
        let t0 = Instant::now();
        let r = self.restore_steps(iter);
        self.stats.time_restoration_s += t0.elapsed().as_secs_f64();
        r
    }

    /// The restoration phase (module documentation): the current point enters the filter,
    /// then Levenberg–Marquardt iterations on ½‖c‖₂² ([`Self::restoration_iteration`]) until
    /// a point is acceptable to it, the violation stalls or an iteration limit is reached.
    fn restore_steps(&mut self, iter: &mut usize) -> Resto {
        let c0 = self.cvec(&self.v, &self.g);
        let theta0: f64 = c0.iter().map(|v| v.abs()).sum();
        let phi0 = self.barrier(&self.v, self.f);
        if inf_norm(&c0) <= self.st.tol_feasibility {
            // nothing to restore: restart the filter from the current point
            self.filter.clear();
            return Resto::Success;
        }
        self.augment_filter(theta0, phi0);
        let mut rs = RestoState {
            rho: 1e-2,
            c: c0,
            theta0,
            tau: TAU_MIN.max(1.0 - self.mu),
        };
        let mut history: Vec<f64> = Vec::new();
        for _ in 0..self.st.max_restoration_iterations {
            if self.deadline_passed() {
                return Resto::Stop(Status::IterationLimit, "time budget reached".into());
            }
            if *iter >= self.st.max_iterations {
                return Resto::Stop(Status::IterationLimit, "iteration limit reached".into());
            }
            if !self.budget_taken() {
                return Resto::Stop(
                    Status::IterationLimit,
                    super::ITERATION_BUDGET_REACHED.into(),
                );
            }
            *iter += 1;
            self.stats.elastic_subproblems += 1;
            let cn2: f64 = rs.c.iter().map(|v| v * v).sum();
            history.push(cn2);
            let k = history.len();
            self.stats.iterations = *iter;
            if k > 25 && history[k - 1] > 0.99 * history[k - 26] {
                if self.violation_stationarity(&rs.c) <= 1e-3 {
                    return self.restoration_failed(&rs.c, "restoration stalls");
                }
                history.clear();
            }
            if let Some(r) = self.restoration_iteration(&mut rs, cn2, *iter) {
                return r;
            }
        }
        let c = self.cvec(&self.v, &self.g);
        self.restoration_failed(
            &c,
            "restoration phase did not reach a point acceptable to the filter",
        )
    }

    /// The primal barrier Hessian μ/(v−l)² + μ/(u−v)² of the restoration damping D (module
    /// documentation): keeps the steps interior.
    fn restoration_barrier(&self) -> Vec<f64> {
        let mu = self.mu;
        (0..self.d.nv)
            .map(|j| {
                let mut s = 0.0;
                if self.d.has_lo(j) {
                    s += mu / (self.v[j] - self.d.lo[j]).powi(2);
                }
                if self.d.has_hi(j) {
                    s += mu / (self.d.hi[j] - self.v[j]).powi(2);
                }
                s
            })
            .collect()
    }

    /// One restoration iteration: ρ is raised tenfold until a step
    /// ([`Self::restoration_trial`]) is accepted, then lowered tenfold (ratio > 0.25) or raised
    /// again, and the point taken. Returns the end of the phase, if reached: success when the
    /// point is acceptable to the filter with θ ≤ κ_resto θ₀, or when its violation is below a
    /// tenth of the tolerance (λ then re-estimated by least squares); failure when ρ exceeds
    /// 1e12.
    fn restoration_iteration(
        &mut self,
        rs: &mut RestoState,
        cn2: f64,
        iter: usize,
    ) -> Option<Resto> {
        // LM step: min ½‖c + J d‖² + ½ dᵀ D d
        let bar = self.restoration_barrier();
        let t = loop {
            if rs.rho > 1e12 {
                return Some(self.restoration_failed(
                    &rs.c,
                    "restoration: no step reduces the constraint violation",
                ));
            }
            match self.restoration_trial(rs, cn2, &bar) {
                Some(t) => break t,
                None => rs.rho *= 10.0,
            }
        };
        rs.rho = if t.ratio > 0.25 {
            (rs.rho / 10.0).max(1e-12)
        } else {
            rs.rho * 10.0
        };
        self.v = t.trial.v;
        self.x = t.trial.x;
        self.f = t.trial.f;
        self.g = t.trial.g;
        self.grad = t.grad;
        self.jac = t.jac;
        rs.c = t.c;
        self.safeguard_z();
        self.stats.accepted_steps += 1;
        let theta_t: f64 = rs.c.iter().map(|v| v.abs()).sum();
        let phi_t = self.barrier(&self.v, self.f);
        if self.st.verbose {
            eprintln!(
                "ipm {:4}r f {:+.8e} inf_pr {:.2e} ρ {:.1e} α {:.2e} ratio {:.3}",
                iter,
                self.f,
                inf_norm(&rs.c),
                rs.rho,
                t.alpha,
                t.ratio
            );
        }
        if (theta_t <= KAPPA_RESTO * rs.theta0 && self.acceptable_to_filter(theta_t, phi_t))
            || inf_norm(&rs.c) <= 0.1 * self.st.tol_feasibility
        {
            self.ls_multipliers();
            self.safeguard_z();
            return Some(Resto::Success);
        }
        None
    }

    /// The Levenberg–Marquardt step for the damping ρ I + `bar` (the same sparse factorisation
    /// as the Newton step) with the fraction-to-the-boundary rule, and its trial point: None
    /// (ρ to be raised) when the matrix is singular, the predicted reduction of ‖c‖₂² is not
    /// positive, an evaluation fails, or the actual reduction is below 1e-4 of the predicted.
    fn restoration_trial(&mut self, rs: &RestoState, cn2: f64, bar: &[f64]) -> Option<RestoTrial> {
        let (nx, m) = (self.d.nx, self.d.m);
        let rho = rs.rho;
        let tl = Instant::now();
        self.kkt.set_base(None, &self.jac);
        let xdiag: Vec<f64> = (0..nx).map(|j| rho + bar[j]).collect();
        let q: Vec<f64> = (0..self.d.slack_row.len())
            .map(|k| 1.0 / (rho + bar[nx + k]))
            .collect();
        let rowdiag: Vec<f64> = self
            .d
            .rows
            .iter()
            .map(|r| match *r {
                Row::Eq | Row::Free => -1.0,
                Row::Ineq(k) => -(1.0 + q[k]),
            })
            .collect();
        self.stats.qp_solves += 1;
        let tf = Instant::now();
        let fr = self.kkt.factor(&xdiag, &rowdiag, false);
        self.t_factor += tf.elapsed().as_secs_f64();
        self.t_lin += tl.elapsed().as_secs_f64();
        if fr == Factor::Singular {
            return None;
        }
        let rv = vec![0.0; self.d.nv];
        let dir = self.solve_reduced(&rv, &rs.c, &q, &vec![0.0; m]);
        // dir.dl is the linearised residual y = c + J d
        let alpha = self.max_step(&self.v, &dir.dv, rs.tau);
        let lin2: f64 =
            rs.c.iter()
                .zip(&dir.dl)
                .map(|(ci, yi)| ((1.0 - alpha) * ci + alpha * yi).powi(2))
                .sum();
        let pred = cn2 - lin2;
        if pred.is_nan() || pred <= 0.0 || !is_finite(&dir.dv) {
            return None;
        }
        let vt: Vec<f64> = (0..self.d.nv)
            .map(|j| self.v[j] + alpha * dir.dv[j])
            .collect();
        let xt = self.x_of(&vt);
        let (ft, gt) = self.eval_fg(&xt)?;
        let ct = self.cvec(&vt, &gt);
        let ct2: f64 = ct.iter().map(|v| v * v).sum();
        let ratio = (cn2 - ct2) / pred;
        if ratio < 1e-4 {
            return None;
        }
        let (gradt, jact) = self.eval_derivs(&xt)?;
        Some(RestoTrial {
            trial: Trial {
                v: vt,
                x: xt,
                f: ft,
                g: gt,
            },
            grad: gradt,
            jac: jact,
            c: ct,
            alpha,
            ratio,
        })
    }
}

impl IpmSolver {
    /// A solver with the given settings.
    pub fn new(settings: IpmSettings) -> Self {
        Self { settings }
    }

    /// Solves the NLP from the starting point `x0` (pushed inside the bounds).
    ///
    /// Returns an error only for a malformed problem (dimensions, NaN or crossed bounds,
    /// structure indices out of range, second-order cones); every numerical outcome is a
    /// [`Status`].
    pub fn solve<P: Nlp + ?Sized>(&self, nlp: &mut P, x0: &[f64]) -> Result<NlpSolution> {
        let t_start = Instant::now();
        let st = &self.settings;
        let d = validate(nlp, x0, st.bound_relax_factor)?;
        let m = d.m;

        // starting point: bound push (§3.6)
        let x: Vec<f64> = (0..d.n)
            .map(|j| {
                if d.lb[j] == d.ub[j] {
                    d.lb[j]
                } else {
                    push_inside(st, d.lb[j], d.ub[j], x0[j])
                }
            })
            .collect();
        if d.nx + m == 0 {
            // nothing to optimise: every variable is fixed and there are no constraints
            return Ok(all_fixed(nlp, x, m, t_start));
        }
        let kkt = match Kkt::new(&d, st.defer_constraint_pivots, st.verbose) {
            Ok(k) => k,
            Err(msg) => {
                return Ok(simple_result(Status::NumericalFailure, msg, x, m, t_start));
            }
        };
        let mut s = Solver::new(nlp, st, d, kkt, x, t_start);
        if let Err(why) = s.initialise() {
            return s.finish(Status::NumericalFailure, why.into());
        }
        s.run()
    }
}

/// The starting value of a variable with bounds [l, u] (either may be infinite) pushed inside
/// them (§3.6): by min(κ₁ max(1, |l|), κ₂ (u − l)) from each finite bound (κ₁ =
/// [`IpmSettings::bound_push`], κ₂ = [`IpmSettings::bound_frac`]; κ₁ max(1, |l|) alone for a
/// one-sided bound), the midpoint when the two pushes overlap.
fn push_inside(st: &IpmSettings, l: f64, u: f64, x: f64) -> f64 {
    let (hl, hu) = (l > f64::NEG_INFINITY, u < f64::INFINITY);
    let pl = if hu {
        (st.bound_push * l.abs().max(1.0)).min(st.bound_frac * (u - l))
    } else {
        st.bound_push * l.abs().max(1.0)
    };
    let pu = if hl {
        (st.bound_push * u.abs().max(1.0)).min(st.bound_frac * (u - l))
    } else {
        st.bound_push * u.abs().max(1.0)
    };
    let mut y = x;
    if hl && hu && l + pl > u - pu {
        return 0.5 * (l + u);
    }
    if hl {
        y = y.max(l + pl);
    }
    if hu {
        y = y.min(u - pu);
    }
    y
}

/// The result for a problem without free variables and constraints: `x` (the fixed values)
/// is optimal when its objective evaluates.
fn all_fixed<P: Nlp + ?Sized>(nlp: &mut P, x: Vec<f64>, m: usize, t_start: Instant) -> NlpSolution {
    let mut sol = simple_result(Status::Optimal, "all variables fixed".into(), x, m, t_start);
    match nlp.objective(&sol.x) {
        Ok(f) if f.is_finite() => {
            sol.objective = f;
            sol.constraint_violation = 0.0;
            sol.kkt_residual = 0.0;
            sol.complementarity = 0.0;
        }
        _ => {
            sol.status = Status::NumericalFailure;
            sol.message = "objective evaluation failed".into();
        }
    }
    sol
}

impl<'a, P: Nlp + ?Sized> Solver<'a, P> {
    /// The solver at the starting point `x` (already inside the bounds), nothing evaluated;
    /// μ = μ₀, an empty filter.
    fn new(
        nlp: &'a mut P,
        st: &'a IpmSettings,
        d: Data,
        kkt: Kkt,
        x: Vec<f64>,
        t_start: Instant,
    ) -> Self {
        let (n, m, nv) = (d.n, d.m, d.nv);
        let mut v = vec![0.0; nv];
        for (q, &j) in d.free.iter().enumerate() {
            v[q] = x[j];
        }
        let blocks: Vec<Vec<f64>> = d
            .shapes
            .iter()
            .map(|s| vec![0.0; s.vars.len().pow(2)])
            .collect();
        Solver {
            nlp,
            st,
            kkt,
            stats: SolveStats::default(),
            t_eval: 0.0,
            t_lin: 0.0,
            t_hess: 0.0,
            t_factor: 0.0,
            t_start,
            v,
            x,
            f: f64::NAN,
            g: vec![0.0; m],
            grad: vec![0.0; n],
            jac: vec![0.0; d.jac.len()],
            lam: vec![0.0; m],
            zl: vec![0.0; nv],
            zu: vec![0.0; nv],
            blocks,
            mu: st.mu_init,
            filter: Vec::new(),
            dw_last: 0.0,
            wrong_inertia_iters: 0,
            last_residual: 0.0,
            theta_max: 0.0,
            theta_min: 0.0,
            acceptable_run: 0,
            d,
        }
    }

    /// Initialisation at the starting point (§3.6): f, g, ∇f and J evaluated, the slacks
    /// s = g(x) pushed inside their bounds, the bound multipliers at
    /// [`IpmSettings::bound_mult_init`] (or central, μ₀/distance, at most 1e3), λ the warm
    /// multipliers or the least-squares estimate (36), the Hessian, and the filter's
    /// θ_max = 1e4 max(1, θ₀), θ_min = 1e-4 max(1, θ₀) (§2.3). Returns the reason of a failed
    /// evaluation.
    fn initialise(&mut self) -> std::result::Result<(), &'static str> {
        let st = self.st;
        let (n, m, nx, nv) = (self.d.n, self.d.m, self.d.nx, self.d.nv);
        let x = self.x.clone();
        let fg = self.eval_fg(&x);
        let dr = self.eval_derivs(&x);
        let (Some((f, g)), Some((grad, jac))) = (fg, dr) else {
            return Err("evaluation failed or non-finite value at the starting point");
        };
        self.f = f;
        self.g = g;
        self.grad = grad;
        self.jac = jac;
        // slacks
        for (k, &r) in self.d.slack_row.iter().enumerate() {
            self.v[nx + k] = push_inside(st, self.d.lo[nx + k], self.d.hi[nx + k], self.g[r]);
        }
        let z0 = |dist: f64| {
            if st.bound_mult_central {
                (st.mu_init / dist.max(1e-300)).min(Z_CENTRAL_MAX)
            } else {
                st.bound_mult_init
            }
        };
        for j in 0..nv {
            if self.d.has_lo(j) {
                self.zl[j] = z0(self.v[j] - self.d.lo[j]);
            }
            if self.d.has_hi(j) {
                self.zu[j] = z0(self.d.hi[j] - self.v[j]);
            }
        }
        let warm = st
            .warm_multipliers
            .as_ref()
            .filter(|w| w.constraints.len() == m && w.bounds.len() == n);
        match warm {
            Some(w) => self.warm_duals(w),
            None => self.ls_multipliers(),
        }
        if !self.eval_hessian() {
            return Err("Hessian evaluation failed at the starting point");
        }
        let theta0: f64 = self.cvec(&self.v, &self.g).iter().map(|v| v.abs()).sum();
        self.theta_max = 1e4 * theta0.max(1.0);
        self.theta_min = 1e-4 * theta0.max(1.0);
        Ok(())
    }
}

impl<P: Nlp + ?Sized> Solver<'_, P> {
    fn finish(mut self, status: Status, message: String) -> Result<NlpSolution> {
        // project x back onto the original (unrelaxed) bounds
        let mut xp = self.x.clone();
        let mut moved = false;
        for j in 0..self.d.n {
            let y = xp[j].max(self.d.lb[j]).min(self.d.ub[j]);
            if y != xp[j] {
                xp[j] = y;
                moved = true;
            }
        }
        if moved && self.f.is_finite() {
            if let Some((f, g)) = self.eval_fg(&xp) {
                self.x = xp;
                self.f = f;
                self.g = g;
            }
        }
        self.stats.time_total_s = self.t_start.elapsed().as_secs_f64();
        self.stats.time_eval_s = self.t_eval;
        self.stats.time_qp_s = self.t_lin;
        self.stats.time_hessian_s = self.t_hess;
        self.stats.time_factor_s = self.t_factor;
        self.stats.nlp_solves = 1;
        let d = &self.d;
        // multipliers in the SQP's conventions
        let mut z = vec![0.0; d.n];
        for (q, &j) in d.free.iter().enumerate() {
            z[j] = self.zu[q] - self.zl[q];
        }
        let lam: Vec<f64> = self
            .lam
            .iter()
            .zip(&d.rows)
            .map(|(l, r)| if *r == Row::Free { 0.0 } else { *l })
            .collect();
        let mut r = self.grad.clone();
        for (k, &(ri, c)) in d.jac.iter().enumerate() {
            r[c] += lam[ri] * self.jac[k];
        }
        let mut stat: f64 = 0.0;
        let mut compl: f64 = 0.0;
        for &j in &d.free {
            stat = stat.max((r[j] + z[j]).abs());
            if z[j] != 0.0 {
                let dist = if z[j] > 0.0 {
                    d.ub[j] - self.x[j]
                } else {
                    self.x[j] - d.lb[j]
                };
                compl = compl.max(z[j].abs() * if dist.is_finite() { dist.abs() } else { 1.0 });
            }
        }
        for (i, row) in d.rows.iter().enumerate() {
            if let Row::Ineq(_) = row {
                let l = lam[i];
                if l != 0.0 {
                    let dist = if l > 0.0 {
                        d.cu[i] - self.g[i]
                    } else {
                        self.g[i] - d.cl[i]
                    };
                    compl = compl.max(l.abs() * if dist.is_finite() { dist.abs() } else { 1.0 });
                }
            }
        }
        if self.st.verbose {
            eprintln!(
                "ipm end: {status:?} ({message}) after {} iterations, {:.3} s ({:.3} s evaluations, {:.3} s linear algebra, {} factorisations)",
                self.stats.iterations,
                self.stats.time_total_s,
                self.t_eval,
                self.t_lin,
                self.stats.qp_solves
            );
        }
        let viol = if d.m == 0 {
            0.0
        } else {
            violation(&self.g, &d.cl, &d.cu)
        };
        Ok(NlpSolution {
            status,
            message,
            x: self.x,
            objective: self.f,
            constraints: self.g,
            multipliers: lam,
            bound_multipliers: z,
            constraint_violation: viol,
            kkt_residual: stat,
            complementarity: compl,
            penalty: self.mu,
            stats: self.stats,
        })
    }

    /// The scaled optimality error E₀ and the unscaled violation at the iterate.
    fn optimality_and_violation(&self) -> (f64, f64) {
        let (e0, _) = self.opt_error(0.0);
        let viol = if self.d.m == 0 {
            0.0
        } else {
            violation(&self.g, &self.d.cl, &self.d.cu)
        };
        (e0, viol)
    }

    /// The termination tests at the start of an iteration: optimal (E₀ ≤ tol with the
    /// unscaled violation ≤ tol_feasibility), optimal at the acceptable level (module docs),
    /// the time budget, the iteration limit.
    fn termination(&mut self, iter: usize) -> Option<(Status, String)> {
        let (e0, viol) = self.optimality_and_violation();
        let feasible = viol <= self.st.tol_feasibility;
        if e0 <= self.st.tol && feasible {
            return Some((Status::Optimal, "KKT conditions satisfied".into()));
        }
        if e0 <= self.st.acceptable_tol && feasible {
            self.acceptable_run += 1;
        } else {
            self.acceptable_run = 0;
        }
        if self.st.acceptable_iterations > 0 && self.acceptable_run >= self.st.acceptable_iterations
        {
            return Some((
                Status::Optimal,
                format!(
                    "KKT conditions satisfied to the acceptable level (scaled KKT error {e0:.1e} \
                     ≤ {:.0e} for {} iterations; tolerance {:.0e} not reached)",
                    self.st.acceptable_tol, self.acceptable_run, self.st.tol
                ),
            ));
        }
        if self.deadline_passed() {
            return Some((Status::IterationLimit, "time budget reached".into()));
        }
        if iter >= self.st.max_iterations {
            return Some((Status::IterationLimit, "iteration limit reached".into()));
        }
        if !self.budget_taken() {
            return Some((
                Status::IterationLimit,
                super::ITERATION_BUDGET_REACHED.into(),
            ));
        }
        None
    }

    /// The barrier update (§2.1, (7)): while E_μ ≤ κ_ε μ, μ ← max(tol/10, min(κ_μ μ, μ^θ_μ))
    /// and the filter is reset.
    fn update_barrier(&mut self) {
        let mu_min = self.st.tol / 10.0;
        while self.mu > mu_min && self.opt_error(self.mu).0 <= KAPPA_EPS * self.mu {
            self.mu = mu_min.max((KAPPA_MU * self.mu).min(self.mu.powf(THETA_MU)));
            self.filter.clear();
        }
    }

    /// The right-hand side of the Newton system (11)–(13) at the iterate.
    fn newton_rhs(&self) -> NewtonRhs {
        let nv = self.d.nv;
        let sig = self.sigma();
        let floor = self.st.constraint_regularisation;
        let corr: Vec<f64> = self
            .d
            .rows
            .iter()
            .map(|r| if *r == Row::Free { 0.0 } else { floor })
            .collect();
        let gphi = self.barrier_grad();
        let jl = self.jct(&self.lam);
        let rv: Vec<f64> = (0..nv).map(|j| gphi[j] + jl[j]).collect();
        let c = self.cvec(&self.v, &self.g);
        NewtonRhs {
            sig,
            corr,
            gphi,
            rv,
            c,
        }
    }

    /// The Newton step with inertia correction (§3.1); an inaccurate solve (static pivoting on
    /// a strongly indefinite matrix, refined residual above 1e-3) is retried with a larger
    /// δ_w, at most six factorisations in all, keeping the last finite direction. None when
    /// no factorisation gives a finite direction.
    fn newton_step(&mut self, sys: &NewtonRhs) -> Option<Newton> {
        let nx = self.d.nx;
        let mut dw_min = 0.0;
        let mut newton = None;
        for _ in 0..6 {
            let Some((dw, dc)) = self.factor_newton(&sys.sig, dw_min) else {
                break;
            };
            let q: Vec<f64> = (0..self.d.slack_row.len())
                .map(|k| 1.0 / (sys.sig[nx + k] + dw))
                .collect();
            let dir = self.solve_reduced(&sys.rv, &sys.c, &q, &sys.corr);
            let ok = is_finite(&dir.dv) && is_finite(&dir.dl);
            if ok && self.last_residual <= 1e-3 {
                newton = Some(Newton { dw, dc, q, dir });
                break;
            }
            if ok {
                newton = Some(Newton { dw, dc, q, dir });
            }
            dw_min = (8.0 * dw).max(DW_INIT);
        }
        newton
    }

    /// Trial point v + α dv: f and g there, θ = ‖c‖₁ and φ_μ; None when the evaluation fails.
    fn trial_point(&mut self, dv: &[f64], alpha: f64) -> Option<(Trial, Vec<f64>, f64, f64)> {
        let vt: Vec<f64> = (0..self.d.nv).map(|j| self.v[j] + alpha * dv[j]).collect();
        let xt = self.x_of(&vt);
        let (ft, gt) = self.eval_fg(&xt)?;
        let ct = self.cvec(&vt, &gt);
        let theta_t: f64 = ct.iter().map(|v| v.abs()).sum();
        let phi_t = self.barrier(&vt, ft);
        Some((
            Trial {
                v: vt,
                x: xt,
                f: ft,
                g: gt,
            },
            ct,
            theta_t,
            phi_t,
        ))
    }

    /// The backtracking filter line search (§2.3) from α_max (fraction to the boundary, (15)),
    /// halving α down to α_min `amin` (23), at most 60 trials, with second-order corrections
    /// on the first trial when it does not reduce θ (§2.4). A tiny step (every component at
    /// the rounding level of v, the point feasible) is accepted without the filter test.
    /// Returns the accepted step, if any, and the number of trials.
    fn line_search(
        &mut self,
        sys: &NewtonRhs,
        nw: &Newton,
        lsr: &LsRef,
        amin: f64,
    ) -> (Option<Step>, usize) {
        let st = self.st;
        let nv = self.d.nv;
        let dir = &nw.dir;
        let alpha_max = self.max_step(&self.v, &dir.dv, lsr.tau);
        // tiny step: accept without line search
        let tiny = (0..nv)
            .all(|j| dir.dv[j].abs() <= 10.0 * f64::EPSILON * (1.0 + self.v[j].abs()))
            && inf_norm(&sys.c) <= st.tol_feasibility;
        let mut alpha = alpha_max;
        let mut first = true;
        let mut ls = 0usize;
        while (alpha >= amin || tiny) && ls < 60 {
            ls += 1;
            let Some((trial, ct, theta_t, phi_t)) = self.trial_point(&dir.dv, alpha) else {
                alpha *= 0.5;
                first = false;
                continue;
            };
            if let Some(ftype) = if tiny {
                Some(false)
            } else {
                self.accept(lsr, theta_t, phi_t, alpha)
            } {
                let dir = Dir {
                    dv: dir.dv.clone(),
                    dl: dir.dl.clone(),
                };
                return (
                    Some(Step {
                        trial,
                        dir,
                        alpha,
                        ftype,
                    }),
                    ls,
                );
            }
            if first && theta_t >= lsr.theta && st.max_soc > 0 {
                if let Some(step) = self.second_order_corrections(sys, nw, lsr, alpha, &ct, theta_t)
                {
                    return (Some(step), ls);
                }
            }
            first = false;
            alpha *= 0.5;
        }
        (None, ls)
    }

    /// Up to [`IpmSettings::max_soc`] second-order corrections (§2.4) of the trial step α
    /// (residual `ct`, θ = `theta_t` there): the Newton system re-solved with the constraint
    /// residual c_soc = α c + c(v + α d), then α_soc c_soc + c(v_soc), each corrected point
    /// tested by the filter for the step size α; they stop when θ falls by less than κ_soc.
    fn second_order_corrections(
        &mut self,
        sys: &NewtonRhs,
        nw: &Newton,
        lsr: &LsRef,
        alpha: f64,
        ct: &[f64],
        theta_t: f64,
    ) -> Option<Step> {
        let mut csoc: Vec<f64> = (0..sys.c.len()).map(|i| alpha * sys.c[i] + ct[i]).collect();
        let mut theta_soc_t = theta_t;
        for _ in 0..self.st.max_soc {
            self.stats.second_order_attempts += 1;
            let ds = self.solve_reduced(&sys.rv, &csoc, &nw.q, &sys.corr);
            let asoc = self.max_step(&self.v, &ds.dv, lsr.tau);
            let (trial, cs, ths, phs) = self.trial_point(&ds.dv, asoc)?;
            if let Some(ftype) = self.accept(lsr, ths, phs, alpha) {
                self.stats.second_order_corrections += 1;
                return Some(Step {
                    trial,
                    dir: ds,
                    alpha: asoc,
                    ftype,
                });
            }
            if ths > KAPPA_SOC * theta_soc_t {
                return None;
            }
            theta_soc_t = ths;
            for i in 0..csoc.len() {
                csoc[i] = asoc * csoc[i] + cs[i];
            }
        }
        None
    }

    /// The restoration phase entered from the main loop, then the Hessian at its end point.
    /// Returns the status and message that end the solve, if any.
    fn restoration(&mut self, iter: &mut usize) -> Option<(Status, String)> {
        match self.restore(iter) {
            Resto::Success => {
                if self.eval_hessian() {
                    None
                } else {
                    Some((Status::NumericalFailure, "Hessian evaluation failed".into()))
                }
            }
            Resto::Infeasible(msg) => Some((Status::Infeasible, msg)),
            Resto::Stop(status, msg) => Some((status, msg)),
        }
    }

    /// The bound-multiplier step (§2.1, (13)) with its own fraction-to-the-boundary step size
    /// α_z (15), and λ ← λ + α dλ. Returns α_z.
    fn dual_step(&mut self, dir: &Dir, alpha: f64, tau: f64) -> f64 {
        let nv = self.d.nv;
        let (dzl, dzu) = self.dz(&dir.dv);
        let mut az: f64 = 1.0;
        for j in 0..nv {
            if dzl[j] < 0.0 && self.d.has_lo(j) {
                az = az.min(-tau * self.zl[j] / dzl[j]);
            }
            if dzu[j] < 0.0 && self.d.has_hi(j) {
                az = az.min(-tau * self.zu[j] / dzu[j]);
            }
        }
        for j in 0..nv {
            if self.d.has_lo(j) {
                self.zl[j] += az * dzl[j];
            }
            if self.d.has_hi(j) {
                self.zu[j] += az * dzu[j];
            }
        }
        for i in 0..self.lam.len() {
            self.lam[i] += alpha * dir.dl[i];
        }
        az
    }

    /// For the verbose log: the largest component of the step dv and the one that blocks its
    /// fraction-to-the-boundary step.
    fn step_info(&self, dv: &[f64], tau: f64) -> String {
        let big = (0..self.d.nv)
            .max_by(|&a, &b| dv[a].abs().total_cmp(&dv[b].abs()))
            .map(|j| self.describe_v(j))
            .unwrap_or_default();
        let blk = self
            .blocking(&self.v, dv, tau)
            .map(|j| self.describe_v(j))
            .unwrap_or_default();
        format!(" | max |d|: {big} | blocks: {blk}")
    }

    /// The main loop (module documentation): termination tests, barrier update, Newton step,
    /// filter line search, restoration when the factorisation or the line search fails, and
    /// the primal-dual step with the Hessian at the new point.
    fn run(mut self) -> Result<NlpSolution> {
        let st = self.st;
        let nv = self.d.nv;
        let mut iter = 0usize;
        let mut fact_failures = 0usize;
        let mut feasible_restos = 0usize;
        loop {
            self.stats.iterations = iter;
            if let Some((status, message)) = self.termination(iter) {
                return self.finish(status, message);
            }
            // barrier update (§2.1)
            self.update_barrier();
            let tau = TAU_MIN.max(1.0 - self.mu);
            iter += 1;

            let sys = self.newton_rhs();
            let Some(nw) = self.newton_step(&sys) else {
                fact_failures += 1;
                if fact_failures >= 3 {
                    return self.finish(
                        Status::NumericalFailure,
                        "KKT factorisation failed repeatedly (inertia correction)".into(),
                    );
                }
                match self.restoration(&mut iter) {
                    Some((status, message)) => return self.finish(status, message),
                    None => continue,
                }
            };
            fact_failures = 0;
            let theta: f64 = sys.c.iter().map(|v| v.abs()).sum();
            let phi = self.barrier(&self.v, self.f);
            let gd: f64 = (0..nv).map(|j| sys.gphi[j] * nw.dir.dv[j]).sum();
            let lsr = LsRef {
                theta,
                phi,
                gd,
                theta_min: self.theta_min,
                theta_max: self.theta_max,
                tau,
            };
            let amin = self.alpha_min(&lsr);
            // backtracking line search with second-order corrections
            let (chosen, ls) = self.line_search(&sys, &nw, &lsr, amin);
            // derivatives at the accepted point
            let accepted = match chosen {
                Some(step) => self.eval_derivs(&step.trial.x).map(|dr| (step, dr)),
                None => None,
            };
            let Some((step, (gradt, jact))) = accepted else {
                if st.verbose {
                    eprintln!(
                        "ipm {iter:4} line search failed (α_min {amin:.2e}, θ {theta:.2e}): restoration"
                    );
                }
                if inf_norm(&sys.c) <= st.tol_feasibility {
                    feasible_restos += 1;
                    if feasible_restos > 3 {
                        return self.finish(
                            Status::NumericalFailure,
                            "line search failed repeatedly at a feasible point".into(),
                        );
                    }
                }
                match self.restoration(&mut iter) {
                    Some((status, message)) => return self.finish(status, message),
                    None => continue,
                }
            };
            feasible_restos = 0;
            if !step.ftype {
                self.augment_filter(theta, phi);
            }
            // dual steps
            let a = step.alpha;
            let az = self.dual_step(&step.dir, a, tau);
            let dnorm = inf_norm(&step.dir.dv);
            let why = if st.verbose {
                self.step_info(&step.dir.dv, tau)
            } else {
                String::new()
            };
            self.v = step.trial.v;
            self.x = step.trial.x;
            self.f = step.trial.f;
            self.g = step.trial.g;
            self.grad = gradt;
            self.jac = jact;
            self.safeguard_z();
            self.stats.accepted_steps += 1;
            if st.verbose {
                let (_, dual) = self.opt_error(self.mu);
                let cn = inf_norm(&self.cvec(&self.v, &self.g));
                eprintln!(
                    "ipm {iter:4} f {:+.8e} inf_pr {cn:.2e} inf_du {dual:.2e} lg(mu) {:5.2} |d| {dnorm:.2e} δw {:.1e} δc {:.1e} α_pr {a:.2e} α_du {az:.2e} ls {ls}{}{why}",
                    self.f,
                    self.mu.log10(),
                    nw.dw,
                    nw.dc,
                    if step.ftype { " f" } else { " h" }
                );
            }
            if !self.eval_hessian() && self.st.verbose {
                eprintln!("ipm {iter:4} Hessian evaluation failed, previous Hessian kept");
            }
        }
    }
}

/// A result without iterations (failure before the first evaluation).
fn simple_result(
    status: Status,
    message: String,
    x: Vec<f64>,
    m: usize,
    t_start: Instant,
) -> NlpSolution {
    let n = x.len();
    NlpSolution {
        status,
        message,
        x,
        objective: f64::NAN,
        constraints: vec![f64::NAN; m],
        multipliers: vec![0.0; m],
        bound_multipliers: vec![0.0; n],
        constraint_violation: f64::NAN,
        kkt_residual: f64::NAN,
        complementarity: f64::NAN,
        penalty: f64::NAN,
        stats: SolveStats {
            time_total_s: t_start.elapsed().as_secs_f64(),
            ..SolveStats::default()
        },
    }
}

/// Checks the problem's dimensions, bounds and structures and builds the layout.
fn validate<P: Nlp + ?Sized>(nlp: &P, x0: &[f64], relax: f64) -> Result<Data> {
    let super::problem::CheckedProblem {
        n,
        m,
        lb,
        ub,
        cl,
        cu,
        jac,
        shapes,
    } = super::problem::check_problem(nlp, x0)?;
    if !nlp.soc_constraints().is_empty() {
        return Err(NlpError::Unsupported(
            "the interior-point solver does not handle second-order cone constraints; use the SQP"
                .into(),
        ));
    }
    let mut free = Vec::new();
    let mut pos = vec![NONE; n];
    for j in 0..n {
        if lb[j] != ub[j] {
            pos[j] = free.len();
            free.push(j);
        }
    }
    let nx = free.len();
    let mut rows = Vec::with_capacity(m);
    let mut slack_row = Vec::new();
    for i in 0..m {
        rows.push(if cl[i] == cu[i] {
            Row::Eq
        } else if cl[i] == f64::NEG_INFINITY && cu[i] == f64::INFINITY {
            Row::Free
        } else {
            slack_row.push(i);
            Row::Ineq(slack_row.len() - 1)
        });
    }
    let nv = nx + slack_row.len();
    let rl = |l: f64| l - relax * l.abs().max(1.0);
    let ru = |u: f64| u + relax * u.abs().max(1.0);
    let mut lo: Vec<f64> = free.iter().map(|&j| rl(lb[j])).collect();
    let mut hi: Vec<f64> = free.iter().map(|&j| ru(ub[j])).collect();
    for &r in &slack_row {
        lo.push(rl(cl[r]));
        hi.push(ru(cu[r]));
    }
    Ok(Data {
        n,
        m,
        lb,
        ub,
        cl,
        cu,
        jac,
        shapes,
        free,
        pos,
        rows,
        slack_row,
        nx,
        nv,
        lo,
        hi,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::hs;
    use crate::nlp::problem::{EvalError, SocConstraint};

    fn solve_default<P: Nlp>(p: &mut P, x0: &[f64]) -> NlpSolution {
        IpmSolver::default().solve(p, x0).unwrap()
    }

    /// Every Hock–Schittkowski reference problem (published optima, Hock & Schittkowski 1981)
    /// and the two elastic-mode problems of [`hs`] reach their optimum with the tolerances of
    /// the SQP validation (tests/val_nlp.rs): |f − f*| ≤ 1e-6·max(1, |f*|), ‖x − x*‖∞ ≤ 1e-4,
    /// violation ≤ 1e-6, status optimal.
    #[test]
    fn hock_schittkowski_optima() {
        let mut problems = hs::reference_problems();
        problems.push(hs::inconsistent_linearisation());
        problems.push(hs::inconsistent_trust_region());
        for mut p in problems {
            let x0 = p.start.clone();
            let sol = solve_default(&mut p, &x0);
            eprintln!(
                "{}: {} f={:.9} viol={:.1e} kkt={:.1e} compl={:.1e} it={} fact={}",
                p.name,
                sol.status,
                sol.objective,
                sol.constraint_violation,
                sol.kkt_residual,
                sol.complementarity,
                sol.stats.iterations,
                sol.stats.qp_solves
            );
            assert_eq!(sol.status, Status::Optimal, "{}: {}", p.name, sol.message);
            let fs = p.optimal_objective;
            assert!(
                (sol.objective - fs).abs() <= 1e-6 * fs.abs().max(1.0),
                "{}: f = {} vs {fs}",
                p.name,
                sol.objective
            );
            if let Some(xs) = &p.optimal_point {
                for (a, b) in sol.x.iter().zip(xs) {
                    assert!(
                        (a - b).abs() <= 1e-4,
                        "{}: x = {:?} vs {xs:?}",
                        p.name,
                        sol.x
                    );
                }
            }
            assert!(sol.constraint_violation <= 1e-6);
            assert!(
                sol.kkt_residual <= 1e-5,
                "{}: kkt {}",
                p.name,
                sol.kkt_residual
            );
        }
    }

    /// min −(x₁² + x₂²) s.t. x₁ + x₂ = 1, 0 ≤ x ≤ 1 (concave objective, exact Hessian −2I in
    /// one block): from (0.6, 0.4) the reduced Hessian is negative, the inertia correction must
    /// act, and the solve ends at the vertex (1, 0) with f* = −1 (tolerance 1e-6).
    struct Concave;

    impl Nlp for Concave {
        fn num_variables(&self) -> usize {
            2
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower.copy_from_slice(&[0.0, 0.0]);
            upper.copy_from_slice(&[1.0, 1.0]);
        }
        fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = 1.0;
            upper[0] = 1.0;
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1)]
        }
        fn hessian_structure(&self) -> Vec<HessianBlockShape> {
            vec![
                HessianBlockShape {
                    vars: vec![0],
                    convex: false,
                },
                HessianBlockShape {
                    vars: vec![1, 0],
                    convex: false,
                },
            ]
        }
        fn objective(&mut self, x: &[f64]) -> std::result::Result<f64, EvalError> {
            Ok(-(x[0] * x[0] + x[1] * x[1]))
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> std::result::Result<(), EvalError> {
            g[0] = x[0] + x[1];
            Ok(())
        }
        fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> std::result::Result<(), EvalError> {
            grad[0] = -2.0 * x[0];
            grad[1] = -2.0 * x[1];
            Ok(())
        }
        fn jacobian(&mut self, _x: &[f64], v: &mut [f64]) -> std::result::Result<(), EvalError> {
            v.copy_from_slice(&[1.0, 1.0]);
            Ok(())
        }
        fn hessian(
            &mut self,
            _x: &[f64],
            sigma: f64,
            _lambda: &[f64],
            blocks: &mut [Vec<f64>],
        ) -> std::result::Result<(), EvalError> {
            // −2 on x₁ split over the two blocks (they are summed), −2 on x₂
            blocks[0][0] = -sigma;
            blocks[1].copy_from_slice(&[-2.0 * sigma, 0.0, 0.0, -sigma]);
            Ok(())
        }
    }

    #[test]
    fn nonconvex_needs_inertia_correction() {
        let sol = solve_default(&mut Concave, &[0.6, 0.4]);
        eprintln!(
            "concave: {} x={:?} f={} it={} corrections={} λ={:?} z={:?}",
            sol.status,
            sol.x,
            sol.objective,
            sol.stats.iterations,
            sol.stats.penalty_resolves,
            sol.multipliers,
            sol.bound_multipliers
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!((sol.objective + 1.0).abs() < 1e-6);
        assert!((sol.x[0] - 1.0).abs() < 1e-6 && sol.x[1].abs() < 1e-6);
        assert!(sol.stats.penalty_resolves > 0, "no inertia correction");
        // KKT at (1, 0): −2 + λ + z₁ = 0, 0 + λ + z₂ = 0 with z₂ < 0 (lower bound active) and
        // z₁ ≥ 0 free to be anything on the upper bound: z₁ − z₂ = 2.
        assert!(sol.bound_multipliers[1] < 0.0);
        assert!(sol.kkt_residual < 1e-5);
    }

    /// The disc x² + y² ≤ 1 and the half-plane x + y ≥ 3 do not intersect: status
    /// infeasible with a violation > 0.1 (the ∞-norm distance is ≥ (3 − √2)/2 ≈ 0.79 in one
    /// of the two rows), reached quickly.
    #[test]
    fn infeasible_detected() {
        let mut p = hs::infeasible_disc();
        let x0 = p.start.clone();
        let sol = solve_default(&mut p, &x0);
        eprintln!(
            "infeasible: {} ({}) viol={} it={}",
            sol.status, sol.message, sol.constraint_violation, sol.stats.iterations
        );
        assert_eq!(sol.status, Status::Infeasible);
        assert!(sol.constraint_violation > 0.1);
        assert!(sol.stats.iterations < 100);
    }

    /// min ½(x − 1)² on [−10, 10] whose gradient carries ±5e-7 of alternating noise (the
    /// round-off floor of a finite-difference derivative): E₀ cannot fall below 1e-9 but stays
    /// below 1e-6. With the acceptable level (1e-6 for 15 iterations) the solve ends optimal
    /// at x = 1 ± 1e-6 with the message saying so; without it, at the iteration limit.
    struct NoisyGradient {
        calls: usize,
    }

    impl Nlp for NoisyGradient {
        fn num_variables(&self) -> usize {
            1
        }
        fn num_constraints(&self) -> usize {
            0
        }
        fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = -10.0;
            upper[0] = 10.0;
        }
        fn constraint_bounds(&self, _lower: &mut [f64], _upper: &mut [f64]) {}
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            Vec::new()
        }
        fn objective(&mut self, x: &[f64]) -> std::result::Result<f64, EvalError> {
            Ok(0.5 * (x[0] - 1.0).powi(2))
        }
        fn constraints(
            &mut self,
            _x: &[f64],
            _g: &mut [f64],
        ) -> std::result::Result<(), EvalError> {
            Ok(())
        }
        fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> std::result::Result<(), EvalError> {
            self.calls += 1;
            let noise = if self.calls.is_multiple_of(2) {
                5e-7
            } else {
                -5e-7
            };
            grad[0] = x[0] - 1.0 + noise;
            Ok(())
        }
        fn jacobian(&mut self, _x: &[f64], _v: &mut [f64]) -> std::result::Result<(), EvalError> {
            Ok(())
        }
        fn hessian(
            &mut self,
            _x: &[f64],
            sigma: f64,
            _lambda: &[f64],
            blocks: &mut [Vec<f64>],
        ) -> std::result::Result<(), EvalError> {
            blocks[0][0] = sigma;
            Ok(())
        }
    }

    #[test]
    fn a_tolerance_below_the_noise_floor_ends_at_the_acceptable_level() {
        let strict = IpmSettings {
            tol: 1e-9,
            max_iterations: 100,
            ..IpmSettings::default()
        };
        let sol = IpmSolver::new(strict.clone())
            .solve(&mut NoisyGradient { calls: 0 }, &[5.0])
            .unwrap();
        eprintln!(
            "acceptable: {} ({}) x={:?} it={}",
            sol.status, sol.message, sol.x, sol.stats.iterations
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!(sol.message.contains("acceptable level"), "{}", sol.message);
        assert!((sol.x[0] - 1.0).abs() < 1e-6, "x = {}", sol.x[0]);
        assert!(
            sol.stats.iterations < 50,
            "{} iterations",
            sol.stats.iterations
        );
        let never = IpmSettings {
            acceptable_iterations: 0,
            ..strict
        };
        let sol = IpmSolver::new(never)
            .solve(&mut NoisyGradient { calls: 0 }, &[5.0])
            .unwrap();
        assert_eq!(sol.status, Status::IterationLimit, "{}", sol.message);
    }

    /// A deadline in the past stops the solve at once with "time budget reached".
    #[test]
    fn deadline_stops() {
        let mut p = hs::hs071();
        let x0 = p.start.clone();
        let settings = IpmSettings {
            deadline: Some(Instant::now()),
            ..IpmSettings::default()
        };
        let sol = IpmSolver::new(settings).solve(&mut p, &x0).unwrap();
        assert_eq!(sol.status, Status::IterationLimit);
        assert_eq!(sol.message, "time budget reached");
        let settings = IpmSettings {
            max_iterations: 2,
            ..IpmSettings::default()
        };
        let sol = IpmSolver::new(settings).solve(&mut p, &x0).unwrap();
        assert_eq!(sol.status, Status::IterationLimit);
        assert_eq!(sol.stats.iterations, 2);
    }

    /// A shared iteration budget stops the solve that finds it empty, and every later solve that
    /// shares it at once; a budget that suffices changes nothing (HS071 converges to the same
    /// point in the same number of iterations).
    #[test]
    fn iteration_budget_is_shared_and_stops() {
        let mut p = hs::hs071();
        let x0 = p.start.clone();
        let free = IpmSolver::new(IpmSettings::default())
            .solve(&mut p, &x0)
            .unwrap();
        assert_eq!(free.status, Status::Optimal);
        assert!(free.stats.iterations > 3, "{}", free.stats.iterations);
        let ample = super::super::IterationBudget::new(1000);
        let with = IpmSolver::new(IpmSettings {
            iteration_budget: Some(ample.clone()),
            ..IpmSettings::default()
        })
        .solve(&mut p, &x0)
        .unwrap();
        assert_eq!(with.status, Status::Optimal);
        assert_eq!(with.stats.iterations, free.stats.iterations);
        assert_eq!(with.x, free.x);
        assert!(ample.remaining() < 1000 && !ample.spent());
        let budget = super::super::IterationBudget::new(3);
        let settings = IpmSettings {
            iteration_budget: Some(budget.clone()),
            ..IpmSettings::default()
        };
        let sol = IpmSolver::new(settings.clone()).solve(&mut p, &x0).unwrap();
        assert_eq!(sol.status, Status::IterationLimit);
        assert_eq!(sol.message, super::super::ITERATION_BUDGET_REACHED);
        assert_eq!(sol.stats.iterations, 3);
        assert!(budget.spent());
        let again = IpmSolver::new(settings).solve(&mut p, &x0).unwrap();
        assert_eq!(again.status, Status::IterationLimit);
        assert_eq!(again.stats.iterations, 0);
    }

    /// Evaluation failures at trial points are backtracked (x* = 1.9 within 1e-6); a failure at
    /// the starting point gives numerical_failure.
    #[test]
    fn evaluation_failures() {
        let mut p = hs::failing_region();
        let sol = solve_default(&mut p, &[0.0]);
        eprintln!(
            "failing: {} x={:?} it={}",
            sol.status, sol.x, sol.stats.iterations
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!((sol.x[0] - 1.9).abs() < 1e-6);
        // λ > 0 at the active upper bound x² ≤ 3.61: −1 + λ·2x = 0 → λ = 1/3.8
        assert!((sol.multipliers[0] - 1.0 / 3.8).abs() < 1e-5);
        let sol = solve_default(&mut p, &[3.0]);
        assert_eq!(sol.status, Status::NumericalFailure);
    }

    /// Second-order cones are rejected with an error naming the reason.
    #[test]
    fn soc_rejected() {
        struct WithCone(hs::DenseProblem);
        impl Nlp for WithCone {
            fn num_variables(&self) -> usize {
                self.0.num_variables()
            }
            fn num_constraints(&self) -> usize {
                self.0.num_constraints()
            }
            fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
                self.0.variable_bounds(l, u)
            }
            fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
                self.0.constraint_bounds(l, u)
            }
            fn jacobian_structure(&self) -> Vec<(usize, usize)> {
                self.0.jacobian_structure()
            }
            fn soc_constraints(&self) -> Vec<SocConstraint> {
                vec![SocConstraint {
                    vars: vec![0, 1],
                    factor: vec![1.0, 1.0],
                    offset: vec![0.0, 0.0],
                    radius: 1.0,
                }]
            }
            fn objective(&mut self, x: &[f64]) -> std::result::Result<f64, EvalError> {
                self.0.objective(x)
            }
            fn constraints(
                &mut self,
                x: &[f64],
                g: &mut [f64],
            ) -> std::result::Result<(), EvalError> {
                self.0.constraints(x, g)
            }
            fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> std::result::Result<(), EvalError> {
                self.0.gradient(x, g)
            }
            fn jacobian(&mut self, x: &[f64], v: &mut [f64]) -> std::result::Result<(), EvalError> {
                self.0.jacobian(x, v)
            }
        }
        let mut p = WithCone(hs::hs071());
        let x0 = p.0.start.clone();
        let err = IpmSolver::default().solve(&mut p, &x0).unwrap_err();
        assert!(matches!(err, NlpError::Unsupported(_)), "{err}");
    }
}
