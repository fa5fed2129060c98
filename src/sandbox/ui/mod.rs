//! The sandbox's panels and input handling: everything but the GPU. [`SandboxUi::show`] draws
//! the whole window into a `Ui` given the viewport's texture (if any), so tests drive it with
//! synthetic input and no GPU at all.

use super::calibration::{SheetEntry, measure, proposed_table};
use super::session::Session;
use super::tools::{Tool, ToolAction, ToolParams, act, with_block};
use super::view::{Hit, OrbitCamera, nearest_bone, pick, project, ray_through};
use crate::render::View;
use crate::render::renderer::world_bounds_m;
use dentlab_components::config::{
    CORNER_TABLE_KEYS, CubeGridDeformationConfiguration, SimulationConfiguration,
};
use dentlab_systems::impact::{ImpactResponse, impact_response};
use dentlab_systems::prelude::*;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::{IVec3, Vec3};
use std::path::PathBuf;
use std::time::SystemTime;

/// The right panel's tabs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tab {
    /// Live tuning of the configuration.
    #[default]
    Tuning,
    /// The calibration sheet.
    Calibration,
    /// A bone's offset and causes, and the per-trigger costs.
    Inspect,
    /// A/B compare.
    Compare,
    /// Keys and mouse.
    Help,
}

impl Tab {
    /// Every tab with its label.
    pub const ALL: [(Tab, &'static str); 5] = [
        (Tab::Tuning, "Tuning"),
        (Tab::Calibration, "Calibration"),
        (Tab::Inspect, "Inspect"),
        (Tab::Compare, "A/B"),
        (Tab::Help, "Help"),
    ];
}

/// Where the last frame put the panels, in points (what tests measure).
#[derive(Clone, Debug, PartialEq)]
pub struct PanelRects {
    /// The tool panel (left).
    pub tools: Rect,
    /// The tabbed panel (right).
    pub tabs: Rect,
    /// The viewport: the space between the panels.
    pub viewport: Rect,
    /// The heatmap legend, in the tool panel (heatmap view only).
    pub legend: Option<Rect>,
    /// Every plot drawn, by its id.
    pub plots: Vec<(String, Rect)>,
}

impl Default for PanelRects {
    fn default() -> Self {
        Self {
            tools: Rect::NOTHING,
            tabs: Rect::NOTHING,
            viewport: Rect::NOTHING,
            legend: None,
            plots: Vec::new(),
        }
    }
}

/// The tool panel's width at the start, in points (resizable by its edge; whatever it shows
/// scrolls and wraps inside it rather than widening it).
pub const TOOLS_WIDTH: f32 = 250.0;

/// The tabbed panel's width at the start, in points (as [`TOOLS_WIDTH`]).
pub const TABS_WIDTH: f32 = 380.0;

/// How the heatmap colours |offset|: blue at 0 m, red at the scale's full value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HeatScale {
    /// Red at the largest offset now (at least 1 cm): the scale follows the hull.
    #[default]
    Auto,
    /// Red at the configuration's `MaxBoneOffset`: pictures of different ticks and runs
    /// compare colour for colour.
    MaxBoneOffset,
    /// Red at a length the designer types, in metres ([`SandboxUi::heat_typed`]).
    Typed,
}

impl HeatScale {
    /// Every choice with its label in the legend's menu.
    pub const ALL: [(HeatScale, &'static str); 3] = [
        (HeatScale::Auto, "auto"),
        (HeatScale::MaxBoneOffset, "0 … MaxBoneOffset"),
        (HeatScale::Typed, "typed (m)"),
    ];

    /// The menu label.
    pub fn label(self) -> &'static str {
        Self::ALL.iter().find(|(c, _)| *c == self).map_or("", |(_, l)| l)
    }
}

/// A/B compare: the same inputs under configuration B.
pub struct Compare {
    /// Configuration B.
    pub config: SimulationConfiguration,
    /// The B session, re-run to A's tick.
    pub session: Option<Session>,
    /// Per bone (position in A, |A − B| in metres), largest first.
    pub deltas: Vec<(Vec3, f32)>,
    /// Side by side pictures instead of the delta overlay.
    pub side_by_side: bool,
    /// Bumped whenever B is re-run (a new world: its renderer must forget the old one).
    pub generation: u64,
    /// A's [`SandboxUi::generation`] B was last re-run for: A's world rebuilt since (a reset,
    /// a jump, a placed block, a reload) re-runs B.
    pub of_generation: u64,
}

/// What the GPU layer is asked to do after the frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requests {
    /// Write a screenshot of the viewport to this file.
    pub screenshot: Option<PathBuf>,
    /// Render the calibration sheet.
    pub calibration_sheet: bool,
    /// The scenario or blocks changed: rebuild GPU state.
    pub rebuild: bool,
    /// Close the window (the designer quit, or confirmed quitting).
    pub quit: bool,
}

/// An action that drops work not exported, waiting for the designer to confirm it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Confirm {
    /// Reset to the scenario's start.
    Reset,
    /// Quit the sandbox.
    Quit,
}

/// The sandbox, minus the GPU.
pub struct SandboxUi {
    /// The running session (A).
    pub session: Session,
    /// The current tool.
    pub tool: Tool,
    /// Its parameters.
    pub params: ToolParams,
    /// The camera.
    pub orbit: OrbitCamera,
    /// How faces are coloured.
    pub view: View,
    /// The configuration as the panels edit it; applied to the session when valid.
    pub draft: SimulationConfiguration,
    /// Why the draft is not applied (validation), if so.
    pub draft_error: Option<String>,
    /// The live configuration the draft started from: when the live one changes otherwise
    /// (a scenario's `Configure` event, a replay's change), the draft follows it.
    draft_of: SimulationConfiguration,
    /// The bone inspected.
    pub inspected: Option<(GridId, IVec3)>,
    /// The right panel's tab.
    pub tab: Tab,
    /// The last thing that happened, for the status bar.
    pub status: String,
    /// Where the cursor points.
    pub hover: Option<Hit>,
    /// The configuration file (save/load, reloaded when edited on disk).
    pub config_path: String,
    /// The snapshot file Save state writes and Load state reads.
    pub state_path: String,
    config_mtime: Option<SystemTime>,
    /// The scenario file the session came from (reloaded when edited on disk).
    pub scenario_path: Option<PathBuf>,
    scenario_mtime: Option<SystemTime>,
    last_poll: f64,
    /// The calibration sheet's numbers under the current configuration.
    pub sheet: Vec<SheetEntry>,
    sheet_of: Option<SimulationConfiguration>,
    sheet_asked: bool,
    /// A/B compare.
    pub compare: Option<Compare>,
    /// What the GPU layer should do.
    pub requests: Requests,
    /// The seed field.
    pub seed_field: u64,
    /// Bumped whenever the world is rebuilt (the renderer must forget what it uploaded).
    pub generation: u64,
    /// Where the picture stands between the tick before the last (0) and the last (1): the
    /// fraction of the next tick elapsed at the last frame while playing, 1 when paused.
    pub tick_fraction: f32,
    /// Where screenshots and the game-form table go (the sessions folder unless the designer
    /// types another); exports go beside the journal when there is one, else here too.
    pub files_dir: String,
    /// The timeline's tick field (Jump goes there).
    pub jump_field: u64,
    /// Whether the designer changed the session (a tool, tuning, a placed block) since it
    /// started or was last exported or saved: Reset and quitting ask first while it is.
    pub unexported: bool,
    /// The question being asked, if any.
    pub confirm: Option<Confirm>,
    /// Where the last frame put the panels.
    pub layout: PanelRects,
    /// The heatmap's full scale in metres (the largest offset, at least 1 cm), kept while the
    /// heatmap view is on.
    pub heat_scale_m: Option<f32>,
    /// The (world generation, tick) [`Self::heat_scale_m`] was measured at: measured again
    /// only when either changes (it reads every bone).
    heat_scale_of: Option<(u64, u64)>,
    /// How the heatmap is scaled (the legend's menu).
    pub heat_scale_choice: HeatScale,
    /// The typed full scale, metres, as typed ([`HeatScale::Typed`]).
    pub heat_typed: String,
    /// The last typed full scale that was a length above 0, metres.
    pub heat_typed_m: f32,
}

impl SandboxUi {
    /// A sandbox over `session`, its camera from the scenario's (or framing the grid).
    pub fn new(mut session: Session, scenario_path: Option<PathBuf>) -> Self {
        let bounds = world_bounds_m(&mut session.built.sim.world);
        let cam = crate::render::headless::resolve_camera(&session.loaded, bounds, None, None);
        let draft = session.config().clone();
        let params = ToolParams::from_config(&draft);
        let seed_field = session.seed;
        let scenario_mtime = scenario_path.as_deref().and_then(mtime);
        Self {
            session,
            tool: Tool::Destroy,
            params,
            orbit: OrbitCamera::from_camera(&cam),
            view: View::Shaded,
            draft_of: draft.clone(),
            draft,
            draft_error: None,
            inspected: None,
            tab: Tab::Tuning,
            status: "ready: pick a tool, click the hull; Space plays, F1 for help".into(),
            hover: None,
            config_path: "dentlab-config.ron".into(),
            state_path: "dentlab-state.snap".into(),
            config_mtime: None,
            scenario_path,
            scenario_mtime,
            last_poll: 0.0,
            sheet: Vec::new(),
            sheet_of: None,
            sheet_asked: false,
            compare: None,
            requests: Requests::default(),
            seed_field,
            generation: 0,
            tick_fraction: 1.0,
            files_dir: ".".into(),
            jump_field: 0,
            unexported: false,
            confirm: None,
            layout: PanelRects::default(),
            heat_scale_m: None,
            heat_scale_of: None,
            heat_scale_choice: HeatScale::Auto,
            heat_typed: "0.25".into(),
            heat_typed_m: 0.25,
        }
    }

    /// Does what a click with the current tool on `hit` does.
    pub fn click(&mut self, hit: &Hit) {
        if self.tool != Tool::Inspect {
            self.unexported = true;
        }
        let eye = self.orbit.camera().eye;
        match act(self.tool, &self.params, hit, eye, self.session.config()) {
            ToolAction::Events(events) => {
                let n = events.len();
                self.session.measure_next(self.tool, hit.grid, hit.cell);
                for e in events {
                    self.session.queue(e);
                }
                self.status = format!(
                    "{}: {n} event(s) for tick {} at cell {}",
                    self.tool.label(),
                    self.session.tick() + 1,
                    cell_text(hit.cell)
                );
                if !self.session.playing {
                    // Paused, a click still shows its effect: one tick runs.
                    self.session.step();
                    self.show_effect();
                }
            }
            ToolAction::Place(spec) => match with_block(&self.session.loaded, hit.grid, spec) {
                Some(l) => match self.session.replace_scenario(l) {
                    Ok(()) => {
                        self.generation += 1;
                        self.requests.rebuild = true;
                        self.status = "placed a block (the scenario's start now has it)".into();
                    }
                    Err(e) => self.status = format!("cannot place: {e}"),
                },
                None => self.status = "no such grid in the scenario".into(),
            },
            ToolAction::Inspect(g, b) => {
                self.inspected = Some((g, b));
                self.tab = Tab::Inspect;
                self.status = format!("inspecting bone {} of grid {}", bone_text(b), g.0);
            }
            ToolAction::Refused(why) => self.status = why,
            ToolAction::None => {}
        }
    }

