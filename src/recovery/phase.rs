//! The [`PhaseDynamics`] adapter of the recovery problems: the 3-DoF dynamics of
//! [`crate::dynamics`] (seed 001 eq. 1) for coasting and burning phases, with the path
//! constraints of SPEC §3 (seed 001 Table 1).
//!
//! States `x = [r (m), v (m/s), m (kg)]` (ECEF, Earth-relative velocity). Controls, by phase:
//!
//! | attitude | engine | controls |
//! |---|---|---|
//! | [`AttitudeMode::Free`] | off | u (3) |
//! | [`AttitudeMode::Free`] | on | u (3), τ |
//! | [`AttitudeMode::BaseFirst`] | off | none: u = −v̂ is prescribed (α = 0) |
//! | [`AttitudeMode::BaseFirst`] | on | τ (thrust retrograde) |
//!
//! The prescribed attitude of the ballistic arc (SPEC §3: "prescribe u = −v̂ in the ballistic
//! arc") removes the undetermined exo-atmospheric attitude from the problem; its effect on the
//! dynamics enters the Jacobian through the chain rule (∂u/∂v = −(I − v̂v̂ᵀ)/‖v‖), which the
//! dual-number evaluation carries automatically.
//!
//! Path constraints (rows of [`PathRow`], each in physical units and scaled by its limit):
//!
//! ```text
//!   ‖u‖² = 1                       (free attitude only)
//!   h(r) ≥ 0                        (altitude above the figure; ‖r‖ ≥ r_E on the sphere)
//!   q = ½ρV² ≤ q_max                (with limits: the phases seed 001 Table 1 names)
//!   q̇ = 1.7415e-4 √(ρ/R_n) V³ ≤ q̇_max
//!   n_x ≤ n_x,max
//!   cos α = −û·v̂ ≥ cos α_max        (free attitude only; α ≡ 0 when prescribed)
//!   cos α − cos α_max(M) ≥ 0        (the trim corridor, where [`RecoveryPhase::trim_corridor`]
//!                                    is set: the aerodynamic phase, crate::aero::corridor)
//! ```
//!
//! All values and exact first derivatives come from one evaluation of
//! [`RecoveryDynamics::evaluate`] with [`Dual<11>`] seeded on `[x, u, τ]`; the exact Hessian
//! of a weighted sum of the dynamics and the path rows
//! ([`PhaseDynamics::lagrangian_hessian`]) from one evaluation with [`Dual2<11, 66>`].

use std::sync::Arc;

use crate::aero::TrimCorridor;
use crate::autodiff::{vec3, Dual, Dual2, Scalar, Seed};
use crate::dynamics::{RecoveryDynamics, NX};
use crate::nlp::EvalError;
use crate::ocp::PhaseDynamics;

/// Number of dual directions: x (7), u (3), τ.
const ND: usize = 11;
type D = Dual<ND>;
type D2 = Dual2<ND, { ND * (ND + 1) / 2 }>;

/// How the body axis u is set in a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttitudeMode {
    /// u is a control (three components, ‖u‖² = 1 as a path constraint).
    Free,
    /// u = −v̂ is prescribed (base-first along the flow, α = 0); no attitude controls.
    BaseFirst,
}

/// Limits of the load path constraints (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathLimits {
    /// Dynamic-pressure limit, Pa.
    pub max_dynamic_pressure_pa: f64,
    /// Stagnation heat-flux limit, W/m².
    pub max_heat_flux_w_m2: f64,
    /// Axial-load limit, g0.
    pub max_axial_load_g: f64,
    /// Angle-of-attack limit, degrees.
    pub max_aoa_deg: f64,
}

