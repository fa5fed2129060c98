//! The timeline: a bar under the viewport from tick 0 to the scenario's end (or the tick
//! reached, when that is later), with the scenario's events and the designer's on it, the
//! current tick, the scenario's end and the ticks this run has reached. A click or a drag goes
//! to a tick: back by [`Session::jump_to`] (keyframes), forward by running ticks, a frame's
//! worth at a time, so the window keeps answering.
//!
//! Ticks are numbered as the scenario runner numbers them: an event at tick `t` is given to
//! the `t+1`th tick run, so the state after `t` ticks (the bar's tick `t`) does not show it and
//! the state after `t+1` ticks does.

use super::SandboxUi;
use crate::sandbox::session::{FRAME_TICK_BUDGET, MAX_TICKS_PER_FRAME, Session};
use crate::scenario::ConfigSections;
use dentlab_components::events::{BlockAction, SimEvent};
use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, Vec2};
use std::collections::BTreeMap;

/// The height of the bar's track (marks, cursor, the part reached), in points.
pub const TRACK_HEIGHT: f32 = 16.0;

/// The height of the tick labels under the track, in points.
pub const LABELS_HEIGHT: f32 = 14.0;

/// How far tick 0 and the bar's last tick stand in from the track's ends, in points (so the
/// cursor and the marks on them are drawn whole).
pub const BAR_INSET: f32 = 6.0;

/// While dragging on the bar, the session goes back to the tick under the cursor at most this
/// often (seconds); forward targets and the last one wait for the drag to stop.
pub const DRAG_JUMP_EVERY_S: f64 = 0.25;

/// The most ticks one frame runs towards a tick clicked ahead (the frame's wall-time budget,
/// [`FRAME_TICK_BUDGET`], may stop it sooner).
pub const RUN_TO_TICKS_PER_FRAME: u32 = MAX_TICKS_PER_FRAME;

/// How many events the hover text lists at most (the rest are counted).
pub const HOVER_LINES: usize = 12;

/// The colour of the scenario's own events (its timeline and `Configure` changes).
pub const SCENARIO_COLOUR: Color32 = Color32::from_rgb(240, 170, 40);

/// The colour of the designer's events (tools, tuning).
pub const USER_COLOUR: Color32 = Color32::from_rgb(80, 200, 255);

/// The legend line under the bar.
pub const LEGEND: &str =
    "an event at tick t shows from tick t+1 on; playing stops at the end, Play plays on past it";

/// One mark drawn on the bar: the events of the ticks that fall in one column of pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimelineMark {
    /// The first tick in the column with events of this kind.
    pub tick: u64,
    /// Where it is drawn, in points.
    pub x: f32,
    /// The designer's (tools, tuning) rather than the scenario's.
    pub user: bool,
    /// How many events (configuration changes included) the column holds.
    pub events: u64,
}

/// The timeline's state between frames.
#[derive(Clone, Debug)]
pub struct Timeline {
    /// The track as the last frame drew it, in points.
    pub bar: Rect,
    /// The bar's last tick: max(the scenario's end, the tick reached), at least 1.
    pub span: u64,
    /// The marks the last frame drew, scenario's first, each in tick order.
    pub marks: Vec<TimelineMark>,
    /// The tick under the cursor while dragging on the bar (where the drag goes when it stops).
    pub target: Option<u64>,
    /// The tick being run to, a frame's worth of ticks at a time.
    pub run_to: Option<u64>,
    /// Ticks run towards [`Self::run_to`] at the last frame.
    pub last_run: u32,
    /// What the pointer's hover over the bar says (the tick, and any events there), last frame.
    pub hover_text: Option<String>,
    /// When the drag last went back to a tick (the `Ui`'s time, seconds).
    drag_jumped_at: f64,
    /// The marks as counted, by (tick, designer's), and what they were counted from.
    counted: BTreeMap<(u64, bool), u64>,
    counted_of: Option<(u64, u64, u64, usize, usize)>,
    /// The bar ([`Self::bar`]'s left and width, [`Self::span`]) the marks were placed on: they
    /// are placed again only when it or the counts change.
    marks_of: Option<(f32, f32, u64)>,
}

impl Default for Timeline {
    fn default() -> Self {
        Self {
            bar: Rect::NOTHING,
            span: 1,
            marks: Vec::new(),
            target: None,
            run_to: None,
            last_run: 0,
            hover_text: None,
            drag_jumped_at: f64::NEG_INFINITY,
            counted: BTreeMap::new(),
            counted_of: None,
            marks_of: None,
        }
    }
}

