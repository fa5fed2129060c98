//! Seekable replays: any recorded tick of a replay (or of the sandbox's journal, the same
//! format) reached from the nearest keyframe before it instead of from tick 0.
//!
//! Opening a replay ([`Seeker::open`]) runs it once from the start and takes a keyframe every
//! [`SeekOptions::every`] ticks, checking the recorded hash there and at the last tick; where
//! one differs, the first tick that differs is found tick by tick from the keyframe before it.
//! With the snapshot codec the first keyframe is a whole snapshot and the next ones are deltas
//! ([`crate::snapshot::encode_delta`]), each the change from the keyframe kept before it, with
//! a whole one again after [`MAX_DELTA_CHAIN`] deltas; a keyframe is kept while all kept stay
//! within [`SeekOptions::budget`]. [`Seeker::seek`] then restores the nearest keyframe at or
//! before the tick asked for (its whole snapshot and the deltas up to it) — or, when that is
//! closer, goes on from the tick the seeker stands at — simulates the rest of the way with the
//! recorded inputs and checks the tick's hash against the recorded one. A keyframe is never
//! trusted: a restored one that is not at its tick, or whose state hash is not the one recorded
//! at its tick, is dropped (with the deltas after it) and an earlier one (in the end tick 0,
//! the scenario itself) is used.
//!
//! Work per seek is bounded by the keyframe spacing: at most `every` ticks are simulated
//! after one whole snapshot and at most [`MAX_DELTA_CHAIN`] deltas are restored, whatever the
//! tick (a skipped keyframe widens a span); opening is bounded by the replay's ticks.
//! Without a codec ([`SeekOptions::codec`] `None`) there are no keyframes and a seek
//! backwards simulates from tick 0.

pub mod cache;

use crate::formats::check_hash_version;
use crate::replay::{RecordedTick, Replay};
use crate::scenario::{LoadedScenario, ScenarioError, build_simulation};
use dentlab_components::config::FieldIssue;
use dentlab_components::hash::StateHashVersion;
use dentlab_systems::prelude::*;
use std::time::{Duration, Instant};

/// The keyframe spacing used unless told otherwise (docs/keyframes.md says why).
pub const DEFAULT_KEYFRAME_EVERY: u64 = 1_000;

/// The most keyframes one open replay keeps (a bound on memory whatever the spacing asked
/// for: a longer replay gets them further apart).
pub const MAX_KEYFRAMES: u64 = 4_096;

/// Turns a whole simulation state into bytes and back (the snapshot format).
pub trait StateCodec {
    /// The version of the encoding (a keyframe cache of another version is stale).
    fn version(&self) -> u32;
    /// The whole state of `sim`, encoded.
    ///
    /// # Errors
    /// Why it cannot be encoded.
    fn capture(&self, sim: &mut Simulation) -> Result<Vec<u8>, String>;
    /// The simulation `bytes` hold (what [`Self::capture`] gave).
    ///
    /// # Errors
    /// Why they do not hold one.
    fn restore(&self, bytes: &[u8]) -> Result<Simulation, String>;
    /// The snapshot codec, when this is it: its keyframes after the first may be deltas
    /// ([`crate::snapshot::encode_delta`]), each the change from the keyframe before it.
    /// Other codecs keep every keyframe whole.
    fn snapshots(&self) -> Option<&SnapshotCodec> {
        None
    }
}

/// Keyframes in a row that may be deltas before a whole one is kept again: a seek applies at
/// most this many deltas (each holds only what changed, so applying them costs about what
/// their bytes do).
pub const MAX_DELTA_CHAIN: usize = 255;

/// How a replay is opened for seeking.
pub struct SeekOptions {
    /// Ticks between keyframes (at least 1; raised so that at most [`MAX_KEYFRAMES`] are
    /// kept).
    pub every: u64,
    /// The codec keyframes are stored with; `None`: no keyframes.
    pub codec: Option<Box<dyn StateCodec>>,
    /// The most bytes the keyframes may take in all: a keyframe captured is kept only while
    /// the keyframes kept, it included, stay within it (a delta that does not fit is not
    /// kept, and the next one is taken from the last kept). `None`: no bound. The command
    /// line gives a quarter of the replay's bytes ([`KEYFRAME_SHARE`]).
    pub budget: Option<u64>,
}

