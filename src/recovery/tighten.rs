//! The tightened final phase of a feasible optimum: termination stated in kilograms.
//!
//! The NLP stops when its scaled KKT residual is below `solver.kkt_tolerance`. How much landing
//! mass such a point leaves on the table depends on the problem's conditioning, not on the
//! tolerance alone: along the weakly determined directions of the recovery problems (the
//! placement and length of a short entry burn, the hand-over of the attitude high up) a
//! stationarity residual of 1e-6 can sit a kilogram or more below the optimum, and one of
//! 1e-4 several kilograms. So the kept feasible optimum is solved again, warm from itself (its
//! primal point, its multipliers and a small barrier), at KKT tolerances multiplied by
//! [`RecoveryOptions::tighten_factor`] (1e-2) per step down to [`TIGHTENED_TOLERANCE`]
//! (1e-8): one step from the default 1e-6, two from 1e-4, none from 1e-8. The landing-mass
//! gain of the steps kept,
//!
//! ```text
//! Δm_tight = m_f(tightened) − m_f(tol),
//! ```
//!
//! is reported per solve (`tightening_gain_kg`): it is the objective the first stop left on
//! the table, and — the KKT residual being at 1e-8 after it — a measured bound on what the
//! tighter point still leaves, up to the problem's own curvature. So the landing mass does not
//! depend on the configured tolerance beyond what the 1e-8 point leaves (on the 13 points of
//! `mecomap bench drl`, `docs/validation.md`). Each step starts from the last one kept; a step's
//! solution replaces it only when it converged, is feasible at the path points and, where the
//! first was re-propagated (the mesh refinement's verification), exceeds no load limit between
//! the path points by more than the first or the refinement's tolerance. Along those weakly
//! determined directions the tighter solve may buy a few hundredths of a kg by moving a bulge
//! of α between two path points over its limit (measured on DRL 1619.7 m/s, 25.7°, 81.1 km:
//! +0.026 kg, the re-propagated α excess 0.1 % → 1.0 %); such a point is the transcription's
//! room, not a better landing, and the last kept stands. A step that does not converge
//! feasible ends the phase; when the first does, the gain is NaN (not measured). Each step has
//! at most [`TIGHTEN_MAX_ITERATIONS`] iterations, no re-centred restart and no
//! acceptable-level stop (it exists to reach the tolerance).

use std::time::Instant;

use crate::config::Config;
use crate::dynamics::RecoveryDynamics;
use crate::nlp::Status;
use crate::ocp::OcpSolution;

use super::assess::{assess, Assessment};
use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::restarts::{after_attempt, solve_with_restarts};
use super::solution::Attempt;

/// The KKT tolerance the tightened phase ends at; a configured tolerance at or below it
/// skips the phase.
pub(crate) const TIGHTENED_TOLERANCE: f64 = 1e-8;

/// Iterations of one tightened step at most. From 1e-6 a step needs a few dozen (measured:
/// 10–60 on the DRL bench points); from 1e-4 along a weakly determined direction up to a few
/// hundred (DRL 2400 m/s, 80°, 95 km: 3.4 kg gained in 100 iterations and still rising).
const TIGHTEN_MAX_ITERATIONS: usize = 300;

/// What [`tighten`] returns: the kept solution, the landing-mass gain of the tightened solve
/// (kg; NaN when it did not run or did not converge feasible) and its attempts.
pub(crate) struct Tightened {
    /// The problem, solution and assessment kept.
    pub kept: (RecoveryProblem, OcpSolution, Assessment),
    /// m_f(tightened) − m_f(first), kg; NaN when not measured.
    pub gain_kg: f64,
    /// The tightened steps that ran.
    pub attempts: Vec<Attempt>,
    /// The kept solution's re-propagated load excess `peak/limit − 1` (NaN: not verified).
    pub violation: f64,
    /// Wall time of the re-propagation, s.
    pub verify_time_s: f64,
}

/// The tightened final phase of the module docs on the feasible optimum `solved`, whose
/// re-propagated load excess is `violation` (NaN: not verified, and the tightened solutions
/// are not verified either).
pub(crate) fn tighten(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    solved: (RecoveryProblem, OcpSolution, Assessment),
    violation: f64,
) -> Tightened {
    let mut out = Tightened {
        kept: solved,
        gain_kg: f64::NAN,
        attempts: Vec::new(),
        violation,
        verify_time_s: 0.0,
    };
    let factor = opts.tighten_factor;
    if !(factor > 0.0 && factor < 1.0) {
        return out;
    }
    let mut tol = opts.sqp.tol_optimality;
    while tol > TIGHTENED_TOLERANCE * (1.0 + 1e-9) && !opts.past_deadline() {
        let from_tol = tol;
        tol = (tol * factor).max(TIGHTENED_TOLERANCE);
        let mut step = step(cfg, dynm, opts, &out.kept, out.violation, (from_tol, tol));
        out.verify_time_s += step.verify_time_s;
        out.attempts.append(&mut step.attempts);
        if !step.gain_kg.is_nan() {
            out.gain_kg = if out.gain_kg.is_nan() {
                0.0
            } else {
                out.gain_kg
            } + step.gain_kg;
        }
        let Some((kept, v2)) = step.kept else { break };
        out.kept = kept;
        out.violation = v2;
    }
    out
}

