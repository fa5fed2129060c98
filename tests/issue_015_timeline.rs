//! The sandbox had no timeline: a tick field and Jump in the top bar, nothing showing where the
//! scenario's events or the designer's fell, no way back one tick, and nothing saying that an
//! event at tick t only shows from tick t+1 on. The bar under the viewport now shows them, a
//! click or a drag goes to a tick (back from keyframes, forward by running ticks a frame's
//! worth at a time), `‹ step` / `,` go one tick back. These tests place the marks by hand from
//! the bar's rect and span, and check the hashes a jump reaches against the ones recorded.

use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::{BAR_INSET, LEGEND, RUN_TO_TICKS_PER_FRAME, SandboxUi, TimelineMark};
use dentlab::scenario::parse_scenario;
use dentlab_components::bones::BoneStorage;
use dentlab_components::events::{BlockAction, BlockEvent, SimEvent};
use dentlab_components::grid::GridId;
use egui::{Key, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::IVec3;
use std::path::Path;

mod sandbox_support;
use sandbox_support::harness;

/// A hollow 10 × 5 × 4 m hull of 1 m light armour (its roof at z = 6.5 m) with `events`,
/// running `ticks` ticks at 60 ticks a second.
fn scenario(events: &str, ticks: u64) -> Session {
    let text = format!(
        r#"(
    name: "timeline",
    seed: 1,
    grids: [(blocks: [Hull(kind: "light_armor", size: 1.0, from: (0, 0, 10), count: (10, 5, 4))])],
    events: [{events}],
    ticks: {ticks},
)"#
    );
    let loaded = parse_scenario(Path::new("timeline.ron"), &text).expect("scenario");
    Session::new(loaded, None, None).expect("session")
}

const BLAST_AT_15_AND_45: &str = r#"
    (tick: 15, event: Explosion(at: (5.0, 2.5, 6.5), kind: "warhead", radius_m: 2.5, damage: 600.0)),
    (tick: 45, event: Remove(cell: (0, 0, 10))),
"#;

/// The largest |offset| of grid 0's bones.
fn largest_offset(ui: &mut SandboxUi) -> f32 {
    let w = &mut ui.session.built.sim.world;
    let mut q = w.query::<(&GridId, &BoneStorage)>();
    let (_, b) = q.iter(w).find(|(id, _)| **id == GridId(0)).expect("grid 0");
    b.iter_stored().map(|(_, o)| o.length()).fold(0.0, f32::max)
}

/// Tick `t`'s x on the bar, worked out by hand: tick 0 stands 6 points in from the bar's
/// left end, the last tick (`span`) 6 points in from its right, evenly between.
fn expected_x(h: &Harness<'static, SandboxUi>, span: u64, t: u64) -> f32 {
    let bar = h.state().timeline.bar;
    bar.left() + 6.0 + (bar.width() - 12.0) * t as f32 / span as f32
}

fn bar_point(h: &Harness<'static, SandboxUi>, span: u64, t: u64) -> Pos2 {
    Pos2::new(expected_x(h, span, t), h.state().timeline.bar.center().y)
}

/// A click at `p`: the pointer there, pressed, released.
fn click_at(h: &mut Harness<'static, SandboxUi>, p: Pos2) {
    h.hover_at(p);
    h.drag_at(p);
    h.drop_at(p);
    h.run_steps(2);
}

/// Frames until the run to a tick is done (at most `frames`), with the ticks each ran.
fn run_frames(h: &mut Harness<'static, SandboxUi>, frames: usize) -> Vec<u64> {
    let mut ran = Vec::new();
    for _ in 0..frames {
        if h.state().timeline.run_to.is_none() {
            break;
        }
        let before = h.state().session.tick();
        h.step();
        ran.push(h.state().session.tick() - before);
    }
    ran
}

