//! U.S. Standard Atmosphere 1976 (COESA; NOAA-S/T 76-1562, NASA-TM-X-74335), 0 to 1000 km
//! geometric altitude: temperature, pressure, density and speed of sound with their first
//! derivatives with respect to geometric altitude. No winds.
//!
//! # Model
//! - **Below 86 km** (§1.2.1–1.2.5 of the standard; the `lower` submodule): seven layers in
//!   geopotential altitude H = r0·Z/(r0 + Z), r0 = 6 356 766 m, with bases 0, 11, 20, 32, 47, 51,
//!   71 km' and top 84.852 km' (= 86 km geometric), molecular-scale temperature gradients −6.5, 0,
//!   +1, +2.8, 0, −2.8, −2.0 K/km'; T0 = 288.15 K, p0 = 101 325 Pa, g0 = 9.80665 m/s²,
//!   R* = 8314.32 J/(kmol·K), M0 = 28.9644 kg/kmol. Pressure from the hydrostatic layer formulas
//!   (eqs. 33a/33b), ρ = p·M0/(R*·T_M) (eq. 42), kinetic temperature T = T_M·M/M0 with the
//!   molecular-weight ratio of Table 8 between 80 and 86 km (monotone cubic Hermite through the
//!   table; its last entry is used unrounded, T7/T_M(86 km) = 0.99957951 instead of the printed
//!   0.999579, so that T is continuous at 86 km), and the speed of sound
//!   a = (γ·R*·T/M)^½ = (γ·R*·T_M/M0)^½ with γ = 1.4 (eq. 50).
//! - **86 to 1000 km** (§1.2.6–1.2.7, §1.3): the standard's high-altitude formulation — kinetic
//!   temperature in four segments (isothermal 86–91 km, elliptical 91–110 km, linear 110–120 km,
//!   exponential 120–1000 km) and the diffusion equations for the number densities of N2, O, O2,
//!   Ar, He and H, with p = n·k·T and ρ = Σ n_i·M_i/N_A. The equations are integrated once, on
//!   first use, with fourth-order Runge–Kutta (100 m steps); ln p and ln ρ and their exact slopes
//!   are stored at every whole kilometre and interpolated by cubic Hermite polynomials (C¹). The
//!   embedded constants are those of the standard's Tables 3, 5, 6, 7 and 9; no table of results
//!   is embedded. Details in the `upper` submodule.
//! - **Speed of sound above 86 km** is held at its 86 km value, 274.10 m/s: the standard defines
//!   none there (§1.3.10: eq. 50 needs a continuum in which sound is a small perturbation).
//!
//! # Outside 0–1000 km ([`us76`] is total; [`us76_checked`] refuses these inputs)
//! - −5 km ≤ h < 0: the first layer's formulas, which the standard states down to −5 km.
//! - h < −5 km: the state at −5 km, with all derivatives zero (clamped).
//! - h > 1000 km: T and a held at their 1000 km values; p and ρ continue exponentially with the
//!   constant logarithmic slopes they have at 1000 km (local scale heights ≈ 288 km for p and
//!   ≈ 237 km for ρ), so both stay C¹ at 1000 km and decrease without bound.
//! - NaN: every field of the sample is NaN.
//!
//! # Smoothness (for gradient-based optimisers)
//! All returned values are continuous in h, and every derivative field is the exact derivative
//! of the returned value on each smooth piece (checked against central finite differences in the
//! unit tests).
//! - **p(h)** is C¹ everywhere in −5 km < h < ∞: dp/dh = −ρ·g is continuous through the layer
//!   joints below 86 km, the 86 km seam is blended (below), and the Hermite interpolant above
//!   is C¹.
//! - **ρ(h)** is C¹ at and above 86 km. At 86 km the standard's own two definitions meet with
//!   equal values (to 1.1e-5) but d ln ρ/dh changes by ≈ 6 %; the Hermite interval 86–87 km
//!   starts from the lower formulas' value and slope and so blends the change over 1 km (it
//!   departs from the upper formulation by at most 0.16 % in ρ and 0.002 % in p there).
//!   **Below 86 km dρ/dh is not continuous**: at each of the six lapse-rate breakpoints
//!   (geometric 11.019, 20.063, 32.162, 47.350, 51.413, 71.802 km, see [`layer_breakpoints_m`])
//!   d ln ρ/dh jumps by −ΔL_M·(dH/dZ)/T_M, so dρ/dh changes by a factor 1.235 at 11 km and by
//!   3–8 % at the others (1.029, 1.051, 0.924, 0.918, 1.026). This kink is part of the standard
//!   and [`us76`] keeps it; [`us76_smooth`] (below) removes it for the optimiser.
//! - **T(h)** and **a(h)** have the standard's kinks at those breakpoints and at 86 km (lapse
//!   −2 K/km' below, isothermal above; a is held above 86 km). T is C¹ from 86 to 1000 km and
//!   at 80 km. At −5 km (clamp) and at 1000 km (T held) the temperature slope changes to zero.
//! - Inherent in the upper formulation, and smoothed by the Hermite interpolation over the
//!   neighbouring 1 km intervals: the switch of N2 from M0 to M(N2) at 100 km (a 3 % step in
//!   N2's d ln n/dh), the appearance of hydrogen at 150 km (7e-6 of n) and the end of hydrogen's
//!   flux term at 500 km.
//!
//! # The optimiser's atmosphere ([`us76_smooth`])
//! The recovery dynamics, whose second derivatives the interior-point method uses exactly, see
//! ρ and a through [`us76_smooth`]: the standard with each lapse-rate breakpoint below 86 km
//! (and a's seam at 86 km) replaced, over ±300 m, by a quintic-smoothstep blend of the two
//! layers' formulas, so that p, ρ and a are C² there (ρ stays C¹ at 86 km, the Hermite blend
//! above). A kink in ρ is a jump in the gradient of every drag, dynamic-pressure and heat-flux
//! term of the collocation defects and path rows at the nodes near that altitude: Newton steps
//! that move a node across it see a different model on each side, the filter rejects them, and
//! the iterations stall (a DRL point whose entry burn spans 60–45 km sat for 400 iterations at
//! μ = 1e-7 with the blend off). The blend departs from the standard by at most 0.07 % in ρ,
//! 0.001 % in p and 0.1 m/s in a, near 11 km; `docs/models.md` ("Atmosphere") and
//! `docs/performance.md` give its effect on the optima and the solve times.
//!
//! # Performance
//! A call does no allocation and no search: the lower atmosphere scans seven layer bases, the
//! upper one computes its interval index directly. The one-off table build (≈ 9 000 Runge–Kutta
//! steps) happens on the first call above 86 km, or eagerly through [`init`].

