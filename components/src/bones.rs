//! Bone storage: one offset per point of the 1 m lattice, in dense 8³ chunks.

use crate::block::{Block, CELL_SIZE_M};
use crate::chunked::{ChunkedVolume, VolumeTooLarge};
use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};

/// Cells between two bones along an axis (bones every 1 m on the 0.25 m grid).
pub const CELLS_PER_BONE: i32 = 4;
/// Bone spacing in metres.
pub const BONE_SPACING_M: f32 = CELLS_PER_BONE as f32 * CELL_SIZE_M;

/// The bones a block belongs to (spec §1): its cell box widened to the enclosing lattice
/// planes, `floor(m/4) ..= ceil((m+n)/4)` per axis, as an inclusive range of bone indices.
pub fn bone_range_of_block(block: &Block) -> (IVec3, IVec3) {
    let n = block.size.cells();
    let lo = block.min.div_euclid(IVec3::splat(CELLS_PER_BONE));
    let hi =
        (block.min + IVec3::splat(n + CELLS_PER_BONE - 1)).div_euclid(IVec3::splat(CELLS_PER_BONE));
    (lo, hi)
}

/// Rest position of bone `b` in grid metres.
#[inline]
pub fn bone_rest_position_m(b: IVec3) -> Vec3 {
    b.as_vec3() * BONE_SPACING_M
}

/// Offsets of every bone of a grid's lattice, zero at rest, in metres.
///
/// Dense 8×8×8 chunks of `Vec3` (12 bytes a bone) are allocated when a block touching them
/// is placed or a bone in them is written; a dense chunk index finds them without hashing.
/// Every write marks a box of bones as touched, so the tick's no-inversion pass visits only
/// the regions that moved.
#[derive(Component, Clone, Debug, Default)]
pub struct BoneStorage {
    bones: ChunkedVolume<Vec3, 3>,
    touched: Vec<(IVec3, IVec3)>,
}

impl BoneStorage {
    /// Empty storage: every bone at rest.
    pub fn new() -> Self {
        Self::default()
    }

    /// Offset of bone `b` (zero if never written).
    #[inline(always)]
    pub fn get(&self, b: IVec3) -> Vec3 {
        self.bones.get(b)
    }

    /// Adds `delta` to bone `b` and marks it touched.
    #[inline]
    pub fn add(&mut self, b: IVec3, delta: Vec3) -> Result<(), VolumeTooLarge> {
        *self.bones.get_mut(b)? += delta;
        self.touched.push((b, b));
        Ok(())
    }

    /// Sets bone `b` and marks it touched.
    #[inline]
    pub fn set(&mut self, b: IVec3, value: Vec3) -> Result<(), VolumeTooLarge> {
        *self.bones.get_mut(b)? = value;
        self.touched.push((b, b));
        Ok(())
    }

    /// Calls `f(bone, offset)` for every stored bone in the inclusive box `lo..=hi` and marks
    /// the box touched.
    pub fn update_box(&mut self, lo: IVec3, hi: IVec3, mut f: impl FnMut(IVec3, &mut Vec3)) {
        self.bones.for_each_in_box_mut(lo, hi, |b, v| f(b, v));
        self.touched.push((lo, hi));
    }

    /// Calls `f(row_start, row)` for every x-run of stored bones in the box `lo..=hi`
    /// (`row[i]` is bone `row_start + (i, 0, 0)`) and marks the box touched. The fastest
    /// bone access: explosions and destruction patterns write through it.
    pub fn update_rows(&mut self, lo: IVec3, hi: IVec3, f: impl FnMut(IVec3, &mut [Vec3])) {
        self.bones.for_each_row_mut(lo, hi, f);
        self.touched.push((lo, hi));
    }

    /// Calls `f(chunk_base, l0, l1, chunk)` for every stored chunk intersecting the box
    /// `lo..=hi` (see [`ChunkedVolume::for_each_chunk_in_box_mut`]; a chunk is 8³ bones in
    /// (z, y, x) order) and marks the box touched.
    pub fn update_chunks(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        f: impl FnMut(IVec3, IVec3, IVec3, &mut [Vec3]),
    ) {
        self.bones.for_each_chunk_in_box_mut(lo, hi, f);
        self.touched.push((lo, hi));
    }

    /// Edge of a bone chunk.
    pub const CHUNK_EDGE: i32 = 8;

    /// Calls `f(&mut offset, &src[i])` for every stored bone of the box `lo..=hi`, `src` being
    /// a dense (z, y, x) array over the box, and marks the box touched.
    pub fn zip_box<S>(&mut self, lo: IVec3, hi: IVec3, src: &[S], f: impl FnMut(&mut Vec3, &S)) {
        self.bones.zip_box_mut(lo, hi, src, f);
        self.touched.push((lo, hi));
    }

    /// Allocates storage for every bone in the inclusive box `lo..=hi`.
    pub fn ensure_box(&mut self, lo: IVec3, hi: IVec3) -> Result<(), VolumeTooLarge> {
        self.bones.ensure_box(lo, hi)
    }

    /// Allocates storage for every bone of `block` (spec §1: storage keeps every bone a block
    /// touches).
    pub fn ensure_block(&mut self, block: &Block) -> Result<(), VolumeTooLarge> {
        let (lo, hi) = bone_range_of_block(block);
        self.bones.ensure_box(lo, hi)
    }

    /// The boxes of bones written since the log was last drained (inclusive, may overlap).
    pub fn touched(&self) -> &[(IVec3, IVec3)] {
        &self.touched
    }

