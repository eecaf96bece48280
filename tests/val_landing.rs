//! Validation of the optimal-control solver (Hermite–Simpson transcription + SQP) on landing
//! burns with independent references:
//!
//! - `val_meditch_vertical_landing`: a 1-D vertical landing with the foundation's dynamics
//!   ([`RecoveryDynamics`], 7 ECEF states, aerodynamics and rotation off, spherical gravity,
//!   the default thrust law with its back-pressure loss) reaches the fuel optimum of free fall
//!   then full thrust (Meditch 1964, "On the problem of optimal thrust programming for a lunar
//!   soft landing", IEEE Trans. Automatic Control 9(4)). The reference is computed here by
//!   shooting on the ignition altitude with the crate's Dormand–Prince 4(5) integrator on the
//!   same dynamics (bisection to machine precision).
//! - `val_lossless_convexification_landing`: a 3-D landing burn (constant gravity, flat frame,
//!   no back-pressure loss, throttle in [0.49, 1], free final time) against the lossless
//!   convexification of Açıkmeşe & Ploen 2007 ("Convex programming approach to powered descent
//!   guidance for Mars landing", JGCD 30(5)) in the form of Blackmore, Açıkmeşe & Scharf 2010
//!   (JGCD 33(4)): an SOCP built and solved with clarabel here, with a line search on the final
//!   time.
//! - `val_nlp_second_order_cone`: the SQP's exact second-order-cone constraint path
//!   ([`SocConstraint`]) on a small nonlinear problem whose optimum is found independently by a
//!   1-D search on the cone boundary.

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use mecomap::config::{Config, EngineConfig};
use mecomap::dynamics::RecoveryDynamics;
use mecomap::earth::G0_M_S2;
use mecomap::integrators::{Dopri45, Dopri45Settings, EventDirection, EventFn, FnSystem};
use mecomap::nlp::{
    EvalError, HessianBlockShape, Nlp, SocConstraint, SqpSettings, SqpSolver, Status,
};
use mecomap::ocp::{
    self, EventVar, LinearEvent, Ocp, OcpGuess, OcpSolution, Phase, PhaseDynamics, PhaseGuess,
    Scaling,
};
use mecomap::vehicle::Propulsion;

// ---------------------------------------------------------------------------------------------
// 1. Meditch vertical landing with the foundation's dynamics
// ---------------------------------------------------------------------------------------------

/// [`RecoveryDynamics`] as a phase: states (r, v, m) in ECEF; while coasting no controls
/// (with aerodynamics off the attitude has no effect), while burning (u, τ) with the path
/// constraint ‖u‖² = 1.
struct Recovery {
    dynamics: RecoveryDynamics,
    burning: bool,
}

impl PhaseDynamics for Recovery {
    fn nx(&self) -> usize {
        7
    }
    fn nu(&self) -> usize {
        if self.burning {
            4
        } else {
            0
        }
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let xa: [f64; 7] = x.try_into().expect("7 states");
        if xa[6] <= 0.0 {
            return Err(EvalError::new(format!("non-positive mass {} kg", xa[6])));
        }
        let (ua, tau) = if self.burning {
            ([u[0], u[1], u[2]], u[3])
        } else {
            ([0.0, 0.0, 1.0], 0.0)
        };
        let lin = self.dynamics.jacobian(&xa, &ua, tau, self.burning);
        let nu = self.nu();
        for i in 0..7 {
            f[i] = lin.f[i];
            dfdx[i * 7..i * 7 + 7].copy_from_slice(&lin.jac[i][..7]);
            if self.burning {
                dfdu[i * nu..i * nu + 4].copy_from_slice(&lin.jac[i][7..11]);
            }
        }
        Ok(())
    }
    fn num_path(&self) -> usize {
        usize::from(self.burning)
    }
    fn path(
        &self,
        _x: &[f64],
        u: &[f64],
        c: &mut [f64],
        dcdx: &mut [f64],
        dcdu: &mut [f64],
    ) -> Result<(), EvalError> {
        if self.burning {
            c[0] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            dcdx.iter_mut().for_each(|d| *d = 0.0);
            dcdu[..3].copy_from_slice(&[2.0 * u[0], 2.0 * u[1], 2.0 * u[2]]);
            dcdu[3] = 0.0;
        }
        Ok(())
    }
}

/// The foundation's dynamics with aerodynamics and rotation off (spherical gravity).
fn vertical_dynamics() -> RecoveryDynamics {
    let mut cfg = Config::default();
    cfg.environment.rotation = false;
    cfg.vehicle.aero.enabled = false;
    RecoveryDynamics::new(&cfg, None)
}

/// Data of the vertical landing: straight down along +z of ECEF.
struct Vertical {
    altitude_m: f64,
    velocity_m_s: f64,
    mass_kg: f64,
    dry_mass_kg: f64,
    touchdown_velocity_m_s: f64,
}

const VERTICAL: Vertical = Vertical {
    altitude_m: 2000.0,
    velocity_m_s: -150.0,
    mass_kg: 1200.0,
    dry_mass_kg: 950.0,
    touchdown_velocity_m_s: -2.0,
};

