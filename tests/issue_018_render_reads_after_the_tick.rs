//! Issue 18: the renderer follows the bones without adding systems to the simulation's
//! schedule. After each tick it reads the boxes each grid's `BoneStorage` says that tick
//! wrote (`written_last_tick`: the touched log the no-inversion pass drained, then the pass's
//! own writes). Checked here:
//! - those boxes are, tick by tick, exactly what systems copying `touched` just before the
//!   pass and `settled` just after it saw (the renderer's former way, rebuilt here as the
//!   oracle), with writes made between ticks and a tick whose configuration tightens the
//!   limits (the pass then runs over every bone);
//! - following a world leaves its schedule as it was;
//! - with several ticks between two syncs, recorded ticks upload only what they wrote and the
//!   picture is the one a fresh renderer draws; a tick left unrecorded makes the renderer
//!   upload every chunk instead of drawing stale bones.

mod render_support;

use bevy_ecs::prelude::*;
use dentlab::render::bones::{follow, record_tick, take_dirty};
use dentlab::render::{Camera, View, gpu_or_skip};
use dentlab::scenario::{build_simulation, parse_scenario};
use dentlab_components::prelude::*;
use dentlab_systems::prelude::TickSystems;
use glam::{IVec3, Vec3};
use render_support::*;
use std::path::Path;

/// A slab under a warhead with a wide minimum gap (the no-inversion pass has work), a second
/// blast and a destroyed block, and at tick 3 a configuration that tightens both limits.
const BUSY: &str = r#"(name: "busy", seed: 5,
    config: (bone_deformation: (max_bone_offset_m: 0.45, min_bone_gap_m: 0.9)),
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (16, 16, 3))])],
    events: [
        (tick: 0, event: Explosion(at: (8.0, 8.0, 3.5), kind: "warhead")),
        (tick: 1, event: Explosion(at: (2.0, 13.0, 3.5), kind: "grenade")),
        (tick: 2, event: DestroyByDamage(cell: (61, 2, 9))),
        (tick: 3, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.1, min_bone_gap_m: 0.95)))),
    ],
    ticks: 5)"#;

/// The boxes the former in-schedule systems copied.
#[derive(Resource, Default)]
struct Oracle(Vec<(Entity, IVec3, IVec3)>);

fn copy_touched(mut o: ResMut<Oracle>, grids: Query<(Entity, &BoneStorage)>) {
    for (e, b) in &grids {
        o.0.extend(b.touched().iter().map(|&(lo, hi)| (e, lo, hi)));
    }
}

fn copy_settled(mut o: ResMut<Oracle>, grids: Query<(Entity, &BoneStorage)>) {
    for (e, b) in &grids {
        o.0.extend(b.no_inversion_writes().iter().map(|&(lo, hi)| (e, lo, hi)));
    }
}

fn sorted(mut v: Vec<(Entity, IVec3, IVec3)>) -> Vec<(Entity, [i32; 3], [i32; 3])> {
    let mut out: Vec<_> = v.drain(..).map(|(e, a, b)| (e, a.to_array(), b.to_array())).collect();
    out.sort();
    out
}

#[test]
fn the_boxes_read_after_a_tick_are_those_the_schedule_systems_saw() {
    let loaded = parse_scenario(Path::new("busy.ron"), BUSY).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    follow(&mut built.sim.world);
    built.sim.world.init_resource::<Oracle>();
    built.sim.schedule.add_systems((
        copy_touched.after(TickSystems::Destruction).before(TickSystems::Constraints),
        copy_settled.after(TickSystems::Constraints).before(TickSystems::Advance),
    ));
    let grid = {
        let w = &mut built.sim.world;
        w.query_filtered::<Entity, With<GridId>>().single(w).expect("one grid")
    };
    let mut wrote = Vec::new();
    built.run(5, |tick, sim| {
        record_tick(&mut sim.world);
        let read = take_dirty(&mut sim.world).expect("every tick recorded");
        let seen = std::mem::take(&mut sim.world.resource_mut::<Oracle>().0);
        wrote.push(!seen.is_empty());
        assert_eq!(sorted(read), sorted(seen), "tick {tick}");
        if tick == 1 {
            // A write between ticks (an editor's): the next tick's pass drains it.
            let mut bones = sim.world.get_mut::<BoneStorage>(grid).expect("grid");
            bones.set(IVec3::new(4, 4, 1), Vec3::new(0.0, 0.0, 0.01)).expect("in storage");
        }
    });
    // Ticks 1 to 4 write (the blasts, the bone set between ticks with the grenade, the
    // destroyed block, the tightening's clamp); tick 5 writes nothing.
    assert_eq!(wrote, [true, true, true, true, false]);
}