    /// Puts what the last tool action did on the status line, once a tick has measured it
    /// (see [`Session::measure_next`]).
    pub fn show_effect(&mut self) {
        if let Some(e) = self.session.take_effect() {
            self.status = e.text();
        }
    }

    /// Per-frame logic: runs ticks for `dt` seconds, applies the draft, polls files.
    pub fn logic(&mut self, dt: f64, now: f64) {
        self.logic_with(dt, now, |_| {});
    }

    /// [`Self::logic`], calling `after_tick` with the world after every tick played (the
    /// window syncs its renderer there, for the picture's interpolation between ticks).
    pub fn logic_with(
        &mut self,
        dt: f64,
        now: f64,
        mut after_tick: impl FnMut(&mut bevy_ecs::world::World),
    ) {
        self.apply_draft();
        let (_, alpha) = self.session.advance_with(dt, |s| after_tick(&mut s.built.sim.world));
        self.tick_fraction = alpha;
        self.show_effect();
        if self.session.take_stopped() {
            let end = self.session.end_tick();
            self.status = format!(
                "stopped at tick {end}, the scenario's end (ticks: {end}); press Play to play on"
            );
        }
        if now - self.last_poll >= 1.0 {
            self.last_poll = now;
            self.poll_files();
        }
        if self.compare.as_ref().is_some_and(|c| {
            c.of_generation != self.generation
                || c.session.as_ref().is_some_and(|b| b.tick() > self.session.tick())
        }) {
            // A's world was rebuilt (reset, jump, placed block, reload) or went back: B is
            // re-run to A's tick, so the bone diff and the hashes are of the same ticks.
            self.rerun_compare();
        }
        if let Some(c) = &mut self.compare
            && let Some(b) = &mut c.session
            && b.tick() < self.session.tick()
        {
            // B follows A: the same inputs, tick by tick.
            let start = b.tick() as usize;
            for rec in &self.session.recorded[start..] {
                for e in &rec.events {
                    b.queue(e.clone());
                }
                b.step_without_timeline();
            }
            c.deltas = deltas(&mut self.session, b);
        }
    }

    fn apply_draft(&mut self) {
        if *self.session.config() != self.draft_of {
            // Changed under the draft, not by it: the draft follows (it would undo it).
            let live = self.session.config().clone();
            if live.blocks != self.draft_of.blocks {
                self.requests.rebuild = true;
            }
            self.draft = live.clone();
            self.draft_of = live;
            self.draft_error = None;
            return;
        }
        if self.draft == *self.session.config() {
            self.draft_error = None;
            return;
        }
        match self.draft.validate() {
            Ok(()) => {
                let blocks_changed = self.draft.blocks != self.session.config().blocks;
                match self.session.set_config(self.draft.clone()) {
                    Ok(()) => {
                        self.unexported = true;
                        self.draft_of = self.draft.clone();
                        self.draft_error = None;
                        if blocks_changed {
                            self.requests.rebuild = true;
                        }
                    }
                    // A change the running world cannot take (block types moved): shown, and
                    // the draft kept for the user to fix or reset.
                    Err(e) => self.draft_error = Some(issues_text(&e)),
                }
            }
            Err(e) => self.draft_error = Some(issues_text(&e)),
        }
    }

    fn poll_files(&mut self) {
        if !self.config_path.is_empty() {
            let p = PathBuf::from(&self.config_path);
            let m = mtime(&p);
            if m.is_some() && self.config_mtime.is_some() && m != self.config_mtime {
                self.load_config();
            }
            self.config_mtime = m;
        }
        if let Some(p) = self.scenario_path.clone() {
            let m = mtime(&p);
            if m.is_some() && m != self.scenario_mtime {
                self.scenario_mtime = m;
                match crate::scenario::load_scenario(&p) {
                    Ok(l) => {
                        self.draft = l.config.clone();
                        match self.session.replace_scenario(l) {
                            Ok(()) => {
                                // The file's configuration, then the session's changes again.
                                self.draft = self.session.config().clone();
                                self.generation += 1;
                                self.requests.rebuild = true;
                                self.status = format!(
                                    "reloaded {} (re-ran to tick {})",
                                    p.display(),
                                    self.session.tick()
                                );
                            }
                            Err(e) => self.status = format!("reload failed: {e}"),
                        }
                    }
                    Err(e) => self.status = format!("reload failed: {e}"),
                }
            }
        }
    }

    /// Saves the live configuration to [`Self::config_path`] (RON).
    pub fn save_config(&mut self) {
        let p = PathBuf::from(&self.config_path);
        match crate::output::write_atomic(&p, self.session.config().to_ron_string().as_bytes()) {
            Ok(()) => {
                self.config_mtime = mtime(&p);
                self.status = format!("configuration saved to {}", p.display());
            }
            Err(e) => self.status = format!("save failed: {e}"),
        }
    }

    /// Loads [`Self::config_path`] into the draft (applied from the next tick).
    pub fn load_config(&mut self) {
        let p = PathBuf::from(&self.config_path);
        // Bounded like every other input: a device or a huge file is refused, not read.
        match crate::scenario::load_config(&p) {
            Ok(c) => {
                self.draft = c;
                self.config_mtime = mtime(&p);
                self.status = format!("configuration loaded from {}", p.display());
            }
            Err(e) => self.status = format!("load failed: {e}"),
        }
    }

    /// Saves the whole simulation state now to [`Self::state_path`] (a snapshot, written
    /// atomically).
    pub fn save_state(&mut self) {
        let p = PathBuf::from(&self.state_path);
        let snap = crate::snapshot::Snapshot::capture(&mut self.session.built.sim);
        match crate::snapshot::save_state(&p, &snap) {
            Ok(n) => {
                // The dented world is kept: nothing to ask about before Reset or quitting.
                self.unexported = false;
                self.status =
                    format!("state at tick {} saved to {} ({n} bytes)", snap.tick, p.display())
            }
            Err(e) => self.status = format!("save state failed: {e}"),
        }
    }

    /// Loads the snapshot [`Self::state_path`] as the session (Reset goes back to it; not
    /// journalled). A file that is not a valid snapshot changes nothing.
    pub fn load_state(&mut self) {
        let p = PathBuf::from(&self.state_path);
        match self.session.load_state(&p) {
            Ok(()) => {
                self.generation += 1;
                self.requests.rebuild = true;
                self.compare = None;
                self.draft = self.session.config().clone();
                self.draft_of = self.draft.clone();
                self.draft_error = None;
                self.status = format!(
                    "state at tick {} loaded from {} (not journalled)",
                    self.session.tick(),
                    p.display()
                );
            }
            Err(e) => self.status = format!("load state failed: {e}"),
        }
    }

    /// Reset as the designer asks for it (button or R): at once when nothing is unexported,
    /// else after a question.
    pub fn ask_reset(&mut self) {
        if self.unexported {
            self.confirm = Some(Confirm::Reset);
        } else {
            self.reset();
        }
    }

    /// Quit as the designer asks for it (Ctrl+Q or the window's close button): at once when
    /// nothing is unexported, else after a question. Returns whether to close now.
    pub fn ask_quit(&mut self) -> bool {
        if self.unexported {
            self.confirm = Some(Confirm::Quit);
            false
        } else {
            true
        }
    }

    /// The question of [`Self::confirm`], answered by its buttons.
    fn confirm_ui(&mut self, ctx: &egui::Context) {
        let Some(what) = self.confirm else { return };
        let (title, text, yes) = match what {
            Confirm::Reset => (
                "Reset?",
                "Reset drops what was done since the start (the journal keeps it; Export \
                 writes it as a scenario).",
                "Reset",
            ),
            Confirm::Quit => (
                "Quit?",
                "This session has changes not exported (the journal keeps them; Export writes \
                 them as a scenario).",
                "Quit",
            ),
        };
        egui::Window::new(title).collapsible(false).resizable(false).show(ctx, |ui| {
            ui.label(text);
            ui.horizontal(|ui| {
                if ui.button("Export first").clicked() {
                    self.export();
                    self.confirm = None;
                }
                if ui.button(yes).clicked() {
                    self.confirm = None;
                    match what {
                        Confirm::Reset => {
                            self.reset();
                            self.unexported = false;
                        }
                        Confirm::Quit => self.requests.quit = true,
                    }
                }
                if ui.button("Cancel").clicked() {
                    self.confirm = None;
                }
            });
        });
    }

    /// Back to the scenario's start.
    pub fn reset(&mut self) {
        match self.session.reset() {
            Ok(()) => {
                self.generation += 1;
                self.requests.rebuild = true;
                // B starts over with A (its hashes and bone diff at tick 0, then following).
                self.rerun_compare();
                self.status = format!(
                    "reset to tick 0; journal {}",
                    self.session
                        .current_journal()
                        .map(|p| p.display().to_string())
                        .unwrap_or("off".into())
                );
            }
            Err(e) => self.status = format!("reset failed: {e}"),
        }
    }

    /// Jumps the session to [`Self::jump_field`]'s tick of this run (`Session::jump_to`).
    pub fn jump(&mut self) {
        match self.session.jump_to(self.jump_field) {
            Ok(r) => {
                self.generation += 1;
                self.requests.rebuild = true;
                self.status = format!(
                    "at tick {} (from tick {}, {} ticks simulated); the ticks after it are gone",
                    r.tick, r.from, r.simulated
                );
            }
            Err(e) => self.status = format!("jump failed: {e}"),
        }
    }

    /// Writes the session as a scenario file beside the journal (or in the current folder).
    pub fn export(&mut self) -> Option<PathBuf> {
        let dir = self
            .session
            .current_journal()
            .and_then(|p| p.parent().map(|d| d.to_path_buf()))
            .unwrap_or_else(|| self.files_folder());
        let stem = format!("session-tick{}", self.session.tick());
        let path = super::files::unique_path(&dir, &stem, "ron");
        match crate::output::write_atomic(&path, self.session.export_scenario().as_bytes()) {
            Ok(()) => {
                self.unexported = false;
                self.status = format!("exported the session as {}", path.display());
                Some(path)
            }
            Err(e) => {
                self.status = format!("export failed: {e}");
                None
            }
        }
    }

