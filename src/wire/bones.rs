//! The bone-state message: the bones whose quantised value changed, per grid, as quantised
//! absolute values (docs/wire.md).
//!
//! Layout (version 1), after a 1-byte tag `0xB1`: `varint tick · u8 flags` (bit 0: full;
//! bit 1: the body is range-coded), then the body, in one of two forms with the same content.
//!
//! The plain body (bit 1 clear):
//!
//! ```text
//! varint grids
//! per grid (grid ids strictly increasing):
//!   varint grid id · f32 MaxBoneOffset in force · varint chunks
//!   per chunk (strictly increasing (z, y, x) chunk order):
//!     zigzag dx, dy, dz from the previous chunk (the first from (0, 0, 0))
//!     varint bones − 1 · the local indices (z·8 + y)·8 + x as gaps: first, then next − previous − 1
//!   values: all x, then all y, then all z; each one byte, the zigzag of q − previous q
//!   (previous: the grid's previous bone in the message, 0 first) wrapped into −127..=127
//! ```
//!
//! The range-coded body (bit 1 set; [`super::range`], to the end of the message): the same
//! fields as adaptive Exp-Golomb integers — grids; per grid its id minus the previous id
//! minus 1, one bit "same MaxBoneOffset as the grid before" (the first grid: its 32 bits),
//! chunks; per chunk dx, dy, dz, bones − 1 and the index gaps; then per bone its three
//! components as `q − prediction` wrapped into −127..=127, the prediction being the bone at
//! x − 1, else y − 1, else z − 1 among the grid's bones in the message, else the grid's
//! previous bone, else 0 (each component and kind of prediction has its own probabilities).
//! The encoder sends whichever body is shorter.
//!
//! A component `v` is sent as `q = round(v · 127 / M)` clamped to −127..=127 (255 levels);
//! the receiver's value is `q · M / 127`, within `M / 254` of `v` for every `|v| ≤ M`.

use super::codec::{Reader, WireError, Writer};
use super::range::{RangeDecoder, RangeEncoder, SignedModel, UnsignedModel};
use dentlab_components::limits::MAX_GRIDS;
use glam::IVec3;
use std::collections::BTreeMap;

/// First byte of a bone-state message: kind `B`, format version 1.
pub const BONE_MESSAGE_TAG: u8 = 0xB1;
/// Flag: the message lists every non-zero bone of every grid; anything absent is at rest.
pub const FLAG_FULL: u8 = 1;
/// Flag: the body is range-coded.
pub const FLAG_CODED: u8 = 2;
/// Flag: `MaxBoneOffset` (an `f32`) follows the flags.
pub const FLAG_MAX: u8 = 4;
/// The most quantised level: components go from −127 to 127 (255 levels).
pub const Q_MAX: i32 = 127;
/// The most chunks one grid's part of a message may list.
pub const MAX_MESSAGE_CHUNKS: u64 = 1 << 20;
/// Bones along a chunk edge.
const EDGE: i32 = 8;

/// Quantises one component to 255 levels over `−max..=max`.
pub fn quantise(v: f32, max: f32) -> i8 {
    let q = (f64::from(v) * f64::from(Q_MAX) / f64::from(max)).round();
    q.clamp(-f64::from(Q_MAX), f64::from(Q_MAX)) as i8
}

/// The value a receiver gives a quantised component (in `f64`: exactly `q · max / 127`
/// rounded once).
pub fn dequantise(q: i8, max: f32) -> f64 {
    f64::from(q) * f64::from(max) / f64::from(Q_MAX)
}

/// One grid's part of a message.
#[derive(Clone, Debug, PartialEq)]
pub struct GridBones {
    /// The grid (`GridId`).
    pub grid: u32,
    /// `(bone, quantised offset)`, in (chunk (z, y, x), local index) order, each bone once.
    pub bones: Vec<(IVec3, [i8; 3])>,
}

