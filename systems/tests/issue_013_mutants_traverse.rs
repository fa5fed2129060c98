//! Issue 13, mutation testing: `for_each_cell_within` (systems/src/traverse.rs), the clipped
//! walk every projectile and thrown body takes through a grid, was tested only from the app:
//! with the simulation crates' tests alone, a mutant could shrink its clipping box, take the
//! far-start path for a near segment or start a far walk in the wrong place unseen. Here:
//! cells written out by hand, the bit-for-bit promise for a segment that enters the box within
//! `EXACT_APPROACH_CELLS` of its start, and the far-start path's cells and `t`.

use dentlab_systems::traverse::{
    CellCrossing, EXACT_APPROACH_CELLS, for_each_cell, for_each_cell_within,
};
use glam::{IVec3, Vec3};

fn within(from: Vec3, to: Vec3, bounds: (IVec3, IVec3)) -> Vec<CellCrossing> {
    let mut v = Vec::new();
    for_each_cell_within(from, to, bounds, |c| {
        v.push(c);
        true
    });
    v
}

/// The unclipped walk's cells inside `bounds`.
fn unclipped_inside(from: Vec3, to: Vec3, (lo, hi): (IVec3, IVec3)) -> Vec<CellCrossing> {
    let mut v = Vec::new();
    for_each_cell(from, to, |c| {
        if c.cell.cmpge(lo).all() && c.cell.cmple(hi).all() {
            v.push(c);
        }
        true
    });
    v
}

fn bits(v: &[CellCrossing]) -> Vec<(IVec3, u32, [u32; 3])> {
    v.iter().map(|c| (c.cell, c.t.to_bits(), c.normal.to_array().map(f32::to_bits))).collect()
}

#[test]
fn a_walk_along_x_visits_the_boxs_cells_with_their_entry_faces() {
    // Cells are 0.25 m: the box holds x cells 4..=7 (1.0..2.0 m) of row y = 0, z = 0. The
    // segment runs 2.5 m along +x from x = 0.1 m: it enters cell k at x = 0.25 k, that is at
    // t = (0.25 k − 0.1) / 2.5 = 0.36, 0.46, 0.56, 0.66 for k = 4..=7, through the −x face.
    let got = within(
        Vec3::new(0.1, 0.1, 0.1),
        Vec3::new(2.6, 0.1, 0.1),
        (IVec3::new(4, 0, 0), IVec3::new(7, 0, 0)),
    );
    let cells: Vec<IVec3> = got.iter().map(|c| c.cell).collect();
    assert_eq!(cells, [4, 5, 6, 7].map(|x| IVec3::new(x, 0, 0)));
    for (c, want) in got.iter().zip([0.36f32, 0.46, 0.56, 0.66]) {
        assert!((c.t - want).abs() < 1e-6, "{c:?}: t {want}");
        assert_eq!(c.normal, Vec3::new(-1.0, 0.0, 0.0));
    }
}

#[test]
fn a_walk_starting_inside_the_box_reports_its_start_cell_first_with_no_normal() {
    // Starts in cell (1, 2, 3) (0.3, 0.6, 0.8 m) and runs −y to y = 0.1 m: cells y = 2, 1, 0
    // entered at y = 0.5 m (t = 0.1 / 0.5 = 0.2) and 0.25 m (t = 0.35 / 0.5 = 0.7), +y faces.
    let got = within(
        Vec3::new(0.3, 0.6, 0.8),
        Vec3::new(0.3, 0.1, 0.8),
        (IVec3::new(0, 0, 0), IVec3::new(3, 3, 3)),
    );
    let want = [
        (IVec3::new(1, 2, 3), 0.0, Vec3::ZERO),
        (IVec3::new(1, 1, 3), 0.2, Vec3::Y),
        (IVec3::new(1, 0, 3), 0.7, Vec3::Y),
    ];
    assert_eq!(got.len(), 3, "{got:?}");
    for (c, (cell, t, n)) in got.iter().zip(want) {
        assert_eq!((c.cell, c.normal), (cell, n));
        assert!((c.t - t).abs() < 1e-6, "{c:?}: t {t}");
    }
}

