//! The dynamics' exact Jacobians against central finite differences: random states, controls
//! and altitudes 0–120 km, burning and coasting, including α = 0 exactly (u = −v̂), with a
//! synthetic smooth lifting aerodynamic model and with the J2–J4 Earth; and their exact
//! second derivatives (second-order dual numbers) against central differences of the exact
//! Jacobians.

use std::sync::Arc;

use mecomap::aero::{AeroCoefficients, AeroModel};
use mecomap::autodiff::Dual2;
use mecomap::config::{Config, GravityKind};
use mecomap::dynamics::{RecoveryDynamics, NX};
use mecomap::earth::geodesy::GeoPoint;
use proptest::prelude::*;

/// A smooth synthetic lifting model: C_D = 1.2 + 0.3 tanh(M − 1) + 0.4 (1 − c),
/// C_L/sin α = −0.8 + 0.1 M + 0.5 (1 − c)² (c = cos α).
struct Synthetic;
impl AeroModel for Synthetic {
    fn coefficients(&self, m: f64, c: f64) -> AeroCoefficients {
        let t = (m - 1.0).tanh();
        AeroCoefficients {
            cd: 1.2 + 0.3 * t + 0.4 * (1.0 - c),
            dcd_dmach: 0.3 * (1.0 - t * t),
            dcd_dcos: -0.4,
            cl_over_sin: -0.8 + 0.1 * m + 0.5 * (1.0 - c).powi(2),
            dcl_over_sin_dmach: 0.1,
            dcl_over_sin_dcos: -(1.0 - c),
            d2cd: [-0.6 * t * (1.0 - t * t), 0.0, 0.0],
            d2cl_over_sin: [0.0, 0.0, 1.0],
        }
    }
}

fn trimmed_dynamics() -> RecoveryDynamics {
    mecomap::dynamics::RecoveryDynamics::from_config(&Config::default())
        .expect("built-in trimmed aerodynamics")
}

