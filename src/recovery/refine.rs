//! Mesh refinement driven by the re-propagated loads (issue #5: every path constraint must
//! hold on the re-propagated trajectory within 1 %).
//!
//! The transcription bounds the loads only at its path points (the collocation points, plus
//! the segment quarters where [`RecoveryOptions::interior_path_points`] asks for them). A load
//! peak between two path points is not bounded: near a smooth maximum the excess of the flown
//! trajectory over the bounded points grows with the square of their spacing,
//!
//! ```text
//!   e(h) ≈ |g''| h² / (8 g_max)        (g a load, h the spacing of the bounded points)
//! ```
//!
//! (the error of the linear interpolant of a C² function between two points, Burden & Faires,
//! *Numerical Analysis*, 9th ed., Thm. 3.3). Measured on the RTLS nominal case (24 coast
//! segments, no interior points): the axial load peaks at 7.95 g between two nodes 4 s apart
//! against 7.5 g at the nodes (+6.3 %).
//!
//! # The refinement loop
//!
//! After a structure's optimum is found, the solution is re-propagated segment by segment
//! ([`crate::verify::verify_solution`], Dormand–Prince under the interpolated control). Every
//! segment whose largest violation `peak/limit − 1` exceeds
//! [`RecoveryOptions::refine_violation_fraction`] (default 0.1 %, a tenth of the 1 % the issue
//! allows: below it the landing mass no longer moves by more than a few tenths of a kg, see
//! below) is split into `n` equal parts, and its neighbours, where their limit is within the
//! tolerance of active, into two (the peak moves when the problem is solved again),
//!
//! ```text
//!   n = clamp(⌈√(2 e / e_tol)⌉, 2, 4)       (e the segment's violation)
//! ```
//!
//! so that, by the h² law, the excess falls to about half the tolerance in one pass. The
//! problem is then solved again on the new mesh (the [`crate::ocp::Phase::mesh`] fractions)
//! from the previous optimum ([`guess_on_meshes`]) by the interior-point method: with
//! [`RecoveryOptions::refine_carried_multipliers`] (off by default) first with the optimum's
//! multipliers carried onto the new mesh ([`crate::ocp::carried_multipliers`], a primal-dual
//! warm start from μ₀ = 1e-5, at most [`CARRIED_MAX_ITERATIONS`] iterations); then, or when
//! that does not end feasible, from the primal point alone with the warm-start settings
//! (μ₀ = 1e-4, [`crate::nlp::SqpSettings::warm_start`], least-squares multipliers); then
//! once more from μ₀ = 1e-2, and then with
//! [`RecoveryOptions::refine_sqp_iterations`] Sℓ1QP iterations (default 10) first and the
//! interior-point method from their iterate. Measured on the RTLS nominal case (+6.33 %
//! before refinement): the interior-point method alone, cold or warm, ended locally
//! infeasible on the α rows of the split glide segments; the SQP alone converged (1572.41 kg,
//! +0.38 %) in 229 iterations, 38 s; SQP then cold interior point reached other local optima
//! pass after pass (1571.6–1575.3 kg, the violation going +1.8 → +3.6 → +0.7 %); SQP then
//! warm interior point: 1572.30 kg, +0.38 %, in 117 iterations, 3.8 s. The carried
//! multipliers start the dual iterates near the new optimum's: on `mecomap bench drl` the
//! 13 points took 3867 iterations in all with them against 6874 without, every landing mass
//! within 0.1 kg or heavier; but inside a study, where most samples start warm from a parent,
//! the paper study saved little and reached other local optima at a few DRL samples, and two
//! default tests (a tightened phase that then stalls, α between the path points) change
//! outcome, so the option stays off (`docs/performance.md`).
//!
//! The loop stops after [`RecoveryOptions::mesh_refinements`] passes, when no segment is above
//! the tolerance, when a phase would exceed [`MAX_SEGMENTS_PER_PHASE`] segments, or when a
//! refined solve does not end feasible (the attempt says why). Of the feasible solutions met,
//! [`choose`] keeps the finest-mesh one within 1 % on the re-propagated trajectory. Every pass
//! is an [`Attempt`] of the result (iterations, time, segments split).
//!
//! Measured with the default 0.1 % (release, `mecomap solve`): DRL nominal 1613.72 kg
//! (+0.14 %) → one pass → 1613.23 kg (+0.04 %), against 1612.95 kg (+0.04 %) with every
//! phase's segments doubled (0.28 kg apart; 0.77 kg without refinement); RTLS nominal
//! 1582.75 kg (+6.33 %) → two passes → 1571.47 kg (+0.04 %, defects 0.08 m, 0.05 m/s), its entry
//! burn at a 1 s minimum duration.

