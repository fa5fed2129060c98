//! The per-run measurer: encodes every tick both ways and against SE1's boxes, keeping what
//! clients have (docs/wire.md).
//!
//! [`WireMeasurer::after_tick`] runs outside the simulation's systems, given the tick's input
//! events: it reads the boxes of bones the tick wrote (`BoneStorage::written_last_tick`: the
//! triggers' boxes and the no-inversion pass's own, kept until the next tick — nothing is
//! added to the simulation's schedule), visits only the bones in those boxes,
//! compares each with the copy of the server's bones it keeps (allocated by 8³ chunk where a
//! bone ever moved), and encodes what changed. Its wall time is kept apart
//! ([`WireTotals::time`]) so that a run's ticks per second leave it out.

use super::bones::{BoneMessage, GridBones, encode_bones, encode_bones_raw, quantise, sort_bones};
use super::events::{EventMessage, encode_events};
use super::se1::{se1_bytes, segment_simple};
use bevy_ecs::prelude::*;
use dentlab_components::bones::BoneStorage;
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::events::SimEvent;
use dentlab_components::grid::GridId;
use dentlab_systems::prelude::Simulation;
use glam::IVec3;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

const EDGE: i32 = 8;
const CHUNK: usize = 512;

/// One tick's figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickWire {
    /// Input events given this tick.
    pub events: u64,
    /// Bytes of the events message (0 when the tick had no events and no configuration change).
    pub event_bytes: u64,
    /// Bones whose exact offset changed this tick.
    pub changed_bones: u64,
    /// Bones whose quantised value changed (what the bone-state message carries).
    pub sent_bones: u64,
    /// Bytes of the bone-state message (0 when no quantised value changed).
    pub bone_bytes: u64,
    /// Bytes the same message takes without zstd (what the entropy coding saves).
    pub bone_raw_bytes: u64,
    /// Bones in the tick's dirty regions (stored bones of the boxes it wrote).
    pub dirty_bones: u64,
    /// Bytes SE1's dense boxes take for the tick's dirty regions, zeros included: the baseline.
    pub se1_bytes: u64,
    /// SE1's boxes for the dirty regions.
    pub se1_boxes: u64,
    /// Bytes SE1's boxes would take for the changed bones alone (a floor under SE1's cost).
    pub se1_changed_bytes: u64,
    /// Whether the bone-state message was full (`MaxBoneOffset` changed).
    pub full: bool,
}

/// A run's sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WireTotals {
    /// Ticks measured.
    pub ticks: u64,
    /// Sums of every tick's figures.
    pub sum: TickWire,
    /// Full bone-state messages sent.
    pub full_messages: u64,
    /// Wall time spent measuring (outside the simulation's systems).
    pub time: Duration,
}

impl WireTotals {
    /// Adds one tick.
    pub fn add(&mut self, t: &TickWire) {
        self.ticks += 1;
        let s = &mut self.sum;
        s.events += t.events;
        s.event_bytes += t.event_bytes;
        s.changed_bones += t.changed_bones;
        s.sent_bones += t.sent_bones;
        s.bone_bytes += t.bone_bytes;
        s.bone_raw_bytes += t.bone_raw_bytes;
        s.dirty_bones += t.dirty_bones;
        s.se1_bytes += t.se1_bytes;
        s.se1_boxes += t.se1_boxes;
        s.se1_changed_bytes += t.se1_changed_bytes;
        self.full_messages += u64::from(t.full);
    }

    /// `bytes / n`, 0 when `n` is 0.
    pub fn per(bytes: u64, n: u64) -> f64 {
        if n == 0 { 0.0 } else { bytes as f64 / n as f64 }
    }

    /// `part` as a share of `whole` (`"47 %"`), or a dash when `whole` is 0 (nothing sent:
    /// no share to give).
    fn share(part: u64, whole: u64) -> String {
        if whole == 0 {
            "—".into()
        } else {
            format!("{:.0} %", 100.0 * part as f64 / whole as f64)
        }
    }

