//! The sandbox's panels and input handling: everything but the GPU. [`SandboxUi::show`] draws
//! the whole window into a `Ui` given the viewport's texture (if any), so tests drive it with
//! synthetic input and no GPU at all.
//!
//! One module per panel, over the shared state here:
//! - `commands`: what the buttons and keys do to the session and its files (keys, the draft,
//!   file watching, save and load, Reset and quitting, Jump, the exports).
//! - `controls`: the top bar.
//! - `tools`: the tool panel and its legends (heatmap scale, causes).
//! - `tuning`: the Tuning tab and its widgets (falloff menus and plots, the impact curve, the
//!   corner diagram).
//! - `calibration`: the Calibration tab.
//! - `inspect`: the Inspect tab and the words for cells and bones.
//! - `compare`: A/B compare, its tab, and the settings that differ.
//! - `help`: the Help tab.
//! - `viewport`: the viewport and its overlays.
//! - `preview`: what the tool under the cursor will touch, and the bodies in flight.
//! - `timeline`: the bar under the viewport (events, the current tick, going to a tick).

mod calibration;
mod commands;
mod compare;
mod controls;
mod help;
mod inspect;
mod open;
mod preview;
mod timeline;
mod tools;
mod tuning;
mod viewport;

pub use calibration::{SHEET_WINDOW, cell_tip, cell_value};
pub use compare::{Compare, SettingDiff, compare_summary, config_diff, deltas, unit_of};
pub use help::{HELP, help_ui};
pub use open::{Opening, file_label};
pub use preview::{
    Body, Flight, ImpactBand, MAX_DRAWN_FLIGHTS, MAX_OUTLINES, Mark, Outline, Preview, TRAIL_TICKS,
    preview_of,
};
pub use timeline::{
    BAR_INSET, DRAG_JUMP_EVERY_S, LEGEND, RUN_TO_TICKS_PER_FRAME, Timeline, TimelineMark,
    event_words, seconds_text, tick_events_text, tick_x, x_tick,
};
pub use tuning::drag_curve_point;
pub use viewport::iso_rings;

use self::commands::mtime;
use self::inspect::{bone_text, cell_text, shown};
use self::tools::cause_legend_ui;
use super::calibration::SheetEntry;
use super::session::Session;
use super::tools::{Tool, ToolAction, ToolParams, act_in};
use super::view::{Hit, OrbitCamera};
use crate::render::View;
use crate::render::renderer::world_bounds_m;
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::*;
use egui::{Color32, Rect, Vec2};
use glam::IVec3;
use std::path::PathBuf;
use std::time::SystemTime;

/// The shipped configuration, made once: the panels show its values as defaults every frame.
fn standard_configuration() -> &'static SimulationConfiguration {
    static STANDARD: std::sync::LazyLock<SimulationConfiguration> =
        std::sync::LazyLock::new(SimulationConfiguration::standard);
    &STANDARD
}

/// A tooltip whose text is made only while it shows: the panels are laid out every frame and
/// most of their tips (a default, a unit, a key's corner positions) take formatting.
trait HoverTextWith {
    /// [`egui::Response::on_hover_text`] with the text from `text`, called only on hover.
    fn on_hover_text_with(self, text: impl FnOnce() -> String) -> Self;
}

impl HoverTextWith for egui::Response {
    fn on_hover_text_with(self, text: impl FnOnce() -> String) -> Self {
        self.on_hover_ui(|ui| {
            ui.label(text());
        })
    }
}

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
    /// The viewport's pictures: A's, then B's beside it in side-by-side compare.
    pub pictures: Vec<Rect>,
}

