//! Description of a multi-phase optimal control problem: phases with their own dynamics,
//! free durations, bounds, path constraints and scaling; event (boundary) constraints and a
//! Mayer objective on the phases' end points and static parameters.
//!
//! ```text
//!   minimise   Φ(e) + Σ_phases w_p Σ_j ‖U_{j+1} − U_j‖²          (Mayer + control regulariser)
//!   subject to ẋ⁽ᵖ⁾ = f⁽ᵖ⁾(x⁽ᵖ⁾, u⁽ᵖ⁾),  t ∈ [0, T_p]               (dynamics, per phase)
//!              cl⁽ᵖ⁾ ≤ c⁽ᵖ⁾(x, u) ≤ cu⁽ᵖ⁾                          (path constraints)
//!              x_lb ≤ x ≤ x_ub, u_lb ≤ u ≤ u_ub, T_lb ≤ T_p ≤ T_ub, p_lb ≤ p ≤ p_ub
//!              x⁽ᵖ⁾(0) = x⁽ᵖ⁻¹⁾(T_{p−1})                             (linkage, optional per phase)
//!              el ≤ e(x⁽ᵖ⁾(0), x⁽ᵖ⁾(T_p), u⁽ᵖ⁾(0), u⁽ᵖ⁾(T_p), T_p, p) ≤ eu  (events)
//! ```
//!
//! Physical values relate to the solver's non-dimensional variables by
//! `physical = shift + scale · scaled` (per state, control, duration and parameter, per phase:
//! a locally shifted and scaled variable); each constraint is divided by its scale, so with the
//! solver's feasibility tolerance ε a constraint meets the physical tolerance scale·ε.
//! Phases are autonomous (f does not depend on time explicitly); attitude (control) changes
//! between phases are instantaneous.

use std::sync::Arc;

use crate::nlp::EvalError;

/// Dynamics and path constraints of one phase. Jacobians are dense row-major:
/// `dfdx` is nx×nx, `dfdu` nx×nu, `dcdx` np×nx, `dcdu` np×nu.
///
/// Entries outside [`PhaseDynamics::dynamics_sparsity`] / [`PhaseDynamics::path_sparsity`]
/// are ignored (they must be zero). Returning non-finite values is allowed: the transcription
/// reports them as an evaluation failure and the solver rejects the step.
pub trait PhaseDynamics: Sync + Send {
    /// Number of states nx.
    fn nx(&self) -> usize;
    /// Number of controls nu (may be 0).
    fn nu(&self) -> usize;
    /// f(x, u) and its Jacobians.
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError>;
    /// Structurally non-zero entries of (∂f/∂x, ∂f/∂u), row-major. Default: dense.
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        (
            vec![true; self.nx() * self.nx()],
            vec![true; self.nx() * self.nu()],
        )
    }
    /// Number of path constraints np. Default 0.
    fn num_path(&self) -> usize {
        0
    }
    /// Path constraint values c(x, u) and Jacobians. Default: none.
    fn path(
        &self,
        _x: &[f64],
        _u: &[f64],
        _c: &mut [f64],
        _dcdx: &mut [f64],
        _dcdu: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }
    /// Structurally non-zero entries of (∂c/∂x, ∂c/∂u), row-major. Default: dense.
    fn path_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let np = self.num_path();
        (vec![true; np * self.nx()], vec![true; np * self.nu()])
    }
    /// f(x, u), the path constraints and both Jacobians in one call (the transcription's
    /// evaluation at a point); default: [`PhaseDynamics::eval`], then [`PhaseDynamics::path`]
    /// when there are path constraints.
    fn eval_with_path(
        &self,
        x: &[f64],
        u: &[f64],
        (f, dfdx, dfdu): (&mut [f64], &mut [f64], &mut [f64]),
        (c, dcdx, dcdu): (&mut [f64], &mut [f64], &mut [f64]),
    ) -> Result<(), EvalError> {
        self.eval(x, u, f, dfdx, dfdu)?;
        if self.num_path() > 0 {
            self.path(x, u, c, dcdx, dcdu)?;
        }
        Ok(())
    }
    /// The exact Hessian over z = (x, u) of `Σ_i w_i f_i(x, u) + Σ_i μ_i c_i(x, u)` (`w` of
    /// length nx, `mu` of length np), dense row-major (nx + nu)² into `out`; returns
    /// `Ok(false)` when the dynamics do not supply second derivatives (the default), and the
    /// transcription then differences the exact Jacobians.
    fn lagrangian_hessian(
        &self,
        _x: &[f64],
        _u: &[f64],
        _w: &[f64],
        _mu: &[f64],
        _out: &mut [f64],
    ) -> Result<bool, EvalError> {
        Ok(false)
    }
}

