//! First guesses of the recovery problems from a simple guidance law propagated forward with
//! the adaptive Dormand–Prince 4(5) integrator of [`crate::integrators`] (SPEC §3, "First
//! guesses"):
//!
//! 1. ballistic coast base-first (u = −v̂, α = 0) from MECO down to the entry-burn start
//!    altitude `h_eb` (default 60 km);
//! 2. entry burn: thrust retrograde (u = −v̂) at full throttle for a fixed Δt (chosen
//!    automatically as the shortest of a list of durations whose propagated descent respects
//!    the dynamic-pressure, heat-flux and axial-load limits, when not given; when none does
//!    from `h_eb`, the burn starts 10 or 20 km higher, the first that allows one);
//! 3. aerodynamic coast base-first (or, when [`GuidanceSettings::glide_aoa_deg`] > 0, at that
//!    angle of attack with the lift pointing up, `u = −v̂ cos α ± ê sin α`, ê the upward
//!    normal to v̂ in its vertical plane, down to `glide_end_altitude_m`, then base-first)
//!    until the landing-burn ignition, the altitude where a
//!    constant-deceleration stop at a fraction κ of full thrust would end at the ground:
//!    `h = V² / (2 (κ F(h)/m − g₀))`, armed below 15 km (above, drag still dominates);
//! 4. landing burn: thrust retrograde with the throttle that gives the constant deceleration
//!    still needed to stop at the ground, `a = V²/(2h) + g₀`, `τ` from the thrust law
//!    `F(τ) = F(0) + τ (F(1) − F(0))` (linear in τ), the deceleration capped at 0.95 n_x,max g₀,
//!    the throttle clamped to [τ_min, τ_max]; it ends at the
//!    ground or when the radial velocity rises to the touchdown speed.
//!
//! Each phase is sampled uniformly in time on the dense output; the samples are turned into an
//! [`OcpGuess`] for the phase structure of the problem. The RTLS boost-back that precedes this
//! sequence is in [`super::rtls_guess`].

use crate::autodiff::vec3;
use crate::dynamics::{RecoveryDynamics, NX};
use crate::integrators::dopri45::{Dopri45, Dopri45Settings, Tolerance};
use crate::integrators::events::{Event, EventDirection, EventFn};
use crate::integrators::{FnSystem, IntegratorError, Status};
use crate::ocp::{OcpGuess, PhaseGuess};

use super::phase::{AttitudeMode, RecoveryPhase};

/// Standard gravity, m/s².
const G0_M_S2: f64 = 9.80665;

/// Settings of the guidance law.
#[derive(Clone, Debug, PartialEq)]
pub struct GuidanceSettings {
    /// Altitude at which the entry burn starts, m.
    pub entry_burn_start_altitude_m: f64,
    /// Entry-burn duration, s; `None`: the shortest of `entry_burn_candidates_s` whose descent
    /// respects the load limits, from this start altitude or up to 20 km higher (or the last
    /// candidate from this altitude when none does).
    pub entry_burn_duration_s: Option<f64>,
    /// Candidate entry-burn durations for the automatic choice, s.
    pub entry_burn_candidates_s: Vec<f64>,
    /// Fraction κ of full thrust the ignition of the landing burn is planned with.
    pub landing_thrust_fraction: f64,
    /// The ignition condition is armed below this altitude only (above it, aerodynamic drag,
    /// which the stop-distance estimate ignores, still decelerates the stage strongly), m.
    pub landing_burn_arm_altitude_m: f64,
    /// Touchdown speed (downward), m/s; the landing burn ends when the radial velocity rises
    /// to −touchdown speed.
    pub touchdown_speed_m_s: f64,
    /// Dynamic-pressure limit used by the automatic entry-burn choice, Pa.
    pub max_dynamic_pressure_pa: f64,
    /// Heat-flux limit used by the automatic entry-burn choice, W/m².
    pub max_heat_flux_w_m2: f64,
    /// Axial-load limit, g0: used by the automatic entry-burn choice, and the landing-burn
    /// thrust is capped at 95 % of it (`F ≤ 0.95 n_x,max g₀ m`).
    pub max_axial_load_g: f64,
    /// Angle of attack of the aerodynamic coast, degrees, with the lift pointing up (a
    /// lofting glide that lowers the peak loads and extends the coast); 0 (default): the
    /// coast is base-first.
    pub glide_aoa_deg: f64,
    /// The glide ends (base-first below) at this altitude, m.
    pub glide_end_altitude_m: f64,
    /// Samples per phase (≥ 2).
    pub samples_per_phase: usize,
    /// Longest propagation per phase, s.
    pub max_phase_time_s: f64,
    /// Wall-clock deadline of the automatic entry-burn choice: no further candidate is
    /// propagated after it (the search ends with what it has; at extreme MECO conditions
    /// where no candidate keeps the loads it propagates 78 descents). `None`: no deadline.
    pub deadline: Option<std::time::Instant>,
}

