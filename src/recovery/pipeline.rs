//! The solve of one MECO point: the structures, the warm restarts, the mesh refinement, the
//! entry-burn continuation and the margin problem, in that order (SPEC §3, "Phases that may
//! vanish": both structures are solved and the better kept).

use std::time::Instant;

use crate::config::{Config, Strategy};
use crate::dynamics::RecoveryDynamics;
use crate::nlp::Status;
use crate::ocp::{self, OcpSolution};

use super::assess::{assess, Assessment};
use super::margin::shortfall;
use super::options::RecoveryOptions;
use super::problem::{RecoveryProblem, ENTRY_BURN_PHASE};
use super::solution::{Attempt, RecoverySolution, Result, Structure};

/// Solves a problem from its guess; when the SQP stops at the iteration limit or with a
/// numerical failure, it is warm-started from its last iterate up to `opts.warm_restarts`
/// times (a restart resets the trust region and the penalty, which the slow, linearly
/// convergent end game of the convexified SQP benefits from). Iterations and times add up.
///
/// With `sqp_lead` > 0 and the interior-point method chosen, that many Sℓ1QP iterations run
/// first and the interior-point method starts from their last iterate (when it is finite):
/// the SQP's elastic subproblems cope with a start far outside the constraints
/// ([`RecoveryOptions::refine_sqp_iterations`]).
pub(crate) fn solve_with_restarts(
    prob: &RecoveryProblem,
    opts: &RecoveryOptions,
    sqp_lead: usize,
) -> Result<OcpSolution> {
    let mut lead = None;
    if sqp_lead > 0 && opts.sqp.method == crate::nlp::NlpMethod::InteriorPoint {
        let mut st = opts.sqp.clone();
        st.method = crate::nlp::NlpMethod::Sqp;
        st.max_iterations = sqp_lead;
        let s = ocp::solve(&prob.ocp, &prob.guess, &st)?;
        if s.phases.iter().all(|p| {
            p.states
                .iter()
                .chain(&p.controls)
                .flatten()
                .all(|v| v.is_finite())
        }) {
            lead = Some(s);
        }
    }
    let mut sol = match &lead {
        Some(l) => {
            let mut s = ocp::solve(&prob.ocp, &l.to_guess(), &opts.sqp)?;
            s.iterations += l.iterations;
            s.stats.iterations += l.stats.iterations;
            s.stats.time_total_s += l.stats.time_total_s;
            s
        }
        None => ocp::solve(&prob.ocp, &prob.guess, &opts.sqp)?,
    };
    for _ in 0..opts.warm_restarts {
        if !matches!(
            sol.status,
            Status::IterationLimit | Status::NumericalFailure
        ) {
            break;
        }
        let mut next = ocp::solve(&prob.ocp, &sol.to_guess(), &opts.sqp)?;
        next.iterations += sol.iterations;
        next.stats.iterations += sol.stats.iterations;
        next.stats.time_total_s += sol.stats.time_total_s;
        sol = next;
    }
    Ok(sol)
}

