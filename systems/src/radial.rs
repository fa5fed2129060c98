//! Radial bone updates: every bone within a radius of a point pushed away from it, scaled by
//! a falloff. Explosions (spec §5) are built on this.

use dentlab_components::prelude::*;
use glam::{BVec4A, IVec3, Vec3, Vec4};

/// Bones along a chunk row.
const EDGE: usize = BoneStorage::CHUNK_EDGE as usize;

/// Lane indices of the two halves of a chunk row.
const LANES: [Vec4; 2] = [Vec4::new(0.0, 1.0, 2.0, 3.0), Vec4::new(4.0, 5.0, 6.0, 7.0)];

/// A radial push: every bone within `radius_m` of `centre_m` (grid metres) moves by
/// `normalize(bone − centre) · amount_m · f(d / R)`, away from the centre; touched bones are
/// clamped to `max_len`, and the push is attributed to `trigger`.
#[derive(Clone, Copy, Debug)]
pub struct RadialPush<'a> {
    /// Centre in grid metres.
    pub centre_m: Vec3,
    /// Radius `R` in metres.
    pub radius_m: f32,
    /// Push at the centre, in metres.
    pub amount_m: f32,
    /// The decay `f(d / R)`.
    pub falloff: &'a Falloff,
    /// `MaxBoneOffset`.
    pub max_len: f32,
    /// Who pushes.
    pub trigger: Trigger,
}

