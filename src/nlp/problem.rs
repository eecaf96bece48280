//! The generic sparse nonlinear program solved by [`crate::nlp::SqpSolver`].
//!
//! ```text
//!   minimise   f(x)
//!   subject to cl ≤ g(x) ≤ cu        (cl_i = cu_i: equality)
//!              lb ≤ x ≤ ub           (lb_j = ub_j: fixed variable, removed from the subproblems)
//!              ‖a ⊙ x_S + c‖₂ ≤ r    (optional second-order cones on variable blocks)
//! ```
//!
//! The problem is expected to be scaled by its author: variables of order one, the objective of
//! order one, each constraint divided by a scale such that the solver's uniform feasibility
//! tolerance corresponds to the physical tolerance wanted for it.

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use std::fmt;

use super::NlpError;

/// Failure of a user evaluation (dynamics out of their domain, table look-up out of range, …).
///
/// The solver treats it like a non-finite value: a trial point that fails is rejected and the
/// trust region shrunk; a failure at the starting point ends the solve with
/// [`crate::nlp::Status::NumericalFailure`].
#[derive(Debug, Clone, PartialEq)]
pub struct EvalError {
    /// What went wrong, for the solve report.
    pub message: String,
}

impl EvalError {
    /// An evaluation error with a message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "evaluation failed: {}", self.message)
    }
}

impl std::error::Error for EvalError {}

/// A dense symmetric block of the Hessian of the Lagrangian over a list of variables.
///
/// The Hessian of the Lagrangian is the sum of all blocks (blocks may share variables).
/// Blocks that are not `convex` are made positive semi-definite by the solver by clipping their
/// eigenvalues; `convex` blocks (e.g. a quadratic regulariser) are used as given.
#[derive(Debug, Clone, PartialEq)]
pub struct HessianBlockShape {
    /// Variable indices of the block (its rows and columns, in this order).
    pub vars: Vec<usize>,
    /// True if the block is known to be positive semi-definite for every x and multiplier.
    pub convex: bool,
}

/// A second-order cone constraint ‖a ⊙ x_S + c‖₂ ≤ r on a block S of variables.
///
/// It is kept exactly (not linearised, not relaxed) in every subproblem; the starting point is
/// projected onto it.
#[derive(Debug, Clone, PartialEq)]
pub struct SocConstraint {
    /// Variable indices S.
    pub vars: Vec<usize>,
    /// Per-variable factor a (same length as `vars`).
    pub factor: Vec<f64>,
    /// Per-variable offset c (same length as `vars`).
    pub offset: Vec<f64>,
    /// Radius r > 0.
    pub radius: f64,
}

/// A sparse nonlinear program: the interface between a problem (e.g. a transcribed optimal
/// control problem) and the solver.
///
/// All vectors are in the problem's own (scaled) variables. Evaluations may fail by returning
/// [`EvalError`]; non-finite values are detected by the solver and treated the same way.
pub trait Nlp {
    /// Number of variables n.
    fn num_variables(&self) -> usize;
    /// Number of constraints m.
    fn num_constraints(&self) -> usize;
    /// Writes the variable bounds (±∞ allowed) into `lower` and `upper` (length n).
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Writes the constraint bounds (±∞ allowed) into `lower` and `upper` (length m).
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// The fixed sparsity pattern of the constraint Jacobian as (row, column) pairs; the values
    /// written by [`Nlp::jacobian`] follow this order. Duplicates are summed.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// The block structure of the Hessian of the Lagrangian. Default: one dense non-convex
    /// block over all variables (suitable for small problems only).
    fn hessian_structure(&self) -> Vec<HessianBlockShape> {
        vec![HessianBlockShape {
            vars: (0..self.num_variables()).collect(),
            convex: false,
        }]
    }
    /// Second-order cone constraints on variable blocks. Default: none.
    fn soc_constraints(&self) -> Vec<SocConstraint> {
        Vec::new()
    }
    /// What variable `j` is, for diagnostics. Default: `x[j]`.
    fn describe_variable(&self, j: usize) -> String {
        format!("x[{j}]")
    }
    /// What constraint row `i` is, for diagnostics. Default: `g[i]`.
    fn describe_constraint(&self, i: usize) -> String {
        format!("g[{i}]")
    }
    /// Objective value f(x).
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError>;
    /// Constraint values g(x) (length m).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError>;
    /// Objective gradient ∇f(x) (length n).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError>;
    /// Jacobian values in the order of [`Nlp::jacobian_structure`].
    fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError>;
    /// Hessian of the Lagrangian σ∇²f + Σ λ_i ∇²g_i, block by block in the order of
    /// [`Nlp::hessian_structure`]; each block is dense, row-major, k×k for k variables.
    ///
    /// Default: forward finite differences of σ∇f + Jᵀλ over the single dense block of the
    /// default [`Nlp::hessian_structure`] (only valid together with that default).
    fn hessian(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        blocks: &mut [Vec<f64>],
    ) -> Result<(), EvalError> {
        let n = self.num_variables();
        let structure = self.jacobian_structure();
        let mut xp = x.to_vec();
        let mut grad = vec![0.0; n];
        let mut jac = vec![0.0; structure.len()];
        let mut base = vec![0.0; n];
        lagrangian_gradient(
            self, x, sigma, lambda, &structure, &mut grad, &mut jac, &mut base,
        )?;
        let block = &mut blocks[0];
        let mut col = vec![0.0; n];
        for j in 0..n {
            let step = 1e-7 * x[j].abs().max(1.0);
            xp[j] = x[j] + step;
            lagrangian_gradient(
                self, &xp, sigma, lambda, &structure, &mut grad, &mut jac, &mut col,
            )?;
            xp[j] = x[j];
            for i in 0..n {
                block[i * n + j] = (col[i] - base[i]) / step;
            }
        }
        for i in 0..n {
            for j in 0..i {
                let s = 0.5 * (block[i * n + j] + block[j * n + i]);
                block[i * n + j] = s;
                block[j * n + i] = s;
            }
        }
        Ok(())
    }
}

