//! Trigger 1: a block destroyed by damage pulls in the edges where three neighbours form a
//! corner (spec §3), then the seeded random pass moves its bones (spec §4).

use crate::rng::{EventRng, KeptDraws, StreamKind, directions8};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};
use wide::{CmpGe, CmpLe, f32x8};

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
/// most 7³) holds them all. The sums are kept as a template (see [`PatternTemplates`]); the
/// write-back adds a template row and the random pass's row together, then clamps.
#[derive(Clone, Debug, Default)]
pub struct PatternScratch {
    own: (IVec3, IVec3),
    /// The box of the last pattern: `own`, widened.
    bounds: (IVec3, IVec3),
    /// Where new kinds of pattern are summed.
    delta: BoneDelta,
    draws: KeptDraws,
    templates: PatternTemplates,
    /// The template of the last pattern.
    current: usize,
}

impl PatternScratch {
    fn reset(&mut self, own: (IVec3, IVec3), sides: &AxisSides) {
        self.own = own;
        let widen = |side: usize| {
            IVec3::from_array(core::array::from_fn(|i| (sides.offset[i][side] == 0) as i32))
        };
        self.bounds = (own.0 - widen(0), own.1 + widen(1));
    }

    /// The summed pattern offset of bone `b` in the last pattern (zero outside its box, and
    /// before any pattern ran or after [`Self::forget_templates`]).
    pub fn get(&self, b: IVec3) -> Vec3 {
        self.templates
            .entries
            .get(self.current)
            .map_or(Vec3::ZERO, |t| t.sums.get(b - self.bounds.0).0)
    }

    /// The inclusive bone box the scratch covers.
    pub fn bounds(&self) -> (IVec3, IVec3) {
        self.bounds
    }

    /// Forgets every remembered pattern (the next patterns are computed edge by edge).
    pub fn forget_templates(&mut self) {
        self.templates = PatternTemplates::default();
    }
}

/// How many kinds of destruction a [`PatternScratch`] remembers.
const TEMPLATES: usize = 8;

// Every block's own bones fit the random pass's draw buffer, and its widened box a
// `BoneDelta`: at most ((n + 6) >> 2) + 1 bones an axis for a block of n cells (its minimum
// corner 3 cells past a lattice plane), two more widened.
const _: () = {
    let mut i = 0;
    while i < BlockSize::ALL.len() {
        let own = ((BlockSize::ALL[i].cells() + 6) >> 2) + 1;
        assert!((own * own * own) as usize <= KeptDraws::MAX);
        assert!(own + 2 <= DELTA_MAX_DIM);
        i += 1;
    }
};

/// The pattern sums of the last kinds of destruction met for the first time.
///
/// A block's pattern, relative to its bone box, depends only on its size, its cell position
/// modulo the 4 cells between bones (which fixes its corner positions, lattice planes and
/// box), which edges qualify, `s(n) · MaxBoneOffset` and the table: blocks alike in all of
/// that — most of a grid's blocks, destroyed together — get the same sums, bit for bit. The
/// first of a kind is computed edge by edge and kept; the next ones copy it. A new kind
/// replaces the kept ones in turn (the oldest first met goes first; a copy does not renew
/// an entry).
#[derive(Clone, Debug, Default)]
pub struct PatternTemplates {
    /// The table the kept patterns were made with, as bits.
    table: Option<[u32; 48]>,
    entries: Vec<PatternTemplate>,
    /// The entry the next new kind replaces, once all are taken.
    next: usize,
}

#[derive(Clone, Debug, Default)]
struct PatternTemplate {
    key: u64,
    pushes: u32,
    sums: DeltaSnapshot,
}

impl PatternTemplates {
    /// What identifies a kind of destruction, given the table.
    #[inline]
    fn key(block: &Block, mask: u16, amount_m: f32) -> u64 {
        let align = block.min & 3;
        ((amount_m.to_bits() as u64) << 32)
            | ((mask as u64) << 16)
            | ((block.size.cells() as u64) << 6)
            | (align.x | align.y << 2 | align.z << 4) as u64
    }

    /// The entry of `key`, after forgetting everything if `table` is not the one the kept
    /// patterns were made with.
    #[inline]
    fn find(&mut self, table: &CornerLookup, key: u64) -> Option<usize> {
        let bits: [u32; 48] = core::array::from_fn(|i| {
            let e = table.0[i / 12][i / 3 % 4];
            [e.corner_bone_intensity, e.closer_bone_intensity, e.further_bone_intensity][i % 3]
                .to_bits()
        });
        if self.table != Some(bits) {
            *self = Self { table: Some(bits), ..Self::default() };
            return None;
        }
        self.entries.iter().position(|t| t.key == key)
    }

