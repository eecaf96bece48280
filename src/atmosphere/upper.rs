//! The upper atmosphere, 86 km to 1000 km geometric altitude (U.S. Standard Atmosphere 1976,
//! NOAA-S/T 76-1562, §1.2.6–1.2.7 and §1.3, Tables 5, 6, 7 and 9).
//!
//! **Temperature** (eqs. 25–32), geometric altitude Z in km:
//! - 86–91 km: isothermal, T = T7 = 186.8673 K;
//! - 91–110 km: elliptical, T = T_c + A·(1 − ((Z − 91)/a)²)^½, with T_c, A, a computed from the
//!   ellipse's defining conditions (T = T7 and dT/dZ = 0 at 91 km, T = 240 K and dT/dZ = 12 K/km
//!   at 110 km; Appendix B of the standard); they equal the printed 263.1905 K, −76.3232 K,
//!   −19.9429 km to the printed digits;
//! - 110–120 km: linear, T = 240 K + 12 K/km·(Z − 110);
//! - 120–1000 km: T = T∞ − (T∞ − T10)·exp(−λ·ξ), ξ = (Z − 120)·(r0 + 120)/(r0 + Z),
//!   T∞ = 1000 K, T10 = 360 K, λ = 0.01875 /km.
//!
//! The segments join with equal slopes, so T is C¹ over 86–1000 km.
//!
//! **Number densities** (eqs. 35–38) of N2, O, O2, Ar, He, integrated upward from the Table 9
//! values at 86 km:
//!
//! ```text
//! d ln(n_i·T)/dZ = −[ g/(R*·T)·(D_i·M_i + K·M)/(D_i + K) + D_i/(D_i + K)·α_i·(dT/dZ)/T
//!                     + v_i/(D_i + K) ]
//! D_i = a_i/n_b·(T/273.15)^b_i                                       (eq. 8, Table 6)
//! K   = 120 m²/s below 95 km, 120·exp(1 − 400/(400 − (Z − 95)²)) to 115 km, 0 above
//!                                                                     (eq. 7, Z in km)
//! v_i/(D_i + K) = Q_i·(Z − U_i)²·exp(−W_i·(Z − U_i)³) [+ q_O·(97 − Z)²·exp(−w_O·(97 − Z)³)
//!                 for O below 97 km]                                  (eq. 37, Table 7)
//! ```
//!
//! N2 follows d ln(n·T)/dZ = −g·M/(R*·T) with M = M0 below 100 km and M = M(N2) above. O and O2
//! diffuse through N2 (n_b = n(N2)); Ar and He through N2 + O + O2, whose mean molecular weight is
//! the eddy term's M above 100 km (M0 below). **Hydrogen** (eqs. 39–40) exists from 150 km on:
//! n(H) = 8.0e10 m⁻³ at 500 km, escape flux φ = 7.2e11 m⁻² s⁻¹, D(H) through all five other
//! species, and above 500 km the flux term is dropped, as in the standard's tables. Then
//! p = n·k·T and ρ = Σ n_i·M_i/N_A (eqs. 33c, 42) with n = Σ n_i.
//!
//! **Numerics.** The coupled equations are integrated once (on first use) with the classical
//! fourth-order Runge–Kutta method in steps of 100 m whose ends fall on every whole kilometre,
//! so that each regime change of the standard (97, 100, 115, 150, 500 km) is a step end; a step's
//! regime is that of its midpoint. At every whole kilometre the values ln p, ln ρ and their exact
//! slopes d ln p/dZ, d ln ρ/dZ (evaluated from the right-hand side of the equations, the mean of
//! the two one-sided slopes at a regime change) are stored; between nodes ln p and ln ρ are cubic
//! Hermite interpolants, which are C¹ by construction and need a direct index, no search.
//!
//! **Seam at 86 km.** The 86 km node takes the value and the (left) slope of the lower-atmosphere
//! formulas, so p and ρ are C¹ across 86 km. The upper formulation's own value at 86 km agrees with
//! the lower one to 1.1e-5 (Table 9 was derived from the lower atmosphere at H = 84.852 km'
//! exactly, 4.6 cm' below Z = 86 km), but d ln ρ/dZ changes by ≈ 6 % there (the −2 K/km' lapse
//! stops): the Hermite interval 86–87 km blends the value and slope differences, departing from
//! the upper formulation by at most 0.16 % in ρ and 0.002 % in p inside that interval.

