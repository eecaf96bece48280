//! Self-contained reference optimal control problems, used by the solver benchmark and the
//! validation tests (whose independent reference solutions live with the tests).
//!
//! - Vertical (1-D) landing with constant gravity: ḣ = v, v̇ = −g + T τ/m, ṁ = −T τ/(g₀ I_sp),
//!   free final time, h_f = 0, v_f given. The fuel optimum is free fall then full thrust
//!   (Meditch 1964, "On the problem of optimal thrust programming for a lunar soft landing",
//!   IEEE Trans. Automatic Control 9(4)). Transcribed as coast + burn phases, optionally with
//!   an extra burn first that the optimum removes (a vanishing phase).
//! - Brachistochrone: ẋ = v sin θ, ẏ = v cos θ (y downward), v̇ = g cos θ, minimum time to a
//!   given point (Bernoulli 1696; solution a cycloid).

use std::sync::Arc;

use crate::nlp::EvalError;

use super::guess::{OcpGuess, PhaseGuess};
use super::problem::{EventVar, LinearEvent, Ocp, Phase, PhaseDynamics, Scaling};

/// Standard gravity g₀ used in the rocket equation, m/s².
pub const G0_M_S2: f64 = 9.80665;

/// 1-D vertical dynamics, states (altitude m, vertical velocity m/s, mass kg), control the
/// throttle τ (burning) or none (coasting).
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalDynamics {
    /// Full thrust, N.
    pub thrust_n: f64,
    /// Specific impulse, s.
    pub isp_s: f64,
    /// Gravitational acceleration, m/s².
    pub gravity_m_s2: f64,
    /// Engine on (one control, the throttle) or off (no control).
    pub burning: bool,
}

impl PhaseDynamics for VerticalDynamics {
    fn nx(&self) -> usize {
        3
    }
    fn nu(&self) -> usize {
        usize::from(self.burning)
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let m = x[2];
        if m <= 0.0 {
            return Err(EvalError::new(format!("non-positive mass {m} kg")));
        }
        let tau = if self.burning { u[0] } else { 0.0 };
        let mdot = self.thrust_n / (G0_M_S2 * self.isp_s);
        f[0] = x[1];
        f[1] = -self.gravity_m_s2 + self.thrust_n * tau / m;
        f[2] = -mdot * tau;
        dfdx.iter_mut().for_each(|v| *v = 0.0);
        dfdx[1] = 1.0;
        dfdx[5] = -self.thrust_n * tau / (m * m);
        if self.burning {
            dfdu[0] = 0.0;
            dfdu[1] = self.thrust_n / m;
            dfdu[2] = -mdot;
        }
        Ok(())
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let mut sx = vec![false; 9];
        sx[1] = true;
        sx[5] = self.burning;
        let su = if self.burning {
            vec![false, true, true]
        } else {
            vec![]
        };
        (sx, su)
    }
}

/// Data of the vertical landing problem.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalLanding {
    /// Initial altitude, m.
    pub altitude_m: f64,
    /// Initial vertical velocity (negative downward), m/s.
    pub velocity_m_s: f64,
    /// Initial mass, kg.
    pub mass_kg: f64,
    /// Dry mass (lower bound of the mass), kg.
    pub dry_mass_kg: f64,
    /// Full thrust, N.
    pub thrust_n: f64,
    /// Specific impulse, s.
    pub isp_s: f64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// Minimum throttle.
    pub min_throttle: f64,
    /// Touchdown velocity (negative downward), m/s.
    pub touchdown_velocity_m_s: f64,
}

impl Default for VerticalLanding {
    /// A small first stage at the start of its landing burn region: 3 km, −250 m/s, 1100 kg,
    /// 75 kN, I_sp 311 s, minimum throttle 0.49, touchdown at −2 m/s.
    fn default() -> Self {
        Self {
            altitude_m: 3000.0,
            velocity_m_s: -250.0,
            mass_kg: 1100.0,
            dry_mass_kg: 950.0,
            thrust_n: 75_000.0,
            isp_s: 311.0,
            gravity_m_s2: 9.81,
            min_throttle: 0.49,
            touchdown_velocity_m_s: -2.0,
        }
    }
}

