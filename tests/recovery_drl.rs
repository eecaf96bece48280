//! The nominal downrange-landing case (seed 001 Tables 2–3: 1900 m/s, FPA 50°, MECO at 85 km)
//! solved end to end: optimal, touchdown on the ground within 0.1 m (SPEC §3 tolerance), path
//! constraints met at the nodes and on the re-propagated trajectory within 0.1 % of their
//! limits (SPEC §3), and a physically sensible landing
//! mass (the seed's DRL propellant figures are a few hundred kg of the 1050 kg budget, so m_f
//! lies between the dry mass 950 kg and the MECO mass 2000 kg).

use mecomap::config::{Config, Strategy};
use mecomap::meco::MecoInputs;
use mecomap::nlp::Status;
use mecomap::recovery::{solve_drl, RecoverySolution};

/// In the default suite (one NLP from the guidance law and a refinement pass: a few seconds in
/// release). The landing mass is the one of `results/paper/nominal.json`, the nominal solves
/// of the curated study's code (within 0.5 kg: [`paper_nominal_landing_mass_kg`]).
#[test]
fn nominal_drl_solves_to_a_feasible_optimum() {
    let cfg = Config::default();
    let inputs = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: 1900.0,
        fpa_deg: 50.0,
        third: 85.0,
    };
    let sol = solve_drl(&cfg, &inputs).expect("valid input");
    eprintln!(
        "DRL nominal: {} ({:?}), m_f = {:.2} kg, propellant {:.2} kg, iterations {}, {:.2} s, \
         durations {:?}, peaks {:?}, ballistic-arc peaks {:?}, touchdown {:?}, attempts {:#?}",
        sol.status,
        sol.structure,
        sol.landing_mass_kg,
        sol.propellant_kg,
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
    assert!(
        sol.touchdown.altitude_m.abs() <= 0.1,
        "{}",
        sol.touchdown.altitude_m
    );
    assert!(sol.touchdown.velocity_error_m_s <= 0.01);
    assert!(sol.max_path_violation_fraction <= 1e-3);
    let c = &cfg.constraints;
    assert!(sol.peak_loads.dynamic_pressure_pa <= c.max_dynamic_pressure_pa * 1.001);
    assert!(sol.peak_loads.heat_flux_w_m2 <= c.max_heat_flux_w_m2 * 1.001);
    assert!(sol.peak_loads.axial_load_g <= c.max_axial_load_g * 1.001);
    assert!(sol.peak_loads.aoa_deg <= c.max_aoa_drl_deg * 1.001);
    assert!(sol.min_altitude_m >= -0.1);
    assert_loads_hold_when_repropagated(&sol);
    assert!(
        sol.landing_mass_kg > 950.0 && sol.landing_mass_kg < 2000.0,
        "{}",
        sol.landing_mass_kg
    );
    let want = paper_nominal_landing_mass_kg(Strategy::Drl);
    assert!(
        (sol.landing_mass_kg - want).abs() <= 0.5,
        "DRL nominal {:.3} kg against {want:.3} kg in results/paper/nominal.json",
        sol.landing_mass_kg
    );
}

/// The nominal landing mass of `strategy` in `results/paper/nominal.json` (`mecomap solve
/// --json` of the nominal conditions with the code that produced `results/paper`), kg.
pub fn paper_nominal_landing_mass_kg(strategy: Strategy) -> f64 {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/nominal.json");
    let text = std::fs::read_to_string(&path).expect("results/paper/nominal.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("nominal.json is JSON");
    let rec = &v[strategy.name()];
    assert_eq!(rec["status"], "optimal", "{}: {rec}", path.display());
    rec["landing_mass_kg"].as_f64().expect("landing_mass_kg")
}

#[test]
fn wrong_strategy_is_an_error_not_a_panic() {
    let cfg = Config::default();
    let inputs = MecoInputs {
        strategy: Strategy::Rtls,
        velocity_m_s: 1900.0,
        fpa_deg: 50.0,
        third: 85.0,
    };
    assert!(solve_drl(&cfg, &inputs).is_err());
    let bad = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: f64::NAN,
        fpa_deg: 50.0,
        third: 85.0,
    };
    assert!(solve_drl(&cfg, &bad).is_err());
}

/// SPEC §3 (issue #18): every path constraint holds on the re-propagated trajectory within
/// 0.1 % (Dormand–Prince per segment under the interpolated control, loads sampled every
/// 0.1 s; the mesh refinement of `recovery::refine` splits the segments where they did not).
pub fn assert_loads_hold_when_repropagated(sol: &mecomap::recovery::RecoverySolution) {
    let v = repropagated_violation(sol);
    assert!(v <= 1e-3, "re-propagated violation {:+.3} %", 100.0 * v);
}

/// The largest load excess `peak/limit − 1` of `sol` on its re-propagated trajectory.
pub fn repropagated_violation(sol: &mecomap::recovery::RecoverySolution) -> f64 {
    let ver = mecomap::verify::verify_solution(
        &sol.phases,
        sol.solution.as_ref().expect("a solution"),
        &Default::default(),
    )
    .expect("verification");
    eprintln!(
        "re-propagated: violations {:?}, defects {:?}",
        ver.violations, ver.max_defects
    );
    assert!(ver.complete(), "{:?}", ver.failures);
    ver.max_violation_fraction
}

