//! A sandbox session: a scenario running tick by tick under the user's control, fed by its own
//! timeline and by the events the tools make, journalled as a replay as it goes.
//!
//! Nothing here knows about windows or pixels, so every control is testable headless.

use super::journal::Journal;
use crate::replay::{RecordedTick, Replay, replay_scenario_text};
use crate::runner::{PHASES, PhaseClock, add_phase_clock, tick_counts};
use crate::scenario::{
    BuiltScenario, ConfigSections, LoadedScenario, ScenarioError, build_simulation,
};
use bevy_ecs::prelude::*;
use dentlab_components::config::{FieldIssue, SimulationConfiguration, ValidationErrors};
use dentlab_systems::prelude::*;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The most ticks one frame may run: a slow frame makes the simulation fall behind rather than
/// spiral (the accumulator is clamped to this many steps). 64 lets 16× speed of a 60 Hz
/// scenario keep up at 15 frames a second.
pub const MAX_TICKS_PER_FRAME: u32 = 64;

/// Wall time one frame may spend running ticks (with [`Session::frame_budget`] on, the
/// default): ticks owed past it are dropped, and the pace shows the session behind.
pub const FRAME_TICK_BUDGET: Duration = Duration::from_millis(50);

/// How much wall time of play the pace is measured over, in seconds.
pub const PACE_WINDOW_S: f64 = 1.0;

/// Ticks per second run against ticks per second asked for, over the last
/// [`PACE_WINDOW_S`] of play ([`Session::pace`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pace {
    /// Ticks run per second of wall time.
    pub achieved: f64,
    /// Ticks per second asked for: the scenario's tick rate times the speed.
    pub target: f64,
}

impl Pace {
    /// Whether the session runs fewer ticks than asked for (by more than 5 % and more than one
    /// tick a second).
    pub fn behind(&self) -> bool {
        self.achieved < self.target * 0.95 && self.target - self.achieved > 1.0
    }

    /// `behind: 32 of 60 ticks/s`, or `60 ticks/s`.
    pub fn text(&self) -> String {
        if self.behind() {
            format!("behind: {:.0} of {:.0} ticks/s", self.achieved, self.target)
        } else {
            format!("{:.0} ticks/s", self.target)
        }
    }
}

/// How many ticks the cost panel remembers.
pub const COST_HISTORY: usize = 120;

/// What one tick cost, per phase ([`PHASES`] order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TickCost {
    /// The tick (1 = the first).
    pub tick: u64,
    /// Events handled per phase.
    pub events: [u64; 7],
    /// Bone writes per phase.
    pub bones: [u64; 7],
    /// Wall time per phase.
    pub time: [Duration; 7],
    /// What the tick would cost to send to clients (`crate::wire`).
    pub wire: crate::wire::TickWire,
}

/// A replay's inputs as a session timeline: events and configuration changes per tick (0-based).
type ReplayTimeline = (Vec<(u64, SimEvent)>, Vec<(u64, ConfigSections)>);

