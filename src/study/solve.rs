//! The study's [`SampleSolver`]: one recovery solve per MECO sample (SPEC §3), turned into a
//! [`SolveRecord`] row of `solutions.csv` (SPEC §5).
//!
//! * The solve is [`crate::recovery::solve_recovery_with`] from the guidance-law first guess,
//!   with the batch's deadline passed to every SQP run as [`crate::nlp::SqpSettings::deadline`]
//!   (a solve that runs out of time ends with status `iteration_limit`, reason "time budget
//!   reached").
//! * `solver.starts_per_sample` > 1 solves every sample from that many first guesses (the
//!   guidance-law guess, then the multistart guesses below) within its deadline and keeps the
//!   best outcome: the recovery problems have several local optima.
//! * Warm starts: a record carries its solution as a [`crate::recovery::WarmStart`]
//!   ([`SolveRecord::warm_start`]); `solve(sample, Some(neighbour), _)` solves the sample with
//!   [`crate::recovery::solve_recovery_warm`] from it (the neighbour's structure only; the
//!   reason notes "warm start from sample N"); a neighbour without a stored solution gives a
//!   failed record with status [`STATUS_NO_WARM_START`] at once (a cold solve would only
//!   repeat the sample's first solve). The batch's polishing pass calls it. A warm start may
//!   spend [`WARM_ATTEMPT_ITERATIONS`] NLP iterations in all its solves
//!   ([`crate::nlp::IterationBudget`]); one that spends them is abandoned, whatever it
//!   reached, with a failed record (status `iteration_limit`), so that the batch solves the
//!   sample cold (first round) or tries its next restart.
//! * Retries (SPEC §3 "a point is called infeasible only after multistart"; seed 000)
//!   alternate the two kinds of restart: an odd attempt `k` warm-starts from the
//!   ((k + 1)/2)-th nearest solved neighbour when there is one with a solution (the nearest
//!   first: a neighbour's optimum is usually the closest guess there is); every other attempt
//!   re-solves from a guess whose guidance-law parameters — the entry-burn start altitude and
//!   the landing-burn thrust fraction — are the `k`-th point of a seeded Latin hypercube over
//!   their ranges ([`multistart_guidance`]; after the `starts_per_sample` starts of `solve`).
//! * The record's margin is m_f − m_dry for a feasible solve, and m_MECO − m₀,min when the
//!   main problem is infeasible and the minimum-MECO-mass problem converged (status
//!   `infeasible`, `feasible` false, SPEC §3); a point where neither converged keeps a NaN margin and counts
//!   as failed for the surrogate (its nearest-neighbour veto, [`super::fit`]).
//! * Every solution is re-propagated ([`crate::verify`]): the record's peak loads are those of
//!   the propagated trajectory (between the nodes too), with its largest defects and the heat
//!   load; a limit exceeded by more than `constraints.path_tol_fraction` between the nodes is
//!   stated in the reason (the solve stays feasible: its nodes meet the limits). The time
//!   history (1 s steps plus the collocation points) goes with the record.

use std::sync::Arc;
use std::time::Instant;

use crate::batch::SampleSolver;
use crate::config::{Config, Strategy};
use crate::dynamics::RecoveryDynamics;
use crate::meco::MecoInputs;
use crate::recovery::{RecoveryOptions, RecoverySolution};

use super::record::{phase_names, SolveProfile, SolveRecord, StrategyTag, Tagged};
use crate::batch::design::Sample;

/// Ranges of the guidance-law parameters the multistart varies: entry-burn start altitude, m
/// (RTLS: where the free attitude takes over from the base-first ballistic arc, the entry
/// burn vanishing), and landing-burn thrust fraction κ.
pub fn multistart_ranges(strategy: Strategy) -> [(f64, f64); 2] {
    match strategy {
        // the DRL vertex 2400 m/s, 80°, 80 km converges from an entry burn at 80 km, not from
        // 60 or 70 km
        Strategy::Drl => [(45_000.0, 90_000.0), (0.6, 0.95)],
        Strategy::Rtls => [(60_000.0, 110_000.0), (0.6, 0.95)],
    }
}