impl Timeline {
    /// Where `tick` stands on the bar of the last frame, in points.
    pub fn x_of(&self, tick: u64) -> f32 {
        tick_x(self.bar, self.span, tick)
    }

    /// The tick at `x` on the bar of the last frame.
    pub fn tick_at(&self, x: f32) -> u64 {
        x_tick(self.bar, self.span, x)
    }
}

/// Where `tick` stands on a track `bar` showing ticks 0 ..= `span`.
pub fn tick_x(bar: Rect, span: u64, tick: u64) -> f32 {
    let w = (bar.width() - 2.0 * BAR_INSET).max(1.0);
    bar.left() + BAR_INSET + w * (tick.min(span) as f64 / span.max(1) as f64) as f32
}

/// The tick nearest `x` on a track `bar` showing ticks 0 ..= `span`.
pub fn x_tick(bar: Rect, span: u64, x: f32) -> u64 {
    let w = (bar.width() - 2.0 * BAR_INSET).max(1.0);
    let f = ((x - bar.left() - BAR_INSET) / w).clamp(0.0, 1.0) as f64;
    ((f * span.max(1) as f64).round() as u64).min(span.max(1))
}

/// `tick` in seconds at `rate` ticks a second: `1.5 s`, `2 s`.
pub fn seconds_text(tick: u64, rate: u32) -> String {
    let rate = rate.max(1) as u64;
    if tick.is_multiple_of(rate) {
        format!("{} s", tick / rate)
    } else {
        format!("{:.2} s", tick as f64 / rate as f64)
    }
}

/// A coordinate to the centimetre, with one decimal at least: `1.0`, `1.25`, `-0.5` (no
/// `-0.0`).
fn coordinate(v: f32) -> String {
    let v = if v.abs() < 0.005 { 0.0 } else { v };
    let s = format!("{v:.2}");
    match s.strip_suffix('0') {
        Some(t) => t.to_string(),
        None => s,
    }
}

/// A point in metres, as the hover text writes it: `(1.0, 2.0, 0.5)`.
fn metres(v: glam::Vec3) -> String {
    format!("({}, {}, {})", coordinate(v.x), coordinate(v.y), coordinate(v.z))
}

/// An event in words: `explosion at (1.0, 2.0, 0.5) m, radius 2.5 m, damage 600`.
pub fn event_words(e: &SimEvent) -> String {
    let (grid, text) = match e {
        SimEvent::Block(b) => {
            let at = format!("the block at cell ({}, {}, {})", b.cell.x, b.cell.y, b.cell.z);
            let text = match b.action {
                BlockAction::DestroyByDamage => format!("destroy {at}"),
                BlockAction::Damage(x) => format!("damage {x} to {at}"),
                BlockAction::Remove => format!("remove {at}"),
                BlockAction::Grind(x) => format!("grind {x} integrity off {at}"),
                BlockAction::Repair(f) => {
                    format!("repair {at}, {:.0} % of the way back to rest", f * 100.0)
                }
            };
            (b.grid, text)
        }
        SimEvent::Explosion(x) => (
            x.grid,
            format!(
                "explosion at {} m, radius {} m, damage {}",
                metres(x.centre_m),
                x.radius_m,
                x.damage
            ),
        ),
        SimEvent::Impact(i) => (
            i.grid,
            format!(
                "impact at {} m, normal {}, impulse {} N·s",
                metres(i.point_m),
                metres(i.normal),
                i.impulse
            ),
        ),
        SimEvent::FireProjectile(p) => {
            let speed = p.speed_mps.map_or(String::new(), |s| format!(" at {s} m/s"));
            (
                p.grid,
                format!(
                    "{} round fired from {} m towards {}{speed}",
                    p.kind,
                    metres(p.origin_m),
                    metres(p.direction)
                ),
            )
        }
        SimEvent::ThrowImpactor(t) => (
            t.grid,
            format!(
                "{} kg body (radius {} m) thrown from {} m at {} m/s",
                t.mass_kg,
                t.radius_m,
                metres(t.origin_m),
                metres(t.velocity_mps)
            ),
        ),
    };
    if grid.0 == 0 { text } else { format!("{text} on grid {}", grid.0) }
}

