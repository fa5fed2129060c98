//! A dense, chunked 3D array over integer coordinates, allocated on demand.
//!
//! The bone storage (one `Vec3` per 1 m lattice point) and the bones' owner counts are
//! instances of [`ChunkedVolume`]; the block occupancy uses one without entries
//! (`ChunkedVolume<(), 4>`) for its chunk index alone and keeps each 16³ chunk's cells itself
//! (see [`crate::grid::BlockGrid`]). Chunks are cubes of `2^LOG2` cells a
//! side, stored back to back in one `Vec`; a dense index over the bounding box of all chunks
//! finds a chunk in O(1) without hashing. Iteration goes by chunk coordinate (z, then y, then x)
//! and never by allocation order, so it is canonical: two volumes with equal contents iterate
//! identically, however they were filled.

use glam::IVec3;

/// Sentinel in the chunk index: no chunk allocated there.
const NO_CHUNK: u32 = u32::MAX;

/// The most chunk-index entries a volume may hold (64 MiB of index). Placing data further
/// apart than this is refused instead of exhausting memory.
pub const MAX_INDEX_ENTRIES: usize = 1 << 24;

/// A volume could not grow to hold a coordinate: its chunk index would be too large.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "coordinate {coord} is too far from the rest of the volume (index would exceed {MAX_INDEX_ENTRIES} chunks)"
)]
pub struct VolumeTooLarge {
    /// The coordinate that could not be stored.
    pub coord: IVec3,
}

/// Dense chunked storage over `IVec3` coordinates; absent entries read as `T::default()`.
///
/// Each entry holds `LANES` values of `T`, stored lane by lane within a chunk (structure of
/// arrays: lane `l` of local entry `i` is at `l · CHUNK_LEN + i`), so a row of one lane is
/// contiguous and hot loops vectorise.
#[derive(Clone, Debug)]
pub struct ChunkedVolume<T: Copy + Default, const LOG2: u32, const LANES: usize = 1> {
    /// Chunk coordinate of the index box's minimum corner.
    index_min: IVec3,
    /// Size of the index box in chunks.
    index_dims: IVec3,
    /// `index_dims.x * y * z` slots, each a chunk number or [`NO_CHUNK`].
    index: Vec<u32>,
    /// Chunk coordinate of each allocated chunk, by chunk number.
    chunk_coords: Vec<IVec3>,
    /// Each chunk's entries, by chunk number. Separate boxes: growing never copies bone data
    /// and holds no slack.
    data: Vec<Box<[T]>>,
}

impl<T: Copy + Default, const LOG2: u32, const LANES: usize> Default
    for ChunkedVolume<T, LOG2, LANES>
{
    fn default() -> Self {
        Self {
            index_min: IVec3::ZERO,
            index_dims: IVec3::ZERO,
            index: Vec::new(),
            chunk_coords: Vec::new(),
            data: Vec::new(),
        }
    }
}

impl<T: Copy + Default, const LOG2: u32, const LANES: usize> ChunkedVolume<T, LOG2, LANES> {
    /// Edge of a chunk in entries.
    pub const EDGE: i32 = 1 << LOG2;
    /// Entries per chunk (values per lane).
    pub const CHUNK_LEN: usize = 1 << (3 * LOG2);
    const MASK: i32 = (1 << LOG2) - 1;

    /// An empty volume.
    pub fn new() -> Self {
        Self::default()
    }

    /// The chunk coordinate holding `p`.
    #[inline]
    pub fn chunk_of(p: IVec3) -> IVec3 {
        IVec3::new(p.x >> LOG2, p.y >> LOG2, p.z >> LOG2)
    }

    #[inline(always)]
    fn local_index(p: IVec3) -> usize {
        let l = p & Self::MASK;
        ((((l.z << LOG2) | l.y) << LOG2) | l.x) as usize
    }

