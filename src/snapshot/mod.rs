//! Exact snapshots: the whole simulation state between two ticks, in memory ([`Snapshot`])
//! and as a versioned binary file (`dentlab-snapshot 1`, described in `docs/snapshots.md`).
//!
//! [`Snapshot::capture`] reads everything a later tick can depend on; [`Snapshot::restore`]
//! builds a fresh simulation from it whose continued run is, hash for hash, the uninterrupted
//! one. [`encode`] and [`decode`] turn it into bytes and back, losslessly (every `f32` by its
//! bits); [`save_state`] writes a file atomically, [`load_state`] reads one back. A file that
//! is cut short, corrupt, of another version or kind, or whose contents do not make a valid
//! world, is an error naming the file and what is wrong: never a panic, never a partly built
//! world.
//!
//! What a tick carries to the next besides the fields here is empty between ticks, or a pure
//! cache (the destruction system's pattern templates):
//! - the explosion, impact and destruction queues are drained within the tick that fills them;
//! - the per-tick statistics (`EventStats`, `ProjectileStats`, `ProjectileHits`,
//!   `ExplosionStats`, `ImpactStats`, `ConstraintStats`, `DestructionLog`) are reset at the
//!   start of the phase that writes them and never read by a later tick;
//! - entity ids: nothing the systems compute depends on them (blocks are processed by
//!   position, bodies by spawn number, grids by [`GridId`]).

mod codec;
mod delta;

pub use delta::{DELTA_MAGIC, apply_delta, encode_delta, is_delta};

pub use codec::{
    COMPRESSION_NONE, COMPRESSION_ZSTD, Compression, DEFAULT_COMPRESSION, SNAPSHOT, ZSTD_LEVEL,
    config_digest, decode, decode_payload, encode, encode_payload, encode_with,
};

use crate::output::{OutputError, write_atomic};
use crate::scenario::{MAX_REPLAY_BYTES, ScenarioError, read_file_bytes};
use bevy_ecs::prelude::*;
use dentlab_components::config::FieldIssue;
use dentlab_components::limits;
use dentlab_components::placement::GridPlacement;
use dentlab_systems::constraints::AppliedBoneLimits;
use dentlab_systems::prelude::*;
use glam::IVec3;
use std::path::{Path, PathBuf};

/// The largest snapshot file read (1 GiB, as replays).
pub const MAX_SNAPSHOT_FILE_BYTES: u64 = MAX_REPLAY_BYTES;

/// The most touched or settled boxes one grid of a snapshot may carry.
pub const MAX_BOXES_PER_GRID: usize = 1 << 20;

/// The largest tick (and spawn counter) a snapshot may hold, far beyond any run
/// ([`limits::MAX_TICKS`]) yet with room to count on without overflowing.
pub const MAX_SNAPSHOT_TICK: u64 = 1 << 62;

/// A whole simulation state between ticks, in canonical order (grids by [`GridId`], blocks
/// by (z, y, x), bone chunks by chunk coordinate (z, y, x), bodies by spawn number), so two
/// snapshots can be compared field by field.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Ticks simulated so far ([`SimulationTick`]): the next tick to run is this one.
    pub tick: u64,
    /// The scenario's seed ([`ScenarioSeed`]).
    pub seed: u64,
    /// The last spawn number handed out ([`SpawnCounter`]).
    pub spawn_counter: u64,
    /// The fixed step in seconds ([`FixedStep`]).
    pub fixed_step: f32,
    /// The configuration in force.
    pub config: SimulationConfiguration,
    /// The bone limits the last constraint pass enforced ([`AppliedBoneLimits`]): a
    /// configuration that tightens them re-clamps every bone on its first tick.
    pub applied_limits: Option<(f32, f32)>,
    /// Every grid, by id.
    pub grids: Vec<GridState>,
    /// Projectiles in flight, by spawn number.
    pub projectiles: Vec<Projectile>,
    /// Thrown bodies in flight, by spawn number.
    pub impactors: Vec<Impactor>,
    /// Events queued for the next tick ([`PendingEvents`]), in order.
    pub pending: Vec<SimEvent>,
}

