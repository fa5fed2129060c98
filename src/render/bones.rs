//! Bones on the GPU: a dense box of 8³ chunks in one storage buffer, uploaded chunk by chunk
//! where the simulation wrote since the last frame.
//!
//! The simulation's `BoneStorage` keeps, until the next tick, the boxes of bones the last
//! tick wrote ([`BoneStorage::written_last_tick`]: its triggers' writes and the no-inversion
//! pass's). The renderer reads them after the tick, outside the tick's systems: it adds
//! nothing to the simulation's schedule. Where several ticks run between two frames, the code
//! that runs them copies each tick's boxes into a [`RenderDirty`] log ([`record_tick`]); the
//! renderer drains it each frame and uploads only the chunks the boxes meet, so an explosion
//! costs an upload proportional to the bones it moved.

use bevy_ecs::prelude::*;
use dentlab_components::BlockGrid;
use dentlab_components::bones::{BoneStorage, bone_range_of_block};
use dentlab_components::events::SimulationTick;
use glam::{IVec3, Vec3};
use std::collections::BTreeSet;

/// Bones along a chunk edge (as in `BoneStorage`).
pub const CHUNK_EDGE: i32 = 8;
/// Bones in a chunk.
pub const CHUNK_BONES: usize = 512;
/// Bytes a chunk takes on the GPU: per bone an offset and a cause code, four `f32`.
pub const CHUNK_BYTES: u64 = (CHUNK_BONES * 16) as u64;

/// The app's log of the boxes of bones written by the ticks since the renderer last synced,
/// per grid entity (inclusive), kept in the world beside the simulation (which never reads
/// it; the state hash does not see it). [`follow`] starts it, [`record_tick`] adds a tick's
/// boxes, the renderer takes them ([`take_dirty`]). Without one, the renderer uploads every
/// chunk every frame.
#[derive(Resource, Default, Debug)]
pub struct RenderDirty {
    /// Boxes written by the ticks recorded since the renderer last took them: grid entity,
    /// lowest and highest bone.
    pub boxes: Vec<(Entity, IVec3, IVec3)>,
    /// The simulation tick the log is complete up to: [`follow`]'s tick, then that of the
    /// last [`record_tick`] or [`take_dirty`].
    pub through_tick: Option<u64>,
    /// Whether a tick went unrecorded since the renderer last took the boxes ([`record_tick`]
    /// found the world more than one tick on): the log then cannot say what changed.
    pub missed: bool,
}

/// The simulation tick of `world` (`None`: not a simulation's world).
pub fn world_tick(world: &World) -> Option<u64> {
    world.get_resource::<SimulationTick>().map(|t| t.0)
}

/// Whether tick `b` directly follows tick `a`.
fn next_tick(a: Option<u64>, b: Option<u64>) -> bool {
    matches!((a, b), (Some(a), Some(b)) if a.checked_add(1) == Some(b))
}

/// Starts a [`RenderDirty`] log in `world`, complete up to its present tick, so that
/// renderers follow it by dirty chunks (without it, every frame uploads every chunk). It
/// adds nothing to the simulation's schedule: where several ticks can run between two
/// frames, call [`record_tick`] after each (one tick between two frames needs no call).
pub fn follow(world: &mut World) {
    let through_tick = world_tick(world);
    world.insert_resource(RenderDirty { boxes: Vec::new(), through_tick, missed: false });
}

/// After a tick: copies into `world`'s [`RenderDirty`] log (if [`follow`] started one) the
/// boxes of bones each grid's storage says that tick wrote. Reads the simulation, writes only
/// the log. Recording the same tick twice adds nothing; a tick left unrecorded before this one
/// makes the next frame upload every chunk.
pub fn record_tick(world: &mut World) {
    let tick = world_tick(world);
    let Some(through) = world.get_resource::<RenderDirty>().map(|d| d.through_tick) else {
        return;
    };
    if through == tick {
        return;
    }
    let mut boxes = Vec::new();
    last_tick_boxes(world, &mut boxes);
    let mut log = world.resource_mut::<RenderDirty>();
    log.missed |= !next_tick(through, tick);
    log.boxes.append(&mut boxes);
    log.through_tick = tick;
}

