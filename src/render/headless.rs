//! Pictures without a window: `dentlab run SCENARIO --png FILE [--png-every N]`.

use super::assets::{AssetError, RenderAssets, default_asset_dir};
use super::camera::{Camera, DEFAULT_FOV_DEG};
use super::renderer::{Renderer, UploadStats, type_layers, world_bounds_m};
use super::{Gpu, GpuError, View};
use crate::scenario::{LoadedScenario, ScenarioError, build_simulation};
use dentlab_components::config::SimulationConfiguration;
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Why pictures could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// An asset.
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// The GPU.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// Writing a picture.
    #[error("{0}: {1}")]
    Write(PathBuf, String),
    /// A grid the GPU cannot hold.
    #[error("cannot draw {0}")]
    TooLarge(String),
}

/// What to draw and where.
#[derive(Clone, Debug)]
pub struct PngOptions {
    /// The final picture.
    pub file: PathBuf,
    /// Also write `STEM_NNNNNN.png` beside it every this many ticks (tick 0 included).
    pub every: Option<u64>,
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// Colouring.
    pub view: View,
    /// Camera eye, over the scenario's.
    pub eye: Option<Vec3>,
    /// Camera target, over the scenario's.
    pub target: Option<Vec3>,
    /// Ticks instead of the scenario's.
    pub ticks: Option<u64>,
    /// Seed instead of the scenario's.
    pub seed: Option<u64>,
    /// Asset folder (default: [`default_asset_dir`]).
    pub assets: Option<PathBuf>,
    /// A model map, over the scenario's `models` (none: every block a cube).
    pub models: Option<PathBuf>,
}

impl PngOptions {
    /// Defaults: 1280×720, shaded, the scenario's camera.
    pub fn new(file: impl Into<PathBuf>) -> Self {
        Self {
            file: file.into(),
            every: None,
            size: (1280, 720),
            view: View::Shaded,
            eye: None,
            target: None,
            ticks: None,
            seed: None,
            assets: None,
            models: None,
        }
    }
}

/// What was drawn.
#[derive(Clone, Debug)]
pub struct PngReport {
    /// Files written, in order.
    pub written: Vec<PathBuf>,
    /// The adapter.
    pub adapter: String,
    /// Quads drawn in the last picture.
    pub quads: u64,
    /// Everything uploaded.
    pub uploaded: UploadStats,
    /// Time spent drawing and reading back, all pictures.
    pub render_time: Duration,
    /// The camera used.
    pub camera: Camera,
}

/// Loads the shipped assets for `config`'s block types (or those under `dir`).
pub fn load_assets(
    config: &SimulationConfiguration,
    dir: Option<&Path>,
) -> Result<RenderAssets, AssetError> {
    let (names, _) = type_layers(config);
    let dir = dir.map(Path::to_path_buf).unwrap_or_else(default_asset_dir);
    RenderAssets::load(&dir, &names)
}

/// [`load_assets`], with the models of the map at `models` where one is given.
pub fn load_assets_with_models(
    config: &SimulationConfiguration,
    dir: Option<&Path>,
    models: Option<&Path>,
) -> Result<RenderAssets, AssetError> {
    let assets = load_assets(config, dir)?;
    match models {
        Some(map) => assets.with_models(super::model::ModelSet::load(map)?),
        None => Ok(assets),
    }
}

/// The model map a picture of `loaded` uses: `opts.models`, else the scenario's.
fn models_of(loaded: &LoadedScenario, opts: &PngOptions) -> Option<PathBuf> {
    opts.models.clone().or_else(|| loaded.models_path())
}

/// The camera: flags over the scenario's over a three-quarter framing of `bounds`.
pub fn resolve_camera(
    loaded: &LoadedScenario,
    bounds: Option<(Vec3, Vec3)>,
    eye: Option<Vec3>,
    target: Option<Vec3>,
) -> Camera {
    let (lo, hi) = bounds.unwrap_or((Vec3::ZERO, Vec3::ONE));
    let mut cam = Camera::framing(lo, hi);
    if let Some(c) = &loaded.scenario.camera {
        cam = Camera {
            eye: Vec3::new(c.eye.0, c.eye.1, c.eye.2),
            target: Vec3::new(c.target.0, c.target.1, c.target.2),
            fov_deg: c.fov_deg,
        };
    }
    if let Some(e) = eye {
        cam.eye = e;
    }
    if let Some(t) = target {
        cam.target = t;
    }
    if cam.fov_deg <= 0.0 {
        cam.fov_deg = DEFAULT_FOV_DEG;
    }
    cam
}

/// `dir/STEM_NNNNNN.png` for the picture after `tick` ticks.
pub fn sequence_path(file: &Path, tick: u64) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".into());
    file.with_file_name(format!("{stem}_{tick:06}.png"))
}

fn save(img: &image::RgbaImage, path: &Path) -> Result<(), RenderError> {
    // Whole or not at all: a failed write leaves the old picture (its folder is made if
    // missing, like every output's).
    crate::output::write_png(path, img)
        .map_err(|e| RenderError::Write(path.to_path_buf(), e.message))
}

