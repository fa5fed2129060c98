//! Issue 13, mutation testing: the destruction pattern's template cache
//! (`PatternTemplates`, systems/src/destruction.rs). Blocks alike in size, alignment,
//! qualified edges and amount copy the first one's pattern sums, as long as the corner table
//! is the one those sums were made with. A mutant that read only part of the table could
//! keep a pattern made under the old table after a change to one entry (the (3, 3) one here)
//! unseen: the next alike block must get the new table's pattern, exactly as a run that had
//! the new table from the start gives it.

use bevy_ecs::entity::Entity;
use dentlab_systems::prelude::*;
use glam::IVec3;

fn config(entry_33: [f32; 3]) -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    cfg.bone_deformation.max_bone_offset_m = 0.125;
    cfg.cube_grid_deformation.calibration_block_size_m = 2.0;
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    let e = cfg
        .cube_grid_deformation
        .corner_deformation_intensities
        .iter_mut()
        .find(|e| e.offset == (3, 3))
        .expect("the (3, 3) entry");
    e.intensities = CornerDeformationIntensities::new(entry_33[0], entry_33[1], entry_33[2]);
    cfg
}

/// A 0.5 m block at `min` ≡ (1, 1, 1) mod 4 with the three blocks around its edge 11 (along
/// z on −x, −y), whose corner position is (3, 3) (docs/rules.md): destroying it runs that
/// edge with the (3, 3) entry.
fn place_case(sim: &mut Simulation, g: Entity, min: IVec3) {
    for d in [IVec3::ZERO, IVec3::new(2, 0, 0), IVec3::new(0, 2, 0), IVec3::new(2, 2, 0)] {
        sim.place(g, "light_armor", BlockSize::Half, min + d).unwrap();
    }
}

fn destroy(sim: &mut Simulation, cell: IVec3) {
    sim.push_event(BlockEvent { grid: GridId(0), cell, action: BlockAction::DestroyByDamage });
    sim.step();
}

/// The bent bones around the case at `min`, relative to it.
fn bones_near(sim: &Simulation, g: Entity, min: IVec3) -> Vec<(IVec3, [u32; 3])> {
    let b0: IVec3 = min >> IVec3::splat(2);
    let mut v: Vec<(IVec3, [u32; 3])> = sim
        .bones(g)
        .iter_stored()
        .filter(|(b, o)| (*b - b0).abs().max_element() <= 3 && *o != glam::Vec3::ZERO)
        .map(|(b, o)| (b - b0, o.to_array().map(f32::to_bits)))
        .collect();
    v.sort_by_key(|(b, _)| (b.z, b.y, b.x));
    v
}

#[test]
fn a_change_to_one_corner_table_entry_reaches_the_next_alike_destruction() {
    let (a, b) = (IVec3::new(1, -7, 1), IVec3::new(41, -7, 1));
    let (old, new) = ([0.5, 0.4, 0.3], [0.9, 0.8, 0.7]);
    // The table changes between the two destructions.
    let mut sim = Simulation::new(config(old), 1);
    let g = sim.spawn_grid(GridId(0));
    place_case(&mut sim, g, a);
    place_case(&mut sim, g, b);
    destroy(&mut sim, a);
    *sim.world.resource_mut::<SimulationConfiguration>() = config(new);
    destroy(&mut sim, b);
    // The new table from the start.
    let mut fresh = Simulation::new(config(new), 1);
    let gf = fresh.spawn_grid(GridId(0));
    place_case(&mut fresh, gf, b);
    destroy(&mut fresh, b);
    let want = bones_near(&fresh, gf, b);
    assert!(!want.is_empty(), "the pattern moved bones");
    assert_eq!(bones_near(&sim, g, b), want);
    // And the old table did make a different pattern (so the test can tell them apart).
    let mut before = Simulation::new(config(old), 1);
    let gb = before.spawn_grid(GridId(0));
    place_case(&mut before, gb, b);
    destroy(&mut before, b);
    assert_ne!(bones_near(&before, gb, b), want);
}

#[test]
fn apply_corner_pattern_reports_the_qualified_edges_and_the_pushes_it_made() {
    // The case's block with its three neighbours around edge 11: only edge 11 qualifies
    // (mask bit 11). Alone, no edge qualifies and nothing is pushed.
    let cfg = config([0.5, 0.4, 0.3]);
    let table = cfg.cube_grid_deformation.lookup();
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    let min = IVec3::new(1, -7, 1);
    place_case(&mut sim, g, min);
    let block =
        Block { min, size: BlockSize::Half, kind: sim.grid(g).block_at(min).unwrap().1.kind };
    let mut bones = BoneStorage::new();
    let (mask, pushes) = dentlab_systems::destruction::apply_corner_pattern(
        sim.grid(g),
        &mut bones,
        &block,
        &table,
        0.125 * 0.25,
    );
    assert_eq!(mask, 1 << 11);
    assert!(pushes > 0);
    assert_eq!(
        pushes as usize,
        bones.iter_stored().filter(|(_, v)| *v != glam::Vec3::ZERO).count()
    );
    // Edge 11 runs along z with the block on its −x, −y side: every push is along
    // (−1, −1, 0)/√2, from the edge towards the block's centre (spec §3.6), added as it is.
    for (b, v) in bones.iter_nonzero() {
        assert!(v.x < 0.0 && v.x == v.y && v.z == 0.0, "bone {b}: {v}");
    }
    let lone = BlockGrid::new();
    let mut none = BoneStorage::new();
    let got = dentlab_systems::destruction::apply_corner_pattern(
        &lone, &mut none, &block, &table, 0.03125,
    );
    assert_eq!(got, (0, 0));
}
