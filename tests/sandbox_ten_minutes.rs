//! Ten minutes of a designer's session, scripted: the window's own frame (logic, then every
//! panel) driven by kittest with a clock of 0.25 s a frame, playing at 1× (60 ticks a second),
//! with a tool action, a tuning change, a view change, an undo, a jump back or a placed block
//! every few seconds — about 35,400 ticks in all. The session's journal, replayed headless, must give every recorded
//! tick's hash and the final state hash bit for bit.

use dentlab::replay::{check_replay, load_replay};
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::tools::Tool;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::view::Hit;
use egui_kittest::Harness;
use glam::{IVec3, Vec3};

/// The sandbox and the clock the frames advance.
struct Day {
    ui: SandboxUi,
    now: f64,
    dt: f64,
}

/// A click on `cell` of grid 0 from above (cells are 0.25 m).
fn from_above(cell: IVec3) -> Hit {
    Hit {
        grid: dentlab_systems::prelude::GridId(0),
        cell,
        point: cell.as_vec3() * 0.25 + Vec3::new(0.125, 0.125, 0.25),
        normal: Vec3::Z,
        distance: 10.0,
    }
}

/// A roof cell of the built-in hull (its roof is cell layer 25, z = 6.5 m).
fn roof(x: i32, y: i32) -> Hit {
    from_above(IVec3::new(x, y, 25))
}

/// What the designer does at the `n`th stop.
fn act(ui: &mut SandboxUi, n: u32) {
    // Spread over the hull's roof (cells 0..40 by 0..20), never the same block twice running.
    let x = (n * 7 % 38) as i32 + 1;
    let y = (n * 5 % 18) as i32 + 1;
    let tool = |ui: &mut SandboxUi, t: Tool, hit: Hit| {
        ui.tool = t;
        ui.click(&hit);
    };
    match n % 12 {
        0 => tool(ui, Tool::Destroy, roof(x, y)),
        1 => tool(ui, Tool::Explosion, roof(x, y)),
        2 => tool(ui, Tool::Shoot, roof(x, y)),
        3 => tool(ui, Tool::Impact, roof(x, y)),
        4 => tool(ui, Tool::Damage, roof(x, y)),
        5 => tool(ui, Tool::Repair, roof(x, y)),
        6 => tool(ui, Tool::Grind, roof(x, y)),
        7 => tool(ui, Tool::Throw, roof(x, y)),
        8 => {
            // Tuning: MaxBoneOffset up or down by 5 cm, applied by the next frame's logic.
            let d = &mut ui.draft.bone_deformation.max_bone_offset_m;
            *d = if n % 24 == 8 { *d + 0.05 } else { (*d - 0.05).max(0.1) };
        }
        9 => {
            ui.view = if ui.view == dentlab::render::View::Heatmap {
                dentlab::render::View::Shaded
            } else {
                dentlab::render::View::Heatmap
            };
        }
        10 if n % 36 == 10 => ui.undo(),
        10 if n % 36 == 22 => {
            ui.undo();
            ui.redo();
        }
        10 => tool(ui, Tool::Remove, roof(x, y)),
        11 if n % 48 == 23 => {
            // Back 2 s on the timeline: the later ticks go, and playing goes on from there.
            ui.jump_field = ui.session.tick() - 120;
            ui.jump();
        }
        _ => {
            // A block on the keel's top face (z = 2.5 m: cell layer 9, placed in layer 10)
            // once in the session: placing re-runs the whole session so far.
            if n == 11 {
                tool(ui, Tool::Place, from_above(IVec3::new(2, 2, 9)));
            } else {
                tool(ui, Tool::Destroy, roof(x, y));
            }
        }
    }
}

#[test]
fn ten_minutes_of_tools_tuning_and_views_replay_bit_for_bit() {
    // A folder of this process's own: two runs of this test at once must not share a journal.
    let dir = std::env::temp_dir().join(format!("dentlab-test-ten-minutes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let journal = dir.join("day.replay");
    for f in std::fs::read_dir(&dir).unwrap().flatten() {
        let _ = std::fs::remove_file(f.path());
    }
    let mut session = Session::new(default_scenario(), None, Some(journal)).unwrap();
    // The harness's clock, not the wall's, decides how many ticks a frame runs.
    session.frame_budget = false;
    let mut ui = SandboxUi::new(session, None);
    // No configuration file to follow: a file of that name in the working folder, edited by
    // anyone meanwhile, would be the designer's edit.
    ui.config_path.clear();
    let mut h = Harness::builder()
        .with_accessibility_check(false)
        .with_size([1400.0, 900.0])
        .build_ui_state(
            |ui, day: &mut Day| {
                day.now += day.dt;
                day.ui.logic(day.dt, day.now);
                day.ui.show(ui, None, None, None);
            },
            Day { ui, now: 0.0, dt: 0.0 },
        );
    h.run_steps(2);
    h.state_mut().dt = 0.25;
    // Play; at the scenario's end (60 ticks) playing stops, and Play again plays on.
    h.state_mut().ui.session.toggle_play();
    let minutes = 10.0;
    let frames = (minutes * 60.0 / 0.25) as u32;
    let mut stops = 0;
    for f in 0..frames {
        if !h.state().ui.session.playing {
            h.state_mut().ui.session.toggle_play();
        }
        // Every 2.5 s of the session (10 frames), something happens.
        if f % 10 == 5 {
            act(&mut h.state_mut().ui, stops);
            stops += 1;
        }
        h.step();
    }
    let ui = &mut h.state_mut().ui;
    let ticks = ui.session.tick();
    // At most 600 s at 60 ticks a second, and the tick Play starts ahead with, less five
    // jumps back of 120 ticks (each pausing, Play starting a tick ahead again): 36,001 − 600
    // + 5; less the part of a frame's ticks owed that an undo's re-run or a stop drops.
    assert!((35_000..=35_406).contains(&ticks), "{ticks} ticks");
    assert!(stops >= 239, "{stops} actions");
    let hash = ui.session.hash;
    let path = ui.session.current_journal().expect("a journal");
    assert_eq!(ui.session.journal_error(), None);
    let status = ui.status.clone();
    // Finishing the session finishes its journal.
    drop(std::mem::replace(&mut ui.session, Session::new(default_scenario(), None, None).unwrap()));
    let replay = load_replay(&path).unwrap();
    assert_eq!(replay.ticks.len() as u64, ticks, "{} (status: {status})", path.display());
    let check = check_replay(&replay).unwrap();
    assert_eq!(check.first_divergence, None, "the journal replays every tick's hash");
    assert_eq!(check.ticks, ticks);
    // The last tick's hash, replayed, is the state on screen at the end.
    assert_eq!(replay.ticks.last().map(|t| t.hash), Some(hash));
    let _ = std::fs::remove_dir_all(&dir);
}
