//! The end-of-tick pass over every bone moved this tick: no inverted cells (spec §2).
//!
//! The `MaxBoneOffset` clamp runs after each event (in the trigger that moved the bones);
//! this pass then keeps every two bones adjacent along an axis in order along that axis,
//! at least `min_bone_gap_m` apart. SE1 wrote such a guard (`FixBone`) and never called it.
//!
//! # Work bounded by storage
//!
//! The pass starts from the bones of the boxes the tick's writes logged, but only from those
//! storage holds, plus the rest bones just outside storage that sit next to a stored bone
//! (the *halo*): it meets the boxes' chunks through the chunk index, marks seeds in a 512-bit
//! mask per chunk (which also removes duplicates), and lists them in the global (z, y, x)
//! order the pass has always used. A box as large as an explosion's radius costs no more
//! than the grid's storage.
//!
//! Why leaving out the other lattice points of the boxes changes nothing: such a point is not
//! stored, so it is at rest (zero) and has never been written, and so are its six axis
//! neighbours (none of them is stored either, or the point would be in the halo). Every pair
//! it would be checked in is two rest bones, `1 m` apart, more than any valid gap (`0..1 m`):
//! the pass reads them, finds nothing to fix and queues nothing. So the pass does the same
//! fixes in the same order (tested against the old seeding, bit for bit:
//! `the_pass_from_stored_bones_equals_the_pass_from_every_lattice_point_bit_for_bit`). A
//! halo bone, though, is kept: it can fix a stored neighbour pressed against it before that
//! neighbour's own turn, and leaving it out changes results (that test fails without it).
//! Only the pass's safety cap, `64 · (seeds + 1)` proportional fixes before it switches to
//! zeroing, counts fewer seeds. No golden scenario comes near it (at most 1.1 fixes a seed;
//! `tests/golden_scenarios.rs`, `tests/determinism.rs` keep their hashes), and the
//! pass terminates without it (every proportional fix moves a pair by at least
//! [`GAP_SLACK_M`] towards rest, and components only shrink).

use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::IVec3;
use std::collections::{BTreeMap, VecDeque};

/// Extra metres a fixed pair is given beyond the gap, so rounding never leaves it short.
pub const GAP_SLACK_M: f32 = 1e-5;

/// Proportional fixes the pass may make per seed before it sets the violating components to
/// rest instead (the safety cap `CAP_PER_SEED · (seeds + 1)`, counted in `u64`).
pub const CAP_PER_SEED: u64 = 64;

/// What the pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GapReport {
    /// Pairs moved apart proportionally.
    pub pairs_fixed: u64,
    /// Pairs whose components were set to rest because the proportional fix did not settle.
    pub pairs_zeroed: u64,
}

/// Counters of this tick's constraint pass.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConstraintStats {
    /// Bones the pass started from (seeds).
    pub bones_checked: u64,
    /// Bones clamped to a lowered `MaxBoneOffset` (only on a tick whose configuration
    /// tightened the limits).
    pub bones_clamped: u64,
    /// Whether this tick re-established spec §2 over every stored bone because the
    /// configuration lowered `max_bone_offset_m` or raised `min_bone_gap_m`.
    pub limits_tightened: bool,
    /// Result of the pass.
    pub gaps: GapReport,
}

/// The bone limits the constraint pass last enforced, so that a configuration swapped in by
/// the app (a scenario's `Configure`, a replay's `config` line, the sandbox's tuning) that
/// lowers `max_bone_offset_m` or raises `min_bone_gap_m` is noticed on the tick it applies,
/// whichever way it came in.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq)]
pub struct AppliedBoneLimits(pub Option<(f32, f32)>);

impl AppliedBoneLimits {
    /// The limits of `config`: `(max_bone_offset_m, min_bone_gap_m)`.
    pub fn of(config: &SimulationConfiguration) -> Self {
        let bd = &config.bone_deformation;
        Self(Some((bd.max_bone_offset_m, bd.min_bone_gap_m)))
    }

    /// Whether `next` is stricter than these limits on either count.
    pub fn tightened_by(&self, next: &Self) -> bool {
        match (self.0, next.0) {
            (Some((m0, g0)), Some((m1, g1))) => m1 < m0 || g1 > g0,
            _ => false,
        }
    }
}