/// The share of a replay's bytes its keyframes may take: one part in this many (4: 25 %).
pub const KEYFRAME_SHARE: u64 = 4;

/// The spans a long replay's keyframes cut it into: the command line takes a keyframe every
/// [`DEFAULT_KEYFRAME_EVERY`] ticks, or every `ticks / KEYFRAME_SPANS` when that is more, so
/// that a seek simulates at most a 32nd of the replay while few enough keyframes are taken for
/// the budget to hold them (docs/keyframes.md has the measurement).
pub const KEYFRAME_SPANS: u64 = 32;

impl Default for SeekOptions {
    fn default() -> Self {
        Self { every: DEFAULT_KEYFRAME_EVERY, codec: None, budget: None }
    }
}

impl SeekOptions {
    /// The options `dentlab run REPLAY --to-tick` opens a replay of `replay_bytes` bytes and
    /// `ticks` ticks with: snapshots every [`DEFAULT_KEYFRAME_EVERY`] ticks or every
    /// `ticks / KEYFRAME_SPANS` when that is more, at most a [`KEYFRAME_SHARE`]th of the
    /// replay's bytes in all.
    pub fn for_replay(replay_bytes: u64, ticks: u64) -> Self {
        Self {
            every: DEFAULT_KEYFRAME_EVERY.max(ticks.div_ceil(KEYFRAME_SPANS)),
            codec: default_codec(),
            budget: Some(replay_bytes / KEYFRAME_SHARE),
        }
    }
}

/// One keyframe: the state after `tick`, encoded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keyframe {
    /// The tick it is the state after.
    pub tick: u64,
    /// The encoded state.
    pub bytes: Vec<u8>,
}

/// What opening a replay found and cost.
#[derive(Clone, Debug, Default)]
pub struct OpenReport {
    /// Recorded hashes checked: every keyframe's tick and the last one (and, where they differ
    /// from the recording, every tick from the keyframe before the difference up to it).
    pub checked: u64,
    /// Ticks run.
    pub ran: u64,
    /// Keyframes kept whole (the others are deltas).
    pub whole: usize,
    /// The first tick whose hash differs from the recording: (tick, recorded, got). Ticks
    /// from there on cannot be reached.
    pub first_divergence: Option<(u64, u64, u64)>,
    /// Keyframes kept.
    pub keyframes: usize,
    /// Keyframes captured but not kept (over the budget).
    pub skipped: usize,
    /// Their bytes in all.
    pub keyframe_bytes: u64,
    /// The spacing used.
    pub every: u64,
    /// Wall time of the whole open.
    pub time: Duration,
    /// Whether the keyframes came from a cache (then no tick was run or checked on opening:
    /// each keyframe is checked when a seek starts from it, and each tick reached).
    pub from_cache: bool,
    /// Why a cache was not used or not written, when one was looked for.
    pub cache_note: Option<String>,
}

/// Why a seek failed.
#[derive(Debug, thiserror::Error)]
pub enum SeekError {
    /// A tick the replay does not hold (or one at or after its first divergence).
    #[error("tick {asked} is not in this replay: expected a tick in {first}..={last}")]
    OutOfRange {
        /// The tick asked for.
        asked: u64,
        /// The first tick that can be asked for.
        first: u64,
        /// The last tick that can be asked for.
        last: u64,
    },
    /// The scenario could not be built again.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// Where a seek landed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeekReport {
    /// The tick reached.
    pub tick: u64,
    /// Its state hash, computed.
    pub hash: u64,
    /// The hash recorded for it (`None` for tick 0, which has none).
    pub recorded: Option<u64>,
    /// The tick simulation went on from (a keyframe's, the one the seeker stood at, or 0).
    pub from: u64,
    /// Ticks simulated to get there.
    pub simulated: u64,
}

impl SeekReport {
    /// Whether the hash reached is the recorded one (tick 0: always).
    pub fn matches(&self) -> bool {
        self.recorded.is_none_or(|r| r == self.hash)
    }
}

