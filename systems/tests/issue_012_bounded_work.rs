//! Issue 12, "bounded work for every valid input", on the simulation side. What broke:
//! - an explosion of radius 300 m on a 20 × 8 × 6 m hull took 33 s and 5 GB (r ≥ 400 m
//!   aborted out of memory): the no-inversion pass seeded every lattice point of the
//!   explosion's box, and its cap `64 · (seeds + 1)` overflowed `u32` past r ≈ 200 m;
//! - a projectile of 1e9 m/s or more that missed the grid hung for ever (the cell walk's `t`
//!   stopped advancing in `f32`), and a NaN velocity looped too;
//! - a thrown body of radius 1000 m searched its whole box of cells for a contact, every
//!   sub-step;
//! - on a sparse grid (two 0.25 m blocks 750 m apart on each axis) an explosion of 1 km cost
//!   its box's part of the mostly empty chunk index, every row and chunk slot of it, not the
//!   two stored chunks: 571 ms for 16 bones (debug), ten 16.6 s and 170 MB.
//!
//! Each case here calls the systems (or their functions) directly with the extreme value and
//! checks a count that bounds the work, not a time.

use dentlab_systems::block_events::EventStats;
use dentlab_systems::constraints::{ConstraintStats, find_inverted_pair};
use dentlab_systems::explosion::{ExplosionStats, MAX_EXPLOSIONS_PER_TICK};
use dentlab_systems::impact::{
    ImpactStats, MAX_IMPACTORS_IN_FLIGHT, MAX_IMPACTS_PER_TICK, contact,
};
use dentlab_systems::prelude::*;
use dentlab_systems::projectile::MAX_PROJECTILES_IN_FLIGHT;
use dentlab_systems::traverse::{CellCrossing, for_each_cell, for_each_cell_within};
use glam::{IVec3, Vec3};

/// The hull: a 20 × 8 × 6 m shell of 1 m light armour, one grid (id 0).
fn hull() -> (Simulation, bevy_ecs::entity::Entity) {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    for x in 0..20 {
        for y in 0..8 {
            for z in 0..6 {
                if x == 0 || x == 19 || y == 0 || y == 7 || z == 0 || z == 5 {
                    sim.place(g, "light_armor", BlockSize::One, IVec3::new(4 * x, 4 * y, 4 * z))
                        .unwrap();
                }
            }
        }
    }
    (sim, g)
}

/// Spec §2 and sanity after a tick: finite bones within `MaxBoneOffset`, no inverted pair.
fn assert_sound(sim: &Simulation, g: bevy_ecs::entity::Entity) {
    let cfg = sim.world.resource::<SimulationConfiguration>();
    let max = cfg.bone_deformation.max_bone_offset_m;
    for (b, v) in sim.bones(g).iter_stored() {
        assert!(v.is_finite(), "bone {b} is {v}");
        assert!(v.length() <= max * (1.0 + 1e-6), "bone {b} is {} long", v.length());
    }
    let gap = cfg.bone_deformation.min_bone_gap_m;
    assert_eq!(find_inverted_pair(sim.bones(g), gap), None);
}

/// Seeds the no-inversion pass may have at most: the stored bones and the rest bones next
/// to their chunks' faces.
fn seed_bound(sim: &Simulation, g: bevy_ecs::entity::Entity) -> u64 {
    let bones = sim.bones(g);
    (bones.stored_bones() + bones.chunk_count() * 6 * 64) as u64
}

fn blast(radius_m: f32, damage: f32) -> Explosion {
    Explosion {
        grid: GridId(0),
        centre_m: Vec3::new(10.0, 4.0, 3.0),
        radius_m,
        damage,
        deformation_intensity: 1.0,
        falloff: Falloff::Linear,
    }
}

#[test]
fn an_explosion_of_any_radius_seeds_the_pass_with_no_more_than_the_stored_bones() {
    for r in [100.0, 300.0, 1e4, 1e30, f32::MAX, f32::INFINITY] {
        let (mut sim, g) = hull();
        sim.push_event(blast(r, 0.0));
        sim.step();
        let c = *sim.world.resource::<ConstraintStats>();
        assert!(c.bones_checked > 0, "r = {r}: the pass ran");
        assert!(c.bones_checked <= seed_bound(&sim, g), "r = {r}: {} seeds", c.bones_checked);
        assert!(sim.world.resource::<ExplosionStats>().bones_moved > 0, "r = {r}");
        assert_sound(&sim, g);
    }
}

