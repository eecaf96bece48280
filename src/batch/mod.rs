//! The parallel, resumable batch of solves (SPEC §1 "parallel pool of OCP solves (rayon) ──►
//! results store (journal → Parquet)", §6 "running again into the same DIR resumes").
//!
//! The machinery is generic over the solve: a [`SampleSolver`] turns one study [`Sample`] into a
//! [`BatchRecord`]; this module knows nothing of rockets. One study folder holds
//!
//! - `study.json` — the [`fingerprint`] of the configuration, sample list and model files,
//!   the shard and the program version (`created_by`), written when the folder is created; a
//!   run with another fingerprint, shard or version is refused (another version:
//!   [`BatchOptions::resume_other_version`] sets the journal aside and solves anew);
//! - `journal.jsonl` — one JSON object per finished attempt, appended durably (one `write_all`
//!   of the whole line, `flush`, `sync_data`, under a mutex) *before* the attempt counts as
//!   done; it is the only source of truth;
//! - `solutions.csv` (one row per solved id, sorted), `timings.csv` (the same ids' wall-clock
//!   times, [`BatchRecord::timings_header`]) and `trajectories/<id>.csv`, rewritten
//!   atomically (temporary file, fsync, rename) from the journal at the end of every run. The
//!   times are kept out of `solutions.csv` so that, for a deterministic solver and a budget
//!   that never triggers, the same configuration and seed give a byte-identical
//!   `solutions.csv` (and Parquet twin) with any number of jobs;
//! - `polish.json` — the report of the polishing pass (below), when it is enabled.
//!
//! # Rounds, retries and determinism
//!
//! A run proceeds in rounds `r = 0 ..= retries`. Round 0 solves every sample of the share that
//! has no journal entry, cold (`warm = None`). Round `r ≥ 1` retries every sample whose latest
//! entry is a failure from round `r − 1`, calling [`SampleSolver::retry`] with the nearest
//! solved neighbours (Euclidean distance in the input space normalised to [0, 1] per axis by the
//! min and max of the whole sample list; ties broken by id) **among the successes of rounds
//! < r only**. The samples of a round are independent of each other, so — for a deterministic
//! solver — the results do not depend on the number of jobs, on the scheduling, or on where a
//! run was interrupted and resumed: the neighbour set of round `r` is the same in all cases.
//! The one exception is the wall-clock time budget (below), which is timing-dependent by
//! nature; with a budget generous enough never to trigger, runs are reproducible. Sharded runs
//! see only their own share's neighbours, so a *retried* sample may differ between a sharded
//! and an unsharded run (first-round results are identical).
//!
//! # Isolation
//!
//! Every attempt runs under `std::panic::catch_unwind`; a panic becomes a record with status
//! `panic` and the panic message and location (a quiet panic hook keeps the batch's panics off
//! stderr while the batch runs; panics of other threads still reach the previous hook). The time
//! budget is *cooperative*: the solver receives a deadline and is expected to stop by it. If
//! an attempt returns after the deadline anyway, a failure is recorded with status
//! `time_budget`, while a success is kept (it is a valid solution) and flagged
//! `over_budget` in the journal, counted in the summary and passed to
//! [`BatchRecord::note_over_budget`]. A solver that ignores its deadline occupies its worker
//! until it returns: a thread cannot be killed safely; hard limits need process isolation
//! (shards, an external watchdog). Containment needs unwinding panics: a build with
//! `panic = "abort"` would lose it. No sample stops the batch; only an I/O failure of the
//! journal does (then nothing could be recorded), or a record that would not read back from
//! JSON (a programmer bug, e.g. a NaN `f64`: store such values as `Option<f64>`).
//!
//! # Polishing
//!
//! Local optimisers land in different local optima from different first guesses, which makes
//! the recorded field kinked and noisy. With [`BatchOptions::polish_neighbours`] `k > 0`, a
//! polishing round follows the retry rounds: every sample of the share with a record is
//! re-solved with [`SampleSolver::solve`] warm-started from each of its `k` nearest
//! *successful* neighbours (same distance and tie rule as the retries; the sample itself
//! excluded), the neighbours and their records being the **pre-polish** final records (the
//! rounds' entries only). Each attempt is journaled with its neighbour's id
//! ([`JournalEntry::polish_from`]), so an interrupted polish resumes without redoing an
//! attempt, and since the pre-polish records do not change once the rounds are over, the
//! attempts — and for a deterministic solver their results — do not depend on the number of
//! jobs or on interruptions. The final record of an id ([`final_records`], `solutions.csv`, the
//! trajectories) is its pre-polish record, replaced by a polishing result only when that is
//! [`BatchRecord::better_than`] it (polishing results taken in the order of their neighbour
//! ids), so polishing never makes a record worse. `polish.json` ([`POLISH_FILE`],
//! [`PolishSummary`]) reports the attempts, how many ids improved and by how much (in
//! [`BatchRecord::score`]'s unit). Sharded runs polish from their own share's neighbours only.
//!
//! # Sharding
//!
//! `--shard K/N` (K in 1..=N) solves the ids with `id mod N = K − 1` into its own folder
//! (round-robin, which balances the design's kinds across shards); [`merge`] combines the
//! folders into one whose `solutions.csv` equals that of an unsharded run.

