//! A small dense box of summed bone pushes, built by one event and applied to storage in one
//! clamped pass.
//!
//! A destruction sums a dozen edges' pushes and a random pass per bone before it clamps each
//! bone once (spec §2: the clamp applies to the event's result). [`BoneDelta`] holds those
//! sums in structure-of-arrays rows that line up with the rows of a bone chunk, so
//! [`crate::BoneStorage::apply_delta`] adds and clamps eight bones per instruction. Applying it
//! leaves it zeroed, ready for the next event, so no event pays to clear what it did not use.

use crate::bones::{RowHalf, Sums8};
use glam::{IVec3, Vec3, Vec4};

/// Lanes per row of a [`BoneDelta`]: two rows of a bone chunk (8 bones each). A row starts
/// at the chunk-row boundary at or below the box's first bone, so its two halves line up with
/// chunk rows and a box of at most 7 bones fits in them; lanes outside the box stay zero.
pub const DELTA_ROW: usize = 16;
/// The widest box a [`BoneDelta`] holds along each axis: a 2.5 m block's bones (at most 5)
/// widened by one bone on each side.
pub const DELTA_MAX_DIM: i32 = 7;
const MAX_ROWS: usize = (DELTA_MAX_DIM * DELTA_MAX_DIM) as usize;
/// Entries of one plane: the rows, padded to a power of two of 8-lane groups so that the
/// applying pass indexes groups with a mask instead of a bounds check.
const PLANE: usize = (MAX_ROWS * DELTA_ROW).next_power_of_two();

/// Lanes of a [`DeltaSnapshot`] row: the box's lanes start at lane 8, so that a row can be
/// put back at any lane offset of a delta row with two plain 8-lane copies.
const SNAPSHOT_ROW: usize = 8 + DELTA_ROW;

/// The sums of a [`BoneDelta`] relative to its box (see [`BoneDelta::snapshot_into`]).
#[derive(Clone, Debug, Default)]
pub struct DeltaSnapshot {
    dims: IVec3,
    /// Per row of the box, its four planes.
    rows: Vec<[[f32; SNAPSHOT_ROW]; 4]>,
}

/// Summed pushes for the bones of a box of at most 7³, in rows along x.
///
/// Each bone has its summed offset and the summed lengths of its parts (attribution: what the
/// event asked of the bone, before the clamp). A bone whose summed length is 0 is left alone
/// when the delta is applied.
#[derive(Clone, Debug)]
pub struct BoneDelta {
    lo: IVec3,
    /// The bone x of lane 0 of every row: `lo.x` rounded down to a multiple of 8.
    x0: i32,
    dims: IVec3,
    /// Planes of offsets x, y, z and of summed lengths, each `MAX_ROWS × DELTA_ROW`.
    planes: Box<[[f32; PLANE]; 4]>,
    /// Bit `r` set: row `r` may hold non-zero sums.
    rows: u64,
}

impl Default for BoneDelta {
    fn default() -> Self {
        Self {
            lo: IVec3::ZERO,
            x0: 0,
            dims: IVec3::ONE,
            planes: Box::new([[0.0; PLANE]; 4]),
            rows: 0,
        }
    }
}

impl BoneDelta {
    /// Starts a new event on the inclusive bone box `lo..=hi` (at most 7 bones an axis), all
    /// sums zero. (Every row of the box will be visited when the delta is applied.)
    ///
    /// # Panics
    /// When the box is empty or wider than [`DELTA_MAX_DIM`] along an axis.
    pub fn reset(&mut self, lo: IVec3, hi: IVec3) {
        let dims = hi - lo + IVec3::ONE;
        assert!(
            dims.cmpge(IVec3::ONE).all() && dims.cmple(IVec3::splat(DELTA_MAX_DIM)).all(),
            "bone delta box {lo}..={hi} is not 1 to {DELTA_MAX_DIM} bones an axis"
        );
        self.clear();
        self.lo = lo;
        self.x0 = lo.x & !7;
        self.dims = dims;
        // Every row of the box counts as holding sums: an event's pushes reach nearly all of
        // them, and marking them here keeps the adding loops free of bookkeeping.
        self.rows = (1u64 << (dims.y * dims.z)) - 1;
    }