/// Shooting reference: Dormand–Prince (rtol 1e-12) coast from the initial state to the
/// ignition altitude h_i (terminal event), then full thrust radially up until the radial
/// velocity reaches the touchdown velocity (terminal event); h_i by bisection such that the
/// altitude at that moment is 0. Returns (h_i m, final mass kg, coast s, burn s).
fn meditch_reference(dyn_: &RecoveryDynamics, p: &Vertical) -> (f64, f64, f64, f64) {
    let re = dyn_.earth.mean_radius_m();
    let dp = Dopri45::new(Dopri45Settings::with_tolerances(1e-12, 1e-9)).unwrap();
    let up = [0.0, 0.0, 1.0];
    let coast = FnSystem::new(7, |_t: f64, x: &[f64], dx: &mut [f64]| {
        let xa: [f64; 7] = x.try_into().unwrap();
        dx.copy_from_slice(&dyn_.derivative(&xa, &up, 0.0, false));
    });
    let burn = FnSystem::new(7, |_t: f64, x: &[f64], dx: &mut [f64]| {
        let xa: [f64; 7] = x.try_into().unwrap();
        dx.copy_from_slice(&dyn_.derivative(&xa, &up, 1.0, true));
    });
    let x0 = [
        0.0,
        0.0,
        re + p.altitude_m,
        0.0,
        0.0,
        p.velocity_m_s,
        p.mass_kg,
    ];
    // returns (altitude at touchdown velocity, mass, coast time, burn time)
    let shoot = |h_i: f64| -> (f64, f64, f64, f64) {
        let ignition = EventFn::new(
            move |_t: f64, x: &[f64]| x[2] - (re + h_i),
            EventDirection::Falling,
            true,
        );
        let c = dp
            .integrate_with_events(&coast, 0.0, &x0, 1e3, &[&ignition])
            .unwrap();
        let ev = c.events.last().expect("ignition altitude reached");
        let stop = EventFn::new(
            |_t: f64, x: &[f64]| x[5] - p.touchdown_velocity_m_s,
            EventDirection::Rising,
            true,
        );
        let b = dp
            .integrate_with_events(&burn, 0.0, &ev.x, 1e3, &[&stop])
            .unwrap();
        let eb = b.events.last().expect("touchdown velocity reached");
        let r = [eb.x[0], eb.x[1], eb.x[2]];
        (dyn_.earth.altitude(&r), eb.x[6], ev.t, eb.t)
    };
    let (mut lo, mut hi) = (1.0, p.altitude_m - 1.0);
    assert!(shoot(lo).0 < 0.0 && shoot(hi).0 > 0.0, "reference bracket");
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if shoot(mid).0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-10 {
            break;
        }
    }
    let h_i = 0.5 * (lo + hi);
    let (_, m, tc, tb) = shoot(h_i);
    (h_i, m, tc, tb)
}

