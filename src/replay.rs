//! Recorded sessions: the scenario a session started from, then per tick the inputs it got and
//! the state hash it reached. Running a replay feeds the same inputs and checks every hash.
//!
//! The format is line-oriented so it can be written as the session goes and survive being cut
//! off: version line, `scenario BYTES` and the scenario's RON, then per tick
//! `tick N HASH EVENTS` followed by one `event RON` line per input. A configuration changed
//! before tick N (a sandbox's tuning mid-run, a scenario's `Configure`) is a `config RON` line
//! (every section) just before that tick's header. A reader stops at the last whole tick and
//! says so.

use crate::scenario::{
    ConfigSections, LoadedScenario, ScenarioError, build_simulation, parse_scenario,
};
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::*;
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// First line of every replay.
pub const REPLAY_MAGIC: &str = "dentlab-replay 1";

/// Writes a replay as the session runs; flushed at least once a second, so a killed process
/// loses at most the last second.
pub struct ReplayWriter<W: Write> {
    out: BufWriter<W>,
    last_flush: Instant,
}

impl<W: Write> ReplayWriter<W> {
    /// Starts a replay of `scenario_text` (the scenario RON the session was built from).
    pub fn new(inner: W, scenario_text: &str) -> std::io::Result<Self> {
        let mut out = BufWriter::new(inner);
        writeln!(out, "{REPLAY_MAGIC}")?;
        writeln!(out, "scenario {}", scenario_text.len())?;
        out.write_all(scenario_text.as_bytes())?;
        writeln!(out)?;
        out.flush()?;
        Ok(Self { out, last_flush: Instant::now() })
    }

    /// Records that the configuration is `config` from the next tick on (call just before
    /// that tick's [`Self::tick`]).
    pub fn configure(&mut self, config: &SimulationConfiguration) -> std::io::Result<()> {
        let line =
            ron::to_string(&ConfigSections::all_of(config)).map_err(std::io::Error::other)?;
        writeln!(self.out, "config {line}")
    }