use std::sync::OnceLock;

use super::lower::hermite2;
use super::{AtmosphereSample, AVOGADRO_PER_KMOL, BOLTZMANN_J_K, G0_M_S2, R_STAR_J_KMOL_K, T7_K};

/// Kinetic temperature at 110 km, K (T9).
const T9_K: f64 = 240.0;
/// Kinetic temperature gradient 110–120 km, K/km (L_K,9).
const LK9_K_KM: f64 = 12.0;
/// Kinetic temperature at 120 km, K (T10).
const T10_K: f64 = 360.0;
/// Exospheric temperature, K (T∞).
const T_INF_K: f64 = 1000.0;
/// λ = L_K,9/(T∞ − T10), 1/km.
const LAMBDA_PER_KM: f64 = LK9_K_KM / (T_INF_K - T10_K);
/// Earth radius for the geopotential, km.
const R0_KM: f64 = super::R0_M / 1000.0;

/// Bottom and top of the upper atmosphere, km.
const Z_BOTTOM_KM: f64 = 86.0;
const Z_TOP_KM: f64 = 1000.0;
/// Node spacing, km, and number of nodes (86, 87, …, 1000 km).
const NODE_STEP_KM: f64 = 1.0;
const N_NODES: usize = 915;
/// Runge–Kutta steps per node interval (100 m steps).
const SUBSTEPS: usize = 10;

/// Molecular weights of N2, O, O2, Ar, He, H, kg/kmol (Table 3).
const MOL_WEIGHT: [f64; 6] = [28.0134, 15.9994, 31.9988, 39.948, 4.0026, 1.00797];
/// Number densities of N2, O, O2, Ar, He at 86 km, 1/m³ (Table 9).
const N_86_PER_M3: [f64; 5] = [1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14];
/// Thermal-diffusion factors α_i (Table 6); N2, O, O2, Ar are 0.
const ALPHA_HE: f64 = -0.40;
const ALPHA_H: f64 = -0.25;
/// Molecular-diffusion coefficients a_i, 1/(m s), and b_i for O, O2, Ar, He, H (Table 6).
const DIFF_A: [f64; 5] = [6.986e20, 4.863e20, 4.487e20, 1.700e21, 3.305e21];
const DIFF_B: [f64; 5] = [0.750, 0.750, 0.870, 0.691, 0.500];
/// Vertical-flux constants for O, O2, Ar, He (Table 7): Q (km⁻³), U (km), W (km⁻³).
const FLUX_Q: [f64; 4] = [-5.809644e-4, 1.366212e-4, 9.434079e-5, -2.457369e-4];
const FLUX_U: [f64; 4] = [56.90311, 86.0, 86.0, 86.0];
const FLUX_W: [f64; 4] = [2.706240e-5, 8.333333e-5, 8.333333e-5, 6.666667e-4];
/// The second flux term of O (Table 7): q (km⁻³), u (km), w (km⁻³).
const FLUX_O_Q2: f64 = -3.416248e-3;
const FLUX_O_U2: f64 = 97.0;
const FLUX_O_W2: f64 = 5.008765e-4;
/// Eddy-diffusion coefficient below 95 km, m²/s (K7).
const K7_M2_S: f64 = 120.0;
/// Hydrogen: number density at 500 km (1/m³) and escape flux (1/(m² s)).
const N_H_500_PER_M3: f64 = 8.0e10;
const PHI_H: f64 = 7.2e11;
/// Regime boundaries, km.
const Z_N2_DIFFUSIVE_KM: f64 = 100.0;
const Z_EDDY_END_KM: f64 = 115.0;
const Z_H_START_KM: f64 = 150.0;
const Z_H_REF_KM: f64 = 500.0;

