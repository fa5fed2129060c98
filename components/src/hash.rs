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
    let mut count = 0u64;
    for (b, v) in bones.iter_nonzero() {
        let mut x = [0u8; 24];
        x[0..4].copy_from_slice(&b.x.to_le_bytes());
        x[4..8].copy_from_slice(&b.y.to_le_bytes());
        x[8..12].copy_from_slice(&b.z.to_le_bytes());
        x[12..16].copy_from_slice(&canonical_bits(v.x).to_le_bytes());
        x[16..20].copy_from_slice(&canonical_bits(v.y).to_le_bytes());
        x[20..24].copy_from_slice(&canonical_bits(v.z).to_le_bytes());
        h.feed(&x);
        count += 1;
    }
    h.u64(count);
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
    /// (encoded canonically: [`crate::canonical`]).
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
    let mut query = world.query::<(&GridMember, &Block, &Integrity)>();
    let mut blocks: Vec<(Entity, Block, f32)> = Vec::with_capacity(query.iter(world).len());
    blocks.extend(query.iter(world).map(|(g, b, i)| (g.0, *b, i.0)));
    // Keys are unique (blocks of a grid never share a minimum corner), so an unstable sort
    // gives the stable sort's order.
    blocks.sort_unstable_by_key(|(g, b, _)| (*g, b.min.z, b.min.y, b.min.x));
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
    for (id, grid) in grids {
        h.u32(id.0);
        // `blocks` is sorted by grid entity first: this grid's blocks are one run of it.
        let from = blocks.partition_point(|(g, _, _)| *g < grid);
        let to = blocks.partition_point(|(g, _, _)| *g <= grid);
        let mine = &blocks[from..to];
        h.u64(mine.len() as u64);
        for (_, b, integrity) in mine {
            let mut x = [0u8; 16];
            x[0..4].copy_from_slice(&b.min.x.to_le_bytes());
            x[4..8].copy_from_slice(&b.min.y.to_le_bytes());
            x[8..12].copy_from_slice(&b.min.z.to_le_bytes());
            x[12..16].copy_from_slice(&b.size.cells().to_le_bytes());
            h.feed(&x);
            match names.get(b.kind.0 as usize) {
                Some(name) => h.feed(name),
                None => h.u32(b.kind.0 as u32),
            }
            h.f32(*integrity);
        }
        if let Some(bones) = world.get::<BoneStorage>(grid) {
            hash_bones(&mut h, bones);
        }
    }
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
}
