//! Issue 13, point 1: exploding projectiles. What was missing: a projectile could only dent,
//! damage and penetrate; the seed's "exploding projectile" did not exist. Now a projectile
//! definition may carry a warhead (an `explosion.types` name and a fuse): on its first hit the
//! round makes its own kinetic dent and damage, stops (no penetration, even through a block it
//! destroys) and queues its explosion at the hit point, which runs in the same tick's explosion
//! phase (spec §8); a `Distance` or `EndOfRange` fuse sets it off in flight.
//!
//! Every expected number below is written out by hand from spec §5 and §6 (the arithmetic in
//! the comments), not computed by the functions under test.

use bevy_ecs::entity::Entity;
use dentlab_systems::explosion::MAX_EXPLOSIONS_PER_TICK;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// The test blast: R = 4 m, no damage (so only the push acts), S = 0.5, linear falloff.
fn blast_type() -> ExplosionType {
    ExplosionType {
        name: "test_blast".into(),
        radius_m: 4.0,
        damage: 0.0,
        deformation_intensity: 0.5,
        falloff: Falloff::Linear,
    }
}

/// A round carrying the test blast: 10 damage, 300 m/s (5 m a tick at 60 Hz), `k`, soft
/// radius 1.5 m (linear), 1000 m of range, `fuse`.
fn rocket(name: &str, damage: f32, k: f32, range: f32, fuse: Option<Fuse>) -> ProjectileDefinition {
    ProjectileDefinition {
        name: name.into(),
        damage,
        speed_mps: 300.0,
        deformation_coefficient: k,
        soft_radius_m: 1.5,
        falloff: Falloff::Linear,
        max_range_m: range,
        warhead: fuse.map(|fuse| Warhead { explosion: "test_blast".into(), fuse }),
    }
}

fn config(defs: Vec<ProjectileDefinition>) -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    cfg.explosion.types.push(blast_type());
    cfg.projectiles.definitions.extend(defs);
    cfg.validate().unwrap();
    cfg
}

/// A wall of 1 m light armour (integrity 160, resistance 0.2) at x = 10..11 m, y and z
/// 0..6 m, `layers` deep (the second layer at x = 11..12 m); grid 0.
fn wall(cfg: SimulationConfiguration, layers: i32) -> (Simulation, Entity) {
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    for x in 0..layers {
        for y in 0..6 {
            for z in 0..6 {
                sim.place(g, "light_armor", BlockSize::One, IVec3::new(40 + 4 * x, 4 * y, 4 * z))
                    .unwrap();
            }
        }
    }
    (sim, g)
}

/// Fires `kind` from (0.5, 3.3, 2.6) along +x: tick 1 flies 0.5 → 5.5 m, tick 2 5.5 → 10.5 m,
/// entering the wall's face x = 10 m at (10.0, 3.3, 2.6).
fn fire(sim: &mut Simulation, kind: &str) {
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(0.5, 3.3, 2.6),
        direction: Vec3::X,
        kind: kind.into(),
        speed_mps: None,
    });
}

fn assert_near(got: Vec3, want: [f32; 3], what: &str) {
    let want = Vec3::from_array(want);
    assert!((got - want).abs().max_element() < 2e-5, "{what}: got {got}, want {want}");
}

fn in_flight(sim: &mut Simulation) -> usize {
    sim.world.query::<&Projectile>().iter(&sim.world).count()
}

