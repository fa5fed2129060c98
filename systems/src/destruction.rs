//! Trigger 1: a block destroyed by damage pulls in the edges where three neighbours form a
//! corner (spec §3), then the seeded random pass moves its bones (spec §4).

use crate::rng::{EventRng, StreamKind};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// The 12 edges of a cube, as `(a, p, q, sp, sq)`: the edge runs along axis `a`; `p < q` are
/// the other two axes; the block lies on the `sp` side of the edge along `p` and the `sq`
/// side along `q`. Edge `i` of this list is bit `i` of [`DestructionRecord::qualified_edges`].
pub const EDGES: [(usize, usize, usize, i32, i32); 12] = {
    let mut out = [(0, 0, 0, 0, 0); 12];
    let mut a = 0;
    while a < 3 {
        let (p, q) = match a {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let signs = [(1, 1), (1, -1), (-1, 1), (-1, -1)];
        let mut k = 0;
        while k < 4 {
            out[a * 4 + k] = (a, p, q, signs[k].0, signs[k].1);
            k += 1;
        }
        a += 1;
    }
    out
};

#[inline]
fn axis(i: usize) -> IVec3 {
    IVec3::AXES[i]
}

/// One edge of a block as the pattern sees it (spec §3.1–§3.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeGeometry {
    /// Corner coordinates `(cp, cq)` of the edge, in cells.
    pub corner: (i32, i32),
    /// `(ou, ov)`: cells from the corner, into the block, to the first lattice line.
    pub position: (u8, u8),
    /// Bone index of the corner bone `C` (with `a` = 0; planes vary along the edge).
    pub corner_bone: IVec3,
    /// The neighbour bone outwards along `p`.
    pub p_bone: IVec3,
    /// The neighbour bone outwards along `q`.
    pub q_bone: IVec3,
    /// First and last lattice plane index along the edge.
    pub planes: (i32, i32),
    /// Unit push direction, from the edge towards the block's centre.
    pub direction: Vec3,
}

/// The geometry of edge `edge` (index into [`EDGES`]) of `block`.
pub fn edge_geometry(block: &Block, edge: usize) -> EdgeGeometry {
    let (a, p, q, sp, sq) = EDGES[edge];
    let n = block.size.cells();
    let m = block.min;
    let cp = if sp > 0 { m[p] } else { m[p] + n };
    let cq = if sq > 0 { m[q] } else { m[q] + n };
    let ou = (-sp * cp).rem_euclid(CELLS_PER_BONE);
    let ov = (-sq * cq).rem_euclid(CELLS_PER_BONE);
    let bp = (cp + sp * ou).div_euclid(CELLS_PER_BONE);
    let bq = (cq + sq * ov).div_euclid(CELLS_PER_BONE);
    let c = axis(p) * bp + axis(q) * bq;
    EdgeGeometry {
        corner: (cp, cq),
        position: (ou as u8, ov as u8),
        corner_bone: c,
        p_bone: c - axis(p) * sp,
        q_bone: c - axis(q) * sq,
        planes: (
            m[a].div_euclid(CELLS_PER_BONE),
            (m[a] + n + CELLS_PER_BONE - 1).div_euclid(CELLS_PER_BONE),
        ),
        direction: (axis(p).as_vec3() * sp as f32 + axis(q).as_vec3() * sq as f32)
            * core::f32::consts::FRAC_1_SQRT_2,
    }
}

/// The corner test (spec §3.2): the three quadrants around the edge other than the block's
/// own are occupied along the edge's whole length.
pub fn edge_qualifies(grid: &BlockGrid, block: &Block, edge: usize) -> bool {
    let (a, p, q, sp, sq) = EDGES[edge];
    let n = block.size.cells();
    let g = edge_geometry(block, edge);
    let (cp, cq) = g.corner;
    // The cell next to the edge in quadrant (tp, tq) along p/q.
    let cell = |t: i32, c: i32| if t > 0 { c } else { c - 1 };
    [(-sp, sq), (sp, -sq), (-sp, -sq)].into_iter().all(|(tp, tq)| {
        let start = axis(a) * block.min[a] + axis(p) * cell(tp, cp) + axis(q) * cell(tq, cq);
        grid.run_occupied(start, axis(a), n)
    })
}

/// Runs the corner/edge pattern of `block` (which may or may not still be in `grid`: only
/// the other quadrants are looked at). `amount_m` is `s(n) · MaxBoneOffset`. Returns the
/// qualified-edge mask and the number of bone writes.
pub fn apply_corner_pattern(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    table: &CornerLookup,
    amount_m: f32,
) -> (u16, u32) {
    let mut mask = 0u16;
    let mut writes = 0u32;
    for (edge, &(a, ..)) in EDGES.iter().enumerate() {
        if !edge_qualifies(grid, block, edge) {
            continue;
        }
        mask |= 1 << edge;
        let g = edge_geometry(block, edge);
        let (ou, ov) = g.position;
        let t = table.0[ou as usize][ov as usize];
        // P is the closer bone when ou > ov, Q when ou < ov; on the diagonal P takes closer.
        let (ip, iq) = if ou >= ov {
            (t.closer_bone_intensity, t.further_bone_intensity)
        } else {
            (t.further_bone_intensity, t.closer_bone_intensity)
        };
        let push = g.direction * amount_m;
        for plane in g.planes.0..=g.planes.1 {
            let along = axis(a) * plane;
            for (bone, i) in [
                (g.corner_bone, t.corner_bone_intensity),
                (g.p_bone, ip),
                (g.q_bone, iq),
            ] {
                if i != 0.0 {
                    // Storage can only be refused for grids far past any placeable size;
                    // the bones of a placed block always exist.
                    let _ = bones.add(bone + along, push * i);
                    writes += 1;
                }
            }
        }
    }
    (mask, writes)
}