/// One grid: its blocks, its bones and what its storage remembers.
#[derive(Clone, Debug, PartialEq)]
pub struct GridState {
    /// Its id.
    pub id: GridId,
    /// Its blocks, sorted by minimum cell (z, y, x).
    pub blocks: Vec<BlockState>,
    /// The box of every cell a block has covered ([`BlockGrid::cell_bounds`]: removals do not
    /// shrink it, and walks through the grid clip to it).
    pub cell_bounds: Option<(IVec3, IVec3)>,
    /// The block kinds' deformation multipliers the grid last applied, by kind id.
    pub kind_multipliers: Vec<f32>,
    /// The bone storage's chunk index box ([`BoneStorage::chunk_box`]): touched boxes are
    /// clipped to it.
    pub chunk_box: Option<(IVec3, IVec3)>,
    /// Every stored bone chunk's coordinate, at rest or not, in (z, y, x) order.
    pub stored_chunks: Vec<IVec3>,
    /// The stored chunks with any bone off rest or any attribution (any value whose bits
    /// are not zero), in (z, y, x) order.
    pub chunks: Vec<ChunkState>,
    /// Bone boxes written since the last no-inversion pass (empty between ticks: the pass
    /// drains it).
    pub touched: Vec<(IVec3, IVec3)>,
    /// The boxes the last no-inversion pass wrote (views follow them).
    pub settled: Vec<(IVec3, IVec3)>,
    /// Where the grid sits in the world ([`GridPlacement`]; the identity for a grid without
    /// one, and then not written: such a snapshot's bytes are those of format version 1).
    pub placement: GridPlacement,
}

/// One block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockState {
    /// Its minimum cell.
    pub min: IVec3,
    /// Its type: an index into the configuration's `blocks`.
    pub kind: BlockKindId,
    /// Its edge (the type's size).
    pub size: BlockSize,
    /// Its remaining hit points.
    pub integrity: f32,
}

/// One stored chunk of 8³ bones with its attribution.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkState {
    /// Its chunk coordinate (bone / 8, rounded down).
    pub coord: IVec3,
    /// The offsets: x plane, y plane, z plane, 512 values each in local (z, y, x) order.
    pub offsets: Vec<f32>,
    /// The attribution: per trigger kind (`Trigger::ALL` order) the summed push lengths, then
    /// the last-trigger codes; 512 values each.
    pub causes: Vec<f32>,
}

impl ChunkState {
    /// The offset of local bone `i` (`(z·8 + y)·8 + x`).
    pub fn offset(&self, i: usize) -> glam::Vec3 {
        glam::Vec3::new(self.offsets[i], self.offsets[512 + i], self.offsets[1024 + i])
    }

    /// Whether local bone `i` is off rest or has any attribution (any bits set).
    pub fn is_deformed(&self, i: usize) -> bool {
        (0..3).any(|l| self.offsets[l * 512 + i].to_bits() != 0)
            || (0..6).any(|l| self.causes[l * 512 + i].to_bits() != 0)
    }
}

/// A snapshot that could not be read or restored: the file (when there is one), where in
/// it (a field path or a byte offset) and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{at}: {message}", .path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
pub struct SnapshotError {
    /// The file, when the snapshot came from one.
    pub path: Option<PathBuf>,
    /// Where: a field path (`grids[0].blocks[12].kind`) or `byte N`.
    pub at: String,
    /// What is wrong, and what was expected.
    pub message: String,
}

impl SnapshotError {
    /// An error at `at` (no file yet).
    pub fn new(at: impl Into<String>, message: impl Into<String>) -> Self {
        Self { path: None, at: at.into(), message: message.into() }
    }

    /// The same error, naming the file it came from.
    pub fn in_file(mut self, path: &Path) -> Self {
        self.path = Some(path.to_path_buf());
        self
    }
}

impl From<SnapshotError> for ScenarioError {
    fn from(e: SnapshotError) -> Self {
        let path = e.path.clone().unwrap_or_default();
        if e.at == "file" {
            return ScenarioError::Io { path, message: e.message };
        }
        ScenarioError::Invalid { path, issues: vec![FieldIssue { path: e.at, message: e.message }] }
    }
}

