//! Sandbox journals (issue 12). What broke: the journal was flushed only from the tick loop,
//! so a slow tick or a pause kept the last ticks in memory (4 fast ticks then a slow one,
//! killed after 8 s: 0 ticks on disk; a paused sandbox 23 ticks behind, a line cut mid-hash
//! for 47 s); a killed journal replayed as whole; journals were `session-UNIXSECS` opened with
//! truncation (two sandboxes in the same second wrote one file, and `--journal FILE`
//! overwrote FILE); a write error silently turned journalling off; an empty `XDG_DATA_HOME`
//! put journals under the current folder. Now a writer thread owns the file and writes every
//! whole tick within 250 ms, files are created new with unique names, and a write error shows
//! in the status line while the session goes on.

use dentlab::replay::{Ending, check_replay, load_replay, parse_replay};
use dentlab::sandbox::journal::Journal;
use dentlab::sandbox::session::Session;
use dentlab::sandbox::ui::SandboxUi;
use dentlab::sandbox::{default_scenario, sessions_dir_from};
use dentlab_systems::prelude::*;
use glam::IVec3;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn dir(name: &str) -> PathBuf {
    let d =
        std::env::temp_dir().join(format!("dentlab-issue12-journal-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The whole ticks on disk in `path` now, reading it as a killed process leaves it.
fn ticks_on_disk(path: &Path) -> u64 {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    parse_replay(path, &text).map_or(0, |r| r.ticks.last().map_or(0, |t| t.tick))
}

/// Waits up to 1.5 s for `ticks` whole ticks on disk; returns how long it took.
fn wait_for(path: &Path, ticks: u64) -> Duration {
    let start = Instant::now();
    while ticks_on_disk(path) < ticks {
        assert!(
            start.elapsed() < Duration::from_millis(1500),
            "{} of {ticks} ticks on disk after 1.5 s",
            ticks_on_disk(path)
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    start.elapsed()
}

fn destroy(cell: IVec3) -> SimEvent {
    SimEvent::Block(BlockEvent { grid: GridId(0), cell, action: BlockAction::DestroyByDamage })
}

#[test]
fn every_whole_tick_reaches_the_file_within_a_second_without_a_finish() {
    let d = dir("timer");
    let s = default_scenario();
    let text = dentlab::replay::replay_scenario_text(&s);
    let mut j = Journal::create(|n| d.join(format!("j-{n}.replay")), &text).unwrap();
    let path = j.path().to_path_buf();
    // Four fast ticks, then nothing: the next tick is slow, or the sandbox is paused.
    for t in 1..=4 {
        j.tick(t, 0x1234_5678_9abc_def0 + t, &[destroy(IVec3::new(12, 8, 25))]);
    }
    let took = wait_for(&path, 4);
    eprintln!("4 ticks on disk {took:?} after they were handed over");
    assert!(took < Duration::from_secs(1), "{took:?}");
    // Only whole lines: the file ends with a newline, and is a replay cut off after tick 4.
    let on_disk = std::fs::read_to_string(&path).unwrap();
    assert!(on_disk.ends_with('\n'));
    let r = parse_replay(&path, &on_disk).unwrap();
    assert_eq!(r.ticks.len(), 4);
    assert!(r.warning().unwrap().starts_with("cut off after tick 4"), "{:?}", r.warning());
    // More after a pause: still within the interval.
    std::thread::sleep(Duration::from_millis(600));
    j.tick(5, 5, &[]);
    assert!(wait_for(&path, 5) < Duration::from_secs(1));
    j.finish().unwrap();
    let r = load_replay(&path).unwrap();
    assert_eq!((r.ticks.len(), r.ending), (5, Ending::Whole));
}

#[test]
fn a_paused_session_has_every_tick_on_disk_and_a_killed_journal_replays_cut_off() {
    let d = dir("killed");
    let mut s = Session::new(default_scenario(), None, Some(d.join("s.replay"))).unwrap();
    s.queue(destroy(IVec3::new(12, 8, 25)));
    for _ in 0..12 {
        s.step();
    }
    // Paused now: nothing calls the journal again, and every tick gets to the disk.
    let journal = s.current_journal().unwrap();
    wait_for(&journal, 12);
    // A copy now is what SIGKILL leaves: no end marker.
    let killed = d.join("killed.replay");
    std::fs::copy(&journal, &killed).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&killed).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("cut off after tick 12"), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("replay of 12 ticks reproduces"));
    // Cut in the middle of tick 8's header: ticks 1 to 7 replay.
    let text = std::fs::read_to_string(&killed).unwrap();
    let at = text.find("\ntick 8 ").unwrap() + 12;
    std::fs::write(&killed, &text[..at]).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&killed).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("cut off after tick 7"), "{stderr}");
    // The session ended normally: its journal is whole.
    let hash = s.hash;
    drop(s);
    let r = load_replay(&journal).unwrap();
    assert_eq!((&r.ending, r.ticks.len(), r.ticks[11].hash), (&Ending::Whole, 12, hash));
    assert_eq!(check_replay(&r).unwrap().first_divergence, None);
}

#[test]
fn journals_started_in_the_same_second_get_files_of_their_own() {
    let d = dir("unique");
    let base = d.join("session-1700000000-42.replay");
    // A file already there (an earlier session's journal) is never overwritten.
    std::fs::write(&base, "an earlier journal\n").unwrap();
    let mut a = Session::new(default_scenario(), None, Some(base.clone())).unwrap();
    let mut b = Session::new(default_scenario(), None, Some(base.clone())).unwrap();
    let (ja, jb) = (a.current_journal().unwrap(), b.current_journal().unwrap());
    assert_eq!(ja, d.join("session-1700000000-42-1.replay"));
    assert_eq!(jb, d.join("session-1700000000-42-2.replay"));
    a.queue(destroy(IVec3::new(12, 8, 25)));
    a.step();
    b.step();
    b.step();
    // A reset moves on to the next free name.
    b.reset().unwrap();
    assert_eq!(b.current_journal().unwrap(), d.join("session-1700000000-42-3.replay"));
    drop((a, b));
    assert_eq!(std::fs::read_to_string(&base).unwrap(), "an earlier journal\n");
    assert_eq!(load_replay(&ja).unwrap().ticks.len(), 1);
    assert_eq!(load_replay(&jb).unwrap().ticks.len(), 2);
    // The default name carries the process id beside the second.
    let name = dentlab::sandbox::default_journal();
    let name = name.file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.ends_with(&format!("-{}.replay", std::process::id())), "{name}");
}

