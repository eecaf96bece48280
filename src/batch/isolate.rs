//! Isolation of one attempt: `catch_unwind`, a quiet panic hook for the batch's worker
//! threads, and the cooperative time budget (see the module docs of [`super`]).

use std::cell::{Cell, RefCell};
use std::panic::{AssertUnwindSafe, PanicHookInfo};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::{
    BatchRecord, JournalEntry, Sample, SampleSolver, STATUS_INVALID, STATUS_PANIC,
    STATUS_TIME_BUDGET,
};

thread_local! {
    /// Set while this thread runs an attempt: its panics are captured, not printed.
    static QUIET: Cell<bool> = const { Cell::new(false) };
    /// The message of the last captured panic of this thread.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

type Hook = Arc<dyn Fn(&PanicHookInfo<'_>) + Sync + Send + 'static>;

/// Installed-hook bookkeeping: number of live guards and the hook that was there before.
static HOOK: Mutex<(usize, Option<Hook>)> = Mutex::new((0, None));

/// While alive, panics on threads inside an attempt are captured silently; other threads'
/// panics go to the previous hook. Guards nest (concurrent batches share one hook); the last
/// one dropped restores the previous hook.
pub(crate) struct QuietPanics(());

impl QuietPanics {
    pub fn install() -> Self {
        let mut g = HOOK.lock().unwrap_or_else(|p| p.into_inner());
        if g.0 == 0 {
            let prev: Hook = Arc::from(std::panic::take_hook());
            let inner = prev.clone();
            std::panic::set_hook(Box::new(move |info| {
                if QUIET.with(|q| q.get()) {
                    let msg = match info.location() {
                        Some(l) => format!(
                            "{} at {}:{}",
                            payload_text(info.payload()),
                            l.file(),
                            l.line()
                        ),
                        None => payload_text(info.payload()),
                    };
                    LAST_PANIC.with(|m| *m.borrow_mut() = Some(msg));
                } else {
                    inner(info);
                }
            }));
            g.1 = Some(prev);
        }
        g.0 += 1;
        Self(())
    }
}

impl Drop for QuietPanics {
    fn drop(&mut self) {
        let mut g = HOOK.lock().unwrap_or_else(|p| p.into_inner());
        g.0 -= 1;
        if g.0 == 0 {
            if let Some(prev) = g.1.take() {
                if !std::thread::panicking() {
                    std::panic::set_hook(Box::new(move |info| prev(info)));
                }
            }
        }
    }
}

fn payload_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-text payload".to_string()
    }
}

/// Run one attempt of `sample` in round `round` (0 = cold solve, r ≥ 1 = retry r with
/// `neighbours`), contained. `None` when the solver declined the retry.
pub(crate) fn attempt<S: SampleSolver>(
    solver: &S,
    sample: &Sample,
    round: usize,
    neighbours: &[&S::Record],
    budget: Duration,
) -> Option<JournalEntry<S::Record>> {
    contained::<S::Record>(sample, round, None, budget, |deadline| {
        if round == 0 {
            // the first round: from the warm-start parent when one is given
            Some(solver.solve_from_parent(sample, neighbours.first().copied(), deadline))
        } else {
            solver.retry(sample, neighbours, round, deadline)
        }
    })
}

/// A polishing attempt of `sample` (journaled as round `round`), warm-started from the
/// neighbour record `from`, contained.
pub(crate) fn polish_attempt<S: SampleSolver>(
    solver: &S,
    sample: &Sample,
    round: usize,
    from: &S::Record,
    budget: Duration,
) -> Option<JournalEntry<S::Record>> {
    let from_id = from.id();
    contained::<S::Record>(sample, round, Some(from_id), budget, |deadline| {
        Some(solver.solve(sample, Some(from), deadline))
    })
}

/// Run `f` (given the deadline) under `catch_unwind` and the budget, making the journal entry.
fn contained<R: BatchRecord>(
    sample: &Sample,
    round: usize,
    polish_from: Option<usize>,
    budget: Duration,
    f: impl FnOnce(Instant) -> Option<R>,
) -> Option<JournalEntry<R>> {
    let start = Instant::now();
    let deadline = start + budget;
    QUIET.with(|q| q.set(true));
    LAST_PANIC.with(|m| m.borrow_mut().take());
    let out = std::panic::catch_unwind(AssertUnwindSafe(|| f(deadline)));
    QUIET.with(|q| q.set(false));
    let elapsed = start.elapsed();
    let elapsed_s = elapsed.as_secs_f64();
    let budget_s = budget.as_secs_f64();
    let id = sample.id;
    let mut over_budget = false;
    let record = match out {
        Err(payload) => {
            let msg = LAST_PANIC
                .with(|m| m.borrow_mut().take())
                .unwrap_or_else(|| payload_text(payload.as_ref()));
            R::failed(id, STATUS_PANIC, &format!("panicked: {msg}"))
        }
        Ok(None) => return None,
        Ok(Some(rec)) if rec.id() != id => R::failed(
            id,
            STATUS_INVALID,
            &format!(
                "the solver returned a record for id {} instead of {id}",
                rec.id()
            ),
        ),
        Ok(Some(mut rec)) => {
            if elapsed > budget {
                if rec.is_success() {
                    over_budget = true;
                    rec.note_over_budget(elapsed_s, budget_s);
                    rec
                } else {
                    R::failed(
                        id,
                        STATUS_TIME_BUDGET,
                        &format!(
                            "ran {elapsed_s:.3} s, budget {budget_s:.3} s (solver status: {})",
                            rec.status()
                        ),
                    )
                }
            } else {
                rec
            }
        }
    };
    Some(JournalEntry {
        id,
        round,
        elapsed_s,
        over_budget,
        polish_from,
        record,
    })
}
