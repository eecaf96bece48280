//! The batch run: a rayon pool over the pending samples, round by round (see [`super`] for the
//! rounds, the retries and why the results do not depend on the number of jobs).

use std::collections::{BTreeMap, BTreeSet};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use super::isolate::{attempt, polish_attempt, QuietPanics};
use super::journal::{best_entries, pre_polish_entries, Journal, StudyMeta};
use super::output::write_outputs;
use super::tree::WarmTree;
use super::{
    io_err, BatchError, BatchOptions, BatchRecord, JournalEntry, Result, Sample, SampleSolver,
    POLISH_FILE,
};
use crate::table::write_atomic;

/// What a run did and where the share stands.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BatchSummary {
    /// Samples in this run's share.
    pub share: usize,
    /// Samples of the share already final when the run started (skipped).
    pub already_done: usize,
    /// Attempts made by this run (solves and retries).
    pub attempts: usize,
    /// Samples of the share solved successfully (after this run).
    pub succeeded: usize,
    /// Samples of the share whose final attempt failed.
    pub failed: usize,
    /// Samples of the share never attempted (interrupted run).
    pub pending: usize,
    /// Successes obtained by a retry in this run.
    pub recovered_by_retry: usize,
    /// Final records of the share by status.
    pub by_status: BTreeMap<String, usize>,
    /// Attempts of this run that succeeded after their deadline (kept, flagged).
    pub over_budget: usize,
    /// Torn journal lines dropped on load (a crash mid-write).
    pub torn_lines: usize,
    /// Corrupt journal lines skipped on load (1-based line numbers; left in the file).
    pub corrupt_lines: Vec<usize>,
    /// Journal entries repeating an (id, round) pair (the best one is kept).
    pub duplicate_entries: usize,
    /// Journal entries with an id outside the sample list (ignored).
    pub unknown_ids: usize,
    /// Wall-clock time of the run, s.
    pub elapsed_s: f64,
    /// Whether the run was stopped before the end.
    pub interrupted: bool,
    /// The polishing pass (when [`BatchOptions::polish_neighbours`] > 0).
    pub polish: Option<PolishSummary>,
}

/// One id whose final record is a polishing result.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PolishImprovement {
    /// Sample id.
    pub id: usize,
    /// The neighbour whose record warm-started the kept re-solve.
    pub from: usize,
    /// [`BatchRecord::score`] of the pre-polish record (`None`: it had none, e.g. a failure).
    pub before: Option<f64>,
    /// [`BatchRecord::score`] of the kept polishing result.
    pub after: Option<f64>,
}

/// What the polishing pass did (`polish.json`), over the whole journal of the share (a
/// resumed polish counts the attempts of the earlier runs too).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PolishSummary {
    /// Neighbours per sample ([`BatchOptions::polish_neighbours`]).
    pub neighbours: usize,
    /// Polishing attempts made by this run.
    pub attempts: usize,
    /// Polishing attempts in the journal of the share (this run and earlier ones).
    pub attempts_total: usize,
    /// Planned attempts not made yet (an interrupted run).
    pub pending: usize,
    /// Ids whose final record is a polishing result (better than the pre-polish one).
    pub improved: usize,
    /// Of which ids that had failed before polishing.
    pub recovered: usize,
    /// Unit of the improvements ([`BatchRecord::score_unit`]).
    pub unit: String,
    /// Sum of the improvements (after − before) of the improved ids with both scores.
    pub total_improvement: f64,
    /// The largest improvement (0 when none).
    pub largest_improvement: f64,
    /// The id of the largest improvement.
    pub largest_improvement_id: Option<usize>,
    /// The improved ids, sorted.
    pub improved_ids: Vec<usize>,
    /// Per improved id: the neighbour, the score before and after.
    pub improvements: Vec<PolishImprovement>,
    /// Wall-clock time of this run's polishing attempts, s.
    pub elapsed_s: f64,
}

impl std::fmt::Display for PolishSummary {
    /// e.g. `polish (4 neighbours): 48 attempts, 3 improved (total 12.30 kg, largest 8.10 kg
    /// at id 5), 0 pending`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let u = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        write!(
            f,
            "polish ({} neighbours): {} attempts ({} in the journal), {} improved",
            self.neighbours, self.attempts, self.attempts_total, self.improved
        )?;
        if self.improved > 0 {
            write!(
                f,
                " (total {:.2}{u}, largest {:.2}{u}",
                self.total_improvement, self.largest_improvement
            )?;
            if let Some(id) = self.largest_improvement_id {
                write!(f, " at id {id}")?;
            }
            if self.recovered > 0 {
                write!(f, "; {} recovered from a failure", self.recovered)?;
            }
            write!(f, ")")?;
        }
        if self.pending > 0 {
            write!(f, ", {} pending", self.pending)?;
        }
        Ok(())
    }
}

