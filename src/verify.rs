//! Verification of recovery solutions by re-propagation (SPEC §3, last paragraph; seed 000 §3:
//! "fixed-step RK3 inside the optimiser, Dormand–Prince RK45 to verify"), and the time history
//! of a solution (SPEC §5).
//!
//! # What is propagated
//!
//! Every collocation **segment** `[t_k, t_{k+1}]` of every phase is integrated on its own by
//! the adaptive Dormand–Prince 5(4) method of [`crate::integrators::dopri45`], starting from
//! the collocated node state `x_k`, with the phase's equations of motion
//! ([`RecoveryPhase::dynamics`], seed 001 eq. 1) and, as an eighth state, the stagnation heat
//! load `Q̇ = q̇(x)` (Sutton–Graves, SPEC §2.5). The segment defect is the difference between the
//! propagated end state and the next collocated node `x_{k+1}`:
//!
//! ```text
//!   Δr_k = ‖r(t_{k+1}; x_k) − r_{k+1}‖ (m),  Δv_k = ‖v(t_{k+1}; x_k) − v_{k+1}‖ (m/s),
//!   Δm_k = |m(t_{k+1}; x_k) − m_{k+1}| (kg).
//! ```
//!
//! Restarting every segment from its node measures the local error of the transcription (the
//! Hermite–Simpson scheme is the three-stage Lobatto IIIA method: local error O(h⁵), global
//! error O(h⁴); Betts 2010, *Practical Methods for Optimal Control and Estimation Using
//! Nonlinear Programming*, 2nd ed., §4.5–4.6), not the growth of an error along the whole
//! trajectory. A segment whose propagation fails (non-finite values, step-size underflow) is
//! reported in [`Verification::failures`] and makes the maximum defects of its phase and of the
//! whole solution NaN (unknown), never a smaller number.
//!
//! # Control interpolation
//!
//! Within a segment the control is the quadratic interpolant of the collocation solution
//! through `u_k`, `u_m`, `u_{k+1}` ([`PhaseSolution::control_at`]; Betts 2010 §4.6.4). The
//! attitude part is renormalised to unit length (`u/‖u‖`; the optimiser enforces ‖u‖ = 1 only
//! at the collocation points) and the throttle is clamped to the engine's
//! `[throttle_min, throttle_max]` (the quadratic may overshoot between points). In base-first
//! phases ([`AttitudeMode::BaseFirst`]) the attitude is `u = −v̂` of the propagated state; in
//! coasting phases the engines are off.
//!
//! # Loads
//!
//! Dynamic pressure, heat flux, axial load, angle of attack and altitude are evaluated on the
//! propagated trajectory (the integrator's fourth-order dense output) at
//! `max(samples_per_segment, ⌈h / sample_dt_s⌉) + 1` equally spaced times per segment of
//! length h (defaults 20 and 0.1 s). Peaks are reported per phase, for the phases with load
//! limits ([`RecoveryPhase::limits`]) and, separately, for the others (the ballistic arc);
//! the violation of each limit is `peak/limit − 1` over the constrained phases (≤ 0:
//! satisfied), with the angle of attack counted only where the attitude is a control (it is
//! identically 0 when prescribed base-first). Where a phase bounds the trim corridor
//! ([`RecoveryPhase::trim_corridor`]) the excess α − α_max(M) is a peak too
//! ([`LoadPeaks::trim_corridor_excess_deg`], against the edge without the optimiser's margin)
//! and `α/α_max(M) − 1` a violation ([`ViolationFractions::trim_corridor`]). The heat load
//! `∫ q̇ dt` (J/m²) is the integral of the eighth state over all segments of all phases.
//!
//! # Tolerances (defaults of [`VerifySettings`])
//!
//! Relative tolerance 1e-10; absolute 1e-4 m (position), 1e-7 m/s (velocity), 1e-7 kg (mass),
//! 1e-3 J/m² (heat load). On the recovery trajectories (‖r‖ ≈ 6.4e6 m) the relative term
//! dominates: the local integration error is ≲ 1e-3 m in position and ≲ 1e-6 m/s in velocity
//! per step, far below the defects of interest (centimetres to metres).
//!
//! # Time history
//!
//! [`trajectory_table`] samples the **collocation interpolant** (the cubic Hermite state and
//! the quadratic control of [`PhaseSolution`]), not the re-propagation: it is what the
//! optimiser computed, continuous within a phase, and equal to the collocated values at the
//! collocation points (end points and midpoints), where the stored states and controls are used
//! as they are. The flight variables of each row come from [`crate::propagate::point`] (the
//! same row logic as `mecomap propagate`).