/// Appends to `out` the boxes of bones the last tick wrote, for every grid of `world`
/// ([`BoneStorage::written_last_tick`]).
pub fn last_tick_boxes(world: &mut World, out: &mut Vec<(Entity, IVec3, IVec3)>) {
    let mut q = world.query::<(Entity, &BoneStorage)>();
    for (e, bones) in q.iter(world) {
        out.extend(bones.written_last_tick().map(|(lo, hi)| (e, lo, hi)));
    }
}

/// The boxes of bones written since the [`RenderDirty`] log was last taken, taken out of it
/// (the log is then complete up to the world's tick): the log's boxes, with the last tick's
/// where the log stops one tick short of the world. `None`, meaning every chunk must go up:
/// without a log, when a tick went unrecorded, or when the world is at a tick the log cannot
/// reach (further on by more than one, or back: restored).
pub fn take_dirty(world: &mut World) -> Option<Vec<(Entity, IVec3, IVec3)>> {
    let tick = world_tick(world);
    let mut log = world.get_resource_mut::<RenderDirty>()?;
    let mut boxes = std::mem::take(&mut log.boxes);
    let (through, missed) = (log.through_tick, log.missed);
    log.through_tick = tick;
    log.missed = false;
    if missed {
        return None;
    }
    if through == tick {
        return Some(boxes);
    }
    if !next_tick(through, tick) {
        return None;
    }
    // One tick ran unrecorded since the log was complete: its boxes are still in the bones.
    last_tick_boxes(world, &mut boxes);
    Some(boxes)
}

/// The dense box of chunks a grid keeps on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkBox {
    /// First chunk (chunk coordinates: bone / 8, rounded down).
    pub lo: IVec3,
    /// Chunks along each axis.
    pub dims: IVec3,
}

impl ChunkBox {
    /// The chunks holding every bone of every block of `grid` (one chunk if it is empty).
    pub fn of_grid(grid: &BlockGrid) -> Self {
        let mut range: Option<(IVec3, IVec3)> = None;
        for (_, b) in grid.blocks() {
            let (lo, hi) = bone_range_of_block(&b);
            range = Some(range.map_or((lo, hi), |(a, c)| (a.min(lo), c.max(hi))));
        }
        let (lo, hi) = range.unwrap_or((IVec3::ZERO, IVec3::ZERO));
        Self::of_bones(lo, hi)
    }

    /// The chunks holding the bones `lo..=hi`.
    pub fn of_bones(lo: IVec3, hi: IVec3) -> Self {
        let clo = lo.div_euclid(IVec3::splat(CHUNK_EDGE));
        let chi = hi.div_euclid(IVec3::splat(CHUNK_EDGE));
        Self { lo: clo, dims: chi - clo + IVec3::ONE }
    }

    /// Whether every chunk of `other` is in this box.
    pub fn contains(&self, other: &ChunkBox) -> bool {
        other.lo.cmpge(self.lo).all() && (other.lo + other.dims).cmple(self.lo + self.dims).all()
    }

    /// Number of chunks.
    pub fn len(&self) -> usize {
        let d = self.dims.as_i64vec3();
        usize::try_from(d.x * d.y * d.z).unwrap_or(usize::MAX)
    }

    /// Bytes the box takes on the GPU (without overflowing for boxes too big to allocate).
    pub fn bytes(&self) -> u64 {
        let d = self.dims.as_i64vec3();
        u64::try_from(d.x * d.y * d.z).unwrap_or(u64::MAX).saturating_mul(CHUNK_BYTES)
    }

    /// Whether the box holds no chunk (never: a box holds at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of chunk `c` in the buffer, if inside.
    pub fn index(&self, c: IVec3) -> Option<usize> {
        let r = c - self.lo;
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(self.dims).any() {
            return None;
        }
        Some(((r.z * self.dims.y + r.y) * self.dims.x + r.x) as usize)
    }