impl Snapshot {
    /// The state of `sim` now (between ticks).
    pub fn capture(sim: &mut Simulation) -> Snapshot {
        let world = &mut sim.world;
        let mut grids: Vec<(GridId, Entity)> =
            world.query::<(Entity, &GridId)>().iter(world).map(|(e, id)| (*id, e)).collect();
        grids.sort();
        let mut blocks: Vec<(Entity, BlockState)> = world
            .query::<(&GridMember, &Block, &Integrity)>()
            .iter(world)
            .map(|(g, b, i)| {
                (g.0, BlockState { min: b.min, kind: b.kind, size: b.size, integrity: i.0 })
            })
            .collect();
        blocks.sort_by_key(|(g, b)| (*g, b.min.z, b.min.y, b.min.x));
        let mut out = Vec::with_capacity(grids.len());
        for (id, e) in grids {
            let lo = blocks.partition_point(|(g, _)| *g < e);
            let hi = blocks.partition_point(|(g, _)| *g <= e);
            let mine: Vec<BlockState> = blocks[lo..hi].iter().map(|(_, b)| *b).collect();
            let grid = world.get::<BlockGrid>(e).expect("a grid has its occupancy");
            let placement = world.get::<GridPlacement>(e).copied().unwrap_or_default();
            let bones = world.get::<BoneStorage>(e).expect("a grid has its bones");
            let mut stored: Vec<IVec3> = bones.chunk_coords().to_vec();
            stored.sort_by_key(|c| (c.z, c.y, c.x));
            let chunks = stored
                .iter()
                .filter_map(|&c| {
                    let (o, k) = bones.chunk_state(c)?;
                    let any = o.iter().chain(k).any(|v| v.to_bits() != 0);
                    any.then(|| ChunkState { coord: c, offsets: o.to_vec(), causes: k.to_vec() })
                })
                .collect();
            out.push(GridState {
                id,
                blocks: mine,
                cell_bounds: grid.cell_bounds(),
                kind_multipliers: grid.kind_multipliers().to_vec(),
                chunk_box: bones.chunk_box(),
                stored_chunks: stored,
                chunks,
                touched: bones.touched().to_vec(),
                settled: bones.no_inversion_writes().to_vec(),
                placement,
            });
        }
        let mut projectiles: Vec<Projectile> =
            world.query::<&Projectile>().iter(world).cloned().collect();
        projectiles.sort_by_key(|p| p.id);
        let mut impactors: Vec<Impactor> =
            world.query::<&Impactor>().iter(world).cloned().collect();
        impactors.sort_by_key(|i| i.id);
        Snapshot {
            tick: world.resource::<SimulationTick>().0,
            seed: world.resource::<ScenarioSeed>().0,
            spawn_counter: world.resource::<SpawnCounter>().0,
            fixed_step: world.resource::<FixedStep>().0,
            config: world.resource::<SimulationConfiguration>().clone(),
            applied_limits: world.get_resource::<AppliedBoneLimits>().and_then(|a| a.0),
            grids: out,
            projectiles,
            impactors,
            pending: world.resource::<PendingEvents>().0.clone(),
        }
    }

