//! The snapshot file: `dentlab-snapshot 1\n`, a binary header, the payload (compressed).
//!
//! Header, little-endian: the state-hash version (`u32`), the compression (`u8`), the
//! payload's length before and after compression (`u64` each), then an xxh3-64 checksum
//! (`u64`) over the header's bytes before it and the stored payload. The payload is the
//! [`Snapshot`] field by field in canonical order; counts and small integers are LEB128
//! varints (signed ones zigzag-coded), block positions and chunk coordinates are deltas from
//! the one before, and bone chunks are sparse: a 512-bit presence mask (bones with any value
//! whose bits are not zero), a 9-bit lane mask (x, y, z, the five trigger lanes and the last
//! trigger: lanes all zero are left out), then each present lane's values for the present
//! bones, byte-plane by byte-plane (all low bytes, then the next…), which compresses well.

use super::{BlockState, ChunkState, GridState, Snapshot, SnapshotError};
use crate::formats::{FileKind, STATE_HASH_VERSION};
use crate::scenario::ConfigSections;
use dentlab_components::limits;
use dentlab_components::placement::{AxisRotation, Direction, GridPlacement};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};
use xxhash_rust::xxh3::Xxh3;

/// Snapshot files. Version 2 is version 1 with a placement section after the bodies in
/// flight (where every grid placed off the identity sits in the world); a snapshot whose grids
/// all sit at the origin unrotated is written as version 1, byte for byte as before, so older
/// builds read it.
pub const SNAPSHOT: FileKind = FileKind { name: "snapshot", reads: &[1, 2], writes: 2 };

/// The format version `s` is written in: 2 when a grid is placed, 1 otherwise.
pub fn version_for(s: &Snapshot) -> u32 {
    if s.grids.iter().any(|g| !g.placement.is_identity()) { 2 } else { 1 }
}

/// How the payload is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// As it is.
    None,
    /// A zstd frame at this level (1..=22; the level is not stored, any level reads back).
    Zstd(i32),
}

/// The compression byte of [`Compression::None`].
pub const COMPRESSION_NONE: u8 = 0;
/// The compression byte of [`Compression::Zstd`].
pub const COMPRESSION_ZSTD: u8 = 1;
/// The zstd level [`encode`] uses (zstd's default: docs/snapshots.md has the measurement).
pub const ZSTD_LEVEL: i32 = 3;

impl Compression {
    /// Its byte in the header.
    pub fn byte(self) -> u8 {
        match self {
            Self::None => COMPRESSION_NONE,
            Self::Zstd(_) => COMPRESSION_ZSTD,
        }
    }

    /// The compression a header byte names.
    pub fn from_byte(b: u8) -> Option<Self> {
        match b {
            COMPRESSION_NONE => Some(Self::None),
            COMPRESSION_ZSTD => Some(Self::Zstd(ZSTD_LEVEL)),
            _ => None,
        }
    }

    fn compress(self, raw: &[u8]) -> Vec<u8> {
        match self {
            Self::None => raw.to_vec(),
            // Compressing a buffer in memory fails only on a bad level; store it as it is then.
            Self::Zstd(level) => zstd::bulk::compress(raw, level).unwrap_or_else(|_| raw.to_vec()),
        }
    }

    fn decompress(self, stored: &[u8], raw_len: usize) -> Result<Vec<u8>, String> {
        match self {
            Self::None => {
                if stored.len() != raw_len {
                    return Err("stored and raw payload lengths differ".into());
                }
                Ok(stored.to_vec())
            }
            Self::Zstd(_) => {
                use std::io::Read as _;
                // Memory grows with what really decompresses, never past the declared length
                // (itself bounded before this is called).
                let d = zstd::stream::read::Decoder::with_buffer(stored)
                    .map_err(|e| format!("not a zstd frame: {e}"))?;
                let mut out = Vec::new();
                d.take(raw_len as u64 + 1)
                    .read_to_end(&mut out)
                    .map_err(|e| format!("corrupt zstd data: {e}"))?;
                Ok(out)
            }
        }
    }
}

/// The compression [`encode`] uses.
pub const DEFAULT_COMPRESSION: Compression = Compression::Zstd(ZSTD_LEVEL);