mod bench;
pub mod design;
mod isolate;
mod journal;
mod output;
mod pool;
mod shard;
mod tree;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::Serialize;

pub use bench::{bench_scaling, format_scaling, ScalingPoint};
pub use design::Sample;
pub use journal::{fingerprint, study_fingerprint, JournalEntry, StudyMeta};

/// The final record of every id in the study folder `dir` (the first success, else the latest
/// failure, replaced by a better polishing result: see "Polishing" above), sorted by id; an
/// empty list when the folder has no journal.
pub fn final_records<R: BatchRecord>(dir: &std::path::Path) -> Result<Vec<R>> {
    let loaded = journal::read_journal::<R>(dir)?;
    let (best, _) = journal::best_entries(&loaded.entries);
    Ok(best.into_values().map(|e| e.record.clone()).collect())
}
/// The record of every id before any polishing (the first success of the rounds, else the
/// latest failure), sorted by id; an empty list when the folder has no journal.
pub fn pre_polish_records<R: BatchRecord>(dir: &std::path::Path) -> Result<Vec<R>> {
    let loaded = journal::read_journal::<R>(dir)?;
    let (pre, _) = journal::pre_polish_entries(&loaded.entries);
    Ok(pre.into_values().map(|e| e.record.clone()).collect())
}
pub use pool::{run_batch, BatchSummary, PolishImprovement, PolishSummary};
pub use shard::{merge, MergeSummary, Shard};
pub use tree::WarmTree;

/// File name of the journal inside a study folder.
pub const JOURNAL_FILE: &str = "journal.jsonl";
/// File name of the study metadata (fingerprint, shard).
pub const META_FILE: &str = "study.json";
/// File name of the solutions table.
pub const SOLUTIONS_FILE: &str = "solutions.csv";
/// File name of the timings table ([`BatchRecord::timings_header`]).
pub const TIMINGS_FILE: &str = "timings.csv";
/// All trajectories in one long table with an `id` column.
pub const TRAJECTORIES_PARQUET: &str = "trajectories.parquet";
/// Folder of the per-sample trajectories.
pub const TRAJECTORY_DIR: &str = "trajectories";
/// File name of the polishing report ([`PolishSummary`] as JSON).
pub const POLISH_FILE: &str = "polish.json";
/// Status written by the batch for a solve that panicked.
pub const STATUS_PANIC: &str = "panic";
/// Status written by the batch for a failed solve that ran past its time budget.
pub const STATUS_TIME_BUDGET: &str = "time_budget";
/// Status written by the batch when a solver returned a record for another id.
pub const STATUS_INVALID: &str = "invalid_record";

