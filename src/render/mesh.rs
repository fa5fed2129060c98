//! Face lists: the visible faces of a grid's blocks, cut at the bone lattice.
//!
//! Built on the CPU when blocks change, never per frame. Each entry is one [`FaceQuad`]: an
//! axis-aligned rectangle of a block face that lies inside one lattice cell, so the vertex
//! shader's trilinear deformation bends a 2.5 m face at every bone it crosses while a 1 m face
//! between bones stays one quad. A piece whose cells are all covered by neighbouring blocks is
//! not emitted.

use bytemuck::{Pod, Zeroable};
use dentlab_components::bones::CELLS_PER_BONE;
use dentlab_components::{Block, BlockGrid};
use glam::IVec3;
use std::collections::{BTreeMap, BTreeSet};

/// One quad of a block face, as the GPU reads it (an instance: 20 bytes).
///
/// `origin` is the quad's minimum corner in cells, on the face plane. `packed` holds, from bit
/// 0: face (3 bits: `axis·2 + positive`), extent along the face's first tangent `du` and second
/// `dv` (4 bits each, cells), the quad's offset inside the block face `u0`, `v0` (4 bits each),
/// the block edge `n` (4 bits, cells) and the texture layer (9 bits). The tangents of a face on
/// axis `a` are axes `(a+1) % 3` and `(a+2) % 3`.
///
/// `edges` marks where a neighbouring face has a vertex inside one of this quad's edges (a
/// T-junction, which would leave pixel cracks): one nibble per edge — the edge at `v = 0`, at
/// `u = du`, at `v = dv`, at `u = 0` — whose bit `i` is a vertex `i + 1` cells from the edge's
/// low end. A quad with marks is *split*: drawn as a fan from its centre through every marked
/// vertex, so both faces share exactly the same vertices.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct FaceQuad {
    /// Minimum corner in cells.
    pub origin: [i32; 3],
    /// Face, extents, offsets, block edge, layer (see the type's docs).
    pub packed: u32,
    /// Extra edge vertices (see the type's docs); 0 for a plain quad.
    pub edges: u32,
}

/// Highest texture layer a quad can name.
pub const MAX_LAYER: u32 = (1 << 9) - 1;

impl FaceQuad {
    /// Packs a quad. Panics (debug) when a field does not fit.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        origin: IVec3,
        face: u32,
        du: u32,
        dv: u32,
        u0: u32,
        v0: u32,
        n: u32,
        layer: u32,
    ) -> Self {
        debug_assert!(face < 6 && du <= 15 && dv <= 15 && u0 <= 15 && v0 <= 15 && n <= 15);
        debug_assert!(layer <= MAX_LAYER);
        let packed = face | du << 3 | dv << 7 | u0 << 11 | v0 << 15 | n << 19 | layer << 23;
        Self { origin: origin.to_array(), packed, edges: 0 }
    }

    /// The face: `axis·2 + 1` for the face looking up the axis, `axis·2` for down.
    pub fn face(&self) -> u32 {
        self.packed & 7
    }

    /// Extents `(du, dv)` in cells.
    pub fn extent(&self) -> (u32, u32) {
        ((self.packed >> 3) & 15, (self.packed >> 7) & 15)
    }

    /// Texture layer.
    pub fn layer(&self) -> u32 {
        self.packed >> 23
    }

    /// Whether the quad has extra edge vertices (drawn as a fan).
    pub fn is_split(&self) -> bool {
        self.edges != 0
    }

    /// The four corners in cells, in (u, v) order (0,0), (1,0), (0,1), (1,1).
    pub fn corners(&self) -> [IVec3; 4] {
        let a = (self.face() >> 1) as usize;
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        let (du, dv) = self.extent();
        let o = IVec3::from_array(self.origin);
        let mut eu = IVec3::ZERO;
        eu[u] = du as i32;
        let mut ev = IVec3::ZERO;
        ev[v] = dv as i32;
        [o, o + eu, o + ev, o + eu + ev]
    }
}

/// Cut points of `[lo, hi)` at the lattice lines strictly inside it, with both ends.
fn cuts(lo: i32, hi: i32) -> Vec<i32> {
    let mut v = vec![lo];
    let mut c = (lo.div_euclid(CELLS_PER_BONE) + 1) * CELLS_PER_BONE;
    while c < hi {
        v.push(c);
        c += CELLS_PER_BONE;
    }
    v.push(hi);
    v
}

/// Appends the visible quads of `block` to `out`; `layer` is its texture layer.
pub fn block_quads(grid: &BlockGrid, block: &Block, layer: u32, out: &mut Vec<FaceQuad>) {
    block_faces(grid, block, Look { layer, model: None }, out, &mut Vec::new());
}