/// An open replay that can stand at any of its ticks.
pub struct Seeker {
    scenario: LoadedScenario,
    ticks: Vec<RecordedTick>,
    version: StateHashVersion,
    codec: Option<Box<dyn StateCodec>>,
    keyframes: Vec<Keyframe>,
    /// The last tick that can be reached (the replay's last, or the one before its first
    /// divergence).
    last: u64,
    /// The tick the scenario starts at (0, or a `start_from` snapshot's tick): recorded tick
    /// `base + 1 + i` is `ticks[i]`.
    base: u64,
    sim: Simulation,
    at: u64,
}

impl Seeker {
    /// Opens `replay`: runs it from the start checking every recorded hash and keeps a
    /// keyframe every `opts.every` ticks; stands at its last reachable tick afterwards.
    ///
    /// # Errors
    /// The replay's hash version is not one this build computes, or its scenario cannot be
    /// built.
    pub fn open(replay: Replay, opts: SeekOptions) -> Result<(Self, OpenReport), ScenarioError> {
        Self::open_with(replay.scenario, replay.ticks, replay.hash_version, opts)
    }

    /// [`Self::open`] over a scenario and its recorded ticks (a sandbox session's journal).
    ///
    /// # Errors
    /// As [`Self::open`].
    pub fn open_with(
        scenario: LoadedScenario,
        ticks: Vec<RecordedTick>,
        hash_version: u32,
        opts: SeekOptions,
    ) -> Result<(Self, OpenReport), ScenarioError> {
        let started = Instant::now();
        let version =
            check_hash_version(hash_version).map_err(|message| ScenarioError::Invalid {
                path: scenario.path.clone(),
                issues: vec![FieldIssue { path: "hash-version".into(), message }],
            })?;
        let n = ticks.len() as u64;
        let every = opts.every.max(1).max(n.div_ceil(MAX_KEYFRAMES));
        let sim = build_simulation(&scenario, None)?.sim;
        let base = sim.tick();
        let mut s = Self {
            scenario,
            ticks,
            version,
            codec: opts.codec,
            keyframes: Vec::new(),
            last: base,
            base,
            sim,
            at: base,
        };
        let mut report = OpenReport { every, ..OpenReport::default() };
        // The state of the last keyframe kept and the deltas since its whole one.
        let mut previous: Option<crate::snapshot::Snapshot> = None;
        let mut chain = 0usize;
        let budget = opts.budget;
        for i in 0..s.ticks.len() {
            s.step_one(i);
            report.ran += 1;
            let capture = s.at.is_multiple_of(every);
            // Hashes are checked where a keyframe may be taken, and at the end: a difference
            // between two checks is then found tick by tick (`locate_divergence`).
            if !capture && i + 1 != s.ticks.len() {
                continue;
            }
            report.checked += 1;
            let want = s.ticks[i].hash;
            let got = s.sim.state_hash_v(s.version);
            if got != want {
                let (d, checked) = s.locate_divergence(s.last, (s.at, want, got))?;
                report.checked += checked;
                report.first_divergence = Some(d);
                s.last = d.0 - 1;
                break;
            }
            s.last = s.at;
            if !capture {
                continue;
            }
            let Some(codec) = &s.codec else { continue };
            let captured = match codec.snapshots() {
                Some(_) => {
                    let state = crate::snapshot::Snapshot::capture(&mut s.sim);
                    let whole = chain >= MAX_DELTA_CHAIN || previous.is_none();
                    let bytes = match &previous {
                        Some(p) if !whole => crate::snapshot::encode_delta(p, &state),
                        _ => crate::snapshot::encode(&state),
                    };
                    Some((bytes, Some((state, whole))))
                }
                None => codec.capture(&mut s.sim).ok().map(|b| (b, None)),
            };
            let Some((bytes, state)) = captured else { continue };
            let total = report.keyframe_bytes.saturating_add(bytes.len() as u64);
            if budget.is_none_or(|b| total <= b) {
                report.keyframe_bytes = total;
                s.keyframes.push(Keyframe { tick: s.at, bytes });
                if let Some((state, whole)) = state {
                    chain = if whole { 0 } else { chain + 1 };
                    report.whole += usize::from(whole);
                    previous = Some(state);
                } else {
                    report.whole += 1;
                }
            } else {
                report.skipped += 1;
            }
        }
        if s.at != s.last {
            // Stand on the last tick that matched.
            let _ = s.seek(s.last);
        }
        report.keyframes = s.keyframes.len();
        report.time = started.elapsed();
        Ok((s, report))
    }