    /// Starts A/B compare with B = the configuration now, then lets the designer change A.
    pub fn start_compare(&mut self) {
        self.compare = Some(Compare {
            config: self.session.config().clone(),
            session: None,
            deltas: Vec::new(),
            side_by_side: false,
            generation: 0,
            of_generation: self.generation,
        });
        self.rerun_compare();
    }

    /// Re-runs B from the start to A's tick with A's inputs.
    pub fn rerun_compare(&mut self) {
        let Some(c) = &mut self.compare else { return };
        let mut l = self.session.loaded.clone();
        l.config = c.config.clone();
        l.scenario.events.clear();
        match Session::new(l, Some(self.session.seed), None) {
            Ok(mut b) => {
                for rec in self.session.recorded.clone() {
                    for e in &rec.events {
                        b.queue(e.clone());
                    }
                    b.step_without_timeline();
                }
                c.deltas = deltas(&mut self.session, &mut b);
                c.session = Some(b);
                c.generation += 1;
                c.of_generation = self.generation;
            }
            Err(e) => {
                c.session = None;
                c.deltas.clear();
                c.of_generation = self.generation;
                self.status = format!("compare failed: {e}");
            }
        }
    }

    /// Handles the keyboard.
    pub fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::Key;
        let pressed = |k| ctx.input(|i| i.key_pressed(k));
        if pressed(Key::Space) {
            self.session.toggle_play();
        }
        if pressed(Key::Period) || pressed(Key::N) {
            self.session.playing = false;
            self.session.step();
        }
        if pressed(Key::R) {
            self.ask_reset();
        }
        if ctx.input(|i| i.modifiers.command && i.key_pressed(Key::Q)) && self.ask_quit() {
            self.requests.quit = true;
        }
        if pressed(Key::F) {
            self.frame_grid();
        }
        if pressed(Key::OpenBracket) {
            self.session.speed = (self.session.speed * 0.5).max(0.125);
        }
        if pressed(Key::CloseBracket) {
            self.session.speed = (self.session.speed * 2.0).min(16.0);
        }
        if pressed(Key::V) {
            self.view = next_view(self.view);
        }
        if pressed(Key::F1) || pressed(Key::H) {
            self.tab = Tab::Help;
        }
        if pressed(Key::P) {
            self.requests.screenshot = Some(self.screenshot_path());
        }
        let digits = [
            (Key::Num1, Tool::Inspect),
            (Key::Num2, Tool::Destroy),
            (Key::Num3, Tool::Remove),
            (Key::Num4, Tool::Grind),
            (Key::Num5, Tool::Damage),
            (Key::Num6, Tool::Repair),
            (Key::Num7, Tool::Shoot),
            (Key::Num8, Tool::Explosion),
            (Key::Num9, Tool::Impact),
            (Key::Num0, Tool::Throw),
            (Key::B, Tool::Place),
        ];
        for (k, t) in digits {
            if pressed(k) {
                self.tool = t;
            }
        }
        let step = 0.05;
        if pressed(Key::ArrowLeft) {
            self.orbit.orbit(egui_to_glam(Vec2::new(-step / 0.008, 0.0)));
        }
        if pressed(Key::ArrowRight) {
            self.orbit.orbit(egui_to_glam(Vec2::new(step / 0.008, 0.0)));
        }
        if pressed(Key::ArrowUp) {
            self.orbit.orbit(egui_to_glam(Vec2::new(0.0, step / 0.008)));
        }
        if pressed(Key::ArrowDown) {
            self.orbit.orbit(egui_to_glam(Vec2::new(0.0, -step / 0.008)));
        }
        if pressed(Key::Plus) || pressed(Key::Equals) {
            self.orbit.zoom(1.0);
        }
        if pressed(Key::Minus) {
            self.orbit.zoom(-1.0);
        }
    }

    /// Frames every grid.
    pub fn frame_grid(&mut self) {
        if let Some((lo, hi)) = world_bounds_m(&mut self.session.built.sim.world) {
            self.orbit.frame(lo, hi);
        }
    }

    /// What the status line says about the journal when it is not being written (it could not
    /// be created, or a write failed): shown until the session ends, beside the other news.
    pub fn journal_status(&self) -> Option<String> {
        self.session.journal_error().map(|e| format!("journal not written: {e}"))
    }

    /// The folder files go to ([`Self::files_dir`]), created if missing.
    fn files_folder(&self) -> PathBuf {
        let dir = PathBuf::from(&self.files_dir);
        // A folder that cannot be made is reported by the write that follows.
        let _ = std::fs::create_dir_all(&dir);
        dir
    }

    /// Where the next screenshot goes: `dentlab-tickNNNNNN.png` in [`Self::files_dir`], numbered
    /// on (`-2`, `-3`, …) when taken, so that no screenshot replaces another.
    pub fn screenshot_path(&self) -> PathBuf {
        let stem = format!("dentlab-tick{:06}", self.session.tick());
        super::files::unique_path(&self.files_folder(), &stem, "png")
    }

    /// Writes the draft's deformation table in the game's own form
    /// ([`super::files::game_table_text`]) to `deformation-table.cs` in [`Self::files_dir`]
    /// (numbered on when taken) and, given a context, copies it to the clipboard.
    pub fn export_game_table(&mut self, clipboard: Option<&egui::Context>) -> Option<PathBuf> {
        let text = super::files::game_table_text(&self.draft.cube_grid_deformation);
        if let Some(ctx) = clipboard {
            ctx.copy_text(text.clone());
        }
        let path = super::files::unique_path(&self.files_folder(), "deformation-table", "cs");
        match crate::output::write_atomic(&path, text.as_bytes()) {
            Ok(()) => {
                let copied = if clipboard.is_some() { "copied, and " } else { "" };
                self.status = format!("deformation table {copied}written as {}", path.display());
                Some(path)
            }
            Err(e) => {
                self.status = format!("table export failed: {e}");
                None
            }
        }
    }

    /// The whole window: top bar, tools, tabs, status, and the viewport showing `texture` (if
    /// the GPU layer has one; `compare_texture` beside it in side-by-side compare).
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        texture: Option<egui::TextureId>,
        compare_texture: Option<egui::TextureId>,
        sheet_texture: Option<egui::TextureId>,
    ) -> Vec2 {
        let ctx = ui.ctx().clone();
        self.keys(&ctx);
        self.confirm_ui(&ctx);
        egui::Panel::top("controls").show(ui, |ui| self.controls_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if let Some(j) = self.journal_status() {
                    ui.colored_label(Color32::from_rgb(230, 80, 60), j);
                    ui.separator();
                }
                ui.label(&self.status);
                if let Some(h) = &self.hover {
                    ui.separator();
                    ui.monospace(format!(
                        "cursor: grid {} cell {} at ({:.2}, {:.2}, {:.2}) m",
                        h.grid.0,
                        cell_text(h.cell),
                        // No "-0.00" for a point a hair below a face's plane.
                        shown(h.point.x),
                        shown(h.point.y),
                        shown(h.point.z)
                    ));
                }
            });
        });
        self.layout.plots.clear();
        self.layout.legend = None;
        if self.view != View::Heatmap {
            self.heat_scale_m = None;
            self.heat_scale_of = None;
        } else if let Some(fixed) = self.fixed_heat_scale() {
            self.heat_scale_m = Some(fixed);
            self.heat_scale_of = None;
        } else if self.heat_scale_of != Some((self.generation, self.session.tick())) {
            self.heat_scale_of = Some((self.generation, self.session.tick()));
            self.heat_scale_m = Some(crate::render::renderer::heat_scale(
                crate::render::renderer::largest_offset(&mut self.session.built.sim.world),
            ));
        }
        // Both side panels keep their width whatever they show: their contents scroll (both
        // ways) and wrap inside them, so no tool, tab or table widens a panel and moves the
        // viewport under the cursor.
        let tools = egui::Panel::left("tools")
            .resizable(true)
            .default_size(TOOLS_WIDTH)
            .size_range(160.0..=600.0)
            .show(ui, |ui| {
                if let Some(scale) = self.heat_scale_m {
                    egui::Panel::bottom("legend").show(ui, |ui| {
                        self.layout.legend = Some(self.heat_legend_ui(ui, scale));
                    });
                } else if self.view == View::Cause {
                    egui::Panel::bottom("legend").show(ui, |ui| {
                        self.layout.legend = Some(cause_legend_ui(ui));
                    });
                }
                egui::ScrollArea::both()
                    .auto_shrink([false, true])
                    .show(ui, |ui| self.tools_ui(ui));
            });
        self.layout.tools = tools.response.rect;
        let tabs = egui::Panel::right("tabs")
            .resizable(true)
            .default_size(TABS_WIDTH)
            .size_range(220.0..=900.0)
            .show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    for (t, name) in Tab::ALL {
                        ui.selectable_value(&mut self.tab, t, name);
                    }
                });
                ui.separator();
                egui::ScrollArea::both().auto_shrink([false, true]).show(ui, |ui| match self.tab {
                    Tab::Tuning => self.tuning_ui(ui),
                    Tab::Calibration => self.calibration_ui(ui, sheet_texture),
                    Tab::Inspect => self.inspect_ui(ui),
                    Tab::Compare => self.compare_ui(ui),
                    Tab::Help => help_ui(ui),
                });
            });
        self.layout.tabs = tabs.response.rect;
        let mut size = Vec2::new(640.0, 360.0);
        let central = egui::CentralPanel::default().show(ui, |ui| {
            size = self.viewport_ui(ui, texture, compare_texture);
        });
        self.layout.viewport = central.response.rect;
        size
    }

    /// The heatmap's full scale when it is fixed (`MaxBoneOffset` or typed), metres; `None`
    /// on auto.
    pub fn fixed_heat_scale(&self) -> Option<f32> {
        match self.heat_scale_choice {
            HeatScale::Auto => None,
            HeatScale::MaxBoneOffset => {
                Some(self.session.config().bone_deformation.max_bone_offset_m.max(0.001))
            }
            HeatScale::Typed => Some(self.heat_typed_m.max(0.001)),
        }
    }

    /// The heatmap's legend: a colour bar from 0 to `scale_m`, labelled in metres, and the
    /// menu choosing the scale (auto, `MaxBoneOffset`, typed). Returns where it went.
    fn heat_legend_ui(&mut self, ui: &mut egui::Ui, scale_m: f32) -> Rect {
        let max_offset = self.session.config().bone_deformation.max_bone_offset_m;
        ui.vertical(|ui| {
            ui.label("Heatmap: |offset| from rest");
            heat_bar_ui(ui, scale_m);
            ui.horizontal_wrapped(|ui| {
                egui::ComboBox::new("heat_scale", "heatmap scale")
                    .selected_text(self.heat_scale_choice.label())
                    .show_ui(ui, |ui| {
                        for (c, l) in HeatScale::ALL {
                            ui.selectable_value(&mut self.heat_scale_choice, c, l);
                        }
                    })
                    .response
                    .on_hover_text(
                        "auto: red at the largest offset now (moves as the hull dents); fixed: \
                         red at MaxBoneOffset or at the length typed, so pictures compare",
                    );
            });
            match self.heat_scale_choice {
                HeatScale::Auto => {
                    ui.weak(format!(
                        "red at the largest offset now, {}",
                        crate::render::legend::format_metres(scale_m)
                    ));
                }
                HeatScale::MaxBoneOffset => {
                    ui.weak(format!(
                        "red at MaxBoneOffset, {}",
                        crate::render::legend::format_metres(max_offset)
                    ));
                }
                HeatScale::Typed => {
                    ui.horizontal(|ui| {
                        ui.label("red at");
                        let r = ui.add(
                            egui::TextEdit::singleline(&mut self.heat_typed).desired_width(60.0),
                        );
                        r.accessible_name("heatmap scale in metres")
                            .on_hover_text("the length coloured red, metres (above 0)");
                        ui.label("m");
                    });
                    match self.heat_typed.trim().parse::<f32>() {
                        Ok(v) if v.is_finite() && v > 0.0 => self.heat_typed_m = v,
                        _ => {
                            ui.colored_label(
                                Color32::from_rgb(230, 80, 60),
                                format!(
                                    "expected a length in metres above 0; using {}",
                                    crate::render::legend::format_metres(self.heat_typed_m)
                                ),
                            );
                        }
                    }
                }
            }
        })
        .response
        .rect
    }

    fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let s = &mut self.session;
            let play = if s.playing { "Pause" } else { "Play" };
            if ui
                .button(play)
                .on_hover_text("Space; at the scenario's end, Play plays on past it")
                .clicked()
            {
                s.toggle_play();
            }
            if ui.button("Step").on_hover_text("one tick (. or N)").clicked() {
                s.playing = false;
                s.step();
            }
            let reset = ui.button("Reset").on_hover_text(
                "back to the scenario's start (R; asks first when there is work not exported)",
            );
            if reset.clicked() {
                self.ask_reset();
            }
            let s = &mut self.session;
            ui.add(
                egui::Slider::new(&mut s.speed, 0.125..=16.0)
                    .logarithmic(true)
                    .text("speed")
                    .suffix("×"),
            )
            .on_hover_text("ticks per second as a multiple of the scenario's tick rate ([ and ])");
            match self.session.pace() {
                Some(p) if p.behind() => {
                    ui.colored_label(Color32::from_rgb(240, 90, 80), p.text()).on_hover_text(
                        "the sandbox cannot run ticks as fast as the speed asks: it runs fewer \
                         (the simulation is the same, only slower)",
                    );
                }
                _ => {
                    ui.weak(format!("{:.0} ticks/s", self.session.target_rate()))
                        .on_hover_text("the tick rate the speed asks for");
                }
            }
            ui.separator();
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.seed_field));
            if self.seed_field != self.session.seed && ui.button("Apply seed").clicked() {
                let _ = self.session.set_seed(self.seed_field);
                self.generation += 1;
                self.requests.rebuild = true;
            }
            ui.separator();
            let now = self.session.tick();
            self.jump_field = self.jump_field.min(now);
            ui.add(egui::DragValue::new(&mut self.jump_field).range(0..=now))
                .on_hover_text("a tick of this run to go back to");
            if ui
                .button("Jump")
                .on_hover_text("go back to that tick (from the nearest keyframe); later ticks go")
                .clicked()
            {
                self.jump();
            }
            ui.monospace(format!("tick {:>6}", self.session.tick()));
            if !self.session.play_on {
                ui.monospace(format!("/ {}", self.session.end_tick())).on_hover_text(
                    "the scenario's ticks: playing stops there; Play again plays on",
                );
            }
            ui.monospace(format!("hash {:#018x}", self.session.hash)).on_hover_text(
                "the state hash after the last tick: equal to `dentlab run --hash 1` of the journal",
            );
            ui.separator();
            egui::ComboBox::from_id_salt("view")
                .selected_text(format!("{:?}", self.view))
                .show_ui(ui, |ui| {
                    for v in [View::Shaded, View::Heatmap, View::Gizmos, View::Wireframe, View::Cause] {
                        ui.selectable_value(&mut self.view, v, format!("{v:?}"));
                    }
                })
                .response
                .on_hover_text("how faces are coloured (V)");
            if ui.button("Frame").on_hover_text("frame the grid (F)").clicked() {
                self.frame_grid();
            }
            if ui.button("Screenshot").on_hover_text("write the viewport as a PNG (P)").clicked() {
                self.requests.screenshot = Some(self.screenshot_path());
            }
            if ui.button("Export").on_hover_text("write the session as a scenario file").clicked() {
                self.export();
            }
            ui.label("files in");
            ui.add(egui::TextEdit::singleline(&mut self.files_dir).desired_width(120.0))
                .on_hover_text("the folder screenshots and table exports go to");
            if ui.button("Save state").on_hover_text("write the whole state now as a snapshot").clicked() {
                self.save_state();
            }
            if ui.button("Load state").on_hover_text("continue from the snapshot file").clicked() {
                self.load_state();
            }
            ui.add(egui::TextEdit::singleline(&mut self.state_path).desired_width(140.0))
                .on_hover_text("the snapshot file of Save state and Load state");
        });
    }

    fn tools_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Tools");
        for t in Tool::ALL {
            ui.selectable_value(&mut self.tool, t, format!("{}  {}", t.key(), t.label()))
                .on_hover_text(t.help());
        }
        ui.separator();
        ui.label(self.tool.help());
        let p = &mut self.params;
        let c = &self.draft;
        match self.tool {
            Tool::Grind => {
                ui.add(
                    egui::Slider::new(&mut p.grind, 1.0..=5000.0)
                        .logarithmic(true)
                        .text("integrity"),
                );
            }
            Tool::Damage => {
                ui.add(
                    egui::Slider::new(&mut p.damage, 1.0..=5000.0).logarithmic(true).text("damage"),
                );
            }
            Tool::Repair => {
                ui.add(egui::Slider::new(&mut p.repair, 0.0..=1.0).text("to rest"))
                    .on_hover_text("the fraction of the way back to rest its bones move");
            }
            Tool::Shoot => {
                egui::ComboBox::from_label("projectile")
                    .selected_text(p.projectile.clone())
                    .show_ui(ui, |ui| {
                        for d in &c.projectiles.definitions {
                            ui.selectable_value(&mut p.projectile, d.name.clone(), &d.name);
                        }
                    });
                let def = c.projectiles.definitions.iter().find(|d| d.name == p.projectile);
                if let Some(w) = def.and_then(|d| d.warhead.as_ref()) {
                    let fuse = match w.fuse {
                        Fuse::Impact => "impact fuse".to_string(),
                        Fuse::Distance(m) => format!("impact or {m} m fuse"),
                        Fuse::EndOfRange => "impact or end-of-range fuse".to_string(),
                    };
                    ui.label(format!("warhead: {} ({fuse})", w.explosion)).on_hover_text(
                        "stops at its first hit and explodes there, in the same tick",
                    );
                }
                let mut own = p.projectile_speed.is_some();
                ui.checkbox(&mut own, "own speed");
                if own {
                    let mut v = p.projectile_speed.unwrap_or(500.0);
                    ui.add(
                        egui::Slider::new(&mut v, 10.0..=3000.0).logarithmic(true).suffix(" m/s"),
                    );
                    p.projectile_speed = Some(v);
                } else {
                    p.projectile_speed = None;
                }
            }
            Tool::Explosion => {
                ui.add(
                    egui::Slider::new(&mut p.explosion_radius, 0.5..=40.0)
                        .text("radius")
                        .suffix(" m"),
                );
                ui.add(egui::Slider::new(&mut p.explosion_damage, 0.0..=5000.0).text("damage"));
                ui.add(egui::Slider::new(&mut p.explosion_intensity, 0.0..=1.0).text("intensity"))
                    .on_hover_text("deformation at the centre, as a fraction of MaxBoneOffset");
                falloff_combo(ui, "explosion falloff", &mut p.explosion_falloff);
                let r =
                    falloff_plot(ui, "tool_falloff", &mut p.explosion_falloff, p.explosion_radius);
                self.layout.plots.push(("tool_falloff".into(), r));
                ui.label("rings on the grid: iso-strength at 80, 60, 40, 20 % and the outer edge");
            }
            Tool::Impact => {
                ui.add(
                    egui::Slider::new(&mut p.impulse, 0.0..=100_000.0)
                        .logarithmic(true)
                        .text("impulse")
                        .suffix(" N·s"),
                );
                ui.label(match impact_response(&c.grid_impact_damage_settings, p.impulse) {
                    ImpactResponse::Ignored => "below the cosmetic minimum: nothing".to_string(),
                    ImpactResponse::Cosmetic(t) => {
                        format!("cosmetic dent at {:.0} % strength", t * 100.0)
                    }
                    ImpactResponse::Damage(d) => format!("damaging: {d:.0} damage"),
                });
            }
            Tool::Throw => {
                ui.add(
                    egui::Slider::new(&mut p.throw_mass_kg, 1.0..=100_000.0)
                        .logarithmic(true)
                        .text("mass")
                        .suffix(" kg"),
                );
                ui.add(
                    egui::Slider::new(&mut p.throw_radius_m, 0.1..=5.0).text("radius").suffix(" m"),
                );
                ui.add(
                    egui::Slider::new(&mut p.throw_speed, 1.0..=200.0).text("speed").suffix(" m/s"),
                );
                ui.add(egui::Slider::new(&mut p.throw_restitution, 0.0..=1.0).text("restitution"));
            }
            Tool::Place => {
                egui::ComboBox::from_label("type").selected_text(p.place_kind.clone()).show_ui(
                    ui,
                    |ui| {
                        let mut names: Vec<&String> = c.blocks.iter().map(|b| &b.name).collect();
                        names.dedup();
                        for n in names {
                            ui.selectable_value(&mut p.place_kind, n.clone(), n);
                        }
                    },
                );
                egui::ComboBox::from_label("size")
                    .selected_text(format!("{} m", f32::from(p.place_size)))
                    .show_ui(ui, |ui| {
                        for s in BlockSize::ALL {
                            ui.selectable_value(
                                &mut p.place_size,
                                s,
                                format!("{} m", f32::from(s)),
                            );
                        }
                    });
            }
            _ => {}
        }
        let queued = self.session.queued().len();
        if queued > 0 {
            ui.label(format!("{queued} input(s) waiting for the next tick"));
        }
    }

    fn tuning_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("file");
            ui.text_edit_singleline(&mut self.config_path)
                .on_hover_text("RON configuration; reloaded within a second when edited on disk");
        });
        ui.horizontal(|ui| {
            if ui.button("Save").clicked() {
                self.save_config();
            }
            if ui.button("Load").clicked() {
                self.load_config();
            }
            if ui.button("Defaults").clicked() {
                self.draft = SimulationConfiguration::standard();
            }
            let copy = ui.button("Copy table for the game").on_hover_text(
                "the deformation table as the game's source writes it, to the clipboard and a .cs file",
            );
            if copy.clicked() {
                self.export_game_table(Some(ui.ctx()));
            }
        });
        if let Some(e) = &self.draft_error {
            ui.colored_label(Color32::from_rgb(240, 90, 80), format!("not applied:\n{e}"));
        } else {
            ui.weak("changes apply from the next tick");
        }
        let d = &mut self.draft;
        egui::CollapsingHeader::new("Bones").default_open(true).show(ui, |ui| {
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.max_bone_offset_m, 0.0..=1.0)
                    .text("MaxBoneOffset")
                    .suffix(" m"),
            )
            .on_hover_text("the largest offset a bone may take from rest");
            ui.add(
                egui::Slider::new(&mut d.bone_deformation.min_bone_gap_m, 0.0..=1.0)
                    .text("min bone gap")
                    .suffix(" m"),
            )
            .on_hover_text("neighbouring bones never come closer than this (no-inversion guard)");
            ui.add(
                egui::Slider::new(&mut d.random_deformation.min_intensity, 0.0..=1.0)
                    .text("random min"),
            )
            .on_hover_text("random pass: least push, as a fraction of MaxBoneOffset");
            ui.add(
                egui::Slider::new(&mut d.random_deformation.max_intensity, 0.0..=1.0)
                    .text("random max"),
            )
            .on_hover_text("random pass: largest push, as a fraction of MaxBoneOffset");
        });
        egui::CollapsingHeader::new("Deformation table (10 entries)").default_open(true).show(
            ui,
            |ui| {
                corner_diagram(ui);
                egui::Grid::new("table").striped(true).show(ui, |ui| {
                    ui.label("key");
                    ui.label("corner").on_hover_text("the bone at the corner");
                    ui.label("closer").on_hover_text("the bones beside it along the nearer face");
                    ui.label("further").on_hover_text("the bones beyond");
                    ui.end_row();
                    let standard = CubeGridDeformationConfiguration::default();
                    for e in &mut d.cube_grid_deformation.corner_deformation_intensities {
                        ui.monospace(format!("({}, {})", e.offset.0, e.offset.1));
                        let was = standard.entry(e.offset);
                        let cells = [
                            (
                                "corner",
                                &mut e.intensities.corner_bone_intensity,
                                was.map(|w| w.corner_bone_intensity),
                            ),
                            (
                                "closer",
                                &mut e.intensities.closer_bone_intensity,
                                was.map(|w| w.closer_bone_intensity),
                            ),
                            (
                                "further",
                                &mut e.intensities.further_bone_intensity,
                                was.map(|w| w.further_bone_intensity),
                            ),
                        ];
                        for (name, v, default) in cells {
                            let changed = default.is_some_and(|w| w.to_bits() != v.to_bits());
                            let tip = format!(
                                "key ({}, {}): {name} bone intensity, a fraction of MaxBoneOffset \
                                 for a 2.5 m block; default {}{}",
                                e.offset.0,
                                e.offset.1,
                                default.map_or("none".into(), |w| format!("{w}")),
                                if changed { " (changed)" } else { "" }
                            );
                            let mut value = egui::DragValue::new(v)
                                .speed(0.005)
                                .range(0.0..=2.0)
                                .fixed_decimals(3);
                            if changed {
                                // Values changed from the defaults are marked with a dot.
                                value = value.prefix("• ");
                            }
                            ui.add(value).on_hover_text(tip);
                        }
                        ui.end_row();
                    }
                });
            },
        );
        egui::CollapsingHeader::new("Explosions").show(ui, |ui| {
            for (i, t) in d.explosion.types.iter_mut().enumerate() {
                ui.strong(&t.name);
                ui.add(egui::Slider::new(&mut t.radius_m, 0.1..=50.0).text("radius").suffix(" m"));
                ui.add(egui::Slider::new(&mut t.damage, 0.0..=5000.0).text("damage"));
                ui.add(
                    egui::Slider::new(&mut t.deformation_intensity, 0.0..=1.0).text("intensity"),
                )
                .on_hover_text("deformation at the centre, as a fraction of MaxBoneOffset");
                falloff_combo(ui, &format!("falloff##{i}"), &mut t.falloff);
                let id = format!("xfall{i}");
                let r = falloff_plot(ui, &id, &mut t.falloff, t.radius_m);
                self.layout.plots.push((id, r));
            }
        });
        egui::CollapsingHeader::new("Light impacts").show(ui, |ui| {
            let s = &mut d.grid_impact_damage_settings;
            ui.add(
                egui::DragValue::new(&mut s.min_cosmetic_deformation_impulse)
                    .prefix("cosmetic from ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.max_cosmetic_deformation_impulse)
                    .prefix("full dent at ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.damage_impulse_threshold)
                    .prefix("damage from ")
                    .suffix(" N·s"),
            );
            ui.add(
                egui::DragValue::new(&mut s.damage_per_impulse)
                    .speed(0.001)
                    .prefix("damage per N·s "),
            );
            ui.add(
                egui::Slider::new(&mut s.cosmetic_radius_m, 0.05..=5.0)
                    .text("dent radius")
                    .suffix(" m"),
            );
            ui.add(egui::Slider::new(&mut s.cosmetic_max, 0.0..=1.0).text("dent max"))
                .on_hover_text("the full cosmetic dent, as a fraction of MaxBoneOffset");
            let r = impact_plot(ui, s, d.bone_deformation.max_bone_offset_m);
            self.layout.plots.push(("impact".into(), r));
        });
        egui::CollapsingHeader::new("Projectiles").show(ui, |ui| {
            let blasts: Vec<String> = d.explosion.types.iter().map(|t| t.name.clone()).collect();
            for p in &mut d.projectiles.definitions {
                ui.strong(&p.name);
                ui.add(egui::DragValue::new(&mut p.damage).prefix("damage "));
                ui.add(egui::DragValue::new(&mut p.speed_mps).prefix("speed ").suffix(" m/s"));
                ui.add(
                    egui::DragValue::new(&mut p.deformation_coefficient).speed(0.0001).prefix("k "),
                );
                ui.add(
                    egui::DragValue::new(&mut p.soft_radius_m)
                        .speed(0.01)
                        .prefix("dent radius ")
                        .suffix(" m"),
                );
                ui.add(egui::DragValue::new(&mut p.max_range_m).prefix("range ").suffix(" m"));
                if let Some(w) = &mut p.warhead {
                    egui::ComboBox::from_id_salt(("warhead", p.name.as_str()))
                        .selected_text(format!("warhead {}", w.explosion))
                        .show_ui(ui, |ui| {
                            for b in &blasts {
                                ui.selectable_value(&mut w.explosion, b.clone(), b);
                            }
                        });
                    ui.horizontal(|ui| {
                        let distance = match w.fuse {
                            Fuse::Distance(m) => m,
                            _ => 100.0,
                        };
                        ui.selectable_value(&mut w.fuse, Fuse::Impact, "impact fuse");
                        ui.selectable_value(&mut w.fuse, Fuse::Distance(distance), "distance");
                        ui.selectable_value(&mut w.fuse, Fuse::EndOfRange, "end of range");
                        if let Fuse::Distance(m) = &mut w.fuse {
                            ui.add(egui::DragValue::new(m).suffix(" m"));
                        }
                    });
                }
            }
        });
        egui::CollapsingHeader::new("Blocks").show(ui, |ui| {
            egui::Grid::new("blocks").striped(true).show(ui, |ui| {
                ui.label("type");
                ui.label("size");
                ui.label("integrity");
                ui.label("ratio").on_hover_text("deformation ratio: how far its bones move");
                ui.label("resistance").on_hover_text("deformation resistance");
                ui.label("multiplier").on_hover_text(
                    "deformation multiplier μ (0..1): every push a bone gets is scaled by the \
                     smallest μ of the blocks it belongs to; 0 keeps the block and the faces \
                     it shares rigid",
                );
                ui.label("deforms")
                    .on_hover_text("uses deformation: off makes the block rigid (μ = 0)");
                ui.end_row();
                for b in &mut d.blocks {
                    ui.label(&b.name);
                    ui.label(format!("{} m", f32::from(b.size)));
                    ui.add(egui::DragValue::new(&mut b.integrity));
                    ui.add(egui::DragValue::new(&mut b.deformation_ratio).speed(0.01));
                    ui.add(egui::DragValue::new(&mut b.deformation_resistance).speed(0.01));
                    ui.add(
                        egui::DragValue::new(&mut b.deformation_multiplier)
                            .speed(0.01)
                            .range(0.0..=1.0),
                    );
                    ui.checkbox(&mut b.uses_deformation, "");
                    ui.end_row();
                }
            });
        });
    }

    fn calibration_ui(&mut self, ui: &mut egui::Ui, sheet: Option<egui::TextureId>) {
        if sheet.is_none() && !self.sheet_asked {
            // The first visit draws the sheet.
            self.sheet_asked = true;
            self.requests.calibration_sheet = true;
        }
        if self.sheet_of.as_ref() != Some(&self.draft) {
            self.sheet = measure(&self.draft).unwrap_or_default();
            self.sheet_of = Some(self.draft.clone());
        }
        ui.label("The same corner destroyed at all 16 positions, laid out as on the sheet (ou across, ov up): the measured corner displacement in mm above the model's, in units of s(n)·MaxBoneOffset.");
        egui::Grid::new("sheet").striped(true).show(ui, |ui| {
            ui.label("");
            for ou in 0..4 {
                ui.strong(format!("ou {ou}"));
            }
            ui.end_row();
            for ov in (0..4usize).rev() {
                ui.strong(format!("ov {ov}"));
                for ou in 0..4usize {
                    if let Some(e) = self.sheet.get(ou * 4 + ov) {
                        ui.monospace(format!(
                            "{:.0} mm\n{:.3}",
                            e.measured_m * 1000.0,
                            e.predicted
                        ))
                        .on_hover_text(format!("table key ({}, {})", e.key.0, e.key.1));
                    }
                }
                ui.end_row();
            }
        });
        ui.horizontal(|ui| {
            if ui
                .button("Auto-fit")
                .on_hover_text("propose the 10 table entries fitted to the reference dent")
                .clicked()
            {
                self.draft = proposed_table(&self.draft);
                self.status = "table set to the fit (Ctrl+Z is not kept: Defaults restores)".into();
            }
            if ui.button("Render sheet").clicked() {
                self.requests.calibration_sheet = true;
            }
        });
        let fit = proposed_table(&self.draft);
        ui.collapsing("The fit's proposal", |ui| {
            for (key, e) in CORNER_TABLE_KEYS
                .iter()
                .zip(&fit.cube_grid_deformation.corner_deformation_intensities)
            {
                let t = e.intensities;
                ui.monospace(format!(
                    "({}, {})  {:.3} / {:.3} / {:.3}",
                    key.0,
                    key.1,
                    t.corner_bone_intensity,
                    t.closer_bone_intensity,
                    t.further_bone_intensity
                ));
            }
        });
        if let Some(t) = sheet {
            let w = ui.available_width();
            ui.image(egui::load::SizedTexture::new(t, Vec2::new(w, w * 0.75)));
        }
    }

    fn inspect_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Bone");
        match self.inspected {
            None => {
                ui.label("Pick the Inspect tool (1) and click the hull.");
            }
            Some((g, b)) => {
                if let Some(e) = self.session.grid_entity(g) {
                    let bones = self.session.built.sim.bones(e);
                    let v = bones.get(b);
                    let cause = bones.cause(b);
                    ui.monospace(format!("grid {} bone {}", g.0, bone_text(b)));
                    ui.monospace(format!("offset ({:+.4}, {:+.4}, {:+.4}) m", v.x, v.y, v.z));
                    ui.monospace(format!("length {:.4} m", v.length()));
                    ui.monospace(match cause.last {
                        Some(t) => format!("last moved by {}", t.label()),
                        None => "never moved".to_string(),
                    });
                    egui::Grid::new("cause").show(ui, |ui| {
                        for (t, m) in Trigger::ALL.iter().zip(cause.moved_m) {
                            ui.label(t.label());
                            ui.monospace(format!("{m:.4} m"));
                            ui.end_row();
                        }
                    });
                    ui.weak("pushes asked of the bone, summed, before the MaxBoneOffset clamp");
                }
            }
        }
        ui.separator();
        ui.heading("Grids");
        for (id, e) in self.session.grids() {
            let grid = self.session.built.sim.grid(e);
            let (blocks, grid_bytes) = (grid.len(), grid.memory_bytes());
            let bones = self.session.built.sim.bones(e);
            let moved = bones.iter_nonzero().count();
            ui.monospace(format!(
                "grid {}: {blocks} blocks, {} bones stored ({moved} off rest), {:.1} MiB bones + {:.1} MiB cells",
                id.0,
                bones.stored_bones(),
                (bones.memory_bytes() + bones.attribution_bytes()) as f64 / (1 << 20) as f64,
                grid_bytes as f64 / (1 << 20) as f64
            ));
        }
        ui.separator();
        ui.heading("Cost per trigger");
        let recent: Vec<_> = self.session.costs.iter().rev().take(60).collect();
        ui.label(format!("the last {} ticks", recent.len()));
        egui::Grid::new("costs").striped(true).show(ui, |ui| {
            ui.strong("phase");
            ui.strong("events");
            ui.strong("bones");
            ui.strong("µs");
            ui.strong("last tick µs");
            ui.end_row();
            for (p, name) in crate::runner::PHASES.iter().enumerate() {
                ui.label(*name);
                ui.monospace(recent.iter().map(|c| c.events[p]).sum::<u64>().to_string());
                ui.monospace(recent.iter().map(|c| c.bones[p]).sum::<u64>().to_string());
                ui.monospace(format!(
                    "{:.0}",
                    recent.iter().map(|c| c.time[p].as_secs_f64()).sum::<f64>() * 1e6
                ));
                ui.monospace(format!(
                    "{:.0}",
                    recent.first().map_or(0.0, |c| c.time[p].as_secs_f64() * 1e6)
                ));
                ui.end_row();
            }
        });
        self.wire_cost_ui(ui, &recent);
    }

    /// What the recent ticks would cost to send to clients: events only, bone state, and
    /// SE1's dense boxes for the same changes.
    fn wire_cost_ui(&self, ui: &mut egui::Ui, recent: &[&crate::sandbox::session::TickCost]) {
        use crate::wire::WireTotals;
        let mut sum = WireTotals::default();
        for c in recent {
            sum.add(&c.wire);
        }
        let (s, t) = (sum.sum, sum.ticks);
        ui.label(format!(
            "Wire, the last {t} ticks: {} events, {} bones changed",
            s.events, s.changed_bones
        ));
        egui::Grid::new("wire_costs").striped(true).show(ui, |ui| {
            ui.strong("encoding");
            ui.strong("bytes");
            ui.strong("B/tick");
            ui.strong("B/event");
            ui.strong("B/changed bone");
            ui.end_row();
            for (name, bytes) in [
                ("events only", s.event_bytes),
                ("bone state", s.bone_bytes),
                ("SE1 dense boxes", s.se1_bytes),
            ] {
                ui.label(name);
                ui.monospace(bytes.to_string());
                ui.monospace(format!("{:.1}", WireTotals::per(bytes, t)));
                ui.monospace(format!("{:.1}", WireTotals::per(bytes, s.events)));
                ui.monospace(format!("{:.2}", WireTotals::per(bytes, s.changed_bones)));
                ui.end_row();
            }
        });
    }

    fn compare_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("A/B: the session (A) beside the same inputs under configuration B. Snapshot B, then change A in Tuning.");
        ui.horizontal(|ui| {
            if ui.button("Snapshot B = now").clicked() {
                self.start_compare();
            }
            if self.compare.is_some() {
                if ui.button("Re-run B").clicked() {
                    self.rerun_compare();
                }
                if ui.button("Stop").clicked() {
                    self.compare = None;
                }
            }
        });
        let changed_at: Vec<u64> =
            self.session.recorded.iter().filter(|t| t.config.is_some()).map(|t| t.tick).collect();
        if let Some(c) = &mut self.compare {
            ui.checkbox(&mut c.side_by_side, "side by side (else a per-bone delta heatmap over A)");
            ui.monospace(compare_summary(c, self.session.hash, self.session.tick()));
            let a = self.session.config();
            let diff = config_diff(a, &c.config);
            if !changed_at.is_empty() {
                let ticks: Vec<String> = changed_at.iter().take(8).map(|t| t.to_string()).collect();
                let more = if changed_at.len() > 8 { ", …" } else { "" };
                ui.colored_label(
                    Color32::from_rgb(230, 180, 60),
                    format!(
                        "A's configuration changed during this run (from tick {}{more}); B ran \
                         configuration B from tick 0, so bones can differ where the settings \
                         now agree.",
                        ticks.join(", ")
                    ),
                );
            }
            ui.collapsing(format!("{} setting(s) differ (A · B)", diff.len()), |ui| {
                for d in diff {
                    ui.add(egui::Label::new(egui::RichText::new(d.to_string()).monospace()).wrap());
                }
            });
        }
    }

    fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        texture: Option<egui::TextureId>,
        compare_texture: Option<egui::TextureId>,
    ) -> Vec2 {
        let avail = ui.available_size().max(Vec2::splat(16.0));
        let (rect, response) = ui.allocate_exact_size(avail, Sense::click_and_drag());
        let side =
            self.compare.as_ref().is_some_and(|c| c.side_by_side) && compare_texture.is_some();
        let view_rect = if side {
            Rect::from_min_size(rect.min, Vec2::new(rect.width() * 0.5, rect.height()))
        } else {
            rect
        };
        let painter = ui.painter_at(rect);
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        match texture {
            Some(t) => {
                painter.image(t, view_rect, uv, Color32::WHITE);
            }
            None => {
                painter.rect_filled(rect, 0.0, Color32::from_gray(30));
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "no GPU picture",
                    egui::FontId::proportional(16.0),
                    Color32::GRAY,
                );
            }
        }
        if side && let Some(t) = compare_texture {
            let r = Rect::from_min_size(Pos2::new(rect.center().x, rect.min.y), view_rect.size());
            painter.image(t, r, uv, Color32::WHITE);
            painter.text(
                view_rect.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                "A",
                egui::FontId::proportional(20.0),
                Color32::WHITE,
            );
            painter.text(
                r.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                "B",
                egui::FontId::proportional(20.0),
                Color32::WHITE,
            );
        }
        let size = glam::Vec2::new(view_rect.width(), view_rect.height());
        let cam = self.orbit.camera();
        // Camera: left drag orbits, right or middle drag (or Shift+left) pans, wheel zooms.
        let shift = ui.input(|i| i.modifiers.shift);
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (shift && response.dragged_by(egui::PointerButton::Primary))
        {
            self.orbit.pan(egui_to_glam(response.drag_delta()), size.y);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.orbit.orbit(egui_to_glam(response.drag_delta()));
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                #[allow(clippy::disallowed_methods)] // camera only
                let factor = 0.998f32.powf(scroll);
                self.orbit.zoom_factor(factor);
            }
        }
        let to_local = |p: Pos2| glam::Vec2::new(p.x - view_rect.min.x, p.y - view_rect.min.y);
        self.hover = response.hover_pos().filter(|p| view_rect.contains(*p)).and_then(|p| {
            pick(&mut self.session.built.sim.world, ray_through(&cam, to_local(p), size))
        });
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
            && view_rect.contains(p)
            && let Some(hit) =
                pick(&mut self.session.built.sim.world, ray_through(&cam, to_local(p), size))
        {
            self.click(&hit);
        }
        // Overlays, projected with the renderer's camera.
        let to_screen = |p: Vec3| {
            project(&cam, p, size).map(|q| Pos2::new(q.x + view_rect.min.x, q.y + view_rect.min.y))
        };
        if let Some(h) = self.hover {
            let c = (h.cell.as_vec3() + Vec3::splat(0.5)) * 0.25;
            if let Some(s) = to_screen(c) {
                painter.circle_stroke(s, 4.0, Stroke::new(1.5, Color32::YELLOW));
            }
            if self.tool == Tool::Explosion {
                let f = &self.params.explosion_falloff;
                let r = self.params.explosion_radius;
                for (frac, level) in iso_rings(f, r) {
                    let stroke = Stroke::new(if level == 0.0 { 2.0 } else { 1.5 }, heat(level));
                    ring(&painter, &to_screen, h.point, h.normal, r * frac, stroke);
                }
            }
            if self.tool == Tool::Inspect {
                let b = nearest_bone(h.point);
                if let Some(s) = to_screen(b.as_vec3()) {
                    painter.circle_stroke(s, 6.0, Stroke::new(2.0, Color32::LIGHT_BLUE));
                }
            }
        }
        if let Some((_, b)) = self.inspected
            && let Some(s) = to_screen(b.as_vec3())
        {
            painter.circle_filled(s, 4.0, Color32::LIGHT_BLUE);
        }
        if let Some(c) = &self.compare
            && !c.side_by_side
        {
            let max = c.deltas.first().map_or(0.0, |d| d.1).max(1e-4);
            painter.text(
                view_rect.left_top() + Vec2::splat(8.0),
                egui::Align2::LEFT_TOP,
                format!("|A − B| per bone: blue 0 to red {max:.3} m"),
                egui::FontId::proportional(14.0),
                Color32::WHITE,
            );
            for (p, d) in c.deltas.iter().take(4000) {
                if *d <= 1e-6 {
                    break;
                }
                if let Some(s) = to_screen(*p) {
                    painter.circle_filled(s, 3.0, heat(d / max));
                }
            }
        }
        ui.ctx().request_repaint_after(std::time::Duration::from_millis(if self.session.playing {
            0
        } else {
            250
        }));
        egui::Vec2::new(size.x, size.y)
    }
}