/// The NLP iterations a warm start from a solved neighbour may spend, in all its solves (the
/// main solve, its restarts, the mesh refinement and the tightened phase), before it is
/// abandoned and the sample is solved cold ([`crate::batch::SampleSolver::solve_from_parent`]).
/// An iteration count, not a time, so that the study's results do not depend on the machine's
/// load. Measured on the DRL design of `configs/refine_drl.toml` (`docs/performance.md`): the
/// warm solves kept take a median of 408 iterations and ten of 174 more than 1500, while the
/// warm attempts that ended unsettled took 16–237 s each before their cold solve (2–74 s).
pub const WARM_ATTEMPT_ITERATIONS: usize = 1500;

/// Number of multistart points drawn (attempt k uses point k − 1 modulo this).
pub const MULTISTART_POINTS: usize = 8;

/// The guidance parameters of multistart attempt `attempt` (1-based) of `strategy`: a centred,
/// seeded Latin hypercube of [`MULTISTART_POINTS`] points over [`multistart_ranges`] (seed
/// `seed`), point `attempt − 1`.
pub fn multistart_guidance(seed: u64, attempt: usize, strategy: Strategy) -> [f64; 2] {
    use mecomap_sampling::{Lhs, LhsKind};
    let n = MULTISTART_POINTS;
    let pts = Lhs::new(n, 2)
        .kind(LhsKind::Centred)
        .seed(seed)
        .build()
        .unwrap_or_default();
    let p = pts
        .get((attempt.max(1) - 1) % n)
        .cloned()
        .unwrap_or_else(|| vec![0.5, 0.5]);
    let mut out = [0.0; 2];
    for (k, (lo, hi)) in multistart_ranges(strategy).iter().enumerate() {
        out[k] = lo + p[k] * (hi - lo);
    }
    out
}

/// The recovery options of multistart attempt `attempt` of `strategy`
/// ([`RecoveryOptions::for_strategy`]; attempt 0: the guidance-law defaults, otherwise the
/// guidance parameters of [`multistart_guidance`] with the study seed).
pub fn multistart_options(cfg: &Config, strategy: Strategy, attempt: usize) -> RecoveryOptions {
    let mut opts = RecoveryOptions::for_strategy(cfg, strategy);
    if attempt > 0 {
        let [h, kappa] = multistart_guidance(cfg.study.seed, attempt, strategy);
        opts.guidance.entry_burn_start_altitude_m = h;
        opts.guidance.landing_thrust_fraction = kappa;
    }
    opts
}

/// Status of a warm-start solve whose neighbour carries no stored solution.
pub const STATUS_NO_WARM_START: &str = "no_warm_start";

/// Status of a sample whose MECO condition the MECO model refuses (an RTLS downrange below
/// the smallest one reachable from the pad's latitude, say): no solve was attempted.
pub const STATUS_INVALID_INPUT: &str = "invalid_input";

/// Solves the samples of one strategy (`T`).
pub struct StudySolver<T: StrategyTag> {
    cfg: Config,
    dynm: Arc<RecoveryDynamics>,
    /// The NLP iterations a warm start may spend ([`WARM_ATTEMPT_ITERATIONS`]).
    warm_iterations: usize,
    _tag: std::marker::PhantomData<T>,
}

impl<T: StrategyTag> StudySolver<T> {
    /// A solver for the configuration (builds the dynamics with its aerodynamic tables).
    pub fn new(cfg: &Config) -> Result<Self, crate::aero::AeroError> {
        Ok(Self {
            cfg: cfg.clone(),
            dynm: Arc::new(crate::dynamics::RecoveryDynamics::from_config(cfg)?),
            warm_iterations: WARM_ATTEMPT_ITERATIONS,
            _tag: std::marker::PhantomData,
        })
    }

