//! The window: eframe (wgpu backend) around [`SandboxUi`]. The viewport is drawn offscreen by
//! the same [`Renderer`] as `dentlab run --png`, read back and shown as an egui texture, so
//! the window and the headless pictures share every line of the renderer.
//!
//! While playing, the picture is drawn between the last two ticks: the renderer keeps the
//! previous tick's bones (it is synced after every tick the frame runs) and draws them at
//! `mix(previous, last, alpha)`, alpha being how far the accumulator is into the next tick.

use super::ui::SandboxUi;
use crate::render::headless::load_assets;
use crate::render::{Gpu, Renderer, View};
use egui::{ColorImage, TextureHandle, TextureOptions};
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    /// Viewport pictures rendered (offscreen draw, read-back, texture upload).
    pub renders: u64,
    /// Time spent in them, summed.
    pub render_time: Duration,
}

impl FrameStats {
    /// One line: frames, mean frame period, our share, pictures and their mean cost.
    pub fn summary(&self) -> String {
        let ms = |d: Duration, n: u64| d.as_secs_f64() * 1e3 / n.max(1) as f64;
        format!(
            "{} frames, {:.1} ms a frame ({:.1} ms in the sandbox's code); {} viewport pictures, \
             {:.1} ms each",
            self.frames,
            ms(self.span, self.frames.saturating_sub(1)),
            ms(self.ours, self.frames),
            self.renders,
            ms(self.render_time, self.renders)
        )
    }
}

/// One renderer and the texture it fills.
struct Viewport {
    renderer: Option<Renderer>,
    texture: Option<TextureHandle>,
    shown: Option<Shown>,
    last_image: Option<image::RgbaImage>,
    /// What was asked when making a renderer last failed: tried again only when that changes.
    failed: Option<Shown>,
}

impl Viewport {
    fn new() -> Self {
        Self { renderer: None, texture: None, shown: None, last_image: None, failed: None }
    }
}

/// The sandbox window.
pub struct SandboxApp {
    /// Panels and session.
    pub ui: SandboxUi,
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
}

impl SandboxApp {
    /// The app over `ui`.
    pub fn new(ui: SandboxUi) -> Self {
        Self {
            ui,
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
        }
    }

    fn renderer_for(
        vp: &mut Viewport,
        config: &dentlab_components::config::SimulationConfiguration,
    ) -> Result<(), String> {
        if vp.renderer.is_none() {
            let gpu = Gpu::new().map_err(|e| e.to_string())?;
            let assets = load_assets(config, None).map_err(|e| e.to_string())?;
            let mut r = Renderer::new(gpu, config, &assets);
            r.keep_previous_tick(true);
            // The heatmap's legend is in the tool panel, off the hull (and in screenshots).
            r.draw_legend(false);
            vp.renderer = Some(r);
        }
        Ok(())
    }

    fn render(
        vp: &mut Viewport,
        ctx: &egui::Context,
        name: &str,
        world: &mut bevy_ecs::world::World,
        config: &dentlab_components::config::SimulationConfiguration,
        shown: Shown,
        stats: &mut FrameStats,
    ) -> Result<(), String> {
        let start = Instant::now();
        if vp.renderer.is_none() && vp.failed.as_ref() == Some(&shown) {
            return Ok(());
        }
        if let Err(e) = Self::renderer_for(vp, config) {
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
        if vp.shown.as_ref() == Some(&shown) && vp.texture.is_some() {
            return Ok(());
        }
        r.set_heat_scale(shown.heat_fixed_m);
        let img = r.frame_between(world, &shown.camera, shown.view, shown.size, shown.alpha);
        let ci = ColorImage::from_rgba_unmultiplied(
            [img.width() as usize, img.height() as usize],
            img.as_raw(),
        );
        match &mut vp.texture {
            Some(t) => t.set(ci, TextureOptions::LINEAR),
            None => vp.texture = Some(ctx.load_texture(name, ci, TextureOptions::LINEAR)),
        }
        vp.last_image = Some(img);
        vp.shown = Some(shown);
        stats.renders += 1;
        stats.render_time += start.elapsed();
        Ok(())
    }

    fn after_frame(&mut self, ctx: &egui::Context, size: egui::Vec2) {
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
        if req.rebuild {
            // Block definitions may have changed: a new renderer with their textures.
            self.a.renderer = None;
            self.a.shown = None;
            self.b.renderer = None;
            self.b.shown = None;
        }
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
            "viewport-a",
            &mut self.ui.session.built.sim.world,
            &config,
            shown.clone(),
            &mut self.stats,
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
            let _ =
                Self::render(&mut self.b, ctx, "viewport-b", world, &cfg, shown_b, &mut self.stats);
        }
        if let Some(path) = req.screenshot {
            match &self.a.last_image {
                Some(img) => match crate::output::write_png(&path, &{
                    // A picture file carries its own legend (the window shows it in a panel).
                    let mut img = img.clone();
                    if let Some(scale) =
                        self.ui.heat_scale_m.filter(|_| self.ui.view == View::Heatmap)
                    {
                        crate::render::legend::draw_heat_legend(&mut img, scale);
                    }
                    img
                }) {
                    Ok(()) => self.ui.status = format!("screenshot: {}", path.display()),
                    Err(e) => self.ui.status = format!("screenshot failed: {e}"),
                },
                None => self.ui.status = "no picture to save".into(),
            }
        }
        if req.calibration_sheet {
            match Gpu::new().map_err(|e| e.to_string()).and_then(|g| {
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
}

impl eframe::App for SandboxApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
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
        let tex = self.a.texture.as_ref().map(|t| t.id());
        let tex_b = self.b.texture.as_ref().map(|t| t.id());
        let sheet = self.sheet.as_ref().map(|t| t.id());
        let size = self.ui.show(ui, tex, tex_b, sheet);
        self.after_frame(&ctx, size);
        self.frames += 1;
        self.stats.frames = self.frames;
        self.stats.ours += started.elapsed();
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
