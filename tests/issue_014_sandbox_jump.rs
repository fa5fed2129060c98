//! The sandbox's timeline jump (issue 14, point 4): going back to a tick of the session meant
//! a reset and stepping by hand. `Session::jump_to` now reaches it from the keyframe the
//! session kept (a snapshot every 1,000 ticks), checks the recorded hash, drops the later
//! ticks and starts the journal over with the ticks kept, so the journal still replays the
//! session. The controls' tick field and Jump button drive it.

use dentlab::replay::{check_replay, load_replay};
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::SandboxUi;
use dentlab_systems::prelude::*;
use egui_kittest::kittest::Queryable;
use glam::IVec3;

mod sandbox_support;
use sandbox_support::harness;

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-jump-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn destroy(cell: IVec3) -> SimEvent {
    SimEvent::Block(BlockEvent { grid: GridId(0), cell, action: BlockAction::DestroyByDamage })
}

#[test]
fn a_jump_back_reaches_the_recorded_hash_from_the_nearest_keyframe_and_the_journal_replays() {
    let journal = temp("jump.replay");
    let mut s = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    s.queue(destroy(IVec3::new(12, 8, 25)));
    for t in 0..1_030 {
        if t == 1_010 {
            s.queue(destroy(IVec3::new(20, 8, 25)));
        }
        s.step();
    }
    let hashes: Vec<u64> = s.recorded.iter().map(|r| r.hash).collect();
    // Back to 1,020: from the keyframe at 1,000, 20 ticks on.
    let r = s.jump_to(1_020).unwrap();
    assert_eq!((r.tick, r.from, r.simulated, r.recorded), (1_020, 1_000, 20, Some(hashes[1_019])));
    assert_eq!((s.tick(), s.hash, s.recorded.len()), (1_020, hashes[1_019], 1_020));
    // Back before the first keyframe: from the scenario.
    let r = s.jump_to(7).unwrap();
    assert_eq!((r.from, r.simulated, s.hash), (0, 7, hashes[6]));
    // Forward is not a jump: the ticks after 7 are gone.
    let e = s.jump_to(8).unwrap_err();
    assert_eq!(e, "tick 8 is past this run: expected a tick in 0..=7");
    // Going on from 7 runs the same ticks again (no user input after tick 1).
    for _ in 0..5 {
        s.step();
    }
    assert_eq!(s.hash, hashes[11]);
    drop(s); // flushes the journal
    let replay = load_replay(&journal).unwrap();
    assert_eq!(replay.ticks.len(), 12);
    assert_eq!(check_replay(&replay).unwrap().first_divergence, None);
}

#[test]
fn the_tick_field_and_jump_button_go_back_to_that_tick() {
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    for _ in 0..12 {
        s.step();
    }
    let hash5 = s.recorded[4].hash;
    let ui = SandboxUi::new(s, None);
    let mut h = harness(ui);
    h.run_steps(2);
    h.state_mut().jump_field = 5;
    h.run_steps(2);
    let generation = h.state().generation;
    h.get_by_label("Jump").click();
    h.run_steps(2);
    assert_eq!((h.state().session.tick(), h.state().session.hash), (5, hash5));
    assert_eq!(h.state().generation, generation + 1);
    assert!(h.state().status.starts_with("at tick 5 (from tick 0, 5 ticks simulated)"));
    // The field cannot point past the run's last tick.
    h.state_mut().jump_field = 99;
    h.run_steps(2);
    assert_eq!(h.state().jump_field, 5);
}
