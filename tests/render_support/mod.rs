//! Helpers shared by the render tests (`tests/render_*.rs`). Whether a test runs or skips is
//! decided in one place: `dentlab::render::gpu_or_skip`.
#![allow(dead_code)]

use dentlab::render::headless::load_assets;
use dentlab::render::{Camera, Gpu, Renderer, View};
use dentlab::scenario::{BuiltScenario, build_simulation, parse_scenario};
use image::RgbaImage;
use std::path::Path;

/// A scenario from RON text, built and followed by a renderer's dirty log.
pub fn scene(ron: &str) -> (BuiltScenario, dentlab_components::config::SimulationConfiguration) {
    let loaded = parse_scenario(Path::new("test.ron"), ron).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    dentlab::render::bones::attach(&mut built.sim);
    (built, loaded.config)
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