/// Which branch of the standard's piecewise definitions applies.
#[derive(Clone, Copy)]
struct Regime {
    /// Z < 100 km: N2 (and the eddy term) use M0.
    mixed: bool,
    /// Z ≥ 150 km: hydrogen is present.
    hydrogen: bool,
    /// Z < 500 km: hydrogen's escape-flux term is kept.
    hydrogen_flux: bool,
}

impl Regime {
    fn at(z_km: f64) -> Self {
        Self {
            mixed: z_km < Z_N2_DIFFUSIVE_KM,
            hydrogen: z_km >= Z_H_START_KM,
            hydrogen_flux: z_km < Z_H_REF_KM,
        }
    }
}

/// Constants of the 91–110 km ellipse: centre T_c (K), semi-axis A (K) and a (km).
#[derive(Clone, Copy)]
struct Ellipse {
    tc: f64,
    a_k: f64,
    a_km: f64,
}

impl Ellipse {
    /// From T(91) = T7, dT/dZ(91) = 0, T(110) = T9, dT/dZ(110) = L_K,9 (Appendix B, B-5, B-8, B-9).
    fn new() -> Self {
        let dz = 110.0 - 91.0;
        let tc = (LK9_K_KM * dz * T9_K + T7_K * T7_K - T9_K * T9_K)
            / (LK9_K_KM * dz + 2.0 * T7_K - 2.0 * T9_K);
        let a_k = T7_K - tc;
        let a_km = dz * a_k / (a_k * a_k - (T9_K - tc) * (T9_K - tc)).sqrt();
        Self { tc, a_k, a_km }
    }
}

/// Kinetic temperature (K) and dT/dZ (K/km) at `z_km` in [86, 1000] km (eqs. 25–32).
fn temperature(ell: &Ellipse, z_km: f64) -> (f64, f64) {
    if z_km < 91.0 {
        (T7_K, 0.0)
    } else if z_km < 110.0 {
        let x = (z_km - 91.0) / ell.a_km;
        let s = (1.0 - x * x).sqrt();
        (ell.tc + ell.a_k * s, -ell.a_k * x / (ell.a_km * s))
    } else if z_km < 120.0 {
        (T9_K + LK9_K_KM * (z_km - 110.0), LK9_K_KM)
    } else {
        let f = (R0_KM + 120.0) / (R0_KM + z_km);
        let xi = (z_km - 120.0) * f;
        let e = (T_INF_K - T10_K) * (-LAMBDA_PER_KM * xi).exp();
        (T_INF_K - e, LAMBDA_PER_KM * f * f * e)
    }
}

/// Gravity at `z_km`, m/s² (eq. 17).
fn gravity(z_km: f64) -> f64 {
    let f = R0_KM / (R0_KM + z_km);
    G0_M_S2 * f * f
}

/// Eddy-diffusion coefficient K at `z_km`, m²/s (eq. 7); C∞ at 115 km.
fn eddy(z_km: f64) -> f64 {
    if z_km < 95.0 {
        K7_M2_S
    } else if z_km < Z_EDDY_END_KM {
        let d = z_km - 95.0;
        K7_M2_S * (1.0 - 400.0 / (400.0 - d * d)).exp()
    } else {
        0.0
    }
}

/// v_i/(D_i + K) for O, O2, Ar, He (index 0..4), 1/km (eq. 37, Table 7).
fn flux_term(species: usize, z_km: f64) -> f64 {
    let d = z_km - FLUX_U[species];
    let mut v = FLUX_Q[species] * d * d * (-FLUX_W[species] * d * d * d).exp();
    if species == 0 && z_km < FLUX_O_U2 {
        let d2 = FLUX_O_U2 - z_km;
        v += FLUX_O_Q2 * d2 * d2 * (-FLUX_O_W2 * d2 * d2 * d2).exp();
    }
    v
}

/// Integration state: ln(n_i·T) for N2, O, O2, Ar, He; τ(Z) = ∫₁₅₀ g·M_H/(R*·T) dZ; and
/// G(Z) = ∫₁₅₀ φ/D_H·(T/T(500))^(1+α_H)·e^τ dZ (1/m³), both zero below 150 km.
type State = [f64; 7];

