//! The lower atmosphere, −5 km to 86 km geometric altitude (U.S. Standard Atmosphere 1976,
//! NOAA-S/T 76-1562, §1.2.1–1.2.5, Tables 4 and 8).
//!
//! With the geopotential altitude `H = r0·Z/(r0 + Z)` (eq. 18) the molecular-scale temperature is
//! piecewise linear, `T_M = T_M,b + L_M,b·(H − H_b)` (eq. 23), and hydrostatic equilibrium gives
//! (eqs. 33a, 33b)
//!
//! ```text
//! p = p_b·(T_M,b / T_M)^(g0·M0 / (R*·L_M,b))      (L_M,b ≠ 0)
//! p = p_b·exp(−g0·M0·(H − H_b) / (R*·T_M,b))      (L_M,b = 0)
//! ```
//!
//! with ρ = p·M0/(R*·T_M) (eq. 42) and the speed of sound a = (γ·R*·T_M/M0)^½ (eq. 50). The
//! kinetic temperature is T = T_M·M/M0 (the definition of T_M), where M/M0 = 1 below 80 km and
//! follows the standard's Table 8 from 80 to 86 km. Because T/M = T_M/M0, neither ρ nor a
//! depends on Table 8.
//!
//! Derivatives with respect to the geometric altitude Z use dH/dZ = (r0/(r0 + Z))² and
//! g(Z) = g0·(r0/(r0 + Z))² (eq. 17): dp/dZ = −ρ·g, d ln ρ/dZ = d ln p/dZ − L_M,b·(dH/dZ)/T_M.

use std::sync::OnceLock;

use super::{AtmosphereSample, G0_M_S2, GAMMA, M0_KG_KMOL, R0_M, R_STAR_J_KMOL_K};

/// Geopotential altitudes of the layer bases H_b, m' (Table 4).
const H_BASE_M: [f64; 7] = [
    0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0,
];
/// Molecular-scale temperature gradients L_M,b, K/m' (Table 4).
const LAPSE_K_M: [f64; 7] = [-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020];
/// Sea-level temperature, K.
const T0_K: f64 = 288.15;
/// Sea-level pressure, Pa.
const P0_PA: f64 = 101_325.0;

/// Table 8: M/M0 at Z = 80.0, 80.5, …, 86.0 km. The last entry (printed 0.999579) is replaced by
/// its unrounded value T7/T_M(86 km), see [`LowerTables::new`].
const MOL_RATIO_TABLE8: [f64; 13] = [
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870, 0.999829, 0.999786,
    0.999741, 0.999694, 0.999641, 0.999579,
];
/// First altitude of Table 8, m.
const MOL_RATIO_Z0_M: f64 = 80_000.0;
/// Spacing of Table 8, m.
const MOL_RATIO_DZ_M: f64 = 500.0;

/// Layer-base temperatures and pressures, and the Table 8 interpolant, computed once.
struct LowerTables {
    t_base_k: [f64; 7],
    p_base_pa: [f64; 7],
    /// Values of M/M0 at the Table 8 nodes.
    ratio: [f64; 13],
    /// Slopes d(M/M0)/dZ at the Table 8 nodes, 1/m (monotone cubic Hermite, Fritsch–Carlson).
    ratio_slope: [f64; 13],
}

impl LowerTables {
    fn new() -> Self {
        let mut t_base_k = [0.0; 7];
        let mut p_base_pa = [0.0; 7];
        t_base_k[0] = T0_K;
        p_base_pa[0] = P0_PA;
        for b in 1..7 {
            let dh = H_BASE_M[b] - H_BASE_M[b - 1];
            t_base_k[b] = t_base_k[b - 1] + LAPSE_K_M[b - 1] * dh;
            p_base_pa[b] = layer_pressure(p_base_pa[b - 1], t_base_k[b - 1], LAPSE_K_M[b - 1], dh);
        }

        // The printed last entry of Table 8 is T7/T_M(86 km) rounded to six decimals; the unrounded
        // ratio (0.99957951) makes T continuous with the isothermal T7 = 186.8673 K above 86 km.
        let mut ratio = MOL_RATIO_TABLE8;
        let (h86, _) = geopotential(super::Z86_M);
        let tm86 = t_base_k[6] + LAPSE_K_M[6] * (h86 - H_BASE_M[6]);
        ratio[12] = super::T7_K / tm86;

        // Fritsch–Carlson slopes; the slope at 80 km is 0 to join M/M0 = 1 below with a C¹ seam.
        let mut secant = [0.0; 12];
        for i in 0..12 {
            secant[i] = (ratio[i + 1] - ratio[i]) / MOL_RATIO_DZ_M;
        }
        let mut ratio_slope = [0.0; 13];
        for i in 1..12 {
            let (s0, s1) = (secant[i - 1], secant[i]);
            ratio_slope[i] = if s0 * s1 > 0.0 {
                2.0 * s0 * s1 / (s0 + s1)
            } else {
                0.0
            };
        }
        ratio_slope[12] = secant[11];

        Self {
            t_base_k,
            p_base_pa,
            ratio,
            ratio_slope,
        }
    }