    /// The same solver with another budget for each warm start (default
    /// [`WARM_ATTEMPT_ITERATIONS`]).
    pub fn with_warm_iterations(mut self, iterations: usize) -> Self {
        self.warm_iterations = iterations;
        self
    }

    fn solve_with(&self, sample: &Sample, deadline: Instant, attempt: usize) -> Tagged<T> {
        let inputs = self.inputs(sample);
        let mut opts = multistart_options(&self.cfg, T::STRATEGY, attempt);
        opts.set_deadline(deadline);
        let t0 = Instant::now();
        let res = crate::recovery::solve_recovery_with(&self.cfg, &inputs, &self.dynm, &opts);
        let note = (attempt > 0 && self.cfg.solver.starts_per_sample <= 1)
            .then(|| format!("multistart attempt {attempt}"));
        Tagged::new(self.finish(sample, res, t0, note))
    }

    /// Solve `sample` warm-started from the record `warm` of a neighbour (`None` when it has
    /// no warm start).
    fn solve_warm(
        &self,
        sample: &Sample,
        warm: &SolveRecord,
        deadline: Instant,
    ) -> Option<Tagged<T>> {
        let ws = warm.warm_start.as_ref()?;
        let inputs = self.inputs(sample);
        let mut opts = RecoveryOptions::for_strategy(&self.cfg, T::STRATEGY);
        opts.set_deadline(deadline);
        let budget = crate::nlp::IterationBudget::new(self.warm_iterations);
        opts.sqp.iteration_budget = Some(budget.clone());
        let t0 = Instant::now();
        let res = crate::recovery::solve_recovery_warm(&self.cfg, &inputs, &self.dynm, &opts, ws);
        if budget.spent() {
            // abandoned whatever it reached: the batch then solves the sample cold
            let failed = SolveRecord::failed(
                sample.id,
                crate::nlp::Status::IterationLimit.as_str(),
                &format!(
                    "warm start from sample {}: {} NLP iterations spent, abandoned",
                    warm.id, self.warm_iterations
                ),
            );
            return Some(Tagged::new(self.stamp(sample, failed, t0, None)));
        }
        let note = Some(format!("warm start from sample {}", warm.id));
        Some(Tagged::new(self.finish(sample, res, t0, note)))
    }

    fn inputs(&self, sample: &Sample) -> MecoInputs {
        MecoInputs {
            strategy: T::STRATEGY,
            velocity_m_s: sample.velocity_m_s,
            fpa_deg: sample.fpa_deg,
            third: sample.third,
        }
    }

    /// The record of a solve started at `t0`, with the sample's inputs and a note appended to
    /// the reason.
    fn finish(
        &self,
        sample: &Sample,
        res: crate::recovery::Result<RecoverySolution>,
        t0: Instant,
        note: Option<String>,
    ) -> SolveRecord {
        let rec = match res {
            Ok(sol) => record_of(&self.cfg, sample, &sol),
            // a MECO condition the model cannot represent (e.g. an RTLS downrange that the
            // pad's latitude cannot reach) is an input outside the model, not a solver failure
            Err(e @ crate::recovery::RecoveryError::Meco(_)) => {
                SolveRecord::failed(sample.id, STATUS_INVALID_INPUT, &e.to_string())
            }
            Err(e) => SolveRecord::failed(sample.id, "numerical_failure", &e.to_string()),
        };
        self.stamp(sample, rec, t0, note)
    }

    /// `rec` with the sample's id, kind and inputs, the time since `t0` and `note` appended to
    /// the reason.
    fn stamp(
        &self,
        sample: &Sample,
        mut rec: SolveRecord,
        t0: Instant,
        note: Option<String>,
    ) -> SolveRecord {
        rec.id = sample.id;
        rec.kind = sample.kind.as_str().to_string();
        rec.velocity_m_s = sample.velocity_m_s;
        rec.fpa_deg = sample.fpa_deg;
        rec.third = sample.third;
        rec.solve_time_s = t0.elapsed().as_secs_f64();
        if let Some(note) = note {
            rec.reason = if rec.reason.is_empty() {
                note
            } else {
                format!("{}; {note}", rec.reason)
            };
        }
        rec
    }
}

