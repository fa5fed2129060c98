//! The block grid: which block occupies each 0.25 m cell, in O(1).

use crate::block::{Block, BlockSize};
use crate::changes::{BlockChange, BlockChanges, MAX_BLOCK_CHANGES};
use crate::chunked::{ChunkedVolume, VolumeTooLarge};
use crate::limits::MAX_OCCUPANCY_BYTES;
use bevy_ecs::prelude::*;
use glam::IVec3;

/// Stable identity of a grid within a scenario (entity ids are not: they depend on spawn order).
#[derive(
    Component,
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Default,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(transparent)]
pub struct GridId(pub u32);

/// Why a block could not be placed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlaceError {
    /// Another block already covers a cell of the new one.
    #[error("block of {size} at {min} overlaps the block at {other_min}")]
    Overlap {
        /// Where the new block would sit.
        min: IVec3,
        /// Its size.
        size: BlockSize,
        /// Minimum cell of the block in the way.
        other_min: IVec3,
    },
    /// The grid cannot grow that far.
    #[error(transparent)]
    TooLarge(#[from] VolumeTooLarge),
    /// The grid's cell occupancy would grow past [`MAX_OCCUPANCY_BYTES`].
    #[error(
        "block of {size} at {min} would take the grid's cell occupancy past {MAX_OCCUPANCY_BYTES} bytes (512 MiB)"
    )]
    OccupancyFull {
        /// Where the new block would sit.
        min: IVec3,
        /// Its size.
        size: BlockSize,
    },
}

/// Occupancy of one grid: cell → block entity, O(1) through chunks of 16³ cells.
///
/// Slots name block entities (slot number 0 = empty). A chunk met by at most 255 blocks
/// stores one byte a cell, an index into the chunk's list of the slots of those blocks (4
/// KiB a chunk and 4 bytes a block: a chunk meets at most 27 blocks of 2.5 m or 125 of 1 m);
/// a chunk met by more (0.25 m and 0.5 m blocks) stores the 4-byte slot of each cell (16
/// KiB). Beside each chunk of cells, its occupancy as bit rows along each axis (1.5 KiB a
/// chunk) answers "is this run of cells occupied" — the corner test — in one word per chunk.
/// The chunks' bytes are counted as they are allocated and are at most
/// [`MAX_OCCUPANCY_BYTES`]: a block that would take them further is refused
/// ([`PlaceError::OccupancyFull`]). The occupancy is filled by [`crate::spawn_block`] (or,
/// many blocks at once, [`crate::spawn_blocks`]); the systems that destroy, remove or grind a
/// block take it out here as they despawn its entity.
#[derive(Component, Clone, Debug, Default)]
pub struct BlockGrid {
    /// The chunk index of the cells alone (no data: a chunk's number finds its entries in
    /// `chunks` and `bits`).
    cells: Cells,
    /// The cells of each chunk of `cells`, by the chunk's number there.
    chunks: Vec<ChunkCells>,
    /// Occupancy bit rows of each chunk of `cells`, by the chunk's number there.
    bits: Vec<RowBits>,
    /// The bytes `chunks` and `bits` may hold (see [`Self::occupancy_bytes`]): at most
    /// [`MAX_OCCUPANCY_BYTES`].
    occupancy_bytes: u64,
    /// How many blocks each bone belongs to (spec §1's widened box), so "bones of surviving
    /// blocks" is one lookup.
    owners: ChunkedVolume<u16, 3>,
    /// Beside the owner counts: each bone's deformation multiplier (spec §2), the smallest
    /// among the blocks it belongs to, 1 where it belongs to none. Allocated with the owner
    /// counts' chunks.
    multipliers: ChunkedVolume<f32, 3>,
    /// The deformation multiplier of each block kind, by [`crate::block::BlockKindId`] (kinds past
    /// its end: 1). Set from the configuration by [`Self::set_kind_multipliers`].
    kind_multipliers: Vec<f32>,
    /// Blocks whose kind's multiplier is below 1: while there are none every bone's
    /// multiplier is 1 and removals need not recompute any.
    soft_blocks: usize,
    slots: Vec<Option<(Entity, Block)>>,
    free: Vec<u32>,
    count: usize,
    /// Bumped by every insertion and removal.
    generation: u64,
    /// The inclusive box of every cell a block has covered since the grid was made.
    bounds: Option<(IVec3, IVec3)>,
    /// The blocks that came and went, for readers that rebuild only what changed (not state:
    /// see [`crate::changes`]).
    changes: BlockChanges,
}