#[test]
fn a_walk_stops_when_visit_says_so() {
    let mut seen = Vec::new();
    for_each_cell_within(
        Vec3::new(0.1, 0.1, 0.1),
        Vec3::new(2.6, 0.1, 0.1),
        (IVec3::new(4, 0, 0), IVec3::new(7, 0, 0)),
        |c| {
            seen.push(c.cell.x);
            false
        },
    );
    assert_eq!(seen, [4]);
}

/// Segments that enter their box within `EXACT_APPROACH_CELLS` (4,096 cells, 1,024 m) of
/// their start, along every axis and direction, from near and from up to 1,000 m away, with
/// boxes on either side of the origin, and segments parallel to a face inside and beside it.
fn near_cases() -> Vec<(Vec3, Vec3, (IVec3, IVec3))> {
    let mut v = Vec::new();
    let boxes = [
        (IVec3::new(4, 4, 4), IVec3::new(11, 9, 7)),
        (IVec3::new(-20, -8, -12), IVec3::new(-13, -1, -5)),
        (IVec3::new(4000, -3, 2), IVec3::new(4007, 4, 9)),
        (IVec3::new(-3, -4003, 2), IVec3::new(4, -3996, 9)),
        (IVec3::new(-3, 2, 3990), IVec3::new(4, 9, 3999)),
    ];
    for (lo, hi) in boxes {
        let centre = (lo + hi).as_vec3() * 0.125 + Vec3::splat(0.13);
        let lo_m = lo.as_vec3() * 0.25;
        let hi_m = (hi + IVec3::ONE).as_vec3() * 0.25;
        for a in 0..3 {
            for (s, dist) in [(1.0f32, 5.1f32), (-1.0, 5.1), (1.0, 600.0), (-1.0, 1000.0)] {
                let (mut from, mut to) = (centre, centre);
                if s > 0.0 {
                    (from[a], to[a]) = (lo_m[a] - dist, hi_m[a] + 3.3);
                } else {
                    (from[a], to[a]) = (hi_m[a] + dist, lo_m[a] - 3.3);
                }
                v.push((from, to, (lo, hi)));
                // The same line, slightly skewed, and one passing beside the box.
                let skew = Vec3::new(0.31, -0.27, 0.23);
                v.push((from, to + skew, (lo, hi)));
                let mut beside = centre;
                beside[(a + 1) % 3] = hi_m[(a + 1) % 3] + 0.2;
                let (mut f2, mut t2) = (beside, beside);
                f2[a] = from[a];
                t2[a] = to[a];
                v.push((f2, t2, (lo, hi)));
                let mut inside_face = centre;
                inside_face[(a + 1) % 3] = lo_m[(a + 1) % 3] + 0.01;
                let (mut f3, mut t3) = (inside_face, inside_face);
                f3[a] = from[a];
                t3[a] = to[a];
                v.push((f3, t3, (lo, hi)));
            }
        }
        // Diagonals through the box from outside it.
        v.push((lo_m - Vec3::new(1.3, 2.1, 0.7), hi_m + Vec3::new(0.9, 1.7, 2.2), (lo, hi)));
        v.push((hi_m + Vec3::new(0.4, 3.1, 1.1), lo_m - Vec3::new(2.3, 0.6, 1.9), (lo, hi)));
    }
    v
}

#[test]
fn a_segment_entering_its_box_near_its_start_gets_the_unclipped_walks_cells_bit_for_bit() {
    let mut nonempty = 0;
    for (from, to, b) in near_cases() {
        let want = unclipped_inside(from, to, b);
        let got = within(from, to, b);
        assert_eq!(bits(&got), bits(&want), "{from} → {to} in {b:?}");
        nonempty += usize::from(!want.is_empty());
    }
    assert!(nonempty >= 40, "the cases must mostly cross their boxes ({nonempty})");
}

