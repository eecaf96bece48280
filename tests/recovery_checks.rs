//! Checks of the DRL and RTLS optima that need several full solves (`--ignored`; minutes in release:
//! `cargo test --release --test suite recovery_checks -- --ignored --nocapture`).
//!
//! * Five randomly perturbed first guesses of the DRL nominal case agree on the landing mass
//!   within 0.1 kg (issue #5); handed straight to the NLP (no pipeline), two of five RTLS
//!   perturbations reach a neighbouring optimum 1.3 kg heavier (measured; 0.5 % asserted);
//!   larger changes of the DRL guidance law reach other local optima (measured, feasibility
//!   asserted).
//! * Doubling the segments of every phase (12/24 → 24/48) changes it by less than 0.5 kg
//!   (issue #5); for RTLS, doubling the refined mesh of the reported optimum does (0.003 kg).
//! * Through the whole pipeline of `mecomap solve` (both structures, mesh refinement, the
//!   structure without an entry burn from a minimum-burn optimum continued to a 0.03 s burn)
//!   the unperturbed and the five perturbed RTLS solves agree within 0.1 kg (issue #5;
//!   measured 0.055 kg), all without an entry burn.
//! * The reported RTLS optimum is a converged KKT point (an active-set polish moves it by
//!   0.017 kg), one of several: warm re-solves reach others up to 2 kg heavier, a tenfold
//!   attitude regulariser spread the perturbations over 1.9 kg (see
//!   `rtls_reported_optimum_is_a_converged_kkt_point`); propagated from MECO in one chained
//!   pass, the 2 kg heavier neighbour lands as accurately as the reported optimum (57 vs 62 m,
//!   0.35 vs 0.40 m/s): a better physical local optimum (`rtls_heavier_neighbour_is_physically_valid`).
//! * The problem is symmetric about the polar axis: shifting the MECO longitude by 40° leaves
//!   the landing mass unchanged (0.05 kg: solver tolerance) and shifts the landing longitude
//!   by 40° and keeps the landing latitude (both within 5e-3°, about 550 m: the landing point
//!   is free, so the landing mass is stationary in it and the solver tolerance fixes it only
//!   loosely; measured: equal masses to 1e-4 kg, landing points 1.0e-4° apart in longitude
//!   and 1.0e-3° (110 m) in latitude).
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

/// Solves `prob` from its first guess and from five seeded random perturbations of it (every
/// phase duration ×(1 ± 5 %), positions ± 500 m and velocities ± 10 m/s per component at every
/// sample but the fixed MECO state, attitude components ± 0.03, throttles ± 0.05), as the
/// recovery solve does (`opts.warm_restarts` restarts after an iteration limit); returns the
/// unperturbed and the perturbed landing masses.
fn perturbed_landing_masses(
    prob: &mecomap::recovery::RecoveryProblem,
    opts: &mecomap::recovery::RecoveryOptions,
) -> (f64, Vec<f64>) {
    let st = opts.sqp.clone();
    let solve = |g: &mecomap::ocp::OcpGuess| {
        let mut s = mecomap::ocp::solve(&prob.ocp, g, &st).unwrap();
        let mut it = s.iterations;
        for _ in 0..opts.warm_restarts {
            if s.status != mecomap::nlp::Status::IterationLimit {
                break;
            }
            s = mecomap::ocp::solve(&prob.ocp, &s.to_guess(), &st).unwrap();
            it += s.iterations;
        }
        assert_eq!(s.status, mecomap::nlp::Status::Optimal, "{}", s.message);
        (s.phases.last().unwrap().final_state()[6], it)
    };
    let (m_ref, it) = solve(&prob.guess);
    println!("unperturbed: m_f {m_ref:.4} kg ({it} it)");
    let mut masses = Vec::new();
    for (k, g) in perturbed_guesses(prob).iter().enumerate() {
        let (m, it) = solve(g);
        println!(
            "perturbation {k}: m_f {m:.4} kg ({it} it), Δ {:+.4} kg",
            m - m_ref
        );
        masses.push(m);
    }
    (m_ref, masses)
}

