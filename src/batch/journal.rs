//! The study folder's durable state: `study.json` (fingerprint, shard) and the append-only
//! `journal.jsonl`.
//!
//! Durability follows the usual write-ahead-log discipline: each entry is serialised to one
//! line, written with a single `write_all` to a file opened in append mode, flushed and
//! `sync_data`-ed before the attempt counts as done. A crash can therefore leave at most one
//! torn (incomplete) last line; on load it is dropped, reported, and cut off the file before
//! anything is appended. A malformed line elsewhere (a flipped byte, an edit) is corruption:
//! it is skipped and reported with its line number, the good lines are kept, and the line is
//! left in the file as it is (nothing is deleted); its sample, when no other line records it,
//! is solved again. A write that fails (a full disk, a file-size limit) is an error that stops
//! the run, and the file is cut back to its last whole line first. The journal is
//! locked (`File::try_lock`, advisory, released when the process dies) so two processes cannot
//! run in one folder.
//!
//! The fingerprint is a 128-bit FNV-1a hash (two 64-bit FNV-1a lanes with different offset
//! bases; Fowler–Noll–Vo, IETF draft-eastlake-fnv) — an identity check, not a cryptographic one.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::{io_err, BatchError, BatchRecord, Result, Sample, Shard, JOURNAL_FILE, META_FILE};
use crate::table::write_atomic;

/// Version of the folder format.
pub const FORMAT_VERSION: u32 = 1;

/// `study.json`: what made the folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyMeta {
    /// Folder format version.
    pub format: u32,
    /// Fingerprint of the configuration and sample list.
    pub fingerprint: String,
    /// Shard of the ids solved here (`None`: the whole study).
    pub shard: Option<Shard>,
    /// Number of samples of the whole study (ids `0..samples`).
    pub samples: usize,
    /// Program and version that created the folder.
    pub created_by: String,
}

impl StudyMeta {
    /// Metadata of a new folder.
    pub fn new(fingerprint: &str, shard: Option<Shard>, samples: usize) -> Self {
        Self {
            format: FORMAT_VERSION,
            fingerprint: fingerprint.to_string(),
            shard,
            samples,
            created_by: format!("mecomap {}", env!("CARGO_PKG_VERSION")),
        }
    }

    /// Read `dir/study.json`; `None` when absent.
    pub fn read(dir: &Path) -> Result<Option<Self>> {
        let path = dir.join(META_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io_err(&path)(e)),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| BatchError::Corrupt {
                path,
                line: source.line(),
                source,
            })
    }

    /// The name under which `run --resume-anyway` keeps the journal of a folder made by another
    /// version: `journal.<created_by>.jsonl` with every character other than an ASCII letter,
    /// digit, `.` or `-` replaced by `-` (`journal.mecomap-0.1.0.jsonl`).
    pub fn set_aside_name(&self) -> String {
        let tag: String = self
            .created_by
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                    c
                } else {
                    '-'
                }
            })
            .collect();
        format!("journal.{tag}.jsonl")
    }

    /// Write `dir/study.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join(META_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|source| BatchError::Serialize {
            id: usize::MAX,
            source,
        })?;
        write_atomic(&path, format!("{text}\n").as_bytes()).map_err(io_err(&path))
    }
}

/// One journal line: a finished attempt.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct JournalEntry<R> {
    /// Sample id.
    pub id: usize,
    /// Round of the attempt (0 = first solve, r ≥ 1 = retry r).
    pub round: usize,
    /// Wall-clock time of the attempt, s.
    pub elapsed_s: f64,
    /// A success that returned after its deadline.
    #[serde(default)]
    pub over_budget: bool,
    /// A polishing attempt ([`super`], "Polishing"): the id of the neighbour it was
    /// warm-started from; `None` for the solves and retries of the rounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish_from: Option<usize>,
    /// The record.
    pub record: R,
}

impl<R> JournalEntry<R> {
    /// Whether the entry is a polishing attempt.
    pub fn is_polish(&self) -> bool {
        self.polish_from.is_some()
    }
}