#[test]
fn a_warhead_round_detonates_at_its_hit_point_and_the_blast_pushes_the_bones_of_spec_5() {
    let (mut sim, g) =
        wall(config(vec![rocket("rocket", 10.0, 0.0, 1000.0, Some(Fuse::Impact))]), 1);
    fire(&mut sim, "rocket");
    sim.step();
    assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "tick 1: still in flight");
    sim.step();
    let hits = sim.world.resource::<ProjectileHits>().0.clone();
    assert_eq!(hits.len(), 1);
    assert_near(hits[0].point_m, [10.0, 3.3, 2.6], "hit point");
    assert_eq!(hits[0].block_min, IVec3::new(40, 12, 8));
    assert_eq!((hits[0].destroyed, hits[0].detonated), (false, true));
    let b = sim.bones(g);
    // Bone (10, 3, 3) m: bone − centre = (0, −0.3, 0.4), d = 0.5, f = 1 − 0.5/4 = 0.875,
    // push 0.5 · 0.875 · 1 m = 0.4375 along (0, −0.6, 0.8): (0, −0.2625, 0.35).
    assert_near(b.get(IVec3::new(10, 3, 3)), [0.0, -0.2625, 0.35], "bone (10, 3, 3)");
    // Bone (11, 3, 3): (1, −0.3, 0.4), d = √1.25 = 1.118034, f = 1 − 1.118034/4 = 0.720492,
    // push 0.360246; per unit of (1, −0.3, 0.4): 0.360246 / 1.118034 = 0.322214.
    assert_near(b.get(IVec3::new(11, 3, 3)), [0.322214, -0.096664, 0.128885], "bone (11, 3, 3)");
    // Bone (10, 0, 0): d = √(3.3² + 2.6²) = 4.2012 > R: at rest.
    assert_eq!(b.get(IVec3::new(10, 0, 0)), Vec3::ZERO);
    // Cause attribution: the blast, not the round (k = 0 made no kinetic dent).
    let c = b.cause(IVec3::new(10, 3, 3));
    assert_eq!(c.last, Some(Trigger::Explosion));
    assert!((c.moved_m[Trigger::Explosion.lane()] - 0.4375).abs() < 2e-5, "{c:?}");
    assert_eq!(c.moved_m[Trigger::Projectile.lane()], 0.0);
    // The block took the casing's 10 damage and stands.
    let p = *sim.world.resource::<ProjectileStats>();
    assert_eq!((p.hits, p.blocks_destroyed, p.detonations, p.dropped), (1, 0, 1, 0));
    assert_eq!(in_flight(&mut sim), 0, "the round stops at its hit");
}

#[test]
fn the_blast_runs_in_the_explosion_phase_of_the_tick_the_round_hits() {
    let (mut sim, _) =
        wall(config(vec![rocket("rocket", 10.0, 0.0, 1000.0, Some(Fuse::Impact))]), 1);
    fire(&mut sim, "rocket");
    sim.step();
    assert_eq!(sim.world.resource::<ExplosionStats>().explosions, 0);
    sim.step();
    // The projectile phase queued it and the explosion phase ran it, both on tick 2.
    assert_eq!(sim.world.resource::<ProjectileStats>().detonations, 1);
    let x = *sim.world.resource::<ExplosionStats>();
    assert_eq!((x.explosions, x.bones_moved > 0), (1, true));
    assert!(sim.world.resource::<ExplosionQueue>().0.is_empty(), "nothing left for tick 3");
    sim.step();
    assert_eq!(sim.world.resource::<ExplosionStats>().explosions, 0);
}

#[test]
fn a_warhead_round_also_makes_its_own_kinetic_dent() {
    // k = 0.2 into light armour (r = 0.2), soft radius 1.5 m linear. Bone (10, 3, 3) is
    // 0.5 m from the hit point: kinetic dent along +x of 0.2 · (1 − 0.2) · (1 − 0.5/1.5) · 1 m
    // = 0.2 · 0.8 · 0.666667 = 0.106667, then the blast's (0, −0.2625, 0.35) of the test above.
    let (mut sim, g) =
        wall(config(vec![rocket("rocket", 10.0, 0.2, 1000.0, Some(Fuse::Impact))]), 1);
    fire(&mut sim, "rocket");
    sim.step();
    sim.step();
    let b = sim.bones(g);
    assert_near(b.get(IVec3::new(10, 3, 3)), [0.106667, -0.2625, 0.35], "bone (10, 3, 3)");
    let c = b.cause(IVec3::new(10, 3, 3));
    assert!((c.moved_m[Trigger::Projectile.lane()] - 0.106667).abs() < 2e-5, "{c:?}");
    assert!((c.moved_m[Trigger::Explosion.lane()] - 0.4375).abs() < 2e-5, "{c:?}");
    assert_eq!(c.last, Some(Trigger::Explosion), "the blast comes after the dent");
}

