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
