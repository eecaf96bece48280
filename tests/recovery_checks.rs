//! Checks of the DRL optimum that need several full solves (`--ignored`; minutes in release:
//! `cargo test --release --test suite recovery_checks -- --ignored --nocapture`).
//!
//! * Five perturbed first guesses of the nominal case (guidance-law parameters moved) agree on
//!   the landing mass within 0.1 kg (issue #5).
//! * Doubling the segments per phase (12 → 24) changes it by less than 0.5 kg (issue #5).
//! * The problem is symmetric about the polar axis: shifting the MECO longitude by 40° leaves
//!   the landing mass unchanged (0.05 kg: solver tolerance) and shifts the landing longitude
//!   by 40° (1e-4°).
//! * The feasibility margin is continuous along a line of MECO speeds crossing the
//!   propellant-budget boundary (dry mass raised to 1620 kg), negative with a computed minimum
//!   MECO mass beyond it (issue #5).

use std::sync::Arc;

use mecomap::config::{Config, Strategy};
use mecomap::meco::MecoInputs;
use mecomap::recovery::drl::solve_drl_with;
use mecomap::recovery::DrlOptions;

fn nominal() -> (Config, MecoInputs) {
    let cfg = Config::default();
    let inputs = MecoInputs::nominal(&cfg, Strategy::Drl);
    (cfg, inputs)
}

#[test]
#[ignore = "expensive: six DRL solves"]
fn drl_perturbed_guesses_agree() {
    let (cfg, inputs) = nominal();
    let dynm = Arc::new(mecomap::aero::dynamics_for(&cfg).unwrap());
    let base = DrlOptions::from_config(&cfg);
    let mut masses = Vec::new();
    for (h_km, kappa) in [
        (60.0, 0.8),
        (50.0, 0.8),
        (70.0, 0.8),
        (60.0, 0.65),
        (55.0, 0.9),
        (65.0, 0.7),
    ] {
        let mut o = base.clone();
        o.guidance.entry_burn_start_altitude_m = h_km * 1000.0;
        o.guidance.landing_thrust_fraction = kappa;
        let s = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
        println!(
            "guess h_eb {h_km} km, κ {kappa}: {:?} feasible {} m_f {:.3} kg ({} it, {:.1} s)",
            s.status, s.feasible, s.landing_mass_kg, s.iterations, s.time_s
        );
        assert!(s.feasible, "{}", s.message);
        masses.push(s.landing_mass_kg);
    }
    let spread = masses.iter().cloned().fold(f64::MIN, f64::max)
        - masses.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 0.1, "landing masses {masses:?} spread {spread} kg");
}

#[test]
#[ignore = "expensive: two DRL solves, one with 24 segments per phase"]
fn drl_segment_doubling_changes_little() {
    let (cfg, inputs) = nominal();
    let dynm = Arc::new(mecomap::aero::dynamics_for(&cfg).unwrap());
    let mut o = DrlOptions::from_config(&cfg);
    let a = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
    o.segments_per_phase *= 2;
    o.sqp.max_iterations *= 2;
    let b = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
    println!(
        "12 segments: {:.3} kg; 24 segments: {:.3} kg",
        a.landing_mass_kg, b.landing_mass_kg
    );
    assert!(a.feasible && b.feasible);
    assert!((a.landing_mass_kg - b.landing_mass_kg).abs() < 0.5);
}

#[test]
#[ignore = "expensive: two DRL solves"]
fn drl_is_invariant_under_a_longitude_shift() {
    let (cfg, inputs) = nominal();
    let mut shifted = cfg.clone();
    shifted.meco.drl.longitude_deg += 40.0;
    let a = mecomap::recovery::solve_drl(&cfg, &inputs).unwrap();
    let b = mecomap::recovery::solve_drl(&shifted, &inputs).unwrap();
    println!(
        "m_f {:.4} vs {:.4} kg; landing longitude {:.5} vs {:.5}",
        a.landing_mass_kg, b.landing_mass_kg, a.touchdown.longitude_deg, b.touchdown.longitude_deg
    );
    assert!(a.feasible && b.feasible);
    assert!((a.landing_mass_kg - b.landing_mass_kg).abs() < 0.05);
    assert!((b.touchdown.longitude_deg - a.touchdown.longitude_deg - 40.0).abs() < 1e-4);
    assert!((b.touchdown.latitude_deg - a.touchdown.latitude_deg).abs() < 1e-4);
}

/// The feasibility margin across the propellant-budget boundary (issue #5, SPEC §3): with the
/// dry mass raised to 1620 kg the DRL nominal line of MECO speeds 1800…2000 m/s crosses the
/// boundary. Feasible points have margin m_f − m_dry ≥ 0, infeasible ones the computed
/// shortfall 2000 kg − m₀,min < 0 (status optimal, `min_meco_mass_kg` finite). The margin
/// is continuous: monotone in the speed (more speed, more propellant) and no step between
/// neighbours larger than twice the median step (a jump at the boundary would break it).
#[test]
#[ignore = "expensive: five DRL solves and their margin problems"]
fn drl_margin_is_continuous_across_the_budget_boundary() {
    let (mut cfg, _) = nominal();
    cfg.vehicle.dry_mass_kg = 1620.0;
    let dynm = Arc::new(mecomap::aero::dynamics_for(&cfg).unwrap());
    let o = DrlOptions::from_config(&cfg);
    let mut margins = Vec::new();
    for v in [1800.0, 1850.0, 1900.0, 1950.0, 2000.0] {
        let mut inputs = MecoInputs::nominal(&cfg, Strategy::Drl);
        inputs.velocity_m_s = v;
        let s = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
        println!(
            "V {v}: {} feasible {} margin {:.2} kg (m_f {:.2}, m0,min {:.2}) {}",
            s.status, s.feasible, s.margin_kg, s.landing_mass_kg, s.min_meco_mass_kg, s.message
        );
        assert_eq!(
            s.status,
            mecomap::nlp::Status::Optimal,
            "V {v}: {}",
            s.message
        );
        if !s.feasible {
            assert!(s.min_meco_mass_kg.is_finite() && s.margin_kg < 0.0, "V {v}");
        }
        margins.push(s.margin_kg);
    }
    assert!(
        margins[0] > 0.0 && margins[4] < 0.0,
        "the line crosses the boundary: {margins:?}"
    );
    let steps: Vec<f64> = margins.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(steps.iter().all(|d| *d < 0.0), "monotone: {margins:?}");
    let mut sorted: Vec<f64> = steps.iter().map(|d| d.abs()).collect();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let median = 0.5 * (sorted[1] + sorted[2]);
    assert!(
        steps.iter().all(|d| d.abs() <= 2.0 * median),
        "no jump: steps {steps:?}"
    );
}
