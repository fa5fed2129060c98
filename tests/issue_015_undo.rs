//! Undo and redo in the sandbox session (issue 15, point 2): a designer could not take a click,
//! a tuning change or a placed block back short of Reset. `Session::undo` now takes the last
//! action out of the session's inputs and re-runs to the tick reached (back through the
//! keyframes, the remaining inputs run again), `Session::redo` puts it back, and the journal
//! follows, so replaying it gives what is on screen. Each state is checked against a session
//! that was driven to the same ticks with the inputs that should remain.

use dentlab::replay::{check_replay, load_replay};
use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::undo::MAX_HISTORY;
use dentlab::scenario::BlockSpec;
use dentlab_components::block::{Block, BlockSize};
use dentlab_systems::prelude::*;
use glam::IVec3;

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-undo-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn destroy(x: i32, y: i32) -> SimEvent {
    SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(x, y, 25),
        action: BlockAction::DestroyByDamage,
    })
}

fn session() -> Session {
    Session::new(default_scenario(), None, None).unwrap()
}

fn run(s: &mut Session, ticks: u64) {
    for _ in 0..ticks {
        s.step();
    }
}

/// The hashes of every tick run.
fn hashes(s: &Session) -> Vec<u64> {
    s.recorded.iter().map(|r| r.hash).collect()
}

/// The journal's last tick and its hash, read back from the file (the session finished
/// first, so everything reached the disk), with the replay checked through.
fn journal_end(s: Session) -> (u64, u64) {
    let path = s.current_journal().expect("a journal");
    drop(s);
    let replay = load_replay(&path).unwrap();
    assert_eq!(check_replay(&replay).unwrap().first_divergence, None);
    let last = replay.ticks.last().expect("ticks in the journal");
    (last.tick, last.hash)
}

#[test]
fn undoing_a_destroy_gives_the_session_that_never_had_it_and_redo_gives_it_back() {
    let mut s = Session::new(default_scenario(), None, Some(temp("destroy.replay"))).unwrap();
    run(&mut s, 10);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 30);
    let with = hashes(&s);
    assert_eq!(s.next_undo().as_deref(), Some("destroy at cell (12, 8, 25) on tick 11"));

    let mut never = session();
    run(&mut never, 40);
    assert_ne!(with[39], never.hash, "the destroy changes the state");

    let r = s.undo().unwrap();
    assert_eq!((s.tick(), s.hash), (40, never.hash));
    assert_eq!(hashes(&s), hashes(&never));
    // Back to tick 10 from the scenario's start (no keyframe before tick 1,000), then 30
    // ticks again.
    assert_eq!(r.simulated, 10 + 30);
    assert!(
        r.text().starts_with("undid destroy at cell (12, 8, 25) on tick 11; 40 ticks re-run in ")
    );
    assert_eq!(s.next_undo(), None);
    assert_eq!(s.next_redo().as_deref(), Some("destroy at cell (12, 8, 25) on tick 11"));

    let r = s.redo().unwrap();
    assert!(r.text().starts_with("redid destroy at cell (12, 8, 25) on tick 11;"));
    assert_eq!((s.tick(), s.hash), (40, with[39]));
    assert_eq!(hashes(&s), with);
    // The journal replays to what is on screen.
    assert_eq!(journal_end(s), (40, with[39]));
}

#[test]
fn the_journal_after_an_undo_replays_to_the_session_without_the_click() {
    let mut s = Session::new(default_scenario(), None, Some(temp("undo.replay"))).unwrap();
    run(&mut s, 3);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 5);
    s.queue_action(vec![destroy(20, 8)]);
    run(&mut s, 4);
    s.undo().unwrap();
    let mut only_first = session();
    run(&mut only_first, 3);
    only_first.queue(destroy(12, 8));
    run(&mut only_first, 9);
    assert_eq!(s.hash, only_first.hash);
    assert_eq!(journal_end(s), (12, only_first.hash));
}

