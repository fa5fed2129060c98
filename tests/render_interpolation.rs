//! Drawing between two ticks: with the previous tick kept, alpha 1 is the last tick's picture
//! byte for byte, alpha 0 the tick before's (as a renderer drew it then), a value between is
//! neither; the previous bones catch up where the last tick did not write; rendering never
//! changes the simulation.

mod render_support;

use dentlab::render::{Camera, View, gpu_or_skip};
use glam::Vec3;
use render_support::*;

const SIZE: (u32, u32) = (256, 192);

/// A 32 m slab; grenades that destroy nothing dent it at X (ticks 0 and 2) and, eight bone
/// chunks away, at Y (tick 1), so consecutive ticks write different chunks.
const SLAB: &str = r#"(name: "dents", seed: 3,
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (32, 32, 2))])],
    events: [
        (tick: 0, event: Explosion(at: (6.0, 6.0, 2.6), kind: "grenade", damage: 0.0, deformation_intensity: 0.6)),
        (tick: 1, event: Explosion(at: (26.0, 26.0, 2.6), kind: "grenade", damage: 0.0, deformation_intensity: 0.6)),
        (tick: 2, event: Explosion(at: (6.5, 6.0, 2.6), kind: "grenade", damage: 0.0, deformation_intensity: 0.6)),
    ],
    ticks: 3)"#;

fn camera() -> Camera {
    Camera { eye: Vec3::new(16.0, -14.0, 26.0), target: Vec3::new(16.0, 15.0, 0.0), fov_deg: 50.0 }
}

/// The picture of the slab after `ticks` ticks, from a fresh renderer (no previous tick).
fn alone(gpu: dentlab::render::Gpu, ticks: u64, view: View) -> image::RgbaImage {
    let (mut built, config) = scene(SLAB);
    built.run(ticks, |_, _| {});
    let mut r = renderer(gpu, &config);
    shot(&mut r, &mut built, &camera(), view, SIZE)
}

/// Another handle on the same device.
fn again(g: &dentlab::render::Gpu) -> dentlab::render::Gpu {
    dentlab::render::Gpu { device: g.device.clone(), queue: g.queue.clone(), info: g.info.clone() }
}

fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count()
}

#[test]
fn alpha_1_is_the_last_tick_and_alpha_0_the_tick_before_byte_for_byte() {
    let Some(gpu) = gpu_or_skip("alpha_1_is_the_last_tick_and_alpha_0_the_tick_before") else {
        return;
    };
    for view in [View::Shaded, View::Heatmap] {
        let (mut built, config) = scene(SLAB);
        let mut r = renderer(again(&gpu), &config);
        r.keep_previous_tick(true);
        // Synced after every tick, as the sandbox does.
        r.sync(&mut built.sim.world);
        built.run(3, |_, sim| {
            r.sync(&mut sim.world);
        });
        let world = &mut built.sim.world;
        let last = r.frame_between(world, &camera(), view, SIZE, 1.0);
        let before = r.frame_between(world, &camera(), view, SIZE, 0.0);
        let half = r.frame_between(world, &camera(), view, SIZE, 0.5);
        // Syncing again at the same tick (every frame does) keeps the previous tick.
        let before_again = r.frame_between(world, &camera(), view, SIZE, 0.0);
        let want_last = alone(again(&gpu), 3, view);
        let want_before = alone(again(&gpu), 2, view);
        assert!(differing(&want_last, &want_before) > 50, "{view:?}: the ticks must differ");
        assert!(
            last == want_last,
            "{view:?}: alpha 1 differs from the last tick in {} pixels: {}",
            differing(&last, &want_last),
            keep(&last, "alpha1.png").display()
        );
        // The heatmap's colour scale is the last tick's: compare it at alpha 1 only.
        if view == View::Shaded {
            assert!(
                before == want_before,
                "alpha 0 differs from the tick before in {} pixels: {} vs {}",
                differing(&before, &want_before),
                keep(&before, "alpha0.png").display(),
                keep(&want_before, "tick2.png").display()
            );
            assert!(before_again == want_before, "a second sync at the same tick lost it");
        }
        assert!(differing(&half, &want_last) > 0, "{view:?}: alpha 0.5 is the last tick");
        assert!(differing(&half, &want_before) > 0, "{view:?}: alpha 0.5 is the tick before");
    }
}

#[test]
fn without_the_previous_tick_kept_every_alpha_draws_the_last_tick() {
    let Some(gpu) = gpu_or_skip("without_the_previous_tick_kept_every_alpha_draws_the_last") else {
        return;
    };
    let (mut built, config) = scene(SLAB);
    let mut r = renderer(again(&gpu), &config);
    r.sync(&mut built.sim.world);
    built.run(2, |_, sim| {
        r.sync(&mut sim.world);
    });
    let world = &mut built.sim.world;
    let at_0 = r.frame_between(world, &camera(), View::Shaded, SIZE, 0.0);
    let at_1 = r.frame(world, &camera(), View::Shaded, SIZE);
    assert!(at_0 == at_1);
    assert!(at_1 == alone(gpu, 2, View::Shaded));
}

#[test]
fn rendering_between_ticks_never_changes_the_state_hash() {
    let Some(gpu) = gpu_or_skip("rendering_between_ticks_never_changes_the_state_hash") else {
        return;
    };
    let (mut plain, _) = scene(SLAB);
    let mut plain_hashes = Vec::new();
    plain.run(3, |_, sim| plain_hashes.push(sim.state_hash()));
    let (mut drawn, config) = scene(SLAB);
    let mut r = renderer(gpu, &config);
    r.keep_previous_tick(true);
    let mut drawn_hashes = Vec::new();
    drawn.run(3, |_, sim| {
        for alpha in [0.0, 0.5, 1.0] {
            r.frame_between(&mut sim.world, &camera(), View::Gizmos, (64, 48), alpha);
        }
        drawn_hashes.push(sim.state_hash());
    });
    assert_eq!(plain_hashes, drawn_hashes);
}

#[test]
fn the_content_version_changes_only_when_what_is_drawn_changes() {
    let Some(gpu) = gpu_or_skip("the_content_version_changes_only_when_what_is_drawn_changes")
    else {
        return;
    };
    // Dents at ticks 0, 1, 2 (SLAB), then quiet ticks.
    let (mut built, config) = scene(&SLAB.replace("ticks: 3", "ticks: 6"));
    let mut r = renderer(gpu, &config);
    r.keep_previous_tick(true);
    r.sync(&mut built.sim.world);
    let first = r.content_version();
    r.sync(&mut built.sim.world);
    assert_eq!(r.content_version(), first, "nothing happened, nothing changed");
    assert!(!r.between_ticks_differ());
    let mut seen = Vec::new();
    built.run(5, |_, sim| {
        let v = r.content_version();
        r.sync(&mut sim.world);
        seen.push((r.content_version() != v, r.between_ticks_differ()));
    });
    // Ticks 1–3 dent; tick 4 moves nothing but the previous bones catch up; tick 5 is quiet.
    assert_eq!(seen, vec![(true, true), (true, true), (true, true), (true, false), (false, false)]);
}