/// Two phases (coast, burn) on the foundation's dynamics, `segments` per phase, with a rough
/// guess (coast to 40 % of the altitude, then a constant-deceleration burn).
fn vertical_problem(dyn_: &RecoveryDynamics, p: &Vertical, segments: usize) -> (Ocp, OcpGuess) {
    let re = dyn_.earth.mean_radius_m();
    let inf = f64::INFINITY;
    let scaling = vec![
        Scaling::new(0.0, 1000.0),
        Scaling::new(0.0, 1000.0),
        Scaling::new(re, 1000.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(p.mass_kg, 100.0),
    ];
    let phase = |name: &str, burning: bool| {
        let d = Arc::new(Recovery {
            dynamics: dyn_.clone(),
            burning,
        });
        let mut ph = Phase::new(name, d, segments).with_state_scaling(scaling.clone());
        ph.state_lower = vec![-inf, -inf, re, -inf, -inf, -inf, p.dry_mass_kg];
        ph.state_upper = vec![inf, inf, inf, inf, inf, inf, p.mass_kg];
        if burning {
            ph.control_lower = vec![-1.1, -1.1, -1.1, 0.49];
            ph.control_upper = vec![1.1, 1.1, 1.1, 1.0];
            ph.path_lower = vec![1.0];
            ph.path_upper = vec![1.0];
            // the control at a phase's first point is weakly determined by Hermite–Simpson;
            // a small regulariser keeps it from exploiting the discretisation
            ph.control_smoothing = 1e-4;
        }
        ph.duration_scaling = Scaling::new(0.0, 10.0);
        ph.duration_upper = 200.0;
        ph
    };
    let x0 = [
        0.0,
        0.0,
        re + p.altitude_m,
        0.0,
        0.0,
        p.velocity_m_s,
        p.mass_kg,
    ];
    let coast = phase("coast", false).with_initial_state(&x0);
    let mut burn = phase("burn", true);
    let xf = [0.0, 0.0, re, 0.0, 0.0, p.touchdown_velocity_m_s];
    burn.final_state_lower = xf.iter().copied().chain([p.dry_mass_kg]).collect();
    burn.final_state_upper = xf.iter().copied().chain([p.mass_kg]).collect();
    let ocp = Ocp {
        phases: vec![coast, burn],
        parameters: vec![],
        events: vec![],
        objective: Arc::new(LinearEvent {
            terms: vec![(EventVar::FinalState { phase: 1, index: 6 }, -1.0)],
            constant: 0.0,
        }),
        objective_scale: 100.0,
    };
    // guess
    let g = 9.8;
    let h_mid = 0.4 * p.altitude_m;
    let v_mid = -(p.velocity_m_s.powi(2) + 2.0 * g * (p.altitude_m - h_mid)).sqrt();
    let t_coast = (p.velocity_m_s - v_mid) / g;
    let t_burn = 2.0 * h_mid / (p.touchdown_velocity_m_s - v_mid).abs();
    let x_mid = [0.0, 0.0, re + h_mid, 0.0, 0.0, v_mid, p.mass_kg];
    let mut x_end = x_mid;
    x_end[2] = re;
    x_end[5] = p.touchdown_velocity_m_s;
    x_end[6] = p.mass_kg - 100.0;
    let guess = OcpGuess {
        phases: vec![
            PhaseGuess::linear(t_coast, &x0, &x_mid, &[], &[]),
            PhaseGuess::linear(
                t_burn,
                &x_mid,
                &x_end,
                &[0.0, 0.0, 1.0, 0.9],
                &[0.0, 0.0, 1.0, 0.9],
            ),
        ],
        parameters: vec![],
        multipliers: None,
    };
    (ocp, guess)
}

/// Solve summary line.
fn summary(sol: &OcpSolution) -> String {
    format!(
        "{} it={} viol={:.1e} kkt={:.1e} time={:.2}s",
        sol.status,
        sol.iterations,
        sol.constraint_violation,
        sol.kkt_residual,
        sol.stats.time_total_s
    )
}

/// Vertical landing on [`RecoveryDynamics`] (2 km, −150 m/s, 1200 kg, touchdown at −2 m/s):
/// the OCP's final mass is within 1 kg of the shooting reference (the requirement); the
/// discretisation error observed is 1e-8 kg at 10 segments per phase (both phases are smooth
/// and the switch is a phase boundary, so Hermite–Simpson is 4th order), so we also assert
/// 1e-3 kg, the ignition altitude within 0.5 m, full throttle at every collocation point of
/// the burn (within 1e-3) and a change below 1e-3 kg when the segments are doubled.
#[test]
fn val_meditch_vertical_landing() {
    let dyn_ = vertical_dynamics();
    let p = VERTICAL;
    let re = dyn_.earth.mean_radius_m();
    let (h_ref, m_ref, tc_ref, tb_ref) = meditch_reference(&dyn_, &p);
    let mut mfs = Vec::new();
    for segments in [10, 20] {
        let (problem, guess) = vertical_problem(&dyn_, &p, segments);
        let sol = ocp::solve(&problem, &guess, &SqpSettings::default()).unwrap();
        let mf = sol.phases[1].final_state()[6];
        let h_i = sol.phases[1].states[0][2] - re;
        eprintln!(
            "meditch N={segments}: {} mf={mf:.6} ref={m_ref:.6} err={:.2e} h_ign={h_i:.3} \
             ref={h_ref:.3} coast={:.4}/{tc_ref:.4}s burn={:.4}/{tb_ref:.4}s",
            summary(&sol),
            mf - m_ref,
            sol.phases[0].duration,
            sol.phases[1].duration,
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!((mf - m_ref).abs() <= 1.0, "final mass {mf} vs {m_ref}");
        assert!((mf - m_ref).abs() <= 1e-3, "final mass {mf} vs {m_ref}");
        assert!(
            (h_i - h_ref).abs() < 0.5,
            "ignition altitude {h_i} vs {h_ref}"
        );
        let tau_min = sol.phases[1]
            .controls
            .iter()
            .map(|u| u[3])
            .fold(f64::INFINITY, f64::min);
        assert!(tau_min > 1.0 - 1e-3, "burn not at full thrust: {tau_min}");
        let xf = sol.phases[1].final_state();
        assert!((xf[2] - re).abs() < 0.1 && (xf[5] - p.touchdown_velocity_m_s).abs() < 0.01);
        mfs.push(mf);
    }
    assert!(
        (mfs[0] - mfs[1]).abs() < 1e-3,
        "mesh doubling changed m_f by {}",
        mfs[0] - mfs[1]
    );
}

// ---------------------------------------------------------------------------------------------
// 2. 3-D landing burn against the lossless convexification
// ---------------------------------------------------------------------------------------------

/// 3-D point mass in a local flat frame (z up) with constant gravity, no aerodynamics, no
/// back-pressure loss: ṙ = v, v̇ = τ T_max u/m + g, ṁ = −τ T_max/(g0 Isp), controls (u, τ)
/// with the path constraint ‖u‖² = 1.
struct FlatBurn {
    thrust_max_n: f64,
    mass_flow_max_kg_s: f64,
    gravity: [f64; 3],
}

impl PhaseDynamics for FlatBurn {
    fn nx(&self) -> usize {
        7
    }
    fn nu(&self) -> usize {
        4
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let m = x[6];
        if m <= 0.0 {
            return Err(EvalError::new(format!("non-positive mass {m} kg")));
        }
        dfdx.iter_mut().for_each(|d| *d = 0.0);
        dfdu.iter_mut().for_each(|d| *d = 0.0);
        let (t, tau) = (self.thrust_max_n, u[3]);
        for i in 0..3 {
            f[i] = x[3 + i];
            dfdx[i * 7 + 3 + i] = 1.0;
            f[3 + i] = t * tau * u[i] / m + self.gravity[i];
            dfdx[(3 + i) * 7 + 6] = -t * tau * u[i] / (m * m);
            dfdu[(3 + i) * 4 + i] = t * tau / m;
            dfdu[(3 + i) * 4 + 3] = t * u[i] / m;
        }
        f[6] = -self.mass_flow_max_kg_s * tau;
        dfdu[6 * 4 + 3] = -self.mass_flow_max_kg_s;
        Ok(())
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let mut sx = vec![false; 49];
        let mut su = vec![false; 28];
        for i in 0..3 {
            sx[i * 7 + 3 + i] = true;
            sx[(3 + i) * 7 + 6] = true;
            su[(3 + i) * 4 + i] = true;
            su[(3 + i) * 4 + 3] = true;
        }
        su[6 * 4 + 3] = true;
        (sx, su)
    }
    fn num_path(&self) -> usize {
        1
    }
    fn path(
        &self,
        _x: &[f64],
        u: &[f64],
        c: &mut [f64],
        dcdx: &mut [f64],
        dcdu: &mut [f64],
    ) -> Result<(), EvalError> {
        c[0] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        dcdx.iter_mut().for_each(|d| *d = 0.0);
        dcdu[..3].copy_from_slice(&[2.0 * u[0], 2.0 * u[1], 2.0 * u[2]]);
        dcdu[3] = 0.0;
        Ok(())
    }
    fn path_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        (vec![false; 7], vec![true, true, true, false])
    }
}

/// Data of the 3-D landing burn (flat frame, z up, landing site at the origin).
#[derive(Clone, Debug)]
struct Landing3d {
    r0: [f64; 3],
    v0: [f64; 3],
    m0: f64,
    dry_mass_kg: f64,
    vf: [f64; 3],
    gravity: [f64; 3],
    thrust_max_n: f64,
    isp_s: f64,
    throttle_min: f64,
}

impl Landing3d {
    /// The vehicle's recovery engines without back-pressure loss (vacuum rating = sea-level
    /// rating: 3 × 25 kN, 311 s), from 1.5 km altitude, 500 m cross-range, falling at 250 m/s
    /// with 36 m/s horizontal velocity, 1300 kg; touchdown at the origin at (0, 0, −2) m/s.
    /// Falling that fast, even minimum throttle would not stop the stage above the ground
    /// (stopping distance ≈ 1.7 km), so one burn from the start is a sensible landing; both
    /// problems keep the engine on throughout, as the LCvx formulation requires.
    fn new() -> Self {
        let prop = Propulsion::from_config(&EngineConfig {
            exit_area_m2: 0.0,
            ..EngineConfig::default()
        });
        Self {
            r0: [500.0, 0.0, 1500.0],
            v0: [-30.0, 20.0, -250.0],
            m0: 1300.0,
            dry_mass_kg: 950.0,
            vf: [0.0, 0.0, -2.0],
            gravity: [0.0, 0.0, -G0_M_S2],
            thrust_max_n: prop.engines * prop.thrust_vac_n,
            isp_s: prop.isp_vac_s,
            throttle_min: prop.throttle_min,
        }
    }
    /// α = 1/(g0 Isp), kg/(N·s).
    fn alpha(&self) -> f64 {
        1.0 / (G0_M_S2 * self.isp_s)
    }

    /// Single burn phase, free final time, `segments` segments; a straight-line guess.
    fn ocp(&self, segments: usize) -> (Ocp, OcpGuess) {
        let inf = f64::INFINITY;
        let d = Arc::new(FlatBurn {
            thrust_max_n: self.thrust_max_n,
            mass_flow_max_kg_s: self.thrust_max_n * self.alpha(),
            gravity: self.gravity,
        });
        let mut scaling = vec![Scaling::new(0.0, 1000.0); 3];
        scaling.extend([Scaling::new(0.0, 100.0); 3]);
        scaling.push(Scaling::new(self.m0, 100.0));
        let x0: Vec<f64> = self
            .r0
            .iter()
            .chain(&self.v0)
            .copied()
            .chain([self.m0])
            .collect();
        let mut ph = Phase::new("landing burn", d, segments)
            .with_state_scaling(scaling)
            .with_initial_state(&x0);
        ph.state_lower = vec![-inf, -inf, 0.0, -inf, -inf, -inf, self.dry_mass_kg];
        ph.state_upper = vec![inf, inf, inf, inf, inf, inf, self.m0];
        ph.control_lower = vec![-1.1, -1.1, -1.1, self.throttle_min];
        ph.control_upper = vec![1.1, 1.1, 1.1, 1.0];
        ph.path_lower = vec![1.0];
        ph.path_upper = vec![1.0];
        ph.duration_scaling = Scaling::new(0.0, 10.0);
        ph.duration_upper = 100.0;
        ph.control_smoothing = 1e-5;
        let xf: Vec<f64> = [0.0; 3].iter().chain(&self.vf).copied().collect();
        ph.final_state_lower = xf.iter().copied().chain([self.dry_mass_kg]).collect();
        ph.final_state_upper = xf.iter().copied().chain([self.m0]).collect();
        let ocp = Ocp {
            phases: vec![ph],
            parameters: vec![],
            events: vec![],
            objective: Arc::new(LinearEvent {
                terms: vec![(EventVar::FinalState { phase: 0, index: 6 }, -1.0)],
                constant: 0.0,
            }),
            objective_scale: 100.0,
        };
        // guess: constant deceleration in 12 s at 60 % throttle, thrust up
        let t_g = 12.0;
        let mut x1 = xf.clone();
        x1.push(self.m0 - 0.6 * t_g * self.thrust_max_n * self.alpha());
        let u = [0.0, 0.0, 1.0, 0.6];
        let guess = OcpGuess {
            phases: vec![PhaseGuess::linear(t_g, &x0, &x1, &u, &u)],
            parameters: vec![],
            multipliers: None,
        };
        (ocp, guess)
    }
}

/// Solution of the convexified problem at one final time.
struct Lcvx {
    final_mass_kg: f64,
    /// max over the nodes of σ − ‖u‖ (0 when the relaxation is lossless), m/s².
    relaxation_gap: f64,
    /// Throttle T/T_max = σ e^z / T_max at the nodes.
    throttle: Vec<f64>,
    /// Clarabel iterations (all relinearisations).
    iterations: u32,
}

/// The lossless convexification (Açıkmeşe & Ploen 2007; Blackmore et al. 2010) at final time
/// `tf` on `n` intervals: per node r, v, z = ln m, u = T/m, σ (≥ ‖T‖/m),
///
/// ```text
///   max z_N  s.t.  ‖u_k‖ ≤ σ_k,
///                  ρ1 e^{−ẑ_k}(1 − δ_k + δ_k²/2) ≤ σ_k ≤ ρ2 e^{−ẑ_k}(1 − δ_k),  δ_k = z_k − ẑ_k,
///                  r_z ≥ 0, z ≥ ln m_dry, boundary conditions,
///                  first-order hold on u, σ (exact integration of the linear dynamics):
///                  v_{k+1} = v_k + Δt (u_k + u_{k+1})/2 + g Δt,
///                  r_{k+1} = r_k + Δt v_k + Δt² (2u_k + u_{k+1})/6 + g Δt²/2,
///                  z_{k+1} = z_k − α Δt (σ_k + σ_{k+1})/2.
/// ```
///
/// The bounds on σ are the papers' Taylor expansions of ρ e^{−z}; the papers expand about
/// ẑ = ln(m0 − α ρ2 t) (first pass). Here the expansion is then repeated about the previous
/// solution's z until it no longer moves (< 1e-10), so at the fixed point the bounds are the
/// exact ρ e^{−z} (value and slope). Returns `None` when clarabel finds no solution
/// (infeasible final time).
fn lcvx(p: &Landing3d, tf: f64, n: usize, max_passes: usize) -> Option<Lcvx> {
    let nv = 11 * (n + 1);
    let (ir, iv, iz, iu, is) = (
        |k: usize, i: usize| 11 * k + i,
        |k: usize, i: usize| 11 * k + 3 + i,
        |k: usize| 11 * k + 6,
        |k: usize, i: usize| 11 * k + 7 + i,
        |k: usize| 11 * k + 10,
    );
    let dt = tf / n as f64;
    let alpha = p.alpha();
    let (rho1, rho2) = (p.throttle_min * p.thrust_max_n, p.thrust_max_n);
    let mut zhat: Vec<f64> = (0..=n)
        .map(|k| {
            (p.m0 - alpha * rho2 * k as f64 * dt)
                .max(p.dry_mass_kg)
                .ln()
        })
        .collect();
    let mut q = vec![0.0; nv];
    q[iz(n)] = -1.0;
    let pm = CscMatrix::<f64>::zeros((nv, nv));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut iterations = 0;
    let mut x = Vec::new();
    for _pass in 0..max_passes {
        let (mut ii, mut jj, mut vv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut row = 0;
        let mut add = |row: usize, col: usize, val: f64| {
            ii.push(row);
            jj.push(col);
            vv.push(val);
        };
        // equalities
        for i in 0..3 {
            add(row, ir(0, i), 1.0);
            b.push(p.r0[i]);
            row += 1;
            add(row, iv(0, i), 1.0);
            b.push(p.v0[i]);
            row += 1;
            add(row, ir(n, i), 1.0);
            b.push(0.0);
            row += 1;
            add(row, iv(n, i), 1.0);
            b.push(p.vf[i]);
            row += 1;
        }
        add(row, iz(0), 1.0);
        b.push(p.m0.ln());
        row += 1;
        for k in 0..n {
            for i in 0..3 {
                add(row, iv(k + 1, i), 1.0);
                add(row, iv(k, i), -1.0);
                add(row, iu(k, i), -dt / 2.0);
                add(row, iu(k + 1, i), -dt / 2.0);
                b.push(p.gravity[i] * dt);
                row += 1;
                add(row, ir(k + 1, i), 1.0);
                add(row, ir(k, i), -1.0);
                add(row, iv(k, i), -dt);
                add(row, iu(k, i), -dt * dt / 3.0);
                add(row, iu(k + 1, i), -dt * dt / 6.0);
                b.push(p.gravity[i] * dt * dt / 2.0);
                row += 1;
            }
            add(row, iz(k + 1), 1.0);
            add(row, iz(k), -1.0);
            add(row, is(k), alpha * dt / 2.0);
            add(row, is(k + 1), alpha * dt / 2.0);
            b.push(0.0);
            row += 1;
        }
        let n_eq = row;
        // linear inequalities b − A x ≥ 0
        for k in 0..=n {
            let e2 = rho2 * (-zhat[k]).exp();
            add(row, is(k), 1.0);
            add(row, iz(k), e2);
            b.push(e2 * (1.0 + zhat[k]));
            row += 1;
            add(row, ir(k, 2), -1.0);
            b.push(0.0);
            row += 1;
            add(row, iz(k), -1.0);
            b.push(-p.dry_mass_kg.ln());
            row += 1;
        }
        let n_ineq = row - n_eq;
        let mut cones = vec![
            SupportedConeT::ZeroConeT(n_eq),
            SupportedConeT::NonnegativeConeT(n_ineq),
        ];
        // ‖u_k‖ ≤ σ_k
        for k in 0..=n {
            add(row, is(k), -1.0);
            b.push(0.0);
            row += 1;
            for i in 0..3 {
                add(row, iu(k, i), -1.0);
                b.push(0.0);
                row += 1;
            }
            cones.push(SupportedConeT::SecondOrderConeT(4));
        }
        // ρ1 e^{−ẑ}(1 − δ + δ²/2) ≤ σ  ⇔  δ² ≤ w = 2σ/a − 2 + 2δ (a = ρ1 e^{−ẑ}):
        // ((w + 1)/2, δ, (w − 1)/2) in the second-order cone
        for k in 0..=n {
            let a = rho1 * (-zhat[k]).exp();
            add(row, is(k), -1.0 / a);
            add(row, iz(k), -1.0);
            b.push(-(zhat[k] + 0.5));
            row += 1;
            add(row, iz(k), -1.0);
            b.push(-zhat[k]);
            row += 1;
            add(row, is(k), -1.0 / a);
            add(row, iz(k), -1.0);
            b.push(-(zhat[k] + 1.5));
            row += 1;
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
        let a_mat = CscMatrix::new_from_triplets(row, nv, ii, jj, vv);
        let mut solver = DefaultSolver::new(&pm, &q, &a_mat, &b, &cones, settings.clone()).ok()?;
        solver.solve();
        iterations += solver.solution.iterations;
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return None;
        }
        x = solver.solution.x.clone();
        let change = (0..=n)
            .map(|k| (x[iz(k)] - zhat[k]).abs())
            .fold(0.0, f64::max);
        for k in 0..=n {
            zhat[k] = x[iz(k)];
        }
        if change < 1e-10 {
            break;
        }
    }
    let relaxation_gap = (0..=n)
        .map(|k| {
            let un = (0..3).map(|i| x[iu(k, i)].powi(2)).sum::<f64>().sqrt();
            x[is(k)] - un
        })
        .fold(0.0, f64::max);
    let throttle = (0..=n)
        .map(|k| x[is(k)] * x[iz(k)].exp() / p.thrust_max_n)
        .collect();
    Some(Lcvx {
        final_mass_kg: x[iz(n)].exp(),
        relaxation_gap,
        throttle,
        iterations,
    })
}

/// Maximises the LCvx final mass over the final time: a scan (1 s steps, first-pass
/// linearisation), then golden-section search (to 1e-3 s; m_f is flat there) around the best
/// scan point with the converged linearisation. Returns (t_f, solution, SOCPs solved).
fn lcvx_free_time(p: &Landing3d, n: usize) -> (f64, Lcvx, usize) {
    let mut solves = 0;
    let mut best: Option<(f64, f64)> = None;
    let mut tf = 4.0;
    while tf <= 30.0 {
        solves += 1;
        if let Some(s) = lcvx(p, tf, n, 1) {
            if best.is_none_or(|b| s.final_mass_kg > b.1) {
                best = Some((tf, s.final_mass_kg));
            }
        }
        tf += 1.0;
    }
    let t0 = best.expect("some feasible final time").0;
    let mut f = |t: f64| {
        solves += 1;
        lcvx(p, t, n, 8).map_or(f64::NEG_INFINITY, |s| s.final_mass_kg)
    };
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (t0 - 1.0, t0 + 1.0);
    let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-3 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = f(d);
        }
    }
    let t = 0.5 * (a + b);
    let s = lcvx(p, t, n, 8).expect("optimal final time feasible");
    (t, s, solves + 1)
}

