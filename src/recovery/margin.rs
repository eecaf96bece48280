//! The feasibility margin on the infeasible side (SPEC §3): the minimum-MECO-mass problem.

use crate::config::Config;
use crate::dynamics::RecoveryDynamics;
use crate::nlp::Status;

use super::assess::assess;
use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::restarts::solve_with_restarts;
use super::solution::RecoverySolution;

/// The feasibility margin on the infeasible side (SPEC §3): minimise the MECO mass m₀ ≥ m_MECO
/// needed to land with m_f = m_dry, from the main problem's last iterate
/// ([`crate::ocp::variants::minimum_initial_value`]). A converged, assessed-feasible shortfall
/// solution sets `min_meco_mass_kg`, the margin m_MECO − m₀ (< 0) and the propellant
/// m₀ − m_dry, with status `optimal` and `feasible` false; its trajectory replaces the main
/// one. An m₀ at its lower bound means the main problem is feasible after all (a numerical
/// failure of the main solve): nothing is changed.
pub(crate) fn shortfall(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    prob: &RecoveryProblem,
    guess: &crate::ocp::OcpGuess,
    out: &mut RecoverySolution,
) {
    let m0 = cfg.vehicle.meco_mass_kg;
    let dry = cfg.vehicle.dry_mass_kg;
    let mut var: RecoveryProblem = prob.clone();
    var.ocp = crate::ocp::variants::minimum_initial_value(
        &prob.ocp,
        6,
        m0,
        4.0 * m0,
        dry,
        opts.objective_scale_kg,
    );
    // From the guidance-law guess first, then from the main problem's last iterate, each with
    // its mass history shifted up so that it ends at m_dry: ṁ does not depend on m, so the
    // shifted guess keeps its mass defects.
    let lift = |g: &crate::ocp::OcpGuess| {
        let mut g = g.clone();
        let end = g
            .phases
            .last()
            .and_then(|p| p.states.last())
            .map_or(dry, |x| x[6]);
        let dm = (dry - end).max(0.0);
        for p in &mut g.phases {
            for x in &mut p.states {
                x[6] += dm;
            }
        }
        g
    };
    let mut sol = None;
    for g in [lift(&prob.guess), lift(guess)] {
        var.guess = g;
        if let Ok(s) = solve_with_restarts(&var, opts, 0) {
            let ok = s.status == Status::Optimal;
            out.iterations += s.iterations;
            out.nlp_stats.add(&s.stats);
            sol = Some(s);
            if ok {
                break;
            }
        }
    }
    let Some(sol) = sol else {
        return;
    };
    let m_start = sol.phases[0].states[0][6];
    let a = assess(cfg, dynm, &var, &sol);
    // the touchdown/path checks of `assess`, the landing mass being m_dry by construction
    if sol.status == Status::Optimal && a.feasible && m_start > m0 + 1e-3 {
        out.status = Status::Optimal;
        out.message = format!(
            "main problem infeasible from {m0} kg; minimum MECO mass to land dry {m_start:.2} kg"
        );
        out.min_meco_mass_kg = m_start;
        out.margin_kg = m0 - m_start;
        out.propellant_kg = m_start - dry;
        out.landing_mass_kg = f64::NAN;
        out.phase_durations_s = sol.phases.iter().map(|p| p.duration).collect();
        out.peak_loads = a.peak;
        out.peak_loads_ballistic = a.peak_ballistic;
        out.max_path_violation_fraction = a.violation;
        out.min_altitude_m = a.min_altitude_m;
        out.touchdown = a.touchdown;
        out.solution = Some(sol);
    } else {
        out.message = format!(
            "{}; minimum-MECO-mass problem: {} ({})",
            out.message,
            sol.status.as_str(),
            sol.message
        );
    }
}
