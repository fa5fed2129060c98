//! Scripted and user events, applied first in every tick in the order given.

use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;

/// Counters of what this tick's events did, for summaries.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventStats {
    /// Events that found their block.
    pub applied: u64,
    /// Events whose cell held no block (ignored).
    pub missed: u64,
    /// Blocks removed or ground away (no bone moves).
    pub removed: u64,
}

/// Applies [`PendingEvents`]: damage lowers integrity and queues blocks that reach zero for
/// the destruction system; remove and grind take blocks out at once and move no bone.
pub fn block_event_system(
    mut pending: ResMut<PendingEvents>,
    mut queue: ResMut<DestructionQueue>,
    mut log: ResMut<DestructionLog>,
    mut stats: ResMut<EventStats>,
    mut grids: Query<(&GridId, &mut BlockGrid)>,
    mut integrity: Query<&mut Integrity>,
    mut commands: Commands,
) {
    log.0.clear();
    *stats = EventStats::default();
    for ev in pending.0.drain(..) {
        let Some((_, mut grid)) = grids.iter_mut().find(|(id, _)| **id == ev.grid) else {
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
        let damage = match ev.action {
            BlockAction::DestroyByDamage => f32::INFINITY,
            BlockAction::Damage(d) => d,
            BlockAction::Remove | BlockAction::Grind(_) => 0.0,
        };
        match ev.action {
            BlockAction::DestroyByDamage | BlockAction::Damage(_) => {
                if hp.0 > 0.0 {
                    hp.0 = (hp.0 - damage).max(0.0);
                    if hp.0 == 0.0 {
                        queue.0.push(entity);
                    }
                }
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
        }
    }
}