    #[inline(always)]
    fn index_slot(&self, chunk: IVec3) -> Option<usize> {
        let r = chunk - self.index_min;
        // One unsigned comparison per axis also rejects negatives.
        if r.x as u32 >= self.index_dims.x as u32
            || r.y as u32 >= self.index_dims.y as u32
            || r.z as u32 >= self.index_dims.z as u32
        {
            return None;
        }
        Some(((r.z * self.index_dims.y + r.y) * self.index_dims.x + r.x) as usize)
    }

    /// The number of chunk `chunk` (chunks are numbered from 0 in allocation order), if
    /// allocated: lets other data follow this volume's chunks.
    #[inline(always)]
    pub fn chunk_number(&self, chunk: IVec3) -> Option<usize> {
        let slot = self.index_slot(chunk)?;
        let n = self.index[slot];
        (n != NO_CHUNK).then_some(n as usize)
    }

    /// Local coordinates of `p` within its chunk.
    #[inline(always)]
    pub fn local_coords(p: IVec3) -> IVec3 {
        p & IVec3::splat(Self::MASK)
    }

    /// The `LANES` values at `p` (defaults where nothing was written).
    #[inline(always)]
    pub fn get_lanes(&self, p: IVec3) -> [T; LANES] {
        match self.chunk_number(Self::chunk_of(p)) {
            Some(n) => {
                let (d, i) = (&self.data[n], Self::local_index(p));
                core::array::from_fn(|l| d[l * Self::CHUNK_LEN + i])
            }
            None => [T::default(); LANES],
        }
    }

    /// Sets the `LANES` values at `p`, allocating its chunk if needed.
    #[inline]
    pub fn set_lanes(&mut self, p: IVec3, v: [T; LANES]) -> Result<(), VolumeTooLarge> {
        let n = match self.chunk_number(Self::chunk_of(p)) {
            Some(n) => n,
            None => self.allocate(p)?,
        };
        let (d, i) = (&mut self.data[n], Self::local_index(p));
        for (l, x) in v.into_iter().enumerate() {
            d[l * Self::CHUNK_LEN + i] = x;
        }
        Ok(())
    }

    /// Index of `p` within its chunk (within each lane).
    #[inline(always)]
    pub fn local(p: IVec3) -> usize {
        Self::local_index(p)
    }