    /// M/M0 and its derivative (1/m) at geometric altitude `z_m`.
    fn molecular_weight_ratio(&self, z_m: f64) -> (f64, f64) {
        if z_m <= MOL_RATIO_Z0_M {
            return (1.0, 0.0);
        }
        let x = (z_m - MOL_RATIO_Z0_M) / MOL_RATIO_DZ_M;
        let i = (x.floor() as usize).min(11);
        let t = x - i as f64;
        hermite(
            t,
            MOL_RATIO_DZ_M,
            self.ratio[i],
            self.ratio_slope[i],
            self.ratio[i + 1],
            self.ratio_slope[i + 1],
        )
    }
}

fn tables() -> &'static LowerTables {
    static TABLES: OnceLock<LowerTables> = OnceLock::new();
    TABLES.get_or_init(LowerTables::new)
}

/// g0·M0/R*, K/m'.
fn hydrostatic_constant() -> f64 {
    G0_M_S2 * M0_KG_KMOL / R_STAR_J_KMOL_K
}

/// Pressure at `dh` m' above a layer base with pressure `p_b`, temperature `t_b`, gradient `lapse`.
fn layer_pressure(p_b: f64, t_b: f64, lapse: f64, dh: f64) -> f64 {
    if lapse == 0.0 {
        p_b * (-hydrostatic_constant() * dh / t_b).exp()
    } else {
        p_b * (t_b / (t_b + lapse * dh)).powf(hydrostatic_constant() / lapse)
    }
}

/// Geopotential altitude H (m') and dH/dZ at geometric altitude `z_m` (eq. 18); its second
/// derivative is d²H/dZ² = −2 (dH/dZ) / (r0 + Z).
pub(super) fn geopotential(z_m: f64) -> (f64, f64) {
    let f = R0_M / (R0_M + z_m);
    (z_m * f, f * f)
}

/// Cubic Hermite value and derivative on an interval of length `h` at fraction `t`.
pub(super) fn hermite(t: f64, h: f64, y0: f64, m0: f64, y1: f64, m1: f64) -> (f64, f64) {
    let (value, slope, _) = hermite2(t, h, y0, m0, y1, m1);
    (value, slope)
}

/// Cubic Hermite value, first and second derivative on an interval of length `h` at
/// fraction `t`.
pub(super) fn hermite2(t: f64, h: f64, y0: f64, m0: f64, y1: f64, m1: f64) -> (f64, f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let value = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * h * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * h * m1;
    let slope = ((6.0 * t2 - 6.0 * t) * (y0 - y1)) / h
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (3.0 * t2 - 2.0 * t) * m1;
    let curvature = ((12.0 * t - 6.0) * (y0 - y1)) / (h * h)
        + ((6.0 * t - 4.0) * m0 + (6.0 * t - 2.0) * m1) / h;
    (value, slope, curvature)
}

/// Index of the layer containing geopotential altitude `h` (layer 0 below sea level, layer 6
/// at and above 71 km').
fn layer_index(h: f64) -> usize {
    H_BASE_M.iter().rposition(|&hb| h >= hb).unwrap_or(0)
}

/// The lower-atmosphere state at geometric altitude `z_m`, for −5 km ≤ z ≤ 86 km (the caller
/// clamps). Derivatives are those of the layer containing `z_m`; at a layer base the upper
/// layer's one-sided derivative is returned.
pub(super) fn sample(z_m: f64) -> AtmosphereSample {
    sample_in_layer(z_m, layer_index(geopotential(z_m).0))
}