    /// [`Self::open`], keeping the keyframes in the cache file `path` (for the command line,
    /// [`cache::cache_path`] of the replay's bytes) for the replay file's bytes
    /// `replay_bytes`: a cache of these bytes and this codec is used as it is (no tick run on
    /// opening; the seeker stands at tick 0); a missing, stale or corrupt one is rebuilt by a
    /// full open and written again (atomically). Without a codec, this is [`Self::open`].
    ///
    /// # Errors
    /// As [`Self::open`].
    pub fn open_cached(
        replay: Replay,
        replay_bytes: &[u8],
        opts: SeekOptions,
        path: &std::path::Path,
    ) -> Result<(Self, OpenReport), ScenarioError> {
        let Some(codec_version) = opts.codec.as_ref().map(|c| c.version()) else {
            return Self::open(replay, opts);
        };
        let started = Instant::now();
        let (len, xxh3) = cache::replay_key(replay_bytes);
        let note = match cache::load(path, replay_bytes, codec_version) {
            Ok(c) => {
                let mut s = Self::from_keyframes(
                    replay.scenario,
                    replay.ticks,
                    replay.hash_version,
                    opts.codec,
                    c.keyframes,
                )?;
                let report = OpenReport {
                    keyframes: s.keyframes.len(),
                    keyframe_bytes: s.keyframes.iter().map(|k| k.bytes.len() as u64).sum(),
                    whole: s
                        .keyframes
                        .iter()
                        .filter(|k| !crate::snapshot::is_delta(&k.bytes))
                        .count(),
                    every: c.every,
                    from_cache: true,
                    time: started.elapsed(),
                    ..OpenReport::default()
                };
                s.keyframes.shrink_to_fit();
                return Ok((s, report));
            }
            // No cache yet.
            Err(_) if std::fs::metadata(path).is_err() => None,
            Err(e) => Some(format!("{e}; rebuilt")),
        };
        let (s, mut r) = Self::open(replay, opts)?;
        let cache = cache::KeyframeCache {
            replay_xxh3: xxh3,
            replay_len: len,
            codec: codec_version,
            every: r.every,
            keyframes: s.keyframes.clone(),
        };
        let stored = if r.first_divergence.is_some() {
            // A replay that does not reproduce gets no cache: the next open checks it again.
            None
        } else {
            cache::store(path, &cache).err().map(|e| format!("keyframe cache not written: {e}"))
        };
        r.cache_note = match (note, stored) {
            (Some(a), Some(b)) => Some(format!("{a}; {b}")),
            (a, b) => a.or(b),
        };
        r.time = started.elapsed();
        Ok((s, r))
    }

    /// A seeker over `ticks` with `keyframes` already made (a cache's, or a sandbox
    /// session's own), standing at tick 0; nothing is run. Keyframes past the last tick are
    /// dropped, the others are checked when a seek starts from them.
    ///
    /// # Errors
    /// As [`Self::open`].
    pub fn from_keyframes(
        scenario: LoadedScenario,
        ticks: Vec<RecordedTick>,
        hash_version: u32,
        codec: Option<Box<dyn StateCodec>>,
        mut keyframes: Vec<Keyframe>,
    ) -> Result<Self, ScenarioError> {
        let version =
            check_hash_version(hash_version).map_err(|message| ScenarioError::Invalid {
                path: scenario.path.clone(),
                issues: vec![FieldIssue { path: "hash-version".into(), message }],
            })?;
        let sim = build_simulation(&scenario, None)?.sim;
        let base = sim.tick();
        let last = base.saturating_add(ticks.len() as u64);
        keyframes.retain(|k| (base + 1..=last).contains(&k.tick));
        keyframes.sort_by_key(|k| k.tick);
        keyframes.dedup_by_key(|k| k.tick);
        Ok(Self { scenario, ticks, version, codec, keyframes, last, base, sim, at: base })
    }

