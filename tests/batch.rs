//! The batch machinery with a fake solver: every id recorded once, panics and time budgets
//! contained, retries warm-started from the nearest solved neighbour, resume after an
//! interruption (torn journal line, and a real SIGKILL of a child process), refusal of a folder
//! of another study, shards merged equal to an unsharded run, results independent of the number
//! of jobs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mecomap::batch::{
    merge, run_batch, BatchError, BatchOptions, BatchRecord, SampleSolver, Shard,
};
use mecomap::study::Sample;
use mecomap_sampling::PointKind;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Rec {
    id: usize,
    status: String,
    reason: String,
    mass_kg: Option<f64>,
    warm_from: Option<usize>,
    attempt: usize,
    over_budget: bool,
}

impl BatchRecord for Rec {
    fn id(&self) -> usize {
        self.id
    }
    fn failed(id: usize, status: &str, reason: &str) -> Self {
        Rec {
            id,
            status: status.into(),
            reason: reason.into(),
            mass_kg: None,
            warm_from: None,
            attempt: 0,
            over_budget: false,
        }
    }
    fn is_success(&self) -> bool {
        self.status == "solved"
    }
    fn status(&self) -> &str {
        &self.status
    }
    fn csv_header() -> String {
        "id,status,mass_kg,warm_from,attempt".into()
    }
    fn csv_row(&self) -> String {
        let w = self.warm_from.map(|w| w.to_string()).unwrap_or_default();
        format!(
            "{},{},{:.9},{},{}",
            self.id,
            self.status,
            self.mass_kg.unwrap_or(f64::NAN),
            w,
            self.attempt
        )
    }
    fn trajectory_csv(&self) -> Option<String> {
        self.is_success()
            .then(|| format!("t_s,mass_kg\n0,{:.9}\n", self.mass_kg.unwrap_or(f64::NAN)))
    }
    fn note_over_budget(&mut self, _elapsed_s: f64, _budget_s: f64) {
        self.over_budget = true;
    }
}

/// A fake solve: mass = a smooth function of the inputs.
#[derive(Default)]
struct Fake {
    sleep_ms: u64,
    panic_ids: Vec<usize>,
    /// Ignore the deadline, sleep 300 ms, succeed.
    slow_ids: Vec<usize>,
    /// Work until the deadline, then give up (cooperative budget).
    coop_ids: Vec<usize>,
    /// Fail without a warm start.
    cold_fail_ids: Vec<usize>,
    /// Raise the flag after this many solves.
    stop_after: Option<(usize, Arc<AtomicBool>)>,
    calls: AtomicUsize,
    seen: Mutex<Vec<usize>>,
}

fn mass(s: &Sample) -> f64 {
    20_000.0 - 2.0 * s.velocity_m_s + 30.0 * s.fpa_deg.sin() + 0.37 * s.third
}

impl SampleSolver for Fake {
    type Record = Rec;
    fn solve(&self, s: &Sample, warm: Option<&Rec>, deadline: Instant) -> Rec {
        let n = self.calls.fetch_add(1, Ordering::SeqCst) + 1;
        self.seen.lock().unwrap().push(s.id);
        std::thread::sleep(Duration::from_millis(self.sleep_ms));
        if let Some((k, flag)) = &self.stop_after {
            if n >= *k {
                flag.store(true, Ordering::SeqCst);
            }
        }
        if self.panic_ids.contains(&s.id) {
            panic!("boom {}", s.id);
        }
        if self.coop_ids.contains(&s.id) {
            while Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(2));
            }
            return Rec::failed(s.id, "stopped_at_deadline", "");
        }
        if self.slow_ids.contains(&s.id) {
            std::thread::sleep(Duration::from_millis(300));
        }
        if warm.is_none() && self.cold_fail_ids.contains(&s.id) {
            return Rec::failed(s.id, "diverged", "cold start");
        }
        Rec {
            id: s.id,
            status: "solved".into(),
            reason: String::new(),
            mass_kg: Some(mass(s)),
            warm_from: warm.map(|w| w.id),
            attempt: 0,
            over_budget: false,
        }
    }
}

