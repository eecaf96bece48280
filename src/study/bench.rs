//! `mecomap bench recovery`: the recovery solves of a fixed set of MECO conditions per strategy
//! (the nominal condition and the four points at 25 % / 75 % of the velocity and FPA ranges,
//! at the nominal third variable), solved one at a time on one thread; reports each solve and
//! the median and worst solve time, iterations and success rate (issue: DRL median ≤ 1 s, RTLS
//! ≤ 2 s targets). With `jobs = 2` the same set is also solved by a two-worker pool, and the
//! throughput ratio to the one-thread run is reported (the batch's 2-core scaling).

use std::time::Instant;

use rayon::prelude::*;

use crate::config::{Config, Strategy};
use crate::meco::MecoInputs;

use super::design::Sample;
use super::record::{DrlTag, RtlsTag, SolveRecord};
use super::solve::StudySolver;
use crate::batch::SampleSolver;

/// The benchmark's MECO conditions of a strategy: the five fixed ones, then `n − 5` points of
/// a centred Latin hypercube (seed 1) over velocity and FPA at the nominal third variable.
pub fn bench_samples(cfg: &Config, strategy: Strategy, n: usize) -> Vec<Sample> {
    let nom = MecoInputs::nominal(cfg, strategy);
    let (v, g) = match strategy {
        Strategy::Rtls => (cfg.domain.rtls.velocity_m_s, cfg.domain.rtls.fpa_deg),
        Strategy::Drl => (cfg.domain.drl.velocity_m_s, cfg.domain.drl.fpa_deg),
    };
    let at = |r: [f64; 2], f: f64| r[0] + f * (r[1] - r[0]);
    let mut pts = vec![(nom.velocity_m_s, nom.fpa_deg)];
    for fv in [0.25, 0.75] {
        for fg in [0.25, 0.75] {
            pts.push((at(v, fv), at(g, fg)));
        }
    }
    if n > pts.len() {
        use mecomap_sampling::{Lhs, LhsKind};
        let extra = Lhs::new(n - pts.len(), 2)
            .kind(LhsKind::Centred)
            .seed(1)
            .build()
            .unwrap_or_default();
        pts.extend(extra.iter().map(|p| (at(v, p[0]), at(g, p[1]))));
    }
    pts.into_iter()
        .enumerate()
        .map(|(id, (velocity_m_s, fpa_deg))| Sample {
            id,
            kind: mecomap_sampling::PointKind::Test,
            parts: vec![0],
            velocity_m_s,
            fpa_deg,
            third: nom.third,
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
}

fn solve_all<S: SampleSolver>(
    solver: &S,
    samples: &[Sample],
    jobs: usize,
    budget_s: f64,
) -> (Vec<SolveRecord>, f64)
where
    S::Record: Into<SolveRecord>,
{
    let t0 = Instant::now();
    let run = |s: &Sample| {
        let deadline = Instant::now() + std::time::Duration::from_secs_f64(budget_s);
        solver.solve(s, None, deadline).into()
    };
    let recs: Vec<SolveRecord> = if jobs <= 1 {
        samples.iter().map(run).collect()
    } else {
        match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
            Ok(pool) => pool.install(|| samples.par_iter().map(run).collect()),
            Err(_) => samples.iter().map(run).collect(),
        }
    };
    (recs, t0.elapsed().as_secs_f64())
}

/// Run the benchmark of `strategy` (one thread; then `jobs` workers when `jobs > 1`).
pub fn bench_recovery(
    cfg: &Config,
    strategy: Strategy,
    jobs: usize,
    n: usize,
) -> anyhow::Result<RecoveryBench> {
    let samples = bench_samples(cfg, strategy, n);
    let budget = cfg.solver.time_budget_s.max(1.0) * 10.0;
    let (records, serial_s, parallel_s) = match strategy {
        Strategy::Rtls => {
            let s = StudySolver::<RtlsTag>::new(cfg)?;
            let (r, t) = solve_all(&s, &samples, 1, budget);
            let p = (jobs > 1).then(|| solve_all(&s, &samples, jobs, budget).1);
            (r, t, p)
        }
        Strategy::Drl => {
            let s = StudySolver::<DrlTag>::new(cfg)?;
            let (r, t) = solve_all(&s, &samples, 1, budget);
            let p = (jobs > 1).then(|| solve_all(&s, &samples, jobs, budget).1);
            (r, t, p)
        }
    };
    Ok(RecoveryBench {
        strategy,
        records,
        serial_s,
        parallel_s,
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

/// The benchmark as a text table.
pub fn format_recovery_bench(b: &RecoveryBench) -> String {
    let mut s = format!(
        "{} recovery solves (one thread):\n  {:>8} {:>7} {:>8}  {:<18} {:>10} {:>6} {:>8}\n",
        b.strategy, "V [m/s]", "γ [°]", "third", "status", "m_f [kg]", "iter", "time [s]"
    );
    for r in &b.records {
        s.push_str(&format!(
            "  {:>8.1} {:>7.2} {:>8.2}  {:<18} {:>10.2} {:>6} {:>8.2}\n",
            r.velocity_m_s,
            r.fpa_deg,
            r.third,
            r.status,
            r.landing_mass_kg,
            r.iterations,
            r.solve_time_s
        ));
    }
    let times: Vec<f64> = b.records.iter().map(|r| r.solve_time_s).collect();
    let its: Vec<f64> = b.records.iter().map(|r| r.iterations as f64).collect();
    let ok = b.records.iter().filter(|r| r.status == "optimal").count();
    s.push_str(&format!(
        "  median {:.2} s, worst {:.2} s; median {} iterations; {ok}/{} optimal; total {:.1} s\n",
        median(times.clone()),
        times.iter().cloned().fold(f64::NAN, f64::max),
        median(its),
        b.records.len(),
        b.serial_s
    ));
    if let Some(p) = b.parallel_s {
        s.push_str(&format!(
            "  two workers: {:.1} s for the same set → throughput ×{:.2} of one thread (ideal ×2)\n",
            p,
            b.serial_s / p
        ));
    }
    s
}
