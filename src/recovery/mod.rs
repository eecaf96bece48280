//! The recovery optimal-control problems (SPEC §3; seed 001 §4.1, Table 1).
//!
//! - [`phase`]: the [`crate::ocp::PhaseDynamics`] adapter over [`crate::dynamics`] with the
//!   path constraints.
//! - [`guess`]: first guesses from a guidance law propagated with Dormand–Prince 4(5).
//! - [`options`]: the options of a solve ([`RecoveryOptions`]).
//! - [`problem`]: the assembly of a transcribable problem from its phases (touchdown event,
//!   scaling, path rows, objective).
//! - [`assess`]: a solution in physical units against the SPEC §3 tolerances.
//! - [`pipeline`]: the solve of one MECO point (structures, restarts, mesh refinement).
//! - [`margin`]: the minimum-MECO-mass problem (the margin on the infeasible side).
//! - [`solution`]: the result of a solve ([`RecoverySolution`]) and the errors.
//! - [`drl`]: the downrange-landing problem and [`drl::solve_drl`].
//! - [`rtls`]: the return-to-launch-site problem and [`rtls::solve_rtls`]; its boost-back
//!   first guess is in [`rtls_guess`].
//! - [`refine`]: mesh refinement where the re-propagated loads exceed their limits.
//! - [`warm`]: warm starts from a solved neighbour ([`solve_recovery_warm`]).
//!
//! [`solve_recovery`] dispatches on the strategy of the MECO inputs.

pub mod assess;
pub mod drl;
pub mod guess;
pub mod margin;
pub mod options;
pub mod phase;
pub mod pipeline;
pub mod problem;
pub mod refine;
mod restarts;
pub mod rtls;
pub mod rtls_guess;
pub mod solution;
mod tighten;
pub mod warm;

pub use assess::{PeakLoads, TouchdownReport};
pub use drl::{solve_drl, solve_drl_with};
pub use options::{DrlOptions, RecoveryOptions};
pub use phase::{AttitudeMode, PathLimits, PathRow, RecoveryPhase};
pub use problem::{RecoveryProblem, TouchdownEvent};
pub use rtls::{solve_rtls, solve_rtls_with};
pub use solution::{Attempt, RecoveryError, RecoverySolution, Result, Structure};
pub use warm::{solve_recovery_warm, WarmPhase, WarmStart};

use std::sync::Arc;

use crate::config::{Config, Strategy};
use crate::dynamics::RecoveryDynamics;
use crate::meco::MecoInputs;

/// Solves the recovery problem of `inputs.strategy` ([`solve_rtls`] or [`solve_drl`]).
pub fn solve_recovery(cfg: &Config, inputs: &MecoInputs) -> Result<RecoverySolution> {
    match inputs.strategy {
        Strategy::Rtls => solve_rtls(cfg, inputs),
        Strategy::Drl => solve_drl(cfg, inputs),
    }
}

/// [`solve_recovery`] with explicit dynamics and options (build them with
/// [`RecoveryOptions::for_strategy`]: the RTLS problem wants
/// [`RecoveryOptions::rtls_from_config`]).
pub fn solve_recovery_with(
    cfg: &Config,
    inputs: &MecoInputs,
    dynm: &Arc<RecoveryDynamics>,
    opts: &RecoveryOptions,
) -> Result<RecoverySolution> {
    match inputs.strategy {
        Strategy::Rtls => solve_rtls_with(cfg, inputs, dynm, opts),
        Strategy::Drl => solve_drl_with(cfg, inputs, dynm, opts),
    }
}
