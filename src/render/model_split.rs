//! Model geometry cut at the bone lattice, once per model, block size and alignment.
//!
//! The vertex shader deforms each vertex by trilinear sampling of the lattice, and a triangle
//! is drawn flat between its corners: a triangle that crossed a lattice plane would not bend
//! at the bone there. So every triangle of a model is cut along each 1 m lattice plane that
//! crosses the block (which planes depends on the block's size and on its minimum cell modulo
//! 4, its *alignment*), and every piece lies in one lattice cell.
//!
//! A piece that runs along one of its face's box edges is also given a vertex wherever a
//! neighbouring block ends inside that edge (the marks face quads get for T-junctions,
//! `mesh::ModelFace::marks`): so wherever two faces meet along a box edge — of this block, or
//! of a neighbour of any size, drawn as a model or as face quads — they share every vertex and
//! stay closed under any deformation. A model's own box-edge vertices must be its box's
//! corners (docs/rendering.md).
//!
//! Triangles are grouped by the box face they belong to (the face whose pyramid from the box
//! centre holds the triangle's centroid): the renderer draws a face's triangles only where that
//! face of the block is wholly exposed.

use super::model::{BlockModel, ModelTexture, ModelTriangle, ModelVertex};
use bytemuck::{Pod, Zeroable};
use dentlab_components::bones::CELLS_PER_BONE;
use glam::{IVec3, Vec2, Vec3};
use std::collections::{BTreeMap, BTreeSet};

/// The texture word of a vertex drawn with its block type's texture layer (the instance's).
pub const BLOCK_TYPE_LAYER: u32 = u32::MAX;

/// One vertex of a split model, as the GPU reads it (40 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ModelGpuVertex {
    /// Position in cells from the block's minimum corner (whole numbers on the lattice planes
    /// and box edges, so neighbours' shared points are bit-identical).
    pub position: [f32; 3],
    /// Unit normal, block axes.
    pub normal: [f32; 3],
    /// Texture coordinates.
    pub uv: [f32; 2],
    /// sRGB-free linear colour, RGBA8 (A unused).
    pub colour: [u8; 4],
    /// Texture layer, or [`BLOCK_TYPE_LAYER`].
    pub texture: u32,
}

/// The triangles of one box face of a split model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SplitFace {
    /// Its vertices: a range of [`SplitModel::vertices`] of its own (so that a draw of the
    /// face runs the vertex shader on its vertices only).
    pub vertices: std::ops::Range<u32>,
    /// Corners of the triangles: three indices each into [`SplitModel::vertices`].
    pub indices: Vec<u32>,
    /// The triangles' edges, each once: two indices each (the wireframe).
    pub edges: Vec<u32>,
}

/// A model cut for one block size and alignment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SplitModel {
    /// Every vertex, shared by the faces' triangles.
    pub vertices: Vec<ModelGpuVertex>,
    /// Per box face (`axis·2 + positive`).
    pub faces: [SplitFace; 6],
}

impl SplitModel {
    /// Triangles over all faces.
    pub fn triangle_count(&self) -> usize {
        self.faces.iter().map(|f| f.indices.len() / 3).sum()
    }

    /// The triangles of face `f` as corner positions, in cells.
    pub fn face_triangles(&self, f: usize) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.faces[f].indices.chunks_exact(3).map(|t| {
            [t[0], t[1], t[2]].map(|i| Vec3::from_array(self.vertices[i as usize].position))
        })
    }
}

/// A block's alignment for a block of `n` cells at minimum cell `min`: per axis, the minimum
/// cell modulo 4 where a lattice plane crosses the block's inside, else 0 (blocks that no
/// plane crosses are all cut alike: not at all).
pub fn alignment(min: IVec3, n: i32) -> [u8; 3] {
    let mut a = [0u8; 3];
    for (axis, out) in a.iter_mut().enumerate() {
        let r = min[axis].rem_euclid(CELLS_PER_BONE);
        // The first plane inside is at local (4 − r) mod 4 cells, if that is inside (0, n).
        let first = (CELLS_PER_BONE - r) % CELLS_PER_BONE;
        let crosses = (1..n).contains(&if first == 0 { CELLS_PER_BONE } else { first });
        *out = if crosses { r as u8 } else { 0 };
    }
    a
}