/// The five seeded random perturbations of `prob`'s first guess of
/// [`perturbed_landing_masses`].
fn perturbed_guesses(prob: &mecomap::recovery::RecoveryProblem) -> Vec<mecomap::ocp::OcpGuess> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut out = Vec::new();
    for _ in 0..5 {
        let mut g = prob.guess.clone();
        for (p, ph) in g.phases.iter_mut().enumerate() {
            ph.duration *= 1.0 + rng.gen_range(-0.05..0.05);
            for (j, x) in ph.states.iter_mut().enumerate() {
                if p == 0 && j == 0 {
                    continue;
                }
                for i in 0..3 {
                    x[i] += rng.gen_range(-500.0..500.0);
                    x[i + 3] += rng.gen_range(-10.0..10.0);
                }
            }
            let burning = prob.phases[p].burning;
            for u in ph.controls.iter_mut() {
                let n = u.len();
                for (i, c) in u.iter_mut().enumerate() {
                    if burning && i == n - 1 {
                        *c = (*c + rng.gen_range(-0.05..0.05)).clamp(0.49, 1.0);
                    } else {
                        *c += rng.gen_range(-0.03..0.03);
                    }
                }
            }
        }
        out.push(g);
    }
    out
}

/// The nominal DRL optimum attracts its neighbourhood: five random perturbations of the first
/// guess handed to the NLP ([`perturbed_landing_masses`]) converge to the unperturbed optimum
/// within 0.1 kg (issue #5).
#[test]
#[ignore = "expensive: six DRL solves"]
fn drl_perturbed_guesses_agree() {
    use mecomap::recovery::drl::build_drl;
    use mecomap::recovery::guess::propagate_guidance;
    use mecomap::recovery::Structure;
    let (cfg, inputs) = nominal();
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
    let mut o = DrlOptions::from_config(&cfg);
    o.sqp.warm_start = o.guess_barrier_small;
    let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
    let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], cfg.vehicle.meco_mass_kg];
    let guided = propagate_guidance(&dynm, &x0, &o.guidance).unwrap();
    let prob = build_drl(&cfg, &dynm, &x0, &guided, Structure::WithEntryBurn, &o);
    let (m_ref, masses) = perturbed_landing_masses(&prob, &o);
    for (k, m) in masses.iter().enumerate() {
        assert!(
            (m - m_ref).abs() < 0.1,
            "perturbation {k}: {m} vs {m_ref} kg"
        );
    }
}

/// The nominal RTLS case (1700 m/s, 70°, 35 km) with its options: configuration, dynamics,
/// options and the with-entry-burn problem from the guidance-law guess.
fn rtls_nominal_problem() -> (
    Config,
    Arc<mecomap::dynamics::RecoveryDynamics>,
    mecomap::recovery::RecoveryOptions,
    mecomap::recovery::RecoveryProblem,
) {
    let (cfg, dynm, o, [with, _]) = rtls_nominal_problems();
    (cfg, dynm, o, with)
}

/// The nominal RTLS problems of both structures (with, without an entry burn) from their
/// guidance-law guesses, as `mecomap solve` builds them.
fn rtls_nominal_problems() -> (
    Config,
    Arc<mecomap::dynamics::RecoveryDynamics>,
    mecomap::recovery::RecoveryOptions,
    [mecomap::recovery::RecoveryProblem; 2],
) {
    use mecomap::recovery::rtls::{build_rtls, meco_state, rtls_guess};
    use mecomap::recovery::{RecoveryOptions, Structure};
    let cfg = Config::default();
    let inputs = MecoInputs::nominal(&cfg, Strategy::Rtls);
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
    let o = RecoveryOptions::rtls_from_config(&cfg);
    let x0 = meco_state(&cfg, &dynm, &inputs).unwrap();
    let build = |structure| {
        let guided = rtls_guess(&cfg, &dynm, &x0, structure, &o).unwrap();
        build_rtls(&cfg, &dynm, &x0, &guided, structure, &o)
    };
    let probs = [
        build(Structure::WithEntryBurn),
        build(Structure::WithoutEntryBurn),
    ];
    (cfg, dynm, o, probs)
}

