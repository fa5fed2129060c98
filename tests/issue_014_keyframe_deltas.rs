//! Keyframe deltas must be exact: a replay's keyframes after the first hold only what changed
//! since the keyframe before (issue 14, point 2: whole snapshots of a dented ship every 1,000
//! ticks took more than a quarter of the replay's bytes). Applying a delta to the snapshot it
//! was taken from must give the later snapshot bit for bit, and a delta that does not belong
//! to the base, or is cut or corrupt, must be an error, never a panic.

use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::snapshot::{Snapshot, apply_delta, encode, encode_delta, is_delta};
use std::path::{Path, PathBuf};

/// The snapshots of `path` after each of `ticks` (increasing), from one run.
fn snapshots_at(path: &Path, ticks: &[u64]) -> Vec<Snapshot> {
    let loaded = load_scenario(path).expect("scenario loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    let mut out = Vec::new();
    let mut at = 0;
    for &t in ticks {
        built.run_range(at, t, |_, _| {});
        at = t;
        out.push(Snapshot::capture(&mut built.sim));
    }
    out
}

fn shipped() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn a_chain_of_deltas_rebuilds_every_shipped_scenario_bit_for_bit() {
    for path in shipped() {
        let ticks = load_scenario(&path).unwrap().scenario.ticks;
        // The ship: its first ticks (the whole run is the benchmark's); others: the whole run.
        let end = if path.ends_with("large_ship.ron") { ticks.min(6) } else { ticks };
        let at: Vec<u64> = (0..=4).map(|k| end * k / 4).collect();
        let states = snapshots_at(&path, &at);
        let mut state = states[0].clone();
        for (k, next) in states.iter().enumerate().skip(1) {
            let delta = encode_delta(&states[k - 1], next);
            assert!(is_delta(&delta), "{}", path.display());
            apply_delta(&mut state, &delta).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(state, *next, "{} at tick {}", path.display(), at[k]);
            assert_eq!(encode(&state), encode(next), "{} at tick {}", path.display(), at[k]);
        }
    }
}

#[test]
fn a_delta_between_equal_states_holds_no_block_or_chunk() {
    let path = Path::new("scenarios/explosion_near_hull.ron");
    let end = load_scenario(path).unwrap().scenario.ticks;
    let s = &snapshots_at(path, &[end])[0];
    let whole = encode(s);
    let delta = encode_delta(s, s);
    // The dented chunks are the whole snapshot's bulk; none is in the delta (what is left:
    // the grid's boxes and chunk list, the configuration's digest).
    assert!(delta.len() * 10 < whole.len(), "delta {} bytes, whole {}", delta.len(), whole.len());
    let mut back = s.clone();
    apply_delta(&mut back, &delta).unwrap();
    assert_eq!(back, *s);
}

#[test]
fn a_grid_new_in_the_later_state_is_carried_whole_and_one_gone_is_dropped() {
    // A second grid: the first one again under another id (deltas read snapshots, not worlds).
    let mut s = snapshots_at(Path::new("scenarios/missile_strike.ron"), &[12]).remove(0);
    let mut second = s.grids[0].clone();
    second.id = dentlab_systems::prelude::GridId(9);
    s.grids.push(second);
    // Base without the second grid: the delta carries it whole.
    let mut base = s.clone();
    base.grids.truncate(1);
    let mut back = base.clone();
    apply_delta(&mut back, &encode_delta(&base, &s)).unwrap();
    assert_eq!(back, s);
    // Later state without it: applying drops it.
    let mut later = s.clone();
    later.grids.truncate(1);
    let mut back = s.clone();
    apply_delta(&mut back, &encode_delta(&s, &later)).unwrap();
    assert_eq!(back, later);
}

#[test]
fn a_delta_for_another_tick_cut_or_corrupt_is_an_error_naming_what_is_wrong() {
    let states = snapshots_at(Path::new("scenarios/missile_strike.ron"), &[5, 12, 15]);
    let delta = encode_delta(&states[0], &states[1]);
    // Applied to the state at 15, not 5.
    let mut other = states[2].clone();
    let e = apply_delta(&mut other, &delta).unwrap_err();
    assert_eq!(e.at, "header.base_tick");
    assert!(e.message.contains("a delta from tick 5, applied to the state at tick 15"), "{e}");
    // Not a delta at all: a whole snapshot.
    let e = apply_delta(&mut states[0].clone(), &encode(&states[1])).unwrap_err();
    assert_eq!(e.at, "line 1");
    // Cut at every length, and every byte flipped in turn: errors or (a flip the payload
    // survives, in a float) a state, never a panic.
    for n in 0..delta.len() {
        assert!(apply_delta(&mut states[0].clone(), &delta[..n]).is_err(), "cut at {n}");
    }
    for i in 0..delta.len() {
        let mut bad = delta.clone();
        bad[i] ^= 0x40;
        let _ = apply_delta(&mut states[0].clone(), &bad);
    }
}