/// Runs a scenario and writes its pictures.
pub fn render_scenario(
    loaded: &LoadedScenario,
    opts: &PngOptions,
) -> Result<PngReport, RenderError> {
    let models = models_of(loaded, opts);
    let assets =
        load_assets_with_models(&loaded.config, opts.assets.as_deref(), models.as_deref())?;
    let mut built = build_simulation(loaded, opts.seed)?;
    super::bones::follow(&mut built.sim.world);
    let gpu = Gpu::new()?;
    let adapter = format!("{} ({:?}, {:?})", gpu.info.name, gpu.info.backend, gpu.info.device_type);
    let mut renderer = Renderer::new(gpu, &loaded.config, &assets);
    let camera =
        resolve_camera(loaded, world_bounds_m(&mut built.sim.world), opts.eye, opts.target);
    let mut written = Vec::new();
    let mut render_time = Duration::ZERO;
    let mut failure = None;
    let mut shoot =
        |world: &mut bevy_ecs::world::World, path: PathBuf, written: &mut Vec<PathBuf>| {
            let t = Instant::now();
            let img = renderer.frame(world, &camera, opts.view, opts.size);
            render_time += t.elapsed();
            if let Some(why) = renderer.refused() {
                failure = failure.take().or(Some(RenderError::TooLarge(why.to_string())));
                return;
            }
            match save(&img, &path) {
                Ok(()) => written.push(path),
                Err(e) => failure = failure.take().or(Some(e)),
            }
        };
    if let Some(n) = opts.every.filter(|n| *n > 0) {
        shoot(&mut built.sim.world, sequence_path(&opts.file, 0), &mut written);
        let ticks = opts.ticks.unwrap_or(loaded.scenario.ticks);
        built.run(ticks, |tick, sim| {
            // Pictures are `n` ticks apart: the renderer's log keeps each tick's boxes.
            super::bones::record_tick(&mut sim.world);
            if tick % n == 0 {
                shoot(&mut sim.world, sequence_path(&opts.file, tick), &mut written);
            }
        });
    } else {
        built.run(opts.ticks.unwrap_or(loaded.scenario.ticks), |_, _| {});
    }
    shoot(&mut built.sim.world, opts.file.clone(), &mut written);
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(PngReport {
        written,
        adapter,
        quads: renderer.quad_count(),
        uploaded: renderer.uploaded,
        render_time,
        camera,
    })
}

/// Draws `sim` as it stands (a replay's tick reached by a seek) to `opts.file`, framed as
/// [`render_scenario`] frames `loaded` (`opts.every`, `ticks` and `seed` are not used).
pub fn render_state(
    loaded: &LoadedScenario,
    sim: &mut dentlab_systems::prelude::Simulation,
    opts: &PngOptions,
) -> Result<PngReport, RenderError> {
    let models = models_of(loaded, opts);
    let assets =
        load_assets_with_models(&loaded.config, opts.assets.as_deref(), models.as_deref())?;
    let gpu = Gpu::new()?;
    let adapter = format!("{} ({:?}, {:?})", gpu.info.name, gpu.info.backend, gpu.info.device_type);
    let mut renderer = Renderer::new(gpu, &loaded.config, &assets);
    let camera = resolve_camera(loaded, world_bounds_m(&mut sim.world), opts.eye, opts.target);
    let t = Instant::now();
    let img = renderer.frame(&mut sim.world, &camera, opts.view, opts.size);
    let render_time = t.elapsed();
    if let Some(why) = renderer.refused() {
        return Err(RenderError::TooLarge(why.to_string()));
    }
    save(&img, &opts.file)?;
    Ok(PngReport {
        written: vec![opts.file.clone()],
        adapter,
        quads: renderer.quad_count(),
        uploaded: renderer.uploaded,
        render_time,
        camera,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::parse_scenario;

    const WITH_CAMERA: &str = r#"(name: "c", grids: [(blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))])],
        ticks: 1, camera: (eye: (-3.0, -4.0, 5.0), target: (0.5, 0.5, 0.5)))"#;

    #[test]
    fn the_scenario_camera_is_used_and_flags_override_it() {
        let l = parse_scenario(Path::new("c.ron"), WITH_CAMERA).unwrap();
        let c = resolve_camera(&l, None, None, None);
        assert_eq!(
            (c.eye, c.target, c.fov_deg),
            (Vec3::new(-3.0, -4.0, 5.0), Vec3::splat(0.5), 45.0)
        );
        let c = resolve_camera(&l, None, Some(Vec3::new(9.0, 9.0, 9.0)), None);
        assert_eq!((c.eye, c.target), (Vec3::splat(9.0), Vec3::splat(0.5)));
        // Without one, the bounding box is framed from front left, above.
        let plain = WITH_CAMERA.split(", camera:").next().unwrap().to_string() + ")";
        let l = parse_scenario(Path::new("c.ron"), &plain).unwrap();
        let c = resolve_camera(&l, Some((Vec3::ZERO, Vec3::ONE)), None, None);
        assert_eq!(c.target, Vec3::splat(0.5));
        assert!(c.eye.x < 0.0 && c.eye.y < 0.0 && c.eye.z > 1.0);
    }

    #[test]
    fn a_bad_camera_is_reported_with_its_field() {
        let bad = WITH_CAMERA
            .replace("target: (0.5, 0.5, 0.5)", "target: (-3.0, -4.0, 5.0), fov_deg: 0.0");
        let e = parse_scenario(Path::new("c.ron"), &bad).unwrap_err().to_string();
        assert!(e.contains("camera.fov_deg") && e.contains("eye and target must differ"), "{e}");
    }

    #[test]
    fn sequence_frames_sit_beside_the_picture() {
        assert_eq!(sequence_path(Path::new("out/hull.png"), 42), Path::new("out/hull_000042.png"));
    }
}
