//! Undo and redo of the designer's actions in a sandbox session.
//!
//! An action is what one gesture of the designer did to the session's inputs:
//! - the events one tool click queued ([`Session::queue_action`]);
//! - a change of the configuration ([`Session::set_config`]): every change made until
//!   [`Session::close_action`] (the sandbox closes an action when no pointer button is held
//!   and no field has the keyboard, so one drag of a value, or one value typed, is one
//!   action), split where the run's changes meet a change of the start (at tick 0);
//! - a block placed on the scenario's start ([`Session::place_block`]).
//!
//! Undo takes the last action out of the session's inputs and re-runs to the tick the session
//! had reached. Events and tuning of the run: back to the action's first tick with
//! [`Session::jump_to`] (through the session's keyframes), then the ticks after it run again
//! with the inputs that remain, the user's events from [`Session::recorded`] and the tuning
//! from the session's list of changes, each tick journalled as it runs, so the journal replays
//! to what is on screen. A placed block, or a change of the start configuration, edits the
//! scenario's start and re-runs it with the same inputs ([`Session::replace_scenario`], a new
//! journal file as for any placed block). Redo puts the action back the same way. A new
//! action clears the redo list.
//!
//! Not actions: the scenario's (or a replay's) own events and configuration changes, Inspect,
//! play, step and jump (a jump back to tick `t` forgets the actions of the ticks after it),
//! saving and loading. Reset clears both lists (it asks first when work is unexported); opening
//! a file or a snapshot starts a new session with empty lists. At most [`MAX_HISTORY`] actions
//! are kept: past it, the oldest is forgotten.

use super::session::Session;
use crate::replay::RecordedTick;
use crate::scenario::{BlockSpec, ConfigSections};
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::*;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The most actions undo remembers (the oldest is forgotten past it).
pub const MAX_HISTORY: usize = 256;

/// What one action changed.
#[derive(Clone, Debug, PartialEq)]
pub enum Change {
    /// Events queued at tick `tick` (the ticks run so far), so they ran in tick `tick + 1`.
    Events {
        /// The tick they were queued at.
        tick: u64,
        /// The events, in order.
        events: Vec<SimEvent>,
    },
    /// Changes of the configuration during the run: the sections each wrote, with the tick it
    /// was made at (in force from the tick after it), in order.
    Tuning {
        /// `(tick, sections)` as the session's tuning list holds them.
        changes: Vec<(u64, ConfigSections)>,
    },
    /// A change of the start configuration, made at tick 0.
    Start {
        /// The start configuration before.
        before: Box<SimulationConfiguration>,
        /// The start configuration after.
        after: Box<SimulationConfiguration>,
    },
    /// A block added to a grid of the scenario's start.
    Place {
        /// The grid.
        grid: GridId,
        /// The block.
        spec: BlockSpec,
    },
}

/// The names of the configuration's sections, in file order.
const SECTIONS: [&str; 7] = [
    "cube_grid_deformation",
    "bone_deformation",
    "random_deformation",
    "explosion",
    "projectiles",
    "grid_impact_damage_settings",
    "blocks",
];

fn vec_text(v: glam::Vec3) -> String {
    format!("({:.2}, {:.2}, {:.2}) m", v.x, v.y, v.z)
}

fn cell_text(c: (i32, i32, i32)) -> String {
    format!("cell ({}, {}, {})", c.0, c.1, c.2)
}

/// One event as the status line names it (`destroy at cell (12, 8, 25)`).
pub fn event_text(e: &SimEvent) -> String {
    match e {
        SimEvent::Block(b) => {
            let what = match b.action {
                BlockAction::DestroyByDamage => "destroy".to_string(),
                BlockAction::Remove => "remove".to_string(),
                BlockAction::Grind(a) => format!("grind {a}"),
                BlockAction::Damage(a) => format!("damage {a}"),
                BlockAction::Repair(f) => format!("repair {:.0} %", f * 100.0),
            };
            format!("{what} at {}", cell_text((b.cell.x, b.cell.y, b.cell.z)))
        }
        SimEvent::Explosion(x) => format!("explosion at {}", vec_text(x.centre_m)),
        SimEvent::Impact(i) => format!("impact at {}", vec_text(i.point_m)),
        SimEvent::FireProjectile(f) => format!("shot from {}", vec_text(f.origin_m)),
        SimEvent::ThrowImpactor(t) => format!("throw from {}", vec_text(t.origin_m)),
    }
}

fn sections_text<'a>(all: impl IntoIterator<Item = &'a ConfigSections>) -> String {
    let all: Vec<&ConfigSections> = all.into_iter().collect();
    let names: Vec<&str> =
        SECTIONS.iter().copied().filter(|n| all.iter().any(|s| s.gives(n))).collect();
    if names.is_empty() { "nothing".into() } else { names.join(", ") }
}

