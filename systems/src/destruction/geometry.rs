//! The edges of a block and where they lie on the bone lattice (spec §3.1–§3.4).

use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// One of the 12 edges of a cube, in the spec's notation (docs/rules.md): the edge runs along
/// axis `a`; `p < q` are the other two axes; the block lies on the `sp` side of the edge along
/// `p` and on the `sq` side along `q`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// `a`: the axis the edge runs along (0 x, 1 y, 2 z).
    pub axis: usize,
    /// `p`: the first of the other two axes (the lower: `p < q`).
    pub p: usize,
    /// `q`: the second of the other two axes.
    pub q: usize,
    /// `sp`: +1 where the block lies on the + side of the edge along `p` (the edge is on its
    /// minimum face along `p`), −1 where it lies on the − side (its maximum face).
    pub side_p: i32,
    /// `sq`: the same along `q`.
    pub side_q: i32,
}

/// The 12 edges of a cube: along x, then y, then z; for each axis the signs `(sp, sq)` in the
/// order (+, +), (+, −), (−, +), (−, −). Edge `i` of this list is bit `i` of
/// [`DestructionRecord::qualified_edges`].
pub const EDGES: [Edge; 12] = {
    let mut out = [Edge { axis: 0, p: 0, q: 0, side_p: 0, side_q: 0 }; 12];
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
            out[a * 4 + k] = Edge { axis: a, p, q, side_p: signs[k].0, side_q: signs[k].1 };
            k += 1;
        }
        a += 1;
    }
    out
};

/// The unit vector along axis `i`.
#[inline]
pub(super) fn axis(i: usize) -> IVec3 {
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
    let Edge { axis: a, p, q, side_p: sp, side_q: sq } = EDGES[edge];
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

/// `(sp·ê_p + sq·ê_q)/√2`: from the edge towards the block's centre.
#[inline]
pub(super) fn edge_direction(p: usize, q: usize, sp: i32, sq: i32) -> Vec3 {
    let mut d = [0.0f32; 3];
    d[p] = sp as f32 * core::f32::consts::FRAC_1_SQRT_2;
    d[q] = sq as f32 * core::f32::consts::FRAC_1_SQRT_2;
    Vec3::from_array(d)
}

/// Per axis and side of a block (0: the block lies on the + side of its minimum corner plane,
/// 1: on the − side of its maximum), everything the edges on that side need.
pub(super) struct AxisSides {
    /// `ou`: cells from the corner plane, into the block, to the first lattice plane.
    pub(super) offset: [[u8; 2]; 3],
    /// Bone index of that lattice plane (the corner bone's coordinate).
    pub(super) bone: [[i32; 2]; 3],
    /// The cell just inside the block next to the corner plane.
    pub(super) in_cell: [[i32; 2]; 3],
    /// The cell just outside it.
    pub(super) out_cell: [[i32; 2]; 3],
}

impl AxisSides {
    /// The sides of `block`.
    #[inline]
    pub(super) fn of(block: &Block) -> Self {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_run_along_x_then_y_then_z_with_the_signs_plus_plus_first() {
        // Along x the other axes are y (p) and z (q); along y, x and z; along z, x and y.
        assert_eq!(EDGES[0], Edge { axis: 0, p: 1, q: 2, side_p: 1, side_q: 1 });
        assert_eq!(EDGES[1], Edge { axis: 0, p: 1, q: 2, side_p: 1, side_q: -1 });
        assert_eq!(EDGES[6], Edge { axis: 1, p: 0, q: 2, side_p: -1, side_q: 1 });
        assert_eq!(EDGES[11], Edge { axis: 2, p: 0, q: 1, side_p: -1, side_q: -1 });
    }
}
