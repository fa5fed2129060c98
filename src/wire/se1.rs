//! The baseline: Space Engineers 1's dense bone boxes for the same changes.
//!
//! SE1's server queues every bone it writes (`BonesToSend`), cuts the set into boxes with its
//! voxel segmentation (`MyVoxelSegmentation`, the `Simple` method: take any queued bone, grow
//! a box from it one face at a time while the whole new face is queued, take the box out,
//! repeat) and sends each box densely at 3 bytes a bone (`Vector3UByte`), zeros included.
//! [`segment_simple`] is that method, taking the lowest bone in (z, y, x) order where SE1
//! takes a hash set's first.
//!
//! Bytes counted ([`se1_bytes`]): per grid with changes, 12 (an 8-byte grid id and a 4-byte
//! box count); per box, 12 (its two corners as 3 × 2 bytes) plus 3 per bone of the box.
//! SE1's own headers are not smaller than these (its corners are `Vector3I`s), so the
//! baseline is at its most favourable.

use glam::IVec3;
use std::collections::BTreeSet;

/// Bytes of a message's header per grid.
pub const SE1_GRID_HEADER_BYTES: u64 = 12;
/// Bytes of a box's header.
pub const SE1_BOX_HEADER_BYTES: u64 = 12;
/// Bytes of one bone in a box.
pub const SE1_BONE_BYTES: u64 = 3;

/// Cuts `bones` into boxes (inclusive corners) covering each bone exactly once, by SE1's
/// `Simple` segmentation.
pub fn segment_simple(bones: &[IVec3]) -> Vec<(IVec3, IVec3)> {
    let key = |b: IVec3| (b.z, b.y, b.x);
    let mut set: BTreeSet<(i32, i32, i32)> = bones.iter().map(|b| key(*b)).collect();
    let mut boxes = Vec::new();
    // Whether every bone of the face `lo..=hi` is still queued; if so it is taken out.
    let take_face = |set: &mut BTreeSet<(i32, i32, i32)>, lo: IVec3, hi: IVec3| -> bool {
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    if !set.contains(&(z, y, x)) {
                        return false;
                    }
                }
            }
        }
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    set.remove(&(z, y, x));
                }
            }
        }
        true
    };
    while let Some((z, y, x)) = set.pop_first() {
        let (mut min, mut max) = (IVec3::new(x, y, z), IVec3::new(x, y, z));
        let mut grow = [true; 6];
        while grow.iter().any(|g| *g) {
            for (d, g) in grow.iter_mut().enumerate() {
                if !*g {
                    continue;
                }
                let axis = d / 2;
                let plus = d % 2 == 0;
                let (mut lo, mut hi) = (min, max);
                let Some(v) =
                    (if plus { max[axis].checked_add(1) } else { min[axis].checked_sub(1) })
                else {
                    *g = false;
                    continue;
                };
                lo[axis] = v;
                hi[axis] = v;
                *g = take_face(&mut set, lo, hi);
                if *g {
                    if plus {
                        max[axis] = v;
                    } else {
                        min[axis] = v;
                    }
                }
            }
        }
        boxes.push((min, max));
    }
    boxes
}

/// Bytes SE1 would send for one grid's boxes.
pub fn se1_bytes(boxes: &[(IVec3, IVec3)]) -> u64 {
    if boxes.is_empty() {
        return 0;
    }
    SE1_GRID_HEADER_BYTES
        + boxes
            .iter()
            .map(|(lo, hi)| {
                let d = (*hi - *lo + IVec3::ONE).as_i64vec3();
                SE1_BOX_HEADER_BYTES + SE1_BONE_BYTES * (d.x * d.y * d.z) as u64
            })
            .sum::<u64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_block_of_bones_is_one_box_and_an_l_is_two() {
        let mut cube = Vec::new();
        for z in 0..3 {
            for y in 0..3 {
                for x in 0..3 {
                    cube.push(IVec3::new(x, y, z));
                }
            }
        }
        assert_eq!(segment_simple(&cube), vec![(IVec3::ZERO, IVec3::splat(2))]);
        // 12 + 12 + 27 · 3.
        assert_eq!(se1_bytes(&segment_simple(&cube)), 105);
        let l = [IVec3::new(0, 0, 0), IVec3::new(1, 0, 0), IVec3::new(0, 1, 0)];
        let boxes = segment_simple(&l);
        assert_eq!(
            boxes,
            vec![
                (IVec3::new(0, 0, 0), IVec3::new(1, 0, 0)),
                (IVec3::new(0, 1, 0), IVec3::new(0, 1, 0))
            ]
        );
        assert_eq!(se1_bytes(&boxes), 12 + (12 + 6) + (12 + 3));
        assert_eq!(se1_bytes(&[]), 0);
    }
}