impl Change {
    /// What the action was, as the Undo and Redo buttons and the status line say it:
    /// `destroy at cell (12, 8, 25) on tick 42` (the tick it ran in), `tuning of
    /// bone_deformation from tick 43`, `tuning of explosion of the start`, `place Armor at
    /// cell (3, 0, 1)`.
    pub fn text(&self) -> String {
        match self {
            Change::Events { tick, events } => {
                let first = events.first().map_or_else(|| "no event".into(), event_text);
                let more = match events.len() {
                    0 | 1 => String::new(),
                    n => format!(" and {} more", n - 1),
                };
                format!("{first}{more} on tick {}", tick + 1)
            }
            Change::Tuning { changes } => {
                let what = sections_text(changes.iter().map(|(_, s)| s));
                let first = changes.first().map_or(0, |c| c.0) + 1;
                let last = changes.last().map_or(0, |c| c.0) + 1;
                if first == last {
                    format!("tuning of {what} from tick {first}")
                } else {
                    format!("tuning of {what} from ticks {first} to {last}")
                }
            }
            Change::Start { before, after } => {
                format!(
                    "tuning of {} of the start",
                    sections_text([&ConfigSections::changed(before, after)])
                )
            }
            Change::Place { spec, .. } => match spec {
                BlockSpec::Block { kind, at, .. } => format!("place {kind} at {}", cell_text(*at)),
                _ => "place blocks".into(),
            },
        }
    }

    /// The first tick of the run the action touches (`None`: it is in the scenario's start).
    fn first_tick(&self) -> Option<u64> {
        match self {
            Change::Events { tick, .. } => Some(*tick),
            Change::Tuning { changes } => changes.iter().map(|c| c.0).min(),
            Change::Start { .. } | Change::Place { .. } => None,
        }
    }

    /// The action with what it did at tick `tick` or later taken out (a jump back to `tick`
    /// dropped those ticks); `None` when nothing is left.
    fn before_tick(self, tick: u64) -> Option<Change> {
        match self {
            Change::Events { tick: t, .. } if t >= tick => None,
            Change::Tuning { mut changes } => {
                changes.retain(|c| c.0 < tick);
                (!changes.is_empty()).then_some(Change::Tuning { changes })
            }
            other => Some(other),
        }
    }
}

/// The session's undo and redo lists.
#[derive(Clone, Debug, Default)]
pub struct History {
    undo: VecDeque<Change>,
    redo: Vec<Change>,
    /// Whether the last action may take more configuration changes (see
    /// [`Session::close_action`]).
    open: bool,
}

impl History {
    /// Actions that can be undone, oldest first.
    pub fn undo_list(&self) -> impl Iterator<Item = &Change> {
        self.undo.iter()
    }

    /// Actions that can be redone, the next one last.
    pub fn redo_list(&self) -> &[Change] {
        &self.redo
    }

    /// Forgets both lists.
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Records a new action: the redo list is cleared, the oldest action forgotten past
    /// [`MAX_HISTORY`].
    fn push(&mut self, change: Change, open: bool) {
        self.redo.clear();
        self.undo.push_back(change);
        while self.undo.len() > MAX_HISTORY {
            self.undo.pop_front();
        }
        self.open = open;
    }

    /// Records a configuration change, into the open tuning action of its kind if there is one.
    fn tuned(&mut self, change: Change) {
        if self.open {
            match (self.undo.back_mut(), change) {
                (Some(Change::Tuning { changes }), Change::Tuning { changes: more }) => {
                    changes.extend(more);
                    self.redo.clear();
                    return;
                }
                (Some(Change::Start { after, .. }), Change::Start { after: now, .. }) => {
                    *after = now;
                    self.redo.clear();
                    return;
                }
                (_, change) => return self.push(change, true),
            }
        }
        self.push(change, true);
    }

    /// After a jump back to `tick`: the actions of the ticks dropped are forgotten.
    pub(super) fn forget_from(&mut self, tick: u64) {
        self.undo = std::mem::take(&mut self.undo)
            .into_iter()
            .filter_map(|c| c.before_tick(tick))
            .collect();
        self.redo = std::mem::take(&mut self.redo)
            .into_iter()
            .filter_map(|c| c.before_tick(tick))
            .collect();
        self.open = false;
    }
}

/// What an undo or redo did, for the status line.
#[derive(Clone, Debug, PartialEq)]
pub struct UndoReport {
    /// Whether it was a redo.
    pub redo: bool,
    /// The action ([`Change::text`]).
    pub what: String,
    /// Ticks simulated to get back to the tick the session had reached (the way back from a
    /// keyframe and the ticks run again).
    pub simulated: u64,
    /// Wall time it took.
    pub took: Duration,
}

