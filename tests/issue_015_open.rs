//! File › Open and drag-and-drop (issue 15, point 2): a scenario, a replay or a snapshot could
//! only be opened from the command line. `sandbox::open` tells the kind from the file's first
//! line (not its name alone), opens it as the session with a new journal, changes nothing when
//! it fails and says what was expected; the File menu lists the newest openable files.

use dentlab::sandbox::default_scenario;
use dentlab::sandbox::open::{OpenKind, RECENT_FILES, keep_dropped, kind_of, open, openable_files};
use dentlab::sandbox::session::Session;
use dentlab_systems::prelude::*;
use glam::IVec3;
use std::path::{Path, PathBuf};

fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-open-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn destroy() -> SimEvent {
    SimEvent::Block(BlockEvent {
        grid: GridId(0),
        cell: IVec3::new(12, 8, 25),
        action: BlockAction::DestroyByDamage,
    })
}

const SCENARIO: &str = "// a comment first\n(name: \"tiny\", grids: [(blocks: [Block(kind: \
                        \"light_armor\", size: 1.0, at: (0, 0, 0))])], ticks: 5)\n";

#[test]
fn the_kind_comes_from_the_first_line_not_the_name() {
    let dir = folder("kinds");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    // A replay named .txt is a replay; a scenario named .txt is a scenario by its `(`.
    assert_eq!(
        kind_of(&write("a.txt", b"dentlab-replay 2\nhash-version 2\n")),
        Ok(OpenKind::Replay)
    );
    assert_eq!(kind_of(&write("b.txt", SCENARIO.as_bytes())), Ok(OpenKind::Scenario));
    assert_eq!(kind_of(&write("c.bin", b"dentlab-snapshot 1\n\x00\x01")), Ok(OpenKind::Snapshot));
    // A file named .replay that is not one is not taken for one.
    let p = write("d.replay", b"hello\n");
    assert_eq!(
        kind_of(&p),
        Err(format!(
            "{}: line 1:1: expected a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)",
            p.display()
        ))
    );
    let p = write("e.keys", b"dentlab-keyframes 1\n");
    assert_eq!(
        kind_of(&p),
        Err(format!(
            "{}: line 1:1: a dentlab-keyframes file, which the sandbox does not open: expected \
             a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)",
            p.display()
        ))
    );
    assert!(
        kind_of(&write("f.png", b"\x89PNG\r\n\x1a\n\xff\xfe"))
            .unwrap_err()
            .ends_with("line 1:1: not text: expected a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)")
    );
    assert!(kind_of(&dir).unwrap_err().ends_with(
        "not a file: expected a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)"
    ));
}

#[test]
fn opening_a_scenario_starts_a_new_session_with_a_new_journal() {
    let dir = folder("scenario");
    let base = dir.join("session.replay");
    let mut s = Session::new(default_scenario(), None, Some(base.clone())).unwrap();
    s.speed = 4.0;
    s.step();
    let first_journal = s.current_journal().unwrap();
    let p = dir.join("tiny.ron");
    std::fs::write(&p, SCENARIO).unwrap();
    let opened = open(&p, &mut s, Some(base.clone())).unwrap();
    assert_eq!(
        (opened.kind, opened.scenario_path.as_deref()),
        (OpenKind::Scenario, Some(p.as_path()))
    );
    assert_eq!((s.loaded.scenario.name.as_str(), s.tick(), s.speed), ("tiny", 0, 4.0));
    let journal = s.current_journal().unwrap();
    assert_ne!(journal, first_journal);
    assert_eq!(journal, dir.join("session-1.replay"));
    // A snapshot is not journalled; a scenario opened after it is again.
    let snap = dentlab::snapshot::Snapshot::capture(&mut s.built.sim);
    let state = dir.join("state.snap");
    dentlab::snapshot::save_state(&state, &snap).unwrap();
    open(&state, &mut s, Some(base.clone())).unwrap();
    assert_eq!(s.current_journal(), None);
    open(&p, &mut s, Some(base.clone())).unwrap();
    assert_eq!(s.current_journal(), Some(dir.join("session-2.replay")));
}