mod lower;
mod upper;

pub use lower::layer_breakpoints_m;

/// Standard acceleration of gravity g0, m/s² (Table 2 of the standard).
pub const G0_M_S2: f64 = 9.80665;
/// Gas constant R*, J/(kmol·K) (the standard's value, Table 2).
pub const R_STAR_J_KMOL_K: f64 = 8314.32;
/// Sea-level mean molecular weight of air M0, kg/kmol (Table 2).
pub const M0_KG_KMOL: f64 = 28.9644;
/// Effective Earth radius for the geopotential r0, m (Table 2).
pub const R0_M: f64 = 6_356_766.0;
/// Ratio of specific heats γ used for the speed of sound (eq. 50).
pub const GAMMA: f64 = 1.4;
/// Boltzmann constant k, J/K (Table 2).
pub const BOLTZMANN_J_K: f64 = 1.380622e-23;
/// Avogadro constant N_A, 1/kmol (Table 2).
pub const AVOGADRO_PER_KMOL: f64 = 6.022169e26;

/// Lower end of the range accepted by [`us76_checked`], m.
pub const MIN_ALTITUDE_M: f64 = 0.0;
/// Upper end of the standard (and of [`us76_checked`]'s range), m.
pub const MAX_ALTITUDE_M: f64 = 1_000_000.0;
/// Lowest altitude of the standard's first-layer formula; [`us76`] clamps below it, m.
pub const CLAMP_ALTITUDE_M: f64 = -5_000.0;
/// Geometric altitude where the lower and upper formulations meet, m.
pub const Z86_M: f64 = 86_000.0;
/// Kinetic temperature at 86–91 km, where the lower formulation hands over to the upper one,
/// K (US 1976, Table 5, T7).
const T7_K: f64 = 186.8673;