/// The right-hand side d(state)/dZ, per km.
fn rates(ell: &Ellipse, t500: f64, z_km: f64, y: &State, regime: Regime) -> State {
    let (t, dt) = temperature(ell, z_km);
    let g = gravity(z_km);
    let mut n = [0.0; 5];
    for (ni, yi) in n.iter_mut().zip(y) {
        *ni = yi.exp() / t;
    }
    // g/(R*·T) per km of altitude, to be multiplied by a molecular weight.
    let gr = 1000.0 * g / (R_STAR_J_KMOL_K * t);
    let mut out = [0.0; 7];
    out[0] = -gr
        * if regime.mixed {
            super::M0_KG_KMOL
        } else {
            MOL_WEIGHT[0]
        };

    let k = eddy(z_km);
    let n_heavy = n[0] + n[1] + n[2];
    let m_heavy = if regime.mixed {
        super::M0_KG_KMOL
    } else {
        (n[0] * MOL_WEIGHT[0] + n[1] * MOL_WEIGHT[1] + n[2] * MOL_WEIGHT[2]) / n_heavy
    };
    for s in 1..5 {
        let (n_b, m_mix) = if s <= 2 {
            let m = if regime.mixed {
                super::M0_KG_KMOL
            } else {
                MOL_WEIGHT[0]
            };
            (n[0], m)
        } else {
            (n_heavy, m_heavy)
        };
        let d = DIFF_A[s - 1] / n_b * (t / 273.15).powf(DIFF_B[s - 1]);
        let alpha = if s == 4 { ALPHA_HE } else { 0.0 };
        let f = gr * (d * MOL_WEIGHT[s] + k * m_mix) / (d + k) + d / (d + k) * alpha * dt / t;
        out[s] = -(f + flux_term(s - 1, z_km));
    }

    if regime.hydrogen {
        out[5] = gr * MOL_WEIGHT[5];
        if regime.hydrogen_flux {
            let d_h = hydrogen_diffusion(t, &n);
            out[6] = 1000.0 * PHI_H / d_h * (t / t500).powf(1.0 + ALPHA_H) * y[5].exp();
        }
    }
    out
}

/// Molecular-diffusion coefficient of H through the five other species, m²/s.
fn hydrogen_diffusion(t: f64, n: &[f64; 5]) -> f64 {
    DIFF_A[4] / n.iter().sum::<f64>() * (t / 273.15).powf(DIFF_B[4])
}

/// One classical Runge–Kutta step of length `h` km from `z_km`.
fn rk4_step(ell: &Ellipse, t500: f64, z_km: f64, h: f64, y: &State) -> State {
    let regime = Regime::at(z_km + 0.5 * h);
    let add = |a: &State, b: &State, c: f64| {
        let mut r = *a;
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri += c * bi;
        }
        r
    };
    let k1 = rates(ell, t500, z_km, y, regime);
    let k2 = rates(ell, t500, z_km + 0.5 * h, &add(y, &k1, 0.5 * h), regime);
    let k3 = rates(ell, t500, z_km + 0.5 * h, &add(y, &k2, 0.5 * h), regime);
    let k4 = rates(ell, t500, z_km + h, &add(y, &k3, h), regime);
    let mut out = *y;
    for i in 0..7 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// Number densities of N2, O, O2, Ar, He, H (1/m³) and their derivatives (1/m³ per km) at a node.
fn densities(
    ell: &Ellipse,
    t500: f64,
    h_ref: (f64, f64),
    z_km: f64,
    y: &State,
    regime: Regime,
) -> ([f64; 6], [f64; 6]) {
    let (t, dt) = temperature(ell, z_km);
    let r = rates(ell, t500, z_km, y, regime);
    let mut n = [0.0; 6];
    let mut dn = [0.0; 6];
    for s in 0..5 {
        n[s] = y[s].exp() / t;
        dn[s] = n[s] * (r[s] - dt / t);
    }
    if regime.hydrogen {
        // Eq. 39: n_H = [n_H(500) + e^(−τ500)·(G500 − G)]·(T500/T)^(1+α)·e^(τ500 − τ); above 500 km
        // the flux integral is frozen (dropped), as the standard does.
        let (tau500, g500) = h_ref;
        let (tau, g) = (y[5], if regime.hydrogen_flux { y[6] } else { g500 });
        let bracket = N_H_500_PER_M3 + (-tau500).exp() * (g500 - g);
        n[5] = bracket * (t500 / t).powf(1.0 + ALPHA_H) * (tau500 - tau).exp();
        let mut n5 = [0.0; 5];
        n5.copy_from_slice(&n[..5]);
        let flux = if regime.hydrogen_flux {
            1000.0 * PHI_H / hydrogen_diffusion(t, &n5)
        } else {
            0.0
        };
        dn[5] = -flux - n[5] * ((1.0 + ALPHA_H) * dt / t + r[5]);
    }
    (n, dn)
}

