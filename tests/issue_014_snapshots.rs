//! Snapshots must be exact: before issue 14 a run could only be kept as a replay. A state
//! captured between two ticks, encoded, decoded and restored into a fresh world must go on
//! tick for tick with the hashes of the uninterrupted run.

use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::snapshot::{Snapshot, decode, encode};
use std::path::Path;

/// Every tick's hash of `name` run whole, from tick 1 to its end.
fn uninterrupted(path: &Path) -> Vec<u64> {
    let loaded = load_scenario(path).expect("scenario loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    let mut hashes = Vec::new();
    built.run(loaded.scenario.ticks, |_, sim| hashes.push(sim.state_hash()));
    hashes
}

/// Runs `path` to tick `at`, snapshots it through the file bytes, restores it and runs the rest;
/// returns the hashes of ticks `at + 1 ..= end`, and checks the restored world's hash.
fn continued_from(path: &Path, at: u64) -> Vec<u64> {
    let loaded = load_scenario(path).expect("scenario loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(at, |_, _| {});
    let snap = Snapshot::capture(&mut built.sim);
    let bytes = encode(&snap);
    let back = decode(&bytes).expect("decodes");
    assert_eq!(back, snap, "decode(encode(x)) == x");
    assert_eq!(encode(&back), bytes, "encode(decode(bytes)) == bytes");
    let original_hash = built.sim.state_hash();
    built.sim = back.restore().expect("restores");
    assert_eq!(built.sim.state_hash(), original_hash, "the restored world hashes as the original");
    assert_eq!(built.sim.tick(), at);
    let mut hashes = Vec::new();
    built.run_range(at, loaded.scenario.ticks, |_, sim| hashes.push(sim.state_hash()));
    hashes
}

#[test]
fn a_restored_missile_strike_goes_on_with_the_uninterrupted_hashes() {
    let path = Path::new("scenarios/missile_strike.ron");
    let whole = uninterrupted(path);
    // Tick 8 is the hit: the round is in flight at 5, the hull dented from 9 on.
    for at in [0u64, 5, 9, 19] {
        let rest = continued_from(path, at);
        assert_eq!(rest, whole[at as usize..], "continued from tick {at}");
    }
}

/// The ticks a scenario of `ticks` ticks is snapshotted at: the start, the first tick, the
/// middle and the last but one.
fn ticks_to_check(ticks: u64) -> Vec<u64> {
    let mut t = vec![0, 1.min(ticks), ticks / 2, ticks.saturating_sub(1)];
    t.dedup();
    t
}

/// Runs `name` whole, snapshotting it (through the file bytes) at each of `ticks_to_check`;
/// then continues each snapshot, restored, for `window` ticks (to the end when `None`): every
/// tick's hash must be the uninterrupted run's.
fn check_scenario(name: &str, window: Option<u64>) {
    let path = Path::new("scenarios").join(format!("{name}.ron"));
    let loaded = load_scenario(&path).expect("scenario loads");
    let ticks = loaded.scenario.ticks;
    let mut at = ticks_to_check(ticks);
    if window.is_some() {
        // The ship's warhead goes off on tick 120: inside this snapshot's window.
        at.insert(2, 110);
    }
    let until = |t: u64| window.map_or(ticks, |w| (t + w).min(ticks));
    let compared = |tick: u64| at.iter().any(|&a| tick > a && tick <= until(a));
    let mut built = build_simulation(&loaded, None).expect("builds");
    let mut snaps = Vec::new();
    if at.contains(&0) {
        snaps.push((0, encode(&Snapshot::capture(&mut built.sim)), built.sim.state_hash()));
    }
    let mut whole = vec![0u64; ticks as usize + 1];
    built.run(ticks, |t, sim| {
        if compared(t) || at.contains(&t) {
            whole[t as usize] = sim.state_hash();
        }
        if at.contains(&t) {
            snaps.push((t, encode(&Snapshot::capture(sim)), whole[t as usize]));
        }
    });
    assert_eq!(snaps.len(), at.len());
    for (t, bytes, hash) in snaps {
        let back = decode(&bytes).expect("decodes");
        assert_eq!(encode(&back), bytes, "{name}: encode(decode(bytes)) == bytes at {t}");
        built.sim = back.restore().expect("restores");
        assert_eq!(built.sim.state_hash(), hash, "{name}: restored hash at tick {t}");
        let mut rest = Vec::new();
        built.run_range(t, until(t), |_, sim| rest.push(sim.state_hash()));
        assert_eq!(rest, whole[t as usize + 1..=until(t) as usize], "{name}: continued from {t}");
    }
}

macro_rules! every_scenario {
    ($($name:ident),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                let window = (stringify!($name) == "large_ship").then_some(LARGE_SHIP_WINDOW);
                check_scenario(stringify!($name), window);
            }
        )*

        #[test]
        fn the_round_trip_tests_cover_every_shipped_scenario() {
            let mut shipped: Vec<String> = std::fs::read_dir("scenarios")
                .expect("scenarios/")
                .map(|e| e.expect("entry").path())
                .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                .map(|p| p.file_stem().expect("name").to_string_lossy().into_owned())
                .collect();
            shipped.sort();
            let mut tested = vec![$(stringify!($name).to_string()),*];
            tested.sort();
            assert_eq!(tested, shipped);
        }
    };
}

/// How many ticks each snapshot of `large_ship` is continued for (every other scenario goes
/// on to its end): its 300 ticks of 100,000 blocks, hashed every tick, take about a minute
/// unoptimised, and five of them would dominate the test run.
const LARGE_SHIP_WINDOW: u64 = 30;

/// One test per shipped scenario, each snapshotted at ticks 0, 1, the middle and the last but
/// one.
mod every_shipped_scenario_continues_from_its_snapshots {
    use super::{LARGE_SHIP_WINDOW, check_scenario};
    every_scenario!(
        aligned_corner,
        all_16_corner_positions,
        bevelled_hull,
        explosion_near_hull,
        hole_in_wall,
        imported_corvette,
        interior_block,
        large_ship,
        light_impacts,
        missile_strike,
        mixed_sizes,
        padded_corner,
        projectile_burst,
        repair,
        sandbox,
        two_placed_grids,
    );
}

#[test]
fn a_snapshot_before_or_after_a_mid_run_configure_continues_exactly() {
    let path = Path::new("tests/fixtures/snapshot_configure.ron");
    let whole = uninterrupted(path);
    assert_eq!(whole.len(), 10);
    // 2 and 3: the change is still to come from the timeline; 4: it applies on the next tick
    // (the snapshot is taken before the tick runs); 5 and 8: the configuration in force and
    // the applied limits come from the snapshot.
    for at in [2u64, 3, 4, 5, 8] {
        let rest = continued_from(path, at);
        assert_eq!(rest, whole[at as usize..], "continued from tick {at}");
    }
    // After the change, the snapshot holds the new limit.
    let loaded = load_scenario(path).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(5, |_, _| {});
    let snap = Snapshot::capture(&mut built.sim);
    assert_eq!(snap.config.bone_deformation.max_bone_offset_m, 0.05);
    assert_eq!(snap.applied_limits.map(|l| l.0), Some(0.05));
}
