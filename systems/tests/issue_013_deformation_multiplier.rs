//! Issue 13: rules applied unevenly to rigid blocks. Projectiles and impacts skipped a rigid
//! block (`uses_deformation = false`) they hit and its destruction ran no pattern, but an
//! explosion pushed its bones (a 6 × 6 × 6 grid of rigid blocks under a warhead: 343 bones
//! moved), and any trigger pushed the bones a rigid block shares with a deformable neighbour,
//! so its mesh, which samples them, bent. Spec §2 now has the seed's multiplier: every push a
//! bone gets from any trigger is scaled by the smallest `deformation_multiplier` among the
//! blocks it belongs to (0 for a rigid type); a destroyed block's own multiplier does not
//! scale the pattern it leaves. These tests hold that, with every expected number worked out
//! by hand from the spec.

use dentlab_systems::prelude::*;
use dentlab_systems::projectile::dent_block;
use glam::{IVec3, Vec3};

/// The shipped configuration with no random pass and three more block types of light
/// armour's other numbers: `rigid` (`uses_deformation = false`), `soft` (`μ = 0.5`) and
/// `stiff` (`μ = 0.25`).
fn config() -> SimulationConfiguration {
    let mut c = SimulationConfiguration::standard();
    c.random_deformation.min_intensity = 0.0;
    c.random_deformation.max_intensity = 0.0;
    let light: Vec<BlockDefinition> =
        c.blocks.iter().filter(|b| b.name == "light_armor").cloned().collect();
    for (name, uses, mu) in [("rigid", false, 1.0), ("soft", true, 0.5), ("stiff", true, 0.25)] {
        for b in &light {
            c.blocks.push(BlockDefinition {
                name: name.into(),
                uses_deformation: uses,
                deformation_multiplier: mu,
                ..b.clone()
            });
        }
    }
    c.validate().unwrap();
    c
}

fn blast(centre_m: Vec3, radius_m: f32, damage: f32, s: f32) -> Explosion {
    Explosion {
        grid: GridId(0),
        centre_m,
        radius_m,
        damage,
        deformation_intensity: s,
        falloff: Falloff::Linear,
    }
}

#[test]
fn a_warhead_in_a_solid_grid_of_rigid_blocks_moves_no_bone() {
    // 6 × 6 × 6 rigid 1 m blocks: 7³ = 343 bones. The shipped warhead (r 10 m, 5000 damage,
    // S 0.5) at its centre destroys the middle blocks and pushes every bone within 10 m.
    // Rigid: none may move (before: all 343 did), and destroyed rigid blocks leave no pattern.
    let mut sim = Simulation::new(config(), 1);
    let g = sim.spawn_grid(GridId(0));
    for z in 0..6 {
        for y in 0..6 {
            for x in 0..6 {
                sim.place(g, "rigid", BlockSize::One, IVec3::new(x, y, z) * 4).unwrap();
            }
        }
    }
    sim.push_event(blast(Vec3::splat(3.0), 10.0, 5000.0, 0.5));
    sim.step();
    let stats = *sim.world.resource::<ExplosionStats>();
    assert!(stats.blocks_destroyed > 0, "the warhead destroyed blocks: {stats:?}");
    assert_eq!(stats.bones_moved, 0);
    assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "no bone moved");
}

/// A row of two 1 m blocks along x: `a` at cells 0..4 (bones x = 0, 1), `b` at cells 4..8
/// (bones x = 1, 2). They share the bones of the plane x = 1.
fn pair(a: &str, b: &str) -> (Simulation, bevy_ecs::entity::Entity) {
    let mut sim = Simulation::new(config(), 1);
    let g = sim.spawn_grid(GridId(0));
    sim.place(g, a, BlockSize::One, IVec3::ZERO).unwrap();
    sim.place(g, b, BlockSize::One, IVec3::new(4, 0, 0)).unwrap();
    (sim, g)
}