impl<T: StrategyTag> SampleSolver for StudySolver<T> {
    type Record = Tagged<T>;

    fn solve(&self, sample: &Sample, warm: Option<&Tagged<T>>, deadline: Instant) -> Tagged<T> {
        if let Some(w) = warm {
            // a neighbour without a stored solution (e.g. a journal of an older version):
            // a cold solve would repeat the sample's own first solve, so fail fast
            return self
                .solve_warm(sample, &w.record, deadline)
                .unwrap_or_else(|| {
                    Tagged::new(SolveRecord::failed(
                        sample.id,
                        STATUS_NO_WARM_START,
                        &format!(
                            "sample {} has no stored solution to warm-start from",
                            w.record.id
                        ),
                    ))
                });
        }
        let starts = self.cfg.solver.starts_per_sample.max(1) as usize;
        let t0 = Instant::now();
        let mut best = self.solve_with(sample, deadline, 0);
        let mut tried = 1;
        for k in 1..starts {
            if Instant::now() >= deadline {
                break;
            }
            let r = self.solve_with(sample, deadline, k);
            tried += 1;
            if better(&r.record, &best.record) {
                best = r;
            }
        }
        if starts > 1 {
            best.record.solve_time_s = t0.elapsed().as_secs_f64();
            let note = format!("best of {tried} starts");
            best.record.reason = if best.record.reason.is_empty() {
                note
            } else {
                format!("{}; {note}", best.record.reason)
            };
        }
        best
    }

    fn retry(
        &self,
        sample: &Sample,
        neighbours: &[&Tagged<T>],
        attempt: usize,
        deadline: Instant,
    ) -> Option<Tagged<T>> {
        // odd attempts: the ((k + 1)/2)-th nearest neighbour's solution, when there is one
        if attempt % 2 == 1 {
            if let Some(w) = neighbours.get((attempt - 1) / 2) {
                if let Some(r) = self.solve_warm(sample, &w.record, deadline) {
                    return Some(r);
                }
            }
        }
        // after the starts of `solve`, the next multistart guesses
        let offset = self.cfg.solver.starts_per_sample.max(1) as usize - 1;
        Some(self.solve_with(sample, deadline, attempt + offset))
    }
}

/// Whether record `a` is a better outcome than `b`: feasible before not, then a computed
/// margin before none, then the larger margin.
fn better(a: &SolveRecord, b: &SolveRecord) -> bool {
    let key = |r: &SolveRecord| (r.feasible, r.has_margin());
    let (ka, kb) = (key(a), key(b));
    ka > kb || (ka == kb && a.margin_kg > b.margin_kg)
}

