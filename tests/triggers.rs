//! Triggers 2–4, repair and cause attribution, rule by rule (spec §5–§7).

mod common;

use common::*;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

fn no_random() -> SimulationConfiguration {
    pattern_only()
}

fn explosion(centre: Vec3, radius: f32, damage: f32, s: f32, falloff: Falloff) -> Explosion {
    Explosion {
        grid: GridId(0),
        centre_m: centre,
        radius_m: radius,
        damage,
        deformation_intensity: s,
        falloff,
    }
}

#[test]
fn a_symmetric_explosion_gives_symmetric_bones() {
    // An 8 m cube of 1 m blocks, exploded at its exact centre without damage.
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(8), BlockSize::One);
    sim.push_event(explosion(Vec3::splat(4.0), 3.5, 0.0, 0.3, Falloff::Linear));
    sim.step();
    let bones = sim.bones(g);
    let mut checked = 0;
    for (b, v) in bones.iter_nonzero() {
        let m = IVec3::splat(8) - b; // mirror through the centre bone (4, 4, 4)
        assert_eq!(bones.get(m), -v, "bone {b} vs its mirror {m}");
        let sw = IVec3::new(b.y, b.x, b.z); // and the x ↔ y swap
        assert_eq!(bones.get(sw), Vec3::new(v.y, v.x, v.z));
        checked += 1;
    }
    assert!(checked > 50);
    // Away from the centre, never toward it.
    for (b, v) in bones.iter_nonzero() {
        assert!(v.dot(b.as_vec3() - Vec3::splat(4.0)) > 0.0);
    }
}

#[test]
fn explosion_damage_decays_with_distance_and_destroyed_blocks_run_their_pattern() {
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::new(12, 1, 1), BlockSize::One);
    let hp = |sim: &mut Simulation, x: i32| {
        sim.grid(g)
            .block_at(IVec3::new(4 * x, 0, 0))
            .and_then(|(e, _)| sim.world.get::<Integrity>(e).map(|i| i.0))
    };
    let full = hp(&mut sim, 5).unwrap();
    // 170 damage at the centre of block 0 (light 1 m armour has 160): block 0 is destroyed,
    // block 1 (1 m away) takes 148.75 and survives, blocks from 8 m on are untouched.
    sim.push_event(explosion(Vec3::new(0.5, 0.5, 0.5), 8.0, 170.0, 0.1, Falloff::Linear));
    sim.step();
    assert!(hp(&mut sim, 0).is_none(), "block at the centre destroyed");
    let mut last = 0.0;
    for x in 1..8 {
        let h = hp(&mut sim, x).unwrap();
        assert!(h >= last, "integrity grows with distance: block {x}");
        last = h;
    }
    assert_eq!(hp(&mut sim, 9), Some(full), "beyond R: no damage");
    assert_eq!(sim.world.resource::<DestructionLog>().0.len(), 1);
}

#[test]
fn only_bones_of_surviving_blocks_move() {
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    // One lonely 1 m block far from another: the explosion destroys the first.
    sim.place(g, "light_armor", BlockSize::One, IVec3::ZERO).unwrap();
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(12, 0, 0)).unwrap();
    sim.push_event(explosion(Vec3::new(0.5, 0.5, 0.5), 6.0, 1e6, 0.2, Falloff::Linear));
    sim.step();
    let bones = sim.bones(g);
    // The destroyed block's bones (0..=1) belong to nothing now and stay at rest.
    assert_eq!(bones.get(IVec3::ZERO), Vec3::ZERO);
    assert_eq!(bones.get(IVec3::new(1, 1, 1)), Vec3::ZERO);
    // The survivor is 3 m away, well inside the 6 m radius (damage 1e6 · f kills it too:
    // so use a second run with less damage to see it move).
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    sim.place(g, "light_armor", BlockSize::One, IVec3::ZERO).unwrap();
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(12, 0, 0)).unwrap();
    sim.push_event(explosion(Vec3::new(0.5, 0.5, 0.5), 6.0, 300.0, 0.2, Falloff::Linear));
    sim.step();
    let bones = sim.bones(g);
    assert!(!sim.grid(g).is_occupied(IVec3::ZERO), "near block destroyed");
    assert!(sim.grid(g).is_occupied(IVec3::new(12, 0, 0)), "far block survives");
    assert_eq!(bones.get(IVec3::ZERO), Vec3::ZERO);
    assert!(bones.get(IVec3::new(3, 0, 0)).x > 0.0, "the survivor's bones are pushed away");
    assert_eq!(bones.cause(IVec3::new(3, 0, 0)).last, Some(Trigger::Explosion));
}

