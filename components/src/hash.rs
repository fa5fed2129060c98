//! The canonical state hash: bones and blocks, independent of entity ids, spawn order,
//! allocation order and platform.
//!
//! It is versioned ([`StateHashVersion`]): replays and journals record the version their
//! hashes were computed under, and every version this build knows stays computable
//! ([`state_digest_v`]), so a file recorded under an older one still checks.

use crate::block::{Block, GridMember, Integrity};
use crate::bones::BoneStorage;
use crate::config::SimulationConfiguration;
use crate::events::{FixedStep, Impactor, Projectile, SpawnCounter};
use crate::grid::GridId;
use crate::placement::{Direction, GridPlacement};
use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};
use xxhash_rust::xxh3::Xxh3;

/// A stable 64-bit hasher (xxh3) over canonical little-endian encodings.
///
/// Floats are hashed by their bits with −0.0 folded to +0.0, so equal values always hash
/// equally; `std`'s `DefaultHasher` is never used because its output may change between
/// Rust releases.
pub struct StateHasher {
    xxh3: Xxh3,
    /// Bytes fed so far.
    len: u64,
    /// Bytes gathered for xxh3's next update: the state is fed a few bytes at a time, and an
    /// update per few bytes costs more than the hashing itself (the digest does not depend on
    /// how the bytes are split into updates).
    buf: Vec<u8>,
}

/// Bytes a [`StateHasher`] gathers before one xxh3 update.
const HASH_BUFFER: usize = 64 * 1024;

impl Default for StateHasher {
    fn default() -> Self {
        Self::new()
    }
}

impl StateHasher {
    /// A fresh hasher.
    pub fn new() -> Self {
        Self { xxh3: Xxh3::new(), len: 0, buf: Vec::with_capacity(HASH_BUFFER) }
    }
    #[inline(always)]
    fn feed(&mut self, b: &[u8]) {
        self.len += b.len() as u64;
        if self.buf.len() + b.len() > HASH_BUFFER {
            self.xxh3.update(&self.buf);
            self.buf.clear();
            if b.len() > HASH_BUFFER {
                self.xxh3.update(b);
                return;
            }
        }
        self.buf.extend_from_slice(b);
    }
    /// Feeds bytes as they are (no length prefix): the canonical encoder's tags.
    pub(crate) fn raw(&mut self, b: &[u8]) {
        self.feed(b);
    }
    /// Bytes fed so far: with the digest, the golden `(byte length, digest)` pair.
    pub fn len(&self) -> u64 {
        self.len
    }
    /// Whether nothing was fed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Feeds a `u32`.
    pub fn u32(&mut self, x: u32) {
        self.feed(&x.to_le_bytes());
    }
    /// Feeds a `u64`.
    pub fn u64(&mut self, x: u64) {
        self.feed(&x.to_le_bytes());
    }
    /// Feeds an `i32`.
    pub fn i32(&mut self, x: i32) {
        self.feed(&x.to_le_bytes());
    }
    /// Feeds an `f32` canonically (−0.0 → +0.0).
    pub fn f32(&mut self, x: f32) {
        self.u32(canonical_bits(x));
    }
    /// Feeds an integer vector.
    pub fn ivec3(&mut self, v: IVec3) {
        let mut b = [0u8; 12];
        b[0..4].copy_from_slice(&v.x.to_le_bytes());
        b[4..8].copy_from_slice(&v.y.to_le_bytes());
        b[8..12].copy_from_slice(&v.z.to_le_bytes());
        self.feed(&b);
    }
    /// Feeds a float vector.
    pub fn vec3(&mut self, v: Vec3) {
        let mut b = [0u8; 12];
        b[0..4].copy_from_slice(&canonical_bits(v.x).to_le_bytes());
        b[4..8].copy_from_slice(&canonical_bits(v.y).to_le_bytes());
        b[8..12].copy_from_slice(&canonical_bits(v.z).to_le_bytes());
        self.feed(&b);
    }
    /// Feeds bytes, prefixed by their length.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.feed(b);
    }
    /// The digest.
    pub fn finish(&self) -> u64 {
        let mut x = self.xxh3.clone();
        x.update(&self.buf);
        x.digest()
    }
}