fn dynamics(j2j4: bool) -> RecoveryDynamics {
    let mut cfg = Config::default();
    if j2j4 {
        cfg.environment.gravity = GravityKind::J2j4;
    }
    RecoveryDynamics::new(&cfg, Some(Arc::new(Synthetic)))
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

#[allow(clippy::too_many_arguments)]
fn check(
    dynm: &RecoveryDynamics,
    lat: f64,
    lon: f64,
    h: f64,
    vdir: [f64; 3],
    speed: f64,
    mass: f64,
    udir: Option<[f64; 3]>,
    tau: f64,
    burning: bool,
) -> Result<(), TestCaseError> {
    let r = dynm.earth.geodesy.to_ecef(&GeoPoint {
        latitude_deg: lat,
        longitude_deg: lon,
        altitude_m: h,
    });
    let vhat = unit(vdir);
    let x: [f64; NX] = [
        r[0],
        r[1],
        r[2],
        vhat[0] * speed,
        vhat[1] * speed,
        vhat[2] * speed,
        mass,
    ];
    let u = udir.map(unit).unwrap_or([-vhat[0], -vhat[1], -vhat[2]]);
    let lin = dynm.jacobian(&x, &u, tau, burning);
    let z0: Vec<f64> = x.iter().chain(u.iter()).copied().chain([tau]).collect();
    // position steps of 0.1 m: ẋ's terms (thrust, gravity, drag, ~100 m/s²) cancel to much less
    // at some states, so a 1 mm step drowns in their rounding (4e-5 relative on ∂v̇/∂r at
    // 20 km, Mach 5.3, while 0.1 m agrees with the exact value to 2e-9); the truncation error
    // over a density scale height of 7 km is 2e-10
    let steps: Vec<f64> = (0..11)
        .map(|j| match j {
            0..=2 => 1e-1,
            3..=5 => 1e-5 * speed.max(1.0),
            6 => 1e-4,
            _ => 1e-6,
        })
        .collect();
    let eval = |z: &[f64]| -> ([f64; NX], [f64; 4]) {
        let xs: [f64; NX] = z[..7].try_into().unwrap();
        let us: [f64; 3] = z[7..10].try_into().unwrap();
        let (f, s) = dynm.evaluate(&xs, &us, z[10], burning);
        (
            f,
            [
                s.dynamic_pressure_pa,
                s.heat_flux_w_m2,
                s.axial_load_g,
                s.cos_alpha,
            ],
        )
    };
    for j in 0..11 {
        let mut zp = z0.clone();
        let mut zm = z0.clone();
        zp[j] += steps[j];
        zm[j] -= steps[j];
        let (fp, lp) = eval(&zp);
        let (fm, lm) = eval(&zm);
        for i in 0..NX {
            let fd = (fp[i] - fm[i]) / (2.0 * steps[j]);
            let ad = lin.jac[i][j];
            let scale = ad.abs().max(fd.abs()).max(1e-6);
            // Central differences carry a rounding error of about ε·|f|/h on top of the
            // O(h²) truncation: allow both.
            let noise = 1e3 * f64::EPSILON * (fp[i].abs() + fm[i].abs() + 1.0) / steps[j];
            prop_assert!(
                (fd - ad).abs() <= 2e-5 * scale + noise,
                "d f{i}/d z{j}: exact {ad:e}, FD {fd:e} (h={h}, V={speed}, burning={burning})"
            );
        }
        for k in 0..4 {
            let fd = (lp[k] - lm[k]) / (2.0 * steps[j]);
            let ad = lin.loads_jac[k][j];
            let scale = ad.abs().max(fd.abs()).max(1e-8);
            let noise = 1e3 * f64::EPSILON * (lp[k].abs() + lm[k].abs() + 1.0) / steps[j];
            prop_assert!(
                (fd - ad).abs() <= 2e-5 * scale + noise,
                "d load{k}/d z{j}: exact {ad:e}, FD {fd:e} (h={h}, V={speed})"
            );
        }
    }
    Ok(())
}

/// The state of `check` at a random condition: (x, u).
fn condition(
    dynm: &RecoveryDynamics,
    (lat, lon, h): (f64, f64, f64),
    vdir: [f64; 3],
    speed: f64,
    mass: f64,
    udir: [f64; 3],
) -> ([f64; NX], [f64; 3]) {
    let r = dynm.earth.geodesy.to_ecef(&GeoPoint {
        latitude_deg: lat,
        longitude_deg: lon,
        altitude_m: h,
    });
    let v = unit(vdir);
    let x = [
        r[0],
        r[1],
        r[2],
        v[0] * speed,
        v[1] * speed,
        v[2] * speed,
        mass,
    ];
    (x, unit(udir))
}

/// ∂²ẋ_i/∂z_j∂z_k and the loads' second derivatives (z = [x, u, τ]) from one evaluation with
/// `Dual2<11, 66>`, against central differences of the exact Jacobian: steps 0.1 m, 1e-5 V,
/// 1e-4 kg, 1e-6 for u and τ; tolerance 1e-4 relative to the larger of the two plus the
/// differences' rounding (ε·|J|/h).
fn check_hessian(
    dynm: &RecoveryDynamics,
    x: &[f64; NX],
    u: &[f64; 3],
    tau: f64,
    burning: bool,
) -> Result<(), TestCaseError> {
    type D2 = Dual2<11, 66>;
    let xd: [D2; NX] = std::array::from_fn(|i| D2::variable(x[i], i));
    let ud: [D2; 3] = std::array::from_fn(|i| D2::variable(u[i], 7 + i));
    let (f, s) = dynm.evaluate(&xd, &ud, D2::variable(tau, 10), burning);
    let loads = [
        s.dynamic_pressure_pa,
        s.heat_flux_w_m2,
        s.axial_load_g,
        s.cos_alpha,
    ];
    let speed = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
    let z0: Vec<f64> = x.iter().chain(u.iter()).copied().chain([tau]).collect();
    let lin_at = |z: &[f64]| {
        let xs: [f64; NX] = z[..7].try_into().unwrap();
        let us: [f64; 3] = z[7..10].try_into().unwrap();
        dynm.jacobian(&xs, &us, z[10], burning)
    };
    for k in 0..11 {
        let h = match k {
            0..=2 => 1e-1,
            3..=5 => 1e-5 * speed.max(1.0),
            6 => 1e-4,
            _ => 1e-6,
        };
        let (mut zp, mut zm) = (z0.clone(), z0.clone());
        zp[k] += h;
        zm[k] -= h;
        let (lp, lm) = (lin_at(&zp), lin_at(&zm));
        let rows = (0..NX)
            .map(|i| (f[i], lp.jac[i], lm.jac[i], format!("f{i}")))
            .chain((0..4).map(|i| {
                (
                    loads[i],
                    lp.loads_jac[i],
                    lm.loads_jac[i],
                    format!("load{i}"),
                )
            }));
        for (d2, jp, jm, name) in rows {
            for j in 0..11 {
                let fd = (jp[j] - jm[j]) / (2.0 * h);
                let ad = d2.second(j, k);
                let noise = 1e3 * f64::EPSILON * (jp[j].abs() + jm[j].abs() + 1e-12) / h;
                prop_assert!(
                    (fd - ad).abs() <= 1e-4 * ad.abs().max(fd.abs()) + noise,
                    "d²{name}/dz{j}dz{k}: exact {ad:e}, differences {fd:e} (V={speed}, burning={burning})"
                );
            }
        }
    }
    Ok(())
}

fn dir() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0f64..1.0).prop_filter("non-zero", |a| {
        a[0] * a[0] + a[1] * a[1] + a[2] * a[2] > 0.05
    })
}