impl std::fmt::Display for BatchSummary {
    /// One line for the command line, e.g. `solved 120/123, failed 3, pending 0 (converged 120,
    /// panic 1, time_budget 2) — 57 attempts in 12.3 s, 66 already done`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let statuses: Vec<String> = self
            .by_status
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        write!(
            f,
            "solved {}/{}, failed {}, pending {} ({}) — {} attempts in {:.1} s, {} already done",
            self.succeeded,
            self.share,
            self.failed,
            self.pending,
            statuses.join(", "),
            self.attempts,
            self.elapsed_s,
            self.already_done
        )?;
        if self.recovered_by_retry > 0 {
            write!(f, ", {} recovered by a retry", self.recovered_by_retry)?;
        }
        if self.over_budget > 0 {
            write!(f, ", {} over budget (kept)", self.over_budget)?;
        }
        if self.torn_lines > 0 {
            write!(f, ", {} torn journal line dropped", self.torn_lines)?;
        }
        if !self.corrupt_lines.is_empty() {
            let lines: Vec<String> = self.corrupt_lines.iter().map(|l| l.to_string()).collect();
            write!(
                f,
                ", corrupt journal line{} {} skipped (left in the file; their samples solved \
                 again)",
                if lines.len() == 1 { "" } else { "s" },
                lines.join(", ")
            )?;
        }
        if self.interrupted {
            write!(f, ", interrupted")?;
        }
        if let Some(p) = &self.polish {
            write!(f, "; {p}")?;
        }
        Ok(())
    }
}

/// Inputs normalised to [0, 1] per axis by the whole sample list's min and max.
pub(crate) struct InputSpace {
    lo: [f64; 3],
    span: [f64; 3],
}

impl InputSpace {
    pub fn new(samples: &[Sample]) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for s in samples {
            for (k, x) in raw(s).into_iter().enumerate() {
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        let mut span = [1.0; 3];
        for k in 0..3 {
            let w = hi[k] - lo[k];
            span[k] = if w > 0.0 && w.is_finite() { w } else { 1.0 };
            if !lo[k].is_finite() {
                lo[k] = 0.0;
            }
        }
        Self { lo, span }
    }

    pub fn unit(&self, s: &Sample) -> [f64; 3] {
        self.unit_of(raw(s))
    }

    /// The normalised coordinates of raw inputs (velocity, FPA, third variable).
    pub fn unit_of(&self, x: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| (x[k] - self.lo[k]) / self.span[k])
    }
}

fn raw(s: &Sample) -> [f64; 3] {
    [s.velocity_m_s, s.fpa_deg, s.third]
}

/// The `k` candidates nearest to `z` (squared distance, ties by id), nearest first.
pub(crate) fn nearest<'a, R>(
    z: [f64; 3],
    cands: &[(usize, [f64; 3], &'a R)],
    k: usize,
) -> Vec<&'a R> {
    let mut d: Vec<(f64, usize, &R)> = cands
        .iter()
        .map(|(id, u, r)| {
            let d2 = (0..3).map(|j| (u[j] - z[j]).powi(2)).sum::<f64>();
            (d2, *id, *r)
        })
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    d.into_iter().take(k).map(|(_, _, r)| r).collect()
}

fn validate(samples: &[Sample], opts: &BatchOptions) -> Result<()> {
    if !(opts.time_budget_s.is_finite() && opts.time_budget_s > 0.0) {
        return Err(BatchError::Invalid(format!(
            "time budget must be a positive number of seconds, got {}",
            opts.time_budget_s
        )));
    }
    if let Some(s) = opts.shard {
        s.check()?;
    }
    for (k, s) in samples.iter().enumerate() {
        if s.id != k {
            return Err(BatchError::Invalid(format!(
                "sample ids must be 0..{} in order; position {k} has id {}",
                samples.len(),
                s.id
            )));
        }
        if !raw(s).iter().all(|x| x.is_finite()) {
            return Err(BatchError::Invalid(format!(
                "sample {} has a non-finite input ({}, {}, {})",
                s.id, s.velocity_m_s, s.fpa_deg, s.third
            )));
        }
    }
    Ok(())
}

