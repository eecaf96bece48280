//! The warm-start entry point ([`mecomap::recovery::solve_recovery_warm`]) on the DRL problem
//! with a coarse transcription (4 Hermite–Simpson segments per phase, as the micro study of
//! `study_run.rs`): a sample B warm-started from the solution of its neighbour A converges to
//! an optimum, and a sample warm-started from its own solution converges in a few iterations to
//! the same landing mass (1e-3 kg: the SQP's KKT tolerance 1e-6 on an objective scaled by
//! 1000 kg bounds the change of m_f far below it; the reference is the cold solve itself, so
//! the test fails when the warm guess is not the solution, e.g. mis-ordered samples or a
//! wrong shift).

use std::sync::Arc;

use mecomap::config::{Config, Strategy};
use mecomap::meco::MecoInputs;
use mecomap::nlp::Status;
use mecomap::recovery::{
    solve_recovery_warm, solve_recovery_with, RecoveryOptions, RecoverySolution, WarmStart,
};

fn coarse() -> (
    Config,
    Arc<mecomap::dynamics::RecoveryDynamics>,
    RecoveryOptions,
) {
    let mut cfg = Config::default();
    cfg.solver.segments_per_phase = 4;
    cfg.solver.aero_coast_segments = 4;
    cfg.solver.max_iterations = 150;
    // no mesh refinement: a solution warm-started from itself is a fixed point only on a mesh
    // that stays put (with refinement on, the self-warm solve refines further whenever the
    // cold one stopped above the tolerance; measured: 1616.57 → 1616.75 kg)
    cfg.solver.mesh_refinements = 0;
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
    let opts = RecoveryOptions::for_strategy(&cfg, Strategy::Drl);
    (cfg, dynm, opts)
}

fn drl(v: f64, fpa: f64, h_km: f64) -> MecoInputs {
    MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: v,
        fpa_deg: fpa,
        third: h_km,
    }
}

fn show(tag: &str, s: &RecoverySolution) {
    eprintln!(
        "{tag}: {} {:?} feasible {} m_f {:.4} kg, {} iterations, {:.2} s",
        s.status.as_str(),
        s.structure,
        s.feasible,
        s.landing_mass_kg,
        s.iterations,
        s.time_s
    );
}

#[test]
fn warm_start_from_a_neighbour_and_from_itself() {
    let (cfg, dynm, opts) = coarse();
    let a = drl(1900.0, 50.0, 85.0);
    let cold_a = solve_recovery_with(&cfg, &a, &dynm, &opts).unwrap();
    show("A cold", &cold_a);
    assert_eq!(cold_a.status, Status::Optimal, "{}", cold_a.message);
    assert!(cold_a.feasible);
    let wa = WarmStart::from_solution(&cold_a).expect("a solved problem has a warm start");
    assert_eq!(Some(wa.structure), cold_a.structure);
    eprintln!(
        "warm start JSON: {} bytes",
        serde_json::to_string(&wa).unwrap().len()
    );

    // from its own solution: few iterations, the same landing mass
    let own = solve_recovery_warm(&cfg, &a, &dynm, &opts, &wa).unwrap();
    show("A warm from A", &own);
    assert_eq!(own.status, Status::Optimal, "{}", own.message);
    assert!(own.feasible);
    assert!(
        (own.landing_mass_kg - cold_a.landing_mass_kg).abs() <= 1e-3,
        "{} vs {}",
        own.landing_mass_kg,
        cold_a.landing_mass_kg
    );
    // a few iterations to recover the multipliers, and those of the tightened final phase
    // (measured: 21 in all)
    assert!(own.iterations <= 30, "{} iterations", own.iterations);
    assert!(own.iterations < cold_a.iterations);

    // a neighbour B (50 m/s faster, 2° flatter, 3 km higher) from A's solution
    let b = drl(1950.0, 48.0, 88.0);
    let warm_b = solve_recovery_warm(&cfg, &b, &dynm, &opts, &wa).unwrap();
    show("B warm from A", &warm_b);
    assert_eq!(warm_b.status, Status::Optimal, "{}", warm_b.message);
    assert!(warm_b.feasible);
    assert_eq!(warm_b.structure, cold_a.structure);
    // the same without the decaying shift: the guess jumps from B's MECO state to A's
    // trajectory after the first node (the NLP starts infeasible there)
    // (measured: 161 against 217 iterations with the shift, the same optimum; B cold: 225 for
    // its kept structure) — set MECOMAP_WARM_COMPARE=1; `warm_start_adaptation_comparison`
    // compares four neighbours
    let (r, v) = b.ecef(&cfg, &dynm.earth).unwrap();
    if std::env::var_os("MECOMAP_WARM_COMPARE").is_some() {
        let mut jump = wa.clone();
        jump.phases[0].states[0][..3].copy_from_slice(&r);
        jump.phases[0].states[0][3..6].copy_from_slice(&v);
        let jump_b = solve_recovery_warm(&cfg, &b, &dynm, &opts, &jump).unwrap();
        show("B warm from A, no shift", &jump_b);
        show(
            "B cold",
            &solve_recovery_with(&cfg, &b, &dynm, &opts).unwrap(),
        );
    }
    // the guess starts at B's MECO state
    let sb = warm_b.solution.as_ref().unwrap();
    for i in 0..3 {
        assert!((sb.phases[0].states[0][i] - r[i]).abs() < 1e-3);
        assert!((sb.phases[0].states[0][3 + i] - v[i]).abs() < 1e-6);
    }
}

