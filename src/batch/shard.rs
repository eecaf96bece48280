//! Shards (`--shard K/N`: the ids with `id mod N = K − 1`, round-robin) and the merge of shard
//! folders into one study folder (`mecomap merge DIR.. --out DIR`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::journal::{
    best_entries, check_meta, pre_polish_entries, read_journal, JournalEntry, StudyMeta,
};
use super::output::write_outputs;
use super::{io_err, BatchError, BatchRecord, Result, JOURNAL_FILE};
use crate::table::write_atomic;

/// Shard `index` of `count` (1-based: `1/2` and `2/2` cover a study).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// K, in 1..=count.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// Shard K of N, checked.
    pub fn new(index: usize, count: usize) -> Result<Self> {
        let s = Self { index, count };
        s.check()?;
        Ok(s)
    }

    /// Check 1 ≤ K ≤ N.
    pub fn check(&self) -> Result<()> {
        if self.count == 0 || self.index == 0 || self.index > self.count {
            return Err(BatchError::BadShard {
                text: self.to_string(),
                reason: "expected K/N with 1 <= K <= N".into(),
            });
        }
        Ok(())
    }

    /// Whether sample `id` belongs to this shard.
    pub fn contains(&self, id: usize) -> bool {
        id % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = BatchError;
    fn from_str(text: &str) -> Result<Self> {
        let bad = |reason: &str| BatchError::BadShard {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = text
            .trim()
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 1/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        Shard::new(k, n).map_err(|_| bad("expected K/N with 1 <= K <= N"))
    }
}

/// What a merge combined.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MergeSummary {
    /// Folders read.
    pub folders: usize,
    /// Ids recorded in the merged folder.
    pub records: usize,
    /// Of which successful.
    pub succeeded: usize,
    /// Ids of the study with no record in any folder (a missing shard or an unfinished run;
    /// `mecomap run` into the merged folder solves them).
    pub missing_ids: Vec<usize>,
    /// Entries found in several folders (the best one is kept).
    pub duplicate_entries: usize,
    /// Torn journal lines dropped.
    pub torn_lines: usize,
    /// Corrupt journal lines skipped (left in their folders).
    pub corrupt_lines: usize,
}

/// Merge the study folders `dirs` (shards of one study, same fingerprint) into `out`: its
/// journal holds the best entry of the rounds of every id and its polishing attempts,
/// `study.json` the whole study, and `solutions.csv` and the trajectories are written as by a
/// run. An existing `out` of the same study is merged
/// in too; one of another study is refused.
pub fn merge<R: BatchRecord>(dirs: &[PathBuf], out: &Path) -> Result<MergeSummary> {
    if dirs.is_empty() {
        return Err(BatchError::Merge("no folder to merge".into()));
    }
    let mut metas = Vec::with_capacity(dirs.len());
    for d in dirs {
        let m = StudyMeta::read(d)?.ok_or_else(|| {
            BatchError::Merge(format!(
                "{} is not a study folder (no study.json)",
                d.display()
            ))
        })?;
        metas.push(m);
    }
    let first = &metas[0];
    for (d, m) in dirs.iter().zip(&metas).skip(1) {
        if m.created_by != first.created_by {
            return Err(BatchError::Merge(format!(
                "{} was made by {} and {} by {}: results of two versions do not merge",
                dirs[0].display(),
                first.created_by,
                d.display(),
                m.created_by
            )));
        }
        if m.fingerprint != first.fingerprint || m.samples != first.samples {
            return Err(BatchError::Merge(format!(
                "{} (fingerprint {}, {} samples) and {} (fingerprint {}, {} samples) are not \
                 shards of the same study",
                dirs[0].display(),
                first.fingerprint,
                first.samples,
                d.display(),
                m.fingerprint,
                m.samples
            )));
        }
    }
    // the merged folder holds the shards' results: it is made by their version
    let mut meta = StudyMeta::new(&first.fingerprint, None, first.samples);
    meta.created_by = first.created_by.clone();
    let mut sources: Vec<PathBuf> = dirs.to_vec();
    if let Some(found) = StudyMeta::read(out)? {
        let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => a == b,
        };
        if !dirs.iter().any(|d| same(d, out)) {
            // A shard folder as the output would be ambiguous; only a merged one is accepted.
            check_meta(out, &meta, &found)?;
            sources.push(out.to_path_buf());
        }
    }
    let mut entries: Vec<JournalEntry<R>> = Vec::new();
    let mut summary = MergeSummary {
        folders: dirs.len(),
        ..Default::default()
    };
    for d in &sources {
        let l = read_journal::<R>(d)?;
        summary.torn_lines += l.torn_lines;
        summary.corrupt_lines += l.corrupt_lines.len();
        entries.extend(l.entries.into_iter().filter(|e| e.id < meta.samples));
    }
    let (best, duplicates) = best_entries(&entries);
    summary.duplicate_entries = duplicates;
    summary.records = best.len();
    summary.succeeded = best.values().filter(|e| e.record.is_success()).count();
    summary.missing_ids = (0..meta.samples)
        .filter(|id| !best.contains_key(id))
        .collect();

    std::fs::create_dir_all(out).map_err(io_err(out))?;
    // The merged journal: the pre-polish best entry of every id and every polishing attempt
    // (one per id and neighbour), so that a run into the merged folder sees the same
    // pre-polish records and does not redo a polishing attempt.
    let (pre, _) = pre_polish_entries(&entries);
    let mut polish: BTreeMap<(usize, usize), &JournalEntry<R>> = BTreeMap::new();
    for e in &entries {
        if let Some(f) = e.polish_from {
            polish.entry((e.id, f)).or_insert(e);
        }
    }
    let mut kept: Vec<&JournalEntry<R>> = pre.values().copied().collect();
    kept.extend(polish.values().copied());
    kept.sort_by_key(|e| (e.id, e.polish_from.is_some(), e.polish_from));
    let mut text = String::new();
    for e in kept {
        text.push_str(
            &serde_json::to_string(e)
                .map_err(|source| BatchError::Serialize { id: e.id, source })?,
        );
        text.push('\n');
    }
    let jpath = out.join(JOURNAL_FILE);
    write_atomic(&jpath, text.as_bytes()).map_err(io_err(&jpath))?;
    meta.write(out)?;
    let records: BTreeMap<usize, &R> = best.iter().map(|(id, e)| (*id, &e.record)).collect();
    write_outputs(out, &records)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_cover() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s, Shard { index: 2, count: 3 });
        assert_eq!(s.to_string(), "2/3");
        for bad in ["", "3", "0/2", "3/2", "a/2", "1/0", "1/2/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        // Every id in exactly one of N shards.
        let n = 3;
        for id in 0..20 {
            let hits = (1..=n)
                .filter(|&k| Shard::new(k, n).unwrap().contains(id))
                .count();
            assert_eq!(hits, 1);
        }
    }
}