/// Per-id state of the share.
#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    /// No entry.
    Fresh,
    /// Solved.
    Solved,
    /// Latest failure in this round.
    FailedAt(usize),
}

fn state_of<R: BatchRecord>(entries: &[&JournalEntry<R>]) -> State {
    if entries.iter().any(|e| e.record.is_success()) {
        State::Solved
    } else {
        match entries.iter().map(|e| e.round).max() {
            Some(r) => State::FailedAt(r),
            None => State::Fresh,
        }
    }
}

/// Warm-start candidates of round `round`: the first success of each id in the earlier
/// rounds (polish entries aside), sorted by id, with its unit-cube inputs (determinism: never
/// a success of the same round).
fn warm_candidates<'a, R: BatchRecord>(
    entries: &'a [JournalEntry<R>],
    units: &[[f64; 3]],
    round: usize,
) -> Vec<(usize, [f64; 3], &'a R)> {
    entries
        .iter()
        .filter(|e| !e.is_polish() && e.round < round && e.record.is_success())
        .fold(BTreeMap::new(), |mut m, e| {
            m.entry(e.id).or_insert((units[e.id], &e.record));
            m
        })
        .into_iter()
        .map(|(id, (u, r))| (id, u, r))
        .collect()
}

/// The groups a round solves one after the other: round 0 along the warm-start tree level by
/// level (each sample from its parent's first success; the design's tree, so the same in
/// every run), otherwise one group of `todo`.
fn round_groups<'a>(
    tree: Option<&WarmTree>,
    round: usize,
    todo: &[&'a Sample],
    samples: &'a [Sample],
) -> Vec<Vec<&'a Sample>> {
    match (tree, round) {
        (Some(t), 0) => t
            .levels()
            .into_iter()
            .map(|lv| {
                lv.into_iter()
                    .filter(|&i| todo.iter().any(|s| s.id == i))
                    .map(|i| &samples[i])
                    .collect::<Vec<_>>()
            })
            .filter(|g| !g.is_empty())
            .collect(),
        _ => vec![todo.to_vec()],
    }
}

/// Appends `entry` to the journal; on a write error, keeps the first error in `first_error`,
/// raises `stop` (the batch ends with what is already journalled) and returns false.
fn append_or_stop<R: BatchRecord>(
    journal: &Journal,
    entry: &JournalEntry<R>,
    stop: &AtomicBool,
    first_error: &Mutex<Option<BatchError>>,
) -> bool {
    match journal.append(entry) {
        Ok(()) => true,
        Err(e) => {
            stop.store(true, Ordering::SeqCst);
            first_error
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(e);
            false
        }
    }
}

fn progress_bar(show: bool, len: usize, prefix: String) -> ProgressBar {
    if !show || len == 0 {
        return ProgressBar::hidden();
    }
    let style = ProgressStyle::with_template(
        "{prefix:>9} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} {rate} ETA {eta}",
    )
    .map(|st| {
        st.with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.2}/s", state.per_sec());
            },
        )
    })
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr())
        .with_style(style)
        .with_prefix(prefix)
        .with_message("failed 0");
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}

/// What the rounds and the polishing pass of one run share: the solver, the options, the share
/// of samples with their unit coordinates and warm-start tree, the worker pool, the journal
/// and the stop flag.
struct Run<'a, S: SampleSolver> {
    solver: &'a S,
    opts: &'a BatchOptions,
    samples: &'a [Sample],
    share: Vec<&'a Sample>,
    units: Vec<[f64; 3]>,
    tree: Option<WarmTree>,
    budget: Duration,
    stop: &'a AtomicBool,
    show: bool,
    pool: rayon::ThreadPool,
    journal: Journal,
    journal_error: Mutex<Option<BatchError>>,
}