    /// Every problem that would keep this snapshot from being a valid world, checked before
    /// anything is built: the configuration (as a scenario's), every value against
    /// [`limits`], blocks of known types inside the coordinate limits, bone chunks a grid can
    /// hold, bodies and queued events as the simulation would take them.
    pub fn check(&self) -> Result<(), SnapshotError> {
        let bad = |at: String, message: String| Err(SnapshotError::new(at, message));
        if let Err(e) = self.config.validate() {
            let i = &e.0[0];
            return bad(format!("config.{}", i.path), i.message.clone());
        }
        if self.tick > MAX_SNAPSHOT_TICK {
            return bad(
                "tick".into(),
                format!("{} is over the limit of {MAX_SNAPSHOT_TICK}", self.tick),
            );
        }
        if self.spawn_counter > MAX_SNAPSHOT_TICK {
            return bad(
                "spawn_counter".into(),
                format!("{} is over the limit of {MAX_SNAPSHOT_TICK}", self.spawn_counter),
            );
        }
        if !(self.fixed_step.is_finite() && (0.001..=1.0).contains(&self.fixed_step)) {
            return bad(
                "fixed_step".into(),
                format!("{:?} must be 1 / tick rate, a tick rate of 1..=1000", self.fixed_step),
            );
        }
        if let Some((m, g)) = self.applied_limits
            && !(m.is_finite() && m > 0.0 && g.is_finite() && g >= 0.0)
        {
            return bad(
                "applied_limits".into(),
                format!("({m:?}, {g:?}) must be a positive offset and a gap of at least 0"),
            );
        }
        let mut issues = Vec::new();
        limits::count(&mut issues, "grids", self.grids.len(), limits::MAX_GRIDS);
        let blocks: u64 = self.grids.iter().map(|g| g.blocks.len() as u64).sum();
        if blocks > limits::MAX_BLOCKS {
            return bad(
                "grids".into(),
                format!("{blocks} blocks is over the limit of {}", limits::MAX_BLOCKS),
            );
        }
        let chunks: u64 = self.grids.iter().map(|g| g.stored_chunks.len() as u64).sum();
        if chunks > limits::MAX_SNAPSHOT_BONE_CHUNKS {
            return bad(
                "grids".into(),
                format!(
                    "{chunks} stored bone chunks is over the limit of {}",
                    limits::MAX_SNAPSHOT_BONE_CHUNKS
                ),
            );
        }
        for (gi, g) in self.grids.iter().enumerate() {
            if gi > 0 && self.grids[gi - 1].id >= g.id {
                return bad(
                    format!("grids[{gi}].id"),
                    "grids must be in increasing id order".into(),
                );
            }
            self.check_grid(gi, g)?;
        }
        limits::count(&mut issues, "pending", self.pending.len(), limits::MAX_EVENTS);
        for (i, e) in self.pending.iter().enumerate() {
            e.check(&self.config, &format!("pending[{i}]"), &mut issues);
        }
        if let Some(i) = issues.first() {
            return bad(i.path.clone(), i.message.clone());
        }
        check_bodies(self)
    }