#[test]
fn a_damaging_explosion_of_radius_1e30_destroys_the_hull_in_bounded_work() {
    let (mut sim, g) = hull();
    let blocks = sim.grid(g).len() as u64;
    sim.push_event(blast(1e30, 1e6));
    sim.step();
    let x = *sim.world.resource::<ExplosionStats>();
    assert_eq!(x.blocks_destroyed, blocks, "every block is within 1e30 m");
    assert!(sim.world.resource::<ConstraintStats>().bones_checked <= seed_bound(&sim, g));
    assert_sound(&sim, g);
}

#[test]
fn an_explosion_with_a_radius_or_centre_that_is_not_a_number_moves_nothing() {
    for (r, c) in [(f32::NAN, Vec3::splat(3.0)), (5.0, Vec3::NAN), (-1.0, Vec3::splat(3.0))] {
        let (mut sim, g) = hull();
        sim.push_event(Explosion { centre_m: c, ..blast(r, 10.0) });
        sim.step();
        assert_eq!(sim.world.resource::<ExplosionStats>().bones_moved, 0, "r {r}, centre {c}");
        assert_eq!(sim.bones(g).iter_nonzero().count(), 0);
    }
}

fn fire(sim: &mut Simulation, origin: Vec3, direction: Vec3, speed: f32) {
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: origin,
        direction,
        kind: "small_caliber".into(),
        speed_mps: Some(speed),
    });
}

fn projectiles(sim: &mut Simulation) -> usize {
    sim.world.query::<&Projectile>().iter(&sim.world).count()
}

#[test]
fn a_projectile_of_1e9_m_per_s_that_misses_the_grid_finishes_its_tick() {
    // Beside the hull, parallel to it: the walk once never ended.
    for speed in [1e9, 1e12, 1e30, f32::MAX] {
        let (mut sim, g) = hull();
        fire(&mut sim, Vec3::new(-20.0, 30.0, 1.1), Vec3::X, speed);
        sim.step();
        let p = *sim.world.resource::<ProjectileStats>();
        assert_eq!((p.hits, p.despawned), (0, 1), "speed {speed}: out of the world at once");
        assert_eq!(projectiles(&mut sim), 0);
        assert_sound(&sim, g);
    }
}

#[test]
fn a_projectile_of_1e30_m_per_s_aimed_at_the_grid_hits_it() {
    for speed in [1e9, 1e30] {
        let (mut sim, g) = hull();
        fire(&mut sim, Vec3::new(-20.0, 2.1, 1.1), Vec3::X, speed);
        sim.step();
        let p = *sim.world.resource::<ProjectileStats>();
        assert!(p.hits >= 1, "speed {speed}");
        assert_eq!(sim.world.resource::<ProjectileHits>().0[0].block_min, IVec3::new(0, 8, 4));
        assert_sound(&sim, g);
    }
}

#[test]
fn a_projectile_whose_velocity_or_position_is_not_finite_is_despawned_before_it_flies() {
    for (origin, speed) in [
        (Vec3::new(-20.0, 2.1, 1.1), f32::INFINITY),
        (Vec3::new(-20.0, 2.1, 1.1), f32::NAN),
        (Vec3::new(f32::NAN, 2.1, 1.1), 400.0),
        (Vec3::new(f32::INFINITY, 2.1, 1.1), 400.0),
        (Vec3::new(-1e30, 2.1, 1.1), 1e30),
    ] {
        let (mut sim, g) = hull();
        fire(&mut sim, origin, Vec3::X, speed);
        sim.step();
        let p = *sim.world.resource::<ProjectileStats>();
        assert_eq!((p.hits, p.invalid, p.despawned), (0, 1, 1), "{origin} at {speed}");
        assert_eq!(projectiles(&mut sim), 0);
        assert_eq!(sim.bones(g).iter_nonzero().count(), 0);
    }
}

#[test]
fn a_cell_walk_stops_where_its_parameter_no_longer_advances() {
    // 0 → 1e30 m along x, unclipped: t stops advancing in f32 after some 2²⁴ cells; the walk
    // ends there instead of looping for ever.
    let mut n = 0u64;
    for_each_cell(Vec3::new(0.1, 0.1, 0.1), Vec3::new(1e30, 0.1, 0.1), |_| {
        n += 1;
        true
    });
    assert!(n > 1 << 20 && n < 1 << 26, "{n} cells");
    // Ends that are not finite, or a start beyond ±2³⁰ cells: nothing to walk.
    for (a, b) in [
        (Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0)),
        (Vec3::ZERO, Vec3::NAN),
        (Vec3::NAN, Vec3::ZERO),
        (Vec3::new(1e30, 0.0, 0.0), Vec3::ZERO),
    ] {
        let mut n = 0;
        for_each_cell(a, b, |_| {
            n += 1;
            true
        });
        assert_eq!(n, 0, "{a} → {b}");
    }
}

