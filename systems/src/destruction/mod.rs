//! Trigger 1: a block destroyed by damage pulls in the edges where three neighbours form a
//! corner (spec §3), then the seeded random pass moves its bones (spec §4).
//!
//! - `geometry`: the 12 edges of a block ([`EDGES`]) and where each lies on the bone lattice;
//! - `corners`: the corner tests and the pushes of the edges that pass them
//!   ([`corner_pattern`]);
//! - `templates`: the pattern sums kept per kind of destruction ([`PatternTemplates`]) and the
//!   scratch they live in ([`PatternScratch`]);
//! - `lanes`: the write-back's sums eight lanes at a time (pattern row plus random pass);
//! - here: the system and the entry points ([`destroy_block_bones`], [`destruction_rng`],
//!   [`apply_corner_pattern`]).
//!
//! `systems/tests/destruction_oracle.rs` checks all of it against the rules written plainly.

mod corners;
mod geometry;
mod lanes;
mod templates;

pub use corners::{corner_pattern, edge_qualifies};
pub use geometry::{EDGES, Edge, EdgeGeometry, bone_intensities, edge_geometry};
pub use templates::{KEPT_PATTERN_KINDS, PatternScratch, PatternTemplates};

use crate::rng::{EventRng, StreamKind};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::IVec3;
use lanes::PatternSums;

/// Runs the corner/edge pattern of `block` and adds it to `bones` as it is, with no random
/// pass and no clamp (for tools and tests that want the raw pattern).
pub fn apply_corner_pattern(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    table: &CornerLookup,
    amount_m: f32,
) -> (u16, u32) {
    let mut scratch = PatternScratch::default();
    let result = corner_pattern(grid, block, table, amount_m, &mut scratch);
    let (lo, hi) = scratch.bounds();
    let _ = bones.ensure_box(lo, hi);
    bones.update_box(lo, hi, Trigger::Destruction, |b, v| {
        let push = scratch.get(b);
        *v += push;
        push.length()
    });
    result
}

/// The random stream of one destruction: scenario seed plus (tick, grid, position, size).
pub fn destruction_rng(seed: u64, tick: u64, grid: GridId, block: &Block) -> EventRng {
    EventRng::new(
        seed,
        StreamKind::DestructionRandomPass,
        &[
            tick as i64,
            grid.0 as i64,
            block.min.x as i64,
            block.min.y as i64,
            block.min.z as i64,
            block.size.cells() as i64,
        ],
    )
}

/// Everything one destruction does to the bones (spec §3–§4), in one pass over storage:
/// the pattern's pushes and the random pass (`r̂ · U(lo, hi) · s(n) · M` for every bone of the
/// block, drawn in (z, y, x) order) are summed per bone, added, and each touched bone is
/// clamped to `MaxBoneOffset`, each bone's sum first scaled by its multiplier in `grid`
/// (spec §2). Blocks of a rigid type (`uses_deformation = false`, or multiplier 0) move
/// nothing. Returns (qualified edges, pattern pushes, random writes).
pub fn destroy_block_bones(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    config: &SimulationConfiguration,
    table: &CornerLookup,
    rng: &mut EventRng,
    scratch: &mut PatternScratch,
) -> (u16, u32, u32) {
    // A rigid block (multiplier 0) leaves no pattern; any other block's own multiplier does
    // not scale what it leaves: it has left the grid, so its bones take their surviving
    // owners' multipliers (spec §2).
    if config.block(block.kind).effective_multiplier() == 0.0 {
        return (0, 0, 0);
    }
    let max = config.bone_deformation.max_bone_offset_m;
    let amount = config.cube_grid_deformation.scale(block.size) * max;
    let (mask, pushes) = corner_pattern(grid, block, table, amount, scratch);
    let rd = &config.random_deformation;
    let (lo, hi) = scratch.block_bones;
    let d = hi - lo + IVec3::ONE;
    let count = if rd.max_intensity > 0.0 { (d.x * d.y * d.z) as usize } else { 0 };
    if count > 0 {
        rng.accepted_draws(count, &mut scratch.draws);
    }
    // One pass adds the pattern and the random pass to storage and clamps each bone.
    let (lo, hi) = scratch.bounds;
    let mut sums = PatternSums::new(scratch, rd, amount, count > 0);
    bones.apply_sums(lo, hi, &mut sums, Trigger::Destruction, max, Some(grid));
    (mask, pushes, count as u32)
}

/// The destruction system: takes every block destroyed by damage this tick (already out of
/// its grid, see [`crate::damage::apply_damage`]: blocks destroyed in the same tick count as
/// gone for each other's corner tests), runs their patterns in (grid, z, y, x) order and
/// despawns them. A block removed or ground away after its destruction is gone and runs none.
pub fn destruction_system(
    mut queue: ResMut<DestructionQueue>,
    mut log: ResMut<DestructionLog>,
    config: Res<SimulationConfiguration>,
    seed: Res<ScenarioSeed>,
    tick: Res<SimulationTick>,
    blocks: Query<(&Block, &GridMember)>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut scratch: Local<PatternScratch>,
    mut commands: Commands,
) {
    if queue.0.is_empty() {
        return;
    }
    let mut doomed: Vec<(GridId, Entity, Entity, Block)> = queue
        .0
        .drain(..)
        .filter_map(|e| {
            let (b, g) = blocks.get(e).ok()?;
            let (id, ..) = grids.get(g.0).ok()?;
            Some((*id, g.0, e, *b))
        })
        .collect();
    doomed.sort_by_key(|(id, _, e, b)| (*id, b.min.z, b.min.y, b.min.x, *e));
    doomed.dedup_by_key(|d| d.2);
    // Damage takes destroyed blocks out of their grids when it destroys them; make sure of it
    // before any pattern runs (blocks destroyed in the same tick count as gone).
    for (_, g, e, b) in &doomed {
        let (_, mut grid, _) = grids.get_mut(*g).expect("grid exists");
        if grid.block_at(b.min).is_some_and(|(owner, _)| owner == *e) {
            grid.remove(b.min);
        }
    }
    let table = config.cube_grid_deformation.lookup();
    for (id, g, e, b) in doomed {
        let (_, grid, mut bones) = grids.get_mut(g).expect("grid exists");
        let mut rng = destruction_rng(seed.0, tick.0, id, &b);
        let (mask, pattern, random) =
            destroy_block_bones(&grid, &mut bones, &b, &config, &table, &mut rng, &mut scratch);
        log.0.push(DestructionRecord {
            tick: tick.0,
            grid: id,
            min: b.min,
            cells: b.size.cells(),
            qualified_edges: mask,
            pattern_bone_writes: pattern,
            random_bone_writes: random,
        });
        commands.entity(e).despawn();
    }
}
