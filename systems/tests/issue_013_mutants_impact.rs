//! Issue 13, mutation testing: light impacts (systems/src/impact.rs). With the simulation
//! crates' tests alone, a mutant could look for the struck block too deep under the surface
//! (missing a 0.25 m plate) or report the later of two equally near contact cells, unseen.

use bevy_ecs::entity::Entity;
use dentlab_systems::impact::{ImpactStats, contact};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

fn one_plate() -> (Simulation, Entity) {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::Quarter, IVec3::ZERO).unwrap();
    (sim, g)
}

#[test]
fn an_impact_on_a_quarter_metre_plate_finds_the_plate_just_under_its_surface() {
    // The plate is cell (0, 0, 0): 0..0.25 m on each axis. An impact on its top face (z =
    // 0.25 m, normal +z) looks for the block half a cell (0.125 m) inside: z = 0.125 m, the
    // plate. Impulse halfway between the cosmetic band's ends: a cosmetic dent.
    let (mut sim, _) = one_plate();
    let s = sim.world.resource::<SimulationConfiguration>().grid_impact_damage_settings.clone();
    let j = 0.5 * (s.min_cosmetic_deformation_impulse + s.max_cosmetic_deformation_impulse);
    sim.push_event(Impact {
        grid: GridId(0),
        point_m: Vec3::new(0.125, 0.125, 0.25),
        normal: Vec3::Z,
        impulse: j,
    });
    sim.step();
    let stats = *sim.world.resource::<ImpactStats>();
    assert_eq!((stats.ignored, stats.cosmetic, stats.damaging), (0, 1, 0), "{stats:?}");
}

#[test]
fn of_two_equally_near_contact_cells_the_first_in_z_y_x_order_is_reported() {
    // Cells (0, 0, 0) (x 0..0.25 m) and (2, 0, 0) (x 0.5..0.75 m); a sphere centred at
    // x = 0.375 m is 0.125 m from both (exact in f32). The contact is on cell (0, 0, 0)'s
    // +x face: the point (0.25, 0.125, 0.125).
    let (mut sim, g) = one_plate();
    sim.place(g, "light_armor", BlockSize::Quarter, IVec3::new(2, 0, 0)).unwrap();
    let (point, _) = contact(sim.grid(g), Vec3::new(0.375, 0.125, 0.125), 0.2).expect("contact");
    assert_eq!(point, Vec3::new(0.25, 0.125, 0.125));
}

fn block_sim() -> (Simulation, Entity) {
    // A 1 m block at cells 0..=3 (0..1 m); impacts at or above 1 N·s are damage, 1 per N·s.
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let s = &mut cfg.grid_impact_damage_settings;
    s.min_cosmetic_deformation_impulse = 0.25;
    s.max_cosmetic_deformation_impulse = 0.5;
    s.damage_impulse_threshold = 1.0;
    s.damage_per_impulse = 1.0;
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::One, IVec3::ZERO).unwrap();
    (sim, g)
}

fn impactors(sim: &mut Simulation) -> Vec<Impactor> {
    sim.world.query::<&Impactor>().iter(&sim.world).cloned().collect()
}