/// A decoded bone-state message.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BoneMessage {
    /// The tick whose end state it carries.
    pub tick: u64,
    /// Every non-zero bone of every grid (sent when `MaxBoneOffset` changed, or to repair a
    /// desync): the receiver drops what it had.
    pub full: bool,
    /// `MaxBoneOffset` the values are quantised over, metres: in the first message a client
    /// gets and in every full one; otherwise absent (the client's stays in force).
    pub max_bone_offset_m: Option<f32>,
    /// Per grid, in increasing grid order.
    pub grids: Vec<GridBones>,
}

/// The chunk of a bone and its local index.
pub fn chunk_and_local(b: IVec3) -> (IVec3, usize) {
    let c = b.div_euclid(IVec3::splat(EDGE));
    let l = b.rem_euclid(IVec3::splat(EDGE));
    (c, ((l.z * EDGE + l.y) * EDGE + l.x) as usize)
}

/// Bones (in chunk order) grouped into runs of one chunk each: the chunk and its bones'
/// local indices, as both encodings write them.
fn chunk_runs(bones: &[(IVec3, [i8; 3])]) -> Vec<(IVec3, Vec<usize>)> {
    let mut runs: Vec<(IVec3, Vec<usize>)> = Vec::new();
    for (b, _) in bones {
        let (c, l) = chunk_and_local(*b);
        match runs.last_mut() {
            Some((lc, ls)) if *lc == c => ls.push(l),
            _ => runs.push((c, vec![l])),
        }
    }
    runs
}

/// The ordering key of a chunk: (z, y, x).
pub fn chunk_key(c: IVec3) -> (i32, i32, i32) {
    (c.z, c.y, c.x)
}

/// Sorts bones into message order: chunk (z, y, x), then local index.
pub fn sort_bones(bones: &mut [(IVec3, [i8; 3])]) {
    bones.sort_by_key(|(b, _)| {
        let (c, l) = chunk_and_local(*b);
        (chunk_key(c), l)
    });
}

fn wrap(v: i32) -> i32 {
    (v + Q_MAX).rem_euclid(2 * Q_MAX + 1) - Q_MAX
}

fn zz8(r: i32) -> u8 {
    (if r >= 0 { 2 * r } else { -2 * r - 1 }) as u8
}

fn unzz8(b: u8) -> i32 {
    let b = i32::from(b);
    if b & 1 == 0 { b / 2 } else { -(b + 1) / 2 }
}

fn encode_body(msg: &BoneMessage, w: &mut Writer) {
    w.varint(msg.grids.len() as u64);
    for g in &msg.grids {
        w.varint(u64::from(g.grid));
        let runs = chunk_runs(&g.bones);
        w.varint(runs.len() as u64);
        let mut prev = IVec3::ZERO;
        for (c, ls) in &runs {
            let d = *c - prev;
            w.zigzag(i64::from(d.x));
            w.zigzag(i64::from(d.y));
            w.zigzag(i64::from(d.z));
            prev = *c;
            w.varint(ls.len() as u64 - 1);
            let mut last: Option<usize> = None;
            for &l in ls {
                w.varint(match last {
                    None => l as u64,
                    Some(p) => (l - p - 1) as u64,
                });
                last = Some(l);
            }
        }
        for k in 0..3 {
            let mut p = 0i32;
            for (_, q) in &g.bones {
                let q = i32::from(q[k]);
                w.u8(zz8(wrap(q - p)));
                p = q;
            }
        }
    }
}

fn header(msg: &BoneMessage, coded: bool) -> Writer {
    let mut w = Writer::default();
    w.u8(BONE_MESSAGE_TAG);
    w.varint(msg.tick);
    let flags = if msg.full { FLAG_FULL } else { 0 }
        | if coded { FLAG_CODED } else { 0 }
        | if msg.max_bone_offset_m.is_some() { FLAG_MAX } else { 0 };
    w.u8(flags);
    if let Some(m) = msg.max_bone_offset_m {
        w.f32(m);
    }
    w
}