/// One step of the tightened phase at the KKT tolerance `tol`.
struct Step {
    /// The step's solution and its re-propagated excess, when it replaces the last one kept.
    kept: Option<((RecoveryProblem, OcpSolution, Assessment), f64)>,
    /// m_f(step) − m_f(last kept), kg, on the same mesh (before any refinement of the step's
    /// solution), when the step converged feasible; NaN otherwise.
    gain_kg: f64,
    /// The step's solve, then its mesh refinement passes.
    attempts: Vec<Attempt>,
    verify_time_s: f64,
}

/// The step's solve from `next.guess` (the last kept solution, with its multipliers): first
/// primal-dual, from the barrier the multipliers belong to; when that does not converge, from
/// the primal point alone on the central path of μ₀ = `from_tol`, the tolerance the point
/// met (measured on DRL 2150 m/s, 65°, 85 km from 1e-4: the primal-dual step stalls at its
/// iteration limit, the re-centred one converges in 53 iterations, 3.9 kg heavier).
fn solve_step(
    next: &RecoveryProblem,
    o: &RecoveryOptions,
    from_tol: f64,
) -> crate::recovery::Result<OcpSolution> {
    let mut o = o.clone();
    let mut next = next.clone();
    // from the barrier the multipliers belong to, the point pushed off its bounds by no more
    // than that: the solve continues down the central path instead of climbing back up it
    if let Some(w) = &next.guess.multipliers {
        o.sqp.warm_start_mu = w.barrier;
        o.sqp.warm_bound_push = w.barrier.min(o.sqp.warm_bound_push);
    }
    let first = solve_with_restarts(&next, &o, 0);
    if first.as_ref().is_ok_and(|s| s.status == Status::Optimal) {
        return first;
    }
    next.guess.multipliers = None;
    o.sqp.warm_start_mu = from_tol;
    o.sqp.warm_bound_push = from_tol.min(crate::nlp::SqpSettings::default().warm_bound_push);
    after_attempt(solve_with_restarts(&next, &o, 0), first.ok())
}

/// The step at `tol` from the solution `from` (which met `from_tol`), whose re-propagated
/// excess is `violation`: solved, then, where `from` was re-propagated, verified and refined
/// like the first optimum ([`super::refine`]) at the step's tolerance.
fn step(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    from: &(RecoveryProblem, OcpSolution, Assessment),
    violation: f64,
    (from_tol, tol): (f64, f64),
) -> Step {
    let (prob, sol, a) = from;
    let t0 = Instant::now();
    let mut o = opts.clone();
    o.sqp.tol_optimality = tol;
    o.sqp.max_iterations = o.sqp.max_iterations.min(TIGHTEN_MAX_ITERATIONS);
    o.sqp.acceptable_iterations = 0;
    // a step at its iteration limit is retried re-centred at its own barrier
    // ([`solve_step`]), not at the restarts' larger one, which leaves the optimum it nears
    o.recentre_after_iteration_limit = false;
    o.sqp.warm_start = true;
    o.sqp.central_bound_multipliers = true;
    let mut next = prob.clone();
    next.guess = sol.to_guess();
    let mut attempt = Attempt::failed(prob.structure, t0, String::new());
    let mut out = Step {
        kept: None,
        gain_kg: f64::NAN,
        attempts: Vec::new(),
        verify_time_s: 0.0,
    };
    let solved = solve_step(&next, &o, from_tol);
    match &solved {
        Ok(s) => {
            attempt.status = s.status;
            attempt.iterations = s.iterations;
            attempt.stats = s.stats.clone();
            attempt.message = format!(
                "tightened final phase (KKT tolerance {tol:.0e}): {}",
                s.message
            );
        }
        Err(e) => attempt.message = format!("tightened final phase: {e}"),
    }
    let s = match solved {
        Ok(s) if s.status == Status::Optimal => s,
        _ => {
            attempt.time_s = t0.elapsed().as_secs_f64();
            out.attempts.push(attempt);
            return out;
        }
    };
    let a2 = assess(cfg, dynm, &next, &s);
    attempt.feasible = a2.feasible;
    attempt.landing_mass_kg = a2.landing_mass_kg;
    attempt.time_s = t0.elapsed().as_secs_f64();
    out.attempts.push(attempt);
    if !a2.feasible {
        return out;
    }
    // the gain at the same mesh: what the looser stop left on the table
    out.gain_kg = a2.landing_mass_kg - a.landing_mass_kg;
    if violation.is_nan() {
        out.kept = Some(((next, s, a2), f64::NAN));
        return out;
    }
    // the tighter solve may move a bulge of a load between the path points over its limit:
    // the step's solution is verified, and refined where it does, like the first optimum
    // (with the acceptable level: a pass's new collocation points start off the optimum, and
    // from there the stationarity stalls between 1e-8 and 1e-6 on some points, measured on
    // DRL 1619.7 m/s, 25.7°, 81.1 km: two passes of 300 iterations each without it)
    let mut ro = o.clone();
    ro.sqp.acceptable_iterations = opts.sqp.acceptable_iterations;
    let mut r = super::refine::refine(cfg, dynm, &ro, (next, s, a2));
    out.verify_time_s = r.verify_time_s;
    out.attempts.append(&mut r.attempts);
    let allowed = violation.max(opts.refine_violation_fraction);
    if r.violation <= allowed {
        out.kept = Some((r.kept, r.violation));
    } else if let Some(last) = out.attempts.last_mut() {
        last.message = format!(
            "{}; not kept: re-propagated, a load limit is exceeded by {:+.2} % between the path \
             points (the last kept: {:+.2} %)",
            last.message,
            100.0 * r.violation,
            100.0 * violation
        );
    }
    out
}