/// A variable an event function may depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventVar {
    /// State `index` at the start of `phase`.
    InitialState {
        /// Phase index.
        phase: usize,
        /// State component.
        index: usize,
    },
    /// State `index` at the end of `phase`.
    FinalState {
        /// Phase index.
        phase: usize,
        /// State component.
        index: usize,
    },
    /// Control `index` at the start of `phase`.
    InitialControl {
        /// Phase index.
        phase: usize,
        /// Control component.
        index: usize,
    },
    /// Control `index` at the end of `phase`.
    FinalControl {
        /// Phase index.
        phase: usize,
        /// Control component.
        index: usize,
    },
    /// Duration of `phase`.
    Duration {
        /// Phase index.
        phase: usize,
    },
    /// Static parameter `index`.
    Parameter {
        /// Parameter index.
        index: usize,
    },
}

/// A function of event variables (boundary conditions, objective), in physical units.
pub trait EventFunction: Sync + Send {
    /// The variables it depends on, in the order of `v` in [`EventFunction::eval`].
    fn vars(&self) -> Vec<EventVar>;
    /// Number of outputs.
    fn num_outputs(&self) -> usize;
    /// Values and dense Jacobian (num_outputs × vars, row-major).
    fn eval(&self, v: &[f64], out: &mut [f64], jac: &mut [f64]) -> Result<(), EvalError>;
}

/// A linear event function `out = Σ coef·var + constant` (one output): e.g. the objective
/// −m_f, or a difference of two end values.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearEvent {
    /// Terms (variable, coefficient).
    pub terms: Vec<(EventVar, f64)>,
    /// Constant term.
    pub constant: f64,
}

impl EventFunction for LinearEvent {
    fn vars(&self) -> Vec<EventVar> {
        self.terms.iter().map(|t| t.0).collect()
    }
    fn num_outputs(&self) -> usize {
        1
    }
    fn eval(&self, v: &[f64], out: &mut [f64], jac: &mut [f64]) -> Result<(), EvalError> {
        out[0] = self.constant + self.terms.iter().zip(v).map(|(t, x)| t.1 * x).sum::<f64>();
        for (j, t) in jac.iter_mut().zip(&self.terms) {
            *j = t.1;
        }
        Ok(())
    }
}

/// Affine map between a physical value and the solver's variable:
/// `physical = shift + scale · scaled`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// Shift (physical units).
    pub shift: f64,
    /// Scale (physical units per unit scaled), > 0.
    pub scale: f64,
}

impl Scaling {
    /// Identity scaling.
    pub const IDENTITY: Scaling = Scaling {
        shift: 0.0,
        scale: 1.0,
    };

    /// A scaling with the given shift and scale.
    pub fn new(shift: f64, scale: f64) -> Self {
        Self { shift, scale }
    }
    /// Scaled value of a physical value.
    pub fn to_scaled(&self, physical: f64) -> f64 {
        (physical - self.shift) / self.scale
    }
    /// Physical value of a scaled value.
    pub fn to_physical(&self, scaled: f64) -> f64 {
        self.shift + self.scale * scaled
    }
}

/// One phase.
#[derive(Clone)]
pub struct Phase {
    /// Name, for reports.
    pub name: String,
    /// Dynamics and path constraints.
    pub dynamics: Arc<dyn PhaseDynamics>,
    /// Segment lengths as fractions of the phase duration (positive, summing to 1).
    pub mesh: Vec<f64>,
    /// State bounds along the phase (physical).
    pub state_lower: Vec<f64>,
    /// State upper bounds.
    pub state_upper: Vec<f64>,
    /// Extra bounds on the initial state (intersected with the state bounds); equal bounds fix it.
    pub initial_state_lower: Vec<f64>,
    /// Initial state upper bounds.
    pub initial_state_upper: Vec<f64>,
    /// Extra bounds on the final state.
    pub final_state_lower: Vec<f64>,
    /// Final state upper bounds.
    pub final_state_upper: Vec<f64>,
    /// Control bounds.
    pub control_lower: Vec<f64>,
    /// Control upper bounds.
    pub control_upper: Vec<f64>,
    /// Duration lower bound (≥ 0; 0 lets the phase vanish).
    pub duration_lower: f64,
    /// Duration upper bound.
    pub duration_upper: f64,
    /// Path constraint lower bounds.
    pub path_lower: Vec<f64>,
    /// Path constraint upper bounds.
    pub path_upper: Vec<f64>,
    /// State scaling (per component).
    pub state_scaling: Vec<Scaling>,
    /// Control scaling.
    pub control_scaling: Vec<Scaling>,
    /// Duration scaling.
    pub duration_scaling: Scaling,
    /// Scale of the collocation defects per state component (default: the state scale).
    pub defect_scale: Vec<f64>,
    /// Scale of each path constraint.
    pub path_scale: Vec<f64>,
    /// Weight w of the control regulariser w Σ_j ‖U_{j+1} − U_j‖² over consecutive collocation
    /// points (scaled controls). Makes controls without effect (coasts, a vanishing phase)
    /// determined. Default 0.
    pub control_smoothing: f64,
    /// Enforce path constraints at segment midpoints too (default true).
    pub path_at_midpoints: bool,
    /// Also enforce the path constraints at interior points of every segment, on the
    /// quadratic interpolants of state and control through (x_k, x_m, x_{k+1}) at the given
    /// fractions θ ∈ (0, 1) of the segment (e.g. `[0.25, 0.75]`): a peak between the
    /// collocation points is caught. Default none.
    pub path_interior_fractions: Vec<f64>,
    /// Which path constraints are also bounded at the interior points (one flag per path
    /// constraint; empty: all). E.g. a normalisation ‖u‖² = 1 must hold at the collocation
    /// points only — the interpolant of unit vectors is not one.
    pub path_interior_rows: Vec<bool>,
    /// Which path constraints are bounded at the phase's first collocation point (one flag per
    /// path constraint; empty: all). A row that the previous phase already bounds at the same
    /// (linked) state, or that an event implies, is left free there: two identical active
    /// rows violate the linear independence of the active constraints (LICQ), which leaves
    /// their multipliers undetermined and slows the interior-point method down.
    pub path_rows_first: Vec<bool>,
    /// Which path constraints are bounded at the phase's last collocation point (as
    /// `path_rows_first`; e.g. the altitude ≥ 0 row at a touchdown that an event puts at
    /// altitude 0).
    pub path_rows_last: Vec<bool>,
    /// Add the continuity constraint x(0) = x_prev(T_prev) (default true; ignored for phase 0;
    /// both phases must have the same nx).
    pub link_to_previous: bool,
}

