//! Issue 13, point 2 (the state hash): version 1 of the state hash left out a projectile's
//! soft radius, deformation coefficient and falloff, a thrown body's mass, radius and
//! restitution, and the configuration in force, so two states that run differently from the
//! next tick on hashed the same. Version 2 hashes everything that can change a later tick;
//! version 1 stays computable (replays recorded under it still check), and gives the same
//! hash to every pair below — which is what it missed.

use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// A wall block, one projectile and one thrown body in flight, as a tick leaves them.
fn world() -> Simulation {
    let mut sim = Simulation::new(SimulationConfiguration::standard(), 3);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(40, 0, 0)).unwrap();
    sim.world.spawn(Projectile {
        id: 1,
        grid: GridId(0),
        position_m: Vec3::new(1.0, 0.5, 0.5),
        velocity_mps: Vec3::new(150.0, 0.0, 0.0),
        damage: 50.0,
        deformation_coefficient: 0.0,
        soft_radius_m: 0.75,
        falloff: Falloff::Linear,
        travelled_m: 2.5,
        max_range_m: 3000.0,
        warhead: Some(ProjectileWarhead {
            radius_m: 4.0,
            damage: 400.0,
            deformation_intensity: 0.3,
            falloff: Falloff::Smoothstep,
            fuse: Fuse::Impact,
        }),
    });
    sim.world.spawn(Impactor {
        id: 2,
        grid: GridId(0),
        position_m: Vec3::new(10.5, 0.5, 4.0),
        velocity_mps: Vec3::new(0.0, 0.0, -12.0),
        mass_kg: 250.0,
        radius_m: 0.4,
        restitution: 0.0,
        age_ticks: 3,
    });
    sim.world.resource_mut::<SpawnCounter>().0 = 2;
    sim
}

fn hashes(sim: &mut Simulation) -> (u64, u64) {
    (sim.state_hash_v(StateHashVersion::V1), sim.state_hash_v(StateHashVersion::V2))
}

fn with_projectile(f: impl Fn(&mut Projectile)) -> Simulation {
    let mut sim = world();
    let mut q = sim.world.query::<&mut Projectile>();
    for mut p in q.iter_mut(&mut sim.world) {
        f(&mut p);
    }
    sim
}

fn with_impactor(f: impl Fn(&mut Impactor)) -> Simulation {
    let mut sim = world();
    let mut q = sim.world.query::<&mut Impactor>();
    for mut i in q.iter_mut(&mut sim.world) {
        f(&mut i);
    }
    sim
}

fn with_config(f: impl Fn(&mut SimulationConfiguration)) -> Simulation {
    let mut sim = world();
    f(&mut sim.world.resource_mut::<SimulationConfiguration>());
    sim
}

fn warhead(p: &mut Projectile) -> &mut ProjectileWarhead {
    p.warhead.as_mut().unwrap()
}

#[test]
fn version_2_sees_every_newly_hashed_field_and_version_1_does_not() {
    let (v1, v2) = hashes(&mut world());
    let cases: Vec<(&str, Simulation)> = vec![
        ("projectile k", with_projectile(|p| p.deformation_coefficient = 0.5)),
        ("projectile soft radius", with_projectile(|p| p.soft_radius_m = 1.5)),
        ("projectile falloff", with_projectile(|p| p.falloff = Falloff::Quadratic)),
        ("projectile range", with_projectile(|p| p.max_range_m = 10.0)),
        ("projectile without warhead", with_projectile(|p| p.warhead = None)),
        ("warhead radius", with_projectile(|p| warhead(p).radius_m = 5.0)),
        ("warhead damage", with_projectile(|p| warhead(p).damage = 401.0)),
        ("warhead intensity", with_projectile(|p| warhead(p).deformation_intensity = 0.4)),
        ("warhead falloff", with_projectile(|p| warhead(p).falloff = Falloff::Linear)),
        ("warhead fuse", with_projectile(|p| warhead(p).fuse = Fuse::EndOfRange)),
        ("warhead fuse distance", with_projectile(|p| warhead(p).fuse = Fuse::Distance(9.0))),
        ("impactor mass", with_impactor(|i| i.mass_kg = 251.0)),
        ("impactor radius", with_impactor(|i| i.radius_m = 0.5)),
        ("impactor restitution", with_impactor(|i| i.restitution = 0.5)),
        ("spawn counter", {
            let mut s = world();
            s.world.resource_mut::<SpawnCounter>().0 = 7;
            s
        }),
        ("fixed step", {
            let mut s = world();
            s.world.insert_resource(FixedStep(1.0 / 30.0));
            s
        }),
        ("MaxBoneOffset", with_config(|c| c.bone_deformation.max_bone_offset_m = 0.5)),
        ("a projectile type", with_config(|c| c.projectiles.definitions[2].damage = 1.0)),
        ("a block type", with_config(|c| c.blocks[2].deformation_resistance = 0.3)),
        ("the random range", with_config(|c| c.random_deformation.max_intensity = 0.1)),
    ];
    let mut seen = vec![v2];
    for (what, mut sim) in cases {
        let (w1, w2) = hashes(&mut sim);
        assert_eq!(w1, v1, "{what}: version 1 never read it");
        assert_ne!(w2, v2, "{what}: version 2 must see it");
        assert!(!seen.contains(&w2), "{what}: hashes like another case");
        seen.push(w2);
    }
}

#[test]
fn version_2_still_folds_negative_zero_and_ignores_entity_ids() {
    let (_, v2) = hashes(&mut world());
    let mut sim = with_projectile(|p| p.deformation_coefficient = -0.0);
    assert_eq!(hashes(&mut sim).1, v2, "−0.0 is +0.0");
    // The same bodies spawned after an unrelated entity: other entity ids, the same hash.
    let mut other = Simulation::new(SimulationConfiguration::standard(), 3);
    other.world.spawn_empty();
    let g = other.spawn_grid(GridId(0));
    other.place(g, "light_armor", BlockSize::One, IVec3::new(40, 0, 0)).unwrap();
    let mut q = world();
    let bodies: Vec<Projectile> = q.world.query::<&Projectile>().iter(&q.world).cloned().collect();
    let thrown: Vec<Impactor> = q.world.query::<&Impactor>().iter(&q.world).cloned().collect();
    other.world.spawn(thrown[0].clone());
    other.world.spawn(bodies[0].clone());
    other.world.resource_mut::<SpawnCounter>().0 = 2;
    assert_eq!(hashes(&mut other).1, v2);
}

#[test]
fn the_latest_version_is_2_and_state_hash_is_it() {
    assert_eq!(StateHashVersion::LATEST, StateHashVersion::V2);
    assert_eq!(StateHashVersion::from_number(1), Some(StateHashVersion::V1));
    assert_eq!(StateHashVersion::from_number(3), None);
    let mut sim = world();
    assert_eq!(sim.state_hash(), sim.state_hash_v(StateHashVersion::V2));
}
