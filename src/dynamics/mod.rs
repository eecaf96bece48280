//! The 3-DoF equations of motion of the recovering stage (seed 001 eq. 1; SPEC §2.6).
//!
//! State `x = [r, v, m]` in the Earth-centred Earth-fixed (rotating) frame: position r (m),
//! Earth-relative velocity v (m/s), mass m (kg). Controls: the unit body axis u (from the nozzles
//! toward the top; the thrust direction while burning, the attitude while coasting) and the
//! throttle τ (used only while burning).
//!
//! ```text
//! ṙ = v
//! v̇ = g(r) + k_p · (−D v̂ + q S (C_L/sin α) k) / m + F u / m − 2Ω×v − Ω×(Ω×r)
//! ṁ = −ṁ_engine(τ)            (0 while coasting)
//! ```
//!
//! with `q = ½ρV²`, `D = q S C_D(M, cos α)` (times `[vehicle.aero] drag_scale`, 1 by default), `cos α = −u·v̂` (α ≈ 0 falling base-first) and the
//! lift direction `k = (v̂ × u) × v̂ = u − (u·v̂) v̂`, whose norm is sin α, so the lift
//! `L k̂ = q S (C_L/sin α) k` stays smooth through α = 0 (SPEC §2.4; no side force). The plume
//! factor `k_p = k_min + (1 − k_min) exp(−C_T/C_T0)`, `C_T = F/(q S)`, reduces the aerodynamic
//! force during burns (seed 001 §3.5; a documented modelling assumption, SPEC §2.3); `k_p = 1`
//! while coasting. The air is at rest in the Earth-fixed frame (no winds), so v is also the
//! air-relative velocity. The speed entering v̂ and Mach is `V = √(v·v + ε²)`, ε = 1 mm/s, so the
//! model is defined at rest. ρ, the ambient pressure and the speed of sound come from
//! [`atmosphere::us76_smooth`], the US 1976 atmosphere blended to C² over ±300 m at its
//! lapse-rate breakpoints, so that the optimiser's exact second derivatives are continuous.
//!
//! Every model is generic over [`Scalar`]; [`RecoveryDynamics::jacobian`] evaluates it once with
//! [`Dual<11>`] seeded on (r, v, m, u, τ) for the exact Jacobian — the equations are written
//! once and serve both the integrators and the optimiser. The dynamics know nothing of
//! integrators (see `crate::integrators`).

use std::sync::Arc;

use crate::aero::plume::PlumeInteraction;
use crate::aero::{AeroModel, TrimCorridor};
use crate::atmosphere;
use crate::autodiff::{vec3, Dual, Scalar};
use crate::config::Config;
use crate::earth::Earth;
use crate::vehicle::{loads, Vehicle};

/// Number of states (r, v, m).
pub const NX: usize = 7;
/// Number of controls (u, τ).
pub const NU: usize = 4;
/// Speed regularisation ε, m/s.
const SPEED_EPS_M_S: f64 = 1e-3;

/// Loads and flight variables along with the state derivative.
#[derive(Clone, Copy, Debug)]
pub struct FlightState<S> {
    /// Altitude above the figure, m.
    pub altitude_m: S,
    /// Earth-relative speed, m/s.
    pub speed_m_s: S,
    /// Mach number.
    pub mach: S,
    /// Dynamic pressure, Pa.
    pub dynamic_pressure_pa: S,
    /// Stagnation heat flux, W/m².
    pub heat_flux_w_m2: S,
    /// Axial load, g0.
    pub axial_load_g: S,
    /// cos α = −u·v̂ (with u normalised).
    pub cos_alpha: S,
    /// Thrust, N (0 while coasting).
    pub thrust_n: S,
}

/// The recovery dynamics: Earth, vehicle and aerodynamic model.
#[derive(Clone)]
pub struct RecoveryDynamics {
    /// Earth model.
    pub earth: Earth,
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Trimmed aerodynamics; `None` turns aerodynamic forces off.
    pub aero: Option<Arc<dyn AeroModel>>,
    /// Plume interaction.
    pub plume: PlumeInteraction,
    /// Factor on the drag coefficient (`[vehicle.aero] drag_scale`, 1 by default).
    pub drag_scale: f64,
    /// The trim corridor α ≤ α_max(M) of the same aerodynamic database, when imposed
    /// (`[constraints] trim_corridor`); the recovery problems bound it in the aerodynamic phase.
    pub trim_corridor: Option<Arc<TrimCorridor>>,
}