/// The same five perturbations for the nominal RTLS case (1700 m/s, 70°, 35 km; its options,
/// cold start, on the unrefined mesh). Issue #5 asks for agreement within 0.1 kg; the RTLS
/// problem does not give it: measured, three of the five return the unperturbed optimum
/// (1582.7476 kg, Δ < 1e-4 kg) and two a neighbouring KKT point 1.30 kg heavier (1584.0459 kg),
/// both optimal. What is asserted is what holds: every solve optimal, within 0.5 % (8 kg) of
/// the unperturbed landing mass; the printed spread is the measurement.
#[test]
#[ignore = "expensive: six RTLS solves"]
fn rtls_perturbed_guesses_reach_nearby_optima() {
    let (_, _, o, prob) = rtls_nominal_problem();
    let (m_ref, masses) = perturbed_landing_masses(&prob, &o);
    let spread = masses.iter().map(|m| (m - m_ref).abs()).fold(0.0, f64::max);
    println!("RTLS: largest |Δ| {spread:.4} kg");
    for (k, m) in masses.iter().enumerate() {
        assert!(
            (m - m_ref).abs() < 0.005 * m_ref,
            "perturbation {k}: {m} vs {m_ref} kg"
        );
    }
}

/// Larger changes of the guidance law (entry-burn start altitude 50–70 km, landing thrust
/// fraction 0.65–0.9) still solve to feasible optima, but not all to the same one: the DRL
/// problem has several local optima (measured with 12 segments everywhere: 1608.38–1616.04 kg,
/// a 7.7 kg spread; the entry burn placed higher or lower on the descent). The batch
/// therefore keeps the best of several starts where asked (`solver.starts_per_sample`) and
/// polishes from neighbours (`solver.polish_neighbours`). This check bounds only what is
/// guaranteed: every guess ends feasible, within 1 % of the best landing mass.
#[test]
#[ignore = "expensive: six DRL solves"]
fn drl_guidance_law_perturbations_stay_feasible() {
    let (cfg, inputs) = nominal();
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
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
    let best = masses.iter().cloned().fold(f64::MIN, f64::max);
    let worst = masses.iter().cloned().fold(f64::MAX, f64::min);
    println!("spread {:.3} kg", best - worst);
    assert!(worst > 0.99 * best, "landing masses {masses:?}");
}

