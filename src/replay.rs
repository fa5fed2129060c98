//! Recorded sessions: the scenario a session started from, then per tick the inputs it got and
//! the state hash it reached. Running a replay feeds the same inputs and checks every hash.
//!
//! The format (`docs/formats.md`, `docs/scenarios.md`) is line-oriented so it can be written
//! as the session goes: `dentlab-replay 2`, `hash-version 2`, `scenario BYTES` and the
//! scenario's RON, then per tick `tick N HASH EVENTS` followed by one `event RON` line per
//! input, and at the end `end TICKS`. A configuration changed before tick N (a sandbox's tuning
//! mid-run, a scenario's `Configure`) is a `config RON` line (every section) just before that
//! tick's header.
//!
//! A reader takes a line only with its newline. A file without its end marker was cut off
//! (a killed process): it loads up to its last whole tick and says so ([`Ending::CutOff`]).
//! Anything else out of place — a line that does not parse, a tick number that does not follow
//! the one before, a header of an unknown version — is an error naming its line and column.
//! Version-1 files (no `hash-version`, no end marker) still load, with a warning that they
//! cannot prove they are whole.

use crate::formats::{REPLAY, STATE_HASH_VERSION, check_hash_version};
use crate::output::{AtomicFile, OutputError};
use crate::runner::RunOptions;
use crate::scenario::{
    ConfigSections, LoadedScenario, Scenario, ScenarioError, build_simulation, parse_scenario,
};
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::constraints::AppliedBoneLimits;
use dentlab_systems::prelude::*;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// The first line of every replay written now (`dentlab-replay 2`).
pub const REPLAY_MAGIC: &str = "dentlab-replay 2";

/// The first lines of a replay of `scenario_text`: version, state-hash version, the scenario.
pub fn header_text(scenario_text: &str) -> String {
    format!(
        "{REPLAY_MAGIC}\nhash-version {STATE_HASH_VERSION}\nscenario {}\n{scenario_text}\n",
        scenario_text.len()
    )
}

/// The `config RON` line saying the configuration is `config` from the next tick on.
pub fn config_text(config: &SimulationConfiguration) -> std::io::Result<String> {
    let line = ron::to_string(&ConfigSections::all_of(config)).map_err(std::io::Error::other)?;
    Ok(format!("config {line}\n"))
}

/// The lines of one tick: its header and one line per input.
pub fn tick_text(tick: u64, hash: u64, events: &[SimEvent]) -> std::io::Result<String> {
    let mut s = format!("tick {tick} {hash:#018x} {}\n", events.len());
    for e in events {
        s.push_str("event ");
        s.push_str(&ron::to_string(e).map_err(std::io::Error::other)?);
        s.push('\n');
    }
    Ok(s)
}

/// The end marker of a replay of `ticks` ticks.
pub fn end_text(ticks: u64) -> String {
    format!("end {ticks}\n")
}

/// Writes a replay into `W` (for a file, an [`AtomicFile`]: see [`record_to_file`]).
pub struct ReplayWriter<W: Write> {
    out: BufWriter<W>,
    last_tick: u64,
}

impl<W: Write> ReplayWriter<W> {
    /// Starts a replay of `scenario_text` (the scenario RON the session was built from).
    pub fn new(inner: W, scenario_text: &str) -> std::io::Result<Self> {
        let mut out = BufWriter::new(inner);
        out.write_all(header_text(scenario_text).as_bytes())?;
        Ok(Self { out, last_tick: 0 })
    }

    /// Records that the configuration is `config` from the next tick on (call just before
    /// that tick's [`Self::tick`]).
    pub fn configure(&mut self, config: &SimulationConfiguration) -> std::io::Result<()> {
        self.out.write_all(config_text(config)?.as_bytes())
    }