/// A float's hashed bits: −0.0 folded to +0.0.
#[inline(always)]
fn canonical_bits(x: f32) -> u32 {
    let x = if x == 0.0 { 0.0f32 } else { x };
    x.to_bits()
}

/// Feeds one grid's bones: every non-zero bone with its lattice index, in canonical order.
/// Zero bones are skipped so that how much storage was allocated never changes the hash.
pub fn hash_bones(h: &mut StateHasher, bones: &BoneStorage) {
    const N: usize = BoneStorage::CHUNK_LEN;
    let mut count = 0u64;
    for chunk in bones.chunks_canonical() {
        let Some([px, py, pz]) = bones.chunk_planes(chunk) else { continue };
        let base = chunk * 8;
        // Plane by plane over the chunk's 512 bones, local (z, y, x) order: the order of
        // `iter_nonzero` (what a bone's bytes are fed in), without its per-bone iterator.
        for (i, ((&x, &y), &z)) in px[..N].iter().zip(&py[..N]).zip(&pz[..N]).enumerate() {
            // `!= 0.0` is false for −0.0 too, as `Vec3 != Vec3::ZERO` is.
            if x == 0.0 && y == 0.0 && z == 0.0 {
                continue;
            }
            let k = i as i32;
            let b = base + IVec3::new(k & 7, (k >> 3) & 7, k >> 6);
            let mut v = [0u8; 24];
            v[0..4].copy_from_slice(&b.x.to_le_bytes());
            v[4..8].copy_from_slice(&b.y.to_le_bytes());
            v[8..12].copy_from_slice(&b.z.to_le_bytes());
            v[12..16].copy_from_slice(&canonical_bits(x).to_le_bytes());
            v[16..20].copy_from_slice(&canonical_bits(y).to_le_bytes());
            v[20..24].copy_from_slice(&canonical_bits(z).to_le_bytes());
            h.feed(&v);
            count += 1;
        }
    }
    h.u64(count);
}

/// A block as the hash reads it: its grid's place among the grids (by [`GridId`]), the block
/// and its integrity.
struct HashedBlock {
    place: u32,
    block: Block,
    integrity: f32,
}

/// Buffers the state hash reuses between calls on one thread: a large world's 100,000 blocks
/// fill megabytes, and fresh pages each tick cost more than the hashing.
#[derive(Default)]
struct HashScratch {
    blocks: Vec<HashedBlock>,
    /// Indices into `blocks` in hash order.
    order: Vec<u32>,
    /// Sort keys packed into 64 bits.
    keys: Vec<u64>,
    /// Sort keys when they do not pack into 64 bits.
    wide: Vec<(u128, u32)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<HashScratch> = std::cell::RefCell::new(HashScratch::default());
}

/// Bits that hold `0..=n`.
fn bits_for(n: u64) -> u32 {
    u64::BITS - n.leading_zeros()
}