    /// The summary's lines: both encodings per tick and per event, beside SE1's boxes.
    pub fn lines(&self) -> Vec<String> {
        let s = &self.sum;
        let (t, e) = (self.ticks, s.events);
        vec![
            format!(
                "  wire, events only: {} B ({:.1} B/tick, {:.1} B/event)",
                s.event_bytes,
                Self::per(s.event_bytes, t),
                Self::per(s.event_bytes, e)
            ),
            format!(
                "  wire, bone state:  {} B ({:.1} B/tick, {:.1} B/event, {:.2} B/changed bone; {} changed, {} sent)",
                s.bone_bytes,
                Self::per(s.bone_bytes, t),
                Self::per(s.bone_bytes, e),
                Self::per(s.bone_bytes, s.changed_bones),
                s.changed_bones,
                s.sent_bones
            ),
            format!(
                "  SE1 dense boxes:   {} B ({:.1} B/tick, {:.1} B/event, {:.2} B/changed bone; {} boxes of {} dirty bones); bone state is {} of it",
                s.se1_bytes,
                Self::per(s.se1_bytes, t),
                Self::per(s.se1_bytes, e),
                Self::per(s.se1_bytes, s.changed_bones),
                s.se1_boxes,
                s.dirty_bones,
                Self::share(s.bone_bytes, s.se1_bytes)
            ),
            format!(
                "  (SE1 boxes of the changed bones alone: {} B, {:.2} B/changed bone; bone state is {} of it)",
                s.se1_changed_bytes,
                Self::per(s.se1_changed_bytes, s.changed_bones),
                Self::share(s.bone_bytes, s.se1_changed_bytes)
            ),
        ]
    }
}

/// The server's bones as last seen, and what clients have, for one 8³ chunk.
struct MirrorChunk {
    exact: [[u32; 3]; CHUNK],
    q: [[i8; 3]; CHUNK],
}

/// Per grid.
#[derive(Default)]
struct MirrorGrid {
    chunks: BTreeMap<(i32, i32, i32), Box<MirrorChunk>>,
}

/// Encoder state: what every client has, and the run's figures.
pub struct WireMeasurer {
    grids: BTreeMap<u32, MirrorGrid>,
    max_in_force: f32,
    /// Whether clients have been sent `MaxBoneOffset` (in the first message).
    max_sent: bool,
    config: SimulationConfiguration,
    /// The run's sums.
    pub totals: WireTotals,
    /// The last tick's figures.
    pub last: TickWire,
    /// The last tick's events message, if one was sent.
    pub last_events: Option<Vec<u8>>,
    /// The last tick's bone-state message, if one was sent.
    pub last_bones: Option<Vec<u8>>,
}

fn chunk_of(b: IVec3) -> (IVec3, usize) {
    let c = b.div_euclid(IVec3::splat(EDGE));
    let l = b.rem_euclid(IVec3::splat(EDGE));
    (c, ((l.z * EDGE + l.y) * EDGE + l.x) as usize)
}

impl WireMeasurer {
    /// Takes `sim`'s present bones as what clients already have (a client joins with the
    /// world as it is: a snapshot or the scenario).
    pub fn new(sim: &mut Simulation) -> Self {
        let config = sim.world.resource::<SimulationConfiguration>().clone();
        let mut m = Self {
            grids: BTreeMap::new(),
            max_in_force: config.bone_deformation.max_bone_offset_m,
            max_sent: false,
            config,
            totals: WireTotals::default(),
            last: TickWire::default(),
            last_events: None,
            last_bones: None,
        };
        let max = m.max_in_force;
        let mut q = sim.world.query::<(&GridId, &BoneStorage)>();
        for (id, bones) in q.iter(&sim.world) {
            let g = m.grids.entry(id.0).or_default();
            for (b, v) in bones.iter_nonzero() {
                let (c, l) = chunk_of(b);
                let ch = g.chunks.entry((c.x, c.y, c.z)).or_insert_with(new_chunk);
                ch.exact[l] = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                ch.q[l] = [quantise(v.x, max), quantise(v.y, max), quantise(v.z, max)];
            }
        }
        m
    }