/// The lattice planes inside a block of `n` cells of alignment `a` on one axis, in local
/// cells, ascending.
fn planes(n: i32, a: u8) -> Vec<i32> {
    (1..n).filter(|k| (k + a as i32) % CELLS_PER_BONE == 0).collect()
}

/// The box face a triangle belongs to: the face whose pyramid from the box centre holds its
/// centroid (ties: the lower axis, then the positive side).
pub fn face_of(t: &ModelTriangle) -> usize {
    let c = (t.corners[0].position + t.corners[1].position + t.corners[2].position) / 3.0;
    let d = c - Vec3::splat(0.5);
    let mut axis = 0;
    for a in 1..3 {
        if d[a].abs() > d[axis].abs() {
            axis = a;
        }
    }
    axis * 2 + (d[axis] >= 0.0) as usize
}

/// A polygon corner: position in cells and the attributes carried along.
#[derive(Clone, Copy, Debug)]
struct Corner {
    p: Vec3,
    normal: Vec3,
    uv: Vec2,
    colour: Vec3,
}

impl Corner {
    fn of(v: &ModelVertex, n: f32) -> Self {
        Self { p: v.position * n, normal: v.normal, uv: v.uv, colour: v.colour }
    }

    /// A key that orders corners the same wherever they are met, so that an edge shared by
    /// two triangles is cut at bit-identical points from either side.
    fn key(&self) -> [u32; 3] {
        self.p.to_array().map(f32::to_bits)
    }

    /// The point of edge `a`–`b` on the plane `axis = k`, computed from the lower-keyed end.
    fn on_plane(a: &Corner, b: &Corner, axis: usize, k: f32) -> Corner {
        let (a, b) = if a.key() <= b.key() { (a, b) } else { (b, a) };
        let t = (k - a.p[axis]) / (b.p[axis] - a.p[axis]);
        let mut p = a.p + (b.p - a.p) * t;
        p[axis] = k;
        Corner {
            p,
            normal: (a.normal + (b.normal - a.normal) * t).normalize_or(a.normal),
            uv: a.uv + (b.uv - a.uv) * t,
            colour: a.colour + (b.colour - a.colour) * t,
        }
    }
}