#[test]
fn a_segment_entering_its_box_999_m_from_its_start_is_walked_exactly() {
    // Entry 3,996 cells out: still within EXACT_APPROACH_CELLS, so bit for bit.
    assert_eq!(EXACT_APPROACH_CELLS, 4096.0);
    let b = (IVec3::new(4000, 0, 0), IVec3::new(4003, 1, 1));
    for (from, to) in [
        (Vec3::new(1.0, 0.3, 0.2), Vec3::new(1002.0, 0.3, 0.2)),
        (Vec3::new(1.0, 0.3, 0.2), Vec3::new(1002.0, 0.35, 0.25)),
    ] {
        let want = unclipped_inside(from, to, b);
        assert_eq!(want.len(), 4, "x cells 4000..=4003");
        assert_eq!(bits(&within(from, to, b)), bits(&want), "{from} → {to}");
    }
}

#[test]
fn a_segment_entering_its_box_far_from_its_start_gets_the_same_cells_and_t_within_rounding() {
    // Entries 2,000 m (8,000 cells) out, along each axis and direction, boxes away from the
    // origin: the far path starts two cells before the entry and reports `t` along the whole
    // segment. x cells 40..=47 lie at 10..12 m; from x = −1990 m to +15 m (2,005 m), cell
    // 40 is entered at t = (10 + 1990) / 2005 = 0.997506…
    let b = (IVec3::new(40, 2, -6), IVec3::new(47, 5, -3));
    let got = within(Vec3::new(-1990.0, 0.9, -1.1), Vec3::new(15.0, 0.9, -1.1), b);
    assert_eq!(got.iter().map(|c| c.cell.x).collect::<Vec<_>>(), (40..=47).collect::<Vec<_>>());
    assert!(got.iter().all(|c| c.cell.y == 3 && c.cell.z == -5 && c.normal == -Vec3::X));
    for (c, k) in got.iter().zip(40..) {
        let want = (k as f32 * 0.25 + 1990.0) / 2005.0;
        assert!((c.t - want).abs() < 2e-6, "{c:?}: t {want}");
    }
    for a in 0..3 {
        for s in [-1.0f32, 1.0] {
            let (lo, hi) = (IVec3::new(40, 36, -60), IVec3::new(47, 43, -53));
            let centre = (lo + hi + IVec3::ONE).as_vec3() * 0.125 + Vec3::splat(0.07);
            let (mut from, mut to) = (centre, centre);
            from[a] -= s * 2000.0;
            to[a] += s * 5.0;
            let want = unclipped_inside(from, to, (lo, hi));
            let got = within(from, to, (lo, hi));
            assert_eq!(want.len(), 8, "axis {a} sign {s}");
            assert_eq!(
                got.iter().map(|c| (c.cell, c.normal)).collect::<Vec<_>>(),
                want.iter().map(|c| (c.cell, c.normal)).collect::<Vec<_>>(),
                "axis {a} sign {s}"
            );
            // The far path is the more exact one here (the unclipped walk has summed 8,000
            // steps): each cell is entered at its face's coordinate, t = |face − from| / 2005.
            for g in &got {
                let face = if s > 0.0 { g.cell[a] } else { g.cell[a] + 1 } as f32 * 0.25;
                let want = (face - from[a]).abs() / 2005.0;
                assert!((g.t - want).abs() < 2e-6, "axis {a} sign {s}: {g:?}, t {want}");
            }
        }
    }
}