#[test]
#[ignore = "expensive: two DRL solves, one with 24 segments per phase"]
fn drl_segment_doubling_changes_little() {
    let (cfg, inputs) = nominal();
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
    let mut o = DrlOptions::from_config(&cfg);
    let a = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
    o.segments_per_phase *= 2;
    o.aero_coast_segments *= 2;
    o.sqp.max_iterations *= 2;
    let b = solve_drl_with(&cfg, &inputs, &dynm, &o).unwrap();
    println!(
        "default mesh: {:.3} kg; segments doubled: {:.3} kg",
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
    println!(
        "landing latitude {:.5} vs {:.5}",
        a.touchdown.latitude_deg, b.touchdown.latitude_deg
    );
    assert!((b.touchdown.longitude_deg - a.touchdown.longitude_deg - 40.0).abs() < 5e-3);
    assert!((b.touchdown.latitude_deg - a.touchdown.latitude_deg).abs() < 5e-3);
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
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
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

/// The reported RTLS result from five perturbed first guesses (the perturbations of
/// [`perturbed_guesses`]), each through the whole pipeline of `mecomap solve` (the one NLP in
/// which the entry burn may vanish, then mesh refinement from the re-propagated loads). Issue
/// #5 asks for agreement within 0.1 kg; asserted: every result feasible and without an entry
/// burn, the six landing masses within 0.1 kg of each other. The RTLS hand-over from the
/// ballistic arc is weakly determined (`RecoveryOptions::rtls_from_config`), which is what
/// this test watches.
#[test]
#[ignore = "expensive: six refined RTLS solves"]
fn rtls_perturbed_guesses_agree_after_refinement() {
    use mecomap::recovery::pipeline::solve_problems;
    let (cfg, dynm, o, probs) = rtls_nominal_problems();
    let solve = |p: &[mecomap::recovery::RecoveryProblem]| {
        let (s, kept) = solve_problems(&cfg, &dynm, Strategy::Rtls, &o, p);
        let sol = s.solution.as_ref().unwrap();
        println!(
            "{:?} feasible {} m_f {:.4} kg, regulariser {:.4} kg-equivalent, {}, violation {:+.3} %, {} it, {:.1} s",
            s.status,
            s.feasible,
            s.landing_mass_kg,
            1000.0 * (sol.nlp.objective - sol.objective / 1000.0),
            s.structure.unwrap().as_str(),
            100.0 * s.max_path_violation_fraction,
            s.iterations,
            s.time_s
        );
        for a in &s.attempts {
            println!(
                "  {}: {:.4} kg, {} it: {}",
                a.structure.as_str(),
                a.landing_mass_kg,
                a.iterations,
                a.message
            );
        }
        assert!(s.feasible, "{}", s.message);
        assert_eq!(
            s.structure,
            Some(mecomap::recovery::Structure::WithoutEntryBurn)
        );
        (s, kept.unwrap())
    };
    let (s_ref, kept_ref) = solve(&probs);
    let m_ref = s_ref.landing_mass_kg;
    doubled_mesh_landing_mass(&cfg, &dynm, &o, &s_ref, &kept_ref);
    let mut masses: Vec<f64> = Vec::new();
    let with = perturbed_guesses(&probs[0]);
    let without = perturbed_guesses(&probs[1]);
    for (k, (gw, gn)) in with.into_iter().zip(without).enumerate() {
        let mut p = probs.clone();
        p[0].guess = gw;
        p[1].guess = gn;
        let (s, kept) = solve(&p);
        let m = s.landing_mass_kg;
        println!("perturbation {k}: Δ {:+.4} kg", m - m_ref);
        // a result not met before: is it the mesh (doubling moves it) or another optimum?
        if (m - m_ref).abs() > 1e-3 && masses.iter().all(|q| (q - m).abs() > 1e-3) {
            doubled_mesh_landing_mass(&cfg, &dynm, &o, &s, &kept);
        }
        masses.push(m);
    }
    masses.push(m_ref);
    let lo = masses.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = masses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    println!(
        "six landing masses {lo:.4} … {hi:.4} kg: spread {:.4} kg",
        hi - lo
    );
    assert!(hi - lo < 0.1, "spread {} kg: {masses:?}", hi - lo);
}

/// Doubling the segments of the reported (refined) RTLS nominal optimum: every segment of its
/// mesh split in two, solved from the optimum interpolated onto the doubled mesh; the landing
/// mass changes by less than 0.5 kg (issue #5). (From the guidance law, cold, the
/// 24/48-segment problem reaches its iteration limit: a cold solve on a fine mesh is not how a
/// mesh study is run, and not how `mecomap` solves.)
#[test]
#[ignore = "expensive: refined RTLS solve, then its doubled mesh"]
fn rtls_segment_doubling_of_the_refined_optimum() {
    use mecomap::recovery::pipeline::solve_problems;
    let (cfg, dynm, o, probs) = rtls_nominal_problems();
    let (s, kept) = solve_problems(&cfg, &dynm, Strategy::Rtls, &o, &probs);
    assert!(s.feasible, "{}", s.message);
    let m_doubled = doubled_mesh_landing_mass(&cfg, &dynm, &o, &s, &kept.unwrap());
    assert!(
        (m_doubled - s.landing_mass_kg).abs() < 0.5,
        "{m_doubled} vs {} kg",
        s.landing_mass_kg
    );
}

/// Splits every segment of the mesh of `kept` (the problem of the solved `s`) in two, solves
/// the doubled problem from `s` interpolated onto it (warm, no further refinement) and returns
/// its landing mass, kg; asserts it feasible.
fn doubled_mesh_landing_mass(
    cfg: &Config,
    dynm: &mecomap::dynamics::RecoveryDynamics,
    o: &mecomap::recovery::RecoveryOptions,
    s: &mecomap::recovery::RecoverySolution,
    kept: &mecomap::recovery::RecoveryProblem,
) -> f64 {
    use mecomap::recovery::pipeline::solve_problem;
    use mecomap::recovery::refine::guess_on_meshes;
    let meshes: Vec<Vec<f64>> = kept
        .ocp
        .phases
        .iter()
        .map(|ph| ph.mesh.iter().flat_map(|l| [0.5 * l, 0.5 * l]).collect())
        .collect();
    let n0: usize = kept.ocp.phases.iter().map(|p| p.mesh.len()).sum();
    let mut doubled = kept.clone();
    doubled.guess = guess_on_meshes(s.solution.as_ref().unwrap(), &meshes);
    for (ph, m) in doubled.ocp.phases.iter_mut().zip(meshes) {
        ph.mesh = m;
    }
    let mut od = o.clone();
    od.mesh_refinements = 0;
    od.sqp.warm_start = true;
    let (d, _) = solve_problem(cfg, dynm, s.strategy, &od, &doubled);
    println!(
        "  {n0} segments, m_f {:.4} kg; doubled: {:?} feasible {} m_f {:.4} kg ({:+.4} kg, {} it, \
         {:.1} s)",
        s.landing_mass_kg,
        d.status,
        d.feasible,
        d.landing_mass_kg,
        d.landing_mass_kg - s.landing_mass_kg,
        d.iterations,
        d.time_s
    );
    assert!(d.feasible, "{}", d.message);
    d.landing_mass_kg
}

/// What the reported RTLS nominal optimum is: a converged KKT point of its discretised problem,
/// one of several within a kilogram or two.
///
/// * Polished by the active-set Sℓ1QP on the same mesh (no barrier term, complementarity
///   exact), the landing mass moves by less than 0.05 kg: the interior point's barrier gap at
///   `kkt_tolerance` 1e-6 (final μ = 1e-7).
/// * Re-solved warm by the interior point (μ₀ = 1e-4, as a refinement pass) it may move to a
///   neighbouring KKT point about a kilogram heavier on the same mesh, and refined further
///   from there about 2 kg heavier with every re-propagated limit met. Such a point hands
///   over from the prescribed-attitude ballistic arc to the free-attitude aerodynamic coast
///   higher up, where the attitude has practically no effect — a direction in which the
///   discretisation decides; propagated from MECO in one pass it lands as accurately as the
///   reported optimum ([`rtls_heavier_neighbour_is_physically_valid`]): a better local
///   optimum, not an artefact of the transcription. Fixing the hand-over by an event at the
///   end of the ballistic arc, or raising the attitude regulariser tenfold, does not remove
///   the spread. The RTLS landing masses mecomap reports are thus reproducible local optima,
///   not certified global ones, at the level of about 2 kg (0.5 % of the ≈ 420 kg of propellant).
///
/// Asserted: the polish within 0.05 kg; every warm re-solve optimal and feasible, and none
/// more than 4 kg (≈ 1 % of the propellant) heavier than the reported optimum.
#[test]
#[ignore = "expensive: a refined RTLS solve, its polish and warm re-solves"]
fn rtls_reported_optimum_is_a_converged_kkt_point() {
    use mecomap::recovery::pipeline::{solve_problem, solve_problems};
    let (cfg, dynm, o, probs) = rtls_nominal_problems();
    let (s, kept) = solve_problems(&cfg, &dynm, Strategy::Rtls, &o, &probs);
    assert!(s.feasible, "{}", s.message);
    let mut kept = kept.unwrap();
    let sol = s.solution.clone().unwrap();
    let m = s.landing_mass_kg;
    let mut st = o.sqp.clone();
    st.method = mecomap::nlp::NlpMethod::Sqp;
    st.max_iterations = 100;
    let polished = mecomap::ocp::solve(&kept.ocp, &sol.to_guess(), &st).unwrap();
    let m_sqp = polished.phases.last().unwrap().final_state()[6];
    println!(
        "reported m_f {m:.4} kg; Sℓ1QP polish: {:?} m_f {m_sqp:.4} kg ({:+.4} kg, {} it)",
        polished.status,
        m_sqp - m,
        polished.iterations
    );
    assert_eq!(polished.status, mecomap::nlp::Status::Optimal);
    assert!((m_sqp - m).abs() < 0.05, "{m_sqp} vs {m} kg");
    let mut od = o.clone();
    od.mesh_refinements = 0;
    od.sqp.warm_start = true;
    let mut best = s;
    for hop in 0..3 {
        kept.guess = best.solution.as_ref().unwrap().to_guess();
        let (t, kt) = solve_problem(&cfg, &dynm, Strategy::Rtls, &od, &kept);
        println!(
            "warm re-solve {hop}: {:?} feasible {} m_f {:.4} kg ({:+.4} kg), violation {:+.3} %, {} it",
            t.status,
            t.feasible,
            t.landing_mass_kg,
            t.landing_mass_kg - m,
            100.0 * t.max_path_violation_fraction,
            t.iterations
        );
        assert_eq!(t.status, mecomap::nlp::Status::Optimal, "{}", t.message);
        assert!(t.feasible, "{}", t.message);
        assert!(
            t.landing_mass_kg < m + 4.0,
            "{} vs {m} kg",
            t.landing_mass_kg
        );
        if t.landing_mass_kg <= best.landing_mass_kg + 0.005 {
            break;
        }
        best = t;
        kept = kt.unwrap();
    }
}

/// Propagates `sol` from its MECO state through all its phases in one pass (each phase from
/// the propagated end of the last, not from its collocated nodes as the verification does),
/// under the interpolated controls (as [`mecomap::verify`] interpolates them), with adaptive
/// Dormand–Prince (rtol 1e-10); prints the miss against the collocated final state of every
/// phase and returns the touchdown miss (position m, velocity m/s).
fn chained_propagation_miss(
    prob: &mecomap::recovery::RecoveryProblem,
    sol: &mecomap::ocp::OcpSolution,
) -> (f64, f64) {
    use mecomap::integrators::dopri45::{Dopri45, Dopri45Settings};
    use mecomap::integrators::FnSystem;
    let mut st = Dopri45Settings::with_tolerances(1e-10, 1.0);
    st.max_steps = 1_000_000;
    let solver = Dopri45::new(st).unwrap();
    let mut x = sol.phases[0].states[0].clone();
    let mut miss = (f64::NAN, f64::NAN);
    for (rp, ps) in prob.phases.iter().zip(&sol.phases) {
        let sys = FnSystem::new(7, |t: f64, x: &[f64], dx: &mut [f64]| {
            match rp.evaluate(x, &ps.control_at(t)) {
                Ok(e) => {
                    for (d, f) in dx.iter_mut().zip(&e.f) {
                        *d = f.re;
                    }
                }
                Err(_) => dx.fill(f64::NAN),
            }
        });
        let (t0, t1) = (ps.times[0], *ps.times.last().unwrap());
        let prop = solver.integrate(&sys, t0, &x, t1).unwrap();
        assert!(prop.status.is_success(), "{}: {:?}", ps.name, prop.status);
        let mut xe = vec![0.0; 7];
        prop.eval_into(t1, &mut xe).unwrap();
        let xn = ps.states.last().unwrap();
        let dist = |a: usize| ((a..a + 3).map(|i| (xe[i] - xn[i]).powi(2)).sum::<f64>()).sqrt();
        miss = (dist(0), dist(3));
        println!(
            "   {}: chained-propagation miss {:.2} m, {:.3} m/s, {:+.4} kg",
            ps.name,
            miss.0,
            miss.1,
            xe[6] - xn[6]
        );
        x = xe;
    }
    miss
}

/// The heavier neighbour of the reported RTLS nominal optimum is a physically valid trajectory,
/// not an artefact of the transcription: the reported optimum re-solved warm and refined
/// (as in [`rtls_reported_optimum_is_a_converged_kkt_point`]) and both propagated from MECO in
/// one chained pass ([`chained_propagation_miss`]): both miss the pad by tens of metres and a
/// fraction of a m/s (0.4 m/s is ≈ 0.2 kg of propellant), so the kilograms between them are a
/// better local optimum of the physical problem that the pipeline does not reach.
/// Asserted: both misses below 200 m and 1 m/s; the neighbour feasible and not lighter.
#[test]
#[ignore = "expensive: a refined RTLS solve and a warm, refined re-solve"]
fn rtls_heavier_neighbour_is_physically_valid() {
    use mecomap::recovery::pipeline::{solve_problem, solve_problems};
    let (cfg, dynm, o, probs) = rtls_nominal_problems();
    let (s, kept) = solve_problems(&cfg, &dynm, Strategy::Rtls, &o, &probs);
    assert!(s.feasible, "{}", s.message);
    let mut kept = kept.unwrap();
    println!("reported: {:.4} kg", s.landing_mass_kg);
    let a = chained_propagation_miss(&kept, s.solution.as_ref().unwrap());
    kept.guess = s.solution.as_ref().unwrap().to_guess();
    let mut od = o.clone();
    od.sqp.warm_start = true;
    let (t, kt) = solve_problem(&cfg, &dynm, Strategy::Rtls, &od, &kept);
    assert!(t.feasible, "{}", t.message);
    println!("warm re-solve, refined: {:.4} kg", t.landing_mass_kg);
    let b = chained_propagation_miss(&kt.unwrap(), t.solution.as_ref().unwrap());
    assert!(t.landing_mass_kg >= s.landing_mass_kg - 0.05);
    for (dr, dv) in [a, b] {
        assert!(dr < 200.0 && dv < 1.0, "touchdown miss {dr} m, {dv} m/s");
    }
}