impl Phase {
    /// A phase with `segments` equal segments, unbounded states and controls, duration in
    /// [0, ∞), identity scaling, no regulariser, linked to the previous phase.
    pub fn new(name: impl Into<String>, dynamics: Arc<dyn PhaseDynamics>, segments: usize) -> Self {
        let nx = dynamics.nx();
        let nu = dynamics.nu();
        let np = dynamics.num_path();
        let inf = f64::INFINITY;
        Self {
            name: name.into(),
            mesh: vec![1.0 / segments.max(1) as f64; segments],
            state_lower: vec![-inf; nx],
            state_upper: vec![inf; nx],
            initial_state_lower: vec![-inf; nx],
            initial_state_upper: vec![inf; nx],
            final_state_lower: vec![-inf; nx],
            final_state_upper: vec![inf; nx],
            control_lower: vec![-inf; nu],
            control_upper: vec![inf; nu],
            duration_lower: 0.0,
            duration_upper: inf,
            path_lower: vec![-inf; np],
            path_upper: vec![inf; np],
            state_scaling: vec![Scaling::IDENTITY; nx],
            control_scaling: vec![Scaling::IDENTITY; nu],
            duration_scaling: Scaling::IDENTITY,
            defect_scale: vec![1.0; nx],
            path_scale: vec![1.0; np],
            control_smoothing: 0.0,
            path_at_midpoints: true,
            path_interior_fractions: Vec::new(),
            path_interior_rows: Vec::new(),
            path_rows_first: Vec::new(),
            path_rows_last: Vec::new(),
            link_to_previous: true,
            dynamics,
        }
    }

    /// Sets the state scaling and the defect scale to the same scales.
    pub fn with_state_scaling(mut self, scaling: Vec<Scaling>) -> Self {
        self.defect_scale = scaling.iter().map(|s| s.scale).collect();
        self.state_scaling = scaling;
        self
    }

    /// Fixes the initial state.
    pub fn with_initial_state(mut self, x0: &[f64]) -> Self {
        self.initial_state_lower = x0.to_vec();
        self.initial_state_upper = x0.to_vec();
        self
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.mesh.len()
    }
}

/// A static (time-independent) parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name.
    pub name: String,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Scaling.
    pub scaling: Scaling,
}

/// An event constraint el ≤ e(·) ≤ eu, each output divided by its scale.
#[derive(Clone)]
pub struct EventConstraint {
    /// Name, for reports.
    pub name: String,
    /// The function.
    pub function: Arc<dyn EventFunction>,
    /// Lower bounds (physical).
    pub lower: Vec<f64>,
    /// Upper bounds (physical).
    pub upper: Vec<f64>,
    /// Scale of each output.
    pub scale: Vec<f64>,
}

/// A multi-phase optimal control problem.
#[derive(Clone)]
pub struct Ocp {
    /// Phases in order.
    pub phases: Vec<Phase>,
    /// Static parameters.
    pub parameters: Vec<Parameter>,
    /// Event constraints.
    pub events: Vec<EventConstraint>,
    /// Mayer objective Φ (one output), minimised.
    pub objective: Arc<dyn EventFunction>,
    /// The solver minimises Φ / objective_scale (+ regularisers).
    pub objective_scale: f64,
}