    /// Records one tick: the inputs given before it and the hash after it.
    pub fn tick(&mut self, tick: u64, hash: u64, events: &[SimEvent]) -> std::io::Result<()> {
        self.out.write_all(tick_text(tick, hash, events)?.as_bytes())?;
        self.last_tick = tick;
        Ok(())
    }

    /// Writes the end marker and flushes; gives the writer back.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.write_all(end_text(self.last_tick).as_bytes())?;
        self.out.into_inner().map_err(|e| e.into_error())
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

/// How a replay ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ending {
    /// With its end marker: whole.
    Whole,
    /// A version-1 replay, which has no end marker: whole as far as can be told, but it cannot
    /// prove it.
    Unmarked,
    /// Without its end marker (a killed process, a copy made mid-way): what it holds up to its
    /// last whole tick.
    CutOff {
        /// The last whole tick (0: none).
        after_tick: u64,
        /// The line where the rest was dropped (1-based).
        line: usize,
        /// What was dropped (a line shown shortened).
        what: String,
    },
}

/// A loaded replay.
#[derive(Debug)]
pub struct Replay {
    /// The scenario it starts from.
    pub scenario: LoadedScenario,
    /// The ticks recorded.
    pub ticks: Vec<RecordedTick>,
    /// The format version of the file.
    pub version: u32,
    /// The state-hash version its hashes were recorded under.
    pub hash_version: u32,
    /// Whole, or cut off where.
    pub ending: Ending,
}

impl Replay {
    /// Why a divergence at `tick` may be expected rather than a lost determinism: a version-1
    /// replay whose configuration change before `tick` lowered `max_bone_offset_m` or raised
    /// `min_bone_gap_m` was recorded before such a change re-established spec §2 over every
    /// stored bone on its own tick (version 2 replays are recorded under that rule).
    pub fn divergence_note(&self, tick: u64) -> Option<&'static str> {
        if self.version >= 2 {
            return None;
        }
        let mut in_force = AppliedBoneLimits::of(&self.scenario.config);
        for t in self.ticks.iter().take_while(|t| t.tick <= tick) {
            if let Some(c) = &t.config {
                let next = AppliedBoneLimits::of(c);
                if t.tick == tick && in_force.tightened_by(&next) {
                    return Some(
                        "this version-1 replay lowers MaxBoneOffset or raises min_bone_gap_m \
                         here; since replay version 2 such a change re-establishes the limits \
                         over every stored bone on its own tick, so the recording predates the \
                         rule and cannot match",
                    );
                }
                in_force = next;
            }
        }
        None
    }

    /// What a reader should be told about this replay's ending (`None` when it is whole).
    pub fn warning(&self) -> Option<String> {
        match &self.ending {
            Ending::Whole => None,
            Ending::Unmarked => {
                Some("a version-1 replay has no end marker, so it cannot prove it is whole".into())
            }
            Ending::CutOff { after_tick, line, what } => {
                Some(format!("cut off after tick {after_tick} (line {line}: {what})"))
            }
        }
    }

    /// Whether it ended without its end marker.
    pub fn is_cut_off(&self) -> bool {
        matches!(self.ending, Ending::CutOff { .. })
    }
}

/// Whether `path` is a regular file that starts like a replay, of any version (reads its
/// first bytes only; a pipe or device is never opened here).
pub fn is_replay(path: &Path) -> bool {
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(64).read_to_end(&mut head))
        .is_ok_and(|_| REPLAY.names(&String::from_utf8_lossy(&head)))
}

/// Reads a replay (see [`parse_replay`]).
///
/// # Errors
/// The file cannot be read, or [`parse_replay`]'s.
pub fn load_replay(path: &Path) -> Result<Replay, ScenarioError> {
    let bytes = crate::scenario::read_file_bytes(path, crate::scenario::MAX_REPLAY_BYTES)?;
    parse_replay_bytes(path, &bytes)
}

