//! Bone storage: one offset per point of the 1 m lattice, in dense 8³ chunks.

use crate::block::{Block, CELL_SIZE_M};
use crate::chunked::{ChunkedVolume, VolumeTooLarge};
use crate::delta::BoneDelta;
use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};

/// Cells between two bones along an axis (bones every 1 m on the 0.25 m grid).
pub const CELLS_PER_BONE: i32 = 4;
/// Bone spacing in metres.
pub const BONE_SPACING_M: f32 = CELLS_PER_BONE as f32 * CELL_SIZE_M;

/// The bones a block belongs to (spec §1): its cell box widened to the enclosing lattice
/// planes, `floor(m/4) ..= ceil((m+n)/4)` per axis, as an inclusive range of bone indices.
pub fn bone_range_of_block(block: &Block) -> (IVec3, IVec3) {
    // Floor division by 4 is an arithmetic shift, negatives included.
    const _: () = assert!(CELLS_PER_BONE == 4);
    let n = block.size.cells();
    (block.min >> 2, (block.min + IVec3::splat(n + CELLS_PER_BONE - 1)) >> 2)
}

/// Rest position of bone `b` in grid metres.
#[inline]
pub fn bone_rest_position_m(b: IVec3) -> Vec3 {
    b.as_vec3() * BONE_SPACING_M
}

/// Offsets of every bone of a grid's lattice, zero at rest, in metres.
///
/// Dense 8×8×8 chunks are allocated when a block touching them is placed or a bone in them is
/// written; a dense chunk index finds them without hashing. A chunk stores its 512 offsets as
/// three planes of `f32` (all x, then all y, then all z: 12 bytes a bone), so rows of bones
/// load and store as vectors. Every write marks a box of bones as touched, so the tick's
/// no-inversion pass visits only the regions that moved.
#[derive(Component, Clone, Debug, Default)]
pub struct BoneStorage {
    bones: ChunkedVolume<f32, 3, 3>,
    /// Cause attribution, chunk for chunk beside the bones: per trigger kind the accumulated
    /// length of the pushes asked of each bone, and the last trigger that moved it (as
    /// [`Trigger::as_stored_f32`]).
    causes: ChunkedVolume<f32, 3, CAUSE_LANES>,
    touched: Vec<(IVec3, IVec3)>,
    /// The boxes the last no-inversion pass wrote (its writes are not seeds for the next
    /// tick, but views that follow the bones need them).
    no_inversion_writes: Vec<(IVec3, IVec3)>,
    /// The touched log as the last no-inversion pass drained it: the boxes written between
    /// the pass before and that one (the tick's triggers, and writes made between ticks).
    /// Kept for views that read the bones after the tick; not part of a snapshot.
    drained: Vec<(IVec3, IVec3)>,
}

/// What moved a bone (spec's four triggers, and repair).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Trigger {
    /// Trigger 1: a destroyed block's corner/edge pattern and random pass.
    Destruction,
    /// Trigger 2: an explosion's radial push.
    Explosion,
    /// Trigger 3: a projectile's dent.
    Projectile,
    /// Trigger 4: a light impact's cosmetic dent.
    Impact,
    /// A repair moving bones back toward rest.
    Repair,
}

impl Trigger {
    /// All kinds, in attribution order.
    pub const ALL: [Trigger; 5] =
        [Self::Destruction, Self::Explosion, Self::Projectile, Self::Impact, Self::Repair];

    /// What a person reads: `destruction`, `explosion`, `projectile`, `light impact`, `repair`.
    pub const fn label(self) -> &'static str {
        match self {
            Self::Destruction => "destruction",
            Self::Explosion => "explosion",
            Self::Projectile => "projectile",
            Self::Impact => "light impact",
            Self::Repair => "repair",
        }
    }

    /// Lane of this kind in the attribution planes.
    pub const fn lane(self) -> usize {
        self as usize
    }

    /// The trigger's number: its place in [`Self::ALL`] plus one (1 destruction, 2 explosion,
    /// 3 projectile, 4 light impact, 5 repair), so that 0 can stand for "never moved" wherever
    /// a last trigger is stored as a number (the attribution's last-trigger plane, the
    /// renderer's cause view).
    pub const fn number(self) -> u8 {
        self as u8 + 1
    }

    /// The trigger as the attribution's last-trigger plane stores it: [`Self::number`] as an
    /// `f32` (exact), beside the `f32` pushed lengths, so that a chunk's attribution is one
    /// plane type and a row of eight bones is written as one vector. A bone no trigger moved
    /// holds [`Self::NONE_STORED_F32`].
    pub const fn as_stored_f32(self) -> f32 {
        self.number() as f32
    }

    /// What the last-trigger plane holds for a bone no trigger moved.
    pub const NONE_STORED_F32: f32 = 0.0;

    /// The trigger a last-trigger plane value stands for (see [`Self::as_stored_f32`]):
    /// `None` for [`Self::NONE_STORED_F32`] and for any value no trigger is stored as (below
    /// 1, not a number, or past the last trigger; a fraction is read as the number below it,
    /// since a restored state may hold any bits).
    pub fn from_stored_f32(value: f32) -> Option<Self> {
        // `as` rounds towards zero, and takes NaN and negative values to 0.
        let number = value as usize;
        number.checked_sub(1).and_then(|i| Self::ALL.get(i).copied())
    }
}

/// Chunk slots of the inclusive chunk box `lo..=hi` (0 when empty), counted in `u64`.
fn slots(lo: IVec3, hi: IVec3) -> u64 {
    let d = (hi - lo + IVec3::ONE).max(IVec3::ZERO).as_u64vec3();
    d.x.saturating_mul(d.y).saturating_mul(d.z)
}

/// Attribution lanes: one accumulator per trigger kind, then the last trigger (as
/// [`Trigger::as_stored_f32`]).
const CAUSE_LANES: usize = Trigger::ALL.len() + 1;
const LAST_LANE: usize = Trigger::ALL.len();
/// The attribution of a chunk with none recorded.
static ZERO_CAUSES: [f32; CAUSE_LANES * 512] = [0.0; CAUSE_LANES * 512];

/// Which triggers moved a bone and by how much.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoneCause {
    /// The trigger that moved it last (`None`: never moved).
    pub last: Option<Trigger>,
    /// Per trigger kind (in [`Trigger::ALL`] order), the summed length in metres of the pushes
    /// it asked of this bone (before the `MaxBoneOffset` clamp).
    pub moved_m: [f32; 5],
}