#[test]
fn actions_are_undone_last_first() {
    // Two clicks on one tick (queued while playing), then one later.
    let mut s = session();
    run(&mut s, 2);
    s.queue_action(vec![destroy(12, 8)]);
    s.queue_action(vec![destroy(14, 8)]);
    run(&mut s, 3);
    s.queue_action(vec![destroy(20, 8)]);
    run(&mut s, 2);
    let mut reference = session();
    run(&mut reference, 2);
    reference.queue(destroy(12, 8));
    run(&mut reference, 5);
    let only_first = reference.hash;

    s.undo().unwrap();
    s.undo().unwrap();
    assert_eq!((s.tick(), s.hash), (7, only_first));
    assert_eq!(s.recorded[2].events, vec![destroy(12, 8)]);
    assert_eq!(s.next_redo().as_deref(), Some("destroy at cell (14, 8, 25) on tick 3"));
    s.undo().unwrap();
    let mut plain = session();
    run(&mut plain, 7);
    assert_eq!(s.hash, plain.hash);
    assert_eq!(s.undo().unwrap_err(), "nothing to undo");
}

#[test]
fn events_still_queued_are_taken_out_of_the_queue() {
    let mut s = session();
    run(&mut s, 4);
    s.queue_action(vec![destroy(12, 8), destroy(14, 8)]);
    assert_eq!(s.next_undo().as_deref(), Some("destroy at cell (12, 8, 25) and 1 more on tick 5"));
    let r = s.undo().unwrap();
    assert_eq!((r.simulated, s.queued().len(), s.tick()), (0, 0, 4));
    s.redo().unwrap();
    assert_eq!(s.queued(), &[destroy(12, 8), destroy(14, 8)]);
}

#[test]
fn undoing_a_tuning_change_restores_the_configuration_and_the_hashes() {
    let mut s = session();
    let original = s.config().clone();
    run(&mut s, 10);
    let mut tight = original.clone();
    tight.bone_deformation.max_bone_offset_m = 0.05;
    s.set_config(tight.clone()).unwrap();
    s.close_action();
    run(&mut s, 2);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 8);
    let tuned = hashes(&s);
    assert_eq!(
        s.history().undo_list().map(|c| c.text()).collect::<Vec<_>>(),
        ["tuning of bone_deformation from tick 11", "destroy at cell (12, 8, 25) on tick 13"]
    );
    s.undo().unwrap(); // the destroy
    s.undo().unwrap(); // the tuning
    assert_eq!(*s.config(), original);
    let mut plain = session();
    run(&mut plain, 20);
    assert_eq!(hashes(&s), hashes(&plain));

    // Redo both: the tuning and then the destroy come back on their ticks.
    s.redo().unwrap();
    assert_eq!(*s.config(), tight);
    s.redo().unwrap();
    assert_eq!(hashes(&s), tuned);
    // Undo of the destroy alone keeps the tuning.
    s.undo().unwrap();
    let mut only_tuned = session();
    run(&mut only_tuned, 10);
    only_tuned.set_config(tight.clone()).unwrap();
    run(&mut only_tuned, 10);
    assert_eq!((s.hash, s.config()), (only_tuned.hash, &tight));
}

#[test]
fn changes_until_close_action_are_one_action() {
    let mut s = session();
    run(&mut s, 5);
    let original = s.config().clone();
    for offset in [0.2, 0.15, 0.1] {
        let mut c = s.config().clone();
        c.bone_deformation.max_bone_offset_m = offset;
        s.set_config(c).unwrap();
        s.step(); // a drag while playing spans ticks
    }
    s.close_action();
    let mut c = s.config().clone();
    c.bone_deformation.min_bone_gap_m *= 0.5;
    s.set_config(c).unwrap();
    assert_eq!(s.history().undo_list().count(), 2);
    assert_eq!(
        s.history().undo_list().next().unwrap().text(),
        "tuning of bone_deformation from ticks 6 to 8"
    );
    s.undo().unwrap();
    s.undo().unwrap();
    assert_eq!(*s.config(), original);
    let mut plain = session();
    run(&mut plain, 8);
    assert_eq!(s.hash, plain.hash);
}