    /// The simulation as it stands, the seeker given up.
    pub fn into_simulation(self) -> Simulation {
        self.sim
    }

    /// Runs recorded tick `i` (0-based: tick `base + i + 1`) from the tick before it.
    fn step_one(&mut self, i: usize) {
        let t = &self.ticks[i];
        if let Some(c) = &t.config {
            self.sim.world.insert_resource(c.clone());
        }
        for e in &t.events {
            self.sim.push_event(e.clone());
        }
        self.sim.step();
        self.at = t.tick;
    }

    /// The tick the seeker stands at.
    pub fn tick(&self) -> u64 {
        self.at
    }

    /// The last tick that can be reached.
    pub fn last_tick(&self) -> u64 {
        self.last
    }

    /// The first tick that can be reached: the scenario's start (0, or the tick of the
    /// snapshot it starts from).
    pub fn first_tick(&self) -> u64 {
        self.base
    }

    /// The recorded hash of `tick` (none for the start).
    fn recorded_hash(&self, tick: u64) -> Option<u64> {
        let i = tick.checked_sub(self.base)?.checked_sub(1)?;
        self.ticks.get(usize::try_from(i).ok()?).map(|t| t.hash)
    }

    /// The simulation as it stands (at [`Self::tick`]).
    pub fn simulation(&mut self) -> &mut Simulation {
        &mut self.sim
    }

    /// The scenario the replay starts from.
    pub fn scenario(&self) -> &LoadedScenario {
        &self.scenario
    }

    /// The keyframes kept, by tick.
    pub fn keyframes(&self) -> &[Keyframe] {
        &self.keyframes
    }

    /// Stands at `tick` (0: the scenario before any tick): from the nearest keyframe at or
    /// before it, or from where the seeker stands when that is nearer and not past it; checks
    /// the hash reached against the recorded one (see [`SeekReport::matches`]).
    ///
    /// # Errors
    /// A tick past [`Self::last_tick`] (nothing moves), or the scenario cannot be rebuilt.
    pub fn seek(&mut self, tick: u64) -> Result<SeekReport, SeekError> {
        if tick > self.last || tick < self.base {
            return Err(SeekError::OutOfRange { asked: tick, first: self.base, last: self.last });
        }
        let mut from = self.at;
        if tick < self.at || self.nearest_keyframe(tick).is_some_and(|k| k > self.at) {
            // Going forward, the seeker's own tick is as good as any keyframe before it.
            from = self.restore_nearest(tick, (self.at <= tick).then_some(self.at))?;
        }
        let simulated = tick - self.at;
        while self.at < tick {
            self.step_one((self.at - self.base) as usize);
        }
        let hash = self.sim.state_hash_v(self.version);
        let recorded = self.recorded_hash(tick);
        Ok(SeekReport { tick, hash, recorded, from, simulated })
    }

    /// The tick of the last keyframe at or before `tick`.
    fn nearest_keyframe(&self, tick: u64) -> Option<u64> {
        let i = self.keyframes.partition_point(|k| k.tick <= tick);
        i.checked_sub(1).map(|i| self.keyframes[i].tick)
    }

    /// Restores the last good keyframe at or before `tick` and after `floor` (dropping any
    /// that do not restore to their tick and its recorded hash, with the deltas that follow
    /// from them); failing that, stays at `floor` (the tick the seeker stands at) when given,
    /// or goes back to tick 0. Returns the tick it stands at.
    fn restore_nearest(&mut self, tick: u64, floor: Option<u64>) -> Result<u64, SeekError> {
        while let Some(i) = self.keyframes.partition_point(|k| k.tick <= tick).checked_sub(1) {
            let k = &self.keyframes[i];
            if let Some(at) = floor.filter(|at| *at >= k.tick) {
                return Ok(at);
            }
            let failed = match self.restore_keyframe(i) {
                Ok(sim) => {
                    self.sim = sim;
                    self.at = self.keyframes[i].tick;
                    return Ok(self.at);
                }
                Err(failed) => failed,
            };
            // Keyframe `failed` and the deltas after it, which it leads to.
            let end = failed
                + 1
                + self.keyframes[failed + 1..]
                    .iter()
                    .take_while(|k| crate::snapshot::is_delta(&k.bytes))
                    .count();
            self.keyframes.drain(failed..end);
        }
        if let Some(at) = floor {
            return Ok(at);
        }
        self.sim = build_simulation(&self.scenario, None)?.sim;
        self.at = self.base;
        Ok(self.base)
    }