    /// Records one tick: the inputs given before it and the hash after it.
    pub fn tick(&mut self, tick: u64, hash: u64, events: &[SimEvent]) -> std::io::Result<()> {
        writeln!(self.out, "tick {tick} {hash:#018x} {}", events.len())?;
        for e in events {
            let line = ron::to_string(e).map_err(std::io::Error::other)?;
            writeln!(self.out, "event {line}")?;
        }
        if self.last_flush.elapsed() >= Duration::from_secs(1) {
            self.out.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    /// Flushes everything.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// One recorded tick.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTick {
    /// Tick number (1 = after the first tick).
    pub tick: u64,
    /// State hash after it.
    pub hash: u64,
    /// Inputs given before it.
    pub events: Vec<SimEvent>,
    /// The configuration in force from this tick on, when it changed just before it (the
    /// whole configuration, resolved).
    pub config: Option<SimulationConfiguration>,
}

/// A loaded replay.
#[derive(Debug)]
pub struct Replay {
    /// The scenario it starts from.
    pub scenario: LoadedScenario,
    /// The ticks recorded.
    pub ticks: Vec<RecordedTick>,
    /// Set when the file ended inside a tick: what was dropped.
    pub truncated: Option<String>,
}

/// Whether `path` starts like a replay.
pub fn is_replay(path: &Path) -> bool {
    std::fs::File::open(path)
        .ok()
        .and_then(|f| std::io::BufReader::new(f).lines().next())
        .and_then(Result::ok)
        .is_some_and(|l| l.trim_end() == REPLAY_MAGIC)
}

/// Reads a replay, up to its last whole tick.
pub fn load_replay(path: &Path) -> Result<Replay, ScenarioError> {
    let bad = |line: usize, message: String| ScenarioError::Syntax {
        path: path.to_path_buf(),
        line,
        column: 1,
        message,
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    let mut rest = text.as_str();
    // A line counts only with its newline: a file cut mid-line must not yield a shorter number.
    let take_line = |rest: &mut &str| -> Option<String> {
        let (line, tail) = rest.split_once('\n')?;
        *rest = tail;
        Some(line.to_string())
    };
    if take_line(&mut rest).as_deref() != Some(REPLAY_MAGIC) {
        return Err(bad(1, format!("not a replay: expected {REPLAY_MAGIC:?}")));
    }
    let header = take_line(&mut rest).unwrap_or_default();
    let len: usize = header
        .strip_prefix("scenario ")
        .and_then(|n| n.trim().parse().ok())
        .ok_or_else(|| bad(2, "expected `scenario BYTES`".into()))?;
    if rest.len() < len {
        return Err(bad(3, "the replay ends inside its scenario".into()));
    }
    let scenario_text = &rest[..len];
    // The scenario takes lines 3 ..= 2 + its line count; `line_no` is the last line read.
    let mut line_no = 2 + scenario_text.lines().count();
    rest = rest[len..].strip_prefix('\n').unwrap_or(&rest[len..]);
    let scenario =
        parse_scenario(&PathBuf::from(format!("{}#scenario", path.display())), scenario_text)?;
    let mut ticks = Vec::new();
    let mut truncated = None;
    // The configuration in force, and a change read for the next tick.
    let mut in_force = scenario.config.clone();
    let mut pending: Option<SimulationConfiguration> = None;
    'ticks: loop {
        let Some(line) = take_line(&mut rest) else {
            if !rest.is_empty() {
                truncated = Some(format!("line {}: incomplete last line {rest:?}", line_no + 1));
            } else if pending.is_some() {
                truncated = Some(format!("line {line_no}: a configuration change with no tick"));
            }
            break;
        };
        line_no += 1;
        if let Some(r) = line.strip_prefix("config ") {
            let mut c = in_force.clone();
            match crate::scenario::ron_options().from_str::<ConfigSections>(r) {
                Ok(sections) => sections.apply(&mut c),
                Err(e) => {
                    truncated = Some(format!(
                        "line {line_no}:{}: unreadable configuration: {}",
                        e.span.start.col + "config ".len(),
                        e.code
                    ));
                    break;
                }
            }
            if let Err(e) = c.validate().and_then(|()| c.keeps_block_kinds_of(&in_force)) {
                let first = e.0.first().map(|i| format!("{}: {}", i.path, i.message));
                truncated = Some(format!(
                    "line {line_no}: invalid configuration: {}",
                    first.unwrap_or_default()
                ));
                break;
            }
            in_force = c.clone();
            pending = Some(c);
            continue;
        }
        let parts: Vec<&str> = line.split_whitespace().collect();
        let parsed = match parts.as_slice() {
            ["tick", t, h, n] => t
                .parse::<u64>()
                .ok()
                .zip(crate::scenario::parse_hash(h))
                .zip(n.parse::<usize>().ok()),
            _ => None,
        };
        let Some(((tick, hash), n)) = parsed else {
            truncated = Some(format!("line {line_no}: incomplete tick header {line:?}"));
            break;
        };
        let mut events = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            let Some(ev_line) = take_line(&mut rest) else {
                truncated =
                    Some(format!("tick {tick}: {} of {n} events missing", n - events.len()));
                break 'ticks;
            };
            line_no += 1;
            let parsed = ev_line
                .strip_prefix("event ")
                .and_then(|r| crate::scenario::ron_options().from_str::<SimEvent>(r).ok());
            match parsed {
                Some(e) => events.push(e),
                None => {
                    truncated =
                        Some(format!("line {line_no}: tick {tick} has an unreadable event"));
                    break 'ticks;
                }
            }
        }
        ticks.push(RecordedTick { tick, hash, events, config: pending.take() });
    }
    Ok(Replay { scenario, ticks, truncated })
}

/// What replaying found.
#[derive(Clone, Debug, Default)]
pub struct ReplayCheck {
    /// Ticks replayed.
    pub ticks: u64,
    /// The first tick whose hash differed from the recording, with both hashes.
    pub first_divergence: Option<(u64, u64, u64)>,
}

/// Replays the recorded inputs and compares every tick's hash.
pub fn check_replay(replay: &Replay) -> Result<ReplayCheck, ScenarioError> {
    let mut built = build_simulation(&replay.scenario, None)?;
    let sim = &mut built.sim;
    let mut check = ReplayCheck::default();
    for t in &replay.ticks {
        if let Some(c) = &t.config {
            sim.world.insert_resource(c.clone());
        }
        for e in &t.events {
            sim.push_event(e.clone());
        }
        sim.step();
        check.ticks += 1;
        let got = sim.state_hash();
        if got != t.hash {
            check.first_divergence = Some((t.tick, t.hash, got));
            break;
        }
    }
    Ok(check)
}

/// Runs a scenario's own timeline and records it as a replay into `out`.
pub fn record_scenario(loaded: &LoadedScenario, out: impl Write) -> Result<u64, ScenarioError> {
    let io =
        |e: std::io::Error| ScenarioError::Io { path: loaded.path.clone(), message: e.to_string() };
    let mut built = build_simulation(loaded, None)?;
    let mut writer = ReplayWriter::new(out, &replay_scenario_text(loaded)).map_err(io)?;
    let mut next = 0;
    let mut next_config = 0;
    for t in 0..loaded.scenario.ticks {
        if let Some(c) = built.configure(t, &mut next_config) {
            writer.configure(&c).map_err(io)?;
        }
        let mut given = Vec::new();
        while next < built.timeline.len() && built.timeline[next].0 == t {
            given.push(built.timeline[next].1.clone());
            next += 1;
        }
        for e in &given {
            built.sim.push_event(e.clone());
        }
        built.sim.step();
        writer.tick(t + 1, built.sim.state_hash(), &given).map_err(io)?;
    }
    writer.finish().map_err(io)?;
    Ok(loaded.scenario.ticks)
}

/// The scenario a replay starts from: the loaded one with its configuration resolved inline
/// (no file to find later) and its timeline and expectations emptied (the replay carries its
/// inputs itself, tick by tick).
pub fn replay_scenario_text(loaded: &LoadedScenario) -> String {
    let mut s = loaded.scenario.clone();
    s.events.clear();
    s.expect.clear();
    s.config_file = None;
    s.config = Some(crate::scenario::ConfigSections::all_of(&loaded.config));
    ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default()).expect("scenarios serialise")
}