/// A configuration change in words: the sections it replaces.
pub fn config_words(c: &ConfigSections) -> String {
    let names: Vec<&str> = [
        (c.cube_grid_deformation.is_some(), "cube_grid_deformation"),
        (c.bone_deformation.is_some(), "bone_deformation"),
        (c.random_deformation.is_some(), "random_deformation"),
        (c.explosion.is_some(), "explosion"),
        (c.projectiles.is_some(), "projectiles"),
        (c.grid_impact_damage_settings.is_some(), "grid_impact_damage_settings"),
        (c.blocks.is_some(), "blocks"),
    ]
    .into_iter()
    .filter_map(|(on, n)| on.then_some(n))
    .collect();
    if names.is_empty() {
        "configuration change (no section)".into()
    } else {
        format!("configuration change: {}", names.join(", "))
    }
}

/// The scenario's events of tick `t` (0-based, as the scenario names it), in order.
fn scenario_events(s: &Session, t: u64) -> &[(u64, SimEvent)] {
    let tl = &s.built.timeline;
    let lo = tl.partition_point(|(at, _)| *at < t);
    let hi = tl.partition_point(|(at, _)| *at <= t);
    &tl[lo..hi.max(lo)]
}

/// The designer's events given on tick `t`: the recorded inputs of that tick the scenario did
/// not make (the queued ones, for the tick to come).
fn user_events(s: &Session, t: u64) -> Vec<SimEvent> {
    if t == s.tick() {
        return s.queued().to_vec();
    }
    // The recorded tick that ran tick `t`'s inputs is numbered `t + 1` (the run's ticks are
    // in order, from the tick it started at).
    let Some(rec) = recorded_at(s, t) else {
        return Vec::new();
    };
    let mut own: Vec<&SimEvent> = scenario_events(s, t).iter().map(|(_, e)| e).collect();
    let mut mine = Vec::new();
    for e in &rec.events {
        if let Some(i) = own.iter().position(|x| *x == e) {
            own.remove(i);
        } else {
            mine.push(e.clone());
        }
    }
    mine
}

/// The recorded tick given tick `t`'s inputs (numbered `t + 1`), if this run has it.
fn recorded_at(s: &Session, t: u64) -> Option<&crate::replay::RecordedTick> {
    let r = &s.recorded;
    let i = r.partition_point(|rec| rec.tick <= t);
    r.get(i).filter(|rec| rec.tick == t + 1)
}

/// Every tick with events, by (tick, designer's): how many.
fn count_marks(s: &Session) -> BTreeMap<(u64, bool), u64> {
    let mut m = BTreeMap::new();
    for (t, _) in &s.built.timeline {
        *m.entry((*t, false)).or_insert(0) += 1;
    }
    for (t, _) in &s.built.configs {
        *m.entry((*t, false)).or_insert(0) += 1;
    }
    for rec in &s.recorded {
        let t = rec.tick.saturating_sub(1);
        if rec.events.is_empty() {
            continue;
        }
        // The scenario's own events of the tick come first in its inputs; the rest are the
        // designer's (the multiset difference, as a re-run after an edit takes them).
        let own = scenario_events(s, t).len();
        let n = if own == 0 { rec.events.len() } else { user_events(s, t).len() };
        if n > 0 {
            *m.entry((t, true)).or_insert(0) += n as u64;
        }
    }
    for (t, _) in s.tuned() {
        *m.entry((*t, true)).or_insert(0) += 1;
    }
    if !s.queued().is_empty() {
        *m.entry((s.tick(), true)).or_insert(0) += s.queued().len() as u64;
    }
    m
}

/// What the bar's hover says about tick `t`: each event of it in words (the scenario's, then
/// the designer's), and when it shows. `None` when the tick has none.
pub fn tick_events_text(s: &Session, t: u64) -> Option<String> {
    let mut lines: Vec<String> = Vec::new();
    for (at, c) in &s.built.configs {
        if *at == t {
            lines.push(format!("tick {t}: {} (the scenario's)", config_words(c)));
        }
    }
    for (_, e) in scenario_events(s, t) {
        lines.push(format!("tick {t}: {} (the scenario's)", event_words(e)));
    }
    for (at, c) in s.tuned() {
        if *at == t {
            lines.push(format!("tick {t}: your tuning, {}", config_words(c)));
        }
    }
    for e in user_events(s, t) {
        lines.push(format!("tick {t}: {} (yours)", event_words(&e)));
    }
    if lines.is_empty() {
        return None;
    }
    let n = lines.len();
    lines.truncate(HOVER_LINES);
    if n > HOVER_LINES {
        lines.push(format!("… and {} more", n - HOVER_LINES));
    }
    let seen = t + 1;
    lines.push(format!("applied during tick {seen}, seen from tick {seen} on"));
    Some(lines.join("\n"))
}

