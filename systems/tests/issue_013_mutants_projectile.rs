//! Issue 13, mutation testing: the dent shared by projectiles and impacts (`dent_block`,
//! systems/src/projectile.rs). A dent whose radius is zero or negative must touch nothing,
//! not even the bones' bookkeeping (a touched box seeds the no-inversion pass); with the
//! simulation crates' tests alone a mutant that let such a radius through went unseen.

use bevy_ecs::entity::Entity;
use dentlab_systems::prelude::*;
use dentlab_systems::projectile::dent_block;
use glam::{IVec3, Vec3};

#[test]
fn a_dent_of_radius_zero_or_less_moves_and_touches_nothing() {
    let mut grid = BlockGrid::new();
    let block = Block { min: IVec3::ZERO, size: BlockSize::One, kind: BlockKindId(0) };
    grid.insert(Entity::from_raw_u32(1).unwrap(), block).unwrap();
    for radius_m in [0.0, -0.0, -1.0, f32::NAN] {
        let mut bones = BoneStorage::new();
        bones.ensure_block(&block).unwrap();
        // Exactly on bone (1, 1, 1), pushing 0.2 m along −z.
        let moved = dent_block(
            &mut bones,
            &grid,
            &block,
            Vec3::ONE,
            Vec3::new(0.0, 0.0, -0.2),
            radius_m,
            &Falloff::Linear,
            0.5,
            Trigger::Projectile,
        );
        assert_eq!(moved, 0, "radius {radius_m}");
        assert!(bones.touched().is_empty(), "radius {radius_m}: no box is logged");
        assert!(bones.iter_stored().all(|(_, v)| v == Vec3::ZERO), "radius {radius_m}");
    }
    // The same dent with a radius moves the bone under the point by the whole push.
    let mut bones = BoneStorage::new();
    bones.ensure_block(&block).unwrap();
    let moved = dent_block(
        &mut bones,
        &grid,
        &block,
        Vec3::ONE,
        Vec3::new(0.0, 0.0, -0.2),
        0.5,
        &Falloff::Linear,
        0.5,
        Trigger::Projectile,
    );
    assert_eq!(moved, 1, "only bone (1, 1, 1) lies within 0.5 m");
    assert_eq!(bones.get(IVec3::ONE), Vec3::new(0.0, 0.0, -0.2));
}
