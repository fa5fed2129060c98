//! What changed in a grid's blocks, newest last: for readers that keep something built from
//! the blocks (the renderer's face lists) and bring it up to date from the blocks that came
//! and went, without looking at every block of the grid.
//!
//! Not simulated state: no system reads it, it is neither hashed nor snapshotted, and a copy
//! of a grid starts a log of its own (a reader that built from one grid never takes another's
//! changes for its own).

use crate::block::Block;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};

/// The most changes a log keeps: past that the oldest go, and a reader further behind than
/// what is kept starts over from the blocks (as one that has never read does).
pub const MAX_BLOCK_CHANGES: usize = 4096;

/// One block in or out of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlockChange {
    /// The grid's generation just after the change ([`crate::BlockGrid::generation`]).
    pub generation: u64,
    /// The block that came or went.
    pub block: Block,
    /// Whether it came (inserted) or went (removed).
    pub inserted: bool,
}

/// Identities of logs, one per grid made or copied in this process: never state, never
/// written anywhere, only compared by a reader with the one it read last.
static NEXT_LOG: AtomicU64 = AtomicU64::new(1);

fn next_id() -> u64 {
    NEXT_LOG.fetch_add(1, Ordering::Relaxed)
}

/// A grid's block changes since `floor`, at most [`MAX_BLOCK_CHANGES`] of them.
#[derive(Debug)]
pub struct BlockChanges {
    id: u64,
    /// The generation from which the log is whole: every change after it is in `entries`.
    floor: u64,
    entries: VecDeque<BlockChange>,
}

impl Default for BlockChanges {
    fn default() -> Self {
        Self { id: next_id(), floor: 0, entries: VecDeque::new() }
    }
}

impl Clone for BlockChanges {
    /// A new log, empty, whole from `generation` on: see the module's note.
    fn clone(&self) -> Self {
        let floor = self.entries.back().map_or(self.floor, |c| c.generation);
        Self { id: next_id(), floor, entries: VecDeque::new() }
    }
}

impl BlockChanges {
    /// This log's identity, to hand back to [`Self::since`].
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Records one change, made at `generation`.
    pub(crate) fn push(&mut self, change: BlockChange) {
        if self.entries.len() == MAX_BLOCK_CHANGES
            && let Some(old) = self.entries.pop_front()
        {
            self.floor = old.generation;
        }
        self.entries.push_back(change);
    }

    /// Forgets every change: the log is whole from `generation` on (many blocks changed at
    /// once; a reader behind it starts over).
    pub(crate) fn restart(&mut self, generation: u64) {
        self.entries.clear();
        self.floor = generation;
    }

    /// The changes after generation `seen` of the log `id`, oldest first; `None` when that is
    /// another log or the changes since `seen` are no longer all kept.
    pub fn since(&self, id: u64, seen: u64) -> Option<impl Iterator<Item = &BlockChange>> {
        if id != self.id || seen < self.floor {
            return None;
        }
        let from = self.entries.partition_point(|c| c.generation <= seen);
        Some(self.entries.range(from..))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BlockKindId, BlockSize};
    use glam::IVec3;

    fn change(generation: u64) -> BlockChange {
        let block = Block { min: IVec3::ZERO, size: BlockSize::Quarter, kind: BlockKindId(0) };
        BlockChange { generation, block, inserted: true }
    }

    fn generations(log: &BlockChanges, seen: u64) -> Option<Vec<u64>> {
        log.since(log.id(), seen).map(|i| i.map(|c| c.generation).collect())
    }

    #[test]
    fn a_reader_gets_the_changes_after_what_it_saw() {
        let mut log = BlockChanges::default();
        for g in 1..=5 {
            log.push(change(g));
        }
        assert_eq!(generations(&log, 0), Some(vec![1, 2, 3, 4, 5]));
        assert_eq!(generations(&log, 3), Some(vec![4, 5]));
        assert_eq!(generations(&log, 5), Some(vec![]));
    }

    #[test]
    fn a_reader_behind_the_kept_changes_starts_over() {
        let mut log = BlockChanges::default();
        // One more than is kept: change 1 goes, so the log is whole from generation 1.
        for g in 1..=MAX_BLOCK_CHANGES as u64 + 1 {
            log.push(change(g));
        }
        assert_eq!(generations(&log, 0), None);
        assert_eq!(generations(&log, 1).map(|v| v.len()), Some(MAX_BLOCK_CHANGES));
        log.restart(10_000);
        assert_eq!(generations(&log, 9_999), None);
        assert_eq!(generations(&log, 10_000), Some(vec![]));
    }

    #[test]
    fn a_copy_is_another_log() {
        let mut log = BlockChanges::default();
        log.push(change(1));
        let copy = log.clone();
        assert_ne!(copy.id(), log.id());
        assert!(copy.since(log.id(), 0).is_none(), "the copy does not answer for the original");
        assert_eq!(generations(&copy, 1), Some(vec![]), "whole from the copied generation");
    }
}