    /// The chunks of the box meeting bones `lo..=hi`, in buffer order.
    pub fn chunks_meeting(&self, lo: IVec3, hi: IVec3) -> impl Iterator<Item = IVec3> + use<> {
        let e = IVec3::splat(CHUNK_EDGE);
        let a = lo.div_euclid(e).max(self.lo);
        let b = hi.div_euclid(e).min(self.lo + self.dims - IVec3::ONE);
        (a.z..=b.z).flat_map(move |z| {
            (a.y..=b.y).flat_map(move |y| (a.x..=b.x).map(move |x| IVec3::new(x, y, z)))
        })
    }

    /// The uniform the shader reads (`GridInfo`).
    pub fn uniform(&self) -> [i32; 8] {
        [self.lo.x, self.lo.y, self.lo.z, 0, self.dims.x, self.dims.y, self.dims.z, 0]
    }
}

/// The GPU form of chunk `c`: per bone `[x, y, z, cause code]`, bones in (z, y, x) order.
pub fn pack_chunk(bones: &BoneStorage, c: IVec3, out: &mut Vec<[f32; 4]>) {
    let base = c * CHUNK_EDGE;
    for z in 0..CHUNK_EDGE {
        for y in 0..CHUNK_EDGE {
            for x in 0..CHUNK_EDGE {
                let b = base + IVec3::new(x, y, z);
                let v = bones.get(b);
                let code = bones.cause(b).last.map_or(0.0, |t| f32::from(t.number()));
                out.push([v.x, v.y, v.z, code]);
            }
        }
    }
}

/// A grid's bones on the GPU.
pub struct GpuBones {
    /// The box held.
    pub chunk_box: ChunkBox,
    /// `GridInfo` uniform.
    pub info: wgpu::Buffer,
    /// The bones.
    pub buffer: wgpu::Buffer,
    /// The bones as they were at the previous tick synced (same layout), for drawing between
    /// two ticks; `None` unless asked for ([`Self::with_previous`]).
    pub previous: Option<wgpu::Buffer>,
}

impl GpuBones {
    /// Buffers for `chunk_box`, all bones at rest.
    pub fn new(device: &wgpu::Device, chunk_box: ChunkBox) -> Self {
        Self::with_previous(device, chunk_box, false)
    }