#[test]
fn malformed_warm_starts_are_errors() {
    use mecomap::recovery::{Structure, WarmPhase};
    let (cfg, dynm, opts) = coarse();
    let phase = |nu: usize| WarmPhase {
        duration_s: 10.0,
        tau: vec![0.0, 1.0],
        states: vec![vec![6.4e6, 0.0, 0.0, 0.0, 0.0, 0.0, 2000.0]; 2],
        controls: vec![vec![1.0; nu]; 2],
    };
    let w = WarmStart {
        strategy: Strategy::Drl,
        structure: Structure::WithEntryBurn,
        phases: vec![phase(0), phase(4), phase(3)],
        multipliers: None,
    };
    // three phases for the four-phase structure
    let a = drl(1900.0, 50.0, 85.0);
    assert!(solve_recovery_warm(&cfg, &a, &dynm, &opts, &w).is_err());
    // a warm start of the other strategy
    let mut w = w;
    w.phases.push(phase(4));
    w.strategy = Strategy::Rtls;
    assert!(solve_recovery_warm(&cfg, &a, &dynm, &opts, &w).is_err());
    // an invalid MECO condition
    w.strategy = Strategy::Drl;
    assert!(solve_recovery_warm(&cfg, &drl(1900.0, 95.0, 85.0), &dynm, &opts, &w).is_err());
}