/// State of the atmosphere at one geometric altitude, with first derivatives w.r.t. altitude
/// and the second derivatives of pressure, density and speed of sound (those the equations of
/// motion use; exact for the formula or the Hermite table in force at that altitude).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereSample {
    /// Geometric altitude the sample was requested for, m.
    pub altitude_m: f64,
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Mass density, kg/m³.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s (held at the 86 km value above 86 km).
    pub speed_of_sound_m_s: f64,
    /// dT/dh, K/m.
    pub dtemperature_dh: f64,
    /// dp/dh, Pa/m.
    pub dpressure_dh: f64,
    /// dρ/dh, kg/m⁴.
    pub ddensity_dh: f64,
    /// da/dh, 1/s.
    pub dspeed_of_sound_dh: f64,
    /// d²p/dh², Pa/m².
    pub d2pressure_dh2: f64,
    /// d²ρ/dh², kg/m⁵.
    pub d2density_dh2: f64,
    /// d²a/dh², 1/(m·s).
    pub d2speed_of_sound_dh2: f64,
}

impl AtmosphereSample {
    fn nan(altitude_m: f64) -> Self {
        Self {
            altitude_m,
            temperature_k: f64::NAN,
            pressure_pa: f64::NAN,
            density_kg_m3: f64::NAN,
            speed_of_sound_m_s: f64::NAN,
            dtemperature_dh: f64::NAN,
            dpressure_dh: f64::NAN,
            ddensity_dh: f64::NAN,
            dspeed_of_sound_dh: f64::NAN,
            d2pressure_dh2: f64::NAN,
            d2density_dh2: f64::NAN,
            d2speed_of_sound_dh2: f64::NAN,
        }
    }
}

/// Why [`us76_checked`] refused an altitude.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AtmosphereError {
    /// The altitude is NaN or infinite.
    #[error("altitude {altitude_m} m is not a finite number")]
    NonFinite {
        /// The offending altitude, m.
        altitude_m: f64,
    },
    /// The altitude is below sea level.
    #[error(
        "altitude {altitude_m} m is below the US Standard Atmosphere 1976 range (0 to 1 000 000 m)"
    )]
    BelowRange {
        /// The offending altitude, m.
        altitude_m: f64,
    },
    /// The altitude is above 1000 km.
    #[error(
        "altitude {altitude_m} m is above the US Standard Atmosphere 1976 range (0 to 1 000 000 m)"
    )]
    AboveRange {
        /// The offending altitude, m.
        altitude_m: f64,
    },
}

/// The U.S. Standard Atmosphere 1976 at geometric altitude `altitude_m` (m).
///
/// Total: never panics. Outside 0–1000 km it extends the model as described in the module docs
/// (first-layer formula to −5 km, clamped below; exponential continuation above 1000 km); a NaN
/// altitude gives a sample full of NaN.
pub fn us76(altitude_m: f64) -> AtmosphereSample {
    if altitude_m.is_nan() {
        AtmosphereSample::nan(altitude_m)
    } else if altitude_m < CLAMP_ALTITUDE_M {
        AtmosphereSample {
            altitude_m,
            dtemperature_dh: 0.0,
            dpressure_dh: 0.0,
            ddensity_dh: 0.0,
            dspeed_of_sound_dh: 0.0,
            d2pressure_dh2: 0.0,
            d2density_dh2: 0.0,
            d2speed_of_sound_dh2: 0.0,
            ..lower::sample(CLAMP_ALTITUDE_M)
        }
    } else if altitude_m < Z86_M {
        lower::sample(altitude_m)
    } else if altitude_m <= MAX_ALTITUDE_M {
        upper::sample(altitude_m)
    } else {
        upper::extrapolate(altitude_m)
    }
}