/// The kinds of path-constraint rows, in the order they appear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathRow {
    /// ‖u‖² = 1.
    UnitAttitude,
    /// Altitude ≥ 0, m.
    Altitude,
    /// Dynamic pressure ≤ limit, Pa.
    DynamicPressure,
    /// Heat flux ≤ limit, W/m².
    HeatFlux,
    /// Axial load ≤ limit, g0.
    AxialLoad,
    /// cos α ≥ cos α_max.
    CosAoa,
    /// cos α − cos α_max(M) ≥ 0 (the FQA's trim corridor).
    TrimCorridor,
}

/// One phase of a recovery problem (implements [`PhaseDynamics`]).
#[derive(Clone, Debug)]
pub struct RecoveryPhase {
    /// The equations of motion.
    pub dynamics: Arc<RecoveryDynamics>,
    /// Engines on (throttle control) or off.
    pub burning: bool,
    /// Attitude mode.
    pub attitude: AttitudeMode,
    /// Load limits; `None`: only the altitude (and ‖u‖ = 1) rows.
    pub limits: Option<PathLimits>,
    /// Scale of the altitude row, m (the row is divided by it).
    pub altitude_scale_m: f64,
    /// Bounds of the ‖u‖² row (default `(1, 1)`: ‖u‖ = 1).
    pub unit_band: (f64, f64),
    /// The trim corridor bounded in this phase (free attitude with limits only; `None`: not
    /// imposed).
    pub trim_corridor: Option<Arc<TrimCorridor>>,
}

/// The trim corridor of `dynamics` for a phase with `limits`, narrowed by `margin_deg`
/// ([`crate::aero::TrimCorridor::with_margin`]); `None` when the dynamics carry none or when
/// the constant α limit is inside the corridor at every Mach node (the row would be redundant:
/// the DRL's 5° against α_max ≥ 12°).
pub fn corridor_for_limit(
    dynamics: &RecoveryDynamics,
    limits: &PathLimits,
    margin_deg: f64,
) -> Option<Arc<TrimCorridor>> {
    let c = dynamics.trim_corridor.as_ref()?;
    (c.min_alpha_max_deg() - margin_deg < limits.max_aoa_deg)
        .then(|| Arc::new(c.with_margin(margin_deg)))
}

/// Values and exact derivatives at one point (first derivatives with the default `S`, with
/// second derivatives for [`Dual2`]).
#[derive(Clone, Copy, Debug)]
pub struct PointEval<S = D> {
    /// ẋ with ∂ẋ/∂[x, u, τ].
    pub f: [S; NX],
    /// Altitude, m.
    pub altitude_m: S,
    /// Dynamic pressure, Pa.
    pub dynamic_pressure_pa: S,
    /// Heat flux, W/m².
    pub heat_flux_w_m2: S,
    /// Axial load, g0.
    pub axial_load_g: S,
    /// cos α.
    pub cos_alpha: S,
    /// Mach number.
    pub mach: S,
    /// ‖u‖² (of the control before normalisation; 1 when prescribed).
    pub attitude_norm2: S,
}

impl RecoveryPhase {
    /// A phase over `dynamics`.
    pub fn new(
        dynamics: Arc<RecoveryDynamics>,
        burning: bool,
        attitude: AttitudeMode,
        limits: Option<PathLimits>,
    ) -> Self {
        Self {
            dynamics,
            burning,
            attitude,
            limits,
            altitude_scale_m: 1000.0,
            unit_band: (1.0, 1.0),
            trim_corridor: None,
        }
    }

    /// Number of attitude controls (3 or 0).
    fn n_att(&self) -> usize {
        match self.attitude {
            AttitudeMode::Free => 3,
            AttitudeMode::BaseFirst => 0,
        }
    }

    /// The path rows of this phase, in order.
    pub fn rows(&self) -> Vec<PathRow> {
        let free = self.attitude == AttitudeMode::Free;
        let mut rows = Vec::new();
        if free {
            rows.push(PathRow::UnitAttitude);
        }
        rows.push(PathRow::Altitude);
        if self.limits.is_some() {
            rows.extend([
                PathRow::DynamicPressure,
                PathRow::HeatFlux,
                PathRow::AxialLoad,
            ]);
            if free {
                rows.push(PathRow::CosAoa);
                if self.trim_corridor.is_some() {
                    rows.push(PathRow::TrimCorridor);
                }
            }
        }
        rows
    }

