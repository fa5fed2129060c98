//! The speed did nothing and the scenario's end was ignored:
//! - at 1× and 4× the sandbox ran about 32 ticks/s of a 60 Hz scenario, because a frame ran at
//!   most 8 ticks and frames took about 184 ms (8 ticks, not 11 or 44), and nothing said it was
//!   behind;
//! - a scenario's `ticks` was ignored: playing went on for ever.
//!
//! Now a frame runs the ticks its elapsed time asks for at the speed (up to
//! `MAX_TICKS_PER_FRAME` = 64), the controls say "behind: X of Y ticks/s" when it cannot keep
//! up, and playing stops at the scenario's `ticks` (the status line says so) unless Play is
//! pressed again there. Frames are driven with an explicit clock: each frame's logic gets the
//! frame's elapsed time, as the window gives it from egui's clock.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::{MAX_TICKS_PER_FRAME, Session};
use dentlab::sandbox::ui::SandboxUi;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// The sandbox driven by a clock of its own: every frame is `dt` seconds long.
struct Clocked {
    ui: SandboxUi,
    dt: f64,
    now: f64,
}

fn clocked(ticks: u64) -> Harness<'static, Clocked> {
    let mut loaded = default_scenario();
    loaded.scenario.ticks = ticks;
    let mut session = Session::new(loaded, None, None).expect("session");
    // Frames are bounded by the tick count alone here (no wall-time budget: a debug build's
    // ticks must not change what a frame runs).
    session.frame_budget = false;
    let ui = SandboxUi::new(session, None);
    Harness::builder().with_accessibility_check(false).with_size([1400.0, 900.0]).build_ui_state(
        |ui, c: &mut Clocked| {
            // A frame egui runs twice (a layout pass) is still one frame of the clock.
            let dt = if ui.ctx().current_pass_index() == 0 { c.dt } else { 0.0 };
            c.now += dt;
            c.ui.logic(dt, c.now);
            c.ui.show(ui, None, None, None);
        },
        Clocked { ui, dt: 0.0, now: 0.0 },
    )
}

/// Frames of 3/16 s (about the 184 ms the issue measured; exact in binary).
const SLOW_FRAME: f64 = 0.1875;

/// Presses Play (the click lands in one frame, the ticks come from the next) and runs
/// `frames` frames of `dt`.
fn play(h: &mut Harness<'static, Clocked>, dt: f64, frames: usize) {
    h.state_mut().dt = 0.0;
    h.get_by_label("Play").click();
    h.run_steps(1);
    assert!(h.state().ui.session.playing);
    h.state_mut().dt = dt;
    for _ in 0..frames {
        h.step();
    }
    h.state_mut().dt = 0.0;
}

#[test]
fn at_1x_and_4x_slow_frames_run_every_tick_the_speed_asks_for() {
    assert_eq!(MAX_TICKS_PER_FRAME, 64);
    let mut h = clocked(100_000);
    h.run_steps(2);
    // 1×: 60 ticks/s, 11.25 ticks a frame; playing starts a tick ahead. 8 frames: 1 + 90.
    play(&mut h, SLOW_FRAME, 8);
    assert_eq!(h.state().ui.session.tick(), 91);
    let pace = h.state().ui.session.pace().expect("measured");
    assert_eq!(pace.target, 60.0);
    assert!(!pace.behind(), "{pace:?}");
    assert!(h.query_by_label_contains("behind").is_none());
    h.get_by_label("Pause").click();
    h.run_steps(2);

    // 4×: 240 ticks/s, 45 a frame. 4 frames: 1 + 180 more.
    h.state_mut().ui.session.speed = 4.0;
    play(&mut h, SLOW_FRAME, 4);
    assert_eq!(h.state().ui.session.tick(), 91 + 181);
    let pace = h.state().ui.session.pace().expect("measured");
    assert_eq!(pace.target, 240.0);
    assert!(!pace.behind(), "{pace:?}");
    assert!(h.query_by_label("240 ticks/s").is_some(), "the asked rate is shown");
}

#[test]
fn when_frames_cannot_keep_up_the_controls_say_behind() {
    let mut h = clocked(100_000);
    h.run_steps(2);
    // 16×: 960 ticks/s, 180 a frame asked, 64 run: 4 × 64 ticks in 4 × 3/16 s = 341 ticks/s.
    h.state_mut().ui.session.speed = 16.0;
    play(&mut h, SLOW_FRAME, 4);
    assert_eq!(h.state().ui.session.tick(), 4 * 64);
    let pace = h.state().ui.session.pace().expect("measured");
    assert!(pace.behind());
    assert_eq!(pace.target, 960.0);
    assert!((pace.achieved - 1024.0 / 3.0).abs() < 1e-9, "{pace:?}");
    assert!(h.query_by_label("behind: 341 of 960 ticks/s").is_some(), "shown plainly");
}

#[test]
fn playing_stops_at_the_scenarios_ticks_until_play_is_pressed_again() {
    let mut h = clocked(30);
    h.run_steps(2);
    // 1×, 11.25 ticks a frame: tick 30 comes in the third frame; playing stops there.
    play(&mut h, SLOW_FRAME, 6);
    let ui = &h.state().ui;
    assert_eq!(ui.session.tick(), 30);
    assert!(!ui.session.playing);
    assert_eq!(
        ui.status,
        "stopped at tick 30, the scenario's end (ticks: 30); press Play to play on"
    );
    assert!(h.query_by_label("/ 30").is_some(), "the end is shown beside the tick");
    // Play again plays on past the end: 1 + 11.25 × 4 = 46 more ticks.
    play(&mut h, SLOW_FRAME, 4);
    assert_eq!(h.state().ui.session.tick(), 30 + 46);
    assert!(h.state().ui.session.playing);
    assert!(h.query_by_label("/ 30").is_none(), "playing on: no end shown");
    // A reset stops at the end again.
    h.get_by_label("Pause").click();
    h.run_steps(1);
    h.get_by_label("Reset").click();
    h.run_steps(1);
    play(&mut h, SLOW_FRAME, 6);
    assert_eq!(h.state().ui.session.tick(), 30);
    assert!(!h.state().ui.session.playing);
}
