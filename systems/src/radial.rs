//! Radial bone updates: every bone within a radius of a point pushed away from it, scaled by
//! a falloff. Explosions (spec §5) are built on this.

use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};
use wide::{CmpGe, CmpGt, CmpLt, f32x8, i32x8, u16x8};

/// Bones along a chunk row.
const EDGE: usize = BoneStorage::CHUNK_EDGE as usize;

/// Lane indices of a chunk row.
const LANES: f32x8 = f32x8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);

/// Lane masks of a row's halves, by (first half written, second half written).
const HALVES: [[f32x8; 2]; 2] = {
    const fn half(lo: bool, hi: bool) -> f32x8 {
        let on = f32::from_bits(u32::MAX);
        let (a, b) = (if lo { on } else { 0.0 }, if hi { on } else { 0.0 });
        f32x8::new([a, a, a, a, b, b, b, b])
    }
    [[half(false, false), half(false, true)], [half(true, false), half(true, true)]]
};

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
/// one of its blocks (spec §5: bones of surviving blocks), each push scaled by the bone's
/// deformation multiplier there (spec §2; 1 everywhere while the grid has no block below 1).
/// Returns the number of bones moved.
pub fn radial_push(
    bones: &mut BoneStorage,
    push: &RadialPush<'_>,
    owners: Option<&BlockGrid>,
) -> u32 {
    // One monomorphised loop per common curve (a constant curve makes `falloff8`'s match
    // vanish), so the falloff is inlined in the hot loop; the rest share one loop.
    let r = push.radius_m;
    match push.falloff {
        Falloff::Linear => {
            radial_push_with(bones, push, owners, |x| falloff8(&Falloff::Linear, x, r))
        }
        Falloff::Quadratic => {
            radial_push_with(bones, push, owners, |x| falloff8(&Falloff::Quadratic, x, r))
        }
        other => radial_push_with(bones, push, owners, |x| falloff8(other, x, r)),
    }
}

/// [`Falloff::eval`] of eight values at once, lane for lane bit-identical to it (the same
/// `+ − × ÷` in the same order; tested over every curve): the one falloff the 8-lane
/// kernels use. `radius_m` matters only for [`Falloff::InverseSquare`].
#[inline(always)]
pub fn falloff8(falloff: &Falloff, x: f32x8, radius_m: f32) -> f32x8 {
    // `eval`'s guards: NaN and x ≥ 1 give 0, x below 0 counts as 0.
    let inside = x.cmp_lt(f32x8::ONE);
    let x = x.max(f32x8::ZERO);
    let f = match falloff {
        Falloff::Linear => f32x8::ONE - x,
        Falloff::Smoothstep => f32x8::ONE - x * x * (f32x8::splat(3.0) - f32x8::splat(2.0) * x),
        Falloff::Quadratic => f32x8::ONE - x * x,
        other => return f32x8::from(x_lanes(x, inside).map(|v| other.eval(v, radius_m))),
    };
    inside.blend(f, f32x8::ZERO)
}

/// The lanes of `x` for a scalar falloff, with the lanes `eval` would send to 0 as 1.0 (NaN
/// lanes included: `cmp_lt` is false for them).
#[inline(always)]
fn x_lanes(x: f32x8, inside: f32x8) -> [f32; 8] {
    inside.blend(x, f32x8::ONE).to_array()
}