use crate::autodiff::vec3;
use crate::dynamics::{FlightState, NX};
use crate::earth::geodesy::great_circle_distance_m;
use crate::integrators::dopri45::{Dopri45, Dopri45Settings, Tolerance};
use crate::integrators::{FnSystem, IntegratorError};
use crate::ocp::{OcpSolution, PhaseDynamics, PhaseSolution};
use crate::recovery::{AttitudeMode, RecoveryPhase};
use crate::table::{Column, Table};

/// Dimension of the propagated system: the state and the heat load.
const NA: usize = NX + 1;

/// Errors of the verification (malformed input; numerical failures are reported in the
/// result).
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The phase models do not match the solution's phases.
    #[error("{models} phase models for a solution of {phases} phases")]
    PhaseCount {
        /// Number of phase models.
        models: usize,
        /// Number of solution phases.
        phases: usize,
    },
    /// A phase of the solution does not fit its model.
    #[error("phase {phase} ({name}): {message}")]
    Shape {
        /// Phase index.
        phase: usize,
        /// Phase name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A setting is out of range.
    #[error("invalid verification setting `{name}` = {value}: {reason}")]
    Setting {
        /// Setting name.
        name: &'static str,
        /// Value received.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// The integrator rejected its settings.
    #[error("integrator: {0}")]
    Integrator(#[from] IntegratorError),
}

/// Result type of the verification.
pub type Result<T> = std::result::Result<T, VerifyError>;

/// Integrator tolerances and load sampling of [`verify_solution`].
#[derive(Clone, Debug, PartialEq)]
pub struct VerifySettings {
    /// Relative tolerance of Dormand–Prince (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance on the position components, m (default 1e-4).
    pub atol_position_m: f64,
    /// Absolute tolerance on the velocity components, m/s (default 1e-7).
    pub atol_velocity_m_s: f64,
    /// Absolute tolerance on the mass, kg (default 1e-7).
    pub atol_mass_kg: f64,
    /// Absolute tolerance on the heat load, J/m² (default 1e-3).
    pub atol_heat_load_j_m2: f64,
    /// Largest integration step, s (`None`, default: the segment length).
    pub h_max_s: Option<f64>,
    /// Largest number of steps per segment (default 100 000).
    pub max_steps: usize,
    /// Least number of load samples per segment (default 20).
    pub samples_per_segment: usize,
    /// Largest time between load samples, s (default 0.1).
    pub sample_dt_s: f64,
    /// Largest number of load samples per segment (default 20 000; bounds the work of a long
    /// segment).
    pub max_samples_per_segment: usize,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol_position_m: 1e-4,
            atol_velocity_m_s: 1e-7,
            atol_mass_kg: 1e-7,
            atol_heat_load_j_m2: 1e-3,
            h_max_s: None,
            max_steps: 100_000,
            samples_per_segment: 20,
            sample_dt_s: 0.1,
            max_samples_per_segment: 20_000,
        }
    }
}

impl VerifySettings {
    /// Checks the settings; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value, reason| {
            Err(VerifyError::Setting {
                name,
                value,
                reason,
            })
        };
        for (name, v) in [
            ("atol_position_m", self.atol_position_m),
            ("atol_velocity_m_s", self.atol_velocity_m_s),
            ("atol_mass_kg", self.atol_mass_kg),
            ("atol_heat_load_j_m2", self.atol_heat_load_j_m2),
            ("sample_dt_s", self.sample_dt_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "expected a finite value > 0");
            }
        }
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad("rtol", self.rtol, "expected a finite value >= 0");
        }
        if let Some(h) = self.h_max_s {
            if !(h.is_finite() && h > 0.0) {
                return bad("h_max_s", h, "expected a finite value > 0");
            }
        }
        if self.samples_per_segment == 0 {
            return bad("samples_per_segment", 0.0, "expected at least 1");
        }
        if self.max_samples_per_segment < self.samples_per_segment {
            return bad(
                "max_samples_per_segment",
                self.max_samples_per_segment as f64,
                "expected at least samples_per_segment",
            );
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "expected at least 1");
        }
        Ok(())
    }

    fn integrator(&self) -> Result<Dopri45> {
        let (p, v, m) = (
            self.atol_position_m,
            self.atol_velocity_m_s,
            self.atol_mass_kg,
        );
        let mut s = Dopri45Settings::with_tolerances(self.rtol, 1.0);
        s.atol = Tolerance::PerComponent(vec![p, p, p, v, v, v, m, self.atol_heat_load_j_m2]);
        s.h_max = self.h_max_s;
        s.max_steps = self.max_steps;
        Ok(Dopri45::new(s)?)
    }
}