use crate::config::Config;
use crate::dynamics::RecoveryDynamics;
use crate::ocp::{OcpGuess, OcpSolution, PhaseGuess};
use crate::verify::{verify_solution, SegmentVerification, Verification};

use super::assess::{assess, Assessment};
use super::options::RecoveryOptions;
use super::problem::RecoveryProblem;
use super::restarts::{after_attempt, solve_with_restarts};
use super::solution::Attempt;

/// The initial barrier parameter of a refinement pass's first fallback (measured on RTLS
/// 1850 m/s, 75°, 35 km: where the warm solve (μ₀ = 1e-4) ended locally infeasible or at its
/// iteration limit, μ₀ = 1e-2 converged in 49–327 iterations, and the pass with the Sℓ1QP
/// lead took 34.1 s against 8.2 s in all).
const REFINE_FALLBACK_MU: f64 = 1e-2;

/// No phase is refined beyond this many segments.
pub const MAX_SEGMENTS_PER_PHASE: usize = 200;

/// The mesh fractions of one phase after splitting every segment of `segments` whose
/// violation exceeds `tol` (module docs); `None` when no segment needs it.
pub fn refined_mesh(mesh: &[f64], segments: &[SegmentVerification], tol: f64) -> Option<Vec<f64>> {
    let e = |k: usize| {
        segments
            .get(k)
            .map_or(f64::NAN, |s| s.max_violation_fraction)
    };
    let over = |k: usize| e(k).is_finite() && e(k) > tol;
    let mut out = Vec::with_capacity(mesh.len());
    let mut split = false;
    for (k, &sigma) in mesh.iter().enumerate() {
        let n = if over(k) {
            ((2.0 * e(k) / tol).sqrt().ceil() as usize).clamp(2, 4)
        } else if (k > 0 && over(k - 1)) || over(k + 1) {
            // a neighbour of a split segment whose limit is (nearly) active: the peak moves
            // when the problem is solved again
            if e(k) > -tol {
                2
            } else {
                1
            }
        } else {
            1
        };
        split |= n > 1;
        out.extend(std::iter::repeat_n(sigma / n as f64, n));
    }
    split.then_some(out)
}

/// The new meshes of every phase of `prob` from the verification `ver` of its solution, or
/// `None` when nothing is above `tol` or a phase would get too many segments.
fn refined_meshes(prob: &RecoveryProblem, ver: &Verification, tol: f64) -> Option<Vec<Vec<f64>>> {
    let mut any = false;
    let meshes: Vec<Vec<f64>> = prob
        .ocp
        .phases
        .iter()
        .zip(&ver.phases)
        .map(|(ph, pv)| match refined_mesh(&ph.mesh, &pv.segments, tol) {
            Some(m) => {
                any = true;
                m
            }
            None => ph.mesh.clone(),
        })
        .collect();
    (any && meshes.iter().all(|m| m.len() <= MAX_SEGMENTS_PER_PHASE)).then_some(meshes)
}

