//! The solve of one MECO point (SPEC §3): one NLP per structure from its first guess, warm
//! restarts after an iteration limit, the mesh refinement of the kept optimum, and the margin
//! problem when nothing is feasible — in that order.
//!
//! **Structures.** With the default `solver.entry_burn_min_s = 0` the entry burn is a phase
//! whose duration may vanish (SPEC §3, "Phases that may vanish"): one problem covers both
//! structures, and an optimum whose burn lasts at most [`VANISHED_BURN_S`] has none
//! ([`RecoverySolution::flown_structure`]). The interior-point method keeps the duration
//! strictly positive (its barrier), so the burn's phase never degenerates to zero length; its
//! controls stay determined by the attitude regulariser, the ‖u‖ row and the throttle
//! bounds. Measured on the RTLS nominal case (1700 m/s, 70°, 35 km), one solve from the
//! guidance-law guess ends `optimal` with the burn at 0.00 s. With a minimum burn
//! `entry_burn_min_s > 0` the burn cannot vanish, and the structure without one is a second
//! problem, solved from its own guidance-law guess; the better result is kept.
//!
//! **Verdicts.** A feasible optimum is never replaced by the margin problem's result. The
//! margin problem runs only when no structure ends feasible and the kept solve reported local
//! infeasibility, converged outside a tolerance, or its last iterate lands within 10 % of the
//! propellant budget above the dry mass; "infeasible" is the verdict only when
//! it converged ([`super::margin`]); a solve that converged to nothing has a status other than
//! `optimal` and its reason, never a verdict about the vehicle.

use std::time::Instant;

use crate::config::{Config, Strategy};
use crate::dynamics::RecoveryDynamics;
use crate::nlp::Status;
use crate::ocp::OcpSolution;

use super::assess::{assess, Assessment};
use super::margin::shortfall;
use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::restarts::solve_with_restarts;
use super::solution::{Attempt, RecoverySolution, Structure};

/// A problem with its solution and assessment.
type Solved = (RecoveryProblem, OcpSolution, Assessment);

/// The margin problem follows a failed main solve whose last iterate lands within this
/// fraction of the propellant budget above the dry mass (or that reported infeasibility).
const MARGIN_PROBLEM_BUDGET_FRACTION: f64 = 0.1;

/// Solves every structure of `opts.structures` (each built by `build`, which propagates its
/// first guess and may fail with a message), keeps the better (feasible first, then optimal,
/// then the heavier landing mass), refines its mesh when it is feasible, and solves the margin
/// problem when nothing is feasible (module docs). Every numerical outcome is a status in the
/// result; the problem of the kept solution comes with it.
pub(crate) fn solve_structures(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    build: impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
) -> (RecoverySolution, Option<RecoveryProblem>) {
    let start = Instant::now();
    let mut out = RecoverySolution::unsolved(strategy);
    let each = solve_each(cfg, dynm, opts, build, &mut out.attempts);
    out.guess_time_s = each.guess_time_s;
    let Some(best) = each.best else {
        out.message = each.messages.join("; ");
        out.time_s = start.elapsed().as_secs_f64();
        return (out, None);
    };
    // iterations of the kept solve and of every refinement pass
    let mut iterations = best.1.iterations;
    let mut excess = f64::NAN;
    let (prob, sol, a) = if best.2.feasible && opts.mesh_refinements > 0 {
        let mut r = super::refine::refine(cfg, dynm, opts, best);
        iterations += r.attempts.iter().map(|a| a.iterations).sum::<usize>();
        out.attempts.append(&mut r.attempts);
        out.verify_time_s += r.verify_time_s;
        excess = r.violation;
        r.kept
    } else {
        best
    };
    // the feasible optimum solved again at hundredfold tighter KKT tolerances down to 1e-8
    // ([`super::tighten`]): the landing mass the first stop left on the table, reported
    let (prob, sol, a) = if a.feasible {
        let t = super::tighten::tighten(cfg, dynm, opts, (prob, sol, a), excess);
        iterations += t.attempts.iter().map(|at| at.iterations).sum::<usize>();
        out.attempts.extend(t.attempts);
        out.tightening_gain_kg = t.gain_kg;
        out.verify_time_s += t.verify_time_s;
        excess = t.violation;
        t.kept
    } else {
        (prob, sol, a)
    };
    fill(cfg, &mut out, &prob, sol, &a);
    // SPEC §3: feasible means met on the re-propagated trajectory; an optimum that the
    // refinement could not bring within ACCEPT_VIOLATION_FRACTION is no feasible landing
    // (the transcription's error carries it), and no verdict either
    let flown_excess = excess > super::refine::ACCEPT_VIOLATION_FRACTION;
    if out.feasible && flown_excess {
        out.feasible = false;
        out.message = format!(
            "{}; re-propagated, a load limit is exceeded by {:.2} % between the nodes (more than \
             {:.0} %): not a feasible landing",
            out.message,
            100.0 * excess,
            100.0 * super::refine::ACCEPT_VIOLATION_FRACTION
        );
    }
    out.iterations = iterations;
    for at in &out.attempts {
        out.nlp_stats.add(&at.stats);
    }
    let mut kept = prob;
    if opts.margin_problem
        && !opts.past_deadline()
        && margin_problem_needed(cfg, &out, flown_excess)
    {
        if let Some(p) = margin_verdict(cfg, dynm, opts, &each.tried, &mut out) {
            kept = p;
        }
    }
    out.time_s = start.elapsed().as_secs_f64();
    (out, Some(kept))
}