#[test]
fn the_bar_spans_the_viewport_under_the_picture() {
    let mut h = harness(SandboxUi::new(scenario("", 60), None));
    h.run_steps(2);
    let (bar, viewport) = (h.state().timeline.bar, h.state().layout.viewport);
    assert_eq!(BAR_INSET, 6.0);
    // The picture's width: the central area's, less its 8-point margins.
    assert_eq!(bar.left(), viewport.left() + 8.0, "{bar:?} {viewport:?}");
    assert_eq!(bar.right(), viewport.right() - 8.0, "{bar:?} {viewport:?}");
    // At the bottom of the central area: the picture above it, 48–90 points of bar.
    assert!(viewport.bottom() - bar.top() <= 90.0, "{bar:?} in {viewport:?}");
    assert!(viewport.bottom() - bar.top() >= 30.0, "{bar:?} in {viewport:?}");
    assert_eq!(h.state().timeline.span, 60);
    // The legend says how ticks count.
    h.get_by_label(
        "an event at tick t shows from tick t+1 on; playing stops at the end, Play plays on past it",
    );
    assert!(LEGEND.starts_with("an event at tick t shows from tick t+1 on"));
}

#[test]
fn marks_stand_at_the_ticks_of_the_scenarios_events_and_the_designers() {
    let mut s = scenario(BLAST_AT_15_AND_45, 60);
    for _ in 0..20 {
        s.step();
    }
    // The designer's: a block destroyed on tick 20 (given to the 21st tick run) …
    s.queue(SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(20, 8, 25),
        action: BlockAction::DestroyByDamage,
    }));
    s.step();
    // … and a tuning change at tick 21.
    let mut c = s.config().clone();
    c.bone_deformation.max_bone_offset_m *= 0.5;
    s.set_config(c).expect("tuning");
    let mut h = harness(SandboxUi::new(s, None));
    h.run_steps(2);
    // The span is the scenario's 60 ticks (21 reached).
    assert_eq!(h.state().timeline.span, 60);
    let marks = h.state().timeline.marks.clone();
    let want = [(15, false), (45, false), (20, true), (21, true)];
    assert_eq!(marks.len(), want.len(), "{marks:?}");
    for (m, (tick, user)) in marks.iter().zip(want) {
        let x = expected_x(&h, 60, tick);
        assert_eq!((m.tick, m.user, m.events), (tick, user, 1), "{m:?}");
        assert!((m.x - x).abs() < 0.01, "tick {tick}: drawn at {}, expected {x}", m.x);
    }
    // 15/60 of the way along: a quarter.
    let bar = h.state().timeline.bar;
    let quarter = bar.left() + 6.0 + (bar.width() - 12.0) / 4.0;
    assert!((marks[0].x - quarter).abs() < 0.01);
    let _: &TimelineMark = &marks[0];
}

#[test]
fn hovering_a_mark_says_its_events_in_words_and_when_they_show() {
    let mut h = harness(SandboxUi::new(scenario(BLAST_AT_15_AND_45, 60), None));
    h.run_steps(2);
    h.hover_at(bar_point(&h, 60, 15));
    h.run_steps(2);
    assert_eq!(
        h.state().timeline.hover_text.as_deref(),
        Some(
            "tick 15 (0.25 s)\n\
             tick 15: explosion at (5.0, 2.5, 6.5) m, radius 2.5 m, damage 600 (the scenario's)\n\
             applied during tick 16, seen from tick 16 on\n\
             click: run to it"
        )
    );
    // Anywhere else: the tick under the cursor, in ticks and seconds.
    h.hover_at(bar_point(&h, 60, 30));
    h.run_steps(2);
    assert_eq!(
        h.state().timeline.hover_text.as_deref(),
        Some("tick 30 (0.50 s)\nclick: run to it")
    );
}

#[test]
fn an_event_at_tick_t_does_nothing_by_tick_t_and_shows_at_tick_t_plus_1() {
    let blast =
        r#"(tick: 30, event: Explosion(at: (5.0, 2.5, 6.5), kind: "warhead", radius_m: 2.5))"#;
    let mut h = harness(SandboxUi::new(scenario(blast, 60), None));
    h.state_mut().session.frame_budget = false;
    h.run_steps(2);
    // Run to tick 30 by a click on the bar: 30 ticks, nothing moved.
    let p = bar_point(&h, 60, 30);
    click_at(&mut h, p);
    run_frames(&mut h, 10);
    assert_eq!(h.state().session.tick(), 30);
    assert_eq!(largest_offset(h.state_mut()), 0.0);
    assert!(h.state().session.recorded.iter().all(|r| r.events.is_empty()));
    // The mark says when it shows.
    let words = dentlab::sandbox::ui::tick_events_text(&h.state().session, 30).expect("events");
    assert!(words.ends_with("applied during tick 31, seen from tick 31 on"), "{words}");
    // One tick more (step ›): the 31st tick applies it and the bones have moved.
    h.get_by_label("step ›").click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 31);
    assert!(largest_offset(h.state_mut()) > 0.0);
    let rec = &h.state().session.recorded[30];
    assert_eq!((rec.tick, rec.events.len()), (31, 1));
    assert!(matches!(rec.events[0], SimEvent::Explosion(_)));
}