/// One chunk of bones, mutably, as three planes of 512 values in (z, y, x) order, with the
/// attribution planes of the trigger doing the writing.
pub struct BoneChunkMut<'a> {
    /// x components.
    pub x: &'a mut [f32],
    /// y components.
    pub y: &'a mut [f32],
    /// z components.
    pub z: &'a mut [f32],
    /// The writing trigger's accumulated push length per bone: add what you push.
    pub moved: &'a mut [f32],
    /// The last-trigger plane (values as [`Trigger::as_stored_f32`]): set to
    /// [`Self::writer`] where you push.
    pub last_trigger: &'a mut [f32],
    /// The writing trigger, as the last-trigger plane stores it ([`Trigger::as_stored_f32`]).
    pub writer: f32,
}

/// The chunks of a box, from [`BoneStorage::box_chunks_mut`]: dense (one entry per chunk
/// slot of the box) when the box has no more slots than storage has chunks, sparse (one
/// entry per stored chunk it meets) otherwise, so that handing them out never costs more than
/// the stored chunks.
pub struct BoxChunks<'a> {
    /// Chunk coordinate of the box's first chunk (the part storage could hold).
    pub min: IVec3,
    /// Chunks along each axis (all zero when the box holds none storage could have).
    pub dims: IVec3,
    /// Dense (`coords` empty): one entry per chunk of `min .. min + dims` in (z, y, x) order,
    /// `None` where no chunk is stored. Sparse: the stored chunks of the box only (all
    /// `Some`), the chunk at `coords[i]` in entry `i`.
    pub chunks: Vec<Option<BoneChunkMut<'a>>>,
    /// Sparse: the chunk coordinate of each entry of `chunks`, in canonical (z, y, x) order.
    /// Empty when dense.
    pub coords: Vec<IVec3>,
}

impl BoxChunks<'_> {
    /// Whether the entries are the stored chunks only (see [`Self::coords`]).
    pub fn is_sparse(&self) -> bool {
        !self.coords.is_empty()
    }
}

impl BoneChunkMut<'_> {
    /// The offset at local index `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// Sets the offset at local index `i`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: Vec3) {
        self.x[i] = v.x;
        self.y[i] = v.y;
        self.z[i] = v.z;
    }

    /// Records that the writing trigger pushed bone `i` by `len` metres.
    #[inline(always)]
    pub fn attribute(&mut self, i: usize, len: f32) {
        self.moved[i] += len;
        self.last_trigger[i] = self.writer;
    }
}

impl BoneStorage {
    /// Edge of a bone chunk.
    pub const CHUNK_EDGE: i32 = 8;
    /// Bones in a chunk (8³).
    pub const CHUNK_LEN: usize = 512;

    /// Empty storage: every bone at rest.
    pub fn new() -> Self {
        Self::default()
    }

    /// Offset of bone `b` (zero if never written).
    #[inline(always)]
    pub fn get(&self, b: IVec3) -> Vec3 {
        Vec3::from_array(self.bones.get_lanes(b))
    }

    /// Adds `delta` to bone `b` and marks it touched.
    #[inline]
    pub fn add(&mut self, b: IVec3, delta: Vec3) -> Result<(), VolumeTooLarge> {
        let v = self.get(b) + delta;
        self.set(b, v)
    }

    /// Sets bone `b` and marks it touched (no attribution: see [`Self::push`]). Storage for
    /// a bone not yet stored is allocated with its chunk's attribution (about twice the bone
    /// data again), as every write path does, so that both are numbered alike.
    #[inline]
    pub fn set(&mut self, b: IVec3, value: Vec3) -> Result<(), VolumeTooLarge> {
        if self.bones.chunk_number(b >> 3i32).is_none() {
            // Both volumes allocate together, so chunk numbers agree (see `update_chunks`).
            self.ensure_box(b, b)?;
        }
        self.bones.set_lanes(b, value.to_array())?;
        self.touched.push((b, b));
        Ok(())
    }

    /// Adds `delta` to bone `b` on behalf of `trigger`, clamps the result to `max_len` and
    /// records the push for attribution.
    #[inline]
    pub fn push(
        &mut self,
        b: IVec3,
        delta: Vec3,
        max_len: f32,
        trigger: Trigger,
    ) -> Result<(), VolumeTooLarge> {
        let v = self.get(b) + delta;
        let l2 = v.length_squared();
        let v = if l2 > max_len * max_len { v * (max_len / l2.sqrt()) } else { v };
        self.set(b, v)?;
        let mut c = self.causes.get_lanes(b);
        c[trigger.lane()] += delta.length();
        c[LAST_LANE] = trigger.as_stored_f32();
        self.causes.set_lanes(b, c)
    }

    /// Which triggers moved bone `b`, and by how much.
    pub fn cause(&self, b: IVec3) -> BoneCause {
        let c = self.causes.get_lanes(b);
        BoneCause {
            last: Trigger::from_stored_f32(c[LAST_LANE]),
            moved_m: core::array::from_fn(|i| c[i]),
        }
    }

