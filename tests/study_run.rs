//! `mecomap run`, `map`, `fit STUDY`, `compare`, `merge` on real recovery solves.
//!
//! * `micro_study_runs_resumes_and_maps` (default suite): a six-sample DRL study with a coarse
//!   transcription (4 segments per phase), through `run`, a second `run` into the same folder
//!   (resume: nothing solved again), `fit` and `map`.
//! * `one_and_two_workers_give_identical_results` (default suite): the micro study with one
//!   and with two workers, byte-identical result files.
//! * The `configs/quick.toml` studies (both strategies, ~40 solves, minutes in release) are
//!   `#[ignore]`d: `cargo test --release --test suite study_run -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn mecomap(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mecomap"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run mecomap");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mecomap-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Ids of the journal's lines, in file order.
fn journal_ids(dir: &Path) -> Vec<usize> {
    journal_entries(dir)
        .iter()
        .filter(|v| v["polish_from"].is_null())
        .map(|v| v["id"].as_u64().unwrap() as usize)
        .collect()
}

/// The journal's entries, parsed.
fn journal_entries(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .collect()
}

/// The rows of `solutions.csv` (header dropped), with the timing columns removed.
fn solution_rows(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("solutions.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let skip: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| **h == "solve_time_s" || **h == "reason")
        .map(|(i, _)| i)
        .collect();
    lines
        .map(|l| {
            mecomap::table::split_csv(l)
                .into_iter()
                .enumerate()
                .filter(|(i, _)| !skip.contains(i))
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// `configs/quick.toml` with the DRL strategy only, written into `dir`.
fn quick_drl_config(dir: &Path) -> PathBuf {
    let cfg = dir.join("quick-drl.toml");
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/quick.toml"))
            .unwrap()
            .replace("strategies = [\"rtls\", \"drl\"]", "strategies = [\"drl\"]");
    std::fs::write(&cfg, text).unwrap();
    cfg
}

/// The micro study: six DRL samples on 4-segment meshes (also `write_failure`'s study).
pub(crate) const MICRO: &str = r#"
[study]
name = "micro"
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
time_budget_s = 60.0

[maps]
resolution = 21
"#;

#[test]
fn micro_study_runs_resumes_and_maps() {
    let dir = tmp("micro");
    let cfg = dir.join("micro.toml");
    std::fs::write(&cfg, MICRO).unwrap();
    let out = dir.join("out");
    let (c, o, e) = mecomap(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert_eq!(c, 0, "{o}\n{e}");
    let drl = out.join("drl");
    for f in [
        "config.toml",
        "samples.csv",
        "samples.parquet",
        "study.json",
        "journal.jsonl",
        "solutions.csv",
        "solutions.parquet",
        "outliers.json",
    ] {
        assert!(drl.join(f).exists(), "{f} missing: {o}\n{e}");
    }
    // the outlier pass ran: too few samples for a local plane, nothing flagged; it re-solves
    // only the samples whose flown loads exceed the path tolerance
    let outliers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(drl.join("outliers.json")).unwrap()).unwrap();
    assert_eq!(outliers["flagged"], serde_json::json!([]), "{outliers}");
    assert!(o.contains("outlier pass"), "{o}");
    let over: Vec<u64> = outliers["over_load_tolerance"]
        .as_array()
        .expect("over_load_tolerance")
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    for e in journal_entries(&drl)
        .iter()
        .filter(|e| !e["polish_from"].is_null())
    {
        assert!(over.contains(&e["id"].as_u64().unwrap()), "{e}: {outliers}");
    }
    // every sample recorded exactly once by the batch, solved or with a status
    let mut ids = journal_ids(&drl);
    ids.sort();
    assert_eq!(ids, (0..6).collect::<Vec<_>>(), "{o}\n{e}");
    let rows = solution_rows(&drl);
    assert_eq!(rows.len(), 6);
    assert!(
        rows.iter().any(|r| r.contains(",optimal,")),
        "at least one solve converges: {rows:?}"
    );
    let parquet = mecomap::table::Table::read(&drl.join("solutions.parquet")).unwrap();
    assert_eq!(parquet.n_rows(), 6);
    // the maps' flag (peak loads of the record over the configured limits) is the solver's
    // re-propagated violation stated in `reason` (DRL imposes the configured limits as they are)
    let c = mecomap::config::Config::default().constraints;
    let recs = mecomap::study::run::load_records(&drl, mecomap::config::Strategy::Drl).unwrap();
    for r in recs.iter().filter(|r| r.status == "optimal") {
        // the table records the peaks at the nodes and those of the re-propagated trajectory;
        // each segment is propagated from its node, so the latter include the former
        for (node, flown) in [
            (r.node_max_dynamic_pressure_pa, r.max_dynamic_pressure_pa),
            (r.node_max_heat_flux_w_m2, r.max_heat_flux_w_m2),
            (r.node_max_axial_load_g, r.max_axial_load_g),
            (r.node_max_aoa_deg, r.max_aoa_deg),
        ] {
            assert!(node.is_finite() && flown.is_finite(), "{r:?}");
            assert!(node <= flown * (1.0 + 1e-3), "node {node} > flown {flown}");
        }
        let excess = 100.0 * r.load_limit_excess(&c, mecomap::config::Strategy::Drl);
        let stated = r
            .reason
            .split("exceeded by ")
            .nth(1)
            .and_then(|t| t.split(" %").next())
            .and_then(|t| t.parse::<f64>().ok());
        match stated {
            Some(x) => assert!(
                (x - excess).abs() <= 0.0051,
                "{x} vs {excess}: {}",
                r.reason
            ),
            None => assert!(
                excess <= 100.0 * c.path_tol_fraction + 1e-9,
                "{excess}: {}",
                r.reason
            ),
        }
    }

    // resume: nothing is solved again
    let (c, o2, e2) = mecomap(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o2}\n{e2}");
    assert!(o2.contains("6 already done"), "{o2}");
    assert_eq!(journal_ids(&drl).len(), 6);
    assert_eq!(solution_rows(&drl), rows);

    // a folder made with another configuration is refused
    let other = dir.join("other.toml");
    std::fs::write(&other, MICRO.replace("seed = 5", "seed = 6")).unwrap();
    let (c, _, e3) = mecomap(&[
        "run",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_ne!(c, 0);
    assert!(e3.contains("config") || e3.contains("fingerprint"), "{e3}");

    // map and fit work on the saved study (figures or stated reasons, exit 0 for map)
    let (c, o4, e4) = mecomap(&["map", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o4}\n{e4}");
    assert!(o4.contains("figure files"), "{o4}");
    assert!(drl.join("maps").join("drl_phase_structure.png").exists());
    // a curated copy without the journal (as results/paper): the records come from
    // solutions.csv, so the phase-structure map (drawn from the records) is still drawn
    let curated = dir.join("curated");
    std::fs::create_dir_all(&curated).unwrap();
    for f in ["config.toml", "samples.csv", "solutions.csv", "study.json"] {
        std::fs::copy(drl.join(f), curated.join(f)).unwrap();
    }
    let (c, o5, e5) = mecomap(&["map", curated.to_str().unwrap()]);
    assert_eq!(c, 0, "{o5}\n{e5}");
    assert!(
        curated
            .join("maps")
            .join("drl_phase_structure.png")
            .exists(),
        "{o5}\n{e5}"
    );
    // the run folder's findings beside seed 001 (written by `run` and by `map`)
    if drl.join("surrogate.json").exists() {
        let md = std::fs::read_to_string(out.join("summary.md")).expect("summary.md");
        assert!(md.contains("| §5.2 | DRL: the propellant rises"), "{md}");
        assert!(md.contains("not measured: no RTLS study"), "{md}");
        let js: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("findings.json")).unwrap())
                .unwrap();
        assert_eq!(js["claims"].as_array().unwrap().len(), 13);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issues #17 and #20: the results do not depend on the number of workers, byte for byte. The
/// micro study (its first round along the warm-start tree, each sample from its parent's
/// solution) solved with one worker and with two gives byte-identical files: the samples, the
/// solutions (CSV and Parquet), the trajectories, the surrogate and its fit report, and every
/// map. What is left out is what records the run rather than its results: the journal and
/// `timings.csv` (wall-clock times), and the findings (`summary.md`, `findings.json`), which
/// state the run's wall time and folder. The wall-clock budget per attempt is the one input
/// that depends on the machine's load (`solver.time_budget_s`), so it is set far above what the
/// attempts take here: the comparison is of the solver, not of the machine.
#[test]
fn one_and_two_workers_give_identical_results() {
    let dir = tmp("workers");
    let cfg = dir.join("micro.toml");
    let micro = MICRO.replace("time_budget_s = 60.0", "time_budget_s = 3600.0");
    assert_ne!(micro, MICRO);
    std::fs::write(&cfg, micro).unwrap();
    let mut rows = Vec::new();
    let mut files = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.join(format!("jobs{jobs}"));
        let (c, o, e) = mecomap(&[
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            jobs,
        ]);
        assert_eq!(c, 0, "{o}\n{e}");
        rows.push(solution_rows(&out.join("drl")));
        files.push(result_files(&out.join("drl")));
    }
    assert_eq!(rows[0].len(), 6);
    assert!(
        rows[0].iter().filter(|r| r.contains(",optimal,")).count() >= 3,
        "{:?}",
        rows[0]
    );
    assert_eq!(rows[0], rows[1], "1 and 2 workers differ");
    let names = |f: &Vec<(String, Vec<u8>)>| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&files[0]), names(&files[1]));
    for want in [
        "solutions.parquet",
        "solutions.csv",
        "surrogate.json",
        "trajectories.parquet",
        "maps/drl_propellant_map.png",
        "maps/drl_propellant_map.svg",
    ] {
        assert!(names(&files[0]).iter().any(|n| n == want), "{want} missing");
    }
    for ((name, a), (_, b)) in files[0].iter().zip(&files[1]) {
        assert!(a == b, "{name} differs between 1 and 2 workers");
    }
    // the timings are kept, in their own table
    let timings = std::fs::read_to_string(dir.join("jobs1/drl/timings.csv")).unwrap();
    assert!(timings.starts_with("id,solve_time_s,"), "{timings}");
    assert_eq!(timings.lines().count(), 7, "{timings}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file of a strategy folder that holds results (relative path and bytes, sorted by
/// path): all but the journal and `timings.csv`, which record the run.
fn result_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                if rel != "journal.jsonl" && rel != "timings.csv" {
                    out.push((rel, std::fs::read(&p).unwrap()));
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// `configs/quick.toml` end to end: run (both strategies), map, compare.
#[test]
#[ignore = "expensive: ~40 recovery solves (minutes in release)"]
fn quick_study_end_to_end() {
    let dir = tmp("quick");
    let out = dir.join("out");
    let (c, o, e) = mecomap(&["run", "configs/quick.toml", "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o}\n{e}");
    println!("{o}");
    for s in ["rtls", "drl"] {
        let d = out.join(s);
        assert!(d.join("surrogate.json").exists(), "{s}: {o}");
        assert!(d.join("maps").read_dir().unwrap().count() >= 4, "{s} maps");
    }
    assert!(out.join("compare").join("summary.md").exists(), "{o}");
    let (c, o2, e2) = mecomap(&["map", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o2}\n{e2}");
    let cmp = dir.join("cmp");
    let (c, o3, e3) = mecomap(&[
        "compare",
        out.join("rtls").to_str().unwrap(),
        out.join("drl").to_str().unwrap(),
        "--out",
        cmp.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{o3}\n{e3}");
    let a = std::fs::read_to_string(out.join("compare").join("summary.json")).unwrap();
    let b = std::fs::read_to_string(cmp.join("summary.json")).unwrap();
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v.as_object_mut().unwrap().remove("files");
        v
    };
    assert_eq!(strip(&a), strip(&b), "compare reproduces run's comparison");
}

/// SIGKILL mid-batch, then run again: every sample recorded exactly once, and the samples
/// recorded before the kill not solved again.
#[test]
#[ignore = "expensive: the quick DRL study (minutes in release)"]
fn quick_run_killed_then_resumed() {
    let dir = tmp("kill");
    let cfg = quick_drl_config(&dir);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mecomap"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let drl = out.join("drl");
    let t0 = std::time::Instant::now();
    while journal_ids(&drl).len() < 3 && t0.elapsed().as_secs() < 900 {
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = journal_ids(&drl);
    assert!(before.len() >= 3, "{before:?}");
    let (c, o, e) = mecomap(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o}\n{e}");
    let after = journal_ids(&drl);
    let n = std::fs::read_to_string(drl.join("samples.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // the first lines are kept as they were, and the ids recorded before are not solved again
    assert_eq!(&after[..before.len()], &before[..]);
    for id in &before {
        let first_round = after.iter().filter(|a| *a == id).count();
        assert!(first_round >= 1);
    }
    let mut uniq = after.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq, (0..n).collect::<Vec<_>>(), "every sample recorded");
    assert_eq!(solution_rows(&drl).len(), n);
}

/// Two shards merged equal the unsharded study's rows (first-round solves exactly; the same set of retried ids).
#[test]
#[ignore = "expensive: the quick DRL study twice (minutes in release)"]
fn quick_shards_merge_to_the_unsharded_rows() {
    let dir = tmp("shards");
    let cfg = quick_drl_config(&dir);
    let c = cfg.to_str().unwrap();
    let whole = dir.join("whole");
    let (s1, s2, merged) = (dir.join("s1"), dir.join("s2"), dir.join("merged"));
    for (out, shard) in [(&whole, None), (&s1, Some("1/2")), (&s2, Some("2/2"))] {
        let mut args = vec!["run", c, "--out", out.to_str().unwrap()];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let (code, o, e) = mecomap(&args);
        assert_eq!(code, 0, "{o}\n{e}");
    }
    let (code, o, e) = mecomap(&[
        "merge",
        s1.join("drl").to_str().unwrap(),
        s2.join("drl").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{o}\n{e}");
    // the merged folder carries the design and the configuration: `fit` works on it as is
    assert!(merged.join("config.toml").exists());
    let (code, o, e) = mecomap(&["fit", merged.to_str().unwrap()]);
    assert_eq!(code, 0, "{o}\n{e}");
    // First-round solves are identical; a sample retried after a first-round failure is
    // warm-started from its nearest solved neighbours, and a shard only sees its own share of
    // them (src/batch/mod.rs, "Sharding"), so only the set of retried ids must agree.
    let retried = |d: &Path| -> Vec<usize> {
        let mut ids: Vec<usize> = std::fs::read_to_string(d.join("journal.jsonl"))
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|v| v["round"].as_u64().unwrap_or(0) > 0)
            .map(|v| v["id"].as_u64().unwrap() as usize)
            .collect();
        ids.sort();
        ids.dedup();
        ids
    };
    let whole_retried = retried(&whole.join("drl"));
    let mut shard_retried = retried(&s1.join("drl"));
    shard_retried.extend(retried(&s2.join("drl")));
    shard_retried.sort();
    assert_eq!(
        whole_retried, shard_retried,
        "the same first-round failures"
    );
    let first_round = |rows: Vec<String>| -> Vec<String> {
        rows.into_iter()
            .filter(|r| {
                let id: usize = r.split(',').next().unwrap().parse().unwrap();
                !whole_retried.contains(&id)
            })
            .collect()
    };
    let (m, w) = (solution_rows(&merged), solution_rows(&whole.join("drl")));
    assert_eq!(m.len(), w.len(), "every sample recorded once");
    let (fm, fw) = (first_round(m), first_round(w));
    assert!(
        fw.len() * 2 > solution_rows(&whole.join("drl")).len(),
        "mostly first-round solves"
    );
    assert_eq!(fm, fw);
}

/// Issue #5: a batch of 30 MECO conditions spread over each domain (RTLS: a 30-point Latin
/// hypercube over velocity, FPA and downrange; DRL: 15 per velocity part over velocity, FPA
/// and altitude), solved with the default models and solver settings through `mecomap run`:
/// at least 95 % end `optimal` — feasible, or infeasible with a computed minimum MECO mass
/// (negative margin) — no panic (the run exits 0 with every sample recorded), and every other
/// row carries a status and a reason. Prints the re-propagated path-limit excess of each row
/// (the `reason` column) for the record.
#[test]
#[ignore = "expensive: 60 full recovery solves (about 10 minutes in release on 2 cores)"]
fn batch_of_thirty_per_strategy_ends_optimal() {
    let dir = tmp("thirty");
    let cfg = dir.join("thirty.toml");
    std::fs::write(
        &cfg,
        r#"[study]
name = "thirty"
strategies = ["rtls", "drl"]
seed = 30

[sampling.rtls]
lhs_samples = 30
vertices = false
test_points = 1

[sampling.drl]
lhs_samples = 15
vertices = false
test_points = 1
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (c, o, e) = mecomap(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{o}\n{e}");
    for s in ["rtls", "drl"] {
        let text = std::fs::read_to_string(out.join(s).join("solutions.csv")).unwrap();
        let mut lines = text.lines();
        let head = mecomap::table::split_csv(lines.next().unwrap());
        let col = |n: &str| head.iter().position(|h| h == n).unwrap();
        let (ks, kr, kf, km, kk) = (
            col("status"),
            col("reason"),
            col("feasible"),
            col("min_meco_mass_kg"),
            col("kind"),
        );
        let rows: Vec<Vec<String>> = lines
            .map(mecomap::table::split_csv)
            .filter(|r: &Vec<String>| r[kk] != "test")
            .collect();
        assert!(rows.len() >= 30, "{s}: {} design rows", rows.len());
        let ok = rows
            .iter()
            .filter(|r| {
                r[ks] == "optimal"
                    && (r[kf] == "true" || r[km].parse::<f64>().is_ok_and(f64::is_finite))
            })
            .count();
        for r in &rows {
            println!("{s} {}: {} {} — {}", r[0], r[ks], r[kf], r[kr]);
            assert!(!r[ks].is_empty(), "{s}: a row without status");
            if r[ks] != "optimal" {
                assert!(!r[kr].is_empty(), "{s} {}: a failure without reason", r[0]);
            }
        }
        println!("{s}: {ok} of {} optimal", rows.len());
        assert!(
            ok as f64 >= 0.95 * rows.len() as f64,
            "{s}: {ok} of {} optimal",
            rows.len()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #19 item 3: one `refine` round on the micro study. The round adds its points through
/// a journalled batch in `refine/round_1/`, the refitted surrogate has the study's design
/// samples plus the solved infill points, `refine.json` reports round 0 (the study) and round
/// 1 with the test RMSE and the boundary misclassification, the refined maps are written, and
/// a second run solves nothing again and reports the same rounds.
#[test]
fn refine_one_round_on_the_micro_study() {
    let dir = tmp("refine");
    let cfg = dir.join("micro.toml");
    std::fs::write(&cfg, MICRO).unwrap();
    let out = dir.join("out");
    let (c, o, e) = mecomap(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert_eq!(c, 0, "{o}\n{e}");
    let drl = out.join("drl");
    let refine = |extra: &[&str]| {
        let mut args = vec![
            "refine",
            drl.to_str().unwrap(),
            "--rounds",
            "1",
            "--points",
            "2",
            "--candidates",
            "200",
            "--jobs",
            "2",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let (c, o, e) = mecomap(&args);
        assert_eq!(c, 0, "{o}\n{e}");
        o
    };
    let o = refine(&[]);
    assert!(
        o.contains("test RMSE") && o.contains("misclassified"),
        "{o}"
    );
    let rdir = drl.join("refine");
    let report = std::fs::read_to_string(rdir.join("refine.json")).unwrap();
    let rounds: serde_json::Value = serde_json::from_str(&report).unwrap();
    let rounds = rounds.as_array().unwrap();
    assert_eq!(rounds.len(), 2, "{report}");
    assert_eq!(rounds[0]["round"], 0);
    assert_eq!(rounds[1]["added"], 2, "{report}");
    let solved = rounds[1]["solved"].as_u64().unwrap();
    assert!(solved >= 1, "{report}");
    let fitted0 = rounds[0]["fitted"].as_u64().unwrap();
    assert_eq!(rounds[1]["fitted"].as_u64().unwrap(), fitted0 + solved);
    assert_eq!(
        rounds[1]["design_solves"].as_u64().unwrap(),
        rounds[0]["design_solves"].as_u64().unwrap() + 2
    );
    for k in ["test_rmse_kg", "boundary_misclassified", "test_points"] {
        assert!(rounds[1].get(k).is_some(), "{k}: {report}");
    }
    let sur: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rdir.join("surrogate.json")).unwrap())
            .unwrap();
    let centres = sur["model"]["centres_normalised"].as_array().unwrap().len() as u64;
    assert_eq!(centres, fitted0 + solved);
    assert!(rdir.join("maps/drl_propellant_map.png").exists());
    assert!(rdir.join("maps/drl_propellant_sigma_map.png").exists());
    assert_eq!(journal_ids(&rdir.join("round_1")).len(), 2);
    assert!(rdir.join("round_1/surrogate.json").exists());
    // Resumed: the same picks, nothing solved again, the same report.
    refine(&[]);
    assert_eq!(journal_ids(&rdir.join("round_1")).len(), 2);
    assert_eq!(
        std::fs::read_to_string(rdir.join("refine.json")).unwrap(),
        report
    );
    let _ = std::fs::remove_dir_all(&dir);
}
