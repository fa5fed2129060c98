//! A sandbox session: a scenario running tick by tick under the user's control, fed by its own
//! timeline and by the events the tools make, journalled as a replay as it goes.
//!
//! Nothing here knows about windows or pixels, so every control is testable headless.

use crate::replay::{RecordedTick, Replay, ReplayWriter, replay_scenario_text};
use crate::runner::{PHASES, PhaseClock, add_phase_clock, tick_counts};
use crate::scenario::{BuiltScenario, LoadedScenario, ScenarioError, build_simulation};
use bevy_ecs::prelude::*;
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::*;
use std::collections::VecDeque;
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

/// The most ticks one frame may run: a slow frame makes the simulation fall behind rather than
/// spiral (the accumulator is clamped to this many steps).
pub const MAX_TICKS_PER_FRAME: u32 = 8;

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
}

/// A scenario running under the user's hands.
pub struct Session {
    /// The scenario as loaded (its configuration is the session's starting one).
    pub loaded: LoadedScenario,
    /// The seed (the scenario's unless changed; a change resets).
    pub seed: u64,
    /// The simulation and the scenario's own timeline.
    pub built: BuiltScenario,
    next_scripted: usize,
    /// A replay's inputs, the timeline again after every reset.
    replay_timeline: Option<Vec<(u64, SimEvent)>>,
    queued: Vec<SimEvent>,
    /// Every tick run since the last reset, with the inputs it got: the session as a replay.
    pub recorded: Vec<RecordedTick>,
    journal: Option<ReplayWriter<Box<dyn Write>>>,
    /// Where the journal goes (a new file each reset: `STEM-N.replay`).
    pub journal_path: Option<PathBuf>,
    journal_count: u32,
    /// Whether ticks run on their own.
    pub playing: bool,
    /// Ticks per second of wall time, as a multiple of the scenario's tick rate.
    pub speed: f32,
    accumulator: f64,
    /// Recent ticks' costs, oldest first.
    pub costs: VecDeque<TickCost>,
    last_spent: [Duration; 7],
    /// Set when the configuration was changed since the last reset: the journal no longer
    /// reproduces the session (a replay carries one configuration); reset to start a clean one.
    pub config_changed_mid_run: bool,
    /// The last tick's state hash.
    pub hash: u64,
}

