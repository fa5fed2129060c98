//! Trigger 2: explosions (spec §5). Damage decays with distance and may destroy blocks
//! (trigger 1 runs for each); the bones of the blocks that survive are pushed away from the
//! centre.

use crate::damage::apply_damage;
use crate::radial::{RadialPush, radial_push};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;

/// The most explosions run in one tick (each costs at most one pass over the grid's blocks
/// and one over the stored bone chunks its box meets, never over its box or the grid's chunk
/// index: see `BoneStorage::box_chunks_mut`). Explosion events beyond it are dropped where they enter
/// the tick (counted in `EventStats::dropped`), and the explosion phase runs no more than
/// this many whatever its queue holds.
pub const MAX_EXPLOSIONS_PER_TICK: usize = 1_024;

/// Counters of this tick's explosions.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExplosionStats {
    /// Explosions run.
    pub explosions: u64,
    /// Blocks damaged.
    pub blocks_damaged: u64,
    /// Blocks destroyed.
    pub blocks_destroyed: u64,
    /// Bones pushed.
    pub bones_moved: u64,
    /// Queued explosions beyond [`MAX_EXPLOSIONS_PER_TICK`], not run.
    pub dropped: u64,
}

/// Runs one explosion on a grid. First every block whose centre lies within `R` takes
/// `damage · f(d / R)` (blocks reaching zero leave the grid and are queued for trigger 1);
/// then every bone within `R` that still belongs to a block moves by
/// `normalize(bone − centre) · S · f(d / R) · MaxBoneOffset`.
pub fn explode(
    e: &Explosion,
    grid: &mut BlockGrid,
    bones: &mut BoneStorage,
    integrity: &mut Query<&mut Integrity>,
    queue: &mut DestructionQueue,
    config: &SimulationConfiguration,
    stats: &mut ExplosionStats,
) {
    stats.explosions += 1;
    let r = e.radius_m;
    if r.is_nan() || r <= 0.0 {
        return;
    }
    // One pass over the grid's blocks, whatever the radius; none for a deformation-only blast
    // (damage 0: `0 · f` is never above 0, no block could be hit).
    let hits: Vec<(Entity, Block, f32)> = if e.damage != 0.0 {
        grid.blocks()
            .filter_map(|(entity, b)| {
                let d = (b.centre_m() - e.centre_m).length();
                let dmg = e.damage * e.falloff.eval(d / r, r);
                (d <= r && dmg > 0.0).then_some((entity, b, dmg))
            })
            .collect()
    } else {
        Vec::new()
    };
    for (entity, b, dmg) in hits {
        let Ok(mut hp) = integrity.get_mut(entity) else {
            continue;
        };
        stats.blocks_damaged += 1;
        if apply_damage(grid, entity, &b, &mut hp, dmg, queue).destroyed {
            stats.blocks_destroyed += 1;
        }
    }
    let max = config.bone_deformation.max_bone_offset_m;
    let push = RadialPush {
        centre_m: e.centre_m,
        radius_m: r,
        amount_m: e.deformation_intensity * max,
        falloff: &e.falloff,
        max_len: max,
        trigger: Trigger::Explosion,
    };
    stats.bones_moved += radial_push(bones, &push, Some(grid)) as u64;
}

/// The explosion phase: every queued explosion, in order.
pub fn explosion_system(
    mut explosions: ResMut<ExplosionQueue>,
    mut queue: ResMut<DestructionQueue>,
    mut stats: ResMut<ExplosionStats>,
    config: Res<SimulationConfiguration>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut integrity: Query<&mut Integrity>,
) {
    *stats = ExplosionStats::default();
    let queued = explosions.0.len();
    explosions.0.truncate(MAX_EXPLOSIONS_PER_TICK);
    stats.dropped = (queued - explosions.0.len()) as u64;
    for e in explosions.0.drain(..) {
        if let Some((_, mut grid, mut bones)) = grids.iter_mut().find(|(id, ..)| **id == e.grid) {
            explode(&e, &mut grid, &mut bones, &mut integrity, &mut queue, &config, &mut stats);
        }
    }
}
