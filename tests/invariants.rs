//! Invariants under many random destructions (spec §2): no bone longer than
//! `MaxBoneOffset`, no inverted cell, never NaN.

mod common;

use common::*;
use dentlab_systems::constraints::find_inverted_pair;
use dentlab_systems::prelude::*;
use glam::IVec3;
use proptest::prelude::*;
use rand_core::Rng;
use rand_pcg::Pcg32;

fn check(sim: &Simulation, g: bevy_ecs::entity::Entity, cfg: &SimulationConfiguration) {
    let m = cfg.bone_deformation.max_bone_offset_m;
    for (b, v) in sim.bones(g).iter_nonzero() {
        assert!(v.is_finite(), "bone {b} is {v}");
        assert!(v.length() <= m * (1.0 + 1e-5), "bone {b}: |{v}| = {} > {m}", v.length());
    }
    if let Some((lo, hi, d)) = find_inverted_pair(sim.bones(g), cfg.bone_deformation.min_bone_gap_m)
    {
        panic!("bones {lo} and {hi} are {d} m apart along their axis");
    }
}

/// A harsh table (everything 1) so that inversions really happen and the guard must act.
fn harsh() -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    for e in &mut cfg.cube_grid_deformation.corner_deformation_intensities {
        e.intensities = CornerDeformationIntensities::new(1.0, 1.0, 1.0);
    }
    cfg.random_deformation.min_intensity = 0.5;
    cfg.random_deformation.max_intensity = 1.0;
    cfg
}

#[test]
fn no_inverted_cell_and_no_long_bone_after_thousands_of_random_destructions() {
    let cfg = harsh();
    let (mut sim, g) = sim_with_grid(cfg.clone(), 77);
    let mut rng = Pcg32::new(5, 6);
    let mut fixes = 0;
    let mut destroyed = 0;
    // Mixed sizes in a 10 m cube; refill destroyed space so patterns keep finding corners.
    for round in 0..120 {
        for _ in 0..400 {
            let size = BlockSize::ALL[(rng.next_u32() % 4) as usize];
            let n = size.cells();
            let min = IVec3::new(
                (rng.next_u32() % 40) as i32 - 20,
                (rng.next_u32() % 40) as i32 - 20,
                (rng.next_u32() % 40) as i32 - 20,
            ) / n
                * n;
            let _ = sim.place(g, "light_armor", size, min);
        }
        for _ in 0..60 {
            let cell = IVec3::new(
                (rng.next_u32() % 40) as i32 - 20,
                (rng.next_u32() % 40) as i32 - 20,
                (rng.next_u32() % 40) as i32 - 20,
            );
            if sim.grid(g).is_occupied(cell) {
                destroyed += 1;
            }
            sim.push_event(BlockEvent {
                grid: GridId(0),
                cell,
                action: BlockAction::DestroyByDamage,
            });
        }
        sim.step();
        fixes += sim.world.resource::<ConstraintStats>().gaps.pairs_fixed;
        check(&sim, g, &cfg);
        let _ = round;
    }
    assert!(destroyed > 1000, "only {destroyed} destructions");
    assert!(fixes > 0, "the harsh table must have needed the no-inversion guard");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any sequence of destructions in a solid block of mixed sizes keeps the invariants.
    #[test]
    fn random_destruction_sequences_keep_the_invariants(
        cells in proptest::collection::vec((0i32..16, 0i32..16, 0i32..16), 1..40),
        max_offset in 0.05f32..2.0,
        gap in 0.0f32..0.9,
        seed in any::<u64>(),
    ) {
        let mut cfg = harsh();
        cfg.bone_deformation.max_bone_offset_m = max_offset;
        cfg.bone_deformation.min_bone_gap_m = gap;
        let (mut sim, g) = sim_with_grid(cfg.clone(), seed);
        fill(&mut sim, g, IVec3::ZERO, IVec3::splat(4), BlockSize::One);
        for (i, c) in cells.iter().enumerate() {
            sim.push_event(BlockEvent {
                grid: GridId(0),
                cell: IVec3::new(c.0, c.1, c.2),
                action: BlockAction::DestroyByDamage,
            });
            if i % 3 == 0 {
                sim.step();
            }
        }
        sim.step();
        check(&sim, g, &cfg);
    }
}