/// ln p, d ln p/dZ, ln ρ, d ln ρ/dZ at a node (slopes per m).
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    ln_p: f64,
    dln_p: f64,
    ln_rho: f64,
    dln_rho: f64,
}

fn node_from_densities(t: f64, dt_km: f64, n: &[f64; 6], dn_km: &[f64; 6]) -> Node {
    let n_tot: f64 = n.iter().sum();
    let dn_tot: f64 = dn_km.iter().sum();
    let mass: f64 = n.iter().zip(MOL_WEIGHT).map(|(a, m)| a * m).sum();
    let dmass: f64 = dn_km.iter().zip(MOL_WEIGHT).map(|(a, m)| a * m).sum();
    Node {
        ln_p: (n_tot * BOLTZMANN_J_K * t).ln(),
        dln_p: (dt_km / t + dn_tot / n_tot) / 1000.0,
        ln_rho: (mass / AVOGADRO_PER_KMOL).ln(),
        dln_rho: dmass / mass / 1000.0,
    }
}

/// The interpolation table and the constants used at run time.
struct UpperTables {
    ellipse: Ellipse,
    nodes: Vec<Node>,
    /// The upper formulation's own node at 86 km (before the seam substitution), for tests.
    #[cfg(test)]
    own_86: Node,
    /// Speed of sound at 86 km from the lower atmosphere, m/s, and T at 1000 km, K.
    a86: f64,
    t_top: f64,
    /// τ(500 km) and e^(−τ500)·G(500 km) (the standard's "tau integral" and "H integral").
    #[cfg(test)]
    tau500: f64,
    #[cfg(test)]
    h_integral: f64,
    /// Number densities at every node, 1/m³ (N2, O, O2, Ar, He, H), for tests.
    #[cfg(test)]
    n: Vec<[f64; 6]>,
}

impl UpperTables {
    fn new() -> Self {
        let ell = Ellipse::new();
        let (t500, _) = temperature(&ell, Z_H_REF_KM);
        let mut y: State = [0.0; 7];
        for s in 0..5 {
            y[s] = (N_86_PER_M3[s] * T7_K).ln();
        }
        let mut states = Vec::with_capacity(N_NODES);
        states.push(y);
        let h = NODE_STEP_KM / SUBSTEPS as f64;
        for k in 0..N_NODES - 1 {
            let z0 = Z_BOTTOM_KM + k as f64 * NODE_STEP_KM;
            for j in 0..SUBSTEPS {
                y = rk4_step(&ell, t500, z0 + j as f64 * h, h, &y);
            }
            states.push(y);
        }
        let i500 = ((Z_H_REF_KM - Z_BOTTOM_KM) / NODE_STEP_KM).round() as usize;
        let h_ref = (states[i500][5], states[i500][6]);

        let mut nodes = Vec::with_capacity(N_NODES);
        #[cfg(test)]
        let mut all_n = Vec::with_capacity(N_NODES);
        for (k, y) in states.iter().enumerate() {
            let z = Z_BOTTOM_KM + k as f64 * NODE_STEP_KM;
            let (t, dt) = temperature(&ell, z);
            let left = Regime::at(z - 0.5);
            let (_, mut dn) = densities(&ell, t500, h_ref, z, y, left);
            let (n_right, dn_right) = densities(&ell, t500, h_ref, z, y, Regime::at(z + 0.5));
            for (d, r) in dn.iter_mut().zip(dn_right) {
                *d = 0.5 * (*d + r);
            }
            if !left.hydrogen {
                // Hydrogen starts at this node: its slope is the one-sided one from above.
                dn[5] = dn_right[5];
            }
            // Values from the side at or above the node (hydrogen appears at 150 km).
            nodes.push(node_from_densities(t, dt, &n_right, &dn));
            #[cfg(test)]
            all_n.push(n_right);
        }

        #[cfg(test)]
        let own_86 = nodes[0];
        let low = super::lower::sample(super::Z86_M);
        nodes[0] = Node {
            ln_p: low.pressure_pa.ln(),
            dln_p: low.dpressure_dh / low.pressure_pa,
            ln_rho: low.density_kg_m3.ln(),
            dln_rho: low.ddensity_dh / low.density_kg_m3,
        };
        Self {
            ellipse: ell,
            nodes,
            #[cfg(test)]
            own_86,
            a86: low.speed_of_sound_m_s,
            t_top: temperature(&ell, Z_TOP_KM).0,
            #[cfg(test)]
            tau500: h_ref.0,
            #[cfg(test)]
            h_integral: (-h_ref.0).exp() * h_ref.1,
            #[cfg(test)]
            n: all_n,
        }
    }
}

