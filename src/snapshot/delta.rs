//! Snapshot deltas: the change from one snapshot to a later one, so that a replay's keyframes
//! after the first can hold what changed instead of the whole state (docs/keyframes.md).
//!
//! A delta is the later snapshot with every grid cut down to the blocks and bone chunks that
//! differ from the base's (bit for bit) or are new, encoded as a snapshot payload, followed by
//! what the base has and the later one does not: blocks removed (by minimum cell) and chunks no
//! longer stored. Everything else (bodies in flight, configuration, queued events, storage
//! boxes) is small and is carried whole. [`apply_delta`] rebuilds the later snapshot exactly.
//!
//! Layout (little-endian):
//!
//! ```text
//! dentlab-snapshot-delta 1\n    the first line
//! base_tick  u64               the tick of the snapshot it applies to
//! raw_len    u64               the payload's length once decompressed (≤ 1 GiB)
//! zstd frame                   the payload:
//!   partial_len var, partial [partial_len]   a snapshot payload: the later snapshot, its
//!                                             grids cut down to what changed
//!   per grid of it, in order: u8 0 (new: taken whole) or 1 (changed), then for 1:
//!     removed blocks var, their minimum cells (zig-zag deltas, (z, y, x) order)
//!     removed chunks var, their coordinates (zig-zag deltas, (z, y, x) order)
//! ```

use super::codec::{Reader, Writer};
use super::{GridState, Snapshot, SnapshotError, decode_payload, encode_payload};
use dentlab_components::limits;
use glam::IVec3;

/// The first line of a delta.
pub const DELTA_MAGIC: &str = "dentlab-snapshot-delta 1";

/// Canonical (z, y, x) order of cells and chunks.
fn key(c: IVec3) -> (i32, i32, i32) {
    (c.z, c.y, c.x)
}

