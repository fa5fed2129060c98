//! Scripted and user events, applied first in every tick in the order given.

use crate::damage::apply_damage;
use crate::explosion::MAX_EXPLOSIONS_PER_TICK;
use crate::impact::MAX_IMPACTORS_IN_FLIGHT;
use crate::projectile::MAX_PROJECTILES_IN_FLIGHT;
use crate::repair::repair_block;
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;

/// Counters of what this tick's events did, for summaries.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventStats {
    /// Events that found their target.
    pub applied: u64,
    /// Events whose cell held no block, or that named an unknown grid or projectile type (or
    /// a projectile type whose warhead names an unknown explosion type).
    pub missed: u64,
    /// Blocks removed or ground away (no bone moves).
    pub removed: u64,
    /// Bones moved by repairs.
    pub repaired_bones: u64,
    /// Events dropped at a cap: fires beyond `MAX_PROJECTILES_IN_FLIGHT`, throws beyond
    /// `MAX_IMPACTORS_IN_FLIGHT`, explosions beyond `MAX_EXPLOSIONS_PER_TICK`.
    pub dropped: u64,
}

/// Applies [`PendingEvents`]: block events act at once (damage may destroy, remove and grind
/// take blocks out and move no bone, repair moves bones toward rest); explosions and impacts
/// are queued for their phases; projectiles and impactors are spawned and fly this tick.
/// Events beyond the caps on bodies in flight and explosions per tick are dropped, in order,
/// and counted in [`EventStats::dropped`].
pub fn block_event_system(
    mut pending: ResMut<PendingEvents>,
    mut queue: ResMut<DestructionQueue>,
    mut explosions: ResMut<ExplosionQueue>,
    mut impacts: ResMut<ImpactQueue>,
    mut log: ResMut<DestructionLog>,
    mut stats: ResMut<EventStats>,
    mut spawns: ResMut<SpawnCounter>,
    config: Res<SimulationConfiguration>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut integrity: Query<&mut Integrity>,
    bodies: (Query<(), With<Projectile>>, Query<(), With<Impactor>>),
    mut commands: Commands,
) {
    log.0.clear();
    *stats = EventStats::default();
    // The configuration in force may have changed the block kinds' multipliers (a
    // `Configure` between ticks): the grids' bones take the new ones before anything moves.
    let multipliers = config.kind_multipliers();
    for (_, mut grid, _) in grids.iter_mut() {
        if grid.kind_multipliers() != multipliers.as_slice() {
            grid.set_kind_multipliers(&multipliers);
        }
    }
    let (mut projectiles, mut impactors) = (bodies.0.iter().count(), bodies.1.iter().count());
    for ev in pending.0.drain(..) {
        match ev {
            SimEvent::Block(ev) => {
                let Some((_, mut grid, mut bones)) =
                    grids.iter_mut().find(|(id, ..)| **id == ev.grid)
                else {
                    stats.missed += 1;
                    continue;
                };
                let Some((entity, block)) = grid.block_at(ev.cell) else {
                    stats.missed += 1;
                    continue;
                };
                let Ok(mut hp) = integrity.get_mut(entity) else {
                    stats.missed += 1;
                    continue;
                };
                stats.applied += 1;
                match ev.action {
                    BlockAction::DestroyByDamage => {
                        let all = hp.0;
                        apply_damage(&mut grid, entity, &block, &mut hp, all, &mut queue);
                    }
                    BlockAction::Damage(d) => {
                        apply_damage(&mut grid, entity, &block, &mut hp, d, &mut queue);
                    }
                    BlockAction::Remove => {
                        grid.remove(block.min);
                        commands.entity(entity).despawn();
                        stats.removed += 1;
                    }
                    BlockAction::Grind(amount) => {
                        hp.0 = (hp.0 - amount).max(0.0);
                        if hp.0 == 0.0 {
                            grid.remove(block.min);
                            commands.entity(entity).despawn();
                            stats.removed += 1;
                        }
                    }
                    BlockAction::Repair(fraction) => {
                        stats.repaired_bones += repair_block(&mut bones, &block, fraction) as u64;
                    }
                }
            }
            SimEvent::Explosion(e) => {
                if explosions.0.len() >= MAX_EXPLOSIONS_PER_TICK {
                    stats.dropped += 1;
                    continue;
                }
                explosions.0.push(e)
            }
            SimEvent::Impact(i) => impacts.0.push(i),
            SimEvent::FireProjectile(f) => {
                let Some(def) = config.projectiles.definitions.iter().find(|d| d.name == f.kind)
                else {
                    stats.missed += 1;
                    continue;
                };
                let dir = f.direction.normalize_or_zero();
                let warhead = ProjectileWarhead::resolve(def, &config);
                if dir == glam::Vec3::ZERO || (def.warhead.is_some() && warhead.is_none()) {
                    stats.missed += 1;
                    continue;
                }
                if projectiles >= MAX_PROJECTILES_IN_FLIGHT {
                    stats.dropped += 1;
                    continue;
                }
                projectiles += 1;
                stats.applied += 1;
                spawns.0 += 1;
                commands.spawn(Projectile {
                    id: spawns.0,
                    grid: f.grid,
                    position_m: f.origin_m,
                    velocity_mps: dir * f.speed_mps.unwrap_or(def.speed_mps),
                    damage: def.damage,
                    deformation_coefficient: def.deformation_coefficient,
                    soft_radius_m: def.soft_radius_m,
                    falloff: def.falloff.clone(),
                    travelled_m: 0.0,
                    max_range_m: def.max_range_m,
                    warhead,
                });
            }
            SimEvent::ThrowImpactor(t) => {
                if impactors >= MAX_IMPACTORS_IN_FLIGHT {
                    stats.dropped += 1;
                    continue;
                }
                impactors += 1;
                stats.applied += 1;
                spawns.0 += 1;
                commands.spawn(Impactor::thrown(&t, spawns.0));
            }
        }
    }
}