    /// Calls `f(base, l0, l1, chunk)` for every stored chunk intersecting the box `lo..=hi`:
    /// `base` is the chunk's first bone, `l0..=l1` the part of the box inside it in local
    /// coordinates, local index `(z·8 + y)·8 + x`. Marks the box touched. The bulk write path:
    /// explosions and destruction patterns go through it.
    #[inline]
    pub fn update_chunks(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        trigger: Trigger,
        f: impl FnMut(IVec3, IVec3, IVec3, &mut BoneChunkMut<'_>),
    ) {
        let _ = self.update_chunks_with(lo, hi, trigger, false, f);
    }

    /// [`Self::update_chunks`], allocating the box's missing chunks first when `allocate`.
    #[inline(always)]
    fn update_chunks_with(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        trigger: Trigger,
        allocate: bool,
        mut f: impl FnMut(IVec3, IVec3, IVec3, &mut BoneChunkMut<'_>),
    ) -> Result<(), VolumeTooLarge> {
        let causes = &mut self.causes;
        let result = self.bones.for_each_numbered_chunk_in_box_mut(
            lo,
            hi,
            allocate,
            |base, l0, l1, n, d| {
                let (x, rest) = d.split_at_mut(Self::CHUNK_LEN);
                let (y, z) = rest.split_at_mut(Self::CHUNK_LEN);
                // Attribution chunks are allocated with the bone chunks and in the same order, so
                // a chunk has the same number in both volumes.
                let chunk = base / Self::CHUNK_EDGE;
                if n >= causes.chunk_count() {
                    let _ = causes.ensure_chunk(chunk);
                }
                debug_assert_eq!(causes.chunk_number(chunk), Some(n), "attribution out of step");
                let c = causes.chunk_by_number_mut(n);
                let (moved, last_trigger) = c.split_at_mut(LAST_LANE * Self::CHUNK_LEN);
                let moved = &mut moved[trigger.lane() * Self::CHUNK_LEN..][..Self::CHUNK_LEN];
                let writer = trigger.as_stored_f32();
                f(base, l0, l1, &mut BoneChunkMut { x, y, z, moved, last_trigger, writer });
            },
        );
        self.log_touched(lo, hi);
        result
    }

    /// Logs the box `lo..=hi` as touched, clipped to what storage can hold (the chunk index's
    /// box) widened by one bone: only stored bones can have changed, and the rest bones just
    /// outside storage are the only unstored ones the no-inversion pass must look at (next to
    /// a stored bone). A box as large as an explosion's radius is logged as no more than the
    /// grid's storage; a box outside it is not logged.
    fn log_touched(&mut self, lo: IVec3, hi: IVec3) {
        let Some((clo, chi)) = self.bones.index_box() else {
            return;
        };
        let edge = IVec3::splat(Self::CHUNK_EDGE);
        let slo = (clo * edge).saturating_sub(IVec3::ONE);
        let shi = (chi * edge).saturating_add(edge);
        let (lo, hi) = (lo.max(slo), hi.min(shi));
        if lo.cmple(hi).all() {
            self.touched.push((lo, hi));
        }
    }

    /// Every stored chunk that intersects the box `lo..=hi`, all at once, for writers that walk
    /// the box row by row across chunks. Marks the whole box touched, but hands out only the
    /// part of its chunk box `lo >> 3 ..= hi >> 3` that storage could hold (the chunk index's
    /// box), and that part densely only when it has no more chunk slots than storage has
    /// chunks: one entry per chunk of [`BoxChunks::min`]` .. + `[`BoxChunks::dims`] in
    /// (z, y, x) order, `None` where no chunk is stored. A larger part (a sparse grid's index
    /// is mostly empty) is handed out sparse, the stored chunks it meets only, so the work is
    /// bounded by the stored chunks, never by the box or the index. As in
    /// [`Self::update_chunks`], nothing is allocated.
    pub fn box_chunks_mut(&mut self, lo: IVec3, hi: IVec3, trigger: Trigger) -> BoxChunks<'_> {
        let none = BoxChunks {
            min: lo >> 3i32,
            dims: IVec3::ZERO,
            chunks: Vec::new(),
            coords: Vec::new(),
        };
        if lo.cmpgt(hi).any() {
            return none;
        }
        self.log_touched(lo, hi);
        let Some((ilo, ihi)) = self.bones.index_box() else {
            return none;
        };
        let (clo, chi) = ((lo >> 3i32).max(ilo), (hi >> 3i32).min(ihi));
        if clo.cmpgt(chi).any() {
            return none;
        }
        let dims = chi - clo + IVec3::ONE;
        if slots(clo, chi) > self.bones.chunk_count() as u64 {
            return self.sparse_box_chunks(clo, chi, trigger);
        }
        let mut stored = Vec::new();
        let mut count = 0;
        for z in clo.z..=chi.z {
            for y in clo.y..=chi.y {
                for x in clo.x..=chi.x {
                    let c = IVec3::new(x, y, z);
                    if let Some(n) = self.bones.chunk_number(c) {
                        // Attribution chunks are allocated with the bone chunks and in the
                        // same order, so a chunk has the same number in both volumes.
                        if n >= self.causes.chunk_count() {
                            let _ = self.causes.ensure_chunk(c);
                        }
                        debug_assert_eq!(self.causes.chunk_number(c), Some(n), "attribution");
                        stored.push((n, count));
                    }
                    count += 1;
                }
            }
        }
        // Borrowed in chunk-number order, handed out in box order.
        stored.sort_unstable();
        let mut out: Vec<Option<BoneChunkMut<'_>>> =
            core::iter::repeat_with(|| None).take(count).collect();
        let numbers = || stored.iter().map(|&(n, _)| n);
        let bones = self.bones.sorted_chunks_mut(numbers());
        let causes = self.causes.sorted_chunks_mut(numbers());
        let (lane, writer) = (trigger.lane(), trigger.as_stored_f32());
        for ((d, c), &(_, at)) in bones.zip(causes).zip(&stored) {
            let (x, rest) = d.split_at_mut(Self::CHUNK_LEN);
            let (y, z) = rest.split_at_mut(Self::CHUNK_LEN);
            let (moved, last_trigger) = c.split_at_mut(LAST_LANE * Self::CHUNK_LEN);
            let moved = &mut moved[lane * Self::CHUNK_LEN..][..Self::CHUNK_LEN];
            out[at] = Some(BoneChunkMut { x, y, z, moved, last_trigger, writer });
        }
        BoxChunks { min: clo, dims, chunks: out, coords: Vec::new() }
    }

    /// [`Self::box_chunks_mut`] for a chunk box `clo..=chi` with more slots than storage has
    /// chunks: the stored chunks inside it, in canonical (z, y, x) order, found from the
    /// chunk table (one look at each stored chunk) instead of the index's slots.
    fn sparse_box_chunks(&mut self, clo: IVec3, chi: IVec3, trigger: Trigger) -> BoxChunks<'_> {
        // Chunk numbers are positions in the chunk table, so this is in number order.
        let met: Vec<(usize, IVec3)> = (self.bones.chunk_coords().iter().enumerate())
            .filter(|(_, c)| c.cmpge(clo).all() && c.cmple(chi).all())
            .map(|(n, &c)| (n, c))
            .collect();
        if met.is_empty() {
            return BoxChunks {
                min: clo,
                dims: IVec3::ZERO,
                chunks: Vec::new(),
                coords: Vec::new(),
            };
        }
        for &(n, c) in &met {
            // Attribution chunks are allocated with the bone chunks and in the same order, so
            // a chunk has the same number in both volumes.
            if n >= self.causes.chunk_count() {
                let _ = self.causes.ensure_chunk(c);
            }
            debug_assert_eq!(self.causes.chunk_number(c), Some(n), "attribution");
        }
        let numbers = || met.iter().map(|&(n, _)| n);
        let bones = self.bones.sorted_chunks_mut(numbers());
        let causes = self.causes.sorted_chunks_mut(numbers());
        let (lane, writer) = (trigger.lane(), trigger.as_stored_f32());
        // Borrowed in chunk-number order, handed out in canonical order.
        let mut out: Vec<(IVec3, BoneChunkMut<'_>)> = (bones.zip(causes).zip(&met))
            .map(|((d, c), &(_, at))| {
                let (x, rest) = d.split_at_mut(Self::CHUNK_LEN);
                let (y, z) = rest.split_at_mut(Self::CHUNK_LEN);
                let (moved, last_trigger) = c.split_at_mut(LAST_LANE * Self::CHUNK_LEN);
                let moved = &mut moved[lane * Self::CHUNK_LEN..][..Self::CHUNK_LEN];
                (at, BoneChunkMut { x, y, z, moved, last_trigger, writer })
            })
            .collect();
        out.sort_unstable_by_key(|(c, _)| (c.z, c.y, c.x));
        let (coords, chunks) = out.into_iter().map(|(c, ch)| (c, Some(ch))).unzip();
        BoxChunks { min: clo, dims: chi - clo + IVec3::ONE, chunks, coords }
    }

    /// Calls `f(bone, &mut offset)` for every stored bone in the box `lo..=hi` and marks the
    /// box touched. `f` returns the length of the push it asked of the bone, before any clamp
    /// (0: it asked none); that length is attributed to `trigger`.
    pub fn update_box(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        trigger: Trigger,
        mut f: impl FnMut(IVec3, &mut Vec3) -> f32,
    ) {
        self.update_chunks(lo, hi, trigger, |base, l0, l1, c| {
            for z in l0.z..=l1.z {
                for y in l0.y..=l1.y {
                    for x in l0.x..=l1.x {
                        let i = ((z * 8 + y) * 8 + x) as usize;
                        let mut v = c.get(i);
                        let asked = f(base + IVec3::new(x, y, z), &mut v);
                        if asked > 0.0 {
                            c.attribute(i, asked);
                        }
                        c.set(i, v);
                    }
                }
            }
        });
    }

    /// Adds every non-zero sum of `delta` to its bone, clamps each bone it moved to
    /// `max_len` once, attributes the summed push lengths to `trigger`, allocates the box's
    /// storage if needed and leaves `delta` zeroed. Bones whose summed length is 0 are not
    /// written. Eight bones at a time: `+ − × ÷ sqrt` round the same in SIMD lanes as in scalar
    /// code, so the result is the one of `v + s`, then `v · (max / |v|)` if `|v| > max`, per
    /// bone.
    pub fn apply_delta(&mut self, delta: &mut BoneDelta, trigger: Trigger, max_len: f32) {
        let (lo, hi) = delta.bounds();
        self.apply_sums(lo, hi, delta, trigger, max_len, None);
        delta.forget_rows();
    }

    /// [`Self::apply_delta`] for sums that `sums` makes row by row (see [`RowSums`]) over the
    /// inclusive bone box `lo..=hi` (at most [`crate::DELTA_MAX_DIM`] bones an axis). With
    /// `multipliers`, each bone's sum (and its summed length) is first scaled by the bone's
    /// deformation multiplier there (spec §2).
    #[inline]
    pub fn apply_sums(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        sums: &mut impl RowSums,
        trigger: Trigger,
        max_len: f32,
        multipliers: Option<&crate::grid::BlockGrid>,
    ) {
        // Nothing to scale while every multiplier is 1.
        let multipliers = multipliers.filter(|g| g.has_soft_blocks());
        let max2 = max_len * max_len;
        let dims = hi - lo + IVec3::ONE;
        let x0 = lo.x & !7;
        // Missing chunks are allocated as the pass reaches them. Storage can only be refused
        // for grids far past any placeable size.
        let _ = self.update_chunks_with(lo, hi, trigger, true, |base, l0, l1, c| {
            // Fixed-size views, and indices masked to their size, so that the row loop has
            // no bounds checks.
            fn plane_rows(p: &mut [f32]) -> &mut [[f32; 8]; 64] {
                let groups: &mut [[f32; 8]] = p.as_chunks_mut().0;
                groups.try_into().expect("a chunk plane is 64 rows of 8")
            }
            let writer = c.writer;
            let [x, y, z, moved, last_trigger] = [
                plane_rows(c.x),
                plane_rows(c.y),
                plane_rows(c.z),
                plane_rows(c.moved),
                plane_rows(c.last_trigger),
            ];
            let mu: Option<&[[f32; 8]]> =
                multipliers.and_then(|g| g.multiplier_chunk(base >> 3i32)).map(|m| m.as_chunks().0);
            // Which 8 lanes of the box's 16-lane rows this chunk holds.
            let half = ((base.x - x0) >> 3) as usize;
            for lz in l0.z..l1.z + 1 {
                let rz = (base.z + lz - lo.z) * dims.y + base.y - lo.y;
                for ly in l0.y..l1.y + 1 {
                    let r = (rz + ly) as usize;
                    let d = (lz * 8 + ly) as usize & 63;
                    let mut row = sums.half_row_sums(RowHalf { row: r, half });
                    if let Some(mu) = mu {
                        let m = &mu[d];
                        for plane in &mut row {
                            for (v, k) in plane.iter_mut().zip(m) {
                                *v *= k;
                            }
                        }
                    }
                    add_clamped8(
                        [&mut x[d], &mut y[d], &mut z[d], &mut moved[d], &mut last_trigger[d]],
                        writer,
                        row,
                        max_len,
                        max2,
                    );
                }
            }
        });
    }

    /// Allocates storage for every bone in the inclusive box `lo..=hi`.
    ///
    /// # Errors
    /// When the box holds more chunks than a chunk index may (refused before allocating
    /// any), or storage cannot grow that far.
    pub fn ensure_box(&mut self, lo: IVec3, hi: IVec3) -> Result<(), VolumeTooLarge> {
        // Chunk by chunk in both volumes, so that they number their chunks alike.
        let (clo, chi) = (lo >> 3i32, hi >> 3i32);
        let d = (chi - clo + IVec3::ONE).max(IVec3::ZERO).as_i64vec3();
        if d.x.saturating_mul(d.y).saturating_mul(d.z) > crate::chunked::MAX_INDEX_ENTRIES as i64 {
            return Err(VolumeTooLarge { coord: hi });
        }
        for z in clo.z..=chi.z {
            for y in clo.y..=chi.y {
                for x in clo.x..=chi.x {
                    let c = IVec3::new(x, y, z);
                    let n = self.bones.ensure_chunk(c)?;
                    let m = self.causes.ensure_chunk(c)?;
                    debug_assert_eq!(n, m, "attribution out of step");
                }
            }
        }
        Ok(())
    }

    /// Allocates storage for every bone of `block` (spec §1: storage keeps every bone a block
    /// touches).
    pub fn ensure_block(&mut self, block: &Block) -> Result<(), VolumeTooLarge> {
        let (lo, hi) = bone_range_of_block(block);
        self.ensure_box(lo, hi)
    }

    /// The boxes of bones written since the log was last drained (inclusive, may overlap).
    pub fn touched(&self) -> &[(IVec3, IVec3)] {
        &self.touched
    }

    /// Records the boxes the no-inversion pass wrote this tick (replacing the last tick's), so
    /// views that follow the bones by what was written see them.
    pub fn set_no_inversion_writes(&mut self, boxes: Vec<(IVec3, IVec3)>) {
        self.no_inversion_writes = boxes;
    }

    /// The boxes of bones the last no-inversion pass wrote (inclusive, may overlap), kept
    /// until the next tick's pass: its fixes are no seeds for the next pass (they are not in
    /// [`Self::touched`]), but views that follow the bones must copy them (see
    /// [`Self::set_no_inversion_writes`]).
    pub fn no_inversion_writes(&self) -> &[(IVec3, IVec3)] {
        &self.no_inversion_writes
    }

    /// Keeps the touched log the no-inversion pass just drained (replacing the last tick's),
    /// so views that read the bones after the tick see what the tick's triggers wrote.
    pub fn set_drained(&mut self, boxes: Vec<(IVec3, IVec3)>) {
        self.drained = boxes;
    }

    /// The touched log as the last no-inversion pass drained it (see [`Self::set_drained`]).
    pub fn drained(&self) -> &[(IVec3, IVec3)] {
        &self.drained
    }

    /// Every box of bones the last tick wrote (inclusive, may overlap): [`Self::drained`],
    /// then [`Self::no_inversion_writes`]. Both are kept until the next tick's no-inversion pass, so a
    /// view follows the bones by reading this after each tick, outside the tick's systems.
    pub fn written_last_tick(&self) -> impl Iterator<Item = (IVec3, IVec3)> + '_ {
        self.drained.iter().chain(&self.no_inversion_writes).copied()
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
        self.iter_stored().filter(|(_, v)| *v != Vec3::ZERO)
    }

