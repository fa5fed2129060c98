//! Repair (SE1's welding): a block's bones move back toward rest by a fraction.

use dentlab_components::prelude::*;

/// Moves every bone of `block` (its widened box, shared bones included, as SE1's welder does)
/// `fraction` (0..=1) of the way back to rest. Returns the number of bones that moved.
pub fn repair_block(bones: &mut BoneStorage, block: &Block, fraction: f32) -> u32 {
    let keep = 1.0 - fraction.clamp(0.0, 1.0);
    let (lo, hi) = bone_range_of_block(block);
    let mut moved = 0;
    // Repair is never clamped (it only shortens offsets) and never scaled by the bones'
    // multipliers (spec §2: only the four triggers are): what it asks is what it moves.
    bones.update_box(lo, hi, Trigger::Repair, |_, v| {
        if *v == glam::Vec3::ZERO {
            return 0.0;
        }
        let before = *v;
        *v *= keep;
        moved += 1;
        (before - *v).length()
    });
    moved
}