fn wall(sim: &mut Simulation, g: bevy_ecs::entity::Entity, layers: i32, kind: &str) {
    for x in 0..layers {
        for y in -2..2 {
            for z in -2..2 {
                sim.place(g, kind, BlockSize::One, IVec3::new(40 + 4 * x, 4 * y, 4 * z)).unwrap();
            }
        }
    }
}

fn fire(sim: &mut Simulation, from: Vec3, dir: Vec3, kind: &str, speed: Option<f32>) {
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: from,
        direction: dir,
        kind: kind.into(),
        speed_mps: speed,
    });
}

fn run_until_quiet(sim: &mut Simulation, max_ticks: u32) {
    for _ in 0..max_ticks {
        sim.step();
        let n = sim.world.query::<&Projectile>().iter(&sim.world).count()
            + sim.world.query::<&Impactor>().iter(&sim.world).count();
        if n == 0 {
            return;
        }
    }
}

#[test]
fn penetration_depth_grows_with_damage() {
    let mut depth = Vec::new();
    for damage in [100.0, 300.0, 700.0, 1500.0] {
        let mut cfg = no_random();
        cfg.projectiles.definitions[1].damage = damage;
        let (mut sim, g) = sim_with_grid(cfg, 1);
        wall(&mut sim, g, 10, "light_armor");
        fire(&mut sim, Vec3::new(0.0, 0.3, 0.3), Vec3::X, "large_caliber", None);
        run_until_quiet(&mut sim, 200);
        let gone =
            (0..10).filter(|x| !sim.grid(g).is_occupied(IVec3::new(40 + 4 * x, 1, 1))).count();
        depth.push(gone);
    }
    // Light 1 m armour has 160 hit points: 100 dents, 300 goes through one, 700 four, 1500 nine.
    assert_eq!(depth, vec![0, 1, 4, 9]);
}

fn dent_at_entry(cfg: SimulationConfiguration, kind: &str) -> f32 {
    let (mut sim, g) = sim_with_grid(cfg, 1);
    wall(&mut sim, g, 1, kind);
    fire(&mut sim, Vec3::new(0.0, 0.1, 0.1), Vec3::X, "small_caliber", None);
    run_until_quiet(&mut sim, 200);
    sim.bones(g).get(IVec3::new(10, 0, 0)).x
}

#[test]
fn a_hit_reports_its_entry_point_and_face_normal() {
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    wall(&mut sim, g, 1, "heavy_armor");
    let _ = g;
    fire(&mut sim, Vec3::new(0.0, 0.3, 0.6), Vec3::X, "small_caliber", Some(600.0));
    let mut hit = None;
    for _ in 0..10 {
        sim.step();
        if let Some(h) = sim.world.resource::<ProjectileHits>().0.first() {
            hit = Some(h.clone());
            break;
        }
    }
    let h = hit.expect("the wall is hit");
    assert_eq!(h.normal, Vec3::NEG_X, "entered through the -x face");
    assert!((h.point_m - Vec3::new(10.0, 0.3, 0.6)).length() < 1e-4, "{}", h.point_m);
    assert_eq!(h.block_min, IVec3::new(40, 0, 0));
    assert!(!h.destroyed);
}