    /// Lower bounds, upper bounds and scales of the path rows (physical units), to install in
    /// the [`crate::ocp::Phase`].
    pub fn path_bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let inf = f64::INFINITY;
        let lim = self.limits.unwrap_or(PathLimits {
            max_dynamic_pressure_pa: inf,
            max_heat_flux_w_m2: inf,
            max_axial_load_g: inf,
            max_aoa_deg: 180.0,
        });
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut sc = Vec::new();
        for row in self.rows() {
            let (l, h, s) = match row {
                PathRow::UnitAttitude => (self.unit_band.0, self.unit_band.1, 1.0),
                PathRow::Altitude => (0.0, inf, self.altitude_scale_m),
                PathRow::DynamicPressure => (-inf, lim.max_dynamic_pressure_pa, {
                    lim.max_dynamic_pressure_pa
                }),
                PathRow::HeatFlux => (-inf, lim.max_heat_flux_w_m2, lim.max_heat_flux_w_m2),
                PathRow::AxialLoad => (-inf, lim.max_axial_load_g, lim.max_axial_load_g),
                PathRow::CosAoa => (lim.max_aoa_deg.to_radians().cos(), inf, 1.0),
                PathRow::TrimCorridor => (0.0, inf, 1.0),
            };
            lo.push(l);
            hi.push(h);
            sc.push(s);
        }
        (lo, hi, sc)
    }

    /// Body axis and throttle of a control vector of this phase at state `x`.
    pub fn body_axis_and_throttle(&self, x: &[f64], u: &[f64]) -> ([f64; 3], f64) {
        let axis = match self.attitude {
            AttitudeMode::Free => [u[0], u[1], u[2]],
            AttitudeMode::BaseFirst => {
                let v = [x[3], x[4], x[5]];
                let n = vec3::norm(&v).max(1e-9);
                [-v[0] / n, -v[1] / n, -v[2] / n]
            }
        };
        let tau = if self.burning { u[self.n_att()] } else { 0.0 };
        (axis, tau)
    }

    /// Dual index of control column `j`.
    fn control_index(&self, j: usize) -> usize {
        if j < self.n_att() {
            7 + j
        } else {
            10
        }
    }

    /// Evaluates dynamics and loads with exact derivatives with respect to `[x, u, τ]`
    /// (the u columns are zero when the attitude is prescribed).
    pub fn evaluate(&self, x: &[f64], u: &[f64]) -> Result<PointEval, EvalError> {
        self.evaluate_as::<D>(x, u)
    }

    /// [`RecoveryPhase::evaluate`] with any seedable scalar (the dual numbers of first or
    /// second order), seeded on `[x (0–6), u (7–9), τ (10)]`.
    pub fn evaluate_as<S: Seed>(&self, x: &[f64], u: &[f64]) -> Result<PointEval<S>, EvalError> {
        if x.len() != NX || u.len() != self.nu() {
            return Err(EvalError::new(format!(
                "recovery phase: state/control of length {}/{} instead of {NX}/{}",
                x.len(),
                u.len(),
                self.nu()
            )));
        }
        if let Some(i) = x.iter().chain(u).position(|v| !v.is_finite()) {
            return Err(EvalError::new(format!(
                "recovery phase: non-finite input at index {i}"
            )));
        }
        if x[6] <= 0.0 {
            return Err(EvalError::new(format!("non-positive mass {} kg", x[6])));
        }
        let xd: [S; NX] = std::array::from_fn(|i| S::seeded(x[i], i));
        let (ud, norm2) = match self.attitude {
            AttitudeMode::Free => {
                let ud = [S::seeded(u[0], 7), S::seeded(u[1], 8), S::seeded(u[2], 9)];
                let n2 = vec3::dot(&ud, &ud);
                if n2.re() < 1e-12 {
                    return Err(EvalError::new("attitude vector u of zero length"));
                }
                (ud, n2)
            }
            AttitudeMode::BaseFirst => {
                let v = [xd[3], xd[4], xd[5]];
                let n = (vec3::dot(&v, &v) + 1e-12).sqrt();
                (vec3::scale(&v, S::cst(-1.0) / n), S::cst(1.0))
            }
        };
        let td = if self.burning {
            S::seeded(u[self.n_att()], 10)
        } else {
            S::cst(0.0)
        };
        let (f, s) = self.dynamics.evaluate(&xd, &ud, td, self.burning);
        let r = [xd[0], xd[1], xd[2]];
        Ok(PointEval {
            f,
            altitude_m: self.dynamics.earth.altitude(&r),
            dynamic_pressure_pa: s.dynamic_pressure_pa,
            heat_flux_w_m2: s.heat_flux_w_m2,
            axial_load_g: s.axial_load_g,
            cos_alpha: s.cos_alpha,
            mach: s.mach,
            attitude_norm2: norm2,
        })
    }

    /// The path-row values of an evaluation (physical units).
    pub fn row_values<S: Scalar>(&self, e: &PointEval<S>) -> Vec<S> {
        self.rows()
            .iter()
            .map(|r| match r {
                PathRow::UnitAttitude => e.attitude_norm2,
                PathRow::Altitude => e.altitude_m,
                PathRow::DynamicPressure => e.dynamic_pressure_pa,
                PathRow::HeatFlux => e.heat_flux_w_m2,
                PathRow::AxialLoad => e.axial_load_g,
                PathRow::CosAoa => e.cos_alpha,
                PathRow::TrimCorridor => self.corridor_row(e),
            })
            .collect()
    }

    /// `cos α − cos α_max(M)` of an evaluation (+∞-free: 1 when no corridor is set).
    fn corridor_row<S: Scalar>(&self, e: &PointEval<S>) -> S {
        match &self.trim_corridor {
            Some(c) => {
                let (cm, dcm, d2cm) = c.cos_alpha_max(e.mach.re());
                e.cos_alpha - e.mach.chain(cm, dcm, d2cm)
            }
            None => S::cst(1.0),
        }
    }

    /// α − α_max(M) of an evaluation, deg (`None` without a corridor), with α_max(M) the
    /// corridor's edge without the optimiser's margin.
    pub fn corridor_excess_deg(&self, mach: f64, cos_alpha: f64) -> Option<f64> {
        self.trim_corridor
            .as_ref()
            .map(|c| cos_alpha.clamp(-1.0, 1.0).acos().to_degrees() - c.edge_deg(mach))
    }

    fn fill(&self, vals: &[D], out: &mut [f64], dx: &mut [f64], du: &mut [f64]) {
        let nu = self.nu();
        for (i, v) in vals.iter().enumerate() {
            out[i] = v.re;
            for j in 0..NX {
                dx[i * NX + j] = v.eps[j];
            }
            for j in 0..nu {
                du[i * nu + j] = v.eps[self.control_index(j)];
            }
        }
    }
}