/// How a block is drawn: its texture layer and its model, if it has one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Look {
    /// Texture layer of its type.
    pub layer: u32,
    /// Index of its model in the renderer's model set; `None`: the unit cube (face quads).
    pub model: Option<u16>,
}

/// A face of a block drawn by its model: the face is wholly exposed (no cell outside it is
/// occupied). Orders by what the renderer draws together — model, size, alignment, face — then
/// by place.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct ModelFace {
    /// The model's index.
    pub model: u16,
    /// The block's edge in cells.
    pub cells: u8,
    /// The block's alignment ([`super::model_split::alignment`]).
    pub align: [u8; 3],
    /// The face: `axis·2 + positive`.
    pub face: u8,
    /// Where neighbours' block ends lie inside the face's four box edges (the edge at
    /// `v = 0`, at `u = n`, at `v = n`, at `u = 0`; bit `i`: `i + 1` cells from the edge's low
    /// end; lattice points, where every face has a vertex, left out): the model gets a vertex
    /// there, as a face quad gets its T-junction marks.
    pub marks: [u16; 4],
    /// The block's minimum cell.
    pub origin: [i32; 3],
    /// Texture layer of its type.
    pub layer: u32,
}

/// Whether no cell just outside face (`axis`, `positive`) of `block` is occupied.
fn face_exposed(grid: &BlockGrid, block: &Block, axis: usize, positive: bool) -> bool {
    let n = block.size.cells();
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut c = block.min;
    c[axis] = if positive { block.min[axis] + n } else { block.min[axis] - 1 };
    for dv in 0..n {
        for du in 0..n {
            c[u] = block.min[u] + du;
            c[v] = block.min[v] + dv;
            if grid.is_occupied(c) {
                return false;
            }
        }
    }
    true
}

/// The marks of a model face's four box edges ([`ModelFace::marks`]).
fn model_face_marks(grid: &BlockGrid, block: &Block, axis: usize, positive: bool) -> [u16; 4] {
    let n = block.size.cells();
    let lo = block.min;
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let plane = if positive { lo[axis] + n } else { lo[axis] };
    let (inside, outside) = if positive { (plane - 1, plane) } else { (plane, plane - 1) };
    let layers = [inside, outside];
    let (su, sv) = ((lo[u], lo[u] + n), (lo[v], lo[v] + n));
    let raw = [
        (t_junctions(grid, axis, layers, u, su, v, (lo[v] - 1, lo[v])), u),
        (t_junctions(grid, axis, layers, v, sv, u, (lo[u] + n, lo[u] + n - 1)), v),
        (t_junctions(grid, axis, layers, u, su, v, (lo[v] + n, lo[v] + n - 1)), u),
        (t_junctions(grid, axis, layers, v, sv, u, (lo[u] - 1, lo[u])), v),
    ];
    raw.map(|(mask, e)| {
        // Lattice points are vertices of every face already (models are cut there).
        let mut m = mask;
        for i in 0..n - 1 {
            if (lo[e] + i + 1).rem_euclid(CELLS_PER_BONE) == 0 {
                m &= !(1 << i);
            }
        }
        m as u16
    })
}