/// [`parse_replay`] of a file's bytes. A file cut inside a character (a killed process)
/// loses that character with the rest of its line; bytes that are not UTF-8 anywhere else are
/// an error naming their line and column.
///
/// # Errors
/// As [`parse_replay`].
pub fn parse_replay_bytes(path: &Path, bytes: &[u8]) -> Result<Replay, ScenarioError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_replay(path, text),
        Err(e) => {
            let good = &bytes[..e.valid_up_to()];
            let text = std::str::from_utf8(good).expect("valid up to here");
            if e.error_len().is_none() {
                // The file ends inside a character: a cut like any other.
                return parse_replay(path, text);
            }
            let line = text.matches('\n').count() + 1;
            let column = text.rsplit('\n').next().unwrap_or("").chars().count() + 1;
            Err(ScenarioError::Syntax {
                path: path.to_path_buf(),
                line,
                column,
                message: "expected UTF-8 text".into(),
            })
        }
    }
}

/// At most this many characters of a dropped line are shown.
const SHOWN_CHARS: usize = 48;

/// `"tick 5 0x12…" (20971520 bytes)`: a line as a warning shows it.
fn shorten(line: &str) -> String {
    match line.char_indices().nth(SHOWN_CHARS) {
        None => format!("{line:?}"),
        Some((cut, _)) => format!("{:?}… ({} bytes)", &line[..cut], line.len()),
    }
}

/// The text of a replay, line by line; a line counts only with its newline.
struct Lines<'a> {
    rest: &'a str,
    /// The line last asked for (1-based).
    no: usize,
}

enum Line<'a> {
    /// A whole line, without its newline.
    Whole(&'a str),
    /// The end of the file inside a line: what there is of it.
    Incomplete(&'a str),
}

impl<'a> Lines<'a> {
    /// The next line; [`Self::no`] counts on even at the end (to name the line missing).
    fn next(&mut self) -> Option<Line<'a>> {
        self.no += 1;
        if self.rest.is_empty() {
            return None;
        }
        match self.rest.split_once('\n') {
            Some((line, tail)) => {
                self.rest = tail;
                Some(Line::Whole(line))
            }
            None => Some(Line::Incomplete(std::mem::take(&mut self.rest))),
        }
    }
}

/// The space-separated fields of `line` with their 1-based columns.
fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut v = Vec::new();
    let mut at = 0;
    for f in line.split(' ') {
        v.push((line[..at].chars().count() + 1, f));
        at += f.len() + 1;
    }
    v
}

