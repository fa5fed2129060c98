//! Seekable replays: any recorded tick of a replay (or of the sandbox's journal, the same
//! format) reached from the nearest keyframe before it instead of from tick 0.
//!
//! Opening a replay ([`Seeker::open`]) runs it once from the start, checking every recorded
//! hash as `dentlab run REPLAY` does, and keeps a keyframe (the whole state, encoded by a
//! [`StateCodec`]) every [`SeekOptions::every`] ticks. [`Seeker::seek`] then restores the
//! nearest keyframe at or before the tick asked for — or, when that is closer, goes on from
//! the tick the seeker stands at — simulates the rest of the way with the recorded inputs and
//! checks the tick's hash against the recorded one. A keyframe is never trusted: a restored
//! one that is not at its tick, or whose state hash is not the one recorded at its tick, is
//! dropped and an earlier one (in the end tick 0, the scenario itself) is used.
//!
//! Work per seek is bounded by the keyframe spacing: at most `every` ticks are simulated
//! (plus one restore), whatever the tick; opening is bounded by the replay's ticks.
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
}

/// How a replay is opened for seeking.
pub struct SeekOptions {
    /// Ticks between keyframes (at least 1; raised so that at most [`MAX_KEYFRAMES`] are
    /// kept).
    pub every: u64,
    /// The codec keyframes are stored with; `None`: no keyframes.
    pub codec: Option<Box<dyn StateCodec>>,
    /// The most bytes the keyframes may take in all, spread over the replay: a keyframe
    /// captured at tick `t` of `n` is kept only if the keyframes up to it take at most
    /// `budget · t / n` (so a replay whose states are large for its length gets them further
    /// apart). `None`: no bound. The command line gives a quarter of the replay's bytes
    /// ([`KEYFRAME_SHARE`]).
    pub budget: Option<u64>,
}

/// The share of a replay's bytes its keyframes may take: one part in this many (4: 25 %).
pub const KEYFRAME_SHARE: u64 = 4;

impl Default for SeekOptions {
    fn default() -> Self {
        Self { every: DEFAULT_KEYFRAME_EVERY, codec: None, budget: None }
    }
}

impl SeekOptions {
    /// The options `dentlab run REPLAY --to-tick` opens a replay of `replay_bytes` bytes with:
    /// snapshots every [`DEFAULT_KEYFRAME_EVERY`] ticks, at most a [`KEYFRAME_SHARE`]th of
    /// the replay's bytes in all.
    pub fn for_replay(replay_bytes: u64) -> Self {
        Self {
            every: DEFAULT_KEYFRAME_EVERY,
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
    /// Ticks run and checked.
    pub checked: u64,
    /// The first tick whose hash differed from the recording: (tick, recorded, got). Ticks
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
        let mut s = Self {
            scenario,
            ticks,
            version,
            codec: opts.codec,
            keyframes: Vec::new(),
            last: 0,
            sim,
            at: 0,
        };
        let mut report = OpenReport { every, ..OpenReport::default() };
        for i in 0..s.ticks.len() {
            s.step_one(i);
            report.checked += 1;
            let want = s.ticks[i].hash;
            let got = s.sim.state_hash_v(s.version);
            if got != want {
                report.first_divergence = Some((s.at, want, got));
                break;
            }
            s.last = s.at;
            if s.at.is_multiple_of(every)
                && let Some(codec) = &s.codec
                && let Ok(bytes) = codec.capture(&mut s.sim)
            {
                let total = report.keyframe_bytes.saturating_add(bytes.len() as u64);
                // By tick t of n, at most budget · t / n (in u128: no overflow).
                let allowed = opts.budget.map(|b| u128::from(b) * u128::from(s.at) / u128::from(n));
                if allowed.is_none_or(|a| u128::from(total) <= a) {
                    report.keyframe_bytes = total;
                    s.keyframes.push(Keyframe { tick: s.at, bytes });
                } else {
                    report.skipped += 1;
                }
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
        let last = ticks.len() as u64;
        keyframes.retain(|k| (1..=last).contains(&k.tick));
        keyframes.sort_by_key(|k| k.tick);
        keyframes.dedup_by_key(|k| k.tick);
        Ok(Self { scenario, ticks, version, codec, keyframes, last, sim, at: 0 })
    }

    /// The simulation as it stands, the seeker given up.
    pub fn into_simulation(self) -> Simulation {
        self.sim
    }

    /// Runs recorded tick `i` (0-based: tick `i + 1`) from the tick before it.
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
        if tick > self.last {
            return Err(SeekError::OutOfRange { asked: tick, first: 0, last: self.last });
        }
        let mut from = self.at;
        if tick < self.at || self.nearest_keyframe(tick).is_some_and(|k| k > self.at) {
            // Going forward, the seeker's own tick is as good as any keyframe before it.
            from = self.restore_nearest(tick, (self.at <= tick).then_some(self.at))?;
        }
        let simulated = tick - self.at;
        while self.at < tick {
            self.step_one(self.at as usize);
        }
        let hash = self.sim.state_hash_v(self.version);
        let recorded = (tick > 0).then(|| self.ticks[tick as usize - 1].hash);
        Ok(SeekReport { tick, hash, recorded, from, simulated })
    }

    /// The tick of the last keyframe at or before `tick`.
    fn nearest_keyframe(&self, tick: u64) -> Option<u64> {
        let i = self.keyframes.partition_point(|k| k.tick <= tick);
        i.checked_sub(1).map(|i| self.keyframes[i].tick)
    }

    /// Restores the last good keyframe at or before `tick` and after `floor` (dropping any
    /// that do not restore to their tick and its recorded hash); failing that, stays at
    /// `floor` (the tick the seeker stands at) when given, or goes back to tick 0. Returns the
    /// tick it stands at.
    fn restore_nearest(&mut self, tick: u64, floor: Option<u64>) -> Result<u64, SeekError> {
        while let Some(i) = self.keyframes.partition_point(|k| k.tick <= tick).checked_sub(1) {
            let k = &self.keyframes[i];
            if let Some(at) = floor.filter(|at| *at >= k.tick) {
                return Ok(at);
            }
            if let Some(codec) = &self.codec
                && let Ok(mut sim) = codec.restore(&k.bytes)
                && sim.tick() == k.tick
                && sim.state_hash_v(self.version) == self.ticks[k.tick as usize - 1].hash
            {
                self.sim = sim;
                self.at = k.tick;
                return Ok(k.tick);
            }
            self.keyframes.remove(i);
        }
        if let Some(at) = floor {
            return Ok(at);
        }
        self.sim = build_simulation(&self.scenario, None)?.sim;
        self.at = 0;
        Ok(0)
    }
}

/// Keyframes as snapshots (`crate::snapshot`, docs/snapshots.md): captured whole, encoded as
/// a snapshot file's bytes.
pub struct SnapshotCodec;

impl StateCodec for SnapshotCodec {
    fn version(&self) -> u32 {
        crate::snapshot::SNAPSHOT.writes
    }
    fn capture(&self, sim: &mut Simulation) -> Result<Vec<u8>, String> {
        Ok(crate::snapshot::encode(&crate::snapshot::Snapshot::capture(sim)))
    }
    fn restore(&self, bytes: &[u8]) -> Result<Simulation, String> {
        let snapshot = crate::snapshot::decode(bytes).map_err(|e| e.to_string())?;
        snapshot.restore().map_err(|e| e.to_string())
    }
}

/// The codec `dentlab run REPLAY --to-tick` and the sandbox keep keyframes with.
pub fn default_codec() -> Option<Box<dyn StateCodec>> {
    Some(Box::new(SnapshotCodec))
}