/// The solve of a DRL condition of the paper domain.
fn solve_drl_at(velocity_m_s: f64, fpa_deg: f64, altitude_km: f64) -> RecoverySolution {
    let inputs = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s,
        fpa_deg,
        third: altitude_km,
    };
    let sol = solve_drl(&Config::default(), &inputs).expect("valid input");
    for a in &sol.attempts {
        eprintln!(
            "{:?} {} m_f {:.3} kg, {} it: {}",
            a.status, a.feasible, a.landing_mass_kg, a.iterations, a.message
        );
    }
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!(sol.feasible, "{}", sol.message);
    sol
}

/// Issue #18, loads between the path points: at DRL 1790.3 m/s, 36.0°, 94.6 km (a paper
/// sample) α ≤ 5° is active through the high-q part of the coast, where α falls by 2° within
/// a segment. Bounded at the segment quarters, its interpolant bulged 3.9 % over the limit
/// between them, and three refinement passes left 0.5 % (1.0 % after the tightened phase);
/// at the eighths (`RecoveryOptions::interior_path_fractions`) one pass brings it within
/// SPEC's 0.1 %.
#[test]
fn drl_alpha_holds_between_the_path_points() {
    let sol = solve_drl_at(1790.3074361730237, 36.0248490262084, 94.59711879652576);
    assert_loads_hold_when_repropagated(&sol);
}

/// Issue #18, the tightened final phase is re-propagated and refined: at DRL 1619.7 m/s,
/// 25.7°, 81.1 km (a paper sample) the first optimum is within 0.1 % between the path points,
/// and the hundredfold tighter solve gains 0.03 kg by moving a bulge of α between two path
/// points to 1.0 % over the limit. That solution is refined like the first optimum (mesh
/// refinement passes after the tightened step) until its loads hold within SPEC's 0.1 %; its
/// gain at the same mesh is reported.
#[test]
fn a_tightened_point_over_a_limit_between_the_path_points_is_refined() {
    let sol = solve_drl_at(1619.737138695079, 25.673634352055817, 81.11610877162035);
    assert_loads_hold_when_repropagated(&sol);
    let tightened = sol
        .attempts
        .iter()
        .position(|a| a.message.starts_with("tightened final phase"))
        .expect("a tightened step");
    assert!(
        sol.attempts[tightened + 1..]
            .iter()
            .any(|a| a.message.starts_with("mesh refinement")),
        "the tightened solution was not refined: {:#?}",
        sol.attempts
    );
    assert!(
        sol.tightening_gain_kg.is_finite() && sol.tightening_gain_kg.abs() < 0.1,
        "gain {} kg",
        sol.tightening_gain_kg
    );
}

/// DRL 1669.9 m/s, 50.3°, 84.2 km (`results/paper` sample 8), with the path rows at the
/// segment quarters: the interior point from the guidance law cycles at its iteration limit
/// next to the optimum (the placement of the short entry burn is weakly determined);
/// re-centred from its last iterate at a larger barrier it converges
/// (`RecoveryOptions::recentre_after_iteration_limit`). Without the re-centring the point
/// ends `unknown`, and the study's multistart found a local optimum 40 kg lighter
/// (1664.91 kg). (With the default eighths the first solve converges to 1704.4 kg.)
#[test]
fn stalled_interior_point_is_recentred_to_the_optimum() {
    let cfg = Config::default();
    let inputs = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: 1669.8677423980935,
        fpa_deg: 50.264785056642495,
        third: 84.17108184174323,
    };
    let dynm = std::sync::Arc::new(
        mecomap::dynamics::RecoveryDynamics::from_config(&cfg).expect("dynamics"),
    );
    let mut opts = mecomap::recovery::DrlOptions::from_config(&cfg);
    opts.interior_path_fractions = vec![0.25, 0.75];
    let sol = mecomap::recovery::solve_drl_with(&cfg, &inputs, &dynm, &opts).expect("valid input");
    eprintln!(
        "m_f = {:.2} kg, {} iterations, attempts {:#?}",
        sol.landing_mass_kg, sol.iterations, sol.attempts
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!(sol.feasible, "{}", sol.message);
    assert!(
        sol.iterations > cfg.solver.max_iterations as usize,
        "the first solve converged"
    );
    assert!(
        sol.landing_mass_kg > 1700.0,
        "m_f = {:.2} kg: not the optimum near 1704.4 kg",
        sol.landing_mass_kg
    );
}

/// DRL 1580.757 m/s, 71.269°, 92.470 km (a sample of `configs/refine_drl.toml`): the entry burn
/// spans 60–45 km, across two of the standard atmosphere's lapse-rate breakpoints (47.35 and
/// 51.41 km), where dρ/dh jumps. With those kinks in the dynamics the first solve sat at
/// μ = 1e-7 for 400 iterations, the filter rejecting full steps, until its iteration limit;
/// the re-centred restart stalled again and the cascade ended in another basin, 5.9 kg lighter
/// (1645.30 kg), after 10 NLP solves. With the C² blend (`atmosphere::us76_smooth`) the first
/// solve converges (123 iterations) to the optimum near 1651.2 kg.
#[test]
fn a_point_that_stalled_at_the_atmosphere_kinks_converges_in_its_first_solve() {
    let sol = solve_drl_at(1580.7573224878981, 71.2687356552108, 92.46996526342551);
    let first = &sol.attempts[0];
    assert_eq!(first.status, Status::Optimal, "{}", first.message);
    assert!(
        first.iterations < Config::default().solver.max_iterations as usize,
        "the first solve took {} iterations",
        first.iterations
    );
    assert!(
        sol.landing_mass_kg > 1650.5,
        "m_f = {:.2} kg: not the optimum near 1651.2 kg",
        sol.landing_mass_kg
    );
}
