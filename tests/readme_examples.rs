//! The command examples of `README.md` cannot drift from the binary (issue #18): every example
//! of the command table parses with the binary's own argument parser, and the ones that take
//! seconds run end to end (their `/tmp/…` outputs redirected into a scratch folder) and exit 0.
//! The study-sized ones (`run`, `solve`, `map`, `compare`, `merge`, `fit STUDY_DIR`, `fqa`,
//! `bench`) are parsed only: they are exercised on small instances by their own tests.

use std::path::PathBuf;
use std::process::Command;

use clap::Parser;
use mecomap::cli::Cli;

/// The examples: the last code span of every row of the README's command table.
fn readme_examples() -> Vec<String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let text = std::fs::read_to_string(&path).expect("README.md");
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
        let spans: Vec<&str> = line.split('`').skip(1).step_by(2).collect();
        if let Some(ex) = spans.last().filter(|s| s.starts_with("mecomap ")) {
            out.push(ex.to_string());
        }
    }
    out
}

/// The commands whose examples run here (each takes seconds).
const RUN_HERE: &[&str] = &["atmosphere", "query", "sample", "propagate"];

#[test]
fn every_readme_example_parses_and_the_quick_ones_run() {
    let examples = readme_examples();
    assert!(
        examples.len() >= 12,
        "the README's command table lists {} examples: {examples:?}",
        examples.len()
    );
    let scratch = std::env::temp_dir().join(format!("mecomap-readme-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut ran = 0;
    for ex in &examples {
        let words: Vec<String> = ex
            .split_whitespace()
            .map(|w| w.replace("/tmp/", &format!("{}/", scratch.display())))
            .collect();
        if let Err(e) = Cli::try_parse_from(&words) {
            panic!("README example `{ex}` does not parse: {e}");
        }
        let command = words[1].as_str();
        let is_fit_of_table = command == "fit" && words.iter().any(|w| w == "--samples");
        if RUN_HERE.contains(&command) || is_fit_of_table {
            let out = Command::new(env!("CARGO_BIN_EXE_mecomap"))
                .args(&words[1..])
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .output()
                .expect("run mecomap");
            assert!(
                out.status.success(),
                "README example `{ex}` failed: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            ran += 1;
        }
    }
    assert!(ran >= 5, "{ran} examples ran");
    let _ = std::fs::remove_dir_all(&scratch);
}