/// Encodes a message with the shortest body: plain, or range-coded under whichever
/// prediction makes it shortest (flag bit 1 says which).
pub fn encode_bones(msg: &BoneMessage) -> Vec<u8> {
    let mut best = encode_bones_raw(msg);
    for mode in 0..PREDICTION_MODES {
        let mut w = header(msg, true);
        w.bytes(&encode_body_coded(msg, mode));
        if w.buf.len() < best.len() {
            best = w.buf;
        }
    }
    best
}

/// Predictions the coded body may use (2 bits in the body say which; see [`predict`]).
pub const PREDICTION_MODES: u32 = 3;

/// For each bone of `bones` (in message order), the bones before it at x − 1, y − 1 and
/// z − 1 (positions only: a decoder knows them before any value).
fn neighbours(bones: &[(IVec3, [i8; 3])]) -> Vec<[Option<usize>; 3]> {
    let key = |b: IVec3| {
        let (c, l) = chunk_and_local(b);
        (chunk_key(c), l)
    };
    let find = |b: IVec3| bones.binary_search_by_key(&key(b), |(x, _)| key(*x)).ok();
    (0..bones.len())
        .map(|i| {
            let b = bones[i].0;
            [IVec3::X, IVec3::Y, IVec3::Z]
                .map(|d| b.checked_sub(d).and_then(find).filter(|j| *j < i))
        })
        .collect()
}

/// The prediction of bone `i` under `mode` — 0: none (0); 1: the bone at x − 1, else y − 1,
/// else z − 1, else the previous bone; 2: the rounded mean of those of the three present,
/// else none — and whether it came from a lattice neighbour. `q(j)` is bone `j`'s value.
fn predict(
    mode: u32,
    i: usize,
    near: &[Option<usize>; 3],
    q: impl Fn(usize) -> [i32; 3],
) -> ([i32; 3], bool) {
    let first = near.iter().flatten().next().copied();
    match (mode, first) {
        (0, _) => ([0; 3], false),
        (1, Some(j)) => (q(j), true),
        (1, None) => (i.checked_sub(1).map_or([0; 3], q), false),
        (_, None) => ([0; 3], false),
        (_, Some(_)) => {
            let js: Vec<usize> = near.iter().flatten().copied().collect();
            let n = js.len() as i32;
            let mut s = [0i32; 3];
            for j in js {
                for (s, v) in s.iter_mut().zip(q(j)) {
                    *s += v;
                }
            }
            (s.map(|s| (2 * s + n).div_euclid(2 * n)), true)
        }
    }
}

/// The context of a component: how large the bone's previous component is (0, 1–3, 4–15,
/// 16 and up; the first component looks at nothing).
fn magnitude_class(v: i32) -> usize {
    match v.unsigned_abs() {
        0 => 0,
        1..=3 => 1,
        4..=15 => 2,
        _ => 3,
    }
}

/// The adaptive probabilities of a coded body.
#[derive(Default)]
struct Models {
    grids: UnsignedModel,
    grid_gap: UnsignedModel,
    chunks: UnsignedModel,
    delta: [SignedModel; 3],
    bones: UnsignedModel,
    gap: UnsignedModel,
    value: [[[SignedModel; 4]; 3]; 2],
}

fn encode_body_coded(msg: &BoneMessage, mode: u32) -> Vec<u8> {
    let mut e = RangeEncoder::default();
    let mut m = Models::default();
    e.direct(mode, 2);
    m.grids.put(&mut e, msg.grids.len() as u32);
    let mut prev_grid: Option<u32> = None;
    for g in &msg.grids {
        m.grid_gap
            .put(&mut e, prev_grid.map_or(g.grid, |p| g.grid.wrapping_sub(p).wrapping_sub(1)));
        prev_grid = Some(g.grid);
        let runs = chunk_runs(&g.bones);
        m.chunks.put(&mut e, runs.len() as u32);
        let mut prev = IVec3::ZERO;
        for (c, ls) in &runs {
            let d = (*c - prev).to_array();
            for (model, d) in m.delta.iter_mut().zip(d) {
                model.put(&mut e, i64::from(d));
            }
            prev = *c;
            m.bones.put(&mut e, ls.len() as u32 - 1);
            let mut last: Option<usize> = None;
            for &l in ls {
                m.gap.put(&mut e, last.map_or(l, |p| l - p - 1) as u32);
                last = Some(l);
            }
        }
        let nb = neighbours(&g.bones);
        for (i, near) in nb.iter().enumerate() {
            let (pred, near) = predict(mode, i, near, |j| g.bones[j].1.map(i32::from));
            let q = g.bones[i].1.map(i32::from);
            for k in 0..3 {
                let ctx = if k == 0 { 0 } else { magnitude_class(q[k - 1]) };
                let r = wrap(q[k] - pred[k]);
                m.value[usize::from(near)][k][ctx].put(&mut e, i64::from(r));
            }
        }
    }
    e.finish()
}