/// One finished solve, as stored in the journal and written to `solutions.csv`.
pub trait BatchRecord: Serialize + DeserializeOwned + Clone + Send + Sync {
    /// The sample id it solves.
    fn id(&self) -> usize;
    /// A failed record made by the batch itself (`status` is [`STATUS_PANIC`],
    /// [`STATUS_TIME_BUDGET`] or [`STATUS_INVALID`]; `reason` is a human-readable message).
    fn failed(id: usize, status: &str, reason: &str) -> Self;
    /// Whether the solve succeeded (successes are final and serve as warm starts).
    fn is_success(&self) -> bool;
    /// The status (for the summary's counts by status).
    fn status(&self) -> &str;
    /// The header line of `solutions.csv` (no trailing newline).
    fn csv_header() -> String;
    /// The row of this record (no trailing newline), columns as in [`Self::csv_header`].
    fn csv_row(&self) -> String;
    /// The trajectory as CSV, written to `trajectories/<id>.csv` (default: none).
    fn trajectory_csv(&self) -> Option<String> {
        None
    }
    /// The header of `timings.csv` (no trailing newline): the run-to-run varying part of a
    /// record (wall-clock times), kept out of `solutions.csv` so that it is reproducible
    /// byte for byte. Default: none (no `timings.csv`).
    fn timings_header() -> Option<String> {
        None
    }
    /// The row of this record in `timings.csv`, columns as in [`Self::timings_header`].
    fn timings_row(&self) -> String {
        String::new()
    }
    /// Called on a *successful* record that returned after its deadline (default: nothing);
    /// a record may keep the fact in a column.
    fn note_over_budget(&mut self, _elapsed_s: f64, _budget_s: f64) {}
    /// Whether this record is a strictly better outcome than `other` of the same sample
    /// (the polishing pass keeps a re-solve only then). It must be irreflexive and should
    /// ignore round-off differences. Default: a success beats a failure.
    fn better_than(&self, other: &Self) -> bool {
        self.is_success() && !other.is_success()
    }
    /// Whether a successful warm-started record needs no cold solve to compare with
    /// ([`SampleSolver::solve_from_parent`]). Default: [`Self::is_success`].
    fn is_settled(&self) -> bool {
        self.is_success()
    }
    /// The figure of merit [`Self::better_than`] compares, for the polishing report (larger is
    /// better; `None` when the record has none, e.g. a failure). Default: none.
    fn score(&self) -> Option<f64> {
        None
    }
    /// The unit of [`Self::score`], for the polishing report (default: empty).
    fn score_unit() -> &'static str {
        ""
    }
}

/// One solve of the batch. Implementations must be callable from several threads at once.
pub trait SampleSolver: Sync {
    /// The record it produces.
    type Record: BatchRecord;
    /// Solve `sample`, from `warm` when given, stopping by `deadline` (cooperative budget).
    /// Non-convergence is an outcome: return a record with a failure status, never panic
    /// (a panic is contained anyway and recorded with status [`STATUS_PANIC`]).
    fn solve(
        &self,
        sample: &Sample,
        warm: Option<&Self::Record>,
        deadline: std::time::Instant,
    ) -> Self::Record;
    /// Solve `sample` from the record of its parent in the design's warm-start tree
    /// ([`WarmTree`]) when the parent succeeded, and cold ([`Self::solve`] without a warm
    /// start) when there is none or that solve is not [`BatchRecord::is_settled`]; the cold
    /// result is kept unless the warm one is [`BatchRecord::better_than`] it.
    fn solve_from_parent(
        &self,
        sample: &Sample,
        parent: Option<&Self::Record>,
        deadline: std::time::Instant,
    ) -> Self::Record {
        if let Some(p) = parent.filter(|p| p.is_success()) {
            let warm = self.solve(sample, Some(p), deadline);
            if warm.is_settled() {
                return warm;
            }
            let cold = self.solve(sample, None, deadline);
            return if warm.better_than(&cold) { warm } else { cold };
        }
        self.solve(sample, None, deadline)
    }
    /// Attempt `attempt` (1-based) after a failure, with the nearest solved neighbours
    /// (nearest first, possibly empty). `None` declines (the failure stays final). The default
    /// warm-starts [`Self::solve`] from the nearest neighbour, declining when there is none;
    /// a solver with a multistart may use `attempt` as its start index.
    fn retry(
        &self,
        sample: &Sample,
        neighbours: &[&Self::Record],
        attempt: usize,
        deadline: std::time::Instant,
    ) -> Option<Self::Record> {
        let _ = attempt;
        neighbours
            .first()
            .map(|w| self.solve(sample, Some(w), deadline))
    }
}