/// The measurement behind the decaying shift of [`WarmStart::guess_for`]: neighbours B of a
/// solved A, each warm-started from A with the shift and without it (the guess jumps from B's
/// MECO state to A's trajectory after the first node), iterations and landing masses printed;
/// every warm solve must converge. `cargo test --test suite warm_start_adaptation -- --ignored
/// --nocapture`.
#[test]
#[ignore = "measurement: one cold and eight warm DRL solves (about 2 minutes)"]
fn warm_start_adaptation_comparison() {
    let (cfg, dynm, opts) = coarse();
    let a = drl(1900.0, 50.0, 85.0);
    let cold_a = solve_recovery_with(&cfg, &a, &dynm, &opts).unwrap();
    show("A cold", &cold_a);
    let wa = WarmStart::from_solution(&cold_a).unwrap();
    let mut totals = [0usize; 2];
    for (v, f, h) in [
        (1950.0, 48.0, 88.0),
        (1850.0, 52.0, 83.0),
        (2000.0, 45.0, 90.0),
        (1800.0, 55.0, 85.0),
    ] {
        let b = drl(v, f, h);
        let shifted = solve_recovery_warm(&cfg, &b, &dynm, &opts, &wa).unwrap();
        let (r, vel) = b.ecef(&cfg, &dynm.earth).unwrap();
        let mut jump = wa.clone();
        jump.phases[0].states[0][..3].copy_from_slice(&r);
        jump.phases[0].states[0][3..6].copy_from_slice(&vel);
        let jumped = solve_recovery_warm(&cfg, &b, &dynm, &opts, &jump).unwrap();
        show(&format!("B {v} {f} {h} shifted"), &shifted);
        show(&format!("B {v} {f} {h} no shift"), &jumped);
        assert_eq!(shifted.status, Status::Optimal, "{}", shifted.message);
        assert_eq!(jumped.status, Status::Optimal, "{}", jumped.message);
        totals[0] += shifted.iterations;
        totals[1] += jumped.iterations;
    }
    eprintln!("iterations: shifted {}, no shift {}", totals[0], totals[1]);
}

/// The study's warm attempt and its iteration budget (`study::solve::WARM_ATTEMPT_ITERATIONS`):
/// sample B warm from A's record is kept with the default budget; with a budget of 5 NLP
/// iterations it is abandoned (status `iteration_limit`, whatever it reached) and
/// `solve_from_parent` solves B cold, to the cold solve's landing mass exactly (the budget
/// counts iterations, so the outcome is the same on every run).
#[test]
fn a_warm_start_over_its_iteration_budget_goes_cold() {
    use mecomap::batch::{Sample, SampleSolver};
    use mecomap::study::record::DrlTag;
    use mecomap::study::StudySolver;
    use mecomap_sampling::PointKind;
    let (cfg, _, _) = coarse();
    let sample = |id: usize, v: f64, fpa: f64, h: f64| Sample {
        id,
        kind: PointKind::Lhs,
        parts: vec![0],
        velocity_m_s: v,
        fpa_deg: fpa,
        third: h,
    };
    let (a, b) = (sample(0, 1900.0, 50.0, 85.0), sample(1, 1950.0, 48.0, 88.0));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(600);
    let solver = StudySolver::<DrlTag>::new(&cfg).unwrap();
    let rec_a = solver.solve(&a, None, deadline);
    assert_eq!(rec_a.record.status, "optimal", "{}", rec_a.record.reason);
    let warm_b = solver.solve(&b, Some(&rec_a), deadline);
    assert_eq!(warm_b.record.status, "optimal", "{}", warm_b.record.reason);
    assert!(
        warm_b.record.reason.contains("warm start from sample 0"),
        "{}",
        warm_b.record.reason
    );
    let cold_b = solver.solve(&b, None, deadline);
    assert!(cold_b.record.landing_mass_kg.is_finite());

    let tight = StudySolver::<DrlTag>::new(&cfg)
        .unwrap()
        .with_warm_iterations(5);
    let abandoned = tight.solve(&b, Some(&rec_a), deadline);
    assert_eq!(
        abandoned.record.status, "iteration_limit",
        "{}",
        abandoned.record.reason
    );
    assert!(
        abandoned
            .record
            .reason
            .contains("5 NLP iterations spent, abandoned"),
        "{}",
        abandoned.record.reason
    );
    assert!(abandoned.record.landing_mass_kg.is_nan());
    assert_eq!(abandoned.record.velocity_m_s, b.velocity_m_s);
    let kept = tight.solve_from_parent(&b, Some(&rec_a), deadline);
    assert_eq!(kept.record.status, "optimal", "{}", kept.record.reason);
    assert!(
        !kept.record.reason.contains("warm start"),
        "{}",
        kept.record.reason
    );
    assert_eq!(kept.record.landing_mass_kg, cold_b.record.landing_mass_kg);
}