/// Bytes of the binary header after the first line.
const HEADER_BYTES: usize = 4 + 1 + 8 + 8 + 8;

/// The file bytes of `s`.
pub fn encode(s: &Snapshot) -> Vec<u8> {
    encode_with(s, DEFAULT_COMPRESSION)
}

/// The file bytes of `s`, its payload stored with `compression`.
pub fn encode_with(s: &Snapshot, compression: Compression) -> Vec<u8> {
    let raw = encode_payload(s);
    let stored = compression.compress(&raw);
    let mut out = Vec::with_capacity(stored.len() + 64);
    out.extend_from_slice(format!("dentlab-{} {}\n", SNAPSHOT.name, version_for(s)).as_bytes());
    let h0 = out.len();
    out.extend_from_slice(&STATE_HASH_VERSION.to_le_bytes());
    out.push(compression.byte());
    out.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    out.extend_from_slice(&(stored.len() as u64).to_le_bytes());
    let mut h = Xxh3::new();
    h.update(&out[h0..]);
    h.update(&stored);
    out.extend_from_slice(&h.digest().to_le_bytes());
    out.extend_from_slice(&stored);
    out
}

/// The payload bytes of `s`, before compression.
pub fn encode_payload(s: &Snapshot) -> Vec<u8> {
    let mut w = Writer(Vec::new());
    w.u64(s.tick);
    w.u64(s.seed);
    w.u64(s.spawn_counter);
    w.f32(s.fixed_step);
    match s.applied_limits {
        None => w.u8(0),
        Some((m, g)) => {
            w.u8(1);
            w.f32(m);
            w.f32(g);
        }
    }
    // Only the sections that differ from the standard configuration, and a digest of the
    // whole, so that a build whose standard differs refuses the file instead of guessing.
    w.ron(&config_sections(&s.config));
    w.u64(config_digest(&s.config));
    w.var(s.pending.len() as u64);
    for e in &s.pending {
        w.ron(e);
    }
    w.var(s.grids.len() as u64);
    for g in &s.grids {
        encode_grid(&mut w, g, &s.config);
    }
    w.var(s.projectiles.len() as u64);
    for p in &s.projectiles {
        w.u64(p.id);
        w.u32(p.grid.0);
        w.vec3(p.position_m);
        w.vec3(p.velocity_mps);
        w.f32(p.damage);
        w.f32(p.deformation_coefficient);
        w.f32(p.soft_radius_m);
        w.ron(&p.falloff);
        w.f32(p.travelled_m);
        w.f32(p.max_range_m);
        match &p.warhead {
            None => w.u8(0),
            Some(h) => {
                w.u8(1);
                w.f32(h.radius_m);
                w.f32(h.damage);
                w.f32(h.deformation_intensity);
                w.ron(&h.falloff);
                w.ron(&h.fuse);
            }
        }
    }
    w.var(s.impactors.len() as u64);
    for i in &s.impactors {
        w.u64(i.id);
        w.u32(i.grid.0);
        w.vec3(i.position_m);
        w.vec3(i.velocity_mps);
        w.f32(i.mass_kg);
        w.f32(i.radius_m);
        w.f32(i.restitution);
        w.u32(i.age_ticks);
    }
    // Version 2's placement section: only when a grid is placed (version 1 ends here).
    let placed: Vec<(usize, &GridState)> =
        s.grids.iter().enumerate().filter(|(_, g)| !g.placement.is_identity()).collect();
    if !placed.is_empty() {
        w.var(placed.len() as u64);
        for (gi, g) in placed {
            w.var(gi as u64);
            w.vec3(g.placement.translation_m);
            w.u8(direction_byte(g.placement.rotation.x()));
            w.u8(direction_byte(g.placement.rotation.y()));
        }
    }
    w.0
}

/// The sections of `c` that differ from [`SimulationConfiguration::standard`].
fn config_sections(c: &SimulationConfiguration) -> ConfigSections {
    let std = SimulationConfiguration::standard();
    let mut d = ConfigSections::all_of(c);
    if c.cube_grid_deformation == std.cube_grid_deformation {
        d.cube_grid_deformation = None;
    }
    if c.bone_deformation == std.bone_deformation {
        d.bone_deformation = None;
    }
    if c.random_deformation == std.random_deformation {
        d.random_deformation = None;
    }
    if c.explosion == std.explosion {
        d.explosion = None;
    }
    if c.projectiles == std.projectiles {
        d.projectiles = None;
    }
    if c.grid_impact_damage_settings == std.grid_impact_damage_settings {
        d.grid_impact_damage_settings = None;
    }
    if c.blocks == std.blocks {
        d.blocks = None;
    }
    d
}