/// Solves the 3-D landing OCP on `segments` segments; returns (m_f, t_f).
fn ocp_landing(p: &Landing3d, segments: usize, reference_kg: f64) -> (f64, f64) {
    let (problem, guess) = p.ocp(segments);
    let sol = ocp::solve(&problem, &guess, &SqpSettings::default()).unwrap();
    let mf = sol.phases[0].final_state()[6];
    let tf = sol.phases[0].duration;
    eprintln!(
        "ocp N={segments}: {} mf={mf:.4} tf={tf:.4} (lcvx {reference_kg:.4}, diff {:+.4})",
        summary(&sol),
        mf - reference_kg
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    let xf = sol.phases[0].final_state();
    assert!(
        xf[..3].iter().all(|r| r.abs() < 0.1),
        "touchdown miss {xf:?}"
    );
    (mf, tf)
}

/// Solves the LCvx with the free final time on `n` intervals and checks it is lossless.
fn lcvx_landing(p: &Landing3d, n: usize) -> (f64, Lcvx) {
    let t_start = std::time::Instant::now();
    let (tf, s, solves) = lcvx_free_time(p, n);
    let tau_min = s.throttle.iter().copied().fold(f64::INFINITY, f64::min);
    let tau_max = s.throttle.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "lcvx N={n}: tf={tf:.4} mf={:.4} gap={:.1e} throttle [{tau_min:.4}, {tau_max:.4}] \
         ({solves} SOCPs, {} ipm it in the last) {:.2}s",
        s.final_mass_kg,
        s.relaxation_gap,
        s.iterations,
        t_start.elapsed().as_secs_f64()
    );
    // lossless: ‖u‖ = σ at every node (σ ≈ 30–70 m/s²)
    assert!(s.relaxation_gap < 1e-4, "relaxation not lossless");
    assert!(tau_min > p.throttle_min - 1e-6 && tau_max < 1.0 + 1e-6);
    (tf, s)
}

