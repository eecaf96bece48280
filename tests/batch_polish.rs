//! The batch's polishing pass with a fake, deterministic solver whose outcome depends on the
//! warm start for some samples only: the "trapped" samples land in a worse local optimum when
//! solved cold (mass lowered by a known penalty) and in the true one when warm-started from
//! any solved neighbour; the "misled" samples land in a worse optimum when warm-started (the
//! polish must not keep it); one sample fails cold (polishing recovers it). Every expected
//! figure follows from the fake's definition, so the tests fail if polishing keeps a worse
//! result, misses an improvement, depends on the number of jobs, or redoes or loses attempts
//! on resume.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use mecomap::batch::{final_records, run_batch, BatchOptions, BatchRecord, SampleSolver};
use mecomap::study::Sample;
use mecomap_sampling::PointKind;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Rec {
    id: usize,
    status: String,
    mass_kg: Option<f64>,
    warm_from: Option<usize>,
}

impl BatchRecord for Rec {
    fn id(&self) -> usize {
        self.id
    }
    fn failed(id: usize, status: &str, _reason: &str) -> Self {
        Rec {
            id,
            status: status.into(),
            mass_kg: None,
            warm_from: None,
        }
    }
    fn is_success(&self) -> bool {
        self.status == "solved"
    }
    fn status(&self) -> &str {
        &self.status
    }
    fn csv_header() -> String {
        "id,status,mass_kg,warm_from".into()
    }
    fn csv_row(&self) -> String {
        let w = self.warm_from.map(|w| w.to_string()).unwrap_or_default();
        let m = self.mass_kg.map(|m| format!("{m:.9}")).unwrap_or_default();
        format!("{},{},{m},{w}", self.id, self.status)
    }
    fn trajectory_csv(&self) -> Option<String> {
        self.mass_kg.map(|m| format!("t_s,mass_kg\n0,{m:.9}\n"))
    }
    fn better_than(&self, other: &Self) -> bool {
        match (self.score(), other.score()) {
            (Some(a), Some(b)) => a > b + 0.01,
            (Some(_), None) => true,
            _ => false,
        }
    }
    fn score(&self) -> Option<f64> {
        if self.is_success() {
            self.mass_kg
        } else {
            None
        }
    }
    fn score_unit() -> &'static str {
        "kg"
    }
}

const TRAPPED: [usize; 4] = [3, 8, 14, 22];
const MISLED: [usize; 2] = [5, 17];
const COLD_FAIL: usize = 11;

/// The penalty of a trapped sample's cold optimum, kg.
fn penalty(id: usize) -> f64 {
    5.0 + id as f64
}

fn mass(s: &Sample) -> f64 {
    20_000.0 - 2.0 * s.velocity_m_s + 30.0 * s.fpa_deg.sin() + 0.37 * s.third
}

#[derive(Default)]
struct Fake {
    /// Raise the flag after this many calls.
    stop_after: Option<(usize, Arc<AtomicBool>)>,
    calls: AtomicUsize,
    warm_calls: AtomicUsize,
}

impl SampleSolver for Fake {
    type Record = Rec;
    fn solve(&self, s: &Sample, warm: Option<&Rec>, _deadline: Instant) -> Rec {
        let n = self.calls.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some((k, flag)) = &self.stop_after {
            if n >= *k {
                flag.store(true, Ordering::SeqCst);
            }
        }
        let warm_ok = warm.is_some_and(|w| w.is_success());
        if warm.is_some() {
            self.warm_calls.fetch_add(1, Ordering::SeqCst);
        }
        if s.id == COLD_FAIL && !warm_ok {
            return Rec::failed(s.id, "diverged", "cold");
        }
        let mut m = mass(s);
        if TRAPPED.contains(&s.id) && !warm_ok {
            m -= penalty(s.id);
        }
        if MISLED.contains(&s.id) && warm_ok {
            m -= 100.0;
        }
        Rec {
            id: s.id,
            status: "solved".into(),
            mass_kg: Some(m),
            warm_from: warm.map(|w| w.id),
        }
    }
    // retries decline: the cold failure stays a failure until the polish
    fn retry(&self, _: &Sample, _: &[&Rec], _: usize, _: Instant) -> Option<Rec> {
        None
    }
}

fn samples(n: usize) -> Vec<Sample> {
    (0..n)
        .map(|id| Sample {
            id,
            kind: PointKind::Lhs,
            parts: vec![0],
            velocity_m_s: 1400.0 + 1000.0 * ((id * 7 % n) as f64 / n as f64),
            fpa_deg: 10.0 + 30.0 * ((id * 13 % n) as f64 / n as f64),
            third: 80.0 + 15.0 * ((id * 3 % n) as f64 / n as f64),
        })
        .collect()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mecomap-polish-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(jobs: usize, k: usize) -> BatchOptions {
    BatchOptions {
        jobs,
        progress: false,
        time_budget_s: 10.0,
        retries: 1,
        polish_neighbours: k,
        ..Default::default()
    }
}

const N: usize = 30;
const K: usize = 3;

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("solutions.csv")).unwrap()
}