/// The journal's content on load.
#[derive(Debug)]
pub(crate) struct Loaded<R> {
    /// Entries in file order.
    pub entries: Vec<JournalEntry<R>>,
    /// Torn last lines dropped (0 or 1).
    pub torn_lines: usize,
    /// Complete lines that are not a valid entry (corruption), 1-based; skipped.
    pub corrupt_lines: Vec<usize>,
}

/// Parse journal bytes. Returns the entries with the torn and corrupt lines, the length of the
/// valid prefix (to truncate a torn tail to) and whether a final newline must be added.
fn parse<R: BatchRecord>(bytes: &[u8]) -> (Loaded<R>, u64, bool) {
    let mut entries = Vec::new();
    let mut torn_lines = 0;
    let mut corrupt_lines = Vec::new();
    let mut good_len = 0u64;
    let mut needs_newline = false;
    let mut start = 0usize;
    let mut line_no = 0usize;
    while start < bytes.len() {
        line_no += 1;
        let (end, complete) = match bytes[start..].iter().position(|&b| b == b'\n') {
            Some(k) => (start + k, true),
            None => (bytes.len(), false),
        };
        let line = &bytes[start..end];
        let blank = line.iter().all(|b| b.is_ascii_whitespace());
        if !blank {
            match serde_json::from_slice::<JournalEntry<R>>(line) {
                Ok(e) => {
                    entries.push(e);
                    needs_newline = !complete;
                }
                Err(_) if complete => corrupt_lines.push(line_no),
                Err(_) => {
                    torn_lines += 1;
                    break;
                }
            }
        }
        if complete || !blank {
            good_len = if complete { end as u64 + 1 } else { end as u64 };
        }
        start = end + 1;
    }
    (
        Loaded {
            entries,
            torn_lines,
            corrupt_lines,
        },
        good_len,
        needs_newline,
    )
}

/// Read a journal without opening it for writing (for merge); a missing file is empty.
pub(crate) fn read_journal<R: BatchRecord>(dir: &Path) -> Result<Loaded<R>> {
    let path = dir.join(JOURNAL_FILE);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(io_err(&path)(e)),
    };
    Ok(parse(&bytes).0)
}

/// The journal opened for appending (locked).
#[derive(Debug)]
pub(crate) struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

