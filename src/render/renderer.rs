//! The renderer: follows a simulation world (blocks → face lists when they change, bones →
//! dirty chunks every frame) and draws it offscreen, read back as an RGBA image
//! ([`Renderer::frame`]) or left on the GPU for a caller on the same device to sample
//! ([`Renderer::submit_frame_between`], [`Renderer::picture_view`]).
//!
//! It only reads the world (and drains its own [`RenderDirty`] log): nothing drawn can change
//! what is simulated.

use super::assets::Models;
use super::assets::{RenderAssets, TEXTURE_EDGE};
use super::bones::{ChunkBox, GpuBones, RenderDirty, chunk_key};
use super::camera::{Camera, GizmoSize};
use super::mesh::{FaceCache, FaceQuad, Look, MAX_LAYER, ModelFace};
use super::model_split::{ModelGpuVertex, split_face};
use super::{Gpu, View};
use bevy_ecs::prelude::*;
use bytemuck::Zeroable;
use dentlab_components::bones::BoneStorage;
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::{BlockGrid, GridId, GridPlacement};
use glam::Vec3;
use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;

/// Colour format of the picture (sRGB-encoded bytes, as PNG stores them).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The format of [`Renderer::picture_view`]: the picture's sRGB-encoded bytes read as they
/// are, as egui reads its own textures (egui blends in gamma space and takes
/// `Rgba8Unorm` textures only): shown this way, the picture's pixels are its PNG's bytes.
pub const PICTURE_VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Background (linear RGB).
pub const BACKGROUND: wgpu::Color = wgpu::Color { r: 0.02, g: 0.025, b: 0.035, a: 1.0 };

/// What went up to the GPU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UploadStats {
    /// Bone bytes (16 a bone, whole chunks).
    pub bone_bytes: u64,
    /// Bone chunks.
    pub bone_chunks: u64,
    /// Face-list bytes (20 a quad).
    pub quad_bytes: u64,
}

impl std::ops::AddAssign for UploadStats {
    fn add_assign(&mut self, o: Self) {
        self.bone_bytes += o.bone_bytes;
        self.bone_chunks += o.bone_chunks;
        self.quad_bytes += o.quad_bytes;
    }
}

struct GridGpu {
    entity: Entity,
    id: GridId,
    /// The grid's [`BlockGrid::generation`] when its faces were last built.
    blocks_seen: u64,
    faces: FaceCache,
    quads: Option<wgpu::Buffer>,
    quad_count: u32,
    /// Quads drawn as 4-vertex strips; the rest (`plain_count..quad_count`) are split (fans).
    plain_count: u32,
    bones: GpuBones,
    /// Faces drawn by models: one instance per block face, grouped by what draws them.
    model_instances: Option<wgpu::Buffer>,
    /// An upper bound of the length of any bone offset uploaded (metres): how far a face
    /// may have moved from rest.
    offset_bound_m: f32,
    /// The groups: variant, face, instances.
    model_groups: Vec<ModelGroup>,
    /// The grid's placement as the shader's `Placement` (written when it changes).
    placement: wgpu::Buffer,
    /// The placement last written.
    placed: GridPlacement,
    bind_group: wgpu::BindGroup,
    /// Chunks uploaded at the last tick synced: the previous bones must catch up there at the
    /// next tick (they are the current ones everywhere else).
    last_dirty: BTreeSet<[i32; 3]>,
}

/// Which cut of which model's face: (model, block edge in cells, alignment, face, edge
/// marks).
type VariantKey = (u16, u8, [u8; 3], u8, [u16; 4]);

/// One face of a model cut for one size, alignment and set of edge marks, on the GPU.
struct VariantGpu {
    vertices: wgpu::Buffer,
    /// The triangle indices, then the edge indices.
    indices: wgpu::Buffer,
    triangles: Range<u32>,
    edges: Range<u32>,
}

/// Instances of one variant.
struct ModelGroup {
    variant: VariantKey,
    instances: Range<u32>,
    /// How far behind its faces (grid metres, along the face's axis) a block of the group
    /// reaches: the smallest block minimum for faces looking up the axis, the largest block
    /// maximum for faces looking down it. An eye beyond that (by more than the bones move)
    /// sees none of the group's triangles: the group is not drawn.
    reach_m: f32,
}