fn decode_body_coded(data: &[u8], at: usize, msg: &mut BoneMessage) -> Result<(), WireError> {
    let bad = |field: &'static str, expected: String| WireError::Invalid { at, field, expected };
    let mut d = RangeDecoder::new(data, at)?;
    let mut m = Models::default();
    let mode = d.direct(2)?;
    if mode >= PREDICTION_MODES {
        return Err(bad(
            "prediction",
            format!("a prediction mode below {PREDICTION_MODES}, got {mode}"),
        ));
    }
    let grids = m.grids.get(&mut d)?;
    if u64::from(grids) > MAX_GRIDS as u64 {
        return Err(bad("grids", format!("at most {MAX_GRIDS}, got {grids}")));
    }
    let mut prev_grid: Option<u32> = None;
    let lim = i64::from(i32::MAX / EDGE);
    for _ in 0..grids {
        let gap = m.grid_gap.get(&mut d)?;
        let grid = match prev_grid {
            None => Some(gap),
            Some(p) => p.checked_add(gap).and_then(|v| v.checked_add(1)),
        }
        .ok_or_else(|| bad("grid", "grid ids within u32".into()))?;
        prev_grid = Some(grid);
        let chunks = u64::from(m.chunks.get(&mut d)?);
        if chunks > MAX_MESSAGE_CHUNKS {
            return Err(bad("chunks", format!("at most {MAX_MESSAGE_CHUNKS}, got {chunks}")));
        }
        let mut bones: Vec<(IVec3, [i8; 3])> = Vec::new();
        let mut prev = IVec3::ZERO;
        let mut prev_key: Option<(i32, i32, i32)> = None;
        for _ in 0..chunks {
            let mut c = [0i32; 3];
            for k in 0..3 {
                let v = i64::from(prev[k])
                    .checked_add(m.delta[k].get(&mut d)?)
                    .filter(|v| (-lim..=lim).contains(v))
                    .ok_or_else(|| bad("chunk", format!("chunk coordinates within ±{lim}")))?;
                c[k] = v as i32;
            }
            let c = IVec3::from_array(c);
            if prev_key.is_some_and(|p| chunk_key(c) <= p) {
                return Err(bad("chunk", "chunks in increasing (z, y, x) order".into()));
            }
            prev_key = Some(chunk_key(c));
            prev = c;
            let n = m.bones.get(&mut d)?;
            if n > 511 {
                return Err(bad(
                    "chunk.bones",
                    format!("at most 512 bones, got {}", u64::from(n) + 1),
                ));
            }
            let mut l: i64 = -1;
            for _ in 0..=n {
                l += i64::from(m.gap.get(&mut d)?) + 1;
                if l > 511 {
                    return Err(bad("chunk.index", "local indices below 512".into()));
                }
                let li = l as i32;
                bones.push((
                    c * EDGE + IVec3::new(li % EDGE, (li / EDGE) % EDGE, li / (EDGE * EDGE)),
                    [0; 3],
                ));
            }
        }
        // Predictions read only bones before the one being decoded: decode in order.
        let nb = neighbours(&bones);
        for i in 0..bones.len() {
            let (pred, near) = predict(mode, i, &nb[i], |j| bones[j].1.map(i32::from));
            let mut q = [0i32; 3];
            for k in 0..3 {
                let ctx = if k == 0 { 0 } else { magnitude_class(q[k - 1]) };
                let r = m.value[usize::from(near)][k][ctx].get(&mut d)?;
                if !(-i64::from(Q_MAX)..=i64::from(Q_MAX)).contains(&r) {
                    return Err(bad("values", format!("residuals within ±{Q_MAX}, got {r}")));
                }
                q[k] = wrap(pred[k] + r as i32);
            }
            bones[i].1 = q.map(|v| v as i8);
        }
        msg.grids.push(GridBones { grid, bones });
    }
    Ok(())
}