impl Default for GuidanceSettings {
    fn default() -> Self {
        Self {
            entry_burn_start_altitude_m: 60e3,
            entry_burn_duration_s: None,
            entry_burn_candidates_s: (0..=25).map(|k| 2.0 * k as f64).collect(),
            landing_thrust_fraction: 0.8,
            landing_burn_arm_altitude_m: 15e3,
            touchdown_speed_m_s: 2.0,
            max_dynamic_pressure_pa: 150e3,
            max_heat_flux_w_m2: 200e3,
            max_axial_load_g: 7.5,
            glide_aoa_deg: 0.0,
            glide_end_altitude_m: 15e3,
            samples_per_phase: 41,
            max_phase_time_s: 3000.0,
            deadline: None,
        }
    }
}

/// One propagated phase of the guidance trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct GuidedPhase {
    /// Phase name.
    pub name: &'static str,
    /// Engines on.
    pub burning: bool,
    /// Sample times from the phase start, s.
    pub times_s: Vec<f64>,
    /// States at the samples.
    pub states: Vec<[f64; NX]>,
    /// Body axis at the samples.
    pub axes: Vec<[f64; 3]>,
    /// Throttle at the samples (0 while coasting).
    pub throttles: Vec<f64>,
}

impl GuidedPhase {
    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }
    /// Final state.
    pub fn final_state(&self) -> [f64; NX] {
        *self.states.last().expect("a phase has at least one sample")
    }
}

/// The propagated guidance trajectory: ballistic coast, entry burn (possibly of zero
/// duration), aerodynamic coast and landing burn.
#[derive(Clone, Debug, PartialEq)]
pub struct GuidedTrajectory {
    /// The four phases.
    pub phases: Vec<GuidedPhase>,
    /// The entry-burn duration used, s.
    pub entry_burn_duration_s: f64,
    /// Final altitude, m.
    pub final_altitude_m: f64,
    /// Final speed, m/s.
    pub final_speed_m_s: f64,
    /// Final mass, kg.
    pub final_mass_kg: f64,
    /// Peak dynamic pressure after the ballistic arc (at the samples), Pa.
    pub max_dynamic_pressure_pa: f64,
    /// Peak heat flux after the ballistic arc (at the samples), W/m².
    pub max_heat_flux_w_m2: f64,
    /// Peak axial load after the ballistic arc (at the samples), g0.
    pub max_axial_load_g: f64,
}

