//! Settings of the SQP solver, with documented defaults.

/// How non-convex Hessian blocks are made positive semi-definite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Convexification {
    /// Eigenvalues below the floor are raised to it (the negative curvature is dropped).
    Clip,
    /// Eigenvalues are replaced by their absolute value, then floored.
    Mirror,
}

/// Which NLP solver [`crate::ocp::solve`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NlpMethod {
    /// The trust-region Sℓ1QP ([`crate::nlp::SqpSolver`]).
    #[default]
    Sqp,
    /// The interior-point filter line-search method ([`crate::nlp::IpmSolver`]); it takes
    /// `max_iterations`, `tol_optimality` (as its scaled KKT tolerance), `tol_feasibility`,
    /// the acceptable level, `verbose` and `deadline` from these settings and ignores the trust-region, penalty,
    /// convexification and clarabel settings. Problems with second-order cones are rejected.
    InteriorPoint,
}

/// A number of NLP iterations shared by every solve whose settings hold a clone of it (the
/// interior point's iterations and restoration iterations, the SQP's iterations): each draws
/// one before it runs, and a solve that finds it empty stops with
/// [`crate::nlp::Status::IterationLimit`] and the message [`ITERATION_BUDGET_REACHED`]. Unlike
/// the wall-clock deadline it makes a bounded computation independent of the machine's speed
/// and load (the study's warm attempts, `study::solve`). Clones share the count; two budgets
/// are equal when they are the same count.
#[derive(Debug, Clone)]
pub struct IterationBudget(std::sync::Arc<std::sync::atomic::AtomicUsize>);

/// The message of a solve stopped by its [`IterationBudget`].
pub const ITERATION_BUDGET_REACHED: &str = "iteration budget reached";

impl IterationBudget {
    /// A budget of `iterations`.
    pub fn new(iterations: usize) -> Self {
        Self(std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(
            iterations,
        )))
    }

    /// Draws one iteration; false (and nothing drawn) when the budget is empty.
    pub fn take(&self) -> bool {
        use std::sync::atomic::Ordering;
        self.0
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| n.checked_sub(1))
            .is_ok()
    }

    /// Iterations left.
    pub fn remaining(&self) -> usize {
        self.0.load(std::sync::atomic::Ordering::SeqCst)
    }

    /// Whether the budget is empty.
    pub fn spent(&self) -> bool {
        self.remaining() == 0
    }
}