    /// Allocates (zeroed) every chunk that intersects the inclusive box `lo..=hi`.
    pub fn ensure_box(&mut self, lo: IVec3, hi: IVec3) -> Result<(), VolumeTooLarge> {
        let (clo, chi) = (Self::chunk_of(lo), Self::chunk_of(hi));
        self.grow_index(clo, chi, lo)?;
        for z in clo.z..=chi.z {
            for y in clo.y..=chi.y {
                for x in clo.x..=chi.x {
                    let c = IVec3::new(x, y, z);
                    if self.chunk_number(c).is_none() {
                        self.allocate(c << LOG2)?;
                    }
                }
            }
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn allocate(&mut self, p: IVec3) -> Result<usize, VolumeTooLarge> {
        let chunk = Self::chunk_of(p);
        self.grow_index(chunk, chunk, p)?;
        let slot = self.index_slot(chunk).expect("index grown to hold chunk");
        let n = self.chunk_coords.len();
        self.index[slot] = n as u32;
        self.chunk_coords.push(chunk);
        self.data.push(vec![T::default(); Self::CHUNK_LEN * LANES].into_boxed_slice());
        Ok(n)
    }

    /// Grows the index box to hold chunk coordinates `lo..=hi`, with slack so that growing
    /// one chunk at a time stays amortised O(1).
    fn grow_index(&mut self, lo: IVec3, hi: IVec3, coord: IVec3) -> Result<(), VolumeTooLarge> {
        let cur_max = self.index_min + self.index_dims - IVec3::ONE;
        if !self.index.is_empty() && lo.cmpge(self.index_min).all() && hi.cmple(cur_max).all() {
            return Ok(());
        }
        let (mut new_min, mut new_max) = if self.index.is_empty() {
            (lo, hi)
        } else {
            (self.index_min.min(lo), cur_max.max(hi))
        };
        // Slack: grow each side that had to move by half the current extent (at least 1).
        if !self.index.is_empty() {
            let slack = (self.index_dims / 2).max(IVec3::ONE);
            new_min = IVec3::select(lo.cmplt(self.index_min), new_min - slack, new_min);
            new_max = IVec3::select(hi.cmpgt(cur_max), new_max + slack, new_max);
        }
        let dims = new_max - new_min + IVec3::ONE;
        let total = (dims.x as i64).saturating_mul(dims.y as i64).saturating_mul(dims.z as i64);
        if total > MAX_INDEX_ENTRIES as i64 {
            // Retry without slack before refusing.
            let (tight_min, tight_max) = if self.index.is_empty() {
                (lo, hi)
            } else {
                (self.index_min.min(lo), cur_max.max(hi))
            };
            let td = tight_max - tight_min + IVec3::ONE;
            if (td.x as i64).saturating_mul(td.y as i64).saturating_mul(td.z as i64)
                > MAX_INDEX_ENTRIES as i64
            {
                return Err(VolumeTooLarge { coord });
            }
            new_min = tight_min;
            new_max = tight_max;
        }
        let dims = new_max - new_min + IVec3::ONE;
        let mut index = vec![NO_CHUNK; (dims.x * dims.y * dims.z) as usize];
        for (n, &c) in self.chunk_coords.iter().enumerate() {
            let r = c - new_min;
            index[((r.z * dims.y + r.y) * dims.x + r.x) as usize] = n as u32;
        }
        self.index = index;
        self.index_min = new_min;
        self.index_dims = dims;
        Ok(())
    }

    /// Grows the index to cover the chunk box `lo..=hi`: exactly that box when the volume
    /// is empty (restoring a saved volume's index), the usual growth otherwise.
    ///
    /// # Errors
    /// When the box holds more chunks than [`MAX_INDEX_ENTRIES`].
    pub fn reserve_index_box(&mut self, lo: IVec3, hi: IVec3) -> Result<(), VolumeTooLarge> {
        if lo.cmpgt(hi).any() {
            return Ok(());
        }
        self.grow_index(lo, hi, lo << LOG2)
    }

    /// Calls `f(chunk_base, l0, l1, entries)` for every allocated chunk that intersects the
    /// inclusive box `lo..=hi` (canonical order): `entries` is the chunk's whole array (lane by
    /// lane, each in (z, y, x) order), and `l0..=l1` the part of the box inside it, in
    /// chunk-local coordinates. For hot loops that walk rows themselves.
    #[inline]
    pub fn for_each_chunk_in_box_mut(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        mut f: impl FnMut(IVec3, IVec3, IVec3, &mut [T]),
    ) {
        let _ = self.for_each_numbered_chunk_in_box_mut(lo, hi, false, |base, l0, l1, _, d| {
            f(base, l0, l1, d)
        });
    }

    /// As [`Self::for_each_chunk_in_box_mut`], also passing each chunk's number (see
    /// [`Self::chunk_number`]); with `allocate`, chunks of the box not yet allocated are
    /// allocated (zeroed) as they are reached, so every chunk of the box is visited.
    ///
    /// # Errors
    /// When allocating would take the index past its size limit (the chunks before it were
    /// visited).
    #[inline]
    pub fn for_each_numbered_chunk_in_box_mut(
        &mut self,
        lo: IVec3,
        hi: IVec3,
        allocate: bool,
        mut f: impl FnMut(IVec3, IVec3, IVec3, usize, &mut [T]),
    ) -> Result<(), VolumeTooLarge> {
        if lo.cmpgt(hi).any() {
            return Ok(());
        }
        let (mut clo, mut chi) = (Self::chunk_of(lo), Self::chunk_of(hi));
        if !allocate {
            // Only chunks the index holds can be visited, and a box with more chunk slots than
            // the volume has chunks walks the chunks, not the slots (a sparse volume's index
            // is mostly empty): the work is bounded by the chunks stored, never by the box.
            let Some((ilo, ihi)) = self.index_box() else {
                return Ok(());
            };
            (clo, chi) = (clo.max(ilo), chi.min(ihi));
            let d = (chi - clo + IVec3::ONE).max(IVec3::ZERO).as_u64vec3();
            if d.x.saturating_mul(d.y).saturating_mul(d.z) > self.chunk_count() as u64 {
                let mut met: Vec<(IVec3, usize)> = (self.chunk_coords.iter().enumerate())
                    .filter(|(_, c)| c.cmpge(clo).all() && c.cmple(chi).all())
                    .map(|(n, &c)| (c, n))
                    .collect();
                // The order the slot walk below visits them in.
                met.sort_unstable_by_key(|(c, _)| (c.z, c.y, c.x));
                for (c, n) in met {
                    let base = c << LOG2;
                    let l0 = (lo - base).max(IVec3::ZERO);
                    let l1 = (hi - base).min(IVec3::splat(Self::MASK));
                    f(base, l0, l1, n, &mut self.data[n]);
                }
                return Ok(());
            }
        }
        for cz in clo.z..=chi.z {
            for cy in clo.y..=chi.y {
                for cx in clo.x..=chi.x {
                    let c = IVec3::new(cx, cy, cz);
                    let n = match self.chunk_number(c) {
                        Some(n) => n,
                        None if allocate => self.allocate(c << LOG2)?,
                        None => continue,
                    };
                    let base = c << LOG2;
                    let l0 = (lo - base).max(IVec3::ZERO);
                    let l1 = (hi - base).min(IVec3::splat(Self::MASK));
                    f(base, l0, l1, n, &mut self.data[n]);
                }
            }
        }
        Ok(())
    }

    /// Allocates (zeroed) chunk `chunk` (chunk coordinates) if it is not, returning its
    /// number.
    ///
    /// # Errors
    /// When the index would grow past its size limit.
    pub fn ensure_chunk(&mut self, chunk: IVec3) -> Result<usize, VolumeTooLarge> {
        match self.chunk_number(chunk) {
            Some(n) => Ok(n),
            None => self.allocate(chunk << LOG2),
        }
    }

    /// The whole entry array of the chunk numbered `n` (lane by lane).
    ///
    /// # Panics
    /// When no chunk has that number.
    #[inline(always)]
    pub fn chunk_by_number_mut(&mut self, n: usize) -> &mut [T] {
        &mut self.data[n]
    }

    /// The entry arrays of several chunks at once, by number: one for each of `numbers`, which
    /// must be strictly increasing (see [`Self::chunk_number`]).
    ///
    /// # Panics
    /// When a number is not greater than the one before it, or no chunk has it.
    pub fn sorted_chunks_mut<'a>(
        &'a mut self,
        numbers: impl IntoIterator<Item = usize>,
    ) -> impl Iterator<Item = &'a mut [T]> {
        let mut rest: &'a mut [Box<[T]>] = &mut self.data;
        let mut next = 0;
        numbers.into_iter().map(move |n| {
            let (_, tail) = core::mem::take(&mut rest).split_at_mut(n - next);
            let (chunk, tail) = tail.split_first_mut().expect("a chunk with this number");
            rest = tail;
            next = n + 1;
            &mut chunk[..]
        })
    }