fn sync_dir(dir: &Path) {
    // Make the creation of files durable; best effort (not every platform opens folders).
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

impl Journal {
    /// Open (creating when needed) the study folder `dir` for a run with `meta`: check or write
    /// `study.json`, lock and load the journal, cut a torn tail. A folder made by another
    /// version is refused, or, with `resume_other_version`, its journal is renamed to
    /// [`StudyMeta::set_aside_name`] (never overwritten: a numbered name when that exists) and
    /// the folder starts anew with `meta`.
    pub fn open<R: BatchRecord>(
        dir: &Path,
        meta: &StudyMeta,
        resume_other_version: bool,
    ) -> Result<(Self, Loaded<R>)> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let path = dir.join(JOURNAL_FILE);
        match StudyMeta::read(dir)? {
            Some(found) if found.created_by != meta.created_by && resume_other_version => {
                let mut set_meta = found.clone();
                set_meta.created_by = meta.created_by.clone();
                check_meta(dir, meta, &set_meta)?;
                set_aside(dir, &path, &found)?;
                meta.write(dir)?;
            }
            Some(found) => check_meta(dir, meta, &found)?,
            None => {
                if path.exists() {
                    return Err(BatchError::NotAStudy {
                        dir: dir.to_path_buf(),
                    });
                }
                meta.write(dir)?;
            }
        }
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(io_err(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => return Err(BatchError::Locked { path }),
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
        }
        sync_dir(dir);
        let bytes = std::fs::read(&path).map_err(io_err(&path))?;
        let (loaded, good_len, needs_newline) = parse::<R>(&bytes);
        if good_len < bytes.len() as u64 {
            file.set_len(good_len).map_err(io_err(&path))?;
            file.sync_data().map_err(io_err(&path))?;
        }
        if needs_newline {
            file.write_all(b"\n").map_err(io_err(&path))?;
            file.sync_data().map_err(io_err(&path))?;
        }
        Ok((
            Self {
                path,
                file: Mutex::new(file),
            },
            loaded,
        ))
    }

    /// Append one entry durably: one `write_all` of the whole line, flush, `sync_data`. A
    /// failed write is an error, and the file is cut back to its length before the write.
    pub fn append<R: BatchRecord>(&self, entry: &JournalEntry<R>) -> Result<()> {
        let mut line = serde_json::to_string(entry).map_err(|source| BatchError::Serialize {
            id: entry.id,
            source,
        })?;
        // A record that does not read back (e.g. a NaN `f64`, which JSON writes as `null`)
        // would make the journal unreadable on resume: refuse it now, before it is written.
        if let Err(e) = serde_json::from_str::<JournalEntry<R>>(&line) {
            return Err(BatchError::Invalid(format!(
                "the record of sample {} does not read back from JSON ({e}); non-finite floats \
                 are written as null: store them as Option<f64>",
                entry.id
            )));
        }
        line.push('\n');
        // A poisoned lock only means another worker panicked while holding it, which cannot
        // happen here (nothing in this block panics); the file is still usable.
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        let before = f.metadata().map_err(io_err(&self.path))?.len();
        let written = f
            .write_all(line.as_bytes())
            .and_then(|()| f.flush())
            .and_then(|()| f.sync_data());
        if written.is_err() {
            // A full disk or a file-size limit may have let part of the line through: cut the
            // file back to its last whole line, so the journal stays consistent for the next
            // run (which solves this sample again).
            let _ = f.set_len(before).and_then(|()| f.sync_data());
        }
        written.map_err(io_err(&self.path))
    }
}

fn shard_text(s: &Option<Shard>) -> String {
    match s {
        Some(s) => format!("shard {s}"),
        None => "the whole study".to_string(),
    }
}

/// Renames the journal of a folder made by `found`'s version to its set-aside name (with a
/// number when that name is taken), so that nothing computed is lost.
fn set_aside(dir: &Path, journal: &Path, found: &StudyMeta) -> Result<()> {
    if !journal.exists() {
        return Ok(());
    }
    let name = found.set_aside_name();
    let mut target = dir.join(&name);
    let mut k = 1;
    while target.exists() {
        k += 1;
        target = dir.join(name.replace(".jsonl", &format!(".{k}.jsonl")));
    }
    std::fs::rename(journal, &target).map_err(io_err(&target))?;
    sync_dir(dir);
    Ok(())
}

/// Refuse a folder made by another version of the program, or for another study or shard.
pub(crate) fn check_meta(dir: &Path, ours: &StudyMeta, found: &StudyMeta) -> Result<()> {
    if found.created_by != ours.created_by {
        return Err(BatchError::VersionMismatch {
            dir: dir.to_path_buf(),
            found: found.created_by.clone(),
            ours: ours.created_by.clone(),
            kept: found.set_aside_name(),
        });
    }
    if found.fingerprint != ours.fingerprint || found.samples != ours.samples {
        return Err(BatchError::FingerprintMismatch {
            dir: dir.to_path_buf(),
            expected: ours.fingerprint.clone(),
            found: found.fingerprint.clone(),
        });
    }
    if found.shard != ours.shard {
        return Err(BatchError::ShardMismatch {
            dir: dir.to_path_buf(),
            expected: shard_text(&ours.shard),
            found: shard_text(&found.shard),
        });
    }
    Ok(())
}

/// The best entry of each id.
///
/// First the *pre-polish* rule over the entries of the rounds ([`pre_polish_entries`]): the
/// first success, else the failure of the latest round (the latest in file order among
/// equals). Then the polishing attempts of the id, in the order of their neighbour id (file
/// order among repeats), each replacing the current best when it is
/// [`BatchRecord::better_than`] it. The result depends on the set of entries only, not on
/// their order in the file (which depends on the scheduling), except for exact repeats.
/// Also returns the number of duplicate entries (same id and round, or same id and polishing
/// neighbour).
pub(crate) fn best_entries<R: BatchRecord>(
    entries: &[JournalEntry<R>],
) -> (BTreeMap<usize, &JournalEntry<R>>, usize) {
    let (mut best, mut duplicates) = pre_polish_entries(entries);
    let mut polish: BTreeMap<(usize, usize), &JournalEntry<R>> = BTreeMap::new();
    for e in entries {
        if let Some(from) = e.polish_from {
            match polish.entry((e.id, from)) {
                std::collections::btree_map::Entry::Occupied(_) => duplicates += 1,
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(e);
                }
            }
        }
    }
    for ((id, _), e) in polish {
        match best.get(&id) {
            Some(b) if !e.record.better_than(&b.record) => {}
            _ => {
                best.insert(id, e);
            }
        }
    }
    (best, duplicates)
}

