//! Random inputs never crash the program (issue #20): seeded random configurations (values
//! inside and outside the accepted ranges, and corrupted TOML text) are either accepted and
//! usable or refused with one line naming the file; random MECO conditions far outside the
//! paper's domains — slow, fast, steep, upside-down flight-path angles, on the pad, low, high —
//! solved through the study's batch (journal, panic isolation, time budget) each end with a
//! recorded status, within their time budget.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use mecomap::batch::{run_batch, BatchOptions, Sample};
use mecomap::config::{Config, Strategy};
use mecomap::study::record::{DrlTag, RtlsTag};
use mecomap::study::StudySolver;
use mecomap_sampling::PointKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mecomap-fuzz-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every numeric leaf of a TOML tree, as a path of keys.
fn numeric_leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(k.clone());
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path.clone()),
        _ => {}
    }
}

fn leaf_mut<'a>(v: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
    path.iter()
        .fold(v, |v, k| &mut v.as_table_mut().unwrap()[k])
}

/// A random replacement of a numeric value: near the default (mostly accepted), zero,
/// negative, huge, or not finite.
fn perturb(rng: &mut ChaCha8Rng, old: &toml::Value) -> toml::Value {
    let x = old
        .as_float()
        .or(old.as_integer().map(|i| i as f64))
        .unwrap_or(1.0);
    let new = match rng.gen_range(0..6) {
        0 | 1 => x * rng.gen_range(0.5..1.5),
        2 => 0.0,
        3 => -x.abs() - 1.0,
        4 => 1e12,
        _ => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.gen_range(0..3)],
    };
    match old {
        toml::Value::Integer(_) if new.is_finite() && new.abs() < 1e15 => {
            toml::Value::Integer(new.round() as i64)
        }
        _ => toml::Value::Float(new),
    }
}

/// Loads `text` as the configuration file `path`: either a configuration that builds its
/// dynamics and both designs without a panic, or one error line naming the file.
fn load_or_refuse(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).unwrap();
    let outcome = catch_unwind(AssertUnwindSafe(|| match Config::from_file(path) {
        Ok(cfg) => {
            // what a run does first with a configuration; errors are fine, panics are not
            let _ = mecomap::dynamics::RecoveryDynamics::from_config(&cfg);
            for s in [Strategy::Rtls, Strategy::Drl] {
                let _ = mecomap::study::StudyDesign::from_config(&cfg, s);
            }
            Ok(())
        }
        Err(e) => Err(e.to_string()),
    }));
    match outcome {
        Err(_) => panic!("panic on the configuration:\n{text}"),
        Ok(Err(msg)) => {
            assert_eq!(msg.lines().count(), 1, "one line: {msg}");
            assert!(
                msg.contains(&path.display().to_string()),
                "names the file: {msg}"
            );
            Err(msg)
        }
        Ok(Ok(())) => Ok(()),
    }
}