impl UndoReport {
    /// `undid destroy at cell (12, 8, 25) on tick 42; 12 ticks re-run in 3 ms`.
    pub fn text(&self) -> String {
        format!(
            "{} {}; {} tick{} re-run in {} ms",
            if self.redo { "redid" } else { "undid" },
            self.what,
            self.simulated,
            if self.simulated == 1 { "" } else { "s" },
            self.took.as_millis()
        )
    }
}

/// The user's inputs of the run from one tick on: what a re-run from there feeds again.
struct Inputs {
    /// The tick they start at.
    from: u64,
    /// The user's events of each tick run from `from` on (`[0]`: queued at `from`).
    events: Vec<Vec<SimEvent>>,
    /// Events queued for the next tick.
    queued: Vec<SimEvent>,
    /// Tuning made at `from` or later, `(tick, sections)`, in order.
    tuned: Vec<(u64, ConfigSections)>,
}

impl Inputs {
    /// The events of tick `tick` (queued at it), the queued ones when it is the tick reached.
    fn events_of(&mut self, tick: u64) -> Option<&mut Vec<SimEvent>> {
        let i = usize::try_from(tick.checked_sub(self.from)?).ok()?;
        if i == self.events.len() { Some(&mut self.queued) } else { self.events.get_mut(i) }
    }
}

/// Takes the last run of `run` out of `v`; whether it was there.
fn remove_last_run<T: PartialEq>(v: &mut Vec<T>, run: &[T]) -> bool {
    if run.is_empty() || run.len() > v.len() {
        return run.is_empty();
    }
    match (0..=v.len() - run.len()).rev().find(|&i| v[i..i + run.len()] == *run) {
        Some(i) => {
            v.drain(i..i + run.len());
            true
        }
        None => false,
    }
}

impl Session {
    /// The undo and redo lists.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Queues `events` for the next tick as one action of the designer (one tool click): undo
    /// takes them all out again.
    pub fn queue_action(&mut self, events: Vec<SimEvent>) {
        if events.is_empty() {
            return;
        }
        let tick = self.tick();
        for e in &events {
            self.queue(e.clone());
        }
        self.history.push(Change::Events { tick, events }, false);
    }

    /// Adds `spec` to grid `grid` of the scenario's start and re-runs the session to the tick
    /// it had reached ([`Self::replace_scenario`]), as an action undo takes back.
    ///
    /// # Errors
    /// No such grid in the scenario, or the scenario cannot be built with the block (nothing
    /// changes then).
    pub fn place_block(&mut self, grid: GridId, spec: BlockSpec) -> Result<(), String> {
        let l = super::tools::with_block(&self.loaded, grid, spec.clone())
            .ok_or_else(|| format!("no grid {} in the scenario", grid.0))?;
        let (playing, play_on) = (self.playing, self.play_on);
        self.replace_scenario(l).map_err(|e| e.to_string())?;
        (self.playing, self.play_on) = (playing, play_on);
        self.history.push(Change::Place { grid, spec }, false);
        Ok(())
    }

    /// Ends the action the configuration changes go into: the next change is a new action.
    /// Every other action, undo and redo end it too.
    pub fn close_action(&mut self) {
        self.history.open = false;
    }

    /// Records a change of configuration [`Self::set_config`] made: the start's when the
    /// session was at tick 0, else the tuning entries it added from `tuned_before` on.
    pub(super) fn record_tuning(&mut self, before: SimulationConfiguration, tuned_before: usize) {
        let change = if self.tuned.len() > tuned_before {
            Change::Tuning { changes: self.tuned[tuned_before..].to_vec() }
        } else {
            Change::Start { before: Box::new(before), after: Box::new(self.config().clone()) }
        };
        self.history.tuned(change);
    }

    /// What Undo would undo ([`Change::text`]).
    pub fn next_undo(&self) -> Option<String> {
        self.history.undo.back().map(Change::text)
    }

    /// What Redo would redo ([`Change::text`]).
    pub fn next_redo(&self) -> Option<String> {
        self.history.redo.last().map(Change::text)
    }

    /// Takes the last action back and re-runs to the tick reached (see the module's
    /// documentation). Playing goes on if it was.
    ///
    /// # Errors
    /// `nothing to undo`, or why the re-run failed (nothing changes then: the action stays).
    pub fn undo(&mut self) -> Result<UndoReport, String> {
        let change = self.history.undo.back().cloned().ok_or("nothing to undo")?;
        let report = self.redo_or_undo(&change, false)?;
        self.history.undo.pop_back();
        self.history.redo.push(change);
        Ok(report)
    }

    /// Puts the last action undone back and re-runs to the tick reached.
    ///
    /// # Errors
    /// `nothing to redo`, or why the re-run failed (nothing changes then).
    pub fn redo(&mut self) -> Result<UndoReport, String> {
        let change = self.history.redo.last().cloned().ok_or("nothing to redo")?;
        let report = self.redo_or_undo(&change, true)?;
        self.history.redo.pop();
        self.history.undo.push_back(change);
        Ok(report)
    }