    /// Every stored bone, zero or not, in canonical order.
    pub fn iter_stored(&self) -> impl Iterator<Item = (IVec3, Vec3)> + '_ {
        self.bones.iter_canonical().map(|(b, v)| (b, Vec3::from_array(v)))
    }

    /// Chunk coordinates of the stored chunks in canonical (z, y, x) order: the order of
    /// [`Self::iter_stored`], chunk by chunk.
    pub fn chunks_canonical(&self) -> impl Iterator<Item = IVec3> + '_ {
        self.bones.chunks_canonical()
    }

    /// Whether bone chunk `chunk` (chunk coordinates: bone / 8, rounded down) has storage.
    #[inline(always)]
    pub fn has_chunk(&self, chunk: IVec3) -> bool {
        self.bones.chunk_number(chunk).is_some()
    }

    /// The number of stored bone chunk `chunk` (numbers count from 0 in allocation order).
    #[inline(always)]
    pub fn chunk_number(&self, chunk: IVec3) -> Option<usize> {
        self.bones.chunk_number(chunk)
    }

    /// Number of stored bone chunks.
    pub fn chunk_count(&self) -> usize {
        self.bones.chunk_count()
    }

    /// Chunk coordinates of the stored chunks, by chunk number (allocation order; sort before
    /// anything order-sensitive).
    pub fn chunk_coords(&self) -> &[IVec3] {
        self.bones.chunk_coords()
    }

    /// The inclusive box of chunk coordinates that holds every stored chunk (the chunk
    /// index's box: it may hold unstored chunks too), or `None` while nothing is stored.
    pub fn chunk_box(&self) -> Option<(IVec3, IVec3)> {
        self.bones.index_box()
    }

    /// The x, y and z planes of stored chunk `chunk` (512 values each, local (z, y, x) order).
    #[inline(always)]
    pub fn chunk_planes(&self, chunk: IVec3) -> Option<[&[f32]; 3]> {
        let d = self.bones.chunk_data(chunk)?;
        let (x, rest) = d.split_at(Self::CHUNK_LEN);
        let (y, z) = rest.split_at(Self::CHUNK_LEN);
        Some([x, y, z])
    }

    /// The whole state of stored chunk `chunk`: its offsets (x, y, z planes of 512 values
    /// each, local (z, y, x) order: 1,536 values) and its attribution (one plane of 512 per
    /// trigger kind in [`Trigger::ALL`] order, then the last-trigger plane, as [`Trigger::as_stored_f32`]: 3,072 values).
    pub fn chunk_state(&self, chunk: IVec3) -> Option<(&[f32], &[f32])> {
        let bones = self.bones.chunk_data(chunk)?;
        let causes = self.causes.chunk_data(chunk);
        // Attribution is allocated with the bones; a chunk without it has none recorded.
        Some((bones, causes.unwrap_or(&ZERO_CAUSES[..])))
    }

    /// Values of a chunk's offsets in [`Self::chunk_state`] (3 planes of 512).
    pub const CHUNK_OFFSET_VALUES: usize = 3 * Self::CHUNK_LEN;
    /// Values of a chunk's attribution in [`Self::chunk_state`] (6 planes of 512).
    pub const CHUNK_CAUSE_VALUES: usize = CAUSE_LANES * Self::CHUNK_LEN;

    /// Allocates chunk `chunk` (with its attribution) if it is not stored, and marks nothing
    /// touched: restoring saved storage.
    ///
    /// # Errors
    /// When the chunk index would grow past its size limit.
    pub fn ensure_chunk(&mut self, chunk: IVec3) -> Result<(), VolumeTooLarge> {
        let base = chunk * Self::CHUNK_EDGE;
        self.ensure_box(base, base + IVec3::splat(Self::CHUNK_EDGE - 1))
    }

    /// Overwrites the whole state of chunk `chunk` (the layout of [`Self::chunk_state`]),
    /// allocating it if needed; marks nothing touched. Restoring saved storage: the values are
    /// taken bit for bit.
    ///
    /// # Errors
    /// When the chunk index would grow past its size limit.
    ///
    /// # Panics
    /// When `offsets` or `causes` is not [`Self::CHUNK_OFFSET_VALUES`] or
    /// [`Self::CHUNK_CAUSE_VALUES`] long.
    pub fn write_chunk(
        &mut self,
        chunk: IVec3,
        offsets: &[f32],
        causes: &[f32],
    ) -> Result<(), VolumeTooLarge> {
        self.ensure_chunk(chunk)?;
        let n = self.bones.chunk_number(chunk).expect("allocated");
        self.bones.chunk_by_number_mut(n).copy_from_slice(offsets);
        let m = self.causes.ensure_chunk(chunk)?;
        self.causes.chunk_by_number_mut(m).copy_from_slice(causes);
        Ok(())
    }

    /// Makes the chunk index of empty storage cover exactly the chunk box `lo..=hi`, so that
    /// restored storage clips touched boxes as the saved one did (see
    /// [`Self::chunk_box`]). Does nothing once a chunk is stored.
    ///
    /// # Errors
    /// When the box holds more chunks than a chunk index may.
    pub fn reserve_chunk_box(&mut self, lo: IVec3, hi: IVec3) -> Result<(), VolumeTooLarge> {
        if self.bones.chunk_count() > 0 {
            return Ok(());
        }
        self.bones.reserve_index_box(lo, hi)?;
        self.causes.reserve_index_box(lo, hi)
    }

    /// Replaces the log of boxes written since the last no-inversion pass (restoring a saved
    /// state: empty between ticks, as the pass drains it).
    pub fn set_touched(&mut self, boxes: Vec<(IVec3, IVec3)>) {
        self.touched = boxes;
    }

    /// Clamps every stored bone longer than `max_len` to that length, keeping its direction
    /// (the rule of [`Self::push`]: `v · (max_len / |v|)`), and logs the chunks it changed as
    /// touched. No attribution: no trigger moved them. Returns the bones clamped. A `max_len`
    /// that is not a number, or negative, clamps nothing.
    pub fn clamp_all(&mut self, max_len: f32) -> u64 {
        if max_len.is_nan() || max_len < 0.0 {
            return 0;
        }
        let max2 = max_len * max_len;
        let mut clamped = 0u64;
        let mut changed = Vec::new();
        for n in 0..self.bones.chunk_count() {
            let d = self.bones.chunk_by_number_mut(n);
            let (x, rest) = d.split_at_mut(Self::CHUNK_LEN);
            let (y, z) = rest.split_at_mut(Self::CHUNK_LEN);
            let mut any = false;
            for ((x, y), z) in x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut()) {
                let v = Vec3::new(*x, *y, *z);
                let l2 = v.length_squared();
                if l2 > max2 {
                    let c = v * (max_len / l2.sqrt());
                    (*x, *y, *z) = (c.x, c.y, c.z);
                    clamped += 1;
                    any = true;
                }
            }
            if any {
                changed.push(n);
            }
        }
        for n in changed {
            let base = self.bones.chunk_coords()[n] * Self::CHUNK_EDGE;
            self.touched.push((base, base + IVec3::splat(Self::CHUNK_EDGE - 1)));
        }
        clamped
    }

    /// Number of bones with storage.
    pub fn stored_bones(&self) -> usize {
        self.bones.chunk_count() * Self::CHUNK_LEN
    }

    /// Bytes held by the bone data and its index (12 bytes a bone plus overhead).
    pub fn memory_bytes(&self) -> usize {
        self.bones.memory_bytes()
    }

    /// Bytes held by cause attribution (24 bytes a bone plus overhead).
    pub fn attribution_bytes(&self) -> usize {
        self.causes.memory_bytes()
    }

    /// Puts every bone back to rest and forgets what moved them.
    pub fn reset(&mut self) {
        self.bones.clear_values();
        self.causes.clear_values();
        self.touched.clear();
        self.no_inversion_writes.clear();
        self.drained.clear();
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

/// One chunk row of 8 bones (x, y, z, the trigger's pushed lengths, the last-trigger plane):
/// adds the sums `s` (x, y, z, lengths) where the length is positive, clamps to `max` and
/// attributes to `writer` (the trigger as [`Trigger::as_stored_f32`]). Written lane by lane
/// without branches on fixed-size arrays so the compiler keeps all eight lanes in one vector.
#[inline(always)]
fn add_clamped8(
    [x, y, z, moved, last_trigger]: [&mut [f32; 8]; 5],
    writer: f32,
    [sx, sy, sz, sl]: [[f32; 8]; 4],
    max: f32,
    max2: f32,
) {
    // Everything is read into local arrays, computed lane by lane and stored whole: with no
    // store left conditional the compiler uses plain 8-lane loads and stores (a `select`
    // that writes the old value back became a masked store, several times slower).
    let (ox, oy, oz, om, ol) = (*x, *y, *z, *moved, *last_trigger);
    let mut out = [[0.0f32; 8]; 5];
    for i in 0..8 {
        let (nx, ny, nz) = (ox[i] + sx[i], oy[i] + sy[i], oz[i] + sz[i]);
        let l2 = nx * nx + ny * ny + nz * nz;
        let scale = if l2 > max2 { max / l2.sqrt() } else { 1.0 };
        let active = sl[i] > 0.0;
        out[0][i] = if active { nx * scale } else { ox[i] };
        out[1][i] = if active { ny * scale } else { oy[i] };
        out[2][i] = if active { nz * scale } else { oz[i] };
        out[3][i] = om[i] + if active { sl[i] } else { 0.0 };
        out[4][i] = if active { writer } else { ol[i] };
    }
    [*x, *y, *z, *moved, *last_trigger] = out;
}

/// Eight bones of a box that [`RowSums::half_row_sums`] is asked for: one half of one of the
/// box's rows along x, which is one bone chunk's row.
///
/// A box `lo..=hi` is at most [`crate::DELTA_MAX_DIM`] bones wide, so each of its rows lies
/// in the 16 bones from `x0` (its first bone x rounded down to a multiple of 8): two chunk
/// rows of 8, the two halves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowHalf {
    /// The box row: `(z − lo.z) · dims.y + (y − lo.y)`, `dims = hi − lo + 1`.
    pub row: usize,
    /// Which half: bones `x0 + 8 · half + i` for lanes `i` in 0..8 (0 or 1).
    pub half: usize,
}