impl Session {
    /// Starts `loaded` at tick 0 (not playing), journalling to `journal` if given.
    pub fn new(
        loaded: LoadedScenario,
        seed: Option<u64>,
        journal: Option<PathBuf>,
    ) -> Result<Self, ScenarioError> {
        let seed = seed.unwrap_or(loaded.scenario.seed);
        let built = Self::build(&loaded, seed)?;
        let mut s = Self {
            loaded,
            seed,
            built,
            next_scripted: 0,
            replay_timeline: None,
            queued: Vec::new(),
            recorded: Vec::new(),
            journal: None,
            journal_path: journal,
            journal_count: 0,
            playing: false,
            speed: 1.0,
            accumulator: 0.0,
            costs: VecDeque::new(),
            last_spent: [Duration::ZERO; 7],
            config_changed_mid_run: false,
            hash: 0,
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
        s.built.timeline = timeline.clone();
        s.replay_timeline = Some(timeline);
        s.loaded.scenario.ticks = replay.ticks.last().map_or(0, |t| t.tick);
        Ok(s)
    }

    fn build(loaded: &LoadedScenario, seed: u64) -> Result<BuiltScenario, ScenarioError> {
        let mut built = build_simulation(loaded, Some(seed))?;
        crate::render::bones::attach(&mut built.sim);
        add_phase_clock(&mut built.sim);
        Ok(built)
    }

    /// Starts the next journal file, or with `again` rewrites the current one from the start.
    fn open_journal_file(&mut self, again: bool) {
        self.journal = None;
        if again && self.journal_count > 0 {
            self.journal_count -= 1;
        }
        let Some(base) = &self.journal_path else { return };
        let path = if self.journal_count == 0 {
            base.clone()
        } else {
            let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned());
            base.with_file_name(format!(
                "{}-{}.replay",
                stem.unwrap_or_else(|| "session".into()),
                self.journal_count
            ))
        };
        self.journal_count += 1;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(dir);
        }
        let text = self.start_text();
        match std::fs::File::create(&path) {
            Ok(f) => {
                let w: Box<dyn Write> = Box::new(f);
                self.journal = ReplayWriter::new(w, &text).ok();
            }
            Err(e) => eprintln!("warning: journal {}: {e}", path.display()),
        }
    }

    fn open_journal(&mut self) {
        self.open_journal_file(false);
    }

    /// The file the current journal is written to.
    pub fn current_journal(&self) -> Option<PathBuf> {
        let base = self.journal_path.as_ref()?;
        if self.journal_count <= 1 {
            return Some(base.clone());
        }
        let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned());
        Some(base.with_file_name(format!(
            "{}-{}.replay",
            stem.unwrap_or_else(|| "session".into()),
            self.journal_count - 1
        )))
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

    /// Replaces the configuration from the next tick on. Also the start configuration of the
    /// next reset.
    pub fn set_config(&mut self, config: SimulationConfiguration) {
        if *self.config() == config {
            return;
        }
        if self.tick() > 0 {
            self.config_changed_mid_run = true;
        } else {
            // At tick 0 nothing has run: the journal starts over, in the same file, with the
            // new configuration.
            self.loaded.config = config.clone();
            self.built.sim.world.insert_resource(config);
            self.open_journal_file(true);
            return;
        }
        self.loaded.config = config.clone();
        self.built.sim.world.insert_resource(config);
    }

    /// Queues an input for the next tick (what every tool does).
    pub fn queue(&mut self, event: SimEvent) {
        self.queued.push(event);
    }

    /// Inputs waiting for the next tick.
    pub fn queued(&self) -> &[SimEvent] {
        &self.queued
    }

    /// Runs one tick: the scenario's events for it, then the queued ones.
    pub fn step(&mut self) {
        let t = self.tick();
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
        let hash = self.built.sim.state_hash();
        self.hash = hash;
        let tick = t + 1;
        if let Some(j) = &mut self.journal
            && j.tick(tick, hash, &given).is_err()
        {
            self.journal = None;
        }
        self.recorded.push(RecordedTick { tick, hash, events: given });
        let w = &self.built.sim.world;
        let counts = tick_counts(w);
        let spent = w.resource::<PhaseClock>().spent;
        let mut cost = TickCost { tick, ..Default::default() };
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
    /// times `speed`, whatever the frame rate, at most [`MAX_TICKS_PER_FRAME`] a call.
    /// Returns the ticks run and the fraction (0..1) of the next tick already elapsed.
    pub fn advance(&mut self, dt: f64) -> (u32, f32) {
        if !self.playing {
            self.accumulator = 0.0;
            return (0, 0.0);
        }
        let step =
            1.0 / (self.loaded.scenario.tick_rate.max(1) as f64 * self.speed.max(0.01) as f64);
        self.accumulator = (self.accumulator + dt.max(0.0)).min(step * MAX_TICKS_PER_FRAME as f64);
        let mut n = 0;
        while self.accumulator >= step && n < MAX_TICKS_PER_FRAME {
            self.accumulator -= step;
            self.step();
            n += 1;
        }
        (n, (self.accumulator / step) as f32)
    }

    /// Back to the scenario's start (with the current configuration and seed); a new journal.
    pub fn reset(&mut self) -> Result<(), ScenarioError> {
        self.built = Self::build(&self.loaded, self.seed)?;
        if let Some(t) = &self.replay_timeline {
            self.built.timeline = t.clone();
        }
        self.next_scripted = 0;
        self.queued.clear();
        self.recorded.clear();
        self.costs.clear();
        self.last_spent = [Duration::ZERO; 7];
        self.accumulator = 0.0;
        self.config_changed_mid_run = false;
        self.hash = self.built.sim.state_hash();
        self.open_journal();
        Ok(())
    }

    /// Changes the seed and resets.
    pub fn set_seed(&mut self, seed: u64) -> Result<(), ScenarioError> {
        self.seed = seed;
        self.reset()
    }

    /// Replaces the scenario (a file edited on disk, a block placed) and re-runs the session
    /// up to the tick it had reached, with the same inputs: the picture follows the edit and
    /// the journal stays a faithful replay.
    pub fn replace_scenario(&mut self, loaded: LoadedScenario) -> Result<(), ScenarioError> {
        let inputs: Vec<RecordedTick> = std::mem::take(&mut self.recorded);
        let queued = std::mem::take(&mut self.queued);
        let old = std::mem::replace(&mut self.loaded, loaded);
        let seed_was_scenario = self.seed == old.scenario.seed;
        if seed_was_scenario {
            self.seed = self.loaded.scenario.seed;
        }
        if let Err(e) = self.reset() {
            self.loaded = old;
            self.recorded = inputs;
            self.queued = queued;
            return Err(e);
        }
        // The scenario's own events come from its timeline again; the user's come back as
        // queued inputs on their ticks.
        let scripted: Vec<(u64, SimEvent)> = self.built.timeline.clone();
        for rec in &inputs {
            let t = rec.tick - 1;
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
        self.queued = queued;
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
        use crate::scenario::{ConfigSections, Expectation, TimedEvent};
        let mut s = self.loaded.scenario.clone();
        s.seed = self.seed;
        s.config_file = None;
        s.config = Some(ConfigSections::all_of(&self.loaded.config));
        s.events = self
            .recorded
            .iter()
            .flat_map(|t| {
                t.events.iter().map(move |e| TimedEvent {
                    tick: t.tick - 1,
                    event: super::tools::to_scenario_event(e, &self.loaded.config),
                })
            })
            .collect();
        s.ticks = self.tick();
        s.expect = if self.config_changed_mid_run {
            Vec::new()
        } else {
            vec![Expectation::Hash { tick: self.tick(), hash: format!("{:#018x}", self.hash) }]
        };
        let text = ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default())
            .expect("scenarios serialise");
        format!("// Exported from a dentlab sandbox session ({} ticks).\n{text}\n", self.tick())
    }
}