#[test]
fn a_thrown_body_bounces_off_a_block_with_the_hand_computed_impulse_and_velocity() {
    // A 2 kg ball of radius 0.1 m, restitution 0.5, dropped at 10 m/s from 0.5 m above the
    // block's top face (centre z = 1.5 m). At 1/60 s a tick it travels 1/6 m a tick in four
    // sub-steps (half its radius, 0.05 m, at most: ⌈(1/6)/0.05⌉ = 4), so its bottom reaches
    // the face (centre z = 1.1 m) on the third tick. Impulse (1 + e) · m · v = 1.5 · 2 · 10 =
    // 30 N·s: a damaging impact of 30 damage. It leaves at (1 + e) · 10 − 10 = 5 m/s upwards,
    // its centre put back on the face at z = 1 + 0.1.
    let (mut sim, g) = block_sim();
    let hp0 = sim.world.get::<Integrity>(sim.grid(g).block_at(IVec3::ZERO).unwrap().0).unwrap().0;
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 0.5, 1.5),
        velocity_mps: Vec3::new(0.0, 0.0, -10.0),
        mass_kg: 2.0,
        radius_m: 0.1,
        restitution: 0.5,
    });
    let mut contact_tick = None;
    for t in 1..=4 {
        sim.step();
        let stats = *sim.world.resource::<ImpactStats>();
        if stats.contacts > 0 {
            assert_eq!((stats.contacts, stats.damaging), (1, 1), "tick {t}");
            contact_tick = Some(t);
            break;
        }
    }
    assert_eq!(contact_tick, Some(3));
    let hp = sim.world.get::<Integrity>(sim.grid(g).block_at(IVec3::ZERO).unwrap().0).unwrap().0;
    assert!((hp0 - hp - 30.0).abs() < 1e-3, "damage {}", hp0 - hp);
    let body = impactors(&mut sim);
    assert_eq!(body.len(), 1, "it bounces, it is not gone");
    assert!((body[0].velocity_mps - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5, "{:?}", body[0]);
    assert!((body[0].position_m - Vec3::new(0.5, 0.5, 1.1)).length() < 1e-6, "{:?}", body[0]);
}

#[test]
fn a_thrown_body_with_no_restitution_is_gone_after_its_contact() {
    let (mut sim, _) = block_sim();
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 0.5, 1.5),
        velocity_mps: Vec3::new(0.0, 0.0, -10.0),
        mass_kg: 2.0,
        radius_m: 0.1,
        restitution: 0.0,
    });
    for _ in 0..3 {
        sim.step();
    }
    assert_eq!(sim.world.resource::<ImpactStats>().contacts, 1);
    assert!(impactors(&mut sim).is_empty());
}

#[test]
fn a_thrown_body_that_never_meets_the_grid_is_gone_after_ten_seconds() {
    // Flying away at 1 m/s: after 599 ticks of 1/60 s (9.98 s) it is still there; on tick
    // 600 its age, 600 · 0.016666668 (1/60 in f32) = 10.000001 s, passes the 10 s limit.
    let (mut sim, _) = block_sim();
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 0.5, 3.0),
        velocity_mps: Vec3::new(0.0, 0.0, 1.0),
        mass_kg: 1.0,
        radius_m: 0.1,
        restitution: 0.5,
    });
    for _ in 0..599 {
        sim.step();
    }
    assert_eq!(impactors(&mut sim).len(), 1);
    sim.step();
    assert!(impactors(&mut sim).is_empty());
}

#[test]
fn a_small_fast_body_cannot_skip_through_a_quarter_metre_plate() {
    // Radius 0.02 m at 30 m/s: 0.5 m a tick, in sub-steps of half its radius (0.01 m, 50 a
    // tick). Sampled only once a tick, its centre would go 0.8 → 0.3 → −0.2 m and jump the
    // plate (z 0..0.25 m); sub-stepped, it meets the plate's top face on the second tick.
    let (mut sim, _) = one_plate();
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.125, 0.125, 0.8),
        velocity_mps: Vec3::new(0.0, 0.0, -30.0),
        mass_kg: 1.0,
        radius_m: 0.02,
        restitution: 0.0,
    });
    let mut contacts = Vec::new();
    for _ in 0..3 {
        sim.step();
        contacts.push(sim.world.resource::<ImpactStats>().contacts);
    }
    assert_eq!(contacts, [0, 1, 0]);
}

