//! Seekable replays (issue 14, point 2): seeing tick N of a replay meant simulating N ticks,
//! and there was no way to jump back. A replay now opens into a `Seeker` that reaches any of
//! its ticks from the nearest keyframe and checks the recorded hash there; these tests check
//! that every tick reached is the recorded one, whichever way the seeker came, that a
//! keyframe which does not restore to its recorded hash is dropped rather than trusted, and
//! the `dentlab run REPLAY --to-tick N` command line.
//!
//! Seeks over shipped scenarios use the keyframes `dentlab` keeps (snapshots). The seeker's
//! choices (which keyframe, when to go on from where it stands, when to fall back, the cache)
//! are tested with `ReplayCodec`, a stand-in codec whose "state" is the tick number and which
//! restores by simulating the replay to it: exact whatever the state holds, and easy to make
//! wrong on purpose.

use dentlab::replay::{RecordedTick, load_replay, record_scenario, record_scenario_with};
use dentlab::runner::RunOptions;
use dentlab::scenario::{LoadedScenario, build_simulation, load_scenario, parse_scenario};
use dentlab::seek::{SeekError, SeekOptions, Seeker, SnapshotCodec, StateCodec};
use dentlab_systems::prelude::Simulation;
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::rc::Rc;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-seek-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A keyframe is the tick number; restoring simulates the replay to it. `corrupt` makes every
/// restore wrong: 1, one tick short; 2, at its tick but without any of the recorded inputs.
struct ReplayCodec {
    scenario: LoadedScenario,
    ticks: Vec<RecordedTick>,
    corrupt: Rc<Cell<u8>>,
    restores: Rc<Cell<u32>>,
}

impl StateCodec for ReplayCodec {
    fn version(&self) -> u32 {
        1
    }
    fn capture(&self, sim: &mut Simulation) -> Result<Vec<u8>, String> {
        Ok(sim.tick().to_le_bytes().to_vec())
    }
    fn restore(&self, bytes: &[u8]) -> Result<Simulation, String> {
        self.restores.set(self.restores.get() + 1);
        let mut tick = u64::from_le_bytes(bytes.try_into().map_err(|_| "8 bytes".to_string())?);
        if self.corrupt.get() == 1 {
            tick -= 1;
        }
        let mut sim = build_simulation(&self.scenario, None).map_err(|e| e.to_string())?.sim;
        for t in &self.ticks[..tick as usize] {
            if let Some(c) = &t.config {
                sim.world.insert_resource(c.clone());
            }
            if self.corrupt.get() != 2 {
                for e in &t.events {
                    sim.push_event(e.clone());
                }
            }
            sim.step();
        }
        Ok(sim)
    }
}

struct Opened {
    seeker: Seeker,
    ticks: Vec<RecordedTick>,
    corrupt: Rc<Cell<u8>>,
    restores: Rc<Cell<u32>>,
}

/// Opens `path` with a keyframe every `every` ticks: snapshots, or the stand-in codec.
fn open_as(path: &Path, every: u64, snapshots: bool) -> Opened {
    let replay = load_replay(path).unwrap();
    let ticks = replay.ticks.clone();
    let corrupt = Rc::new(Cell::new(0));
    let restores = Rc::new(Cell::new(0));
    let codec = ReplayCodec {
        scenario: replay.scenario.clone(),
        ticks: ticks.clone(),
        corrupt: corrupt.clone(),
        restores: restores.clone(),
    };
    let codec: Box<dyn StateCodec> =
        if snapshots { Box::new(SnapshotCodec) } else { Box::new(codec) };
    let (seeker, report) =
        Seeker::open(replay, SeekOptions { every, codec: Some(codec), budget: None }).unwrap();
    assert_eq!(report.first_divergence, None, "{}", path.display());
    // Every tick run; hashes checked at each keyframe's tick and the last.
    let n = ticks.len() as u64;
    assert_eq!(report.ran, n);
    assert_eq!(report.checked, n / every + u64::from(!n.is_multiple_of(every)));
    assert_eq!(report.keyframes as u64, n / every);
    if snapshots {
        // The first keyframe whole, the others the change from the one before.
        let deltas: Vec<bool> =
            seeker.keyframes().iter().map(|k| dentlab::snapshot::is_delta(&k.bytes)).collect();
        assert!(deltas.iter().enumerate().all(|(i, d)| *d == (i > 0)), "{deltas:?}");
        assert_eq!(report.whole, usize::from(!deltas.is_empty()));
    }
    Opened { seeker, ticks, corrupt, restores }
}