    fn check_grid(&self, gi: usize, g: &GridState) -> Result<(), SnapshotError> {
        let bad = |at: String, message: String| Err(SnapshotError::new(at, message));
        let at = |f: &str| format!("grids[{gi}].{f}");
        let mut issues = Vec::new();
        let lim = IVec3::splat(limits::MAX_COORD);
        for (bi, b) in g.blocks.iter().enumerate() {
            let far = b.min.saturating_add(IVec3::splat(b.size.cells() - 1));
            // The checks below, without making a field path for a block that passes them.
            let key = |m: IVec3| (m.z, m.y, m.x);
            let fine = b.min.cmpge(-lim).all()
                && far.cmple(lim).all()
                && self.config.blocks.get(b.kind.0 as usize).is_some_and(|d| d.size == b.size)
                && b.integrity.is_finite()
                && b.integrity > 0.0
                && b.integrity <= limits::MAX_AMOUNT
                && (bi == 0 || key(g.blocks[bi - 1].min) < key(b.min));
            if fine {
                continue;
            }
            let path = at(&format!("blocks[{bi}]"));
            limits::cell(&mut issues, &limits::join(&path, "min"), b.min.to_array());
            limits::cell(&mut issues, &limits::join(&path, "min"), far.to_array());
            match self.config.blocks.get(b.kind.0 as usize) {
                None => {
                    return bad(
                        limits::join(&path, "kind"),
                        format!(
                            "block type {} is not one of the configuration's {} types",
                            b.kind.0,
                            self.config.blocks.len()
                        ),
                    );
                }
                Some(d) if d.size != b.size => {
                    return bad(
                        limits::join(&path, "size"),
                        format!("{} does not match type {:?}'s size {}", b.size, d.name, d.size),
                    );
                }
                Some(_) => {}
            }
            limits::integrity(&mut issues, &limits::join(&path, "integrity"), b.integrity);
            if bi > 0 {
                let p = g.blocks[bi - 1].min;
                if (p.z, p.y, p.x) >= (b.min.z, b.min.y, b.min.x) {
                    return bad(path, "blocks must be in increasing (z, y, x) order".into());
                }
            }
            if let Some(i) = issues.first() {
                return bad(i.path.clone(), i.message.clone());
            }
        }
        // A grid placed as far out as its cells may reach (0.25 m a cell), as a scenario's.
        let far = limits::MAX_COORD as f32 * 0.25;
        for (i, v) in g.placement.translation_m.to_array().into_iter().enumerate() {
            limits::in_range(
                &mut issues,
                &at(&format!("placement.translation_m.{i}")),
                v,
                -far,
                far,
            );
        }
        if let Some((lo, hi)) = g.cell_bounds {
            limits::cell(&mut issues, &at("cell_bounds"), lo.to_array());
            limits::cell(&mut issues, &at("cell_bounds"), hi.to_array());
        }
        limits::count(
            &mut issues,
            &at("kind_multipliers"),
            g.kind_multipliers.len(),
            limits::MAX_TYPES,
        );
        for (k, m) in g.kind_multipliers.iter().enumerate() {
            limits::unit(&mut issues, &at(&format!("kind_multipliers[{k}]")), *m);
        }
        if let Some(i) = issues.first() {
            return bad(i.path.clone(), i.message.clone());
        }
        // Bone chunks: inside the lattice the coordinate limits allow, inside the chunk box,
        // canonical order, and data only for stored chunks.
        let lim = (limits::MAX_COORD >> 5) + 1;
        let in_lattice = |c: IVec3| c.abs().cmple(IVec3::splat(lim)).all();
        if let Some((lo, hi)) = g.chunk_box {
            if !in_lattice(lo) || !in_lattice(hi) || lo.cmpgt(hi).any() {
                return bad(
                    at("chunk_box"),
                    format!("{lo}..={hi} is not a chunk box within ±{lim}"),
                );
            }
            let d = (hi - lo + IVec3::ONE).as_i64vec3();
            if d.x * d.y * d.z > dentlab_components::chunked::MAX_INDEX_ENTRIES as i64 {
                return bad(at("chunk_box"), "holds more chunks than a chunk index may".into());
            }
        } else if !g.stored_chunks.is_empty() {
            return bad(at("chunk_box"), "missing: the grid stores bone chunks".into());
        }
        let key = |c: &IVec3| (c.z, c.y, c.x);
        for (ci, &c) in g.stored_chunks.iter().enumerate() {
            let inside = g.chunk_box.is_some_and(|(lo, hi)| c.cmpge(lo).all() && c.cmple(hi).all());
            if !inside {
                return bad(
                    at(&format!("stored_chunks[{ci}]")),
                    format!("chunk {c} is outside the chunk box"),
                );
            }
            if ci > 0 && key(&g.stored_chunks[ci - 1]) >= key(&c) {
                return bad(
                    at(&format!("stored_chunks[{ci}]")),
                    "chunks must be in increasing (z, y, x) order".into(),
                );
            }
        }
        for (ci, c) in g.chunks.iter().enumerate() {
            let path = at(&format!("chunks[{ci}]"));
            if g.stored_chunks.binary_search_by_key(&key(&c.coord), key).is_err() {
                return bad(path, format!("bone chunk {} is not a stored chunk", c.coord));
            }
            if ci > 0 && key(&g.chunks[ci - 1].coord) >= key(&c.coord) {
                return bad(path, "chunks must be in increasing (z, y, x) order".into());
            }
            if c.offsets.len() != BoneStorage::CHUNK_OFFSET_VALUES
                || c.causes.len() != BoneStorage::CHUNK_CAUSE_VALUES
            {
                return bad(
                    path,
                    "a chunk holds 3 × 512 offsets and 6 × 512 attribution values".into(),
                );
            }
            let max = self.config.bone_deformation.max_bone_offset_m;
            for i in 0..512 {
                let v = c.offset(i);
                if !v.is_finite() || v.length() > max * 1.0001 {
                    let b =
                        c.coord * 8 + IVec3::new(i as i32 & 7, (i as i32 >> 3) & 7, i as i32 >> 6);
                    return bad(
                        format!("{path}.offsets"),
                        format!(
                            "bone {b}: offset {v} is not finite or longer than MaxBoneOffset {max} m"
                        ),
                    );
                }
            }
            if let Some(v) = c.causes.iter().find(|v| !v.is_finite() || **v < 0.0) {
                return bad(
                    format!("{path}.causes"),
                    format!("{v:?} must be a finite length or code ≥ 0"),
                );
            }
        }
        for (name, boxes) in [("touched", &g.touched), ("settled", &g.settled)] {
            limits::count(&mut issues, &at(name), boxes.len(), MAX_BOXES_PER_GRID);
            // What storage can hold, widened by one bone: all a log ever records.
            let ok = |b: &(IVec3, IVec3)| {
                g.chunk_box.is_some_and(|(lo, hi)| {
                    let slo = lo * 8 - IVec3::ONE;
                    let shi = hi * 8 + IVec3::splat(8);
                    b.0.cmple(b.1).all() && b.0.cmpge(slo).all() && b.1.cmple(shi).all()
                })
            };
            if let Some(i) = boxes.iter().position(|b| !ok(b)) {
                return bad(
                    at(&format!("{name}[{i}]")),
                    "a bone box must lie within the grid's storage".into(),
                );
            }
            if let Some(i) = issues.first() {
                return bad(i.path.clone(), i.message.clone());
            }
        }
        Ok(())
    }