#[test]
fn a_far_segment_that_stops_short_of_its_box_or_points_away_visits_nothing() {
    let b = (IVec3::new(0, 0, 0), IVec3::new(7, 7, 7));
    // Stops 10 m before the box, after 1,990 m of flight.
    assert!(within(Vec3::new(-2000.0, 1.0, 1.0), Vec3::new(-10.0, 1.0, 1.0), b).is_empty());
    // Starts 2,000 m past it and flies away.
    assert!(within(Vec3::new(2000.0, 1.0, 1.0), Vec3::new(4000.0, 1.0, 1.0), b).is_empty());
    // Passes 3 m beside it, parallel.
    assert!(within(Vec3::new(-2000.0, 5.0, 1.0), Vec3::new(2000.0, 5.0, 1.0), b).is_empty());
    assert!(within(Vec3::new(-2000.0, 1.0, -3.0), Vec3::new(2000.0, 1.0, -3.0), b).is_empty());
}

#[test]
fn a_segment_that_is_not_finite_or_an_empty_box_visits_nothing() {
    let b = (IVec3::new(0, 0, 0), IVec3::new(7, 7, 7));
    let (p, q) = (Vec3::new(-1.0, 1.0, 1.0), Vec3::new(3.0, 1.0, 1.0));
    assert_eq!(within(p, q, b).len(), 8);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(within(Vec3::new(bad, 1.0, 1.0), q, b).is_empty());
        assert!(within(p, Vec3::new(3.0, bad, 1.0), b).is_empty());
    }
    assert!(within(p, q, (IVec3::new(0, 5, 0), IVec3::new(7, 4, 7))).is_empty());
}

#[test]
fn a_segment_along_a_cell_boundary_walks_the_cells_above_it() {
    // y = 0.5 m is the boundary between cell rows 1 and 2; a segment lying in that plane (no
    // y motion) walks row 2, the row `floor(y / 0.25)` gives, in both directions.
    for (from, to) in [
        (Vec3::new(0.1, 0.5, 0.1), Vec3::new(0.9, 0.5, 0.1)),
        (Vec3::new(0.9, 0.5, 0.1), Vec3::new(0.1, 0.5, 0.1)),
    ] {
        let mut rows = Vec::new();
        for_each_cell(from, to, |c| {
            rows.push(c.cell.y);
            true
        });
        assert_eq!(rows, [2, 2, 2, 2], "{from} → {to}");
        let got = within(from, to, (IVec3::new(0, 0, 0), IVec3::new(7, 7, 7)));
        assert_eq!(got.iter().map(|c| c.cell.y).collect::<Vec<_>>(), [2, 2, 2, 2]);
    }
}

#[test]
fn a_segment_ending_exactly_on_a_face_enters_the_cell_beyond_it() {
    // 0.1 → 0.5 m along x: faces at 0.25 m (t = 0.15 / 0.4 = 0.375) and 0.5 m (t = 0.375 +
    // 0.25 / 0.4 = 1.0, exact in f32): the end point lies on cell 2's face, so cell 2 is
    // entered at t = 1.
    let mut got = Vec::new();
    for_each_cell(Vec3::new(0.1, 0.1, 0.1), Vec3::new(0.5, 0.1, 0.1), |c| {
        got.push((c.cell.x, c.t));
        true
    });
    assert_eq!(got, [(0, 0.0), (1, 0.375), (2, 1.0)]);
}

#[test]
fn a_long_segment_entering_its_box_near_its_start_is_walked_exactly() {
    // 5,000 m long (20,000 cells), entering its box 10 m (40 cells) from its start: the
    // entry, not the length, decides the exact path, so the cells and `t` are the unclipped
    // walk's, bit for bit.
    let b = (IVec3::new(40, 0, 0), IVec3::new(47, 3, 3));
    for (from, to) in [
        (Vec3::new(0.3, 0.4, 0.6), Vec3::new(5000.3, 0.4, 0.6)),
        (Vec3::new(0.3, 0.4, 0.6), Vec3::new(5000.3, 0.45, 0.62)),
    ] {
        let want = unclipped_inside(from, to, b);
        assert_eq!(want.len(), 8, "x cells 40..=47");
        assert_eq!(bits(&within(from, to, b)), bits(&want), "{from} → {to}");
    }
}
