//! Damage to blocks, shared by every trigger.

use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;

/// What one application of damage did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamageOutcome {
    /// The block's integrity reached zero.
    pub destroyed: bool,
    /// Damage beyond what the block had left (0 unless destroyed).
    pub left_over: f32,
}

/// Deals `amount` damage to the block `entity` (`block`, integrity `hp`) of `grid`. A block
/// whose integrity reaches zero is destroyed by damage: it leaves the grid at once, so that
/// everything after it in the tick — later hits, corner tests of other destroyed blocks,
/// "bones of surviving blocks" — sees it gone, and it is queued for its destruction pattern.
pub fn apply_damage(
    grid: &mut BlockGrid,
    entity: Entity,
    block: &Block,
    hp: &mut Integrity,
    amount: f32,
    queue: &mut DestructionQueue,
) -> DamageOutcome {
    if hp.0 <= 0.0 || amount.is_nan() || amount <= 0.0 {
        return DamageOutcome { destroyed: false, left_over: 0.0 };
    }
    if amount < hp.0 {
        hp.0 -= amount;
        return DamageOutcome { destroyed: false, left_over: 0.0 };
    }
    let left_over = amount - hp.0;
    hp.0 = 0.0;
    if grid.block_at(block.min).is_some_and(|(e, _)| e == entity) {
        grid.remove(block.min);
    }
    queue.0.push(entity);
    DamageOutcome { destroyed: true, left_over }
}
