//! One recovery problem solved from its guess with its restarts: an optional Sℓ1QP lead, warm
//! restarts after a numerical failure, and the re-centring of an interior point stopped at its
//! iteration limit ([`solve_with_restarts`]).

use crate::nlp::Status;
use crate::ocp::{self, OcpSolution};

use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::solution::Result;

/// Solves a problem from its guess; when the solver stops with a numerical failure (the SQP:
/// also at the iteration limit), it is warm-started from its last iterate up to
/// `opts.warm_restarts` times (the interior point with its warm-start settings; for the SQP a
/// restart resets the trust region and the penalty, which its slow end game benefits from).
/// An interior point at its iteration limit is restarted once (with
/// [`RecoveryOptions::recentre_after_iteration_limit`]), from its last primal iterate
/// without its multipliers and from μ₀ = [`STALL_RESTART_MU`]: it stops there when it cycles
/// in a weakly determined direction (the placement of a short entry burn), and with the small
/// barrier and its own multipliers it cycles again (DRL 1741 m/s, 58.6°, 87.5 km: three times
/// 500 iterations), while re-centred it converges (DRL 1669.9 m/s, 50.3°, 84.2 km: 500 + 79
/// iterations to 1704.39 kg, where the multistart found 1664.91 kg). A solve stopped by the
/// time budget or its iteration budget is not restarted. Iterations and times add up.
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
        Some(l) => ocp::solve(&prob.ocp, &l.to_guess(), &opts.sqp)?.after(l),
        None => ocp::solve(&prob.ocp, &prob.guess, &opts.sqp)?,
    };
    // a restart continues from the last iterate: with the interior point's warm-start
    // settings (a small barrier), so that it does not leave the neighbourhood it reached
    let mut warm = opts.sqp.clone();
    warm.warm_start = true;
    warm.central_bound_multipliers = true;
    let sqp = opts.sqp.method == crate::nlp::NlpMethod::Sqp;
    let mut recentred = false;
    for _ in 0..opts.warm_restarts {
        let restart = match sol.status {
            Status::NumericalFailure => true,
            Status::IterationLimit => sqp,
            _ => false,
        };
        // an interior point at its iteration limit is re-centred once: from its last primal
        // iterate, without its multipliers, on the central path of a larger barrier
        let stalled = !sqp
            && opts.recentre_after_iteration_limit
            && sol.status == Status::IterationLimit
            && !recentred;
        // a solve stopped by the clock or by its iteration budget is not restarted
        if (!restart && !stalled) || opts.past_deadline() {
            break;
        }
        let mut g = sol.to_guess();
        let mut st = warm.clone();
        if stalled {
            recentred = true;
            g.multipliers = None;
            st.warm_start_mu = STALL_RESTART_MU;
        }
        sol = ocp::solve(&prob.ocp, &g, &st)?.after(&sol);
    }
    Ok(sol)
}

/// `again`, with the iterations and statistics of the attempt before it (`first`, when that
/// returned a solution) added ([`OcpSolution::after`]).
pub(crate) fn after_attempt(
    again: Result<OcpSolution>,
    first: Option<OcpSolution>,
) -> Result<OcpSolution> {
    again.map(|s| match &first {
        Some(f) => s.after(f),
        None => s,
    })
}

/// The initial barrier of the re-centring restart after an interior-point iteration limit.
const STALL_RESTART_MU: f64 = 1e-2;
