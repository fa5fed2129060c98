//! Issue 12: a scenario's `Configure` that lowered `MaxBoneOffset` (or raised
//! `min_bone_gap_m`) left the bones bent under the old limits as they were, so spec §2 did
//! not hold after that tick. Now the tick the change applies clamps every stored bone to the
//! new limit and runs the no-inversion pass over all of them, whichever way the configuration
//! came in (the systems notice the swapped resource themselves).

use dentlab::runner::{RunOptions, run_scenario};
use dentlab::scenario::parse_scenario;
use std::path::Path;

fn run(ticks: u64, configure: &str) -> f32 {
    let text = format!(
        r#"(
    name: "tighten",
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (6, 6, 3))])],
    events: [
        (tick: 0, event: Explosion(at: (3.0, 3.0, 4.0), kind: "grenade")),
        (tick: 1, event: DestroyByDamage(cell: (9, 9, 9))),
{configure}
    ],
    ticks: {ticks},
)"#
    );
    let loaded = parse_scenario(Path::new("tighten.ron"), &text).unwrap();
    run_scenario(&loaded, &RunOptions::default()).unwrap().largest_offset_m
}

#[test]
fn a_configure_lowering_max_bone_offset_clamps_every_bone_on_its_tick() {
    let lower = "        (tick: 3, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),";
    let bent = run(4, "");
    assert!(bent > 0.05, "without the change some bone is longer than 0.05 m: {bent}");
    // The change applies at tick 3: after that one tick, nothing is longer than 0.05 m.
    let after = run(4, lower);
    assert!(after <= 0.05 * (1.0 + 1e-6), "{after}");
}
