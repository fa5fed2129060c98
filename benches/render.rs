//! Renderer benchmarks on whatever adapter wgpu finds (lavapipe on the project's machines):
//! frame time at 1280×720 for grids of 10,000 and 100,000 blocks, solid (only the surface is
//! drawn: hidden faces are culled) and scattered (every block apart: all six faces drawn), and
//! the bytes uploaded per explosion and per projectile hit; block models (the shipped bevelled
//! light armour, or the map `DENTLAB_BENCH_MODELS` names) against cubes on the same solid
//! hull. Run with
//! `cargo bench --bench render` (`-- --quick` for a short run, `--frames` or `--uploads` for one
//! half, `--models` for the block models alone, `-- --blocks N` to add a size:
//! `scripts/gpu-bench.sh` uses it for 1,000,000 blocks on a real GPU).
#![allow(missing_docs)]

use dentlab::render::headless::load_assets_with_models;
use dentlab::render::renderer::world_bounds_m;
use dentlab::render::{Camera, Gpu, Renderer, View};
use dentlab::scenario::{BuiltScenario, build_simulation, parse_scenario};
use std::path::Path;
use std::time::Instant;

/// 1280×720, or `DENTLAB_BENCH_SIZE=WxH` (a tiny picture isolates the vertex work).
fn size() -> (u32, u32) {
    std::env::var("DENTLAB_BENCH_SIZE")
        .ok()
        .and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        })
        .unwrap_or((1280, 720))
}

/// The box of a benchmark grid of `blocks` 1 m blocks, in blocks.
fn dims(blocks: u64) -> (i64, i64, i64) {
    // Box proportions of a ship, 2 : 8 : 5 at the usual sizes (the 100,000-block case is the
    // 20 × 100 × 50 ship of the deformation benchmark); other sizes scale 1 : 5 : 2.5.
    match blocks {
        10_000 => (10, 40, 25),
        100_000 => (20, 100, 50),
        1_000_000 => (40, 250, 100),
        _ => {
            let unit = (blocks as f64 / 12.5).cbrt();
            let (x, y) = ((unit.round() as i64).max(1), ((unit * 5.0).round() as i64).max(1));
            (x, y, ((blocks as f64 / (x * y) as f64).round() as i64).max(1))
        }
    }
}

/// A grid of about `blocks` 1 m blocks as a box `x × y × z`; scattered leaves a 1 m gap
/// between neighbours.
fn scene(blocks: u64, scattered: bool, events: &str) -> (BuiltScenario, Renderer, Camera) {
    scene_drawn(blocks, scattered, events, false)
}

/// [`scene`], drawn with the shipped block models (`assets/models.ron`) when `models`.
fn scene_drawn(
    blocks: u64,
    scattered: bool,
    events: &str,
    models: bool,
) -> (BuiltScenario, Renderer, Camera) {
    let (x, y, z) = dims(blocks);
    let (step, size) = if scattered { (8, 1.0) } else { (4, 1.0) };
    let mut specs = String::new();
    if scattered {
        for k in 0..z {
            for j in 0..y {
                for i in 0..x {
                    let at = (i * step, j * step, k * step);
                    specs.push_str(&format!(
                        "Block(kind: \"light_armor\", size: {size}, at: {at:?}),"
                    ));
                }
            }
        }
    } else {
        specs = format!(
            "Fill(kind: \"light_armor\", size: {size}, from: (0, 0, 0), count: ({x}, {y}, {z}))"
        );
    }
    let ron =
        format!("(name: \"bench\", grids: [(blocks: [{specs}])], events: [{events}], ticks: 1)");
    let loaded = parse_scenario(Path::new("bench.ron"), &ron).expect("scenario");
    let mut built = build_simulation(&loaded, None).expect("build");
    dentlab::render::bones::follow(&mut built.sim.world);
    let map = std::env::var_os("DENTLAB_BENCH_MODELS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models.ron"));
    let assets = load_assets_with_models(&loaded.config, None, models.then_some(map.as_path()))
        .expect("assets");
    let gpu = Gpu::new().expect("a wgpu adapter (install mesa-vulkan-drivers for lavapipe)");
    let r = Renderer::new(gpu, &loaded.config, &assets);
    let (lo, hi) = world_bounds_m(&mut built.sim.world).expect("blocks");
    (built, r, Camera::framing(lo, hi))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn frame_bench(blocks: u64, scattered: bool, samples: usize) {
    let t = Instant::now();
    let (mut built, mut r, cam) = scene(blocks, scattered, "");
    let setup = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let up = r.sync(&mut built.sim.world);
    let first_sync = t.elapsed().as_secs_f64();
    let g = first_grid(&mut built);
    let n = built.sim.grid(g).len();
    // Warm-up: the first frame compiles the pipelines' shaders in the driver.
    let t = Instant::now();
    r.draw(&cam, View::Shaded, size(), 1.0, &[]);
    let first = t.elapsed().as_secs_f64();
    let mut draw = Vec::new();
    let mut with_readback = Vec::new();
    for _ in 0..samples {
        let t = Instant::now();
        r.sync(&mut built.sim.world);
        r.draw(&cam, View::Shaded, size(), 1.0, &[]);
        draw.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        r.sync(&mut built.sim.world);
        r.draw(&cam, View::Shaded, size(), 1.0, &[]);
        let _ = r.read_back();
        with_readback.push(t.elapsed().as_secs_f64());
    }
    let (d, rb) = (median(draw) * 1e3, median(with_readback) * 1e3);
    let label = format!("{n} blocks, {}", if scattered { "scattered" } else { "solid" });
    let target = if n <= 10_000 {
        format!("< 100 ms: {}", if d < 100.0 { "met" } else { "MISSED" })
    } else {
        "(report)".into()
    };
    println!(
        "{label:<28} {:>9} {:>9.1} {:>9.1} {:>9.1} {:>9.0} {:>10.0}  {target}",
        r.quad_count(),
        d,
        rb,
        first * 1e3,
        first_sync * 1e3,
        (up.bone_bytes + up.quad_bytes) as f64 / 1024.0,
    );
    let _ = setup;
}