/// Encodes a message with the plain body (what the range coding saves is measured
/// against it).
pub fn encode_bones_raw(msg: &BoneMessage) -> Vec<u8> {
    let mut w = header(msg, false);
    encode_body(msg, &mut w);
    w.buf
}

fn decode_body(r: &mut Reader<'_>, msg: &mut BoneMessage) -> Result<(), WireError> {
    let grids = r.varint_max("grids", MAX_GRIDS as u64)?;
    let mut last_grid: Option<u32> = None;
    for _ in 0..grids {
        let at = r.at();
        let grid = r.varint_max("grid", u64::from(u32::MAX))? as u32;
        if last_grid.is_some_and(|l| grid <= l) {
            return Err(WireError::Invalid {
                at,
                field: "grid",
                expected: format!(
                    "grid ids in increasing order, {grid} after {}",
                    last_grid.unwrap_or(0)
                ),
            });
        }
        last_grid = Some(grid);
        // Each chunk takes at least 5 bytes: a bound on the count before anything is kept.
        let chunks = r.varint_max("chunks", (r.remaining() / 5) as u64)?;
        let mut bones = Vec::new();
        let mut prev = IVec3::ZERO;
        let mut prev_key: Option<(i32, i32, i32)> = None;
        let lim = i64::from(i32::MAX / EDGE);
        for _ in 0..chunks {
            let at = r.at();
            let mut c = [0i32; 3];
            for (k, field) in ["chunk.dx", "chunk.dy", "chunk.dz"].into_iter().enumerate() {
                let d = r.zigzag(field)?;
                let v = i64::from(prev[k]).checked_add(d).filter(|v| (-lim..=lim).contains(v));
                c[k] = v
                    .ok_or_else(|| r.invalid(field, format!("a chunk coordinate within ±{lim}")))?
                    as i32;
            }
            let c = IVec3::from_array(c);
            if prev_key.is_some_and(|p| chunk_key(c) <= p) {
                return Err(WireError::Invalid {
                    at,
                    field: "chunk",
                    expected: "chunks in increasing (z, y, x) order".into(),
                });
            }
            prev_key = Some(chunk_key(c));
            prev = c;
            let n = r.varint_max("chunk.bones", 511)? + 1;
            let mut l: i64 = -1;
            for _ in 0..n {
                let gap = r.varint_max("chunk.index", 511)? as i64;
                l += gap + 1;
                if l > 511 {
                    return Err(r.invalid("chunk.index", "local indices below 512"));
                }
                let l = l as i32;
                let local = IVec3::new(l % EDGE, (l / EDGE) % EDGE, l / (EDGE * EDGE));
                bones.push((c * EDGE + local, [0i8; 3]));
            }
        }
        if bones.len() > r.remaining() / 3 {
            return Err(WireError::Truncated { at: r.at(), field: "values" });
        }
        for k in 0..3 {
            let mut p = 0i32;
            for b in bones.iter_mut() {
                let at = r.at();
                let z = r.u8("values")?;
                if z == 255 {
                    return Err(WireError::Invalid {
                        at,
                        field: "values",
                        expected: "a byte below 255".into(),
                    });
                }
                let q = wrap(p + unzz8(z));
                b.1[k] = q as i8;
                p = q;
            }
        }
        msg.grids.push(GridBones { grid, bones });
    }
    Ok(())
}