#[inline(always)]
fn radial_push_with(
    bones: &mut BoneStorage,
    push: &RadialPush<'_>,
    owners: Option<&BlockGrid>,
    f: impl Fn(f32x8) -> f32x8,
) -> u32 {
    let RadialPush { centre_m, radius_m, amount_m, max_len, trigger, .. } = *push;
    let lo = ((centre_m - Vec3::splat(radius_m)) / BONE_SPACING_M).ceil().as_ivec3();
    let hi = ((centre_m + Vec3::splat(radius_m)) / BONE_SPACING_M).floor().as_ivec3();
    if lo.cmpgt(hi).any() {
        return 0;
    }
    let r2 = radius_m * radius_m;
    let inv_r = 1.0 / radius_m;
    let max2 = max_len * max_len;
    let cx = centre_m.x / BONE_SPACING_M;
    // The box's chunks at once, as fixed-size rows (no bounds checks in the row loop), each
    // with its owner counts; `None` where no bone can move (no storage, or no block there).
    // Only the part of the box storage could hold is walked, and where that part has more
    // chunk slots than storage has chunks, only its stored chunks (see `box_chunks_mut`).
    let edge = BoneStorage::CHUNK_EDGE;
    let BoxChunks { min: clo, dims: cdims, chunks: stored, coords } =
        bones.box_chunks_mut(lo, hi, trigger);
    if cdims.cmple(IVec3::ZERO).any() {
        return 0;
    }
    let chi = clo + cdims - IVec3::ONE;
    let (lo, hi) = (lo.max(clo * edge), hi.min(chi * edge + IVec3::splat(edge - 1)));
    // Per chunk column: the bones' x indices from the box's first (as floats: exact for any
    // box under 2²⁴ bones across), offsets from the centre, and the offsets' squares.
    let column = |c: i32| {
        let at = f32x8::splat((c * edge - lo.x) as f32) + LANES;
        let dx =
            f32x8::splat((c * edge) as f32 * BONE_SPACING_M - centre_m.x) + LANES * BONE_SPACING_M;
        [at, dx, dx * dx]
    };
    // A (y, z) row's run of bones strictly inside the sphere (|dx| < sqrt(r² − dy² − dz²)),
    // clipped to the box: its offsets from the centre and the run `first..last`, if any.
    let run = |y: i32, z: i32| {
        let dz = z as f32 * BONE_SPACING_M - centre_m.z;
        let dy = y as f32 * BONE_SPACING_M - centre_m.y;
        let dyz2 = dy * dy + dz * dz;
        let (first, last) = if dyz2 < r2 {
            let half = (r2 - dyz2).sqrt() / BONE_SPACING_M;
            ((cx - half).floor() as i32 + 1, (cx + half).ceil() as i32)
        } else {
            return None;
        };
        let (first, last) = (first.max(lo.x), last.min(hi.x + 1));
        (first < last).then_some((dy, dz, dyz2, first, last))
    };
    let writer = f32x8::splat(trigger.as_stored_f32());
    let (r2v, max2v) = (f32x8::splat(r2), f32x8::splat(max2));
    // One chunk row of a run: all eight bones at once (AVX where the build has it; + − × ÷
    // sqrt round exactly in SIMD as in scalar code), bones outside the run, the sphere or the
    // grid's blocks masked to factor 0. Each bone's result depends on its own position and
    // offset only, so the order rows and chunks are visited in does not change it.
    let push_row = |ch: &mut ChunkRows<'_>,
                    row: usize,
                    [at, dx, dx2]: [f32x8; 3],
                    [first, last, dy, dz, dyz2]: [f32x8; 5]|
     -> u32 {
        let span = at.cmp_ge(first) & at.cmp_lt(last);
        let d2 = dx2 + dyz2;
        let len = d2.sqrt();
        let pushed = f(len * inv_r) * amount_m;
        // Each bone's multiplier (spec §2) scales the push it gets: a rigid block's bones (0)
        // do not move, and neither are they counted.
        let pushed = match ch.mu {
            Some(mu) => pushed * f32x8::from(mu[row]),
            None => pushed,
        };
        let k = pushed / len;
        let mut mask = span & d2.cmp_lt(r2v) & d2.cmp_gt(f32x8::ZERO) & k.cmp_gt(f32x8::ZERO);
        if let Some(o) = ch.owner_counts {
            mask &= f32x8::from_i32x8(i32x8::from_u16x8(u16x8::new(o[row]))).cmp_gt(f32x8::ZERO);
        }
        let bits = mask.move_mask();
        if bits == 0 {
            return 0;
        }
        let k = k & mask;
        let (x, y, zc) = (f32x8::from(ch.x[row]), f32x8::from(ch.y[row]), f32x8::from(ch.z[row]));
        let xs = x + dx * k;
        let ys = y + k * dy;
        let zs = zc + k * dz;
        let l2 = xs * xs + ys * ys + zs * zs;
        let over = l2.cmp_gt(max2v);
        // The clamp is rare: its square root only where a bone is over the limit.
        let (xs, ys, zs) = if over.any() {
            let scale = over.blend(f32x8::splat(max_len) / l2.sqrt(), f32x8::ONE);
            (xs * scale, ys * scale, zs * scale)
        } else {
            (xs, ys, zs)
        };
        let m = f32x8::from(ch.moved[row]);
        let ms = m + (pushed & mask);
        let lasts = mask.blend(writer, f32x8::from(ch.last_trigger[row]));
        // Bones are written in the 4-bone halves that have one to move (the rest of the row
        // is left as it is, not rewritten with factor 0), as the 4-lane kernel this replaced
        // did: its results, bit for bit.
        let (xs, ys, zs, ms) = if bits & 0xf == 0 || bits & 0xf0 == 0 {
            let w = HALVES[(bits & 0xf != 0) as usize][(bits & 0xf0 != 0) as usize];
            (w.blend(xs, x), w.blend(ys, y), w.blend(zs, zc), w.blend(ms, m))
        } else {
            (xs, ys, zs, ms)
        };
        ch.x[row] = xs.to_array();
        ch.y[row] = ys.to_array();
        ch.z[row] = zs.to_array();
        ch.moved[row] = ms.to_array();
        ch.last_trigger[row] = lasts.to_array();
        bits.count_ones()
    };
    // The run of a row as the kernel's lane values, `first..last` from the box's first bone.
    let lanes = |(dy, dz, dyz2, first, last): (f32, f32, f32, i32, i32)| {
        let (first, last) = (first - lo.x, last - lo.x);
        [first as f32, last as f32, dy, dz, dyz2].map(f32x8::splat)
    };
    let mut moved = 0;
    if !coords.is_empty() {
        // Sparse: the stored chunks the box meets, chunk by chunk (canonical order), each
        // row of each inside the box only; the grid's empty index slots cost nothing.
        for (c, chunk) in coords.into_iter().zip(stored) {
            let Some(mut ch) = chunk_rows(c, chunk, owners) else {
                continue;
            };
            let base = c * edge;
            let (x0, x1) = (base.x, base.x + edge);
            let col = column(c.x);
            for z in lo.z.max(base.z)..=hi.z.min(base.z + edge - 1) {
                for y in lo.y.max(base.y)..=hi.y.min(base.y + edge - 1) {
                    let Some(r) = run(y, z) else {
                        continue;
                    };
                    // The run must reach this chunk's columns.
                    if r.3 >= x1 || r.4 <= x0 {
                        continue;
                    }
                    let row = (((z & 7) * edge + (y & 7)) & 63) as usize;
                    moved += push_row(&mut ch, row, col, lanes(r));
                }
            }
        }
        return moved;
    }
    let mut chunks = Vec::with_capacity(stored.len());
    let mut stored = stored.into_iter();
    for z in clo.z..=chi.z {
        for y in clo.y..=chi.y {
            for x in clo.x..=chi.x {
                chunks.push(chunk_rows(IVec3::new(x, y, z), stored.next().flatten(), owners));
            }
        }
    }
    let columns: Vec<[f32x8; 3]> = (clo.x..=chi.x).map(column).collect();
    // Row by row of the box: each (y, z) row's run, then only the chunk rows that run
    // reaches.
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            let Some(r) = run(y, z) else {
                continue;
            };
            let (first, last) = (r.3, r.4);
            let row = (((z & 7) * edge + (y & 7)) & 63) as usize;
            let slab = ((((z >> 3) - clo.z) * cdims.y + (y >> 3) - clo.y) * cdims.x) as usize;
            // The chunk columns the run reaches.
            let (c0, c1) = (((first >> 3) - clo.x) as usize, (((last - 1) >> 3) - clo.x) as usize);
            let l = lanes(r);
            for (ch, &col) in chunks[slab + c0..=slab + c1].iter_mut().zip(&columns[c0..=c1]) {
                if let Some(ch) = ch {
                    moved += push_row(ch, row, col, l);
                }
            }
        }
    }
    moved
}