/// Appends the visible faces of `block`: quads to `quads`, and for a block with a model, its
/// wholly exposed faces to `models` (those get no quads).
pub fn block_faces(
    grid: &BlockGrid,
    block: &Block,
    look: Look,
    quads: &mut Vec<FaceQuad>,
    models: &mut Vec<ModelFace>,
) {
    let layer = look.layer;
    let out = quads;
    let n = block.size.cells();
    let lo = block.min;
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let cu = cuts(lo[u], lo[u] + n);
        let cv = cuts(lo[v], lo[v] + n);
        for positive in [false, true] {
            if let Some(model) = look.model
                && face_exposed(grid, block, axis, positive)
            {
                models.push(ModelFace {
                    model,
                    cells: n as u8,
                    align: super::model_split::alignment(lo, n),
                    face: (axis * 2) as u8 + positive as u8,
                    marks: model_face_marks(grid, block, axis, positive),
                    origin: lo.to_array(),
                    layer,
                });
                continue;
            }
            let plane = if positive { lo[axis] + n } else { lo[axis] };
            // The layer of cells just outside the face.
            let outside = if positive { plane } else { plane - 1 };
            for wv in cv.windows(2) {
                for wu in cu.windows(2) {
                    let (u0, u1, v0, v1) = (wu[0], wu[1], wv[0], wv[1]);
                    // Covered when every row of outside cells along u is occupied.
                    let covered = (v0..v1).all(|y| {
                        let mut start = IVec3::ZERO;
                        start[axis] = outside;
                        start[u] = u0;
                        start[v] = y;
                        grid.run_occupied(start, u, u1 - u0)
                    });
                    if covered {
                        continue;
                    }
                    let mut origin = IVec3::ZERO;
                    origin[axis] = plane;
                    origin[u] = u0;
                    origin[v] = v0;
                    let inside = if positive { plane - 1 } else { plane };
                    let layers = [inside, outside];
                    // Edges on the block's boundary may meet a neighbour's vertices (edges
                    // between two pieces of this face are cut alike on both sides).
                    let mut edges = 0;
                    if v0 == lo[v] {
                        edges |= t_junctions(grid, axis, layers, u, (u0, u1), v, (v0 - 1, v0));
                    }
                    if u1 == lo[u] + n {
                        edges |= t_junctions(grid, axis, layers, v, (v0, v1), u, (u1, u1 - 1)) << 4;
                    }
                    if v1 == lo[v] + n {
                        edges |= t_junctions(grid, axis, layers, u, (u0, u1), v, (v1, v1 - 1)) << 8;
                    }
                    if u0 == lo[u] {
                        edges |=
                            t_junctions(grid, axis, layers, v, (v0, v1), u, (u0 - 1, u0)) << 12;
                    }
                    let mut q = FaceQuad::new(
                        origin,
                        (axis * 2) as u32 + positive as u32,
                        (u1 - u0) as u32,
                        (v1 - v0) as u32,
                        (u0 - lo[u]) as u32,
                        (v0 - lo[v]) as u32,
                        n as u32,
                        layer,
                    );
                    q.edges = edges;
                    out.push(q);
                }
            }
        }
    }
}

/// The vertices of other blocks' faces inside a face edge that runs along axis `e` over cells
/// `span` (on the face's `axis` plane), as a nibble (bit `i`: `span.0 + i + 1`): the ends of
/// the blocks that fall strictly inside `span`, among the three cell rows that meet the edge
/// besides the face's own: across the edge (`w = rows.0` on axis `w`) in the face's inside
/// and outside layers (`layers`), and on the face's near side (`w = rows.1`) in the outside
/// layer — a block standing on the face flush with its edge. Every face is cut at the lattice
/// lines and each edge lies within one lattice cell, so block ends are the only such vertices.
fn t_junctions(
    grid: &BlockGrid,
    axis: usize,
    layers: [i32; 2],
    e: usize,
    span: (i32, i32),
    w: usize,
    rows: (i32, i32),
) -> u32 {
    let mut mask = 0;
    if span.1 - span.0 < 2 {
        return mask;
    }
    let mut c = IVec3::ZERO;
    for (layer, w_at) in [(layers[0], rows.0), (layers[1], rows.0), (layers[1], rows.1)] {
        c[w] = w_at;
        c[axis] = layer;
        for x in span.0..span.1 {
            c[e] = x;
            if let Some((_, b)) = grid.block_at(c) {
                for end in [b.min[e], b.min[e] + b.size.cells()] {
                    if end > span.0 && end < span.1 {
                        mask |= 1 << (end - span.0 - 1);
                    }
                }
            }
        }
    }
    mask
}

/// Edge of a face-list region in cells (4 m): face lists are kept and rebuilt region by region.
pub const REGION_CELLS: i32 = 16;

/// A region's key: its coordinates in (z, y, x) order, so keys sort canonically.
fn region_key(min: IVec3) -> [i32; 3] {
    let r = min.div_euclid(IVec3::splat(REGION_CELLS));
    [r.z, r.y, r.x]
}

/// The face list of one region: the quads of the blocks whose minimum cell lies in it.
#[derive(Clone, Debug, Default)]
struct Region {
    /// Its blocks, in (z, y, x) order of their minimum cells.
    blocks: Vec<Block>,
    /// Each block's quads, beside it.
    quads: Vec<Vec<FaceQuad>>,
    /// Each block's faces drawn by its model, beside it.
    models: Vec<Vec<ModelFace>>,
}

impl Region {
    /// The block `b`'s place in the list, or where it would go.
    fn find(&self, b: &Block) -> Result<usize, usize> {
        self.blocks.binary_search_by_key(&block_order(b), block_order)
    }
}

/// Where a block sorts within its region: (z, y, x) of its minimum cell.
fn block_order(b: &Block) -> [i32; 3] {
    [b.min.z, b.min.y, b.min.x]
}