#[test]
fn a_clipped_walk_visits_only_the_cells_inside_its_bounds_however_long_the_segment() {
    let bounds = (IVec3::new(0, 0, 0), IVec3::new(79, 31, 23));
    for (from, to) in [
        (Vec3::new(-1e30, 2.1, 1.1), Vec3::new(1e30, 2.1, 1.1)),
        (Vec3::new(-5.0, 2.1, 1.1), Vec3::new(1e30, 7.0, 3.0)),
        (Vec3::new(-20.0, 30.0, 1.1), Vec3::new(1.67e28, 30.0, 1.1)),
        (Vec3::new(1e4, -1e4, 5.0), Vec3::new(-1e4, 1e4, 5.0)),
    ] {
        let mut n = 0;
        for_each_cell_within(from, to, bounds, |c| {
            assert!(c.cell.cmpge(bounds.0).all() && c.cell.cmple(bounds.1).all(), "{}", c.cell);
            n += 1;
            true
        });
        // At most one cell per step along each axis of the box.
        assert!(n <= 80 + 32 + 24, "{from} → {to}: {n} cells");
    }
}

#[test]
fn a_clipped_walk_gives_the_unclipped_walks_cells_inside_the_bounds_bit_for_bit() {
    let bounds = (IVec3::new(-8, 4, 0), IVec3::new(40, 31, 17));
    let mut state = 0x2545_f491u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state >> 8) as f32 / (1 << 24) as f32
    };
    let mut compared = 0;
    for _ in 0..500 {
        let from = Vec3::new(next() * 20.0 - 5.0, next() * 11.0 - 1.0, next() * 9.0 - 2.0);
        let to = from + (Vec3::new(next(), next(), next()) - 0.5) * 20.0;
        let key = |c: CellCrossing| (c.cell, c.t.to_bits(), c.normal.to_array().map(f32::to_bits));
        let mut want = Vec::new();
        for_each_cell(from, to, |c| {
            if c.cell.cmpge(bounds.0).all() && c.cell.cmple(bounds.1).all() {
                want.push(key(c));
            }
            true
        });
        let mut got = Vec::new();
        for_each_cell_within(from, to, bounds, |c| {
            got.push(key(c));
            true
        });
        assert_eq!(got, want, "{from} → {to}");
        compared += want.len();
    }
    assert!(compared > 1000, "only {compared} cells compared");
}

/// The contact search the slow way: every cell of the sphere's box.
fn contact_slowly(grid: &BlockGrid, centre: Vec3, radius: f32) -> Option<(Vec3, Vec3)> {
    let lo = ((centre - Vec3::splat(radius)) / 0.25).floor().as_ivec3();
    let hi = ((centre + Vec3::splat(radius)) / 0.25).floor().as_ivec3();
    let mut best: Option<(f32, Vec3)> = None;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let c = IVec3::new(x, y, z);
                if !grid.is_occupied(c) {
                    continue;
                }
                let min = c.as_vec3() * 0.25;
                let closest = centre.clamp(min, min + Vec3::splat(0.25));
                let d2 = (centre - closest).length_squared();
                if d2 <= radius * radius && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, closest));
                }
            }
        }
    }
    let (d2, point) = best?;
    Some((point, if d2 > 0.0 { (centre - point) / d2.sqrt() } else { Vec3::ZERO }))
}

#[test]
fn the_contact_search_finds_the_cell_the_whole_box_scan_finds_bit_for_bit() {
    let (sim, g) = hull();
    let grid = sim.grid(g);
    let bits = |r: Option<(Vec3, Vec3)>| {
        r.map(|(p, n)| (p.to_array().map(f32::to_bits), n.to_array().map(f32::to_bits)))
    };
    // Small boxes (scanned cell by cell) and large ones (chunk by chunk), outside the hull,
    // inside it, touching it and not.
    for (centre, radius) in [
        (Vec3::new(-1.0, 4.0, 3.0), 1.2),
        (Vec3::new(-1.0, 4.0, 3.0), 0.9),
        (Vec3::new(-4.0, 4.0, 3.0), 4.5),
        (Vec3::new(10.0, 4.0, 3.0), 2.0),
        (Vec3::new(10.0, 4.0, 3.0), 3.1),
        (Vec3::new(10.0, 4.0, 3.0), 40.0),
        (Vec3::new(-6.0, -6.0, -6.0), 9.0),
        (Vec3::new(25.0, 10.0, 3.0), 6.5),
        (Vec3::new(0.5, 0.5, 0.5), 30.0),
    ] {
        assert_eq!(
            bits(contact(grid, centre, radius)),
            bits(contact_slowly(grid, centre, radius)),
            "{centre} r {radius}"
        );
    }
}