/// 3-D landing burn (flat frame, constant gravity, aerodynamics and rotation off, no
/// back-pressure loss, throttle in [0.49, 1], free final time, from 1.5 km) against the
/// lossless convexification solved here with clarabel plus a line search on t_f: final masses
/// within 0.5 kg (the requirement). Observed (see `val_lossless_convexification_mesh`): the
/// LCvx changes by 1.0e-3 kg from 100 to 200 intervals (second order, so ~3e-3 kg at the 60
/// used here), the OCP by 5e-4 kg from 30 to 60 segments, and the finer solutions agree within
/// 1e-3 kg, so we also assert 0.01 kg here and the final time within 0.1 s (m_f is flat in t_f:
/// the OCP's t_f moves by 0.02 s between meshes). The
/// relaxation is checked to be lossless (σ = ‖u‖ at every node within 1e-4 m/s²).
#[test]
fn val_lossless_convexification_landing() {
    let p = Landing3d::new();
    let (tf_ref, lc) = lcvx_landing(&p, 60);
    let (mf, tf) = ocp_landing(&p, 30, lc.final_mass_kg);
    assert!(
        (mf - lc.final_mass_kg).abs() <= 0.5,
        "OCP m_f {mf} vs LCvx {}",
        lc.final_mass_kg
    );
    assert!((mf - lc.final_mass_kg).abs() <= 0.01);
    assert!((tf - tf_ref).abs() < 0.1, "final time {tf} vs {tf_ref}");
}