impl<'a, S: SampleSolver> Run<'a, S> {
    /// The state of every sample of the share from its journal entries (polishing aside).
    fn states(&self, entries: &[JournalEntry<S::Record>]) -> BTreeMap<usize, State> {
        let mut by_id: BTreeMap<usize, Vec<&JournalEntry<S::Record>>> =
            self.share.iter().map(|s| (s.id, Vec::new())).collect();
        for e in entries.iter().filter(|e| !e.is_polish()) {
            if let Some(v) = by_id.get_mut(&e.id) {
                v.push(e);
            }
        }
        by_id
            .into_iter()
            .map(|(id, v)| (id, state_of(&v)))
            .collect()
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// The solve rounds: round 0 solves the fresh samples (group by group along the warm-start
    /// tree, each from its parent's record), round r retries the samples that failed in round
    /// r − 1 from their nearest successful neighbours. New entries are appended to `entries`.
    fn solve_rounds(&self, entries: &mut Vec<JournalEntry<S::Record>>, summary: &mut BatchSummary) {
        for round in 0..=self.opts.retries {
            if self.stopped() {
                break;
            }
            let st = self.states(entries);
            let todo: Vec<&Sample> = self
                .share
                .iter()
                .copied()
                .filter(|s| match st[&s.id] {
                    State::Fresh => round == 0,
                    State::FailedAt(r) => round >= 1 && r + 1 == round,
                    State::Solved => false,
                })
                .collect();
            if todo.is_empty() {
                continue;
            }
            let cands = warm_candidates(entries, &self.units, round);
            let prefix = if round == 0 {
                "solve".to_string()
            } else {
                format!("retry {round}")
            };
            let bar = progress_bar(self.show, todo.len(), prefix);
            let failures = AtomicUsize::new(0);
            let groups = round_groups(self.tree.as_ref(), round, &todo, self.samples);
            let mut round_fresh: Vec<JournalEntry<S::Record>> = Vec::new();
            for group in groups {
                if self.stopped() {
                    break;
                }
                let parents: BTreeMap<usize, &S::Record> = entries
                    .iter()
                    .chain(&round_fresh)
                    .filter(|e| !e.is_polish() && e.record.is_success())
                    .fold(BTreeMap::new(), |mut m, e| {
                        m.entry(e.id).or_insert(&e.record);
                        m
                    });
                let progress = (&bar, &failures);
                let fresh = self.solve_group(&group, round, &parents, &cands, progress);
                summary.attempts += fresh.len();
                summary.over_budget += fresh.iter().filter(|e| e.over_budget).count();
                summary.recovered_by_retry += fresh
                    .iter()
                    .filter(|e| e.round > 0 && e.record.is_success())
                    .count();
                round_fresh.extend(fresh);
            }
            entries.extend(round_fresh);
            let failed = failures.load(Ordering::Relaxed);
            finish_bar(&bar, &format!("{failed} failed"));
        }
    }

    /// Solves one group of a round in parallel: in round 0 each sample from its parent's
    /// record in the tree (when solved), in a retry from its nearest successful neighbours
    /// (`cands`). Each entry is appended to the journal as it lands; the group's entries are
    /// returned sorted by id, an order independent of the scheduling.
    fn solve_group(
        &self,
        group: &[&Sample],
        round: usize,
        parents: &BTreeMap<usize, &S::Record>,
        cands: &[(usize, [f64; 3], &S::Record)],
        (bar, failures): (&ProgressBar, &AtomicUsize),
    ) -> Vec<JournalEntry<S::Record>> {
        let fresh: Mutex<Vec<JournalEntry<S::Record>>> = Mutex::new(Vec::new());
        self.pool.install(|| {
            group.par_iter().for_each(|s| {
                if self.stopped() {
                    return;
                }
                let neigh = if round == 0 {
                    let parent = self.tree.as_ref().and_then(|t| t.parent[s.id]);
                    parent
                        .and_then(|p| parents.get(&p).copied())
                        .into_iter()
                        .collect()
                } else {
                    nearest(self.units[s.id], cands, self.opts.neighbours)
                };
                let Some(entry) = attempt(self.solver, s, round, &neigh, self.budget) else {
                    bar.inc(1);
                    return;
                };
                if !append_or_stop(&self.journal, &entry, self.stop, &self.journal_error) {
                    return;
                }
                if !entry.record.is_success() {
                    let n = failures.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!("failed {n}"));
                }
                bar.inc(1);
                fresh.lock().unwrap_or_else(|p| p.into_inner()).push(entry);
            })
        });
        let mut fresh = fresh.into_inner().unwrap_or_else(|p| p.into_inner());
        fresh.sort_by_key(|e| e.id);
        fresh
    }