fn polish_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("polish.json")).unwrap()).unwrap()
}

/// (id, polish_from) of the journal's polishing lines.
fn polish_lines(dir: &Path) -> Vec<(usize, usize)> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap()
        .lines()
        .filter_map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["polish_from"]
                .as_u64()
                .map(|f| (v["id"].as_u64().unwrap() as usize, f as usize))
        })
        .collect()
}

#[test]
fn polish_improves_exactly_the_trapped_samples() {
    let dir = tmp("exact");
    let list = samples(N);
    let solver = Fake::default();
    let sum = run_batch(&dir, "fp", &list, &solver, &opts(2, K)).unwrap();
    eprintln!("{sum}");
    // round 0 (N), no retries (declined), K polishing attempts per sample
    assert_eq!(solver.calls.load(Ordering::SeqCst), N + N * K);
    assert_eq!(solver.warm_calls.load(Ordering::SeqCst), N * K);
    assert_eq!(sum.attempts, N + N * K);
    assert_eq!(sum.succeeded, N);
    assert_eq!(sum.failed, 0);
    let p = sum.polish.as_ref().expect("a polish summary");
    assert_eq!(p.attempts, N * K);
    assert_eq!(p.attempts_total, N * K);
    assert_eq!(p.pending, 0);
    let mut expect_ids: Vec<usize> = TRAPPED.to_vec();
    expect_ids.push(COLD_FAIL);
    expect_ids.sort();
    assert_eq!(p.improved_ids, expect_ids);
    assert_eq!(p.improved, TRAPPED.len() + 1);
    assert_eq!(p.recovered, 1);
    let total: f64 = TRAPPED.iter().map(|&i| penalty(i)).sum();
    assert!(
        (p.total_improvement - total).abs() < 1e-6,
        "{}",
        p.total_improvement
    );
    assert!((p.largest_improvement - penalty(22)).abs() < 1e-6);
    assert_eq!(p.largest_improvement_id, Some(22));
    assert!(sum.to_string().contains("polish (3 neighbours)"), "{sum}");

    // the final records: the true optimum everywhere; the misled samples keep their cold
    // record, the untouched ones too (an equal polish result is not "better")
    let recs: BTreeMap<usize, Rec> = final_records::<Rec>(&dir)
        .unwrap()
        .into_iter()
        .map(|r| (r.id, r))
        .collect();
    assert_eq!(recs.len(), N);
    for s in &list {
        let r = &recs[&s.id];
        assert!(r.is_success(), "{r:?}");
        assert!((r.mass_kg.unwrap() - mass(s)).abs() < 1e-9, "{r:?}");
        let polished = TRAPPED.contains(&s.id) || s.id == COLD_FAIL;
        assert_eq!(r.warm_from.is_some(), polished, "{r:?}");
    }
    // solutions.csv and the trajectories follow the final records
    let text = csv(&dir);
    for id in TRAPPED {
        let row = text.lines().nth(id + 1).unwrap();
        assert!(row.starts_with(&format!("{id},solved,")), "{row}");
        assert!(
            !row.ends_with(','),
            "polished row names its neighbour: {row}"
        );
        let traj = std::fs::read_to_string(dir.join(format!("trajectories/{id:04}.csv"))).unwrap();
        assert!(traj.contains(&format!("{:.9}", mass(&list[id]))), "{traj}");
    }
    let j = polish_json(&dir);
    assert_eq!(j["improved"], TRAPPED.len() + 1);
    assert_eq!(j["unit"], "kg");
    assert_eq!(j["neighbours"], K);
    assert_eq!(
        j["improvements"].as_array().unwrap().len(),
        TRAPPED.len() + 1
    );
    // the recovered sample had no score before
    let rec11 = j["improvements"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["id"] == COLD_FAIL)
        .unwrap();
    assert!(rec11["before"].is_null() && rec11["after"].is_number());
    // every (id, neighbour) once; never the sample itself
    let lines = polish_lines(&dir);
    let mut uniq = lines.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq.len(), N * K);
    assert!(lines.iter().all(|(i, f)| i != f));
    // the failed sample is no polishing neighbour (its pre-polish record failed)
    assert!(lines.iter().all(|(_, f)| *f != COLD_FAIL));

    // a second run does nothing more
    let solver2 = Fake::default();
    let again = run_batch(&dir, "fp", &list, &solver2, &opts(2, K)).unwrap();
    assert_eq!(solver2.calls.load(Ordering::SeqCst), 0);
    assert_eq!(again.polish.as_ref().unwrap().attempts, 0);
    assert_eq!(again.polish.as_ref().unwrap().improved, TRAPPED.len() + 1);
    assert_eq!(csv(&dir), text);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_polish_without_neighbours() {
    let dir = tmp("off");
    let list = samples(N);
    let solver = Fake::default();
    let sum = run_batch(&dir, "fp", &list, &solver, &opts(2, 0)).unwrap();
    assert!(sum.polish.is_none());
    assert_eq!(solver.warm_calls.load(Ordering::SeqCst), 0);
    assert!(!dir.join("polish.json").exists());
    assert!(polish_lines(&dir).is_empty());
    assert_eq!(sum.failed, 1);
    // polishing the same folder later (same fingerprint) adds only the polishing attempts
    let solver = Fake::default();
    let sum = run_batch(&dir, "fp", &list, &solver, &opts(1, 1)).unwrap();
    assert_eq!(solver.calls.load(Ordering::SeqCst), N);
    assert_eq!(sum.failed, 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn polish_is_independent_of_jobs_and_resumable() {
    let list = samples(N);
    let one = tmp("jobs1");
    run_batch(&one, "fp", &list, &Fake::default(), &opts(1, K)).unwrap();
    let two = tmp("jobs2");
    run_batch(&two, "fp", &list, &Fake::default(), &opts(2, K)).unwrap();
    assert_eq!(csv(&one), csv(&two));
    let (p1, p2) = (polish_json(&one), polish_json(&two));
    for key in [
        "improvements",
        "improved_ids",
        "total_improvement",
        "attempts_total",
    ] {
        assert_eq!(p1[key], p2[key], "{key}");
    }

    // interrupted in the middle of the polish (after N + 40 calls), then resumed
    let cut = tmp("stop");
    let flag = Arc::new(AtomicBool::new(false));
    let solver = Fake {
        stop_after: Some((N + 40, flag.clone())),
        ..Default::default()
    };
    let mut o = opts(2, K);
    o.stop = Some(flag);
    let first = run_batch(&cut, "fp", &list, &solver, &o).unwrap();
    assert!(first.interrupted);
    let done = polish_lines(&cut).len();
    assert!((40..N * K).contains(&done), "{done} polishing lines");
    assert_eq!(first.polish.as_ref().unwrap().pending, N * K - done);
    // a torn last line (a crash mid-write) is dropped and its attempt redone
    let jpath = cut.join("journal.jsonl");
    let text = std::fs::read_to_string(&jpath).unwrap();
    std::fs::write(&jpath, &text[..text.len() - 20]).unwrap();
    let solver = Fake::default();
    let second = run_batch(&cut, "fp", &list, &solver, &opts(1, K)).unwrap();
    assert!(!second.interrupted);
    assert_eq!(second.torn_lines, 1);
    assert_eq!(solver.calls.load(Ordering::SeqCst), N * K - done + 1);
    assert_eq!(csv(&cut), csv(&one));
    let mut lines = polish_lines(&cut);
    lines.sort();
    let n = lines.len();
    lines.dedup();
    assert_eq!((n, lines.len()), (N * K, N * K));
    assert_eq!(polish_json(&cut)["improvements"], p1["improvements"]);
    for d in [one, two, cut] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The study's outlier pass polishes only the flagged ids (`BatchOptions::polish_only`): a
/// resumed batch with polishing restricted to two trapped samples makes K attempts for each of
/// them and none for the others, improves exactly those two, reports them in the batch summary
/// and leaves `polish.json` to the caller; resumed again, it solves nothing.
#[test]
fn polish_only_re_solves_the_listed_samples() {
    let dir = tmp("only");
    let list = samples(N);
    let solver = Fake::default();
    run_batch(&dir, "fp", &list, &solver, &opts(2, 0)).unwrap();
    let first = solver.calls.load(Ordering::SeqCst);
    let only: Vec<usize> = TRAPPED.iter().copied().take(2).collect();
    let mut o = opts(2, K);
    o.polish_only = Some(only.clone());
    let sum = run_batch(&dir, "fp", &list, &solver, &o).unwrap();
    assert_eq!(solver.calls.load(Ordering::SeqCst) - first, 2 * K);
    let lines = polish_lines(&dir);
    assert_eq!(lines.len(), 2 * K);
    assert!(lines.iter().all(|(id, _)| only.contains(id)), "{lines:?}");
    let p = sum.polish.expect("polish summary");
    assert_eq!(p.improved_ids, only);
    assert!(!dir.join("polish.json").exists());
    let again = run_batch(&dir, "fp", &list, &solver, &o).unwrap();
    assert_eq!(again.attempts, 0);
    assert_eq!(solver.calls.load(Ordering::SeqCst) - first, 2 * K);
    let _ = std::fs::remove_dir_all(&dir);
}
