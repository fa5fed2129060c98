//! Drawing: the offscreen targets, the picture's globals, the draw pass over every grid's
//! faces, models and gizmo lines, and reading the picture back.

use super::gizmos::{LineVertex, gizmo_lines};
use super::scene::{heat_scale, largest_offset};
use super::{BACKGROUND, COLOR_FORMAT, PICTURE_VIEW_FORMAT, Renderer};
use crate::render::camera::Camera;
use crate::render::{Gpu, View};
use bevy_ecs::prelude::*;
use glam::Vec3;

/// Format of the depth target.
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The offscreen picture, its depth, and the buffer it is read back through.
pub(super) struct Targets {
    size: (u32, u32),
    color: wgpu::Texture,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The picture's globals, as the shader's `Globals`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
    face_uv: [[f32; 4]; 12],
}

impl Renderer {
    fn targets(&mut self, size: (u32, u32)) -> &Targets {
        if self.targets.as_ref().is_none_or(|t| t.size != size) {
            let device = &self.gpu.device;
            let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
            let color = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("picture"),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: COLOR_FORMAT,
                // Also sampled: the sandbox window draws it as an egui texture, through a
                // view of the same bytes without the sRGB decode ([`Self::picture_view`]).
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[PICTURE_VIEW_FORMAT],
            });
            let depth = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("depth"),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            let padded_row = (size.0 * 4).div_ceil(256) * 256;
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: padded_row as u64 * size.1 as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.targets = Some(Targets { size, color, depth, readback, padded_row });
            self.targets_made += 1;
        }
        self.targets.as_ref().expect("made above")
    }

    /// Draws the grids as last synced, plus `lines`, into the offscreen target of `size` and
    /// waits for the GPU. `heat_full_scale_m` is the heatmap's red.
    pub fn draw(
        &mut self,
        camera: &Camera,
        view: View,
        size: (u32, u32),
        heat_full_scale_m: f32,
        lines: &[LineVertex],
    ) {
        self.draw_between(camera, view, size, heat_full_scale_m, lines, 1.0);
    }

    /// [`Self::draw`] with every bone at `mix(previous, last, alpha)`: `alpha` 1 (or more) is
    /// the last tick synced, exactly as [`Self::draw`]; 0 (or less) the tick before, exactly
    /// as it was drawn then (with [`Self::keep_previous_tick`]; without, the last tick).
    /// Blocks, gizmo lines, causes and the heatmap's scale are the last tick's.
    pub fn draw_between(
        &mut self,
        camera: &Camera,
        view: View,
        size: (u32, u32),
        heat_full_scale_m: f32,
        lines: &[LineVertex],
        alpha: f32,
    ) {
        self.submit_between(camera, view, size, heat_full_scale_m, lines, alpha);
        self.gpu.wait();
    }

    /// [`Self::draw_between`] without waiting for the GPU: the picture is submitted to the
    /// queue, and whatever is submitted after it on the same queue (egui's frame, a
    /// read-back) sees it drawn.
    pub fn submit_between(
        &mut self,
        camera: &Camera,
        view: View,
        size: (u32, u32),
        heat_full_scale_m: f32,
        lines: &[LineVertex],
        alpha: f32,
    ) {
        self.draws += 1;
        // The shader reads how far back to go: 0 is the last tick, as the uniform always was.
        let back = if alpha.is_nan() { 0.0 } else { 1.0 - alpha.clamp(0.0, 1.0) };
        let aspect = size.0 as f32 / size.1.max(1) as f32;
        let vp = camera.view_proj(aspect);
        let light = Vec3::new(0.35, -0.55, 0.76).normalize();
        let g = Globals {
            view_proj: vp.to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
            light_dir: light.extend(0.0).to_array(),
            params: [view.code() as f32, heat_full_scale_m, back, 0.0],
            face_uv: self.face_uv,
        };
        self.gpu.queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&g));
        let line_buf = (!lines.is_empty()).then(|| {
            let b = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("lines"),
                size: std::mem::size_of_val(lines) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.gpu.queue.write_buffer(&b, 0, bytemuck::cast_slice(lines));
            b
        });
        self.targets(size);
        let t = self.targets.as_ref().expect("made above");
        let color_view = t.color.create_view(&Default::default());
        let depth_view = t.depth.create_view(&Default::default());
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("picture"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(BACKGROUND),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.globals_bg, &[]);
            let mut triangles = 2 * self.quad_count() + 14 * self.split_quad_count();
            for (pipeline, split) in [(&self.pipelines.strip, false), (&self.pipelines.fan, true)] {
                pass.set_pipeline(pipeline);
                for g in &self.grids {
                    let Some(q) = &g.quads else { continue };
                    let (range, vertices) = if split {
                        (g.plain_count..g.quad_count, 0..48)
                    } else {
                        (0..g.plain_count, 0..4)
                    };
                    if range.is_empty() {
                        continue;
                    }
                    pass.set_bind_group(1, &g.bind_group, &[]);
                    pass.set_vertex_buffer(0, q.slice(..));
                    pass.draw(vertices, range);
                }
            }
            let wireframe = view == View::Wireframe;
            for (pipeline, edges) in
                [(&self.pipelines.model, false), (&self.pipelines.model_edge, true)]
            {
                if edges && !wireframe {
                    continue;
                }
                pass.set_pipeline(pipeline);
                for g in &self.grids {
                    let Some(inst) = &g.model_instances else { continue };
                    if g.model_groups.is_empty() {
                        continue;
                    }
                    pass.set_bind_group(1, &g.bind_group, &[]);
                    pass.set_vertex_buffer(1, inst.slice(..));
                    // The eye in the grid's metres.
                    let m = g.placed.rotation.matrix();
                    let rel = camera.eye - g.placed.translation_m;
                    let eye = Vec3::from_array(m.map(|c| Vec3::from_array(c).dot(rel)));
                    let margin = 2.0 * g.offset_bound_m + 0.01;
                    for group in &g.model_groups {
                        let face = group.variant.3;
                        let along = eye[(face / 2) as usize];
                        let behind = if face % 2 == 1 {
                            along < group.reach_m - margin
                        } else {
                            along > group.reach_m + margin
                        };
                        if behind {
                            continue;
                        }
                        let Some(v) = self.variants.get(&group.variant) else { continue };
                        let range = if edges { v.edges.clone() } else { v.triangles.clone() };
                        if range.is_empty() {
                            continue;
                        }
                        pass.set_vertex_buffer(0, v.vertices.slice(..));
                        pass.set_index_buffer(v.indices.slice(..), wgpu::IndexFormat::Uint32);
                        if !edges {
                            triangles += (range.len() / 3 * group.instances.len()) as u64;
                        }
                        pass.draw_indexed(range, 0, group.instances.clone());
                    }
                }
            }
            self.drawn_triangles = triangles;
            if let Some(b) = &line_buf {
                pass.set_pipeline(&self.pipelines.line);
                pass.set_bind_group(0, &self.globals_bg, &[]);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..lines.len() as u32, 0..1);
            }
        }
        self.gpu.queue.submit([enc.finish()]);
    }

    /// The last drawn picture as a texture view in [`PICTURE_VIEW_FORMAT`] (its sRGB bytes
    /// undecoded), for a caller on the same device to sample (the sandbox shows it as an
    /// egui texture); `None` before the first draw. The texture is made again when the size
    /// changes ([`Self::targets_made`]): a view of an older one shows an older picture.
    pub fn picture_view(&self) -> Option<wgpu::TextureView> {
        self.targets.as_ref().map(|t| {
            t.color.create_view(&wgpu::TextureViewDescriptor {
                label: Some("picture (undecoded)"),
                format: Some(PICTURE_VIEW_FORMAT),
                ..Default::default()
            })
        })
    }

    /// How many offscreen targets were made so far: a new number means a new texture behind
    /// [`Self::picture_view`].
    pub fn targets_made(&self) -> u64 {
        self.targets_made
    }

    /// Pictures drawn so far (every [`Self::draw`], [`Self::submit_between`], frame).
    pub fn draws(&self) -> u64 {
        self.draws
    }

    /// Reads the last drawn picture back.
    pub fn read_back(&mut self) -> image::RgbaImage {
        let t = self.targets.as_ref().expect("draw before read_back");
        read_texture(&self.gpu, &t.color, &t.readback, t.padded_row, t.size)
    }

    /// Syncs with `world`, draws it in `view` and reads the picture back (the heatmap gets
    /// its legend).
    pub fn frame(
        &mut self,
        world: &mut World,
        camera: &Camera,
        view: View,
        size: (u32, u32),
    ) -> image::RgbaImage {
        self.frame_between(world, camera, view, size, 1.0)
    }

    /// [`Self::frame`] drawn at `alpha` between the previous tick synced and this one (see
    /// [`Self::draw_between`]).
    pub fn frame_between(
        &mut self,
        world: &mut World,
        camera: &Camera,
        view: View,
        size: (u32, u32),
        alpha: f32,
    ) -> image::RgbaImage {
        let scale = self.submit_frame_between(world, camera, view, size, alpha);
        let mut img = self.read_back();
        if view == View::Heatmap && self.legend {
            crate::render::legend::draw_heat_legend(&mut img, scale);
        }
        img
    }

    /// [`Self::frame_between`] left on the GPU: synced, drawn and submitted, neither waited
    /// for nor read back (so no legend: that is drawn on a read-back image). The picture is
    /// then [`Self::picture_view`]'s, and [`Self::read_back`] reads it when a copy is wanted.
    /// Returns the heatmap's full scale, metres.
    pub fn submit_frame_between(
        &mut self,
        world: &mut World,
        camera: &Camera,
        view: View,
        size: (u32, u32),
        alpha: f32,
    ) -> f32 {
        self.sync(world);
        let scale = match self.heat_fixed_m {
            Some(m) => m,
            None => heat_scale(if view == View::Heatmap { largest_offset(world) } else { 0.0 }),
        };
        let lines = if view == View::Gizmos {
            gizmo_lines(world, camera, size.1 as f32)
        } else {
            Vec::new()
        };
        self.submit_between(camera, view, size, scale, &lines, alpha);
        scale
    }
}

/// Copies `texture` (RGBA8, `size` pixels) into `readback` (rows `padded_row` bytes apart, as
/// wgpu's copy alignment asks) and reads it back as an image.
pub fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    readback: &wgpu::Buffer,
    padded_row: u32,
    (w, h): (u32, u32),
) -> image::RgbaImage {
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    gpu.queue.submit([enc.finish()]);
    let data = map_read(gpu, readback);
    let mut pixels = Vec::with_capacity((w * h * 4) as usize);
    for row in data.chunks_exact(padded_row as usize) {
        pixels.extend_from_slice(&row[..(w * 4) as usize]);
    }
    image::RgbaImage::from_raw(w, h, pixels).expect("size matches")
}

/// Maps `buffer` for reading, waits, copies it out and unmaps it.
pub fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Vec<u8> {
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.wait();
    rx.recv().expect("map callback").expect("map buffer");
    let data = slice.get_mapped_range().expect("mapped range").to_vec();
    buffer.unmap();
    data
}