impl PhaseDynamics for RecoveryPhase {
    fn nx(&self) -> usize {
        NX
    }
    fn nu(&self) -> usize {
        self.n_att() + usize::from(self.burning)
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let e = self.evaluate(x, u)?;
        self.fill(&e.f, f, dfdx, dfdu);
        if f.iter()
            .chain(dfdx.iter())
            .chain(dfdu.iter())
            .any(|v| !v.is_finite())
        {
            return Err(EvalError::new("recovery dynamics: non-finite value"));
        }
        Ok(())
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        let nu = self.nu();
        let mut sx = vec![false; NX * NX];
        let mut su = vec![false; NX * nu];
        for i in 0..3 {
            sx[i * NX + 3 + i] = true;
            for j in 0..NX {
                sx[(3 + i) * NX + j] = true;
            }
            for j in 0..nu {
                su[(3 + i) * nu + j] = true;
            }
        }
        if self.burning {
            su[6 * nu + nu - 1] = true;
        }
        (sx, su)
    }
    fn num_path(&self) -> usize {
        self.rows().len()
    }
    /// One evaluation for the dynamics and the path rows.
    fn eval_with_path(
        &self,
        x: &[f64],
        u: &[f64],
        (f, dfdx, dfdu): (&mut [f64], &mut [f64], &mut [f64]),
        (c, dcdx, dcdu): (&mut [f64], &mut [f64], &mut [f64]),
    ) -> Result<(), EvalError> {
        let e = self.evaluate(x, u)?;
        self.fill(&e.f, f, dfdx, dfdu);
        self.fill(&self.row_values(&e), c, dcdx, dcdu);
        let all = [&*f, &*dfdx, &*dfdu, &*c, &*dcdx, &*dcdu];
        if all.iter().any(|s| s.iter().any(|v| !v.is_finite())) {
            return Err(EvalError::new(
                "recovery dynamics or path: non-finite value",
            ));
        }
        Ok(())
    }
    /// One evaluation with [`Dual2`]: the weighted sum of ẋ and the path rows carries its
    /// exact Hessian over `[x, u, τ]`, mapped to the phase's (x, u) columns.
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        u: &[f64],
        w: &[f64],
        mu: &[f64],
        out: &mut [f64],
    ) -> Result<bool, EvalError> {
        let e = self.evaluate_as::<D2>(x, u)?;
        let mut l = D2::constant(0.0);
        for (fi, &wi) in e.f.iter().zip(w) {
            if wi != 0.0 {
                l += *fi * wi;
            }
        }
        if mu.iter().any(|m| *m != 0.0) {
            for (ci, &mi) in self.row_values(&e).iter().zip(mu) {
                if mi != 0.0 {
                    l += *ci * mi;
                }
            }
        }
        let nv = NX + self.nu();
        let z = |q: usize| {
            if q < NX {
                q
            } else {
                self.control_index(q - NX)
            }
        };
        for q in 0..nv {
            for r in 0..nv {
                out[q * nv + r] = l.second(z(q), z(r));
            }
        }
        if out[..nv * nv].iter().any(|v| !v.is_finite()) {
            return Err(EvalError::new("recovery Hessian: non-finite value"));
        }
        Ok(true)
    }
    fn path(
        &self,
        x: &[f64],
        u: &[f64],
        c: &mut [f64],
        dcdx: &mut [f64],
        dcdu: &mut [f64],
    ) -> Result<(), EvalError> {
        let e = self.evaluate(x, u)?;
        let vals = self.row_values(&e);
        self.fill(&vals, c, dcdx, dcdu);
        if c.iter()
            .chain(dcdx.iter())
            .chain(dcdu.iter())
            .any(|v| !v.is_finite())
        {
            return Err(EvalError::new(
                "recovery path constraints: non-finite value",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn phases() -> Vec<RecoveryPhase> {
        let cfg = Config::default();
        let dynm = Arc::new(crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
        let lim = PathLimits {
            max_dynamic_pressure_pa: 150e3,
            max_heat_flux_w_m2: 200e3,
            max_axial_load_g: 7.5,
            max_aoa_deg: 5.0,
        };
        // an RTLS-like coast (α ≤ 15°) with the trim corridor, which binds below 15°
        let rtls = PathLimits {
            max_aoa_deg: 15.0,
            ..lim
        };
        let mut coast = RecoveryPhase::new(dynm.clone(), false, AttitudeMode::Free, Some(rtls));
        coast.trim_corridor = corridor_for_limit(&dynm, &rtls, 0.1);
        vec![
            RecoveryPhase::new(dynm.clone(), false, AttitudeMode::BaseFirst, None),
            RecoveryPhase::new(dynm.clone(), true, AttitudeMode::Free, Some(lim)),
            RecoveryPhase::new(dynm.clone(), false, AttitudeMode::Free, Some(lim)),
            RecoveryPhase::new(dynm, true, AttitudeMode::BaseFirst, Some(lim)),
            coast,
        ]
    }

    /// A descending state at 20 km, 600 m/s, slightly off the base-first attitude.
    fn point(ph: &RecoveryPhase) -> (Vec<f64>, Vec<f64>) {
        let re = 6_378_000.0 + 20_000.0;
        let x = vec![re, 1000.0, 500.0, -400.0, 420.0, 30.0, 1500.0];
        let v = [x[3], x[4], x[5]];
        let n = vec3::norm(&v);
        let mut u: Vec<f64> = vec![-v[0] / n + 0.03, -v[1] / n - 0.02, -v[2] / n + 0.01];
        u.truncate(ph.n_att());
        if ph.burning {
            u.push(0.8);
        }
        (x, u)
    }

    /// Jacobians against central differences, relative tolerance 1e-5 of the row scale.
    #[test]
    fn jacobians_match_finite_differences() {
        for ph in phases() {
            let (x, u) = point(&ph);
            let (nx, nu, np) = (ph.nx(), ph.nu(), ph.num_path());
            let eval_all = |x: &[f64], u: &[f64]| {
                let mut f = vec![0.0; nx];
                let mut c = vec![0.0; np];
                let mut a = vec![0.0; nx * nx];
                let mut b = vec![0.0; nx * nu];
                let mut ca = vec![0.0; np * nx];
                let mut cb = vec![0.0; np * nu];
                ph.eval(x, u, &mut f, &mut a, &mut b).unwrap();
                ph.path(x, u, &mut c, &mut ca, &mut cb).unwrap();
                (f, c, a, b, ca, cb)
            };
            let (f0, c0, a, b, ca, cb) = eval_all(&x, &u);
            let rowscale: Vec<f64> = f0.iter().chain(&c0).map(|v| v.abs().max(1e-3)).collect();
            let steps_x = [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1e-3];
            let mut var_scale = vec![1e4, 1e4, 1e4, 1e3, 1e3, 1e3, 1e3];
            var_scale.extend(std::iter::repeat_n(1.0, nu));
            for j in 0..nx + nu {
                let h = if j < nx { steps_x[j] } else { 1e-6 };
                let (mut xp, mut up) = (x.clone(), u.clone());
                let (mut xm, mut um) = (x.clone(), u.clone());
                if j < nx {
                    xp[j] += h;
                    xm[j] -= h;
                } else {
                    up[j - nx] += h;
                    um[j - nx] -= h;
                }
                let (fp, cp, ..) = eval_all(&xp, &up);
                let (fm, cm, ..) = eval_all(&xm, &um);
                for i in 0..nx + np {
                    let fd = if i < nx {
                        (fp[i] - fm[i]) / (2.0 * h)
                    } else {
                        (cp[i - nx] - cm[i - nx]) / (2.0 * h)
                    };
                    let an = match (i < nx, j < nx) {
                        (true, true) => a[i * nx + j],
                        (true, false) => b[i * nu + j - nx],
                        (false, true) => ca[(i - nx) * nx + j],
                        (false, false) => cb[(i - nx) * nu + j - nx],
                    };
                    // relative to the derivative and to the row's value over the variable's
                    // natural scale (r: 10 km, v: 1 km/s, m: 1000 kg, u and τ: 1)
                    let tol = 1e-5 * (an.abs() + rowscale[i] / var_scale[j]);
                    assert!(
                        (fd - an).abs() <= tol,
                        "phase burning={} {:?}: d{i}/d{j}: fd {fd} vs exact {an}",
                        ph.burning,
                        ph.attitude
                    );
                }
            }
            // structural zeros are really zero
            let (sx, su) = ph.dynamics_sparsity();
            for (k, s) in sx.iter().enumerate() {
                if !s {
                    assert_eq!(a[k], 0.0, "dfdx[{k}] outside the pattern");
                }
            }
            for (k, s) in su.iter().enumerate() {
                if !s {
                    assert_eq!(b[k], 0.0, "dfdu[{k}] outside the pattern");
                }
            }
        }
    }

    /// The exact Hessian of `w·f + μ·c` ([`PhaseDynamics::lagrangian_hessian`], one [`Dual2`]
    /// evaluation) against central differences of the exact Jacobians, in every phase kind
    /// (with the atmosphere's, the aerodynamic tables', the plume factor's and the corridor's
    /// second derivatives). Steps 1e-5 of each variable's natural scale (r 10 km, v 1 km/s,
    /// m 1000 kg, u and τ 1); compared in those units, tolerance 1e-6 of the largest entry plus
    /// 1e-5 relative (the differences' truncation error: with steps of 1e-4 it is 1e-4 relative
    /// on the velocity entries, and falls a hundredfold with the step, as O(h²) should).
    #[test]
    fn val_lagrangian_hessian_matches_differences_of_the_jacobians() {
        for ph in phases() {
            let (x, u) = point(&ph);
            let (nx, nu, np) = (ph.nx(), ph.nu(), ph.num_path());
            let nv = nx + nu;
            // weights of the size of multipliers on rows scaled to O(1)
            let w: Vec<f64> = (0..nx).map(|i| [0.7, -1.3, 0.4][i % 3] * 1e-2).collect();
            let (_, _, row_scale) = ph.path_bounds();
            let mu: Vec<f64> = (0..np)
                .map(|i| [1.1, -0.6, 0.9][i % 3] / row_scale[i])
                .collect();
            let grad = |x: &[f64], u: &[f64]| {
                let (mut f, mut a, mut b) = (vec![0.0; nx], vec![0.0; nx * nx], vec![0.0; nx * nu]);
                let (mut c, mut ca, mut cb) =
                    (vec![0.0; np], vec![0.0; np * nx], vec![0.0; np * nu]);
                ph.eval(x, u, &mut f, &mut a, &mut b).unwrap();
                ph.path(x, u, &mut c, &mut ca, &mut cb).unwrap();
                // ∂/∂z_q of w·f + μ·c from the Jacobians (x columns, then u columns)
                let entry = |m: &[f64], mu_: &[f64], i: usize, q: usize| {
                    if q < nx {
                        m[i * nx + q]
                    } else {
                        mu_[i * nu + q - nx]
                    }
                };
                (0..nv)
                    .map(|q| {
                        (0..nx).map(|i| w[i] * entry(&a, &b, i, q)).sum::<f64>()
                            + (0..np).map(|i| mu[i] * entry(&ca, &cb, i, q)).sum::<f64>()
                    })
                    .collect::<Vec<f64>>()
            };
            let mut var_scale = vec![1e4, 1e4, 1e4, 1e3, 1e3, 1e3, 1e3];
            var_scale.extend(std::iter::repeat_n(1.0, nu));
            let mut h = vec![0.0; nv * nv];
            assert!(ph.lagrangian_hessian(&x, &u, &w, &mu, &mut h).unwrap());
            let mut fd = vec![0.0; nv * nv];
            for q in 0..nv {
                let step = 1e-5 * var_scale[q];
                let (mut xp, mut up) = (x.clone(), u.clone());
                let (mut xm, mut um) = (x.clone(), u.clone());
                if q < nx {
                    xp[q] += step;
                    xm[q] -= step;
                } else {
                    up[q - nx] += step;
                    um[q - nx] -= step;
                }
                let (gp, gm) = (grad(&xp, &up), grad(&xm, &um));
                for r in 0..nv {
                    fd[q * nv + r] = (gp[r] - gm[r]) / (2.0 * step);
                }
            }
            let unit = |q: usize, r: usize, m: &[f64]| m[q * nv + r] * var_scale[q] * var_scale[r];
            let largest = (0..nv * nv)
                .map(|k| unit(k / nv, k % nv, &h).abs())
                .fold(0.0, f64::max);
            assert!(largest > 0.0);
            for q in 0..nv {
                for r in 0..nv {
                    let (an, num) = (unit(q, r, &h), unit(q, r, &fd));
                    assert!(
                        (an - num).abs() <= 1e-6 * largest + 1e-5 * an.abs(),
                        "phase burning={} {:?}: H[{q}][{r}] exact {an:e} vs differences {num:e}",
                        ph.burning,
                        ph.attitude
                    );
                    assert_eq!(h[q * nv + r], h[r * nv + q], "H[{q}][{r}] not symmetric");
                }
            }
        }
    }

    #[test]
    fn rows_follow_the_phase_kind() {
        let p = phases();
        assert_eq!(p[0].rows(), vec![PathRow::Altitude]);
        assert_eq!(p[1].rows().len(), 6);
        assert_eq!(p[3].rows().len(), 4);
        let (lo, hi, sc) = p[1].path_bounds();
        assert_eq!((lo[0], hi[0]), (1.0, 1.0));
        assert!((lo[5] - 5f64.to_radians().cos()).abs() < 1e-15);
        assert_eq!(sc[2], 150e3);
        assert_eq!(p[1].nu(), 4);
        assert_eq!(p[0].nu(), 0);
        assert_eq!(p[3].nu(), 1);
        // the corridor row follows the α row; redundant under the DRL's 5°
        assert_eq!(p[4].rows().last(), Some(&PathRow::TrimCorridor));
        assert_eq!(p[4].rows().len(), 7);
        let d = &p[4].dynamics;
        let drl = p[1].limits.unwrap();
        assert!(corridor_for_limit(d, &drl, 0.0).is_none());
        let c = p[4].trim_corridor.as_ref().unwrap();
        assert_eq!(c.margin_deg(), 0.1);
        // the row is cos α − cos α_max(M): zero on the edge imposed with the margin
        let (x, mut u) = point(&p[4]);
        let e = p[4].evaluate(&x, &u).unwrap();
        let row = p[4].row_values(&e)[6].re;
        let want = e.cos_alpha.re - c.cos_alpha_max(e.mach.re).0;
        assert!((row - want).abs() < 1e-15);
        let excess = p[4].corridor_excess_deg(e.mach.re, e.cos_alpha.re).unwrap();
        assert!(excess < 0.0, "{excess}");
        // tilted to 20°: outside by 20° − α_max(M)
        let v = [x[3], x[4], x[5]];
        let n = vec3::norm(&v);
        let side = vec3::cross(&v, &[0.0, 0.0, 1.0]);
        let side = vec3::scale(&side, 1.0 / vec3::norm(&side));
        let a = 20f64.to_radians();
        for i in 0..3 {
            u[i] = -v[i] / n * a.cos() + side[i] * a.sin();
        }
        let e = p[4].evaluate(&x, &u).unwrap();
        let excess = p[4].corridor_excess_deg(e.mach.re, e.cos_alpha.re).unwrap();
        assert!(
            (excess - (20.0 - c.edge_deg(e.mach.re))).abs() < 1e-9,
            "{excess}"
        );
        assert!(p[4].row_values(&e)[6].re < 0.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let p = phases();
        let (mut x, u) = point(&p[1]);
        x[6] = f64::NAN;
        assert!(p[1].evaluate(&x, &u).is_err());
        x[6] = -1.0;
        assert!(p[1].evaluate(&x, &u).is_err());
        assert!(p[1].evaluate(&x[..3], &u).is_err());
    }
}