/// Cuts a convex polygon by the plane `axis = k` into the parts below and above it (either may
/// be empty); corners on the plane go to both.
fn cut(poly: &[Corner], axis: usize, k: f32) -> (Vec<Corner>, Vec<Corner>) {
    let (mut below, mut above) = (Vec::new(), Vec::new());
    for (i, a) in poly.iter().enumerate() {
        let b = &poly[(i + 1) % poly.len()];
        let (da, db) = (a.p[axis] - k, b.p[axis] - k);
        if da <= 0.0 {
            below.push(*a);
        }
        if da >= 0.0 {
            above.push(*a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            let m = Corner::on_plane(a, b, axis, k);
            below.push(m);
            above.push(m);
        }
    }
    let keep = |v: Vec<Corner>| if v.len() >= 3 { v } else { Vec::new() };
    (keep(below), keep(above))
}

/// Whether the segment `a`–`b` runs along a box edge of a block of `n` cells: two of its
/// coordinates are each 0 or `n`, the same at both ends.
fn along_box_edge(a: Vec3, b: Vec3, n: f32) -> Option<usize> {
    let on = |x: f32| x == 0.0 || x == n;
    let fixed: Vec<usize> = (0..3).filter(|&i| a[i] == b[i] && on(a[i])).collect();
    if fixed.len() == 2 { (0..3).find(|i| !fixed.contains(i)) } else { None }
}

/// Inserts a corner at each marked point strictly inside every polygon edge that runs along
/// one of face `face`'s four box edges (`marks`, as [`crate::render::mesh::ModelFace::marks`]);
/// returns whether any was inserted.
fn mark_box_edges(poly: &mut Vec<Corner>, n: f32, face: usize, marks: [u16; 4]) -> bool {
    if marks == [0; 4] {
        return false;
    }
    let axis = face / 2;
    let plane = if face % 2 == 1 { n } else { 0.0 };
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut out = Vec::with_capacity(poly.len());
    let mut inserted = false;
    for (i, a) in poly.iter().enumerate() {
        let b = &poly[(i + 1) % poly.len()];
        out.push(*a);
        let Some(e) = along_box_edge(a.p, b.p, n) else { continue };
        if a.p[axis] != plane || e == axis {
            continue;
        }
        // Which of the face's edges: along u at v = 0 or n, along v at u = n or 0.
        let edge = match (e == u, if e == u { a.p[v] } else { a.p[u] } == 0.0) {
            (true, true) => 0,
            (false, false) => 1,
            (true, false) => 2,
            (false, true) => 3,
        };
        let (lo, hi) = (a.p[e].min(b.p[e]), a.p[e].max(b.p[e]));
        let mut points: Vec<f32> = (0..16)
            .filter(|bit| marks[edge] >> bit & 1 == 1)
            .map(|bit| (bit + 1) as f32)
            .filter(|&c| c > lo && c < hi)
            .collect();
        if a.p[e] > b.p[e] {
            points.reverse();
        }
        for c in points {
            out.push(Corner::on_plane(a, b, e, c));
            inserted = true;
        }
    }
    *poly = out;
    inserted
}

/// Twice the area of a triangle.
fn doubled_area(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    (b - a).cross(c - a).length()
}

/// Builds the vertex list and faces, sharing vertices that are equal in every field.
struct Builder {
    out: SplitModel,
    index_of: BTreeMap<[u32; 10], u32>,
    edges: [BTreeSet<(u32, u32)>; 6],
}

impl Builder {
    fn vertex(&mut self, c: &Corner, texture: u32) -> u32 {
        let colour = c.colour.clamp(Vec3::ZERO, Vec3::ONE) * 255.0;
        let v = ModelGpuVertex {
            position: c.p.to_array(),
            normal: c.normal.to_array(),
            uv: c.uv.to_array(),
            colour: [colour.x.round() as u8, colour.y.round() as u8, colour.z.round() as u8, 255],
            texture,
        };
        let words: [u32; 10] = bytemuck::cast(v);
        let next = self.out.vertices.len() as u32;
        *self.index_of.entry(words).or_insert_with(|| {
            self.out.vertices.push(v);
            next
        })
    }

    fn triangle(&mut self, face: usize, t: [&Corner; 3], texture: u32) {
        if doubled_area(t[0].p, t[1].p, t[2].p) <= 1e-9 {
            return;
        }
        let ids = t.map(|c| self.vertex(c, texture));
        self.out.faces[face].indices.extend(ids);
        for k in 0..3 {
            let (a, b) = (ids[k], ids[(k + 1) % 3]);
            self.edges[face].insert((a.min(b), a.max(b)));
        }
    }
}

/// Cuts face `face` of `model` for blocks of `n` cells with alignment `align`
/// ([`alignment`]), with a vertex at each of `marks`' points of its box edges; `texture_of`
/// gives the layer of a triangle's texture. Only that face of the result has triangles.
pub fn split_face(
    model: &BlockModel,
    n: i32,
    align: [u8; 3],
    face: usize,
    marks: [u16; 4],
    texture_of: impl Fn(ModelTexture) -> u32,
) -> SplitModel {
    let mut all = [[0; 4]; 6];
    all[face] = marks;
    split_faces(model, n, align, Some(face), all, texture_of)
}

/// Cuts every face of `model` (as [`split_face`]; `marks` per face).
pub fn split_model(
    model: &BlockModel,
    n: i32,
    align: [u8; 3],
    marks: [[u16; 4]; 6],
    texture_of: impl Fn(ModelTexture) -> u32,
) -> SplitModel {
    split_faces(model, n, align, None, marks, texture_of)
}

fn split_faces(
    model: &BlockModel,
    n: i32,
    align: [u8; 3],
    only: Option<usize>,
    marks: [[u16; 4]; 6],
    texture_of: impl Fn(ModelTexture) -> u32,
) -> SplitModel {
    let cuts: [Vec<i32>; 3] = std::array::from_fn(|a| planes(n, align[a]));
    let nf = n as f32;
    let mut b = Builder {
        out: SplitModel::default(),
        index_of: BTreeMap::new(),
        edges: Default::default(),
    };
    // Face by face, each with vertices of its own.
    let mut by_face: [Vec<&ModelTriangle>; 6] = Default::default();
    for t in &model.triangles {
        by_face[face_of(t)].push(t);
    }
    for (face, triangles) in by_face.iter().enumerate() {
        if only.is_some_and(|f| f != face) {
            continue;
        }
        let first = b.out.vertices.len() as u32;
        b.index_of.clear();
        for t in triangles {
            b.cut_triangle(t, face, texture_of(t.texture), &cuts, nf, marks[face]);
        }
        b.out.faces[face].vertices = first..b.out.vertices.len() as u32;
    }
    for (f, set) in b.edges.iter().enumerate() {
        b.out.faces[f].edges = set.iter().flat_map(|&(x, y)| [x, y]).collect();
    }
    b.out
}

impl Builder {
    /// Cuts triangle `t` of face `face` at the lattice planes `cuts` (cells, per axis) of a
    /// block of `nf` cells, marks its box edges (`marks`), and adds the pieces.
    fn cut_triangle(
        &mut self,
        t: &ModelTriangle,
        face: usize,
        texture: u32,
        cuts: &[Vec<i32>; 3],
        nf: f32,
        marks: [u16; 4],
    ) {
        let mut pieces = vec![t.corners.iter().map(|v| Corner::of(v, nf)).collect::<Vec<_>>()];
        for (axis, ks) in cuts.iter().enumerate() {
            for &k in ks {
                let mut next = Vec::with_capacity(pieces.len() + 1);
                for p in &pieces {
                    let (lo, hi) = cut(p, axis, k as f32);
                    next.extend([lo, hi].into_iter().filter(|v| !v.is_empty()));
                }
                pieces = next;
            }
        }
        for mut poly in pieces {
            let marked = mark_box_edges(&mut poly, nf, face, marks);
            // Corners in a row along a box edge: fan from a corner off every such row, or
            // else from the centre, so that no triangle is a sliver of three corners on one
            // line.
            match fan_apex(&poly).filter(|_| marked).or((!marked).then_some(0)) {
                Some(apex) => {
                    let m = poly.len();
                    for i in 1..m - 1 {
                        let (j, k) = ((apex + i) % m, (apex + i + 1) % m);
                        self.triangle(face, [&poly[apex], &poly[j], &poly[k]], texture);
                    }
                }
                None => {
                    let k = poly.len() as f32;
                    let centre = Corner {
                        p: poly.iter().map(|c| c.p).sum::<Vec3>() / k,
                        normal: (poly.iter().map(|c| c.normal).sum::<Vec3>() / k)
                            .normalize_or(poly[0].normal),
                        uv: poly.iter().map(|c| c.uv).sum::<Vec2>() / k,
                        colour: poly.iter().map(|c| c.colour).sum::<Vec3>() / k,
                    };
                    for i in 0..poly.len() {
                        let j = (i + 1) % poly.len();
                        self.triangle(face, [&centre, &poly[i], &poly[j]], texture);
                    }
                }
            }
        }
    }
}

/// A corner of a convex polygon from which a fan has no sliver: every triangle it makes has
/// an area (a corner on a row of three or more corners in line would not).
fn fan_apex(poly: &[Corner]) -> Option<usize> {
    let m = poly.len();
    (0..m).find(|&apex| {
        (1..m - 1).all(|i| {
            let (j, k) = ((apex + i) % m, (apex + i + 1) % m);
            doubled_area(poly[apex].p, poly[j].p, poly[k].p) > 1e-6
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(p: [f32; 3]) -> ModelVertex {
        ModelVertex {
            position: Vec3::from_array(p),
            normal: Vec3::Z,
            uv: Vec2::ZERO,
            colour: Vec3::ONE,
        }
    }

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> ModelTriangle {
        ModelTriangle { corners: [v(a), v(b), v(c)], texture: ModelTexture::BlockType }
    }

    fn model(triangles: Vec<ModelTriangle>) -> BlockModel {
        BlockModel { path: "test.obj".into(), triangles, images: Vec::new(), notes: Vec::new() }
    }

    /// The unit cube: two triangles per face, counter-clockwise from outside.
    fn cube() -> BlockModel {
        let mut t = Vec::new();
        for axis in 0..3 {
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            for positive in [false, true] {
                let corner = |cu: f32, cw: f32| {
                    let mut p = [0.0; 3];
                    p[axis] = if positive { 1.0 } else { 0.0 };
                    p[u] = cu;
                    p[w] = cw;
                    p
                };
                let (a, b, c, d) = (corner(0., 0.), corner(1., 0.), corner(1., 1.), corner(0., 1.));
                if positive {
                    t.push(tri(a, b, c));
                    t.push(tri(a, c, d));
                } else {
                    t.push(tri(a, c, b));
                    t.push(tri(a, d, c));
                }
            }
        }
        model(t)
    }

    #[test]
    fn alignment_is_the_minimum_cell_modulo_4_where_a_plane_crosses() {
        // 0.25 m (1 cell): no plane is ever inside.
        assert_eq!(alignment(IVec3::new(3, 5, -1), 1), [0, 0, 0]);
        // 0.5 m (2 cells): only at 3 mod 4 (cells 3..5 cross the plane at 4).
        assert_eq!(alignment(IVec3::new(3, 2, -1), 2), [3, 0, 3]);
        // 1 m: on the lattice (0) nothing; 1, 2, 3 cross.
        assert_eq!(alignment(IVec3::new(0, 1, 6), 4), [0, 1, 2]);
        // 2.5 m (10 cells) is crossed at every alignment.
        assert_eq!(alignment(IVec3::new(4, 5, 6), 10), [0, 1, 2]);
        assert_eq!(planes(10, 0), [4, 8]);
        assert_eq!(planes(10, 3), [1, 5, 9]);
        assert_eq!(planes(4, 2), [2]);
    }

    #[test]
    fn a_triangle_belongs_to_the_face_whose_pyramid_holds_its_centroid() {
        // On the top face.
        assert_eq!(face_of(&tri([0., 0., 1.], [1., 0., 1.], [1., 1., 1.])), 5);
        // A bevel leaning between +x and +z, nearer +x: centroid (0.93, 0.5, 0.8).
        assert_eq!(face_of(&tri([1., 0., 0.7], [0.9, 1., 0.8], [0.9, 0.5, 0.9])), 1);
        // Below the centre: −z.
        assert_eq!(face_of(&tri([0.2, 0.2, 0.0], [0.8, 0.2, 0.0], [0.5, 0.8, 0.1])), 4);
    }

    /// Every piece lies within one lattice cell (its corners' cells agree, planes counting on
    /// either side), and the pieces of each face cover the same area as the model's.
    fn check_pieces(s: &SplitModel, n: i32, align: [u8; 3], min: IVec3) {
        for f in 0..6 {
            for t in s.face_triangles(f) {
                for axis in 0..3 {
                    // Bone cells along the axis: [4j, 4j + 4) in world cells; a corner on a
                    // plane is in both neighbours'.
                    let lo = t.iter().map(|p| p[axis] + min[axis] as f32).fold(f32::MAX, f32::min);
                    let hi = t.iter().map(|p| p[axis] + min[axis] as f32).fold(f32::MIN, f32::max);
                    let cell = (lo / 4.0).floor();
                    assert!(hi <= (cell + 1.0) * 4.0, "{t:?} crosses a plane (n {n}, {align:?})");
                }
            }
        }
        let _ = n;
    }

    fn area(tris: impl Iterator<Item = [Vec3; 3]>) -> f64 {
        tris.map(|t| doubled_area(t[0], t[1], t[2]) as f64 / 2.0).sum()
    }

    #[test]
    fn a_cube_cut_for_every_size_and_alignment_keeps_each_piece_in_one_lattice_cell() {
        let m = cube();
        for n in [1, 2, 4, 10] {
            for r in 0..4 {
                let min = IVec3::new(r, (r + 1) % 4, (r + 2) % 4);
                let a = alignment(min, n);
                let s = split_model(&m, n, a, [[0; 4]; 6], |_| BLOCK_TYPE_LAYER);
                check_pieces(&s, n, a, min);
                // Each face keeps its area: n × n cells.
                for f in 0..6 {
                    let got = area(s.face_triangles(f));
                    assert!((got - (n * n) as f64).abs() < 1e-3, "n {n} {a:?} face {f}: {got}");
                }
            }
        }
    }

    #[test]
    fn box_edges_get_a_vertex_at_each_marked_point_and_nowhere_else() {
        // A 2.5 m cube on the lattice, its top (face 5: tangents x, y) marked at 1 and 9 cells
        // along its first edge (y = 0, along x: bits 0 and 8): that edge's vertices are the
        // corners 0 and 10, the lattice points 4 and 8, and the marks 1 and 9.
        let s = split_face(&cube(), 10, [0, 0, 0], 5, [1 | 1 << 8, 0, 0, 0], |_| BLOCK_TYPE_LAYER);
        let on_edge = |y: f32| {
            let mut xs: Vec<i32> = s
                .face_triangles(5)
                .flatten()
                .filter(|p| p.y == y && p.z == 10.0)
                .map(|p| p.x as i32)
                .collect();
            xs.sort();
            xs.dedup();
            xs
        };
        assert_eq!(on_edge(0.0), [0, 1, 4, 8, 9, 10]);
        // The opposite edge, unmarked: corners and lattice points only.
        assert_eq!(on_edge(10.0), [0, 4, 8, 10]);
        // The face keeps its area, 10 × 10 cells; no other face is cut.
        assert!((area(s.face_triangles(5)) - 100.0).abs() < 1e-3);
        assert!((0..5).all(|f| s.faces[f].indices.is_empty()));
        // Vertices on the marked edge are whole cells.
        assert!(s.vertices.iter().all(|v| v.position[1] != 0.0 || v.position[0].fract() == 0.0));
    }

    #[test]
    fn an_edge_shared_by_two_triangles_is_cut_at_the_same_point_from_both() {
        // Two triangles sharing the diagonal (0,0)–(1,1) of the top face, cut for a 1 m
        // block at alignment 2 (the planes x = 2 and y = 2 cross it at (2, 2)).
        let m = model(vec![
            tri([0., 0., 1.], [1., 0., 1.], [1., 1., 1.]),
            tri([0., 0., 1.], [1., 1., 1.], [0., 1., 1.]),
        ]);
        let s = split_model(&m, 4, [2, 2, 0], [[0; 4]; 6], |_| BLOCK_TYPE_LAYER);
        let on_diagonal: BTreeSet<[u32; 3]> = s
            .vertices
            .iter()
            .filter(|v| v.position[0] == v.position[1])
            .map(|v| v.position.map(f32::to_bits))
            .collect();
        // The diagonal's points: (0,0), (2,2) and (4,4), each one vertex (shared).
        assert_eq!(on_diagonal.len(), 3, "{on_diagonal:?}");
        // 4 cells of 2 × 2 on the top face: 16 cells² (4 × 4), whatever the cut.
        assert!((area(s.face_triangles(5)) - 16.0).abs() < 1e-4);
    }

    #[test]
    fn attributes_are_interpolated_at_cuts() {
        let mut t = tri([0., 0., 1.], [1., 0., 1.], [1., 1., 1.]);
        t.corners[0].uv = Vec2::new(0.0, 0.0);
        t.corners[1].uv = Vec2::new(1.0, 0.0);
        t.corners[2].uv = Vec2::new(1.0, 1.0);
        let s = split_model(&model(vec![t]), 4, [2, 0, 0], [[0; 4]; 6], |_| 7);
        // The cut x = 2 (half way) meets the edge (0,0)–(4,0) at (2, 0): u = 0.5.
        let mid = s.vertices.iter().find(|v| v.position == [2.0, 0.0, 4.0]).unwrap();
        assert_eq!(mid.uv, [0.5, 0.0]);
        assert!(s.vertices.iter().all(|v| v.texture == 7));
    }
}