#[test]
fn an_empty_or_relative_xdg_data_home_is_ignored() {
    let home = Some("/home/designer".into());
    let want = Path::new("/home/designer/.local/share/dentlab/sessions");
    assert_eq!(sessions_dir_from(Some("".into()), home.clone()), want);
    assert_eq!(sessions_dir_from(Some("data".into()), home.clone()), want);
    assert_eq!(sessions_dir_from(None, home.clone()), want);
    assert_eq!(
        sessions_dir_from(Some("/srv/data".into()), home),
        Path::new("/srv/data/dentlab/sessions")
    );
    // No usable HOME either: the temporary folder, never the current one.
    let fallback = sessions_dir_from(Some("".into()), Some("".into()));
    assert!(fallback.is_absolute() && fallback.starts_with(std::env::temp_dir()), "{fallback:?}");
}

#[test]
fn a_journal_write_error_is_reported_and_stops_nothing_else() {
    // A disk that is full: every write fails.
    let full = Path::new("/dev/full");
    if full.exists() {
        let f = std::fs::OpenOptions::new().write(true).open(full).unwrap();
        let mut j = Journal::over(f, full.to_path_buf(), "(name: \"x\", grids: [], ticks: 1)");
        j.tick(1, 1, &[]);
        let start = Instant::now();
        while j.error().is_none() {
            assert!(start.elapsed() < Duration::from_millis(1500), "no error reported");
            std::thread::sleep(Duration::from_millis(5));
        }
        let e = j.error().unwrap();
        assert!(e.starts_with("/dev/full: "), "{e}");
        // The journal goes on taking ticks (and drops them); finishing reports the error.
        j.tick(2, 2, &[]);
        assert_eq!(j.finish().unwrap_err(), e);
    }
    // A journal that cannot be created: the session runs, the status line says why.
    let d = dir("error");
    let plain = d.join("plain-file");
    std::fs::write(&plain, "").unwrap();
    let target = plain.join("s.replay");
    let s = Session::new(default_scenario(), None, Some(target.clone())).unwrap();
    assert_eq!(s.current_journal(), None);
    let mut ui = SandboxUi::new(s, None);
    let status = ui.journal_status().unwrap();
    assert!(status.starts_with("journal not written: "), "{status}");
    assert!(status.contains(&target.display().to_string()), "{status}");
    for _ in 0..3 {
        ui.session.step();
    }
    assert_eq!(ui.session.tick(), 3);
    assert!(ui.journal_status().is_some(), "the status line keeps saying so");
    // Once the file can be made (the folder is back), a reset journals again and says nothing.
    std::fs::remove_file(&plain).unwrap();
    std::fs::create_dir(&plain).unwrap();
    ui.session.reset().unwrap();
    assert_eq!(ui.session.current_journal(), Some(target.clone()));
    assert_eq!(ui.journal_status(), None);
    // A journal that works says nothing.
    let ok = Session::new(default_scenario(), None, Some(d.join("ok.replay"))).unwrap();
    assert_eq!(SandboxUi::new(ok, None).journal_status(), None);
}

