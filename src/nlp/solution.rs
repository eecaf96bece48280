//! Result of an NLP solve: status, point, multipliers and statistics.

use std::fmt;

/// Outcome of a solve. Every solve ends with one of these; none is an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The scaled KKT conditions hold within tolerance with zero constraint violation left
    /// (for the interior-point method: or within its acceptable level for a run of
    /// iterations, which the solution's message states; [`crate::nlp::IpmSettings`]).
    Optimal,
    /// The constraint violation cannot be reduced further (a stationary point of the ℓ1
    /// violation with the violation above tolerance): locally infeasible.
    Infeasible,
    /// The iteration limit was reached first.
    IterationLimit,
    /// Evaluation failures, non-finite values, subproblem failures or a collapsed trust
    /// region prevented progress.
    NumericalFailure,
}

impl Status {
    /// Lower-case name (`optimal`, `infeasible`, `iteration_limit`, `numerical_failure`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Infeasible => "infeasible",
            Status::IterationLimit => "iteration_limit",
            Status::NumericalFailure => "numerical_failure",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Counters and timings of a solve.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolveStats {
    /// SQP iterations (trial steps).
    pub iterations: usize,
    /// Subproblems solved by clarabel (including penalty re-solves and corrections).
    pub qp_solves: usize,
    /// Total clarabel interior-point iterations.
    pub qp_iterations: usize,
    /// Subproblems whose elastic slacks were active (linearisation inconsistent).
    pub elastic_subproblems: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Subproblems re-solved with a raised penalty (steering).
    pub penalty_resolves: usize,
    /// Second-order corrections tried.
    pub second_order_attempts: usize,
    /// Accepted second-order corrections.
    pub second_order_corrections: usize,
    /// Wall time of the solve, seconds.
    pub time_total_s: f64,
    /// Wall time in clarabel (setup, updates and solves), seconds.
    pub time_qp_s: f64,
    /// Wall time in problem evaluations (values, derivatives, Hessian), seconds.
    pub time_eval_s: f64,
    /// Of `time_eval_s`: the Hessian of the Lagrangian, seconds (interior point only).
    pub time_hessian_s: f64,
    /// Of `time_qp_s`: the numeric factorisations of the KKT matrix (assembly, equilibration,
    /// LDLᵀ), seconds (interior point only).
    pub time_factor_s: f64,
    /// Wall time in the restoration phase (its evaluations and linear algebra included),
    /// seconds (interior point only).
    pub time_restoration_s: f64,
    /// NLP solves these statistics add up (1 for one solve).
    pub nlp_solves: usize,
}

impl SolveStats {
    /// Adds the counters and timings of `other` (the statistics of several solves).
    pub fn add(&mut self, other: &SolveStats) {
        self.iterations += other.iterations;
        self.qp_solves += other.qp_solves;
        self.qp_iterations += other.qp_iterations;
        self.elastic_subproblems += other.elastic_subproblems;
        self.accepted_steps += other.accepted_steps;
        self.penalty_resolves += other.penalty_resolves;
        self.second_order_attempts += other.second_order_attempts;
        self.second_order_corrections += other.second_order_corrections;
        self.time_total_s += other.time_total_s;
        self.time_qp_s += other.time_qp_s;
        self.time_eval_s += other.time_eval_s;
        self.time_hessian_s += other.time_hessian_s;
        self.time_factor_s += other.time_factor_s;
        self.time_restoration_s += other.time_restoration_s;
        self.nlp_solves += other.nlp_solves;
    }
}

/// The multipliers of a solution of an NLP with the same layout (variables and constraint
/// rows), to start a solve from ([`crate::nlp::IpmSettings::warm_multipliers`]): a
/// primal-dual warm start. Conventions of [`NlpSolution`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WarmMultipliers {
    /// Constraint multipliers λ (length m).
    pub constraints: Vec<f64>,
    /// Bound multipliers z = z_u − z_l (length n).
    pub bounds: Vec<f64>,
    /// The barrier parameter μ the multipliers belong to (the solve's final one; 0 when not
    /// known).
    #[serde(default)]
    pub barrier: f64,
}

impl WarmMultipliers {
    /// The multipliers of a solution.
    pub fn of(sol: &NlpSolution) -> Self {
        Self {
            constraints: sol.multipliers.clone(),
            bounds: sol.bound_multipliers.clone(),
            barrier: if sol.penalty.is_finite() && sol.penalty > 0.0 {
                sol.penalty
            } else {
                0.0
            },
        }
    }
}

/// Result of [`crate::nlp::SqpSolver::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct NlpSolution {
    /// Final status.
    pub status: Status,
    /// Human-readable reason for the status.
    pub message: String,
    /// Final point (scaled variables).
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Constraint values g(x).
    pub constraints: Vec<f64>,
    /// Constraint multipliers λ (L = f + λᵀg; λ_i > 0 at an active upper bound, < 0 at an
    /// active lower bound), from clarabel's duals of the last subproblem.
    pub multipliers: Vec<f64>,
    /// Bound multipliers z (z_j > 0 at an active upper bound, < 0 at a lower one).
    pub bound_multipliers: Vec<f64>,
    /// Final scaled constraint violation, ∞-norm.
    pub constraint_violation: f64,
    /// Final scaled stationarity residual ‖∇f + Jᵀλ + z‖∞.
    pub kkt_residual: f64,
    /// Final complementarity residual.
    pub complementarity: f64,
    /// Final ℓ1 penalty parameter.
    pub penalty: f64,
    /// Counters and timings.
    pub stats: SolveStats,
}
