//! Block models on a real adapter (lavapipe in CI): the shipped models, dented, match their
//! reference pictures; blocks of every size drawn with models leave no crack at any of eight
//! angles, before or after a destruction; every view draws models and the wireframe shows
//! where they are cut at the lattice; a model in centimetres, y up, covers the block as the
//! cube does.

mod render_support;

use dentlab::render::{Camera, View, gpu_or_skip};
use glam::Vec3;
use render_support::*;

const SIZE: (u32, u32) = (320, 240);

/// Neighbours of every size at several alignments, drawn with the shipped models: 2.5 m
/// light armour under 1 m heavy armour, 0.5 m and 0.25 m layers, a 1 m layer offset by half a
/// block (alignment 2 across, 1 up) and a 2.5 m block on top off the lattice. The middle 1 m
/// heavy block (cells 8..12, 8..12, 10..14) is destroyed at tick 1, surrounded on every side.
const LAYERS: &str = r#"(
    name: "model layers",
    seed: 4,
    grids: [(blocks: [
        Fill(kind: "light_armor", size: 2.5, from: (0, 0, 0), count: (2, 2, 1)),
        Fill(kind: "heavy_armor", size: 1.0, from: (0, 0, 10), count: (5, 5, 1)),
        Fill(kind: "light_armor", size: 0.5, from: (0, 0, 14), count: (10, 10, 1)),
        Fill(kind: "light_armor", size: 0.25, from: (0, 0, 16), count: (20, 20, 1)),
        Fill(kind: "light_armor", size: 1.0, from: (2, 2, 17), count: (4, 4, 1)),
        Block(kind: "heavy_armor", size: 2.5, at: (5, 5, 21)),
    ])],
    events: [(tick: 0, event: DestroyByDamage(cell: (9, 9, 12)))],
    ticks: 1,
)"#;

/// One model block of each type and size the README shows, dented by a blast: a 3 × 3 deck
/// of 1 m blocks with a 2.5 m block on it.
fn dented(kind: &str) -> String {
    format!(
        r#"(
    name: "dented {kind}",
    seed: 9,
    grids: [(blocks: [
        Fill(kind: "{kind}", size: 1.0, from: (0, 0, 0), count: (3, 3, 1)),
        Block(kind: "{kind}", size: 2.5, at: (1, 1, 4)),
    ])],
    events: [(tick: 0, event: Explosion(at: (1.9, 0.6, 3.8), kind: "grenade", radius_m: 2.0, damage: 0.0))],
    ticks: 1,
)"#
    )
}

fn dent_camera() -> Camera {
    Camera { eye: Vec3::new(-2.2, -3.4, 5.6), target: Vec3::new(1.5, 1.5, 1.6), fov_deg: 45.0 }
}

#[test]
fn each_shipped_model_dented_matches_its_reference_picture() {
    let Some(gpu) = gpu_or_skip("each_shipped_model_dented_matches_its_reference_picture") else {
        return;
    };
    let mut gpu = Some(gpu);
    for kind in ["light_armor", "heavy_armor"] {
        let (mut built, config) = scene(&dented(kind));
        built.run(1, |_, _| {});
        let g = gpu.take().unwrap_or_else(|| dentlab::render::Gpu::new().expect("device"));
        let mut r = renderer_with_models(g, &config, &shipped_models());
        let img = shot(&mut r, &mut built, &dent_camera(), View::Shaded, SIZE);
        check_reference(&format!("model_{kind}_dented"), &img);
    }
}

#[test]
fn models_of_every_size_leave_no_crack_at_any_angle() {
    let Some(gpu) = gpu_or_skip("models_of_every_size_leave_no_crack_at_any_angle") else {
        return;
    };
    let (mut built, config) = scene(LAYERS);
    let mut r = renderer_with_models(gpu, &config, &shipped_models());
    let target = Vec3::new(2.5, 2.5, 2.6);
    let cams = crack_cameras(target);
    let before: Vec<_> =
        cams.iter().map(|c| shot(&mut r, &mut built, c, View::Shaded, SIZE)).collect();
    built.run(1, |_, _| {});
    for (i, (cam, b)) in cams.iter().zip(&before).enumerate() {
        let a = shot(&mut r, &mut built, cam, View::Shaded, SIZE);
        let (covered, holes) = holes_inside(b, &a);
        let kept = (
            keep(b, &format!("model_crack_{i}_before.png")),
            keep(&a, &format!("model_crack_{i}.png")),
        );
        assert_eq!(pinholes(b), 0, "angle {i}: pinholes in the intact grid ({kept:?})");
        assert_eq!(pinholes(&a), 0, "angle {i}: pinholes after the destruction ({kept:?})");
        assert!(covered > 3000, "angle {i}: the grid covers only {covered} pixels");
        assert_eq!(holes, 0, "angle {i}: {holes} background pixels through the armour ({kept:?})");
    }
}

