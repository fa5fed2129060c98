//! Trigger 1, the corner/edge pattern, checked rule by rule against spec §3 (random pass off).

mod common;

use common::*;
use dentlab_systems::destruction::{EDGES, Edge, bone_intensities, edge_geometry};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

const TEN: i32 = 10;

/// Places the three blocks that, with `b`, surround edge `edge` (2.5 m blocks).
fn surround_edge(sim: &mut Simulation, grid: bevy_ecs::entity::Entity, b: IVec3, edge: usize) {
    let Edge { p, q, side_p: sp, side_q: sq, .. } = EDGES[edge];
    for (tp, tq) in [(-sp, sq), (sp, -sq), (-sp, -sq)] {
        let mut min = b;
        // The neighbour shares the edge: offset by a whole block on each axis where it lies
        // on the other side.
        if tp != sp {
            min[p] += -sp * TEN;
        }
        if tq != sq {
            min[q] += -sq * TEN;
        }
        sim.place(grid, "light_armor", BlockSize::TwoAndHalf, min).unwrap();
    }
}

fn expected_push(b: &Block, edge: usize, cfg: &SimulationConfiguration) -> Vec<(IVec3, Vec3)> {
    let g = edge_geometry(b, edge);
    let t = cfg.cube_grid_deformation.lookup().0[g.position.0 as usize][g.position.1 as usize];
    let [ic, ip, iq] = bone_intensities(t, g.position);
    let amount = cfg.cube_grid_deformation.scale(b.size) * cfg.bone_deformation.max_bone_offset_m;
    let a = EDGES[edge].axis;
    let mut out = Vec::new();
    for plane in g.planes.0..=g.planes.1 {
        let along = IVec3::AXES[a] * plane;
        for (bone, i) in [(g.corner_bone, ic), (g.p_bone, ip), (g.q_bone, iq)] {
            out.push((bone + along, g.direction * amount * i));
        }
    }
    out.sort_by_key(|(b, _)| (b.z, b.y, b.x));
    out
}

fn assert_bones(got: &[(IVec3, Vec3)], want: &[(IVec3, Vec3)]) {
    assert_eq!(got.len(), want.len(), "got {got:?}\nwant {want:?}");
    for ((gb, gv), (wb, wv)) in got.iter().zip(want) {
        assert_eq!(gb, wb);
        assert!((*gv - *wv).length() < 1e-6, "bone {gb}: {gv} vs {wv}");
    }
}

#[test]
#[allow(clippy::needless_range_loop)] // the edge index is what the test names
fn each_of_the_12_edges_pulls_its_three_bones_per_plane_towards_the_centre() {
    for edge in 0..EDGES.len() {
        let (mut sim, g) = sim_with_grid(pattern_only(), 1);
        let b = IVec3::new(20, 20, 20);
        let target = sim.place(g, "light_armor", BlockSize::TwoAndHalf, b).unwrap();
        let block = *sim.world.get::<Block>(target).unwrap();
        surround_edge(&mut sim, g, b, edge);
        act(&mut sim, b, BlockAction::DestroyByDamage);
        let log = sim.world.resource::<DestructionLog>();
        assert_eq!(log.0[0].qualified_edges, 1 << edge, "edge {edge}");
        let cfg = pattern_only();
        assert_bones(&moved(&sim, g), &expected_push(&block, edge, &cfg));
        // The push points from the edge into the block.
        let geom = edge_geometry(&block, edge);
        let edge_point = {
            let Edge { p, q, .. } = EDGES[edge];
            let mut e = block.centre_m();
            e[p] = geom.corner.0 as f32 * CELL_SIZE_M;
            e[q] = geom.corner.1 as f32 * CELL_SIZE_M;
            e
        };
        assert!(geom.direction.dot(block.centre_m() - edge_point) > 0.0, "edge {edge}");
    }
}