/// The seeded random pass (spec §4): every bone of `block`, in (z, y, x) order, moves by
/// `r̂ · U(lo, hi) · amount_m`. Returns the number of bone writes.
pub fn apply_random_pass(
    bones: &mut BoneStorage,
    block: &Block,
    rng: &mut EventRng,
    range: (f32, f32),
    amount_m: f32,
) -> u32 {
    if range.1 <= 0.0 {
        return 0;
    }
    let (lo, hi) = bone_range_of_block(block);
    let mut writes = 0;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let dir = rng.unit_vector();
                let len = rng.range(range.0, range.1) * amount_m;
                let _ = bones.add(IVec3::new(x, y, z), dir * len);
                writes += 1;
            }
        }
    }
    writes
}

/// The random stream of one destruction: scenario seed plus (tick, grid, position, size).
pub fn destruction_rng(seed: u64, tick: u64, grid: GridId, block: &Block) -> EventRng {
    EventRng::new(
        seed,
        StreamKind::DestructionRandomPass,
        &[
            tick as i64,
            grid.0 as i64,
            block.min.x as i64,
            block.min.y as i64,
            block.min.z as i64,
            block.size.cells() as i64,
        ],
    )
}

/// Everything one destruction does to the bones: pattern, random pass, then the
/// `MaxBoneOffset` clamp of every bone it touched. Blocks of a type with
/// `uses_deformation = false` move nothing.
#[allow(clippy::too_many_arguments)]
pub fn destroy_block_bones(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    config: &SimulationConfiguration,
    table: &CornerLookup,
    rng: &mut EventRng,
) -> (u16, u32, u32) {
    if !config.block(block.kind).uses_deformation {
        return (0, 0, 0);
    }
    let max = config.bone_deformation.max_bone_offset_m;
    let amount = config.cube_grid_deformation.scale(block.size) * max;
    let mark = bones.touched_len();
    let (mask, pattern) = apply_corner_pattern(grid, bones, block, table, amount);
    let rd = &config.random_deformation;
    let random = apply_random_pass(bones, block, rng, (rd.min_intensity, rd.max_intensity), amount);
    bones.clamp_touched_since(mark, max);
    (mask, pattern, random)
}

/// The destruction system: takes every block destroyed by damage this tick, removes all of
/// them from their grids first (blocks destroyed in the same tick count as gone for each
/// other's corner tests), then runs their patterns in (grid, z, y, x) order and despawns them.
pub fn destruction_system(
    mut queue: ResMut<DestructionQueue>,
    mut log: ResMut<DestructionLog>,
    config: Res<SimulationConfiguration>,
    seed: Res<ScenarioSeed>,
    tick: Res<SimulationTick>,
    blocks: Query<(&Block, &GridMember)>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut commands: Commands,
) {
    if queue.0.is_empty() {
        return;
    }
    let mut doomed: Vec<(GridId, Entity, Entity, Block)> = queue
        .0
        .drain(..)
        .filter_map(|e| {
            let (b, g) = blocks.get(e).ok()?;
            let (id, ..) = grids.get(g.0).ok()?;
            Some((*id, g.0, e, *b))
        })
        .collect();
    doomed.sort_by_key(|(id, _, e, b)| (*id, b.min.z, b.min.y, b.min.x, *e));
    doomed.dedup_by_key(|d| d.2);
    // Remove every doomed block from its grid before any pattern runs.
    doomed.retain(|(_, g, e, b)| {
        let (_, mut grid, _) = grids.get_mut(*g).expect("grid exists");
        match grid.block_at(b.min) {
            Some((owner, _)) if owner == *e => {
                grid.remove(b.min);
                true
            }
            _ => false,
        }
    });
    let table = config.cube_grid_deformation.lookup();
    for (id, g, e, b) in doomed {
        let (_, grid, mut bones) = grids.get_mut(g).expect("grid exists");
        let mut rng = destruction_rng(seed.0, tick.0, id, &b);
        let (mask, pattern, random) =
            destroy_block_bones(&grid, &mut bones, &b, &config, &table, &mut rng);
        log.0.push(DestructionRecord {
            tick: tick.0,
            grid: id,
            min: b.min,
            cells: b.size.cells(),
            qualified_edges: mask,
            pattern_bone_writes: pattern,
            random_bone_writes: random,
        });
        commands.entity(e).despawn();
    }
}