impl SandboxUi {
    /// Goes to `tick`: back by [`Session::jump_to`] (the ticks after it are dropped), forward
    /// (up to the scenario's end) by running ticks over the next frames; pauses.
    pub fn go_to_tick(&mut self, tick: u64) {
        let now = self.session.tick();
        self.timeline.run_to = None;
        if tick < now {
            self.jump_field = tick;
            self.jump();
        } else if tick > now {
            let to = tick.min(self.session.end_tick().max(now));
            if to > now {
                self.session.playing = false;
                self.timeline.run_to = Some(to);
                self.status = format!("running to tick {to}: {} left", to - now);
            }
        }
    }

    /// One tick back (`,`): [`Session::jump_to`] the tick before.
    pub fn step_back(&mut self) {
        let now = self.session.tick();
        if now == 0 {
            self.status = "at tick 0: there is no tick before it".into();
            return;
        }
        self.go_to_tick(now - 1);
    }

    /// One tick forward (`.`), paused.
    pub fn step_forward(&mut self) {
        self.timeline.run_to = None;
        self.session.playing = false;
        self.session.step();
        self.show_effect();
    }

    /// Stops running to a tick (Esc, or a click elsewhere), where it is.
    pub fn stop_running_to(&mut self) {
        if self.timeline.run_to.take().is_some() {
            self.status = format!("stopped at tick {}", self.session.tick());
        }
    }

    /// Runs this frame's ticks towards [`Timeline::run_to`]: at most
    /// [`RUN_TO_TICKS_PER_FRAME`], and (with the session's frame budget on) no more than
    /// [`FRAME_TICK_BUDGET`] of wall time. Playing cancels it.
    pub(super) fn run_to_frame(
        &mut self,
        after_tick: &mut impl FnMut(&mut bevy_ecs::world::World),
    ) {
        self.timeline.last_run = 0;
        let Some(to) = self.timeline.run_to else { return };
        if self.session.playing || self.session.tick() >= to {
            self.timeline.run_to = None;
            return;
        }
        let started = std::time::Instant::now();
        let mut n = 0;
        while self.session.tick() < to && n < RUN_TO_TICKS_PER_FRAME {
            self.session.step();
            after_tick(&mut self.session.built.sim.world);
            n += 1;
            if self.session.frame_budget && started.elapsed() >= FRAME_TICK_BUDGET {
                break;
            }
        }
        self.timeline.last_run = n;
        let now = self.session.tick();
        if now >= to {
            self.timeline.run_to = None;
            self.status = format!("at tick {now}");
        } else {
            self.status = format!("running to tick {to}: {} left (Esc or a click stops)", to - now);
        }
    }

