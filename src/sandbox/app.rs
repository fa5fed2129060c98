//! The window: eframe (wgpu backend) around [`SandboxUi`]. The viewport is drawn by the same
//! [`Renderer`] as `dentlab run --png`, so the window and the headless pictures share every
//! line of the renderer.
//!
//! Two ways to show the picture ([`ViewportPath`]):
//! - **direct** (the default with eframe's wgpu backend): the renderer is built over eframe's
//!   own device and queue ([`Gpu::shared`]), draws into its offscreen texture and submits;
//!   egui samples that texture where the viewport is ([`egui_wgpu::Renderer::
//!   register_native_texture`], through [`Renderer::picture_view`]: the picture's sRGB bytes
//!   read as egui reads its own textures, so the window shows the PNG's pixels). Nothing is
//!   read back or uploaded, and nothing is waited for: egui's frame is submitted after the
//!   picture on the same queue. A screenshot reads the picture back when it is asked for.
//! - **read-back** (no wgpu render state, a device the renderer cannot use, or
//!   `DENTLAB_VIEWPORT=readback`): the renderer has a device of its own, and each picture is
//!   read back and uploaded as an egui texture.
//!
//! Either way a picture is drawn only when what it would show changed ([`Shown`]): an
//! unchanged frame draws, uploads and submits nothing for the viewport. [`SandboxApp::frame`]
//! is the whole of a frame of ours (eframe calls it; `benches/frame.rs` and the tests drive
//! it through [`super::frame::HeadlessWindow`]).
//!
//! While playing, the picture is drawn between the last two ticks: the renderer keeps the
//! previous tick's bones (it is synced after every tick the frame runs) and draws them at
//! `mix(previous, last, alpha)`, alpha being how far the accumulator is into the next tick.

use super::ui::SandboxUi;
use crate::render::headless::load_assets;
use crate::render::{Gpu, Renderer, View};
use eframe::egui_wgpu;
use egui::{ColorImage, TextureHandle, TextureOptions};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How the viewport's picture reaches the window (see the module's documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ViewportPath {
    /// Drawn on the window's own device into a texture egui samples (falls back to
    /// [`Self::ReadBack`] where there is no wgpu render state or the device will not do).
    #[default]
    Direct,
    /// Drawn on a device of its own, read back and uploaded as an egui texture.
    ReadBack,
}

impl ViewportPath {
    /// [`Self::ReadBack`] when `DENTLAB_VIEWPORT=readback`, else [`Self::Direct`].
    pub fn from_env() -> Self {
        match std::env::var("DENTLAB_VIEWPORT") {
            Ok(v) if v.eq_ignore_ascii_case("readback") => Self::ReadBack,
            _ => Self::Direct,
        }
    }
}

/// What the last picture showed (re-rendered only when this changes).
#[derive(Clone, Debug, PartialEq)]
struct Shown {
    /// The renderer's [`Renderer::content_version`] (filled in by `render`): a tick that
    /// changes nothing drawn draws nothing.
    content: u64,
    generation: u64,
    camera: crate::render::Camera,
    view: View,
    size: (u32, u32),
    /// Where the picture stands between the last two ticks (1 when paused).
    alpha: f32,
    /// The heatmap's fixed full scale, metres (`None`: auto).
    heat_fixed_m: Option<f32>,
}

/// Where a window's frames go (printed when a `--frames N` run ends).
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    /// Frames drawn.
    pub frames: u64,
    /// Wall time from the first frame's start to the last's.
    pub span: Duration,
    /// Time in our code per frame (logic, panels, viewport), summed.
    pub ours: Duration,
    /// Viewport pictures rendered (drawn, and on the read-back path read back and uploaded).
    pub renders: u64,
    /// Of those, the ones drawn straight into a texture egui samples (no read-back).
    pub direct: u64,
    /// Time spent in them, summed.
    pub render_time: Duration,
}

