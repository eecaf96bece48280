//! Plume–aerodynamics interaction during burns (SPEC §2.3; seed 001 §3.5).
//!
//! While the engines fire against the flow (retro-propulsion), the exhaust plume pushes the bow
//! shock away from the base plate and shields it, so the forebody aerodynamic force falls. The
//! seed reduces the aerodynamic forces during burns without giving a law; mecomap models the
//! reduction, as an **assumption**, by a smooth factor of the thrust coefficient
//! `C_T = F / (q S_ref)`:
//!
//! `k(C_T) = k_min + (1 − k_min) exp(−C_T / C_T0)`,  `dk/dC_T = −(1 − k_min)/C_T0 · exp(−C_T/C_T0)`,
//!
//! applied to both lift and drag. `k(0) = 1` (no plume), `k → k_min` for strong plumes. The
//! form follows the qualitative trend of the retro-propulsion experiments (a central nozzle
//! cluster loses most of its forebody drag once `C_T` is of order one, as in the wind-tunnel
//! data reviewed by Korzun, Braun & Cruz, "Survey of supersonic retropropulsion technology for
//! Mars entry, descent, and landing", *J. Spacecraft and Rockets* 46(5), 2009); the defaults
//! `k_min = 0.3`, `C_T0 = 1` (those of `[vehicle.aero]`) are assumptions of mecomap, to be set
//! in the configuration. For `C_T ≤ 0` (no thrust) the factor is 1 with zero derivative.

use super::{invalid, Result};

/// Parameters of the plume reduction factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlumeInteraction {
    /// Residual fraction of the aerodynamic force for a strong plume, in [0, 1] (0.3).
    pub k_min: f64,
    /// Thrust-coefficient scale of the reduction, > 0 (1).
    pub ct0: f64,
}

impl Default for PlumeInteraction {
    fn default() -> Self {
        Self {
            k_min: 0.3,
            ct0: 1.0,
        }
    }
}

impl PlumeInteraction {
    /// Validated parameters.
    pub fn new(k_min: f64, ct0: f64) -> Result<Self> {
        let p = Self { k_min, ct0 };
        p.validate()?;
        Ok(p)
    }

    /// Checks `0 ≤ k_min ≤ 1` and `C_T0 > 0` (finite).
    pub fn validate(&self) -> Result<()> {
        if !(self.k_min.is_finite() && (0.0..=1.0).contains(&self.k_min)) {
            return Err(invalid(
                "plume k_min",
                format!("must lie in [0, 1], got {}", self.k_min),
            ));
        }
        if !(self.ct0.is_finite() && self.ct0 > 0.0) {
            return Err(invalid(
                "plume ct0",
                format!("must be finite and > 0, got {}", self.ct0),
            ));
        }
        Ok(())
    }

    /// The reduction factor `k(C_T)`.
    pub fn factor(&self, thrust_coefficient: f64) -> f64 {
        self.factor_and_derivative(thrust_coefficient).0
    }

    /// `(k, dk/dC_T)` at `thrust_coefficient`.
    pub fn factor_and_derivative(&self, thrust_coefficient: f64) -> (f64, f64) {
        let (k, dk, _) = self.factor_and_derivatives(thrust_coefficient);
        (k, dk)
    }

    /// The factor and its first and second derivatives with respect to `C_T`
    /// (`dk/dC_T = −(1 − k_min)/C_T0 · e`, `d²k/dC_T² = (1 − k_min)/C_T0² · e`,
    /// `e = exp(−C_T/C_T0)`; zero for `C_T ≤ 0`).
    pub fn factor_and_derivatives(&self, thrust_coefficient: f64) -> (f64, f64, f64) {
        if thrust_coefficient <= 0.0 {
            return (1.0, 0.0, 0.0);
        }
        let e = (-thrust_coefficient / self.ct0).exp();
        let w = (1.0 - self.k_min) / self.ct0;
        (
            self.k_min + (1.0 - self.k_min) * e,
            -w * e,
            w / self.ct0 * e,
        )
    }

    /// Thrust coefficient `C_T = F / (q S_ref)`; +∞ for positive thrust at zero dynamic
    /// pressure (then k = k_min), 0 without thrust.
    pub fn thrust_coefficient(
        thrust_n: f64,
        dynamic_pressure_pa: f64,
        reference_area_m2: f64,
    ) -> f64 {
        if thrust_n <= 0.0 {
            return 0.0;
        }
        let qs = dynamic_pressure_pa * reference_area_m2;
        if qs <= 0.0 {
            f64::INFINITY
        } else {
            thrust_n / qs
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_derivative() {
        let p = PlumeInteraction::new(0.2, 0.8).unwrap();
        assert_eq!(p.factor(0.0), 1.0);
        assert!((p.factor(1e3) - 0.2).abs() < 1e-12);
        let ct = 0.7;
        let h = 1e-6;
        let fd = (p.factor(ct + h) - p.factor(ct - h)) / (2.0 * h);
        let (_, d) = p.factor_and_derivative(ct);
        assert!((fd - d).abs() < 1e-8, "{fd} {d}");
        let inf = PlumeInteraction::thrust_coefficient(75e3, 0.0, 1.131);
        assert!(inf.is_infinite() && (p.factor(inf) - 0.2).abs() < 1e-15);
        assert!(PlumeInteraction::new(1.5, 1.0).is_err());
        assert!(PlumeInteraction::new(0.1, 0.0).is_err());
    }
}
