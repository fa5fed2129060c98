//! Trigger 1: a block destroyed by damage pulls in the edges where three neighbours form a
//! corner (spec §3), then the seeded random pass moves its bones (spec §4).

use crate::rng::{EventRng, StreamKind, directions4};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3, Vec4};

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
        direction: edge_direction(p, q, sp, sq),
    }
}

/// Intensities `[C, P, Q]` of an edge at corner position `(ou, ov)` (spec §3.4): P is the
/// closer bone when `ou > ov`, Q when `ou < ov`; on the diagonal P takes `closer`.
#[inline]
pub fn bone_intensities(t: CornerDeformationIntensities, (ou, ov): (u8, u8)) -> [f32; 3] {
    let (closer, further) = (t.closer_bone_intensity, t.further_bone_intensity);
    if ou >= ov {
        [t.corner_bone_intensity, closer, further]
    } else {
        [t.corner_bone_intensity, further, closer]
    }
}

/// The corner test (spec §3.2): the three quadrants around the edge other than the block's
/// own are occupied along the edge's whole length.
pub fn edge_qualifies(grid: &BlockGrid, block: &Block, edge: usize) -> bool {
    edge_qualifies_at(grid, block, edge, edge_geometry(block, edge).corner)
}

#[inline]
fn edge_qualifies_at(grid: &BlockGrid, block: &Block, edge: usize, (cp, cq): (i32, i32)) -> bool {
    let (a, p, q, sp, sq) = EDGES[edge];
    let n = block.size.cells();
    // The cell next to the edge in quadrant (tp, tq) along p/q.
    let cell = |t: i32, c: i32| if t > 0 { c } else { c - 1 };
    [(-sp, sq), (sp, -sq), (-sp, -sq)].into_iter().all(|(tp, tq)| {
        let start = axis(a) * block.min[a] + axis(p) * cell(tp, cp) + axis(q) * cell(tq, cq);
        grid.run_occupied(start, a, n)
    })
}

/// The pattern's contributions for one block, accumulated locally before they touch storage.
///
/// Every bone the pattern moves lies in the block's bone range, widened by one bone on each
/// side where the block's face lies on a lattice plane (there C is on the face and P or Q one
/// bone outwards; elsewhere they fall inside the range), so a [`BoneDelta`] over that box (at
/// most 7³) holds them all; the random pass adds to the same sums, and one clamped pass writes
/// them back.
#[derive(Clone, Debug, Default)]
pub struct PatternScratch {
    own: (IVec3, IVec3),
    delta: BoneDelta,
    draws: Vec<u64>,
}

impl PatternScratch {
    fn reset(&mut self, own: (IVec3, IVec3), sides: &AxisSides) {
        self.own = own;
        let widen = |side: usize| {
            IVec3::from_array(core::array::from_fn(|i| (sides.offset[i][side] == 0) as i32))
        };
        self.delta.reset(own.0 - widen(0), own.1 + widen(1));
    }

    /// The summed pattern offset of bone `b` (zero outside the box).
    pub fn get(&self, b: IVec3) -> Vec3 {
        self.delta.get(b)
    }

    /// The inclusive bone box the scratch covers.
    pub fn bounds(&self) -> (IVec3, IVec3) {
        self.delta.bounds()
    }
}

/// Runs the corner/edge pattern of `block` into `scratch` (the grid is only read: `block`
/// may or may not still be in it, only the other quadrants are looked at). `amount_m` is
/// `s(n) · MaxBoneOffset`. Returns the qualified-edge mask and the number of bone pushes.
pub fn corner_pattern(
    grid: &BlockGrid,
    block: &Block,
    table: &CornerLookup,
    amount_m: f32,
    scratch: &mut PatternScratch,
) -> (u16, u32) {
    let own = bone_range_of_block(block);
    let sides = AxisSides::of(block);
    scratch.reset(own, &sides);
    let n = block.size.cells();
    let around = grid.neighbourhood(block.min - IVec3::ONE, block.min + IVec3::splat(n));
    // The cells just inside and just outside each face, as the view addresses them.
    let cells = core::array::from_fn(|i| {
        core::array::from_fn(|side| {
            [around.cell_at(i, sides.in_cell[i][side]), around.cell_at(i, sides.out_cell[i][side])]
        })
    });
    let mut edges = EdgePass {
        around: &around,
        cells,
        sides,
        min: block.min,
        n,
        own,
        table,
        amount_m,
        delta: &mut scratch.delta,
        mask: 0,
        pushes: 0,
    };
    // One pass per edge axis, monomorphised so that axis indices are constants.
    edges.along::<0>();
    edges.along::<1>();
    edges.along::<2>();
    (edges.mask, edges.pushes)
}