/// The canonical digest of a configuration (the state hash's encoding of it).
pub fn config_digest(c: &SimulationConfiguration) -> u64 {
    let mut h = dentlab_components::StateHasher::new();
    if dentlab_components::canonical::feed(&mut h, c).is_err() {
        return 0;
    }
    h.finish()
}

fn encode_grid(w: &mut Writer, g: &GridState, config: &SimulationConfiguration) {
    w.u32(g.id.0);
    w.opt_box(g.cell_bounds);
    w.var(g.kind_multipliers.len() as u64);
    for m in &g.kind_multipliers {
        w.f32(*m);
    }
    w.opt_box(g.chunk_box);
    // Blocks, column by column: position deltas, types, then the integrities that are not the
    // type's full integrity.
    w.var(g.blocks.len() as u64);
    let mut prev = IVec3::ZERO;
    for b in &g.blocks {
        w.ivec3_delta(b.min - prev);
        prev = b.min;
    }
    for b in &g.blocks {
        w.var(u64::from(b.kind.0));
    }
    let full = |b: &BlockState| {
        config
            .blocks
            .get(b.kind.0 as usize)
            .is_some_and(|d| d.integrity.to_bits() == b.integrity.to_bits())
    };
    let mut flags = vec![0u8; g.blocks.len().div_ceil(8)];
    for (i, b) in g.blocks.iter().enumerate() {
        if !full(b) {
            flags[i / 8] |= 1 << (i % 8);
        }
    }
    w.0.extend_from_slice(&flags);
    for b in g.blocks.iter().filter(|b| !full(b)) {
        w.f32(b.integrity);
    }
    w.var(g.stored_chunks.len() as u64);
    let mut prev = IVec3::ZERO;
    for &c in &g.stored_chunks {
        w.ivec3_delta(c - prev);
        prev = c;
    }
    w.var(g.chunks.len() as u64);
    let key = |c: &IVec3| (c.z, c.y, c.x);
    let mut prev_index = 0u64;
    for c in &g.chunks {
        // Its position among the stored chunks (both canonical: increasing).
        let index = g.stored_chunks.binary_search_by_key(&key(&c.coord), key).unwrap_or(0) as u64;
        w.var(index - prev_index.min(index));
        prev_index = index;
        encode_chunk(w, c);
    }
    w.boxes(&g.touched);
    w.boxes(&g.settled);
}

/// One value lane (0..9) of bone `i` of a chunk.
fn lane(c: &ChunkState, l: usize, i: usize) -> u32 {
    if l < 3 { c.offsets[l * 512 + i].to_bits() } else { c.causes[(l - 3) * 512 + i].to_bits() }
}

fn encode_chunk(w: &mut Writer, c: &ChunkState) {
    let mut mask = [0u8; 64];
    let mut present = Vec::with_capacity(512);
    for i in 0..512 {
        if (0..9).any(|l| lane(c, l, i) != 0) {
            mask[i / 8] |= 1 << (i % 8);
            present.push(i);
        }
    }
    w.0.extend_from_slice(&mask);
    let mut lanes = 0u16;
    for l in 0..9 {
        if present.iter().any(|&i| lane(c, l, i) != 0) {
            lanes |= 1 << l;
        }
    }
    w.0.extend_from_slice(&lanes.to_le_bytes());
    for l in (0..9).filter(|l| lanes & (1 << l) != 0) {
        for byte in 0..4 {
            w.0.extend(present.iter().map(|&i| (lane(c, l, i) >> (8 * byte)) as u8));
        }
    }
}

