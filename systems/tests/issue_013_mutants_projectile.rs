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

/// The standard configuration (random pass off) whose first projectile type, renamed
/// `test_round`, has the given range; one 1 m light-armour block at the origin.
fn round_sim(max_range_m: f32) -> (Simulation, Entity) {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let def = &mut cfg.projectiles.definitions[0];
    def.name = "test_round".into();
    def.max_range_m = max_range_m;
    def.warhead = None;
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::One, IVec3::ZERO).unwrap();
    (sim, g)
}

#[test]
fn a_hit_counts_the_bones_its_dent_moved() {
    let (mut sim, g) = round_sim(100.0);
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-1.0, 0.5, 0.5),
        direction: Vec3::X,
        kind: "test_round".into(),
        speed_mps: None,
    });
    let mut moved = 0;
    for _ in 0..200 {
        sim.step();
        moved += sim.world.resource::<ProjectileStats>().bones_moved;
        if sim.world.query::<&Projectile>().iter(&sim.world).count() == 0 {
            break;
        }
    }
    let bent = sim.bones(g).iter_stored().filter(|(_, v)| *v != Vec3::ZERO).count() as u64;
    assert!(bent > 0, "the round dented the block");
    assert_eq!(moved, bent, "each bent bone was moved once, by the one hit");
}

#[test]
fn a_round_beyond_ten_kilometres_is_despawned_whatever_its_range() {
    // 10⁶ m/s for 1/60 s: 16.7 km on the first tick, away from the grid, with a range of
    // 10⁹ m: gone for leaving the world, not for its range.
    let (mut sim, _) = round_sim(1e9);
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-1.0, 0.5, 0.5),
        direction: -Vec3::X,
        kind: "test_round".into(),
        speed_mps: Some(1e6),
    });
    sim.step();
    let stats = *sim.world.resource::<ProjectileStats>();
    assert_eq!((stats.hits, stats.despawned), (0, 1), "{stats:?}");
    assert_eq!(sim.world.query::<&Projectile>().iter(&sim.world).count(), 0);
}
