//! Snapshots and the state hash carry each grid's placement: a world with a placed grid is
//! written as `dentlab-snapshot 2` and restored with its grids where they were (a scenario
//! `start_from` it too); a world with none is written as version 1, byte for byte as before;
//! the state hash counts a placement only when it is not the identity; keyframe deltas keep
//! it; a world event whose point lies beyond the limits in its grid's metres is refused with
//! its field path.

use dentlab::scenario::{build_simulation, parse_scenario};
use dentlab::snapshot::{Snapshot, decode, encode, save_state};
use dentlab_components::{AxisRotation, Direction, GridId, GridPlacement};
use dentlab_systems::prelude::*;
use glam::Vec3;
use std::path::Path;

fn scenario(placement: &str) -> String {
    format!(
        r#"(
    name: "placed",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
        (id: 1, {placement} blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (2, 1, 1))]),
    ],
    ticks: 2,
    events: [(tick: 0, event: Explosion(at: (0.5, 3.0, 0.5), grid: 1, kind: "grenade"))],
)"#
    )
}

fn sim(placement: &str) -> Simulation {
    let loaded = parse_scenario(Path::new("placed.ron"), &scenario(placement)).unwrap();
    let mut b = build_simulation(&loaded, None).unwrap();
    b.run(1, |_, _| {});
    b.sim
}

const TURNED: &str = "placement: (at: (10.0, -2.5, 4.0), x: PlusY, y: MinusX),";

fn turned() -> GridPlacement {
    GridPlacement {
        translation_m: Vec3::new(10.0, -2.5, 4.0),
        rotation: AxisRotation::from_axes(Direction::PlusY, Direction::MinusX).unwrap(),
    }
}

fn placements(sim: &mut Simulation) -> Vec<(u32, Option<GridPlacement>)> {
    let w = &mut sim.world;
    let mut q = w.query::<(&GridId, Option<&GridPlacement>)>();
    let mut v: Vec<_> = q.iter(w).map(|(id, p)| (id.0, p.copied())).collect();
    v.sort_by_key(|x| x.0);
    v
}

#[test]
fn a_placed_grid_is_saved_as_version_2_and_restored_where_it_was() {
    let mut s = sim(TURNED);
    let snap = Snapshot::capture(&mut s);
    assert_eq!(snap.grids[1].placement, turned());
    assert!(snap.grids[0].placement.is_identity());
    let bytes = encode(&snap);
    assert!(bytes.starts_with(b"dentlab-snapshot 2\n"));
    let back = decode(&bytes).unwrap();
    assert_eq!(back, snap);
    let mut restored = back.restore().unwrap();
    // Grid 0 had none and gets none; grid 1 sits where it did.
    assert_eq!(placements(&mut restored), vec![(0, None), (1, Some(turned()))]);
    assert_eq!(restored.state_hash(), s.state_hash());
}

#[test]
fn unplaced_grids_are_saved_as_version_1_without_a_placement_section() {
    let mut s = sim("");
    let bytes = encode(&Snapshot::capture(&mut s));
    assert!(bytes.starts_with(b"dentlab-snapshot 1\n"));
    // The identity written out is the same as none written.
    let mut i = sim("placement: (at: (0.0, 0.0, 0.0), x: PlusX, y: PlusY),");
    assert_eq!(encode(&Snapshot::capture(&mut i)), bytes);
}

#[test]
fn the_state_hash_counts_a_placement_only_off_the_identity() {
    let (mut none, mut identity, mut placed) =
        (sim(""), sim("placement: (x: PlusX, y: PlusY),"), sim(TURNED));
    assert_eq!(none.state_hash(), identity.state_hash());
    assert_ne!(none.state_hash(), placed.state_hash());
    // Only the translation differs: another hash.
    let mut moved = sim("placement: (at: (10.0, -2.5, 4.5), x: PlusY, y: MinusX),");
    assert_ne!(moved.state_hash(), placed.state_hash());
}

#[test]
fn a_version_1_file_with_a_placement_section_is_refused() {
    let mut s = sim(TURNED);
    let bytes = encode(&Snapshot::capture(&mut s));
    let mut v1 = b"dentlab-snapshot 1".to_vec();
    v1.extend_from_slice(&bytes["dentlab-snapshot 2".len()..]);
    let e = decode(&v1).unwrap_err();
    assert_eq!(e.at, "placements", "{e}");
}

#[test]
fn a_scenario_started_from_a_snapshot_keeps_the_grids_where_they_were() {
    let dir = std::env::temp_dir().join(format!("dentlab-i16-place-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut s = sim(TURNED);
    save_state(&dir.join("placed.state"), &Snapshot::capture(&mut s)).unwrap();
    let text = r#"(name: "from placed", start_from: "placed.state", ticks: 1)"#;
    let loaded = parse_scenario(&dir.join("from.ron"), text).unwrap();
    let mut b = build_simulation(&loaded, None).unwrap();
    assert_eq!(placements(&mut b.sim), vec![(0, None), (1, Some(turned()))]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_keyframe_delta_between_placed_snapshots_keeps_the_placement() {
    use dentlab::snapshot::{apply_delta, encode_delta};
    let loaded = parse_scenario(Path::new("placed.ron"), &scenario(TURNED)).unwrap();
    let mut b = build_simulation(&loaded, None).unwrap();
    let mut base = Snapshot::capture(&mut b.sim);
    b.run(1, |_, _| {});
    let later = Snapshot::capture(&mut b.sim);
    assert_ne!(base, later, "the grenade moved bones");
    let delta = encode_delta(&base, &later);
    apply_delta(&mut base, &delta).unwrap();
    assert_eq!(base, later);
    assert_eq!(base.grids[1].placement, turned());
}

#[test]
fn a_world_event_beyond_the_limits_in_its_grids_metres_is_refused() {
    // Grid 1 placed 250 km out: a world point 900 km the other way is within the world's
    // ±1000 km but 1150 km from grid 1's origin.
    let text = r#"(
    name: "far",
    grids: [
        (id: 0, blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
        (id: 1, placement: (at: (250000.0, 0.0, 0.0)),
            blocks: [Block(kind: "light_armor", size: 1.0, at: (0, 0, 0))]),
    ],
    ticks: 1,
    events: [(tick: 0, event: Impact(world: true, grid: 1, at: (-900000.0, 0.0, 0.0),
        normal: (0.0, 0.0, 1.0), impulse: 500.0))],
)"#;
    let loaded = parse_scenario(Path::new("far.ron"), text).unwrap();
    match build_simulation(&loaded, None) {
        Err(dentlab::scenario::ScenarioError::Invalid { issues, .. }) => {
            assert!(issues.iter().any(|i| i.path.starts_with("events[0].event")), "{issues:?}")
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("built"),
    }
}