/// Decodes a bone-state message; anything malformed (cut, wrong tag or version, counts or
/// coordinates out of range, unordered grids, chunks or bones, trailing bytes) is an error.
pub fn decode_bones(bytes: &[u8]) -> Result<BoneMessage, WireError> {
    let mut r = Reader::new(bytes, 0);
    let tag = r.u8("tag")?;
    if tag != BONE_MESSAGE_TAG {
        return Err(WireError::Invalid {
            at: 0,
            field: "tag",
            expected: format!(
                "{BONE_MESSAGE_TAG:#04x} (a bone-state message, version 1), got {tag:#04x}"
            ),
        });
    }
    let mut msg = BoneMessage { tick: r.varint("tick")?, ..Default::default() };
    let at = r.at();
    let flags = r.u8("flags")?;
    if flags & !(FLAG_FULL | FLAG_CODED | FLAG_MAX) != 0 {
        return Err(WireError::Invalid {
            at,
            field: "flags",
            expected: format!("bits 0 to 2 only, got {flags:#04x}"),
        });
    }
    msg.full = flags & FLAG_FULL != 0;
    if flags & FLAG_MAX != 0 {
        let at = r.at();
        let max = r.f32("max_bone_offset_m")?;
        if !(max.is_finite() && max > 0.0) {
            return Err(WireError::Invalid {
                at,
                field: "max_bone_offset_m",
                expected: format!("a finite length above 0, got {max}"),
            });
        }
        msg.max_bone_offset_m = Some(max);
    } else if msg.full {
        return Err(WireError::Invalid {
            at,
            field: "flags",
            expected: "a full message to carry MaxBoneOffset (bit 2)".into(),
        });
    }
    if flags & FLAG_CODED != 0 {
        let at = r.at();
        decode_body_coded(r.rest(), at, &mut msg)?;
    } else {
        decode_body(&mut r, &mut msg)?;
        r.finish("body")?;
    }
    Ok(msg)
}

/// What a client that does not simulate holds: the `MaxBoneOffset` of its values and, per
/// grid, every non-zero quantised bone.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClientMirror {
    /// `MaxBoneOffset` in force (from the first message, then every full one).
    pub max_bone_offset_m: Option<f32>,
    /// Per grid: bone → quantised offset.
    pub grids: BTreeMap<u32, GridMirror>,
}

/// One grid's bones as a client holds them: bone (x, y, z) → quantised offset.
pub type GridMirror = BTreeMap<(i32, i32, i32), [i8; 3]>;

impl ClientMirror {
    /// Applies one message. A full one replaces everything; any other must not change
    /// `MaxBoneOffset` (the encoder sends a full message when it changes) and needs one in
    /// force: an error otherwise, and nothing is applied.
    pub fn apply(&mut self, msg: &BoneMessage) -> Result<(), WireError> {
        let bad =
            |expected: String| WireError::Invalid { at: 0, field: "max_bone_offset_m", expected };
        if msg.full {
            self.grids.clear();
        } else {
            match (self.max_bone_offset_m, msg.max_bone_offset_m) {
                (None, None) => return Err(bad("a MaxBoneOffset in the first message".into())),
                (Some(have), Some(got)) if have.to_bits() != got.to_bits() => {
                    return Err(bad(format!(
                        "{have} (a change comes in a full message), got {got}"
                    )));
                }
                _ => {}
            }
        }
        if let Some(m) = msg.max_bone_offset_m {
            self.max_bone_offset_m = Some(m);
        }
        for g in &msg.grids {
            let entry = self.grids.entry(g.grid).or_default();
            for (b, q) in &g.bones {
                if *q == [0; 3] {
                    entry.remove(&(b.x, b.y, b.z));
                } else {
                    entry.insert((b.x, b.y, b.z), *q);
                }
            }
        }
        Ok(())
    }