    /// Empties the touched log, keeping its allocation.
    pub fn clear_touched(&mut self) {
        self.touched.clear();
    }

    /// Empties the touched log, returning it.
    pub fn take_touched(&mut self) -> Vec<(IVec3, IVec3)> {
        std::mem::take(&mut self.touched)
    }

    /// Every non-zero bone in canonical order (chunk by chunk, z then y then x).
    pub fn iter_nonzero(&self) -> impl Iterator<Item = (IVec3, Vec3)> + '_ {
        self.bones
            .iter_canonical()
            .filter(|(_, v)| *v != Vec3::ZERO)
    }

    /// Every stored bone, zero or not, in canonical order.
    pub fn iter_stored(&self) -> impl Iterator<Item = (IVec3, Vec3)> + '_ {
        self.bones.iter_canonical()
    }

    /// Number of bones with storage.
    pub fn stored_bones(&self) -> usize {
        self.bones.chunk_count() * ChunkedVolume::<Vec3, 3>::CHUNK_LEN
    }

    /// Bytes held by the bone data and its index.
    pub fn memory_bytes(&self) -> usize {
        self.bones.memory_bytes()
    }

    /// Puts every bone back to rest.
    pub fn reset(&mut self) {
        self.bones.clear_values();
        self.touched.clear();
    }

    /// The displacement of a mesh point at `x` (grid metres): the trilinear interpolation of
    /// the offsets of the 8 bones of the lattice cell containing `x` (spec §1). The renderer's
    /// vertex shader computes the same function.
    pub fn sample(&self, x: Vec3) -> Vec3 {
        let g = x / BONE_SPACING_M;
        let base = g.floor();
        let f = g - base;
        let b = base.as_ivec3();
        let mut acc = Vec3::ZERO;
        for corner in 0..8 {
            let o = IVec3::new(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            let w = Vec3::select(o.cmpeq(IVec3::ONE), f, Vec3::ONE - f);
            acc += self.get(b + o) * (w.x * w.y * w.z);
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::{BlockKindId, BlockSize};

    fn block(min: IVec3, size: BlockSize) -> Block {
        Block {
            min,
            size,
            kind: BlockKindId(0),
        }
    }

    #[test]
    fn a_block_belongs_to_the_bones_of_its_widened_box() {
        // Aligned 2.5 m block: cells 0..10 → bones 0..=3 (10/4 = 2.5 rounds up).
        assert_eq!(
            bone_range_of_block(&block(IVec3::ZERO, BlockSize::TwoAndHalf)),
            (IVec3::ZERO, IVec3::splat(3))
        );
        // Padded by 3 cells: 3..13 → 0..=4.
        assert_eq!(
            bone_range_of_block(&block(IVec3::splat(3), BlockSize::TwoAndHalf)),
            (IVec3::ZERO, IVec3::splat(4))
        );
        // A 1 m block on the lattice touches exactly its 8 corner bones.
        assert_eq!(
            bone_range_of_block(&block(IVec3::splat(4), BlockSize::One)),
            (IVec3::ONE, IVec3::splat(2))
        );
        // Negative coordinates floor, never truncate toward zero (SE1's `Wrap` bug).
        assert_eq!(
            bone_range_of_block(&block(IVec3::splat(-1), BlockSize::Quarter)),
            (IVec3::splat(-1), IVec3::ZERO)
        );
        assert_eq!(
            bone_range_of_block(&block(IVec3::splat(-5), BlockSize::Half)),
            (IVec3::splat(-2), IVec3::splat(-0))
        );
    }

    #[test]
    fn sampling_interpolates_trilinearly_and_hits_bones_exactly() {
        let mut s = BoneStorage::new();
        s.set(IVec3::new(1, 0, 0), Vec3::new(0.0, 0.4, 0.0))
            .unwrap();
        s.set(IVec3::new(-1, -1, -1), Vec3::new(0.2, 0.0, 0.0))
            .unwrap();
        assert_eq!(s.sample(Vec3::new(1.0, 0.0, 0.0)), Vec3::new(0.0, 0.4, 0.0));
        assert_eq!(s.sample(Vec3::new(0.5, 0.0, 0.0)), Vec3::new(0.0, 0.2, 0.0));
        assert_eq!(
            s.sample(Vec3::new(0.75, 0.5, 0.0)),
            Vec3::new(0.0, 0.15, 0.0)
        );
        assert_eq!(s.sample(Vec3::splat(-0.5)), Vec3::new(0.025, 0.0, 0.0));
        assert_eq!(s.sample(Vec3::new(3.0, 3.0, 3.0)), Vec3::ZERO);
    }

    #[test]
    fn storage_is_twelve_bytes_a_bone_plus_chunk_overhead() {
        let mut s = BoneStorage::new();
        // 40 × 40 × 40 m of bones: 41³ = 68,921 bones in 6³ chunks of 512.
        s.ensure_block(&block(IVec3::ZERO, BlockSize::TwoAndHalf))
            .unwrap();
        for x in 0..=40 {
            for y in 0..=40 {
                for z in 0..=40 {
                    s.add(IVec3::new(x, y, z), Vec3::ZERO).unwrap();
                }
            }
        }
        s.take_touched();
        let data = s.stored_bones() * 12;
        assert_eq!(s.stored_bones(), 6 * 6 * 6 * 512);
        // The index and chunk table add well under 1 % on top of 12 bytes a bone.
        assert!(
            s.memory_bytes() < data + data / 100,
            "{} vs {}",
            s.memory_bytes(),
            data
        );
    }
}