#[test]
fn undoing_a_change_of_the_start_restores_the_start_configuration() {
    let mut s = session();
    let original = s.loaded.config.clone();
    let mut tight = original.clone();
    tight.bone_deformation.max_bone_offset_m = 0.05;
    s.set_config(tight.clone()).unwrap();
    s.close_action();
    assert_eq!(s.next_undo().as_deref(), Some("tuning of bone_deformation of the start"));
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 6);
    let tuned = s.hash;
    s.undo().unwrap(); // the destroy
    s.undo().unwrap(); // the start's tuning: the run again from the original start
    assert_eq!((&s.loaded.config, s.config()), (&original, &original));
    let mut plain = session();
    run(&mut plain, 6);
    assert_eq!((s.tick(), s.hash), (6, plain.hash));
    s.redo().unwrap();
    s.redo().unwrap();
    assert_eq!((&s.loaded.config, s.hash), (&tight, tuned));
}

#[test]
fn undoing_a_placed_block_restores_the_scenario_and_the_block_count() {
    let mut s = session();
    let before = s.loaded.clone();
    let blocks = |s: &mut Session| {
        let w = &mut s.built.sim.world;
        w.query::<&Block>().iter(w).count()
    };
    let count = blocks(&mut s);
    run(&mut s, 5);
    let spec =
        BlockSpec::Block { kind: "light_armor".into(), size: BlockSize::One, at: (0, 0, 26) };
    s.place_block(GridId(0), spec.clone()).unwrap();
    run(&mut s, 3);
    assert_eq!(blocks(&mut s), count + 1);
    assert_eq!(s.next_undo().as_deref(), Some("place light_armor at cell (0, 0, 26)"));
    let placed = s.hash;
    let r = s.undo().unwrap();
    assert_eq!(r.simulated, 8);
    assert_eq!((&s.loaded.scenario, &s.loaded.config), (&before.scenario, &before.config));
    assert_eq!(blocks(&mut s), count);
    let mut plain = session();
    run(&mut plain, 8);
    assert_eq!((s.tick(), s.hash), (8, plain.hash));
    s.redo().unwrap();
    assert_eq!((blocks(&mut s), s.hash), (count + 1, placed));
    assert_eq!(s.place_block(GridId(7), spec).unwrap_err(), "no grid 7 in the scenario");
}

#[test]
fn a_new_action_clears_the_redo_list() {
    let mut s = session();
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 1);
    s.undo().unwrap();
    assert!(s.next_redo().is_some());
    s.queue_action(vec![destroy(14, 8)]);
    assert_eq!(s.next_redo(), None);
    assert_eq!(s.redo().unwrap_err(), "nothing to redo");
}

#[test]
fn a_reset_clears_both_lists() {
    let mut s = session();
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 1);
    s.queue_action(vec![destroy(14, 8)]);
    run(&mut s, 1);
    s.undo().unwrap();
    s.reset().unwrap();
    assert_eq!((s.next_undo(), s.next_redo()), (None, None));
    assert_eq!(s.undo().unwrap_err(), "nothing to undo");
}

#[test]
fn a_jump_back_forgets_the_actions_of_the_ticks_it_dropped() {
    let mut s = session();
    run(&mut s, 2);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 4);
    s.queue_action(vec![destroy(14, 8)]);
    run(&mut s, 4);
    s.jump_to(4).unwrap();
    assert_eq!(
        s.history().undo_list().map(|c| c.text()).collect::<Vec<_>>(),
        ["destroy at cell (12, 8, 25) on tick 3"]
    );
    s.undo().unwrap();
    let mut plain = session();
    run(&mut plain, 4);
    assert_eq!(s.hash, plain.hash);
}

#[test]
fn the_history_keeps_the_last_256_actions() {
    let mut s = session();
    for i in 0..(MAX_HISTORY as i32 + 44) {
        s.queue_action(vec![destroy(i % 40, 8)]);
    }
    assert_eq!(s.history().undo_list().count(), MAX_HISTORY);
    assert_eq!(MAX_HISTORY, 256);
    // The oldest 44 went: the first kept is the 45th.
    assert_eq!(
        s.history().undo_list().next().unwrap().text(),
        "destroy at cell (4, 8, 25) on tick 1"
    );
}

#[test]
fn playing_goes_on_after_an_undo() {
    let mut s = session();
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 3);
    s.playing = true;
    s.undo().unwrap();
    assert!(s.playing);
}