#[test]
fn a_warhead_round_does_not_penetrate_a_block_it_destroys() {
    // 1000 kinetic damage against 160 a block: a plain round goes through both layers (160 +
    // 160 spent, 680 left), a warhead round destroys the first block and stops there.
    let cfg = config(vec![
        rocket("slug", 1000.0, 0.0, 1000.0, None),
        rocket("rocket", 1000.0, 0.0, 1000.0, Some(Fuse::Impact)),
    ]);
    let (mut plain, pg) = wall(cfg.clone(), 2);
    fire(&mut plain, "slug");
    plain.step();
    plain.step();
    let p = *plain.world.resource::<ProjectileStats>();
    assert_eq!((p.hits, p.blocks_destroyed, p.detonations), (1, 1, 0));
    assert_eq!(in_flight(&mut plain), 1, "tick 2 ends at x = 10.5 m, inside the first layer");
    plain.step();
    assert!(!plain.grid(pg).is_occupied(IVec3::new(44, 12, 8)), "tick 3 destroys the second");

    let (mut sim, g) = wall(cfg, 2);
    fire(&mut sim, "rocket");
    sim.step();
    sim.step();
    let p = *sim.world.resource::<ProjectileStats>();
    assert_eq!((p.hits, p.blocks_destroyed, p.detonations), (1, 1, 1));
    let hit = &sim.world.resource::<ProjectileHits>().0[0];
    assert_eq!((hit.destroyed, hit.detonated), (true, true));
    assert!(!sim.grid(g).is_occupied(IVec3::new(40, 12, 8)), "the block hit is destroyed");
    assert_eq!(in_flight(&mut sim), 0);
    sim.step();
    assert!(sim.grid(g).is_occupied(IVec3::new(44, 12, 8)), "the one behind it stands");
}

#[test]
fn a_distance_fuse_bursts_in_the_air_at_its_distance() {
    // Fuse at 7 m of flight: tick 1 flies 5 m, tick 2 reaches 7 m at x = 0.5 + 7 = 7.5 m,
    // 2.5 m before the wall, and bursts at (7.5, 3.3, 2.6).
    let (mut sim, g) =
        wall(config(vec![rocket("flak", 10.0, 0.0, 1000.0, Some(Fuse::Distance(7.0)))]), 1);
    fire(&mut sim, "flak");
    sim.step();
    assert_eq!(sim.world.resource::<ProjectileStats>().detonations, 0);
    sim.step();
    let p = *sim.world.resource::<ProjectileStats>();
    assert_eq!((p.hits, p.detonations), (0, 1));
    assert_eq!(in_flight(&mut sim), 0);
    // Bone (10, 3, 3): (2.5, −0.3, 0.4) from the centre, d = √6.5 = 2.549510,
    // f = 1 − 2.549510/4 = 0.362623, push 0.181311; per unit: 0.181311 / 2.549510 = 0.071116.
    assert_near(
        sim.bones(g).get(IVec3::new(10, 3, 3)),
        [0.177790, -0.021335, 0.028446],
        "(10, 3, 3)",
    );
    // Bone (11, 3, 3): (3.5, −0.3, 0.4), d = √12.5 = 3.535534, f = 0.116117, push 0.058058;
    // per unit 0.016422.
    assert_near(
        sim.bones(g).get(IVec3::new(11, 3, 3)),
        [0.057475, -0.004926, 0.006569],
        "(11, 3, 3)",
    );
}