/// A guess on `meshes` from `sol` at the new collocation points (segment end points and
/// midpoints): the states from the solution's cubic Hermite interpolant (consistent with the
/// dynamics to the order of the scheme), the controls by linear interpolation between the
/// solution's collocation points. Not the quadratic control interpolant: that one overshoots
/// between points, and where the angle of attack rides its limit (RTLS: α = 14.9° along the
/// glide) it put the new points up to 15.5° — the interior-point method then ended locally
/// infeasible on those rows; a chord between two attitudes inside the cone α ≤ α_max stays
/// inside it (the cone is convex).
pub fn guess_on_meshes(sol: &OcpSolution, meshes: &[Vec<f64>]) -> OcpGuess {
    let old = sol.to_guess();
    let phases = sol
        .phases
        .iter()
        .zip(&old.phases)
        .zip(meshes)
        .map(|((ps, og), mesh)| {
            let mut tau = vec![0.0];
            let mut t = 0.0;
            for &s in mesh {
                tau.push(t + 0.5 * s);
                t += s;
                tau.push(t.min(1.0));
            }
            let at = |tau: f64| ps.start_time + tau * ps.duration;
            PhaseGuess {
                duration: ps.duration,
                states: tau.iter().map(|&x| ps.state_at(at(x))).collect(),
                controls: tau.iter().map(|&x| og.interpolate(x).1).collect(),
                tau,
            }
        })
        .collect();
    OcpGuess {
        phases,
        parameters: sol.parameters.clone(),
        multipliers: None,
    }
}

/// The smallest initial barrier of a refinement pass started from the previous optimum's
/// carried multipliers ([`carried_solve`]). Measured on `mecomap bench drl` (13 points, one
/// worker): 3867 iterations in all at 1e-5 against 4276 at 1e-7 (and 6874 without carried
/// multipliers); at 1e-7 one pass of 1650 m/s, 35°, 85 km cycled to its iteration limit.
const CARRIED_MU_MIN: f64 = 1e-5;

/// A refinement pass from the carried multipliers whose landing mass falls more than this
/// below the previous optimum's has left its basin (a pass moves the optimum by tenths of a
/// kg: the points the refinement adds bound the loads where the coarser mesh did not; on
/// `mecomap bench drl` every pass moved it by less than 1.5 kg), and the pass starts again
/// without them, kg.
const CARRIED_BASIN_KG: f64 = 2.0;

/// The iteration budget of a refinement pass started from the carried multipliers; beyond
/// it the pass starts again without them.
const CARRIED_MAX_ITERATIONS: usize = 150;

/// `next` (the problem of `prev` on a refined mesh, its guess `sol` on the new points)
/// solved once by the interior point from `sol`'s multipliers carried onto the new mesh
/// ([`crate::ocp::carried_multipliers`]), from μ₀ = the barrier they belong to, at least
/// [`CARRIED_MU_MIN`], within [`CARRIED_MAX_ITERATIONS`] iterations and without restarts;
/// `None` when [`RecoveryOptions::refine_carried_multipliers`] is off, the multipliers cannot
/// be carried or the method is the SQP.
fn carried_solve(
    next: &RecoveryProblem,
    opts: &RecoveryOptions,
    prev: &RecoveryProblem,
    sol: &OcpSolution,
) -> Option<crate::recovery::Result<OcpSolution>> {
    if !opts.refine_carried_multipliers || opts.sqp.method != crate::nlp::NlpMethod::InteriorPoint {
        return None;
    }
    let mut guess = next.guess.clone();
    guess.multipliers = Some(crate::ocp::carried_multipliers(&prev.ocp, sol, &next.ocp)?);
    let mut st = opts.sqp.clone();
    st.warm_dual_mu_min = CARRIED_MU_MIN;
    st.max_iterations = st.max_iterations.min(CARRIED_MAX_ITERATIONS);
    Some(crate::ocp::solve(&next.ocp, &guess, &st).map_err(Into::into))
}

/// The re-propagation of `sol` ([`verify_solution`] with the default settings) when every
/// segment reached its end, and its wall time, s.
pub(crate) fn repropagated(
    prob: &RecoveryProblem,
    sol: &OcpSolution,
) -> (Option<Verification>, f64) {
    let t0 = std::time::Instant::now();
    let v = verify_solution(&prob.phases, sol, &Default::default())
        .ok()
        .filter(Verification::complete);
    (v, t0.elapsed().as_secs_f64())
}