#[test]
fn the_corner_test_needs_all_three_neighbours() {
    // Edge 0 runs along x with the block on +y, +z: neighbours at -y, -z and -y-z.
    let b = IVec3::new(0, 10, 10);
    let quads = [IVec3::new(0, 0, 10), IVec3::new(0, 10, 0), IVec3::new(0, 0, 0)];
    for mask in 0..8u32 {
        let (mut sim, g) = sim_with_grid(pattern_only(), 1);
        sim.place(g, "light_armor", BlockSize::TwoAndHalf, b).unwrap();
        for (i, q) in quads.iter().enumerate() {
            if mask & (1 << i) != 0 {
                sim.place(g, "light_armor", BlockSize::TwoAndHalf, *q).unwrap();
            }
        }
        act(&mut sim, b, BlockAction::DestroyByDamage);
        let qualified = sim.world.resource::<DestructionLog>().0[0].qualified_edges;
        let neighbours = mask.count_ones();
        if neighbours == 3 {
            assert_eq!(qualified, 1, "3 neighbours form a corner");
            assert!(!moved(&sim, g).is_empty());
        } else {
            assert_eq!(qualified, 0, "{neighbours} neighbours (mask {mask:b}) form no corner");
            assert!(moved(&sim, g).is_empty(), "mask {mask:b}");
        }
    }
}

#[test]
fn a_neighbour_covering_part_of_the_edge_does_not_qualify_until_the_gap_is_filled() {
    let (mut sim, g) = sim_with_grid(pattern_only(), 1);
    let b = IVec3::new(0, 10, 10);
    sim.place(g, "light_armor", BlockSize::TwoAndHalf, b).unwrap();
    sim.place(g, "light_armor", BlockSize::TwoAndHalf, IVec3::new(0, 10, 0)).unwrap();
    sim.place(g, "light_armor", BlockSize::TwoAndHalf, IVec3::new(0, 0, 0)).unwrap();
    // The -y quadrant holds 1 m blocks covering 8 of the 10 cells along x.
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(0, 6, 10)).unwrap();
    sim.place(g, "light_armor", BlockSize::One, IVec3::new(4, 6, 10)).unwrap();
    let mut probe = sim.grid(g).clone();
    let block = Block { min: b, size: BlockSize::TwoAndHalf, kind: BlockKindId(0) };
    assert!(!dentlab_systems::destruction::edge_qualifies(&probe, &block, 0));
    // Two 0.25 m... a 0.5 m block fills cells 8..10: now every cell along the edge is covered.
    sim.place(g, "light_armor", BlockSize::Half, IVec3::new(8, 8, 10)).unwrap();
    probe = sim.grid(g).clone();
    assert!(dentlab_systems::destruction::edge_qualifies(&probe, &block, 0));
    act(&mut sim, b, BlockAction::DestroyByDamage);
    assert_eq!(sim.world.resource::<DestructionLog>().0[0].qualified_edges, 1);
}

#[test]
fn the_seed_padding_example_uses_key_1_2_with_the_seed_intensities() {
    // Three 0.25 m blocks along x and two along y first: the 2.5 m block's corner lands at
    // cell (3, 2), position (1, 2) in the bone storage.
    let (mut sim, g) = sim_with_grid(pattern_only(), 1);
    let b = IVec3::new(3, 2, 0);
    let block_e = sim.place(g, "light_armor", BlockSize::TwoAndHalf, b).unwrap();
    let block = *sim.world.get::<Block>(block_e).unwrap();
    // Edge along z with the block on +x, +y (edge index 8: a = z, sp = sq = +1).
    assert_eq!(EDGES[8], Edge { axis: 2, p: 0, q: 1, side_p: 1, side_q: 1 });
    let geom = edge_geometry(&block, 8);
    assert_eq!(geom.corner, (3, 2));
    assert_eq!(geom.position, (1, 2));
    let t = SimulationConfiguration::standard().cube_grid_deformation.entry((1, 2)).unwrap();
    assert_eq!(t, CornerDeformationIntensities::new(0.8, 0.3, 0.375));
    surround_edge(&mut sim, g, b, 8);
    act(&mut sim, b, BlockAction::DestroyByDamage);
    // C = (4, 4) cells = bone (1, 1); Q (outwards along y) is closer, P (along x) further.
    let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
    let bones = sim.bones(g);
    for z in 0..=3 {
        assert!((bones.get(IVec3::new(1, 1, z)) - dir * 0.8).length() < 1e-6);
        assert!((bones.get(IVec3::new(1, 0, z)) - dir * 0.3).length() < 1e-6);
        assert!((bones.get(IVec3::new(0, 1, z)) - dir * 0.375).length() < 1e-6);
    }
}