impl std::fmt::Debug for RecoveryDynamics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecoveryDynamics")
            .field("earth", &self.earth)
            .field("vehicle", &self.vehicle)
            .field("aero", &self.aero.is_some())
            .field("plume", &self.plume)
            .field("drag_scale", &self.drag_scale)
            .field("trim_corridor", &self.trim_corridor.is_some())
            .finish()
    }
}

impl RecoveryDynamics {
    /// Build from a configuration with a given aerodynamic model (ignored when
    /// `[vehicle.aero] enabled = false`).
    pub fn new(cfg: &Config, aero: Option<Arc<dyn AeroModel>>) -> Self {
        Self {
            earth: Earth::from_config(&cfg.environment),
            vehicle: Vehicle::from_config(&cfg.vehicle),
            aero: if cfg.vehicle.aero.enabled { aero } else { None },
            plume: PlumeInteraction {
                k_min: cfg.vehicle.aero.plume_k_min,
                ct0: cfg.vehicle.aero.plume_ct0,
            },
            drag_scale: cfg.vehicle.aero.drag_scale,
            trim_corridor: None,
        }
    }

    /// Build from a configuration with its trimmed aerodynamic model
    /// ([`crate::aero::trimmed_model_for`]: the configured trimmed table, else the built-in
    /// model or the configured geometry's table computed in memory) and, when
    /// `[constraints] trim_corridor` and the aerodynamics are on, the trim corridor of the same
    /// database ([`crate::aero::aero_models_for`]).
    pub fn from_config(cfg: &Config) -> crate::aero::Result<Self> {
        let with_corridor = cfg.constraints.trim_corridor && cfg.vehicle.aero.enabled;
        let (model, corridor) = crate::aero::aero_models_for(cfg, with_corridor)?;
        let mut d = Self::new(cfg, Some(Arc::new(model)));
        d.trim_corridor = corridor.map(Arc::new);
        Ok(d)
    }

