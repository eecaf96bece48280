//! The polishing pass on real DRL solves: the micro study of `study_run.rs` (six samples, 4
//! segments per phase) with `solver.polish_neighbours = 2`, through
//! [`mecomap::study::run::run_strategy`] (what `mecomap run` calls). Checked: every sample gets
//! its two polishing attempts in the journal, `polish.json` agrees with the journal, no final
//! record is worse than its pre-polish record, an improved one is better by more than the
//! 0.01 kg threshold, and a second run does nothing. Expensive (the six cold solves, then
//! twelve warm ones: 260–400 s in the test profile on the shared 2-core machine):
//! `cargo test --test suite study_polish -- --ignored --nocapture`.

use std::collections::BTreeMap;
use std::path::Path;

use mecomap::batch::BatchOptions;
use mecomap::config::{Config, Strategy};
use mecomap::study::run::run_strategy;

const MICRO_POLISH: &str = r#"
[study]
name = "micro-polish"
strategies = ["drl"]
seed = 5

[sampling.drl]
lhs_samples = 2
vertices = false
test_points = 1

[solver]
segments_per_phase = 4
aero_coast_segments = 4
max_iterations = 150
multistarts = 0
time_budget_s = 120.0
polish_neighbours = 2
"#;

/// One journal line: id, polish_from, margin_kg, status.
type Line = (usize, Option<usize>, Option<f64>, String);

/// The journal's lines, and their lengths in bytes.
fn journal(dir: &Path) -> (Vec<Line>, Vec<usize>) {
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
    let mut out = Vec::new();
    let mut lens = Vec::new();
    for l in text.lines() {
        lens.push(l.len());
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        out.push((
            v["id"].as_u64().unwrap() as usize,
            v["polish_from"].as_u64().map(|f| f as usize),
            v["record"]["margin_kg"].as_f64(),
            v["record"]["status"].as_str().unwrap().to_string(),
        ));
    }
    (out, lens)
}

#[test]
#[ignore = "expensive: 6 cold and 12 warm DRL solves (about 5 minutes)"]
fn micro_study_polishes_from_two_neighbours() {
    let root = std::env::temp_dir().join(format!("mecomap-study-polish-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let cpath = root.join("micro.toml");
    std::fs::write(&cpath, MICRO_POLISH).unwrap();
    let cfg = Config::from_file(&cpath).unwrap();
    let dir = root.join("drl");
    let opts = BatchOptions {
        jobs: 2,
        progress: false,
        time_budget_s: cfg.solver.time_budget_s,
        retries: 0,
        ..Default::default()
    };
    let o = run_strategy(&cfg, Strategy::Drl, &dir, &opts).unwrap();
    println!("{}", o.batch);
    let p = o.batch.polish.clone().expect("polishing ran");
    let (lines, lens) = journal(&dir);
    let n = o.records.len();
    assert_eq!(n, 6);
    let solved_pre = lines
        .iter()
        .filter(|l| l.1.is_none() && l.3 == "optimal" && l.2.is_some())
        .count();
    assert!(solved_pre >= 3, "{lines:?}");
    let polish: Vec<_> = lines.iter().filter(|l| l.1.is_some()).collect();
    // two neighbours each (at least three samples solved: two besides any sample)
    assert_eq!(polish.len(), n * 2);
    assert_eq!(p.attempts_total, polish.len());
    assert_eq!(p.pending, 0);
    let pre: BTreeMap<usize, Option<f64>> = lines
        .iter()
        .filter(|l| l.1.is_none())
        .map(|l| (l.0, l.2.filter(|_| l.3 == "optimal")))
        .collect();
    for r in &o.records {
        let before = pre[&r.id];
        let after = r.has_margin().then_some(r.margin_kg);
        match (before, after) {
            (Some(b), Some(a)) => assert!(a >= b - 1e-9, "id {}: {a} < {b}", r.id),
            (Some(b), None) => panic!("id {}: lost its margin {b}", r.id),
            _ => {}
        }
        if p.improved_ids.contains(&r.id) {
            assert!(r.reason.contains("warm start from sample"), "{}", r.reason);
            if let (Some(b), Some(a)) = (before, after) {
                assert!(a > b + 0.01, "id {}: {a} vs {b}", r.id);
            }
        }
    }
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("polish.json")).unwrap()).unwrap();
    assert_eq!(on_disk["improved"], p.improved);
    eprintln!(
        "journal: {} lines, {} bytes per line on average, largest {} bytes",
        lens.len(),
        lens.iter().sum::<usize>() / lens.len().max(1),
        lens.iter().max().unwrap()
    );
    // sizes of the two large fields and the attempts' figures, for the report
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap();
    for l in text.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        let r = &v["record"];
        let ws = r.get("warm_start").map_or(0, |w| w.to_string().len());
        let tr = r["trajectory_csv"].as_str().map_or(0, str::len);
        eprintln!(
            "id {} from {:?}: {} margin {:?} kg, {} it, {:.1} s; line {} B, warm_start {} B, \
             trajectory {} B; {}",
            v["id"],
            v["polish_from"].as_u64(),
            r["status"].as_str().unwrap(),
            r["margin_kg"].as_f64(),
            r["iterations"],
            v["elapsed_s"].as_f64().unwrap(),
            l.len(),
            ws,
            tr,
            r["reason"].as_str().unwrap()
        );
    }
    // solutions.csv carries no warm-start column
    let csv = std::fs::read_to_string(dir.join("solutions.csv")).unwrap();
    assert!(!csv.lines().next().unwrap().contains("warm"));

    // a second run: nothing solved, the same report
    let again = run_strategy(&cfg, Strategy::Drl, &dir, &opts).unwrap();
    let p2 = again.batch.polish.unwrap();
    assert_eq!(again.batch.attempts, 0);
    assert_eq!(p2.improved_ids, p.improved_ids);
    let _ = std::fs::remove_dir_all(&root);
}