/// The snapshot in `bytes` (a whole file). Errors say where (`header`, a field path) and what
/// was expected; nothing is built. The contents are checked as a world by
/// [`Snapshot::check`] (which [`Snapshot::restore`] runs first).
pub fn decode(bytes: &[u8]) -> Result<Snapshot, SnapshotError> {
    let err = |at: &str, m: String| SnapshotError::new(at, m);
    let nl = bytes.iter().take(64).position(|&b| b == b'\n');
    let Some(nl) = nl else {
        return Err(err("line 1", "not a snapshot: expected `dentlab-snapshot VERSION`".into()));
    };
    let line = std::str::from_utf8(&bytes[..nl])
        .map_err(|_| err("line 1", "not a snapshot: expected `dentlab-snapshot VERSION`".into()))?;
    let version = SNAPSHOT.version_of(line).map_err(|(col, m)| err(&format!("line 1:{col}"), m))?;
    let rest = &bytes[nl + 1..];
    if rest.len() < HEADER_BYTES {
        return Err(err(
            "header",
            format!("cut short: {} header bytes of {HEADER_BYTES}", rest.len()),
        ));
    }
    let hv = u32::from_le_bytes(rest[0..4].try_into().expect("4 bytes"));
    crate::formats::check_hash_version(hv).map_err(|m| err("header.hash_version", m))?;
    let comp = rest[4];
    let raw_len = u64::from_le_bytes(rest[5..13].try_into().expect("8 bytes"));
    let stored_len = u64::from_le_bytes(rest[13..21].try_into().expect("8 bytes"));
    let sum = u64::from_le_bytes(rest[21..29].try_into().expect("8 bytes"));
    let stored = &rest[HEADER_BYTES..];
    if stored_len != stored.len() as u64 {
        return Err(err(
            "header.stored_length",
            if (stored.len() as u64) < stored_len {
                format!("cut short: {} payload bytes of {stored_len}", stored.len())
            } else {
                format!(
                    "{} bytes after the payload of {stored_len}",
                    stored.len() as u64 - stored_len
                )
            },
        ));
    }
    let mut h = Xxh3::new();
    h.update(&rest[..21]);
    h.update(stored);
    if h.digest() != sum {
        return Err(err(
            "header.checksum",
            format!(
                "corrupt: the checksum {sum:#018x} does not match the contents ({:#018x})",
                h.digest()
            ),
        ));
    }
    let Some(compression) = Compression::from_byte(comp) else {
        return Err(err("header.compression", format!("unknown compression {comp}")));
    };
    if raw_len > limits::MAX_SNAPSHOT_PAYLOAD_BYTES {
        return Err(err(
            "header.raw_length",
            format!("{raw_len} bytes is over the limit of {}", limits::MAX_SNAPSHOT_PAYLOAD_BYTES),
        ));
    }
    let raw = compression.decompress(stored, raw_len as usize).map_err(|m| err("payload", m))?;
    if raw.len() as u64 != raw_len {
        return Err(err(
            "payload",
            format!("{} bytes once decompressed, not {raw_len}", raw.len()),
        ));
    }
    let s = decode_payload(&raw)?;
    if version_for(&s) > version {
        return Err(err(
            "placements",
            format!("a version {version} snapshot has no placement section (version 2 has)"),
        ));
    }
    Ok(s)
}