    /// Keeps the pattern sums in `delta` as those of `key`; returns their entry.
    fn keep(&mut self, key: u64, pushes: u32, delta: &BoneDelta) -> usize {
        if self.entries.len() < TEMPLATES {
            self.entries.push(PatternTemplate::default());
            self.next = self.entries.len() - 1;
        }
        let t = &mut self.entries[self.next];
        t.key = key;
        t.pushes = pushes;
        delta.snapshot_into(&mut t.sums);
        let kept = self.next;
        self.next = (self.next + 1) % TEMPLATES;
        kept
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
    // The corner tests (spec §3.2), one pass per edge axis, monomorphised so that axis
    // indices are constants.
    let tests = CornerTests { around: &around, cells, min: block.min, n };
    let mask = tests.along::<0>() | tests.along::<1>() << 4 | tests.along::<2>() << 8;
    let key = PatternTemplates::key(block, mask, amount_m);
    if let Some(t) = scratch.templates.find(table, key) {
        scratch.current = t;
        return (mask, scratch.templates.entries[t].pushes);
    }
    // A new kind: its edges, summed edge by edge and kept.
    let (lo, hi) = scratch.bounds;
    scratch.delta.reset(lo, hi);
    let mut edges =
        EdgePass { sides, own, table, amount_m, delta: &mut scratch.delta, mask, pushes: 0 };
    edges.along::<0>();
    edges.along::<1>();
    edges.along::<2>();
    let pushes = edges.pushes;
    scratch.current = scratch.templates.keep(key, pushes, &scratch.delta);
    scratch.delta.clear();
    (mask, pushes)
}

/// The corner tests of one block.
struct CornerTests<'a> {
    around: &'a Neighbourhood<'a>,
    /// Per axis and side, the cell just inside the block and the one just outside.
    cells: [[[CellAt; 2]; 2]; 3],
    min: IVec3,
    n: i32,
}

impl CornerTests<'_> {
    /// The qualified-edge bits of the four edges along axis `A` (in [`EDGES`] order).
    #[inline(always)]
    fn along<const A: usize>(&self) -> u16 {
        let runs = self.around.runs_along::<A>(self.min[A], self.n);
        self.edge::<A, 0>(&runs)
            | self.edge::<A, 1>(&runs) << 1
            | self.edge::<A, 2>(&runs) << 2
            | self.edge::<A, 3>(&runs) << 3
    }

    /// Whether edge `K` of the four along axis `A` qualifies: the three quadrants around it
    /// other than the block's own are occupied along its whole length, each a run of n cells.
    #[inline(always)]
    fn edge<const A: usize, const K: usize>(&self, runs: &RunsAlong<'_, A>) -> u16 {
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        let (sp_i, sq_i) = (K >> 1, K & 1);
        let [inp, outp] = self.cells[p][sp_i];
        let [inq, outq] = self.cells[q][sq_i];
        (runs.occupied_at(outp, inq) && runs.occupied_at(inp, outq) && runs.occupied_at(outp, outq))
            as u16
    }
}

/// The pushes of the qualified edges, walked edge by edge.
struct EdgePass<'a> {
    sides: AxisSides,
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
        self.edge::<A, 0>();
        self.edge::<A, 1>();
        self.edge::<A, 2>();
        self.edge::<A, 3>();
    }

    /// Edge `K` (in [`EDGES`] order) of the four along axis `A`, if it qualified: its signs
    /// are constants.
    #[inline(always)]
    fn edge<const A: usize, const K: usize>(&mut self) {
        if self.mask & 1 << (A * 4 + K) == 0 {
            return;
        }
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        let (sp_i, sq_i) = (K >> 1, K & 1);
        let (sp, sq) = (1 - 2 * sp_i as i32, 1 - 2 * sq_i as i32);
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
    bones.update_box(lo, hi, Trigger::Destruction, |b, v| {
        let push = scratch.get(b);
        *v += push;
        push.length()
    });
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
/// clamped to `MaxBoneOffset`, each bone's sum first scaled by its multiplier in `grid`
/// (spec §2). Blocks of a rigid type (`uses_deformation = false`, or multiplier 0) move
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
    // A rigid block (multiplier 0) leaves no pattern; any other block's own multiplier does
    // not scale what it leaves: it has left the grid, so its bones take their surviving
    // owners' multipliers (spec §2).
    if config.block(block.kind).effective_multiplier() == 0.0 {
        return (0, 0, 0);
    }
    let max = config.bone_deformation.max_bone_offset_m;
    let amount = config.cube_grid_deformation.scale(block.size) * max;
    let (mask, pushes) = corner_pattern(grid, block, table, amount, scratch);
    let rd = &config.random_deformation;
    let (lo, hi) = scratch.own;
    let d = hi - lo + IVec3::ONE;
    let count = if rd.max_intensity > 0.0 { (d.x * d.y * d.z) as usize } else { 0 };
    if count > 0 {
        rng.accepted_draws(count, &mut scratch.draws);
    }
    // One pass adds the pattern and the random pass to storage and clamps each bone.
    let (lo, hi) = scratch.bounds;
    let mut sums = PatternSums::new(scratch, rd, amount, count > 0);
    bones.apply_sums(lo, hi, &mut sums, Trigger::Destruction, max, Some(grid));
    (mask, pushes, count as u32)
}