impl BlockGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether any block covers cell `c`.
    #[inline]
    pub fn is_occupied(&self, c: IVec3) -> bool {
        self.slot_at(c) != 0
    }

    /// The slot number of the block covering `c` (0 for none).
    #[inline(always)]
    fn slot_at(&self, c: IVec3) -> u32 {
        match self.cells.chunk_number(Cells::chunk_of(c)) {
            Some(n) => self.chunks[n].slot(Cells::local(c)),
            None => 0,
        }
    }

    /// Whether every cell of the run of `len` cells from `start` up along `axis` is occupied:
    /// one bit-row test per chunk the run crosses.
    #[inline]
    pub fn run_occupied(&self, start: IVec3, axis: usize, len: i32) -> bool {
        match axis {
            0 => self.run_occupied_along::<0>(start, len),
            1 => self.run_occupied_along::<1>(start, len),
            _ => self.run_occupied_along::<2>(start, len),
        }
    }

    /// [`Self::run_occupied`] along the constant axis `A`.
    #[inline]
    pub fn run_occupied_along<const A: usize>(&self, start: IVec3, len: i32) -> bool {
        run_of_bits::<A>(start, len, |chunk| self.chunk_bits(chunk))
    }

    /// The occupancy bits of cell chunk `chunk` (all clear where none is allocated).
    #[inline(always)]
    fn chunk_bits(&self, chunk: IVec3) -> &RowBits {
        match self.cells.chunk_number(chunk) {
            Some(n) => &self.bits[n],
            None => &NO_BITS,
        }
    }

    /// A view of the occupancy of the cells `lo..=hi` (at most 17 cells an axis, so at most
    /// 2 × 2 × 2 chunks) that finds a chunk's bit rows without the chunk index: what a
    /// destruction pattern's corner tests read around one block.
    #[inline]
    pub fn neighbourhood(&self, lo: IVec3, hi: IVec3) -> Neighbourhood<'_> {
        debug_assert!((hi - lo).cmple(IVec3::splat(16)).all(), "{lo}..={hi} too wide");
        let base = Cells::chunk_of(lo);
        let bits = core::array::from_fn(|i| {
            let o = IVec3::new(i as i32 & 1, (i as i32 >> 1) & 1, (i as i32 >> 2) & 1);
            self.chunk_bits(base + o)
        });
        Neighbourhood { grid: self, base, bits }
    }

    /// The block covering cell `c`: its entity and data.
    #[inline]
    pub fn block_at(&self, c: IVec3) -> Option<(Entity, Block)> {
        match self.slot_at(c) {
            0 => None,
            s => self.slots[(s - 1) as usize],
        }
    }

    /// Number of blocks in the grid.
    pub fn len(&self) -> usize {
        self.count
    }

    /// A number that changes whenever a block is placed or removed (views that cache what they
    /// built from the blocks compare it; the block count alone misses a removal and a
    /// placement in the same tick).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The blocks that came and went, newest last (see [`crate::changes`]).
    pub fn changes(&self) -> &BlockChanges {
        &self.changes
    }

    /// The inclusive box of cells that holds every block (every cell a block has covered since
    /// the grid was made: removals do not shrink it), or `None` before the first block. No
    /// cell outside it is occupied, so walks through the grid (projectiles, thrown bodies)
    /// clip to it.
    pub fn cell_bounds(&self) -> Option<(IVec3, IVec3)> {
        self.bounds
    }

    /// Whether the 16³-cell chunk `chunk` (cell / 16, rounded down) has storage (it may
    /// still be empty): searches that walk chunks skip the others.
    #[inline]
    pub fn has_cell_chunk(&self, chunk: IVec3) -> bool {
        self.cells.chunk_number(chunk).is_some()
    }

    /// Sets the box [`Self::cell_bounds`] reports (restoring a saved grid: the box covers
    /// every cell a block has covered, and does not shrink when blocks leave). A box that
    /// does not hold every block's cells is widened to hold them.
    pub fn set_cell_bounds(&mut self, bounds: Option<(IVec3, IVec3)>) {
        self.bounds = match (bounds, self.bounds) {
            (Some((lo, hi)), Some((blo, bhi))) => Some((lo.min(blo), hi.max(bhi))),
            (b, None) => b,
            (None, b) => b,
        };
    }

    /// Whether the grid has no blocks.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Checks that `block` could be placed: in range and overlapping nothing.
    pub fn check_free(&self, block: &Block) -> Result<(), PlaceError> {
        let n = block.size.cells();
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    if let Some((_, other)) = self.block_at(block.min + IVec3::new(x, y, z)) {
                        return Err(PlaceError::Overlap {
                            min: block.min,
                            size: block.size,
                            other_min: other.min,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Records `block` (owned by `entity`) in the occupancy. Fails, changing nothing, when it
    /// would overlap another block or the grid cannot grow that far.
    pub fn insert(&mut self, entity: Entity, block: Block) -> Result<(), PlaceError> {
        self.check_free(&block)?;
        let n = block.size.cells();
        let hi = block.min + IVec3::splat(n - 1);
        // The bytes the new block's chunks take: each new chunk, each list it fills.
        let mut grows = 0u64;
        for z in (block.min.z >> 4)..=(hi.z >> 4) {
            for y in (block.min.y >> 4)..=(hi.y >> 4) {
                for x in (block.min.x >> 4)..=(hi.x >> 4) {
                    grows += match self.cells.chunk_number(IVec3::new(x, y, z)) {
                        Some(k) => self.chunks[k].growth_bytes(1),
                        None => ChunkCells::new_bytes(1),
                    };
                }
            }
        }
        if self.occupancy_bytes.saturating_add(grows) > MAX_OCCUPANCY_BYTES {
            return Err(PlaceError::OccupancyFull { min: block.min, size: block.size });
        }
        self.cells.ensure_box(block.min, hi)?;
        self.allocated_chunks();
        self.occupancy_bytes += grows;
        let slot = match self.free.pop() {
            Some(s) => {
                self.slots[s as usize] = Some((entity, block));
                s
            }
            None => {
                self.slots.push(Some((entity, block)));
                (self.slots.len() - 1) as u32
            }
        };
        self.write_block(block, slot + 1);
        self.bounds = Some(match self.bounds {
            None => (block.min, hi),
            Some((lo, top)) => (lo.min(block.min), top.max(hi)),
        });
        self.count_owners(&block, 1);
        let mu = self.kind_multiplier(block.kind);
        if mu < 1.0 {
            self.soft_blocks += 1;
            let (lo, hi) = crate::bones::bone_range_of_block(&block);
            self.multipliers.for_each_chunk_in_box_mut(lo, hi, |_, l0, l1, d| {
                for_each_local(l0, l1, |i| d[i] = d[i].min(mu));
            });
        }
        self.count += 1;
        self.generation += 1;
        self.changes.push(BlockChange { generation: self.generation, block, inserted: true });
        Ok(())
    }

    /// Records many blocks at once: the same grid as [`Self::insert`] for each `(entity,
    /// block)` in order (cells, occupancy bits, slots, owner counts, multipliers, bounds, and
    /// the generation bumped once per block), but each 16³ chunk of cells and each 8³ chunk
    /// of bones is filled once for all the blocks it holds: the blocks are grouped by chunk
    /// (a sort of one key per block and chunk), so the order of `blocks` costs nothing.
    ///
    /// All or nothing: when one block could not be inserted one by one (it overlaps a block
    /// already in the grid or an earlier one of `blocks`, or the grid cannot grow that far),
    /// returns its index in `blocks` and the error [`Self::insert`] would give, and the grid
    /// is left as it was. Working that error out inserts one by one into a copy of the grid
    /// (only on that path, or where the bulk check cannot tell).
    ///
    /// # Errors
    /// The first block, in the order of `blocks`, that [`Self::insert`] would refuse.
    pub fn insert_many(&mut self, blocks: &[(Entity, Block)]) -> Result<(), (usize, PlaceError)> {
        if blocks.is_empty() {
            return Ok(());
        }
        match self.plan_many(blocks) {
            Some(plan) => self.fill_many(blocks, &plan),
            None => self.insert_one_by_one(blocks)?,
        }
        Ok(())
    }

    /// [`Self::insert`] for each block in turn, into a copy that replaces this grid only if
    /// every block goes in: the path of a batch the bulk check refused.
    #[cold]
    fn insert_one_by_one(&mut self, blocks: &[(Entity, Block)]) -> Result<(), (usize, PlaceError)> {
        let mut copy = self.clone();
        for (i, &(e, b)) in blocks.iter().enumerate() {
            copy.insert(e, b).map_err(|err| (i, err))?;
        }
        *self = copy;
        Ok(())
    }

    /// Checks that every block of `blocks` fits (no overlap with the grid or each other, every
    /// cell within reach of the chunk index) without changing the grid; `None` when one does
    /// not. The plan groups the blocks by the cell chunks and bone chunks they cover.
    fn plan_many(&self, blocks: &[(Entity, Block)]) -> Option<ManyPlan> {
        // Cell boxes, with the far corner checked (a corner past i32 cannot be stored).
        let mut boxes = Vec::with_capacity(blocks.len());
        for (_, b) in blocks {
            let hi = IVec3::new(
                b.min.x.checked_add(b.size.cells() - 1)?,
                b.min.y.checked_add(b.size.cells() - 1)?,
                b.min.z.checked_add(b.size.cells() - 1)?,
            );
            boxes.push((b.min, hi));
        }
        let cells = chunk_groups::<4>(&boxes, self.cells.index_box())?;
        // Overlap: each chunk's occupied rows (along x) from the grid, then each block's rows
        // in turn; a row bit already set is an overlap. And the bytes the chunks grow by.
        let mut grows = 0u64;
        for group in cells.groups() {
            let mut rows = match self.cells.chunk_number(group.chunk) {
                Some(n) => {
                    grows += self.chunks[n].growth_bytes(group.members.len());
                    self.bits[n].0[0]
                }
                None => {
                    grows += ChunkCells::new_bytes(group.members.len());
                    [0u16; 256]
                }
            };
            let base = group.chunk << 4i32;
            for &i in group.members {
                let (l0, l1) = local_box::<4>(boxes[i as usize], base);
                let mask = row_mask(l0.x, l1.x);
                for z in l0.z..=l1.z {
                    for y in l0.y..=l1.y {
                        let r = &mut rows[(z * 16 + y) as usize];
                        if *r & mask != 0 {
                            return None;
                        }
                        *r |= mask;
                    }
                }
            }
        }
        if self.occupancy_bytes.saturating_add(grows) > MAX_OCCUPANCY_BYTES {
            return None;
        }
        let bone_boxes: Vec<(IVec3, IVec3)> =
            blocks.iter().map(|(_, b)| crate::bones::bone_range_of_block(b)).collect();
        let bones = chunk_groups::<3>(&bone_boxes, self.owners.index_box())?;
        let (mut lo, mut hi) = boxes[0];
        for &(l, h) in &boxes {
            (lo, hi) = (lo.min(l), hi.max(h));
        }
        Some(ManyPlan { boxes, bone_boxes, cells, bones, bounds: (lo, hi), grows })
    }

    /// Writes the blocks `plan_many` accepted, chunk by chunk.
    fn fill_many(&mut self, blocks: &[(Entity, Block)], plan: &ManyPlan) {
        // Slots in the order `insert` takes them: freed ones first (last freed first).
        let mut slot_of = Vec::with_capacity(blocks.len());
        for &(e, b) in blocks {
            let s = match self.free.pop() {
                Some(s) => {
                    self.slots[s as usize] = Some((e, b));
                    s
                }
                None => {
                    self.slots.push(Some((e, b)));
                    (self.slots.len() - 1) as u32
                }
            };
            slot_of.push(s + 1);
        }
        // Cells and their bit rows, a chunk at a time (the index grown once for them all).
        let (clo, chi) = plan.cells.chunk_box;
        self.cells.reserve_index_box(clo, chi).expect("planned within the index limit");
        for group in plan.cells.groups() {
            let n = self.cells.ensure_chunk(group.chunk).expect("index holds the chunk");
            self.allocated_chunks();
            let base = group.chunk << 4i32;
            let (cells, bits) = (&mut self.chunks[n], &mut self.bits[n]);
            cells.reserve(group.members.len());
            for &i in group.members {
                let (l0, l1) = local_box::<4>(plan.boxes[i as usize], base);
                cells.fill_box(l0, l1, slot_of[i as usize]);
                bits.fill_box(l0, l1, true);
            }
        }
        self.occupancy_bytes += plan.grows;
        let (lo, hi) = plan.bounds;
        self.bounds = Some(match self.bounds {
            None => (lo, hi),
            Some((blo, bhi)) => (blo.min(lo), bhi.max(hi)),
        });
        // Owner counts and multipliers, a bone chunk at a time; new multiplier chunks start
        // at 1 and are numbered as the owner counts' are.
        let (blo, bhi) = plan.bones.chunk_box;
        self.owners.reserve_index_box(blo, bhi).expect("planned within the index limit");
        let mus: Vec<f32> = blocks.iter().map(|(_, b)| self.kind_multiplier(b.kind)).collect();
        for group in plan.bones.groups() {
            let n = self.owners.ensure_chunk(group.chunk).expect("index holds the chunk");
            for &c in &self.owners.chunk_coords()[self.multipliers.chunk_count()..] {
                // As `insert`: a chunk its index cannot reach is left out (bones read 1).
                if let Ok(m) = self.multipliers.ensure_chunk(c) {
                    self.multipliers.chunk_by_number_mut(m).fill(1.0);
                }
            }
            let base = group.chunk << 3i32;
            let counts = self.owners.chunk_by_number_mut(n);
            for &i in group.members {
                let (l0, l1) = local_box::<3>(plan.bone_boxes[i as usize], base);
                for_each_local(l0, l1, |k| counts[k] = counts[k].wrapping_add(1));
            }
            let Some(m) = self.multipliers.chunk_number(group.chunk) else {
                continue;
            };
            let d = self.multipliers.chunk_by_number_mut(m);
            for &i in group.members {
                let mu = mus[i as usize];
                if mu < 1.0 {
                    let (l0, l1) = local_box::<3>(plan.bone_boxes[i as usize], base);
                    for_each_local(l0, l1, |k| d[k] = d[k].min(mu));
                }
            }
        }
        self.soft_blocks += mus.iter().filter(|&&mu| mu < 1.0).count();
        self.count += blocks.len();
        let first = self.generation;
        self.generation += blocks.len() as u64;
        if blocks.len() > MAX_BLOCK_CHANGES / 2 {
            // A reader behind this many blocks is better off starting over.
            self.changes.restart(self.generation);
        } else {
            for (i, &(_, block)) in blocks.iter().enumerate() {
                let generation = first + i as u64 + 1;
                self.changes.push(BlockChange { generation, block, inserted: true });
            }
        }
    }

    /// Removes the block whose minimum cell is `min`; returns its entity and data.
    pub fn remove(&mut self, min: IVec3) -> Option<(Entity, Block)> {
        let s = self.slot_at(min);
        let (entity, block) = self.slots.get(s.checked_sub(1)? as usize).copied().flatten()?;
        if block.min != min {
            return None;
        }
        self.write_block(block, 0);
        self.count_owners(&block, -1);
        self.slots[(s - 1) as usize] = None;
        self.free.push(s - 1);
        let mu = self.kind_multiplier(block.kind);
        if mu < 1.0 {
            self.soft_blocks -= 1;
            self.recompute_multipliers(&block, mu);
        }
        self.count -= 1;
        self.generation += 1;
        self.changes.push(BlockChange { generation: self.generation, block, inserted: false });
        Some((entity, block))
    }

    fn count_owners(&mut self, block: &Block, delta: i32) {
        let (lo, hi) = crate::bones::bone_range_of_block(block);
        let _ = self.owners.ensure_box(lo, hi);
        // The multipliers' chunks start at 1 (no owner scales nothing), numbered as the
        // owner counts' are.
        for &c in &self.owners.chunk_coords()[self.multipliers.chunk_count()..] {
            if let Ok(n) = self.multipliers.ensure_chunk(c) {
                self.multipliers.chunk_by_number_mut(n).fill(1.0);
            }
        }
        self.owners.for_each_chunk_in_box_mut(lo, hi, |_, l0, l1, d| {
            for z in l0.z..=l1.z {
                for y in l0.y..=l1.y {
                    for x in l0.x..=l1.x {
                        let c = &mut d[((z * 8 + y) * 8 + x) as usize];
                        *c = (*c as i32 + delta) as u16;
                    }
                }
            }
        });
    }

    /// The owner counts of bone chunk `chunk` (8³ bones, local (z, y, x) order), if any block
    /// touches it.
    #[inline]
    pub fn owner_chunk(&self, chunk: IVec3) -> Option<&[u16]> {
        self.owners.chunk_slice(chunk)
    }

    /// How many blocks bone `b` belongs to.
    #[inline]
    pub fn bone_owners(&self, b: IVec3) -> u16 {
        self.owners.get(b)
    }

    /// The deformation multiplier of bone `b` (spec §2): the smallest `deformation_multiplier`
    /// among the blocks it belongs to, 1 when it belongs to none. Every push a trigger gives
    /// the bone is scaled by it.
    #[inline]
    pub fn bone_multiplier(&self, b: IVec3) -> f32 {
        match self.multipliers.chunk_slice(b >> 3i32) {
            Some(d) => d[ChunkedVolume::<f32, 3>::local(b)],
            None => 1.0,
        }
    }

    /// The multipliers of bone chunk `chunk` (8³ bones, local (z, y, x) order, as
    /// [`Self::owner_chunk`]), if any block touches it.
    #[inline]
    pub fn multiplier_chunk(&self, chunk: IVec3) -> Option<&[f32]> {
        self.multipliers.chunk_slice(chunk)
    }

    /// Whether some block's multiplier is below 1 (otherwise every bone's is 1).
    #[inline]
    pub fn has_soft_blocks(&self) -> bool {
        self.soft_blocks > 0
    }

    /// The deformation multiplier of block kind `kind` (1 for a kind the table lacks).
    #[inline]
    pub fn kind_multiplier(&self, kind: crate::block::BlockKindId) -> f32 {
        self.kind_multipliers.get(kind.0 as usize).copied().unwrap_or(1.0)
    }

    /// The deformation multiplier of every block kind, by kind id, as last set.
    pub fn kind_multipliers(&self) -> &[f32] {
        &self.kind_multipliers
    }

    /// Sets the deformation multiplier of every block kind (by kind id: the configuration's
    /// [`crate::SimulationConfiguration::kind_multipliers`]). When the table changes, every
    /// bone's multiplier is worked out again from the blocks in the grid (once per change:
    /// one pass over the blocks).
    pub fn set_kind_multipliers(&mut self, table: &[f32]) {
        if self.kind_multipliers == table {
            return;
        }
        self.kind_multipliers = table.to_vec();
        for n in 0..self.multipliers.chunk_count() {
            self.multipliers.chunk_by_number_mut(n).fill(1.0);
        }
        self.soft_blocks = 0;
        let soft: Vec<(Block, f32)> = self
            .slots
            .iter()
            .flatten()
            .map(|&(_, b)| (b, self.kind_multiplier(b.kind)))
            .filter(|&(_, mu)| mu < 1.0)
            .collect();
        self.soft_blocks = soft.len();
        for (b, mu) in soft {
            let (lo, hi) = crate::bones::bone_range_of_block(&b);
            self.multipliers.for_each_chunk_in_box_mut(lo, hi, |_, l0, l1, d| {
                for_each_local(l0, l1, |i| d[i] = d[i].min(mu));
            });
        }
    }

    /// After `gone` (multiplier `mu` < 1) left the grid: the bones it belonged to whose
    /// multiplier was `mu` take the smallest of their remaining owners' again (1 with none).
    /// A bone's owners are the blocks covering a cell of the 8³ cells around it, so the
    /// blocks around `gone`'s widened box are found once, from its cells and a 4-cell margin.
    fn recompute_multipliers(&mut self, gone: &Block, mu: f32) {
        let (lo, hi) = crate::bones::bone_range_of_block(gone);
        let (clo, chi) = (lo * 4 - IVec3::splat(4), hi * 4 + IVec3::splat(3));
        let mut near: Vec<u32> = Vec::new();
        for z in clo.z..=chi.z {
            for y in clo.y..=chi.y {
                for x in clo.x..=chi.x {
                    let s = self.slot_at(IVec3::new(x, y, z));
                    if s != 0 && near.last() != Some(&s) {
                        near.push(s);
                    }
                }
            }
        }
        near.sort_unstable();
        near.dedup();
        let near: Vec<((IVec3, IVec3), f32)> = near
            .into_iter()
            .filter_map(|s| self.slots[(s - 1) as usize])
            .map(|(_, b)| (crate::bones::bone_range_of_block(&b), self.kind_multiplier(b.kind)))
            .filter(|&(_, m)| m < 1.0)
            .collect();
        let owners = &self.owners;
        self.multipliers.for_each_chunk_in_box_mut(lo, hi, |base, l0, l1, d| {
            let counts = owners.chunk_slice(base >> 3i32);
            for z in l0.z..=l1.z {
                for y in l0.y..=l1.y {
                    for x in l0.x..=l1.x {
                        let i = ((z * 8 + y) * 8 + x) as usize;
                        if d[i] != mu {
                            continue; // another owner was softer: still the smallest
                        }
                        let b = base + IVec3::new(x, y, z);
                        d[i] = if counts.is_none_or(|c| c[i] == 0) {
                            1.0
                        } else {
                            near.iter()
                                .filter(|((l, h), _)| b.cmpge(*l).all() && b.cmple(*h).all())
                                .fold(1.0f32, |m, &(_, k)| m.min(k))
                        };
                    }
                }
            }
        });
    }

    /// Sets the cells of `block` (their chunks allocated) to slot number `slot`, or clears
    /// them (`slot` 0), with their occupancy bits.
    fn write_block(&mut self, block: Block, slot: u32) {
        let (lo, hi) = (block.min, block.min + IVec3::splat(block.size.cells() - 1));
        for z in (lo.z >> 4)..=(hi.z >> 4) {
            for y in (lo.y >> 4)..=(hi.y >> 4) {
                for x in (lo.x >> 4)..=(hi.x >> 4) {
                    let chunk = IVec3::new(x, y, z);
                    let n = self.cells.chunk_number(chunk).expect("chunks allocated on insert");
                    let (l0, l1) = local_box::<4>((lo, hi), chunk << 4i32);
                    self.chunks[n].fill_box(l0, l1, slot);
                    self.bits[n].fill_box(l0, l1, slot != 0);
                }
            }
        }
    }

    /// Cell lists and bit rows for the chunks `cells` allocated since the last call (chunks
    /// are numbered in allocation order: their entries follow them).
    fn allocated_chunks(&mut self) {
        let n = self.cells.chunk_count();
        self.chunks.resize_with(n, ChunkCells::new);
        self.bits.resize(n, NO_BITS);
    }

    /// All blocks, in slot order (not canonical: sort before anything order-sensitive).
    pub fn blocks(&self) -> impl Iterator<Item = (Entity, Block)> + '_ {
        self.slots.iter().flatten().copied()
    }

    /// Bytes held by the occupancy: the cells, their bit rows and chunk index
    /// ([`Self::cell_memory_bytes`]), the bones' owner counts and multipliers, the slots.
    pub fn memory_bytes(&self) -> usize {
        self.cell_memory_bytes()
            + self.owners.memory_bytes()
            + self.multipliers.memory_bytes()
            + self.kind_multipliers.capacity() * size_of::<f32>()
            + self.slots.capacity() * size_of::<Option<(Entity, Block)>>()
            + self.free.capacity() * size_of::<u32>()
    }

    /// Bytes held by the cells alone: each chunk's cells (and list of blocks), its bit rows,
    /// the chunk index.
    pub fn cell_memory_bytes(&self) -> usize {
        self.cells.memory_bytes()
            + self.chunks.capacity() * size_of::<ChunkCells>()
            + self.chunks.iter().map(ChunkCells::heap_bytes).sum::<usize>()
            + self.bits.capacity() * size_of::<RowBits>()
    }

    /// The bytes of cell occupancy counted against [`MAX_OCCUPANCY_BYTES`]: each chunk the
    /// most it may hold, with its bit rows (6,656 bytes while it lists its blocks: a 4 KiB
    /// index, a full list of 256 entries and 1.5 KiB of rows; 17,920 once it stores a slot a
    /// cell).
    pub fn occupancy_bytes(&self) -> u64 {
        self.occupancy_bytes
    }
}

/// The chunk index of the cells: no entries of its own (`()` takes no memory), only the
/// numbering of the chunks.
type Cells = ChunkedVolume<(), 4>;

/// Cells in a chunk.
const CHUNK_CELLS: usize = 4096;

/// The most blocks a chunk lists before it stores a slot a cell (a byte indexes the list,
/// whose entry 0 is "no block").
const MAX_LISTED: usize = 255;

/// The cells of one 16³ chunk: which slot covers each.
#[derive(Clone, Debug)]
enum ChunkCells {
    /// At most [`MAX_LISTED`] blocks meet the chunk: each cell's byte indexes `slots`, whose
    /// entry 0 is 0 (empty) and whose other entries are slot numbers (0: a free entry).
    Listed {
        /// The index into `slots` of each cell, local (z, y, x) order.
        index: Box<[u8; CHUNK_CELLS]>,
        /// Slot numbers; entry 0 is always 0.
        slots: Vec<u32>,
        /// How many entries of `slots` past the first are in use.
        used: u16,
    },
    /// The slot number of each cell, local (z, y, x) order.
    Slots(Box<[u32; CHUNK_CELLS]>),
}

impl ChunkCells {
    /// The most bytes a listing chunk holds, with its bit rows: its index, a full list, its
    /// rows.
    const BOUND_BYTES: u64 = (CHUNK_CELLS + (MAX_LISTED + 1) * 4 + size_of::<RowBits>()) as u64;
    /// The bytes of a chunk that stores a slot a cell, with its bit rows.
    const SLOTS_BYTES: u64 = (CHUNK_CELLS * 4 + size_of::<RowBits>()) as u64;

    /// An empty chunk.
    fn new() -> Self {
        let index = vec![0u8; CHUNK_CELLS].into_boxed_slice().try_into().expect("4096 cells");
        Self::Listed { index, slots: vec![0], used: 0 }
    }

    /// The slot number of local cell `i` (0: empty).
    #[inline(always)]
    fn slot(&self, i: usize) -> u32 {
        match self {
            Self::Listed { index, slots, .. } => slots[usize::from(index[i & (CHUNK_CELLS - 1)])],
            Self::Slots(s) => s[i & (CHUNK_CELLS - 1)],
        }
    }

    /// How many bytes more than now the chunk may hold (as [`Self::BOUND_BYTES`] and
    /// [`Self::SLOTS_BYTES`] count them) once `blocks` more blocks meet it.
    fn growth_bytes(&self, blocks: usize) -> u64 {
        match self {
            Self::Listed { used, .. } if usize::from(*used) + blocks > MAX_LISTED => {
                Self::SLOTS_BYTES - Self::BOUND_BYTES
            }
            _ => 0,
        }
    }

    /// The bytes a new chunk that `blocks` blocks meet may hold (as [`Self::growth_bytes`]).
    fn new_bytes(blocks: usize) -> u64 {
        if blocks > MAX_LISTED { Self::SLOTS_BYTES } else { Self::BOUND_BYTES }
    }

    /// Makes room for `blocks` more blocks (a batch's blocks of the chunk): room for them
    /// exactly in the list, or, where the list would overflow, a slot a cell from now on.
    fn reserve(&mut self, blocks: usize) {
        let Self::Listed { slots, used, .. } = self else {
            return;
        };
        if usize::from(*used) + blocks <= MAX_LISTED {
            let free = slots.len() - 1 - usize::from(*used);
            slots.reserve_exact(blocks.saturating_sub(free));
        } else {
            self.store_slots();
        }
    }

    /// From now on, a slot a cell.
    #[cold]
    fn store_slots(&mut self) {
        let Self::Listed { index, slots, .. } = self else {
            return;
        };
        let mut all: Box<[u32; CHUNK_CELLS]> =
            vec![0u32; CHUNK_CELLS].into_boxed_slice().try_into().expect("4096 cells");
        for (s, &k) in all.iter_mut().zip(index.iter()) {
            *s = slots[usize::from(k)];
        }
        *self = Self::Slots(all);
    }

    /// Sets the cells of the local box `l0..=l1` to slot number `slot` (which covers no other
    /// cell of the chunk), or clears them (`slot` 0: all of them one block's, the only cells
    /// of it in the chunk).
    fn fill_box(&mut self, l0: IVec3, l1: IVec3, slot: u32) {
        if slot != 0
            && matches!(self, Self::Listed { used, .. } if usize::from(*used) == MAX_LISTED)
        {
            self.store_slots();
        }
        let k = match self {
            Self::Slots(all) => {
                fill_rows(&mut all[..], l0, l1, slot);
                return;
            }
            Self::Listed { index, slots, used } => {
                if slot == 0 {
                    let k = usize::from(index[local_of(l0)]);
                    if k != 0 {
                        slots[k] = 0;
                        *used -= 1;
                        while slots.len() > 1 && slots.last() == Some(&0) {
                            slots.pop();
                        }
                    }
                    0
                } else if usize::from(*used) + 1 == slots.len() {
                    // No free entry: a new one.
                    slots.push(slot);
                    *used += 1;
                    (slots.len() - 1) as u8
                } else {
                    let k = 1 + slots[1..].iter().position(|&s| s == 0).expect("a free entry");
                    slots[k] = slot;
                    *used += 1;
                    k as u8
                }
            }
        };
        if let Self::Listed { index, .. } = self {
            fill_rows(&mut index[..], l0, l1, k);
        }
    }

    /// Bytes held on the heap.
    fn heap_bytes(&self) -> usize {
        match self {
            Self::Listed { slots, .. } => CHUNK_CELLS + slots.capacity() * size_of::<u32>(),
            Self::Slots(_) => CHUNK_CELLS * size_of::<u32>(),
        }
    }
}

/// The local index of chunk-local cell `l` (local (z, y, x) order).
#[inline(always)]
fn local_of(l: IVec3) -> usize {
    ((l.z * 16 + l.y) * 16 + l.x) as usize
}

/// Sets the entries of the local box `l0..=l1` of a chunk's cells to `v`, a row at a time.
fn fill_rows<T: Copy>(cells: &mut [T], l0: IVec3, l1: IVec3, v: T) {
    for z in l0.z..=l1.z {
        for y in l0.y..=l1.y {
            let row = ((z * 16 + y) * 16) as usize;
            cells[row + l0.x as usize..=row + l1.x as usize].fill(v);
        }
    }
}

/// What [`BlockGrid::insert_many`] checked and will write: each block's cell and bone boxes,
/// grouped by chunk.
struct ManyPlan {
    boxes: Vec<(IVec3, IVec3)>,
    bone_boxes: Vec<(IVec3, IVec3)>,
    cells: ChunkGroups,
    bones: ChunkGroups,
    /// The box of every new block's cells.
    bounds: (IVec3, IVec3),
    /// The bytes the cell chunks grow by (see [`BlockGrid::occupancy_bytes`]).
    grows: u64,
}

/// Boxes grouped by the chunks (of `2^LOG2` a side) they meet, chunks in (z, y, x) order and
/// each chunk's boxes in box order.
struct ChunkGroups {
    /// The chunk box over the volume's index and every box: what the index grows to.
    chunk_box: (IVec3, IVec3),
    /// Box numbers, grouped by chunk.
    members: Vec<u32>,
    /// Each group's chunk and the end of its members.
    ends: Vec<(IVec3, usize)>,
}

/// One chunk's boxes, in box order.
struct ChunkGroup<'a> {
    chunk: IVec3,
    members: &'a [u32],
}

impl ChunkGroups {
    /// The groups, chunk by chunk in (z, y, x) order.
    fn groups(&self) -> impl Iterator<Item = ChunkGroup<'_>> + '_ {
        let mut start = 0;
        self.ends.iter().map(move |&(chunk, end)| {
            let members = &self.members[start..end];
            start = end;
            ChunkGroup { chunk, members }
        })
    }
}

/// Groups `boxes` (inclusive, in entry coordinates) by the chunks of `2^LOG2` entries a side
/// they meet; `None` when the chunk box over them and `index` (the volume's index box) holds
/// more than [`crate::chunked::MAX_INDEX_ENTRIES`] chunks (the volume could not hold them).
fn chunk_groups<const LOG2: u32>(
    boxes: &[(IVec3, IVec3)],
    index: Option<(IVec3, IVec3)>,
) -> Option<ChunkGroups> {
    let (mut lo, mut hi) = index.unwrap_or((boxes[0].0 >> LOG2, boxes[0].1 >> LOG2));
    for &(l, h) in boxes {
        (lo, hi) = (lo.min(l >> LOG2), hi.max(h >> LOG2));
    }
    let d = (hi - lo + IVec3::ONE).as_i64vec3();
    if d.x.saturating_mul(d.y).saturating_mul(d.z) > crate::chunked::MAX_INDEX_ENTRIES as i64 {
        return None;
    }
    let d = d.as_ivec3();
    // One key per box and chunk: the chunk's slot in the box (below 2^24), then the box.
    let mut keys: Vec<u64> = Vec::with_capacity(boxes.len() + boxes.len() / 4);
    for (i, &(l, h)) in boxes.iter().enumerate() {
        let (cl, ch) = ((l >> LOG2) - lo, (h >> LOG2) - lo);
        for z in cl.z..=ch.z {
            for y in cl.y..=ch.y {
                for x in cl.x..=ch.x {
                    let slot = ((z * d.y + y) * d.x + x) as u64;
                    keys.push(slot << 32 | i as u64);
                }
            }
        }
    }
    keys.sort_unstable();
    let mut ends: Vec<(IVec3, usize)> = Vec::new();
    for (at, &k) in keys.iter().enumerate() {
        let s = (k >> 32) as i32;
        let chunk = lo + IVec3::new(s % d.x, (s / d.x) % d.y, s / (d.x * d.y));
        match ends.last_mut() {
            Some((c, end)) if *c == chunk => *end = at + 1,
            _ => ends.push((chunk, at + 1)),
        }
    }
    let members = keys.iter().map(|&k| k as u32).collect();
    Some(ChunkGroups { chunk_box: (lo, hi), members, ends })
}

/// The part of the inclusive box `b` inside the chunk (of `2^LOG2` a side) whose first entry
/// is `base`, in chunk-local coordinates.
#[inline]
fn local_box<const LOG2: u32>(b: (IVec3, IVec3), base: IVec3) -> (IVec3, IVec3) {
    let top = IVec3::splat((1 << LOG2) - 1);
    ((b.0 - base).max(IVec3::ZERO), (b.1 - base).min(top))
}

/// Bits `a..=b` of a row word.
#[inline]
fn row_mask(a: i32, b: i32) -> u16 {
    ((((1u32 << (b - a + 1)) - 1) << a) & 0xffff) as u16
}

/// Calls `f` with the local index of every bone of the chunk-local box `l0..=l1`.
#[inline]
fn for_each_local(l0: IVec3, l1: IVec3, mut f: impl FnMut(usize)) {
    for z in l0.z..=l1.z {
        for y in l0.y..=l1.y {
            for x in l0.x..=l1.x {
                f(((z * 8 + y) * 8 + x) as usize);
            }
        }
    }
}

/// The occupancy of one 16³ chunk of cells as bit rows: `0[a][r]` holds, in bit `i`, cell
/// `i` along axis `a` of row `r` (the other two local coordinates, the slower one first).
#[derive(Clone, Copy, Debug)]
struct RowBits([[u16; 256]; 3]);

static NO_BITS: RowBits = RowBits([[0; 256]; 3]);

impl RowBits {
    /// Row and bit of local cell `l` in the rows along `A`.
    #[inline(always)]
    fn row<const A: usize>(l: IVec3) -> (usize, i32) {
        match A {
            0 => ((l.z * 16 + l.y) as usize, l.x),
            1 => ((l.z * 16 + l.x) as usize, l.y),
            _ => ((l.y * 16 + l.x) as usize, l.z),
        }
    }

    /// Sets (`on`) or clears the bits of the local box `l0..=l1` along every axis.
    fn fill_box(&mut self, l0: IVec3, l1: IVec3, on: bool) {
        let (mx, my, mz) = (row_mask(l0.x, l1.x), row_mask(l0.y, l1.y), row_mask(l0.z, l1.z));
        let put = |w: &mut u16, m: u16| *w = if on { *w | m } else { *w & !m };
        let bits = &mut self.0;
        for z in l0.z..=l1.z {
            for y in l0.y..=l1.y {
                put(&mut bits[0][(z * 16 + y) as usize], mx);
            }
            for x in l0.x..=l1.x {
                put(&mut bits[1][(z * 16 + x) as usize], my);
            }
        }
        for y in l0.y..=l1.y {
            for x in l0.x..=l1.x {
                put(&mut bits[2][(y * 16 + x) as usize], mz);
            }
        }
    }
}

/// Whether the `len` cells from `start` along `A` are all occupied, `bits` giving each
/// chunk's rows.
#[inline(always)]
fn run_of_bits<'a, const A: usize>(
    start: IVec3,
    len: i32,
    bits: impl Fn(IVec3) -> &'a RowBits,
) -> bool {
    let mut c = start;
    let mut left = len;
    while left > 0 {
        let (r, at) = RowBits::row::<A>(Cells::local_coords(c));
        let take = left.min(16 - at);
        let want = ((1u32 << take) - 1) << at;
        if u32::from(bits(Cells::chunk_of(c)).0[A][r]) & want != want {
            return false;
        }
        left -= take;
        c[A] += take;
    }
    true
}