    /// Measures the tick `sim` just ran (`tick`: ticks done; `events`: the input events it
    /// was given, in order): encodes the events and any configuration change, the bones whose
    /// quantised value changed, and SE1's boxes of the tick's dirty regions.
    pub fn after_tick(&mut self, sim: &mut Simulation, tick: u64, events: &[SimEvent]) -> TickWire {
        let start = Instant::now();
        // What the tick wrote: its triggers' boxes and the no-inversion pass's own, kept by
        // each grid until the next tick.
        let mut written: Vec<(Entity, IVec3, IVec3)> = Vec::new();
        {
            let mut q = sim.world.query::<(Entity, &BoneStorage)>();
            for (e, bones) in q.iter(&sim.world) {
                written.extend(bones.written_last_tick().map(|(lo, hi)| (e, lo, hi)));
            }
        }
        let mut t = TickWire { events: events.len() as u64, ..Default::default() };
        let config = sim.world.resource::<SimulationConfiguration>();
        let new_config = (*config != self.config).then(|| config.clone());
        let max = config.bone_deformation.max_bone_offset_m;
        if let Some(c) = &new_config {
            self.config = c.clone();
        }
        self.last_events = None;
        if !events.is_empty() || new_config.is_some() {
            let msg = EventMessage {
                tick: tick.saturating_sub(1),
                events: events.to_vec(),
                config: new_config,
            };
            let bytes = encode_events(&msg);
            t.event_bytes = bytes.len() as u64;
            self.last_events = Some(bytes);
        }
        // Grid ids by entity.
        let ids: BTreeMap<Entity, u32> = {
            let mut q = sim.world.query::<(Entity, &GridId)>();
            q.iter(&sim.world).map(|(e, id)| (e, id.0)).collect()
        };
        let full = max.to_bits() != self.max_in_force.to_bits();
        self.max_in_force = max;
        let mut changed: BTreeMap<u32, Vec<IVec3>> = BTreeMap::new();
        let mut dirty: BTreeMap<u32, Vec<IVec3>> = BTreeMap::new();
        let mut sent: BTreeMap<u32, Vec<(IVec3, [i8; 3])>> = BTreeMap::new();
        let mut boxes = written;
        boxes.sort_by_key(|(e, lo, hi)| (*e, lo.to_array(), hi.to_array()));
        boxes.dedup();
        for (e, lo, hi) in &boxes {
            let (Some(&id), Some(bones)) = (ids.get(e), sim.world.get::<BoneStorage>(*e)) else {
                continue;
            };
            let g = self.grids.entry(id).or_default();
            let d = dirty.entry(id).or_default();
            visit_box(bones, g, *lo, *hi, max, full, &mut |b, moved, q| {
                d.push(b);
                if moved {
                    changed.entry(id).or_default().push(b);
                }
                if let Some(q) = q {
                    sent.entry(id).or_default().push((b, q));
                }
            });
        }
        if full {
            // Every value's meaning changed: requantise every bone clients have and send all.
            sent.clear();
            for (id, g) in &mut self.grids {
                let list = sent.entry(*id).or_default();
                for (&(cx, cy, cz), ch) in &mut g.chunks {
                    let base = IVec3::new(cx, cy, cz) * EDGE;
                    for l in 0..CHUNK {
                        let v = ch.exact[l].map(f32::from_bits);
                        let q = v.map(|c| quantise(c, max));
                        ch.q[l] = q;
                        if q != [0; 3] {
                            let li = l as i32;
                            list.push((
                                base + IVec3::new(
                                    li % EDGE,
                                    (li / EDGE) % EDGE,
                                    li / (EDGE * EDGE),
                                ),
                                q,
                            ));
                        }
                    }
                }
            }
        }
        t.full = full;
        for (_, list) in changed.iter_mut() {
            t.changed_bones += list.len() as u64;
            t.se1_changed_bytes += se1_bytes(&segment_simple(list));
        }
        for (_, list) in dirty.iter_mut() {
            list.sort_by_key(|b| (b.z, b.y, b.x));
            list.dedup();
            t.dirty_bones += list.len() as u64;
            let b = segment_simple(list);
            t.se1_boxes += b.len() as u64;
            t.se1_bytes += se1_bytes(&b);
        }
        self.last_bones = None;
        sent.retain(|_, l| !l.is_empty());
        if !sent.is_empty() || full {
            let grids = sent
                .into_iter()
                .map(|(grid, mut bones)| {
                    sort_bones(&mut bones);
                    GridBones { grid, bones }
                })
                .collect::<Vec<_>>();
            t.sent_bones = grids.iter().map(|g| g.bones.len() as u64).sum();
            let max_bone_offset_m = (full || !self.max_sent).then_some(max);
            self.max_sent = true;
            let msg = BoneMessage { tick, full, max_bone_offset_m, grids };
            let bytes = encode_bones(&msg);
            t.bone_bytes = bytes.len() as u64;
            t.bone_raw_bytes = encode_bones_raw(&msg).len() as u64;
            self.last_bones = Some(bytes);
        }
        self.last = t;
        self.totals.add(&t);
        self.totals.time += start.elapsed();
        t
    }
}