impl FrameStats {
    /// One line: frames, mean frame period, our share, pictures and their mean cost.
    pub fn summary(&self) -> String {
        let ms = |d: Duration, n: u64| d.as_secs_f64() * 1e3 / n.max(1) as f64;
        let how = if self.renders == 0 {
            ""
        } else if self.direct == self.renders {
            " (drawn on the window's device)"
        } else if self.direct == 0 {
            " (read back and uploaded)"
        } else {
            " (some read back)"
        };
        format!(
            "{} frames, {:.1} ms a frame ({:.1} ms in the sandbox's code); {} viewport pictures, \
             {:.1} ms each{how}",
            self.frames,
            ms(self.span, self.frames.saturating_sub(1)),
            ms(self.ours, self.frames),
            self.renders,
            ms(self.render_time, self.renders)
        )
    }
}

/// A picture registered with egui's renderer as a native texture.
struct Native {
    id: egui::TextureId,
    /// The renderer's [`Renderer::targets_made`] when registered (`None`: registered for
    /// another renderer): a new target is registered again under the same id.
    targets_made: Option<u64>,
}

/// One renderer and the texture it fills.
struct Viewport {
    renderer: Option<Renderer>,
    /// Whether `renderer` is on the window's device and draws into a native texture.
    direct: bool,
    texture: Option<TextureHandle>,
    native: Option<Native>,
    shown: Option<Shown>,
    /// The last picture read back (read-back path only).
    last_image: Option<image::RgbaImage>,
    /// What was asked when making a renderer last failed: tried again only when that changes.
    failed: Option<Shown>,
}

impl Viewport {
    fn new() -> Self {
        Self {
            renderer: None,
            direct: false,
            texture: None,
            native: None,
            shown: None,
            last_image: None,
            failed: None,
        }
    }

    /// Drops the renderer (block definitions changed): the next frame makes a new one.
    fn reset(&mut self) {
        self.renderer = None;
        self.shown = None;
        if let Some(n) = &mut self.native {
            n.targets_made = None;
        }
    }

    /// The texture showing the last picture.
    fn texture_id(&self) -> Option<egui::TextureId> {
        match (&self.native, &self.texture) {
            (Some(n), _) if n.targets_made.is_some() => Some(n.id),
            (_, Some(t)) => Some(t.id()),
            _ => None,
        }
    }

    /// The last picture as an image: the one read back, or (direct path) read back now.
    fn image(&mut self) -> Option<image::RgbaImage> {
        if let Some(img) = &self.last_image {
            return Some(img.clone());
        }
        self.shown.as_ref()?;
        self.renderer.as_mut().map(|r| r.read_back())
    }
}

/// The sandbox window.
pub struct SandboxApp {
    /// Panels and session.
    pub ui: SandboxUi,
    /// How the viewport reaches the window ([`ViewportPath::from_env`] by default).
    pub path: ViewportPath,
    a: Viewport,
    b: Viewport,
    sheet: Option<TextureHandle>,
    gpu_error: Option<String>,
    frames: u64,
    /// Exit after this many frames (smoke tests).
    pub exit_after: Option<u64>,
    /// Write a screenshot of the whole window here before exiting.
    pub exit_screenshot: Option<PathBuf>,
    screenshot_asked: bool,
    /// The designer confirmed quitting (or nothing needed confirming): let the window close.
    quitting: bool,
    shot: Option<std::sync::mpsc::Receiver<std::sync::Arc<ColorImage>>>,
    last_time: Option<f64>,
    /// Frame timing (printed at the end of a `--frames` run).
    pub stats: FrameStats,
    first_frame: Option<Instant>,
    /// The [`super::ui::ModelWatch::version`] the viewports' renderers were made with.
    models_drawn: u64,
}

/// The device the viewport draws on: the window's (direct) or one of its own (read-back).
fn viewport_gpu(rs: Option<&egui_wgpu::RenderState>) -> Result<(Gpu, bool), String> {
    if let Some(rs) = rs {
        match Gpu::shared(&rs.device, &rs.queue, rs.adapter.get_info()) {
            Ok(g) => return Ok((g, true)),
            Err(e) => eprintln!("the viewport reads its pictures back: {e}"),
        }
    }
    Gpu::new().map(|g| (g, false)).map_err(|e| e.to_string())
}