/// The sums a destruction adds to its bones, row by row: its pattern (a kept template) plus
/// the random pass (spec §4), whose draws are taken in (z, y, x) order over the block's own
/// bones.
struct PatternSums<'a> {
    pattern: &'a DeltaSnapshot,
    /// Lane of the box's first bone in its rows.
    off: usize,
    draws: &'a KeptDraws,
    /// Bit `r` set where row `r` of the box holds some of the block's own bones (none when
    /// there is no random pass). Own rows are taken in row order, so a row's draws follow
    /// those of the own rows before it.
    own_rows: u64,
    /// Own bones along x.
    own_len: isize,
    /// Lanes of the block's own bones in every row: `own_lanes.0 ..= own_lanes.1`.
    own_lanes: (f32x8, f32x8),
    own_lane_range: (usize, usize),
    u_lo: f32x8,
    u_span: f32x8,
    amount: f32x8,
}

impl<'a> PatternSums<'a> {
    fn new(
        scratch: &'a PatternScratch,
        rd: &RandomDeformationConfiguration,
        amount: f32,
        random: bool,
    ) -> Self {
        let (lo, hi) = scratch.bounds;
        let (own_lo, own_hi) = scratch.own;
        let x0 = lo.x & !7;
        let dims = hi - lo + IVec3::ONE;
        let own_dims = own_hi - own_lo + IVec3::ONE;
        let mut own_rows = 0u64;
        if random {
            // At most DELTA_MAX_DIM² = 49 rows.
            let run = (1u64 << own_dims.y) - 1;
            for z in own_lo.z..=own_hi.z {
                own_rows |= run << ((z - lo.z) * dims.y + own_lo.y - lo.y);
            }
        }
        let own_lane_range = ((own_lo.x - x0) as usize, (own_hi.x - x0) as usize);
        PatternSums {
            pattern: &scratch.templates.entries[scratch.current].sums,
            off: (lo.x - x0) as usize,
            draws: &scratch.draws,
            own_rows,
            own_len: own_dims.x as isize,
            own_lanes: (
                f32x8::splat(own_lane_range.0 as f32),
                f32x8::splat(own_lane_range.1 as f32),
            ),
            own_lane_range,
            u_lo: f32x8::splat(rd.min_intensity),
            u_span: f32x8::splat(rd.max_intensity - rd.min_intensity),
            amount: f32x8::splat(amount),
        }
    }
}