/// Fills `order` with the indices of `blocks` sorted by (grid place, min z, y, x), the order
/// the hash reads them in; `lo` and `hi` bound those four over `blocks`. Keys are unique (blocks
/// of a grid never share a minimum corner), so any sort gives the same order. Offsets from `lo`
/// and the index usually pack into one `u64` (the ship: 2 + 8 + 9 + 9 + 17 bits), sorted by
/// radix in a few passes; a comparison sort of 100,000 blocks cost most of the hash. Otherwise
/// (grids far apart) a comparison sort of 128-bit keys.
fn sort_blocks(
    blocks: &[HashedBlock],
    order: &mut Vec<u32>,
    keys: &mut Vec<u64>,
    wide: &mut Vec<(u128, u32)>,
    lo: [i64; 4],
    hi: [i64; 4],
) {
    order.clear();
    if blocks.is_empty() {
        return;
    }
    let span: [u32; 4] = core::array::from_fn(|k| bits_for((hi[k] - lo[k]) as u64));
    let index_bits = bits_for(blocks.len() as u64 - 1);
    if span.iter().sum::<u32>() + index_bits <= 64 {
        keys.clear();
        keys.extend(blocks.iter().enumerate().map(|(i, b)| {
            let c = [
                i64::from(b.place),
                i64::from(b.block.min.z),
                i64::from(b.block.min.y),
                i64::from(b.block.min.x),
            ];
            let mut key = 0u64;
            for k in 0..4 {
                // `checked_shl`: a span of 64 bits leaves no room to shift (then it is the
                // only nonzero span and the key is 0 before it).
                key = key.checked_shl(span[k]).unwrap_or(0) | (c[k] - lo[k]) as u64;
            }
            key.checked_shl(index_bits).unwrap_or(0) | i as u64
        }));
        radsort::sort(keys);
        let mask = (1u64 << index_bits) - 1;
        order.extend(keys.iter().map(|k| (k & mask) as u32));
    } else {
        wide.clear();
        wide.extend(blocks.iter().enumerate().map(|(i, b)| {
            let u = |c: i32| u128::from((c as u32) ^ 0x8000_0000);
            let m = b.block.min;
            ((u128::from(b.place) << 96) | (u(m.z) << 64) | (u(m.y) << 32) | u(m.x), i as u32)
        }));
        wide.sort_unstable();
        order.extend(wide.iter().map(|(_, i)| *i));
    }
}

/// A version of the state hash: which canonical bytes it reads. Every version stays
/// computable, so a replay recorded under an older one still checks against it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum StateHashVersion {
    /// For every grid in [`GridId`] order its blocks sorted by position (position, size, type
    /// name, integrity) and its non-zero bones; then projectiles in flight by spawn number
    /// (number, grid, position, velocity, damage, distance flown) and thrown bodies (number,
    /// grid, position, velocity, age in ticks).
    V1 = 1,
    /// Version 1's bytes for the grids, then everything else that can change a later tick:
    /// every field of each projectile (its dent's `k`, soft radius and falloff, its range and
    /// its warhead included), every field of each thrown body (mass, radius and restitution
    /// included), the spawn counter, the fixed step, and the configuration in force
    /// (encoded canonically: [`crate::canonical`]); then, for each grid placed off the
    /// identity ([`GridPlacement`]) in [`GridId`] order, its id, translation and rotation
    /// (nothing for a grid without one, so an unplaced world hashes as it always did).
    V2 = 2,
}

impl StateHashVersion {
    /// The version this build computes for new files.
    pub const LATEST: Self = Self::V2;
    /// Every version this build computes, oldest first.
    pub const ALL: [Self; 2] = [Self::V1, Self::V2];

    /// Its number, as files record it (`hash-version 2`).
    pub const fn number(self) -> u32 {
        self as u32
    }

    /// The version numbered `n`, if this build computes it.
    pub fn from_number(n: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.number() == n)
    }
}

/// The state hash of a world under [`StateHashVersion::LATEST`].
pub fn state_hash(world: &mut World) -> u64 {
    state_digest(world).1
}

/// The state hash of a world under `version`.
pub fn state_hash_v(world: &mut World, version: StateHashVersion) -> u64 {
    state_digest_v(world, version).1
}

/// The canonical state's `(byte length, xxh3 digest)` under [`StateHashVersion::LATEST`]:
/// what golden files store.
pub fn state_digest(world: &mut World) -> (u64, u64) {
    state_digest_v(world, StateHashVersion::LATEST)
}

