//! Validation of the interior-point NLP solver ([`mecomap::nlp::IpmSolver`], selected by
//! `SqpSettings::method = NlpMethod::InteriorPoint`) through `ocp::solve` on the optimal
//! control examples with independent references, with the tolerances of the SQP validation
//! in tests/val_ocp.rs:
//! - the 1-D fuel-optimal vertical landing (Meditch 1964: free fall, then full thrust), the
//!   reference computed here by accurate shooting on the ignition altitude: final mass within
//!   0.01 kg, ignition altitude within 0.5 m;
//! - the vertical landing with a leading burn of free duration that the optimum removes;
//! - the brachistochrone (analytic cycloid): time within 1e-6 s.

use crate::fixtures::ocp_examples::{brachistochrone, VerticalLanding};
use mecomap::nlp::{NlpMethod, SqpSettings, Status};
use mecomap::ocp::{self};

/// The interior-point method with its scaled KKT tolerance at 1e-8. At the default 1e-6 the
/// solve stops earlier (the s_d scaling lets the unscaled dual residual reach ~1e-4) with the
/// weakly determined first burn control at 0.98 instead of 1, which moves the ignition
/// altitude by ~0.8 m (beyond the 0.5 m of the check) for a final-mass change of 2e-4 kg.
fn settings() -> SqpSettings {
    SqpSettings {
        method: NlpMethod::InteriorPoint,
        max_iterations: 500,
        tol_optimality: 1e-8,
        ..SqpSettings::default()
    }
}

/// The shooting reference of the Meditch landing (shared with `val_ocp`).
use super::val_ocp::meditch_reference;

/// Two-phase vertical landing (10 segments per phase), touchdown at −2 and 0 m/s: optimal,
/// final mass within 0.01 kg and ignition altitude within 0.5 m of the shooting reference,
/// touchdown state within 1e-6.
#[test]
fn val_ipm_vertical_landing_meditch() {
    for vf in [-2.0, 0.0] {
        let vl = VerticalLanding {
            touchdown_velocity_m_s: vf,
            ..Default::default()
        };
        let (h_ign, mf_ref) = meditch_reference(&vl, vl.mass_kg);
        let (problem, guess) = vl.two_phase(10);
        let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
        let mf = sol.phases[1].final_state()[2];
        let h_i = sol.phases[1].states[0][0];
        eprintln!(
            "ipm vf={vf}: {} mf={mf:.6} ref={mf_ref:.6} h_ign={h_i:.3} ref={h_ign:.3} it={} time={:.3}s",
            sol.status, sol.iterations, sol.stats.time_total_s
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!((mf - mf_ref).abs() < 0.01, "final mass {mf} vs {mf_ref}");
        assert!(
            (h_i - h_ign).abs() < 0.5,
            "ignition altitude {h_i} vs {h_ign}"
        );
        let xf = sol.phases[1].final_state();
        assert!(xf[0].abs() < 1e-6 && (xf[1] - vf).abs() < 1e-6);
    }
}

/// A leading burn of free duration (≥ 0) that the optimum removes: the phase vanishes
/// (duration < 1e-3 s), the solve is optimal and the final mass matches the two-phase
/// reference within 0.01 kg.
#[test]
fn val_ipm_vanishing_phase() {
    let vl = VerticalLanding::default();
    let (_, mf_ref) = meditch_reference(&vl, vl.mass_kg);
    let (problem, guess) = vl.three_phase(10);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    let mf = sol.phases[2].final_state()[2];
    eprintln!(
        "ipm vanishing: {} mf={mf:.6} ref={mf_ref:.6} T1={:.2e} it={}",
        sol.status, sol.phases[0].duration, sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!(sol.phases[0].duration < 1e-3);
    assert!((mf - mf_ref).abs() < 0.01);
}

/// Cycloid through the origin and (xf, yf) (y downward): x = R(φ − sin φ), y = R(1 − cos φ),
/// t = φ √(R/g). Returns the time.
fn cycloid_time(xf: f64, yf: f64, g: f64) -> f64 {
    let ratio = |p: f64| (p - p.sin()) / (1.0 - p.cos()) - xf / yf;
    let (mut lo, mut hi) = (1e-6, 2.0 * std::f64::consts::PI - 1e-6);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let phi = 0.5 * (lo + hi);
    let r = yf / (1.0 - phi.cos());
    phi * (r / g).sqrt()
}

/// Brachistochrone to (2, 1) m with 20 segments: optimal, time within 1e-6 s of the
/// cycloid's.
#[test]
fn val_ipm_brachistochrone() {
    let tref = cycloid_time(2.0, 1.0, 9.81);
    let (problem, guess) = brachistochrone(2.0, 1.0, 9.81, 20);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    let t = sol.phases[0].duration;
    eprintln!(
        "ipm brachistochrone: {} T={t:.9} ref={tref:.9} it={}",
        sol.status, sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!((t - tref).abs() < 1e-6);
}
