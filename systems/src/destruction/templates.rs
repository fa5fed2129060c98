//! The pattern sums kept per kind of destruction, and the scratch a destruction works in.

use super::geometry::AxisSides;
use crate::rng::AcceptedDraws;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// The pattern's contributions for one block, accumulated locally before they touch storage.
///
/// Every bone the pattern moves lies in the block's bone range, widened by one bone on each
/// side where the block's face lies on a lattice plane (there C is on the face and P or Q one
/// bone outwards; elsewhere they fall inside the range), so a [`BoneDelta`] over that box (at
/// most 7³) holds them all. The sums are kept as a template (see [`PatternTemplates`]); the
/// write-back adds a template row and the random pass's row together, then clamps.
#[derive(Clone, Debug, Default)]
pub struct PatternScratch {
    /// The last block's own bones (its bone range, spec §1): the bones its random pass moves.
    pub(super) block_bones: (IVec3, IVec3),
    /// The box of the last pattern: `block_bones`, widened.
    pub(super) bounds: (IVec3, IVec3),
    /// Where new kinds of pattern are summed.
    pub(super) delta: BoneDelta,
    /// The random pass's draws for the last block.
    pub(super) draws: AcceptedDraws,
    pub(super) templates: PatternTemplates,
    /// The template of the last pattern.
    pub(super) current: usize,
}

impl PatternScratch {
    /// Starts the pattern of a block whose own bones are `block_bones`.
    pub(super) fn reset(&mut self, block_bones: (IVec3, IVec3), sides: &AxisSides) {
        self.block_bones = block_bones;
        let widen = |side: usize| {
            IVec3::from_array(core::array::from_fn(|i| (sides.offset[i][side] == 0) as i32))
        };
        self.bounds = (block_bones.0 - widen(0), block_bones.1 + widen(1));
    }

    /// The summed pattern offset of bone `b` in the last pattern (zero outside its box, and
    /// before any pattern ran or after [`Self::forget_templates`]).
    pub fn get(&self, b: IVec3) -> Vec3 {
        self.templates
            .entries
            .get(self.current)
            .map_or(Vec3::ZERO, |t| t.sums.get(b - self.bounds.0).0)
    }

    /// The inclusive bone box the scratch covers.
    pub fn bounds(&self) -> (IVec3, IVec3) {
        self.bounds
    }

    /// Forgets every remembered pattern (the next patterns are computed edge by edge).
    pub fn forget_templates(&mut self) {
        self.templates = PatternTemplates::default();
    }

    /// The sums of the last pattern.
    pub(super) fn current_sums(&self) -> &DeltaSnapshot {
        &self.templates.entries[self.current].sums
    }
}

/// How many kinds of destruction a [`PatternScratch`] remembers (see [`PatternTemplates`]).
pub const KEPT_PATTERN_KINDS: usize = 8;

// Every block's own bones fit the random pass's draw buffer, and its widened box a
// `BoneDelta`: at most ((n + 6) >> 2) + 1 bones an axis for a block of n cells (its minimum
// corner 3 cells past a lattice plane), two more widened.
const _: () = {
    let mut i = 0;
    while i < BlockSize::ALL.len() {
        let per_axis = ((BlockSize::ALL[i].cells() + 6) >> 2) + 1;
        assert!((per_axis * per_axis * per_axis) as usize <= AcceptedDraws::MAX);
        assert!(per_axis + 2 <= DELTA_MAX_DIM);
        i += 1;
    }
};

/// The pattern sums of the last kinds of destruction met for the first time.
///
/// A block's pattern, relative to its bone box, depends only on its size, its cell position
/// modulo the 4 cells between bones (which fixes its corner positions, lattice planes and
/// box), which edges qualify, `s(n) · MaxBoneOffset` and the table: blocks alike in all of
/// that — most of a grid's blocks, destroyed together — get the same sums, bit for bit. The
/// first of a kind is computed edge by edge and kept; the next ones copy it. A new kind
/// replaces the kept ones in turn (the oldest first met goes first; a copy does not renew
/// an entry).
#[derive(Clone, Debug, Default)]
pub struct PatternTemplates {
    /// The table the kept patterns were made with, as bits.
    table: Option<[u32; 48]>,
    /// The kept patterns, at most [`KEPT_PATTERN_KINDS`].
    pub(super) entries: Vec<PatternTemplate>,
    /// The entry the next new kind replaces, once all are taken.
    next: usize,
}

/// One kept pattern.
#[derive(Clone, Debug, Default)]
pub(super) struct PatternTemplate {
    /// The kind it is the pattern of (see [`PatternTemplates::key`]).
    key: u64,
    /// Its bone pushes.
    pub(super) pushes: u32,
    /// Its sums, relative to its box.
    pub(super) sums: DeltaSnapshot,
}

impl PatternTemplates {
    /// What identifies a kind of destruction, given the table.
    #[inline]
    pub(super) fn key(block: &Block, mask: u16, amount_m: f32) -> u64 {
        let align = block.min & 3;
        ((amount_m.to_bits() as u64) << 32)
            | ((mask as u64) << 16)
            | ((block.size.cells() as u64) << 6)
            | (align.x | align.y << 2 | align.z << 4) as u64
    }

    /// The entry of `key`, after forgetting everything if `table` is not the one the kept
    /// patterns were made with.
    #[inline]
    pub(super) fn find(&mut self, table: &CornerLookup, key: u64) -> Option<usize> {
        let bits: [u32; 48] = core::array::from_fn(|i| {
            let e = table.0[i / 12][i / 3 % 4];
            [e.corner_bone_intensity, e.closer_bone_intensity, e.further_bone_intensity][i % 3]
                .to_bits()
        });
        if self.table != Some(bits) {
            *self = Self { table: Some(bits), ..Self::default() };
            return None;
        }
        self.entries.iter().position(|t| t.key == key)
    }

    /// Keeps the pattern sums in `delta` as those of `key`; returns their entry.
    pub(super) fn keep(&mut self, key: u64, pushes: u32, delta: &BoneDelta) -> usize {
        if self.entries.len() < KEPT_PATTERN_KINDS {
            self.entries.push(PatternTemplate::default());
            self.next = self.entries.len() - 1;
        }
        let t = &mut self.entries[self.next];
        t.key = key;
        t.pushes = pushes;
        delta.snapshot_into(&mut t.sums);
        let kept = self.next;
        self.next = (self.next + 1) % KEPT_PATTERN_KINDS;
        kept
    }
}