/// The canonical state's `(byte length, xxh3 digest)` under `version`.
pub fn state_digest_v(world: &mut World, version: StateHashVersion) -> (u64, u64) {
    let mut grids: Vec<(GridId, Entity)> =
        world.query::<(Entity, &GridId)>().iter(world).map(|(e, id)| (*id, e)).collect();
    grids.sort_unstable();
    // Grid entities by entity, with their place in `grids`: a block finds its grid's place.
    let mut by_entity: Vec<(Entity, u32)> =
        grids.iter().enumerate().map(|(i, (_, e))| (*e, i as u32)).collect();
    by_entity.sort_unstable();
    let cfg = world.get_resource::<SimulationConfiguration>();
    // Each block type's hashed name, encoded once (length prefix and bytes).
    let names: Vec<Vec<u8>> = cfg.map_or_else(Vec::new, |c| {
        c.blocks
            .iter()
            .map(|t| {
                let mut v = (t.name.len() as u64).to_le_bytes().to_vec();
                v.extend_from_slice(t.name.as_bytes());
                v
            })
            .collect()
    });
    let mut h = StateHasher::new();
    SCRATCH.with_borrow_mut(|scratch| {
        let HashScratch { blocks, order, keys, wide } = scratch;
        blocks.clear();
        let mut counts = vec![0u64; grids.len()];
        let mut query = world.query::<(&GridMember, &Block, &Integrity)>();
        blocks.reserve(query.iter(world).len());
        // Blocks of one grid mostly come together: remember the last grid found.
        let mut last: Option<(Entity, u32)> = None;
        let (mut lo, mut hi) = ([i64::MAX; 4], [i64::MIN; 4]);
        for (g, b, i) in query.iter(world) {
            let place = match last {
                Some((e, p)) if e == g.0 => p,
                _ => match by_entity.binary_search_by_key(&g.0, |(e, _)| *e) {
                    Ok(k) => {
                        last = Some(by_entity[k]);
                        by_entity[k].1
                    }
                    // A member of no grid is in no grid's hash.
                    Err(_) => continue,
                },
            };
            counts[place as usize] += 1;
            let c = [i64::from(place), i64::from(b.min.z), i64::from(b.min.y), i64::from(b.min.x)];
            for k in 0..4 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
            blocks.push(HashedBlock { place, block: *b, integrity: i.0 });
        }
        sort_blocks(blocks, order, keys, wide, lo, hi);
        let mut sorted = order.iter().map(|&i| &blocks[i as usize]);
        for ((id, grid), &n) in grids.iter().zip(&counts) {
            h.u32(id.0);
            h.u64(n);
            // A block's bytes gathered, then fed at once: position, size, type name (or
            // number, for a type the configuration does not hold), integrity.
            for HashedBlock { block: b, integrity, .. } in sorted.by_ref().take(n as usize) {
                let mut x = [0u8; 16];
                x[0..4].copy_from_slice(&b.min.x.to_le_bytes());
                x[4..8].copy_from_slice(&b.min.y.to_le_bytes());
                x[8..12].copy_from_slice(&b.min.z.to_le_bytes());
                x[12..16].copy_from_slice(&b.size.cells().to_le_bytes());
                h.feed(&x);
                match names.get(b.kind.0 as usize) {
                    Some(name) => h.feed(name),
                    None => h.u32(u32::from(b.kind.0)),
                }
                h.f32(*integrity);
            }
            if let Some(bones) = world.get::<BoneStorage>(*grid) {
                hash_bones(&mut h, bones);
            }
        }
        // A large world's buffers are kept for the next hash; given back only when far
        // larger than needed.
        if blocks.capacity() > 4 * blocks.len().max(1 << 16) {
            *scratch = HashScratch::default();
        }
    });
    // Bodies in flight, by spawn number.
    let mut projectiles: Vec<Projectile> =
        world.query::<&Projectile>().iter(world).cloned().collect();
    projectiles.sort_by_key(|p| p.id);
    h.u64(projectiles.len() as u64);
    for p in &projectiles {
        h.u64(p.id);
        h.u32(p.grid.0);
        h.vec3(p.position_m);
        h.vec3(p.velocity_mps);
        h.f32(p.damage);
        h.f32(p.travelled_m);
        if version >= StateHashVersion::V2 {
            h.f32(p.deformation_coefficient);
            h.f32(p.soft_radius_m);
            canonical(&mut h, &p.falloff);
            h.f32(p.max_range_m);
            match &p.warhead {
                None => h.u32(0),
                Some(w) => {
                    h.u32(1);
                    h.f32(w.radius_m);
                    h.f32(w.damage);
                    h.f32(w.deformation_intensity);
                    canonical(&mut h, &w.falloff);
                    canonical(&mut h, &w.fuse);
                }
            }
        }
    }
    let mut impactors: Vec<Impactor> = world.query::<&Impactor>().iter(world).cloned().collect();
    impactors.sort_by_key(|i| i.id);
    h.u64(impactors.len() as u64);
    for i in &impactors {
        h.u64(i.id);
        h.u32(i.grid.0);
        h.vec3(i.position_m);
        h.vec3(i.velocity_mps);
        h.u32(i.age_ticks);
        if version >= StateHashVersion::V2 {
            h.f32(i.mass_kg);
            h.f32(i.radius_m);
            h.f32(i.restitution);
        }
    }
    if version >= StateHashVersion::V2 {
        h.u64(world.get_resource::<SpawnCounter>().map_or(0, |s| s.0));
        h.f32(world.get_resource::<FixedStep>().map_or(0.0, |s| s.0));
        match world.get_resource::<SimulationConfiguration>() {
            None => h.u32(0),
            Some(c) => {
                h.u32(1);
                canonical(&mut h, c);
            }
        }
        // Where the grids sit, only for those placed off the identity (so a world without
        // placements hashes as before): grid id, translation, the world directions of the
        // grid's x and y axes (their places in `Direction::ALL`).
        for (id, grid) in &grids {
            let Some(p) = world.get::<GridPlacement>(*grid).filter(|p| !p.is_identity()) else {
                continue;
            };
            let byte = |d: Direction| Direction::ALL.iter().position(|x| *x == d).unwrap_or(0);
            h.u32(0x504C_4143); // "PLAC"
            h.u32(id.0);
            h.vec3(p.translation_m);
            h.u32(byte(p.rotation.x()) as u32);
            h.u32(byte(p.rotation.y()) as u32);
        }
    }
    (h.len(), h.finish())
}