/// Makes every axis-adjacent pair around `seeds` keep `gap` metres between their deformed
/// positions along their axis (seeds in any order, duplicates allowed: they are sorted by
/// (z, y, x) first). The pass of [`enforce_min_gap_in_boxes`] with an explicit seed list.
///
/// A violating pair `(lo, hi)` along axis `a` has `1 + o_hi − o_lo < gap`. At least one of
/// `o_lo > 0` or `o_hi < 0` then holds, so the pair is fixed by moving only those components
/// toward zero, in proportion to their size. Components only ever shrink, so the fix never
/// lengthens a bone (the `MaxBoneOffset` clamp stays true) and the worklist terminates; a
/// hard cap switches to setting the pair's components to zero, which always settles.
pub fn enforce_min_gap(bones: &mut BoneStorage, seeds: &[IVec3], gap: f32) -> GapReport {
    let mut seeds = seeds.to_vec();
    seeds.sort_by_key(|b| (b.z, b.y, b.x));
    seeds.dedup();
    settle(bones, seeds, gap)
}

/// The no-inversion pass from the bones of the boxes `boxes` that storage holds (and the
/// rest bones next to them; see the module docs): the same fixes, in the same order, as
/// [`enforce_min_gap`] from every lattice point of the boxes, in time and memory bounded by
/// the stored chunks the boxes meet. Returns the report and the number of seeds.
pub fn enforce_min_gap_in_boxes(
    bones: &mut BoneStorage,
    boxes: &[(IVec3, IVec3)],
    gap: f32,
) -> (GapReport, u64) {
    let mut set = SeedSet::new(bones);
    for &(lo, hi) in boxes {
        set.add_box(lo, hi);
    }
    let seeds = set.into_seeds();
    let n = seeds.len() as u64;
    (settle(bones, seeds, gap), n)
}

/// The no-inversion pass from every stored bone (and the rest bones next to storage): what a
/// tick runs when the configuration tightened the limits. Returns the report and the number
/// of seeds.
pub fn enforce_min_gap_everywhere(bones: &mut BoneStorage, gap: f32) -> (GapReport, u64) {
    let mut set = SeedSet::new(bones);
    set.add_all();
    let seeds = set.into_seeds();
    let n = seeds.len() as u64;
    (settle(bones, seeds, gap), n)
}

/// The worklist pass from `seeds` (in the order given, distinct).
fn settle(bones: &mut BoneStorage, seeds: Vec<IVec3>, gap: f32) -> GapReport {
    let cap = CAP_PER_SEED.saturating_mul((seeds.len() as u64).saturating_add(1));
    let mut report = GapReport::default();
    let mut work: VecDeque<IVec3> = seeds.into();
    while let Some(b) = work.pop_front() {
        for a in 0..3 {
            let e = IVec3::AXES[a];
            for (lo, hi) in [(b - e, b), (b, b + e)] {
                let (mut vlo, mut vhi) = (bones.get(lo), bones.get(hi));
                let deformed_gap = BONE_SPACING_M + vhi[a] - vlo[a];
                if deformed_gap >= gap {
                    continue;
                }
                let avail_lo = vlo[a].max(0.0);
                let avail_hi = (-vhi[a]).max(0.0);
                if report.pairs_fixed < cap {
                    let total = avail_lo + avail_hi;
                    let excess = (gap + GAP_SLACK_M - deformed_gap).min(total);
                    vlo[a] -= excess * (avail_lo / total);
                    vhi[a] += excess * (avail_hi / total);
                    report.pairs_fixed = report.pairs_fixed.saturating_add(1);
                } else {
                    vlo[a] -= avail_lo;
                    vhi[a] += avail_hi;
                    report.pairs_zeroed = report.pairs_zeroed.saturating_add(1);
                }
                // Only a non-zero component is ever written, so only stored bones are.
                if avail_lo > 0.0 {
                    let _ = bones.set(lo, vlo);
                    work.push_back(lo);
                }
                if avail_hi > 0.0 {
                    let _ = bones.set(hi, vhi);
                    work.push_back(hi);
                }
            }
        }
    }
    report
}

/// Rows of a chunk's seed mask: row `lz · 8 + ly`, bit `lx`.
type Rows = [u8; 64];