/// Solves every structure of `opts.structures` (each built by `build`, which propagates its
/// first guess and may fail with a message) and keeps the better: feasible first, then
/// optimal, then the heavier landing mass. Every numerical outcome is a status in the result.
pub(crate) fn solve_structures(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    mut build: impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
) -> (RecoverySolution, Option<RecoveryProblem>) {
    let start = Instant::now();
    let m0 = cfg.vehicle.meco_mass_kg;
    let mut out = RecoverySolution::unsolved(strategy);
    let mut best: Option<(RecoveryProblem, OcpSolution, Assessment)> = None;
    // every structure's problem and last iterate, for the margin problem
    let mut tried: Vec<(RecoveryProblem, crate::ocp::OcpGuess)> = Vec::new();
    let mut messages = Vec::new();
    for &structure in &opts.structures {
        let t0 = Instant::now();
        let failed = |message: String| Attempt::failed(structure, t0, message);
        let prob = match build(structure) {
            Ok(p) => p,
            Err(e) => {
                messages.push(format!("{}: first guess failed: {e}", structure.as_str()));
                out.attempts
                    .push(failed(format!("first guess failed: {e}")));
                continue;
            }
        };
        // (no SQP lead here: measured on the RTLS nominal case, 10 lead iterations cost 512
        // instead of 340 iterations)
        let sol = match solve_with_restarts(&prob, opts, 0) {
            Ok(s) => s,
            Err(e) => {
                messages.push(format!("{}: {e}", structure.as_str()));
                out.attempts.push(failed(e.to_string()));
                continue;
            }
        };
        let a = assess(cfg, dynm, &prob, &sol);
        out.attempts.push(Attempt {
            structure,
            status: sol.status,
            feasible: a.feasible,
            landing_mass_kg: a.landing_mass_kg,
            iterations: sol.iterations,
            time_s: t0.elapsed().as_secs_f64(),
            message: sol.message.clone(),
        });
        let better = best
            .as_ref()
            .is_none_or(|(_, bs, ba)| better_assessed((&sol, &a), (bs, ba)));
        if opts.margin_problem {
            tried.push((prob.clone(), sol.to_guess()));
        }
        if better {
            best = Some((prob, sol, a));
        }
    }
    let mut kept = None;
    if let Some(b) = best {
        // iterations of the kept solve and of every refinement pass
        let mut iterations = b.1.iterations;
        let (prob, sol, a) = if b.2.feasible && opts.mesh_refinements > 0 {
            let (p, s, a, mut passes) = super::refine::refine(cfg, dynm, opts, b);
            iterations += passes.iter().map(|a| a.iterations).sum::<usize>();
            out.attempts.append(&mut passes);
            (p, s, a)
        } else {
            b
        };
        let (without, mut tries) =
            entry_burn_dropped(cfg, dynm, opts, (&prob, &sol, &a), &mut build);
        iterations += tries.iter().map(|a| a.iterations).sum::<usize>();
        out.attempts.append(&mut tries);
        let (prob, sol, a) = without.unwrap_or((prob, sol, a));
        out.structure = Some(prob.structure);
        out.status = sol.status;
        out.message = sol.message.clone();
        out.feasible = a.feasible;
        out.landing_mass_kg = a.landing_mass_kg;
        out.propellant_kg = m0 - a.landing_mass_kg;
        out.margin_kg = a.landing_mass_kg - cfg.vehicle.dry_mass_kg;
        out.phase_names = sol.phases.iter().map(|p| p.name.clone()).collect();
        out.phase_durations_s = sol.phases.iter().map(|p| p.duration).collect();
        out.peak_loads = a.peak;
        out.peak_loads_ballistic = a.peak_ballistic;
        out.max_path_violation_fraction = a.violation;
        out.min_altitude_m = a.min_altitude_m;
        out.touchdown = a.touchdown;
        out.iterations = iterations;
        out.solution = Some(sol);
        out.phases = prob.phases.clone();
        if !out.feasible && opts.margin_problem {
            // the margin problem of every structure (an unbraked entry may break the load
            // limits whatever the mass: only the other structure has a shortfall then); the
            // smallest converged minimum MECO mass is the margin
            let mut found: Option<(f64, RecoverySolution, RecoveryProblem)> = None;
            let mut notes = Vec::new();
            for (p, g) in &tried {
                let mut cand = out.clone();
                shortfall(cfg, dynm, opts, p, g, &mut cand);
                out.iterations = cand.iterations;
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
                    out = c;
                    kept = Some(p);
                }
                None => {
                    out.message = format!("{}; {}", out.message, notes.join("; "));
                }
            }
        }
        if kept.is_none() {
            kept = Some(prob);
        }
    } else {
        out.message = messages.join("; ");
    }
    out.time_s = start.elapsed().as_secs_f64();
    (out, kept)
}

/// The ranking of two assessed solutions of [`solve_structures`]: feasible first, then
/// converged (`optimal`), then the heavier landing mass.
fn better_assessed(new: (&OcpSolution, &Assessment), old: (&OcpSolution, &Assessment)) -> bool {
    let key = |s: &OcpSolution, a: &Assessment| (a.feasible, s.status == Status::Optimal);
    let (kn, ko) = (key(new.0, new.1), key(old.0, old.1));
    kn > ko || (kn == ko && new.1.landing_mass_kg > old.1.landing_mass_kg)
}

/// Relative tolerance on "the entry burn lasts its minimum duration" in
/// [`entry_burn_dropped`].
const AT_MINIMUM_REL: f64 = 1e-3;

