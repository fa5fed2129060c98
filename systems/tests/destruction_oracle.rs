//! The destruction pattern and random pass (spec §2–§4) against the rules written plainly.
//!
//! `reference_destroy` applies spec §3–§4 and §2 one bone at a time, with only the plain
//! corner test and edge geometry ([`edge_qualifies`], [`edge_geometry`]): the qualified
//! edges' pushes summed per bone in edge order, then each own bone's random push drawn in
//! (z, y, x) order, then `v + s` clamped to `MaxBoneOffset`. The system's path
//! ([`destroy_block_bones`]: neighbourhood corner tests, kept pattern templates, the random
//! pass eight lanes at a time, one clamped write-back) must give the same bones bit for bit,
//! and the same cause attribution, over blocks of every size and cell alignment.

use bevy_ecs::entity::Entity;
use dentlab_systems::destruction::{
    EDGES, KEPT_PATTERN_KINDS, PatternScratch, bone_intensities, destroy_block_bones,
    destruction_rng, edge_geometry, edge_qualifies,
};
use dentlab_systems::prelude::*;
use dentlab_systems::rng::EventRng;
use glam::{IVec3, Vec3};

use rand_core::Rng;
use rand_pcg::Pcg32;
use std::collections::BTreeMap;

/// Spec §3–§4 and §2 written plainly, one bone at a time: the qualified edges' pushes
/// summed per bone in edge order, then each own bone's random push drawn in (z, y, x)
/// order, then `v + s` clamped to `max` where the summed length is above 0.
fn reference_destroy(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    config: &SimulationConfiguration,
    table: &CornerLookup,
    rng: &mut EventRng,
    moved: &mut BTreeMap<[i32; 3], f32>,
) {
    let max = config.bone_deformation.max_bone_offset_m;
    let amount = config.cube_grid_deformation.scale(block.size) * max;
    let mut sums: Vec<(IVec3, Vec3, f32)> = Vec::new();
    let mut add = |b: IVec3, v: Vec3, len: f32| match sums.iter_mut().find(|s| s.0 == b) {
        Some(s) => {
            s.1 += v;
            s.2 += len;
        }
        None => sums.push((b, Vec3::ZERO + v, 0.0 + len)),
    };
    for (edge, e) in EDGES.iter().enumerate() {
        if !edge_qualifies(grid, block, edge) {
            continue;
        }
        let g = edge_geometry(block, edge);
        let [ic, ip, iq] =
            bone_intensities(table.0[g.position.0 as usize][g.position.1 as usize], g.position);
        let push = g.direction * amount;
        for plane in g.planes.0..=g.planes.1 {
            let along = IVec3::AXES[e.axis] * plane;
            for (b, i) in [(g.corner_bone, ic), (g.p_bone, ip), (g.q_bone, iq)] {
                add(b + along, push * i, amount * i);
            }
        }
    }
    let rd = &config.random_deformation;
    if rd.max_intensity > 0.0 {
        let (lo, hi) = bone_range_of_block(block);
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let (d, u) = rng.direction_and_unit();
                    let len =
                        (rd.min_intensity + (rd.max_intensity - rd.min_intensity) * u) * amount;
                    add(IVec3::new(x, y, z), d * len, len);
                }
            }
        }
    }
    for (b, s, len) in sums {
        if len > 0.0 {
            let v = bones.get(b) + s;
            let l2 = v.x * v.x + v.y * v.y + v.z * v.z;
            let v = if l2 > max * max { v * (max / l2.sqrt()) } else { v };
            bones.set(b, v).unwrap();
            *moved.entry(b.to_array()).or_insert(0.0) += len;
        }
    }
}

fn bone_bits(bones: &BoneStorage) -> Vec<(IVec3, [u32; 3])> {
    // Bones stored but still +0.0 are left out: the two may allocate different chunks.
    bones
        .iter_stored()
        .map(|(b, v)| (b, v.to_array().map(f32::to_bits)))
        .filter(|(_, v)| *v != [0; 3])
        .collect()
}

