//! Issue 13, mutation testing: explosions (systems/src/explosion.rs). The hand-computed
//! explosion tests all blow up at the origin, where a block centre's distance to the blast
//! is the same whether the centre is subtracted or added, so a sign slip in the damage
//! distance went unseen; and an explosion whose radius is zero or not a number must touch
//! nothing at all, not even the bones' bookkeeping.

use bevy_ecs::entity::Entity;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// The standard configuration, random pass off, `MaxBoneOffset` 0.5 m, and a 1 m `probe`
/// type of integrity 1000 (light armour otherwise).
fn sim_with_probes(mins: &[IVec3]) -> (Simulation, Entity) {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    cfg.bone_deformation.max_bone_offset_m = 0.5;
    let i = cfg.block_kind("light_armor", BlockSize::One).unwrap().0 as usize;
    let mut def = cfg.blocks[i].clone();
    def.name = "probe".into();
    def.integrity = 1000.0;
    cfg.blocks.push(def);
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    for &m in mins {
        sim.place(g, "probe", BlockSize::One, m).unwrap();
    }
    (sim, g)
}

fn integrity(sim: &Simulation, g: Entity, cell: IVec3) -> Option<f32> {
    let (e, _) = sim.grid(g).block_at(cell)?;
    Some(sim.world.get::<Integrity>(e).unwrap().0)
}

#[test]
fn an_explosion_away_from_the_origin_damages_by_the_distance_to_its_own_centre() {
    // Blocks at cells x = 36 (centre 9.5, 0.5, 0.5 m) and x = 0 (centre 0.5, 0.5, 0.5 m). The
    // blast at (10, 0.5, 0.5) m, R = 2 m, linear, damage 400: the first block's centre is
    // 0.5 m away, x = 0.25, f = 0.75, damage 300 → integrity 700 (exact); the second is
    // 9.5 m away, beyond R.
    let (mut sim, g) = sim_with_probes(&[IVec3::new(36, 0, 0), IVec3::ZERO]);
    sim.push_event(Explosion {
        grid: GridId(0),
        centre_m: Vec3::new(10.0, 0.5, 0.5),
        radius_m: 2.0,
        damage: 400.0,
        deformation_intensity: 0.5,
        falloff: Falloff::Linear,
    });
    sim.step();
    assert_eq!(integrity(&sim, g, IVec3::new(36, 0, 0)), Some(700.0));
    assert_eq!(integrity(&sim, g, IVec3::ZERO), Some(1000.0));
    let stats = *sim.world.resource::<ExplosionStats>();
    assert_eq!((stats.explosions, stats.blocks_damaged, stats.blocks_destroyed), (1, 1, 0));
    assert_eq!(stats.dropped, 0, "one explosion queued, one run");
    // Bone (10, 0, 0) lies √0.5 m from the centre, along (0, −1, −1)/√2: it moves
    // S · f · M = 0.5 · (1 − √0.5 / 2) · 0.5 = 0.161612 m that way. Bone (0, 0, 0), of the
    // far block, stays.
    let v = sim.bones(g).get(IVec3::new(10, 0, 0));
    let want = 0.25 * (1.0 - 0.5f32.sqrt() / 2.0);
    assert!((v.length() - want).abs() < 1e-6, "{v}: {want}");
    assert!((v.y - v.z).abs() < 1e-7 && v.x == 0.0 && v.y < 0.0, "{v}");
    assert_eq!(sim.bones(g).get(IVec3::ZERO), Vec3::ZERO);
}

#[test]
fn an_explosion_whose_radius_is_zero_negative_or_not_a_number_touches_nothing() {
    for radius_m in [0.0, -0.0, -3.0, f32::NAN] {
        // Centred exactly on a block's centre and on a bone.
        let (mut sim, g) = sim_with_probes(&[IVec3::ZERO]);
        for centre_m in [Vec3::splat(0.5), Vec3::ZERO] {
            sim.push_event(Explosion {
                grid: GridId(0),
                centre_m,
                radius_m,
                damage: 400.0,
                deformation_intensity: 0.5,
                falloff: Falloff::Linear,
            });
        }
        sim.step();
        assert_eq!(integrity(&sim, g, IVec3::ZERO), Some(1000.0), "R = {radius_m}");
        let stats = *sim.world.resource::<ExplosionStats>();
        assert_eq!(
            (stats.explosions, stats.blocks_damaged, stats.bones_moved),
            (2, 0, 0),
            "R = {radius_m}"
        );
        assert!(sim.bones(g).iter_stored().all(|(_, v)| v == Vec3::ZERO), "R = {radius_m}");
        let guard = *sim.world.resource::<ConstraintStats>();
        assert_eq!(guard.bones_checked, 0, "R = {radius_m}: no bone was touched");
    }
}

#[test]
fn a_block_whose_centre_lies_at_the_radius_is_not_damaged_or_counted() {
    // The block's centre (0.5, 0.5, 0.5) m lies exactly R = 2 m from the blast at
    // (2.5, 0.5, 0.5): x = 1, f = 0, no damage, and it is not counted as damaged.
    let (mut sim, g) = sim_with_probes(&[IVec3::ZERO]);
    sim.push_event(Explosion {
        grid: GridId(0),
        centre_m: Vec3::new(2.5, 0.5, 0.5),
        radius_m: 2.0,
        damage: 400.0,
        deformation_intensity: 0.5,
        falloff: Falloff::Linear,
    });
    sim.step();
    assert_eq!(integrity(&sim, g, IVec3::ZERO), Some(1000.0));
    let stats = *sim.world.resource::<ExplosionStats>();
    assert_eq!((stats.explosions, stats.blocks_damaged), (1, 0));
}