/// The outcome of [`refine`].
pub(crate) struct Refined {
    /// The kept problem, solution and assessment.
    pub kept: (RecoveryProblem, OcpSolution, Assessment),
    /// One attempt per pass.
    pub attempts: Vec<Attempt>,
    /// Wall time of the re-propagations, s.
    pub verify_time_s: f64,
    /// The kept solution's re-propagated load excess `peak/limit − 1` (NaN: not verified).
    pub violation: f64,
}

/// The refinement loop of the module docs on a feasible optimum `(prob, sol, a)`: returns the
/// last feasible problem, solution and assessment, and one [`Attempt`] per pass.
pub(crate) fn refine(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    first: (RecoveryProblem, OcpSolution, Assessment),
) -> Refined {
    let mut attempts = Vec::new();
    let tol = opts.refine_violation_fraction;
    let mut verify_time_s = 0.0;
    let mut violation = |prob: &RecoveryProblem, sol: &OcpSolution| {
        let (v, dt) = repropagated(prob, sol);
        verify_time_s += dt;
        v
    };
    // every feasible solution met, with its re-propagated violation (NaN: not verified)
    let mut met: Vec<((RecoveryProblem, OcpSolution, Assessment), f64)> = Vec::new();
    let mut current = first;
    for pass in 1..=opts.mesh_refinements + 1 {
        let t0 = std::time::Instant::now();
        let ver = violation(&current.0, &current.1);
        let v = ver.as_ref().map_or(f64::NAN, |v| v.max_violation_fraction);
        let (prob, sol) = (&current.0, &current.1);
        let meshes = match &ver {
            Some(ver) if v > tol && pass <= opts.mesh_refinements => refined_meshes(prob, ver, tol),
            _ => None,
        };
        let Some(meshes) = meshes.filter(|_| !opts.past_deadline()) else {
            met.push((current, v));
            break;
        };
        let before: usize = prob.ocp.phases.iter().map(|p| p.mesh.len()).sum();
        let after: usize = meshes.iter().map(Vec::len).sum();
        let mut next = prob.clone();
        next.guess = guess_on_meshes(sol, &meshes);
        for (ph, m) in next.ocp.phases.iter_mut().zip(meshes) {
            ph.mesh = m;
        }
        let mut attempt = Attempt::failed(prob.structure, t0, String::new());
        let what = format!(
            "mesh refinement {pass}: re-propagated violation {:+.2} % > {:.2} %, {before} → \
             {after} segments",
            100.0 * v,
            100.0 * tol
        );
        // from the previous optimum: the small barrier keeps the iterates in its basin
        let mut o = opts.clone();
        o.sqp.warm_start = true;
        o.sqp.central_bound_multipliers = true;
        let converged = |r: &crate::recovery::Result<OcpSolution>| {
            r.as_ref()
                .is_ok_and(|s| assess(cfg, dynm, &next, s).feasible)
        };
        // with the option, first from the previous optimum's multipliers carried onto the
        // new mesh, kept when it ends feasible in the previous optimum's basin
        let before_kg = current.2.landing_mass_kg;
        let in_basin = |r: &crate::recovery::Result<OcpSolution>| {
            r.as_ref().is_ok_and(|s| {
                let a = assess(cfg, dynm, &next, s);
                a.feasible && a.landing_mass_kg >= before_kg - CARRIED_BASIN_KG
            })
        };
        let mut solved = match carried_solve(&next, &o, prob, sol) {
            Some(r) if in_basin(&r) => r,
            first => after_attempt(
                solve_with_restarts(&next, &o, 0),
                first.and_then(|r| r.ok()),
            ),
        };
        if !converged(&solved) {
            // the first fallback: a larger barrier, whose central path keeps the iterates
            // farther from the bounds the new points start near
            let mut o2 = o.clone();
            o2.sqp.warm_start_mu = REFINE_FALLBACK_MU;
            solved = after_attempt(solve_with_restarts(&next, &o2, 0), solved.ok());
        }
        if !converged(&solved) && opts.refine_sqp_iterations > 0 {
            // the fallback: the Sℓ1QP lead, whose elastic subproblems cope with a start off
            // the constraints, then the interior point warm
            let lead = solve_with_restarts(&next, &o, opts.refine_sqp_iterations);
            solved = after_attempt(lead, solved.ok());
        }
        met.push((current, v));
        match solved {
            Ok(s) => {
                let a = assess(cfg, dynm, &next, &s);
                attempt.status = s.status;
                attempt.feasible = a.feasible;
                attempt.landing_mass_kg = a.landing_mass_kg;
                attempt.iterations = s.iterations;
                attempt.stats = s.stats.clone();
                attempt.message = format!("{what}: {}", s.message);
                attempt.time_s = t0.elapsed().as_secs_f64();
                attempts.push(attempt);
                if !a.feasible {
                    break;
                }
                current = (next, s, a);
            }
            Err(e) => {
                attempt.message = format!("{what}: {e}");
                attempt.time_s = t0.elapsed().as_secs_f64();
                attempts.push(attempt);
                break;
            }
        }
    }
    let vs: Vec<f64> = met.iter().map(|m| m.1).collect();
    let k = choose(&vs, ACCEPT_VIOLATION_FRACTION.max(tol));
    let (kept, violation) = met.swap_remove(k);
    Refined {
        kept,
        attempts,
        verify_time_s,
        violation,
    }
}