/// Applies `push` to every stored bone, or with `owners` only to the bones that belong to
/// one of its blocks (spec §5: bones of surviving blocks). Returns the number of bones moved.
pub fn radial_push(
    bones: &mut BoneStorage,
    push: &RadialPush<'_>,
    owners: Option<&BlockGrid>,
) -> u32 {
    let RadialPush { centre_m, radius_m, amount_m, falloff, max_len, trigger } = *push;
    // One monomorphised loop per common curve, so the falloff is inlined in the hot loop.
    match falloff {
        Falloff::Linear => {
            radial_push_with(bones, centre_m, radius_m, amount_m, max_len, trigger, owners, |x| {
                Vec4::ONE - x
            })
        }
        Falloff::Quadratic => {
            radial_push_with(bones, centre_m, radius_m, amount_m, max_len, trigger, owners, |x| {
                Vec4::ONE - x * x
            })
        }
        other => {
            radial_push_with(bones, centre_m, radius_m, amount_m, max_len, trigger, owners, |x| {
                Vec4::from_array(x.to_array().map(|v| other.eval(v, radius_m)))
            })
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn radial_push_with(
    bones: &mut BoneStorage,
    centre_m: Vec3,
    radius_m: f32,
    amount_m: f32,
    max_len: f32,
    trigger: Trigger,
    owners: Option<&BlockGrid>,
    f: impl Fn(Vec4) -> Vec4,
) -> u32 {
    let lo = ((centre_m - Vec3::splat(radius_m)) / BONE_SPACING_M).ceil().as_ivec3();
    let hi = ((centre_m + Vec3::splat(radius_m)) / BONE_SPACING_M).floor().as_ivec3();
    if lo.cmpgt(hi).any() {
        return 0;
    }
    let r2 = radius_m * radius_m;
    let inv_r = 1.0 / radius_m;
    let max2 = max_len * max_len;
    // Per (y, z) row of the box, once: its offsets from the centre and the x-range of bones
    // strictly inside the sphere (|dx| < sqrt(r² − dy² − dz²)).
    let dims = hi - lo + IVec3::ONE;
    let cx = centre_m.x / BONE_SPACING_M;
    let mut rows = Vec::with_capacity((dims.y * dims.z) as usize);
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            let dy = y as f32 * BONE_SPACING_M - centre_m.y;
            let dz = z as f32 * BONE_SPACING_M - centre_m.z;
            let dyz2 = dy * dy + dz * dz;
            let (first, last) = if dyz2 < r2 {
                let half = (r2 - dyz2).sqrt() / BONE_SPACING_M;
                ((cx - half).floor() as i32 + 1, (cx + half).ceil() as i32)
            } else {
                (0, 0)
            };
            rows.push(RowSpan { dy, dz, dyz2, first, last });
        }
    }
    let mut moved = 0;
    let edge = BoneStorage::CHUNK_EDGE;
    bones.update_chunks(lo, hi, trigger, |base, l0, l1, chunk| {
        // Owner counts of this chunk (all owned when no grid is given; none when the grid has
        // no block there).
        let own: Option<&[u16]> = match owners {
            None => None,
            Some(g) => match g.owner_chunk(base / BoneStorage::CHUNK_EDGE) {
                Some(c) => Some(c),
                None => return,
            },
        };
        for z in l0.z..=l1.z {
            for y in l0.y..=l1.y {
                let r = &rows[((base.z + z - lo.z) * dims.y + (base.y + y - lo.y)) as usize];
                let first = (r.first - base.x).max(l0.x);
                let last = (r.last - base.x).min(l1.x + 1);
                if first >= last {
                    continue;
                }
                let row0 = ((z * edge + y) * edge) as usize;
                let (dy, dz, dyz2) = (r.dy, r.dz, r.dyz2);
                // The push factor of all eight bones of the chunk row at once: fixed width
                // and branch-free, so it compiles to SIMD (sqrt and ÷ round exactly there
                // too); bones outside the run or the sphere get 0.
                let x0 = base.x as f32 * BONE_SPACING_M - centre_m.x;
                // Four lanes at a time in SIMD (glam's Vec4: + − × ÷ sqrt round exactly there,
                // as in scalar code), bones outside the run or the sphere masked to factor 0.
                let own: Option<&[u16]> = own.map(|o| &o[row0..row0 + EDGE]);
                let code = chunk.code;
                for half in 0..2 {
                    // Halves the run does not reach cost nothing.
                    if first >= 4 * half as i32 + 4 || last <= 4 * half as i32 {
                        continue;
                    }
                    let lane = LANES[half];
                    let at = row0 + 4 * half;
                    let dx = Vec4::splat(x0) + lane * BONE_SPACING_M;
                    let d2 = dx * dx + Vec4::splat(dyz2);
                    let len = d2.sqrt();
                    let pushed = f(len * inv_r) * amount_m;
                    let k = pushed / len;
                    let mut mask = lane.cmpge(Vec4::splat(first as f32))
                        & lane.cmplt(Vec4::splat(last as f32))
                        & d2.cmplt(Vec4::splat(r2))
                        & d2.cmpgt(Vec4::ZERO)
                        & k.cmpgt(Vec4::ZERO);
                    if let Some(o) = own {
                        let o = &o[4 * half..4 * half + 4];
                        mask &= BVec4A::new(o[0] > 0, o[1] > 0, o[2] > 0, o[3] > 0);
                    }
                    if !mask.any() {
                        continue;
                    }
                    moved += mask.bitmask().count_ones();
                    let k = Vec4::select(mask, k, Vec4::ZERO);
                    let xs = Vec4::from_slice(&chunk.x[at..at + 4]) + dx * k;
                    let ys = Vec4::from_slice(&chunk.y[at..at + 4]) + k * dy;
                    let zs = Vec4::from_slice(&chunk.z[at..at + 4]) + k * dz;
                    let l2 = xs * xs + ys * ys + zs * zs;
                    let over = l2.cmpgt(Vec4::splat(max2));
                    // The clamp is rare: its square root only where a bone is over the limit.
                    let scale = if over.any() {
                        Vec4::select(over, Vec4::splat(max_len) / l2.sqrt(), Vec4::ONE)
                    } else {
                        Vec4::ONE
                    };
                    (xs * scale).write_to_slice(&mut chunk.x[at..at + 4]);
                    (ys * scale).write_to_slice(&mut chunk.y[at..at + 4]);
                    (zs * scale).write_to_slice(&mut chunk.z[at..at + 4]);
                    let moved_len = Vec4::from_slice(&chunk.moved[at..at + 4])
                        + Vec4::select(mask, pushed, Vec4::ZERO);
                    moved_len.write_to_slice(&mut chunk.moved[at..at + 4]);
                    let last = Vec4::select(
                        mask,
                        Vec4::splat(code),
                        Vec4::from_slice(&chunk.last[at..at + 4]),
                    );
                    last.write_to_slice(&mut chunk.last[at..at + 4]);
                }
            }
        }
    });
    moved
}

/// One (y, z) row of a radial update's box.
struct RowSpan {
    dy: f32,
    dz: f32,
    dyz2: f32,
    first: i32,
    last: i32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bones_inside_the_radius_move_away_from_the_centre_by_the_falloff() {
        let mut s = BoneStorage::new();
        // Storage for a 1 m block covering bones -4..=4.
        let b = Block { min: IVec3::splat(-16), size: BlockSize::One, kind: BlockKindId(0) };
        s.ensure_block(&b).unwrap();
        s.ensure_block(&Block { min: IVec3::splat(12), ..b }).unwrap();
        for x in -4..=4 {
            for y in -4..=4 {
                for z in -4..=4 {
                    s.set(IVec3::new(x, y, z), Vec3::ZERO).unwrap();
                }
            }
        }
        s.take_touched();
        let push = RadialPush {
            centre_m: Vec3::ZERO,
            radius_m: 3.0,
            amount_m: 0.3,
            falloff: &Falloff::Linear,
            max_len: 1.0,
            trigger: Trigger::Explosion,
        };
        let n = radial_push(&mut s, &push, None);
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
        // Attribution: the explosion moved it, by the length it pushed.
        let c = s.cause(IVec3::X);
        assert_eq!(c.last, Some(Trigger::Explosion));
        assert!((c.moved_m[Trigger::Explosion.lane()] - 0.2).abs() < 1e-6);
        assert_eq!(s.cause(IVec3::new(3, 0, 0)).last, None);
        // The pushed box is marked touched for the no-inversion pass.
        assert_eq!(s.touched().last(), Some(&(IVec3::splat(-3), IVec3::splat(3))));
    }
}