/// Discretisation errors of both sides of `val_lossless_convexification_landing`: doubling the
/// LCvx intervals (100 → 200) and the OCP segments (30 → 60) changes each final mass by less
/// than 0.01 kg, and the finer solutions agree within 0.01 kg. (~25 s in debug: ignored.)
#[test]
#[ignore]
fn val_lossless_convexification_mesh() {
    let p = Landing3d::new();
    let (_, la) = lcvx_landing(&p, 100);
    let (_, lb) = lcvx_landing(&p, 200);
    let (m30, _) = ocp_landing(&p, 30, lb.final_mass_kg);
    let (m60, _) = ocp_landing(&p, 60, lb.final_mass_kg);
    assert!((la.final_mass_kg - lb.final_mass_kg).abs() < 0.01);
    assert!((m30 - m60).abs() < 0.01);
    assert!((m60 - lb.final_mass_kg).abs() < 0.01);
}

// ---------------------------------------------------------------------------------------------
// 3. The SQP's second-order-cone constraint path
// ---------------------------------------------------------------------------------------------

/// x = (x1, x2, x3): a nonlinear equality x3 = e^{x1} and the cone ‖(x1 − 0.2, x2)‖ ≤ 1.
/// Active case: minimise −x1 − 2 x2 + 0.1 x3² (unbounded without the cone, so it is active).
/// Inactive case: minimise (x1 − 0.5)² + (x2 − 0.3)² + x3, optimum (0, 0.3, 1) (from
/// 2(x1 − 0.5) + e^{x1} = 0), strictly inside the cone.
struct SocProblem {
    active: bool,
}