/// Defects of one segment (or the largest over several).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defects {
    /// Position defect, m.
    pub position_m: f64,
    /// Velocity defect, m/s.
    pub velocity_m_s: f64,
    /// Mass defect, kg.
    pub mass_kg: f64,
}

impl Defects {
    fn zero() -> Self {
        Self {
            position_m: 0.0,
            velocity_m_s: 0.0,
            mass_kg: 0.0,
        }
    }
    fn nan() -> Self {
        Self {
            position_m: f64::NAN,
            velocity_m_s: f64::NAN,
            mass_kg: f64::NAN,
        }
    }
    /// Component-wise maximum; NaN (a failed segment) propagates.
    fn max(self, o: Defects) -> Self {
        let m = |a: f64, b: f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        };
        Self {
            position_m: m(self.position_m, o.position_m),
            velocity_m_s: m(self.velocity_m_s, o.velocity_m_s),
            mass_kg: m(self.mass_kg, o.mass_kg),
        }
    }
}

/// The re-propagation of one collocation segment.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentVerification {
    /// Segment index within its phase.
    pub segment: usize,
    /// Start time, s.
    pub start_time_s: f64,
    /// End time, s.
    pub end_time_s: f64,
    /// Defects at the segment end (NaN when the propagation failed).
    pub defects: Defects,
    /// The propagation reached the segment end.
    pub propagated: bool,
    /// The largest limit violation `peak/limit − 1` on this segment's samples (as
    /// [`ViolationFractions`]; NaN in a phase without load limits or without a sample). The
    /// mesh refinement of [`crate::recovery`] splits the segments where it is too large.
    pub max_violation_fraction: f64,
}

/// A peak value and when it occurs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// The value (unit of the field holding it); NaN when nothing was sampled.
    pub value: f64,
    /// Time since the start of the solution, s (NaN when nothing was sampled).
    pub time_s: f64,
}

impl Peak {
    fn none() -> Self {
        Self {
            value: f64::NAN,
            time_s: f64::NAN,
        }
    }
    /// Keeps the larger (`sign` = 1) or smaller (`sign` = −1) value.
    fn update(&mut self, value: f64, time_s: f64, sign: f64) {
        if value.is_finite() && (self.value.is_nan() || sign * (value - self.value) > 0.0) {
            self.value = value;
            self.time_s = time_s;
        }
    }
    fn merge(&mut self, o: &Peak, sign: f64) {
        self.update(o.value, o.time_s, sign);
    }
}

/// Peak loads and the lowest altitude over a set of samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadPeaks {
    /// Largest dynamic pressure, Pa.
    pub dynamic_pressure_pa: Peak,
    /// Largest stagnation heat flux, W/m².
    pub heat_flux_w_m2: Peak,
    /// Largest axial load, g0.
    pub axial_load_g: Peak,
    /// Largest angle of attack, degrees.
    pub aoa_deg: Peak,
    /// Largest α − α_max(M) of the trim corridor, degrees (NaN where no corridor is bounded).
    pub trim_corridor_excess_deg: Peak,
    /// Lowest altitude, m.
    pub min_altitude_m: Peak,
}

impl LoadPeaks {
    /// No samples (every value NaN).
    pub fn none() -> Self {
        Self {
            dynamic_pressure_pa: Peak::none(),
            heat_flux_w_m2: Peak::none(),
            axial_load_g: Peak::none(),
            aoa_deg: Peak::none(),
            trim_corridor_excess_deg: Peak::none(),
            min_altitude_m: Peak::none(),
        }
    }
    fn add(&mut self, s: &LoadSample) {
        self.dynamic_pressure_pa
            .update(s.dynamic_pressure_pa, s.time_s, 1.0);
        self.heat_flux_w_m2.update(s.heat_flux_w_m2, s.time_s, 1.0);
        self.axial_load_g.update(s.axial_load_g, s.time_s, 1.0);
        self.aoa_deg.update(s.aoa_deg, s.time_s, 1.0);
        self.trim_corridor_excess_deg
            .update(s.corridor_excess_deg, s.time_s, 1.0);
        self.min_altitude_m.update(s.altitude_m, s.time_s, -1.0);
    }
    fn merge(&mut self, o: &LoadPeaks) {
        self.dynamic_pressure_pa.merge(&o.dynamic_pressure_pa, 1.0);
        self.heat_flux_w_m2.merge(&o.heat_flux_w_m2, 1.0);
        self.axial_load_g.merge(&o.axial_load_g, 1.0);
        self.aoa_deg.merge(&o.aoa_deg, 1.0);
        self.trim_corridor_excess_deg
            .merge(&o.trim_corridor_excess_deg, 1.0);
        self.min_altitude_m.merge(&o.min_altitude_m, -1.0);
    }
}