/// Errors of the guess propagation.
#[derive(Debug, thiserror::Error)]
pub enum GuessError {
    /// The integrator rejected its input.
    #[error("integrator: {0}")]
    Integrator(#[from] IntegratorError),
    /// A propagation failed.
    #[error("guess propagation failed in the {phase}: {status:?}")]
    Propagation {
        /// Phase name.
        phase: &'static str,
        /// Integrator status.
        status: Status,
    },
    /// A setting is invalid.
    #[error("guidance settings: {0}")]
    Settings(String),
}

/// Result type of the guess module.
pub type Result<T> = std::result::Result<T, GuessError>;

fn retrograde(x: &[f64]) -> [f64; 3] {
    let v = [x[3], x[4], x[5]];
    let n = vec3::norm(&v).max(1e-9);
    [-v[0] / n, -v[1] / n, -v[2] / n]
}

pub(crate) fn altitude(dynm: &RecoveryDynamics, x: &[f64]) -> f64 {
    dynm.earth.altitude(&[x[0], x[1], x[2]])
}

fn pressure(dynm: &RecoveryDynamics, x: &[f64]) -> f64 {
    crate::atmosphere::us76(altitude(dynm, x).max(0.0)).pressure_pa
}

/// Throttle of the landing-burn law at state `x`.
fn landing_throttle(dynm: &RecoveryDynamics, x: &[f64], max_axial_load_g: f64) -> f64 {
    let p = &dynm.vehicle.propulsion;
    let h = altitude(dynm, x).max(1.0);
    let v2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
    let a = (v2 / (2.0 * h) + G0_M_S2).min(0.95 * max_axial_load_g * G0_M_S2);
    let pa = pressure(dynm, x);
    let f0: f64 = p.thrust_n(0.0, pa);
    let f1: f64 = p.thrust_n(1.0, pa);
    let tau = (x[6] * a - f0) / (f1 - f0);
    tau.clamp(p.throttle_min, p.throttle_max)
}

/// The glide angle of attack of the guess, degrees: [`GuidanceSettings::glide_aoa_deg`], held
/// [`GLIDE_CORRIDOR_MARGIN_DEG`] below the smallest edge of the trim corridor the dynamics
/// carry, so that the guess starts inside the corridor the coast bounds.
fn glide_aoa_deg(dynm: &RecoveryDynamics, s: &GuidanceSettings) -> f64 {
    match &dynm.trim_corridor {
        Some(c) if s.glide_aoa_deg > 0.0 => s
            .glide_aoa_deg
            .min(c.min_alpha_max_deg() - GLIDE_CORRIDOR_MARGIN_DEG)
            .max(0.0),
        _ => s.glide_aoa_deg,
    }
}

/// How far below the trim corridor's smallest edge the guess glides, degrees (the 0.5° the
/// RTLS options keep below the α limit).
const GLIDE_CORRIDOR_MARGIN_DEG: f64 = 0.5;

/// The guidance controls (body axis, throttle) of phase `k` (0..4) at state `x`.
fn controls(dynm: &RecoveryDynamics, k: usize, x: &[f64], s: &GuidanceSettings) -> ([f64; 3], f64) {
    let nx_max_g = s.max_axial_load_g;
    let glide_deg = glide_aoa_deg(dynm, s);
    let glide = k == 2 && glide_deg > 0.0 && altitude(dynm, x) > s.glide_end_altitude_m;
    let u = if glide {
        lift_up_axis(dynm, x, glide_deg.to_radians())
    } else {
        retrograde(x)
    };
    let tau = match k {
        1 => dynm.vehicle.propulsion.throttle_max,
        3 => landing_throttle(dynm, x, nx_max_g),
        _ => 0.0,
    };
    (u, tau)
}

/// The body axis at angle of attack `alpha` (rad) whose lift points up: in the vertical plane
/// of the velocity, `u = −v̂ cos α ± ê sin α` with ê the upward normal to v̂, the sign that of
/// the lift coefficient (lift along `k = u − (u·v̂) v̂`, SPEC §2.4).
fn lift_up_axis(dynm: &RecoveryDynamics, x: &[f64], alpha: f64) -> [f64; 3] {
    let back = retrograde(x);
    let r = [x[0], x[1], x[2]];
    let up = vec3::scale(&r, 1.0 / vec3::norm(&r));
    // v̂ = −back; ê = unit(up − (up·v̂) v̂)
    let e = vec3::sub(&up, &vec3::scale(&back, vec3::dot(&up, &back)));
    let en = vec3::norm(&e);
    let Some(model) = dynm.aero.as_ref().filter(|_| en > 1e-6) else {
        return back;
    };
    let e = vec3::scale(&e, 1.0 / en);
    let h = altitude(dynm, x).max(0.0);
    let speed = vec3::norm(&[x[3], x[4], x[5]]);
    let mach = speed / crate::atmosphere::us76(h).speed_of_sound_m_s;
    let sign = model.coefficients(mach, alpha.cos()).cl_over_sin.signum();
    let (sa, ca) = alpha.sin_cos();
    vec3::add(&vec3::scale(&back, ca), &vec3::scale(&e, sign * sa))
}

/// Propagates phase `k` from `x0` until one of `events` (terminal) or `t_max`.
fn propagate_phase(
    dynm: &RecoveryDynamics,
    k: usize,
    name: &'static str,
    x0: &[f64; NX],
    t_max: f64,
    events: &[&dyn Event],
    settings: &GuidanceSettings,
) -> Result<GuidedPhase> {
    let burning = k == 1 || k == 3;
    let law = |x: &[f64]| controls(dynm, k, x, settings);
    propagate_law(
        dynm,
        name,
        burning,
        &law,
        x0,
        t_max,
        events,
        settings.samples_per_phase,
    )
}

/// A guidance control law: state → (body axis, throttle).
pub(crate) type ControlLaw<'a> = dyn Fn(&[f64]) -> ([f64; 3], f64) + 'a;

/// Propagates a phase under the control law `law` (state → body axis, throttle) from `x0`
/// until one of `events` (terminal) or `t_max`, sampled at `samples` uniform times.
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate_law(
    dynm: &RecoveryDynamics,
    name: &'static str,
    burning: bool,
    law: &ControlLaw<'_>,
    x0: &[f64; NX],
    t_max: f64,
    events: &[&dyn Event],
    samples: usize,
) -> Result<GuidedPhase> {
    if t_max <= 0.0 {
        let (u, tau) = law(x0);
        return Ok(GuidedPhase {
            name,
            burning,
            times_s: vec![0.0],
            states: vec![*x0],
            axes: vec![u],
            throttles: vec![tau],
        });
    }
    let sys = FnSystem::new(NX, |_t: f64, x: &[f64], dx: &mut [f64]| {
        let (u, tau) = law(x);
        let xs: [f64; NX] = std::array::from_fn(|i| x[i]);
        dx.copy_from_slice(&dynm.derivative(&xs, &u, tau, burning));
    });
    let mut settings = Dopri45Settings::with_tolerances(1e-9, 1e-6);
    settings.atol = Tolerance::PerComponent(vec![1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6, 1e-6]);
    settings.h_max = Some(if burning { 0.5 } else { 5.0 });
    let solver = Dopri45::new(settings)?;
    let sol = solver.integrate_with_events(&sys, 0.0, x0, t_max, events)?;
    if !sol.status.is_success() {
        return Err(GuessError::Propagation {
            phase: name,
            status: sol.status,
        });
    }
    let tf = sol.t_final();
    let n = samples.max(2);
    let mut out = GuidedPhase {
        name,
        burning,
        times_s: Vec::with_capacity(n),
        states: Vec::with_capacity(n),
        axes: Vec::with_capacity(n),
        throttles: Vec::with_capacity(n),
    };
    let mut buf = vec![0.0; NX];
    for i in 0..n {
        let t = tf * i as f64 / (n - 1) as f64;
        if i + 1 == n {
            buf.copy_from_slice(sol.x_final());
        } else {
            sol.eval_into(t, &mut buf)?;
        }
        let x: [f64; NX] = std::array::from_fn(|j| buf[j]);
        let (u, tau) = law(&x);
        out.times_s.push(t);
        out.states.push(x);
        out.axes.push(u);
        out.throttles.push(tau);
    }
    Ok(out)
}

/// Propagates the guidance law from the MECO state `x0` with a given entry-burn duration.
fn propagate_with(
    dynm: &RecoveryDynamics,
    x0: &[f64; NX],
    entry_burn_s: f64,
    s: &GuidanceSettings,
) -> Result<GuidedTrajectory> {
    let h_eb = s.entry_burn_start_altitude_m;
    let dry = dynm.vehicle.dry_mass_kg;
    let ground = EventFn::new(
        |_t: f64, x: &[f64]| altitude(dynm, x),
        EventDirection::Falling,
        true,
    );
    let dry_event = EventFn::new(
        move |_t: f64, x: &[f64]| x[6] - dry,
        EventDirection::Falling,
        true,
    );
    let entry = EventFn::new(
        |_t: f64, x: &[f64]| altitude(dynm, x) - h_eb,
        EventDirection::Falling,
        true,
    );
    // 1. ballistic arc (skipped when MECO is already below the entry-burn altitude)
    let t_ball = if altitude(dynm, x0) > h_eb {
        s.max_phase_time_s
    } else {
        0.0
    };
    let ballistic = propagate_phase(dynm, 0, "ballistic arc", x0, t_ball, &[&entry, &ground], s)?;
    // 2. entry burn
    let x1 = ballistic.final_state();
    let entry_burn = propagate_phase(
        dynm,
        1,
        "entry burn",
        &x1,
        entry_burn_s,
        &[&ground, &dry_event],
        s,
    )?;
    // 3. aerodynamic coast to the landing-burn ignition
    let kappa = s.landing_thrust_fraction;
    let h_arm = s.landing_burn_arm_altitude_m;
    let ignition = EventFn::new(
        |_t: f64, x: &[f64]| {
            let p = &dynm.vehicle.propulsion;
            let f: f64 = p.thrust_n(kappa * p.throttle_max, pressure(dynm, x));
            let a = (f / x[6] - G0_M_S2).max(1e-3);
            let v2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
            let h = altitude(dynm, x);
            if h > h_arm {
                h
            } else {
                h - v2 / (2.0 * a)
            }
        },
        EventDirection::Falling,
        true,
    );
    let x2 = entry_burn.final_state();
    let aero = propagate_phase(
        dynm,
        2,
        "aerodynamic coast",
        &x2,
        s.max_phase_time_s,
        &[&ignition, &ground],
        s,
    )?;
    // 4. landing burn
    let vt = s.touchdown_speed_m_s;
    let stopped = EventFn::new(
        move |_t: f64, x: &[f64]| {
            let r = [x[0], x[1], x[2]];
            let rn = vec3::norm(&r);
            (x[3] * r[0] + x[4] * r[1] + x[5] * r[2]) / rn + vt
        },
        EventDirection::Rising,
        true,
    );
    let x3 = aero.final_state();
    let landing = propagate_phase(
        dynm,
        3,
        "landing burn",
        &x3,
        s.max_phase_time_s,
        &[&ground, &stopped, &dry_event],
        s,
    )?;
    let xf = landing.final_state();
    let mut max_q: f64 = 0.0;
    let mut max_qdot: f64 = 0.0;
    let mut max_nx: f64 = 0.0;
    for ph in [&entry_burn, &aero, &landing] {
        for (i, x) in ph.states.iter().enumerate() {
            let (_, fs) = dynm.evaluate(x, &ph.axes[i], ph.throttles[i], ph.burning);
            max_q = max_q.max(fs.dynamic_pressure_pa);
            max_qdot = max_qdot.max(fs.heat_flux_w_m2);
            max_nx = max_nx.max(fs.axial_load_g);
        }
    }
    Ok(GuidedTrajectory {
        entry_burn_duration_s: entry_burn.duration_s(),
        final_altitude_m: altitude(dynm, &xf),
        final_speed_m_s: vec3::norm(&[xf[3], xf[4], xf[5]]),
        final_mass_kg: xf[6],
        max_dynamic_pressure_pa: max_q,
        max_heat_flux_w_m2: max_qdot,
        max_axial_load_g: max_nx,
        phases: vec![ballistic, entry_burn, aero, landing],
    })
}

/// Propagates the guidance law from the MECO state `x0` (ECEF r, v, mass).
pub fn propagate_guidance(
    dynm: &RecoveryDynamics,
    x0: &[f64; NX],
    settings: &GuidanceSettings,
) -> Result<GuidedTrajectory> {
    if x0.iter().any(|v| !v.is_finite()) || x0[6] <= 0.0 {
        return Err(GuessError::Settings(format!(
            "initial state must be finite with a positive mass, got {x0:?}"
        )));
    }
    if settings.samples_per_phase < 2
        || !(settings.landing_thrust_fraction > 0.0 && settings.landing_thrust_fraction <= 1.0)
    {
        return Err(GuessError::Settings(
            "samples_per_phase ≥ 2 and landing_thrust_fraction in (0, 1] required".into(),
        ));
    }
    if let Some(d) = settings.entry_burn_duration_s {
        return propagate_with(dynm, x0, d.max(0.0), settings);
    }
    let (found, last) = scan_entry_burns(dynm, x0, settings);
    if let Some(tr) = found {
        return Ok(tr);
    }
    // no burn from h_eb keeps the loads: start it higher (steep, fast MECO conditions enter
    // too fast for the burn from 60 km, and a long full-thrust burn breaks the axial-load
    // limit by its own acceleration as the stage empties, so the loads are not monotone in
    // the burn's length and every candidate is tried)
    for k in 1..=ENTRY_BURN_RAISES {
        if settings.past_deadline() {
            break;
        }
        let raised = GuidanceSettings {
            entry_burn_start_altitude_m: settings.entry_burn_start_altitude_m
                + k as f64 * ENTRY_BURN_RAISE_M,
            ..settings.clone()
        };
        if let (Some(tr), _) = scan_entry_burns(dynm, x0, &raised) {
            return Ok(tr);
        }
    }
    last.unwrap_or_else(|| Err(GuessError::Settings("no entry-burn candidates".into())))
}

/// Altitude steps by which [`propagate_guidance`] raises the entry-burn start when no
/// candidate burn from `entry_burn_start_altitude_m` keeps the loads, m, and their number
/// (60 km → 70, 80 km by default).
const ENTRY_BURN_RAISE_M: f64 = 10e3;
const ENTRY_BURN_RAISES: usize = 2;

/// The shortest of `settings.entry_burn_candidates_s` whose propagated descent keeps the
/// load limits, if any, and the last propagation's outcome (the longest candidate's, or the
/// first error when none propagated).
fn scan_entry_burns(
    dynm: &RecoveryDynamics,
    x0: &[f64; NX],
    settings: &GuidanceSettings,
) -> (Option<GuidedTrajectory>, Option<Result<GuidedTrajectory>>) {
    let mut last = None;
    for &d in &settings.entry_burn_candidates_s {
        if settings.past_deadline() {
            if last.is_none() {
                last = Some(Err(GuessError::Settings(
                    "time budget reached in the first guess's entry-burn search".into(),
                )));
            }
            break;
        }
        match propagate_with(dynm, x0, d.max(0.0), settings) {
            Ok(tr) => {
                if settings.loads_ok(&tr) {
                    return (Some(tr), None);
                }
                last = Some(Ok(tr));
            }
            Err(e) => {
                if last.is_none() {
                    last = Some(Err(e));
                }
            }
        }
    }
    (None, last)
}

impl GuidanceSettings {
    /// Whether [`Self::deadline`] has passed.
    fn past_deadline(&self) -> bool {
        self.deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
    }

