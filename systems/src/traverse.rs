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

/// Calls `visit` for every cell the segment `from → to` (grid metres) passes through, in
/// order, until it returns `false`. Uses only `+ − × ÷` and floor.
pub fn for_each_cell(from: Vec3, to: Vec3, mut visit: impl FnMut(CellCrossing) -> bool) {
    let d = to - from;
    let g = from / CELL_SIZE_M;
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
    let mut crossing = CellCrossing { cell, t: 0.0, normal: Vec3::ZERO };
    loop {
        if !visit(crossing) {
            return;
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
        cell[a] += step[a];
        let mut normal = Vec3::ZERO;
        normal[a] = -step[a] as f32;
        crossing = CellCrossing { cell, t: t_max[a], normal };
        t_max[a] += t_delta[a];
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