/// The largest violation of each load limit, as `peak/limit − 1` (≤ 0: satisfied; NaN: no
/// constrained sample).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViolationFractions {
    /// Dynamic pressure.
    pub dynamic_pressure: f64,
    /// Heat flux.
    pub heat_flux: f64,
    /// Axial load.
    pub axial_load: f64,
    /// Angle of attack (free-attitude phases only).
    pub aoa: f64,
    /// Trim corridor, `α/α_max(M) − 1` (where it is bounded).
    pub trim_corridor: f64,
}

impl ViolationFractions {
    fn none() -> Self {
        Self {
            dynamic_pressure: f64::NAN,
            heat_flux: f64::NAN,
            axial_load: f64::NAN,
            aoa: f64::NAN,
            trim_corridor: f64::NAN,
        }
    }
    /// The largest of the five (NaN when none was evaluated).
    pub fn max(&self) -> f64 {
        [
            self.dynamic_pressure,
            self.heat_flux,
            self.axial_load,
            self.aoa,
            self.trim_corridor,
        ]
        .into_iter()
        .filter(|v| !v.is_nan())
        .fold(f64::NAN, |a, b| if a.is_nan() { b } else { a.max(b) })
    }
    fn update(a: &mut f64, v: f64) {
        if v.is_finite() && (a.is_nan() || v > *a) {
            *a = v;
        }
    }
    fn merge(&mut self, o: &ViolationFractions) {
        Self::update(&mut self.dynamic_pressure, o.dynamic_pressure);
        Self::update(&mut self.heat_flux, o.heat_flux);
        Self::update(&mut self.axial_load, o.axial_load);
        Self::update(&mut self.aoa, o.aoa);
        Self::update(&mut self.trim_corridor, o.trim_corridor);
    }
}

/// The verification of one phase.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseVerification {
    /// Phase name.
    pub name: String,
    /// The phase has load limits.
    pub constrained: bool,
    /// Largest defects over the phase's segments (NaN if a segment failed).
    pub max_defects: Defects,
    /// Every segment.
    pub segments: Vec<SegmentVerification>,
    /// Peak loads on the propagated trajectory of this phase.
    pub peaks: LoadPeaks,
    /// Limit violations in this phase (NaN for an unconstrained phase).
    pub violations: ViolationFractions,
    /// Heat load accumulated in this phase, J/m².
    pub heat_load_j_m2: f64,
}

/// The verification of a whole solution ([`verify_solution`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Verification {
    /// Per phase.
    pub phases: Vec<PhaseVerification>,
    /// Largest defects over all segments (NaN if a segment failed).
    pub max_defects: Defects,
    /// Peak loads over the phases with load limits (NaN values when there are none). Like
    /// every peak, taken over the samples that were propagated.
    pub peaks_constrained: LoadPeaks,
    /// Peak loads over the phases without load limits.
    pub peaks_unconstrained: LoadPeaks,
    /// Largest violation of each limit over the constrained phases.
    pub violations: ViolationFractions,
    /// The largest of [`Verification::violations`] (≤ 0: every limit met on the propagated
    /// trajectory).
    pub max_violation_fraction: f64,
    /// Lowest altitude over the whole propagated trajectory, m, and its time.
    pub min_altitude_m: Peak,
    /// Integrated stagnation heat load ∫ q̇ dt over the whole trajectory, J/m² (over the part
    /// that was propagated when a segment failed).
    pub heat_load_j_m2: f64,
    /// Number of segments propagated.
    pub segments: usize,
    /// Why segments failed (empty: every segment reached its end).
    pub failures: Vec<String>,
}