/// Opens `path` with the stand-in codec.
fn open(path: &Path, every: u64) -> Opened {
    open_as(path, every, false)
}

fn record(scenario: &Path, name: &str) -> PathBuf {
    let loaded = load_scenario(scenario).unwrap();
    let path = tmp(name);
    record_scenario(&loaded, std::fs::File::create(&path).unwrap()).unwrap();
    path
}

/// Seeks to `tick` and checks it reached the recorded hash.
fn reach(o: &mut Opened, tick: u64) -> dentlab::seek::SeekReport {
    let r = o.seeker.seek(tick).unwrap();
    assert_eq!(r.tick, tick);
    assert_eq!(o.seeker.tick(), tick);
    assert_eq!(r.recorded, Some(o.ticks[tick as usize - 1].hash), "tick {tick}");
    assert!(r.matches(), "tick {tick}: {:#018x} against {:?}", r.hash, r.recorded);
    r
}

/// Every shipped scenario but the 100,000-block ship (its own test below runs fewer ticks).
fn shipped() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .filter(|p| !p.ends_with("large_ship.ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_scenario_reaches_its_recorded_hash_at_first_last_keyframe_and_random_ticks() {
    let files = shipped();
    assert!(files.len() >= 12, "{files:?}");
    for (n, f) in files.iter().enumerate() {
        let path = record(f, &format!("shipped-{n}.replay"));
        let every = 4;
        let mut o = open_as(&path, every, true);
        let last = o.ticks.len() as u64;
        assert_eq!(o.seeker.last_tick(), last);
        // A fixed sample: first, last, each side of the keyframes at 4 and 8, then ticks from
        // a stream written out here (an LCG), backwards and forwards.
        let mut sample = vec![1, last, every - 1, every, every + 1, 2 * every, 2 * every + 1];
        let mut x: u64 = 0x2545_f491_4f6c_dd1d ^ n as u64;
        for _ in 0..6 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            sample.push(1 + (x >> 33) % last);
        }
        for t in sample.into_iter().filter(|t| (1..=last).contains(t)) {
            let r = reach(&mut o, t);
            assert!(r.simulated < every, "{}: {r:?}", f.display());
        }
    }
}

#[test]
fn the_large_ship_reaches_its_recorded_hash_backwards_and_forwards() {
    let loaded = load_scenario(Path::new("scenarios/large_ship.ron")).unwrap();
    let path = tmp("large.replay");
    let opts = RunOptions { ticks: Some(8), ..RunOptions::default() };
    record_scenario_with(&loaded, &opts, std::fs::File::create(&path).unwrap()).unwrap();
    let mut o = open_as(&path, 4, true);
    // From where it stands (8), from the scenario (3), from the keyframe at 4 (5), on (7).
    for t in [8, 3, 5, 7] {
        reach(&mut o, t);
    }
}

#[test]
fn a_seek_goes_on_from_where_it_stands_or_from_the_nearest_keyframe() {
    let path = record(Path::new("scenarios/projectile_burst.ron"), "burst.replay");
    let mut o = open(&path, 10);
    // Opening leaves the seeker on the last tick (60).
    assert_eq!(o.seeker.tick(), 60);
    // Back: from the keyframe at 30, 5 ticks on.
    let r = reach(&mut o, 35);
    assert_eq!((r.from, r.simulated), (30, 5));
    // Forward within the same keyframe span: on from 35.
    let r = reach(&mut o, 38);
    assert_eq!((r.from, r.simulated), (35, 3));
    // Forward past a keyframe: from that keyframe (50), not from 38.
    let r = reach(&mut o, 52);
    assert_eq!((r.from, r.simulated), (50, 2));
    // Before the first keyframe: from the scenario (tick 0).
    let r = reach(&mut o, 7);
    assert_eq!((r.from, r.simulated), (0, 7));
    // Tick 0: the scenario itself; it has no recorded hash.
    let r = o.seeker.seek(0).unwrap();
    assert_eq!((r.tick, r.recorded, r.from, r.simulated), (0, None, 0, 0));
    assert!(r.matches());
    // Standing still costs nothing.
    let before = o.restores.get();
    let r = reach(&mut o, 40);
    assert_eq!((r.from, r.simulated), (40, 0));
    let r = reach(&mut o, 40);
    assert_eq!((r.from, r.simulated), (40, 0));
    assert_eq!(o.restores.get(), before + 1);
}