/// The snapshot in a payload (decompressed).
pub fn decode_payload(raw: &[u8]) -> Result<Snapshot, SnapshotError> {
    let mut r = Reader { b: raw, at: 0 };
    let tick = r.u64("tick")?;
    let seed = r.u64("seed")?;
    let spawn_counter = r.u64("spawn_counter")?;
    let fixed_step = r.f32("fixed_step")?;
    let applied_limits = match r.u8("applied_limits")? {
        0 => None,
        1 => Some((r.f32("applied_limits")?, r.f32("applied_limits")?)),
        x => return Err(r.bad("applied_limits", format!("flag {x} is not 0 or 1"))),
    };
    let sections: ConfigSections = r.ron("config")?;
    let mut config = SimulationConfiguration::standard();
    sections.apply(&mut config);
    let digest = r.u64("config")?;
    if digest != config_digest(&config) {
        return Err(r.bad(
            "config",
            "the configuration does not match its digest: the file was saved by a dentlab whose \
             standard configuration differs from this one's (or it is corrupt)"
                .into(),
        ));
    }
    let n = r.count("pending", limits::MAX_EVENTS as u64, 1)?;
    let mut pending = Vec::with_capacity(n);
    for i in 0..n {
        pending.push(r.ron(&format!("pending[{i}]"))?);
    }
    let n = r.count("grids", limits::MAX_GRIDS as u64, 4)?;
    let mut grids = Vec::with_capacity(n);
    let mut chunks_left = limits::MAX_SNAPSHOT_BONE_CHUNKS;
    for gi in 0..n {
        grids.push(decode_grid(&mut r, gi, &config, &mut chunks_left)?);
    }
    let n =
        r.count("projectiles", dentlab_systems::projectile::MAX_PROJECTILES_IN_FLIGHT as u64, 60)?;
    let mut projectiles = Vec::with_capacity(n);
    for i in 0..n {
        let f = |x: &str| format!("projectiles[{i}].{x}");
        projectiles.push(Projectile {
            id: r.u64(&f("id"))?,
            grid: GridId(r.u32(&f("grid"))?),
            position_m: r.vec3(&f("position_m"))?,
            velocity_mps: r.vec3(&f("velocity_mps"))?,
            damage: r.f32(&f("damage"))?,
            deformation_coefficient: r.f32(&f("deformation_coefficient"))?,
            soft_radius_m: r.f32(&f("soft_radius_m"))?,
            falloff: r.ron(&f("falloff"))?,
            travelled_m: r.f32(&f("travelled_m"))?,
            max_range_m: r.f32(&f("max_range_m"))?,
            warhead: match r.u8(&f("warhead"))? {
                0 => None,
                1 => Some(ProjectileWarhead {
                    radius_m: r.f32(&f("warhead.radius_m"))?,
                    damage: r.f32(&f("warhead.damage"))?,
                    deformation_intensity: r.f32(&f("warhead.deformation_intensity"))?,
                    falloff: r.ron(&f("warhead.falloff"))?,
                    fuse: r.ron(&f("warhead.fuse"))?,
                }),
                x => return Err(r.bad(&f("warhead"), format!("flag {x} is not 0 or 1"))),
            },
        });
    }
    let n = r.count("impactors", dentlab_systems::impact::MAX_IMPACTORS_IN_FLIGHT as u64, 48)?;
    let mut impactors = Vec::with_capacity(n);
    for i in 0..n {
        let f = |x: &str| format!("impactors[{i}].{x}");
        impactors.push(Impactor {
            id: r.u64(&f("id"))?,
            grid: GridId(r.u32(&f("grid"))?),
            position_m: r.vec3(&f("position_m"))?,
            velocity_mps: r.vec3(&f("velocity_mps"))?,
            mass_kg: r.f32(&f("mass_kg"))?,
            radius_m: r.f32(&f("radius_m"))?,
            restitution: r.f32(&f("restitution"))?,
            age_ticks: r.u32(&f("age_ticks"))?,
        });
    }
    if r.at != raw.len() {
        decode_placements(&mut r, &mut grids)?;
    }
    if r.at != raw.len() {
        return Err(r.bad("payload", format!("{} bytes after the last field", raw.len() - r.at)));
    }
    Ok(Snapshot {
        tick,
        seed,
        spawn_counter,
        fixed_step,
        config,
        applied_limits,
        grids,
        projectiles,
        impactors,
        pending,
    })
}

/// A direction's byte in the placement section: its place in [`Direction::ALL`].
fn direction_byte(d: Direction) -> u8 {
    Direction::ALL.iter().position(|x| *x == d).unwrap_or(0) as u8
}

/// The placement section (format version 2): each placed grid's index, translation and the
/// world directions of its x and y axes.
fn decode_placements(r: &mut Reader<'_>, grids: &mut [GridState]) -> Result<(), SnapshotError> {
    let n = r.count("placements", grids.len() as u64, 15)?;
    if n == 0 {
        return Err(r.bad("placements", "an empty placement section: expected none".into()));
    }
    let mut last: Option<u64> = None;
    for i in 0..n {
        let f = |x: &str| format!("placements[{i}].{x}");
        let gi = r.var(&f("grid"))?;
        if last.is_some_and(|l| l >= gi) || gi >= grids.len() as u64 {
            return Err(r.bad(
                &f("grid"),
                format!(
                    "grid index {gi}: expected one of the {} grids, in increasing order",
                    grids.len()
                ),
            ));
        }
        last = Some(gi);
        let translation_m = r.vec3(&f("translation_m"))?;
        let mut dir = |at: &str| -> Result<Direction, SnapshotError> {
            let b = r.u8(at)?;
            Direction::ALL
                .get(b as usize)
                .copied()
                .ok_or_else(|| r.bad(at, format!("direction {b}: expected 0..=5")))
        };
        let (x, y) = (dir(&f("x"))?, dir(&f("y"))?);
        let Some(rotation) = AxisRotation::from_axes(x, y) else {
            return Err(r.bad(&f("y"), format!("{y:?} is not perpendicular to x ({x:?})")));
        };
        let placement = GridPlacement { translation_m, rotation };
        if placement.is_identity() {
            return Err(r.bad(&f("grid"), "the identity placement is never written".into()));
        }
        grids[gi as usize].placement = placement;
    }
    Ok(())
}