impl Session {
    /// One tick fed only by queued inputs (the B side of a compare, whose inputs come from A's
    /// record, scripted ones included).
    pub fn step_without_timeline(&mut self) {
        let keep = std::mem::take(&mut self.built.timeline);
        self.step();
        self.built.timeline = keep;
    }
}

/// The A/B numbers as the panel shows them: bones that differ, the largest difference, and
/// both sides' tick and hash.
pub fn compare_summary(c: &Compare, a_hash: u64, a_tick: u64) -> String {
    let n = c.deltas.iter().filter(|d| d.1 > 1e-6).count();
    let max = c.deltas.first().map_or(0.0, |d| d.1);
    let mut text = format!("{n} bones differ; largest |A − B| {max:.4} m");
    match &c.session {
        Some(b) => text.push_str(&format!(
            "\nA hash {a_hash:#018x} (tick {a_tick})\nB hash {:#018x} (tick {})",
            b.hash,
            b.tick()
        )),
        None => text.push_str("\nB is not running (see the status line)"),
    }
    text
}

/// Per bone still used by a block of A: (its position in A, |A − B| in metres), largest first.
pub fn deltas(a: &mut Session, b: &mut Session) -> Vec<(Vec3, f32)> {
    let mut out = Vec::new();
    let ga = a.grids();
    let gb = b.grids();
    for ((ida, ea), (_, eb)) in ga.iter().zip(&gb) {
        let _ = ida;
        let ba = a.built.sim.bones(*ea);
        let bb = b.built.sim.bones(*eb);
        let grid = a.built.sim.grid(*ea);
        let mut seen = std::collections::BTreeSet::new();
        for (bone, _) in ba.iter_nonzero().chain(bb.iter_nonzero()) {
            // Only bones a block of A still uses; each drawn where A's mesh has it.
            if grid.bone_owners(bone) > 0 && seen.insert(bone.to_array()) {
                let d = (ba.get(bone) - bb.get(bone)).length();
                out.push((bone.as_vec3() + ba.get(bone), d));
            }
        }
    }
    out.sort_by(|x, y| y.1.total_cmp(&x.1));
    out
}