impl VerticalLanding {
    fn dynamics(&self, burning: bool) -> Arc<VerticalDynamics> {
        Arc::new(VerticalDynamics {
            thrust_n: self.thrust_n,
            isp_s: self.isp_s,
            gravity_m_s2: self.gravity_m_s2,
            burning,
        })
    }

    fn phase(&self, name: &str, burning: bool, segments: usize) -> Phase {
        let mut ph = Phase::new(name, self.dynamics(burning), segments).with_state_scaling(vec![
            Scaling::new(0.0, 1000.0),
            Scaling::new(0.0, 100.0),
            Scaling::new(self.mass_kg, 100.0),
        ]);
        ph.state_lower = vec![0.0, f64::NEG_INFINITY, self.dry_mass_kg];
        ph.state_upper = vec![f64::INFINITY, f64::INFINITY, self.mass_kg];
        if burning {
            ph.control_lower = vec![self.min_throttle];
            ph.control_upper = vec![1.0];
            // the control at a phase's first point is weakly determined by Hermite–Simpson;
            // a small regulariser keeps it from exploiting the discretisation
            ph.control_smoothing = 1e-4;
        }
        ph.duration_scaling = Scaling::new(0.0, 10.0);
        ph.duration_upper = 200.0;
        ph
    }

    /// Coast then burn; `segments` per phase. Returns the problem and a rough guess (coast to
    /// half the altitude, then a constant-deceleration burn).
    pub fn two_phase(&self, segments: usize) -> (Ocp, OcpGuess) {
        let coast = self.phase("coast", false, segments).with_initial_state(&[
            self.altitude_m,
            self.velocity_m_s,
            self.mass_kg,
        ]);
        let mut burn = self.phase("burn", true, segments);
        burn.final_state_lower = vec![0.0, self.touchdown_velocity_m_s, self.dry_mass_kg];
        burn.final_state_upper = vec![0.0, self.touchdown_velocity_m_s, self.mass_kg];
        let nph = 2;
        let ocp = Ocp {
            phases: vec![coast, burn],
            parameters: vec![],
            events: vec![],
            objective: Arc::new(LinearEvent {
                terms: vec![(
                    EventVar::FinalState {
                        phase: nph - 1,
                        index: 2,
                    },
                    -1.0,
                )],
                constant: 0.0,
            }),
            objective_scale: 100.0,
        };
        let guess = self.guess(&[]);
        (ocp, guess)
    }

    /// Burn (duration ≥ 0, which the optimum removes), coast, burn: a problem where a phase must
    /// vanish. `segments` per phase.
    pub fn three_phase(&self, segments: usize) -> (Ocp, OcpGuess) {
        let first = self
            .phase("first burn", true, segments)
            .with_initial_state(&[self.altitude_m, self.velocity_m_s, self.mass_kg]);
        let coast = self.phase("coast", false, segments);
        let mut burn = self.phase("burn", true, segments);
        burn.final_state_lower = vec![0.0, self.touchdown_velocity_m_s, self.dry_mass_kg];
        burn.final_state_upper = vec![0.0, self.touchdown_velocity_m_s, self.mass_kg];
        let ocp = Ocp {
            phases: vec![first, coast, burn],
            parameters: vec![],
            events: vec![],
            objective: Arc::new(LinearEvent {
                terms: vec![(EventVar::FinalState { phase: 2, index: 2 }, -1.0)],
                constant: 0.0,
            }),
            objective_scale: 100.0,
        };
        let guess = self.guess(&[2.0]);
        (ocp, guess)
    }