/// 200 random configurations: one to three numeric keys of the full default configuration
/// replaced (inside and outside their ranges); then 60 corruptions of the TOML text (a byte
/// replaced, a line cut, a line duplicated). No panic; each accepted or refused in one line.
#[test]
fn random_configurations_are_accepted_or_refused_in_one_line() {
    let dir = scratch("configs");
    let path = dir.join("fuzz.toml");
    let base_text = Config::default().to_toml_string();
    let base: toml::Value = toml::from_str(&base_text).unwrap();
    let mut leaves = Vec::new();
    numeric_leaves(&base, &mut Vec::new(), &mut leaves);
    assert!(leaves.len() > 40, "{} numeric keys", leaves.len());
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let (mut accepted, mut refused) = (0, 0);
    for _ in 0..200 {
        let mut v = base.clone();
        for _ in 0..rng.gen_range(1..=3) {
            let leaf = &leaves[rng.gen_range(0..leaves.len())];
            let slot = leaf_mut(&mut v, leaf);
            *slot = perturb(&mut rng, slot);
        }
        let text = toml::to_string(&v).unwrap();
        match load_or_refuse(&path, &text) {
            Ok(()) => accepted += 1,
            Err(_) => refused += 1,
        }
    }
    let lines: Vec<&str> = base_text.lines().collect();
    for _ in 0..60 {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let i = rng.gen_range(0..l.len());
        match rng.gen_range(0..3) {
            0 => {
                let mut b = l[i].clone().into_bytes();
                if !b.is_empty() {
                    let k = rng.gen_range(0..b.len());
                    b[k] = b"=[]\"#x0.,"[rng.gen_range(0..9)];
                }
                l[i] = String::from_utf8_lossy(&b).into_owned();
            }
            1 => {
                let cut = l[i].len() / 2;
                l[i] = l[i].chars().take(cut).collect();
            }
            _ => {
                let dup = l[i].clone();
                l.insert(i, dup);
            }
        }
        match load_or_refuse(&path, &l.join("\n")) {
            Ok(()) => accepted += 1,
            Err(_) => refused += 1,
        }
    }
    eprintln!("random configurations: {accepted} accepted, {refused} refused");
    assert!(
        accepted > 20 && refused > 20,
        "{accepted} accepted, {refused} refused"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A random MECO condition inside the ranges `mecomap solve` accepts (speed > 0, FPA in
/// (−90°, 90°), downrange > 0, altitude in (0, 1000] km), skewed to the extremes.
fn random_meco(rng: &mut ChaCha8Rng, id: usize, strategy: Strategy) -> Sample {
    let velocity_m_s = match rng.gen_range(0..4) {
        0 => rng.gen_range(1.0..200.0),
        1 => rng.gen_range(3000.0..6000.0),
        _ => rng.gen_range(200.0..3000.0),
    };
    let fpa_deg = match rng.gen_range(0..4) {
        0 => rng.gen_range(-89.0..-30.0),
        1 => rng.gen_range(80.0..89.9),
        _ => rng.gen_range(-30.0..80.0),
    };
    let third = match (strategy, rng.gen_range(0..3)) {
        (Strategy::Rtls, 0) => rng.gen_range(0.001..1.0),
        (Strategy::Rtls, _) => rng.gen_range(1.0..400.0),
        (Strategy::Drl, 0) => rng.gen_range(0.5..10.0),
        (Strategy::Drl, 1) => rng.gen_range(150.0..1000.0),
        (Strategy::Drl, _) => rng.gen_range(10.0..150.0),
    };
    Sample {
        id,
        kind: PointKind::Lhs,
        parts: vec![0],
        velocity_m_s,
        fpa_deg,
        third,
    }
}

/// How far past its budget an attempt may return: the last unit of work that started before
/// the deadline (an NLP iteration, one guidance descent, one re-propagation) finishes.
const ATTEMPT_OVERRUN_FACTOR: f64 = 1.2;
const ATTEMPT_OVERRUN_S: f64 = 3.0;

/// What a run of random MECO solves found: statuses by kind per strategy, the slowest attempt.
#[derive(Default)]
struct FuzzReport {
    by_status: std::collections::BTreeMap<String, usize>,
    solves: usize,
    slowest_s: f64,
    slowest: String,
}

/// `n` random MECO solves per strategy (seeded by `seed`) on 4-segment meshes through the
/// study's batch (2 jobs, no retries, `budget_s` per attempt), each checked: a journal record
/// with a status, a reason when it is not optimal, no panic, back within its time limit.
fn random_meco_solves(n: usize, seed: u64, budget_s: f64, verbose: bool) -> FuzzReport {
    let mut cfg = Config::default();
    cfg.solver.segments_per_phase = 4;
    cfg.solver.aero_coast_segments = 4;
    cfg.solver.max_iterations = 120;
    cfg.solver.multistarts = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = FuzzReport::default();
    for strategy in [Strategy::Rtls, Strategy::Drl] {
        let samples: Vec<Sample> = (0..n).map(|i| random_meco(&mut rng, i, strategy)).collect();
        let dir = scratch(&format!("{}-{seed}", strategy.name()));
        let opts = BatchOptions {
            jobs: 2,
            progress: false,
            retries: 0,
            time_budget_s: budget_s,
            ..Default::default()
        };
        let summary = match strategy {
            Strategy::Rtls => {
                let s = StudySolver::<RtlsTag>::new(&cfg).unwrap();
                run_batch(&dir, "fuzz", &samples, &s, &opts).unwrap()
            }
            Strategy::Drl => {
                let s = StudySolver::<DrlTag>::new(&cfg).unwrap();
                run_batch(&dir, "fuzz", &samples, &s, &opts).unwrap()
            }
        };
        eprintln!("{strategy}: {:?}", summary.by_status);
        assert_eq!(summary.pending, 0, "{summary}");
        assert_eq!(
            summary.succeeded + summary.failed,
            samples.len(),
            "{summary}"
        );
        assert!(!summary.by_status.contains_key("panic"), "{summary}");
        let journal = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
        let entries: Vec<serde_json::Value> = journal
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(entries.len(), samples.len());
        for e in &entries {
            let s = &samples[e["id"].as_u64().unwrap() as usize];
            let status = e["record"]["status"].as_str().unwrap_or("");
            let reason = e["record"]["reason"].as_str().unwrap_or("");
            let elapsed = e["elapsed_s"].as_f64().unwrap();
            let line = format!(
                "{strategy} {:.1} m/s, {:.2} deg, {:.3} km: {status} ({elapsed:.1} s) {reason}",
                s.velocity_m_s, s.fpa_deg, s.third,
            );
            if verbose {
                eprintln!("{line}");
            }
            assert!(!status.is_empty(), "{e}");
            assert!(status == "optimal" || !reason.is_empty(), "no reason: {e}");
            assert!(
                elapsed <= ATTEMPT_OVERRUN_FACTOR * budget_s + ATTEMPT_OVERRUN_S,
                "past the time limit: {line}"
            );
            *report
                .by_status
                .entry(format!("{strategy} {status}"))
                .or_default() += 1;
            report.solves += 1;
            if elapsed > report.slowest_s {
                report.slowest_s = elapsed;
                report.slowest = line;
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    eprintln!(
        "{} solves, panics: 0, statuses: {:?}; slowest attempt {:.1} s (budget {budget_s} s): {}",
        report.solves, report.by_status, report.slowest_s, report.slowest
    );
    report
}

/// 20 random MECO solves (10 per strategy) on small meshes through the study's batch: every
/// sample gets a journal record with a status and, when it is not optimal, a reason; none is
/// a panic, and none runs past its time limit. The wall-clock budget is observed by every NLP
/// iteration, by the first guess's search over entry burns (one candidate descent at a time)
/// and by the stages between the NLP solves (structures, mesh refinement, margin problem), so
/// an attempt overruns it by at most one such unit of work; the bound asserted here is
/// 1.2 × budget + 3 s, and the test prints the slowest attempt.
#[test]
fn random_meco_solves_end_with_a_recorded_status() {
    let r = random_meco_solves(10, 1000, 10.0, true);
    assert_eq!(r.solves, 20);
}

/// The same checks on 1000 random MECO solves (500 per strategy, another seed, 5 s budget);
/// its figure (statuses by kind, the slowest attempt) is in `docs/validation.md`:
/// `cargo test --test suite fuzz::thousand -- --ignored --nocapture` (33 min on 2 cores).
#[test]
#[ignore = "expensive: 1000 solves, about half an hour on 2 cores"]
fn thousand_random_meco_solves_end_with_a_recorded_status() {
    let r = random_meco_solves(500, 2026, 5.0, false);
    assert_eq!(r.solves, 1000);
}