    /// The inclusive box of chunk coordinates the index covers (every allocated chunk lies in
    /// it), or `None` before the first chunk.
    pub fn index_box(&self) -> Option<(IVec3, IVec3)> {
        if self.index_dims.cmple(IVec3::ZERO).any() {
            return None;
        }
        Some((self.index_min, self.index_min + self.index_dims - IVec3::ONE))
    }

    /// The whole entry array of chunk `chunk` (lane by lane, each in local (z, y, x) order), if
    /// allocated.
    #[inline(always)]
    pub fn chunk_data(&self, chunk: IVec3) -> Option<&[T]> {
        let slot = self.index_slot(chunk)?;
        let n = self.index[slot];
        (n != NO_CHUNK).then(|| &self.data[n as usize][..])
    }

    /// Chunk coordinates of the allocated chunks, by chunk number (allocation order).
    pub fn chunk_coords(&self) -> &[IVec3] {
        &self.chunk_coords
    }

    /// Number of allocated chunks.
    pub fn chunk_count(&self) -> usize {
        self.chunk_coords.len()
    }

    /// Bytes held: chunk data plus the index and chunk table.
    pub fn memory_bytes(&self) -> usize {
        self.data.len() * Self::CHUNK_LEN * LANES * size_of::<T>()
            + self.data.capacity() * size_of::<Box<[T]>>()
            + self.index.capacity() * size_of::<u32>()
            + self.chunk_coords.capacity() * size_of::<IVec3>()
    }

