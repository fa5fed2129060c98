//! Regressions found reviewing the renderer (issue 5):
//! - the bone boxes it uploads were copied before the no-inversion pass, widened by one bone,
//!   but that pass's fixes spread from bone to bone (a worklist) and its own writes were
//!   dropped: bones it moved further away kept their old offsets on the GPU. The pass now
//!   keeps its writes (`BoneStorage::no_inversion_writes`) and the renderer reads them after the tick;
//! - it rebuilt face lists only when a grid's block count changed, so a removal and a
//!   placement between two frames left the removed block drawn and the new one missing.
//!
//! Also pinned here: following a run with the renderer changes no state hash.

mod render_support;

use bevy_ecs::prelude::*;
use dentlab::render::bones::{follow, record_tick, take_dirty};
use dentlab::render::gpu_or_skip;
use dentlab::scenario::{build_simulation, parse_scenario};
use dentlab_components::prelude::*;
use glam::IVec3;
use render_support::*;
use std::path::Path;

/// A slab of 1 m blocks under a warhead, with a minimum bone gap so large that the
/// no-inversion pass has work to do.
const CROWDED: &str = r#"(name: "tight gaps", seed: 3,
    config: (bone_deformation: (max_bone_offset_m: 0.45, min_bone_gap_m: 0.9)),
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (16, 16, 3))])],
    events: [(tick: 0, event: Explosion(at: (8.0, 8.0, 3.5), kind: "warhead"))],
    ticks: 2)"#;

/// Every non-zero bone of the (one) grid, by lattice index.
fn bones_of(world: &mut World) -> std::collections::BTreeMap<[i32; 3], [u32; 3]> {
    let mut q = world.query::<&BoneStorage>();
    q.iter(world)
        .flat_map(|b| b.iter_nonzero().map(|(p, v)| (p.to_array(), v.to_array().map(f32::to_bits))))
        .collect()
}

#[test]
fn every_bone_a_tick_moves_lies_in_a_box_the_renderer_is_told_about() {
    let loaded = parse_scenario(Path::new("crowded.ron"), CROWDED).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    follow(&mut built.sim.world);
    let mut before = bones_of(&mut built.sim.world);
    let mut settled_seen = 0;
    built.run(2, |tick, sim| {
        let after = bones_of(&mut sim.world);
        record_tick(&mut sim.world);
        let dirty = take_dirty(&mut sim.world).expect("every tick recorded");
        let listed =
            |b: IVec3| dirty.iter().any(|(_, lo, hi)| b.cmpge(*lo).all() && b.cmple(*hi).all());
        // Moved: changed, appeared or went back to rest.
        let moved: Vec<IVec3> = after
            .iter()
            .filter(|(b, v)| before.get(*b) != Some(v))
            .chain(before.iter().filter(|(b, _)| !after.contains_key(*b)))
            .map(|(b, _)| IVec3::from_array(*b))
            .collect();
        let missed: Vec<_> = moved.iter().filter(|b| !listed(**b)).collect();
        assert!(
            missed.is_empty(),
            "tick {tick}: moved bones the renderer never hears of: {missed:?}"
        );
        // Whatever the no-inversion pass wrote is among the boxes, exactly.
        let mut q = sim.world.query::<&BoneStorage>();
        for bones in q.iter(&sim.world) {
            for (lo, hi) in bones.no_inversion_writes() {
                assert!(dirty.iter().any(|(_, a, b)| a == lo && b == hi), "{lo}..={hi}");
                settled_seen += 1;
            }
        }
        before = after;
    });
    assert!(settled_seen > 0, "the scene must make the no-inversion pass move bones");
}

#[test]
fn a_removal_and_a_placement_between_two_frames_rebuild_the_faces() {
    let Some(gpu) = gpu_or_skip("a_removal_and_a_placement_between_two_frames_rebuild_the_faces")
    else {
        return;
    };
    let (mut built, config) = scene(
        r#"(name: "swap", seed: 1,
            grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (4, 4, 1))])],
            events: [(tick: 0, event: Remove(cell: (0, 0, 0)))], ticks: 1)"#,
    );
    let mut r = renderer(gpu, &config);
    r.sync(&mut built.sim.world);
    let before = r.quad_count();
    built.run(1, |_, _| {});
    let g = {
        let w = &mut built.sim.world;
        w.query_filtered::<Entity, With<GridId>>().single(w).expect("one grid")
    };
    // Same block count as the renderer last saw, different blocks.
    built.sim.place(g, "light_armor", BlockSize::One, IVec3::new(40, 0, 0)).unwrap();
    let up = r.sync(&mut built.sim.world);
    assert!(up.quad_bytes > 0, "the face list must be rebuilt: {up:?}");
    // The corner block's faces went (its 3 outer faces, and its neighbours show 2 more), the
    // lone block's 6 came: the count moved.
    assert_ne!(r.quad_count(), before);
}

#[test]
fn following_a_run_with_the_renderer_changes_no_state_hash() {
    let Some(gpu) = gpu_or_skip("following_a_run_with_the_renderer_changes_no_state_hash") else {
        return;
    };
    let loaded = parse_scenario(Path::new("crowded.ron"), CROWDED).expect("scenario");
    let hashes = |follow: Option<&mut dentlab::render::Renderer>| {
        let mut built = build_simulation(&loaded, None).expect("build");
        let mut follow = follow;
        if follow.is_some() {
            dentlab::render::bones::follow(&mut built.sim.world);
        }
        let mut out = vec![state_hash(&mut built.sim.world)];
        built.run(2, |_, sim| {
            if let Some(r) = follow.as_deref_mut() {
                r.sync(&mut sim.world);
            }
            out.push(state_hash(&mut sim.world));
        });
        out
    };
    let mut r = renderer(gpu, &loaded.config);
    assert_eq!(hashes(None), hashes(Some(&mut r)));
}
