//! `mecomap bench drl|rtls|recovery`: the recovery solves of a fixed set of MECO conditions per
//! strategy, one at a time on one thread, with where the time goes.
//!
//! The set ([`bench_samples`]): the nominal condition, the four points at 25 % / 75 % of the
//! velocity and FPA ranges at the nominal third variable, and the eight vertices of the
//! strategy's domain box (13 points; `--samples N` > 13 adds a seeded centred Latin hypercube
//! over velocity and FPA). Each point is solved as the study solves a sample
//! ([`super::solve::StudySolver`], one attempt, no retries): cold from the guidance law, or —
//! with `tree` — along the design's warm-start tree ([`crate::batch::WarmTree`], rooted at the
//! nominal point), each point from its parent's solution and cold when that fails, as the
//! study's first round does.
//!
//! Per point and in total: NLP solves, iterations, wall time, and the profile of
//! [`super::record::SolveProfile`] (evaluations, KKT factorisations and solves, restoration,
//! first guess, re-propagation, orchestration). With `jobs = 2` the same set is also solved by
//! a two-worker pool and the throughput ratio reported.

use std::time::Instant;

use rayon::prelude::*;

use crate::config::{Config, Strategy};
use crate::meco::MecoInputs;

use super::record::{DrlTag, RtlsTag, SolveProfile, SolveRecord};
use super::solve::StudySolver;
use crate::batch::design::Sample;
use crate::batch::{SampleSolver, WarmTree};

/// The strategy's domain box (seed 001 Tables 2–3): velocity, m/s; FPA, deg; downrange
/// (RTLS) or altitude (DRL), km.
fn domain_box(cfg: &Config, strategy: Strategy) -> ([f64; 2], [f64; 2], [f64; 2]) {
    match strategy {
        Strategy::Rtls => (
            cfg.domain.rtls.velocity_m_s,
            cfg.domain.rtls.fpa_deg,
            cfg.domain.rtls.downrange_km,
        ),
        Strategy::Drl => (
            cfg.domain.drl.velocity_m_s,
            cfg.domain.drl.fpa_deg,
            cfg.domain.drl.altitude_km,
        ),
    }
}

/// The benchmark's MECO conditions of a strategy (module docs): the nominal one, four
/// interior points, the eight vertices, then `n − 13` Latin-hypercube points.
pub fn bench_samples(cfg: &Config, strategy: Strategy, n: usize) -> Vec<Sample> {
    let nom = MecoInputs::nominal(cfg, strategy);
    let (v, g, t) = domain_box(cfg, strategy);
    let at = |r: [f64; 2], f: f64| r[0] + f * (r[1] - r[0]);
    let mut pts = vec![(nom.velocity_m_s, nom.fpa_deg, nom.third)];
    for fv in [0.25, 0.75] {
        for fg in [0.25, 0.75] {
            pts.push((at(v, fv), at(g, fg), nom.third));
        }
    }
    for fv in [0.0, 1.0] {
        for fg in [0.0, 1.0] {
            for ft in [0.0, 1.0] {
                pts.push((at(v, fv), at(g, fg), at(t, ft)));
            }
        }
    }
    if n > pts.len() {
        use mecomap_sampling::{Lhs, LhsKind};
        let extra = Lhs::new(n - pts.len(), 2)
            .kind(LhsKind::Centred)
            .seed(1)
            .build()
            .unwrap_or_default();
        pts.extend(extra.iter().map(|p| (at(v, p[0]), at(g, p[1]), nom.third)));
    }
    pts.into_iter()
        .enumerate()
        .map(|(id, (velocity_m_s, fpa_deg, third))| Sample {
            id,
            kind: mecomap_sampling::PointKind::Test,
            parts: vec![0],
            velocity_m_s,
            fpa_deg,
            third,
        })
        .collect()
}

/// Result of the recovery benchmark of one strategy.
#[derive(Debug, Clone)]
pub struct RecoveryBench {
    /// Strategy.
    pub strategy: Strategy,
    /// One record per condition (one-thread run).
    pub records: Vec<SolveRecord>,
    /// Wall time of the one-thread run, s.
    pub serial_s: f64,
    /// Wall time of the two-worker run, s (None when not measured).
    pub parallel_s: Option<f64>,
    /// Solved along the warm-start tree (otherwise each point cold).
    pub tree: bool,
}

/// Solves `samples` with `jobs` workers: all at once, cold, or level by level along `tree`
/// (each from its parent's record, [`SampleSolver::solve_from_parent`]).
fn solve_all<S: SampleSolver>(
    solver: &S,
    samples: &[Sample],
    jobs: usize,
    budget_s: f64,
    tree: Option<&WarmTree>,
) -> (Vec<SolveRecord>, f64)
where
    S::Record: Into<SolveRecord>,
{
    let t0 = Instant::now();
    let levels = tree.map_or_else(|| vec![(0..samples.len()).collect()], WarmTree::levels);
    let mut recs: Vec<Option<S::Record>> = vec![None; samples.len()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .ok();
    for level in levels {
        let run = |&i: &usize| {
            let deadline = Instant::now() + std::time::Duration::from_secs_f64(budget_s);
            let parent = tree
                .and_then(|t| t.parent[i])
                .and_then(|p| recs[p].as_ref());
            (i, solver.solve_from_parent(&samples[i], parent, deadline))
        };
        let done: Vec<(usize, S::Record)> = match (&pool, jobs > 1) {
            (Some(pool), true) => pool.install(|| level.par_iter().map(run).collect()),
            _ => level.iter().map(run).collect(),
        };
        for (i, r) in done {
            recs[i] = Some(r);
        }
    }
    let out = recs.into_iter().flatten().map(Into::into).collect();
    (out, t0.elapsed().as_secs_f64())
}

/// The warm-start tree of the benchmark's samples: inputs normalised by the strategy's domain
/// box, rooted at the nominal condition (sample 0).
fn bench_tree(cfg: &Config, strategy: Strategy, samples: &[Sample]) -> WarmTree {
    let (v, g, t) = domain_box(cfg, strategy);
    let u = |x: f64, r: [f64; 2]| (x - r[0]) / (r[1] - r[0]).abs().max(1e-12);
    let z: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| [u(s.velocity_m_s, v), u(s.fpa_deg, g), u(s.third, t)])
        .collect();
    let centre = z.first().copied().unwrap_or([0.5; 3]);
    WarmTree::new(&z, centre)
}

