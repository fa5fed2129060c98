//! A deformation event costs an upload proportional to the bones it touched: only the bone
//! chunks its boxes meet go up, and face lists are rebuilt only when blocks change.

mod render_support;

use dentlab::render::gpu_or_skip;
use render_support::*;

fn slab(event: &str) -> String {
    format!(
        r#"(name: "wide slab", seed: 1,
            grids: [(blocks: [Fill(kind: "heavy_armor", size: 1.0, from: (0, 0, 0), count: (64, 64, 4))])],
            events: [(tick: 0, event: {event})], ticks: 1)"#
    )
}

#[test]
fn an_explosion_uploads_only_the_chunks_it_touched() {
    let Some(gpu) = gpu_or_skip("an_explosion_uploads_only_the_chunks_it_touched") else { return };
    // A grenade that destroys nothing: bones move, blocks stay.
    let (mut built, config) =
        scene(&slab(r#"Explosion(at: (20.0, 20.0, 5.0), kind: "grenade", damage: 0.0)"#));
    let mut r = renderer(gpu, &config);
    let all = r.sync(&mut built.sim.world);
    assert_eq!(all.bone_chunks, 9 * 9);
    assert!(all.quad_bytes > 0);
    let idle = r.sync(&mut built.sim.world);
    assert_eq!((idle.bone_bytes, idle.quad_bytes), (0, 0), "nothing changed, nothing uploaded");
    built.run(1, |_, _| {});
    let up = r.sync(&mut built.sim.world);
    assert!(up.bone_chunks >= 1 && up.bone_chunks <= 4, "{up:?}");
    assert_eq!(up.bone_bytes, up.bone_chunks * dentlab::render::bones::CHUNK_BYTES);
    assert_eq!(up.quad_bytes, 0, "no block changed: no face list upload");
}

#[test]
fn a_destruction_rebuilds_the_face_list_once() {
    let Some(gpu) = gpu_or_skip("a_destruction_rebuilds_the_face_list_once") else { return };
    let (mut built, config) = scene(&slab("DestroyByDamage(cell: (81, 81, 13))"));
    let mut r = renderer(gpu, &config);
    r.sync(&mut built.sim.world);
    let before = r.quad_count();
    built.run(1, |_, _| {});
    let up = r.sync(&mut built.sim.world);
    assert!(up.quad_bytes > 0 && up.bone_chunks <= 8, "{up:?}");
    // The top block is gone: its top face goes, the four walls and floor of the hole appear.
    assert_eq!(r.quad_count(), before + 4);
    assert_eq!(r.sync(&mut built.sim.world).quad_bytes, 0);
}

#[test]
fn blocks_placed_beyond_the_bones_held_grow_the_gpu_box() {
    let Some(gpu) = gpu_or_skip("blocks_placed_beyond_the_bones_held_grow_the_gpu_box") else {
        return;
    };
    let (mut built, config) = scene(&slab(r#"Remove(cell: (0, 0, 0))"#));
    let mut r = renderer(gpu, &config);
    let first = r.sync(&mut built.sim.world);
    let g = grid_entity(&mut built);
    let held = dentlab::render::bones::ChunkBox::of_grid(built.sim.grid(g));
    assert_eq!(first.bone_chunks as usize, held.len());
    built
        .sim
        .place(g, "light_armor", dentlab_components::BlockSize::One, glam::IVec3::new(400, 0, 0))
        .unwrap();
    let grown = r.sync(&mut built.sim.world);
    assert!(grown.bone_chunks > first.bone_chunks, "{grown:?}");
    // Bone writes outside the schedule: forget, and everything goes up again.
    r.forget();
    assert_eq!(r.sync(&mut built.sim.world).bone_chunks, grown.bone_chunks);
}

fn grid_entity(built: &mut dentlab::scenario::BuiltScenario) -> bevy_ecs::entity::Entity {
    let w = &mut built.sim.world;
    w.query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<dentlab_components::GridId>>(
    )
    .single(w)
    .unwrap()
}