#[test]
fn a_tick_past_the_end_is_refused_with_the_range_and_nothing_moves() {
    let path = record(Path::new("scenarios/interior_block.ron"), "interior.replay");
    let mut o = open(&path, 3);
    reach(&mut o, 5);
    let e = o.seeker.seek(11).unwrap_err();
    assert!(matches!(e, SeekError::OutOfRange { asked: 11, first: 0, last: 10 }), "{e:?}");
    assert_eq!(e.to_string(), "tick 11 is not in this replay: expected a tick in 0..=10");
    assert_eq!(o.seeker.tick(), 5);
}

#[test]
fn a_keyframe_that_does_not_restore_to_its_tick_and_recorded_hash_is_dropped_not_trusted() {
    let path = record(Path::new("scenarios/light_impacts.ron"), "impacts.replay");
    let mut o = open(&path, 10);
    assert_eq!(o.seeker.keyframes().len(), 6);
    // Every keyframe at or before 45 restores one tick short; all four are dropped, and the
    // seek falls back to the scenario.
    o.corrupt.set(1);
    let r = reach(&mut o, 45);
    assert_eq!((r.from, r.simulated), (0, 45));
    let left: Vec<u64> = o.seeker.keyframes().iter().map(|k| k.tick).collect();
    assert_eq!(left, [50, 60]);
    // At its tick but another state (no inputs): dropped too. Going forward past a keyframe
    // that fails, the seek goes on from where it stands.
    o.corrupt.set(2);
    let r = reach(&mut o, 41);
    assert_eq!((r.from, r.simulated), (0, 41));
    let r = reach(&mut o, 51);
    assert_eq!((r.from, r.simulated), (41, 10));
    let r = reach(&mut o, 3);
    assert_eq!((r.from, r.simulated), (0, 3));
    let left: Vec<u64> = o.seeker.keyframes().iter().map(|k| k.tick).collect();
    assert_eq!(left, [60]);
    o.corrupt.set(0);
    let r = reach(&mut o, 60);
    assert_eq!((r.from, r.simulated), (60, 0));
    let r = reach(&mut o, 55);
    assert_eq!((r.from, r.simulated), (0, 55));
}

#[test]
fn keyframes_over_their_byte_budget_are_captured_but_not_kept() {
    let path = record(Path::new("scenarios/projectile_burst.ron"), "burst-budget.replay");
    let replay = load_replay(&path).unwrap();
    let codec = ReplayCodec {
        scenario: replay.scenario.clone(),
        ticks: replay.ticks.clone(),
        corrupt: Rc::new(Cell::new(0)),
        restores: Rc::new(Cell::new(0)),
    };
    // Each keyframe is 8 bytes; 24 bytes hold the first three (5, 10, 15), the 9 after them
    // are captured and not kept.
    let opts = SeekOptions { every: 5, codec: Some(Box::new(codec)), budget: Some(24) };
    let (s, r) = Seeker::open(replay, opts).unwrap();
    let kept: Vec<u64> = s.keyframes().iter().map(|k| k.tick).collect();
    assert_eq!(kept, [5, 10, 15]);
    assert_eq!((r.keyframes, r.skipped, r.keyframe_bytes), (3, 9, 24));
}

const MID_RUN: &str = r#"(
    name: "configured mid-run",
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (6, 6, 3))])],
    events: [
        (tick: 1, event: DestroyByDamage(cell: (9, 9, 9))),
        (tick: 4, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),
        (tick: 6, event: DestroyByDamage(cell: (13, 13, 9))),
        (tick: 9, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.2)))),
        (tick: 11, event: DestroyByDamage(cell: (5, 13, 9))),
    ],
    ticks: 16,
)"#;