/// Whether the margin problem follows the main problem's result `out` (module docs,
/// "Verdicts"): never after a feasible optimum, whose answer stands whatever a margin problem
/// would do, nor after one that converged but exceeds a load limit between the nodes
/// (`flown_excess`: the transcription's error, not the vehicle's); otherwise where the main
/// problem reported local infeasibility, converged outside a tolerance, has no landing mass,
/// or its last iterate lands near the dry mass. After an iteration limit or a numerical
/// failure far from it nothing says the vehicle cannot land (the retries try other first
/// guesses), and the margin problem's two NLPs from the same start rarely converge either.
fn margin_problem_needed(cfg: &Config, out: &RecoverySolution, flown_excess: bool) -> bool {
    if out.feasible || flown_excess {
        return false;
    }
    let dry = cfg.vehicle.dry_mass_kg;
    let near_dry = out.landing_mass_kg
        <= dry + MARGIN_PROBLEM_BUDGET_FRACTION * (cfg.vehicle.meco_mass_kg - dry);
    out.status == Status::Infeasible
        || out.status == Status::Optimal
        || !out.landing_mass_kg.is_finite()
        || near_dry
}

/// What [`solve_each`] found.
struct Each {
    /// The better solved structure.
    best: Option<Solved>,
    /// Every structure's problem and last iterate (for the margin problem).
    tried: Vec<(RecoveryProblem, crate::ocp::OcpGuess)>,
    /// Why structures could not be solved.
    messages: Vec<String>,
    /// Wall time of the first guesses, s.
    guess_time_s: f64,
}