#[test]
fn mirrored_positions_1_2_and_2_1_give_mirrored_dents() {
    let run = |min: IVec3| {
        let (mut sim, g) = sim_with_grid(pattern_only(), 1);
        sim.place(g, "light_armor", BlockSize::TwoAndHalf, min).unwrap();
        surround_edge(&mut sim, g, min, 8);
        act(&mut sim, min, BlockAction::DestroyByDamage);
        moved(&sim, g)
    };
    let a = run(IVec3::new(3, 2, 0)); // position (1, 2)
    let b = run(IVec3::new(2, 3, 0)); // position (2, 1)
    let mut mirrored: Vec<(IVec3, Vec3)> =
        a.iter().map(|(i, v)| (IVec3::new(i.y, i.x, i.z), Vec3::new(v.y, v.x, v.z))).collect();
    mirrored.sort_by_key(|(b, _)| (b.z, b.y, b.x));
    assert_bones(&b, &mirrored);
}

#[test]
fn calibration_scales_2_5_1_0_5_0_25_m_blocks_by_1_0_4_0_2_0_1() {
    for (size, want) in [
        (BlockSize::TwoAndHalf, 1.0),
        (BlockSize::One, 0.4),
        (BlockSize::Half, 0.2),
        (BlockSize::Quarter, 0.1),
    ] {
        let (mut sim, g) = sim_with_grid(pattern_only(), 1);
        let n = size.cells();
        let b = IVec3::new(0, 8 * n, 8 * n);
        fill(&mut sim, g, IVec3::new(0, 7 * n, 7 * n), IVec3::new(1, 2, 2), size);
        act(&mut sim, b, BlockAction::DestroyByDamage);
        // Aligned corner: position (0, 0), corner bone moves I · s(n) · M.
        let c = sim.bones(g).get(IVec3::new(0, 2 * n, 2 * n));
        let i = SimulationConfiguration::standard()
            .cube_grid_deformation
            .entry((0, 0))
            .unwrap()
            .corner_bone_intensity;
        assert!((c.length() - i * want).abs() < 1e-6, "{size}: {} vs {}", c.length(), i * want);
    }
}

#[test]
fn remove_and_grind_move_no_bone() {
    for action in [BlockAction::Remove, BlockAction::Grind(1e9), BlockAction::Grind(10.0)] {
        let (mut sim, g) = sim_with_grid(SimulationConfiguration::standard(), 1);
        fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::One);
        act(&mut sim, IVec3::splat(5), action.clone());
        assert!(moved(&sim, g).is_empty(), "{action:?}");
    }
    // Grinding away all integrity removes the block (still without deforming).
    let (mut sim, g) = sim_with_grid(SimulationConfiguration::standard(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::One);
    act(&mut sim, IVec3::splat(5), BlockAction::Grind(1e9));
    assert!(!sim.grid(g).is_occupied(IVec3::splat(5)));
    assert_eq!(sim.grid(g).len(), 26);
}

#[test]
fn damage_destroys_only_when_integrity_reaches_zero() {
    let (mut sim, g) = sim_with_grid(pattern_only(), 1);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::One);
    let hp = SimulationConfiguration::standard()
        .block(
            SimulationConfiguration::standard().block_kind("light_armor", BlockSize::One).unwrap(),
        )
        .integrity;
    act(&mut sim, IVec3::splat(5), BlockAction::Damage(hp * 0.5));
    assert!(moved(&sim, g).is_empty());
    assert!(sim.grid(g).is_occupied(IVec3::splat(5)));
    act(&mut sim, IVec3::splat(5), BlockAction::Damage(hp * 0.5));
    assert!(!sim.grid(g).is_occupied(IVec3::splat(5)));
    // Fully surrounded: all 12 edges qualify.
    assert_eq!(sim.world.resource::<DestructionLog>().0[0].qualified_edges, 0xfff);
    assert!(!moved(&sim, g).is_empty());
}