#[test]
fn a_click_on_the_bar_goes_back_to_the_tick_with_its_recorded_hash() {
    let mut s = scenario(BLAST_AT_15_AND_45, 60);
    for _ in 0..40 {
        s.step();
    }
    let hash12 = s.recorded[11].hash;
    let mut h = harness(SandboxUi::new(s, None));
    h.run_steps(2);
    let generation = h.state().generation;
    let p = bar_point(&h, 60, 12);
    click_at(&mut h, p);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (12, hash12));
    assert_eq!(h.state().generation, generation + 1, "the world was replaced");
    assert!(h.state().timeline.run_to.is_none());
    // The marks after it stay: the scenario's events come again on their ticks.
    assert_eq!(h.state().timeline.marks.len(), 2);
}

#[test]
fn step_back_then_step_forward_comes_back_to_the_same_hash() {
    let mut s = scenario(
        r#"(tick: 11, event: Explosion(at: (5.0, 2.5, 6.5), kind: "warhead", radius_m: 2.5))"#,
        60,
    );
    for _ in 0..12 {
        s.step();
    }
    let (hash11, hash12) = (s.recorded[10].hash, s.recorded[11].hash);
    assert_ne!(hash11, hash12);
    let mut h = harness(SandboxUi::new(s, None));
    h.run_steps(2);
    h.get_by_label("‹ step").click();
    h.run_steps(2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (11, hash11));
    // Forward again: the scenario's tick-11 explosion is given to the 12th tick again.
    h.get_by_label("step ›").click();
    h.run_steps(2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (12, hash12));
    // The keys do the same: `,` back, `.` forward.
    h.key_press(Key::Comma);
    h.run_steps(2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (11, hash11));
    h.key_press(Key::Period);
    h.run_steps(2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (12, hash12));
    // At tick 0 there is nothing before.
    h.state_mut().go_to_tick(0);
    h.run_steps(1);
    h.get_by_label("‹ step").click();
    h.run_steps(2);
    assert_eq!(h.state().session.tick(), 0);
    assert_eq!(h.state().status, "at tick 0: there is no tick before it");
}

#[test]
fn dragging_forward_runs_the_ticks_over_frames_of_at_most_64_ticks() {
    let mut h = harness(SandboxUi::new(scenario("", 300), None));
    h.state_mut().session.frame_budget = false;
    h.run_steps(2);
    assert_eq!(RUN_TO_TICKS_PER_FRAME, 64);
    let (from, to) = (bar_point(&h, 300, 0), bar_point(&h, 300, 250));
    h.hover_at(from);
    h.drag_at(from);
    h.run_steps(1);
    h.hover_at(Pos2::new((from.x + to.x) / 2.0, from.y));
    h.hover_at(to);
    h.run_steps(1);
    // While dragging nothing runs: the target is shown under the cursor.
    assert_eq!(h.state().session.tick(), 0);
    assert_eq!(h.state().timeline.target, Some(250));
    // Dropped: the release picks the tick, the next frame runs the first 64 of 250 ticks.
    h.drop_at(to);
    h.step();
    assert_eq!(h.state().timeline.run_to, Some(250));
    assert_eq!(h.state().session.tick(), 64);
    assert_eq!(h.state().status, "running to tick 250: 186 left (Esc or a click stops)");
    // Then 64 + 64 + 58, a frame each.
    let mut ran = Vec::new();
    let mut said = Vec::new();
    for _ in 0..10 {
        if h.state().timeline.run_to.is_none() {
            break;
        }
        let before = h.state().session.tick();
        h.step();
        ran.push(h.state().session.tick() - before);
        said.push(h.state().status.clone());
    }
    assert_eq!(ran, [64, 64, 58]);
    assert_eq!(said[0], "running to tick 250: 122 left (Esc or a click stops)");
    assert_eq!(said[2], "at tick 250");
    assert_eq!(h.state().session.tick(), 250);
    assert!(!h.state().session.playing);
    // The hashes are the run's own: jumping back to 100 reaches the recorded one.
    let hash100 = h.state().session.recorded[99].hash;
    h.state_mut().go_to_tick(100);
    assert_eq!(h.state().session.hash, hash100);
}