/// One block face drawn by a model, as the GPU reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ModelInstance {
    origin: [i32; 3],
    layer: u32,
}

struct Targets {
    size: (u32, u32),
    color: wgpu::Texture,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The picture's globals, as the shader's `Globals`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
    face_uv: [[f32; 4]; 12],
}

/// A grid's placement, as the shader's `Placement`: the world directions of the grid's x, y
/// and z axes (the columns of its rotation, entries ±1 or 0) and its translation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct PlacementUniform {
    axes: [[f32; 4]; 3],
    translation: [f32; 4],
}

impl PlacementUniform {
    fn of(p: &GridPlacement) -> Self {
        let m = p.rotation.matrix();
        Self {
            axes: m.map(|c| [c[0], c[1], c[2], 0.0]),
            translation: p.translation_m.extend(0.0).to_array(),
        }
    }
}

/// A gizmo line vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// Grid metres.
    pub position: [f32; 3],
    /// Linear RGBA.
    pub colour: [f32; 4],
}

/// Draws simulation worlds offscreen.
pub struct Renderer {
    gpu: Gpu,
    strip_pipeline: wgpu::RenderPipeline,
    face_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    model_pipeline: wgpu::RenderPipeline,
    model_edge_pipeline: wgpu::RenderPipeline,
    /// The block models (none: every block a cube).
    models: Option<Models>,
    /// How each block kind is drawn (index: `BlockKindId`).
    look_of_kind: Vec<Look>,
    /// Models cut per size and alignment, made when first drawn.
    variants: BTreeMap<VariantKey, VariantGpu>,
    globals: wgpu::Buffer,
    globals_bg: wgpu::BindGroup,
    grid_layout: wgpu::BindGroupLayout,
    face_uv: [[f32; 4]; 12],
    grids: Vec<GridGpu>,
    targets: Option<Targets>,
    /// Totals since creation.
    pub uploaded: UploadStats,
    /// What the last [`Self::sync`] uploaded.
    pub last_upload: UploadStats,
    /// Why the last [`Self::sync`] left a grid out (its bones would not fit a GPU buffer).
    refused: Option<String>,
    /// Whether grids keep the previous tick's bones too ([`Self::keep_previous_tick`]).
    keep_previous: bool,
    /// The simulation tick of the last [`Self::sync`].
    synced_tick: Option<u64>,
    /// Bumped whenever a sync changes what the GPU holds ([`Self::content_version`]).
    content_version: u64,
    /// Whether [`Self::frame`] draws the heatmap's legend into the picture
    /// ([`Self::draw_legend`]).
    legend: bool,
    /// The heatmap's fixed full scale, metres ([`Self::set_heat_scale`]); `None`: the largest
    /// offset.
    heat_fixed_m: Option<f32>,
    /// Offscreen targets made so far ([`Self::targets_made`]).
    targets_made: u64,
    /// Pictures drawn so far ([`Self::draws`]).
    draws: u64,
    /// Triangles in the last picture ([`Self::triangle_count`]).
    drawn_triangles: u64,
}

/// The distinct type names of a configuration's block definitions, in first-seen order, and
/// each definition's index into them.
pub fn type_layers(config: &SimulationConfiguration) -> (Vec<String>, Vec<u32>) {
    let mut names: Vec<String> = Vec::new();
    let mut layers = Vec::new();
    for d in &config.blocks {
        let i = names.iter().position(|n| *n == d.name).unwrap_or_else(|| {
            names.push(d.name.clone());
            names.len() - 1
        });
        layers.push((i as u32).min(MAX_LAYER));
    }
    (names, layers)
}

