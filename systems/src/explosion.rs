//! Trigger 2: explosions (spec §5). Damage decays with distance and may destroy blocks
//! (trigger 1 runs for each); the bones of the blocks that survive are pushed away from the
//! centre.

use crate::damage::{apply_damage, damage_outcome};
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
            .filter_map(|(entity, b)| explosion_damage_to(e, &b).map(|dmg| (entity, b, dmg)))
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

/// The damage explosion `e` deals block `b`: `damage · f(d / R)` for a block whose centre lies
/// within `R` (`d` its distance from the centre), `None` for one it does not damage (beyond
/// `R`, or no damage above 0 there).
pub fn explosion_damage_to(e: &Explosion, b: &Block) -> Option<f32> {
    let r = e.radius_m;
    let d = (b.centre_m() - e.centre_m).length();
    let dmg = e.damage * e.falloff.eval(d / r, r);
    (d <= r && dmg > 0.0).then_some(dmg)
}

/// A pure query: the blocks of `grid` explosion `e` would destroy, by [`explode`]'s own test
/// (a block of integrity `integrity(entity)` destroyed by [`explosion_damage_to`] through
/// [`damage_outcome`]), in the grid's block order. One pass over the grid's blocks, none for
/// a radius that is not above 0 or a blast without damage; nothing is changed.
pub fn explosion_destroys(
    e: &Explosion,
    grid: &BlockGrid,
    integrity: impl Fn(Entity) -> Option<f32>,
) -> Vec<Block> {
    let r = e.radius_m;
    if r.is_nan() || r <= 0.0 || e.damage == 0.0 {
        return Vec::new();
    }
    grid.blocks()
        .filter(|(entity, b)| {
            explosion_damage_to(e, b).is_some_and(|dmg| {
                integrity(*entity).is_some_and(|hp| damage_outcome(hp, dmg).0.destroyed)
            })
        })
        .map(|(_, b)| b)
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{IVec3, Vec3};

    #[test]
    fn an_explosion_destroys_the_blocks_whose_damage_reaches_their_integrity() {
        // 1-cell blocks along +x with centres at x = 0.125, 1.125, 2.125, 3.125 m; a linear
        // blast of 100 at x = 0.125 m, radius 2 m: damage 100, 50, 0 (d = R: f = 0) and
        // none (beyond R). At integrity 50 the first two go, the third is not damaged at all.
        let mut g = BlockGrid::new();
        for (i, x) in [0, 4, 8, 12].into_iter().enumerate() {
            let e = Entity::from_raw_u32(i as u32 + 1).expect("entity");
            let b =
                Block { min: IVec3::new(x, 0, 0), size: BlockSize::Quarter, kind: BlockKindId(0) };
            g.insert(e, b).expect("free");
        }
        let e = Explosion {
            grid: GridId(0),
            centre_m: Vec3::splat(0.125),
            radius_m: 2.0,
            damage: 100.0,
            deformation_intensity: 0.5,
            falloff: Falloff::Linear,
        };
        let at = |x: i32| Block {
            min: IVec3::new(x, 0, 0),
            size: BlockSize::Quarter,
            kind: BlockKindId(0),
        };
        assert_eq!(explosion_damage_to(&e, &at(0)), Some(100.0));
        assert_eq!(explosion_damage_to(&e, &at(4)), Some(50.0));
        assert_eq!(explosion_damage_to(&e, &at(8)), None);
        assert_eq!(explosion_damage_to(&e, &at(12)), None);
        let mins: Vec<IVec3> =
            explosion_destroys(&e, &g, |_| Some(50.0)).iter().map(|b| b.min).collect();
        assert_eq!(mins, vec![IVec3::new(0, 0, 0), IVec3::new(4, 0, 0)]);
        // At 60 only the centre block goes; a deformation-only blast destroys nothing.
        assert_eq!(explosion_destroys(&e, &g, |_| Some(60.0)).len(), 1);
        let soft = Explosion { damage: 0.0, ..e };
        assert!(explosion_destroys(&soft, &g, |_| Some(1.0)).is_empty());
    }
}