#[test]
fn with_the_frame_budget_on_no_frame_runs_more_than_64_ticks() {
    let mut h = harness(SandboxUi::new(scenario("", 300), None));
    h.run_steps(2);
    h.state_mut().go_to_tick(300);
    let ran = run_frames(&mut h, 40);
    assert!(ran.iter().all(|&n| (1..=64).contains(&n)), "{ran:?}");
    assert!(ran.len() >= 5, "300 ticks in frames of at most 64: {ran:?}");
    assert_eq!(h.state().session.tick(), 300);
}

#[test]
fn esc_stops_running_to_a_tick_where_it_is() {
    let mut h = harness(SandboxUi::new(scenario("", 300), None));
    h.state_mut().session.frame_budget = false;
    h.run_steps(2);
    h.state_mut().go_to_tick(300);
    h.step();
    assert_eq!(h.state().session.tick(), 64);
    h.key_press(Key::Escape);
    h.run_steps(3);
    assert!(h.state().timeline.run_to.is_none());
    // The frame the key came in runs first (64 more), then nothing.
    assert_eq!(h.state().session.tick(), 128);
    assert_eq!(h.state().status, "stopped at tick 128");
}

#[test]
fn the_bar_goes_past_the_end_when_play_plays_on() {
    let mut s = scenario("", 30);
    for _ in 0..30 {
        s.step();
    }
    let mut h = harness(SandboxUi::new(s, None));
    h.run_steps(2);
    assert_eq!(h.state().timeline.span, 30);
    // Forward past the end is not the scenario's: the click runs nothing.
    h.state_mut().go_to_tick(40);
    assert!(h.state().timeline.run_to.is_none());
    // Play at the end plays on; the bar grows with the ticks reached.
    h.state_mut().session.toggle_play();
    assert!(h.state().session.play_on);
    h.state_mut().session.playing = false;
    for _ in 0..10 {
        h.state_mut().session.step();
    }
    h.run_steps(2);
    assert_eq!(h.state().timeline.span, 40);
    let x_end = expected_x(&h, 40, 30);
    let bar = h.state().timeline.bar;
    assert!((x_end - (bar.left() + 6.0 + (bar.width() - 12.0) * 0.75)).abs() < 0.01);
}

#[test]
fn dragging_back_jumps_at_most_every_quarter_second_then_where_it_stops() {
    let mut s = scenario(BLAST_AT_15_AND_45, 60);
    for _ in 0..40 {
        s.step();
    }
    let hash10 = s.recorded[9].hash;
    let mut h = harness(SandboxUi::new(s, None));
    h.run_steps(2);
    assert_eq!(dentlab::sandbox::ui::DRAG_JUMP_EVERY_S, 0.25);
    let generation = h.state().generation;
    let from = bar_point(&h, 60, 40);
    h.hover_at(from);
    h.drag_at(from);
    h.run_steps(1);
    // Six moves, a frame each 1/60 s apart (the harness's frames are 0.25 s apart unless
    // told): 0.1 s of drag, so one jump (at the first move).
    let t0 = 100.0;
    for (k, t) in [35, 30, 25, 20, 15, 10].into_iter().enumerate() {
        h.hover_at(bar_point(&h, 60, t));
        h.input_mut().time = Some(t0 + k as f64 / 60.0);
        h.step();
    }
    assert_eq!(h.state().timeline.target, Some(10));
    assert_eq!(h.state().generation, generation + 1, "one jump while dragging");
    assert_eq!(h.state().session.tick(), 35);
    // Dropped: the last one.
    h.drop_at(bar_point(&h, 60, 10));
    h.run_steps(1);
    assert_eq!(h.state().generation, generation + 2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (10, hash10));
}