    /// Guess: optional leading burns of the given durations at minimum throttle (propagated
    /// roughly), a coast to 40 % of the altitude, then a burn decelerating uniformly to touchdown.
    fn guess(&self, first_burns: &[f64]) -> OcpGuess {
        let g = self.gravity_m_s2;
        let mut phases = Vec::new();
        let (mut h, mut v, mut m) = (self.altitude_m, self.velocity_m_s, self.mass_kg);
        let mdot = self.thrust_n / (G0_M_S2 * self.isp_s);
        for &d in first_burns {
            let a = -g + self.thrust_n * self.min_throttle / m;
            let (h1, v1, m1) = (
                h + v * d + 0.5 * a * d * d,
                v + a * d,
                m - mdot * self.min_throttle * d,
            );
            phases.push(PhaseGuess::linear(
                d,
                &[h, v, m],
                &[h1, v1, m1],
                &[self.min_throttle],
                &[self.min_throttle],
            ));
            (h, v, m) = (h1, v1, m1);
        }
        let hb = 0.4 * h;
        let vb = -(v * v + 2.0 * g * (h - hb)).sqrt();
        let tc = (v - vb) / g;
        phases.push(PhaseGuess::linear(
            tc.max(0.1),
            &[h, v, m],
            &[hb, vb, m],
            &[],
            &[],
        ));
        let vf = self.touchdown_velocity_m_s;
        let tb = 2.0 * hb / (vf - vb).abs().max(1.0);
        let mf = (m - 0.8 * mdot * tb).max(self.dry_mass_kg);
        phases.push(PhaseGuess::linear(
            tb,
            &[hb, vb, m],
            &[0.0, vf, mf],
            &[0.8],
            &[0.8],
        ));
        OcpGuess {
            phases,
            parameters: vec![],
            multipliers: None,
        }
    }
}

/// Brachistochrone dynamics: states (x m, y m downward, speed m/s), control θ rad from the
/// downward vertical.
#[derive(Debug, Clone, PartialEq)]
pub struct BrachistochroneDynamics {
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
}

impl PhaseDynamics for BrachistochroneDynamics {
    fn nx(&self) -> usize {
        3
    }
    fn nu(&self) -> usize {
        1
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let (s, c) = u[0].sin_cos();
        let v = x[2];
        f[0] = v * s;
        f[1] = v * c;
        f[2] = self.gravity_m_s2 * c;
        dfdx.iter_mut().for_each(|d| *d = 0.0);
        dfdx[2] = s;
        dfdx[5] = c;
        dfdu[0] = v * c;
        dfdu[1] = -v * s;
        dfdu[2] = -self.gravity_m_s2 * s;
        Ok(())
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let mut sx = vec![false; 9];
        sx[2] = true;
        sx[5] = true;
        (sx, vec![true; 3])
    }
}

/// Minimum-time brachistochrone from rest at the origin to (x_f, y_f) (y downward), with
/// `segments` segments. Returns the problem and a straight-line guess.
pub fn brachistochrone(
    xf_m: f64,
    yf_m: f64,
    gravity_m_s2: f64,
    segments: usize,
) -> (Ocp, OcpGuess) {
    let mut ph = Phase::new(
        "slide",
        Arc::new(BrachistochroneDynamics { gravity_m_s2 }),
        segments,
    )
    .with_initial_state(&[0.0, 0.0, 0.0]);
    ph.final_state_lower = vec![xf_m, yf_m, f64::NEG_INFINITY];
    ph.final_state_upper = vec![xf_m, yf_m, f64::INFINITY];
    ph.control_lower = vec![0.0];
    ph.control_upper = vec![std::f64::consts::PI];
    ph.duration_lower = 0.01;
    ph.duration_upper = 100.0;
    let ocp = Ocp {
        phases: vec![ph],
        parameters: vec![],
        events: vec![],
        objective: Arc::new(LinearEvent {
            terms: vec![(EventVar::Duration { phase: 0 }, 1.0)],
            constant: 0.0,
        }),
        objective_scale: 1.0,
    };
    let d = (xf_m * xf_m + yf_m * yf_m).sqrt();
    let theta = xf_m.atan2(yf_m);
    let vf = (2.0 * gravity_m_s2 * yf_m).max(0.0).sqrt();
    let t = 2.0 * d / vf.max(1e-3);
    let guess = OcpGuess {
        phases: vec![PhaseGuess::linear(
            t,
            &[0.0, 0.0, 0.0],
            &[xf_m, yf_m, vf],
            &[theta],
            &[theta],
        )],
        parameters: vec![],
        multipliers: None,
    };
    (ocp, guess)
}