/// The `solutions.csv` row of a recovery solution (inputs are filled in by the caller).
pub fn record_of(cfg: &Config, sample: &Sample, sol: &RecoverySolution) -> SolveRecord {
    let mut r = SolveRecord::failed(sample.id, sol.verdict(), "");
    // the shortfall (minimum-MECO-mass) problem solved: a computed, negative margin
    let shortfall = !sol.feasible && sol.min_meco_mass_kg.is_finite();
    if shortfall {
        r.reason = sol.message.clone();
        r.margin_kg = sol.margin_kg;
        r.propellant_kg = sol.propellant_kg;
        r.min_meco_mass_kg = sol.min_meco_mass_kg;
    } else if !sol.feasible {
        // no verdict: the solver's own status and reason
        r.reason = if sol.status == crate::nlp::Status::Optimal
            && !sol.message.contains("re-propagated")
        {
            "optimal: converged, but a constraint or the dry-mass floor is not met within \
             tolerance"
                .into()
        } else {
            format!("{}: {}", sol.status.as_str(), sol.message)
        };
    }
    r.feasible = sol.feasible;
    let m0 = cfg.vehicle.meco_mass_kg;
    let dry = cfg.vehicle.dry_mass_kg;
    if sol.feasible || shortfall {
        r.warm_start = crate::recovery::WarmStart::from_solution(sol);
    }
    if sol.feasible {
        r.landing_mass_kg = sol.landing_mass_kg;
        r.propellant_kg = m0 - sol.landing_mass_kg;
        r.margin_kg = sol.landing_mass_kg - dry;
    }
    r.structure = sol
        .flown_structure()
        .map(|s| s.as_str().to_string())
        .unwrap_or_default();
    // durations by phase name (a vanished entry burn is 0 s)
    let names = phase_names(sol.strategy);
    r.phase_durations_s = names
        .iter()
        .map(|n| {
            sol.phase_names
                .iter()
                .position(|p| canonical(p) == *n)
                .map(|k| sol.phase_durations_s[k])
                .unwrap_or(if sol.structure.is_some() {
                    0.0
                } else {
                    f64::NAN
                })
        })
        .collect();
    let pk = &sol.peak_loads;
    r.max_dynamic_pressure_pa = pk.dynamic_pressure_pa;
    r.max_heat_flux_w_m2 = pk.heat_flux_w_m2;
    r.max_axial_load_g = pk.axial_load_g;
    r.max_aoa_deg = pk.aoa_deg;
    r.node_max_dynamic_pressure_pa = pk.dynamic_pressure_pa;
    r.node_max_heat_flux_w_m2 = pk.heat_flux_w_m2;
    r.node_max_axial_load_g = pk.axial_load_g;
    r.node_max_aoa_deg = pk.aoa_deg;
    if !sol.feasible && !shortfall {
        // no landing point, no loads: the last iterate of a failed solve is not a trajectory
        r.iterations = sol.iterations as u32;
        r.profile = profile_of(sol, 0.0);
        return r;
    }
    let td = &sol.touchdown;
    r.landing_latitude_deg = td.latitude_deg;
    r.landing_longitude_deg = td.longitude_deg;
    r.landing_distance_from_launch_km = crate::earth::geodesy::great_circle_distance_m(
        cfg.landing.pad_latitude_deg,
        cfg.landing.pad_longitude_deg,
        td.latitude_deg,
        td.longitude_deg,
        cfg.environment.earth_radius_m,
    ) / 1000.0;
    r.iterations = sol.iterations as u32;
    r.boostback_dv_m_s = sol.boostback_dv_m_s;
    let tv = Instant::now();
    if let Some(s) = &sol.solution {
        r.constraint_violation = s.constraint_violation;
        r.kkt_residual = s.kkt_residual;
        r.tightening_gain_kg = sol.tightening_gain_kg;
        // re-propagation (SPEC §3): defects, and the peaks between the nodes
        match crate::verify::verify_solution(&sol.phases, s, &Default::default()) {
            Ok(v) => {
                r.max_position_defect_m = v.max_defects.position_m;
                r.max_velocity_defect_m_s = v.max_defects.velocity_m_s;
                r.max_mass_defect_kg = v.max_defects.mass_kg;
                r.heat_load_j_m2 = v.heat_load_j_m2;
                let p = &v.peaks_constrained;
                r.max_dynamic_pressure_pa = p.dynamic_pressure_pa.value;
                r.max_heat_flux_w_m2 = p.heat_flux_w_m2.value;
                r.max_axial_load_g = p.axial_load_g.value;
                r.max_aoa_deg = p.aoa_deg.value;
                r.max_trim_corridor_excess_deg = p.trim_corridor_excess_deg.value;
                r.flown_over_tolerance =
                    v.max_violation_fraction > cfg.constraints.path_tol_fraction;
                if r.flown_over_tolerance {
                    r.reason = format!(
                        "re-propagated: a path limit exceeded by {:.2} % between the nodes",
                        100.0 * v.max_violation_fraction
                    );
                }
            }
            Err(e) => r.reason = format!("re-propagation failed: {e}"),
        }
        if let Ok(t) = crate::verify::trajectory_table(&sol.phases, s, 1.0) {
            r.trajectory_csv = t.to_csv();
        }
    }
    r.profile = profile_of(sol, tv.elapsed().as_secs_f64());
    r
}

