//! The corner tests (spec §3.2) and the pushes of the edges that pass them (spec §3.3–§3.4).

use super::geometry::{
    AxisSides, EDGES, Edge, axis, bone_intensities, edge_direction, edge_geometry,
};
use super::templates::{PatternScratch, PatternTemplates};
use dentlab_components::prelude::*;
use glam::IVec3;

/// The corner test (spec §3.2): the three quadrants around the edge other than the block's
/// own are occupied along the edge's whole length.
pub fn edge_qualifies(grid: &BlockGrid, block: &Block, edge: usize) -> bool {
    edge_qualifies_at(grid, block, edge, edge_geometry(block, edge).corner)
}

#[inline]
fn edge_qualifies_at(grid: &BlockGrid, block: &Block, edge: usize, (cp, cq): (i32, i32)) -> bool {
    let Edge { axis: a, p, q, side_p: sp, side_q: sq } = EDGES[edge];
    let n = block.size.cells();
    // The cell next to the edge in quadrant (tp, tq) along p/q.
    let cell = |t: i32, c: i32| if t > 0 { c } else { c - 1 };
    [(-sp, sq), (sp, -sq), (-sp, -sq)].into_iter().all(|(tp, tq)| {
        let start = axis(a) * block.min[a] + axis(p) * cell(tp, cp) + axis(q) * cell(tq, cq);
        grid.run_occupied(start, a, n)
    })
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
    let block_bones = bone_range_of_block(block);
    let sides = AxisSides::of(block);
    scratch.reset(block_bones, &sides);
    let n = block.size.cells();
    let around = grid.neighbourhood(block.min - IVec3::ONE, block.min + IVec3::splat(n));
    // The cells just inside and just outside each face, as the view addresses them.
    let cells = core::array::from_fn(|i| {
        core::array::from_fn(|side| {
            [
                around.coord_along(i, sides.in_cell[i][side]),
                around.coord_along(i, sides.out_cell[i][side]),
            ]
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
    let mut edges = EdgePass {
        sides,
        block_bones,
        table,
        amount_m,
        delta: &mut scratch.delta,
        mask,
        pushes: 0,
    };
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
    cells: [[[NeighbourhoodCoord; 2]; 2]; 3],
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
    /// The block's own bones (its bone range, spec §1).
    block_bones: (IVec3, IVec3),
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
        let planes = self.block_bones.1[A] - self.block_bones.0[A] + 1;
        let mut c = self.block_bones.0;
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