#[test]
fn an_end_of_range_fuse_bursts_where_the_range_runs_out_and_an_impact_fuse_vanishes_there() {
    // Range 7 m: the same point as the distance fuse above, (7.5, 3.3, 2.6).
    let (mut sim, g) =
        wall(config(vec![rocket("long", 10.0, 0.0, 7.0, Some(Fuse::EndOfRange))]), 1);
    fire(&mut sim, "long");
    sim.step();
    sim.step();
    assert_eq!(sim.world.resource::<ProjectileStats>().detonations, 1);
    assert_near(
        sim.bones(g).get(IVec3::new(10, 3, 3)),
        [0.177790, -0.021335, 0.028446],
        "(10, 3, 3)",
    );
    // Range 5 m: after tick 1 (0.5 → 5.5 m, 5 m flown) an impact fuse, or a distance fuse
    // past the range (6 m), vanishes unexploded, 4.5 m before the wall.
    let cfg = config(vec![
        rocket("short", 10.0, 0.0, 5.0, Some(Fuse::Impact)),
        rocket("late", 10.0, 0.0, 5.0, Some(Fuse::Distance(6.0))),
    ]);
    for kind in ["short", "late"] {
        let (mut sim, g) = wall(cfg.clone(), 1);
        fire(&mut sim, kind);
        sim.step();
        let p = *sim.world.resource::<ProjectileStats>();
        assert_eq!((p.hits, p.detonations, p.despawned), (0, 0, 1), "{kind}");
        sim.step();
        assert_eq!(sim.world.resource::<ExplosionStats>().explosions, 0, "{kind}");
        assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "{kind}");
    }
}

#[test]
fn a_round_in_flight_keeps_the_warhead_it_was_fired_with() {
    let (mut sim, g) =
        wall(config(vec![rocket("rocket", 10.0, 0.0, 1000.0, Some(Fuse::Impact))]), 1);
    fire(&mut sim, "rocket");
    sim.step();
    // Between fire and hit the blast is made twice as strong: the round carries the old one.
    let mut cfg = sim.world.resource::<SimulationConfiguration>().clone();
    cfg.explosion.types.last_mut().unwrap().deformation_intensity = 1.0;
    sim.world.insert_resource(cfg);
    sim.step();
    assert_near(sim.bones(g).get(IVec3::new(10, 3, 3)), [0.0, -0.2625, 0.35], "bone (10, 3, 3)");
}

#[test]
fn detonations_beyond_the_explosions_per_tick_are_dropped_and_counted() {
    let (mut sim, g) =
        wall(config(vec![rocket("rocket", 10.0, 0.0, 1000.0, Some(Fuse::Impact))]), 1);
    fire(&mut sim, "rocket");
    sim.step();
    // Tick 2 already holds the most explosions a tick runs (small blasts far from the wall).
    for _ in 0..MAX_EXPLOSIONS_PER_TICK {
        sim.push_event(Explosion {
            grid: GridId(0),
            centre_m: Vec3::new(-50.0, 0.0, 0.0),
            radius_m: 0.5,
            damage: 0.0,
            deformation_intensity: 0.5,
            falloff: Falloff::Linear,
        });
    }
    sim.step();
    let p = *sim.world.resource::<ProjectileStats>();
    assert_eq!((p.hits, p.detonations, p.dropped), (1, 1, 1));
    assert_eq!(sim.world.resource::<ExplosionStats>().explosions, MAX_EXPLOSIONS_PER_TICK as u64);
    assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "the dropped blast moved nothing");
    assert_eq!(in_flight(&mut sim), 0, "the round is spent all the same");
}

#[test]
fn a_warhead_naming_an_unknown_explosion_type_is_refused_with_its_path() {
    let mut cfg = SimulationConfiguration::standard();
    cfg.projectiles.definitions.push(rocket("rocket", 10.0, 0.0, 1000.0, Some(Fuse::Impact)));
    let errs = cfg.validate().unwrap_err().0;
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].path, "projectiles.definitions[3].warhead.explosion");
    assert!(
        errs[0].message.starts_with(
            "no explosion type \"test_blast\" in explosion.types (it has \"warhead\", \
             \"grenade\", \"missile_warhead\")"
        ),
        "{}",
        errs[0].message
    );
}