impl Renderer {
    /// A renderer for worlds of `config`'s block types, with `assets`.
    pub fn new(gpu: Gpu, config: &SimulationConfiguration, assets: &RenderAssets) -> Self {
        let (_, layer_of_kind) = type_layers(config);
        let look_of_kind: Vec<Look> = config
            .blocks
            .iter()
            .zip(&layer_of_kind)
            .map(|(d, &layer)| Look {
                layer,
                model: assets
                    .models
                    .as_ref()
                    .and_then(|m| m.set.model_of(&d.name, d.size))
                    .map(|m| m as u16),
            })
            .collect();
        let device = &gpu.device;
        let src = draw_shader_source();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("draw"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[
                uniform_entry(0, vf),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let grid_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("grid"),
            entries: &[
                uniform_entry(0, wgpu::ShaderStages::VERTEX),
                bones_entry(1),
                // The previous tick's bones (the current ones when not kept).
                bones_entry(2),
                // Where the grid sits in the world.
                uniform_entry(3, wgpu::ShaderStages::VERTEX),
            ],
        });
        let face_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("faces"),
            bind_group_layouts: &[Some(&globals_layout), Some(&grid_layout)],
            immediate_size: 0,
        });
        let line_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lines"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let target = [Some(wgpu::ColorTargetState {
            format: COLOR_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let quad_attrs = wgpu::vertex_attr_array![0 => Sint32x3, 1 => Uint32, 2 => Uint32];
        let faces = |label, topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&face_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_face"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<FaceQuad>() as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: &quad_attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_face"),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Plain quads as 4-vertex strips, split quads as 48-vertex triangle lists (fans).
        let strip_pipeline = faces("quads", wgpu::PrimitiveTopology::TriangleStrip);
        let face_pipeline = faces("fans", wgpu::PrimitiveTopology::TriangleList);
        let model_attrs = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Unorm8x4, 4 => Uint32
        ];
        let instance_attrs = wgpu::vertex_attr_array![5 => Sint32x3, 6 => Uint32];
        let model_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<ModelGpuVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &model_attrs,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<ModelInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attrs,
            }),
        ];
        let models = |label, topology, vs, fs, cull_mode| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&face_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &model_buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let model_pipeline = models(
            "models",
            wgpu::PrimitiveTopology::TriangleList,
            "vs_model",
            "fs_model",
            Some(wgpu::Face::Back),
        );
        let model_edge_pipeline = models(
            "model edges",
            wgpu::PrimitiveTopology::LineList,
            "vs_model_edge",
            "fs_model_edge",
            None,
        );
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let line_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("lines"),
            layout: Some(&line_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_line"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<LineVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &line_attrs,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::LineList,
                ..Default::default()
            },
            // Gizmos are drawn over the faces, whatever is in front.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_line"),
                compilation_options: Default::default(),
                targets: &target,
            }),
            multiview_mask: None,
            cache: None,
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (texture_view, sampler) = upload_textures(&gpu, assets);
        let globals_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &globals_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&texture_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        let mut face_uv = [[0.0; 4]; 12];
        for (f, corners) in assets.mesh.face_uv.iter().enumerate() {
            for (c, uv) in corners.iter().enumerate() {
                let i = f * 4 + c;
                face_uv[i / 2][(i % 2) * 2] = uv[0];
                face_uv[i / 2][(i % 2) * 2 + 1] = uv[1];
            }
        }
        Self {
            gpu,
            strip_pipeline,
            face_pipeline,
            line_pipeline,
            model_pipeline,
            model_edge_pipeline,
            models: assets.models.clone(),
            look_of_kind,
            variants: BTreeMap::new(),
            globals,
            globals_bg,
            grid_layout,
            face_uv,
            grids: Vec::new(),
            targets: None,
            uploaded: UploadStats::default(),
            last_upload: UploadStats::default(),
            refused: None,
            keep_previous: false,
            legend: true,
            heat_fixed_m: None,
            synced_tick: None,
            content_version: 0,
            targets_made: 0,
            draws: 0,
            drawn_triangles: 0,
        }
    }

    /// Whether [`Self::frame`] draws the heatmap's legend into the picture (on by default;
    /// the sandbox shows it in a panel instead, off the hull).
    pub fn draw_legend(&mut self, on: bool) {
        self.legend = on;
    }

    /// The heatmap's full scale in [`Self::frame`]: `Some(m)` colours `m` metres red whatever
    /// the offsets (pictures compare across ticks and runs); `None` (the default) the largest
    /// offset ([`heat_scale`]).
    pub fn set_heat_scale(&mut self, fixed_m: Option<f32>) {
        self.heat_fixed_m = fixed_m;
    }

    /// Whether to keep each grid's bones of the previous tick on the GPU too (a second bone
    /// buffer), so that [`Self::draw_between`] can draw between two ticks. Off by default:
    /// pictures of one tick need no second buffer. A change starts every grid over.
    pub fn keep_previous_tick(&mut self, on: bool) {
        if self.keep_previous != on {
            self.keep_previous = on;
            self.forget();
        }
    }

    /// The device.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Quads drawn per frame (all grids).
    pub fn quad_count(&self) -> u64 {
        self.grids.iter().map(|g| g.quad_count as u64).sum()
    }

    /// Triangles in the last picture (all grids): two a plain quad, sixteen a split one, and
    /// the triangles of each model face drawn (groups facing away from the eye are not).
    pub fn triangle_count(&self) -> u64 {
        self.drawn_triangles
    }

    /// Model faces drawn per frame (all grids).
    pub fn model_face_count(&self) -> u64 {
        self.grids
            .iter()
            .flat_map(|g| &g.model_groups)
            .map(|m| (m.instances.end - m.instances.start) as u64)
            .sum()
    }

    /// Of those, the split ones (drawn as 16-triangle fans).
    pub fn split_quad_count(&self) -> u64 {
        self.grids.iter().map(|g| (g.quad_count - g.plain_count) as u64).sum()
    }

    /// Drops every grid's GPU copy: the next [`Self::sync`] uploads everything again. For
    /// bone writes made outside the tick schedule (which [`RenderDirty`] does not see).
    pub fn forget(&mut self) {
        self.grids.clear();
        self.content_version += 1;
    }

    /// Brings the GPU copy up to date with `world`: face lists of grids whose blocks changed,
    /// bone chunks written since the last call (every chunk, without [`super::bones::attach`]).
    ///
    /// With [`Self::keep_previous_tick`], a sync at a later tick than the last first copies
    /// the chunks about to change (and those that changed at the last one) to the previous
    /// bones, so they hold the bones of the last tick synced: sync after every tick and they
    /// are the tick before. Blocks are not kept: a block added or removed at the last tick
    /// appears or disappears whole.
    pub fn sync(&mut self, world: &mut World) -> UploadStats {
        let mut stats = UploadStats::default();
        self.refused = None;
        let tick = world.get_resource::<dentlab_systems::prelude::SimulationTick>().map(|t| t.0);
        let advanced = tick.is_none() || tick != self.synced_tick;
        self.synced_tick = tick;
        let dirty = world.get_resource_mut::<RenderDirty>().map(|mut d| std::mem::take(&mut d.0));
        let mut grids: Vec<(GridId, Entity)> =
            world.query::<(Entity, &GridId)>().iter(world).map(|(e, id)| (*id, e)).collect();
        grids.sort();
        let held = self.grids.len();
        self.grids.retain(|g| grids.iter().any(|(_, e)| *e == g.entity));
        let mut changed = held != self.grids.len();
        for (id, entity) in grids {
            let (Some(grid), Some(bones)) =
                (world.get::<BlockGrid>(entity), world.get::<BoneStorage>(entity))
            else {
                continue;
            };
            let mut known = self.grids.iter().position(|g| g.entity == entity);
            // Blocks placed beyond the bones held: start the grid over with a bigger box.
            if let Some(i) = known
                && self.grids[i].blocks_seen != grid.generation()
                && !self.grids[i].bones.chunk_box.contains(&ChunkBox::of_grid(grid))
            {
                self.grids.remove(i);
                changed = true;
                known = None;
            }
            let i = match known {
                Some(i) => i,
                None => {
                    let chunk_box = ChunkBox::of_grid(grid);
                    // The bones are dense on the GPU: blocks far apart in one grid can ask for
                    // more than a buffer may hold. Leave the grid out and say why.
                    let bytes = chunk_box.bytes();
                    let limits = self.gpu.device.limits();
                    let limit = limits.max_buffer_size.min(limits.max_storage_buffer_binding_size);
                    if bytes > limit {
                        self.refused = Some(format!(
                            "grid {}: its blocks span {} × {} × {} bone chunks ({bytes} bytes \
                             of bones on the GPU), more than this device's {limit}-byte buffers; \
                             keep a grid's blocks within a few hundred metres",
                            id.0, chunk_box.dims.x, chunk_box.dims.y, chunk_box.dims.z
                        ));
                        continue;
                    }
                    let gb =
                        GpuBones::with_previous(&self.gpu.device, chunk_box, self.keep_previous);
                    let placement = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("grid placement"),
                        size: std::mem::size_of::<PlacementUniform>() as u64,
                        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    let placed = placed_at(world, entity);
                    self.gpu.queue.write_buffer(
                        &placement,
                        0,
                        bytemuck::bytes_of(&PlacementUniform::of(&placed)),
                    );
                    let bind_group =
                        self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some("grid"),
                            layout: &self.grid_layout,
                            entries: &[
                                wgpu::BindGroupEntry {
                                    binding: 0,
                                    resource: gb.info.as_entire_binding(),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 1,
                                    resource: gb.buffer.as_entire_binding(),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 2,
                                    resource: gb.previous_or_current().as_entire_binding(),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 3,
                                    resource: placement.as_entire_binding(),
                                },
                            ],
                        });
                    let all = gb.all_chunks();
                    stats.bone_bytes += gb.upload(&self.gpu.queue, bones, &all);
                    stats.bone_chunks += all.len() as u64;
                    // A grid new to the renderer has no previous tick: it is this one.
                    gb.keep_previous(&self.gpu.device, &self.gpu.queue, &all);
                    self.grids.push(GridGpu {
                        entity,
                        id,
                        blocks_seen: u64::MAX,
                        faces: FaceCache::default(),
                        model_instances: None,
                        offset_bound_m: offset_bound(bones, &all),
                        model_groups: Vec::new(),
                        quads: None,
                        quad_count: 0,
                        plain_count: 0,
                        bones: gb,
                        placement,
                        placed,
                        bind_group,
                        last_dirty: BTreeSet::new(),
                    });
                    self.grids.sort_by_key(|g| g.id);
                    self.grids.iter().position(|g| g.entity == entity).expect("just added")
                }
            };
            let placed = placed_at(world, entity);
            let g = &mut self.grids[i];
            if g.placed != placed {
                g.placed = placed;
                let u = PlacementUniform::of(&placed);
                self.gpu.queue.write_buffer(&g.placement, 0, bytemuck::bytes_of(&u));
                changed = true;
            }
            if g.blocks_seen != grid.generation() {
                let looks = &self.look_of_kind;
                g.faces.update_looks(grid, |b| {
                    looks.get(b.kind.0 as usize).copied().unwrap_or_default()
                });
                if let Some(models) = &self.models {
                    let faces = g.faces.model_faces();
                    stats.quad_bytes += upload_model_faces(
                        &self.gpu,
                        models,
                        &mut self.variants,
                        &faces,
                        &mut g.model_instances,
                        &mut g.model_groups,
                    );
                }
                let quads = g.faces.quads();
                g.quad_count = quads.len() as u32;
                g.plain_count = quads.iter().filter(|q| !q.is_split()).count() as u32;
                g.blocks_seen = grid.generation();
                let bytes: &[u8] = bytemuck::cast_slice(&quads);
                let need = bytes.len().max(16) as u64;
                if g.quads.as_ref().is_none_or(|b| b.size() < need) {
                    g.quads = Some(self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("quads"),
                        size: need,
                        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }));
                }
                if !bytes.is_empty() {
                    self.gpu.queue.write_buffer(g.quads.as_ref().expect("made above"), 0, bytes);
                }
                stats.quad_bytes += bytes.len() as u64;
            }
            if known.is_some() {
                let chunks: BTreeSet<[i32; 3]> = match &dirty {
                    Some(d) => d
                        .iter()
                        .filter(|(e, _, _)| *e == entity)
                        .flat_map(|(_, lo, hi)| g.bones.chunk_box.chunks_meeting(*lo, *hi))
                        .map(chunk_key)
                        .collect(),
                    None => g.bones.all_chunks(),
                };
                if g.bones.previous.is_some() {
                    if advanced {
                        // The previous bones catch up with the current ones (the last tick)
                        // where they differ or are about to.
                        let keep: BTreeSet<[i32; 3]> =
                            g.last_dirty.union(&chunks).copied().collect();
                        changed |=
                            g.bones.keep_previous(&self.gpu.device, &self.gpu.queue, &keep) > 0;
                        g.last_dirty = chunks.clone();
                    } else {
                        g.last_dirty.extend(chunks.iter().copied());
                    }
                }
                stats.bone_chunks += chunks.len() as u64;
                stats.bone_bytes += g.bones.upload(&self.gpu.queue, bones, &chunks);
                g.offset_bound_m = g.offset_bound_m.max(offset_bound(bones, &chunks));
            }
        }
        if changed || stats != UploadStats::default() {
            self.content_version += 1;
        }
        self.uploaded += stats;
        self.last_upload = stats;
        stats
    }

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
            for (pipeline, split) in [(&self.strip_pipeline, false), (&self.face_pipeline, true)] {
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
                [(&self.model_pipeline, false), (&self.model_edge_pipeline, true)]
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
                pass.set_pipeline(&self.line_pipeline);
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

    /// A number that changes whenever a [`Self::sync`] changes what is drawn (bones, previous
    /// bones, faces, grids): the same number, camera, view, size and alpha give the same
    /// picture, so a caller can skip drawing it again.
    pub fn content_version(&self) -> u64 {
        self.content_version
    }

    /// Whether the previous tick's bones differ from the last tick's anywhere, i.e. whether
    /// alpha changes the picture (with [`Self::keep_previous_tick`]; never without).
    pub fn between_ticks_differ(&self) -> bool {
        self.grids.iter().any(|g| g.bones.previous.is_some() && !g.last_dirty.is_empty())
    }

    /// Why the last [`Self::sync`] left a grid out, if it did: its bones would not fit one GPU
    /// buffer (blocks very far apart in one grid). The grid is not drawn.
    pub fn refused(&self) -> Option<&str> {
        self.refused.as_deref()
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
            super::legend::draw_heat_legend(&mut img, scale);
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

/// The face shader: the lattice functions of `bones.wgsl`, their twins reading the previous
/// tick's bones (the same text with `bones` read as `previous`, so the two sample bit for bit
/// alike), and `draw.wgsl`.
pub fn draw_shader_source() -> String {
    let lattice = include_str!("shaders/bones.wgsl");
    let from = lattice.find("fn bone_at(").expect("bones.wgsl defines bone_at");
    let to = lattice.find("// Per-vertex colour").expect("bones.wgsl: sample_cause_colour");
    let twin = lattice[from..to]
        .replace("bones[", "previous[")
        .replace("bone_at(", "previous_at(")
        .replace("fn sample_offset(", "fn sample_previous_offset(");
    format!(
        "{lattice}\n// Generated: the functions above reading the previous tick's bones.\n{twin}\n{}",
        include_str!("shaders/draw.wgsl")
    )
}

/// The heatmap's full scale for a largest offset: that offset, at least 1 cm.
pub fn heat_scale(largest_m: f32) -> f32 {
    largest_m.max(0.01)
}

/// The largest bone offset of any grid of `world`, metres.
pub fn largest_offset(world: &mut World) -> f32 {
    let mut q = world.query::<&BoneStorage>();
    q.iter(world).flat_map(|b| b.iter_nonzero().map(|(_, v)| v.length())).fold(0.0, f32::max)
}

/// The half-length of a bone's cross in the gizmos view: 6 cm (a bone spacing is 1 m) as it
/// projects, kept between 3 and 10 px so the crosses read zoomed out and do not crowd zoomed
/// in.
pub const GIZMO_CROSS: GizmoSize = GizmoSize { world_m: 0.06, min_px: 3.0, max_px: 10.0 };

/// The length of an offset arrow's head: 8 cm as it projects, between 4 and 12 px (and never
/// more than 30 % of the arrow).
pub const GIZMO_HEAD: GizmoSize = GizmoSize { world_m: 0.08, min_px: 4.0, max_px: 12.0 };

/// Gizmo lines as `camera` sees them in a picture `height_px` tall: a cross at every bone that
/// belongs to a block, and an arrow from rest to the offset position of every bone off rest.
/// Crosses and heads are sized by [`GIZMO_CROSS`] and [`GIZMO_HEAD`] at each bone's depth, so
/// they keep a readable size on screen whatever the zoom.
pub fn gizmo_lines(world: &mut World, camera: &Camera, height_px: f32) -> Vec<LineVertex> {
    let mut out = Vec::new();
    let mut q = world.query::<(&GridId, &BlockGrid, &BoneStorage, Option<&GridPlacement>)>();
    let mut grids: Vec<_> = q.iter(world).collect();
    grids.sort_by_key(|(id, _, _, _)| **id);
    let point = [0.02, 0.12, 0.45, 1.0];
    for (_, grid, bones, placed) in grids {
        // Drawn where the grid sits: rest positions and offsets turned into world metres.
        let placed = placed.copied().unwrap_or_default();
        for (b, v) in bones.iter_stored() {
            if grid.bone_owners(b) == 0 {
                continue;
            }
            let p = placed.to_world(dentlab_components::bones::bone_rest_position_m(b));
            let v = placed.direction_to_world(v);
            let r = GIZMO_CROSS.metres_at(camera, p, height_px);
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                out.push(LineVertex { position: (p - axis * r).to_array(), colour: point });
                out.push(LineVertex { position: (p + axis * r).to_array(), colour: point });
            }
            if v != Vec3::ZERO {
                let tip = p + v;
                out.push(LineVertex { position: p.to_array(), colour: [1.0, 0.85, 0.1, 1.0] });
                out.push(LineVertex { position: tip.to_array(), colour: [1.0, 0.15, 0.05, 1.0] });
                // A head: two short strokes back from the tip.
                let d = v.normalize();
                let side = if d.cross(Vec3::Z).length_squared() > 1e-4 {
                    d.cross(Vec3::Z).normalize()
                } else {
                    Vec3::X
                };
                let head = GIZMO_HEAD.metres_at(camera, tip, height_px);
                let back = tip - d * (v.length() * 0.3).min(head);
                for s in [side, -side] {
                    out.push(LineVertex {
                        position: tip.to_array(),
                        colour: [1.0, 0.15, 0.05, 1.0],
                    });
                    out.push(LineVertex {
                        position: (back + s * head * 0.5).to_array(),
                        colour: [1.0, 0.15, 0.05, 1.0],
                    });
                }
            }
        }
    }
    out
}

/// The bounding box of every grid's blocks, in world metres (each grid's box turned and moved
/// by its placement; `None` when there are none).
pub fn world_bounds_m(world: &mut World) -> Option<(Vec3, Vec3)> {
    let mut q = world.query::<(&BlockGrid, Option<&GridPlacement>)>();
    let mut acc: Option<(Vec3, Vec3)> = None;
    let cell = dentlab_components::CELL_SIZE_M;
    for (g, p) in q.iter(world) {
        if let Some((lo, hi)) = super::mesh::grid_cell_bounds(g) {
            let (lo, hi) = (lo.as_vec3() * cell, hi.as_vec3() * cell);
            let (lo, hi) = match p {
                Some(p) => crate::world::placed_box(p, lo, hi),
                None => (lo, hi),
            };
            acc = Some(acc.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    acc
}

/// The placement of grid entity `e` (the identity without one).
fn placed_at(world: &World, e: Entity) -> GridPlacement {
    world.get::<GridPlacement>(e).copied().unwrap_or_default()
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

/// Uploads the texture layers with a box-filtered mip chain; a linear, repeating sampler.
fn upload_textures(gpu: &Gpu, assets: &RenderAssets) -> (wgpu::TextureView, wgpu::Sampler) {
    let layers = assets.textures.names.len().max(1) as u32;
    let mips = TEXTURE_EDGE.ilog2() + 1;
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("armour"),
        size: wgpu::Extent3d {
            width: TEXTURE_EDGE,
            height: TEXTURE_EDGE,
            depth_or_array_layers: layers,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let layer_bytes = (TEXTURE_EDGE * TEXTURE_EDGE * 4) as usize;
    for layer in 0..layers {
        let start = layer as usize * layer_bytes;
        let mut level: Vec<u8> = match assets.textures.rgba.get(start..start + layer_bytes) {
            Some(px) => px.to_vec(),
            None => vec![200; layer_bytes],
        };
        let mut edge = TEXTURE_EDGE;
        for mip in 0..mips {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: mip,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                    aspect: wgpu::TextureAspect::All,
                },
                &level,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(edge * 4),
                    rows_per_image: Some(edge),
                },
                wgpu::Extent3d { width: edge, height: edge, depth_or_array_layers: 1 },
            );
            if edge > 1 {
                level = halve(&level, edge as usize);
                edge /= 2;
            }
        }
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("armour"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    });
    (view, sampler)
}

/// Uploads a grid's model faces as instances grouped by variant and face (`faces` sorted as
/// [`ModelFace`] orders), cutting and uploading the variants not made yet; returns the
/// instance bytes written.
fn upload_model_faces(
    gpu: &Gpu,
    models: &Models,
    variants: &mut BTreeMap<VariantKey, VariantGpu>,
    faces: &[ModelFace],
    buffer: &mut Option<wgpu::Buffer>,
    groups: &mut Vec<ModelGroup>,
) -> u64 {
    groups.clear();
    let mut instances = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let variant = (f.model, f.cells, f.align, f.face, f.marks);
        let start = i as u32;
        let axis = (f.face / 2) as usize;
        let cell = dentlab_components::block::CELL_SIZE_M;
        let reach_m = if f.face % 2 == 1 {
            f.origin[axis] as f32 * cell
        } else {
            (f.origin[axis] + f.cells as i32) as f32 * cell
        };
        match groups.last_mut() {
            Some(g) if g.variant == variant => {
                g.instances.end = start + 1;
                g.reach_m =
                    if f.face % 2 == 1 { g.reach_m.min(reach_m) } else { g.reach_m.max(reach_m) };
            }
            _ => groups.push(ModelGroup { variant, instances: start..start + 1, reach_m }),
        }
        instances.push(ModelInstance { origin: f.origin, layer: f.layer });
        variants.entry(variant).or_insert_with(|| {
            let m = f.model as usize;
            let face = f.face as usize;
            let model = &models.set.models[m];
            let split = split_face(model, f.cells as i32, f.align, face, f.marks, |t| {
                models.layer_of(m, t)
            });
            variant_gpu(gpu, &split, face)
        });
    }
    let bytes: &[u8] = bytemuck::cast_slice(&instances);
    let need = bytes.len().max(16) as u64;
    if buffer.as_ref().is_none_or(|b| b.size() < need) {
        *buffer = Some(gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("model instances"),
            size: need,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }));
    }
    if !bytes.is_empty() {
        gpu.queue.write_buffer(buffer.as_ref().expect("made above"), 0, bytes);
    }
    bytes.len() as u64
}

