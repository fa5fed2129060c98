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
/// Every write is logged in a touched list so the event clamp and the tick's no-inversion pass
/// visit only the bones that moved.
#[derive(Component, Clone, Debug, Default)]
pub struct BoneStorage {
    bones: ChunkedVolume<Vec3, 3>,
    touched: Vec<IVec3>,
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

    /// Adds `delta` to bone `b` and logs it as touched.
    #[inline]
    pub fn add(&mut self, b: IVec3, delta: Vec3) -> Result<(), VolumeTooLarge> {
        *self.bones.get_mut(b)? += delta;
        self.touched.push(b);
        Ok(())
    }

    /// Sets bone `b` and logs it as touched.
    #[inline]
    pub fn set(&mut self, b: IVec3, value: Vec3) -> Result<(), VolumeTooLarge> {
        *self.bones.get_mut(b)? = value;
        self.touched.push(b);
        Ok(())
    }

    /// Calls `f(bone, offset)` for every stored bone in the inclusive box `lo..=hi`; where it
    /// returns `true` (it changed the offset) the bone is logged as touched. Walks chunk rows
    /// directly: the fast path for explosions and other radial updates.
    pub fn update_box(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        mut f: impl FnMut(IVec3, &mut Vec3) -> bool,
    ) {
        let touched = &mut self.touched;
        self.bones.for_each_in_box_mut(lo, hi, |b, v| {
            if f(b, v) {
                touched.push(b);
            }
        });
    }

    /// Calls `f(row_start, row, touched)` for every x-run of stored bones in the box
    /// `lo..=hi`; `f` pushes the bones it changes onto `touched`. The fastest bone access.
    pub fn update_rows(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        mut f: impl FnMut(IVec3, &mut [Vec3], &mut Vec<IVec3>),
    ) {
        let touched = &mut self.touched;
        self.bones
            .for_each_row_mut(lo, hi, |start, row| f(start, row, touched));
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

    /// The bones written since the log was last drained, in write order, with repeats.
    pub fn touched(&self) -> &[IVec3] {
        &self.touched
    }

    /// Length of the touched log, to mark the start of an event.
    pub fn touched_len(&self) -> usize {
        self.touched.len()
    }

    /// Empties the touched log, keeping its allocation.
    pub fn clear_touched(&mut self) {
        self.touched.clear();
    }

    /// Empties the touched log, returning it.
    pub fn take_touched(&mut self) -> Vec<IVec3> {
        std::mem::take(&mut self.touched)
    }

    /// Clamps the length of every bone touched since `mark` to `max_len`, keeping its direction
    /// (spec §2: after every event).
    pub fn clamp_touched_since(&mut self, mark: usize, max_len: f32) {
        let max2 = max_len * max_len;
        for i in mark..self.touched.len() {
            let b = self.touched[i];
            if let Some(v) = self.bones.get_existing_mut(b) {
                let l2 = v.length_squared();
                if l2 > max2 {
                    *v *= max_len / l2.sqrt();
                }
            }
        }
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
    fn clamp_keeps_direction_and_limits_length() {
        let mut s = BoneStorage::new();
        let mark = s.touched_len();
        s.add(IVec3::ONE, Vec3::new(3.0, 4.0, 0.0)).unwrap();
        s.add(IVec3::ZERO, Vec3::new(0.1, 0.0, 0.0)).unwrap();
        s.clamp_touched_since(mark, 1.0);
        assert!((s.get(IVec3::ONE) - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-6);
        assert_eq!(s.get(IVec3::ZERO), Vec3::new(0.1, 0.0, 0.0));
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