fn decode_grid(
    r: &mut Reader<'_>,
    gi: usize,
    config: &SimulationConfiguration,
    chunks_left: &mut u64,
) -> Result<GridState, SnapshotError> {
    let f = |x: &str| format!("grids[{gi}].{x}");
    let id = GridId(r.u32(&f("id"))?);
    let cell_bounds = r.opt_box(&f("cell_bounds"))?;
    let n = r.count(&f("kind_multipliers"), limits::MAX_TYPES as u64, 4)?;
    let mut kind_multipliers = Vec::with_capacity(n);
    for _ in 0..n {
        kind_multipliers.push(r.f32(&f("kind_multipliers"))?);
    }
    let chunk_box = r.opt_box(&f("chunk_box"))?;
    let n = r.count(&f("blocks"), limits::MAX_BLOCKS, 4)?;
    let mut mins = Vec::with_capacity(n);
    let mut prev = IVec3::ZERO;
    let blocks_at = f("blocks");
    // Field paths name the block only on an error (none is made for a block that reads).
    let nth = |e: SnapshotError, i: usize, field: &str| SnapshotError {
        at: format!("{blocks_at}[{i}].{field}"),
        ..e
    };
    for i in 0..n {
        let d = r.ivec3_delta(&blocks_at).map_err(|e| nth(e, i, "min"))?;
        prev = add3(prev, d).ok_or_else(|| r.bad(&f("blocks"), "position out of range".into()))?;
        mins.push(prev);
    }
    let mut blocks = Vec::with_capacity(n);
    for (i, min) in mins.into_iter().enumerate() {
        let k = r.var(&blocks_at).map_err(|e| nth(e, i, "kind"))?;
        let Some(def) = u16::try_from(k).ok().and_then(|k| config.blocks.get(k as usize)) else {
            return Err(r.bad(
                &format!("{blocks_at}[{i}].kind"),
                format!(
                    "block type {k} is not one of the configuration's {} types",
                    config.blocks.len()
                ),
            ));
        };
        blocks.push(BlockState {
            min,
            kind: BlockKindId(k as u16),
            size: def.size,
            integrity: def.integrity,
        });
    }
    let flags = r.take(&f("blocks"), n.div_ceil(8))?.to_vec();
    for (i, b) in blocks.iter_mut().enumerate() {
        if flags[i / 8] & (1 << (i % 8)) != 0 {
            b.integrity = r.f32(&blocks_at).map_err(|e| nth(e, i, "integrity"))?;
        }
    }
    let n = r.count(&f("stored_chunks"), *chunks_left, 3)?;
    *chunks_left -= n as u64;
    let mut stored_chunks = Vec::with_capacity(n);
    let chunks_at = f("stored_chunks");
    let mut prev = IVec3::ZERO;
    for i in 0..n {
        let d = r
            .ivec3_delta(&chunks_at)
            .map_err(|e| SnapshotError { at: format!("{chunks_at}[{i}]"), ..e })?;
        prev = add3(prev, d).ok_or_else(|| r.bad(&f("stored_chunks"), "out of range".into()))?;
        stored_chunks.push(prev);
    }
    let n = r.count(&f("chunks"), stored_chunks.len() as u64, 67)?;
    let mut chunks = Vec::with_capacity(n);
    let mut index = 0u64;
    for ci in 0..n {
        let at = f(&format!("chunks[{ci}]"));
        let d = r.var(&at)?;
        index = index.checked_add(d).ok_or_else(|| r.bad(&at, "index out of range".into()))?;
        let Some(&coord) = stored_chunks.get(index as usize) else {
            return Err(r.bad(&at, format!("stored chunk {index} does not exist")));
        };
        chunks.push(decode_chunk(r, &at, coord)?);
    }
    let touched = r.boxes(&f("touched"))?;
    let settled = r.boxes(&f("settled"))?;
    Ok(GridState {
        id,
        blocks,
        cell_bounds,
        kind_multipliers,
        chunk_box,
        stored_chunks,
        chunks,
        touched,
        settled,
        placement: GridPlacement::default(),
    })
}