/// The seeds of one pass, chunk by chunk: stored chunks and the unstored chunks next to them.
struct SeedSet<'a> {
    bones: &'a BoneStorage,
    /// Per stored chunk number, its entry (or `u32::MAX`).
    stored: Vec<u32>,
    /// Unstored chunks looked at, by (z, y, x): their entry, or `u32::MAX` when no face
    /// touches a stored chunk.
    halo: BTreeMap<[i32; 3], u32>,
    /// Per chunk met: its coordinate, the seeds marked, the bones that may be seeds (all of a
    /// stored chunk; of an unstored one the layers facing stored chunks).
    entries: Vec<(IVec3, Rows, Rows)>,
    /// Every candidate chunk has its entry (after a box larger than them all).
    complete: bool,
}

impl<'a> SeedSet<'a> {
    fn new(bones: &'a BoneStorage) -> Self {
        Self {
            bones,
            stored: vec![u32::MAX; bones.chunk_count()],
            halo: BTreeMap::new(),
            entries: Vec::new(),
            complete: false,
        }
    }

    /// The entry of chunk `c`, made on first use; `None` for an unstored chunk with no stored
    /// face neighbour (no bone of it can be a seed).
    fn entry(&mut self, c: IVec3) -> Option<usize> {
        if let Some(n) = self.bones.chunk_number(c) {
            if self.stored[n] == u32::MAX {
                self.stored[n] = self.entries.len() as u32;
                self.entries.push((c, [0; 64], [0xff; 64]));
            }
            return Some(self.stored[n] as usize);
        }
        let key = [c.z, c.y, c.x];
        if let Some(&e) = self.halo.get(&key) {
            return (e != u32::MAX).then_some(e as usize);
        }
        let allowed = self.halo_rows(c);
        let e = if allowed == [0; 64] {
            u32::MAX
        } else {
            self.entries.push((c, [0; 64], allowed));
            (self.entries.len() - 1) as u32
        };
        self.halo.insert(key, e);
        (e != u32::MAX).then_some(e as usize)
    }

    /// The bones of unstored chunk `c` next to a stored bone: its face layers towards stored
    /// chunks.
    fn halo_rows(&self, c: IVec3) -> Rows {
        let mut rows = [0u8; 64];
        for a in 0..3 {
            for (dir, layer) in [(-1, 0usize), (1, 7usize)] {
                let mut n = c;
                n[a] += dir;
                if !self.bones.has_chunk(n) {
                    continue;
                }
                match a {
                    0 => rows.iter_mut().for_each(|r| *r |= 1 << layer),
                    1 => (0..8).for_each(|lz| rows[lz * 8 + layer] = 0xff),
                    _ => (0..8).for_each(|ly| rows[layer * 8 + ly] = 0xff),
                }
            }
        }
        rows
    }

    /// Makes the entries of every candidate chunk: each stored chunk and its face neighbours.
    fn complete(&mut self) {
        if self.complete {
            return;
        }
        self.complete = true;
        let bones = self.bones;
        for &c in bones.chunk_coords() {
            self.entry(c);
            for a in 0..3 {
                for dir in [-1, 1] {
                    let mut n = c;
                    n[a] += dir;
                    self.entry(n);
                }
            }
        }
    }

    /// Marks the bones of the box `lo..=hi` that can be seeds.
    fn add_box(&mut self, lo: IVec3, hi: IVec3) {
        let Some((ilo, ihi)) = self.bones.chunk_box() else {
            return;
        };
        if lo.cmpgt(hi).any() {
            return;
        }
        // Candidates lie in the index box widened by one chunk.
        let clo = (lo >> 3i32).max(ilo - IVec3::ONE);
        let chi = (hi >> 3i32).min(ihi + IVec3::ONE);
        if clo.cmpgt(chi).any() {
            return;
        }
        let edge = BoneStorage::CHUNK_EDGE;
        let (lo, hi) = (lo.max(clo * edge), hi.min(chi * edge + IVec3::splat(edge - 1)));
        let d = (chi - clo + IVec3::ONE).as_i64vec3();
        let volume = d.x.saturating_mul(d.y).saturating_mul(d.z);
        let candidates = 7 * self.bones.chunk_count() as i64;
        if volume > candidates {
            // A box wider than storage: walk the candidate chunks, not the box.
            self.complete();
            for e in &mut self.entries {
                if e.0.cmpge(clo).all() && e.0.cmple(chi).all() {
                    mark(e, lo, hi);
                }
            }
        } else {
            for z in clo.z..=chi.z {
                for y in clo.y..=chi.y {
                    for x in clo.x..=chi.x {
                        if let Some(i) = self.entry(IVec3::new(x, y, z)) {
                            mark(&mut self.entries[i], lo, hi);
                        }
                    }
                }
            }
        }
    }

