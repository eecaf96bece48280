//! The result of a recovery solve: its structure, every attempt, the kept solution and its
//! assessment in physical units, and the errors of malformed input.

use std::time::Instant;

use crate::config::Strategy;
use crate::meco::MecoError;
use crate::nlp::Status;
use crate::ocp::OcpSolution;

use super::assess::{PeakLoads, TouchdownReport};
pub use super::options::Structure;
use super::phase::RecoveryPhase;

/// Errors of the recovery problems (malformed input; numerical outcomes are statuses).
#[derive(Debug, thiserror::Error)]
pub enum RecoveryError {
    /// The MECO condition is invalid.
    #[error("MECO condition: {0}")]
    Meco(#[from] MecoError),
    /// The aerodynamic model could not be built.
    #[error("aerodynamics: {0}")]
    Aero(#[from] crate::aero::AeroError),
    /// The strategy does not match the solver.
    #[error("strategy: expected {expected}, got {got}")]
    Strategy {
        /// Expected strategy.
        expected: &'static str,
        /// Given strategy.
        got: &'static str,
    },
    /// The problem description was rejected by the transcription.
    #[error("optimal control problem: {0}")]
    Ocp(#[from] crate::ocp::OcpError),
    /// A warm start of a structure that `solver.structure` does not allow.
    #[error("warm start of structure {got}, but solver.structure allows only {allowed}")]
    Structure {
        /// The structure allowed.
        allowed: &'static str,
        /// The warm start's.
        got: &'static str,
    },
}

/// Result type of the recovery module.
pub type Result<T> = std::result::Result<T, RecoveryError>;

/// Summary of one structure's solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// Structure.
    pub structure: Structure,
    /// Solver status.
    pub status: Status,
    /// Feasible by the SPEC §3 criteria.
    pub feasible: bool,
    /// Landing mass, kg (NaN without a solution).
    pub landing_mass_kg: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// Status message.
    pub message: String,
    /// Statistics of the NLP solves of this attempt (all of them: restarts, leads).
    pub stats: crate::nlp::SolveStats,
}

impl Attempt {
    /// An attempt of `structure` that produced no solution (status `numerical_failure`, no
    /// landing mass, no iterations), started at `t0`.
    pub(crate) fn failed(structure: Structure, t0: Instant, message: String) -> Self {
        Self {
            structure,
            status: Status::NumericalFailure,
            feasible: false,
            landing_mass_kg: f64::NAN,
            iterations: 0,
            time_s: t0.elapsed().as_secs_f64(),
            message,
            stats: crate::nlp::SolveStats::default(),
        }
    }
}

/// The result of a recovery solve.
#[derive(Clone, Debug)]
pub struct RecoverySolution {
    /// Strategy.
    pub strategy: Strategy,
    /// The structure kept (`None` when nothing was solved).
    pub structure: Option<Structure>,
    /// Solver status of the kept solve.
    pub status: Status,
    /// Reason for the status.
    pub message: String,
    /// Converged, within every tolerance (SPEC §3) and m_f ≥ dry mass.
    pub feasible: bool,
    /// Landing mass m_f, kg.
    pub landing_mass_kg: f64,
    /// Propellant used, 2000 kg − m_f, kg.
    pub propellant_kg: f64,
    /// Margin m_f − m_dry, kg.
    pub margin_kg: f64,
    /// Phase names.
    pub phase_names: Vec<String>,
    /// Phase durations, s.
    pub phase_durations_s: Vec<f64>,
    /// Peak loads at the nodes of the constrained phases.
    pub peak_loads: PeakLoads,
    /// Peak loads at the nodes of the phases without load limits (the DRL ballistic arc, the
    /// RTLS boost-back).
    pub peak_loads_ballistic: PeakLoads,
    /// Largest path-constraint violation at the nodes, as a fraction of its limit (≤ 0:
    /// satisfied).
    pub max_path_violation_fraction: f64,
    /// Lowest altitude at the nodes, m.
    pub min_altitude_m: f64,
    /// Touchdown conditions.
    pub touchdown: TouchdownReport,
    /// RTLS: Δv of the boost-back burn, ∫ F/m dt (Simpson's rule on the collocation points),
    /// m/s; NaN for DRL or without a solution.
    pub boostback_dv_m_s: f64,
    /// SQP iterations of the kept solve.
    pub iterations: usize,
    /// Wall time of all solves (guesses included), s.
    pub time_s: f64,
    /// Every structure tried.
    pub attempts: Vec<Attempt>,
    /// The kept optimal-control solution.
    pub solution: Option<OcpSolution>,
    /// The landing mass gained by the tightened final phase (KKT tolerances a hundred times
    /// smaller per step down to 1e-8, warm from the optimum, on its mesh; [`super::tighten`]),
    /// kg: what the first stop left on the table; measured also when a step's solution is not
    /// kept (it exceeds a load limit between the path points after refinement). NaN when it
    /// did not run (no feasible optimum, or a tolerance at or below 1e-8) or its first step
    /// did not converge feasible.
    pub tightening_gain_kg: f64,
    /// Minimum MECO mass needed to land dry, kg, when the main problem is infeasible and the
    /// shortfall problem was solved (then `margin_kg` = m_MECO − this, negative); NaN
    /// otherwise.
    pub min_meco_mass_kg: f64,
    /// The phase models of the kept solution, in order (for re-propagation and the time
    /// history, [`crate::verify`]); empty without a solution.
    pub phases: Vec<RecoveryPhase>,
    /// Statistics of every NLP solve of this result (the attempts and the margin problem).
    pub nlp_stats: crate::nlp::SolveStats,
    /// Wall time of the first guesses (guidance-law propagation and problem assembly), s.
    pub guess_time_s: f64,
    /// Wall time of the re-propagations during the solve (the mesh refinement's), s.
    pub verify_time_s: f64,
}

/// An entry burn of at most this duration, s, has vanished: the optimum has none
/// ([`RecoverySolution::flown_structure`]).
pub const VANISHED_BURN_S: f64 = 0.01;

impl RecoverySolution {
    /// The structure the kept trajectory flies: [`Structure::WithoutEntryBurn`] also when the
    /// problem had an entry burn whose duration vanished (≤ [`VANISHED_BURN_S`]); `None`
    /// without a solution.
    pub fn flown_structure(&self) -> Option<Structure> {
        let vanished = self
            .phase_names
            .iter()
            .zip(&self.phase_durations_s)
            .any(|(n, d)| n == super::problem::ENTRY_BURN_PHASE && *d <= VANISHED_BURN_S);
        match self.structure {
            Some(Structure::WithEntryBurn) if vanished => Some(Structure::WithoutEntryBurn),
            s => s,
        }
    }

    /// The verdict about the MECO point (SPEC §3): `optimal` (a feasible optimum),
    /// `infeasible` (the margin problem converged: the vehicle cannot land from this point
    /// with its propellant) or `unknown` (no solve converged to either: the reason says why;
    /// never a verdict about the vehicle).
    pub fn verdict(&self) -> &'static str {
        if self.feasible {
            "optimal"
        } else if self.min_meco_mass_kg.is_finite() {
            "infeasible"
        } else {
            "unknown"
        }
    }

    /// An empty (unsolved) result of `strategy`.
    pub(crate) fn unsolved(strategy: Strategy) -> Self {
        Self {
            strategy,
            structure: None,
            status: Status::NumericalFailure,
            message: String::new(),
            feasible: false,
            landing_mass_kg: f64::NAN,
            propellant_kg: f64::NAN,
            margin_kg: f64::NAN,
            tightening_gain_kg: f64::NAN,
            phase_names: vec![],
            phase_durations_s: vec![],
            peak_loads: PeakLoads::nan(),
            peak_loads_ballistic: PeakLoads::nan(),
            max_path_violation_fraction: f64::NAN,
            min_altitude_m: f64::NAN,
            touchdown: TouchdownReport::nan(),
            boostback_dv_m_s: f64::NAN,
            iterations: 0,
            time_s: 0.0,
            attempts: vec![],
            solution: None,
            min_meco_mass_kg: f64::NAN,
            phases: vec![],
            nlp_stats: crate::nlp::SolveStats::default(),
            guess_time_s: 0.0,
            verify_time_s: 0.0,
        }
    }
}

/// True when recovery result `a` is better than `b`: feasible first, then with a computed
/// margin (infeasible side), then optimal, then the larger margin.
pub(crate) fn better_result(a: &RecoverySolution, b: &RecoverySolution) -> bool {
    let key = |s: &RecoverySolution| {
        (
            s.feasible,
            s.min_meco_mass_kg.is_finite(),
            s.status == Status::Optimal,
        )
    };
    let (ka, kb) = (key(a), key(b));
    let margin = |s: &RecoverySolution| {
        if s.margin_kg.is_finite() {
            s.margin_kg
        } else {
            f64::NEG_INFINITY
        }
    };
    ka > kb || (ka == kb && margin(a) > margin(b))
}