fn decode_chunk(r: &mut Reader<'_>, at: &str, coord: IVec3) -> Result<ChunkState, SnapshotError> {
    let mask: [u8; 64] = r.take(at, 64)?.try_into().expect("64 bytes");
    let lanes = u16::from_le_bytes(r.take(at, 2)?.try_into().expect("2 bytes"));
    if lanes >> 9 != 0 {
        return Err(r.bad(at, format!("lane mask {lanes:#x} names lanes past the 9 a bone has")));
    }
    let present: Vec<usize> = (0..512).filter(|i| mask[i / 8] & (1 << (i % 8)) != 0).collect();
    let mut c = ChunkState { coord, offsets: vec![0.0; 1536], causes: vec![0.0; 3072] };
    let k = present.len();
    for l in (0..9).filter(|l| lanes & (1 << l) != 0) {
        let bytes = r.take(at, 4 * k)?;
        for (j, &i) in present.iter().enumerate() {
            let v =
                u32::from_le_bytes([bytes[j], bytes[k + j], bytes[2 * k + j], bytes[3 * k + j]]);
            let v = f32::from_bits(v);
            if l < 3 {
                c.offsets[l * 512 + i] = v;
            } else {
                c.causes[(l - 3) * 512 + i] = v;
            }
        }
    }
    Ok(c)
}

/// `a + d`, or `None` past `i32`.
pub(super) fn add3(a: IVec3, d: IVec3) -> Option<IVec3> {
    Some(IVec3::new(a.x.checked_add(d.x)?, a.y.checked_add(d.y)?, a.z.checked_add(d.z)?))
}

pub(super) struct Writer(pub(super) Vec<u8>);

