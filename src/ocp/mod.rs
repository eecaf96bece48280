//! Multi-phase optimal control by Hermite–Simpson direct collocation (separated form), solved
//! by the SQP or the interior-point method of [`crate::nlp`] ([`solve`]).
//!
//! - [`problem`]: the problem description ([`Ocp`], [`Phase`], the [`PhaseDynamics`] and
//!   [`EventFunction`] traits, [`Scaling`]).
//! - [`transcription`]: the sparse NLP ([`Transcription`]).
//! - [`guess`], [`solution`]: first guesses, solutions and their interpolant.
//! - [`variants`]: variants of a problem (the minimum initial value for a given final value).
//!
//! The self-contained reference problems of the validation tests and the solver benchmark
//! are test fixtures (tests/fixtures/ocp_examples.rs; the benchmark is
//! `cargo bench --bench solver`), outside the library.
//!
//! Core types know nothing of rockets. A phase of zero duration is allowed (duration ≥ 0);
//! its controls are then undetermined, which the control regulariser
//! ([`Phase::control_smoothing`]) and the solver's trust region keep well posed.

#[cfg(test)]
#[path = "../../tests/fixtures/ocp_examples.rs"]
mod examples;
pub mod guess;
pub mod problem;
pub mod solution;
pub mod transcription;
pub mod variants;

pub use guess::{OcpGuess, PhaseGuess};
pub use problem::{
    EventConstraint, EventFunction, EventVar, LinearEvent, Ocp, Parameter, Phase, PhaseDynamics,
    Scaling,
};
pub use solution::{OcpSolution, PhaseSolution};
pub use transcription::Transcription;

use crate::nlp::{IpmSettings, IpmSolver, NlpError, NlpMethod, SqpSettings, SqpSolver};

/// Errors of the optimal-control layer (malformed problems or guesses).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OcpError {
    /// The problem description is invalid.
    #[error("invalid optimal control problem: {0}")]
    Invalid(String),
    /// The guess does not fit the problem.
    #[error("invalid guess: {0}")]
    Guess(String),
    /// The NLP layer rejected the transcribed problem.
    #[error(transparent)]
    Nlp(#[from] NlpError),
}

/// Result type of the optimal-control layer.
pub type Result<T> = std::result::Result<T, OcpError>;

/// The multipliers of `sol`, a solution of `old`, carried onto `new`, the same problem on
/// another mesh ([`Transcription::carried_multipliers`]), for a primal-dual warm start
/// ([`OcpGuess::multipliers`]); `None` when either problem is malformed or they differ in more
/// than their meshes.
pub fn carried_multipliers(
    old: &Ocp,
    sol: &OcpSolution,
    new: &Ocp,
) -> Option<crate::nlp::WarmMultipliers> {
    let from = Transcription::new(old).ok()?;
    Transcription::new(new)
        .ok()?
        .carried_multipliers(&from, &sol.nlp)
}

/// Transcribes and solves `ocp` from `guess`. Numerical outcomes (including failures) are in
/// the solution's status; errors are returned only for malformed input.
///
/// The NLP solver is chosen by `settings.method`; the interior-point method takes the
/// iteration limit, `tol_optimality` (its scaled KKT tolerance), `tol_feasibility`, the
/// acceptable level (`acceptable_tol`, `acceptable_iterations`), `verbose` and `deadline` from
/// `settings`, the rest of its settings at their defaults; `settings.exact_hessian` chooses
/// the transcription's second derivatives. With
/// `settings.warm_start` it starts from a small barrier (μ₀ = 1e-4, bound pushes 1e-5), and
/// from the guess's multipliers when they fit the transcription (a primal-dual warm start,
/// μ₀ = the barrier they belong to, at least `settings.warm_dual_mu_min`).
pub fn solve(ocp: &Ocp, guess: &OcpGuess, settings: &SqpSettings) -> Result<OcpSolution> {
    let mut tr = Transcription::new(ocp)?;
    tr.set_finite_difference_hessian(
        (!settings.exact_hessian).then_some(transcription::HESSIAN_FD_STEP),
    );
    let x0 = tr.initial_point(guess)?;
    let sol = match settings.method {
        NlpMethod::Sqp => SqpSolver::new(settings.clone()).solve(&mut tr, &x0)?,
        NlpMethod::InteriorPoint => {
            let mut ipm = IpmSettings {
                max_iterations: settings.max_iterations,
                tol: settings.tol_optimality,
                tol_feasibility: settings.tol_feasibility,
                acceptable_tol: settings.acceptable_tol,
                acceptable_iterations: settings.acceptable_iterations,
                verbose: settings.verbose,
                deadline: settings.deadline,
                iteration_budget: settings.iteration_budget.clone(),
                ..IpmSettings::default()
            };
            if settings.warm_start {
                ipm.mu_init = settings.warm_start_mu;
                ipm.bound_push = settings.warm_bound_push;
                ipm.bound_frac = settings.warm_bound_push;
                ipm.bound_mult_central = settings.central_bound_multipliers;
                // a primal-dual warm start: the barrier near the one the multipliers belong to
                // (from μ₀ = 1e-4 they are far off the central path: 95 instead of 8 iterations
                // re-solving the DRL nominal optimum from itself)
                ipm.warm_multipliers = guess.multipliers.clone();
                if let Some(w) = &ipm.warm_multipliers {
                    ipm.mu_init = w.barrier.max(settings.warm_dual_mu_min).min(ipm.mu_init);
                }
            }
            IpmSolver::new(ipm).solve(&mut tr, &x0)?
        }
    };
    let mut sol = sol;
    sol.stats.nlp_solves = 1;
    if settings.verbose && sol.constraint_violation > settings.tol_feasibility {
        for (e, what) in tr.worst_rows(&sol.constraints, 8) {
            eprintln!("violated {e:.3e}: {what}");
        }
    }
    Ok(tr.extract(&sol))
}