    /// Zeroes every row that may hold sums.
    pub fn clear(&mut self) {
        let mut rows = self.rows;
        while rows != 0 {
            let r = rows.trailing_zeros() as usize;
            rows &= rows - 1;
            for plane in self.planes.iter_mut() {
                plane[r * DELTA_ROW..(r + 1) * DELTA_ROW].fill(0.0);
            }
        }
        self.rows = 0;
    }

    /// The inclusive bone box.
    pub fn bounds(&self) -> (IVec3, IVec3) {
        (self.lo, self.lo + self.dims - IVec3::ONE)
    }

    /// Index of bone `b`'s first plane entry; `b` must lie in the box.
    #[inline(always)]
    fn index(&self, b: IVec3) -> usize {
        let r = b - self.lo;
        debug_assert!(r.cmpge(IVec3::ZERO).all() && r.cmplt(self.dims).all(), "{b} outside");
        (r.z * self.dims.y + r.y) as usize * DELTA_ROW + (b.x - self.x0) as usize
    }

    /// `lo..=hi` relative to the box's first bone.
    ///
    /// # Panics
    /// When the box leaves the delta's box.
    #[cfg(test)]
    fn relative_box(&self, lo: IVec3, hi: IVec3) -> (IVec3, IVec3) {
        let (r0, r1) = (lo - self.lo, hi - self.lo);
        assert!(
            r0.cmpge(IVec3::ZERO).all() && r1.cmplt(self.dims).all(),
            "box {lo}..={hi} outside the delta box"
        );
        (r0, r1)
    }

    /// Index steps of one bone along x, y and z.
    #[inline(always)]
    fn strides(&self) -> [isize; 3] {
        [1, DELTA_ROW as isize, self.dims.y as isize * DELTA_ROW as isize]
    }

    /// Adds `push` (length `len`) to `count` bones from `start` along axis `A`, all in the
    /// box. `push` must be zero along `A` (an edge pushes across itself, never along it),
    /// which lets the loop skip that component. The plain one-line walk that
    /// [`Self::add_edge_lines`] is tested against (patterns use that).
    ///
    /// # Panics
    /// When a bone of the line lies outside the box.
    #[cfg(test)]
    fn add_line<const A: usize>(&mut self, start: IVec3, count: i32, push: Vec3, len: f32) {
        if count <= 0 {
            return;
        }
        let mut end = start;
        end[A] += count - 1;
        debug_assert!(
            (start - self.lo).cmpge(IVec3::ZERO).all() && (end - self.lo).cmplt(self.dims).all(),
            "line {start}..={end} outside the delta box"
        );
        let step = self.strides()[A] as usize;
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        let (dp, dq) = (push[p], push[q]);
        let k0 = self.index(start);
        let k1 = k0 + (count as usize - 1) * step + 1;
        let [px, py, pz, pl] = &mut *self.planes;
        let (pp, pq) = match A {
            0 => (py, pz),
            1 => (px, pz),
            _ => (px, py),
        };
        // One bounds check per plane, then a strided walk the compiler can see stays inside.
        let (pp, pq, pl) = (&mut pp[k0..k1], &mut pq[k0..k1], &mut pl[k0..k1]);
        let mut k = 0;
        while k < pp.len() {
            pp[k] += dp;
            pq[k] += dq;
            pl[k] += len;
            k += step;
        }
    }