/// A scenario running under the user's hands.
pub struct Session {
    /// The scenario as loaded; its configuration is the one the current run started from
    /// (the live one, [`Self::config`], may have changed since: every change is journalled).
    pub loaded: LoadedScenario,
    /// The seed (the scenario's unless changed; a change resets).
    pub seed: u64,
    /// The simulation and the scenario's own timeline.
    pub built: BuiltScenario,
    next_scripted: usize,
    next_config: usize,
    /// A replay's inputs and configuration changes, the timeline again after every reset.
    replay_timeline: Option<ReplayTimeline>,
    pub(super) queued: Vec<SimEvent>,
    /// Every tick run since the last reset, with the inputs it got: the session as a replay.
    pub recorded: Vec<RecordedTick>,
    journal: Option<Journal>,
    /// Where the journal goes: this file, or (taken, or after a reset) the first free name
    /// `STEM-N.replay` beside it.
    pub journal_path: Option<PathBuf>,
    /// The number of the next journal file (0: [`Self::journal_path`] itself).
    journal_count: u32,
    /// A journal that could not be opened or finished (`PATH: what`).
    journal_problem: Option<String>,
    /// Whether ticks run on their own.
    pub playing: bool,
    /// Ticks per second of wall time, as a multiple of the scenario's tick rate.
    pub speed: f32,
    /// Whether playing goes on past the scenario's `ticks` (set by pressing Play there; a
    /// reset or a jump clears it).
    pub play_on: bool,
    /// Set when playing stopped at the scenario's `ticks` (cleared by [`Self::take_stopped`]).
    stopped_at_end: bool,
    /// Cap a frame's ticks by wall time ([`FRAME_TICK_BUDGET`]); off, only
    /// [`MAX_TICKS_PER_FRAME`] bounds them (tests driving an explicit clock).
    pub frame_budget: bool,
    /// Recent frames of play: (seconds of wall time, ticks run, ticks asked for).
    pace_window: VecDeque<(f64, u32, f64)>,
    /// Ticks owed (fractional), or `None` while paused: playing starts a whole tick ahead,
    /// so the picture goes on from the paused tick rather than stepping back.
    accumulator: Option<f64>,
    /// Recent ticks' costs, oldest first.
    pub costs: VecDeque<TickCost>,
    last_spent: [Duration; 7],
    /// The configuration the last tick ran under (a change is journalled with the next tick).
    last_config: SimulationConfiguration,
    /// What [`Self::set_config`] changed since the run started, by tick and section (a reset
    /// starts from the run's start configuration with these applied, and a re-run after an
    /// edit makes them again on their ticks; the scenario's own `Configure` events come from
    /// its timeline either way).
    pub(super) tuned: Vec<(u64, ConfigSections)>,
    /// The designer's actions, for undo and redo (`super::undo`).
    pub(super) history: super::undo::History,
    /// The last tick's state hash.
    pub hash: u64,
    /// Encodes every tick for clients, for the cost panel (`crate::wire`).
    pub wire: crate::wire::WireMeasurer,
    /// A snapshot every [`crate::seek::DEFAULT_KEYFRAME_EVERY`] ticks of this run, for
    /// [`Self::jump_to`].
    keyframes: Vec<crate::seek::Keyframe>,
    /// What the last tool action did, being measured (see [`Self::measure_next`]).
    measuring: Option<super::effect::Measuring>,
    /// The measurement's latest report, until [`Self::take_effect`] takes it.
    effect: Option<super::effect::Effect>,
}

impl Session {
    /// Starts `loaded` at tick 0 (not playing), journalling to `journal` if given.
    pub fn new(
        loaded: LoadedScenario,
        seed: Option<u64>,
        journal: Option<PathBuf>,
    ) -> Result<Self, ScenarioError> {
        let seed = seed.unwrap_or(loaded.scenario.seed);
        let mut built = Self::build(&loaded, seed)?;
        let wire = crate::wire::WireMeasurer::new(&mut built.sim);
        let last_config = loaded.config.clone();
        let mut s = Self {
            loaded,
            seed,
            built,
            next_scripted: 0,
            next_config: 0,
            replay_timeline: None,
            queued: Vec::new(),
            recorded: Vec::new(),
            journal: None,
            journal_path: journal,
            journal_count: 0,
            journal_problem: None,
            playing: false,
            speed: 1.0,
            play_on: false,
            stopped_at_end: false,
            frame_budget: true,
            pace_window: VecDeque::new(),
            accumulator: None,
            costs: VecDeque::new(),
            last_spent: [Duration::ZERO; 7],
            last_config,
            tuned: Vec::new(),
            history: Default::default(),
            hash: 0,
            wire,
            keyframes: Vec::new(),
            measuring: None,
            effect: None,
        };
        s.hash = s.built.sim.state_hash();
        s.open_journal();
        Ok(s)
    }

    /// Starts from a replay: its scenario, with its recorded inputs as the timeline (so
    /// playing it reproduces the recorded session, and tools may add to it).
    pub fn from_replay(replay: Replay, journal: Option<PathBuf>) -> Result<Self, ScenarioError> {
        let mut s = Self::new(replay.scenario, None, journal)?;
        let timeline: Vec<(u64, SimEvent)> = replay
            .ticks
            .iter()
            .flat_map(|t| t.events.iter().map(move |e| (t.tick.saturating_sub(1), e.clone())))
            .collect();
        let configs: Vec<(u64, ConfigSections)> = replay
            .ticks
            .iter()
            .filter_map(|t| {
                t.config.as_ref().map(|c| (t.tick.saturating_sub(1), ConfigSections::all_of(c)))
            })
            .collect();
        s.built.timeline = timeline.clone();
        s.built.configs = configs.clone();
        s.replay_timeline = Some((timeline, configs));
        s.loaded.scenario.ticks = replay.ticks.last().map_or(0, |t| t.tick);
        Ok(s)
    }