    /// The samples of the share the polishing pass covers ([`BatchOptions::polish_only`]).
    fn polish_share(&self) -> Vec<&'a Sample> {
        self.share
            .iter()
            .filter(|s| {
                self.opts
                    .polish_only
                    .as_ref()
                    .is_none_or(|ids| ids.binary_search(&s.id).is_ok())
            })
            .copied()
            .collect()
    }

    /// The polishing pass: every sample re-solved from each of its `polish_neighbours` nearest
    /// pre-polish neighbours still to try. Returns the number of attempts and the pass's wall
    /// time, s; new entries are appended to `entries`.
    fn polish(
        &self,
        entries: &mut Vec<JournalEntry<S::Record>>,
        summary: &mut BatchSummary,
    ) -> (usize, f64) {
        let t_polish = Instant::now();
        let polish_round = self.opts.retries + 1;
        let share = self.polish_share();
        let (tasks, neigh) = polish_plan(entries, &share, &self.units, self.opts.polish_neighbours);
        let bar = progress_bar(self.show, tasks.len(), "polish".to_string());
        let kept = AtomicUsize::new(0);
        let fresh: Mutex<Vec<JournalEntry<S::Record>>> = Mutex::new(Vec::new());
        // the best record so far of each id, to count the improvements live
        let current: BTreeMap<usize, &S::Record> = best_entries(entries)
            .0
            .into_iter()
            .map(|(id, e)| (id, &e.record))
            .collect();
        self.pool.install(|| {
            tasks.par_iter().for_each(|(s, from)| {
                if self.stopped() {
                    return;
                }
                let Some(entry) =
                    polish_attempt(self.solver, s, polish_round, neigh[from], self.budget)
                else {
                    bar.inc(1);
                    return;
                };
                if !append_or_stop(&self.journal, &entry, self.stop, &self.journal_error) {
                    return;
                }
                if current
                    .get(&s.id)
                    .is_none_or(|c| entry.record.better_than(c))
                {
                    let n = kept.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!("better {n}"));
                }
                bar.inc(1);
                fresh.lock().unwrap_or_else(|p| p.into_inner()).push(entry);
            })
        });
        let better = kept.load(Ordering::Relaxed);
        finish_bar(&bar, &format!("{better} better than the record"));
        let mut fresh = fresh.into_inner().unwrap_or_else(|p| p.into_inner());
        fresh.sort_by_key(|e| (e.id, e.polish_from));
        summary.attempts += fresh.len();
        summary.over_budget += fresh.iter().filter(|e| e.over_budget).count();
        let run = (fresh.len(), t_polish.elapsed().as_secs_f64());
        entries.extend(fresh);
        run
    }
}

/// Replaces a visible progress bar by one line that stays on the terminal: its prefix, the
/// attempts, `what` and the elapsed time.
fn finish_bar(bar: &ProgressBar, what: &str) {
    if !bar.is_hidden() {
        let line = format!(
            "{:>9}: {} attempts, {what}, {:.1} s",
            bar.prefix(),
            bar.position(),
            bar.elapsed().as_secs_f64()
        );
        bar.finish_and_clear();
        eprintln!("{line}");
    }
}

/// Counts the share's final records: succeeded, failed, pending, by status.
fn tally<R: BatchRecord>(
    best: &BTreeMap<usize, &JournalEntry<R>>,
    share: &[&Sample],
    summary: &mut BatchSummary,
) {
    let share_ids: BTreeSet<usize> = share.iter().map(|s| s.id).collect();
    for id in &share_ids {
        match best.get(id) {
            None => summary.pending += 1,
            Some(e) => {
                if e.record.is_success() {
                    summary.succeeded += 1;
                } else {
                    summary.failed += 1;
                }
                *summary
                    .by_status
                    .entry(e.record.status().to_string())
                    .or_default() += 1;
            }
        }
    }
}