/// The structure without an entry burn, solved from a feasible with-entry-burn optimum whose
/// entry burn lasts its minimum duration (`solver.entry_burn_min_s`, within 0.1 %).
///
/// An entry burn held at its minimum duration is one the optimum would shorten further if it
/// could (the bound is active): the burn is not needed for the loads, and the structure
/// without it is the natural candidate — but from the guidance law its solve can end falsely
/// "locally infeasible" (the interior point's restoration). Measured on the RTLS nominal case
/// (1700 m/s, 70°, 35 km): with an entry burn of 1.00 s, 1571.47 kg; from the guidance law the
/// structure without ended locally infeasible (138 iterations), but from the with-entry-burn
/// optimum it converged to 1577.66 kg (optimal, every re-propagated limit within the
/// refinement tolerance; 332 iterations, 3.7 s). In the session-6 paper study (solved before
/// this step), 104 of the 105 RTLS samples that kept an entry burn had it at its 1 s minimum;
/// 5 of 237 DRL.
///
/// With [`RecoveryOptions::entry_burn_shrink_s`] (RTLS: 0.3, 0.1, 0.03 s) the optimum is first
/// continued to shorter burns: the same problem with the burn's minimum duration lowered to
/// each value in turn, solved warm from the last (interior point, [`SqpSettings::warm_start`];
/// the continuation stops at the first solve that does not end `optimal`). The guess is then
/// the (shrunk) optimum's own trajectory with the entry burn merged into the following coast
/// ([`merge_entry_burn`]: continuous in time and state, only the burn's thrust missing — 0.03 s
/// of it instead of 1 s), on the optimum's (refined) meshes; the solve is the interior point
/// warm, then, when that does not end `optimal`, as the refinement passes are
/// ([`RecoveryOptions::refine_sqp_iterations`] Sℓ1QP iterations, then the interior point
/// warm); when neither ends `optimal` (or without a continuation), the original optimum's 1 s
/// burn is merged instead and solved as the refinement passes are. The result is then refined
/// like any other ([`super::refine`]). (Measured on the session-10 paper study, each fallback
/// alone: without the last, sample 73's continuation stopped at 0.3 s, its solve without the
/// burn reached the iteration limit, and it kept a 1 s burn 10.8 kg lighter than the burn
/// dropped at once gives; without the middle one, sample 36 kept a 1 s burn 10.8 kg lighter
/// than the shrunk burn's Sℓ1QP-led solve without it.)
///
/// Why the continuation (measured on the six RTLS nominal solves of
/// `recovery_checks::rtls_perturbed_guesses_agree_after_refinement`, session 10): the six reach
/// the same with-entry-burn optimum (1571.4694 kg, to 1e-4 kg), but dropping its 1 s burn at
/// once and solving from there (Sℓ1QP lead, then the interior point) is sensitive to the last
/// digits of that optimum: the six ended at 1577.6588, 1577.6600 (×2), 1577.7955 and
/// 1577.7850 kg (×2), 0.137 kg apart, on the same mesh — different KKT points, the path from
/// a start 30 m/s off the dynamics deciding. Continued to 0.03 s first, the six end at
/// 1577.6032 … 1577.6585 kg (0.055 kg apart; about 5 s more per solve). (Before the session-8
/// SQP lead: the burn's phase simply removed, a 1 s gap in the guess, the interior point alone
/// converged from 4 of the 6 optima, "locally infeasible" from the other 2.) The result
/// replaces the kept one only when it is better by
/// [`better_assessed`]. The reverse (an entry burn added to an optimum without one) is not
/// tried: the with-entry-burn structure's guidance-law solve has not shown the false
/// infeasibility. Returns the result (if better) and the attempts made (none when the
/// conditions do not hold or the problem cannot be built).
#[allow(clippy::type_complexity)]
fn entry_burn_dropped(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    kept: (&RecoveryProblem, &OcpSolution, &Assessment),
    build: &mut impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
) -> (
    Option<(RecoveryProblem, OcpSolution, Assessment)>,
    Vec<Attempt>,
) {
    let (kprob, ksol, ka) = kept;
    let mut attempts = Vec::new();
    let at_minimum = ksol.phases.iter().position(|p| {
        p.name == ENTRY_BURN_PHASE
            && p.duration <= opts.entry_burn_min_s * (1.0 + AT_MINIMUM_REL) + 1e-9
    });
    let Some(k) = at_minimum else {
        return (None, attempts);
    };
    if kprob.structure != Structure::WithEntryBurn
        || !ka.feasible
        || !opts.structures.contains(&Structure::WithoutEntryBurn)
    {
        return (None, attempts);
    }
    let t0 = Instant::now();
    let Ok(prob) = build(Structure::WithoutEntryBurn) else {
        return (None, attempts);
    };
    if prob.ocp.phases.len() + 1 != kprob.ocp.phases.len() {
        return (None, attempts);
    }
    // continuation: the burn shrunk through `entry_burn_shrink_s` (each solve warm from the
    // last, on the same meshes), so that dropping it leaves only a small defect
    let mut o = opts.clone();
    o.sqp.warm_start = true;
    let mut shrunk: Option<(OcpSolution, f64)> = None;
    let mut shrink_iterations = 0;
    for &d in &opts.entry_burn_shrink_s {
        let mut p = kprob.clone();
        p.ocp.phases[k].duration_lower = d;
        p.guess = shrunk.as_ref().map_or(ksol, |s| &s.0).to_guess();
        match solve_with_restarts(&p, &o, 0) {
            Ok(s) => {
                shrink_iterations += s.iterations;
                if s.status != Status::Optimal {
                    break;
                }
                shrunk = Some((s, d));
            }
            Err(_) => break,
        }
    }
    // the structure without, its guess the optimum `from` with the burn merged into the coast
    let merged = |from: &OcpSolution| {
        let mut p = prob.clone();
        let (guess, coast_mesh) =
            merge_entry_burn(&from.to_guess(), k, &kprob.ocp.phases[k + 1].mesh);
        p.guess = guess;
        for (i, ph) in p.ocp.phases.iter_mut().enumerate() {
            ph.mesh = match i.cmp(&k) {
                std::cmp::Ordering::Less => kprob.ocp.phases[i].mesh.clone(),
                std::cmp::Ordering::Equal => coast_mesh.clone(),
                std::cmp::Ordering::Greater => kprob.ocp.phases[i + 1].mesh.clone(),
            };
        }
        p
    };
    let mut what = format!(
        "from the {} optimum (entry burn at its {:.2} s minimum)",
        kprob.structure.as_str(),
        opts.entry_burn_min_s
    );
    // from the shrunk burn the interior point alone, then after the refinement passes' Sℓ1QP
    // lead; when there is no shrunk burn or neither ends optimal, the burn dropped at once and
    // the lead first
    let mut extra_iterations = shrink_iterations;
    let mut solved = None;
    if let Some((from, d)) = &shrunk {
        let p = merged(from);
        for lead in [0, opts.refine_sqp_iterations] {
            match solve_with_restarts(&p, &o, lead) {
                Ok(r) if r.status == Status::Optimal => {
                    what = format!(
                        "from the {} optimum (entry burn at its {:.2} s minimum, shrunk to \
                         {d:.2} s)",
                        kprob.structure.as_str(),
                        opts.entry_burn_min_s
                    );
                    solved = Some((p, r));
                    break;
                }
                Ok(r) => extra_iterations += r.iterations,
                Err(_) => {}
            }
        }
    }
    if solved.is_none() && !opts.entry_burn_shrink_s.is_empty() {
        what = format!("{what}, dropped at once (the continuation did not converge)");
    }
    let solved = match solved {
        Some(pr) => Ok(pr),
        None => {
            let p = merged(ksol);
            solve_with_restarts(&p, &o, opts.refine_sqp_iterations).map(|r| (p, r))
        }
    };
    let (prob, sol) = match solved {
        Ok((p, mut s)) => {
            s.iterations += extra_iterations;
            (p, s)
        }
        Err(e) => {
            attempts.push(Attempt::failed(prob.structure, t0, format!("{what}: {e}")));
            return (None, attempts);
        }
    };
    let a = assess(cfg, dynm, &prob, &sol);
    attempts.push(Attempt {
        structure: prob.structure,
        status: sol.status,
        feasible: a.feasible,
        landing_mass_kg: a.landing_mass_kg,
        iterations: sol.iterations,
        time_s: t0.elapsed().as_secs_f64(),
        message: format!("{what}: {}", sol.message),
    });
    if !better_assessed((&sol, &a), (ksol, ka)) {
        return (None, attempts);
    }
    let (prob, sol, a) = if a.feasible && opts.mesh_refinements > 0 {
        let (p, s, a, passes) = super::refine::refine(cfg, dynm, opts, (prob, sol, a));
        attempts.extend(passes.into_iter().map(|mut p| {
            p.message = format!("{what}: {}", p.message);
            p
        }));
        (p, s, a)
    } else {
        (prob, sol, a)
    };
    let better = better_assessed((&sol, &a), (ksol, ka));
    (better.then_some((prob, sol, a)), attempts)
}