    fn build(loaded: &LoadedScenario, seed: u64) -> Result<BuiltScenario, ScenarioError> {
        let mut built = build_simulation(loaded, Some(seed))?;
        crate::render::bones::follow(&mut built.sim.world);
        super::effect::follow(&mut built.sim);
        add_phase_clock(&mut built.sim);
        Ok(built)
    }

    /// Starts the next journal file, or with `again` starts the current one over.
    fn open_journal_file(&mut self, again: bool) {
        let text = self.start_text();
        if again && let Some(j) = &mut self.journal {
            j.restart(&text);
            return;
        }
        // What goes wrong now is what the status line shows from here on: a journal that could
        // not be finished, or the new one that could not be created.
        let mut problem = None;
        if let Some(old) = self.journal.take()
            && let Err(e) = old.finish()
        {
            problem = Some(e);
        }
        self.journal_problem = problem.clone();
        let Some(base) = self.journal_path.clone() else { return };
        if let Some(dir) = base.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(dir);
        }
        let first = self.journal_count;
        let mut used = first;
        match Journal::create(
            |n| {
                used = first + n;
                journal_name(&base, used)
            },
            &text,
        ) {
            Ok(j) => {
                self.journal_count = used + 1;
                self.journal = Some(j);
            }
            Err(e) => {
                let e = e.to_string();
                self.journal_problem = Some(problem.map_or(e.clone(), |p| format!("{p}; {e}")));
            }
        }
    }

    fn open_journal(&mut self) {
        self.open_journal_file(false);
    }

    /// The file the current journal is written to.
    pub fn current_journal(&self) -> Option<PathBuf> {
        self.journal.as_ref().map(|j| j.path().to_path_buf())
    }

    /// Why the journal is not being written, if it is not (`PATH: what`): it could not be
    /// created, a write failed, or the journal before it could not be finished. The session
    /// goes on either way.
    pub fn journal_error(&self) -> Option<String> {
        self.journal.as_ref().and_then(Journal::error).or_else(|| self.journal_problem.clone())
    }

    /// The scenario text a replay of this session starts from (configuration inline, seed
    /// resolved).
    pub fn start_text(&self) -> String {
        let mut l = self.loaded.clone();
        l.scenario.seed = self.seed;
        replay_scenario_text(&l)
    }

    /// Ticks run since the start.
    pub fn tick(&self) -> u64 {
        self.built.sim.tick()
    }

    /// The live configuration.
    pub fn config(&self) -> &SimulationConfiguration {
        self.built.sim.world.resource::<SimulationConfiguration>()
    }

    /// Replaces the configuration from the next tick on (and so the start configuration of
    /// the next reset). After tick 0 the change is journalled with the next tick (a `config`
    /// line of the replay, a `Configure` event of an export), so the journal still replays
    /// the session.
    ///
    /// # Errors
    /// After tick 0, when `config` does not keep every block type of the live configuration
    /// at its place (placed blocks refer to their type by place); at tick 0 such a change
    /// rebuilds the world from the scenario (types found by name and size again), and fails
    /// when the scenario cannot be built under it. Nothing changes on an error.
    ///
    /// A change is an action of the designer's (undo takes it back; the changes until
    /// [`Self::close_action`] are one action).
    pub fn set_config(&mut self, config: SimulationConfiguration) -> Result<(), ValidationErrors> {
        if *self.config() == config {
            return Ok(());
        }
        let (before, tuned) = (self.config().clone(), self.tuned.len());
        self.apply_config(config)?;
        self.record_tuning(before, tuned);
        Ok(())
    }

    /// [`Self::set_config`], not recorded as an action.
    pub(super) fn apply_config(
        &mut self,
        config: SimulationConfiguration,
    ) -> Result<(), ValidationErrors> {
        if *self.config() == config {
            return Ok(());
        }
        if self.tick() == 0 {
            // Nothing has run: the journal starts over, in the same file, with the new
            // configuration as the start.
            if config.keeps_block_kinds_of(self.config()).is_err() {
                // Placed blocks name their type by place: place them again.
                let old = std::mem::replace(&mut self.loaded.config, config);
                if let Err(e) = self.restart_with(true) {
                    self.loaded.config = old;
                    return Err(ValidationErrors(vec![FieldIssue {
                        path: "blocks".into(),
                        message: format!("the scenario cannot be built with these blocks: {e}"),
                    }]));
                }
                return Ok(());
            }
            self.loaded.config = config.clone();
            self.last_config = config.clone();
            self.built.sim.world.insert_resource(config);
            self.open_journal_file(true);
            return Ok(());
        }
        config.keeps_block_kinds_of(self.config())?;
        self.tuned.push((self.tick(), ConfigSections::changed(self.config(), &config)));
        self.built.sim.world.insert_resource(config);
        Ok(())
    }

    /// Writes `sections` over the live configuration from the next tick on, as the tuning
    /// made at this tick (a re-run making the designer's change again). A change that no
    /// longer fits the world's block types is dropped.
    pub(super) fn retune(&mut self, sections: &ConfigSections) {
        let mut c = self.config().clone();
        sections.apply(&mut c);
        if c.keeps_block_kinds_of(self.config()).is_ok() {
            self.tuned.push((self.tick(), sections.clone()));
            self.built.sim.world.insert_resource(c);
        }
    }

    /// Queues an input for the next tick (what every tool does; [`Self::queue_action`]
    /// queues a click's events as one action undo takes back).
    pub fn queue(&mut self, event: SimEvent) {
        self.queued.push(event);
    }

    /// Measures what the next tick does for `tool`'s events on `cell` of `grid` (queue them
    /// after this): blocks lost, integrity left, bones moved and the largest dent, reported by
    /// [`Self::take_effect`] once the tick has run (once the round or body in flight is done,
    /// for Shoot and Throw). A new action replaces the measurement still open.
    pub fn measure_next(&mut self, tool: super::tools::Tool, grid: GridId, cell: glam::IVec3) {
        self.measuring =
            super::effect::Measuring::open(&mut self.built.sim.world, tool, grid, cell);
        self.effect = None;
    }

    /// What the last tool action did, once a tick has run since [`Self::measure_next`]
    /// (each report once; in flight, the final one follows).
    pub fn take_effect(&mut self) -> Option<super::effect::Effect> {
        self.effect.take()
    }

    /// The designer's configuration changes of this run ([`Self::set_config`] after tick 0),
    /// by the tick whose start they apply at (0-based, as a scenario's `Configure` events
    /// are numbered) and the sections changed.
    pub fn tuned(&self) -> &[(u64, ConfigSections)] {
        &self.tuned
    }

    /// Inputs waiting for the next tick.
    pub fn queued(&self) -> &[SimEvent] {
        &self.queued
    }

    /// Runs one tick: the scenario's events for it, then the queued ones.
    pub fn step(&mut self) {
        let t = self.tick();
        // The timeline's configuration changes for this tick go over the live configuration
        // (the user's tuning included); whatever differs from the last tick's is journalled.
        self.built.configure(t, &mut self.next_config);
        let config = (*self.config() != self.last_config).then(|| self.config().clone());
        if let Some(c) = &config {
            self.last_config = c.clone();
        }
        let mut given = Vec::new();
        let tl = &self.built.timeline;
        while self.next_scripted < tl.len() && tl[self.next_scripted].0 <= t {
            if tl[self.next_scripted].0 == t {
                given.push(tl[self.next_scripted].1.clone());
            }
            self.next_scripted += 1;
        }
        given.append(&mut self.queued);
        for e in &given {
            self.built.sim.push_event(e.clone());
        }
        self.built.sim.step();
        // Several ticks can run between two frames: the renderer's log keeps each one's boxes.
        crate::render::bones::record_tick(&mut self.built.sim.world);
        super::effect::record_tick(&mut self.built.sim.world);
        let hash = self.built.sim.state_hash();
        self.hash = hash;
        let tick = t + 1;
        if let Some(m) = &self.measuring {
            let effect = m.after_tick(&mut self.built.sim.world, tick);
            if !effect.in_flight {
                self.measuring = None;
            }
            self.effect = Some(effect);
        }
        let wire = self.wire.after_tick(&mut self.built.sim, tick, &given);
        if let Some(j) = &mut self.journal {
            if let Some(c) = &config {
                j.configure(c);
            }
            j.tick(tick, hash, &given);
        }
        self.recorded.push(RecordedTick { tick, hash, events: given, config });
        if tick.is_multiple_of(crate::seek::DEFAULT_KEYFRAME_EVERY)
            && (self.keyframes.len() as u64) < crate::seek::MAX_KEYFRAMES
            && let Some(codec) = crate::seek::default_codec()
            && let Ok(bytes) = codec.capture(&mut self.built.sim)
        {
            self.keyframes.push(crate::seek::Keyframe { tick, bytes });
        }
        let w = &self.built.sim.world;
        let counts = tick_counts(w);
        let spent = w.resource::<PhaseClock>().spent;
        let mut cost = TickCost { tick, wire, ..Default::default() };
        for p in 0..PHASES.len() {
            cost.events[p] = counts[p].0;
            cost.bones[p] = counts[p].1;
            cost.time[p] = spent[p].saturating_sub(self.last_spent[p]);
        }
        self.last_spent = spent;
        self.costs.push_back(cost);
        while self.costs.len() > COST_HISTORY {
            self.costs.pop_front();
        }
    }

    /// Advances by `dt` seconds of wall time when playing: fixed ticks at the scenario's rate
    /// times `speed`, whatever the frame rate, at most [`MAX_TICKS_PER_FRAME`] a call (and,
    /// with [`Self::frame_budget`], no more than [`FRAME_TICK_BUDGET`] of wall time). Playing
    /// stops (pauses) at the scenario's `ticks` unless [`Self::play_on`].
    /// Returns the ticks run and `alpha`, where the picture stands between the tick before
    /// the last and the last (see [`tick_alpha`]).
    pub fn advance(&mut self, dt: f64) -> (u32, f32) {
        self.advance_with(dt, |_| {})
    }

    /// [`Self::advance`], calling `after_tick` after every tick it runs (the sandbox syncs its
    /// renderer there, so the renderer's previous tick really is the tick before).
    pub fn advance_with(&mut self, dt: f64, mut after_tick: impl FnMut(&mut Self)) -> (u32, f32) {
        if !self.playing {
            self.accumulator = None;
            self.pace_window.clear();
            return (0, 1.0);
        }
        let rate = self.target_rate();
        let asked = dt.max(0.0) * rate;
        let (mut due, owed) = ticks_due(self.accumulator.unwrap_or(1.0), asked);
        let started = std::time::Instant::now();
        let mut n = 0;
        let at_end = |s: &Self| !s.play_on && s.tick() >= s.end_tick();
        if at_end(self) {
            due = 0;
        }
        for _ in 0..due {
            self.step();
            after_tick(self);
            n += 1;
            if at_end(self) {
                break;
            }
            if self.frame_budget && started.elapsed() >= FRAME_TICK_BUDGET {
                // Out of time: the whole ticks still due are dropped (the pace says so).
                break;
            }
        }
        if at_end(self) {
            self.playing = false;
            self.stopped_at_end = true;
        }
        if !self.playing {
            self.accumulator = None;
            self.pace_window.clear();
            return (n, 1.0);
        }
        self.pace_window.push_back((dt.max(0.0), n, asked));
        let mut span: f64 = self.pace_window.iter().map(|f| f.0).sum();
        while self.pace_window.len() > 1
            && let Some(&(front, _, _)) = self.pace_window.front()
            && span - front >= PACE_WINDOW_S
        {
            span -= front;
            self.pace_window.pop_front();
        }
        self.accumulator = Some(owed);
        (n, tick_alpha(owed))
    }

    /// Ticks per second asked for: the scenario's tick rate times the speed.
    pub fn target_rate(&self) -> f64 {
        self.loaded.scenario.tick_rate.max(1) as f64 * self.speed.max(0.01) as f64
    }

    /// The tick playing stops at: the scenario's `ticks` (a replay's last tick).
    pub fn end_tick(&self) -> u64 {
        self.loaded.scenario.ticks
    }

    /// Starts or stops playing; started at or past [`Self::end_tick`], it plays on.
    pub fn toggle_play(&mut self) {
        self.playing = !self.playing;
        if self.playing && self.tick() >= self.end_tick() {
            self.play_on = true;
        }
    }

    /// Whether playing stopped at the scenario's end since the last call (then clears it).
    pub fn take_stopped(&mut self) -> bool {
        std::mem::take(&mut self.stopped_at_end)
    }

    /// Ticks run against ticks asked for over the last [`PACE_WINDOW_S`] of play: `None`
    /// while paused or before half of that window has been measured.
    pub fn pace(&self) -> Option<Pace> {
        let span: f64 = self.pace_window.iter().map(|f| f.0).sum();
        if !self.playing || span < PACE_WINDOW_S * 0.5 {
            return None;
        }
        let ran: u64 = self.pace_window.iter().map(|f| f.1 as u64).sum();
        let asked: f64 = self.pace_window.iter().map(|f| f.2).sum();
        Some(Pace { achieved: ran as f64 / span, target: asked / span })
    }

    /// Back to the scenario's start (with the current seed, and the run's start configuration
    /// with every section tuned since then, so tuning survives a reset while the scenario's
    /// own `Configure` events come again on their ticks); a new journal. Nothing is left to
    /// undo or redo.
    pub fn reset(&mut self) -> Result<(), ScenarioError> {
        for (_, sections) in std::mem::take(&mut self.tuned) {
            sections.apply(&mut self.loaded.config);
        }
        self.history.clear();
        self.restart()
    }

    /// Back to the start of [`Self::loaded`] as it is; a new journal.
    pub(super) fn restart(&mut self) -> Result<(), ScenarioError> {
        self.restart_with(false)
    }

    /// [`Self::restart`]; with `same_journal` the journal starts over in its current file.
    fn restart_with(&mut self, same_journal: bool) -> Result<(), ScenarioError> {
        self.built = Self::build(&self.loaded, self.seed)?;
        self.wire = crate::wire::WireMeasurer::new(&mut self.built.sim);
        if let Some((t, c)) = &self.replay_timeline {
            self.built.timeline = t.clone();
            self.built.configs = c.clone();
        }
        self.next_scripted = 0;
        self.next_config = 0;
        self.queued.clear();
        self.recorded.clear();
        self.costs.clear();
        self.last_spent = [Duration::ZERO; 7];
        self.accumulator = None;
        self.play_on = false;
        self.stopped_at_end = false;
        self.pace_window.clear();
        self.last_config = self.loaded.config.clone();
        self.tuned.clear();
        self.keyframes.clear();
        self.measuring = None;
        self.effect = None;
        self.hash = self.built.sim.state_hash();
        self.open_journal_file(same_journal);
        Ok(())
    }

    /// Goes back to `tick` of this run (0 ..= [`Self::tick`]), from the nearest keyframe the
    /// session kept (a snapshot every [`crate::seek::DEFAULT_KEYFRAME_EVERY`] ticks) and the
    /// recorded inputs after it, the reached hash checked against the recorded one. The
    /// ticks after it are dropped, with the tuning made after it; the journal starts over in
    /// its file holding ticks 1 ..= `tick`; the scenario's own events and configuration
    /// changes after `tick` come again on their ticks. Paused afterwards. The designer's
    /// actions of the ticks dropped are forgotten (nothing to undo or redo of them).
    ///
    /// # Errors
    /// A tick past [`Self::tick`], or a state that does not reproduce the recorded hash
    /// (nothing changes then).
    pub fn jump_to(&mut self, tick: u64) -> Result<crate::seek::SeekReport, String> {
        use crate::seek::{Seeker, default_codec};
        let now = self.tick();
        // The run's first tick: 0, or the tick of the snapshot the scenario starts from.
        let first = now - self.recorded.len() as u64;
        if tick > now {
            return Err(format!(
                "tick {tick} is past this run: expected a tick in {first}..={now}"
            ));
        }
        if tick < first {
            return Err(format!(
                "tick {tick} is before this run's start: expected a tick in {first}..={now}"
            ));
        }
        let mut start = self.loaded.clone();
        start.scenario.seed = self.seed;
        let mut seeker = Seeker::from_keyframes(
            start,
            self.recorded.clone(),
            crate::formats::STATE_HASH_VERSION,
            default_codec(),
            self.keyframes.clone(),
        )
        .map_err(|e| e.to_string())?;
        let report = seeker.seek(tick).map_err(|e| e.to_string())?;
        if !report.matches() {
            return Err(format!(
                "tick {tick} reached hash {:#018x}, recorded {:#018x}: the session does not \
                 reproduce",
                report.hash,
                report.recorded.unwrap_or_default()
            ));
        }
        let mut sim = seeker.into_simulation();
        crate::render::bones::follow(&mut sim.world);
        super::effect::follow(&mut sim);
        add_phase_clock(&mut sim);
        self.built.sim = sim;
        // What clients have is the state jumped to: the next message starts from it.
        self.wire = crate::wire::WireMeasurer::new(&mut self.built.sim);
        let tl = &self.built.timeline;
        self.next_scripted = tl.partition_point(|(t, _)| *t < tick);
        self.next_config = self.built.configs.partition_point(|(t, _)| *t < tick);
        self.recorded.truncate((tick - first) as usize);
        self.keyframes.retain(|k| k.tick <= tick);
        self.tuned.retain(|(at, _)| *at < tick);
        self.history.forget_from(tick);
        self.queued.clear();
        self.measuring = None;
        self.effect = None;
        self.costs.clear();
        self.last_spent = [Duration::ZERO; 7];
        self.accumulator = None;
        self.playing = false;
        self.play_on = false;
        self.pace_window.clear();
        self.last_config = self.config().clone();
        self.hash = self.built.sim.state_hash();
        self.open_journal_file(true);
        if let Some(j) = &mut self.journal {
            for r in &self.recorded {
                if let Some(c) = &r.config {
                    j.configure(c);
                }
                j.tick(r.tick, r.hash, &r.events);
            }
        }
        Ok(report)
    }

    /// Changes the seed and resets.
    pub fn set_seed(&mut self, seed: u64) -> Result<(), ScenarioError> {
        self.seed = seed;
        self.reset()
    }

    /// Replaces the scenario (a file edited on disk, a block placed) and re-runs the session
    /// up to the tick it had reached, from `loaded`'s configuration, with the same inputs and
    /// configuration changes: the picture follows the edit and the journal stays a faithful
    /// replay.
    pub fn replace_scenario(&mut self, loaded: LoadedScenario) -> Result<(), ScenarioError> {
        let inputs: Vec<RecordedTick> = std::mem::take(&mut self.recorded);
        let queued = std::mem::take(&mut self.queued);
        let tuned = std::mem::take(&mut self.tuned);
        let old = std::mem::replace(&mut self.loaded, loaded);
        let seed_was_scenario = self.seed == old.scenario.seed;
        if seed_was_scenario {
            self.seed = self.loaded.scenario.seed;
        }
        if let Err(e) = self.restart() {
            self.loaded = old;
            self.recorded = inputs;
            self.queued = queued;
            self.tuned = tuned;
            return Err(e);
        }
        // The scenario's own events come from its timeline again; the user's come back as
        // queued inputs on their ticks.
        let scripted: Vec<(u64, SimEvent)> = self.built.timeline.clone();
        for rec in &inputs {
            let t = rec.tick - 1;
            // The user's tuning on its tick, section by section over what the new scenario
            // has in force (a change that no longer fits its block types is dropped).
            for (_, sections) in tuned.iter().filter(|(at, _)| *at == t) {
                self.retune(sections);
            }
            let mut own: Vec<SimEvent> =
                scripted.iter().filter(|(st, _)| *st == t).map(|(_, e)| e.clone()).collect();
            for e in &rec.events {
                if let Some(i) = own.iter().position(|x| x == e) {
                    own.remove(i);
                } else {
                    self.queue(e.clone());
                }
            }
            self.step();
        }
        // Tuning made after the last whole tick (still waiting for the next one).
        let now = self.tick();
        for (_, sections) in tuned.iter().filter(|(at, _)| *at >= now) {
            self.retune(sections);
        }
        self.queued = queued;
        Ok(())
    }

    /// Replaces the session with the state in snapshot file `path`, as a scenario that starts
    /// from it (`start_from`, no events of its own): Reset goes back to it. The loaded session
    /// is not journalled (a replay carries its scenario's text, not a snapshot); the current
    /// journal is finished. Nothing changes on an error.
    pub fn load_state(&mut self, path: &Path) -> Result<(), ScenarioError> {
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let file = abs.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        let text = format!(
            "(name: {:?}, start_from: {:?}, grids: [], ticks: {})",
            format!("{} from {file}", self.loaded.scenario.name),
            file,
            self.loaded.scenario.ticks
        );
        // The scenario stands beside the snapshot, so its `start_from` is the file itself.
        let loaded = crate::scenario::parse_scenario(&abs, &text)?;
        let mut next = Self::new(loaded, None, None)?;
        next.speed = self.speed;
        if let Some(old) = self.journal.take() {
            let _ = old.finish();
        }
        *self = next;
        Ok(())
    }

    /// Every grid entity with its id, by id.
    pub fn grids(&mut self) -> Vec<(GridId, Entity)> {
        let w = &mut self.built.sim.world;
        let mut v: Vec<_> =
            w.query::<(Entity, &GridId)>().iter(w).map(|(e, id)| (*id, e)).collect();
        v.sort();
        v
    }

    /// The grid entity of `id`.
    pub fn grid_entity(&mut self, id: GridId) -> Option<Entity> {
        self.grids().into_iter().find(|(g, _)| *g == id).map(|(_, e)| e)
    }
}