/// Median frame time (sync + draw, no read-back) of a solid grid of `blocks` 1 m blocks, and
/// the triangles drawn.
fn solid_frame_ms(blocks: u64, models: bool, samples: usize) -> (f64, u64) {
    let (mut built, mut r, cam) = scene_drawn(blocks, false, "", models);
    r.sync(&mut built.sim.world);
    r.draw(&cam, View::Shaded, size(), 1.0, &[]);
    let mut draw = Vec::new();
    for _ in 0..samples {
        let t = Instant::now();
        r.sync(&mut built.sim.world);
        r.draw(&cam, View::Shaded, size(), 1.0, &[]);
        draw.push(t.elapsed().as_secs_f64());
    }
    (median(draw) * 1e3, r.triangle_count())
}

/// The bevelled light armour model against the cube on the same solid hull, same run.
fn model_bench(sizes: &[u64], samples: usize) {
    println!(
        "\nblock models: solid hulls of the bevelled light armour model (assets/models.ron) \
         against cubes, same run"
    );
    println!(
        "{:<28} {:>12} {:>9} {:>12} {:>9} {:>7}  target",
        "scene", "cube tris", "cube ms", "model tris", "model ms", "ratio"
    );
    // A ratio of two medians: at least 9 frames each, even in the quick run.
    let samples = samples.max(9);
    for &n in sizes {
        let (cube, cube_tris) = solid_frame_ms(n, false, samples);
        let (model, model_tris) = solid_frame_ms(n, true, samples);
        let ratio = model / cube;
        let target = if n <= 10_000 {
            format!("≤ 2×: {}", if ratio <= 2.0 { "met" } else { "MISSED" })
        } else {
            "(report)".into()
        };
        println!(
            "{:<28} {cube_tris:>12} {cube:>9.1} {model_tris:>12} {model:>9.1} {ratio:>6.2}×  {target}",
            format!("{n} blocks, solid")
        );
    }
}

fn first_grid(built: &mut BuiltScenario) -> bevy_ecs::entity::Entity {
    let w = &mut built.sim.world;
    w.query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<dentlab_components::GridId>>(
    )
    .iter(w)
    .next()
    .expect("a grid")
}

fn upload_bench(blocks: u64) {
    // Everything hits the middle of the long side's face (y = 0).
    let (x, _, z) = dims(blocks);
    let (cx, cz) = (x as f32 * 0.5 + 0.1, z as f32 * 0.5 + 0.1);
    let events = [
        (
            "warhead (r 10 m, 5000 damage)",
            format!("Explosion(at: ({cx}, -2.0, {cz}), kind: \"warhead\")"),
        ),
        (
            "grenade (r 3 m, no block lost)",
            format!("Explosion(at: ({cx}, -1.0, {cz}), kind: \"grenade\", damage: 0.0)"),
        ),
        (
            "projectile hit",
            format!(
                "Fire(from: ({cx}, -5.0, {cz}), direction: (0.0, 1.0, 0.0), kind: \"small_caliber\")"
            ),
        ),
    ];
    for (label, event) in events {
        let event = format!("(tick: 0, event: {event})");
        let (mut built, mut r, _) = scene(blocks, false, &event);
        let all = r.sync(&mut built.sim.world);
        built.run(1, |_, _| {});
        let t = Instant::now();
        let up = r.sync(&mut built.sim.world);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{label:<34} {:>7} chunks {:>10} B bones {:>10} B faces  (of {} chunks, {} B: all bones) {ms:>7.1} ms",
            up.bone_chunks, up.bone_bytes, up.quad_bytes, all.bone_chunks, all.bone_bytes
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let only_frames = args.iter().any(|a| a == "--frames");
    let only_uploads = args.iter().any(|a| a == "--uploads");
    let only_models = args.iter().any(|a| a == "--models");
    let extra: Option<u64> = args
        .iter()
        .position(|a| a == "--blocks")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok());
    let samples = if quick { 3 } else { 15 };
    match Gpu::new() {
        Ok(g) => println!(
            "dentlab render benchmarks on {} ({:?}, {:?}); {}x{}, median of {samples}\n",
            g.info.name,
            g.info.backend,
            g.info.device_type,
            size().0,
            size().1
        ),
        Err(e) => {
            eprintln!("SKIPPED: no wgpu adapter ({e})");
            // CI asks for an adapter: a skip there is a failure.
            if std::env::var_os("DENTLAB_REQUIRE_ADAPTER").is_some_and(|v| v == "1") {
                std::process::exit(1);
            }
            return;
        }
    }
    println!(
        "{:<28} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}  target",
        "scene", "quads", "frame ms", "+read ms", "first ms", "sync ms", "upload KiB"
    );
    let mut sizes: Vec<u64> = if quick { vec![10_000] } else { vec![10_000, 100_000] };
    sizes.extend(extra);
    for &n in &sizes {
        if only_uploads || only_models {
            break;
        }
        frame_bench(n, false, samples);
        frame_bench(n, true, samples);
    }
    if !only_uploads {
        model_bench(&sizes, samples);
    }
    if only_frames || only_models {
        return;
    }
    println!(
        "\nbytes uploaded per event, {}-block solid grid (blocks changed: faces rebuilt)",
        if quick { "10,000" } else { "100,000" }
    );
    upload_bench(if quick { 10_000 } else { 100_000 });
}
