//! A scenario can start from a snapshot (`start_from`), with its own events after it, and the
//! command line saves (`run --save-state FILE --at-tick N`) and describes (`run SNAPSHOT`)
//! snapshots (issue 14). Ticks of a scenario with `start_from` count from the snapshot.

use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::snapshot::{Snapshot, save_state};
use std::path::{Path, PathBuf};
use std::process::Command;

const HULL: &str = r#"grids: [(blocks: [Hull(kind: "heavy_armor", size: 1.0, from: (0, 0, 0), count: (12, 6, 4))])]"#;
const FIRE: &str = r#"(tick: 1, event: Fire(from: (6.3, -17.0, 2.3), direction: (0.0, 1.0, 0.0), kind: "missile"))"#;
const BLAST: &str = r#"Explosion(at: (2.0, 0.0, 2.0), kind: "grenade")"#;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-start-from-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// Every tick's hash of the scenario at `path`.
fn hashes(path: &Path) -> Vec<u64> {
    let loaded = load_scenario(path).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    let mut h = Vec::new();
    built.run(loaded.scenario.ticks, |_, sim| h.push(sim.state_hash()));
    h
}

#[test]
fn a_scenario_started_from_a_snapshot_runs_its_events_at_ticks_counted_from_the_snapshot() {
    let d = dir("relative");
    // The whole run: the missile at tick 1, a grenade at tick 12, 20 ticks.
    let whole = write(
        &d,
        "whole.ron",
        &format!(
            "(name: \"whole\", seed: 13, {HULL}, events: [{FIRE}, (tick: 12, event: {BLAST})], ticks: 20)"
        ),
    );
    // The same run saved at tick 9, before the grenade …
    let first = write(
        &d,
        "first.ron",
        &format!("(name: \"first\", seed: 13, {HULL}, events: [{FIRE}], ticks: 20)"),
    );
    let loaded = load_scenario(&first).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(9, |_, _| {});
    save_state(&d.join("at9.snap"), &Snapshot::capture(&mut built.sim)).expect("saved");
    // … and continued by a scenario whose tick 3 is the run's tick 12.
    let rest = write(
        &d,
        "rest.ron",
        &format!(
            "(name: \"rest\", start_from: \"at9.snap\", grids: [], events: [(tick: 3, event: {BLAST})], ticks: 11)"
        ),
    );
    let whole = hashes(&whole);
    assert_eq!(hashes(&rest), whole[9..], "ticks 10..=20 of the whole run");
}

#[test]
fn grids_or_a_configuration_beside_start_from_are_refused() {
    let d = dir("refused");
    let loaded = load_scenario(Path::new("scenarios/repair.ron")).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    save_state(&d.join("s.snap"), &Snapshot::capture(&mut built.sim)).expect("saved");
    let p =
        write(&d, "grids.ron", &format!("(name: \"g\", start_from: \"s.snap\", {HULL}, ticks: 1)"));
    let e = load_scenario(&p).expect_err("grids").to_string();
    assert!(
        e.contains("grids: a scenario with start_from takes its grids from the snapshot"),
        "{e}"
    );
    let p = write(
        &d,
        "config.ron",
        "(name: \"c\", start_from: \"s.snap\", grids: [], config: (bone_deformation: (max_bone_offset_m: 0.5)), ticks: 1)",
    );
    let e = load_scenario(&p).expect_err("config").to_string();
    assert!(e.contains("config: a scenario with start_from takes its configuration"), "{e}");
    let p = write(
        &d,
        "missing.ron",
        "(name: \"m\", start_from: \"nowhere.snap\", grids: [], ticks: 1)",
    );
    let e = load_scenario(&p).expect_err("missing").to_string();
    assert!(e.contains("nowhere.snap"), "the snapshot file is named: {e}");
}

fn dentlab(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dentlab")).args(args).output().expect("runs")
}

#[test]
fn run_save_state_writes_the_tick_asked_for_and_run_snapshot_describes_it() {
    let d = dir("cli");
    let snap = d.join("strike.snap");
    let out = dentlab(&[
        "run".as_ref(),
        "scenarios/missile_strike.ron".as_ref(),
        "--save-state".as_ref(),
        snap.as_os_str(),
        "--at-tick".as_ref(),
        "9".as_ref(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("state at tick 9 written to"), "{text}");
    let out = dentlab(&["run".as_ref(), snap.as_os_str()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    // missile_strike.ron: a 12 × 6 × 4 hull of 1 m blocks (208 of them), seed 13, hit on tick 8.
    assert!(text.contains("snapshot at tick 9, seed 13, 1 grid(s), 208 block(s)"), "{text}");
    assert!(text.contains("0 projectile(s)") && text.contains("configuration: standard"), "{text}");
    assert!(text.contains("bytes per deformed bone"), "{text}");
    // The default is the end of the run.
    let end = d.join("end.snap");
    let out = dentlab(&[
        "run".as_ref(),
        "scenarios/repair.ron".as_ref(),
        "--save-state".as_ref(),
        end.as_os_str(),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("state at tick 10 written to"));
}

#[test]
fn an_at_tick_beyond_the_run_is_refused_before_running() {
    let d = dir("beyond");
    let snap = d.join("late.snap");
    let out = dentlab(&[
        "run".as_ref(),
        "scenarios/repair.ron".as_ref(),
        "--save-state".as_ref(),
        snap.as_os_str(),
        "--at-tick".as_ref(),
        "11".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--at-tick 11 is beyond the run's 10 ticks"), "{err}");
    assert!(out.stdout.is_empty(), "nothing ran");
    assert!(!snap.exists());
}

#[test]
fn recording_a_scenario_that_starts_from_a_snapshot_is_refused_with_the_reason() {
    let d = dir("record");
    let loaded = load_scenario(Path::new("scenarios/repair.ron")).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    save_state(&d.join("s.snap"), &Snapshot::capture(&mut built.sim)).expect("saved");
    let p = write(&d, "go.ron", "(name: \"go\", start_from: \"s.snap\", grids: [], ticks: 2)");
    let rec = d.join("go.replay");
    let out = dentlab(&["run".as_ref(), p.as_os_str(), "--record".as_ref(), rec.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--record cannot record a scenario with start_from"), "{err}");
    assert!(!rec.exists());
    // Without --record it runs.
    let out = dentlab(&["run".as_ref(), p.as_os_str()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
