//! Validation of the SQP solver on Hock–Schittkowski problems (published optima from Hock &
//! Schittkowski 1981, "Test Examples for Nonlinear Programming Codes") and on problems
//! exercising the elastic mode, infeasibility detection and evaluation failures.

use crate::fixtures::hs;
use mecomap::nlp::{SqpSettings, SqpSolver, Status};

/// Every reference problem reaches its published optimum: |f − f*| ≤ 1e-6·max(1, |f*|) and
/// ‖x − x*‖∞ ≤ 1e-4 (published x* given to 7 digits), with status optimal.
#[test]
fn val_hock_schittkowski_optima() {
    for mut p in hs::reference_problems() {
        let x0 = p.start.clone();
        let sol = SqpSolver::new(SqpSettings::default())
            .solve(&mut p, &x0)
            .unwrap();
        eprintln!(
            "{}: {} f={:.9} viol={:.1e} kkt={:.1e} it={} qp={}",
            p.name,
            sol.status,
            sol.objective,
            sol.constraint_violation,
            sol.kkt_residual,
            sol.stats.iterations,
            sol.stats.qp_solves
        );
        assert_eq!(sol.status, Status::Optimal, "{}: {}", p.name, sol.message);
        let fs = p.optimal_objective;
        assert!(
            (sol.objective - fs).abs() <= 1e-6 * fs.abs().max(1.0),
            "{}: f = {} vs {}",
            p.name,
            sol.objective,
            fs
        );
        if let Some(xs) = &p.optimal_point {
            for (a, b) in sol.x.iter().zip(xs) {
                assert!(
                    (a - b).abs() <= 1e-4,
                    "{}: x = {:?} vs {:?}",
                    p.name,
                    sol.x,
                    xs
                );
            }
        }
        assert!(sol.constraint_violation <= 1e-6);
    }
}

/// Starts whose first subproblem is inconsistent (vanishing constraint gradient; trust region
/// too small for the linearisation) still converge to the optimum (f within 1e-6), and the
/// elastic slacks were active at least once.
#[test]
fn val_elastic_mode_inconsistent_start() {
    for mut p in [
        hs::inconsistent_linearisation(),
        hs::inconsistent_trust_region(),
    ] {
        let x0 = p.start.clone();
        let sol = SqpSolver::new(SqpSettings::default())
            .solve(&mut p, &x0)
            .unwrap();
        eprintln!(
            "{}: {} f={} it={} elastic={}",
            p.name, sol.status, sol.objective, sol.stats.iterations, sol.stats.elastic_subproblems
        );
        assert_eq!(sol.status, Status::Optimal, "{}: {}", p.name, sol.message);
        assert!(
            (sol.objective - p.optimal_objective).abs()
                <= 1e-6 * p.optimal_objective.abs().max(1.0)
        );
        assert!(
            sol.stats.elastic_subproblems >= 1,
            "{}: elastic mode never used",
            p.name
        );
    }
}

/// An infeasible problem ends with status infeasible and a violation > 0 (the distance between
/// the disc x²+y² ≤ 1 and the half-plane x + y ≥ 3 is 3/√2 − 1 ≈ 1.12 in x + y units; the
/// ℓ1 violation is at least that).
#[test]
fn val_infeasible_detected() {
    let mut p = hs::infeasible_disc();
    let x0 = p.start.clone();
    let sol = SqpSolver::new(SqpSettings::default())
        .solve(&mut p, &x0)
        .unwrap();
    eprintln!(
        "infeasible: {} {} viol={}",
        sol.status, sol.message, sol.constraint_violation
    );
    assert_eq!(sol.status, Status::Infeasible);
    assert!(sol.constraint_violation > 0.1);
}

/// Evaluation failures at trial points are rejected steps, not crashes: the solve still
/// reaches x* = 1.9 (tolerance 1e-6). A failure at the start gives numerical_failure.
#[test]
fn val_evaluation_failures() {
    let mut p = hs::failing_region();
    let sol = SqpSolver::new(SqpSettings {
        trust_radius_init: 1.5,
        ..Default::default()
    })
    .solve(&mut p, &[0.0])
    .unwrap();
    eprintln!(
        "failing: {} x={:?} it={}",
        sol.status, sol.x, sol.stats.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!((sol.x[0] - 1.9).abs() < 1e-6);
    let sol = SqpSolver::new(SqpSettings::default())
        .solve(&mut p, &[3.0])
        .unwrap();
    assert_eq!(sol.status, Status::NumericalFailure);
}