/// The occupancy of a few chunks around one block, made by [`BlockGrid::neighbourhood`].
pub struct Neighbourhood<'a> {
    grid: &'a BlockGrid,
    base: IVec3,
    bits: [&'a RowBits; 8],
}

impl Neighbourhood<'_> {
    /// Same as [`BlockGrid::run_occupied`], along the constant axis `A`.
    #[inline(always)]
    pub fn run_occupied<const A: usize>(&self, start: IVec3, len: i32) -> bool {
        run_of_bits::<A>(start, len, |chunk| {
            let o = chunk - self.base;
            if (o.x | o.y | o.z) as u32 > 1 {
                // Outside the prepared chunks (never, for the corner tests).
                return self.grid.chunk_bits(chunk);
            }
            self.bits[(o.x + 2 * o.y + 4 * o.z) as usize]
        })
    }

    /// The runs of `len` cells along the constant axis `A` that start at coordinate `start`
    /// on that axis: they all split into the same one or two chunk pieces, worked out once
    /// here, so that each [`RunsAlong::occupied`] is one or two word tests.
    #[inline(always)]
    pub fn runs_along<const A: usize>(&self, start: i32, len: i32) -> RunsAlong<'_, A> {
        debug_assert!((1..=16).contains(&len), "a run of {len} cells");
        let at = start & 15;
        let take = len.min(16 - at);
        let want = [((1u32 << take) - 1) << at, (1u32 << (len - take)) - 1];
        let o = (start >> 4) - self.base[A];
        debug_assert!((0..=1).contains(&o) && (take == len || o == 0), "run leaves the view");
        RunsAlong { around: self, want, step: (o as usize) << A }
    }
}

