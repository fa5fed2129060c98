//! Block faces drawn by models: each model's faces cut per block size, alignment and edge
//! marks (variants, made when first drawn), and per grid one instance per block face, grouped
//! by variant.

use crate::render::Gpu;
use crate::render::assets::Models;
use crate::render::mesh::ModelFace;
use crate::render::model_split::{ModelGpuVertex, SplitModel, split_face};
use bytemuck::Zeroable;
use std::collections::BTreeMap;
use std::ops::Range;

/// Which cut of which model's face: (model, block edge in cells, alignment, face, edge
/// marks).
pub(super) type VariantKey = (u16, u8, [u8; 3], u8, [u16; 4]);

/// One face of a model cut for one size, alignment and set of edge marks, on the GPU.
pub(super) struct VariantGpu {
    pub(super) vertices: wgpu::Buffer,
    /// The triangle indices, then the edge indices.
    pub(super) indices: wgpu::Buffer,
    pub(super) triangles: Range<u32>,
    pub(super) edges: Range<u32>,
}

/// Instances of one variant.
pub(super) struct ModelGroup {
    pub(super) variant: VariantKey,
    pub(super) instances: Range<u32>,
    /// How far behind its faces (grid metres, along the face's axis) a block of the group
    /// reaches: the smallest block minimum for faces looking up the axis, the largest block
    /// maximum for faces looking down it. An eye beyond that (by more than the bones move)
    /// sees none of the group's triangles: the group is not drawn.
    pub(super) reach_m: f32,
}

/// One block face drawn by a model, as the GPU reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct ModelInstance {
    pub(super) origin: [i32; 3],
    pub(super) layer: u32,
}

/// Uploads a grid's model faces as instances grouped by variant and face (`faces` sorted as
/// [`ModelFace`] orders), cutting and uploading the variants not made yet; returns the
/// instance bytes written.
pub(super) fn upload_model_faces(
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

/// The buffers of face `face` of a split model.
fn variant_gpu(gpu: &Gpu, split: &SplitModel, face: usize) -> VariantGpu {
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