/// Samples on a skewed grid (velocity in m/s, fpa in deg, third in km).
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
    let d = std::env::temp_dir().join(format!("mecomap-batch-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(jobs: usize) -> BatchOptions {
    BatchOptions {
        jobs,
        progress: false,
        time_budget_s: 10.0,
        retries: 2,
        ..Default::default()
    }
}

/// Journal lines as (id, round, status), asserting every line parses.
fn journal(dir: &Path) -> Vec<(usize, usize, String)> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (
                v["id"].as_u64().unwrap() as usize,
                v["round"].as_u64().unwrap() as usize,
                v["record"]["status"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("solutions.csv")).unwrap()
}

fn csv_rows(dir: &Path) -> BTreeMap<usize, Vec<String>> {
    csv(dir)
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<String> = l.split(',').map(String::from).collect();
            (f[0].parse().unwrap(), f)
        })
        .collect()
}

#[test]
fn all_ids_recorded_exactly_once() {
    let dir = tmp("once");
    let list = samples(37);
    let solver = Fake {
        sleep_ms: 2,
        ..Default::default()
    };
    let s = run_batch(&dir, "fp", &list, &solver, &opts(2)).unwrap();
    assert_eq!((s.share, s.succeeded, s.failed, s.pending), (37, 37, 0, 0));
    assert_eq!(s.attempts, 37);
    let mut ids: Vec<usize> = journal(&dir).iter().map(|e| e.0).collect();
    ids.sort();
    assert_eq!(ids, (0..37).collect::<Vec<_>>());
    let rows = csv_rows(&dir);
    assert_eq!(
        rows.keys().copied().collect::<Vec<_>>(),
        (0..37).collect::<Vec<_>>()
    );
    // Rows in id order in the file.
    let order: Vec<usize> = csv(&dir)
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(order, (0..37).collect::<Vec<_>>());
    let m: f64 = rows[&12][2].parse().unwrap();
    assert!((m - mass(&list[12])).abs() < 1e-6);
    assert!(dir.join("trajectories/0036.csv").exists());
    // A second run solves nothing.
    let s2 = run_batch(&dir, "fp", &list, &solver, &opts(2)).unwrap();
    assert_eq!((s2.attempts, s2.already_done), (0, 37));
    assert_eq!(solver.calls.load(Ordering::SeqCst), 37);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn panic_is_contained_and_recorded() {
    let dir = tmp("panic");
    let list = samples(30);
    let solver = Fake {
        panic_ids: vec![5],
        ..Default::default()
    };
    let mut o = opts(2);
    o.retries = 1;
    let s = run_batch(&dir, "fp", &list, &solver, &o).unwrap();
    assert_eq!((s.succeeded, s.failed), (29, 1));
    assert_eq!(s.by_status.get("panic"), Some(&1));
    // First attempt and one retry (warm-started from a neighbour, panics again).
    let j = journal(&dir);
    let five: Vec<_> = j.iter().filter(|e| e.0 == 5).collect();
    assert_eq!(five.len(), 2);
    assert!(five.iter().all(|e| e.2 == "panic"));
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
    assert!(text.contains("boom 5"), "the panic message is kept");
    assert_eq!(csv_rows(&dir)[&5][1], "panic");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn time_budget_is_enforced_cooperatively() {
    let dir = tmp("budget");
    let list = samples(8);
    let solver = Fake {
        coop_ids: vec![2],
        slow_ids: vec![3],
        ..Default::default()
    };
    let mut o = opts(2);
    o.time_budget_s = 0.1;
    o.retries = 0;
    let s = run_batch(&dir, "fp", &list, &solver, &o).unwrap();
    let rows = csv_rows(&dir);
    assert_eq!(rows[&2][1], "time_budget");
    // A late success is kept and flagged.
    assert_eq!(rows[&3][1], "solved");
    assert_eq!(s.over_budget, 1);
    assert_eq!((s.succeeded, s.failed), (7, 1));
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
    let late: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|v: &serde_json::Value| v["id"] == 3)
        .collect();
    assert_eq!(late[0]["over_budget"], true);
    assert_eq!(late[0]["record"]["over_budget"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The nearest solved neighbour computed independently (normalised by min/max per axis).
fn brute_nearest(list: &[Sample], id: usize, exclude: &[usize]) -> usize {
    let ax = |s: &Sample| [s.velocity_m_s, s.fpa_deg, s.third];
    let lo: Vec<f64> = (0..3)
        .map(|k| list.iter().map(|s| ax(s)[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..3)
        .map(|k| {
            list.iter()
                .map(|s| ax(s)[k])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let d = |a: &Sample, b: &Sample| -> f64 {
        (0..3)
            .map(|k| ((ax(a)[k] - ax(b)[k]) / (hi[k] - lo[k])).powi(2))
            .sum()
    };
    list.iter()
        .filter(|s| s.id != id && !exclude.contains(&s.id))
        .min_by(|a, b| d(a, &list[id]).total_cmp(&d(b, &list[id])))
        .unwrap()
        .id
}

#[test]
fn failed_solves_are_retried_from_the_nearest_neighbour() {
    let dir = tmp("retry");
    let list = samples(25);
    let bad = vec![4, 9, 17];
    let solver = Fake {
        cold_fail_ids: bad.clone(),
        ..Default::default()
    };
    let s = run_batch(&dir, "fp", &list, &solver, &opts(2)).unwrap();
    assert_eq!((s.succeeded, s.failed, s.recovered_by_retry), (25, 0, 3));
    let rows = csv_rows(&dir);
    for &id in &bad {
        let expect = brute_nearest(&list, id, &bad);
        assert_eq!(rows[&id][3], expect.to_string(), "warm start of {id}");
    }
    // Without retries they stay failed.
    let dir0 = tmp("retry0");
    let mut o = opts(1);
    o.retries = 0;
    let s0 = run_batch(&dir0, "fp", &list, &solver, &o).unwrap();
    assert_eq!(s0.by_status.get("diverged"), Some(&3));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dir0);
}

#[test]
fn resume_after_interruption_and_torn_line_solves_only_missing_ids() {
    let list = samples(40);
    let mk = |stop: Option<(usize, Arc<AtomicBool>)>| Fake {
        sleep_ms: 3,
        panic_ids: vec![11],
        cold_fail_ids: vec![20],
        stop_after: stop,
        ..Default::default()
    };
    // Reference: uninterrupted.
    let dref = tmp("resume-ref");
    run_batch(&dref, "fp", &list, &mk(None), &opts(2)).unwrap();

    let dir = tmp("resume");
    let flag = Arc::new(AtomicBool::new(false));
    let first = mk(Some((10, flag.clone())));
    let mut o = opts(2);
    o.stop = Some(flag.clone());
    let s1 = run_batch(&dir, "fp", &list, &first, &o).unwrap();
    assert!(s1.interrupted);
    let done1: Vec<usize> = journal(&dir).iter().map(|e| e.0).collect();
    assert!(
        (10..=12).contains(&done1.len()),
        "{} journaled",
        done1.len()
    );
    assert_eq!(s1.pending, 40 - done1.len());
    // A crash in the middle of writing the next line.
    let mut text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
    text.push_str(r#"{"id":39,"round":0,"elapsed_s":0.01,"over_budget":false,"rec"#);
    std::fs::write(dir.join("journal.jsonl"), text).unwrap();

    let second = mk(None);
    let s2 = run_batch(&dir, "fp", &list, &second, &opts(2)).unwrap();
    assert_eq!(s2.torn_lines, 1);
    assert!(!s2.interrupted);
    let mut again: Vec<usize> = second.seen.lock().unwrap().clone();
    again.sort();
    // Sample 20 fails cold and is retried once, 11 panics on every attempt (3 in all); an id
    // journaled by the first run needs only its remaining retries.
    let extra = |id: usize| match id {
        20 => 1,
        11 => 2,
        _ => 0,
    };
    let mut missing: Vec<usize> = Vec::new();
    for id in 0..40 {
        let n = usize::from(!done1.contains(&id)) + extra(id);
        missing.extend(std::iter::repeat_n(id, n));
    }
    missing.sort();
    assert_eq!(
        again, missing,
        "the resumed run solves only the missing ids"
    );
    let j = journal(&dir);
    for id in 0..40 {
        let n = j.iter().filter(|e| e.0 == id).count();
        assert_eq!(n, 1 + extra(id), "journal entries of {id}");
    }
    assert_eq!(
        csv(&dir),
        csv(&dref),
        "resumed run equals the uninterrupted one"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dref);
}

#[test]
fn folder_of_another_study_or_shard_is_refused() {
    let dir = tmp("fingerprint");
    let list = samples(6);
    let solver = Fake::default();
    run_batch(&dir, "config-A", &list, &solver, &opts(1)).unwrap();
    let err = run_batch(&dir, "config-B", &list, &solver, &opts(1)).unwrap_err();
    assert!(matches!(err, BatchError::FingerprintMismatch { .. }));
    let msg = err.to_string();
    assert!(msg.contains(&dir.display().to_string()), "{msg}");
    assert!(msg.contains("--out"), "{msg}");
    let mut o = opts(1);
    o.shard = Some(Shard::new(1, 2).unwrap());
    let err = run_batch(&dir, "config-A", &list, &solver, &o).unwrap_err();
    assert!(matches!(err, BatchError::ShardMismatch { .. }), "{err}");
    // Nothing was solved by the refused runs.
    assert_eq!(solver.calls.load(Ordering::SeqCst), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #20: a byte flipped in the middle of the journal: the line is reported with its
/// number and skipped, left in the file as it is, the good lines are kept, and only the sample
/// whose line was lost is solved again.
#[test]
fn corrupt_journal_line_is_reported_and_skipped() {
    let dir = tmp("corrupt-line");
    let list = samples(6);
    let solver = Fake::default();
    run_batch(&dir, "fp", &list, &solver, &opts(1)).unwrap();
    let path = dir.join("journal.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    assert_eq!(lines.len(), 6);
    let lost: serde_json::Value = serde_json::from_str(&lines[2]).unwrap();
    let lost_id = lost["id"].as_u64().unwrap() as usize;
    // flip one byte in the middle of line 3: a colon becomes a letter
    let k = lines[2].find(':').unwrap();
    lines[2].replace_range(k..k + 1, "x");
    let corrupted = lines.join("\n") + "\n";
    std::fs::write(&path, &corrupted).unwrap();

    let s = run_batch(&dir, "fp", &list, &solver, &opts(1)).unwrap();
    assert_eq!(s.corrupt_lines, vec![3], "{s}");
    assert!(
        s.to_string().contains("corrupt journal line 3 skipped"),
        "{s}"
    );
    assert_eq!(s.attempts, 1, "only the lost sample is solved again: {s}");
    assert_eq!(solver.seen.lock().unwrap().last().copied(), Some(lost_id));
    assert_eq!(s.succeeded, 6, "{s}");
    let after = std::fs::read_to_string(&path).unwrap();
    assert!(
        after.starts_with(&corrupted),
        "the file keeps every line as it was"
    );
    assert_eq!(after.lines().count(), 7);
    assert_eq!(csv(&dir).lines().count(), 7, "a header and six rows");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #20: a folder made by another version of the program is refused with one line naming
/// both versions; with `resume_other_version` (`run --resume-anyway`) its journal is kept aside
/// under the old version's name and every sample is solved again, so the two versions'
/// results never mix.
#[test]
fn folder_of_another_version_is_refused_or_resolved_anew() {
    let dir = tmp("version");
    let list = samples(6);
    let solver = Fake::default();
    run_batch(&dir, "config-A", &list, &solver, &opts(1)).unwrap();
    assert_eq!(solver.calls.load(Ordering::SeqCst), 6);
    // the folder as an older version left it
    let meta_path = dir.join("study.json");
    let ours: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&meta_path).unwrap()).unwrap();
    let ours_by = ours["created_by"].as_str().unwrap().to_string();
    let mut old = ours.clone();
    old["created_by"] = "mecomap 0.0.9".into();
    std::fs::write(&meta_path, serde_json::to_string_pretty(&old).unwrap()).unwrap();
    let journal_before = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();

    let err = run_batch(&dir, "config-A", &list, &solver, &opts(1)).unwrap_err();
    assert!(matches!(err, BatchError::VersionMismatch { .. }), "{err}");
    let msg = err.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    for part in [
        "mecomap 0.0.9",
        ours_by.as_str(),
        "--resume-anyway",
        "--out",
    ] {
        assert!(msg.contains(part), "{part} in: {msg}");
    }
    assert_eq!(solver.calls.load(Ordering::SeqCst), 6, "nothing solved");
    assert_eq!(
        std::fs::read_to_string(dir.join("journal.jsonl")).unwrap(),
        journal_before,
        "the refused run left the journal as it was"
    );

    // another configuration is still refused, with or without the flag
    let mut o = opts(1);
    o.resume_other_version = true;
    let err = run_batch(&dir, "config-B", &list, &solver, &o).unwrap_err();
    assert!(
        matches!(err, BatchError::FingerprintMismatch { .. }),
        "{err}"
    );

    let summary = run_batch(&dir, "config-A", &list, &solver, &o).unwrap();
    assert_eq!(summary.already_done, 0);
    assert_eq!(summary.attempts, 6, "every sample solved again");
    assert_eq!(solver.calls.load(Ordering::SeqCst), 12);
    let kept = dir.join("journal.mecomap-0.0.9.jsonl");
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), journal_before);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&meta_path).unwrap()).unwrap();
    assert_eq!(meta["created_by"].as_str().unwrap(), ours_by);
    assert_eq!(
        journal(&dir).len(),
        6,
        "the journal holds this version's solves only"
    );
    // and the folder now resumes normally: nothing left to do
    let again = run_batch(&dir, "config-A", &list, &solver, &opts(1)).unwrap();
    assert_eq!(again.attempts, 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merged_shards_equal_the_unsharded_run() {
    let list = samples(23);
    let solver = || Fake {
        panic_ids: vec![7],
        ..Default::default()
    };
    let whole = tmp("shard-whole");
    run_batch(&whole, "fp", &list, &solver(), &opts(2)).unwrap();
    let mut dirs = Vec::new();
    for k in 1..=2 {
        let d = tmp(&format!("shard-{k}"));
        let mut o = opts(2);
        o.shard = Some(format!("{k}/2").parse().unwrap());
        let s = run_batch(&d, "fp", &list, &solver(), &o).unwrap();
        assert_eq!(s.share, if k == 1 { 12 } else { 11 });
        dirs.push(d);
    }
    let out = tmp("shard-merged");
    let partial = merge::<Rec>(&dirs[..1], &out).unwrap();
    assert_eq!(
        partial.missing_ids,
        (0..23).filter(|i| i % 2 == 1).collect::<Vec<_>>()
    );
    let m = merge::<Rec>(&dirs, &out).unwrap();
    assert!(m.missing_ids.is_empty());
    assert_eq!((m.records, m.succeeded), (23, 22));
    assert_eq!(csv(&out), csv(&whole));
    assert!(out.join("trajectories/0022.csv").exists());
    // The merged folder is a whole-study folder: a run into it has nothing left to do.
    let again = solver();
    let s = run_batch(&out, "fp", &list, &again, &opts(2)).unwrap();
    assert_eq!(s.attempts, 0);
    // Folders of different studies do not merge.
    let other = tmp("shard-other");
    run_batch(&other, "other", &list, &solver(), &opts(1)).unwrap();
    let err = merge::<Rec>(&[dirs[0].clone(), other.clone()], &tmp("shard-bad")).unwrap_err();
    assert!(matches!(err, BatchError::Merge(_)), "{err}");
    for d in dirs.iter().chain([&whole, &out, &other]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let list = samples(31);
    let solver = || Fake {
        sleep_ms: 1,
        panic_ids: vec![3],
        cold_fail_ids: vec![0, 8, 15, 16, 30],
        ..Default::default()
    };
    let d1 = tmp("jobs1");
    let d2 = tmp("jobs2");
    let s1 = run_batch(&d1, "fp", &list, &solver(), &opts(1)).unwrap();
    let s2 = run_batch(&d2, "fp", &list, &solver(), &opts(2)).unwrap();
    assert_eq!(s1.by_status, s2.by_status);
    assert_eq!(csv(&d1), csv(&d2));
    assert_eq!(s1.recovered_by_retry, 5);
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d2);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let dir = tmp("bad");
    let mut list = samples(4);
    list[2].fpa_deg = f64::NAN;
    let e = run_batch(&dir, "fp", &list, &Fake::default(), &opts(1)).unwrap_err();
    assert!(e.to_string().contains("sample 2"), "{e}");
    let mut o = opts(1);
    o.time_budget_s = 0.0;
    assert!(run_batch(&dir, "fp", &samples(4), &Fake::default(), &o).is_err());
    assert!("0/3".parse::<Shard>().is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Child half of the SIGKILL test: runs a slow batch into the folder named by the environment.
#[test]
#[ignore = "run by sigkill_mid_batch_then_resume as a child process"]
fn child_batch() {
    let Ok(dir) = std::env::var("MECOMAP_BATCH_CHILD_DIR") else {
        return;
    };
    let solver = Fake {
        sleep_ms: 100,
        ..Default::default()
    };
    run_batch(Path::new(&dir), "fp", &samples(60), &solver, &opts(2)).unwrap();
}

#[test]
fn sigkill_mid_batch_then_resume() {
    let dir = tmp("sigkill");
    let exe = std::env::current_exe().unwrap();
    let mut child = std::process::Command::new(exe)
        .args([
            "--ignored",
            "--exact",
            "batch::child_batch",
            "--test-threads",
            "1",
        ])
        .env("MECOMAP_BATCH_CHILD_DIR", &dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let lines = || {
        std::fs::read_to_string(dir.join("journal.jsonl"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    while lines() < 6 && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let done = lines();
    assert!((6..60).contains(&done), "{done} lines when killed");
    let solver = Fake::default();
    let s = run_batch(&dir, "fp", &samples(60), &solver, &opts(2)).unwrap();
    assert_eq!(s.succeeded, 60);
    assert!(s.torn_lines <= 1);
    assert_eq!(s.attempts, 60 - s.already_done);
    assert!(s.already_done >= done - 1);
    let mut ids: Vec<usize> = journal(&dir).iter().map(|e| e.0).collect();
    ids.sort();
    assert_eq!(ids, (0..60).collect::<Vec<_>>());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A record whose NaN would be written as `null` and not read back.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct NanRec {
    id: usize,
    value_kg: f64,
}

impl BatchRecord for NanRec {
    fn id(&self) -> usize {
        self.id
    }
    fn failed(id: usize, _status: &str, _reason: &str) -> Self {
        NanRec {
            id,
            value_kg: f64::NAN,
        }
    }
    fn is_success(&self) -> bool {
        self.value_kg.is_finite()
    }
    fn status(&self) -> &str {
        "x"
    }
    fn csv_header() -> String {
        "id,value_kg".into()
    }
    fn csv_row(&self) -> String {
        format!("{},{}", self.id, self.value_kg)
    }
}

struct NanSolver;

impl SampleSolver for NanSolver {
    type Record = NanRec;
    fn solve(&self, s: &Sample, _warm: Option<&NanRec>, _deadline: Instant) -> NanRec {
        if s.id == 2 {
            panic!("no value");
        }
        NanRec {
            id: s.id,
            value_kg: 1.0,
        }
    }
}

#[test]
fn a_record_that_does_not_read_back_is_refused_before_the_journal() {
    let dir = tmp("nan");
    let e = run_batch(&dir, "fp", &samples(5), &NanSolver, &opts(1)).unwrap_err();
    assert!(e.to_string().contains("sample 2"), "{e}");
    assert!(e.to_string().contains("Option<f64>"), "{e}");
    // The journal is still readable: a rerun reports the same error, not corruption.
    let e2 = run_batch(&dir, "fp", &samples(5), &NanSolver, &opts(1)).unwrap_err();
    assert!(matches!(e2, BatchError::Invalid(_)), "{e2}");
    let _ = std::fs::remove_dir_all(&dir);
}