    fn redo_or_undo(&mut self, change: &Change, redo: bool) -> Result<UndoReport, String> {
        let started = Instant::now();
        let (playing, play_on) = (self.playing, self.play_on);
        self.history.open = false;
        let simulated = match change {
            Change::Events { tick, events } if *tick == self.tick() => {
                // Still queued: nothing has run with them.
                if redo {
                    self.queued.extend(events.iter().cloned());
                } else if !remove_last_run(&mut self.queued, events) {
                    return Err(format!("tick {} no longer has those events", tick + 1));
                }
                0
            }
            Change::Events { tick, events } => {
                let mut inputs = self.user_inputs(*tick);
                let at = inputs.events_of(*tick).ok_or("the tick of that action is gone")?;
                if redo {
                    at.extend(events.iter().cloned());
                } else if !remove_last_run(at, events) {
                    return Err(format!("tick {} no longer has those events", tick + 1));
                }
                self.rerun(inputs)?
            }
            Change::Tuning { changes } => {
                let from = change.first_tick().unwrap_or(0);
                let mut inputs = self.user_inputs(from);
                if redo {
                    inputs.tuned.extend(changes.iter().cloned());
                    inputs.tuned.sort_by_key(|c| c.0);
                } else {
                    for c in changes.iter().rev() {
                        if let Some(i) = inputs.tuned.iter().rposition(|x| x == c) {
                            inputs.tuned.remove(i);
                        }
                    }
                }
                self.rerun(inputs)?
            }
            Change::Start { before, after } => {
                let (from, to) = if redo { (before, after) } else { (after, before) };
                let mut l = self.loaded.clone();
                ConfigSections::changed(from, to).apply(&mut l.config);
                if self.tick() == 0 {
                    self.apply_config(l.config).map_err(|e| e.to_string())?;
                    0
                } else {
                    self.replace_scenario(l).map_err(|e| e.to_string())?;
                    self.tick()
                }
            }
            Change::Place { grid, spec } => {
                let mut l = self.loaded.clone();
                let g = l
                    .scenario
                    .grids
                    .iter_mut()
                    .find(|g| g.id == grid.0)
                    .ok_or_else(|| format!("no grid {} in the scenario", grid.0))?;
                if redo {
                    g.blocks.push(spec.clone());
                } else {
                    let i = g
                        .blocks
                        .iter()
                        .rposition(|b| b == spec)
                        .ok_or("the scenario no longer has that block")?;
                    g.blocks.remove(i);
                }
                self.replace_scenario(l).map_err(|e| e.to_string())?;
                self.tick()
            }
        };
        (self.playing, self.play_on) = (playing, play_on);
        Ok(UndoReport { redo, what: change.text(), simulated, took: started.elapsed() })
    }

    /// The user's inputs from tick `from` on: the events of each recorded tick after the
    /// scenario's own (which come first, from its timeline), the queued ones, and the tuning.
    fn user_inputs(&self, from: u64) -> Inputs {
        let tl = &self.built.timeline;
        // Recorded ticks are 1-based; a session started from a snapshot records from there.
        let first = self.recorded.partition_point(|r| r.tick <= from);
        let events = self.recorded[first..]
            .iter()
            .map(|r: &RecordedTick| {
                let t = r.tick - 1;
                let scripted = tl.partition_point(|e| e.0 <= t) - tl.partition_point(|e| e.0 < t);
                r.events.get(scripted.min(r.events.len())..).unwrap_or_default().to_vec()
            })
            .collect();
        let tuned = self.tuned.iter().filter(|c| c.0 >= from).cloned().collect();
        Inputs { from, events, queued: self.queued.clone(), tuned }
    }

    /// Goes back to `inputs.from` and runs to the tick reached again with `inputs`; the ticks
    /// simulated. The lists of actions stay as they are (the jump is not the designer's).
    fn rerun(&mut self, inputs: Inputs) -> Result<u64, String> {
        let now = self.tick();
        let history = std::mem::take(&mut self.history);
        let jumped = self.jump_to(inputs.from);
        self.history = history;
        let simulated_back = jumped?.simulated;
        for (i, events) in inputs.events.into_iter().enumerate() {
            let t = inputs.from + i as u64;
            for (_, sections) in inputs.tuned.iter().filter(|c| c.0 == t) {
                self.retune(sections);
            }
            for e in events {
                self.queue(e);
            }
            self.step();
        }
        for (_, sections) in inputs.tuned.iter().filter(|c| c.0 >= now) {
            self.retune(sections);
        }
        self.queued = inputs.queued;
        Ok(simulated_back + (now - inputs.from))
    }
}