#[test]
fn a_destruction_adds_the_plain_pattern_and_random_pass_bit_for_bit() {
    // Mixed sizes at every cell alignment, negative coordinates, partly covered edges,
    // bones already moved (clamps), more kinds than the scratch keeps, a table and a
    // random range changed half-way: one shared scratch against the plain rules.
    let mut rand = Pcg32::new(7, 11);
    let mut config = SimulationConfiguration::standard();
    let mut grid = BlockGrid::new();
    let mut blocks = Vec::new();
    let mut place = |grid: &mut BlockGrid, min: IVec3, size: BlockSize| {
        let b = Block { min, size, kind: BlockKindId(0) };
        grid.insert(Entity::from_raw_u32(blocks.len() as u32 + 1).unwrap(), b).unwrap();
        blocks.push(b);
    };
    // 2.5 m slots from a corner at negative, unaligned cells, each a 2.5 m block, 125
    // half-metre blocks or empty; beside them 1 m blocks one cell off the lattice.
    for k in 0..64 {
        let slot = IVec3::new(-23, -17, -31) + IVec3::new(k % 4, k / 4 % 4, k / 16) * 10;
        match rand.next_u32() % 10 {
            0..6 => place(&mut grid, slot, BlockSize::TwoAndHalf),
            6..9 => {
                for c in 0..125 {
                    let o = IVec3::new(c % 5, c / 5 % 5, c / 25) * 2;
                    place(&mut grid, slot + o, BlockSize::Half);
                }
            }
            _ => {}
        }
    }
    for k in 0..125 {
        if !rand.next_u32().is_multiple_of(7) {
            let min = IVec3::new(17, -17, -31) + IVec3::new(k % 5, k / 5 % 5, k / 25) * 4;
            place(&mut grid, min, BlockSize::One);
        }
    }
    // Beyond them, a solid region: every size at random cells (every alignment modulo 4,
    // boxes starting in either half of a chunk row), largest first where they fit, the
    // rest filled with 0.25 m blocks.
    let (region, side) = (IVec3::new(40, -60, -20), 28);
    for (size, tries) in
        [(BlockSize::TwoAndHalf, 40), (BlockSize::One, 100), (BlockSize::Half, 400)]
    {
        for _ in 0..tries {
            let r = |rand: &mut Pcg32| (rand.next_u32() % (side - size.cells() + 1) as u32) as i32;
            let min = region + IVec3::new(r(&mut rand), r(&mut rand), r(&mut rand));
            if grid.check_free(&Block { min, size, kind: BlockKindId(0) }).is_ok() {
                place(&mut grid, min, size);
            }
        }
    }
    for c in 0..side * side * side {
        let min = region + IVec3::new(c % side, c / side % side, c / (side * side));
        if !grid.is_occupied(min) {
            place(&mut grid, min, BlockSize::Quarter);
        }
    }
    // Every large block, a quarter of the slots' 0.5 m ones, all of the region's and a 16th
    // of its 0.25 m ones, in a shuffled order.
    let mut victims: Vec<Block> = blocks
        .iter()
        .copied()
        .filter(|b| match b.size {
            BlockSize::Half => b.min.x >= 40 || rand.next_u32().is_multiple_of(4),
            BlockSize::Quarter => rand.next_u32().is_multiple_of(16),
            _ => true,
        })
        .collect();
    for i in (1..victims.len()).rev() {
        victims.swap(i, rand.next_u32() as usize % (i + 1));
    }
    let mut fast = BoneStorage::new();
    for b in &blocks {
        fast.ensure_block(b).unwrap();
    }
    for (i, (b, _)) in fast.clone().iter_stored().enumerate() {
        if i % 3 == 0 {
            let k = (i % 17) as f32 * 0.06;
            fast.set(b, Vec3::new(k, -0.5 * k, 0.25)).unwrap();
        }
    }
    let mut plain = fast.clone();
    let mut moved = BTreeMap::new();
    let mut scratch = PatternScratch::default();
    let mut kinds = Vec::new();
    for (i, b) in victims.iter().enumerate() {
        if i == victims.len() / 2 {
            for e in &mut config.cube_grid_deformation.corner_deformation_intensities {
                e.intensities.closer_bone_intensity *= 0.75;
            }
            config.random_deformation.max_intensity = 0.3;
        }
        if i == victims.len() * 3 / 4 {
            config.random_deformation.max_intensity = 0.0;
        }
        let table = config.cube_grid_deformation.lookup();
        let mut r1 = destruction_rng(5, i as u64, GridId(0), b);
        let mut r2 = destruction_rng(5, i as u64, GridId(0), b);
        let (mask, ..) =
            destroy_block_bones(&grid, &mut fast, b, &config, &table, &mut r1, &mut scratch);
        let kind = (b.size, b.min & 3, mask);
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
        reference_destroy(&grid, &mut plain, b, &config, &table, &mut r2, &mut moved);
        if i % 5 == 0 {
            grid.remove(b.min);
        }
    }
    assert!(bone_bits(&fast) == bone_bits(&plain), "a bone differs");
    for (b, _) in fast.iter_stored() {
        let c = fast.cause(b);
        let want = moved.get(&b.to_array()).copied();
        assert_eq!(c.last, want.map(|_| Trigger::Destruction), "{b}");
        assert_eq!(
            c.moved_m[Trigger::Destruction.lane()].to_bits(),
            want.unwrap_or(0.0).to_bits(),
            "{b}"
        );
    }
    assert!(moved.len() > 1000, "{}", moved.len());
    assert!(kinds.len() > 3 * KEPT_PATTERN_KINDS, "{} kinds", kinds.len());
    assert!(kinds.iter().filter(|k| k.2 != 0 && k.2 != 0xfff).count() > KEPT_PATTERN_KINDS);
    let missing: Vec<_> = BlockSize::ALL
        .into_iter()
        .flat_map(|size| (0..4).map(move |a| (size, a)))
        .filter(|&(size, a)| !kinds.iter().any(|k| k.0 == size && k.1.x == a && k.2 != 0))
        .collect();
    assert!(missing.is_empty(), "no edge qualified for (size, cells mod 4 along x): {missing:?}");
}