impl Nlp for SocProblem {
    fn num_variables(&self) -> usize {
        3
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-10.0);
        upper.fill(10.0);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 0.0;
        upper[0] = 0.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 2)]
    }
    fn hessian_structure(&self) -> Vec<HessianBlockShape> {
        vec![HessianBlockShape {
            vars: vec![0, 1, 2],
            convex: false,
        }]
    }
    fn soc_constraints(&self) -> Vec<SocConstraint> {
        vec![SocConstraint {
            vars: vec![0, 1],
            factor: vec![1.0, 1.0],
            offset: vec![-0.2, 0.0],
            radius: 1.0,
        }]
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(if self.active {
            -x[0] - 2.0 * x[1] + 0.1 * x[2] * x[2]
        } else {
            (x[0] - 0.5).powi(2) + (x[1] - 0.3).powi(2) + x[2]
        })
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[2] - x[0].exp();
        Ok(())
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        if self.active {
            grad.copy_from_slice(&[-1.0, -2.0, 0.2 * x[2]]);
        } else {
            grad.copy_from_slice(&[2.0 * (x[0] - 0.5), 2.0 * (x[1] - 0.3), 1.0]);
        }
        Ok(())
    }
    fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        values[0] = -x[0].exp();
        values[1] = 1.0;
        Ok(())
    }
    fn hessian(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        blocks: &mut [Vec<f64>],
    ) -> Result<(), EvalError> {
        let h = &mut blocks[0];
        h.fill(0.0);
        h[0] = -lambda[0] * x[0].exp();
        if self.active {
            h[8] = 0.2 * sigma;
        } else {
            h[0] += 2.0 * sigma;
            h[4] = 2.0 * sigma;
        }
        Ok(())
    }
}