#[test]
fn an_explosion_scales_each_bone_by_the_smallest_multiplier_of_its_owners() {
    // Soft (μ 0.5) at x bones 0..=1, stiff (μ 0.25) at 1..=2. Blast at (−2, 0, 0) m, R 4 m,
    // S 0.5, M 1, linear, no damage. Bone (0,0,0): d = 2, f = 1 − 2/4 = 0.5, push
    // 0.5 · 0.5 · 1 · μ(0.5) = 0.125 along +x. Bone (1,0,0): d = 3, f = 0.25, owners soft and
    // stiff, μ = min(0.5, 0.25) = 0.25: push 0.5 · 0.25 · 0.25 = 0.03125. Bone (2,0,0):
    // d = 4 = R: not pushed. All these are exact in f32.
    let (mut sim, g) = pair("soft", "stiff");
    sim.push_event(blast(Vec3::new(-2.0, 0.0, 0.0), 4.0, 0.0, 0.5));
    sim.step();
    let bones = sim.bones(g);
    assert_eq!(bones.get(IVec3::ZERO), Vec3::new(0.125, 0.0, 0.0));
    assert_eq!(bones.get(IVec3::X), Vec3::new(0.031_25, 0.0, 0.0));
    assert_eq!(bones.get(IVec3::new(2, 0, 0)), Vec3::ZERO);
    // Attribution is the push asked (after the multiplier, before any clamp).
    let c = bones.cause(IVec3::X);
    assert_eq!(c.moved_m[Trigger::Explosion.lane()], 0.031_25);
    assert_eq!(c.last, Some(Trigger::Explosion));
}

#[test]
fn a_rigid_neighbour_keeps_the_face_it_shares_still_under_every_trigger() {
    // Light armour at cells 0..4, rigid at 4..8: the bones of plane x = 1 are shared, μ 0;
    // the light block's own plane x = 0 has μ 1.
    let shared = |sim: &Simulation, g| {
        (0..=1)
            .flat_map(|z| (0..=1).map(move |y| IVec3::new(1, y, z)))
            .map(|b| sim.bones(g).get(b))
            .collect::<Vec<_>>()
    };
    // Explosion from the light side.
    let (mut sim, g) = pair("light_armor", "rigid");
    sim.push_event(blast(Vec3::new(-1.0, 0.5, 0.5), 5.0, 0.0, 0.5));
    sim.step();
    assert_ne!(sim.bones(g).get(IVec3::ZERO), Vec3::ZERO, "the light block's own bones move");
    assert_eq!(shared(&sim, g), vec![Vec3::ZERO; 4], "explosion");
    // A projectile into the light block's −x face, at the shared edge's height.
    let (mut sim, g) = pair("light_armor", "rigid");
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-3.0, 0.5, 0.5),
        direction: Vec3::X,
        kind: "large_caliber".into(),
        speed_mps: None,
    });
    for _ in 0..3 {
        sim.step();
    }
    assert_ne!(sim.bones(g).get(IVec3::ZERO), Vec3::ZERO, "the dent moves the light bones");
    assert_eq!(shared(&sim, g), vec![Vec3::ZERO; 4], "projectile");
    // A cosmetic impact at the middle of the light block's top face: its four top bones,
    // two of them shared, lie 0.707 m away, inside the 0.75 m cosmetic radius.
    let (mut sim, g) = pair("light_armor", "rigid");
    sim.push_event(Impact {
        grid: GridId(0),
        point_m: Vec3::new(0.5, 0.5, 1.0),
        normal: Vec3::Z,
        impulse: 4000.0,
    });
    sim.step();
    assert!(sim.bones(g).iter_nonzero().count() > 0, "the impact dents the light block");
    assert_eq!(shared(&sim, g), vec![Vec3::ZERO; 4], "impact");
}