/// Options of a batch run.
#[derive(Clone, Debug)]
pub struct BatchOptions {
    /// Worker threads; 0 = the number of available cores.
    pub jobs: usize,
    /// Solve only this share of the ids.
    pub shard: Option<Shard>,
    /// Time budget of one attempt, seconds (cooperative, see the module docs).
    pub time_budget_s: f64,
    /// Retry rounds after a failure (0 = none).
    pub retries: usize,
    /// Number of nearest solved neighbours passed to a retry.
    pub neighbours: usize,
    /// Polishing round after the retries: warm-start re-solves of every sample from this many
    /// nearest solved neighbours (0 = no polishing; see the module docs).
    pub polish_neighbours: usize,
    /// Show a progress bar on stderr (only when stderr is a terminal).
    pub progress: bool,
    /// Set it to stop the batch: running solves finish and are journaled, no new one starts
    /// (e.g. from a Ctrl-C handler). The run then reports `interrupted`.
    pub stop: Option<Arc<AtomicBool>>,
    /// The first round along the design's warm-start tree ([`WarmTree`]) rooted at the sample
    /// nearest to this point (raw inputs: velocity, FPA, third variable): level by level,
    /// each sample from its parent's solution ([`SampleSolver::solve_from_parent`]). `None`:
    /// every first solve cold, all at once.
    pub warm_tree_centre: Option<[f64; 3]>,
    /// Polish only these ids (sorted; `None`: every sample of the share). The polishing report
    /// is then left to the caller (no `polish.json`): the study's outlier pass.
    pub polish_only: Option<Vec<usize>>,
    /// Used by the study (`study::run`): after the fit, re-solve the samples whose
    /// leave-one-out error exceeds 3σ from this many nearest neighbours (0: no outlier pass;
    /// skipped when every sample is polished anyway).
    pub outlier_neighbours: usize,
    /// Resume a folder made by another version of the program (`run --resume-anyway`): its
    /// journal is set aside ([`StudyMeta::set_aside_name`]) and every sample is solved again
    /// with this version, so the results of two versions never mix. `false`: such a folder is
    /// refused ([`BatchError::VersionMismatch`]).
    pub resume_other_version: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            jobs: 0,
            shard: None,
            time_budget_s: 60.0,
            retries: 2,
            neighbours: 4,
            polish_neighbours: 0,
            progress: true,
            stop: None,
            warm_tree_centre: None,
            polish_only: None,
            outlier_neighbours: 0,
            resume_other_version: false,
        }
    }
}

