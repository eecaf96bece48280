//! Issue #20: a write failure part-way through a study is a clear error with exit code ≠ 0,
//! leaves the journal consistent, and a second `run` after the cause is gone completes the
//! study without solving again what was already recorded.
//!
//! Two faults are injected from outside the program, so the code under test is the one users
//! run:
//! * a full disk, as the kernel's file-size limit (`ulimit -f`, with `SIGXFSZ` ignored so that
//!   an oversized write fails with `EFBIG` as a write to a full disk fails with `ENOSPC`): the
//!   journal, a few hundred kB per solved sample, hits it after the first samples;
//! * an output that cannot be written: a folder in the place of the temporary file through
//!   which `solutions.csv` is written (a read-only folder would serve, but the tests may run as
//!   root, for whom permissions do not stop a write).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::study_run::MICRO;

/// The file-size limit of the full-disk run, in 512-byte blocks (the POSIX unit of `sh`;
/// `bash` outside POSIX mode counts 1024-byte blocks): 350 kB (700 kB), room for the samples
/// and one (two or three) of the six journal lines of about 200–260 kB each.
const FILE_SIZE_LIMIT_BLOCKS: u32 = 700;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mecomap-write-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `mecomap run CFG --out OUT --jobs 1`, under a file-size limit when `limit_blocks` is given.
fn run(cfg: &Path, out: &Path, limit_blocks: Option<u32>) -> (i32, String, String) {
    let bin = env!("CARGO_BIN_EXE_mecomap");
    let args = [
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    let output = match limit_blocks {
        Some(n) => Command::new("sh")
            .arg("-c")
            .arg(format!("trap '' XFSZ; ulimit -f {n}; exec \"$0\" \"$@\""))
            .arg(bin)
            .args(args)
            .output(),
        None => Command::new(bin).args(args).output(),
    }
    .expect("run mecomap");
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The sample ids of the journal's lines; every line must be a whole JSON object.
fn journal_ids(dir: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap_or_default();
    assert!(text.is_empty() || text.ends_with('\n'), "torn last line");
    // the batch's lines (the outlier pass may add polishing lines for a sample whose flown
    // loads exceed the path tolerance)
    text.lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("a whole journal line"))
        .filter(|v| v["polish_from"].is_null())
        .map(|v| v["id"].as_u64().unwrap())
        .collect()
}

#[test]
fn full_disk_then_unwritable_output_then_completed() {
    let dir = tmp("full");
    let cfg = dir.join("micro.toml");
    std::fs::write(&cfg, MICRO).unwrap();
    let out = dir.join("out");
    let drl = out.join("drl");

    // 1. the disk fills up part-way: an error naming the journal, exit ≠ 0, whole lines only
    let (c, o, e) = run(&cfg, &out, Some(FILE_SIZE_LIMIT_BLOCKS));
    assert_ne!(c, 0, "{o}\n{e}");
    assert!(e.contains("journal.jsonl"), "the error names the file: {e}");
    assert!(!e.contains("panicked"), "{e}");
    let kept = journal_ids(&drl);
    assert!(
        !kept.is_empty() && kept.len() < 6,
        "some samples recorded before the disk filled: {kept:?}\n{o}\n{e}"
    );

    // 2. space freed: the run completes, solving only what the journal does not hold
    let (c, o, e) = run(&cfg, &out, None);
    assert_eq!(c, 0, "{o}\n{e}");
    assert!(
        o.contains(&format!("{} already done", kept.len())),
        "the recorded samples are not solved again: {o}"
    );
    let mut ids = journal_ids(&drl);
    assert_eq!(&ids[..kept.len()], &kept[..], "the recorded lines are kept");
    ids.sort();
    assert_eq!(ids, (0..6).collect::<Vec<u64>>());
    let solutions = std::fs::read(drl.join("solutions.csv")).unwrap();

    // 3. an output that cannot be written: an error naming it, exit ≠ 0, the old file intact
    let blocker = drl.join("solutions.csv.tmp");
    std::fs::create_dir_all(blocker.join("x")).unwrap();
    let (c, o, e) = run(&cfg, &out, None);
    assert_ne!(c, 0, "{o}\n{e}");
    assert!(e.contains("solutions.csv"), "the error names the file: {e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(std::fs::read(drl.join("solutions.csv")).unwrap(), solutions);
    assert_eq!(journal_ids(&drl).len(), 6, "the journal is untouched");

    // 4. the cause removed: the next run writes the outputs, nothing solved again
    std::fs::remove_dir_all(&blocker).unwrap();
    let (c, o, e) = run(&cfg, &out, None);
    assert_eq!(c, 0, "{o}\n{e}");
    assert!(o.contains("6 already done"), "{o}");
    assert_eq!(std::fs::read(drl.join("solutions.csv")).unwrap(), solutions);
    assert_eq!(journal_ids(&drl).len(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}