/// One setting that differs between configurations A and B.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SettingDiff {
    /// Its field path, `explosion.types[grenade].radius_m`: list items are named by their
    /// `name` (and `size`, for block types) or the table's `offset` when those tell them
    /// apart, else by index.
    pub path: String,
    /// Its value in A (`None`: A has no such item).
    pub a: Option<String>,
    /// Its value in B (`None`: B has no such item).
    pub b: Option<String>,
}

impl std::fmt::Display for SettingDiff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = |v: &Option<String>| v.clone().unwrap_or_else(|| "(none)".into());
        write!(f, "{}: A {} · B {}", self.path, side(&self.a), side(&self.b))
    }
}

/// The settings that differ between configurations `a` (A) and `b` (B), by field path: both
/// are walked as trees, so a list that grows in one adds its new items and shifts nothing
/// else. Fields in name order, list items in list order.
pub fn config_diff(a: &SimulationConfiguration, b: &SimulationConfiguration) -> Vec<SettingDiff> {
    let ta = serde_json::to_value(a).unwrap_or(serde_json::Value::Null);
    let tb = serde_json::to_value(b).unwrap_or(serde_json::Value::Null);
    let mut out = Vec::new();
    diff_values("", Some(&ta), Some(&tb), &mut out);
    out
}

fn join_path(base: &str, field: &str) -> String {
    if base.is_empty() { field.to_string() } else { format!("{base}.{field}") }
}