/// Whether two chunks hold the same bits.
fn same_bits(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The change from `base` to `target`, encoded (see the module's layout).
pub fn encode_delta(base: &Snapshot, target: &Snapshot) -> Vec<u8> {
    let mut removed: Vec<Option<(Vec<IVec3>, Vec<IVec3>)>> = Vec::new();
    let mut partial = target.clone_shallow();
    for g in &target.grids {
        let Some(b) = base.grids.iter().find(|b| b.id == g.id) else {
            partial.grids.push(g.clone());
            removed.push(None);
            continue;
        };
        let mut cut = grid_fields(g);
        // Both block lists are sorted by (z, y, x) of the minimum cell: one merge walk.
        let mut gone = Vec::new();
        let (mut i, mut j) = (0, 0);
        while i < b.blocks.len() || j < g.blocks.len() {
            let (x, y) = (b.blocks.get(i), g.blocks.get(j));
            match (x, y) {
                (Some(x), Some(y)) if x.min == y.min => {
                    let same = x.kind == y.kind
                        && x.size == y.size
                        && x.integrity.to_bits() == y.integrity.to_bits();
                    if !same {
                        cut.blocks.push(*y);
                    }
                    i += 1;
                    j += 1;
                }
                (Some(x), Some(y)) if key(x.min) < key(y.min) => {
                    gone.push(x.min);
                    i += 1;
                }
                (Some(x), None) => {
                    gone.push(x.min);
                    i += 1;
                }
                (_, Some(y)) => {
                    cut.blocks.push(*y);
                    j += 1;
                }
                (None, None) => unreachable!("the loop ends first"),
            }
        }
        let mut gone_chunks = Vec::new();
        let (mut i, mut j) = (0, 0);
        while i < b.chunks.len() || j < g.chunks.len() {
            let (x, y) = (b.chunks.get(i), g.chunks.get(j));
            match (x, y) {
                (Some(x), Some(y)) if x.coord == y.coord => {
                    if !(same_bits(&x.offsets, &y.offsets) && same_bits(&x.causes, &y.causes)) {
                        cut.chunks.push(y.clone());
                    }
                    i += 1;
                    j += 1;
                }
                (Some(x), Some(y)) if key(x.coord) < key(y.coord) => {
                    gone_chunks.push(x.coord);
                    i += 1;
                }
                (Some(x), None) => {
                    gone_chunks.push(x.coord);
                    i += 1;
                }
                (_, Some(y)) => {
                    cut.chunks.push(y.clone());
                    j += 1;
                }
                (None, None) => unreachable!("the loop ends first"),
            }
        }
        partial.grids.push(cut);
        removed.push(Some((gone, gone_chunks)));
    }
    let mut w = Writer(Vec::new());
    let inner = encode_payload(&partial);
    w.var(inner.len() as u64);
    w.0.extend_from_slice(&inner);
    for r in &removed {
        match r {
            None => w.u8(0),
            Some((blocks, chunks)) => {
                w.u8(1);
                for list in [blocks, chunks] {
                    w.var(list.len() as u64);
                    let mut prev = IVec3::ZERO;
                    for &c in list {
                        w.ivec3_delta(c - prev);
                        prev = c;
                    }
                }
            }
        }
    }
    let raw = w.0;
    let stored = zstd::bulk::compress(&raw, super::ZSTD_LEVEL).unwrap_or_else(|_| Vec::new());
    let mut out = format!("{DELTA_MAGIC}\n").into_bytes();
    out.extend_from_slice(&base.tick.to_le_bytes());
    out.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    out.extend_from_slice(&stored);
    out
}

/// Whether `bytes` begin as a delta does.
pub fn is_delta(bytes: &[u8]) -> bool {
    bytes.starts_with(DELTA_MAGIC.as_bytes()) && bytes.get(DELTA_MAGIC.len()) == Some(&b'\n')
}

/// Applies the delta in `bytes` to `base`, which becomes the later snapshot. What is unchanged
/// is moved, not copied, so the work is about the delta's size plus the base's block and chunk
/// counts. On an error `base` may be left part changed: it is to be used no more.
///
/// # Errors
/// `bytes` are not a delta, not whole, or not one for `base` (another tick, a grid or block it
/// does not have); the result is not checked as a world here ([`Snapshot::restore`] does).
pub fn apply_delta(base: &mut Snapshot, bytes: &[u8]) -> Result<(), SnapshotError> {
    let err = |at: &str, m: String| SnapshotError::new(at, m);
    if !is_delta(bytes) {
        return Err(err("line 1", format!("not a snapshot delta: expected `{DELTA_MAGIC}`")));
    }
    let rest = &bytes[DELTA_MAGIC.len() + 1..];
    if rest.len() < 16 {
        return Err(err("header", format!("cut short: {} header bytes of 16", rest.len())));
    }
    let base_tick = u64::from_le_bytes(rest[0..8].try_into().expect("8 bytes"));
    if base_tick != base.tick {
        return Err(err(
            "header.base_tick",
            format!("a delta from tick {base_tick}, applied to the state at tick {}", base.tick),
        ));
    }
    let raw_len = u64::from_le_bytes(rest[8..16].try_into().expect("8 bytes"));
    if raw_len > limits::MAX_SNAPSHOT_PAYLOAD_BYTES {
        return Err(err(
            "header.raw_len",
            format!("{raw_len} bytes: expected at most {}", limits::MAX_SNAPSHOT_PAYLOAD_BYTES),
        ));
    }
    // Decompressed into at most `raw_len` bytes (and one more, to see a frame that is longer).
    let mut raw = Vec::new();
    {
        use std::io::Read;
        let d = zstd::stream::read::Decoder::with_buffer(&rest[16..])
            .map_err(|e| err("payload", format!("not a zstd frame: {e}")))?;
        d.take(raw_len + 1)
            .read_to_end(&mut raw)
            .map_err(|e| err("payload", format!("corrupt zstd data: {e}")))?;
    }
    if raw.len() as u64 != raw_len {
        return Err(err(
            "payload",
            format!("{} bytes once decompressed, not {raw_len}", raw.len()),
        ));
    }
    let mut r = Reader { b: &raw, at: 0 };
    let n = r.count("partial", limits::MAX_SNAPSHOT_PAYLOAD_BYTES, 1)?;
    let inner = r.take("partial", n)?;
    let mut partial = decode_payload(inner)?;
    let mut grids = Vec::with_capacity(partial.grids.len());
    for (gi, cut) in partial.grids.drain(..).enumerate() {
        let f = |x: &str| format!("grids[{gi}].{x}");
        match r.u8(&f("kind"))? {
            0 => grids.push(cut),
            1 => {
                let Some(b) = base.grids.iter_mut().find(|b| b.id == cut.id) else {
                    return Err(err(&f("id"), format!("grid {} is not in the base", cut.id.0)));
                };
                let mut lists = [Vec::new(), Vec::new()];
                let bounds = [b.blocks.len() as u64, b.chunks.len() as u64];
                for (k, list) in lists.iter_mut().enumerate() {
                    let at = f(if k == 0 { "removed_blocks" } else { "removed_chunks" });
                    let n = r.count(&at, bounds[k], 1)?;
                    let mut prev = IVec3::ZERO;
                    for _ in 0..n {
                        let d = r.ivec3_delta(&at)?;
                        prev = super::codec::add3(prev, d)
                            .ok_or_else(|| r.bad(&at, "position out of range".into()))?;
                        list.push(prev);
                    }
                }
                let merged = merge_grid(b, cut, &lists[0], &lists[1]);
                grids.push(merged.map_err(|m| err(&f("blocks"), m))?);
            }
            x => return Err(r.bad(&f("kind"), format!("{x} is not 0 (new) or 1 (changed)"))),
        }
    }
    if r.at != raw.len() {
        return Err(r.bad("payload", format!("{} bytes after the last field", raw.len() - r.at)));
    }
    partial.grids = grids;
    *base = partial;
    Ok(())
}

/// Grid `b` with the change `cut` (changed and new blocks and chunks, and every other field
/// as it now is) and the blocks and chunks removed.
fn merge_grid(
    b: &mut GridState,
    mut cut: GridState,
    gone_blocks: &[IVec3],
    gone_chunks: &[IVec3],
) -> Result<GridState, String> {
    fn merge<T>(
        old: Vec<T>,
        new: Vec<T>,
        gone: &[IVec3],
        at: impl Fn(&T) -> IVec3,
    ) -> Result<Vec<T>, String> {
        let sorted = |v: &[IVec3]| v.windows(2).all(|w| key(w[0]) < key(w[1]));
        let new_at: Vec<IVec3> = new.iter().map(&at).collect();
        if !sorted(gone) || !sorted(&new_at) {
            return Err("changes are not in (z, y, x) order".into());
        }
        let mut out = Vec::with_capacity(old.len() + new_at.len());
        let mut g = 0;
        let mut new = new.into_iter().peekable();
        for x in old {
            let c = at(&x);
            while new.peek().is_some_and(|y| key(at(y)) < key(c)) {
                out.push(new.next().expect("peeked"));
            }
            if gone.get(g) == Some(&c) {
                g += 1;
                continue;
            }
            if new.peek().is_some_and(|y| at(y) == c) {
                out.push(new.next().expect("peeked"));
                continue;
            }
            out.push(x);
        }
        out.extend(new);
        if g != gone.len() {
            return Err(format!("removes {} of what the base does not have", gone.len() - g));
        }
        Ok(out)
    }
    let (blocks, chunks) = (std::mem::take(&mut b.blocks), std::mem::take(&mut b.chunks));
    cut.blocks = merge(blocks, std::mem::take(&mut cut.blocks), gone_blocks, |x| x.min)?;
    cut.chunks = merge(chunks, std::mem::take(&mut cut.chunks), gone_chunks, |x| x.coord)?;
    Ok(cut)
}

impl Snapshot {
    /// A copy of everything but the grids (left empty).
    fn clone_shallow(&self) -> Snapshot {
        Snapshot {
            tick: self.tick,
            seed: self.seed,
            spawn_counter: self.spawn_counter,
            fixed_step: self.fixed_step,
            config: self.config.clone(),
            applied_limits: self.applied_limits,
            grids: Vec::new(),
            projectiles: self.projectiles.clone(),
            impactors: self.impactors.clone(),
            pending: self.pending.clone(),
        }
    }
}

/// A copy of a grid's fields but its blocks and chunks (left empty).
fn grid_fields(g: &GridState) -> GridState {
    GridState {
        id: g.id,
        blocks: Vec::new(),
        cell_bounds: g.cell_bounds,
        kind_multipliers: g.kind_multipliers.clone(),
        chunk_box: g.chunk_box,
        stored_chunks: g.stored_chunks.clone(),
        chunks: Vec::new(),
        touched: g.touched.clone(),
        settled: g.settled.clone(),
        placement: g.placement,
    }
}
