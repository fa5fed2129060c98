//! The renderer: follows a simulation world (blocks → face lists when they change, bones →
//! dirty chunks every frame) and draws it offscreen, read back as an RGBA image
//! ([`Renderer::frame`]) or left on the GPU for a caller on the same device to sample
//! ([`Renderer::submit_frame_between`], [`Renderer::picture_view`]).
//!
//! It only reads the world (and takes the boxes out of the app's own
//! [`crate::render::bones::RenderDirty`] log): nothing drawn can change what is simulated.
//!
//! One file per part:
//! - `mod.rs`: the [`Renderer`], made with its pipelines and textures; its settings and
//!   counts;
//! - `pipelines.rs`: the render pipelines, their bind group layouts, the face shader's text;
//! - `textures.rs`: the armour's texture layers and face UVs on the GPU;
//! - `sync.rs`: following a world ([`Renderer::sync`]: face lists, bone chunks, placements,
//!   the previous tick);
//! - `models.rs`: faces drawn by block models (variants and instances);
//! - `frame.rs`: targets, the draw pass, submitting and reading pictures back;
//! - `gizmos.rs`: the gizmos view's lines;
//! - `scene.rs`: the world's bounds and largest offset.

mod frame;
mod gizmos;
mod models;
mod pipelines;
mod scene;
mod sync;
mod textures;

pub use frame::{map_read, read_texture};
pub use gizmos::{GIZMO_CROSS, GIZMO_HEAD, LineVertex, gizmo_lines};
pub use pipelines::draw_shader_source;
pub use scene::{heat_scale, largest_offset, world_bounds_m};

use super::Gpu;
use super::assets::{Models, RenderAssets};
use super::bones::GpuBones;
use super::mesh::{FaceCache, Look, MAX_LAYER};
use bevy_ecs::prelude::*;
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::{GridId, GridPlacement};
use frame::{Globals, Targets};
use models::{ModelGroup, VariantGpu, VariantKey};
use pipelines::Pipelines;
use std::collections::{BTreeMap, BTreeSet};

/// Colour format of the picture (sRGB-encoded bytes, as PNG stores them).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The format of [`Renderer::picture_view`]: the picture's sRGB-encoded bytes read as they
/// are, as egui reads its own textures (egui blends in gamma space and takes
/// `Rgba8Unorm` textures only): shown this way, the picture's pixels are its PNG's bytes.
pub const PICTURE_VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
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

/// Draws simulation worlds offscreen.
pub struct Renderer {
    gpu: Gpu,
    /// The pipelines and their bind group layouts.
    pipelines: Pipelines,
    /// The block models (none: every block a cube).
    models: Option<Models>,
    /// How each block kind is drawn (index: `BlockKindId`).
    look_of_kind: Vec<Look>,
    /// Models cut per size and alignment, made when first drawn.
    variants: BTreeMap<VariantKey, VariantGpu>,
    globals: wgpu::Buffer,
    globals_bg: wgpu::BindGroup,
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
        let pipelines = Pipelines::new(device);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (texture_view, sampler) = textures::upload_textures(&gpu, assets);
        let globals_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &pipelines.globals_layout,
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
        Self {
            gpu,
            pipelines,
            models: assets.models.clone(),
            look_of_kind,
            variants: BTreeMap::new(),
            globals,
            globals_bg,
            face_uv: textures::face_uv(assets),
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
    /// bone writes made outside the ticks (which
    /// [`crate::render::bones::RenderDirty`] does not see).
    pub fn forget(&mut self) {
        self.grids.clear();
        self.content_version += 1;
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
}