/// A value as a setting shows it: numbers as the `f32` they were, text without quotes.
fn value_text(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Number(n) if n.is_f64() => {
            n.as_f64().map_or(n.to_string(), |x| (x as f32).to_string())
        }
        Value::String(t) => t.clone(),
        Value::Array(items) => {
            format!("[{}]", items.iter().map(value_text).collect::<Vec<_>>().join(", "))
        }
        Value::Object(m) => format!(
            "({})",
            m.iter().map(|(k, x)| format!("{k}: {}", value_text(x))).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

/// What names a list item: its `name` (with its `size`, if it has one) or its `offset`.
fn item_key(v: &serde_json::Value) -> Option<String> {
    let m = v.as_object()?;
    if let Some(name) = m.get("name").and_then(|n| n.as_str()) {
        return Some(match m.get("size") {
            Some(size) => format!("{name} {} m", value_text(size)),
            None => name.to_string(),
        });
    }
    m.get("offset").map(value_text)
}

/// Keys for every item of `items`, if each has one and no two share it.
fn item_keys(items: &[serde_json::Value]) -> Option<Vec<String>> {
    let keys: Vec<String> = items.iter().map(item_key).collect::<Option<_>>()?;
    let unique: std::collections::BTreeSet<&String> = keys.iter().collect();
    (unique.len() == keys.len()).then_some(keys)
}

fn diff_values(
    path: &str,
    a: Option<&serde_json::Value>,
    b: Option<&serde_json::Value>,
    out: &mut Vec<SettingDiff>,
) {
    use serde_json::Value;
    match (a, b) {
        (Some(Value::Object(ma)), Some(Value::Object(mb))) => {
            for (k, va) in ma {
                diff_values(&join_path(path, k), Some(va), mb.get(k), out);
            }
            for (k, vb) in mb.iter().filter(|(k, _)| !ma.contains_key(*k)) {
                diff_values(&join_path(path, k), None, Some(vb), out);
            }
        }
        (Some(Value::Array(la)), Some(Value::Array(lb))) => match (item_keys(la), item_keys(lb)) {
            (Some(ka), Some(kb)) => {
                for (key, va) in ka.iter().zip(la) {
                    let vb = kb.iter().position(|k| k == key).map(|i| &lb[i]);
                    diff_values(&format!("{path}[{key}]"), Some(va), vb, out);
                }
                for (key, vb) in kb.iter().zip(lb).filter(|(k, _)| !ka.contains(k)) {
                    diff_values(&format!("{path}[{key}]"), None, Some(vb), out);
                }
            }
            _ => {
                for i in 0..la.len().max(lb.len()) {
                    diff_values(&format!("{path}[{i}]"), la.get(i), lb.get(i), out);
                }
            }
        },
        (Some(x), Some(y)) if x == y => {}
        (None, None) => {}
        (x, y) => out.push(SettingDiff {
            path: path.to_string(),
            a: x.map(value_text),
            b: y.map(value_text),
        }),
    }
}

fn mtime(p: &std::path::Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

fn egui_to_glam(v: Vec2) -> glam::Vec2 {
    glam::Vec2::new(v.x, v.y)
}

fn next_view(v: View) -> View {
    match v {
        View::Shaded => View::Heatmap,
        View::Heatmap => View::Gizmos,
        View::Gizmos => View::Wireframe,
        View::Wireframe => View::Cause,
        View::Cause => View::Shaded,
    }
}

/// Blue (0) to red (1).
fn heat(t: f32) -> Color32 {
    let [r, g, b] = crate::render::legend::heat_colour(t.clamp(0.0, 1.0));
    Color32::from_rgb(r, g, b)
}

/// The explosion's rings: for strengths 80, 60, 40 and 20 % the fraction of the radius where
/// the falloff drops to it (bisection: falloffs never increase), then the edge (strength 0).
pub fn iso_rings(f: &Falloff, radius_m: f32) -> Vec<(f32, f32)> {
    let mut out = Vec::new();
    for level in [0.8f32, 0.6, 0.4, 0.2] {
        if f.eval(0.0, radius_m) < level {
            continue;
        }
        let (mut lo, mut hi) = (0.0f32, 1.0f32);
        for _ in 0..24 {
            let mid = (lo + hi) * 0.5;
            if f.eval(mid, radius_m) >= level {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push((lo, level));
    }
    out.push((1.0, 0.0));
    out
}

/// A circle of `radius` about `centre` in the plane of `normal`, projected.
fn ring(
    painter: &egui::Painter,
    to_screen: &dyn Fn(Vec3) -> Option<Pos2>,
    centre: Vec3,
    normal: Vec3,
    radius: f32,
    stroke: Stroke,
) {
    let n = normal.normalize_or(Vec3::Z);
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let mut pts = Vec::new();
    for i in 0..=64 {
        let a = i as f32 / 64.0 * std::f32::consts::TAU;
        #[allow(clippy::disallowed_methods)] // drawing only
        let p = centre + (u * a.cos() + v * a.sin()) * radius;
        match to_screen(p) {
            Some(s) => pts.push(s),
            None => {
                if pts.len() > 1 {
                    painter.add(egui::Shape::line(std::mem::take(&mut pts), stroke));
                }
                pts.clear();
            }
        }
    }
    if pts.len() > 1 {
        painter.add(egui::Shape::line(pts, stroke));
    }
}

/// The 16 corner positions and the table key each uses.
fn corner_diagram(ui: &mut egui::Ui) {
    let (rect, _) = ui.allocate_exact_size(Vec2::new(200.0, 200.0), Sense::hover());
    let p = ui.painter_at(rect);
    let cell = rect.width() / 4.0;
    for ou in 0..4u8 {
        for ov in 0..4u8 {
            let key = dentlab_components::config::corner_table_key(ou, ov);
            let i = CORNER_TABLE_KEYS.iter().position(|k| *k == key).unwrap_or(0);
            let r = Rect::from_min_size(
                rect.min + Vec2::new(ou as f32 * cell, (3 - ov) as f32 * cell),
                Vec2::splat(cell),
            )
            .shrink(2.0);
            p.rect_filled(r, 3.0, Color32::from_rgb(40 + 18 * i as u8, 60, 110 - 8 * i as u8));
            p.text(
                r.center(),
                egui::Align2::CENTER_CENTER,
                format!("{ou},{ov}\n→{},{}", key.0, key.1),
                egui::FontId::monospace(10.0),
                Color32::WHITE,
            );
        }
    }
    ui.weak("the corner's offset (ou across, ov up) in quarter cells from a bone, and the table key it uses");
}

/// `v` as shown to two decimals: 0 for what would print as "-0.00".
fn shown(v: f32) -> f32 {
    if v.abs() < 0.005 { 0.0 } else { v }
}

/// A cell as a person reads it: its index on the 0.25 m grid and where its minimum corner is.
fn cell_text(c: glam::IVec3) -> String {
    let m = c.as_vec3() * dentlab_components::block::CELL_SIZE_M;
    format!(
        "({}, {}, {}) (0.25 m cells; corner at ({:.2}, {:.2}, {:.2}) m)",
        c.x, c.y, c.z, m.x, m.y, m.z
    )
}

/// A bone as a person reads it: its lattice index and where it stands (bones are 1 m apart).
fn bone_text(b: glam::IVec3) -> String {
    format!("({}, {}, {}) (1 m lattice; at ({}, {}, {}) m)", b.x, b.y, b.z, b.x, b.y, b.z)
}

fn falloff_combo(ui: &mut egui::Ui, label: &str, f: &mut Falloff) {
    let name = match f {
        Falloff::Linear => "Linear",
        Falloff::Smoothstep => "Smoothstep",
        Falloff::Quadratic => "Quadratic",
        Falloff::InverseSquare { .. } => "InverseSquare",
        Falloff::Curve(_) => "Curve",
    };
    // Salted by the whole label (`falloff##1`), shown without its `##` suffix: each
    // explosion type's menu has its own id, so each opens.
    egui::ComboBox::new(label, label.split("##").next().unwrap_or(label))
        .selected_text(name)
        .show_ui(ui, |ui| {
            if ui.selectable_label(matches!(f, Falloff::Linear), "Linear").clicked() {
                *f = Falloff::Linear;
            }
            if ui.selectable_label(matches!(f, Falloff::Smoothstep), "Smoothstep").clicked() {
                *f = Falloff::Smoothstep;
            }
            if ui.selectable_label(matches!(f, Falloff::Quadratic), "Quadratic").clicked() {
                *f = Falloff::Quadratic;
            }
            if ui
                .selectable_label(matches!(f, Falloff::InverseSquare { .. }), "InverseSquare")
                .clicked()
            {
                *f = Falloff::InverseSquare { min_radius_m: 1.0 };
            }
            if ui.selectable_label(matches!(f, Falloff::Curve(_)), "Curve (editable)").clicked() {
                *f = Falloff::Curve(vec![
                    (0.0, 1.0),
                    (0.25, 0.75),
                    (0.5, 0.5),
                    (0.75, 0.25),
                    (1.0, 0.0),
                ]);
            }
        });
    if let Falloff::InverseSquare { min_radius_m } = f {
        ui.add(egui::Slider::new(min_radius_m, 0.0..=20.0).text("core radius").suffix(" m"));
    }
}

/// A drag on a `Curve` falloff's plot at `(x, y)`: the inner point nearest along x follows
/// the pointer vertically, kept between its neighbours (the curve stays non-increasing; the
/// end points stay at 1 and 0).
pub fn drag_curve_point(points: &mut [(f32, f32)], x: f32, y: f32) {
    let n = points.len();
    let nearest =
        (0..n).min_by(|a, b| (points[*a].0 - x).abs().total_cmp(&(points[*b].0 - x).abs()));
    if let Some(i) = nearest
        && i > 0
        && i + 1 < n
    {
        let (hi, lo) = (points[i - 1].1, points[i + 1].1);
        points[i].1 = y.clamp(lo, hi);
    }
}

/// The width a plot takes: what is left of the panel's line, less a margin for the scroll bar.
fn plot_width(ui: &egui::Ui) -> f32 {
    (ui.available_width() - 12.0).max(64.0)
}

/// The falloff as a plot, as wide as the panel; a `Curve` falloff's points can be dragged up
/// and down. Returns where it went.
fn falloff_plot(ui: &mut egui::Ui, id: &str, f: &mut Falloff, radius_m: f32) -> Rect {
    use egui_plot::{Line, Plot, PlotPoints, Points};
    let pts: Vec<[f64; 2]> = (0..=64)
        .map(|i| {
            let x = i as f32 / 64.0;
            [x as f64, f.eval(x.min(0.9999), radius_m) as f64]
        })
        .collect();
    let curve: Option<Vec<[f64; 2]>> = match f {
        Falloff::Curve(p) => Some(p.iter().map(|(x, y)| [*x as f64, *y as f64]).collect()),
        _ => None,
    };
    let editable = curve.is_some();
    let resp = Plot::new(id)
        .width(plot_width(ui))
        .height(120.0)
        .allow_drag(!editable)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(0.0)
        .include_x(1.0)
        .include_y(0.0)
        .include_y(1.0)
        .show(ui, |pu| {
            pu.line(Line::new("strength", PlotPoints::from(pts)));
            if let Some(c) = curve {
                pu.points(
                    Points::new("points", PlotPoints::from(c)).radius(4.0).color(Color32::YELLOW),
                );
            }
            (pu.pointer_coordinate(), pu.response().dragged())
        });
    let (pointer, dragged) = resp.inner;
    if let (Falloff::Curve(points), Some(at), true) = (f, pointer, dragged) {
        drag_curve_point(points, at.x as f32, at.y as f32);
    }
    ui.weak(if editable {
        "drag a point up or down (x: d / R, y: strength)"
    } else {
        "x: d / R, y: strength; choose Curve to draw your own"
    });
    resp.response.rect
}

/// Light impacts: impulse → dent depth (m) and the damage threshold, as wide as the panel.
/// Returns where it went.
fn impact_plot(
    ui: &mut egui::Ui,
    s: &dentlab_components::config::GridImpactDamageSettingsConfiguration,
    max_offset: f32,
) -> Rect {
    use egui_plot::{Line, Plot, PlotPoints};
    let top = (s.damage_impulse_threshold * 1.2).max(1.0);
    let pts: Vec<[f64; 2]> = (0..=100)
        .map(|i| {
            let j = top * i as f32 / 100.0;
            let y = match impact_response(s, j) {
                ImpactResponse::Cosmetic(t) => t * s.cosmetic_max * max_offset,
                _ => 0.0,
            };
            [j as f64, y as f64]
        })
        .collect();
    let resp = Plot::new("impact")
        .width(plot_width(ui))
        .height(120.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |pu| {
            pu.line(Line::new("dent (m, 1.0 ratio)", PlotPoints::from(pts)));
            pu.line(
                Line::new(
                    "damage threshold",
                    PlotPoints::from(vec![
                        [s.damage_impulse_threshold as f64, 0.0],
                        [s.damage_impulse_threshold as f64, (s.cosmetic_max * max_offset) as f64],
                    ]),
                )
                .color(Color32::RED),
            );
        });
    ui.weak("x: impulse (N·s), y: dent depth for a deformation ratio of 1");
    resp.response.rect
}

/// Keys and mouse.
pub fn help_ui(ui: &mut egui::Ui) {
    ui.heading("Keys");
    // One wrapped line per key: the panel's width, never wider (a grid of unwrapped rows
    // widened the panel for good).
    for (k, what) in HELP {
        ui.horizontal_wrapped(|ui| {
            ui.label(egui::RichText::new(*k).monospace().strong());
            ui.add(egui::Label::new(*what).wrap());
        });
    }
}

/// The cause view's legend: each trigger's colour and name (and never moved). Returns where
/// it went.
fn cause_legend_ui(ui: &mut egui::Ui) -> Rect {
    ui.vertical(|ui| {
        ui.label("Cause: the trigger that last moved each bone");
        let mut rows: Vec<(&str, [u8; 3])> = Trigger::ALL
            .iter()
            .map(|t| (t.label(), crate::render::legend::cause_colour(t.code() as u32)))
            .collect();
        rows.push(("never moved", crate::render::legend::cause_colour(0)));
        for (name, [r, g, b]) in rows {
            ui.horizontal(|ui| {
                let (sw, _) = ui.allocate_exact_size(Vec2::new(14.0, 14.0), Sense::hover());
                ui.painter().rect_filled(sw, 2.0, Color32::from_rgb(r, g, b));
                ui.label(name);
            });
        }
    })
    .response
    .rect
}

/// The heatmap's colour bar from 0 to `scale_m`, its ends labelled in metres.
fn heat_bar_ui(ui: &mut egui::Ui, scale_m: f32) {
    let w = ui.available_width().max(32.0);
    let (bar, _) = ui.allocate_exact_size(Vec2::new(w, 12.0), Sense::hover());
    let p = ui.painter_at(bar);
    let n = 32;
    for i in 0..n {
        let x0 = bar.min.x + bar.width() * i as f32 / n as f32;
        let x1 = bar.min.x + bar.width() * (i + 1) as f32 / n as f32;
        let cell = Rect::from_min_max(Pos2::new(x0, bar.min.y), Pos2::new(x1, bar.max.y));
        p.rect_filled(cell, 0.0, heat((i as f32 + 0.5) / n as f32));
    }
    ui.horizontal(|ui| {
        ui.monospace("0 m");
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.monospace(crate::render::legend::format_metres(scale_m));
        });
    });
}

/// The shortcuts, as the help panel and docs/sandbox.md list them.
pub const HELP: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    (". or N", "one tick"),
    ("[ ]", "half / double speed"),
    ("R", "reset to the scenario's start (new journal; asks first when work is not exported)"),
    ("F", "frame the grid"),
    ("V", "next view: shaded, heatmap, gizmos, wireframe, cause"),
    ("P", "screenshot of the viewport (PNG)"),
    (
        "1 … 0, B",
        "tools: inspect, destroy, remove, grind, damage, repair, shoot, explode, impact, throw; B place",
    ),
    ("left click", "use the tool on the cell under the cursor"),
    ("left drag", "orbit"),
    ("right / middle drag, Shift+left drag", "pan"),
    ("wheel, + / -", "zoom"),
    ("arrows", "orbit"),
    ("F1 or H", "this help"),
    ("Ctrl+Q", "quit (asks first when work is not exported, as the window's close button does)"),
];

/// Validation issues, one `path: message` a line.
fn issues_text(e: &dentlab_components::config::ValidationErrors) -> String {
    e.0.iter().map(|i| format!("{}: {}", i.path, i.message)).collect::<Vec<_>>().join("\n")
}