#[test]
fn following_a_world_adds_no_system_to_its_schedule() {
    let loaded = parse_scenario(Path::new("busy.ron"), BUSY).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    follow(&mut built.sim.world);
    // The seven phase systems (events, projectiles, explosions, impacts, destruction,
    // constraints, advance) and nothing else.
    assert_eq!(built.sim.schedule.systems_len(), 7);
    // Run, the schedule holds what an unfollowed one holds (its own sync points included).
    built.run(1, |_, sim| record_tick(&mut sim.world));
    let mut plain = build_simulation(&loaded, None).expect("build");
    plain.run(1, |_, _| {});
    assert_eq!(built.sim.schedule.systems_len(), plain.sim.schedule.systems_len());
}

/// A wide slab: 64 × 64 × 4 one-metre blocks, bones 0..=64 along x and y, 0..=4 along z.
const SLAB: &str = r#"(name: "slab", seed: 1,
    grids: [(blocks: [Fill(kind: "heavy_armor", size: 1.0, from: (0, 0, 0), count: (64, 64, 4))])],
    events: [
        (tick: 0, event: Explosion(at: (20.0, 20.0, 5.0), kind: "grenade", damage: 0.0)),
        (tick: 1, event: Explosion(at: (44.0, 40.0, 5.0), kind: "grenade", damage: 0.0)),
        (tick: 2, event: Explosion(at: (10.0, 50.0, 5.0), kind: "grenade", damage: 0.0)),
        (tick: 3, event: Explosion(at: (50.0, 12.0, 5.0), kind: "grenade", damage: 0.0)),
    ],
    ticks: 4)"#;

/// Chunks of the slab: bones 0..=64 span chunks 0..=8 along x and y (9 each), 0..=4 one
/// chunk along z: 9 × 9 × 1 = 81.
const SLAB_CHUNKS: u64 = 81;

#[test]
fn several_ticks_between_two_syncs_upload_what_they_wrote_or_everything() {
    let Some(gpu) =
        gpu_or_skip("several_ticks_between_two_syncs_upload_what_they_wrote_or_everything")
    else {
        return;
    };
    let (mut built, config) = scene(SLAB);
    let mut r = renderer(gpu, &config);
    assert_eq!(r.sync(&mut built.sim.world).bone_chunks, SLAB_CHUNKS);
    let cam = Camera::framing(Vec3::ZERO, Vec3::new(64.0, 64.0, 4.0));
    // Two ticks, each recorded: only their chunks go up, and nothing is stale.
    built.run_range(0, 2, |_, sim| record_tick(&mut sim.world));
    let up = r.sync(&mut built.sim.world);
    assert!(up.bone_chunks >= 2 && up.bone_chunks < SLAB_CHUNKS, "{up:?}");
    let followed = r.frame(&mut built.sim.world, &cam, View::Heatmap, (160, 120));
    let g = dentlab::render::Gpu::new().expect("device");
    let mut fresh = renderer(g, &config);
    let whole = fresh.frame(&mut built.sim.world, &cam, View::Heatmap, (160, 120));
    assert!(followed == whole, "the followed picture differs from a fresh renderer's");
    // Two more, the first left unrecorded: every chunk goes up.
    built.run_range(2, 4, |tick, sim| {
        if tick == 4 {
            record_tick(&mut sim.world);
        }
    });
    assert_eq!(r.sync(&mut built.sim.world).bone_chunks, SLAB_CHUNKS);
    assert_eq!(r.sync(&mut built.sim.world).bone_chunks, 0, "then nothing until a tick runs");
}
