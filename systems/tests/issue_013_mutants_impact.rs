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