    /// The timeline bar: its buttons and tick field, then the track.
    pub(super) fn timeline_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if self.timeline.run_to.is_some() {
            ctx.request_repaint();
        }
        ui.horizontal_wrapped(|ui| {
            if ui.button("‹ step").on_hover_text("one tick back (,)").clicked() {
                self.step_back();
            }
            if ui.button("step ›").on_hover_text("one tick forward (. or N)").clicked() {
                self.step_forward();
            }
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
            let rate = self.session.loaded.scenario.tick_rate;
            ui.monospace(format!("tick {now} ({})", seconds_text(now, rate)));
            if let Some(to) = self.timeline.run_to {
                ui.colored_label(
                    Color32::YELLOW,
                    format!("running to tick {to}: {} left", to.saturating_sub(now)),
                )
                .on_hover_text("Esc or a click stops");
            }
            ui.separator();
            ui.colored_label(SCENARIO_COLOUR, "the scenario's events");
            ui.colored_label(USER_COLOUR, "yours");
            ui.weak(LEGEND);
        });
        self.track_ui(ui);
    }

    fn track_ui(&mut self, ui: &mut egui::Ui) {
        let s = &self.session;
        let now = s.tick();
        let end = s.end_tick();
        let span = end.max(now).max(1);
        let width = ui.available_width().max(2.0 * BAR_INSET + 16.0);
        let (rect, response) = ui.allocate_exact_size(
            Vec2::new(width, TRACK_HEIGHT + LABELS_HEIGHT),
            Sense::click_and_drag(),
        );
        let bar = Rect::from_min_size(rect.min, Vec2::new(rect.width(), TRACK_HEIGHT));
        self.timeline.bar = bar;
        self.timeline.span = span;
        let key = (self.generation, now, s.hash, s.queued().len(), s.tuned().len());
        if self.timeline.counted_of != Some(key) {
            self.timeline.counted = count_marks(s);
            self.timeline.counted_of = Some(key);
            self.timeline.marks_of = None;
        }

        // Input: a press elsewhere stops a run to a tick; on the bar it picks a new one.
        let pressed_elsewhere = ctx_pressed(ui) && !response.is_pointer_button_down_on();
        if pressed_elsewhere {
            self.stop_running_to();
        }
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        if response.drag_started() || response.is_pointer_button_down_on() {
            self.timeline.run_to = None;
        }
        if response.dragged()
            && let Some(p) = pointer
        {
            let t = x_tick(bar, span, p.x);
            self.timeline.target = Some(t);
            let time = ui.input(|i| i.time);
            if t < self.session.tick() && time - self.timeline.drag_jumped_at >= DRAG_JUMP_EVERY_S {
                self.timeline.drag_jumped_at = time;
                self.go_to_tick(t);
            }
        }
        if response.drag_stopped() {
            if let Some(t) = self.timeline.target.take() {
                self.go_to_tick(t);
            }
        } else if response.clicked()
            && let Some(p) = pointer
        {
            self.timeline.target = None;
            self.go_to_tick(x_tick(bar, span, p.x));
        }
        if !response.dragged() && !response.drag_stopped() {
            self.timeline.target = None;
        }

        // Drawing.
        let s = &self.session;
        let now = s.tick();
        let rate = s.loaded.scenario.tick_rate;
        let painter = ui.painter_at(rect);
        let x = |t: u64| tick_x(bar, span, t);
        painter.rect_filled(bar, 2.0, Color32::from_gray(38));
        let reached =
            Rect::from_min_max(Pos2::new(x(0), bar.top()), Pos2::new(x(now), bar.bottom()));
        painter.rect_filled(reached, 0.0, Color32::from_rgb(50, 70, 95));
        // One mark per column of pixels and kind: drawing stays bounded by the bar's width
        // (and the marks are placed again only when the counts or the bar change).
        let placed_on = Some((bar.left(), bar.width(), span));
        if self.timeline.marks_of != placed_on {
            self.timeline.marks_of = placed_on;
            self.timeline.marks = place_marks(&self.timeline.counted, bar, span);
        }
        let mid = bar.center().y;
        for m in &self.timeline.marks {
            let (y0, y1, c) = if m.user {
                (mid, bar.bottom(), USER_COLOUR)
            } else {
                (bar.top(), mid, SCENARIO_COLOUR)
            };
            painter.line_segment([Pos2::new(m.x, y0), Pos2::new(m.x, y1)], Stroke::new(2.0, c));
        }
        // The scenario's end.
        let end_c = Color32::from_rgb(230, 80, 70);
        let ex = x(end);
        painter.line_segment(
            [Pos2::new(ex, bar.top()), Pos2::new(ex, rect.bottom())],
            Stroke::new(1.5, end_c),
        );
        let end_text = if s.play_on { "end (playing on)" } else { "end" };
        let font = FontId::proportional(10.0);
        let label_y = bar.bottom() + 1.0;
        let end_align = if ex > rect.right() - 60.0 { Align2::RIGHT_TOP } else { Align2::LEFT_TOP };
        let end_pos =
            Pos2::new(if end_align == Align2::RIGHT_TOP { ex - 3.0 } else { ex + 3.0 }, label_y);
        painter.text(
            end_pos,
            end_align,
            format!("{end_text} {end} ({})", seconds_text(end, rate)),
            font.clone(),
            end_c,
        );
        // Tick labels: a round step at least 70 points apart.
        let px_per_tick = (x(span) - x(0)) / span as f32;
        let step = label_step(px_per_tick, span);
        let mut t = 0;
        while t <= span {
            let lx = x(t);
            if (lx - ex).abs() > 80.0 || t == 0 {
                painter.line_segment(
                    [Pos2::new(lx, bar.bottom() - 3.0), Pos2::new(lx, bar.bottom())],
                    Stroke::new(1.0, Color32::GRAY),
                );
                painter.text(
                    Pos2::new(lx, label_y),
                    if t == 0 { Align2::LEFT_TOP } else { Align2::CENTER_TOP },
                    format!("{t} · {}", seconds_text(t, rate)),
                    font.clone(),
                    Color32::GRAY,
                );
            }
            t = match t.checked_add(step) {
                Some(n) => n,
                None => break,
            };
        }
        // The current tick, and where a drag or a run goes.
        let cx = x(now);
        painter.line_segment(
            [Pos2::new(cx, bar.top()), Pos2::new(cx, bar.bottom())],
            Stroke::new(2.0, Color32::WHITE),
        );
        painter.add(egui::Shape::convex_polygon(
            vec![
                Pos2::new(cx - 4.0, bar.top()),
                Pos2::new(cx + 4.0, bar.top()),
                Pos2::new(cx, bar.top() + 5.0),
            ],
            Color32::WHITE,
            Stroke::NONE,
        ));
        if let Some(to) = self.timeline.target.or(self.timeline.run_to) {
            let tx = x(to);
            painter.line_segment(
                [Pos2::new(tx, bar.top()), Pos2::new(tx, bar.bottom())],
                Stroke::new(2.0, Color32::YELLOW),
            );
            painter.text(
                Pos2::new(tx, bar.top() + 1.0),
                if tx > rect.right() - 60.0 { Align2::RIGHT_TOP } else { Align2::LEFT_TOP },
                format!(" to {to}"),
                font,
                Color32::YELLOW,
            );
        }

        // Hover: the tick under the cursor, and the events of the marks near it.
        self.timeline.hover_text = None;
        if let Some(p) = response.hover_pos().or(pointer) {
            let t = x_tick(bar, span, p.x);
            let mut text = format!("tick {t} ({})", seconds_text(t, rate));
            let (lo, hi) = (x_tick(bar, span, p.x - 3.0), x_tick(bar, span, p.x + 3.0));
            let mut ticks: Vec<u64> = self
                .timeline
                .counted
                .range((lo, false)..=(hi, true))
                .map(|(&(t, _), _)| t)
                .collect();
            ticks.dedup();
            for t in ticks.into_iter().take(HOVER_LINES) {
                if let Some(words) = tick_events_text(s, t) {
                    text.push('\n');
                    text.push_str(&words);
                }
            }
            if t > now && t <= end.max(now) {
                text.push_str("\nclick: run to it");
            } else if t < now {
                text.push_str("\nclick: go back to it (the ticks after it go)");
            }
            self.timeline.hover_text = Some(text.clone());
            response.on_hover_ui_at_pointer(|ui| {
                ui.label(text);
            });
        }
    }
}