/// The best entry of each id among the entries of the rounds (polishing attempts left out):
/// the first success, else the failure of the latest round (the latest in file order among
/// equals). Also returns the number of duplicate entries (same id and round).
pub(crate) fn pre_polish_entries<R: BatchRecord>(
    entries: &[JournalEntry<R>],
) -> (BTreeMap<usize, &JournalEntry<R>>, usize) {
    let mut best: BTreeMap<usize, &JournalEntry<R>> = BTreeMap::new();
    let mut seen = std::collections::BTreeSet::new();
    let mut duplicates = 0;
    for e in entries.iter().filter(|e| !e.is_polish()) {
        if !seen.insert((e.id, e.round)) {
            duplicates += 1;
        }
        match best.get(&e.id) {
            None => {
                best.insert(e.id, e);
            }
            Some(b) => {
                let better =
                    !b.record.is_success() && (e.record.is_success() || e.round >= b.round);
                if better {
                    best.insert(e.id, e);
                }
            }
        }
    }
    (best, duplicates)
}

const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// A 128-bit FNV-1a fingerprint (32 hex digits) of byte strings; each part is length-prefixed
/// so `["ab", "c"]` and `["a", "bc"]` differ.
pub fn fingerprint(parts: &[&[u8]]) -> String {
    let mut h = [FNV_OFFSET, FNV_OFFSET ^ 0x9e37_79b9_7f4a_7c15];
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            for lane in h.iter_mut() {
                *lane ^= u64::from(b);
                *lane = lane.wrapping_mul(FNV_PRIME);
            }
        }
    };
    for p in parts {
        eat(&(p.len() as u64).to_le_bytes());
        eat(p);
    }
    format!("{:016x}{:016x}", h[0], h[1])
}