/// One solve per structure of `opts.structures` from its first guess, each recorded as an
/// attempt; the better kept ([`better_assessed`]).
fn solve_each(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    mut build: impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
    attempts: &mut Vec<Attempt>,
) -> Each {
    let mut each = Each {
        best: None,
        tried: Vec::new(),
        messages: Vec::new(),
        guess_time_s: 0.0,
    };
    for &structure in &opts.structures {
        let t0 = Instant::now();
        let failed = |message: String| Attempt::failed(structure, t0, message);
        if opts.past_deadline() {
            each.messages
                .push(format!("{}: time budget reached", structure.as_str()));
            attempts.push(failed("time budget reached before this structure".into()));
            continue;
        }
        let built = build(structure);
        each.guess_time_s += t0.elapsed().as_secs_f64();
        let prob = match built {
            Ok(p) => p,
            Err(e) => {
                each.messages
                    .push(format!("{}: first guess failed: {e}", structure.as_str()));
                attempts.push(failed(format!("first guess failed: {e}")));
                continue;
            }
        };
        let sol = match solve_with_restarts(&prob, opts, 0) {
            Ok(s) => s,
            Err(e) => {
                each.messages.push(format!("{}: {e}", structure.as_str()));
                attempts.push(failed(e.to_string()));
                continue;
            }
        };
        let a = assess(cfg, dynm, &prob, &sol);
        attempts.push(Attempt {
            structure,
            status: sol.status,
            feasible: a.feasible,
            landing_mass_kg: a.landing_mass_kg,
            iterations: sol.iterations,
            time_s: t0.elapsed().as_secs_f64(),
            message: sol.message.clone(),
            stats: sol.stats.clone(),
        });
        let better = each
            .best
            .as_ref()
            .is_none_or(|(_, bs, ba)| better_assessed((&sol, &a), (bs, ba)));
        if opts.margin_problem {
            each.tried.push((prob.clone(), sol.to_guess()));
        }
        if better {
            each.best = Some((prob, sol, a));
        }
    }
    each
}

/// The result fields of the kept solution.
fn fill(
    cfg: &Config,
    out: &mut RecoverySolution,
    prob: &RecoveryProblem,
    sol: OcpSolution,
    a: &Assessment,
) {
    out.structure = Some(prob.structure);
    out.status = sol.status;
    out.message = sol.message.clone();
    out.feasible = a.feasible;
    out.landing_mass_kg = a.landing_mass_kg;
    out.propellant_kg = cfg.vehicle.meco_mass_kg - a.landing_mass_kg;
    out.margin_kg = a.landing_mass_kg - cfg.vehicle.dry_mass_kg;
    out.phase_names = sol.phases.iter().map(|p| p.name.clone()).collect();
    out.phase_durations_s = sol.phases.iter().map(|p| p.duration).collect();
    out.peak_loads = a.peak;
    out.peak_loads_ballistic = a.peak_ballistic;
    out.max_path_violation_fraction = a.violation;
    out.min_altitude_m = a.min_altitude_m;
    out.touchdown = a.touchdown;
    out.solution = Some(sol);
    out.phases = prob.phases.clone();
}

/// The margin problem of every structure tried (an unbraked entry may break the load limits
/// whatever the mass: only the other structure has a shortfall then); the smallest converged
/// minimum MECO mass is the margin and replaces `out` (then its problem is returned). When
/// none converged, `out` keeps the main problem's status and the reasons are appended.
fn margin_verdict(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    tried: &[(RecoveryProblem, crate::ocp::OcpGuess)],
    out: &mut RecoverySolution,
) -> Option<RecoveryProblem> {
    let mut found: Option<(f64, RecoverySolution, RecoveryProblem)> = None;
    let mut notes = Vec::new();
    for (p, g) in tried {
        let mut cand = out.clone();
        shortfall(cfg, dynm, opts, p, g, &mut cand);
        out.iterations = cand.iterations;
        out.nlp_stats = cand.nlp_stats.clone();
        if cand.min_meco_mass_kg.is_finite() {
            let better = found
                .as_ref()
                .is_none_or(|(m, _, _)| cand.min_meco_mass_kg < *m);
            if better {
                let mut c = cand;
                c.structure = Some(p.structure);
                c.phases = p.phases.clone();
                found = Some((c.min_meco_mass_kg, c, p.clone()));
            }
        } else {
            notes.push(format!(
                "{}: {}",
                p.structure.as_str(),
                cand.message.rsplit("; ").next().unwrap_or("")
            ));
        }
    }
    match found {
        Some((_, mut c, p)) => {
            c.iterations = out.iterations;
            c.nlp_stats = out.nlp_stats.clone();
            *out = c;
            Some(p)
        }
        None => {
            out.message = format!("{}; {}", out.message, notes.join("; "));
            None
        }
    }
}