#[test]
fn opening_a_replay_plays_its_inputs_and_a_snapshot_its_state() {
    let dir = folder("replay");
    let rec = dir.join("rec.replay");
    let mut a = Session::new(default_scenario(), None, Some(rec.clone())).unwrap();
    a.queue(destroy());
    for _ in 0..4 {
        a.step();
    }
    let (hash, hash_at_2) = (a.hash, a.recorded[1].hash);
    drop(a);
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    let opened = open(&rec, &mut s, None).unwrap();
    assert_eq!((opened.kind, opened.note), (OpenKind::Replay, None));
    for _ in 0..4 {
        s.step();
    }
    assert_eq!(s.hash, hash);

    // A snapshot of tick 2, named without an extension.
    let mut b = Session::new(default_scenario(), None, None).unwrap();
    b.queue(destroy());
    b.step();
    b.step();
    let snap = dentlab::snapshot::Snapshot::capture(&mut b.built.sim);
    let p = dir.join("state");
    dentlab::snapshot::save_state(&p, &snap).unwrap();
    assert_eq!(open(&p, &mut s, None).unwrap().kind, OpenKind::Snapshot);
    assert_eq!((s.tick(), s.hash), (2, hash_at_2));
}

#[test]
fn a_failed_open_changes_nothing_and_names_the_file_and_place() {
    let dir = folder("bad");
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    s.step();
    let hash = s.hash;
    let p = dir.join("broken.ron");
    std::fs::write(&p, "(name: \"x\",\n  grids: [oops],\n)").unwrap();
    let e = open(&p, &mut s, None).unwrap_err();
    assert!(e.starts_with(&format!("{}:2:", p.display())), "{e}");
    let p = dir.join("notes.md");
    std::fs::write(&p, "# notes\n").unwrap();
    assert_eq!(
        open(&p, &mut s, None).unwrap_err(),
        format!(
            "{}: line 1:1: expected a scenario (.ron), a replay, a snapshot or a ship blueprint (.sbc)",
            p.display()
        )
    );
    assert_eq!((s.tick(), s.hash, s.loaded.scenario.name.as_str()), (1, hash, "sandbox hull"));
}

#[test]
fn the_recent_files_are_the_openable_ones_newest_first_at_most_ten() {
    let dir = folder("recent");
    let other = folder("recent-other");
    let at = |p: &Path, secs: u64| {
        let f = std::fs::File::options().write(true).open(p).unwrap();
        f.set_modified(std::time::UNIX_EPOCH + std::time::Duration::from_secs(secs)).unwrap();
    };
    for i in 0..12u64 {
        let p = dir.join(format!("s{i:02}.ron"));
        std::fs::write(&p, SCENARIO).unwrap();
        at(&p, 1_000 + i);
    }
    let png = dir.join("shot.png");
    std::fs::write(&png, b"\x89PNG\r\n\x1a\n\xff").unwrap();
    at(&png, 5_000);
    let rep = other.join("newest.replay");
    std::fs::write(&rep, "dentlab-replay 2\n").unwrap();
    at(&rep, 9_000);
    let names: Vec<String> =
        openable_files(&[dir.clone(), other.clone(), dir.clone()], RECENT_FILES)
            .iter()
            .map(|f| f.path.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
    assert_eq!(
        names,
        [
            "newest.replay",
            "s11.ron",
            "s10.ron",
            "s09.ron",
            "s08.ron",
            "s07.ron",
            "s06.ron",
            "s05.ron",
            "s04.ron",
            "s03.ron"
        ]
    );
    assert_eq!(openable_files(&[dir.join("missing")], 10), vec![]);
}

#[test]
fn a_file_dropped_as_bytes_is_kept_under_its_name_then_opened() {
    let dir = folder("dropped");
    let p = keep_dropped(&dir, "tiny.ron", SCENARIO.as_bytes()).unwrap();
    assert_eq!(p, dir.join("tiny.ron"));
    let again = keep_dropped(&dir, "../tiny.ron", SCENARIO.as_bytes()).unwrap();
    assert_eq!(again, dir.join("tiny-2.ron"));
    let mut s = Session::new(default_scenario(), None, None).unwrap();
    assert_eq!(open(&again, &mut s, None).unwrap().kind, OpenKind::Scenario);
    assert_eq!(s.loaded.scenario.name, "tiny");
}