/// The fingerprint of a study: its canonical configuration text, its sample list (every
/// field, floats in their exact round-trip form) and the contents of the model files the
/// configuration names (`model_files`, e.g. an aerodynamic table; none for the built-in
/// models, which the program version covers).
pub fn study_fingerprint(config_toml: &str, samples: &[Sample], model_files: &[&[u8]]) -> String {
    let mut list = String::new();
    for s in samples {
        list.push_str(&format!(
            "{},{},{:?},{:?},{:?},{:?}\n",
            s.id, s.kind, s.parts, s.velocity_m_s, s.fpa_deg, s.third
        ));
    }
    let mut parts = vec![config_toml.as_bytes(), list.as_bytes()];
    parts.extend_from_slice(model_files);
    fingerprint(&parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, Serialize, Deserialize)]
    struct R {
        id: usize,
        ok: bool,
    }
    impl BatchRecord for R {
        fn id(&self) -> usize {
            self.id
        }
        fn failed(id: usize, _: &str, _: &str) -> Self {
            Self { id, ok: false }
        }
        fn is_success(&self) -> bool {
            self.ok
        }
        fn status(&self) -> &str {
            if self.ok {
                "ok"
            } else {
                "failed"
            }
        }
        fn csv_header() -> String {
            "id,ok".into()
        }
        fn csv_row(&self) -> String {
            format!("{},{}", self.id, self.ok)
        }
    }

    fn line(id: usize, round: usize, ok: bool) -> String {
        let e = JournalEntry {
            id,
            round,
            elapsed_s: 0.0,
            over_budget: false,
            polish_from: None,
            record: R { id, ok },
        };
        serde_json::to_string(&e).unwrap() + "\n"
    }

    #[test]
    fn torn_tail_dropped_and_middle_corruption_skipped() {
        let full = line(0, 0, true) + &line(1, 0, false);
        let torn = full.clone() + &line(2, 0, true)[..10];
        let (l, good, nl) = parse::<R>(torn.as_bytes());
        assert_eq!(l.entries.len(), 2);
        assert_eq!(l.torn_lines, 1);
        assert_eq!(good as usize, full.len());
        assert!(!nl);
        // A complete last object without its newline is kept, the newline added.
        let no_nl = full.clone() + line(2, 0, true).trim_end();
        let (l, good, nl) = parse::<R>(no_nl.as_bytes());
        assert_eq!((l.entries.len(), l.torn_lines, nl), (3, 0, true));
        assert_eq!(good as usize, no_nl.len());
        // Garbage in the middle is corruption: skipped and reported, the good lines kept.
        let bad = line(0, 0, true) + "{not json\n" + &line(1, 0, true);
        let (l, good, _) = parse::<R>(bad.as_bytes());
        assert_eq!(l.corrupt_lines, vec![2]);
        assert_eq!(
            l.entries.iter().map(|e| e.id).collect::<Vec<_>>(),
            vec![0, 1]
        );
        assert_eq!(good as usize, bad.len(), "nothing cut off");
    }

    #[test]
    fn best_entry_rules() {
        let text = line(3, 0, false)
            + &line(3, 1, true)
            + &line(3, 2, true)
            + &line(4, 0, false)
            + &line(4, 1, false)
            + &line(4, 1, false);
        let (l, _, _) = parse::<R>(text.as_bytes());
        let (best, dup) = best_entries(&l.entries);
        assert_eq!(best[&3].round, 1);
        assert!(best[&3].record.ok);
        assert_eq!(best[&4].round, 1);
        assert_eq!(dup, 1);
    }

    fn polish_line(id: usize, from: usize, ok: bool) -> JournalEntry<R> {
        JournalEntry {
            id,
            round: 3,
            elapsed_s: 0.0,
            over_budget: false,
            polish_from: Some(from),
            record: R { id, ok },
        }
    }

    /// Polishing entries replace a record only when better, whatever their file order, and
    /// do not count as rounds.
    #[test]
    fn polish_entries_replace_only_when_better_in_any_order() {
        let text = line(1, 0, true) + &line(2, 0, false) + &line(3, 0, false);
        let (mut l, _, _) = parse::<R>(text.as_bytes());
        let mut extra = [
            polish_line(1, 2, false),
            polish_line(2, 3, false),
            polish_line(2, 1, true),
            polish_line(3, 1, false),
        ];
        for order in 0..2 {
            if order == 1 {
                extra.reverse();
            }
            let mut all = l.entries.clone();
            all.extend(extra.iter().cloned());
            let (best, dup) = best_entries(&all);
            assert_eq!(dup, 0);
            // a failed polish does not replace a success
            assert_eq!(best[&1].polish_from, None);
            // a successful polish replaces a failure
            assert_eq!(best[&2].polish_from, Some(1));
            // a failure stays the pre-polish failure when no polish is better
            assert_eq!(best[&3].polish_from, None);
            let (pre, _) = pre_polish_entries(&all);
            assert!(pre.values().all(|e| !e.is_polish()));
            assert!(!pre[&2].record.ok);
        }
        l.entries.push(polish_line(2, 1, true));
        l.entries.push(polish_line(2, 1, true));
        assert_eq!(best_entries(&l.entries).1, 1);
        // the JSON line of a round's entry has no polish_from key
        assert!(!line(1, 0, true).contains("polish_from"));
    }

    #[test]
    fn fingerprint_separates_parts() {
        let a = fingerprint(&[b"ab", b"c"]);
        let b = fingerprint(&[b"a", b"bc"]);
        assert_ne!(a, b);
        assert_eq!(a.len(), 32);
        assert_eq!(a, fingerprint(&[b"ab", b"c"]));
    }
}