impl RowSums for PatternSums<'_> {
    #[inline(always)]
    fn row8(&mut self, r: usize, half: usize) -> [[f32; 8]; 4] {
        let pattern = self.pattern.row8(r, half, self.off);
        let r = r & 63;
        let (first_lane, last_lane) = self.own_lane_range;
        if self.own_rows >> r & 1 == 0 || last_lane < 8 * half || first_lane >= 8 * half + 8 {
            return pattern;
        }
        // Own rows before this one, each `own_len` draws; lane 0 of this half takes the draw
        // `8 · half − first_lane` places into the row's.
        let before = (self.own_rows & ((1u64 << r) - 1)).count_ones() as isize;
        let first = before * self.own_len + (8 * half) as isize - first_lane as isize;
        const LANES: f32x8 = f32x8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let lane = LANES + f32x8::splat((8 * half) as f32);
        let own = lane.cmp_ge(self.own_lanes.0) & lane.cmp_le(self.own_lanes.1);
        let [x, y, z, u] = directions8(self.draws.lanes8(first));
        let len = (self.u_lo + self.u_span * u) * self.amount;
        // Sums that start at +0.0 are never −0.0, so adding +0.0 outside the block's own
        // bones leaves the pattern's bits as they are.
        let add = [x * len, y * len, z * len, len].map(|v| own.blend(v, f32x8::ZERO));
        core::array::from_fn(|p| (f32x8::from(pattern[p]) + add[p]).to_array())
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::Rng;
    use rand_pcg::Pcg32;
    use std::collections::BTreeMap;

    /// Spec §3–§4 and §2 written plainly, one bone at a time: the qualified edges' pushes
    /// summed per bone in edge order, then each own bone's random push drawn in (z, y, x)
    /// order, then `v + s` clamped to `max` where the summed length is above 0.
    fn reference_destroy(
        grid: &BlockGrid,
        bones: &mut BoneStorage,
        block: &Block,
        config: &SimulationConfiguration,
        table: &CornerLookup,
        rng: &mut EventRng,
        moved: &mut BTreeMap<[i32; 3], f32>,
    ) {
        let max = config.bone_deformation.max_bone_offset_m;
        let amount = config.cube_grid_deformation.scale(block.size) * max;
        let mut sums: Vec<(IVec3, Vec3, f32)> = Vec::new();
        let mut add = |b: IVec3, v: Vec3, len: f32| match sums.iter_mut().find(|s| s.0 == b) {
            Some(s) => {
                s.1 += v;
                s.2 += len;
            }
            None => sums.push((b, Vec3::ZERO + v, 0.0 + len)),
        };
        for (edge, &(axis, ..)) in EDGES.iter().enumerate() {
            if !edge_qualifies(grid, block, edge) {
                continue;
            }
            let g = edge_geometry(block, edge);
            let [ic, ip, iq] =
                bone_intensities(table.0[g.position.0 as usize][g.position.1 as usize], g.position);
            let push = g.direction * amount;
            for plane in g.planes.0..=g.planes.1 {
                let along = IVec3::AXES[axis] * plane;
                for (b, i) in [(g.corner_bone, ic), (g.p_bone, ip), (g.q_bone, iq)] {
                    add(b + along, push * i, amount * i);
                }
            }
        }
        let rd = &config.random_deformation;
        if rd.max_intensity > 0.0 {
            let (lo, hi) = bone_range_of_block(block);
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        let (d, u) = rng.direction_and_unit();
                        let len =
                            (rd.min_intensity + (rd.max_intensity - rd.min_intensity) * u) * amount;
                        add(IVec3::new(x, y, z), d * len, len);
                    }
                }
            }
        }
        for (b, s, len) in sums {
            if len > 0.0 {
                let v = bones.get(b) + s;
                let l2 = v.x * v.x + v.y * v.y + v.z * v.z;
                let v = if l2 > max * max { v * (max / l2.sqrt()) } else { v };
                bones.set(b, v).unwrap();
                *moved.entry(b.to_array()).or_insert(0.0) += len;
            }
        }
    }

    fn bone_bits(bones: &BoneStorage) -> Vec<(IVec3, [u32; 3])> {
        // Bones stored but still +0.0 are left out: the two may allocate different chunks.
        bones
            .iter_stored()
            .map(|(b, v)| (b, v.to_array().map(f32::to_bits)))
            .filter(|(_, v)| *v != [0; 3])
            .collect()
    }

    #[test]
    fn a_destruction_adds_the_plain_pattern_and_random_pass_bit_for_bit() {
        // Mixed sizes at every cell alignment, negative coordinates, partly covered edges,
        // bones already moved (clamps), more kinds than the scratch keeps, a table and a
        // random range changed half-way: one shared scratch against the plain rules.
        let mut rand = Pcg32::new(7, 11);
        let mut config = SimulationConfiguration::standard();
        let mut grid = BlockGrid::new();
        let mut blocks = Vec::new();
        let mut place = |grid: &mut BlockGrid, min: IVec3, size: BlockSize| {
            let b = Block { min, size, kind: BlockKindId(0) };
            grid.insert(Entity::from_raw_u32(blocks.len() as u32 + 1).unwrap(), b).unwrap();
            blocks.push(b);
        };
        // 2.5 m slots from a corner at negative, unaligned cells, each a 2.5 m block, 125
        // half-metre blocks or empty; beside them 1 m blocks one cell off the lattice.
        for k in 0..64 {
            let slot = IVec3::new(-23, -17, -31) + IVec3::new(k % 4, k / 4 % 4, k / 16) * 10;
            match rand.next_u32() % 10 {
                0..6 => place(&mut grid, slot, BlockSize::TwoAndHalf),
                6..9 => {
                    for c in 0..125 {
                        let o = IVec3::new(c % 5, c / 5 % 5, c / 25) * 2;
                        place(&mut grid, slot + o, BlockSize::Half);
                    }
                }
                _ => {}
            }
        }
        for k in 0..125 {
            if !rand.next_u32().is_multiple_of(7) {
                let min = IVec3::new(17, -17, -31) + IVec3::new(k % 5, k / 5 % 5, k / 25) * 4;
                place(&mut grid, min, BlockSize::One);
            }
        }
        // Beyond them, a solid region: every size at random cells (every alignment modulo 4,
        // boxes starting in either half of a chunk row), largest first where they fit, the
        // rest filled with 0.25 m blocks.
        let (region, side) = (IVec3::new(40, -60, -20), 28);
        for (size, tries) in
            [(BlockSize::TwoAndHalf, 40), (BlockSize::One, 100), (BlockSize::Half, 400)]
        {
            for _ in 0..tries {
                let r =
                    |rand: &mut Pcg32| (rand.next_u32() % (side - size.cells() + 1) as u32) as i32;
                let min = region + IVec3::new(r(&mut rand), r(&mut rand), r(&mut rand));
                if grid.check_free(&Block { min, size, kind: BlockKindId(0) }).is_ok() {
                    place(&mut grid, min, size);
                }
            }
        }
        for c in 0..side * side * side {
            let min = region + IVec3::new(c % side, c / side % side, c / (side * side));
            if !grid.is_occupied(min) {
                place(&mut grid, min, BlockSize::Quarter);
            }
        }
        // Every large block, a quarter of the slots' 0.5 m ones, all of the region's and a 16th
        // of its 0.25 m ones, in a shuffled order.
        let mut victims: Vec<Block> = blocks
            .iter()
            .copied()
            .filter(|b| match b.size {
                BlockSize::Half => b.min.x >= 40 || rand.next_u32().is_multiple_of(4),
                BlockSize::Quarter => rand.next_u32().is_multiple_of(16),
                _ => true,
            })
            .collect();
        for i in (1..victims.len()).rev() {
            victims.swap(i, rand.next_u32() as usize % (i + 1));
        }
        let mut fast = BoneStorage::new();
        for b in &blocks {
            fast.ensure_block(b).unwrap();
        }
        for (i, (b, _)) in fast.clone().iter_stored().enumerate() {
            if i % 3 == 0 {
                let k = (i % 17) as f32 * 0.06;
                fast.set(b, Vec3::new(k, -0.5 * k, 0.25)).unwrap();
            }
        }
        let mut plain = fast.clone();
        let mut moved = BTreeMap::new();
        let mut scratch = PatternScratch::default();
        let mut kinds = Vec::new();
        for (i, b) in victims.iter().enumerate() {
            if i == victims.len() / 2 {
                for e in &mut config.cube_grid_deformation.corner_deformation_intensities {
                    e.intensities.closer_bone_intensity *= 0.75;
                }
                config.random_deformation.max_intensity = 0.3;
            }
            if i == victims.len() * 3 / 4 {
                config.random_deformation.max_intensity = 0.0;
            }
            let table = config.cube_grid_deformation.lookup();
            let mut r1 = destruction_rng(5, i as u64, GridId(0), b);
            let mut r2 = destruction_rng(5, i as u64, GridId(0), b);
            let (mask, ..) =
                destroy_block_bones(&grid, &mut fast, b, &config, &table, &mut r1, &mut scratch);
            let kind = (b.size, b.min & 3, mask);
            if !kinds.contains(&kind) {
                kinds.push(kind);
            }
            reference_destroy(&grid, &mut plain, b, &config, &table, &mut r2, &mut moved);
            if i % 5 == 0 {
                grid.remove(b.min);
            }
        }
        assert!(bone_bits(&fast) == bone_bits(&plain), "a bone differs");
        for (b, _) in fast.iter_stored() {
            let c = fast.cause(b);
            let want = moved.get(&b.to_array()).copied();
            assert_eq!(c.last, want.map(|_| Trigger::Destruction), "{b}");
            assert_eq!(
                c.moved_m[Trigger::Destruction.lane()].to_bits(),
                want.unwrap_or(0.0).to_bits(),
                "{b}"
            );
        }
        assert!(moved.len() > 1000, "{}", moved.len());
        assert!(kinds.len() > 3 * TEMPLATES, "{} kinds", kinds.len());
        assert!(kinds.iter().filter(|k| k.2 != 0 && k.2 != 0xfff).count() > TEMPLATES);
        let missing: Vec<_> = BlockSize::ALL
            .into_iter()
            .flat_map(|size| (0..4).map(move |a| (size, a)))
            .filter(|&(size, a)| !kinds.iter().any(|k| k.0 == size && k.1.x == a && k.2 != 0))
            .collect();
        assert!(
            missing.is_empty(),
            "no edge qualified for (size, cells mod 4 along x): {missing:?}"
        );
    }
}