/// Run the benchmark of `strategy` (one thread; then `jobs` workers when `jobs > 1`).
pub fn bench_recovery(
    cfg: &Config,
    strategy: Strategy,
    jobs: usize,
    n: usize,
    tree: bool,
) -> anyhow::Result<RecoveryBench> {
    let samples = bench_samples(cfg, strategy, n);
    let budget = cfg.solver.time_budget_s.max(1.0) * 10.0;
    let wt = tree.then(|| bench_tree(cfg, strategy, &samples));
    let wt = wt.as_ref();
    let (records, serial_s, parallel_s) = match strategy {
        Strategy::Rtls => {
            let s = StudySolver::<RtlsTag>::new(cfg)?;
            let (r, t) = solve_all(&s, &samples, 1, budget, wt);
            let p = (jobs > 1).then(|| solve_all(&s, &samples, jobs, budget, wt).1);
            (r, t, p)
        }
        Strategy::Drl => {
            let s = StudySolver::<DrlTag>::new(cfg)?;
            let (r, t) = solve_all(&s, &samples, 1, budget, wt);
            let p = (jobs > 1).then(|| solve_all(&s, &samples, jobs, budget, wt).1);
            (r, t, p)
        }
    };
    Ok(RecoveryBench {
        strategy,
        records,
        serial_s,
        parallel_s,
        tree,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The benchmark as a text table: one row per point, then the medians and totals, then the
/// profile in total (seconds and shares of the one-thread wall time).
pub fn format_recovery_bench(b: &RecoveryBench) -> String {
    let mut s =
        format!(
        "{} recovery solves (one thread{}):\n  {:>7} {:>6} {:>6}  {:<8} {:>9} {:>6} {:>5} {:>7}  \
         {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
        b.strategy,
        if b.tree { ", along the warm-start tree" } else { ", cold" },
        "V [m/s]",
        "γ [°]",
        "third",
        "status",
        "m_f [kg]",
        "solves",
        "iter",
        "time[s]",
        "f+J",
        "hess",
        "factor",
        "solve",
        "other",
        "guess",
        "repro",
        "orch",
    );
    for r in &b.records {
        let p = &r.profile;
        s.push_str(&format!(
            "  {:>7.1} {:>6.2} {:>6.2}  {:<8} {:>9.2} {:>6} {:>5} {:>7.2}  {:>6.2} {:>6.2} {:>6.2} \
             {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2}\n",
            r.velocity_m_s,
            r.fpa_deg,
            r.third,
            r.status,
            r.landing_mass_kg,
            p.nlp_solves,
            p.iterations,
            r.solve_time_s,
            p.eval_values_jacobian_s,
            p.eval_hessian_s,
            p.kkt_factorisation_s,
            p.kkt_solves_s,
            p.nlp_other_s,
            p.first_guess_s,
            p.repropagation_s,
            p.orchestration_s,
        ));
    }
    let times: Vec<f64> = b.records.iter().map(|r| r.solve_time_s).collect();
    let its: Vec<f64> = b
        .records
        .iter()
        .map(|r| r.profile.iterations as f64)
        .collect();
    let solves: Vec<f64> = b
        .records
        .iter()
        .map(|r| r.profile.nlp_solves as f64)
        .collect();
    let ok = b.records.iter().filter(|r| r.feasible).count();
    s.push_str(&format!(
        "  median {:.2} s, worst {:.2} s; median {} NLP solves, {} iterations; {ok}/{} optimal and \
         feasible; total {:.1} s\n",
        median(times.clone()),
        times.iter().cloned().fold(f64::NAN, f64::max),
        median(solves),
        median(its),
        b.records.len(),
        b.serial_s
    ));
    let sum = |f: fn(&SolveProfile) -> f64| b.records.iter().map(|r| f(&r.profile)).sum::<f64>();
    let parts: [(&str, f64); 9] = [
        ("values + Jacobian", sum(|p| p.eval_values_jacobian_s)),
        ("Hessian", sum(|p| p.eval_hessian_s)),
        ("KKT factorisation", sum(|p| p.kkt_factorisation_s)),
        ("KKT solves", sum(|p| p.kkt_solves_s)),
        (
            "rest of the NLP (line search, set-up)",
            sum(|p| p.nlp_other_s),
        ),
        ("first guess", sum(|p| p.first_guess_s)),
        ("re-propagation", sum(|p| p.repropagation_s)),
        (
            "orchestration (assessment, records)",
            sum(|p| p.orchestration_s),
        ),
        ("of the NLP: restoration phases", sum(|p| p.restoration_s)),
    ];
    let total = sum(|p| p.total_s).max(1e-12);
    s.push_str("  where the time goes (all points):\n");
    for (what, t) in parts {
        s.push_str(&format!(
            "    {what:<40} {t:>8.2} s  {:>5.1} %\n",
            100.0 * t / total
        ));
    }
    if let Some(p) = b.parallel_s {
        s.push_str(&format!(
            "  two workers: {:.1} s for the same set → throughput ×{:.2} of one thread (ideal ×2)\n",
            p,
            b.serial_s / p
        ));
    }
    s
}