#[test]
fn a_large_sphere_finds_the_nearest_cell_in_a_later_chunk() {
    // Quarter-metre blocks at cells (0, 0, 0) and (20, 0, 0), and one at (0, 60, 60) that
    // widens the grid's bounds so that a 10 m sphere's box (24 × 64 × 64 cells) takes the
    // chunk-by-chunk path (chunks of 16³ cells). From x = 3 m the first block's face is
    // 2.75 m away, in the nearest chunk (the centre's own); the second's face, at x = 5 m,
    // is 2 m away in the next chunk (its bound 1 m away): the contact is there.
    let (mut sim, g) = one_plate();
    for c in [IVec3::new(20, 0, 0), IVec3::new(0, 60, 60)] {
        sim.place(g, "light_armor", BlockSize::Quarter, c).unwrap();
    }
    let (point, _) = contact(sim.grid(g), Vec3::new(3.0, 0.125, 0.125), 10.0).expect("contact");
    assert_eq!(point, Vec3::new(5.0, 0.125, 0.125));
}

#[test]
fn a_thrown_body_beyond_ten_kilometres_is_gone() {
    // 10⁶ m/s for 1/60 s: 16.7 km from the grid after one tick, long before its age limit.
    let (mut sim, _) = block_sim();
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 0.5, 3.0),
        velocity_mps: Vec3::new(0.0, 0.0, 1e6),
        mass_kg: 1.0,
        radius_m: 0.1,
        restitution: 0.5,
    });
    sim.step();
    assert!(impactors(&mut sim).is_empty());
}

#[test]
fn an_impact_far_from_the_grid_origin_finds_its_block_and_counts_the_bones_it_dents() {
    // A 1 m light block at cells 40..44 (x 10..11 m), alone. An impact at the middle of its top
    // face, (10.5, 0.5, 1.0) m, normal +z, looks half a cell inside: (10.5, 0.5, 0.875) m, cell
    // (42, 2, 3), the block (a search that scaled the point the wrong way would look at cell
    // (2, 0, 0) or (0, 0, 0) and find nothing). Impulse halfway up the cosmetic band: a dent.
    // Its four top bones (10..=11, 0..=1, 1) lie sqrt(0.5² + 0.5²) = 0.707 m from the point,
    // inside the 0.75 m cosmetic radius; the four bottom ones 1.22 m away, outside: 4 moved.
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let s = cfg.grid_impact_damage_settings.clone();
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(40, 0, 0)).unwrap();
    sim.push_event(Impact {
        grid: GridId(0),
        point_m: Vec3::new(10.5, 0.5, 1.0),
        normal: Vec3::Z,
        impulse: 0.5 * (s.min_cosmetic_deformation_impulse + s.max_cosmetic_deformation_impulse),
    });
    sim.step();
    let stats = *sim.world.resource::<ImpactStats>();
    assert_eq!((stats.ignored, stats.cosmetic, stats.bones_moved), (0, 1, 4), "{stats:?}");
    assert_eq!(sim.bones(g).iter_nonzero().count(), 4);
    assert!(sim.bones(g).get(IVec3::new(10, 0, 1)).z < 0.0, "pushed into the block");
}

/// A grid whose block box is wide in every axis (two far quarter plates at its corners), so a
/// sphere of 2.5 m radius around x = 8.2 m has a search box of 21³ = 9,261 cells inside it:
/// more than the one-box scan's 4,096, so the contact search goes chunk by chunk.
fn wide_grid(cells: &[IVec3]) -> (Simulation, Entity) {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    for &c in [IVec3::new(0, -40, -40), IVec3::new(60, 40, 40)].iter().chain(cells) {
        sim.place(g, "light_armor", BlockSize::Quarter, c).unwrap();
    }
    (sim, g)
}