impl PartialEq for IterationBudget {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Settings of [`crate::nlp::SqpSolver`]. All tolerances apply to the scaled problem.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpSettings {
    /// Maximum number of SQP iterations (subproblem solutions, trial steps). Default 200.
    pub max_iterations: usize,
    /// Maximum scaled constraint violation ‖viol(g(x))‖∞ at a solution. Default 1e-6.
    pub tol_feasibility: f64,
    /// Maximum ‖∇f + Jᵀλ + z‖∞ (bound multipliers z projected) at a solution. Default 1e-6.
    pub tol_optimality: f64,
    /// Maximum |λ_i|·(distance of g_i to its active bound) at a solution. Default 1e-6.
    pub tol_complementarity: f64,
    /// The interior-point method's acceptable level of its scaled KKT error
    /// ([`crate::nlp::IpmSettings::acceptable_tol`]). Ignored by the SQP. Default 1e-6.
    pub acceptable_tol: f64,
    /// Consecutive interior-point iterations at the acceptable level that end a solve
    /// ([`crate::nlp::IpmSettings::acceptable_iterations`]; 0: never). Ignored by the SQP.
    /// Default 15.
    pub acceptable_iterations: usize,
    /// Initial trust-region radius (∞-norm, scaled variables). Default 1.
    pub trust_radius_init: f64,
    /// Largest trust-region radius. Default 1e3.
    pub trust_radius_max: f64,
    /// The solve ends with numerical failure (or infeasible) when the radius falls below this.
    /// Default 1e-10.
    pub trust_radius_min: f64,
    /// Initial ℓ1 penalty ν on the constraint violation (merit function and elastic slacks).
    /// Default 10.
    pub penalty_init: f64,
    /// Largest penalty. Default 1e8.
    pub penalty_max: f64,
    /// Floor of the eigenvalues of convexified Hessian blocks. Default 1e-8.
    pub hessian_min_eigenvalue: f64,
    /// Convexification of non-convex Hessian blocks. Default [`Convexification::Clip`].
    pub convexification: Convexification,
    /// Proximal regularisation added to the diagonal of every subproblem Hessian. Default 1e-9.
    pub proximal_regularisation: f64,
    /// Try a second-order correction before rejecting a step (avoids the Maratos effect).
    /// Default true.
    ///
    /// Independently, a step whose merit ratio fails is still accepted when it keeps the
    /// violation within a tenth of the feasibility tolerance and decreases the objective by a
    /// fraction of the model's prediction (a filter-like acceptance inside the feasibility band).
    pub second_order_correction: bool,
    /// Clarabel iteration limit per subproblem. Default 100.
    pub qp_max_iterations: u32,
    /// Clarabel gap and feasibility tolerance. Default 1e-9.
    pub qp_tolerance: f64,
    /// Clarabel's iterative refinement of the KKT solves (more accurate, about twice as slow
    /// on transcribed optimal control problems). Default false.
    pub qp_iterative_refinement: bool,
    /// Print one line per iteration to stderr. Default false.
    pub verbose: bool,
    /// Wall-clock deadline: a solve still running at this instant stops with
    /// [`crate::nlp::Status::IterationLimit`] and the message "time budget reached". Default
    /// none.
    pub deadline: Option<std::time::Instant>,
    /// Iterations shared with other solves ([`IterationBudget`]); [`crate::ocp::solve`] passes
    /// it to the interior point. Default none.
    pub iteration_budget: Option<IterationBudget>,
    /// The NLP solver used by [`crate::ocp::solve`]. Default [`NlpMethod::Sqp`].
    pub method: NlpMethod,
    /// [`crate::ocp::solve`] uses the exact second derivatives of the dynamics and path
    /// constraints where the problem supplies them; false: forward differences of the exact
    /// Jacobians. Default true.
    pub exact_hessian: bool,
    /// The starting point is the solution of a nearby problem (a warm start): the
    /// interior-point method then starts with a small barrier parameter (μ₀ = 1e-4) and small
    /// bound pushes (1e-5) instead of its cold-start defaults, so it does not leave the
    /// neighbourhood of the given point. Ignored by the SQP. Default false.
    pub warm_start: bool,
    /// With `warm_start`: the starting point is (near) an optimum of a nearby problem, so the
    /// interior-point method starts its bound multipliers on the central path for μ₀
    /// ([`crate::nlp::IpmSettings::bound_mult_central`]). Not for a first guess of a guidance
    /// law: there the cold multipliers converge faster. Default false.
    pub central_bound_multipliers: bool,
    /// With `warm_start`: the interior point's initial barrier parameter μ₀ (without warm
    /// multipliers). Default 1e-4.
    pub warm_start_mu: f64,
    /// With `warm_start`: how far the interior point pushes the starting point inside its
    /// bounds ([`crate::nlp::IpmSettings::bound_push`] and `bound_frac`). Default 1e-5; a
    /// re-solve of a converged point at a tighter tolerance uses its own barrier's scale.
    pub warm_bound_push: f64,
    /// With `warm_start` and multipliers in the guess (a primal-dual warm start): the
    /// smallest initial barrier parameter; μ₀ is the barrier the multipliers belong to, at
    /// least this and at most `warm_start_mu`. Default 1e-5 (measured on the quick study along
    /// the warm-start tree: 1e-5 and 1e-6 within 15 % of each other in time; from the DRL
    /// nominal optimum itself 16 and 8 iterations).
    pub warm_dual_mu_min: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tol_feasibility: 1e-6,
            tol_optimality: 1e-6,
            tol_complementarity: 1e-6,
            acceptable_tol: 1e-6,
            acceptable_iterations: 15,
            trust_radius_init: 1.0,
            trust_radius_max: 1e3,
            trust_radius_min: 1e-10,
            penalty_init: 10.0,
            penalty_max: 1e8,
            hessian_min_eigenvalue: 1e-8,
            convexification: Convexification::Clip,
            proximal_regularisation: 1e-9,
            second_order_correction: true,
            qp_max_iterations: 100,
            qp_tolerance: 1e-9,
            qp_iterative_refinement: false,
            verbose: false,
            deadline: None,
            iteration_budget: None,
            method: NlpMethod::Sqp,
            exact_hessian: true,
            warm_start: false,
            central_bound_multipliers: false,
            warm_start_mu: 1e-4,
            warm_bound_push: 1e-5,
            warm_dual_mu_min: 1e-5,
        }
    }
}
