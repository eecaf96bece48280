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
//! solution replaces the first only when it converged, is feasible at the path points and,
//! where the first was re-propagated (the mesh refinement's verification), exceeds no load
//! limit between the path points by more than the first or the refinement's tolerance. Along
//! those weakly determined directions the tighter solve may buy a few hundredths of a kg by
//! moving a bulge of α between two path points over its limit (measured on DRL 1619.7 m/s,
//! 25.7°, 81.1 km: +0.026 kg, the re-propagated α excess 0.1 % → 1.0 %); such a point is the
//! transcription's room, not a better landing, and the first stands. Otherwise (did not
//! converge feasible) the first stands and the gain is NaN (not measured). The phase is
//! skipped when the tightened tolerance would fall below [`TIGHTEST_TOLERANCE`], and it has
//! at most [`TIGHTEN_MAX_ITERATIONS`] iterations.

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
    /// The kept solution's re-propagated load excess `peak/limit − 1` (NaN: not verified).
    pub violation: f64,
    /// Wall time of the re-propagation, s.
    pub verify_time_s: f64,
}

/// The tightened final phase of the module docs on the feasible optimum `solved`, whose
/// re-propagated load excess is `violation` (NaN: not verified, and the tightened solution is
/// not verified either).
pub(crate) fn tighten(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    solved: (RecoveryProblem, OcpSolution, Assessment),
    violation: f64,
) -> Tightened {
    let skip = |kept| Tightened {
        kept,
        gain_kg: f64::NAN,
        attempt: None,
        violation,
        verify_time_s: 0.0,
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
    let mut gain_kg = f64::NAN;
    let mut verify_time_s = 0.0;
    match solved {
        Ok(s) if s.status == Status::Optimal => {
            let a2 = assess(cfg, dynm, &next, &s);
            attempt.feasible = a2.feasible;
            attempt.landing_mass_kg = a2.landing_mass_kg;
            if a2.feasible {
                gain_kg = a2.landing_mass_kg - a.landing_mass_kg;
                let (v2, dt) = if violation.is_nan() {
                    (f64::NAN, 0.0)
                } else {
                    let (ver, dt) = super::refine::repropagated(&next, &s);
                    (ver.map_or(f64::NAN, |v| v.max_violation_fraction), dt)
                };
                verify_time_s = dt;
                let allowed = violation.max(opts.refine_violation_fraction);
                if violation.is_nan() || v2 <= allowed {
                    attempt.time_s = t0.elapsed().as_secs_f64();
                    return Tightened {
                        gain_kg,
                        kept: (next, s, a2),
                        attempt: Some(attempt),
                        violation: v2,
                        verify_time_s,
                    };
                }
                attempt.message = format!(
                    "{}; not kept: re-propagated, a load limit is exceeded by {:+.2} % between \
                     the path points (the first: {:+.2} %)",
                    attempt.message,
                    100.0 * v2,
                    100.0 * violation
                );
            }
        }
        Ok(_) => {}
        Err(e) => attempt.message = format!("tightened final phase: {e}"),
    }
    attempt.time_s = t0.elapsed().as_secs_f64();
    Tightened {
        kept: (prob, sol, a),
        gain_kg,
        attempt: Some(attempt),
        violation,
        verify_time_s,
    }
}