    /// Buffers for `chunk_box`, all bones at rest, with a second bone buffer for the previous
    /// tick if `previous`.
    pub fn with_previous(device: &wgpu::Device, chunk_box: ChunkBox, previous: bool) -> Self {
        let info = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("grid info"),
            size: 32,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bones"),
            size: chunk_box.len() as u64 * CHUNK_BYTES,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let previous = previous.then(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("previous bones"),
                size: chunk_box.len() as u64 * CHUNK_BYTES,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        Self { chunk_box, info, buffer, previous }
    }

    /// The buffer the shader reads as the previous tick's bones: [`Self::previous`], or the
    /// current bones when there is none (drawing between two ticks then draws the last).
    pub fn previous_or_current(&self) -> &wgpu::Buffer {
        self.previous.as_ref().unwrap_or(&self.buffer)
    }

    /// Copies the chunks keyed in `chunks` from the current bones to the previous ones, in a
    /// submission of its own, and returns how many it copied. wgpu runs every
    /// `queue.write_buffer` made before a submission ahead of that submission's commands, so
    /// the copy sees every upload made before this call and none made after it: call it just
    /// before uploading a new tick's chunks, and the previous buffer holds the tick before.
    pub fn keep_previous(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chunks: &BTreeSet<[i32; 3]>,
    ) -> u64 {
        let Some(previous) = &self.previous else { return 0 };
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("keep previous bones"),
        });
        let mut copied = 0;
        let mut run: Option<(usize, usize)> = None;
        let mut flush = |(start, n): (usize, usize)| {
            let at = start as u64 * CHUNK_BYTES;
            enc.copy_buffer_to_buffer(&self.buffer, at, previous, at, n as u64 * CHUNK_BYTES);
        };
        for k in chunks {
            let Some(i) = self.chunk_box.index(IVec3::new(k[2], k[1], k[0])) else { continue };
            copied += 1;
            run = match run {
                Some((s, n)) if s + n == i => Some((s, n + 1)),
                Some(r) => {
                    flush(r);
                    Some((i, 1))
                }
                None => Some((i, 1)),
            };
        }
        if let Some(r) = run {
            flush(r);
        }
        if copied > 0 {
            queue.submit([enc.finish()]);
        }
        copied
    }

    /// Uploads the chunks keyed in `chunks` (see [`chunk_key`]); returns the bytes written.
    pub fn upload(
        &self,
        queue: &wgpu::Queue,
        bones: &BoneStorage,
        chunks: &BTreeSet<[i32; 3]>,
    ) -> u64 {
        queue.write_buffer(&self.info, 0, bytemuck::cast_slice(&self.chunk_box.uniform()));
        let mut bytes = 0;
        let mut data = Vec::with_capacity(CHUNK_BONES);
        // Runs of consecutive chunks go up in one write.
        let mut run: Option<(usize, usize)> = None;
        let flush = |run: (usize, usize), data: &mut Vec<[f32; 4]>, bytes: &mut u64| {
            queue.write_buffer(
                &self.buffer,
                run.0 as u64 * CHUNK_BYTES,
                bytemuck::cast_slice(data),
            );
            *bytes += data.len() as u64 * 16;
            data.clear();
        };
        for k in chunks {
            let c = IVec3::new(k[2], k[1], k[0]);
            let Some(i) = self.chunk_box.index(c) else { continue };
            match run {
                Some((s, n)) if s + n == i => run = Some((s, n + 1)),
                Some(r) => {
                    flush(r, &mut data, &mut bytes);
                    run = Some((i, 1));
                }
                None => run = Some((i, 1)),
            }
            pack_chunk(bones, c, &mut data);
        }
        if let Some(r) = run {
            flush(r, &mut data, &mut bytes);
        }
        bytes
    }

    /// Every chunk of the box.
    pub fn all_chunks(&self) -> BTreeSet<[i32; 3]> {
        let b = self.chunk_box;
        b.chunks_meeting(b.lo * CHUNK_EDGE, (b.lo + b.dims) * CHUNK_EDGE - IVec3::ONE)
            .map(chunk_key)
            .collect()
    }
}

/// A chunk's key in a set of chunks to upload: (z, y, x), so the set iterates in buffer order.
pub fn chunk_key(c: IVec3) -> [i32; 3] {
    [c.z, c.y, c.x]
}