/// The ranking of two assessed solutions of [`solve_structures`]: feasible first, then
/// converged (`optimal`), then the heavier landing mass.
fn better_assessed(new: (&OcpSolution, &Assessment), old: (&OcpSolution, &Assessment)) -> bool {
    let key = |s: &OcpSolution, a: &Assessment| (a.feasible, s.status == Status::Optimal);
    let (kn, ko) = (key(new.0, new.1), key(old.0, old.1));
    kn > ko || (kn == ko && new.1.landing_mass_kg > old.1.landing_mass_kg)
}

/// Solves one assembled problem from its own first guess through the whole pipeline of
/// [`crate::recovery::solve_recovery`] (restarts, assessment, mesh refinement, margin problem)
/// with `opts` restricted to the problem's structure; the boost-back Δv is not filled. For
/// checks that hand the solver other first guesses than the guidance law's. Returns the
/// result and the problem of its solution (its mesh is the refined one).
pub fn solve_problem(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    prob: &RecoveryProblem,
) -> (RecoverySolution, Option<RecoveryProblem>) {
    solve_problems(cfg, dynm, strategy, opts, std::slice::from_ref(prob))
}

/// [`solve_problem`] for several assembled problems, one per structure (in the order given):
/// solved as the structures of one recovery solve, the better kept.
pub fn solve_problems(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    probs: &[RecoveryProblem],
) -> (RecoverySolution, Option<RecoveryProblem>) {
    let mut o = opts.clone();
    o.structures = probs.iter().map(|p| p.structure).collect();
    solve_structures(cfg, dynm, strategy, &o, |structure| {
        probs
            .iter()
            .find(|p| p.structure == structure)
            .cloned()
            .ok_or_else(|| format!("no {} problem given", structure.as_str()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn main_result(status: Status, feasible: bool, landing_mass_kg: f64) -> RecoverySolution {
        let mut out = RecoverySolution::unsolved(Strategy::Drl);
        out.status = status;
        out.feasible = feasible;
        out.landing_mass_kg = landing_mass_kg;
        out
    }

    /// Issue #18: a converged, feasible main problem is the answer, whatever the margin
    /// problem would do; the margin problem never runs after it, so a failed margin problem
    /// cannot turn it into "infeasible" or "unknown".
    #[test]
    fn a_feasible_optimum_stands_without_the_margin_problem() {
        let cfg = Config::default();
        let out = main_result(Status::Optimal, true, 1480.65);
        assert!(!margin_problem_needed(&cfg, &out, false));
        assert_eq!(out.verdict(), "optimal");
        // with the margin problem failing (its reason appended, no minimum MECO mass), the
        // main answer is unchanged
        let mut failed_margin = out.clone();
        failed_margin
            .message
            .push_str("; minimum-MECO-mass problem: iteration_limit");
        assert_eq!(failed_margin.verdict(), "optimal");
    }

    /// The other branches: a main solve that did not converge and lands far above the dry
    /// mass gets no margin problem (its status stays, the verdict is `unknown`); one that
    /// reports local infeasibility, or lands near the dry mass, does, and only a converged
    /// margin problem (a finite minimum MECO mass) makes the verdict `infeasible`.
    #[test]
    fn only_a_converged_margin_problem_says_infeasible() {
        let cfg = Config::default();
        let far = main_result(Status::IterationLimit, false, 1500.0);
        assert!(!margin_problem_needed(&cfg, &far, false));
        assert_eq!(far.verdict(), "unknown");
        let near = main_result(Status::IterationLimit, false, 960.0);
        assert!(margin_problem_needed(&cfg, &near, false));
        let local = main_result(Status::Infeasible, false, f64::NAN);
        assert!(margin_problem_needed(&cfg, &local, false));
        // the margin problem failed: no verdict about the vehicle
        assert_eq!(local.verdict(), "unknown");
        let mut converged = local.clone();
        converged.min_meco_mass_kg = 2050.0;
        assert_eq!(converged.verdict(), "infeasible");
        // an optimum over a load limit between the nodes is the transcription's error
        let over = main_result(Status::Optimal, false, 1500.0);
        assert!(!margin_problem_needed(&cfg, &over, true));
        assert!(margin_problem_needed(&cfg, &over, false));
    }
}