#[test]
fn a_chunked_contact_search_finds_the_nearest_cell_in_a_chunk_behind_the_centres() {
    // Centre (8.2, 0.125, 0.125), radius 2.5: the box is cells x 22..=42 (5.7..10.7 m), y and
    // z −10..=10. Plate X at cell 31 (x 7.75..8.0 m, chunk x 1: cells 16..31) is 0.2 m away;
    // plate Y at cell 34 (8.5..8.75 m, chunk x 2, the centre's own) is 0.3 m away. The
    // centre's chunk is searched first (distance 0) and finds Y; chunk 1's nearest point,
    // x = 8.0 m (the far side of its last cell, 31 + 1 = 32 cells), is 0.2 m < 0.3 m away, so
    // it is searched too and X wins: the contact is X's +x face at (8.0, 0.125, 0.125).
    // (Placing chunk 1's far side at cell 30 or 31 instead of 32 puts it 0.7 or 0.45 m away:
    // the search would stop at Y.)
    let (sim, g) = wide_grid(&[IVec3::new(31, 0, 0), IVec3::new(34, 0, 0)]);
    let (point, normal) =
        contact(sim.grid(g), Vec3::new(8.2, 0.125, 0.125), 2.5).expect("a contact");
    assert_eq!(point, Vec3::new(8.0, 0.125, 0.125));
    assert_eq!(normal, Vec3::X);
    // Y alone: found in the centre's chunk.
    let (sim, g) = wide_grid(&[IVec3::new(34, 0, 0)]);
    let (point, _) = contact(sim.grid(g), Vec3::new(8.2, 0.125, 0.125), 2.5).expect("a contact");
    assert_eq!(point, Vec3::new(8.5, 0.125, 0.125));
}

#[test]
fn a_chunked_contact_search_breaks_a_tie_by_z_y_x_order_across_chunks() {
    // Far plates at (−40, −40, −40) and (60, 60, 60) cells widen the grid's box. Centre
    // (4.0, 4.0, 1.25) m, the corner of cells (16, 16, ·), radius 2.5: a 21³-cell box, searched
    // chunk by chunk. Plate P at cell (16, 15, 6) (chunk (1, 0, 0); z 1.5..1.75 m) and plate Q
    // at cell (15, 16, 3) (chunk (0, 1, 0); z 0.75..1.0 m) are both 0.25 m away (squared
    // 0.0625, exact). Both chunks are 0 m from the centre; P's, starting at (16, 6, 0) in
    // (x, y, z), comes before Q's, at (6, 16, 0), in (z, y, x) order, so P is found first. Q's
    // key (z 3, y 16, x 15) comes before P's (6, 15, 16): Q wins the tie, as it would in a
    // one-box scan. The contact: Q's top face, at (4.0, 4.0, 1.0) m.
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    for c in [IVec3::splat(-40), IVec3::splat(60), IVec3::new(16, 15, 6), IVec3::new(15, 16, 3)] {
        sim.place(g, "light_armor", BlockSize::Quarter, c).unwrap();
    }
    let (point, _) = contact(sim.grid(g), Vec3::new(4.0, 4.0, 1.25), 2.5).expect("a contact");
    assert_eq!(point, Vec3::new(4.0, 4.0, 1.0));
}

#[test]
fn a_body_whose_centre_ends_inside_a_block_meets_it_against_its_own_velocity() {
    // A point-sized body (radius 0: sub-steps of 1 mm) flying +x at 10 m/s from
    // x = −0.05 m, at (y, z) = (0.5, 0.5), into a 1 m light block at 0..1 m. Its centre's
    // first position inside the block's cell is 0 m from it: the contact has no face normal,
    // so the normal is −v̂ = −x (the body met the block against its flight). vn = −10 m/s,
    // impulse (1 + 0) · 100 kg · 10 m/s = 1,000 N·s: a cosmetic dent (500 ≤ J < 8,000), pushed
    // along −n̂ = +x, into the block. The dented bones are the four of the face x = 0, all
    // sqrt(0.5² + 0.5²) ≈ 0.707 m from the point, inside the 0.75 m cosmetic radius.
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::One, IVec3::ZERO).unwrap();
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(-0.05, 0.5, 0.5),
        velocity_mps: Vec3::new(10.0, 0.0, 0.0),
        mass_kg: 100.0,
        radius_m: 0.0,
        restitution: 0.0,
    });
    sim.step();
    let stats = *sim.world.resource::<ImpactStats>();
    assert_eq!((stats.contacts, stats.cosmetic), (1, 1), "{stats:?}");
    for b in [IVec3::ZERO, IVec3::Y, IVec3::Z, IVec3::new(0, 1, 1)] {
        let v = sim.bones(g).get(b);
        assert!(v.x > 0.0 && v.y == 0.0 && v.z == 0.0, "bone {b}: {v}");
    }
    assert_eq!(sim.bones(g).iter_nonzero().count(), 4);
}

