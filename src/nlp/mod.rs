//! A generic sparse NLP and its solver: Sℓ1QP (trust-region SQP on the ℓ1 exact penalty) with
//! convexified exact Hessians, whose elastic subproblems are convex QPs/SOCPs solved by
//! clarabel (Goulart & Chen 2024, "Clarabel: an interior-point solver for conic programs with
//! quadratic objectives").
//!
//! - [`problem`]: the [`Nlp`] trait (bounds, constraints with a fixed sparse Jacobian pattern,
//!   block-wise Hessian of the Lagrangian, optional second-order cones).
//! - [`SqpSolver`] with [`SqpSettings`]; the result [`NlpSolution`] with its [`Status`].
//! - [`ipm`]: an alternative primal-dual interior-point filter line-search solver
//!   ([`IpmSolver`], Wächter & Biegler 2006) for problems without cones, selected for the
//!   optimal-control layer by [`SqpSettings::method`] ([`NlpMethod`]).
//! - [`check`]: finite-difference checks of a problem's derivatives.
//!
//! The Hock–Schittkowski reference problems the solvers are tested and benchmarked on are test
//! fixtures (tests/fixtures/hs.rs), outside the library.
//!
//! Nothing here knows about rockets.

pub mod check;
#[cfg(test)]
#[path = "../../tests/fixtures/hs.rs"]
mod hs;
pub mod ipm;
pub mod problem;
mod qp;
pub mod settings;
pub mod solution;
mod sqp;

pub use ipm::{IpmSettings, IpmSolver};
pub use problem::{EvalError, HessianBlockShape, Nlp, SocConstraint};
pub use settings::{
    Convexification, IterationBudget, NlpMethod, SqpSettings, ITERATION_BUDGET_REACHED,
};
pub use solution::{NlpSolution, SolveStats, Status, WarmMultipliers};
pub use sqp::SqpSolver;

/// Errors for malformed problems (numerical outcomes are a [`Status`], never an error).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NlpError {
    /// A vector has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A value that must be finite is not.
    #[error("{what}: non-finite value at index {index}")]
    NonFinite {
        /// Which vector.
        what: &'static str,
        /// Index of the value.
        index: usize,
    },
    /// Bounds are NaN, crossed or infinite on the wrong side.
    #[error("{what} {index}: invalid bounds [{lower}, {upper}]")]
    Bounds {
        /// Variable or constraint.
        what: &'static str,
        /// Its index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The problem uses a feature the chosen solver does not support.
    #[error("unsupported problem: {0}")]
    Unsupported(String),
    /// A structure entry is out of range.
    #[error("{what} structure entry ({row}, {col}) out of range")]
    Structure {
        /// Which structure.
        what: &'static str,
        /// Row (or variable) index.
        row: usize,
        /// Column index.
        col: usize,
    },
}

/// Result type of the NLP layer.
pub type Result<T> = std::result::Result<T, NlpError>;
