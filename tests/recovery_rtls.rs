//! The nominal return-to-launch-site case (seed 001 Tables 2–3: 1700 m/s, FPA 70°, 35 km
//! downrange to the pad, MECO at 85 km) solved end to end: optimal, feasible, on the ground
//! within 0.1 m and on the pad within 1 m (SPEC §3 tolerances), every load limit met on the
//! re-propagated trajectory within 0.1 % (SPEC §3) and α inside the trim corridor within 0.1°
//! (issue #18), with a boost-back that reverses
//! the horizontal velocity, and a physically sensible landing mass (between the dry mass
//! 950 kg and the MECO mass 2000 kg; RTLS costs more propellant than DRL, seed 001 Fig. 10).

use mecomap::config::{Config, Strategy};
use mecomap::earth::geodesy::Enu;
use mecomap::meco::MecoInputs;
use mecomap::nlp::Status;
use mecomap::recovery::{solve_recovery, solve_rtls};

fn nominal() -> MecoInputs {
    MecoInputs {
        strategy: Strategy::Rtls,
        velocity_m_s: 1700.0,
        fpa_deg: 70.0,
        third: 35.0,
    }
}

/// In the default suite (one NLP from the guidance law and the refinement passes: about 15 s in
/// release). The landing mass is the one of `results/paper/nominal.json` within 0.5 kg.
#[test]
fn nominal_rtls_solves_to_a_feasible_optimum_on_the_pad() {
    let cfg = Config::default();
    let inputs = nominal();
    let sol = solve_rtls(&cfg, &inputs).expect("valid input");
    eprintln!(
        "RTLS nominal: {} ({:?}), m_f = {:.2} kg, propellant {:.2} kg, boost-back Δv {:.1} m/s, \
         iterations {}, {:.2} s, durations {:?}, peaks {:?}, boost-back peaks {:?}, \
         touchdown {:?}, attempts {:#?}",
        sol.status,
        sol.structure,
        sol.landing_mass_kg,
        sol.propellant_kg,
        sol.boostback_dv_m_s,
        sol.iterations,
        sol.time_s,
        sol.phase_durations_s,
        sol.peak_loads,
        sol.peak_loads_ballistic,
        sol.touchdown,
        sol.attempts
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!(sol.feasible);
    // no entry burn: the burn's phase vanishes (a 1 s burn would cost about 6 kg)
    assert_eq!(
        sol.flown_structure(),
        Some(mecomap::recovery::Structure::WithoutEntryBurn)
    );
    let want = super::recovery_drl::paper_nominal_landing_mass_kg(Strategy::Rtls);
    assert!(
        (sol.landing_mass_kg - want).abs() <= 0.5,
        "RTLS nominal {:.3} kg against {want:.3} kg in results/paper/nominal.json",
        sol.landing_mass_kg
    );
    let c = &cfg.constraints;
    assert!(
        (sol.touchdown.altitude_m - cfg.landing.pad_altitude_m).abs() <= 0.1,
        "{}",
        sol.touchdown.altitude_m
    );
    assert!(
        sol.touchdown.distance_from_pad_m < 1.0,
        "pad miss {} m",
        sol.touchdown.distance_from_pad_m
    );
    assert!(sol.touchdown.velocity_error_m_s <= 0.01);
    assert!(sol.max_path_violation_fraction <= 1e-3);
    assert!(sol.peak_loads.dynamic_pressure_pa <= c.max_dynamic_pressure_pa * 1.001);
    assert!(sol.peak_loads.heat_flux_w_m2 <= c.max_heat_flux_w_m2 * 1.001);
    assert!(sol.peak_loads.axial_load_g <= c.max_axial_load_g * 1.001);
    assert!(sol.peak_loads.aoa_deg <= c.max_aoa_rtls_deg * 1.001);
    assert!(sol.min_altitude_m >= -0.1);
    super::recovery_drl::assert_loads_hold_when_repropagated(&sol);
    // the FQA's trim corridor (SPEC §3, issue #18): on the re-propagated trajectory α stays
    // within 0.1° of α_max(M) in the aerodynamic coast, and the optimum rides the edge (it
    // flies the 14.9° α limit without the corridor, 1.3–2.4° outside)
    let ver = mecomap::verify::verify_solution(
        &sol.phases,
        sol.solution.as_ref().expect("a solution"),
        &Default::default(),
    )
    .expect("verification");
    let excess = ver.peaks_constrained.trim_corridor_excess_deg.value;
    assert!(
        excess <= 0.1 && excess > -0.3,
        "α − α_max(M) peaks at {excess:+.3}° on the re-propagated trajectory"
    );
    assert!(
        sol.landing_mass_kg > 950.0 && sol.landing_mass_kg < 2000.0,
        "{}",
        sol.landing_mass_kg
    );
    // the boost-back reverses the horizontal velocity along the MECO heading
    let ocp = sol.solution.as_ref().expect("a solution");
    let bb = &ocp.phases[0];
    assert_eq!(bb.name, "boost-back burn");
    let x0 = &bb.states[0];
    let xf = bb.final_state();
    let r0 = (x0[0] * x0[0] + x0[1] * x0[1]).sqrt();
    let lat = x0[2].atan2(r0).to_degrees();
    let lon = x0[1].atan2(x0[0]).to_degrees();
    let enu = Enu::at(lat, lon);
    let v0 = enu.components(&[x0[3], x0[4], x0[5]]);
    let v1 = enu.components(&[xf[3], xf[4], xf[5]]);
    let hn = v0[0].hypot(v0[1]);
    let along = |v: &[f64; 3]| (v[0] * v0[0] + v[1] * v0[1]) / hn;
    eprintln!(
        "horizontal velocity along the MECO heading: {:.1} → {:.1} m/s",
        along(&v0),
        along(&v1)
    );
    assert!(along(&v0) > 0.0 && along(&v1) < 0.0);
    // the thrust provides the reversal but for the Coriolis acceleration of the fast climb
    // (2 ω_E |v| ≈ 0.25 m/s² westward, a few m/s over the burn): Δv at least the reversal
    // within 5 %; and mostly along the track: the rest of the burn's Δv reshapes the vertical
    // velocity of the climb (measured on the optimum inside the trim corridor: Δv 749.1 m/s for
    // a 648.6 m/s reversal, +15.5 %), bounded here by
    // +25 %
    let reversal = along(&v0) - along(&v1);
    assert!(
        sol.boostback_dv_m_s > 0.95 * reversal && sol.boostback_dv_m_s < 1.25 * reversal,
        "Δv {} m/s, reversal {reversal} m/s",
        sol.boostback_dv_m_s
    );
}

/// Malformed input is an error, not a panic, through both entry points.
#[test]
fn invalid_rtls_inputs_are_errors() {
    let cfg = Config::default();
    let mut bad = nominal();
    bad.velocity_m_s = f64::NAN;
    assert!(solve_rtls(&cfg, &bad).is_err());
    assert!(solve_recovery(&cfg, &bad).is_err());
    let mut bad = nominal();
    bad.third = 0.0;
    assert!(solve_rtls(&cfg, &bad).is_err());
    let drl = MecoInputs {
        strategy: Strategy::Drl,
        ..nominal()
    };
    assert!(solve_rtls(&cfg, &drl).is_err());
}