#[test]
fn undoing_a_click_keeps_the_scenarios_own_events_of_its_tick() {
    let text = dentlab::sandbox::DEFAULT_SCENARIO.replace(
        "ticks: 60,",
        "ticks: 60, events: [(tick: 2, event: DestroyByDamage(cell: (16, 8, 25)))],",
    );
    let scripted = || {
        let l = dentlab::scenario::parse_scenario(std::path::Path::new("s.ron"), &text).unwrap();
        Session::new(l, None, None).unwrap()
    };
    let mut s = scripted();
    run(&mut s, 2);
    // Queued on the tick the scenario destroys a block of its own: both run in tick 3.
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 4);
    assert_eq!(s.recorded[2].events, vec![destroy(16, 8), destroy(12, 8)]);
    s.undo().unwrap();
    assert_eq!(s.recorded[2].events, vec![destroy(16, 8)]);
    let mut own = scripted();
    run(&mut own, 6);
    assert_eq!((s.tick(), s.hash), (6, own.hash));
    assert_eq!(hashes(&s), hashes(&own));
    s.redo().unwrap();
    assert_eq!(s.recorded[2].events, vec![destroy(16, 8), destroy(12, 8)]);
}

#[test]
fn undo_works_in_a_session_opened_from_a_replay() {
    let journal = temp("recorded.replay");
    let mut a = Session::new(default_scenario(), None, Some(journal.clone())).unwrap();
    a.queue(destroy(16, 8));
    run(&mut a, 3);
    drop(a);
    let replay = || Session::from_replay(load_replay(&journal).unwrap(), None).unwrap();
    let mut s = replay();
    run(&mut s, 1);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 4);
    s.undo().unwrap();
    let mut plain = replay();
    run(&mut plain, 5);
    // The replay's own destroy stays: it is the timeline's, not the designer's.
    assert_eq!((s.hash, &s.recorded[0].events), (plain.hash, &vec![destroy(16, 8)]));
}

#[test]
fn undo_works_in_a_session_started_from_a_snapshot() {
    let mut a = session();
    a.queue(destroy(16, 8));
    run(&mut a, 3);
    let snap = dentlab::snapshot::Snapshot::capture(&mut a.built.sim);
    let file = temp("start.snap");
    dentlab::snapshot::save_state(&file, &snap).unwrap();
    let loaded = || {
        let mut s = session();
        s.load_state(&file).unwrap();
        s
    };
    let mut s = loaded();
    run(&mut s, 2);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 3);
    let with = s.hash;
    s.undo().unwrap();
    let mut plain = loaded();
    run(&mut plain, 5);
    assert_eq!((s.tick(), s.hash), (plain.tick(), plain.hash));
    s.redo().unwrap();
    assert_eq!(s.hash, with);
    assert_ne!(with, plain.hash);
}

#[test]
fn the_journal_after_undoing_a_tuning_change_replays_to_the_session() {
    let mut s = Session::new(default_scenario(), None, Some(temp("tuning.replay"))).unwrap();
    run(&mut s, 4);
    let mut tight = s.config().clone();
    tight.bone_deformation.max_bone_offset_m = 0.05;
    s.set_config(tight).unwrap();
    s.close_action();
    run(&mut s, 2);
    s.queue_action(vec![destroy(12, 8)]);
    run(&mut s, 3);
    let mut loose = s.config().clone();
    loose.bone_deformation.max_bone_offset_m = 0.5;
    s.set_config(loose).unwrap();
    s.close_action();
    run(&mut s, 3);
    s.undo().unwrap(); // the second change
    s.undo().unwrap(); // the destroy
    s.redo().unwrap(); // the destroy again, under the first change only
    let mut reference = session();
    run(&mut reference, 4);
    let mut tight = reference.config().clone();
    tight.bone_deformation.max_bone_offset_m = 0.05;
    reference.set_config(tight).unwrap();
    run(&mut reference, 2);
    reference.queue(destroy(12, 8));
    run(&mut reference, 6);
    assert_eq!(hashes(&s), hashes(&reference));
    assert_eq!(journal_end(s), (12, reference.hash));
}