#[test]
fn projectile_dents_scale_with_the_coefficient_and_with_one_minus_resistance() {
    let base = no_random();
    let d1 = dent_at_entry(base.clone(), "light_armor");
    assert!(d1 > 0.0, "the dent points along the flight");
    let mut double = base.clone();
    double.projectiles.definitions[0].deformation_coefficient *= 2.0;
    assert!((dent_at_entry(double, "light_armor") - 2.0 * d1).abs() < 1e-6);
    // Heavy armour resists 0.6 against light's 0.2: dents (1 − 0.6) / (1 − 0.2) as deep.
    let heavy = dent_at_entry(base, "heavy_armor");
    assert!((heavy / d1 - 0.4 / 0.8).abs() < 1e-5, "{heavy} vs {d1}");
}

#[test]
#[allow(clippy::disallowed_methods)] // powf only picks test speeds, outside the simulation
fn a_projectile_at_any_speed_stops_at_the_first_block_on_its_path() {
    // From 5 km/s down to 5 m/s, at angles: the block hit is the nearest one the ray meets.
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((rng >> 40) as f32) / (1u64 << 24) as f32
    };
    for case in 0..60 {
        let (mut sim, g) = sim_with_grid(no_random(), 1);
        wall(&mut sim, g, 3, "heavy_armor");
        let speed = 5.0 * 1000f32.powf(next());
        let origin = Vec3::new(-5.0 - 30.0 * next(), 10.0 * next() - 5.0, 10.0 * next() - 5.0);
        let target = Vec3::new(10.5 + 3.0 * next(), 3.8 * next() - 1.9, 3.8 * next() - 1.9);
        let dir = (target - origin).normalize();
        // Brute force: the block whose box the ray enters first (slab test on every block).
        let mut expected = None;
        let mut best = f32::INFINITY;
        for (_, b) in sim.grid(g).blocks() {
            let lo = b.min.as_vec3() * CELL_SIZE_M;
            let hi = b.max_exclusive().as_vec3() * CELL_SIZE_M;
            let (t0, t1) = ((lo - origin) / dir, (hi - origin) / dir);
            let near = t0.min(t1).max_element();
            let far = t0.max(t1).min_element();
            if near <= far && far >= 0.0 && near < best {
                best = near;
                expected = Some(b.min);
            }
        }
        let expected = expected.expect("the ray meets the wall");
        let mut cfg_damage = sim.world.resource::<SimulationConfiguration>().clone();
        cfg_damage.projectiles.definitions[0].damage = 1.0; // never destroys: it stops
        *sim.world.resource_mut::<SimulationConfiguration>() = cfg_damage;
        fire(&mut sim, origin, dir, "small_caliber", Some(speed));
        run_until_quiet(&mut sim, 100_000);
        let damaged: Vec<IVec3> = sim
            .world
            .query::<(&Block, &Integrity)>()
            .iter(&sim.world)
            .filter(|(_, i)| i.0 < 640.0)
            .map(|(b, _)| b.min)
            .collect();
        assert_eq!(damaged, vec![expected], "case {case}: speed {speed}, from {origin} dir {dir}");
    }
}

fn impact(sim: &mut Simulation, point: Vec3, normal: Vec3, j: f32) {
    sim.push_event(Impact { grid: GridId(0), point_m: point, normal, impulse: j });
    sim.step();
}