    /// The simulation keyframe `i` holds, checked against its tick's recorded hash: a whole
    /// keyframe restored, or a delta's whole keyframe before it with the deltas up to it
    /// applied. `Err`: the keyframe that could not be used (`i`, or the one its chain broke
    /// at).
    fn restore_keyframe(&self, i: usize) -> Result<Simulation, usize> {
        let codec = self.codec.as_ref().ok_or(i)?;
        let k = &self.keyframes[i];
        let sim = if codec.snapshots().is_some() {
            let is_delta = |j: usize| crate::snapshot::is_delta(&self.keyframes[j].bytes);
            let first = (0..=i).rev().find(|&j| !is_delta(j)).ok_or(0usize)?;
            let mut state =
                crate::snapshot::decode(&self.keyframes[first].bytes).map_err(|_| first)?;
            for j in first + 1..=i {
                crate::snapshot::apply_delta(&mut state, &self.keyframes[j].bytes)
                    .map_err(|_| j)?;
            }
            state.restore().map_err(|_| i)?
        } else {
            codec.restore(&k.bytes).map_err(|_| i)?
        };
        let mut sim = sim;
        let recorded = self.recorded_hash(k.tick);
        if sim.tick() == k.tick && Some(sim.state_hash_v(self.version)) == recorded {
            Ok(sim)
        } else {
            Err(i)
        }
    }

    /// The first tick whose hash differs from the recording, when every hash checked up to
    /// tick `good` matched and `bad` (tick, recorded, computed) did not: found from the last
    /// keyframe at or before `good` (or tick 0), tick by tick. Returns it with the hashes
    /// checked to find it; the seeker stands on the tick before it.
    ///
    /// # Errors
    /// The scenario cannot be built again.
    fn locate_divergence(
        &mut self,
        good: u64,
        bad: (u64, u64, u64),
    ) -> Result<((u64, u64, u64), u64), ScenarioError> {
        match self.restore_nearest(good, None) {
            Ok(_) => {}
            Err(SeekError::Scenario(e)) => return Err(e),
            Err(SeekError::OutOfRange { .. }) => unreachable!("restoring asks for no range"),
        }
        let mut checked = 0;
        while self.at < bad.0 {
            let i = (self.at - self.base) as usize;
            self.step_one(i);
            checked += 1;
            let (want, got) = (self.ticks[i].hash, self.sim.state_hash_v(self.version));
            if got != want {
                return Ok(((self.at, want, got), checked));
            }
        }
        Ok((bad, checked))
    }
}

/// Keyframes as snapshots (`crate::snapshot`, docs/snapshots.md): a snapshot file's bytes, or
/// (when a seeker opens a replay) a delta from the keyframe before (`dentlab-snapshot-delta 1`).
pub struct SnapshotCodec;

impl StateCodec for SnapshotCodec {
    /// The snapshot format's version times 1,000, plus the delta format's (1): a cache made
    /// before deltas (version 1) is stale.
    fn version(&self) -> u32 {
        crate::snapshot::SNAPSHOT.writes * 1_000 + 1
    }
    fn capture(&self, sim: &mut Simulation) -> Result<Vec<u8>, String> {
        Ok(crate::snapshot::encode(&crate::snapshot::Snapshot::capture(sim)))
    }
    fn restore(&self, bytes: &[u8]) -> Result<Simulation, String> {
        let snapshot = crate::snapshot::decode(bytes).map_err(|e| e.to_string())?;
        snapshot.restore().map_err(|e| e.to_string())
    }
    fn snapshots(&self) -> Option<&SnapshotCodec> {
        Some(self)
    }
}

/// The codec `dentlab run REPLAY --to-tick` and the sandbox keep keyframes with.
pub fn default_codec() -> Option<Box<dyn StateCodec>> {
    Some(Box::new(SnapshotCodec))
}