/// A bone chunk's planes as 64 rows of 8, its owner counts and its bones' multipliers.
struct ChunkRows<'a> {
    x: &'a mut [[f32; EDGE]; 64],
    y: &'a mut [[f32; EDGE]; 64],
    z: &'a mut [[f32; EDGE]; 64],
    moved: &'a mut [[f32; EDGE]; 64],
    /// The last-trigger plane (see [`Trigger::as_stored_f32`]).
    last_trigger: &'a mut [[f32; EDGE]; 64],
    /// How many blocks own each bone (`None`: every bone counts as owned).
    owner_counts: Option<&'a [[u16; EDGE]; 64]>,
    /// `None` where every multiplier is 1 (no owners given, or no block below 1).
    mu: Option<&'a [[f32; EDGE]; 64]>,
}

/// The rows of chunk `c`, with its owner counts and multipliers when `owners` is given;
/// `None` where it is not stored, or `owners` has no block there.
fn chunk_rows<'a>(
    c: IVec3,
    chunk: Option<BoneChunkMut<'a>>,
    owners: Option<&'a BlockGrid>,
) -> Option<ChunkRows<'a>> {
    let chunk = chunk?;
    let owner_counts = match owners {
        None => None,
        Some(g) => Some(rows(g.owner_chunk(c)?)),
    };
    let mu = owners.filter(|g| g.has_soft_blocks()).and_then(|g| g.multiplier_chunk(c)).map(rows);
    Some(ChunkRows {
        x: rows_mut(chunk.x),
        y: rows_mut(chunk.y),
        z: rows_mut(chunk.z),
        moved: rows_mut(chunk.moved),
        last_trigger: rows_mut(chunk.last_trigger),
        owner_counts,
        mu,
    })
}