    /// Marks every candidate bone.
    fn add_all(&mut self) {
        self.complete();
        for e in &mut self.entries {
            e.1 = e.2;
        }
    }

    /// The seeds in global (z, y, x) order.
    fn into_seeds(mut self) -> Vec<IVec3> {
        let entries = &mut self.entries;
        entries.sort_unstable_by_key(|e| (e.0.z, e.0.y, e.0.x));
        let count: u32 = entries.iter().flat_map(|e| e.1).map(u8::count_ones).sum();
        let mut seeds = Vec::with_capacity(count as usize);
        let mut i = 0;
        while i < entries.len() {
            // Chunks of one chunk layer (z), then of one chunk row (y) within it.
            let cz = entries[i].0.z;
            let j = i + entries[i..].iter().take_while(|e| e.0.z == cz).count();
            for lz in 0..8 {
                let mut k = i;
                while k < j {
                    let cy = entries[k].0.y;
                    let m = k + entries[k..j].iter().take_while(|e| e.0.y == cy).count();
                    for ly in 0..8 {
                        for e in &entries[k..m] {
                            let mut bits = e.1[(lz * 8 + ly) as usize];
                            let base = e.0 * BoneStorage::CHUNK_EDGE;
                            while bits != 0 {
                                let lx = bits.trailing_zeros() as i32;
                                bits &= bits - 1;
                                seeds.push(base + IVec3::new(lx, ly, lz));
                            }
                        }
                    }
                    k = m;
                }
            }
            i = j;
        }
        seeds
    }
}

/// Marks in `e` (a chunk's entry) the bones of the box `lo..=hi` that may be seeds.
fn mark(e: &mut (IVec3, Rows, Rows), lo: IVec3, hi: IVec3) {
    let base = e.0 * BoneStorage::CHUNK_EDGE;
    let l0 = (lo - base).max(IVec3::ZERO);
    let l1 = (hi.min(base + IVec3::splat(7)) - base).min(IVec3::splat(7));
    if l0.cmpgt(l1).any() {
        return;
    }
    let bits = ((1u16 << (l1.x + 1)) - (1u16 << l0.x)) as u8;
    for lz in l0.z..=l1.z {
        for ly in l0.y..=l1.y {
            let r = (lz * 8 + ly) as usize;
            e.1[r] |= bits & e.2[r];
        }
    }
}

/// Whether any axis-adjacent pair among the stored bones (and the rest bones next to them)
/// is closer than `gap` (minus a rounding tolerance): the invariant tests and the soak
/// benchmark check. Walks each stored chunk's planes directly, so a check of every bone is
/// cheap enough to run after every tick.
pub fn find_inverted_pair(bones: &BoneStorage, gap: f32) -> Option<(IVec3, IVec3, f32)> {
    const STRIDE: [usize; 3] = [1, 8, 64];
    let limit = gap - 1e-5;
    let mut chunks: Vec<IVec3> = bones.chunk_coords().to_vec();
    chunks.sort_unstable_by_key(|c| (c.z, c.y, c.x));
    for c in chunks {
        let planes = bones.chunk_planes(c).expect("a stored chunk");
        let base = c * BoneStorage::CHUNK_EDGE;
        for a in 0..3 {
            let e = IVec3::AXES[a];
            let p = planes[a];
            let up = bones.chunk_planes(c + e).map(|n| n[a]);
            let down_stored = bones.has_chunk(c - e);
            for (i, &v) in p.iter().enumerate() {
                let l = IVec3::new((i & 7) as i32, ((i >> 3) & 7) as i32, (i >> 6) as i32);
                // (b, b + e): inside the chunk, or across its upper face.
                let hi = if l[a] < 7 {
                    p[i + STRIDE[a]]
                } else {
                    up.map_or(0.0, |u| u[i - 7 * STRIDE[a]])
                };
                let d = BONE_SPACING_M + hi - v;
                if d < limit {
                    return Some((base + l, base + l + e, d));
                }
                // (b − e, b) across the lower face, where that neighbour is a rest bone
                // outside storage (a stored one checks the pair itself).
                if l[a] == 0 && !down_stored {
                    let d = BONE_SPACING_M + v;
                    if d < limit {
                        return Some((base + l - e, base + l, d));
                    }
                }
            }
        }
    }
    None
}