#[test]
fn a_replay_with_configuration_changes_mid_run_reaches_every_tick_from_every_keyframe() {
    let loaded = parse_scenario(Path::new("mid-run.ron"), MID_RUN).unwrap();
    let path = tmp("mid-run.replay");
    record_scenario(&loaded, std::fs::File::create(&path).unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.matches("\nconfig ").count(), 2);
    // Keyframes at 3, 6, 9, 12, 15: the changes before ticks 5 and 10 fall inside spans, and
    // a seek from a keyframe after a change must keep the changed configuration.
    let mut o = open_as(&path, 3, true);
    for t in [16, 4, 5, 6, 7, 10, 9, 11, 2, 13, 5] {
        reach(&mut o, t);
    }
}

fn dentlab(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    // Keyframe caches go to this test run's folder, not the user's.
    let out = Command::new(env!("CARGO_BIN_EXE_dentlab"))
        .args(args)
        .env("DENTLAB_KEYFRAME_CACHE", tmp("keyframe-cache"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn run_to_tick_prints_the_hash_and_that_it_is_the_recorded_one() {
    let path = record(Path::new("scenarios/missile_strike.ron"), "missile.replay");
    let ticks = load_replay(&path).unwrap().ticks;
    let (code, out, err) =
        dentlab(&["run".as_ref(), path.as_os_str(), "--to-tick".as_ref(), "13".as_ref()]);
    assert_eq!(code, 0, "{out}{err}");
    let want = format!("tick 13: state hash {:#018x}, the recorded one", ticks[12].hash);
    assert!(out.contains(&want), "{out}");
    // 20 ticks and no keyframe (one every 1,000): the hash checked at the last tick only.
    assert!(out.contains("20 ticks run, the recorded hash checked at 1 of them"), "{out}");
    // The second time, from the keyframe cache the first wrote: the same hash, no tick run
    // on opening.
    let (code, again, err) =
        dentlab(&["run".as_ref(), path.as_os_str(), "--to-tick".as_ref(), "13".as_ref()]);
    assert_eq!(code, 0, "{again}{err}");
    assert!(again.contains("opened from its keyframe cache") && again.contains(&want), "{again}");
}

#[test]
fn run_to_tick_zero_or_past_the_end_exits_2_with_the_valid_range() {
    let path = record(Path::new("scenarios/repair.ron"), "repair.replay");
    for n in ["0", "11", "18446744073709551615"] {
        let (code, out, err) =
            dentlab(&["run".as_ref(), path.as_os_str(), "--to-tick".as_ref(), n.as_ref()]);
        assert_eq!(code, 2, "{n}: {out}{err}");
        assert!(err.contains(&format!("--to-tick {n}: expected a tick in 1..=10")), "{err}");
        assert!(out.is_empty(), "{out}");
    }
    // On a scenario: said, not ignored.
    let (code, _, err) = dentlab(&[
        "run".as_ref(),
        "scenarios/repair.ron".as_ref(),
        "--to-tick".as_ref(),
        "3".as_ref(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--to-tick seeks a replay; scenarios/repair.ron is not one"), "{err}");
}

#[test]
fn run_to_tick_on_a_cut_off_replay_seeks_within_its_whole_ticks() {
    let path = record(Path::new("scenarios/light_impacts.ron"), "impacts-cut.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    // Cut inside tick 41's header line.
    let at = text.find("\ntick 41 ").unwrap() + 8;
    let cut = tmp("impacts-cut-off.replay");
    std::fs::write(&cut, &text[..at]).unwrap();
    let hash40 = load_replay(&path).unwrap().ticks[39].hash;
    let (code, out, err) =
        dentlab(&["run".as_ref(), cut.as_os_str(), "--to-tick".as_ref(), "40".as_ref()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        err.contains("cut off after tick 40") && err.contains("seeking within its 40 whole ticks"),
        "{err}"
    );
    assert!(
        out.contains(&format!("tick 40: state hash {hash40:#018x}, the recorded one")),
        "{out}"
    );
    let (code, _, err) =
        dentlab(&["run".as_ref(), cut.as_os_str(), "--to-tick".as_ref(), "41".as_ref()]);
    assert_eq!(code, 2);
    assert!(err.contains("expected a tick in 1..=40"), "{err}");
}

/// `text` (a replay) as if the run had gone otherwise from tick `from` on: every tick's
/// recorded hash from there replaced (by `0x…01`, `0x…02`, …), as a real divergence leaves it.
fn diverged_from(text: &str, from: u64) -> String {
    let mut out = String::new();
    for line in text.split_inclusive('\n') {
        let f: Vec<&str> = line.split(' ').collect();
        match f.as_slice() {
            ["tick", t, _, rest] if t.parse::<u64>().is_ok_and(|t| t >= from) => {
                let t: u64 = t.parse().unwrap();
                out.push_str(&format!("tick {t} {:#018x} {rest}", t - from + 1));
            }
            _ => out.push_str(line),
        }
    }
    out
}

#[test]
fn run_to_tick_reports_a_divergence_before_the_tick_as_run_does() {
    let path = record(Path::new("scenarios/interior_block.ron"), "interior-div.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = tmp("interior-tampered.replay");
    std::fs::write(&bad, diverged_from(&text, 4)).unwrap();
    let (code, out, _) =
        dentlab(&["run".as_ref(), bad.as_os_str(), "--to-tick".as_ref(), "8".as_ref()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("diverges at tick 4: recorded 0x0000000000000001, got 0x"), "{out}");
    assert!(!out.contains("tick 8: state hash"), "{out}");
    // A tick before the divergence is reached, and the divergence still said.
    let (code, out, _) =
        dentlab(&["run".as_ref(), bad.as_os_str(), "--to-tick".as_ref(), "3".as_ref()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("tick 3: state hash") && out.contains("diverges at tick 4"), "{out}");
}

#[test]
fn run_to_tick_with_png_renders_that_tick() {
    let Some(_gpu) = dentlab::render::gpu_or_skip("run_to_tick_with_png_renders_that_tick") else {
        return;
    };
    let path = record(Path::new("scenarios/hole_in_wall.ron"), "hole.replay");
    let png = tmp("hole-tick-5.png");
    let (code, out, err) = dentlab(&[
        "run".as_ref(),
        path.as_os_str(),
        "--to-tick".as_ref(),
        "5".as_ref(),
        "--png".as_ref(),
        png.as_os_str(),
        "--size".as_ref(),
        "64x48".as_ref(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
}

/// Opens `path` through the keyframe cache `cache` with the stand-in codec (version
/// `codec_version`).
fn open_cached(
    path: &Path,
    cache: &Path,
    codec_version: u32,
) -> (Seeker, dentlab::seek::OpenReport) {
    let bytes = std::fs::read(path).unwrap();
    let replay = dentlab::replay::parse_replay_bytes(path, &bytes).unwrap();
    let codec = VersionedCodec(
        codec_version,
        ReplayCodec {
            scenario: replay.scenario.clone(),
            ticks: replay.ticks.clone(),
            corrupt: Rc::new(Cell::new(0)),
            restores: Rc::new(Cell::new(0)),
        },
    );
    let opts = SeekOptions { every: 5, codec: Some(Box::new(codec)), budget: None };
    Seeker::open_cached(replay, &bytes, opts, cache).unwrap()
}

struct VersionedCodec(u32, ReplayCodec);

impl StateCodec for VersionedCodec {
    fn version(&self) -> u32 {
        self.0
    }
    fn capture(&self, sim: &mut Simulation) -> Result<Vec<u8>, String> {
        self.1.capture(sim)
    }
    fn restore(&self, bytes: &[u8]) -> Result<Simulation, String> {
        self.1.restore(bytes)
    }
}

#[test]
fn a_keyframe_cache_is_used_when_it_fits_and_rebuilt_when_stale_or_corrupt() {
    let path = record(Path::new("scenarios/projectile_burst.ron"), "burst-cached.replay");
    let cache = tmp("burst.keyframes");
    let _ = std::fs::remove_file(&cache);
    // No cache: a full open (60 ticks run, the 12 keyframes' hashes checked, the last one
    // among them), and the cache written.
    let (_, r) = open_cached(&path, &cache, 1);
    assert_eq!(
        (r.from_cache, r.ran, r.checked, r.keyframes, r.cache_note.as_deref()),
        (false, 60, 12, 12, None)
    );
    let written = std::fs::read(&cache).unwrap();
    // 20 + 32 header bytes, 12 keyframes of 16 + 8 bytes, the checksum.
    assert_eq!(written.len(), 52 + 12 * 24 + 8);
    // The same bytes again: the cache, no tick run; seeks still reach every recorded hash.
    let (mut s, r) = open_cached(&path, &cache, 1);
    assert_eq!((r.from_cache, r.checked, r.keyframes), (true, 0, 12));
    let hashes: Vec<u64> = load_replay(&path).unwrap().ticks.iter().map(|t| t.hash).collect();
    for t in [60, 33, 34, 1, 59] {
        let got = s.seek(t).unwrap();
        assert_eq!(got.hash, hashes[t as usize - 1]);
        assert!(got.simulated < 5);
    }
    // Corrupt (one byte changed): refused whole, rebuilt and written again.
    let mut bad = written.clone();
    bad[60] ^= 1;
    std::fs::write(&cache, &bad).unwrap();
    let (_, r) = open_cached(&path, &cache, 1);
    assert_eq!((r.from_cache, r.ran, r.checked), (false, 60, 12));
    let note = r.cache_note.unwrap();
    assert!(note.contains("checksum does not match") && note.ends_with("; rebuilt"), "{note}");
    assert_eq!(std::fs::read(&cache).unwrap(), written);
    // Cut short: the same.
    std::fs::write(&cache, &written[..100]).unwrap();
    let (_, r) = open_cached(&path, &cache, 1);
    assert!(!r.from_cache && r.cache_note.is_some());
    assert_eq!(std::fs::read(&cache).unwrap(), written);
    // Stale: another codec version, or other replay bytes (a cache path given for another
    // replay).
    let (_, r) = open_cached(&path, &cache, 2);
    let note = r.cache_note.unwrap();
    assert!(!r.from_cache && note.contains("stale: keyframes of codec version 1"), "{note}");
    let other = record(Path::new("scenarios/repair.ron"), "repair-cached.replay");
    let (_, r) = open_cached(&other, &cache, 2);
    let note = r.cache_note.unwrap();
    let want =
        format!("stale: made for a replay of {} bytes", std::fs::metadata(&path).unwrap().len());
    assert!(!r.from_cache && note.contains(&want), "{note}");
    assert_eq!((r.ran, r.checked, r.keyframes), (10, 2, 2));
}

#[test]
fn a_replay_that_diverges_leaves_no_keyframe_cache() {
    let path = record(Path::new("scenarios/interior_block.ron"), "interior-nocache.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = tmp("interior-nocache-tampered.replay");
    std::fs::write(&bad, diverged_from(&text, 7)).unwrap();
    let cache = tmp("interior-tampered.keyframes");
    let _ = std::fs::remove_file(&cache);
    let (s, r) = open_cached(&bad, &cache, 1);
    assert_eq!(r.first_divergence.map(|d| d.0), Some(7));
    // Checked at the keyframes' ticks 5 (matches) and 10 (differs), then tick by tick from
    // the keyframe at 5: 6 and 7.
    assert_eq!(r.checked, 4);
    assert_eq!(s.last_tick(), 6);
    assert!(std::fs::metadata(&cache).is_err());
}

#[test]
fn a_recorded_hash_wrong_at_one_tick_only_is_found_when_that_tick_is_reached() {
    // Opening checks the keyframes' ticks and the last one: a single wrong line between
    // them (the states agree again after it) is not seen there, but reaching its tick is
    // checked like every tick reached, and `dentlab run` checks every tick.
    let path = record(Path::new("scenarios/interior_block.ron"), "interior-one-line.replay");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text.lines().find(|l| l.starts_with("tick 7 ")).unwrap().to_string();
    let bad = tmp("interior-one-line-tampered.replay");
    std::fs::write(&bad, text.replace(&line, "tick 7 0x0000000000000001 0")).unwrap();
    let cache = tmp("interior-one-line.keyframes");
    let _ = std::fs::remove_file(&cache);
    let (mut s, r) = open_cached(&bad, &cache, 1);
    assert_eq!(r.first_divergence, None);
    let got = s.seek(7).unwrap();
    assert_eq!(got.recorded, Some(1));
    assert!(!got.matches());
    assert!(s.seek(6).unwrap().matches() && s.seek(8).unwrap().matches());
}
