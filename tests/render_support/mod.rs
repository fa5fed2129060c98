//! Helpers shared by the render tests (`tests/render_*.rs`). Whether a test runs or skips is
//! decided in one place: `dentlab::render::gpu_or_skip`.
#![allow(dead_code)]

use dentlab::render::headless::load_assets;
use dentlab::render::{Camera, Gpu, Renderer, View};
use dentlab::scenario::{BuiltScenario, build_simulation, parse_scenario};
use glam::Vec3;
use image::RgbaImage;
use std::path::Path;

/// A scenario from RON text, built and followed by a renderer's dirty log.
pub fn scene(ron: &str) -> (BuiltScenario, dentlab_components::config::SimulationConfiguration) {
    let loaded = parse_scenario(Path::new("test.ron"), ron).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    dentlab::render::bones::follow(&mut built.sim.world);
    (built, loaded.config)
}

/// A renderer with the shipped assets and the models of the model map `map`.
pub fn renderer_with_models(
    gpu: Gpu,
    config: &dentlab_components::config::SimulationConfiguration,
    map: &Path,
) -> Renderer {
    let assets = dentlab::render::headless::load_assets_with_models(config, None, Some(map))
        .expect("assets and models");
    Renderer::new(gpu, config, &assets)
}

/// The shipped model map.
pub fn shipped_models() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models.ron")
}

/// A renderer with the shipped assets.
pub fn renderer(
    gpu: Gpu,
    config: &dentlab_components::config::SimulationConfiguration,
) -> Renderer {
    let assets = load_assets(config, None).expect("assets");
    Renderer::new(gpu, config, &assets)
}

/// One picture of the world.
pub fn shot(
    r: &mut Renderer,
    built: &mut BuiltScenario,
    cam: &Camera,
    view: View,
    size: (u32, u32),
) -> RgbaImage {
    r.frame(&mut built.sim.world, cam, view, size)
}

/// The background's bytes as the picture stores them (sRGB).
pub fn background() -> [u8; 4] {
    let b = dentlab::render::renderer::BACKGROUND;
    let s = dentlab::render::legend::linear_to_srgb;
    [s(b.r as f32), s(b.g as f32), s(b.b as f32), 255]
}

/// Largest channel difference of two pixels.
pub fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> u8 {
    (0..4).map(|i| a.0[i].abs_diff(b.0[i])).max().unwrap_or(0)
}

/// Saves a picture under the target folder for a human to look at when a test fails.
pub fn keep(img: &RgbaImage, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join("dentlab-render-tests");
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(name);
    let _ = img.save(&p);
    p
}

/// Compares with `tests/reference/NAME.png`: at most 0.5% of pixels may differ by more than
/// 24 in a channel (drivers round differently). `DENTLAB_BLESS=1` writes the reference.
pub fn check_reference(name: &str, img: &image::RgbaImage) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(format!("{name}.png"));
    if std::env::var("DENTLAB_BLESS").is_ok_and(|v| v == "1") {
        img.save(&path).expect("write reference");
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with DENTLAB_BLESS=1)", path.display()))
        .to_rgba8();
    assert_eq!(want.dimensions(), img.dimensions(), "{name}: size");
    let bad = img.pixels().zip(want.pixels()).filter(|(a, b)| diff(a, b) > 24).count();
    let limit = (img.len() / 4) / 200;
    let kept = keep(img, &format!("{name}.got.png"));
    assert!(bad <= limit, "{name}: {bad} pixels differ from {} (got: {kept:?})", path.display());
}

/// Eight views around `target`: four from above, two from below, one straight down, one level.
pub fn crack_cameras(target: Vec3) -> Vec<Camera> {
    [
        Vec3::new(-4.0, -6.0, 8.0),
        Vec3::new(9.0, -4.0, 7.0),
        Vec3::new(8.0, 9.0, 5.0),
        Vec3::new(-5.0, 8.0, 4.0),
        Vec3::new(0.1, -0.1, 12.0),
        Vec3::new(-6.0, -3.0, -4.0),
        Vec3::new(7.0, 6.0, -5.0),
        Vec3::new(-7.0, 1.0, 0.0),
    ]
    .iter()
    .map(|&e| Camera { eye: target + e, target, fov_deg: 50.0 })
    .collect()
}

/// Background pixels whose eight neighbours are all armour: a T-junction's typical crack.
pub fn pinholes(img: &image::RgbaImage) -> usize {
    let bg = image::Rgba(background());
    let (w, h) = img.dimensions();
    let mut n = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if *img.get_pixel(x, y) == bg
                && (0..9)
                    .filter(|k| *k != 4)
                    .all(|k| *img.get_pixel(x + k % 3 - 1, y + k / 3 - 1) != bg)
            {
                n += 1;
            }
        }
    }
    n
}

/// Pixels of `after` that are background although every pixel within 3 of them is armour in
/// `before` (the intact grid's silhouette, eroded); with how many pixels were checked.
pub fn holes_inside(before: &image::RgbaImage, after: &image::RgbaImage) -> (usize, usize) {
    let bg = image::Rgba(background());
    let (w, h) = before.dimensions();
    let inside = |x: i64, y: i64| {
        (-3..=3).all(|dy: i64| {
            (-3..=3).all(|dx: i64| {
                let (px, py) = (x + dx, y + dy);
                px >= 0
                    && py >= 0
                    && px < w as i64
                    && py < h as i64
                    && *before.get_pixel(px as u32, py as u32) != bg
            })
        })
    };
    let (mut covered, mut holes) = (0, 0);
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if inside(x, y) {
                covered += 1;
                if *after.get_pixel(x as u32, y as u32) == bg {
                    holes += 1;
                    eprintln!("hole at ({x}, {y})");
                }
            }
        }
    }
    (covered, holes)
}