/// Like [`us76`], but only inside the standard's range 0 ≤ h ≤ 1000 km.
///
/// # Errors
/// [`AtmosphereError::NonFinite`] for NaN or ±∞, [`AtmosphereError::BelowRange`] below 0 m,
/// [`AtmosphereError::AboveRange`] above 1 000 000 m; each carries the altitude.
pub fn us76_checked(altitude_m: f64) -> Result<AtmosphereSample, AtmosphereError> {
    if !altitude_m.is_finite() {
        Err(AtmosphereError::NonFinite { altitude_m })
    } else if altitude_m < MIN_ALTITUDE_M {
        Err(AtmosphereError::BelowRange { altitude_m })
    } else if altitude_m > MAX_ALTITUDE_M {
        Err(AtmosphereError::AboveRange { altitude_m })
    } else {
        Ok(us76(altitude_m))
    }
}

/// Builds the upper-atmosphere table now instead of on the first call above 86 km (a few
/// milliseconds once). Optional; useful before timing or parallel work.
pub fn init() {
    upper::init();
}

/// Half-width of the C² blend of [`us76_smooth`] at each lapse-rate breakpoint, m.
pub const SMOOTH_HALF_WIDTH_M: f64 = 300.0;

/// The quintic smoothstep `s(t) = 6t⁵ − 15t⁴ + 10t³` of `t = (x/w + 1)/2` and its first two
/// derivatives in `x`: 0 below the window, 1 above it, C² at both ends.
fn blend_weight(x: f64, w: f64) -> (f64, f64, f64) {
    let t = 0.5 * (x / w + 1.0);
    if t <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if t >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let u = 1.0 - t;
        (
            t * t * t * (10.0 - 15.0 * t + 6.0 * t * t),
            30.0 * t * t * u * u / (2.0 * w),
            60.0 * t * u * (u - t) / (4.0 * w * w),
        )
    }
}

/// `(value, d/dh, d²/dh²)` of `(1 − s) lo + s hi` with the blend weight `(s, s′, s″)`.
fn blend(s: (f64, f64, f64), lo: (f64, f64, f64), hi: (f64, f64, f64)) -> (f64, f64, f64) {
    let (w0, w1, w2) = s;
    let d = (hi.0 - lo.0, hi.1 - lo.1);
    (
        lo.0 + w0 * d.0,
        lo.1 + w0 * d.1 + w1 * d.0,
        (1.0 - w0) * lo.2 + w0 * hi.2 + 2.0 * w1 * d.1 + w2 * d.0,
    )
}

/// [`us76`] made C² for a Newton-type optimiser (whose Hessian the standard's kinks would make
/// discontinuous): within ±[`SMOOTH_HALF_WIDTH_M`] of each lapse-rate breakpoint below 86 km
/// (module docs, "Smoothness"), pressure, density and speed of sound are the blend
///
/// ```text
/// f̃(h) = (1 − s) f_below(h) + s f_above(h),   s = 6t⁵ − 15t⁴ + 10t³,  t = (h − h_b + w)/(2w)
/// ```
///
/// of the two layers' formulas (each continued across the breakpoint), with the exact first and
/// second derivatives of the blend; the speed of sound's kink at 86 km (held constant above) is
/// blended the same way. Outside the windows the standard is returned unchanged. The blend
/// departs from the standard by at most 0.07 % in ρ, 0.001 % in p and 0.1 m/s in `a` (near
/// 11 km, the largest lapse-rate change; measured over every window by
/// `smooth_atmosphere_is_c2_and_within_its_stated_departure`), far inside the standard's own
/// departure from any real atmosphere.
/// The temperature field is the standard's.
pub fn us76_smooth(altitude_m: f64) -> AtmosphereSample {
    let w = SMOOTH_HALF_WIDTH_M;
    let mut s = us76(altitude_m);
    for (i, hb) in lower::layer_breakpoints_m().into_iter().enumerate() {
        let x = altitude_m - hb;
        if x.abs() < w {
            let wt = blend_weight(x, w);
            let lo = lower::sample_in_layer(altitude_m, i).jets();
            let hi = lower::sample_in_layer(altitude_m, i + 1).jets();
            s.set_jets([0, 1, 2].map(|k| blend(wt, lo[k], hi[k])));
            return s;
        }
    }
    let x = altitude_m - Z86_M;
    if x.abs() < w {
        let mut j = s.jets();
        let below = lower::sample_in_layer(altitude_m, 6).jets()[2];
        let a86 = us76(Z86_M).speed_of_sound_m_s;
        j[2] = blend(blend_weight(x, w), below, (a86, 0.0, 0.0));
        s.set_jets(j);
    }
    s
}