/// The state of [`corner_pattern`] while it walks the edges.
struct EdgePass<'a> {
    around: &'a Neighbourhood<'a>,
    /// Per axis and side, the cell just inside the block and the one just outside.
    cells: [[[CellAt; 2]; 2]; 3],
    sides: AxisSides,
    min: IVec3,
    n: i32,
    own: (IVec3, IVec3),
    table: &'a CornerLookup,
    amount_m: f32,
    delta: &'a mut BoneDelta,
    mask: u16,
    pushes: u32,
}

impl EdgePass<'_> {
    /// The four edges along axis `A` (in [`EDGES`] order).
    #[inline(always)]
    fn along<const A: usize>(&mut self) {
        let around = self.around;
        let runs = around.runs_along::<A>(self.min[A], self.n);
        self.edge::<A, 0>(&runs);
        self.edge::<A, 1>(&runs);
        self.edge::<A, 2>(&runs);
        self.edge::<A, 3>(&runs);
    }

    /// Edge `K` (in [`EDGES`] order) of the four along axis `A`: its signs are constants.
    #[inline(always)]
    fn edge<const A: usize, const K: usize>(&mut self, runs: &RunsAlong<'_, A>) {
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        let (sp_i, sq_i) = (K >> 1, K & 1);
        let (sp, sq) = (1 - 2 * sp_i as i32, 1 - 2 * sq_i as i32);
        // Corner test (spec §3.2): the three other quadrants, each a run of n cells along
        // the edge.
        let [inp, outp] = self.cells[p][sp_i];
        let [inq, outq] = self.cells[q][sq_i];
        if !(runs.occupied_at(outp, inq)
            && runs.occupied_at(inp, outq)
            && runs.occupied_at(outp, outq))
        {
            return;
        }
        self.mask |= 1 << (A * 4 + K);
        let sides = &self.sides;
        let position = (sides.offset[p][sp_i], sides.offset[q][sq_i]);
        let [ic, ip, iq] =
            bone_intensities(self.table.0[position.0 as usize][position.1 as usize], position);
        let amount = self.amount_m;
        let push = edge_direction(p, q, sp, sq) * amount;
        // C on every lattice plane of the block along the edge; P and Q one bone outwards
        // along p and q.
        let planes = self.own.1[A] - self.own.0[A] + 1;
        let mut c = self.own.0;
        c[p] = sides.bone[p][sp_i];
        c[q] = sides.bone[q][sq_i];
        self.delta.add_edge_lines::<A>(
            c,
            (sp, sq),
            planes,
            [push * ic, push * ip, push * iq],
            [amount * ic, amount * ip, amount * iq],
        );
        self.pushes += 3 * planes as u32;
    }
}

/// Per axis and side of a block (0: the block lies on the + side of its minimum corner plane,
/// 1: on the − side of its maximum), everything the edges on that side need.
struct AxisSides {
    /// `ou`: cells from the corner plane, into the block, to the first lattice plane.
    offset: [[u8; 2]; 3],
    /// Bone index of that lattice plane (the corner bone's coordinate).
    bone: [[i32; 2]; 3],
    /// The cell just inside the block next to the corner plane.
    in_cell: [[i32; 2]; 3],
    /// The cell just outside it.
    out_cell: [[i32; 2]; 3],
}

impl AxisSides {
    #[inline]
    fn of(block: &Block) -> Self {
        let n = block.size.cells();
        let m = block.min.to_array();
        let mut s = AxisSides {
            offset: [[0; 2]; 3],
            bone: [[0; 2]; 3],
            in_cell: [[0; 2]; 3],
            out_cell: [[0; 2]; 3],
        };
        for (i, &lo) in m.iter().enumerate() {
            let hi = lo + n;
            // Euclidean mod 4 and exact floor division by 4, negatives included.
            let (o_lo, o_hi) = ((-lo) & 3, hi & 3);
            s.offset[i] = [o_lo as u8, o_hi as u8];
            s.bone[i] = [(lo + o_lo) >> 2, (hi - o_hi) >> 2];
            s.in_cell[i] = [lo, hi - 1];
            s.out_cell[i] = [lo - 1, hi];
        }
        s
    }
}

/// `(sp·ê_p + sq·ê_q)/√2`: from the edge towards the block's centre.
#[inline]
fn edge_direction(p: usize, q: usize, sp: i32, sq: i32) -> Vec3 {
    let mut d = [0.0f32; 3];
    d[p] = sp as f32 * core::f32::consts::FRAC_1_SQRT_2;
    d[q] = sq as f32 * core::f32::consts::FRAC_1_SQRT_2;
    Vec3::from_array(d)
}