/// Feeds a value's canonical encoding; dentlab's types always encode (they hold no sequence
/// of unknown length), so a failure is a bug in this module, fed as a marker.
fn canonical<T: serde::Serialize + ?Sized>(h: &mut StateHasher, v: &T) {
    if crate::canonical::feed(h, v).is_err() {
        h.u32(u32::MAX);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_hashes_as_positive_zero() {
        let (mut a, mut b) = (StateHasher::new(), StateHasher::new());
        a.f32(0.0);
        b.f32(-0.0);
        assert_eq!(a.finish(), b.finish());
    }

    #[test]
    fn the_digest_is_xxh3_of_all_bytes_fed_however_they_cross_the_buffer() {
        // 30,000 small pieces (past one buffer), one piece longer than the buffer, more small.
        let mut h = StateHasher::new();
        let mut raw = Vec::new();
        for i in 0..30_000u32 {
            h.u32(i);
            raw.extend_from_slice(&i.to_le_bytes());
        }
        let long: Vec<u8> = (0..70_000u32).map(|i| (i % 251) as u8).collect();
        h.bytes(&long);
        raw.extend_from_slice(&(long.len() as u64).to_le_bytes());
        raw.extend_from_slice(&long);
        assert_eq!(h.finish(), xxhash_rust::xxh3::xxh3_64(&raw));
        for i in 0..700u32 {
            h.u32(i);
            raw.extend_from_slice(&i.to_le_bytes());
        }
        assert_eq!((h.len(), h.finish()), (raw.len() as u64, xxhash_rust::xxh3::xxh3_64(&raw)));
    }

    #[test]
    fn the_hash_function_is_stable() {
        // xxh3-64 of the canonical encoding: fixed forever, so golden files stay valid.
        let mut h = StateHasher::new();
        h.ivec3(IVec3::new(1, -2, 3));
        h.vec3(Vec3::new(0.5, -0.25, 1.0));
        assert_eq!(h.finish(), {
            let mut raw = Vec::new();
            for x in [1i32, -2, 3] {
                raw.extend_from_slice(&x.to_le_bytes());
            }
            for x in [0.5f32, -0.25, 1.0] {
                raw.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            xxhash_rust::xxh3::xxh3_64(&raw)
        });
    }

    #[test]
    fn allocated_zero_bones_do_not_change_the_bone_hash() {
        let mut a = BoneStorage::new();
        let mut b = BoneStorage::new();
        a.set(IVec3::new(3, 3, 3), Vec3::X).unwrap();
        b.set(IVec3::new(-40, 0, 0), Vec3::ZERO).unwrap();
        b.set(IVec3::new(3, 3, 3), Vec3::X).unwrap();
        let (mut ha, mut hb) = (StateHasher::new(), StateHasher::new());
        hash_bones(&mut ha, &a);
        hash_bones(&mut hb, &b);
        assert_eq!(ha.finish(), hb.finish());
    }

    /// Blocks of two grids, spawned out of order: the hash reads grid by grid in `GridId`
    /// order, each grid's blocks by (z, y, x) of their minimum cell, whether the sort keys pack
    /// into 64 bits (`near`) or not (one block at the coordinate limit: `far`).
    fn blocks_in_hash_order(far: bool) {
        use crate::block::{BlockKindId, BlockSize};
        let mut world = World::new();
        let g7 = world.spawn(GridId(7)).id();
        let g2 = world.spawn(GridId(2)).id();
        // Far: spans of 2^21 cells on every axis, 66 bits before the index.
        let (edge, low) =
            if far { (crate::limits::MAX_COORD - 4, -crate::limits::MAX_COORD) } else { (40, -8) };
        let block = |x, y, z| Block {
            min: IVec3::new(x, y, z),
            size: BlockSize::One,
            kind: BlockKindId(3),
        };
        // (grid, min, integrity), in spawn order.
        let spawned = [
            (g7, block(0, 0, 1), 0.5),
            (g2, block(edge, edge, 0), 1.0),
            (g7, block(4, 0, 0), 0.25),
            (g2, block(0, 4, 0), 2.0),
            (g7, block(0, 4, 0), 0.75),
            (g2, block(low, low, low), 3.0),
        ];
        for (g, b, i) in spawned {
            world.spawn((GridMember(g), b, Integrity(i)));
        }
        // Written out: grid 2 first (id, count, then (low,low,low) < (0,4,0) < (edge,edge,0) by
        // z, y, x), then grid 7 ((4,0,0) < (0,4,0) < (0,0,1)). Each block: x, y, z, cells (4), type
        // number (no configuration: 3), integrity bits. Then no projectiles (0u64), no thrown
        // bodies (0u64), spawn counter 0u64, fixed step 0.0, no configuration (0u32).
        let mut raw = Vec::new();
        let mut put = |grid: u32, blocks: &[([i32; 3], f32)]| {
            raw.extend_from_slice(&grid.to_le_bytes());
            raw.extend_from_slice(&(blocks.len() as u64).to_le_bytes());
            for (m, i) in blocks {
                for c in m.iter().chain(&[4]) {
                    raw.extend_from_slice(&c.to_le_bytes());
                }
                raw.extend_from_slice(&3u32.to_le_bytes());
                raw.extend_from_slice(&i.to_bits().to_le_bytes());
            }
        };
        put(2, &[([low, low, low], 3.0), ([0, 4, 0], 2.0), ([edge, edge, 0], 1.0)]);
        put(7, &[([4, 0, 0], 0.25), ([0, 4, 0], 0.75), ([0, 0, 1], 0.5)]);
        raw.extend_from_slice(&[0u8; 8 + 8 + 8 + 4 + 4]);
        let want = (raw.len() as u64, xxhash_rust::xxh3::xxh3_64(&raw));
        assert_eq!(state_digest(&mut world), want);
        // The same again: the reused buffers change nothing.
        assert_eq!(state_digest(&mut world), want);
    }

    #[test]
    fn blocks_are_hashed_by_grid_then_z_y_x_when_keys_pack() {
        blocks_in_hash_order(false);
    }

    #[test]
    fn blocks_are_hashed_by_grid_then_z_y_x_at_the_coordinate_limit() {
        blocks_in_hash_order(true);
    }
}