impl Session {
    /// The session as a scenario: the start state, every input of every tick run so far as
    /// its timeline, the ticks run, and the final hash as an expectation (so `dentlab verify`
    /// checks the export reproduces the session).
    pub fn export_scenario(&self) -> String {
        use crate::scenario::{Expectation, ScenarioEvent, TimedEvent};
        let mut s = self.loaded.scenario.clone();
        s.seed = self.seed;
        s.config_file = None;
        s.config = Some(ConfigSections::all_of(&self.loaded.config));
        s.events.clear();
        let mut config = &self.loaded.config;
        for t in &self.recorded {
            // A change of configuration first: every event of its tick runs under it.
            if let Some(c) = &t.config {
                config = c;
                s.events.push(TimedEvent {
                    tick: t.tick - 1,
                    event: ScenarioEvent::Configure { config: ConfigSections::all_of(c) },
                });
            }
            for e in &t.events {
                s.events.push(TimedEvent {
                    tick: t.tick - 1,
                    event: super::tools::to_scenario_event(e, config),
                });
            }
        }
        s.ticks = self.tick();
        s.expect =
            vec![Expectation::Hash { tick: self.tick(), hash: format!("{:#018x}", self.hash) }];
        let text = ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default())
            .expect("scenarios serialise");
        format!("// Exported from a dentlab sandbox session ({} ticks).\n{text}\n", self.tick())
    }
}

