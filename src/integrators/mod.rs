//! Explicit Runge–Kutta integrators for first-order ODE systems `x' = f(t, x)`, independent of
//! any dynamics.
//!
//! They serve three uses in mecomap (SPEC §3; seed 000 §3, which integrates with a fixed-step
//! third-order Bogacki–Shampine method inside the optimiser and verifies with a variable-step
//! Dormand–Prince 4(5) scheme):
//!
//! - first-guess propagation of guidance laws ([`dopri45`] with [`events`], e.g. "burn until the
//!   predicted impact point reaches the pad", "stop when the altitude crosses 0");
//! - the `mecomap propagate` command;
//! - the verification of optimal-control solutions: every collocation segment is re-propagated
//!   under the interpolated control with [`dopri45`] and compared with the collocated state.
//!
//! # Methods
//!
//! - [`rk3`]: Bogacki–Shampine 3(2) at fixed step (third order), seed 000's integrator inside
//!   its optimiser; mecomap's optimiser uses Hermite–Simpson collocation instead, and `rk3` is
//!   kept as a checked reference method (`tests/val_integrators.rs`).
//!   P. Bogacki and L. F. Shampine, "A 3(2) pair of Runge–Kutta formulas", *Appl. Math. Lett.*
//!   2(4), 321–325, 1989.
//! - [`dopri45`]: Dormand–Prince 5(4) (`DOPRI5`) with local extrapolation (the fifth-order
//!   solution is propagated), FSAL, PI step-size control and the fourth-order continuous
//!   extension (dense output).
//!   J. R. Dormand and P. J. Prince, "A family of embedded Runge–Kutta formulae",
//!   *J. Comput. Appl. Math.* 6(1), 19–26, 1980; E. Hairer, S. P. Nørsett and G. Wanner,
//!   *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993, §II.4 (step-size
//!   control, starting step), §II.5 and §II.6 (dense output, Shampine's coefficients).
//! - [`events`]: sign changes of event functions `g(t, x)` detected after each accepted step and
//!   located on the dense output by Brent's method (R. P. Brent, *Algorithms for Minimization
//!   without Derivatives*, Prentice-Hall 1973, ch. 4).
//!
//! # Conventions
//!
//! Time `t` is in the unit of the system (seconds for the mecomap dynamics, but a phase scaled
//! to unit time works the same), so step sizes carry no unit suffix. Integration backward in time
//! (`t1 < t0`) is supported by both integrators. Bad input (dimension mismatch, non-finite
//! initial data, invalid settings) is an [`IntegratorError`]; a failure during the integration
//! (step-size underflow, a non-finite right-hand side, the step limit) is a [`Status`] in the
//! returned solution, never a panic.

pub mod dopri45;
pub mod events;
pub mod rk3;

pub use dopri45::{Dopri45, Dopri45Settings, Solution, Tolerance};
pub use events::{Event, EventDirection, EventFn, EventRecord};
pub use rk3::{integrate_fixed, Bs3, FixedSolution};

use serde::{Deserialize, Serialize};

/// Errors of the integrators: invalid input or settings, detected before any step is taken, and
/// queries of a solution outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// A vector does not have the dimension of the system.
    #[error("{what} has length {got}, but the system dimension is {expected}")]
    DimensionMismatch {
        /// Which vector (e.g. "initial state", "per-component atol").
        what: &'static str,
        /// The system dimension.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFiniteInput {
        /// Which input (e.g. "t0", "initial state component 3").
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A setting is out of its admissible range.
    #[error("invalid integrator setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Name of the setting field.
        name: &'static str,
        /// The value received.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// A dense-output query outside the integrated interval.
    #[error("t = {t} is outside the integrated interval [{t_start}, {t_end}]")]
    OutOfRange {
        /// The requested time.
        t: f64,
        /// Start of the integrated interval.
        t_start: f64,
        /// End of the integrated interval (the final time reached).
        t_end: f64,
    },
    /// Dense output was requested but not recorded (`Dopri45Settings::dense_output = false`).
    #[error("dense output was not recorded (set `dense_output = true`)")]
    NoDenseOutput,
}

/// Result type of the integrators.
pub type Result<T> = std::result::Result<T, IntegratorError>;

/// A first-order ODE system `x' = f(t, x)` of fixed dimension.
///
/// Implemented by the mecomap dynamics; closures are wrapped in [`FnSystem`].
pub trait OdeSystem {
    /// Dimension of the state vector.
    fn dim(&self) -> usize;
    /// Writes `f(t, x)` into `dxdt` (both of length [`OdeSystem::dim`]).
    ///
    /// A value outside the model's domain should be signalled by writing NaN: the integrators
    /// then reduce the step and, if that does not help, stop with [`Status::NonFinite`].
    fn rhs(&self, t: f64, x: &[f64], dxdt: &mut [f64]);
}

impl<S: OdeSystem + ?Sized> OdeSystem for &S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&self, t: f64, x: &[f64], dxdt: &mut [f64]) {
        (**self).rhs(t, x, dxdt)
    }
}

/// Adapter making a closure `f(t, x, dxdt)` an [`OdeSystem`] of dimension `dim`.
#[derive(Debug, Clone, Copy)]
pub struct FnSystem<F> {
    /// Dimension of the state vector.
    pub dim: usize,
    /// The right-hand side `f(t, x, dxdt)`.
    pub f: F,
}

