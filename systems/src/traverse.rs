//! Exact traversal of the 0.25 m cells a segment passes through (3D DDA, Amanatides & Woo),
//! so nothing moving in fixed steps can tunnel through a block.

use dentlab_components::CELL_SIZE_M;
use glam::{IVec3, Vec3};

/// One cell on a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellCrossing {
    /// The cell.
    pub cell: IVec3,
    /// Fraction of the segment (0..=1) at which it is entered.
    pub t: f32,
    /// Outward normal of the face it is entered through (zero for the start cell).
    pub normal: Vec3,
}

/// Cells a walk may cover before the segment enters the bounds it is clipped to, from its
/// start, exactly as an unclipped walk would (so the cells and `t` of any hit are the
/// unclipped walk's, bit for bit). A segment whose entry lies further than this starts its
/// walk just before the entry instead: the same cells within rounding, in time bounded by
/// the grid rather than the segment.
pub const EXACT_APPROACH_CELLS: f32 = 4096.0;

/// Cell coordinates a walk may reach (beyond, `i32` arithmetic could overflow; cells so far
/// from the origin hold no block).
const CELL_LIMIT: f32 = (1 << 30) as f32;

/// Calls `visit` for every cell the segment `from → to` (grid metres) passes through, in
/// order, until it returns `false`. Uses only `+ − × ÷` and floor.
///
/// The walk stops, visiting nothing more, where it could not go on soundly: a segment whose
/// ends are not finite numbers, or that starts beyond ±2³⁰ cells, visits nothing; a walk whose
/// parameter `t` no longer advances in `f32` (a segment millions of metres long) stops
/// there. For a walk through a grid, [`for_each_cell_within`] also skips what lies outside
/// the grid's blocks, so its cost is bounded by the grid.
pub fn for_each_cell(from: Vec3, to: Vec3, visit: impl FnMut(CellCrossing) -> bool) {
    walk(from, to, None, |t| t, visit);
}