#[test]
fn every_kind_of_event_reads_in_words_with_its_units() {
    use dentlab::sandbox::ui::event_words;
    use dentlab_components::events::{Explosion, FireProjectile, Impact, ThrowImpactor};
    use dentlab_components::falloff::Falloff;
    use glam::Vec3;
    let block =
        |action| SimEvent::Block(BlockEvent { grid: GridId(0), cell: IVec3::new(1, 2, 3), action });
    assert_eq!(
        event_words(&block(BlockAction::DestroyByDamage)),
        "destroy the block at cell (1, 2, 3)"
    );
    assert_eq!(
        event_words(&block(BlockAction::Damage(80.0))),
        "damage 80 to the block at cell (1, 2, 3)"
    );
    assert_eq!(event_words(&block(BlockAction::Remove)), "remove the block at cell (1, 2, 3)");
    assert_eq!(
        event_words(&block(BlockAction::Grind(200.0))),
        "grind 200 integrity off the block at cell (1, 2, 3)"
    );
    assert_eq!(
        event_words(&block(BlockAction::Repair(0.5))),
        "repair the block at cell (1, 2, 3), 50 % of the way back to rest"
    );
    let blast = Explosion {
        grid: GridId(2),
        centre_m: Vec3::new(1.0, 2.0, 0.5),
        radius_m: 2.5,
        damage: 600.0,
        deformation_intensity: 0.5,
        falloff: Falloff::default(),
    };
    assert_eq!(
        event_words(&SimEvent::Explosion(blast)),
        "explosion at (1.0, 2.0, 0.5) m, radius 2.5 m, damage 600 on grid 2"
    );
    let hit = Impact {
        grid: GridId(0),
        point_m: Vec3::new(1.0, 1.0, 1.25),
        normal: Vec3::Z,
        impulse: 3000.0,
    };
    assert_eq!(
        event_words(&SimEvent::Impact(hit)),
        "impact at (1.0, 1.0, 1.25) m, normal (0.0, 0.0, 1.0), impulse 3000 N·s"
    );
    let shot = FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-10.0, 1.1, 1.1),
        direction: Vec3::X,
        kind: "large_caliber".into(),
        speed_mps: Some(900.0),
    };
    assert_eq!(
        event_words(&SimEvent::FireProjectile(shot)),
        "large_caliber round fired from (-10.0, 1.1, 1.1) m towards (1.0, 0.0, 0.0) at 900 m/s"
    );
    let body = ThrowImpactor {
        grid: GridId(0),
        origin_m: Vec3::new(1.5, 1.5, 4.0),
        velocity_mps: Vec3::new(0.0, 0.0, -12.0),
        mass_kg: 250.0,
        radius_m: 0.4,
        restitution: 0.0,
    };
    assert_eq!(
        event_words(&SimEvent::ThrowImpactor(body)),
        "250 kg body (radius 0.4 m) thrown from (1.5, 1.5, 4.0) m at (0.0, 0.0, -12.0) m/s"
    );
}

#[test]
fn marks_closer_than_a_pixel_share_one_mark_per_column() {
    // An event on each of 2,000 ticks, on a bar about 700 points wide.
    let events: String =
        (0..2000).map(|t| format!("(tick: {t}, event: Remove(cell: (0, 0, 10))),")).collect();
    let mut h = harness(SandboxUi::new(scenario(&events, 2000), None));
    h.run_steps(2);
    let bar = h.state().timeline.bar;
    let marks = h.state().timeline.marks.clone();
    assert!(marks.len() as f32 <= bar.width() + 1.0, "{} marks on {bar:?}", marks.len());
    assert!(marks.len() > 600, "{}", marks.len());
    assert_eq!(marks.iter().map(|m| m.events).sum::<u64>(), 2000);
    assert!(marks.iter().all(|m| !m.user));
    // Each mark's column holds no other: one mark per pixel at most.
    assert!(marks.windows(2).all(|w| w[1].x.round() > w[0].x.round()));
}
