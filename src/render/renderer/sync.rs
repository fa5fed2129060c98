//! Following a world: face lists rebuilt for grids whose blocks changed, bone chunks uploaded
//! where the ticks since the last sync wrote (read after the ticks, see
//! [`crate::render::bones`]), placements, and the previous tick's bones kept for drawing
//! between two ticks.

use super::models::upload_model_faces;
use super::{GridGpu, Renderer, UploadStats};
use crate::render::bones::{ChunkBox, GpuBones, chunk_key, take_dirty};
use crate::render::mesh::FaceCache;
use bevy_ecs::prelude::*;
use dentlab_components::bones::BoneStorage;
use dentlab_components::{BlockGrid, GridId, GridPlacement};
use glam::Vec3;
use std::collections::BTreeSet;

/// A grid's placement, as the shader's `Placement`: the world directions of the grid's x, y
/// and z axes (the columns of its rotation, entries ±1 or 0) and its translation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct PlacementUniform {
    axes: [[f32; 4]; 3],
    translation: [f32; 4],
}

impl PlacementUniform {
    pub(super) fn of(p: &GridPlacement) -> Self {
        let m = p.rotation.matrix();
        Self {
            axes: m.map(|c| [c[0], c[1], c[2], 0.0]),
            translation: p.translation_m.extend(0.0).to_array(),
        }
    }
}

impl Renderer {
    /// Brings the GPU copy up to date with `world`: face lists of grids whose blocks changed,
    /// bone chunks written since the last call (as [`take_dirty`] finds them: the boxes of the
    /// ticks since, read after each tick; every chunk without a
    /// [`crate::render::bones::follow`] log, or where it cannot tell).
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
        let dirty = take_dirty(world);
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
                            layout: &self.pipelines.grid_layout,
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
}

/// The placement of grid entity `e` (the identity without one).
pub(super) fn placed_at(world: &World, e: Entity) -> GridPlacement {
    world.get::<GridPlacement>(e).copied().unwrap_or_default()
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