impl Verification {
    /// Every segment was propagated to its end.
    pub fn complete(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Loads at one propagated sample.
struct LoadSample {
    time_s: f64,
    dynamic_pressure_pa: f64,
    heat_flux_w_m2: f64,
    axial_load_g: f64,
    aoa_deg: f64,
    corridor_excess_deg: f64,
    altitude_m: f64,
}

/// Checks that the solution phase fits its model.
fn check_phase(k: usize, rp: &RecoveryPhase, ps: &PhaseSolution) -> Result<()> {
    let err = |message: String| {
        Err(VerifyError::Shape {
            phase: k,
            name: ps.name.clone(),
            message,
        })
    };
    let n = ps.times.len();
    if n < 3 || n.is_multiple_of(2) {
        return err(format!(
            "{n} collocation points (expected 2N + 1 with N ≥ 1 segments)"
        ));
    }
    if ps.states.len() != n || ps.controls.len() != n || ps.state_rates.len() != n {
        return err(format!(
            "{} states, {} controls, {} rates for {n} points",
            ps.states.len(),
            ps.controls.len(),
            ps.state_rates.len()
        ));
    }
    let nu = rp.nu();
    if let Some(i) = ps.states.iter().position(|x| x.len() != NX) {
        return err(format!(
            "state {i} has length {} instead of {NX}",
            ps.states[i].len()
        ));
    }
    if let Some(i) = ps.state_rates.iter().position(|x| x.len() != NX) {
        return err(format!(
            "state rate {i} has length {} instead of {NX}",
            ps.state_rates[i].len()
        ));
    }
    if let Some(i) = ps.controls.iter().position(|u| u.len() != nu) {
        return err(format!(
            "control {i} has length {} instead of {nu}",
            ps.controls[i].len()
        ));
    }
    if let Some(i) = ps.times.iter().position(|t| !t.is_finite()) {
        return err(format!("time {i} is not finite"));
    }
    if ps.times.windows(2).any(|w| w[1] < w[0]) {
        return err("times decrease".into());
    }
    Ok(())
}

/// Body axis (unit) and throttle (clamped, 0 when coasting) of the interpolated control `u` at
/// state `x`; `None` for a degenerate attitude.
fn controls(rp: &RecoveryPhase, x: &[f64], u: &[f64]) -> Option<([f64; 3], f64)> {
    let (axis, tau) = rp.body_axis_and_throttle(x, u);
    let n = vec3::norm(&axis);
    if !(n.is_finite() && n > 1e-12) {
        return None;
    }
    let p = &rp.dynamics.vehicle.propulsion;
    let tau = if rp.burning {
        tau.clamp(p.throttle_min, p.throttle_max)
    } else {
        0.0
    };
    Some((vec3::scale(&axis, 1.0 / n), tau))
}

/// The model evaluated under the (renormalised, clamped) control.
struct Evaluated {
    /// State derivative.
    f: [f64; NX],
    /// Loads and flight variables.
    state: FlightState<f64>,
    /// Unit body axis.
    axis: [f64; 3],
    /// Throttle (0 while coasting).
    tau: f64,
}

/// Derivative and flight state under the (renormalised, clamped) control, or `None` outside
/// the model's domain (non-finite input, non-positive mass, degenerate attitude).
fn flight(rp: &RecoveryPhase, x: &[f64], u: &[f64]) -> Option<Evaluated> {
    if x.len() < NX || x[..NX].iter().chain(u).any(|v| !v.is_finite()) || x[6] <= 0.0 {
        return None;
    }
    let xs: [f64; NX] = x[..NX].try_into().ok()?;
    let (axis, tau) = controls(rp, &xs, u)?;
    let (f, state) = rp.dynamics.evaluate(&xs, &axis, tau, rp.burning);
    Some(Evaluated {
        f,
        state,
        axis,
        tau,
    })
}

/// Re-propagates every collocation segment of `sol` with adaptive Dormand–Prince under the
/// interpolated control, and evaluates the loads densely on the propagated trajectory (see the
/// module docs). `phases[i]` is the model of `sol.phases[i]` (as built by
/// [`crate::recovery::drl::build_drl`]).
///
/// Errors for malformed input (phase counts or shapes that do not match, invalid settings);
/// a propagation that fails is reported in [`Verification::failures`].
pub fn verify_solution(
    phases: &[RecoveryPhase],
    sol: &OcpSolution,
    settings: &VerifySettings,
) -> Result<Verification> {
    settings.validate()?;
    if phases.len() != sol.phases.len() || phases.is_empty() {
        return Err(VerifyError::PhaseCount {
            models: phases.len(),
            phases: sol.phases.len(),
        });
    }
    for (k, (rp, ps)) in phases.iter().zip(&sol.phases).enumerate() {
        check_phase(k, rp, ps)?;
    }
    let solver = settings.integrator()?;
    let mut out = Verification {
        phases: Vec::with_capacity(phases.len()),
        max_defects: Defects::zero(),
        peaks_constrained: LoadPeaks::none(),
        peaks_unconstrained: LoadPeaks::none(),
        violations: ViolationFractions::none(),
        max_violation_fraction: f64::NAN,
        min_altitude_m: Peak::none(),
        heat_load_j_m2: 0.0,
        segments: 0,
        failures: Vec::new(),
    };
    for (ip, (rp, ps)) in phases.iter().zip(&sol.phases).enumerate() {
        let pv = verify_phase(ip, rp, ps, settings, &solver, &mut out.failures)?;
        out.max_defects = out.max_defects.max(pv.max_defects);
        if pv.constrained {
            out.peaks_constrained.merge(&pv.peaks);
            out.violations.merge(&pv.violations);
        } else {
            out.peaks_unconstrained.merge(&pv.peaks);
        }
        out.min_altitude_m.merge(&pv.peaks.min_altitude_m, -1.0);
        out.heat_load_j_m2 += pv.heat_load_j_m2;
        out.segments += pv.segments.len();
        out.phases.push(pv);
    }
    out.max_violation_fraction = out.violations.max();
    Ok(out)
}

fn verify_phase(
    ip: usize,
    rp: &RecoveryPhase,
    ps: &PhaseSolution,
    settings: &VerifySettings,
    solver: &Dopri45,
    failures: &mut Vec<String>,
) -> Result<PhaseVerification> {
    let ns = (ps.times.len() - 1) / 2;
    let mut pv = PhaseVerification {
        name: ps.name.clone(),
        constrained: rp.limits.is_some(),
        max_defects: Defects::zero(),
        segments: Vec::with_capacity(ns),
        peaks: LoadPeaks::none(),
        violations: ViolationFractions::none(),
        heat_load_j_m2: 0.0,
    };
    let free = rp.attitude == AttitudeMode::Free;
    let sys = FnSystem::new(NA, |t: f64, x: &[f64], dx: &mut [f64]| {
        let u = ps.control_at(t);
        match flight(rp, x, &u) {
            Some(e) => {
                dx[..NX].copy_from_slice(&e.f);
                dx[NX] = e.state.heat_flux_w_m2;
            }
            None => dx.fill(f64::NAN),
        }
    });
    let mut fail = |seg: usize, why: String| {
        failures.push(format!("phase {ip} ({}), segment {seg}: {why}", ps.name));
    };
    for k in 0..ns {
        let (t0, t1) = (ps.times[2 * k], ps.times[2 * k + 2]);
        let (xk, xn) = (&ps.states[2 * k], &ps.states[2 * k + 2]);
        let mut seg = SegmentVerification {
            segment: k,
            start_time_s: t0,
            end_time_s: t1,
            defects: Defects::nan(),
            propagated: false,
            max_violation_fraction: f64::NAN,
        };
        if xk.iter().chain(xn).any(|v| !v.is_finite()) {
            fail(k, "non-finite node state".into());
            pv.max_defects = pv.max_defects.max(seg.defects);
            pv.segments.push(seg);
            continue;
        }
        let mut x0 = xk.clone();
        x0.push(0.0);
        let prop = solver.integrate(&sys, t0, &x0, t1)?;
        seg.propagated = prop.status.is_success();
        if !seg.propagated {
            fail(k, format!("propagation stopped: {:?}", prop.status));
        }
        // Loads on the dense output (up to where the propagation reached).
        let t_end = prop.t_final();
        let h = t1 - t0;
        let n = ((h / settings.sample_dt_s).ceil() as usize)
            .max(settings.samples_per_segment)
            .min(settings.max_samples_per_segment);
        let mut xb = vec![0.0; NA];
        for j in 0..=n {
            let t = if j == n {
                t1
            } else {
                t0 + h * j as f64 / n as f64
            };
            if t > t_end || prop.eval_into(t, &mut xb).is_err() {
                break;
            }
            let u = ps.control_at(t);
            let Some(Evaluated { state: fs, .. }) = flight(rp, &xb, &u) else {
                continue;
            };
            let s = LoadSample {
                time_s: t,
                dynamic_pressure_pa: fs.dynamic_pressure_pa,
                heat_flux_w_m2: fs.heat_flux_w_m2,
                axial_load_g: fs.axial_load_g,
                aoa_deg: fs.cos_alpha.clamp(-1.0, 1.0).acos().to_degrees(),
                corridor_excess_deg: rp
                    .corridor_excess_deg(fs.mach, fs.cos_alpha)
                    .unwrap_or(f64::NAN),
                altitude_m: fs.altitude_m,
            };
            pv.peaks.add(&s);
            if let Some(l) = rp.limits {
                let mut v = ViolationFractions::none();
                v.dynamic_pressure = s.dynamic_pressure_pa / l.max_dynamic_pressure_pa - 1.0;
                v.heat_flux = s.heat_flux_w_m2 / l.max_heat_flux_w_m2 - 1.0;
                v.axial_load = s.axial_load_g / l.max_axial_load_g - 1.0;
                if free {
                    v.aoa = s.aoa_deg / l.max_aoa_deg - 1.0;
                    if s.corridor_excess_deg.is_finite() {
                        v.trim_corridor = s.aoa_deg / (s.aoa_deg - s.corridor_excess_deg) - 1.0;
                    }
                }
                pv.violations.merge(&v);
                ViolationFractions::update(&mut seg.max_violation_fraction, v.max());
            }
        }
        let xf = prop.x_final();
        pv.heat_load_j_m2 += xf[NX];
        if seg.propagated {
            let dr = [xf[0] - xn[0], xf[1] - xn[1], xf[2] - xn[2]];
            let dv = [xf[3] - xn[3], xf[4] - xn[4], xf[5] - xn[5]];
            seg.defects = Defects {
                position_m: vec3::norm(&dr),
                velocity_m_s: vec3::norm(&dv),
                mass_kg: (xf[6] - xn[6]).abs(),
            };
        }
        pv.max_defects = pv.max_defects.max(seg.defects);
        pv.segments.push(seg);
    }
    Ok(pv)
}

/// Elevation above the local horizontal plane and azimuth from north (clockwise, in
/// [0°, 360°)) of the unit vector `axis` (ECEF) at the position of state `x`, in the local ENU
/// frame of the phase's Earth figure, degrees.
pub fn body_axis_angles_deg(rp: &RecoveryPhase, x: &[f64], axis: &[f64; 3]) -> (f64, f64) {
    let enu = rp.dynamics.earth.geodesy.enu_at(&[x[0], x[1], x[2]]);
    let [e, n, u] = enu.components(axis);
    let elevation = u.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = e.atan2(n).to_degrees().rem_euclid(360.0);
    (elevation, azimuth)
}

/// The column names of [`trajectory_table`], in order.
pub const TRAJECTORY_COLUMNS: [&str; 19] = [
    "t_s",
    "phase",
    "latitude_deg",
    "longitude_deg",
    "altitude_km",
    "velocity_m_s",
    "fpa_deg",
    "heading_deg",
    "mass_kg",
    "throttle",
    "aoa_deg",
    "dynamic_pressure_pa",
    "heat_flux_w_m2",
    "axial_load_g",
    "downrange_km",
    "body_axis_elevation_deg",
    "body_axis_azimuth_deg",
    "mach",
    "trim_alpha_max_deg",
];

/// The time history of a solution, sampled from the collocation interpolant (module docs) at
/// every collocation point (end points and midpoints) and every `dt_s` from each phase's start,
/// with the columns of [`TRAJECTORY_COLUMNS`]: time since MECO, phase name, latitude and
/// longitude (of the Earth model's figure), altitude, Earth-relative speed, flight-path angle,
/// heading, mass, throttle (0 while coasting; clamped to the engine's range), angle of attack,
/// dynamic pressure, heat flux, axial load, the great-circle distance from the MECO ground
/// point (on the sphere of the Earth's mean radius), and the attitude: the body axis (from the
/// nozzles toward the top, the thrust direction while burning) as its elevation above the local
/// horizontal plane and its azimuth from north, clockwise, in [0°, 360°), in the local ENU frame
/// of the figure ([`body_axis_angles_deg`]), the Mach number, and the trim corridor's edge
/// α_max(M) where the phase bounds it (NaN elsewhere). At a phase boundary both phases' end points
/// appear (same time, the controls may jump). A point whose state or control is not finite
/// gives a row of NaN.
///
/// Errors for mismatched phases or shapes and for `dt_s` not finite and > 0.
pub fn trajectory_table(phases: &[RecoveryPhase], sol: &OcpSolution, dt_s: f64) -> Result<Table> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(VerifyError::Setting {
            name: "dt_s",
            value: dt_s,
            reason: "expected a finite value > 0",
        });
    }
    if phases.len() != sol.phases.len() || phases.is_empty() {
        return Err(VerifyError::PhaseCount {
            models: phases.len(),
            phases: sol.phases.len(),
        });
    }
    for (k, (rp, ps)) in phases.iter().zip(&sol.phases).enumerate() {
        check_phase(k, rp, ps)?;
    }
    let dynm0 = &phases[0].dynamics;
    let x_meco = &sol.phases[0].states[0];
    let meco = dynm0
        .earth
        .geodesy
        .from_ecef(&[x_meco[0], x_meco[1], x_meco[2]]);
    let radius_m = dynm0.earth.mean_radius_m();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); TRAJECTORY_COLUMNS.len()];
    let mut names: Vec<String> = Vec::new();
    for (rp, ps) in phases.iter().zip(&sol.phases) {
        // (time, collocation point index if it is one)
        let mut pts: Vec<(f64, Option<usize>)> = ps
            .times
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, Some(i)))
            .collect();
        let (ta, tb) = (ps.times[0], ps.times[ps.times.len() - 1]);
        let n_grid = ((tb - ta) / dt_s).floor().min(1e7) as usize;
        pts.extend((1..=n_grid).map(|j| (ta + j as f64 * dt_s, None)));
        pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.is_some().cmp(&a.1.is_some())));
        // drop grid points that coincide with a collocation point (or another grid point)
        let tol = 1e-9 * (1.0 + tb.abs());
        let mut kept: Vec<(f64, Option<usize>)> = Vec::with_capacity(pts.len());
        for p in pts {
            match kept.last() {
                Some(q) if p.1.is_none() && (p.0 - q.0).abs() <= tol => {}
                Some(q) if p.1.is_some() && q.1.is_none() && (p.0 - q.0).abs() <= tol => {
                    *kept.last_mut().expect("non-empty") = p;
                }
                _ => kept.push(p),
            }
        }
        for (t, idx) in kept {
            let (x, u) = match idx {
                Some(i) => (ps.states[i].clone(), ps.controls[i].clone()),
                None => (ps.state_at(t), ps.control_at(t)),
            };
            let row: [f64; 19] = match flight(rp, &x, &u) {
                Some(Evaluated { axis, tau, .. }) => {
                    let p = crate::propagate::point(&rp.dynamics, t, &x, &axis, tau, rp.burning);
                    let (elevation, azimuth) = body_axis_angles_deg(rp, &x, &axis);
                    let dr = great_circle_distance_m(
                        meco.latitude_deg,
                        meco.longitude_deg,
                        p.position.latitude_deg,
                        p.position.longitude_deg,
                        radius_m,
                    );
                    [
                        t,
                        0.0,
                        p.position.latitude_deg,
                        p.position.longitude_deg,
                        p.position.altitude_m / 1e3,
                        p.speed_m_s,
                        p.fpa_deg,
                        p.heading_deg,
                        x[6],
                        tau,
                        p.aoa_deg,
                        p.dynamic_pressure_pa,
                        p.heat_flux_w_m2,
                        p.axial_load_g,
                        dr / 1e3,
                        elevation,
                        azimuth,
                        p.mach,
                        rp.trim_corridor
                            .as_ref()
                            .map_or(f64::NAN, |c| c.edge_deg(p.mach)),
                    ]
                }
                None => {
                    let mut r = [f64::NAN; 19];
                    r[0] = t;
                    r
                }
            };
            for (c, v) in cols.iter_mut().zip(row) {
                c.push(v);
            }
            names.push(ps.name.clone());
        }
    }
    let mut table = Table::default();
    for (i, (name, col)) in TRAJECTORY_COLUMNS.iter().zip(cols).enumerate() {
        if i == 1 {
            table.push(*name, Column::Str(std::mem::take(&mut names)));
        } else {
            table.push(*name, Column::F64(col));
        }
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_validated() {
        assert!(VerifySettings::default().validate().is_ok());
        let s = VerifySettings {
            sample_dt_s: 0.0,
            ..VerifySettings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(VerifyError::Setting {
                name: "sample_dt_s",
                ..
            })
        ));
        let s = VerifySettings {
            rtol: f64::NAN,
            ..VerifySettings::default()
        };
        assert!(s.validate().is_err());
    }

    #[test]
    fn defect_max_propagates_nan() {
        let a = Defects {
            position_m: 1.0,
            velocity_m_s: 2.0,
            mass_kg: 0.0,
        };
        assert_eq!(a.max(Defects::zero()), a);
        assert!(a.max(Defects::nan()).position_m.is_nan());
    }

    #[test]
    fn violation_max_ignores_missing() {
        let mut v = ViolationFractions::none();
        assert!(v.max().is_nan());
        v.heat_flux = -0.2;
        v.aoa = -0.5;
        assert_eq!(v.max(), -0.2);
    }
}
