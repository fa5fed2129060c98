//! Pictures on a real adapter (lavapipe in CI): the same scene gives the same bytes; a
//! destruction changes pixels where its bones moved and nowhere else; a destroyed block
//! surrounded by others leaves no crack at any of several angles; every view draws; shipped
//! scenarios match their reference pictures (`DENTLAB_BLESS=1` rewrites them).

mod render_support;

use dentlab::render::{Camera, View, gpu_or_skip};
use dentlab_components::bones::{BoneStorage, bone_rest_position_m};
use glam::{IVec3, Vec3};
use render_support::*;

/// A 5 × 5 × 3 slab of 1 m light armour; the middle block of the middle layer is destroyed at
/// tick 1 (surrounded on every side). Its corner pattern reaches the top surface's bones.
const SLAB: &str = r#"(
    name: "slab",
    seed: 3,
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (5, 5, 3))])],
    events: [(tick: 0, event: DestroyByDamage(cell: (9, 9, 5)))],
    ticks: 1,
)"#;

/// Mixed sizes meeting on the side faces (T-junctions where a 1 m face edge meets 0.5 m and
/// 0.25 m faces): layers of 1, 0.5, 1, 0.25 and 1 m blocks three metres wide; the middle 1 m
/// block is destroyed, surrounded, and its pattern reaches the side surfaces' bones.
const LAYERS: &str = r#"(
    name: "layers",
    seed: 4,
    grids: [(blocks: [
        Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (3, 3, 1)),
        Fill(kind: "light_armor", size: 0.5, from: (0, 0, 4), count: (6, 6, 2)),
        Fill(kind: "heavy_armor", size: 1.0, from: (0, 0, 8), count: (3, 3, 1)),
        Fill(kind: "light_armor", size: 0.25, from: (0, 0, 12), count: (12, 12, 2)),
        Fill(kind: "light_armor", size: 1.0, from: (0, 0, 14), count: (3, 3, 1)),
    ])],
    events: [(tick: 0, event: DestroyByDamage(cell: (5, 5, 9)))],
    ticks: 1,
)"#;

const SIZE: (u32, u32) = (320, 240);

fn slab_camera() -> Camera {
    Camera { eye: Vec3::new(-3.0, -5.0, 9.0), target: Vec3::new(2.5, 2.5, 2.0), fov_deg: 45.0 }
}

#[test]
fn the_same_scene_renders_to_the_same_bytes() {
    let Some(gpu) = gpu_or_skip("the_same_scene_renders_to_the_same_bytes") else { return };
    let mut pictures = Vec::new();
    let mut gpu = Some(gpu);
    for _ in 0..2 {
        let (mut built, config) = scene(SLAB);
        built.run(1, |_, _| {});
        let g = gpu.take().unwrap_or_else(|| dentlab::render::Gpu::new().expect("second device"));
        let mut r = renderer(g, &config);
        pictures.push(shot(&mut r, &mut built, &slab_camera(), View::Shaded, SIZE));
    }
    assert!(pictures[0].as_raw() == pictures[1].as_raw(), "two renders differ");
}

/// Screen rectangle (pixels, inclusive) of the box of bones `lo..=hi`.
fn project_box(cam: &Camera, lo: IVec3, hi: IVec3, size: (u32, u32)) -> (f32, f32, f32, f32) {
    let vp = cam.view_proj(size.0 as f32 / size.1 as f32);
    let mut r = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for c in 0..8 {
        let b = IVec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        let p = vp * bone_rest_position_m(b).extend(1.0);
        let (x, y) =
            ((p.x / p.w * 0.5 + 0.5) * size.0 as f32, (0.5 - p.y / p.w * 0.5) * size.1 as f32);
        r = (r.0.min(x), r.1.min(y), r.2.max(x), r.3.max(y));
    }
    r
}

fn moved_box(bones: &BoneStorage) -> (IVec3, IVec3) {
    bones.iter_nonzero().fold((IVec3::MAX, IVec3::MIN), |(a, b), (p, _)| (a.min(p), b.max(p)))
}

