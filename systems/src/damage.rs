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
    let (outcome, left) = damage_outcome(hp.0, amount);
    hp.0 = left;
    if !outcome.destroyed {
        return outcome;
    }
    if grid.block_at(block.min).is_some_and(|(e, _)| e == entity) {
        grid.remove(block.min);
    }
    queue.0.push(entity);
    outcome
}

/// What `amount` damage does to a block with `integrity` left, and the integrity after it
/// (the rule [`apply_damage`] applies; a pure query for previews): a block already at zero,
/// or damage that is not above zero, changes nothing; damage below the integrity takes that
/// much off; damage at or above it destroys the block, with what was beyond it left over.
pub fn damage_outcome(integrity: f32, amount: f32) -> (DamageOutcome, f32) {
    if integrity <= 0.0 || amount.is_nan() || amount <= 0.0 {
        return (DamageOutcome { destroyed: false, left_over: 0.0 }, integrity);
    }
    if amount < integrity {
        return (DamageOutcome { destroyed: false, left_over: 0.0 }, integrity - amount);
    }
    (DamageOutcome { destroyed: true, left_over: amount - integrity }, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damage_below_the_integrity_takes_it_off_and_at_or_above_destroys_with_the_rest_left() {
        let kept = DamageOutcome { destroyed: false, left_over: 0.0 };
        assert_eq!(damage_outcome(160.0, 100.0), (kept, 60.0));
        assert_eq!(
            damage_outcome(160.0, 160.0),
            (DamageOutcome { destroyed: true, left_over: 0.0 }, 0.0)
        );
        assert_eq!(
            damage_outcome(160.0, 250.0),
            (DamageOutcome { destroyed: true, left_over: 90.0 }, 0.0)
        );
        // Nothing to take, or nothing taken.
        assert_eq!(damage_outcome(0.0, 50.0), (kept, 0.0));
        assert_eq!(damage_outcome(160.0, 0.0), (kept, 160.0));
        assert_eq!(damage_outcome(160.0, -5.0), (kept, 160.0));
        assert_eq!(damage_outcome(160.0, f32::NAN), (kept, 160.0));
    }
}