/// The formulas of layer `b` (0–6) evaluated at geometric altitude `z_m`, also outside the
/// layer (its analytic continuation, which the C² blend of [`super::us76_smooth`] mixes with
/// the neighbouring layer's).
pub(super) fn sample_in_layer(z_m: f64, b: usize) -> AtmosphereSample {
    let tab = tables();
    let (h, dh_dz) = geopotential(z_m);
    let lapse = LAPSE_K_M[b];
    let dh = h - H_BASE_M[b];
    let tm = tab.t_base_k[b] + lapse * dh;
    let p = layer_pressure(tab.p_base_pa[b], tab.t_base_k[b], lapse, dh);
    let rho = p * M0_KG_KMOL / (R_STAR_J_KMOL_K * tm);
    let a = (GAMMA * R_STAR_J_KMOL_K * tm / M0_KG_KMOL).sqrt();

    let dtm_dz = lapse * dh_dz;
    let dlnp_dz = -hydrostatic_constant() * dh_dz / tm;
    let dlnrho_dz = dlnp_dz - dtm_dz / tm;
    // second derivatives: d²H/dZ² = −2 (dH/dZ)/(r0 + Z), T_M'' = L H'', and of the logarithms
    let d2h_dz2 = -2.0 * dh_dz / (R0_M + z_m);
    let d2tm_dz2 = lapse * d2h_dz2;
    let d2lnp_dz2 = -hydrostatic_constant() * (d2h_dz2 * tm - dh_dz * dtm_dz) / (tm * tm);
    let d2lntm_dz2 = (d2tm_dz2 * tm - dtm_dz * dtm_dz) / (tm * tm);
    let d2lnrho_dz2 = d2lnp_dz2 - d2lntm_dz2;
    let dlna_dz = 0.5 * dtm_dz / tm;

    let (ratio, dratio_dz) = tab.molecular_weight_ratio(z_m);
    AtmosphereSample {
        altitude_m: z_m,
        temperature_k: tm * ratio,
        pressure_pa: p,
        density_kg_m3: rho,
        speed_of_sound_m_s: a,
        dtemperature_dh: dtm_dz * ratio + tm * dratio_dz,
        dpressure_dh: p * dlnp_dz,
        ddensity_dh: rho * dlnrho_dz,
        dspeed_of_sound_dh: a * dlna_dz,
        d2pressure_dh2: p * (dlnp_dz * dlnp_dz + d2lnp_dz2),
        d2density_dh2: rho * (dlnrho_dz * dlnrho_dz + d2lnrho_dz2),
        d2speed_of_sound_dh2: a * (dlna_dz * dlna_dz + 0.5 * d2lntm_dz2),
    }
}

/// Geometric altitudes (m) of the layer bases 11, 20, 32, 47, 51 and 71 km', where the lapse
/// rate, and with it dT/dh, dρ/dh and da/dh, changes discontinuously.
pub fn layer_breakpoints_m() -> [f64; 6] {
    let mut z = [0.0; 6];
    for (zi, &h) in z.iter_mut().zip(&H_BASE_M[1..]) {
        *zi = R0_M * h / (R0_M - h);
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_base_values_match_table_4() {
        // Table 4 of the standard prints the base pressures to seven figures (Pa).
        let printed = [
            101_325.0, 22_632.06, 5_474.889, 868.0187, 110.9063, 66.93887, 3.956420,
        ];
        let tab = tables();
        for (p, want) in tab.p_base_pa.iter().zip(printed) {
            assert!((p / want - 1.0).abs() < 2e-6, "{p} vs {want}");
        }
        let t_printed = [288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65];
        for (t, want) in tab.t_base_k.iter().zip(t_printed) {
            assert!((t - want).abs() < 1e-9);
        }
    }

    #[test]
    fn top_is_86_km_geometric() {
        // The top of the lower atmosphere, 84.852 km', is 86 km geometric.
        let (h, _) = geopotential(86_000.0);
        assert!((h - 84_852.0).abs() < 0.1, "H(86 km) = {h}");
    }

    #[test]
    fn unrounded_table8_end_agrees_with_print() {
        // The replaced last entry stays within the rounding of T7 (±5e-5 K) and of Table 8.
        let r = tables().ratio[12];
        assert!((r - 0.999579).abs() < 1.0e-6, "{r}");
    }

    #[test]
    fn molecular_weight_ratio_hits_table_nodes() {
        let tab = tables();
        for (i, &want) in MOL_RATIO_TABLE8.iter().enumerate().take(12) {
            let z = MOL_RATIO_Z0_M + i as f64 * MOL_RATIO_DZ_M;
            let (r, _) = tab.molecular_weight_ratio(z);
            assert!((r - want).abs() < 1e-12, "z = {z}: {r} vs {want}");
        }
    }
}