/// Run (or resume) the batch of `samples` in the study folder `dir` with `solver`.
///
/// `fingerprint` identifies the configuration and sample list (see
/// [`super::study_fingerprint`]); a folder made with another fingerprint or for another shard
/// is refused. Samples already final in the journal are skipped. `solutions.csv` and the
/// trajectories are rewritten from the journal at the end, also when the run is interrupted.
pub fn run_batch<S: SampleSolver>(
    dir: &Path,
    fingerprint: &str,
    samples: &[Sample],
    solver: &S,
    opts: &BatchOptions,
) -> Result<BatchSummary> {
    let t0 = Instant::now();
    validate(samples, opts)?;
    let meta = StudyMeta::new(fingerprint, opts.shard, samples.len());
    let (journal, loaded) = Journal::open::<S::Record>(dir, &meta, opts.resume_other_version)?;
    let mut entries = loaded.entries;
    let mut summary = BatchSummary {
        torn_lines: loaded.torn_lines,
        corrupt_lines: loaded.corrupt_lines,
        unknown_ids: entries.iter().filter(|e| e.id >= samples.len()).count(),
        ..Default::default()
    };
    entries.retain(|e| e.id < samples.len());

    let share: Vec<&Sample> = samples
        .iter()
        .filter(|s| opts.shard.is_none_or(|sh| sh.contains(s.id)))
        .collect();
    summary.share = share.len();
    let space = InputSpace::new(samples);
    let units: Vec<[f64; 3]> = samples.iter().map(|s| space.unit(s)).collect();
    let tree = opts
        .warm_tree_centre
        .map(|c| WarmTree::new(&units, space.unit_of(c)));
    let stop_local = AtomicBool::new(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .thread_name(|k| format!("mecomap-batch-{k}"))
        .build()
        .map_err(|e| {
            BatchError::Invalid(format!("cannot start {} worker threads: {e}", opts.jobs))
        })?;
    let run = Run {
        solver,
        opts,
        samples,
        share,
        units,
        tree,
        budget: Duration::from_secs_f64(opts.time_budget_s),
        stop: opts.stop.as_deref().unwrap_or(&stop_local),
        show: opts.progress && std::io::stderr().is_terminal(),
        pool,
        journal,
        journal_error: Mutex::new(None),
    };
    summary.already_done = run
        .states(&entries)
        .values()
        .filter(|s| match s {
            State::Solved => true,
            State::FailedAt(r) => *r >= opts.retries,
            State::Fresh => false,
        })
        .count();

    let hook = QuietPanics::install();
    run.solve_rounds(&mut entries, &mut summary);
    let mut polish_run = (0, 0.0);
    if opts.polish_neighbours > 0 && !run.stopped() {
        polish_run = run.polish(&mut entries, &mut summary);
    }
    let polish_share = run.polish_share();
    drop(hook);
    summary.interrupted = run.stopped();
    if let Some(e) = run
        .journal_error
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
    {
        return Err(e);
    }

    let (best, duplicates) = best_entries(&entries);
    summary.duplicate_entries = duplicates;
    tally(&best, &run.share, &mut summary);
    let records: BTreeMap<usize, &S::Record> =
        best.iter().map(|(id, e)| (*id, &e.record)).collect();
    write_outputs(dir, &records)?;
    if opts.polish_neighbours > 0 {
        let mut p = polish_summary(&entries, &polish_share, &run.units, opts.polish_neighbours);
        p.attempts = polish_run.0;
        p.elapsed_s = polish_run.1;
        summary.polish = Some(p.clone());
    }
    if let (Some(p), None) = (&summary.polish, &opts.polish_only) {
        let path = dir.join(POLISH_FILE);
        let json = serde_json::to_string_pretty(&p).map_err(|source| BatchError::Serialize {
            id: usize::MAX,
            source,
        })?;
        write_atomic(&path, format!("{json}\n").as_bytes()).map_err(io_err(&path))?;
    }
    summary.elapsed_s = t0.elapsed().as_secs_f64();
    Ok(summary)
}

/// The polishing attempts still to make — (sample, neighbour id) pairs, sorted by sample id,
/// nearest neighbour first — and the neighbours' pre-polish records by id. Every sample of the
/// share with a pre-polish record gets its `k` nearest successful pre-polish neighbours (itself
/// excluded); pairs already in the journal are left out.
#[allow(clippy::type_complexity)]
fn polish_plan<'s, 'e, R: BatchRecord>(
    entries: &'e [JournalEntry<R>],
    share: &[&'s Sample],
    units: &[[f64; 3]],
    k: usize,
) -> (Vec<(&'s Sample, usize)>, BTreeMap<usize, &'e R>) {
    let planned = polish_pairs(entries, share, units, k);
    let done: BTreeSet<(usize, usize)> = entries
        .iter()
        .filter_map(|e| e.polish_from.map(|f| (e.id, f)))
        .collect();
    let (pre, _) = pre_polish_entries(entries);
    let mut neigh = BTreeMap::new();
    let mut tasks = Vec::new();
    for (s, from) in planned {
        if done.contains(&(s.id, from)) {
            continue;
        }
        if let Some(e) = pre.get(&from) {
            neigh.entry(from).or_insert(&e.record);
            tasks.push((s, from));
        }
    }
    (tasks, neigh)
}

/// Every planned polishing pair (sample, neighbour id) of the share (see [`polish_plan`]).
fn polish_pairs<'s, R: BatchRecord>(
    entries: &[JournalEntry<R>],
    share: &[&'s Sample],
    units: &[[f64; 3]],
    k: usize,
) -> Vec<(&'s Sample, usize)> {
    let (pre, _) = pre_polish_entries(entries);
    let cands: Vec<(usize, [f64; 3], &R)> = pre
        .iter()
        .filter(|(_, e)| e.record.is_success())
        .map(|(id, e)| (*id, units[*id], &e.record))
        .collect();
    let mut out = Vec::new();
    for s in share {
        if !pre.contains_key(&s.id) {
            continue;
        }
        let others: Vec<(usize, [f64; 3], &R)> =
            cands.iter().filter(|c| c.0 != s.id).cloned().collect();
        for r in nearest(units[s.id], &others, k) {
            out.push((*s, r.id()));
        }
    }
    out
}

/// The polishing report of the share from the journal's entries (all runs).
fn polish_summary<R: BatchRecord>(
    entries: &[JournalEntry<R>],
    share: &[&Sample],
    units: &[[f64; 3]],
    k: usize,
) -> PolishSummary {
    let in_share: BTreeSet<usize> = share.iter().map(|s| s.id).collect();
    let done: BTreeSet<(usize, usize)> = entries
        .iter()
        .filter(|e| in_share.contains(&e.id))
        .filter_map(|e| e.polish_from.map(|f| (e.id, f)))
        .collect();
    let pending = polish_pairs(entries, share, units, k)
        .iter()
        .filter(|(s, f)| !done.contains(&(s.id, *f)))
        .count();
    let (pre, _) = pre_polish_entries(entries);
    let (best, _) = best_entries(entries);
    let mut p = PolishSummary {
        neighbours: k,
        attempts_total: done.len(),
        pending,
        unit: R::score_unit().to_string(),
        ..Default::default()
    };
    for (id, e) in &best {
        let Some(from) = e.polish_from else {
            continue;
        };
        if !in_share.contains(id) {
            continue;
        }
        let before = pre.get(id).and_then(|b| b.record.score());
        let after = e.record.score();
        if pre.get(id).is_none_or(|b| !b.record.is_success()) {
            p.recovered += 1;
        }
        if let (Some(b), Some(a)) = (before, after) {
            let d = a - b;
            p.total_improvement += d;
            if p.largest_improvement_id.is_none() || d > p.largest_improvement {
                p.largest_improvement = d;
                p.largest_improvement_id = Some(*id);
            }
        }
        p.improved += 1;
        p.improved_ids.push(*id);
        p.improvements.push(PolishImprovement {
            id: *id,
            from,
            before,
            after,
        });
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use mecomap_sampling::PointKind;

    fn s(id: usize, v: f64, f: f64, t: f64) -> Sample {
        Sample {
            id,
            kind: PointKind::Lhs,
            parts: vec![0],
            velocity_m_s: v,
            fpa_deg: f,
            third: t,
        }
    }

    #[test]
    fn nearest_is_normalised_and_tie_broken_by_id() {
        // Velocity spans 1000 m/s, fpa 10 deg: 100 m/s is as far as 1 deg.
        let samples = vec![
            s(0, 1000.0, 0.0, 0.0),
            s(1, 2000.0, 10.0, 1.0),
            s(2, 1100.0, 0.0, 0.0),
            s(3, 1000.0, 1.0, 0.0),
            s(4, 1000.0, 0.0, 0.5),
        ];
        let sp = InputSpace::new(&samples);
        let u: Vec<_> = samples.iter().map(|x| sp.unit(x)).collect();
        let cands: Vec<(usize, [f64; 3], &usize)> =
            vec![(1, u[1], &1), (2, u[2], &2), (3, u[3], &3), (4, u[4], &4)];
        let n = nearest(u[0], &cands, 3);
        assert_eq!(n, vec![&2, &3, &4]);
    }
}
