//! Determinism by construction (spec §8): the same events give the same state hash whatever
//! the spawn order or the order systems were added to the schedule; seeds matter only through
//! the random pass.

mod common;

use bevy_ecs::prelude::*;
use common::*;
use dentlab_systems::prelude::*;
use dentlab_systems::schedule::{build_schedule_with_insertion, phase_system_count};
use glam::IVec3;
use rand_core::Rng;
use rand_pcg::Pcg32;

/// A mixed-size grid: a 5×4×3 slab of 1 m blocks with a row of 0.25 m padding and a 2.5 m
/// block on top.
fn layout() -> Vec<(BlockSize, IVec3)> {
    let mut v = Vec::new();
    for z in 0..3 {
        for y in 0..4 {
            for x in 0..5 {
                v.push((BlockSize::One, IVec3::new(3 + 4 * x, 4 * y, 4 * z)));
            }
        }
    }
    for y in 0..16 {
        for z in 0..12 {
            v.push((BlockSize::Quarter, IVec3::new(2, y, z)));
        }
    }
    v.push((BlockSize::TwoAndHalf, IVec3::new(3, 0, 12)));
    v
}

fn events() -> Vec<(u64, IVec3, BlockAction)> {
    vec![
        (0, IVec3::new(7, 4, 4), BlockAction::DestroyByDamage),
        (0, IVec3::new(11, 4, 4), BlockAction::DestroyByDamage),
        (1, IVec3::new(2, 5, 5), BlockAction::Damage(1e6)),
        (2, IVec3::new(15, 8, 4), BlockAction::Remove),
        (3, IVec3::new(11, 8, 4), BlockAction::DestroyByDamage),
        (3, IVec3::new(5, 2, 13), BlockAction::DestroyByDamage),
        (4, IVec3::new(19, 12, 8), BlockAction::Grind(30.0)),
        (5, IVec3::new(7, 8, 8), BlockAction::DestroyByDamage),
    ]
}

fn run(
    seed: u64,
    reverse_spawn: bool,
    insertion: Option<&[usize]>,
    cfg: SimulationConfiguration,
) -> Vec<u64> {
    let mut sim = Simulation::new(cfg, seed);
    sim.schedule = build_schedule_with_insertion(insertion);
    // Spawn unrelated entities first in one variant, so entity ids differ too.
    if reverse_spawn {
        for _ in 0..17 {
            sim.world.spawn_empty();
        }
    }
    let g = sim.spawn_grid(GridId(0));
    let mut blocks = layout();
    if reverse_spawn {
        blocks.reverse();
    }
    for (size, min) in blocks {
        sim.place(g, "light_armor", size, min).unwrap();
    }
    let mut hashes = vec![sim.state_hash()];
    let evs = events();
    for tick in 0..7u64 {
        for (t, cell, action) in &evs {
            if *t == tick {
                sim.push_event(BlockEvent { grid: GridId(0), cell: *cell, action: action.clone() });
            }
        }
        sim.step();
        hashes.push(sim.state_hash());
    }
    hashes
}

#[test]
fn the_same_events_twice_give_the_same_hash_every_tick() {
    let cfg = SimulationConfiguration::standard();
    let a = run(11, false, None, cfg.clone());
    assert_eq!(a, run(11, false, None, cfg));
    // The script really changes the state on the ticks with events (not a vacuous match).
    assert!(a.windows(2).filter(|w| w[0] != w[1]).count() >= 5, "{a:x?}");
}

#[test]
fn spawn_order_and_entity_ids_do_not_change_the_hash() {
    let cfg = SimulationConfiguration::standard();
    assert_eq!(run(11, false, None, cfg.clone()), run(11, true, None, cfg));
}

#[test]
fn the_order_systems_are_added_to_the_schedule_does_not_change_the_hash() {
    let cfg = SimulationConfiguration::standard();
    let base = run(11, false, None, cfg.clone());
    let n = phase_system_count();
    // The identity, the reverse, every rotation, and 24 seeded shuffles of the insertion order.
    let mut orders: Vec<Vec<usize>> = vec![(0..n).collect(), (0..n).rev().collect()];
    for r in 1..n {
        orders.push((0..n).map(|i| (i + r) % n).collect());
    }
    let mut rng = Pcg32::new(99, 7);
    for _ in 0..24 {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            p.swap(i, (rng.next_u32() as usize) % (i + 1));
        }
        orders.push(p);
    }
    let mut count = 0;
    for perm in &orders {
        assert_eq!(run(11, false, Some(perm), cfg.clone()), base, "insertion {perm:?}");
        count += 1;
    }
    assert!(count >= 24);
}

#[test]
fn seeds_change_the_hash_only_through_the_random_pass() {
    let cfg = SimulationConfiguration::standard();
    assert_ne!(run(11, false, None, cfg.clone()), run(12, false, None, cfg));
    let off = pattern_only();
    assert_eq!(run(11, false, None, off.clone()), run(12, false, None, off));
}

#[test]
fn two_unordered_conflicting_systems_make_the_schedule_fail_to_build() {
    fn rogue(mut bones: Query<&mut BoneStorage>) {
        for mut b in bones.iter_mut() {
            b.reset();
        }
    }
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    sim.schedule.add_systems(rogue);
    assert!(sim.schedule.initialize(&mut sim.world).is_err());
    // Ordered into a phase, the same system is fine.
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    sim.schedule.add_systems(rogue.after(TickSystems::Advance));
    assert!(sim.schedule.initialize(&mut sim.world).is_ok());
}

#[test]
fn the_reference_run_hashes_to_its_golden_value() {
    // A portability golden: xxh3 of canonical little-endian state after the event script.
    // If this changes, replays recorded by earlier versions no longer reproduce: change it
    // only on purpose, and say so in the CHANGELOG.
    let hashes = run(11, false, None, SimulationConfiguration::standard());
    let golden = std::env::var("DENTLAB_PRINT_GOLDEN").is_ok();
    if golden {
        println!("golden: {:#018x}", hashes.last().unwrap());
    }
    assert_eq!(
        *hashes.last().unwrap(),
        GOLDEN_FINAL_HASH,
        "final hash {:#018x}",
        hashes.last().unwrap()
    );
}

/// Under state-hash version 2 (version 1 gave 0x6d2b9844a19a9523; version 1 stays pinned by
/// the version-1 replays in `tests/fixtures`, which still check).
const GOLDEN_FINAL_HASH: u64 = 0x1a026c1f97d9bafe;