    /// Adds one edge's three lines along axis `A`, each of `count` bones: C from `c`, P from
    /// `c` moved one bone against `sp` along the first other axis, Q from `c` moved one bone
    /// against `sq` along the second (axis order). `pushes` and `lens` are C's, P's and Q's.
    /// The sums are those of three one-line walks in that order (the three lines are
    /// different bones, tested); every push must be zero along `A` (an edge pushes across
    /// itself), which lets the walk skip that component.
    ///
    /// # Panics
    /// When a bone of the lines lies outside the box.
    #[inline(always)]
    pub fn add_edge_lines<const A: usize>(
        &mut self,
        c: IVec3,
        (sp, sq): (i32, i32),
        count: i32,
        pushes: [Vec3; 3],
        lens: [f32; 3],
    ) {
        if count <= 0 {
            return;
        }
        let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
        let strides = self.strides();
        // One check of the box around all three lines.
        let (mut lo, mut hi) = (c - self.lo, c - self.lo);
        hi[A] += count - 1;
        for (axis, s) in [(p, sp), (q, sq)] {
            lo[axis] -= s.max(0);
            hi[axis] -= s.min(0);
        }
        assert!(
            lo.cmpge(IVec3::ZERO).all() && hi.cmplt(self.dims).all(),
            "edge lines from {c} outside the delta box"
        );
        let kc = self.index(c) as isize;
        let k = [kc, kc - sp as isize * strides[p], kc - sq as isize * strides[q]];
        let step = strides[A];
        let [px, py, pz, pl] = &mut *self.planes;
        let (pp, pq) = match A {
            0 => (py, pz),
            1 => (px, pz),
            _ => (px, py),
        };
        // Inside the box every index is below PLANE (checked above); the mask only lets the
        // compiler drop its own checks.
        let m = |i: isize| i as usize & (PLANE - 1);
        if A == 0 {
            // Lines along x are contiguous lanes of one row: four at a time. Lanes past the
            // line (still in the row: it starts at most 8 lanes in and is at most 7 long, so
            // the last group of four ends by lane 16) get +0.0, which changes no sum (a sum
            // that starts at +0.0 is never −0.0).
            const LANE: Vec4 = Vec4::new(0.0, 1.0, 2.0, 3.0);
            let mut i = 0;
            while i < count {
                let on = LANE.cmplt(Vec4::splat((count - i) as f32));
                for l in 0..3 {
                    let at = m(k[l] + i as isize);
                    let add = |plane: &mut [f32; PLANE], v: f32| {
                        let four: &mut [f32; 4] =
                            (&mut plane[at..at + 4]).try_into().expect("4 lanes in the plane");
                        let sum =
                            Vec4::from_array(*four) + Vec4::select(on, Vec4::splat(v), Vec4::ZERO);
                        *four = sum.to_array();
                    };
                    add(pp, pushes[l][p]);
                    add(pq, pushes[l][q]);
                    add(pl, lens[l]);
                }
                i += 4;
            }
            return;
        }
        for i in 0..count as isize {
            let o = i * step;
            for l in 0..3 {
                let at = m(k[l] + o);
                pp[at] += pushes[l][p];
                pq[at] += pushes[l][q];
                pl[at] += lens[l];
            }
        }
    }

    /// Adds `f(k)` for `k = 0, 1, …` to the bones `lo..=hi` (inclusive, in the box) in
    /// (z, y, x) order, `f` giving a push and its length. Tests only: the rules add through
    /// the 8-lane rows.
    #[cfg(test)]
    pub(crate) fn add_each(&mut self, lo: IVec3, hi: IVec3, mut f: impl FnMut() -> (Vec3, f32)) {
        let (r0, r1) = self.relative_box(lo, hi);
        let w = (r1.x - r0.x + 1) as usize;
        let xs = (lo.x - self.x0) as usize;
        let [px, py, pz, pl] = &mut *self.planes;
        for z in r0.z..=r1.z {
            for y in r0.y..=r1.y {
                let k0 = (z * self.dims.y + y) as usize * DELTA_ROW + xs;
                for k in k0..k0 + w {
                    let (v, len) = f();
                    px[k] += v.x;
                    py[k] += v.y;
                    pz[k] += v.z;
                    pl[k] += len;
                }
            }
        }
    }

    /// The summed offset of bone `b` (zero outside the box).
    pub fn get(&self, b: IVec3) -> Vec3 {
        let r = b - self.lo;
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(self.dims).any() {
            return Vec3::ZERO;
        }
        let k = self.index(b);
        Vec3::new(self.planes[0][k], self.planes[1][k], self.planes[2][k])
    }

    /// The summed push length of bone `b` (zero outside the box). Tests only.
    #[cfg(test)]
    pub(crate) fn len_at(&self, b: IVec3) -> f32 {
        let r = b - self.lo;
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(self.dims).any() {
            return 0.0;
        }
        self.planes[3][self.index(b)]
    }