/// The sums for eight bones in four planes of eight lanes: the summed push's x, y and z, and
/// the summed push length.
pub type Sums8 = [[f32; 8]; 4];

/// Sums for [`BoneStorage::apply_sums`], made one chunk row at a time.
pub trait RowSums {
    /// The sums for the eight bones `at`. A bone whose summed length is not above 0 is left
    /// as it is (lanes outside the box must be so).
    fn half_row_sums(&mut self, at: RowHalf) -> Sums8;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_trigger_is_stored_as_its_number_one_to_five_and_zero_for_none() {
        // Spec's triggers in attribution order, then repair: numbers 1..=5, stored exactly.
        let stored = Trigger::ALL.map(Trigger::as_stored_f32);
        assert_eq!(stored, [1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(Trigger::Impact.number(), 4);
        assert_eq!(Trigger::from_stored_f32(3.0), Some(Trigger::Projectile));
        assert_eq!(Trigger::from_stored_f32(5.0), Some(Trigger::Repair));
        // Nothing stands for "never moved"; values no trigger is stored as read as none.
        assert_eq!(Trigger::from_stored_f32(Trigger::NONE_STORED_F32), None);
        for v in [6.0, -1.0, 0.5, f32::NAN, f32::INFINITY] {
            assert_eq!(Trigger::from_stored_f32(v), None, "{v}");
        }
        // A fraction reads as the number below it (2.5 → 2, explosion), as before.
        assert_eq!(Trigger::from_stored_f32(2.5), Some(Trigger::Explosion));
    }

    #[test]
    fn a_chunk_written_whole_reads_back_bit_for_bit_with_its_attribution() {
        let mut s = BoneStorage::new();
        let mut offsets = vec![0.0f32; BoneStorage::CHUNK_OFFSET_VALUES];
        let mut causes = vec![0.0f32; BoneStorage::CHUNK_CAUSE_VALUES];
        offsets[0] = -0.0; // a negative zero keeps its sign
        offsets[512 + 9] = 0.25; // y of local bone 9 = (1, 1, 0)
        causes[Trigger::Explosion.lane() * 512 + 9] = 0.5;
        causes[5 * 512 + 9] = Trigger::Explosion.as_stored_f32();
        s.write_chunk(IVec3::new(-1, 0, 2), &offsets, &causes).unwrap();
        let (o, c) = s.chunk_state(IVec3::new(-1, 0, 2)).unwrap();
        assert_eq!(o[0].to_bits(), (-0.0f32).to_bits());
        assert_eq!(s.get(IVec3::new(-7, 1, 16)), Vec3::new(0.0, 0.25, 0.0));
        assert_eq!(c[512 + 9], 0.5);
        let cause = s.cause(IVec3::new(-7, 1, 16));
        assert_eq!((cause.last, cause.moved_m[1]), (Some(Trigger::Explosion), 0.5));
        assert!(s.touched().is_empty(), "restoring marks nothing touched");
        assert!(s.chunk_state(IVec3::ZERO).is_none());
    }

    #[test]
    fn a_reserved_chunk_box_is_exactly_the_box_asked_for() {
        let mut s = BoneStorage::new();
        s.reserve_chunk_box(IVec3::new(-2, 0, 0), IVec3::new(3, 1, 0)).unwrap();
        assert_eq!(s.chunk_box(), Some((IVec3::new(-2, 0, 0), IVec3::new(3, 1, 0))));
        // Chunks inside it do not grow it (growing adds slack).
        s.ensure_chunk(IVec3::new(3, 1, 0)).unwrap();
        s.ensure_chunk(IVec3::new(-2, 0, 0)).unwrap();
        assert_eq!(s.chunk_box(), Some((IVec3::new(-2, 0, 0), IVec3::new(3, 1, 0))));
        assert_eq!(s.chunk_count(), 2);
        s.set_touched(vec![(IVec3::ZERO, IVec3::ONE)]);
        assert_eq!(s.touched(), &[(IVec3::ZERO, IVec3::ONE)]);
    }
    use crate::block::{BlockKindId, BlockSize};

    fn block(min: IVec3, size: BlockSize) -> Block {
        Block { min, size, kind: BlockKindId(0) }
    }

    #[test]
    fn a_box_over_a_sparse_index_visits_only_its_stored_chunks_in_canonical_order() {
        // Two chunks 94 apart on every axis: an index of some 94³ slots, two stored.
        let mut s = BoneStorage::new();
        s.ensure_box(IVec3::splat(750), IVec3::splat(751)).unwrap();
        s.ensure_box(IVec3::ZERO, IVec3::ONE).unwrap();
        let (clo, chi) = s.chunk_box().unwrap();
        assert!((chi - clo).min_element() >= 93);
        let (lo, hi) = (IVec3::splat(-4000), IVec3::splat(4000));
        let mut seen = Vec::new();
        s.update_chunks(lo, hi, Trigger::Explosion, |base, l0, l1, _| seen.push((base, l0, l1)));
        let whole = (IVec3::ZERO, IVec3::splat(7));
        assert_eq!(
            seen,
            [(IVec3::ZERO, whole.0, whole.1), (IVec3::splat(744), whole.0, whole.1)],
            "the stored chunks, by (z, y, x), not the index's slots"
        );
        let handed = s.box_chunks_mut(lo, hi, Trigger::Explosion);
        assert!(handed.is_sparse());
        assert_eq!(handed.coords, [IVec3::ZERO, IVec3::splat(93)]);
        assert_eq!(handed.chunks.len(), 2);
        drop(handed);
        // A box that meets no stored chunk of the index hands out none.
        let handed = s.box_chunks_mut(IVec3::splat(80), IVec3::splat(700), Trigger::Explosion);
        assert_eq!((handed.dims, handed.chunks.len()), (IVec3::ZERO, 0));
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
        s.set(IVec3::new(1, 0, 0), Vec3::new(0.0, 0.4, 0.0)).unwrap();
        s.set(IVec3::new(-1, -1, -1), Vec3::new(0.2, 0.0, 0.0)).unwrap();
        assert_eq!(s.sample(Vec3::new(1.0, 0.0, 0.0)), Vec3::new(0.0, 0.4, 0.0));
        assert_eq!(s.sample(Vec3::new(0.5, 0.0, 0.0)), Vec3::new(0.0, 0.2, 0.0));
        assert_eq!(s.sample(Vec3::new(0.75, 0.5, 0.0)), Vec3::new(0.0, 0.15, 0.0));
        assert_eq!(s.sample(Vec3::splat(-0.5)), Vec3::new(0.025, 0.0, 0.0));
        assert_eq!(s.sample(Vec3::new(3.0, 3.0, 3.0)), Vec3::ZERO);
    }

    #[test]
    fn applying_a_delta_adds_clamps_and_attributes_each_bone_once_like_scalar_code() {
        // Boxes across chunk boundaries (negative ones too), some bones left alone, some
        // pushed past the clamp: the vector pass must equal the per-bone rule bit for bit.
        let max = 0.3f32;
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state >> 8) as f32 / (1 << 24) as f32 - 0.5
        };
        let mut fast = BoneStorage::new();
        let mut slow = BoneStorage::new();
        let mut delta = BoneDelta::default();
        for (i, lo) in [IVec3::new(5, 6, 7), IVec3::new(-3, -9, 2), IVec3::new(1, 1, 1)]
            .into_iter()
            .cycle()
            .take(12)
            .enumerate()
        {
            let hi = lo + IVec3::new(6, 4 + (i % 3) as i32, 3);
            delta.reset(lo, hi);
            let mut sums = Vec::new();
            delta.add_each(lo, hi, || {
                let keep = next() > -0.3;
                let v = Vec3::new(next(), next(), next()) * if keep { 0.4 } else { 0.0 };
                let len = if keep { v.length() } else { 0.0 };
                sums.push((v, len));
                (v, len)
            });
            fast.apply_delta(&mut delta, Trigger::Explosion, max);
            let mut k = 0;
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        let (v, len) = sums[k];
                        k += 1;
                        if len > 0.0 {
                            slow.push(IVec3::new(x, y, z), v, max, Trigger::Explosion).unwrap();
                        }
                    }
                }
            }
        }
        let bits = |s: &BoneStorage| {
            s.iter_nonzero()
                .map(|(b, v)| {
                    (b, v.to_array().map(f32::to_bits), s.cause(b).moved_m.map(f32::to_bits))
                })
                .collect::<Vec<_>>()
        };
        assert!(!bits(&slow).is_empty());
        assert_eq!(bits(&fast), bits(&slow));
        // Applying consumed the delta.
        let (lo, hi) = delta.bounds();
        assert!((lo.x..=hi.x).all(|x| delta.get(IVec3::new(x, lo.y, lo.z)) == Vec3::ZERO));
    }

    #[test]
    fn attribution_follows_its_bone_whichever_write_allocated_the_chunk() {
        // Chunks are allocated by plain writes, by pushes, by boxes and by applying a delta,
        // in any order; each bone's causes must stay its own (the two volumes number their
        // chunks alike).
        let mut s = BoneStorage::new();
        s.set(IVec3::new(20, 0, 0), Vec3::X * 0.1).unwrap();
        s.push(IVec3::new(-9, 3, 0), Vec3::Y * 0.2, 1.0, Trigger::Impact).unwrap();
        s.ensure_box(IVec3::new(0, 0, 30), IVec3::new(1, 1, 33)).unwrap();
        let mut delta = BoneDelta::default();
        delta.reset(IVec3::new(6, -2, 7), IVec3::new(10, 2, 9));
        delta.add_each(IVec3::new(6, -2, 7), IVec3::new(10, 2, 9), || (Vec3::Z * 0.25, 0.25));
        s.apply_delta(&mut delta, Trigger::Destruction, 1.0);
        s.push(IVec3::new(7, 1, 8), Vec3::X * 0.5, 1.0, Trigger::Explosion).unwrap();
        let at = |b: IVec3| s.cause(b);
        assert_eq!(at(IVec3::new(-9, 3, 0)).last, Some(Trigger::Impact));
        assert_eq!(at(IVec3::new(-9, 3, 0)).moved_m[Trigger::Impact.lane()], 0.2);
        assert_eq!(at(IVec3::new(20, 0, 0)).last, None, "a plain write attributes nothing");
        assert_eq!(at(IVec3::new(10, -2, 9)).last, Some(Trigger::Destruction));
        assert_eq!(at(IVec3::new(10, -2, 9)).moved_m[Trigger::Destruction.lane()], 0.25);
        let both = at(IVec3::new(7, 1, 8));
        assert_eq!(both.last, Some(Trigger::Explosion));
        assert_eq!(both.moved_m[Trigger::Destruction.lane()], 0.25);
        assert_eq!(both.moved_m[Trigger::Explosion.lane()], 0.5);
        assert_eq!(at(IVec3::new(11, 2, 9)).last, None, "outside the delta's box");
        assert_eq!(s.get(IVec3::new(8, 0, 8)), Vec3::Z * 0.25);
    }

    #[test]
    fn storage_is_twelve_bytes_a_bone_plus_chunk_overhead() {
        let mut s = BoneStorage::new();
        // 40 × 40 × 40 m of bones: 41³ = 68,921 bones in 6³ chunks of 512.
        s.ensure_block(&block(IVec3::ZERO, BlockSize::TwoAndHalf)).unwrap();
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
        assert!(s.memory_bytes() < data + data / 100, "{} vs {}", s.memory_bytes(), data);
    }

    #[test]
    fn clamping_all_shortens_only_the_bones_over_the_limit_keeping_direction() {
        let mut s = BoneStorage::new();
        s.set(IVec3::new(1, 2, 3), Vec3::new(0.6, 0.8, 0.0)).unwrap(); // length 1.0
        s.set(IVec3::new(9, 0, 0), Vec3::new(0.0, 0.0, -0.2)).unwrap(); // under the limit
        s.set(IVec3::new(-20, 0, 0), Vec3::new(-0.5, 0.0, 0.0)).unwrap(); // exactly at it
        s.take_touched();
        assert_eq!(s.clamp_all(0.5), 1);
        // 0.5 / 1.0 = 0.5: (0.3, 0.4, 0), the same direction.
        assert_eq!(s.get(IVec3::new(1, 2, 3)), Vec3::new(0.3, 0.4, 0.0));
        assert_eq!(s.get(IVec3::new(9, 0, 0)), Vec3::new(0.0, 0.0, -0.2));
        assert_eq!(s.get(IVec3::new(-20, 0, 0)), Vec3::new(-0.5, 0.0, 0.0));
        // Only the changed chunk is logged, as a whole chunk.
        assert_eq!(s.touched(), &[(IVec3::ZERO, IVec3::splat(7))]);
        assert_eq!(s.cause(IVec3::new(1, 2, 3)).last, None, "no trigger moved it");
        assert_eq!(s.clamp_all(f32::NAN), 0);
    }

    #[test]
    fn touched_boxes_are_clipped_to_what_storage_can_hold() {
        let mut s = BoneStorage::new();
        // Before anything is stored, nothing can have changed.
        s.update_box(IVec3::splat(-5), IVec3::splat(5), Trigger::Repair, |_, _| 0.0);
        assert!(s.touched().is_empty());
        s.ensure_box(IVec3::ZERO, IVec3::splat(7)).unwrap();
        let huge = (IVec3::splat(i32::MIN), IVec3::splat(i32::MAX));
        s.update_box(huge.0, huge.1, Trigger::Repair, |_, _| 0.0);
        assert_eq!(s.touched(), &[(IVec3::splat(-1), IVec3::splat(8))]);
        let _ = s.box_chunks_mut(IVec3::splat(100), IVec3::splat(200), Trigger::Explosion);
        assert_eq!(s.touched().len(), 1, "a box outside storage is not logged");
    }
}