/// Errors of the batch.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A metadata file (`study.json`) is not valid JSON.
    #[error("{path}, line {line}: invalid JSON ({source}); the file is corrupt")]
    Corrupt {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Cause.
        source: serde_json::Error,
    },
    /// The folder was made by another version of the program.
    #[error(
        "{dir} was made by {found}, this is {ours}: results of two versions would mix in one \
         surrogate; run with --resume-anyway to re-solve its samples with {ours} (the old \
         journal is kept as {kept}), or use a new --out folder"
    )]
    VersionMismatch {
        /// The study folder.
        dir: PathBuf,
        /// The folder's program and version (`study.json`, `created_by`).
        found: String,
        /// This program and version.
        ours: String,
        /// Where `--resume-anyway` keeps the folder's journal.
        kept: String,
    },
    /// The folder was made with another configuration or sample list.
    #[error(
        "{dir} was made by a study with a different configuration or sample list \
         (fingerprint {found}, this run {expected}); use a new --out folder, or delete {dir} \
         to start over"
    )]
    FingerprintMismatch {
        /// The study folder.
        dir: PathBuf,
        /// This run's fingerprint.
        expected: String,
        /// The folder's fingerprint.
        found: String,
    },
    /// The folder belongs to another shard.
    #[error("{dir} holds {found}, this run is {expected}; use a new --out folder per shard")]
    ShardMismatch {
        /// The study folder.
        dir: PathBuf,
        /// This run's shard (or "the whole study").
        expected: String,
        /// The folder's shard.
        found: String,
    },
    /// The folder has a journal but no `study.json`: not made by this program.
    #[error("{dir} has a {JOURNAL_FILE} but no {META_FILE}; not a study folder, use a new --out")]
    NotAStudy {
        /// The folder.
        dir: PathBuf,
    },
    /// Another process is running a batch in the folder.
    #[error("{path} is locked: another mecomap process is running in this folder")]
    Locked {
        /// The journal.
        path: PathBuf,
    },
    /// A `--shard K/N` text is malformed.
    #[error("--shard `{text}`: {reason}")]
    BadShard {
        /// The text given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// Bad options or samples.
    #[error("batch: {0}")]
    Invalid(String),
    /// A saved table of records (`solutions.csv`) cannot be read back.
    #[error("{0}")]
    Records(String),
    /// Folders given to merge do not belong together.
    #[error("merge: {0}")]
    Merge(String),
    /// A record could not be serialised.
    #[error("serialising the record of sample {id}: {source}")]
    Serialize {
        /// Sample id.
        id: usize,
        /// Cause.
        source: serde_json::Error,
    },
}

/// Result of the batch functions.
pub type Result<T> = std::result::Result<T, BatchError>;

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> BatchError {
    let path = path.to_path_buf();
    move |source| BatchError::Io { path, source }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// A record with a score that may be a success without being settled.
    #[derive(Clone, Debug, Serialize, Deserialize)]
    struct Rec {
        id: usize,
        score: Option<f64>,
        settled: bool,
        warm: bool,
    }

    impl BatchRecord for Rec {
        fn id(&self) -> usize {
            self.id
        }
        fn failed(id: usize, _status: &str, _reason: &str) -> Self {
            Self {
                id,
                score: None,
                settled: false,
                warm: false,
            }
        }
        fn is_success(&self) -> bool {
            self.score.is_some()
        }
        fn is_settled(&self) -> bool {
            self.is_success() && self.settled
        }
        fn status(&self) -> &str {
            "solved"
        }
        fn csv_header() -> String {
            "id".into()
        }
        fn csv_row(&self) -> String {
            self.id.to_string()
        }
        fn better_than(&self, other: &Self) -> bool {
            (self.settled, self.score) > (other.settled, other.score)
        }
    }

    /// The warm solve succeeds with `warm_settled`; the cold one is settled.
    struct Solver {
        warm_settled: bool,
    }

    impl SampleSolver for Solver {
        type Record = Rec;
        fn solve(&self, sample: &Sample, warm: Option<&Rec>, _: std::time::Instant) -> Rec {
            Rec {
                id: sample.id,
                score: Some(if warm.is_some() { 2.0 } else { 1.0 }),
                settled: warm.is_none() || self.warm_settled,
                warm: warm.is_some(),
            }
        }
    }

    /// A warm success that is not settled (e.g. loads over the path tolerance between the
    /// nodes) is compared with a cold solve, and the better kept; a settled one stands alone.
    #[test]
    fn an_unsettled_warm_success_is_compared_with_a_cold_solve() {
        let sample = Sample {
            id: 3,
            kind: mecomap_sampling::PointKind::Lhs,
            parts: vec![0],
            velocity_m_s: 1.0,
            fpa_deg: 1.0,
            third: 1.0,
        };
        let parent = Rec {
            id: 0,
            score: Some(1.0),
            settled: true,
            warm: false,
        };
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let kept = Solver {
            warm_settled: false,
        }
        .solve_from_parent(&sample, Some(&parent), deadline);
        assert!(
            !kept.warm,
            "the settled cold solve ranks above the unsettled warm one"
        );
        let kept =
            Solver { warm_settled: true }.solve_from_parent(&sample, Some(&parent), deadline);
        assert!(kept.warm);
    }
}