impl Default for PanelRects {
    fn default() -> Self {
        Self {
            tools: Rect::NOTHING,
            tabs: Rect::NOTHING,
            viewport: Rect::NOTHING,
            legend: None,
            plots: Vec::new(),
            pictures: Vec::new(),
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
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Confirm {
    /// Reset to the scenario's start.
    Reset,
    /// Quit the sandbox.
    Quit,
    /// Open this file as the session (File › Open, a drop).
    Open(PathBuf),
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
    /// The block models the viewports draw with (reloaded when their files change).
    pub models: ModelWatch,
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
    /// The timeline bar under the viewport.
    pub timeline: Timeline,
    /// The Open window and the File menu's recent files.
    pub opening: Opening,
    /// Whether a pointer button was held or a field had the keyboard at the end of the last
    /// frame: tuning changes made meanwhile are one action to undo.
    gesture: bool,
    /// The preview under the cursor and the trails of bodies in flight.
    previews: preview::PreviewState,
    /// Whether the tool previews what it will touch under the cursor (the tool panel's
    /// checkbox; off, the picture under the cursor is the hull alone).
    pub show_previews: bool,
    /// Whether the calibration sheet's own window is open (Open large).
    pub sheet_large: bool,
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
        let opening = Opening { journal: session.journal_path.clone(), ..Default::default() };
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
            models: ModelWatch::default(),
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
            timeline: Timeline::default(),
            opening,
            gesture: false,
            previews: preview::PreviewState::default(),
            show_previews: true,
            sheet_large: false,
        }
    }

    /// Does what a click with the current tool on `hit` does.
    pub fn click(&mut self, hit: &Hit) {
        if self.tool != Tool::Inspect {
            self.unexported = true;
        }
        let eye = self.orbit.camera().eye;
        let config = self.session.config().clone();
        let world = &mut self.session.built.sim.world;
        match act_in(self.tool, &self.params, hit, eye, &config, world) {
            ToolAction::Events(events) => {
                let n = events.len();
                self.session.measure_next(self.tool, hit.grid, hit.cell);
                // One action: undo takes the click's events back together.
                self.session.queue_action(events);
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
            ToolAction::Place(spec) => match self.session.place_block(hit.grid, spec) {
                Ok(()) => {
                    self.generation += 1;
                    self.requests.rebuild = true;
                    self.status = "placed a block (the scenario's start now has it)".into();
                }
                Err(e) => self.status = format!("cannot place: {e}"),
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
        if !self.gesture {
            // The drag or the typing is over: the next tuning change is a new action.
            self.session.close_action();
        }
        let (_, alpha) = self.session.advance_with(dt, |s| after_tick(&mut s.built.sim.world));
        self.tick_fraction = alpha;
        self.show_effect();
        self.run_to_frame(&mut after_tick);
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
        self.dropped_files_ui(&ctx);
        self.confirm_ui(&ctx);
        self.open_window_ui(&ctx);
        self.sheet_window_ui(&ctx, sheet_texture);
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
            // The timeline: as wide as the picture above it (no side margins of its own).
            egui::Panel::bottom("timeline")
                .resizable(false)
                .frame(
                    egui::Frame::new().inner_margin(egui::Margin { top: 4, ..Default::default() }),
                )
                .show(ui, |ui| self.timeline_ui(ui));
            size = self.viewport_ui(ui, texture, compare_texture);
        });
        self.layout.viewport = central.response.rect;
        self.gesture = ctx.input(|i| i.pointer.any_down()) || ctx.memory(|m| m.focused().is_some());
        size
    }
}

/// The block models the viewports draw with, followed on disk: a model map and the files it
/// names. A change that loads replaces the models; one that does not keeps the last good ones
/// and says why.
#[derive(Clone, Debug, Default)]
pub struct ModelWatch {
    /// The model map (`None`: every block a cube).
    pub path: Option<PathBuf>,
    /// The models of the last map that loaded.
    pub good: Option<crate::render::model::ModelSet>,
    /// Bumped whenever `good` changes: the viewports make their renderers again.
    pub version: u64,
    /// Why the last load failed (the good models stay).
    pub error: Option<String>,
    /// The watched files' modification times at the last load.
    stamp: Vec<Option<SystemTime>>,
}

impl ModelWatch {
    /// Loads the map at `path` (a bad one is an error: nothing to keep yet).
    pub fn open(path: PathBuf) -> Result<Self, crate::render::AssetError> {
        let set = crate::render::model::ModelSet::load(&path)?;
        let mut w = Self { path: Some(path), version: 1, ..Self::default() };
        w.stamp = w.files_stamp(&set);
        w.good = Some(set);
        Ok(w)
    }

    /// The files a model set came from, with their modification times: the map, each model's
    /// OBJ, the .mtl beside it and its textures.
    fn files_stamp(&self, set: &crate::render::model::ModelSet) -> Vec<Option<SystemTime>> {
        let mut files: Vec<PathBuf> = self.path.iter().cloned().collect();
        for m in &set.models {
            files.push(m.path.clone());
            files.push(m.path.with_extension("mtl"));
            files.extend(m.images.iter().cloned());
        }
        files.iter().map(|f| mtime(f)).collect()
    }

    /// Loads the map again where one of its files changed; returns a status line when it did
    /// (the reload, or why the last good models stay).
    pub fn poll(&mut self) -> Option<String> {
        let path = self.path.clone()?;
        let now = match &self.good {
            Some(set) => self.files_stamp(set),
            None => vec![mtime(&path)],
        };
        if now == self.stamp {
            return None;
        }
        self.stamp = now;
        match crate::render::model::ModelSet::load(&path) {
            Ok(set) => {
                self.stamp = self.files_stamp(&set);
                self.good = Some(set);
                self.version += 1;
                self.error = None;
                Some(format!("models reloaded from {}", path.display()))
            }
            Err(e) => {
                let line = format!("models not reloaded, the last good ones stay: {e}");
                self.error = Some(e.to_string());
                Some(line)
            }
        }
    }
}