fn rows_mut(p: &mut [f32]) -> &mut [[f32; EDGE]; 64] {
    p.as_chunks_mut().0.try_into().expect("a chunk plane is 64 rows of 8")
}

fn rows<T>(p: &[T]) -> &[[T; EDGE]; 64] {
    p.as_chunks().0.try_into().expect("a chunk plane is 64 rows of 8")
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{BVec4A, Vec4};

    /// Sets every stored bone to one of a few offsets (−0.0 signs included), in a fixed
    /// pseudo-random pattern, so the pushes start from bones that are not all at rest.
    fn scatter_offsets(bones: &mut BoneStorage) {
        let mut n = 0u32;
        for b in bones.iter_stored().map(|(b, _)| b).collect::<Vec<_>>() {
            n = n.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            let v = match n % 4 {
                0 => Vec3::new(-0.0, 0.0, -0.0),
                1 => Vec3::new(0.1, -0.2, 0.05),
                2 => Vec3::new(0.0, 0.19, -0.01),
                _ => Vec3::ZERO,
            };
            bones.set(b, v).unwrap();
        }
    }

    // The 4-lane kernel the 8-lane one replaced, kept as the oracle it must equal bit for bit.
    const LANES: [Vec4; 2] = [Vec4::new(0.0, 1.0, 2.0, 3.0), Vec4::new(4.0, 5.0, 6.0, 7.0)];

    fn reference_push(
        bones: &mut BoneStorage,
        push: &RadialPush<'_>,
        owners: Option<&BlockGrid>,
    ) -> u32 {
        let RadialPush { centre_m, radius_m, amount_m, falloff, max_len, trigger } = *push;
        // One monomorphised loop per common curve, so the falloff is inlined in the hot loop.
        match falloff {
            Falloff::Linear => reference_push_with(
                bones,
                centre_m,
                radius_m,
                amount_m,
                max_len,
                trigger,
                owners,
                |x| Vec4::ONE - x,
            ),
            Falloff::Quadratic => reference_push_with(
                bones,
                centre_m,
                radius_m,
                amount_m,
                max_len,
                trigger,
                owners,
                |x| Vec4::ONE - x * x,
            ),
            other => reference_push_with(
                bones,
                centre_m,
                radius_m,
                amount_m,
                max_len,
                trigger,
                owners,
                |x| Vec4::from_array(x.to_array().map(|v| other.eval(v, radius_m))),
            ),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn reference_push_with(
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
            let owner_counts: Option<&[u16]> = match owners {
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
                    let owner_counts: Option<&[u16]> = owner_counts.map(|o| &o[row0..row0 + EDGE]);
                    let mu: Option<&[f32]> = owners
                        .filter(|g| g.has_soft_blocks())
                        .and_then(|g| g.multiplier_chunk(base / BoneStorage::CHUNK_EDGE))
                        .map(|m| &m[row0..row0 + EDGE]);
                    let writer = chunk.writer;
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
                        let pushed = match mu {
                            Some(m) => pushed * Vec4::from_slice(&m[4 * half..4 * half + 4]),
                            None => pushed,
                        };
                        let k = pushed / len;
                        let mut mask = lane.cmpge(Vec4::splat(first as f32))
                            & lane.cmplt(Vec4::splat(last as f32))
                            & d2.cmplt(Vec4::splat(r2))
                            & d2.cmpgt(Vec4::ZERO)
                            & k.cmpgt(Vec4::ZERO);
                        if let Some(o) = owner_counts {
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
                            Vec4::splat(writer),
                            Vec4::from_slice(&chunk.last_trigger[at..at + 4]),
                        );
                        last.write_to_slice(&mut chunk.last_trigger[at..at + 4]);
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

    #[test]
    fn the_eight_lane_falloff_is_eval_bit_for_bit_for_every_curve() {
        // Every curve, at values inside, on and beyond the ends, just below 1, tiny and
        // negative ones, NaN: the 8-lane falloff must give `eval`'s bits in every lane.
        let curves = [
            Falloff::Linear,
            Falloff::Smoothstep,
            Falloff::Quadratic,
            Falloff::InverseSquare { min_radius_m: 1.5 },
            Falloff::InverseSquare { min_radius_m: 0.0 },
            Falloff::Curve(vec![(0.0, 1.0), (0.3, 0.9), (0.5, 0.2), (1.0, 0.0)]),
        ];
        let mut xs: Vec<f32> = (0..=1000).map(|i| i as f32 / 1000.0).collect();
        xs.extend([
            -0.0,
            -1.0,
            -1e-30,
            1e-40,
            f32::MIN_POSITIVE,
            1.0 - f32::EPSILON / 2.0,
            1.0,
            1.0 + f32::EPSILON,
            2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            0.1 + 0.2,
            1.0 / 3.0,
        ]);
        while !xs.len().is_multiple_of(8) {
            xs.push(0.5);
        }
        for curve in &curves {
            for radius in [10.0, 2.0, 0.75] {
                for lanes in xs.chunks(8) {
                    let x = f32x8::from(<[f32; 8]>::try_from(lanes).unwrap());
                    let got = falloff8(curve, x, radius).to_array();
                    for (i, &v) in lanes.iter().enumerate() {
                        assert_eq!(
                            got[i].to_bits(),
                            curve.eval(v, radius).to_bits(),
                            "{curve:?} at x = {v:e}, R = {radius}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_eight_lane_kernel_gives_the_four_lane_results_bit_for_bit() {
        // Bones with offsets already (some −0.0, some near the clamp), pushes of every falloff
        // kind at off-lattice centres, with and without owners (a grid with holes), a tight
        // clamp: positions, zero signs and attribution must all agree.
        let mut grid = BlockGrid::new();
        grid.set_kind_multipliers(&[1.0, 0.37, 0.0]);
        let mut base = BoneStorage::new();
        let mut id = 1;
        for z in -3i32..3 {
            for y in -3i32..3 {
                for x in -3i32..3 {
                    if (x * 7 + y * 3 + z * 5).rem_euclid(4) == 0 {
                        continue;
                    }
                    // Three kinds: full deformation, a softened one, a rigid one.
                    let b = Block {
                        min: IVec3::new(x, y, z) * 4,
                        size: BlockSize::One,
                        kind: BlockKindId((x + 2 * y + z).rem_euclid(5).min(2) as u16),
                    };
                    grid.insert(bevy_ecs::entity::Entity::from_raw_u32(id).unwrap(), b).unwrap();
                    base.ensure_block(&b).unwrap();
                    id += 1;
                }
            }
        }
        scatter_offsets(&mut base);
        let curves = [
            Falloff::Linear,
            Falloff::Quadratic,
            Falloff::Smoothstep,
            Falloff::InverseSquare { min_radius_m: 0.5 },
        ];
        let bits = |s: &BoneStorage| {
            s.iter_stored()
                .map(|(b, v)| {
                    let c = s.cause(b);
                    (b, v.to_array().map(f32::to_bits), c.moved_m.map(f32::to_bits), c.last)
                })
                .collect::<Vec<_>>()
        };
        for (i, curve) in curves.iter().enumerate() {
            for owners in [None, Some(&grid)] {
                let (mut fast, mut slow) = (base.clone(), base.clone());
                for j in 0..3 {
                    let push = RadialPush {
                        centre_m: Vec3::new(0.3 + j as f32, -1.7 + i as f32 * 0.4, 0.55),
                        radius_m: 4.5 + j as f32 * 3.1,
                        amount_m: 0.07 + 0.05 * j as f32,
                        falloff: curve,
                        max_len: 0.2,
                        trigger: Trigger::Explosion,
                    };
                    let moved = radial_push(&mut fast, &push, owners);
                    assert_eq!(moved, reference_push(&mut slow, &push, owners), "{curve:?}");
                    assert!(moved > 0);
                }
                assert_eq!(bits(&fast), bits(&slow), "{curve:?}, owners {}", owners.is_some());
            }
        }
    }

    #[test]
    fn the_sparse_walk_of_stored_chunks_gives_the_dense_walks_results_bit_for_bit() {
        // A sparse grid: blocks scattered over a chunk index of hundreds of slots, few of them
        // stored. Its pushes take the sparse path (more slots in the box than stored chunks);
        // the same storage with every index slot allocated (zero bones: a push of them
        // changes no other bone) takes the dense path. The bones of the sparse grid's chunks,
        // their zero signs and attribution must agree bit for bit, with and without owners.
        let mut grid = BlockGrid::new();
        let mut sparse = BoneStorage::new();
        let spots = [(0, 0, 0), (69, 3, 40), (40, 70, 7), (12, 50, 72), (80, 80, 80)];
        for (id, &(x, y, z)) in spots.iter().enumerate() {
            for (k, size) in
                [BlockSize::One, BlockSize::Quarter, BlockSize::TwoAndHalf].into_iter().enumerate()
            {
                let b = Block {
                    min: IVec3::new(x, y, z) + IVec3::new(4 * k as i32, 0, 0),
                    size,
                    kind: BlockKindId(0),
                };
                let e = bevy_ecs::entity::Entity::from_raw_u32(1 + 3 * id as u32 + k as u32);
                grid.insert(e.unwrap(), b).unwrap();
                sparse.ensure_block(&b).unwrap();
            }
        }
        scatter_offsets(&mut sparse);
        let (clo, chi) = sparse.chunk_box().unwrap();
        let mut dense = sparse.clone();
        dense.ensure_box(clo * 8, chi * 8 + IVec3::splat(7)).unwrap();
        assert_eq!(dense.chunk_box(), Some((clo, chi)), "the index is the same");
        let everywhere = (clo * 8 - 9999, chi * 8 + 9999);
        assert!(
            !dense
                .clone()
                .box_chunks_mut(everywhere.0, everywhere.1, Trigger::Explosion)
                .is_sparse()
        );
        let stored_chunks: Vec<IVec3> = sparse.chunk_coords().to_vec();
        let bits = |s: &BoneStorage| {
            let mut out = Vec::new();
            for &c in &stored_chunks {
                for i in 0..512 {
                    let b = c * 8 + IVec3::new(i & 7, (i >> 3) & 7, i >> 6);
                    let (v, cause) = (s.get(b), s.cause(b));
                    out.push((b, v.to_array().map(f32::to_bits), cause.moved_m.map(f32::to_bits)));
                    out.push((b, [cause.last.map_or(0, |t| u32::from(t.number())), 0, 0], [0; 5]));
                }
            }
            out
        };
        let curves = [Falloff::Linear, Falloff::Quadratic, Falloff::Smoothstep];
        let mut sparse_pushes = 0;
        for (i, curve) in curves.iter().enumerate() {
            for owners in [None, Some(&grid)] {
                let (mut a, mut b, mut oracle) = (sparse.clone(), dense.clone(), sparse.clone());
                for (j, r) in [150.0, 40.0, 9.5, 2.2].into_iter().enumerate() {
                    let push = RadialPush {
                        centre_m: Vec3::new(30.3 + 7.0 * j as f32, 21.7, 29.55 + i as f32),
                        radius_m: r,
                        amount_m: 0.07 + 0.05 * j as f32,
                        falloff: curve,
                        max_len: 0.2,
                        trigger: Trigger::Explosion,
                    };
                    let (lo, hi) = (push.centre_m - r, push.centre_m + r);
                    let (lo, hi) = (lo.ceil().as_ivec3(), hi.floor().as_ivec3());
                    let mut probe = a.clone();
                    let was_sparse = probe.box_chunks_mut(lo, hi, Trigger::Explosion).is_sparse();
                    sparse_pushes += was_sparse as u32;
                    let moved = radial_push(&mut a, &push, owners);
                    let moved_dense = radial_push(&mut b, &push, owners);
                    if owners.is_some() {
                        assert_eq!(moved, moved_dense, "r {r}: the same bones move");
                    }
                    assert_eq!(moved, reference_push(&mut oracle, &push, owners), "r {r}");
                }
                assert_eq!(bits(&a), bits(&b), "{curve:?}, owners {}", owners.is_some());
                assert_eq!(bits(&a), bits(&oracle), "{curve:?}, owners {}", owners.is_some());
                assert_eq!(a.touched(), oracle.touched(), "the same boxes are logged touched");
            }
        }
        assert!(sparse_pushes >= 6, "the sparse path ran ({sparse_pushes} pushes)");
    }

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

    #[test]
    fn a_radius_far_beyond_the_grid_walks_only_the_storage() {
        // Stored bones -8..=7 on each axis (two chunks along each axis). A sphere of 100 km
        // covers them all; its box (200,000 bones across) must cost no more than the grid.
        let mut s = BoneStorage::new();
        s.ensure_box(IVec3::splat(-8), IVec3::splat(7)).unwrap();
        let push = RadialPush {
            centre_m: Vec3::new(0.5, 0.25, 0.125),
            radius_m: 100_000.0,
            amount_m: 0.1,
            falloff: &Falloff::Linear,
            max_len: 0.5,
            trigger: Trigger::Explosion,
        };
        let n = radial_push(&mut s, &push, None);
        assert_eq!(n, 16 * 16 * 16, "every stored bone moves (none is at the centre)");
        let b = IVec3::new(7, -8, 3);
        let away = (bone_rest_position_m(b) - push.centre_m).normalize();
        assert!(s.get(b).normalize().dot(away) > 0.999_99);
        // The sphere's box is marked touched clipped to the box storage can hold (its chunk
        // index), widened by one bone (the rest bones next to storage), not 200,000 across.
        let (clo, chi) = s.chunk_box().unwrap();
        let clipped = (clo * 8 - IVec3::ONE, chi * 8 + IVec3::splat(8));
        assert_eq!(s.touched().last(), Some(&clipped));
        assert!((clipped.1 - clipped.0).max_element() < 64);
    }
}