#[test]
fn at_sixteen_ticks_a_second_a_body_aged_exactly_ten_seconds_is_still_there() {
    // At a fixed step of 1/16 s (exact in f32) tick 160 makes a body's age 160 · 0.0625 =
    // 10.0 s exactly: not past the 10 s limit ("after 10 s"), so it is still there; tick 161
    // (10.0625 s) takes it.
    let (mut sim, _) = block_sim();
    sim.world.insert_resource(FixedStep(0.0625));
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 0.5, 3.0),
        velocity_mps: Vec3::new(0.0, 0.0, 1.0),
        mass_kg: 1.0,
        radius_m: 0.1,
        restitution: 0.5,
    });
    for _ in 0..160 {
        sim.step();
    }
    assert_eq!(impactors(&mut sim).len(), 1);
    sim.step();
    assert!(impactors(&mut sim).is_empty());
}

#[test]
fn a_body_exactly_at_the_world_limit_is_still_there_and_one_past_it_is_gone() {
    // Fixed step 1/16 s, 16 m/s along +x from x = 9,999 m: 1 m a tick, in 8 sub-steps of
    // 0.125 m (radius 0.5 m: sub-steps of half of min(0.5, 0.25)), all exact in f32. After one
    // tick it is at x = 10,000 m, |p| = 10 km exactly: not beyond the limit, still there;
    // the next tick takes it to 10,001 m: gone.
    let (mut sim, _) = block_sim();
    sim.world.insert_resource(FixedStep(0.0625));
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(9_999.0, 0.0, 0.0),
        velocity_mps: Vec3::new(16.0, 0.0, 0.0),
        mass_kg: 1.0,
        radius_m: 0.5,
        restitution: 0.5,
    });
    sim.step();
    assert_eq!(impactors(&mut sim).len(), 1);
    sim.step();
    assert!(impactors(&mut sim).is_empty());
}

#[test]
fn a_chunk_as_far_as_the_best_cell_found_is_still_searched_for_a_tie() {
    // Far plates widen the grid's box; centre (4.25, 0.0, 1.125) m, radius 2.5: searched
    // chunk by chunk. Plate P at cell (17, 1, 4) (chunk (1, 0, 0), which holds the centre) is
    // 0.25 m away along y; plate Q at cell (15, 0, 4) (chunk (0, 0, 0), whose nearest point,
    // x = 4.0 m, is 0.25 m away) is 0.25 m away along x: squared 0.0625 both, exact. P is
    // found first; Q's chunk is exactly as far as P, so it must still be searched: Q's key
    // (z 4, y 0, x 15) comes before P's (4, 1, 17) and wins. Contact: (4.0, 0.0, 1.125) m.
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 1);
    let g = sim.spawn_grid(GridId(0));
    for c in [IVec3::splat(-40), IVec3::splat(60), IVec3::new(17, 1, 4), IVec3::new(15, 0, 4)] {
        sim.place(g, "light_armor", BlockSize::Quarter, c).unwrap();
    }
    let (point, _) = contact(sim.grid(g), Vec3::new(4.25, 0.0, 1.125), 2.5).expect("a contact");
    assert_eq!(point, Vec3::new(4.0, 0.0, 1.125));
}