/// A grid's face list, kept per block and region (16³ cells) so that a change of blocks
/// rebuilds only the blocks around it: a block's faces, culling and T-junction marks depend
/// only on blocks within one cell of it.
///
/// Brought up to date from the grid's change log ([`BlockGrid::changes`]) where it holds
/// every change since the last update: the blocks that came and went are put into or taken
/// out of their regions' lists, and only the blocks that now cover a cell within one cell of
/// them are rebuilt — work bounded by the blocks that changed, not by the grid. Otherwise
/// (the first update, a log that has moved on, another grid) every block is sorted into its
/// region, and the regions whose blocks differ, and their 26 neighbours (no block reaches
/// further than 10 cells past its region), are rebuilt.
#[derive(Clone, Debug, Default)]
pub struct FaceCache {
    regions: BTreeMap<[i32; 3], Region>,
    /// The change log and generation the lists were last brought up to.
    seen: Option<(u64, u64)>,
}

impl FaceCache {
    /// Brings the lists up to date with `grid`; returns how many blocks' quads were rebuilt.
    /// `layer_of` gives a block's texture layer.
    pub fn update(&mut self, grid: &BlockGrid, layer_of: impl Fn(&Block) -> u32) -> usize {
        self.update_looks(grid, |b| Look { layer: layer_of(b), model: None })
    }

    /// [`Self::update`] for blocks that may have models: `look_of` gives a block's look.
    pub fn update_looks(&mut self, grid: &BlockGrid, layer_of: impl Fn(&Block) -> Look) -> usize {
        let log = grid.changes();
        let now = Some((log.id(), grid.generation()));
        if self.seen == now {
            return 0;
        }
        let from_log = self
            .seen
            .and_then(|(id, seen)| log.since(id, seen))
            .and_then(|changes| self.apply(grid, changes, &layer_of));
        let rebuilt = match from_log {
            Some(n) => n,
            None => self.update_from_blocks(grid, &layer_of),
        };
        self.seen = now;
        rebuilt
    }