    /// The client's offset of bone `b` of `grid`, metres (zero if it has none).
    pub fn get(&self, grid: u32, b: IVec3) -> [f64; 3] {
        let (Some(m), Some(bones)) = (self.max_bone_offset_m, self.grids.get(&grid)) else {
            return [0.0; 3];
        };
        bones.get(&(b.x, b.y, b.z)).map_or([0.0; 3], |q| q.map(|c| dequantise(c, m)))
    }

    /// Non-zero bones held, over all grids.
    pub fn len(&self) -> usize {
        self.grids.values().map(BTreeMap::len).sum()
    }

    /// Whether the client holds no deformed bone.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantising_uses_255_levels_and_stays_within_max_over_254() {
        assert_eq!(quantise(1.0, 1.0), 127);
        assert_eq!(quantise(-1.0, 1.0), -127);
        assert_eq!(quantise(0.0, 1.0), 0);
        // 0.5 · 127 = 63.5 rounds away from zero.
        assert_eq!(quantise(0.5, 1.0), 64);
        assert_eq!(quantise(2.0, 1.0), 127, "past the range clamps");
        for i in -1000..=1000 {
            let v = i as f32 / 1000.0 * 0.3;
            let e = (dequantise(quantise(v, 0.3), 0.3) - f64::from(v)).abs();
            assert!(e <= 0.3 / 254.0 + 1e-9, "{v}: {e}");
        }
    }

    #[test]
    fn a_hand_made_message_has_the_documented_bytes() {
        let msg = BoneMessage {
            tick: 5,
            full: false,
            max_bone_offset_m: Some(1.0),
            grids: vec![GridBones {
                grid: 1,
                bones: vec![(IVec3::new(1, 0, 0), [3, 0, -1]), (IVec3::new(2, 0, 0), [4, 0, -1])],
            }],
        };
        let bytes = encode_bones_raw(&msg);
        let mut want = vec![0xB1, 5, 4];
        want.extend_from_slice(&1.0f32.to_le_bytes());
        // One grid, id 1.
        want.extend_from_slice(&[1, 1]);
        // One chunk at (0,0,0); 2 bones: indices 1, then gap 0.
        want.extend_from_slice(&[1, 0, 0, 0, 1, 1, 0]);
        // x: 3, then +1 (zigzag 6, 2); y: 0, 0; z: -1 (1), then 0.
        want.extend_from_slice(&[6, 2, 0, 0, 1, 0]);
        assert_eq!(bytes, want);
        assert_eq!(decode_bones(&bytes).unwrap(), msg);
    }

    #[test]
    fn residuals_wrap_so_every_value_pair_takes_one_byte() {
        let msg = BoneMessage {
            tick: 0,
            full: true,
            max_bone_offset_m: Some(0.5),
            grids: vec![GridBones {
                grid: 0,
                bones: vec![
                    (IVec3::new(-9, 0, 0), [-127, 127, 0]),
                    (IVec3::new(-8, 0, 0), [127, -127, 0]),
                ],
            }],
        };
        assert_eq!(decode_bones(&encode_bones_raw(&msg)).unwrap(), msg);
        assert_eq!(decode_bones(&encode_bones(&msg)).unwrap(), msg);
    }

    #[test]
    fn malformed_messages_are_errors() {
        assert!(decode_bones(&[]).is_err());
        assert!(decode_bones(&[0xB2, 0, 0]).is_err(), "unknown version");
        assert!(decode_bones(&[0xB1, 0, 8, 0]).is_err(), "unknown flag");
        assert!(decode_bones(&[0xB1, 0, 0, 0, 9]).is_err(), "trailing byte");
        assert!(decode_bones(&[0xB1, 0, 2, 0xff, 0xff, 0xff, 0xff]).is_err(), "bad coded body");
        let mut nan = vec![0xB1, 0, 4];
        nan.extend_from_slice(&f32::NAN.to_le_bytes());
        nan.push(0);
        assert!(decode_bones(&nan).is_err());
        assert!(decode_bones(&[0xB1, 0, 1, 0]).is_err(), "a full message without MaxBoneOffset");
    }
}
