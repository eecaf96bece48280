//! Benchmark of the SQP solver on the reference problems (`cargo bench --bench solver`): the
//! Hock–Schittkowski problems and the reference optimal control problems of tests/fixtures/,
//! each solved three times (the cold 3-D landing once); the table gives the best wall time of
//! each with its status, iterations, subproblems, time per subproblem, evaluation time and
//! objective value.

use std::time::Instant;

use mecomap::nlp::{Nlp, SqpSettings, SqpSolver, Status};
use mecomap::ocp::{self, Transcription};

#[path = "../tests/fixtures/hs.rs"]
mod hs;
#[path = "../tests/fixtures/ocp_examples.rs"]
mod ocp_examples;

use ocp_examples::{brachistochrone, landing_3d_four_phase, VerticalLanding};

/// One benchmark result (times are the best of the repeats).
#[derive(Debug, Clone, PartialEq)]
struct BenchRecord {
    /// Problem name.
    name: String,
    /// NLP variables.
    variables: usize,
    /// NLP constraints.
    constraints: usize,
    /// Final status.
    status: Status,
    /// SQP iterations.
    iterations: usize,
    /// Subproblems solved.
    subproblems: usize,
    /// Objective value (scaled NLP objective).
    objective: f64,
    /// Wall time of the solve, s.
    time_s: f64,
    /// Time in clarabel per subproblem, s.
    time_per_subproblem_s: f64,
    /// Time in problem evaluations, s.
    time_eval_s: f64,
}

/// Solves the problem built by `make` `repeats` times with the default SQP settings and
/// returns the record of the fastest solve.
fn run<P: Nlp>(name: &str, mut make: impl FnMut() -> (P, Vec<f64>), repeats: usize) -> BenchRecord {
    let mut best: Option<BenchRecord> = None;
    for _ in 0..repeats.max(1) {
        let (mut p, x0) = make();
        let t = Instant::now();
        let res = SqpSolver::new(SqpSettings::default()).solve(&mut p, &x0);
        let el = t.elapsed().as_secs_f64();
        let rec = match res {
            Ok(s) => BenchRecord {
                name: name.into(),
                variables: p.num_variables(),
                constraints: p.num_constraints(),
                status: s.status,
                iterations: s.stats.iterations,
                subproblems: s.stats.qp_solves,
                objective: s.objective,
                time_s: el,
                time_per_subproblem_s: s.stats.time_qp_s / s.stats.qp_solves.max(1) as f64,
                time_eval_s: s.stats.time_eval_s,
            },
            Err(_) => BenchRecord {
                name: name.into(),
                variables: p.num_variables(),
                constraints: p.num_constraints(),
                status: Status::NumericalFailure,
                iterations: 0,
                subproblems: 0,
                objective: f64::NAN,
                time_s: el,
                time_per_subproblem_s: f64::NAN,
                time_eval_s: f64::NAN,
            },
        };
        if best.as_ref().is_none_or(|b| rec.time_s < b.time_s) {
            best = Some(rec);
        }
    }
    best.expect("at least one repeat")
}

/// The transcription of `ocp` and its initial point from `guess`.
fn transcribed<'a>(ocp: &'a ocp::Ocp, guess: &ocp::OcpGuess) -> (Transcription<'a>, Vec<f64>) {
    let tr = Transcription::new(ocp).expect("valid problem");
    let x0 = tr.initial_point(guess).expect("valid guess");
    (tr, x0)
}

/// Runs every reference problem `repeats` times and returns the best time of each.
fn bench_solver(repeats: usize) -> Vec<BenchRecord> {
    let mut out = Vec::new();
    for p in hs::reference_problems() {
        let name = p.name;
        out.push(run(name, || (p.clone(), p.start.clone()), repeats));
    }
    let vl = VerticalLanding::default();
    for segs in [10, 20] {
        let (ocp, guess) = vl.two_phase(segs);
        out.push(run(
            &format!("vertical_landing_2ph_{segs}seg"),
            || transcribed(&ocp, &guess),
            repeats,
        ));
    }
    let (ocp, guess) = vl.three_phase(10);
    out.push(run(
        "vertical_landing_3ph_vanishing_10seg",
        || transcribed(&ocp, &guess),
        repeats,
    ));
    // rocket-sized: 4 phases, 7 states, 4 controls, 8 segments per phase; cold from a
    // straight-line guess, and warm from the solution of a neighbouring problem (initial
    // position +200 m, vertical velocity −10 m/s) as in a map sweep
    let (ocp, guess) = landing_3d_four_phase(&[8, 8, 8, 8]);
    out.push(run(
        "landing_3d_4ph_8seg_cold",
        || transcribed(&ocp, &guess),
        1,
    ));
    let mut neighbour = ocp.clone();
    neighbour.phases[0].initial_state_lower[0] -= 200.0;
    neighbour.phases[0].initial_state_upper[0] -= 200.0;
    neighbour.phases[0].initial_state_lower[5] += 10.0;
    neighbour.phases[0].initial_state_upper[5] += 10.0;
    if let Ok(sol) = ocp::solve(&neighbour, &guess, &SqpSettings::default()) {
        let warm = sol.to_guess();
        out.push(run(
            "landing_3d_4ph_8seg_warm",
            || transcribed(&ocp, &warm),
            repeats,
        ));
    }
    let (ocp, guess) = brachistochrone(2.0, 1.0, 9.81, 20);
    out.push(run(
        "brachistochrone_20seg",
        || transcribed(&ocp, &guess),
        repeats,
    ));
    out
}

/// Formats the records as a table.
fn format_table(records: &[BenchRecord]) -> String {
    let mut s = format!(
        "{:<40} {:>6} {:>6} {:>18} {:>5} {:>5} {:>10} {:>12} {:>10} {:>17}\n",
        "problem", "n", "m", "status", "iter", "QPs", "time ms", "ms/QP", "eval ms", "objective"
    );
    for r in records {
        s += &format!(
            "{:<40} {:>6} {:>6} {:>18} {:>5} {:>5} {:>10.2} {:>12.3} {:>10.2} {:>17.10e}\n",
            r.name,
            r.variables,
            r.constraints,
            r.status.as_str(),
            r.iterations,
            r.subproblems,
            r.time_s * 1e3,
            r.time_per_subproblem_s * 1e3,
            r.time_eval_s * 1e3,
            r.objective
        );
    }
    s
}

fn main() {
    let records = bench_solver(3);
    println!("solver (reference problems, best of 3):");
    print!("{}", format_table(&records));
}