    /// Copies the sums into `out`, relative to the box, to be read back for another box of
    /// the same size (see [`DeltaSnapshot::half_row_sums`]).
    pub fn snapshot_into(&self, out: &mut DeltaSnapshot) {
        let rows = (self.dims.y * self.dims.z) as usize;
        let off = self.lane_offset();
        out.dims = self.dims;
        out.rows.clear();
        out.rows.resize(rows, [[0.0; SNAPSHOT_ROW]; 4]);
        for (r, row) in out.rows.iter_mut().enumerate() {
            for (plane, saved) in self.planes.iter().zip(row.iter_mut()) {
                // Lane `off` (the box's first bone) goes to lane 8; the lanes before the box
                // are zero, so the snapshot's lanes below 8 are too.
                saved[8 - off..SNAPSHOT_ROW - off]
                    .copy_from_slice(&plane[r * DELTA_ROW..(r + 1) * DELTA_ROW]);
            }
        }
    }

    /// Lane of the box's first bone in every row (0..8).
    #[inline(always)]
    fn lane_offset(&self) -> usize {
        (self.lo.x - self.x0) as usize & 7
    }

    /// Forgets the row marks once every row was taken.
    pub(crate) fn forget_rows(&mut self) {
        self.rows = 0;
    }
}

impl crate::bones::RowSums for BoneDelta {
    /// Takes the half row's sums, leaving zeros.
    #[inline(always)]
    fn half_row_sums(&mut self, RowHalf { row, half }: RowHalf) -> Sums8 {
        // Rows past the box read as zero; the mask only lets the compiler drop its checks.
        let at = (row * DELTA_ROW + 8 * half) & (PLANE - 1) & !7;
        self.planes.each_mut().map(|p| {
            let lanes: &mut [f32; 8] = (&mut p[at..at + 8]).try_into().expect("8 lanes");
            core::mem::take(lanes)
        })
    }
}

impl DeltaSnapshot {
    /// The sums of the eight bones `at` (lanes `8 · half .. 8 · half + 8` of box row `row`, in
    /// the four planes), as they lie in a delta row whose box's first bone is at lane
    /// `first_lane` (0..8).
    #[inline(always)]
    pub fn half_row_sums(&self, RowHalf { row, half }: RowHalf, first_lane: usize) -> Sums8 {
        let from = 8 * (half & 1) + 8 - (first_lane & 7);
        let row = &self.rows[row];
        core::array::from_fn(|p| row[p][from..from + 8].try_into().expect("8 lanes"))
    }