fn tables() -> &'static UpperTables {
    static TABLES: OnceLock<UpperTables> = OnceLock::new();
    TABLES.get_or_init(UpperTables::new)
}

/// Builds the table if it has not been built yet (it is built lazily on first use otherwise).
pub(super) fn init() {
    let _ = tables();
}

/// The upper-atmosphere state at `z_m` in [86 km, 1000 km].
pub(super) fn sample(z_m: f64) -> AtmosphereSample {
    let tab = tables();
    let z_km = z_m / 1000.0;
    let x = (z_km - Z_BOTTOM_KM) / NODE_STEP_KM;
    let k = (x.floor().max(0.0) as usize).min(N_NODES - 2);
    let t = x - k as f64;
    let (a, b) = (&tab.nodes[k], &tab.nodes[k + 1]);
    let h_m = NODE_STEP_KM * 1000.0;
    let (ln_p, dln_p, d2ln_p) = hermite2(t, h_m, a.ln_p, a.dln_p, b.ln_p, b.dln_p);
    let (ln_rho, dln_rho, d2ln_rho) = hermite2(t, h_m, a.ln_rho, a.dln_rho, b.ln_rho, b.dln_rho);
    let (temp, dtemp_km) = temperature(&tab.ellipse, z_km);
    let p = ln_p.exp();
    let rho = ln_rho.exp();
    AtmosphereSample {
        altitude_m: z_m,
        temperature_k: temp,
        pressure_pa: p,
        density_kg_m3: rho,
        speed_of_sound_m_s: tab.a86,
        dtemperature_dh: dtemp_km / 1000.0,
        dpressure_dh: p * dln_p,
        ddensity_dh: rho * dln_rho,
        dspeed_of_sound_dh: 0.0,
        d2pressure_dh2: p * (dln_p * dln_p + d2ln_p),
        d2density_dh2: rho * (dln_rho * dln_rho + d2ln_rho),
        d2speed_of_sound_dh2: 0.0,
    }
}