/// Deforms `points` (grid metres) on the GPU with the shader's `sample_offset`, for tests
/// that the GPU and `BoneStorage::sample` agree.
pub fn sample_on_gpu(
    gpu: &super::Gpu,
    bones: &BoneStorage,
    chunk_box: ChunkBox,
    points: &[Vec3],
) -> Vec<Vec3> {
    let device = &gpu.device;
    let gb = GpuBones::new(device, chunk_box);
    gb.upload(&gpu.queue, bones, &gb.all_chunks());
    let src =
        format!("{}\n{}", include_str!("shaders/bones.wgsl"), include_str!("shaders/sample.wgsl"));
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("sample"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("sample"),
        layout: None,
        module: &module,
        entry_point: Some("cs_sample"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
    let size = (input.len().max(1) * 16) as u64;
    let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
    let pts = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("points"),
        size,
        usage,
        mapped_at_creation: false,
    });
    gpu.queue.write_buffer(&pts, 0, bytemuck::cast_slice(&input));
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("offsets"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    fn entries<'a>(bufs: [&'a wgpu::Buffer; 2]) -> [wgpu::BindGroupEntry<'a>; 2] {
        [
            wgpu::BindGroupEntry { binding: 0, resource: bufs[0].as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: bufs[1].as_entire_binding() },
        ]
    }
    let bg0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("points"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries([&pts, &out]),
    });
    let bg1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bones"),
        layout: &pipeline.get_bind_group_layout(1),
        entries: &entries([&gb.info, &gb.buffer]),
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg0, &[]);
        pass.set_bind_group(1, &bg1, &[]);
        pass.dispatch_workgroups(input.len().div_ceil(64) as u32, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &read, 0, size);
    gpu.queue.submit([enc.finish()]);
    let data = super::renderer::map_read(gpu, &read);
    let vals: &[[f32; 4]] = bytemuck::cast_slice(&data);
    vals.iter().take(points.len()).map(|v| Vec3::new(v[0], v[1], v[2])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A world at tick `t` with one grid's bones, and that grid.
    fn world_at(t: u64) -> (World, Entity) {
        let mut w = World::new();
        w.insert_resource(SimulationTick(t));
        let e = w.spawn(BoneStorage::new()).id();
        (w, e)
    }

    /// Leaves `e`'s bones as a tick that wrote bones `lo..=hi` (on each axis) leaves them.
    fn wrote(w: &mut World, e: Entity, lo: i32, hi: i32) {
        let mut b = w.get_mut::<BoneStorage>(e).expect("grid");
        b.set_drained(vec![(IVec3::splat(lo), IVec3::splat(hi))]);
        b.set_no_inversion_writes(Vec::new());
    }

    fn tick_to(w: &mut World, t: u64) {
        w.resource_mut::<SimulationTick>().0 = t;
    }

    fn boxes(v: &[(Entity, IVec3, IVec3)]) -> Vec<(i32, i32)> {
        v.iter().map(|(_, lo, hi)| (lo.x, hi.x)).collect()
    }

    #[test]
    fn without_a_log_every_chunk_goes_up() {
        let (mut w, _) = world_at(0);
        assert!(take_dirty(&mut w).is_none());
    }

    #[test]
    fn a_log_with_no_tick_since_holds_nothing() {
        let (mut w, e) = world_at(3);
        wrote(&mut w, e, 0, 1);
        follow(&mut w);
        // The boxes in the bones are tick 3's, which the renderer saw before following.
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![]));
    }

    #[test]
    fn one_tick_left_unrecorded_is_read_from_the_bones() {
        let (mut w, e) = world_at(3);
        follow(&mut w);
        tick_to(&mut w, 4);
        wrote(&mut w, e, 2, 5);
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![(2, 5)]));
        // Taken: complete up to tick 4, nothing new.
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![]));
    }

    #[test]
    fn recorded_ticks_add_up_once_each() {
        let (mut w, e) = world_at(3);
        follow(&mut w);
        for (t, lo) in [(4, 10), (5, 20)] {
            tick_to(&mut w, t);
            wrote(&mut w, e, lo, lo + 1);
            record_tick(&mut w);
            // Recording the same tick again adds nothing.
            record_tick(&mut w);
        }
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![(10, 11), (20, 21)]));
        // Recorded up to tick 5, tick 6 unrecorded: the log adds it from the bones.
        tick_to(&mut w, 6);
        wrote(&mut w, e, 30, 31);
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![(30, 31)]));
    }

    #[test]
    fn a_tick_missed_or_a_world_put_back_uploads_everything() {
        let (mut w, e) = world_at(3);
        follow(&mut w);
        // Tick 4 runs unrecorded, tick 5 is recorded: tick 4's boxes are lost.
        tick_to(&mut w, 5);
        wrote(&mut w, e, 1, 2);
        record_tick(&mut w);
        assert!(take_dirty(&mut w).is_none());
        // Then the log is whole again from tick 5.
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![]));
        // Two ticks on, unrecorded.
        tick_to(&mut w, 7);
        assert!(take_dirty(&mut w).is_none());
        // Back to tick 2 (a restored state).
        tick_to(&mut w, 2);
        assert!(take_dirty(&mut w).is_none());
        assert_eq!(take_dirty(&mut w).map(|v| boxes(&v)), Some(vec![]));
    }
}