    /// Puts the blocks that came into their regions' lists, takes out those that went, and
    /// rebuilds the blocks now covering a cell within one cell of either. Returns the blocks
    /// rebuilt, or `None` (the lists left for the caller to start over from) where a change
    /// does not fit what is kept.
    fn apply<'a>(
        &mut self,
        grid: &BlockGrid,
        changes: impl Iterator<Item = &'a dentlab_components::changes::BlockChange>,
        layer_of: &impl Fn(&Block) -> Look,
    ) -> Option<usize> {
        let mut near: Vec<(IVec3, IVec3)> = Vec::new();
        let mut emptied = BTreeSet::new();
        for c in changes {
            let b = c.block;
            let k = region_key(b.min);
            let r = self.regions.entry(k).or_default();
            match (r.find(&b), c.inserted) {
                (Err(i), true) => {
                    r.blocks.insert(i, b);
                    r.quads.insert(i, Vec::new());
                    r.models.insert(i, Vec::new());
                }
                (Ok(i), false) if r.blocks[i] == b => {
                    r.blocks.remove(i);
                    r.quads.remove(i);
                    r.models.remove(i);
                }
                _ => return None,
            }
            if r.blocks.is_empty() {
                emptied.insert(k);
            }
            near.push((b.min - IVec3::ONE, b.max_exclusive() + IVec3::ONE));
        }
        for k in emptied {
            if self.regions.get(&k).is_some_and(|r| r.blocks.is_empty()) {
                self.regions.remove(&k);
            }
        }
        // The blocks there now, each once, in canonical order.
        let mut todo: BTreeSet<([i32; 3], [i32; 3])> = BTreeSet::new();
        for (lo, hi) in near {
            for z in lo.z..hi.z {
                for y in lo.y..hi.y {
                    let mut x = lo.x;
                    while x < hi.x {
                        match grid.block_at(IVec3::new(x, y, z)) {
                            Some((_, b)) => {
                                todo.insert((region_key(b.min), block_order(&b)));
                                x = b.max_exclusive().x;
                            }
                            None => x += 1,
                        }
                    }
                }
            }
        }
        let rebuilt = todo.len();
        for (k, order) in todo {
            let r = self.regions.get_mut(&k)?;
            let i = r.blocks.binary_search_by_key(&order, block_order).ok()?;
            let b = r.blocks[i];
            r.quads[i].clear();
            r.models[i].clear();
            block_faces(grid, &b, layer_of(&b), &mut r.quads[i], &mut r.models[i]);
        }
        Some(rebuilt)
    }

    /// Rebuilds every block of the regions `keys` (and drops the regions left empty);
    /// returns the blocks rebuilt.
    fn rebuild(
        &mut self,
        grid: &BlockGrid,
        keys: &BTreeSet<[i32; 3]>,
        layer_of: &impl Fn(&Block) -> Look,
    ) -> usize {
        let mut rebuilt = 0;
        for k in keys {
            let Some(r) = self.regions.get_mut(k) else { continue };
            if r.blocks.is_empty() {
                self.regions.remove(k);
                continue;
            }
            r.quads.resize(r.blocks.len(), Vec::new());
            r.models.resize(r.blocks.len(), Vec::new());
            for ((b, q), m) in r.blocks.iter().zip(&mut r.quads).zip(&mut r.models) {
                q.clear();
                m.clear();
                block_faces(grid, b, layer_of(b), q, m);
            }
            rebuilt += r.blocks.len();
        }
        rebuilt
    }

    /// [`Self::update`] from every block of the grid.
    fn update_from_blocks(
        &mut self,
        grid: &BlockGrid,
        layer_of: &impl Fn(&Block) -> Look,
    ) -> usize {
        let mut blocks: Vec<([i32; 3], Block)> =
            grid.blocks().map(|(_, b)| (region_key(b.min), b)).collect();
        blocks.sort_by_key(|(k, b)| (*k, block_order(b)));
        // Runs of blocks per region, and which regions differ from what is kept.
        let mut runs: BTreeMap<[i32; 3], (usize, usize)> = BTreeMap::new();
        let mut i = 0;
        while i < blocks.len() {
            let k = blocks[i].0;
            let j = i + blocks[i..].iter().take_while(|(kk, _)| *kk == k).count();
            runs.insert(k, (i, j));
            i = j;
        }
        let only: Vec<Block> = blocks.iter().map(|(_, b)| *b).collect();
        let mut changed: BTreeSet<[i32; 3]> = BTreeSet::new();
        for (k, &(i, j)) in &runs {
            if self.regions.get(k).is_none_or(|r| r.blocks != only[i..j]) {
                changed.insert(*k);
            }
        }
        changed.extend(self.regions.keys().filter(|k| !runs.contains_key(*k)));
        let mut rebuild: BTreeSet<[i32; 3]> = BTreeSet::new();
        for k in &changed {
            for d in 0..27 {
                let n = [k[0] + d / 9 - 1, k[1] + d / 3 % 3 - 1, k[2] + d % 3 - 1];
                if runs.contains_key(&n) {
                    rebuild.insert(n);
                }
            }
        }
        self.regions.retain(|k, _| runs.contains_key(k));
        for k in &rebuild {
            let (i, j) = runs[k];
            let r = self.regions.entry(*k).or_default();
            r.blocks = only[i..j].to_vec();
        }
        self.rebuild(grid, &rebuild, layer_of)
    }

    /// The whole list: plain quads of every region in canonical order, then split ones (the
    /// renderer draws each kind with one instanced call).
    pub fn quads(&self) -> Vec<FaceQuad> {
        let n = self.regions.values().flat_map(|r| &r.quads).map(Vec::len).sum();
        let mut out = Vec::with_capacity(n);
        for split in [false, true] {
            for r in self.regions.values() {
                out.extend(r.quads.iter().flatten().filter(|q| q.is_split() == split));
            }
        }
        out
    }

    /// Every face drawn by a model, sorted as [`ModelFace`] orders (grouped for drawing).
    pub fn model_faces(&self) -> Vec<ModelFace> {
        let mut out: Vec<ModelFace> =
            self.regions.values().flat_map(|r| &r.models).flatten().copied().collect();
        out.sort_unstable();
        out
    }
}

/// Every visible quad of a grid, built from scratch: regions in canonical order, blocks in
/// (z, y, x) order of their minimum cells within each, so the list — and so the picture —
/// does not depend on entity ids or on the history of changes; plain quads first, then split
/// ones. `layer_of` gives a block's texture layer.
pub fn grid_quads(grid: &BlockGrid, layer_of: impl Fn(&Block) -> u32) -> Vec<FaceQuad> {
    let mut cache = FaceCache::default();
    cache.update(grid, layer_of);
    cache.quads()
}