/// Runs along axis `A` of one length from one start, in a [`Neighbourhood`] (see
/// [`Neighbourhood::runs_along`]).
pub struct RunsAlong<'a, const A: usize> {
    around: &'a Neighbourhood<'a>,
    /// The bits each of the (up to) two chunk pieces must have set.
    want: [u32; 2],
    /// Offset of the first piece's chunk along `A` in the view's chunk numbering.
    step: usize,
}

/// A cell coordinate along one axis, split the way a [`Neighbourhood`] addresses its cells:
/// which of the view's two chunks along that axis holds it, and where in that chunk (see
/// [`Neighbourhood::coord_along`]). Worked out once per coordinate, used by many runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct NeighbourhoodCoord {
    /// The chunk step along the axis (0 or 1), at the axis' bit of the view's chunk number.
    chunk: u8,
    /// The coordinate within its chunk.
    local: u8,
}

impl Neighbourhood<'_> {
    /// Cell coordinate `c` along `axis`, which must lie in the view (outside it, runs that use
    /// the result test unspecified cells; debug builds panic).
    #[inline(always)]
    pub fn coord_along(&self, axis: usize, c: i32) -> NeighbourhoodCoord {
        let o = (c >> 4) - self.base[axis];
        debug_assert!((0..=1).contains(&o), "cell {c} outside the view along {axis}");
        NeighbourhoodCoord { chunk: ((o & 1) << axis) as u8, local: (c & 15) as u8 }
    }
}