#[test]
fn a_rigid_block_hit_directly_moves_no_bone_and_a_rigid_destruction_leaves_no_pattern() {
    let (mut sim, g) = pair("rigid", "rigid");
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-3.0, 0.5, 0.5),
        direction: Vec3::X,
        kind: "large_caliber".into(),
        speed_mps: None,
    });
    sim.push_event(Impact {
        grid: GridId(0),
        point_m: Vec3::new(1.5, 0.5, 1.0),
        normal: Vec3::Z,
        impulse: 4000.0,
    });
    for _ in 0..3 {
        sim.step();
    }
    assert_eq!(sim.bones(g).iter_nonzero().count(), 0);
}

/// A 3 × 3 × 3 cube of 1 m blocks of type `around` whose top-middle block (cells 4..8 on x
/// and y, 8..12 on z: its four vertical and four bottom edges qualify, spec §3.2) is of type
/// `doomed` and destroyed by damage; the bones after the tick. The pattern's largest sum is
/// three key-(0,0) corner pushes, 3 · 0.461 · s(1 m) · M ≈ 0.55 M, so the clamp never acts.
fn destroy_in(around: &str, doomed: &str) -> Vec<(IVec3, Vec3)> {
    let mut c = config();
    c.bone_deformation.max_bone_offset_m = 0.25; // the no-inversion pass stays idle
    let mut sim = Simulation::new(c, 1);
    let g = sim.spawn_grid(GridId(0));
    for z in 0..3 {
        for y in 0..3 {
            for x in 0..3 {
                let kind = if (x, y, z) == (1, 1, 2) { doomed } else { around };
                sim.place(g, kind, BlockSize::One, IVec3::new(x, y, z) * 4).unwrap();
            }
        }
    }
    sim.push_event(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(4, 4, 8),
        action: BlockAction::DestroyByDamage,
    });
    sim.step();
    sim.bones(g).iter_nonzero().collect()
}

#[test]
fn a_destroyed_blocks_pattern_is_scaled_by_its_neighbours_multipliers_not_its_own() {
    // The top-middle block of a 3³ cube leaves its pattern in the blocks around it. With
    // every neighbour soft (μ 0.5) every pushed bone moves exactly half as far as with light
    // neighbours (μ 1): halving is exact in f32, and M 0.25 keeps the clamp and the
    // no-inversion pass out of it. The destroyed block's own type does not matter.
    let light = destroy_in("light_armor", "light_armor");
    assert!(!light.is_empty(), "the pattern moved bones");
    let soft_around = destroy_in("soft", "light_armor");
    let halved: Vec<(IVec3, Vec3)> = light.iter().map(|&(b, v)| (b, v * 0.5)).collect();
    assert_eq!(soft_around, halved);
    assert_eq!(destroy_in("light_armor", "soft"), light, "its own μ does not scale it");
    assert_eq!(destroy_in("light_armor", "stiff"), light, "its own μ does not scale it");
    assert!(destroy_in("light_armor", "rigid").is_empty(), "a rigid block leaves none");
}

#[test]
fn bone_multipliers_follow_blocks_as_they_come_and_go() {
    // soft (0.5) at cells 0..4, stiff (0.25) at 4..8, light (1) at 8..12: planes x = 0..=3.
    let mut grid = BlockGrid::new();
    let cfg = config();
    grid.set_kind_multipliers(&cfg.kind_multipliers());
    let kind = |n: &str| cfg.block_kind(n, BlockSize::One).unwrap();
    let e = |i| bevy_ecs::entity::Entity::from_raw_u32(i).unwrap();
    let at = |x| Block { min: IVec3::new(x, 0, 0), size: BlockSize::One, kind: kind("soft") };
    grid.insert(e(1), at(0)).unwrap();
    grid.insert(e(2), Block { kind: kind("stiff"), ..at(4) }).unwrap();
    grid.insert(e(3), Block { kind: kind("light_armor"), ..at(8) }).unwrap();
    let mus = |g: &BlockGrid| (0..=4).map(|x| g.bone_multiplier(IVec3::new(x, 1, 0))).collect();
    let got: Vec<f32> = mus(&grid);
    assert_eq!(got, [0.5, 0.25, 0.25, 1.0, 1.0], "min of owners; no owner: 1");
    grid.remove(IVec3::new(4, 0, 0));
    let got: Vec<f32> = mus(&grid);
    assert_eq!(got, [0.5, 0.5, 1.0, 1.0, 1.0], "the stiff block's bones take the others' again");
    // A new table (a mid-run configuration) re-derives every bone.
    let mut table = cfg.kind_multipliers();
    table[kind("soft").0 as usize] = 0.75;
    grid.set_kind_multipliers(&table);
    let got: Vec<f32> = mus(&grid);
    assert_eq!(got, [0.75, 0.75, 1.0, 1.0, 1.0]);
    assert!(grid.has_soft_blocks());
    grid.remove(IVec3::ZERO);
    assert!(!grid.has_soft_blocks());
    let got: Vec<f32> = mus(&grid);
    assert_eq!(got, [1.0; 5]);
}

