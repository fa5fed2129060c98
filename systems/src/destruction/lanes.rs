//! A destruction's write-back sums, eight lanes at a time: the kept pattern's row plus the
//! random pass's draws for the block's own bones in it (spec §4).

use super::templates::PatternScratch;
use crate::rng::{AcceptedDraws, directions8};
use dentlab_components::prelude::*;
use glam::IVec3;
use wide::{CmpGe, CmpLe, f32x8};

/// The sums a destruction adds to its bones, row by row: its pattern (a kept template) plus
/// the random pass (spec §4), whose draws are taken in (z, y, x) order over the block's own
/// bones.
pub(super) struct PatternSums<'a> {
    pattern: &'a DeltaSnapshot,
    /// Lane of the box's first bone in its rows.
    off: usize,
    draws: &'a AcceptedDraws,
    /// Bit `r` set where row `r` of the box holds some of the block's own bones (none when
    /// there is no random pass). The block's rows are taken in row order, so a row's draws
    /// follow those of the block's rows before it.
    block_rows: u64,
    /// The block's own bones along x.
    block_len: isize,
    /// Lanes of the block's own bones in every row: `block_lanes.0 ..= block_lanes.1`.
    block_lanes: (f32x8, f32x8),
    /// The same lanes as indices.
    block_lane_range: (usize, usize),
    u_lo: f32x8,
    u_span: f32x8,
    amount: f32x8,
}

impl<'a> PatternSums<'a> {
    /// The sums of the last pattern in `scratch` and, when `random`, its random pass.
    pub(super) fn new(
        scratch: &'a PatternScratch,
        rd: &RandomDeformationConfiguration,
        amount: f32,
        random: bool,
    ) -> Self {
        let (lo, hi) = scratch.bounds;
        let (block_lo, block_hi) = scratch.block_bones;
        let x0 = lo.x & !7;
        let dims = hi - lo + IVec3::ONE;
        let block_dims = block_hi - block_lo + IVec3::ONE;
        let mut block_rows = 0u64;
        if random {
            // At most DELTA_MAX_DIM² = 49 rows.
            let run = (1u64 << block_dims.y) - 1;
            for z in block_lo.z..=block_hi.z {
                block_rows |= run << ((z - lo.z) * dims.y + block_lo.y - lo.y);
            }
        }
        let block_lane_range = ((block_lo.x - x0) as usize, (block_hi.x - x0) as usize);
        PatternSums {
            pattern: scratch.current_sums(),
            off: (lo.x - x0) as usize,
            draws: &scratch.draws,
            block_rows,
            block_len: block_dims.x as isize,
            block_lanes: (
                f32x8::splat(block_lane_range.0 as f32),
                f32x8::splat(block_lane_range.1 as f32),
            ),
            block_lane_range,
            u_lo: f32x8::splat(rd.min_intensity),
            u_span: f32x8::splat(rd.max_intensity - rd.min_intensity),
            amount: f32x8::splat(amount),
        }
    }
}

impl RowSums for PatternSums<'_> {
    #[inline(always)]
    fn half_row_sums(&mut self, at: RowHalf) -> Sums8 {
        let pattern = self.pattern.half_row_sums(at, self.off);
        let (r, half) = (at.row & 63, at.half);
        let (first_lane, last_lane) = self.block_lane_range;
        if self.block_rows >> r & 1 == 0 || last_lane < 8 * half || first_lane >= 8 * half + 8 {
            return pattern;
        }
        // The block's rows before this one, each `block_len` draws; lane 0 of this half takes
        // the draw `8 · half − first_lane` places into the row's.
        let before = (self.block_rows & ((1u64 << r) - 1)).count_ones() as isize;
        let first = before * self.block_len + (8 * half) as isize - first_lane as isize;
        const LANES: f32x8 = f32x8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let lane = LANES + f32x8::splat((8 * half) as f32);
        let in_block = lane.cmp_ge(self.block_lanes.0) & lane.cmp_le(self.block_lanes.1);
        let [x, y, z, u] = directions8(self.draws.lanes8(first));
        let len = (self.u_lo + self.u_span * u) * self.amount;
        // Sums that start at +0.0 are never −0.0, so adding +0.0 outside the block's own
        // bones leaves the pattern's bits as they are.
        let add = [x * len, y * len, z * len, len].map(|v| in_block.blend(v, f32x8::ZERO));
        core::array::from_fn(|p| (f32x8::from(pattern[p]) + add[p]).to_array())
    }
}