    /// A fresh simulation in this state: its continued run is, tick for tick, the run this
    /// snapshot was captured from. The snapshot is checked whole first ([`Self::check`]), so a
    /// snapshot that cannot be restored builds nothing.
    pub fn restore(&self) -> Result<Simulation, SnapshotError> {
        self.check()?;
        let mut sim = Simulation::new(self.config.clone(), self.seed);
        let w = &mut sim.world;
        w.insert_resource(SimulationTick(self.tick));
        w.insert_resource(SpawnCounter(self.spawn_counter));
        w.insert_resource(FixedStep(self.fixed_step));
        w.insert_resource(AppliedBoneLimits(self.applied_limits));
        w.insert_resource(PendingEvents(self.pending.clone()));
        for (gi, g) in self.grids.iter().enumerate() {
            let at = |f: &str| format!("grids[{gi}].{f}");
            let e = sim.spawn_grid(g.id);
            let too_far = |f: &str, err: dentlab_components::chunked::VolumeTooLarge| {
                SnapshotError::new(at(f), err.to_string())
            };
            if let Some((lo, hi)) = g.chunk_box {
                let mut bones = sim.world.get_mut::<BoneStorage>(e).expect("grid");
                bones.reserve_chunk_box(lo, hi).map_err(|x| too_far("chunk_box", x))?;
            }
            // The blocks' entities in one batch, their bones' storage, then all of them into
            // the grid's occupancy at once (which refuses an overlap): what `spawn_block` does
            // per block, with the first refusal in block order reported as it would be.
            let entities: Vec<Entity> = sim
                .world
                .spawn_batch(g.blocks.iter().map(|b| {
                    (
                        Block { min: b.min, size: b.size, kind: b.kind },
                        Integrity(b.integrity),
                        GridMember(e),
                    )
                }))
                .collect();
            let placed: Vec<(Entity, Block)> = (g.blocks.iter().zip(&entities))
                .map(|(b, &be)| (be, Block { min: b.min, size: b.size, kind: b.kind }))
                .collect();
            let multipliers = self.config.kind_multipliers();
            let mut ent = sim.world.entity_mut(e);
            let mut bones = ent.get_mut::<BoneStorage>().expect("grid");
            let stored = placed.iter().enumerate().find_map(|(bi, (_, block))| {
                bones.ensure_block(block).err().map(|x| (bi, PlaceError::from(x)))
            });
            let fits = stored.as_ref().map_or(placed.len(), |(bi, _)| *bi);
            let mut grid = ent.get_mut::<BlockGrid>().expect("grid");
            grid.set_kind_multipliers(&multipliers);
            if let Some((bi, x)) = grid.insert_many(&placed[..fits]).err().or(stored) {
                return Err(SnapshotError::new(at(&format!("blocks[{bi}]")), x.to_string()));
            }
            let mut bones = ent.get_mut::<BoneStorage>().expect("grid");
            for (ci, &c) in g.stored_chunks.iter().enumerate() {
                bones.ensure_chunk(c).map_err(|x| too_far(&format!("stored_chunks[{ci}]"), x))?;
            }
            for (ci, c) in g.chunks.iter().enumerate() {
                bones
                    .write_chunk(c.coord, &c.offsets, &c.causes)
                    .map_err(|x| too_far(&format!("chunks[{ci}]"), x))?;
            }
            bones.set_touched(g.touched.clone());
            bones.set_no_inversion_writes(g.settled.clone());
            let mut grid = ent.get_mut::<BlockGrid>().expect("grid");
            grid.set_cell_bounds(g.cell_bounds);
            grid.set_kind_multipliers(&g.kind_multipliers);
            if !g.placement.is_identity() {
                ent.insert(g.placement);
            }
        }
        for p in &self.projectiles {
            sim.world.spawn(p.clone());
        }
        for i in &self.impactors {
            sim.world.spawn(i.clone());
        }
        Ok(sim)
    }