    /// Whether the propagated descent `tr` keeps the dynamic-pressure, heat-flux and
    /// axial-load limits of the automatic entry-burn choice.
    fn loads_ok(&self, tr: &GuidedTrajectory) -> bool {
        tr.max_dynamic_pressure_pa <= self.max_dynamic_pressure_pa
            && tr.max_heat_flux_w_m2 <= self.max_heat_flux_w_m2
            && tr.max_axial_load_g <= self.max_axial_load_g
    }
}

impl GuidedTrajectory {
    /// The [`PhaseGuess`] of a guided phase for a problem phase `ph`: sample times normalised
    /// to [0, 1], controls mapped to the phase's control layout (u and/or τ).
    pub fn phase_guess(phase: &GuidedPhase, ph: &RecoveryPhase) -> PhaseGuess {
        let d = phase.duration_s();
        let n = phase.times_s.len();
        let tau = (0..n)
            .map(|i| {
                if d > 0.0 {
                    phase.times_s[i] / d
                } else {
                    i as f64 / (n.max(2) - 1) as f64
                }
            })
            .collect();
        let controls = (0..n)
            .map(|i| {
                let mut u = Vec::new();
                if ph.attitude == AttitudeMode::Free {
                    u.extend_from_slice(&phase.axes[i]);
                }
                if ph.burning {
                    let p = &ph.dynamics.vehicle.propulsion;
                    u.push(phase.throttles[i].clamp(p.throttle_min, p.throttle_max));
                }
                u
            })
            .collect();
        PhaseGuess {
            duration: d,
            tau,
            states: phase.states.iter().map(|x| x.to_vec()).collect(),
            controls,
        }
    }

