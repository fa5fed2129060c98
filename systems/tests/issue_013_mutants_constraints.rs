//! Issue 13, mutation testing: the no-inversion pass (systems/src/constraints.rs). With the
//! simulation crates' tests alone, a mutant could drop the halo seeds across one face of the
//! stored chunks, clip a box's top chunk layer away, or grow a component in the pass's
//! safety-cap branch, unseen. Each case is written out: the bone, the pair, the fix.

use dentlab_systems::constraints::{
    CAP_PER_SEED, GAP_SLACK_M, enforce_min_gap, enforce_min_gap_in_boxes, find_inverted_pair,
};
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// One stored chunk (bones 0..=7 on each axis); the bone on its face along `axis`, on the
/// side `side` (−1: the face at 0, next to the unstored bone at −1; +1: the face at 7, next
/// to the one at 8), is pressed 0.95 m towards that unstored rest neighbour. The pass runs
/// from a box holding only that neighbour: a halo seed (a rest bone next to storage).
fn halo_case(axis: usize, side: i32) -> (BoneStorage, IVec3, IVec3) {
    let mut s = BoneStorage::new();
    let mut face = IVec3::splat(3);
    face[axis] = if side < 0 { 0 } else { 7 };
    let mut halo = face;
    halo[axis] += side;
    let mut v = Vec3::ZERO;
    v[axis] = 0.95 * side as f32;
    s.set(face, v).unwrap();
    (s, face, halo)
}

#[test]
fn a_rest_bone_next_to_storage_seeds_the_pass_across_each_face() {
    for axis in 0..3 {
        for side in [-1, 1] {
            let (mut s, face, halo) = halo_case(axis, side);
            // The check names the pair, lower bone first, and its deformed gap 1 − 0.95.
            let (lo, hi) = if side < 0 { (halo, face) } else { (face, halo) };
            let (a, b, d) = find_inverted_pair(&s, 0.1).expect("the pressed pair");
            assert_eq!((a, b), (lo, hi), "axis {axis} side {side}");
            assert!((d - 0.05).abs() < 1e-6, "{d}");
            let (r, seeds) = enforce_min_gap_in_boxes(&mut s, &[(halo, halo)], 0.1);
            assert_eq!(seeds, 1, "axis {axis} side {side}: the halo bone is the one seed");
            assert_eq!((r.pairs_fixed, r.pairs_zeroed), (1, 0), "axis {axis} side {side}");
            // The pair's deformed gap is 1 − 0.95 = 0.05 m; only the stored bone has room
            // to move (the rest bone has no component towards it), so it moves back by the
            // whole excess 0.1 + 1e-5 − 0.05 = 0.05001 m: to 0.89999 m from rest.
            let want = 0.95f32 - (0.1 + GAP_SLACK_M - (1.0 - 0.95f32));
            let got = s.get(face)[axis] * side as f32;
            assert!((got - want).abs() < 1e-6, "axis {axis} side {side}: {got} vs {want}");
            assert!((got - 0.89999).abs() < 1e-6);
            assert_eq!(s.get(halo), Vec3::ZERO, "a rest bone outside storage is never written");
            assert!(find_inverted_pair(&s, 0.1).is_none());
        }
    }
}

#[test]
fn a_box_of_rest_bones_away_from_storage_seeds_nothing() {
    // A rest bone nine bones beyond the halo lies in a chunk no stored chunk touches: it is
    // no seed, and the pressed pair (face, halo) is not among its pairs.
    for axis in 0..3 {
        for side in [-1, 1] {
            let (mut s, face, halo) = halo_case(axis, side);
            let mut far = halo;
            far[axis] += side * 9;
            let (r, seeds) = enforce_min_gap_in_boxes(&mut s, &[(far, far)], 0.1);
            assert_eq!((r.pairs_fixed, seeds), (0, 0), "axis {axis} side {side}");
            assert_eq!(s.get(face)[axis], 0.95 * side as f32);
        }
    }
}

#[test]
fn beyond_the_safety_cap_the_pass_sets_violating_components_to_rest() {
    // A row of 200 bones along x, bone i at x offset 0.2 · (199 − i) m: every pair
    // (i, i + 1) has a deformed gap of 1 − 0.2 = 0.8 m, under the gap 0.9 m. Only the lower
    // bone of a pair has room (its component is positive, the upper one's is not negative),
    // so each fix lowers bone i, which breaks pair (i − 1, i) further: from the one seed at
    // the top the fixes run down the row. The cap is 64 · (1 seed + 1) = 128 proportional
    // fixes; the rest set the lower bone's x to rest.
    let n = 200;
    let mut s = BoneStorage::new();
    let before: Vec<f32> = (0..n).map(|i| 0.2 * (n - 1 - i) as f32).collect();
    for i in 0..n {
        s.set(IVec3::new(i, 0, 0), Vec3::new(before[i as usize], 0.0, 0.0)).unwrap();
    }
    let r = enforce_min_gap(&mut s, &[IVec3::new(n - 1, 0, 0)], 0.9);
    assert_eq!(r.pairs_fixed, 2 * CAP_PER_SEED, "the cap is reached");
    assert!(r.pairs_zeroed > 0, "{r:?}");
    let mut zeroed = 0;
    for i in 0..n {
        let x = s.get(IVec3::new(i, 0, 0)).x;
        assert!(x >= 0.0 && x <= before[i as usize], "bone {i}: {x} (components only shrink)");
        zeroed += usize::from(x == 0.0);
    }
    assert!(zeroed >= 2, "zeroing sets components exactly to rest ({zeroed})");
    assert!(find_inverted_pair(&s, 0.9).is_none());
}