/// The `n`th journal file of a session journalled to `base`: `base` itself, then
/// `STEM-n.replay` beside it.
pub fn journal_name(base: &Path, n: u32) -> PathBuf {
    if n == 0 {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned());
    base.with_file_name(format!("{}-{n}.replay", stem.unwrap_or_else(|| "session".into())))
}

/// Whole ticks due and the fraction left: `owed` ticks carried from the last frame plus
/// `elapsed` ticks of wall time (frame time × tick rate × speed), clamped so a slow frame runs
/// at most [`MAX_TICKS_PER_FRAME`] and falls behind rather than spiralling.
pub fn ticks_due(owed: f64, elapsed: f64) -> (u32, f64) {
    let acc = (owed + elapsed.max(0.0)).clamp(0.0, MAX_TICKS_PER_FRAME as f64);
    let due = (acc.floor() as u32).min(MAX_TICKS_PER_FRAME);
    (due, acc - due as f64)
}

/// Where the picture stands between the tick before the last (0) and the last (1), for a
/// fraction `owed` of the next tick elapsed: the renderer draws bones at
/// `mix(previous, last, alpha)`, so motion is smooth whatever the frame rate, one tick behind.
/// Paused, [`Session::advance`] gives 1: the last tick as it is.
pub fn tick_alpha(owed: f64) -> f32 {
    (owed as f32).clamp(0.0, 1.0)
}