impl Writer {
    pub(super) fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    pub(super) fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub(super) fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub(super) fn f32(&mut self, x: f32) {
        self.u32(x.to_bits());
    }
    pub(super) fn vec3(&mut self, v: Vec3) {
        self.f32(v.x);
        self.f32(v.y);
        self.f32(v.z);
    }
    pub(super) fn var(&mut self, mut x: u64) {
        while x >= 0x80 {
            self.0.push((x as u8) | 0x80);
            x >>= 7;
        }
        self.0.push(x as u8);
    }
    pub(super) fn zig(&mut self, x: i64) {
        self.var(((x << 1) ^ (x >> 63)) as u64);
    }
    pub(super) fn ivec3_delta(&mut self, d: IVec3) {
        self.zig(i64::from(d.x));
        self.zig(i64::from(d.y));
        self.zig(i64::from(d.z));
    }
    pub(super) fn opt_box(&mut self, b: Option<(IVec3, IVec3)>) {
        match b {
            None => self.u8(0),
            Some((lo, hi)) => {
                self.u8(1);
                self.ivec3_delta(lo);
                self.ivec3_delta(hi);
            }
        }
    }
    pub(super) fn boxes(&mut self, b: &[(IVec3, IVec3)]) {
        self.var(b.len() as u64);
        for (lo, hi) in b {
            self.ivec3_delta(*lo);
            self.ivec3_delta(*hi);
        }
    }
    pub(super) fn ron<T: serde::Serialize>(&mut self, v: &T) {
        // dentlab's types always serialise; an empty string would fail to decode, loudly.
        let s = ron::to_string(v).unwrap_or_default();
        self.var(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

pub(super) struct Reader<'a> {
    pub(super) b: &'a [u8],
    pub(super) at: usize,
}

impl<'a> Reader<'a> {
    pub(super) fn bad(&self, at: &str, message: String) -> SnapshotError {
        SnapshotError::new(at, format!("{message} (payload byte {})", self.at))
    }
    pub(super) fn take(&mut self, at: &str, n: usize) -> Result<&'a [u8], SnapshotError> {
        if self.b.len() - self.at < n {
            return Err(self
                .bad(at, format!("cut short: {n} bytes needed, {} left", self.b.len() - self.at)));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub(super) fn u8(&mut self, at: &str) -> Result<u8, SnapshotError> {
        Ok(self.take(at, 1)?[0])
    }
    pub(super) fn u32(&mut self, at: &str) -> Result<u32, SnapshotError> {
        Ok(u32::from_le_bytes(self.take(at, 4)?.try_into().expect("4 bytes")))
    }
    pub(super) fn u64(&mut self, at: &str) -> Result<u64, SnapshotError> {
        Ok(u64::from_le_bytes(self.take(at, 8)?.try_into().expect("8 bytes")))
    }
    pub(super) fn f32(&mut self, at: &str) -> Result<f32, SnapshotError> {
        Ok(f32::from_bits(self.u32(at)?))
    }
    pub(super) fn vec3(&mut self, at: &str) -> Result<Vec3, SnapshotError> {
        Ok(Vec3::new(self.f32(at)?, self.f32(at)?, self.f32(at)?))
    }
    pub(super) fn var(&mut self, at: &str) -> Result<u64, SnapshotError> {
        let mut x = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.u8(at)?;
            let bits = u64::from(b & 0x7f);
            if shift == 63 && bits > 1 {
                break;
            }
            x |= bits << shift;
            if b & 0x80 == 0 {
                return Ok(x);
            }
        }
        Err(self.bad(at, "a varint longer than 64 bits".into()))
    }
    pub(super) fn zig(&mut self, at: &str) -> Result<i64, SnapshotError> {
        let v = self.var(at)?;
        Ok(((v >> 1) as i64) ^ -((v & 1) as i64))
    }
    pub(super) fn i32z(&mut self, at: &str) -> Result<i32, SnapshotError> {
        let v = self.zig(at)?;
        i32::try_from(v).map_err(|_| self.bad(at, format!("{v} is out of range")))
    }
    pub(super) fn ivec3_delta(&mut self, at: &str) -> Result<IVec3, SnapshotError> {
        Ok(IVec3::new(self.i32z(at)?, self.i32z(at)?, self.i32z(at)?))
    }
    pub(super) fn opt_box(&mut self, at: &str) -> Result<Option<(IVec3, IVec3)>, SnapshotError> {
        match self.u8(at)? {
            0 => Ok(None),
            1 => Ok(Some((self.ivec3_delta(at)?, self.ivec3_delta(at)?))),
            x => Err(self.bad(at, format!("flag {x} is not 0 or 1"))),
        }
    }
    /// A count of at most `max` entries, each at least `min_bytes` long in what is left.
    pub(super) fn count(
        &mut self,
        at: &str,
        max: u64,
        min_bytes: u64,
    ) -> Result<usize, SnapshotError> {
        let n = self.var(at)?;
        if n > max {
            return Err(self.bad(at, format!("{n} entries is over the limit of {max}")));
        }
        let left = (self.b.len() - self.at) as u64;
        if n.checked_mul(min_bytes).is_none_or(|need| need > left) {
            return Err(self.bad(at, format!("cut short: {n} entries cannot fit in {left} bytes")));
        }
        Ok(n as usize)
    }
    pub(super) fn boxes(&mut self, at: &str) -> Result<Vec<(IVec3, IVec3)>, SnapshotError> {
        let n = self.count(at, super::MAX_BOXES_PER_GRID as u64, 6)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push((self.ivec3_delta(at)?, self.ivec3_delta(at)?));
        }
        Ok(v)
    }
    pub(super) fn ron<T: serde::de::DeserializeOwned>(
        &mut self,
        at: &str,
    ) -> Result<T, SnapshotError> {
        let left = (self.b.len() - self.at) as u64;
        let n = self.count(at, left, 1)?;
        let bytes = self.take(at, n)?;
        let text = std::str::from_utf8(bytes).map_err(|_| self.bad(at, "not UTF-8 text".into()))?;
        crate::scenario::ron_options().from_str(text).map_err(|e| self.bad(at, format!("{e}")))
    }
}
