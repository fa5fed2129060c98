//! The end-of-tick pass over every bone moved this tick: no inverted cells (spec §2).
//!
//! The `MaxBoneOffset` clamp runs after each event (in the trigger that moved the bones);
//! this pass then keeps every two bones adjacent along an axis in order along that axis,
//! at least `min_bone_gap_m` apart. SE1 wrote such a guard (`FixBone`) and never called it.

use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::IVec3;
use std::collections::VecDeque;

/// Extra metres a fixed pair is given beyond the gap, so rounding never leaves it short.
const GAP_SLACK_M: f32 = 1e-5;

/// What the pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GapReport {
    /// Pairs moved apart proportionally.
    pub pairs_fixed: u32,
    /// Pairs whose components were set to rest because the proportional fix did not settle.
    pub pairs_zeroed: u32,
}

/// Counters of this tick's constraint pass.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConstraintStats {
    /// Bones checked.
    pub bones_checked: u64,
    /// Result of the pass.
    pub gaps: GapReport,
}

/// Makes every axis-adjacent pair around `seeds` keep `gap` metres between their deformed
/// positions along their axis.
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
    let cap = 64 * (seeds.len() as u32 + 1);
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
                    report.pairs_fixed += 1;
                } else {
                    vlo[a] -= avail_lo;
                    vhi[a] += avail_hi;
                    report.pairs_zeroed += 1;
                }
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

/// Whether any axis-adjacent pair among the stored bones is closer than `gap` (minus a
/// rounding tolerance): the invariant tests check.
pub fn find_inverted_pair(bones: &BoneStorage, gap: f32) -> Option<(IVec3, IVec3, f32)> {
    for (b, v) in bones.iter_stored() {
        for a in 0..3 {
            for (lo, hi, vlo, vhi) in [
                (b - IVec3::AXES[a], b, bones.get(b - IVec3::AXES[a]), v),
                (b, b + IVec3::AXES[a], v, bones.get(b + IVec3::AXES[a])),
            ] {
                let d = BONE_SPACING_M + vhi[a] - vlo[a];
                if d < gap - 1e-5 {
                    return Some((lo, hi, d));
                }
            }
        }
    }
    None
}

/// The last system of a tick: the no-inversion pass over the bones each grid touched.
pub fn bone_constraint_system(
    config: Res<SimulationConfiguration>,
    mut stats: ResMut<ConstraintStats>,
    mut grids: Query<&mut BoneStorage>,
) {
    *stats = ConstraintStats::default();
    let gap = config.bone_deformation.min_bone_gap_m;
    for mut bones in grids.iter_mut() {
        if bones.touched().is_empty() {
            if !bones.settled().is_empty() {
                bones.set_settled(Vec::new());
            }
            continue;
        }
        let mut seeds = Vec::new();
        for (lo, hi) in bones.take_touched() {
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        seeds.push(IVec3::new(x, y, z));
                    }
                }
            }
        }
        stats.bones_checked += seeds.len() as u64;
        let r = enforce_min_gap(&mut bones, &seeds, gap);
        stats.gaps.pairs_fixed += r.pairs_fixed;
        stats.gaps.pairs_zeroed += r.pairs_zeroed;
        // The pass's own writes: not seeds for the next tick, but kept for views.
        let written = bones.take_touched();
        bones.set_settled(written);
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
}