/// [`for_each_cell`], clipped to the inclusive cell box `bounds` (for a grid: the box of its
/// blocks, `BlockGrid::cell_bounds`): only the cells inside it are visited, a segment that
/// misses it visits nothing, and the walk ends where it leaves the box for good. The cells
/// inside, and their `t` and normals, are those [`for_each_cell`] gives, bit for bit, when
/// the segment enters the box within [`EXACT_APPROACH_CELLS`] of its start. The cost is
/// bounded by the box and that constant, whatever the segment's length.
pub fn for_each_cell_within(
    from: Vec3,
    to: Vec3,
    bounds: (IVec3, IVec3),
    visit: impl FnMut(CellCrossing) -> bool,
) {
    if !(from.is_finite() && to.is_finite()) || bounds.0.cmpgt(bounds.1).any() {
        return;
    }
    // Where the segment meets the box widened by two cells (in f64: a conservative test,
    // never a simulated value).
    let (lo, hi) = bounds;
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for a in 0..3 {
        let (f, d) = (from[a] as f64, (to[a] - from[a]) as f64);
        let lo_m = (lo[a] as f64 - 2.0) * CELL_SIZE_M as f64;
        let hi_m = (hi[a] as f64 + 3.0) * CELL_SIZE_M as f64;
        if d == 0.0 {
            if f < lo_m || f > hi_m {
                return;
            }
            continue;
        }
        let (ta, tb) = ((lo_m - f) / d, (hi_m - f) / d);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    if t0 > t1 {
        return;
    }
    let length_cells = ((to - from).length() / CELL_SIZE_M) as f64;
    if t0 * length_cells <= EXACT_APPROACH_CELLS as f64 {
        walk(from, to, Some(bounds), |t| t, visit);
    } else {
        // Far away: start two cells before the entry, and report `t` along the whole segment.
        let ts = t0 as f32;
        let start = from + (to - from) * ts;
        walk(start, to, Some(bounds), |t| ts + t * (1.0 - ts), visit);
    }
}

/// The DDA: visits the cells of `from → to` (inside `bounds` when given), reporting `map(t)`.
fn walk(
    from: Vec3,
    to: Vec3,
    bounds: Option<(IVec3, IVec3)>,
    map: impl Fn(f32) -> f32,
    mut visit: impl FnMut(CellCrossing) -> bool,
) {
    if !(from.is_finite() && to.is_finite()) {
        return;
    }
    let d = to - from;
    let g = from / CELL_SIZE_M;
    // However far `to` lies, `t` stops advancing after some 2²⁴ cells along an axis, so the
    // walk stays within `i32`.
    if g.abs().max_element() >= CELL_LIMIT {
        return;
    }
    let mut cell = g.floor().as_ivec3();
    let step = IVec3::new(sign(d.x), sign(d.y), sign(d.z));
    // Starting exactly on a cell boundary and moving down an axis, the segment never enters
    // the cell above the boundary: start in the one below.
    for a in 0..3 {
        if step[a] < 0 && g[a] == g[a].floor() {
            cell[a] -= 1;
        }
    }
    let mut t_max = [f32::INFINITY; 3];
    let mut t_delta = [f32::INFINITY; 3];
    for a in 0..3 {
        if d[a] != 0.0 {
            let boundary = (cell[a] + (step[a] > 0) as i32) as f32 * CELL_SIZE_M;
            t_max[a] = (boundary - from[a]) / d[a];
            t_delta[a] = CELL_SIZE_M / d[a].abs();
        }
    }
    let mut crossing = CellCrossing { cell, t: map(0.0), normal: Vec3::ZERO };
    loop {
        match bounds {
            Some((lo, hi)) if crossing.cell.cmplt(lo).any() || crossing.cell.cmpgt(hi).any() => {
                // Outside the box: done once it can never come back along some axis.
                let c = crossing.cell;
                if (0..3).any(|a| (c[a] > hi[a] && step[a] >= 0) || (c[a] < lo[a] && step[a] <= 0))
                {
                    return;
                }
            }
            _ => {
                if !visit(crossing) {
                    return;
                }
            }
        }
        let a = if t_max[0] <= t_max[1] && t_max[0] <= t_max[2] {
            0
        } else if t_max[1] <= t_max[2] {
            1
        } else {
            2
        };
        if t_max[a] > 1.0 {
            return;
        }
        // A parameter that no longer advances would walk this axis forever.
        let next = t_max[a] + t_delta[a];
        if next <= t_max[a] {
            return;
        }
        cell[a] += step[a];
        let mut normal = Vec3::ZERO;
        normal[a] = -step[a] as f32;
        crossing = CellCrossing { cell, t: map(t_max[a]), normal };
        t_max[a] = next;
    }
}

fn sign(x: f32) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diagonal_segment_visits_a_connected_chain_of_cells() {
        let mut cells = Vec::new();
        for_each_cell(Vec3::new(0.1, 0.1, 0.1), Vec3::new(1.1, 0.6, -0.4), |c| {
            cells.push(c);
            true
        });
        assert_eq!(cells[0].cell, IVec3::ZERO);
        assert_eq!(cells.last().unwrap().cell, IVec3::new(4, 2, -2));
        for w in cells.windows(2) {
            let diff = w[1].cell - w[0].cell;
            assert_eq!(diff.abs().element_sum(), 1, "face-connected");
            assert!(w[1].t >= w[0].t);
            assert_eq!(w[1].normal, -diff.as_vec3());
        }
    }

    #[test]
    fn a_segment_leaving_a_boundary_downwards_skips_the_cell_it_only_touches() {
        let mut cells = Vec::new();
        for_each_cell(Vec3::new(1.0, 0.1, 0.1), Vec3::new(0.6, 0.1, 0.1), |c| {
            cells.push(c.cell.x);
            true
        });
        assert_eq!(cells, vec![3, 2]);
        // Upwards from a boundary the start cell is the one above it.
        let mut up = Vec::new();
        for_each_cell(Vec3::new(1.0, 0.1, 0.1), Vec3::new(1.3, 0.1, 0.1), |c| {
            up.push(c.cell.x);
            true
        });
        assert_eq!(up, vec![4, 5]);
    }

    #[test]
    fn an_axis_segment_reports_entry_faces() {
        let mut got = Vec::new();
        for_each_cell(Vec3::new(-0.6, 0.1, 0.1), Vec3::new(0.1, 0.1, 0.1), |c| {
            got.push((c.cell.x, c.t, c.normal));
            true
        });
        assert_eq!(got.len(), 4);
        assert_eq!(got[1].2, Vec3::new(-1.0, 0.0, 0.0));
        assert!((got[1].1 - 0.1 / 0.7).abs() < 1e-6);
    }
}
