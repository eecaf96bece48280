//! The tightened final phase of a feasible optimum: termination stated in kilograms.
//!
//! The NLP stops when its scaled KKT residual is below `solver.kkt_tolerance`. How much landing
//! mass such a point leaves on the table depends on the problem's conditioning, not on the
//! tolerance alone: along the weakly determined directions of the recovery problems (the
//! placement and length of a short entry burn, the hand-over of the attitude high up) a
//! stationarity residual of 1e-6 can sit a kilogram or more below the optimum. So the kept
//! feasible optimum is solved once more, warm from itself (its primal point, its multipliers
//! and a small barrier), with the KKT tolerance multiplied by
//! [`RecoveryOptions::tighten_factor`] (1e-2). The landing-mass gain of that solve,
//!
//! ```text
//! Δm_tight = m_f(tol · factor) − m_f(tol),
//! ```
//!
//! is reported per solve (`tightening_gain_kg`): it is the objective the first stop left on
//! the table, and — the KKT residual being a hundred times smaller after it — a measured bound
//! on what the tighter point still leaves, up to the problem's own curvature. The tightened
//! solution replaces the first only when it converged and is feasible; otherwise the first
//! stands and the gain is NaN (not measured). The phase is skipped when the tightened
//! tolerance would fall below [`TIGHTEST_TOLERANCE`], and it has at most
//! [`TIGHTEN_MAX_ITERATIONS`] iterations.

use std::time::Instant;

use crate::config::Config;
use crate::dynamics::RecoveryDynamics;
use crate::nlp::Status;
use crate::ocp::OcpSolution;

use super::assess::{assess, Assessment};
use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::restarts::solve_with_restarts;
use super::solution::Attempt;

/// The tightened phase is skipped below this KKT tolerance: round-off in the scaled KKT
/// residual (the transcription's Hessian is a forward difference of exact Jacobians) keeps a
/// solve from meeting it.
const TIGHTEST_TOLERANCE: f64 = 1e-9;

/// Iterations of the tightened phase at most: it starts at a KKT point and needs a few dozen
/// (measured: 10–60 on the DRL bench points); one that needs more has found another descent
/// direction, which the first solve's verdict does not depend on.
const TIGHTEN_MAX_ITERATIONS: usize = 100;

/// What [`tighten`] returns: the kept solution, the landing-mass gain of the tightened solve
/// (kg; NaN when it did not run or did not converge feasible) and its attempt.
pub(crate) struct Tightened {
    /// The problem, solution and assessment kept.
    pub kept: (RecoveryProblem, OcpSolution, Assessment),
    /// m_f(tightened) − m_f(first), kg; NaN when not measured.
    pub gain_kg: f64,
    /// The tightened solve, when it ran.
    pub attempt: Option<Attempt>,
}

/// The tightened final phase of the module docs on the feasible optimum `solved`.
pub(crate) fn tighten(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    solved: (RecoveryProblem, OcpSolution, Assessment),
) -> Tightened {
    let skip = |kept| Tightened {
        kept,
        gain_kg: f64::NAN,
        attempt: None,
    };
    let tol = opts.sqp.tol_optimality * opts.tighten_factor;
    if !(opts.tighten_factor > 0.0 && opts.tighten_factor < 1.0)
        || tol < TIGHTEST_TOLERANCE
        || opts.past_deadline()
    {
        return skip(solved);
    }
    let (prob, sol, a) = solved;
    let t0 = Instant::now();
    let mut o = opts.clone();
    o.sqp.tol_optimality = tol;
    o.sqp.max_iterations = o.sqp.max_iterations.min(TIGHTEN_MAX_ITERATIONS);
    o.sqp.warm_start = true;
    o.sqp.central_bound_multipliers = true;
    let mut next = prob.clone();
    next.guess = sol.to_guess();
    // from the barrier the multipliers belong to, the point pushed off its bounds by no more
    // than that: the solve continues down the central path instead of climbing back up it
    if let Some(w) = &next.guess.multipliers {
        o.sqp.warm_start_mu = w.barrier;
        o.sqp.warm_bound_push = w.barrier.min(o.sqp.warm_bound_push);
    }
    let mut attempt = Attempt::failed(prob.structure, t0, String::new());
    let solved = solve_with_restarts(&next, &o, 0);
    if let Ok(s) = &solved {
        attempt.status = s.status;
        attempt.iterations = s.iterations;
        attempt.stats = s.stats.clone();
        attempt.message = format!(
            "tightened final phase (KKT tolerance {:.0e}): {}",
            o.sqp.tol_optimality, s.message
        );
    }
    attempt.time_s = t0.elapsed().as_secs_f64();
    match solved {
        Ok(s) if s.status == Status::Optimal => {
            let a2 = assess(cfg, dynm, &next, &s);
            attempt.feasible = a2.feasible;
            attempt.landing_mass_kg = a2.landing_mass_kg;
            if a2.feasible {
                return Tightened {
                    gain_kg: a2.landing_mass_kg - a.landing_mass_kg,
                    kept: (next, s, a2),
                    attempt: Some(attempt),
                };
            }
        }
        Ok(_) => {}
        Err(e) => attempt.message = format!("tightened final phase: {e}"),
    }
    Tightened {
        kept: (prob, sol, a),
        gain_kg: f64::NAN,
        attempt: Some(attempt),
    }
}