/// Above 1000 km: p and ρ continue with the constant logarithmic slopes they have at 1000 km
/// (the local scale heights), T and a are held.
pub(super) fn extrapolate(z_m: f64) -> AtmosphereSample {
    let tab = tables();
    let top = tab.nodes[N_NODES - 1];
    let dz = z_m - Z_TOP_KM * 1000.0;
    let p = (top.ln_p + top.dln_p * dz).exp();
    let rho = (top.ln_rho + top.dln_rho * dz).exp();
    AtmosphereSample {
        altitude_m: z_m,
        temperature_k: tab.t_top,
        pressure_pa: p,
        density_kg_m3: rho,
        speed_of_sound_m_s: tab.a86,
        dtemperature_dh: 0.0,
        dpressure_dh: p * top.dln_p,
        ddensity_dh: rho * top.dln_rho,
        dspeed_of_sound_dh: 0.0,
        d2pressure_dh2: p * top.dln_p * top.dln_p,
        d2density_dh2: rho * top.dln_rho * top.dln_rho,
        d2speed_of_sound_dh2: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_constants_match_print() {
        let e = Ellipse::new();
        assert!((e.tc - 263.1905).abs() < 5e-5, "{}", e.tc);
        assert!((e.a_k + 76.3232).abs() < 5e-5, "{}", e.a_k);
        assert!((e.a_km.abs() - 19.9429).abs() < 5e-5, "{}", e.a_km);
    }

    #[test]
    fn temperature_is_c1_at_segment_joins() {
        let e = Ellipse::new();
        for z in [91.0, 110.0, 120.0] {
            let (t0, d0) = temperature(&e, z - 1e-9);
            let (t1, d1) = temperature(&e, z + 1e-9);
            assert!((t0 - t1).abs() < 1e-6, "T jump at {z}: {t0} {t1}");
            assert!((d0 - d1).abs() < 1e-5, "dT/dZ jump at {z}: {d0} {d1}");
        }
        assert!((temperature(&e, 500.0).0 - 999.2356).abs() < 1e-4);
    }

    #[test]
    fn upper_formulation_meets_lower_at_86_km() {
        let tab = tables();
        let low = tab.nodes[0];
        let own = tab.own_86;
        // Table 9 was derived at H = 84.852 km' exactly, 4.6 cm' below Z = 86 km: 1.1e-5 apart.
        assert!(
            (own.ln_p - low.ln_p).abs() < 2e-5,
            "{} {}",
            own.ln_p,
            low.ln_p
        );
        assert!((own.ln_rho - low.ln_rho).abs() < 2e-5);
        // Pressure slopes agree to the T_M/T ratio (4e-4); density slopes differ by the lapse.
        assert!((own.dln_p / low.dln_p - 1.0).abs() < 1e-3);
        assert!((own.dln_rho / low.dln_rho - 1.0).abs() < 0.1);
    }

    #[test]
    fn hydrogen_integrals_match_published_constants() {
        // The tau integral and H integral of S. Pietrobon's implementation of the same
        // equations (ussa1976.pas, PDAS): 0.40463343 and 9.8776951e10 m⁻³. Independent
        // Simpson quadrature of the tau integrand gives 0.40462507 (2e-5 below his value).
        let tab = tables();
        assert!(
            (tab.tau500 / 0.40463343 - 1.0).abs() < 5e-5,
            "{}",
            tab.tau500
        );
        assert!(
            (tab.h_integral / 9.8776951e10 - 1.0).abs() < 1e-3,
            "{}",
            tab.h_integral
        );
    }

    #[test]
    fn number_densities_match_table_viii_spot_values() {
        // n(H) at 500 km is the defining 8.0e10 m⁻³; n(N2) stays mixed to 100 km.
        let tab = tables();
        let n500 = tab.n[(500 - 86) as usize];
        assert!((n500[5] / 8.0e10 - 1.0).abs() < 1e-9);
        // Sum at 86 km is the lower atmosphere's N = p/(kT).
        let n86: f64 = tab.n[0].iter().sum();
        assert!((n86 / 1.447265e20 - 1.0).abs() < 1e-5, "{n86}");
    }

    #[test]
    fn integration_is_converged() {
        // Halving the step changes ln p and ln ρ by far less than the tables' digits.
        let ell = Ellipse::new();
        let (t500, _) = temperature(&ell, Z_H_REF_KM);
        let mut coarse: State = [0.0; 7];
        for s in 0..5 {
            coarse[s] = (N_86_PER_M3[s] * T7_K).ln();
        }
        let mut fine = coarse;
        let mut z = Z_BOTTOM_KM;
        while z < 200.0 - 1e-9 {
            coarse = rk4_step(&ell, t500, z, 0.1, &coarse);
            fine = rk4_step(&ell, t500, z, 0.05, &fine);
            fine = rk4_step(&ell, t500, z + 0.05, 0.05, &fine);
            z += 0.1;
        }
        for s in 0..5 {
            assert!((coarse[s] - fine[s]).abs() < 1e-7, "species {s}");
        }
    }
}