/// The last system of a tick: the no-inversion pass over the bones each grid touched. On a
/// tick whose configuration lowered `max_bone_offset_m` or raised `min_bone_gap_m` (spec §2
/// must hold under the new limits at once), every stored bone is first clamped to the new
/// `MaxBoneOffset`, keeping its direction, and the pass runs over every stored bone.
pub fn bone_constraint_system(
    config: Res<SimulationConfiguration>,
    mut stats: ResMut<ConstraintStats>,
    mut applied: ResMut<AppliedBoneLimits>,
    mut grids: Query<&mut BoneStorage>,
) {
    *stats = ConstraintStats::default();
    let now = AppliedBoneLimits::of(&config);
    let tightened = applied.tightened_by(&now);
    *applied = now;
    stats.limits_tightened = tightened;
    let bd = &config.bone_deformation;
    let gap = bd.min_bone_gap_m;
    for mut bones in grids.iter_mut() {
        let (r, seeds) = if tightened {
            // The tick's own writes are covered by the pass over everything; the clamp's and
            // the pass's writes are what the views must follow, with the tick's own.
            let drained = bones.take_touched();
            bones.set_drained(drained);
            stats.bones_clamped += bones.clamp_all(bd.max_bone_offset_m);
            enforce_min_gap_everywhere(&mut bones, gap)
        } else if bones.touched().is_empty() {
            if !bones.no_inversion_writes().is_empty() || !bones.drained().is_empty() {
                bones.set_no_inversion_writes(Vec::new());
                bones.set_drained(Vec::new());
            }
            continue;
        } else {
            let boxes = bones.take_touched();
            let r = enforce_min_gap_in_boxes(&mut bones, &boxes, gap);
            // Not seeds for the next tick, but kept for views (what the tick's triggers wrote).
            bones.set_drained(boxes);
            r
        };
        stats.bones_checked += seeds;
        stats.gaps.pairs_fixed = stats.gaps.pairs_fixed.saturating_add(r.pairs_fixed);
        stats.gaps.pairs_zeroed = stats.gaps.pairs_zeroed.saturating_add(r.pairs_zeroed);
        // The pass's own writes: not seeds for the next tick, but kept for views.
        let written = bones.take_touched();
        bones.set_no_inversion_writes(written);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn opposed_bones_are_pushed_apart_to_the_gap() {
        let mut s = BoneStorage::new();
        s.set(IVec3::ZERO, Vec3::new(0.6, 0.2, 0.0)).unwrap();
        s.set(IVec3::X, Vec3::new(-0.5, 0.0, 0.0)).unwrap();
        let r = enforce_min_gap(&mut s, &[IVec3::ZERO], 0.1);
        assert!(r.pairs_fixed >= 1);
        let d = 1.0 + s.get(IVec3::X).x - s.get(IVec3::ZERO).x;
        assert!(d >= 0.1, "{d}");
        // Only the violating axis changes.
        assert_eq!(s.get(IVec3::ZERO).y, 0.2);
        assert!(find_inverted_pair(&s, 0.1).is_none());
    }

    #[test]
    fn a_bone_next_to_unstored_rest_bones_is_fixed_alone() {
        let mut s = BoneStorage::new();
        s.set(IVec3::ZERO, Vec3::new(0.0, 0.0, -0.99)).unwrap();
        enforce_min_gap(&mut s, &[IVec3::ZERO], 0.1);
        assert!(s.get(IVec3::ZERO).z >= -0.9 - 1e-6);
        assert!(find_inverted_pair(&s, 0.1).is_none());
    }

    #[test]
    fn fixes_never_lengthen_a_bone() {
        let mut s = BoneStorage::new();
        for x in 0..6 {
            let sign = if x % 2 == 0 { 1.0 } else { -1.0 };
            s.set(IVec3::new(x, 0, 0), Vec3::new(0.9 * sign, 0.1, 0.0)).unwrap();
        }
        let before: Vec<f32> = (0..6).map(|x| s.get(IVec3::new(x, 0, 0)).length()).collect();
        let seeds: Vec<IVec3> = (0..6).map(|x| IVec3::new(x, 0, 0)).collect();
        enforce_min_gap(&mut s, &seeds, 0.1);
        for x in 0..6 {
            assert!(s.get(IVec3::new(x, 0, 0)).length() <= before[x as usize] + 1e-6);
        }
        assert!(find_inverted_pair(&s, 0.1).is_none());
    }

    /// A tiny deterministic stream for the comparisons below.
    struct XorShift(u32);

    impl XorShift {
        /// Uniform in [-1, 1).
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            (self.0 >> 8) as f32 / (1 << 23) as f32 - 1.0
        }

        fn below(&mut self, n: i32) -> i32 {
            ((self.next() + 1.0) * 0.5 * n as f32) as i32
        }
    }

    /// Storage of a few chunks (some touching, one apart), every stored bone offset by up to
    /// `amp` per component, so that pairs inside storage and across its faces (towards the
    /// rest bones outside) are inverted.
    fn scrambled(rng: &mut XorShift, amp: f32) -> BoneStorage {
        let mut s = BoneStorage::new();
        for (lo, hi) in [
            (IVec3::new(0, 0, 0), IVec3::new(15, 7, 7)),
            (IVec3::new(0, 8, 0), IVec3::new(7, 15, 7)),
            (IVec3::new(-8, -8, 8), IVec3::new(-1, -1, 15)),
            (IVec3::new(40, 0, -16), IVec3::new(47, 7, -9)),
        ] {
            s.ensure_box(lo, hi).unwrap();
        }
        let stored: Vec<IVec3> = s.iter_stored().map(|(b, _)| b).collect();
        for b in stored {
            let v = Vec3::new(rng.next(), rng.next(), rng.next()) * amp;
            s.set(b, v).unwrap();
        }
        s.take_touched();
        s
    }

    fn bits(s: &BoneStorage) -> Vec<(IVec3, [u32; 3])> {
        s.iter_stored().map(|(b, v)| (b, v.to_array().map(f32::to_bits))).collect()
    }

    #[test]
    fn the_pass_from_stored_bones_equals_the_pass_from_every_lattice_point_bit_for_bit() {
        // The pass used to seed every lattice point of every touched box. Seeding only the
        // bones storage holds, and the rest bones next to them, must make the same fixes in
        // the same order: the same bones, bit for bit, and the same counts. Boxes inside,
        // across and far beyond storage, overlapping, in any order.
        let mut rng = XorShift(0x9e37_79b9);
        let mut rounds_with_fixes = 0;
        for round in 0..24 {
            let amp = [0.6, 0.95, 1.0][round % 3];
            let gap = [0.1, 0.5, 0.9][(round / 3) % 3];
            let mut fast = scrambled(&mut rng, amp);
            let mut slow = fast.clone();
            let mut boxes = Vec::new();
            for _ in 0..1 + rng.below(4) {
                let lo = IVec3::new(rng.below(60) - 14, rng.below(28) - 12, rng.below(36) - 20);
                let size = IVec3::new(rng.below(16), rng.below(16), rng.below(16));
                boxes.push((lo, lo + size));
            }
            if round % 4 == 0 {
                boxes.push((IVec3::splat(-30), IVec3::splat(50)));
            }
            let mut seeds = Vec::new();
            for &(lo, hi) in &boxes {
                for z in lo.z..=hi.z {
                    for y in lo.y..=hi.y {
                        for x in lo.x..=hi.x {
                            seeds.push(IVec3::new(x, y, z));
                        }
                    }
                }
            }
            let want = enforce_min_gap(&mut slow, &seeds, gap);
            let (got, n) = enforce_min_gap_in_boxes(&mut fast, &boxes, gap);
            assert_eq!(got, want, "round {round}");
            rounds_with_fixes += (want.pairs_fixed > 0) as u32;
            assert_eq!(want.pairs_zeroed, 0, "round {round} reached the cap");
            assert!(n <= seeds.len() as u64);
            assert_eq!(bits(&fast), bits(&slow), "round {round}");
        }
        assert!(rounds_with_fixes >= 12, "only {rounds_with_fixes} rounds had work");
    }

    #[test]
    fn the_pass_over_everything_equals_the_pass_from_a_box_around_storage() {
        let mut rng = XorShift(0x1234_5678);
        let mut all = scrambled(&mut rng, 0.95);
        let mut boxed = all.clone();
        let (a, n_all) = enforce_min_gap_everywhere(&mut all, 0.3);
        let (b, n_box) =
            enforce_min_gap_in_boxes(&mut boxed, &[(IVec3::splat(-100), IVec3::splat(100))], 0.3);
        assert_eq!((a, n_all), (b, n_box));
        assert_eq!(bits(&all), bits(&boxed));
        assert!(find_inverted_pair(&all, 0.3).is_none());
    }

    #[test]
    fn a_box_of_any_size_costs_only_the_stored_bones_and_their_neighbours() {
        // One stored chunk: 512 bones, and 6 · 64 rest bones next to its faces. A box covering
        // ±2³⁰ bones (once, an out-of-memory abort) seeds no more than those.
        let mut s = BoneStorage::new();
        s.ensure_box(IVec3::ZERO, IVec3::splat(7)).unwrap();
        s.set(IVec3::new(7, 3, 3), Vec3::new(0.95, 0.0, 0.0)).unwrap();
        s.take_touched();
        let huge = (IVec3::splat(-(1 << 30)), IVec3::splat(1 << 30));
        let (r, seeds) = enforce_min_gap_in_boxes(&mut s, &[huge, huge], 0.1);
        assert_eq!(seeds, 512 + 6 * 64);
        assert_eq!(r.pairs_fixed, 1, "the bone pushed against the rest bone outside");
        assert!(find_inverted_pair(&s, 0.1).is_none());
        // A box that misses storage seeds nothing.
        let far = (IVec3::splat(1000), IVec3::splat(2000));
        assert_eq!(enforce_min_gap_in_boxes(&mut s, &[far], 0.1).1, 0);
        // Empty storage: nothing to do.
        assert_eq!(enforce_min_gap_in_boxes(&mut BoneStorage::new(), &[huge], 0.1).1, 0);
    }

    /// The pairs `find_inverted_pair` must see, the slow way: every stored bone against its
    /// six neighbours.
    fn inverted_slowly(bones: &BoneStorage, gap: f32) -> bool {
        bones.iter_stored().any(|(b, v)| {
            (0..3).any(|a| {
                let e = IVec3::AXES[a];
                let below = BONE_SPACING_M + v[a] - bones.get(b - e)[a];
                let above = BONE_SPACING_M + bones.get(b + e)[a] - v[a];
                below < gap - 1e-5 || above < gap - 1e-5
            })
        })
    }

    #[test]
    fn the_fast_inversion_check_sees_every_pair_the_slow_one_does() {
        let mut rng = XorShift(0xdead_beef);
        for round in 0..40 {
            let mut s = scrambled(&mut rng, 0.1);
            // Now and then one pair inverted: inside a chunk, across chunks, or against a
            // rest bone outside storage.
            let b = [
                IVec3::new(3, 4, 5),
                IVec3::new(7, 4, 5),
                IVec3::new(8, 4, 5),
                IVec3::new(15, 2, 2),
                IVec3::new(0, 2, 2),
                IVec3::new(4, 15, 6),
                IVec3::new(-8, -3, 12),
                IVec3::new(44, 3, -9),
            ][round % 8];
            let a = round % 3;
            if round % 5 != 4 {
                let mut v = s.get(b);
                v[a] = if round % 2 == 0 { 0.97 } else { -0.97 };
                s.set(b, v).unwrap();
            }
            let gap = 0.1;
            let found = find_inverted_pair(&s, gap);
            assert_eq!(found.is_some(), inverted_slowly(&s, gap), "round {round}");
            if let Some((lo, hi, d)) = found {
                let e = hi - lo;
                let axis = (0..3).find(|&i| e == IVec3::AXES[i]).expect("axis neighbours");
                assert_eq!(d, BONE_SPACING_M + s.get(hi)[axis] - s.get(lo)[axis]);
                assert!(d < gap - 1e-5);
            }
        }
    }
}