#[test]
fn light_impacts_follow_the_min_max_band_and_dent_against_the_normal() {
    let s = GridImpactDamageSettingsConfiguration::default();
    let probe = |j: f32| {
        let mut cfg = no_random();
        cfg.grid_impact_damage_settings.damage_per_impulse = 0.01; // damages, does not destroy
        let (mut sim, g) = sim_with_grid(cfg, 1);
        fill(&mut sim, g, IVec3::ZERO, IVec3::new(3, 3, 1), BlockSize::One);
        // The top face (z = 1 m) of the middle block, at a bone.
        impact(&mut sim, Vec3::new(1.0, 1.0, 1.0), Vec3::Z, j);
        let hp = sim
            .grid(g)
            .block_at(IVec3::new(5, 5, 2))
            .map(|(e, _)| sim.world.get::<Integrity>(e).unwrap().0);
        (sim.bones(g).get(IVec3::new(1, 1, 1)), hp, sim.bones(g).cause(IVec3::new(1, 1, 1)))
    };
    let full_hp = probe(0.0).1;
    // Below the minimum: nothing.
    assert_eq!(probe(s.min_cosmetic_deformation_impulse * 0.99).0, Vec3::ZERO);
    // At the maximum: the full dent, straight into the block (against the normal).
    let (v, hp, cause) = probe(s.max_cosmetic_deformation_impulse);
    let full = s.cosmetic_max * 1.0 * 1.0; // t · deformation_ratio · cosmetic_max · M, f(0) = 1
    assert!((v - Vec3::new(0.0, 0.0, -full)).length() < 1e-6, "{v}");
    assert_eq!(hp, full_hp, "cosmetic impacts never damage");
    assert_eq!(cause.last, Some(Trigger::Impact));
    // Half way: half the dent.
    let mid = (s.min_cosmetic_deformation_impulse + s.max_cosmetic_deformation_impulse) * 0.5;
    assert!((probe(mid).0.z + full * 0.5).abs() < 1e-6);
    // At or above the threshold: damage and no cosmetic dent.
    let (v, hp, _) = probe(s.damage_impulse_threshold);
    assert_eq!(v, Vec3::ZERO);
    assert!(hp < full_hp, "damaged");
}

#[test]
fn a_thrown_body_makes_an_impact_from_its_normal_velocity() {
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::new(3, 3, 1), BlockSize::One);
    // 300 kg at 10 m/s straight down: J = m·v = 3000 N·s, inside the cosmetic band.
    sim.push_event(ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(1.5, 1.5, 3.0),
        velocity_mps: Vec3::new(0.0, 0.0, -10.0),
        mass_kg: 300.0,
        radius_m: 0.3,
        restitution: 0.0,
    });
    run_until_quiet(&mut sim, 120);
    let v = sim.bones(g).get(IVec3::new(1, 1, 1));
    assert!(v.z < 0.0 && v.x.abs() < 1e-6 && v.y.abs() < 1e-6, "dented straight in: {v}");
    assert_eq!(sim.world.query::<&Impactor>().iter(&sim.world).count(), 0, "stopped");
}

#[test]
fn repair_converges_to_rest() {
    let (mut sim, g) = sim_with_grid(SimulationConfiguration::standard(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::One);
    act(&mut sim, IVec3::splat(5), BlockAction::DestroyByDamage);
    let before: f32 = moved(&sim, g).iter().map(|(_, v)| v.length()).sum();
    assert!(before > 0.0);
    let mut last = before;
    for _ in 0..40 {
        for c in [
            IVec3::new(0, 5, 5),
            IVec3::new(9, 5, 5),
            IVec3::new(5, 0, 5),
            IVec3::new(5, 9, 5),
            IVec3::new(5, 5, 0),
            IVec3::new(5, 5, 9),
        ] {
            sim.push_event(BlockEvent {
                grid: GridId(0),
                cell: c,
                action: BlockAction::Repair(0.5),
            });
        }
        sim.step();
        let now: f32 = moved(&sim, g).iter().map(|(_, v)| v.length()).sum();
        assert!(now <= last);
        last = now;
    }
    assert!(last < before * 1e-6, "{last} of {before} left");
}

#[test]
fn attribution_sums_each_trigger_separately() {
    let (mut sim, g) = sim_with_grid(no_random(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::One);
    act(&mut sim, IVec3::splat(5), BlockAction::DestroyByDamage);
    let b = IVec3::ONE;
    let after_destruction = sim.bones(g).cause(b);
    assert_eq!(after_destruction.last, Some(Trigger::Destruction));
    assert!(after_destruction.moved_m[Trigger::Destruction.lane()] > 0.0);
    sim.push_event(explosion(Vec3::splat(-1.0), 4.0, 0.0, 0.1, Falloff::Linear));
    sim.step();
    let c = sim.bones(g).cause(b);
    assert_eq!(c.last, Some(Trigger::Explosion));
    assert_eq!(
        c.moved_m[Trigger::Destruction.lane()],
        after_destruction.moved_m[Trigger::Destruction.lane()]
    );
    assert!(c.moved_m[Trigger::Explosion.lane()] > 0.0);
}