#[test]
fn every_view_draws_models_and_the_wireframe_shows_the_cuts() {
    let Some(gpu) = gpu_or_skip("every_view_draws_models_and_the_wireframe_shows_the_cuts") else {
        return;
    };
    let (mut built, config) = scene(&dented("light_armor"));
    built.run(1, |_, _| {});
    let mut r = renderer_with_models(gpu, &config, &shipped_models());
    let cam = dent_camera();
    let views = [View::Shaded, View::Heatmap, View::Gizmos, View::Wireframe, View::Cause];
    let pics: Vec<_> = views.iter().map(|v| shot(&mut r, &mut built, &cam, *v, SIZE)).collect();
    let bg = image::Rgba(background());
    for (i, p) in pics.iter().enumerate() {
        let drawn = p.pixels().filter(|px| **px != bg).count();
        assert!(drawn > 10_000, "{:?} drew {drawn} pixels", views[i]);
        keep(p, &format!("model_view_{:?}.png", views[i]));
        for (j, q) in pics.iter().enumerate().take(i) {
            assert!(p.as_raw() != q.as_raw(), "{:?} looks like {:?}", views[i], views[j]);
        }
    }
    // Cause: the blast's colour (explosions are orange-yellow: red and green over blue).
    let warm = pics[4].pixels().filter(|p| p.0[0] > p.0[2] + 40 && p.0[1] > p.0[2] + 20).count();
    assert!(warm > 100, "the cause view shows {warm} explosion-coloured pixels");
    // The wireframe's lines cross the 2.5 m block's top where the lattice plane x = 2 m cuts
    // it (the block spans x 0.25..2.75 m, y 0.25..2.75 m, z 1..3.5 m): sampled on the top at
    // y = 0.6, 0.9, …, 2.4 m, z 3.45 m (the panel is recessed 0.03 × 2.5 = 0.075 m), a line
    // pixel within 2 px of each projected point.
    let wire = &pics[3];
    let vp = cam.view_proj(SIZE.0 as f32 / SIZE.1 as f32);
    let mut on_line = 0;
    let ys = [0.6f32, 0.9, 1.2, 1.5, 1.8, 2.1, 2.4];
    for y in ys {
        let p = vp * Vec3::new(2.0, y, 3.45).extend(1.0);
        let (sx, sy) =
            ((p.x / p.w * 0.5 + 0.5) * SIZE.0 as f32, (0.5 - p.y / p.w * 0.5) * SIZE.1 as f32);
        let dark = (-2..=2).any(|dy: i32| {
            (-2..=2).any(|dx: i32| {
                let (x, y) = (sx as i32 + dx, sy as i32 + dy);
                x >= 0 && y >= 0 && (x as u32) < SIZE.0 && (y as u32) < SIZE.1 && {
                    // The line colour (linear 0.05, 0.08, 0.12: sRGB about 63, 79, 97),
                    // not the background, on faces near white.
                    let px = wire.get_pixel(x as u32, y as u32);
                    *px != bg && px.0[0] < 120
                }
            })
        });
        on_line += dark as usize;
    }
    assert!(
        on_line >= ys.len() - 1,
        "the cut at x = 2 m shows at {on_line} of {} points",
        ys.len()
    );
}

#[test]
fn a_model_in_centimetres_y_up_covers_the_block_as_the_cube_does() {
    let Some(gpu) = gpu_or_skip("a_model_in_centimetres_y_up_covers_the_block_as_the_cube_does")
    else {
        return;
    };
    // A unit cube modelled as a 100 cm box centred on the origin, y up, without texture
    // coordinates: fitted, it is the unit cube again, so its silhouette is the cube's.
    let dir = std::env::temp_dir().join(format!("dentlab-cm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj = String::new();
    for c in 0..8 {
        let at = |bit: i32| if c & bit == 0 { -50.0 } else { 50.0 };
        obj += &format!("v {} {} {}\n", at(1), at(2), at(4));
    }
    // Faces counter-clockwise from outside (y up: the file's +y is dentlab's +z).
    for f in ["1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6"] {
        obj += &format!("f {f}\n");
    }
    std::fs::write(dir.join("cube_cm.obj"), obj).unwrap();
    let map = dir.join("models.ron");
    std::fs::write(&map, r#"(models: [(kind: "light_armor", obj: "cube_cm.obj", up: Y)])"#)
        .unwrap();
    let ron = r#"(
        name: "cm", grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2, 1, 1))])],
        ticks: 0,
    )"#;
    let cam =
        Camera { eye: Vec3::new(-1.5, -2.5, 2.5), target: Vec3::new(1.0, 0.5, 0.5), fov_deg: 45.0 };
    let (mut built, config) = scene(ron);
    let mut cube = renderer(gpu, &config);
    let want = shot(&mut cube, &mut built, &cam, View::Shaded, SIZE);
    let g = dentlab::render::Gpu::new().expect("device");
    let mut modelled = renderer_with_models(g, &config, &map);
    let got = shot(&mut modelled, &mut built, &cam, View::Shaded, SIZE);
    let bg = image::Rgba(background());
    let covered = |img: &image::RgbaImage| img.pixels().filter(|p| **p != bg).count();
    let differ =
        want.pixels().zip(got.pixels()).filter(|(a, b)| (**a == bg) != (**b == bg)).count();
    keep(&got, "model_cm.png");
    assert!(covered(&want) > 5_000);
    // Edge pixels may round either way: at most 1 % of the silhouette differs.
    assert!(differ * 100 <= covered(&want), "{differ} pixels of {} differ", covered(&want));
    let _ = std::fs::remove_dir_all(&dir);
}
