//! The sandbox window's frame without a window: one wgpu device, an egui context running
//! [`SandboxApp::frame`] (the app's own code, as eframe calls it), and egui's wgpu renderer
//! painting the tessellated frame into an offscreen target, as eframe paints the window.
//! `benches/frame.rs` times it and the tests compare the two viewport paths with it.
//!
//! A frame here is what eframe does for one: input in, [`egui::Context::run_ui`] over
//! [`SandboxApp::frame`], tessellation, egui's textures and buffers uploaded, its render pass
//! encoded and submitted. No present (there is no surface) and no wait for the GPU unless
//! asked ([`HeadlessWindow::wait`]).

use super::app::SandboxApp;
use crate::render::gpu::device_descriptor;
use crate::render::{Gpu, GpuError};
use eframe::egui_wgpu;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The format the window is painted in: what eframe picks on lavapipe and most surfaces
/// (egui prefers a non-sRGB target and blends in gamma space).
pub const WINDOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Where the time of one frame went.
#[derive(Clone, Debug, Default)]
pub struct FrameTime {
    /// Input to [`egui::Context::run_ui`] returning: the app's logic, panels and viewport
    /// (on the read-back path this includes waiting for its picture and reading it back).
    pub app: Duration,
    /// Tessellation, egui's texture and buffer uploads, its render pass, the submit.
    pub paint: Duration,
    /// The egui textures uploaded (whole or in part) for the frame: fonts at first, and on
    /// the read-back path every viewport picture.
    pub textures_uploaded: Vec<egui::TextureId>,
}

impl FrameTime {
    /// Input to the submitted frame.
    pub fn total(&self) -> Duration {
        self.app + self.paint
    }
}

/// A window without a window.
pub struct HeadlessWindow {
    /// The device, queue and egui renderer, as eframe hands them to the app.
    pub state: egui_wgpu::RenderState,
    /// The egui context.
    pub ctx: egui::Context,
    size: (u32, u32),
    target: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
    time: f64,
    /// Seconds of egui's clock between frames (1/60 by default).
    pub frame_dt: f64,
}

impl HeadlessWindow {
    /// A `width` × `height` window (points = pixels) on the first adapter wgpu finds, with the
    /// device the sandbox window asks eframe for.
    pub fn new(size: (u32, u32)) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        let instance = wgpu::Instance::new(desc.with_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&device_descriptor(&adapter)))
                .map_err(|e| GpuError::Device(e.to_string()))?;
        let renderer = egui_wgpu::Renderer::new(
            &device,
            WINDOW_FORMAT,
            egui_wgpu::RendererOptions { msaa_samples: 1, ..Default::default() },
        );
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("window"),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: WINDOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let padded_row = (size.0 * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("window read-back"),
            size: padded_row as u64 * size.1 as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let state = egui_wgpu::RenderState {
            available_adapters: vec![adapter.clone()],
            adapter,
            instance,
            device,
            queue,
            target_format: WINDOW_FORMAT,
            renderer: Arc::new(egui::mutex::RwLock::new(renderer)),
        };
        let ctx = egui::Context::default();
        Ok(Self { state, ctx, size, target, readback, padded_row, time: 0.0, frame_dt: 1.0 / 60.0 })
    }

    /// The window's device as the renderer takes it.
    pub fn gpu(&self) -> Gpu {
        Gpu::shared(&self.state.device, &self.state.queue, self.state.adapter.get_info())
            .expect("a device made with the renderer's descriptor")
    }

    /// One frame of `app` with `events` as its input: `direct` hands the app the render state
    /// (the direct viewport path), else none (read-back). Returns when the frame is
    /// submitted, not drawn. [`Self::run`] then [`Self::paint`], timed.
    pub fn frame(
        &mut self,
        app: &mut SandboxApp,
        events: Vec<egui::Event>,
        direct: bool,
    ) -> FrameTime {
        let start = Instant::now();
        let out = self.run(app, events, direct);
        let app_done = Instant::now();
        let textures_uploaded = self.paint(out);
        let done = Instant::now();
        FrameTime { app: app_done - start, paint: done - app_done, textures_uploaded }
    }

    /// The app's part of a frame: egui's `run_ui` over [`SandboxApp::frame`] with `events`.
    pub fn run(
        &mut self,
        app: &mut SandboxApp,
        events: Vec<egui::Event>,
        direct: bool,
    ) -> egui::FullOutput {
        let (w, h) = self.size;
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(w as f32, h as f32),
            )),
            time: Some(self.time),
            predicted_dt: self.frame_dt as f32,
            focused: true,
            events,
            ..Default::default()
        };
        self.time += self.frame_dt;
        let rs = direct.then_some(&self.state);
        self.ctx.run_ui(raw, |ui| app.frame(ui, rs))
    }

    /// eframe's part of a frame: `out` tessellated, egui's textures and buffers uploaded,
    /// its render pass encoded and submitted. Returns the textures uploaded.
    pub fn paint(&mut self, mut out: egui::FullOutput) -> Vec<egui::TextureId> {
        let (w, h) = self.size;
        let prims = self.ctx.tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: out.pixels_per_point,
        };
        let textures_uploaded = out.textures_delta.set.keys().copied().collect();
        let (device, queue) = (&self.state.device, &self.state.queue);
        let mut enc = device.create_command_encoder(&Default::default());
        let user = {
            let mut r = self.state.renderer.write();
            // One upload per texture, in any order (egui's map; nothing simulated reads it).
            for (id, deltas) in out.textures_delta.set.drain() {
                for delta in deltas {
                    r.update_texture(device, queue, id, &delta);
                }
            }
            r.update_buffers(device, queue, &mut enc, &prims, &screen)
        };
        {
            let view = self.target.create_view(&Default::default());
            let pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.state.renderer.read().render(&mut pass.forget_lifetime(), &prims, &screen);
        }
        queue.submit(user.into_iter().chain([enc.finish()]));
        let mut r = self.state.renderer.write();
        for id in out.textures_delta.free.drain() {
            r.free_texture(&id);
        }
        textures_uploaded
    }

    /// Waits until the device has done everything submitted (the window's frames and the
    /// viewport's pictures on it).
    pub fn wait(&self) {
        let _ =
            self.state.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: None });
    }

    /// The last frame painted, as the window would show it.
    pub fn read_back(&self) -> image::RgbaImage {
        crate::render::renderer::read_texture(
            &self.gpu(),
            &self.target,
            &self.readback,
            self.padded_row,
            self.size,
        )
    }
}
