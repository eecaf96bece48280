//! The dynamics plus Dormand–Prince against closed forms: with aerodynamics and rotation off,
//! an unpowered descent is a Kepler conic.

use mecomap::config::Config;
use mecomap::dynamics::RecoveryDynamics;
use mecomap::propagate::{propagate_unpowered, Attitude};

fn norm(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Time of flight from r0 to the first descent through radius `r_imp` on the Kepler ellipse
/// (Kepler's equation M = E − e sin E; Vallado, Fundamentals of Astrodynamics, §2.2).
fn kepler_time_to_radius(mu: f64, r0: [f64; 3], v0: [f64; 3], r_imp: f64) -> (f64, f64) {
    let r = norm(&r0);
    let v2 = v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2];
    let a = 1.0 / (2.0 / r - v2 / mu);
    let h = norm(&cross(&r0, &v0));
    let p = h * h / mu;
    let e = (1.0 - p / a).sqrt();
    let rdotv = r0[0] * v0[0] + r0[1] * v0[1] + r0[2] * v0[2];
    let nu0 = ((p / r - 1.0) / e).clamp(-1.0, 1.0).acos() * rdotv.signum();
    let nu1 = -((p / r_imp - 1.0) / e).clamp(-1.0, 1.0).acos();
    let ecc = |nu: f64| 2.0 * (((1.0 - e) / (1.0 + e)).sqrt() * (nu / 2.0).tan()).atan();
    let mean = |nu: f64| {
        let big_e = ecc(nu);
        big_e - e * big_e.sin()
    };
    let n = (mu / (a * a * a)).sqrt();
    let mut dm = mean(nu1) - mean(nu0);
    if dm < 0.0 {
        dm += 2.0 * std::f64::consts::PI;
    }
    // Impact speed from vis-viva.
    let v_imp = (mu * (2.0 / r_imp - 1.0 / a)).sqrt();
    (dm / n, v_imp)
}

/// Drag-free, non-rotating ballistic arc from the DRL nominal MECO (1900 m/s, 50°, 85 km):
/// time of flight and impact speed against Kepler's equation and vis-viva, 1e-7 relative
/// (integrator tolerance rtol 1e-10; the event is located to 1e-10 s).
#[test]
fn val_drag_free_ballistic_arc_is_a_kepler_conic() {
    let mut cfg = Config::default();
    cfg.vehicle.aero.enabled = false;
    cfg.environment.rotation = false;
    let dynm = RecoveryDynamics::new(&cfg, None);
    let inputs = mecomap::meco::MecoInputs::nominal(&cfg, mecomap::config::Strategy::Drl);
    let (r0, v0) = inputs.ecef(&cfg, &dynm.earth).unwrap();
    let p = propagate_unpowered(&dynm, r0, v0, 2000.0, Attitude::Ballistic, 3600.0, 5.0).unwrap();
    assert!(p.reached_ground(), "{:?}", p.status);
    let (tof, v_imp) = kepler_time_to_radius(3.986e14, r0, v0, 6_378_000.0);
    assert!(
        (p.time_of_flight_s - tof).abs() < 1e-7 * tof,
        "TOF {} vs Kepler {tof}",
        p.time_of_flight_s
    );
    assert!(
        (p.impact.speed_m_s - v_imp).abs() < 1e-7 * v_imp,
        "impact speed {} vs vis-viva {v_imp}",
        p.impact.speed_m_s
    );
    assert!(p.impact.position.altitude_m.abs() < 1e-3);
}

/// With the atmosphere and the trimmed aerodynamics on, the base-first unbraked entry from the DRL nominal MECO is slowed
/// hard: it reaches the ground far slower than in vacuum and its peak loads exceed the paper's
/// limits — the reason an entry burn exists.
#[test]
fn unbraked_entry_breaks_the_load_limits() {
    let cfg = Config::default();
    let dynm = mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap();
    let inputs = mecomap::meco::MecoInputs::nominal(&cfg, mecomap::config::Strategy::Drl);
    let (r0, v0) = inputs.ecef(&cfg, &dynm.earth).unwrap();
    let p = propagate_unpowered(&dynm, r0, v0, 2000.0, Attitude::Ballistic, 3600.0, 1.0).unwrap();
    assert!(p.reached_ground());
    assert!(p.impact.speed_m_s < 400.0, "{}", p.impact.speed_m_s);
    assert!(p.max_heat_flux.0 > cfg.constraints.max_heat_flux_w_m2);
    assert!(p.max_axial_load.0 > cfg.constraints.max_axial_load_g);
}
