//! Going back to a tick failed in every session started from a snapshot (Load state, or a
//! scenario with `start_from`): "the session does not reproduce". The seeker counted ticks
//! from 0 and looked recorded ticks up by their number, while such a run starts at the
//! snapshot's tick. Now it counts from the run's first tick, in the session and in the seeker.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::session::Session;
use dentlab_systems::prelude::*;
use glam::IVec3;

fn destroy(x: i32, y: i32) -> SimEvent {
    SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(x, y, 25),
        action: BlockAction::DestroyByDamage,
    })
}

#[test]
fn a_session_loaded_from_a_snapshot_at_tick_3_goes_back_to_any_of_its_ticks() {
    let mut a = Session::new(default_scenario(), None, None).unwrap();
    a.queue(destroy(16, 8));
    for _ in 0..3 {
        a.step();
    }
    let snap = dentlab::snapshot::Snapshot::capture(&mut a.built.sim);
    let dir = std::env::temp_dir().join("dentlab-test-jump-from-snapshot");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("at3.snap");
    dentlab::snapshot::save_state(&file, &snap).unwrap();
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    s.load_state(&file).unwrap();
    assert_eq!(s.tick(), 3);
    let start = s.hash;
    // 1,100 ticks on (to tick 1,103), a destroy on the 4th and the 1,051st of them: the
    // session keeps a keyframe at tick 1,000.
    for i in 0..1_100 {
        if i == 3 || i == 1_050 {
            s.queue(destroy(12 + i % 7, 8));
        }
        s.step();
    }
    assert_eq!(s.tick(), 1_103);
    // Recorded tick 3 + n + 1 is recorded[n].
    let hash_at = |s: &Session, t: u64| s.recorded[(t - 4) as usize].hash;
    let want_1060 = hash_at(&s, 1_060);
    let want_5 = hash_at(&s, 5);
    // Back to 1,060: from the keyframe at 1,000, 60 ticks on.
    let r = s.jump_to(1_060).unwrap();
    assert_eq!((r.tick, r.from, r.simulated), (1_060, 1_000, 60));
    assert_eq!((s.tick(), s.hash, s.recorded.len()), (1_060, want_1060, 1_057));
    // Back to tick 5: from the snapshot's tick 3, 2 ticks on.
    let r = s.jump_to(5).unwrap();
    assert_eq!((r.from, r.simulated, s.hash, s.recorded.len()), (3, 2, want_5, 2));
    // Back to the start itself.
    s.jump_to(3).unwrap();
    assert_eq!((s.tick(), s.hash, s.recorded.len()), (3, start, 0));
    // Before the run's start there is nothing to go back to.
    let e = s.jump_to(2).unwrap_err();
    assert_eq!(e, "tick 2 is before this run's start: expected a tick in 3..=3");
}

#[test]
fn a_session_loaded_from_a_snapshot_goes_on_under_the_snapshots_seed() {
    // The seed decides destruction's random pass: a session loaded from a snapshot ran under
    // the seed of the scenario text the sandbox made for it (0), not the snapshot's (the
    // built-in hull's 1), so a destroy after loading differed from the same destroy run on.
    let mut a = Session::new(default_scenario(), None, None).unwrap();
    assert_eq!(a.seed, 1);
    a.step();
    let snap = dentlab::snapshot::Snapshot::capture(&mut a.built.sim);
    let dir = std::env::temp_dir().join("dentlab-test-jump-from-snapshot");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("at1.snap");
    dentlab::snapshot::save_state(&file, &snap).unwrap();
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    s.load_state(&file).unwrap();
    assert_eq!(s.seed, 1);
    for x in [&mut a, &mut s] {
        x.queue(destroy(16, 8));
        x.step();
    }
    assert_eq!(s.hash, a.hash);
}
