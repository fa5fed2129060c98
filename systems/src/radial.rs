//! Radial bone updates: every bone within a radius of a point pushed away from it, scaled by
//! a falloff. Explosions (spec §5) are built on this.

use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// Pushes every stored bone within `radius_m` of `centre_m` (grid metres) by
/// `normalize(bone − centre) · amount_m · f(d / R)`, away from the centre, then clamps the
/// touched bones to `max_len`. `accept` can veto bones (e.g. those of no surviving block).
/// Returns the number of bones moved.
pub fn radial_push(
    bones: &mut BoneStorage,
    centre_m: Vec3,
    radius_m: f32,
    amount_m: f32,
    falloff: &Falloff,
    max_len: f32,
    accept: impl FnMut(IVec3) -> bool,
) -> u32 {
    // One monomorphised loop per common curve, so the falloff is inlined in the hot loop.
    match falloff {
        Falloff::Linear => {
            radial_push_with(bones, centre_m, radius_m, amount_m, max_len, accept, |x| {
                1.0 - x
            })
        }
        Falloff::Quadratic => {
            radial_push_with(bones, centre_m, radius_m, amount_m, max_len, accept, |x| {
                1.0 - x * x
            })
        }
        other => radial_push_with(bones, centre_m, radius_m, amount_m, max_len, accept, |x| {
            other.eval(x, radius_m)
        }),
    }
}

fn radial_push_with(
    bones: &mut BoneStorage,
    centre_m: Vec3,
    radius_m: f32,
    amount_m: f32,
    max_len: f32,
    mut accept: impl FnMut(IVec3) -> bool,
    f: impl Fn(f32) -> f32,
) -> u32 {
    let lo = ((centre_m - Vec3::splat(radius_m)) / BONE_SPACING_M)
        .ceil()
        .as_ivec3();
    let hi = ((centre_m + Vec3::splat(radius_m)) / BONE_SPACING_M)
        .floor()
        .as_ivec3();
    let r2 = radius_m * radius_m;
    let inv_r = 1.0 / radius_m;
    let max2 = max_len * max_len;
    let mut moved = 0;
    bones.update_rows(lo, hi, |start, row, touched| {
        let rest = bone_rest_position_m(start);
        let (dy, dz) = (rest.y - centre_m.y, rest.z - centre_m.z);
        let dyz2 = dy * dy + dz * dz;
        if dyz2 >= r2 {
            return;
        }
        // Only the bones of this row inside the sphere: |dx| < sqrt(r² − dy² − dz²).
        let half = (r2 - dyz2).sqrt() / BONE_SPACING_M;
        let cx = centre_m.x / BONE_SPACING_M;
        let first = ((cx - half).floor() as i32 + 1 - start.x).max(0) as usize;
        let last = (((cx + half).ceil() as i32 - start.x) as usize).min(row.len());
        if first >= last {
            return;
        }
        let x0 = rest.x - centre_m.x;
        for (i, v) in row[first..last].iter_mut().enumerate() {
            let i = i + first;
            let dx = x0 + i as f32 * BONE_SPACING_M;
            let d2 = dx * dx + dyz2;
            if d2 >= r2 || d2 == 0.0 {
                continue;
            }
            let b = start + IVec3::new(i as i32, 0, 0);
            if !accept(b) {
                continue;
            }
            let len = d2.sqrt();
            let push = amount_m * f(len * inv_r);
            if push <= 0.0 {
                continue;
            }
            *v += Vec3::new(dx, dy, dz) * (push / len);
            let l2 = v.length_squared();
            if l2 > max2 {
                *v *= max_len / l2.sqrt();
            }
            moved += 1;
            touched.push(b);
        }
    });
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bones_inside_the_radius_move_away_from_the_centre_by_the_falloff() {
        let mut s = BoneStorage::new();
        // Storage for a 1 m block covering bones -4..=4.
        let b = Block {
            min: IVec3::splat(-16),
            size: BlockSize::One,
            kind: BlockKindId(0),
        };
        s.ensure_block(&b).unwrap();
        s.ensure_block(&Block {
            min: IVec3::splat(12),
            ..b
        })
        .unwrap();
        for x in -4..=4 {
            for y in -4..=4 {
                for z in -4..=4 {
                    s.set(IVec3::new(x, y, z), Vec3::ZERO).unwrap();
                }
            }
        }
        s.take_touched();
        let n = radial_push(&mut s, Vec3::ZERO, 3.0, 0.3, &Falloff::Linear, 1.0, |_| {
            true
        });
        // Bones at distance 1: 6 axis neighbours, pushed 0.3 · (1 − 1/3) = 0.2 outwards.
        assert!((s.get(IVec3::X) - Vec3::new(0.2, 0.0, 0.0)).length() < 1e-6);
        assert!((s.get(IVec3::NEG_Z) - Vec3::new(0.0, 0.0, -0.2)).length() < 1e-6);
        // The centre bone has no direction; bones at or beyond 3 m do not move.
        assert_eq!(s.get(IVec3::ZERO), Vec3::ZERO);
        assert_eq!(s.get(IVec3::new(3, 0, 0)), Vec3::ZERO);
        // Lattice points strictly inside a sphere of radius 3 (minus the centre).
        let mut count = 0;
        for x in -2i32..=2 {
            for y in -2i32..=2 {
                for z in -2i32..=2 {
                    count += (x * x + y * y + z * z < 9 && (x, y, z) != (0, 0, 0)) as u32;
                }
            }
        }
        assert_eq!(n, count);
        assert_eq!(s.touched().len() as u32, count);
    }
}