/// The SQP with an exact second-order cone, both cases started outside the cone (the solver
/// projects the start): the active case against the minimiser of the objective along the
/// cone's boundary (x1 = 0.2 + cos θ, x2 = sin θ, x3 = e^{x1}; a 1-D scan plus golden-section
/// search in θ), the inactive case against its analytic interior optimum. Status optimal, the
/// cone met within 1e-8 (and active in the active case), the objective within 1e-9.
///
/// Point tolerance: with the default clarabel tolerance (1e-9) the active case stops
/// 4e-6 from the optimum (status optimal, at any `tol_optimality`): along the cone's boundary
/// the objective is flat, so the subproblem's primal is only determined to ~√1e-9, and the
/// stationarity measure, built from the subproblem's cone duals, does not see it (there is no
/// cone complementarity check). We assert 1e-4 there and 1e-6 with `qp_tolerance` = 1e-12
/// (observed 2e-7); an ordinary nonlinear inequality instead of the cone reaches 3e-8.
#[test]
fn val_nlp_second_order_cone() {
    let f_theta = |t: f64| {
        let x1 = 0.2 + t.cos();
        -x1 - 2.0 * t.sin() + 0.1 * (2.0 * x1).exp()
    };
    let n = 20_000;
    let pi = std::f64::consts::PI;
    let theta = |k: usize| -pi + 2.0 * pi * k as f64 / n as f64;
    let k = (0..n)
        .min_by(|&a, &b| f_theta(theta(a)).total_cmp(&f_theta(theta(b))))
        .unwrap();
    let step = 2.0 * pi / n as f64;
    let (mut a, mut b) = (theta(k) - step, theta(k) + step);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-13 {
        let (c, d) = (b - phi * (b - a), a + phi * (b - a));
        if f_theta(c) < f_theta(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let th = 0.5 * (a + b);
    let x1 = 0.2 + th.cos();
    let active_ref = [x1, th.sin(), x1.exp()];
    for (qp_tolerance, point_tol) in [(1e-9, 1e-4), (1e-12, 1e-6)] {
        for (active, reference) in [(true, active_ref), (false, [0.0, 0.3, 1.0])] {
            let mut prob = SocProblem { active };
            let f_ref = prob.objective(&reference).unwrap();
            let settings = SqpSettings {
                qp_tolerance,
                ..SqpSettings::default()
            };
            let sol = SqpSolver::new(settings)
                .solve(&mut prob, &[2.0, 2.0, 0.0])
                .unwrap();
            let err = sol
                .x
                .iter()
                .zip(&reference)
                .map(|(x, r)| (x - r).abs())
                .fold(0.0, f64::max);
            let cone = ((sol.x[0] - 0.2).powi(2) + sol.x[1].powi(2)).sqrt();
            eprintln!(
                "soc qp_tol={qp_tolerance:.0e} active={active}: {} x={:?} ref={reference:?} \
                 err={err:.1e} f-f*={:.1e} |.|={cone:.10} it={}",
                sol.status,
                sol.x,
                sol.objective - f_ref,
                sol.stats.iterations
            );
            assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
            assert!(err < point_tol, "point error {err}");
            assert!((sol.objective - f_ref).abs() < 1e-9);
            assert!(cone <= 1.0 + 1e-8);
            if active {
                assert!(cone > 1.0 - 1e-8, "cone should be active");
            }
        }
    }
}