    /// The sum and the summed length at `rel` (relative to the box's first bone; zero
    /// outside the box).
    pub fn get(&self, rel: IVec3) -> (Vec3, f32) {
        if rel.cmplt(IVec3::ZERO).any() || rel.cmpge(self.dims).any() {
            return (Vec3::ZERO, 0.0);
        }
        let row = &self.rows[(rel.z * self.dims.y + rel.y) as usize];
        let i = 8 + rel.x as usize;
        (Vec3::new(row[0][i], row[1][i], row[2][i]), row[3][i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_boxes_sum_per_bone_and_read_back() {
        let mut d = BoneDelta::default();
        d.reset(IVec3::new(-2, 0, 3), IVec3::new(3, 5, 9));
        d.add_line::<2>(IVec3::new(-1, 1, 4), 3, Vec3::new(0.5, 0.25, 0.0), 0.7);
        d.add_line::<0>(IVec3::new(-1, 1, 5), 2, Vec3::new(0.0, 1.0, -1.0), 2.0);
        assert_eq!(d.get(IVec3::new(-1, 1, 4)), Vec3::new(0.5, 0.25, 0.0));
        assert_eq!(d.get(IVec3::new(-1, 1, 5)), Vec3::new(0.5, 1.25, -1.0));
        assert_eq!(d.len_at(IVec3::new(-1, 1, 5)), 2.7);
        assert_eq!(d.get(IVec3::new(0, 1, 5)), Vec3::new(0.0, 1.0, -1.0));
        assert_eq!(d.get(IVec3::new(-1, 1, 7)), Vec3::ZERO);
        assert_eq!(d.get(IVec3::new(-9, 1, 5)), Vec3::ZERO);
        let mut n = 0.0;
        d.add_each(IVec3::new(0, 0, 3), IVec3::new(1, 0, 4), || {
            n += 1.0;
            (Vec3::splat(n), n)
        });
        // (z, y, x) order: (0,0,3) got 1, (1,0,3) 2, (0,0,4) 3, (1,0,4) 4.
        assert_eq!(d.get(IVec3::new(1, 0, 3)), Vec3::splat(2.0));
        assert_eq!(d.get(IVec3::new(0, 0, 4)), Vec3::splat(3.0));
    }

    #[test]
    fn an_edges_three_lines_sum_as_three_separate_lines() {
        // Every axis and sign pair, counts 1..=5, boxes starting at every lane offset of a
        // chunk row, negative coordinates; sums bit for bit those of `add_line`.
        fn edge<const A: usize>(lo: IVec3, c: IVec3, s: (i32, i32), n: i32, k: f32) {
            let (p, q) = [(1, 2), (0, 2), (0, 1)][A];
            let unit = |a: usize| IVec3::from_array(core::array::from_fn(|i| (i == a) as i32));
            let push = |f: f32| {
                let mut v = Vec3::ZERO;
                v[p] = 0.3 * f + k;
                v[q] = -0.7 * f;
                v
            };
            let (mut one, mut three) = (BoneDelta::default(), BoneDelta::default());
            for d in [&mut one, &mut three] {
                d.reset(lo, lo + IVec3::splat(6));
                // Something there already, as after earlier edges.
                d.add_each(lo, lo + IVec3::splat(6), || (Vec3::splat(0.125), 0.1));
            }
            let starts = [c, c - unit(p) * s.0, c - unit(q) * s.1];
            let (pushes, lens) = ([push(1.0), push(0.5), push(0.25)], [0.9 + k, 0.4, 0.2]);
            one.add_edge_lines::<A>(c, s, n, pushes, lens);
            for i in 0..3 {
                three.add_line::<A>(starts[i], n, pushes[i], lens[i]);
            }
            let bits = |d: &BoneDelta| -> Vec<[u32; 4]> {
                let (lo, hi) = d.bounds();
                let mut v = Vec::new();
                for z in lo.z..=hi.z {
                    for y in lo.y..=hi.y {
                        for x in lo.x..=hi.x {
                            let b = IVec3::new(x, y, z);
                            let g = d.get(b);
                            v.push([g.x, g.y, g.z, d.len_at(b)].map(f32::to_bits));
                        }
                    }
                }
                v
            };
            assert_eq!(bits(&one), bits(&three), "axis {A}, lo {lo}, c {c}, signs {s:?}, n {n}");
        }
        for x0 in -9..-1 {
            let lo = IVec3::new(x0, -3, 2);
            for n in 1..=5 {
                for s in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                    let k = x0 as f32 * 0.01;
                    edge::<0>(
                        lo,
                        lo + IVec3::new(0, 1 + (s.0 > 0) as i32, 1 + (s.1 > 0) as i32),
                        s,
                        n,
                        k,
                    );
                    edge::<1>(
                        lo,
                        lo + IVec3::new(1 + (s.0 > 0) as i32, 0, 1 + (s.1 > 0) as i32),
                        s,
                        n,
                        k,
                    );
                    edge::<2>(
                        lo,
                        lo + IVec3::new(1 + (s.0 > 0) as i32, 1 + (s.1 > 0) as i32, 0),
                        s,
                        n,
                        k,
                    );
                }
            }
        }
    }

    #[test]
    fn reset_clears_what_the_last_event_left() {
        let mut d = BoneDelta::default();
        d.reset(IVec3::ZERO, IVec3::splat(6));
        d.add_line::<1>(IVec3::new(6, 0, 6), 7, Vec3::new(1.0, 0.0, 1.0), 1.0);
        d.reset(IVec3::ZERO, IVec3::splat(6));
        assert!(d.planes.iter().all(|p| p.iter().all(|&v| v == 0.0)));
    }

    #[test]
    #[should_panic(expected = "outside the delta box")]
    fn a_box_leaving_the_delta_box_is_refused() {
        let mut d = BoneDelta::default();
        d.reset(IVec3::ZERO, IVec3::splat(3));
        d.add_each(IVec3::new(0, 0, 2), IVec3::new(0, 0, 4), || (Vec3::X, 1.0));
    }
}