    /// Chunk coordinates of all allocated chunks in canonical (z, y, x) order.
    pub fn chunks_canonical(&self) -> impl Iterator<Item = IVec3> + '_ {
        let d = self.index_dims;
        let min = self.index_min;
        self.index.iter().enumerate().filter(|(_, n)| **n != NO_CHUNK).map(move |(slot, _)| {
            let s = slot as i32;
            min + IVec3::new(s % d.x, (s / d.x) % d.y, s / (d.x * d.y))
        })
    }

    /// The entries of one allocated chunk, in local (z, y, x) order, with their coordinates.
    pub fn chunk_entries(&self, chunk: IVec3) -> impl Iterator<Item = (IVec3, [T; LANES])> + '_ {
        let n = self.index_slot(chunk).map(|s| self.index[s]).filter(|&n| n != NO_CHUNK);
        let base = chunk << LOG2;
        let data = n.map(|n| &self.data[n as usize][..]);
        data.into_iter().flat_map(move |d| {
            (0..Self::CHUNK_LEN).map(move |i| {
                let k = i as i32;
                let l = IVec3::new(k & Self::MASK, (k >> LOG2) & Self::MASK, k >> (2 * LOG2));
                (base + l, core::array::from_fn(|lane| d[lane * Self::CHUNK_LEN + i]))
            })
        })
    }

    /// Every stored entry in canonical order: chunks by coordinate, entries by (z, y, x).
    pub fn iter_canonical(&self) -> impl Iterator<Item = (IVec3, [T; LANES])> + '_ {
        self.chunks_canonical().flat_map(move |c| self.chunk_entries(c))
    }

    /// Sets every stored entry back to `T::default()`, keeping the chunks.
    pub fn clear_values(&mut self) {
        for chunk in &mut self.data {
            chunk.fill(T::default());
        }
    }
}

/// Single-lane access by reference.
impl<T: Copy + Default, const LOG2: u32> ChunkedVolume<T, LOG2, 1> {
    /// The value at `p` (default where nothing was written).
    #[inline(always)]
    pub fn get(&self, p: IVec3) -> T {
        match self.chunk_number(Self::chunk_of(p)) {
            Some(n) => self.data[n][Self::local_index(p)],
            None => T::default(),
        }
    }

    /// The entries of chunk `chunk` (local (z, y, x) order), if allocated.
    #[inline(always)]
    pub fn chunk_slice(&self, chunk: IVec3) -> Option<&[T]> {
        let slot = self.index_slot(chunk)?;
        let n = self.index[slot];
        (n != NO_CHUNK).then(|| &self.data[n as usize][..])
    }

    /// Mutable access to `p`, allocating its chunk if needed.
    #[inline]
    pub fn get_mut(&mut self, p: IVec3) -> Result<&mut T, VolumeTooLarge> {
        let n = match self.chunk_number(Self::chunk_of(p)) {
            Some(n) => n,
            None => self.allocate(p)?,
        };
        Ok(&mut self.data[n][Self::local_index(p)])
    }