    /// Bones off rest or with any attribution, over every grid.
    pub fn deformed_bones(&self) -> u64 {
        let per_chunk = |c: &ChunkState| (0..512).filter(|&i| c.is_deformed(i)).count() as u64;
        self.grids.iter().flat_map(|g| &g.chunks).map(per_chunk).sum()
    }

    /// Blocks over every grid.
    pub fn block_count(&self) -> u64 {
        self.grids.iter().map(|g| g.blocks.len() as u64).sum()
    }

    /// The longest bone offset, metres.
    pub fn largest_offset_m(&self) -> f32 {
        let chunks = self.grids.iter().flat_map(|g| &g.chunks);
        chunks.flat_map(|c| (0..512).map(|i| c.offset(i).length())).fold(0.0, f32::max)
    }
}

fn check_bodies(s: &Snapshot) -> Result<(), SnapshotError> {
    use dentlab_systems::impact::MAX_IMPACTORS_IN_FLIGHT;
    use dentlab_systems::projectile::MAX_PROJECTILES_IN_FLIGHT;
    let mut issues = Vec::new();
    limits::count(&mut issues, "projectiles", s.projectiles.len(), MAX_PROJECTILES_IN_FLIGHT);
    limits::count(&mut issues, "impactors", s.impactors.len(), MAX_IMPACTORS_IN_FLIGHT);
    let mut last = None;
    for (i, p) in s.projectiles.iter().enumerate() {
        let f = |n: &str| format!("projectiles[{i}].{n}");
        if last.is_some_and(|l| l >= p.id) || p.id > s.spawn_counter {
            issues.push(FieldIssue {
                path: f("id"),
                message: "spawn numbers must increase and be at most the spawn counter (the last number handed out)".into(),
            });
        }
        last = Some(p.id);
        limits::metres(&mut issues, &f("position_m"), p.position_m.to_array());
        if !(p.velocity_mps.is_finite() && p.velocity_mps.length() <= limits::MAX_SPEED_MPS * 1.001)
        {
            issues.push(FieldIssue {
                path: f("velocity_mps"),
                message: format!("must be finite and at most {} m/s", limits::MAX_SPEED_MPS),
            });
        }
        limits::amount(&mut issues, &f("damage"), p.damage);
        limits::unit(&mut issues, &f("deformation_coefficient"), p.deformation_coefficient);
        limits::dent_radius(&mut issues, &f("soft_radius_m"), p.soft_radius_m);
        limits::falloff(&mut issues, &f("falloff"), &p.falloff);
        limits::in_range(&mut issues, &f("travelled_m"), p.travelled_m, 0.0, f32::MAX);
        limits::range(&mut issues, &f("max_range_m"), p.max_range_m);
        if let Some(w) = &p.warhead {
            limits::explosion_radius(&mut issues, &f("warhead.radius_m"), w.radius_m);
            limits::amount(&mut issues, &f("warhead.damage"), w.damage);
            limits::unit(&mut issues, &f("warhead.deformation_intensity"), w.deformation_intensity);
            limits::falloff(&mut issues, &f("warhead.falloff"), &w.falloff);
            if let Fuse::Distance(m) = w.fuse {
                limits::range(&mut issues, &f("warhead.fuse"), m);
            }
        }
    }
    let mut last = None;
    for (i, b) in s.impactors.iter().enumerate() {
        let f = |n: &str| format!("impactors[{i}].{n}");
        if last.is_some_and(|l| l >= b.id) || b.id > s.spawn_counter {
            issues.push(FieldIssue {
                path: f("id"),
                message: "spawn numbers must increase and be at most the spawn counter (the last number handed out)".into(),
            });
        }
        last = Some(b.id);
        limits::metres(&mut issues, &f("position_m"), b.position_m.to_array());
        limits::throw_velocity(&mut issues, &f("velocity_mps"), b.velocity_mps.to_array());
        limits::mass(&mut issues, &f("mass_kg"), b.mass_kg);
        limits::throw_radius(&mut issues, &f("radius_m"), b.radius_m);
        limits::unit(&mut issues, &f("restitution"), b.restitution);
    }
    match issues.first() {
        None => Ok(()),
        Some(i) => Err(SnapshotError::new(i.path.clone(), i.message.clone())),
    }
}