/// Runs the corner/edge pattern of `block` and adds it to `bones` as it is, with no random
/// pass and no clamp (for tools and tests that want the raw pattern).
pub fn apply_corner_pattern(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    table: &CornerLookup,
    amount_m: f32,
) -> (u16, u32) {
    let mut scratch = PatternScratch::default();
    let result = corner_pattern(grid, block, table, amount_m, &mut scratch);
    let (lo, hi) = scratch.bounds();
    let _ = bones.ensure_box(lo, hi);
    bones.update_box(lo, hi, Trigger::Destruction, |b, v| *v += scratch.get(b));
    scratch.delta.clear();
    result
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

/// Everything one destruction does to the bones (spec §3–§4), in one pass over storage:
/// the pattern's pushes and the random pass (`r̂ · U(lo, hi) · s(n) · M` for every bone of the
/// block, drawn in (z, y, x) order) are summed per bone, added, and each touched bone is
/// clamped to `MaxBoneOffset`. Blocks of a type with `uses_deformation = false` move
/// nothing. Returns (qualified edges, pattern pushes, random writes).
pub fn destroy_block_bones(
    grid: &BlockGrid,
    bones: &mut BoneStorage,
    block: &Block,
    config: &SimulationConfiguration,
    table: &CornerLookup,
    rng: &mut EventRng,
    scratch: &mut PatternScratch,
) -> (u16, u32, u32) {
    if !config.block(block.kind).uses_deformation {
        return (0, 0, 0);
    }
    let max = config.bone_deformation.max_bone_offset_m;
    let amount = config.cube_grid_deformation.scale(block.size) * max;
    let (mask, pushes) = corner_pattern(grid, block, table, amount, scratch);
    let random = random_pass(&config.random_deformation, amount, rng, scratch);
    // One pass adds every non-zero sum to storage and clamps it.
    bones.apply_delta(&mut scratch.delta, Trigger::Destruction, max);
    (mask, pushes, random)
}

/// The random pass (spec §4), drawn in (z, y, x) order over the block's bones and summed into
/// the scratch beside the pattern. Returns the number of bones it moved.
#[inline(never)]
fn random_pass(
    rd: &RandomDeformationConfiguration,
    amount: f32,
    rng: &mut EventRng,
    scratch: &mut PatternScratch,
) -> u32 {
    if rd.max_intensity <= 0.0 {
        return 0;
    }
    let (lo, hi) = scratch.own;
    let (u_lo, u_span) = (rd.min_intensity, rd.max_intensity - rd.min_intensity);
    let d = hi - lo + IVec3::ONE;
    let count = (d.x * d.y * d.z) as usize;
    // The draws the scalar loop would make, then their directions four at a time, added
    // row by row.
    let draws = &mut scratch.draws;
    rng.accepted_draws(count, draws);
    let (u_lo, u_span) = (Vec4::splat(u_lo), Vec4::splat(u_span));
    scratch.delta.add_rows_with(lo, hi, |j| {
        let r: [u64; 4] = draws[j..j + 4].try_into().expect("padded draws");
        let [x, y, z, u] = directions4(r);
        let len = (u_lo + u_span * u) * amount;
        [x * len, y * len, z * len, len]
    });
    count as u32
}

/// The destruction system: takes every block destroyed by damage this tick (already out of
/// its grid, see [`crate::damage::apply_damage`]: blocks destroyed in the same tick count as
/// gone for each other's corner tests), runs their patterns in (grid, z, y, x) order and
/// despawns them. A block removed or ground away after its destruction is gone and runs none.
pub fn destruction_system(
    mut queue: ResMut<DestructionQueue>,
    mut log: ResMut<DestructionLog>,
    config: Res<SimulationConfiguration>,
    seed: Res<ScenarioSeed>,
    tick: Res<SimulationTick>,
    blocks: Query<(&Block, &GridMember)>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut scratch: Local<PatternScratch>,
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
    // Damage takes destroyed blocks out of their grids when it destroys them; make sure of it
    // before any pattern runs (blocks destroyed in the same tick count as gone).
    for (_, g, e, b) in &doomed {
        let (_, mut grid, _) = grids.get_mut(*g).expect("grid exists");
        if grid.block_at(b.min).is_some_and(|(owner, _)| owner == *e) {
            grid.remove(b.min);
        }
    }
    let table = config.cube_grid_deformation.lookup();
    for (id, g, e, b) in doomed {
        let (_, grid, mut bones) = grids.get_mut(g).expect("grid exists");
        let mut rng = destruction_rng(seed.0, tick.0, id, &b);
        let (mask, pattern, random) =
            destroy_block_bones(&grid, &mut bones, &b, &config, &table, &mut rng, &mut scratch);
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