/// Parses replay text (`path` names it in errors).
///
/// # Errors
/// `file:line:column: what was expected` for a line out of place anywhere but at a cut-off
/// end: a header of another kind or version (saying which is needed), a tick number that does
/// not follow the one before, an unreadable or invalid event or configuration, anything after
/// the end marker; the embedded scenario's own errors.
pub fn parse_replay(path: &Path, text: &str) -> Result<Replay, ScenarioError> {
    let bad = |line: usize, column: usize, message: String| ScenarioError::Syntax {
        path: path.to_path_buf(),
        line,
        column,
        message,
    };
    let mut lines = Lines { rest: text, no: 0 };
    fn whole<'t>(
        l: Option<Line<'t>>,
        what: &str,
        bad: impl Fn(usize, usize, String) -> ScenarioError,
        no: usize,
    ) -> Result<&'t str, ScenarioError> {
        match l {
            Some(Line::Whole(s)) => Ok(s),
            _ => Err(bad(no, 1, format!("the replay ends before its {what}"))),
        }
    }
    let l = lines.next();
    let first = whole(l, "format version", bad, lines.no)?;
    let version = REPLAY.version_of(first).map_err(|(col, m)| bad(1, col, m))?;
    let hash_version = if version >= 2 {
        let l = lines.next();
        let l = whole(l, "state-hash version", bad, lines.no)?;
        let v = l
            .strip_prefix("hash-version ")
            .and_then(|v| v.parse::<u32>().ok())
            .ok_or_else(|| bad(lines.no, 1, "expected `hash-version N`".into()))?;
        check_hash_version(v).map_err(|m| bad(lines.no, 14, m))?;
        v
    } else {
        1 // version-1 files were all recorded under state-hash version 1
    };
    let l = lines.next();
    let header = whole(l, "scenario", bad, lines.no)?;
    let header_no = lines.no;
    let len: usize = header
        .strip_prefix("scenario ")
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| bad(header_no, 1, "expected `scenario BYTES`".into()))?;
    let rest = lines.rest;
    if rest.len() < len {
        return Err(bad(
            header_no + 1,
            1,
            format!("the replay ends inside its scenario ({len} bytes from here)"),
        ));
    }
    let Some(scenario_text) = rest.get(..len) else {
        return Err(bad(
            header_no,
            10,
            format!("byte {len} of the scenario falls inside a character: the length is wrong"),
        ));
    };
    let first_line = header_no + 1;
    // The scenario takes lines `first_line ..= last_line`; its newline ends the last one.
    let last_line = first_line + scenario_text.matches('\n').count();
    let after = &rest[len..];
    lines = Lines { rest: after.strip_prefix('\n').unwrap_or(after), no: last_line };
    if !after.is_empty() && !after.starts_with('\n') {
        let col = scenario_text.rsplit('\n').next().unwrap_or("").chars().count() + 1;
        return Err(bad(
            last_line,
            col,
            format!("expected the end of the line after the scenario's {len} bytes"),
        ));
    }
    let scenario = parse_embedded(path, scenario_text, first_line)?;
    let mut ticks: Vec<RecordedTick> = Vec::new();
    // The configuration in force, and a change read for the next tick.
    let mut in_force = scenario.config.clone();
    let mut pending: Option<(usize, SimulationConfiguration)> = None;
    let mut cut: Option<(usize, String)> = None;
    let mut ended: Option<usize> = None;
    if after.is_empty() {
        cut = Some((last_line, "the file ends right after its scenario".into()));
    }
    'lines: while let Some(l) = lines.next() {
        let no = lines.no;
        let line = match l {
            Line::Whole(s) => s,
            Line::Incomplete(s) => {
                cut = Some((no, format!("an incomplete last line {}", shorten(s))));
                break;
            }
        };
        if let Some(end_no) = ended {
            return Err(bad(no, 1, format!("nothing may follow the end marker (line {end_no})")));
        }
        let last = ticks.last().map_or(0, |t| t.tick);
        if let Some(r) = line.strip_prefix("config ") {
            let mut c = in_force.clone();
            match crate::scenario::ron_options().from_str::<ConfigSections>(r) {
                Ok(sections) => sections.apply(&mut c),
                Err(e) => {
                    return Err(bad(
                        no,
                        e.span.start.col + "config ".len(),
                        format!("unreadable configuration: {}", e.code),
                    ));
                }
            }
            if let Err(e) = c.validate().and_then(|()| c.keeps_block_kinds_of(&in_force)) {
                let first = e.0.first().map(|i| format!("{}: {}", i.path, i.message));
                return Err(bad(
                    no,
                    "config ".len() + 1,
                    format!("invalid configuration: {}", first.unwrap_or_default()),
                ));
            }
            in_force = c.clone();
            pending = Some((no, c));
            continue;
        }
        if version >= 2
            && let Some(r) = line.strip_prefix("end ")
        {
            let n: u64 = r.parse().map_err(|_| bad(no, 5, "expected `end TICKS`".into()))?;
            if n != last {
                return Err(bad(
                    no,
                    5,
                    format!("the end marker says {n} ticks, the replay holds {last}"),
                ));
            }
            if let Some((at, _)) = pending {
                return Err(bad(at, 1, "a configuration change with no tick after it".into()));
            }
            ended = Some(no);
            continue;
        }
        let expected = if version >= 2 {
            "expected `tick N HASH EVENTS`, `config RON` or `end TICKS`"
        } else {
            "expected `tick N HASH EVENTS` or `config RON` (a version-1 replay)"
        };
        let f = fields(line);
        if f.len() != 4 || f[0].1 != "tick" {
            return Err(bad(no, 1, expected.into()));
        }
        let tick: u64 =
            f[1].1.parse().map_err(|_| bad(no, f[1].0, "expected a tick number".into()))?;
        if Some(tick) != last.checked_add(1) {
            return Err(bad(
                no,
                f[1].0,
                format!(
                    "tick numbers follow each other: expected tick {}, found {tick}",
                    last.saturating_add(1)
                ),
            ));
        }
        let hash = crate::scenario::parse_hash(f[2].1).ok_or_else(|| {
            bad(no, f[2].0, "expected a state hash (0x and 16 hex digits)".into())
        })?;
        let n: usize =
            f[3].1.parse().map_err(|_| bad(no, f[3].0, "expected a count of events".into()))?;
        let mut events = Vec::with_capacity(n.min(1 << 10));
        while events.len() < n {
            let got = events.len();
            let ev_line = match lines.next() {
                Some(Line::Whole(s)) => s,
                Some(Line::Incomplete(s)) => {
                    cut = Some((
                        lines.no,
                        format!("tick {tick} has {got} of its {n} events and {}", shorten(s)),
                    ));
                    break 'lines;
                }
                None => {
                    cut = Some((lines.no, format!("tick {tick} has {got} of its {n} events")));
                    break 'lines;
                }
            };
            let Some(r) = ev_line.strip_prefix("event ") else {
                return Err(bad(
                    lines.no,
                    1,
                    format!("expected `event RON` (event {} of the {n} of tick {tick})", got + 1),
                ));
            };
            match crate::scenario::ron_options().from_str::<SimEvent>(r) {
                Ok(e) => {
                    // The same checks as a scenario's events, under the configuration in
                    // force at this tick.
                    crate::scenario::check_event_line(
                        path,
                        lines.no,
                        "event ".len() + 1,
                        &e,
                        &in_force,
                    )?;
                    events.push(e);
                }
                Err(e) => {
                    return Err(bad(
                        lines.no,
                        e.span.start.col + "event ".len(),
                        format!("unreadable event of tick {tick}: {}", e.code),
                    ));
                }
            }
        }
        ticks.push(RecordedTick { tick, hash, events, config: pending.take().map(|p| p.1) });
    }
    let after_tick = ticks.last().map_or(0, |t| t.tick);
    let ending = match (ended, cut) {
        (Some(_), _) => Ending::Whole,
        (None, Some((line, what))) => Ending::CutOff { after_tick, line, what },
        (None, None) => match pending {
            Some((line, _)) => Ending::CutOff {
                after_tick,
                line,
                what: "a configuration change with no tick after it".into(),
            },
            None if version >= 2 => {
                Ending::CutOff { after_tick, line: lines.no, what: "no end marker".into() }
            }
            None => Ending::Unmarked,
        },
    };
    Ok(Replay { scenario, ticks, version, hash_version, ending })
}