    /// State derivative and flight state at `x`, controls `u` (body axis) and `tau`
    /// (throttle), with the engines `burning` or not.
    pub fn evaluate<S: Scalar>(
        &self,
        x: &[S; NX],
        u: &[S; 3],
        tau: S,
        burning: bool,
    ) -> ([S; NX], FlightState<S>) {
        let r = [x[0], x[1], x[2]];
        let v = [x[3], x[4], x[5]];
        let m = x[6];
        let h = self.earth.altitude(&r);
        let atm = atmosphere::us76_smooth(h.re());
        let rho = h.chain(atm.density_kg_m3, atm.ddensity_dh, atm.d2density_dh2);
        let p_atm = h.chain(atm.pressure_pa, atm.dpressure_dh, atm.d2pressure_dh2);
        let a_snd = h.chain(
            atm.speed_of_sound_m_s,
            atm.dspeed_of_sound_dh,
            atm.d2speed_of_sound_dh2,
        );
        let speed = (vec3::dot(&v, &v) + SPEED_EPS_M_S * SPEED_EPS_M_S).sqrt();
        let vhat = vec3::scale(&v, S::cst(1.0) / speed);
        let un = vec3::norm(u);
        let uhat = vec3::scale(u, S::cst(1.0) / un);
        let udotv = vec3::dot(&uhat, &vhat);
        let cos_alpha = -udotv;
        let q = loads::dynamic_pressure_pa(rho, speed);
        let mach = speed / a_snd;
        let s_ref = self.vehicle.reference_area_m2;
        let qs = q * s_ref;

        let thrust = if burning {
            self.vehicle.propulsion.thrust_n(tau, p_atm)
        } else {
            S::cst(0.0)
        };

        // Aerodynamic acceleration.
        let mut a_aero = [S::cst(0.0); 3];
        if let Some(model) = &self.aero {
            let c = model.coefficients(mach.re(), cos_alpha.re());
            let cd =
                mach.chain2(cos_alpha, c.cd, [c.dcd_dmach, c.dcd_dcos], c.d2cd) * self.drag_scale;
            let cls = mach.chain2(
                cos_alpha,
                c.cl_over_sin,
                [c.dcl_over_sin_dmach, c.dcl_over_sin_dcos],
                c.d2cl_over_sin,
            );
            let k_lift = vec3::sub(&uhat, &vec3::scale(&vhat, udotv));
            let kp = if burning {
                // C_T = F/(qS); the tiny offset keeps it finite (→ k_min) at q = 0.
                let ct = thrust / (qs + 1e-9);
                let (k, dk, d2k) = self.plume.factor_and_derivatives(ct.re());
                ct.chain(k, dk, d2k)
            } else {
                S::cst(1.0)
            };
            let scale = qs * kp / m;
            for i in 0..3 {
                a_aero[i] = (k_lift[i] * cls - vhat[i] * cd) * scale;
            }
        }

        let g = self.earth.gravity(&r);
        let a_rot = self.earth.rotation_acceleration(&r, &v);
        let f_over_m = thrust / m;
        let mut xdot = [S::cst(0.0); NX];
        for i in 0..3 {
            xdot[i] = v[i];
            xdot[3 + i] = g[i] + a_aero[i] + uhat[i] * f_over_m + a_rot[i];
        }
        xdot[6] = if burning {
            -self.vehicle.propulsion.mass_flow_kg_s(tau)
        } else {
            S::cst(0.0)
        };

        let axial = vec3::dot(&a_aero, &uhat) + f_over_m;
        let state = FlightState {
            altitude_m: h,
            speed_m_s: speed,
            mach,
            dynamic_pressure_pa: q,
            heat_flux_w_m2: loads::heat_flux_w_m2(rho, speed, self.vehicle.effective_nose_radius_m),
            axial_load_g: loads::axial_load_g(axial),
            cos_alpha,
            thrust_n: thrust,
        };
        (xdot, state)
    }

    /// State derivative only (f64), for the integrators.
    pub fn derivative(&self, x: &[f64; NX], u: &[f64; 3], tau: f64, burning: bool) -> [f64; NX] {
        self.evaluate(x, u, tau, burning).0
    }

    /// State derivative and its exact Jacobian with respect to `[x (7), u (3), τ]`, row-major
    /// `jac[i][j] = ∂ẋ_i/∂z_j`, plus the flight state with the Jacobian of each load.
    pub fn jacobian(&self, x: &[f64; NX], u: &[f64; 3], tau: f64, burning: bool) -> Linearisation {
        type D = Dual<11>;
        let xd: [D; NX] = std::array::from_fn(|i| D::variable(x[i], i));
        let ud = [
            D::variable(u[0], 7),
            D::variable(u[1], 8),
            D::variable(u[2], 9),
        ];
        let td = D::variable(tau, 10);
        let (f, s) = self.evaluate(&xd, &ud, td, burning);
        let mut out = Linearisation {
            f: f.map(|d| d.re),
            jac: f.map(|d| d.eps),
            loads: [0.0; 4],
            loads_jac: [[0.0; 11]; 4],
        };
        for (k, l) in [
            s.dynamic_pressure_pa,
            s.heat_flux_w_m2,
            s.axial_load_g,
            s.cos_alpha,
        ]
        .iter()
        .enumerate()
        {
            out.loads[k] = l.re;
            out.loads_jac[k] = l.eps;
        }
        out
    }
}

/// The dynamics and loads linearised at one point.
#[derive(Clone, Copy, Debug)]
pub struct Linearisation {
    /// ẋ.
    pub f: [f64; NX],
    /// ∂ẋ/∂[x, u, τ], 7 × 11.
    pub jac: [[f64; 11]; NX],
    /// Dynamic pressure (Pa), heat flux (W/m²), axial load (g0), cos α.
    pub loads: [f64; 4],
    /// Their Jacobians with respect to `[x, u, τ]`.
    pub loads_jac: [[f64; 11]; 4],
}