/// The re-propagated violation the issue allows (1 %); see [`choose`].
pub const ACCEPT_VIOLATION_FRACTION: f64 = 0.01;

/// Which of the feasible solutions met by the refinement (in order, coarsest mesh first) is
/// kept: the last one whose re-propagated violation is at most `accept` (the finest mesh that
/// meets the limits: its optimum is the most accurate, and the coarser ones are heavier only
/// by using the room between their path points); when none is, the smallest violation (a
/// re-solve on a finer mesh may reach another local optimum whose peaks sit in unrefined
/// segments, so the last is not always the best verified one).
pub fn choose(violations: &[f64], accept: f64) -> usize {
    let ok = |v: f64| v.is_finite() && v <= accept;
    if let Some(k) = violations.iter().rposition(|&v| ok(v)) {
        return k;
    }
    (0..violations.len())
        .min_by(|&i, &j| {
            let f = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
            f(violations[i]).total_cmp(&f(violations[j]))
        })
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::Defects;

    fn seg(k: usize, e: f64) -> SegmentVerification {
        SegmentVerification {
            segment: k,
            start_time_s: k as f64,
            end_time_s: k as f64 + 1.0,
            defects: Defects {
                position_m: 0.0,
                velocity_m_s: 0.0,
                mass_kg: 0.0,
            },
            propagated: true,
            max_violation_fraction: e,
        }
    }

    /// Only the segments above the tolerance are split, into 2–4 parts by the h² law, and the
    /// fractions still sum to one.
    #[test]
    fn segments_above_the_tolerance_are_split() {
        let mesh = vec![0.25; 4];
        let segs = [
            seg(0, -0.01),
            seg(1, 0.006),
            seg(2, 0.063),
            seg(3, f64::NAN),
        ];
        let m = refined_mesh(&mesh, &segs, 0.005).unwrap();
        // 0.6 %: ⌈√2.4⌉ = 2 parts; 6.3 %: ⌈√25.2⌉ = 6 → 4 parts
        assert_eq!(m.len(), 1 + 2 + 4 + 1);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(m[1], 0.125);
        assert_eq!(m[3], 0.0625);
        assert!(refined_mesh(&mesh, &[seg(0, -0.02), seg(1, -1.0)], 0.005).is_none());
    }

    /// The last solution within the accepted violation is kept, else the least violating.
    #[test]
    fn the_finest_acceptable_solution_is_kept() {
        assert_eq!(choose(&[0.06, 0.004, 0.008, 0.02], 0.01), 2);
        assert_eq!(choose(&[0.06, 0.03, f64::NAN, 0.02], 0.01), 3);
        assert_eq!(choose(&[0.002], 0.01), 0);
        assert_eq!(choose(&[f64::NAN], 0.01), 0);
    }
}