#[test]
fn a_destruction_changes_pixels_only_where_bones_moved() {
    let Some(gpu) = gpu_or_skip("a_destruction_changes_pixels_only_where_bones_moved") else {
        return;
    };
    let (mut built, config) = scene(SLAB);
    let mut r = renderer(gpu, &config);
    let cam = slab_camera();
    let before = shot(&mut r, &mut built, &cam, View::Shaded, SIZE);
    built.run(1, |_, _| {});
    let after = shot(&mut r, &mut built, &cam, View::Shaded, SIZE);
    let grid = built.sim.world.query::<&BoneStorage>().single(&built.sim.world).unwrap().clone();
    let (lo, hi) = moved_box(&grid);
    assert!(lo.cmple(hi).all(), "the destruction moved no bone");
    // Faces move within one lattice cell of a moved bone (and by at most the offsets).
    let (x0, y0, x1, y1) = project_box(&cam, lo - 1, hi + 1, SIZE);
    let margin = 3.0;
    let (mut inside, mut outside) = (0, 0);
    for (x, y, a) in after.enumerate_pixels() {
        if diff(a, before.get_pixel(x, y)) > 4 {
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            if fx >= x0 - margin && fx <= x1 + margin && fy >= y0 - margin && fy <= y1 + margin {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    let kept = (keep(&before, "dent_before.png"), keep(&after, "dent_after.png"));
    assert!(inside > 200, "only {inside} pixels changed in the dented region ({kept:?})");
    assert_eq!(outside, 0, "{outside} pixels changed outside ({x0},{y0})-({x1},{y1}) ({kept:?})");
}

#[test]
fn a_surrounded_destroyed_block_leaves_no_crack_at_any_angle() {
    let Some(gpu) = gpu_or_skip("a_surrounded_destroyed_block_leaves_no_crack_at_any_angle") else {
        return;
    };
    let mut gpu = Some(gpu);
    for (name, ron, target) in
        [("slab", SLAB, Vec3::new(2.5, 2.5, 1.5)), ("layers", LAYERS, Vec3::new(1.5, 1.5, 2.25))]
    {
        let (mut built, config) = scene(ron);
        let g = gpu.take().unwrap_or_else(|| dentlab::render::Gpu::new().expect("device"));
        let mut r = renderer(g, &config);
        let moved_before = built
            .sim
            .world
            .query::<&BoneStorage>()
            .single(&built.sim.world)
            .unwrap()
            .iter_nonzero()
            .count();
        assert_eq!(moved_before, 0);
        let cams = crack_cameras(target);
        let before: Vec<_> =
            cams.iter().map(|c| shot(&mut r, &mut built, c, View::Shaded, SIZE)).collect();
        built.run(1, |_, _| {});
        for (i, (cam, b)) in cams.iter().zip(&before).enumerate() {
            let a = shot(&mut r, &mut built, cam, View::Shaded, SIZE);
            let (covered, holes) = holes_inside(b, &a);
            assert_eq!(pinholes(b), 0, "{name} angle {i}: pinholes in the intact grid");
            assert_eq!(pinholes(&a), 0, "{name} angle {i}: pinholes after the destruction");
            assert!(covered > 3000, "{name} angle {i}: the grid covers only {covered} pixels");
            let kept = keep(&a, &format!("crack_{name}_angle{i}.png"));
            assert_eq!(
                holes, 0,
                "{name} angle {i}: {holes} background pixels through the armour ({kept:?})"
            );
        }
    }
}

#[test]
fn every_view_draws_something_of_its_own() {
    let Some(gpu) = gpu_or_skip("every_view_draws_something_of_its_own") else { return };
    let (mut built, config) = scene(SLAB);
    built.run(1, |_, _| {});
    let mut r = renderer(gpu, &config);
    let cam = slab_camera();
    let views = [View::Shaded, View::Heatmap, View::Gizmos, View::Wireframe, View::Cause];
    let pics: Vec<_> = views.iter().map(|v| shot(&mut r, &mut built, &cam, *v, SIZE)).collect();
    let bg = image::Rgba(background());
    for (i, p) in pics.iter().enumerate() {
        let drawn = p.pixels().filter(|px| **px != bg).count();
        assert!(drawn > 10_000, "{:?} drew {drawn} pixels", views[i]);
        keep(p, &format!("view_{:?}.png", views[i]));
        for (j, q) in pics.iter().enumerate().take(i) {
            assert!(p.as_raw() != q.as_raw(), "{:?} looks like {:?}", views[i], views[j]);
        }
    }
    // The heatmap's legend: its bar runs from blue (bottom) to red (top).
    let (x0, y0, x1, y1) = dentlab::render::legend::legend_rect(SIZE.0, SIZE.1);
    let mid = (x0 + x1) / 2;
    let top = pics[1].get_pixel(mid, y0 + 1);
    let bottom = pics[1].get_pixel(mid, y1 - 2);
    assert!(top.0[0] > 200 && top.0[2] < 50, "top of the legend {top:?}");
    assert!(bottom.0[2] > 200 && bottom.0[0] < 50, "bottom of the legend {bottom:?}");
    // Cause colouring: destruction is red, so reddish pixels appear.
    let reddish = pics[4].pixels().filter(|p| p.0[0] > p.0[1] + 40 && p.0[0] > p.0[2] + 40).count();
    assert!(reddish > 100, "cause view shows {reddish} destruction-red pixels");
}

#[test]
fn shipped_scenarios_match_their_reference_pictures() {
    let Some(gpu) = gpu_or_skip("shipped_scenarios_match_their_reference_pictures") else { return };
    let mut gpu = Some(gpu);
    for (file, view) in [
        ("mixed_sizes", View::Shaded),
        ("explosion_near_hull", View::Heatmap),
        ("projectile_burst", View::Cause),
    ] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{file}.ron"));
        let loaded = dentlab::scenario::load_scenario(&path).expect("scenario");
        let mut built = dentlab::scenario::build_simulation(&loaded, None).expect("build");
        dentlab::render::bones::follow(&mut built.sim.world);
        let cam = dentlab::render::headless::resolve_camera(
            &loaded,
            dentlab::render::renderer::world_bounds_m(&mut built.sim.world),
            None,
            None,
        );
        built.run(loaded.scenario.ticks, |_, _| {});
        let g = gpu.take().unwrap_or_else(|| dentlab::render::Gpu::new().expect("device"));
        let mut r = renderer(g, &loaded.config);
        let img = r.frame(&mut built.sim.world, &cam, view, SIZE);
        check_reference(&format!("{file}_{view:?}").to_lowercase(), &img);
    }
}

#[test]
fn dentlab_run_png_writes_the_same_bytes_twice_and_a_sequence() {
    let Some(gpu) = gpu_or_skip("dentlab_run_png_writes_the_same_bytes_twice_and_a_sequence")
    else {
        return;
    };
    drop(gpu);
    use dentlab::render::headless::{PngOptions, render_scenario};
    let dir = std::env::temp_dir().join(format!("dentlab-png-{}", std::process::id()));
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/repair.ron");
    let loaded = dentlab::scenario::load_scenario(&path).expect("scenario");
    let mut bytes = Vec::new();
    for run in 0..2 {
        let file = dir.join(format!("run{run}/repair.png"));
        let opts = PngOptions { size: (200, 120), every: Some(10), ..PngOptions::new(&file) };
        let report = render_scenario(&loaded, &opts).expect("render");
        let frames = loaded.scenario.ticks / 10 + 1;
        assert_eq!(report.written.len() as u64, frames + 1, "{:?}", report.written);
        assert!(dir.join(format!("run{run}/repair_000000.png")).exists());
        bytes.push(std::fs::read(&file).expect("picture"));
    }
    assert!(bytes[0] == bytes[1], "the same scenario gave two different pictures");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn light_and_heavy_armour_look_different() {
    let Some(gpu) = gpu_or_skip("light_and_heavy_armour_look_different") else { return };
    let (mut built, config) = scene(
        r#"(name: "two kinds", grids: [(blocks: [
            Block(kind: "light_armor", size: 2.5, at: (0, 0, 0)),
            Block(kind: "heavy_armor", size: 2.5, at: (12, 0, 0)),
        ])], ticks: 0)"#,
    );
    let mut r = renderer(gpu, &config);
    let cam = Camera {
        eye: Vec3::new(2.75, -9.0, 1.25),
        target: Vec3::new(2.75, 0.0, 1.25),
        fov_deg: 40.0,
    };
    let img = shot(&mut r, &mut built, &cam, View::Shaded, SIZE);
    // Mean brightness of the middle of each block's front face.
    let mean = |x0: u32| {
        let mut sum = 0u64;
        for y in 100..140 {
            for x in x0..x0 + 40 {
                let p = img.get_pixel(x, y).0;
                sum += p[0] as u64 + p[1] as u64 + p[2] as u64;
            }
        }
        sum / (40 * 40 * 3)
    };
    let (light, heavy) = (mean(60), mean(220));
    keep(&img, "two_kinds.png");
    assert!(light > heavy + 40, "light armour {light}, heavy {heavy}");
}