/// The scenario embedded in a replay, starting at line `first_line` of it: syntax errors name
/// the replay's own lines; its configuration must be inline (a replay carries everything it
/// needs).
fn parse_embedded(
    path: &Path,
    text: &str,
    first_line: usize,
) -> Result<LoadedScenario, ScenarioError> {
    let shift = |e: ScenarioError| match e {
        ScenarioError::Syntax { line, column, message, .. } => ScenarioError::Syntax {
            path: path.to_path_buf(),
            line: line + first_line - 1,
            column,
            message: format!("in the replay's scenario: {message}"),
        },
        other => other,
    };
    let named = PathBuf::from(format!("{}#scenario", path.display()));
    let bare: Scenario = crate::scenario::ron_options().from_str(text).map_err(|e| {
        shift(ScenarioError::Syntax {
            path: named.clone(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    })?;
    if bare.config_file.is_some() {
        return Err(ScenarioError::Invalid {
            path: named,
            issues: vec![dentlab_components::config::FieldIssue {
                path: "config_file".into(),
                message: "a replay's scenario carries its configuration inline, not in a file"
                    .into(),
            }],
        });
    }
    parse_scenario(&named, text).map_err(shift)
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
    // The hashes are compared under the version they were recorded under (a loaded replay's
    // version is one this build computes: `parse_replay` refuses others).
    let version =
        check_hash_version(replay.hash_version).map_err(|message| ScenarioError::Invalid {
            path: replay.scenario.path.clone(),
            issues: vec![dentlab_components::config::FieldIssue {
                path: "hash-version".into(),
                message,
            }],
        })?;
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
        let got = sim.state_hash_v(version);
        if got != t.hash {
            check.first_divergence = Some((t.tick, t.hash, got));
            break;
        }
    }
    Ok(check)
}

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The scenario cannot be run.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Writing the replay failed (to a file: [`RecordError::Output`]).
    #[error("writing the replay: {0}")]
    Io(#[from] std::io::Error),
    /// Writing the replay file failed; the error names it, and the old file is as it was.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Runs a scenario's own timeline for its ticks under its seed and records it as a replay
/// into `out`; returns the ticks recorded.
pub fn record_scenario(loaded: &LoadedScenario, out: impl Write) -> Result<u64, RecordError> {
    record_scenario_with(loaded, &RunOptions::default(), out).map(|(n, _)| n)
}

/// [`record_scenario`] for `opts.ticks` ticks under `opts.seed` (each the scenario's when
/// `None`); the replay's scenario has that seed and tick count, so it replays as recorded.
/// Returns the ticks recorded and the writer.
pub fn record_scenario_with<W: Write>(
    loaded: &LoadedScenario,
    opts: &RunOptions,
    out: W,
) -> Result<(u64, W), RecordError> {
    let ticks = opts.ticks.unwrap_or(loaded.scenario.ticks);
    let mut start = loaded.clone();
    start.scenario.seed = opts.seed.unwrap_or(loaded.scenario.seed);
    start.scenario.ticks = ticks;
    let mut built = build_simulation(&start, None)?;
    let mut writer = ReplayWriter::new(out, &replay_scenario_text(&start))?;
    let mut next = 0;
    let mut next_config = 0;
    for t in 0..ticks {
        if let Some(c) = built.configure(t, &mut next_config) {
            writer.configure(&c)?;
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
        writer.tick(t + 1, built.sim.state_hash(), &given)?;
    }
    Ok((ticks, writer.finish()?))
}

/// [`record_scenario_with`] into the file `path`, whole or not at all: written to a temporary
/// file beside it and renamed into place at the end ([`AtomicFile`]).
///
/// # Errors
/// The scenario's, or [`RecordError::Output`] naming `path` (which is then as it was).
pub fn record_to_file(
    loaded: &LoadedScenario,
    opts: &RunOptions,
    path: &Path,
) -> Result<u64, RecordError> {
    let file = AtomicFile::create(path)?;
    match record_scenario_with(loaded, opts, file) {
        Ok((n, file)) => {
            file.commit()?;
            Ok(n)
        }
        Err(RecordError::Io(e)) => Err(OutputError::new(path, e).into()),
        Err(e) => Err(e),
    }
}

/// The scenario a replay starts from: the loaded one with its configuration resolved inline
/// (no file to find later) and its timeline and expectations emptied (the replay carries its
/// inputs itself, tick by tick).
pub fn replay_scenario_text(loaded: &LoadedScenario) -> String {
    let mut s = loaded.scenario.clone();
    s.events.clear();
    s.expect.clear();
    s.config_file = None;
    // Pictures only, and named relative to the scenario: not the replay's to carry.
    s.models = None;
    s.config = Some(crate::scenario::ConfigSections::all_of(&loaded.config));
    ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default()).expect("scenarios serialise")
}