#[test]
fn a_contact_search_of_any_radius_costs_about_the_grid() {
    let (sim, g) = hull();
    let grid = sim.grid(g);
    for r in [1000.0, 1e30, f32::INFINITY] {
        let (point, _) = contact(grid, Vec3::new(-50.0, 4.0, 3.0), r).expect("the hull is near");
        // The nearest cell: on the hull's -x face, the first in (z, y, x) order among the
        // cells nearest the centre.
        assert_eq!(point.x, 0.0, "r {r}");
    }
    assert_eq!(contact(grid, Vec3::new(-50.0, 4.0, 3.0), 49.0), None);
}

fn throw(sim: &mut Simulation, origin: Vec3, velocity: Vec3, radius: f32) {
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: origin,
        velocity_mps: velocity,
        mass_kg: 100.0,
        radius_m: radius,
        restitution: 0.3,
    });
}

#[test]
fn a_thrown_body_of_radius_1000_m_makes_one_contact_in_bounded_work() {
    for r in [1000.0, 1e30] {
        let (mut sim, g) = hull();
        throw(&mut sim, Vec3::new(-900.0, 4.0, 3.0), Vec3::new(10.0, 0.0, 0.0), r);
        sim.step();
        assert_eq!(sim.world.resource::<ImpactStats>().contacts, 1, "r {r}");
        assert_sound(&sim, g);
    }
}

#[test]
fn a_thrown_body_of_any_speed_finishes_its_tick() {
    for v in [1e9, 1e30, f32::MAX] {
        let (mut sim, g) = hull();
        throw(&mut sim, Vec3::new(-20.0, 4.0, 3.0), Vec3::new(v, 0.0, 0.0), 0.3);
        sim.step();
        sim.step();
        assert_sound(&sim, g);
    }
}

#[test]
fn a_thrown_body_that_is_not_finite_is_despawned_before_it_moves() {
    let ok = (Vec3::new(-20.0, 4.0, 3.0), Vec3::new(10.0, 0.0, 0.0), 0.3);
    for (origin, velocity, radius) in [
        (Vec3::NAN, ok.1, ok.2),
        (ok.0, Vec3::new(f32::INFINITY, 0.0, 0.0), ok.2),
        (ok.0, Vec3::NAN, ok.2),
        (ok.0, ok.1, f32::NAN),
        (ok.0, ok.1, f32::INFINITY),
        (ok.0, ok.1, -1.0),
    ] {
        let (mut sim, g) = hull();
        throw(&mut sim, origin, velocity, radius);
        sim.step();
        let i = *sim.world.resource::<ImpactStats>();
        assert_eq!((i.invalid, i.contacts), (1, 0), "{origin} {velocity} {radius}");
        assert_eq!(sim.world.query::<&Impactor>().iter(&sim.world).count(), 0);
        assert_eq!(sim.bones(g).iter_nonzero().count(), 0);
    }
}

#[test]
fn fires_beyond_the_cap_on_projectiles_in_flight_are_dropped_and_counted() {
    // An empty grid: nothing to hit, so every round stays in flight.
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    sim.spawn_grid(GridId(0));
    for _ in 0..MAX_PROJECTILES_IN_FLIGHT + 3 {
        fire(&mut sim, Vec3::ZERO, Vec3::X, 10.0);
    }
    sim.step();
    assert_eq!(sim.world.resource::<EventStats>().dropped, 3);
    assert_eq!(projectiles(&mut sim), MAX_PROJECTILES_IN_FLIGHT);
    fire(&mut sim, Vec3::ZERO, Vec3::X, 10.0);
    sim.step();
    assert_eq!(sim.world.resource::<EventStats>().dropped, 1, "still full");
}