/// Writes `snapshot` to `path` atomically (a temporary file renamed into place: a reader
/// never sees half a file); returns the bytes written.
pub fn save_state(path: &Path, snapshot: &Snapshot) -> Result<u64, OutputError> {
    let bytes = encode(snapshot);
    write_atomic(path, &bytes)?;
    Ok(bytes.len() as u64)
}

/// Reads a snapshot file (at most [`MAX_SNAPSHOT_FILE_BYTES`], a regular file): every error
/// names the file.
pub fn load_state(path: &Path) -> Result<Snapshot, SnapshotError> {
    let bytes = read_file_bytes(path, MAX_SNAPSHOT_FILE_BYTES).map_err(|e| match e {
        ScenarioError::Io { message, .. } => SnapshotError::new("file", message).in_file(path),
        other => SnapshotError::new("file", other.to_string()).in_file(path),
    })?;
    let snapshot = decode(&bytes).map_err(|e| e.in_file(path))?;
    snapshot.check().map_err(|e| e.in_file(path))?;
    Ok(snapshot)
}

/// What `dentlab run SNAPSHOT` prints: the world's summary and the file's size.
pub fn summary_text(path: &Path, s: &Snapshot, file_bytes: u64) -> String {
    let deformed = s.deformed_bones();
    let name = if s.config == SimulationConfiguration::standard() {
        "standard".to_string()
    } else {
        format!("custom, digest {:#018x}", config_digest(&s.config))
    };
    let per_bone = if deformed == 0 {
        "no deformed bone".to_string()
    } else {
        format!("{:.1} bytes per deformed bone", file_bytes as f64 / deformed as f64)
    };
    let mut out = format!(
        "{}: snapshot at tick {}, seed {}, {} grid(s), {} block(s), {} deformed bone(s), \
         largest offset {:.4} m\n",
        path.display(),
        s.tick,
        s.seed,
        s.grids.len(),
        s.block_count(),
        deformed,
        s.largest_offset_m()
    );
    out += &format!(
        "  in flight: {} projectile(s), {} thrown bod(ies); {} event(s) queued\n",
        s.projectiles.len(),
        s.impactors.len(),
        s.pending.len()
    );
    out += &format!("  configuration: {name}; tick rate {:.0}/s\n", 1.0 / f64::from(s.fixed_step));
    out += &format!("  file: {file_bytes} bytes, {per_bone}\n");
    out
}

/// Runs `loaded` (with `opts`' seed) to tick `at` and saves its state to `path`; returns the
/// snapshot and the bytes written. `at` is counted like the scenario's ticks (from its start).
pub fn save_scenario_state(
    loaded: &crate::scenario::LoadedScenario,
    opts: &crate::runner::RunOptions,
    at: u64,
    path: &Path,
) -> Result<(Snapshot, u64), String> {
    let mut built =
        crate::scenario::build_simulation(loaded, opts.seed).map_err(|e| e.to_string())?;
    built.run(at, |_, _| {});
    let snap = Snapshot::capture(&mut built.sim);
    let n = save_state(path, &snap).map_err(|e| e.to_string())?;
    Ok((snap, n))
}

/// Whether `bytes` start like a snapshot file (`dentlab-snapshot `), whatever its version.
pub fn looks_like_snapshot(bytes: &[u8]) -> bool {
    bytes.starts_with(b"dentlab-snapshot ")
}