impl<const A: usize> RunsAlong<'_, A> {
    /// [`Self::occupied`] for cell coordinates already worked out by
    /// [`Neighbourhood::coord_along`] (`p` along the first other axis, `q` the second).
    #[inline(always)]
    pub fn occupied_at(&self, p: NeighbourhoodCoord, q: NeighbourhoodCoord) -> bool {
        let chunk = (self.step | usize::from(p.chunk) | usize::from(q.chunk)) & 7;
        // Rows along A are numbered (slower other axis · 16 + faster one): q is the slower.
        let r = usize::from(q.local) * 16 + usize::from(p.local);
        let bits = &self.around.bits;
        let first = u32::from(bits[chunk].0[A][r]);
        let second = u32::from(bits[chunk | (1 << A)].0[A][r]);
        first & self.want[0] == self.want[0] && second & self.want[1] == self.want[1]
    }

    /// Whether the run through the cells with coordinate `cp` on the first other axis and
    /// `cq` on the second (axis order) is all occupied. Both must lie in the view: outside it
    /// the answer is unspecified (debug builds panic).
    #[inline(always)]
    pub fn occupied(&self, cp: i32, cq: i32) -> bool {
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        self.occupied_at(self.around.coord_along(p, cp), self.around.coord_along(q, cq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_cell_bounds_restores_a_box_larger_than_the_blocks_and_never_smaller() {
        let mut g = BlockGrid::new();
        let b = Block { min: IVec3::new(4, 0, 0), size: BlockSize::One, kind: BlockKindId(0) };
        g.insert(Entity::from_raw_u32(1).unwrap(), b).unwrap();
        g.set_cell_bounds(Some((IVec3::new(-8, 0, 0), IVec3::new(20, 3, 3))));
        assert_eq!(g.cell_bounds(), Some((IVec3::new(-8, 0, 0), IVec3::new(20, 3, 3))));
        // A box that misses the block's cells is widened to hold them.
        g.set_cell_bounds(Some((IVec3::ZERO, IVec3::ONE)));
        assert_eq!(g.cell_bounds(), Some((IVec3::new(-8, 0, 0), IVec3::new(20, 3, 3))));
    }
    use crate::block::BlockKindId;

    fn block(min: IVec3, size: BlockSize) -> Block {
        Block { min, size, kind: BlockKindId(0) }
    }

    #[test]
    fn runs_in_a_neighbourhood_answer_as_the_grid_does() {
        // A scattered grid of mixed sizes around chunk corners (negative ones too); every run
        // a block's corner test can ask, along each axis, both ways.
        let mut g = BlockGrid::new();
        let mut n = 7u32;
        let mut id = 1;
        for z in -20..20 {
            for y in -20..20 {
                for x in -20..20 {
                    n = n.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    if n >> 29 < 7 {
                        let e = Entity::from_raw_u32(id).unwrap();
                        id += 1;
                        let _ = g.insert(e, block(IVec3::new(x, y, z), BlockSize::Quarter));
                    }
                }
            }
        }
        for (i, min) in [IVec3::new(-17, -1, 14), IVec3::new(6, -12, -3), IVec3::splat(-8)]
            .into_iter()
            .enumerate()
        {
            for size in [BlockSize::Quarter, BlockSize::Half, BlockSize::One, BlockSize::TwoAndHalf]
            {
                let len = size.cells();
                let min = min + IVec3::splat(i as i32);
                let nb = g.neighbourhood(min - IVec3::ONE, min + IVec3::splat(len));
                let around = |a: usize| [min[a] - 1, min[a], min[a] + len - 1, min[a] + len];
                fn check<const A: usize>(
                    g: &BlockGrid,
                    nb: &Neighbourhood<'_>,
                    min: IVec3,
                    len: i32,
                    around: &dyn Fn(usize) -> [i32; 4],
                ) {
                    let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
                    let runs = nb.runs_along::<A>(min[A], len);
                    for cp in around(p) {
                        for cq in around(q) {
                            let mut start = min;
                            start[p] = cp;
                            start[q] = cq;
                            let want = g.run_occupied(start, A, len);
                            assert_eq!(runs.occupied(cp, cq), want, "along {A} from {start}");
                            let at = runs.occupied_at(nb.coord_along(p, cp), nb.coord_along(q, cq));
                            assert_eq!(at, want, "along {A} from {start}");
                        }
                    }
                }
                check::<0>(&g, &nb, min, len, &around);
                check::<1>(&g, &nb, min, len, &around);
                check::<2>(&g, &nb, min, len, &around);
            }
        }
    }

    /// Everything a reader of the grid can see, over the cells `lo..=hi` and their bones.
    fn observed(g: &BlockGrid, lo: IVec3, hi: IVec3) -> Vec<String> {
        let mut out = vec![format!(
            "len {} generation {} bounds {:?} soft {}",
            g.len(),
            g.generation(),
            g.cell_bounds(),
            g.has_soft_blocks()
        )];
        out.push(format!("{:?}", g.blocks().collect::<Vec<_>>()));
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let c = IVec3::new(x, y, z);
                    let runs: Vec<bool> = (0..3).map(|a| g.run_occupied(c, a, 3)).collect();
                    out.push(format!(
                        "{c} {:?} {runs:?} {}",
                        g.block_at(c),
                        g.has_cell_chunk(c >> 4)
                    ));
                }
            }
        }
        for z in (lo.z >> 2)..=(hi.z >> 2) + 1 {
            for y in (lo.y >> 2)..=(hi.y >> 2) + 1 {
                for x in (lo.x >> 2)..=(hi.x >> 2) + 1 {
                    let b = IVec3::new(x, y, z);
                    out.push(format!("{b} {} {}", g.bone_owners(b), g.bone_multiplier(b)));
                }
            }
        }
        out
    }

    fn kinded(min: IVec3, size: BlockSize, kind: u16) -> Block {
        Block { min, size, kind: BlockKindId(kind) }
    }

    fn ent(i: u32) -> Entity {
        Entity::from_raw_u32(i).unwrap()
    }

    #[test]
    fn insert_many_fills_cells_owners_and_multipliers_as_written_out() {
        let mut g = BlockGrid::new();
        g.set_kind_multipliers(&[1.0, 0.5]);
        // Two 1 m blocks side by side along x, the second soft, and a quarter block across
        // the chunk boundary at x = 16 (given out of order: order costs nothing).
        let a = kinded(IVec3::ZERO, BlockSize::One, 0);
        let b = kinded(IVec3::new(4, 0, 0), BlockSize::One, 1);
        let q = kinded(IVec3::new(16, 0, 0), BlockSize::Quarter, 0);
        g.insert_many(&[(ent(3), q), (ent(1), a), (ent(2), b)]).unwrap();
        assert_eq!(g.len(), 3);
        assert_eq!(g.generation(), 3, "one bump per block, as one by one");
        assert_eq!(g.cell_bounds(), Some((IVec3::ZERO, IVec3::new(16, 3, 3))));
        assert_eq!(g.block_at(IVec3::new(3, 3, 3)), Some((ent(1), a)));
        assert_eq!(g.block_at(IVec3::new(4, 0, 0)), Some((ent(2), b)));
        assert_eq!(g.block_at(IVec3::new(7, 3, 3)), Some((ent(2), b)));
        assert_eq!(g.block_at(IVec3::new(8, 0, 0)), None);
        assert_eq!(g.block_at(IVec3::new(16, 0, 0)), Some((ent(3), q)));
        assert_eq!(g.block_at(IVec3::new(16, 1, 0)), None);
        assert!(g.run_occupied(IVec3::ZERO, 0, 8));
        assert!(!g.run_occupied(IVec3::ZERO, 0, 9));
        assert!(g.run_occupied(IVec3::new(5, 0, 0), 1, 4));
        assert!(g.run_occupied(IVec3::new(6, 3, 0), 2, 4));
        assert!(!g.run_occupied(IVec3::new(6, 3, 0), 2, 5));
        // Bones: block a owns bones 0..=1 along x, b owns 1..=2, q owns 4..=4 (cells 16..=19
        // widened: (16 + 1 + 3) >> 2 = 5, so 4..=5).
        assert_eq!(g.bone_owners(IVec3::new(0, 0, 0)), 1);
        assert_eq!(g.bone_owners(IVec3::new(1, 1, 1)), 2);
        assert_eq!(g.bone_owners(IVec3::new(2, 0, 0)), 1);
        assert_eq!(g.bone_owners(IVec3::new(3, 0, 0)), 0);
        assert_eq!(g.bone_owners(IVec3::new(4, 0, 0)), 1);
        assert_eq!(g.bone_owners(IVec3::new(5, 1, 1)), 1);
        assert_eq!(g.bone_owners(IVec3::new(5, 2, 0)), 0);
        assert_eq!(g.bone_multiplier(IVec3::new(0, 0, 0)), 1.0);
        assert_eq!(g.bone_multiplier(IVec3::new(1, 0, 0)), 0.5);
        assert_eq!(g.bone_multiplier(IVec3::new(2, 1, 1)), 0.5);
        assert_eq!(g.bone_multiplier(IVec3::new(3, 0, 0)), 1.0);
        assert!(g.has_soft_blocks());
        // Slots in the order given: q, a, b.
        let order: Vec<Entity> = g.blocks().map(|(e, _)| e).collect();
        assert_eq!(order, vec![ent(3), ent(1), ent(2)]);
    }

    #[test]
    fn insert_many_equals_inserting_one_by_one_into_a_used_grid() {
        // A grid with blocks and freed slots; then a scattered batch of every size, negative
        // coordinates and chunk corners included, soft kinds among them.
        let mut first = BlockGrid::new();
        first.set_kind_multipliers(&[1.0, 0.25, 0.75]);
        let old = [
            kinded(IVec3::new(-4, -4, -4), BlockSize::One, 1),
            kinded(IVec3::new(30, 0, 0), BlockSize::TwoAndHalf, 0),
            kinded(IVec3::new(0, 12, 0), BlockSize::Half, 2),
        ];
        for (i, &b) in old.iter().enumerate() {
            first.insert(ent(100 + i as u32), b).unwrap();
        }
        first.remove(old[1].min).unwrap();
        first.remove(old[0].min).unwrap();
        let mut batch = Vec::new();
        let mut n = 11u32;
        let mut probe = first.clone();
        for z in -3..4 {
            for y in -3..4 {
                for x in -3..5 {
                    n = n.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    let size = BlockSize::ALL[(n >> 28) as usize % 4];
                    let b = kinded(
                        IVec3::new(x, y, z) * 6 + IVec3::splat(-5),
                        size,
                        (n >> 20) as u16 % 3,
                    );
                    // Keep the blocks that fit (checked on a probe, one by one).
                    if probe.insert(ent(batch.len() as u32 + 1), b).is_ok() {
                        batch.push((ent(batch.len() as u32 + 1), b));
                    }
                }
            }
        }
        assert!(batch.len() > 100, "{} blocks", batch.len());
        let mut one_by_one = first.clone();
        for &(e, b) in &batch {
            one_by_one.insert(e, b).unwrap();
        }
        let mut bulk = first;
        bulk.insert_many(&batch).unwrap();
        let (lo, hi) = (IVec3::splat(-26), IVec3::splat(28));
        assert_eq!(observed(&bulk, lo, hi), observed(&one_by_one, lo, hi));
        // The same again after a removal that recomputes multipliers.
        let gone = batch[batch.len() / 2].1.min;
        assert!(bulk.remove(gone).is_some() && one_by_one.remove(gone).is_some());
        assert_eq!(observed(&bulk, lo, hi), observed(&one_by_one, lo, hi));
    }

    #[test]
    fn insert_many_refuses_the_first_overlapping_block_and_changes_nothing() {
        let mut g = BlockGrid::new();
        g.insert(ent(1), block(IVec3::ZERO, BlockSize::One)).unwrap();
        let before = observed(&g, IVec3::splat(-2), IVec3::splat(40));
        // Block 1 overlaps block 0 of the batch (not the grid); block 2 overlaps the grid.
        let batch = [
            (ent(2), block(IVec3::new(32, 32, 32), BlockSize::One)),
            (ent(3), block(IVec3::new(34, 34, 34), BlockSize::Quarter)),
            (ent(4), block(IVec3::new(3, 3, 3), BlockSize::Quarter)),
        ];
        let (i, err) = g.insert_many(&batch).unwrap_err();
        assert_eq!(i, 1);
        assert!(
            matches!(err, PlaceError::Overlap { other_min, .. } if other_min == IVec3::splat(32)),
            "{err}"
        );
        assert_eq!(observed(&g, IVec3::splat(-2), IVec3::splat(40)), before);
        assert!(!g.has_cell_chunk(IVec3::splat(2)), "no chunk allocated for the refused batch");
        let (i, err) = g.insert_many(&batch[2..]).unwrap_err();
        assert_eq!(i, 0);
        assert!(matches!(err, PlaceError::Overlap { other_min, .. } if other_min == IVec3::ZERO));
        // Too far apart for the chunk index: refused as one by one refuses it.
        let far = [
            (ent(5), block(IVec3::new(64, 0, 0), BlockSize::One)),
            (ent(6), block(IVec3::splat(i32::MAX / 2), BlockSize::One)),
        ];
        let (i, err) = g.insert_many(&far).unwrap_err();
        assert_eq!(i, 1);
        assert!(matches!(err, PlaceError::TooLarge(_)), "{err}");
        assert_eq!(observed(&g, IVec3::splat(-2), IVec3::splat(40)), before);
        // An empty batch is no change at all.
        g.insert_many(&[]).unwrap();
        assert_eq!(g.generation(), 1);
    }

    /// A dense model of the occupancy over the cells `MODEL_LO..MODEL_LO + MODEL_DIM` on each
    /// axis: the block index of each cell, as the grid once stored a slot a cell.
    struct Model {
        cells: Vec<Option<usize>>,
        blocks: Vec<Option<(Entity, Block)>>,
    }

    const MODEL_LO: i32 = -12;
    const MODEL_DIM: i32 = 40;

    impl Model {
        fn at(c: IVec3) -> usize {
            let r = c - IVec3::splat(MODEL_LO);
            ((r.z * MODEL_DIM + r.y) * MODEL_DIM + r.x) as usize
        }
        fn cells_of(b: &Block) -> impl Iterator<Item = IVec3> + '_ {
            let n = b.size.cells();
            (0..n * n * n).map(move |i| b.min + IVec3::new(i % n, (i / n) % n, i / (n * n)))
        }
        fn block_at(&self, c: IVec3) -> Option<(Entity, Block)> {
            self.cells[Self::at(c)].and_then(|k| self.blocks[k])
        }
        /// One by one, as [`BlockGrid::insert`]: the first block in the way, or the cells set.
        fn insert(&mut self, e: Entity, b: Block) -> Result<(), IVec3> {
            if let Some(other) = Self::cells_of(&b).find_map(|c| self.block_at(c)) {
                return Err(other.1.min);
            }
            let k = self.blocks.len();
            self.blocks.push(Some((e, b)));
            for c in Self::cells_of(&b) {
                self.cells[Self::at(c)] = Some(k);
            }
            Ok(())
        }
        fn remove(&mut self, min: IVec3) -> Option<(Entity, Block)> {
            let k = self.cells[Self::at(min)]?;
            let (e, b) = self.blocks[k].filter(|(_, b)| b.min == min)?;
            for c in Self::cells_of(&b) {
                self.cells[Self::at(c)] = None;
            }
            self.blocks[k] = None;
            Some((e, b))
        }
    }

    #[derive(Clone, Debug)]
    enum Op {
        Insert(IVec3, BlockSize),
        InsertMany(Vec<(IVec3, BlockSize)>),
        /// Removes the block covering the cell, from its minimum cell.
        Remove(IVec3),
        /// Tries to remove at a cell (which may not be a block's minimum).
        RemoveAt(IVec3),
        /// Quarter blocks at these cells of chunk (0, 0, 0), one batch, less those cells
        /// already occupied: more than 255 make the chunk store a slot a cell.
        Pack(Vec<IVec3>),
    }

    fn arb_block() -> impl proptest::strategy::Strategy<Value = (IVec3, BlockSize)> {
        use proptest::prelude::*;
        (0usize..4, 0..MODEL_DIM, 0..MODEL_DIM, 0..MODEL_DIM).prop_map(|(s, x, y, z)| {
            let size = BlockSize::ALL[s];
            let top = MODEL_DIM - size.cells();
            (IVec3::new(x.min(top), y.min(top), z.min(top)) + IVec3::splat(MODEL_LO), size)
        })
    }

    fn arb_op() -> impl proptest::strategy::Strategy<Value = Op> {
        use proptest::prelude::*;
        let cell = (0..MODEL_DIM, 0..MODEL_DIM, 0..MODEL_DIM)
            .prop_map(|(x, y, z)| IVec3::new(x, y, z) + IVec3::splat(MODEL_LO));
        // Many quarter blocks in one 16³ chunk (cells 0..16), each cell once.
        let packed = proptest::sample::subsequence((0..4096).collect::<Vec<i32>>(), 150..400)
            .prop_map(|v| {
                v.into_iter().map(|i| IVec3::new(i % 16, (i / 16) % 16, i / 256)).collect()
            });
        prop_oneof![
            4 => arb_block().prop_map(|(m, s)| Op::Insert(m, s)),
            2 => proptest::collection::vec(arb_block(), 1..40).prop_map(Op::InsertMany),
            1 => packed.prop_map(Op::Pack),
            3 => cell.clone().prop_map(Op::Remove),
            1 => cell.prop_map(Op::RemoveAt),
        ]
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

        /// Whatever the blocks and however they came and went, every cell reads as a slot a
        /// cell reads: `block_at`, `is_occupied`, the bit rows (runs of one cell), `len`.
        #[test]
        fn cells_read_as_a_dense_model_of_them_does(ops in proptest::collection::vec(arb_op(), 1..24)) {
            let mut g = BlockGrid::new();
            let mut m = Model {
                cells: vec![None; (MODEL_DIM * MODEL_DIM * MODEL_DIM) as usize],
                blocks: Vec::new(),
            };
            let mut next = 1u32;
            let mut fresh = || { next += 1; ent(next) };
            for op in ops {
                match op {
                    Op::Insert(min, size) => {
                        let (e, b) = (fresh(), block(min, size));
                        let got = g.insert(e, b).map_err(|err| match err {
                            PlaceError::Overlap { other_min, .. } => other_min,
                            other => panic!("{other}"),
                        });
                        proptest::prop_assert_eq!(got, m.insert(e, b));
                    }
                    Op::InsertMany(list) => {
                        let batch: Vec<(Entity, Block)> =
                            list.into_iter().map(|(min, size)| (fresh(), block(min, size))).collect();
                        // The model one by one, undone unless all went in.
                        let saved = (m.cells.clone(), m.blocks.clone());
                        let want = batch.iter().enumerate().find_map(|(i, &(e, b))| {
                            m.insert(e, b).err().map(|other| (i, other))
                        });
                        if want.is_some() {
                            (m.cells, m.blocks) = saved;
                        }
                        let got = g.insert_many(&batch).err().map(|(i, err)| match err {
                            PlaceError::Overlap { other_min, .. } => (i, other_min),
                            other => panic!("{other}"),
                        });
                        proptest::prop_assert_eq!(got, want);
                    }
                    Op::Remove(c) => {
                        if let Some((_, b)) = m.block_at(c) {
                            proptest::prop_assert_eq!(g.remove(b.min), m.remove(b.min));
                        }
                    }
                    Op::RemoveAt(c) => {
                        proptest::prop_assert_eq!(g.remove(c), m.remove(c));
                    }
                    Op::Pack(cells) => {
                        let batch: Vec<(Entity, Block)> = cells
                            .into_iter()
                            .filter(|&c| m.block_at(c).is_none())
                            .map(|c| (fresh(), block(c, BlockSize::Quarter)))
                            .collect();
                        for &(e, b) in &batch {
                            m.insert(e, b).unwrap();
                        }
                        proptest::prop_assert_eq!(g.insert_many(&batch), Ok(()));
                    }
                }
                let live = m.blocks.iter().flatten().count();
                proptest::prop_assert_eq!(g.len(), live);
                for z in 0..MODEL_DIM {
                    for y in 0..MODEL_DIM {
                        for x in 0..MODEL_DIM {
                            let c = IVec3::new(x, y, z) + IVec3::splat(MODEL_LO);
                            let want = m.block_at(c);
                            proptest::prop_assert_eq!(g.block_at(c), want, "cell {}", c);
                            proptest::prop_assert_eq!(g.is_occupied(c), want.is_some());
                            for a in 0..3 {
                                proptest::prop_assert_eq!(g.run_occupied(c, a, 1), want.is_some());
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_chunk_lists_its_blocks_until_more_than_255_meet_it_then_stores_a_slot_a_cell() {
        // 255 quarter blocks along the first rows of chunk (0, 0, 0) (x = i % 16, y = i / 16):
        // it lists them; the 256th makes it store a slot a cell, every answer the same.
        let mut g = BlockGrid::new();
        let at = |i: i32| IVec3::new(i % 16, i / 16, 0);
        for i in 0..255 {
            g.insert(ent(i as u32 + 1), block(at(i), BlockSize::Quarter)).unwrap();
        }
        assert!(matches!(g.chunks[0], ChunkCells::Listed { used: 255, .. }));
        // 6,656 bytes counted: 4,096 + 256 · 4 + 1,536.
        assert_eq!(g.occupancy_bytes(), 6_656);
        g.insert(ent(256), block(at(255), BlockSize::Quarter)).unwrap();
        assert!(matches!(g.chunks[0], ChunkCells::Slots(_)));
        // 17,920 bytes: 4,096 · 4 + 1,536.
        assert_eq!(g.occupancy_bytes(), 17_920);
        for i in 0..256 {
            assert_eq!(
                g.block_at(at(i)),
                Some((ent(i as u32 + 1), block(at(i), BlockSize::Quarter)))
            );
        }
        assert_eq!(g.block_at(IVec3::new(0, 0, 1)), None);
        // Removing and placing again reuses what the chunk holds.
        assert!(g.remove(at(7)).is_some());
        assert_eq!(g.block_at(at(7)), None);
        assert!(!g.run_occupied(at(7), 0, 1));
        g.insert(ent(999), block(at(7), BlockSize::Quarter)).unwrap();
        assert_eq!(g.block_at(at(7)).map(|(e, _)| e), Some(ent(999)));
        assert_eq!(g.occupancy_bytes(), 17_920);
    }

    #[test]
    fn a_listing_chunk_frees_the_entries_of_blocks_that_leave() {
        // 300 times: place a 1 m block at the chunk's corner and remove it; the list never
        // holds more than one entry, so the chunk keeps listing.
        let mut g = BlockGrid::new();
        g.insert(ent(1), block(IVec3::new(8, 8, 8), BlockSize::TwoAndHalf)).unwrap();
        for i in 0..300 {
            g.insert(ent(i + 2), block(IVec3::ZERO, BlockSize::One)).unwrap();
            assert!(g.remove(IVec3::ZERO).is_some());
        }
        assert!(
            matches!(&g.chunks[0], ChunkCells::Listed { used: 1, slots, .. } if slots.len() == 2)
        );
        assert_eq!(g.block_at(IVec3::splat(8)).map(|(e, _)| e), Some(ent(1)));
        assert_eq!(g.block_at(IVec3::ZERO), None);
    }

    #[test]
    fn the_grid_refuses_a_block_past_its_occupancy_bytes_and_changes_nothing() {
        // A grid counted as one chunk short of the limit (as 80,658 chunks would be: the
        // count is what is checked, so no test needs 512 MiB): one new chunk fits, the next
        // is refused, one by one and in a batch; blocks in chunks it has still go in.
        let mut g = BlockGrid::new();
        g.occupancy_bytes = MAX_OCCUPANCY_BYTES - 2 * 6_656;
        g.insert(ent(1), block(IVec3::ZERO, BlockSize::Quarter)).unwrap();
        assert_eq!(g.occupancy_bytes(), MAX_OCCUPANCY_BYTES - 6_656);
        g.insert(ent(2), block(IVec3::new(16, 0, 0), BlockSize::Quarter)).unwrap();
        assert_eq!(g.occupancy_bytes(), MAX_OCCUPANCY_BYTES);
        let (generation, far) = (g.generation(), IVec3::new(32, 0, 0));
        let err = g.insert(ent(3), block(far, BlockSize::Quarter)).unwrap_err();
        assert!(matches!(err, PlaceError::OccupancyFull { min, .. } if min == far), "{err}");
        assert_eq!(
            err.to_string(),
            "block of 0.25 m at [32, 0, 0] would take the grid's cell occupancy past 536870912 \
             bytes (512 MiB)"
        );
        assert_eq!(g.generation(), generation);
        assert!(!g.has_cell_chunk(IVec3::new(2, 0, 0)), "no chunk allocated for the refused block");
        let batch = [
            (ent(4), block(IVec3::ONE, BlockSize::Quarter)),
            (ent(5), block(far, BlockSize::Quarter)),
        ];
        let (i, err) = g.insert_many(&batch).unwrap_err();
        assert!(i == 1 && matches!(err, PlaceError::OccupancyFull { .. }), "{err}");
        assert_eq!(g.block_at(IVec3::ONE), None, "all or nothing");
        g.insert_many(&batch[..1]).unwrap();
        // A 256th block in a listing chunk would make it store a slot a cell: refused too.
        g.occupancy_bytes = MAX_OCCUPANCY_BYTES - 100;
        let mut n = 10;
        for i in 2..255 {
            n += 1;
            g.insert(ent(n), block(IVec3::new(i % 16, i / 16, 3), BlockSize::Quarter)).unwrap();
        }
        assert!(matches!(g.chunks[0], ChunkCells::Listed { used: 255, .. }));
        let err = g.insert(ent(999), block(IVec3::new(0, 0, 2), BlockSize::Quarter)).unwrap_err();
        assert!(matches!(err, PlaceError::OccupancyFull { .. }), "{err}");
    }

    #[test]
    fn overlapping_placement_is_an_error_not_an_overwrite() {
        let mut g = BlockGrid::new();
        let e = Entity::from_raw_u32(1).unwrap();
        g.insert(e, block(IVec3::ZERO, BlockSize::TwoAndHalf)).unwrap();
        let err = g.insert(e, block(IVec3::new(9, 9, 9), BlockSize::Quarter)).unwrap_err();
        assert!(matches!(err, PlaceError::Overlap { other_min, .. } if other_min == IVec3::ZERO));
        assert_eq!(g.len(), 1);
        assert!(!g.is_occupied(IVec3::new(10, 9, 9)));
        assert!(g.insert(e, block(IVec3::new(10, 9, 9), BlockSize::Quarter)).is_ok());
    }

    #[test]
    fn lookup_covers_every_cell_and_remove_clears_them() {
        let mut g = BlockGrid::new();
        let e = Entity::from_raw_u32(7).unwrap();
        let b = block(IVec3::new(-3, -1, 2), BlockSize::One);
        g.insert(e, b).unwrap();
        for z in 0..4 {
            for y in 0..4 {
                for x in 0..4 {
                    assert_eq!(g.block_at(b.min + IVec3::new(x, y, z)), Some((e, b)));
                }
            }
        }
        assert!(g.block_at(IVec3::new(1, -1, 2)).is_none());
        // The bones of its widened box count it as an owner.
        let (blo, bhi) = crate::bones::bone_range_of_block(&b);
        assert_eq!(g.bone_owners(blo), 1);
        assert_eq!(g.bone_owners(bhi), 1);
        assert_eq!(g.bone_owners(bhi + IVec3::X), 0);
        let before = g.generation();
        assert_eq!(g.remove(b.min), Some((e, b)));
        assert_ne!(g.generation(), before, "a removal is a change");
        assert!(!g.is_occupied(b.min));
        assert!(g.is_empty());
        assert_eq!(g.bone_owners(blo), 0);
    }
}