#[test]
fn throws_beyond_the_cap_on_bodies_in_flight_are_dropped_and_counted() {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    sim.spawn_grid(GridId(0));
    for _ in 0..MAX_IMPACTORS_IN_FLIGHT + 2 {
        throw(&mut sim, Vec3::ZERO, Vec3::X, 0.3);
    }
    sim.step();
    assert_eq!(sim.world.resource::<EventStats>().dropped, 2);
    assert_eq!(sim.world.query::<&Impactor>().iter(&sim.world).count(), MAX_IMPACTORS_IN_FLIGHT);
}

#[test]
fn explosions_and_impacts_beyond_their_caps_per_tick_are_dropped_and_counted() {
    let (mut sim, _) = hull();
    for _ in 0..MAX_EXPLOSIONS_PER_TICK + 5 {
        sim.push_event(blast(0.5, 0.0));
    }
    for _ in 0..MAX_IMPACTS_PER_TICK + 1 {
        sim.push_event(Impact {
            grid: GridId(0),
            point_m: Vec3::new(-5.0, 0.0, 0.0),
            normal: Vec3::NEG_X,
            impulse: 1.0,
        });
    }
    sim.step();
    assert_eq!(sim.world.resource::<EventStats>().dropped, 5);
    assert_eq!(sim.world.resource::<ExplosionStats>().explosions, MAX_EXPLOSIONS_PER_TICK as u64);
    let i = *sim.world.resource::<ImpactStats>();
    assert_eq!((i.dropped, i.ignored), (1, MAX_IMPACTS_PER_TICK as u64));
}

#[test]
fn bodies_that_stop_leave_nothing_behind_tick_after_tick() {
    // Seen in the soak: resident memory grew by 15 MiB every 1,000 ticks, the world's log of
    // removed components (one entry per despawned round) never being cleared.
    let (mut sim, _) = hull();
    let mut despawned = 0;
    for _ in 0..50 {
        for i in 0..100 {
            // Despawned as it is fired: a round of no sound speed.
            fire(&mut sim, Vec3::new(-1.0, 0.1 + (i % 25) as f32 * 0.3, 1.1), Vec3::X, f32::NAN);
        }
        sim.step();
        despawned += sim.world.resource::<ProjectileStats>().despawned;
    }
    assert_eq!(despawned, 5_000);
    // At most the last two ticks' worth are remembered.
    let remembered = sim.world.removed::<Projectile>().count();
    assert!(remembered <= 200, "{remembered}");
}

/// Two 0.25 m blocks 750 m apart on each axis, at cells (0, 0, 0) and (3000, 3000, 3000):
/// two stored bone chunks in a chunk index of about 94³ slots, almost all empty.
fn two_far_blocks() -> (Simulation, bevy_ecs::entity::Entity) {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    for at in [IVec3::ZERO, IVec3::splat(3000)] {
        sim.place(g, "light_armor", BlockSize::Quarter, at).unwrap();
    }
    (sim, g)
}

#[test]
fn an_explosion_on_a_sparse_grid_costs_its_stored_chunks_not_its_box() {
    let (mut sim, g) = two_far_blocks();
    let bones = sim.bones(g);
    assert_eq!(bones.chunk_count(), 2);
    let (clo, chi) = bones.chunk_box().unwrap();
    let slots = (chi - clo + IVec3::ONE).as_i64vec3();
    assert!(slots.x * slots.y * slots.z > 90 * 90 * 90, "an index of {slots} slots");
    // What a 1 km push is handed to walk: the two stored chunks, not the index's slots.
    let mut scratch = bones.clone();
    let handed =
        scratch.box_chunks_mut(IVec3::splat(-1000), IVec3::splat(1750), Trigger::Explosion);
    assert_eq!(handed.chunks.len(), 2, "one entry per stored chunk the box meets");
    assert!(handed.chunks.iter().all(Option::is_some));
    drop(handed);
    // The case, at the cap: 1,024 explosions of 1 km (damage 0) in one tick, each
    // moving the 8 bones of each block (once took 571 ms each in a debug build).
    for _ in 0..MAX_EXPLOSIONS_PER_TICK {
        sim.push_event(Explosion { centre_m: Vec3::splat(375.3), ..blast(1000.0, 0.0) });
    }
    sim.step();
    let x = *sim.world.resource::<ExplosionStats>();
    assert_eq!(x.explosions, MAX_EXPLOSIONS_PER_TICK as u64);
    assert_eq!(x.bones_moved, 16 * MAX_EXPLOSIONS_PER_TICK as u64, "8 bones of each block");
    assert!(sim.world.resource::<ConstraintStats>().bones_checked <= seed_bound(&sim, g));
    assert_sound(&sim, g);
}