impl SandboxApp {
    /// The app over `ui`.
    pub fn new(ui: SandboxUi) -> Self {
        Self {
            ui,
            path: ViewportPath::from_env(),
            a: Viewport::new(),
            b: Viewport::new(),
            sheet: None,
            gpu_error: None,
            frames: 0,
            exit_after: None,
            exit_screenshot: None,
            screenshot_asked: false,
            quitting: false,
            shot: None,
            last_time: None,
            stats: FrameStats::default(),
            first_frame: None,
            models_drawn: 0,
        }
    }

    fn renderer_for(
        vp: &mut Viewport,
        config: &dentlab_components::config::SimulationConfiguration,
        rs: Option<&egui_wgpu::RenderState>,
        models: Option<&crate::render::model::ModelSet>,
    ) -> Result<(), String> {
        if vp.renderer.is_none() {
            let (gpu, direct) = viewport_gpu(rs)?;
            let mut assets = load_assets(config, None).map_err(|e| e.to_string())?;
            if let Some(set) = models {
                assets = assets.with_models(set.clone()).map_err(|e| e.to_string())?;
            }
            let mut r = Renderer::new(gpu, config, &assets);
            r.keep_previous_tick(true);
            // The heatmap's legend is in the tool panel, off the hull (and in screenshots).
            r.draw_legend(false);
            vp.renderer = Some(r);
            vp.direct = direct;
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn render(
        vp: &mut Viewport,
        ctx: &egui::Context,
        rs: Option<&egui_wgpu::RenderState>,
        name: &str,
        world: &mut bevy_ecs::world::World,
        config: &dentlab_components::config::SimulationConfiguration,
        shown: Shown,
        stats: &mut FrameStats,
        models: Option<&crate::render::model::ModelSet>,
    ) -> Result<(), String> {
        let start = Instant::now();
        if vp.renderer.is_none() && vp.failed.as_ref() == Some(&shown) {
            return Ok(());
        }
        if let Err(e) = Self::renderer_for(vp, config, rs, models) {
            vp.failed = Some(shown);
            return Err(e);
        }
        let r = vp.renderer.as_mut().expect("made above");
        if vp.shown.as_ref().is_none_or(|s| s.generation != shown.generation) {
            r.forget();
        }
        // What would be drawn: unchanged content (a tick that moved nothing, a paused world),
        // camera, view and size draw the same picture, and alpha matters only where the last
        // two ticks differ.
        r.sync(world);
        let mut shown = shown;
        shown.content = r.content_version();
        if !r.between_ticks_differ() {
            shown.alpha = 1.0;
        }
        let has_texture = if vp.direct {
            vp.native.as_ref().is_some_and(|n| n.targets_made == Some(r.targets_made()))
        } else {
            vp.texture.is_some()
        };
        if vp.shown.as_ref() == Some(&shown) && has_texture {
            return Ok(());
        }
        r.set_heat_scale(shown.heat_fixed_m);
        match rs.filter(|_| vp.direct) {
            Some(rs) => {
                // Drawn and submitted; egui's frame, submitted after it, samples it.
                r.submit_frame_between(world, &shown.camera, shown.view, shown.size, shown.alpha);
                let made = r.targets_made();
                if vp.native.as_ref().is_none_or(|n| n.targets_made != Some(made)) {
                    let view = r.picture_view().expect("drawn above");
                    let mut egui_renderer = rs.renderer.write();
                    let filter = wgpu::FilterMode::Linear;
                    match &mut vp.native {
                        Some(n) => {
                            egui_renderer.update_egui_texture_from_wgpu_texture(
                                &rs.device, &view, filter, n.id,
                            );
                            n.targets_made = Some(made);
                        }
                        None => {
                            let id =
                                egui_renderer.register_native_texture(&rs.device, &view, filter);
                            vp.native = Some(Native { id, targets_made: Some(made) });
                        }
                    }
                }
                vp.last_image = None;
                stats.direct += 1;
            }
            None => {
                let img =
                    r.frame_between(world, &shown.camera, shown.view, shown.size, shown.alpha);
                let ci = ColorImage::from_rgba_unmultiplied(
                    [img.width() as usize, img.height() as usize],
                    img.as_raw(),
                );
                match &mut vp.texture {
                    Some(t) => t.set(ci, TextureOptions::LINEAR),
                    None => vp.texture = Some(ctx.load_texture(name, ci, TextureOptions::LINEAR)),
                }
                vp.last_image = Some(img);
                if let Some(n) = &mut vp.native {
                    // Shown from the uploaded texture now.
                    n.targets_made = None;
                }
            }
        }
        vp.shown = Some(shown);
        stats.renders += 1;
        stats.render_time += start.elapsed();
        Ok(())
    }

    fn after_frame(
        &mut self,
        ctx: &egui::Context,
        rs: Option<&egui_wgpu::RenderState>,
        size: egui::Vec2,
    ) {
        let ppp = ctx.pixels_per_point();
        let px = ((size.x * ppp).round().max(16.0) as u32, (size.y * ppp).round().max(16.0) as u32);
        let req = std::mem::take(&mut self.ui.requests);
        if req.quit {
            self.quitting = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // The window's close button asks first, as Ctrl+Q does, while work is not exported.
        if ctx.input(|i| i.viewport().close_requested())
            && !self.quitting
            && self.exit_after.is_none()
            && !self.ui.ask_quit()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
        }
        if req.rebuild || self.models_drawn != self.ui.models.version {
            // Block definitions or models may have changed: a new renderer with their
            // textures and models.
            self.models_drawn = self.ui.models.version;
            self.a.reset();
            self.b.reset();
        }
        let rs = rs.filter(|_| self.path == ViewportPath::Direct);
        let camera = self.ui.orbit.camera();
        let shown = Shown {
            content: 0,
            generation: self.ui.generation,
            camera,
            view: self.ui.view,
            size: px,
            alpha: self.ui.tick_fraction,
            heat_fixed_m: self.ui.fixed_heat_scale(),
        };
        let config = self.ui.session.config().clone();
        if let Err(e) = Self::render(
            &mut self.a,
            ctx,
            rs,
            "viewport-a",
            &mut self.ui.session.built.sim.world,
            &config,
            shown.clone(),
            &mut self.stats,
            self.ui.models.good.as_ref(),
        ) {
            if self.gpu_error.is_none() {
                self.ui.status = format!("no picture: {e}");
            }
            self.gpu_error = Some(e);
        }
        if let Some(c) = &mut self.ui.compare
            && c.side_by_side
            && let Some(b) = &mut c.session
        {
            let cfg = b.config().clone();
            // B follows A in whole ticks (several a frame at times, synced once): its last.
            // A new B (re-run) is a new world.
            let shown_b = Shown {
                generation: shown.generation + (c.generation << 32),
                alpha: 1.0,
                ..shown.clone()
            };
            let world = &mut b.built.sim.world;
            let _ = Self::render(
                &mut self.b,
                ctx,
                rs,
                "viewport-b",
                world,
                &cfg,
                shown_b,
                &mut self.stats,
                self.ui.models.good.as_ref(),
            );
        }
        if let Some(path) = req.screenshot {
            // Read back only now, on the direct path: a picture file carries its own legend
            // (the window shows it in a panel).
            match self.a.image() {
                Some(mut img) => {
                    if let Some(scale) =
                        self.ui.heat_scale_m.filter(|_| self.ui.view == View::Heatmap)
                    {
                        crate::render::legend::draw_heat_legend(&mut img, scale);
                    }
                    match crate::output::write_png(&path, &img) {
                        Ok(()) => self.ui.status = format!("screenshot: {}", path.display()),
                        Err(e) => self.ui.status = format!("screenshot failed: {e}"),
                    }
                }
                None => self.ui.status = "no picture to save".into(),
            }
        }
        if req.calibration_sheet {
            // On the window's device too, where there is one (read back: a picture drawn once).
            match viewport_gpu(rs).and_then(|(g, _)| {
                super::calibration::render_sheet(g, &self.ui.draft, super::calibration::SHEET_SIZE)
                    .map_err(|e| e.to_string())
            }) {
                Ok(img) => {
                    let ci = ColorImage::from_rgba_unmultiplied(
                        [img.width() as usize, img.height() as usize],
                        img.as_raw(),
                    );
                    self.sheet = Some(ctx.load_texture("sheet", ci, TextureOptions::LINEAR));
                }
                Err(e) => self.ui.status = format!("calibration sheet: {e}"),
            }
        }
    }

    /// The last viewport picture as an image (read back now on the direct path), as a
    /// screenshot gets it, without its legend; `None` before the first picture.
    pub fn viewport_image(&mut self) -> Option<image::RgbaImage> {
        self.a.image()
    }

    /// Pictures the viewport's renderers have drawn (A's and B's, since they were made): an
    /// unchanged frame adds none.
    pub fn viewport_draws(&self) -> u64 {
        [&self.a, &self.b].iter().filter_map(|v| v.renderer.as_ref()).map(|r| r.draws()).sum()
    }

    /// The texture the viewport shows: a native one (direct) or an uploaded one (read-back).
    pub fn viewport_texture(&self) -> Option<egui::TextureId> {
        self.a.texture_id()
    }

    /// Whether the viewport's last picture went the direct way (drawn on the window's device
    /// into a texture egui samples).
    pub fn viewport_is_direct(&self) -> bool {
        self.a.direct && self.a.renderer.is_some()
    }

    /// One frame of ours, all of it: the ticks due (`dt` from egui's clock), every panel, and
    /// the viewport's picture where it changed. `rs`: the window's wgpu render state, for the
    /// direct path (`None`: read back).
    pub fn frame(&mut self, ui: &mut egui::Ui, rs: Option<&egui_wgpu::RenderState>) {
        let started = Instant::now();
        let first = *self.first_frame.get_or_insert(started);
        self.stats.span = started - first;
        let ctx = ui.ctx().clone();
        let now = ctx.input(|i| i.time);
        let dt = self.last_time.map_or(0.0, |t| now - t);
        self.last_time = Some(now);
        // The renderer follows every tick, so that its previous tick is the one before the
        // last (for drawing between the two). A world rebuilt since it last drew is
        // forgotten there first.
        let generation = self.ui.generation;
        let a = &mut self.a;
        self.ui.logic_with(dt, now, |world| {
            if let Some(r) = &mut a.renderer
                && a.shown.as_ref().is_some_and(|s| s.generation == generation)
            {
                r.sync(world);
            }
        });
        let tex = self.a.texture_id();
        let tex_b = self.b.texture_id();
        let sheet = self.sheet.as_ref().map(|t| t.id());
        let size = self.ui.show(ui, tex, tex_b, sheet);
        self.after_frame(&ctx, rs, size);
        self.frames += 1;
        self.stats.frames = self.frames;
        self.stats.ours += started.elapsed();
    }
}

impl eframe::App for SandboxApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.frame(ui, frame.wgpu_render_state());
        let ctx = ui.ctx().clone();
        // Smoke tests: after N frames, ask for a screenshot of the window, then close.
        if let Some(n) = self.exit_after {
            if self.frames >= n && !self.screenshot_asked {
                self.screenshot_asked = true;
                if self.exit_screenshot.is_some() {
                    let (tx, rx) = std::sync::mpsc::channel();
                    self.shot = Some(rx);
                    ctx.request_screenshot(move |img| {
                        let _ = tx.send(img);
                    });
                } else {
                    println!("frame timing: {}", self.stats.summary());
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            let shot = self.shot.as_ref().and_then(|rx| rx.try_recv().ok());
            if let Some(img) = shot {
                if let Some(path) = &self.exit_screenshot {
                    let [w, h] = img.size;
                    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    match image::RgbaImage::from_raw(w as u32, h as u32, bytes) {
                        Some(rgba) => match crate::output::write_png(path, &rgba) {
                            Ok(()) => println!("screenshot of the window: {}", path.display()),
                            Err(e) => eprintln!("error: {e}"),
                        },
                        None => eprintln!("error: screenshot of unexpected size"),
                    }
                }
                println!("frame timing: {}", self.stats.summary());
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            // Keep frames coming until done.
            ctx.request_repaint();
        }
    }
}