    /// The guess of the 4-phase structure (ballistic, entry burn, aerodynamic, landing burn);
    /// `phases` are the problem's phase dynamics in that order. An entry burn shorter than
    /// `min_entry_burn_s` is stretched to it (the states of its samples are kept).
    pub fn ocp_guess_with_entry_burn(
        &self,
        phases: &[RecoveryPhase; 4],
        min_entry_burn_s: f64,
    ) -> OcpGuess {
        let mut out: Vec<PhaseGuess> = (0..4)
            .map(|k| Self::phase_guess(&self.phases[k], &phases[k]))
            .collect();
        if out[1].duration < min_entry_burn_s {
            out[1].duration = min_entry_burn_s;
        }
        OcpGuess {
            phases: out,
            parameters: vec![],
            multipliers: None,
        }
    }

    /// The guess of the 3-phase structure (ballistic, aerodynamic, landing burn): the entry
    /// burn of the guidance trajectory, if any, is merged into the aerodynamic phase.
    pub fn ocp_guess_without_entry_burn(&self, phases: &[RecoveryPhase; 3]) -> OcpGuess {
        let ball = Self::phase_guess(&self.phases[0], &phases[0]);
        let eb = &self.phases[1];
        let ae = &self.phases[2];
        // the merged coast: entry-burn samples (except its last) then the aero samples
        let mut merged = GuidedPhase {
            name: "aerodynamic coast",
            burning: false,
            times_s: vec![],
            states: vec![],
            axes: vec![],
            throttles: vec![],
        };
        let d_eb = eb.duration_s();
        if d_eb > 0.0 {
            for i in 0..eb.times_s.len() - 1 {
                merged.times_s.push(eb.times_s[i]);
                merged.states.push(eb.states[i]);
                merged.axes.push(eb.axes[i]);
                merged.throttles.push(0.0);
            }
        }
        for i in 0..ae.times_s.len() {
            merged.times_s.push(d_eb + ae.times_s[i]);
            merged.states.push(ae.states[i]);
            merged.axes.push(ae.axes[i]);
            merged.throttles.push(0.0);
        }
        OcpGuess {
            phases: vec![
                ball,
                Self::phase_guess(&merged, &phases[1]),
                Self::phase_guess(&self.phases[3], &phases[2]),
            ],
            parameters: vec![],
            multipliers: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, Strategy};
    use crate::meco::MecoInputs;

    /// The glide axis is at the glide AoA from the base-first axis, in the velocity's vertical
    /// plane, and its lift (the acceleration change normal to v̂) points up.
    #[test]
    fn lift_up_axis_lifts_up() {
        let cfg = Config::default();
        let dynm = crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap();
        let r = 6_378_000.0 + 30_000.0;
        let x = [r, 0.0, 0.0, -600.0, 300.0, 100.0, 1200.0];
        let alpha = 10f64.to_radians();
        let u = lift_up_axis(&dynm, &x, alpha);
        let back = retrograde(&x);
        assert!((vec3::dot(&u, &back).clamp(-1.0, 1.0).acos() - alpha).abs() < 1e-9);
        let vhat = vec3::scale(&back, -1.0);
        let up = [1.0, 0.0, 0.0];
        assert!(vec3::dot(&u, &vec3::cross(&up, &vhat)).abs() < 1e-9);
        let a1 = dynm.derivative(&x, &u, 0.0, false);
        let a0 = dynm.derivative(&x, &back, 0.0, false);
        let da = [a1[3] - a0[3], a1[4] - a0[4], a1[5] - a0[5]];
        let perp = vec3::sub(&da, &vec3::scale(&vhat, vec3::dot(&da, &vhat)));
        let e = vec3::sub(&up, &vec3::scale(&vhat, vec3::dot(&up, &vhat)));
        assert!(vec3::dot(&perp, &e) > 1e-3, "{perp:?}");
    }

    #[test]
    fn guidance_reaches_the_ground_near_rest() {
        let cfg = Config::default();
        let dynm = crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap();
        let inputs = MecoInputs {
            strategy: Strategy::Drl,
            velocity_m_s: 1900.0,
            fpa_deg: 50.0,
            third: 85.0,
        };
        let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
        let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], cfg.vehicle.meco_mass_kg];
        let tr = propagate_guidance(&dynm, &x0, &GuidanceSettings::default()).unwrap();
        assert_eq!(tr.phases.len(), 4);
        for ph in &tr.phases {
            let x0 = ph.states[0];
            let xf = ph.final_state();
            let h = |x: &[f64; 7]| altitude(&dynm, x);
            let sp = |x: &[f64; 7]| vec3::norm(&[x[3], x[4], x[5]]);
            eprintln!(
                "{}: {:.2} s, h {:.0} -> {:.0} m, V {:.1} -> {:.1} m/s, m {:.1} -> {:.1}",
                ph.name,
                ph.duration_s(),
                h(&x0),
                h(&xf),
                sp(&x0),
                sp(&xf),
                x0[6],
                xf[6]
            );
        }
        eprintln!(
            "entry burn {:.1} s, peak q {:.0} Pa, peak qdot {:.0} W/m2, n_x {:.2} g",
            tr.entry_burn_duration_s,
            tr.max_dynamic_pressure_pa,
            tr.max_heat_flux_w_m2,
            tr.max_axial_load_g
        );
        // near rest near the ground: the law ends at the ground or at 2 m/s downward
        assert!(tr.final_altitude_m.abs() < 50.0, "{}", tr.final_altitude_m);
        assert!(tr.final_speed_m_s < 15.0, "{}", tr.final_speed_m_s);
        assert!(tr.final_mass_kg > cfg.vehicle.dry_mass_kg);
        assert!(tr.final_mass_kg < cfg.vehicle.meco_mass_kg);
        for w in tr.phases.windows(2) {
            let a = w[0].final_state();
            let b = w[1].states[0];
            assert!(a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-9));
        }
    }

    /// DRL 2150 m/s, 65°, 85 km (a `mecomap bench drl` point): no entry burn of up to 50 s
    /// from 60 km keeps the loads; the law starts the burn higher and finds one that does.
    #[test]
    fn steep_fast_descent_raises_the_entry_burn() {
        let cfg = Config::default();
        let dynm = crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap();
        let inputs = MecoInputs {
            strategy: Strategy::Drl,
            velocity_m_s: 2150.0,
            fpa_deg: 65.0,
            third: 85.0,
        };
        let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
        let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], cfg.vehicle.meco_mass_kg];
        let s = GuidanceSettings::default();
        let (found, _) = scan_entry_burns(&dynm, &x0, &s);
        assert!(found.is_none(), "a burn from 60 km keeps the loads here");
        let tr = propagate_guidance(&dynm, &x0, &s).unwrap();
        assert!(
            s.loads_ok(&tr),
            "q {:.0} Pa, qdot {:.0} W/m2, n_x {:.2} g",
            tr.max_dynamic_pressure_pa,
            tr.max_heat_flux_w_m2,
            tr.max_axial_load_g
        );
        let start_m = altitude(&dynm, &tr.phases[1].states[0]);
        assert!(start_m > 65e3, "entry burn starts at {start_m:.0} m");
    }
}
