//! Issue 13, mutation testing: repair (systems/src/repair.rs). The hand-computed repair test
//! checked the offsets, not what `repair_block` reports (the bones it moved) nor what it
//! attributes to `Trigger::Repair`, so a mutant could miscount or misattribute unseen.

use dentlab_systems::prelude::*;
use dentlab_systems::repair::repair_block;
use glam::{IVec3, Vec3};

#[test]
fn a_repair_moves_its_blocks_bones_back_and_attributes_the_distance_to_repair() {
    // A 1 m block at the origin owns bones 0..=1 on each axis. Two of them are bent, one bone
    // outside the block is too. A quarter repair keeps 0.75 of each offset:
    // (0.4, 0, 0) → (0.3, 0, 0), moved 0.1 m; (0, −0.2, 0.2) → (0, −0.15, 0.15), moved
    // √(0.05² · 2) = 0.0707107 m.
    let mut s = BoneStorage::new();
    s.set(IVec3::ZERO, Vec3::new(0.4, 0.0, 0.0)).unwrap();
    s.set(IVec3::ONE, Vec3::new(0.0, -0.2, 0.2)).unwrap();
    s.set(IVec3::splat(5), Vec3::new(0.3, 0.0, 0.0)).unwrap();
    let block = Block { min: IVec3::ZERO, size: BlockSize::One, kind: BlockKindId(0) };
    assert_eq!(repair_block(&mut s, &block, 0.25), 2, "the two bent bones of the block");
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-7;
    assert!(close(s.get(IVec3::ZERO), Vec3::new(0.3, 0.0, 0.0)), "{}", s.get(IVec3::ZERO));
    assert!(close(s.get(IVec3::ONE), Vec3::new(0.0, -0.15, 0.15)), "{}", s.get(IVec3::ONE));
    assert_eq!(s.get(IVec3::splat(5)), Vec3::new(0.3, 0.0, 0.0), "not the block's bone");
    let repair = Trigger::ALL.iter().position(|t| *t == Trigger::Repair).unwrap();
    for (b, want) in [(IVec3::ZERO, 0.1f32), (IVec3::ONE, 0.070_710_7)] {
        let c = s.cause(b);
        assert_eq!(c.last, Some(Trigger::Repair), "{b}");
        assert!((c.moved_m[repair] - want).abs() < 1e-6, "{b}: {:?}, want {want}", c.moved_m);
    }
    // A bone at rest is not counted.
    assert_eq!(s.cause(IVec3::new(1, 0, 0)).last, None);
}