/// σ∇f + Jᵀλ, used by the default finite-difference Hessian.
#[allow(clippy::too_many_arguments)]
fn lagrangian_gradient<P: Nlp + ?Sized>(
    p: &mut P,
    x: &[f64],
    sigma: f64,
    lambda: &[f64],
    structure: &[(usize, usize)],
    grad: &mut [f64],
    jac: &mut [f64],
    out: &mut [f64],
) -> Result<(), EvalError> {
    p.gradient(x, grad)?;
    p.jacobian(x, jac)?;
    for (o, g) in out.iter_mut().zip(grad.iter()) {
        *o = sigma * g;
    }
    for (&(r, c), v) in structure.iter().zip(jac.iter()) {
        out[c] += lambda[r] * v;
    }
    Ok(())
}

/// The data of a problem read through [`Nlp`] and checked, shared by the solvers.
#[derive(Debug, Clone)]
pub(crate) struct CheckedProblem {
    pub n: usize,
    pub m: usize,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    pub cl: Vec<f64>,
    pub cu: Vec<f64>,
    pub jac: Vec<(usize, usize)>,
    pub shapes: Vec<HessianBlockShape>,
}

/// Reads the dimensions, bounds and structures of `nlp` and checks them against `x0`: the
/// starting point has length n and is finite; every bound pair is ordered, not NaN and not
/// infinite on the wrong side; the Jacobian and Hessian structures stay inside the problem.
pub(crate) fn check_problem<P: Nlp + ?Sized>(nlp: &P, x0: &[f64]) -> super::Result<CheckedProblem> {
    let n = nlp.num_variables();
    let m = nlp.num_constraints();
    if x0.len() != n {
        return Err(NlpError::Dimension {
            what: "starting point",
            expected: n,
            got: x0.len(),
        });
    }
    if let Some(j) = x0.iter().position(|v| !v.is_finite()) {
        return Err(NlpError::NonFinite {
            what: "starting point",
            index: j,
        });
    }
    let mut lb = vec![0.0; n];
    let mut ub = vec![0.0; n];
    nlp.variable_bounds(&mut lb, &mut ub);
    let mut cl = vec![0.0; m];
    let mut cu = vec![0.0; m];
    nlp.constraint_bounds(&mut cl, &mut cu);
    let bad = |l: f64, u: f64| {
        l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY
    };
    for (what, lo, hi) in [("variable", &lb, &ub), ("constraint", &cl, &cu)] {
        if let Some(i) = (0..lo.len()).find(|&i| bad(lo[i], hi[i])) {
            return Err(NlpError::Bounds {
                what,
                index: i,
                lower: lo[i],
                upper: hi[i],
            });
        }
    }
    let jac = nlp.jacobian_structure();
    if let Some(&(r, c)) = jac.iter().find(|&&(r, c)| r >= m || c >= n) {
        return Err(NlpError::Structure {
            what: "Jacobian",
            row: r,
            col: c,
        });
    }
    let shapes = nlp.hessian_structure();
    for s in &shapes {
        if let Some(&v) = s.vars.iter().find(|&&v| v >= n) {
            return Err(NlpError::Structure {
                what: "Hessian block",
                row: v,
                col: v,
            });
        }
    }
    Ok(CheckedProblem {
        n,
        m,
        lb,
        ub,
        cl,
        cu,
        jac,
        shapes,
    })
}