    /// Mutable access to `p` only if its chunk exists (never allocates).
    #[inline]
    pub fn get_existing_mut(&mut self, p: IVec3) -> Option<&mut T> {
        let n = self.chunk_number(Self::chunk_of(p))?;
        Some(&mut self.data[n][Self::local_index(p)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absent_entries_read_as_default_and_writes_persist() {
        let mut v: ChunkedVolume<u32, 2> = ChunkedVolume::new();
        assert_eq!(v.get(IVec3::new(5, -7, 100)), 0);
        *v.get_mut(IVec3::new(5, -7, 100)).unwrap() = 9;
        *v.get_mut(IVec3::new(-300, 2, 0)).unwrap() = 4;
        assert_eq!(v.get(IVec3::new(5, -7, 100)), 9);
        assert_eq!(v.get(IVec3::new(-300, 2, 0)), 4);
        assert_eq!(v.get(IVec3::new(6, -7, 100)), 0);
    }

    #[test]
    fn iteration_is_canonical_whatever_the_allocation_order() {
        let pts = [IVec3::new(9, 0, 0), IVec3::new(-5, 3, 1), IVec3::new(0, 0, -9)];
        let mut a: ChunkedVolume<u32, 2> = ChunkedVolume::new();
        let mut b: ChunkedVolume<u32, 2> = ChunkedVolume::new();
        for (i, p) in pts.iter().enumerate() {
            *a.get_mut(*p).unwrap() = i as u32 + 1;
        }
        for (i, p) in pts.iter().enumerate().rev() {
            *b.get_mut(*p).unwrap() = i as u32 + 1;
        }
        let ea: Vec<_> = a.iter_canonical().collect();
        let eb: Vec<_> = b.iter_canonical().collect();
        assert_eq!(ea, eb);
        // Ordered by z, then y, then x.
        let nz: Vec<_> = ea.iter().filter(|e| e.1[0] != 0).map(|e| e.0).collect();
        assert_eq!(nz, vec![pts[2], pts[1], pts[0]]);
    }

    #[test]
    fn box_iteration_visits_exactly_the_allocated_entries_in_the_box() {
        let mut v: ChunkedVolume<u32, 2, 2> = ChunkedVolume::new();
        v.ensure_box(IVec3::splat(-5), IVec3::splat(6)).unwrap();
        let (lo, hi) = (IVec3::new(-3, -1, 0), IVec3::new(5, 2, 1));
        let mut n = 0;
        v.for_each_chunk_in_box_mut(lo, hi, |base, l0, l1, d| {
            for z in l0.z..=l1.z {
                for y in l0.y..=l1.y {
                    for x in l0.x..=l1.x {
                        let c = base + IVec3::new(x, y, z);
                        assert!(c.cmpge(lo).all() && c.cmple(hi).all());
                        let i = ((z * 4 + y) * 4 + x) as usize;
                        d[i] += 1; // lane 0
                        d[64 + i] += 2; // lane 1
                        n += 1;
                    }
                }
            }
        });
        assert_eq!(n, 9 * 4 * 2);
        let sums = v.iter_canonical().fold([0, 0], |acc, e| [acc[0] + e.1[0], acc[1] + e.1[1]]);
        assert_eq!(sums, [72, 144]);
        assert_eq!(v.get_lanes(IVec3::new(5, 2, 1)), [1, 2]);
        v.set_lanes(IVec3::new(-9, 0, 0), [7, 8]).unwrap();
        assert_eq!(v.get_lanes(IVec3::new(-9, 0, 0)), [7, 8]);
    }

    #[test]
    fn far_apart_coordinates_are_refused_not_allocated() {
        let mut v: ChunkedVolume<u32, 2> = ChunkedVolume::new();
        *v.get_mut(IVec3::new(0, 0, 0)).unwrap() = 1;
        let err = v.get_mut(IVec3::new(1 << 20, 1 << 20, 1 << 20)).unwrap_err();
        assert_eq!(err.coord, IVec3::new(1 << 20, 1 << 20, 1 << 20));
        assert_eq!(v.get(IVec3::ZERO), 1);
    }
}