/// Bounding box of a grid's blocks in cells, `(min, max_exclusive)`; `None` when empty.
pub fn grid_cell_bounds(grid: &BlockGrid) -> Option<(IVec3, IVec3)> {
    grid.blocks().fold(None, |acc, (_, b)| {
        let (lo, hi) = (b.min, b.max_exclusive());
        Some(match acc {
            None => (lo, hi),
            Some((a, c)) => (a.min(lo), c.max(hi)),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dentlab_components::{BlockKindId, BlockSize};

    fn grid_of(blocks: &[(IVec3, BlockSize)]) -> BlockGrid {
        let mut world = bevy_ecs::world::World::new();
        let mut g = BlockGrid::new();
        for &(min, size) in blocks {
            let e = world.spawn_empty().id();
            g.insert(e, Block { min, size, kind: BlockKindId(0) }).unwrap();
        }
        g
    }

    #[test]
    fn a_lone_1m_block_on_the_lattice_is_six_quads() {
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One)]);
        assert_eq!(grid_quads(&g, |_| 0).len(), 6);
    }

    #[test]
    fn a_2_5m_face_is_cut_at_every_lattice_line_it_crosses() {
        // Cells 0..10 cross lines 4 and 8: three pieces a side, nine a face.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::TwoAndHalf)]);
        let q = grid_quads(&g, |_| 0);
        assert_eq!(q.len(), 54);
        let extents: Vec<u32> = q.iter().filter(|q| q.face() == 1).map(|q| q.extent().0).collect();
        assert_eq!(extents, [4, 4, 2, 4, 4, 2, 4, 4, 2]);
        // A padded 0.5 m block straddling a lattice line is cut too.
        let g = grid_of(&[(IVec3::splat(3), BlockSize::Half)]);
        assert_eq!(grid_quads(&g, |_| 0).len(), 6 * 4);
    }

    #[test]
    fn faces_between_touching_blocks_are_culled() {
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::One)]);
        let q = grid_quads(&g, |_| 0);
        assert_eq!(q.len(), 10);
        // A 1 m face half covered by a 0.5 m block stays.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::Half)]);
        let q = grid_quads(&g, |_| 0);
        assert_eq!(q.iter().filter(|q| q.face() == 1 && q.origin[0] == 4).count(), 1);
    }

    #[test]
    fn faces_meeting_smaller_or_offset_neighbours_are_split() {
        // Two aligned 1 m blocks: no T-junction anywhere.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::One)]);
        assert!(grid_quads(&g, |_| 0).iter().all(|q| !q.is_split()));
        // A 0.5 m block beside a 1 m one: the 1 m faces along the shared edges get a vertex
        // where the small block ends (2 cells up: bit 1), the small block's own faces none.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::Half)]);
        let q = grid_quads(&g, |_| 0);
        let front = q.iter().find(|q| q.face() == 2 && q.origin[0] < 4).unwrap();
        // The -y face's tangents are (z, x): the edge at x = 4 is `v = dv`, the third nibble.
        assert_eq!(front.edges, 0b10 << 8, "{front:?}");
        // The 1 m block's +x face (origin x = 4) is partly covered by the small block standing
        // on it flush with its y = 0 and z = 0 edges: those edges hold the small block's
        // corner 2 cells in (first and fourth nibbles).
        let side = q.iter().find(|q| q.face() == 1 && q.origin[0] == 4).unwrap();
        assert_eq!(side.edges, 0b10 | 0b10 << 12, "{side:?}");
        let small = |q: &&FaceQuad| q.origin[0] >= 4 && !(q.face() == 1 && q.origin[0] == 4);
        assert!(q.iter().filter(small).all(|q| !q.is_split()));
        // Plain quads come first.
        assert!(q.windows(2).all(|w| w[0].is_split() <= w[1].is_split()));
        // Same size, offset by half a block: the lower block's edge holds the other's corner;
        // the offset block is cut at the lattice line level with the lower one's top.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 2), BlockSize::One)]);
        let q = grid_quads(&g, |_| 0);
        assert!(q.iter().any(|q| q.is_split() && q.origin[0] < 4));
        // The lower block's +x face (origin x = 4) holds the other's corner on its y = 0 and
        // y = 4 edges; the offset block's own faces hold nothing.
        assert!(q.iter().any(|q| q.is_split() && q.face() == 1 && q.origin[0] == 4));
        assert!(q.iter().filter(small).all(|q| !q.is_split()));
    }

    #[test]
    fn a_block_standing_flush_with_a_face_edge_marks_its_end_on_that_edge() {
        // A 0.5 m block on the top of a 1 m block, flush with its −x and −y edges: the top
        // face is partly covered, so it is drawn, and its edges at y = 0 (first nibble, along
        // x) and x = 0 (fourth nibble, along y) hold the small block's corner 2 cells in.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(0, 0, 4), BlockSize::Half)]);
        let q = grid_quads(&g, |_| 0);
        let top = q.iter().find(|q| q.face() == 5 && q.origin[2] == 4).unwrap();
        assert_eq!(top.edges, 0b10 | 0b10 << 12, "{top:?}");
    }

    #[test]
    fn a_solid_cube_shows_only_its_surface() {
        let mut blocks = Vec::new();
        for z in 0..4 {
            for y in 0..4 {
                for x in 0..4 {
                    blocks.push((IVec3::new(x, y, z) * 4, BlockSize::One));
                }
            }
        }
        let g = grid_of(&blocks);
        assert_eq!(grid_quads(&g, |_| 0).len(), 6 * 16);
    }

    #[test]
    fn an_updated_cache_equals_a_fresh_build_and_rebuilds_only_nearby_blocks() {
        let mut blocks = Vec::new();
        for z in 0..3 {
            for y in 0..24 {
                for x in 0..24 {
                    blocks.push((IVec3::new(x, y, z) * 4, BlockSize::One));
                }
            }
        }
        // Mixed sizes: a 2.5 m block reaching into the next region, 0.5 m blocks beside it.
        blocks.push((IVec3::new(12, 0, 12), BlockSize::TwoAndHalf));
        blocks.push((IVec3::new(22, 0, 12), BlockSize::Half));
        let mut g = grid_of(&blocks);
        let mut cache = FaceCache::default();
        // 3 · 24 · 24 one-metre blocks and the two others.
        assert_eq!(cache.update(&g, |_| 0), 1730, "the first update builds every block");
        assert_eq!(cache.update(&g, |_| 0), 0, "nothing changed");
        // Remove blocks in two places, as destructions do.
        for min in [IVec3::new(40, 40, 4), IVec3::new(12, 0, 12), IVec3::new(8, 4, 8)] {
            g.remove(min).unwrap();
        }
        let rebuilt = cache.update(&g, |_| 0);
        // Within one cell of a removed one-metre block: at most its 26 neighbours; of the
        // 2.5 m block (12³ cells): at most 4 × 4 one-metre blocks under it and the 0.5 m one.
        assert!(rebuilt > 0 && rebuilt <= 26 + 26 + 17, "{rebuilt} blocks rebuilt");
        assert_eq!(cache.quads(), grid_quads(&g, |_| 0));
    }

    #[test]
    fn a_cache_behind_the_change_log_or_on_another_grid_starts_over() {
        let blocks: Vec<(IVec3, BlockSize)> =
            (0..8).map(|x| (IVec3::new(x * 4, 0, 0), BlockSize::One)).collect();
        let mut g = grid_of(&blocks);
        let mut cache = FaceCache::default();
        assert_eq!(cache.update(&g, |_| 0), 8);
        // More changes than the log keeps (the last, a block gone): the cache cannot follow
        // it and rebuilds from the blocks (the regions whose blocks differ and their
        // neighbours: the 7 blocks left, in two regions).
        let e = bevy_ecs::world::World::new().spawn_empty().id();
        let b = Block { min: IVec3::new(0, 8, 0), size: BlockSize::Quarter, kind: BlockKindId(0) };
        for _ in 0..=dentlab_components::changes::MAX_BLOCK_CHANGES / 2 {
            g.insert(e, b).unwrap();
            g.remove(b.min).unwrap();
        }
        g.remove(IVec3::ZERO).unwrap();
        assert_eq!(cache.update(&g, |_| 0), 7);
        assert_eq!(cache.quads(), grid_quads(&g, |_| 0));
        // A copy is another grid (its own log): its blocks are read again.
        let mut copy = g.clone();
        copy.remove(IVec3::new(4, 0, 0)).unwrap();
        assert_eq!(cache.update(&copy, |_| 0), 6, "from the copy's blocks");
        assert_eq!(cache.quads(), grid_quads(&copy, |_| 0));
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(48))]
        /// Whatever blocks come and go, a cache kept up to date from the change log draws the
        /// same quads, in the same order, as one built from the blocks alone.
        #[test]
        fn a_cache_following_the_change_log_equals_a_fresh_build(
            ops in proptest::collection::vec((0u8..4, 0i32..14, 0i32..14, 0i32..6, 0u8..4), 1..60),
            batch in 1usize..6,
        ) {
            let sizes = [BlockSize::Quarter, BlockSize::Half, BlockSize::One, BlockSize::TwoAndHalf];
            let mut world = bevy_ecs::world::World::new();
            let mut g = BlockGrid::new();
            let mut cache = FaceCache::default();
            for (n, (size, x, y, z, kind)) in ops.into_iter().enumerate() {
                // Coordinates on a 2-cell step, across region edges (16 cells).
                let min = IVec3::new(x * 2 + 4, y * 2 - 6, z * 3);
                match g.block_at(min) {
                    Some((_, b)) => {
                        g.remove(b.min);
                    }
                    None => {
                        let b = Block { min, size: sizes[size as usize], kind: BlockKindId(kind as u16) };
                        let e = world.spawn_empty().id();
                        let _ = g.insert(e, b);
                    }
                }
                if n % batch == 0 {
                    cache.update(&g, |b| b.kind.0 as u32);
                    proptest::prop_assert_eq!(cache.quads(), grid_quads(&g, |b| b.kind.0 as u32));
                }
            }
            cache.update(&g, |b| b.kind.0 as u32);
            proptest::prop_assert_eq!(cache.quads(), grid_quads(&g, |b| b.kind.0 as u32));
        }
    }

    /// The faces of `g` with every block drawn by model 0: (quads, model faces).
    fn with_models(g: &BlockGrid) -> (Vec<FaceQuad>, Vec<ModelFace>) {
        let mut cache = FaceCache::default();
        cache.update_looks(g, |_| Look { layer: 0, model: Some(0) });
        (cache.quads(), cache.model_faces())
    }

    #[test]
    fn a_lone_model_block_draws_its_six_faces_by_its_model_and_no_quads() {
        let g = grid_of(&[(IVec3::new(1, 0, 0), BlockSize::One)]);
        let (quads, models) = with_models(&g);
        assert!(quads.is_empty());
        let faces: Vec<u8> = models.iter().map(|m| m.face).collect();
        assert_eq!(faces, [0, 1, 2, 3, 4, 5]);
        // Minimum cell 1 on x: the plane x = 4 crosses it (alignment 1); 0 on y and z.
        assert!(models.iter().all(|m| m.align == [1, 0, 0] && m.cells == 4));
    }

    #[test]
    fn model_faces_between_touching_blocks_are_culled() {
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::One)]);
        let (quads, models) = with_models(&g);
        // 6 + 6 faces less the two that touch.
        assert_eq!((quads.len(), models.len()), (0, 10));
        assert!(!models.iter().any(|m| m.origin == [0, 0, 0] && m.face == 1));
        assert!(!models.iter().any(|m| m.origin == [4, 0, 0] && m.face == 0));
        // Covered on every side: the middle block of 3 × 3 × 3 draws nothing.
        let mut blocks = Vec::new();
        for i in 0..27 {
            blocks.push((IVec3::new(i % 3, i / 3 % 3, i / 9) * 4, BlockSize::One));
        }
        let (quads, models) = with_models(&grid_of(&blocks));
        assert!(quads.is_empty());
        assert!(!models.iter().any(|m| m.origin == [4, 4, 4]));
        // Only the surface: 9 faces a side.
        assert_eq!(models.len(), 6 * 9);
    }

    #[test]
    fn a_model_face_partly_covered_is_drawn_flat_and_model_edges_mark_neighbours_ends() {
        // A 0.5 m block on the +x face of a 1 m one, flush with its y = 0 and z = 0 edges:
        // that face is partly covered, so it is drawn as its flat quad (one lattice piece,
        // 4 × 4 cells) with the small block's corner marked 2 cells along its y = 0 and z = 0
        // edges (bit 1 of the first and fourth nibbles), as for cubes; the small block's −x
        // face is wholly covered (nothing); the other ten faces are drawn by the model.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::Half)]);
        let (quads, models) = with_models(&g);
        assert_eq!(quads.len(), 1, "{quads:?}");
        assert_eq!((quads[0].face(), quads[0].origin), (1, [4, 0, 0]));
        assert_eq!(quads[0].edges, 0b10 | 0b10 << 12);
        assert_eq!(models.len(), 10);
        assert!(!models.iter().any(|m| m.origin == [0, 0, 0] && m.face == 1));
        assert!(!models.iter().any(|m| m.origin == [4, 0, 0] && m.face == 0));
        // The big block's −y face (tangents z, x): its edge at x = 4 (the third, `v = n`,
        // along z) meets the small block's end 2 cells up: bit 1.
        let front = models.iter().find(|m| m.origin == [0, 0, 0] && m.face == 2).unwrap();
        assert_eq!(front.marks, [0, 0, 0b10, 0]);
        // Its bottom (tangents x, y): the edge at x = 4 (`u = n`, along y) meets the small
        // block's end 2 cells along: bit 1 of the second edge. Its top's edges (at z = 4)
        // meet nothing.
        let bottom = models.iter().find(|m| m.origin == [0, 0, 0] && m.face == 4).unwrap();
        assert_eq!(bottom.marks, [0, 0b10, 0, 0]);
        let top = models.iter().find(|m| m.origin == [0, 0, 0] && m.face == 5).unwrap();
        assert_eq!(top.marks, [0; 4]);
        // Two equal neighbours mark nothing.
        let g = grid_of(&[(IVec3::ZERO, BlockSize::One), (IVec3::new(4, 0, 0), BlockSize::One)]);
        assert!(with_models(&g).1.iter().all(|m| m.marks == [0; 4]));
    }

    #[test]
    fn corners_follow_the_face_tangents() {
        let q = FaceQuad::new(IVec3::new(4, 0, 0), 1, 2, 3, 0, 0, 4, 7);
        assert_eq!(q.layer(), 7);
        assert_eq!(
            q.corners(),
            [IVec3::new(4, 0, 0), IVec3::new(4, 2, 0), IVec3::new(4, 0, 3), IVec3::new(4, 2, 3)]
        );
    }
}
