//! Issue 13, mutation testing: `apply_damage` (systems/src/damage.rs) was covered only by the
//! app's tests, so with the simulation crates' tests alone a mutant could flip its guards, its
//! subtraction or its grid check unseen. Each rule of a damage application, with the numbers
//! written out.

use bevy_ecs::entity::Entity;
use dentlab_systems::damage::{DamageOutcome, apply_damage};
use dentlab_systems::prelude::*;
use glam::IVec3;

/// A grid holding one 1 m block at the origin (entity 7), and that block.
fn one_block() -> (BlockGrid, Entity, Block) {
    let mut grid = BlockGrid::new();
    let e = Entity::from_raw_u32(7).unwrap();
    let b = Block { min: IVec3::ZERO, size: BlockSize::One, kind: BlockKindId(0) };
    grid.insert(e, b).unwrap();
    (grid, e, b)
}

#[test]
fn damage_below_the_integrity_subtracts_it_and_destroys_nothing() {
    let (mut grid, e, b) = one_block();
    let mut hp = Integrity(10.0);
    let mut queue = DestructionQueue::default();
    let out = apply_damage(&mut grid, e, &b, &mut hp, 3.0, &mut queue);
    assert_eq!(out, DamageOutcome { destroyed: false, left_over: 0.0 });
    assert_eq!(hp.0, 7.0); // 10 − 3
    assert!(queue.0.is_empty());
    assert_eq!(grid.block_at(IVec3::ZERO).map(|(x, _)| x), Some(e));
}

#[test]
fn damage_equal_to_the_integrity_destroys_the_block_with_nothing_left_over() {
    let (mut grid, e, b) = one_block();
    let mut hp = Integrity(10.0);
    let mut queue = DestructionQueue::default();
    let out = apply_damage(&mut grid, e, &b, &mut hp, 10.0, &mut queue);
    assert_eq!(out, DamageOutcome { destroyed: true, left_over: 0.0 });
    assert_eq!(hp.0, 0.0);
    assert_eq!(queue.0, vec![e]);
    assert!(grid.block_at(IVec3::ZERO).is_none(), "a destroyed block leaves the grid at once");
    assert!(grid.is_empty());
}

#[test]
fn damage_beyond_the_integrity_destroys_the_block_and_reports_the_excess() {
    let (mut grid, e, b) = one_block();
    let mut hp = Integrity(10.0);
    let mut queue = DestructionQueue::default();
    let out = apply_damage(&mut grid, e, &b, &mut hp, 15.0, &mut queue);
    assert_eq!(out, DamageOutcome { destroyed: true, left_over: 5.0 }); // 15 − 10
    assert_eq!(hp.0, 0.0);
    assert_eq!(queue.0, vec![e]);
    assert!(grid.is_empty());
}

#[test]
fn a_destroyed_block_is_not_destroyed_again() {
    let (mut grid, e, b) = one_block();
    let mut hp = Integrity(0.0);
    let mut queue = DestructionQueue::default();
    let out = apply_damage(&mut grid, e, &b, &mut hp, 4.0, &mut queue);
    assert_eq!(out, DamageOutcome { destroyed: false, left_over: 0.0 });
    assert_eq!(hp.0, 0.0);
    assert!(queue.0.is_empty(), "queued once, when its integrity reached zero");
    assert_eq!(grid.block_at(IVec3::ZERO).map(|(x, _)| x), Some(e));
}

#[test]
fn damage_that_is_not_a_number_zero_or_negative_does_nothing() {
    for amount in [f32::NAN, 0.0, -0.0, -5.0, f32::NEG_INFINITY] {
        let (mut grid, e, b) = one_block();
        let mut hp = Integrity(10.0);
        let mut queue = DestructionQueue::default();
        let out = apply_damage(&mut grid, e, &b, &mut hp, amount, &mut queue);
        assert_eq!(out, DamageOutcome { destroyed: false, left_over: 0.0 }, "{amount}");
        assert_eq!(hp.0, 10.0, "{amount}");
        assert!(queue.0.is_empty(), "{amount}");
        assert_eq!(grid.len(), 1, "{amount}");
    }
}

#[test]
fn a_destroyed_block_removes_only_itself_from_the_grid() {
    // The cell is held by another entity (a stale block value): the grid keeps it.
    let (mut grid, holder, b) = one_block();
    let stale = Entity::from_raw_u32(8).unwrap();
    let mut hp = Integrity(1.0);
    let mut queue = DestructionQueue::default();
    let out = apply_damage(&mut grid, stale, &b, &mut hp, 2.0, &mut queue);
    assert_eq!(out, DamageOutcome { destroyed: true, left_over: 1.0 });
    assert_eq!(queue.0, vec![stale]);
    assert_eq!(grid.block_at(IVec3::ZERO).map(|(x, _)| x), Some(holder));
}