/// 3-D point mass in constant gravity (−g ẑ) with quadratic drag in an exponential
/// atmosphere, states (r m ×3, v m/s ×3, m kg), controls the thrust direction u (×3; the
/// attitude, also while coasting, where it has no effect) and, when burning, the throttle τ:
/// ṙ = v, v̇ = −g ẑ − k ρ₀ e^(−z/H) ‖v‖ v / m + T τ u / m, ṁ = −T τ / (g₀ I_sp). One path
/// constraint ‖u‖² = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass3d {
    /// Full thrust, N.
    pub thrust_n: f64,
    /// Specific impulse, s.
    pub isp_s: f64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// Engine on (controls u, τ) or off (control u only).
    pub burning: bool,
    /// Drag factor k = ½ C_D A, m² (0: no drag).
    pub drag_factor_m2: f64,
}

/// Sea-level density of the exponential atmosphere, kg/m³.
const RHO0_KG_M3: f64 = 1.225;
/// Scale height of the exponential atmosphere, m.
const SCALE_HEIGHT_M: f64 = 7200.0;

impl PhaseDynamics for PointMass3d {
    fn nx(&self) -> usize {
        7
    }
    fn nu(&self) -> usize {
        if self.burning {
            4
        } else {
            3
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
        let m = x[6];
        if m <= 0.0 {
            return Err(EvalError::new(format!("non-positive mass {m} kg")));
        }
        let nu = self.nu();
        dfdx.iter_mut().for_each(|d| *d = 0.0);
        dfdu.iter_mut().for_each(|d| *d = 0.0);
        for i in 0..3 {
            f[i] = x[3 + i];
            dfdx[i * 7 + 3 + i] = 1.0;
        }
        f[3] = 0.0;
        f[4] = 0.0;
        f[5] = -self.gravity_m_s2;
        f[6] = 0.0;
        if self.drag_factor_m2 > 0.0 {
            let v = [x[3], x[4], x[5]];
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let c = self.drag_factor_m2 * RHO0_KG_M3 * (-x[2] / SCALE_HEIGHT_M).exp() / m;
            for i in 0..3 {
                f[3 + i] -= c * speed * v[i];
                dfdx[(3 + i) * 7 + 2] = c * speed * v[i] / SCALE_HEIGHT_M;
                dfdx[(3 + i) * 7 + 6] = c * speed * v[i] / m;
                for j in 0..3 {
                    let dij = if i == j { speed } else { 0.0 };
                    let vv = if speed > 0.0 {
                        v[i] * v[j] / speed
                    } else {
                        0.0
                    };
                    dfdx[(3 + i) * 7 + 3 + j] = -c * (dij + vv);
                }
            }
        }
        if self.burning {
            let tau = u[3];
            let t = self.thrust_n;
            for i in 0..3 {
                f[3 + i] += t * tau * u[i] / m;
                dfdx[(3 + i) * 7 + 6] -= t * tau * u[i] / (m * m);
                dfdu[(3 + i) * nu + i] = t * tau / m;
                dfdu[(3 + i) * nu + 3] = t * u[i] / m;
            }
            let mdot = t / (G0_M_S2 * self.isp_s);
            f[6] = -mdot * tau;
            dfdu[6 * nu + 3] = -mdot;
        }
        Ok(())
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let nu = self.nu();
        let mut sx = vec![false; 49];
        let mut su = vec![false; 7 * nu];
        let drag = self.drag_factor_m2 > 0.0;
        for i in 0..3 {
            sx[i * 7 + 3 + i] = true;
            if drag {
                for j in [2, 3, 4, 5, 6] {
                    sx[(3 + i) * 7 + j] = true;
                }
            }
            if self.burning {
                sx[(3 + i) * 7 + 6] = true;
                su[(3 + i) * nu + i] = true;
                su[(3 + i) * nu + 3] = true;
            }
        }
        if self.burning {
            su[6 * nu + 3] = true;
        }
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
        dcdu.iter_mut().for_each(|d| *d = 0.0);
        for i in 0..3 {
            dcdu[i] = 2.0 * u[i];
        }
        Ok(())
    }
    fn path_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let nu = self.nu();
        let mut su = vec![false; nu];
        su[..3].iter_mut().for_each(|s| *s = true);
        (vec![false; 7], su)
    }
}