fn new_chunk() -> Box<MirrorChunk> {
    Box::new(MirrorChunk { exact: [[0; 3]; CHUNK], q: [[0; 3]; CHUNK] })
}

/// Visits the stored bones of `lo..=hi`: `f(bone, exact value changed, Some(new quantised
/// value) if that changed)`, updating the mirror. Under `full` no quantised value is reported
/// (the caller requantises everything).
fn visit_box(
    bones: &BoneStorage,
    g: &mut MirrorGrid,
    lo: IVec3,
    hi: IVec3,
    max: f32,
    full: bool,
    f: &mut impl FnMut(IVec3, bool, Option<[i8; 3]>),
) {
    let clo = lo.div_euclid(IVec3::splat(EDGE));
    let chi = hi.div_euclid(IVec3::splat(EDGE));
    for cz in clo.z..=chi.z {
        for cy in clo.y..=chi.y {
            for cx in clo.x..=chi.x {
                let c = IVec3::new(cx, cy, cz);
                let Some(planes) = bones.chunk_planes(c) else { continue };
                let base = c * EDGE;
                let a = (lo - base).max(IVec3::ZERO);
                let b = (hi - base).min(IVec3::splat(EDGE - 1));
                let mut ch = g.chunks.get_mut(&(cx, cy, cz));
                for z in a.z..=b.z {
                    for y in a.y..=b.y {
                        for x in a.x..=b.x {
                            let l = ((z * EDGE + y) * EDGE + x) as usize;
                            let v = [planes[0][l], planes[1][l], planes[2][l]];
                            let bits = v.map(f32::to_bits);
                            let old = ch.as_ref().map_or([0u32; 3], |c| c.exact[l]);
                            if bits == old {
                                f(base + IVec3::new(x, y, z), false, None);
                                continue;
                            }
                            if ch.is_none() {
                                g.chunks.insert((cx, cy, cz), new_chunk());
                                ch = g.chunks.get_mut(&(cx, cy, cz));
                            }
                            let Some(m) = ch.as_deref_mut() else { continue };
                            m.exact[l] = bits;
                            let q = v.map(|c| quantise(c, max));
                            let send = (!full && q != m.q[l]).then_some(q);
                            if send.is_some() {
                                m.q[l] = q;
                            }
                            f(base + IVec3::new(x, y, z), true, send);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::WireTotals;

    #[test]
    fn a_share_is_a_whole_percentage_and_a_dash_when_nothing_was_sent() {
        // 47 of 100 bytes: 47 %; 2 of 3: 66.7, shown 67 %; of nothing: no share.
        assert_eq!(WireTotals::share(47, 100), "47 %");
        assert_eq!(WireTotals::share(2, 3), "67 %");
        assert_eq!(WireTotals::share(0, 0), "—");
    }
}