/// The guess of a with-entry-burn solution `g` without its entry-burn phase `k`: the burn's
/// samples become the start of the following coast (τ rescaled over the two durations, the
/// throttle dropped), so the guess stays continuous in time and state and only the burn's
/// thrust is missing (a defect in the first segment). Returns it and the coast's mesh
/// fractions: `coast_mesh` rescaled, its first segment extended over the burn.
fn merge_entry_burn(
    g: &crate::ocp::OcpGuess,
    k: usize,
    coast_mesh: &[f64],
) -> (crate::ocp::OcpGuess, Vec<f64>) {
    let mut out = g.clone();
    let burn = out.phases.remove(k);
    let coast = &mut out.phases[k];
    let total = burn.duration + coast.duration;
    let f = if total > 0.0 {
        burn.duration / total
    } else {
        0.0
    };
    let nu = coast.controls.first().map_or(0, Vec::len);
    let mut tau: Vec<f64> = burn.tau.iter().map(|t| t * f).collect();
    let mut states = burn.states.clone();
    let mut controls: Vec<Vec<f64>> = burn
        .controls
        .iter()
        .map(|u| u[..nu.min(u.len())].to_vec())
        .collect();
    tau.extend(coast.tau.iter().map(|t| f + t * (1.0 - f)));
    states.extend(coast.states.iter().cloned());
    controls.extend(coast.controls.iter().cloned());
    coast.duration = total;
    coast.tau = tau;
    coast.states = states;
    coast.controls = controls;
    let mut mesh: Vec<f64> = coast_mesh.iter().map(|s| s * (1.0 - f)).collect();
    if let Some(first) = mesh.first_mut() {
        *first += f;
    }
    (out, mesh)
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
/// solved as the structures of one recovery solve, the better kept, including the structure
/// without an entry burn solved from a with-entry-burn optimum at its minimum duration
/// ([`entry_burn_dropped`], when both structures are given).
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

    /// The entry burn merged into the coast: one phase fewer, the coast lasting both durations,
    /// its samples the burn's then the coast's on a non-decreasing τ (the burn's rescaled to its
    /// share), the throttle dropped, the states kept; the mesh still sums to 1, its first
    /// segment covering the burn.
    #[test]
    fn entry_burn_merges_into_the_following_coast() {
        use crate::ocp::{OcpGuess, PhaseGuess};
        let x = |v: f64| vec![v; 7];
        let phase = |d: f64, tau: Vec<f64>, nu: usize, x0: f64| PhaseGuess {
            duration: d,
            states: tau.iter().map(|t| x(x0 + t)).collect(),
            controls: tau.iter().map(|_| vec![0.5; nu]).collect(),
            tau,
        };
        let g = OcpGuess {
            phases: vec![
                phase(270.0, vec![0.0, 1.0], 3, 0.0),
                phase(2.0, vec![0.0, 0.5, 1.0], 4, 1.0),
                phase(198.0, vec![0.0, 0.5, 1.0], 3, 2.0),
                phase(3.0, vec![0.0, 1.0], 4, 3.0),
            ],
            parameters: vec![],
        };
        let (m, mesh) = merge_entry_burn(&g, 1, &[0.5, 0.25, 0.25]);
        assert_eq!(m.phases.len(), 3);
        let c = &m.phases[1];
        assert_eq!(c.duration, 200.0);
        let want = [0.0, 0.005, 0.01, 0.01, 0.505, 1.0];
        assert_eq!(c.tau.len(), want.len());
        assert!(c.tau.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!(c.tau.windows(2).all(|w| w[0] <= w[1]));
        assert!(c.controls.iter().all(|u| u.len() == 3));
        assert_eq!(c.states[0], x(1.0));
        assert_eq!(c.states[2], x(2.0));
        assert_eq!(c.states[5], x(3.0));
        assert_eq!(m.phases[2], g.phases[3]);
        assert!((mesh.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((mesh[0] - (0.01 + 0.99 * 0.5)).abs() < 1e-12);
        assert!((mesh[1] - 0.99 * 0.25).abs() < 1e-12);
    }
}