/// A rocket-sized 4-phase landing in 3-D with drag (ballistic coast, entry burn ≥ 1 s,
/// aerodynamic coast, landing burn), the same shape as a downrange-landing problem (7 states,
/// 4 controls): from 6 km altitude, 1.2 km cross-range, −300 m/s vertical and 60 m/s
/// horizontal, 1200 kg, to the origin at v_f = (0, 0, −2) m/s, maximising m_f.
/// `segments` per phase. (With a vanishing entry burn two consecutive coasts would make the
/// split between them arbitrary; hence the minimum burn duration, as in SPEC §3.)
pub fn landing_3d_four_phase(segments: &[usize; 4]) -> (Ocp, OcpGuess) {
    let (thrust, isp, g) = (75_000.0, 311.0, 9.81);
    let (m0, dry) = (1200.0, 950.0);
    let r0 = [1200.0, -300.0, 6000.0];
    let v0 = [-60.0, 15.0, -300.0];
    let dyn3 = |burning| {
        Arc::new(PointMass3d {
            thrust_n: thrust,
            isp_s: isp,
            gravity_m_s2: g,
            burning,
            drag_factor_m2: 0.45,
        })
    };
    let scaling = vec![
        Scaling::new(0.0, 1000.0),
        Scaling::new(0.0, 1000.0),
        Scaling::new(0.0, 1000.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(m0, 100.0),
    ];
    let names = ["coast", "entry burn", "aerodynamic coast", "landing burn"];
    let burning = [false, true, false, true];
    let mut phases = Vec::new();
    for p in 0..4 {
        let mut ph =
            Phase::new(names[p], dyn3(burning[p]), segments[p]).with_state_scaling(scaling.clone());
        let nu = ph.dynamics.nu();
        ph.state_lower = vec![
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            0.0,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            dry,
        ];
        ph.state_upper = vec![
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            m0,
        ];
        ph.control_lower = vec![-1.1; nu];
        ph.control_upper = vec![1.1; nu];
        if burning[p] {
            ph.control_lower[3] = 0.49;
            ph.control_upper[3] = 1.0;
        }
        ph.path_lower = vec![1.0];
        ph.path_upper = vec![1.0];
        ph.duration_scaling = Scaling::new(0.0, 10.0);
        ph.duration_upper = 300.0;
        ph.control_smoothing = 1e-3;
        if p == 1 {
            ph.duration_lower = 1.0;
        }
        phases.push(ph);
    }
    phases[0] = phases[0]
        .clone()
        .with_initial_state(&[r0[0], r0[1], r0[2], v0[0], v0[1], v0[2], m0]);
    phases[3].final_state_lower = vec![0.0, 0.0, 0.0, 0.0, 0.0, -2.0, dry];
    phases[3].final_state_upper = vec![0.0, 0.0, 0.0, 0.0, 0.0, -2.0, m0];
    let ocp = Ocp {
        phases,
        parameters: vec![],
        events: vec![],
        objective: Arc::new(LinearEvent {
            terms: vec![(EventVar::FinalState { phase: 3, index: 6 }, -1.0)],
            constant: 0.0,
        }),
        objective_scale: 100.0,
    };
    // guess: straight line in position, durations from a rough ballistic estimate
    let durations = [12.0, 2.0, 8.0, 8.0];
    let total: f64 = durations.iter().sum();
    let mut t = 0.0;
    let state_at = |s: f64| {
        let vf = [0.0, 0.0, -2.0];
        let mut x = vec![0.0; 7];
        for i in 0..3 {
            x[i] = r0[i] * (1.0 - s);
            x[3 + i] = v0[i] + (vf[i] - v0[i]) * s;
        }
        x[6] = m0 - 150.0 * s;
        x
    };
    let mut gp = Vec::new();
    for p in 0..4 {
        let (s0, s1) = (t / total, (t + durations[p]) / total);
        let u = if burning[p] {
            vec![0.0, 0.0, 1.0, 0.7]
        } else {
            vec![0.0, 0.0, 1.0]
        };
        gp.push(PhaseGuess::linear(
            durations[p],
            &state_at(s0),
            &state_at(s1),
            &u,
            &u,
        ));
        t += durations[p];
    }
    (
        ocp,
        OcpGuess {
            phases: gp,
            parameters: vec![],
            multipliers: None,
        },
    )
}