#[test]
fn tuning_at_tick_0_starts_the_same_journal_over() {
    let d = dir("restart");
    let base = d.join("t.replay");
    let mut s = Session::new(default_scenario(), None, Some(base.clone())).unwrap();
    let mut c = s.config().clone();
    c.bone_deformation.max_bone_offset_m = 0.4;
    s.set_config(c).unwrap();
    assert_eq!(s.current_journal().unwrap(), base);
    s.step();
    let hash = s.hash;
    drop(s);
    let r = load_replay(&base).unwrap();
    assert_eq!(r.scenario.config.bone_deformation.max_bone_offset_m, 0.4);
    assert_eq!((r.ticks.len(), r.ticks[0].hash, r.ending), (1, hash, Ending::Whole));
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "one file");
}

/// Set in the child of [`a_sandbox_killed_inside_a_slow_tick_leaves_its_fast_ticks_on_disk`]:
/// the journal to write.
const CHILD_JOURNAL: &str = "DENTLAB_TEST_KILLED_JOURNAL";

#[test]
fn a_sandbox_killed_inside_a_slow_tick_leaves_its_fast_ticks_on_disk() {
    if let Ok(path) = std::env::var(CHILD_JOURNAL) {
        // The child: four fast ticks, then a tick that takes a minute (it is killed in it).
        let mut s = Session::new(default_scenario(), None, Some(PathBuf::from(path))).unwrap();
        s.queue(destroy(IVec3::new(12, 8, 25)));
        for _ in 0..4 {
            s.step();
        }
        std::thread::sleep(Duration::from_secs(60));
        return;
    }
    let d = dir("sigkill");
    let journal = d.join("k.replay");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "a_sandbox_killed_inside_a_slow_tick_leaves_its_fast_ticks_on_disk"])
        .env(CHILD_JOURNAL, &journal)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Building the session takes a while; from the fourth tick on, 1.5 s at most.
    let start = Instant::now();
    while !std::fs::read_to_string(&journal).unwrap_or_default().contains("\ntick 4 ") {
        assert!(start.elapsed() < Duration::from_secs(60), "the child never ran 4 ticks");
        std::thread::sleep(Duration::from_millis(5));
    }
    wait_for(&journal, 4);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let out =
        Command::new(env!("CARGO_BIN_EXE_dentlab")).arg("run").arg(&journal).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("cut off after tick 4"), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("replay of 4 ticks reproduces"));
}

#[test]
fn a_journal_killed_before_its_first_tick_is_a_replay_cut_off_after_tick_0() {
    // Before: the header waited for the writer thread's first write (up to 250 ms), so a
    // sandbox killed at once left an empty file, read as a scenario with a syntax error.
    // Now the header and scenario are on disk when the journal is made, before any tick.
    let d = dir("at-once");
    let path = d.join("at-once.replay");
    let file = std::fs::File::create_new(&path).unwrap();
    let text = dentlab::replay::replay_scenario_text(&default_scenario());
    let journal = Journal::over(file, path.clone(), &text);
    // Read at once, with the journal still open (as a killed process leaves it).
    let r = load_replay(&path).expect("the header is already whole");
    assert!(r.ticks.is_empty());
    assert!(r.is_cut_off(), "{:?}", r.ending);
    assert!(r.warning().unwrap().contains("cut off after tick 0"), "{:?}", r.warning());
    drop(journal);
}