proptest! {
    // a fixed seed: the same 96 cases on every run (the regressions file first), so that
    // a failure reproduces; change the seed to explore other cases
    #![proptest_config(ProptestConfig {
        cases: 96,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d65_636f),
        ..ProptestConfig::default()
    })]

    #[test]
    fn jacobian_matches_finite_differences(
        lat in -60.0f64..60.0, lon in -180.0f64..180.0, h in 0.0f64..120e3,
        vdir in dir(), speed in 2.0f64..2500.0, mass in 950.0f64..2000.0,
        udir in dir(), tau in 0.49f64..1.0, burning in any::<bool>(), j2j4 in any::<bool>(),
    ) {
        check(&dynamics(j2j4), lat, lon, h, vdir, speed, mass, Some(udir), tau, burning)?;
    }

    #[test]
    fn val_second_derivatives_match_differences_of_the_jacobian(
        lat in -60.0f64..60.0, lon in -180.0f64..180.0, h in 0.0f64..120e3,
        vdir in dir(), speed in 2.0f64..2500.0, mass in 950.0f64..2000.0,
        udir in dir(), tau in 0.49f64..1.0, burning in any::<bool>(), j2j4 in any::<bool>(),
    ) {
        let d = dynamics(j2j4);
        let (x, u) = condition(&d, (lat, lon, h), vdir, speed, mass, udir);
        check_hessian(&d, &x, &u, tau, burning)?;
    }

    #[test]
    fn jacobian_at_zero_angle_of_attack(
        lat in -60.0f64..60.0, lon in -180.0f64..180.0, h in 0.0f64..120e3,
        vdir in dir(), speed in 2.0f64..2500.0, mass in 950.0f64..2000.0,
        tau in 0.49f64..1.0, burning in any::<bool>(),
    ) {
        check(&dynamics(false), lat, lon, h, vdir, speed, mass, None, tau, burning)?;
    }

    #[test]
    fn jacobian_with_the_trimmed_database(
        lat in -60.0f64..60.0, lon in -180.0f64..180.0, h in 0.0f64..120e3,
        vdir in dir(), speed in 2.0f64..2500.0, mass in 950.0f64..2000.0,
        aoa_deg in 0.5f64..14.0, tau in 0.49f64..1.0, burning in any::<bool>(),
    ) {
        // u at a given angle of attack from the base-first direction, away from the table's
        // cell boundaries in α only by chance (the interpolant is C¹, so FD still agree).
        let d = trimmed_dynamics();
        let v = unit(vdir);
        let w = unit([v[1] - v[2], v[2] - v[0], v[0] - v[1]]);
        let (s, c) = aoa_deg.to_radians().sin_cos();
        let u = [-c * v[0] + s * w[0], -c * v[1] + s * w[1], -c * v[2] + s * w[2]];
        check(&d, lat, lon, h, vdir, speed, mass, Some(u), tau, burning)?;
    }
}