impl<F: Fn(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// Wraps the closure `f` as a system of dimension `dim`.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, x: &[f64], dxdt: &mut [f64]) {
        (self.f)(t, x, dxdt)
    }
}

/// How an integration ended. Every variant but [`Status::ReachedEnd`] and
/// [`Status::TerminalEvent`] is a failure; in all cases the solution holds the accepted steps
/// up to the point where it stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// The final time `t1` was reached.
    ReachedEnd,
    /// A terminal event stopped the integration.
    TerminalEvent {
        /// Index of the event in the slice passed to the integrator.
        index: usize,
    },
    /// The maximum number of attempted steps was reached before `t1`.
    MaxSteps,
    /// The step size fell below `h_min` or below the resolution of `t`.
    StepSizeUnderflow {
        /// Time at which the integration stopped.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// The right-hand side or the state became NaN or infinite and reducing the step did not
    /// help.
    NonFinite {
        /// Time of the last finite state (where the integration stopped).
        t: f64,
    },
}

impl Status {
    /// True for [`Status::ReachedEnd`] and [`Status::TerminalEvent`].
    pub fn is_success(&self) -> bool {
        matches!(self, Status::ReachedEnd | Status::TerminalEvent { .. })
    }
}

/// Counters of an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (error too large or non-finite stage values).
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side, including the starting-step heuristic.
    pub rhs_evaluations: usize,
}

/// Times and states at the accepted steps, stored contiguously (`states` is row-major,
/// `dim` values per time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    dim: usize,
    times: Vec<f64>,
    states: Vec<f64>,
}

impl Trajectory {
    /// An empty trajectory for states of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            times: Vec::new(),
            states: Vec::new(),
        }
    }

    /// An empty trajectory with room for `n` points.
    pub fn with_capacity(dim: usize, n: usize) -> Self {
        Self {
            dim,
            times: Vec::with_capacity(n),
            states: Vec::with_capacity(n * dim),
        }
    }

    /// Appends the point `(t, x)`.
    ///
    /// # Panics
    /// If `x.len() != self.dim()` (a programmer error).
    #[track_caller]
    pub fn push(&mut self, t: f64, x: &[f64]) {
        assert_eq!(x.len(), self.dim, "Trajectory::push: state dimension");
        self.times.push(t);
        self.states.extend_from_slice(x);
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there is no point.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The times, in integration order (decreasing for a backward integration).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// All states, row-major (`len() * dim()` values).
    pub fn states_flat(&self) -> &[f64] {
        &self.states
    }

    /// Time of point `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    #[track_caller]
    pub fn time(&self, i: usize) -> f64 {
        self.times[i]
    }

    /// State of point `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    #[track_caller]
    pub fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.dim..(i + 1) * self.dim]
    }

    /// The last point, if any.
    pub fn last(&self) -> Option<(f64, &[f64])> {
        let n = self.len();
        (n > 0).then(|| (self.times[n - 1], self.state(n - 1)))
    }

    /// Iterator over `(t, x)`.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        self.times
            .iter()
            .copied()
            .zip(self.states.chunks_exact(self.dim.max(1)))
    }
}

/// Checks the common inputs of an integration: dimension and finiteness of `t0`, `t1`, `x0`.
pub(crate) fn check_initial(dim: usize, t0: f64, x0: &[f64], t1: f64) -> Result<()> {
    if x0.len() != dim {
        return Err(IntegratorError::DimensionMismatch {
            what: "initial state",
            expected: dim,
            got: x0.len(),
        });
    }
    for (name, v) in [("t0", t0), ("t1", t1)] {
        if !v.is_finite() {
            return Err(IntegratorError::NonFiniteInput {
                what: name.to_string(),
                value: v,
            });
        }
    }
    if let Some((i, &v)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(IntegratorError::NonFiniteInput {
            what: format!("initial state component {i}"),
            value: v,
        });
    }
    Ok(())
}

/// True when every component is finite.
pub(crate) fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_storage_is_contiguous() {
        let mut tr = Trajectory::new(2);
        tr.push(0.0, &[1.0, 2.0]);
        tr.push(0.5, &[3.0, 4.0]);
        assert_eq!(tr.len(), 2);
        assert_eq!(tr.states_flat(), &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(tr.state(1), &[3.0, 4.0]);
        assert_eq!(tr.last(), Some((0.5, &[3.0, 4.0][..])));
        let pts: Vec<_> = tr.iter().collect();
        assert_eq!(pts[0], (0.0, &[1.0, 2.0][..]));
    }

    #[test]
    fn check_initial_rejects_bad_input() {
        assert!(matches!(
            check_initial(2, 0.0, &[1.0], 1.0),
            Err(IntegratorError::DimensionMismatch { got: 1, .. })
        ));
        assert!(matches!(
            check_initial(1, f64::NAN, &[1.0], 1.0),
            Err(IntegratorError::NonFiniteInput { .. })
        ));
        assert!(matches!(
            check_initial(2, 0.0, &[1.0, f64::INFINITY], 1.0),
            Err(IntegratorError::NonFiniteInput { .. })
        ));
        assert!(check_initial(1, 0.0, &[1.0], -1.0).is_ok());
    }

    #[test]
    fn status_serialises_with_tag() {
        let s = serde_json::to_string(&Status::TerminalEvent { index: 2 }).unwrap();
        assert_eq!(s, r#"{"status":"terminal_event","index":2}"#);
        assert!(!Status::MaxSteps.is_success());
    }
}