#[test]
fn a_mid_run_configuration_that_softens_a_type_scales_the_next_push() {
    // Two light blocks; after one tick the light type's multiplier becomes 0.5. Blast as in
    // the explosion test: bone (0,0,0) d 2, f 0.5, push 0.5 · 0.5 · 1 · 0.5 = 0.125.
    let (mut sim, g) = pair("light_armor", "light_armor");
    sim.step();
    let mut cfg = sim.world.resource::<SimulationConfiguration>().clone();
    for b in cfg.blocks.iter_mut().filter(|b| b.name == "light_armor") {
        b.deformation_multiplier = 0.5;
    }
    sim.world.insert_resource(cfg);
    sim.push_event(blast(Vec3::new(-2.0, 0.0, 0.0), 4.0, 0.0, 0.5));
    sim.step();
    assert_eq!(sim.bones(g).get(IVec3::ZERO), Vec3::new(0.125, 0.0, 0.0));
}

#[test]
fn a_dent_attributes_the_push_asked_before_the_clamp() {
    // One light 1 m block; M = 0.125. Bone (0,0,0) already at (0.0625, 0, 0). A dent of
    // (0.125, 0, 0) at the bone itself (d 0, f 1) asks 0.125: the bone becomes 0.1875, clamped
    // to 0.125. Attributed: 0.125 asked (the clamped movement would be 0.0625).
    let mut grid = BlockGrid::new();
    let mut bones = BoneStorage::new();
    let b = Block { min: IVec3::ZERO, size: BlockSize::One, kind: BlockKindId(0) };
    grid.insert(bevy_ecs::entity::Entity::from_raw_u32(1).unwrap(), b).unwrap();
    bones.ensure_block(&b).unwrap();
    bones.set(IVec3::ZERO, Vec3::new(0.0625, 0.0, 0.0)).unwrap();
    let moved = dent_block(
        &mut bones,
        &grid,
        &b,
        Vec3::ZERO,
        Vec3::new(0.125, 0.0, 0.0),
        0.5,
        &Falloff::Linear,
        0.125,
        Trigger::Projectile,
    );
    assert_eq!(moved, 1, "only the bone at the point lies within 0.5 m");
    assert_eq!(bones.get(IVec3::ZERO), Vec3::new(0.125, 0.0, 0.0));
    assert_eq!(bones.cause(IVec3::ZERO).moved_m[Trigger::Projectile.lane()], 0.125);
}

#[test]
fn a_multiplier_outside_zero_to_one_is_a_validation_error_with_its_path() {
    let mut c = SimulationConfiguration::standard();
    c.blocks[3].deformation_multiplier = 1.5;
    let e = c.validate().unwrap_err();
    assert!(e.0.iter().any(|i| i.path == "blocks[3].deformation_multiplier"), "{e:?}");
    c.blocks[3].deformation_multiplier = -0.1;
    assert!(c.validate().is_err());
    c.blocks[3].deformation_multiplier = 0.0;
    c.validate().unwrap();
}