#[test]
fn every_touched_bone_is_clamped_to_max_bone_offset_keeping_direction() {
    let mut cfg = pattern_only();
    cfg.bone_deformation.max_bone_offset_m = 0.05;
    for e in &mut cfg.cube_grid_deformation.corner_deformation_intensities {
        e.intensities = CornerDeformationIntensities::new(1.0, 1.0, 1.0);
    }
    let (mut sim, g) = sim_with_grid(cfg.clone(), 3);
    fill(&mut sim, g, IVec3::ZERO, IVec3::splat(3), BlockSize::TwoAndHalf);
    let victim = IVec3::splat(10);
    // The raw pattern sums, computed beside the simulation without any clamp.
    let mut raw = BoneStorage::new();
    let block = sim.grid(g).block_at(victim).unwrap().1;
    dentlab_systems::destruction::apply_corner_pattern(
        sim.grid(g),
        &mut raw,
        &block,
        &cfg.cube_grid_deformation.lookup(),
        cfg.cube_grid_deformation.scale(block.size) * 0.05,
    );
    act(&mut sim, victim, BlockAction::DestroyByDamage);
    let mut clamped = 0;
    for (b, r) in raw.iter_nonzero() {
        let got = sim.bones(g).get(b);
        let want = if r.length() > 0.05 { r * (0.05 / r.length()) } else { r };
        clamped += (r.length() > 0.05) as u32;
        assert!((got - want).length() < 1e-6, "{b}: {got} vs {want}");
        assert!(got.length() <= 0.05 + 1e-6);
    }
    assert!(clamped > 0, "the test must exercise the clamp");
    assert_eq!(moved(&sim, g).len(), raw.iter_nonzero().count());
}

#[test]
fn negative_coordinates_behave_exactly_like_positive_ones() {
    // SE1 truncated toward zero and broke below the origin. A translation by whole bones
    // must translate the dent and change nothing else.
    let run = |origin: IVec3| {
        let (mut sim, g) = sim_with_grid(SimulationConfiguration::standard(), 9);
        fill(&mut sim, g, origin, IVec3::splat(3), BlockSize::One);
        fill(&mut sim, g, origin + IVec3::new(0, 0, 12), IVec3::new(3, 3, 1), BlockSize::Half);
        act(&mut sim, origin + IVec3::splat(5), BlockAction::DestroyByDamage);
        act(&mut sim, origin + IVec3::new(4, 4, 12), BlockAction::DestroyByDamage);
        moved(&sim, g)
    };
    let pos = run(IVec3::new(40, 4, 8));
    let neg = run(IVec3::new(-40, -44, -28));
    let shift = IVec3::new(-20, -12, -9); // (-80, -48, -36) cells in bones
    let pos_shifted: Vec<IVec3> = pos.iter().map(|(b, _)| *b + shift).collect();
    assert_eq!(pos_shifted, neg.iter().map(|(b, _)| *b).collect::<Vec<_>>());
    // Offsets match apart from the random pass, whose stream depends on the position.
    let pat = |origin: IVec3| {
        let (mut sim, g) = sim_with_grid(pattern_only(), 9);
        fill(&mut sim, g, origin, IVec3::splat(3), BlockSize::One);
        act(&mut sim, origin + IVec3::splat(5), BlockAction::DestroyByDamage);
        moved(&sim, g)
    };
    let (p, n) = (pat(IVec3::new(40, 4, 8)), pat(IVec3::new(-40, -44, -28)));
    assert_bones(&n, &p.iter().map(|(b, v)| (*b + shift, *v)).collect::<Vec<_>>());
}