/// An upper bound of the offset lengths of the bones in `chunks` (keys as
/// [`chunk_key`]): the length of the largest magnitude of each component.
fn offset_bound(bones: &BoneStorage, chunks: &BTreeSet<[i32; 3]>) -> f32 {
    let mut most = Vec3::ZERO;
    for k in chunks {
        if let Some(planes) = bones.chunk_planes(glam::IVec3::new(k[2], k[1], k[0])) {
            for (axis, plane) in planes.iter().enumerate() {
                most[axis] = plane.iter().fold(most[axis], |m, x| m.max(x.abs()));
            }
        }
    }
    most.length()
}

/// The buffers of face `face` of a split model.
fn variant_gpu(gpu: &Gpu, split: &super::model_split::SplitModel, face: usize) -> VariantGpu {
    use wgpu::util::DeviceExt;
    let f = &split.faces[face];
    let vertices = &split.vertices[f.vertices.start as usize..f.vertices.end as usize];
    // Indices count from the face's first vertex.
    let mut indices: Vec<u32> = f.indices.iter().map(|i| i - f.vertices.start).collect();
    let triangles = 0..indices.len() as u32;
    indices.extend(f.edges.iter().map(|i| i - f.vertices.start));
    let edges = triangles.end..indices.len() as u32;
    if indices.is_empty() {
        indices.push(0);
    }
    let zero = [ModelGpuVertex::zeroed()];
    let vertices = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("model vertices"),
        contents: bytemuck::cast_slice(if vertices.is_empty() { &zero } else { vertices }),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let indices = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("model indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    VariantGpu { vertices, indices, triangles, edges }
}

/// A 2×2 box filter of a square RGBA8 image of edge `edge`.
fn halve(px: &[u8], edge: usize) -> Vec<u8> {
    let h = edge / 2;
    let mut out = vec![0u8; h * h * 4];
    for y in 0..h {
        for x in 0..h {
            for c in 0..4 {
                let at = |xx: usize, yy: usize| px[(yy * edge + xx) * 4 + c] as u32;
                let s = at(2 * x, 2 * y)
                    + at(2 * x + 1, 2 * y)
                    + at(2 * x, 2 * y + 1)
                    + at(2 * x + 1, 2 * y + 1);
                out[(y * h + x) * 4 + c] = ((s + 2) / 4) as u8;
            }
        }
    }
    out
}

/// A uniform buffer for the `visibility` stages, at `binding`.
fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A read-only storage buffer of bones for the vertex stage, at `binding`.
fn bones_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