/// The marks of `counted` on a track `bar` showing ticks 0 ..= `span`: the scenario's, then
/// the designer's, one per column of pixels (the first tick of the column, with the events of
/// all its ticks).
fn place_marks(counted: &BTreeMap<(u64, bool), u64>, bar: Rect, span: u64) -> Vec<TimelineMark> {
    let mut marks: Vec<TimelineMark> = Vec::new();
    for user in [false, true] {
        let mut last_col: Option<i64> = None;
        for (&(t, _), &n) in counted.iter().filter(|((_, u), _)| *u == user) {
            let x = tick_x(bar, span, t);
            let col = x.round() as i64;
            if last_col == Some(col)
                && let Some(m) = marks.last_mut()
            {
                m.events += n;
                continue;
            }
            last_col = Some(col);
            marks.push(TimelineMark { tick: t, x, user, events: n });
        }
    }
    marks
}

/// The step between tick labels: the first of 1, 2, 5, 10, 20, 50, … ticks that puts labels
/// at least 70 points apart (or covers the whole span).
pub fn label_step(px_per_tick: f32, span: u64) -> u64 {
    let mut base: u64 = 1;
    loop {
        for m in [1, 2, 5] {
            let s = base.saturating_mul(m);
            if s as f32 * px_per_tick >= 70.0 || s >= span {
                return s;
            }
        }
        base = base.saturating_mul(10);
    }
}

/// Whether a pointer button went down this frame.
fn ctx_pressed(ui: &egui::Ui) -> bool {
    ui.input(|i| i.pointer.any_pressed())
}