impl AtmosphereSample {
    /// `(value, d/dh, d²/dh²)` of the pressure, the density and the speed of sound.
    fn jets(&self) -> [(f64, f64, f64); 3] {
        [
            (self.pressure_pa, self.dpressure_dh, self.d2pressure_dh2),
            (self.density_kg_m3, self.ddensity_dh, self.d2density_dh2),
            (
                self.speed_of_sound_m_s,
                self.dspeed_of_sound_dh,
                self.d2speed_of_sound_dh2,
            ),
        ]
    }

    /// Sets the fields of [`Self::jets`].
    fn set_jets(&mut self, [p, rho, a]: [(f64, f64, f64); 3]) {
        (self.pressure_pa, self.dpressure_dh, self.d2pressure_dh2) = p;
        (self.density_kg_m3, self.ddensity_dh, self.d2density_dh2) = rho;
        (
            self.speed_of_sound_m_s,
            self.dspeed_of_sound_dh,
            self.d2speed_of_sound_dh2,
        ) = a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central-difference check of all four derivatives at `z` with step `dz`.
    fn check_derivatives(z: f64, dz: f64, rtol: f64) {
        let s = us76(z);
        let (lo, hi) = (us76(z - dz), us76(z + dz));
        let fd = |a: f64, b: f64| (b - a) / (2.0 * dz);
        let cases = [
            (
                "T",
                s.dtemperature_dh,
                fd(lo.temperature_k, hi.temperature_k),
                s.temperature_k,
            ),
            (
                "p",
                s.dpressure_dh,
                fd(lo.pressure_pa, hi.pressure_pa),
                s.pressure_pa,
            ),
            (
                "rho",
                s.ddensity_dh,
                fd(lo.density_kg_m3, hi.density_kg_m3),
                s.density_kg_m3,
            ),
            (
                "a",
                s.dspeed_of_sound_dh,
                fd(lo.speed_of_sound_m_s, hi.speed_of_sound_m_s),
                s.speed_of_sound_m_s,
            ),
        ];
        for (name, analytic, numeric, value) in cases {
            // Relative to the derivative, with a floor of 1e-9 of value per metre so that
            // quantities with (nearly) zero slope are compared sensibly.
            let scale = analytic.abs().max(1e-9 * value.abs());
            assert!(
                (analytic - numeric).abs() <= rtol * scale,
                "d{name}/dh at {z} m: analytic {analytic:e}, finite difference {numeric:e}"
            );
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        // Away from breakpoints (lower layers, 80–86 km Table 8 zone, Hermite nodes).
        let mut z = -4_700.0;
        while z < 1_100_000.0 {
            let near_lower_break = layer_breakpoints_m()
                .iter()
                .chain(&[0.0, 80_000.0, Z86_M])
                .any(|b| (z - b).abs() < 50.0);
            if !near_lower_break {
                check_derivatives(z, 1.0, 2e-5);
            }
            z += if z < 86_000.0 { 1_237.0 } else { 7_919.0 };
        }
        // Inside the Hermite cells, including the 86–87 km seam cell.
        for z in [
            86_300.0, 86_700.0, 99_500.0, 100_400.0, 150_500.0, 999_500.0,
        ] {
            check_derivatives(z, 1.0, 2e-5);
        }
    }

    /// d²p/dh², d²ρ/dh², d²a/dh² against central differences of the (exact) first
    /// derivatives with a 1 m step, inside layers and Hermite cells, where the second
    /// derivatives are continuous; relative tolerance 1e-5 (the step's truncation error, with a
    /// floor of 1e-12 of the value per m²).
    #[test]
    fn val_second_derivatives_match_differences_of_the_first() {
        for z in [
            -2_000.0,
            5_000.0,
            15_000.0,
            25_000.0,
            40_000.0,
            49_000.0,
            60_000.0,
            75_000.0,
            83_000.0,
            86_300.0,
            86_700.0,
            99_500.0,
            150_500.0,
            999_500.0,
            1_050_000.0,
        ] {
            let s = us76(z);
            let (lo, hi) = (us76(z - 1.0), us76(z + 1.0));
            for (name, analytic, numeric, value) in [
                (
                    "p",
                    s.d2pressure_dh2,
                    (hi.dpressure_dh - lo.dpressure_dh) / 2.0,
                    s.pressure_pa,
                ),
                (
                    "rho",
                    s.d2density_dh2,
                    (hi.ddensity_dh - lo.ddensity_dh) / 2.0,
                    s.density_kg_m3,
                ),
                (
                    "a",
                    s.d2speed_of_sound_dh2,
                    (hi.dspeed_of_sound_dh - lo.dspeed_of_sound_dh) / 2.0,
                    s.speed_of_sound_m_s,
                ),
            ] {
                let scale = analytic.abs().max(1e-12 * value.abs());
                assert!(
                    (analytic - numeric).abs() <= 1e-5 * scale,
                    "d²{name}/dh² at {z} m: analytic {analytic:e}, difference {numeric:e}"
                );
            }
        }
    }

    #[test]
    fn values_are_continuous_at_breakpoints() {
        let mut points: Vec<f64> = layer_breakpoints_m().to_vec();
        points.extend([
            0.0, 80_000.0, Z86_M, 87_000.0, 100_000.0, 150_000.0, 500_000.0,
        ]);
        points.push(MAX_ALTITUDE_M);
        for z in points {
            let (a, b) = (us76(z - 1e-6), us76(z + 1e-6));
            for (name, x, y) in [
                ("T", a.temperature_k, b.temperature_k),
                ("p", a.pressure_pa, b.pressure_pa),
                ("rho", a.density_kg_m3, b.density_kg_m3),
                ("a", a.speed_of_sound_m_s, b.speed_of_sound_m_s),
            ] {
                assert!(
                    (x / y - 1.0).abs() < 1e-9,
                    "{name} jumps at {z} m: {x} vs {y}"
                );
            }
        }
    }

    #[test]
    fn pressure_and_density_are_c1_at_86_km_and_1000_km() {
        for z in [Z86_M, MAX_ALTITUDE_M] {
            let (a, b) = (us76(z - 1e-6), us76(z + 1e-6));
            assert!(
                (a.dpressure_dh / b.dpressure_dh - 1.0).abs() < 1e-6,
                "dp/dh at {z}"
            );
            assert!(
                (a.ddensity_dh / b.ddensity_dh - 1.0).abs() < 1e-6,
                "drho/dh at {z}"
            );
        }
    }

    #[test]
    fn pressure_is_c1_at_layer_breakpoints_density_is_not() {
        for z in layer_breakpoints_m() {
            let (a, b) = (us76(z - 1e-3), us76(z + 1e-3));
            assert!(
                (a.dpressure_dh / b.dpressure_dh - 1.0).abs() < 1e-6,
                "dp/dh at {z}"
            );
            // The standard's lapse-rate kink shows in dρ/dh (documented, not smoothed).
            assert!(
                (a.ddensity_dh / b.ddensity_dh - 1.0).abs() > 1e-3,
                "drho/dh at {z}"
            );
        }
    }

    #[test]
    fn checked_errors_name_the_value() {
        assert_eq!(
            us76_checked(-1.0),
            Err(AtmosphereError::BelowRange { altitude_m: -1.0 })
        );
        assert_eq!(
            us76_checked(1_000_000.5),
            Err(AtmosphereError::AboveRange {
                altitude_m: 1_000_000.5
            })
        );
        assert!(matches!(
            us76_checked(f64::NAN),
            Err(AtmosphereError::NonFinite { .. })
        ));
        assert_eq!(
            us76_checked(f64::INFINITY),
            Err(AtmosphereError::NonFinite {
                altitude_m: f64::INFINITY
            })
        );
        let msg = us76_checked(-12.5).unwrap_err().to_string();
        assert!(msg.contains("-12.5"), "{msg}");
        assert!(us76_checked(0.0).is_ok());
        assert!(us76_checked(MAX_ALTITUDE_M).is_ok());
        assert_eq!(us76_checked(5_000.0).unwrap(), us76(5_000.0));
    }

    #[test]
    fn pressure_and_density_decrease_monotonically() {
        let mut prev = us76(0.0);
        let mut z = 0.0;
        while z < MAX_ALTITUDE_M {
            z += 250.0;
            let s = us76(z);
            assert!(s.pressure_pa < prev.pressure_pa, "p not decreasing at {z}");
            assert!(
                s.density_kg_m3 < prev.density_kg_m3,
                "rho not decreasing at {z}"
            );
            assert!(
                s.dpressure_dh < 0.0 && s.ddensity_dh < 0.0,
                "slope sign at {z}"
            );
            prev = s;
        }
    }

    #[test]
    fn total_outside_the_range() {
        let clamp = us76(CLAMP_ALTITUDE_M);
        let deep = us76(-50_000.0);
        assert_eq!(deep.pressure_pa, clamp.pressure_pa);
        assert_eq!(deep.ddensity_dh, 0.0);
        assert_eq!(deep.altitude_m, -50_000.0);
        let neg = us76(-1_000.0);
        assert!(neg.pressure_pa > 101_325.0 && neg.temperature_k > 288.15);
        let high = us76(2_000_000.0);
        assert!(high.density_kg_m3 > 0.0 && high.density_kg_m3 < 0.02 * us76(1e6).density_kg_m3);
        assert_eq!(high.temperature_k, us76(MAX_ALTITUDE_M).temperature_k);
        let inf = us76(f64::INFINITY);
        assert_eq!(inf.density_kg_m3, 0.0);
        let ninf = us76(f64::NEG_INFINITY);
        assert_eq!(ninf.pressure_pa, clamp.pressure_pa);
        assert!(us76(f64::NAN).density_kg_m3.is_nan());
        for z in [f64::MAX, f64::MIN, f64::MIN_POSITIVE, -0.0] {
            let s = us76(z);
            assert!(!s.temperature_k.is_nan(), "{z}");
        }
    }

    #[test]
    fn speed_of_sound_held_above_86_km() {
        let a86 = us76(Z86_M - 1e-6).speed_of_sound_m_s;
        assert!((a86 - 274.10).abs() < 0.005, "{a86}");
        for z in [86_000.0, 120_000.0, 999_000.0, 5_000_000.0] {
            let s = us76(z);
            assert!((s.speed_of_sound_m_s - a86).abs() < 1e-6 && s.dspeed_of_sound_dh == 0.0);
        }
    }

    /// `f(h)` and its first two derivatives as the smoothed sample returns them.
    fn smooth_parts(h: f64) -> [(f64, f64, f64); 2] {
        let [_, rho, a] = us76_smooth(h).jets();
        [rho, a]
    }

    /// The breakpoints [`us76_smooth`] blends.
    fn blended_breakpoints() -> Vec<f64> {
        let mut b = layer_breakpoints_m().to_vec();
        b.push(Z86_M);
        b
    }

    #[test]
    fn val_smooth_atmosphere_derivatives_match_differences() {
        // Across every blending window and a little beyond: the first and second derivative
        // fields against central differences of the returned values and first derivatives
        // (step 5 cm; tolerance 1e-4 of the derivative's scale: the differences' truncation
        // error f‴ dz²/6 is below 1e-6 of it over a window of ±300 m).
        let dz = 0.05;
        for hb in blended_breakpoints() {
            // each quantity's scale floored at a hundredth of the standard's slope jump at hb
            // (the blend's derivatives are of that size across the window)
            let (std_lo, std_hi) = (us76(hb - 1e-6), us76(hb + 1e-6));
            let jump = [
                (std_hi.ddensity_dh - std_lo.ddensity_dh).abs(),
                (std_hi.dspeed_of_sound_dh - std_lo.dspeed_of_sound_dh).abs(),
            ];
            let mut h = hb - 1.2 * SMOOTH_HALF_WIDTH_M + 0.123;
            while h < hb + 1.2 * SMOOTH_HALF_WIDTH_M {
                let (lo, mid, hi) = (smooth_parts(h - dz), smooth_parts(h), smooth_parts(h + dz));
                for (q, name) in ["rho", "a"].iter().enumerate() {
                    let d1 = (hi[q].0 - lo[q].0) / (2.0 * dz);
                    let d2 = (hi[q].1 - lo[q].1) / (2.0 * dz);
                    let scale1 = mid[q].1.abs().max(0.01 * jump[q]);
                    assert!(
                        (d1 - mid[q].1).abs() <= 1e-4 * scale1,
                        "d{name}/dh at {h} m: field {:e}, difference {d1:e}",
                        mid[q].1
                    );
                    // the second derivative's scale: the first derivative over 300 m
                    let scale2 = mid[q].2.abs().max(jump[q] / SMOOTH_HALF_WIDTH_M);
                    assert!(
                        (d2 - mid[q].2).abs() <= 1e-4 * scale2,
                        "d²{name}/dh² at {h} m: field {:e}, difference {d2:e}",
                        mid[q].2
                    );
                }
                h += 7.0;
            }
        }
    }

    #[test]
    fn smooth_atmosphere_is_c2_and_within_its_stated_departure() {
        let w = SMOOTH_HALF_WIDTH_M;
        for hb in blended_breakpoints() {
            // the standard's slope jumps at hb; the blend's first and second derivatives are
            // continuous there and at the window's edges (to 1e-6 of that jump, and of the
            // jump over w for the curvature: the blend is C², its third derivative jumps)
            let eps = 1e-6;
            let (std_lo, std_hi) = (us76(hb - eps), us76(hb + eps));
            let std_jump = [
                (std_hi.ddensity_dh - std_lo.ddensity_dh).abs(),
                (std_hi.dspeed_of_sound_dh - std_lo.dspeed_of_sound_dh).abs(),
            ];
            // ρ at 86 km is the standard's C¹ Hermite blend (module docs), left as it is
            let first = usize::from(hb == Z86_M);
            for x in [hb, hb - w, hb + w] {
                let (lo, hi) = (smooth_parts(x - eps), smooth_parts(x + eps));
                for q in first..2 {
                    let scale = std_jump[q].max(1e-12);
                    assert!(
                        (hi[q].1 - lo[q].1).abs() <= 1e-6 * scale,
                        "slope jump of quantity {q} at {x} m (breakpoint {hb} m)"
                    );
                    assert!(
                        (hi[q].2 - lo[q].2).abs() <= 1e-6 * scale / w,
                        "curvature jump of quantity {q} at {x} m (breakpoint {hb} m)"
                    );
                }
            }
            let jump_std = (std_hi.dspeed_of_sound_dh - std_lo.dspeed_of_sound_dh).abs();
            assert!(
                jump_std > 1e-4,
                "the standard's da/dh jumps at {hb} m: {jump_std}"
            );
            // the departure from the standard, largest at hb, within the module docs' bounds
            let mut h = hb - w;
            while h <= hb + w {
                let (s, t) = (us76_smooth(h), us76(h));
                let drho = (s.density_kg_m3 / t.density_kg_m3 - 1.0).abs();
                let da = (s.speed_of_sound_m_s - t.speed_of_sound_m_s).abs();
                let dp = (s.pressure_pa / t.pressure_pa - 1.0).abs();
                assert!(drho <= 7e-4, "ρ departs by {drho:e} at {h} m");
                assert!(dp <= 1e-5, "p departs by {dp:e} at {h} m");
                assert!(da <= 0.1, "a departs by {da} m/s at {h} m");
                h += 11.0;
            }
        }
        // outside the windows, the standard itself
        let mut h = -4_700.0;
        while h < 200_000.0 {
            if blended_breakpoints().iter().all(|b| (h - b).abs() >= w) {
                assert_eq!(us76_smooth(h), us76(h), "{h} m");
            }
            h += 613.0;
        }
    }
}