/// The [`SolveProfile`] of a solution whose record's re-propagation took `verify_s`.
fn profile_of(sol: &RecoverySolution, verify_s: f64) -> SolveProfile {
    let st = &sol.nlp_stats;
    let lin_s = st.time_qp_s.max(st.time_factor_s);
    let nlp_s = st.time_total_s;
    let eval_s = st.time_eval_s;
    let total_s = sol.time_s + verify_s;
    let verify_s = verify_s + sol.verify_time_s;
    let accounted = nlp_s + sol.guess_time_s + verify_s;
    SolveProfile {
        nlp_solves: st.nlp_solves,
        iterations: st.iterations,
        eval_values_jacobian_s: (eval_s - st.time_hessian_s).max(0.0),
        eval_hessian_s: st.time_hessian_s,
        kkt_factorisation_s: st.time_factor_s,
        kkt_solves_s: (lin_s - st.time_factor_s).max(0.0),
        restoration_s: st.time_restoration_s,
        nlp_other_s: (nlp_s - eval_s - lin_s).max(0.0),
        first_guess_s: sol.guess_time_s,
        repropagation_s: verify_s,
        orchestration_s: (total_s - accounted).max(0.0),
        total_s,
    }
}

/// The `solutions.csv` phase key of a solver phase name ("entry burn" → "entry_burn",
/// "ballistic arc" → "ballistic", "aerodynamic coast" → "aerodynamic", "boost-back burn" →
/// "boostback").
fn canonical(name: &str) -> &'static str {
    let n = name.to_ascii_lowercase();
    if n.contains("boost") {
        "boostback"
    } else if n.contains("ballistic") {
        "ballistic"
    } else if n.contains("entry") {
        "entry_burn"
    } else if n.contains("aero") {
        "aerodynamic"
    } else if n.contains("landing") {
        "landing_burn"
    } else {
        ""
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multistart_points_are_distinct_and_in_range() {
        let pts: Vec<[f64; 2]> = (1..=MULTISTART_POINTS)
            .map(|k| multistart_guidance(7, k, Strategy::Drl))
            .collect();
        for p in &pts {
            for (k, (lo, hi)) in multistart_ranges(Strategy::Drl).iter().enumerate() {
                assert!(p[k] > *lo && p[k] < *hi, "{p:?}");
            }
        }
        for i in 0..pts.len() {
            for j in 0..i {
                assert!(pts[i] != pts[j]);
            }
        }
        let g = |k| multistart_guidance(7, k, Strategy::Drl);
        assert_eq!(g(1), g(1));
        assert_eq!(g(1), g(1 + MULTISTART_POINTS));
    }

    #[test]
    fn phase_names_map_to_the_csv_keys() {
        assert_eq!(canonical("ballistic arc"), "ballistic");
        assert_eq!(canonical("entry burn"), "entry_burn");
        assert_eq!(canonical("aerodynamic coast"), "aerodynamic");
        assert_eq!(canonical("landing burn"), "landing_burn");
        assert_eq!(canonical("boost-back burn"), "boostback");
    }
}

#[cfg(test)]
mod better_tests {
    use super::*;

    #[test]
    fn better_prefers_feasible_then_margin_then_larger_margin() {
        let mut a = SolveRecord::failed(0, "optimal", "");
        let mut b = SolveRecord::failed(0, "infeasible", "");
        a.feasible = true;
        a.margin_kg = 600.0;
        assert!(better(&a, &b) && !better(&b, &a));
        b.feasible = true;
        b.status = "optimal".into();
        b.margin_kg = 610.0;
        assert!(better(&b, &a) && !better(&a, &b));
        let mut c = SolveRecord::failed(0, "optimal", "");
        c.margin_kg = -20.0; // a computed shortfall
        let d = SolveRecord::failed(0, "iteration_limit", "");
        assert!(better(&c, &d) && !better(&d, &c));
    }
}
